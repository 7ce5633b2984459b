"""griffe extension: the reStructuredText habits of rotorlab's docstrings, shown as markdown.

The docstrings are numpydoc with reST inline markup: Sphinx roles (``:mod:`rotorlab.x```,
``:class:`~a.B```) become inline code, and reST simple tables (rows between ``===`` rules,
used by the package docstrings to map modules to methods) become preformatted blocks so
that their columns survive. Used by mkdocstrings (``extensions`` in ``mkdocs.yml``).
"""

from __future__ import annotations

import re

import griffe

_ROLE = re.compile(r":(?:[a-z]+:)?[a-z]+:`~?([^`]+)`")
_RULE = re.compile(r"^\s*=+(\s+=+)+\s*$")


def rst_to_markdown(text: str) -> str:
    """Convert Sphinx roles and reST simple tables of a docstring (see module docstring)."""
    text = _ROLE.sub(r"`\1`", text)
    lines, out, i = text.splitlines(), [], 0
    while i < len(lines):
        if _RULE.match(lines[i]):
            j, rules = i + 1, 1
            while j < len(lines) and rules < 3:
                if _RULE.match(lines[j]):
                    rules += 1
                elif not lines[j].strip() and rules >= 2 and (j + 1 >= len(lines)
                                                              or not lines[j + 1].strip()):
                    break
                j += 1
            out += ["```text", *lines[i:j], "```"]
            i = j
            continue
        out.append(lines[i])
        i += 1
    return "\n".join(out)


class RstDocstrings(griffe.Extension):
    """Rewrite each object's docstring before it is parsed."""

    def on_object(self, *, obj, **kwargs) -> None:  # griffe >= 1.0
        if obj.docstring is not None:
            obj.docstring.value = rst_to_markdown(obj.docstring.value)
