"""The chapter-6 study: plant map, controller designs, margins, robustness, LPV time responses.

:func:`run_ballscrew_study` turns a :class:`~rotorlab.machining.ballscrew.spec.
BallScrewStudySpec` into a :class:`BallScrewStudy` (a JSON-safe ``summary`` and the
:class:`~rotorlab.core.result.Result` objects: plant FRFs, disturbance FRFs, time responses).
It never modifies its inputs.  Figures and the thesis comparison live in
:mod:`rotorlab.cases.chapter6`.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from rotorlab.control import lti, pid
from rotorlab.core.result import Result
from rotorlab.machining.ballscrew.control import (
    AxisDesign,
    ScheduledLoopShaping,
    closed_loop,
    design_loop_shaping,
    design_ppi,
    hybrid,
    loop_margins,
)
from rotorlab.machining.ballscrew.model import ballscrew_model, frequency_map
from rotorlab.machining.ballscrew.simulate import (
    TimeResponse,
    disturbance_frf,
    lpv_tables,
    milling_force,
    reference_abrupt,
    reference_smooth7,
    simulate_lpv,
)
from rotorlab.machining.ballscrew.spec import BallScrewStudySpec

__all__ = ["BallScrewStudy", "PlantMap", "estimate_carriage_mass", "run_ballscrew_study"]


class PlantMap(Result):
    """Plant FRFs over carriage position and the frequency map over (mass, position).

    Variables: ``motor_to_carriage`` (m/N, F1 -> x2) and ``motor_to_motor`` (m/N, F1 -> x1)
    over ``(position_m, freq_hz)``; ``natural_frequency_hz`` over ``(mass_kg, grid_position_m)``.
    """

    def summary(self) -> dict:
        fm = self.data["natural_frequency_hz"]
        return {"natural_frequency_range_hz": [float(fm.min()), float(fm.max())]}

    def plot(self, ax=None):
        import matplotlib.pyplot as plt

        if ax is None:
            _, ax = plt.subplots(1, 2, figsize=(10, 4))
        ds = self.data
        for c in ds["position_m"].values:
            ax[0].loglog(ds["freq_hz"], np.abs(ds["motor_to_carriage"].sel(position_m=c)),
                         label=f"c = {1e3 * c:.0f} mm", lw=0.9)
        ax[0].set_xlabel("frequency (Hz)")
        ax[0].set_ylabel("|x2/F1| (m/N)")
        ax[0].legend(fontsize=7)
        for m in ds["mass_kg"].values:
            ax[1].plot(1e3 * ds["grid_position_m"], ds["natural_frequency_hz"].sel(mass_kg=m),
                       label=f"{m:g} kg")
        ax[1].set_xlabel("carriage position (mm)")
        ax[1].set_ylabel("first natural frequency (Hz)")
        ax[1].legend(fontsize=7)
        return ax


@dataclass
class BallScrewStudy:
    """Outcome of :func:`run_ballscrew_study`: ``summary`` (JSON-safe) and ``results``."""

    summary: dict
    results: dict[str, Result] = field(default_factory=dict)


def estimate_carriage_mass(model, F1, F2, v1, v2, a1, a2) -> float:
    """Least-squares carriage mass from a transient (kg).

    Adding the two rows of eq 6.6 removes the stiffness (and any damping across it):
    ``F1 + F2 - c1 v1 - c2 v2 - (m11 + m12) a1 - (m12 + m22 - m_c) a2 = m_c a2``, with every
    coefficient but ``m_c`` known from the drive.  Inputs are sampled signals (N, m/s, m/s^2).
    """
    M, C = model.M, model.C
    rhs = (np.asarray(F1) + np.asarray(F2) - C[0, 0] * np.asarray(v1) - C[1, 1] * np.asarray(v2)
           - (M[0, 0] + M[0, 1]) * np.asarray(a1) - (M[0, 1] + M[1, 1] - model.mass)
           * np.asarray(a2))
    a2 = np.asarray(a2)
    return float(np.dot(a2, rhs) / np.dot(a2, a2))


def _stable_up_to(positions, ok):
    ok = np.asarray(ok, bool)
    if ok.all():
        return float(positions[-1])
    i = int(np.argmin(ok))
    return float(positions[i - 1]) if i > 0 else None


#: Tracking error (m) above which a run counts as unstable (no saturation model).
_LOST_M = 0.01


def _stable(spec, m, c, axis):
    return lti.is_stable(closed_loop(ballscrew_model(spec, c, m), axis))


def run_ballscrew_study(st: BallScrewStudySpec, quick: bool = False) -> BallScrewStudy:
    """Run every chapter-6 analysis.

    Parameters
    ----------
    st : BallScrewStudySpec
        Drive, controllers, scenarios.
    quick : bool
        Coarser frequency and position tables (same physics).

    Returns
    -------
    BallScrewStudy
    """
    import xarray as xr

    s, c = st.drive, st.control
    m0 = s.carriage_mass
    summ: dict = {}
    res: dict[str, Result] = {}
    # -- plant ---------------------------------------------------------------------------
    f = np.geomspace(1.0, 1000.0, 800 if quick else 2500)
    bode_pos = [p for p in (0.02, 0.2, 0.35, 0.6, s.length) if p <= s.length]
    grid_pos = np.linspace(c.position_grid[0], c.position_grid[-1], 19 if quick else 46)
    fm = frequency_map(s, grid_pos, c.mass_grid)
    frfs = np.array([ballscrew_model(s, p, m0).frf(f)[:, :, 0] for p in bode_pos])
    res["plant"] = PlantMap(xr.Dataset(
        {"motor_to_carriage": (("position_m", "freq_hz"), frfs[:, :, 1]),
         "motor_to_motor": (("position_m", "freq_hz"), frfs[:, :, 0]),
         "natural_frequency_hz": (("mass_kg", "grid_position_m"), fm)},
        coords={"position_m": bode_pos, "freq_hz": f, "mass_kg": list(c.mass_grid),
                "grid_position_m": grid_pos}), s)
    summ["plant"] = {"natural_frequency_hz": {f"{m:g} kg": [float(fm[i, 0]), float(fm[i, -1])]
                                              for i, m in enumerate(c.mass_grid)},
                     "positions_m": [float(grid_pos[0]), float(grid_pos[-1])],
                     "k_t_N_per_m": {f"{p:g}": ballscrew_model(s, p, m0).k_t for p in bode_pos}}
    # -- designs at the nominal point -----------------------------------------------------
    nominal = ballscrew_model(s, c.design_position, m0)
    ppi = design_ppi(c)
    lo = design_loop_shaping(nominal, c, c.shaping_gain, "LSDP low")
    hi = design_loop_shaping(nominal, c, c.shaping_gain_high, "LSDP high")
    hyb = hybrid(ppi, lo, "hybrid")
    hyb_hi = hybrid(ppi, hi, "hybrid high")
    axes = [ppi, lo, hi, hyb, hyb_hi]
    summ["designs"] = {a.name: {**{k: v for k, v in a.info.items() if k != "parts"},
                                **loop_margins(nominal, a)} for a in axes}
    frf = disturbance_frf(nominal, axes, f, s)
    res["disturbance_frf"] = frf
    summ["disturbance_frf"] = frf.summary()
    # -- robustness over the grid ------------------------------------------------------------
    sched = ScheduledLoopShaping(s, c)
    fine = np.linspace(c.position_grid[0], c.position_grid[-1], 31 if quick else 91)
    rob = {}
    for a in (ppi, lo, hi, hyb):
        st_map = np.array([[_stable(s, m, p, a) for p in fine] for m in c.mass_grid])
        first = [float(fine[np.argmin(row)]) if not row.all() else None for row in st_map]
        rob[a.name] = {"all_stable": bool(st_map.all()), "fraction_stable": float(st_map.mean()),
                       "first_unstable_position_m": dict(zip([f"{m:g} kg" for m in c.mass_grid],
                                                             first, strict=True))}
    # scheduled controller: at the true (m, c), also between the grid nodes
    mids_m = np.linspace(c.mass_grid[0], c.mass_grid[-1], 2 * len(c.mass_grid) - 1)
    sched_ok = [[_stable(s, m, p, sched.axis(m, p)) for p in fine] for m in mids_m]
    hyb_s_ok = [[_stable(s, m, p, hybrid(ppi, sched.axis(m, p))) for p in fine] for m in mids_m]
    est = [_stable(s, m0, p, sched.axis(st.estimated_mass, p)) for p in fine]
    rob["IGSLS"] = {"all_stable": bool(np.all(sched_ok)), "fraction_stable": float(np.mean(
        sched_ok)), "masses_kg": mids_m.tolist()}
    rob["hybrid IGSLS"] = {"all_stable": bool(np.all(hyb_s_ok)),
                           "fraction_stable": float(np.mean(hyb_s_ok))}
    rob["IGSLS mass estimate"] = {"estimated_kg": st.estimated_mass, "true_kg": m0,
                                  "all_stable": bool(np.all(est)),
                                  "stable_up_to_m": _stable_up_to(fine, est)}
    rob["IGSLS gamma_range"] = [float(sched.gamma.min()), float(sched.gamma.max())]
    summ["robustness"] = rob
    # -- servo view: signed margins, delay margins, Ms/Mt, noise-to-torque, slow poles -------
    from rotorlab.machining.ballscrew import servo

    tuned = servo.tune_ppi(s, c, st.target_ms,
                           kp2_grid=np.geomspace(3e3, 3e5, 5) if quick else None)
    ppi_t = AxisDesign("P-PI tuned", lti.as_ss(pid.cascade_ppi_ss(
        tuned["kp1_outer_per_s"], tuned["kp2_N_s_per_m"], tuned["ki_N_per_m"])), tuned)
    sv_axes = [ppi, ppi_t, lo, hi, hyb, hybrid(ppi_t, lo, "hybrid (tuned P-PI)")]
    gm = ([c.mass_grid[0], c.mass_grid[-1]] if quick else
          [c.mass_grid[0], c.mass_grid[len(c.mass_grid) // 2], c.mass_grid[-1]])
    gp = np.linspace(c.position_grid[0], c.position_grid[-1], 4 if quick else 10)
    sv = {"nominal": {}, "over_range": {}, "ppi_tuning": tuned}
    for a in sv_axes:
        r = servo.servo_margins(nominal, a)
        sv["nominal"][a.name] = r
        sv["over_range"][a.name] = servo.grid_margins(s, lambda _m, _c, a=a: a, gm, gp)
    sv["over_range"]["IGSLS"] = servo.grid_margins(s, lambda m, p: sched.axis(m, p), gm, gp)
    sv["over_range"]["hybrid IGSLS"] = servo.grid_margins(
        s, lambda m, p: hybrid(ppi, sched.axis(m, p)), gm, gp)
    sv["over_range"]["IGSLS"]["slowest_pole_per_s"] = max(
        servo.servo_margins(ballscrew_model(s, p, m), sched.axis(m, p))["slowest_pole_per_s"]
        for m in gm for p in gp[:: max(1, len(gp) // 3)])
    sv["over_range"]["hybrid IGSLS"]["slowest_pole_per_s"] = max(
        servo.servo_margins(ballscrew_model(s, p, m), hybrid(ppi, sched.axis(m, p)))
        ["slowest_pole_per_s"] for m in gm for p in gp[:: max(1, len(gp) // 3)])
    tm = list(c.mass_grid) if not quick else gm
    tp = gp if not quick else gp[::2]
    sv["mass_tolerance"] = {"IGSLS": servo.mass_tolerance(s, sched, tm, tp),
                            "hybrid IGSLS": servo.mass_tolerance(s, sched, tm, tp, with_ppi=ppi)}
    summ["servo"] = sv
    res["loop_bode"] = servo.loop_bode(nominal, [ppi, ppi_t, lo, hi, hyb])
    # -- time responses ------------------------------------------------------------------------
    table_pos = np.linspace(c.position_grid[0], c.position_grid[-1], 46 if quick else 91)
    n_ratio = nominal.n

    def run_fixed(axis, inputs, t_end, mass=m0):
        tab = lpv_tables(s, lambda _p: axis, table_pos, mass)
        return simulate_lpv(tab, t_end, inputs, dt=st.dt)

    def scenario(name, runs_in, ref, dist, t_end, transient):
        runs = {}
        for nm, run in runs_in.items():
            t, Y, ok = run(lambda tt: np.column_stack([ref(tt), np.zeros_like(tt), dist(tt)]),
                           t_end)
            r = ref(t)
            # no torque saturation is modelled: an error above 10 mm is loss of stability
            bounded = ok and float(np.max(np.abs(r - Y[:, 1]))) < _LOST_M
            runs[nm] = (t, Y, bounded, r, dist(t))
        tr = TimeResponse.from_runs(name, runs, n_ratio, transient, s)
        res[name] = tr
        summ[name] = tr.summary()
        return runs

    zero = np.zeros_like
    T = st.abrupt_duration
    abrupt_ref = lambda tt: reference_abrupt(tt, st.start_position, st.abrupt_distance, T)  # noqa: E731
    fixed = {a.name: (lambda inp, te, a=a: run_fixed(a, inp, te)) for a in (ppi, lo, hi, hyb)}
    runs = scenario("abrupt", fixed, abrupt_ref, zero, T + 0.3, st.transient_s)
    # mass estimate from the first 0.3 s of the P-PI transient (simulated, noise-free signals)
    t, Y, _ok, _r, _d = runs["P-PI"]
    sel = t <= 0.3
    a1, a2 = np.gradient(Y[:, 2], t), np.gradient(Y[:, 3], t)
    m_hat = estimate_carriage_mass(ballscrew_model(s, st.start_position, m0), Y[sel, 4],
                                   0 * t[sel], Y[sel, 2], Y[sel, 3], a1[sel], a2[sel])
    lo_m, hi_m = c.mass_grid[0], c.mass_grid[-1]
    summ["mass_estimate"] = {"true_kg": m0, "estimated_kg": m_hat,
                             "scheduled_kg": float(np.clip(m_hat, lo_m, hi_m)),
                             "clipped": bool(not lo_m <= m_hat <= hi_m)}
    # milling: feed at 3.58 mm/s with the tooth-passing force on the carriage
    mill_ref = lambda tt: st.start_position + st.feed_speed * tt  # noqa: E731
    mill_d = lambda tt: milling_force(tt, st.spindle_speed_hz, st.teeth, st.cutting_force,  # noqa: E731
                                      st.immersion)
    tm = st.milling_duration
    mill = scenario("milling", fixed, mill_ref, mill_d, tm, min(0.5 * tm, 0.3))
    del mill
    summ["milling"]["tooth_passing_hz"] = st.spindle_speed_hz * st.teeth
    # robustness in time: the same abrupt move from the 350 mm start
    far_ref = lambda tt: reference_abrupt(tt, st.unstable_start, min(st.abrupt_distance,  # noqa: E731
                                          0.99 * s.length - st.unstable_start), T)
    scenario("far_start", {k: fixed[k] for k in ("P-PI", "LSDP low", "LSDP high")}, far_ref,
             zero, T + 0.3, st.transient_s)
    # full travel with the scheduled controllers (plant and controller vary along the move)
    trav_ref = lambda tt: reference_smooth7(tt, st.travel_start, st.travel_end,  # noqa: E731
                                            st.travel_duration)

    def run_sched(with_ppi):
        def axis_at(p):
            a = sched.axis(m0, p)
            return hybrid(ppi, a) if with_ppi else a
        tab = lpv_tables(s, axis_at, table_pos, m0)
        return lambda inp, te: simulate_lpv(tab, te, inp, dt=st.dt)

    trav = {"P-PI": fixed["P-PI"], "IGSLS": run_sched(False), "hybrid IGSLS": run_sched(True),
            "LSDP low": fixed["LSDP low"]}
    scenario("travel", trav, trav_ref, zero, st.travel_duration + 0.3, st.transient_s)
    _sampled_scenarios(st, summ, res, {"P-PI": ppi, "P-PI tuned": ppi_t, "LSDP low": lo,
                                       "LSDP high": hi, "hybrid": hyb}, abrupt_ref, mill_ref,
                       mill_d, quick)
    return BallScrewStudy(summ, res)


def _sampled_scenarios(st, summ, res, axes, abrupt_ref, mill_ref, mill_d, quick):
    """Discrete controller, torque limit and quantised encoders (:mod:`.sampled`)."""
    from rotorlab.machining.ballscrew import sampled as sm

    s = st.drive
    m0 = s.carriage_mass
    fs = st.fs_hz
    pos = np.linspace(0.01, s.length, 40 if quick else 80)
    Ad, Bd = sm.plant_tables(s, m0, pos, 1.0 / fs)
    kw = {"mass": m0, "fs_hz": fs, "torque_limit": st.torque_limit,
          "linear_encoder_resolution": st.linear_encoder_resolution,
          "rotary_encoder_resolution": st.rotary_encoder_resolution, "tables": (pos, Ad, Bd)}
    n_ratio = ballscrew_model(s, st.start_position, m0).n
    T = st.abrupt_duration
    out = {"fs_hz": fs, "torque_limit_Nm": st.torque_limit,
           "linear_encoder_resolution_m": st.linear_encoder_resolution,
           "rotary_encoder_resolution_rad": st.rotary_encoder_resolution}

    def pack(name, runs, transient):
        tr = TimeResponse.from_runs(
            name, {k: (r.t, np.column_stack([r.x, n_ratio * r.torque]), r.bounded, r.r, r.d2)
                   for k, r in runs.items()}, n_ratio, transient, s)
        res[name] = tr
        out[name] = {k: r.metrics(transient) for k, r in runs.items()}

    zero = np.zeros_like
    far_ref = lambda tt: reference_abrupt(tt, st.unstable_start, min(st.abrupt_distance,  # noqa: E731
                                          0.99 * s.length - st.unstable_start), T)
    runs = {k: sm.simulate_sampled(s, a, T + 0.3, far_ref, zero, **kw) for k, a in axes.items()}
    pack("sampled_far_start", runs, st.transient_s)
    tm = st.milling_duration
    runs = {k: sm.simulate_sampled(s, a, tm, mill_ref, mill_d, **kw) for k, a in axes.items()}
    pack("sampled_milling", runs, min(0.5 * tm, 0.3))
    mm = out["sampled_milling"]
    out["milling_torque_ratio_high_low"] = (mm["LSDP high"]["torque_peak_to_peak_Nm"]
                                            / mm["LSDP low"]["torque_peak_to_peak_Nm"])
    # online mass estimate on the sampled P-PI abrupt move (noisy, quantised signals)
    r = sm.simulate_sampled(s, axes["P-PI"], min(T, 1.0), abrupt_ref, zero, **kw)
    me = sm.recursive_mass_estimate(s, r, mass_true=m0, position=st.start_position,
                                    torque_noise=st.torque_noise, seed=0)
    out["mass_estimate"] = {k: me[k] for k in ("estimate_kg", "convergence_time_s", "band")}
    out["mass_estimate"]["true_kg"] = m0
    out["mass_estimate"]["torque_noise_Nm"] = st.torque_noise
    summ["sampled"] = out
