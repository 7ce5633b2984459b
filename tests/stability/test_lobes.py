"""Lobe diagrams on the 2-DOF milling benchmark of Insperger & Stepan (2004)."""

import json

import numpy as np
import pytest

from rotorlab.core.errors import ConfigError, ParameterError
from rotorlab.core.result import Result
from rotorlab.stability.benchmark_models import insperger_benchmark
from rotorlab.stability.lobes import lobes, multipliers, stability_map, sweep_metrics

SPEEDS = np.array([6000.0, 9000.0, 11000.0, 14500.0, 18500.0, 23000.0])


@pytest.fixture(scope="module")
def ref_down():
    return lobes(insperger_benchmark(0.05, "down"), SPEEDS, 0.01, order=20, n_scan=40)


def test_methods_agree_when_converged(ref_down):
    # reference: spectral p = 20 (converged to < 1e-6); second/third methods with fine grids
    model = insperger_benchmark(0.05, "down")
    w_ref = ref_down.data["critical_depth_m"].values
    # (SD at 5 % immersion converges irregularly, the breakpoints being off-grid: m = 160/200)
    for method, m, sel in (("sd1", 160, [0, 3, 4]), ("sd0", 200, [0, 3])):
        got = lobes(model, SPEEDS[sel], 0.01, method=method, order=m, n_scan=12).data["critical_depth_m"].values
        assert got.shape == w_ref[sel].shape
        np.testing.assert_allclose(got, w_ref[sel], rtol=5e-3, equal_nan=True)


def test_full_discretization_agrees_at_full_immersion():
    # reference: spectral p = 20; FD1 needs resolved breakpoints, use full immersion (H continuous)
    model = insperger_benchmark(1.0, "down")
    sp = np.array([8000.0, 15000.0])
    ref = lobes(model, sp, 1e-3, order=20, n_scan=30).data["min_depth_m"].values
    got = lobes(model, sp, 1e-3, method="fd1", order=100, n_scan=10).data["min_depth_m"].values
    np.testing.assert_allclose(got, ref, rtol=5e-3)


def test_up_and_down_lobes_coincide_for_symmetric_tool(ref_down):
    # reference: Insperger et al. (2003): symmetric tool -> identical up/down stability charts
    up = lobes(insperger_benchmark(0.05, "up"), SPEEDS, 0.01, order=20, n_scan=40)
    np.testing.assert_allclose(up.data["critical_depth_m"].values, ref_down.data["critical_depth_m"].values,
                               rtol=1e-6, equal_nan=True)


def test_period_doubling_lobes_where_flip_resonance_predicts():
    # reference: Insperger, Mann, Stepan, Bayly (2003): at low immersion flip (period
    # doubling) lobes appear where the tooth frequency is about 2 f_n / (2k + 1)
    model = insperger_benchmark(0.05, "down")
    k = 1
    n_flip = 60 * 2 * 922.0 / ((2 * k + 1) * 2)          # 18,440 rpm
    res = lobes(model, np.linspace(n_flip - 1500, n_flip + 1500, 13), 0.01, n_scan=20)
    typ = res.data["boundary_type"].values[:, 0]
    assert (typ == 2).sum() >= 3
    # and the classification is right: critical multipliers real and near -1
    mu = res.data["multiplier"].values[typ == 2, 0]
    np.testing.assert_allclose(mu.real, -1.0, atol=1e-4)


def test_hopf_chatter_frequency_families(ref_down):
    # reference: eq 9.20 -- Hopf frequencies are +-arg(mu)/(2 pi T) + k/T; the reported
    # principal frequency lies in the family and near the natural frequency
    d = ref_down.data
    typ = d["boundary_type"].values[:, 0]
    i = int(np.nonzero(typ == 1)[0][0])
    T = d["period_s"].values[i]
    fc = d["chatter_frequency_hz"].values[i, 0]
    base = abs(np.angle(d["multiplier"].values[i, 0])) / (2 * np.pi * T)
    frac = np.array([(fc - base) * T, (fc + base) * T])
    assert np.min(np.abs(frac - np.round(frac))) < 1e-9
    assert abs(fc - 922.0) < 0.5 / T
    fam = ref_down.chatter_frequencies(range(-1, 2))
    assert fam.shape == (SPEEDS.size, d.sizes["boundary"], 3)


def test_stability_map_consistent_with_lobes(ref_down):
    # reference: the grid spectral radius must be < 1 below and > 1 above each boundary
    model = insperger_benchmark(0.05, "down")
    depths = np.linspace(0.2e-3, 9.8e-3, 25)
    smap = stability_map(model, SPEEDS, depths, order=20)
    stable_grid = smap.data["spectral_radius"].values < 1
    stable_lobes = ref_down.stable_mask(depths)
    assert (stable_grid == stable_lobes).mean() > 0.99


def test_multipliers_at_a_point_cross_unit_circle(ref_down):
    model = insperger_benchmark(0.05, "down")
    w = ref_down.data["min_depth_m"].values[0]
    assert abs(multipliers(model, SPEEDS[0], 0.98 * w, order=20)[0]) < 1
    assert abs(multipliers(model, SPEEDS[0], 1.02 * w, order=20)[0]) > 1


def test_result_summary_save_load_plot(tmp_path, ref_down):
    s = ref_down.summary()
    json.dumps(s)
    assert s["min_critical_depth_m"] == pytest.approx(np.nanmin(ref_down.data["min_depth_m"].values))
    p = ref_down.save(tmp_path / "lobes.nc")
    back = Result.load(p)
    np.testing.assert_allclose(back.data["multiplier"].values, ref_down.data["multiplier"].values)
    assert type(back).__name__ == "LobesResult"
    ax = back.plot()
    assert ax.get_xlabel() == "spindle speed (rpm)"


def test_bad_arguments():
    model = insperger_benchmark()
    with pytest.raises(ParameterError, match="did you mean 'sd1'"):
        lobes(model, [1e4], 0.01, method="sd_1")
    with pytest.raises(ParameterError, match="depth_max_m"):
        lobes(model, [1e4], -1.0)
    with pytest.raises(ConfigError, match="did you mean 'depth_max_m'"):
        sweep_metrics({"model": {}, "speed_rpm_min": 1, "speed_rpm_max": 2, "depth_maxm": 1})
    with pytest.raises(ConfigError, match="missing"):
        sweep_metrics({"model": {}})


def test_exact_method_equals_spectral_for_turning():
    # reference: D-subdivision (exact) vs spectral collocation on the same autonomous model
    from rotorlab.stability.benchmark_models import orthogonal_turning_model
    from rotorlab.stability.system import ModalStructure

    model = orthogonal_turning_model(ModalStructure.single(50.0, 2e7, 2000.0), 1e9)
    sp = np.linspace(500.0, 2400.0, 12)
    ex = lobes(model, sp, 0.01, method="exact")
    spc = lobes(model, sp, 0.01)
    np.testing.assert_allclose(ex.data["min_depth_m"].values, spc.data["min_depth_m"].values, rtol=1e-4)
    np.testing.assert_allclose(ex.data["chatter_frequency_hz"].values[:, 0],
                               spc.data["chatter_frequency_hz"].values[:, 0], rtol=1e-3)


def test_depth_offset_constant_shifts_the_boundary():
    # reference: a constant offset delta makes the width w + delta, so w_crit = w0 - delta
    from dataclasses import replace

    model = insperger_benchmark(0.05, "down")
    sp = np.array([9000.0, 18500.0])
    w0 = lobes(model, sp, 0.01, order=12).data["min_depth_m"].values
    shifted = replace(model, depth_offset_fn=lambda t, n: np.full(np.size(t), 2e-4))
    w1 = lobes(shifted, sp, 0.01, order=12).data["min_depth_m"].values
    np.testing.assert_allclose(w1, w0 - 2e-4, rtol=1e-5)


def test_periodic_depth_offset_fast_path_matches_semidiscretization():
    # reference: generic first-order SD (m = 200) on the same periodic-width system (ovality-like)
    from dataclasses import replace

    model = replace(insperger_benchmark(1.0, "down"),
                    depth_offset_fn=lambda t, n: 2e-5 * (1 + np.cos(2 * np.pi * n / 60 * 2 * np.asarray(t))))
    sp = np.array([12000.0])
    fast = lobes(model, sp, 1e-3, order=16).data["min_depth_m"].values
    slow = lobes(model, sp, 1e-3, method="sd1", order=200, n_scan=6).data["min_depth_m"].values
    np.testing.assert_allclose(fast, slow, rtol=5e-3)


def test_variable_pitch_generic_methods_agree_and_uniform_limit():
    # regression: breakpoints of cutters with more than 2 teeth raised a broadcasting error.
    # references: (1) a variable-pitch cutter given equal pitches is the uniform cutter;
    # (2) two discretisations (SD1 and SD0, m = 120 per revolution) agree for unequal pitch
    from rotorlab.stability.benchmark_models import milling_model
    from rotorlab.stability.system import ModalStructure

    s = ModalStructure([922.0, 922.0], [0.011, 0.011], np.eye(2) / np.sqrt(0.03993))
    uni = milling_model(s, 6e8, 2e8, 0.5, 3, "down")
    same = milling_model(s, 6e8, 2e8, 0.5, 3, "down", pitch_deg=[120.0, 120.0, 120.0])
    assert same.system(9000.0, 1e-4).delays.size == 1
    np.testing.assert_allclose(
        lobes(same, [9000.0], 2e-3, order=12).data["min_depth_m"].values,
        lobes(uni, [9000.0], 2e-3, order=12).data["min_depth_m"].values)
    var = milling_model(s, 6e8, 2e8, 0.5, 3, "down", pitch_deg=[110.0, 120.0, 130.0])
    sysv = var.system(9000.0, 1e-4)
    assert sysv.delays.size == 3 and sysv.period == pytest.approx(60 / 9000.0)
    w1 = lobes(var, [9000.0], 2e-3, method="sd1", order=120, n_scan=6,
               error_control=False).data["min_depth_m"].values
    w0 = lobes(var, [9000.0], 2e-3, method="sd0", order=120, n_scan=6,
               error_control=False).data["min_depth_m"].values
    np.testing.assert_allclose(w1, w0, rtol=1e-2)
    # with error control the first-order SD0 cannot meet 0.5 % at m = 240: its boundary is
    # flagged and moved below the (more accurate) SD1 value, the safe side
    c0 = lobes(var, [9000.0], 2e-3, method="sd0", order=120, n_scan=6).data
    c1 = lobes(var, [9000.0], 2e-3, method="sd1", order=120, n_scan=6).data
    assert c0["within_tolerance"].values[0, 0] == 0 and c1["within_tolerance"].values[0, 0] == 1
    assert c0["min_depth_m"].values[0] < c1["min_depth_m"].values[0]


def test_pd_controlled_turning_matches_closed_form():
    # reference: collocated PD on one mode = a mode with k + kp psi^2 and c + kd psi^2, whose
    # Tlusty-Tobias minimum is 2 k' zeta' (1 + zeta') / Kf (closed form)
    from rotorlab.stability.benchmark_models import orthogonal_turning_model
    from rotorlab.stability.system import ModalStructure, pd_controller

    m, k, c, Kf = 50.0, 2e7, 2000.0, 1e9
    psi = 1 / np.sqrt(m)
    s = ModalStructure([np.sqrt(k / m) / (2 * np.pi)], [c / (2 * np.sqrt(k * m))], [[psi]],
                       actuator_shapes=[[psi]], sensor_shapes=[[psi]])
    kp, kd = 5e6, 4000.0
    model = replace_controller(orthogonal_turning_model(s, Kf), pd_controller(kp, kd))
    k2, c2 = k + kp, c + kd
    z2 = c2 / (2 * np.sqrt(k2 * m))
    b_min = 2 * k2 * z2 * (1 + z2) / Kf
    sp = np.linspace(600.0, 3000.0, 40)
    res = lobes(model, sp, 20 * b_min)
    assert np.nanmin(res.data["min_depth_m"].values) == pytest.approx(b_min, rel=5e-3)
    exact = lobes(model, sp, 20 * b_min, method="exact").data["min_depth_m"].values
    np.testing.assert_allclose(res.data["min_depth_m"].values, exact, rtol=5e-3)


def replace_controller(model, controller):
    from dataclasses import replace

    return replace(model, controller=controller)


def test_sweep_metrics_matches_direct_lobes():
    # reference: the same lobes computed directly from the machining model
    machining = pytest.importorskip("rotorlab.machining")
    cfg = {"model": {"process": "milling"}, "speed_rpm_min": 2000.0, "speed_rpm_max": 4000.0,
           "depth_max_m": 0.01, "n_speeds": 12}
    out = sweep_metrics(cfg)
    direct = lobes(machining.model_from_config(cfg["model"]), np.linspace(2000.0, 4000.0, 12), 0.01).summary()
    assert out["min_critical_depth_m"] == pytest.approx(direct["min_critical_depth_m"], rel=1e-9)
    assert set(out) == {"min_critical_depth_m", "speed_at_min_rpm", "max_critical_depth_m",
                        "speed_at_max_rpm", "n_speeds", "method"}



def test_pointwise_routing_of_large_pieces_matches_batched():
    # reference: the batched collocation path; speeds routed point-wise (LU + ARPACK/dense)
    # must give the same boundaries
    import rotorlab.stability.lobes as L
    from rotorlab.stability.benchmark_models import orthogonal_turning_model
    from rotorlab.stability.system import ModalStructure

    model = orthogonal_turning_model(ModalStructure.single(50.0, 2e7, 2000.0), 1e9)
    sp = np.array([500.0, 900.0, 2000.0])
    a = L._CollocationEvaluator(model, sp, None)
    b = L._CollocationEvaluator(model, sp, None, max_nX=40)
    assert b.point_speeds.sum() >= 2 and not a.point_speeds.any()
    fa, _ = L._find_boundaries(a, sp.size, 0.01, 8, 1e-7)
    fb, _ = L._find_boundaries(b, sp.size, 0.01, 8, 1e-7)
    np.testing.assert_allclose([v[0][0] for v in fb], [v[0][0] for v in fa], rtol=1e-6)
