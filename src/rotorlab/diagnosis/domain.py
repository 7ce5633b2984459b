"""Domain checks before a crack verdict: is this record like the ones the detector was calibrated on?

A detector calibrated on simulated run-ups of one machine can only judge records of that kind.
Each check returns ``None`` (inside the domain) or a :class:`DomainIssue` with the reason and
what would make the record judgeable; :func:`rotorlab.diagnosis.diagnose.diagnose_recording`
then answers "cannot judge" instead of a verdict. The checks, in order:

* :func:`check_speed_direction` - a run-up (the speed rises); a coast-down is not calibrated;
* :func:`check_speed_unit` - the vibration's main line sits at 1X of the speed channel; a main
  line at 1/60, 60, 1/(2 pi) or 2 pi times the speed means the speed unit is wrong;
* :func:`check_criticals` - the criticals (given or estimated) inside the calibration's range;
* :func:`check_speed_coverage` - the record starts below region II and passes through it, at
  a speed rate within 25 % of the calibration's;
* :func:`check_record_quality` - the 1X line stands above the noise floor, and the region-II
  SNR is inside the calibrated range.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["DomainIssue", "check_speed_direction", "check_speed_unit", "check_criticals",
           "check_speed_coverage", "check_record_quality", "dominant_order"]


@dataclass(frozen=True)
class DomainIssue:
    """Why a record cannot be judged, and what would make it judgeable."""

    check: str
    reason: str
    fix: str

    def text(self) -> str:
        """One sentence: reason, then what to do."""
        return f"{self.reason} To judge it: {self.fix}"


def check_speed_direction(time_s, speed_hz) -> DomainIssue | None:
    """A run-up: the speed rises over most of the record (median of its trend > 0)."""
    sp = np.asarray(speed_hz, float)
    n = sp.size
    k = max(1, n // 20)
    a, b = float(np.median(sp[:k])), float(np.median(sp[-k:]))
    if b > a and np.mean(np.diff(sp[::k]) >= 0) >= 0.6:
        return None
    if b < a:
        return DomainIssue("speed_direction", f"The record is a coast-down (speed falls from "
                           f"{a:.1f} to {b:.1f} Hz); the detector is calibrated on run-ups "
                           "(the crack's 2X/3X kicks depend on the sweep direction).",
                           "record a run-up from standstill through the first critical speed, "
                           "or calibrate a detector on coast-downs of this machine.")
    return DomainIssue("speed_direction", f"The speed does not rise steadily ({a:.1f} Hz at "
                       f"the start, {b:.1f} Hz at the end).", "record a run-up at a constant "
                       "acceleration from standstill through the first critical speed.")


def dominant_order(time_s, speed_hz, x, window_s: float = 0.5) -> tuple[float, int]:
    """Median of (frequency of the strongest line / speed channel) over clear frames, and count.

    Frames count where the speed is above 1 Hz and the strongest bin stands 10 x above the
    frame's median power.
    """
    import scipy.signal as sps

    t = np.asarray(time_s, float)
    fs = 1.0 / float(np.median(np.diff(t)))
    nper = max(16, int(round(window_s * fs)))
    xx = np.asarray(x, float)
    if xx.size < 2 * nper:
        return float("nan"), 0
    f, tt, z = sps.stft(xx - xx.mean(), fs, nperseg=nper, noverlap=nper // 2, boundary=None,
                        padded=False, detrend="constant")
    p = np.abs(z) ** 2
    spin = np.interp(tt + t[0], t, np.asarray(speed_hz, float))
    ok = f > 1.0
    ratios = []
    for j in range(tt.size):
        if spin[j] <= 1e-9:
            continue
        col = p[ok, j]
        i = int(np.argmax(col))
        if col[i] > 10 * float(np.median(col)):
            ratios.append(f[ok][i] / spin[j])
    if not ratios:
        return float("nan"), 0
    return float(np.median(ratios)), len(ratios)


_UNIT_HINTS = ((1 / 60, "the speed looks like rpm read as Hz", "give --speed-unit rpm"),
               (60.0, "the speed looks like Hz read as rpm", "give --speed-unit Hz"),
               (1 / (2 * math.pi), "the speed looks like rad/s read as Hz",
                "give --speed-unit rad/s"),
               (2 * math.pi, "the speed looks like Hz read as rad/s", "give --speed-unit Hz"))


def check_speed_unit(time_s, speed_hz, x, unit: str = "Hz") -> DomainIssue | None:
    """The vibration's strongest line sits at 1X (or 2X, 3X) of the speed, not 60x off.

    A ratio within 20 % of 1/60, 60, 1/(2 pi) or 2 pi over at least 5 clear frames means a
    speed unit mix-up; any other ratio (e.g. a record dominated by a resonance) passes.
    """
    r, n = dominant_order(time_s, speed_hz, x)
    if n < 5 or not math.isfinite(r):
        return None
    if any(abs(r - k) <= 0.2 * k for k in (1, 2, 3)):
        return None
    for k, what, fix in _UNIT_HINTS:
        if abs(r - k) <= 0.2 * k:
            return DomainIssue("speed_unit", f"The vibration's main line is at {r:.3g} times "
                               f"the speed channel (read as {unit}): {what}.",
                               f"{fix}, or check the pulses per revolution (--ppr).")
    return None


def check_criticals(criticals_hz, source: str, domain: dict, tol: float = 0.05
                    ) -> DomainIssue | None:
    """Criticals within the calibration's range (+- ``tol``), else a different machine."""
    lo, hi = domain.get("criticals_hz_min"), domain.get("criticals_hz_max")
    if not lo or not hi:
        return None
    c = list(np.sort(np.asarray(criticals_hz, float)))
    bad = [(i, v) for i, v in enumerate(c[:len(lo)])
           if not lo[i] * (1 - tol) <= v <= hi[i] * (1 + tol)]
    if not bad:
        return None
    rng = "; ".join(f"critical {i + 1}: {lo[i]:.1f}-{hi[i]:.1f} Hz" for i in range(len(lo)))
    got = ", ".join(f"{v:.1f}" for v in c)
    return DomainIssue("criticals", f"The record's criticals ({got} Hz, {source}) are outside "
                       f"the calibration's ({rng}, +-{100 * tol:g} %): another machine, or "
                       "another bearing state.", "calibrate a detector on healthy run-ups of "
                       "this machine (see the diagnosis report), or give the right criticals "
                       "with --criticals if the estimate is wrong.")


def check_speed_coverage(time_s, speed_hz, regions, domain: dict, lead_s: float = 1.0
                         ) -> DomainIssue | None:
    """Record from below region II through its end, at the calibration's speed rate (+-25 %)."""
    t = np.asarray(time_s, float)
    sp = np.asarray(speed_hz, float)
    start_speed = float(np.interp(regions.t_ii_start - lead_s, t, sp))
    if t[0] > regions.t_ii_start - lead_s + 1e-9 or sp[0] > 0.5 * start_speed + 1.0:
        return DomainIssue("speed_range", f"The record starts at {sp[0]:.1f} Hz, inside or too "
                           "close to region II (the crack's 2X/3X kicks start there).",
                           "record the run-up from standstill (or at least "
                           f"{lead_s:g} s before the speed reaches {start_speed:.1f} Hz).")
    sel = (t >= regions.t_ii_start) & (t <= regions.t_ii_end)
    rate = float(np.polyfit(t[sel], sp[sel], 1)[0]) if sel.sum() > 10 else float("nan")
    ref = domain.get("speed_rate_hz_per_s")
    if ref and not (0.75 * ref <= rate <= 1.25 * ref):
        return DomainIssue("speed_rate", f"The speed rises at {rate:.2f} Hz/s through region II; "
                           f"the detector is calibrated at {ref:g} Hz/s (the kicks depend on "
                           "the sweep rate).", f"record the run-up at {ref:g} Hz/s (+-25 %), "
                           "or calibrate a detector at this rate.")
    return None


def check_record_quality(snr_ii_db: float, one_x_db: float, domain: dict,
                         min_one_x_db: float = 10.0) -> DomainIssue | None:
    """1X line visible above the floor; region-II SNR inside the calibrated range (+-2 dB)."""
    if not math.isfinite(one_x_db) or one_x_db < min_one_x_db:
        return DomainIssue("one_x_line", f"The 1X line stands only {one_x_db:.1f} dB above the "
                           "noise floor in region II: the record is mostly noise, or the speed "
                           "channel does not belong to this vibration.",
                           "check the sensor, the channel and the speed channel (units, pulses "
                           "per revolution).")
    lo, hi = domain.get("snr_ii_db_range", (-math.inf, math.inf))
    hi = math.inf if domain.get("noise_free_tested") else hi
    off = float(domain.get("snr_offset_db", 0.0))
    if snr_ii_db < lo - 2.0:
        return DomainIssue("snr", f"The record's region-II SNR is {snr_ii_db:.1f} dB (about "
                           f"{snr_ii_db + off:.0f} dB over the whole run-up); the detector is "
                           f"calibrated from {lo:.0f} dB (whole run-up about {lo + off:.0f} dB).",
                           "use a quieter sensor or average several run-ups.")
    if snr_ii_db > hi + 2.0:
        return DomainIssue("snr", f"The record's region-II SNR is {snr_ii_db:.1f} dB, above the "
                           f"calibrated range (up to {hi:.0f} dB).", "calibrate the detector "
                           "up to this SNR.")
    return None
