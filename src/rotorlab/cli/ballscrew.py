"""``rotorlab ballscrew``: the chapter-6 ball screw drive study (P-PI, LSDP, IGSLS, hybrid).

The config is a TOML file with a ``[ballscrew]`` table
(:class:`rotorlab.machining.ballscrew.spec.BallScrewStudySpec`) and its ``[ballscrew.drive]``
and ``[ballscrew.control]`` sub-tables.  Bundled example:
``src/rotorlab/data/ballscrew_chapter6.toml``.
"""

from __future__ import annotations

from pathlib import Path

import typer

from rotorlab.cli.common import check_out_dir, echo_summary, guarded, staged_output, write_summary
from rotorlab.core import budget

_HELP = """Precision control of a ball screw drive: position/mass-dependent plant, cascade
P-PI, loop shaping (low and high gain), interpolated gain-scheduled loop shaping and the
hybrid controller; margins, disturbance FRFs and LPV time responses.

Writes summary.json, plant.nc, disturbance_frf.nc, abrupt.nc, milling.nc, far_start.nc,
travel.nc and report.html into --out.

Example: rotorlab ballscrew src/rotorlab/data/ballscrew_chapter6.toml --out results/ballscrew
"""


def _run(config: Path, out: Path, quick: bool) -> dict:
    from rotorlab.cases.chapter6 import load_spec, write_figures
    from rotorlab.core.threads import single_threaded
    from rotorlab.machining.ballscrew.study import run_ballscrew_study
    from rotorlab.report import Report

    spec = load_spec(config)
    with single_threaded():
        study = run_ballscrew_study(spec, quick=quick)
    summary = dict(study.summary)
    summary["config_file"] = str(config)
    with staged_output(out) as stage:
        for name, r in study.results.items():
            r.save(stage / f"{name}.nc")
        write_summary(stage / "summary.json", summary)
        rep = Report(f"Ball screw drive control: {config.name}")
        rep.section("Controllers at the design point", None)
        rep.table([{"controller": k, "stable": v["stable"],
                    "Ms": f"{v['peak_sensitivity']:.2f}",
                    "crossovers (Hz)": ", ".join(f"{x:.0f}" for x in v["gain_crossovers_hz"])}
                   for k, v in summary["designs"].items()])
        write_figures(study, rep)
        rep.write(stage / "report.html")
    return summary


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
                                       s["abrupt"].items() if isinstance(v, dict)},
                      "out": str(out)})
