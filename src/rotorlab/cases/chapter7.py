"""Chapter 7 of the thesis: active chatter control in turning of a flexible stepped shaft.

Runs :func:`rotorlab.machining.turning_control.study.run_turning_study` on the bundled
``turning_chapter7.toml`` and sets the measured figures beside the thesis's (sec. 7.5); the
thesis values come from ``thesis_figures.toml`` and fill only the "thesis" column.

Engineering choices where the thesis is silent (see the module docstrings of
:mod:`rotorlab.machining.turning_control`):

* shaft damping ratio 0.02, chuck clamped / tailstock pinned, steel E 210 GPa; Kn = 1544e6
  N/m^2 (chapter 8's value; chapter 7 prints 544e6) -- the open-loop critical depth scales
  with the damping ratio and inversely with the cutting stiffness;
* coil R 2 ohm, L = mu0 n^2 A / (2 gap) = 10.5 mH, current limit 3 A (= bias), voltage limit
  100 V, 2 kHz current loop, 5 kHz eddy-current probe with 0.2 um noise, 20 kHz controller;
* the delay is not replaced by the 2nd-order Pade of eq 7.28 in the designs: at 600 rpm its
  frequency-response error over the chatter band is ~2 (useless); the designs require
  ||T_hh|| < 1 instead, which is stability for every delay (small gain, exact for this SISO
  regenerative loop); lobes are computed on the delay system itself;
* the LPV polytope is in (omega, phi^2/omega) on the normalised coordinates (xi, xi'/omega),
  tool locations 0.1-0.45 m, passes 0-10;
* the H-infinity and LPV controllers act through a 3 Hz washout on the measurement (in the
  design plant and in the implemented controller), so they damp the chatter mode without
  holding the static feed-force deflection (the design noise enters after the washout for
  the nominal design, 10 % through it for the LPV one, so that the noise weight also limits
  the controllers' low-frequency gain).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from rotorlab.cases.base import CaseOutput, ValidationRow, thesis_value
from rotorlab.data import path as data_path
from rotorlab.report import Report

__all__ = ["run", "load_spec", "write_figures"]


def config_path() -> Path:
    """Bundled study configuration."""
    return data_path("turning_chapter7.toml")


def load_spec(path=None):
    """Read a :class:`~rotorlab.machining.turning_control.spec.TurningControlSpec` (``[turning]``)."""
    from rotorlab.machining.turning_control.spec import TurningControlSpec

    return TurningControlSpec.from_toml(config_path() if path is None else path, section="turning")


def _um(x):
    return f"{1e6 * x:.0f}"


def _depth(d):
    return ("stable up to depth_max " + _um(d["critical_depth_m"]) if d["stable_up_to_depth_max"]
            else _um(d["critical_depth_m"]))


def _rows(s: dict) -> list[ValidationRow]:
    rows = []
    th72 = thesis_value("chapter7.open_loop_critical_depth_um")
    th250 = thesis_value("chapter7.controlled_depth_um")
    c = s["case"]
    p0, p10 = c["pass 0"], c["pass 10"]
    last = [k for k in c if k.startswith("pass ")][-1]
    ol0, ol10 = 1e6 * p0["open loop"]["critical_depth_m"], 1e6 * c[last]["open loop"]["critical_depth_m"]
    # the thesis does not state the pass of its 72 um; the text right after it describes the
    # first pass (35/30/25/20/15 mm): a match at pass 10 only is not an agreement
    both = abs(ol0 / th72 - 1) <= 0.3 and abs(ol10 / th72 - 1) <= 0.3
    rows.append(ValidationRow("Sec. 7.5", "open-loop critical depth at 600 rpm, tool 0.2 m from the right end (um)",
                              f"{th72:g} (pass not stated)", f"{ol0:.0f} at the first pass (35/30/25/20/15 mm); "
                              f"{ol10:.0f} at the 10th pass (30/25/20/15/15 mm)", "30 % at the pass the thesis means",
                              "agrees" if both else "differs",
                              "Exact D-subdivision of eq 7.23 (one shaft mode; 3 modes change it < 1 %). The thesis "
                              "does not state the pass of its 72 um; the text right after it describes the first pass, "
                              f"where ours is {ol0 / th72:.1f}x the thesis's; ours is within 30 % only at the 10th pass "
                              f"({ol10 / th72:.2f}x). Assumed: shaft damping 0.02, Kn 1544e6, chuck clamped / "
                              "tailstock pinned. Pass 0 / pass 10 with "
                              + "; ".join(f"{k}: {_um(a)} / {_um(b)} um" for k, (a, b) in s.get("sensitivity", {}).items()
                                          if "Hinf" not in k)
                              + "."))
    crit = s["verification"]["open loop"]
    lo, hi = thesis_value("chapter7.critical_depth_range_um")
    rows.append(ValidationRow("Figure 7.5", "open-loop critical depth along the shaft, all passes (um)",
                              f"{lo:g}-{hi:g}", f"minimum {1e6 * crit['min_critical_depth_m']:.0f} at "
                              f"{crit['at_min']['location_m']:.2f} m, pass {crit['at_min']['pass']:g}"
                              + "; range along the shaft at pass 0 / pass 10: " + " / ".join(
                                  f"{_um(a)}-{_um(b)}" for a, b in (crit["depth_range_by_pass_m"][0],
                                                                    crit["depth_range_by_pass_m"][-1])),
                              "minimum within 30 %", "agrees" if abs(1e6 * crit["min_critical_depth_m"] / lo - 1) <= 0.3
                              else "differs", "minimum near the centre as in the thesis; near the chuck the tool "
                              "(k 2e7 N/m) limits at ~1.2 mm, which the thesis's 370 um maximum does not show "
                              "(its tool or support assumptions differ; not given)"))
    fu = c["first_pass_losing_design_depth"]
    for nm in ("velocity", "nominal Hinf", "LPV"):
        d0, d10 = p0[nm], p10[nm]
        ok = d0["stable_at_design_depth"] and d10["stable_at_design_depth"]
        rows.append(ValidationRow("Sec. 7.5 / Figure 7.10", f"{nm}: closed-loop critical depth at 600 rpm, "
                                  "0.3 m, pass 0 / pass 10 (um; 3 shaft modes in brackets)",
                                  f"{th250:g} um reached with the LPV controller" if nm == "LPV" else
                                  f"{nm}: not quantified", f"{_depth(d0)} ({_um(d0['critical_depth_3_modes_m'])}) / "
                                  f"{_depth(d10)} ({_um(d10['critical_depth_3_modes_m'])})",
                                  f"stable at {th250:g} um at both passes" if nm == "LPV" else "qualitative",
                                  ("agrees" if ok else "differs") if nm == "LPV" else "qualitative",
                                  "Exact closed-loop lobes of the delay system with probe, controller, current loop "
                                  "and negative stiffness in the loop; 3 shaft modes check spill-over."))
    ver = s["verification"]
    th_pass = thesis_value("chapter7.nominal_hinf_unstable_pass")
    rows.append(ValidationRow("Sec. 7.5 / Figure 7.10", "first pass at which 250 um is unstable at 0.3 m "
                              "(exact lobes at 600 rpm, pass scan)",
                              f"nominal H-inf by pass {th_pass:g}; LPV stable at all passes",
                              "; ".join(f"{k}: {'never' if v is None else f'pass {v:g}'}" for k, v in fu.items()),
                              "LPV never; nominal H-inf by pass 10",
                              "agrees" if fu["LPV"] is None and fu["nominal Hinf"] is not None else "differs",
                              "Nominal H-inf designed at pass 0 on the same plant and weights as the LPV (effort "
                              "weight 3e-6 m/N, an assumption); its design loop sees the pass-0 mode shape and "
                              "frequency, and the shaft becomes more flexible and more sensitive to the cut with "
                              "every pass. With a 30x cheaper force the fixed design is high-gain and stays stable "
                              "(pass 0 / 10: " + " / ".join(_um(v) for v in s.get("sensitivity", {}).get(
                                  "nominal Hinf, effort weight 1e-7 m/N (closed loop)", [])) + " um). The thesis's "
                              "weights are not given."))
    ph = c.get("pade_hinf", {})
    if "error" not in ph and ph:
        rows.append(ValidationRow("Eq 7.28 / Sec. 7.5", "nominal H-inf designed on the 2nd-order Pade model of the "
                                  "delay (the thesis's way), exact closed-loop critical depth pass 0 / 10 (um)",
                                  "stable in the design model", f"{_um(ph['pass 0'])} / {_um(ph['pass 10'])}",
                                  "qualitative", "qualitative", "the Pade model is wrong by ~2 over the chatter band; "
                                  "the verification on the delay system is what decides"))
    for nm in ("velocity", "nominal Hinf", "LPV"):
        v = ver[nm]
        box = (f"; in the LPV range {v['min_gain_in_lpv_range']:.2f} (at {v['at_min_gain_in_lpv_range']['location_m']:.2f} m, "
               f"pass {v['at_min_gain_in_lpv_range']['pass']:g}), 250 um stable there: {v['stable_at_design_in_lpv_range']}"
               if "min_gain_in_lpv_range" in v else "")
        rows.append(ValidationRow("Sec. 7.5 (productivity)", f"{nm}: min over tool location x pass of "
                                  "b_cl / b_ol at 600 rpm; max ||T_hh|| at 250 um",
                                  "72 -> 250 um (x3.5) at one point", f"depth stable along the whole shaft, closed/open "
                                  f"loop, min over passes {v['min_pass_gain']:.1f}x; min local gain where the open loop "
                                  f"fails 250 um {v['min_gain_where_needed'] or float('nan'):.2f}; min local gain "
                                  f"{v['min_gain']:.2f} "
                                  f"(at {v['at_min_gain']['location_m']:.2f} m, pass {v['at_min_gain']['pass']:g}){box}; "
                                  f"min closed-loop depth {_um(v['min_critical_depth_m'])} um; max T_hh "
                                  f"{v['max_T_hh']:.2f}", "qualitative", "qualitative",
                                  "the local gain is ~1 near the chuck and the tailstock, where the actuator has no "
                                  "authority and the tool or the stiff shaft limits the depth; see the map"))
    sim = s.get("simulation", {}).get("runs", {})
    act = s["actuator"]
    if sim:
        def one(k, r):
            if r["verdict"] == "diverged":
                return (f"{k}: diverged at {r['diverged_time_s']:.1f} s (current at {r['peak_current_a']:.2f} A, "
                        f"voltage at {r['peak_voltage_v']:.0f} V, saturated {100 * (r['saturation_fraction'] or 0):.0f} %)")
            return (f"{k}: {r['verdict']} (amplitude ratio {r['amplitude_ratio']:.2f}), peak {r['peak_force_n']:.1f} N, "
                    f"{r['peak_current_a']:.2f} A, {r['peak_voltage_v']:.0f} V, saturated "
                    f"{100 * (r['saturation_fraction'] or 0):.0f} %")

        txt = "; ".join(one(k, r) for k, r in sim.items())
        rows.append(ValidationRow("Figures 7.10, 7.11", "time simulation at 250 um, 600 rpm, 100 um/rev, 0.3 m: "
                                  "stability and actuator demand vs limits",
                                  "nominal H-inf diverges at the 10th pass, LPV stable; control voltages shown",
                                  txt + f". Limits: {act['current_limit_A']:g} A, {act['voltage_limit_V']:g} V, "
                                  f"{act['max_force_at_current_limit_N']:.1f} N", "qualitative", "qualitative",
                                  "Shared cutting simulator, coil with current amplifier, Tustin controller at "
                                  "20 kHz, 0.2 um probe noise. " + _static_text(s) + " "
                                  + (f"Whole pass {s['pass_simulation']['pass']:g} with the LPV controller "
                                     f"({s['pass_simulation']['n_revs']} rev, tool moving, scheduled plant and "
                                     f"controller): {'diverged' if s['pass_simulation']['diverged'] else 'stable'}, "
                                     f"peak {s['pass_simulation']['peak_force_n']:.1f} N, "
                                     f"{s['pass_simulation']['peak_current_a']:.2f} A, "
                                     f"{s['pass_simulation']['peak_voltage_v']:.0f} V"
                                     + "".join(f"; {k}: " + (f"diverged after {v['diverged_time_s']:.0f} s "
                                                             f"(tool near {v['diverged_at_location_m']:.3f} m)"
                                                             if v["diverged"] else "stable")
                                               for k, v in s["pass_simulation"].get("fixed_controllers", {}).items())
                                     + "." if "pass_simulation" in s else "")))
    rows.append(ValidationRow("Eq 7.1-7.3, Table 7.1", "actuator authority: force at the current limit, k_i, k_x",
                              "20 x 10 mm, 500 turns, gap 3 mm, bias 3 A (limits not given)",
                              f"{act['max_force_at_current_limit_N']:.1f} N at 3 A; k_i {act['current_gain_N_per_A']:.1f} "
                              f"N/A; k_x {act['negative_stiffness_N_per_m']:.0f} N/m; analytic inverse round trip "
                              f"{act['inverse_roundtrip_error_rel']:.1e}, linear inverse {100 * act['linear_inverse_error_rel']:.0f} %",
                              "qualitative", "qualitative", "mu0 1.256e-6 as printed; the thesis's ANN inverse is "
                              "replaced by the exact quadratic inverse"))
    dm = s["delay_model"]
    rows.append(ValidationRow("Eq 7.28", "Pade approximation of the 0.1 s delay over the chatter band "
                              f"{dm['band_hz'][0]:.0f}-{dm['band_hz'][1]:.0f} Hz: max |e^-iwT - R_n|",
                              f"order {thesis_value('chapter7.pade_order'):g}",
                              f"order 2: {dm['thesis_order_error']:.2f}; order needed for {dm['tolerance']:g}: "
                              f"{dm['order_needed']}; used: unit-norm delay uncertainty (error bound 1)",
                              "qualitative", "differs", "the all-pass e^-iwT turns ~200 rad across the band; no "
                              "low-order rational model follows it"))
    tm = s["two_methods_max_rel_diff"]
    sub = s.get("two_methods_subset", {})
    where = (f" over {sub['n_checks']} checks ({', '.join(sub['controllers'])} at "
             + ", ".join(f"pass {p:g} / {x:.2f} m" for p, x in sub["points"])
             + f", {sub['speed_rpm']:g} rpm); worst {sub['worst']['controller']} at pass {sub['worst']['pass']:g}, "
             f"{sub['worst']['location_m']:.2f} m" if sub else "")
    rows.append(ValidationRow("Sec. 7.3.5", "closed-loop critical depth: exact D-subdivision vs spectral collocation",
                              "pseudo-spectral lobes", f"max relative difference {tm:.1e}{where}", "1 %",
                              "agrees" if tm <= 0.01 else "differs", "two engine methods on the delay system"))
    return rows


def _static_text(s: dict) -> str:
    """The controllers' DC behaviour: static actuator force K(0) x_static and probe means."""
    st = s["case"].get("static")
    if not st:
        return ""
    last = list(st)[-1]
    row = st[last]
    txt = (f"DC behaviour at {last}: static feed-force deflection {1e6 * row['static_deflection_m']:.1f} um; "
           "static actuator force K(0) x_static " + ", ".join(
               f"{k} {abs(v['static_force_n']):.2g} N" for k, v in row.items() if isinstance(v, dict))
           + " (the H-inf and LPV controllers act through a "
           f"{s['designs']['LPV'].get('washout_hz', 0):g} Hz washout, so they damp the chatter mode without "
           "holding the static deflection)")
    means = {k: v["probe_mean_m"] for k, v in s.get("simulation", {}).get("runs", {}).items()
             if v.get("probe_mean_m") is not None and v.get("verdict") != "diverged"}
    if means:
        txt += "; simulated probe mean " + ", ".join(f"{k} {1e6 * m:.1f} um" for k, m in means.items())
    return txt + "."


def write_figures(study, report: Report, outdir: Path | None = None) -> None:
    """Add the study's figures to ``report`` (PNGs also saved into ``outdir`` when given)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    caps = {"verification": "Open-loop critical depth and productivity gain b_cl/b_ol at 600 rpm over tool "
                            "location x pass (exact lobes of the delay system, frozen grid).",
            "lobes": "Closed-loop lobes (exact) at the first and the last pass, tool at 0.3 m.",
            "time_responses": "Time simulation at 250 um (probe signal and actuator force); every run at its "
                              "full length (a run the simulator stopped as diverged ends early).",
            "certificate": "LPV certificate: eigenvalues of X and Y in the LMIs' scaled coordinates "
                           "(saved in chapter7_certificate.nc with the vertex controllers).",
            "pass_lpv": "Whole last pass with the LPV controller: tool moving along the shaft toward the "
                        "chuck, scheduled plant and controller (shaft deflection, actuator force, current, "
                        "voltage against time)."}
    for name, r in study.results.items():
        ax = r.plot()
        fig = np.atleast_1d(ax).ravel()[0].figure
        fig.tight_layout()
        report.figure(fig, caps.get(name, name), save_to=None if outdir is None else Path(outdir) / f"chapter7_{name}.png", interactive=True)
        plt.close(fig)
    _bode(study, report, outdir)


def _bode(study, report, outdir):
    import matplotlib.pyplot as plt

    import control
    from rotorlab.control import lti
    from rotorlab.machining.turning_control.plant import design_plant, frozen_point

    f = np.geomspace(0.5, 5000, 800)             # down to 0.5 Hz: the 3 Hz washout (no DC gain)
    fig, ax = plt.subplots(1, 2, figsize=(10, 3.6))
    s = study.spec
    if s is None:
        plt.close(fig)
        return
    colors = {nm: f"C{i}" for i, nm in enumerate(study.controllers)}
    # pass 0 solid and thick, last pass dashed on top: the fixed controllers' curves coincide
    for p, ls, lw in ((0.0, "-", 1.8), (float(s.shaft.n_passes), "--", 0.9)):
        G = design_plant(s, frozen_point(s, p, s.nominal_location))
        g = control.ss(G.A, G.B[:, 2:], G.C[2:], G.D[2:, 2:])
        ax[0].loglog(f, np.abs(lti.freq_response(g, 2 * np.pi * f)).ravel(), color="k", ls=ls, lw=lw,
                     label=f"plant u->y, pass {p:g}")
        for nm, c in study.controllers.items():
            K = c.at(p, s.nominal_location)
            fixed = "" if c.scheduled else " (fixed)"
            ax[1].loglog(f, np.abs(lti.freq_response(K, 2 * np.pi * f)).ravel(), color=colors[nm], ls=ls, lw=lw,
                         label=f"{nm}{fixed}, pass {p:g}")
    ax[0].set_ylabel("|y/u| (um/N)")
    ax[1].set_ylabel("|K| (N/um)")
    for a in ax:
        a.set_xlabel("frequency (Hz)")
        a.legend(fontsize=6)
    fig.tight_layout()
    report.figure(fig, "Bode magnitudes (Figure 7.9): plant u->y and the implemented controllers (with the "
                  "washout) at the first pass (solid) and the last pass (dashed), tool at the nominal location; the "
                  "fixed controllers' two curves coincide.",
                  save_to=None if outdir is None else Path(outdir) / "chapter7_bode.png", interactive=True)
    plt.close(fig)


def _sensitivity(spec) -> dict:
    """Open-loop critical depth at 600 rpm, 0.3 m, pass 0 / 10 under the assumptions' variants."""
    from rotorlab.machining.turning_control.verify import critical_depths, engine_model

    out = {}
    for name, sh in (("Kn 544e6", spec.shaft.replace(coefficients=spec.shaft.coefficients.replace(kn=544e6))),
                     ("shaft damping 0.01", spec.shaft.replace(shaft_damping_ratio=0.01)),
                     ("both ends pinned", spec.shaft.replace(left_end="pinned"))):
        sp = spec.replace(shaft=sh)
        out[name] = [float(critical_depths(engine_model(sp, p, spec.nominal_location, None), [spec.speed_rpm],
                                           spec.depth_max)["depth_m"][0]) for p in (0.0, float(sh.n_passes))]
    # designs with a much cheaper control force (1e-7 m/N): high-gain, robust even when fixed
    from rotorlab.machining.turning_control.design import nominal_hinf

    cheap = spec.replace(design=spec.design.replace(effort_weight=1e-7))
    h = nominal_hinf(cheap)
    out["nominal Hinf, effort weight 1e-7 m/N (closed loop)"] = [
        float(critical_depths(engine_model(cheap, p, spec.nominal_location, h.at_si(p, spec.nominal_location)),
                              [spec.speed_rpm], spec.depth_max)["depth_m"][0]) for p in (0.0, float(spec.shaft.n_passes))]
    return out


def run(outdir: str | Path, *, quick: bool = False) -> CaseOutput:
    """Run the chapter-7 case study, writing data files into ``outdir``.

    Parameters
    ----------
    outdir : path
        Directory for data files (created).
    quick : bool
        Coarser grids and shorter simulations.
    """
    from rotorlab.core.threads import single_threaded
    from rotorlab.machining.turning_control.study import run_turning_study

    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    spec = load_spec()
    with single_threaded():
        study = run_turning_study(spec, quick=quick)
    study.summary["sensitivity"] = _sensitivity(spec)
    report = Report("Chapter 7 — active chatter control in turning of a flexible stepped shaft")
    report.section("Choices", __doc__.split("Engineering choices")[1])
    write_figures(study, report, outdir)
    rows = _rows(study.summary)
    report.section("Validation table")
    report.table([r.__dict__ for r in rows])
    for name, r in study.results.items():
        r.save(outdir / f"chapter7_{name}.nc")
    return CaseOutput("chapter7", rows, report, study.summary)
