"""Error control of the lobe boundaries (issue 9).

References: a converged spectral collocation (p = 24 per cut, error < 1e-8 measured against
p = 30 on this benchmark) of the Insperger-Stepan (2004) 2-DOF milling benchmark, 5 %
radial immersion, down-milling, at speeds where the automatic order drops to its minimum.
"""

import numpy as np
import pytest

from rotorlab.core.errors import ParameterError
from rotorlab.stability.adaptive import controlled_multiplier
from rotorlab.stability.benchmark_models import insperger_benchmark
from rotorlab.stability.lobes import lobes

MODEL = insperger_benchmark(0.05, "down")
SPEEDS = np.linspace(12000.0, 25000.0, 14)


@pytest.fixture(scope="module")
def reference():
    return lobes(MODEL, SPEEDS, 0.01, order=24, n_scan=24, rtol=1e-9, error_control=False)


def _pairs(res, ref):
    w, wr = res.data["critical_depth_m"].values, ref.data["critical_depth_m"].values
    nb = min(w.shape[1], wr.shape[1])
    assert np.array_equal(np.isfinite(w[:, :nb]), np.isfinite(wr[:, :nb]))
    return w[:, :nb], wr[:, :nb]


def test_default_path_meets_the_tolerance_against_converged_reference(reference):
    res = lobes(MODEL, SPEEDS, 0.01)              # default: tol = 0.5 %
    w, wr = _pairs(res, reference)
    err = np.abs(w / wr - 1)[np.isfinite(wr)]
    assert err.max() <= 5e-3
    est = res.data["error_estimate"].values[np.isfinite(res.data["critical_depth_m"].values)]
    assert np.all(np.isfinite(est)) and est.max() <= 5e-3
    assert np.all(res.data["within_tolerance"].values[np.isfinite(res.data["critical_depth_m"].values)] == 1)


def test_a_tighter_tolerance_is_met_too(reference):
    res = lobes(MODEL, SPEEDS, 0.01, tol=1e-4)
    w, wr = _pairs(res, reference)
    assert np.nanmax(np.abs(w / wr - 1)) <= 1e-4


def test_the_estimate_bounds_the_true_error_of_a_coarse_fixed_order(reference):
    # fixed p = 6 (no refinement): the estimate (difference to p = 8) must cover the true error
    # of the returned value, and a boundary outside the tolerance lies on the safe side
    res = lobes(MODEL, SPEEDS, 0.01, order=6, tol=1e-4)
    w, wr = _pairs(res, reference)
    est = res.data["error_estimate"].values[:, :w.shape[1]]
    ok = res.data["within_tolerance"].values[:, :w.shape[1]]
    d = res.data["direction"].values[:, :w.shape[1]]
    fin = np.isfinite(wr)
    raw_err = np.abs(w / wr - 1)
    outside = fin & (ok == 0)
    assert outside.any()
    # safe side: onsets (d = +1) reported at or below the true depth, re-entries above it
    assert np.all((w[outside] - wr[outside]) * d[outside] <= 1e-9 * wr[outside])
    assert np.all(raw_err[fin] <= 2 * est[fin] + 1e-6)


def test_bad_tolerance_is_one_clear_error():
    for bad in (0.0, -0.01, 1.5):
        with pytest.raises(ParameterError, match="tol"):
            lobes(MODEL, SPEEDS[:2], 0.01, tol=bad)


def test_controlled_multiplier_decides_near_the_boundary(reference):
    # just below and just above a converged boundary (0.2 % away) the verdicts must differ
    w0 = float(reference.data["min_depth_m"].values[3])
    n = float(SPEEDS[3])
    lo = controlled_multiplier(MODEL, n, w0 * 0.998)
    hi = controlled_multiplier(MODEL, n, w0 * 1.002)
    assert abs(lo["multiplier"]) < 1 < abs(hi["multiplier"])
    assert lo["converged"] and hi["converged"]
