"""Tests of the chapter-7 chatter control room (rotorlab.machining.turning_control).

Each test checks a computed value against an independent reference named in the test.
"""

import numpy as np
import pytest

import control
from rotorlab.control import lti
from rotorlab.core.errors import ConvergenceError, ParameterError
from rotorlab.machining.turning import shaft_modes, turning_H
from rotorlab.machining.turning_control import design as D
from rotorlab.machining.turning_control import plant as P
from rotorlab.machining.turning_control import verify as V
from rotorlab.machining.turning_control.spec import TurningControlSpec


def small_spec(**kw):
    """Coarse grids for fast tests (same physics as the bundled case)."""
    base = {"design": {"fit_passes": 3, "fit_locations": 5, "verify_passes": 2, "verify_locations": 3},
            "simulation": {"steps_per_rev": 1000, "sample_rate_hz": 10000.0}}
    base.update(kw)
    return TurningControlSpec(**base)


@pytest.fixture(scope="module")
def spec():
    return small_spec()


@pytest.fixture(scope="module")
def designs(spec):
    lp = P.lpv_plant(spec)
    return lp, D.design_all(spec, lp)


def _T_hh(G):
    return control.ss(G.A, G.B[:, :1], G.C[:1], G.D[:1, :1])


def test_frozen_point_matches_fe_modes(spec):
    # Reference: rotorlab.machining.turning.shaft_modes (the FE model's own interpolation).
    for p, x in ((0.0, 0.3), (3.5, 0.27), (10.0, 0.12)):
        pt = P.frozen_point(spec, p, x)
        sm = shaft_modes(spec.shaft.replace(pass_number=p, tool_location=x), 1)
        assert pt.omega == pytest.approx(2 * np.pi * sm["frequencies_hz"][0], rel=1e-10)
        assert pt.phi_t == pytest.approx(sm["phi_tool"][0], rel=1e-10)


def test_force_is_rank_one_of_eq_7_20(spec):
    # Reference: eq 7.20-7.22, g23 / g21 = tan(alpha) in every row: H = v w^T exactly.
    v, w = P.force_vectors(spec)
    assert np.allclose(np.outer(v, w), turning_H(spec.shaft), rtol=1e-12)
    assert w[1] / w[0] == pytest.approx(np.tan(np.deg2rad(30.0)), rel=1e-12)


def test_small_gain_boundary_is_the_tlusty_absolute_minimum(spec):
    # Reference: Tlusty-Tobias / D-subdivision (rotorlab.stability.tlusty.critical_depth): for
    # the SISO regenerative loop ||T_hh||_inf = 1 exactly at the speed-independent minimum
    # critical depth (|b g_b| < 1  <=>  b < -1/(2 Re g)).
    from rotorlab.stability.tlusty import critical_depth

    pt = P.frozen_point(spec, 10.0, 0.3)
    lo, hi = 1e-5, 3e-4
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if lti.peak_gain(_T_hh(P.design_plant(spec, pt, mid))).peak < 1 else (lo, mid)
    m = V.engine_model(spec, 10.0, 0.3, None)
    # the tool-only negative-stiffness loop is included in both; dense speeds reach the envelope
    speeds = np.linspace(560.0, 640.0, 801)
    b_exact = np.min(critical_depth(turning_H(spec.shaft), speeds, structure=m.closed_structure(), n_freq=6000))
    assert lo == pytest.approx(b_exact, rel=0.01)


def test_pade_error_against_polynomial_pade():
    # Reference: control.pade polynomials evaluated directly (low orders, no overflow there).
    w = 2 * np.pi * np.linspace(0.0, 60.0, 4001)
    for n in (1, 2, 4, 6):
        num, den = control.pade(0.1, n)
        R = np.polyval(num, 1j * w) / np.polyval(den, 1j * w)
        ref = np.max(np.abs(np.exp(-1j * w * 0.1) - R))
        assert P.pade_error(0.1, n, (0.0, 60.0)) == pytest.approx(ref, rel=1e-8)


def test_delay_model_needs_order_above_100_at_600rpm(spec):
    # Reference: the Pade [n/n] error reaches 0.1 near w T = 1.8 n (measured above for
    # n <= 32); the 250-420 Hz band at T = 0.1 s has w T up to 265 -> n ~ 140-150.
    dm = P.delay_model(spec)
    assert dm["order"] is None and not dm["pade_used"] and dm["error_bound"] == 1.0
    assert "unit-norm delay uncertainty" in dm["reason"]
    assert 120 <= dm["order_needed"] <= 170
    assert dm["thesis_order_error"] > 1.9


def test_lpv_map_is_exactly_affine_and_weights_reproduce_plants(spec):
    # Reference: the design plant built directly at FE points between the grid nodes.
    lp = P.lpv_plant(spec)
    assert lp.residual < 1e-9 and lp.names == ("omega", "phi_t^2/omega")
    pt = P.frozen_point(spec, 6.3, 0.33)
    direct = P.design_plant(spec, pt, tool=False, sensor=False, washout=True,
                            noise_through_washout=P.LPV_NOISE_THROUGH)
    p = lp.params(pt.omega, pt.phi_t, pt.phi_a)
    wts = lp.weights(p)
    assert wts.sum() == pytest.approx(1.0) and np.all(wts >= 0)
    mixed = sum(wi * np.asarray(G.A) for wi, G in zip(wts, lp.vertices(), strict=True))
    assert np.allclose(mixed, direct.A, rtol=1e-9, atol=1e-9 * np.abs(direct.A).max())


@pytest.mark.slow
def test_lpv_certificate_and_interior_norms(spec, designs):
    # Reference: quadratic H-infinity performance (Apkarian & Gahinet 1995): the certificate
    # checked in numpy at the vertices, and the frequency-grid peak at interior frozen points
    # (FE plants, controller interpolated with the same weights) <= gamma.
    lp, ctl = designs
    lpv = ctl["LPV"]
    cert = lpv.lpv.check_certificate()
    assert cert["ok"]
    assert lpv.info["controller_pole_max_hz"] <= spec.design.pole_bound_hz * (1 + 1e-6)
    for p, x in ((0.0, 0.3), (10.0, 0.3), (5.0, 0.2), (7.5, 0.41)):
        pt = P.frozen_point(spec, p, x)
        G = P.design_plant(spec, pt, tool=False, sensor=False, washout=True,
                           noise_through_washout=P.LPV_NOISE_THROUGH)
        wts = lp.weights(lp.params(pt.omega, pt.phi_t, pt.phi_a))
        cl = lti.closed_loop(G, lpv.lpv.controller(wts), 1, 1)
        assert lti.is_stable(cl)
        assert lti.peak_gain(cl).peak <= lpv.lpv.gamma * (1 + 1e-4)


@pytest.mark.slow
def test_closed_loop_lobes_two_engine_methods_agree(spec, designs):
    # Reference: two independent engine methods on the delay system -- exact D-subdivision and
    # spectral collocation of the monodromy.
    _, ctl = designs
    out = V.lobes_two_methods(spec, {"LPV": ctl["LPV"], "velocity": ctl["velocity"]}, [(10.0, 0.3)], [2400.0])
    for rows in out.values():
        assert rows[0]["max_rel_diff"] < 0.01


@pytest.mark.slow
def test_designs_raise_the_600rpm_critical_depth(spec, designs):
    # Reference: the small-gain certificate ||T_hh|| < 1 at 250 um implies (SISO) a critical
    # depth above 250 um at every speed; checked with the exact lobes of the full model
    # (tool, x and y shaft modes, probe, current loop).
    _, ctl = designs
    for nm in ("nominal Hinf", "LPV"):
        pt = P.frozen_point(spec, 0.0, 0.3)
        assert D.closed_loop_norms(spec, pt, ctl[nm].at(0.0, 0.3))["T_hh"] < 1
        d = V.critical_depths(V.engine_model(spec, 0.0, 0.3, ctl[nm].at_si(0.0, 0.3)), [600.0], spec.depth_max)
        assert d["depth_m"][0] > spec.design_depth
    ol = V.critical_depths(V.engine_model(spec, 0.0, 0.3, None), [600.0], spec.depth_max)["depth_m"][0]
    assert ol < spec.design_depth


def test_controllers_leave_the_static_feed_force_deflection(spec, designs):
    # Reference: the final-value theorem -- the static actuator force is K(0) times the static
    # deflection x_a = phi_a phi_t Fx / omega^2 (first mode); the washout W(0) = WASHOUT_LEAK
    # scales the design's DC gain, and velocity feedback is a differentiator (K(0) = 0).
    # Claim checked: at pass 10, 0.3 m, the static force is below 1 % of the actuator's
    # authority (before the washout the LPV controller held 22 N of 63 N), and the washout
    # changes the controller at the shaft frequency by ~w_h / omega (1 %).
    _, ctl = designs
    fmax = spec.actuator.actuator().max_force
    pt = P.frozen_point(spec, 10.0, 0.3)
    x_st = P.static_deflection(spec, pt)
    for nm, c in ctl.items():
        K = c.at_si(10.0, 0.3)
        f_static = abs(float(np.real(lti.freq_response(K, np.array([0.0])).ravel()[0]))) * x_st
        assert f_static < 0.01 * fmax, nm
        if c.washout is not None:
            w = np.array([pt.omega])
            raw = c.K if c.lpv is None else c.lpv.controller(c.weights(10.0, 0.3))
            ratio = lti.freq_response(K, w).ravel()[0] / (P.LENGTH_SCALE * lti.freq_response(raw, w).ravel()[0])
            assert abs(ratio - 1) < 0.02, nm          # |1 - W(i w)| ~ w_h / omega = 1 %
    assert P.WASHOUT_LEAK <= 1e-3


def test_saved_certificate_rechecks_and_detects_corruption(spec, designs, tmp_path):
    # Reference: the bounded-real-lemma check in numpy (PolytopicOFResult.check_certificate,
    # Boyd et al. 1994) run on the arrays read back from the netCDF file; halving the level
    # must fail it. The scaled X, Y map back to the unscaled ones (X = w0 T X_s T).
    from rotorlab.machining.turning_control.certificate import LPVCertificate

    _, ctl = designs
    cert = LPVCertificate.from_controller(ctl["LPV"])
    back = LPVCertificate.load(cert.save(tmp_path / "certificate.nc"))
    assert back.check()["ok"]
    back.data.attrs["gamma"] = 0.5 * back.data.attrs["gamma_opt"]
    assert not back.check()["ok"]
    sc = ctl["LPV"].lpv.scaling
    d = np.asarray(sc["state_scale"])
    X = sc["time_scale"] * d[:, None] * cert.data["X_scaled"].values * d[None, :]
    assert np.allclose(X, ctl["LPV"].lpv.X, rtol=1e-10, atol=0)
    assert cert.summary()["conditioning"]["X_cond_scaled"] < 1e6


def test_simulated_static_deflection_matches_formula(spec):
    # Reference: static first-mode deflection x = phi_a phi_t Fx / omega^2 with Fx the static
    # feed force of eq 7.21 (the simulator integrates the full structure with the tool).
    from rotorlab.machining.turning_control.simulate import simulate_point

    b = 5e-5                                               # well below the critical depth
    r = simulate_point(spec, None, 0.0, 0.3, depth=b, n_revs=40)
    assert not r.summary()["diverged"]
    y = float(np.asarray(r.data["d_m"].values)[-1, 1])      # shaft x at the tool (= actuator)
    ref = P.static_deflection(spec, P.frozen_point(spec, 0.0, 0.3), b)
    assert abs(y) == pytest.approx(ref, rel=0.05)


def test_simulation_chatters_above_the_exact_critical_depth(spec):
    # Reference: exact open-loop critical depth at 600 rpm (engine); the time simulation
    # must grow 20 % above it.
    from rotorlab.machining.turning_control.simulate import simulate_point

    bc = V.critical_depths(V.engine_model(spec, 10.0, 0.3, None), [600.0], spec.depth_max)["depth_m"][0]
    hi = simulate_point(spec, None, 10.0, 0.3, depth=1.2 * bc, n_revs=40).summary()
    assert hi["diverged"] or hi["growth_per_rev"] > 1.0


# -- bad inputs -------------------------------------------------------------------------------
@pytest.mark.parametrize("kw, match", [
    ({"location_range": (0.1, 0.7)}, "location_range"),
    ({"nominal_pass": 12}, "remaining radius"),
    ({"simulation": {"passes": [11]}}, "remaining radius"),
    ({"design_depth": 3e-4}, "stock"),
])
def test_bad_inputs_raise_parameter_error(kw, match):
    with pytest.raises(ParameterError, match=match) as e:
        small_spec(**kw)
    assert "Fix:" in str(e.value)


def test_tool_location_outside_shaft(spec):
    with pytest.raises(ParameterError, match="on the shaft"):
        P.frozen_point(spec, 0.0, 0.6)


def test_gap_at_or_below_static_deflection():
    from rotorlab.machining.turning_control.study import _check_gap

    with pytest.raises(ParameterError, match="air gap"):
        _check_gap(small_spec(actuator={"gap": 2e-5}))


def test_infeasible_lmi_is_a_clear_error():
    # a closed-loop pole disk inside the current loop's fixed 2 kHz pole cannot be met
    s = small_spec(design={"fit_passes": 3, "fit_locations": 5, "pole_bound_hz": 300.0})
    with pytest.raises(ConvergenceError, match="LPV") as e:
        D.lpv_hinf(s, P.lpv_plant(s))
    msg = str(e.value)                       # one what / expected / got / fix sentence
    assert msg.count("Fix:") == 1 and msg.count(" Got ") == 1 and ".." not in msg, msg


def test_pass_simulation_cuts_only_where_there_is_stock():
    # Reference: the machining plan -- the last step (15 -> 15 mm) has no stock, so the width
    # of cut (and the cutting force) is zero while the tool is on it (x > 0.4 m).
    from rotorlab.machining.turning_control.simulate import simulate_pass

    s = small_spec(simulation={"steps_per_rev": 1000, "sample_rate_hz": 10000.0, "start_location": 0.49})
    r = simulate_pass(s, None, 1.0, n_grid=11, n_revs=300)          # 0.49 -> 0.46 m
    assert r.summary()["peak_cutting_force_n"] == pytest.approx(0.0, abs=1e-9)
    s2 = small_spec(simulation={"steps_per_rev": 1000, "sample_rate_hz": 10000.0, "start_location": 0.2})
    r2 = simulate_pass(s2, None, 1.0, n_grid=11, n_revs=20)          # on the 2nd step: cutting
    v, w = P.force_vectors(s2)
    static = s2.design_depth * s2.feed * np.linalg.norm(v) * w[0]    # static force of eq 7.20-7.22
    assert r2.summary()["peak_cutting_force_n"] == pytest.approx(static, rel=0.1)
