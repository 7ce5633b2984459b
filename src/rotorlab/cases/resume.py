"""Finished chapters of ``rotorlab reproduce`` kept in ``OUT/<chapter>/`` and reused on a rerun.

A chapter's directory gets, once the chapter has finished, a manifest ``chapter.json``
(written last, atomically) holding

* the settings that produced it (:func:`chapter_settings`: the rotorlab version, ``--quick``
  and a SHA-256 of the bundled configuration files and thesis figures),
* its validation rows, headline summary, run time and report fragment (JSON: the state of
  :class:`rotorlab.report.Report`, no pickle), so that the combined report and the validation
  document are rebuilt without recomputing,
* the name, size and SHA-256 of every file it wrote.

:func:`load_finished` reuses a chapter only if the manifest is readable, its settings equal the
current ones and every listed file is present and unchanged. :func:`start_chapter` prepares a
directory for a (re)computation: it removes the manifest first (so an interrupted run never
leaves a stale one), empties a directory started with other settings (or with ``force``), and
otherwise keeps it, so that the chapter's sweep stores resume their finished points.
"""

from __future__ import annotations

import contextlib
import hashlib
import importlib
import json
import os
import shutil
from functools import lru_cache
from importlib import resources
from pathlib import Path
from typing import Any

from rotorlab.cases.base import CaseOutput, ValidationRow
from rotorlab.core.result import jsonable

#: The manifest of a finished chapter (written last).
MANIFEST = "chapter.json"
#: Written when a chapter starts: the settings it was started with.
STARTED = ".started.json"
#: Not part of a chapter's outputs.
_NOT_OUTPUTS = {MANIFEST, STARTED, "error.log"}
#: Version of the manifest layout.
SCHEMA = 1


def _sha256(path: Path) -> str:
    h = hashlib.sha256()
    with path.open("rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


@lru_cache(maxsize=1)
def bundled_config_hash() -> str:
    """SHA-256 over the bundled configuration files (``rotorlab/data``) and
    ``cases/thesis_figures.toml``: name and contents of each, in sorted order."""
    h = hashlib.sha256()
    roots = [Path(str(resources.files("rotorlab.data")))]
    files = [p for r in roots for p in r.rglob("*")
             if p.is_file() and p.suffix in (".toml", ".json", ".npz", ".csv")]
    files.append(Path(str(resources.files("rotorlab.cases").joinpath("thesis_figures.toml"))))
    for p in sorted(files, key=lambda q: q.name):
        h.update(p.name.encode() + b"\0")
        h.update(_sha256(p).encode() + b"\0")
    return h.hexdigest()


def chapter_settings(quick: bool) -> dict[str, Any]:
    """What a reusable chapter must have been produced with.

    Parameters
    ----------
    quick : bool
        ``rotorlab reproduce --quick`` (coarser settings) or not.
    """
    from rotorlab import __version__

    return {"rotorlab_version": __version__, "quick": bool(quick),
            "config_sha256": bundled_config_hash()}


def _output_files(chapter_dir: Path) -> dict[str, dict[str, Any]]:
    files = {}
    for p in sorted(chapter_dir.rglob("*")):
        rel = p.relative_to(chapter_dir).as_posix()
        if p.is_file() and rel not in _NOT_OUTPUTS and not p.name.endswith(".lock"):
            files[rel] = {"bytes": p.stat().st_size, "sha256": _sha256(p)}
    return files


def _encode(v: Any) -> Any:
    """JSON form of a report's state: dataclass parts, sets, numpy values (no pickle)."""
    import dataclasses

    import numpy as np

    if dataclasses.is_dataclass(v) and not isinstance(v, type):
        cls = type(v)
        return {"__rl_dataclass__": f"{cls.__module__}:{cls.__qualname__}",
                "fields": {f.name: _encode(getattr(v, f.name)) for f in dataclasses.fields(v)}}
    if isinstance(v, (set, frozenset)):
        return {"__rl_set__": [_encode(x) for x in sorted(v, key=str)]}
    if isinstance(v, dict):
        if not all(isinstance(k, str) for k in v):
            raise TypeError("a report dict with non-string keys")
        return {k: _encode(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_encode(x) for x in v]
    if isinstance(v, np.ndarray):
        return _encode(v.tolist())
    if isinstance(v, np.generic):
        return v.item()
    if v is None or isinstance(v, (str, int, float, bool)):
        return v
    raise TypeError(f"a {type(v).__name__} in the report")


def _decode(v: Any) -> Any:
    if isinstance(v, list):
        return [_decode(x) for x in v]
    if isinstance(v, dict):
        if "__rl_set__" in v:
            return {_decode(x) for x in v["__rl_set__"]}
        if "__rl_dataclass__" in v:
            mod, qual = v["__rl_dataclass__"].split(":")
            if not mod.startswith("rotorlab.report"):
                raise ValueError(f"a report part of an unexpected class {mod}:{qual}")
            cls = getattr(importlib.import_module(mod), qual)
            return cls(**{k: _decode(x) for k, x in v["fields"].items()})
        return {k: _decode(x) for k, x in v.items()}
    return v


def _report_state(report) -> dict | None:
    if report is None:
        return None
    if hasattr(report, "to_dict"):
        return {"format": "to_dict", "data": report.to_dict()}
    return {"format": "vars", "data": _encode(dict(vars(report)))}


def _report_from_state(state: dict | None):
    from rotorlab.report import Report

    if state is None:
        return None
    if state["format"] == "to_dict" and hasattr(Report, "from_dict"):
        return Report.from_dict(state["data"])
    if state["format"] == "vars" and not hasattr(Report, "from_dict"):
        probe = vars(Report("probe"))
        if set(state["data"]) != set(probe):
            raise ValueError("the report fragment was written by another report format")
        obj = Report.__new__(Report)
        obj.__dict__.update(_decode(state["data"]))
        return obj
    raise ValueError("the report fragment was written by another report format")


def _write_json_atomic(path: Path, data: Any) -> None:
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(json.dumps(data), encoding="utf-8")
    os.replace(tmp, path)


def _owned(chapter_dir: Path) -> bool:
    return (chapter_dir / STARTED).is_file() or (chapter_dir / MANIFEST).is_file()


def start_chapter(chapter_dir: str | Path, settings: dict[str, Any], force: bool = False) -> str:
    """Prepare ``chapter_dir`` for computing a chapter; return what was done (for the log).

    Parameters
    ----------
    chapter_dir : path
        ``OUT/<chapter>``.
    settings : dict
        :func:`chapter_settings` of this run.
    force : bool
        Recompute from scratch: empty the directory (if rotorlab made it) or, in a directory
        rotorlab did not mark, remove its sweep stores (as without ``force``: its settings
        are unknown).
    """
    d = Path(chapter_dir)
    (d / MANIFEST).unlink(missing_ok=True)
    (d / "error.log").unlink(missing_ok=True)  # a previous failure's traceback
    started = None
    with contextlib.suppress(OSError, ValueError):
        started = json.loads((d / STARTED).read_text(encoding="utf-8")).get("settings")
    what = "fresh"
    if d.is_dir() and any(d.iterdir()):
        if force or started != settings:
            if started is not None:
                shutil.rmtree(d)
            else:  # not marked (an older rotorlab, unknown settings): only its sweep stores go
                for sub in d.iterdir():
                    if sub.is_dir() and "store" in sub.name:
                        shutil.rmtree(sub)
            what = ("recomputed from scratch" if force else
                    "started with other settings: emptied" if started is not None else
                    "made without recorded settings: its sweep stores are recomputed")
        elif started is not None:
            what = "resumed (finished sweep points are kept)"
    d.mkdir(parents=True, exist_ok=True)
    _write_json_atomic(d / STARTED, {"settings": settings})
    return what


def save_finished(chapter_dir: str | Path, output: CaseOutput, settings: dict[str, Any],
                  seconds: float) -> bool:
    """Write the manifest of a finished chapter; False (nothing written) if its report cannot
    be stored as JSON (the chapter then runs again next time).

    Parameters
    ----------
    chapter_dir : path
        ``OUT/<chapter>``.
    output : CaseOutput
        What the chapter returned.
    settings : dict
        :func:`chapter_settings` of this run.
    seconds : float
        The chapter's run time (s).
    """
    d = Path(chapter_dir)
    d.mkdir(parents=True, exist_ok=True)
    try:
        data = {"schema": SCHEMA, "chapter": output.chapter, "settings": settings,
                "seconds": float(seconds), "summary": jsonable(output.summary),
                "validation": output.rows_as_dicts(), "report": _report_state(output.report),
                "files": _output_files(d)}
        _write_json_atomic(d / MANIFEST, data)
    except (TypeError, ValueError, OSError):
        (d / (MANIFEST + ".tmp")).unlink(missing_ok=True)
        return False
    return True


def load_finished(chapter_dir: str | Path, settings: dict[str, Any]
                  ) -> tuple[CaseOutput | None, dict[str, Any] | str]:
    """The finished chapter in ``chapter_dir`` if it can be reused, else why not.

    Parameters
    ----------
    chapter_dir : path
        ``OUT/<chapter>``.
    settings : dict
        :func:`chapter_settings` of this run.

    Returns
    -------
    (CaseOutput, manifest) or (None, reason)
        The rebuilt output (rows, report fragment, summary) with the manifest; or ``None``
        and a short reason (``"not finished"``, ``"made by rotorlab 0.0.9"``...).
    """
    d = Path(chapter_dir)
    try:
        man = json.loads((d / MANIFEST).read_text(encoding="utf-8"))
    except FileNotFoundError:
        return None, "not finished"
    except (OSError, ValueError):
        return None, "its manifest is unreadable"
    if not isinstance(man, dict) or man.get("schema") != SCHEMA:
        return None, "its manifest has another layout"
    old = man.get("settings", {})
    if old.get("rotorlab_version") != settings["rotorlab_version"]:
        return None, f"made by rotorlab {old.get('rotorlab_version')}, this is {settings['rotorlab_version']}"
    if old.get("quick") != settings["quick"]:
        return None, "made " + ("with" if old.get("quick") else "without") + " --quick"
    if old != settings:
        return None, "made from other bundled configuration files"
    for rel, info in man.get("files", {}).items():
        p = d / rel
        if not p.is_file():
            return None, f"its output {rel} is missing"
        if p.stat().st_size != info["bytes"] or _sha256(p) != info["sha256"]:
            return None, f"its output {rel} has changed"
    try:
        rows = [ValidationRow(**r) for r in man["validation"]]
        report = _report_from_state(man.get("report"))
    except (TypeError, KeyError, ValueError) as exc:
        return None, f"its stored rows or report cannot be read ({exc})"
    return CaseOutput(man["chapter"], rows=rows, report=report, summary=man["summary"]), man


__all__ = ["MANIFEST", "bundled_config_hash", "chapter_settings", "load_finished",
           "save_finished", "start_chapter"]
