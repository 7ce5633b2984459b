"""Chatter indicators (rotorlab.signal.indicators) on signals with known answers.

References: analytic instantaneous frequency of tones and of a linear chirp; a synthetic
period-2 (flip) and quasi-periodic (Hopf) once-per-revolution sequence.
"""

import numpy as np
import pytest

from rotorlab.core.errors import ParameterError, SignalError
from rotorlab.signal.indicators import (
    dominant_chatter_frequency,
    hht,
    locus_image,
    once_per_rev_indicator,
    once_per_rev_samples,
    stft_image,
)

FS = 2000.0


def test_hht_sum_of_tones_separates_frequencies():
    t = np.arange(0, 2.0, 1 / FS)
    x = np.sin(2 * np.pi * 140 * t) + 0.5 * np.sin(2 * np.pi * 25 * t)
    r = hht(x, FS)
    lo, hi = r.frequency_range()
    assert 135 < lo and hi < 145  # the dominant IMF carries the 140 Hz tone
    f_imf = [np.median(r.data["frequency_hz"].values[k][200:-200]) for k in range(r.data.sizes["imf"])]
    assert min(abs(np.array(f_imf) - 25.0)) < 2.0


def test_hht_band_weighted_by_energy_ignores_near_zero_amplitude():
    # Reference: a 140 Hz tone whose amplitude drops to nearly zero for 30 % of the record, in
    # weak noise: where it vanishes the Hilbert phase is noise (frequencies far off, even
    # negative); the energy-weighted band stays at 140 Hz, the plain percentiles need not.
    rng = np.random.default_rng(3)
    t = np.arange(0, 2.0, 1 / FS)
    env = np.where((t > 0.7) & (t < 1.3), 1e-3, 1.0)
    x = env * np.sin(2 * np.pi * 140 * t) + 2e-3 * rng.standard_normal(t.size)
    r = hht(x, FS, max_imf=3)
    k = int(np.argmin([abs(np.median(r.data["frequency_hz"].values[i][200:-200]) - 140)
                       for i in range(r.data.sizes["imf"])]))
    lo, hi = r.frequency_range(imf=k)
    assert 130 < lo and hi < 150
    lo_u, hi_u = r.frequency_range(imf=k, weighted=False)
    assert hi_u - lo_u > 5 * (hi - lo)  # here: about -120 to 670 Hz against 139-141 Hz


def test_hht_chirp_instantaneous_frequency():
    # f(t) = 100 + 25 t Hz: instantaneous frequency follows the analytic law
    t = np.arange(0, 2.0, 1 / FS)
    x = np.sin(2 * np.pi * (100 * t + 12.5 * t**2))
    r = hht(x, FS, max_imf=3)
    f = r.data["frequency_hz"].values[r.dominant()]
    core = slice(200, -200)
    assert np.median(np.abs(f[core] - (100 + 25 * t[core]))) < 1.0


def test_once_per_rev_period_two_and_hopf_and_stable():
    k = np.arange(60)
    pd = once_per_rev_indicator(1e-4 * (1 + 0.3 * (-1.0) ** k), 2e-5 * (-1.0) ** k)
    hopf = once_per_rev_indicator(1e-4 * np.cos(0.9 * k), 1e-4 * np.sin(0.9 * k))
    stab = once_per_rev_indicator(1e-4 + 1e-9 * np.cos(k), 1e-9 * np.sin(k),
                                  x=1e-4 * np.cos(np.linspace(0, 6, 100)), y=1e-4 * np.sin(np.linspace(0, 6, 100)))
    assert pd["verdict"] == "period_doubling" and pd["period_two_ratio"] < 1e-9
    assert hopf["verdict"] == "hopf"
    assert stab["verdict"] == "stable"


def test_once_per_rev_samples_of_a_period_two_signal():
    # x(t) = sin(pi f_rev t + 0.3): sampled once per revolution it alternates +-sin(0.3)
    rev = 30.0
    t = np.arange(0, 2.0, 1 / FS)
    xs = once_per_rev_samples(np.sin(np.pi * rev * t + 0.3), FS, rev)
    assert np.allclose(xs, np.sin(0.3) * (-1.0) ** np.arange(xs.size), atol=1e-3)


def test_dominant_chatter_frequency_skips_harmonics():
    t = np.arange(0, 2.0, 1 / FS)
    x = np.sin(2 * np.pi * 36 * t) + np.sin(2 * np.pi * 144 * t) + 0.2 * np.sin(2 * np.pi * 161.3 * t)
    assert dominant_chatter_frequency(x, FS, 36.0) == pytest.approx(161.3, abs=0.2)


def test_images_shapes_and_ranges():
    t = np.arange(0, 2.0, 1 / FS)
    img = stft_image(np.sin(2 * np.pi * 300 * t), FS, size=32)
    assert img.shape == (32, 32) and 0.0 <= img.min() and img.max() <= 1.0 + 1e-12
    # the 300 Hz ridge sits at row 300 / 1000 * 32
    assert abs(int(np.argmax(img.mean(axis=1))) - 300 / 1000 * 32) <= 1.5
    a = np.linspace(0, 40 * np.pi, 4000)
    li = locus_image(np.cos(a), np.sin(a), np.ones(10), np.zeros(10), size=32)
    assert li.shape == (2, 32, 32)
    assert li[0, 16, 16] == 0.0  # hollow circle: no path at the centre
    with pytest.raises(ParameterError):
        stft_image(np.ones(100), FS, size=3)
    with pytest.raises(SignalError):
        hht(np.full(100, np.nan), FS)


def test_fmax_renamed_to_fmax_hz_with_deprecation():
    # Reference: the same call with the new name (identical result), and the documented refusal of both.
    import warnings

    t = np.arange(0, 2, 1e-3)
    x = np.sin(2 * np.pi * 50 * t) + 0.3 * np.sin(2 * np.pi * 137 * t)
    new = dominant_chatter_frequency(x, 1000.0, 50.0, fmax_hz=200.0)
    with warnings.catch_warnings(record=True) as w:
        warnings.simplefilter("always")
        old = dominant_chatter_frequency(x, 1000.0, 50.0, fmax=200.0)
        img_old = stft_image(x, 1000.0, size=16, fmax=300.0)
    assert old == new and any(issubclass(i.category, DeprecationWarning) for i in w)
    assert np.array_equal(img_old, stft_image(x, 1000.0, size=16, fmax_hz=300.0))
    with pytest.raises(ParameterError, match="given once"):
        stft_image(x, 1000.0, size=16, fmax=300.0, fmax_hz=300.0)
