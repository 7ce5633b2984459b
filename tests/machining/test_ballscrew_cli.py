"""Tests of the ``rotorlab ballscrew`` command."""

from __future__ import annotations

import json

import numpy as np
import pytest
import typer
from typer.testing import CliRunner

from rotorlab.cli import ballscrew
from rotorlab.core.result import Result
from rotorlab.data import path as data_path

SMALL = """
[ballscrew]
abrupt_duration = "0.4 s"
travel_duration = "0.6 s"
milling_duration = "0.3 s"
unstable_start = "350 mm"
dt = "0.1 ms"
[ballscrew.drive]
lead = "5 mm"
[ballscrew.control]
mass_grid = [25.0, 45.0]
position_grid = [0.02, 0.5, 0.92]
"""


@pytest.fixture(scope="module")
def app():
    a = typer.Typer()
    ballscrew.register(a)

    @a.command("noop")
    def _noop():  # a second command keeps typer in multi-command mode
        pass

    return a


@pytest.mark.parametrize("body, field", [
    ('[ballscrew.drive]\nlead = "-5 mm"\n', "lead"),
    ('[ballscrew]\nabrupt_durration = "2 s"\n', "abrupt_durration"),
    ('[ballscrew.control]\nmass_grid = [45.0, 25.0]\n', "mass_grid"),
    ('[other]\nx = 1\n', "ballscrew"),
    ('[ballscrew\n', "TOML"),
    ('[ballscrew]\ntorque_limit = "0.01 N*m"\n', "static load"),
    ('[ballscrew]\nlinear_encoder_resolution = "0 nm"\n', "linear_encoder_resolution"),
    ('[ballscrew]\nestimated_mass = "50 kg"\n', "estimated_mass"),
    ('[ballscrew.drive]\ncarriage_mass = "20 kg"\n', "drive.carriage_mass"),
])
def test_bad_input_exits_2_with_one_message(app, tmp_path, body, field):
    cfg = tmp_path / "bad.toml"
    cfg.write_text(body)
    out = tmp_path / "out"
    r = CliRunner().invoke(app, ["ballscrew", str(cfg), "--out", str(out)])
    assert r.exit_code == 2
    assert r.output.startswith("error:") and field in r.output
    assert not out.exists()          # staged output: nothing half-written


def test_bundled_config_is_valid():
    from rotorlab.cases.chapter6 import load_spec

    s = load_spec(data_path("ballscrew_chapter6.toml"))
    assert s.drive.k_coupling == pytest.approx(690.0) and s.spindle_speed_hz == pytest.approx(
        2150 / 60)


@pytest.mark.slow
def test_run_writes_consistent_outputs(app, tmp_path):
    cfg = tmp_path / "small.toml"
    cfg.write_text(SMALL)
    out = tmp_path / "out"
    r = CliRunner().invoke(app, ["ballscrew", str(cfg), "--out", str(out), "--quick"])
    assert r.exit_code == 0, r.output
    summary = json.loads((out / "summary.json").read_text())
    for name in ("plant", "disturbance_frf", "abrupt", "milling", "far_start", "travel"):
        assert (out / f"{name}.nc").is_file()
    assert (out / "report.html").stat().st_size > 10_000
    # the saved time response reproduces the summary's error maximum (save/load round trip)
    tr = Result.load(out / "abrupt.nc")
    d = tr.data.sel(controller="P-PI")
    after = d["time_s"] >= tr.data.attrs["transient_s"]
    e = float(np.nanmax(np.abs(d["error"].where(after, drop=True)))) * 1e6
    assert e == pytest.approx(summary["abrupt"]["P-PI"]["max_error_um"], rel=1e-9)
    # every design at the nominal point is closed-loop stable
    assert all(v["stable"] for v in summary["designs"].values())
