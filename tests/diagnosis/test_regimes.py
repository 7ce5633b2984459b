"""Regime classifier on synthetic orbits of known content (the true regime is constructed).

Reference: each signal is a sum of whirl circles ``a_k exp(i 2 pi f_k t)`` whose regime is
known by construction (thesis section 4.4-4.5 definitions); the classifier must recover the
label, the frequencies (to the spectral resolution) and the Poincare period.
"""

import numpy as np
import pytest

from rotorlab.core.errors import ParameterError, SignalError
from rotorlab.diagnosis.regimes import (
    RegimeResult,
    classify_regime,
    count_distinct,
    poincare_points,
    two_sided_spectrum,
)

FS = 4000.0
T = np.arange(int(3.0 * FS)) / FS


def orbit(components, noise=0.0, seed=0):
    """x, y of sum a * exp(i (2 pi f t + p)) for (f, a, p) in components."""
    z = sum(a * np.exp(1j * (2 * np.pi * f * T + p)) for f, a, p in components)
    if noise:
        rng = np.random.default_rng(seed)
        z = z + noise * (rng.standard_normal(T.size) + 1j * rng.standard_normal(T.size))
    return z.real, z.imag


CASES = [
    # (name, spin, components, clearance, expected label)
    ("FAR", 30.0, [(30.0, 20e-6, 0.0)], 15e-6, "forward_annular_rub"),
    ("no contact", 30.0, [(30.0, 10e-6, 0.0)], 15e-6, "no_contact"),
    ("PFW", 37.0, [(37.0, 20e-6, 0.0), (62.3, 6e-6, 0.4)], 15e-6, "partial_forward_whirl"),
    ("PBW", 47.0, [(47.0, 30e-6, 0.0), (-58.1, 9e-6, 1.0)], 15e-6, "partial_backward_whirl"),
    ("whip", 61.0, [(61.0, 20e-6, 0.0), (-73.3, 3e-3, 0.0)], 15e-6, "dry_whip"),
    ("MHG", 30.0, [(30.0, 200e-6, 0.0), (-30.0, 80e-6, 0.3), (60.0, 30e-6, 1.0),
                   (-60.0, 25e-6, 0.2), (90.0, 10e-6, 0.5)], 505e-6, "multiple_harmonics"),
    ("MP2", 61.0, [(30.5, 300e-6, 0.0), (-30.5, 250e-6, 0.7), (61.0, 200e-6, 0.2),
                   (91.5, 10e-6, 0.0)], 505e-6, "multi_periodic"),
]


@pytest.mark.parametrize("name,spin,comps,clr,expected", CASES, ids=[c[0] for c in CASES])
def test_synthetic_regimes(name, spin, comps, clr, expected):
    x, y = orbit(comps)
    res = classify_regime(T, x, y, spin, clearance=clr)
    assert res.label == expected, (name, res.features)
    # the dominant frequency is the strongest constructed component, to 0.1 Hz (3 s record)
    f_true = max(comps, key=lambda c: c[1])[0]
    assert abs(res.features["dominant_freq_hz"] - f_true) < 0.1


def test_nonsync_frequency_and_direction_recovered():
    x, y = orbit([(47.0, 30e-6, 0.0), (-58.1, 9e-6, 1.0)])
    ft = classify_regime(T, x, y, 47.0, clearance=15e-6).features
    assert abs(ft["nonsync_freq_hz"] - (-58.1)) < 0.1
    # power fraction of the backward component: 9^2 / (30^2 + 9^2) (Parseval)
    assert ft["power_fraction"]["nonsync"] == pytest.approx(81 / 981, rel=0.03)


@pytest.mark.parametrize("n", [2, 3, 5])
def test_poincare_period_n(n):
    # a period-n orbit: spin + X/n subharmonic -> n distinct once-per-revolution points
    spin = 40.0
    x, y = orbit([(spin, 50e-6, 0.0), (spin / n, 40e-6, 0.3)])
    res = classify_regime(T, x, y, spin, clearance=30e-6)
    assert res.features["period"] == n
    assert res.label == "multi_periodic"


def test_labels_survive_noise():
    # 1 % white noise (per sample, relative to the 1X radius) does not change the labels
    for name, spin, comps, clr, expected in CASES:
        x, y = orbit(comps, noise=0.01 * comps[0][1], seed=1)
        assert classify_regime(T, x, y, spin, clearance=clr).label == expected, name


def test_spectrum_amplitude_parseval():
    # whirl radius of a pure circle is recovered (window amplitude correction)
    x, y = orbit([(-25.0, 3e-6, 0.0)])
    f, a = two_sided_spectrum(x, y, FS)
    assert f[np.argmax(a)] == pytest.approx(-25.0, abs=FS / T.size)
    assert a.max() == pytest.approx(3e-6, rel=1e-3)


def test_poincare_helpers():
    x, y = orbit([(10.0, 1.0, 0.0)])
    pts = poincare_points(T, x, y, 10.0)
    assert pts.shape[0] == 30
    np.testing.assert_allclose(pts, np.tile([1.0, 0.0], (30, 1)), atol=1e-3)
    assert count_distinct(pts, 1e-2) == 1


def test_result_roundtrip_and_plot(tmp_path):
    import matplotlib

    matplotlib.use("Agg")
    x, y = orbit(CASES[5][2])
    res = classify_regime(T, x, y, 30.0, clearance=505e-6)
    res.save(tmp_path / "r.nc")
    back = RegimeResult.load(tmp_path / "r.nc")
    assert back.label == "multiple_harmonics"
    assert back.summary()["abbreviation"] == "MHG"
    assert res.plot() is not None


def test_bad_inputs():
    x, y = orbit([(30.0, 1e-5, 0.0)])
    with pytest.raises(SignalError, match="revolutions"):
        classify_regime(T[:200], x[:200], y[:200], 30.0)
    with pytest.raises(SignalError, match="finite"):
        classify_regime(T, x * np.nan, y, 30.0)
    with pytest.raises(ParameterError, match="spin_hz"):
        classify_regime(T, x, y, -1.0)


def test_whip_near_an_integer_order_is_a_whip():
    # Issue 11: a dry whip at -74.6 Hz with 37 Hz spin sits at order -2.02, within the
    # harmonic tolerance; its Poincare section is aperiodic (the whip is not locked to the
    # spin), so it is a free whirl -> dry whip, not a forward annular rub. Record as in
    # rub_chapter4.toml (1.5 s at 2 kHz).
    fs = 2000.0
    t = np.arange(int(1.5 * fs)) / fs
    z = 20e-6 * np.exp(2j * np.pi * 37.0 * t) + 3e-3 * np.exp(-2j * np.pi * 74.6 * t + 0.3j)
    res = classify_regime(t, z.real, z.imag, 37.0, clearance=15e-6)
    assert res.label == "dry_whip"
    assert res.features["period"] == 0
    assert res.features["nonsync_freq_hz"] == pytest.approx(-74.6, abs=0.3)


def test_true_2x_harmonic_with_periodic_section_stays_harmonic():
    # The same frequency ratio exactly locked (-2X): the section is one point, so the
    # component is a harmonic (not a whip): MHG needs two harmonics, add +3X.
    fs = 2000.0
    t = np.arange(int(1.5 * fs)) / fs
    z = (20e-6 * np.exp(2j * np.pi * 37.0 * t) + 3e-6 * np.exp(-2j * np.pi * 74.0 * t)
         + 2e-6 * np.exp(2j * np.pi * 111.0 * t))
    res = classify_regime(t, z.real, z.imag, 37.0, clearance=15e-6)
    assert res.features["period"] == 1 and res.label == "multiple_harmonics"


def test_growing_whirl_is_flagged_not_stationary():
    # A whirl growing as exp(0.8 t) over a 1.5 s record changes its rms radius by
    # exp(0.8 * 0.75) - 1 = 82 % between the halves (analytic); the note gives the time
    # to reach 5 clearances from the fitted rate: ln(5 c / r_max) / g.
    from rotorlab.diagnosis.regimes import envelope_trend

    fs = 2000.0
    t = np.arange(int(1.5 * fs)) / fs
    r = 10e-6 * np.exp(0.8 * t)
    z = 20e-6 * np.exp(2j * np.pi * 61.0 * t) + r * np.exp(-2j * np.pi * 73.0 * t)
    g, ch = envelope_trend(t, z.real, z.imag, 61.0)
    assert g == pytest.approx(0.8, rel=0.1)
    res = classify_regime(t, z.real, z.imag, 61.0, clearance=15e-6)
    s = res.summary()
    assert s["stationary"] is False
    assert "not stationary" in s["note"] and "s more" in s["note"]
    steady = classify_regime(T, *orbit([(30.0, 20e-6, 0.0)]), 30.0, clearance=15e-6)
    assert steady.summary()["stationary"] is True and steady.summary()["note"] is None


@pytest.mark.parametrize("offset_bins", [0.0, 0.25, 0.5])
def test_line_amplitude_window_corrected(offset_bins):
    # Reference: the tone's true amplitude 1.0; the raw Hann bin maximum reads
    # sin(pi d) / (pi d (1 - d^2)) of it (0.85 at half a bin).
    from rotorlab.diagnosis.regimes import line_amplitude

    n, fs = 2000, 1000.0
    f0 = 30.0 + offset_bins * fs / n
    t = np.arange(n) / fs
    f, a = two_sided_spectrum(np.cos(2 * np.pi * f0 * t), np.sin(2 * np.pi * f0 * t), fs)
    fi, ai = line_amplitude(f, a, f0, 1.0)
    assert ai == pytest.approx(1.0, abs=0.01)
    assert fi == pytest.approx(f0, abs=0.02)
