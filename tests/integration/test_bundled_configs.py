"""Every bundled configuration validates, and its inputs are the thesis's (Tables 3.1, 3.4,
5.1, 8.x: the reference is the table of inputs, converted to SI)."""

import pytest

from rotorlab.core.spec import read_toml
from rotorlab.data import available, path


def test_rotor_lengths_and_masses():
    from rotorlab.rotor.spec import RotorSpec

    r3 = RotorSpec.from_toml(path("chapter3_rotor.toml"), section="rotor")
    r5 = RotorSpec.from_toml(path("chapter5_rotor.toml"), section="rotor")
    assert r3.length == pytest.approx(1.478)  # Table 3.1
    assert r5.length == pytest.approx(1.7)  # Table 5.1
    for r in (r3, r5):
        assert sorted(d.mass for d in r.disks) == pytest.approx([5.0, 19.4])


def test_runup_and_dmsdm_configs():
    from rotorlab.rotor.dmsdm import DmsdmSpec
    from rotorlab.rotor.runup.config import inputs_from_dict

    for section in ("dmsdm", "dmsdm_tuned"):
        spec = DmsdmSpec.from_toml(path("chapter3_dmsdm.toml"), section=section)
        assert spec.m3 == 5.0 and spec.m6 == 19.4
    model, runup, bearing, crack, _, _ = inputs_from_dict(read_toml(path("chapter3_runup.toml")),
                                                         path("chapter3_runup.toml"))
    assert bearing.n_balls == 16 and bearing.clearance == pytest.approx(20e-6)  # Table 3.4
    assert bearing.contact_stiffness == pytest.approx(4.6e7)
    assert runup.end_time == pytest.approx(15.0) and runup.rtol == pytest.approx(1e-9)
    assert model.n_dof == 14


@pytest.mark.parametrize("name", [n for n in available() if n.startswith("lobes_")])
def test_lobes_configs_validate(name):
    from rotorlab.machining.spec import LobesSpec

    spec = LobesSpec.from_dict(read_toml(path(name))["lobes"])
    assert spec.speed_min_rpm > 0


def test_sweep_config_paths_exist_in_base():
    from rotorlab.sweep.grid import check_paths

    cfg = read_toml(path("sweep_crack_runup.toml"))["sweep"]
    base = read_toml(path(cfg["base"]))
    check_paths(base, list(cfg["grid"]))


def test_avc_config_validates():
    from rotorlab.cases.chapter5 import load_spec

    spec = load_spec(path("avc_chapter5.toml"))
    assert spec.fs_hz == 200.0  # sec. 5.8: 200 Hz sampling
    assert (spec.speed_hz, spec.ramp_to_hz, spec.ramp_start_s, spec.ramp_end_s) == (20.0, 25.0, 20.0, 30.0)


def test_ballscrew_config_is_table_6_1():
    from rotorlab.machining.ballscrew.spec import BallScrewStudySpec

    spec = BallScrewStudySpec.from_toml(path("ballscrew_chapter6.toml"), section="ballscrew")
    d = spec.drive
    # Table 6.1 in SI: 16 mm screw, 5 mm lead, 920 mm, 260 / 50 / 50 MN/m, 690 N m/rad, 8e-5 kg m^2
    assert (d.screw_diameter, d.lead, d.length) == pytest.approx((0.016, 0.005, 0.92))
    assert (d.k_nut, d.k_bearing_left, d.k_bearing_right) == pytest.approx((260e6, 50e6, 50e6))
    assert (d.k_coupling, d.motor_inertia) == pytest.approx((690.0, 8e-5))
    assert spec.spindle_speed_hz == pytest.approx(2150 / 60)  # sec. 6.5: 2150 rpm


def test_chatter_config_is_the_chapter_9_case():
    from rotorlab.machining.chatter_config import ChatterConfig

    cfg = ChatterConfig.from_toml(path("chatter_chapter9.toml"))
    # sec. 9.4: one flute, a/D 0.237, Kt 5.6e8, Kn 2.1e8 N/m^2, 146 Hz, zeta 0.003, 2.6 kg; 4 mm
    m = cfg.milling
    assert (m.n_teeth, m.radial_immersion, m.kt, m.kn) == pytest.approx((1, 0.237, 5.6e8, 2.1e8))
    assert (m.frequency_hz, m.damping_ratio, m.modal_mass) == pytest.approx((146.0, 0.003, 2.6))
    assert cfg.cut.depths == pytest.approx([0.004])
    assert cfg.cut.speeds_rpm == [2075.0, 2125.0, 2225.0]
