"""Chapter 6 of the thesis: precision control of a ball screw drive (P-PI, LSDP, IGSLS, hybrid).

Runs :func:`rotorlab.machining.ballscrew.study.run_ballscrew_study` on the bundled
``ballscrew_chapter6.toml`` and sets the measured figures beside the thesis's (sec. 6.5).
The thesis values below fill only the "thesis" column of the validation table.

Engineering choices where the thesis is silent or inconsistent (see also the module
docstrings of :mod:`rotorlab.machining.ballscrew.model` and ``.control``):

* eq 6.4-6.5 print ``c/(E I)``; the axial compliance of a screw segment is ``c/(E A)``;
* ``J11, J12, J22, m`` of eq 6.8 come from a Rayleigh-Ritz reduction with static shapes;
* the far-end bearing has clearance (Figure 6.3, the LPV case); C1 = 0.001 N m s/rad,
  C2 = 0.01 N s/m as stated (no damping across the transmission);
* the P-PI ``K_p1 = 12e6`` is the position-loop stiffness (N/m) in virtual-force units; the
  cascade outer gain is ``K_p1/K_p2`` = 353 1/s;
* the trajectories' durations (2 s for the abrupt 150 mm move, 4 s for the full travel) and
  the cutting-force amplitude (200 N, half-immersion one-tooth pulses) are not given; only
  ratios between controllers are compared with the thesis's absolute errors;
* the continuous LPV runs have no motor saturation (a tracking error above 10 mm counts as
  loss of stability); the sampled runs (:mod:`rotorlab.machining.ballscrew.sampled`) add a
  10 kHz Tustin controller, a 3.8 N m torque limit (not given in the thesis) and the encoders
  of sec. 6.4 (100 nm linear, 0.001 deg rotary, speed by differencing the angle).
"""

from __future__ import annotations

from pathlib import Path

from rotorlab.cases.base import CaseOutput, ValidationRow, thesis_value
from rotorlab.data import path as data_path
from rotorlab.report import Report

#: Thesis reference values (sec. 6.5) -- for the "thesis" column only.
THESIS_BANDS = thesis_value("chapter6.bands_text")
THESIS_HIGH_GAIN = thesis_value("chapter6.high_gain_text")
THESIS_CROSSOVER = thesis_value("chapter6.crossover_text")
THESIS_ABRUPT_UM = tuple(thesis_value("chapter6.abrupt_max_error_um"))
THESIS_TRAVEL_UM = tuple(thesis_value("chapter6.travel_max_error_um"))
THESIS_TORQUE_RATIO = thesis_value("chapter6.high_gain_torque_ratio")
THESIS_UNSTABLE_START_MM = thesis_value("chapter6.unstable_start_mm")
THESIS_LOW_EDGE_HZ = thesis_value("chapter6.suppression_low_edge_hz")
THESIS_HIGH_LOW_EDGE_HZ = thesis_value("chapter6.high_gain_low_edge_hz")
THESIS_HIGH_AMPLIFIED_TO_HZ = thesis_value("chapter6.high_gain_amplified_to_hz")
THESIS_FIRST_CROSSOVER_HZ = thesis_value("chapter6.first_crossover_hz")


def config_path() -> Path:
    """Bundled study configuration."""
    return data_path("ballscrew_chapter6.toml")


def load_spec(path=None):
    """Read a :class:`~rotorlab.machining.ballscrew.spec.BallScrewStudySpec` (``[ballscrew]``)."""
    from rotorlab.machining.ballscrew.spec import BallScrewStudySpec

    return BallScrewStudySpec.from_toml(config_path() if path is None else path,
                                        section="ballscrew")


def _bands(b) -> str:
    return ", ".join(f"{lo:.0f}-{hi:.0f} Hz" if hi != float("inf") else f"> {lo:.0f} Hz"
                     for lo, hi in b)


def _stab(v) -> str:
    return "stable" if v["all_stable"] else f"{v['fraction_stable']:.0%} stable"


def _row(fig, qty, thesis, ours, tol, ok, why="", qualitative=False):
    status = "qualitative" if qualitative else ("agrees" if ok else "differs")
    return ValidationRow(fig, qty, thesis, ours, tol, status, why)


def _rows(s: dict) -> list[ValidationRow]:
    rows = []
    pl = s["plant"]["natural_frequency_hz"]
    keys = list(pl)
    dec = all(pl[k][0] > pl[k][1] for k in keys) and pl[keys[0]][0] > pl[keys[-1]][0]
    rows.append(_row("Figure 6.3 / sec. 6.2.3", "first natural frequency vs carriage position "
                     "and mass (bearing clearance)", "decreases with position and with mass",
                     "; ".join(f"{k}: {v[0]:.0f} -> {v[1]:.0f} Hz" for k, v in pl.items()),
                     "same trend", dec, "2-DOF model of eq 6.6 with the far end free; the "
                     "thesis's map values are not printed."))
    d = s["designs"]
    for nm, lab in (("P-PI", "P-PI"), ("LSDP low", "LSDP (1e7)"), ("hybrid", "hybrid")):
        b = d[nm]["suppression_bands_hz"]
        lo_edge = b[0][1]
        thesis_edge = THESIS_LOW_EDGE_HZ[nm]
        rows.append(_row("Figure 6.6a", f"{lab}: input-disturbance suppression bands "
                         "(|1/(1+L)| < 1)", THESIS_BANDS[nm], _bands(b),
                         "low band edge within 25 %", abs(lo_edge / thesis_edge - 1) <= 0.25,
                         "Read off the thesis plot; our plant resonance (210 Hz at 20 mm) sets "
                         "the upper band."))
    b = d["LSDP high"]["suppression_bands_hz"]
    amp = [(b[i][1], b[i + 1][0]) for i in range(len(b) - 1)]
    rows.append(_row("Figure 6.6b", "high-gain LSDP (1e8): suppression / amplification",
                     THESIS_HIGH_GAIN, f"suppressed {_bands(b)}; amplified "
                     + ", ".join(f"{a:.0f}-{c:.0f} Hz" for a, c in amp),
                     "low edge within 25 %, amplification end within 20 %",
                     abs(b[0][1] / THESIS_HIGH_LOW_EDGE_HZ - 1) <= 0.25
                     and abs(b[-1][0] / THESIS_HIGH_AMPLIFIED_TO_HZ - 1) <= 0.2, ""))
    xo = {k: d[k]["gain_crossovers_hz"] for k in ("P-PI", "LSDP low", "hybrid")}
    rows.append(_row("Figure 6.7a", "loop gain crossover frequencies (Hz)", THESIS_CROSSOVER,
                     "; ".join(f"{k}: {v[0]:.0f}-{v[-1]:.0f}" for k, v in xo.items()),
                     "first crossover within 25 %",
                     abs(xo["P-PI"][0] / THESIS_FIRST_CROSSOVER_HZ["P-PI"] - 1) <= 0.25
                     and abs(xo["hybrid"][0] / THESIS_FIRST_CROSSOVER_HZ["hybrid"] - 1) <= 0.25,
                     ""))
    sv = s["servo"]
    nomv, rng = sv["nominal"], sv["over_range"]
    rows.append(_row("Sec. 6.5.1", "margins at 20 mm / 25 kg: Ms, Mt, signed phase margin, "
                     "delay margin", "controllers tuned to similar margins (Ms 1.5-2 in industry)",
                     "; ".join(f"{k}: Ms {v['peak_sensitivity']:.2f}, Mt "
                               f"{v['peak_complementary']:.2f}, PM {v['phase_margin_deg']:+.0f} "
                               f"deg, delay {1e3 * v['delay_margin_s']:.2f} ms"
                               for k, v in nomv.items()),
                     "qualitative", False, "PM keeps the sign of the phase (negative: the "
                     "loop is conditionally stable at that crossover, lightly damped mode); delay "
                     "margin = min over crossovers of (PM mod 360)/omega.", qualitative=True))
    tu = sv["ppi_tuning"]
    rows.append(_row("Sec. 6.3.1 / 6.5.1", f"P-PI tuned by a routine to Ms <= {tu['target_ms']:g} "
                     "over 25-45 kg, 20-920 mm", "gains 'determined by optimisation'; Ms 1.5-2",
                     f"tuned: Kp1' {tu['kp1_outer_per_s']:.0f} 1/s, Kp2 {tu['kp2_N_s_per_m']:.0f}"
                     f", Ki {tu['ki_N_per_m']:.0f} -> worst Ms {tu['worst_ms']:.2f}; thesis gains: "
                     f"worst Ms {tu['thesis']['worst_ms']:.2f}", f"worst Ms <= {tu['target_ms']:g}",
                     tu["worst_ms"] <= tu["target_ms"] * 1.001,
                     "Largest outer gain meeting the Ms target on every grid plant (bisection per "
                     "Kp2 on a log grid, Ki/Kp2 at the thesis ratio); the thesis gains miss "
                     "the industrial margin on our model."))
    rows.append(_row("Sec. 6.5", "frequency-domain results over the whole range (3 masses x "
                     "grid positions): stable / worst Ms / worst signed PM / worst delay margin",
                     "PPI robust; fixed LSDP not; IGSLS stable over the range",
                     "; ".join(f"{k}: {_stab(v)}"
                               f", Ms {v['worst_peak_sensitivity']:.2f}, PM "
                               f"{v['worst_phase_margin_deg']:+.0f}, "
                               f"{1e3 * v['worst_delay_margin_s']:.2f} ms"
                               for k, v in rng.items()),
                     "qualitative", False, "Worst values over the stable points.",
                     qualitative=True))
    hs = rng["hybrid IGSLS"].get("slowest_pole_per_s", float("nan"))
    hn = nomv["hybrid"]["slowest_pole_per_s"]
    rows.append(_row("Sec. 6.3.3", "slowest closed-loop pole of the hybrids (1/s) and its "
                     "settling time (4 tau)", "not discussed",
                     f"hybrid (P-PI + LSDP) {hn:.4f} (4 tau = {-4 / hn / 60:.1f} min); hybrid "
                     f"IGSLS worst {hs:.4f}", "shown", True,
                     "The P-PI's integrator and the shaping weight's pole (-0.11 1/s) combine "
                     "into a slow mode: the last micrometres settle over minutes; the time "
                     "windows of the figures are shorter.", qualitative=True))
    fr = s["disturbance_frf"]
    best = min(("P-PI", "LSDP low", "hybrid"), key=lambda k: fr[k]["peak_compliance_um_per_N"])
    rows.append(_row("Sec. 6.5.1 (eq 6.21)", "peak carriage compliance x2/d2 (um/N)",
                     "hybrid lowest among P-PI, low-gain LSDP, hybrid",
                     "; ".join(f"{k}: {fr[k]['peak_compliance_um_per_N']:.2f}" for k in
                               ("P-PI", "LSDP low", "hybrid", "LSDP high")),
                     "ordering", best == "hybrid", ""))
    a = s["abrupt"]
    ratio = a["hybrid"]["max_error_um"] / a["P-PI"]["max_error_um"]
    tr = THESIS_ABRUPT_UM[1] / THESIS_ABRUPT_UM[0]
    rows.append(_row("Figure 6.8", "abrupt 150 mm move: max tracking error after 0.08 s, "
                     "P-PI / hybrid (um)", f"{THESIS_ABRUPT_UM[0]:.0f} / {THESIS_ABRUPT_UM[1]:.0f}"
                     f" (ratio {tr:.2f})", f"{a['P-PI']['max_error_um']:.0f} / "
                     f"{a['hybrid']['max_error_um']:.0f} (ratio {ratio:.2f})",
                     "ratio within 25 %", abs(ratio / tr - 1) <= 0.25,
                     "Absolute errors scale with the move's speed, which the thesis does not "
                     "give (ours: 150 mm in 2 s, abrupt start); the ratio is comparable."))
    rows.append(_row("Figure 6.8", "low-gain LSDP alone vs P-PI, max error (um)",
                     "LSDP error much larger than P-PI", f"{a['LSDP low']['max_error_um']:.0f} vs "
                     f"{a['P-PI']['max_error_um']:.0f}", "ordering",
                     a["LSDP low"]["max_error_um"] > a["P-PI"]["max_error_um"],
                     "Our LSDP loop has a far higher low-frequency gain (W(0) = 1e8 N/m on a "
                     "type-1 plant) than the P-PI's velocity-error constant Kp1' = 353 1/s, so "
                     "it tracks a ramp better; the thesis itself says so for Figure 6.7a."))
    rows.append(_row("Figure 6.8", "high-gain LSDP max error (um)", "further reduced to a small "
                     "value", f"{a['LSDP high']['max_error_um']:.1f}", "smallest of all",
                     a["LSDP high"]["max_error_um"] <= min(v["max_error_um"] for k, v in
                                                           a.items() if isinstance(v, dict)), ""))
    m = s["milling"]
    tq = m["LSDP high"]["torque_peak_to_peak_Nm"] / m["LSDP low"]["torque_peak_to_peak_Nm"]
    rows.append(_row("Figure 6.9 (experiment)", "milling at 35.8 Hz: torque variation high/low "
                     "gain LSDP", f"{THESIS_TORQUE_RATIO:.0f}x", f"{tq:.2f}x",
                     "within a factor 2", 0.5 <= tq / THESIS_TORQUE_RATIO <= 2.0,
                     "Simulation with a half-sine one-tooth force (harmonics of 35.8 Hz); the "
                     "thesis ratio is measured, and depends on the harmonic content of the real "
                     "cutting force and on the drive's high-frequency dynamics."))
    names = ("P-PI", "LSDP low", "hybrid")
    best_e = min(names, key=lambda k: m[k]["max_error_um"])
    best_v = min(names, key=lambda k: m[k]["speed_peak_to_peak_rad_s"])
    rows.append(_row("Figure 6.9 (experiment)", "milling: table error / motor-speed variation "
                     "(um / rad/s)", "hybrid lowest error and minimum speed variation",
                     "; ".join(f"{k}: {m[k]['max_error_um']:.1f} / "
                               f"{m[k]['speed_peak_to_peak_rad_s']:.2f}" for k in
                               (*names, "LSDP high")), "ordering among P-PI, LSDP low, hybrid",
                     best_e == "hybrid" and best_v == "hybrid", ""))
    rb = s["robustness"]
    fu = {k: rb[k]["first_unstable_position_m"][list(rb[k]["first_unstable_position_m"])[0]]
          for k in ("LSDP low", "LSDP high", "hybrid")}
    far = s["far_start"]
    rows.append(_row("Sec. 6.5.1", "fixed LSDP (designed at 20 mm, 25 kg): first unstable "
                     "carriage position (mm)", f"unstable from a {THESIS_UNSTABLE_START_MM:.0f} mm "
                     "start", "; ".join(f"{k}: {'-' if v is None else f'{1e3 * v:.0f}'}" for k, v in
                                        fu.items()) + "; time response from 350 mm diverges: "
                     + (", ".join(far["diverged"]) or "none"), "a fixed LSDP unstable by 350-500 mm",
                     any(v is not None and v <= 0.5 for v in fu.values()),
                     "Closed-loop eigenvalues with the plant frozen along the screw; the "
                     "thesis does not say which shaping factor it used there."))
    rows.append(_row("Sec. 6.5.1", "P-PI robust stability over 25-45 kg, 20-920 mm",
                     "robustly stable", str(rb["P-PI"]["all_stable"]), "all stable",
                     rb["P-PI"]["all_stable"], ""))
    rows.append(_row("Sec. 6.5.2", "IGSLS (and hybrid IGSLS) stability over the grid and "
                     "between its nodes", "stable over the complete range",
                     f"IGSLS {rb['IGSLS']['all_stable']}, hybrid {rb['hybrid IGSLS']['all_stable']}"
                     f" (fixed LSDP low: {rb['LSDP low']['fraction_stable']:.0%} of the points)",
                     "all stable", rb["IGSLS"]["all_stable"] and rb["hybrid IGSLS"]["all_stable"],
                     "Observer-form gains interpolated bilinearly in (mass, position)."))
    me = rb["IGSLS mass estimate"]
    upto = ("unstable from the first position" if me["stable_up_to_m"] is None
            else f"stable up to c = {1e3 * me['stable_up_to_m']:.0f} mm")
    mt = sv["mass_tolerance"]
    rows.append(_row("Sec. 6.5.2", f"IGSLS scheduled with a {me['estimated_kg']:g} kg estimate on "
                     f"a {me['true_kg']:g} kg carriage", "closed loop stays stable",
                     f"stable: {me['all_stable']} ({upto})", "stable at all positions",
                     me["all_stable"],
                     "Closed-loop eigenvalues with the plant frozen along the screw; the "
                     "tolerated estimate errors are in the next row."))
    rows.append(_row("Sec. 6.5.2", "mass-estimate error each scheduled controller tolerates "
                     "(stability, worst over 25-45 kg and the positions)",
                     "stable with a 30 kg estimate of a 25 kg carriage",
                     "; ".join(f"{k}: {v['over_percent']:+.1f} % over / -{v['under_percent']:.1f} "
                               f"% under (worst at {v['worst_point']['mass_kg']:g} kg, "
                               f"{1e3 * v['worst_point']['position_m']:.0f} mm)"
                               for k, v in mt.items()), "tolerance >= +20 % (30 on 25 kg)",
                     all(v["over_percent"] >= 20 for v in mt.values()),
                     "Bisection on the estimate from the true mass per (mass, position); "
                     "estimates stay in the scheduled range (the spec refuses others)."))
    t = s["travel"]
    ratio = t["hybrid IGSLS"]["max_error_um"] / t["P-PI"]["max_error_um"]
    tr = THESIS_TRAVEL_UM[1] / THESIS_TRAVEL_UM[0]
    rows.append(_row("Figure 6.10", "full-travel 7th-order move: max error P-PI / hybrid "
                     "(P-PI + IGSLS) (um)", f"{THESIS_TRAVEL_UM[0]:.0f} / {THESIS_TRAVEL_UM[1]:.0f}"
                     f" (ratio {tr:.2f})", f"{t['P-PI']['max_error_um']:.0f} / "
                     f"{t['hybrid IGSLS']['max_error_um']:.0f} (ratio {ratio:.2f})",
                     "ratio within 25 %", abs(ratio / tr - 1) <= 0.25,
                     "Move duration not given (ours 4 s, 20 -> 920 mm); the LPV simulation "
                     "varies plant and controller with the carriage position."))
    rows.append(_row("Figure 6.10", "IGSLS alone vs hybrid, max error (um)", "IGSLS alone high",
                     f"{t['IGSLS']['max_error_um']:.0f} vs {t['hybrid IGSLS']['max_error_um']:.0f}"
                     f"; fixed LSDP low: {'lost' if t['LSDP low']['diverged'] else 'kept'} "
                     "stability", "ordering",
                     t["IGSLS"]["max_error_um"] > t["hybrid IGSLS"]["max_error_um"],
                     "As for Figure 6.8: the loop-shaping loop alone has the higher "
                     "low-frequency gain in our model."))
    mm = s["mass_estimate"]
    rows.append(_row("Sec. 6.1", "carriage mass estimated from the transient, offline (kg)",
                     "sufficient accuracy", f"{mm['estimated_kg']:.2f} (true {mm['true_kg']:g})"
                     + (f"; CLIPPED to {mm['scheduled_kg']:.2f} for the schedule"
                        if mm["clipped"] else ""),
                     "within 5 %", abs(mm["estimated_kg"] / mm["true_kg"] - 1) <= 0.05,
                     "Least squares on the rigid-body sum of eq 6.6 over the first 0.3 s of the "
                     "P-PI move (simulated, noise-free signals)."))
    if "sampled" in s:
        sp = s["sampled"]
        oe = sp["mass_estimate"]
        ct = oe["convergence_time_s"]
        rows.append(_row("Sec. 6.1", "online (recursive least squares) mass estimate on noisy, "
                         "quantised signals: final value and convergence time", "sufficient "
                         "accuracy", f"{oe['estimate_kg']:.2f} kg (true {oe['true_kg']:g}); within "
                         f"{100 * oe['band']:.0f} % from {'never' if ct is None else f'{ct:.3f} s'}",
                         "within 5 %", abs(oe["estimate_kg"] / oe["true_kg"] - 1) <= 0.05,
                         f"Sampled P-PI move, encoders quantised, torque noise "
                         f"{oe['torque_noise_Nm']:g} N m; integrated rigid-body sum of eq 6.6."))
        fsr = sp["sampled_far_start"]
        rows.append(_row("Sec. 6.5.1", f"sampled loop ({sp['fs_hz'] / 1e3:g} kHz, torque limit "
                         f"{sp['torque_limit_Nm']:g} N m, encoders 100 nm / 0.001 deg): move from "
                         "350 mm, tail error p2p (um) / time at the torque limit",
                         "PPI stable; LSDP unstable, chattering set by the motor's saturation",
                         "; ".join(f"{k}: {v['tail_error_p2p_um']:.0f} um / "
                                   f"{v['tail_saturated_fraction']:.0%}" for k, v in fsr.items()),
                         "a fixed LSDP chatters at the limit, P-PI does not",
                         fsr["P-PI"]["tail_saturated_fraction"] == 0 and any(
                             v["tail_saturated_fraction"] > 0.5 for k, v in fsr.items()
                             if k.startswith("LSDP")),
                         "Saturation bounds the unstable loop: a limit cycle at the torque limit "
                         "instead of divergence."))
        rows.append(_row("Figure 6.9 (experiment)", "sampled loop, milling: torque variation "
                         "high/low gain LSDP", f"{THESIS_TORQUE_RATIO:.0f}x",
                         f"{sp['milling_torque_ratio_high_low']:.2f}x (continuous, unlimited: "
                         f"{tq:.2f}x)", "within a factor 2",
                         0.5 <= sp["milling_torque_ratio_high_low"] / THESIS_TORQUE_RATIO <= 2.0,
                         "With the torque limit and encoder quantisation; the gap to the measured "
                         "ratio remains (cutting-force harmonics and the real drive's "
                         "high-frequency dynamics are not in the 2-DOF model)."))
    return rows


def write_figures(study, report: Report, outdir: Path | None = None) -> None:
    """Add the study's figures to ``report`` (PNGs also saved into ``outdir`` when given)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    caps = {"plant": "Plant F1 -> x2 versus carriage position (25 kg) and first natural "
                     "frequency versus position and mass (Figure 6.3).",
            "disturbance_frf": "Input sensitivity (Figure 6.6) and carriage-force compliance "
                               "(eq 6.21) of the controllers at 20 mm, 25 kg.",
            "abrupt": "Abrupt 150 mm move from 20 mm, 25 kg (Figure 6.8).",
            "milling": "Milling at 35.8 Hz tooth passing, feed 3.58 mm/s (Figure 6.9).",
            "far_start": "The same move from 350 mm: fixed loop shaping (sec. 6.5.1).",
            "travel": "Full-travel 7th-order move, LPV plant and scheduled controllers "
                      "(Figure 6.10); axis limits from the bounded runs (a diverging run is "
                      "clipped).",
            "loop_bode": "Loop gain |L| and its phase, |S| and |T|, encoder-noise-to-torque "
                         "gain of the controllers at 20 mm, 25 kg.",
            "sampled_far_start": "Sampled loop with torque limit and quantised encoders: the "
                                 "move from 350 mm.",
            "sampled_milling": "Sampled loop with torque limit and quantised encoders: "
                               "milling at 35.8 Hz."}
    report.section("Figures", None)
    for name, r in study.results.items():
        ax = r.plot()
        fig = np.atleast_1d(ax).ravel()[0].figure
        fig.tight_layout()
        report.figure(fig, caps.get(name, name),
                      save_to=None if outdir is None else Path(outdir) / f"{name}.png", interactive=True)
        plt.close(fig)


def run(outdir: str | Path, *, quick: bool = False) -> CaseOutput:
    """Run the chapter-6 case study, writing data files into ``outdir``.

    Parameters
    ----------
    outdir : path
        Directory for data files (created).
    quick : bool
        Coarser frequency and position tables.
    """
    from rotorlab.core.threads import single_threaded
    from rotorlab.machining.ballscrew.study import run_ballscrew_study

    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    spec = load_spec()
    with single_threaded():
        study = run_ballscrew_study(spec, quick=quick)
    report = Report("Chapter 6 — precision control of a ball screw drive")
    report.section("Choices", __doc__.split("Engineering choices")[1])
    write_figures(study, report, outdir)
    rows = _rows(study.summary)
    report.section("Validation table")
    report.table([r.__dict__ for r in rows])
    for name, r in study.results.items():
        r.save(outdir / f"chapter6_{name}.nc")
    return CaseOutput("chapter6", rows, report, study.summary)
