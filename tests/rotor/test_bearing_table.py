"""Speed-dependent bearing tables (issue 12).

References: ROSS 2.3.0 on the same rotor with the same tabled bearing (saved by ROSS's
``Rotor.save`` and read back here; benchmarks/ross_reference.py): its interpolated ``kxx``
and its ``run_campbell`` damped frequencies and log decrements; linear interpolation by hand;
for the ball bearing, the slope of its own static load-deflection curve (second method,
by re-solving the equilibrium at neighbouring loads).
"""

from pathlib import Path

import numpy as np
import pytest

from rotorlab.core.errors import ParameterError
from rotorlab.rotor.bearing import BallBearingSpec, static_deflection
from rotorlab.rotor.bearing_table import BearingTableSpec, ball_bearing_table
from rotorlab.rotor.campbell import campbell
from rotorlab.rotor.fe import build_fe_model
from rotorlab.rotor.model import speed_matrices
from rotorlab.rotor.ross_io import read_ross
from rotorlab.rotor.spec import RotorSpec

DATA = Path(__file__).parent / "data"


def test_ross_file_table_interpolates_like_ross():
    spec = read_ross(DATA / "ross_table_rotor.toml")
    tab = spec.bearings[0].table
    assert tab is not None and tab.interpolation == "ross" and len(tab.speeds_hz) == 5
    ref = np.load(DATA / "ross_table_campbell.npz")
    got = [tab.coefficients(w)[0][0, 0] for w in ref["speeds_rad_s"]]
    np.testing.assert_allclose(got, ref["kxx_at"], rtol=1e-9)


def test_campbell_and_log_dec_with_speed_table_match_ross():
    ref = np.load(DATA / "ross_table_campbell.npz")
    model = build_fe_model(read_ross(DATA / "ross_table_rotor.toml"))
    res = campbell(model, ref["speeds_rad_s"] / (2 * np.pi), n_whirls=6)
    f = res.data["freq_hz"].values
    ld = res.data["log_dec"].values
    for k in range(len(ref["speeds_rad_s"])):
        wd = ref["wd"][k] / (2 * np.pi)
        for m in range(f.shape[1]):
            j = int(np.argmin(np.abs(wd - f[k, m])))
            assert abs(wd[j] - f[k, m]) / f[k, m] < 1e-6
            assert abs(ref["log_dec"][k, j] - ld[k, m]) < 1e-6 * max(1.0, abs(ld[k, m]))
    # the table matters: frequencies at the top speed differ from a constant bearing at 0 Hz
    k_top = speed_matrices(model, float(ref["speeds_rad_s"][-1]))[0]
    assert not np.allclose(k_top, model.K)
    assert res.summary()["min_log_dec"]["log_dec"] == pytest.approx(float(np.nanmin(ld)))


def test_linear_interpolation_and_end_values():
    tab = BearingTableSpec(speeds_hz=[0.0, 10.0, 30.0], kxx=[1e6, 2e6, 4e6], kxy=[0, 1e4, 3e4],
                           cxx=[100.0, 200.0, 400.0])
    k, c = tab.coefficients(2 * np.pi * 20.0)
    assert k[0, 0] == pytest.approx(3e6) and k[1, 1] == pytest.approx(3e6)  # kyy = kxx
    assert k[0, 1] == pytest.approx(2e4) and c[1, 1] == pytest.approx(300.0)
    k_hi, _ = tab.coefficients(2 * np.pi * 100.0)
    assert k_hi[0, 0] == pytest.approx(4e6)  # held, not extrapolated


@pytest.mark.parametrize("kw, needle", [
    ({"speeds_hz": [0.0, 20.0, 10.0], "kxx": [1e6, 2e6, 3e6]}, "strictly increasing"),
    ({"speeds_hz": [0.0, 10.0, 10.0], "kxx": [1e6, 2e6, 3e6]}, "strictly increasing"),
    ({"speeds_hz": [0.0, 10.0], "kxx": [1e6, 2e6], "kyy": [1e6, -5e5]}, "direct stiffness"),
    ({"speeds_hz": [0.0, 10.0], "kxx": [1e6, 2e6, 3e6]}, "one per speed"),
])
def test_bad_tables_are_refused_clearly(kw, needle):
    with pytest.raises(ParameterError, match=needle) as ei:
        BearingTableSpec(**kw)
    assert "Fix" in str(ei.value) or "fix" in str(ei.value).lower()


def test_rotor_spec_with_table_from_toml_mapping():
    base = {"material": {"rho": 7800, "E": 210e9},
            "shaft": [{"length": 1.0, "diameter": 0.04, "n_elements": 4}],
            "bearings": [{"name": "b1", "position": 0.0,
                          "table": {"speeds_hz": [0, 50], "kxx": [1e7, 2e7], "cxx": [50, 80]}},
                         {"name": "b2", "position": 1.0, "kxx": 1e7}]}
    m = build_fe_model(RotorSpec.from_dict(base))
    K25, C25 = speed_matrices(m, 2 * np.pi * 25)
    iu = m.station("b1")[0]
    assert K25[iu, iu] - m.K[iu, iu] == pytest.approx(0.5e7)
    assert C25[iu, iu] - m.C[iu, iu] == pytest.approx(15.0)
    bad = {**base, "bearings": [{**base["bearings"][0], "kxx": 1e7}, base["bearings"][1]]}
    with pytest.raises(ParameterError, match="either constant coefficients or a speed table"):
        RotorSpec.from_dict(bad)


def test_ball_bearing_linearisation_is_slope_of_load_deflection():
    bb = BallBearingSpec()
    load = 400.0
    tab = ball_bearing_table(bb, load, "-v", n_cage=1)
    k, _ = tab.coefficients(0.0)
    dl = 1e-3 * load
    d_hi = static_deflection(load + dl, "-v", bb)[1]
    d_lo = static_deflection(load - dl, "-v", bb)[1]
    k_secant = -2 * dl / (d_hi - d_lo)
    assert k[1, 1] == pytest.approx(k_secant, rel=1e-5)
    assert k[0, 0] > 0 and k[0, 0] < k[1, 1]  # fewer balls loaded sideways
    avg = ball_bearing_table(bb, load, "-v").coefficients(0.0)[0]
    assert avg[1, 1] == pytest.approx(k[1, 1], rel=0.1)  # ball-pass variation is small
