"""Specification of the chapter-7 active chatter control study (turning a stepped shaft).

:class:`TurningControlSpec` bundles the shaft and cutting process (:class:`~rotorlab.machining.
spec.TurningSpec`), the cutting case (speed, feed, target depth), the electromagnetic actuator
loop (:class:`ActuatorLoopSpec`, thesis eq 7.1-7.3 and Table 7.1), the sensor, the design
weights and grids, the closed-loop lobe ranges and the time simulation. SI inside; a TOML file
may give units ("250 um", "600 rpm", "10 kHz").

Choices where the thesis is silent (each documented at its field): coil resistance and
inductance, current and voltage limits, current-loop and sensor bandwidths, sensor noise,
sample rate; the shaft's damping ratio, supports and ``Kn`` come from ``TurningSpec``.
"""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import Field, model_validator

from rotorlab.core.errors import ParameterError, message
from rotorlab.core.spec import Spec, Unit
from rotorlab.machining.spec import TurningSpec

__all__ = ["ActuatorLoopSpec", "SensorSpec", "DesignSpec", "TurningSimSpec", "TurningControlSpec"]

Pos = Field(gt=0)


class ActuatorLoopSpec(Spec):
    """Electromagnetic actuator with its coil and current amplifier (eq 7.1-7.3, Table 7.1).

    Parameters
    ----------
    preset : str
        :func:`rotorlab.control.actuator.actuator_preset` name ("table_7_1": 20 x 10 mm core,
        500 turns, gap 3 mm, bias 3 A).
    gap : float, optional
        Override of the nominal air gap (m).
    resistance : float
        Coil resistance R (ohm). Not printed in the thesis; 2 ohm assumed (500 turns of
        about 0.8 mm copper wire).
    inductance : float
        Coil inductance L (H). Not printed; the magnetic-circuit value
        ``mu0 n^2 A / (2 gap)`` = 10.5 mH of Table 7.1 is used by default (``None``).
    current_limit : float
        Saturation of the control current |i| (A); 3 A = the bias (both coils keep their sign).
    voltage_limit : float
        Amplifier output limit |v| (V); 100 V assumed.
    current_loop_hz : float
        Bandwidth of the current-controlled amplifier (Hz): the force follows the command
        through a first-order lag with this corner (in the design plant and the simulation).
    """

    preset: str = "table_7_1"
    gap: Annotated[float, Unit("m"), Pos] | None = None
    resistance: Annotated[float, Unit("ohm"), Pos] = 2.0
    inductance: Annotated[float, Unit("H"), Pos] | None = None
    current_limit: Annotated[float, Unit("A"), Pos] = 3.0
    voltage_limit: Annotated[float, Unit("V"), Pos] = 100.0
    current_loop_hz: Annotated[float, Unit("Hz"), Pos] = 2000.0

    def actuator(self):
        """The :class:`~rotorlab.control.actuator.ActuatorSpec` (with R, L and the current limit)."""
        from rotorlab.control.actuator import actuator_preset

        base = actuator_preset(self.preset, **({} if self.gap is None else {"gap": self.gap}))
        L = self.inductance
        if L is None:
            L = base.mu0 * base.turns**2 * base.area / (2 * base.gap)
        return base.replace(resistance=self.resistance, inductance=L, max_current=self.current_limit)


class SensorSpec(Spec):
    """Eddy-current displacement probe at the actuator.

    Parameters
    ----------
    noise_std : float
        White measurement noise, standard deviation per sample (m); 0.2 um assumed.
    bandwidth_hz : float
        First-order sensor/anti-alias bandwidth (Hz); 5 kHz assumed.
    """

    noise_std: Annotated[float, Unit("m"), Field(ge=0)] = 2e-7
    bandwidth_hz: Annotated[float, Unit("Hz"), Pos] = 5000.0


class DesignSpec(Spec):
    """Weights and grids of the controller designs.

    Parameters
    ----------
    effort_weight : float
        Weight on the actuator force in the H-infinity objective (m/N): 3e-6 makes 1 N of
        force cost as much as 3 um of chip thickness (not given in the thesis). Much cheaper
        force (1e-7) gives high-gain, broadband designs that stay robust over the passes even
        when fixed (reported as a sensitivity by the chapter-7 case) and that push the
        actuator toward its limits.
    noise_weight : float
        Scaling of the sensor-noise input of the generalised plant (m).
    velocity_margin : float
        Velocity feedback gain: the smallest gain with ``||T_hh|| <= velocity_margin`` at the
        nominal point (bisection), ``T_hh`` the chip-thickness channel of the design plant.
    velocity_filter_hz : float
        Corner of the differentiator of the velocity feedback ``u = -c s/(1 + s/w_f) y`` (Hz).
    pole_bound_hz : float
        LPV design: every closed-loop pole inside ``|s| < 2 pi pole_bound_hz`` (Hz); must
        exceed the plant's own fast poles (current loop 2 kHz) and stay below the sample rate.
    lpv_factor : float
        LPV controllers at ``factor x gamma_opt`` (-).
    hinf_factor : float
        Nominal H-infinity controller at ``factor x gamma_opt`` (-).
    fit_passes, fit_locations : int
        Grid of the LPV fits / polytope (passes 0..n_passes, locations over the range).
    verify_passes, verify_locations : int
        Dense frozen grid for verification (passes, locations).
    pade_tolerance : float
        Largest acceptable |exp(-i w T) - R_n(i w)| over the chatter band (-) for a Pade model
        of order n <= pade_max_order; above it the delay is a unit-norm uncertainty.
    pade_max_order : int
        Largest Pade order considered (state dimension 2 x order in the LMIs).
    washout_hz : float
        Corner of the first-order washout (high-pass) ``s / (s + w_h)`` on the measurement
        of the H-infinity and LPV controllers (Hz): part of their design plant and of the
        implemented (sampled) controller, so that they have no DC gain and leave the static
        feed-force deflection to the shaft (like chapter 8's band-pass). 3 Hz: two decades
        below the shaft mode (~300 Hz), where it costs < 0.6 deg of phase.
    """

    effort_weight: Annotated[float, Unit("m/N"), Pos] = 3e-6
    noise_weight: Annotated[float, Unit("m"), Pos] = 1e-7
    velocity_margin: Annotated[float, Field(gt=0, lt=1)] = 0.8
    velocity_filter_hz: Annotated[float, Unit("Hz"), Pos] = 2000.0
    pole_bound_hz: Annotated[float, Unit("Hz"), Pos] = 8000.0
    lpv_factor: Annotated[float, Field(ge=1, le=3)] = 1.1
    hinf_factor: Annotated[float, Field(ge=1, le=3)] = 1.05
    fit_passes: Annotated[int, Field(ge=2, le=41)] = 11
    fit_locations: Annotated[int, Field(ge=3, le=101)] = 17
    verify_passes: Annotated[int, Field(ge=2, le=101)] = 11
    verify_locations: Annotated[int, Field(ge=3, le=201)] = 9
    pade_tolerance: Annotated[float, Field(gt=0, lt=1)] = 0.1
    pade_max_order: Annotated[int, Field(ge=1, le=20)] = 8
    washout_hz: Annotated[float, Unit("Hz"), Pos] = 3.0


class TurningSimSpec(Spec):
    """Time simulation of passes with the shared cutting simulator.

    Parameters
    ----------
    passes : list of float
        Passes simulated (0..n_passes); during pass p the tool removes the material of pass p.
    controllers : list of str
        Controllers simulated ("open loop", "velocity", "nominal Hinf", "LPV").
    n_revs : int, optional
        Revolutions per run; default: the whole traverse of the cutting zone.
    start_location : float, optional
        Tool location at the start (m from the chuck); default: the end of the location range
        (the tool travels toward the chuck, ``feed_toward = "left"``).
    steps_per_rev : int
        Integration steps per revolution (the delay falls on the grid).
    sample_rate_hz : float
        Controller sample rate (Hz); a divisor of the integration rate.
    record_every : int
        Keep every k-th step in the recorded data.
    seed : int
        Seed of the sensor noise.
    actuator_mode : {"current", "voltage", "ideal"}
        Actuator model in the loop (see the simulator's ``ActuatorLoop``).
    """

    passes: list[Annotated[float, Field(ge=0)]] = [1.0, 10.0]
    controllers: list[Literal["open loop", "velocity", "nominal Hinf", "LPV"]] = [
        "velocity", "nominal Hinf", "LPV"]
    n_revs: Annotated[int, Field(ge=1)] | None = None
    start_location: Annotated[float, Unit("m"), Field(ge=0)] | None = None
    steps_per_rev: Annotated[int, Field(ge=50, le=20000)] = 2000
    sample_rate_hz: Annotated[float, Unit("Hz"), Pos] = 20000.0
    record_every: Annotated[int, Field(ge=1)] = 10
    seed: int = 7
    actuator_mode: Literal["current", "voltage", "ideal"] = "voltage"


class TurningControlSpec(Spec):
    """The chapter-7 study: plant, actuator, designs, lobes and simulation.

    Parameters
    ----------
    shaft : TurningSpec
        Stepped shaft, tool and cutting coefficients (its ``pass_number`` / ``tool_location``
        are replaced on the grids).
    speed_rpm : float
        Spindle speed of the case (rpm); 600 rpm = 0.1 s delay.
    feed : float
        Feed per revolution (m); 100 um.
    design_depth : float
        Depth of cut the controllers are designed for (m); 250 um.
    nominal_pass, nominal_location : float
        Design point of the nominal H-infinity and velocity controllers (pass, m from the
        chuck); 0.3 m = 0.2 m from the right end.
    location_range : tuple of float
        Tool locations covered by the LPV polytope (m from the chuck); default 0.1-0.45 m.
        Nearer the chuck the actuator has almost no authority (mode shape -> 0) and no common
        certificate exists with it in the box; there the controller uses the box edge (the
        weights are clipped) and the verification grid checks the whole cutting zone.
    actuator, sensor, design, simulation
        Sub-specs.
    lobes_speed_range_rpm : tuple of float
        Speed range of the closed-loop lobes (rpm).
    lobes_n_speeds : int
        Speeds in that range.
    depth_max : float
        Largest depth searched by the lobes (m); a boundary beyond it is "stable up to
        depth_max".
    """

    shaft: TurningSpec = TurningSpec()
    speed_rpm: Annotated[float, Unit("rpm"), Pos] = 600.0
    feed: Annotated[float, Unit("m"), Pos] = 1e-4
    design_depth: Annotated[float, Unit("m"), Pos] = 2.5e-4
    nominal_pass: Annotated[float, Field(ge=0)] = 0.0
    nominal_location: Annotated[float, Unit("m"), Field(ge=0)] = 0.3
    location_range: Annotated[tuple[float, float], Unit("m")] = (0.1, 0.45)
    actuator: ActuatorLoopSpec = ActuatorLoopSpec()
    sensor: SensorSpec = SensorSpec()
    design: DesignSpec = DesignSpec()
    simulation: TurningSimSpec = TurningSimSpec()
    lobes_speed_range_rpm: Annotated[tuple[float, float], Unit("rpm")] = (400.0, 2400.0)
    lobes_n_speeds: Annotated[int, Field(ge=2, le=5000)] = 401
    depth_max: Annotated[float, Unit("m"), Pos] = 3e-3

    @model_validator(mode="after")
    def _checks(self):
        L = float(sum(self.shaft.step_lengths))
        lo, hi = self.location_range
        if not (0.0 < lo < hi < L):
            raise ParameterError(message("The 'location_range' (tool locations, m from the chuck)",
                                         f"two locations 0 < low < high < {L:g} m (inside the shaft)",
                                         self.location_range, "give tool locations on the shaft."))
        if not (lo <= self.nominal_location <= hi):
            raise ParameterError(message("The 'nominal_location'", f"inside location_range [{lo:g}, {hi:g}] m",
                                         self.nominal_location, "pick a design point on the shaft."))
        n = self.shaft.n_passes
        for name, ps in (("nominal_pass", [self.nominal_pass]), ("simulation.passes", self.simulation.passes)):
            bad = [p for p in ps if p > n]
            if bad:
                raise ParameterError(message(f"The '{name}'", f"between 0 and n_passes = {n}: a later pass "
                                             "would remove more than the remaining radius", bad,
                                             "give pass numbers within the machining plan."))
        stock = self.stock_per_pass()
        if self.design_depth > max(stock):
            raise ParameterError(message("The 'design_depth' (radial depth of cut)",
                                         f"at most the stock removed per pass, {1e6 * max(stock):.0f} um "
                                         "((initial - final diameter) / (2 n_passes))",
                                         f"{1e6 * self.design_depth:.0f} um",
                                         "lower the depth or increase n_passes/the stock."))
        s = self.simulation.start_location
        if s is not None and not (0.0 <= s <= L):
            raise ParameterError(message("The 'simulation.start_location'", f"on the shaft [0, {L:g}] m",
                                         s, "give a tool location in metres from the chuck."))
        lo_n, hi_n = self.lobes_speed_range_rpm
        if not 0 < lo_n < hi_n:
            raise ParameterError(message("The 'lobes_speed_range_rpm'", "0 < low < high (rpm)",
                                         self.lobes_speed_range_rpm, "give two increasing speeds."))
        fs = self.simulation.sample_rate_hz
        f_int = self.simulation.steps_per_rev * self.speed_rpm / 60.0
        ratio = f_int / fs
        if abs(ratio - round(ratio)) > 1e-9 or round(ratio) < 1:
            raise ParameterError(message("The 'simulation.sample_rate_hz'",
                                         f"a divisor of the integration rate {f_int:g} Hz "
                                         "(steps_per_rev x rev/s)", fs,
                                         "choose steps_per_rev and the sample rate so that they divide."))
        return self

    def stock_per_pass(self) -> list[float]:
        """Radial stock removed per pass on each step (m)."""
        d0, df = self.shaft.step_diameters, self.shaft.final_diameters
        return [(a - b) / (2 * self.shaft.n_passes) for a, b in zip(d0, df, strict=True)]

    @property
    def delay_s(self) -> float:
        """Spindle period = regenerative delay (s)."""
        return 60.0 / self.speed_rpm
