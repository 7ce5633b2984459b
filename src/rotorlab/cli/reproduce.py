"""``rotorlab reproduce``: run the thesis case studies and write the HTML report."""

from __future__ import annotations

import time
import traceback
from pathlib import Path

import typer

from rotorlab.cli.common import (
    INPUT_ERRORS,
    NUMERIC_ERRORS,
    check_out_dir,
    check_out_file,
    fail,
    guarded,
    write_summary,
)


def register(app: typer.Typer) -> None:
    @app.command("reproduce")
    @guarded
    def reproduce(
        only: list[str] = typer.Option(None, "--only", help="Chapter(s) to run, e.g. chapter3."),
        out: Path = typer.Option(Path("results"), "--out", help="Output directory."),
        quick: bool = typer.Option(False, "--quick", help="Coarser settings (for smoke tests)."),
        validation_md: Path = typer.Option(
            None, "--validation-md", help="Also write the validation table to this markdown file."),
    ):
        """Run the thesis case studies on the bundled defaults; write report.html and summary.json.

        Example: rotorlab reproduce --only chapter3 --out results/
        """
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
        report = Report("rotorlab: thesis case studies")
        report.text("Each section runs one chapter's case studies on the bundled defaults and "
                    "compares the results with the figures the thesis reports.")
        summary: dict = {"chapters": {}, "failed": []}
        outputs = []
        for ch in chapters:
            typer.echo(f"[reproduce] {ch} ...", err=True)
            t0 = time.perf_counter()
            try:
                res = load_chapter(ch)(out / ch, quick=quick)
            except (*INPUT_ERRORS, *NUMERIC_ERRORS, ModuleNotFoundError) as exc:
                summary["failed"].append({"chapter": ch, "error": f"{type(exc).__name__}: {exc}"})
                report.section(ch, f"FAILED: {type(exc).__name__}: {exc}")
                typer.echo(f"[reproduce] {ch} failed: {exc}", err=True)
                continue
            except Exception as exc:  # report, keep the other chapters
                summary["failed"].append({"chapter": ch, "error": traceback.format_exc()})
                report.section(ch, f"FAILED with an internal error: {exc!r}")
                typer.echo(f"[reproduce] {ch} failed: {exc!r}", err=True)
                continue
            dt = time.perf_counter() - t0
            outputs.append(res)
            summary["chapters"][ch] = {"seconds": round(dt, 2), **res.summary,
                                       "validation": res.rows_as_dicts()}
            if res.report is not None:
                report.extend(res.report)
            typer.echo(f"[reproduce] {ch} done in {dt:.1f} s", err=True)
        write_summary(out / "summary.json", summary)
        path = report.write(out / "report.html")
        write_validation_md(out / "validation.md", outputs)
        if validation_md is not None:
            write_validation_md(validation_md, outputs)
        typer.echo(f"report: {path}")
        if summary["failed"]:
            raise typer.Exit(1)
