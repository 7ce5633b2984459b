"""Specifications of the ball screw drive (thesis ch. 6, Table 6.1) and of its controllers.

:class:`BallScrewSpec` holds the drive (screw, bearings, nut, coupling, motor, carriage);
:class:`BallScrewControlSpec` the controller gains, the loop-shaping weight and the
scheduling grid; :class:`BallScrewStudySpec` bundles both with the reference trajectories and
the milling disturbance of sec. 6.5.  Every quantity is SI inside; a TOML file may give units
("16 mm", "260 MN/m", "690 N*m/rad", "2150 rpm").
"""

from __future__ import annotations

import math
from typing import Annotated, Literal

from pydantic import Field, model_validator

from rotorlab.core.errors import ParameterError, message
from rotorlab.core.spec import Spec, Unit

__all__ = ["BallScrewControlSpec", "BallScrewSpec", "BallScrewStudySpec"]

Pos = Annotated[float, Field(gt=0)]


class BallScrewSpec(Spec):
    """Ball screw drive of thesis Table 6.1 (after Varanasi & Nayfeh 2004).

    Parameters
    ----------
    screw_diameter : float
        Average (root) diameter of the screw d (m); Table 6.1: 16 mm.
    lead : float
        Screw lead l (m per revolution); Table 6.1: 5 mm.
    length : float
        Screw length between the bearing supports L (m); Table 6.1: 920 mm.
    k_nut : float
        Axial stiffness of the nut balls k_n (N/m); Table 6.1: 260 MN/m.
    k_bearing_left : float
        Axial stiffness of the motor-side support bearing k_b1 (N/m); 50 MN/m.
    k_bearing_right : float
        Axial stiffness of the far-end support bearing k_b2 (N/m); 50 MN/m.
    k_coupling : float
        Torsional stiffness of the coupling k_c (N m/rad); Table 6.1: 690 (written "Nm").
    motor_inertia : float
        Rotor inertia of the servo motor J (kg m^2); Table 6.1: 8e-5.
    carriage_mass : float
        Nominal carriage (table + workpiece) mass m_c (kg); 25 kg (range 25-45 kg).
    E : float
        Young's modulus of the screw (Pa); 210e9.
    G : float
        Shear modulus of the screw (Pa); 78e9.
    rho : float
        Density of the screw (kg/m^3); 7850.
    motor_damping : float
        Viscous damping of the motor C_1 (N m s/rad); thesis "0.001" (no unit given, read
        as N m s/rad so that ``c_1 = n^2 C_1`` of eq 6.9 is in N s/m).
    carriage_damping : float
        Viscous damping between guideways and carriage C_2 (N s/m); thesis "0.01".
    transmission_damping_ratio : float
        Modal damping ratio added across the transmission spring k_t (-).  Eq 6.9 has no
        such term (0 reproduces it); a small value models the nut/bearing losses.
    far_end : {"clearance", "fixed"}
        "clearance": the far-end bearing has clearance (no preload) and carries no axial
        load, so the screw acts as a fixed-free bar (thesis Figure 6.3, the case behind the
        LPV design); "fixed": both support bearings carry load (eq 6.5 as written).

    Examples
    --------
    >>> s = BallScrewSpec()
    >>> round(s.lead * 1e3, 1), s.far_end
    (5.0, 'clearance')
    >>> BallScrewSpec(lead="10 mm").lead
    0.01
    """

    screw_diameter: Annotated[float, Unit("m"), Field(gt=0)] = 0.016
    lead: Annotated[float, Unit("m"), Field(gt=0)] = 0.005
    length: Annotated[float, Unit("m"), Field(gt=0)] = 0.92
    k_nut: Annotated[float, Unit("N/m"), Field(gt=0)] = 260e6
    k_bearing_left: Annotated[float, Unit("N/m"), Field(gt=0)] = 50e6
    k_bearing_right: Annotated[float, Unit("N/m"), Field(gt=0)] = 50e6
    k_coupling: Annotated[float, Unit("N*m"), Field(gt=0)] = 690.0
    motor_inertia: Annotated[float, Unit("kg*m^2"), Field(gt=0)] = 8e-5
    carriage_mass: Annotated[float, Unit("kg"), Field(gt=0)] = 25.0
    E: Annotated[float, Unit("Pa"), Field(gt=0)] = 210e9
    G: Annotated[float, Unit("Pa"), Field(gt=0)] = 78e9
    rho: Annotated[float, Unit("kg/m^3"), Field(gt=0)] = 7850.0
    motor_damping: Annotated[float, Unit("N*m*s"), Field(ge=0)] = 0.001
    carriage_damping: Annotated[float, Unit("N*s/m"), Field(ge=0)] = 0.01
    transmission_damping_ratio: Annotated[float, Field(ge=0, lt=1)] = 0.0
    far_end: Literal["clearance", "fixed"] = "clearance"

    def check_position(self, position: float, field: str = "position") -> float:
        """Return ``position`` (m) if it lies in (0, length], else raise.

        Raises
        ------
        ParameterError
            If ``position`` is outside (0, length).
        """
        p = float(position)
        if not (0.0 < p <= self.length):
            raise ParameterError(message(f"The carriage '{field}'", f"in (0, {self.length:g}] m "
                                         "(between the supports)", position,
                                         "give the carriage position from the motor-side "
                                         "bearing, e.g. \"20 mm\"."))
        return p


class BallScrewControlSpec(Spec):
    """Controller settings of thesis sec. 6.3.

    Parameters
    ----------
    kp_position : float
        Thesis ``K_p1`` = 12e6, read as the position-loop stiffness of the cascade in
        virtual-force units (N/m): the cascade's outer gain is ``K_p1 / K_p2`` (1/s)
        (eq 6.20 with K_p1 = 12e6 1/s would cross over near 8 kHz; see :mod:`.control`).
    kp_velocity : float
        Velocity-loop proportional gain ``K_p2`` (N s/m, virtual force per motor velocity).
    ki_velocity : float
        Velocity-loop integral gain ``K_i`` (N/m).
    shaping_gain : float
        Loop-shaping factor k of ``W = k (2 s + 1)/(0.9 s + 0.1)`` (N/m): 1e7 (low gain).
    shaping_gain_high : float
        High-gain loop-shaping factor (N/m): 1e8.
    weight_num, weight_den : list of float
        Numerator and denominator of the weight's dynamic part (s-polynomial coefficients).
    ncf_factor : float
        ``gamma = ncf_factor * gamma_min`` (-).
    mass_grid : list of float
        Carriage masses of the IGSLS design grid (kg).
    position_grid : list of float
        Carriage positions of the IGSLS design grid (m).
    design_position : float
        Carriage position at which the fixed-gain LSDP is designed (m).
    """

    kp_position: Annotated[float, Unit("N/m"), Field(gt=0)] = 12e6
    kp_velocity: Annotated[float, Unit("N*s/m"), Field(gt=0)] = 34000.0
    ki_velocity: Annotated[float, Unit("N/m"), Field(ge=0)] = 1000.0
    shaping_gain: Annotated[float, Unit("N/m"), Field(gt=0)] = 1e7
    shaping_gain_high: Annotated[float, Unit("N/m"), Field(gt=0)] = 1e8
    weight_num: list[float] = [2.0, 1.0]
    weight_den: list[float] = [0.9, 0.1]
    ncf_factor: Annotated[float, Field(gt=1.0, le=10.0)] = 1.1
    mass_grid: Annotated[list[float], Unit("kg")] = [25.0, 30.0, 35.0, 40.0, 45.0]
    position_grid: Annotated[list[float], Unit("m")] = [0.02, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6,
                                                        0.7, 0.8, 0.92]
    design_position: Annotated[float, Unit("m"), Field(gt=0)] = 0.02

    @model_validator(mode="after")
    def _check(self):
        for name in ("mass_grid", "position_grid"):
            g = getattr(self, name)
            if len(g) < 2 or any(b <= a for a, b in zip(g[:-1], g[1:], strict=True)) or g[0] <= 0:
                raise ParameterError(message(f"'{name}'", "an increasing list of >= 2 "
                                             "positive values", g, "sort the grid points."))
        for name in ("weight_num", "weight_den"):
            g = getattr(self, name)
            if not g or not any(g) or len(g) > 3:
                raise ParameterError(message(f"'{name}'", "1-3 polynomial coefficients, not "
                                             "all zero", g, "write e.g. [2.0, 1.0]."))
        if len(self.weight_num) > len(self.weight_den):
            raise ParameterError(message("The weight (2 s + 1)/(0.9 s + 0.1)", "proper",
                                         f"{self.weight_num}/{self.weight_den}",
                                         "give a denominator of at least the numerator degree."))
        return self


class BallScrewStudySpec(Spec):
    """The chapter-6 study: drive, controllers, trajectories and the milling disturbance.

    Parameters
    ----------
    drive : BallScrewSpec
        The drive.
    control : BallScrewControlSpec
        The controllers.
    start_position : float
        Start of the abrupt move (m), near the motor.
    abrupt_distance : float
        Length of the abrupt move (m); thesis 150 mm.
    abrupt_duration : float
        Duration of the abrupt move (s); not given in the thesis.
    travel_start, travel_end : float
        Start and end of the smooth full-travel move (m).
    travel_duration : float
        Duration of the 7th-order full-travel move (s); not given in the thesis.
    spindle_speed_hz : float
        Milling spindle speed (Hz); thesis 2150 rpm.
    teeth : int
        Number of cutter teeth; thesis 1.
    feed_speed : float
        Table feed speed during milling (m/s); thesis 3.58 mm/s.
    cutting_force : float
        Peak of the periodic cutting force on the carriage (N); not given in the thesis.
    immersion : float
        Fraction of a tooth period during which the tooth cuts (-).
    milling_duration : float
        Simulated milling time (s).
    unstable_start : float
        Start of the robustness move (m); thesis 350 mm.
    estimated_mass : float
        Mass estimate used by the scheduled controller in the mismatch check (kg); 30 kg.
    transient_s : float
        Initial transient excluded from the tracking-error maximum (s); thesis 0.08 s.
    dt : float
        Largest integration step (s); the simulator shortens it for fast closed loops.
    target_ms : float
        Peak sensitivity (-) the tuned P-PI meets over the whole (mass, position) range
        (:func:`rotorlab.machining.ballscrew.servo.tune_ppi`; 1.5-2 in industry).
    fs_hz : float
        Sample rate of the discrete controller (Hz); the thesis's DS1103 rate is not given.
    torque_limit : float
        Motor torque limit (N m); not given in the thesis (3.8 N m: a 400 W servo's peak).
    linear_encoder_resolution : float
        Carriage encoder step (m); thesis sec. 6.4: 100 nm.
    rotary_encoder_resolution : float
        Motor encoder step (rad); thesis sec. 6.4: 0.001 deg.
    torque_noise : float
        Standard deviation of the torque (current) measurement noise used by the online mass
        estimate (N m).
    """

    drive: BallScrewSpec = BallScrewSpec()
    control: BallScrewControlSpec = BallScrewControlSpec()
    start_position: Annotated[float, Unit("m"), Field(gt=0)] = 0.02
    abrupt_distance: Annotated[float, Unit("m"), Field(gt=0)] = 0.15
    abrupt_duration: Annotated[float, Unit("s"), Field(gt=0)] = 2.0
    travel_start: Annotated[float, Unit("m"), Field(gt=0)] = 0.02
    travel_end: Annotated[float, Unit("m"), Field(gt=0)] = 0.92
    travel_duration: Annotated[float, Unit("s"), Field(gt=0)] = 4.0
    spindle_speed_hz: Annotated[float, Unit("Hz"), Field(gt=0)] = 2150.0 / 60.0
    teeth: Annotated[int, Field(ge=1, le=20)] = 1
    feed_speed: Annotated[float, Unit("m/s"), Field(ge=0)] = 3.58e-3
    cutting_force: Annotated[float, Unit("N"), Field(ge=0)] = 200.0
    immersion: Annotated[float, Field(gt=0, le=1)] = 0.5
    milling_duration: Annotated[float, Unit("s"), Field(gt=0)] = 1.0
    unstable_start: Annotated[float, Unit("m"), Field(gt=0)] = 0.35
    estimated_mass: Annotated[float, Unit("kg"), Field(gt=0)] = 30.0
    transient_s: Annotated[float, Unit("s"), Field(ge=0)] = 0.08
    dt: Annotated[float, Unit("s"), Field(gt=0, le=1e-3)] = 1e-4
    target_ms: Annotated[float, Field(gt=1, le=10)] = 1.7
    fs_hz: Annotated[float, Unit("Hz")] = 10e3
    torque_limit: Annotated[float, Unit("N*m")] = 3.8
    linear_encoder_resolution: Annotated[float, Unit("m")] = 100e-9
    rotary_encoder_resolution: Annotated[float, Unit("rad")] = 1.7453292519943295e-05
    torque_noise: Annotated[float, Unit("N*m"), Field(ge=0)] = 0.01

    @model_validator(mode="after")
    def _check(self):
        L = self.drive.length
        for name in ("start_position", "travel_start", "travel_end", "unstable_start"):
            self.drive.check_position(getattr(self, name), name)
        self.drive.check_position(self.start_position + self.abrupt_distance,
                                  "start_position + abrupt_distance")
        if self.travel_end <= self.travel_start:
            raise ParameterError(message("'travel_end'", f"> travel_start = {self.travel_start}"
                                         " m", self.travel_end, "move away from the motor."))
        g = self.control.position_grid
        for name in ("start_position", "travel_start", "travel_end"):
            v = getattr(self, name)
            if not (g[0] <= v <= g[-1]):
                raise ParameterError(message(f"'{name}'", f"inside the scheduling grid "
                                             f"[{g[0]:g}, {g[-1]:g}] m", v,
                                             "extend control.position_grid."))
        if g[-1] > L:
            raise ParameterError(message("control.position_grid", f"<= length = {L:g} m", g[-1],
                                         "keep the grid between the supports."))
        for name in ("fs_hz", "linear_encoder_resolution", "rotary_encoder_resolution"):
            v = getattr(self, name)
            if not v > 0:
                raise ParameterError(message(f"The quantisation/sampling step '{name}'", "> 0",
                                             v, "give the encoder resolution (e.g. \"100 nm\", "
                                             "\"0.001 deg\") or the controller rate (e.g. "
                                             "\"10 kHz\")."))
        n = 2 * math.pi / self.drive.lead
        static = (self.cutting_force * self.immersion * 2 / math.pi
                  + self.drive.carriage_damping * self.feed_speed) / n
        if not self.torque_limit > static:
            raise ParameterError(message("'torque_limit'", f"above the static load torque "
                                         f"{static:.4g} N m (mean cutting force and feed "
                                         "friction through the lead)", f"{self.torque_limit:g} "
                                         "N m", "give the motor's peak torque (e.g. \"3.8 N*m\")"
                                         " or a smaller cutting_force."))
        mg = self.control.mass_grid
        for name, v in (("drive.carriage_mass", self.drive.carriage_mass),
                        ("estimated_mass", self.estimated_mass)):
            if not (mg[0] <= v <= mg[-1]):
                raise ParameterError(message(f"'{name}'", f"inside the scheduled mass range "
                                             f"control.mass_grid = [{mg[0]:g}, {mg[-1]:g}] kg "
                                             "(the scheduled controllers do not extrapolate)",
                                             f"{v:g} kg", "extend control.mass_grid or give a "
                                             "mass inside it."))
        self._check_size()
        return self

    def _check_size(self) -> None:
        """Refuse, when the spec is built, scenarios whose records exhaust the memory.

        The longest scenario (abrupt, full travel or milling) at steps of at most ``dt``:
        inputs at every half step and states at every step (the simulator may shorten the
        step further; that is checked again where it runs).
        """
        from rotorlab.core import budget

        t_end = max(self.abrupt_duration, self.travel_duration, self.milling_duration)
        n_steps = t_end / self.dt
        budget.check(budget.time_steps(
            f"The ball-screw study ({t_end:g} s scenarios in steps of {self.dt:g} s)",
            n_steps, 5, "use a larger dt (1e-4 s resolves the ball-screw modes) or shorter "
            "durations.", stored_values=n_steps * 13, seconds_per_step=4 * 2.2e-7))
