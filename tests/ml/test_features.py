"""Chatter features and signal classes (rotorlab.ml.features) on analytic signals.

References: synthetic records whose content is known in closed form -- a tooth-periodic forced
motion (no non-synchronous part), an added sub-harmonic at f_tooth / 2 (period two), an added
incommensurate tone (quasi-periodic), white noise of known variance (SNR definition), and an
exponentially decaying free vibration (a transient, stable).
"""

import numpy as np
import pytest

from rotorlab.core.errors import SignalError
from rotorlab.ml.features import chatter_features, signal_class

FS, RPM = 2000.0, 2100.0  # tooth (= revolution) frequency 35 Hz
T = np.arange(0, 1.0, 1 / FS)
F0 = RPM / 60.0


def _forced():
    return np.cos(2 * np.pi * F0 * T) + 0.3 * np.cos(2 * np.pi * 3 * F0 * T), np.sin(2 * np.pi * F0 * T)


def test_classes_of_analytic_signals():
    x, y = _forced()
    assert signal_class(x, y, FS, RPM)["label"] == "stable"
    p2 = 0.3 * np.cos(2 * np.pi * 0.5 * F0 * T + 0.3)
    assert signal_class(x + p2, y, FS, RPM)["label"] == "period_two"
    qp = 0.3 * np.cos(2 * np.pi * 146.0 * T)  # 146 / 35 = 4.17: incommensurate
    assert signal_class(x + qp, y + qp, FS, RPM)["label"] == "quasi_periodic"
    decaying = 0.3 * np.exp(-8.0 * T) * np.cos(2 * np.pi * 146.0 * T)  # factor e^-8 over the record
    assert signal_class(x + decaying, y, FS, RPM)["label"] == "stable"


def test_features_separate_noise_from_chatter():
    rng = np.random.default_rng(0)
    x, y = _forced()
    sig = np.sqrt(np.var(x) / 100)  # 20 dB
    xn, yn = x + rng.normal(0, sig, x.size), y + rng.normal(0, sig, x.size)
    f = chatter_features(xn, yn, FS, RPM)
    # white noise of variance s^2 on both channels: non-synchronous fraction 2 s^2 / var_tot,
    # times 2/3 = E[(1 - a)^2 + a^2] (a ~ U(0, 1)) for the linear resampling onto the synchronous grid
    expect = 2 / 3 * 2 * sig**2 / (np.var(x) + np.var(y))
    assert 10 ** f["log_nonsync"] == pytest.approx(expect, rel=0.25)
    assert f["log_coherent"] < f["log_nonsync"] - 0.5  # the noise estimate removes most of it
    qp = 0.2 * np.cos(2 * np.pi * 146.0 * T)
    g = chatter_features(xn + qp, yn + qp, FS, RPM)
    assert g["log_coherent"] > f["log_coherent"] + 1.0
    h = chatter_features(xn + 0.2 * np.cos(np.pi * F0 * T), yn, FS, RPM)
    assert h["half_harmonic_offset"] < 0.05 and h["period_two_ratio"] < 0.3


def test_bad_records():
    x, y = _forced()
    with pytest.raises(SignalError, match="twice the tooth-passing"):
        chatter_features(x[::40], y[::40], FS / 40, RPM)  # 50 Hz < 2 x 35 Hz
    with pytest.raises(SignalError, match="at least 8 tooth periods"):
        chatter_features(x[:200], y[:200], FS, RPM)
    with pytest.raises(SignalError, match="equal length"):
        chatter_features(x, y[:-1], FS, RPM)


def test_detrend_removes_a_growing_forced_response():
    # Reference: x = (0.2 + t) p(t) with p tooth-periodic is exactly "periodic + linear trend per
    # phase", so the detrended residual is zero (to resampling error) while the plain one is not.
    x, y = _forced()
    g = 0.2 + T
    plain = chatter_features(g * x, g * y, FS, RPM)
    det = chatter_features(g * x, g * y, FS, RPM, detrend=True)
    assert plain["log_coherent"] > -2.0 and det["log_coherent"] < -4.0
