"""Tests of ``rotorlab diagnose`` (rotorlab.cli.diagnose) on recorded run-ups."""

import json

import numpy as np
import pytest
import typer
from typer.testing import CliRunner

from rotorlab.cli import diagnose
from rotorlab.diagnosis.signal_io import Recording, read_recording, write_recording

EXAMPLE = "src/rotorlab/data/example_runup_crack.npz"


@pytest.fixture(scope="module")
def app():
    a = typer.Typer()
    diagnose.register(a)

    @a.callback()
    def _cb():
        pass

    return a


def _invoke(app, *args):
    return CliRunner().invoke(app, ["diagnose", *map(str, args)])


def _example():
    from importlib.resources import files

    return read_recording(str(files("rotorlab.data").joinpath("example_runup_crack.npz")))


def test_help_has_example(app):
    r = _invoke(app, "--help")
    assert r.exit_code == 0 and "Example:" in r.output


def test_example_cracked_record(app, tmp_path):
    # The bundled example is a simulated 30 % crack (switching control, ball bearing, SNR
    # 30 dB); its criticals are estimated from the record's own 1X resonance peaks. Second
    # method: the DMSDM eigenfrequencies with the ball bearing linearised at its static load.
    from importlib.resources import files

    from rotorlab.diagnosis.crack import ball_bearing_criticals_hz, default_dmsdm_spec
    from rotorlab.rotor.bearing import BallBearingSpec

    ref = ball_bearing_criticals_hz(default_dmsdm_spec(), BallBearingSpec(
        inner_station="bearing2", outer_station="pedestal2"))

    path = files("rotorlab.data").joinpath("example_runup_crack.npz")
    r = _invoke(app, path, "--out", tmp_path / "o")
    assert r.exit_code == 0, r.output
    assert "CRACK DETECTED" in r.output
    s = json.loads((tmp_path / "o" / "summary.json").read_text())
    np.testing.assert_allclose(s["criticals_hz"], ref, atol=1.5)
    assert (tmp_path / "o" / "report.html").stat().st_size > 10_000


def test_healthy_record_and_tacho_path(app, tmp_path):
    # A simulated healthy rotor (other variations than the calibration set) is not flagged;
    # the same record read through a tachometer channel gives the same verdict.
    from rotorlab.diagnosis.crack import prepare_signal
    from rotorlab.diagnosis.crack_dataset import RunupCase, simulate_case

    res, _ = simulate_case(RunupCase(depth_ratio=0.0, support_scale=1.1, clearance=15e-6,
                                     unbalance_phase=1.0))
    t = res.data.time_s.values
    sp = res.data.spin_speed_hz.values
    y = prepare_signal(res.signal("disk1", "v"), 1000.0, snr_db=30.0, lowpass_hz=None, rng=3)
    write_recording(tmp_path / "h.csv", Recording(t, sp, {"disk1.v": y}))
    r = _invoke(app, tmp_path / "h.csv", "--criticals", "30.0,46.7")
    assert r.exit_code == 0, r.output
    assert "no crack detected" in r.output
    phase = 2 * np.pi * np.cumsum(sp) / 1000.0
    np.savez(tmp_path / "h_tacho.npz", time_s=t, tacho=np.cos(phase), disk1_v=y)
    r2 = _invoke(app, tmp_path / "h_tacho.npz", "--tacho", "tacho", "--channels", "disk1_v",
                 "--criticals", "30.0,46.7")
    assert r2.exit_code == 0, r2.output
    assert "no crack detected" in r2.output


def _bad(tmp_path, kind):
    rec = _example()
    t, sp, x = rec.time_s.copy(), rec.speed_hz.copy(), rec.channels["disk1.v"].copy()
    if kind == "nan":
        x[100] = np.nan
    elif kind == "nonmono":
        t[50], t[51] = t[51], t[50]
    elif kind == "slow":
        sp = sp * 0.3
    elif kind == "short":
        t, sp, x = t[:1500], sp[:1500], x[:1500]
    elif kind == "mismatch":
        x = x[:-10]
    p = tmp_path / f"{kind}.npz"
    np.savez(p, time_s=t, speed_hz=sp, **{"disk1.v": x})
    return p


@pytest.mark.parametrize("kind, match", [
    ("nan", "NaN/inf"), ("nonmono", "strictly increasing"),
    ("short", "at least 2 s"), ("mismatch", "lengths"),
])
def test_bad_input_exit_2(app, tmp_path, kind, match):
    r = _invoke(app, _bad(tmp_path, kind), "--criticals", "30,46.7")
    assert r.exit_code == 2
    lines = [ln for ln in r.output.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("error:") and match in lines[0]


def test_bad_criticals_and_rate(app, tmp_path):
    r = _invoke(app, EXAMPLE, "--criticals", "abc")
    assert r.exit_code == 2 and "--criticals" in r.output
    rec = _example()
    sl = slice(None, None, 5)  # 200 Hz: cannot resolve 3 x 46.7 Hz
    p = tmp_path / "lowrate.npz"
    np.savez(p, time_s=rec.time_s[sl], speed_hz=rec.speed_hz[sl],
             x=rec.channels["disk1.v"][sl])
    r = _invoke(app, p, "--criticals", "30,46.7")
    assert r.exit_code == 2 and "sample rate" in r.output


def test_slow_record_cannot_judge(app, tmp_path):
    # The speed never reaches region II (0.3 x the run-up): not a bad file but outside the
    # calibration: "cannot judge" with the reason and what to do, exit 0, nothing claimed.
    r = _invoke(app, _bad(tmp_path, "slow"), "--criticals", "30,46.7")
    assert r.exit_code == 0, r.output
    assert "verdict: cannot judge" in r.output
    assert "reason (speed_range)" in r.output and "to judge it:" in r.output
    assert "CRACK" not in r.output and "score" not in r.output


def test_verdict_explains_itself(app, tmp_path):
    # The bundled cracked example: the four features used are printed (no unused ones), the
    # driver is marked, the margin and the false-alarm rate with its interval are given.
    r = _invoke(app, EXAMPLE)
    assert r.exit_code == 0, r.output
    out = r.output
    assert "margin +" in out and "95 % CI" in out and "fresh healthy rotors" in out
    assert out.count("<- drove the verdict") == 1
    for name in ("x2c1", "x2c2", "x3c1", "x3c2"):
        assert f"  {name} (" in out
    assert "crit1_over_1x" not in out and "order2_over_1x" not in out


def test_rpm_read_as_hz_says_so_and_rpm_unit_judges(app, tmp_path):
    # Issue 11: a speed column in rpm read as Hz was reported as a sample-rate problem.
    # Reference: the bundled example's speed x 60 is the same run-up in rpm.
    rec = _example()
    p = tmp_path / "rpm.npz"
    np.savez(p, time_s=rec.time_s, speed_hz=rec.speed_hz * 60.0, **{"disk1.v": rec.channels["disk1.v"]})
    r = _invoke(app, p)
    assert r.exit_code == 0, r.output
    assert "verdict: cannot judge" in r.output and "--speed-unit rpm" in r.output
    assert "sample rate" not in r.output
    r2 = _invoke(app, p, "--speed-unit", "rpm")
    assert r2.exit_code == 0 and "verdict: CRACK DETECTED" in r2.output, r2.output
