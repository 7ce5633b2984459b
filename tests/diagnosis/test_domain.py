"""Domain checks before a crack verdict (rotorlab.diagnosis.domain, diagnose_recording).

The records are synthetic run-ups whose content is known by construction: the 1X response of
two modes (30 and 46.7 Hz, the bundled detector's machine) to an unbalance force ``~ spin^2``
(quasi-static receptance of each mode), plus white noise. Each test changes one property and
checks that the verdict is "cannot judge" for the right reason.
"""

import numpy as np
import pytest

from rotorlab.diagnosis import domain as dom
from rotorlab.diagnosis.diagnose import CANNOT_JUDGE, diagnose_recording
from rotorlab.diagnosis.signal_io import Recording


def _runup(f_modes=(30.0, 46.7), rate=4.0, dur=15.0, fs=1000.0, noise=0.003, seed=0):
    t = np.arange(0, dur, 1 / fs)
    sp = rate * t
    phase = 2 * np.pi * np.cumsum(sp) / fs
    x = np.zeros_like(t)
    for fm in f_modes:
        h = sp**2 / (fm**2 - sp**2 + 2j * 0.02 * fm * sp)  # unbalance response of one mode
        x += np.real(h * np.exp(1j * phase))
    x = x * 1e-6
    rms = np.std(x)
    return t, sp, x + np.random.default_rng(seed).normal(0, noise * rms, t.size)


def _diag(t, sp, x, **kw):
    return diagnose_recording(Recording(t, sp, {"disk1.v": x}), **kw)


def test_coast_down_cannot_judge():
    t, sp, x = _runup()
    d = _diag(t, sp[::-1].copy(), x[::-1].copy())
    assert d.verdict == CANNOT_JUDGE and d.issues[0].check == "speed_direction"
    assert "coast-down" in d.issues[0].reason and "run-up" in d.issues[0].fix


def test_rpm_read_as_hz_is_a_unit_problem():
    # The speed channel in rpm read as Hz: the vibration's main line sits at 1/60 of it.
    t, sp, x = _runup()
    d = _diag(t, sp * 60.0, x)
    assert d.verdict == CANNOT_JUDGE and d.issues[0].check == "speed_unit"
    assert "--speed-unit rpm" in d.issues[0].fix


def test_order_estimate_is_one_on_a_1x_record():
    # Reference: by construction the record's only line is at 1X of the speed.
    t, sp, x = _runup()
    r, n = dom.dominant_order(t, sp, x)
    assert n > 20 and r == pytest.approx(1.0, abs=0.05)


def test_machine_twice_as_fast_outside_calibration():
    # Criticals at twice the calibration's (60, 93 Hz), run-up at 8 Hz/s to 120 Hz.
    t, sp, x = _runup(f_modes=(60.0, 93.4), rate=8.0)
    d = _diag(t, sp, x)
    assert d.verdict == CANNOT_JUDGE and d.issues[0].check == "criticals"
    np.testing.assert_allclose(d.criticals_hz, [60.0, 93.4], rtol=0.05)


def test_pure_noise_cannot_judge():
    rng = np.random.default_rng(1)
    t = np.arange(0, 15, 1e-3)
    d = _diag(t, 4.0 * t, rng.normal(0, 1e-6, t.size))
    assert d.verdict == CANNOT_JUDGE
    assert d.issues[0].check in ("criticals", "one_x_line")
    d2 = _diag(t, 4.0 * t, rng.normal(0, 1e-6, t.size), criticals_hz=[30.0, 46.7])
    assert d2.verdict == CANNOT_JUDGE and d2.issues[0].check == "one_x_line"


def test_wrong_speed_rate_cannot_judge():
    t, sp, x = _runup(rate=2.0, dur=30.0)
    d = _diag(t, sp, x, criticals_hz=[30.0, 46.7])
    assert d.verdict == CANNOT_JUDGE and d.issues[0].check == "speed_rate"


def test_record_starting_inside_region_ii_cannot_judge():
    t, sp, x = _runup()
    keep = t >= 3.0
    d = _diag(t[keep] - 3.0, sp[keep], x[keep], criticals_hz=[30.0, 46.7])
    assert d.verdict == CANNOT_JUDGE and d.issues[0].check == "speed_range"


def test_pure_1x_run_up_is_judged_healthy():
    # A healthy linear rotor (1X only, criticals inside the calibration) is judged, and not
    # called cracked: its 2X/3X ratios are zero within their own noise deviation.
    t, sp, x = _runup(noise=0.01)
    d = _diag(t, sp, x)
    assert d.judged and d.verdict == "no crack detected", d.explanation()
    assert d.margin < 0 and d.driver in d.features
    assert d.false_alarm["n"] > 0


@pytest.mark.slow
def test_quieter_sensor_does_not_make_a_healthy_rotor_cracked():
    # Issue 11: the old detector flagged 29/30 healthy rotors at 50 dB and all at 60 dB.
    # Fresh rotor variations (seed 9999, never used in calibration) with the bundled detector
    # at whole-run-up SNR 45, 60 dB and without noise: not flagged; the same rotors with an
    # a/D = 0.075 crack: flagged at every SNR (the issue's detection goal). Reference: the
    # simulated truth (healthy / cracked by construction).
    from dataclasses import replace

    from rotorlab.diagnosis.crack import default_detector_path
    from rotorlab.diagnosis.crack_cache import REGION_II_OFFSET_DB, noisy_record, simulate_region_ii
    from rotorlab.diagnosis.crack_dataset import sample_cases
    from rotorlab.diagnosis.line_ratio import LineRatioDetector

    det, _ = LineRatioDetector.load(default_detector_path())
    for case in sample_cases(2, (), True, True, 9999):
        for depth, want in ((0.0, "no crack detected"), (0.075, "CRACK DETECTED")):
            run = simulate_region_ii(replace(case, depth_ratio=depth))
            for snr in (45.0, 60.0, None):
                t, sp, y = noisy_record(run, None if snr is None else snr - REGION_II_OFFSET_DB,
                                        seed=7)
                d = diagnose_recording(Recording(t, sp, {"disk1.v": y}), det,
                                       criticals_hz=run["criticals_hz"], lowpass_hz=None)
                assert d.verdict == want, (depth, snr, d.explanation())
