"""Simulated chatter images for a classifier (thesis section 9.7, Figure 9.18).

Each point of a depth x speed grid (12 depths 0.5-4 mm x 20 speeds 1500-2800 rpm in the
thesis) is simulated with the fly-over model (:func:`rotorlab.machining.milling_sim.simulate_milling`,
2 s), white noise at a given SNR (20 dB) is added to both displacement channels, and two images
are made from the steady part (after 0.6 s):

- ``stft``: the spectrogram of the feed displacement sampled at 2 kHz
  (:func:`rotorlab.signal.indicators.stft_image`);
- ``locus``: the tool locus sampled 100 times per revolution and its once-per-revolution points
  (:func:`rotorlab.signal.indicators.locus_image`, two channels).

The label is the Floquet class of the point (:func:`rotorlab.machining.milling_sim.floquet_label`:
0 stable, 1 period doubling, 2 Hopf). Points run through the sweep engine
(:func:`rotorlab.sweep.run_sweep`) with a resumable store; each point gets its own noise seed
drawn from ``random_state``.
"""

from __future__ import annotations

import tempfile
from typing import Any

import numpy as np

from rotorlab.core.errors import ParameterError, message

__all__ = ["THESIS_DEPTHS_M", "THESIS_SPEEDS_RPM", "simulate_point", "simulate_dataset",
           "dataset_arrays", "make_chatter_dataset", "IMAGES"]

#: The thesis training grid (Figure 9.18): 12 depths (m) x 20 speeds (rpm).
THESIS_DEPTHS_M = tuple(np.round(np.linspace(0.5e-3, 4e-3, 12), 12))
THESIS_SPEEDS_RPM = tuple(np.round(np.linspace(1500.0, 2800.0, 20), 9))
#: Image kinds.
IMAGES = ("stft", "locus")


def simulate_point(config: dict[str, Any]) -> dict[str, Any]:
    """Sweep-engine entry: simulate one point and return its label and images.

    ``config`` keys: ``speed_rpm``, ``depth_m``, ``seed`` (int), ``spec`` (MillingSpec dict),
    ``duration_s``, ``transient_s``, ``snr_db`` (None: no noise), ``size`` (pixels),
    ``stft_fs_hz``, ``locus_per_rev``, ``feed_per_tooth_m``.

    Returns
    -------
    dict
        ``label`` (class code), ``modulus`` (|mu|), ``peak_to_peak_um``, ``verdict`` (code of
        the once-per-revolution verdict), ``stft`` (size, size), ``locus`` (2, size, size).
    """
    from rotorlab.machining.milling_sim import LABELS, floquet_label, simulate_milling
    from rotorlab.machining.spec import MillingSpec
    from rotorlab.signal.indicators import locus_image, stft_image
    from rotorlab.signal.stft import add_noise

    spec = MillingSpec.from_dict(dict(config["spec"]))
    n, w = float(config["speed_rpm"]), float(config["depth_m"])
    rng = np.random.default_rng(int(config["seed"]))
    sim = simulate_milling(spec, n, w, feed_per_tooth_m=float(config["feed_per_tooth_m"]),
                           duration_s=float(config["duration_s"]))
    lab = floquet_label(spec, n, w)
    summ = sim.summary()
    snr = config.get("snr_db")
    t0 = float(config["transient_s"])
    size = int(config["size"])
    _, xs2k, _ = sim.sampled(float(config["stft_fs_hz"]), start_s=t0)
    rev_hz = n / 60.0
    x_all, y_all = sim.data["x"].values, sim.data["y"].values
    per_rev = int(sim.data.attrs["steps_per_tooth"]) * spec.n_teeth
    k = int(config["locus_per_rev"])
    i0 = int(np.ceil(t0 * rev_hz)) * per_rev
    idx = np.arange(i0, x_all.size, per_rev // k)
    xl, yl = x_all[idx], y_all[idx]
    if snr is not None:
        xs2k = add_noise(xs2k, float(snr), rng)
        xl = add_noise(xl, float(snr), rng)
        yl = add_noise(yl, float(snr), rng)
    img_stft = stft_image(xs2k, float(config["stft_fs_hz"]), size=size, window_s=0.2, overlap=0.8,
                          fmax=float(config["stft_fs_hz"]) / 2)
    img_locus = locus_image(xl, yl, xl[::k], yl[::k], size=size)
    return {"label": float(LABELS.index(lab["label"])), "modulus": lab["modulus"],
            "peak_to_peak_um": summ["peak_to_peak_x_um"],
            "verdict": float(LABELS.index(summ["verdict"])),
            "stft": img_stft.astype(np.float64), "locus": img_locus.astype(np.float64)}


def _grid_points(depths, speeds, random_state):
    seeds = np.random.SeedSequence(int(random_state)).generate_state(len(depths) * len(speeds))
    pts = []
    i = 0
    for d in depths:
        for s in speeds:
            pts.append({"speed_rpm": float(s), "depth_m": float(d), "seed": int(seeds[i])})
            i += 1
    return pts


def simulate_dataset(depths_m=THESIS_DEPTHS_M, speeds_rpm=THESIS_SPEEDS_RPM, *, spec=None,
                     duration_s: float = 2.0, transient_s: float = 0.6, snr_db: float | None = 20.0,
                     size: int = 64, stft_fs_hz: float = 2000.0, locus_per_rev: int = 100,
                     feed_per_tooth_m: float = 1e-4, random_state: int = 0, store_dir=None,
                     workers: int = 2):
    """Simulate the whole grid through the sweep engine; an xarray Dataset over ``point``.

    Parameters
    ----------
    depths_m : sequence of float
        Axial depths (m).
    speeds_rpm : sequence of float
        Spindle speeds (rpm).
    spec : MillingSpec, optional
        The process (default: the chapter 9 case).
    duration_s, transient_s : float
        Simulated time and the discarded start (s).
    snr_db : float or None
        Measurement noise (dB); None for clean signals.
    size : int
        Image side (pixels).
    stft_fs_hz : float
        Sample rate of the STFT channel (Hz).
    locus_per_rev : int
        Locus samples per revolution (must divide the simulation's steps per revolution).
    feed_per_tooth_m : float
        Feed per tooth (m).
    random_state : int
        Seed of the per-point noise seeds.
    store_dir : path, optional
        Sweep store (resumable); default a temporary directory.
    workers : int
        Sweep worker processes.

    Returns
    -------
    xarray.Dataset
        ``label``, ``modulus``, ``peak_to_peak_um``, ``verdict``, ``stft`` and ``locus`` images
        per point with coordinates ``speed_rpm``, ``depth_m``.
    """
    from rotorlab.machining.spec import MillingSpec
    from rotorlab.sweep import Grid, run_sweep

    if spec is None:
        spec = MillingSpec()
    depths = [float(d) for d in depths_m]
    speeds = [float(s) for s in speeds_rpm]
    if not depths or not speeds or min(depths) < 0 or min(speeds) <= 0:
        raise ParameterError(message("The dataset grid", "non-empty depths >= 0 (m) and speeds > 0 (rpm)",
                                     (depths[:3], speeds[:3]), "give e.g. depths 0.5-4 mm, speeds 1500-2800 rpm."))
    if not 0 <= transient_s < duration_s:
        raise ParameterError(message("The 'transient_s'", f"in [0, duration_s = {duration_s})", transient_s,
                                     "use 0.6 s for a 2 s simulation."))
    base = {"speed_rpm": 0.0, "depth_m": 0.0, "seed": 0, "spec": spec.to_dict(),
            "duration_s": float(duration_s), "transient_s": float(transient_s),
            "snr_db": None if snr_db is None else float(snr_db), "size": int(size),
            "stft_fs_hz": float(stft_fs_hz), "locus_per_rev": int(locus_per_rev),
            "feed_per_tooth_m": float(feed_per_tooth_m)}
    grid = Grid.from_points(_grid_points(depths, speeds, random_state))
    tmp = None
    if store_dir is None:
        tmp = tempfile.TemporaryDirectory(prefix="rotorlab_chatter_")
        store_dir = tmp.name
    try:
        res = run_sweep("rotorlab.ml.chatter_dataset:simulate_point", grid, store_dir, base=base,
                        workers=workers, progress=False)
        ds = res.raise_for_failures("The chatter dataset sweep",
                                    "check the process parameters.").data.load()
    finally:
        if tmp is not None:
            tmp.cleanup()
    return ds


def dataset_arrays(ds, image: str = "locus"):
    """``(X, y, speed_rpm, depth_m)`` from :func:`simulate_dataset` output.

    ``X`` has shape ``(n, C, size, size)`` (C = 1 for "stft", 2 for "locus"), ``y`` integer codes.
    """
    if image not in IMAGES:
        raise ParameterError(message("The 'image'", f"one of {IMAGES}", image, "use 'locus' or 'stft'."))
    X = np.asarray(ds[image].values, np.float32)
    n = ds.sizes["point"]
    X = X.reshape(n, -1, X.shape[-2], X.shape[-1])
    y = np.asarray(ds["label"].values, float).reshape(n).astype(int)
    sp = np.asarray(ds["speed_rpm"].values, float).reshape(n)
    dp = np.asarray(ds["depth_m"].values, float).reshape(n)
    return X, y, sp, dp


def make_chatter_dataset(image: str = "locus", *, depths_m=THESIS_DEPTHS_M, speeds_rpm=THESIS_SPEEDS_RPM,
                         random_state: int = 0, **kwargs):
    """Simulated chatter images and Floquet labels ``(X, y)``.

    Parameters
    ----------
    image : {"locus", "stft"}
        Image kind.
    depths_m, speeds_rpm : sequence of float
        The grid (m, rpm).
    random_state : int
        Noise seeds.
    **kwargs
        Passed to :func:`simulate_dataset` (``snr_db``, ``size``, ``duration_s``, ``workers``...).

    Returns
    -------
    X : ndarray of shape (n_points, C, size, size), float32
    y : ndarray of shape (n_points,), int (0 stable, 1 period doubling, 2 Hopf)

    Examples
    --------
    >>> X, y = make_chatter_dataset("stft", depths_m=[1e-3], speeds_rpm=[2125.0], duration_s=0.8,
    ...                             transient_s=0.2, size=16, workers=1)
    >>> X.shape, y.tolist()
    ((1, 1, 16, 16), [0])
    """
    if image not in IMAGES:
        raise ParameterError(message("The 'image'", f"one of {IMAGES}", image, "use 'locus' or 'stft'."))
    ds = simulate_dataset(depths_m, speeds_rpm, random_state=random_state, **kwargs)
    X, y, _, _ = dataset_arrays(ds, image)
    return X, y
