"""Simulated chatter records: labels, features and images for classifiers (thesis 9.7, Figure 9.18).

Each point (speed, depth and, for the independent test set, its own jittered structure) is
simulated with the fly-over model (:func:`rotorlab.machining.milling_sim.simulate_milling`,
2 s at 20 kHz). The analysed window is the last ``window_s`` (1 s by default, after the
start-up transient):

- ``label``: the class the clean simulated signal shows (:func:`rotorlab.ml.features.signal_class`:
  0 stable, 1 period two, 2 quasi-periodic) -- what the classifiers learn;
- ``floquet``: the linear Floquet type next to it (:func:`~rotorlab.machining.milling_sim.
  floquet_label`: 0 stable, 1 period doubling, 2 Hopf; optional, it costs more than the simulation);
- ``features``: :func:`rotorlab.ml.features.chatter_features` of the *measured* channels: x and
  y resampled at ``fs_hz`` (2 kHz, thesis) with white noise at ``snr_db`` (20 dB) on each;
- ``stft`` / ``locus`` images (optional): the spectrogram of the measured x
  (:func:`rotorlab.signal.indicators.stft_image`) and the noisy tool locus at 100 samples per
  revolution with its once-per-revolution points (:func:`~rotorlab.signal.indicators.locus_image`).

Points run in-process on ``workers`` threads (the compiled kernel releases the GIL); with a
``store_dir`` they go through the resumable sweep engine (:func:`rotorlab.sweep.run_sweep`)
instead. Every point has its own noise seed drawn from ``random_state``.
:func:`independent_points` draws the independent test set: uniform random speeds and depths
with natural frequency, damping and both cutting coefficients jittered (+-5 % by default).
"""

from __future__ import annotations

import tempfile
from typing import Any

import numpy as np

from rotorlab.core.errors import ParameterError, message

__all__ = ["THESIS_DEPTHS_M", "THESIS_SPEEDS_RPM", "simulate_point", "simulate_dataset", "grid_points",
           "independent_points", "dataset_arrays", "make_chatter_dataset", "IMAGES", "INPUT_DEFAULTS"]

#: The thesis training grid (Figure 9.18): 12 depths (m) x 20 speeds (rpm).
THESIS_DEPTHS_M = tuple(np.round(np.linspace(0.5e-3, 4e-3, 12), 12))
THESIS_SPEEDS_RPM = tuple(np.round(np.linspace(1500.0, 2800.0, 20), 9))
#: Image kinds.
IMAGES = ("stft", "locus")
#: Measurement settings of the data set (and of a saved model's input).
INPUT_DEFAULTS = {"fs_hz": 2000.0, "window_s": 1.0, "snr_db": 20.0, "size": 32, "locus_per_rev": 100}


def _measure(t, xs, ys, fs_hz, window_s, snr_db, rng):
    """Clean and noisy (x, y) at ``fs_hz`` over the last ``window_s`` of a simulated record."""
    from rotorlab.signal.stft import add_noise

    n = int(np.floor(window_s * fs_hz + 1e-9))
    tt = float(t[-1]) - window_s + np.arange(n) / fs_hz
    x, y = np.interp(tt, t, xs), np.interp(tt, t, ys)
    if snr_db is None:
        return x, y, x, y
    return x, y, add_noise(x, snr_db, rng), add_noise(y, snr_db, rng)


def simulate_point(config: dict[str, Any]) -> dict[str, Any]:
    """Simulate one point; its labels, features and (optionally) images.

    ``config`` keys: ``speed_rpm``, ``depth_m``, ``seed`` (int), ``spec`` (MillingSpec or its
    dict), ``duration_s``, ``window_s``, ``snr_db`` (None: no noise), ``fs_hz``, ``size``
    (pixels), ``locus_per_rev``, ``feed_per_tooth_m``, ``images`` (bool), ``floquet`` (bool).

    Returns
    -------
    dict
        ``label`` (signal class code), ``floquet`` (Floquet code, -1 if not computed),
        ``modulus`` (|mu|, NaN if not computed), ``peak_to_peak_um``, ``spread`` (clean),
        ``features`` (vector in :data:`rotorlab.ml.features.FEATURE_NAMES` order), and with
        ``images`` ``stft`` (size, size) and ``locus`` (2, size, size).
    """
    from rotorlab.machining.milling_sim import LABELS, MillingRun, floquet_label
    from rotorlab.machining.spec import MillingSpec
    from rotorlab.ml.features import chatter_features, feature_vector, signal_class
    from rotorlab.signal.stft import add_noise

    spec = config["spec"]
    spec = spec if isinstance(spec, MillingSpec) else MillingSpec.from_dict(dict(spec))
    n, w = float(config["speed_rpm"]), float(config["depth_m"])
    rng = np.random.default_rng(int(config["seed"]))
    dur = float(config["duration_s"])
    run = MillingRun(spec, n, dur, fs_hz=float(config.get("sim_fs_hz", 20000.0)),
                     feed_per_tooth_m=float(config["feed_per_tooth_m"]))
    run.advance(dur, n, w)
    t, xa, ya = run.arrays()
    fs, win = float(config["fs_hz"]), float(config["window_s"])
    snr = config.get("snr_db")
    xc, yc, xm, ym = _measure(t, xa, ya, fs, win, snr, rng)
    sc = signal_class(xc, yc, fs, n, spec.n_teeth)
    out = {"label": float(sc["code"]), "spread": sc["spread"], "peak_to_peak_um": 1e6 * float(np.ptp(xc)),
           "features": feature_vector(chatter_features(xm, ym, fs, n, spec.n_teeth)),
           "floquet": -1.0, "modulus": float("nan")}
    if config.get("floquet", True):
        lab = floquet_label(spec, n, w)
        out["floquet"], out["modulus"] = float(LABELS.index(lab["label"])), float(lab["modulus"])
    if config.get("images", False):
        from rotorlab.signal.indicators import locus_image, stft_image

        size = int(config["size"])
        k = int(config["locus_per_rev"])
        per_rev = run.steps_per_rev
        n_rev = int(np.floor(win * n / 60.0))
        idx = np.arange(xa.size - 1 - n_rev * per_rev, xa.size, per_rev // k)
        xl, yl = xa[idx], ya[idx]
        if snr is not None:
            xl, yl = add_noise(xl, float(snr), rng), add_noise(yl, float(snr), rng)
        out["stft"] = stft_image(xm, fs, size=size, window_s=0.2, overlap=0.8).astype(np.float64)
        out["locus"] = locus_image(xl, yl, xl[::k], yl[::k], size=size).astype(np.float64)
    return out


def grid_points(depths_m, speeds_rpm, random_state: int = 0) -> list[dict]:
    """Grid points (every speed at every depth) with their own noise seeds."""
    depths = [float(d) for d in depths_m]
    speeds = [float(s) for s in speeds_rpm]
    if not depths or not speeds or min(depths) < 0 or min(speeds) <= 0:
        raise ParameterError(message("The dataset grid", "non-empty depths >= 0 (m) and speeds > 0 (rpm)",
                                     (depths[:3], speeds[:3]), "give e.g. depths 0.5-4 mm, speeds 1500-2800 rpm."))
    seeds = np.random.SeedSequence(int(random_state)).generate_state(len(depths) * len(speeds))
    return [{"speed_rpm": s, "depth_m": d, "seed": int(seeds[i * len(speeds) + j])}
            for i, d in enumerate(depths) for j, s in enumerate(speeds)]


def independent_points(n_points: int, *, spec=None, speed_range_rpm=(1500.0, 2800.0),
                       depth_range_m=(0.5e-3, 4e-3), jitter: float = 0.05, random_state: int = 1) -> list[dict]:
    """An independent test set: random speeds/depths, each with its own jittered structure.

    Parameters
    ----------
    n_points : int
        Points.
    spec : MillingSpec, optional
        The nominal process (default: the chapter-9 case).
    speed_range_rpm, depth_range_m : (float, float)
        Uniform ranges (rpm, m).
    jitter : float
        Natural frequency, damping ratio, ``kt`` and ``kn`` are each multiplied by an
        independent ``1 + U(-jitter, jitter)`` (-).
    random_state : int
        Seed (use another one than the training set's).

    Returns
    -------
    list of dict
        ``speed_rpm``, ``depth_m``, ``seed`` and ``spec`` (the jittered MillingSpec) per point.
    """
    from rotorlab.machining.spec import MillingSpec

    base = MillingSpec() if spec is None else spec
    if int(n_points) != n_points or n_points < 1 or not 0 <= jitter < 0.5:
        raise ParameterError(message("The independent set", "n_points >= 1 and jitter in [0, 0.5)",
                                     (n_points, jitter), "use e.g. 120 points, jitter 0.05."))
    rng = np.random.default_rng(int(random_state))
    pts = []
    d = base.to_dict()
    for _ in range(int(n_points)):
        j = 1 + rng.uniform(-jitter, jitter, 4)
        sd = dict(d, frequency_hz=base.frequency_hz * j[0], damping_ratio=base.damping_ratio * j[1],
                  kt=base.kt * j[2], kn=base.kn * j[3])
        pts.append({"speed_rpm": float(rng.uniform(*speed_range_rpm)), "depth_m": float(rng.uniform(*depth_range_m)),
                    "seed": int(rng.integers(0, 2**31 - 1)), "spec": MillingSpec.from_dict(sd),
                    "jitter": j.tolist()})
    return pts


def _assemble(points, results):
    import xarray as xr

    from rotorlab.ml.features import FEATURE_NAMES

    n = len(points)
    data = {k: (("point",), np.array([r[k] for r in results], float))
            for k in ("label", "floquet", "modulus", "peak_to_peak_um", "spread")}
    data["features"] = (("point", "feature"), np.stack([r["features"] for r in results]))
    for kind in IMAGES:
        if kind in results[0]:
            a = np.stack([r[kind] for r in results]).astype(np.float32)
            dims = ("point", "row", "col") if a.ndim == 3 else ("point", "channel", "row", "col")
            data[kind] = (dims, a)
    coords = {"speed_rpm": (("point",), np.array([p["speed_rpm"] for p in points], float)),
              "depth_m": (("point",), np.array([p["depth_m"] for p in points], float)),
              "point": np.arange(n), "feature": list(FEATURE_NAMES)}
    return xr.Dataset(data, coords=coords)


def simulate_dataset(depths_m=THESIS_DEPTHS_M, speeds_rpm=THESIS_SPEEDS_RPM, *, points=None, spec=None,
                     duration_s: float = 2.0, window_s: float = 1.0, snr_db: float | None = 20.0,
                     size: int = 32, fs_hz: float = 2000.0, locus_per_rev: int = 100,
                     feed_per_tooth_m: float = 1e-4, random_state: int = 0, images: bool = True,
                     floquet: bool = True, sim_fs_hz: float = 20000.0, store_dir=None, workers: int = 2,
                     **legacy):
    """Simulate a grid (or given ``points``); an xarray Dataset over ``point``.

    Parameters
    ----------
    depths_m, speeds_rpm : sequence of float
        Grid depths (m) and speeds (rpm), when ``points`` is not given.
    points : list of dict, optional
        Explicit points (``speed_rpm``, ``depth_m``, ``seed``, optional ``spec``), e.g. from
        :func:`independent_points`.
    spec : MillingSpec, optional
        The process of points without their own (default: the chapter 9 case).
    duration_s, window_s : float
        Simulated time and the analysed last part (s).
    snr_db : float or None
        Measurement noise (dB) on each measured channel; None for clean signals.
    size : int
        Image side (pixels).
    fs_hz : float
        Sample rate of the measured channels (Hz).
    locus_per_rev : int
        Locus samples per revolution (must divide the simulation's steps per revolution).
    feed_per_tooth_m : float
        Feed per tooth (m).
    random_state : int
        Seed of the per-point noise seeds (grid).
    images, floquet : bool
        Make the images / compute the Floquet type.
    sim_fs_hz : float
        Integration rate of the simulations (Hz).
    store_dir : path, optional
        Run through the resumable sweep engine with this store (grid points only).
    workers : int
        Threads (or sweep worker processes with ``store_dir``).

    Returns
    -------
    xarray.Dataset
        ``label``, ``floquet``, ``modulus``, ``peak_to_peak_um``, ``spread``, ``features``
        (point, feature) and the images, with coordinates ``speed_rpm``, ``depth_m``.
    """
    from rotorlab.machining.spec import MillingSpec

    if "transient_s" in legacy:  # the analysed part used to be everything after transient_s
        window_s = float(duration_s) - float(legacy.pop("transient_s"))
    if "stft_fs_hz" in legacy:
        fs_hz = float(legacy.pop("stft_fs_hz"))
    if legacy:
        raise ParameterError(message("simulate_dataset", "known keyword arguments", sorted(legacy),
                                     "see the docstring (window_s replaces transient_s, fs_hz replaces stft_fs_hz)."))
    if spec is None:
        spec = MillingSpec()
    if not 0 < window_s <= duration_s - 0.2:
        raise ParameterError(message("The 'window_s'", f"in (0, duration_s - 0.2 = {duration_s - 0.2:g}] s",
                                     window_s, "use 1 s of a 2 s simulation."))
    pts = grid_points(depths_m, speeds_rpm, random_state) if points is None else list(points)
    base = {"duration_s": float(duration_s), "window_s": float(window_s),
            "snr_db": None if snr_db is None else float(snr_db), "size": int(size), "fs_hz": float(fs_hz),
            "locus_per_rev": int(locus_per_rev), "feed_per_tooth_m": float(feed_per_tooth_m),
            "images": bool(images), "floquet": bool(floquet), "sim_fs_hz": float(sim_fs_hz)}
    if store_dir is not None:
        return _sweep(pts, dict(base, spec=spec.to_dict(), speed_rpm=0.0, depth_m=0.0, seed=0),
                      store_dir, workers)
    cfgs = [dict(base, spec=p.get("spec", spec), speed_rpm=p["speed_rpm"], depth_m=p["depth_m"], seed=p["seed"])
            for p in pts]
    from rotorlab.machining.milling_sim import simulate_milling

    simulate_milling(spec, 2000.0, 1e-3, duration_s=0.05)  # compile once, outside the threads
    if workers > 1 and len(cfgs) > 1:
        from concurrent.futures import ThreadPoolExecutor

        with ThreadPoolExecutor(int(workers)) as ex:
            results = list(ex.map(simulate_point, cfgs))
    else:
        results = [simulate_point(c) for c in cfgs]
    return _assemble(pts, results)


def _sweep(pts, base, store_dir, workers):
    from rotorlab.sweep import Grid, run_sweep

    if any("spec" in p for p in pts):
        raise ParameterError(message("The sweep-engine data set", "grid points without their own spec",
                                     "points with a jittered spec", "leave store_dir=None for such points."))
    grid = Grid.from_points([{k: p[k] for k in ("speed_rpm", "depth_m", "seed")} for p in pts])
    tmp = None
    if store_dir is None:
        tmp = tempfile.TemporaryDirectory(prefix="rotorlab_chatter_")
        store_dir = tmp.name
    try:
        res = run_sweep("rotorlab.ml.chatter_dataset:simulate_point", grid, store_dir, base=base,
                        workers=workers, progress=False)
        ds = res.raise_for_failures("The chatter dataset sweep", "check the process parameters.").data.load()
    finally:
        if tmp is not None:
            tmp.cleanup()
    return ds


def dataset_arrays(ds, image: str = "locus"):
    """``(X, y, speed_rpm, depth_m)`` from :func:`simulate_dataset` output.

    ``X`` has shape ``(n, C, size, size)`` (C = 1 for "stft", 2 for "locus") or, for
    ``image="features"``, ``(n, n_features)``; ``y`` the signal-class codes.
    """
    if image not in IMAGES + ("features",):
        raise ParameterError(message("The 'image'", f"one of {IMAGES + ('features',)}", image,
                                     "use 'locus', 'stft' or 'features'."))
    if image not in ds:
        raise ParameterError(message(f"The data set's '{image}'", "present", "absent",
                                     "simulate it with images=True."))
    n = ds.sizes["point"]
    X = np.asarray(ds[image].values, np.float32)
    if image != "features":
        X = X.reshape(n, -1, X.shape[-2], X.shape[-1])
    y = np.asarray(ds["label"].values, float).reshape(n).astype(int)
    sp = np.asarray(ds["speed_rpm"].values, float).reshape(n)
    dp = np.asarray(ds["depth_m"].values, float).reshape(n)
    return X, y, sp, dp


def make_chatter_dataset(image: str = "locus", *, depths_m=THESIS_DEPTHS_M, speeds_rpm=THESIS_SPEEDS_RPM,
                         random_state: int = 0, **kwargs):
    """Simulated chatter inputs and signal-class labels ``(X, y)``.

    Parameters
    ----------
    image : {"locus", "stft", "features"}
        Input kind.
    depths_m, speeds_rpm : sequence of float
        The grid (m, rpm).
    random_state : int
        Noise seeds.
    **kwargs
        Passed to :func:`simulate_dataset` (``snr_db``, ``size``, ``duration_s``, ``workers``...).

    Returns
    -------
    X : ndarray, float32
    y : ndarray of shape (n_points,), int (0 stable, 1 period two, 2 quasi-periodic)

    Examples
    --------
    >>> X, y = make_chatter_dataset("stft", depths_m=[1e-3], speeds_rpm=[2125.0], duration_s=0.8,
    ...                             window_s=0.5, size=16, workers=1, floquet=False)
    >>> X.shape, y.tolist()
    ((1, 1, 16, 16), [0])
    """
    ds = simulate_dataset(depths_m, speeds_rpm, random_state=random_state,
                          images=image != "features", **kwargs)
    X, y, _, _ = dataset_arrays(ds, image)
    return X, y
