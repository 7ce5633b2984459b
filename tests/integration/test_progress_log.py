"""Long work is not silent (issue 16): one log line per stage, on stderr and in a log file;
Ctrl-C messages say what is kept, and only where something is.

References: the lines the stages must write (their names and "done in"), the files that
must (not) exist after an interruption.
"""

from __future__ import annotations

import logging

from typer.testing import CliRunner

from rotorlab.cli.main import app
from rotorlab.core.progress import stage


def _fake_chapters(monkeypatch, chapters):
    import rotorlab.cases.base as base

    monkeypatch.setattr(base, "CHAPTERS", {k: f"x:{k}" for k in chapters})
    monkeypatch.setattr(base, "load_chapter", lambda name: chapters[name])


def test_reproduce_logs_every_chapter_and_stage_with_elapsed_time(tmp_path, monkeypatch):
    from rotorlab.cases.base import CaseOutput

    def chapter(outdir, quick=False):
        with stage("fake: simulations", logging.getLogger("rotorlab.cases.fake")):
            pass
        return CaseOutput("chapter3")

    _fake_chapters(monkeypatch, {"chapter3": chapter})
    out = tmp_path / "o"
    res = CliRunner().invoke(app, ["reproduce", "--out", str(out)])
    assert res.exit_code == 0, res.output
    log = (out / "reproduce.log").read_text(encoding="utf-8").splitlines()
    assert [ln.split(" ", 1)[1] for ln in log[:3]] == [
        "[reproduce] chapter3 ... (fresh)", "fake: simulations ...", "fake: simulations done in 0.0 s"]
    assert log[3].endswith("s") and "[reproduce] chapter3 done in" in log[3]
    assert "fake: simulations done in" in res.output  # the same lines on stderr
    # the handlers are gone after the command: nothing printed by later library calls
    assert not [h for h in logging.getLogger("rotorlab").handlers
                if getattr(h, "_rotorlab_cli", False)]


def test_ctrl_c_in_reproduce_names_the_finished_chapters(tmp_path, monkeypatch):
    from rotorlab.cases.base import CaseOutput

    def ok(outdir, quick=False):
        return CaseOutput("chapter3")

    def interrupted(outdir, quick=False):
        raise KeyboardInterrupt

    _fake_chapters(monkeypatch, {"chapter3": ok, "chapter4": interrupted})
    out = tmp_path / "o"
    res = CliRunner().invoke(app, ["reproduce", "--out", str(out)])
    assert res.exit_code == 130
    err = [ln for ln in res.output.splitlines() if ln.startswith("error:")]
    assert len(err) == 1 and "chapters finished before chapter4: chapter3" in err[0]
    assert not (out / "summary.json").exists()


def test_ctrl_c_in_a_sweep_names_the_store_and_how_to_resume(tmp_path, monkeypatch):
    import rotorlab.sweep.engine as engine

    cfg = tmp_path / "s.toml"
    cfg.write_text('[sweep]\nanalysis = "demo.oscillator"\n[base.oscillator]\nstiffness = 1e4\n'
                   'frequency = "5 Hz"\n[sweep.grid]\n"oscillator.stiffness" = [1e4, 2e4]\n',
                   encoding="utf-8")
    out = tmp_path / "out"

    def interrupted(*a, **k):
        # the engine has made its store and written one finished batch
        (out / "store" / "batches").mkdir(parents=True)
        (out / "store" / "batches" / "batch-000001.nc").write_bytes(b"")
        raise KeyboardInterrupt

    monkeypatch.setattr(engine, "run_sweep", interrupted)
    res = CliRunner().invoke(app, ["sweep", str(cfg), "--out", str(out)])
    assert res.exit_code == 130
    err = [ln for ln in res.output.splitlines() if ln.startswith("error:")]
    assert err == [f"error: interrupted; the finished points are kept in {out / 'store'}; "
                   "run the same command again to resume."]


def test_ctrl_c_before_any_store_says_nothing_was_written(tmp_path, monkeypatch):
    import rotorlab.sweep.engine as engine

    cfg = tmp_path / "s.toml"
    cfg.write_text('[sweep]\nanalysis = "demo.oscillator"\n[base.oscillator]\nstiffness = 1e4\n'
                   'frequency = "5 Hz"\n[sweep.grid]\n"oscillator.stiffness" = [1e4, 2e4]\n',
                   encoding="utf-8")

    def interrupted(*a, **k):
        raise KeyboardInterrupt

    monkeypatch.setattr(engine, "run_sweep", interrupted)
    res = CliRunner().invoke(app, ["sweep", str(cfg), "--out", str(tmp_path / "out")])
    assert res.exit_code == 130
    assert "error: interrupted; nothing was written." in res.output
