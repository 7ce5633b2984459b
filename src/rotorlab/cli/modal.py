"""``rotorlab modal``: natural frequencies, Campbell diagram and FRFs of a finite-element rotor.

The config is a TOML file with a ``[rotor]`` table (:class:`rotorlab.rotor.spec.RotorSpec`)
and an optional ``[modal]`` table (:class:`ModalStudySpec`); with ``--ross`` CONFIG is a ROSS
rotor save file instead.
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer
from pydantic import Field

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
from rotorlab.core.spec import Spec, Unit, missing_table_message, read_toml

_HELP = """Modal analysis, Campbell diagram and receptance FRFs of an FE rotor.

Writes summary.json, modal.nc, campbell.nc, frf.nc and report.html into --out.

Example: rotorlab modal src/rotorlab/data/chapter3_rotor.toml --out results/modal --speeds 0:60:31
"""


class ModalStudySpec(Spec):
    """Options of ``rotorlab modal`` (the ``[modal]`` table).

    Parameters
    ----------
    n_modes : int
        Number of distinct undamped modes; the Campbell diagram tracks ``2 n_modes`` whirls.
    speed_min_hz, speed_max_hz : float
        Campbell speed range (Hz); ``speed_max_hz`` defaults to 1.5 x the second natural
        frequency.
    n_speeds : int
        Number of Campbell speeds.
    harmonics : list of float
        Excitation orders for the critical speeds.
    frf_inputs, frf_outputs : list of str
        FRF channels ``"station.u|v"``; default: the first disk's vertical DOF in, every
        disk's vertical DOF out.
    frf_freq_min_hz, frf_freq_max_hz : float
        FRF frequency range (Hz); the maximum defaults to 1.2 x the highest computed mode.
    frf_n : int
        Number of FRF frequencies.
    frf_speed_hz : float
        Spin speed for the FRF (Hz).
    """

    n_modes: Annotated[int, Field(ge=1, le=50)] = 5
    speed_min_hz: Annotated[float, Unit("Hz"), Field(ge=0)] = 0.0
    speed_max_hz: Annotated[float, Unit("Hz"), Field(gt=0)] | None = None
    n_speeds: Annotated[int, Field(ge=2, le=2000)] = 41
    harmonics: list[Annotated[float, Field(gt=0)]] = [1.0]
    frf_inputs: list[str] | None = None
    frf_outputs: list[str] | None = None
    frf_freq_min_hz: Annotated[float, Unit("Hz"), Field(ge=0)] = 0.5
    frf_freq_max_hz: Annotated[float, Unit("Hz"), Field(gt=0)] | None = None
    frf_n: Annotated[int, Field(ge=2, le=20000)] = 800
    frf_speed_hz: Annotated[float, Unit("Hz"), Field(ge=0)] = 0.0


def parse_speeds(text: str) -> list[float]:
    """Parse ``"start:stop:count"`` or ``"a,b,c"`` (Hz) into a list of speeds.

    Examples
    --------
    >>> parse_speeds("0:60:4")
    [0.0, 20.0, 40.0, 60.0]
    >>> parse_speeds("5, 10")
    [5.0, 10.0]
    """
    import numpy as np

    try:
        if ":" in text:
            a, b, n = text.split(":")
            a, b, count = float(a), float(b), int(n)
        else:
            speeds = [float(x) for x in text.split(",") if x.strip()]
            count = len(speeds)
    except ValueError:
        raise ParameterError(message("The '--speeds' option", "'start:stop:count' or a comma list (Hz)",
                                     text, "write e.g. --speeds 0:60:31.")) from None
    if not np.all(np.isfinite([a, b] if ":" in text else speeds)):
        raise ParameterError(message("The '--speeds' option", "finite speeds (Hz)", text,
                                     "write e.g. --speeds 0:60:31."))
    _check_speed_count(count, text)
    return np.linspace(a, b, count).tolist() if ":" in text else speeds


def _check_speed_count(count: int, text: str) -> None:
    """``--speeds`` meets the limits of the ``[modal]`` table's ``n_speeds``."""
    from annotated_types import Ge, Le

    meta = ModalStudySpec.model_fields["n_speeds"].metadata
    lo = next(m.ge for m in meta if isinstance(m, Ge))
    hi = next(m.le for m in meta if isinstance(m, Le))
    if not lo <= count <= hi:
        raise ParameterError(message(
            "The number of speeds in '--speeds'", f"between {lo} and {hi}, the limits of "
            "n_speeds in the [modal] table", f"{count} (from '{text}')",
            f"ask for {lo} to {hi} speeds, e.g. --speeds 0:60:201."))


def study_notes(spec) -> list[str]:
    """What the modal study does not use or assumes, for the summary and the terminal."""
    notes = []
    if spec.unbalances:
        names = ", ".join(sorted({u.station for u in spec.unbalances}))
        notes.append(f"{len(spec.unbalances)} [[rotor.unbalances]] entr"
                     f"{'y' if len(spec.unbalances) == 1 else 'ies'} (at {names}) not used: "
                     "natural frequencies, the Campbell diagram and receptance FRFs do not "
                     "depend on the unbalance; it drives the time simulation of `rotorlab runup` "
                     "([model] type = \"fe\").")
    if spec.alpha == 0.0 and spec.beta == 0.0:
        notes.append("shaft damping is zero (alpha = beta = 0, the default): only bearings, "
                     "pedestals and couplings damp the modes; set alpha (1/s) and beta (s) in "
                     "[rotor] for Rayleigh shaft damping.")
    return notes


def save_result(res, path: Path) -> Path:
    """Save a result (netCDF via :meth:`Result.save`)."""
    return res.save(path)


def run_modal_study(config: Path, out: Path, *, ross: bool = False,
                    speeds: str | None = None) -> dict:
    """Run modal + Campbell + FRF for a config file and write the outputs into ``out``."""
    import matplotlib

    matplotlib.use("Agg")
    import numpy as np

    from rotorlab.report import Report
    from rotorlab.rotor.campbell import campbell
    from rotorlab.rotor.fe import build_fe_model
    from rotorlab.rotor.frf import frf
    from rotorlab.rotor.modal import modal_analysis
    from rotorlab.rotor.spec import RotorSpec

    if ross:
        from rotorlab.rotor.ross_io import read_ross

        spec = read_ross(config)
        opts = ModalStudySpec()
    else:
        data = read_toml(config)
        unknown = sorted(set(data) - {"rotor", "modal"})
        if unknown:  # a misspelt table was silently ignored (issue 16 review)
            import difflib

            k = unknown[0]
            close = difflib.get_close_matches(k, ["rotor", "modal"], n=1)
            fix = (f"rename [{k}] to [{close[0]}]." if close else
                   f"remove [{k}]: `rotorlab modal` reads only [rotor] and [modal].")
            raise ParameterError(f"{config}: " + message(f"The table [{k}]", "one of [rotor], "
                                                         "[modal]", f"[{k}]", fix))
        if "rotor" not in data:
            raise ParameterError(missing_table_message(config, "rotor", data,
                                                       ", or pass --ross for a ROSS file"))
        spec = RotorSpec.from_dict(data["rotor"], source=str(config))
        opts = ModalStudySpec.from_dict(data.get("modal", {}), source=f"{config} [modal]")
    model = build_fe_model(spec)
    mres = modal_analysis(model, opts.n_modes)
    fn = mres.data["freq_hz"].values
    if speeds is not None:
        sp = parse_speeds(speeds)
    else:
        smax = opts.speed_max_hz or 1.5 * float(fn[min(1, len(fn) - 1)])
        sp = np.linspace(opts.speed_min_hz, smax, opts.n_speeds).tolist()
    cres = campbell(model, sp, n_whirls=2 * opts.n_modes, harmonics=opts.harmonics)
    disks = [d.name for d in spec.disks]
    named = disks or [b.name for b in spec.bearings] or ["n0"]
    ins = opts.frf_inputs or [f"{named[0]}.v"]
    outs = opts.frf_outputs or [f"{s}.v" for s in named]
    fmax = opts.frf_freq_max_hz or 1.2 * float(fn[-1])
    freqs = np.linspace(opts.frf_freq_min_hz, fmax, opts.frf_n)
    fres = frf(model, ins, outs, freqs, opts.frf_speed_hz)

    summary = {"rotor": spec.name, "n_dof": model.n_dof, "n_nodes": len(model.meta["node_z"]),
               "modal": mres.summary(), "campbell": cres.summary(), "frf": fres.summary(),
               "notes": study_notes(spec)}
    rep = Report(f"Modal analysis: {spec.name}")
    rep.section("Model", f"{model.n_dof} DOFs, {len(model.meta['node_z'])} nodes, shaft length "
                f"{spec.length:.4g} m, total mass {model.meta['total_mass']:.4g} kg.")
    planes = summary["modal"]["mode_planes"]
    rep.table([{"mode": i + 1, "frequency_hz": float(f), "plane": pl}
               for i, (f, pl) in enumerate(zip(fn, planes, strict=True))])
    for note in summary["notes"]:
        rep.text(f"Note: {note}")
    rep.figure(mres.plot().figure, "Undamped mode shapes (each in its plane)")
    rep.section("Campbell diagram", "Damped natural frequencies versus spin speed; forward "
                "whirl red, backward blue; circles mark critical speeds.")
    rep.table(summary["campbell"]["critical_speeds"] or [{"critical": "none in range"}])
    rep.figure(cres.plot().figure, "Campbell diagram", interactive=True)
    rep.figure(cres.plot_log_dec().figure, "Logarithmic decrement of each whirl versus speed "
               "(stability; speed-dependent bearing tables evaluated at each speed)", interactive=True)
    rep.section("Receptance FRFs", f"At spin speed {opts.frf_speed_hz:g} Hz.")
    rep.figure(fres.plot()[0].figure, "Bode plot", interactive=True)
    with staged_output(out) as stage:
        for res, fname in ((mres, "modal.nc"), (cres, "campbell.nc"), (fres, "frf.nc")):
            save_result(res, stage / fname)
        write_summary(stage / "summary.json", summary)
        rep.write(stage / "report.html")
    return summary


def register(app: typer.Typer) -> None:
    """Add the ``modal`` command to the CLI."""

    @app.command("modal", help=_HELP)
    @guarded
    def modal_cmd(
        config: Path = typer.Argument(..., help="TOML with [rotor] (and optional [modal]), or a "
                                      "ROSS file with --ross."),
        out: Path = typer.Option(Path("results/modal"), "--out", help="Output directory."),
        ross: bool = typer.Option(False, "--ross", help="CONFIG is a ROSS rotor save file."),
        speeds: str | None = typer.Option(None, "--speeds",
                                          help="Campbell speeds in Hz: 'start:stop:count' or 'a,b,c'."),
        yes: bool = typer.Option(False, "--yes", help=budget.YES_HELP),
    ):
        check_out_dir(out)
        with budget.confirm_long(yes):
            summary = run_modal_study(config, out, ross=ross, speeds=speeds)
        for note in summary["notes"]:
            typer.echo(f"warning: {note}", err=True)
        echo_summary(summary["modal"], ["natural_frequencies_hz", "mode_planes"])
        crit = [c["speed_hz"] for c in summary["campbell"]["critical_speeds"]]
        typer.echo(f"critical_speeds_hz: {crit}")
        echo_written(out)
