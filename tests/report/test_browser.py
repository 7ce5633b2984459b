"""Reports in a real browser: headless Chromium (Debian's package) driven by selenium.

Checks what a reader gets: no console errors, nothing fetched from outside the page, every
figure drawn (PNG decoded with a size; plotly div holding an SVG with its traces), every
chapter or section present; one screenshot per chapter is kept in ``$ROTORLAB_ARTIFACTS``
(``.ci/run`` sets it; otherwise a temporary directory). Skips with the reason when chromium,
chromedriver or selenium is missing. References: the chapters and figures that were put into
the page (counted from the Report calls, the command's ``summary.json`` and the HTML source).

``ROTORLAB_REPORT`` (paths separated by ``os.pathsep``) adds finished reports to check, e.g.
the ``rotorlab reproduce --quick`` report in ``.ci/run``: each must show one chapter section
per chapter in its ``summary.json`` (finished and failed).
"""

import dataclasses
import json
import os
from pathlib import Path

import numpy as np
import pytest

from rotorlab.report import Report
from rotorlab.report.browser import check_report, find_chromium
from rotorlab.report.figures import heatmap_figure, line_figure

pytest.importorskip("selenium", reason="selenium is not installed (pip install -e '.[test]')")
if find_chromium() is None:
    pytest.skip("no chromium/chromedriver on PATH (Debian: apt-get install -y chromium "
                "chromium-driver; .ci/run installs them)", allow_module_level=True)

DATA = Path(__file__).resolve().parents[2] / "src" / "rotorlab" / "data"


@pytest.fixture(scope="module")
def artifacts(tmp_path_factory):
    root = os.environ.get("ROTORLAB_ARTIFACTS")
    out = Path(root) / "browser" if root else tmp_path_factory.mktemp("browser")
    out.mkdir(parents=True, exist_ok=True)
    return out


def _assert_clean(check, html_text):
    assert check.problems() == [], "\n".join(check.problems())
    n_figures = html_text.count('class="report-figure"')
    assert len(check.figures) == n_figures
    assert all(f["ok"] for f in check.figures)


@pytest.mark.slow
def test_api_report_with_chapters_and_interactive_figures(tmp_path, artifacts):
    import matplotlib.pyplot as plt

    speeds = np.linspace(400.0, 2400.0, 101)
    book = Report("Browser check")
    book.text("Two chapters, a static and two interactive figures.")
    for key in ("chapter3", "chapter7"):
        ch = Report(f"{key} case")
        ch.section("Lobes", "* a bullet with ``code``\n* **bold**")
        ch.figure(line_figure(speeds, {"open loop": 1 + np.sin(speeds / 200)},
                              xlabel="spindle speed (rpm)", ylabel="critical depth (mm)"),
                  "Interactive lobes.")
        fig, ax = plt.subplots()
        ax.plot(speeds, np.cos(speeds / 300), label="x")
        ax.set(xlabel="spindle speed (rpm)", ylabel="x (um)")
        ax.legend()
        ch.figure(fig, "Static.")
        ch.figure(heatmap_figure(speeds[:20], speeds[:10], np.ones((10, 20)),
                                 xlabel="t (s)", ylabel="f (Hz)", zlabel="dB"), "Heat map.")
        ch.section("Validation table")
        ch.table([{"figure": "F1", "quantity": "q (mm)", "thesis": "1", "ours": "1.01",
                   "tolerance": "2 %", "status": "agrees", "why": ""}])
        book.extend(ch, key=key)
    page = book.write(tmp_path / "report.html")
    check = check_report(page, artifacts, prefix="api-", pdf=True)
    _assert_clean(check, page.read_text())
    assert [c["id"] for c in check.chapters] == ["chapter3", "chapter7"]
    assert [f["kind"] for f in check.figures] == ["plotly", "png", "plotly"] * 2
    assert len(check.screenshots) == 2 and all(Path(s).stat().st_size > 5000
                                               for s in check.screenshots)
    assert check.pdf_pages >= 3  # contents page + one page (at least) per chapter


@pytest.mark.slow
def test_per_command_report_lobes(tmp_path, artifacts):
    """``rotorlab lobes`` on the bundled chapter-7 turning config (about 1 s after imports)."""
    from typer.testing import CliRunner

    from rotorlab.cli.main import app

    out = tmp_path / "lobes"
    res = CliRunner().invoke(app, ["lobes", str(DATA / "lobes_turning_ch7.toml"), "--out",
                                   str(out)])
    assert res.exit_code == 0, res.output
    page = out / "report.html"
    check = check_report(page, artifacts, prefix="lobes-")
    _assert_clean(check, page.read_text())
    assert len(check.figures) >= 1
    source = page.read_text()
    assert len(check.sections) == source.count('<section class="section"') >= 1
    assert check.sections[0]["title"] == "Lobes"
    assert len(check.screenshots) == len(check.sections)


def _given_reports():
    value = os.environ.get("ROTORLAB_REPORT", "")
    return [p for p in value.split(os.pathsep) if p]


@pytest.mark.slow
@pytest.mark.skipif(not _given_reports(), reason="no ROTORLAB_REPORT given (.ci/run sets it to "
                    "the `rotorlab reproduce --quick` report)")
@pytest.mark.parametrize("index", range(max(1, len(_given_reports()))))
def test_given_report(index, artifacts):
    page = Path(_given_reports()[index])
    check = check_report(page, artifacts, prefix=f"{page.parent.name}-", pdf=True)
    _assert_clean(check, page.read_text(encoding="utf-8"))
    summary_file = page.parent / "summary.json"
    if summary_file.is_file():
        summary = json.loads(summary_file.read_text())
        if "chapters" in summary:  # reproduce: every finished and failed chapter shown
            failed = {f["chapter"] for f in summary.get("failed", [])}
            shown = [s for s in check.sections if s["kind"] == "chapter" or s["title"] in failed]
            assert len(shown) == len(summary["chapters"]) + len(failed), check.sections
    assert len(check.screenshots) == len(check.chapters or check.sections)
    (artifacts / f"{page.parent.name}-check.json").write_text(json.dumps(
        dataclasses.asdict(check), indent=1), encoding="utf-8")
    print(f"{page}: {len(check.figures)} figures, {len(check.chapters)} chapters, "
          f"{check.pdf_pages} PDF pages; screenshots in {artifacts}")
    for line in check.unlabelled():  # reported, not failed: the chapters own their figures
        print(f"axis without a label: {line}")
