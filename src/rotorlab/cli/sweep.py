"""``rotorlab sweep``: run a named analysis over a parameter grid described in a TOML file.

The sweep file::

    [sweep]
    analysis = "runup"                 # a registered analysis (rotorlab.sweep.analyses)
    base = "base.toml"                 # relative to this file; or an inline [base] table
    zip = ["a.x", "b.y"]               # optional: axes that advance together
    [sweep.grid]
    "crack.depth_ratio" = [0.1, 0.2, 0.3]
    "bearing.clearance" = ["20 um", "40 um"]
"""

from __future__ import annotations

import difflib
import json
from pathlib import Path
from typing import Any

import typer

from rotorlab.cli.common import (
    check_out_dir,
    echo_summary,
    echo_written,
    guarded,
    staged_output,
    write_summary,
)
from rotorlab.core import budget
from rotorlab.core.errors import ConfigError, message
from rotorlab.core.interrupt import keeps_store
from rotorlab.core.spec import read_toml

_SWEEP_KEYS = {"analysis", "base", "grid", "zip", "batch_size", "workers"}
_TOP_KEYS = {"sweep", "base"}

HELP = (
    "Run an analysis over a parameter grid (resumable; local processes or dask).\n\n"
    "Example:\n\n"
    "  rotorlab sweep crack_sweep.toml --out results/crack --workers 2\n\n"
    "  rotorlab sweep crack_sweep.toml --out results/crack --scheduler tcp://10.0.0.5:8786\n\n"
    "The sweep file has a \\[sweep] table with `analysis` (runup, modal, lobes, "
    "demo.oscillator...), `base` (a TOML file relative to the sweep file, or an inline "
    "\\[base] table) and a \\[sweep.grid] table mapping dotted config paths to lists of "
    "values (units allowed, e.g. \"20 um\"); optional `zip = [...]` lists axes that advance "
    "together.\n\n"
    "Writes DIR/store (resumable: run the same command again after an interruption), "
    "DIR/sweep.nc, DIR/summary.json and DIR/report.html. DASK_SCHEDULER_ADDRESS is used if "
    "--scheduler is not given.\n\n"
    "A scheduler without TLS lets anyone who reaches its port run code on the workers: bind "
    "it to a private interface (dask scheduler --host 10.0.0.5) and use TLS "
    "(dask scheduler --protocol tls --tls-ca-file ca.pem --tls-cert s.pem --tls-key s.key), "
    "then: rotorlab sweep FILE --scheduler tls://10.0.0.5:8786 --tls-ca-file ca.pem "
    "--tls-cert client.pem --tls-key client.key (or set distributed.comm.tls.* in the dask "
    "configuration and give only the tls:// address)."
)


def _unknown(keys, allowed, where: str, path: Path) -> None:
    for k in keys:
        if k not in allowed:
            close = difflib.get_close_matches(k, sorted(allowed), n=1)
            hint = f"did you mean '{close[0]}'?" if close else f"allowed: {sorted(allowed)}."
            raise ConfigError(f"{path}: " + message(f"The key '{k}' in {where}", "a known key",
                                                    k, hint))


def load_sweep_file(path: str | Path) -> dict[str, Any]:
    """Parse a sweep file into ``analysis``, ``base`` (dict or None), ``grid`` and options.

    Raises
    ------
    ConfigError
        Missing [sweep] table or analysis, unknown keys, unreadable base file, bad grid.
    """
    from rotorlab.sweep.grid import Grid

    path = Path(path)
    data = read_toml(path)
    _unknown(data, _TOP_KEYS, "the sweep file", path)
    if "sweep" not in data or not isinstance(data["sweep"], dict):
        raise ConfigError(f"{path}: " + message("The sweep file", "a [sweep] table", sorted(data),
                                                "add [sweep] with analysis and [sweep.grid]."))
    sw = data["sweep"]
    _unknown(sw, _SWEEP_KEYS, "[sweep]", path)
    if not isinstance(sw.get("analysis"), str):
        raise ConfigError(f"{path}: " + message("The key 'sweep.analysis'", "the name of an "
                                                "analysis", sw.get("analysis"),
                                                "write analysis = \"runup\"."))
    if "base" in sw and "base" in data:
        raise ConfigError(f"{path}: " + message("The base configuration", "given once",
                                                "both sweep.base and a [base] table",
                                                "keep one of them."))
    base = None
    if "base" in sw:
        if not isinstance(sw["base"], str):
            raise ConfigError(f"{path}: " + message("The key 'sweep.base'", "a file name",
                                                    sw["base"], "write base = \"base.toml\"."))
        base = read_toml(path.parent / sw["base"])
    elif "base" in data:
        base = data["base"]
    if not isinstance(sw.get("grid"), dict):
        raise ConfigError(f"{path}: " + message("The [sweep.grid] table", "present, mapping "
                                                "dotted paths to lists", sw.get("grid"),
                                                "add [sweep.grid] with e.g. \"crack.depth_ratio\""
                                                " = [0.1, 0.2]."))
    try:
        grid = Grid(sw["grid"], zipped=sw.get("zip"))
    except ConfigError:
        raise
    except Exception as exc:
        raise ConfigError(f"{path}: {exc}") from None
    return {"analysis": sw["analysis"], "base": base, "grid": grid,
            "batch_size": sw.get("batch_size"), "workers": sw.get("workers")}


def sweep_command(
    config: Path = typer.Argument(..., help="The sweep TOML file."),
    out: Path = typer.Option(None, "--out", help="Output directory (default results/<name>)."),
    scheduler: str = typer.Option(None, "--scheduler",
                                  help="Dask scheduler address, e.g. tcp://127.0.0.1:8786 or "
                                  "tls://10.0.0.5:8786."),
    tls_ca_file: Path = typer.Option(None, "--tls-ca-file", help="TLS: PEM file of the CA "
                                     "that signed the scheduler's and the client's "
                                     "certificates (makes the address tls://)."),
    tls_cert: Path = typer.Option(None, "--tls-cert",
                                  help="TLS: PEM file of this client's certificate."),
    tls_key: Path = typer.Option(None, "--tls-key", help="TLS: PEM file of this client's "
                                 "private key (if not in --tls-cert)."),
    workers: int = typer.Option(None, "--workers", help="Local worker processes."),
    batch_size: int = typer.Option(None, "--batch-size",
                                   help="Points per task (default: adapted to the cost)."),
    no_resume: bool = typer.Option(False, "--no-resume",
                                   help="Discard finished points in DIR/store and start over."),
    force: bool = typer.Option(False, "--force", help="Reuse a store made by another grid "
                               "or base (keeps finished points that are in the new grid)."),
    retry_failed: bool = typer.Option(False, "--retry-failed",
                                      help="Compute the failed points again."),
    progress: bool = typer.Option(None, "--progress/--no-progress",
                                  help="Progress bar on stderr (default: if a terminal)."),
    yes: bool = typer.Option(False, "--yes", help=budget.YES_HELP),
) -> None:
    import os

    from rotorlab.report import Report
    from rotorlab.sweep.engine import check_scheduler_address, run_sweep
    from rotorlab.sweep.security import scheduler_security

    out = Path(out) if out is not None else Path("results") / Path(config).stem
    check_out_dir(out)
    if scheduler is not None:
        scheduler = check_scheduler_address(scheduler)
    elif os.environ.get("DASK_SCHEDULER_ADDRESS"):
        scheduler = check_scheduler_address(os.environ["DASK_SCHEDULER_ADDRESS"])
    scheduler, security = scheduler_security(scheduler, ca_file=tls_ca_file, cert=tls_cert,
                                             key=tls_key)
    spec = load_sweep_file(config)
    with budget.confirm_long(yes), keeps_store(out / "store"):
        result = run_sweep(
            spec["analysis"], spec["grid"], out / "store", base=spec["base"],
            batch_size=batch_size if batch_size is not None else spec["batch_size"],
            workers=workers if workers is not None else spec["workers"], scheduler=scheduler,
            security=security,
            progress=True if progress is None else ("always" if progress else False),
            resume=not no_resume, force=force, retry_failed=retry_failed)
    summary = result.summary()
    summary["analysis"] = spec["analysis"]
    with staged_output(out) as stage:
        result.save(stage / "sweep.nc")
        write_summary(stage / "summary.json", summary)
        report = Report(f"Sweep: {spec['analysis']}")
        report.section("Summary", f"{summary['n_ok']} of {summary['n_points']} points done, "
                       f"{summary['n_failed']} failed, {summary['n_pending']} pending; "
                       f"{summary['points_computed']} computed in this run at "
                       f"{summary['points_per_s']:.1f} points/s ({summary['backend']}, "
                       f"{summary['workers']} workers, {summary['tasks']} tasks).")
        report.table({k: v for k, v in summary.items() if not isinstance(v, dict)})
        report.code(json.dumps(spec["grid"].to_dict(), indent=1))
        if result.scalar_metrics:
            axs = result.plot()
            report.section("Metrics", "Each scalar metric against the first axis; one line "
                           "per value of the second axis (further axes at their first value).")
            report.figure(axs[0].figure, caption="Scalar metrics over the grid.", interactive=True)
        failures = result.failures()
        if failures:
            report.section("Failed points", f"{result.failure_message()} What to do: fix the "
                           "cause and rerun with --retry-failed (finished points are kept). "
                           f"The first 20 failed points:")
            report.table(failures[:20])
        report.write(stage / "report.html")
    echo_summary(summary, ["n_points", "n_ok", "n_failed", "n_pending", "points_per_s"])
    echo_written(out, [out / "report.html", out / "summary.json", out / "sweep.nc",
                       out / "store"])
    if summary["n_failed"]:
        typer.echo(f"error: {result.failure_message()} Fix: correct the cause, then rerun the "
                   "same command with --retry-failed (finished points are kept).", err=True)
        raise typer.Exit(1)


def register(app: typer.Typer) -> None:
    """Add the ``sweep`` command to the ``rotorlab`` application."""
    app.command("sweep", help=HELP)(guarded(sweep_command))
