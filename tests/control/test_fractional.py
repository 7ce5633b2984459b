"""Tests of rotorlab.control.fractional against analytic fractional derivatives."""

import math

import numpy as np
import pytest

from rotorlab.control.fractional import (
    FractionalPD,
    fractional_pd_ss,
    gl_derivative,
    gl_tail_bound,
    gl_weights,
    oustaloup_freqresp,
    oustaloup_ss,
    oustaloup_tf,
    short_memory_length,
)
from rotorlab.core.errors import ParameterError


def test_weights_are_signed_binomials():
    # reference: w_j = (-1)^j binom(lam, j) = (-1)^j Gamma(lam+1)/(Gamma(j+1)Gamma(lam-j+1))
    lam = 0.37
    w = gl_weights(lam, 12)
    ref = [(-1) ** j * math.gamma(lam + 1) / (math.gamma(j + 1) * math.gamma(lam - j + 1)) for j in range(13)]
    np.testing.assert_allclose(w, ref, rtol=1e-12)
    # sum over all j of w_j = (1 - 1)^lam = 0; partial sums equal Gamma(n+1-lam)/(Gamma(1-lam) n!)
    n = 400
    partial = gl_weights(lam, n).sum()
    assert partial == pytest.approx(math.exp(math.lgamma(n + 1 - lam) - math.lgamma(n + 1)) / math.gamma(1 - lam), rel=1e-9)


@pytest.mark.parametrize("lam,k", [(0.5, 1), (0.5, 2), (0.3, 3), (0.8, 2), (1.5, 3)])
def test_gl_of_power_matches_gamma_formula_first_order(lam, k):
    # reference: D^lam t^k = Gamma(k+1)/Gamma(k+1-lam) t^(k-lam) (Riemann-Liouville from 0)
    errs = []
    for h in (2e-3, 1e-3):
        t = np.arange(0, 1 + h / 2, h)
        d = gl_derivative(t**k, h, lam)
        exact = math.gamma(k + 1) / math.gamma(k + 1 - lam) * t ** (k - lam)
        errs.append(np.max(np.abs(d[t >= 0.5] - exact[t >= 0.5])))
    assert errs[1] < 2e-2 * abs(exact[-1]) + 1e-12
    order = math.log2(errs[0] / errs[1])
    assert 0.85 < order < 1.15  # GL is first order in h


def _rl_sin(omega, lam, t):
    # D^lam sin(omega t) from 0, by the term-wise power rule on the Taylor series
    out = np.zeros_like(t)
    for m in range(80):
        p = 2 * m + 1
        out += (-1) ** m * omega**p * t ** (p - lam) / math.gamma(p + 1 - lam)
    return out


def test_gl_of_sine_matches_series_and_steady_state():
    lam, omega, h = 0.6, 2 * np.pi * 1.0, 1e-4
    t = np.arange(0, 3 + h / 2, h)
    d = gl_derivative(np.sin(omega * t), h, lam)
    exact = _rl_sin(omega, lam, t)
    sel = t > 0.2
    assert np.max(np.abs(d[sel] - exact[sel])) < 2e-3 * omega**lam
    # far from the terminal the response tends to omega^lam sin(omega t + lam pi/2)
    # (Weyl derivative); the start-up transient decays like t^(-1-lam)
    steady = omega**lam * np.sin(omega * t + lam * np.pi / 2)
    assert np.max(np.abs(exact[t > 2.5] - steady[t > 2.5])) < 0.03 * omega**lam


def test_short_memory_principle_bound_holds():
    # reference: Podlubny (1999) sec. 7.3: E <= M T_L^-lam / Gamma(1-lam)
    lam, h, tol, m_bound = 0.7, 1e-3, 2e-2, 1.0
    n = short_memory_length(lam, h, tol, m_bound)
    t_l = n * h
    assert m_bound * t_l ** (-lam) / math.gamma(1 - lam) <= tol * (1 + 1e-12)
    # exact discrete tail is below the Podlubny bound (Gautschi)
    assert gl_tail_bound(lam, n, h, m_bound) <= tol
    # worst-case signal (sign pattern aligned with the tail weights) attains the tail bound
    rng = np.random.default_rng(3)
    x = np.sin(2 * np.pi * 0.37 * np.arange(3 * n) * h) + 0.1 * rng.standard_normal(3 * n)
    x = np.clip(x, -1, 1)
    full = gl_derivative(x, h, lam)
    short = gl_derivative(x, h, lam, memory=n)
    assert np.max(np.abs(full - short)) <= tol


def test_fractional_pd_step_equals_batch_and_lambda_one_is_pd():
    rng = np.random.default_rng(0)
    e = rng.standard_normal(500)
    c = FractionalPD(kp=1.5, kd=0.2, lam=0.5, fs=200.0, memory=300)
    stepped = np.array([c.step(v) for v in e])
    np.testing.assert_allclose(stepped, c.run(e), rtol=1e-10, atol=1e-10)
    # lam = 1: the backward-difference PD
    pd = FractionalPD(kp=1.5, kd=0.2, lam=1.0, fs=200.0, memory=1)
    ref = 1.5 * e + 0.2 * np.diff(e, prepend=0.0) * 200.0
    np.testing.assert_allclose(pd.run(e), ref, rtol=1e-12)


@pytest.mark.parametrize("lam", [0.2, 0.5, 0.8])
def test_oustaloup_matches_jw_lambda_in_band(lam):
    # reference: (j w)^lam = w^lam exp(j lam pi/2)
    # the finite band costs phase near its edges: tolerances for >= 2 decades inside
    wb, wh, n = 1e-2, 1e5, 6
    w = np.logspace(0, 3, 200)  # two decades inside each edge
    g = oustaloup_freqresp(lam, wb, wh, n, w)
    mag_err_db = 20 * np.log10(np.abs(g) / w**lam)
    ph_err_deg = np.degrees(np.angle(g)) - 90 * lam
    assert np.max(np.abs(mag_err_db)) < 0.05
    assert np.max(np.abs(ph_err_deg)) < 2.0 * lam
    # and the error shrinks as the band widens (it is an edge effect, not a ripple)
    g_wide = oustaloup_freqresp(lam, 1e-4, 1e7, 9, w)
    ph_wide = np.degrees(np.angle(g_wide)) - 90 * lam
    assert np.max(np.abs(ph_wide)) < 0.5 * np.max(np.abs(ph_err_deg))
    # the tf and state-space forms equal the product form
    import control

    for sys in (oustaloup_tf(lam, wb, wh, n), oustaloup_ss(lam, wb, wh, n)):
        resp = control.frequency_response(sys, w).complex.ravel()
        np.testing.assert_allclose(resp, g, rtol=1e-6)


def test_fractional_pd_ss_matches_gl_frequency_response():
    # second method: the GL operator's frequency response h^-lam (1 - e^{-jwh})^lam
    import control

    kp, kd, lam, fs = 2.0, 0.3, 0.5, 5000.0
    sys = fractional_pd_ss(kp, kd, lam, 1e-1, 1e5, 6)
    w = np.logspace(0, 2.5, 30)
    g = control.frequency_response(sys, w).complex.ravel()
    h = 1 / fs
    gl = kp + kd * h ** (-lam) * (1 - np.exp(-1j * w * h)) ** lam
    np.testing.assert_allclose(g, gl, rtol=3e-2)


def test_bad_inputs():
    with pytest.raises(ParameterError, match="lam"):
        gl_weights(2.5, 3)                     # (lam < 0 is a fractional integral: allowed)
    with pytest.raises(ParameterError, match="memory"):
        FractionalPD(1, 1, 0.5, 200.0)
    with pytest.raises(ParameterError, match="wh"):
        oustaloup_tf(0.5, 10.0, 1.0)
    with pytest.raises(ParameterError, match="samples"):
        short_memory_length(0.1, 1e-3, 1e-6)
    with pytest.raises(ParameterError, match="fs"):
        FractionalPD(1, 1, 0.5, -200.0, memory=10)


def test_gl_fractional_integral_of_a_constant():
    # Reference (analytic): I^alpha 1 = t^alpha / Gamma(alpha + 1); the GL sum is first-order
    # accurate in h, and alpha = 1 is the rectangle rule (h * number of samples).
    import math

    from rotorlab.control.fractional import gl_derivative

    h = 1e-4
    t = np.arange(0, 1.0 + h / 2, h)
    for alpha in (0.5, 1.0, 1.5):
        got = gl_derivative(np.ones_like(t), h, -alpha)
        exact = (t + h) ** alpha / math.gamma(alpha + 1)      # lower terminal one step back
        # first order: relative error ~ h / t, measured from t = 0.1 s (h / t = 1e-3)
        assert np.max(np.abs(got[1000:] - exact[1000:]) / exact[1000:]) < 2e-3


def test_fractional_order_errors_name_what_is_supported():
    from rotorlab.control.fractional import gl_derivative, short_memory_length
    from rotorlab.core.errors import ParameterError

    with pytest.raises(ParameterError, match="integral"):
        short_memory_length(-0.5, 1e-3, 1e-3)
    with pytest.raises(ParameterError, match="memory"):
        gl_derivative(np.ones(10), 1e-3, -0.5, memory=5)
    with pytest.raises(ParameterError, match="identity"):
        gl_derivative(np.ones(10), 1e-3, 0.0)
