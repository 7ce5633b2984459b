"""Tests of mixed-mu (D,G-K) synthesis (rotorlab.control.dgk)."""

import numpy as np
import pytest

import control
from rotorlab.control import dgk, dk, lti
from rotorlab.control.mu import Block, mu_bounds
from rotorlab.control.mu_peak import mu_peak

CPLX = [Block("complex", 1), Block("complex", (2, 2))]
MIXED = [Block("real", 1), Block("complex", (2, 2))]


@pytest.fixture(scope="module")
def designs():
    # stiffness k (1 + 0.95 delta), performance weight 16: D-K (stiffness treated as complex)
    # cannot show robust performance, D,G-K (stiffness real) can.
    P = dk.uncertain_mass_spring(wp=16.0, k_range=0.95)
    return P, dk.dk_iteration(P, 1, 1, CPLX, max_iter=4), dgk.dgk_iteration(P, 1, 1, MIXED, max_iter=3)


def test_fit_complex_recovers_a_stable_system():
    # Reference: data from a known stable second-order system.
    w = np.logspace(-1, 2, 80)
    true = control.tf([1.0, 5.0], [1.0, 3.0, 2.0])
    fit = dgk.fit_complex(w, true(1j * w), n_poles=12)
    assert np.max(np.abs(fit(1j * w) - true(1j * w)) / np.abs(true(1j * w))) < 1e-2
    assert np.all(lti.poles(fit).real < 0)


@pytest.mark.slow
def test_dgk_shows_robust_performance_where_dk_cannot(designs):
    P, rdk, rdg = designs
    cl_dk = lti.closed_loop(P, rdk.controller, 1, 1)
    assert rdk.peak_mu > 1.0                                   # complex-mu D-K: no RP
    assert mu_peak(cl_dk, MIXED).peak > 1.0                    # its controller: no RP either
    assert rdg.robust_performance and rdg.peak_mu < 1.0
    cl = lti.closed_loop(P, rdg.controller, 1, 1)
    assert lti.is_stable(cl)
    # second method: mu_bounds (certified, with certified lower bounds) on another grid
    chk = mu_bounds(cl, MIXED, omega=np.logspace(-1, 2.5, 30), n_random=3)
    assert chk.peak_upper < 1.0
    assert chk.peak_lower <= chk.peak_upper
    # independent consequence of RP with a real stiffness: for every real delta in [-1, 1]
    # the loop is stable and its performance channels have H-inf norm < 1 (brute-force grid)
    A, B, C, D = (np.asarray(getattr(cl, k), float) for k in "ABCD")
    for delta in np.linspace(-1, 1, 21):
        Acl = A + delta * np.outer(B[:, 0], C[0]) / (1 - delta * D[0, 0])
        Bp = B[:, 1:] + delta * np.outer(B[:, 0], D[0, 1:]) / (1 - delta * D[0, 0])
        Cp = C[1:] + delta * np.outer(D[1:, 0], C[0]) / (1 - delta * D[0, 0])
        Dp = D[1:, 1:] + delta * np.outer(D[1:, 0], D[0, 1:]) / (1 - delta * D[0, 0])
        s = control.ss(Acl, Bp, Cp, Dp)
        assert lti.is_stable(s)
        assert lti.peak_gain(s).peak < 1.0


def test_nominal_performance_bound_limits_robust_performance():
    # Reference: mu_RP >= ||M22||_inf >= gamma_opt of the nominal problem (any structure with
    # a full performance block), so a weight 40x too demanding makes RP impossible.
    P = dk.uncertain_mass_spring(wp=400.0, k_range=0.5, wu=1.0)
    nb = dgk.nominal_performance_bound(P, 1, 1, 1, 1)
    assert nb["gamma_lower"] > 1.0 and not nb["robust_performance_possible"]
    r = dk.dk_iteration(P, 1, 1, CPLX, max_iter=1)
    assert r.peak_mu >= nb["gamma_lower"] * (1 - 1e-3)
