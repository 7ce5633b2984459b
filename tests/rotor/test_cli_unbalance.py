"""``rotorlab unbalance`` end to end.

Reference: the CLI must write what the public API (:func:`unbalance_response` on
``build_fe_model``) computes for the same config, and nothing when the input is bad.
"""

import json

import numpy as np
from typer.testing import CliRunner

from rotorlab.cli.main import app
from rotorlab.core.result import Result
from rotorlab.rotor.fe import build_fe_model
from rotorlab.rotor.spec import RotorSpec
from rotorlab.rotor.unbalance import unbalance_response

CONFIG = """
[rotor]
name = "small"
alpha = 1.0
beta = 1e-5
material = { rho = 7800, E = 210e9 }
shaft = [{ length = "800 mm", diameter = 0.03, n_elements = 6 }]
disks = [{ name = "disk", position = 0.4, mass = 4.0, outer_diameter = 0.14, thickness = 0.033 }]
bearings = [{ name = "left", position = 0, kxx = 2e7, kyy = 1.5e7, cxx = 60 },
            { name = "right", position = 0.8, kxx = 2e7, cxx = 40 }]
unbalances = [{ station = "disk", mass = 1e-3, eccentricity = 0.05 }]

[unbalance]
speed_max_hz = 120.0
n_speeds = 400
operating_range_hz = [60.0, 75.0]
"""


def test_cli_writes_what_the_api_computes(tmp_path):
    cfg = tmp_path / "u.toml"
    cfg.write_text(CONFIG)
    out = tmp_path / "out"
    r = CliRunner().invoke(app, ["unbalance", str(cfg), "--out", str(out)])
    assert r.exit_code == 0, r.output
    assert {p.name for p in out.iterdir()} == {"summary.json", "unbalance.nc", "report.html"}
    import tomllib

    spec = RotorSpec.from_dict(tomllib.loads(CONFIG)["rotor"])
    api = unbalance_response(build_fe_model(spec), np.linspace(0, 120, 400),
                             operating_range_hz=(60, 75))
    s = json.loads((out / "summary.json").read_text())
    assert s["unbalance"]["peaks"] == json.loads(json.dumps(api.summary()["peaks"]))
    assert len(s["unbalance"]["peaks"]) >= 1 and "separation_margin_pct" in s["unbalance"]["peaks"][0]
    back = Result.load(out / "unbalance.nc")
    np.testing.assert_allclose(back.data["X_v"].values, api.data["X_v"].values, rtol=1e-12)
    assert back.data["major"].attrs["units"] == "m"
    assert "peak" in r.output and "SM" in r.output


def test_cli_bad_operating_range_exits_2_and_writes_nothing(tmp_path):
    cfg = tmp_path / "u.toml"
    cfg.write_text(CONFIG.replace("[60.0, 75.0]", "[60.0, 300.0]"))
    out = tmp_path / "out"
    r = CliRunner().invoke(app, ["unbalance", str(cfg), "--out", str(out)])
    assert r.exit_code == 2
    assert r.output.count("error:") == 1 and "operating_range_hz" in r.output
    assert "Traceback" not in r.output and not out.exists()


def test_cli_reads_a_ross_rotor(tmp_path):
    # Reference: the API on the same ROSS file (read_ross) with the same unbalance.
    from pathlib import Path

    from rotorlab.rotor.model import Unbalance
    from rotorlab.rotor.ross_io import read_ross

    fixture = Path(__file__).parent / "data" / "ross_rotor.toml"
    cfg = tmp_path / "u.toml"
    cfg.write_text(f'[ross]\nfile = "{fixture.as_posix()}"\n\n[unbalance]\nspeed_max_hz = 60.0\n'
                   'n_speeds = 121\nunbalances = [{ station = "Disk_0", me = 1e-3, phase = 0.3 }]\n')
    out = tmp_path / "out"
    r = CliRunner().invoke(app, ["unbalance", str(cfg), "--out", str(out)])
    assert r.exit_code == 0, r.output
    api = unbalance_response(build_fe_model(read_ross(fixture)), np.linspace(0, 60, 121),
                             [Unbalance("Disk_0", 1e-3, 0.3)])
    s = json.loads((out / "summary.json").read_text())
    assert s["unbalance"]["peaks"] == json.loads(json.dumps(api.summary()["peaks"]))
    # the split first mode (kxx != kyy): ROSS's damped frequencies 14.6 / 15.3 Hz
    assert 14.0 < s["unbalance"]["peaks"][0]["speed_hz"] < 16.0
