"""Evaluation tools (rotorlab.ml.evaluation): Wilson intervals, blocked folds, classifiers.

References: Wilson (1927) score interval values computed by hand from the closed form; the
definition of contiguous blocks; a threshold classifier on a separable set (exact).
"""

import numpy as np
import pytest

from rotorlab.ml.evaluation import (
    FeatureBoosting,
    ThresholdClassifier,
    blocked_folds,
    score_on,
    wilson_interval,
)
from rotorlab.ml.features import FEATURE_NAMES


def test_wilson_interval_closed_form():
    # k = 0 of n = 10: [0, z^2 / (n + z^2)] (closed form of the Wilson bound at p = 0)
    lo, hi = wilson_interval(0, 10)
    assert lo == 0.0 and hi == pytest.approx(1.96**2 / (10 + 1.96**2), rel=1e-12)
    lo, hi = wilson_interval(50, 100)
    assert (lo + hi) / 2 == pytest.approx(0.5, abs=1e-12)  # symmetric at p = 1/2
    assert hi - lo == pytest.approx(2 * 1.96 * np.sqrt(0.25 / 100 + 1.96**2 / 4e4) / (1 + 1.96**2 / 100), rel=1e-12)


def test_blocked_folds_are_contiguous_bands():
    v = np.repeat(np.arange(20.0), 3)
    f = blocked_folds(v, 5)
    for k in range(5):
        vals = np.unique(v[f == k])
        assert vals.size == 4 and np.all(np.diff(vals) == 1)  # 4 neighbouring speeds per band


def test_threshold_and_boosting_on_separable_features():
    rng = np.random.default_rng(0)
    n = 120
    y = np.repeat([0, 1, 2], n // 3)
    X = rng.normal(0, 0.1, (n, len(FEATURE_NAMES)))
    X[:, FEATURE_NAMES.index("log_coherent")] += np.where(y > 0, 0.0, -3.0)
    X[:, FEATURE_NAMES.index("log_spread")] += np.where(y > 0, 0.0, -1.0)
    X[:, FEATURE_NAMES.index("period_two_ratio")] += np.where(y == 1, 0.1, 1.0)
    t = ThresholdClassifier(FEATURE_NAMES.index("log_coherent")).fit(X, y)
    assert np.array_equal(t.predict(X), (y > 0).astype(int))
    b = FeatureBoosting().fit(X[::2], y[::2])
    assert np.mean(b.predict(X[1::2]) == y[1::2]) == 1.0


def test_score_on_fits_on_all_of_train_and_scores_the_test_set():
    # Reference: a separable set (chatter iff log_coherent > 0) is scored exactly (100 %), the
    # interval is the closed-form Wilson bound at p = 1: [n / (n + z^2), 1].
    import xarray as xr

    rng = np.random.default_rng(1)

    def ds(n):
        y = rng.integers(0, 3, n)
        X = rng.normal(0, 0.1, (n, len(FEATURE_NAMES)))
        X[:, FEATURE_NAMES.index("log_coherent")] = np.where(y > 0, 1.0, -1.0) + rng.normal(0, 0.1, n)
        X[:, FEATURE_NAMES.index("log_spread")] = np.where(y > 0, 1.0, -1.0)
        return xr.Dataset({"features": (("point", "feature"), X), "label": (("point",), y.astype(float)),
                           "floquet": (("point",), np.full(n, -1.0))},
                          coords={"speed_rpm": (("point",), rng.uniform(1500, 2800, n)),
                                  "depth_m": (("point",), rng.uniform(5e-4, 4e-3, n))})

    r = score_on(ds(80), ds(50), classifiers=("threshold_coherent",))
    assert r["threshold_coherent"]["binary_accuracy"] == 1.0 and r["threshold_coherent"]["n"] == 50
    assert r["threshold_coherent"]["binary_ci"][0] == pytest.approx(50 / (50 + 1.96**2), rel=1e-12)
    assert r["data"]["n_points"] == 50
