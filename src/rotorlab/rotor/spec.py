"""Validated description of a finite-element rotor: shaft, disks, bearings, supports.

A :class:`RotorSpec` lists the shaft sections (Timoshenko beam elements), rigid disks,
linear bearings (optionally on a flexible pedestal: a two-node spring plus a mass, thesis
eq 3.3), point masses (bearing elements), a flexible coupling to ground, unbalances,
Rayleigh damping coefficients and the gravity switch. All quantities are SI; a config file
may give strings with units (``"1478 mm"``). Positions are axial coordinates along the shaft
(m), measured from the left end of the first section.

The finite-element mesh (:func:`rotorlab.rotor.fe.build_fe_model`) places a node at every
section boundary and at every component position automatically; :meth:`RotorSpec.node_positions`
returns those positions.

Examples
--------
>>> spec = RotorSpec(
...     material={"rho": 7800, "E": 210e9, "nu": 0.3},
...     shaft=[{"length": 1.0, "diameter": 0.04, "n_elements": 4}],
...     disks=[{"name": "disk", "position": 0.5, "mass": 5.0, "outer_diameter": 0.15,
...             "thickness": 0.036}],
...     bearings=[{"name": "b1", "position": 0.0, "kxx": 1e7, "kyy": 1e7},
...               {"name": "b2", "position": 1.0, "kxx": 1e7, "kyy": 1e7}])
>>> spec.node_positions().tolist()
[0.0, 0.25, 0.5, 0.75, 1.0]
"""

from __future__ import annotations

from typing import Annotated, Literal

import numpy as np
from pydantic import Field, model_validator

from rotorlab.core.errors import ParameterError, message
from rotorlab.core.spec import Spec, Unit
from rotorlab.rotor.bearing_table import BearingTableSpec

#: Relative tolerance (of the shaft length) for positions that coincide (m / m).
POSITION_TOL = 1e-9

Positive = Field(gt=0)
NonNeg = Field(ge=0)


class MaterialSpec(Spec):
    """Isotropic shaft material.

    Parameters
    ----------
    rho : float
        Density (kg/m^3).
    E : float
        Young's modulus (Pa).
    G : float, optional
        Shear modulus (Pa). If omitted it is ``E / (2 (1 + nu))``.
    nu : float
        Poisson's ratio (-), used for ``G`` (if not given) and the shear coefficient.
    """

    rho: Annotated[float, Unit("kg/m^3"), Positive]
    E: Annotated[float, Unit("Pa"), Positive]
    G: Annotated[float, Unit("Pa"), Positive] | None = None
    nu: Annotated[float, Field(gt=-1.0, lt=0.5)] = 0.3

    @property
    def shear_modulus(self) -> float:
        """Shear modulus (Pa)."""
        return self.G if self.G is not None else self.E / (2.0 * (1.0 + self.nu))


class ShaftSection(Spec):
    """A cylindrical shaft section (solid or hollow) meshed into beam elements.

    Give either ``start`` and ``end`` or ``length`` (then the section starts where the
    previous one ends, the first at 0).

    Parameters
    ----------
    start, end : float, optional
        Axial coordinates of the section ends (m).
    length : float, optional
        Section length (m).
    diameter : float
        Outer diameter (m).
    inner_diameter : float
        Bore diameter (m), 0 for a solid shaft.
    n_elements : int
        Number of beam elements (before nodes are added at component positions; see
        :meth:`RotorSpec.mesh`).
    material : MaterialSpec, optional
        Material of this section; defaults to the rotor's material.
    """

    start: Annotated[float, Unit("m")] | None = None
    end: Annotated[float, Unit("m")] | None = None
    length: Annotated[float, Unit("m"), Positive] | None = None
    diameter: Annotated[float, Unit("m"), Positive]
    inner_diameter: Annotated[float, Unit("m"), NonNeg] = 0.0
    n_elements: Annotated[int, Field(ge=1)] = 1
    material: MaterialSpec | None = None

    @model_validator(mode="after")
    def _check(self):
        if self.length is None and (self.start is None or self.end is None):
            raise ParameterError(message(
                "The extent of a ShaftSection", "given by 'length' or by 'start' and 'end' (m)",
                {"start": self.start, "end": self.end, "length": self.length},
                "give length = 0.7 or start = 0.0, end = 0.7."))
        if self.start is not None and self.end is not None:
            if self.end <= self.start:
                raise ParameterError(message(
                    "The 'end' of a ShaftSection", f"greater than its start {self.start} m",
                    self.end, "give end > start."))
            if self.length is not None and abs(self.end - self.start - self.length) > 1e-9 * self.length:
                raise ParameterError(message(
                    "The 'length' of a ShaftSection", f"end - start = {self.end - self.start} m",
                    self.length, "give either length or start/end, not conflicting values."))
        if self.inner_diameter >= self.diameter:
            raise ParameterError(message(
                "The 'inner_diameter' of a ShaftSection", f"smaller than the diameter {self.diameter} m",
                self.inner_diameter, "give a bore smaller than the outer diameter (0 for solid)."))
        return self


class DiskSpec(Spec):
    """A rigid disk on a shaft node (Lalanne & Ferraris 1998, ch. 2).

    Give the inertias ``ip``/``id`` directly or the geometry ``outer_diameter`` and
    ``thickness`` (inertias of a uniform annular disk of the given mass:
    ``Ip = m (R^2 + r^2) / 2``, ``Id = m (3 (R^2 + r^2) + h^2) / 12``).

    Parameters
    ----------
    name : str
        Station name.
    position : float
        Axial position (m).
    mass : float
        Mass (kg).
    ip, id : float, optional
        Polar and diametral moments of inertia (kg m^2).
    outer_diameter, thickness : float, optional
        Disk geometry (m).
    inner_diameter : float
        Bore (m) used with the geometry; defaults to 0.
    """

    name: str
    position: Annotated[float, Unit("m")]
    mass: Annotated[float, Unit("kg"), Positive]
    ip: Annotated[float, Unit("kg*m^2"), NonNeg] | None = None
    id: Annotated[float, Unit("kg*m^2"), NonNeg] | None = None
    outer_diameter: Annotated[float, Unit("m"), Positive] | None = None
    thickness: Annotated[float, Unit("m"), Positive] | None = None
    inner_diameter: Annotated[float, Unit("m"), NonNeg] = 0.0

    @model_validator(mode="after")
    def _check(self):
        has_inertia = self.ip is not None and self.id is not None
        has_geom = self.outer_diameter is not None and self.thickness is not None
        if not (has_inertia or has_geom):
            raise ParameterError(message(
                f"The inertia of disk '{self.name}'", "given as ip and id (kg m^2) or as "
                "outer_diameter and thickness (m)",
                {"ip": self.ip, "id": self.id, "outer_diameter": self.outer_diameter,
                 "thickness": self.thickness},
                "add ip/id, or outer_diameter/thickness."))
        if has_geom and self.inner_diameter >= self.outer_diameter:
            raise ParameterError(message(
                f"The 'inner_diameter' of disk '{self.name}'",
                f"smaller than its outer diameter {self.outer_diameter} m", self.inner_diameter,
                "give a smaller bore."))
        return self

    @property
    def inertias(self) -> tuple[float, float]:
        """(polar, diametral) moments of inertia (kg m^2)."""
        if self.ip is not None and self.id is not None:
            return self.ip, self.id
        r2 = (self.outer_diameter / 2) ** 2 + (self.inner_diameter / 2) ** 2
        ip = self.mass * r2 / 2.0
        idd = self.mass * (3.0 * r2 + self.thickness**2) / 12.0
        return ip, idd


class PedestalSpec(Spec):
    """Flexible bearing support: a mass on a spring (and damper) to ground.

    The bearing connects the shaft node to the pedestal mass (two-node spring, thesis eq 3.3).

    Parameters
    ----------
    name : str, optional
        Station name of the pedestal; default ``"<bearing>_pedestal"``.
    mass : float
        Pedestal mass (kg).
    kxx, kyy : float
        Support stiffness to ground, horizontal and vertical (N/m). ``kyy`` defaults to ``kxx``.
    cxx, cyy : float
        Support damping (N s/m). ``cyy`` defaults to ``cxx``.
    """

    name: str | None = None
    mass: Annotated[float, Unit("kg"), Positive]
    kxx: Annotated[float, Unit("N/m"), Positive]
    kyy: Annotated[float, Unit("N/m"), Positive] | None = None
    cxx: Annotated[float, Unit("N*s/m"), NonNeg] = 0.0
    cyy: Annotated[float, Unit("N*s/m"), NonNeg] | None = None


class BearingSpec(Spec):
    """A linear bearing between a shaft node and ground or a pedestal.

    ``kind = "ball"`` marks a rolling-element bearing whose stiffness given here is the
    linearised one (used for modal analysis); the run-up may omit it
    (``build_fe_model(spec, omit_bearings=[name])``) and insert the nonlinear ball-bearing
    force between the shaft node and the pedestal instead.

    Parameters
    ----------
    name : str
        Station name of the shaft node at the bearing.
    position : float
        Axial position (m).
    kxx, kyy : float
        Direct stiffness (N/m); ``kyy`` defaults to ``kxx``.
    kxy, kyx : float
        Cross-coupled stiffness (N/m).
    cxx, cyy, cxy, cyx : float
        Damping (N s/m); ``cyy`` defaults to ``cxx``.
    kind : {"linear", "ball"}
        Bearing type.
    pedestal : PedestalSpec, optional
        Flexible support; without it the bearing acts to ground.
    table : BearingTableSpec, optional
        Speed-dependent coefficients (:mod:`rotorlab.rotor.bearing_table`), instead of the
        constant ``kxx`` ... ``cyx`` (give one or the other).
    """

    name: str
    position: Annotated[float, Unit("m")]
    kxx: Annotated[float, Unit("N/m"), Positive] | None = None
    kyy: Annotated[float, Unit("N/m"), Positive] | None = None
    kxy: Annotated[float, Unit("N/m")] = 0.0
    kyx: Annotated[float, Unit("N/m")] = 0.0
    cxx: Annotated[float, Unit("N*s/m"), NonNeg] = 0.0
    cyy: Annotated[float, Unit("N*s/m"), NonNeg] | None = None
    cxy: Annotated[float, Unit("N*s/m")] = 0.0
    cyx: Annotated[float, Unit("N*s/m")] = 0.0
    kind: Literal["linear", "ball"] = "linear"
    pedestal: PedestalSpec | None = None
    table: BearingTableSpec | None = None

    @model_validator(mode="after")
    def _check_coefficients(self):
        given = [f for f in ("kxx", "kyy", "kxy", "kyx", "cxx", "cyy", "cxy", "cyx")
                 if f in self.model_fields_set]
        if self.table is None and self.kxx is None:
            raise ParameterError(message(
                f"The bearing '{self.name}'", "a stiffness kxx (N/m) or a speed table "
                "(table = {speeds_hz = [...], kxx = [...], ...})", "neither",
                "give kxx (and optionally kyy, cxx ...) or a [bearings.table]."))
        if self.table is not None and given:
            raise ParameterError(message(
                f"The bearing '{self.name}'", "either constant coefficients or a speed table",
                f"both (table and {', '.join(given)})", "put every coefficient in the table."))
        return self

    @property
    def pedestal_name(self) -> str | None:
        """Station name of the pedestal (None without pedestal)."""
        if self.pedestal is None:
            return None
        return self.pedestal.name or f"{self.name}_pedestal"

    def stiffness_matrix(self, omega: float = 0.0) -> np.ndarray:
        """2x2 stiffness [[kxx, kxy], [kyx, kyy]] (N/m) (of the table at ``omega`` rad/s)."""
        if self.table is not None:
            return self.table.coefficients(omega)[0]
        kyy = self.kxx if self.kyy is None else self.kyy
        return np.array([[self.kxx, self.kxy], [self.kyx, kyy]])

    def damping_matrix(self, omega: float = 0.0) -> np.ndarray:
        """2x2 damping [[cxx, cxy], [cyx, cyy]] (N s/m) (of the table at ``omega`` rad/s)."""
        if self.table is not None:
            return self.table.coefficients(omega)[1]
        cyy = self.cxx if self.cyy is None else self.cyy
        return np.array([[self.cxx, self.cxy], [self.cyx, cyy]])


class PointMassSpec(Spec):
    """A lumped translational mass on a shaft node (e.g. a bearing element, 1.5 kg).

    Parameters
    ----------
    name : str, optional
        Station name; without one the mass is added to the node silently (the node keeps
        the name of a component already there).
    position : float
        Axial position (m).
    mass : float
        Mass (kg).
    """

    name: str | None = None
    position: Annotated[float, Unit("m")]
    mass: Annotated[float, Unit("kg"), Positive]


class CouplingSpec(Spec):
    """Flexible coupling: a mass on the shaft node with a spring (and damper) to ground.

    Parameters
    ----------
    name : str
        Station name.
    position : float
        Axial position (m).
    mass : float
        Coupling mass added to the node (kg).
    stiffness : float
        Lateral stiffness to ground, both directions (N/m).
    damping : float
        Lateral damping to ground (N s/m).
    """

    name: str = "coupling"
    position: Annotated[float, Unit("m")]
    mass: Annotated[float, Unit("kg"), Positive]
    stiffness: Annotated[float, Unit("N/m"), Positive]
    damping: Annotated[float, Unit("N*s/m"), NonNeg] = 0.0


class UnbalanceSpec(Spec):
    """Point unbalance ``mass * eccentricity`` at a station.

    Parameters
    ----------
    station : str
        Name of a disk, bearing, coupling or point mass.
    mass : float
        Unbalance mass (kg).
    eccentricity : float
        Radius of the unbalance mass (m).
    phase : float
        Angular position at zero spin angle (rad).
    """

    station: str
    mass: Annotated[float, Unit("kg"), Positive]
    eccentricity: Annotated[float, Unit("m"), Positive]
    phase: Annotated[float, Unit("rad")] = 0.0


class RotorSpec(Spec):
    """A complete finite-element rotor.

    Parameters
    ----------
    name : str
        Model name.
    material : MaterialSpec
        Default shaft material.
    shaft : list of ShaftSection
        Contiguous sections, left to right (no gaps, no overlaps).
    disks, bearings, point_masses, couplings, unbalances : lists
        Components (see their classes). Unbalances load time simulations (run-ups); modal,
        Campbell and FRF analyses do not use them.
    alpha : float
        Rayleigh mass-proportional coefficient of the shaft damping (1/s). Default 0.
    beta : float
        Rayleigh stiffness-proportional coefficient of the shaft damping (s). Default 0:
        **the shaft is undamped unless alpha or beta is given** (only bearings, pedestals and
        couplings then damp the modes; the chapter-3 rotor uses alpha 1.36, beta 1.75e-5).
    gravity : bool
        Include the static gravity load (-v direction, g = 9.81 m/s^2).
    shear_deformation : bool
        Timoshenko (True) or Euler-Bernoulli (False) elements.
    rotary_inertia : bool
        Include the rotary inertia of the shaft.
    """

    name: str = "rotor"
    material: MaterialSpec
    shaft: Annotated[list[ShaftSection], Field(min_length=1)]
    disks: list[DiskSpec] = []
    bearings: list[BearingSpec] = []
    point_masses: list[PointMassSpec] = []
    couplings: list[CouplingSpec] = []
    unbalances: list[UnbalanceSpec] = []
    alpha: Annotated[float, Unit("1/s"), NonNeg] = 0.0
    beta: Annotated[float, Unit("s"), NonNeg] = 0.0
    gravity: bool = False
    shear_deformation: bool = True
    rotary_inertia: bool = True

    # -- geometry -------------------------------------------------------------------------
    def section_bounds(self) -> list[tuple[float, float]]:
        """(start, end) of every shaft section (m), resolving consecutive lengths."""
        out = []
        cursor = 0.0
        for s in self.shaft:
            start = s.start if s.start is not None else cursor
            end = s.end if s.end is not None else start + s.length
            out.append((start, end))
            cursor = end
        return out

    @property
    def length(self) -> float:
        """Total shaft length (m)."""
        b = self.section_bounds()
        return b[-1][1] - b[0][0]

    def component_positions(self) -> dict[str, float]:
        """Station name -> axial position (m) of every named shaft component."""
        out = {}
        for group in (self.disks, self.bearings, self.couplings):
            for c in group:
                out[c.name] = c.position
        for p in self.point_masses:
            if p.name:
                out[p.name] = p.position
        return out

    def mesh(self) -> tuple[np.ndarray, list[int]]:
        """Node positions (m) and the section index of every element.

        Each section is split at the component positions inside it; its ``n_elements``
        are shared among the pieces in proportion to their lengths (at least one each).
        """
        positions = sorted({c.position for g in (self.disks, self.bearings, self.couplings,
                                                   self.point_masses) for c in g})
        tol = POSITION_TOL * self.length
        nodes: list[float] = []
        elem_sec: list[int] = []
        for i, (a, b) in enumerate(self.section_bounds()):
            cuts = [a] + [p for p in positions if a + tol < p < b - tol] + [b]
            pieces = np.diff(cuts)
            n_total = max(self.shaft[i].n_elements, len(pieces))
            counts = _share(pieces, n_total)
            for j, n in enumerate(counts):
                pts = np.linspace(cuts[j], cuts[j + 1], n + 1)
                start = 0 if (not nodes) else 1
                nodes.extend(pts[start:].tolist())
                elem_sec.extend([i] * n)
        return np.asarray(nodes), elem_sec

    def node_positions(self) -> np.ndarray:
        """Axial positions of the mesh nodes (m), shape (n_nodes,)."""
        return self.mesh()[0]

    # -- validation -----------------------------------------------------------------------
    @model_validator(mode="after")
    def _check(self):
        bounds = self.section_bounds()
        scale = max(abs(bounds[-1][1]), 1.0)
        for i in range(1, len(bounds)):
            prev_end, start = bounds[i - 1][1], bounds[i][0]
            if abs(start - prev_end) > POSITION_TOL * scale:
                kind = "overlaps" if start < prev_end else "leaves a gap after"
                raise ParameterError(message(
                    f"The field 'shaft[{i}].start' ({start} m) {kind} the previous section "
                    f"ending at {prev_end} m; it", f"equal to {prev_end} m", start,
                    "make consecutive sections touch (or give only their lengths)."))
        lo, hi = bounds[0][0], bounds[-1][1]
        tol = POSITION_TOL * scale
        names: dict[str, str] = {}
        groups = (("disks", self.disks), ("bearings", self.bearings),
                  ("couplings", self.couplings), ("point_masses", self.point_masses))
        for field, group in groups:
            for k, c in enumerate(group):
                if not (lo - tol <= c.position <= hi + tol):
                    raise ParameterError(message(
                        f"The field '{field}[{k}].position' of '{getattr(c, 'name', None) or field}'",
                        f"on the shaft, within [{lo}, {hi}] m", c.position,
                        "place the component on the shaft or extend the shaft sections."))
                nm = getattr(c, "name", None)
                if nm:
                    if nm in names:
                        raise ParameterError(message(
                            f"The station name '{nm}' ({field}[{k}])",
                            f"unique (it is already used by {names[nm]})", nm,
                            "give every disk, bearing, pedestal, coupling and point mass its own name."))
                    names[nm] = f"{field}[{k}]"
        for k, b in enumerate(self.bearings):
            pn = b.pedestal_name
            if pn is not None:
                if pn in names:
                    raise ParameterError(message(
                        f"The pedestal name '{pn}' (bearings[{k}].pedestal)",
                        f"unique (it is already used by {names[pn]})", pn,
                        "give the pedestal its own name."))
                names[pn] = f"bearings[{k}].pedestal"
        shaft_stations = sorted(n for n, where in names.items() if not where.endswith(".pedestal"))
        for k, u in enumerate(self.unbalances):
            if u.station not in shaft_stations:
                raise ParameterError(message(
                    f"The field 'unbalances[{k}].station'",
                    f"the name of a shaft component ({shaft_stations})",
                    u.station, "name a disk, bearing, coupling or named point mass."))
        return self


def _share(pieces: np.ndarray, n_total: int) -> list[int]:
    """Split ``n_total`` elements among pieces in proportion to length, >= 1 each."""
    n = len(pieces)
    counts = np.ones(n, dtype=int)
    remaining = n_total - n
    if remaining > 0:
        ideal = pieces / pieces.sum() * n_total
        for _ in range(remaining):
            counts[np.argmax(ideal - counts)] += 1
    return counts.tolist()
