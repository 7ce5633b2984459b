"""Text for the report: a small markdown subset rendered to safe HTML, anchors and statuses.

Report text is written by people (docstrings, case-study notes), so it carries markdown and
reStructuredText habits: ````K_p1 = 12e6````, ``:mod:`rotorlab.x```, ``*`` bullets. This
module renders them (CommonMark through ``markdown-it-py``, with raw HTML, links and images
switched off so that the page stays self-contained and nothing in a text can inject markup).

Examples
--------
>>> render_markdown("* the ``K_p1 = 12e6`` gain\\n* **bold** and :mod:`rotorlab.core`")
'<ul>\\n<li>the <code>K_p1 = 12e6</code> gain</li>\\n<li><strong>bold</strong> and <code>rotorlab.core</code></li>\\n</ul>\\n'
>>> render_markdown("a <b> tag")
'<p>a &lt;b&gt; tag</p>\\n'
>>> slugify("Chapter 5 — active vibration control")
'chapter-5-active-vibration-control'
"""

from __future__ import annotations

import html
import inspect
import re
from functools import lru_cache

#: Sphinx cross-reference roles (``:mod:`x```, ``:func:`~a.b```) -> inline code.
_ROLE = re.compile(r":(?:[a-z]+:)?[a-z]+:`~?([^`]+)`")

#: Validation-row statuses and the CSS class / plural label used for their counts.
STATUSES = {"agrees": "agree", "differs": "differ (explained)", "qualitative": "qualitative"}


@lru_cache(maxsize=1)
def _parser():
    from markdown_it import MarkdownIt

    md = MarkdownIt("commonmark", {"html": False, "linkify": False, "typographer": False})
    md.disable(["link", "image", "autolink"])  # no external URLs in a self-contained page
    return md


def render_markdown(text: str) -> str:
    """Render a markdown subset (paragraphs, bullets, inline code, bold, italics) to HTML.

    Parameters
    ----------
    text : str
        Markdown or docstring-style text; a docstring's indentation is removed first, and
        Sphinx roles become inline code.

    Returns
    -------
    str
        HTML; any raw HTML in ``text`` is escaped.
    """
    text = _ROLE.sub(r"``\1``", inspect.cleandoc(text))
    return _parser().render(text)


def render_inline(text: str) -> str:
    """Render one line of markdown without the surrounding paragraph (for captions)."""
    return _parser().renderInline(_ROLE.sub(r"``\1``", str(text)))


_CODE_SPAN = re.compile(r"(`+)(.+?)\1")


def render_cell(value) -> str:
    """Escape a table cell, rendering only inline code (a ``*`` in ``2*pi*f`` stays a star)."""
    text = html.escape(str(value))
    return _CODE_SPAN.sub(lambda m: f"<code>{m.group(2).strip()}</code>", text)


def slugify(title: str) -> str:
    """Return an anchor id for a heading (lowercase ASCII words joined by ``-``)."""
    slug = re.sub(r"[^a-z0-9]+", "-", title.lower()).strip("-")
    return slug or "section"


def status_counts(rows: list[dict]) -> dict[str, int]:
    """Count validation rows by their ``status`` (``agrees`` / ``differs`` / ``qualitative``).

    Parameters
    ----------
    rows : list of dict
        Validation rows with a ``status`` key.

    Returns
    -------
    dict
        ``{"rows": n, "agrees": n, "differs": n, "qualitative": n, "other": n}``.
    """
    counts = {"rows": len(rows), **{k: 0 for k in STATUSES}, "other": 0}
    for row in rows:
        status = str(row.get("status", "")).strip()
        counts[status if status in STATUSES else "other"] += 1
    return counts
