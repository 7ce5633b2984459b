"""Controllers of the ball screw drive (thesis sec. 6.3): cascade P-PI, loop shaping, IGSLS, hybrid.

Every controller is returned as an *axis controller*: a ``control.StateSpace`` with inputs
``[r, x2, v1]`` (reference and measured carriage position, m; measured motor speed in
virtual units, m/s) and one output, the virtual motor force ``F1`` (N; the torque is
``F1 l / 2 pi``).  A hybrid controller is the parallel sum of two axis controllers.

Cascade P-PI (sec. 6.3.1, eq 6.20): ``F1 = (K_p2 + K_i/s) (K_p1' (r - x2) - v1)``.  The thesis
gives ``K_p1 = 12e6, K_p2 = 34000, K_i = 1000`` without units.  With ``K_p1`` as the outer
gain of eq 6.20 (1/s) the loop would cross over near 8 kHz, so we read the thesis ``K_p1`` as
the position-loop *stiffness* ``K_p1' K_p2`` in virtual-force units (N/m): the cascade outer
gain is ``K_p1' = K_p1 / K_p2 = 353 1/s``, a usual value, and the loop crosses over near
30-40 Hz as the thesis's sensitivity plots show.

Loop shaping (sec. 6.3.2): Glover-McFarlane design (:func:`rotorlab.control.ncf.ncfsyn`) for
the non-collocated plant ``F1 -> x2`` with the pre-compensator ``W1 = k (2 s + 1)/(0.9 s +
0.1)`` (``k`` = 1e7 low gain, 1e8 high gain; the thesis calls ``k`` the loop-shaping factor);
the axis controller is ``F1 = K (r - x2)`` with ``K = -W1 Ks``.

IGSLS (sec. 6.3.3, eq 6.19): the loop-shaping controller is designed on the thesis's mass x
position grid in the **observer form** (Skogestad & Postlethwaite 2005, eq 9.90-9.91) of the
shaped plant ``G W1`` realised in *fixed physical coordinates* ``[x1, x2, x1', x2', x_W]``;
the observer and state-feedback gains ``H(m, c)``, ``Fo(m, c)`` are interpolated bilinearly
and combined with the plant matrices at the current (estimated) mass and position.  Because
the controller state is an estimate of the same physical state at every grid point, the
interpolation is meaningful; interpolating independently computed central controllers would
mix unrelated state coordinates.

References
----------
McFarlane, D., Glover, K. (1990). Robust Controller Design Using Normalized Coprime Factor
Plant Descriptions. Springer.
Skogestad, S., Postlethwaite, I. (2005). Multivariable Feedback Control, 2nd ed., sec. 9.4.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from rotorlab.control import lti, ncf, pid
from rotorlab.core.errors import ParameterError, UnstableError, message
from rotorlab.machining.ballscrew.model import BallScrewModel, ballscrew_model
from rotorlab.machining.ballscrew.spec import BallScrewControlSpec, BallScrewSpec

__all__ = ["AxisDesign", "ScheduledLoopShaping", "closed_loop", "design_loop_shaping",
           "design_ppi", "hybrid", "loop_gain", "loop_margins", "require_stable",
           "shaped_plant", "shaping_weight", "suppression_bands"]

#: Measured outputs of the plant used by the axis controllers: x2 and v1 (state indices).
_MEAS = (1, 2)


@dataclass(frozen=True)
class AxisDesign:
    """An axis controller and what is known about it.

    Attributes
    ----------
    name : str
        Label ("P-PI", "LSDP 1e7", "hybrid" ...).
    controller : control.StateSpace
        Inputs ``[r, x2, v1]`` (m, m, m/s), output ``F1`` (N).
    info : dict
        Design figures (gamma, margins ...), JSON-safe.
    """

    name: str
    controller: object
    info: dict = field(default_factory=dict)


def _ss(A, B, C, D):
    import control

    return control.ss(np.atleast_2d(A), np.atleast_2d(B), np.atleast_2d(C), np.atleast_2d(D))


def design_ppi(cspec: BallScrewControlSpec) -> AxisDesign:
    """Cascade P-PI axis controller (sec. 6.3.1) with the unit reading of the module docstring.

    Examples
    --------
    >>> d = design_ppi(BallScrewControlSpec())
    >>> round(d.info["kp1_outer_per_s"], 1)
    352.9
    """
    kp1 = cspec.kp_position / cspec.kp_velocity
    K = pid.cascade_ppi_ss(kp1, cspec.kp_velocity, cspec.ki_velocity)
    return AxisDesign("P-PI", lti.as_ss(K), {"kp1_outer_per_s": kp1,
                                             "kp2_N_s_per_m": cspec.kp_velocity,
                                             "ki_N_per_m": cspec.ki_velocity})


def shaping_weight(cspec: BallScrewControlSpec, gain: float | None = None):
    """Pre-compensator ``W1 = k (2 s + 1)/(0.9 s + 0.1)`` as a fixed-realisation StateSpace."""
    import control

    k = cspec.shaping_gain if gain is None else float(gain)
    if not (k > 0 and np.isfinite(k)):
        raise ParameterError(message("The loop-shaping factor", "a positive number (N/m)", gain,
                                     "use 1e7 (low gain) or 1e8 (high gain)."))
    W = control.tf([k * c for c in cspec.weight_num], cspec.weight_den)
    Wss = lti.as_ss(W, "weight")
    if np.any(np.linalg.eigvals(np.atleast_2d(Wss.A)).real >= 0) if Wss.nstates else False:
        raise ParameterError(message("The shaping weight's poles", "in the left half-plane",
                                     cspec.weight_den, "give a stable denominator."))
    return Wss


def shaped_plant(model: BallScrewModel, W1):
    """``Gs = G W1`` in the coordinates ``[x1, x2, x1', x2', x_W]`` (G: F1 -> x2)."""
    A, B = model.matrices()
    b = B[:, :1]
    Aw, Bw, Cw, Dw = (np.atleast_2d(np.asarray(getattr(W1, k), float)) for k in "ABCD")
    nw = Aw.shape[0]
    As = np.block([[A, b @ Cw], [np.zeros((nw, 4)), Aw]])
    Bs = np.vstack([b @ Dw, Bw])
    Cs = np.hstack([np.array([[0.0, 1.0, 0.0, 0.0]]), np.zeros((1, nw))])
    return _ss(As, Bs, Cs, np.zeros((1, 1)))


def _axis_from_error(K):
    """Axis controller ``F1 = K (r - x2)`` from a SISO controller K."""
    A, B, C, D = (np.atleast_2d(np.asarray(getattr(K, k), float)) for k in "ABCD")
    n = A.shape[0]
    Bx = np.hstack([B, -B, np.zeros((n, 1))])
    Dx = np.hstack([D, -D, np.zeros((1, 1))])
    return _ss(A, Bx, C, Dx)


def _observer_controller(Gs, Fo, H, W1):
    """Negative-feedback ``K = -W1 Ks`` with the observer-form ``Ks`` (states [x_hat, x_W1])."""
    A, B, C = (np.asarray(getattr(Gs, k), float) for k in "ABC")
    Aks, Bks, Cks = A + B @ Fo + H @ C, -H, Fo
    Aw, Bw, Cw, Dw = (np.atleast_2d(np.asarray(getattr(W1, k), float)) for k in "ABCD")
    n, nw = A.shape[0], Aw.shape[0]
    Ak = np.block([[Aks, np.zeros((n, nw))], [Bw @ Cks, Aw]])
    Bk = np.vstack([Bks, np.zeros((nw, 1))])
    Ck = -np.hstack([Dw @ Cks, Cw])
    return _ss(Ak, Bk, Ck, np.zeros((1, 1)))


def design_loop_shaping(model: BallScrewModel, cspec: BallScrewControlSpec,
                        gain: float | None = None, name: str | None = None) -> AxisDesign:
    """Fixed-gain Glover-McFarlane loop shaping at one plant (sec. 6.3.2).

    The design is :func:`rotorlab.control.ncf.ncfsyn` (observer form) on ``F1 -> x2`` with
    the weight of :func:`shaping_weight`; its verified margin is reported.

    Returns
    -------
    AxisDesign
        ``info``: gamma_min, gamma, b_achieved, controller_order, shaping_gain.
    """
    W1 = shaping_weight(cspec, gain)
    G = model.state_space()[1, 0]
    res = ncf.ncfsyn(G, W1=W1, factor=cspec.ncf_factor, form="observer")
    k = cspec.shaping_gain if gain is None else float(gain)
    info = {**res.summary(), "shaping_gain": k, "position_m": model.position,
            "mass_kg": model.mass}
    return AxisDesign(name or f"LSDP {k:.0e}", _axis_from_error(res.controller), info)


class ScheduledLoopShaping:
    """Interpolated gain-scheduled loop shaping (IGSLS) on a mass x position grid.

    Parameters
    ----------
    spec : BallScrewSpec
        The drive.
    cspec : BallScrewControlSpec
        Weight, ``ncf_factor`` and the grids ``mass_grid`` (kg), ``position_grid`` (m).
    gain : float, optional
        Loop-shaping factor (N/m); ``cspec.shaping_gain`` by default.

    Examples
    --------
    >>> c = BallScrewControlSpec(mass_grid=[25, 45], position_grid=[0.02, 0.5])
    >>> s = ScheduledLoopShaping(BallScrewSpec(), c)
    >>> s.Fo.shape, s.H.shape
    ((2, 2, 1, 5), (2, 2, 5, 1))
    """

    def __init__(self, spec: BallScrewSpec, cspec: BallScrewControlSpec,
                 gain: float | None = None):
        self.spec, self.cspec = spec, cspec
        self.W1 = shaping_weight(cspec, gain)
        self.masses = np.asarray(cspec.mass_grid, float)
        self.positions = np.asarray(cspec.position_grid, float)
        nm, npos = self.masses.size, self.positions.size
        n = 4 + self.W1.nstates
        self.Fo = np.zeros((nm, npos, 1, n))
        self.H = np.zeros((nm, npos, n, 1))
        self.gamma = np.zeros((nm, npos))
        for i, m in enumerate(self.masses):
            for j, c in enumerate(self.positions):
                Gs = shaped_plant(ballscrew_model(spec, c, m), self.W1)
                g = cspec.ncf_factor * ncf.ncf_gamma_min(Gs)
                self.Fo[i, j], self.H[i, j] = ncf.ncf_observer_gains(Gs, g)
                self.gamma[i, j] = g

    def _weights(self, mass: float, position: float):
        out = []
        for v, grid, nm in ((mass, self.masses, "mass"), (position, self.positions, "position")):
            if not (grid[0] - 1e-12 <= v <= grid[-1] + 1e-12):
                raise ParameterError(message(f"The scheduling {nm}", f"in [{grid[0]:g}, "
                                             f"{grid[-1]:g}]", v, "stay inside the design grid "
                                             "(no extrapolation)."))
            i = int(np.clip(np.searchsorted(grid, v, side="right") - 1, 0, grid.size - 2))
            out.append((i, float(np.clip((v - grid[i]) / (grid[i + 1] - grid[i]), 0, 1))))
        return out

    def gains(self, mass: float, position: float):
        """Bilinearly interpolated ``(Fo, H)`` at (mass kg, position m)."""
        (i, t), (j, u) = self._weights(mass, position)
        w = ((1 - t) * (1 - u), t * (1 - u), (1 - t) * u, t * u)
        idx = ((i, j), (i + 1, j), (i, j + 1), (i + 1, j + 1))
        Fo = sum(wk * self.Fo[a, b] for wk, (a, b) in zip(w, idx, strict=True))
        H = sum(wk * self.H[a, b] for wk, (a, b) in zip(w, idx, strict=True))
        return Fo, H

    def controller(self, mass: float, position: float):
        """Negative-feedback SISO controller ``K(m, c)`` (x2 error -> F1)."""
        Gs = shaped_plant(ballscrew_model(self.spec, position, mass), self.W1)
        Fo, H = self.gains(mass, position)
        return _observer_controller(Gs, Fo, H, self.W1)

    def axis(self, mass: float, position: float, name: str = "IGSLS") -> AxisDesign:
        """Axis controller frozen at (mass, position)."""
        K = self.controller(mass, position)
        return AxisDesign(name, _axis_from_error(K), {"mass_kg": mass, "position_m": position})


def hybrid(a: AxisDesign, b: AxisDesign, name: str = "hybrid") -> AxisDesign:
    """Parallel connection ``F1 = F1_a + F1_b`` of two axis controllers (sec. 6.3.3)."""
    Ka, Kb = a.controller, b.controller
    A = np.block([[np.atleast_2d(Ka.A), np.zeros((Ka.nstates, Kb.nstates))],
                  [np.zeros((Kb.nstates, Ka.nstates)), np.atleast_2d(Kb.A)]])
    B = np.vstack([np.atleast_2d(Ka.B), np.atleast_2d(Kb.B)])
    C = np.hstack([np.atleast_2d(Ka.C), np.atleast_2d(Kb.C)])
    return AxisDesign(name, _ss(A, B, C, np.asarray(Ka.D) + np.asarray(Kb.D)),
                      {"parts": [a.name, b.name]})


def closed_loop(model: BallScrewModel, axis: AxisDesign):
    """Closed loop of the drive with an axis controller.

    Returns
    -------
    control.StateSpace
        States ``[x1, x2, v1, v2, x_K]``; inputs ``[r, d1, d2]`` (m; N on the motor in
        virtual units; N on the carriage); outputs ``[x1, x2, v1, v2, F1]`` (m, m/s, N).
    """
    A, B = model.matrices()
    K = axis.controller
    Ak, Bk, Ck, Dk = (np.atleast_2d(np.asarray(getattr(K, k), float)) for k in "ABCD")
    nk = Ak.shape[0]
    Cy = np.zeros((2, 4))
    Cy[0, _MEAS[0]] = Cy[1, _MEAS[1]] = 1.0
    b1, b2 = B[:, :1], B[:, 1:]
    Dr, Dy = Dk[:, :1], Dk[:, 1:]
    Br, By = Bk[:, :1], Bk[:, 1:]
    Acl = np.block([[A + b1 @ Dy @ Cy, b1 @ Ck], [By @ Cy, Ak]]) if nk else A + b1 @ Dy @ Cy
    Bcl = np.vstack([np.hstack([b1 @ Dr, b1, b2]),
                     np.hstack([Br, np.zeros((nk, 2))])]) if nk else np.hstack([b1 @ Dr, b1, b2])
    Ccl = np.vstack([np.hstack([np.eye(4), np.zeros((4, nk))]), np.hstack([Dy @ Cy, Ck])])
    Dcl = np.vstack([np.zeros((4, 3)), np.hstack([Dr, np.zeros((1, 2))])])
    return _ss(Acl, Bcl, Ccl, Dcl)


def loop_gain(model: BallScrewModel, axis: AxisDesign, freq_hz) -> np.ndarray:
    """Loop gain broken at the actuator, ``L = -K_y G_y`` (eq 6.20 for the P-PI).

    Returns
    -------
    ndarray of shape (n_freq,), complex
    """
    G = model.state_space()
    f = np.atleast_1d(np.asarray(freq_hz, float))
    Gy = lti.freq_response(G, 2 * np.pi * f)[:, list(_MEAS), 0]          # (n, 2)
    K = axis.controller
    Ky = lti.freq_response(_ss(K.A, np.atleast_2d(K.B)[:, 1:], K.C, np.atleast_2d(K.D)[:, 1:]),
                           2 * np.pi * f)[:, 0, :]                            # (n, 2)
    return -np.sum(Ky * Gy, axis=1)


def suppression_bands(freq_hz, L) -> list[tuple[float, float]]:
    """Frequency bands (Hz) where the input sensitivity ``|1/(1 + L)| < 1``."""
    f = np.asarray(freq_hz, float)
    ok = np.abs(1.0 / (1.0 + np.asarray(L))) < 1.0
    bands, start = [], None
    for i, v in enumerate(ok):
        if v and start is None:
            start = 0.0 if i == 0 else 0.5 * (f[i - 1] + f[i])
        if not v and start is not None:
            bands.append((start, 0.5 * (f[i - 1] + f[i])))
            start = None
    if start is not None:
        bands.append((start, float("inf")))
    return bands


def loop_margins(model: BallScrewModel, axis: AxisDesign, freq_hz=None) -> dict:
    """Closed-loop stability and classical margins of the loop at the actuator.

    Returns
    -------
    dict
        ``stable`` (closed-loop eigenvalues), ``peak_sensitivity`` Ms (-),
        ``modulus_margin`` 1/Ms, ``phase_margin_deg`` (smallest over the gain crossovers),
        ``gain_crossovers_hz``, ``gain_margin_db`` (smallest over the phase crossovers),
        ``suppression_bands_hz``.
    """
    f = np.geomspace(0.5, 2000.0, 6000) if freq_hz is None else np.asarray(freq_hz, float)
    L = loop_gain(model, axis, f)
    cl = closed_loop(model, axis)
    mag = np.abs(L)
    cross = np.where(np.diff(np.sign(mag - 1.0)) != 0)[0]
    pm = [180.0 - abs(np.degrees(np.angle(L[i]))) for i in cross]
    ph = np.angle(L)
    pcross = np.where((np.diff(np.sign(ph)) != 0) & (np.abs(np.diff(ph)) > np.pi))[0]
    gm = [-20 * np.log10(mag[i]) for i in pcross if mag[i] > 0]
    Ms = float(np.max(np.abs(1.0 / (1.0 + L))))
    return {"stable": lti.is_stable(cl), "peak_sensitivity": Ms, "modulus_margin": 1.0 / Ms,
            "phase_margin_deg": float(min(pm)) if pm else float("inf"),
            "gain_crossovers_hz": [float(f[i]) for i in cross],
            "gain_margin_db": float(min(gm, key=abs)) if gm else float("inf"),
            "suppression_bands_hz": suppression_bands(f, L)}


def require_stable(model: BallScrewModel, axis: AxisDesign) -> None:
    """Raise :class:`UnstableError` if the closed loop of ``axis`` on ``model`` is unstable."""
    if not lti.is_stable(closed_loop(model, axis)):
        raise UnstableError(message(f"The {axis.name} closed loop at c = {model.position:g} m, "
                                    f"m = {model.mass:g} kg", "stable", "unstable",
                                    "lower the gains or schedule the controller."))
