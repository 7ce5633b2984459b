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

from rotorlab.cli.common import (
    check_out_dir,
    echo_summary,
    echo_written,
    guarded,
    staged_output,
    write_summary,
)
from rotorlab.core import budget
from rotorlab.core.interrupt import keeps_store

_HELP = """Stability lobes (critical depth of cut versus spindle speed) of a machining process.

Writes lobes.nc, lobes.csv (every boundary: speed, depth, type, direction, chatter frequency,
error estimate), summary.json and report.html into --out. Every boundary carries an error
estimate; the spectral method refines until it is within the tolerance (default 0.5 % of the
depth). The process may be a thesis process (turning, boring, milling), a general modal
structure (process = "modal", [[lobes.process.modes]] tables) or a measured tap-test FRF
(process = "frf", file = CSV with units or UFF 58). With a [lobes.sweep] table one diagram is
computed per value through the sweep engine (resumable store in OUT/sweep_store).

Example: rotorlab lobes src/rotorlab/data/lobes_milling_ch9.toml --out results/lobes --method spectral
"""


def _run(config: Path, out: Path, method: str | None, resolution: int | None, workers: int,
         tolerance: float | None = None, pocket_depth: str | None = None) -> dict:
    from rotorlab.machining.lobes import compute_lobes
    from rotorlab.machining.spec import LobesSpec

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        spec = LobesSpec.from_toml(config, section="lobes")
        changes = {}
        if method is not None:
            changes["method"] = method
        if resolution is not None:
            changes["resolution"] = resolution
        if tolerance is not None:
            changes["tolerance"] = tolerance
        if pocket_depth is not None:
            changes["pocket_depth"] = pocket_depth
        if changes:
            spec = spec.replace(**changes)
    notes = sorted({str(w.message) for w in caught})
    for n in notes:
        typer.echo(f"warning: {n}", err=True)
    store = (Path(out) / "sweep_store") if spec.sweep is not None else None
    result = compute_lobes(spec, store_dir=store, workers=workers, base_dir=Path(config).parent)
    summary = result.summary()
    summary["warnings"] = notes
    summary["config"] = str(config)
    with staged_output(out) as stage:
        result.save(stage / "lobes.nc")
        result.to_csv(stage / "lobes.csv")
        write_summary(stage / "summary.json", summary)
        _report(result, summary, spec, config, notes).write(stage / "report.html")
    return summary


def _report(result, summary, spec, config, notes):
    """The HTML report: headline table, error control, pockets, fit quality, boundaries, plot."""
    import matplotlib.pyplot as plt

    from rotorlab.report import Report

    rep = Report(f"Stability lobes: {config.name}")
    sp = result.data["speed_rpm"].values
    rep.section("Lobes", f"process {spec.process.process}, method {spec.method}, "
                         f"resolution {spec.resolution or 'automatic'}, {sp.size} speeds "
                         f"{sp.min():g}-{sp.max():g} rpm, tolerance {100 * spec.tolerance:g} % of the depth.")
    if notes:
        rep.text("Warnings: " + " ".join(notes))
    rows = [{"value": p["value"], "min critical depth (mm)":
             None if p["min_depth_m"] is None else 1e3 * p["min_depth_m"],
             "speed at min (rpm)": p["speed_at_min_rpm"]} for p in summary["per_value"]]
    rep.table(rows)
    b = summary["boundaries"]
    mx = b["max_error_estimate"]
    rep.text(f"Boundaries: {b['n']} (Hopf {b['n_hopf']}, period doubling {b['n_period_doubling']}, "
             f"fold {b['n_fold']}); error estimate max "
             f"{'n/a' if mx is None else f'{100 * mx:.3g} %'}; {b['n_outside_tolerance']} outside the "
             "tolerance (moved to the safe side by their estimate).")
    if "stable_pockets_rpm" in summary:
        iv = ", ".join(f"{a:.0f}-{c:.0f}" for a, c in summary["stable_pockets_rpm"]) or "none"
        rep.text(f"Stable speeds at {1e3 * summary['pocket_depth_m']:g} mm depth (rpm): {iv}.")
    if "modal_fit" in summary:
        rep.table([{"direction": f["direction"], "fn (Hz)": ", ".join(f"{v:.4g}" for v in f["fn_hz"]),
                    "zeta": ", ".join(f"{v:.3g}" for v in f["zeta"]), "R^2": f["r2"],
                    "NRMSE": f["nrmse"]} for f in summary["modal_fit"]])
    ax = result.plot()
    rep.figure(ax.figure, "Critical depth of cut versus spindle speed (green: stable); markers: "
               "boundary type.", interactive=True)
    plt.close(ax.figure)
    rows = [{"speed (rpm)": r["speed_rpm"], "depth (mm)": 1e3 * r["depth_m"], "type": r["type"],
             "direction": r["direction"], "chatter frequency (Hz)": r["chatter_frequency_hz"],
             "error estimate (%)": (None if r.get("error_estimate") is None
                                    else 100 * r["error_estimate"])} for r in b["list"][:400]]
    if rows:
        rep.section("Boundaries", "Every boundary in the depth range (first 400; all in lobes.csv).")
        rep.table(rows)
    return rep


def register(app: typer.Typer) -> None:
    """Add the ``lobes`` command to ``app``."""

    @app.command("lobes", help=_HELP)
    @guarded
    def lobes_cmd(
        config: Path = typer.Argument(..., help="TOML file with a \\[lobes] table."),
        out: Path = typer.Option(Path("results/lobes"), "--out", help="Output directory."),
        method: str = typer.Option(None, "--method",
                                   help="semi0, semi1, full, spectral, tlusty or zoa (overrides the config)."),
        resolution: int = typer.Option(None, "--resolution",
                                       help="Steps per period m, or collocation intervals (spectral)."),
        workers: int = typer.Option(1, "--workers", help="Sweep worker processes."),
        tolerance: float = typer.Option(None, "--tolerance",
                                        help="Relative error allowed on each critical depth (default 0.005)."),
        pocket_depth: str = typer.Option(None, "--pocket-depth",
                                         help="Report the stable speed intervals at this depth, e.g. '2 mm'."),
        yes: bool = typer.Option(False, "--yes", help=budget.YES_HELP),
    ):
        check_out_dir(out)
        with budget.confirm_long(yes), keeps_store(out / "sweep_store", "lobe diagrams"):
            summary = _run(config, out, method, resolution, workers, tolerance, pocket_depth)
        echo_summary({"min_critical_depth_m": summary["min_critical_depth_m"],
                      "process": summary["process"], "method": summary["method"]})
        echo_written(out)
