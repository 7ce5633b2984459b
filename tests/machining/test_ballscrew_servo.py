"""Tests of the servo view and the sampled ball-screw loop (issue 13: real limits)."""

from __future__ import annotations

import numpy as np
import pytest

from rotorlab.control import lti, pid
from rotorlab.core.errors import ParameterError
from rotorlab.machining.ballscrew import sampled as sm
from rotorlab.machining.ballscrew import servo
from rotorlab.machining.ballscrew.control import (
    AxisDesign,
    ScheduledLoopShaping,
    closed_loop,
    design_loop_shaping,
    design_ppi,
    loop_gain,
)
from rotorlab.machining.ballscrew.model import ballscrew_model
from rotorlab.machining.ballscrew.simulate import lpv_tables, reference_abrupt, simulate_lpv
from rotorlab.machining.ballscrew.spec import (
    BallScrewControlSpec,
    BallScrewSpec,
    BallScrewStudySpec,
)

SPEC = BallScrewSpec()
CSPEC = BallScrewControlSpec()
NOM = ballscrew_model(SPEC, 0.02, 25.0)


@pytest.mark.slow
def test_delay_margin_puts_the_nyquist_curve_through_minus_one():
    # Reference: with the delay margin tau, L(jw) e^{-jw tau} touches -1 at a crossover;
    # with 0.9 tau it stays away (second computation on a dense grid).
    lo = design_loop_shaping(NOM, CSPEC, CSPEC.shaping_gain, "LSDP low")
    r = servo.servo_margins(NOM, lo)
    tau = r["delay_margin_s"]
    fc0 = [x[0] for x in r["crossovers"]]
    f = np.unique(np.concatenate([np.geomspace(1.0, 2000.0, 20000)]
                                 + [np.linspace(0.97 * x, 1.03 * x, 20001) for x in fc0]))
    L = loop_gain(NOM, lo, f)
    d = lambda tt: np.min(np.abs(1 + L * np.exp(-2j * np.pi * f * tt)))  # noqa: E731
    assert d(tau) < 2e-3
    assert d(0.9 * tau) > 0.02
    # signed margin: the crossover's phase re-measured from L
    fc, pm = min(r["crossovers"], key=lambda x: abs(x[1]))
    Lc = loop_gain(NOM, lo, [fc])[0]
    assert abs(Lc) == pytest.approx(1.0, rel=1e-3)
    assert pm == pytest.approx(float(servo.signed_phase_margin(Lc)), abs=1e-6)
    assert -180 < pm <= 180


def test_tuned_ppi_meets_its_ms_target_over_the_range():
    # Reference: Ms recomputed per grid plant by servo_margins (closed-loop code path).
    tu = servo.tune_ppi(SPEC, CSPEC, 1.7, masses=[25.0, 45.0], positions=[0.02, 0.5, 0.92])
    ax = AxisDesign("tuned", lti.as_ss(pid.cascade_ppi_ss(tu["kp1_outer_per_s"],
                                                          tu["kp2_N_s_per_m"], tu["ki_N_per_m"])))
    for m in (25.0, 45.0):
        for c in (0.02, 0.5, 0.92):
            r = servo.servo_margins(ballscrew_model(SPEC, c, m), ax)
            assert r["stable"]
            assert r["peak_sensitivity"] <= 1.7 * 1.01
    assert tu["thesis"]["worst_ms"] > 1.7            # the thesis gains miss the target
    with pytest.raises(ParameterError, match="target_ms"):
        servo.tune_ppi(SPEC, CSPEC, 0.9)


@pytest.mark.slow
def test_mass_tolerance_edge_is_the_stability_edge():
    # Reference: direct closed-loop eigenvalues just inside / outside the reported edge.
    sched = ScheduledLoopShaping(SPEC, CSPEC)
    mt = servo.mass_tolerance(SPEC, sched, [25.0, 35.0], [0.02, 0.5])
    over = mt["over_percent"] / 100
    wp = mt["worst_point"]
    m, c = wp["mass_kg"], wp["position_m"]
    model = ballscrew_model(SPEC, c, m)
    assert lti.is_stable(closed_loop(model, sched.axis(m * (1 + 0.98 * over), c)))
    assert not lti.is_stable(closed_loop(model, sched.axis(m * (1 + 1.02 * over), c)))
    assert 0 < over < 0.2                            # IGSLS: only a few percent overestimate


def test_hybrid_slow_pole_is_reported():
    # Reference: the slowest eigenvalue of the closed-loop A matrix.
    from rotorlab.machining.ballscrew.control import hybrid

    lo = design_loop_shaping(NOM, CSPEC, CSPEC.shaping_gain, "LSDP low")
    h = hybrid(design_ppi(CSPEC), lo)
    r = servo.servo_margins(NOM, h)
    ev = np.linalg.eigvals(np.asarray(closed_loop(NOM, h).A))
    assert r["slowest_pole_per_s"] == pytest.approx(float(np.max(ev.real)), rel=1e-9)
    assert r["slowest_time_constant_s"] > 60         # minutes to settle


@pytest.mark.slow
def test_sampled_loop_matches_the_continuous_one_without_limits():
    # Second method: the continuous LPV RK4 simulation; with a fine encoder, no torque limit
    # in reach and 10 kHz sampling the sampled P-PI tracks the same move to a few percent.
    ppi = design_ppi(CSPEC)
    ref = lambda tt: reference_abrupt(tt, 0.02, 0.05, 0.5)  # noqa: E731
    run = sm.simulate_sampled(SPEC, ppi, 0.4, ref, np.zeros_like, mass=25.0, fs_hz=10e3,
                              torque_limit=1e6, linear_encoder_resolution=1e-12,
                              rotary_encoder_resolution=1e-12,
                              positions=np.linspace(0.01, 0.2, 20))
    tab = lpv_tables(SPEC, lambda _p: ppi, np.linspace(0.01, 0.2, 20), 25.0)
    t, Y, ok = simulate_lpv(tab, 0.4, lambda tt: np.column_stack([ref(tt), 0 * tt, 0 * tt]))
    e_c = np.max(np.abs(ref(t) - Y[:, 1])[t > 0.05])
    e_s = np.max(np.abs(run.r - run.x[:, 1])[run.t > 0.05])
    assert ok and run.bounded
    assert e_s == pytest.approx(e_c, rel=0.05)


def test_torque_limit_and_quantisation_are_applied():
    lo = design_loop_shaping(NOM, CSPEC, CSPEC.shaping_gain_high, "LSDP high")
    ref = lambda tt: reference_abrupt(tt, 0.02, 0.05, 0.3)  # noqa: E731
    run = sm.simulate_sampled(SPEC, lo, 0.1, ref, np.zeros_like, mass=25.0, fs_hz=10e3,
                              torque_limit=0.5, linear_encoder_resolution=1e-6,
                              rotary_encoder_resolution=np.radians(0.01),
                              positions=np.linspace(0.01, 0.2, 10))
    assert np.max(np.abs(run.torque)) <= 0.5 + 1e-12
    assert run.saturated_fraction > 0                       # the abrupt start saturates
    assert np.max(np.abs(run.torque_cmd)) > 0.5
    k = run.x2_meas / 1e-6
    assert np.allclose(k, np.round(k), atol=1e-6)           # multiples of the encoder step
    with pytest.raises(ParameterError, match="torque_limit"):
        sm.simulate_sampled(SPEC, lo, 0.1, ref, np.zeros_like, mass=25.0, fs_hz=10e3,
                            torque_limit=0.0, linear_encoder_resolution=1e-6,
                            rotary_encoder_resolution=1e-5)


def test_recursive_mass_estimate_converges_on_noisy_signals():
    # Reference: the true carriage mass of the simulated plant (30 kg).
    ppi = design_ppi(CSPEC)
    ref = lambda tt: reference_abrupt(tt, 0.02, 0.1, 1.0)  # noqa: E731
    run = sm.simulate_sampled(SPEC, ppi, 0.3, ref, np.zeros_like, mass=30.0, fs_hz=10e3,
                              torque_limit=3.8, linear_encoder_resolution=100e-9,
                              rotary_encoder_resolution=np.radians(0.001),
                              positions=np.linspace(0.01, 0.2, 10))
    me = sm.recursive_mass_estimate(SPEC, run, mass_true=30.0, position=0.02, torque_noise=0.01)
    assert me["estimate_kg"] == pytest.approx(30.0, rel=0.05)
    assert me["convergence_time_s"] is not None and me["convergence_time_s"] < 0.3


@pytest.mark.parametrize("kw, field", [
    ({"linear_encoder_resolution": 0.0}, "linear_encoder_resolution"),
    ({"rotary_encoder_resolution": -1e-5}, "rotary_encoder_resolution"),
    ({"torque_limit": 0.01}, "static load"),
    ({"estimated_mass": 50.0}, "estimated_mass"),
    ({"drive": {"carriage_mass": 20.0}}, "drive.carriage_mass"),
])
def test_bad_limits_are_refused_naming_the_field(kw, field):
    with pytest.raises(ParameterError, match=field):
        BallScrewStudySpec(**kw)
