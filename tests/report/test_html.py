"""The HTML report: structure (chapters, contents, validation counts), markdown text, figures.

References: CommonMark's rendering of the same markdown (the spec's examples for lists, code
spans and strong emphasis), counts recomputed directly from the rows, the geometry of the
moved legend checked against densely sampled data points, and plotly's own JSON round trip.
"""

import re

import matplotlib
import numpy as np
import pytest

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from rotorlab.report import Report  # noqa: E402
from rotorlab.report.figures import (  # noqa: E402
    heatmap_figure,
    legends_outside,
    line_figure,
    unlabelled_axes,
)
from rotorlab.report.markup import render_markdown, slugify, status_counts  # noqa: E402

ROWS = [
    {"figure": "Table 3.3", "quantity": "f1 (Hz)", "thesis": "35", "ours": "35.2",
     "tolerance": "2 %", "status": "agrees", "why": ""},
    {"figure": "Fig 3.7", "quantity": "peak (um)", "thesis": "12", "ours": "15",
     "tolerance": "10 %", "status": "differs", "why": "bearing `c/(E A)`"},
    {"figure": "Fig 3.8", "quantity": "2X line", "thesis": "seen", "ours": "seen",
     "tolerance": "-", "status": "qualitative", "why": ""},
    {"figure": "Fig 3.9", "quantity": "3X line", "thesis": "seen", "ours": "seen",
     "tolerance": "-", "status": "agrees", "why": ""},
]


def test_markdown_subset_renders_as_commonmark():
    """The chapter-6 text of issue 17 (````K_p1````, ``*`` bullets) shows no raw markup."""
    text = """
        Engineering choices (see :mod:`rotorlab.machining`):

        * the P-PI ``K_p1 = 12e6`` is the **position-loop** stiffness;
        * no motor saturation.
        """
    out = render_markdown(text)
    assert "<li>the P-PI <code>K_p1 = 12e6</code> is the <strong>position-loop</strong>" in out
    assert "<code>rotorlab.machining</code>" in out
    assert "``" not in out and "* " not in out and ":mod:" not in out
    assert "<pre>" not in out  # the docstring indentation is not read as a code block


def test_text_escapes_html_and_makes_no_links():
    out = render_markdown("<script>alert(1)</script> [x](https://example.org) <https://a.b>")
    assert "<script>" not in out and "&lt;script&gt;" in out
    assert "href" not in out


def test_chapters_contents_and_counts():
    chapter = Report("Chapter 3 — flexible rotor")
    chapter.section("Finite-element rotor", "Timoshenko elements.")
    chapter.section("Validation table")
    chapter.table(ROWS)
    book = Report("rotorlab: thesis case studies")
    book.text("Intro.")
    book.extend(chapter, key="chapter3")
    book.chapter("chapter4", [], key="chapter4")
    book.text("FAILED (internal error): boom")
    page = book.html()
    assert re.findall(r'<section class="chapter" id="([^"]+)"', page) == ["chapter3", "chapter4"]
    counts = status_counts(ROWS)
    expected = {s: sum(r["status"] == s for r in ROWS) for s in ("agrees", "differs",
                                                                 "qualitative")}
    assert {k: counts[k] for k in expected} == expected == {"agrees": 2, "differs": 1,
                                                            "qualitative": 1}
    assert "4 rows:" in page and "2 agree" in page and "1 differ (explained)" in page
    # The validation table opens the chapter (before its first section) and appears once.
    assert page.index('class="validation"') < page.index("Finite-element rotor</h3>")
    assert page.count("<table") == 1 and "Validation table" not in page
    # Contents: both chapters linked with counts, the sub-section nested; intro before it.
    toc = page[page.index('<nav class="toc"'):page.index("</nav>")]
    assert 'href="#chapter3"' in toc and 'href="#chapter4"' in toc
    assert 'href="#finite-element-rotor"' in toc and "(2 agree, 1 differ, 1 qualitative)" in toc
    assert page.index("Intro.") < page.index('<nav class="toc"')
    assert "<code>c/(E A)</code>" in page  # inline code in cells


def test_anchors_unique_and_explicit_rows_win():
    r = Report("R")
    r.section("Results")
    r.section("Results")
    other = Report("Other")
    other.section("Validation")
    other.table([{"figure": "x", "status": "differs"}])
    r.extend(other, rows=ROWS[:1], key="other")
    page = r.html()
    assert 'id="results"' in page and 'id="results-2"' in page
    assert "1 rows:" in page and "1 agree" in page and ">differs<" not in page
    assert slugify("Chapter 5 — AVC") == "chapter-5-avc"


def test_failed_chapter_sections_stay_top_level():
    """reproduce's ``section(ch, "FAILED ...")`` after a chapter is a top-level section."""
    r = Report("R")
    r.extend(Report("Chapter 3"), key="chapter3")
    r.section("chapter4", "FAILED (internal error): boom")
    page = r.html()
    assert '<section class="section" id="chapter4"' in page


def test_legend_moved_off_the_data():
    x = np.linspace(0.0, 1.0, 400)
    fig, ax = plt.subplots()
    for k in range(4):  # lines fill the whole axes: no free corner
        ax.plot(x, np.sin(2 * np.pi * (3 * x + k / 4)), label=f"bearing.clearance = {k} um")
    ax.set(xlabel="time (s)", ylabel="displacement (um)")
    ax.legend(loc="upper left")
    assert legends_outside(fig) == 1
    bbox = ax.get_legend().get_window_extent(fig.canvas.get_renderer())
    xy = ax.transData.transform(np.column_stack([np.tile(x, 4), np.concatenate(
        [np.sin(2 * np.pi * (3 * x + k / 4)) for k in range(4)])]))
    inside = ((xy[:, 0] >= bbox.x0) & (xy[:, 0] <= bbox.x1) & (xy[:, 1] >= bbox.y0)
              & (xy[:, 1] <= bbox.y1))
    assert not inside.any()
    assert bbox.x0 > ax.get_window_extent().x1  # outside, to the right
    plt.close(fig)


def test_legend_in_free_corner_stays_inside():
    x = np.linspace(0.0, 1.0, 100)
    fig, ax = plt.subplots()
    ax.plot(x, x, label="rising")  # upper left corner is free, upper right is not
    ax.legend(loc="lower right")
    legends_outside(fig)
    bbox = ax.get_legend().get_window_extent(fig.canvas.get_renderer())
    axes = ax.get_window_extent()
    assert axes.x0 <= bbox.x0 and bbox.x1 <= axes.x1
    xy = ax.transData.transform(np.column_stack([x, x]))
    assert not ((xy[:, 0] >= bbox.x0) & (xy[:, 0] <= bbox.x1) & (xy[:, 1] >= bbox.y0)
                & (xy[:, 1] <= bbox.y1)).any()
    plt.close(fig)


def test_unlabelled_axes_found():
    fig, (a, b) = plt.subplots(1, 2)
    a.plot([0, 1], [0, 1])
    a.set_xlabel("frequency (Hz)")
    b.plot([0, 1], [1, 0])
    b.set(xlabel="t (s)", ylabel="x (m)")
    assert unlabelled_axes(fig) == ["axes 0: y"]
    plt.close(fig)
    import plotly.graph_objects as go

    assert unlabelled_axes(go.Figure(go.Scatter(x=[1], y=[2]))) == ["x", "y"]


def test_plotly_figures_bundled_once_and_saved(tmp_path):
    pytest.importorskip("plotly")
    import plotly.io as pio

    x = np.linspace(0.0, 1.0, 11)
    lines = line_figure(x, {"open loop": x ** 2}, xlabel="speed (rpm)", ylabel="depth (mm)")
    heat = heatmap_figure(x, x[:5], np.ones((5, 11)), xlabel="time (s)", ylabel="f (Hz)",
                          zlabel="amplitude (dB)")
    r = Report("Interactive")
    r.section("Lobes")
    r.figure(lines, "Lobes.", save_to=tmp_path / "lobes.png")
    r.figure(heat, "Spectrogram.")
    fig, ax = plt.subplots()
    ax.plot(x, x)
    r.figure(fig, "Static.", save_to=tmp_path / "static.png")
    page = r.html()
    assert page.count("Plotly.newPlot(") == 2
    assert page.count('<script type="text/javascript">') == 1  # plotly.js once
    assert page.count('data-kind="plotly"') == 2 and page.count('data-kind="png"') == 1
    y = pio.read_json(tmp_path / "lobes.json").data[0].y
    if isinstance(y, dict):  # plotly >= 6 stores arrays as base64 typed arrays
        import base64

        y = np.frombuffer(base64.b64decode(y["bdata"]), dtype=y["dtype"])
    np.testing.assert_allclose(y, x ** 2)
    assert (tmp_path / "static.png").read_bytes()[:4] == b"\x89PNG"
    # Self-contained: no src/href to another host outside plotly.js's own source (whose
    # strings name plotly's site; the browser test checks that nothing is fetched).
    ours = re.sub(r'<script type="text/javascript">.*?</script>', "", page, flags=re.S)
    assert not re.findall(r'(?:src|href)=["\']https?://', ours)


def test_report_without_plotly_has_no_bundle():
    r = Report("Plain")
    r.section("A", "b")
    assert "Plotly" not in r.html() and len(r.html()) < 20_000


def test_state_round_trip_gives_the_same_page():
    """``to_dict`` -> JSON -> ``from_dict`` (how reproduce keeps a finished chapter)."""
    import json

    ch = Report("Chapter 3")
    ch.section("Modes", "Text with ``code``.")
    ch.table([{"mode": np.int64(1), "f_hz": np.float64(35.25), "status": "agrees"}])
    fig, ax = plt.subplots()
    ax.plot([0, 1], [0, 1])
    ch.figure(fig, "A figure.")
    ch.figure(line_figure([0, 1], {"a": [1, 2]}, xlabel="t (s)", ylabel="x (m)"), "Plotly.")
    data = json.loads(json.dumps(ch.to_dict()))
    back = Report.from_dict(data)
    assert back.html() == ch.html()
    with pytest.raises(ValueError, match="format"):
        Report.from_dict({**data, "format": "rotorlab.report/0"})


def test_plotly_ids_unique_when_chapters_are_combined():
    """Regression: chapters built apart (or reloaded) each numbered their plotly divs from 1."""
    book = Report("Book")
    for key in ("a", "b"):
        ch = Report(key)
        ch.figure(line_figure([0, 1], {"s": [1, 2]}, xlabel="t (s)", ylabel="x (m)"), key)
        book.extend(Report.from_dict(ch.to_dict()), key=key)
    page = book.html()
    ids = re.findall(r'<div id="(plotly-[^"]+)" class="plotly-graph-div"', page)
    assert len(ids) == 2 and len(set(ids)) == 2
    for i in ids:
        assert f'getElementById("{i}")' in page


def test_matplotlib_lines_copied_to_plotly():
    """``interactive=True``: the plotly copy holds the same data, labels and scales."""
    from rotorlab.report.figures import from_matplotlib

    f = np.logspace(0, 3, 50)
    fig, (mag, ph) = plt.subplots(2, 1)
    mag.loglog(f, 1 / f, "b-", label="plant")
    mag.loglog(f, 2 / f, "r--", label="controller")
    mag.set(ylabel="magnitude (m/A)", title="Bode")
    mag.legend()
    ph.semilogx(f, -90 + 0 * f, "k:o", label="_phase")
    ph.set(xlabel="frequency (Hz)", ylabel="phase (deg)")
    copy = from_matplotlib(fig)
    assert copy is not None and len(copy.data) == 3
    np.testing.assert_allclose(np.asarray(copy.data[1].y, float), 2 / f)
    assert copy.data[1].line.dash == "dash" and copy.data[2].mode == "lines+markers"
    assert copy.data[2].showlegend is False
    layout = copy.layout
    assert layout.xaxis.type == "log" and layout.yaxis.type == "log"
    assert layout.yaxis.title.text == "magnitude (m/A)"
    assert layout.xaxis2.title.text == "frequency (Hz)" and layout.yaxis2.type is None
    r = Report("R")
    r.figure(fig, "Bode.", interactive=True)
    assert 'data-kind="plotly"' in r.html()
    plt.close(fig)


def test_unsupported_matplotlib_figures_stay_png(tmp_path):
    from rotorlab.report.figures import from_matplotlib

    fig, ax = plt.subplots()
    ax.bar([1, 2], [3, 4])
    ax.set(xlabel="mode", ylabel="f (Hz)")
    assert from_matplotlib(fig) is None
    r = Report("R")
    r.figure(fig, "Bars.", save_to=tmp_path / "bars.png", interactive=True)
    assert 'data-kind="png"' in r.html() and (tmp_path / "bars.png").is_file()
    fig, ax = plt.subplots()
    ax.plot([0, 1], [0, 1])
    ax.twinx().plot([0, 1], [1, 0])  # twin axes share a cell
    assert from_matplotlib(fig) is None
    plt.close("all")


def test_spectrogram_copied_as_heatmap():
    from rotorlab.report.figures import from_matplotlib

    t, fr = np.linspace(0, 1, 11), np.linspace(0, 50, 6)
    z = np.outer(np.arange(5), np.ones(10))
    fig, ax = plt.subplots()
    mesh = ax.pcolormesh(t, fr, z)
    fig.colorbar(mesh, ax=ax, label="amplitude (dB)")
    ax.set(xlabel="time (s)", ylabel="frequency (Hz)")
    copy = from_matplotlib(fig)
    assert copy is not None and copy.data[0].type == "heatmap"
    np.testing.assert_allclose(np.asarray(copy.data[0].z, float), z)
    np.testing.assert_allclose(np.asarray(copy.data[0].x, float), 0.5 * (t[1:] + t[:-1]))
    assert copy.data[0].colorbar.title.text == "amplitude (dB)"
    plt.close(fig)


def test_reference_lines_and_filled_bands_copied():
    """axhline (axes-fraction x) spans the x limits; fill_between becomes a filled outline."""
    from rotorlab.report.figures import from_matplotlib

    x = np.linspace(0.0, 2.0, 21)
    fig, ax = plt.subplots()
    ax.plot(x, x ** 2, label="depth")
    ax.axhline(1.5, color="k", ls="--", label="_limit")
    ax.fill_between(x, 0, x, alpha=0.2, label="stable")
    ax.set(xlabel="speed (rpm)", ylabel="depth (mm)")
    copy = from_matplotlib(fig)
    assert copy is not None and len(copy.data) == 3
    hline = copy.data[1]
    np.testing.assert_allclose(np.asarray(hline.x, float), ax.get_xlim())
    np.testing.assert_allclose(np.asarray(hline.y, float), [1.5, 1.5])
    assert copy.data[2].fill == "toself" and copy.data[2].name == "stable"
    plt.close(fig)


def test_interactive_copy_failure_falls_back_to_png():
    # regression: plotly refuses a 9-row subplot grid with the default spacing; the chapter-9
    # report crashed. Reference: the page still carries the figure (a PNG <img>, or a plotly
    # copy once nine rows are supported).
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from rotorlab.report.html import Report

    fig, axs = plt.subplots(9, 1)
    for a in axs:
        a.plot([0.0, 1.0], [0.0, 1.0])
        a.set_xlabel("time (s)")
        a.set_ylabel("x (m)")
    rep = Report("t")
    rep.figure(fig, "nine rows", interactive=True)
    page = rep.html()
    assert "<img" in page or "plotly-graph-div" in page
