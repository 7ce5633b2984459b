"""``rotorlab lobes``: stability lobe diagrams of turning, boring and milling (thesis ch. 7-9).

The config is a TOML file with a ``[lobes]`` table (:class:`rotorlab.machining.spec.LobesSpec`)
holding a ``[lobes.process]`` table (``process = "turning" | "boring" | "milling"`` and its
parameters) and optionally ``[lobes.sweep]`` (a second parameter such as ``tool_location``).
Bundled examples: ``src/rotorlab/data/lobes_*.toml``.
"""

from __future__ import annotations

import warnings
from pathlib import Path

import typer

from rotorlab.cli.common import check_out_dir, echo_summary, guarded, staged_output, write_summary
from rotorlab.core import budget
from rotorlab.core.interrupt import keeps_store

_HELP = """Stability lobes (critical depth of cut versus spindle speed) of a machining process.

Writes lobes.nc, summary.json and report.html into --out. With a [lobes.sweep] table one
diagram is computed per value through the sweep engine (resumable store in OUT/sweep_store).

Example: rotorlab lobes src/rotorlab/data/lobes_milling_ch9.toml --out results/lobes --method spectral
"""


def _run(config: Path, out: Path, method: str | None, resolution: int | None, workers: int) -> dict:
    from rotorlab.machining.lobes import compute_lobes
    from rotorlab.machining.spec import LobesSpec
    from rotorlab.report import Report

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        spec = LobesSpec.from_toml(config, section="lobes")
        changes = {}
        if method is not None:
            changes["method"] = method
        if resolution is not None:
            changes["resolution"] = resolution
        if changes:
            spec = spec.replace(**changes)
    notes = sorted({str(w.message) for w in caught})
    for n in notes:
        typer.echo(f"warning: {n}", err=True)
    store = (Path(out) / "sweep_store") if spec.sweep is not None else None
    result = compute_lobes(spec, store_dir=store, workers=workers)
    summary = result.summary()
    summary["warnings"] = notes
    summary["config"] = str(config)
    with staged_output(out) as stage:
        result.save(stage / "lobes.nc")
        write_summary(stage / "summary.json", summary)
        rep = Report(f"Stability lobes: {config.name}")
        rep.section("Lobes", f"process {spec.process.process}, method {spec.method}, "
                             f"resolution {spec.resolution or 'default'}, speeds "
                             f"{spec.speed_min_rpm:g}-{spec.speed_max_rpm:g} rpm.")
        if notes:
            rep.text("Warnings: " + " ".join(notes))
        rows = [{"value": p["value"], "min critical depth (mm)":
                 None if p["min_depth_m"] is None else 1e3 * p["min_depth_m"],
                 "speed at min (rpm)": p["speed_at_min_rpm"]} for p in summary["per_value"]]
        rep.table(rows)
        import matplotlib.pyplot as plt

        ax = result.plot()
        rep.figure(ax.figure, "Critical depth of cut versus spindle speed (below the curve: stable).")
        plt.close(ax.figure)
        rep.write(stage / "report.html")
    return summary


def register(app: typer.Typer) -> None:
    """Add the ``lobes`` command to ``app``."""

    @app.command("lobes", help=_HELP)
    @guarded
    def lobes_cmd(
        config: Path = typer.Argument(..., help="TOML file with a \\[lobes] table."),
        out: Path = typer.Option(Path("results/lobes"), "--out", help="Output directory."),
        method: str = typer.Option(None, "--method",
                                   help="semi0, semi1, full, spectral or tlusty (overrides the config)."),
        resolution: int = typer.Option(None, "--resolution",
                                       help="Steps per period m, or collocation intervals (spectral)."),
        workers: int = typer.Option(1, "--workers", help="Sweep worker processes."),
        yes: bool = typer.Option(False, "--yes", help=budget.YES_HELP),
    ):
        check_out_dir(out)
        with budget.confirm_long(yes), keeps_store(out / "sweep_store", "lobe diagrams"):
            summary = _run(config, out, method, resolution, workers)
        echo_summary({"min_critical_depth_m": summary["min_critical_depth_m"],
                      "process": summary["process"], "method": summary["method"], "out": str(out)})
