"""Tests of the ball screw drive model (thesis eq 6.1-6.17)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from rotorlab.control import lti
from rotorlab.core.errors import ParameterError
from rotorlab.machining.ballscrew.model import (
    ballscrew_model,
    equivalent_stiffness,
    frequency_map,
    transmission_ratio,
)
from rotorlab.machining.ballscrew.spec import (
    BallScrewControlSpec,
    BallScrewSpec,
    BallScrewStudySpec,
)


def _network_stiffness(s: BallScrewSpec, c: float) -> float:
    """Equivalent stiffness by assembling the spring network and condensing it (FE statics).

    Nodes: 0 motor (virtual displacement), 1 screw start, 2 screw at the nut, 3 nut/support
    junction, 4 left support, 5 right support, 6 carriage (grounded).  Reference independent
    of the closed formula of eq 6.3.
    """
    n = 2 * math.pi / s.lead
    A = math.pi * s.screw_diameter**2 / 4
    Jp = math.pi * s.screw_diameter**4 / 32
    springs = [(0, 1, s.k_coupling * n**2), (1, 2, s.G * Jp / c * n**2), (2, 3, s.k_nut),
               (3, 4, s.E * A / c), (4, 6, s.k_bearing_left)]
    if s.far_end == "fixed":
        springs += [(3, 5, s.E * A / (s.length - c)), (5, 6, s.k_bearing_right)]
    else:
        springs += [(3, 5, 1.0), (5, 5, 0.0)]      # free end: a dangling node, no load path
    K = np.zeros((7, 7))
    for i, j, k in springs:
        if i == j:
            continue
        K[i, i] += k
        K[j, j] += k
        K[i, j] -= k
        K[j, i] -= k
    free = list(range(6))
    f = np.zeros(6)
    f[0] = 1.0
    u = np.linalg.solve(K[np.ix_(free, free)], f)
    return 1.0 / u[0]


@pytest.mark.parametrize("far_end", ["fixed", "clearance"])
@pytest.mark.parametrize("c", [0.02, 0.35, 0.8])
def test_equivalent_stiffness_matches_spring_network(far_end, c):
    s = BallScrewSpec(far_end=far_end)
    assert equivalent_stiffness(s, c) == pytest.approx(_network_stiffness(s, c), rel=1e-10)


def test_equivalent_stiffness_hand_value():
    # hand computation (fixed ends, c = L/2) of eq 6.3 with E A in place of E I
    s = BallScrewSpec(far_end="fixed")
    c = 0.46
    EA = 210e9 * math.pi * 0.016**2 / 4
    GJ = 78e9 * math.pi * 0.016**4 / 32
    k1 = 1 / (c / EA + 1 / 50e6)
    k2 = 1 / ((0.92 - c) / EA + 1 / 50e6)
    r2 = (0.005 / (2 * math.pi)) ** 2
    kt = 1 / (1 / (k1 + k2) + 1 / 260e6 + r2 * (1 / 690 + c / GJ))
    assert equivalent_stiffness(s, c) == pytest.approx(kt, rel=1e-12)


def test_massless_screw_is_the_two_mass_oscillator():
    # rho -> 0: M = diag(n^2 J, m_c); analytic two-mass frequency sqrt(k (1/m1 + 1/m2))
    s = BallScrewSpec(rho=1e-9, motor_damping=0.0, carriage_damping=0.0)
    m = ballscrew_model(s, 0.3, 33.0)
    n = transmission_ratio(s)
    m1, m2 = n**2 * s.motor_inertia, 33.0
    f_ref = math.sqrt(m.k_t * (1 / m1 + 1 / m2)) / (2 * math.pi)
    assert m.natural_frequency() == pytest.approx(f_ref, rel=1e-6)
    # and the state-space eigenvalues (undamped) sit at the same frequency
    wn = np.abs(np.linalg.eigvals(m.matrices()[0]).imag).max() / (2 * math.pi)
    assert wn == pytest.approx(f_ref, rel=1e-6)


def test_eq_6_12_transfer_function_for_diagonal_mass():
    # G21 = k_t / Delta(s), Delta of eq 6.13, is exact when m12 = 0 (massless screw)
    s = BallScrewSpec(rho=1e-9)
    m = ballscrew_model(s, 0.5, 25.0)
    (m11, _), (_, m22) = m.M
    c1, c2 = m.C[0, 0], m.C[1, 1]
    kt = m.k_t
    f = np.array([3.0, 50.0, 180.0, 700.0])
    sj = 2j * np.pi * f
    delta = (m11 * m22 * sj**4 + (m11 * c2 + m22 * c1) * sj**3
             + (c1 * c2 + (m11 + m22) * kt) * sj**2 + (c1 + c2) * kt * sj)
    G = lti.freq_response(m.state_space(), 2 * np.pi * f)
    np.testing.assert_allclose(G[:, 1, 0], kt / delta, rtol=1e-6)
    np.testing.assert_allclose(G[:, 0, 0], (m22 * sj**2 + c2 * sj + kt) / delta, rtol=1e-6)


def test_rigid_body_mass_is_total_inertia():
    # kinetic energy of a rigid motion: n^2 (J + rho J_p L) + m_c (independent of c)
    s = BallScrewSpec()
    n = transmission_ratio(s)
    Jp = math.pi * s.screw_diameter**4 / 32
    ref = n**2 * (s.motor_inertia + s.rho * Jp * s.length) + 30.0
    for c in (0.05, 0.4, 0.92):
        assert ballscrew_model(s, c, 30.0).rigid_mass == pytest.approx(ref, rel=1e-12)


def test_frf_state_space_equals_receptance():
    m = ballscrew_model(BallScrewSpec(transmission_damping_ratio=0.02), 0.25, 40.0)
    f = np.geomspace(1, 1000, 7)
    H = m.frf(f)
    G = lti.freq_response(m.state_space(), 2 * np.pi * f)[:, :2, :]
    np.testing.assert_allclose(G, H, rtol=1e-8)


def test_clearance_frequency_falls_with_position_and_mass():
    fm = frequency_map(BallScrewSpec(), [0.02, 0.3, 0.6, 0.92], [25, 35, 45])
    assert np.all(np.diff(fm, axis=1) < 0) and np.all(np.diff(fm, axis=0) < 0)


def test_spec_validation_messages():
    with pytest.raises(ParameterError, match="lead"):
        BallScrewSpec(lead="-5 mm")
    with pytest.raises(ParameterError, match="k_nutt"):
        BallScrewSpec.from_dict({"k_nutt": 1e8})
    with pytest.raises(ParameterError, match="position"):
        ballscrew_model(BallScrewSpec(), 1.5)
    with pytest.raises(ParameterError, match="mass"):
        ballscrew_model(BallScrewSpec(), 0.2, -1.0)
    with pytest.raises(ParameterError, match="position_grid"):
        BallScrewControlSpec(position_grid=[0.5, 0.2])
    with pytest.raises(ParameterError, match="travel_end"):
        BallScrewStudySpec(travel_start=0.5, travel_end=0.3)
    assert BallScrewSpec(k_nut="260 MN/m").k_nut == pytest.approx(260e6)
