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
