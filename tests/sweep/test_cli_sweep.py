"""`rotorlab sweep`: outputs, resume, inline base, zipped axes, clean input errors (exit 2)."""

import json

import numpy as np
from typer.testing import CliRunner

from rotorlab.cli.main import app
from rotorlab.sweep.engine import SweepResult

BASE = """
[oscillator]
mass = 1.0
stiffness = 1.0e4
damping_ratio = 0.05
force = 2.0
frequency = "10 Hz"
"""

SWEEP = """
[sweep]
analysis = "demo.oscillator"
base = "base.toml"
[sweep.grid]
"oscillator.frequency" = ["5 Hz", "10 Hz", "15 Hz", "1200 rpm"]
"oscillator.damping_ratio" = [0.02, 0.2, 0.5]
"""


def _write(tmp_path, sweep=SWEEP, base=BASE):
    (tmp_path / "base.toml").write_text(base)
    cfg = tmp_path / "sweep.toml"
    cfg.write_text(sweep)
    return cfg


def _run(*args):
    return CliRunner().invoke(app, ["sweep", *map(str, args)])


def test_sweep_writes_store_data_summary_and_report(tmp_path):
    cfg = _write(tmp_path)
    out = tmp_path / "out"
    r = _run(cfg, "--out", out, "--workers", "2")
    assert r.exit_code == 0, r.output
    for name in ("store/manifest.json", "sweep.nc", "summary.json", "report.html"):
        assert (out / name).exists(), name
    summary = json.loads((out / "summary.json").read_text())
    assert (summary["n_points"], summary["n_ok"], summary["n_failed"]) == (12, 12, 0)
    assert summary["points_per_s"] > 0 and summary["analysis"] == "demo.oscillator"
    ds = SweepResult.load(out / "sweep.nc").data
    # reference: X = (F/k) / sqrt((1 - r^2)^2 + (2 zeta r)^2), wn = 100 rad/s
    f = np.array([5.0, 10.0, 15.0, 20.0])  # 1200 rpm = 20 Hz
    np.testing.assert_allclose(ds["oscillator.frequency"].values[:3], f[:3])
    r_ = 2 * np.pi * f / 100.0
    amp = 2.0e-4 / np.hypot(1 - r_**2, 2 * 0.2 * r_)
    np.testing.assert_allclose(ds["amplitude_m"].sel({"oscillator.damping_ratio": 0.2}).values,
                               amp, rtol=1e-12)
    html = (out / "report.html").read_text()
    # the metrics figure is embedded (interactive plotly copy, or a PNG)
    assert "report-figure" in html and "Failed points" not in html


def test_a_bad_grid_value_is_one_error_and_nothing_runs(tmp_path):
    """Issue 16: a wrong value in the grid is one clear error (exit 2), not N failed points."""
    cfg = _write(tmp_path, sweep=SWEEP.replace("0.5]", "-1.0]"))
    out = tmp_path / "out"
    r = _run(cfg, "--out", out, "--workers", "2")
    assert r.exit_code == 2
    lines = [ln for ln in r.output.splitlines() if ln.startswith("error:")]
    assert len(lines) == 1 and "oscillator.damping_ratio = -1.0" in lines[0]
    assert "Fix:" in lines[0] and not (out / "store").exists()


def test_failed_points_exit_1_and_say_how_many_and_why(tmp_path):
    """Issue 16: points failing at run time make the command fail loudly (exit 1) with the
    count and the distinct errors, in the output, summary.json and the report."""
    sweep = """
[sweep]
analysis = "demo.sleep"
[sweep.grid]
"demo.x" = [1.0, 2.0, 3.0, 4.0, 5.0]
[base.demo]
x = 0.0
fail_above = 3.0
"""
    out = tmp_path / "out"
    r = _run(_write(tmp_path, sweep=sweep), "--out", out, "--workers", "1")
    assert r.exit_code == 1
    assert "2 of 5 sweep points failed" in r.output and "fail_above" in r.output
    summary = json.loads((out / "summary.json").read_text())
    assert summary["n_failed"] == 2 and len(summary["failed_errors"]) == 2
    assert {e["count"] for e in summary["failed_errors"]} == {1}
    html = (out / "report.html").read_text()
    assert "Failed points" in html and "--retry-failed" in html


def test_rerun_resumes_and_no_resume_starts_over(tmp_path):
    cfg = _write(tmp_path)
    out = tmp_path / "out"
    assert _run(cfg, "--out", out, "--workers", "1").exit_code == 0
    r = _run(cfg, "--out", out, "--workers", "1")
    assert r.exit_code == 0
    assert json.loads((out / "summary.json").read_text())["points_computed"] == 0
    r = _run(cfg, "--out", out, "--workers", "1", "--no-resume", "--batch-size", "3")
    s = json.loads((out / "summary.json").read_text())
    assert r.exit_code == 0 and s["points_computed"] == 12 and s["tasks"] == 4


def test_changed_grid_needs_force(tmp_path):
    cfg = _write(tmp_path)
    out = tmp_path / "out"
    assert _run(cfg, "--out", out, "--workers", "1").exit_code == 0
    cfg.write_text(SWEEP.replace('"1200 rpm"', '"1200 rpm", "25 Hz"'))
    r = _run(cfg, "--out", out, "--workers", "1")
    assert r.exit_code == 2 and "--force" in r.output
    r = _run(cfg, "--out", out, "--workers", "1", "--force")
    assert r.exit_code == 0
    s = json.loads((out / "summary.json").read_text())
    assert s["n_points"] == 15 and s["points_computed"] == 3  # only the new column


def test_inline_base_and_zip(tmp_path):
    sweep = """
[sweep]
analysis = "demo.oscillator"
zip = ["oscillator.frequency", "oscillator.force"]
[sweep.grid]
"oscillator.frequency" = [1.0, 2.0, 3.0]
"oscillator.force" = ["1 N", "2 N", "3 N"]
"oscillator.damping_ratio" = [0.1, 0.2]
[base.oscillator]
frequency = 1.0
force = 1.0
damping_ratio = 0.1
"""
    cfg = _write(tmp_path, sweep=sweep)
    r = _run(cfg, "--out", tmp_path / "o", "--workers", "1")
    assert r.exit_code == 0, r.output
    ds = SweepResult.load(tmp_path / "o" / "sweep.nc").data
    assert ds["amplitude_m"].dims == ("oscillator.frequency", "oscillator.damping_ratio")
    np.testing.assert_array_equal(ds["oscillator.force"].values, [1.0, 2.0, 3.0])


def test_bad_grid_path_exits_2_naming_the_path(tmp_path):
    cfg = _write(tmp_path, sweep=SWEEP.replace('"oscillator.damping_ratio"',
                                               '"oscillator.damping"'))
    r = _run(cfg, "--out", tmp_path / "o")
    assert r.exit_code == 2
    assert "'oscillator.damping'" in r.output and "oscillator.damping_ratio" in r.output
    assert not (tmp_path / "o" / "summary.json").exists()


def test_config_errors_exit_2(tmp_path):
    r = _run(_write(tmp_path, sweep=SWEEP.replace("demo.oscillator", "demo.oscilator")),
             "--out", tmp_path / "o")
    assert r.exit_code == 2 and "did you mean 'demo.oscillator'" in r.output
    r = _run(_write(tmp_path, sweep=SWEEP.replace("base =", "bse =")), "--out", tmp_path / "o")
    assert r.exit_code == 2 and "did you mean 'base'" in r.output
    r = _run(_write(tmp_path, sweep=SWEEP.replace("base.toml", "no.toml")),
             "--out", tmp_path / "o")
    assert r.exit_code == 2 and "no.toml" in r.output
    r = _run(_write(tmp_path, sweep=SWEEP.replace('"oscillator.frequency" = [',
                                                  '"oscillator.frequency" = ["5 Hz",')),
             "--out", tmp_path / "o")
    assert r.exit_code == 2 and "unique" in r.output
    r = _run(tmp_path / "missing.toml", "--out", tmp_path / "o")
    assert r.exit_code == 2 and "must exist" in r.output


def test_help_has_an_example():
    r = CliRunner().invoke(app, ["sweep", "--help"])
    assert r.exit_code == 0 and "rotorlab sweep" in r.output and "--scheduler" in r.output
