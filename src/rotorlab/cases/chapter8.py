"""Chapter 8 of the thesis: active chatter control of boring bars (SB and RB).

Runs :func:`rotorlab.machining.boring_control.study.run_boring_study` on the bundled
``boring_chapter8.toml`` and sets the measured figures beside the thesis's (thesis values from
``thesis_figures.toml``, for the "thesis" column only).

Engineering choices where the thesis is silent (see also :mod:`rotorlab.machining.boring_control`):

* cutting-edge distance from the bar axis mu = 35 mm (bar radius); Kn = 1544e6 N/m^2;
* SB cutting speed 600 rpm (the RB speed); band-pass 5 Hz - 2 kHz first order each side; the
  controller sampled at 10 kHz; the tip deflection is measured (eq 8.30);
* the tool enters the cut at full depth at t = 0 with the bar at rest (engagement transient);
* the "settling bound" of the optimisation: after 0.25 s the control-force envelope stays
  below 10 % of its peak; the stability constraint: critical depth >= 1.05 x depth (exact);
* PD^lambda: lam searched in [0.3, 1], which contains the PD (lam = 1); the PD is a start point
  and the best feasible point is kept, so PD^lambda never needs more force than PD. With this
  model the optimum is lam -> 1 (the PD): PD^lambda does not beat PD (damping per force
  ``sin(lam pi/2)``). Optimiser evaluations are counted per design and non-convergence is flagged;
* RB closed loop: PD with kp = 0; the least stabilising kd by bisection on the monodromy
  multipliers, then the kd (1.2-8 x) with the smallest simulated peak force, verified again
  (its spectral radius is reported; refused if >= 1);
* actuator "current" mode: nonlinear force law of Table 8.1 with the gap change at the
  actuator, control current saturated at the bias current (3 A).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from rotorlab.cases.base import CaseOutput, ValidationRow, thesis_value
from rotorlab.data import path as data_path
from rotorlab.report import Report

__all__ = ["config_path", "load_spec", "write_figures", "run"]


def config_path() -> Path:
    """Bundled study configuration."""
    return data_path("boring_chapter8.toml")


def load_spec(path=None):
    """Read a :class:`~rotorlab.machining.boring_control.spec.BoringControlSpec` (``[boring]``)."""
    from rotorlab.machining.boring_control.spec import BoringControlSpec

    return BoringControlSpec.from_toml(config_path() if path is None else path, section="boring")


def _t(key):
    return thesis_value(f"chapter8.{key}")


def _row(fig, qty, thesis, ours, tol, status, why=""):
    return ValidationRow(fig, qty, thesis, ours, tol, status, why)


def _rel_status(ours, thesis, tol):
    return "agrees" if np.isfinite(ours) and abs(ours / thesis - 1) <= tol else "differs"


def _opt(rec: dict) -> str:
    """Name of the optimiser of a design record."""
    return str(rec.get("optimiser", "optimiser"))


def _ordering(pk: dict) -> str:
    """``"a 300 > b 127 = c 127"``: descending peak forces (N), "=" within 0.5 %."""
    keys = sorted(pk, key=pk.get, reverse=True)
    out = f"{keys[0]} {pk[keys[0]]:.0f}"
    for a, b in zip(keys, keys[1:], strict=False):
        out += (" = " if abs(pk[a] - pk[b]) <= 0.005 * pk[a] else " > ") + f"{b} {pk[b]:.0f}"
    return out


def rows_from_summary(s: dict) -> list[ValidationRow]:
    """Validation rows of a study summary."""
    rows = []
    ol = s["open_loop"]
    sb_min = 1e3 * ol["sb_lobes_min_m"]
    t = _t("sb_open_loop_critical_depth_mm")
    rows.append(_row("Figure 8.11 (a)", "SB open-loop critical depth, no bore error (mm)", f"{t:g}",
                     f"{sb_min:.3f} (lobes 400-1200 rpm); exact envelope {1e3 * ol['sb_envelope_m']:.3f}; "
                     f"{1e3 * ol['sb_at_speed_m']:.3f} at {s['speed_rpm']:g} rpm", "15 %",
                     _rel_status(sb_min, t, 0.15), "mu = 35 mm assumed; Kn = 1544e6 (chapter 8); with "
                     f"Kn = 544e6 (chapter 7's reading) the envelope is {1e3 * ol.get('sb_envelope_kn544_m', float('nan')):.3f} mm"))
    be = ol["bore_error"]
    nom = np.asarray(be["no bore error"]["critical_depth_m"])
    ov = np.asarray(be["ovality 100/99.9 mm"]["critical_depth_m"])
    ec = np.asarray(be["eccentricity 0.05 mm"]["critical_depth_m"])
    sp = be["no bore error"]["speeds_rpm"]
    diff = ov - nom
    rows.append(_row("Figure 8.11 (b, d)", "SB with ovality 100/99.9 mm (minimum width w, b = w + delta, "
                     "exact additive bore error): critical w minus the nominal (mm)",
                     "lobes change; bigger stable regions as speed increases",
                     ", ".join(f"{n:.0f} rpm: {1e3 * d:+.3f}" for n, d in zip(sp, diff, strict=True)),
                     "qualitative", "qualitative",
                     "the bore error (0 to 0.1 mm) adds to the width: the critical minimum width drops by "
                     "about the mean bore error at every speed (the periodic width acts almost like its mean, "
                     "the bar mode is 14-21 cycles per revolution away from any parametric resonance), so we "
                     "see no speed trend of the *shift*; the lobes' own rise with speed remains."))
    rows.append(_row("Section 8.5.4 (a)", "SB eccentricity 0.05 mm vs ovality: max relative difference of "
                     "the critical depth", "the same as ovality (very minute differences)",
                     f"{float(np.nanmax(np.abs(ec - ov) / ov)):.2%}", "< 5 %",
                     "agrees" if float(np.nanmax(np.abs(ec - ov) / ov)) < 0.05 else "differs",
                     "both vary b between w and w + 0.1 mm; once vs twice per revolution"))
    r = s["responses"]
    d = s["designs"]
    okall = all(r[k]["stability"]["stable"] for k in ("loop_shaping", "pd", "fopd"))
    rows.append(_row("Section 8.5.4 (b)", "SB closed loop at 0.6 mm: all three designs stable on the exact "
                     "delay system (depth margin = critical / 0.6 mm)",
                     f"0.2 -> {_t('sb_closed_loop_depth_mm'):g} mm with control",
                     "; ".join(f"{k}: {r[k]['stability']['depth_margin']:.2f}" for k in ("loop_shaping", "pd", "fopd")),
                     "stable", "agrees" if okall else "differs",
                     "argument principle on the exact characteristic function ((i w)^lam exact)"))
    for key, name, tk in (("loop_shaping", "loop shaping (LSDP)", "peak_force_loop_shaping_n"),
                          ("pd", "PD", "peak_force_pd_n"), ("fopd", "PD^lambda", "peak_force_fopd_n")):
        c = d[key]["controller"]
        gains = (f"order {c.get('order')}, W1 gain {c.get('weight_gain')}" if key == "loop_shaping" else
                 f"kp {c['kp_N_per_m']:.3g} N/m, kd {c['kd']:.3g}, lam {c['lam']:.3g}")
        if key != "loop_shaping":
            n_ev = d[key].get("optimiser_evaluations")
            gains += (f"; {_opt(d[key])} converged in {n_ev} evaluations" if d[key].get("converged")
                      else f"; NOT CONVERGED: {_opt(d[key])} stopped after {n_ev} evaluations "
                      f"({d[key].get('optimiser_message', '')})")
        why = ("engagement transient at full depth; gains optimised for minimum peak force "
               "subject to depth margin 1.05 and the settling bound (not given in the thesis)")
        if key == "fopd":
            pd_pk = r["pd"]["peak_force_n"]
            if c["lam"] >= 0.999:
                gains += (f"; the optimum is the PD itself (lambda -> 1, {r[key]['peak_force_n']:.0f} vs PD "
                          f"{pd_pk:.0f} N): with this model PD^lambda does not beat PD")
            else:
                gains += f"; {100 * (r[key]['peak_force_n'] / pd_pk - 1):+.0f} % vs the PD"
            why += ("; the search over lam in [0.3, 1] starts from the map guess and from the PD (lam = 1) and "
                    "keeps the best feasible point. At the chatter frequency w a PD^lambda adds damping "
                    "kd w^lam sin(lam pi/2) for a force kd w^lam |x|: 1/sin(lam pi/2) times the PD's force per "
                    "damping, so lam < 1 costs force here")
        rows.append(_row("Section 8.5.4 (b)", f"SB 0.6 mm, 20 um/rev: peak control force, {name} (N)",
                         f"~{_t(tk):g}", f"{r[key]['peak_force_n']:.0f} ({gains})", "30 %",
                         _rel_status(r[key]["peak_force_n"], _t(tk), 0.3), why))
    be_cl = s.get("bore_error_closed_loop")
    if be_cl:
        rad = be_cl["spectral_radius"]
        ok = all(v < 1 for b in rad.values() for v in b.values())
        rows.append(_row("Section 8.5.3 (b)", "the three designs with ovality / eccentricity at 0.6 mm (time-periodic "
                         "delay system): spectral radius of the monodromy",
                         "designs account for the time-periodic coefficients",
                         "; ".join(f"{b}: " + ", ".join(f"{k} {v:.3f}" for k, v in d_.items()) for b, d_ in rad.items()),
                         "< 1", "agrees" if ok else "differs", "spectral collocation; Oustaloup (0.1 Hz-100 kHz, "
                         "N = 6) for PD^lambda"))
        pe = be_cl["pd_eccentricity"]
        rows.append(_row("Figure 8.12", "PD with eccentricity 0.05 mm: steady response after the transient",
                         "sinusoidal responses in x and y after the transients",
                         f"force std {pe['late_std_n']:.1f} N (no bore error: {be_cl['pd_no_bore_error']['late_std_n']:.1f}"
                         f" N); tip x peak-to-peak {1e6 * pe['tip_x_late_peak_to_peak_m']:.2f} um at "
                         f"{pe['dominant_frequency_hz']:.1f} Hz (revolution {pe['revolution_frequency_hz']:.1f} Hz)",
                         "once per revolution", "agrees" if abs(pe["dominant_frequency_hz"]
                                                               - pe["revolution_frequency_hz"]) < 1.0 else "differs",
                         "the band-pass filter passes the 10 Hz bore-error force to the controller"))
    so = s.get("designs_stability_only")
    if so:
        rows.append(_row("Section 8.5.4 (b)", "sensitivity: peak control forces with the stability constraint "
                         "only (no settling bound), LSDP / PD / PD^lambda (N)",
                         f"{_t('peak_force_loop_shaping_n'):g} / {_t('peak_force_pd_n'):g} / {_t('peak_force_fopd_n'):g}",
                         f"{so['loop_shaping']['peak_force_n']:.0f} / {so['pd']['peak_force_n']:.0f} / "
                         f"{so['fopd']['peak_force_n']:.0f} (PD kd {so['pd']['controller']['kd']:.3g}, PD^lambda lam "
                         f"{so['fopd']['controller']['lam']:.2f})", "30 % each", "qualitative",
                         "the thesis gives no settling requirement; without one the optimum sits on the "
                         "stability margin and decays slowly (force after 0.25 s: "
                         f"{100 * so['pd']['settle_ratio']:.0f} % of the peak for PD)"))
    if "peak_current_a" in r["pd"]:
        rows.append(_row("Table 8.1", "actuator (40 x 40 mm, 500 turns, gap 1 mm, bias 3 A) at 60 mm: peak control "
                         "current of the designs (A) and time in saturation",
                         "a limited actuator size suffices for the SB (sec. 8.1)",
                         "; ".join(f"{k}: {r[k]['peak_current_a']:.2f} A, {100 * r[k]['saturation_fraction']:.1f} %"
                                   for k in ("loop_shaping", "pd", "fopd", "fopd_low_lambda")),
                         "below the 3 A bias (linear range)", "agrees" if all(
                             r[k]["saturation_fraction"] == 0 for k in ("loop_shaping", "pd", "fopd")) else "differs",
                         "current mode: the nonlinear force law with the air-gap change at the actuator; the "
                         "control current saturates at the bias current"))
    pk = {k: r[k]["peak_force_n"] for k in ("loop_shaping", "pd", "fopd")}
    order_ok = pk["fopd"] < 0.995 * pk["pd"] and pk["pd"] < 0.995 * pk["loop_shaping"]   # "=" is not ">"
    rows.append(_row("Section 8.5.4 (b)", "ordering of the peak forces", "LSDP > PD > PD^lambda",
                     _ordering(pk), "ordering",
                     "agrees" if order_ok else "differs",
                     "at the chatter frequency w a PD^lambda adds damping kd w^lam sin(lam pi/2) for a force "
                     "kd w^lam |x|: for the same critical depth it needs 1/sin(lam pi/2) times the PD's force "
                     "amplitude, so with lam < 1 it cannot need less peak force in this model."))
    lo = r["fopd_low_lambda"]
    hi = r["fopd"]
    rows.append(_row("Figure 8.9", f"PD^lambda with lambda = {_t('fluctuation_lambda'):g}: force fluctuation "
                     "after the transient (std of the force in the second half, N)",
                     "persistent fluctuation (undesirable)",
                     f"{lo['late_std_n']:.1f} (lam 0.2) vs {hi['late_std_n']:.1f} (optimised lam "
                     f"{d['fopd']['controller']['lam']:.2f})", "ratio > 3", "agrees"
                     if lo["late_std_n"] > 3 * hi["late_std_n"] else "differs",
                     "lam = 0.2 needs a large kd and adds little damping: slow, lightly damped decay"))
    rb_th = 1e3 * ol["rb_thesis_form_m"]
    rb_c = 1e3 * ol["rb_consistent_form_m"]
    t = _t("rb_open_loop_critical_depth_mm")
    rows.append(_row("Figure 8.14", "RB open-loop critical depth at 600 rpm (mm)", f"{t:g}",
                     f"thesis chip form {rb_th:.3f}; consistent form {rb_c:.3f} (exact, rotating frame)", "15 %",
                     _rel_status(rb_th, t, 0.15), "the thesis's number needs its chip form (eq 8.17-8.18: the chip "
                     "along the fixed x axis while the forces rotate); with the chip along the rotating "
                     "cutting direction the RB is no deeper than the SB"))
    rl = ol.get("rb_lobes")
    if rl:
        th_l = np.asarray(rl["RB thesis chip form"]["critical_depth_m"])
        co_l = np.asarray(rl["RB consistent chip form"]["critical_depth_m"])
        rows.append(_row("Figure 8.14", "RB open-loop lobes 400-1200 rpm, RB / SB critical depth (range over speed)",
                         "stability margins for RB much higher than for SB",
                         f"thesis form {np.nanmin(th_l / nom):.1f}-{np.nanmax(th_l / nom):.1f} x; consistent form "
                         f"{np.nanmin(co_l / nom):.2f}-{np.nanmax(co_l / nom):.2f} x", "qualitative",
                         "qualitative", "the thesis form alone makes the RB much deeper"))
    inc = 100 * (ol["rb_thesis_form_m"] / ol["sb_at_rb_speed_m"] - 1)
    inc_c = 100 * (ol["rb_consistent_form_m"] / ol["sb_at_rb_speed_m"] - 1)
    rows.append(_row("Section 8.6.2 (a)", "RB vs SB critical depth at 600 rpm (increase, %)",
                     f"{_t('rb_increase_percent'):g}", f"thesis form {inc:.0f}; consistent form {inc_c:.0f}",
                     "25 % of the value", _rel_status(inc, _t("rb_increase_percent"), 0.25), ""))
    rb = s["rb_closed_loop"]
    th = rb["thesis"]
    if th.get("peak_force_n") is not None:
        ours = (f"least stabilising kd {th['least_kd']['kd']:.3g} N s/m; with kd {th['controller']['kd']:.3g} "
                f"(verified: spectral radius {th.get('spectral_radius', float('nan')):.3f}): peak "
                f"{th['peak_force_n']:.0f} N, remaining force after {th['late_from_s']:.2f} s up to {th['late_peak_n']:.0f} N "
                f"(RMS {th['late_rms_n']:.0f} N)")
    else:
        ours = "not stabilised"
    rows.append(_row("Figure 8.15", f"RB at {_t('rb_depth_mm'):g} mm, 5 um/rev, PD (thesis chip form): peak and "
                     "remaining harmonic control force (N)",
                     f"peak ~{_t('rb_peak_force_pd_n'):g}; harmonic {_t('rb_harmonic_force_n')[0]:g}-"
                     f"{_t('rb_harmonic_force_n')[1]:g}", ours, "30 % on the peak",
                     _rel_status(th.get("peak_force_n", np.nan) or np.nan, _t("rb_peak_force_pd_n"), 0.3),
                     "the periodic closed loop shows transient growth over several revolutions before it "
                     "decays; the rotating static force leaves a once-per-revolution force"))
    if th.get("feed_x4"):
        f4 = th["feed_x4"]
        fo = th.get("fopd", {})
        fo_txt = (f"; PD^lambda (lam {fo['controller']['lam']:.2f}, same damping at the bar mode): peak "
                  f"{fo['peak_force_n']:.0f} N, remaining up to {fo['late_peak_n']:.0f} N") if fo.get("peak_force_n") \
            else ""
        rows.append(_row("Figures 8.16, 8.17", "RB (thesis form) remaining harmonic force: 5 -> 20 um/rev with the same "
                         "PD; PD^lambda instead of PD (N)",
                         "PD^lambda: no change in force magnitude, ~60 N harmonic remains; 20 um/rev: ~100 N",
                         f"RMS after {th['late_from_s']:.2f} s: {th['late_rms_n']:.0f} N at 5 um/rev, "
                         f"{f4['late_rms_n']:.0f} N at 20 um/rev{fo_txt}", "qualitative", "qualitative",
                         "linear model: the once-per-revolution force scales with the feed; the transient's "
                         "remainder adds to it within 2 s"))
    co = rb["rotating"]
    if co.get("peak_force_n") is not None:
        cons = (f"stabilised with kd {co['controller']['kd']:.3g} (spectral radius "
                f"{co.get('spectral_radius', float('nan')):.3f}): peak {co['peak_force_n']:.0f} N")
    else:
        cons = (f"not stabilised by PD up to kd = {co['least_kd']['kd_max']:.3g} N s/m (spectral radius "
                f"{co['least_kd']['spectral_radius_at_kd_max']:.2f}) -- {1e3 * s['rb_depth_m']:.2f} mm is "
                f"{s['rb_depth_m'] / ol['rb_consistent_form_m']:.1f} x its open-loop depth")
    sb_pk = r["pd"]["peak_force_n"]
    sb0, dep = 1e3 * ol["sb_at_speed_m"], 1e3 * s["depth_m"]
    rbd = 1e3 * s["rb_depth_m"]
    rows.append(_row("Sections 8.6.2, 8.7", "feasibility: active control suits SB, not RB",
                     "ACC suits SB, not RB (high harmonic forces for a minor gain in depth)",
                     f"SB: {sb0:.2f} -> {dep:.2f} mm (x{dep / sb0:.1f}) with a {sb_pk:.0f} N PD; RB thesis form: "
                     f"{rb_th:.2f} -> {rbd:.2f} mm (+{100 * (rbd / rb_th - 1):.0f} %) needs a "
                     f"{th.get('peak_force_n', float('nan')):.0f} N peak; RB consistent form: {cons}",
                     "qualitative", "agrees",
                     "the conclusion holds under both chip forms; its premise (RB much deeper open loop) "
                     "needs the thesis form"))
    return rows


def model_rows(quick: bool) -> list[ValidationRow]:
    """Bar modes (sec. 8.4), measured-mode input set (Table 8.2), Figure 8.10 (PS vs SD)."""
    from rotorlab.machining import build_model
    from rotorlab.machining.boring import bar_modes
    from rotorlab.machining.lobes import absolute_critical_depth, frequency_domain_lobes
    from rotorlab.machining.spec import BoringSpec
    from rotorlab.stability.lobes import lobes

    rows = []
    m = bar_modes(BoringSpec(n_elements=40), 4)
    for i, (f, ft) in enumerate(zip(m["frequencies_hz"], _t("bar_frequencies_hz"), strict=True)):
        rows.append(_row("Section 8.4", f"boring bar natural frequency {i + 1} (Hz)", f"{ft:g}", f"{f:.2f}", "1 %",
                         _rel_status(f, ft, 0.01), "Euler-Bernoulli cantilever FE (40 elements); the thesis's "
                         "FE mesh is coarser, which shows in mode 4."))
    for key, val, label in zip(("psi1", "psi2", "psi3"), _t("bar_mode_shapes"),
                               ("tip deflection", "tip slope", "deflection 60 mm from the clamp"), strict=True):
        rows.append(_row("Section 8.4", f"mass-normalised mode 1 shape, {label} (kg^-1/2)", f"{val:g}",
                         f"{m[key]:.5g}", "1 %", _rel_status(m[key], val, 0.01), "same beam model"))
    meas = BoringSpec(frequency_hz=147.1, mode_shapes=(0.502, 1.20, 9.3e-3))
    b_fe = absolute_critical_depth(build_model(BoringSpec()))["depth_m"]
    b_me = absolute_critical_depth(build_model(meas))["depth_m"]
    rows.append(_row("Table 8.2", "SB open-loop envelope with the measured modes vs the FE modes (mm)",
                     "measured: 147.1 Hz, psi1 0.502, psi2 1.20, psi3 9.3e-3 (input set)",
                     f"{1e3 * b_me:.3f} (measured) vs {1e3 * b_fe:.3f} (FE)", "input set", "qualitative",
                     "the larger measured psi1 makes the bar more compliant at the tip"))
    sb = BoringSpec()
    low = np.linspace(400, 500, 2 if quick else 5)
    ex = frequency_domain_lobes(build_model(sb), low, 0.005)["min_depth_m"]
    ps = lobes(build_model(sb), low, 0.005, method="spectral", n_scan=16).data["min_depth_m"].values
    sd = lobes(build_model(sb), low, 0.005, method="sd1", order=40, n_scan=16).data["min_depth_m"].values
    e_ps, e_sd = float(np.nanmax(np.abs(ps - ex) / ex)), float(np.nanmax(np.abs(sd - ex) / ex))
    rows.append(_row("Figure 8.10", "SB lobes 400-500 rpm: max relative error vs exact",
                     "pseudo-spectral more accurate than semi-discretization at low speed",
                     f"spectral {e_ps:.1e}, semi-discretization (1st order, m = 40) {e_sd:.1e}", "qualitative",
                     "agrees" if e_ps < e_sd else "differs",
                     "the exact reference is the frequency-domain (Tlusty-Tobias) boundary"))
    return rows


def write_figures(study, rep: Report, out: Path | None = None) -> None:
    """Lobes, SB force/displacement responses and RB responses into ``rep``."""
    import matplotlib.pyplot as plt

    for key, cap in (("lobes", "Open-loop critical (minimum) depth: SB with the exact additive bore error "
                      "(Figure 8.11) and RB under the thesis and the consistent chip forms (Figure 8.14)."),
                     ("sb_responses", "SB at 0.6 mm, 20 um/rev: actuator force and tip deflection of the three "
                      "designs and of PD^lambda with lambda = 0.2 (Figures 8.9, 8.13)."),
                     ("rb_responses", "RB at 1.6 mm, 5 um/rev, PD: actuator force and tip deflection "
                      "(Figure 8.15).")):
        if key not in study.results:
            continue
        ax = study.results[key].plot()
        fig = (ax[0] if isinstance(ax, (list, tuple, np.ndarray)) else ax).figure
        rep.figure(fig, cap, save_to=None if out is None else out / f"{key}.png", interactive=True)
        plt.close(fig)


def run(outdir: str | Path, *, quick: bool = False) -> CaseOutput:
    """Run the chapter-8 study on the bundled config; rows and a report section.

    Parameters
    ----------
    outdir : str or Path
        Directory for the figures (created).
    quick : bool
        Coarser settings (about 45 s on one core).

    Returns
    -------
    CaseOutput
    """
    from rotorlab.core.threads import single_threaded
    from rotorlab.machining.boring_control.study import run_boring_study

    out = Path(outdir)
    out.mkdir(parents=True, exist_ok=True)
    with single_threaded():
        study = run_boring_study(load_spec(), quick=quick)
    s = study.summary
    rows = model_rows(quick) + rows_from_summary(s)
    rep = Report("Chapter 8: active chatter control of boring bars (SB and RB)")
    rep.section("chapter 8", "Exact additive bore error; RB under the thesis and the consistent chip forms; "
                "loop shaping, PD and PD^lambda designed by optimisation and verified on the exact delay "
                "system; time responses through the shared cutting simulator.")
    rep.table([{"controller": k, "peak force (N)": f"{v['peak_force_n']:.1f}",
                "peak current (A)": f"{v.get('peak_current_a', float('nan')):.2f}",
                "force std, 2nd half (N)": f"{v['late_std_n']:.2f}",
                "depth margin": f"{v['stability']['depth_margin']:.2f}"} for k, v in s["responses"].items()])
    write_figures(study, rep, out)
    rep.section("Validation")
    rep.table([{k: getattr(r, k) for k in ("figure", "quantity", "thesis", "ours", "status")} for r in rows])
    return CaseOutput("chapter8", rows, rep, {"timings_s": s["timings_s"], "n_rows": len(rows),
                                             "wall_time_s": s["wall_time_s"]})
