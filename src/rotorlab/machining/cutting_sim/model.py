"""Inputs of the cutting simulator: the plant (structure) and the process geometry.

Every class validates its arrays when built (:class:`~rotorlab.core.errors.ParameterError` with
the what / expected / got / fix message) and is frozen; SI units throughout.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rotorlab.core.errors import ParameterError, message

__all__ = ["CuttingPlant", "ProcessGeometry", "CONTACTS"]

#: Chip/contact models of :class:`ProcessGeometry`.
CONTACTS = ("linear", "fly_over")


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
    def stack(cls, plants, s_grid) -> CuttingPlant:
        """Scheduled plant from unscheduled plants (same sizes) at the grid values ``s_grid``.

        Examples
        --------
        >>> p = [CuttingPlant([[0, 1], [-k, -40.0]], [[0], [1.0]], None, [[1.0, 0]]) for k in (4e6, 5e6)]
        >>> CuttingPlant.stack(p, [0.0, 1.0]).n_s
        2
        """
        plants = list(plants)
        if not plants or any(not isinstance(p, cls) or p.n_s != 1 for p in plants):
            raise ParameterError(message("The 'plants' of CuttingPlant.stack", "unscheduled CuttingPlant objects",
                                         [type(p).__name__ for p in plants][:4], "give one plant per grid point."))
        shapes = {tuple(getattr(p, k).shape for k in ("A", "Bf", "Bu", "Cd", "Cy", "Ca")) for p in plants}
        if len(shapes) != 1:
            raise ParameterError(message("The plants of CuttingPlant.stack", "equal matrix sizes", sorted(shapes)[:2],
                                         "use the same states, forces, actuators and sensors at every point."))
        return cls(*(np.stack([getattr(p, k)[0] for p in plants]) for k in ("A", "Bf", "Bu", "Cd", "Cy", "Ca")),
                   s_grid=s_grid)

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
