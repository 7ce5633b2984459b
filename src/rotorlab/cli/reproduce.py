"""``rotorlab reproduce``: run the thesis case studies and write the HTML report."""

from __future__ import annotations

import logging
import time
import traceback
from pathlib import Path

import typer

from rotorlab.cli.common import (
    INPUT_ERRORS,
    NUMERIC_ERRORS,
    check_out_dir,
    check_out_file,
    echo_written,
    fail,
    guarded,
    write_summary,
)
from rotorlab.core.interrupt import Interrupted
from rotorlab.core.progress import logging_closed, setup_logging

_log = logging.getLogger("rotorlab.reproduce")


def register(app: typer.Typer) -> None:
    @app.command("reproduce")
    @guarded
    @logging_closed
    def reproduce(
        only: list[str] = typer.Option(None, "--only", help="Chapter(s) to run, e.g. chapter3."),
        out: Path = typer.Option(Path("results"), "--out", help="Output directory."),
        quick: bool = typer.Option(False, "--quick", help="Coarser settings (for smoke tests)."),
        validation_md: Path = typer.Option(
            None, "--validation-md", help="Also write the validation table to this markdown file."),
        force: bool = typer.Option(
            False, "--force", help="Recompute every chapter (default: reuse the chapters "
            "finished in --out by this rotorlab version with the same settings)."),
    ):
        """Run the thesis case studies on the bundled defaults; write report.html and summary.json.

        A rerun on the same --out reuses the chapters finished there by the same rotorlab
        version with the same settings (--quick or not, bundled configuration files), and an
        interrupted chapter resumes its finished sweep points; --force recomputes everything.

        Example: rotorlab reproduce --only chapter3 --out results/
        """
        from rotorlab.cases import resume
        from rotorlab.cases.base import CHAPTERS, load_chapter
        from rotorlab.cases.validation_doc import write_validation_md
        from rotorlab.report import Report

        chapters = list(only) if only else list(CHAPTERS)
        for ch in chapters:
            if ch not in CHAPTERS:
                import difflib

                close = difflib.get_close_matches(ch, list(CHAPTERS), n=1)
                hint = f" Did you mean '{close[0]}'?" if close else ""
                fail(f"--only must name one of {sorted(CHAPTERS)}. Got '{ch}'.{hint} "
                     "Fix: pick a chapter from the list.")
        check_out_dir(out)
        check_out_file(validation_md, "--validation-md")
        out.mkdir(parents=True, exist_ok=True)
        setup_logging(out / "reproduce.log")  # stage lines on stderr and in OUT/reproduce.log
        report = Report("rotorlab: thesis case studies")
        report.text("Each section runs one chapter's case studies on the bundled defaults and "
                    "compares the results with the figures the thesis reports.")
        settings = resume.chapter_settings(quick)
        summary: dict = {"chapters": {}, "failed": [], "settings": settings}
        outputs = []
        reused: list[str] = []
        for ch in chapters:
            if not force:
                res, man = resume.load_finished(out / ch, settings)
                if res is not None:
                    _log.info("[reproduce] %s reused (finished in %s)", ch, out / ch)
                    reused.append(ch)
                    outputs.append(res)
                    summary["chapters"][ch] = {"seconds": man["seconds"], "reused": True,
                                               **res.summary, "validation": res.rows_as_dicts()}
                    if res.report is not None:
                        report.extend(res.report, rows=res.rows, key=ch)
                    continue
                if man != "not finished" or (out / ch / resume.STARTED).exists():
                    _log.info("[reproduce] %s not reused: %s", ch, man)
            how = resume.start_chapter(out / ch, settings, force=force)
            _log.info("[reproduce] %s ... (%s)", ch, how)
            t0 = time.perf_counter()
            try:
                res = load_chapter(ch)(out / ch, quick=quick)
            except KeyboardInterrupt:
                done = ", ".join(c for c in chapters if c in summary["chapters"]) or "none"
                raise Interrupted(f"chapters finished before {ch}: {done} (kept in {out}); "
                                  "report.html and summary.json are written at the end, so "
                                  "they were not: run the same command again: it reuses the "
                                  f"finished chapters and resumes {ch}'s finished sweep "
                                  "points.") from None
            except Exception as exc:  # report it, keep the other chapters
                failure = _failure(ch, exc, out / ch)
                summary["failed"].append(failure)
                report.section(ch, f"FAILED ({failure['kind']}): {failure['error']}\n\n"
                               f"What to do: {failure['what_to_do']}")
                _log.info("[reproduce] %s failed: %s", ch, failure["error"])
                continue
            dt = time.perf_counter() - t0
            if not resume.save_finished(out / ch, res, settings, dt):
                _log.info("[reproduce] %s: its report cannot be stored; it runs again next "
                          "time", ch)
            outputs.append(res)
            summary["chapters"][ch] = {"seconds": round(dt, 2), "reused": False, **res.summary,
                                       "validation": res.rows_as_dicts()}
            if res.report is not None:
                report.extend(res.report, rows=res.rows, key=ch)
            _log.info("[reproduce] %s done in %.1f s", ch, dt)
        summary["n_chapters"], summary["n_failed"] = len(chapters), len(summary["failed"])
        write_summary(out / "summary.json", summary)
        path = report.write(out / "report.html")
        write_validation_md(out / "validation.md", outputs)
        if validation_md is not None and not summary["failed"]:
            write_validation_md(validation_md, outputs)
        computed = [c for c in chapters if c in summary["chapters"] and c not in reused]
        if reused:
            typer.echo(f"reused: {', '.join(reused)} (finished earlier in {out} by rotorlab "
                       f"{settings['rotorlab_version']} with the same settings; --force "
                       "recomputes them)")
        typer.echo(f"computed: {', '.join(computed) or 'none'}")
        written = [path, out / "summary.json", out / "validation.md", out / "reproduce.log"]
        if validation_md is not None and not summary["failed"]:
            written.append(validation_md)
        echo_written(out, written + [out / c for c in chapters] + [out / "cache"])
        if summary["failed"]:
            names = ", ".join(f"{f['chapter']} ({f['kind']})" for f in summary["failed"])
            kept = (f" {validation_md} was not rewritten (it would lose the failed chapters' "
                    "rows)." if validation_md is not None else "")
            typer.echo(f"error: {len(summary['failed'])} of {len(chapters)} chapters failed: "
                       f"{names}. Each failure and what to do is in {path} and "
                       f"{out / 'summary.json'}; tracebacks in OUT/<chapter>/error.log.{kept}",
                       err=True)
            raise typer.Exit(1)


def _failure(chapter: str, exc: Exception, chapter_dir: Path) -> dict:
    """Classify a chapter's failure and say what to do about it; the traceback goes to
    ``chapter_dir/error.log``."""
    from rotorlab.core.errors import PointsFailedError

    chapter_dir.mkdir(parents=True, exist_ok=True)
    log = chapter_dir / "error.log"
    log.write_text(traceback.format_exc(), encoding="utf-8")
    one_line = f"{type(exc).__name__}: {exc}".strip()
    rerun = f"rotorlab reproduce --only {chapter}"
    if isinstance(exc, PointsFailedError):
        kind, todo = "simulations failed", (f"the message names the first distinct errors; "
                                            f"fix the cause, then `{rerun}`.")
    elif isinstance(exc, ModuleNotFoundError):
        kind, todo = "missing package", ("install the optional extras: `pip install -c "
                                         "constraints.txt -e \".[test,ml]\"`, then "
                                         f"`{rerun}`.")
    elif isinstance(exc, INPUT_ERRORS):
        kind, todo = "bad bundled configuration", (f"the message names the field; `{rerun}` "
                                                   f"after fixing it (traceback in {log}).")
    elif isinstance(exc, NUMERIC_ERRORS):
        kind, todo = "numerical trouble", (f"the message says where; see {log}, then `{rerun}`.")
    elif isinstance(exc, MemoryError):
        kind, todo = "out of memory", f"close other programs or run `{rerun} --quick`."
    else:
        kind, todo = "internal error", (f"this is a bug in rotorlab: please report it with "
                                        f"{log} (the traceback); `{rerun}` repeats it alone.")
    return {"chapter": chapter, "kind": kind, "error": one_line, "what_to_do": todo,
            "log": str(log)}
