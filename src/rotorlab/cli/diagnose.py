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

from rotorlab.cli.common import check_out_dir, echo_written, guarded, staged_output, write_summary
from rotorlab.core.errors import SignalError, message

_HELP = """Crack diagnosis of a recorded run-up (time, speed or tachometer, displacement).

Prints the verdict with its evidence (the features used, the one that drove it, the margin to
the threshold and the measured false-alarm rate the threshold stands for) and writes
summary.json and report.html into --out. A record outside the detector's calibration (a
coast-down, another machine's criticals, another speed rate, a wrong speed unit, mostly noise)
gets the verdict "cannot judge" with the reason and what would make it judgeable.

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
    from rotorlab.diagnosis.crack import default_detector_path
    from rotorlab.diagnosis.diagnose import diagnose_recording
    from rotorlab.diagnosis.line_ratio import LineRatioDetector
    from rotorlab.diagnosis.signal_io import read_recording

    det_path = detector or default_detector_path()
    det, meta = LineRatioDetector.load(det_path)
    rec = read_recording(signal, time_col=time_col, speed_col=speed_col, speed_unit=speed_unit,
                         tacho_col=tacho_col, pulses_per_rev=pulses_per_rev,
                         channels=channels.split(",") if channels else None,
                         wav_scale=wav_scale,
                         wav_columns=wav_columns.split(",") if wav_columns else None)
    diag = diagnose_recording(rec, det, meta, channel=channel, criticals_hz=_floats(criticals),
                              speed_unit=speed_unit if tacho_col is None else "Hz")
    summary = {**diag.summary(), "explanation": diag.explanation(), "signal": str(signal),
               "detector": str(det_path), "sample_rate_hz": rec.sample_rate_hz,
               "duration_s": float(rec.time_s[-1] - rec.time_s[0]),
               "snr_offset_db": det.domain.get("snr_offset_db")}
    if out is not None:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        from rotorlab.report import Report

        with staged_output(out) as stage:
            write_summary(stage / "summary.json", summary)
            rep = Report(f"Crack diagnosis of {Path(signal).name}")
            rep.section("Verdict", f"{diag.verdict}. " + " ".join(
                ln[0].upper() + ln[1:] + "." for ln in diag.explanation()) + (
                f" Criticals {[round(c, 2) for c in diag.criticals_hz]} Hz "
                f"({diag.criticals_source})." if diag.criticals_hz else ""))
            if diag.judged:
                rep.table(feature_rows(diag))
            fig, ax = plt.subplots(figsize=(9, 4))
            diag.plot(ax=ax)
            rep.figure(fig, "Spectrogram of the analysed channel; order lines 1X-3X dashed, "
                       "criticals dotted.", save_to=stage / "spectrogram.png", interactive=True)
            plt.close(fig)
            rep.write(stage / "report.html")
    return summary


def _fmt_db(v) -> str:
    return "below noise" if v is None or not math.isfinite(v) else f"{v:.1f}"


def feature_rows(diag) -> list[dict]:
    """Report rows of the features used, the driving one marked."""
    return [{"feature": k, "what": v["description"], "value (dB re 1X)": _fmt_db(v["ratio_db"]),
             "healthy median (dB re 1X)": _fmt_db(v["healthy_db"]),
             "noise deviation (dB re 1X)": _fmt_db(v["noise_sigma_db"]),
             "z": "-" if v["z"] is None else f"{v['z']:.2f}",
             "drove the verdict": "yes" if k == diag.driver else ""}
            for k, v in diag.features.items()]


def feature_rows_from_summary(s: dict) -> list[str]:
    """One stdout line per feature used."""
    out = []
    for k, v in s["features"].items():
        z = "-" if v["z"] is None else f"{v['z']:.2f}"
        out.append(f"{k} ({v['description']}): {_fmt_db(v['ratio_db'])}; healthy "
                   f"{_fmt_db(v['healthy_db'])}; noise {_fmt_db(v['noise_sigma_db'])}; z {z}"
                   + ("  <- drove the verdict" if k == s["driver"] else ""))
    return out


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
        for line in s["explanation"]:
            typer.echo(line)
        if s["judged"]:
            typer.echo("features used (kX power over 1X near the crossing, dB; healthy median; "
                       "noise deviation; z):")
            for r in feature_rows_from_summary(s):
                typer.echo("  " + r)
        if s["criticals_hz"]:
            typer.echo(f"criticals_hz: {[round(c, 2) for c in s['criticals_hz']]} "
                       f"({s['criticals_source']})")
        if s["judged"]:
            off = s.get("snr_offset_db") or 0.0
            typer.echo(f"region-II SNR: {s['snr_region_ii_db']:.1f} dB (whole run-up about "
                       f"{s['snr_region_ii_db'] + off:.0f} dB)")
        if out is not None:
            echo_written(out)
