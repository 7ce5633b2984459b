"""Active boring bar (thesis ch. 8): bore error, RB forms, exact stability, GL memory, bad inputs."""

import math

import numpy as np
import pytest

from rotorlab.core.errors import ParameterError, UnstableError
from rotorlab.machining.boring import (
    bore_error,
    boring_model,
    rotating_frame_critical_depth,
    width_ratio,
)
from rotorlab.machining.boring_control.plant import BarPlant, Controller, pade_plant
from rotorlab.machining.boring_control.spec import BoringControlSpec
from rotorlab.machining.boring_control.verify import periodic_stability, sb_stability
from rotorlab.machining.spec import BoringSpec, ControllerSpec
from rotorlab.stability.lobes import lobes, multipliers

SB = BoringSpec()
PLANT = BarPlant.from_spec(SB)


def test_bore_error_is_the_additive_width_of_eq_8_9_and_8_14():
    # Reference: ellipse geometry -- ovality: 0 .. a - b twice per revolution; eccentricity:
    # 0 .. 2 Delta once per revolution; and the old ratio form equals w + delta at w = b_ref.
    ang = np.linspace(0, 2 * np.pi, 4001)
    ov = BoringSpec(ovality={"major_radius": 0.1, "minor_radius": 0.0999})
    d = bore_error(ov, ang)
    assert d.min() == pytest.approx(0.0, abs=1e-12) and d.max() == pytest.approx(1e-4, rel=1e-9)
    assert np.allclose(bore_error(ov, ang + np.pi), d, atol=1e-15)
    ec = BoringSpec(eccentricity={"bore_radius": 0.0999, "eccentricity": 5e-5})
    e = bore_error(ec, ang)
    assert e.min() == pytest.approx(0.0, abs=1e-12) and e.max() == pytest.approx(1e-4, rel=1e-9)
    assert np.allclose(ov.reference_depth * width_ratio(ov, ang), ov.reference_depth + d)


def test_additive_model_equals_ratio_model_at_the_reference_depth():
    # Reference: the two bore-error forms coincide at w = reference_depth (b = w + delta =
    # w s); the engine's multipliers must agree there and differ elsewhere.
    ov = BoringSpec(ovality={})
    a = multipliers(boring_model(ov), 900.0, ov.reference_depth, order=40)[0]
    b = multipliers(boring_model(ov.replace(bore_error_model="ratio")), 900.0, ov.reference_depth, order=40)[0]
    assert abs(a) == pytest.approx(abs(b), rel=1e-10)
    a2 = multipliers(boring_model(ov), 900.0, 4e-4, order=40)[0]
    b2 = multipliers(boring_model(ov.replace(bore_error_model="ratio")), 900.0, 4e-4, order=40)[0]
    assert abs(abs(a2) - abs(b2)) > 1e-3


def test_rotating_frame_lobes_equal_periodic_spectral_lobes():
    # Reference: two formulations of the consistent RB model -- autonomous in the rotating frame
    # (exact D-subdivision) and time-periodic in the fixed frame (spectral monodromy).
    rb = SB.replace(rotating=True, rb_frame="rotating")
    exact, _ = rotating_frame_critical_depth(rb, [600.0])
    per = lobes(boring_model(rb), [600.0], 0.005, n_scan=12, rtol=1e-7).data["min_depth_m"].values
    assert exact[0] == pytest.approx(per[0], rel=1e-4)


def test_rb_thesis_form_is_much_deeper_than_the_consistent_form():
    # Reference: second method for the thesis form (semi-discretization m = 120 vs spectral).
    th = boring_model(SB.replace(rotating=True, rb_frame="thesis"))
    a = lobes(th, [600.0], 0.005, n_scan=10).data["min_depth_m"].values[0]
    b = lobes(th, [600.0], 0.005, method="sd1", order=120, n_scan=10).data["min_depth_m"].values[0]
    assert a == pytest.approx(b, rel=0.03)
    c = rotating_frame_critical_depth(SB.replace(rotating=True, rb_frame="rotating"), [600.0])[0][0]
    assert a > 4 * c


_WF = 2 * np.pi * 1000.0
_LEAD = Controller("loop_shaping", K=(np.array([[-_WF]]), np.array([[1.0]]), np.array([[-2.5e4 * _WF**2]]),
                                      np.array([[2.5e4 * _WF]])))       # kd s / (1 + s / w_f), rational path


@pytest.mark.parametrize("ctrl", [Controller("pd", 0.0, 2.5e4), Controller("fopd", 5e4, 1.2e6, 0.5), _LEAD])
def test_exact_sb_stability_matches_engine_multipliers(ctrl):
    # Reference: second method -- the engine's spectral monodromy with the rational controller
    # (Oustaloup for s^lam) straddles the critical depth of the exact argument-principle test.
    r = sb_stability(PLANT, ctrl, 600.0, 3e-4)
    bc = r["critical_depth_m"]
    assert r["stable"] and np.isfinite(bc)
    lo = periodic_stability(SB, ctrl, 600.0, 0.98 * bc, order=100)["spectral_radius"]
    hi = periodic_stability(SB, ctrl, 600.0, 1.02 * bc, order=100)["spectral_radius"]
    assert lo < 1 < hi
    assert not sb_stability(PLANT, ctrl, 600.0, 1.02 * bc)["stable"]


def test_open_loop_exact_stability_matches_frequency_domain_lobes():
    # Reference: the Tlusty-Tobias lobes of machining.lobes (independent implementation).
    from rotorlab.machining.lobes import frequency_domain_lobes

    fd = frequency_domain_lobes(boring_model(SB), np.array([600.0]), 0.005)["min_depth_m"][0]
    assert sb_stability(PLANT, None, 600.0, 1e-4)["critical_depth_m"] == pytest.approx(fd, rel=2e-3)


def test_pade_design_model_has_order_11_and_matches_the_delay_plant_at_low_frequency():
    # Reference: thesis sec. 8.5.3 a (order 11 = 6 bar states + 5 Pade states) and the exact
    # plant Cs (sI - A0 + b Bf f c^T Cf (1 - e^{-sT}))^-1 Ba where the Pade fit holds (w T << 1).
    # (At the chatter frequency w T ~ 90 a 5th-order Pade is far off: designs are verified on
    # the exact delay system, never on this model.)
    import control

    depth, T = 6e-4, 0.1
    G = pade_plant(PLANT, 600.0, depth, 5)
    assert G.nstates == 11
    w = 2 * np.pi * 0.5
    s = 1j * w
    M = s * np.eye(6) - PLANT.A0 + depth * (1 - np.exp(-s * T)) * (PLANT.Bf @ np.outer(PLANT.force, PLANT.chip)
                                                                  @ PLANT.Cf)
    exact = (PLANT.Cs @ np.linalg.solve(M, PLANT.Ba))[0, 0]
    got = complex(np.asarray(control.evalfr(G, s)).ravel()[0])
    assert got == pytest.approx(exact, rel=1e-3)


def test_gl_memory_bound_for_high_passed_signals_holds():
    # Reference: the full-memory GL sum; the truncation error of the short memory must stay
    # below the stated bound for a high-passed step-plus-oscillation (bound on the raw signal).
    from scipy.signal import lfilter

    from rotorlab.control.fractional import gl_derivative, gl_memory_highpassed

    h, lam, tol, fl = 1e-4, 0.5, 2e-5, 5.0
    t = np.arange(0, 1.5, h)
    raw = 1e-5 * (1 - np.exp(-30 * t) * np.cos(2 * np.pi * 141 * t))
    a = math.exp(-2 * np.pi * fl * h)
    e = lfilter([1, -1], [1, -a], raw)               # discrete high-pass (no DC)
    L = gl_memory_highpassed(lam, h, tol, float(np.abs(raw).max()), fl)
    full = gl_derivative(e, h, lam)
    short = gl_derivative(e, h, lam, memory=L)
    assert L < t.size
    assert np.abs(full - short).max() <= tol


def test_simulated_static_deflection_matches_first_mode_statics():
    # Reference: eq 8.1 at s = 0 -- the settled tip deflection in x is psi1^2 F_x / omega^2
    # (below the critical depth the open-loop cut settles at the static deflection).
    from rotorlab.machining.boring_control.simulate import simulate_boring

    depth, feed = 1e-4, 2e-5
    r = simulate_boring(SB, None, speed_rpm=600.0, depth=depth, feed=feed, duration_s=2.0)
    x_end = float(r.data["d_m"].values[-1, 1])
    Fx = PLANT.static_force(depth, feed)[1]
    w = 2 * np.pi * PLANT.frequency_hz
    # the static cut also deflects z (slope), which shortens the chip: solve the 3x3 statics
    K = np.diag([w**2] * 3)
    S = PLANT.Cf[:, :3] @ np.linalg.solve(K, PLANT.Bf[3:, :])        # static compliance (m/N)
    d_static = S @ PLANT.force * depth * feed * PLANT.feed_factor
    assert x_end == pytest.approx(d_static[1], rel=2e-3)
    assert abs(d_static[1]) < abs(PLANT.psi1**2 * Fx / w**2) * 1.01


def test_single_oustaloup_used_by_stability_and_control():
    # Reference: the one implementation (control.fractional.oustaloup_abcd) with the band in rad/s.
    from rotorlab.control.fractional import oustaloup_abcd
    from rotorlab.stability.fractional import oustaloup_ss

    a = oustaloup_ss(0.4, (2.0, 5e3), 5)
    b = oustaloup_abcd(0.4, 2 * np.pi * 2.0, 2 * np.pi * 5e3, 5)
    for x, y in zip(a, b, strict=True):
        assert np.allclose(x, y)


def test_spectral_operator_memory_is_estimated_before_building(monkeypatch):
    # Regression (issue 15): a fopd controller made the collocation order ~9000 (115 GiB);
    # the order now follows the oscillation frequencies and a too-large operator is refused.
    from rotorlab.stability import spectral

    with pytest.raises(ParameterError, match="GiB"):
        spectral.check_operator_memory(17, 3, 9000)
    model = boring_model(SB.replace(controller=ControllerSpec(kind="fopd", kd=3e5, lam=0.5)))
    monkeypatch.setenv("ROTORLAB_MAX_OPERATOR_BYTES", str(2e8))
    mu = multipliers(model, 1200.0, 2e-4)        # fits in 200 MB with the automatic order
    assert abs(mu[0]) < 1


def test_bad_inputs_are_clear_errors():
    with pytest.raises(ParameterError, match="minor_radius"):
        BoringSpec(ovality={"major_radius": 0.0999, "minor_radius": 0.1})
    with pytest.raises(ParameterError, match="eccentricity"):
        BoringControlSpec(process={"eccentricity": {"eccentricity": 1e-4}}, depth=5e-5)
    with pytest.raises(ParameterError, match="lam"):
        Controller("fopd", 0.0, 1.0, 2.5)
    with pytest.raises(ParameterError):
        BoringControlSpec(fopd={"lam_initial": 0.0})
    with pytest.raises(ParameterError, match="air gap"):
        BoringControlSpec(actuator_gap=1e-8)


def test_unstabilisable_design_raises_instead_of_returning():
    from rotorlab.machining.boring_control.design import design_pd

    spec = BoringControlSpec(pd={"kd_max": 1e3, "kp_max": 0.0, "n_grid": 3}, max_evaluations=5)
    with pytest.raises(UnstableError, match="kd_max"):
        design_pd(spec)


@pytest.mark.parametrize("form, depth", [("thesis", 1.36e-3), ("rotating", 0.24e-3)])
def test_simulated_rb_growth_per_revolution_equals_engine_multiplier(form, depth):
    # Reference: second method -- the engine's dominant monodromy multiplier of the periodic
    # RB model against the shared cutting simulator fed with our geometry tables: the
    # once-per-revolution samples, differenced to remove the periodic forced part, grow by |mu|.
    from rotorlab.machining.boring_control.simulate import simulate_boring

    sp = SB.replace(rotating=True, rb_frame=form)
    mu = abs(multipliers(boring_model(sp), 600.0, depth, order=120)[0])
    r = simulate_boring(sp, None, speed_rpm=600.0, depth=depth, feed=5e-6, duration_s=12.0, steps_per_rev=2000)
    D = np.linalg.norm(np.diff(r.data["rev_d_start_m"].values, axis=0), axis=1)
    k = np.arange(D.size)
    g = np.exp(np.polyfit(k[k >= 40], np.log(D[k >= 40]), 1)[0])
    assert mu > 1.0
    assert g == pytest.approx(mu, rel=3e-3)


def test_fopd_design_never_needs_more_peak_force_than_the_pd():
    # Reference: property of the optimisation -- the PD^lambda search set (lam in [0.3, 1])
    # contains the PD (lam = 1 is exactly the PD law, the same sampled controller), the PD is a
    # start point and the best feasible point of all evaluations is kept, so on the same problem
    # peak(PD^lambda) <= peak(PD). Tolerance 1e-9 relative: the same deterministic simulation.
    from rotorlab.machining.boring_control.design import Evaluator, design_fopd, design_pd

    spec = BoringControlSpec(depth=6e-4, feed=2e-5, max_evaluations=8, design_duration_s=0.3,
                             pd={"n_grid": 5})
    ev = Evaluator(spec)
    pd, r_pd = design_pd(spec, ev)
    fo, r_fo = design_fopd(spec, pd.kp, ev, pd=pd)
    assert r_fo["peak_force_n"] <= r_pd["peak_force_n"] * (1 + 1e-9)
    assert r_fo["feasible"] and r_fo["verified"]["stable"]
    # evaluations are counted per optimisation, not the evaluator's shared running count
    assert r_fo["evaluations"] == (r_fo["optimiser_evaluations"] + r_fo["start_evaluations"]
                                   + r_fo["fallback_evaluations"])
    assert r_fo["evaluations"] < ev.n_eval
    assert r_fo["converged"] is False     # 8 evaluations: Nelder-Mead stops at its limit, flagged


@pytest.mark.parametrize("ecc, ok", [("0.3 mm", True), ("0.8 mm", False)])
def test_eccentricity_is_checked_against_the_depth_of_cut(ecc, ok):
    # Reference: geometry -- the tool stays in the cut while the eccentricity is at most the
    # depth of cut (0.6 mm here), not BoringSpec's stand-alone reference depth (0.2 mm).
    kw = {"process": {"eccentricity": {"eccentricity": ecc}}, "depth": "0.6 mm"}
    if ok:
        s = BoringControlSpec(**kw)
        assert s.process.reference_depth == pytest.approx(6e-4, rel=1e-12)
        assert s.process.eccentricity.eccentricity == pytest.approx(3e-4, rel=1e-12)
    else:
        with pytest.raises(ParameterError, match="eccentricity"):
            BoringControlSpec(**kw)


def test_loop_shaping_failure_is_one_clear_line_with_the_reason():
    # Regression (review of issue 15): with a 0.1 um actuator gap every stable candidate's
    # simulation stops because the bar closes the gap; the error says so (not "no stabilising
    # weight" plus a dump of all candidates) and names the fix.
    from rotorlab.machining.boring_control.design import design_loop_shaping

    spec = BoringControlSpec(actuator_gap=1e-7, loop_shaping={"weight_gains": [1.0, 1.5]})
    with pytest.raises(UnstableError) as exc:
        design_loop_shaping(spec)
    msg = str(exc.value)
    assert "\n" not in msg and len(msg) < 600
    assert "2 candidates" in msg and "actuator gap closed 2" in msg
    assert "Fix:" in msg and "actuator_gap" in msg
