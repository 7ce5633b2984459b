"""CLI test of ``rotorlab avc`` (a short configuration, --quick)."""

import json

import typer
from typer.testing import CliRunner

from rotorlab.cli import avc as avc_cli
from rotorlab.core.result import Result

SHORT = """
[avc]
fs_hz = 200.0
speed_hz = 20.0
ramp_to_hz = 21.0
ramp_start_s = 2.0
ramp_end_s = 3.0
t_end_s = 6.0
dk_iterations = 0
grid_points = 2

[avc.plant]
n_modes = 3
"""


def _app():
    app = typer.Typer()
    avc_cli.register(app)

    @app.command("noop")
    def _noop():  # a second command keeps typer's sub-command dispatch
        pass

    return app


def test_avc_cli_writes_outputs(tmp_path):
    cfg = tmp_path / "avc.toml"
    cfg.write_text(SHORT)
    out = tmp_path / "out"
    res = CliRunner().invoke(_app(), ["avc", str(cfg), "--out", str(out), "--quick"])
    assert res.exit_code == 0, res.output
    s = json.loads((out / "summary.json").read_text())
    assert set(s["goals"]) >= {"robust_stability", "ramp_peak_50_percent"}
    assert (out / "report.html").stat().st_size > 10_000
    fr = Result.load(out / "frequency.nc")
    # round trip: the saved open-loop disk-1 peak equals the summary's (independent path)
    assert abs(1e6 * float(fr.data["amplitude"].sel(case="open loop", channel="disk1").max())
               - s["mu_vs_derivative"]["peak_disk1_um"]["open loop"]) < 1e-6
    for name in ("ramp.nc", "control_spectrum.nc"):
        assert (out / name).exists()


def test_avc_cli_bad_config_is_one_line_error(tmp_path):
    cfg = tmp_path / "bad.toml"
    cfg.write_text(SHORT.replace("fs_hz = 200.0", "fs_hz = 100.0"))
    res = CliRunner().invoke(_app(), ["avc", str(cfg), "--out", str(tmp_path / "o")])
    assert res.exit_code == 2
    assert "fs_hz" in res.output
    assert not (tmp_path / "o").exists()
