"""Modal summaries of anisotropic rotors list both planes, whirl labelled (issue 12).

References: the full-model (both planes at once) undamped eigenproblem, which an
anisotropic rotor's plane-by-plane solution must reproduce mode for mode; ROSS 2.3.0
``run_campbell`` damped frequencies on the same rotor (tests/rotor/data/
ross_campbell_reference.npz); the whirl sense of the orbit ``Im(x_u conj x_v)``.
"""

from pathlib import Path

import numpy as np

from rotorlab.rotor.fe import build_fe_model
from rotorlab.rotor.modal import modal_analysis, undamped_modes
from rotorlab.rotor.ross_io import read_ross

DATA = Path(__file__).parent / "data"


def _rotor():
    return build_fe_model(read_ross(DATA / "ross_rotor.toml"))  # kxx 1e6, kyy 8e5


def test_anisotropic_rotor_lists_both_planes():
    m = _rotor()
    res = modal_analysis(m, 4)
    s = res.summary()
    assert s["plane"] == "both"
    f_full, _, _ = undamped_modes(m, 8, plane=None)
    np.testing.assert_allclose(s["natural_frequencies_hz"], np.round(f_full, 4), rtol=0, atol=1e-4)
    assert s["mode_planes"].count("u") == 4 and s["mode_planes"].count("v") == 4
    # the softer vertical bearings (kyy < kxx) put each v mode below its u twin
    assert s["mode_planes"][:2] == ["v", "u"]


def test_damped_modes_match_ross_and_are_labelled_by_whirl():
    ref = np.load(DATA / "ross_campbell_reference.npz")
    k = 6
    omega = float(ref["speeds_rad_s"][k])
    res = modal_analysis(_rotor(), 4, omega=omega)
    wd = ref["wd"][k] / (2 * np.pi)
    # ROSS's 6-DOF nodes add an axial/torsional mode (log dec 0): compare the bending ones
    ours = res.data["damped_freq_hz"].values
    for f in ours[ours < 150]:
        assert np.min(np.abs(wd - f)) / f < 1e-6
    whirl = res.summary()["damped_whirl"]
    assert set(whirl) <= {"forward", "backward", "planar"}
    # gyroscopic splitting: in each pair the lower mode whirls backward, the upper forward
    assert whirl[:4] == ["backward", "forward", "backward", "forward"]


def test_isotropic_rotor_still_one_plane():
    spec = read_ross(DATA / "ross_rotor.toml")
    spec = spec.replace(bearings=[b.replace(kyy=b.kxx, cyy=b.cxx) for b in spec.bearings])
    res = modal_analysis(build_fe_model(spec), 3)
    assert res.summary()["plane"] == "v" and res.summary()["mode_planes"] == ["v"] * 3
