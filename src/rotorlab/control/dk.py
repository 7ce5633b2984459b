"""mu-synthesis by D-K iteration (thesis eq. 5.6-5.10) and controller order reduction.

The generalised plant ``P`` has inputs ``[w_Delta; w_perf; u]`` and outputs
``[z_Delta; z_perf; y]``; ``blocks`` lists the uncertainty blocks **and, last, the
performance block** (full complex, ``Block("complex", (n_wperf, n_zperf))``), so that
``mu(F_l(P, K)) < 1`` is robust performance (eq. 5.6).

Iteration (Gu et al. 2005, thesis sec. 5.3):

1. ``D = I``; K-step: verified H-infinity synthesis :func:`rotorlab.control.hinf.hinf_syn`;
2. D-step: on a frequency grid, the AB13MD scalings ``d_i(omega)`` of the closed loop
   (normalised to 1 on the performance block);
3. fit each ``d_i`` by a stable, minimum-phase rational function (:func:`fit_dscale`: a
   product of first-order lead/lag factors with positive corners, least squares on
   ``log |d|``), absorb ``D(s)`` and ``D(s)^-1`` into the plant, go to 1;
4. stop when the peak mu upper bound improves by less than ``tol`` (relative) or after
   ``max_iter``; the best controller is kept and the history of peak mu is returned.

Real parametric uncertainty: the synthesis treats every block as **complex**, which is
conservative for real parameters (no D,G-K iteration here). :func:`real_vs_complex` measures
how conservative: complex mu, mixed real mu (AB13MD with real scalars) and the worst case of
a gridded real-parameter sweep (destabilising scale found by bisection along each grid
direction) for the robust-stability channel.

Order reduction: :func:`reduce_controller` (square-root balanced truncation of the stable
part, python-control ``balred``; unstable controller modes are kept) with a closed-loop
check -- stability and the peak (mu or H-infinity) on the grid.

References
----------
Gu, D.-W., Petkov, P. H., Konstantinov, M. M. (2005). Robust Control Design with MATLAB.
Springer, ch. 3-4.
Balas, G. J., Doyle, J. C., Glover, K., Packard, A., Smith, R. (1993). mu-Analysis and
Synthesis Toolbox. MUSYN / The MathWorks.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from rotorlab.control import hinf, lti
from rotorlab.control.mu import Block, mu_upper
from rotorlab.core.errors import ConvergenceError, ParameterError, UnstableError, message

__all__ = ["DKResult", "ReducedController", "assert_family_stable", "dk_iteration", "fit_dscale",
           "input_uncertain_plant", "real_vs_complex", "reduce_controller", "uncertain_mass_spring"]


def fit_dscale(omega, dmag, order: int = 2):
    """Stable minimum-phase SISO fit ``d(s) = k prod_j (s + z_j)/(s + p_j)`` of |d(j omega)|.

    Parameters
    ----------
    omega : ndarray of shape (n,)
        Frequencies (rad/s).
    dmag : ndarray of shape (n,)
        Magnitudes (> 0) to fit.
    order : int
        Number of first-order factors (0 = constant).

    Returns
    -------
    control.StateSpace
        Stable, minimum-phase, bi-proper (its inverse is stable too).

    Examples
    --------
    >>> import numpy as np, control
    >>> w = np.logspace(-1, 2, 50)
    >>> d = np.abs(10 * (1j * w + 1) / (1j * w + 10))
    >>> fit = fit_dscale(w, d, order=1)
    >>> bool(np.max(np.abs(np.log(np.abs(fit(1j * w)) / d))) < 1e-3)
    True
    """
    from scipy.optimize import least_squares

    import control

    w = np.asarray(omega, float)
    d = np.asarray(dmag, float)
    if np.any(~np.isfinite(d)) or np.any(d <= 0):
        raise ParameterError(message("The D-scale magnitudes", "finite and > 0", "zeros/NaN",
                                     "check the mu computation."))
    ld = np.log(d)
    if order == 0:
        return control.ss([], [], [], [[float(np.exp(np.median(ld)))]])
    corners = np.exp(np.linspace(np.log(w.min()), np.log(w.max()), order + 2)[1:-1])
    x0 = np.concatenate([[np.median(ld)], np.log(corners), np.log(corners) + 1e-3])

    def model(x, ww):
        lk, lz, lp = x[0], x[1:1 + order], x[1 + order:]
        s = 1j * ww[:, None]
        return lk + np.sum(np.log(np.abs(s + np.exp(lz))) - np.log(np.abs(s + np.exp(lp))), axis=1)

    lo = np.concatenate([[-50], np.full(2 * order, np.log(w.min()) - 3)])
    hi = np.concatenate([[50], np.full(2 * order, np.log(w.max()) + 3)])
    x0 = np.clip(x0, lo + 1e-9, hi - 1e-9)
    res = least_squares(lambda x: model(x, w) - ld, x0, bounds=(lo, hi))
    x = res.x
    k, z, p = np.exp(x[0]), np.exp(x[1:1 + order]), np.exp(x[1 + order:])
    tf = control.tf([k], [1])
    for zj, pj in zip(z, p, strict=True):
        tf = tf * control.tf([1, zj], [1, pj])
    return lti.as_ss(control.tf2ss(tf))


@dataclass
class DKResult:
    """D-K iteration outcome.

    Attributes
    ----------
    controller : control.StateSpace
        Best controller (positive interconnection ``u = K y`` with ``P``).
    peak_mu : float
        Peak mu upper bound of ``F_l(P, controller)`` on the grid.
    history : list of float
        Peak mu upper bound after each K-step (index 0: plain H-infinity, D = I).
    gammas : list of float
        H-infinity level of each K-step on the scaled plant.
    omega : ndarray
        Frequency grid (rad/s).
    mu_upper : ndarray
        mu upper bound of the best closed loop on ``omega``.
    stop_reason : str
    """

    controller: object
    peak_mu: float
    history: list = field(default_factory=list)
    gammas: list = field(default_factory=list)
    omega: np.ndarray = None
    mu_upper: np.ndarray = None
    stop_reason: str = ""
    elapsed_s: float = 0.0

    @property
    def robust_performance(self) -> bool:
        """True when the peak mu upper bound is below 1 (eq. 5.6)."""
        return self.peak_mu < 1.0

    def summary(self) -> dict:
        return {"peak_mu": self.peak_mu, "robust_performance": self.robust_performance, "history": [float(h) for h in self.history],
                "gammas": [float(g) for g in self.gammas], "stop_reason": self.stop_reason,
                "controller_order": int(self.controller.nstates), "elapsed_s": self.elapsed_s}


def _mu_curve(cl, blocks, w):
    H = lti.freq_response(cl, w)
    sizes = [max(Block(*b).shape) if not isinstance(b, Block) else max(b.shape) for b in blocks]
    so = np.cumsum([0] + sizes)
    up = np.zeros(w.size)
    ds = np.ones((len(blocks), w.size))
    for k in range(w.size):
        up[k], d, _ = mu_upper(H[k], blocks)
        dn = np.array([d[so[i]] for i in range(len(blocks))])
        ds[:, k] = dn / dn[-1]
    return up, ds


def _scaled_plant(P, blocks, dfits, nmeas, ncon):
    """diag(D(s), I) P diag(D(s)^-1, I) with D(s) = diag(d_i(s) I)."""
    import control

    outs, ins = [], []
    for b, d in zip(blocks, dfits, strict=True):
        m, n = b.shape                 # Delta_i: n (z) -> m (w)
        dinv = control.ss(np.asarray(d.A), np.asarray(d.B), *[np.asarray(x) for x in (d.C, d.D)])
        dinv = lti.as_ss(1 / control.ss2tf(dinv)) if d.nstates else control.ss([], [], [], 1 / d.D)
        for _ in range(n):
            outs.append(d)
        for _ in range(m):
            ins.append(dinv)
    outs += [control.ss([], [], [], [[1.0]])] * nmeas
    ins += [control.ss([], [], [], [[1.0]])] * ncon
    Dout = control.append(*outs)
    Din = control.append(*ins)
    return lti.as_ss(Dout * P * Din)



def k_step(P, Pd, nmeas: int, ncon: int, hinf_kw: dict):
    """The K-step of a D-K / D,G-K iteration: H-infinity synthesis on the scaled plant ``Pd``.

    Returns ``(result, closed_loop, reason)``: the synthesis result and the closed loop with
    the unscaled plant ``P``, or ``(None, None, reason)`` when the synthesis fails or its
    controller does not stabilise ``P`` (the iteration then stops with that reason).
    """
    try:
        r = hinf.hinf_syn(Pd, nmeas, ncon, **hinf_kw)
    except (ConvergenceError, ParameterError) as exc:
        return None, None, f"K-step failed: {str(exc).splitlines()[0]}"
    cl = lti.closed_loop(P, r.controller, nmeas, ncon)
    if not lti.is_stable(cl):
        return None, None, "K-step controller does not stabilise the unscaled plant"
    return r, cl, None


def dk_iteration(P, nmeas: int, ncon: int, blocks, omega=None, max_iter: int = 5,
                 d_order: int = 2, tol: float = 0.005, hinf_kw: dict | None = None,
                 total_timeout: float = 300.0) -> DKResult:
    """mu-synthesis by D-K iteration with complex D-scales.

    Parameters
    ----------
    P : control.StateSpace
        Generalised plant ``[w_Delta; w_perf; u] -> [z_Delta; z_perf; y]``.
    nmeas, ncon : int
        Numbers of measurements and controls.
    blocks : list of Block
        Uncertainty blocks, then the performance block (all treated as complex; real
        parameters give a conservative design -- see :func:`real_vs_complex`).
    omega : array_like, optional
        Grid for the D-step (rad/s); default 80 points from :func:`lti.default_grid`.
    max_iter : int
        Maximum number of D-K iterations after the initial H-infinity design.
    d_order : int
        Order of each fitted D-scale.
    tol : float
        Stop when the peak mu improves by less than this fraction.
    hinf_kw : dict, optional
        Options for :func:`rotorlab.control.hinf.hinf_syn`.
    total_timeout : float
        Deadline (s).

    Returns
    -------
    DKResult
    """
    t0 = time.perf_counter()
    P = lti.as_ss(P, "P")
    blocks = [b if isinstance(b, Block) else Block(*b) for b in blocks]
    cblocks = [Block("complex", b.shape) for b in blocks]
    nz = sum(b.shape[1] for b in blocks)
    nw = sum(b.shape[0] for b in blocks)
    if (P.noutputs - nmeas, P.ninputs - ncon) != (nz, nw):
        raise ParameterError(message("The block structure", f"{P.noutputs - nmeas} z and "
                                     f"{P.ninputs - ncon} w channels (plant)", f"{nz} z, {nw} w",
                                     "include the performance block last."))
    hinf_kw = dict(hinf_kw or {})
    w = lti.default_grid(P, n=80) if omega is None else np.asarray(omega, float)
    res = hinf.hinf_syn(P, nmeas, ncon, **hinf_kw)
    K = res.controller
    cl = lti.closed_loop(P, K, nmeas, ncon)
    up, ds = _mu_curve(cl, cblocks, w)
    best = (float(up.max()), K, up)
    history, gammas = [best[0]], [res.gamma]
    reason = "max_iter reached"
    for _ in range(max_iter):
        if time.perf_counter() - t0 > total_timeout:
            reason = "deadline"
            break
        fits = []
        for i in range(len(blocks)):
            fits.append(fit_dscale(w, ds[i], order=d_order if i < len(blocks) - 1 else 0))
        Pd = _scaled_plant(P, cblocks, fits, nmeas, ncon)
        r, cl, reason = k_step(P, Pd, nmeas, ncon, hinf_kw)
        if reason is not None:
            break
        Kn = r.controller
        up, ds = _mu_curve(cl, cblocks, w)
        history.append(float(up.max()))
        gammas.append(r.gamma)
        if up.max() < best[0] * (1 - tol):
            best = (float(up.max()), Kn, up)
        else:
            if up.max() < best[0]:
                best = (float(up.max()), Kn, up)
            reason = "no further improvement"
            break
    return DKResult(best[1], best[0], history, gammas, w, best[2], reason,
                    time.perf_counter() - t0)


@dataclass(frozen=True)
class ReducedController:
    """Reduced controller and the closed-loop check.

    Attributes
    ----------
    controller : control.StateSpace
    order_full, order : int
    peak_full, peak : float
        Peak mu upper bound (if blocks were given) or H-infinity norm of the closed loop.
    stable : bool
        Closed loop with the reduced controller stable.
    """

    controller: object
    order_full: int
    order: int
    peak_full: float
    peak: float
    stable: bool


def reduce_controller(K, order: int, P, nmeas: int, ncon: int, blocks=None, omega=None,
                      max_increase: float = 0.1) -> ReducedController:
    """Balanced truncation of ``K`` to ``order`` states, checked in closed loop.

    Raises
    ------
    UnstableError
        If the reduced controller destabilises ``F_l(P, K)``.
    ConvergenceError
        If the peak (mu or H-infinity) grows by more than ``max_increase`` (relative).
    """
    import control

    K = lti.as_ss(K, "K")
    P = lti.as_ss(P, "P")
    if not (0 < order <= K.nstates):
        raise ParameterError(message("'order'", f"in 1..{K.nstates}", order, "pick a smaller order."))
    Kr = lti.as_ss(control.balred(K, order, method="truncate")) if order < K.nstates else K

    def peak_of(Kx):
        cl = lti.closed_loop(P, Kx, nmeas, ncon)
        if not lti.is_stable(cl):
            return False, np.inf
        if blocks is None:
            return True, lti.peak_gain(cl).peak
        w = lti.default_grid(cl, n=80) if omega is None else omega
        cb = [Block("complex", (b if isinstance(b, Block) else Block(*b)).shape) for b in blocks]
        return True, float(_mu_curve(cl, cb, w)[0].max())

    _, pf = peak_of(K)
    st, pr = peak_of(Kr)
    if not st:
        raise UnstableError(message(f"The closed loop with the order-{order} controller", "stable",
                                    "unstable", "keep more states."))
    if pr > pf * (1 + max_increase):
        raise ConvergenceError(message(f"The closed-loop peak with the order-{order} controller",
                                       f"within {max_increase:.0%} of the full controller's {pf:.4g}",
                                       f"{pr:.4g}", "keep more states or raise max_increase."))
    return ReducedController(Kr, K.nstates, Kr.nstates, pf, pr, st)


def real_vs_complex(N, n_real: int, omega=None, n_grid: int = 9, alpha_max: float = 100.0,
                    rtol: float = 2e-3) -> dict:
    """Conservatism of complex mu for real scalar parameters (robust-stability channel).

    ``N`` is the closed loop seen by the uncertainty, its first ``n_real`` inputs/outputs are
    the channels of real scalars ``delta_i`` (``w_i = delta_i z_i``), normalised so that
    ``|delta_i| <= 1`` is the design range.  Both peaks are certified over all frequencies
    (:func:`rotorlab.control.mu_peak.mu_peak`), so a narrow real-mu peak between grid points
    cannot be missed; the sweep is frequency-free
    (:func:`rotorlab.control.mu_peak.real_stability_margin`).

    Returns
    -------
    dict
        ``mu_complex`` (certified peak, all blocks complex), ``mu_mixed`` (certified peak with
        real scalars), ``mu_sweep`` (1 / smallest destabilising real perturbation found -- a
        lower bound of real mu), ``omega_cross`` (rad/s, where that perturbation puts a pole
        on the axis), ``ratio_complex_to_sweep``.

    Raises
    ------
    ConvergenceError
        If the sweep's lower bound exceeds the mixed upper bound (an upper bound below its
        lower bound is a numerical failure, never a result).
    """
    import control
    from rotorlab.control.mu_peak import mu_peak, real_stability_margin

    N = lti.as_ss(N, "N")
    nr = n_real
    A = np.asarray(N.A, float)
    B1 = np.asarray(N.B, float)[:, :nr]
    C1 = np.asarray(N.C, float)[:nr]
    D11 = np.asarray(N.D, float)[:nr, :nr]
    M11 = lti.as_ss(control.ss(A, B1, C1, D11))
    w = lti.default_grid(M11, n=200) if omega is None else np.asarray(omega, float)
    rm = real_stability_margin(M11, nr, n_grid=n_grid, alpha_max=alpha_max)
    if np.isfinite(rm.omega_cross):
        w = np.unique(np.concatenate([w, [rm.omega_cross]]))
    pc = mu_peak(M11, [Block("complex", 1)] * nr, omega=w, rtol=rtol)
    pm = mu_peak(M11, [Block("real", 1)] * nr, omega=w, rtol=rtol)
    mc, mm, ms = pc.peak, pm.peak, rm.mu_lower
    if ms > mm * (1 + 1e-6) + 1e-12:
        raise ConvergenceError(message("Real mu", "sweep lower bound <= certified upper bound",
                                       f"lower {ms:.6g} > upper {mm:.6g}",
                                       "report this system: the upper-bound computation failed."))
    return {"mu_complex": float(mc), "mu_mixed": float(mm), "mu_sweep": float(ms),
            "omega_cross": float(rm.omega_cross), "omega_peak_mixed": float(pm.omega_peak),
            "ratio_complex_to_sweep": float(mc / ms) if ms > 0 else float("inf")}


def assert_family_stable(N, n_real: int, n_grid: int = 9) -> None:
    """Raise UnstableError if some real ``|delta_i| <= 1`` destabilises ``F_u(N, diag(delta))``.

    ``N`` (the open or closed loop seen by real scalar parameters in its first ``n_real``
    channels) must be stable for ``delta = 0``; the grid of the unit cube is checked.
    """
    import itertools

    N = lti.as_ss(N, "N")
    if not lti.is_stable(N):
        raise UnstableError(message("The nominal system (delta = 0)", "stable", "unstable",
                                    "stabilise the nominal loop first."))
    A = np.asarray(N.A, float)
    B1 = np.asarray(N.B, float)[:, :n_real]
    C1 = np.asarray(N.C, float)[:n_real]
    D11 = np.asarray(N.D, float)[:n_real, :n_real]
    for delta in itertools.product(np.linspace(-1, 1, n_grid), repeat=n_real):
        Dl = np.diag(delta)
        Acl = A + B1 @ Dl @ np.linalg.solve(np.eye(n_real) - D11 @ Dl, C1)
        pr = float(np.max(np.linalg.eigvals(Acl).real))
        if pr >= 0:
            raise UnstableError(message(
                "Every system in the uncertainty range", "stable",
                f"an unstable member at delta = {np.round(delta, 3).tolist()} (pole real part {pr:.3g})",
                "narrow the parameter range or design a robust controller for it (dk_iteration)."))


def uncertain_mass_spring(m: float = 1.0, c: float = 0.4, k: float = 100.0,
                          k_range: float = 0.4, wp: float = 1.0, wu: float = 0.05,
                          wn: float = 0.05, wb: float = 3.0):
    """Generalised plant of a mass-spring-damper with uncertain stiffness ``k (1 + k_range delta)``.

    Inputs ``[w_delta, d (force, N), n (sensor noise), u (N)]``, outputs
    ``[z_delta, e = Wp(s) q, wu u, y = q + wn n]``; ``Wp = wp wb / (s + wb)`` (m^-1), so the
    performance asks for small low-frequency displacement under force disturbances.
    Blocks: ``[Block("complex", 1), Block("complex", (2, 2))]``.

    Parameters
    ----------
    m : float
        Mass (kg).
    c : float
        Damping (N s/m).
    k : float
        Nominal stiffness (N/m).
    k_range : float
        Relative stiffness uncertainty (-).
    wp, wu, wn, wb : float
        Performance gain (-), control weight (1/N), noise level (m), weight corner (rad/s).
    """
    import control

    # states [q, qd, xw]
    A = np.array([[0, 1, 0], [-k / m, -c / m, 0], [wp * wb, 0, -wb]], float)  # xw' = wb (wp q - xw)
    Bw = np.array([[0], [-k * k_range / m], [0]])
    Bd = np.array([[0], [1 / m], [0]])
    Bn = np.zeros((3, 1))
    Bu = np.array([[0], [1 / m], [0]])
    B = np.hstack([Bw, Bd, Bn, Bu])
    C = np.array([[1, 0, 0], [0, 0, 1], [0, 0, 0], [1, 0, 0]], float)
    D = np.zeros((4, 4))
    D[2, 3] = wu
    D[3, 2] = wn
    return control.ss(A, B, C, D)


def input_uncertain_plant(G, WI, Wp, Wu: float, Wn: float):
    """Generalised plant for input multiplicative uncertainty and input-disturbance rejection.

    ``y = G (u + w_Delta + d)``; outputs ``[z_Delta = WI u; e = Wp y; Wu u; y_m = y + Wn n]``;
    inputs ``[w_Delta (nu); d (nu); n (ny); u (nu)]``. Blocks for :func:`dk_iteration`:
    ``[Block("complex", nu), Block("complex", (nu + ny, ny + nu))]``.

    Parameters
    ----------
    G : LTI
        Plant (e.g. a reduced rotor model, m/N).
    WI : LTI or float
        Relative input-uncertainty weight (-), applied to every input.
    Wp : LTI or float
        Performance weight on the outputs (1/m), applied to every output.
    Wu : float
        Control weight (1/N).
    Wn : float
        Sensor noise level (m).
    """
    from scipy.linalg import block_diag

    import control

    G = lti.as_ss(G, "G")
    ny, nu = G.noutputs, G.ninputs
    WI = lti.as_ss(WI, "WI")
    Wp = lti.as_ss(Wp, "Wp")
    WI = control.append(*([WI] * nu)) if WI.ninputs == 1 and nu > 1 else WI
    Wp = control.append(*([Wp] * ny)) if Wp.ninputs == 1 and ny > 1 else Wp
    A, B, C, D = (np.asarray(getattr(G, k), float) for k in "ABCD")
    Ai, Bi, Ci, Di = (np.asarray(getattr(WI, k), float) for k in "ABCD")
    Ap, Bp, Cp, Dp = (np.asarray(getattr(Wp, k), float) for k in "ABCD")
    n, ni, npp = A.shape[0], Ai.shape[0], Ap.shape[0]
    N = n + ni + npp
    nin = nu + nu + ny + nu
    Af = block_diag(A, Ai, Ap) if N else np.zeros((0, 0))
    Af[n + ni:, :n] = Bp @ C
    Bf = np.zeros((N, nin))
    sl_w, sl_d, sl_n, sl_u = (slice(0, nu), slice(nu, 2 * nu), slice(2 * nu, 2 * nu + ny),
                              slice(2 * nu + ny, nin))
    for sl in (sl_w, sl_d, sl_u):
        Bf[:n, sl] = B
        Bf[n + ni:, sl] = Bp @ D
    Bf[n:n + ni, sl_u] = Bi
    nout = nu + ny + nu + ny
    Cf = np.zeros((nout, N))
    Df = np.zeros((nout, nin))
    Cf[:nu, n:n + ni] = Ci
    Df[:nu, sl_u] = Di
    Cf[nu:nu + ny, :n] = Dp @ C
    Cf[nu:nu + ny, n + ni:] = Cp
    for sl in (sl_w, sl_d, sl_u):
        Df[nu:nu + ny, sl] = Dp @ D
        Df[nu + ny + nu:, sl] = D
    Df[nu + ny:nu + ny + nu, sl_u] = Wu * np.eye(nu)
    Cf[nu + ny + nu:, :n] = C
    Df[nu + ny + nu:, sl_n] = Wn * np.eye(ny)
    return control.ss(Af, Bf, Cf, Df)
