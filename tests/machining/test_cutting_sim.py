"""The shared cutting time simulator (rotorlab.machining.cutting_sim) against independent references.

References: the matrix exponential (free response), the DC gain ``-Cd A^-1 Bf`` (static
deflection), the exact Tlusty-Tobias / D-subdivision critical depth and the engine's lobes
(rotorlab.stability), a plain-Python loop of the same model, ActuatorSpec.force and
rotorlab.control.fractional.gl_derivative.
"""

import numpy as np
import pytest
from scipy.linalg import expm

from rotorlab.control.actuator import actuator_preset
from rotorlab.core.errors import ParameterError
from rotorlab.machining.cutting_sim import (
    ActuatorLoop,
    CuttingPlant,
    FractionalTerm,
    ProcessGeometry,
    SampledController,
    reference_simulate,
    simulate_cutting,
)
from rotorlab.stability import ModalStructure
from rotorlab.stability.tlusty import exact_critical_depth

KF = 1e9  # N/m^2


def single_mode(m=20.0, fn=150.0, zeta=0.02):
    k = m * (2 * np.pi * fn) ** 2
    return ModalStructure.single(m, k, 2 * zeta * np.sqrt(k * m))


def two_mode_plant():
    # two modes seen in two directions, plus an actuator and a sensor on mode 1
    s = ModalStructure([120.0, 310.0], [0.03, 0.02], [[0.2, 0.05], [0.1, 0.3]],
                       actuator_shapes=[[0.15, -0.1]], sensor_shapes=[[0.15, -0.1]])
    return s, CuttingPlant.from_structure(s, velocity_sensors=True)


def test_free_response_matches_matrix_exponential():
    # depth 0, no feed: d(t) = Cd expm(A t) x0 (exact ZOH stepping, reference: scipy expm)
    s, plant = two_mode_plant()
    geom = ProcessGeometry([[1.0, 0.0]], [[KF, 0.0]])
    x0 = np.array([1e-5, -2e-5, 3e-3, 0.0])
    r = simulate_cutting(plant, geom, 600.0, 0.0, 0.0, n_revs=3, steps_per_rev=200, x0=x0, record_every=7)
    t = r.data["time_s"].values
    ref = np.array([plant.Cd[0] @ expm(plant.A[0] * tk) @ x0 for tk in t])
    err = np.abs(r.data["d_m"].values - ref).max()
    assert err < 1e-10 * np.abs(ref).max()


def test_static_deflection_equals_dc_gain():
    # constant feed force b * force_dir * feed: d_ss = -Cd A^-1 Bf F (DC gain); chip = feed
    s, plant = two_mode_plant()
    c = np.array([0.8, 0.6])
    fdir = np.array([3e8, -1e8])
    b, feed = 2e-4, 5e-5
    geom = ProcessGeometry([c], [fdir])
    r = simulate_cutting(plant, geom, 300.0, b, feed, n_revs=60, steps_per_rev=300)
    d_ref = -plant.Cd[0] @ np.linalg.solve(plant.A[0], plant.Bf[0] @ (b * fdir * feed))
    d_end = r.data["d_m"].values[-1]
    np.testing.assert_allclose(d_end, d_ref, rtol=1e-6)
    assert r.data["h_m"].values[-1] == pytest.approx(feed, rel=1e-6)
    # the surface error of the steady cut is the chip-direction deflection
    assert r.summary()["surface_error_mean_m"] == pytest.approx(float(c @ d_ref), rel=1e-5)


@pytest.mark.parametrize("speed", [600.0, 1234.0])
def test_regeneration_decays_below_and_grows_above_exact_critical_depth(speed):
    # reference: exact Tlusty-Tobias critical depth (D-subdivision, rotorlab.stability.tlusty)
    st = single_mode()
    bc = float(exact_critical_depth(KF, [speed], st)[0])
    plant = CuttingPlant.from_structure(st)
    geom = ProcessGeometry([[1.0]], [[KF]])
    g = []
    for f in (0.98, 1.02):
        r = simulate_cutting(plant, geom, speed, f * bc, 0.0, n_revs=200, steps_per_rev=300, x0=[1e-6, 0.0])
        g.append(r.chatter()["growth_per_rev"])
    assert g[0] < 1.0 < g[1]


def _closed_loop_case():
    s, plant = two_mode_plant()
    geom = ProcessGeometry([[1.0, 0.0]], [[KF, 0.0]])
    ctrl = SampledController.static([[-2e4, -30.0]], 60.0 / 600.0 / 200)
    return s, plant, geom, ctrl


def test_compiled_kernel_equals_plain_python_loop():
    s, plant, _, ctrl = _closed_loop_case()
    geom = ProcessGeometry([[1.0, 0.0]], [[KF, 0.0]], contact="fly_over")
    act = ActuatorLoop(actuator_preset("table_8_1", resistance=2.0, inductance=0.02), mode="voltage",
                       voltage_limit=0.01, current_limit=2.0)
    kw = dict(n_revs=6, steps_per_rev=200, controller=ctrl, actuator=act, noise_std=[1e-7, 1e-4], seed=3,
              x0=[2e-4, 0, 0, 0])
    r = simulate_cutting(plant, geom, 600.0, 2e-3, 1e-5, record_every=1, **kw)
    ref = reference_simulate(plant, geom, 600.0, 2e-3, 1e-5, **kw)
    for name in ("d_m", "h_m", "surface_error_m", "current_a", "voltage_v", "f_act_n", "u_cmd_n", "f_cut_n", "gap_m"):
        a, b = r.data[name].values, ref[name].reshape(r.data[name].shape)
        assert np.abs(a - b).max() <= 1e-12 * max(np.abs(b).max(), 1e-300) + 1e-300, name
    # the run exercised the fly-over and the voltage saturation
    assert 0.0 < r.summary()["in_cut_fraction"] < 1.0
    assert r.summary()["saturation_fraction"] > 0.0


def _stacked_plant(scales):
    ps = []
    for c in scales:
        s = ModalStructure([120.0 * c, 310.0 / c], [0.03, 0.02], [[0.2, 0.05 * c], [0.1, 0.3]],
                           actuator_shapes=[[0.15 * c, -0.1]], sensor_shapes=[[0.15, -0.1 * c]])
        ps.append(CuttingPlant.from_structure(s, velocity_sensors=True))
    return CuttingPlant.stack(ps, np.linspace(0.0, 1.0, len(scales)))


@pytest.mark.parametrize("mode", ["ideal", "current"])
def test_compiled_kernel_equals_plain_python_loop_all_features(mode):
    # scheduled plant, periodic geometry (interpolated 7-entry tables with a bore error),
    # a dynamic controller with a fractional term, exact actuator inverse, negative stiffness in the plant
    plant = _stacked_plant([1.0, 1.2, 0.9])
    th = 2 * np.pi * np.arange(7) / 7
    geom = ProcessGeometry(np.stack([np.cos(th), np.sin(th)], 1), np.stack([KF * np.cos(th), 0.3 * KF * np.ones(7)], 1),
                           width_scale=1 + 0.1 * np.sin(th), width_offset=2e-5 * np.cos(2 * th),
                           feed_dir=0.9 + 0.05 * np.cos(th), contact="linear")
    Ts = 2 * 60.0 / 600.0 / 200
    fr = FractionalTerm(-50.0, 0.5, 25, 1, 0)
    ctrl = SampledController.stack([
        SampledController([[0.9, 0.05], [0.0, 0.7]], [[1e3, 0.0], [0.0, 1.0]], [[-10.0, -5.0]], [[-3e4, -20.0]],
                          Ts, fractional=fr),
        SampledController([[0.8, 0.1], [-0.1, 0.6]], [[2e3, 0.0], [0.0, 0.5]], [[-5.0, -8.0]], [[-1e4, -40.0]],
                          Ts, fractional=fr)], [0.3, 0.9])  # LPV controller on its own grid
    spec = actuator_preset("table_7_1")
    act = ActuatorLoop(spec, mode=mode, inverse="gap", force_limit=10.0, current_limit=0.5,
                       plant_has_negative_stiffness=True)
    kw = dict(n_revs=5, steps_per_rev=200, controller=ctrl, actuator=act, noise_std=[1e-7, 1e-4], seed=5,
              x0=[1e-4, -5e-5, 0, 0], schedule_fn=lambda t: 0.1 + 1.5 * t, schedule_every=3,
              depth_scale=[1.0, 0.7, 0.2])
    r = simulate_cutting(plant, geom, 600.0, 1e-3, 5e-5, record_every=1, **kw)
    ref = reference_simulate(plant, geom, 600.0, 1e-3, 5e-5, **kw)
    for name in ("d_m", "h_m", "surface_error_m", "current_a", "f_act_n", "u_cmd_n", "f_cut_n", "gap_m"):
        a, b = r.data[name].values, ref[name].reshape(r.data[name].shape)
        assert np.abs(a - b).max() <= 1e-12 * max(np.abs(b).max(), 1e-300) + 1e-300, name
    assert r.summary()["saturation_fraction"] > 0.0


def test_scheduled_controller_at_a_vertex_equals_the_vertex_controller():
    # LPV controller: with s(t) held at a grid value the run equals the LTI vertex controller; at the
    # mid-point it equals the controller with the averaged matrices (linear interpolation)
    s, plant, geom, _ = _closed_loop_case()
    Ts = 60.0 / 600.0 / 200
    v = [SampledController([[0.9]], [[1e3, 0.0]], [[-10.0]], [[-3e4, -20.0]], Ts),
         SampledController([[0.5]], [[3e3, 1.0]], [[-2.0]], [[-1e4, -60.0]], Ts)]
    lpv = SampledController.stack(v, [0.0, 1.0])
    kw = dict(n_revs=3, steps_per_rev=200, record_every=1, x0=[1e-5, 0, 0, 0])
    for s_val, lti in ((1.0, v[1]), (0.5, SampledController(*(0.5 * (getattr(v[0], k) + getattr(v[1], k))
                                                                for k in ("Ad", "Bd", "Cd", "Dd")), Ts))):
        a = simulate_cutting(plant, geom, 600.0, 1e-3, 1e-4, controller=lpv, schedule_fn=lambda t, s=s_val: 0 * t + s,
                             **kw)
        b = simulate_cutting(plant, geom, 600.0, 1e-3, 1e-4, controller=lti, **kw)
        np.testing.assert_allclose(a.data["u_cmd_n"].values, b.data["u_cmd_n"].values, rtol=1e-12,
                                   atol=1e-12 * np.abs(b.data["u_cmd_n"].values).max())


def test_bad_input_messages():
    s, plant, geom, ctrl = _closed_loop_case()
    cases = [
        dict(speed_rpm=0.0), dict(speed_rpm=-600.0), dict(depth_m=-1e-3),
        dict(steps_per_rev=4), dict(steps_per_rev=20),  # 20 steps/rev: mode 310 Hz unresolved
        dict(controller=SampledController.static([[1.0]], 1e-4)),  # wrong controller size
        dict(controller=SampledController.static([[-1.0, 0.0]], 1.23e-4)),  # Ts not a multiple of dt
        dict(x0=[0.0, 0.0]), dict(noise_std=-1.0), dict(n_revs=0), dict(duration_s=1.0),
        dict(record_every=0), dict(schedule_fn=lambda t: t), dict(divergence_limit=0.0),
    ]
    for kw in cases:
        args = dict(speed_rpm=600.0, depth_m=1e-3, steps_per_rev=200, controller=ctrl)
        args.update(kw)
        with pytest.raises(ParameterError, match="must be .*Got .*Fix:"):
            args.setdefault("n_revs", 2)
            simulate_cutting(plant, geom, args.pop("speed_rpm"), args.pop("depth_m"), 1e-4, **args)
    for bad in (lambda: SampledController.static([[1.0]], 0.0), lambda: SampledController.static([[1.0]], -1e-4),
                lambda: ActuatorLoop(actuator_preset("table_7_1"), mode="magic"),
                lambda: ActuatorLoop(actuator_preset("table_7_1"), mode="voltage"),  # no R, L
                lambda: FractionalTerm(1.0, 2.5, 10), lambda: FractionalTerm(1.0, 0.5, 0),
                lambda: ProcessGeometry([[1.0]], [[KF]], contact="flyover"),
                lambda: CuttingPlant(np.zeros((2, 2)), np.zeros((2, 1)), None, np.zeros((1, 2)), s_grid=[0.0, 0.0])):
        with pytest.raises(ParameterError, match="must be .*Got .*Fix:"):
            bad()
    with pytest.raises(ParameterError, match="Fix:"):
        CuttingPlant(np.zeros((2, 3)), np.zeros((2, 1)), None, np.zeros((1, 2)))
    with pytest.raises(ParameterError, match="Fix:"):
        ProcessGeometry([[1.0]], [[1.0, 2.0], [3.0, 4.0]])
    with pytest.raises(ParameterError, match="Fix:"):
        simulate_cutting(plant, ProcessGeometry([[1.0]], [[KF]]), 600.0, 1e-3, 1e-4, n_revs=2, steps_per_rev=200)


# ---- closed loop, controller, actuator -------------------------------------------------------
@pytest.mark.parametrize("speed", [600.0, 1100.0])
def test_sampled_pd_decays_below_and_grows_above_engine_closed_loop_depth(speed):
    # reference: closed-loop lobes of the delay system with the continuous PD (rotorlab.stability,
    # exact D-subdivision); the PD raises the depth by about 50 % here. Sampled at Ts = dt.
    from rotorlab.stability import RegenerativeModel, pd_controller
    from rotorlab.stability.lobes import lobes

    s = ModalStructure([120.0, 310.0], [0.03, 0.02], [[0.2, 0.05]], actuator_shapes=[[0.15, -0.1]],
                       sensor_shapes=[[0.15, -0.1]])
    kp, kd = 1e5, 1500.0
    model = RegenerativeModel(s, lambda t, n: np.full((np.size(t), 1, 1, 1), KF), lambda n: np.array([60.0 / n]),
                              None, controller=pd_controller(kp, kd))
    bc = float(lobes(model, [speed], 0.05, method="exact").data["min_depth_m"].values[0])
    plant = CuttingPlant.from_structure(s, velocity_sensors=True)
    N = 400
    ctrl = SampledController.static([[-kp, -kd]], 60.0 / speed / N)
    g = []
    for f in (0.97, 1.03):
        r = simulate_cutting(plant, ProcessGeometry([[1.0]], [[KF]]), speed, f * bc, 0.0, n_revs=200,
                             steps_per_rev=N, controller=ctrl, x0=[1e-5, 0, 0, 0])
        g.append(r.chatter()["growth_per_rev"])
    assert g[0] < 1.0 < g[1]


def _actuated(mode, inverse="centre", **kw):
    s, plant = two_mode_plant()
    spec = actuator_preset("table_7_1", resistance=1.5, inductance=0.01)
    act = ActuatorLoop(spec, mode=mode, inverse=inverse, **kw)
    ctrl = SampledController.static([[-5e4, -40.0]], 60.0 / 600.0 / 200)
    geom = ProcessGeometry([[1.0, 0.0]], [[KF, 0.0]])
    r = simulate_cutting(plant, geom, 600.0, 1e-3, 5e-5, n_revs=4, steps_per_rev=200, controller=ctrl,
                         actuator=act, record_every=1, x0=[2e-4, 1e-4, 0, 0])
    return spec, r


@pytest.mark.parametrize("mode", ["current", "voltage"])
def test_actuator_force_in_loop_is_the_force_law(mode):
    # reference: ActuatorSpec.force (eq 7.1) at the recorded current and gap displacement
    spec, r = _actuated(mode, voltage_limit=20.0)
    i = r.data["current_a"].values[:, 0]
    g = r.data["gap_m"].values[:, 0]
    assert np.abs(g).max() > 1e-6 and np.abs(i).max() > 1e-3
    np.testing.assert_allclose(r.data["f_act_n"].values[:, 0], spec.force(i, g), rtol=1e-12, atol=1e-12)


def test_exact_inverse_delivers_the_commanded_force():
    # inverse="gap": the current solves F(i, g) = command, so the applied force equals the command
    # (below the current limit); reference: the command itself
    spec, r = _actuated("current", inverse="gap")
    u = r.data["u_cmd_n"].values[:, 0]
    assert np.abs(r.data["current_a"].values).max() < spec.i_max
    np.testing.assert_allclose(r.data["f_act_n"].values[:, 0], u, rtol=1e-9, atol=1e-9 * np.abs(u).max())


def test_coil_current_follows_first_order_lag():
    # voltage mode, no saturation: L i' = Ka (i_ref - i) - R i; a constant command gives
    # i(t) = i_inf (1 - exp(-t (R + Ka) / L)), i_inf = Ka i_ref / (R + Ka) (analytic step response).
    # Plant: one constant state read by the sensor, so the static controller commands 10 N.
    plant = CuttingPlant([[0.0]], [[0.0]], [[0.0]], [[0.0]], [[1.0]], [[0.0]])
    spec = actuator_preset("table_7_1", resistance=1.5, inductance=0.01)
    ka = 20.0
    act = ActuatorLoop(spec, mode="voltage", amplifier_gain=ka)
    ctrl = SampledController.static([[10.0]], 60.0 / 600.0 / 200)
    r = simulate_cutting(plant, ProcessGeometry([[1.0]], [[0.0]]), 600.0, 0.0, 0.0, n_revs=1, steps_per_rev=200,
                         controller=ctrl, actuator=act, record_every=1, x0=[1.0])
    t = r.data["time_s"].values
    i_ref = 10.0 / spec.current_gain
    ref = ka * i_ref / (1.5 + ka) * (1 - np.exp(-t * (1.5 + ka) / 0.01))
    np.testing.assert_allclose(r.data["current_a"].values[:, 0], ref, rtol=1e-10, atol=1e-14)
    np.testing.assert_allclose(r.data["voltage_v"].values[:, 0], ka * (i_ref - ref), rtol=1e-10)
    # with a voltage limit the current rises at most at v_lim / L initially
    r2 = simulate_cutting(plant, ProcessGeometry([[1.0]], [[0.0]]), 600.0, 0.0, 0.0, n_revs=1, steps_per_rev=200,
                          controller=ctrl, actuator=ActuatorLoop(spec, mode="voltage", amplifier_gain=ka,
                                                                 voltage_limit=0.1), record_every=1, x0=[1.0])
    assert np.abs(r2.data["voltage_v"].values).max() <= 0.1 + 1e-15
    assert r2.summary()["saturation_fraction"] > 0.5


def test_grunwald_letnikov_term_equals_gl_derivative():
    # reference: rotorlab.control.fractional.gl_derivative on the sampled sensor signal
    from rotorlab.control.fractional import gl_derivative

    s, plant = two_mode_plant()
    plant = CuttingPlant(plant.A[0], plant.Bf[0], np.zeros((4, 1)), plant.Cd[0], plant.Cy[0])
    Ts = 4 * 60.0 / 600.0 / 200
    fr = FractionalTerm(gain=1.0, lam=0.6, memory=37, input_index=0, output_index=0)
    ctrl = SampledController.static([[0.0, 0.0]], Ts, fractional=fr)
    r = simulate_cutting(plant, ProcessGeometry([[1.0, 0.0]], [[KF, 0.0]]), 600.0, 0.0, 0.0, n_revs=2,
                         steps_per_rev=200, controller=ctrl, record_every=1, x0=[1e-5, -2e-5, 0.0, 0.0])
    y = r.data["y"].values[::4, 0]
    u = r.data["u_cmd_n"].values[::4, 0]
    ref = gl_derivative(y, Ts, 0.6, memory=37)
    np.testing.assert_allclose(u, ref, rtol=1e-10, atol=1e-12 * np.abs(ref).max())


def test_seed_reproducibility():
    s, plant, geom, ctrl = _closed_loop_case()
    kw = dict(n_revs=3, steps_per_rev=200, controller=ctrl, noise_std=[1e-6, 1e-3], record_every=1)
    a = simulate_cutting(plant, geom, 600.0, 1e-3, 1e-4, seed=11, **kw)
    b = simulate_cutting(plant, geom, 600.0, 1e-3, 1e-4, seed=11, **kw)
    c = simulate_cutting(plant, geom, 600.0, 1e-3, 1e-4, seed=12, **kw)
    assert np.array_equal(a.data["y"].values, b.data["y"].values)
    assert np.array_equal(a.data["d_m"].values, b.data["d_m"].values)
    assert not np.allclose(a.data["y"].values, c.data["y"].values)
    # the noise is white with the requested standard deviation: measured minus the true output
    # Cy x of the same run (state history from the plain-Python loop, same seed)
    ref = reference_simulate(plant, geom, 600.0, 1e-3, 1e-4, seed=11,
                             **{k: v for k, v in kw.items() if k != "record_every"})
    noise = a.data["y"].values - ref["x"][:-1] @ plant.Cy[0].T
    np.testing.assert_allclose(noise.std(axis=0), [1e-6, 1e-3], rtol=0.1)
    assert abs(np.corrcoef(noise[1:, 1], noise[:-1, 1])[0, 1]) < 0.15


# ---- divergence, fly-over, periodic geometry, schedule ---------------------------------------
def test_divergence_is_flagged_and_fly_over_stays_bounded():
    import json

    st = single_mode()
    bc = float(exact_critical_depth(KF, [600.0], st)[0])
    plant = CuttingPlant.from_structure(st)
    lin = simulate_cutting(plant, ProcessGeometry([[1.0]], [[KF]]), 600.0, 2.0 * bc, 1e-4, n_revs=300,
                           steps_per_rev=300, divergence_limit=1e-3)
    sm = lin.summary()
    json.dumps(sm)
    assert lin.diverged and sm["stop_reason"] == "diverged" and sm["chatter"]
    assert 0.0 < sm["diverged_time_s"] < 30.0
    fly = simulate_cutting(plant, ProcessGeometry([[1.0]], [[KF]], contact="fly_over"), 600.0, 2.0 * bc, 1e-4,
                           n_revs=300, steps_per_rev=300, divergence_limit=1e-3)
    sf = fly.summary()
    assert not fly.diverged and sf["chatter"]
    assert sf["in_cut_fraction"] < 0.95
    assert np.all(fly.data["h_m"].values >= 0.0)
    # the tool leaves the cut: the amplitude saturates at the order of the feed
    assert sf["vibration_amplitude_m"] < 20 * 1e-4


def test_periodic_width_forced_response_matches_frequency_response():
    # bore error b(theta) = depth + e0 cos(2 theta): in the periodic steady state p(t - T) = p(t),
    # so h = feed and F = Kf feed b(theta): p = G(0) Kf feed depth + Re(G(2 i Omega) Kf feed e0 e^{2 i Omega t})
    st = single_mode(zeta=0.08)
    plant = CuttingPlant.from_structure(st)
    N, depth, e0, feed = 400, 5e-4, 1e-4, 1e-4
    th = 2 * np.pi * np.arange(N) / N
    geom = ProcessGeometry(np.ones((N, 1)), np.full((N, 1), KF), width_offset=e0 * np.cos(2 * th))
    r = simulate_cutting(plant, geom, 600.0, depth, feed, n_revs=60, steps_per_rev=N, record_every=1)
    om = 2 * np.pi * 10.0
    G = st.structure().frf([0.0, 2 * om / (2 * np.pi)])[:, 0, 0]
    t = r.data["time_s"].values[-N:]
    ref = (G[0] * KF * feed * depth + G[1] * KF * feed * e0 * np.exp(2j * om * t)).real
    p = r.data["p_m"].values[-N:]
    assert np.abs(p - ref).max() < 1e-3 * np.abs(ref).max()
    assert np.allclose(r.data["h_m"].values[-N:], feed, rtol=1e-3)


@pytest.mark.parametrize("frame", ["thesis", "rotating"])
def test_rotating_bar_decays_below_and_grows_above_engine_lobes(frame):
    # time-periodic geometry (force and chip directions rotate with the bar, eq 8.15-8.18, 8.37);
    # reference: the engine's Floquet boundary (spectral collocation) of the same boring model
    from threadpoolctl import threadpool_limits

    from rotorlab.machining.boring import boring_model
    from rotorlab.machining.spec import BoringSpec
    from rotorlab.stability.lobes import lobes

    model = boring_model(BoringSpec(rotating=True, rb_frame=frame))
    with threadpool_limits(1):
        bc = float(lobes(model, [600.0], 0.01, method="spectral").data["min_depth_m"].values[0])
    N = 400
    geom = ProcessGeometry.from_model(model, 600.0, n_theta=N)
    plant = CuttingPlant.from_structure(model.structure)
    g = []
    for f in (0.97, 1.03):
        r = simulate_cutting(plant, geom, 600.0, f * bc, 0.0, n_revs=150, steps_per_rev=N, x0=[1e-5] * 3 + [0] * 3)
        g.append(r.chatter()["growth_per_rev"])
    assert g[0] < 1.0 < g[1]


def _scheduled_single_mode(s_grid):
    # tool-location-like schedule: modal stiffness k(s) = k0 (1 + s), mass 20 kg, 2 % damping
    m, k0 = 20.0, 20.0 * (2 * np.pi * 150.0) ** 2
    mats = []
    for s in s_grid:
        k = k0 * (1 + s)
        mats.append(ModalStructure.single(m, k, 2 * 0.05 * np.sqrt(k * m)).structure())
    return CuttingPlant(np.stack([q.A0 for q in mats]), np.stack([q.Bf for q in mats]), None,
                        np.stack([q.Cf for q in mats]), s_grid=np.asarray(s_grid, float)), m, k0


def test_schedule_interpolation_error_is_second_order():
    # reference: exact per-point discretisation at the mid-points of the grid
    from rotorlab.machining.cutting_sim.discretise import discretise, interpolate_tables

    geom = ProcessGeometry([[1.0]], [[KF]])
    errs = []
    for n in (6, 11):
        grid = np.linspace(0.0, 1.0, n)
        plant = _scheduled_single_mode(grid)[0]
        dt = 1e-4
        tb = geom.on_steps(100)
        mats = discretise(plant, tb, 1e-3, dt, True)
        mid = 0.5 * (grid[:-1] + grid[1:])
        exact = discretise(_scheduled_single_mode(mid)[0], tb, 1e-3, dt, True)
        e = 0.0
        for i, s in enumerate(mid):
            it = interpolate_tables(mats, plant, s)
            e = max(e, np.abs(it["Phi"][0] - exact["Phi"][i, 0]).max() / np.abs(exact["Phi"][i, 0]).max(),
                    np.abs(it["q0"][0] - exact["q0"][i, 0]).max() / np.abs(exact["q0"][i, 0]).max())
        errs.append(e)
    assert errs[1] < 1e-3
    assert 0.15 < errs[1] / errs[0] < 0.35  # halving the spacing: error / 4


@pytest.mark.parametrize("with_depth_scale", [False, True])
def test_scheduled_static_deflection_follows_the_location(with_depth_scale):
    # tool moving along the "shaft": s(t) from 0 to 1 over the run; the per-revolution deflection
    # tracks the static value Kf b(s) feed / k(s) (reference: DC gain at s(t); the static chip is the
    # feed); with depth_scale the width falls linearly to 0 at s = 1 (no stock)
    grid = np.linspace(0.0, 1.0, 21)
    plant, m, k0 = _scheduled_single_mode(grid)
    b, feed, n_revs = 5e-4, 1e-4, 400
    T = 0.1
    scale = (1 - grid) if with_depth_scale else None
    r = simulate_cutting(plant, ProcessGeometry([[1.0]], [[KF]]), 600.0, b, feed, n_revs=n_revs, steps_per_rev=200,
                         schedule_fn=lambda t: t / (n_revs * T), schedule_every=1, depth_scale=scale)
    ps = r.data["rev_p_start"].values[50:]
    s_rev = np.arange(n_revs)[50:] / n_revs
    ref = KF * b * feed / (k0 * (1 + s_rev)) * ((1 - s_rev) if with_depth_scale else 1.0)
    assert np.abs(ps - ref).max() < 2e-3 * ref.max()
    if with_depth_scale:  # the recorded cutting force follows the width too
        f_end = r.data["f_cut_n"].values[-1, 0]
        assert f_end == pytest.approx(KF * b * feed * (1 - r.data["s"].values[-1]), rel=2e-3)
    assert r.data["rev_h_fluct_rms"].values[-1] < 1e-3 * feed


def test_chatter_verdict_and_frequency():
    # above the exact critical depth (fly-over): chatter near the Tlusty-Tobias chatter frequency;
    # below it the entry transient decays: no chatter (reference: critical_depth with its frequency)
    from rotorlab.stability.tlusty import critical_depth

    st = single_mode()
    bc, fc = (float(v[0]) for v in critical_depth([[KF]], [600.0], structure=st, return_frequency=True))
    plant = CuttingPlant.from_structure(st)
    geom = ProcessGeometry([[1.0]], [[KF]], contact="fly_over")
    above = simulate_cutting(plant, geom, 600.0, 1.1 * bc, 1e-4, n_revs=300, steps_per_rev=300).summary()
    below = simulate_cutting(plant, geom, 600.0, 0.9 * bc, 1e-4, n_revs=300, steps_per_rev=300).summary()
    assert above["chatter"] and above["tool_left_cut"] and not below["chatter"]
    assert above["chatter_frequency_hz"] == pytest.approx(fc, rel=0.03)


def test_result_save_load_and_plot(tmp_path):
    import matplotlib

    matplotlib.use("Agg")
    from rotorlab.core.result import Result

    s, plant, geom, ctrl = _closed_loop_case()
    act = ActuatorLoop(actuator_preset("table_8_1"), mode="current")
    r = simulate_cutting(plant, geom, 600.0, 1e-3, 1e-4, n_revs=5, steps_per_rev=200, controller=ctrl, actuator=act)
    path = r.save(tmp_path / "run.nc")
    back = Result.load(path)
    assert type(back).__name__ == "CuttingSimResult"
    np.testing.assert_array_equal(back.data["f_act_n"].values, r.data["f_act_n"].values)
    assert back.summary() == r.summary()
    assert r.plot() is not None


def test_long_run_keeps_bounded_records_and_per_revolution_statistics():
    # 3000 revolutions: the default decimation keeps at most ~200 000 records; every revolution
    # has its statistics; the progress callback sees the run to the end
    st = single_mode(zeta=0.05)
    seen = []
    r = simulate_cutting(CuttingPlant.from_structure(st), ProcessGeometry([[1.0]], [[KF]]), 600.0, 1e-4, 1e-4,
                         n_revs=3000, steps_per_rev=100, progress=seen.append)
    assert r.data.sizes["time_s"] <= 200_000 and r.data.sizes["rev"] == 3000
    assert seen[-1] == pytest.approx(1.0)
    # static deflection on every revolution after the entry transient (DC gain Kf b feed / k)
    k = (2 * np.pi * 150.0) ** 2 * 20.0
    np.testing.assert_allclose(r.data["rev_p_start"].values[100:], KF * 1e-4 * 1e-4 / k, rtol=1e-6)


@pytest.mark.slow
def test_fractional_pd_in_the_loop_matches_engine_oustaloup_depth():
    # second method: the engine's closed-loop depth with the Oustaloup realisation of PD^0.5
    # (rotorlab.stability.fractional_pd_controller, exact D-subdivision) vs the Grunwald-Letnikov
    # PD^0.5 sampled in the time loop (memory 0.1 s): decays 3 % below, grows 3 % above
    from rotorlab.stability import RegenerativeModel, fractional_pd_controller
    from rotorlab.stability.lobes import lobes

    s = ModalStructure([120.0, 310.0], [0.03, 0.02], [[0.2, 0.05]], actuator_shapes=[[0.15, -0.1]],
                       sensor_shapes=[[0.15, -0.1]])
    kp, kd, lam = 1e5, 2e4, 0.5
    model = RegenerativeModel(s, lambda t, n: np.full((np.size(t), 1, 1, 1), KF), lambda n: np.array([60.0 / n]),
                              None, controller=fractional_pd_controller(kp, kd, lam, band_hz=(0.1, 1e5), order=8))
    bc = float(lobes(model, [600.0], 0.05, method="exact").data["min_depth_m"].values[0])
    N = 1000
    ctrl = SampledController.static([[-kp]], 0.1 / N, fractional=FractionalTerm(-kd, lam, 1000))
    g = []
    for f in (0.97, 1.03):
        r = simulate_cutting(CuttingPlant.from_structure(s), ProcessGeometry([[1.0]], [[KF]]), 600.0, f * bc, 0.0,
                             n_revs=150, steps_per_rev=N, controller=ctrl, x0=[1e-5, 0, 0, 0])
        g.append(r.chatter()["growth_per_rev"])
    assert g[0] < 1.0 < g[1]


def test_chunked_run_equals_one_chunk(monkeypatch):
    # the driver runs long passes chunk by chunk; every carried state (structure, controller, GL
    # memory, surface ring, coil current, held sample, schedule) must make the pieces seamless
    import rotorlab.machining.cutting_sim.simulate as S

    plant = _stacked_plant([1.0, 1.2, 0.9])
    Ts = 3 * 60.0 / 600.0 / 200
    ctrl = SampledController([[0.9, 0.05], [0.0, 0.7]], [[1e3, 0.0], [0.0, 1.0]], [[-10.0, -5.0]], [[-3e4, -20.0]],
                             Ts, fractional=FractionalTerm(-50.0, 0.5, 60, 1, 0))
    act = ActuatorLoop(actuator_preset("table_7_1", resistance=1.5, inductance=0.01), mode="voltage",
                       voltage_limit=5.0)
    geom = ProcessGeometry([[1.0, 0.0]], [[KF, 0.0]], contact="fly_over")
    kw = dict(n_revs=7, steps_per_rev=200, controller=ctrl, actuator=act, noise_std=[1e-7, 1e-4], seed=2,
              x0=[1e-4, 0, 0, 0], schedule_fn=lambda t: t, schedule_every=7, record_every=3)
    one = simulate_cutting(plant, geom, 600.0, 1e-3, 5e-5, **kw)
    monkeypatch.setattr(S, "_CHUNK_STEPS", 400)  # two revolutions per chunk
    many = simulate_cutting(plant, geom, 600.0, 1e-3, 5e-5, **kw)
    for name in ("d_m", "u_cmd_n", "current_a", "voltage_v", "f_act_n", "surface_error_m", "rev_p_start",
                 "rev_f_act_max", "rev_h_fluct_rms"):
        np.testing.assert_array_equal(many.data[name].values, one.data[name].values, err_msg=name)
    assert many.summary() == one.summary()


def test_chatter_indicator_does_not_read_stationary_noise_as_growth():
    """Regression (chapter-7 report): a stationary noise-driven vibration fitted a growth of
    1.0024 per revolution and was flagged as chatter. The verdict now uses the growth factor
    minus three standard errors. References: a stationary series (true growth 1) and an
    exponentially growing one (true growth 1.01 per revolution), both with 10 % noise."""
    from rotorlab.machining.cutting_sim.result import chatter_indicator

    rng = np.random.default_rng(3)
    k = np.arange(100)
    for true_growth, grows in ((1.0, False), (1.01, True)):
        lower_bounds = []
        for _ in range(20):
            ptp = 2e-7 * true_growth**k * (1 + 0.1 * rng.standard_normal(k.size))
            ind = chatter_indicator(1e-7 * rng.standard_normal(k.size), -ptp / 2, ptp / 2)
            lower_bounds.append(ind["growth_lower"])
            assert abs(ind["growth_per_rev"] - true_growth) < 2e-3
        flagged = np.array(lower_bounds) > 1 + 2e-3
        assert (flagged.all() if grows else not flagged.any()), lower_bounds
