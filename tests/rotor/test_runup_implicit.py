"""Implicit HHT-alpha run-up integrator (issue 12).

References: the closed-form forced response of a damped oscillator (Jeffcott rotor at
constant speed); the method's second order (error ratio ~4 when the fixed step halves);
the explicit DOP853 path at tight tolerance on a full FE rotor run-up through a critical
speed (second method); for the Arnoldi eigen-path, the dense eigen-solution.
"""

import sys
from pathlib import Path

import numpy as np
import pytest

from rotorlab.core.errors import ParameterError
from rotorlab.rotor.fe import build_fe_model
from rotorlab.rotor.runup.implicit import hht_integrate
from rotorlab.rotor.runup.profile import ChirpProfile, ConstantProfile, profile_tables
from rotorlab.rotor.runup.simulate import RunupSpec, choose_method, simulate_runup

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "benchmarks"))
from bench_runup_implicit import rotor_spec  # noqa: E402

M_, C_, K_ = 5.0, 225.0, 1e5
ME, W = 4.5e-4, 2 * np.pi * 17.0


def _analytic(t):
    wn = np.sqrt(K_ / M_)
    s = C_ / (2 * M_)
    wd = np.sqrt(wn**2 - s**2)
    F = ME * W**2 / M_
    den = (wn**2 - W**2) ** 2 + (2 * s * W) ** 2
    A, B = F * (wn**2 - W**2) / den, F * 2 * s * W / den
    C1 = -A
    C2 = (s * C1 - B * W) / wd
    return A * np.cos(W * t) + B * np.sin(W * t) + np.exp(-s * t) * (C1 * np.cos(wd * t) + C2 * np.sin(wd * t))


def _jeffcott(t, rtol, h0, adaptive, alpha=-0.05):
    tb, wb, pb = profile_tables(ConstantProfile(speed_hz=17.0))
    z = np.zeros((2, 2))
    out = hht_integrate(M_ * np.eye(2), C_ * np.eye(2), z, K_ * np.eye(2), np.zeros(2), tb, wb, pb,
                        np.array([[0, 1]]), np.array([[ME, 0.0]]), np.zeros(2), np.zeros(2), t,
                        np.array([0, 1]), 0.0, float(t[-1]), rtol, 1e-14, h0, 1e-2, alpha,
                        10**7, adaptive, 10.0)
    return out


def test_jeffcott_closed_form():
    t = np.linspace(0, 0.5, 1001)
    Y, status, *_ = _jeffcott(t, 1e-8, 1e-4, True)
    x = _analytic(t)
    assert status == 0
    assert np.max(np.abs(Y[:, 0] - x)) / np.max(np.abs(x)) < 1e-5
    # the forward circular orbit: v(t) = u(t - 1/4 period) once the transient has decayed
    late = t > 0.3
    y_lag = np.interp(t[late] - 0.25 * 2 * np.pi / W, t, Y[:, 0])
    assert np.max(np.abs(Y[late, 1] - y_lag)) < 1e-3 * np.max(np.abs(x))


def test_second_order_with_fixed_steps():
    t = np.linspace(0, 0.2, 201)
    x = _analytic(t)
    errs = []
    for h in (2e-4, 1e-4):
        Y, status, *_ = _jeffcott(t, 1.0, h, False, alpha=0.0)
        errs.append(np.max(np.abs(Y[:, 0] - x)))
    assert 3.5 < errs[0] / errs[1] < 4.5


@pytest.fixture(scope="module")
def fe_model():
    return build_fe_model(rotor_spec(9))


def _spec(method, rtol, atol=1e-13):
    return RunupSpec(profile=ChirpProfile(start_hz=12.0, end_hz=17.0, duration_s=0.12),
                     rtol=rtol, atol=atol, sample_rate_hz=2000, gravity=False,
                     initial_state="zero", output_stations=["d1", "d2"], method=method)


@pytest.mark.slow
def test_full_fe_runup_matches_explicit_reference(fe_model):
    ref = simulate_runup(fe_model, _spec("explicit", 1e-9, 1e-15))
    imp = simulate_runup(fe_model, _spec("implicit", 1e-7))
    assert imp.data.attrs["info"]["integrator"] == "HHT-alpha"
    xr = ref.data["displacement"].values
    err = np.max(np.abs(imp.data["displacement"].values - xr)) / np.max(np.abs(xr))
    assert err < 1e-4        # measured 6e-6 (global error ~ 50 x rtol)
    assert not np.any(np.isnan(imp.data["displacement"].values))


def test_method_choice_and_refusal(fe_model):
    from rotorlab.rotor.bearing import BallBearingSpec

    assert choose_method(fe_model, _spec("auto", 1e-5), nonlinear=False) == "implicit"
    assert choose_method(fe_model, _spec("auto", 1e-5), nonlinear=True) == "explicit"
    with pytest.raises(ParameterError, match="implicit"):
        choose_method(fe_model, _spec("implicit", 1e-5), nonlinear=True)
    with pytest.raises(ParameterError, match="implicit"):
        simulate_runup(fe_model, _spec("implicit", 1e-5),
                       bearing=BallBearingSpec(inner_station="b0", outer_station="b1"))


def test_arnoldi_eigen_path_equals_dense(monkeypatch):
    import rotorlab.rotor.modal as mm
    from rotorlab.rotor.campbell import campbell

    m = build_fe_model(rotor_spec(24))   # 100 DOFs: 200 states >= ARNOLDI_MIN_STATES
    sp = np.linspace(0.0, 60.0, 4)
    a = campbell(m, sp, n_whirls=6)
    monkeypatch.setattr(mm, "ARNOLDI_MIN_STATES", 10**9)
    b = campbell(m, sp, n_whirls=6)
    np.testing.assert_allclose(a.data["freq_hz"].values, b.data["freq_hz"].values, rtol=1e-8)
    np.testing.assert_allclose(a.data["damping_ratio"].values, b.data["damping_ratio"].values,
                               rtol=0, atol=1e-9)
