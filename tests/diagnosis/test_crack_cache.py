"""Cached simulated run-ups: reuse from disk, keys, noisy records at a known region-II SNR.

References: a counting stand-in for the simulator (the second call must not simulate);
white noise of known variance read back by record_snr_db (itself checked on synthetic
records in test_line_ratio).
"""

import numpy as np
import pytest

from rotorlab.diagnosis import crack_cache
from rotorlab.diagnosis.crack import runup_regions
from rotorlab.diagnosis.crack_dataset import RunupCase
from rotorlab.diagnosis.line_ratio import record_snr_db


def _fake_run(case):
    t = np.arange(0, 8, 1e-3)
    sp = 4.0 * t
    x = np.sin(2 * np.pi * np.cumsum(sp) * 1e-3) * (1 + case.support_scale)
    return {"time_s": t, "speed_hz": sp, "disk1.u": x, "disk1.v": x,
            "criticals_hz": np.array([30.0, 46.7]), "t_ii": np.array([3.4, 6.7]),
            "wall_time_s": 0.0}


def test_second_call_reads_the_disk(tmp_path, monkeypatch):
    calls = []
    monkeypatch.setattr(crack_cache, "simulate_region_ii",
                        lambda c, **kw: calls.append(c) or _fake_run(c))
    cases = [RunupCase(support_scale=s) for s in (0.9, 1.0, 1.1)]
    a = crack_cache.cached_runs(cases, tmp_path, progress=False)
    assert len(calls) == 3
    b = crack_cache.cached_runs(cases, tmp_path, progress=False)
    assert len(calls) == 3  # nothing simulated again
    for ra, rb in zip(a, b, strict=True):
        np.testing.assert_array_equal(ra["disk1.v"], rb["disk1.v"])


def test_key_ignores_noise_fields_only():
    c = RunupCase()
    assert crack_cache.case_key(c) == crack_cache.case_key(RunupCase(snr_db=55.0, seed=9))
    assert crack_cache.case_key(c) != crack_cache.case_key(RunupCase(clearance=11e-6))
    assert crack_cache.case_key(c) != crack_cache.case_key(RunupCase(depth_ratio=0.05))


@pytest.mark.parametrize("snr", [15.0, 35.0])
def test_noisy_record_has_the_region_ii_snr(snr):
    run = _fake_run(RunupCase())
    t, sp, y = crack_cache.noisy_record(run, snr, seed=1, lowpass_hz=None)
    reg = runup_regions(t, sp, run["criticals_hz"])
    assert record_snr_db(t, sp, y, reg) == pytest.approx(snr, abs=1.0)
