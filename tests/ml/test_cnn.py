"""ChatterCNN (rotorlab.ml.cnn): estimator contract, learning a separable image set, determinism.

Reference: a synthetic three-class image set whose classes are separable by construction
(one blob, two blobs, a ring) with random positions and noise.
"""

import numpy as np
import pytest

from rotorlab.core.errors import ParameterError, ShapeError
from rotorlab.ml.cnn import ChatterCNN, confusion_matrix, require_torch


def _images(n, rng, size=24):
    yy, xx = np.mgrid[0:size, 0:size] / size
    X = np.empty((n, 1, size, size), np.float32)
    y = rng.integers(0, 3, n)
    for i in range(n):
        cx, cy = rng.uniform(0.35, 0.65, 2)
        r2 = (xx - cx) ** 2 + (yy - cy) ** 2
        if y[i] == 0:
            img = np.exp(-r2 / 0.004)
        elif y[i] == 1:
            img = np.exp(-((xx - cx + 0.2) ** 2 + (yy - cy) ** 2) / 0.004) + np.exp(-((xx - cx - 0.2) ** 2 + (yy - cy) ** 2) / 0.004)
        else:
            img = np.exp(-(np.sqrt(r2) - 0.25) ** 2 / 0.002)
        X[i, 0] = img + 0.1 * rng.standard_normal((size, size))
    return X, y


def test_learns_separable_set_and_is_deterministic():
    pytest.importorskip("torch")
    rng = np.random.default_rng(1)
    X, y = _images(150, rng)
    Xtr, ytr, Xte, yte = X[:100], y[:100], X[100:], y[100:]
    clf = ChatterCNN(channels=(8, 16), hidden=16, epochs=12, random_state=3)
    assert clf.fit(Xtr, ytr) is clf
    assert clf.score(Xte, yte) > 0.9
    p = clf.predict_proba(Xte)
    assert p.shape == (50, 3) and np.allclose(p.sum(axis=1), 1.0, atol=1e-5)
    again = ChatterCNN(channels=(8, 16), hidden=16, epochs=12, random_state=3).fit(Xtr, ytr)
    assert np.array_equal(again.predict(Xte), clf.predict(Xte))
    assert np.allclose(again.loss_curve_, clf.loss_curve_)


def test_missing_torch_gives_install_hint(monkeypatch):
    import sys

    monkeypatch.setitem(sys.modules, "torch", None)  # makes "import torch" fail
    with pytest.raises(ParameterError, match=r"pip install -c constraints.txt -e \"\.\[ml\]\""):
        require_torch()
    with pytest.raises(ParameterError, match="torch is not installed"):
        ChatterCNN(epochs=1).fit(np.zeros((4, 1, 8, 8)), [0, 1, 0, 1])


def test_contract_and_errors():
    pytest.importorskip("torch")
    clf = ChatterCNN(epochs=2)
    assert clf.set_params(epochs=1) is clf and clf.get_params()["epochs"] == 1
    with pytest.raises(ParameterError, match="epochs"):
        clf.set_params(epoch=3)
    with pytest.raises(ParameterError, match="fitted"):
        clf.predict(np.zeros((2, 1, 8, 8)))
    with pytest.raises(ShapeError):
        clf.fit(np.zeros((4, 8)), [0, 1, 0, 1])
    with pytest.raises(ParameterError, match="two classes"):
        clf.fit(np.zeros((4, 1, 8, 8)), [0, 0, 0, 0])
    assert confusion_matrix([1, 2, 2], [2, 2, 1], [1, 2]).tolist() == [[0, 1], [1, 1]]


def test_image_too_small_for_the_network():
    # Reference: three 2x2 max-pooling blocks need a side of at least 2**3 = 8 pixels.
    pytest.importorskip("torch")
    X = np.zeros((4, 1, 6, 6), np.float32)
    with pytest.raises(ShapeError, match="at least 8 x 8"):
        ChatterCNN(channels=(4, 4, 4), epochs=1).fit(X, [0, 1, 0, 1])
