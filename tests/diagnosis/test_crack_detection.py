"""Tests of rotorlab.diagnosis.crack: regions, controller, indicator, detector, data set."""

import numpy as np
import pytest

from rotorlab.core.errors import ParameterError, SignalError
from rotorlab.diagnosis.crack import (
    FEATURES,
    CrackDetector,
    RunupCase,
    design_controller,
    estimate_criticals,
    make_runup_dataset,
    model_criticals_hz,
    region_features,
    runup_point,
    runup_regions,
)
from rotorlab.rotor.model import LinearRotorModel


def _two_mode_model(f1=30.0, f2=40.0):
    """Two uncoupled isotropic stations: natural frequencies f1, f2 exactly (sqrt(k/m))."""
    m = np.array([2.0, 2.0, 3.0, 3.0])
    k = m * (2 * np.pi * np.array([f1, f1, f2, f2])) ** 2
    z = np.zeros((4, 4))
    return LinearRotorModel(M=np.diag(m), C=z, G=z, K=np.diag(k),
                            dofs=("a.u", "a.v", "b.u", "b.v"), stations={"a": (0, 1), "b": (2, 3)},
                            gravity=np.zeros(4))


def test_regions_from_synthetic_campbell():
    # Reference: a non-gyroscopic model's Campbell 1X crossings are its natural frequencies
    # (30, 40 Hz by construction); a chirp at 4 Hz/s reaches spin s at t = s / 4.
    from rotorlab.rotor.campbell import campbell

    model = _two_mode_model()
    crit = np.sort(campbell(model, np.linspace(0, 60, 13), n_whirls=4).criticals(1.0))
    crit = np.unique(np.round(crit, 6))
    np.testing.assert_allclose(crit, [30.0, 40.0], rtol=1e-6)
    np.testing.assert_allclose(model_criticals_hz(model), [30.0, 40.0], rtol=1e-9)
    t = np.linspace(0, 15, 15001)
    reg = runup_regions(t, 4.0 * t, crit)
    assert reg.t_ii_start == pytest.approx(0.9 * 15.0 / 4.0, abs=1e-3)
    assert reg.t_ii_end == pytest.approx((20.0 + 30.0) / 2 / 4.0, abs=1e-3)
    assert reg.crossings_s["k2_c2"] == pytest.approx(5.0, abs=1e-3)
    assert list(reg.label([1.0, 5.0, 10.0])) == [1, 2, 3]


def test_regions_speed_never_reaches():
    t = np.linspace(0, 10, 1001)
    with pytest.raises(SignalError, match="speed channel"):
        runup_regions(t, 1.0 * t, [30.0, 40.0])


def _chirp(rate=3.0, fs=500.0, dur=12.0):
    t = np.arange(0, dur, 1 / fs)
    sp = rate * t
    phase = 2 * np.pi * np.cumsum(sp) / fs
    return t, sp, phase


def test_indicator_on_synthetic_orders():
    # Known content: 1X amplitude 1, 2X amplitude 0.05 -> order2 feature 20 log10(0.05) dB.
    t, sp, ph = _chirp()
    reg = runup_regions(t, sp, [30.0, 40.0])
    f = region_features(t, sp, np.sin(ph) + 0.05 * np.sin(2 * ph) + 0.01 * np.sin(3 * ph), reg)
    assert f["order2_over_1x_db"] == pytest.approx(20 * np.log10(0.05), abs=0.5)
    assert f["order3_over_1x_db"] == pytest.approx(-40.0, abs=0.5)


def test_indicator_on_synthetic_resonance_tone():
    # A tone of amplitude 0.2 at the first critical, present after spin = f1/2 (a crack's
    # 2X-excited mode ringing), reads 20 log10(0.2) relative to the 1X line of amplitude 1.
    t, sp, ph = _chirp()
    reg = runup_regions(t, sp, [30.0, 40.0])
    tone = 0.2 * np.sin(2 * np.pi * 30.0 * t) * (sp >= 15.0 - 1.0)
    f = region_features(t, sp, np.sin(ph) + tone, reg)
    assert f["crit1_over_1x_db"] == pytest.approx(20 * np.log10(0.2), abs=1.0)
    healthy = region_features(t, sp, np.sin(ph), reg)
    assert healthy["crit1_over_1x_db"] < -40.0


def test_estimate_criticals_from_synthetic_resonances():
    # 1X amplitude with resonance peaks at 30 and 40 Hz spin (two SDOF magnifications).
    t, sp, ph = _chirp(rate=4.0, fs=1000.0, dur=15.0)
    r = sp / 30.0
    q = sp / 40.0
    amp = 1 / np.abs(1 - r**2 + 0.1j * r) + 0.5 / np.abs(1 - q**2 + 0.1j * q)
    crit = estimate_criticals(t, sp, amp * np.sin(ph))
    np.testing.assert_allclose(crit, [30.0, 40.0], atol=1.0)


def test_controller_stable_both_signs_second_method():
    # Second method: eigenvalues of the closed-loop state matrix assembled here with numpy.
    from rotorlab.diagnosis.crack import _plane_plant, default_dmsdm_spec

    d = design_controller()
    assert d.stable_negative and d.stable_positive
    assert d.zeta_positive < d.zeta_open < d.zeta_negative
    assert d.peak_reduction_db < -1.0
    Gv, _ = _plane_plant(default_dmsdm_spec())
    A, B, C = (np.asarray(m) for m in (Gv.A, Gv.B, Gv.C))
    Ak, Bk, Ck, Dk = (np.asarray(m, float) for m in d.matrices)
    for s in (1.0, -1.0):  # f = s (Ck xk + Dk v)
        Acl = np.block([[A + s * B @ Dk @ C, s * B @ Ck], [Bk @ C, Ak]])
        assert np.linalg.eigvals(Acl).real.max() < 0


def test_detector_false_alarm_rate_on_fresh_healthy():
    # Reference: for i.i.d. healthy rows the quantile threshold gives ~5 % false alarms on
    # new rows (binomial: 2000 rows -> 3-7.5 % with overwhelming probability).
    rng = np.random.default_rng(1)
    det = CrackDetector(false_alarm_rate=0.05).fit(rng.normal(0, 2, (2000, 8)))
    fa = det.predict(rng.normal(0, 2, (2000, 8))).mean()
    assert 0.03 < fa < 0.075
    assert det.predict(np.array([[0.0] * 6 + [30.0, 0.0]]))[0] == 1
    # the first four columns are not among the default features
    assert det.predict(np.array([[30.0] * 4 + [0.0] * 4]))[0] == 0


def test_detector_threshold_rank_gives_the_conformal_false_alarm_rate():
    # Reference: the split-conformal rank k = ceil((n + 1)(1 - a)) gives a new exchangeable
    # healthy run a false-alarm probability (n + 1 - k) / (n + 1); n = 39, a = 0.05: 2/40.
    # Heavy-tailed (Student t, 3 dof) features, 400 calibrations of 39 runs each.
    rng = np.random.default_rng(5)
    fa = []
    for _ in range(400):
        det = CrackDetector(false_alarm_rate=0.05).fit(rng.standard_t(3, (39, 8)))
        fa.append(det.predict(rng.standard_t(3, (200, 8))).mean())
    assert np.mean(fa) == pytest.approx(2 / 40, abs=0.008)


def test_detector_errors_and_roundtrip(tmp_path):
    with pytest.raises(ParameterError, match="not fitted"):
        CrackDetector().predict(np.zeros((1, 8)))
    with pytest.raises(ParameterError, match="shape"):
        CrackDetector().fit(np.zeros((10, 3)))
    with pytest.raises(ParameterError, match="false_alarm_rate"):
        CrackDetector(false_alarm_rate=0.7).fit(np.zeros((10, 8)))
    rng = np.random.default_rng(2)
    det = CrackDetector(features=["crit1_over_1x_db", "x2c1_snr_db"]).fit(rng.normal(size=(50, 8)))
    det.save(tmp_path / "d.json", note="x")
    det2, meta = CrackDetector.load(tmp_path / "d.json")
    X = rng.normal(size=(20, 8))
    np.testing.assert_array_equal(det.decision_function(X), det2.decision_function(X))
    assert meta == {"note": "x"}


def test_tolerance_choice_agrees_with_tight_solver():
    # Second method: the same run-up at rtol 1e-9 (the thesis's tolerance).
    base = dict(depth_ratio=0.2, switching=True, ball_bearing=True, snr_db=30.0)
    loose = runup_point({"case": base})
    tight = runup_point({"case": {**base, "rtol": 1e-9}})
    for n in FEATURES:
        assert loose[n] == pytest.approx(tight[n], abs=0.1)


def test_tiny_detection_run():
    # 40 % crack (28 % stiffness loss across the front) against 5 healthy rotors that vary;
    # linear bearing, switching control. Reference: physics -- the 2X parametric forcing
    # excites the criticals in region II, which a healthy linear rotor cannot do.
    X, y = make_runup_dataset(5, (0.4,), switching=True, ball_bearing=False, random_state=0,
                              workers=1)
    assert X.shape == (10, len(FEATURES)) and list(y) == [0.0] * 5 + [0.4] * 5
    det = CrackDetector().fit(X[y == 0])
    assert det.predict(X[y > 0]).all()
    assert np.min(X[y > 0, 1]) > np.max(X[y == 0, 1]) + 10.0
    # the crossing features: the 2X kick of mode 1 stands far above the noise floor
    c = FEATURES.index("x2c1_snr_db")
    assert np.min(X[y > 0, c]) > np.max(X[y == 0, c]) + 10.0


def test_crossing_features_noise_floor_and_tone():
    """Reference: for white noise of variance s^2 every STFT bin (Hann, scipy 'spectrum'
    scaling) has mean power s^2 sum(w^2)/sum(w)^2, and a slowly chirping tone A cos adds
    N A^2 / 4 times that over the bins of its band (Parseval), spread over 2 or 3 bins of the
    +-2 Hz band on a 2 Hz grid (2.5 on average): ratio 1 + N A^2 / (4 s^2 2.5)."""
    from rotorlab.diagnosis.crack import crossing_features

    fs = 1000.0
    t = np.arange(0, 60, 1 / fs)
    sp = 0.6 * t  # slow: the 2X line moves 0.6 Hz within one 0.5 s window
    reg = runup_regions(t, sp, [30.0, 46.0])
    phase = 2 * np.pi * np.cumsum(sp) / fs
    for amp in (0.0, 0.2):
        ratios = [10 ** (crossing_features(t, sp, np.random.default_rng(s).normal(0, 1, t.size)
                                           + amp * np.cos(2 * phase), reg)["x2c1_snr_db"] / 10)
                  for s in range(20)]
        expected = 1 + 500 * amp**2 / (4 * 2.5)
        assert np.mean(ratios) == pytest.approx(expected, rel=0.12)


def test_runup_case_fields():
    with pytest.raises(TypeError):
        RunupCase(depht_ratio=0.1)
    with pytest.raises(ParameterError, match="n"):
        make_runup_dataset(0)


def test_prepare_signal_lowpass_matches_butterworth_and_snr():
    # Reference: zero-phase (forward-backward) digital 4th-order Butterworth (bilinear
    # transform) has gain 1 / (1 + (tan(pi f/fs) / tan(pi fc/fs))^8), the squared magnitude
    # of the one-pass filter with the bilinear frequency warping.
    from rotorlab.diagnosis.crack import prepare_signal

    fs = 1000.0
    t = np.arange(0, 4, 1 / fs)
    for f in (20.0, 150.0, 250.0):
        y = prepare_signal(np.sin(2 * np.pi * f * t), fs, lowpass_hz=150.0)
        mid = slice(1000, 3000)
        gain = np.sqrt(2 * np.mean(y[mid] ** 2))
        ratio = np.tan(np.pi * f / fs) / np.tan(np.pi * 150.0 / fs)
        assert gain == pytest.approx(1 / (1 + ratio**8), rel=0.02)
    x = np.sin(2 * np.pi * 20 * t)
    noisy = prepare_signal(x, fs, snr_db=20.0, lowpass_hz=None, rng=0)
    assert 10 * np.log10(np.var(x) / np.var(noisy - x)) == pytest.approx(20.0, abs=0.3)


def test_crack_readings_depth_law_and_stiffness_ratio():
    """The two readings of "a 5 % crack": a/D = 0.05 through the Papadopoulos-Dimarogonas law
    (a much smaller stiffness loss, monotonic in depth) or dk_zeta/k = 0.05 directly."""
    from rotorlab.core.errors import ParameterError
    from rotorlab.core.spec import read_toml
    from rotorlab.data import path
    from rotorlab.diagnosis.crack_dataset import RunupCase, crack_spec

    table = read_toml(path("chapter3_runup.toml"))["crack"]
    assert crack_spec(table, RunupCase(depth_ratio=0.0)) is None
    direct = crack_spec(table, RunupCase(depth_ratio=0.05, crack_law="stiffness_ratio"))
    assert direct.loss_ratios() == pytest.approx((0.05, 0.0))
    law5 = crack_spec(table, RunupCase(depth_ratio=0.05)).loss_ratios()[0]
    law10 = crack_spec(table, RunupCase(depth_ratio=0.10)).loss_ratios()[0]
    assert 0 < law5 < law10 < 0.05
    with pytest.raises(ParameterError, match="crack_law"):
        crack_spec(table, RunupCase(depth_ratio=0.05, crack_law="linear"))
