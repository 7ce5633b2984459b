"""``rotorlab boring``: the chapter-8 active boring-bar study (loop shaping, PD, PD^lambda; SB and RB).

The config is a TOML file with a ``[boring]`` table
(:class:`rotorlab.machining.boring_control.spec.BoringControlSpec`) and its sub-tables
``[boring.process]``, ``[boring.filter]``, ``[boring.fopd]``, ``[boring.rb]``.  Bundled example:
``src/rotorlab/data/boring_chapter8.toml``.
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

_HELP = """Active chatter control of a boring bar: open-loop lobes with the exact bore error,
the rotating bar under the thesis and the consistent chip forms, loop shaping / PD / PD^lambda
designs verified on the exact delay system, and force/displacement time responses through the
shared cutting simulator (actuator Table 8.1, saturation, band-pass filter).

Writes summary.json, lobes.nc, sb_responses.nc, rb_responses.nc and report.html into --out.

Example: rotorlab boring src/rotorlab/data/boring_chapter8.toml --out results/boring --quick
"""


def _headline(rep, summary: dict) -> None:
    rep.section("Designs at the cutting point", None)
    rep.table([{"controller": k, "peak force (N)": f"{v['peak_force_n']:.1f}",
                "force after 1 s, std (N)": f"{v['late_std_n']:.2f}",
                "depth margin": f"{v['stability']['depth_margin']:.2f}"}
               for k, v in summary["responses"].items()])


def _run(config: Path, out: Path, quick: bool) -> dict:
    from rotorlab.cases.chapter8 import load_spec, write_figures
    from rotorlab.machining.boring_control.study import run_boring_study

    return run_study_command(config, out, load_spec=load_spec,
                             run=lambda spec: run_boring_study(spec, quick=quick),
                             write_figures=write_figures, headline=_headline,
                             title=f"Active boring bar: {config.name}")


def register(app: typer.Typer) -> None:
    """Add the ``boring`` command to ``app``."""

    @app.command("boring", help=_HELP)
    @guarded
    def boring_cmd(
        config: Path = typer.Argument(..., help="TOML file with a \\[boring] table."),
        out: Path = typer.Option(Path("results/boring"), "--out", help="Output directory."),
        quick: bool = typer.Option(False, "--quick", help="Fewer lobe speeds and optimiser evaluations."),
    ):
        check_out_dir(out)
        s = _run(config, out, quick)
        echo_summary({"peak_force_n": {k: round(v["peak_force_n"], 1)
                                       for k, v in s["responses"].items()}})
        echo_written(out)
