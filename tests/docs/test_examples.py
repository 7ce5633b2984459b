"""The documentation's examples run as written (tutorials and getting started).

Every page is executed top to bottom in a fresh directory (with ``src`` linked in, so the
bundled ``src/rotorlab/data/...`` paths resolve): a ``toml`` block with ``title="NAME"`` is
written to NAME, every command of a ``bash`` block is run (in-process, through the same typer
app as the ``rotorlab`` script) and must exit 0, and every ``python`` block is executed.
Blocks in ``sh``, ``text`` or untitled ``toml`` are shown, not run. Reference: the command's
own exit status and the files it says it wrote (``summary.json`` in every ``--out``).
"""

import re
import shlex
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
DOCS = ROOT / "docs"
PAGES = sorted((DOCS / "tutorials").glob("*.md")) + [DOCS / "getting-started.md"]
FENCE = re.compile(r"^```(\w+)([^\n]*)\n(.*?)^```[ \t]*$", re.S | re.M)


def blocks(text: str):
    """``(language, attributes, body)`` of every fenced block."""
    for m in FENCE.finditer(text):
        yield m.group(1), m.group(2), m.group(3)


def commands(body: str) -> list[list[str]]:
    """The commands of a bash block (continuations joined, comments dropped)."""
    out = []
    for line in body.replace("\\\n", " ").splitlines():
        argv = shlex.split(line, comments=True)
        if argv:
            out.append(argv)
    return out


def test_pages_have_runnable_examples():
    assert len(PAGES) >= 12
    for page in PAGES:
        langs = [lang for lang, _, _ in blocks(page.read_text(encoding="utf-8"))]
        assert "bash" in langs or "python" in langs, f"{page.name} has nothing that runs"
        for lang, _, body in blocks(page.read_text(encoding="utf-8")):
            if lang == "bash":
                for argv in commands(body):
                    assert argv[0] == "rotorlab", f"{page.name}: bash blocks run rotorlab only "
                    f"(use ```sh for other commands): {argv}"


@pytest.mark.slow
@pytest.mark.parametrize("page", PAGES, ids=lambda p: p.stem)
def test_page_examples_run(page, tmp_path, monkeypatch):
    from typer.testing import CliRunner

    from rotorlab.cli.main import app

    (tmp_path / "src").symlink_to(ROOT / "src")
    monkeypatch.chdir(tmp_path)
    runner, namespace, ran = CliRunner(), {"__name__": f"docs_{page.stem}"}, 0
    for lang, attrs, body in blocks(page.read_text(encoding="utf-8")):
        title = re.search(r'title="([^"]+)"', attrs)
        if lang == "toml" and title:
            (tmp_path / title.group(1)).write_text(body, encoding="utf-8")
        elif lang == "bash":
            for argv in commands(body):
                res = runner.invoke(app, argv[1:])
                assert res.exit_code == 0, f"{page.name}: {shlex.join(argv)}\n{res.output}"
                if "--out" in argv:
                    out = tmp_path / argv[argv.index("--out") + 1]
                    assert (out / "summary.json").is_file(), f"{shlex.join(argv)}: no summary"
                ran += 1
        elif lang == "python":
            exec(compile(body, f"{page.name} (python block)", "exec"), namespace)
            ran += 1
    assert ran > 0
