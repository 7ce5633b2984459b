"""Tests of the chapter-5 AVC analyses (rotorlab.avc.design)."""

import warnings

import numpy as np
import pytest

import control
from rotorlab.avc import design as avc
from rotorlab.avc import simulation as sim
from rotorlab.control.adaptive import lms_sensitivity
from rotorlab.core.errors import ParameterError


@pytest.fixture(scope="module")
def design():
    spec = avc.AvcSpec(dk_iterations=1)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return spec, avc.design_mu(spec)


def test_sample_rate_below_twice_highest_harmonic_is_refused():
    with pytest.raises(ParameterError, match="fs_hz"):
        avc.AvcSpec(fs_hz=140.0, speed_hz=20.0, ramp_to_hz=25.0, harmonics=[1, 2, 3])


def test_uncertainty_range_with_unstable_plant_is_refused():
    spec = avc.PlantSpec(actuator_preset="table_8_1", stiffness_range=(-0.9, 0.0))
    with pytest.raises(ParameterError, match="stiffness_range"):
        avc.check_open_loop_range(spec, n_grid=2)


def test_infeasible_weight_is_refused():
    """A performance weight demanding 1e-4 um per 10 N with gamma <= 1 cannot be met."""
    spec = avc.AvcSpec(dk_iterations=0, max_gamma=1.0, weights=avc.MuWeights(wp=1e4))
    with pytest.raises(ParameterError, match="weights"):
        avc.design_mu(spec)


def test_w_plane_preserves_the_discrete_response():
    """w-plane map: sys_w(j nu) = sys_d(e^{j w T}) with nu = (2/T) tan(w T / 2)."""
    g = control.ss(control.tf([1.0], [1.0, 0.4, 100.0]))
    T = 0.005
    gd = control.sample_system(g, T, method="zoh")
    gw = avc.w_plane(gd)
    w = np.array([1.0, 10.0, 100.0, 400.0])
    nu = 2 / T * np.tan(w * T / 2)
    assert np.allclose(np.asarray(gw(1j * nu)).ravel(), np.asarray(gd(np.exp(1j * w * T))).ravel(),
                       rtol=1e-9)


def test_reduced_controller_is_robustly_stable_on_the_grid(design):
    """Eigenvalues of the sampled loop, rebuilt FE plants (8 modes, own modes) on a 3x3 grid of
    the support range, checked independently of the mu bound; and the mu bound agrees."""
    spec, d = design
    assert d.order_reduced == min(spec.reduced_order, d.order_full)
    grid = avc.robust_grid_check(spec, d.reduced_d, n_grid=3)
    assert len(grid["grid"]) == 9
    if d.rs_mixed_mu < 1.0:          # mu says robustly stable: the grid must agree
        assert grid["stable"]
    assert grid["stable"]


def test_fundamental_loop_matches_simulation(design):
    """Second method: the steady 1X amplitude of the sampled-loop simulation (feedback only)
    equals the fundamental-frequency prediction of unbalance_response within 3 %."""
    spec, d = design
    f0 = 23.0
    pred = avc.unbalance_response(d.plant, d.reduced_d, [f0], spec.unbalance_me)[0, 0]
    s2 = spec.replace(speed_hz=f0, substeps=20)
    r = sim.simulate_avc(s2, "feedback", d.reduced_d, d.plant, t_end_s=8.0, ramp=False,
                         misalignment=False)
    a = sim.harmonic_amplitudes(r.data["y"].values[:, 0], spec.fs_hz, f0, (1,), 5.0)[0]
    assert a == pytest.approx(pred, rel=0.03)


def test_fixed_frequency_canceller_residual_matches_analytic(design):
    """Conventional AFFC designed at 20 Hz, rotor at 19.95 Hz: simulated steady residual equals
    |S| of the exact LTI equivalent (lms_sensitivity) within 0.5 dB."""
    spec, d = design
    affc, _, g = sim._affc(spec, d.plant, None, 20.0, (1,))
    sens = lms_sensitivity(g, spec.fs_hz, 20.0, affc.mu, affc.plant_phase, (1,))
    fa = 19.95
    an = 20 * np.log10(abs(complex(sens(np.exp(2j * np.pi * fa / spec.fs_hz)))))
    T = 14.0
    kw = dict(t_end_s=T, ramp=False, misalignment=False, actual_speed_hz=fa)
    on = sim.simulate_avc(spec, "affc", None, d.plant, design_freq_hz=20.0, **kw)
    off = sim.simulate_avc(spec, "open", None, d.plant, **kw)
    a1 = sim.harmonic_amplitudes(on.data["y"].values[:, 0], spec.fs_hz, fa, (1,), T - 4)[0]
    a0 = sim.harmonic_amplitudes(off.data["y"].values[:, 0], spec.fs_hz, fa, (1,), T - 4)[0]
    assert 20 * np.log10(a1 / a0) == pytest.approx(an, abs=0.5)


def test_mu_beats_derivative_at_disk2(design):
    """The derivative gain search returns a stable gain and the mu controller's peak disk-2
    response is not above the derivative's (Figure 5.11 trend); the matched pair (if matched)
    has equal disk-1 peaks within 1 %."""
    spec, d = design
    f = np.linspace(5, 90, 200)
    kd, Kder, matched, _ = avc.match_derivative(d.plant, d.reduced_d, f, spec.unbalance_me)
    mu = avc.unbalance_response(d.plant, d.reduced_d, f, spec.unbalance_me).max(axis=0)
    de = avc.unbalance_response(d.plant, Kder, f, spec.unbalance_me).max(axis=0)
    assert kd > 0
    if matched:
        assert de[0] == pytest.approx(mu[0], rel=0.01)
    else:
        assert de[0] > mu[0]
    assert mu[1] <= de[1]


def test_harmonic_amplitudes_and_control_spectrum():
    """Least-squares amplitudes and the Hann-corrected spectrum of a known 3-line signal."""
    fs = 200.0
    t = np.arange(0, 10, 1 / fs)
    u = 0.3 * np.cos(2 * np.pi * 20 * t) + 0.2 * np.sin(2 * np.pi * 40 * t + 1) + 0.1 * np.cos(2 * np.pi * 60 * t)
    assert np.allclose(sim.harmonic_amplitudes(u, fs, 20.0, (1, 2, 3)), [0.3, 0.2, 0.1], atol=1e-9)
    f, A = sim.control_spectrum(u, fs)
    for f0, a0 in ((20, 0.3), (40, 0.2), (60, 0.1)):
        assert A[np.argmin(np.abs(f - f0))] == pytest.approx(a0, rel=0.01)


def test_cancellation_on_rotor_plant():
    """S/KS puts controller zeros on the plant poles (relative distance < 1e-6) and leaves the
    least damped mode's damping unchanged; the disturbance formulation adds damping."""
    p = avc.build_rotor_plant(avc.PlantSpec(n_modes=4))
    out = avc.cancellation_study(p, 200.0)
    z_min = min(out["zeta_plant"])
    assert out["mixsyn"]["zero_pole_distance"] < 1e-6
    assert out["mixsyn"]["min_zeta"] == pytest.approx(z_min, rel=1e-3)
    assert out["disturbance"]["min_zeta"] > 1.2 * z_min
    assert out["disturbance"]["sg_peak"] < 0.1 * out["mixsyn"]["sg_peak"]


def test_disturbance_estimate_equals_feedback_only_response(design):
    """Internal-model check: inside the hybrid, d_hat = e - g * u_ff must equal the response of
    the loop with feedback only (a separate simulation) to rounding, since g is the exact
    discrete loop model."""
    from rotorlab.control.discrete import simulate_loop
    from rotorlab.control.estimators import AdaptiveNotchFilter

    spec, d = design
    spec = spec.replace(anf_lowpass_hz=None, supervisor_record_s=1.0)
    fs = spec.fs_hz
    affc, phase_fn, g = sim._affc(spec, d.plant, d.reduced_d, 20.0, spec.harmonics)
    sup = sim._filtered_supervisor_class()(
        affc, AdaptiveNotchFilter(fs, 20.0), window=60, change_threshold_hz=0.1,
        record_length=int(fs), plant_phase_fn=phase_fn, lowpass=None, model=g, smoothing=0.1)
    T = 6.0
    n = int(T * fs) * spec.substeps
    t = np.arange(n) / (fs * spec.substeps)
    w = sim._disturbances(spec.replace(ramp_start_s=0, ramp_end_s=0, ramp_to_hz=20.0), t, False,
                          False)
    simulate_loop(d.plant.sys, sim._Hybrid(d.reduced_d, sup), fs, T, disturbance=w,
                  substeps=spec.substeps)
    assert sup.restarts                          # the canceller was on
    fb = simulate_loop(d.plant.sys, sim._Hybrid(d.reduced_d, None), fs, T, disturbance=w,
                       substeps=spec.substeps)
    y_fb = avc.UM * fb.data["y"].values[-int(fs):, 0]
    d_hat = np.fromiter(sup._record, float)
    assert np.allclose(d_hat, y_fb, atol=1e-6 * np.abs(y_fb).max())


def test_hybrid_cancels_misalignment_harmonics(design):
    """The converged multi-harmonic canceller leaves (ideally) zero residual at 1X/2X/3X
    (lms_sensitivity is 0 at the canceller frequencies): more than 40 dB below open loop."""
    spec, d = design
    kw = dict(t_end_s=8.0, ramp=False)
    on = sim.simulate_avc(spec, "hybrid", d.reduced_d, d.plant, **kw)
    off = sim.simulate_avc(spec, "open", None, d.plant, **kw)
    a1 = sim.harmonic_amplitudes(on.data["y"].values[:, 0], spec.fs_hz, 20.0, (1, 2, 3), 6.0)
    a0 = sim.harmonic_amplitudes(off.data["y"].values[:, 0], spec.fs_hz, 20.0, (1, 2, 3), 6.0)
    assert np.all(20 * np.log10(a1 / a0) < -40.0)


def test_grid_simulation_bounded(design):
    """Hybrid tuned on the nominal plant, run on rebuilt plants at the corners of the range."""
    spec, d = design
    out = sim.robust_grid_simulation(spec, d.reduced_d, n_grid=2, t_end_s=10.0)
    assert out["all_bounded"] and len(out["grid"]) == 4
    assert max(out["reduction_db"]) < -20.0


def test_unknown_config_key_is_refused_with_suggestion():
    with pytest.raises(ParameterError, match="fs_hz"):
        avc.AvcSpec.from_dict({"fs_hzz": 200.0})


def test_derivative_matched_at_one_speed(design):
    """Matching at one spin speed: equal disk-1 amplitude there within 1 % (bisection)."""
    spec, d = design
    f0 = 38.0
    kd, Kder, matched, _ = avc.match_derivative(d.plant, d.reduced_d, [f0], spec.unbalance_me,
                                                at_speed_hz=f0)
    a_mu = avc.unbalance_response(d.plant, d.reduced_d, [f0], spec.unbalance_me)[0, 0]
    a_d = avc.unbalance_response(d.plant, Kder, [f0], spec.unbalance_me)[0, 0]
    assert matched and kd > 1e-9
    assert a_d == pytest.approx(a_mu, rel=0.01)


def test_sampled_real_margin_is_frequency_free_and_consistent(design):
    # Second method for the loop: the destabilising real stiffness change found by the
    # frequency-free bisection puts a pole of the sampled loop on the unit circle when the
    # loop is rebuilt with python-control (LFT closed, ZOH by control.sample_system,
    # control.feedback with the discrete controller).
    from rotorlab.avc.plant import uncertain_plant

    spec, d = design
    rm = d.rs_real_margin
    assert rm is not None
    assert rm["robustly_stable"] == (rm["alpha"] > 1.0)
    assert rm["robustly_stable"]                       # agrees with the mixed-mu verdict
    if rm["delta"] is None:
        return
    unc, _ = uncertain_plant(spec.plant)
    m = len(spec.plant.uncertain_supports)

    def radius(scale):
        Dl = np.diag(scale * np.asarray(rm["delta"]))
        A = np.asarray(unc.A) + np.asarray(unc.B)[:, :m] @ Dl @ np.asarray(unc.C)[:m]
        G = control.ss(A, np.asarray(unc.B)[:, m:m + 1], avc.UM * np.asarray(unc.C)[m:m + 1], 0)
        Gd = control.sample_system(G, d.reduced_d.dt, method="zoh")
        return float(np.max(np.abs(control.poles(control.feedback(Gd, d.reduced_d, sign=+1)))))

    assert radius(0.98) < 1.0 < radius(1.02)
