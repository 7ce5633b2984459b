"""HTML reports: chapters, a table of contents, tables, markdown text and figures.

Modules
-------
html
    :class:`Report` -- ``section / chapter / text / code / table / figure / extend / write``;
    a self-contained page (PNG for matplotlib, plotly.js bundled once for plotly figures),
    print style sheet for PDF.
markup
    Markdown subset to safe HTML (CommonMark via markdown-it-py, raw HTML and links off),
    anchors, validation-status counts.
figures
    Legends moved off the data, axis-label check, plotly builders for explore-type figures
    (``line_figure``, ``heatmap_figure``).
browser
    Headless-Chromium check of a written report (console errors, figures drawn, sections
    present, one screenshot per chapter), used by ``tests/report`` and CI.
"""

from rotorlab.report.html import Report

__all__ = ["Report"]
