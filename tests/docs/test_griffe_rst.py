"""The docstring rewrite used by the API reference (docs/hooks/griffe_rst.py).

Reference: the input lines themselves (a reST simple table must come out verbatim inside one
fenced block, so its columns survive), and CommonMark's inline-code syntax for Sphinx roles.
"""

import importlib.util
from pathlib import Path

import pytest

pytest.importorskip("griffe", reason="the docs extra is not installed")
HOOK = Path(__file__).resolve().parents[2] / "docs" / "hooks" / "griffe_rst.py"
spec = importlib.util.spec_from_file_location("griffe_rst", HOOK)
griffe_rst = importlib.util.module_from_spec(spec)
spec.loader.exec_module(griffe_rst)

TABLE = """Modules:

=======  ================
module   content
=======  ================
forces   force matrices
beam     stepped beam FE
=======  ================

After the table, see :mod:`rotorlab.stability` and :class:`~rotorlab.core.spec.Spec`."""


def test_simple_table_fenced_verbatim_and_roles_as_code():
    out = griffe_rst.rst_to_markdown(TABLE).splitlines()
    table = TABLE.splitlines()[2:8]
    start = out.index("```text")
    assert out[start + 1:start + 1 + len(table)] == table
    assert out[start + 1 + len(table)] == "```"
    assert out[-1] == "After the table, see `rotorlab.stability` and `rotorlab.core.spec.Spec`."


def test_text_without_tables_is_unchanged():
    text = "A line.\n\n    code = 1\n\nx == y"
    assert griffe_rst.rst_to_markdown(text) == text
