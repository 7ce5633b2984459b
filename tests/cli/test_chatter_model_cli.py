"""``rotorlab chatter train | predict | monitor | regulate``: saved model, recorded signals, bad input.

References: signals simulated here with a known state (0.2 mm is below the lobe minimum of the
chapter-9 case, 0.26 mm by rotorlab.stability.lobes: stable; 2225 rpm / 4 mm has |mu| > 1.1:
chatter); the model file's own metadata; exit code 2 with one error line for bad input.
"""

from __future__ import annotations

import json
import zipfile

import numpy as np
import pytest
import typer
from typer.testing import CliRunner

from rotorlab.cli import chatter
from rotorlab.machining.milling_sim import MillingRun
from rotorlab.machining.spec import MillingSpec
from rotorlab.signal.stft import add_noise

runner = CliRunner()
pytest.importorskip("sklearn")


@pytest.fixture(scope="module")
def app():
    a = typer.Typer(pretty_exceptions_enable=False)
    chatter.register(a)

    @a.command("noop")
    def _noop():
        pass

    return a


@pytest.fixture(scope="module")
def model(app, tmp_path_factory):
    d = tmp_path_factory.mktemp("model")
    path = d / "m.zip"
    res = runner.invoke(app, ["chatter", "train", "--model", str(path), "--quick"])
    assert res.exit_code == 0, res.output
    assert "trained on 60 simulated points" in res.output
    return path


def _record(n, w_before, w_after, t_step, dur, seed):
    run = MillingRun(MillingSpec(), n, dur)
    run.advance(t_step, n, w_before)
    run.advance(dur - t_step, n, w_after)
    t, x, y = run.arrays()
    tt = np.arange(0, t[-1], 1 / 2000.0)
    rng = np.random.default_rng(seed)
    return add_noise(np.interp(tt, t, x), 20.0, rng), add_noise(np.interp(tt, t, y), 20.0, rng)


def test_model_file_is_versioned(model):
    from rotorlab import __version__

    with zipfile.ZipFile(model) as z:
        meta = json.loads(z.read("meta.json"))
    assert meta["rotorlab_version"] == __version__ and meta["format"] == 1
    assert meta["classes"] == ["stable", "period_two", "quasi_periodic"]
    assert meta["input"]["fs_hz"] == 2000.0 and meta["input"]["window_s"] == 1.0
    assert meta["spec"] == MillingSpec().to_dict()


def test_predict_npz_csv_wav(app, model, tmp_path):
    xs, ys = _record(2225.0, 0.2e-3, 0.2e-3, 1.0, 2.0, 1)
    xc, yc = _record(2225.0, 4e-3, 4e-3, 1.0, 2.0, 2)
    np.savez(tmp_path / "stable.npz", x=xs, y=ys, fs_hz=2000.0, speed_rpm=2225.0)
    t = np.arange(xc.size) / 2000.0
    np.savetxt(tmp_path / "chatter.csv", np.c_[t, xc, yc], delimiter=",", header="time_s,x,y", comments="")
    from scipy.io import wavfile

    sc = 0.9 / np.abs(np.r_[xc, yc]).max()
    wavfile.write(tmp_path / "chatter.wav", 2000, (np.c_[xc, yc] * sc * 32767).astype(np.int16))
    res = runner.invoke(app, ["chatter", "predict", str(model), str(tmp_path / "stable.npz"),
                              str(tmp_path / "chatter.csv"), str(tmp_path / "chatter.wav"), "--speed-rpm", "2225"])
    assert res.exit_code == 0, res.output
    lines = res.stdout.strip().splitlines()
    assert lines[0].startswith("stable.npz: stable")
    assert "CHATTER" in lines[1] and "CHATTER" in lines[2]


def test_monitor_reports_latency_after_a_depth_step(app, model, tmp_path):
    x, y = _record(2225.0, 0.2e-3, 3e-3, 2.5, 4.5, 3)
    np.savez(tmp_path / "step.npz", x=x, y=y, fs_hz=2000.0, speed_rpm=2225.0, onset_s=2.5)
    res = runner.invoke(app, ["chatter", "monitor", str(model), str(tmp_path / "step.npz"), "--start-s", "1.5"])
    assert res.exit_code == 0, res.output
    line = [ln for ln in res.stdout.splitlines() if ln.startswith("ALARM")][0]
    alarm = float(line.split()[2])
    assert 2.5 < alarm <= 4.5  # after the step (no false alarm in the steady stable cut), within the record
    assert "detection latency" in line and "ms per window (measured)" in line
    assert res.stdout.strip().splitlines()[-1] == "written: nothing (monitor only reads)"
    # the same alarm with a later stated onset is a false alarm, not a negative latency
    res = runner.invoke(app, ["chatter", "monitor", str(model), str(tmp_path / "step.npz"), "--start-s", "1.5",
                              "--onset-s", "4.0"])
    line = [ln for ln in res.stdout.splitlines() if ln.startswith("ALARM")][0]
    assert "FALSE ALARM" in line and "detection latency" not in line


def test_monitor_no_alarm_after_a_depth_step_into_a_stable_cut(app, model, tmp_path):
    # Reference: 2158 rpm is inside the 2125-2192 rpm pocket stable at 4.4 mm (chosen and Floquet-checked by
    # regulate_closed_loop), so 0.2 -> 3 mm is a stable cut; the step's decaying transient reads as chatter for
    # one window length, which the default confirmation (one window + one hop) must not alarm on.
    x, y = _record(2158.0, 0.2e-3, 3e-3, 2.5, 4.5, 7)
    np.savez(tmp_path / "stable_step.npz", x=x, y=y, fs_hz=2000.0, speed_rpm=2158.0, onset_s=2.5)
    res = runner.invoke(app, ["chatter", "monitor", str(model), str(tmp_path / "stable_step.npz"), "--start-s", "1.5"])
    assert res.exit_code == 0, res.output
    assert "no chatter alarm" in res.stdout
    res = runner.invoke(app, ["chatter", "monitor", str(model), str(tmp_path / "stable_step.npz"), "--start-s", "1.5",
                              "--confirm", "2"])
    alarm = [ln for ln in res.stdout.splitlines() if ln.startswith("ALARM")]
    assert alarm and float(alarm[0].split()[2]) < 3.5  # the transient alone alarms with a short confirmation


def test_train_and_predict_end_with_what_they_wrote(app, model, tmp_path):
    # train lists the model file (its real size on disk); predict writes nothing and says so
    res = runner.invoke(app, ["chatter", "train", "--model", str(tmp_path / "m.zip"), "--quick"])
    assert res.exit_code == 0, res.output
    out = res.stdout.strip().splitlines()
    assert out[-2] == "written:" and str(tmp_path / "m.zip") in out[-1]
    assert "no period_two point" in res.stderr  # the quick grid has no period-two point: said, not hidden
    x, y = _record(2225.0, 0.2e-3, 0.2e-3, 1.0, 2.0, 6)
    np.savez(tmp_path / "s.npz", x=x, y=y, fs_hz=2000.0, speed_rpm=2225.0)
    res = runner.invoke(app, ["chatter", "predict", str(model), str(tmp_path / "s.npz")])
    assert res.exit_code == 0 and res.stdout.strip().splitlines()[-1].startswith("written: nothing")


@pytest.mark.parametrize("case, needle", [
    ("version", "retrain it"),
    ("short", "at least one window"),
    ("slow_fs", "twice the tooth-passing"),
    ("no_speed", "--speed-rpm"),
    ("bad_ext", ".csv, .npz, .wav"),
    ("no_arrays", "arrays 'x' and 'y'"),
])
def test_bad_input_exit_2(app, model, tmp_path, case, needle):
    x, y = _record(2225.0, 0.2e-3, 0.2e-3, 0.5, 1.5, 4)
    m = model
    sig = tmp_path / "s.npz"
    np.savez(sig, x=x, y=y, fs_hz=2000.0, speed_rpm=2225.0)
    args = ["chatter", "predict", str(m), str(sig)]
    if case == "version":
        m2 = tmp_path / "old.zip"
        with zipfile.ZipFile(model) as z, zipfile.ZipFile(m2, "w") as o:
            meta = json.loads(z.read("meta.json"))
            meta["rotorlab_version"] = "0.0.1"
            o.writestr("meta.json", json.dumps(meta))
            o.writestr("model.pkl", z.read("model.pkl"))
        args[2] = str(m2)
    elif case == "short":
        np.savez(sig, x=x[:1000], y=y[:1000], fs_hz=2000.0, speed_rpm=2225.0)
    elif case == "slow_fs":
        np.savez(sig, x=x[::40], y=y[::40], fs_hz=50.0, speed_rpm=2225.0)
    elif case == "no_speed":
        np.savez(sig, x=x, y=y, fs_hz=2000.0)
    elif case == "bad_ext":
        (tmp_path / "s.txt").write_text("1,2\n")
        args[3] = str(tmp_path / "s.txt")
    elif case == "no_arrays":
        np.savez(sig, a=x)
    res = runner.invoke(app, args)
    assert res.exit_code == 2, res.output
    assert res.stderr.startswith("error: ") and res.stderr.count("error: ") == 1
    assert needle in res.stderr and "Traceback" not in res.output
    assert res.stderr.count("Fix:") == 1  # one message, not a message wrapped in another


def test_other_version_allowed_with_a_note(app, model, tmp_path):
    x, y = _record(2225.0, 0.2e-3, 0.2e-3, 1.0, 2.0, 5)
    np.savez(tmp_path / "s.npz", x=x, y=y, fs_hz=2000.0, speed_rpm=2225.0)
    m2 = tmp_path / "old.zip"
    with zipfile.ZipFile(model) as z, zipfile.ZipFile(m2, "w") as o:
        meta = json.loads(z.read("meta.json"))
        meta["rotorlab_version"] = "0.0.1"
        o.writestr("meta.json", json.dumps(meta))
        o.writestr("model.pkl", z.read("model.pkl"))
    res = runner.invoke(app, ["chatter", "predict", str(m2), str(tmp_path / "s.npz"), "--allow-other-version"])
    assert res.exit_code == 0, res.output
    assert "trained with rotorlab 0.0.1" in res.stderr
    # a speed outside the training grid (quick grid: 1500-2732 rpm) is classified with a note
    x, y = _record(3000.0, 0.2e-3, 0.2e-3, 1.0, 2.0, 8)
    np.savez(tmp_path / "fast.npz", x=x, y=y, fs_hz=2000.0, speed_rpm=3000.0)
    res = runner.invoke(app, ["chatter", "predict", str(model), str(tmp_path / "fast.npz")])
    assert res.exit_code == 0 and "outside the training range 1500-2732 rpm" in res.stderr


def test_old_form_still_runs_the_study(app):
    res = runner.invoke(app, ["chatter", "--help"])
    assert res.exit_code == 0 and "train" in res.output and "monitor" in res.output


def test_regulate_prints_pocket_margin_and_why(app, tmp_path):
    # Reference: the chosen speed's Floquet multiplier (spectral) at 1.1 x the depth for fn x 1.01,
    # computed here independently of the CLI; the saved run carries the spindle speed history.
    from rotorlab.machining.milling import milling_model
    from rotorlab.machining.speed_regulation import RegulationRunResult, _scaled
    from rotorlab.stability.lobes import multipliers

    out = tmp_path / "reg"
    res = runner.invoke(app, ["chatter", "regulate", "--speed-rpm", "2225", "--depth-mm", "4", "--duration-s", "2.5",
                              "--out", str(out)])
    assert res.exit_code == 0, res.output
    assert "pocket" in res.stdout and "margin" in res.stdout and "why:" in res.stdout
    s = json.loads((out / "summary.json").read_text())
    assert s["suppressed"] and s["signal_class_end"] == "stable"
    mu = multipliers(milling_model(_scaled(MillingSpec(), 1.01)), s["final_speed_rpm"], 4.4e-3, method="spectral")
    assert abs(mu[0]) < 1.0
    r = RegulationRunResult.load(out / "regulation.nc")
    assert r.data["spindle_rpm"].values[-1] == pytest.approx(s["final_speed_rpm"])


def test_regulate_with_a_saved_model(app, model, tmp_path):
    # Reference: the saved model's 1 s window is longer than the loop's default 0.5 s; the loop must use it
    # (it used to stop with "at least one window of the model"). 2225 rpm / 4 mm chatters (|mu| > 1.1).
    out = tmp_path / "regm"
    res = runner.invoke(app, ["chatter", "regulate", "--speed-rpm", "2225", "--depth-mm", "4", "--model", str(model),
                              "--out", str(out)])
    assert res.exit_code == 0, res.output
    s = json.loads((out / "summary.json").read_text())
    assert s["detector"] == "ChatterModel" and s["detected"] and s["signal_class_end"] == "stable"
    assert s["events"][0]["t_s"] >= 1.1 - 1e-9  # the first model window starts after the entry transient
