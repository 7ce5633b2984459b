"""Crack verdict for one recorded run-up: domain checks, criticals, regions, features, decision.

Works on measured records (:class:`~rotorlab.diagnosis.signal_io.Recording`): nothing here
depends on simulation metadata. The order:

1. domain checks (:mod:`rotorlab.diagnosis.domain`): speed direction and unit, criticals
   (given or estimated from the record's 1X resonance peaks) against the calibration's,
   speed coverage and rate, 1X visibility and region-II SNR. Any failure gives the verdict
   ``"cannot judge"`` with the reason and what would make the record judgeable;
2. the crossing line ratios (:func:`~rotorlab.diagnosis.line_ratio.line_ratio_features`) and
   the noise-aware detector (:class:`~rotorlab.diagnosis.line_ratio.LineRatioDetector`);
3. the explanation: every feature used with its value, healthy median, noise deviation and
   z, the one that drove the score, the margin to the threshold, and the false-alarm rate
   the threshold stands for (measured on fresh healthy records, with its 95 % interval).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from rotorlab.core.errors import SignalError
from rotorlab.core.result import jsonable
from rotorlab.diagnosis import domain as dom
from rotorlab.diagnosis.crack import (
    RunupRegions,
    default_detector_path,
    estimate_criticals,
    prepare_signal,
    runup_regions,
)
from rotorlab.diagnosis.line_ratio import (
    LINE_FEATURES,
    LineRatioDetector,
    line_ratio_features,
    record_snr_db,
)

__all__ = ["Diagnosis", "diagnose_recording", "CANNOT_JUDGE"]

CANNOT_JUDGE = "cannot judge"
#: A score this close to the threshold (in z units) is called borderline.
BORDERLINE_Z = 0.5

_DESCRIPTION = {"x2c1": "2X line crossing critical 1", "x2c2": "2X line crossing critical 2",
                "x3c1": "3X line crossing critical 1", "x3c2": "3X line crossing critical 2"}


@dataclass
class Diagnosis:
    """The verdict and its evidence.

    Attributes
    ----------
    verdict : str
        ``"CRACK DETECTED"``, ``"no crack detected"`` or ``"cannot judge"``.
    issues : list of DomainIssue
        Why the record cannot be judged (empty when judged).
    score, threshold : float
        Detector score (largest z) and threshold (-); NaN when not judged.
    features : dict
        Per feature used: ``ratio_db`` (kX power over 1X near the crossing, dB; NaN if the
        excess is <= 0), ``healthy_db``, ``noise_sigma_db``, ``z`` (-), ``description``.
    driver : str or None
        Feature with the largest z.
    false_alarm : dict
        The measured false-alarm rate the threshold stands for (nearest SNR level).
    criticals_hz, criticals_source, regions, snr_ii_db, channel
        Evidence of the domain checks.
    """

    verdict: str
    issues: list
    score: float = float("nan")
    threshold: float = float("nan")
    features: dict = field(default_factory=dict)
    driver: str | None = None
    false_alarm: dict = field(default_factory=dict)
    criticals_hz: list = field(default_factory=list)
    criticals_source: str = ""
    regions: RunupRegions | None = None
    snr_ii_db: float = float("nan")
    one_x_over_floor_db: float = float("nan")
    channel: str = ""
    signal: np.ndarray = field(repr=False, default=None)
    time_s: np.ndarray = field(repr=False, default=None)
    speed_hz: np.ndarray = field(repr=False, default=None)

    @property
    def judged(self) -> bool:
        """True when a verdict was given."""
        return self.verdict != CANNOT_JUDGE

    @property
    def cracked(self) -> bool | None:
        """Detector decision (None when not judged)."""
        return None if not self.judged else self.verdict == "CRACK DETECTED"

    @property
    def margin(self) -> float:
        """Score minus threshold (z units, > 0 means cracked)."""
        return self.score - self.threshold

    @property
    def borderline(self) -> bool:
        """The score within :data:`BORDERLINE_Z` of the threshold."""
        return self.judged and abs(self.margin) < BORDERLINE_Z

    def explanation(self) -> list[str]:
        """Lines explaining the verdict (reasons when not judged)."""
        if not self.judged:
            return [f"reason ({i.check}): {i.reason}" for i in self.issues] + \
                   [f"to judge it: {i.fix}" for i in self.issues]
        fa = self.false_alarm
        lines = [f"score {self.score:.2f} against threshold {self.threshold:.2f}: margin "
                 f"{self.margin:+.2f} (z units)" + (" - BORDERLINE, repeat the run-up"
                                                    if self.borderline else "")]
        if fa:
            lo, hi = fa["ci95"]
            lines.append(f"the threshold stands for a false-alarm rate of {100 * fa['rate']:.1f} % "
                         f"({fa['k']}/{fa['n']} fresh healthy rotors at {fa['level']}; 95 % CI "
                         f"{100 * lo:.1f}-{100 * hi:.1f} %)")
        lines.append(f"drove it: {self.driver} ({_DESCRIPTION[self.driver]})")
        return lines

    def summary(self) -> dict:
        """JSON-safe verdict and evidence."""
        r = self.regions
        return jsonable({
            "verdict": self.verdict, "cracked": self.cracked, "judged": self.judged,
            "cannot_judge_reasons": [{"check": i.check, "reason": i.reason, "fix": i.fix}
                                     for i in self.issues],
            "score": self.score, "threshold": self.threshold,
            "margin": self.margin if self.judged else None, "borderline": self.borderline,
            "driver": self.driver, "features": self.features, "false_alarm": self.false_alarm,
            "criticals_hz": self.criticals_hz, "criticals_source": self.criticals_source,
            "channel": self.channel, "snr_region_ii_db": self.snr_ii_db,
            "one_x_over_floor_db": self.one_x_over_floor_db,
            "region_II_s": [r.t_ii_start, r.t_ii_end] if r is not None else None})

    def plot(self, ax=None):
        """Spectrogram of the whole record with region II and the criticals marked."""
        import matplotlib.pyplot as plt

        from rotorlab.signal.stft import spectrogram

        if ax is None:
            _, ax = plt.subplots(figsize=(8, 4))
        fs = 1.0 / float(np.median(np.diff(self.time_s)))
        crit = self.criticals_hz or [fs / 8]
        s = spectrogram(self.signal, fs, window_s=0.5, overlap=0.9, spin_hz=self.speed_hz,
                        fmax_hz=min(fs / 2, 3.5 * max(crit)), label=self.channel)
        s.plot(ax=ax, orders=(1, 2, 3), frequencies=self.criticals_hz)
        if self.regions is not None:
            for tt in (self.regions.t_ii_start, self.regions.t_ii_end):
                ax.axvline(tt - self.time_s[0], color="w", lw=1.0)
        head = (f"{self.verdict} (score {self.score:.2f}, threshold {self.threshold:.2f})"
                if self.judged else f"cannot judge: {self.issues[0].check}")
        ax.set_title(f"{self.channel}: {head}; region II between the white lines", fontsize=8)
        return ax


def _nearest_fa(detector: LineRatioDetector, snr_ii_db: float) -> dict:
    fam = detector.domain.get("false_alarm_measured", {})
    per = fam.get("per_whole_record_snr_db", {})
    if not per:
        return {}
    off = float(detector.domain.get("snr_offset_db", 0.0))
    whole = snr_ii_db + off
    if not math.isfinite(whole) and "noise_free" in fam:
        return {**fam["noise_free"], "level": "no noise"}
    key = min(per, key=lambda k: abs(float(k) - whole))
    return {**per[key], "level": f"a whole-run-up SNR of {key} dB"}


def diagnose_recording(rec, detector: LineRatioDetector | None = None, meta: dict | None = None,
                       *, channel: str | None = None, criticals_hz=None,
                       lowpass_hz: float | None = None, speed_unit: str = "Hz") -> Diagnosis:
    """Diagnose one recorded run-up (see the module notes for the steps).

    Parameters
    ----------
    rec : Recording
        The record (time (s), speed (Hz), displacement channels (m)).
    detector : LineRatioDetector, optional
        Calibrated detector (default: the bundled one, with its metadata).
    meta : dict, optional
        Detector metadata (``channel``, ``lowpass_hz``), used as defaults.
    channel : str, optional
        Displacement channel to analyse (default the detector's, else the first one).
    criticals_hz : sequence of float, optional
        Critical speeds (Hz); default: estimated from the record's 1X resonance peaks.
    lowpass_hz : float, optional
        Low-pass cut-off (Hz); default the detector's (150 Hz), dropped above 0.45 fs.
    speed_unit : str
        The unit the speed was read in (for the messages of the unit check).

    Returns
    -------
    Diagnosis
        With verdict ``"cannot judge"`` when a domain check fails.

    Raises
    ------
    SignalError
        Unknown channel, or a sample rate too low for 3X of the criticals.
    """
    if detector is None:
        detector, meta2 = LineRatioDetector.load(default_detector_path())
        meta = {**meta2, **(meta or {})}
    meta = meta or {}
    chan = channel or (meta.get("channel") if meta.get("channel") in rec.channels else None) \
        or next(iter(rec.channels))
    x = rec.channel(chan)
    t, sp = rec.time_s, rec.speed_hz
    base = dict(channel=chan, signal=x, time_s=t, speed_hz=sp)

    def cannot(issue, **kw):
        return Diagnosis(CANNOT_JUDGE, [issue], **{**base, **kw})

    for issue in (dom.check_speed_direction(t, sp), dom.check_speed_unit(t, sp, x, speed_unit)):
        if issue is not None:
            return cannot(issue)
    if criticals_hz is not None:
        crit = np.sort(np.asarray(criticals_hz, float))[:2]
        source = "given"
    else:
        try:
            crit = estimate_criticals(t, sp, x)
        except SignalError as exc:
            return cannot(dom.DomainIssue("criticals", "No critical speed could be estimated "
                                          f"from the record ({str(exc).split(' Fix:')[0]}).",
                                          "give the critical speeds with --criticals (e.g. "
                                          "from a modal test), or record through them."))
        source = "estimated"
    kw = dict(criticals_hz=[float(c) for c in crit], criticals_source=source)
    issue = dom.check_criticals(crit, source, detector.domain)
    if issue is not None:
        return cannot(issue, **kw)
    rec.check_rate(3.0 * float(crit[-1]))
    fs = rec.sample_rate_hz
    lp = lowpass_hz if lowpass_hz is not None else meta.get("lowpass_hz", 150.0)
    if lp is not None and lp >= 0.45 * fs:
        lp = None
    y = prepare_signal(x, fs, snr_db=None, lowpass_hz=lp)
    kw["signal"] = y
    try:
        regions = runup_regions(t, sp, crit)
    except SignalError as exc:
        return cannot(dom.DomainIssue("speed_range", str(exc).split(" Fix:")[0] + ".",
                                      "record a run-up through the first critical speed."),
                      **kw)
    kw["regions"] = regions
    issue = dom.check_speed_coverage(t, sp, regions, detector.domain)
    if issue is not None:
        return cannot(issue, **kw)
    feats = line_ratio_features(t, sp, y, regions)
    snr = record_snr_db(t, sp, y, regions, lowpass_hz=lp)
    kw.update(snr_ii_db=snr, one_x_over_floor_db=feats["one_x_over_floor_db"])
    issue = dom.check_record_quality(snr, feats["one_x_over_floor_db"], detector.domain)
    if issue is not None:
        return cannot(issue, **kw)
    R, S = LineRatioDetector.rows([feats])
    z = detector.z_scores(R, S)[0]
    score = float(np.max(z))
    driver = LINE_FEATURES[int(np.argmax(z))]

    def db(v):
        return 10 * math.log10(v) if v > 0 else float("nan")

    used = {n: {"ratio_db": db(float(R[0, j])), "healthy_db": db(float(detector.center_[j])),
                "noise_sigma_db": db(float(S[0, j])), "z": float(z[j]) if np.isfinite(z[j])
                else None, "description": _DESCRIPTION[n]}
            for j, n in enumerate(LINE_FEATURES)}
    verdict = "CRACK DETECTED" if score > detector.threshold_ else "no crack detected"
    return Diagnosis(verdict, [], score, float(detector.threshold_), used, driver,
                     _nearest_fa(detector, snr), **{**base, **kw})
