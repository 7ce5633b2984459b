"""A self-contained HTML report: chapters, a table of contents, tables, text and figures.

The page needs no network: matplotlib figures are embedded as PNG, plotly figures as SVG
drawn by plotly.js, whose script is bundled once in the page when a plotly figure is present.
Text is markdown (bullets, inline code, bold; see :mod:`rotorlab.report.markup`). Each chapter
is an anchored ``<section class="chapter">`` listed in the table of contents with its
validation counts, and its validation table opens it. A print style sheet starts each chapter
on a new page and keeps figures and table rows whole.

Examples
--------
>>> r = Report("Demo")
>>> r.section("Frequencies", "Computed natural frequencies, see ``modal.nc``.")
>>> r.table([{"mode": 1, "f_hz": 35.0}])
>>> page = r.html()
>>> "<table>" in page and "<code>modal.nc</code>" in page
True
>>> book = Report("Book")
>>> book.extend(r, rows=[{"figure": "Table 3.3", "status": "agrees"}], key="chapter3")
>>> 'id="chapter3"' in book.html() and "1 agree" in book.html()
True
"""

from __future__ import annotations

import base64
import dataclasses
import html
import io
import json
import numbers
from dataclasses import dataclass, field
from pathlib import Path

from rotorlab.report import figures as _figs
from rotorlab.report.markup import (
    STATUSES,
    render_cell,
    render_inline,
    render_markdown,
    slugify,
    status_counts,
)

_CSS = """
:root{--fg:#222;--muted:#555;--rule:#bbb;--head:#eef;--accent:#234}
body{font-family:system-ui,Segoe UI,Helvetica,Arial,sans-serif;max-width:1100px;margin:2em auto;
color:var(--fg);line-height:1.45;padding:0 1em}
h1{border-bottom:2px solid #345}h2{margin-top:2em;color:var(--accent)}h3{color:#345}
section.chapter{border-top:3px solid #345;margin-top:2.5em;padding-top:0.2em}
nav.toc{background:#f7f7fa;border:1px solid #dde;padding:0.6em 1.2em;margin:1em 0}
nav.toc ol{margin:0.2em 0;padding-left:1.4em}nav.toc li{margin:0.1em 0}
nav.toc .counts{color:var(--muted);font-size:0.9em}
a{color:#235}a.back{font-size:0.6em;font-weight:normal;color:var(--muted);float:right;margin-top:0.5em}
table{border-collapse:collapse;margin:1em 0;font-size:0.92em}
td,th{border:1px solid var(--rule);padding:3px 8px;text-align:left;vertical-align:top}
th{background:var(--head)}td.num{text-align:right;font-variant-numeric:tabular-nums}
table.validation{font-size:0.85em;width:100%}table.validation td.why{min-width:14em}
figure{margin:1em 0}figcaption{font-size:0.9em;color:var(--muted)}
figure img{max-width:100%;height:auto}
.plotly-figure{width:100%;min-height:420px}
.pass,.agrees{color:#070;font-weight:bold}.fail,.differs{color:#a00;font-weight:bold}
.qualitative{color:#555;font-weight:bold}
p.counts span{margin-right:0.8em}
pre{background:#f6f6f6;padding:0.6em;overflow-x:auto;white-space:pre-wrap}
code{background:#f3f3f5;padding:0 0.2em;border-radius:3px;font-size:0.92em}
@media print{
 @page{size:A4;margin:14mm 12mm}
 body{max-width:none;margin:0;padding:0;font-size:10pt}
 a{color:inherit;text-decoration:none}a.back{display:none}
 nav.toc{break-after:page;background:none;border:none}
 section.chapter{break-before:page;border-top:none}
 figure,tr,pre{break-inside:avoid}h2,h3{break-after:avoid}
 table.validation{font-size:7.5pt}td,th{padding:1px 4px}
 .plotly-figure{zoom:0.62}
 .modebar-container{display:none !important}
}
"""

#: Placeholder of a plotly div id; each figure gets a page-unique id when the page is written
#: (chapters built apart, or reloaded from another run, end up in one page).
_PLOTLY_ID = "__rotorlab_plotly_id__"

#: Version of :meth:`Report.to_dict`'s format.
FORMAT = "rotorlab.report/1"

_SCRIPT = """
window.addEventListener('beforeprint',function(){if(window.Plotly){
 document.querySelectorAll('.plotly-graph-div').forEach(function(d){Plotly.Plots.resize(d);});}});
"""


@dataclass
class _Heading:
    title: str
    level: int
    anchor: str


@dataclass
class _Html:
    html: str


@dataclass
class _Table:
    rows: list[dict]
    columns: list[str]
    fmt: str
    css: str = ""


@dataclass
class _Chapter:
    title: str
    anchor: str
    rows: list[dict] | None
    counts: dict | None = None


@dataclass
class _Figure:
    html: str
    kind: str  # "png" | "plotly"
    unlabelled: list[str] = field(default_factory=list)


def _row_dict(row) -> dict:
    if isinstance(row, dict):
        return row
    if dataclasses.is_dataclass(row):
        return dataclasses.asdict(row)
    return dict(vars(row))


def _json_value(v):
    """JSON stand-in of a table value: numpy scalars as numbers, anything else as text."""
    item = getattr(v, "item", None)
    if callable(item):
        try:
            return item()
        except (TypeError, ValueError):
            pass
    return str(v)


class Report:
    """Accumulate report content and write it as one self-contained HTML file.

    Parameters
    ----------
    title : str
        The report title.
    """

    def __init__(self, title: str):
        self.title = title
        self._parts: list = []
        self._anchors: set[str] = set()

    # -- structure ------------------------------------------------------------------------
    def _anchor(self, title: str, key: str | None = None) -> str:
        base = slugify(key or title)
        anchor, i = base, 2
        while anchor in self._anchors:
            anchor, i = f"{base}-{i}", i + 1
        self._anchors.add(anchor)
        return anchor

    def section(self, title: str, text: str | None = None, level: int = 2) -> None:
        """Start a section (anchored, in the table of contents) with optional markdown text.

        Parameters
        ----------
        title : str
            Heading.
        text : str, optional
            Markdown (see :meth:`text`).
        level : int, optional
            Heading level: 2 for a top-level section, 3 inside a chapter.
        """
        self._parts.append(_Heading(title, level, self._anchor(title)))
        if text:
            self.text(text)

    def chapter(self, title: str, rows=None, key: str | None = None) -> None:
        """Start a chapter: an anchored section that opens with its validation table.

        Parameters
        ----------
        title : str
            Chapter heading (``"Chapter 5 — active vibration control"``).
        rows : list of ValidationRow or dict, optional
            Validation rows (``figure, quantity, thesis, ours, tolerance, status, why``); their
            counts by status go under the heading and into the table of contents.
        key : str, optional
            Anchor id (``"chapter5"``); by default derived from the title.
        """
        rows = None if rows is None else [_row_dict(r) for r in rows]
        counts = None if rows is None else status_counts(rows)
        self._parts.append(_Chapter(title, self._anchor(title, key), rows, counts))

    def text(self, text: str) -> None:
        """Add markdown text: paragraphs, ``*``/``-`` bullets, ```code```, ``**bold**``.

        Docstring indentation is removed and Sphinx roles (``:mod:`x```) become code; raw
        HTML is shown as text, links are not made.
        """
        self._parts.append(_Html(f'<div class="text">{render_markdown(text)}</div>'))

    def code(self, text: str) -> None:
        """Add a preformatted block."""
        self._parts.append(_Html(f"<pre>{html.escape(text)}</pre>"))

    def table(self, rows, columns: list[str] | None = None, fmt: str = "{:.4g}") -> None:
        """Add a table from a list of dicts (or a dict of scalars: two columns).

        Floats are written with ``fmt``; numbers are right-aligned; a ``status`` of ``agrees``,
        ``differs``, ``qualitative``, ``PASS`` or ``FAIL`` is coloured.
        """
        if isinstance(rows, dict):
            rows = [{"quantity": k, "value": v} for k, v in rows.items()]
        if not rows:
            return
        rows = [_row_dict(r) for r in rows]
        self._parts.append(_Table(rows, list(columns or rows[0]), fmt))

    def figure(self, fig, caption: str = "", save_to: Path | None = None, *,
               interactive: bool = False) -> None:
        """Embed a figure, then close it (matplotlib).

        Parameters
        ----------
        fig : matplotlib.figure.Figure or plotly.graph_objects.Figure
            A matplotlib figure is embedded as PNG, after legends that cover data are moved
            outside the axes; a plotly figure stays interactive (plotly.js bundled offline).
        caption : str, optional
            Markdown caption.
        save_to : path, optional
            Also write the PNG there (matplotlib, also with ``interactive``), or the figure
            as plotly JSON with the suffix ``.json`` (plotly; ``plotly.io.read_json``).
        interactive : bool, optional
            Embed a matplotlib figure as an interactive plotly copy
            (:func:`rotorlab.report.figures.from_matplotlib`: lines, markers, heat maps);
            a figure it cannot copy faithfully stays a PNG.
        """
        cap = f"<figcaption>{render_inline(caption)}</figcaption>" if caption else ""
        missing = _figs.unlabelled_axes(fig)
        if _figs.is_plotly(fig):
            self._parts.append(_Figure(self._plotly_html(fig, save_to) + cap, "plotly", missing))
            return
        import matplotlib.pyplot as plt

        try:
            copy = _figs.from_matplotlib(fig) if interactive else None
        except Exception:  # noqa: BLE001 - an interactive copy is optional: keep the PNG
            copy = None
        if copy is not None:
            if save_to is not None:
                Path(save_to).parent.mkdir(parents=True, exist_ok=True)
                fig.savefig(save_to, dpi=110, bbox_inches="tight")
            plt.close(fig)
            self._parts.append(_Figure(self._plotly_html(copy, None) + cap, "plotly", missing))
            return
        _figs.legends_outside(fig)
        buf = io.BytesIO()
        fig.savefig(buf, format="png", dpi=110, bbox_inches="tight")
        if save_to is not None:
            Path(save_to).parent.mkdir(parents=True, exist_ok=True)
            Path(save_to).write_bytes(buf.getvalue())
        plt.close(fig)
        data = base64.b64encode(buf.getvalue()).decode()
        alt = html.escape(caption or "figure", quote=True)
        self._parts.append(_Figure(f'<img src="data:image/png;base64,{data}" alt="{alt}">' + cap,
                                   "png", missing))

    def _plotly_html(self, fig, save_to) -> str:
        import plotly.io as pio

        layout = fig.layout
        if layout.legend.x is None:
            fig.update_layout(legend={"x": 1.02, "xanchor": "left", "y": 1.0, "yanchor": "top"})
        if layout.template is None or not layout.template.data.to_plotly_json():
            fig.update_layout(template="plotly_white")
        if save_to is not None:
            target = Path(save_to).with_suffix(".json")
            target.parent.mkdir(parents=True, exist_ok=True)
            target.write_text(pio.to_json(fig), encoding="utf-8")
        div = pio.to_html(fig, include_plotlyjs=False, full_html=False, default_height="460px",
                          div_id=_PLOTLY_ID,
                          config={"responsive": True, "displaylogo": False})
        return f'<div class="plotly-figure">{div}</div>'

    def extend(self, other: Report, rows=None, key: str | None = None) -> None:
        """Append another report as a chapter (its title is the chapter heading).

        Parameters
        ----------
        other : Report
            The chapter's report; its level-2 sections become level-3 sections.
        rows : list of ValidationRow or dict, optional
            The chapter's validation rows, shown at the top with their counts. When not given,
            a section of ``other`` titled ``Validation...`` holding a table with a ``status``
            column is taken as the validation table (and moved to the top).
        key : str, optional
            Anchor id of the chapter (``"chapter3"``).
        """
        parts = list(other._parts)
        for i, part in enumerate(parts[:-1]):
            nxt = parts[i + 1]
            if (isinstance(part, _Heading) and part.title.lower().startswith("validation")
                    and isinstance(nxt, _Table) and "status" in nxt.columns):
                if rows is None:
                    rows = nxt.rows
                del parts[i:i + 2]
                break
        self.chapter(other.title, rows, key)
        for part in parts:
            if isinstance(part, _Heading):
                part = _Heading(part.title, min(part.level + 1, 6), self._anchor(part.title))
            elif isinstance(part, _Chapter):
                part = _Heading(part.title, 3, self._anchor(part.title))
            self._parts.append(part)

    # -- state ----------------------------------------------------------------------------
    def to_dict(self) -> dict:
        """The report's content as plain JSON data (no pickle), for :meth:`from_dict`.

        ``rotorlab reproduce`` stores a finished chapter's report this way and rebuilds the
        combined page from it on a rerun. Table values that JSON cannot hold (numpy scalars,
        other objects) are stored as numbers or text.
        """
        parts = []
        for p in self._parts:
            d = {f.name: getattr(p, f.name) for f in dataclasses.fields(p)}
            parts.append({"type": type(p).__name__.lstrip("_").lower(), **d})
        data = {"format": FORMAT, "title": self.title, "anchors": sorted(self._anchors),
                "parts": parts}
        return json.loads(json.dumps(data, default=_json_value))

    @classmethod
    def from_dict(cls, data: dict) -> Report:
        """Rebuild a report from :meth:`to_dict` data.

        Raises
        ------
        ValueError
            When the data were written in another format (another rotorlab version).
        """
        if not isinstance(data, dict) or data.get("format") != FORMAT:
            got = data.get("format") if isinstance(data, dict) else type(data).__name__
            raise ValueError(f"The report data must be in format {FORMAT!r}. Got {got!r}. Fix: "
                             "build the report again (rerun the command).")
        kinds = {"heading": _Heading, "html": _Html, "table": _Table, "chapter": _Chapter,
                 "figure": _Figure}
        report = cls(data["title"])
        for part in data["parts"]:
            part = dict(part)
            kind = kinds.get(part.pop("type"))
            if kind is None:
                raise ValueError(f"The report data hold an unknown part. Got {part!r}. Fix: "
                                 "build the report again (rerun the command).")
            report._parts.append(kind(**part))
        report._anchors = set(data.get("anchors", []))
        return report

    # -- output ---------------------------------------------------------------------------
    def _table_html(self, t: _Table) -> str:
        head = "".join(f"<th>{html.escape(str(c))}</th>" for c in t.columns)
        body = []
        for row in t.rows:
            cells = []
            for c in t.columns:
                v = row.get(c, "")
                cls = []
                if isinstance(v, bool):
                    pass
                elif isinstance(v, numbers.Integral):
                    cls.append("num")
                elif isinstance(v, numbers.Real):
                    v = t.fmt.format(float(v))
                    cls.append("num")
                if isinstance(v, str) and (v in ("PASS", "FAIL") or (c == "status"
                                                                      and v in STATUSES)):
                    cls.append(v.lower())
                if c == "why":
                    cls.append("why")
                attr = f' class="{" ".join(cls)}"' if cls else ""
                cells.append(f"<td{attr}>{render_cell('' if v is None else v)}</td>")
            body.append("<tr>" + "".join(cells) + "</tr>")
        css = f' class="{t.css}"' if t.css else ""
        return f"<table{css}><thead><tr>{head}</tr></thead><tbody>{''.join(body)}</tbody></table>"

    @staticmethod
    def _counts_html(counts: dict) -> str:
        spans = [f"<span>{counts['rows']} rows:</span>"]
        spans += [f'<span class="{k}">{counts[k]} {label}</span>' for k, label in STATUSES.items()]
        if counts["other"]:
            spans.append(f"<span>{counts['other']} other</span>")
        return "".join(spans)

    def _toc(self) -> str:
        top = [p for p in self._parts if isinstance(p, (_Chapter, _Heading))]
        if not top:
            return ""
        items, open_sub = [], False
        for p in top:
            name = html.escape(p.title)
            if isinstance(p, _Chapter) or p.level <= 2:
                if open_sub:
                    items.append("</ol></li>")
                    open_sub = False
                elif items:
                    items.append("</li>")
                counts = ""
                if isinstance(p, _Chapter) and p.counts is not None:
                    c = p.counts
                    counts = (f' <span class="counts">({c["agrees"]} agree, {c["differs"]} '
                              f'differ, {c["qualitative"]} qualitative)</span>')
                items.append(f'<li><a href="#{p.anchor}">{name}</a>{counts}')
            elif p.level == 3:
                if not open_sub:
                    items.append("<ol>")
                    open_sub = True
                items.append(f'<li><a href="#{p.anchor}">{name}</a></li>')
        items.append("</ol></li>" if open_sub else "</li>")
        return f'<nav class="toc" id="contents"><h2>Contents</h2><ol>{"".join(items)}</ol></nav>'

    def html(self) -> str:
        """Return the complete HTML document."""
        out, open_section = [], False
        n_fig, intro = 0, None
        for p in self._parts:
            if intro is None and isinstance(p, (_Chapter, _Heading)):
                intro = len(out)  # what comes before the first heading opens the page
            if isinstance(p, _Chapter) or (isinstance(p, _Heading) and p.level <= 2):
                if open_section:
                    out.append("</section>")
                kind = "chapter" if isinstance(p, _Chapter) else "section"
                out.append(f'<section class="{kind}" id="{p.anchor}" '
                           f'data-title="{html.escape(p.title, quote=True)}">'
                           f'<h2>{html.escape(p.title)} <a class="back" href="#contents">'
                           f'contents</a></h2>')
                open_section = True
                if isinstance(p, _Chapter) and p.rows is not None:
                    out.append(f'<p class="counts">{self._counts_html(p.counts)}</p>')
                    if p.rows:
                        cols = [c for c in ("figure", "quantity", "thesis", "ours", "tolerance",
                                            "status", "why") if any(c in r for r in p.rows)]
                        out.append(self._table_html(_Table(p.rows, cols, "{:.4g}",
                                                           "validation")))
            elif isinstance(p, _Heading):
                lv = p.level
                out.append(f'<h{lv} id="{p.anchor}">{html.escape(p.title)}</h{lv}>')
            elif isinstance(p, _Table):
                out.append(self._table_html(p))
            elif isinstance(p, _Figure):
                n_fig += 1
                body = p.html.replace(_PLOTLY_ID, f"plotly-{n_fig}")
                out.append(f'<figure class="report-figure" data-kind="{p.kind}" '
                           f'data-unlabelled="{html.escape(", ".join(p.unlabelled), quote=True)}"'
                           f' id="figure-{n_fig}">{body}</figure>')
            else:
                out.append(p.html)
        if open_section:
            out.append("</section>")
        script = ""
        if any(isinstance(p, _Figure) and p.kind == "plotly" for p in self._parts):
            from plotly.offline import get_plotlyjs

            script = (f'<script type="text/javascript">{get_plotlyjs()}</script>'
                      f"<script>{_SCRIPT}</script>")
        intro = len(out) if intro is None else intro
        body = "\n".join(out[:intro] + [self._toc()] + out[intro:])
        return (f"<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'>"
                f"<meta name='viewport' content='width=device-width, initial-scale=1'><title>"
                f"{html.escape(self.title)}</title><style>{_CSS}</style>{script}</head><body>"
                f"<h1>{html.escape(self.title)}</h1>\n{body}\n</body></html>")

    def write(self, path: str | Path) -> Path:
        """Write the report to ``path`` and return it."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(self.html(), encoding="utf-8")
        return path
