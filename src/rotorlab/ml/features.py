"""Chatter features of a measured tool-displacement record and the class the signal shows.

Both work on the two displacement channels ``x`` (feed) and ``y`` (normal) of a record sampled
at ``fs_hz`` with the spindle at ``speed_rpm``. The record is first resampled onto a grid
synchronous with the tooth passing (:data:`SYNC_SAMPLES` samples per tooth period, linear
interpolation), so that the forced, chatter-free motion is exactly periodic on the grid:

- the **synchronous average** over the tooth periods is the forced response; what is left
  (the *non-synchronous residual*) is chatter plus measurement noise;
- the **once-per-tooth section** (Poincare section, thesis section 9.6.3; Schmitz et al. 2002)
  collapses to one point without chatter, alternates between two points with period doubling
  and fills a closed curve with quasi-periodic (Hopf) chatter.

:func:`chatter_features` returns :data:`FEATURE_NAMES` (noise-tolerant: the white-noise part
of the residual is estimated from its first differences and removed). :func:`signal_class`
labels a *clean* simulated record by what it shows (:data:`SIGNAL_CLASSES`): ``stable``
(tooth-periodic, or a non-synchronous part that decays), ``period_two`` (the section
alternates between two points) or ``quasi_periodic``. This is the class the classifiers of
:mod:`rotorlab.ml` learn; the linear Floquet type (:func:`rotorlab.machining.milling_sim.
floquet_label`) is recorded next to it.
"""

from __future__ import annotations

import numpy as np

from rotorlab.core.errors import ParameterError, SignalError, message

__all__ = ["FEATURE_NAMES", "SIGNAL_CLASSES", "SYNC_SAMPLES", "chatter_features", "feature_vector",
           "signal_class", "check_record"]

#: Classes of :func:`signal_class` (index = class code).
SIGNAL_CLASSES = ("stable", "period_two", "quasi_periodic")
#: Samples per tooth period of the synchronous grid.
SYNC_SAMPLES = 32
#: Names of :func:`chatter_features`, in the order of :func:`feature_vector`.
FEATURE_NAMES = ("log_spread", "period_two_ratio", "log_nonsync", "log_coherent", "residual_corr",
                 "period_two_share", "half_harmonic_offset", "residual_growth")
MIN_PERIODS = 8


def check_record(x, y, fs_hz: float, speed_rpm: float, n_teeth: int = 1, what: str = "The record"):
    """Validate a two-channel record; returns ``(x, y, tooth_hz)``.

    Raises
    ------
    SignalError
        Channels of different length, non-finite values, a sampling rate below twice the
        tooth-passing frequency or fewer than :data:`MIN_PERIODS` tooth periods.
    ParameterError
        Non-positive rate or speed.
    """
    if not (np.isfinite(fs_hz) and fs_hz > 0):
        raise ParameterError(message(f"{what}'s sampling rate", "a number > 0 (Hz)", fs_hz, "give fs in Hz."))
    if not (np.isfinite(speed_rpm) and speed_rpm > 0):
        raise ParameterError(message(f"{what}'s spindle speed", "a number > 0 (rpm)", speed_rpm,
                                     "give the spindle speed in rpm (--speed-rpm)."))
    xa = np.asarray(x, float)
    ya = np.asarray(y, float)
    if xa.ndim != 1 or xa.shape != ya.shape:
        raise SignalError(message(f"{what}'s channels x, y", "two 1-D arrays of equal length",
                                  (xa.shape, ya.shape), "give both displacement channels."))
    if not (np.all(np.isfinite(xa)) and np.all(np.isfinite(ya))):
        raise SignalError(message(f"{what}", "finite samples", "NaN or inf", "remove or interpolate them."))
    tooth_hz = speed_rpm * n_teeth / 60.0
    if fs_hz < 2 * tooth_hz:
        raise SignalError(message(f"{what}'s sampling rate", f">= twice the tooth-passing frequency "
                                  f"({2 * tooth_hz:g} Hz at {speed_rpm:g} rpm, {n_teeth} teeth)",
                                  f"{fs_hz:g} Hz", "record at a higher rate (2 kHz in the thesis)."))
    dur = (xa.size - 1) / fs_hz
    if dur * tooth_hz < MIN_PERIODS:
        raise SignalError(message(f"{what}", f"at least {MIN_PERIODS} tooth periods "
                                  f"({MIN_PERIODS / tooth_hz:.3g} s at {speed_rpm:g} rpm)",
                                  f"{dur:.3g} s ({xa.size} samples)", "give a longer record or window."))
    return xa, ya, tooth_hz


def _sync(x, y, fs_hz, tooth_hz, m=SYNC_SAMPLES):
    """Resample onto ``m`` samples per tooth period; returns arrays (n_periods, m) for x, y."""
    n_per = int(np.floor((x.size - 1) / fs_hz * tooth_hz))
    t = np.arange(x.size) / fs_hz
    tg = np.arange(n_per * m) / (m * tooth_hz)
    return np.interp(tg, t, x).reshape(n_per, m), np.interp(tg, t, y).reshape(n_per, m)


def _section_stats(P):
    """Spread numerator and period-two ratio of section points ``P`` (n, 2)."""
    d1 = np.sqrt(np.mean(np.sum((P[1:] - P[:-1]) ** 2, axis=1)))
    d2 = np.sqrt(np.mean(np.sum((P[2:] - P[:-2]) ** 2, axis=1)))
    rms = float(np.sqrt(np.mean(np.sum((P - P.mean(axis=0)) ** 2, axis=1))))
    return rms, float(d2 / d1) if d1 > 0 else 0.0


def _residual(X, detrend: bool):
    """Non-synchronous residual of ``X`` (n_periods, m): minus the per-phase mean (and linear trend)."""
    if not detrend or X.shape[0] < 3:
        return X - X.mean(axis=0)
    k = np.arange(X.shape[0], dtype=float)
    k -= k.mean()
    b = (k[:, None] * X).sum(axis=0) / (k * k).sum()
    return X - X.mean(axis=0) - k[:, None] * b[None, :]


def chatter_features(x, y, fs_hz: float, speed_rpm: float, n_teeth: int = 1, *,
                     detrend: bool = False) -> dict[str, float]:
    """Chatter features of a (noisy) two-channel displacement record.

    Parameters
    ----------
    x, y : array_like of shape (n,)
        Feed and normal tool displacement (m, any common unit).
    fs_hz : float
        Sampling rate (Hz), at least twice the tooth-passing frequency.
    speed_rpm : float
        Spindle speed (rpm).
    n_teeth : int
        Teeth (the section is taken once per tooth period).
    detrend : bool
        Also remove a forced response growing linearly over the record (a per-phase linear fit),
        e.g. during a feed ramp; the saved models are trained without it.

    Returns
    -------
    dict
        ``log_spread``: log10 of the once-per-tooth spread (rms distance of the section points
        from their mean over the motion's peak-to-peak size; the one-feature baseline);
        ``period_two_ratio``: ``rms(P_k - P_k-2) / rms(P_k - P_k-1)`` of the section;
        ``log_nonsync``: log10 of the non-synchronous residual variance over the total;
        ``log_coherent``: the same after removing the white-noise variance estimated from the
        residual's first differences (and 3 standard errors of that estimate); ``residual_corr``: lag-one autocorrelation of the residual
        on the synchronous grid (0 for white noise); ``period_two_share``: variance of the
        two-period average minus the one-period average over the residual's; ``half_harmonic_offset``:
        ``|frac(f_c / f_tooth) - 0.5|`` of the dominant non-harmonic frequency (0 for period
        doubling); ``residual_growth``: log10 of the residual rms of the second half over the first.

    Examples
    --------
    >>> t = np.arange(0, 2, 1 / 2000)
    >>> f = chatter_features(np.cos(2 * np.pi * 35 * t), np.sin(2 * np.pi * 35 * t), 2000.0, 2100.0)
    >>> f["log_nonsync"] < -6
    True
    """
    x, y, tooth_hz = check_record(x, y, fs_hz, speed_rpm, n_teeth)
    X, Y = _sync(x, y, fs_hz, tooth_hz)
    n_per, m = X.shape
    tiny = 1e-300
    size = max(float(np.hypot(np.ptp(X), np.ptp(Y))), tiny)
    P = np.stack([X[:, 0], Y[:, 0]], axis=1)
    rms, p2 = _section_stats(P)
    RX, RY = _residual(X, detrend), _residual(Y, detrend)
    var_tot = max(float(np.var(X) + np.var(Y)), tiny)
    var_res = float(np.mean(RX**2) + np.mean(RY**2))
    rx, ry = RX.ravel(), RY.ravel()
    dvar = 0.5 * (np.mean(np.diff(rx) ** 2) + np.mean(np.diff(ry) ** 2))  # ~ noise variance (white)
    # coherent part: the residual above the white-noise estimate by more than 3 of its standard
    # errors (~ 2 dvar / sqrt(N) for N samples), so pure noise reads as no coherent motion
    coherent = max(var_res - dvar * (1.0 + 6.0 / np.sqrt(rx.size + ry.size)), 0.0)
    c1 = float((np.mean(rx[1:] * rx[:-1]) + np.mean(ry[1:] * ry[:-1])) / max(var_res, tiny))
    n2 = n_per // 2
    if n2 >= 2:
        X2 = X[: 2 * n2].reshape(n2, 2 * m).mean(axis=0) - np.tile(X.mean(axis=0), 2)
        Y2 = Y[: 2 * n2].reshape(n2, 2 * m).mean(axis=0) - np.tile(Y.mean(axis=0), 2)
        share = float((np.mean(X2**2) + np.mean(Y2**2)) / max(var_res, tiny))
    else:
        share = 0.0
    spec = np.abs(np.fft.rfft(rx * np.hanning(rx.size))) ** 2 + np.abs(np.fft.rfft(ry * np.hanning(ry.size))) ** 2
    f_over = np.fft.rfftfreq(rx.size, 1.0 / m)  # in units of the tooth frequency
    harm = np.abs(f_over - np.round(f_over)) > 1.5 / n_per
    sel = harm & (f_over > 0)
    k = int(np.argmax(np.where(sel, spec, 0.0))) if sel.any() else 0
    frac = float(f_over[k] - np.floor(f_over[k]))
    h = n_per // 2
    r1 = np.mean(RX[:h] ** 2) + np.mean(RY[:h] ** 2)
    r2 = np.mean(RX[h:] ** 2) + np.mean(RY[h:] ** 2)
    return {"log_spread": float(np.log10(max(rms / size, 1e-12))), "period_two_ratio": p2,
            "log_nonsync": float(np.log10(max(var_res / var_tot, 1e-12))),
            "log_coherent": float(np.log10(max(coherent / var_tot, 1e-12))),
            "residual_corr": c1, "period_two_share": share, "half_harmonic_offset": abs(frac - 0.5),
            "residual_growth": float(0.5 * np.log10(max(r2, tiny) / max(r1, tiny)))}


def feature_vector(feats: dict[str, float]) -> np.ndarray:
    """The features of :func:`chatter_features` as an array in :data:`FEATURE_NAMES` order."""
    return np.array([feats[k] for k in FEATURE_NAMES], float)


def signal_class(x, y, fs_hz: float, speed_rpm: float, n_teeth: int = 1, *, spread_threshold: float = 0.02,
                 period_two: float = 0.3, decay: float = 0.5, strong: float = 0.1) -> dict:
    """The class a *clean* record shows: stable, period two or quasi-periodic.

    Parameters
    ----------
    x, y : array_like of shape (n,)
        Noise-free displacements (m), e.g. the analysed part of a simulation.
    fs_hz, speed_rpm : float
        Sampling rate (Hz) and spindle speed (rpm).
    n_teeth : int
        Teeth.
    spread_threshold : float
        Once-per-tooth spread (-) at or below which the motion is tooth-periodic (the threshold
        of :func:`rotorlab.signal.indicators.once_per_rev_indicator`).
    period_two : float
        Period-two ratio of the section below which the chatter is period two.
    decay : float
        A non-synchronous part that shrinks by more than this factor over the record (log-linear
        fit of its rms per tooth period) is a decaying transient: stable ...
    strong : float
        ... unless its spread reaches ``strong`` (-): saturated fly-over chatter fluctuates, and a
        large non-synchronous motion is chatter whatever its trend.

    Returns
    -------
    dict
        ``label`` (one of :data:`SIGNAL_CLASSES`), ``code``, ``spread``, ``period_two_ratio``,
        ``decay_factor`` (fitted change of the section steps over the record, -).

    Examples
    --------
    >>> t = np.arange(0, 2, 1 / 2000)
    >>> sub = 0.3 * np.cos(np.pi * 35 * t + 0.3)  # half the tooth-passing frequency
    >>> signal_class(np.cos(2 * np.pi * 35 * t) + sub, np.sin(2 * np.pi * 35 * t), 2000.0, 2100.0)["label"]
    'period_two'
    """
    x, y, tooth_hz = check_record(x, y, fs_hz, speed_rpm, n_teeth)
    X, Y = _sync(x, y, fs_hz, tooth_hz)
    size = max(float(np.hypot(np.ptp(X), np.ptp(Y))), 1e-300)
    P = np.stack([X[:, 0], Y[:, 0]], axis=1)
    rms, p2 = _section_stats(P)
    spread = rms / size
    r = np.sqrt(np.mean((X - X.mean(axis=0)) ** 2 + (Y - Y.mean(axis=0)) ** 2, axis=1))  # per period
    k = np.arange(r.size)
    slope = float(np.polyfit(k, np.log(np.maximum(r, 1e-300)), 1)[0]) if r.size >= 3 else 0.0
    factor = float(np.exp(slope * r.size))
    if spread <= spread_threshold or (factor < decay and spread < strong):
        label = "stable"
    elif p2 < period_two:
        label = "period_two"
    else:
        label = "quasi_periodic"
    return {"label": label, "code": SIGNAL_CLASSES.index(label), "spread": float(spread),
            "period_two_ratio": p2, "decay_factor": factor}
