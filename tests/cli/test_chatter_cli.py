"""``rotorlab chatter`` end to end: bundled chapter-9 example, bad inputs, saved data, CNN."""

from __future__ import annotations

import json
import sys

import numpy as np
import pytest
import typer
from typer.testing import CliRunner

from rotorlab.cli import chatter
from rotorlab.data import path as data_path
from rotorlab.machining.milling_sim import MillingSimResult, floquet_label
from rotorlab.machining.spec import MillingSpec

runner = CliRunner()

SMALL = """
[milling]

[cut]
speeds_rpm = ["2125 rpm"]
depths = ["1 mm"]
duration = "0.6 s"
"""


@pytest.fixture(scope="module")
def app():
    a = typer.Typer(pretty_exceptions_enable=False)
    chatter.register(a)

    @a.command("noop")
    def _noop():  # a second command keeps typer in multi-command mode
        pass

    return a


@pytest.fixture(scope="module")
def bundled(app, tmp_path_factory):
    out = tmp_path_factory.mktemp("chatter") / "out"
    res = runner.invoke(app, ["chatter", str(data_path("chatter_chapter9.toml")), "--out", str(out)])
    assert res.exit_code == 0, res.output
    return out, json.loads((out / "summary.json").read_text()), res


def test_bundled_example_verdicts_equal_floquet(bundled):
    # Reference: floquet_label evaluated here on the chapter-9 spec (MillingSpec defaults) at
    # the three 4 mm speeds of the example (the config's own values are not used).
    out, s, res = bundled
    spec = MillingSpec()
    expected = {n: floquet_label(spec, n, 4e-3) for n in (2075.0, 2125.0, 2225.0)}
    got = {e["speed_rpm"]: e for e in s["cuts"]}
    assert sorted(got) == sorted(expected)
    for n, lab in expected.items():
        assert got[n]["depth_m"] == pytest.approx(4e-3, rel=1e-12)
        assert got[n]["verdict"] == lab["label"]
        assert got[n]["floquet"]["modulus"] == pytest.approx(lab["modulus"], rel=1e-9)
        assert got[n]["chatter"] == (lab["label"] != "stable")
    assert any(e["chatter"] for e in s["cuts"]) and not all(e["chatter"] for e in s["cuts"])
    for f in ("summary.json", "report.html", *(e["file"] for e in s["cuts"])):
        assert (out / f).is_file()
    assert "rpm, 4 mm:" in res.output


def test_regulated_speed_is_floquet_stable_by_spectral_method(bundled):
    # Second method: spectral collocation multipliers of eq 9.14 (rotorlab.stability.lobes),
    # while the CLI's verdicts use first-order semi-discretization.
    from rotorlab.machining.milling import milling_model
    from rotorlab.stability.lobes import multipliers

    out, s, _ = bundled
    regs = s["regulation"]
    chattering = [e for e in s["cuts"] if e["chatter"]]
    assert len(regs) == len(chattering) >= 1
    model = milling_model(MillingSpec())
    for r in regs:
        assert r["moved"] and r["new_speed_floquet"] == "stable"
        mu = multipliers(model, r["new_speed_rpm"], r["depth_m"], method="spectral")
        assert abs(mu[0]) < 1.0
        assert r["suppressed"] and r["verdict_after"] == "stable"
        assert abs(r["new_speed_rpm"] - r["speed_rpm"]) <= 0.3 * r["speed_rpm"] + 1e-9
        assert (out / r["file"]).is_file()


def test_saved_simulations_reproduce_the_summary(bundled):
    # Reference: the summary written by the run; recomputed from the reloaded netCDF.
    out, s, _ = bundled
    for e in s["cuts"]:
        r = MillingSimResult.load(out / e["file"])
        assert isinstance(r, MillingSimResult)
        assert r.spec == MillingSpec()
        again = r.summary()
        for k, v in e["simulation"].items():
            if isinstance(v, float):
                assert again[k] == pytest.approx(v, rel=1e-12, abs=1e-15), k
            else:
                assert again[k] == v, k


def _write(tmp_path, text):
    p = tmp_path / "c.toml"
    p.write_text(text)
    return p


@pytest.mark.parametrize("text, needle", [
    (SMALL.replace("depths =", "depth ="), "did you mean 'depths'"),
    (SMALL.replace('["1 mm"]', '["-1 mm"]'), "depths"),
    (SMALL.replace('["2125 rpm"]', '["4 mm"]'), "speeds_rpm"),
    ("[milling]\n", "[cut]"),
    (SMALL.replace("[milling]", "[miling]"), "did you mean [milling]"),
    (SMALL + "\n[regulate]\nmargn = 0.1\n", "did you mean 'margin'"),
])
def test_bad_input_exits_2_with_one_message(app, tmp_path, text, needle):
    out = tmp_path / "out"
    res = runner.invoke(app, ["chatter", str(_write(tmp_path, text)), "--out", str(out)])
    assert res.exit_code == 2, res.output
    assert res.stderr.startswith("error: ") and res.stderr.count("error: ") == 1
    assert needle in res.stderr
    assert "Traceback" not in res.output
    assert res.exception is None or isinstance(res.exception, SystemExit)
    assert not out.exists()
    assert not list(tmp_path.glob(".rotorlab-stage-*"))


def test_cnn_without_torch_says_how_to_install(app, tmp_path, monkeypatch):
    monkeypatch.setitem(sys.modules, "torch", None)  # makes `import torch` raise ImportError
    out = tmp_path / "out"
    cfg = _write(tmp_path, SMALL + "\n[cnn]\nenabled = true\ntransient = \"0.2 s\"\n")
    res = runner.invoke(app, ["chatter", str(cfg), "--out", str(out)])
    assert res.exit_code == 2, res.output
    assert "pip install" in res.stderr and ".[ml]" in res.stderr
    assert not out.exists()


def test_help_has_an_example(app):
    res = runner.invoke(app, ["chatter", "--help"])
    assert res.exit_code == 0 and "Example:" in res.output and "chatter_chapter9.toml" in res.output


def test_cnn_trains_and_reports_held_out_confusion(app, tmp_path):
    # Reference: the labels are the signal classes; 0.1 mm is far below the lobe minimum
    # (0.26 mm, rotorlab.stability.lobes) so those points are stable, 2225 rpm / 4 mm is deep in
    # chatter (|mu| > 1.1); the confusion matrix counts those labels and its trace is the accuracy.
    pytest.importorskip("torch")
    cfg = _write(tmp_path, SMALL + """
[cnn]
image = "locus"
depths = ["0.1 mm", "4 mm"]
speeds_rpm = [2000, 2075, 2225, 2300]
epochs = 2
size = 16
test_fraction = 0.5
transient = "0.2 s"
""")
    out = tmp_path / "out"
    res = runner.invoke(app, ["chatter", str(cfg), "--out", str(out)])
    assert res.exit_code == 0, res.output
    c = json.loads((out / "summary.json").read_text())["cnn"]
    labels = [p["label"] for p in c["test_points"]]
    assert set(labels) <= {"stable", "period_two", "quasi_periodic"}
    for p in c["test_points"]:
        if p["depth_m"] < 0.2e-3:
            assert p["label"] == "stable"
        if p["speed_rpm"] == 2225.0 and p["depth_m"] == 4e-3:
            assert p["label"] != "stable"
    C = np.array(c["confusion"])
    assert C.sum() == c["n_test"] == len(labels) and c["n_train"] + c["n_test"] == 8
    assert C.sum(axis=1).tolist() == [labels.count(lab) for lab in c["labels"]]
    assert np.trace(C) / C.sum() == pytest.approx(c["test_accuracy"])
    assert "held-out accuracy" in res.output


def test_speeds_in_hz_are_converted_and_noise_is_seeded(app, tmp_path):
    # Reference: 35 Hz = 35 x 60 = 2100 rpm, 1.5 mm = 1.5e-3 m (arithmetic); the same seed gives
    # the same noisy indicators, another seed different ones.
    text = SMALL.replace('["2125 rpm"]', '["35 Hz"]').replace('["1 mm"]', '"1.5 mm"') + "snr_db = 25\n"
    runs = []
    for seed in (3, 3, 4):
        out = tmp_path / f"out{len(runs)}"
        res = runner.invoke(app, ["chatter", str(_write(tmp_path, text + f"seed = {seed}\n")), "--out", str(out)])
        assert res.exit_code == 0, res.output
        runs.append(json.loads((out / "summary.json").read_text())["cuts"][0])
    assert runs[0]["speed_rpm"] == 2100.0 and runs[0]["depth_m"] == 1.5e-3
    assert runs[0]["file"] == "cut_2100rpm_1.5mm.nc"
    assert runs[0]["indicators"] == runs[1]["indicators"]
    assert runs[0]["indicators"]["once_per_rev_spread"] != runs[2]["indicators"]["once_per_rev_spread"]
    assert runs[0]["simulation"] == runs[2]["simulation"]  # noise is on the measurement only
