"""Time-domain milling simulation (rotorlab.machining.milling_sim) against Floquet theory.

References: the multipliers of eq 9.14 by semi-discretization / spectral collocation
(Insperger & Stepan 2004) and the lobes of rotorlab.stability.lobes; eq 9.20 for the
chatter-frequency family.
"""

import numpy as np
import pytest

from rotorlab.core.errors import ParameterError, UnstableError
from rotorlab.machining.milling import milling_model
from rotorlab.machining.milling_sim import (
    chatter_frequency_family,
    floquet_label,
    simulate_milling,
    steps_per_tooth,
)
from rotorlab.machining.spec import MillingSpec
from rotorlab.signal.indicators import dominant_chatter_frequency, nearest_member
from rotorlab.stability.lobes import lobes, multipliers

SPEC = MillingSpec()


def _period_max(r):
    """max |x| over each tooth period."""
    n = int(r.data.attrs["steps_per_tooth"])
    x = r.data["x"].values
    m = (x.size - 1) // n
    return np.abs(x[: m * n].reshape(m, n)).max(axis=1)


def test_linear_decay_matches_dominant_multiplier():
    # free (no feed) linear motion decays per tooth period like |mu_max| (Floquet theory)
    n, w = 2125.0, 2e-3
    mu = abs(multipliers(milling_model(SPEC), n, w, method="spectral")[0])
    r = simulate_milling(SPEC, n, w, feed_per_tooth_m=0.0, duration_s=2.0, contact="linear",
                         initial_state=(1e-5, 0.0, 0.0, 0.0))
    pk = _period_max(r)
    k = np.arange(pk.size)
    sel = k >= 10
    slope = np.polyfit(k[sel], np.log(pk[sel]), 1)[0]
    assert np.exp(slope) == pytest.approx(mu, abs=0.01)


@pytest.mark.parametrize("speed", [1725.0, 2100.0, 2600.0])
def test_simulated_boundary_matches_lobes(speed):
    # linear model without feed: decays 10 % below the lobe depth, grows 10 % above it
    lob = lobes(milling_model(SPEC), [speed], 0.01, n_scan=16)
    wc = float(lob.data["min_depth_m"].values[0])
    growth = []
    for w in (0.9 * wc, 1.1 * wc):
        r = simulate_milling(SPEC, speed, w, feed_per_tooth_m=0.0, duration_s=1.5, contact="linear",
                             initial_state=(1e-6, 0.0, 0.0, 0.0))
        pk = _period_max(r)
        growth.append(pk[-5:].mean() / pk[5:10].mean())
    assert growth[0] < 1.0 < growth[1]


def test_chatter_frequency_in_floquet_family():
    # growing linear chatter oscillates at a member of the eq 9.20 family of mu_max
    n, w = 2250.0, 1.1e-3
    lab = floquet_label(SPEC, n, w, method="spectral", order=None)
    assert lab["label"] == "hopf"
    r = simulate_milling(SPEC, n, w, feed_per_tooth_m=0.0, duration_s=1.0, contact="linear",
                         initial_state=(1e-6, 0.0, 0.0, 0.0))
    fs = 1.0 / r.data.attrs["dt_s"]
    f = dominant_chatter_frequency(r.data["x"].values[r.steady], fs, n / 60.0, fmax_hz=1000.0)
    assert f == pytest.approx(nearest_member(f, lab["chatter_frequencies_hz"]), abs=2.0)


def test_fly_over_bounds_chatter_and_stable_point_is_periodic():
    # chatter saturates (tool leaves the cut); the stable point is tooth-periodic
    chat = simulate_milling(SPEC, 2225.0, 4e-3).summary()
    stab = simulate_milling(SPEC, 2125.0, 4e-3).summary()
    assert chat["chatter"] and np.isfinite(chat["peak_to_peak_x_um"]) and chat["peak_to_peak_x_um"] < 2e4
    assert not stab["chatter"] and stab["once_per_rev_spread"] < 0.01
    with pytest.raises(UnstableError):
        simulate_milling(SPEC, 2225.0, 4e-3, contact="linear", duration_s=3.0)


def test_no_cut_no_force_and_static_feed_response():
    # zero depth: no force; a tiny depth: mean x equals mean force / k (static equilibrium)
    r0 = simulate_milling(SPEC, 2000.0, 0.0, duration_s=0.2)
    assert np.all(r0.data["fx"].values == 0.0)
    r = simulate_milling(SPEC, 2000.0, 1e-4, duration_s=2.0)
    sl = r.steady
    k = SPEC.modal_mass * (2 * np.pi * SPEC.frequency_hz) ** 2
    fx = r.data["fx"].values[sl][:-1].mean()
    assert r.data["x"].values[sl][:-1].mean() == pytest.approx(fx / k, rel=0.02)


def test_family_and_grid_and_errors():
    assert chatter_frequency_family(-1 + 0j, 0.02, n_max=1) == [25.0, 75.0]
    assert steps_per_tooth(2800.0, 1, 20000.0) % 100 == 0
    with pytest.raises(ParameterError, match="contact"):
        simulate_milling(SPEC, 2000.0, 1e-3, contact="flyover")
    with pytest.raises(ParameterError, match="speed_rpm"):
        simulate_milling(SPEC, -1.0, 1e-3)
    with pytest.raises(ParameterError, match="pitch"):
        simulate_milling(MillingSpec(n_teeth=2, pitch_deg=[170, 190]), 2000.0, 1e-3)


def test_contact_models_agree_when_the_tool_never_leaves_the_cut():
    # light stable cut: once the start-up transient (which may clip) has died out, the motion is
    # tooth-periodic, the chip a0 sin(phi) > 0 is never clipped, and fly-over (radial), thesis
    # (eq 9.8-9.13) and linear (eq 9.1) models give the same forced response
    ptp = {c: simulate_milling(SPEC, 2125.0, 3e-4, contact=c, duration_s=5.0).summary()["peak_to_peak_x_um"]
           for c in ("fly_over", "thesis", "linear")}
    assert ptp["fly_over"] == pytest.approx(ptp["linear"], rel=0.01)
    assert ptp["thesis"] == pytest.approx(ptp["linear"], rel=0.01)


def test_chunked_run_equals_one_run():
    # Reference: the same integration done at once (the kernel restarts exactly from its histories).
    from rotorlab.machining.milling_sim import MillingRun

    one = MillingRun(SPEC, 2225.0, 0.6)
    one.advance(0.6, 2225.0, 3e-3)
    parts = MillingRun(SPEC, 2225.0, 0.6)
    for _ in range(6):
        parts.advance(0.1, 2225.0, 3e-3)
    a, b = one.arrays(), parts.arrays()
    n = min(a[0].size, b[0].size)
    assert np.max(np.abs(a[1][:n] - b[1][:n])) <= 1e-12 * np.max(np.abs(a[1][:n]))


def test_speed_ramp_grid_matches_the_angle_integral():
    # Reference: with the speed linear in time, the angle is omega_a t + (omega_b - omega_a) t^2 / (2 T),
    # so the time of the last grid point of the ramp follows from the quadratic in closed form.
    from rotorlab.machining.milling_sim import MillingRun

    run = MillingRun(SPEC, 2400.0, 1.0)
    run.advance(0.5, 2000.0, 1e-3, speed_to_rpm=2400.0, ramp_s=0.5)
    t, _, _ = run.arrays()
    k = int(np.flatnonzero(t <= 0.5)[-1])  # last grid point inside the ramp
    phi = k * 2 * np.pi / run.steps_per_rev
    oa, ob = 2 * np.pi * 2000 / 60, 2 * np.pi * 2400 / 60
    alpha = (ob - oa) / 0.5
    t_exact = (-oa + np.sqrt(oa**2 + 2 * alpha * phi)) / alpha
    assert t[k] == pytest.approx(t_exact, rel=1e-12)
    r = run.result()
    assert r.data["spindle_rpm"].values[-1] == pytest.approx(2400.0, rel=1e-3)


def test_feed_ramp_scales_the_static_force():
    # Reference: linear chip model, zero depth change: the mean cutting force is proportional to the
    # feed (eq 9.1), so halfway through a feed ramp it is half the full-feed value (quasi-static, slow ramp).
    r_full = simulate_milling(SPEC, 2125.0, 0.2e-3, duration_s=2.0, contact="linear")
    r_ramp = simulate_milling(SPEC, 2125.0, 0.2e-3, duration_s=2.0, contact="linear", feed_ramp_s=4.0)
    per_rev = int(r_full.data.attrs["steps_per_tooth"])
    fx_full = r_full.data["fx"].values[-per_rev * 5:].mean()
    fx_ramp = r_ramp.data["fx"].values[-per_rev * 5:].mean()
    t_mid = r_ramp.data["time_s"].values[-per_rev * 5:].mean()
    assert fx_ramp / fx_full == pytest.approx(t_mid / 4.0, rel=0.02)
