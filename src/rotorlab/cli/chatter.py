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
import typer.core

from rotorlab.cli.common import check_out_dir, echo_written, guarded, staged_output, write_summary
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
        rep.figure(fig, f"{n:g} rpm, {1e3 * w:g} mm: feed displacement, STFT, tool locus.", interactive=True)
        plt.close(fig)
    if summary.get("regulation") is not None:
        rep.section("Spindle-speed regulation", "Each chattering cut regulated in one simulation: chatter "
                    "detected, a speed chosen stable at "
                    f"{1 + cfg.regulate.margin:g} x the depth with +-{100 * cfg.regulate.speed_margin:g} % speed room "
                    f"for fn +-{100 * cfg.regulate.fn_tolerance:g} %, the spindle ramped, the end of the record checked.")
        rows = summary["regulation"]
        if rows:
            rep.table([{"speed (rpm)": r["speed_rpm"], "depth (mm)": 1e3 * r["depth_m"],
                        "new speed (rpm)": r["new_speed_rpm"], "Floquet at new speed": r["new_speed_floquet"],
                        "simulated after": r.get("verdict_after", "-"), "p-p before (um)": r["ptp_before_um"],
                        "p-p after (um)": r.get("ptp_after_um")} for r in rows])
            for (n, w), r in regs.items():
                ax = r.plot()
                rep.figure(ax.figure, f"{n:g} rpm, {1e3 * w:g} mm, one simulation: x and spindle speed "
                           "(dotted: detection and speed command).", interactive=True)
                plt.close(ax.figure)
                rep.text(" | ".join(r.summary()["report"]))
        else:
            rep.text("No chattering cut: nothing to regulate.")
    if summary.get("cnn") is not None:
        s = summary["cnn"]
        acc = s["test_accuracy"]
        rep.section("CNN classifier", f"{s['image']} images, {s['n_points']} grid points "
                    f"({s['n_train']} train / {s['n_test']} held out, stratified random: this measures interpolation "
                    "on the grid -- rotorlab.ml.evaluation has speed-blocked folds and an independent set); held-out "
                    "accuracy "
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


class _ChatterGroup(typer.core.TyperGroup):
    """``rotorlab chatter CONFIG`` (no subcommand name) runs the study: ``run`` is implied."""

    def resolve_command(self, ctx, args):
        if args and args[0] not in self.commands and not args[0].startswith("-"):
            args = ["run", *args]
        return super().resolve_command(ctx, args)


_GROUP_HELP = _HELP + """
Subcommands: run (the default: rotorlab chatter CONFIG), train (fit and save a versioned chatter
detector), predict (classify recorded signals: CSV/NPZ/WAV), monitor (sliding windows, alarm time
and detection latency), regulate (closed-loop spindle-speed regulation in one simulation).
"""


def _print_model_notes(notes):
    for n in notes:
        typer.echo(f"note: {n}", err=True)


def register(app: typer.Typer) -> None:
    """Add the ``chatter`` command group to ``app``."""
    grp = typer.Typer(cls=_ChatterGroup, help=_GROUP_HELP, no_args_is_help=True)

    @grp.command("run", help=_HELP)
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
        for r in s["regulation"] or []:
            typer.echo(f"regulation {r['speed_rpm']:g} rpm, {1e3 * r['depth_m']:g} mm:")
            for ln in r["report"][1:]:
                typer.echo(f"  {ln}")
        if s["cnn"] is not None:
            acc = s["cnn"]["test_accuracy"]
            typer.echo(f"cnn {s['cnn']['image']}: held-out accuracy "
                       + ("n/a" if acc is None else f"{100 * acc:.1f} %") + f" on {s['cnn']['n_test']} points")
        echo_written(out)

    @grp.command("train", help="Simulate a grid of the process and save a versioned chatter detector "
                 "(features + gradient boosting; classes: stable / period_two / quasi_periodic).\n\n"
                 "Example: rotorlab chatter train --model chatter_model.zip --quick")
    @guarded
    def train_cmd(
        model: Path = typer.Option(..., "--model", help="Model file to write (.zip)."),
        config: Path = typer.Option(None, "--config", help="Chatter TOML whose [milling] table is the process "
                                    "(default: the chapter-9 case)."),
        quick: bool = typer.Option(False, "--quick", help="6 x 10 grid instead of the thesis's 12 x 20."),
        fs_hz: float = typer.Option(2000.0, "--fs-hz", help="Measurement rate of the model's input (Hz)."),
        window_s: float = typer.Option(1.0, "--window-s", help="Analysed window (s)."),
        snr_db: float = typer.Option(20.0, "--snr-db", help="Training noise (dB)."),
        jittered: int = typer.Option(0, "--jittered", min=0, help="Extra points with +-5 %% jittered structure."),
        seed: int = typer.Option(0, "--seed", min=0, help="Random seed."),
    ):
        from rotorlab.ml.chatter_dataset import THESIS_DEPTHS_M, THESIS_SPEEDS_RPM
        from rotorlab.ml.model import ChatterModel

        check_out_dir(model.parent if str(model.parent) else Path("."))
        spec = None
        if config is not None:
            from rotorlab.machining.chatter_config import ChatterConfig

            spec = ChatterConfig.from_toml(config).milling
        d, sp = (THESIS_DEPTHS_M[::2], THESIS_SPEEDS_RPM[::2]) if quick else (THESIS_DEPTHS_M, THESIS_SPEEDS_RPM)
        m = ChatterModel.train(spec, d, sp, fs_hz=fs_hz, window_s=window_s, snr_db=snr_db,
                               duration_s=max(2.0, window_s + 1.0), n_jittered=jittered, jitter=0.05,
                               random_state=seed)
        m.save(model)
        t = m.meta["training"]
        typer.echo(f"trained on {t['n_points']} simulated points (stable / period two / quasi-periodic: "
                   f"{' / '.join(map(str, t['class_counts']))}); data {t['data_wall_s']:.1f} s wall, "
                   f"fit {t['fit_cpu_s']:.2f} CPU-s")
        typer.echo(f"input: {fs_hz:g} Hz, {window_s:g} s windows, x and y displacement; model: {model}")
        if 0 in t["class_counts"]:
            missing = [c for c, k in zip(m.meta["classes"], t["class_counts"], strict=True) if k == 0]
            typer.echo(f"warning: no {' / '.join(missing)} point in the training grid: the model cannot report "
                       "that class" + (" (--quick grid; train without --quick)" if quick else ""), err=True)
        echo_written(None, [model])

    @grp.command("predict", help="Classify recorded signals (CSV with x,y[,time_s] columns; NPZ with x, y "
                 "[, fs_hz, speed_rpm]; WAV with two channels) by their last window.\n\n"
                 "Example: rotorlab chatter predict chatter_model.zip cut.npz --speed-rpm 2225")
    @guarded
    def predict_cmd(
        model: Path = typer.Argument(..., help="Model file from rotorlab chatter train."),
        signals: list[Path] = typer.Argument(..., help="Recorded signals."),
        fs_hz: float = typer.Option(None, "--fs-hz", help="Sampling rate (Hz) if the file has none."),
        speed_rpm: float = typer.Option(None, "--speed-rpm", help="Spindle speed (rpm) if the file has none."),
        allow_other_version: bool = typer.Option(False, "--allow-other-version",
                                                 help="Use a model saved by another rotorlab version."),
    ):
        from rotorlab.ml.model import ChatterModel, read_record

        m = ChatterModel.load(model, allow_other_version=allow_other_version)
        recs = [read_record(s, fs_hz=fs_hz, speed_rpm=speed_rpm) for s in signals]  # all read before output
        results = [m.predict(r["x"], r["y"], r["fs_hz"], r["speed_rpm"]) for r in recs]
        notes = sorted({n for r in results for n in r["notes"]})
        _print_model_notes(notes)
        for r, p in zip(recs, results, strict=True):
            pr = ", ".join(f"{k} {v:.2f}" for k, v in p["probabilities"].items())
            typer.echo(f"{Path(r['source']).name}: {p['label']} ({'CHATTER' if p['chatter'] else 'no chatter'}; {pr})")
        typer.echo("written: nothing (predict only reads)")

    @grp.command("monitor", help="Slide the model's window over a recorded signal: class per window, alarm "
                 "time (after --confirm chatter windows in a row) and, with a known onset, the detection "
                 "latency.\n\nExample: rotorlab chatter monitor chatter_model.zip run.npz --onset-s 1.0")
    @guarded
    def monitor_cmd(
        model: Path = typer.Argument(..., help="Model file from rotorlab chatter train."),
        signal: Path = typer.Argument(..., help="Recorded signal (CSV/NPZ/WAV)."),
        fs_hz: float = typer.Option(None, "--fs-hz", help="Sampling rate (Hz) if the file has none."),
        speed_rpm: float = typer.Option(None, "--speed-rpm", help="Spindle speed (rpm) if the file has none."),
        hop_s: float = typer.Option(0.1, "--hop-s", help="Window step (s)."),
        confirm: int = typer.Option(None, "--confirm", help="Consecutive chatter windows for the alarm (default: "
                                    "one window + one hop, e.g. 11 for 1 s windows every 0.1 s; a depth step into "
                                    "a stable cut reads as chatter for one window length)."),
        onset_s: float = typer.Option(None, "--onset-s", help="Known chatter onset (s) for the latency."),
        start_s: float = typer.Option(0.0, "--start-s", help="Warm-up (s): no alarm from windows ending earlier "
                                      "(the tool's entry into the cut is a decaying transient)."),
        allow_other_version: bool = typer.Option(False, "--allow-other-version",
                                                 help="Use a model saved by another rotorlab version."),
    ):
        from rotorlab.ml.model import ChatterModel, read_record

        m = ChatterModel.load(model, allow_other_version=allow_other_version)
        r = read_record(signal, fs_hz=fs_hz, speed_rpm=speed_rpm)
        onset = onset_s if onset_s is not None else r["onset_s"]
        res = m.monitor(r["x"], r["y"], r["fs_hz"], r["speed_rpm"], hop_s=hop_s, confirm=confirm, onset_s=onset,
                        start_s=start_s)
        _print_model_notes(res["notes"])
        for w in res["windows"]:
            typer.echo(f"{w['end_s']:8.2f} s  {w['label']:<15} P(chatter) {w['p_chatter']:.2f}")
        if res["alarm_s"] is None:
            typer.echo("no chatter alarm" + ("" if onset is None else f" (chatter onset at {onset:g} s: missed)"))
        else:
            if res["latency_s"] is None:
                lat = ""
            elif res["false_alarm"]:
                lat = f"; FALSE ALARM: {-res['latency_s']:.2f} s before the onset at {onset:g} s"
            else:
                lat = f"; detection latency {res['latency_s']:.2f} s after the onset at {onset:g} s"
            typer.echo(f"ALARM at {res['alarm_s']:.2f} s ({res['label_at_alarm']}){lat}"
                       f"; window {res['window_s']:g} s, hop {res['hop_s']:g} s, {res['confirm']} in a row; "
                       f"{1e3 * res['compute_s_per_window']:.0f} ms per window (measured)")
        typer.echo("written: nothing (monitor only reads)")

    @grp.command("regulate", help="Closed-loop spindle-speed regulation in one simulation: cut at --speed-rpm "
                 "and --depth-mm, detect chatter, choose a speed with margin in speed and depth (checked for "
                 "+-1 %% natural frequency), ramp the spindle in the same run, verify in the time signal.\n\n"
                 "Example: rotorlab chatter regulate --speed-rpm 2225 --depth-mm 4 --out results/regulate")
    @guarded
    def regulate_cmd(
        speed_rpm: float = typer.Option(..., "--speed-rpm", help="Starting spindle speed (rpm)."),
        depth_mm: float = typer.Option(..., "--depth-mm", help="Axial depth of cut (mm)."),
        config: Path = typer.Option(None, "--config", help="Chatter TOML whose [milling] table is the process."),
        out: Path = typer.Option(None, "--out", help="Directory for regulation.nc and summary.json."),
        feed_ramp_s: float = typer.Option(0.0, "--feed-ramp-s", help="Feed ramp from zero (s); the thesis "
                                          "experiment reaches 0.1 mm/rev in 4 s."),
        duration_s: float = typer.Option(3.0, "--duration-s", help="Simulated time (s)."),
        model: Path = typer.Option(None, "--model", help="Detector saved by rotorlab chatter train (default: the "
                                   "built-in coherent-residual rule)."),
        allow_other_version: bool = typer.Option(False, "--allow-other-version",
                                                 help="Use a model saved by another rotorlab version."),
    ):
        from rotorlab.machining.speed_regulation import regulate_closed_loop

        if out is not None:
            check_out_dir(out)
        spec = None
        if config is not None:
            from rotorlab.machining.chatter_config import ChatterConfig

            spec = ChatterConfig.from_toml(config).milling
        det = None
        if model is not None:
            from rotorlab.ml.model import ChatterModel

            det = ChatterModel.load(model, allow_other_version=allow_other_version)
            _print_model_notes(det.meta.get("notes", []))
        r = regulate_closed_loop(spec, speed_rpm, depth_mm * 1e-3, duration_s=duration_s, feed_ramp_s=feed_ramp_s,
                                 model=det)
        s = r.summary()
        for line in s["report"]:
            typer.echo(line)
        if out is not None:
            with staged_output(out) as stage:
                r.save(stage / "regulation.nc")
                write_summary(stage / "summary.json", s)
            echo_written(out)
        else:
            echo_written(None)

    app.add_typer(grp, name="chatter")
