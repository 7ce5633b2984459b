"""The boring bar with actuator, sensor, band-pass filter and controller (thesis eq 8.1-8.5, 8.29-8.31).

:class:`BarPlant` is the first-mode bar of :mod:`rotorlab.machining.boring` as matrices
(state ``[q_theta, q_x, q_y, q_theta', q_x', q_y']``, cutting force on (z, x, y), actuator force
along x at the actuator, tip deflection x as the measurement) with the rank-one cutting force
``F = b f (f0 cos(alpha) - c . (d(t) - d(t - T)))``.

:class:`Controller` is one feedback law ``u = -C(s) F_bp(s) y``: PD ``C = kp + kd s``,
fractional PD ``C = kp + kd s^lam`` (eq 8.31) or a rational loop-shaping controller, always
behind the band-pass filter ``F_bp``. It evaluates its exact frequency response (the
fractional power exactly), a rational state-space form for the delay-system stability engine
(Oustaloup for ``s^lam``, :func:`rotorlab.control.fractional.oustaloup_abcd`), and hands its
parts to the sampled-controller glue of :mod:`.simulate`.

:func:`pade_plant` is the design model of the loop-shaping controller: the plant from the
actuator force to the measured deflection with the regenerative loop closed at depth ``b``
through a Pade approximation of ``e^{-sT}`` (order 5: 6 + 5 = 11 states, as in sec. 8.5.3 a).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from rotorlab.core.errors import ParameterError, message
from rotorlab.machining.boring import _modal_parameters, boring_structure, cutting_vectors
from rotorlab.machining.spec import BoringSpec

__all__ = ["BarPlant", "Controller", "band_pass_abcd", "pade_plant", "static_deflection_at_actuator"]


@dataclass(frozen=True, eq=False)
class BarPlant:
    """Matrices of the bar at the cutting point, the actuator and the sensor (SI units).

    Attributes
    ----------
    A0 : ndarray (6, 6)
        Structure (1/s).
    Bf : ndarray (6, 3)
        Cutting force (z, x, y) input (1/kg).
    Cf : ndarray (3, 6)
        Edge displacements (mu theta, x, y) (m per state unit).
    Ba : ndarray (6, 1)
        Actuator force input along x at the actuator (1/kg).
    Cs : ndarray (1, 6)
        Measured deflection (m per state unit).
    Ca : ndarray (1, 6)
        Bar deflection at the actuator along x (m per state unit) (the air-gap change).
    force, chip : ndarray (3,)
        Rank-one factors of the directional matrix (N/m^2, -).
    feed_factor : float
        Static chip thickness per feed (cos alpha).
    frequency_hz, psi1, psi3 : float
        First mode (Hz) and mode shapes at the tip and the actuator (kg^-1/2).
    """

    A0: np.ndarray
    Bf: np.ndarray
    Cf: np.ndarray
    Ba: np.ndarray
    Cs: np.ndarray
    Ca: np.ndarray
    force: np.ndarray
    chip: np.ndarray
    feed_factor: float
    frequency_hz: float
    psi1: float
    psi3: float
    spec: BoringSpec = field(repr=False, default=None)

    @classmethod
    def from_spec(cls, spec: BoringSpec) -> BarPlant:
        """Build from a :class:`BoringSpec` (first mode; the controller field is ignored)."""
        s = boring_structure(spec).structure()
        f, p1, _, p3 = _modal_parameters(spec)
        Ca = np.zeros((1, 6))
        Ca[0, 1] = p3
        fv, cv, k = cutting_vectors(spec)
        return cls(s.A0, s.Bf, s.Cf, s.Ba, s.Cs, Ca, fv, cv, k, f, p1, p3, spec)

    def blocks(self, w) -> dict[str, np.ndarray]:
        """Frequency responses at ``s = i w`` (w in rad/s, shape (k,)).

        Returns
        -------
        dict
            ``ff`` (k, 3, 3) edge displacement per cutting force (m/N); ``fa`` (k, 3) per
            actuator force; ``sf`` (k, 3) measured deflection per cutting force; ``sa`` (k,)
            per actuator force (m/N).
        """
        w = np.atleast_1d(np.asarray(w, float))
        Z = 1j * w[:, None, None] * np.eye(6) - self.A0
        RB = np.linalg.solve(Z, np.broadcast_to(np.hstack([self.Bf, self.Ba]), (w.size, 6, 4)))
        ff = self.Cf @ RB[:, :, :3]
        fa = (self.Cf @ RB[:, :, 3:])[:, :, 0]
        sf = (self.Cs @ RB[:, :, :3])[:, 0, :]
        sa = (self.Cs @ RB[:, :, 3:])[:, 0, 0]
        return {"ff": ff, "fa": fa, "sf": sf, "sa": sa}

    def static_force(self, depth: float, feed: float) -> np.ndarray:
        """Static cutting force on (z, x, y) (N) at ``depth`` (m) and ``feed`` (m/rev)."""
        return depth * self.force * feed * self.feed_factor


def static_deflection_at_actuator(spec: BoringSpec, depth: float, feed: float) -> float:
    """Static deflection (m) of the bar at the actuator under the static cutting force.

    First mode: ``x_act = psi3 psi1 F_x / omega^2`` (eq 8.3 at s = 0); for the rotating bar the
    force turns, the deflection amplitude is the same with ``|F_xy|``.
    """
    p = BarPlant.from_spec(spec)
    F = p.static_force(depth, feed)
    w = 2 * np.pi * p.frequency_hz
    fx = float(np.hypot(F[1], F[2])) if spec.rotating else abs(float(F[1]))
    return p.psi3 * p.psi1 * fx / w**2


def band_pass_abcd(low_hz: float, high_hz: float):
    """State space of ``(s/w_l)/(1 + s/w_l) * 1/(1 + s/w_h)`` (two states, unit gain in the band).

    Examples
    --------
    >>> A, B, C, D = band_pass_abcd(5.0, 2000.0)
    >>> w = 2 * np.pi * 100.0
    >>> g = (C @ np.linalg.solve(1j * w * np.eye(2) - A, B) + D)[0, 0]
    >>> bool(abs(abs(g) - 1) < 0.01)
    True
    """
    wl, wh = 2 * np.pi * low_hz, 2 * np.pi * high_hz
    # high-pass x1' = -wl x1 + y, v = y - wl x1 ; low-pass x2' = -wh x2 + wh v, out = x2
    A = np.array([[-wl, 0.0], [-wh * wl, -wh]])
    B = np.array([[1.0], [wh]])
    C = np.array([[0.0, 1.0]])
    D = np.zeros((1, 1))
    return A, B, C, D


def _band_pass_response(low_hz, high_hz, w):
    s = 1j * np.asarray(w, float)
    wl, wh = 2 * np.pi * low_hz, 2 * np.pi * high_hz
    return (s / wl) / (1 + s / wl) / (1 + s / wh)


def _series(a, b):
    """State space of ``b(a(.))`` (a first), both SISO ``(A, B, C, D)`` tuples."""
    A1, B1, C1, D1 = a
    A2, B2, C2, D2 = b
    n1, n2 = A1.shape[0], A2.shape[0]
    A = np.block([[A1, np.zeros((n1, n2))], [B2 @ C1, A2]])
    B = np.vstack([B1, B2 @ D1])
    C = np.hstack([D2 @ C1, C2])
    return A, B, C, D2 @ D1


@dataclass(frozen=True, eq=False)
class Controller:
    """One feedback law ``u = -C(s) F_bp(s) y`` (N from m).

    Parameters
    ----------
    kind : {"pd", "fopd", "loop_shaping"}
    kp, kd, lam : float
        PD / PD^lambda gains (N/m, N s^lam/m) and order (-); unused by "loop_shaping".
    K : tuple of ndarray, optional
        ``(A, B, C, D)`` of the loop-shaping controller ``C(s)`` (negative feedback).
    filter_hz : tuple of float
        Band-pass corners (Hz).
    info : dict
        Design record (JSON-safe).
    """

    kind: str
    kp: float = 0.0
    kd: float = 0.0
    lam: float = 1.0
    K: tuple | None = None
    filter_hz: tuple[float, float] = (5.0, 2000.0)
    info: dict = field(default_factory=dict)

    def __post_init__(self):
        if self.kind not in ("pd", "fopd", "loop_shaping"):
            raise ParameterError(message("The controller 'kind'", "'pd', 'fopd' or 'loop_shaping'",
                                         self.kind, "pick one."))
        if not (0 < self.lam < 2):
            raise ParameterError(message("The fractional order 'lam'", "in (0, 2)", self.lam,
                                         "give 0 < lam < 2 (thesis: 0 < lam < 1)."))
        if self.kind == "loop_shaping" and self.K is None:
            raise ParameterError(message("A loop-shaping Controller", "with K = (A, B, C, D)", None,
                                         "design it with design_loop_shaping."))

    def core_response(self, w) -> np.ndarray:
        """``C(i w)`` without the filter (exact fractional power), shape (k,)."""
        s = 1j * np.asarray(w, float)
        if self.kind == "pd":
            return self.kp + self.kd * s
        if self.kind == "fopd":
            return self.kp + self.kd * s**self.lam
        A, B, C, D = self.K
        n = A.shape[0]
        R = np.linalg.solve(s[:, None, None] * np.eye(n) - A, np.broadcast_to(B, (s.size, n, 1)))
        return (C @ R)[:, 0, 0] + D[0, 0]

    def response(self, w) -> np.ndarray:
        """``C(i w) F_bp(i w)`` (N/m), shape (k,)."""
        return self.core_response(w) * _band_pass_response(*self.filter_hz, w)

    def rhp_poles(self) -> int:
        """Number of open-loop controller poles with Re > 0 (the loop-shaping controller may have some)."""
        if self.kind != "loop_shaping":
            return 0
        return int(np.sum(np.linalg.eigvals(self.K[0]).real > 0))

    def rational(self, oustaloup_band_hz=(0.1, 1e5), oustaloup_order: int = 6):
        """``(A, B, C, D)`` of ``C(s) F_bp(s)`` (Oustaloup for ``s^lam``), from y (m) to +C y (N)."""
        bp = band_pass_abcd(*self.filter_hz)
        if self.kind == "pd":
            # kd s F_bp(s) is proper: F_bp' output derivative from the filter states
            A, B, C, D = bp
            Cd = self.kp * C + self.kd * (C @ A)
            Dd = self.kp * D + self.kd * (C @ B)
            return A, B, Cd, Dd
        if self.kind == "fopd":
            if self.lam == 1.0:
                return Controller("pd", self.kp, self.kd, filter_hz=self.filter_hz).rational()
            from rotorlab.stability.fractional import oustaloup_ss

            if self.lam > 1:
                raise ParameterError(message("The rational form of PD^lam", "0 < lam <= 1",
                                             self.lam, "use the exact frequency-domain check for lam > 1."))
            Ao, Bo, Co, Do = oustaloup_ss(self.lam, oustaloup_band_hz, oustaloup_order)
            core = (Ao, Bo, self.kd * Co, self.kp + self.kd * Do)
            return _series(bp, core)
        return _series(bp, tuple(np.atleast_2d(np.asarray(m, float)) for m in self.K))

    def engine_controller(self, **kw):
        """The law as a :class:`rotorlab.stability.StateSpaceController` (``u = -C F_bp y``)."""
        from rotorlab.stability import StateSpaceController

        A, B, C, D = self.rational(**kw)
        return StateSpaceController(A, B, -C, -D)

    def summary(self) -> dict:
        out = {"kind": self.kind, "filter_hz": list(self.filter_hz), **self.info}
        if self.kind != "loop_shaping":
            out.update(kp_N_per_m=self.kp, kd=self.kd, lam=self.lam)
        else:
            out["order"] = int(self.K[0].shape[0])
        return out


def pade_plant(plant: BarPlant, speed_rpm: float, depth: float, order: int = 5):
    """Actuator force -> measured deflection with the cutting loop closed through Pade(e^{-sT}).

    ``F = -b f ((1 - Dp) eta - Cp z)``, ``eta = c . d`` the chip-relevant displacement and
    ``(Ap, Bp, Cp, Dp)`` the Pade approximation of the delay ``T = 60/n`` acting on ``eta``.

    Returns
    -------
    control.StateSpace
        SISO, order ``6 + order``.
    """
    import control

    T = 60.0 / float(speed_rpm)
    num, den = control.pade(T, int(order))
    P = control.ss(control.tf(num, den))
    Ap, Bp, Cp, Dp = (np.atleast_2d(np.asarray(getattr(P, k), float)) for k in "ABCD")
    eta = plant.chip[None, :] @ plant.Cf                     # (1, 6)
    bf = depth * plant.Bf @ plant.force[:, None]             # (6, 1)
    np_ = Ap.shape[0]
    A = np.block([[plant.A0 - bf @ ((1 - Dp) * eta), bf @ Cp],
                  [Bp @ eta, Ap]])
    B = np.vstack([plant.Ba, np.zeros((np_, 1))])
    C = np.hstack([plant.Cs, np.zeros((1, np_))])
    return control.ss(A, B, C, np.zeros((1, 1)))
