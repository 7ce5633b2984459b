"""``rotorlab ballscrew``: the chapter-6 ball screw drive study (P-PI, LSDP, IGSLS, hybrid).

The config is a TOML file with a ``[ballscrew]`` table
(:class:`rotorlab.machining.ballscrew.spec.BallScrewStudySpec`) and its ``[ballscrew.drive]``
and ``[ballscrew.control]`` sub-tables.  Bundled example:
``src/rotorlab/data/ballscrew_chapter6.toml``.
"""

from __future__ import annotations

from pathlib import Path

import typer

from rotorlab.cli.common import (
    check_out_dir,
    echo_summary,
    echo_written,
    guarded,
    run_study_command,
)
from rotorlab.core import budget

_HELP = """Precision control of a ball screw drive: position/mass-dependent plant, cascade
P-PI, loop shaping (low and high gain), interpolated gain-scheduled loop shaping and the
hybrid controller; margins, disturbance FRFs and LPV time responses.

Writes summary.json, plant.nc, disturbance_frf.nc, abrupt.nc, milling.nc, far_start.nc,
travel.nc and report.html into --out.

Example: rotorlab ballscrew src/rotorlab/data/ballscrew_chapter6.toml --out results/ballscrew
"""


def _headline(rep, summary: dict) -> None:
    rep.section("Controllers at the design point", None)
    rep.table([{"controller": k, "stable": v["stable"],
                "Ms": f"{v['peak_sensitivity']:.2f}",
                "crossovers (Hz)": ", ".join(f"{x:.0f}" for x in v["gain_crossovers_hz"])}
               for k, v in summary["designs"].items()])


def _run(config: Path, out: Path, quick: bool) -> dict:
    from rotorlab.cases.chapter6 import load_spec, write_figures
    from rotorlab.machining.ballscrew.study import run_ballscrew_study

    return run_study_command(config, out, load_spec=load_spec,
                             run=lambda spec: run_ballscrew_study(spec, quick=quick),
                             write_figures=write_figures, headline=_headline,
                             title=f"Ball screw drive control: {config.name}")


def register(app: typer.Typer) -> None:
    """Add the ``ballscrew`` command to ``app``."""

    @app.command("ballscrew", help=_HELP)
    @guarded
    def ballscrew_cmd(
        config: Path = typer.Argument(..., help="TOML file with a \\[ballscrew] table."),
        out: Path = typer.Option(Path("results/ballscrew"), "--out", help="Output directory."),
        quick: bool = typer.Option(False, "--quick", help="Coarser frequency/position tables."),
        yes: bool = typer.Option(False, "--yes", help=budget.YES_HELP),
    ):
        check_out_dir(out)
        with budget.confirm_long(yes):
            s = _run(config, out, quick)
        echo_summary({"max_error_um": {k: round(v["max_error_um"], 1) for k, v in
                                       s["abrupt"].items() if isinstance(v, dict)}})
        echo_written(out)
