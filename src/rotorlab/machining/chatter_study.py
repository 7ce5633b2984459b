"""The chapter-9 milling chatter workflow as one API call: :func:`run_chatter_study`.

For a :class:`~rotorlab.machining.chatter_config.ChatterConfig` it simulates every cut
(speeds x depths, :func:`~rotorlab.machining.milling_sim.simulate_milling`), labels it by the
class of the dominant Floquet multiplier (eq 9.14, :func:`~rotorlab.machining.milling_sim.
floquet_label`), computes the indicators of :mod:`rotorlab.signal.indicators` on the measured
channels (once-per-revolution section, dominant chatter frequency, HHT band), regulates the
spindle speed of the chattering cuts, each in one closed-loop simulation
(:func:`~rotorlab.machining.speed_regulation.regulate_closed_loop`, optional ``[regulate]``) and trains and scores the CNN of :mod:`rotorlab.ml` on a simulated grid
(optional ``[cnn]``, needs torch). Nothing is written: ``rotorlab chatter`` saves the results.
"""

from __future__ import annotations

import logging
import sys
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from rotorlab.core import budget

_log = logging.getLogger(__name__)

__all__ = ["ChatterStudy", "run_chatter_study", "cut_tag"]


@dataclass
class ChatterStudy:
    """Outcome of :func:`run_chatter_study`.

    Attributes
    ----------
    summary : dict
        JSON-safe: ``cuts`` (one entry per cut: verdict, Floquet multiplier, simulation summary,
        indicators, ``file``), ``verdicts``, ``regulation`` (or None), ``cnn`` (or None),
        ``warnings``, ``spec``.
    simulations : dict
        ``file name -> MillingSimResult`` of every cut.
    regulations : dict
        ``(speed_rpm, depth_m) -> regulation result`` of every regulated cut.
    measured : dict
        ``(speed_rpm, depth_m) -> (sim, x_locus, y_locus, t_measured, x_measured)``: the
        measured channels (noisy when ``snr_db`` is set), for figures.
    confusion : ndarray or None
        Confusion matrix of the CNN on the held-out points.
    """

    summary: dict
    simulations: dict = field(default_factory=dict)
    regulations: dict = field(default_factory=dict)
    measured: dict = field(default_factory=dict)
    confusion: Any = None


def cut_tag(speed_rpm: float, depth_m: float) -> str:
    """File-name tag of a cut, e.g. ``2125rpm_4mm``.

    Examples
    --------
    >>> cut_tag(2125.0, 0.004)
    '2125rpm_4mm'
    """
    return f"{speed_rpm:g}rpm_{1e3 * depth_m:g}mm"


def _progress(items, desc: str):
    from tqdm import tqdm

    return tqdm(items, desc=desc, unit="cut", file=sys.stderr, disable=not sys.stderr.isatty(),
                leave=False)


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
    f_ch = dominant_chatter_frequency(xm, fs, tooth_hz, fmax_hz=fs / 2)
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


def _cuts(cfg) -> tuple[list[dict], dict, dict]:
    """Simulate, label and measure every cut. Returns entries, simulations and measured data."""
    from rotorlab.machining.milling_sim import floquet_label, simulate_milling

    cut = cfg.cut
    pts = [(float(n), float(w)) for w in cut.depths for n in cut.speeds_rpm]
    _check_cost(cfg, pts)
    rngs = [np.random.default_rng(s) for s in np.random.SeedSequence(cut.seed).spawn(len(pts))]
    entries, sims, measured = [], {}, {}
    for (n, w), rng in zip(_progress(pts, "cuts"), rngs, strict=True):
        sim = simulate_milling(cfg.milling, n, w, feed_per_tooth_m=cut.feed_per_tooth,
                               duration_s=cut.duration, fs_hz=cut.sample_rate_hz, contact=cut.contact)
        lab = floquet_label(cfg.milling, n, w)
        xl, yl, tm, xm = _measure(sim, cut, rng)
        name = f"cut_{cut_tag(n, w)}.nc"
        sims[name] = sim
        entries.append({
            "speed_rpm": n, "depth_m": w, "verdict": lab["label"], "chatter": lab["label"] != "stable",
            "floquet": {"label": lab["label"], "modulus": lab["modulus"], "multiplier": lab["multiplier"],
                        "chatter_frequencies_hz": lab["chatter_frequencies_hz"]},
            "simulation": sim.summary(),
            "indicators": _indicators(sim, lab, xl, yl, xm, cut.measurement_rate_hz),
            "file": name})
        measured[(n, w)] = (sim, xl, yl, tm, xm)
    return entries, sims, measured


def _regulate(cfg, entries) -> tuple[list[dict], dict]:
    """Regulate every chattering cut in one closed-loop simulation each; the new speed's Floquet class is added."""
    from rotorlab.machining.milling_sim import floquet_label
    from rotorlab.machining.speed_regulation import regulate_closed_loop

    reg = cfg.regulate
    out, results = [], {}
    todo = [e for e in entries if e["chatter"]]
    for e in _progress(todo, "regulation"):
        n, w = e["speed_rpm"], e["depth_m"]
        r = regulate_closed_loop(cfg.milling, n, w, duration_s=max(cfg.cut.duration, 2.5),
                                 window=reg.window, n_speeds=min(reg.n_speeds, 161), depth_margin=reg.margin,
                                 speed_margin=reg.speed_margin, fn_tolerance=reg.fn_tolerance,
                                 feed_ramp_s=reg.feed_ramp_s, snr_db=cfg.cut.snr_db if cfg.cut.snr_db else 20.0)
        rs = r.summary()
        new = float(rs["final_speed_rpm"])
        ch = rs["choice"] or {}
        s = {"speed_rpm": n, "depth_m": w, "new_speed_rpm": new, "moved": new != n,
             "pocket_rpm": ch.get("pocket_rpm"), "speed_margin": ch.get("speed_margin"),
             "depth_margin": ch.get("depth_margin"), "fn_check": ch.get("check"), "why": ch.get("why", []),
             "detected": rs["detected"], "events": rs["events"], "verdict_before": e["verdict"],
             "verdict_after": rs["signal_class_end"], "chatter_after": rs["chatter_end"],
             "suppressed": rs["suppressed"], "ptp_before_um": rs["ptp_before_um"], "ptp_after_um": rs["ptp_end_um"],
             "forced_vibration_flag": rs.get("forced_vibration_flag", False), "report": rs["report"]}
        s["new_speed_floquet"] = floquet_label(cfg.milling, new, w)["label"] if s["moved"] else e["verdict"]
        s["file"] = f"regulation_{cut_tag(n, w)}.nc"
        e["regulation"] = {"new_speed_rpm": new, "suppressed": s["suppressed"],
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
    from rotorlab.ml.chatter_dataset import dataset_arrays, simulate_dataset
    from rotorlab.ml.cnn import ChatterCNN, confusion_matrix
    from rotorlab.ml.features import SIGNAL_CLASSES as LABELS

    c, cut = cfg.cnn, cfg.cut
    _log.info("simulating the CNN grid (%d x %d points)...", len(c.depths), len(c.speeds_rpm))
    ds = simulate_dataset(c.depths, c.speeds_rpm, spec=cfg.milling, duration_s=cut.duration,
                          transient_s=c.transient, snr_db=cut.snr_db, size=c.size,
                          stft_fs_hz=cut.measurement_rate_hz, feed_per_tooth_m=cut.feed_per_tooth,
                          random_state=c.random_state, workers=workers, floquet=False)
    X, y, sp, dp = dataset_arrays(ds, c.image)
    test = _split(y, c.test_fraction, np.random.default_rng(c.random_state))
    _log.info("training the CNN (%d images, %d epochs)...", int((~test).sum()), c.epochs)
    clf = ChatterCNN(epochs=c.epochs, random_state=c.random_state).fit(X[~test], y[~test])
    pred = clf.predict(X[test])
    C = confusion_matrix(y[test], pred, list(range(len(LABELS))))
    summary = {"image": c.image, "split": "stratified random (measures interpolation on the grid; speed-blocked "
               "folds and an independent set: rotorlab.ml.evaluation.evaluate, chapter-9 case)",
               "n_points": int(y.size), "n_train": int((~test).sum()),
               "n_test": int(test.sum()),
               "class_counts": dict(zip(LABELS, np.bincount(y, minlength=len(LABELS)).tolist(), strict=True)),
               "test_accuracy": float(np.mean(pred == y[test])) if test.any() else None,
               "train_accuracy": float(clf.score(X[~test], y[~test])),
               "confusion": C.tolist(), "labels": list(LABELS),
               "test_points": [{"speed_rpm": float(a), "depth_m": float(b), "label": LABELS[int(t)],
                                "predicted": LABELS[int(p)]}
                               for a, b, t, p in zip(sp[test], dp[test], y[test], pred, strict=True)]}
    return summary, C


def run_chatter_study(cfg, workers: int = 1) -> ChatterStudy:
    """Run the chatter study of a config (cuts, optional regulation and CNN); write nothing.

    Parameters
    ----------
    cfg : ChatterConfig
        The validated config (:meth:`ChatterConfig.from_toml`).
    workers : int
        Sweep worker processes for the CNN grid.

    Returns
    -------
    ChatterStudy

    Raises
    ------
    ParameterError
        ``[cnn]`` enabled without torch installed (before any work), or a request that would
        exhaust memory.
    """
    use_cnn = cfg.cnn is not None and cfg.cnn.enabled
    if use_cnn:
        from rotorlab.ml.cnn import require_torch

        require_torch()  # fail before any work
    use_reg = cfg.regulate is not None and cfg.regulate.enabled
    summary: dict = {"spec": cfg.to_dict()}
    warn = []
    if use_reg and (cfg.cut.contact != "fly_over" or cfg.cut.sample_rate_hz != 20000.0):
        warn.append("the regulation's closed-loop runs use the fly-over model at 20 kHz")
    if use_reg and (cfg.regulate.choose != "min_vibration" or cfg.regulate.n_candidates != 7):
        warn.append("[regulate] choose / n_candidates are not used by the closed-loop regulation (the speed is the "
                    "middle of the robust part of the pocket)")
    entries, sims, measured = _cuts(cfg)
    summary["cuts"] = entries
    summary["verdicts"] = {f"{e['speed_rpm']:g} rpm, {1e3 * e['depth_m']:g} mm": e["verdict"]
                           for e in entries}
    regs, C = {}, None
    summary["regulation"] = None
    if use_reg:
        summary["regulation"], regs = _regulate(cfg, entries)
    summary["cnn"] = None
    if use_cnn:
        summary["cnn"], C = _cnn(cfg, workers)
    summary["warnings"] = warn
    return ChatterStudy(summary, sims, regs, measured, C)
