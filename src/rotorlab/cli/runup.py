"""``rotorlab runup``: run-up simulation of the DMSDM or FE rotor with ball bearing and crack.

The TOML config has ``[runup]`` (:class:`~rotorlab.rotor.runup.simulate.RunupSpec`),
``[model]`` (``type = "dmsdm"`` or ``"fe"``, optional ``file`` = a model TOML relative to
the config or a bundled one such as ``"chapter3_dmsdm.toml"``, other keys override the model
fields), optional ``[bearing]`` (:class:`~rotorlab.rotor.bearing.BallBearingSpec`),
``[crack]`` (:class:`~rotorlab.rotor.crack.BreathingCrackSpec`), ``[controller]``
(:class:`~rotorlab.rotor.runup.simulate.FeedbackControllerSpec`) and ``[spectrogram]``
(:class:`SpectrogramOptions`).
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
from rotorlab.core.errors import ParameterError, message
from rotorlab.rotor.runup.config import build_inputs

_HELP = """Run-up simulation (speed profile, ball bearing, breathing crack, feedback control).

Writes summary.json, runup.nc, spectrogram PNGs and report.html into --out.

Example: rotorlab runup src/rotorlab/data/chapter3_runup.toml --out results/runup
"""

def _save(res, path: Path) -> None:
    """Save a result (netCDF via :meth:`Result.save`)."""
    res.save(path)


def run_runup(config: Path, out: Path) -> dict:
    """Run the study of a config file and write its outputs into ``out`` (all or nothing)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from rotorlab.core.progress import bars_enabled
    from rotorlab.report import Report
    from rotorlab.rotor.runup.simulate import simulate_runup

    model, runup, bearing, crack, ctrl, sgram = build_inputs(config)
    # check names before the (long) run
    for s in (runup.output_stations or []) + (sgram.stations or []):
        model.station(s)
    res = simulate_runup(model, runup, bearing=bearing, crack=crack, controller=ctrl,
                         progress=bars_enabled())
    summ = res.summary()
    summ["config"] = str(config)
    out_st = list(res.data.station.values)
    stations = sgram.stations or [s for s in out_st if s.startswith("disk")][:2] or out_st[:1]
    for s in stations:
        if s not in out_st:
            raise ParameterError(message("The [spectrogram] station", f"one of the output stations "
                                         f"{out_st}", s, "add it to [runup].output_stations."))
    rep = Report(f"Run-up: {model.name}")
    rep.section("Set-up", f"Model {model.name} ({model.n_dof} DOF); profile "
                f"{runup.profile.kind}; duration {runup.end_time:g} s; rtol {runup.rtol:g}; "
                f"bearing: {'ball bearing' if bearing else 'linear'}; crack: "
                f"{f'a/D = {crack.depth_ratio:g} at {crack.location}' if crack else 'none'}; "
                f"controller: {'yes' if ctrl else 'none'}.")
    rep.table([{"quantity": k, "value": v} for k, v in summ.items()
               if isinstance(v, (int, float))])
    with staged_output(out) as stage:
        _save(res, stage / "runup.nc")
        fig, ax = plt.subplots(figsize=(8, 3.5))
        res.plot(ax=ax, stations=stations, direction=sgram.direction)
        rep.figure(fig, "Response time histories.", save_to=stage / "response.png", interactive=True)
        plt.close(fig)
        for s in stations:
            sp = res.spectrogram(s, sgram.direction, window_s=min(sgram.window_s, runup.end_time / 2),
                                 overlap=sgram.overlap, fmax_hz=sgram.fmax_hz)
            fig, ax = plt.subplots(figsize=(7, 4))
            sp.plot(ax=ax, orders=sgram.orders)
            rep.figure(fig, f"Spectrogram of {s}.{sgram.direction}.",
                       save_to=stage / f"spectrogram_{s}_{sgram.direction}.png", interactive=True)
            plt.close(fig)
        write_summary(stage / "summary.json", summ)
        rep.write(stage / "report.html")
    return summ


def register(app: typer.Typer) -> None:
    """Add the ``runup`` command."""

    @app.command("runup", help=_HELP)
    @guarded
    def runup_cmd(
        config: Path = typer.Argument(..., help="TOML with [model], [runup] and optional "
                                      "[bearing], [crack], [controller], [spectrogram]."),
        out: Path = typer.Option(Path("results/runup"), "--out", help="Output directory."),
        yes: bool = typer.Option(False, "--yes", help=budget.YES_HELP),
    ):
        check_out_dir(out)
        with budget.confirm_long(yes):
            summ = run_runup(config, out)
        echo_summary(summ, ["duration_s", "final_speed_hz", "steps_accepted", "wall_time_s"])
        echo_written(out)
