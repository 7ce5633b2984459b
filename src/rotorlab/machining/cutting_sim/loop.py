"""Inputs of the cutting simulator: the sampled controller (with an optional Grunwald-Letnikov
term) and the electromagnetic actuator loop.

Every class validates its arrays when built (:class:`~rotorlab.core.errors.ParameterError` with
the what / expected / got / fix message) and is frozen; SI units throughout.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from rotorlab.core.errors import ParameterError, message
from rotorlab.machining.cutting_sim.model import _arr

__all__ = ["FractionalTerm", "SampledController", "ActuatorLoop", "ACTUATOR_MODES"]

#: Actuator models of :class:`ActuatorLoop`.
ACTUATOR_MODES = ("ideal", "current", "voltage")


@dataclass(frozen=True, eq=False)
class FractionalTerm:
    """Grunwald-Letnikov term ``u[out] += gain * Ts^-lam * sum_{j=0}^{memory} w_j e_{k-j}``.

    ``e = y[in]`` (sensor output with noise) at the controller samples, zero before the start;
    ``w_j`` from :func:`rotorlab.control.fractional.gl_weights`.  Cost per sample O(memory).

    Parameters
    ----------
    gain : float
        Gain (N s^lam / m for a displacement input; negative for stabilising feedback).
    lam : float
        Order (-), 0 < lam <= 2.
    memory : int
        Samples of history L (short memory, :func:`~rotorlab.control.fractional.short_memory_length`).
    input_index, output_index : int
        Sensor and actuator indices.
    """

    gain: float
    lam: float
    memory: int
    input_index: int = 0
    output_index: int = 0

    def __post_init__(self):
        if not (math.isfinite(float(self.gain))):
            raise ParameterError(message("The 'gain' of FractionalTerm", "a finite number", self.gain,
                                         "give the fractional gain."))
        if not (0.0 < float(self.lam) <= 2.0):
            raise ParameterError(message("The 'lam' of FractionalTerm", "in (0, 2]", self.lam,
                                         "use 0 < lam <= 2."))
        if int(self.memory) != self.memory or not (1 <= int(self.memory) <= 2_000_000):
            raise ParameterError(message("The 'memory' of FractionalTerm", "an integer in [1, 2e6] samples",
                                         self.memory, "use short_memory_length(lam, Ts, tol)."))

    def weights(self) -> np.ndarray:
        """``w_0 .. w_memory`` (-)."""
        from rotorlab.control.fractional import gl_weights

        return gl_weights(float(self.lam), int(self.memory))


@dataclass(frozen=True, eq=False)
class SampledController:
    """Discrete controller at sample time ``Ts``: ``xc+ = Ad xc + Bd y``, ``u = Cd xc + Dd y``.

    ``y`` are the sensor outputs (with noise) sampled at ``t = k Ts``, ``u`` the actuator force
    commands (N), held until the next sample (zero-order hold, no computation delay).

    Parameters
    ----------
    Ad, Bd, Cd, Dd : array_like
        Shapes ``(nc, nc)``, ``(nc, n_y)``, ``(n_u, nc)``, ``(n_u, n_y)`` (``nc`` may be 0); with
        ``s_grid`` each carries the leading axis ``n_s``.
    Ts : float
        Sample period (s); a multiple of the simulation step (checked by the simulator).
    fractional : FractionalTerm, optional
        Grunwald-Letnikov term added to ``u``.
    s_grid : array_like of shape (n_s,), optional
        Scheduled (LPV) controller: matrices on a strictly increasing grid of the scheduling
        variable of :func:`simulate_cutting` (``schedule_fn``), interpolated linearly at each
        schedule update (for a polytopic LPV controller in one parameter with the vertices on the
        grid this is the convex vertex combination; the vertex realisations must share their
        state coordinates).

    Examples
    --------
    >>> c = SampledController.static([[-1e5, -50.0]], 1e-4)
    >>> c.n_u, c.n_y, c.nc, c.n_s
    (1, 2, 0, 1)
    """

    Ad: np.ndarray
    Bd: np.ndarray
    Cd: np.ndarray
    Dd: np.ndarray
    Ts: float
    fractional: FractionalTerm | None = None
    s_grid: np.ndarray | None = None

    def __post_init__(self):
        own = "SampledController"
        lead = ()
        if self.s_grid is not None:
            sg = _arr(own, "s_grid", self.s_grid, 1)
            if sg.size < 2 or np.any(np.diff(sg) <= 0):
                raise ParameterError(message(f"The 's_grid' of {own}", "at least 2 strictly increasing values",
                                             sg.tolist()[:6], "sort the grid and drop duplicates."))
            object.__setattr__(self, "s_grid", sg)
            lead = (sg.size,)
        e = len(lead)
        Dd = np.asarray(self.Dd, float)
        Dd = _arr(own, "Dd", np.atleast_2d(Dd) if e == 0 else Dd, 2 + e, lead + (None, None))
        nu, ny = Dd.shape[-2:]
        Ad0 = np.asarray(self.Ad, float)
        nc = 0 if Ad0.size == 0 else Ad0.shape[-1]
        if nc == 0:
            Ad, Bd, Cd = np.zeros(lead + (0, 0)), np.zeros(lead + (0, ny)), np.zeros(lead + (nu, 0))
        else:
            Ad = _arr(own, "Ad", self.Ad, 2 + e, lead + (nc, nc))
            Bd = _arr(own, "Bd", self.Bd, 2 + e, lead + (nc, ny))
            Cd = _arr(own, "Cd", self.Cd, 2 + e, lead + (nu, nc))
        for k, v in dict(Ad=Ad, Bd=Bd, Cd=Cd, Dd=Dd).items():
            object.__setattr__(self, k, np.ascontiguousarray(v))
        ts = self.Ts
        if not (isinstance(ts, (int, float, np.floating, np.integer)) and math.isfinite(ts) and ts > 0):
            raise ParameterError(message(f"The 'Ts' of {own}", "a finite number > 0 (s)", ts,
                                         "give the sample period in seconds."))
        fr = self.fractional
        if fr is not None and not (0 <= fr.input_index < ny and 0 <= fr.output_index < nu):
            raise ParameterError(message(f"The fractional indices of {own}", f"input < {ny}, output < {nu}",
                                         (fr.input_index, fr.output_index), "index an existing sensor/actuator."))

    @property
    def nc(self) -> int:
        """Number of controller states."""
        return self.Ad.shape[-1]

    @property
    def n_u(self) -> int:
        """Number of outputs (actuator commands)."""
        return self.Dd.shape[-2]

    @property
    def n_y(self) -> int:
        """Number of inputs (sensors)."""
        return self.Dd.shape[-1]

    @property
    def n_s(self) -> int:
        """Number of scheduling grid points (1 when not scheduled)."""
        return 1 if self.s_grid is None else self.s_grid.size

    def stacked(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """``(Ad, Bd, Cd, Dd)`` with the leading grid axis (length 1 when not scheduled)."""
        if self.s_grid is not None:
            return self.Ad, self.Bd, self.Cd, self.Dd
        return self.Ad[None], self.Bd[None], self.Cd[None], self.Dd[None]

    def at(self, s: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """``(Ad, Bd, Cd, Dd)`` at scheduling value ``s`` (linear interpolation, clipped to the grid)."""
        mats = self.stacked()
        if self.s_grid is None:
            return tuple(m[0] for m in mats)
        from rotorlab.machining.cutting_sim.discretise import schedule_index

        i, w = schedule_index(self.s_grid, np.atleast_1d(float(s)))
        i, w = int(i[0]), float(w[0])
        return tuple((1 - w) * m[i] + w * m[i + 1] for m in mats)

    @classmethod
    def static(cls, D, Ts: float, fractional: FractionalTerm | None = None, s_grid=None) -> SampledController:
        """Static gain ``u = D y`` (e.g. PD on displacement and velocity sensors: ``[[-kp, -kd]]``).

        With ``s_grid``, ``D`` has shape ``(n_s, n_u, n_y)`` (gain scheduling).
        """
        D = np.asarray(D, float)
        D = np.atleast_2d(D) if s_grid is None else D
        nu, ny = D.shape[-2:]
        lead = D.shape[:-2]
        return cls(np.zeros(lead + (0, 0)), np.zeros(lead + (0, ny)), np.zeros(lead + (nu, 0)), D, Ts,
                   fractional, s_grid)

    @classmethod
    def stack(cls, controllers, s_grid) -> SampledController:
        """Scheduled controller from unscheduled ones (same sizes, ``Ts`` and fractional term)."""
        cs = list(controllers)
        ok = cs and all(isinstance(c, cls) and c.s_grid is None for c in cs)
        if not ok or len({(c.Ad.shape, c.Dd.shape, float(c.Ts)) for c in cs}) != 1:
            raise ParameterError(message("The 'controllers' of SampledController.stack",
                                         "unscheduled SampledControllers with equal sizes and Ts",
                                         [type(c).__name__ for c in cs][:4], "discretise every vertex alike."))
        return cls(*(np.stack([getattr(c, k) for c in cs]) for k in ("Ad", "Bd", "Cd", "Dd")), cs[0].Ts,
                   cs[0].fractional, s_grid)

    @classmethod
    def from_continuous(cls, Ak, Bk, Ck, Dk, Ts: float, method: str = "bilinear",
                        fractional: FractionalTerm | None = None) -> SampledController:
        """Discretise a continuous controller ``(Ak, Bk, Ck, Dk)`` at ``Ts`` (scipy ``cont2discrete``).

        Parameters
        ----------
        method : {"bilinear", "zoh", "foh", "backward_diff"}
            Discretisation (Tustin by default).
        """
        from scipy.signal import cont2discrete

        Dk = np.atleast_2d(np.asarray(Dk, float))
        nu, ny = Dk.shape
        Ak = np.asarray(Ak, float)
        if Ak.size == 0:
            return cls.static(Dk, Ts, fractional)
        Ad, Bd, Cd, Dd, _ = cont2discrete((np.atleast_2d(Ak), np.asarray(Bk, float).reshape(-1, ny),
                                           np.asarray(Ck, float).reshape(nu, -1), Dk), float(Ts), method=method)
        return cls(Ad, Bd, Cd, Dd, Ts, fractional)


@dataclass(frozen=True, eq=False)
class ActuatorLoop:
    """Electromagnetic actuator between the controller command and the structure.

    Modes
        ``"ideal"``: force = command, clipped to ``force_limit``.
        ``"current"``: ideal current amplifier; current ``i`` = inverse of the force law for the
        command (see ``inverse``), clipped to ``current_limit``.
        ``"voltage"``: coil ``v = R i + L di/dt`` driven by a current amplifier
        ``v = amplifier_gain (i_ref - i)`` clipped to ``voltage_limit`` (exact exponential
        update per step); ``i_ref`` as in ``"current"``.
    In the ``"current"`` and ``"voltage"`` modes the force on the structure is the nonlinear
    law :meth:`~rotorlab.control.actuator.ActuatorSpec.force` ``F(i, g)`` with the gap
    displacement ``g = Ca x`` of the plant.

    Parameters
    ----------
    spec : ActuatorSpec
        Force law (``actuator_preset("table_7_1")`` / ``"table_8_1"``); ``resistance`` and
        ``inductance`` are needed by ``"voltage"``.
    mode : {"ideal", "current", "voltage"}
        Actuator model.
    force_limit : float, optional
        ``"ideal"`` force saturation (N); default none.
    current_limit : float, optional
        Control-current saturation (A); default ``spec.i_max``.
    voltage_limit : float, optional
        Amplifier voltage saturation (V); default none.
    amplifier_gain : float, optional
        Current-amplifier gain (V/A); default gives a 1 kHz current loop,
        ``2 pi 1000 L - R`` (at least ``R``).
    inverse : {"centre", "gap"}
        Current for a force command: linear ``F / k_i`` (``"centre"``) or the exact root of the
        force law at the present gap displacement (``"gap"``, compensates the negative stiffness).
    plant_has_negative_stiffness : bool
        The plant already contains the linearised ``+k_x`` at the actuator; the simulator then
        applies ``F(i, g) - k_x g`` so that the total is the nonlinear law.
    """

    spec: object
    mode: str = "ideal"
    force_limit: float | None = None
    current_limit: float | None = None
    voltage_limit: float | None = None
    amplifier_gain: float | None = None
    inverse: str = "centre"
    plant_has_negative_stiffness: bool = False
    _resolved: dict = field(default_factory=dict, repr=False)

    def __post_init__(self):
        from rotorlab.control.actuator import ActuatorSpec

        own = "ActuatorLoop"
        if not isinstance(self.spec, ActuatorSpec):
            raise ParameterError(message(f"The 'spec' of {own}", "an ActuatorSpec", type(self.spec).__name__,
                                         "use rotorlab.control.actuator.actuator_preset('table_7_1')."))
        if self.mode not in ACTUATOR_MODES:
            raise ParameterError(message(f"The 'mode' of {own}", f"one of {ACTUATOR_MODES}", self.mode,
                                         "use 'ideal', 'current' or 'voltage'."))
        if self.inverse not in ("centre", "gap"):
            raise ParameterError(message(f"The 'inverse' of {own}", "'centre' or 'gap'", self.inverse,
                                         "use 'centre' (F / k_i) or 'gap' (exact inverse)."))
        for name in ("force_limit", "current_limit", "voltage_limit", "amplifier_gain"):
            v = getattr(self, name)
            if v is not None and not (math.isfinite(float(v)) and float(v) > 0):
                raise ParameterError(message(f"The '{name}' of {own}", "a finite number > 0 or None", v,
                                             f"give a positive {name}."))
        sp = self.spec
        if self.mode == "voltage" and sp.resistance is None:
            raise ParameterError(message(f"The coil of the ActuatorSpec in {own} mode 'voltage'",
                                         "resistance and inductance given", None,
                                         "use spec.replace(resistance=..., inductance=...) or mode='current'."))
        ka = self.amplifier_gain
        if ka is None and sp.resistance is not None:
            ka = max(2 * math.pi * 1000.0 * sp.inductance - sp.resistance, sp.resistance)
        self._resolved.update(
            k=sp.k, i0=sp.bias_current, gap=sp.gap, k_i=sp.current_gain, k_x=sp.negative_stiffness,
            f_lim=math.inf if self.force_limit is None else float(self.force_limit),
            i_lim=sp.i_max if self.current_limit is None else float(self.current_limit),
            v_lim=math.inf if self.voltage_limit is None else float(self.voltage_limit),
            R=0.0 if sp.resistance is None else sp.resistance,
            L=0.0 if sp.inductance is None else sp.inductance, Ka=0.0 if ka is None else float(ka))

    @property
    def params(self) -> dict:
        """Resolved constants: ``k`` (N m^2/A^2), ``i0`` (A), ``gap`` (m), ``k_i`` (N/A), ``k_x`` (N/m),
        limits ``f_lim`` (N), ``i_lim`` (A), ``v_lim`` (V), coil ``R`` (ohm), ``L`` (H), ``Ka`` (V/A)."""
        return dict(self._resolved)
