"""Tests of rotorlab.diagnosis.steady (Appendix A: AHE and multi-sine excitation)."""

import numpy as np
import pytest

from rotorlab.core.errors import ParameterError
from rotorlab.diagnosis.steady import (
    ahe_excitation,
    amplitude_spectrum,
    compare_lines,
    find_combination_lines,
    multisine_excitation,
    steady_response,
)


def _synthetic(lines, fs=1000.0, dur=2.0, noise=1e-5, seed=0):
    t = np.arange(int(fs * dur)) / fs
    x = sum(a * np.cos(2 * np.pi * f * t + 0.3 * i) for i, (f, a) in enumerate(lines))
    return amplitude_spectrum(x + noise * np.random.default_rng(seed).normal(size=t.size), fs)


def test_spectrum_amplitude_of_known_tones():
    f, a = _synthetic([(27.0, 2.0), (45.5, 0.5)], noise=0.0)
    assert a[np.argmin(np.abs(f - 27.0))] == pytest.approx(2.0, rel=1e-9)
    assert a[np.argmin(np.abs(f - 45.5))] == pytest.approx(0.5, rel=1e-9)


def test_combination_finder_on_known_lattice():
    # Known lines: spin 27, input 18, combinations 9 = 27-18, 45 = 27+18, 63 = 27+2*18,
    # harmonic 54 = 2*27; an off-lattice line at 50.5 Hz; white noise 1e-5.
    lines = [(27.0, 1.0), (18.0, 0.8), (9.0, 0.01), (45.0, 0.02), (63.0, 0.005), (54.0, 0.05),
             (50.5, 0.01)]
    f, a = _synthetic(lines)
    found = find_combination_lines(f, a, [27.0, 18.0], inputs_hz=[18.0], fmax_hz=150.0)
    got = {ln.frequency_hz: (ln.kind, ln.orders) for ln in found}
    assert set(got) == {9.0, 18.0, 27.0, 45.0, 50.5, 54.0, 63.0}
    assert got[9.0] == ("combination", (1, -1))
    assert got[45.0] == ("combination", (1, 1))
    assert got[63.0] == ("combination", (1, 2))
    assert got[54.0] == ("nX", (2, 0))
    assert got[18.0][0] == "input"
    assert got[50.5] == ("unmatched", None)
    amp = {ln.frequency_hz: ln.amplitude for ln in found}
    assert amp[63.0] == pytest.approx(0.005, rel=0.05)


def test_finder_respects_noise_floor():
    f, a = _synthetic([(27.0, 1.0), (45.0, 1e-5)], noise=1e-4)
    assert [ln.frequency_hz for ln in find_combination_lines(f, a, [27.0, 18.0])] == [27.0]


def test_excitation_definitions():
    ms = multisine_excitation([3, 15, 27, 39], [0, 90, 180, 270], amplitude_n=2.0)
    t = np.array([0.0])
    assert ms.force(t)[0] == pytest.approx(2.0 * (1 + 0 - 1 + 0), abs=1e-12)
    assert ahe_excitation(18.0).frequencies_hz == (18.0,)
    from rotorlab.diagnosis.steady import Excitation

    with pytest.raises(ParameterError):
        Excitation((1.0, 2.0), (1.0,), (0.0,))


def test_linear_healthy_rotor_is_superposition():
    # Reference: a linear rotor's steady response to the AHE tone is |H(18 Hz)| x force, with
    # H the receptance from rotorlab.rotor.frf (frequency-domain solution, independent of the
    # time integration); and no other lines than the input and 1X appear.
    from rotorlab.diagnosis.crack import default_dmsdm_spec
    from rotorlab.rotor.dmsdm import build_dmsdm_model
    from rotorlab.rotor.frf import frf

    t, x = steady_response(27.0, ahe_excitation(18.0, 20.0), settle_s=4.0, record_s=2.0)
    f, a = amplitude_spectrum(x, 1000.0)
    h = frf(build_dmsdm_model(default_dmsdm_spec()), ["disk1.v"], ["disk1.v"], [18.0])
    ref = abs(h.data["H"].values[0, 0, 0]) * 20.0
    assert a[np.argmin(np.abs(f - 18.0))] == pytest.approx(ref, rel=0.02)
    kinds = {ln.kind for ln in find_combination_lines(f, a, [27.0, 18.0], inputs_hz=[18.0],
                                                      min_rel_db=-80.0)}
    assert kinds <= {"input", "nX"}


def test_cracked_rotor_shows_harmonics_and_combinations():
    # A breathing crack (parametric 2X stiffness) produces 2X and r X + s Omega2 lines.
    t, xh = steady_response(27.0, ahe_excitation(18.0), settle_s=3.0, record_s=2.0)
    _, xc = steady_response(27.0, ahe_excitation(18.0), depth_ratio=0.4, settle_s=3.0,
                            record_s=2.0)
    f, ah = amplitude_spectrum(xh, 1000.0)
    _, ac = amplitude_spectrum(xc, 1000.0)
    kw = dict(inputs_hz=[18.0], min_rel_db=-100.0, fmax_hz=150.0)
    lc = find_combination_lines(f, ac, [27.0, 18.0], **kw)
    lh = find_combination_lines(f, ah, [27.0, 18.0], **kw)
    assert any(ln.orders == (2, 0) for ln in lc)
    assert any(ln.kind == "combination" for ln in lc)
    cmp = compare_lines(f, ah, ac, lh, lc)
    assert cmp["n_cracked"] > cmp["n_healthy"]
    assert cmp["max_abs_delta_db"] > 6.0


def test_weak_crack_line_judged_against_local_floor():
    # Issue 11: a combination line 80 dB below the excitation's response but 40 dB above the
    # local noise floor is a line (the Appendix-A study's settings: 20 dB over the running
    # median, no cut relative to the largest); a -60 dB cut relative to the largest drops it.
    from rotorlab.cases.diagnosis_ch3 import LINE_SNR_DB
    from rotorlab.diagnosis.steady import amplitude_spectrum, find_combination_lines

    fs, t = 1000.0, np.arange(2000) / 1000.0
    x = (np.cos(2 * np.pi * 27 * t) + np.cos(2 * np.pi * 18 * t) + 1e-4 * np.cos(2 * np.pi * 45 * t)
         + 1e-6 * np.random.default_rng(0).normal(size=t.size))
    f, a = amplitude_spectrum(x, fs)
    kw = dict(inputs_hz=(18.0,), fmax_hz=150.0)
    found = find_combination_lines(f, a, [27, 18], snr_db=LINE_SNR_DB, min_rel_db=-300.0, **kw)
    assert 45.0 in [ln.frequency_hz for ln in found if ln.kind == "combination"]
    cut = find_combination_lines(f, a, [27, 18], snr_db=LINE_SNR_DB, min_rel_db=-60.0, **kw)
    assert 45.0 not in [ln.frequency_hz for ln in cut]
