"""The crack-detector study: calibration, fresh false-alarm test, detection and limit of detection.

Three disjoint sets of simulated chapter-3 rotors (switching control, ball bearing; supports
+-20 %, bearing clearance 10-30 um, unbalance phase random), each drawn with its own seed so
that no test rotor or noise seed is ever used in calibration:

* ``calibration``: healthy rotors; their noise-free ratios give the healthy population
  (:meth:`~rotorlab.diagnosis.line_ratio.LineRatioDetector.fit_population`), and
  :data:`CAL_DRAWS` noisy records each, SNR uniform over :data:`SNR_II_RANGE_DB`, the
  conformal threshold;
* ``test``: fresh healthy rotors, each at every SNR of :data:`SNR_LEVELS_II_DB` and once at a
  random SNR, with fresh noise seeds: the false-alarm rate per SNR with its Clopper-Pearson
  interval;
* ``cracked``: fresh rotors with cracks of the depths :data:`DEPTHS` at every SNR level: the
  detection rate and the limit of detection against SNR.

The noise-free runs are cached on disk (:mod:`rotorlab.diagnosis.crack_cache`), and so are the
features of each set (``features_<key>.npz``), so a rerun on the same cache only reads files.
"""

from __future__ import annotations

import hashlib
import json
import logging
import time
from dataclasses import asdict
from pathlib import Path

import numpy as np

from rotorlab.diagnosis.crack_cache import (
    CACHE_VERSION,
    REGION_II_OFFSET_DB,
    cached_runs,
    noisy_record,
    with_depth,
)
from rotorlab.diagnosis.crack_dataset import sample_cases
from rotorlab.diagnosis.line_ratio import (
    LineRatioDetector,
    clopper_pearson,
    line_ratio_features,
    record_snr_db,
)

__all__ = ["SEEDS", "DEPTHS", "SNR_II_RANGE_DB", "SNR_LEVELS_II_DB", "study_cases",
           "set_features", "run_study", "calibrate_bundled"]

_log = logging.getLogger(__name__)

SEEDS = {"calibration": 2101, "test": 2202, "cracked": 2303}
SIZES = {"calibration": 100, "test": 300, "cracked": 40}
QUICK_SIZES = {"calibration": 10, "test": 10, "cracked": 4}
DEPTHS = (0.03, 0.04, 0.05, 0.06, 0.075, 0.1)
#: Region-II SNR range of the calibration (dB): whole-record 20-60 dB for this rotor.
SNR_II_RANGE_DB = (20.0 - REGION_II_OFFSET_DB, 60.0 - REGION_II_OFFSET_DB)
SNR_LEVELS_II_DB = tuple(float(v) - REGION_II_OFFSET_DB for v in (20, 30, 40, 50, 60))
CAL_DRAWS = 3
FEATURES_VERSION = "2"


def study_cases(quick: bool = False) -> dict:
    """The three sets of rotor variations (``"calibration"``, ``"test"``, ``"cracked"``)."""
    n = QUICK_SIZES if quick else SIZES
    return {k: sample_cases(n[k], (), True, True, SEEDS[k]) for k in SEEDS}


def _features_one(run, snr, seed):
    from rotorlab.diagnosis.crack import runup_regions

    t, sp, x = noisy_record(run, snr, seed)
    reg = runup_regions(t, sp, run["criticals_hz"])
    f = line_ratio_features(t, sp, x, reg)
    f["snr_ii_db"] = record_snr_db(t, sp, x, reg, lowpass_hz=150.0) if snr is not None \
        else float("inf")
    return f


def set_features(runs, draws, cache_dir, label: str) -> dict:
    """Features of ``(run index, snr, seed)`` draws on cached runs; cached in ``cache_dir``.

    Returns ``{"R", "sigma"}`` (n, 4) arrays, ``"snr_ii_db"`` measured and ``"snr_set"`` (n,).
    """
    key = hashlib.sha1(json.dumps([CACHE_VERSION, FEATURES_VERSION, label,
                                   [[int(i), s, int(d)] for i, s, d in draws]]).encode()
                       ).hexdigest()[:16]
    path = Path(cache_dir) / f"features_{key}.npz"
    if path.exists():
        try:
            with np.load(path) as z:
                return {k: z[k] for k in z.files}
        except (OSError, ValueError):
            pass
    t0 = time.perf_counter()
    feats = []
    for j, (i, snr, seed) in enumerate(draws):
        feats.append(_features_one(runs[i], snr, seed))
        if (j + 1) % 200 == 0:
            _log.info("%s: features %d/%d (%.0f s)", label, j + 1, len(draws),
                      time.perf_counter() - t0)
    R, S = LineRatioDetector.rows(feats)
    out = {"R": R, "sigma": S, "snr_ii_db": np.array([f["snr_ii_db"] for f in feats]),
           "snr_set": np.array([np.inf if s is None else s for _, s, _ in draws], float),
           "one_x_over_floor_db": np.array([f["one_x_over_floor_db"] for f in feats])}
    np.savez(path, **out)
    return out


def _draws(n_runs, snrs, seed, per_run: int | None = None, rng_range=None):
    rng = np.random.default_rng(seed)
    out = []
    for i in range(n_runs):
        if rng_range is not None:
            for _ in range(per_run or 1):
                out.append((i, float(rng.uniform(*rng_range)), int(rng.integers(2**31))))
        else:
            for s in snrs:
                out.append((i, s if s is None else float(s), int(rng.integers(2**31))))
    return out


def _rate(k: int, n: int) -> dict:
    lo, hi = clopper_pearson(k, n)
    return {"k": int(k), "n": int(n), "rate": k / n if n else float("nan"),
            "ci95": [lo, hi]}


def run_study(cache_dir, *, quick: bool = False, false_alarm_rate: float = 0.03,
              workers: int = 1) -> dict:
    """Simulate (or read) the three sets, calibrate, and measure; returns the study dict.

    ``workers`` simulate the missing runs in parallel processes. The dict holds the fitted
    ``detector`` (:class:`LineRatioDetector`, its ``domain``
    filled in), ``false_alarms`` per SNR level and at random SNR, ``detection`` per depth and
    SNR level, ``limit_of_detection`` per SNR level, with Clopper-Pearson 95 % intervals.
    """
    cases = study_cases(quick)
    kw = {"workers": workers}
    runs = {"calibration": cached_runs(cases["calibration"], cache_dir,
                                       label="healthy calibration", **kw),
            "test": cached_runs(cases["test"], cache_dir, label="healthy test", **kw)}
    depth_runs = {d: cached_runs(with_depth(cases["cracked"], d), cache_dir,
                                 label=f"cracked a/D {d:g}", **kw) for d in DEPTHS}
    nc, nt, nk = (len(cases[k]) for k in ("calibration", "test", "cracked"))
    clean = set_features(runs["calibration"], [(i, None, 0) for i in range(nc)], cache_dir,
                         "calibration clean")
    cal = set_features(runs["calibration"], _draws(nc, None, 11, CAL_DRAWS, SNR_II_RANGE_DB),
                       cache_dir, "calibration noisy")
    det = LineRatioDetector(false_alarm_rate=false_alarm_rate).fit_population(clean["R"])
    det.fit_threshold(cal["R"], cal["sigma"])
    levels = list(SNR_LEVELS_II_DB)
    test = set_features(runs["test"], _draws(nt, levels + [None], 22), cache_dir, "test levels")
    test_rand = set_features(runs["test"], _draws(nt, None, 23, 1, SNR_II_RANGE_DB), cache_dir,
                             "test random")
    fa = {}
    pt = det.predict(test["R"], test["sigma"])
    for s in levels:
        m = test["snr_set"] == s
        fa[f"{s + REGION_II_OFFSET_DB:g}"] = _rate(int(pt[m].sum()), int(m.sum()))
    m = ~np.isfinite(test["snr_set"])
    fa_clean = _rate(int(pt[m].sum()), int(m.sum()))
    pr = det.predict(test_rand["R"], test_rand["sigma"])
    fa_random = _rate(int(pr.sum()), pr.size)
    detection, lod = {}, {}
    for d in DEPTHS:
        f = set_features(depth_runs[d], _draws(nk, levels, 33 + int(1000 * d)), cache_dir,
                         f"cracked {d:g}")
        p = det.predict(f["R"], f["sigma"])
        for s in levels:
            m = f["snr_set"] == s
            detection.setdefault(f"{d:g}", {})[f"{s + REGION_II_OFFSET_DB:g}"] = _rate(
                int(p[m].sum()), int(m.sum()))
    for s in levels:
        key = f"{s + REGION_II_OFFSET_DB:g}"
        ok = [d for d in DEPTHS if detection[f"{d:g}"][key]["rate"] >= 0.95]
        lod[key] = min(ok) if ok else None
    crit = np.array([r["criticals_hz"] for r in runs["calibration"]])
    t_ii = np.array([r["t_ii"] for r in runs["calibration"]])
    worst = max(fa.values(), key=lambda v: v["rate"])
    det.domain = {
        "criticals_hz_min": crit.min(axis=0).tolist(), "criticals_hz_max": crit.max(axis=0).tolist(),
        "snr_ii_db_range": [float(np.nanmin(cal["snr_ii_db"])), float(np.nanmax(cal["snr_ii_db"]))],
        "snr_whole_record_db_range": [SNR_II_RANGE_DB[0] + REGION_II_OFFSET_DB,
                                      SNR_II_RANGE_DB[1] + REGION_II_OFFSET_DB],
        "speed_rate_hz_per_s": 4.0, "speed_start_hz": 0.0, "speed_end_hz": 60.0,
        "region_ii_s_range": [float(t_ii[:, 0].min()), float(t_ii[:, 1].max())],
        "one_x_over_floor_db_min": float(np.nanmin(cal["one_x_over_floor_db"])),
        "snr_offset_db": REGION_II_OFFSET_DB,
        "noise_free_tested": bool(fa_clean["ci95"][0] <= false_alarm_rate),
        "false_alarm_measured": {"per_whole_record_snr_db": fa, "random_snr": fa_random,
                                 "noise_free": fa_clean,
                                 "worst": worst, "test_rotors": nt},
        "detection_measured": detection, "limit_of_detection_a_over_d": lod,
        "calibration": f"{nc} healthy rotors (seed {SEEDS['calibration']}) noise-free for the "
                       f"population, {CAL_DRAWS} noisy records each at region-II SNR "
                       f"{SNR_II_RANGE_DB[0]:g}-{SNR_II_RANGE_DB[1]:g} dB for the threshold; "
                       "switching control, ball bearing, supports +-20 %, clearance 10-30 um",
    }
    return {"detector": det, "false_alarms": fa, "false_alarm_random_snr": fa_random,
            "false_alarm_noise_free": fa_clean,
            "detection": detection, "limit_of_detection": lod,
            "sizes": {"calibration": nc, "test": nt, "cracked": nk},
            "test_scores": {"levels": det.score(test["R"], test["sigma"]).tolist(),
                            "snr_set": test["snr_set"].tolist()},
            "cases": {k: [asdict(c) for c in v[:2]] for k, v in cases.items()}}


COMPARE_DEPTHS = (0.03, 0.04)
COMPARE_SIZES = {"calibration": 40, "cracked": 20}


def run_switching_comparison(cache_dir, *, quick: bool = False, workers: int = 1,
                             false_alarm_rate: float = 0.03) -> dict:
    """Negative feedback instead of switching: its own detector, detection of small cracks.

    The same calibration recipe (population from noise-free healthy rotors, conformal
    threshold at ``false_alarm_rate`` on noisy ones) with plain negative feedback in region
    II; detection of a/D :data:`COMPARE_DEPTHS` at whole-run-up SNR 30 and 40 dB on the first
    :data:`COMPARE_SIZES` ``["cracked"]`` rotors of the study's cracked set (fresh, the same
    rotors the switching numbers use). No false-alarm test set: the rates compare at the same
    nominal threshold rank.
    """
    from dataclasses import replace

    n = {"calibration": 10, "cracked": 4} if quick else dict(COMPARE_SIZES)
    cal = [replace(c, switching=False) for c in
           sample_cases(n["calibration"], (), False, True, SEEDS["calibration"])]
    crk = [replace(c, switching=False) for c in
           sample_cases(n["cracked"], (), False, True, SEEDS["cracked"])]
    runs = cached_runs(cal, cache_dir, label="negative feedback: healthy", workers=workers)
    clean = set_features(runs, [(i, None, 0) for i in range(len(cal))], cache_dir,
                         "negfb calibration clean")
    noisy = set_features(runs, _draws(len(cal), None, 12, CAL_DRAWS, SNR_II_RANGE_DB),
                         cache_dir, "negfb calibration noisy")
    det = LineRatioDetector(false_alarm_rate=false_alarm_rate).fit_population(clean["R"])
    det.fit_threshold(noisy["R"], noisy["sigma"])
    levels = [30.0 - REGION_II_OFFSET_DB, 40.0 - REGION_II_OFFSET_DB]
    out = {}
    for d in COMPARE_DEPTHS:
        rr = cached_runs(with_depth(crk, d), cache_dir, label=f"negative feedback: a/D {d:g}",
                         workers=workers)
        f = set_features(rr, _draws(len(crk), levels, 44 + int(1000 * d)), cache_dir,
                         f"negfb cracked {d:g}")
        p = det.predict(f["R"], f["sigma"])
        for s in levels:
            m = f["snr_set"] == s
            out.setdefault(f"{d:g}", {})[f"{s + REGION_II_OFFSET_DB:g}"] = _rate(
                int(p[m].sum()), int(m.sum()))
    return {"detection": out, "sizes": n, "threshold": det.threshold_}


def calibrate_bundled(path, cache_dir, quick: bool = False, workers: int = 2) -> Path:
    """Run the study and write the bundled detector JSON (with its domain and measured rates).

    Command (about 640 short run-ups, ~30 min on one core the first time; minutes after)::

        python -m rotorlab.diagnosis.crack_study src/rotorlab/data/crack_detector_default.json \
            results/cache/crack_runs
    """
    st = run_study(cache_dir, quick=quick, workers=workers)
    return st["detector"].save(path, lowpass_hz=150.0, channel="disk1.v",
                               criticals_hz=[float(np.mean(v)) for v in zip(
                                   st["detector"].domain["criticals_hz_min"],
                                   st["detector"].domain["criticals_hz_max"], strict=True)])


def rate_text(r: dict) -> str:
    """``"3 % (4/150; 95 % CI 0.7-6.7 %)"`` from a rate dict."""
    lo, hi = r["ci95"]
    return f"{100 * r['rate']:.1f} % ({r['k']}/{r['n']}; 95 % CI {100 * lo:.1f}-{100 * hi:.1f} %)"


if __name__ == "__main__":  # pragma: no cover
    import sys

    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(message)s")
    out = calibrate_bundled(sys.argv[1], sys.argv[2] if len(sys.argv) > 2 else
                            "results/cache/crack_runs")
    print(out)
