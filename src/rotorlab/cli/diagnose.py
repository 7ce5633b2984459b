"""``rotorlab diagnose SIGNAL``: crack verdict for a recorded run-up (thesis 3.4-3.8).

Reads a CSV/NPZ/WAV record (:func:`rotorlab.diagnosis.signal_io.read_recording`), runs
:func:`rotorlab.diagnosis.diagnose.diagnose_recording` with a calibrated detector JSON, prints
the verdict and writes ``summary.json`` and ``report.html`` (features, thresholds, spectrogram)
into ``--out``. No physics here.
"""

from __future__ import annotations

import math
from pathlib import Path

import typer

from rotorlab.cli.common import check_out_dir, guarded, staged_output, write_summary
from rotorlab.core.errors import SignalError, message

_HELP = """Crack diagnosis of a recorded run-up (time, speed or tachometer, displacement).

Prints the verdict with its evidence and writes summary.json and report.html into --out.

Example: rotorlab diagnose src/rotorlab/data/example_runup_crack.npz --out results/diagnose
"""


def _floats(text: str | None):
    if text is None:
        return None
    try:
        vals = [float(v) for v in text.replace(";", ",").split(",") if v.strip()]
    except ValueError as exc:
        raise SignalError(message("The option --criticals", "comma-separated numbers (Hz)",
                                  text, "write e.g. --criticals 34.1,46.7.")) from exc
    if not vals or not all(math.isfinite(v) and v > 0 for v in vals):
        raise SignalError(message("The option --criticals", "positive frequencies (Hz)", text,
                                  "write e.g. --criticals 34.1,46.7."))
    return vals


def run_diagnose(signal: Path, out: Path | None, *, detector: Path | None = None,
                 channel: str | None = None, criticals: str | None = None,
                 time_col: str = "time_s", speed_col: str = "speed_hz", speed_unit: str = "Hz",
                 tacho_col: str | None = None, pulses_per_rev: int = 1,
                 channels: str | None = None, wav_scale: float = 1e-6,
                 wav_columns: str | None = None) -> dict:
    """Read, diagnose, write the outputs; returns the summary dict."""
    from rotorlab.diagnosis.crack import CrackDetector, default_detector_path
    from rotorlab.diagnosis.diagnose import diagnose_recording
    from rotorlab.diagnosis.signal_io import read_recording

    det_path = detector or default_detector_path()
    det, meta = CrackDetector.load(det_path)
    rec = read_recording(signal, time_col=time_col, speed_col=speed_col, speed_unit=speed_unit,
                         tacho_col=tacho_col, pulses_per_rev=pulses_per_rev,
                         channels=channels.split(",") if channels else None,
                         wav_scale=wav_scale,
                         wav_columns=wav_columns.split(",") if wav_columns else None)
    diag = diagnose_recording(rec, det, meta, channel=channel, criticals_hz=_floats(criticals))
    summary = {**diag.summary(), "signal": str(signal), "detector": str(det_path),
               "sample_rate_hz": rec.sample_rate_hz,
               "duration_s": float(rec.time_s[-1] - rec.time_s[0])}
    if out is not None:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        from rotorlab.report import Report

        with staged_output(out) as stage:
            write_summary(stage / "summary.json", summary)
            rep = Report(f"Crack diagnosis of {Path(signal).name}")
            rep.section("Verdict", f"{diag.verdict}: score {diag.score:.2f} against threshold "
                        f"{diag.threshold:.2f} (largest robust z-score of the features over the "
                        f"healthy calibration). Criticals {diag.criticals_hz} Hz "
                        f"({diag.criticals_source}); region II {diag.regions.t_ii_start:.2f}-"
                        f"{diag.regions.t_ii_end:.2f} s.")
            center = dict(zip(det.feature_names_, det.center_, strict=True))
            rep.table([{"feature": k, "value (dB)": f"{v:.2f}",
                        "healthy median (dB)": f"{center[k]:.2f}" if k in center else "-",
                        "z": f"{diag.z_scores[k]:.2f}" if k in center else "not used"}
                       for k, v in diag.features.items()])
            fig, ax = plt.subplots(figsize=(9, 4))
            diag.plot(ax=ax)
            rep.figure(fig, "Spectrogram of the analysed channel; order lines 1X-3X dashed, "
                       "criticals dotted.", save_to=stage / "spectrogram.png")
            plt.close(fig)
            rep.write(stage / "report.html")
    return summary


def register(app: typer.Typer) -> None:
    """Add the ``diagnose`` command to ``app``."""

    @app.command("diagnose", help=_HELP)
    @guarded
    def diagnose_cmd(
        signal: Path = typer.Argument(..., help="Recorded run-up (.csv, .npz or .wav)."),
        out: Path = typer.Option(None, "--out", help="Output directory (summary, report)."),
        detector: Path = typer.Option(None, "--detector",
                                      help="Calibrated detector JSON (default: bundled)."),
        channel: str = typer.Option(None, "--channel", help="Displacement channel to analyse."),
        criticals: str = typer.Option(None, "--criticals",
                                      help="Critical speeds in Hz, e.g. 34.1,46.7 "
                                           "(default: estimated from the record)."),
        time_col: str = typer.Option("time_s", "--time", help="Time column (s)."),
        speed_col: str = typer.Option("speed_hz", "--speed", help="Speed column."),
        speed_unit: str = typer.Option("Hz", "--speed-unit", help="Hz, rpm or rad/s."),
        tacho_col: str = typer.Option(None, "--tacho", help="Tachometer pulse column."),
        pulses_per_rev: int = typer.Option(1, "--ppr", help="Tachometer pulses per revolution."),
        channels: str = typer.Option(None, "--channels",
                                     help="Displacement columns, comma-separated (m)."),
        wav_scale: float = typer.Option(1e-6, "--wav-scale",
                                        help="WAV displacement units to metres."),
        wav_columns: str = typer.Option(None, "--wav-columns",
                                        help="Names of the WAV channels in order."),
    ):
        check_out_dir(out)
        s = run_diagnose(signal, out, detector=detector, channel=channel, criticals=criticals,
                         time_col=time_col, speed_col=speed_col, speed_unit=speed_unit,
                         tacho_col=tacho_col, pulses_per_rev=pulses_per_rev, channels=channels,
                         wav_scale=wav_scale, wav_columns=wav_columns)
        typer.echo(f"verdict: {s['verdict']}")
        typer.echo(f"score: {s['score']:.3f} (threshold {s['threshold']:.3f})")
        typer.echo("features (dB): " + ", ".join(f"{k}={v:.2f}" for k, v in
                                                  s["features_db"].items()))
        typer.echo(f"criticals_hz: {[round(c, 2) for c in s['criticals_hz']]} "
                   f"({s['criticals_source']})")
        if out is not None:
            typer.echo(f"out: {out}")
