"""Closed-loop stability of the delay system with a controller (thesis sec. 8.5.3, Figure 8.8).

Stationary bar without bore errors: exact, in the frequency domain. The bar, the
actuator/sensor loop and the rank-one cutting force ``F = b f c^T (d(t - T) - d(t))`` give the
characteristic function

    Delta(s) = (1 + C(s) F_bp(s) G_sa(s)) * (1 + b (1 - e^{-sT}) c^T G_cl(s) f),
    G_cl = G_ff - G_fa C F_bp G_sf / (1 + C F_bp G_sa),

(``G`` the bar's receptances, eq 8.4). Its zeros are the closed-loop characteristic roots;
its poles in the right half plane are those of the controller (``P``). By the argument
principle the number of unstable roots is ``Z = P - (arg change of Delta(i w), w: -inf..inf)
/ 2 pi`` (:func:`sb_stability`). The fractional power ``(i w)^lam`` enters exactly (principal
branch), so no Oustaloup error is involved. The same function gives the critical depth at the
speed (D-subdivision: ``b = -1 / ((1 - e^{-i w T}) L(i w))`` real and positive).

Time-periodic cases (rotating bar, bore errors): the stability engine's multipliers
(:func:`periodic_stability`, spectral collocation of the monodromy with the rational controller,
Oustaloup for ``s^lam``; the collocation order follows the oscillation frequencies and the
operator's memory is checked before it is built, :mod:`rotorlab.stability.spectral`).
"""

from __future__ import annotations

import numpy as np

from rotorlab.machining.boring_control.plant import BarPlant, Controller

__all__ = ["SBStability", "sb_stability", "periodic_stability", "frequency_grid"]


def frequency_grid(T: float, f_max_hz: float = 2.0e4, per_lobe: int = 40) -> np.ndarray:
    """Grid (rad/s) on (0, 2 pi f_max] fine enough for the delay phase (``per_lobe`` per 1/T)."""
    df = 1.0 / (per_lobe * T)
    f_lin = np.arange(df, min(f_max_hz, 3000.0), df)
    f_log = np.geomspace(3000.0, max(f_max_hz, 3001.0), 600) if f_max_hz > 3000.0 else np.zeros(0)
    return 2 * np.pi * np.unique(np.concatenate([f_lin, f_log]))


class SBStability:
    """Exact stability test of the stationary bar at one speed, reusable over controllers/depths.

    The bar's receptances on the frequency grid are computed once (:meth:`BarPlant.blocks`);
    each call then costs a few vector operations.

    Parameters
    ----------
    plant : BarPlant
    speed_rpm : float
        Spindle speed (rpm).
    w : ndarray, optional
        Frequency grid (rad/s); default :func:`frequency_grid` with 80 points per 1/T.
    """

    def __init__(self, plant: BarPlant, speed_rpm: float, w: np.ndarray | None = None):
        self.plant = plant
        self.T = 60.0 / float(speed_rpm)
        self.w = frequency_grid(self.T, per_lobe=80) if w is None else np.asarray(w, float)
        self.bl = plant.blocks(self.w)
        self.delay = 1 - np.exp(-1j * self.w * self.T)
        self.fc = np.einsum("i,kij,j->k", plant.chip, self.bl["ff"], plant.force)
        self.ca = self.bl["fa"] @ plant.chip
        self.sf = self.bl["sf"] @ plant.force

    def __call__(self, ctrl: Controller | None, depth: float) -> dict:
        """Stability at ``depth`` (m) with ``ctrl`` (see :func:`sb_stability` for the keys)."""
        w = self.w
        Ct = np.zeros(w.size, complex) if ctrl is None else ctrl.response(w)
        loop = 1.0 + Ct * self.bl["sa"]
        L = self.fc - self.ca * self.sf * Ct / loop
        g = 1.0 + depth * self.delay * L
        D = loop * g
        z = np.concatenate([[D[0]], D])
        steps = np.angle(z[1:] / z[:-1])
        wind = 2.0 * float(np.sum(steps))
        P = 0 if ctrl is None else ctrl.rhp_poles()
        Z = int(round(P - wind / (2 * np.pi)))
        with np.errstate(divide="ignore", invalid="ignore"):
            q = -1.0 / (self.delay * L)
        cross = np.nonzero((np.sign(q.imag[:-1]) != np.sign(q.imag[1:])) & (q.real[:-1] > 0)
                           & (q.real[1:] > 0))[0]
        bcrit, fcrit = float("inf"), float("nan")
        if cross.size:
            u = q.imag[cross] / (q.imag[cross] - q.imag[cross + 1])
            bc = q.real[cross] + u * (q.real[cross + 1] - q.real[cross])
            fc = (w[cross] + u * (w[cross + 1] - w[cross])) / (2 * np.pi)
            ok = np.isfinite(bc) & (bc > 0)
            if ok.any():
                j = int(np.argmin(np.where(ok, bc, np.inf)))
                bcrit, fcrit = float(bc[j]), float(fc[j])
        lz = np.concatenate([[loop[0]], loop])
        alone = int(round(P - 2.0 * float(np.sum(np.angle(lz[1:] / lz[:-1]))) / (2 * np.pi)))
        return {"stable": Z == 0, "n_unstable": Z, "controller_alone_unstable_roots": alone,
                "critical_depth_m": bcrit, "depth_margin": bcrit / depth if depth > 0 else float("inf"),
                "chatter_frequency_hz": fcrit, "max_phase_step_rad": float(np.max(np.abs(steps)))}


def sb_stability(plant: BarPlant, ctrl: Controller | None, speed_rpm: float, depth: float,
                 w: np.ndarray | None = None) -> dict:
    """Exact stability of the stationary-bar delay system (constant coefficients).

    Parameters
    ----------
    plant : BarPlant
    ctrl : Controller or None
        ``None``: open loop.
    speed_rpm : float
        Spindle speed (rpm).
    depth : float
        Depth (width) of cut (m).
    w : ndarray, optional
        Frequency grid (rad/s); default :func:`frequency_grid` (80 points per 1/T).

    Returns
    -------
    dict
        ``stable`` (bool), ``n_unstable`` (roots in the right half plane), ``critical_depth_m``
        at this speed (smallest depth where a root crosses, inf if none), ``depth_margin``
        (critical / depth), ``chatter_frequency_hz``, ``controller_alone_unstable_roots`` (the
        bar with the controller, no cut) and ``max_phase_step_rad`` (grid check, < pi needed).
    """
    return SBStability(plant, speed_rpm, w)(ctrl, depth)


def periodic_stability(spec, ctrl: Controller | None, speed_rpm: float, depth: float,
                       order: int | None = None) -> dict:
    """Spectral radius of the monodromy of a time-periodic boring model with the controller.

    Parameters
    ----------
    spec : rotorlab.machining.spec.BoringSpec
        Rotating bar and/or bore error (its own ``controller`` field is ignored).
    ctrl : Controller or None
    speed_rpm, depth : float
        rpm, m.
    order : int, optional
        Collocation intervals (default: 6 per cycle of twice the bar frequency + 4).

    Returns
    -------
    dict
        ``spectral_radius``, ``stable`` and the ``method``.
    """
    from rotorlab.machining.boring import boring_model
    from rotorlab.stability import RegenerativeModel
    from rotorlab.stability.lobes import multipliers

    m0 = boring_model(spec.replace(controller=None))
    model = RegenerativeModel(m0.structure, m0.H_fn, m0.delays_fn, m0.period_fn,
                              controller=None if ctrl is None else ctrl.engine_controller(),
                              name=m0.name, depth_offset_fn=m0.depth_offset_fn)
    if model.period_fn is None:
        model = RegenerativeModel(model.structure, model.H_fn, model.delays_fn, lambda n: 60.0 / n,
                                  controller=model.controller, name=model.name)
    if order is None:
        # resolve the bar's mode (and its shift by the spin) six times per cycle: the
        # controller's fast, well-damped poles need no nodes (see stability.lobes)
        from rotorlab.machining.boring import _modal_parameters

        f0 = _modal_parameters(spec)[0]
        order = int(np.ceil(6.0 * (60.0 / speed_rpm) * 2.0 * f0)) + 4
    mu = multipliers(model, speed_rpm, depth, method="spectral", order=order)
    rho = float(np.abs(mu[0]))
    return {"spectral_radius": rho, "stable": rho < 1.0, "method": "spectral collocation (monodromy)"}
