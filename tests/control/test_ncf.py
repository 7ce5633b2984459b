"""Tests of Glover-McFarlane loop shaping (rotorlab.control.ncf)."""

import numpy as np
import pytest

import control
from rotorlab.control import hinf, ncf
from rotorlab.core.errors import ParameterError


def test_integrator_margin_is_one_over_sqrt2():
    # Reference: b_max(1/s) = 1/sqrt(2) (McFarlane & Glover 1990, scalar Riccatis X = Z = 1).
    res = ncf.ncfsyn(control.tf([1], [1, 0]), factor=1.1)
    assert res.b_max == pytest.approx(1 / np.sqrt(2), rel=1e-10)
    assert res.b_achieved >= 1 / res.gamma * (1 - 1e-6)
    assert res.b_achieved <= res.b_max * (1 + 1e-6)


@pytest.mark.parametrize("a,k", [(1.0, 2.0), (-0.5, 1.0), (3.0, 0.2)])
def test_first_order_closed_form(a, k):
    # Reference: G = k/(s + a): X = -a + sqrt(a^2 + k^2), Z = X / k^2.
    ref = np.sqrt(1 + (np.sqrt(a * a + k * k) - a) ** 2 / k**2)
    assert ncf.ncf_gamma_min(control.tf([k], [1, a])) == pytest.approx(ref, rel=1e-9)


def test_skogestad_postlethwaite_example_9_3():
    # Reference: Skogestad & Postlethwaite (2005), Example 9.3 (disturbance process,
    # W1 = (s + 2)/s): gamma_min = 2.34.
    G = control.tf(200, [10, 1]) * control.tf(1, [0.05, 1]) ** 2
    res = ncf.ncfsyn(G, W1=control.tf([1, 2], [1, 0]))
    assert res.gamma_min == pytest.approx(2.34, abs=0.005)
    assert res.b_achieved >= 1 / res.gamma * (1 - 1e-6)


def test_riccati_gamma_agrees_with_hinf_bisection():
    # Second method: gamma_min from the Riccati formula vs gamma bisection with SB10FD on the
    # four-block problem ||[I; K](I - G K)^-1 [I G]|| (equal for normalised coprime factors).
    G = control.ss(control.tf([1, 0.5], [1, 0.2, 9]) + control.tf([0.3], [1, 0.1, 36]))
    A, B, C = G.A, G.B, G.C
    n = A.shape[0]
    P = control.ss(A, np.hstack([np.zeros((n, 1)), B, B]), np.vstack([C, np.zeros((1, n)), C]),
                   np.array([[1.0, 0, 0], [0, 0, 1], [1, 0, 0]]))
    g_bis = hinf.hinf_syn(P, 1, 1, rtol=1e-4).gamma_opt
    assert ncf.ncf_gamma_min(G) == pytest.approx(g_bis, rel=2e-3)


def test_observer_form_achieves_the_level():
    # Reference: S&P eq. 9.90-9.91: the observer-form controller also guarantees b >= 1/gamma.
    G = control.tf([1], [1, 0.02, 1]) * control.tf([1], [0.1, 1])
    res = ncf.ncfsyn(G, W1=2.0, factor=1.2, form="observer")
    assert res.b_achieved >= 1 / res.gamma * (1 - 1e-6)


def test_bad_factor():
    with pytest.raises(ParameterError, match="factor"):
        ncf.ncfsyn(control.tf([1], [1, 0]), factor=0.9)


def _first_order_margin(a, k, kc):
    # Reference (closed form, independent of the state-space computation): for SISO G and a
    # static gain K (u = -kc y) the four-block norm is rank one, so pointwise
    # b(jw)^2 = |1 + G kc|^2 / ((1 + |G|^2)(1 + kc^2)); for G = k/(s + a) with u = w^2 this is
    # (u + p) / ((u + q)(1 + kc^2)), p = (a + k kc)^2, q = a^2 + k^2, minimal at u = 0 (p < q)
    # or u -> inf (p > q).
    p, q = (a + k * kc) ** 2, a * a + k * k
    return np.sqrt(min(p / q, 1.0) / (1.0 + kc * kc))


@pytest.mark.parametrize("a,k,kc", [(1.0, 2.0, 0.5), (1.0, 2.0, 2.0), (-0.5, 1.0, 1.5), (0.0, 1.0, 1.0)])
def test_margin_of_first_order_loop_matches_closed_form(a, k, kc):
    G = control.tf([k], [1, a])
    ref = _first_order_margin(a, k, kc)
    assert ncf.ncf_margin(G, kc) == pytest.approx(ref, rel=1e-3)
    # the same loop written as a positive-feedback controller
    assert ncf.ncf_margin(G, -kc, positive=True) == pytest.approx(ref, rel=1e-3)


def test_positive_feedback_controller_without_positive_is_refused():
    # u = +K y with K = -2 is the stable loop above; under the default negative-feedback
    # convention it is unstable (pole at s = +3) but stable with the other sign: refused, not 0.
    G = control.tf([2.0], [1, 1.0])
    with pytest.raises(ParameterError, match="positive=True"):
        ncf.ncf_margin(G, -2.0)
    assert ncf.ncf_margin(G, -2.0, positive=False) == 0.0  # explicit sign: margin 0 (unstable)
    # a loop unstable with both signs still has margin 0
    assert ncf.ncf_margin(control.tf([1.0], [1, -1.0, 1.0]), 0.0) == 0.0


def test_margin_takes_the_sign_from_an_ncf_design():
    # Reference: b(Gs, Ks) of the design (positive feedback on the shaped plant) equals the
    # margin of the returned negative-feedback controller on the plant when W1 = W2 = I.
    G = control.tf([1], [1, 0.02, 1]) * control.tf([1], [0.1, 1])
    res = ncf.ncfsyn(G, factor=1.2)
    assert ncf.ncf_margin(G, res) == pytest.approx(res.b_achieved, rel=1e-3)
    with pytest.raises(ParameterError, match="positive=True"):
        ncf.ncf_margin(G, res.Ks)


def test_feedback_sign_conventions():
    # Reference: MATLAB's ncfsyn returns K for positive feedback (u = +K y); ours defaults to
    # negative feedback. Both close the same stable loop: 1 - G Kpos = 1 + G Kneg.
    import control
    from rotorlab.control import lti
    from rotorlab.control.ncf import ncfsyn

    G = control.tf([1.0], [1.0, 0.2, 1.0])
    neg = ncfsyn(G, W1=2.0)
    pos = ncfsyn(G, W1=2.0, feedback="positive")
    assert neg.feedback == "negative" and pos.summary()["feedback"] == "positive"
    w = np.logspace(-2, 2, 50)
    kn = lti.freq_response(neg.controller, w)[:, 0, 0]
    kp = lti.freq_response(pos.controller, w)[:, 0, 0]
    assert np.allclose(kp, -kn, rtol=1e-10, atol=1e-12)
    assert lti.is_stable(control.feedback(control.ss(G), pos.controller, sign=+1))
    assert lti.is_stable(control.feedback(control.ss(G), neg.controller, sign=-1))
    with pytest.raises(Exception, match="feedback"):
        ncfsyn(G, feedback="up")
