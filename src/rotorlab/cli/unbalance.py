"""``rotorlab unbalance``: steady unbalance response of an FE rotor, API 684-style report.

The config is a TOML file with a ``[rotor]`` table (:class:`rotorlab.rotor.spec.RotorSpec`,
its ``[[rotor.unbalances]]`` are the unbalances) or ``[ross] file = "<ROSS rotor save>"``,
and an optional ``[unbalance]`` table (:class:`UnbalanceStudySpec`).
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer
from pydantic import Field

from rotorlab.cli.common import check_out_dir, echo_written, guarded, staged_output, write_summary
from rotorlab.core.errors import ParameterError, message
from rotorlab.core.spec import Spec, Unit, read_toml

_HELP = """Steady unbalance response versus speed (API 684 style: peaks, amplification
factors by half-power, separation margins against the operating range, Bode and polar plots).

Config: [rotor] with [[rotor.unbalances]] (or [ross] file = "rotor.toml" plus unbalances in
[unbalance]), optional [unbalance] with speed_min_hz, speed_max_hz, n_speeds,
operating_range_hz = [min, max], probe, unbalances = [{station, me, phase}].

Writes summary.json, unbalance.nc (units attributes) and report.html into --out.

Example: rotorlab unbalance src/rotorlab/data/chapter3_rotor.toml --out results/unbalance
"""

_KNOWN = {"rotor", "ross", "unbalance", "modal"}


class UnbalanceEntry(Spec):
    """One unbalance of the ``[unbalance]`` table.

    Parameters
    ----------
    station : str
        Station name.
    me : float
        Unbalance mass times eccentricity (kg m).
    phase : float
        Angular position (rad).
    """

    station: str
    me: Annotated[float, Unit("kg*m"), Field(gt=0)]
    phase: Annotated[float, Unit("rad")] = 0.0


class UnbalanceStudySpec(Spec):
    """Options of ``rotorlab unbalance`` (the ``[unbalance]`` table).

    Parameters
    ----------
    speed_min_hz, speed_max_hz : float
        Speed range (Hz); the maximum defaults to 1.3 x the fourth undamped natural
        frequency (or the operating maximum x 1.3, whichever is larger).
    n_speeds : int
        Number of speeds.
    operating_range_hz : [float, float], optional
        Minimum and maximum continuous speed (Hz) for the separation margins.
    probe : str, optional
        Station of the API table (default: the first unbalance's station).
    stations : list of str, optional
        Stations in the data file (default: all).
    unbalances : list of UnbalanceEntry, optional
        Replace the rotor's unbalances.
    """

    speed_min_hz: Annotated[float, Unit("Hz"), Field(ge=0)] = 0.0
    speed_max_hz: Annotated[float, Unit("Hz"), Field(gt=0)] | None = None
    n_speeds: Annotated[int, Field(ge=3, le=20000)] = 601
    operating_range_hz: list[Annotated[float, Unit("Hz"), Field(ge=0)]] | None = None
    probe: str | None = None
    stations: list[str] | None = None
    unbalances: list[UnbalanceEntry] | None = None


def run_unbalance_study(config: Path, out: Path) -> dict:
    """Parse, compute, and write summary.json, unbalance.nc and report.html into ``out``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    from rotorlab.report import Report
    from rotorlab.rotor.fe import build_fe_model
    from rotorlab.rotor.modal import undamped_modes
    from rotorlab.rotor.model import Unbalance
    from rotorlab.rotor.spec import RotorSpec
    from rotorlab.rotor.unbalance import unbalance_response

    data = read_toml(config)
    unknown = sorted(set(data) - _KNOWN)
    if unknown:
        import difflib

        k = unknown[0]
        close = difflib.get_close_matches(k, sorted(_KNOWN), n=1)
        fix = f"rename [{k}] to [{close[0]}]." if close else f"remove [{k}]."
        raise ParameterError(f"{config}: " + message(f"The table [{k}]", "one of [rotor], [ross], "
                                                     "[unbalance]", f"[{k}]", fix))
    if "rotor" in data:
        spec = RotorSpec.from_dict(data["rotor"], source=str(config))
    elif "ross" in data and isinstance(data["ross"].get("file"), str):
        from rotorlab.rotor.ross_io import read_ross

        p = Path(config).parent / data["ross"]["file"]
        spec = read_ross(p)
    else:
        raise ParameterError(f"{config}: " + message("The config", "a [rotor] table or [ross] "
                                                     "file = \"<ROSS rotor TOML>\"", sorted(data),
                                                     "add [rotor] (see chapter3_rotor.toml)."))
    opts = UnbalanceStudySpec.from_dict(data.get("unbalance", {}), source=f"{config} [unbalance]")
    model = build_fe_model(spec)
    ubs = None
    if opts.unbalances:
        ubs = [Unbalance(u.station, u.me, u.phase) for u in opts.unbalances]
    opr = opts.operating_range_hz
    if opr is not None and (len(opr) != 2 or opr[0] > opr[1]):
        raise ParameterError(f"{config} [unbalance]: " + message(
            "The 'operating_range_hz'", "[min, max] with min <= max (Hz)", opr,
            "write operating_range_hz = [50.0, 60.0]."))
    smax = opts.speed_max_hz
    if smax is None:
        f, _, _ = undamped_modes(model, 4)
        smax = 1.3 * max(float(f[-1]), opr[1] if opr else 0.0)
    if smax <= opts.speed_min_hz:
        raise ParameterError(f"{config} [unbalance]: " + message(
            "The speed range", "speed_max_hz > speed_min_hz", (opts.speed_min_hz, smax),
            "raise speed_max_hz."))
    speeds = np.linspace(opts.speed_min_hz, smax, opts.n_speeds)
    res = unbalance_response(model, speeds, ubs, stations=opts.stations, probe=opts.probe,
                             operating_range_hz=opr)
    summary = {"rotor": spec.name, "n_dof": model.n_dof, "unbalance": res.summary()}
    rep = Report(f"Unbalance response: {spec.name}")
    ub_text = ", ".join(f"{s} {me:.3g} kg m at {ph:.3g} rad"
                        for s, me, ph in res.data.attrs["unbalances"])
    rep.section("Model and loads", f"{model.n_dof} DOFs; unbalances: {ub_text}; "
                f"{len(speeds)} speeds {speeds[0]:g}-{speeds[-1]:g} Hz; operating range "
                f"{opr if opr else 'not given'} Hz.")
    rep.section("Peaks (API 684)", "Amplitude: major semi-axis of the orbit (0-peak) at the "
                f"probe '{res.data.attrs['probe']}'. AF by the half-power method; margins and "
                "required margins per API 617 (none required for AF < 2.5).")
    rep.table(summary["unbalance"]["peaks"] or [{"peak": "none in range"}])
    rep.figure(res.plot()[0].figure, "Bode plot (operating range shaded, peaks marked)", interactive=True)
    rep.figure(res.plot_polar().figure, "Polar plot at the probe (vertical)")
    with staged_output(out) as stage:
        res.save(stage / "unbalance.nc")
        write_summary(stage / "summary.json", summary, spec=opts)
        rep.write(stage / "report.html")
    plt.close("all")
    return summary


def register(app: typer.Typer) -> None:
    """Add the ``unbalance`` command to the CLI."""

    @app.command("unbalance", help=_HELP)
    @guarded
    def unbalance_cmd(
        config: Path = typer.Argument(..., help="TOML with [rotor] (or [ross]) and optional "
                                      "[unbalance]."),
        out: Path = typer.Option(Path("results/unbalance"), "--out", help="Output directory."),
    ):
        check_out_dir(out)
        summary = run_unbalance_study(config, out)
        for p in summary["unbalance"]["peaks"]:
            line = (f"peak {p['speed_hz']:.2f} Hz: {p['amplitude_m']:.3e} m, AF "
                    f"{p['af']:.3g}" if p["af"] is not None else
                    f"peak {p['speed_hz']:.2f} Hz: {p['amplitude_m']:.3e} m, AF n/a")
            if "separation_margin_pct" in p:
                line += (f", SM {p['separation_margin_pct']:.1f} % (required "
                         f"{p['required_margin_pct']:.1f} %, {'ok' if p['margin_ok'] else 'FAIL'})")
            typer.echo(line)
        echo_written(out)
