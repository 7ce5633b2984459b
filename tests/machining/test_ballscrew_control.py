"""Tests of the ball screw controllers and closed-loop simulation (thesis sec. 6.3-6.5)."""

from __future__ import annotations

import numpy as np
import pytest

import control
from rotorlab.control import lti, ncf, pid
from rotorlab.core.errors import ParameterError
from rotorlab.machining.ballscrew.control import (
    ScheduledLoopShaping,
    closed_loop,
    design_loop_shaping,
    design_ppi,
    hybrid,
    loop_gain,
    loop_margins,
    shaping_weight,
)
from rotorlab.machining.ballscrew.model import ballscrew_model
from rotorlab.machining.ballscrew.simulate import (
    LpvTables,
    disturbance_frf,
    lpv_tables,
    milling_force,
    reference_smooth7,
    simulate_lpv,
)
from rotorlab.machining.ballscrew.spec import BallScrewControlSpec, BallScrewSpec

SPEC = BallScrewSpec()
CSPEC = BallScrewControlSpec()
F = np.array([2.0, 20.0, 41.0, 150.0, 210.0, 600.0])


@pytest.fixture(scope="module")
def designs():
    m = ballscrew_model(SPEC, 0.02)
    ppi = design_ppi(CSPEC)
    lo = design_loop_shaping(m, CSPEC, 1e7, "lo")
    hi = design_loop_shaping(m, CSPEC, 1e8, "hi")
    return m, ppi, lo, hi


def _siso(axis):
    K = axis.controller
    return control.ss(K.A, np.atleast_2d(K.B)[:, :1], K.C, np.atleast_2d(K.D)[:, :1])


def test_ppi_loop_is_eq_6_20(designs):
    m, ppi, *_ = designs
    P = m.state_space()
    kp1 = CSPEC.kp_position / CSPEC.kp_velocity
    L_ref = pid.cascade_ppi_loop(P[2, 0], P[1, 0], kp1, CSPEC.kp_velocity, CSPEC.ki_velocity)
    ref = np.squeeze(L_ref(2j * np.pi * F))
    np.testing.assert_allclose(loop_gain(m, ppi, F), ref, rtol=1e-7)


def test_ppi_carriage_disturbance_is_eq_6_21(designs):
    # eq 6.21 from the receptances G11, G13, G21, G23, independent of the closed-loop assembly
    m, ppi, *_ = designs
    H = m.frf(F)
    s = 2j * np.pi * F
    G11, G13, G21, G23 = H[:, 0, 0], H[:, 0, 1], H[:, 1, 0], H[:, 1, 1]
    kp1 = CSPEC.kp_position / CSPEC.kp_velocity
    Cs = CSPEC.kp_velocity * s + CSPEC.ki_velocity
    L = (Cs / s) * (kp1 * G21 + s * G11)
    ref = (G23 + Cs * (G11 * G23 - G13 * G21)) / (1 + L)
    ours = disturbance_frf(m, [ppi], F).data["d2_to_x2"].values[0]
    np.testing.assert_allclose(ours, ref, rtol=1e-6)


def test_every_design_is_stable_and_sensitivity_consistent(designs):
    m, ppi, lo, hi = designs
    for axis in (ppi, lo, hi, hybrid(ppi, lo), hybrid(ppi, hi)):
        mg = loop_margins(m, axis)
        assert mg["stable"]
        # eigenvalue stability and the Nyquist-side quantities agree: finite Ms, bands found
        assert np.isfinite(mg["peak_sensitivity"]) and mg["suppression_bands_hz"]
        # input sensitivity two ways: 1 + (d1 -> F1) of the closed loop = 1/(1 + L)
        cl = closed_loop(m, axis)
        Si_cl = 1 + lti.freq_response(cl, 2 * np.pi * F)[:, 4, 1]
        np.testing.assert_allclose(Si_cl, 1 / (1 + loop_gain(m, axis, F)), rtol=1e-6)


def test_loop_shaping_margin_against_independent_ncf_margin(designs):
    m, _, lo, hi = designs
    G = m.state_space()[1, 0]
    for axis, k in ((lo, 1e7), (hi, 1e8)):
        W = control.tf([2 * k, k], [0.9, 0.1])
        Gs = lti.as_ss(G * W)
        Ks = -(control.tf([0.9, 0.1], [2 * k, k]) * _siso(axis))   # Ks = -W^-1 K
        b = ncf.ncf_margin(Gs, lti.as_ss(control.minreal(Ks, verbose=False)), positive=True)
        assert b == pytest.approx(axis.info["b_achieved"], rel=1e-3)
        assert b >= (1 / axis.info["gamma"]) * (1 - 1e-3)
        assert ncf.ncf_gamma_min(Gs) == pytest.approx(axis.info["gamma_min"], rel=1e-6)


def test_hybrid_loop_is_sum_of_loops(designs):
    m, ppi, lo, _ = designs
    np.testing.assert_allclose(loop_gain(m, hybrid(ppi, lo), F),
                               loop_gain(m, ppi, F) + loop_gain(m, lo, F), rtol=1e-9)


@pytest.fixture(scope="module")
def sched():
    c = BallScrewControlSpec(mass_grid=[25.0, 45.0], position_grid=[0.02, 0.5, 0.92])
    return ScheduledLoopShaping(SPEC, c), c


def test_interpolated_controller_equals_grid_design_at_nodes(sched):
    S, c = sched
    for mass in c.mass_grid:
        for pos in c.position_grid:
            ref = design_loop_shaping(ballscrew_model(SPEC, pos, mass), c)   # ncfsyn observer
            K = S.controller(mass, pos)
            np.testing.assert_allclose(np.squeeze(K(2j * np.pi * F)),
                                       np.squeeze(_siso(ref)(2j * np.pi * F)), rtol=1e-6)


def test_interpolation_is_bilinear_and_stable_between_nodes(sched):
    S, c = sched
    Fo, H = S.gains(35.0, 0.26)
    np.testing.assert_allclose(Fo, S.Fo[:, :2].mean(axis=(0, 1)), rtol=1e-12)
    np.testing.assert_allclose(H, S.H[:, :2].mean(axis=(0, 1)), rtol=1e-12)
    assert lti.is_stable(closed_loop(ballscrew_model(SPEC, 0.26, 35.0), S.axis(35.0, 0.26)))
    with pytest.raises(ParameterError, match="mass"):
        S.gains(50.0, 0.3)


def test_bad_weight_gain():
    with pytest.raises(ParameterError, match="loop-shaping factor"):
        shaping_weight(CSPEC, -1.0)


def test_lpv_kernel_against_solve_ivp_frozen_and_varying():
    from scipy.integrate import solve_ivp

    ppi = design_ppi(CSPEC)
    pos = np.array([0.02, 0.5, 0.92])
    tab = lpv_tables(SPEC, lambda _p: ppi, pos, 25.0)
    frozen = LpvTables(pos, np.repeat(tab.A[:1], 3, 0), np.repeat(tab.B[:1], 3, 0),
                       np.repeat(tab.C[:1], 3, 0), np.repeat(tab.D[:1], 3, 0), tab.n_ratio)

    def ref(t):
        return 0.02 + 0.3 * reference_smooth7(t, 0.0, 1.0, 0.2)

    def inputs(t):
        t = np.atleast_1d(t)
        return np.column_stack([ref(t), np.zeros_like(t), 50 * np.sin(2 * np.pi * 30 * t)])

    x0 = np.zeros(tab.A.shape[1])
    x0[:2] = 0.02
    for tb in (frozen, tab):
        t, Y, ok = simulate_lpv(tb, 0.3, inputs, dt=2e-5, record_dt=1e-3)
        assert ok

        def rhs(tt, x, tb=tb):
            c = np.clip(x[1], pos[0], pos[-1])
            i = min(int(np.searchsorted(pos, c, side="right")) - 1, pos.size - 2)
            w = (c - pos[i]) / (pos[i + 1] - pos[i])
            A = (1 - w) * tb.A[i] + w * tb.A[i + 1]
            B = (1 - w) * tb.B[i] + w * tb.B[i + 1]
            return A @ x + B @ inputs(tt)[0]

        sol = solve_ivp(rhs, (0, t[-1]), x0, t_eval=t, rtol=1e-9, atol=1e-12, method="LSODA")
        np.testing.assert_allclose(Y[:, 1], sol.y[1], atol=1e-8)


def test_diverging_run_is_flagged_not_nan():
    A = np.array([[[50.0, 0.0], [0.0, -1.0]]] * 2)
    B = np.zeros((2, 2, 3))
    C = np.zeros((2, 5, 2))
    tab = LpvTables(np.array([0.0, 1.0]), A, B, C, np.zeros((2, 5, 3)), 1.0)
    t, Y, ok = simulate_lpv(tab, 2.0, lambda t: np.zeros((t.size, 3)), x0=np.array([1.0, 0.5]))
    assert not ok and np.all(np.isfinite(Y)) and t[-1] < 2.0


def test_milling_force_fundamental_at_tooth_passing():
    fs, T = 5000.0, 2.0
    t = np.arange(int(fs * T)) / fs
    x = milling_force(t, 2150 / 60, 1, 100.0, 0.5)
    spec = np.abs(np.fft.rfft(x - x.mean()))
    f = np.fft.rfftfreq(t.size, 1 / fs)
    assert f[np.argmax(spec)] == pytest.approx(2150 / 60, abs=0.5)


def test_smooth7_velocity_is_140_tau3_one_minus_tau3():
    # d/dtau of the 7th-order smoothstep is 140 tau^3 (1 - tau)^3 (zero vel/acc/jerk at ends)
    T = 2.0
    t = np.linspace(0, T, 40001)
    r = reference_smooth7(t, 0.1, 0.5, T)
    tau = t / T
    v_ref = 0.4 / T * 140 * tau**3 * (1 - tau) ** 3
    np.testing.assert_allclose(np.gradient(r, t), v_ref, atol=1e-6)
    assert r[0] == pytest.approx(0.1) and r[-1] == pytest.approx(0.5)
