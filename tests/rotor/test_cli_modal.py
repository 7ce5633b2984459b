"""``rotorlab modal`` end to end: outputs written, numbers equal the library's, clean errors.

Reference: the CLI must report exactly what the public API computes for the same config
(``modal_analysis`` on ``build_fe_model``), and write nothing when the input is bad.
"""

import json
from pathlib import Path

import numpy as np
import pytest
import xarray as xr
from typer.testing import CliRunner

from rotorlab.cli.main import app
from rotorlab.rotor.fe import build_fe_model
from rotorlab.rotor.modal import modal_analysis
from rotorlab.rotor.spec import RotorSpec

CONFIG = """
[rotor]
name = "small"
alpha = 1.0
beta = 1e-5

[rotor.material]
rho = 7800
E = 210e9

[[rotor.shaft]]
length = "800 mm"
diameter = 0.03
n_elements = 6

[[rotor.disks]]
name = "disk"
position = 0.4
mass = 4.0
outer_diameter = 0.14
thickness = 0.033

[[rotor.bearings]]
name = "left"
position = 0
kxx = 2e7
pedestal = { name = "ped", mass = 3.0, kxx = 4e6, cxx = 50 }

[[rotor.bearings]]
name = "right"
position = 0.8
kxx = 2e7
cxx = 40

[modal]
n_modes = 3
n_speeds = 6
frf_n = 60
frf_outputs = ["disk.v", "left.v"]
"""

runner = CliRunner()


@pytest.fixture()
def config(tmp_path):
    p = tmp_path / "small.toml"
    p.write_text(CONFIG)
    return p


def test_modal_command_writes_all_outputs(config, tmp_path):
    out = tmp_path / "out"
    res = runner.invoke(app, ["modal", str(config), "--out", str(out), "--speeds", "0:120:5"])
    assert res.exit_code == 0, res.output
    for name in ("summary.json", "modal.nc", "campbell.nc", "frf.nc", "report.html"):
        assert (out / name).is_file(), name
    summary = json.loads((out / "summary.json").read_text())
    import tomllib

    spec = RotorSpec.from_dict(tomllib.loads(CONFIG)["rotor"])
    ref = modal_analysis(build_fe_model(spec), 3).data["freq_hz"].values
    assert summary["modal"]["natural_frequencies_hz"] == pytest.approx(ref, rel=1e-6)
    assert summary["campbell"]["speed_range_hz"] == [0.0, 120.0]
    assert [p["output"] for p in summary["frf"]["peaks"]] == ["disk.v", "left.v"]
    with xr.open_dataset(out / "campbell.nc") as ds:
        assert ds.sizes["speed_hz"] == 5 and ds.sizes["mode"] == 6
    with xr.open_dataset(out / "frf.nc") as ds:
        assert ds.sizes["freq_hz"] == 60
    assert "<img" in (out / "report.html").read_text()


def test_modal_command_reads_ross_files(tmp_path):
    fixture = Path(__file__).parent / "data" / "ross_rotor.toml"
    out = tmp_path / "ross"
    res = runner.invoke(app, ["modal", str(fixture), "--ross", "--out", str(out), "--speeds", "0,20,40"])
    assert res.exit_code == 0, res.output
    summary = json.loads((out / "summary.json").read_text())
    assert summary["n_nodes"] == 7


def test_bad_config_exits_2_with_one_line_and_no_output(config, tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text(CONFIG.replace("mass = 4.0", "mass = -4.0"))
    out = tmp_path / "never"
    res = runner.invoke(app, ["modal", str(bad), "--out", str(out)])
    assert res.exit_code == 2
    assert "error:" in res.output and "disks[0].mass" in res.output
    assert not out.exists()
    res = runner.invoke(app, ["modal", str(config), "--out", str(out), "--speeds", "0:x:3"])
    assert res.exit_code == 2 and "--speeds" in res.output
    nomodal = tmp_path / "nomodal.toml"
    nomodal.write_text("[rotr]\nname = 1\n")
    res = runner.invoke(app, ["modal", str(nomodal), "--out", str(out)])
    assert res.exit_code == 2 and "[rotor]" in res.output
    bad_opt = tmp_path / "badopt.toml"
    bad_opt.write_text(CONFIG.replace("n_speeds = 6", "n_sppeds = 6"))
    res = runner.invoke(app, ["modal", str(bad_opt), "--out", str(out)])
    assert res.exit_code == 2 and "n_speeds" in res.output


def test_help_has_example():
    res = runner.invoke(app, ["modal", "--help"])
    assert res.exit_code == 0 and "Example" in res.output


def test_parse_speeds_matches_linspace():
    from rotorlab.cli.modal import parse_speeds

    assert np.allclose(parse_speeds("0:60:31"), np.linspace(0, 60, 31))


def test_an_unknown_table_is_an_error_naming_the_right_one(tmp_path):
    """Regression (issue 16 review): a misspelt extra table ([modl]) was silently ignored."""
    from importlib.resources import files

    from typer.testing import CliRunner

    from rotorlab.cli.main import app

    text = files("rotorlab.data").joinpath("chapter3_rotor.toml").read_text()
    for extra, needle in (("\n[modl]\nn_modes = 2\n", "rename [modl] to [modal]"),
                          ("\n[output]\nx = 1\n", "remove [output]")):
        cfg = tmp_path / "c.toml"
        cfg.write_text(text + extra)
        r = CliRunner().invoke(app, ["modal", str(cfg), "--out", str(tmp_path / "o")])
        assert r.exit_code == 2 and needle in r.output, r.output
        assert not (tmp_path / "o").exists()
