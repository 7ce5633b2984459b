"""``rotorlab rub``: rub-regime map of the chapter-4 rotor over speed x clearance (sweep engine).

The configuration file::

    [map]
    speeds_hz = [30, 37, 47, 61]
    clearances = ["10 um", "15 um"]     # beyond the static deflection with gravity
    gravity = [false, true]
    crack_depths = [0.0, 0.3]
    [rub]
    friction = 0.115                    # + [rotor], [crack], [simulation] overrides
"""

from __future__ import annotations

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
from rotorlab.core.spec import read_toml

HELP = (
    "Rub-regime map (FAR, partial forward/backward whirl, dry whip, multiple harmonics, "
    "multi-periodic) of the chapter-4 Jeffcott rotor over spin speed x clearance, with "
    "gravity and crack options, through the sweep engine.\n\n"
    "Example:\n\n"
    "  rotorlab rub src/rotorlab/data/rub_chapter4.toml --out results/rub\n\n"
    "Writes DIR/summary.json, DIR/regimes.nc, DIR/report.html (maps and example orbits, "
    "spectra and Poincare points) and the resumable DIR/store."
)


def rub_command(
    config: Path = typer.Argument(..., help="The TOML file (\\[map] and optional \\[rotor], "
                                  "\\[rub], \\[crack], \\[simulation] tables)."),
    out: Path = typer.Option(None, "--out", help="Output directory (default results/<name>)."),
    workers: int = typer.Option(None, "--workers", help="Local worker processes."),
    yes: bool = typer.Option(False, "--yes", help=budget.YES_HELP),
) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from rotorlab.diagnosis.regime_map import example_orbits, map_from_config
    from rotorlab.report import Report

    out = Path(out) if out is not None else Path("results") / Path(config).stem
    check_out_dir(out)
    data = read_toml(config)
    with budget.confirm_long(yes), keeps_store(out / "store"):
        result = map_from_config(data, store_dir=out / "store", workers=workers)
    base = {k: v for k, v in data.items() if k != "map"}
    summary = result.summary()
    summary["labels"] = result.labels().ravel().tolist()
    with staged_output(out) as stage:
        result.save(stage / "regimes.nc")
        write_summary(stage / "summary.json", summary)
        report = Report("Rub-regime map (thesis chapter 4)")
        report.section("Summary", f"{summary['n_points']} points, {summary['n_failed']} failed. "
                       "Regimes: " + ", ".join(f"{k}: {v}" for k, v in
                                               summary["regime_counts"].items()))
        da = result.data["label"]
        for g in da["rotor.gravity"].values:
            for c in da["crack.depth_ratio"].values:
                ax = result.plot(**{"rotor.gravity": g, "crack.depth_ratio": c})
                ax.set_title(f"gravity {bool(g)}, crack {float(c):g}")
                report.figure(ax.figure, f"Regime map, gravity {bool(g)}, crack depth {c:g}.", interactive=True)
                plt.close(ax.figure)
        report.section("Example orbits", "One point per regime: orbit with the stator, "
                       "two-sided spectrum (negative frequency = backward whirl), Poincare "
                       "points (once per revolution).")
        for point, res in example_orbits(result, base):
            fig = res.plot()
            report.figure(fig, ", ".join(f"{k} = {v}" for k, v in point.items()), interactive=True)
            plt.close(fig)
        report.write(stage / "report.html")
    echo_summary(summary, ["n_points", "n_failed", "regime_counts"])
    ns = summary.get("non_stationary") or []
    if ns:
        typer.echo(f"not stationary: {len(ns)} point(s) still growing or decaying when "
                   "classified; their labels describe a transient. Lengthen "
                   "[simulation] settle_s by the suggested time and rerun:")
        for p in ns:
            where = ", ".join(f"{k} {v}" for k, v in p.items()
                              if k not in ("label", "growth_rate_per_s", "settle_more_s"))
            more = f"{p['settle_more_s']:.1f} s more" if p["settle_more_s"] else "longer"
            typer.echo(f"  {where}: {p['label']}, growth {p['growth_rate_per_s']:+.3g} 1/s, "
                       f"settle {more}")
    echo_written(out)


def register(app: typer.Typer) -> None:
    """Add the ``rub`` command to the ``rotorlab`` application."""
    app.command("rub", help=HELP)(guarded(rub_command))
