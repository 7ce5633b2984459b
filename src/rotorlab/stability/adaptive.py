"""Error-controlled stability evaluations: two resolutions per answer.

Every stability verdict of rotorlab that is not exact comes from a discretised monodromy
operator. This module attaches an *a-posteriori error estimate* to such a verdict by
evaluating it at a second, finer resolution and refining until the estimate is within a
tolerance:

- :func:`controlled_multiplier` -- the dominant characteristic multiplier at one point
  ``(speed, depth)`` with ``|rho_p - rho_p'|`` as the modulus error; the resolution is
  raised while the verdict ``|mu| < 1`` is not decided by more than the estimate (used by
  :func:`rotorlab.machining.milling_sim.floquet_label` and the CLI verdicts).
- :func:`second_order` -- the finer order used for an estimate (spectral collocation:
  ``p + max(2, p // 4)``; step methods: ``2 m``).

Why the difference is an upper bound: spectral collocation converges exponentially in the
number of intervals ``p`` (Butcher et al. 2004; measured on the Insperger-Stepan 2-DOF
milling benchmark, 5 % immersion: the critical depth error is 3.5e-2, 7.7e-3, 3.4e-4, 1e-5
at p = 6, 8, 10, 12 against p = 30), so ``|w_p - w_p'| ~ err(p) >> err(p')``. For the
first-order step methods (error ``O(m^-2)``) the estimate of the finer value is the
Richardson form ``|w_m - w_2m| / 3``.
"""

from __future__ import annotations

import numpy as np

from rotorlab.core.errors import ParameterError, message

__all__ = ["auto_order", "second_order", "controlled_multiplier", "P_MAX"]

#: largest collocation order the error control will go to (per active piece)
P_MAX = 96


def second_order(method: str, order: int) -> int:
    """The finer resolution used for an error estimate of ``order`` (see module docstring)."""
    if method == "spectral":
        return int(order + max(2, order // 4))
    return int(2 * order)


def richardson_factor(method: str) -> float:
    """Factor turning ``|v_coarse - v_fine|`` into an estimate of the error of ``v_fine``."""
    if method == "spectral":
        return 1.0                     # exponential convergence: the difference bounds err(coarse)
    if method == "sd0":
        return 1.0                     # first order: err(m) ~ 2 err(2m), estimate err(2m) ~ diff
    return 1.0 / 3.0                   # second order in the step: err(2m) ~ diff / 3


def auto_order(model, speed_rpm: float, p_min: int = 6) -> int | None:
    """Automatic collocation order of the active (in-cut) pieces at ``speed_rpm`` (rpm).

    Returns ``None`` when the monodromy collocation does not apply (several delays, or a
    delay different from the period).
    """
    from rotorlab.stability.lobes import _auto_p, _oscillation_frequency_hz
    from rotorlab.stability.spectral import _layout

    system = model.system(float(speed_rpm), 1.0)
    T = system.period if system.period is not None else float(system.delays.max())
    if system.n_delay != 1 or abs(system.delays[0] - T) > 1e-9 * T:
        return None
    lay = _layout(system, 2)
    fmax = _oscillation_frequency_hz(model.closed_structure().A0)
    act = np.diff(lay.edges)[lay.active]
    return _auto_p(float(act.max()) if act.size else T, fmax, p_min)


def _rho_mu(model, speed_rpm, depth_m, method, order):
    from rotorlab.stability.lobes import _system_multipliers

    mu = _system_multipliers(model.system(float(speed_rpm), float(depth_m)), method, int(order),
                             dominant_only=True)
    return complex(mu[0])


def controlled_multiplier(model, speed_rpm: float, depth_m: float, tol: float = 1e-3,
                          method: str | None = None, order: int | None = None,
                          max_refinements: int = 6) -> dict:
    """Dominant multiplier with an a-posteriori error estimate of its modulus.

    Parameters
    ----------
    model : RegenerativeModel
        The cutting model.
    speed_rpm : float
        Spindle speed (rpm).
    depth_m : float
        Depth (width) of cut (m).
    tol : float
        Target absolute error of ``|mu|`` (-), > 0. The resolution is also raised while
        ``| |mu| - 1 |`` is smaller than the estimate (verdict undecided).
    method : {"spectral", "sd1", "sd0", "fd1"}, optional
        Default: "spectral" where the monodromy collocation applies, else "sd1".
    order : int, optional
        Starting resolution (default: automatic for spectral, m = 60 for the step methods).
    max_refinements : int
        Resolution increases before giving up (then ``converged`` is False).

    Returns
    -------
    dict
        ``multiplier`` (complex, finest resolution), ``modulus_error`` (-), ``method``,
        ``order`` (finest), ``converged`` (estimate <= tol and verdict decided).

    Examples
    --------
    >>> from rotorlab.stability.benchmark_models import insperger_benchmark
    >>> r = controlled_multiplier(insperger_benchmark(0.05), 10000.0, 1e-3)
    >>> bool(abs(r["multiplier"]) < 1 and r["modulus_error"] < 1e-3)
    True
    """
    if not (np.isfinite(tol) and tol > 0):
        raise ParameterError(message("The tolerance 'tol'", "a number > 0", tol,
                                     "give e.g. tol = 1e-3."))
    if method is None:
        p0 = auto_order(model, speed_rpm)
        method = "spectral" if p0 is not None else "sd1"
        if order is None:
            order = p0 if p0 is not None else 60
    elif order is None:
        order = (auto_order(model, speed_rpm) or 12) if method == "spectral" else 60
    o1 = int(order)
    mu1 = _rho_mu(model, speed_rpm, depth_m, method, o1)
    err = np.inf
    for _ in range(max_refinements):
        o2 = second_order(method, o1)
        if method == "spectral" and o2 > P_MAX:
            break
        mu2 = _rho_mu(model, speed_rpm, depth_m, method, o2)
        err = abs(abs(mu2) - abs(mu1)) * richardson_factor(method)
        o1, mu1 = o2, mu2
        if err <= tol and abs(abs(mu1) - 1.0) > err:
            return {"multiplier": mu1, "modulus_error": float(err), "method": method,
                    "order": o1, "converged": True}
    return {"multiplier": mu1, "modulus_error": float(err), "method": method, "order": o1,
            "converged": False}


def control_boundaries(make_evaluator, found, orders, method: str, tol: float, depth_max: float,
                       rtol: float, refine: bool = True, max_levels: int = 6,
                       max_order: int | None = None):
    """Error estimate (and refinement) of every boundary found at the resolution ``orders``.

    Each boundary ``w_0`` is located again, by a bracketed Illinois search around ``w_0``, at
    the finer resolution ``o' = second_order(o)``; the estimate of the finer value is
    ``e = richardson_factor * |w' - w| / w'``. With ``refine`` this is repeated (``o'`` ->
    ``o''``...) until ``e <= tol`` or ``max_order``; a boundary whose estimate stays above
    ``tol`` is moved by ``e w`` to the safe side (down for an onset of chatter, direction
    +1; up for a return to stability, direction -1) and flagged.

    Parameters
    ----------
    make_evaluator : callable
        ``make_evaluator(speed_index, orders)`` -> evaluator ``ev(idx, w) -> (rho, mu)`` for
        the speeds ``speed_index`` (indices into the diagram's speeds) at those orders.
    found : list of list of (w, mu, direction)
        Boundaries per speed at ``orders`` (m, complex, +-1).
    orders : ndarray of int
        Resolution per speed of ``found``.
    method : str
        "spectral" or a step method (sets the refinement factor).
    tol : float
        Relative tolerance on each critical depth (-).
    depth_max : float
        Largest depth of the diagram (m).
    rtol : float
        Root-finding tolerance (-).
    refine, max_levels, max_order
        Refinement switch, number of resolution levels and the largest order.

    Returns
    -------
    found : list of list of (w, mu, direction)
        Refined boundaries (safe side where not within ``tol``).
    error : list of list of float
        Relative error estimates (-) (``inf``: the boundary vanished at the finer resolution).
    ok : list of list of bool
        Estimate within ``tol``.
    orders : ndarray of int
        Finest resolution used per speed.
    """
    from rotorlab.stability.lobes import _illinois

    orders0 = np.array(orders, int)
    if max_order is None:
        # spectral: P_MAX, or twice the starting order on long pieces (many vibration cycles)
        max_order = np.maximum(P_MAX, 2 * orders0) if method == "spectral" else 4 * orders0
    max_order = np.broadcast_to(np.asarray(max_order, int), orders0.shape)
    items = [(i, b) for i, v in enumerate(found) for b in range(len(v))]
    W = np.array([found[i][b][0] for i, b in items], float)
    MU = np.array([found[i][b][1] for i, b in items], complex)
    D = np.array([found[i][b][2] for i, b in items], int)
    S = np.array([i for i, _ in items], int)
    E = np.full(W.size, np.inf)
    orders = np.array(orders, int).copy()
    pending = np.ones(W.size, bool)
    rt = rtol
    for level in range(max_levels if refine else 1):
        if not pending.any():
            break
        sp = np.unique(S[pending])
        new = np.array([second_order(method, int(o)) for o in orders[sp]])
        if np.all(new > max_order[sp]) and level > 0:
            break
        new = np.minimum(new, max_order[sp])
        ev = make_evaluator(sp, new)
        loc = np.searchsorted(sp, S)          # local speed index of each boundary
        k = np.nonzero(pending)[0]
        k = k[orders[S[k]] < new[loc[k]]]
        if k.size == 0:
            break
        # secant step at the finer order from w0 and w0 (1 + d): two evaluations; accepted
        # where it moves the root by less than tol / 2 with the slope sign of the boundary
        # (log rho is smooth and nearly linear there), else the bracketed search below
        w0 = W[k]
        ds = np.maximum(tol, 1e-3)
        wa, wb = w0, w0 * (1 + ds)
        ra, ma = ev(loc[k], wa)
        rb, mb = ev(loc[k], wb)
        fa, fb = np.log(np.maximum(ra, 1e-300)), np.log(np.maximum(rb, 1e-300))
        with np.errstate(divide="ignore", invalid="ignore"):
            slope = (fb - fa) / (wb - wa)
            w1 = wa - fa / slope
            e1 = richardson_factor(method) * np.abs(w1 - w0) / w1
        acc = np.isfinite(w1) & (np.sign(slope) == D[k]) & (e1 <= tol / 2) & (w1 > 0)
        if acc.any():
            ka = k[acc]
            W[ka], E[ka] = w1[acc], e1[acc]
            # the multiplier at w1: linear interpolation of the same (dominant) branch
            t = ((w1 - wa) / (wb - wa))[acc]
            same = np.abs(mb[acc] - ma[acc]) < 0.05 * np.abs(ma[acc])
            MU[ka] = np.where(same, ma[acc] + t * (mb[acc] - ma[acc]),
                              np.where(np.abs(fa[acc]) < np.abs(fb[acc]), ma[acc], mb[acc]))
            pending[ka] = False
        k = k[~acc]
        if k.size == 0:
            orders[sp] = np.maximum(orders[sp], new)
            continue
        w0 = W[k]
        # brackets stay between the midpoints to the neighbouring boundaries of the same speed
        lim_lo, lim_hi = _neighbour_limits(S, W, k, depth_max)
        delta = np.clip(np.maximum(2 * tol, 2 * np.where(np.isfinite(E[k]), E[k], 0.0)), 1e-4, 0.5)
        lo = np.maximum(w0 * (1 - delta), lim_lo)
        hi = np.minimum(w0 * (1 + delta), lim_hi)
        flo = np.log(np.maximum(ev(loc[k], lo)[0], 1e-300))
        fhi = np.log(np.maximum(ev(loc[k], hi)[0], 1e-300))
        for _ in range(3):          # widen brackets that show no sign change in the right sense
            bad = ~((np.sign(fhi) * D[k] > 0) & (np.sign(flo) * D[k] < 0))
            if not bad.any():
                break
            delta[bad] = np.minimum(3 * delta[bad], 0.9)
            lo[bad] = np.maximum(w0[bad] * (1 - delta[bad]), lim_lo[bad])
            hi[bad] = np.minimum(w0[bad] * (1 + delta[bad]), lim_hi[bad])
            flo[bad] = np.log(np.maximum(ev(loc[k[bad]], lo[bad])[0], 1e-300))
            fhi[bad] = np.log(np.maximum(ev(loc[k[bad]], hi[bad])[0], 1e-300))
        good = (np.sign(fhi) * D[k] > 0) & (np.sign(flo) * D[k] < 0)
        lost = k[~good]
        E[lost] = np.inf
        pending[lost] = False
        kg = k[good]
        if kg.size:
            root, mu = _illinois(ev, loc[kg], lo[good], hi[good], flo[good], fhi[good], rt, depth_max)
            E[kg] = richardson_factor(method) * np.abs(root - W[kg]) / root
            W[kg], MU[kg] = root, mu
            pending[kg[E[kg] <= tol]] = False
        orders[sp] = np.maximum(orders[sp], new)
    ok = E <= tol
    unsafe = ~ok & np.isfinite(E)
    W[unsafe] = W[unsafe] * (1 - D[unsafe] * np.minimum(E[unsafe], 0.99))
    out = [[] for _ in found]
    err = [[] for _ in found]
    okl = [[] for _ in found]
    for j, (i, _b) in enumerate(items):
        out[i].append((W[j], MU[j], D[j]))
        err[i].append(float(E[j]))
        okl[i].append(bool(ok[j]))
    return out, err, okl, orders


def _neighbour_limits(S, W, k, depth_max):
    """Bracket limits of boundaries ``k``: midpoints to the neighbours at the same speed (m)."""
    lim_lo = np.full(k.size, depth_max * 1e-9)
    lim_hi = np.full(k.size, depth_max * (1 + 1e-9))
    for j, kk in enumerate(k):
        same = np.nonzero((S == S[kk]) & (np.arange(S.size) != kk))[0]
        below = W[same][W[same] < W[kk]]
        above = W[same][W[same] > W[kk]]
        if below.size:
            lim_lo[j] = 0.5 * (W[kk] + below.max())
        if above.size:
            lim_hi[j] = 0.5 * (W[kk] + above.min())
    return lim_lo, lim_hi
