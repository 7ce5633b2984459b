"""Validation of the machining specs: bad inputs give one clear ParameterError."""

import warnings

import pytest

from rotorlab.core.errors import ParameterError
from rotorlab.machining.spec import (
    BoringSpec,
    ControllerSpec,
    DiscretizationWarning,
    LobesSpec,
    MillingSpec,
    TurningSpec,
)


def test_units_are_converted_at_the_boundary():
    s = LobesSpec(process={"process": "turning", "tool_location": "200 mm", "tool_mass": "50000 g"},
                  speed_min_rpm="10 Hz", speed_max_rpm=2400, depth_max="300 um", method="tlusty")
    assert s.process.tool_location == pytest.approx(0.2)
    assert s.process.tool_mass == pytest.approx(50.0)
    assert s.speed_min_rpm == pytest.approx(600.0)
    assert s.depth_max == pytest.approx(3e-4)


@pytest.mark.parametrize("kw, match", [
    ({"speed_min_rpm": 0.0}, "zero or negative speed"),
    ({"speed_min_rpm": -100.0}, "zero or negative speed"),
    ({"speed_min_rpm": 3000.0, "speed_max_rpm": 2000.0}, "smaller than speed_max_rpm"),
    ({"depth_max": 0.0}, "depth_max"),
    ({"method": "semi2"}, "method"),
])
def test_bad_lobes_ranges(kw, match):
    with pytest.raises(ParameterError, match=match):
        LobesSpec(process={"process": "milling"}, **kw)


@pytest.mark.parametrize("proc, match", [
    ({"process": "milling", "modal_mass": -2.6}, "modal_mass"),
    ({"process": "milling", "damping_ratio": 1.5}, "damping_ratio"),
    ({"process": "milling", "radial_immersion": 0.0}, "radial_immersion"),
    ({"process": "milling", "n_teeth": 2, "pitch_deg": [100, 200]}, "pitch_deg"),
    ({"process": "turning", "tool_mass": 0}, "tool_mass"),
    ({"process": "turning", "shaft_damping_ratio": -0.1}, "shaft_damping_ratio"),
    ({"process": "turning", "tool_location": 0.7}, "tool_location"),
    ({"process": "turning", "final_diameters": [0.04, 0.025, 0.02, 0.015, 0.015]}, "final_diameters"),
    ({"process": "boring", "damping_ratio": 1.0}, "damping_ratio"),
    ({"process": "boring", "actuator_location": 0.9}, "actuator_location"),
    ({"process": "boring", "ovality": {"major_radius": 0.1, "minor_radius": 0.2}}, "minor_radius"),
    ({"process": "boring", "ovality": {}, "eccentricity": {}}, "at most one"),
    ({"process": "boring", "tool_mas": 1.0}, "Unknown key"),
])
def test_bad_process_parameters(proc, match):
    with pytest.raises(ParameterError, match=match):
        LobesSpec(process=proc, speed_min_rpm=400, speed_max_rpm=1200)


def test_unknown_sweep_parameter_suggests_close_name():
    with pytest.raises(ParameterError, match="Did you mean 'tool_location'"):
        LobesSpec(process={"process": "turning"}, method="tlusty",
                  sweep={"parameter": "tool_locaton", "values": [0.1]})


def test_coarse_discretization_warns_with_estimate():
    # Reference: at 400 rpm the turning delay 0.15 s holds ~53 periods of the 350 Hz mode;
    # m = 40 gives < 1 step per period, far too coarse for 2 % accuracy.
    with pytest.warns(DiscretizationWarning, match=r"Use resolution >= \d+"):
        LobesSpec(process={"process": "turning"}, method="semi1", resolution=40)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        spec = LobesSpec(process={"process": "milling"}, speed_min_rpm=2900, speed_max_rpm=3800,
                         method="semi1", resolution=100)
    assert spec.resolution_estimate()["relative_error"] < 0.02


def test_controller_spec_checks():
    with pytest.raises(ParameterError, match="lam"):
        ControllerSpec(kind="fopd", lam=2.5)
    with pytest.raises(ParameterError, match="band_hz"):
        ControllerSpec(kind="fopd", band_hz=(100.0, 10.0))
    assert BoringSpec(controller={"kind": "pd", "kd": 100.0}).controller.kd == 100.0
    assert TurningSpec().coefficients.kn == 1544e6
    assert MillingSpec().n_teeth == 1


def test_milling_mode_from_stiffness_equals_the_mass_form():
    # Reference: single-DOF mode k = m (2 pi f)^2 (the benchmark tool: 922 Hz, 0.03993 kg).
    import math

    from rotorlab.machining.spec import MillingSpec

    m, f = 0.03993, 922.0
    k = m * (2 * math.pi * f) ** 2
    by_k = MillingSpec(frequency_hz=f, stiffness=k)
    assert by_k.modal_mass == pytest.approx(m, rel=1e-12)
    assert by_k.stiffness == pytest.approx(k, rel=1e-12)
    assert MillingSpec(frequency_hz=f, stiffness=f"{k / 1e6} MN/m").modal_mass == pytest.approx(m)
    # the y mode takes its own frequency, else the x one
    both = MillingSpec(frequency_hz=f, stiffness=k, frequency_y_hz=2 * f, stiffness_y=k)
    assert both.modal_mass_y == pytest.approx(m / 4, rel=1e-12)
    assert both.stiffness_y == pytest.approx(k, rel=1e-12)
    assert MillingSpec(frequency_hz=f, stiffness=k, stiffness_y=2 * k).modal_mass_y == pytest.approx(2 * m)
    # inside a lobes spec (discriminated union) and from TOML-like dicts
    spec = LobesSpec(process={"process": "milling", "frequency_hz": f, "stiffness": k},
                     speed_min_rpm=5000, speed_max_rpm=6000)
    assert spec.process.modal_mass == pytest.approx(m)


@pytest.mark.parametrize("proc, match", [
    ({"stiffness": 1e6, "modal_mass": 2.6}, "either modal_mass"),
    ({"stiffness": -1e6}, "stiffness"),
    ({"stiffness": 0.0}, "stiffness"),
    ({"stiffness": "5 kg"}, "stiffness"),
    ({"stiffness_y": 1e6, "modal_mass_y": 1.0}, "either modal_mass_y"),
])
def test_milling_stiffness_is_validated(proc, match):
    with pytest.raises(ParameterError, match=match):
        LobesSpec(process={"process": "milling", **proc}, speed_min_rpm=400, speed_max_rpm=1200)
