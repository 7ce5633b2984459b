"""Sign of the unbalance force during an acceleration (issue 12).

Reference (independent derivation): the unbalance mass ``m`` sits at ``e (cos, sin)(phi + beta)``
in the rotor's cross-section; the force it exerts on the shaft is minus its mass times its
acceleration, here differentiated twice numerically (central differences) along the run-up
profile's own ``phi(t)``. Both :func:`rotorlab.rotor.model.unbalance_force` and the compiled
run-up kernel must reproduce it, including the angular-acceleration term.
"""

import numpy as np
import pytest

from rotorlab.rotor.model import LinearRotorModel, Unbalance, unbalance_force
from rotorlab.rotor.runup import kernel as kr
from rotorlab.rotor.runup.profile import ChirpProfile, evaluate_profile, profile_tables

ME, BETA = 2e-4, 0.7
# a fast ramp so that the acceleration term (alpha ~ 2 pi 400 rad/s^2) is large
PROFILE = ChirpProfile(start_hz=5.0, end_hz=45.0, duration_s=0.1)


def _fd_force(t, h=1e-5):
    """-m d^2/dt^2 of the mass position, central differences (error ~ h^2 phi''''); ``m e = ME``."""
    def pos(tt):
        _, phi, _ = evaluate_profile(PROFILE, tt)
        return np.array([np.cos(phi + BETA), np.sin(phi + BETA)])  # per unit e

    acc = (pos(t + h) - 2 * pos(t) + pos(t - h)) / h**2
    return -ME * acc


def _model():
    z = np.zeros((2, 2))
    return LinearRotorModel(np.eye(2), z, z, np.eye(2), ("u", "v"), {"d": (0, 1)},
                            np.zeros(2), (Unbalance("d", ME, BETA),))


@pytest.mark.parametrize("t", [0.013, 0.05, 0.0871])
def test_unbalance_force_is_inertia_of_the_eccentric_mass(t):
    omega, phi, alpha = evaluate_profile(PROFILE, t)
    assert alpha > 2000  # the tangential term is ~ alpha / omega^2 ~ 3-40 % of the force here
    f = unbalance_force(_model(), float(phi), float(omega), float(alpha))
    ref = _fd_force(t)
    assert np.allclose(f, ref, rtol=0, atol=1e-6 * np.linalg.norm(ref))
    # and it differs from the old (wrong-sign) form by more than the tolerance
    wrong = ME * np.array([omega**2 * np.cos(phi + BETA) - alpha * np.sin(phi + BETA),
                           omega**2 * np.sin(phi + BETA) + alpha * np.cos(phi + BETA)])
    assert np.linalg.norm(wrong - ref) > 1e-3 * np.linalg.norm(ref)


@pytest.mark.parametrize("t", [0.013, 0.0871])
def test_runup_kernel_unbalance_matches_inertia_force(t):
    # unit mass, no stiffness or damping, zero state: q'' = f_unb
    z = np.zeros((2, 2))
    parts = {"ub_i": np.array([[0, 1]]), "ub_r": np.array([[ME, BETA]])}
    P = kr.pack(np.eye(2), z, z, z, np.zeros(2), profile_tables(PROFILE), parts)
    dy = kr.rhs_python(P, t, np.zeros(4))
    ref = _fd_force(t)
    assert np.allclose(dy[2:], ref, rtol=0, atol=1e-6 * np.linalg.norm(ref))
