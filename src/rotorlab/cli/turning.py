"""``rotorlab turning``: the chapter-7 active chatter control study (turning a stepped shaft).

The config is a TOML file with a ``[turning]`` table
(:class:`rotorlab.machining.turning_control.spec.TurningControlSpec`) and its sub-tables
``[turning.shaft]``, ``[turning.actuator]``, ``[turning.sensor]``, ``[turning.design]`` and
``[turning.simulation]``. Bundled example: ``src/rotorlab/data/turning_chapter7.toml``.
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

_HELP = """Active chatter control in turning of a flexible stepped shaft: LPV plant over
(pass, tool location), velocity feedback, nominal H-infinity and polytopic LPV H-infinity
designs (each verified), dense-grid verification with productivity maps, closed-loop lobes of
the delay system (exact, checked by spectral collocation), time simulations with the
electromagnetic actuator in the loop.

Writes summary.json, verification.nc, lobes.nc, time_responses.nc, pass_lpv.nc,
certificate.nc (the LPV certificate X, Y and vertex controllers; re-check it with
LPVCertificate.load(path).check()) and report.html into --out.

Example: rotorlab turning src/rotorlab/data/turning_chapter7.toml --out results/turning --quick
"""


def _headline(rep, summary: dict) -> None:
    rep.section("Case at the nominal location", None)
    rep.table([{"pass": p, **{k: f"{1e6 * v['critical_depth_m']:.0f} um"
                              + (" (stable up to depth_max)" if v["stable_up_to_depth_max"] else "")
                              for k, v in row.items()}}
               for p, row in summary["case"].items() if p.startswith("pass ")])


def _run(config: Path, out: Path, quick: bool) -> dict:
    from rotorlab.cases.chapter7 import load_spec, write_figures
    from rotorlab.machining.turning_control.study import run_turning_study

    return run_study_command(config, out, load_spec=load_spec,
                             run=lambda spec: run_turning_study(spec, quick=quick),
                             write_figures=write_figures, headline=_headline,
                             title=f"Turning chatter control: {config.name}")


def register(app: typer.Typer) -> None:
    """Add the ``turning`` command to ``app``."""

    @app.command("turning", help=_HELP)
    @guarded
    def turning_cmd(
        config: Path = typer.Argument(..., help="TOML file with a \\[turning] table."),
        out: Path = typer.Option(Path("results/turning"), "--out", help="Output directory."),
        quick: bool = typer.Option(False, "--quick", help="Coarser grids and shorter simulations."),
    ):
        check_out_dir(out)
        s = _run(config, out, quick)
        echo_summary({"critical_depth_um": {p: {k: round(1e6 * v["critical_depth_m"]) for k, v in row.items()}
                                            for p, row in s["case"].items() if p.startswith("pass ")}})
        echo_written(out)
