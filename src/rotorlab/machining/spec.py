"""Validated descriptions of the machining processes and of a stability-lobe computation.

Three process specs (thesis chapters 7-9) and a :class:`LobesSpec` that names one of them
(``process = "turning" | "boring" | "milling"``), the spindle-speed range (rpm), the depth
range (m), the stability method and its resolution, and an optional sweep over a second
parameter (for example the tool location along the turned shaft).

All quantities are SI; config files may give strings with units (``"20 um"``, ``"600 rpm"``).
Angles are in degrees (``*_deg``) because that is how tool angles are quoted.

Examples
--------
>>> spec = LobesSpec(process={"process": "milling"}, speed_min_rpm=2900, speed_max_rpm=3800)
>>> spec.process.n_teeth, spec.method
(1, 'spectral')
"""

from __future__ import annotations

import math
import warnings
from typing import Annotated, Literal

from pydantic import Field, model_validator

from rotorlab.core.errors import ParameterError, message
from rotorlab.core.spec import Spec, Unit

__all__ = [
    "CuttingCoefficients",
    "ControllerSpec",
    "TurningSpec",
    "BoringSpec",
    "OvalitySpec",
    "EccentricitySpec",
    "MillingSpec",
    "ModeSpec",
    "ModalProcessSpec",
    "FrfProcessSpec",
    "SweepSpec",
    "LobesSpec",
    "DiscretizationWarning",
    "METHODS",
]

Positive = Field(gt=0)
NonNeg = Field(ge=0)
Ratio = Field(ge=0, lt=1)

#: Stability methods understood by :mod:`rotorlab.stability` (see ``rotorlab lobes --help``).
METHODS = ("semi0", "semi1", "full", "spectral", "tlusty", "zoa")


class DiscretizationWarning(UserWarning):
    """The requested resolution is probably too coarse for the requested accuracy."""


class CuttingCoefficients(Spec):
    """Oblique cutting force coefficients and tool angles (thesis eq 7.6-7.13, Eynian & Altintas 2009).

    ``kn`` default 1544e6 N/m^2: chapter 8 (and CASES.md) quote 1544e6 "from practical results";
    chapter 7 prints 544e6. We take 1544e6 for both chapters: a feed/tangential ratio
    Kn/Kt = 0.54 is typical of steel in oblique turning whereas 0.19 is not, and a dropped
    leading digit is the likelier typo. Give ``kn = 544e6`` to reproduce the other reading.

    Parameters
    ----------
    kn, kr, kt : float
        Coefficients along the local n, r, t axes (N/m^2).
    alpha_deg, beta_deg, gamma_deg : float
        Approach, inclination and normal rake angles (deg).
    """

    kn: Annotated[float, Unit("N/m^2"), NonNeg] = 1544e6
    kr: Annotated[float, Unit("N/m^2"), NonNeg] = 124e6
    kt: Annotated[float, Unit("N/m^2"), NonNeg] = 2881e6
    alpha_deg: Annotated[float, Field(ge=0, lt=90)] = 30.0
    beta_deg: Annotated[float, Field(gt=-90, lt=90)] = 30.0
    gamma_deg: Annotated[float, Field(gt=-90, lt=90)] = 30.0


class ControllerSpec(Spec):
    """Feedback through the electromagnetic actuator: PD or fractional PD^lambda (eq 8.30-8.33).

    ``u = -(kp y + kd D^lam y)`` with ``y`` the measured displacement; ``lam = 1`` is PD.

    Parameters
    ----------
    kind : {"pd", "fopd"}
        Controller type.
    kp : float
        Proportional gain (N/m).
    kd : float
        Derivative gain (N s^lam/m).
    lam : float
        Fractional order (-), 0 < lam < 2 (only for "fopd").
    band_hz : tuple of float
        Oustaloup approximation band (Hz) for "fopd".
    order : int
        Oustaloup order for "fopd".
    """

    kind: Literal["pd", "fopd"] = "pd"
    kp: Annotated[float, Unit("N/m"), NonNeg] = 0.0
    kd: Annotated[float, NonNeg] = 0.0
    lam: Annotated[float, Field(gt=0, lt=2)] = 1.0
    band_hz: tuple[float, float] = (1.0, 1.0e4)
    order: Annotated[int, Field(ge=1, le=10)] = 5

    @model_validator(mode="after")
    def _band(self):
        lo, hi = self.band_hz
        if not (0 < lo < hi):
            raise ParameterError(message("The controller 'band_hz'", "two frequencies 0 < low < high (Hz)",
                                         self.band_hz, "write band_hz = [1.0, 10000.0]."))
        return self


class TurningSpec(Spec):
    """Turning of a flexible stepped shaft with a flexible tool (thesis chapter 7).

    Shaft positions are measured from the left (chuck) end; steps left to right.

    Parameters
    ----------
    step_lengths : list of float
        Step lengths (m); default 5 x 100 mm (Table 7.2).
    step_diameters : list of float
        Diameters before the first pass (m); default 35/30/25/20/15 mm.
    final_diameters : list of float
        Diameters after the last pass (m); default 30/25/20/15/15 mm.
    n_passes : int
        Passes from the initial to the final diameters (10: 0.25 mm radial per pass).
    pass_number : float
        Pass in progress, 0 (uncut shaft) .. n_passes; during pass p the side already passed
        by the tool has the diameters after pass p, the other side those after pass p - 1.
    tool_location : float
        Tool position from the left end (m).
    feed_toward : {"left", "right"}
        Direction of the tool travel (toward the chuck by default).
    left_end, right_end : {"clamped", "pinned", "free"}
        Shaft supports (assumed: chuck clamped, tailstock centre pinned; the thesis does not say).
    E, rho : float
        Shaft Young's modulus (Pa) and density (kg/m^3) (steel).
    shaft_damping_ratio : float
        Modal damping of the shaft (-); not given by the thesis, assumed 0.02.
    n_shaft_modes : int
        Shaft bending modes per direction (1 in the thesis, eq 7.23).
    elements_per_step : int
        Beam elements per step.
    tool_mass, tool_damping, tool_stiffness : float
        Tool in the feed (z) direction: kg, N s/m, N/m (Meng et al. 2017).
    actuator_offset : float
        Actuator/sensor distance from the tool along the shaft (m), for f3 of eq 7.27.
    coefficients : CuttingCoefficients
        Cutting force coefficients and tool angles.
    controller : ControllerSpec, optional
        Feedback from the shaft deflection at the actuator to the actuator force (x direction).
    """

    process: Literal["turning"] = "turning"
    step_lengths: Annotated[list[float], Unit("m")] = [0.1, 0.1, 0.1, 0.1, 0.1]
    step_diameters: Annotated[list[float], Unit("m")] = [0.035, 0.030, 0.025, 0.020, 0.015]
    final_diameters: Annotated[list[float], Unit("m")] = [0.030, 0.025, 0.020, 0.015, 0.015]
    n_passes: Annotated[int, Field(ge=1)] = 10
    pass_number: Annotated[float, NonNeg] = 0.0
    tool_location: Annotated[float, Unit("m"), NonNeg] = 0.3
    feed_toward: Literal["left", "right"] = "left"
    left_end: Literal["clamped", "pinned", "free"] = "clamped"
    right_end: Literal["clamped", "pinned", "free"] = "pinned"
    E: Annotated[float, Unit("Pa"), Positive] = 210e9
    rho: Annotated[float, Unit("kg/m^3"), Positive] = 7800.0
    shaft_damping_ratio: Annotated[float, Ratio] = 0.02
    n_shaft_modes: Annotated[int, Field(ge=1, le=10)] = 1
    elements_per_step: Annotated[int, Field(ge=1, le=100)] = 10
    tool_mass: Annotated[float, Unit("kg"), Positive] = 50.0
    tool_damping: Annotated[float, Unit("N*s/m"), NonNeg] = 2000.0
    tool_stiffness: Annotated[float, Unit("N/m"), Positive] = 2e7
    actuator_offset: Annotated[float, Unit("m")] = 0.0
    coefficients: CuttingCoefficients = CuttingCoefficients()
    controller: ControllerSpec | None = None

    @model_validator(mode="after")
    def _geometry(self):
        n = len(self.step_lengths)
        if n == 0 or len(self.step_diameters) != n or len(self.final_diameters) != n:
            raise ParameterError(message("The shaft steps", "equally long lists step_lengths, "
                                         "step_diameters and final_diameters",
                                         (len(self.step_lengths), len(self.step_diameters),
                                          len(self.final_diameters)), "give one value per step."))
        for name in ("step_lengths", "step_diameters", "final_diameters"):
            if any(not (v > 0) for v in getattr(self, name)):
                raise ParameterError(message(f"The field '{name}'", "numbers > 0 (m)",
                                             getattr(self, name), "give positive sizes in metres."))
        if any(f > d for f, d in zip(self.final_diameters, self.step_diameters, strict=True)):
            raise ParameterError(message("The field 'final_diameters'", "no larger than step_diameters (m)",
                                         self.final_diameters, "turning only removes material."))
        L = sum(self.step_lengths)
        if self.tool_location > L:
            raise ParameterError(message("The field 'tool_location'", f"within [0, {L:g}] m",
                                         self.tool_location, "give a position on the shaft."))
        if self.pass_number > self.n_passes:
            raise ParameterError(message("The field 'pass_number'", f"between 0 and n_passes = {self.n_passes}",
                                         self.pass_number, "give the pass in progress."))
        return self


class OvalitySpec(Spec):
    """Oval bore (thesis eq 8.6-8.9): semi-axes ``major_radius`` > ``minor_radius`` (m)."""

    major_radius: Annotated[float, Unit("m"), Positive] = 0.100
    minor_radius: Annotated[float, Unit("m"), Positive] = 0.0999

    @model_validator(mode="after")
    def _order(self):
        if not self.minor_radius < self.major_radius:
            raise ParameterError(message("The ovality 'minor_radius'", "smaller than major_radius (m)",
                                         (self.minor_radius, self.major_radius), "swap or correct the radii."))
        return self


class EccentricitySpec(Spec):
    """Eccentric bore (thesis eq 8.10-8.14): bore radius (m) and eccentricity Delta (m)."""

    bore_radius: Annotated[float, Unit("m"), Positive] = 0.0999
    eccentricity: Annotated[float, Unit("m"), Positive] = 5e-5


class BoringSpec(Spec):
    """Boring with a flexible bar, stationary (SB) or rotating (RB) (thesis chapter 8).

    Parameters
    ----------
    bar_length, bar_diameter : float
        Cantilever boring bar (m).
    E, rho : float
        Young's modulus (Pa), density (kg/m^3).
    damping_ratio : float
        Modal damping (-) (0.0318 identified, Table 8.2).
    actuator_location : float
        Actuator distance from the clamp (m) (60 mm).
    edge_radius : float
        Distance mu of the cutting edge from the bar axis (m); not given in the thesis,
        assumed equal to the bar radius.
    n_elements : int
        Beam elements of the bar.
    frequency_hz : float, optional
        Override the computed first natural frequency (Hz), e.g. 147.1 measured.
    mode_shapes : tuple of 3 floats, optional
        Override (psi1 tip deflection, psi2 tip slope, psi3 actuator) (kg^-1/2).
    rotating : bool
        Rotating bar (RB, eq 8.15-8.18) instead of a stationary bar (SB).
    rb_frame : {"thesis", "rotating"}
        RB chip model: "thesis" (eq 8.17-8.18, fixed x in the chip, forces rotated) or
        "rotating" (displacements projected onto the rotating tool frame as well).
    sensor : {"tip", "actuator"}
        What the controller measures: the tip deflection (eq 8.30) or the bar at the actuator.
    ovality, eccentricity : optional
        Bore errors making the width of cut periodic (eq 8.9, 8.14).
    reference_depth : float
        Minimum width of cut b (m) of eq 8.14 (the eccentric semi-axes) and of the legacy
        ratio form b(t)/b (0.2 mm).
    bore_error_model : {"additive", "ratio"}
        "additive" (exact): width ``w + delta(chi t)``; "ratio": the former ``w b(t)/b``.
    coefficients : CuttingCoefficients
    controller : ControllerSpec, optional
    """

    process: Literal["boring"] = "boring"
    bar_length: Annotated[float, Unit("m"), Positive] = 0.6
    bar_diameter: Annotated[float, Unit("m"), Positive] = 0.070
    E: Annotated[float, Unit("Pa"), Positive] = 210e9
    rho: Annotated[float, Unit("kg/m^3"), Positive] = 7800.0
    damping_ratio: Annotated[float, Ratio] = 0.0318
    actuator_location: Annotated[float, Unit("m"), NonNeg] = 0.060
    edge_radius: Annotated[float, Unit("m"), Positive] = 0.035
    n_elements: Annotated[int, Field(ge=2, le=400)] = 30
    frequency_hz: Annotated[float, Unit("Hz"), Positive] | None = None
    mode_shapes: tuple[float, float, float] | None = None
    rotating: bool = False
    rb_frame: Literal["thesis", "rotating"] = "thesis"
    sensor: Literal["tip", "actuator"] = "tip"
    ovality: OvalitySpec | None = None
    eccentricity: EccentricitySpec | None = None
    reference_depth: Annotated[float, Unit("m"), Positive] = 2e-4
    bore_error_model: Literal["additive", "ratio"] = "additive"
    coefficients: CuttingCoefficients = CuttingCoefficients()
    controller: ControllerSpec | None = None

    @model_validator(mode="after")
    def _checks(self):
        if self.eccentricity is not None and self.eccentricity.eccentricity > self.reference_depth:
            raise ParameterError(message("The 'eccentricity'", f"at most the depth of cut "
                                         f"reference_depth = {self.reference_depth:g} m (else the "
                                         "tool leaves the cut every revolution)",
                                         self.eccentricity.eccentricity,
                                         "give the eccentricity in metres (e.g. \"0.05 mm\") or a larger depth."))
        if self.actuator_location > self.bar_length:
            raise ParameterError(message("The field 'actuator_location'", f"within the bar [0, {self.bar_length:g}] m",
                                         self.actuator_location, "give the distance from the clamp."))
        if self.ovality is not None and self.eccentricity is not None:
            raise ParameterError(message("The fields 'ovality' and 'eccentricity'", "at most one of them",
                                         "both", "model one bore error at a time."))
        if self.mode_shapes is not None and any(not math.isfinite(v) or v == 0 for v in self.mode_shapes):
            raise ParameterError(message("The field 'mode_shapes'", "three finite non-zero values (kg^-1/2)",
                                         self.mode_shapes, "give psi1, psi2, psi3 or omit the field."))
        return self


class MillingSpec(Spec):
    """2-DOF milling with straight teeth (thesis eq 9.1-9.5, Insperger et al. 2004).

    Defaults: the chapter 9 validation case (19.05 mm end mill, one effective flute,
    up-milling, a/D 0.237, Al 7075-T6).

    Parameters
    ----------
    n_teeth : int
        Number of (effective) teeth.
    pitch_deg : list of float, optional
        Variable pitch (deg), one per tooth, summing to 360; one delay per tooth.
    mode : {"up", "down"}
        Up- or down-milling.
    radial_immersion : float
        a/D (-), in (0, 1].
    kt, kn : float
        Tangential and normal cutting coefficients (N/m^2).
    frequency_hz, damping_ratio, modal_mass : float
        Tool mode in x (feed) direction (Hz, -, kg).
    frequency_y_hz, damping_ratio_y, modal_mass_y : float, optional
        Mode in y; default equal to x (equal modes, eq 9.1).
    stiffness, stiffness_y : float, optional
        Modal stiffness (N/m) instead of ``modal_mass`` / ``modal_mass_y`` (give one of the
        two): the mass is ``k / (2 pi f)^2`` with the mode's ``frequency_hz``. Read back as
        the properties :attr:`stiffness` and :attr:`stiffness_y`.

    Examples
    --------
    >>> m = MillingSpec(frequency_hz=922.0, stiffness="1.34e6 N/m")
    >>> round(m.modal_mass, 5), round(m.stiffness)
    (0.03993, 1340000)
    """

    process: Literal["milling"] = "milling"
    n_teeth: Annotated[int, Field(ge=1, le=40)] = 1
    pitch_deg: list[float] | None = None
    mode: Literal["up", "down"] = "up"
    radial_immersion: Annotated[float, Field(gt=0, le=1)] = 0.237
    kt: Annotated[float, Unit("N/m^2"), Positive] = 5.6e8
    kn: Annotated[float, Unit("N/m^2"), NonNeg] = 2.1e8
    frequency_hz: Annotated[float, Unit("Hz"), Positive] = 146.0
    damping_ratio: Annotated[float, Ratio] = 0.003
    modal_mass: Annotated[float, Unit("kg"), Positive] = 2.6
    frequency_y_hz: Annotated[float, Unit("Hz"), Positive] | None = None
    damping_ratio_y: Annotated[float, Ratio] | None = None
    modal_mass_y: Annotated[float, Unit("kg"), Positive] | None = None

    @model_validator(mode="before")
    @classmethod
    def _from_stiffness(cls, data):
        """Turn ``stiffness`` (N/m) into ``modal_mass`` = k / (2 pi f)^2 (same for ``_y``)."""
        if not isinstance(data, dict) or not ({"stiffness", "stiffness_y"} & set(data)):
            return data
        from rotorlab.core.units import to_unit

        data = dict(data)
        for k_name, m_name, f_names in (("stiffness", "modal_mass", ("frequency_hz",)),
                                        ("stiffness_y", "modal_mass_y",
                                         ("frequency_y_hz", "frequency_hz"))):
            if k_name not in data:
                continue
            raw = data.pop(k_name)
            if data.get(m_name) is not None:
                raise ParameterError(message(
                    f"The fields '{m_name}' and '{k_name}'", "one of them (the other follows "
                    "from the natural frequency)", {m_name: data[m_name], k_name: raw},
                    f"give either {m_name} (kg) or {k_name} (N/m), not both."))
            k = to_unit(raw, "N/m", k_name)
            if not k > 0:
                raise ParameterError(message(f"The field '{k_name}'", "a number > 0 (N/m)", raw,
                                             f"give the tool's modal stiffness, e.g. {k_name} = "
                                             "\"1.3e6 N/m\"."))
            f_raw = next((data[f] for f in f_names if data.get(f) is not None),
                         cls.model_fields["frequency_hz"].default)
            f = to_unit(f_raw, "Hz", f_names[0])
            if f > 0:  # otherwise the frequency field reports the problem
                data[m_name] = k / (2.0 * math.pi * f) ** 2
        return data

    @property
    def stiffness(self) -> float:
        """Modal stiffness of the x mode, ``m (2 pi f)^2`` (N/m)."""
        return self.modal_mass * (2.0 * math.pi * self.frequency_hz) ** 2

    @property
    def stiffness_y(self) -> float:
        """Modal stiffness of the y mode (N/m)."""
        m = self.modal_mass_y if self.modal_mass_y is not None else self.modal_mass
        f = self.frequency_y_hz if self.frequency_y_hz is not None else self.frequency_hz
        return m * (2.0 * math.pi * f) ** 2

    @model_validator(mode="after")
    def _pitch(self):
        if self.pitch_deg is not None:
            p = self.pitch_deg
            if len(p) != self.n_teeth or any(v <= 0 for v in p) or abs(sum(p) - 360.0) > 1e-6:
                raise ParameterError(message("The field 'pitch_deg'",
                                             f"{self.n_teeth} positive angles (deg) summing to 360",
                                             p, "give one pitch angle per tooth, or omit it for equal pitch."))
        return self


class ModeSpec(Spec):
    """One structural mode seen at the cutting point, acting in one direction.

    Parameters
    ----------
    direction : {"x", "y"}
        Cutting direction the mode moves in (turning/boring: "x" only, the chip-thickness
        direction; milling: x feed, y normal).
    frequency_hz : float
        Natural frequency (Hz).
    damping_ratio : float
        Modal damping ratio (-).
    modal_mass, stiffness : float
        Modal mass (kg) or modal stiffness (N/m) at the cutting point; give one of them.
    """

    direction: Literal["x", "y"] = "x"
    frequency_hz: Annotated[float, Unit("Hz"), Positive]
    damping_ratio: Annotated[float, Ratio]
    modal_mass: Annotated[float, Unit("kg"), Positive] | None = None
    stiffness: Annotated[float, Unit("N/m"), Positive] | None = None

    @model_validator(mode="after")
    def _one_of(self):
        if (self.modal_mass is None) == (self.stiffness is None):
            raise ParameterError(message("A mode's 'modal_mass' / 'stiffness'", "exactly one of them",
                                         {"modal_mass": self.modal_mass, "stiffness": self.stiffness},
                                         "give modal_mass (kg) or stiffness (N/m)."))
        return self

    @property
    def mass(self) -> float:
        """Modal mass (kg)."""
        if self.modal_mass is not None:
            return self.modal_mass
        return self.stiffness / (2.0 * math.pi * self.frequency_hz) ** 2


class _CutFields(Spec):
    """Cutting parameters shared by the structure-described processes (modal, FRF)."""

    operation: Literal["turning", "boring", "milling"] = "turning"
    kf: Annotated[float, Unit("N/m^2"), Positive] = 1e9
    orientation: Annotated[float, Field(gt=0, le=1)] = 1.0
    n_teeth: Annotated[int, Field(ge=1, le=40)] = 2
    mode: Literal["up", "down"] = "down"
    radial_immersion: Annotated[float, Field(gt=0, le=1)] = 0.05
    kt: Annotated[float, Unit("N/m^2"), Positive] = 6e8
    kn: Annotated[float, Unit("N/m^2"), NonNeg] = 2e8

    @property
    def n_dir(self) -> int:
        """Cutting directions: 1 (turning, boring) or 2 (milling)."""
        return 2 if self.operation == "milling" else 1


class ModalProcessSpec(_CutFields):
    """A machining process on a general modal structure (any number of modes per direction).

    Turning and boring (``operation = "turning" | "boring"``): orthogonal cutting in the
    chip-thickness direction x, ``m x'' + c x' + k x = u Kf w (x(t - tau) - x(t))`` per mode
    (Tlusty & Polacek 1963; ``u`` = ``orientation``, the directional factor); one delay
    ``60/n``. Milling: straight-fluted end milling in x/y with ``n_teeth``, ``mode``,
    ``radial_immersion``, ``kt``, ``kn`` (Insperger & Stepan 2004). Modes are uncoupled,
    each acting in its ``direction`` (mass-normalised shape ``1/sqrt(m)``).

    Parameters
    ----------
    operation : {"turning", "boring", "milling"}
    modes : list of ModeSpec
        At least one mode; turning/boring: direction "x" only.
    kf : float
        Cutting force coefficient in the chip-thickness direction (N/m^2), turning/boring.
    orientation : float
        Directional orientation factor (-) in (0, 1] of the turning force, default 1.
    n_teeth, mode, radial_immersion, kt, kn
        Milling (teeth, "up"/"down", a/D (-), N/m^2, N/m^2).

    Examples
    --------
    >>> p = ModalProcessSpec(modes=[{"frequency_hz": 100.0, "damping_ratio": 0.05, "stiffness": 1e6}])
    >>> round(p.modes[0].mass, 4)
    2.533
    """

    process: Literal["modal"] = "modal"
    modes: list[ModeSpec]

    @model_validator(mode="after")
    def _modes(self):
        if not self.modes:
            raise ParameterError(message("The field 'modes'", "at least one [[lobes.process.modes]] table",
                                         "none", "add a mode with frequency_hz, damping_ratio and stiffness."))
        if self.operation != "milling" and any(m.direction != "x" for m in self.modes):
            raise ParameterError(message(f"The mode directions of {self.operation}", "\"x\" only (the "
                                         "chip-thickness direction)", [m.direction for m in self.modes],
                                         "use operation = \"milling\" for x/y modes."))
        return self


class FrfProcessSpec(_CutFields):
    """A machining process on a measured tap-test FRF (CSV with units or UFF 58).

    Parameters
    ----------
    file : str
        The FRF file (:func:`rotorlab.stability.frf_io.read_frf`); relative paths are taken
        from the config file's folder. Turning/boring: one direction (x); milling: x and y.
    model : {"direct", "fit"}
        "direct": lobes straight from the measured FRF (zeroth-order frequency-domain
        solution, method "zoa"); "fit": a modal model fitted to the FRF (fit quality in the
        summary), then any method.
    n_modes : int, optional
        Modes per direction of the fit (default: the clear peaks).
    (cutting parameters as :class:`ModalProcessSpec`)
    """

    process: Literal["frf"] = "frf"
    file: str
    model: Literal["direct", "fit"] = "direct"
    n_modes: Annotated[int, Field(ge=1, le=20)] | None = None


class SweepSpec(Spec):
    """A second parameter swept over (one lobe diagram per value).

    Parameters
    ----------
    parameter : str
        Field of the process spec (``"tool_location"``, ``"pass_number"``, ``"radial_immersion"``...).
    values : list of float
        Values in the field's SI unit (numbers or strings with units).
    """

    parameter: str
    values: list[float | str]


class LobesSpec(Spec):
    """A stability-lobe computation: process, speed and depth ranges, method, resolution.

    Parameters
    ----------
    process : TurningSpec | BoringSpec | MillingSpec
        The machining process (table with ``process = "turning" | "boring" | "milling"``).
    speed_min_rpm, speed_max_rpm : float
        Spindle speed range (rpm), 0 < min < max.
    n_speeds : int
        Speeds in the range.
    depth_max : float
        Largest depth (width) of cut searched (m).
    method : {"semi0", "semi1", "full", "spectral", "tlusty"}
        Stability method (zeroth/first-order semi-discretization, full discretization,
        spectral collocation, Tlusty-Tobias frequency domain).
    resolution : int, optional
        Discretization: steps m per period (semi0/semi1/full, default 40) or collocation
        intervals per active piece (spectral, default automatic: about 8 nodes per vibration
        cycle); unused by "tlusty".
    accuracy : float
        Target relative accuracy of the boundary (-), used for the resolution warning.
    sweep : SweepSpec, optional
        Second parameter.
    """

    process: Annotated[TurningSpec | BoringSpec | MillingSpec | ModalProcessSpec | FrfProcessSpec,
                       Field(discriminator="process")]
    speed_min_rpm: Annotated[float, Unit("rpm")] = 400.0
    speed_max_rpm: Annotated[float, Unit("rpm")] = 2400.0
    n_speeds: Annotated[int, Field(ge=2, le=5000)] = 200
    speeds_rpm: Annotated[list[float], Unit("rpm")] | None = None
    depth_max: Annotated[float, Unit("m"), Positive] = 5e-3
    method: Literal["semi0", "semi1", "full", "spectral", "tlusty", "zoa"] = "spectral"
    resolution: Annotated[int, Field(ge=2, le=2000)] | None = None
    accuracy: Annotated[float, Field(gt=0, lt=1)] = 0.02
    tolerance: Annotated[float, Field(gt=0, lt=1)] = 0.005
    pocket_depth: Annotated[float, Unit("m"), Positive] | None = None
    sweep: SweepSpec | None = None

    @model_validator(mode="before")
    @classmethod
    def _tolerance_first(cls, data):
        """A tolerance <= 0 is one clear error (before the other fields are checked)."""
        if isinstance(data, dict) and "tolerance" in data:
            t = data["tolerance"]
            if isinstance(t, (int, float)) and not isinstance(t, bool) and not (0 < t < 1):
                raise ParameterError(message("The field 'tolerance'", "a relative error in (0, 1), e.g. "
                                             "0.005 for 0.5 % of the depth", t,
                                             "give tolerance = 0.005 (or larger for a faster draft)."))
        return data

    def speeds(self):
        """The speeds (rpm) of the diagram: ``speeds_rpm`` (sorted) or the even grid."""
        import numpy as np

        if self.speeds_rpm is not None:
            return np.unique(np.asarray(self.speeds_rpm, float))
        return np.linspace(self.speed_min_rpm, self.speed_max_rpm, self.n_speeds)

    @model_validator(mode="after")
    def _ranges(self):
        if self.speeds_rpm is not None:
            sp = self.speeds_rpm
            bad = [v for v in sp if not (math.isfinite(v) and v > 0)]
            if not sp or bad or len(sp) > 100000:
                raise ParameterError(message("The field 'speeds_rpm'", "1 to 100000 spindle speeds > 0 (rpm)",
                                             bad[:5] if bad else f"{len(sp)} speeds",
                                             "give positive speeds, e.g. speeds_rpm = [8000, 8500, 12000]."))
            object.__setattr__(self, "speed_min_rpm", float(min(sp)))
            object.__setattr__(self, "speed_max_rpm", float(max(sp)) if max(sp) > min(sp) else float(min(sp)) * (1 + 1e-9))
        if not (self.speed_min_rpm > 0 and self.speed_max_rpm > 0):
            raise ParameterError(message("The speed range 'speed_min_rpm'..'speed_max_rpm'",
                                         "two numbers > 0 (rpm): a zero or negative speed has no delay",
                                         (self.speed_min_rpm, self.speed_max_rpm), "give positive speeds."))
        if not self.speed_min_rpm < self.speed_max_rpm:
            raise ParameterError(message("The field 'speed_min_rpm'", "smaller than speed_max_rpm (rpm)",
                                         (self.speed_min_rpm, self.speed_max_rpm), "swap the two speeds."))
        if self.sweep is not None:
            fields = type(self.process).model_fields
            if self.sweep.parameter not in fields or self.sweep.parameter == "process":
                import difflib

                close = difflib.get_close_matches(self.sweep.parameter, list(fields), n=1)
                hint = f" Did you mean '{close[0]}'?" if close else ""
                raise ParameterError(message("The field 'sweep.parameter'",
                                             f"a field of the {type(self.process).__name__}",
                                             self.sweep.parameter, f"name a process field.{hint}"))
        if isinstance(self.process, FrfProcessSpec) and self.process.model == "direct" \
                and self.method not in ("zoa", "tlusty"):
            object.__setattr__(self, "method", "zoa")
        if self.method == "tlusty" and isinstance(self.process, (ModalProcessSpec, FrfProcessSpec)):
            object.__setattr__(self, "method", "zoa")
        est = self.resolution_estimate()
        if est["relative_error"] > self.accuracy:
            warnings.warn(
                f"resolution m = {self.resolution or 40} gives {est['steps_per_period']:.2g} steps per "
                f"vibration period at {self.speed_min_rpm:g} rpm (highest natural frequency "
                f"{est['frequency_hz']:.4g} Hz); estimated relative error of the boundary "
                f"{est['relative_error']:.2g} > accuracy {self.accuracy:g}. Use resolution >= "
                f"{est['resolution_needed']} (or method 'spectral' / 'tlusty').",
                DiscretizationWarning, stacklevel=2)
        return self

    def resolution_estimate(self) -> dict:
        """Heuristic accuracy estimate of a time-domain discretization at the lowest speed.

        The delay ``tau`` at the lowest speed holds ``f tau`` vibration periods of the highest
        natural frequency ``f``; with ``m`` steps per delay the step is ``h = tau/m``. Semi- and
        full-discretization boundaries converge like ``(omega h)^p`` (p = 2 for first order,
        Insperger & Stepan 2004), so we estimate ``err ~ (omega h)^p / 12``. The spectral
        method is error-controlled at run time: the estimate is the requested ``tolerance``
        (each boundary's own a-posteriori estimate is in the result, ``error_estimate``).
        "tlusty"/"zoa" are exact for constant coefficients up to the frequency grid (1e-4
        quoted); "zoa" on milling is the zeroth-order approximation, whose model error (no
        flip lobes at low immersion) is not estimated here.

        Returns
        -------
        dict
            ``frequency_hz``, ``steps_per_period``, ``relative_error``, ``resolution_needed``.
        """
        f = _highest_frequency_hz(self.process)
        tau = _delay_at(self.process, self.speed_min_rpm)
        m = 40 if self.resolution is None else self.resolution
        steps = m / max(f * tau, 1e-300)
        if self.method == "spectral":
            return {"frequency_hz": f, "steps_per_period": steps, "relative_error": self.tolerance,
                    "resolution_needed": m, "controlled": True}
        if self.method in ("tlusty", "zoa"):
            return {"frequency_hz": f, "steps_per_period": steps, "relative_error": 1e-4,
                    "resolution_needed": m, "controlled": False}
        p = 1 if self.method == "semi0" else 2
        wh = 2 * math.pi / steps
        err = wh**p / 12.0
        need = math.ceil(2 * math.pi * f * tau / (12 * self.accuracy) ** (1.0 / p))
        return {"frequency_hz": f, "steps_per_period": steps, "relative_error": err,
                "resolution_needed": int(need)}


def _highest_frequency_hz(proc) -> float:
    """A cheap estimate of the governing natural frequency (Hz), for the resolution check."""
    if isinstance(proc, MillingSpec):
        return max(proc.frequency_hz, proc.frequency_y_hz or proc.frequency_hz)
    if isinstance(proc, ModalProcessSpec):
        return max(m.frequency_hz for m in proc.modes)
    if isinstance(proc, FrfProcessSpec):
        return 1.0                     # read from the file at run time
    if isinstance(proc, BoringSpec):
        if proc.frequency_hz is not None:
            return proc.frequency_hz
        d, L = proc.bar_diameter, proc.bar_length
        EI = proc.E * math.pi * d**4 / 64
        rA = proc.rho * math.pi * d**2 / 4
        return 1.8751**2 / (2 * math.pi * L**2) * math.sqrt(EI / rA)
    # turning: shaft on two supports, mean diameter (pinned-pinned first mode)
    d = sum(proc.step_diameters) / len(proc.step_diameters)
    L = sum(proc.step_lengths)
    EI = proc.E * math.pi * d**4 / 64
    rA = proc.rho * math.pi * d**2 / 4
    f_shaft = math.pi / (2 * L**2) * math.sqrt(EI / rA) * proc.n_shaft_modes**2
    f_tool = math.sqrt(proc.tool_stiffness / proc.tool_mass) / (2 * math.pi)
    return max(f_shaft, f_tool)


def _delay_at(proc, speed_rpm: float) -> float:
    """Longest delay (s) at ``speed_rpm``."""
    rev = 60.0 / speed_rpm
    if isinstance(proc, (ModalProcessSpec, FrfProcessSpec)):
        return rev / proc.n_teeth if proc.operation == "milling" else rev
    if isinstance(proc, MillingSpec):
        if proc.pitch_deg is not None:
            return rev * max(proc.pitch_deg) / 360.0
        return rev / proc.n_teeth
    return rev
