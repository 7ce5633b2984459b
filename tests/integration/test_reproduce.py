"""End-to-end: ``rotorlab reproduce --only chapter3 --quick`` from the command line.

References: the chirp's analytic speed law (0 -> 60 Hz in 15 s) for the saved run-up data,
and the peaks of a direct frequency-response computation (a second method) for the modal
frequencies reported in ``summary.json``.
"""

import json

import numpy as np
import pytest
from typer.testing import CliRunner

from rotorlab.cli.main import app
from rotorlab.core.result import Result


@pytest.fixture(scope="module")
def reproduced(tmp_path_factory):
    out = tmp_path_factory.mktemp("repro")
    res = CliRunner().invoke(app, ["reproduce", "--only", "chapter3", "--quick", "--out", str(out),
                                   "--validation-md", str(out / "validation_copy.md")])
    assert res.exit_code == 0, res.output
    return out


def test_outputs_written(reproduced):
    for name in ("report.html", "summary.json", "validation.md", "validation_copy.md",
                 "chapter3/campbell.nc", "chapter3/runup_ball_crack40.nc"):
        assert (reproduced / name).is_file(), name
    html = (reproduced / "report.html").read_text()
    # figures: PNG images or interactive plotly copies (issue 17)
    assert html.count("<figure") >= 5


def test_runup_data_follow_the_chirp(reproduced):
    r = Result.load(reproduced / "chapter3" / "runup_linear_crack10.nc")
    t = r.data.time_s.values
    np.testing.assert_allclose(r.data.spin_speed_hz.values, 60.0 * t / 15.0, atol=1e-9)
    assert r.spec is not None  # results carry the spec that produced them


def test_fe_frequencies_match_frf_peaks(reproduced):
    from importlib.resources import files

    from rotorlab.rotor.fe import build_fe_model
    from rotorlab.rotor.frf import frf
    from rotorlab.rotor.spec import RotorSpec

    summary = json.loads((reproduced / "summary.json").read_text())
    f_modal = summary["chapters"]["chapter3"]["fe_frequencies_hz"]
    spec = RotorSpec.from_toml(str(files("rotorlab.data").joinpath("chapter3_rotor.toml")),
                               section="rotor")
    freqs = np.arange(25.0, 55.0, 0.01)
    h = np.abs(frf(build_fe_model(spec), ["disk2.v"], ["disk2.v"], freqs).data["H"].values[:, 0, 0])
    peaks = freqs[1:-1][(h[1:-1] > h[:-2]) & (h[1:-1] > h[2:])]
    # Rayleigh damping shifts resonance peaks slightly below the undamped frequencies.
    for f in f_modal[:2]:
        assert np.min(np.abs(peaks - f)) < 0.02 * f


def test_machining_cases_run_and_report(tmp_path):
    """The machining case runner end to end (quick settings), and the chapter-8 bar rows.

    Reference: the boring bar's first natural frequency against the analytic Euler–Bernoulli
    cantilever value f1 = (1.8751^2 / 2 pi) sqrt(E I / (rho A L^4)) for the bar of chapter 8
    (0.6 m, 70 mm, steel), independent of the FE beam the case uses (the boring rows live in
    rotorlab.cases.chapter8 since issue 15).
    """
    import math

    from rotorlab.cases.chapter8 import model_rows

    res = CliRunner().invoke(app, ["reproduce", "--only", "machining", "--quick", "--out",
                                   str(tmp_path)])
    assert res.exit_code == 0, res.output
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert len(summary["chapters"]["machining"]["validation"]) >= 5
    rows = [r.__dict__ for r in model_rows(quick=True)]
    d, L, E, rho = 0.07, 0.6, 210e9, 7800.0
    f1 = 1.8751**2 / (2 * math.pi) * math.sqrt(E * (math.pi * d**4 / 64) / (rho * math.pi * d**2 / 4 * L**4))
    text = " ".join(r["ours"] for r in rows if "f1" in r["quantity"] or "frequenc" in r["quantity"])
    assert f"{f1:.1f}"[:4] in text, (f1, text)


def test_a_failing_chapter_exits_1_and_says_what_to_do(tmp_path, monkeypatch):
    """Issue 16: a failed chapter is named with its error and what to do (CLI, summary.json,
    report), its traceback kept in OUT/<chapter>/error.log; --validation-md is not rewritten
    with the chapter's rows missing. The failures are injected (a KeyError, as on the fresh
    machine, and a points-failed error)."""
    import rotorlab.cases.base as base
    from rotorlab.core.errors import PointsFailedError

    def broken(outdir, quick=False):
        raise KeyError("No variable named 'label'")

    def points(outdir, quick=False):
        raise PointsFailedError("The regime map: 24 of 24 sweep points failed. First distinct "
                                "errors: 24 x RuntimeError: boom. Fix: correct the cause.")

    monkeypatch.setattr(base, "CHAPTERS", {"chapter3": "x:y", "chapter4": "x:z"})
    monkeypatch.setattr(base, "load_chapter",
                        lambda name: {"chapter3": broken, "chapter4": points}[name])
    doc = tmp_path / "validation_doc.md"
    doc.write_text("old rows\n")
    res = CliRunner().invoke(app, ["reproduce", "--out", str(tmp_path / "o"),
                                   "--validation-md", str(doc)])
    assert res.exit_code == 1
    assert "2 of 2 chapters failed" in res.output and "chapter3 (internal error)" in res.output
    summary = json.loads((tmp_path / "o" / "summary.json").read_text())
    kinds = {f["chapter"]: f["kind"] for f in summary["failed"]}
    assert kinds == {"chapter3": "internal error", "chapter4": "simulations failed"}
    assert all(f["what_to_do"] for f in summary["failed"])
    assert "KeyError" in (tmp_path / "o" / "chapter3" / "error.log").read_text()
    html = (tmp_path / "o" / "report.html").read_text()
    assert "What to do" in html and "24 of 24 sweep points failed" in html
    assert doc.read_text() == "old rows\n"


# -- issue 17: a rerun reuses finished chapters; an interrupted chapter resumes its sweep -------
def _fake_chapters(monkeypatch, calls: dict, interrupt: dict | None = None):
    """Two fake chapters: 'chapter3' writes a file; 'chapter4' runs a 4-point demo sweep in
    its directory (and raises KeyboardInterrupt after the sweep while ``interrupt['on']``)."""
    import rotorlab.cases.base as base
    from rotorlab.cases.base import CaseOutput, ValidationRow
    from rotorlab.report import Report

    def ch3(outdir, quick=False):
        calls["chapter3"] = calls.get("chapter3", 0) + 1
        outdir.mkdir(parents=True, exist_ok=True)
        (outdir / "data.txt").write_text(f"quick={quick}")
        rep = Report("Chapter 3 (fake)")
        rep.section("Frequencies", "A computed value.")
        rep.table([{"mode": 1, "f_hz": 35.0}])
        return CaseOutput("chapter3", rows=[ValidationRow("Table 3.3", "f1 (Hz)", "35", "35.0",
                                                          "1 %", "agrees")],
                          report=rep, summary={"f1_hz": 35.0})

    def ch4(outdir, quick=False):
        from rotorlab.sweep import Grid, run_sweep

        calls["chapter4"] = calls.get("chapter4", 0) + 1
        log = outdir / "calls"
        log.mkdir(parents=True, exist_ok=True)
        res = run_sweep("demo.sleep", Grid({"demo.x": [1.0, 2.0, 3.0, 4.0]}), outdir / "store",
                        base={"demo": {"x": 0.0, "log_dir": str(log)}}, workers=1, progress=False)
        if interrupt and interrupt.get("on"):
            raise KeyboardInterrupt
        calls["points_computed"] = res.summary()["points_computed"]
        rep = Report("Chapter 4 (fake)")
        rep.text("Sweep done.")
        return CaseOutput("chapter4", rows=[ValidationRow("Fig. 4.1", "n", "4", "4", "exact",
                                                          "agrees")], report=rep,
                          summary={"n": 4})

    monkeypatch.setattr(base, "CHAPTERS", {"chapter3": "x:a", "chapter4": "x:b"})
    monkeypatch.setattr(base, "load_chapter", lambda name: {"chapter3": ch3, "chapter4": ch4}[name])


def _reproduce(out, *extra):
    return CliRunner().invoke(app, ["reproduce", "--out", str(out), *extra])


def test_rerun_reuses_finished_chapters_and_rebuilds_the_report(tmp_path, monkeypatch):
    """Reference: the first run's own outputs. A rerun computes nothing (call counts), says
    which chapters were reused, and writes the same report.html, validation table and
    validation rows from the stored chapters; --force recomputes both."""
    calls: dict = {}
    _fake_chapters(monkeypatch, calls)
    out = tmp_path / "o"
    first = _reproduce(out, "--validation-md", str(tmp_path / "v1.md"))
    assert first.exit_code == 0, first.output
    assert calls == {"chapter3": 1, "chapter4": 1, "points_computed": 4}
    html1 = (out / "report.html").read_text()
    rows1 = json.loads((out / "summary.json").read_text())["chapters"]
    second = _reproduce(out, "--validation-md", str(tmp_path / "v2.md"))
    assert second.exit_code == 0, second.output
    assert calls["chapter3"] == 1 and calls["chapter4"] == 1
    assert "reused: chapter3, chapter4" in second.stdout and "computed: none" in second.stdout
    assert (out / "report.html").read_text() == html1
    assert (tmp_path / "v2.md").read_text() == (tmp_path / "v1.md").read_text()
    rows2 = json.loads((out / "summary.json").read_text())["chapters"]
    assert [r["validation"] for r in rows2.values()] == [r["validation"] for r in rows1.values()]
    assert all(r["reused"] for r in rows2.values())
    tail = second.stdout[second.stdout.index(f"written to {out}/:"):].splitlines()[1:]
    assert tail and all(line.startswith("  ") for line in tail)  # what was written ends it
    forced = _reproduce(out, "--force")
    assert forced.exit_code == 0, forced.output
    assert calls["chapter3"] == 2 and calls["chapter4"] == 2
    assert calls["points_computed"] == 4  # --force also recomputes the sweep points
    assert "reused:" not in forced.stdout


def test_other_settings_or_changed_outputs_are_recomputed(tmp_path, monkeypatch):
    """A chapter is reused only with the same --quick, rotorlab version and bundled configs,
    and only if its files are unchanged."""
    import rotorlab
    from rotorlab.cases import resume

    calls: dict = {}
    _fake_chapters(monkeypatch, calls)
    out = tmp_path / "o"
    assert _reproduce(out, "--only", "chapter3").exit_code == 0
    assert _reproduce(out, "--only", "chapter3", "--quick").exit_code == 0
    assert calls["chapter3"] == 2 and (out / "chapter3" / "data.txt").read_text() == "quick=True"
    assert _reproduce(out, "--only", "chapter3", "--quick").exit_code == 0
    assert calls["chapter3"] == 2
    (out / "chapter3" / "data.txt").write_text("edited")
    assert _reproduce(out, "--only", "chapter3", "--quick").exit_code == 0
    assert calls["chapter3"] == 3
    monkeypatch.setattr(rotorlab, "__version__", "0.2.0")
    assert _reproduce(out, "--only", "chapter3", "--quick").exit_code == 0
    assert calls["chapter3"] == 4
    monkeypatch.setattr(resume, "bundled_config_hash", lambda: "another")
    res = _reproduce(out, "--only", "chapter3", "--quick")
    assert calls["chapter3"] == 5 and "computed: chapter3" in res.stdout


def test_an_interrupted_reproduce_resumes(tmp_path, monkeypatch):
    """Ctrl-C in chapter4 (after chapter3 finished and after chapter4's sweep): exit 130 with
    a message saying a rerun resumes; the rerun reuses chapter3 and computes none of
    chapter4's four sweep points again (counted by demo.sleep's call log)."""
    calls: dict = {}
    interrupt = {"on": True}
    _fake_chapters(monkeypatch, calls, interrupt)
    out = tmp_path / "o"
    res = _reproduce(out)
    assert res.exit_code == 130
    assert "reuses the finished chapters" in res.output
    assert not (out / "chapter4" / "chapter.json").exists()
    interrupt["on"] = False
    res = _reproduce(out)
    assert res.exit_code == 0, res.output
    assert calls["chapter3"] == 1 and calls["chapter4"] == 2
    assert calls["points_computed"] == 0
    assert len(list((out / "chapter4" / "calls").iterdir())) == 4
    assert "reused: chapter3 " in res.stdout and "computed: chapter4" in res.stdout


def test_start_chapter_keeps_or_clears_the_right_things(tmp_path):
    """A directory of an older rotorlab (no recorded settings) loses only its sweep stores and
    stale error.log; a directory started with the same settings keeps its stores (resume);
    one started with other settings is emptied."""
    from rotorlab.cases import resume

    d = tmp_path / "chapter4"
    (d / "store_map").mkdir(parents=True)
    (d / "store_map" / "manifest.json").write_text("{}")
    (d / "figure.png").write_bytes(b"png")
    (d / "error.log").write_text("old traceback")
    quick = resume.chapter_settings(True)
    assert "recorded settings" in resume.start_chapter(d, quick)
    assert not (d / "store_map").exists() and not (d / "error.log").exists()
    assert (d / "figure.png").exists()
    (d / "store_map").mkdir()
    assert resume.start_chapter(d, quick).startswith("resumed")
    assert (d / "store_map").is_dir()
    assert "emptied" in resume.start_chapter(d, resume.chapter_settings(False))
    assert not (d / "store_map").exists() and not (d / "figure.png").exists()
