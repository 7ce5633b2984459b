"""STFT spectrogram: chirp ridge, amplitude scaling, filtering, noise."""

import numpy as np
import pytest

from rotorlab.core.errors import ParameterError, SignalError
from rotorlab.signal.stft import add_noise, spectrogram


def test_linear_chirp_ridge_follows_instantaneous_frequency():
    # Reference: instantaneous frequency f0 + (f1 - f0) t / T of scipy.signal.chirp.
    from scipy.signal import chirp

    fs, T = 1000.0, 10.0
    t = np.arange(0, T, 1 / fs)
    x = chirp(t, f0=5.0, t1=T, f1=95.0, method="linear")
    sp = spectrogram(x, fs, window_s=0.5, overlap=0.9)
    tt, fr = sp.ridge()
    inst = 5.0 + 90.0 * tt / T
    assert np.max(np.abs(fr - inst)) < 1.0  # resolution 2 Hz, parabolic refinement


def test_sinusoid_amplitude_and_lowpass():
    fs = 2000.0
    t = np.arange(0, 4, 1 / fs)
    x = 3e-5 * np.sin(2 * np.pi * 40 * t) + 1e-5 * np.sin(2 * np.pi * 400 * t)
    sp = spectrogram(x, fs, window_s=0.5, fmax_hz=500)
    a40 = sp.amplitude_at(40.0).mean()
    assert a40 == pytest.approx(3e-5, rel=0.02)  # Hann-windowed peak reads the amplitude
    spf = spectrogram(x, fs, window_s=0.5, fmax_hz=500, lowpass_hz=150)
    assert spf.amplitude_at(400.0).mean() < 1e-3 * sp.amplitude_at(400.0).mean()
    assert spf.amplitude_at(40.0).mean() == pytest.approx(a40, rel=1e-3)
    assert sp.summary()["peak_frequency_hz"] == pytest.approx(40.0, abs=2.0)
    ax = sp.plot(frequencies=[35.2])
    assert ax.get_xlabel() == "time (s)"


def test_order_lines_use_spin_speed():
    fs = 1000.0
    t = np.arange(0, 6, 1 / fs)
    spin = 2 + 3 * t
    x = np.sin(2 * np.pi * np.cumsum(2 * spin) / fs)  # 2X of the spin
    sp = spectrogram(x, fs, window_s=0.5, spin_hz=spin)
    tt, fr = sp.ridge()
    np.testing.assert_allclose(fr, 2 * sp.data.spin_speed_hz.values, atol=1.0)
    sp.plot(orders=[1, 2])


def test_add_noise_snr_and_seed():
    x = np.sin(np.linspace(0, 200, 50000))
    y1 = add_noise(x, 10.0, rng=3)
    y2 = add_noise(x, 10.0, rng=3)
    np.testing.assert_array_equal(y1, y2)
    assert 10 * np.log10(np.var(x) / np.var(y1 - x)) == pytest.approx(10.0, abs=0.1)


def test_bad_inputs():
    with pytest.raises(SignalError):
        spectrogram([0.0, np.nan] * 100, 100.0)
    with pytest.raises(ParameterError):
        spectrogram(np.zeros(100), 100.0, window_s=5.0)
    with pytest.raises(ParameterError):
        spectrogram(np.zeros(1000), 100.0, window_s=1.0, lowpass_hz=80.0)
    with pytest.raises(ParameterError):
        spectrogram(np.zeros(1000), -1.0)


def test_fmax_is_a_deprecated_alias_of_fmax_hz():
    # Reference: the same spectrogram computed with the new name (identical arrays).
    import warnings

    fs = 1000.0
    x = np.sin(2 * np.pi * 50 * np.arange(0, 2, 1 / fs))
    new = spectrogram(x, fs, window_s=0.25, fmax_hz=200)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        spectrogram(x, fs, window_s=0.25, fmax_hz=200)  # no warning with the new name
    with pytest.warns(DeprecationWarning, match="fmax_hz"):
        old = spectrogram(x, fs, window_s=0.25, fmax=200)
    np.testing.assert_array_equal(old.data["amplitude"].values, new.data["amplitude"].values)
    assert float(new.data.frequency_hz.max()) <= 200
