"""Coast-up spectrograms and the {healthy, crack, rub, crack + rub} rule (thesis 4.5.2, 4.6).

The thesis's "coasting up" is a run-up at constant acceleration (spin ``f(t) = a t``). Its
diagnosis rule, read from the STFT of the vertical response of the horizontal rotor:

* a breathing crack makes the 2X, 3X ... order lines appear **from zero time** (the weight
  opens and closes the crack at every revolution, whatever the speed);
* a rub makes them appear **offset from zero**, once the orbit reaches the stator (the
  dynamic amplitude exceeds the clearance beyond the static deflection);
* when both coexist, lines at an **obtuse angle** (frequency falling while the spin rises)
  appear besides the order lines.

Measured features (:func:`coastup_features`, names in :data:`FEATURE_NAMES`); ``r_k(t)`` is the
amplitude on the order line ``k f(t)`` over the frame's background (median amplitude of the
frame, dB): how far the line stands out of the image, as one reads a spectrogram, and robust
to measurement noise. Frames with ``f >= 3 / window + a window / 2`` only (``a`` the sweep rate: the
lines are then apart by more than the window's resolution and the sweep's smearing):

``early_2x_db``, ``early_3x_db``
    median ``r_2``, ``r_3`` over the early frames (the first ``early_ratio x f_crit`` of usable
    spin: the "zero-time" part of the lines, before the unbalance orbit reaches a realistic
    clearance).
``onset_2x_ratio``
    spin speed (over ``f_crit``) at which ``r_2`` first exceeds ``line_db`` in two
    consecutive frames (2.0 if never): ~ the start speed of the 2X line.
``resonance_harm_db``
    max over the frames with ``0.6 f_crit <= f <= 2 f_crit`` of ``max(r_2, r_3)``.
``harm_gain_db``
    ``resonance_harm_db`` minus the early level ``max(early_2x_db, early_3x_db)``: the rise of
    the harmonic lines after the start, the "offset" lines of a rub.
``n_orders``
    number of orders 4 ... 8 visible (``r_k > line_db``) in some frame of the resonance window.
``offline_db``
    largest amplitude off every order line ``k/2 x f`` (k = 1 ... 16, and away from 0 Hz), over
    the background, 95th percentile over the frames (dB).
``offline_slope``
    fraction of the off-line energy (above ``line_db``) that lies on ridges of falling
    frequency (obtuse lines): the frame-to-frame ridge slope is negative (-).

:class:`CoastupFaultClassifier` turns the rule into two learned thresholds (scikit-learn
estimator contract): *crack* if the early harmonic level exceeds ``crack_threshold_``,
*rub* if the harmonic gain after the start (or, for a cracked rotor, the off-line obtuse
energy) exceeds ``rub_threshold_`` -- each threshold fitted as the decision stump of best
balanced accuracy on the training set. :func:`make_coastup_dataset` simulates varied
rotors through the sweep engine.

Acceleration. The thesis does not state it. Its chapter-3 run-ups go 0 -> 60 Hz in 15 s
(4 Hz/s); :func:`infer_acceleration` converts its chapter-4 event times into the spin speeds
at which our model shows the same events (see the case study for the numbers).
"""

from __future__ import annotations

import copy
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from rotorlab.core.errors import ParameterError, message

__all__ = ["FEATURE_NAMES", "CLASSES", "coastup_features", "simulate_coastup",
           "CoastupFaultClassifier", "make_coastup_dataset", "confusion_matrix",
           "order_ratios", "infer_acceleration", "rise_interval", "whip_onset",
           "harmonic_interval"]

FEATURE_NAMES = ("early_2x_db", "early_3x_db", "onset_2x_ratio", "resonance_harm_db",
                 "harm_gain_db", "n_orders", "offline_db", "offline_slope")
CLASSES = ("healthy", "crack", "rub", "crack+rub")
_FLOOR_DB = -120.0


def simulate_coastup(cfg: Mapping[str, Any]):
    """Simulate a constant-acceleration coast-up of the configured chapter-4 rotor.

    ``cfg`` is a merged configuration of :mod:`rotorlab.diagnosis.sweep_points` (table
    ``[coastup]``: ``start_hz``, ``end_hz``, ``duration_s``, ``sample_rate_hz``, ``rtol``).

    Returns
    -------
    RunupResult
    """
    from rotorlab.diagnosis.sweep_points import build_setup, merge_config
    from rotorlab.rotor.runup import ChirpProfile, RunupSpec, simulate_runup

    cfg = merge_config(cfg) if "simulation" not in cfg else cfg
    setup, rub, crack = build_setup(cfg)
    cu = cfg["coastup"]
    g = bool(cfg["rotor"]["gravity"])
    spec = RunupSpec(profile=ChirpProfile(start_hz=cu["start_hz"], end_hz=cu["end_hz"],
                                          duration_s=cu["duration_s"]),
                     rtol=cu["rtol"], atol=1e-12, sample_rate_hz=cu["sample_rate_hz"],
                     gravity=g, initial_state="static" if g else "zero",
                     divergence_limit=cfg["simulation"]["divergence_limit"])
    return simulate_runup(setup.model, spec, rub=rub, crack=crack)


def _db(a, b):
    return 20.0 * np.log10(np.maximum(a, 1e-300) / np.maximum(b, 1e-300))


#: Dynamic range of the spectrogram image (dB): the background is never taken below the
#: image's maximum minus this (a noiseless simulation has a round-off background).
DYNAMIC_RANGE_DB = 100.0


def _floor(spec, window_s: float) -> np.ndarray:
    """Background level per frame: median amplitude above ``3 / window`` (signal unit)."""
    a = spec.data["amplitude"].values
    f = spec.data.frequency_hz.values
    med = np.median(a[f > 3.0 / window_s], axis=0)
    return np.maximum(med, a.max() * 10 ** (-DYNAMIC_RANGE_DB / 20))


def order_ratios(spec, orders=(1, 2, 3, 4, 5, 6, 7, 8)) -> dict[float, np.ndarray]:
    """``r_k(t)``: amplitude on the order line ``k x spin`` over the frame's background (dB)."""
    sp = spec.data.spin_speed_hz.values
    fl = _floor(spec, float(spec.data.attrs["window_s"]))
    return {float(k): np.clip(_db(spec.amplitude_at(k * sp), fl), _FLOOR_DB, None)
            for k in orders}


def coastup_features(result, *, station: str = "disk", direction: str = "v",
                     critical_hz: float = 22.5, window_s: float = 1.0, overlap: float = 0.75,
                     early_ratio: float = 0.15, line_db: float = 20.0,
                     snr_db: float | None = None, seed: int | None = 0) -> np.ndarray:
    """Order-line features of a coast-up (see the module notes): ndarray of shape (8,).

    Parameters
    ----------
    result : RunupResult
        A coast-up with a speed record (``spin_speed_hz``).
    station, direction : str
        Measured response (the thesis uses the vertical one).
    critical_hz : float
        First critical speed of the rotor (Hz), the scale of the speed windows.
    window_s, overlap : float
        STFT segment (s) and overlap (-).
    early_ratio : float
        Early frames: spin from the first usable speed ``f_min = 3 / window + a window / 2``
        (the 1X and 2X lines, smeared by the sweep rate ``a``, are apart) to
        ``f_min + early_ratio x critical_hz`` (-).
    line_db : float
        Level above the frame's background at which a line is visible (dB).
    snr_db : float, optional
        Add white measurement noise at this SNR first (dB).
    seed : int, optional
        Noise seed.
    """
    from rotorlab.signal.stft import add_noise, spectrogram

    x = result.signal(station, direction, detrend=False)
    if snr_db is not None:
        x = add_noise(x, float(snr_db), rng=seed)
    fs = result.sample_rate_hz
    spin = result.data.spin_speed_hz.values
    spec = spectrogram(x, fs, window_s=window_s, overlap=overlap, fmax_hz=fs / 2.0, spin_hz=spin,
                       db=False)
    sp = spec.data.spin_speed_hz.values
    tt = spec.data.time_s.values
    accel = float(np.median(np.abs(np.gradient(sp, tt)))) if sp.size > 1 else 0.0
    f_min = 3.0 / window_s + 0.5 * accel * window_s  # 1X, 2X lines (smeared by the sweep) apart
    valid = sp >= f_min
    if valid.sum() < 4:
        raise ParameterError(message("The coast-up", "at least 4 STFT frames with spin above "
                                     f"{f_min:g} Hz", int(valid.sum()),
                                     "lengthen the run or shorten the window."))
    r = order_ratios(spec)
    early = valid & (sp <= f_min + early_ratio * critical_hz)
    if early.sum() == 0:
        early = valid & (sp <= sp[valid].min() + 1e-9)
    res_w = valid & (sp >= 0.6 * critical_hz) & (sp <= 2.0 * critical_hz)
    if res_w.sum() == 0:
        res_w = valid
    e2 = float(np.median(r[2.0][early]))
    e3 = float(np.median(r[3.0][early]))
    above = (r[2.0] > line_db) & valid
    both = np.flatnonzero(above[:-1] & above[1:])
    onset = float(sp[both[0]] / critical_hz) if both.size else 2.0
    rh = float(np.max(np.maximum(r[2.0], r[3.0])[res_w]))
    gain = rh - max(e2, e3)
    high = np.array([r[float(k)] for k in range(4, 9)])  # orders 4..8 in the resonance window
    n_orders = int(np.sum(np.any(high[:, res_w] > line_db, axis=1)))
    # off-line energy and its slope
    a = spec.data["amplitude"].values
    f = spec.data.frequency_hz.values
    bw = 1.5 / window_s
    fl = _floor(spec, window_s)
    off_db = np.full(sp.size, _FLOOR_DB)
    ridge = np.full(sp.size, np.nan)
    for j in np.flatnonzero(valid):
        mask = f > 3.0 / window_s
        for k in range(1, 17):
            mask &= np.abs(f - 0.5 * k * sp[j]) > 2 * bw
        if np.any(mask):
            i = np.argmax(np.where(mask, a[:, j], 0.0))
            off_db[j] = _db(a[i, j], fl[j])
            ridge[j] = f[i]
    off95 = float(np.percentile(off_db[valid], 95))
    loud = valid & (off_db > line_db)
    dt = tt[1] - tt[0]
    slope = np.gradient(np.where(np.isfinite(ridge), ridge, 0.0), dt)
    consistent = loud & np.roll(loud, 1) & np.roll(loud, -1)
    w = np.where(consistent, 10 ** (off_db / 10), 0.0)
    neg = float(np.sum(w * (slope < -0.5 * accel)) / w.sum()) if w.sum() > 0 else 0.0
    return np.array([e2, e3, onset, rh, gain, float(n_orders), off95, neg])


class CoastupFaultClassifier:
    """{healthy, crack, rub, crack+rub} from coast-up features: the thesis rule, fitted.

    Crack: ``max(early_2x_db, early_3x_db) > crack_threshold_`` (lines from zero time).
    Rub: ``harm_gain_db > rub_threshold_`` (lines offset from zero) or, for a cracked rotor,
    ``offline_slope > slope_threshold`` (obtuse lines).

    Parameters
    ----------
    slope_threshold : float
        Off-line energy fraction on falling ridges counted as obtuse lines (-). Not fitted.
    use_obtuse : bool
        Use the obtuse-line evidence for crack + rub.

    Attributes
    ----------
    crack_threshold_ : float
        Fitted early-harmonic threshold (dB).
    rub_threshold_ : float
        Fitted harmonic-gain threshold (dB).
    classes_ : ndarray of str
        The class labels.
    """

    def __init__(self, slope_threshold: float = 0.5, use_obtuse: bool = False):
        self.slope_threshold = slope_threshold
        self.use_obtuse = use_obtuse

    @staticmethod
    def _stump(score: np.ndarray, positive: np.ndarray) -> float:
        """Threshold on ``score`` maximising the balanced accuracy of ``score > thr``."""
        s = np.sort(np.unique(score))
        cands = np.concatenate([[s[0] - 1.0], 0.5 * (s[1:] + s[:-1]), [s[-1] + 1.0]])
        best, thr = -1.0, cands[0]
        npos, nneg = max(positive.sum(), 1), max((~positive).sum(), 1)
        for c in cands:
            pred = score > c
            bacc = 0.5 * ((pred & positive).sum() / npos + (~pred & ~positive).sum() / nneg)
            if bacc > best + 1e-12:
                best, thr = bacc, c
        return float(thr)

    def _check_X(self, X) -> np.ndarray:
        X = np.asarray(X, float)
        if X.ndim != 2 or X.shape[1] != len(FEATURE_NAMES):
            raise ParameterError(message("The feature matrix X", f"shape (n, {len(FEATURE_NAMES)})"
                                         f" with columns {FEATURE_NAMES}", np.shape(X),
                                         "build it with coastup_features."))
        return X

    def fit(self, X, y):
        """Fit the two thresholds; returns self."""
        X = self._check_X(X)
        y = np.asarray(y).astype(str)
        bad = sorted(set(y) - set(CLASSES))
        if bad:
            raise ParameterError(message("The labels y", f"in {CLASSES}", bad, "fix the labels."))
        crack = np.isin(y, ["crack", "crack+rub"])
        rub = np.isin(y, ["rub", "crack+rub"])
        self.crack_threshold_ = self._stump(np.maximum(X[:, 0], X[:, 1]), crack)
        self.rub_threshold_ = self._stump(X[:, 4], rub)
        self.classes_ = np.array(CLASSES)
        return self

    def predict(self, X) -> np.ndarray:
        """Predicted class labels, ndarray of str of shape (n,)."""
        if not hasattr(self, "crack_threshold_"):
            raise ParameterError("CoastupFaultClassifier is not fitted. Fix: call fit(X, y) first.")
        X = self._check_X(X)
        crack = np.maximum(X[:, 0], X[:, 1]) > self.crack_threshold_
        rub = X[:, 4] > self.rub_threshold_
        if self.use_obtuse:
            rub |= crack & (X[:, 7] > self.slope_threshold)
        out = np.where(crack & rub, "crack+rub", np.where(crack, "crack",
                                                          np.where(rub, "rub", "healthy")))
        return out.astype(str)

    def score(self, X, y) -> float:
        """Accuracy (-)."""
        return float(np.mean(self.predict(X) == np.asarray(y).astype(str)))

    def get_params(self, deep: bool = True) -> dict:
        """Hyper-parameters (scikit-learn contract)."""
        return {"slope_threshold": self.slope_threshold, "use_obtuse": self.use_obtuse}

    def set_params(self, **params):
        """Set hyper-parameters; returns self."""
        for k, v in params.items():
            if k not in self.get_params():
                raise ParameterError(message("The parameter", f"one of {list(self.get_params())}",
                                             k, "check the spelling."))
            setattr(self, k, v)
        return self


def confusion_matrix(y_true, y_pred, labels=CLASSES) -> np.ndarray:
    """Counts ``C[i, j]`` of true class ``labels[i]`` predicted as ``labels[j]``."""
    yt = np.asarray(y_true).astype(str)
    yp = np.asarray(y_pred).astype(str)
    C = np.zeros((len(labels), len(labels)), int)
    for i, a in enumerate(labels):
        for j, b in enumerate(labels):
            C[i, j] = int(np.sum((yt == a) & (yp == b)))
    return C


def _sample_points(n: int, rng: np.random.Generator, ranges: Mapping[str, tuple]) -> list[dict]:
    pts = []
    for i in range(n):
        cls = CLASSES[i % 4]
        rub = cls in ("rub", "crack+rub")
        crack = cls in ("crack", "crack+rub")
        u = lambda key: float(rng.uniform(*ranges[key]))  # noqa: E731
        pts.append({"rotor.unbalance_me": u("unbalance_me"), "rotor.damping": u("damping"),
                    "rub.enabled": rub, "rub.clearance": u("clearance"),
                    "crack.depth_ratio": u("crack_depth") if crack else 0.0,
                    "coastup.snr_db": u("snr_db"), "coastup.seed": int(rng.integers(1 << 30)),
                    "point_id": f"{i}-{cls}"})
    return pts


def make_coastup_dataset(n: int, random_state=None, *, store_dir: str | Path | None = None,
                         base: Mapping[str, Any] | None = None, workers: int | None = 1,
                         ranges: Mapping[str, tuple] | None = None
                         ) -> tuple[np.ndarray, np.ndarray]:
    """Simulated coast-ups of varied horizontal rotors, balanced over :data:`CLASSES`.

    Every sample draws (uniformly) the unbalance (kg m), the damping (N s/m), the clearance
    beyond the static deflection (m, used when the class rubs), the crack depth (a/D, when the
    class is cracked) and the measurement SNR (dB); the class cycles through
    :data:`CLASSES`. The simulations run through :func:`rotorlab.sweep.run_sweep`
    (analysis ``"rub.coastup"``).

    Parameters
    ----------
    n : int
        Number of samples.
    random_state : int, Generator or None
        Seed.
    store_dir : str or Path, optional
        Sweep store (default: a temporary directory).
    base : dict, optional
        Configuration overrides (e.g. a shorter ``[coastup]``).
    workers : int, optional
        Sweep workers.
    ranges : dict, optional
        Sampling ranges ``{"unbalance_me": (lo, hi), "damping": ..., "clearance": ...,
        "crack_depth": ..., "snr_db": ...}``.

    Returns
    -------
    X : ndarray of shape (n, 8)
        Features (:data:`FEATURE_NAMES`).
    y : ndarray of str of shape (n,)
        Class labels.
    """
    import tempfile

    from rotorlab.diagnosis.sweep_points import DEFAULTS
    from rotorlab.sweep import Grid, run_sweep

    if not isinstance(n, int) or n < 1:
        raise ParameterError(message("The dataset size 'n'", "an integer >= 1", n, "use n=40."))
    rng = random_state if isinstance(random_state, np.random.Generator) else \
        np.random.default_rng(random_state)
    rg = {"unbalance_me": (2.5e-4, 6.5e-4), "damping": (150.0, 300.0),
          "clearance": (6e-6, 20e-6), "crack_depth": (0.2, 0.4), "snr_db": (20.0, 40.0),
          **(ranges or {})}
    pts = _sample_points(n, rng, rg)
    full = copy.deepcopy(DEFAULTS)
    full["rotor"]["gravity"] = True
    full["point_id"] = ""
    for tab, vals in (base or {}).items():
        full.setdefault(tab, {}).update(vals)
    grid = Grid.from_points(pts)
    store = store_dir if store_dir is not None else tempfile.mkdtemp(prefix="coastup-")
    res = run_sweep("rotorlab.diagnosis.coastup:_dataset_point", grid, store, base=full,
                    workers=workers, progress=False)
    ds = res.raise_for_failures("The coast-up simulations",
                                "check the configuration; the first error says which.").data
    X = np.asarray(ds["features"].values, float)
    y = np.array([p["point_id"].split("-", 1)[1] for p in pts])
    return X, y


def _dataset_point(config: Mapping[str, Any]) -> dict[str, Any]:
    """Sweep function of :func:`make_coastup_dataset` (drops the ``point_id`` tag)."""
    from rotorlab.diagnosis.sweep_points import coastup_point

    cfg = {k: v for k, v in config.items() if k != "point_id"}
    return coastup_point(cfg)


def infer_acceleration(events: Mapping[str, tuple[float, float]]) -> dict[str, float]:
    """Acceleration (Hz/s) implied by ``{event: (thesis_time_s, our_speed_hz)}``.

    For a coast-up from rest at constant acceleration ``a`` an event the thesis reports at time
    ``t`` and our model shows at spin ``f`` gives ``a = f / t``.

    Examples
    --------
    >>> infer_acceleration({"whip onset": (16.0, 64.0)})
    {'whip onset': 4.0}
    """
    return {k: float(f / t) for k, (t, f) in events.items()}


# -- event measurements on a coast-up (used to infer the thesis's acceleration) ------------
def rise_interval(result, *, station: str = "disk", direction: str = "v",
                  level: float = 0.5, window_s: float = 0.25,
                  until_s: float | None = None) -> tuple[float, float]:
    """Times (s) between which the vibration envelope exceeds ``level`` x its maximum.

    The envelope is the peak-to-peak half-amplitude in windows of ``window_s``; only the
    record before ``until_s`` (e.g. a whip onset) is used.
    """
    x = result.signal(station, direction, detrend=False)
    fs = result.sample_rate_hz
    if until_s is not None and np.isfinite(until_s):
        x = x[: max(int(until_s * fs), 2)]
    n = max(int(window_s * fs), 2)
    m = x.size // n
    env = 0.5 * np.ptp(x[: m * n].reshape(m, n), axis=1)
    t = (np.arange(m) + 0.5) * n / fs
    on = np.flatnonzero(env >= level * env.max())
    return float(t[on[0]]), float(t[on[-1]])


def whip_onset(result, *, station: str = "disk", window_s: float = 0.5,
               min_offset_hz: float = 5.0) -> tuple[float, float]:
    """Time (s) from which the dominant whirl component stays off the 1X line, and its
    frequency (Hz, negative = backward); ``(nan, nan)`` if it never does.

    The whirl direction comes from the two-sided spectrum of ``z = u + i v`` in each window.
    """
    d = result.data["displacement"].sel(station=station).values
    z = d[:, 0] + 1j * d[:, 1]
    fs = result.sample_rate_hz
    spin = result.data.spin_speed_hz.values
    n = max(int(window_s * fs), 8)
    m = z.size // n
    f = np.fft.fftshift(np.fft.fftfreq(n, 1.0 / fs))
    w = np.hanning(n)
    off = np.zeros(m, bool)
    fdom = np.zeros(m)
    for j in range(m):
        seg = z[j * n:(j + 1) * n]
        a = np.abs(np.fft.fftshift(np.fft.fft((seg - seg.mean()) * w)))
        fdom[j] = f[np.argmax(a)]
        off[j] = abs(fdom[j] - spin[j * n + n // 2]) > min_offset_hz
    # first window after which all windows are off the 1X line
    stays = np.flatnonzero(np.logical_and.accumulate(off[::-1])[::-1])
    if stays.size == 0:
        return float("nan"), float("nan")
    j0 = int(stays[0])
    return float(j0 * n / fs), float(np.median(fdom[j0:]))


def harmonic_interval(result, *, window_s: float = 1.0, line_db: float = 20.0,
                      snr_db: float = 40.0, seed: int = 0) -> tuple[float, float]:
    """First and last STFT time (s) at which the 2X or 3X line of the vertical response is
    visible (``line_db`` above the background, after adding measurement noise at ``snr_db``:
    a noiseless simulation shows every round-off line); ``(nan, nan)`` if never."""
    from rotorlab.signal.stft import add_noise, spectrogram

    x = add_noise(result.signal("disk", "v", detrend=False), snr_db, rng=seed)
    spec = spectrogram(x, result.sample_rate_hz, window_s=window_s, overlap=0.75,
                       spin_hz=result.data.spin_speed_hz.values, db=False)
    sp = spec.data.spin_speed_hz.values
    tt = spec.data.time_s.values
    accel = float(np.median(np.abs(np.gradient(sp, tt))))
    valid = sp >= 3.0 / window_s + 0.5 * accel * window_s
    r = order_ratios(spec, orders=(2, 3))
    vis = valid & ((r[2.0] > line_db) | (r[3.0] > line_db))
    if not vis.any():
        return float("nan"), float("nan")
    idx = np.flatnonzero(vis)
    return float(tt[idx[0]]), float(tt[idx[-1]])
