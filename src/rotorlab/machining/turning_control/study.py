"""The chapter-7 workflow as one API function: :func:`run_turning_study`.

spec -> LPV plant and delay model -> three verified controllers -> dense-grid verification
and productivity maps -> closed-loop lobes (exact, checked by spectral collocation) -> time
simulations of the 600 rpm case with the actuator in the loop -> actuator authority versus
demand. Returns a :class:`TurningStudy` (JSON-safe ``summary`` and Result objects). Thesis
comparisons live in :mod:`rotorlab.cases.chapter7`.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from rotorlab.core.errors import ConvergenceError, ParameterError, UnstableError, message
from rotorlab.core.result import Result, jsonable
from rotorlab.machining.turning_control import design as _design
from rotorlab.machining.turning_control import plant as _plant
from rotorlab.machining.turning_control import verify as _verify
from rotorlab.machining.turning_control.spec import TurningControlSpec

__all__ = ["TurningStudy", "LobesMap", "actuator_authority", "run_turning_study"]


class LobesMap(Result):
    """Closed-loop lobes per controller at a few (pass, location) points (exact method)."""

    def summary(self) -> dict:
        ds = self.data
        out = {}
        for c in ds["controller"].values:
            d = ds["critical_depth_m"].sel(controller=c).values
            u = ds["stable_up_to_max"].sel(controller=c).values
            out[str(c)] = [{"pass": float(ds["point_pass"].values[i]),
                            "location_m": float(ds["point_location_m"].values[i]),
                            "min_depth_m": float(d[i].min()),
                            "stable_up_to_depth_max": bool(u[i].all())} for i in range(d.shape[0])]
        return jsonable(out)

    def plot(self, ax=None):
        import matplotlib.pyplot as plt

        ds = self.data
        npt = ds.sizes["point"]
        if ax is None:
            _, ax = plt.subplots(1, npt, figsize=(5 * npt, 3.6), squeeze=False)
            ax = ax[0]
        for i, a in enumerate(np.atleast_1d(ax)):
            for c in ds["controller"].values:
                a.semilogy(ds["speed_rpm"], 1e6 * ds["critical_depth_m"].sel(controller=c, point=i), lw=0.8, label=str(c))
            a.axhline(1e6 * ds.attrs["depth_max_m"], color="k", lw=0.5, ls=":")
            a.set_title(f"pass {ds['point_pass'].values[i]:g}, tool at {ds['point_location_m'].values[i]:g} m")
            a.set_xlabel("spindle speed (rpm)")
            a.set_ylabel("critical depth (um)")
            a.legend(fontsize=7)
        return ax


class TimeResponses(Result):
    """Simulated runs (controller x case) on a common time axis (decimated)."""

    def summary(self) -> dict:
        return jsonable(self.data.attrs.get("summaries_json", "{}"))

    def plot(self, ax=None):
        import matplotlib.pyplot as plt

        ds = self.data
        runs = list(ds["run"].values)
        if ax is None:
            _, ax = plt.subplots(len(runs), 2, figsize=(10, 1.8 * len(runs)), squeeze=False,
                                 sharex=True)
        for i, r in enumerate(runs):
            ax[i, 0].plot(ds["time_s"], 1e6 * ds["y_m"].sel(run=r), lw=0.5)
            ax[i, 0].set_ylabel("y (um)")
            ax[i, 0].set_title(str(r), fontsize=8)
            ax[i, 1].plot(ds["time_s"], ds["f_act_n"].sel(run=r), lw=0.5)
            ax[i, 1].set_ylabel("F_act (N)")
        ax[-1, 0].set_xlabel("time (s)")
        ax[-1, 1].set_xlabel("time (s)")
        return ax


@dataclass
class TurningStudy:
    """Outcome of :func:`run_turning_study`: ``summary`` (JSON-safe), ``results``,
    ``controllers`` and the ``spec`` that produced them."""

    summary: dict
    results: dict[str, Result] = field(default_factory=dict)
    controllers: dict = field(default_factory=dict)
    spec: TurningControlSpec | None = None


def actuator_authority(spec: TurningControlSpec) -> dict:
    """Force authority of the actuator (eq 7.1-7.3) and accuracy of the inverse force model.

    The inverse is analytic (the quadratic of :meth:`ActuatorSpec.current_for_force`); its
    round-trip error is measured against the forward law, and the linear inverse ``F / k_i``
    (what a controller without gap compensation uses) is measured too.
    """
    act = spec.actuator.actuator()
    F = np.linspace(-0.95, 0.95, 41) * act.max_force
    gaps = np.linspace(-0.05, 0.05, 5) * act.gap      # +-150 um: far beyond the shaft deflections
    rt, lin = 0.0, 0.0
    for g in gaps:
        i = act.current_for_force(F, g, saturate=False)
        rt = max(rt, float(np.max(np.abs(act.force(i, g) - F))) / act.max_force)
        lin = max(lin, float(np.max(np.abs(act.force(F / act.current_gain, g) - F))) / act.max_force)
    tau = act.inductance / act.resistance
    w = 2 * np.pi * 350.0
    i_amp = spec.actuator.voltage_limit / np.hypot(act.resistance, w * act.inductance)
    return {"k_N_m2_per_A2": act.k, "current_gain_N_per_A": act.current_gain,
            "negative_stiffness_N_per_m": act.negative_stiffness, "gap_m": act.gap,
            "max_force_at_current_limit_N": act.max_force, "current_limit_A": spec.actuator.current_limit,
            "voltage_limit_V": spec.actuator.voltage_limit, "resistance_ohm": act.resistance,
            "inductance_H": act.inductance, "coil_time_constant_s": tau,
            "current_amplitude_at_350Hz_voltage_limit_A": float(min(i_amp, spec.actuator.current_limit)),
            "inverse_roundtrip_error_rel": rt, "linear_inverse_error_rel": lin}


def _amplitude_ratio(r) -> float:
    """Vibration growth of a run: std of the shaft deflection at the tool over the last quarter
    over that of the second quarter (each window de-meaned; the first quarter holds the
    entry transient)."""
    d = np.asarray(r.data["d_m"].values)[:, 1]
    d = d[np.isfinite(d)]
    n = d.size
    if n < 8:
        return float("nan")
    a, b = d[n // 4:n // 2], d[3 * n // 4:]
    return float(np.std(b - b.mean()) / max(np.std(a - a.mean()), 1e-300))


def _verdict(r) -> str:
    """"diverged" (the simulator stopped the run), "growing" (amplitude ratio > 1.5) or "stable"."""
    if r.summary().get("diverged"):
        return "diverged"
    return "growing" if _amplitude_ratio(r) > 1.5 else "stable"


def _dc_gain(K) -> float:
    """Static gain ``K(0)`` of a SISO state-space controller (N/m)."""
    A, B, C, D = (np.atleast_2d(np.asarray(getattr(K, k), float)) for k in "ABCD")
    if A.size == 0:
        return float(D[0, 0])
    return float(D[0, 0] - (C @ np.linalg.solve(A, B))[0, 0])


def _probe_mean(r) -> float:
    """Mean probe signal over the second half of a run (m): the static deflection held."""
    y = np.asarray(r.data["y"].values, float).reshape(r.data.sizes["time_s"], -1)[:, 0] if "y" in r.data else None
    if y is None:
        return float("nan")
    y = y[np.isfinite(y)]
    return float(np.mean(y[y.size // 2:])) if y.size else float("nan")


def _check_gap(spec: TurningControlSpec) -> dict:
    pts = [_plant.frozen_point(spec, p, x) for p in (0.0, spec.shaft.n_passes)
           for x in np.linspace(*spec.location_range, 9)]
    defl = max(_plant.static_deflection(spec, q) for q in pts)
    gap = spec.actuator.actuator().gap
    if gap <= defl:
        raise ParameterError(message("The actuator air gap", f"larger than the static shaft deflection under the "
                                     f"feed force ({1e6 * defl:.1f} um at the design depth)", f"{1e6 * gap:.1f} um",
                                     "increase the gap or lower the design depth."))
    return {"max_static_deflection_m": defl, "gap_m": gap}


def run_turning_study(spec: TurningControlSpec, quick: bool = False, simulate: bool = True) -> TurningStudy:
    """Run the whole chapter-7 workflow (see the module docstring).

    Parameters
    ----------
    spec : TurningControlSpec
    quick : bool
        Coarser verification grid, fewer lobe speeds and shorter simulations.
    simulate : bool
        Run the time simulations.

    Returns
    -------
    TurningStudy

    Raises
    ------
    ParameterError
        Bad inputs (checked by the spec and here: the actuator gap against the static
        deflection).
    ConvergenceError, UnstableError
        A design that cannot be verified (never returned).
    """
    import xarray as xr

    t0 = time.perf_counter()
    summ: dict = {"timings_s": {}}
    res: dict[str, Result] = {}

    def tick(name, t):
        summ["timings_s"][name] = round(time.perf_counter() - t, 2)

    t = time.perf_counter()
    summ["gap_check"] = _check_gap(spec)
    summ["actuator"] = actuator_authority(spec)
    summ["delay_model"] = _plant.delay_model(spec)
    lp = _plant.lpv_plant(spec)
    summ["lpv_plant"] = {"parameters": list(lp.names), "lower": lp.lower.tolist(), "upper": lp.upper.tolist(),
                         "n_vertices": lp.n_vertices, "affine_residual": lp.residual,
                         "cubic_fit_error": lp.fit.max_relative_error}
    tick("plant", t)
    t = time.perf_counter()
    ctl = _design.design_all(spec, lp)
    summ["designs"] = {k: v.info for k, v in ctl.items()}
    from rotorlab.machining.turning_control.certificate import LPVCertificate

    res["certificate"] = LPVCertificate.from_controller(ctl["LPV"])     # X, Y, vertex controllers
    summ["certificate"] = res["certificate"].summary()
    tick("designs", t)
    # -- dense frozen-grid verification and productivity maps --------------------------------
    t = time.perf_counter()
    kw = {"passes": np.linspace(0, spec.shaft.n_passes, 3), "locations": np.linspace(0.05, 0.45, 5)} if quick else {}
    ver = _verify.verify_grid(spec, ctl, **kw)
    res["verification"] = ver
    summ["verification"] = ver.summary()
    tick("verification", t)
    # -- the 600 rpm case: open loop and closed loop at 0.2 m from the right end -------------
    t = time.perf_counter()
    x0 = spec.nominal_location
    case = {}
    for p in (0.0, 1.0, float(spec.shaft.n_passes)):
        row = {}
        for nm in ["open loop", *ctl]:
            Ksi = None if nm == "open loop" else ctl[nm].at_si(p, x0)
            one = _verify.critical_depths(_verify.engine_model(spec, p, x0, Ksi), [spec.speed_rpm], spec.depth_max)
            three = _verify.critical_depths(_verify.engine_model(spec, p, x0, Ksi, n_shaft_modes=3),
                                            [spec.speed_rpm], spec.depth_max)
            row[nm] = {"critical_depth_m": float(one["depth_m"][0]), "stable_up_to_depth_max": bool(one["stable_up_to_max"][0]),
                       "critical_depth_3_modes_m": float(three["depth_m"][0]),
                       "stable_at_design_depth": bool(min(one["depth_m"][0], three["depth_m"][0]) > spec.design_depth)}
        case[f"pass {p:g}"] = row
    # the thesis's way: nominal H-infinity designed with the delay by the Pade model (eq 7.28)
    try:
        pade = _design.pade_hinf(spec, 2)
        case["pade_hinf"] = {"info": pade.info, **{
            f"pass {p:g}": float(_verify.critical_depths(_verify.engine_model(spec, p, x0, pade.at_si(p, x0)),
                                                         [spec.speed_rpm], spec.depth_max)["depth_m"][0])
            for p in (0.0, float(spec.shaft.n_passes))}}
    except (ConvergenceError, UnstableError) as exc:
        case["pade_hinf"] = {"error": str(exc)}
    # the first pass at which the design depth is lost at the nominal location (pass scan)
    scan = np.arange(0.0, spec.shaft.n_passes + 0.5, 2.0 if quick else 1.0)
    first = {}
    for nm in ["open loop", *ctl]:
        first[nm] = None
        for p in scan:
            Ksi = None if nm == "open loop" else ctl[nm].at_si(p, x0)
            d = _verify.critical_depths(_verify.engine_model(spec, p, x0, Ksi), [spec.speed_rpm], spec.depth_max)
            if d["depth_m"][0] <= spec.design_depth:
                first[nm] = float(p)
                break
    # DC behaviour: static actuator force K(0) x_static against the feed-force deflection
    static = {}
    for p in (0.0, float(spec.shaft.n_passes)):
        x_st = _plant.static_deflection(spec, _plant.frozen_point(spec, p, x0))
        static[f"pass {p:g}"] = {"static_deflection_m": x_st, **{
            nm: {"dc_gain_N_per_m": _dc_gain(c.at_si(p, x0)), "static_force_n": _dc_gain(c.at_si(p, x0)) * x_st}
            for nm, c in ctl.items()}}
    case["static"] = static
    summ["case"] = {"speed_rpm": spec.speed_rpm, "location_m": x0, "design_depth_m": spec.design_depth, **case,
                    "first_pass_losing_design_depth": first, "passes_scanned": scan.tolist()}
    tick("case", t)
    # -- closed-loop lobes (exact), checked by spectral collocation ---------------------------
    t = time.perf_counter()
    pts = [(0.0, x0), (float(spec.shaft.n_passes), x0)]
    n_sp = 41 if quick else spec.lobes_n_speeds
    lob = _verify.closed_loop_lobes(spec, ctl, pts, np.linspace(*spec.lobes_speed_range_rpm, n_sp))
    res["lobes"] = LobesMap(lob)
    summ["lobes"] = res["lobes"].summary()
    # exact vs spectral at the case speed on a subset of (pass, location): passes {0, n/2, n} x
    # (location_range ends, nominal) with every controller; quick: the last pass at the nominal
    # location, open loop and LPV (a spectral run at 600 rpm takes ~12 s)
    n_p = float(spec.shaft.n_passes)
    if quick:
        sub, sub_ctl = [(n_p, x0)], {"LPV": ctl["LPV"]}
    else:
        sub = [(p, x) for p in (0.0, round(n_p / 2), n_p) for x in (spec.location_range[0], x0, spec.location_range[1])]
        sub_ctl = ctl
    two = _verify.lobes_two_methods(spec, sub_ctl, sub, [spec.speed_rpm])
    summ["two_methods"] = two
    worst = max(((nm, r) for nm, v in two.items() for r in v), key=lambda t: t[1]["max_rel_diff"])
    summ["two_methods_max_rel_diff"] = float(worst[1]["max_rel_diff"])
    summ["two_methods_subset"] = {"speed_rpm": spec.speed_rpm, "points": [list(q) for q in sub],
                                  "controllers": ["open loop", *sub_ctl], "n_checks": len(sub) * (1 + len(sub_ctl)),
                                  "worst": {"controller": worst[0], "pass": worst[1]["pass"],
                                            "location_m": worst[1]["location_m"]},
                                  "max_rel_diff_by_controller": {nm: float(max(r["max_rel_diff"] for r in v))
                                                                 for nm, v in two.items()}}
    tick("lobes", t)
    # -- time simulations ------------------------------------------------------------------------
    if simulate:
        from rotorlab.machining.turning_control.simulate import simulate_point

        t = time.perf_counter()
        n_revs = 25 if quick else 200
        runs, sims = {}, {}
        for p in spec.simulation.passes:
            for nm in spec.simulation.controllers:
                c = None if nm == "open loop" else ctl[nm]
                r = simulate_point(spec, c, p, x0, n_revs=n_revs)
                key = f"{nm}, pass {p:g}"
                runs[key] = r
                sm = r.summary()
                sims[key] = {"verdict": _verdict(r), "amplitude_ratio": _amplitude_ratio(r),
                             "probe_mean_m": _probe_mean(r)}
                sims[key] |= {k: sm.get(k) for k in ("diverged", "diverged_time_s", "chatter", "chatter_frequency_hz",
                                                    "peak_force_n", "rms_force_n", "peak_current_a", "rms_current_a",
                                                    "peak_voltage_v", "saturation_fraction", "surface_error_std_m",
                                                    "growth_per_rev")}
        summ["simulation"] = {"n_revs": n_revs, "steps_per_rev": spec.simulation.steps_per_rev,
                              "sample_rate_hz": spec.simulation.sample_rate_hz, "runs": sims}
        # every run at its full length on the longest run's time axis (shorter runs -- those
        # the simulator stopped as diverged -- padded with NaN)
        longest = max(runs.values(), key=lambda r: r.data.sizes["time_s"])
        tt = longest.data["time_s"].values
        nt = tt.size

        def col(r, name):
            n = r.data.sizes["time_s"]
            v = np.asarray(r.data[name].values, float) if name in r.data else np.zeros(n)
            v = v.reshape(v.shape[0], -1)[:, 0] if v.ndim > 1 else v
            return np.pad(v[:nt], (0, nt - min(v.size, nt)), constant_values=np.nan)

        ds = xr.Dataset({"y_m": (("run", "time_s"), np.array([col(r, "y") for r in runs.values()])),
                         "f_act_n": (("run", "time_s"), np.array([col(r, "f_act_n") for r in runs.values()])),
                         "current_a": (("run", "time_s"), np.array([col(r, "current_a") for r in runs.values()])),
                         "voltage_v": (("run", "time_s"), np.array([col(r, "voltage_v") for r in runs.values()]))},
                        coords={"run": list(runs), "time_s": tt})
        res["time_responses"] = TimeResponses(ds)
        tick("simulation", t)
        # a pass with the tool moving along the shaft (scheduled plant, LPV controller, stock)
        from rotorlab.machining.turning_control.simulate import simulate_pass

        t = time.perf_counter()
        p_last = float(spec.shaft.n_passes)
        sp = spec if not quick else spec.replace(simulation=spec.simulation.replace(
            start_location=min(spec.nominal_location + 0.03, float(sum(spec.shaft.step_lengths)))))
        nrev = 300 if quick else None
        pas = simulate_pass(sp, ctl["LPV"], p_last, n_revs=nrev)
        res["pass_lpv"] = pas
        sm = pas.summary()
        summ["pass_simulation"] = {"controller": "LPV", "pass": p_last, "n_revs": int(sm.get("simulated_s", 0) / spec.delay_s),
                                   "wall_time_s": round(time.perf_counter() - t, 2),
                                   **{k: sm.get(k) for k in ("diverged", "chatter", "peak_force_n", "rms_force_n",
                                                             "peak_current_a", "peak_voltage_v", "saturation_fraction",
                                                             "surface_error_std_m", "surface_peak_to_valley_m",
                                                             "current_peak_over_limit", "voltage_peak_over_limit")}}
        if not quick:                                  # the fixed controllers over the same pass
            others = {}
            for nm in ("velocity", "nominal Hinf"):
                r2 = simulate_pass(sp, ctl[nm], p_last, n_revs=nrev)
                s2 = r2.summary()
                others[nm] = {"diverged": s2.get("diverged"), "diverged_time_s": s2.get("diverged_time_s"),
                              "diverged_at_location_m": None if not s2.get("diverged") else float(
                                  np.clip((sp.simulation.start_location or 0.4) - spec.feed / spec.delay_s
                                          * s2["diverged_time_s"], 0, None)),
                              "peak_current_a": s2.get("peak_current_a"), "peak_voltage_v": s2.get("peak_voltage_v")}
            summ["pass_simulation"]["fixed_controllers"] = others
        tick("pass simulation", t)
    summ["timings_s"]["total"] = round(time.perf_counter() - t0, 2)
    return TurningStudy(jsonable(summ), res, ctl, spec)
