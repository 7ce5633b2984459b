"""Tests of the ``rotorlab turning`` command and the bundled chapter-7 config."""

from __future__ import annotations

import pytest
import typer
from typer.testing import CliRunner

from rotorlab.cli import turning
from rotorlab.data import path as data_path


@pytest.fixture(scope="module")
def app():
    a = typer.Typer()
    turning.register(a)

    @a.command("noop")
    def _noop():  # a second command keeps typer in multi-command mode
        pass

    return a


def test_bundled_config_holds_the_thesis_inputs():
    # Reference: thesis sec. 7.5 and Table 7.1 (inputs, not results).
    from rotorlab.cases.chapter7 import load_spec

    s = load_spec()
    assert s.speed_rpm == 600.0 and s.feed == pytest.approx(1e-4) and s.design_depth == pytest.approx(2.5e-4)
    assert s.delay_s == pytest.approx(0.1)
    a = s.actuator.actuator()
    assert a.area == pytest.approx(2e-4) and a.gap == pytest.approx(3e-3) and a.turns == 500
    assert s.shaft.step_diameters == [0.035, 0.030, 0.025, 0.020, 0.015]


@pytest.mark.parametrize("body, match", [
    ('[turning]\nlocation_range = ["100 mm", "700 mm"]\n', "location_range"),
    ('[turning]\ndesign_depth = "400 um"\n', "stock"),
    ('[turning]\nnominal_pass = 11\n', "remaining radius"),
    ('[turning]\nspeed_rmp = 600\n', "speed_rmp"),
])
def test_bad_config_exit_2_one_error_line_nothing_written(app, tmp_path, body, match):
    cfg = tmp_path / "bad.toml"
    cfg.write_text(body, encoding="utf-8")
    out = tmp_path / "out"
    r = CliRunner().invoke(app, ["turning", str(cfg), "--out", str(out)])
    assert r.exit_code == 2
    lines = [ln for ln in r.output.splitlines() if ln.strip()]
    assert lines[0].startswith("error:") and match in r.output
    assert "Traceback" not in r.output
    assert not out.exists()


def test_help_has_an_example(app):
    r = CliRunner().invoke(app, ["turning", "--help"])
    assert r.exit_code == 0 and "Example: rotorlab turning" in r.output
    assert data_path("turning_chapter7.toml").exists()
