"""Crack verdict for one recorded run-up: criticals, regions, features, detector decision.

Works on measured records (:class:`~rotorlab.diagnosis.signal_io.Recording`): nothing here
depends on simulation metadata. The critical speeds are given or estimated from the record's
1X resonance peaks (:func:`~rotorlab.diagnosis.crack.estimate_criticals`).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from rotorlab.core.errors import SignalError, message
from rotorlab.core.result import jsonable
from rotorlab.diagnosis.crack import (
    CrackDetector,
    RunupRegions,
    default_detector_path,
    estimate_criticals,
    prepare_signal,
    region_features,
    runup_regions,
)

__all__ = ["Diagnosis", "diagnose_recording"]


@dataclass
class Diagnosis:
    """The verdict and its evidence.

    Attributes
    ----------
    cracked : bool
        Detector decision.
    score, threshold : float
        Detector score and threshold (-).
    features : dict
        Feature values (dB).
    z_scores : dict
        Feature deviations from the healthy calibration in robust standard deviations (-).
    criticals_hz : list of float
        Critical frequencies used (Hz); ``criticals_source`` is ``"given"`` or ``"estimated"``.
    regions : RunupRegions
    channel : str
    """

    cracked: bool
    score: float
    threshold: float
    features: dict
    z_scores: dict
    criticals_hz: list
    criticals_source: str
    regions: RunupRegions
    channel: str
    signal: np.ndarray = field(repr=False, default=None)
    time_s: np.ndarray = field(repr=False, default=None)
    speed_hz: np.ndarray = field(repr=False, default=None)

    @property
    def verdict(self) -> str:
        """``"CRACK DETECTED"`` or ``"no crack detected"``."""
        return "CRACK DETECTED" if self.cracked else "no crack detected"

    def summary(self) -> dict:
        """JSON-safe verdict and evidence."""
        r = self.regions
        return jsonable({"verdict": self.verdict, "cracked": self.cracked, "score": self.score,
                         "threshold": self.threshold, "features_db": self.features,
                         "z_scores": self.z_scores, "criticals_hz": self.criticals_hz,
                         "criticals_source": self.criticals_source, "channel": self.channel,
                         "region_II_s": [r.t_ii_start, r.t_ii_end]})

    def plot(self, ax=None):
        """Spectrogram of the whole record with region II and the criticals marked."""
        import matplotlib.pyplot as plt

        from rotorlab.signal.stft import spectrogram

        if ax is None:
            _, ax = plt.subplots(figsize=(8, 4))
        fs = 1.0 / float(np.median(np.diff(self.time_s)))
        s = spectrogram(self.signal, fs, window_s=0.5, overlap=0.9, spin_hz=self.speed_hz,
                        fmax_hz=min(fs / 2, 3.5 * max(self.criticals_hz)), label=self.channel)
        s.plot(ax=ax, orders=(1, 2, 3), frequencies=self.criticals_hz)
        for tt in (self.regions.t_ii_start, self.regions.t_ii_end):
            ax.axvline(tt - self.time_s[0], color="w", lw=1.0)
        ax.set_title(f"{self.channel}: {self.verdict} (score {self.score:.2f}, threshold "
                     f"{self.threshold:.2f}); region II between the white lines", fontsize=8)
        return ax


def diagnose_recording(rec, detector: CrackDetector | None = None, meta: dict | None = None, *,
                       channel: str | None = None, criticals_hz=None,
                       lowpass_hz: float | None = None) -> Diagnosis:
    """Diagnose one recorded run-up.

    Parameters
    ----------
    rec : Recording
        The record (time, speed, displacement channels).
    detector : CrackDetector, optional
        Calibrated detector (default: the bundled one, with its metadata).
    meta : dict, optional
        Detector metadata (``channel``, ``lowpass_hz``, ``criticals_hz``), used as defaults.
    channel : str, optional
        Displacement channel to analyse (default the detector's, else the first one).
    criticals_hz : sequence of float, optional
        Critical speeds (Hz); default: estimated from the record's 1X resonance peaks.
    lowpass_hz : float, optional
        Low-pass cut-off (Hz); default the detector's (150 Hz), capped below Nyquist.

    Returns
    -------
    Diagnosis

    Raises
    ------
    SignalError
        Speed never reaching the first critical / region II, sample rate too low, record too
        short, unknown channel.
    """
    if detector is None:
        detector, meta2 = CrackDetector.load(default_detector_path())
        meta = {**meta2, **(meta or {})}
    meta = meta or {}
    chan = channel or (meta.get("channel") if meta.get("channel") in rec.channels else None) \
        or next(iter(rec.channels))
    x = rec.channel(chan)
    t, sp = rec.time_s, rec.speed_hz
    if criticals_hz is not None:
        crit = np.sort(np.asarray(criticals_hz, float))[:2]
        source = "given"
    else:
        crit = estimate_criticals(t, sp, x)
        source = "estimated"
    if float(np.max(sp)) < float(crit[0]):
        raise SignalError(message("The speed channel", f"to reach the first critical "
                                  f"{crit[0]:.1f} Hz", f"a maximum of {np.max(sp):.2f} Hz",
                                  "record a run-up through the first critical speed."))
    rec.check_rate(3.0 * float(crit[-1]))
    fs = rec.sample_rate_hz
    lp = lowpass_hz if lowpass_hz is not None else meta.get("lowpass_hz", 150.0)
    if lp is not None and lp >= 0.45 * fs:
        lp = None
    y = prepare_signal(x, fs, snr_db=None, lowpass_hz=lp)
    regions = runup_regions(t, sp, crit)
    feats = region_features(t, sp, y, regions)
    from rotorlab.diagnosis.crack import FEATURES

    row = np.array([[feats[n] for n in FEATURES]])
    score = float(detector.score(row)[0])
    z = {n: float((feats[n] - c) / s) for n, c, s in
         zip(detector.feature_names_, detector.center_, detector.scale_, strict=True)}
    return Diagnosis(bool(score > detector.threshold_), score, float(detector.threshold_), feats,
                     z, [float(c) for c in crit], source, regions, chan, y, t, sp)
