"""``rotorlab avc``: the chapter-5 active vibration control study (mu, AFFC, hybrid).

The config is a TOML file with an ``[avc]`` table (:class:`rotorlab.avc.design.AvcSpec`)
and its ``[avc.plant]`` and ``[avc.weights]`` sub-tables.  Bundled example:
``src/rotorlab/data/avc_chapter5.toml``.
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

_HELP = """Active vibration control of the chapter-5 rotor: mu feedback (D-K), adaptive
feed-forward, the hybrid controller; measured goals and thesis comparisons.

Writes summary.json, frequency.nc, ramp.nc, control_spectrum.nc and report.html (Bode plots,
time responses, control-signal spectrum) into --out.

Example: rotorlab avc src/rotorlab/data/avc_chapter5.toml --out results/avc --quick
"""


def _headline(rep, summary: dict) -> None:
    rep.section("Goals", None)
    rep.table([{"goal": k, **{kk: str(vv) for kk, vv in v.items()}}
               for k, v in summary["goals"].items()])


def _run(config: Path, out: Path, quick: bool) -> dict:
    from rotorlab.avc.study import run_avc_study
    from rotorlab.cases.chapter5 import load_spec, write_figures

    return run_study_command(config, out, load_spec=load_spec,
                             run=lambda spec: run_avc_study(spec, quick=quick),
                             write_figures=write_figures, headline=_headline,
                             title=f"Rotor active vibration control: {config.name}")


def register(app: typer.Typer) -> None:
    """Add the ``avc`` command to ``app``."""

    @app.command("avc", help=_HELP)
    @guarded
    def avc_cmd(
        config: Path = typer.Argument(..., help="TOML file with an \\[avc] table."),
        out: Path = typer.Option(Path("results/avc"), "--out", help="Output directory."),
        quick: bool = typer.Option(False, "--quick", help="Shorter simulations, coarser grids."),
    ):
        check_out_dir(out)
        s = _run(config, out, quick)
        echo_summary({"goals": {k: v.get("met") for k, v in s["goals"].items()},
                      "controller_order": [s["mu_design"]["order_full"],
                                           s["mu_design"]["order_reduced"]]})
        echo_written(out)
