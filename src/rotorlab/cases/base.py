"""Case-study plumbing: validation rows, chapter registry, thesis reference values."""

from __future__ import annotations

import importlib
import math
import tomllib
from dataclasses import asdict, dataclass, field
from functools import lru_cache
from importlib import resources
from typing import Any

from rotorlab.report import Report

#: chapter key -> "module:function"; each function is ``run(outdir, *, quick=False)``.
CHAPTERS: dict[str, str] = {
    "chapter3": "rotorlab.cases.chapter3:run",
    "chapter4": "rotorlab.cases.chapter4:run",
    "chapter5": "rotorlab.cases.chapter5:run",
    "chapter6": "rotorlab.cases.chapter6:run",
    "diagnosis": "rotorlab.cases.diagnosis_ch3:run",
    "machining": "rotorlab.cases.machining:run",
    "chapter7": "rotorlab.cases.chapter7:run",
    "chapter8": "rotorlab.cases.chapter8:run",
    "chapter9": "rotorlab.cases.chapter9:run",
}


@dataclass
class ValidationRow:
    """One line of the validation table.

    Parameters
    ----------
    figure : str
        Where the thesis reports the value (``"Table 3.3, mode 1 (FE)"``).
    quantity : str
        What is compared, with its unit.
    thesis : str
        The thesis's value as reported (text, may be a range or a qualitative claim).
    ours : str
        Our computed value (text).
    tolerance : str
        The agreement we consider acceptable, and why.
    status : str
        ``"agrees"``, ``"differs"`` (explained in ``why``) or ``"qualitative"``.
    why : str
        Why the two differ (model choices, missing data, thesis inconsistencies).
    """

    figure: str
    quantity: str
    thesis: str
    ours: str
    tolerance: str
    status: str
    why: str = ""


@dataclass
class CaseOutput:
    """What a chapter's case study returns."""

    chapter: str
    rows: list[ValidationRow] = field(default_factory=list)
    report: Report | None = None
    summary: dict[str, Any] = field(default_factory=dict)

    def rows_as_dicts(self) -> list[dict]:
        return [asdict(r) for r in self.rows]


@lru_cache(maxsize=1)
def _thesis_table() -> dict:
    with resources.files("rotorlab.cases").joinpath("thesis_figures.toml").open("rb") as fh:
        return tomllib.load(fh)


def thesis_value(key: str) -> Any:
    """Return a value the thesis reports (for side-by-side comparison only).

    ``key`` is a dotted path into ``thesis_figures.toml`` (``"chapter3.fe_frequencies_hz"``).
    """
    node: Any = _thesis_table()
    for part in key.split("."):
        node = node[part]
    return node


def compare(ours: float, thesis: float, rel_tol: float) -> tuple[str, float]:
    """Return (status, relative difference) of ``ours`` against ``thesis``."""
    if thesis == 0 or not math.isfinite(ours):
        return "differs", float("nan")
    rel = (ours - thesis) / abs(thesis)
    return ("agrees" if abs(rel) <= rel_tol else "differs"), rel


def load_chapter(name: str):
    """Import and return the ``run`` function of a chapter."""
    mod, fn = CHAPTERS[name].split(":")
    return getattr(importlib.import_module(mod), fn)
