"""Tests of the mu bounds (rotorlab.control.mu) against structures with known mu."""

import numpy as np
import pytest

import control
from rotorlab.control.mu import Block, mu_bounds, mu_lower, mu_upper, mu_upper_lmi
from rotorlab.core.errors import ParameterError


def rand_complex(n, seed):
    rng = np.random.default_rng(seed)
    return rng.normal(size=(n, n)) + 1j * rng.normal(size=(n, n))


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_full_complex_block_mu_is_sigma_max(seed):
    # Reference: one full complex block -> mu = sigma_max(M) (Packard & Doyle 1993).
    M = rand_complex(4, seed)
    smax = np.linalg.norm(M, 2)
    assert mu_upper(M, [Block("complex", 4)])[0] == pytest.approx(smax, rel=1e-6)
    lo, Dl = mu_lower(M, [Block("complex", 4)])
    assert lo == pytest.approx(smax, rel=1e-6)
    # certificate: det(I - M Delta) = 0 with sigma(Delta) = 1/lo
    assert np.linalg.svd(np.eye(4) - M @ Dl, compute_uv=False)[-1] < 1e-9
    assert np.linalg.norm(Dl, 2) == pytest.approx(1 / lo, rel=1e-9)


def test_repeated_scalar_mu_is_spectral_radius():
    # Reference: Delta = delta I -> mu = rho(M).
    M = rand_complex(4, 5)
    rho = np.max(np.abs(np.linalg.eigvals(M)))
    assert mu_lower(M, [Block("scalar", 4)])[0] == pytest.approx(rho, rel=1e-9)
    assert mu_upper_lmi(M, [Block("scalar", 4)], rtol=1e-5) == pytest.approx(rho, rel=2e-3)


@pytest.mark.parametrize("blocks", [
    [Block("complex", 1)] * 4,
    [Block("complex", 2), Block("complex", 2)],
    [Block("real", 1), Block("real", 1), Block("complex", 2)],
])
def test_bounds_bracket_and_two_upper_bound_methods_agree(blocks):
    # Second method: own D,G-scaling LMI (cvxpy) vs SLICOT AB13MD.
    M = rand_complex(4, 7)
    up = mu_upper(M, blocks)[0]
    up_lmi = mu_upper_lmi(M, blocks, rtol=1e-5)
    lo, Dl = mu_lower(M, blocks)
    assert up_lmi == pytest.approx(up, rel=3e-3)
    assert lo <= up * (1 + 1e-6)              # AB13MD bound is accurate to ~1e-8
    assert lo >= 0.9 * up                       # gap measured: < 10 % here
    assert np.linalg.svd(np.eye(4) - M @ Dl, compute_uv=False)[-1] < 1e-8


def test_nonsquare_performance_block_is_padded():
    # Reference: one full 1x2 block (Delta maps 2 outputs of M to 1 input) -> sigma_max(M).
    M = np.array([[1.0 + 1j], [2.0]])            # 2 rows (z), 1 column (w)
    assert mu_upper(M, [Block("complex", (1, 2))])[0] == pytest.approx(np.linalg.norm(M, 2), rel=1e-6)


def test_frequency_sweep_of_a_loop():
    # Reference: for a SISO channel, complex mu = |M(jw)|, peak = H-infinity norm.
    g = control.ss(control.tf([4], [1, 0.4, 4]))
    res = mu_bounds(g, [Block("complex", 1)], omega=np.linspace(0.1, 4, 150), n_random=5)
    assert res.peak_upper == pytest.approx(float(control.linfnorm(g)[0]), rel=2e-3)
    # grid values: lower = upper = |g| (rel 1e-9); certified peak within rtol = 2e-3 above
    assert res.peak_lower == pytest.approx(res.summary()["peak_upper_grid"], rel=1e-9)
    assert res.summary()["peak_upper_grid"] <= res.peak_upper <= res.peak_lower * (1 + 2.1e-3)
    assert res.summary()["gap_at_peak"] < 1e-9


def test_bad_structure():
    with pytest.raises(ParameterError, match="block structure"):
        mu_upper(np.eye(3), [Block("complex", 2)])
    with pytest.raises(ParameterError, match="mu_upper_lmi"):
        mu_upper(np.eye(2), [Block("scalar", 2)])
    with pytest.raises(ParameterError, match="kind"):
        mu_upper(np.eye(2), [Block("banana", 2)])


def test_sweep_with_repeated_scalar_uses_lmi():
    # Reference: Delta = delta I_2 -> mu(M(jw)) = rho(M(jw)) at every frequency.
    sys = control.ss([[-1.0, 0.0], [0.0, -2.0]], [[1.0, 0.5], [0.0, 1.0]], [[1.0, 0.0], [0.3, 1.0]],
                     np.zeros((2, 2)))
    w = np.array([0.1, 1.0, 3.0])
    res = mu_bounds(sys, [Block("scalar", 2)], omega=w, n_random=20)
    from rotorlab.control.lti import freq_response

    rho = [np.max(np.abs(np.linalg.eigvals(h))) for h in freq_response(sys, w)]
    assert np.allclose(res.data["upper"].values, rho, rtol=3e-3)
    assert np.allclose(res.data["lower"].values, rho, rtol=1e-9)


# ------------------------------------------------------------ certified peak (issue 13)
def narrow_real_peak(b=2.0, w0=3.0, zeta=1e-4):
    # M(jw) = j b w / (w0^2 - w^2 + 2 j zeta w0 w) is real only at w = w0 (and 0, where it is 0):
    # real mu is |M(j w0)| = b / (2 zeta w0) there and 0 at every other frequency.
    return control.ss(control.tf([b, 0], [1, 2 * zeta * w0, w0 ** 2])), b / (2 * zeta * w0)


def test_certified_real_mu_finds_a_peak_between_grid_points():
    # Reference (analytic): the narrow real-mu peak above; the grid avoids w0 on purpose.
    from rotorlab.control.mu_peak import mu_peak, real_stability_margin

    sys, exact = narrow_real_peak()
    grid = np.linspace(0.1, 10, 200)
    assert not np.any(np.isclose(grid, 3.0, rtol=1e-3))
    gridded = max(mu_upper(h, [Block("real", 1)])[0] for h in
                  __import__("rotorlab.control.lti", fromlist=["x"]).freq_response(sys, grid))
    assert gridded < 0.01 * exact                        # what a plain grid reports
    pk = mu_peak(sys, [Block("real", 1)], omega=grid)
    assert exact <= pk.peak <= exact * (1 + 2.1e-3)
    assert pk.omega_peak == pytest.approx(3.0, rel=1e-4)
    # second method: the frequency-free real stability margin (pole on the axis at w0)
    rm = real_stability_margin(sys, 1)
    assert rm.mu_lower == pytest.approx(exact, rel=1e-6)   # bisection resolution
    assert rm.omega_cross == pytest.approx(3.0, rel=1e-6)


@pytest.mark.parametrize("seed", [0, 2, 4])
def test_certified_mixed_peak_bounds_a_brute_force_real_sweep(seed):
    # Reference: a brute-force real-parameter sweep (directions on the cube boundary,
    # bisection on the destabilising scale: a lower bound of real mu) must lie below the
    # certified upper bound; on these two-mode systems (zeta 2e-4, 5e-4) a 200-point grid
    # of the AB13MD bound lies below the sweep (the failure the certificate removes).
    from rotorlab.control.lti import default_grid, freq_response
    from rotorlab.control.mu_peak import mu_peak, real_stability_margin

    rng = np.random.default_rng(seed)
    A = np.zeros((4, 4))
    for i, (w, z) in enumerate([(3.0, 2e-4), (7.0, 5e-4)]):
        A[2 * i:2 * i + 2, 2 * i:2 * i + 2] = [[0, 1], [-w * w, -2 * z * w]]
    sys = control.ss(A, rng.normal(size=(4, 2)), rng.normal(size=(2, 4)), 0.1 * rng.normal(size=(2, 2)))
    blocks = [Block("real", 1)] * 2
    sweep = real_stability_margin(sys, 2).mu_lower
    pk = mu_peak(sys, blocks)
    assert sweep <= pk.peak * (1 + 1e-6)
    assert pk.peak <= 1.05 * sweep                       # the D,G bound is tight here (< 5 %)
    grid = max(mu_upper(h, blocks)[0] for h in freq_response(sys, default_grid(sys, n=200)))
    assert grid < sweep


def test_mu_bounds_refuses_an_unstable_system():
    from rotorlab.core.errors import UnstableError

    with pytest.raises(UnstableError, match="stable"):
        mu_bounds(control.ss(control.tf([1], [1, -1])), [Block("complex", 1)])


def test_real_block_on_a_complex_static_channel_is_refused():
    with pytest.raises(ParameterError, match="Block 0 \\(real\\)"):
        mu_bounds(np.array([[1 + 2j, 0.0], [0.0, 1.0]]), [Block("real", 1), Block("complex", 1)])


def test_upper_below_lower_is_an_error_not_a_number(monkeypatch):
    # A (deliberately broken) upper bound below the certified lower bound must raise.
    from rotorlab.control import dk
    from rotorlab.control import mu_peak as mp
    from rotorlab.core.errors import ConvergenceError

    sys, exact = narrow_real_peak()
    real = mp.mu_peak
    monkeypatch.setattr(mp, "mu_peak", lambda *a, **k: real(*a, **k)._replace(peak=0.5 * exact))
    with pytest.raises(ConvergenceError, match="lower"):
        dk.real_vs_complex(sys, n_real=1)
