"""``rotorlab chatter``: milling chatter in the time domain (thesis chapter 9).

The config is a TOML file (:class:`rotorlab.machining.chatter_config.ChatterConfig`) with a
``[milling]`` table (the process), a ``[cut]`` table (speeds x depths and the simulation and
measurement settings), and optional ``[regulate]`` (spindle-speed regulation of chattering
cuts) and ``[cnn]`` (a CNN trained on a simulated grid; needs the optional torch) tables.
Bundled example: ``src/rotorlab/data/chatter_chapter9.toml``.

The workflow is :func:`rotorlab.machining.chatter_study.run_chatter_study` (cuts, Floquet
verdicts, indicators, speed regulation, CNN); this command parses the file, calls it and writes
the simulations, ``summary.json`` and the report. No physics here.
"""

from __future__ import annotations

from pathlib import Path

import typer

from rotorlab.cli.common import check_out_dir, guarded, staged_output, write_summary
from rotorlab.core import budget

_HELP = """Milling chatter: time-domain simulation of every cut (speeds x depths), Floquet
verdict (stable / period doubling / Hopf), chatter indicators (once-per-revolution section,
chatter frequency, HHT, STFT, tool locus); with [regulate] a new spindle speed for each
chattering cut, verified by simulation; with [cnn] a CNN trained on a simulated grid
(held-out accuracy and confusion matrix; needs torch: pip install -c constraints.txt -e ".[ml]").

Writes summary.json, one cut_<speed>rpm_<depth>mm.nc per cut (MillingSimResult), one
regulation_<speed>rpm_<depth>mm.nc per regulated cut and report.html into --out.

Example: rotorlab chatter src/rotorlab/data/chatter_chapter9.toml --out results/chatter
"""


def _cut_figure(sim, xl, yl, tm, xm, fs, title):
    import matplotlib.pyplot as plt

    from rotorlab.signal.indicators import stft_image

    fig, ax = plt.subplots(1, 3, figsize=(13, 3.2), gridspec_kw={"width_ratios": [2.2, 1.2, 1.0]})
    sim.plot(ax=ax[0])
    fmax = min(fs / 2, 1000.0)
    img = stft_image(xm, fs, size=96, fmax_hz=fmax)
    ax[1].imshow(img, origin="lower", aspect="auto", extent=(tm[0], tm[-1], 0, fmax))
    ax[1].set_xlabel("time (s)")
    ax[1].set_ylabel("frequency (Hz)")
    ax[1].set_title("STFT of x (dB, normalised)", fontsize=9)
    ax[2].plot(1e6 * xl, 1e6 * yl, lw=0.3, color="0.4")
    ax[2].plot(1e6 * xl[::100], 1e6 * yl[::100], ".", ms=3, color="tab:red")
    ax[2].set_xlabel("x (um)")
    ax[2].set_ylabel("y (um)")
    ax[2].set_title("tool locus, once-per-rev points", fontsize=9)
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    return fig


def _report(cfg, config: Path, summary, plots, regs, C, stage: Path) -> None:
    import matplotlib.pyplot as plt

    from rotorlab.report import Report

    cut = cfg.cut
    rep = Report(f"Milling chatter: {config.name}")
    rep.section("Cuts", f"{len(summary['cuts'])} cuts, {cut.duration:g} s each (contact '{cut.contact}'), "
                        f"measured at {cut.measurement_rate_hz:g} Hz"
                        + ("" if cut.snr_db is None else f" with {cut.snr_db:g} dB SNR noise")
                        + ". Verdict: class of the dominant Floquet multiplier (eq 9.14); the indicators "
                          "are computed over the last half of each record (measured channels: the "
                          "tool locus at 100 samples per revolution and x resampled for the STFT/HHT).")
    rep.table([{"speed (rpm)": e["speed_rpm"], "depth (mm)": 1e3 * e["depth_m"], "verdict": e["verdict"],
                "|mu|": e["floquet"]["modulus"], "once-per-rev": e["indicators"]["once_per_rev_verdict"],
                "p-p x (um)": e["simulation"]["peak_to_peak_x_um"],
                "chatter freq (Hz)": e["indicators"]["chatter_frequency_hz"],
                "nearest eq 9.20/9.21 (Hz)": e["indicators"]["nearest_floquet_frequency_hz"]}
               for e in summary["cuts"]])
    for e in summary["cuts"]:
        n, w = e["speed_rpm"], e["depth_m"]
        fig = _cut_figure(*plots[(n, w)], cut.measurement_rate_hz,
                          f"{n:g} rpm, {1e3 * w:g} mm: {e['verdict']} (|mu| = {e['floquet']['modulus']:.3f})")
        rep.figure(fig, f"{n:g} rpm, {1e3 * w:g} mm: feed displacement, STFT, tool locus.")
        plt.close(fig)
    if summary.get("regulation") is not None:
        rep.section("Spindle-speed regulation", "Chattering cuts moved to the nearest lobe pocket stable "
                    f"at {1 + cfg.regulate.margin:g} x the depth, then verified by simulation.")
        rows = summary["regulation"]
        if rows:
            rep.table([{"speed (rpm)": r["speed_rpm"], "depth (mm)": 1e3 * r["depth_m"],
                        "new speed (rpm)": r["new_speed_rpm"], "Floquet at new speed": r["new_speed_floquet"],
                        "simulated after": r.get("verdict_after", "-"), "p-p before (um)": r["ptp_before_um"],
                        "p-p after (um)": r.get("ptp_after_um")} for r in rows])
            for (n, w), r in regs.items():
                axes = r.plot()
                rep.figure(axes[0].figure, f"{n:g} rpm, {1e3 * w:g} mm: lobes and new speed; x before/after.")
                plt.close(axes[0].figure)
        else:
            rep.text("No chattering cut: nothing to regulate.")
    if summary.get("cnn") is not None:
        s = summary["cnn"]
        acc = s["test_accuracy"]
        rep.section("CNN classifier", f"{s['image']} images, {s['n_points']} grid points "
                    f"({s['n_train']} train / {s['n_test']} held out, stratified); held-out accuracy "
                    + ("n/a" if acc is None else f"{100 * acc:.1f} %") + f", train {100 * s['train_accuracy']:.1f} %.")
        fig, ax = plt.subplots(figsize=(4, 3.5))
        ax.imshow(C, cmap="Blues")
        for i in range(C.shape[0]):
            for j in range(C.shape[1]):
                ax.text(j, i, str(C[i, j]), ha="center", va="center")
        ax.set_xticks(range(C.shape[1]), s["labels"], fontsize=7)
        ax.set_yticks(range(C.shape[0]), s["labels"], fontsize=7)
        ax.set_xlabel("predicted")
        ax.set_ylabel("Floquet class")
        fig.tight_layout()
        rep.figure(fig, "Confusion matrix of the held-out grid points.")
        plt.close(fig)
    rep.write(stage / "report.html")


def run_chatter(config: Path, out: Path, workers: int = 1) -> dict:
    """Run the study described by ``config`` and write its outputs into ``out``.

    Parameters
    ----------
    config : path
        TOML chatter config (:class:`~rotorlab.machining.chatter_config.ChatterConfig`).
    out : path
        Output directory (written only if everything succeeds).
    workers : int
        Sweep worker processes for the CNN grid.

    Returns
    -------
    dict
        The summary written to ``summary.json``.

    Raises
    ------
    ParameterError
        Invalid config, or ``[cnn]`` enabled without torch installed.
    """
    from rotorlab.machining.chatter_config import ChatterConfig
    from rotorlab.machining.chatter_study import run_chatter_study

    config = Path(config)
    cfg = ChatterConfig.from_toml(config)
    study = run_chatter_study(cfg, workers)
    summary = {"config": str(config), **study.summary}
    with staged_output(out) as stage:
        for name, sim in study.simulations.items():
            sim.save(stage / name)
        for e in summary["regulation"] or []:
            study.regulations[(e["speed_rpm"], e["depth_m"])].save(stage / e["file"])
        write_summary(stage / "summary.json", summary)
        _report(cfg, config, summary, study.measured, study.regulations, study.confusion, stage)
    return summary


def register(app: typer.Typer) -> None:
    """Add the ``chatter`` command to ``app``."""

    @app.command("chatter", help=_HELP)
    @guarded
    def chatter_cmd(
        config: Path = typer.Argument(..., help="TOML file with [milling] and [cut] tables "
                                      "(optional [regulate], [cnn])."),
        out: Path = typer.Option(Path("results/chatter"), "--out", help="Output directory."),
        workers: int = typer.Option(1, "--workers", min=1, help="Sweep worker processes for the CNN grid."),
        yes: bool = typer.Option(False, "--yes", help=budget.YES_HELP),
    ):
        check_out_dir(out)
        with budget.confirm_long(yes):
            s = run_chatter(config, out, workers)
        for w in s["warnings"]:
            typer.echo(f"warning: {w}", err=True)
        for e in s["cuts"]:
            line = (f"{e['speed_rpm']:g} rpm, {1e3 * e['depth_m']:g} mm: {e['verdict']} "
                    f"(|mu| = {e['floquet']['modulus']:.3f}; once-per-rev: {e['indicators']['once_per_rev_verdict']})")
            if "regulation" in e:
                r = e["regulation"]
                line += (f" -> {r['new_speed_rpm']:.0f} rpm ({r['new_speed_floquet']}"
                         f"{', suppressed' if r['suppressed'] else ''})")
            typer.echo(line)
        if s["cnn"] is not None:
            acc = s["cnn"]["test_accuracy"]
            typer.echo(f"cnn {s['cnn']['image']}: held-out accuracy "
                       + ("n/a" if acc is None else f"{100 * acc:.1f} %") + f" on {s['cnn']['n_test']} points")
        typer.echo(f"out: {out}")
