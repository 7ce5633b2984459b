"""Automatic rub-regime classifier from a steady-state orbit at constant spin (thesis 4.4-4.5).

Input: the disk-centre displacements ``x(t), y(t)`` at a constant spin speed ``f_spin`` after
the transient. Features:

* **Two-sided spectrum** of ``z = x + i y`` (mean removed, Hann window, peak frequency and
  amplitude refined by parabolic interpolation of the log amplitude): positive
  frequencies are forward whirl, negative backward whirl. Peaks above ``peak_rel`` of the
  largest one are kept, each with its *order* ``nu = f / f_spin``, and sorted into
  ``+1X`` (synchronous forward), integer harmonics (``|nu| = 2, 3, ...`` and the backward
  ``-1X``), fractional orders ``m/n`` (sub-/super-harmonics of a period-n orbit, counted only
  when the Poincare section has a period that ``n`` divides: any frequency is close to some
  ``m/n``), and *non-commensurate* components (none of these within ``order_tol``).
* **Whirl direction** of each component (sign of its frequency) and of the dominant one.
* **Contact fraction**: share of samples with ``|z - c| > clearance`` (when the clearance
  and the stator centre are given), and the peak radius over the clearance.
* **Poincare section**: ``(x, y)`` sampled once per revolution (linear interpolation at
  ``t_k = t_0 + k / f_spin``); points closer than ``poincare_tol`` x (orbit size) are one
  point; the period is the number of distinct points (``> max_period``: aperiodic).

Decision rules, applied in this order (thresholds are constructor arguments; the defaults
were set on synthetic signals of known content and checked on simulations):

1. ``dry_whip``: the dominant component is non-commensurate and backward, it carries at least
   ``whip_fraction`` (0.8) of the dynamic power, and the peak radius is at least ``whip_radius``
   (5) clearances (when the clearance is known).
2. ``partial_backward_whirl`` / ``partial_forward_whirl``: non-commensurate components carry
   at least ``nonsync_fraction`` (1 %) of the power; the direction is that of the strongest
   non-commensurate component.
3. ``multi_periodic``: fractional orders ``m/n`` carry at least ``subharmonic_fraction``
   (0.5 %) of the power; they are only counted when the Poincare section has 2 ...
   ``max_period`` points and ``n`` divides that number, so both views must agree (a slowly
   decaying transient spreads the Poincare points without any fractional line).
4. ``multiple_harmonics``: at least ``min_harmonics`` (2) integer harmonics with ``|nu| >= 2``
   each above ``harmonic_rel`` (3 %) of the +1X amplitude.
5. Otherwise the orbit is synchronous: ``forward_annular_rub`` if the rotor touches the
   stator in more than 99 % of the samples and the orbit is synchronous by both views (the
   Poincare section is one point, or +1X carries 99 % of the power while a transient decays),
   ``no_contact`` if never (or if no clearance is given and nothing else is found:
   ``synchronous``), else ``partial_synchronous_rub``.

Integer orders are harmonics only when the Poincare section is periodic: a component near an
integer order ``k != 1`` in an aperiodic section is a free whirl (non-commensurate), so a
backward whip at -74.6 Hz with 37 Hz spin (order -2.02) is a whip, not a harmonic of a forward
annular rub. **Stationarity**: the whirl radius's growth rate and its change between the
record's halves (:func:`envelope_trend`) are features; beyond ``stationary_change`` (10 %) the
result's ``note`` (:func:`stationarity_note`) says the record is a transient and how much
longer to settle (from the growth rate). Line amplitudes are Hann-corrected
(:func:`line_amplitude`), not raw bin maxima.

Labels are the strings of :data:`REGIMES`; the thesis's abbreviations are in
:data:`ABBREVIATIONS`.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from rotorlab.core.errors import ParameterError, SignalError, message
from rotorlab.core.result import Result, jsonable

__all__ = ["classify_regime", "RegimeResult", "RegimeClassifier", "REGIMES", "ABBREVIATIONS",
           "two_sided_spectrum", "poincare_points", "count_distinct", "envelope_trend",
           "line_amplitude", "stationarity_note"]

REGIMES = ("no_contact", "synchronous", "forward_annular_rub", "partial_synchronous_rub",
           "partial_forward_whirl", "partial_backward_whirl", "dry_whip", "multiple_harmonics",
           "multi_periodic")
ABBREVIATIONS = {"no_contact": "NC", "synchronous": "SYN", "forward_annular_rub": "FAR",
                 "partial_synchronous_rub": "PSR", "partial_forward_whirl": "PFW",
                 "partial_backward_whirl": "PBW", "dry_whip": "WHIP",
                 "multiple_harmonics": "MHG", "multi_periodic": "MP"}


def two_sided_spectrum(x, y, fs: float) -> tuple[np.ndarray, np.ndarray]:
    """Amplitude spectrum of ``z = x + i y`` (Hann window, amplitude-corrected).

    Parameters
    ----------
    x, y : array_like of shape (n,)
        Displacements (m).
    fs : float
        Sample rate (Hz).

    Returns
    -------
    freq : ndarray of shape (n,)
        Frequencies (Hz), ascending, negative = backward whirl.
    amp : ndarray of shape (n,)
        Whirl-circle radius of each component (m): ``z = sum a_k e^{i 2 pi f_k t}``.

    Examples
    --------
    >>> t = np.arange(2000) / 1000.0
    >>> f, a = two_sided_spectrum(np.cos(2 * np.pi * 50 * t), -np.sin(2 * np.pi * 50 * t), 1000)
    >>> float(f[np.argmax(a)]), round(float(a.max()), 3)
    (-50.0, 1.0)
    """
    z = np.asarray(x, float) + 1j * np.asarray(y, float)
    z = z - z.mean()
    w = np.hanning(z.size)
    Z = np.fft.fftshift(np.fft.fft(z * w)) / w.sum()
    f = np.fft.fftshift(np.fft.fftfreq(z.size, 1.0 / fs))
    return f, np.abs(Z)


def _peaks(f, a, rel: float, min_sep: float):
    """Local maxima above ``rel * max``, at least ``min_sep`` apart (Hz), with refined freq."""
    thr = rel * a.max()
    cand = np.flatnonzero((a[1:-1] >= a[:-2]) & (a[1:-1] > a[2:]) & (a[1:-1] > thr)) + 1
    cand = cand[np.argsort(-a[cand])]
    out = []
    df = f[1] - f[0]
    for i in cand:
        fi, ai = line_amplitude(f, a, f[i], 0.5 * df)  # Hann-exact offset and amplitude
        if all(abs(fi - fo) >= min_sep for fo, _ in out):
            out.append((float(fi), float(ai)))
    return out


def poincare_points(t, x, y, spin_hz: float) -> np.ndarray:
    """Once-per-revolution samples ``(x, y)``: ndarray of shape (n_rev, 2) (m).

    Parameters
    ----------
    t : array_like of shape (n,)
        Sample times (s).
    x, y : array_like of shape (n,)
        Displacements (m).
    spin_hz : float
        Spin speed (Hz).
    """
    t = np.asarray(t, float)
    tk = t[0] + np.arange(0.0, (t[-1] - t[0]) * spin_hz + 1e-9) / spin_hz
    return np.column_stack([np.interp(tk, t, x), np.interp(tk, t, y)])


def envelope_trend(t, x, y, spin_hz: float) -> tuple[float, float]:
    """Growth rate of the whirl radius (1/s) and its relative change between the two halves.

    Of ``x + i y`` with its mean and its steady +1X circle removed (if less than 1 % of the
    rms is left the orbit is synchronous: ``(0, 0)``): the growth rate is the slope of a
    straight line through ``log`` of the per-revolution rms radius, the change is
    ``rms(second half) / rms(first half) - 1`` (-). A stationary orbit has both near zero; a
    whip still building up grows.

    Examples
    --------
    >>> t = np.arange(0, 2, 1e-3)
    >>> r = 1e-5 * np.exp(0.5 * t)
    >>> g, c = envelope_trend(t, r * np.cos(2 * np.pi * 70 * t), r * np.sin(2 * np.pi * 70 * t), 37)
    >>> round(g, 2), round(c, 2)
    (0.5, 0.65)
    """
    t = np.asarray(t, float)
    z = np.asarray(x, float) + 1j * np.asarray(y, float)
    z = z - z.mean()
    # the steady +1X forced response is removed (least-squares circle at the spin); what is
    # left (free whirl, harmonics, transients) carries the trend
    e = np.exp(2j * np.pi * spin_hz * (t - t[0]))
    z1 = z - np.mean(z * np.conj(e)) * e
    if np.sqrt(np.mean(np.abs(z1) ** 2)) < 0.01 * np.sqrt(np.mean(np.abs(z) ** 2)):
        return 0.0, 0.0
    z = z1
    n = z.size
    h = n // 2
    r1, r2 = float(np.sqrt(np.mean(np.abs(z[:h]) ** 2))), float(np.sqrt(np.mean(np.abs(z[h:]) ** 2)))
    change = r2 / r1 - 1.0 if r1 > 0 else 0.0
    per = max(2, int(round(1.0 / (spin_hz * (t[1] - t[0])))))
    m = n // per
    if m < 4:
        return 0.0, change
    rr = np.sqrt(np.mean(np.abs(z[:m * per].reshape(m, per)) ** 2, axis=1))
    tc = t[:m * per].reshape(m, per).mean(axis=1)
    ok = rr > 0
    growth = float(np.polyfit(tc[ok], np.log(rr[ok]), 1)[0]) if ok.sum() >= 4 else 0.0
    return growth, float(change)


def line_amplitude(f, a, f0: float, search_hz: float) -> tuple[float, float]:
    """Frequency and amplitude of the line nearest ``f0`` in a Hann amplitude spectrum.

    The largest bin within ``search_hz`` of ``f0`` and its larger neighbour give the tone's
    offset ``d`` (bins) exactly for a Hann window (their ratio is ``(1 + d) / (2 - d)``), and
    the amplitude is the bin's divided by the window's response at ``d``, so a tone half a bin
    off reads its amplitude where the raw bin maximum reads 15 % low (the Hann scalloping
    loss, 1.42 dB). Returns ``(nan, 0)`` if no bin.

    Examples
    --------
    >>> t = np.arange(2000) / 1000.0
    >>> f, a = two_sided_spectrum(np.cos(2 * np.pi * 30.25 * t), np.sin(2 * np.pi * 30.25 * t), 1000)
    >>> round(float(a[np.abs(f - 30.25) < 0.75].max()), 2), round(line_amplitude(f, a, 30.25, 0.75)[1], 2)
    (0.85, 1.0)
    """
    f = np.asarray(f, float)
    a = np.asarray(a, float)
    idx = np.flatnonzero(np.abs(f - f0) <= search_hz)
    if idx.size == 0:
        return float("nan"), 0.0
    i = int(idx[np.argmax(a[idx])])
    if i == 0 or i == a.size - 1 or a[i] <= 0:
        return float(f[i]), float(a[i])
    side = 1 if a[i + 1] >= a[i - 1] else -1
    rho = float(a[i + side] / a[i])
    d = min(0.5, max(0.0, (2 * rho - 1) / (1 + rho)))  # Hann: a[i+1]/a[i] = (1+d)/(2-d)
    gain = 1.0 if d < 1e-9 else math.sin(math.pi * d) / (math.pi * d * (1 - d * d))
    return float(f[i] + side * d * (f[1] - f[0])), float(a[i] / gain)


def stationarity_note(feats: dict, whip_radius: float = 5.0) -> str | None:
    """What a non-stationary record means for its label, and how long to record (or None).

    From the envelope's growth rate ``g`` (1/s): a growing orbit reaches ``whip_radius``
    clearances after ``ln(whip_radius c / r) / g`` more seconds (``r`` the record's peak
    radius, ``c`` the clearance); a decaying one needs about ``3 / |g|`` s more settling.
    """
    if feats.get("stationary", True):
        return None
    g, ch = feats["growth_rate_per_s"], feats["envelope_change"]
    head = (f"The record is not stationary: its whirl radius changes by {100 * ch:+.0f} % "
            f"between the halves (growth rate {g:+.3g} 1/s), so the label describes a "
            "transient and the regime may still change.")
    c, r = feats.get("clearance_m"), feats.get("max_radius_m")
    if g > 0:
        if c and r and whip_radius * c > r:
            more = math.log(whip_radius * c / r) / g
            return head + (f" At this rate the orbit reaches {whip_radius:g} clearances (a "
                           f"whip's size) after about {more:.1f} s more: settle at least "
                           f"that much longer before recording.")
        return head + f" Settle about {3 / g:.1f} s longer (three growth times) and re-classify."
    if g < 0:
        return head + f" Settle about {3 / abs(g):.1f} s longer (three decay times)."
    return head + " Record a longer settle."


def count_distinct(points: np.ndarray, tol: float) -> int:
    """Number of clusters of ``points`` (greedy, points within ``tol`` of a centre are one)."""
    centres: list[np.ndarray] = []
    for p in points:
        if not any(np.hypot(*(p - c)) <= tol for c in centres):
            centres.append(p)
            if len(centres) > 64:
                break
    return len(centres)


class RegimeResult(Result):
    """A classified steady-state orbit.

    ``data``: ``orbit_x``, ``orbit_y`` (time_s) (m), ``amplitude`` (freq_hz) two-sided
    spectrum (m), ``poincare_x``, ``poincare_y`` (revolution) (m); ``attrs["features"]``
    (JSON) and ``attrs["label"]``.
    """

    @property
    def label(self) -> str:
        """Regime label (one of :data:`REGIMES`)."""
        return str(self.data.attrs["label"])

    @property
    def features(self) -> dict:
        """The measured features (dict)."""
        import json

        return json.loads(self.data.attrs["features"])

    def summary(self) -> dict:
        """Label, abbreviation and the features."""
        ft = self.features
        return jsonable({"kind": self.kind, "label": self.label,
                         "abbreviation": ABBREVIATIONS[self.label],
                         "note": stationarity_note(ft), **ft})

    def plot(self, ax=None):
        """Orbit, two-sided spectrum (log) and Poincare points; returns the Figure."""
        import matplotlib.pyplot as plt

        if ax is None:
            fig, ax = plt.subplots(1, 3, figsize=(12, 3.6))
        else:
            fig = np.ravel(ax)[0].figure
        a0, a1, a2 = np.ravel(ax)[:3]
        d = self.data
        a0.plot(d.orbit_x * 1e6, d.orbit_y * 1e6, lw=0.5)
        ft = self.features
        if ft.get("clearance_m"):
            th = np.linspace(0, 2 * np.pi, 200)
            cx, cy = ft["stator_centre_m"]
            a0.plot((cx + ft["clearance_m"] * np.cos(th)) * 1e6,
                    (cy + ft["clearance_m"] * np.sin(th)) * 1e6, "k--", lw=0.8)
        a0.set_aspect("equal", "datalim")
        a0.set_xlabel("x (um)")
        a0.set_ylabel("y (um)")
        a0.set_title(f"{ABBREVIATIONS[self.label]} at {ft['spin_hz']:.1f} Hz")
        a1.semilogy(d.freq_hz, d.amplitude * 1e6, lw=0.7)
        a1.set_xlim(-6 * ft["spin_hz"], 6 * ft["spin_hz"])
        a1.set_ylim(max(float(d.amplitude.max()) * 1e6 * 1e-4, 1e-6), None)
        a1.set_xlabel("frequency (Hz), < 0 backward")
        a1.set_ylabel("whirl amplitude (um)")
        a2.plot(d.orbit_x * 1e6, d.orbit_y * 1e6, lw=0.3, color="0.8")
        a2.plot(d.poincare_x * 1e6, d.poincare_y * 1e6, ".", ms=4)
        a2.set_aspect("equal", "datalim")
        a2.set_xlabel("x (um)")
        a2.set_ylabel("y (um)")
        a2.set_title(f"Poincare: period {ft['period'] if ft['period'] else 'none'}")
        fig.tight_layout()
        return fig


class RegimeClassifier:
    """Rule-based regime classifier (thresholds documented in the module notes).

    Parameters
    ----------
    peak_rel : float
        Spectral peaks kept above this fraction of the largest (-).
    order_tol : float
        A peak is at order ``nu`` if ``|f / f_spin - nu| <= order_tol`` (-).
    max_period : int
        Largest period-n searched (fractional orders ``k / n``, Poincare points).
    nonsync_fraction, subharmonic_fraction, whip_fraction : float
        Power fractions of the rules (-).
    harmonic_rel : float
        Harmonic amplitude over the +1X amplitude counted as present (-).
    min_harmonics : int
        Harmonics with ``|nu| >= 2`` needed for MHG.
    whip_radius : float
        Peak radius over the clearance for a dry whip (-).
    poincare_tol : float
        Poincare points closer than this fraction of the orbit size are one point (-).
    contact_full : float
        Contact fraction above which a synchronous orbit is an annular rub (-).
    stationary_change : float
        Largest relative change of the orbit's rms radius between the record's halves for a
        stationary record (-); beyond it the result says the regime may still change.
    """

    def __init__(self, peak_rel: float = 1e-3, order_tol: float = 0.02, max_period: int = 8,
                 nonsync_fraction: float = 0.01, subharmonic_fraction: float = 0.005,
                 whip_fraction: float = 0.8, harmonic_rel: float = 0.03, min_harmonics: int = 2,
                 whip_radius: float = 5.0, poincare_tol: float = 0.02, contact_full: float = 0.99,
                 stationary_change: float = 0.1):
        self.peak_rel = peak_rel
        self.order_tol = order_tol
        self.max_period = max_period
        self.nonsync_fraction = nonsync_fraction
        self.subharmonic_fraction = subharmonic_fraction
        self.whip_fraction = whip_fraction
        self.harmonic_rel = harmonic_rel
        self.min_harmonics = min_harmonics
        self.whip_radius = whip_radius
        self.poincare_tol = poincare_tol
        self.contact_full = contact_full
        self.stationary_change = stationary_change

    # -- features -----------------------------------------------------------------------
    def _order_kind(self, nu: float, period: int) -> tuple[str, float]:
        k = round(nu)
        if abs(nu - k) <= self.order_tol and k != 0:
            # a true harmonic is locked to the spin: the once-per-revolution section is then
            # periodic. An aperiodic section means a component near an integer order is a
            # free whirl that happens to sit there (a -74.6 Hz whip at 37 Hz spin is order
            # -2.02): it is non-synchronous. +1X stays synchronous (the forced response).
            if k == 1 or period:
                return ("sync" if k == 1 else "harmonic"), float(k)
            return "nonsync", nu
        # fractional orders m/n only where the Poincare section shows period n (or a multiple):
        # every frequency is close to *some* m/n, the section tells which n is real
        for n in range(2, self.max_period + 1):
            m = round(nu * n)
            if period and period % n == 0 and abs(nu - m / n) <= self.order_tol and m % n != 0:
                return "fractional", m / n
        if abs(nu) <= self.order_tol:
            return "static", 0.0
        return "nonsync", nu

    def features(self, t, x, y, spin_hz: float, clearance: float | None = None,
                 stator_centre=(0.0, 0.0)) -> dict[str, Any]:
        """Measure the regime features (see the module notes)."""
        t = np.asarray(t, float)
        x = np.asarray(x, float)
        y = np.asarray(y, float)
        if not (t.ndim == x.ndim == y.ndim == 1 and t.size == x.size == y.size):
            raise SignalError(message("The signals t, x, y", "1-D arrays of equal length",
                                      (t.shape, x.shape, y.shape), "pass one channel each."))
        if not np.all(np.isfinite(x)) or not np.all(np.isfinite(y)):
            raise SignalError(message("The signals x, y", "finite", "NaN or inf",
                                      "pass a finite steady-state record."))
        if not spin_hz > 0:
            raise ParameterError(message("The 'spin_hz'", "> 0 (Hz)", spin_hz,
                                         "give the constant spin speed."))
        fs = 1.0 / (t[1] - t[0])
        n_rev = (t[-1] - t[0]) * spin_hz
        if n_rev < 4 * self.max_period:
            raise SignalError(message("The record length", f">= {4 * self.max_period} "
                                      "revolutions", f"{n_rev:.1f}", "pass a longer record."))
        if fs < 8 * spin_hz:
            raise SignalError(message("The sample rate", f">= 8 x spin ({8 * spin_hz:g} Hz)",
                                      fs, "sample faster."))
        cx, cy = float(stator_centre[0]), float(stator_centre[1])
        rad = np.hypot(x - cx, y - cy)
        # Poincare section
        pts = poincare_points(t, x, y, spin_hz)
        size = max(np.ptp(x), np.ptp(y), 1e-300)
        n_pts = count_distinct(pts, self.poincare_tol * size)
        period = n_pts if n_pts <= self.max_period else 0
        f, a = two_sided_spectrum(x, y, fs)
        df = f[1] - f[0]
        peaks = _peaks(f, a, self.peak_rel, min_sep=3 * df)
        power = {"sync": 0.0, "harmonic": 0.0, "fractional": 0.0, "nonsync": 0.0, "static": 0.0}
        comps = []
        a1 = 0.0
        harmonics = {}
        for fi, ai in peaks:
            kind, nu = self._order_kind(fi / spin_hz, period)
            power[kind] += ai**2
            comps.append({"freq_hz": fi, "amplitude_m": ai, "order": nu, "kind": kind})
            if kind == "sync":
                a1 = max(a1, ai)
            if kind == "harmonic":
                harmonics[nu] = max(harmonics.get(nu, 0.0), ai)
        total = sum(v for k, v in power.items() if k != "static") or 1.0
        frac = {k: v / total for k, v in power.items()}
        n_harm = sum(1 for nu, ai in harmonics.items()
                     if abs(nu) >= 2 and ai >= self.harmonic_rel * max(a1, 1e-300))
        dom = max(comps, key=lambda c: c["amplitude_m"]) if comps else None
        ns = [c for c in comps if c["kind"] == "nonsync"]
        ns_dom = max(ns, key=lambda c: c["amplitude_m"]) if ns else None

        growth, change = envelope_trend(t, x - cx, y - cy, spin_hz)
        feats = {
            "spin_hz": float(spin_hz), "n_revolutions": float(n_rev),
            "growth_rate_per_s": growth, "envelope_change": change,
            "stationary": bool(abs(change) <= self.stationary_change),
            "clearance_m": None if clearance is None else float(clearance),
            "stator_centre_m": [cx, cy],
            "power_fraction": frac, "n_harmonics": int(n_harm),
            "harmonic_orders": sorted(float(k) for k, v in harmonics.items()
                                      if v >= self.harmonic_rel * max(a1, 1e-300)),
            "sync_amplitude_m": float(a1),
            "dominant_freq_hz": dom["freq_hz"] if dom else float("nan"),
            "dominant_kind": dom["kind"] if dom else "none",
            "nonsync_freq_hz": ns_dom["freq_hz"] if ns_dom else None,
            "whirl_direction": ("backward" if dom and dom["freq_hz"] < 0 else "forward"),
            "poincare_points": int(n_pts), "period": int(period),
            "max_radius_m": float(rad.max()),
            "radius_over_clearance": (float(rad.max() / clearance) if clearance else None),
            "contact_fraction": (float(np.mean(rad > clearance)) if clearance else None),
            "components": sorted(comps, key=lambda c: -c["amplitude_m"])[:12],
        }
        return feats

    def label(self, feats: dict) -> str:
        """Apply the decision rules to measured features."""
        frac = feats["power_fraction"]
        roc = feats["radius_over_clearance"]
        ns_f = feats["nonsync_freq_hz"]
        if (feats["dominant_kind"] == "nonsync" and feats["dominant_freq_hz"] < 0
                and frac["nonsync"] >= self.whip_fraction
                and (roc is None or roc >= self.whip_radius)):
            return "dry_whip"
        if frac["nonsync"] >= self.nonsync_fraction and ns_f is not None:
            return "partial_backward_whirl" if ns_f < 0 else "partial_forward_whirl"
        if frac["fractional"] >= self.subharmonic_fraction:
            return "multi_periodic"
        if feats["n_harmonics"] >= self.min_harmonics:
            return "multiple_harmonics"
        cf = feats["contact_fraction"]
        if cf is None:
            return "synchronous"
        if cf >= self.contact_full and (feats["period"] == 1 or frac["sync"] >= 0.99):
            return "forward_annular_rub"
        if cf == 0.0:
            return "no_contact"
        return "partial_synchronous_rub"

    def classify(self, t, x, y, spin_hz: float, clearance: float | None = None,
                 stator_centre=(0.0, 0.0)) -> RegimeResult:
        """Features + label as a :class:`RegimeResult` (see :func:`classify_regime`)."""
        import json

        import xarray as xr

        feats = self.features(t, x, y, spin_hz, clearance, stator_centre)
        lab = self.label(feats)
        f, a = two_sided_spectrum(x, y, 1.0 / (t[1] - t[0]))
        keep = np.abs(f) <= 8 * spin_hz
        pts = poincare_points(t, x, y, spin_hz)
        ds = xr.Dataset({"orbit_x": (("time_s",), np.asarray(x, float), {"units": "m"}),
                         "orbit_y": (("time_s",), np.asarray(y, float), {"units": "m"}),
                         "amplitude": (("freq_hz",), a[keep], {"units": "m"}),
                         "poincare_x": (("revolution",), pts[:, 0], {"units": "m"}),
                         "poincare_y": (("revolution",), pts[:, 1], {"units": "m"})},
                        coords={"time_s": np.asarray(t, float), "freq_hz": f[keep],
                                "revolution": np.arange(pts.shape[0])})
        ds.attrs["label"] = lab
        ds.attrs["features"] = json.dumps(jsonable(feats))
        return RegimeResult(ds)


def classify_regime(t, x, y, spin_hz: float, *, clearance: float | None = None,
                    stator_centre=(0.0, 0.0), **thresholds) -> RegimeResult:
    """Classify a steady-state orbit (see the module notes for features and rules).

    Parameters
    ----------
    t : array_like of shape (n,)
        Uniform sample times (s).
    x, y : array_like of shape (n,)
        Disk-centre displacements (m), after the transient.
    spin_hz : float
        Constant spin speed (Hz).
    clearance : float, optional
        Radial clearance about the stator centre (m); needed for the contact fraction.
    stator_centre : (float, float)
        Stator centre (m).
    **thresholds
        Overrides of the :class:`RegimeClassifier` thresholds.

    Returns
    -------
    RegimeResult

    Examples
    --------
    >>> t = np.arange(4000) / 2000.0
    >>> w = 2 * np.pi * 30
    >>> x = 2e-5 * np.cos(w * t) + 4e-6 * np.cos(2 * w * t) + 2e-6 * np.cos(3 * w * t)
    >>> y = 2e-5 * np.sin(w * t) + 4e-6 * np.sin(2 * w * t) + 2e-6 * np.sin(3 * w * t)
    >>> classify_regime(t, x, y, 30.0).label
    'multiple_harmonics'
    """
    return RegimeClassifier(**thresholds).classify(t, x, y, spin_hz, clearance, stator_centre)
