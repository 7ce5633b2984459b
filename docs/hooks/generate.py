"""mkdocs hook: pages generated at build time (nothing of it is written into ``docs/``).

* ``reference/config.md`` -- the configuration reference, from the pydantic specs
  (``docs/gen_config_reference.py``);
* ``reference/api/<package>.md`` -- one API page per package, every public module rendered
  by mkdocstrings from its numpydoc docstrings;
* ``reference/cli.md`` -- every command's ``--help``;
* ``performance.md`` -- the performance table, the ``## Performance`` section of README.md.
"""

from __future__ import annotations

import logging
import re
import sys
from pathlib import Path

from mkdocs.structure.files import File

ROOT = Path(__file__).resolve().parents[2]
SRC = ROOT / "src" / "rotorlab"

#: packages in the API reference, in reading order, with a one-line title.
API_PACKAGES = {
    "core": "specs, units, results, errors, budgets",
    "rotor": "finite-element and discrete rotors, bearings, cracks, run-ups",
    "signal": "spectrograms and estimators",
    "diagnosis": "crack and rub diagnosis",
    "stability": "delay-system stability methods",
    "machining": "turning, boring and milling: lobes, cutting simulation, chatter control",
    "control": "H-infinity, mu, loop shaping, LPV, fractional and adaptive control",
    "avc": "active vibration control of the chapter-5 rotor",
    "sweep": "parameter sweeps on a process pool or dask",
    "ml": "chatter-detection CNN and features",
    "report": "HTML reports and their browser check",
    "cases": "the thesis case studies",
}


def _modules(package: str) -> list[str]:
    base = SRC / package
    names = []
    for path in sorted(base.rglob("*.py")):
        rel = path.relative_to(SRC.parent).with_suffix("")
        parts = list(rel.parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        if any(p.startswith("_") for p in parts) or "__pycache__" in parts:
            continue
        names.append(".".join(parts))
    return names


def api_page(package: str) -> str:
    modules = _modules(package)
    lines = [f"# `rotorlab.{package}`: {API_PACKAGES[package]}", ""]
    lines += ["::: rotorlab." + package, "    options:", "      members: false",
              "      show_root_heading: false", "      show_root_toc_entry: false", ""]
    for mod in modules:
        if mod == f"rotorlab.{package}":
            continue
        lines += [f"::: {mod}", "    options:", "      show_root_heading: true",
                  "      heading_level: 2", ""]
    return "\n".join(lines)


def performance_page() -> str:
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    start = text.index("## Performance")
    end = text.find("\n## ", start + 3)
    section = text[start:end if end > 0 else None].replace("## Performance", "# Performance", 1)
    return (section.rstrip() + "\n\nThis page is the README's performance section, copied at "
            "every documentation build.\n")


def cli_page() -> str:
    from typer.testing import CliRunner

    from rotorlab.cli.main import app

    env = {"COLUMNS": "100", "TERM": "dumb", "NO_COLOR": "1", "_TYPER_FORCE_DISABLE_TERMINAL": "1"}
    runner = CliRunner()
    top = runner.invoke(app, ["--help"], env=env).output
    names = [c.name for c in app.registered_commands if c.name] or []
    lines = ["# Command line", "", "Generated from `rotorlab --help` at every documentation "
             "build.", "", "```text", top.rstrip(), "```", ""]
    for name in names:
        out = runner.invoke(app, [name, "--help"], env=env).output
        lines += [f"## `rotorlab {name}`", "", "```text", out.rstrip(), "```", ""]
    return "\n".join(lines)


class _DocstringNotes(logging.Filter):
    """Count docstring-format notes from the API pages as INFO, not as strict-mode warnings.

    ``--strict`` is for these pages (broken links, missing files, bad nav); the docstrings'
    format is checked by ruff and the doctests. A griffe parse note or an unresolved
    cross-reference *inside a docstring of src/* (e.g. a doctest output ``[0.0, 0.03]`` read
    as a markdown reference) is still printed, at INFO, and counted in the build's last line.
    """

    pattern = re.compile(r"griffe:|from \S*src/rotorlab/\S*py:\d+: .*cross-reference")
    count = 0

    def filter(self, record):
        if record.levelno == logging.WARNING and self.pattern.search(record.getMessage()):
            record.levelno, record.levelname = logging.INFO, "INFO"
            record.msg, record.args = "docstring note: " + record.getMessage(), ()
            type(self).count += 1
        return True


def on_startup(command, dirty):
    for handler in logging.getLogger("mkdocs").handlers:
        if not any(isinstance(f, _DocstringNotes) for f in handler.filters):
            handler.addFilter(_DocstringNotes())


def on_post_build(config):
    if _DocstringNotes.count:
        logging.getLogger("mkdocs.hooks").info(
            "%d docstring-format notes in src/ (shown above as INFO)", _DocstringNotes.count)


def on_files(files, config):
    sys.path.insert(0, str(ROOT / "docs"))
    try:
        from gen_config_reference import generate
    finally:
        sys.path.pop(0)
    files.append(File.generated(config, "reference/config.md", content=generate()))
    files.append(File.generated(config, "performance.md", content=performance_page()))
    files.append(File.generated(config, "reference/cli.md", content=cli_page()))
    for package in API_PACKAGES:
        files.append(File.generated(config, f"reference/api/{package}.md",
                                    content=api_page(package)))
    return files
