"""Chatter indicators of milling signals (thesis section 9.6).

- **STFT** (section 9.6.2): :func:`stft_image`, a normalised dB spectrogram of one
  displacement channel (built on :func:`rotorlab.signal.stft.spectrogram`) as a fixed-size image.
- **HHT** (section 9.6.1): :func:`hht`, empirical mode decomposition (PyEMD, package
  ``EMD-signal``; Huang et al. 1998) and the Hilbert instantaneous frequency of each
  intrinsic mode function; :meth:`HHTResult.frequency_range` gives the band of the dominant IMF.
- **Once per revolution** (section 9.6.3): the tool position sampled synchronously with the
  spindle (a Poincare section; Schmitz et al. 2002 use the once-per-revolution variance).
  Forced, chatter-free motion is tooth-periodic, so the samples collapse to one point;
  period doubling gives two alternating points; Hopf (quasi-periodic) chatter gives a closed
  curve. :func:`once_per_rev_indicator` measures the spread and the period-two ratio;
  :func:`locus_image` turns the tool locus (100 samples per revolution) and its
  once-per-revolution points into an image for a classifier.
- :func:`dominant_chatter_frequency`: the largest spectral peak that is not a tooth-passing
  harmonic, to compare with the Floquet families of eq 9.20 / 9.21.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from rotorlab.core.errors import ParameterError, SignalError, message
from rotorlab.core.result import Result, jsonable

__all__ = ["once_per_rev_samples", "once_per_rev_indicator", "stft_image", "locus_image", "hht",
           "HHTResult", "dominant_chatter_frequency", "nearest_member"]


def _signal(name, x, min_len=8):
    a = np.asarray(x, dtype=float)
    if a.ndim != 1 or a.size < min_len:
        raise SignalError(message(f"The signal '{name}'", f"a 1-D array of at least {min_len} samples",
                                  f"shape {a.shape}", "pass one channel."))
    if not np.all(np.isfinite(a)):
        raise SignalError(message(f"The signal '{name}'", "finite values", "NaN or inf",
                                  "remove or interpolate the bad samples."))
    return a


def _positive(name, v, unit):
    if not (np.isfinite(v) and v > 0):
        raise ParameterError(message(f"The '{name}'", f"a number > 0 ({unit})", v, f"give {name} in {unit}."))


def once_per_rev_samples(x, fs: float, rev_hz: float, t0: float = 0.0) -> np.ndarray:
    """Samples of ``x`` at ``t0 + k / rev_hz`` (linear interpolation of a uniformly sampled signal).

    Parameters
    ----------
    x : array_like of shape (n,)
        Signal sampled at ``fs`` (any unit).
    fs : float
        Sample rate (Hz).
    rev_hz : float
        Revolution (or tooth-passing) frequency (Hz).
    t0 : float
        Phase of the first sample (s).

    Returns
    -------
    ndarray of shape (n_rev,)

    Examples
    --------
    >>> t = np.arange(0, 1, 1e-3)
    >>> once_per_rev_samples(np.cos(2 * np.pi * 10 * t), 1000.0, 10.0).round(9)[:3].tolist()
    [1.0, 1.0, 1.0]
    """
    x = _signal("x", x, 2)
    _positive("fs", fs, "Hz")
    _positive("rev_hz", rev_hz, "Hz")
    t_end = (x.size - 1) / fs
    tk = np.arange(t0, t_end + 1e-12, 1.0 / rev_hz)
    return np.interp(tk, np.arange(x.size) / fs, x)


def once_per_rev_indicator(xs, ys, x=None, y=None, threshold: float = 0.02,
                           period_two: float = 0.3) -> dict[str, Any]:
    """Spread and period-two ratio of once-per-revolution samples (a Poincare section).

    Parameters
    ----------
    xs, ys : array_like of shape (n_rev,)
        Once-per-revolution samples of the two displacement channels (m).
    x, y : array_like, optional
        The continuous signals over the same interval (m), used to normalise the spread by
        their peak-to-peak size; default: the samples themselves.
    threshold : float
        Spread (-) above which the motion is not tooth-periodic (chatter).
    period_two : float
        ``rms(P_k - P_{k-2}) / rms(P_k - P_{k-1})`` below which chatter is period doubling.

    Returns
    -------
    dict
        ``spread`` (rms distance of the points from their mean over the motion's size, -),
        ``period_two_ratio`` (-), ``verdict`` ("stable", "period_doubling" or "hopf").

    Examples
    --------
    >>> k = np.arange(40)
    >>> once_per_rev_indicator(1e-4 * (-1.0) ** k, 0 * k)["verdict"]
    'period_doubling'
    """
    xs = _signal("xs", xs, 4)
    ys = _signal("ys", ys, 4)
    if xs.shape != ys.shape:
        raise ShapeErrorLike(xs.shape, ys.shape)
    P = np.stack([xs, ys], axis=1)
    if x is not None and y is not None:
        size = float(np.hypot(np.ptp(_signal("x", x)), np.ptp(_signal("y", y))))
    else:
        size = float(np.hypot(np.ptp(xs), np.ptp(ys)))
    size = max(size, 1e-300)
    spread = float(np.sqrt(np.mean(np.sum((P - P.mean(axis=0)) ** 2, axis=1)))) / size
    d1 = np.sqrt(np.mean(np.sum((P[1:] - P[:-1]) ** 2, axis=1)))
    d2 = np.sqrt(np.mean(np.sum((P[2:] - P[:-2]) ** 2, axis=1)))
    ratio = float(d2 / d1) if d1 > 0 else 0.0
    if spread <= threshold:
        verdict = "stable"
    elif ratio < period_two:
        verdict = "period_doubling"
    else:
        verdict = "hopf"
    return {"spread": spread, "period_two_ratio": ratio, "verdict": verdict}


def ShapeErrorLike(a, b):  # noqa: N802 - small factory for one message
    from rotorlab.core.errors import ShapeError

    return ShapeError(message("The once-per-revolution samples 'xs', 'ys'", "equal shapes", (a, b),
                              "sample both channels at the same instants."))


def _resize(img: np.ndarray, size: int) -> np.ndarray:
    from scipy.ndimage import zoom

    out = zoom(img, (size / img.shape[0], size / img.shape[1]), order=1)
    out = out[:size, :size]
    if out.shape != (size, size):
        out = np.pad(out, ((0, size - out.shape[0]), (0, size - out.shape[1])), mode="edge")
    return out


def _renamed(func: str, old: str, new: str, old_value, new_value):
    """Resolve a deprecated keyword: warn, refuse both, return the value to use."""
    if old_value is None:
        return new_value
    import warnings

    if new_value is not None:
        raise ParameterError(message(f"{func}'s '{new}'", "given once", f"both {new} and {old}",
                                     f"give only {new} (Hz)."))
    warnings.warn(f"{func}({old}=...) is deprecated: use {new}=... (Hz)", DeprecationWarning, stacklevel=3)
    return old_value


def stft_image(x, fs: float, *, size: int = 64, window_s: float = 0.2, overlap: float = 0.8,
               fmax_hz: float | None = None, floor_db: float = -60.0, fmax: float | None = None) -> np.ndarray:
    """Normalised dB spectrogram of ``x`` as a ``(size, size)`` image in [0, 1].

    Parameters
    ----------
    x : array_like of shape (n,)
        Displacement (any unit).
    fs : float
        Sample rate (Hz) (2 kHz in the thesis).
    size : int
        Image side (pixels).
    window_s, overlap : float
        STFT segment (s) and overlap fraction.
    fmax_hz : float, optional
        Highest frequency kept (Hz); default ``fs / 2``.
    floor_db : float
        Dynamic range (dB below the maximum mapped to 0).
    fmax : float, optional
        Deprecated alias of ``fmax_hz`` (Hz); a DeprecationWarning, an error if both are given.

    Returns
    -------
    ndarray of shape (size, size)
        Rows: frequency (low at row 0), columns: time.

    Examples
    --------
    >>> t = np.arange(0, 2, 5e-4)
    >>> stft_image(np.sin(2 * np.pi * 150 * t), 2000.0, size=32).shape
    (32, 32)
    """
    from rotorlab.signal.stft import spectrogram

    if int(size) != size or size < 8:
        raise ParameterError(message("The image 'size'", "an integer >= 8 (pixels)", size, "use 64."))
    if not floor_db < 0:
        raise ParameterError(message("The 'floor_db'", "a negative number (dB)", floor_db, "use -60."))
    fmax_hz = _renamed("stft_image", "fmax", "fmax_hz", fmax, fmax_hz)
    s = spectrogram(_signal("x", x), fs, window_s=window_s, overlap=overlap, fmax_hz=fmax_hz, db=True)
    img = np.clip(s.data["amplitude_db"].values, floor_db, 0.0) / -floor_db + 1.0
    return _resize(img, int(size))


def _hist(x, y, lo, hi, size):
    h, _, _ = np.histogram2d(y, x, bins=size, range=[[lo[1], hi[1]], [lo[0], hi[0]]])
    h = np.log1p(h)
    m = h.max()
    return h / m if m > 0 else h


def locus_image(x, y, xs=None, ys=None, *, size: int = 64) -> np.ndarray:
    """Tool-locus image: 2-D histogram of the path ``(x, y)`` (+ once-per-revolution points).

    Both channels share the bounding box of the path (5 % margin), so the image shows the
    shape of the locus, not its size (amplitude is not the chatter criterion, section 9.4).

    Parameters
    ----------
    x, y : array_like of shape (n,)
        Tool path sampled e.g. 100 times per revolution (m).
    xs, ys : array_like of shape (n_rev,), optional
        Once-per-revolution samples (m): a second channel (blurred by one pixel so that a few
        dozen points remain visible after pooling).
    size : int
        Image side (pixels).

    Returns
    -------
    ndarray of shape (1 or 2, size, size)
        log(1 + counts) scaled to [0, 1] per channel.

    Examples
    --------
    >>> a = np.linspace(0, 20 * np.pi, 2000)
    >>> locus_image(np.cos(a), np.sin(a), size=16).shape
    (1, 16, 16)
    """
    x = _signal("x", x, 2)
    y = _signal("y", y, 2)
    if int(size) != size or size < 8:
        raise ParameterError(message("The image 'size'", "an integer >= 8 (pixels)", size, "use 64."))
    lo = np.array([x.min(), y.min()])
    hi = np.array([x.max(), y.max()])
    span = np.maximum(hi - lo, 1e-12 * max(1.0, float(np.abs(hi).max())))
    lo, hi = lo - 0.05 * span, hi + 0.05 * span
    ch = [_hist(x, y, lo, hi, int(size))]
    if xs is not None and ys is not None:
        from scipy.ndimage import gaussian_filter

        p = gaussian_filter(_hist(_signal("xs", xs, 1), _signal("ys", ys, 1), lo, hi, int(size)), 1.0)
        ch.append(p / p.max() if p.max() > 0 else p)
    return np.stack(ch)


class HHTResult(Result):
    """IMFs and their instantaneous frequency (Hz) and amplitude: dims (imf, time_s)."""

    def dominant(self) -> np.ndarray:
        """Index of the IMF with the largest energy (the residue excluded)."""
        a = self.data["amplitude"].values
        return int(np.argmax(np.sum(a**2, axis=1)))

    def frequency_range(self, q=(5.0, 95.0), imf: int | None = None,
                        weighted: bool = True) -> tuple[float, float]:
        """Percentiles ``q`` (%) of the instantaneous frequency (Hz) of one IMF (default dominant).

        The first and last 5 % of the record are dropped (Hilbert end effects). With
        ``weighted`` the percentiles weight each sample by its instantaneous energy
        (amplitude squared), so the moments where the IMF nearly vanishes -- where noise
        makes the Hilbert phase run backwards (negative frequencies) -- do not set the band.
        """
        k = self.dominant() if imf is None else int(imf)
        f = self.data["frequency_hz"].values[k]
        n = f.size
        core = f[n // 20: n - n // 20]
        if not weighted:
            lo, hi = np.percentile(core, q)
            return float(lo), float(hi)
        w = self.data["amplitude"].values[k][n // 20: n - n // 20] ** 2
        order = np.argsort(core)
        cw = np.cumsum(w[order])
        if cw[-1] <= 0:
            lo, hi = np.percentile(core, q)
            return float(lo), float(hi)
        cw = (cw - 0.5 * w[order]) / cw[-1] * 100.0
        lo, hi = np.interp(q, cw, core[order])
        return float(lo), float(hi)

    def summary(self) -> dict[str, Any]:
        lo, hi = self.frequency_range()
        return jsonable({"kind": self.kind, "n_imf": int(self.data.sizes["imf"]), "dominant_imf": self.dominant(),
                         "dominant_frequency_range_hz": [lo, hi]})

    def plot(self, ax=None, imfs=None):
        """Instantaneous frequency versus time of the dominant (or given) IMFs."""
        import matplotlib.pyplot as plt

        if ax is None:
            _, ax = plt.subplots(figsize=(7, 3))
        t = self.data["time_s"].values
        for k in [self.dominant()] if imfs is None else imfs:
            ax.plot(t, self.data["frequency_hz"].values[k], lw=0.6, label=f"IMF {k}")
        ax.set_xlabel("time (s)")
        ax.set_ylabel("instantaneous frequency (Hz)")
        ax.legend(fontsize=7)
        return ax


def hht(x, fs: float, *, max_imf: int = 6, smooth_s: float | None = None) -> HHTResult:
    """Hilbert-Huang transform: EMD into IMFs, then Hilbert instantaneous frequency/amplitude.

    Parameters
    ----------
    x : array_like of shape (n,)
        Signal (any unit).
    fs : float
        Sample rate (Hz).
    max_imf : int
        Largest number of IMFs (PyEMD ``max_imf``).
    smooth_s : float, optional
        Moving-average length (s) applied to the instantaneous frequency.

    Returns
    -------
    HHTResult
        ``mode_function`` (the IMFs), ``amplitude`` (signal unit) and ``frequency_hz`` (Hz),
        dims (imf, time_s).

    Raises
    ------
    SignalError
        If EMD finds no IMF (constant signal).

    Examples
    --------
    >>> t = np.arange(0, 1, 1e-3)
    >>> r = hht(np.sin(2 * np.pi * 40 * t), 1000.0, max_imf=2)
    >>> lo, hi = r.frequency_range()
    >>> bool(38 < lo and hi < 42)
    True
    """
    import xarray as xr
    from PyEMD import EMD
    from scipy.signal import hilbert

    x = _signal("x", x, 16)
    _positive("fs", fs, "Hz")
    if int(max_imf) != max_imf or max_imf < 1:
        raise ParameterError(message("The 'max_imf'", "an integer >= 1", max_imf, "use 6."))
    xc = x - x.mean()
    if np.ptp(xc) == 0:
        raise SignalError(message("The HHT signal", "a varying signal", "a constant", "pass a vibration record."))
    t = np.arange(x.size) / fs
    imfs = EMD().emd(xc, t, max_imf=int(max_imf))  # plain EMD: no process pool
    if imfs.ndim == 1:
        imfs = imfs[None]
    if imfs.shape[0] > 1:  # the last row is the residue
        imfs = imfs[:-1]
    z = hilbert(imfs, axis=1)
    amp = np.abs(z)
    phase = np.unwrap(np.angle(z), axis=1)
    freq = np.gradient(phase, axis=1) * fs / (2 * np.pi)
    if smooth_s:
        n = max(int(round(smooth_s * fs)), 1)
        ker = np.ones(n) / n
        freq = np.array([np.convolve(f, ker, mode="same") for f in freq])
    ds = xr.Dataset({"mode_function": (("imf", "time_s"), imfs), "amplitude": (("imf", "time_s"), amp),
                     "frequency_hz": (("imf", "time_s"), freq)},
                    coords={"imf": np.arange(imfs.shape[0]), "time_s": t}, attrs={"fs_hz": float(fs)})
    return HHTResult(ds)


def dominant_chatter_frequency(x, fs: float, tooth_hz: float, *, fmin_hz: float = 1.0,
                               fmax_hz: float | None = None, guard_hz: float | None = None,
                               fmin: float | None = None, fmax: float | None = None) -> float:
    """Frequency (Hz) of the largest spectral peak away from the tooth-passing harmonics.

    Parameters
    ----------
    x : array_like of shape (n,)
        Signal over the steady part (any unit).
    fs : float
        Sample rate (Hz).
    tooth_hz : float
        Tooth-passing frequency (Hz); bins within ``guard_hz`` of ``k tooth_hz`` are ignored.
    fmin_hz, fmax_hz : float
        Search band (Hz); ``fmax_hz`` defaults to ``fs / 2``.
    guard_hz : float, optional
        Half-width of the excluded bands (Hz); default 3 frequency bins, at least 1.5 Hz.
    fmin, fmax : float, optional
        Deprecated aliases of ``fmin_hz`` / ``fmax_hz`` (Hz).

    Returns
    -------
    float
        The frequency (Hz), refined by parabolic interpolation; NaN when nothing is left.

    Examples
    --------
    >>> t = np.arange(0, 2, 1e-3)
    >>> x = np.sin(2 * np.pi * 50 * t) + 0.3 * np.sin(2 * np.pi * 137 * t)
    >>> round(dominant_chatter_frequency(x, 1000.0, 50.0), 1)
    137.0
    """
    fmax_hz = _renamed("dominant_chatter_frequency", "fmax", "fmax_hz", fmax, fmax_hz)
    if fmin is not None:
        fmin_hz = _renamed("dominant_chatter_frequency", "fmin", "fmin_hz", fmin, None)
    x = _signal("x", x)
    _positive("fs", fs, "Hz")
    _positive("tooth_hz", tooth_hz, "Hz")
    n = x.size
    win = np.hanning(n)
    spec = np.abs(np.fft.rfft((x - x.mean()) * win))
    f = np.fft.rfftfreq(n, 1.0 / fs)
    df = f[1] - f[0]
    guard = max(3 * df, 1.5) if guard_hz is None else guard_hz
    harm = np.abs(f / tooth_hz - np.round(f / tooth_hz)) * tooth_hz
    ok = (harm > guard) & (f >= fmin_hz) & (f <= (fmax_hz if fmax_hz is not None else fs / 2))
    if not ok.any():
        return float("nan")
    s = np.where(ok, spec, 0.0)
    k = int(np.argmax(s))
    fk = f[k]
    if 0 < k < n // 2 and s[k - 1] > 0 and s[k + 1] > 0:
        y0, y1, y2 = np.log(s[k - 1]), np.log(s[k]), np.log(s[k + 1])
        den = y0 - 2 * y1 + y2
        if den != 0:
            fk += 0.5 * (y0 - y2) / den * df
    return float(fk)


def nearest_member(f: float, family) -> float:
    """The member of ``family`` (Hz) nearest to ``f`` (Hz).

    Examples
    --------
    >>> nearest_member(101.0, [50.0, 150.0, 250.0])
    150.0
    """
    fam = np.asarray(list(family), float)
    if fam.size == 0 or not np.isfinite(f):
        return float("nan")
    return float(fam[np.argmin(np.abs(fam - f))])
