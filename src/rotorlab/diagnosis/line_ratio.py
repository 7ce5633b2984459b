"""Sensor-independent crack features and the noise-aware crack detector (thesis 3.4-3.8).

The crack's breathing makes the shaft stiffness vary at 2X (and kX); during a run-up the kX
forcing kicks mode ``i`` as the kX line crosses the critical ``f_i`` (spin ``f_i / k``). The
features here measure that kick **as a machine property, not against the sensor's noise**:

* ``R_ki`` = (power along the kX line near the crossing - the noise power expected there) /
  (power along the 1X line over the same frames), k = 2, 3 and i = 1, 2 (-). A healthy rotor
  with a ball bearing has its own small kX lines; they do not move with the sensor's SNR
  (the noise is subtracted), unlike a line-over-noise-floor feature, which grows as the
  sensor gets quieter.
* ``sigma_ki``: the standard deviation of ``R_ki`` that the record's own noise causes,
  measured on the record: the same statistic in bands of the same width beside the kX line
  (bins away from every order line and critical), where only noise is.

:class:`LineRatioDetector` compares each ``R_ki`` with the healthy population (median
``mu``, robust spread ``s``, from noise-free simulated healthy rotors) as
``z = (R - mu) / sqrt(s^2 + sigma^2)``; the score is the largest ``z``. Because ``sigma`` is
measured per record, one threshold holds across sensor SNRs; it is set by the split-conformal
rank on noisy healthy calibration records spanning the SNR range, and its false-alarm rate is
measured on fresh healthy records (:mod:`rotorlab.cases.diagnosis_ch3`).

:func:`record_snr_db` measures the region-II SNR of a record (signal power over region II
against the white-noise power from the spectrogram's floor), for the domain checks
(:mod:`rotorlab.diagnosis.domain`).
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from rotorlab.core.errors import ParameterError, SignalError, message

__all__ = ["LINE_FEATURES", "line_ratio_features", "record_snr_db", "LineRatioDetector",
           "wilson_interval", "clopper_pearson"]

#: Crossing features of the detector: kX line crossing critical i.
LINE_FEATURES = ("x2c1", "x2c2", "x3c1", "x3c2")


def _stft_power(x, fs, window_s, overlap):
    import scipy.signal as sps

    nper = int(round(window_s * fs))
    f, tt, z = sps.stft(x, fs, window="hann", nperseg=nper, noverlap=int(round(overlap * nper)),
                        boundary=None, padded=False, detrend=False)
    w = sps.get_window("hann", nper)
    return f, tt, np.abs(z) ** 2, float(w.sum() ** 2 / np.sum(w**2))


def _first_time_reaching(t, speed, level):
    idx = np.nonzero(speed >= level)[0]
    if idx.size == 0:
        return None
    i = int(idx[0])
    if i == 0:
        return float(t[0])
    s0, s1 = speed[i - 1], speed[i]
    return float(t[i - 1] + (level - s0) / (s1 - s0) * (t[i] - t[i - 1]))


def _region_stft(t, sp, x, regions, window_s, overlap, lead_s, bandwidth_hz, fmax_hz=None):
    fs = 1.0 / float(np.median(np.diff(t)))
    t_lo = regions.t_ii_start - lead_s
    sel = (t >= t_lo - window_s / 2) & (t <= regions.t_ii_end + window_s / 2)
    if int(sel.sum()) < int(2 * window_s * fs):
        raise SignalError(message("Region II of the record", f"at least {2 * window_s:g} s of "
                                  "samples", f"{sel.sum() / fs:.2f} s", "record the run-up "
                                  "from standstill through the first critical speed."))
    seg = x[sel] - x[sel].mean()
    f, tt, p, enbw = _stft_power(seg, fs, window_s, overlap)
    tf = tt + t[sel][0]
    spin = np.interp(tf, t, sp)
    fmax = fmax_hz if fmax_hz is not None else min(0.45 * fs, 3.0 * max(regions.criticals_hz))
    away = (f[:, None] > 2.0) & (f[:, None] < fmax) & np.ones((1, tf.size), bool)
    for k in range(1, 9):
        away &= np.abs(f[:, None] - k * spin[None, :]) > bandwidth_hz + 1.0
    for c in regions.criticals_hz:
        away &= np.abs(f[:, None] - c) > bandwidth_hz + 1.0
    cols = away.any(axis=0)
    floor = np.full(tf.size, np.nan)
    pf = np.where(away, p, np.nan)
    floor[cols] = np.nanmedian(pf[:, cols], axis=0) / math.log(2.0)  # chi2(2): mean = med/ln2
    return f, tf, spin, p, floor, away, cols, fmax, enbw, fs, t_lo, seg


def line_ratio_features(time_s, speed_hz, x, regions, *, window_s: float = 0.5,
                        overlap: float = 0.9, bandwidth_hz: float = 2.0, lead_s: float = 1.0,
                        window_after_s: tuple[float, float] = (0.25, 0.75)) -> dict:
    """Crossing line ratios ``R_ki``, their noise deviations ``sigma_ki`` and the 1X visibility.

    Parameters
    ----------
    time_s, speed_hz, x : array_like of shape (n,)
        Times (s, uniform), spin speed (Hz), displacement (m; filtered, any noise).
    regions : RunupRegions
        From :func:`rotorlab.diagnosis.crack.runup_regions`.
    window_s, overlap : float
        STFT segment (s) and overlap fraction (-).
    bandwidth_hz : float
        Half-width of the line bands (Hz).
    lead_s : float
        How long before region II the crossing windows may start (s).
    window_after_s : (float, float)
        Frames from this long before to this long after each crossing instant (s).

    Returns
    -------
    dict
        ``R_<name>`` (-), ``sigma_<name>`` (-) for each name of :data:`LINE_FEATURES`
        (NaN where the crossing is outside the analysed span), ``one_x_over_floor_db`` (dB):
        the 1X line's power over the noise expected in its band, region II.

    Examples
    --------
    A 1X tone plus noise: the ratios are zero within their own noise deviation; a 2X tone at
    -20 dB (power ratio 0.01) is read back:

    >>> from rotorlab.diagnosis.crack import runup_regions
    >>> fs = 1000.0
    >>> t = np.arange(0, 12, 1 / fs)
    >>> sp = 4.0 * t
    >>> ph = 2 * np.pi * np.cumsum(sp) / fs
    >>> reg = runup_regions(t, sp, [30.0, 46.0])
    >>> n = np.random.default_rng(0).normal(0, 0.01, t.size)
    >>> f = line_ratio_features(t, sp, np.sin(ph) + n, reg)
    >>> bool(abs(f["R_x2c1"]) < 4 * f["sigma_x2c1"])
    True
    >>> f = line_ratio_features(t, sp, np.sin(ph) + 0.1 * np.sin(2 * ph) + n, reg)
    >>> round(f["R_x2c1"], 3)
    0.01
    """
    t = np.asarray(time_s, float)
    sp = np.maximum.accumulate(np.asarray(speed_hz, float))
    xx = np.asarray(x, float)
    (f, tf, spin, p, floor, away, cols, fmax, _, _, t_lo, _) = _region_stft(
        t, sp, xx, regions, window_s, overlap, lead_s, bandwidth_hz)
    df = float(f[1] - f[0])
    step = 2 * bandwidth_hz + df
    # the null bands keep clear of every order line by the Hann main lobe (2 / window) and
    # the line's own sweep over one window (k x spin rate x window / 2)
    rate = np.abs(np.gradient(spin, tf)) if tf.size > 1 else np.zeros_like(spin)
    far = away.copy()
    for kk in range(1, 9):
        marg = bandwidth_hz + 2.0 / window_s + 0.5 * kk * rate * window_s
        far &= np.abs(f[:, None] - kk * spin[None, :]) > marg[None, :]
    out: dict = {}
    iir = (tf >= regions.t_ii_start) & (tf <= regions.t_ii_end) & cols
    band1 = np.abs(f[:, None] - spin[None, :]) <= bandwidth_hz
    p1_frames = np.where(band1, p, 0.0).sum(axis=0)
    n1_frames = band1.sum(axis=0) * np.nan_to_num(floor)
    out["one_x_over_floor_db"] = (10 * math.log10(max(p1_frames[iir].mean(), 1e-300)
                                                  / max(n1_frames[iir].mean(), 1e-300))
                                  if iir.any() else float("nan"))
    for k in (2, 3):
        for i in range(2):
            name = f"x{k}c{i + 1}"
            out[f"R_{name}"] = out[f"sigma_{name}"] = float("nan")
            if i >= len(regions.criticals_hz):
                continue
            tc = regions.crossings_s.get(f"k{k}_c{i + 1}")
            if tc is None:
                tc = _first_time_reaching(t, sp, regions.criticals_hz[i] / k)
            if tc is None:
                continue
            fr = (tf >= max(tc - window_after_s[0], t_lo)) & (
                tf <= min(tc + window_after_s[1], regions.t_ii_end))
            fr &= cols & (k * spin < fmax - bandwidth_hz)
            if int(fr.sum()) < 2:
                continue
            pp, fl, sfr = p[:, fr], floor[fr], spin[fr]
            p1 = float(np.mean(np.where(band1[:, fr], pp, 0.0).sum(axis=0)
                               - band1[:, fr].sum(axis=0) * fl))
            if p1 <= 0:
                continue

            def excess(offset, check_away, pp=pp, fl=fl, sfr=sfr, fr=fr, k=k):
                band = np.abs(f[:, None] - (k * sfr[None, :] + offset)) <= bandwidth_hz
                if check_away and (not np.all(far[:, fr][band]) or not band.any(axis=0).all()):
                    return None
                return float(np.mean(np.where(band, pp, 0.0).sum(axis=0) - band.sum(axis=0) * fl))

            s_line = excess(0.0, False)
            nulls = [v for j in range(1, 25) for sgn in (-1, 1)
                     if (v := excess(sgn * j * step, True)) is not None]
            if len(nulls) >= 4:
                sig = float(np.sqrt(np.mean(np.square(nulls))))
            else:  # too few free bands: the chi-square spread of the band mean (conservative)
                nb = max(1, int(round(2 * bandwidth_hz / df)) + 1)
                sig = float(nb * np.mean(fl) / math.sqrt(max(1, fr.sum() / 5)))
            out[f"R_{name}"] = s_line / p1
            out[f"sigma_{name}"] = sig / p1
    return out


def record_snr_db(time_s, speed_hz, x, regions, *, lowpass_hz: float | None = None,
                  window_s: float = 0.5, overlap: float = 0.9, bandwidth_hz: float = 2.0) -> float:
    """Region-II SNR of a record (dB): signal power over region II against white-noise power.

    The noise power per STFT bin is the median of the bins away from every order line and
    critical (over ln 2); for white noise of variance ``s2`` a Hann-windowed bin holds
    ``s2 * sum(w^2) / sum(w)^2``, so ``s2`` follows. The signal power is the record's
    variance over region II minus the noise variance that passed the low-pass
    (``lowpass_hz``, if the record was filtered). Returns ``inf`` for a noise-free record.

    Examples
    --------
    >>> from rotorlab.diagnosis.crack import runup_regions
    >>> fs = 1000.0
    >>> t = np.arange(0, 12, 1 / fs)
    >>> sp = 4.0 * t
    >>> reg = runup_regions(t, sp, [30.0, 46.0])
    >>> s = np.sin(2 * np.pi * np.cumsum(sp) / fs)
    >>> x = s + np.random.default_rng(1).normal(0, np.sqrt(0.5 / 1000), t.size)  # 30 dB
    >>> round(record_snr_db(t, sp, x, reg))
    30
    """
    t = np.asarray(time_s, float)
    sp = np.maximum.accumulate(np.asarray(speed_hz, float))
    xx = np.asarray(x, float)
    (f, tf, _, _, floor, _, cols, _, enbw, fs, _, _) = _region_stft(
        t, sp, xx, regions, window_s, overlap, 0.0, bandwidth_hz,
        fmax_hz=min(0.45 * fs_of(t), 0.9 * lowpass_hz if lowpass_hz else 0.45 * fs_of(t)))
    ii = (tf >= regions.t_ii_start) & (tf <= regions.t_ii_end) & cols
    if not ii.any():
        return float("nan")
    s2 = float(np.mean(floor[ii])) * enbw
    sel = (t >= regions.t_ii_start) & (t <= regions.t_ii_end)
    passed = 1.0 if lowpass_hz is None else min(1.0, lowpass_hz / (fs / 2))
    sig = float(np.var(xx[sel])) - s2 * passed
    if s2 <= 0:
        return float("inf")
    return 10 * math.log10(max(sig, 1e-300) / s2)


def fs_of(t) -> float:
    """Sample rate of uniform times ``t`` (Hz)."""
    return 1.0 / float(np.median(np.diff(np.asarray(t, float))))


def wilson_interval(k: int, n: int, level: float = 0.95) -> tuple[float, float]:
    """Wilson score interval of a rate observed as ``k`` of ``n`` (-).

    >>> [round(v, 4) for v in wilson_interval(0, 100)]
    [0.0, 0.037]
    """
    from scipy.stats import norm

    if n <= 0:
        return (0.0, 1.0)
    z = float(norm.ppf(0.5 + level / 2))
    ph = k / n
    den = 1 + z * z / n
    c = (ph + z * z / (2 * n)) / den
    h = z * math.sqrt(ph * (1 - ph) / n + z * z / (4 * n * n)) / den
    return (max(0.0, c - h), min(1.0, c + h))


def clopper_pearson(k: int, n: int, level: float = 0.95) -> tuple[float, float]:
    """Exact (Clopper-Pearson) interval of a rate observed as ``k`` of ``n`` (-).

    >>> [round(v, 4) for v in clopper_pearson(0, 100)]
    [0.0, 0.0362]
    """
    from scipy.stats import beta

    if n <= 0:
        return (0.0, 1.0)
    a = (1 - level) / 2
    lo = 0.0 if k == 0 else float(beta.ppf(a, k, n - k + 1))
    hi = 1.0 if k == n else float(beta.ppf(1 - a, k + 1, n - k))
    return (lo, hi)


class LineRatioDetector:
    """Noise-aware one-class crack detector on the crossing line ratios (see module notes).

    Parameters
    ----------
    false_alarm_rate : float
        Target false-alarm rate of the conformal threshold (-), in (0, 0.5).
    min_scale : float
        Floor of the healthy spread ``s`` of every ratio (-).

    Attributes
    ----------
    center_, scale_ : ndarray of shape (4,)
        Healthy median and robust spread of ``R`` per feature (-).
    threshold_ : float
        Threshold on the score (largest z) (-).
    n_healthy_ : int
        Noise-free healthy rotors behind ``center_`` / ``scale_``.
    n_calibration_ : int
        Noisy healthy records behind ``threshold_``.
    domain : dict
        The calibration's domain (criticals range, SNR range, speed rate, ...) and the
        measured false-alarm rate with its interval, stored with the detector.

    Examples
    --------
    >>> rng = np.random.default_rng(0)
    >>> R = rng.normal(0.0, 1e-3, (50, 4))
    >>> det = LineRatioDetector().fit_population(R)
    >>> det = det.fit_threshold(rng.normal(0, 1e-3, (200, 4)), np.full((200, 4), 1e-3))
    >>> bool(det.score(np.array([[0.02, 0, 0, 0]]), np.full((1, 4), 1e-3))[0] > det.threshold_)
    True
    """

    kind = "LineRatioDetector"

    def __init__(self, false_alarm_rate: float = 0.05, min_scale: float = 1e-5):
        self.false_alarm_rate = false_alarm_rate
        self.min_scale = min_scale
        self.feature_names_ = LINE_FEATURES
        self.domain: dict = {}

    @staticmethod
    def rows(feats: list[dict]) -> tuple[np.ndarray, np.ndarray]:
        """``(R, sigma)`` arrays of shape (n, 4) from :func:`line_ratio_features` dicts."""
        R = np.array([[d[f"R_{n}"] for n in LINE_FEATURES] for d in feats], float)
        S = np.array([[d[f"sigma_{n}"] for n in LINE_FEATURES] for d in feats], float)
        return R.reshape(-1, 4), S.reshape(-1, 4)

    def fit_population(self, R_clean):
        """Healthy centre and spread from noise-free healthy ratios (n, 4)."""
        R = np.asarray(R_clean, float)
        if R.ndim != 2 or R.shape[1] != 4 or R.shape[0] < 5:
            raise ParameterError(message("LineRatioDetector.fit_population 'R_clean'",
                                         "shape (n >= 5, 4)", R.shape,
                                         "simulate more healthy run-ups."))
        self.center_ = np.nanmedian(R, axis=0)
        mad = np.nanmedian(np.abs(R - self.center_), axis=0) * 1.4826
        self.scale_ = np.maximum(np.nan_to_num(mad), self.min_scale)
        self.n_healthy_ = int(R.shape[0])
        return self

    def z_scores(self, R, sigma) -> np.ndarray:
        """Per-feature deviation from the healthy population (n, 4) (-); NaN feature -> -inf."""
        self._check(population=True)
        R, S = np.atleast_2d(np.asarray(R, float)), np.atleast_2d(np.asarray(sigma, float))
        z = (R - self.center_) / np.sqrt(self.scale_**2 + np.nan_to_num(S) ** 2)
        return np.where(np.isfinite(z), z, -np.inf)

    def score(self, R, sigma) -> np.ndarray:
        """Largest z per row (-)."""
        return np.max(self.z_scores(R, sigma), axis=1)

    def fit_threshold(self, R, sigma):
        """Conformal threshold from noisy healthy calibration records (n, 4) each."""
        if not 0 < self.false_alarm_rate < 0.5:
            raise ParameterError(message("LineRatioDetector 'false_alarm_rate'", "in (0, 0.5)",
                                         self.false_alarm_rate, "use 0.05."))
        s = np.sort(self.score(R, sigma))
        k = math.ceil((s.size + 1) * (1.0 - self.false_alarm_rate) - 1e-9)
        self.threshold_ = float(s[min(k, s.size) - 1])
        self.n_calibration_ = int(s.size)
        return self

    def predict(self, R, sigma) -> np.ndarray:
        """1 where the score exceeds the threshold, else 0."""
        self._check()
        return (self.score(R, sigma) > self.threshold_).astype(int)

    def _check(self, population: bool = False):
        need = "center_" if population else "threshold_"
        if not hasattr(self, need):
            raise ParameterError("This LineRatioDetector is not calibrated yet. Fix: call "
                                 "fit_population and fit_threshold, or load a detector file.")

    def to_dict(self) -> dict:
        """JSON-safe description."""
        self._check()
        return {"kind": self.kind, "false_alarm_rate": self.false_alarm_rate,
                "min_scale": self.min_scale, "features": list(LINE_FEATURES),
                "center": self.center_.tolist(), "scale": self.scale_.tolist(),
                "threshold": self.threshold_, "n_healthy": self.n_healthy_,
                "n_calibration": self.n_calibration_, "domain": self.domain}

    def save(self, path, **extra) -> Path:
        """Write the detector (and ``extra`` metadata) as JSON."""
        from rotorlab.core.result import write_versioned_json

        return write_versioned_json(path, {**self.to_dict(), **extra})

    @classmethod
    def from_dict(cls, d: dict) -> LineRatioDetector:
        """Inverse of :meth:`to_dict`."""
        det = cls(d["false_alarm_rate"], d["min_scale"])
        det.center_ = np.asarray(d["center"], float)
        det.scale_ = np.asarray(d["scale"], float)
        det.threshold_ = float(d["threshold"])
        det.n_healthy_ = int(d["n_healthy"])
        det.n_calibration_ = int(d["n_calibration"])
        det.domain = dict(d.get("domain", {}))
        return det

    @classmethod
    def load(cls, path) -> tuple[LineRatioDetector, dict]:
        """Read a detector JSON; returns ``(detector, metadata)``."""
        try:
            d = json.loads(Path(path).read_text())
            if d.get("kind") != cls.kind:
                raise ValueError(f"kind {d.get('kind')!r}, not {cls.kind!r}")
            det = cls.from_dict(d)
        except (OSError, ValueError, KeyError, TypeError) as exc:
            raise ParameterError(message("The detector file", "a LineRatioDetector JSON",
                                         str(path), f"regenerate it with rotorlab reproduce "
                                         f"--only diagnosis ({type(exc).__name__}: {exc}).")
                                 ) from exc
        from rotorlab.core.result import check_saved_version

        check_saved_version(d.get("rotorlab_version"), f"The detector file '{path}'")
        meta = {k: v for k, v in d.items() if k not in det.to_dict() and k != "rotorlab_version"}
        return det, meta
