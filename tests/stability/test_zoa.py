"""Zeroth-order (frequency-domain) milling lobes against the time-domain engine (issue 9).

Reference (second method): with full radial immersion and 4 equally spaced teeth the summed
directional matrix of straight-fluted milling is constant in time, so the zeroth-order
solution (Altintas & Budak 1995) is exact and must equal the time-periodic spectral engine.
A modal-process spec with the Insperger-Stepan (2004) parameters must reproduce the
benchmark model's lobes.
"""

import numpy as np

from rotorlab.machining.lobes import compute_lobes, zoa_lobes
from rotorlab.machining.spec import LobesSpec
from rotorlab.stability.benchmark_models import insperger_benchmark
from rotorlab.stability.lobes import lobes


def test_zoa_equals_time_domain_at_full_immersion_four_teeth():
    m = insperger_benchmark(1.0, "down", 4)
    sp = np.linspace(5e3, 25e3, 21)
    z = zoa_lobes(m, sp, 0.05)["min_depth_m"]
    r = lobes(m, sp, 0.05).data["min_depth_m"].values
    np.testing.assert_allclose(z, r, rtol=1e-3)


def test_modal_process_reproduces_the_benchmark():
    k = 0.03993 * (2 * np.pi * 922.0) ** 2
    modes = [{"direction": d, "frequency_hz": 922.0, "damping_ratio": 0.011, "stiffness": k} for d in "xy"]
    spec = LobesSpec(process={"process": "modal", "operation": "milling", "modes": modes,
                              "n_teeth": 2, "mode": "down", "radial_immersion": 0.05,
                              "kt": 6e8, "kn": 2e8},
                     speeds_rpm=[8000.0, 11000.0, 16000.0, 21000.0], depth_max=0.01)
    res = compute_lobes(spec)
    ref = lobes(insperger_benchmark(0.05, "down"), spec.speeds(), 0.01)
    np.testing.assert_allclose(res.data["critical_depth_m"].values[0], ref.data["min_depth_m"].values,
                               rtol=1e-9, equal_nan=True)
    s = res.summary()
    assert s["boundaries"]["n"] == int(np.isfinite(ref.data["critical_depth_m"].values).sum())
