"""ROSS TOML import: the hand-written fixture against the same rotor built directly.

Reference: the fixture (``tests/rotor/data/ross_rotor.toml``) follows ROSS's save format
(petrobras/ross, ``Rotor.save``); the second path is an equivalent :class:`RotorSpec` written
by hand with positions instead of node indices.
"""

import tomllib
from pathlib import Path

import numpy as np
import pytest

from rotorlab.core.errors import ConfigError, ParameterError
from rotorlab.rotor.fe import build_fe_model
from rotorlab.rotor.ross_io import read_ross, ross_dict_to_spec
from rotorlab.rotor.spec import RotorSpec

FIXTURE = Path(__file__).parent / "data" / "ross_rotor.toml"


def _load():
    with FIXTURE.open("rb") as fh:
        return tomllib.load(fh)


def test_fixture_reads_into_the_expected_spec():
    spec = read_ross(FIXTURE)
    assert len(spec.shaft) == 6 and spec.length == pytest.approx(1.5)
    assert [d.position for d in spec.disks] == [0.5, 1.0]
    assert [b.position for b in spec.bearings] == [0.0, 1.5]
    b1 = spec.bearings[1]
    assert (b1.kxx, b1.kyy, b1.cxx, b1.cyy) == (1e6, 8e5, 100.0, 80.0)
    assert spec.shaft[0].material.G == 81.2e9


def test_fixture_matrices_equal_hand_built_rotor():
    G, E = 81.2e9, 211e9
    hand = RotorSpec(
        material={"rho": 7810.0, "E": E, "G": G, "nu": E / (2 * G) - 1},
        shaft=[{"length": 1.5, "diameter": 0.05, "n_elements": 6}],
        disks=[{"name": "Disk_0", "position": 0.5, "mass": 32.59, "ip": 0.329, "id": 0.178},
               {"name": "Disk_1", "position": 1.0, "mass": 32.59, "ip": 0.329, "id": 0.178}],
        bearings=[{"name": "Bearing_0", "position": 0.0, "kxx": 1e6, "kyy": 8e5},
                  {"name": "Bearing_1", "position": 1.5, "kxx": 1e6, "kyy": 8e5, "cxx": 100, "cyy": 80}])
    a, b = build_fe_model(read_ross(FIXTURE)), build_fe_model(hand)
    for nm in ("M", "C", "G", "K"):
        assert np.allclose(getattr(a, nm), getattr(b, nm), rtol=1e-12, atol=0)
    assert set(a.stations) == set(b.stations)


def test_unsupported_element_types_are_named():
    data = _load()
    data["SealElement_Seal 0"] = {"n": 3, "kxx": [1e6]}
    data["MagneticBearingElement_AMB"] = {"n": 2}
    with pytest.raises(ParameterError) as ei:
        ross_dict_to_spec(data)
    msg = str(ei.value)
    assert "SealElement" in msg and "MagneticBearingElement" in msg and "Fix" in msg


@pytest.mark.parametrize("mutate, needle", [
    (lambda d: d["ShaftElement_Shaft Element 2"].update(odr=0.06), "tapered"),
    (lambda d: d["BearingElement_Bearing 0"].update(kxx=[1e6, 2e6], frequency=[20.0, 10.0]),
     "strictly increasing"),
    (lambda d: d["BearingElement_Bearing 0"].update(kxx=[1e6, -2e6], frequency=[10.0, 20.0]),
     "direct stiffness"),
    (lambda d: d["BearingElement_Bearing 0"].update(n_link=7), "links node"),
    (lambda d: d["DiskElement_Disk 0"].update(n=9), "not a shaft node"),
    (lambda d: d["BearingElement_Bearing 0"].update(myy=[2.0]), "mass coefficient"),
])
def test_unsupported_features_raise_clear_errors(mutate, needle):
    data = _load()
    mutate(data)
    with pytest.raises(ParameterError, match=needle):
        ross_dict_to_spec(data)


def test_concentric_layers_of_one_material_are_merged():
    data = _load()
    el = dict(data["ShaftElement_Shaft Element 0"])
    el.update(idl=0.05, idr=0.05, odl=0.07, odr=0.07, tag="Shaft Element 0 layer")
    el["material"] = dict(el["material"])
    data["ShaftElement_Shaft Element 0 layer"] = el
    spec = ross_dict_to_spec(data)
    assert spec.shaft[0].diameter == 0.07 and spec.shaft[0].inner_diameter == 0.0
    el["material"]["E"] = 1e3
    with pytest.raises(ParameterError, match="different materials"):
        ross_dict_to_spec(data)


def test_not_a_ross_file(tmp_path):
    p = tmp_path / "x.toml"
    p.write_text("[rotor]\nname = 'x'\n")
    with pytest.raises(ConfigError, match="ShaftElement"):
        read_ross(p)
