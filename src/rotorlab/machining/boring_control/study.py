"""The chapter-8 workflow as one API function: :func:`run_boring_study`.

Steps (thesis sections 8.5-8.6):

1. open-loop lobes of the stationary bar (SB) without and with the bore errors (exact additive
   model, spectral collocation), and the rotating bar (RB) at 600 rpm under both chip forms
   (thesis form by the engine; consistent form exactly in the rotating frame);
2. the three SB designs at the cutting point (depth, feed, speed): loop shaping, PD, PD^lambda
   (:mod:`.design`), each verified on the exact delay system;
3. 2 s time responses through the shared cutting simulator (actuator Table 8.1, saturation,
   band-pass filter): peak control forces, the lambda = 0.2 fluctuation;
4. RB closed loop at 1.6 mm: the least derivative gain that stabilises it (spectral
   multipliers) for each chip form, with its peak and remaining harmonic force.

It never modifies its inputs; figures and the thesis comparison live in
:mod:`rotorlab.cases.chapter8`.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np
import xarray as xr

from rotorlab.core.errors import UnstableError, message
from rotorlab.core.result import Result, jsonable
from rotorlab.machining.boring_control.design import (
    Evaluator,
    design_fopd,
    design_loop_shaping,
    design_pd,
    response_metrics,
)
from rotorlab.machining.boring_control.plant import Controller
from rotorlab.machining.boring_control.simulate import deflection_bound, gl_memory, simulate_boring
from rotorlab.machining.boring_control.spec import BoringControlSpec
from rotorlab.machining.boring_control.verify import SBStability, periodic_stability

__all__ = ["BoringStudy", "BoringLobes", "run_boring_study", "rb_least_gain"]


class BoringLobes(Result):
    """Open-loop critical depth (m) versus speed (rpm): SB without/with bore errors, RB under both
    chip forms (``case`` coordinate)."""

    def summary(self) -> dict:
        d = self.data["critical_depth_m"]
        out = {}
        for c in d["case"].values:
            v = d.sel(case=c).values
            out[str(c)] = {"min_m": float(np.nanmin(v)), "max_m": float(np.nanmax(v))}
        return jsonable(out)

    def plot(self, ax=None):
        import matplotlib.pyplot as plt

        if ax is None:
            _, ax = plt.subplots(figsize=(7, 4))
        d = self.data["critical_depth_m"]
        for c in d["case"].values:
            ax.semilogy(d["speed_rpm"].values, 1e3 * d.sel(case=c).values, ".-", ms=3, label=str(c))
        ax.set_xlabel("spindle speed (rpm)")
        ax.set_ylabel("critical (minimum) depth (mm)")
        ax.legend(fontsize=7)
        ax.grid(alpha=0.3)
        return ax


@dataclass
class BoringStudy:
    """Outcome of :func:`run_boring_study`: ``summary`` (JSON-safe), ``results`` and controllers."""

    summary: dict
    results: dict[str, Result] = field(default_factory=dict)
    controllers: dict[str, Controller] = field(default_factory=dict)


def _fluctuation(res, t_from: float) -> dict:
    d = res.data
    t = d["time_s"].values
    u = d["f_act_n"].values[:, 0]
    late = u[t >= t_from]
    return {"late_peak_n": float(np.abs(late).max()) if late.size else 0.0,
            "late_rms_n": float(np.sqrt(np.mean(late**2))) if late.size else 0.0,
            "late_std_n": float(np.std(late)) if late.size else 0.0}


def rb_least_gain(spec: BoringControlSpec, rb_frame: str, kd_hi: float = 2e6, rtol: float = 0.05) -> dict:
    """Least derivative gain (kp = 0) that stabilises the RB at ``spec.rb.depth`` (bisection on kd).

    Returns ``{"kd": ..., "spectral_radius": ...}``; ``kd = None`` when even ``kd_hi`` (N s/m)
    does not stabilise it.
    """
    proc = spec.process.replace(rotating=True, rb_frame=rb_frame, controller=None)
    fz = (spec.filter.low_hz, spec.filter.high_hz)

    def rho(kd):
        return periodic_stability(proc, Controller("pd", 0.0, kd, filter_hz=fz), spec.rb.speed_rpm,
                                  spec.rb.depth)["spectral_radius"]

    r_hi = rho(kd_hi)
    if r_hi >= 1.0:
        return {"kd": None, "spectral_radius_at_kd_max": r_hi, "kd_max": kd_hi}
    lo, hi = 0.0, kd_hi
    k = kd_hi / 16.0                      # geometric bracket first, then bisection
    while k > 1e3 and rho(k) < 1.0:
        hi, k = k, k / 4.0
    lo = k
    while hi - lo > rtol * hi:
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if rho(mid) >= 1.0 else (lo, mid)
    return {"kd": hi, "spectral_radius": rho(hi)}


def _lobes(spec: BoringControlSpec, quick: bool) -> BoringLobes:
    from rotorlab.machining.boring import boring_model
    from rotorlab.machining.lobes import frequency_domain_lobes
    from rotorlab.stability.lobes import lobes

    sb = spec.process.replace(rotating=False, controller=None, ovality=None, eccentricity=None)
    speeds = np.linspace(400.0, 1200.0, 3 if quick else 9)
    nominal = frequency_domain_lobes(boring_model(sb), speeds, 0.005)["min_depth_m"]
    cases = {"no bore error": nominal}
    for name, kw in (("ovality 100/99.9 mm", {"ovality": {}}), ("eccentricity 0.05 mm", {"eccentricity": {}})):
        m = boring_model(sb.replace(**kw))
        cases[name] = lobes(m, speeds, 0.005, method="spectral", n_scan=8, rtol=1e-4).data["min_depth_m"].values
    # Figure 8.14: the rotating bar, thesis chip form (periodic, spectral) and consistent form
    # (exact, autonomous in the rotating frame)
    from rotorlab.machining.boring import rotating_frame_critical_depth

    rb = sb.replace(rotating=True)
    cases["RB thesis chip form"] = lobes(boring_model(rb.replace(rb_frame="thesis")), speeds, spec.rb.depth_max,
                                         method="spectral", n_scan=8, rtol=1e-4).data["min_depth_m"].values
    cases["RB consistent chip form"] = rotating_frame_critical_depth(rb.replace(rb_frame="rotating"), speeds)[0]
    ds = xr.Dataset({"critical_depth_m": (("case", "speed_rpm"), np.array(list(cases.values())))},
                    coords={"case": list(cases), "speed_rpm": speeds})
    return BoringLobes(ds)


def _sim_dataset(res) -> xr.Dataset:
    d = res.data
    return xr.Dataset({"f_act_n": d["f_act_n"][:, 0], "tip_x_m": d["d_m"][:, 1], "tip_y_m": d["d_m"][:, 2],
                       "current_a": d["current_a"][:, 0]})


class BoringResponses(Result):
    """Time responses (force, displacement) of the designs, one ``case`` each."""

    def summary(self) -> dict:
        f = self.data["f_act_n"]
        return jsonable({str(c): float(np.abs(f.sel(case=c)).max()) for c in f["case"].values})

    def plot(self, ax=None):
        import matplotlib.pyplot as plt

        if ax is None:
            _, ax = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
        d = self.data
        for c in d["case"].values:
            ax[0].plot(d["time_s"], d["f_act_n"].sel(case=c), lw=0.7, label=str(c))
            ax[1].plot(d["time_s"], 1e6 * d["tip_x_m"].sel(case=c), lw=0.7, label=str(c))
        ax[0].set_ylabel("actuator force (N)")
        ax[1].set_ylabel("tip deflection x (um)")
        ax[1].set_xlabel("time (s)")
        ax[0].legend(fontsize=7)
        return ax


def _stack(sims: dict) -> xr.Dataset:
    return xr.concat([_sim_dataset(r) for r in sims.values()], dim=xr.DataArray(list(sims), dims="case"))


def run_boring_study(spec: BoringControlSpec, quick: bool = False) -> BoringStudy:
    """Run the chapter-8 workflow (see the module docstring).

    Parameters
    ----------
    spec : BoringControlSpec
    quick : bool
        Fewer lobe speeds, optimiser evaluations (at most 60) and loop-shaping weights, 1 s
        responses, no stability-only sensitivity.

    Returns
    -------
    BoringStudy

    Raises
    ------
    UnstableError
        A design that cannot be made stable (never an unstable controller).
    """
    timings = {}
    t0 = time.perf_counter()
    if quick:
        w = [g for g in spec.loop_shaping.weight_gains if g in (1.0, 1.5, 3.0)] or spec.loop_shaping.weight_gains
        spec = spec.replace(max_evaluations=min(spec.max_evaluations, 60), duration_s=min(spec.duration_s, 1.0),
                            pd=spec.pd.replace(n_grid=min(spec.pd.n_grid, 9)),
                            loop_shaping=spec.loop_shaping.replace(weight_gains=w))
    summary: dict = {"speed_rpm": spec.speed_rpm, "depth_m": spec.depth, "feed_m_per_rev": spec.feed,
                     "duration_s": spec.duration_s, "rb_depth_m": spec.rb.depth, "rb_feed_m_per_rev": spec.rb.feed,
                     "actuator": spec.actuator, "actuator_mode": spec.actuator_mode,
                     "filter_hz": [spec.filter.low_hz, spec.filter.high_hz]}
    results: dict[str, Result] = {}
    # 1. open loop
    lob = _lobes(spec, quick)
    results["lobes"] = lob
    ev = Evaluator(spec)
    ol = SBStability(ev.plant, spec.speed_rpm)(None, spec.depth)
    from rotorlab.machining.boring import boring_model, rotating_frame_critical_depth
    from rotorlab.machining.lobes import absolute_critical_depth
    from rotorlab.stability.lobes import lobes

    n_rb = spec.rb.speed_rpm
    rb_th = lobes(boring_model(spec.process.replace(rotating=True, rb_frame="thesis", controller=None)),
                  [n_rb], spec.rb.depth_max, n_scan=12, rtol=1e-4).data["min_depth_m"].values[0]
    rb_cons = rotating_frame_critical_depth(spec.process.replace(rotating=True, rb_frame="rotating",
                                                                 controller=None), [n_rb])[0][0]
    sb_at_rb = SBStability(ev.plant, n_rb)(None, 1e-4)["critical_depth_m"]
    d = lob.data["critical_depth_m"]
    summary["open_loop"] = {
        "sb_envelope_m": absolute_critical_depth(boring_model(ev.proc))["depth_m"],
        "sb_envelope_kn544_m": absolute_critical_depth(boring_model(ev.proc.replace(
            coefficients=ev.proc.coefficients.replace(kn=544e6))))["depth_m"],
        "sb_at_speed_m": ol["critical_depth_m"], "sb_lobes_min_m": float(np.nanmin(d.values[0])),
        "sb_at_rb_speed_m": sb_at_rb,
        "rb_thesis_form_m": float(rb_th), "rb_consistent_form_m": float(rb_cons),
        "bore_error": {str(c): {"speeds_rpm": d["speed_rpm"].values.tolist(),
                                "critical_depth_m": d.sel(case=c).values.tolist()} for c in d["case"].values
                       if not str(c).startswith("RB")},
        "rb_lobes": {str(c): {"speeds_rpm": d["speed_rpm"].values.tolist(),
                              "critical_depth_m": d.sel(case=c).values.tolist()} for c in d["case"].values
                     if str(c).startswith("RB")},
    }
    timings["open_loop"] = time.perf_counter() - t0
    # 2. designs
    designs, ctrls = {}, {}
    for name, fn in (("loop_shaping", lambda: design_loop_shaping(spec, ev)),
                     ("pd", lambda: design_pd(spec, ev)),
                     ("fopd", lambda: design_fopd(spec, ctrls["pd"].kp, ev, pd=ctrls["pd"]))):
        t1 = time.perf_counter()
        c, rec = fn()
        ctrls[name] = c
        designs[name] = {"controller": c.summary(), **{k: v for k, v in rec.items() if k != "map"}}
        timings[f"design_{name}"] = time.perf_counter() - t1
    summary["designs"] = designs
    # False: the optimiser stopped at max_evaluations (the design is feasible, maybe not optimal)
    summary["optimiser_converged"] = {k: bool(designs[k]["converged"]) for k in ("pd", "fopd")}
    # sensitivity (full runs): the same optimisation with the stability constraint only
    if not quick:
        t1 = time.perf_counter()
        loose = spec.replace(settle_fraction=0.999)
        ev2 = Evaluator(loose, ev.plant)
        pd2, r_pd2 = design_pd(loose, ev2)
        fo2, r_fo2 = design_fopd(loose, pd2.kp, ev2, pd=pd2)
        ls_ok = [c for c in designs["loop_shaping"]["candidates"] if c.get("stable")
                 and not c.get("diverged", True) and c.get("depth_margin", 0) >= spec.depth_margin]
        ls2 = min(ls_ok, key=lambda c: c["peak_force_n"])
        summary["designs_stability_only"] = {
            "loop_shaping": {"weight_gain": ls2["weight_gain"], "peak_force_n": ls2["peak_force_n"],
                             "depth_margin": ls2["depth_margin"], "settle_ratio": ls2["settle_ratio"]},
            "pd": {"controller": pd2.summary(), "peak_force_n": r_pd2["peak_force_n"],
                   "depth_margin": r_pd2["depth_margin"], "settle_ratio": r_pd2["settle_ratio"]},
            "fopd": {"controller": fo2.summary(), "peak_force_n": r_fo2["peak_force_n"],
                     "depth_margin": r_fo2["depth_margin"], "settle_ratio": r_fo2["settle_ratio"]}}
        timings["designs_stability_only"] = time.perf_counter() - t1
    # lambda = 0.2 with the least stabilising kd (x 1.2) at the PD's kp
    lam_lo = spec.fopd.fluctuation_lam
    kp = ctrls["pd"].kp
    stab = ev.stab
    kd = None
    fz = (spec.filter.low_hz, spec.filter.high_hz)
    for k in np.geomspace(1e4, 1e9, 121):
        if stab(Controller("fopd", kp, k, lam_lo, filter_hz=fz), spec.depth)["depth_margin"] >= spec.depth_margin \
                and stab(Controller("fopd", kp, k, lam_lo, filter_hz=fz), spec.depth)["stable"]:
            kd = 1.2 * k
            break
    if kd is None:
        raise UnstableError(message(f"PD^lambda with lambda = {lam_lo:g}", "stabilisable by some kd <= 1e9",
                                    "none found", "raise fopd.fluctuation_lam."))
    ctrls["fopd_low_lambda"] = Controller("fopd", kp, kd, lam_lo, filter_hz=fz)
    # 3. time responses (2 s)
    sims = {}
    for name, c in ctrls.items():
        t1 = time.perf_counter()
        sims[name] = ev.simulate(c, spec.duration_s)
        timings[f"simulate_{name}"] = time.perf_counter() - t1
    resp = {}
    for name, r in sims.items():
        m = response_metrics(r, spec.settle_time_s)
        resp[name] = {**m, **_fluctuation(r, 0.5 * spec.duration_s),
                      "stability": ev.stability(ctrls[name]),
                      "peak_tip_deflection_m": float(np.abs(r.data["d_m"].values[:, 1]).max())}
        rs = r.summary()
        resp[name].update(peak_current_a=rs["peak_current_a"], saturation_fraction=rs["saturation_fraction"])
        if ctrls[name].kind == "fopd":
            resp[name]["gl_memory_samples"] = gl_memory(ctrls[name], 1.0 / spec.sample_rate_hz,
                                                         spec.fopd.force_tolerance,
                                                         deflection_bound(ev.plant, spec.depth, spec.feed))
            resp[name]["gl_memory_s"] = resp[name]["gl_memory_samples"] / spec.sample_rate_hz
    summary["responses"] = resp
    results["sb_responses"] = BoringResponses(_stack(sims))
    # the designs with the bore errors (time-periodic, engine multipliers; width w .. w + 0.1 mm)
    t1 = time.perf_counter()
    bore = {}
    for bname, kw in (("ovality", {"ovality": {}}), ("eccentricity", {"eccentricity": {}})):
        proc = ev.proc.replace(**kw)
        bore[bname] = {k: periodic_stability(proc, ctrls[k], spec.speed_rpm, spec.depth,
                                             order=None if k == "pd" else 100)["spectral_radius"]
                       for k in ("loop_shaping", "pd", "fopd")}
    # Figure 8.12: PD with eccentricity -> a once-per-revolution force after the transient
    proc = ev.proc.replace(eccentricity={})
    r_ecc = simulate_boring(proc, ctrls["pd"], speed_rpm=spec.speed_rpm, depth=spec.depth, feed=spec.feed,
                            duration_s=spec.duration_s, actuator=spec.actuator_spec(),
                            actuator_mode=spec.actuator_mode, sample_rate_hz=spec.sample_rate_hz,
                            noise_std=spec.noise_std, seed=spec.seed)
    late = _fluctuation(r_ecc, 0.5 * spec.duration_s)
    d_ecc = r_ecc.data
    tt = d_ecc["time_s"].values
    x = d_ecc["d_m"].values[:, 1][tt >= 0.5 * spec.duration_s]
    spec_x = np.abs(np.fft.rfft(x - x.mean()))
    f_ax = np.fft.rfftfreq(x.size, tt[1] - tt[0])
    summary["bore_error_closed_loop"] = {
        "spectral_radius": bore, "pd_eccentricity": {**late, "dominant_frequency_hz": float(f_ax[np.argmax(spec_x)]),
                                                     "revolution_frequency_hz": spec.speed_rpm / 60.0,
                                                     "tip_x_late_peak_to_peak_m": float(np.ptp(x))},
        "pd_no_bore_error": _fluctuation(sims["pd"], 0.5 * spec.duration_s)}
    timings["bore_error_closed_loop"] = time.perf_counter() - t1
    # 4. rotating bar at 1.6 mm
    rb = {}
    rb_sims = {}
    for form in ("thesis", "rotating"):
        t1 = time.perf_counter()
        g = rb_least_gain(spec, form)
        entry = {"least_kd": g}
        if g.get("kd") is not None:
            # the stabilising kd (1.2 ... 8 x the least) with the smallest simulated peak force
            proc = spec.process.replace(rotating=True, rb_frame=form, controller=None)
            scan = []
            for f in ((2.0, 4.0) if quick else (1.2, 1.5, 2.0, 3.0, 5.0, 8.0)):
                c = Controller("pd", 0.0, f * g["kd"], filter_hz=fz)
                r = simulate_boring(proc, c, speed_rpm=spec.rb.speed_rpm, depth=spec.rb.depth, feed=spec.rb.feed,
                                    duration_s=spec.duration_s, actuator=spec.actuator_spec(),
                                    actuator_mode=spec.actuator_mode, sample_rate_hz=spec.sample_rate_hz,
                                    noise_std=spec.noise_std, seed=spec.seed)
                m = response_metrics(r, spec.settle_time_s)
                scan.append((m["peak_force_n"], f, c, r, m))
            _, f, c, r, m = min(scan, key=lambda z: z[0])
            # the chosen gain is verified again on the periodic delay system (the bisection only
            # bracketed the least gain; stability need not be monotone in kd)
            rho_c = periodic_stability(proc, c, spec.rb.speed_rpm, spec.rb.depth)["spectral_radius"]
            if not rho_c < 1.0:
                raise UnstableError(message(f"The RB ({form} chip form) PD with kd = {c.kd:.4g} N s/m "
                                            f"({f:g} x the least stabilising kd)",
                                            "a stable closed loop (spectral radius of the monodromy < 1)",
                                            f"spectral radius {rho_c:.4f}",
                                            "report it with the config; try other rb.depth or rb.speed_rpm."))
            rb_sims[f"RB {form} form, PD"] = r
            entry.update({"controller": c.summary(), "kd_over_least": f, "spectral_radius": rho_c, **m,
                          **_fluctuation(r, 0.75 * spec.duration_s), "late_from_s": 0.75 * spec.duration_s,
                          "scan": [{"kd": z[2].kd, "peak_force_n": z[0]} for z in scan]})
            # Figure 8.17: the same controller at 4 x the feed (20 um/rev): the harmonic force
            # of the rotating static force grows with the feed (linear model)
            r4 = simulate_boring(proc, c, speed_rpm=spec.rb.speed_rpm, depth=spec.rb.depth, feed=4 * spec.rb.feed,
                                 duration_s=spec.duration_s, actuator=spec.actuator_spec(),
                                 actuator_mode=spec.actuator_mode, sample_rate_hz=spec.sample_rate_hz,
                                 noise_std=spec.noise_std, seed=spec.seed)
            entry["feed_x4"] = {"feed_m_per_rev": 4 * spec.rb.feed, **_fluctuation(r4, 0.75 * spec.duration_s)}
            if form == "thesis" and not quick:
                # Figure 8.16: PD^lambda (the SB design's order) on the RB, least stabilising kd x 2
                # (the SB optimum's order; lam_initial when that optimum is the PD, lam -> 1)
                lam = ctrls["fopd"].lam if ctrls["fopd"].lam < 0.999 else spec.fopd.lam_initial
                w0 = 2 * np.pi * ev.plant.frequency_hz
                kd_eq = f * g["kd"] * w0 ** (1 - lam) / np.sin(lam * np.pi / 2)
                cf = Controller("fopd", 0.0, kd_eq, lam, filter_hz=fz)
                rho_f = periodic_stability(proc, cf, spec.rb.speed_rpm, spec.rb.depth, order=100)["spectral_radius"]
                entry_f = {"controller": cf.summary(), "spectral_radius": rho_f}
                if rho_f < 1.0:
                    rf = simulate_boring(proc, cf, speed_rpm=spec.rb.speed_rpm, depth=spec.rb.depth, feed=spec.rb.feed,
                                         duration_s=spec.duration_s, actuator=spec.actuator_spec(),
                                         actuator_mode=spec.actuator_mode, sample_rate_hz=spec.sample_rate_hz,
                                         force_tolerance=spec.fopd.force_tolerance,
                                         noise_std=spec.noise_std, seed=spec.seed)
                    rb_sims[f"RB {form} form, PD^lambda"] = rf
                    entry_f.update({**response_metrics(rf, spec.settle_time_s),
                                    **_fluctuation(rf, 0.75 * spec.duration_s)})
                entry["fopd"] = entry_f
        rb[form] = entry
        timings[f"rb_{form}"] = time.perf_counter() - t1
    summary["rb_closed_loop"] = rb
    if rb_sims:
        results["rb_responses"] = BoringResponses(_stack(rb_sims))
    summary["timings_s"] = {k: round(v, 2) for k, v in timings.items()}
    summary["wall_time_s"] = round(time.perf_counter() - t0, 2)
    return BoringStudy(jsonable(summary), results, ctrls)
