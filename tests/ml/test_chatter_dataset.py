"""Chatter dataset (rotorlab.ml.chatter_dataset): labels, features, images, reproducibility.

References: the Floquet class of each point (rotorlab.machining.milling_sim.floquet_label, an
independent computation from the simulation: far from the boundary the signal class agrees on
stable vs chatter), the seed contract of random_state, and the jitter bounds.
"""

import numpy as np
import pytest

from rotorlab.core.errors import ParameterError
from rotorlab.machining.milling_sim import floquet_label
from rotorlab.machining.spec import MillingSpec
from rotorlab.ml.chatter_dataset import (
    dataset_arrays,
    independent_points,
    make_chatter_dataset,
    simulate_dataset,
)

KW = {"duration_s": 1.2, "window_s": 0.8, "size": 24, "workers": 1}


def test_dataset_labels_images_and_seeds():
    depths, speeds = [1e-3, 4e-3], [2125.0, 2225.0]
    ds = simulate_dataset(depths, speeds, random_state=5, **KW)
    X, y, sp, dp = dataset_arrays(ds, "locus")
    assert X.shape == (4, 2, 24, 24) and y.shape == (4,)
    fq = ds["floquet"].values.astype(int)
    for f, s, d in zip(fq, sp, dp, strict=True):
        lab = floquet_label(MillingSpec(), s, d)
        assert ["stable", "period_doubling", "hopf"][f] == lab["label"]
    # 2125 rpm / 1 mm is deep inside the stable zone, 2225 rpm / 4 mm deep in chatter (|mu| > 1.1)
    by = {(s, d): c for s, d, c in zip(sp, dp, y, strict=True)}
    assert by[(2125.0, 1e-3)] == 0 and by[(2225.0, 4e-3)] > 0
    Xs, _, _, _ = dataset_arrays(ds, "stft")
    assert Xs.shape == (4, 1, 24, 24) and 0 <= Xs.min() and Xs.max() <= 1 + 1e-6
    F, _, _, _ = dataset_arrays(ds, "features")
    assert F.shape == (4, ds.sizes["feature"]) and np.all(np.isfinite(F))
    X2, y2 = make_chatter_dataset("locus", depths_m=depths, speeds_rpm=speeds, random_state=5, floquet=False, **KW)
    X3, y3 = make_chatter_dataset("locus", depths_m=depths, speeds_rpm=speeds, random_state=6, floquet=False, **KW)
    assert np.array_equal(y2, y) and np.array_equal(y3, y)  # labels come from the clean signal
    assert np.allclose(X2, X)
    assert not np.allclose(X3, X2)


def test_threads_equal_serial():
    pts = independent_points(3, random_state=4)
    a = simulate_dataset(points=pts, images=False, floquet=False, duration_s=1.2, window_s=0.8, workers=1)
    b = simulate_dataset(points=pts, images=False, floquet=False, duration_s=1.2, window_s=0.8, workers=2)
    assert np.array_equal(a["features"].values, b["features"].values)


def test_independent_points_jitter_bounds():
    base = MillingSpec()
    pts = independent_points(50, jitter=0.05, random_state=3)
    for p in pts:
        s = p["spec"]
        for v, v0 in ((s.frequency_hz, base.frequency_hz), (s.damping_ratio, base.damping_ratio),
                      (s.kt, base.kt), (s.kn, base.kn)):
            assert abs(v / v0 - 1) <= 0.05 + 1e-12
        assert 1500 <= p["speed_rpm"] <= 2800 and 0.5e-3 <= p["depth_m"] <= 4e-3
    assert np.ptp([p["spec"].frequency_hz for p in pts]) > 0.05 * base.frequency_hz  # really jittered


def test_bad_inputs():
    with pytest.raises(ParameterError, match="image"):
        make_chatter_dataset("spectrum", depths_m=[1e-3], speeds_rpm=[2000.0], **KW)
    with pytest.raises(ParameterError, match="window_s"):
        simulate_dataset([1e-3], [2000.0], duration_s=1.0, window_s=1.5, workers=1)
