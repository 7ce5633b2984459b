"""Chatter dataset (rotorlab.ml.chatter_dataset): labels, images, reproducibility.

References: the Floquet class of each point (rotorlab.machining.milling_sim.floquet_label,
an independent computation from the simulation) and the seed contract of random_state.
"""

import numpy as np
import pytest

from rotorlab.core.errors import ParameterError
from rotorlab.machining.milling_sim import LABELS, floquet_label
from rotorlab.machining.spec import MillingSpec
from rotorlab.ml.chatter_dataset import dataset_arrays, make_chatter_dataset, simulate_dataset

KW = {"duration_s": 1.2, "transient_s": 0.6, "size": 24, "workers": 1}


def test_dataset_labels_images_and_seeds(tmp_path):
    depths, speeds = [1e-3, 4e-3], [2125.0, 2225.0]
    ds = simulate_dataset(depths, speeds, random_state=5, store_dir=tmp_path / "a", **KW)
    X, y, sp, dp = dataset_arrays(ds, "locus")
    assert X.shape == (4, 2, 24, 24) and y.shape == (4,)
    for yi, s, d in zip(y, sp, dp, strict=True):
        assert LABELS[yi] == floquet_label(MillingSpec(), s, d)["label"]
    assert set(y.tolist()) >= {0, 2}  # 2125 rpm stable, 2225 rpm at 4 mm Hopf chatter
    Xs, ys, _, _ = dataset_arrays(ds, "stft")
    assert Xs.shape == (4, 1, 24, 24) and 0 <= Xs.min() and Xs.max() <= 1 + 1e-6
    # same random_state -> same noisy images; another -> different noise, same labels
    X2, y2 = make_chatter_dataset("locus", depths_m=depths, speeds_rpm=speeds, random_state=5, **KW)
    X3, y3 = make_chatter_dataset("locus", depths_m=depths, speeds_rpm=speeds, random_state=6, **KW)
    order = np.lexsort((sp, dp))
    assert np.array_equal(np.sort(y2), np.sort(y)) and np.array_equal(np.sort(y3), np.sort(y))
    assert np.allclose(np.sort(X2.ravel()), np.sort(X[order].ravel()))
    assert not np.allclose(np.sort(X3.ravel()), np.sort(X2.ravel()))


def test_bad_inputs():
    with pytest.raises(ParameterError, match="image"):
        make_chatter_dataset("spectrum", depths_m=[1e-3], speeds_rpm=[2000.0], **KW)
    with pytest.raises(ParameterError, match="transient"):
        simulate_dataset([1e-3], [2000.0], duration_s=1.0, transient_s=1.5, workers=1)
