"""Specification of the chapter-8 active boring-bar study (thesis sections 8.5-8.6).

:class:`BoringControlSpec` names the process (:class:`~rotorlab.machining.spec.BoringSpec`:
bar, cutting coefficients, bore errors, SB or RB), the cutting point (speed, depth, feed), the
actuator (Table 8.1 preset, 60 mm from the clamp), the band-pass filter in the loop, the
controller sampling, and the settings of the three designs (loop shaping on the Pade model, PD,
PD^lambda by optimisation) and of the rotating-bar case. SI units inside; a TOML file may give
units ("0.6 mm", "20 um", "600 rpm").

Choices where the thesis is silent (documented in :mod:`rotorlab.cases.chapter8`): speed
600 rpm for the SB case too (the RB speed), band-pass 5 Hz - 2 kHz (first order each side),
controller sampled at 10 kHz, the tool enters the cut at full depth at t = 0 with the bar at
rest, the tip deflection is the measured signal (eq 8.30).
"""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import Field, model_validator

from rotorlab.core.errors import ParameterError, message
from rotorlab.core.spec import Spec, Unit
from rotorlab.machining.spec import BoringSpec

__all__ = ["BandPassSpec", "LoopShapingSpec", "PDDesignSpec", "FOPDDesignSpec", "RBCaseSpec",
           "BoringControlSpec"]

Pos = Field(gt=0)


class BandPassSpec(Spec):
    """Band-pass filter between the sensor and the controller (thesis sec. 8.5.4 b).

    ``F(s) = (s / w_l) / (1 + s / w_l) * 1 / (1 + s / w_h)``: removes the static deflection
    (no actuator saturation from the steady cut) and rolls the derivative off.

    Parameters
    ----------
    low_hz, high_hz : float
        Corner frequencies (Hz), ``0 < low_hz < high_hz``.
    """

    low_hz: Annotated[float, Unit("Hz"), Pos] = 5.0
    high_hz: Annotated[float, Unit("Hz"), Pos] = 2000.0

    @model_validator(mode="after")
    def _order(self):
        if not self.low_hz < self.high_hz:
            raise ParameterError(message("The band-pass 'low_hz'", "below high_hz (Hz)",
                                         (self.low_hz, self.high_hz), "swap the corner frequencies."))
        return self


class LoopShapingSpec(Spec):
    """Glover-McFarlane loop shaping on the Pade model (thesis sec. 8.5.3 a).

    Parameters
    ----------
    pade_order : int
        Order of the Pade approximation of the regenerative delay (5: plant order 11).
    factor : float
        ``gamma = factor * gamma_min`` (> 1).
    weight_gains : list of float
        Candidate pre-compensator gains ``W1`` (-) relative to the inverse plant gain at the
        bar mode; the stabilising one with the smallest peak force is kept.
    """

    pade_order: Annotated[int, Field(ge=1, le=10)] = 5
    factor: Annotated[float, Field(gt=1.0, le=5.0)] = 1.1
    weight_gains: list[float] = [0.75, 1.0, 1.25, 1.5, 2.0, 3.0]


class PDDesignSpec(Spec):
    """PD design: stability map over (kp, kd), then a derivative-free optimiser.

    Parameters
    ----------
    kp_max : float
        Largest proportional gain of the map (N/m).
    kd_max : float
        Largest derivative gain of the map (N s/m).
    n_grid : int
        Map points per gain.
    """

    kp_max: Annotated[float, Unit("N/m"), Field(ge=0)] = 2.0e7
    kd_max: Annotated[float, Unit("N*s/m"), Pos] = 1.2e5
    n_grid: Annotated[int, Field(ge=3, le=60)] = 13


class FOPDDesignSpec(Spec):
    """PD^lambda design (thesis Figure 8.8): map first guess, then optimisation over (kp, kd, lam).

    Parameters
    ----------
    lam_initial : float
        Order of the first guess (-), 0 < lam < 2.
    lam_bounds : tuple of float
        Search interval of lam (-), inside (0, 2).
    force_tolerance : float
        Accepted error of the control force from the short GL memory (N); with the bound on the
        filtered error it fixes the memory length (Podlubny's short-memory principle).
    fluctuation_lam : float
        Order of the extra "low lambda" run (thesis Figure 8.9: 0.2).
    """

    lam_initial: Annotated[float, Field(gt=0, lt=2)] = 0.5
    lam_bounds: tuple[float, float] = (0.3, 1.0)
    force_tolerance: Annotated[float, Unit("N"), Pos] = 0.5
    fluctuation_lam: Annotated[float, Field(gt=0, lt=2)] = 0.2

    @model_validator(mode="after")
    def _bounds(self):
        lo, hi = self.lam_bounds
        if not (0 < lo < hi < 2) or not (lo <= self.lam_initial <= hi):
            raise ParameterError(message("The PD^lambda 'lam_bounds'", "0 < low < high < 2 containing "
                                         "lam_initial", (self.lam_bounds, self.lam_initial),
                                         "give e.g. lam_bounds = [0.3, 1.0] and lam_initial = 0.5."))
        return self


class RBCaseSpec(Spec):
    """Rotating-bar case of thesis sec. 8.6.2.

    Parameters
    ----------
    speed_rpm : float
        Bar speed (rpm) (600).
    depth : float
        Depth of cut of the closed-loop run (m) (1.6 mm, in the chatter zone).
    feed : float
        Feed per revolution (m) (5 um/rev).
    depth_max : float
        Largest depth searched for the open-loop critical depth (m).
    """

    speed_rpm: Annotated[float, Unit("rpm"), Pos] = 600.0
    depth: Annotated[float, Unit("m"), Pos] = 1.6e-3
    feed: Annotated[float, Unit("m"), Pos] = 5e-6
    depth_max: Annotated[float, Unit("m"), Pos] = 5e-3


class BoringControlSpec(Spec):
    """The chapter-8 active boring-bar study.

    Parameters
    ----------
    process : BoringSpec
        Bar and cut (SB by default; ``rotating`` is set per case by the study). Its
        ``reference_depth`` is always set to ``depth`` (m): the bore errors are referred to the
        depth of cut, and the eccentricity must not exceed it.
    speed_rpm : float
        Spindle speed of the SB case (rpm).
    depth : float
        Depth (width) of cut of the SB closed-loop case (m) (0.6 mm).
    feed : float
        Feed per revolution (m) (20 um/rev).
    actuator : str
        Actuator preset of :func:`rotorlab.control.actuator.actuator_preset` ("table_8_1").
    actuator_gap : float, optional
        Override the preset's nominal air gap (m).
    actuator_mode : {"ideal", "current"}
        Force law in the simulation: ideal force with the actuator's force limit, or the
        nonlinear differential-magnet law through the inverse current map with current saturation.
    filter : BandPassSpec
        Band-pass filter in the loop.
    sample_rate_hz : float
        Controller sampling rate (Hz).
    steps_per_rev : int, optional
        Simulation steps per revolution (default: 2 per controller sample).
    duration_s : float
        Simulated time of the reported responses (s).
    design_duration_s : float
        Simulated time per objective evaluation of the optimiser (s).
    settle_time_s : float
        Settling bound: after this time the control-force envelope must stay below
        ``settle_fraction`` of its peak (s).
    settle_fraction : float
        See ``settle_time_s`` (-).
    depth_margin : float
        Required ratio critical depth / depth of the closed loop (-), > 1.
    optimiser : {"Nelder-Mead", "Powell"}
        scipy.optimize.minimize method.
    max_evaluations : int
        Objective evaluations per optimisation.
    loop_shaping, pd, fopd : design settings
    rb : RBCaseSpec
    noise_std : float
        Sensor noise (m, standard deviation).
    seed : int
        Seed of the sensor noise.
    """

    process: BoringSpec = BoringSpec()
    speed_rpm: Annotated[float, Unit("rpm"), Pos] = 600.0
    depth: Annotated[float, Unit("m"), Pos] = 6e-4
    feed: Annotated[float, Unit("m"), Pos] = 2e-5
    actuator: str = "table_8_1"
    actuator_gap: Annotated[float, Unit("m"), Pos] | None = None
    actuator_mode: Literal["ideal", "current"] = "current"
    filter: BandPassSpec = BandPassSpec()
    sample_rate_hz: Annotated[float, Unit("Hz"), Pos] = 1.0e4
    steps_per_rev: Annotated[int, Field(ge=20, le=200000)] | None = None
    duration_s: Annotated[float, Unit("s"), Pos] = 2.0
    design_duration_s: Annotated[float, Unit("s"), Pos] = 0.4
    settle_time_s: Annotated[float, Unit("s"), Pos] = 0.25
    settle_fraction: Annotated[float, Field(gt=0, lt=1)] = 0.1
    depth_margin: Annotated[float, Field(gt=1.0, lt=10.0)] = 1.05
    optimiser: Literal["Nelder-Mead", "Powell"] = "Nelder-Mead"
    max_evaluations: Annotated[int, Field(ge=5, le=2000)] = 60
    loop_shaping: LoopShapingSpec = LoopShapingSpec()
    pd: PDDesignSpec = PDDesignSpec()
    fopd: FOPDDesignSpec = FOPDDesignSpec()
    rb: RBCaseSpec = RBCaseSpec()
    noise_std: Annotated[float, Unit("m"), Field(ge=0)] = 0.0
    seed: int = 0

    @model_validator(mode="before")
    @classmethod
    def _reference_depth(cls, data):
        """The bore errors' reference depth is the SB depth of cut: ``process.reference_depth = depth``.

        So the process's check "eccentricity at most the depth of cut" uses the cutting depth
        (not BoringSpec's stand-alone default 0.2 mm). Left alone when ``depth`` itself is invalid
        (its own error is then the one reported).
        """
        import math

        from rotorlab.core.units import to_unit

        if not isinstance(data, dict):
            return data
        raw = data.get("depth", cls.model_fields["depth"].default)
        try:
            depth = float(to_unit(raw, "m", "depth"))
        except (ParameterError, ValueError, TypeError):   # the field validator reports it
            return data
        if not (math.isfinite(depth) and depth > 0):
            return data
        proc = data.get("process")
        if proc is None:
            proc = {}
        elif isinstance(proc, BoringSpec):
            proc = proc.model_dump()
        elif not isinstance(proc, dict):
            return data
        return {**data, "process": {**proc, "reference_depth": depth}}

    @model_validator(mode="after")
    def _checks(self):
        from rotorlab.control.actuator import ACTUATOR_PRESETS

        if self.actuator not in ACTUATOR_PRESETS:
            import difflib

            close = difflib.get_close_matches(self.actuator, ACTUATOR_PRESETS, n=1)
            raise ParameterError(message("The field 'actuator'", f"one of {sorted(ACTUATOR_PRESETS)}",
                                         self.actuator, f"did you mean '{close[0]}'?" if close
                                         else "name a thesis table preset."))
        ecc = self.process.eccentricity
        if ecc is not None and ecc.eccentricity > self.depth:
            raise ParameterError(message("The 'eccentricity'", f"at most the depth of cut {self.depth:g} m",
                                         ecc.eccentricity, "reduce the eccentricity or cut deeper."))
        if self.settle_time_s >= self.design_duration_s or self.settle_time_s >= self.duration_s:
            raise ParameterError(message("The field 'settle_time_s'", "shorter than design_duration_s "
                                         "and duration_s (s)", (self.settle_time_s, self.design_duration_s,
                                                                self.duration_s),
                                         "simulate longer or relax the settling bound."))
        # the actuator gap must exceed the static deflection of the bar at the actuator
        from rotorlab.machining.boring_control.plant import static_deflection_at_actuator

        for depth, feed, rot in ((self.depth, self.feed, False), (self.rb.depth, self.rb.feed, True)):
            d = static_deflection_at_actuator(self.process.replace(rotating=rot), depth, feed)
            if d >= self.gap:
                raise ParameterError(message("The actuator air gap", f"larger than the static bar "
                                             f"deflection at the actuator ({d:.3g} m at depth {depth:g} m, "
                                             f"feed {feed:g} m/rev)", self.gap,
                                             "use a larger gap (Table 8.1: 1 mm) or a lighter cut."))
        return self

    @property
    def gap(self) -> float:
        """Nominal air gap of the actuator (m)."""
        return self.actuator_spec().gap

    def actuator_spec(self):
        """The :class:`~rotorlab.control.actuator.ActuatorSpec` of the study."""
        from rotorlab.control.actuator import actuator_preset

        over = {} if self.actuator_gap is None else {"gap": self.actuator_gap}
        return actuator_preset(self.actuator, **over)
