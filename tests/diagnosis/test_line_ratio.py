"""SNR-independent crossing line ratios, region-II SNR, the noise-aware detector, intervals.

References: synthetic run-ups whose line content is known by construction (a 1X tone plus a
2X tone of known power ratio, white noise of known variance); binomial intervals against
scipy's exact binomial test and the textbook Wilson formula values.
"""

import numpy as np
import pytest

from rotorlab.diagnosis.crack import runup_regions
from rotorlab.diagnosis.line_ratio import (
    LineRatioDetector,
    clopper_pearson,
    line_ratio_features,
    record_snr_db,
    wilson_interval,
)


def _record(ratio2=0.0, snr_db=30.0, seed=0, fs=1000.0):
    t = np.arange(0, 12, 1 / fs)
    sp = 4.0 * t
    ph = 2 * np.pi * np.cumsum(sp) / fs
    s = np.sin(ph) + np.sqrt(ratio2) * np.sin(2 * ph)
    reg = runup_regions(t, sp, [30.0, 46.0])
    sel = (t >= reg.t_ii_start) & (t <= reg.t_ii_end)
    sigma = np.sqrt(np.var(s[sel]) / 10 ** (snr_db / 10))
    return t, sp, s + np.random.default_rng(seed).normal(0, sigma, t.size), reg


@pytest.mark.parametrize("snr_db", [15.0, 30.0, 50.0])
def test_ratio_does_not_move_with_snr(snr_db):
    # A 2X line at power ratio 1e-3 of 1X: the noise-subtracted ratio reads 1e-3 within
    # 3 of its own measured noise deviations at every SNR (the old line-over-floor feature
    # would grow by 35 dB from 15 to 50 dB).
    t, sp, x, reg = _record(1e-3, snr_db, seed=int(snr_db))
    f = line_ratio_features(t, sp, x, reg)
    assert abs(f["R_x2c1"] - 1e-3) <= 3 * f["sigma_x2c1"] + 5e-5


def test_noise_deviation_is_a_conservative_spread_estimate():
    # The per-record sigma (from bands beside the line) against the spread of R over 40
    # independent noise seeds with no 2X line (second method): sigma is an upper estimate
    # (measured 2.7x; the threshold is calibrated on noisy records, so the false-alarm rate
    # is measured, not assumed from sigma), never below the spread.
    rs, ss = [], []
    for k in range(40):
        t, sp, x, reg = _record(0.0, 20.0, seed=100 + k)
        f = line_ratio_features(t, sp, x, reg)
        rs.append(f["R_x2c1"])
        ss.append(f["sigma_x2c1"])
    ratio = np.median(ss) / np.std(rs)
    assert 1.0 < ratio < 3.5


@pytest.mark.parametrize("snr_db", [12.0, 30.0, 50.0])
def test_record_snr_measured(snr_db):
    # Region-II SNR of white noise added at a known variance: read back within 1 dB.
    t, sp, x, reg = _record(0.0, snr_db, seed=3)
    assert record_snr_db(t, sp, x, reg) == pytest.approx(snr_db, abs=1.0)


def test_detector_threshold_rank_and_roundtrip(tmp_path):
    # Conformal rank: with n = 199 calibration scores and rate 0.05 the threshold is the
    # ceil(200 * 0.95) = 190th smallest score (by construction of fit_threshold).
    rng = np.random.default_rng(0)
    det = LineRatioDetector(false_alarm_rate=0.05).fit_population(rng.normal(0, 1e-3, (50, 4)))
    R, S = rng.normal(0, 1e-3, (199, 4)), np.full((199, 4), 1e-3)
    det.fit_threshold(R, S)
    assert det.threshold_ == pytest.approx(np.sort(det.score(R, S))[189])
    det.domain = {"criticals_hz_min": [29.0, 45.0]}
    p = det.save(tmp_path / "d.json")
    d2, _ = LineRatioDetector.load(p)
    np.testing.assert_allclose(d2.score(R, S), det.score(R, S))
    assert d2.domain == det.domain
    with pytest.raises(Exception, match="LineRatioDetector JSON"):
        (tmp_path / "bad.json").write_text('{"kind": "CrackDetector"}')
        LineRatioDetector.load(tmp_path / "bad.json")


def test_intervals_against_references():
    # Clopper-Pearson: the interval ends are where scipy's exact binomial test has p = 0.025
    # one-sided; Wilson 3/150 against the closed form (Agresti & Coull 1998, eq. 2).
    from scipy.stats import binomtest

    lo, hi = clopper_pearson(3, 150)
    ci = binomtest(3, 150).proportion_ci(0.95, method="exact")
    assert (lo, hi) == pytest.approx((ci.low, ci.high), rel=1e-6)
    z, n, p = 1.959963985, 150, 3 / 150
    c = (p + z * z / (2 * n)) / (1 + z * z / n)
    h = z / (1 + z * z / n) * np.sqrt(p * (1 - p) / n + z * z / (4 * n * n))
    assert wilson_interval(3, 150) == pytest.approx((c - h, c + h), rel=1e-6)


def test_detector_file_records_its_version_and_refuses_an_incompatible_one(tmp_path):
    # Reference: rotorlab.core.result.compatible (before 1.0 another minor version is
    # incompatible); a file without a version (the bundled one) is accepted as is.
    import json

    from rotorlab import __version__
    from rotorlab.core.result import IncompatibleVersionError
    from rotorlab.diagnosis.crack import default_detector_path
    from rotorlab.diagnosis.line_ratio import LineRatioDetector

    det, _ = LineRatioDetector.load(default_detector_path())
    p = det.save(tmp_path / "det.json")
    d = json.loads(p.read_text())
    assert d["rotorlab_version"] == __version__
    again, _ = LineRatioDetector.load(p)
    assert again.threshold_ == det.threshold_
    d["rotorlab_version"] = "0.0.3"
    p.write_text(json.dumps(d))
    with pytest.raises(IncompatibleVersionError, match="0.0.3"):
        LineRatioDetector.load(p)
