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
    assert html.count("<img") >= 5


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
