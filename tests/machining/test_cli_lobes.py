"""``rotorlab lobes`` end to end on small configs."""

import json

import numpy as np
import pytest
import xarray as xr
from typer.testing import CliRunner

from rotorlab.cli.main import app
from rotorlab.stability.benchmark_models import insperger_benchmark
from rotorlab.stability.lobes import lobes

runner = CliRunner()

MILL = """
[lobes]
speed_min_rpm = 10000
speed_max_rpm = 20000
n_speeds = 6
depth_max = "10 mm"
method = "semi1"
resolution = 30

[lobes.process]
process = "milling"
n_teeth = 2
mode = "down"
radial_immersion = 0.05
kt = 6e8
kn = 2e8
frequency_hz = 922.0
damping_ratio = 0.011
modal_mass = 0.03993
"""

TURN = """
[lobes]
speed_min_rpm = 2000
speed_max_rpm = 2400
n_speeds = 41
depth_max = "3 mm"
method = "tlusty"

[lobes.process]
process = "turning"

[lobes.sweep]
parameter = "tool_location"
values = ["150 mm", "300 mm"]
"""


def _open(path):
    return xr.open_dataset(path, engine="h5netcdf").load()


def test_cli_milling_matches_engine_on_benchmark(tmp_path):
    # Reference: the stability engine run directly on its own Insperger-Stepan benchmark.
    cfg = tmp_path / "mill.toml"
    cfg.write_text(MILL)
    res = runner.invoke(app, ["lobes", str(cfg), "--out", str(tmp_path / "out")])
    assert res.exit_code == 0, res.output
    ds = _open(tmp_path / "out" / "lobes.nc")
    ref = lobes(insperger_benchmark(0.05, "down"), np.linspace(10000, 20000, 6), 0.01,
                method="sd1", order=30)
    assert np.allclose(ds["critical_depth_m"].values[0], ref.data["min_depth_m"].values, rtol=1e-4,
                       equal_nan=True)
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert summary["min_critical_depth_m"] == pytest.approx(np.nanmin(ref.data["min_depth_m"]), rel=1e-4)
    assert "<img" in (tmp_path / "out" / "report.html").read_text()


def test_cli_turning_sweep_over_tool_location(tmp_path):
    # Reference: the speed-independent exact minimum (absolute_critical_depth) bounds each
    # lobe diagram from below and is reached within 2 % on a dense speed grid.
    from rotorlab.machining import build_model
    from rotorlab.machining.lobes import absolute_critical_depth
    from rotorlab.machining.spec import TurningSpec

    cfg = tmp_path / "turn.toml"
    cfg.write_text(TURN)
    res = runner.invoke(app, ["lobes", str(cfg), "--out", str(tmp_path / "out")])
    assert res.exit_code == 0, res.output
    ds = _open(tmp_path / "out" / "lobes.nc")
    assert ds["sweep"].values.tolist() == pytest.approx([0.15, 0.3])
    for i, x in enumerate([0.15, 0.3]):
        b_abs = absolute_critical_depth(build_model(TurningSpec(tool_location=x)))["depth_m"]
        row = ds["critical_depth_m"].values[i]
        assert np.nanmin(row) >= b_abs * (1 - 1e-3)
        assert np.nanmin(row) <= b_abs * 1.02
    assert (tmp_path / "out" / "sweep_store").is_dir()


def test_cli_bad_config_exits_2_with_one_message(tmp_path):
    cfg = tmp_path / "bad.toml"
    cfg.write_text(MILL.replace("modal_mass = 0.03993", "modal_mass = -1"))
    res = runner.invoke(app, ["lobes", str(cfg), "--out", str(tmp_path / "out")])
    assert res.exit_code == 2
    assert "modal_mass" in res.output
    assert not (tmp_path / "out" / "lobes.nc").exists()
    res = runner.invoke(app, ["lobes", str(cfg), "--method", "nope"])
    assert res.exit_code == 2


def test_cli_help_has_example():
    res = runner.invoke(app, ["lobes", "--help"])
    assert res.exit_code == 0 and "Example:" in res.output


def test_in_process_sweep_equals_sweep_engine(tmp_path):
    # Reference: the same sweep run through rotorlab.sweep (resumable store) and in-process.
    from rotorlab.machining.lobes import compute_lobes
    from rotorlab.machining.spec import LobesSpec

    spec = LobesSpec(process={"process": "turning"}, speed_min_rpm=1500, speed_max_rpm=2400,
                     n_speeds=31, depth_max=3e-3, method="tlusty",
                     sweep={"parameter": "pass_number", "values": [0, 5, 10]})
    a = compute_lobes(spec)
    b = compute_lobes(spec, store_dir=tmp_path / "store")
    assert a.data.attrs["sweep_engine"] == "in-process"
    assert b.data.attrs["sweep_engine"] == "rotorlab.sweep"
    assert np.allclose(a.data["critical_depth_m"], b.data["critical_depth_m"], equal_nan=True)
    s = a.summary()
    assert s["sweep_parameter"] == "pass_number" and len(s["per_value"]) == 3
    # later passes remove material: the shaft softens and the critical depth drops
    mins = [p["min_depth_m"] for p in s["per_value"]]
    assert mins[0] > mins[1] > mins[2]


# ---- issue 9: general modal structure, tap-test FRFs, outputs, bad input --------------------
M1, K1, C1, KF1 = 50.0, 2e7, 2000.0, 1e9

MODAL_TURN = """
[lobes]
speeds_rpm = {speeds}
depth_max = "50 mm"
method = "{method}"
pocket_depth = "{pocket}"

[lobes.process]
process = "modal"
operation = "turning"
kf = 1e9

[[lobes.process.modes]]
direction = "x"
frequency_hz = {fn}
damping_ratio = {zeta}
stiffness = "2e7 N/m"
"""


def _tangency(ratios, lobe):
    """Exact Tlusty-Tobias points of one mode: b = -1/(2 Kf Re G), w tau = 3 pi + 2 arg G + 2 pi k."""
    wn = np.sqrt(K1 / M1)
    z = C1 / (2 * np.sqrt(K1 * M1))
    w = wn * np.asarray(ratios)
    r = w / wn
    G = 1 / (K1 * (1 - r**2 + 2j * z * r))
    return 60 * w / (3 * np.pi + 2 * np.angle(G) + 2 * np.pi * lobe), -1 / (2 * KF1 * G.real), G


def _modal_cfg(tmp_path, method, speeds, pocket="5 mm"):
    wn = np.sqrt(K1 / M1)
    cfg = tmp_path / f"modal_{method}.toml"
    cfg.write_text(MODAL_TURN.format(speeds=[float(s) for s in speeds], method=method, pocket=pocket,
                                     fn=wn / (2 * np.pi), zeta=C1 / (2 * np.sqrt(K1 * M1))))
    return cfg


@pytest.mark.parametrize("method", ["spectral", "zoa"])
def test_modal_1dof_turning_matches_analytic_lobes(tmp_path, method):
    # Reference: the analytic Tlusty-Tobias tangency points of lobes 0-2 of the 1-DOF tool
    pts = [_tangency([1.02, 1.05, 1.1], k) for k in (0, 1, 2)]
    speeds = np.concatenate([p[0] for p in pts])
    b = np.concatenate([p[1] for p in pts])
    cfg = _modal_cfg(tmp_path, method, speeds)
    res = runner.invoke(app, ["lobes", str(cfg), "--out", str(tmp_path / "out")])
    assert res.exit_code == 0, res.output
    ds = _open(tmp_path / "out" / "lobes.nc")
    o = np.argsort(speeds)
    np.testing.assert_allclose(ds["critical_depth_m"].values[0], b[o], rtol=5e-3 if method == "zoa" else 1e-4)
    s = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert s["boundaries"]["n"] == speeds.size and s["boundaries"]["n_hopf"] == speeds.size
    assert s["boundaries"]["max_error_estimate"] <= 5e-3
    # chatter frequency of each boundary: the tangency frequency (Hz)
    f_ref = (np.sqrt(K1 / M1) * np.array([1.02, 1.05, 1.1] * 3) / (2 * np.pi))[o]
    np.testing.assert_allclose(ds["boundary_frequency_hz"].values[0, :, 0], f_ref, rtol=2e-3)
    rows = (tmp_path / "out" / "lobes.csv").read_text().splitlines()
    assert rows[0].startswith("sweep_value,speed [rpm],boundary,depth [m],type")
    assert len(rows) == speeds.size + 1
    # stable pockets at 5 mm: exactly the listed speeds whose analytic boundary is above 5 mm
    pockets = s["stable_pockets_rpm"]
    stable = np.sort(speeds)[b[o] > 5e-3]
    inside = [any(a <= n <= c for a, c in pockets) for n in np.sort(speeds)]
    assert np.sort(speeds)[inside].tolist() == stable.tolist()


def test_frf_csv_direct_and_fitted(tmp_path):
    # Reference: the analytic 1-DOF FRF written as a tap test; direct (zeroth-order) lobes
    # against the tangency points, and the modal fit against the true mode
    from rotorlab.stability.frf_io import write_frf_csv

    f = np.arange(40.0, 200.0, 0.25)
    wn = np.sqrt(K1 / M1)
    r = 2 * np.pi * f / wn
    z = C1 / (2 * np.sqrt(K1 * M1))
    write_frf_csv(tmp_path / "tap.csv", f, (1 / (K1 * (1 - r**2 + 2j * z * r)))[:, None], ("x",))
    n, b, _ = _tangency([1.03, 1.06], 1)
    for model, tol in (("direct", 3e-3), ("fit", 1e-3)):
        cfg = tmp_path / f"frf_{model}.toml"
        cfg.write_text(f"""
[lobes]
speeds_rpm = {n.tolist()}
depth_max = "50 mm"
method = "spectral"

[lobes.process]
process = "frf"
operation = "turning"
file = "tap.csv"
model = "{model}"
kf = 1e9
""")
        res = runner.invoke(app, ["lobes", str(cfg), "--out", str(tmp_path / model)])
        assert res.exit_code == 0, res.output
        ds = _open(tmp_path / model / "lobes.nc")
        np.testing.assert_allclose(ds["critical_depth_m"].values[0], b[np.argsort(n)], rtol=tol)
        s = json.loads((tmp_path / model / "summary.json").read_text())
        if model == "fit":
            fit = s["modal_fit"][0]
            assert fit["r2"] > 0.9999
            assert fit["fn_hz"][0] == pytest.approx(wn / (2 * np.pi), rel=1e-4)
            assert fit["zeta"][0] == pytest.approx(z, rel=1e-3)


@pytest.mark.parametrize("edit, word", [
    (("speeds_rpm = [", "speeds_rpm = [-100.0, "), "speeds_rpm"),
    (("method = ", "tolerance = 0\nmethod = "), "tolerance"),
    (("file = \"tap.csv\"", "file = \"missing.csv\""), "FRF file"),
    (("file = \"tap.csv\"", "file = \"dup.csv\""), "duplicate"),
    (("file = \"tap.csv\"", "file = \"nounit.csv\""), "unit"),
])
def test_bad_input_exits_2_with_one_error(tmp_path, edit, word):
    (tmp_path / "tap.csv").write_text("frequency [Hz], x_real [m/N], x_imag [m/N]\n1, 1e-7, -1e-7\n2, 1e-7, -1e-7\n")
    (tmp_path / "dup.csv").write_text("frequency [Hz], x_real [m/N], x_imag [m/N]\n1, 1e-7, -1e-7\n1, 1e-7, -1e-7\n")
    (tmp_path / "nounit.csv").write_text("frequency, x_real, x_imag\n1, 1e-7, -1e-7\n2, 1e-7, -1e-7\n")
    body = """
[lobes]
speeds_rpm = [1000.0, 2000.0]
depth_max = "5 mm"
method = "zoa"

[lobes.process]
process = "frf"
operation = "turning"
file = "tap.csv"
"""
    cfg = tmp_path / "bad.toml"
    cfg.write_text(body.replace(*edit))
    res = runner.invoke(app, ["lobes", str(cfg), "--out", str(tmp_path / "out")])
    assert res.exit_code == 2, res.output
    lines = [ln for ln in res.output.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("error:") and word in lines[0], res.output
    assert "Traceback" not in res.output
    assert not (tmp_path / "out" / "lobes.nc").exists()


def test_cli_tolerance_option_must_be_positive(tmp_path):
    cfg = tmp_path / "mill.toml"
    cfg.write_text(MILL)
    res = runner.invoke(app, ["lobes", str(cfg), "--out", str(tmp_path / "out"), "--tolerance", "0"])
    assert res.exit_code == 2 and "tolerance" in res.output
    assert not (tmp_path / "out").exists()


def test_fixed_resolution_step_method_writes_report_without_estimates(tmp_path):
    # A step method at a fixed resolution has no error estimate: the report must still be
    # written (regression: the boundary table multiplied a missing estimate). Reference: the
    # analytic Tlusty-Tobias tangency points (first-order SD at m = 60 within 3 %).
    pts = [_tangency([1.05], k) for k in (0, 1)]
    speeds = np.concatenate([p[0] for p in pts])
    b = np.concatenate([p[1] for p in pts])
    cfg = _modal_cfg(tmp_path, "spectral", speeds)
    res = runner.invoke(app, ["lobes", str(cfg), "--method", "semi1", "--resolution", "60",
                              "--out", str(tmp_path / "out")])
    assert res.exit_code == 0, res.output
    assert "written to" in res.output
    assert (tmp_path / "out" / "report.html").stat().st_size > 0
    ds = _open(tmp_path / "out" / "lobes.nc")
    o = np.argsort(speeds)
    np.testing.assert_allclose(ds["critical_depth_m"].values[0], b[o], rtol=3e-2)
