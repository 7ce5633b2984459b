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
    for name in ("d_m", "h_m", "surface_error_m", "current_a", "voltage_v", "f_act_n", "u_cmd_n", "f_cut_n"):
        a, b = r.data[name].values, ref[name].reshape(r.data[name].shape)
        assert np.abs(a - b).max() <= 1e-12 * max(np.abs(b).max(), 1e-300) + 1e-300, name
    # the run exercised the fly-over and the voltage saturation
    assert 0.0 < r.summary()["in_cut_fraction"] < 1.0
    assert r.summary()["saturation_fraction"] > 0.0


def test_bad_input_messages():
    s, plant, geom, ctrl = _closed_loop_case()
    cases = [
        dict(speed_rpm=0.0), dict(speed_rpm=-600.0), dict(depth_m=-1e-3),
        dict(steps_per_rev=4), dict(steps_per_rev=20),  # 20 steps/rev: mode 310 Hz unresolved
        dict(controller=SampledController.static([[1.0]], 1e-4)),  # wrong controller size
        dict(controller=SampledController.static([[-1.0, 0.0]], 1.23e-4)),  # Ts not a multiple of dt
        dict(x0=[0.0, 0.0]), dict(noise_std=-1.0),
    ]
    for kw in cases:
        args = dict(speed_rpm=600.0, depth_m=1e-3, steps_per_rev=200, controller=ctrl)
        args.update(kw)
        with pytest.raises(ParameterError, match="must be .*Got .*Fix:"):
            simulate_cutting(plant, geom, args.pop("speed_rpm"), args.pop("depth_m"), 1e-4, n_revs=2, **args)
    with pytest.raises(ParameterError, match="Fix:"):
        CuttingPlant(np.zeros((2, 3)), np.zeros((2, 1)), None, np.zeros((1, 2)))
    with pytest.raises(ParameterError, match="Fix:"):
        ProcessGeometry([[1.0]], [[1.0, 2.0], [3.0, 4.0]])
    with pytest.raises(ParameterError, match="Fix:"):
        simulate_cutting(plant, ProcessGeometry([[1.0]], [[KF]]), 600.0, 1e-3, 1e-4, n_revs=2, steps_per_rev=200)
