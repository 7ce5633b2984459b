"""Tests of gain scheduling (rotorlab.control.lpv)."""

import numpy as np
import pytest

import control
from rotorlab.control import lpv, lti, ncf
from rotorlab.core.errors import ConvergenceError, ParameterError


def plant(k):
    return control.ss([[0, 1], [-k, -0.05]], [[0], [1]], [[1, 0]], 0)


def test_scheduled_loop_shaping_interior_points():
    # Reference: at grid points the interpolated controller is the pointwise observer-form
    # design, whose margin is >= 1/gamma (S&P eq. 9.90); between points we measure it.
    sched = lpv.ScheduledNcf(plant, [1.0, 4.0, 9.0], factor=1.2)
    for th in (1.0, 4.0, 9.0):
        assert sched.margin(th) >= 1 / (1.2 * ncf.ncf_gamma_min(plant(th))) * (1 - 1e-6)
    for th in (2.5, 6.5):
        b = sched.margin(th)
        assert b >= 0.8 / (1.2 * ncf.ncf_gamma_min(plant(th)))
    with pytest.raises(ParameterError, match="theta"):
        sched.gains(12.0)


def vertex(k, b2=1.0):
    A = np.array([[0, 1], [-k, -0.05]])
    B1 = np.array([[0], [1]])
    B2 = np.array([[0], [b2]])
    C1 = np.array([[1, 0], [0, 0]])
    D11 = np.zeros((2, 1))
    D12 = np.array([[0], [1.0]])
    return A, B1, B2, C1, D11, D12


def test_polytopic_state_feedback_bound_holds_inside():
    # Reference: quadratic stability (common Lyapunov matrix) guarantees ||T_zw|| < gamma at
    # every convex combination; checked independently by the frequency-grid H-inf norm.
    verts = [vertex(1.0), vertex(9.0)]
    res = lpv.polytopic_state_feedback(verts)
    for p in np.linspace(0, 1, 6):
        A, B1, B2, C1, D11, D12 = (p * a + (1 - p) * b for a, b in zip(verts[0], verts[1], strict=True))
        cl = control.ss(A + B2 @ res.K, B1, C1 + D12 @ res.K, D11)
        assert lti.hinf_norm(cl).peak <= res.gamma * (1 + 1e-6)
    sched = lpv.polytopic_state_feedback(verts, scheduled=True)
    assert sched.gamma <= res.gamma * (1 + 1e-4)       # more freedom, never worse


def test_infeasible_level_and_unstabilisable_vertex():
    verts = [vertex(1.0), vertex(9.0)]
    best = lpv.polytopic_state_feedback(verts).gamma
    with pytest.raises(ConvergenceError, match="feasible"):
        lpv.polytopic_state_feedback(verts, gamma=0.5 * best)
    A, B1, _, C1, D11, D12 = vertex(-4.0)        # unstable and no actuator
    with pytest.raises(ConvergenceError, match="stabilisable"):
        lpv.polytopic_state_feedback([vertex(1.0), (A, B1, np.zeros((2, 1)), C1, D11, D12)])


def gen_plant(k):
    """x = [q, qd]; w = [d, n]; z = [q, 0.1 u]; y = q + 0.05 n (parameter in A only)."""
    A = np.array([[0, 1], [-k, -0.05]])
    B = np.array([[0, 0, 0], [1, 0, 1]])
    C = np.array([[1, 0], [0, 0], [1, 0]])
    D = np.array([[0, 0, 0], [0, 0, 0.1], [0, 0.05, 0]])
    return control.ss(A, B, C, D)


def test_polytopic_output_feedback_interpolated_controller_inside():
    # Reference: quadratic H-inf performance of the LMI solution holds for every frozen convex
    # combination when the controller uses the same weights (Apkarian & Gahinet 1995);
    # checked by closing the loop at interior points and computing the peak independently.
    res = lpv.polytopic_output_feedback([gen_plant(1.0), gen_plant(9.0)], 1, 1)
    assert res.gamma >= res.gamma_opt
    for p in (0.0, 0.3, 0.5, 0.8, 1.0):
        K = res.controller([p, 1 - p])
        cl = lti.closed_loop(gen_plant(p * 1.0 + (1 - p) * 9.0), K, 1, 1)
        assert lti.is_stable(cl)
        assert lti.peak_gain(cl).peak <= res.gamma * (1 + 1e-4)
    with pytest.raises(ParameterError, match="convex"):
        res.controller([0.7, 0.7])


def test_polytopic_output_feedback_rejects_parameter_dependent_b2():
    P2 = gen_plant(9.0)
    P2 = control.ss(P2.A, P2.B * np.array([1, 1, 2.0]), P2.C, P2.D)
    with pytest.raises(ParameterError, match="B2"):
        lpv.polytopic_output_feedback([gen_plant(1.0), P2], 1, 1)


def test_output_feedback_certificate_and_pole_bound():
    # Issue 13: a plant with poles near -1..-3 rad/s must not get controller poles near
    # -880 rad/s; with a stated closed-loop pole radius the certificate holds and is checked
    # independently here (numpy only): the common Lyapunov matrix P_cl rebuilt from (X, Y, N)
    # satisfies A_cl^T P + P A_cl < 0 at interior convex combinations (not only vertices).
    bound = 30.0
    verts = [gen_plant(1.0), gen_plant(9.0)]
    res = lpv.polytopic_output_feedback(verts, 1, 1, pole_bound=bound)
    chk = res.check_certificate()
    assert chk["ok"] and chk["region_max_eig"] < 0
    n = res.X.shape[0]
    In = np.eye(n)
    N = In if res.N is None else res.N
    M = np.linalg.solve(N, (In - res.X @ res.Y).T).T
    Pi1 = np.block([[res.X, In], [M.T, np.zeros((n, n))]])
    Pi2 = np.block([[In, res.Y], [np.zeros((n, n)), N.T]])
    P = np.linalg.solve(Pi1.T, Pi2.T).T
    P = 0.5 * (P + P.T)
    assert np.linalg.eigvalsh(P).min() > 0
    for p in np.linspace(0, 1, 7):
        K = res.controller([p, 1 - p])
        cl = lti.closed_loop(gen_plant(p * 1.0 + (1 - p) * 9.0), K, 1, 1)
        A = np.asarray(cl.A, float)
        assert np.linalg.eigvalsh(A.T @ P + P @ A).max() < 0
        assert np.max(np.abs(np.linalg.eigvals(A))) < bound * (1 + 1e-6)
    assert res.controller_poles_max() < bound
