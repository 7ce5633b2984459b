"""Tests of the ``rotorlab boring`` command and the bundled chapter-8 config."""

from __future__ import annotations

import json

import numpy as np
import pytest
import typer
from typer.testing import CliRunner

from rotorlab.cli import boring
from rotorlab.core.result import Result
from rotorlab.data import path as data_path


@pytest.fixture(scope="module")
def app():
    a = typer.Typer()
    boring.register(a)

    @a.command("noop")
    def _noop():  # a second command keeps typer in multi-command mode
        pass

    return a


@pytest.mark.parametrize("body, field", [
    ('[boring.process.ovality]\nmajor_radius = "99.9 mm"\nminor_radius = "100 mm"\n', "minor_radius"),
    ('[boring]\ndepth = "0.04 mm"\n[boring.process.eccentricity]\neccentricity = "0.05 mm"\n', "eccentricity"),
    ('[boring.fopd]\nlam_initial = 2.5\n', "lam_initial"),
    ('[boring]\nactuator_gap = "0.001 um"\n', "air gap"),
    ('[boring]\nspeeed_rpm = 600\n', "speeed_rpm"),
    ('[boring\n', "TOML"),
])
def test_bad_input_exits_2_with_one_message(app, tmp_path, body, field):
    cfg = tmp_path / "bad.toml"
    cfg.write_text(body)
    out = tmp_path / "out"
    r = CliRunner().invoke(app, ["boring", str(cfg), "--out", str(out)])
    assert r.exit_code == 2, r.output
    assert r.output.startswith("error:") and field in r.output
    assert len(r.output.strip().splitlines()) == 1
    assert not out.exists()


def test_bundled_config_holds_the_thesis_inputs():
    # Reference: thesis sec. 8.5.4 b and Table 8.1 (inputs, not results).
    from rotorlab.cases.chapter8 import load_spec

    s = load_spec(data_path("boring_chapter8.toml"))
    a = s.actuator_spec()
    assert (s.depth, s.feed, s.rb.depth, s.rb.feed) == pytest.approx((6e-4, 2e-5, 1.6e-3, 5e-6))
    assert (a.gap, a.area, a.turns, a.bias_current) == pytest.approx((1e-3, 1.6e-3, 500, 3.0))
    assert s.process.actuator_location == pytest.approx(0.06)


SMALL = """
[boring]
design_duration_s = 0.3
settle_time_s = 0.2
settle_fraction = 0.3
duration_s = 0.6
max_evaluations = 8
[boring.pd]
n_grid = 5
[boring.loop_shaping]
weight_gains = [1.5]
"""


@pytest.mark.slow
def test_quick_run_writes_consistent_outputs(app, tmp_path):
    cfg = tmp_path / "small.toml"
    cfg.write_text(SMALL)
    out = tmp_path / "out"
    r = CliRunner().invoke(app, ["boring", str(cfg), "--out", str(out), "--quick"])
    assert r.exit_code == 0, r.output
    summary = json.loads((out / "summary.json").read_text())
    for name in ("lobes", "sb_responses", "rb_responses"):
        assert (out / f"{name}.nc").is_file()
    # the saved responses reproduce the summary's peak forces (save/load round trip)
    resp = Result.load(out / "sb_responses.nc")
    for case in ("loop_shaping", "pd", "fopd"):
        peak = float(np.abs(resp.data["f_act_n"].sel(case=case)).max())
        assert peak == pytest.approx(summary["responses"][case]["peak_force_n"], rel=1e-9)
        assert summary["responses"][case]["stability"]["stable"]
