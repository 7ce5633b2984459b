"""Tests of the chapter-5 control plant (rotorlab.avc.plant)."""

import numpy as np
import pytest

from rotorlab.avc.plant import (
    PlantSpec,
    build_rotor_plant,
    misalignment_force,
    plant_fe_model,
    uncertain_plant,
)
from rotorlab.control.actuator import actuator_preset
from rotorlab.core.errors import ParameterError
from rotorlab.rotor.frf import frf
from rotorlab.rotor.modal import undamped_modes


@pytest.fixture(scope="module")
def plant6():
    return build_rotor_plant(PlantSpec(n_modes=6))


def test_reduced_frf_matches_full_fe_below_cutoff(plant6):
    """Second method: the direct FE FRF (rotor.frf, full damping) of the same modified model.

    Below 0.55 x the highest kept mode (133 Hz), where the response exceeds 20 % of its peak,
    the modal truncation with diagonal modal damping agrees within 2 % in magnitude
    (measured 0.5 %).
    """
    f = np.linspace(5.0, 70.0, 131)
    ref = frf(plant6.fe, ["disk1.v"], ["disk1.v", "disk2.v"], f).data["H"].values[:, :, 0]
    ours = np.asarray(plant6.sys(2j * np.pi * f))[:, 0, :].T / plant6.k_i
    rel = np.abs(np.abs(ours) - np.abs(ref)) / np.abs(ref)
    big = np.abs(ref) > 0.2 * np.abs(ref).max(axis=0)
    assert rel[big].max() < 0.02


def test_actuator_linearisation_matches_finite_differences(plant6):
    """k_i and k_x by central differences of eq 5.23 (Table 5.2)."""
    a = actuator_preset("table_5_2")
    h = 1e-6
    ki = (a.force(h, 0.0) - a.force(-h, 0.0)) / (2 * h)
    kx = (a.force(0.0, h) - a.force(0.0, -h)) / (2 * h)
    assert plant6.k_i == pytest.approx(ki, rel=1e-6)
    assert plant6.k_x == pytest.approx(kx, rel=1e-5)


def test_modes_are_those_of_the_modified_fe_model(plant6):
    """Reference: rotor.modal.undamped_modes of the FE model with -k_x at disk 1."""
    f_ref, _, _ = undamped_modes(plant_fe_model(PlantSpec()), 6, plane="v")
    assert np.allclose(plant6.omega / (2 * np.pi), f_ref, rtol=1e-9)
    no_neg = build_rotor_plant(PlantSpec(n_modes=2, negative_stiffness=False))
    assert np.all(no_neg.omega > plant6.omega[:2])     # negative stiffness softens


def test_misalignment_lines_exactly_at_harmonics():
    """FFT over an integer number of periods: lines only at 1X, 2X, 3X, amplitude F_x each."""
    fs, T, f0 = 1000.0, 1.0, 20.0
    t = np.arange(0, T, 1 / fs)
    x = misalignment_force(t, f0, 5.0)
    X = 2 * np.abs(np.fft.rfft(x)) / t.size
    fr = np.fft.rfftfreq(t.size, 1 / fs)
    lines = fr[X > 1e-9]
    assert lines.tolist() == [20.0, 40.0, 60.0]
    assert np.allclose(X[X > 1e-9], 5.0, rtol=1e-9)


def test_uncertainty_lft_matches_projected_stiffness():
    """Closing w = delta z gives the eigenvalues of Phi^T (K + dK) Phi (exact identity), and the
    low modes of the rebuilt FE model within 0.5 % (measured 0.05 %)."""
    spec = PlantSpec(n_modes=6)
    unc, p = uncertain_plant(spec)
    m = 2
    A, B, C = (np.asarray(getattr(unc, k)) for k in "ABC")
    delta = np.array([-1.0, 1.0])       # support scales -40 % and 0 %
    Acl = A + B[:, :m] @ np.diag(delta) @ C[:m]
    lam = np.linalg.eigvals(Acl)
    # the same projection built directly
    fe = plant_fe_model(spec, support_scale=[-0.4, 0.0])
    Kt = p.phi.T @ fe.K @ p.phi
    w_ref = np.sqrt(np.linalg.eigvalsh(Kt))
    w_lft = np.sort(np.abs(lam))[::2]
    zeta_max = 0.05
    assert np.allclose(w_lft, w_ref, rtol=zeta_max ** 2 + 2e-3)
    f_fe, _, _ = undamped_modes(fe, 3, plane="v")
    assert np.allclose(w_ref[:3] / (2 * np.pi), f_fe, rtol=0.005)


def test_gyroscopic_two_plane_reduces_to_single_plane_at_rest():
    """At zero speed the two-plane model has each single-plane frequency twice."""
    two = build_rotor_plant(PlantSpec(n_modes=3, gyroscopic=True, speed_hz=0.0))
    one = build_rotor_plant(PlantSpec(n_modes=3))
    assert np.allclose(np.sort(two.omega)[::2], one.omega, rtol=1e-8)
    assert two.sys.ninputs == 6 and two.sys.noutputs == 4


@pytest.mark.parametrize("bad", [{"stiffness_range": (-1.2, 0.0)}, {"stiffness_range": (0.1, -0.1)},
                                 {"misalignment_harmonics": [0, 2]},
                                 {"misalignment_weights": [1.0]}, {"n_modez": 3}])
def test_bad_plant_input(bad):
    with pytest.raises(ParameterError):
        PlantSpec(**bad)


def test_unstable_plant_is_refused():
    """A much stronger actuator (Table 8.1: k_x 4.5e6 N/m) on the loosest supports."""
    with pytest.raises(ParameterError, match="negative stiffness|stable"):
        build_rotor_plant(PlantSpec(actuator_preset="table_8_1", stiffness_range=(-0.9, -0.9)))
