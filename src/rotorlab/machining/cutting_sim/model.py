"""Inputs of the cutting simulator: plant, process geometry, sampled controller, actuator loop.

Every class validates its arrays when built (:class:`~rotorlab.core.errors.ParameterError` with
the what / expected / got / fix message) and is frozen; SI units throughout.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from rotorlab.core.errors import ParameterError, message

__all__ = ["CuttingPlant", "ProcessGeometry", "FractionalTerm", "SampledController", "ActuatorLoop",
           "CONTACTS", "ACTUATOR_MODES"]

#: Chip/contact models of :class:`ProcessGeometry`.
CONTACTS = ("linear", "fly_over")
#: Actuator models of :class:`ActuatorLoop`.
ACTUATOR_MODES = ("ideal", "current", "voltage")


def _arr(owner, name, a, ndim, shape=None, allow_none=False):
    """Float array of ``ndim`` dims whose shape matches ``shape`` (None entries free)."""
    if a is None:
        if allow_none:
            return None
        raise ParameterError(message(f"The '{name}' of {owner}", "an array", None, f"give {name}."))
    try:
        arr = np.array(a, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ParameterError(message(f"The '{name}' of {owner}", "a numeric array", type(a).__name__,
                                     f"give {name} as numbers ({exc}).")) from None
    if arr.ndim != ndim or (shape is not None and any(s is not None and s != g
                                                        for s, g in zip(shape, arr.shape, strict=False))):
        want = "(" + ", ".join("*" if s is None else str(s) for s in (shape or (None,) * ndim)) + ")"
        raise ParameterError(message(f"The '{name}' of {owner}", f"an array of shape {want}",
                                     f"shape {arr.shape}", f"give {name} with that shape."))
    if not np.all(np.isfinite(arr)):
        raise ParameterError(message(f"The '{name}' of {owner}", "finite numbers", "NaN or inf",
                                     f"remove the non-finite entries of {name}."))
    arr.setflags(write=False)
    return arr


@dataclass(frozen=True, eq=False)
class CuttingPlant:
    """Continuous-time linear structure ``x' = A x + Bf F_cut + Bu F_act`` (SI units).

    Parameters
    ----------
    A : array_like of shape (n, n) or (n_s, n, n)
        State matrix (1/s).
    Bf : array_like of shape (n, n_f) or (n_s, n, n_f)
        Input of the cutting force components (state units per N s).
    Bu : array_like of shape (n, n_u) or (n_s, n, n_u), optional
        Input of the actuator forces (state units per N s); ``None``: no actuator.
    Cd : array_like of shape (n_d, n) or (n_s, n_d, n)
        Chip-relevant displacements at the cutting edge ``d = Cd x`` (m).
    Cy : array_like of shape (n_y, n) or (n_s, n_y, n), optional
        Sensor outputs ``y = Cy x`` (m, m/s); ``None``: no sensors.
    Ca : array_like of shape (n_u, n) or (n_s, n_u, n), optional
        Displacement of the structure at each actuator, ``g = Ca x`` (m), that changes the air gap
        (towards magnet 1); ``None``: zero (rigidly held target).
    s_grid : array_like of shape (n_s,), optional
        Strictly increasing grid of a scheduling variable ``s`` (e.g. tool location, m); with it
        every matrix carries the leading axis ``n_s`` and the simulator interpolates the
        discretised matrices linearly in ``s`` (:func:`simulate_cutting` ``schedule_fn``).

    Examples
    --------
    >>> p = CuttingPlant([[0, 1], [-4e6, -40.0]], [[0], [1.0]], None, [[1.0, 0]])
    >>> p.n, p.n_f, p.n_d, p.n_u, p.n_s
    (2, 1, 1, 0, 1)
    """

    A: np.ndarray
    Bf: np.ndarray
    Bu: np.ndarray | None
    Cd: np.ndarray
    Cy: np.ndarray | None = None
    Ca: np.ndarray | None = None
    s_grid: np.ndarray | None = None

    def __post_init__(self):
        own = "CuttingPlant"
        if self.s_grid is not None:
            s = _arr(own, "s_grid", self.s_grid, 1)
            if s.size < 2 or np.any(np.diff(s) <= 0):
                raise ParameterError(message(f"The 's_grid' of {own}", "at least 2 strictly increasing values",
                                             s.tolist()[:6], "sort the grid and drop duplicates."))
            object.__setattr__(self, "s_grid", s)
        ns = 1 if self.s_grid is None else self.s_grid.size
        lead = () if self.s_grid is None else (ns,)
        extra = len(lead)
        A = _arr(own, "A", self.A, 2 + extra, lead + (None, None))
        n = A.shape[-1]
        if A.shape[-2] != n:
            raise ParameterError(message(f"The 'A' of {own}", "square (n, n)", A.shape, "give a square A."))
        Bf = _arr(own, "Bf", self.Bf, 2 + extra, lead + (n, None))
        Cd = _arr(own, "Cd", self.Cd, 2 + extra, lead + (None, n))
        Bu = _arr(own, "Bu", self.Bu, 2 + extra, lead + (n, None), allow_none=True)
        nu = 0 if Bu is None else Bu.shape[-1]
        Cy = _arr(own, "Cy", self.Cy, 2 + extra, lead + (None, n), allow_none=True)
        Ca = _arr(own, "Ca", self.Ca, 2 + extra, lead + (nu, n), allow_none=True)
        def z(r):
            return np.zeros(lead + (r, n))

        for k, v in dict(A=A, Bf=Bf, Cd=Cd, Bu=np.zeros(lead + (n, 0)) if Bu is None else Bu,
                         Cy=z(0) if Cy is None else Cy, Ca=z(nu) if Ca is None else Ca).items():
            v = np.broadcast_to(v, (ns,) + v.shape[extra:]) if extra == 0 else v
            object.__setattr__(self, k, np.ascontiguousarray(v))

    @property
    def n(self) -> int:
        """State dimension."""
        return self.A.shape[-1]

    @property
    def n_f(self) -> int:
        """Number of cutting-force components."""
        return self.Bf.shape[-1]

    @property
    def n_d(self) -> int:
        """Number of chip-relevant displacements."""
        return self.Cd.shape[-2]

    @property
    def n_u(self) -> int:
        """Number of actuators."""
        return self.Bu.shape[-1]

    @property
    def n_y(self) -> int:
        """Number of sensor outputs."""
        return self.Cy.shape[-2]

    @property
    def n_s(self) -> int:
        """Number of scheduling grid points (1 when not scheduled)."""
        return self.A.shape[0]

    @classmethod
    def from_structure(cls, structure, velocity_sensors: bool = False, Ca=None) -> CuttingPlant:
        """Plant of a :class:`~rotorlab.stability.ModalStructure` or ``Structure`` (open loop).

        Parameters
        ----------
        structure : ModalStructure or Structure
            Cutting point ``Cf``, actuator ``Ba``, sensor ``Cs`` (and ``Cv``).
        velocity_sensors : bool
            Append the sensor velocities ``Cv x`` (m/s) to the outputs (``y = [Cs; Cv] x``).
        Ca : array_like of shape (n_u, n), optional
            Actuator displacement; default: from the actuator mode shapes of a ModalStructure,
            else ``Cs`` when it has one row per actuator, else zero.
        """
        s = structure.structure()
        Cy = None
        if s.Cs is not None:
            Cy = np.vstack([s.Cs, s.Cv]) if velocity_sensors else s.Cs
        if Ca is None and s.Ba is not None:
            shp = getattr(structure, "actuator_shapes", None)
            if shp is not None:
                Ca = np.hstack([shp, np.zeros_like(shp)])
            elif s.Cs is not None and s.Cs.shape[0] == s.Ba.shape[1]:
                Ca = s.Cs
        return cls(s.A0, s.Bf, s.Ba, s.Cf, Cy, Ca)


@dataclass(frozen=True, eq=False)
class ProcessGeometry:
    """Chip-thickness and force geometry over one revolution (``n_theta`` equally spaced angles).

    At spindle angle ``theta`` the chip thickness is ``h = feed * feed_dir - chip_dir . (d(t) -
    d(t - T))`` (m), the width of cut ``b = depth * width_scale + width_offset`` (m) and the
    cutting force ``F_cut = b * force_dir * h`` (N); ``T`` is one revolution.  Entry ``i`` is at
    the angle ``2 pi i / n_theta`` from the start of the run; the tables are interpolated linearly
    (periodically) onto the step midpoints; ``n_theta = 1`` is constant.

    Parameters
    ----------
    chip_dir : array_like of shape (n_theta, n_d)
        Projection of the edge displacements on the chip-thickness direction (-).
    force_dir : array_like of shape (n_theta, n_f)
        Cutting force per unit width and chip thickness (N/m^2).
    width_scale : array_like of shape (n_theta,), optional
        Multiplier of the depth of cut (-), default 1.
    width_offset : array_like of shape (n_theta,), optional
        Depth-independent width change (m), default 0: the bore error of ovality / eccentricity
        (``b(theta) = depth + bore_error(theta)``).
    feed_dir : array_like of shape (n_theta,), optional
        Chip thickness per unit feed per revolution (-), default 1.
    contact : {"linear", "fly_over"}
        ``"linear"``: negative chips allowed (the linear model of the stability engine);
        ``"fly_over"``: the tool leaves the cut (``h <= 0`` -> no force) and the surface is the
        deepest cut of all previous revolutions.

    Examples
    --------
    >>> g = ProcessGeometry([[1.0]], [[8e8]])
    >>> g.n_theta, g.contact
    (1, 'linear')
    """

    chip_dir: np.ndarray
    force_dir: np.ndarray
    width_scale: np.ndarray | None = None
    width_offset: np.ndarray | None = None
    feed_dir: np.ndarray | None = None
    contact: str = "linear"

    def __post_init__(self):
        own = "ProcessGeometry"
        c = _arr(own, "chip_dir", self.chip_dir, 2)
        nt = c.shape[0]
        f = _arr(own, "force_dir", self.force_dir, 2, (nt, None))
        object.__setattr__(self, "chip_dir", c)
        object.__setattr__(self, "force_dir", f)
        for name, default in (("width_scale", 1.0), ("width_offset", 0.0), ("feed_dir", 1.0)):
            v = getattr(self, name)
            v = np.full(nt, default) if v is None else _arr(own, name, np.broadcast_to(
                np.asarray(v, float), (nt,)) if np.ndim(v) == 0 else v, 1, (nt,))
            object.__setattr__(self, name, v)
        if self.contact not in CONTACTS:
            raise ParameterError(message(f"The 'contact' of {own}", f"one of {CONTACTS}", self.contact,
                                         "use 'linear' (stability tests) or 'fly_over'."))

    @property
    def n_theta(self) -> int:
        """Number of table angles per revolution."""
        return self.chip_dir.shape[0]

    @property
    def is_constant(self) -> bool:
        """True when every table is constant over the revolution."""
        return all(np.ptp(a, axis=0).max(initial=0.0) == 0.0 for a in
                   (self.chip_dir, self.force_dir, self.width_scale, self.width_offset, self.feed_dir))

    def on_steps(self, n_steps: int):
        """Tables resampled at the step midpoints ``2 pi (k + 1/2) / n_steps`` (periodic linear).

        Each step holds the geometry of its midpoint, so a smooth revolution-periodic width or
        direction is integrated to second order in the step.
        """
        nt = self.n_theta
        if nt == 1:
            def rep(a):
                return np.repeat(a[:1], n_steps, axis=0)
        else:
            pos = (np.arange(n_steps) + 0.5) * nt / n_steps
            i0 = np.floor(pos).astype(int) % nt
            w = (pos - np.floor(pos))
            i1 = (i0 + 1) % nt

            def rep(a):
                ww = w.reshape((-1,) + (1,) * (a.ndim - 1))
                return (1 - ww) * a[i0] + ww * a[i1]
        return {k: np.ascontiguousarray(rep(getattr(self, k))) for k in
                ("chip_dir", "force_dir", "width_scale", "width_offset", "feed_dir")}

    @classmethod
    def from_model(cls, model, speed_rpm: float, n_theta: int = 1, feed_axis: int = 0,
                   contact: str = "linear", depth_offset: bool = True) -> ProcessGeometry:
        """Geometry of a single-edge :class:`~rotorlab.stability.RegenerativeModel`.

        The model's force ``f = w H(t) (d(t - T) - d(t))`` is factored per angle as
        ``H = force_dir chip_dir^T`` (rank one, checked), with ``chip_dir`` of unit length and
        its sign chosen so that the feed (along displacement axis ``feed_axis``) thickens the
        chip: ``feed_dir = chip_dir[feed_axis]``.  The model's ``depth_offset_fn`` becomes
        ``width_offset``.

        Parameters
        ----------
        model : RegenerativeModel
            One cutting edge, delay = one revolution.
        speed_rpm : float
            Spindle speed (rpm), for a periodic ``H``.
        n_theta : int
            Table size for a periodic model (ignored for a constant one).
        feed_axis : int
            Index of the feed direction among the displacements.
        contact : {"linear", "fly_over"}
            Contact model.
        depth_offset : bool
            Use the model's ``depth_offset_fn`` as ``width_offset``.
        """
        T = 60.0 / float(speed_rpm)
        periodic = model.period_fn is not None
        nt = int(n_theta) if periodic else 1
        t = np.arange(nt) * T / nt
        H = np.asarray(model.H_fn(t, float(speed_rpm)), float)
        if H.ndim != 4 or H.shape[1] != 1:
            raise ParameterError(message("The model of ProcessGeometry.from_model", "one cutting edge",
                                         f"H of shape {H.shape}", "use the milling simulator for tools "
                                         "with several teeth."))
        nd = H.shape[-1]
        chip, force = np.zeros((nt, nd)), np.zeros((nt, H.shape[-2]))
        for k in range(nt):
            u, sv, vt = np.linalg.svd(H[k, 0])
            if sv[0] > 0 and sv[1:].max(initial=0.0) > 1e-9 * sv[0]:
                raise ParameterError(message("The directional matrix H of the model", "rank one "
                                             "(one chip thickness)", f"singular values {sv.tolist()}",
                                             "give chip_dir and force_dir explicitly."))
            c, f = vt[0], u[:, 0] * sv[0]
            ref = c[feed_axis] if abs(c[feed_axis]) > 1e-12 else c[np.argmax(np.abs(c))]
            if ref < 0:
                c, f = -c, -f
            chip[k], force[k] = c, f
        off = None
        if depth_offset and getattr(model, "depth_offset_fn", None) is not None:
            off = np.asarray(model.depth_offset_fn(t, float(speed_rpm)), float).reshape(nt)
        return cls(chip, force, None, off, chip[:, feed_axis].copy(), contact)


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
        Shapes ``(nc, nc)``, ``(nc, n_y)``, ``(n_u, nc)``, ``(n_u, n_y)`` (``nc`` may be 0).
    Ts : float
        Sample period (s); a multiple of the simulation step (checked by the simulator).
    fractional : FractionalTerm, optional
        Grunwald-Letnikov term added to ``u``.

    Examples
    --------
    >>> c = SampledController.static([[-1e5, -50.0]], 1e-4)
    >>> c.n_u, c.n_y, c.nc
    (1, 2, 0)
    """

    Ad: np.ndarray
    Bd: np.ndarray
    Cd: np.ndarray
    Dd: np.ndarray
    Ts: float
    fractional: FractionalTerm | None = None

    def __post_init__(self):
        own = "SampledController"
        Dd = _arr(own, "Dd", np.atleast_2d(np.asarray(self.Dd, float)), 2)
        nu, ny = Dd.shape
        nc = 0 if np.size(self.Ad) == 0 else np.atleast_2d(np.asarray(self.Ad, float)).shape[0]
        Ad = _arr(own, "Ad", np.asarray(self.Ad, float).reshape(nc, nc) if nc == 0 else self.Ad, 2, (nc, nc))
        Bd = _arr(own, "Bd", np.asarray(self.Bd, float).reshape(nc, ny) if nc == 0 else self.Bd, 2, (nc, ny))
        Cd = _arr(own, "Cd", np.asarray(self.Cd, float).reshape(nu, nc) if nc == 0 else self.Cd, 2, (nu, nc))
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
        return self.Ad.shape[0]

    @property
    def n_u(self) -> int:
        """Number of outputs (actuator commands)."""
        return self.Dd.shape[0]

    @property
    def n_y(self) -> int:
        """Number of inputs (sensors)."""
        return self.Dd.shape[1]

    @classmethod
    def static(cls, D, Ts: float, fractional: FractionalTerm | None = None) -> SampledController:
        """Static gain ``u = D y`` (e.g. PD on displacement and velocity sensors: ``[[-kp, -kd]]``)."""
        D = np.atleast_2d(np.asarray(D, float))
        nu, ny = D.shape
        return cls(np.zeros((0, 0)), np.zeros((0, ny)), np.zeros((nu, 0)), D, Ts, fractional)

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
