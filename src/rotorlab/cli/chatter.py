"""``rotorlab chatter``: milling chatter in the time domain (thesis chapter 9).

The config is a TOML file (:class:`rotorlab.machining.chatter_config.ChatterConfig`) with a
``[milling]`` table (the process), a ``[cut]`` table (speeds x depths and the simulation and
measurement settings), and optional ``[regulate]`` (spindle-speed regulation of chattering
cuts) and ``[cnn]`` (a CNN trained on a simulated grid; needs the optional torch) tables.
Bundled example: ``src/rotorlab/data/chatter_chapter9.toml``.

Per cut the command calls :func:`~rotorlab.machining.milling_sim.simulate_milling`,
:func:`~rotorlab.machining.milling_sim.floquet_label` (the verdict: the class of the dominant
Floquet multiplier of eq 9.14) and the indicators of :mod:`rotorlab.signal.indicators` on the
measured channels (once-per-revolution section, dominant chatter frequency, HHT band, STFT and
tool-locus images); :func:`~rotorlab.machining.speed_regulation.regulate_speed` for the
chattering cuts; :mod:`rotorlab.ml` for the classifier. No physics here.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import typer

from rotorlab.cli.common import check_out_dir, guarded, is_tty, staged_output, write_summary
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


def _tag(speed_rpm: float, depth_m: float) -> str:
    """File-name tag of a cut, e.g. ``2125rpm_4mm``."""
    return f"{speed_rpm:g}rpm_{1e3 * depth_m:g}mm"


def _progress(items, desc: str):
    from tqdm import tqdm

    return tqdm(items, desc=desc, unit="cut", file=sys.stderr, disable=not is_tty(), leave=False)


def _measure(sim, cut, rng):
    """Measured channels of the steady part: tool locus (100/rev) and the resampled x (noisy)."""
    from rotorlab.signal.stft import add_noise

    xl, yl = sim.per_revolution(100)
    t0 = float(sim.data["time_s"].values[sim.steady.start])
    tm, xm, _ = sim.sampled(cut.measurement_rate_hz, start_s=t0)
    if cut.snr_db is not None:
        xl, yl = add_noise(xl, cut.snr_db, rng), add_noise(yl, cut.snr_db, rng)
        xm = add_noise(xm, cut.snr_db, rng)
    return xl, yl, tm, xm


def _indicators(sim, lab, xl, yl, xm, fs) -> dict:
    from rotorlab.signal.indicators import (
        dominant_chatter_frequency,
        hht,
        nearest_member,
        once_per_rev_indicator,
    )

    opr = once_per_rev_indicator(xl[::100], yl[::100], xl, yl)
    tooth_hz = 1.0 / float(sim.data.attrs["tooth_period_s"])
    f_ch = dominant_chatter_frequency(xm, fs, tooth_hz, fmax=fs / 2)
    lo, hi = hht(xm, fs, max_imf=5).frequency_range()
    return {"once_per_rev_verdict": opr["verdict"], "once_per_rev_spread": opr["spread"],
            "period_two_ratio": opr["period_two_ratio"], "chatter_frequency_hz": f_ch,
            "nearest_floquet_frequency_hz": nearest_member(f_ch, lab["chatter_frequencies_hz"]),
            "hht_band_hz": [lo, hi]}


def _check_cost(cfg, pts) -> None:
    """Refuse, before the first cut, a set of cuts that exhausts memory or runs for hours."""
    from rotorlab.machining.milling_sim import estimate_milling, steps_per_tooth

    teeth = int(cfg.milling.n_teeth)
    ests = [estimate_milling(cfg.milling, int(np.ceil(cfg.cut.duration * n * teeth / 60.0 * steps_per_tooth(
        n, teeth, cfg.cut.sample_rate_hz)))) for n, _ in pts]
    biggest = max(ests, key=lambda e: e.memory_bytes)
    budget.check(budget.Estimate(
        f"The {len(pts)} simulated cuts of [cut]", biggest.memory_bytes,
        sum(e.seconds for e in ests), f"{len(pts)} cuts, the largest {biggest.counts}",
        "use fewer speeds or depths, a lower sample_rate_hz or a shorter duration."))


def _cuts(cfg, stage: Path) -> tuple[list[dict], dict]:
    """Simulate, label and measure every cut; save each simulation. Returns entries and plot data."""
    from rotorlab.machining.milling_sim import floquet_label, simulate_milling

    cut = cfg.cut
    pts = [(float(n), float(w)) for w in cut.depths for n in cut.speeds_rpm]
    _check_cost(cfg, pts)
    rngs = [np.random.default_rng(s) for s in np.random.SeedSequence(cut.seed).spawn(len(pts))]
    entries, plots = [], {}
    for (n, w), rng in zip(_progress(pts, "cuts"), rngs, strict=True):
        sim = simulate_milling(cfg.milling, n, w, feed_per_tooth_m=cut.feed_per_tooth,
                               duration_s=cut.duration, fs_hz=cut.sample_rate_hz, contact=cut.contact)
        lab = floquet_label(cfg.milling, n, w)
        xl, yl, tm, xm = _measure(sim, cut, rng)
        name = f"cut_{_tag(n, w)}.nc"
        sim.save(stage / name)
        entries.append({
            "speed_rpm": n, "depth_m": w, "verdict": lab["label"], "chatter": lab["label"] != "stable",
            "floquet": {"label": lab["label"], "modulus": lab["modulus"], "multiplier": lab["multiplier"],
                        "chatter_frequencies_hz": lab["chatter_frequencies_hz"]},
            "simulation": sim.summary(),
            "indicators": _indicators(sim, lab, xl, yl, xm, cut.measurement_rate_hz),
            "file": name})
        plots[(n, w)] = (sim, xl, yl, tm, xm)
    return entries, plots


def _regulate(cfg, entries, stage: Path) -> tuple[list[dict], dict]:
    """Regulate the speed of every chattering cut; the new speed's Floquet class is added."""
    from rotorlab.machining.milling_sim import floquet_label
    from rotorlab.machining.speed_regulation import regulate_speed

    reg = cfg.regulate
    out, results = [], {}
    todo = [e for e in entries if e["chatter"]]
    for e in _progress(todo, "regulation"):
        n, w = e["speed_rpm"], e["depth_m"]
        r = regulate_speed(cfg.milling, n, w, window=reg.window, n_speeds=reg.n_speeds, margin=reg.margin,
                           duration_s=cfg.cut.duration, feed_per_tooth_m=cfg.cut.feed_per_tooth,
                           choose=reg.choose, n_candidates=reg.n_candidates)
        s = r.summary()
        new = float(s["new_speed_rpm"])
        s["moved"] = new != n
        s["new_speed_floquet"] = floquet_label(cfg.milling, new, w)["label"] if s["moved"] else e["verdict"]
        s["file"] = f"regulation_{_tag(n, w)}.nc"
        r.save(stage / s["file"])
        e["regulation"] = {"new_speed_rpm": new, "suppressed": s.get("suppressed", False),
                           "new_speed_floquet": s["new_speed_floquet"]}
        out.append(s)
        results[(n, w)] = r
    return out, results


def _split(y, fraction: float, rng) -> np.ndarray:
    """Stratified test mask: ``fraction`` of every class (at least one when it has two or more)."""
    test = np.zeros(y.size, bool)
    for c in np.unique(y):
        idx = rng.permutation(np.flatnonzero(y == c))
        k = int(round(fraction * idx.size))
        if idx.size >= 2:
            k = min(max(k, 1), idx.size - 1)
        else:
            k = 0
        test[idx[:k]] = True
    return test


def _cnn(cfg, workers: int) -> tuple[dict, np.ndarray]:
    """Simulate the grid, train on the stratified training part, score the held-out part."""
    from rotorlab.machining.milling_sim import LABELS
    from rotorlab.ml.chatter_dataset import dataset_arrays, simulate_dataset
    from rotorlab.ml.cnn import ChatterCNN, confusion_matrix

    c, cut = cfg.cnn, cfg.cut
    typer.echo(f"simulating the CNN grid ({len(c.depths)} x {len(c.speeds_rpm)} points)...", err=True)
    ds = simulate_dataset(c.depths, c.speeds_rpm, spec=cfg.milling, duration_s=cut.duration,
                          transient_s=c.transient, snr_db=cut.snr_db, size=c.size,
                          stft_fs_hz=cut.measurement_rate_hz, feed_per_tooth_m=cut.feed_per_tooth,
                          random_state=c.random_state, workers=workers)
    X, y, sp, dp = dataset_arrays(ds, c.image)
    test = _split(y, c.test_fraction, np.random.default_rng(c.random_state))
    typer.echo(f"training the CNN ({int((~test).sum())} images, {c.epochs} epochs)...", err=True)
    clf = ChatterCNN(epochs=c.epochs, random_state=c.random_state).fit(X[~test], y[~test])
    pred = clf.predict(X[test])
    C = confusion_matrix(y[test], pred, list(range(len(LABELS))))
    summary = {"image": c.image, "n_points": int(y.size), "n_train": int((~test).sum()),
               "n_test": int(test.sum()),
               "class_counts": dict(zip(LABELS, np.bincount(y, minlength=len(LABELS)).tolist(), strict=True)),
               "test_accuracy": float(np.mean(pred == y[test])) if test.any() else None,
               "train_accuracy": float(clf.score(X[~test], y[~test])),
               "confusion": C.tolist(), "labels": list(LABELS),
               "test_points": [{"speed_rpm": float(a), "depth_m": float(b), "label": LABELS[int(t)],
                                "predicted": LABELS[int(p)]}
                               for a, b, t, p in zip(sp[test], dp[test], y[test], pred, strict=True)]}
    return summary, C


def _cut_figure(sim, xl, yl, tm, xm, fs, title):
    import matplotlib.pyplot as plt

    from rotorlab.signal.indicators import stft_image

    fig, ax = plt.subplots(1, 3, figsize=(13, 3.2), gridspec_kw={"width_ratios": [2.2, 1.2, 1.0]})
    sim.plot(ax=ax[0])
    fmax = min(fs / 2, 1000.0)
    img = stft_image(xm, fs, size=96, fmax=fmax)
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

    config = Path(config)
    cfg = ChatterConfig.from_toml(config)
    use_cnn = cfg.cnn is not None and cfg.cnn.enabled
    if use_cnn:
        from rotorlab.ml.cnn import require_torch

        require_torch()  # fail before any work
    use_reg = cfg.regulate is not None and cfg.regulate.enabled
    summary: dict = {"config": str(config), "spec": cfg.to_dict()}
    warn = []
    if use_reg and (cfg.cut.contact != "fly_over" or cfg.cut.sample_rate_hz != 20000.0):
        warn.append("the regulation's detection and verification runs use the fly-over model at 20 kHz")
    with staged_output(out) as stage:
        entries, plots = _cuts(cfg, stage)
        summary["cuts"] = entries
        summary["verdicts"] = {f"{e['speed_rpm']:g} rpm, {1e3 * e['depth_m']:g} mm": e["verdict"] for e in entries}
        regs, C = {}, None
        summary["regulation"] = None
        if use_reg:
            summary["regulation"], regs = _regulate(cfg, entries, stage)
        summary["cnn"] = None
        if use_cnn:
            summary["cnn"], C = _cnn(cfg, workers)
        summary["warnings"] = warn
        write_summary(stage / "summary.json", summary)
        _report(cfg, config, summary, plots, regs, C, stage)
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
