"""Short-time Fourier transform spectrograms of vibration signals (thesis 3.4, 3.7, 4.5).

:func:`spectrogram` wraps :func:`scipy.signal.spectrogram` (fast for short windows, see
NOTES.md), with optional Butterworth low-pass filtering (zero phase) and dB scaling, and
returns a :class:`SpectrogramResult` whose plot can overlay order lines ``k x spin speed``
and constant frequencies (critical speeds). :func:`add_noise` adds white noise at a given SNR.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from rotorlab.core.errors import ParameterError, SignalError, message
from rotorlab.core.result import Result, jsonable

__all__ = ["spectrogram", "SpectrogramResult", "add_noise", "ridge_frequency"]


def _check_signal(x, fs):
    x = np.asarray(x, dtype=float)
    if x.ndim != 1:
        raise SignalError(message("The signal 'x'", "a 1-D array", f"shape {x.shape}",
                                  "pass one channel."))
    if not np.all(np.isfinite(x)):
        raise SignalError(message("The signal 'x'", "finite", "NaN or inf values",
                                  "remove or interpolate the bad samples."))
    if not (np.isfinite(fs) and fs > 0):
        raise ParameterError(message("The sample rate 'fs'", "a number > 0 (Hz)", fs,
                                     "give the sample rate in Hz."))
    return x


def spectrogram(x, fs: float, *, window_s: float = 0.5, overlap: float = 0.9,
                fmax_hz: float | None = None, lowpass_hz: float | None = None,
                db: bool = True, window: str = "hann", detrend: str | bool = "constant",
                spin_hz=None, label: str = "", fmax: float | None = None) -> SpectrogramResult:
    """STFT spectrogram (amplitude spectrum per segment) of a sampled signal.

    Parameters
    ----------
    x : array_like of shape (n,)
        Signal (any unit, e.g. m).
    fs : float
        Sample rate (Hz).
    window_s : float
        Segment length (s); the frequency resolution is about ``1 / window_s`` (Hz).
    overlap : float
        Overlap fraction of consecutive segments, in [0, 1).
    fmax_hz : float, optional
        Keep frequencies up to ``fmax_hz`` (Hz) (the ``fmax_hz`` of a ``[spectrogram]`` table).
    lowpass_hz : float, optional
        Cut-off of a 4th-order zero-phase Butterworth low-pass applied first (Hz).
    db : bool
        Store ``amplitude_db = 20 log10(amplitude / max)`` as well.
    window : str
        Window name for :func:`scipy.signal.get_window`.
    detrend : str or bool
        Per-segment detrending (``"constant"`` removes the static deflection).
    spin_hz : array_like of shape (n,), optional
        Spin speed at each sample (Hz), kept for order-line overlays.
    label : str
        Signal name for plots.
    fmax : float, optional
        Deprecated alias of ``fmax_hz`` (Hz).

    Returns
    -------
    SpectrogramResult
        ``amplitude`` (frequency_hz, time_s): single-sided amplitude (signal unit), a sinusoid
        of amplitude A reads about A at its frequency.

    Examples
    --------
    >>> fs = 1000.0
    >>> t = np.arange(0, 2, 1 / fs)
    >>> s = spectrogram(np.sin(2 * np.pi * 50 * t), fs, window_s=0.25)
    >>> round(float(s.ridge()[1].mean()))
    50
    """
    import scipy.signal as sps
    import xarray as xr

    if fmax is not None:
        import warnings

        if fmax_hz is not None:
            raise ParameterError(message("The spectrogram's upper frequency", "given once",
                                         "both fmax_hz and fmax", "give only fmax_hz (Hz)."))
        warnings.warn("spectrogram(fmax=...) is deprecated: use fmax_hz=... (Hz), the name of "
                      "the [spectrogram] table", DeprecationWarning, stacklevel=2)
        fmax_hz = fmax
    x = _check_signal(x, fs)
    nper = int(round(window_s * fs))
    if nper < 8 or nper > x.size:
        raise ParameterError(message("The 'window_s'", f"between {8 / fs:g} s and the signal "
                                     f"length {x.size / fs:g} s", window_s,
                                     "choose a window shorter than the record."))
    if not 0 <= overlap < 1:
        raise ParameterError(message("The 'overlap'", "a fraction in [0, 1)", overlap, "use 0.9."))
    if lowpass_hz is not None:
        if not 0 < lowpass_hz < fs / 2:
            raise ParameterError(message("The 'lowpass_hz'", f"in (0, {fs / 2:g}) Hz", lowpass_hz,
                                         "give a cut-off below the Nyquist frequency."))
        sos = sps.butter(4, lowpass_hz, fs=fs, output="sos")
        x = sps.sosfiltfilt(sos, x)
    nover = min(int(round(overlap * nper)), nper - 1)
    win = sps.get_window(window, nper)
    f, t, sxx = sps.spectrogram(x, fs=fs, window=win, nperseg=nper, noverlap=nover,
                                detrend=detrend, scaling="spectrum", mode="magnitude")
    amp = sxx * 2.0  # single-sided amplitude (scipy's "spectrum" magnitude is the two-sided one)
    amp[0] *= 0.5
    if fmax_hz is not None:
        keep = f <= fmax_hz
        f, amp = f[keep], amp[keep]
    ds = xr.Dataset({"amplitude": (("frequency_hz", "time_s"), amp)},
                    coords={"frequency_hz": f, "time_s": t})
    if db:
        ref = max(float(amp.max()), np.finfo(float).tiny)
        ds["amplitude_db"] = (("frequency_hz", "time_s"), 20 * np.log10(np.maximum(amp, ref * 1e-12) / ref))
    if spin_hz is not None:
        sp = np.asarray(spin_hz, dtype=float)
        if sp.shape != x.shape:
            raise ParameterError(message("The 'spin_hz'", f"an array of {x.size} samples",
                                         sp.shape, "pass the spin speed at every sample."))
        ds["spin_speed_hz"] = (("time_s",), np.interp(t, np.arange(x.size) / fs, sp))
    ds.attrs.update({"fs_hz": fs, "window_s": window_s, "overlap": overlap, "label": label})
    return SpectrogramResult(ds)


class SpectrogramResult(Result):
    """STFT spectrogram: ``amplitude`` (frequency_hz, time_s), optional ``amplitude_db``."""

    def ridge(self, fmin: float = 0.0, fmax: float | None = None):
        """Frequency of the largest amplitude per time (Hz) between ``fmin`` and ``fmax``.

        Returns
        -------
        (time_s, frequency_hz) : ndarrays of shape (n_time,)
        """
        return ridge_frequency(self, fmin, fmax)

    def amplitude_at(self, freq_hz, time_s=None, bandwidth_hz: float | None = None):
        """Largest amplitude within ``+-bandwidth`` of ``freq_hz`` per time (signal unit).

        ``freq_hz`` may be an array over time (an order line).
        """
        a = self.data["amplitude"].values
        f = self.data.frequency_hz.values
        bw = bandwidth_hz if bandwidth_hz is not None else 1.5 / float(self.data.attrs["window_s"])
        fr = np.broadcast_to(np.asarray(freq_hz, float), (a.shape[1],))
        out = np.zeros(a.shape[1])
        for j in range(a.shape[1]):
            sel = np.abs(f - fr[j]) <= bw
            out[j] = a[sel, j].max() if np.any(sel) else 0.0
        return out

    def summary(self) -> dict[str, Any]:
        """Size, resolution and the peak (frequency, time, amplitude)."""
        a = self.data["amplitude"]
        i, j = np.unravel_index(int(np.argmax(a.values)), a.shape)
        return jsonable({"kind": self.kind, "n_freq": a.shape[0], "n_time": a.shape[1],
                         "df_hz": float(np.diff(a.frequency_hz[:2])[0]) if a.shape[0] > 1 else None,
                         "peak_frequency_hz": float(a.frequency_hz[i]),
                         "peak_time_s": float(a.time_s[j]), "peak_amplitude": float(a.values[i, j])})

    def plot(self, ax=None, *, db: bool = True, orders=(), frequencies=(), floor_db: float = -80.0,
             cmap: str = "viridis"):
        """Time-frequency image with optional order lines ``k x spin`` and constant lines.

        Parameters
        ----------
        ax : matplotlib Axes, optional
        db : bool
            Plot ``amplitude_db`` (clipped at ``floor_db``) instead of the linear amplitude.
        orders : sequence of float
            Orders ``k`` to overlay as ``k x spin speed`` (needs ``spin_speed_hz``).
        frequencies : sequence of float
            Constant frequencies to overlay, e.g. critical speeds (Hz).
        """
        import matplotlib.pyplot as plt

        if ax is None:
            _, ax = plt.subplots(figsize=(7, 4))
        ds = self.data
        t, f = ds.time_s.values, ds.frequency_hz.values
        if db and "amplitude_db" in ds:
            img = np.maximum(ds.amplitude_db.values, floor_db)
            lab = "amplitude (dB re max)"
        else:
            img = ds.amplitude.values
            lab = "amplitude"
        m = ax.pcolormesh(t, f, img, shading="auto", cmap=cmap)
        ax.figure.colorbar(m, ax=ax, label=lab)
        if orders and "spin_speed_hz" in ds:
            for k in orders:
                ax.plot(t, k * ds.spin_speed_hz.values, "w--", lw=0.7)
                ax.text(t[-1], min(k * ds.spin_speed_hz.values[-1], f[-1]), f" {k:g}X",
                        color="k", fontsize=7, va="center")
        for fc in frequencies:
            ax.axhline(fc, color="r", ls=":", lw=0.8)
        ax.set_ylim(f[0], f[-1])
        ax.set_xlabel("time (s)")
        ax.set_ylabel("frequency (Hz)")
        ax.set_title(ds.attrs.get("label", ""), fontsize=9)
        return ax


def ridge_frequency(spec: SpectrogramResult, fmin: float = 0.0, fmax: float | None = None):
    """Per-time frequency of the spectral maximum (Hz), refined by parabolic interpolation."""
    a = spec.data["amplitude"].values
    f = spec.data.frequency_hz.values
    sel = (f >= fmin) & (f <= (fmax if fmax is not None else f[-1]))
    idx = np.nonzero(sel)[0]
    sub = a[idx]
    k = np.argmax(sub, axis=0)
    fr = f[idx][k].astype(float)
    df = f[1] - f[0]
    for j, kk in enumerate(k):
        if 0 < kk < len(idx) - 1:
            y0, y1, y2 = sub[kk - 1, j], sub[kk, j], sub[kk + 1, j]
            den = y0 - 2 * y1 + y2
            if den != 0:
                fr[j] += 0.5 * (y0 - y2) / den * df
    return spec.data.time_s.values, fr


def add_noise(x, snr_db: float, rng=None) -> np.ndarray:
    """Add white Gaussian noise at a signal-to-noise ratio (power ratio in dB).

    Parameters
    ----------
    x : array_like
        Signal (any unit).
    snr_db : float
        ``10 log10(P_signal / P_noise)`` (dB), ``P`` the mean square about the mean.
    rng : int, numpy.random.Generator or None
        Seed or generator.

    Examples
    --------
    >>> x = np.sin(np.linspace(0, 100, 20000))
    >>> y = add_noise(x, 20.0, rng=0)
    >>> round(float(10 * np.log10(np.var(x) / np.var(y - x))))
    20
    """
    x = np.asarray(x, dtype=float)
    if not np.isfinite(snr_db):
        raise ParameterError(message("The 'snr_db'", "a finite number (dB)", snr_db, "use e.g. 20."))
    gen = rng if isinstance(rng, np.random.Generator) else np.random.default_rng(rng)
    p = float(np.var(x))
    sigma = np.sqrt(p / 10 ** (snr_db / 10.0))
    return x + gen.normal(0.0, sigma, size=x.shape)
