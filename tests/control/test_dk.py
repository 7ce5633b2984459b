"""Tests of mu-synthesis by D-K iteration and controller reduction (rotorlab.control.dk)."""

import numpy as np
import pytest

import control
from rotorlab.control import dk, lti
from rotorlab.control.mu import Block, mu_bounds
from rotorlab.core.errors import ParameterError, UnstableError

BLOCKS = [Block("complex", 1), Block("complex", (2, 2))]


@pytest.fixture(scope="module")
def dk_result():
    P = dk.uncertain_mass_spring(wp=10.0, k_range=0.5)
    return P, dk.dk_iteration(P, 1, 1, BLOCKS, max_iter=4)


def test_fit_dscale_recovers_a_lead_lag():
    # Reference: the data come from a known stable minimum-phase 2nd-order scaling.
    w = np.logspace(-2, 3, 80)
    true = control.tf([3, 3 * 0.5], [1, 20]) * control.tf([1, 40], [1, 2])
    d = np.abs(true(1j * w))
    fit = dk.fit_dscale(w, d, order=2)
    assert np.max(np.abs(np.log(np.abs(fit(1j * w)) / d))) < 1e-3
    assert np.all(lti.poles(fit).real < 0)
    assert np.all(np.asarray(fit.zeros()).real < 0)


def test_dk_reduces_peak_mu_from_hinf_start(dk_result):
    P, res = dk_result
    # the H-infinity start (D = I) does not achieve robust performance; D-K does
    assert res.history[0] > 1.5
    assert res.peak_mu < 0.6 * res.history[0]
    assert res.robust_performance
    # independent re-evaluation of mu of the returned controller on a different grid
    cl = lti.closed_loop(P, res.controller, 1, 1)
    assert lti.is_stable(cl)
    chk = mu_bounds(cl, BLOCKS, omega=np.logspace(-1, 2.5, 90), n_random=20)
    assert chk.peak_upper == pytest.approx(res.peak_mu, rel=0.03)
    assert chk.peak_lower <= chk.peak_upper * (1 + 1e-6)


def test_complex_mu_is_conservative_for_the_real_stiffness(dk_result):
    # Reference: for one real scalar the gridded sweep (bisection on the destabilising
    # scale) is exact, and mixed mu (AB13MD, real block) must agree with it.
    P, res = dk_result
    cl = lti.closed_loop(P, res.controller, 1, 1)
    out = dk.real_vs_complex(cl, n_real=1)
    assert out["mu_mixed"] == pytest.approx(out["mu_sweep"], rel=0.02)
    assert out["mu_complex"] >= out["mu_mixed"] * (1 - 1e-6)   # AB13MD accuracy ~1e-8


def test_reduced_controller_keeps_stability_and_performance(dk_result):
    P, res = dk_result
    red = dk.reduce_controller(res.controller, 4, P, 1, 1, blocks=BLOCKS, max_increase=0.1)
    assert red.order == 4 and red.stable
    assert red.peak <= red.peak_full * 1.1


def test_uncertainty_range_including_an_unstable_plant_is_reported():
    # k (1 + 1.5 delta) < 0 at delta = -1: negative stiffness, the open loop is unstable.
    P = dk.uncertain_mass_spring(k_range=1.5)
    G = control.ss(P.A, P.B[:, :1], P.C[:1], P.D[:1, :1])
    with pytest.raises(UnstableError, match="unstable member"):
        dk.assert_family_stable(G, n_real=1)


def test_wrong_block_structure():
    P = dk.uncertain_mass_spring()
    with pytest.raises(ParameterError, match="block structure"):
        dk.dk_iteration(P, 1, 1, [Block("complex", 1)])


def test_real_vs_complex_on_a_lightly_damped_channel_matches_analytic():
    # Reference (analytic): M11 = k w^2/(s^2 + 2 zeta w s + w^2); a real delta destabilises at
    # k delta = 1 (stiffness loss), so real mu = k; complex mu = peak |M11| = k/(2 zeta sqrt(1-zeta^2)).
    k, w, zeta = 0.8, 50.0, 0.05
    N = control.ss(control.tf([k * w * w], [1, 2 * zeta * w, w * w]))
    out = dk.real_vs_complex(N, n_real=1)
    assert out["mu_sweep"] == pytest.approx(k, rel=1e-6)
    # certified peaks: at most rtol = 2e-3 above the exact value, never below it
    assert k <= out["mu_mixed"] <= k * (1 + 2.1e-3)
    exact_c = k / (2 * zeta * np.sqrt(1 - zeta**2))
    assert exact_c * (1 - 1e-9) <= out["mu_complex"] <= exact_c * (1 + 2.1e-3)
