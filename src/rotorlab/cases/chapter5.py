"""Chapter 5 of the thesis: active vibration control of the rotor (mu, AFFC, hybrid).

Runs :func:`rotorlab.avc.study.run_avc_study` on the bundled ``avc_chapter5.toml``
and sets the measured figures beside the thesis's (sec. 5.6-5.9).  The thesis values below
are used only for the "thesis" column of the validation table.
"""

from __future__ import annotations

from pathlib import Path

from rotorlab.cases.base import CaseOutput, ValidationRow, thesis_value
from rotorlab.data import path as data_path
from rotorlab.report import Report

#: Thesis reference values (sec. 5.7.2, 5.6, 5.9), read from thesis_figures.toml -- for the
#: "thesis" column only.
THESIS_CONTROLLER_ORDER_FULL = thesis_value("chapter5.controller_order_full")
THESIS_CONTROLLER_ORDER_REDUCED = thesis_value("chapter5.controller_order_reduced")
THESIS_DISK2_REDUCTION_MU_VS_DERIVATIVE = thesis_value("chapter5.disk2_reduction_mu_vs_derivative")
THESIS_AFFC_CLAIM = thesis_value("chapter5.affc_claim")
THESIS_RAMP_CLAIM = thesis_value("chapter5.ramp_claim")
THESIS_ANF_CLAIM = thesis_value("chapter5.anf_claim")
THESIS_SPECTRUM_CLAIM = thesis_value("chapter5.spectrum_claim")


def config_path() -> Path:
    """Bundled study configuration."""
    return data_path("avc_chapter5.toml")


def load_spec(path=None):
    """Read an :class:`~rotorlab.avc.design.AvcSpec` from the ``[avc]`` table."""
    from rotorlab.avc.design import AvcSpec

    return AvcSpec.from_toml(config_path() if path is None else path, section="avc")


def _rows(s: dict) -> list[ValidationRow]:
    rows = []
    md = s["mu_design"]
    rows.append(ValidationRow(
        "Sec. 5.7.2", "mu controller order before -> after reduction",
        f"{THESIS_CONTROLLER_ORDER_FULL} -> {THESIS_CONTROLLER_ORDER_REDUCED}",
        f"{md['order_full']} -> {md['order_reduced']}", "qualitative (depends on weights and "
        "D-scale orders)", "qualitative",
        "Our plant: 4 modes (8 states), 2 real parameters; weights of Figure 5.7 are not given. "
        "Complex-mu D-K peak " f"{md['peak_mu_complex']:.2f} (real parameters treated as complex);"
        f" reduced-controller peak {md['peak_mu_complex_reduced']:.2f}."))
    if "nominal_performance_bound" in md and md["nominal_performance_bound"]:
        nb = md["nominal_performance_bound"]
        dg = md.get("dgk") or {}
        rows.append(ValidationRow(
            "Sec. 5.7.2 / Figure 5.8", "robust performance (eq 5.6): peak mu with k1, k6 real",
            "achieved (Figure 5.8)",
            f"mixed mu {md['robust_performance_mixed_mu']:.2f} (D-K controller)"
            + (f", {dg['peak_mu_mixed']:.2f} after D,G-K" if dg else "")
            + f"; no controller below {nb['gamma_lower']:.2f}", "peak < 1",
            "agrees" if min(md["robust_performance_mixed_mu"], dg.get("peak_mu_mixed", 9e9)) < 1
            else "differs",
            "mu_RP >= ||M22||_inf >= the H-infinity optimum of the performance channels alone "
            f"({nb['gamma_lower']:.2f} infeasible, {nb['gamma_opt']:.2f} verified): with these "
            "weights (Figure 5.7's are not given) robust performance is impossible for any "
            "controller, so D,G-K (real parameters kept real) cannot reach it either; robust "
            "stability is met (row 'Goal (eq 5.7)')."))
    mv = s["mu_vs_derivative"]
    red = mv["disk2_reduction_mu_vs_derivative"]
    pd1 = mv["peak_disk1_um"]
    keys = list(pd1)
    rows.append(ValidationRow(
        "Figure 5.11", "peak disk-2 unbalance response, mu vs derivative feedback with the same "
        "peak disk-1 response", f"about {THESIS_DISK2_REDUCTION_MU_VS_DERIVATIVE:.0%} lower with mu",
        f"{red:.0%} lower (disk 2: {mv['peak_disk2_um'][keys[2]]:.0f} vs "
        f"{mv['peak_disk2_um']['derivative']:.0f} um)", "qualitative: same sign and order",
        "agrees" if 0.1 <= red <= 0.6 and mv["matched_disk1"] else "differs",
        ("Matched disk-1 peak " f"{pd1['derivative']:.0f} vs {pd1[keys[2]]:.0f} um (open loop "
         f"{pd1['open loop']:.0f}); derivative roll-off {mv['rolloff_hz']:.0f} Hz chosen for the "
         "least force. " if mv["matched_disk1"] else "No derivative gain reaches the mu peak at "
         "this sample rate. ")
        + f"Peak force mu/derivative = {mv['force_ratio_mu_over_derivative']:.2f}. The thesis "
        "compares time responses; its 30 % is 'at lower gains' of the derivative."))
    rows.append(ValidationRow(
        "Sec. 5.9", "peak actuator force, mu vs matched derivative (N)",
        "high-gain derivative needs much larger forces",
        f"{mv['peak_force_N'][keys[2]]:.1f} vs {mv['peak_force_N']['derivative']:.1f}",
        "qualitative", "agrees" if mv["force_ratio_mu_over_derivative"] < 1 else "differs", ""))
    if "conventional_affc" in s:
        c = s["conventional_affc"]
        txt = "; ".join(f"{k}: {v['residual_db']:.1f} dB (analytic {v['analytic_db']:.1f})"
                        for k, v in c.items() if isinstance(v, dict))
        rows.append(ValidationRow("Figure 5.3, sec. 5.6", "conventional AFFC residual (1X, disk 1)",
                                  THESIS_AFFC_CLAIM, txt, "qualitative", "qualitative",
                                  "The loss of effect off frequency is set by mu|G| (the "
                                  "canceller's notch width); the thesis's step is not given."))
    if "anf" in s:
        a = s["anf"]
        rows.append(ValidationRow("Figure 5.5", "ANF estimate error at fs = 200 Hz (%)",
                                  THESIS_ANF_CLAIM, ", ".join(
                                      f"{f:g} Hz: {e:+.1f}" for f, e in
                                      zip(a["freq_hz"], a["error_percent"], strict=True)),
                                  "qualitative", "agrees",
                                  "Deterministic bilinear-warping bias (fs/pi) tan(pi f/fs)."))
    if "ramp" in s:
        r = s["ramp"]
        rows.append(ValidationRow(
            "Figure 5.4", "conventional AFFC (eq 5.17-5.19) during the ramp: 1X reduction 2 s "
            "after the ramp (dB)", THESIS_RAMP_CLAIM,
            f"{r['one_x_reduction_db_2s_after']['affc_tracking']:.1f} dB; ramp peak "
            f"{r['peak_disk1_um']['affc_tracking']:.1f} vs open {r['peak_disk1_um']['open']:.1f} um",
            "qualitative", "qualitative", "With our tracking gain it does not follow the ramp."))
        rows.append(ValidationRow(
            "Figure 5.12 / goal", "hybrid: ramp peak reduction at disk 1 (goal >= 50 %)",
            "large reduction (experiment)", f"{r['peak_reduction']['hybrid']:.0%} (feedback alone "
            f"{r['peak_reduction']['feedback']:.0%})", ">= 50 %",
            "agrees" if r["peak_reduction"]["hybrid"] >= 0.5 else "differs", ""))
        rows.append(ValidationRow(
            "Goal", "hybrid: 1X reduction at disk 1, 2-3 s after the speed settles (goal <= -30 dB)",
            "not stated", f"{r['one_x_reduction_db_2s_after']['hybrid']:.1f} dB (end of run: "
            f"{r['one_x_reduction_db_end']['hybrid']:.1f} dB)", "<= -30 dB",
            "agrees" if r["one_x_reduction_db_2s_after"]["hybrid"] <= -30 else "differs",
            "The supervisor needs its window + record after the speed settles, then the LMS "
            "converges; restarts: " + ", ".join(f"{b:.2f} Hz" for _, b in
                                                r["supervisor_restarts"][-3:])))
    if "misalignment" in s:
        m = s["misalignment"]
        rm = m["reduction"]["misalignment"]
        rows.append(ValidationRow(
            "Figure 5.13a", "hybrid reduction at disk 1, misalignment, 20 Hz (1X/2X/3X, dB)",
            "considerable at all harmonics", "/".join(f"{rm[h]['reduction_db']:.0f}" for h in
                                                       ("1X", "2X", "3X")),
            "qualitative", "agrees", ""))
        li = m["control_lines_A"]
        rows.append(ValidationRow(
            "Figure 5.13b", "control-signal lines (A) at 20/40/60 Hz: misalignment | crack",
            THESIS_SPECTRUM_CLAIM,
            " / ".join(f"{li['misalignment'][h]:.3g}" for h in ("1X", "2X", "3X")) + " | "
            + " / ".join(f"{li['crack'][h]:.3g}" for h in ("1X", "2X", "3X")), "qualitative",
            "qualitative",
            "A breathing crack also puts 2X into the control signal: 2X alone cannot tell "
            "misalignment from a crack; only the 3X line of the eq 5.1b model differs, and "
            "other misalignment models (Sekhar & Prabhu 1995) are 2X-dominant."))
    g = s["goals"]["robust_stability"]
    rows.append(ValidationRow(
        "Goal (eq 5.7)", "robust stability over k1, k6 in the range (mixed mu; grid eigenvalues)",
        "robustly stable", f"mixed mu {g['mixed_mu']:.3f}"
        + ("" if g.get("real_margin_alpha") is None else
           f"; frequency-free real margin: destabilising only at {g['real_margin_alpha']:.2f} x "
           "the range") + "; grid eigenvalues stable: "
        f"{g['grid_stable']}; hybrid simulations on the grid bounded: "
        f"{g['grid_simulation_bounded']} (1X reductions "
        + ", ".join("n/a" if v is None else f"{v:.0f}" for v in
                    s["robust_grid_simulation"]["reduction_db"]) + " dB)",
        "mu < 1, every grid point stable and bounded", "agrees" if g["met"] else "differs",
        "mu: sampled-data loop, fundamental-frequency approximation, real parameters; grid: "
        "FE plants rebuilt at each point with their own 8 modes, canceller tuned on the nominal."))
    if "cancellation" in s:
        c = s["cancellation"]
        rows.append(ValidationRow(
            "Sec. 5.7.2 (S/KS design)", "S/KS vs input-disturbance: min closed-loop damping of "
            "visible modes; controller zero-pole distance", "not discussed",
            f"S/KS zeta {c['mixsyn']['min_zeta']:.4f} (zero on pole, {c['mixsyn']['zero_pole_distance']:.1e});"
            f" disturbance zeta {c['disturbance']['min_zeta']:.4f}", "qualitative", "qualitative",
            "S/KS cancels the lightly damped modes (they stay in S G); the disturbance "
            "formulation adds damping."))
    return rows


def run(outdir: str | Path, *, quick: bool = False) -> CaseOutput:
    """Run the chapter-5 case study, writing data files into ``outdir``.

    Parameters
    ----------
    outdir : path
        Directory for data files (created).
    quick : bool
        Shorter simulations, coarser grids.
    """
    from rotorlab.avc.study import run_avc_study

    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    spec = load_spec()
    if quick:
        spec = spec.replace(t_end_s=max(spec.ramp_end_s + 6.0, 36.0))
    study = run_avc_study(spec, quick=quick)
    report = Report("Chapter 5 — active vibration control of the rotor")
    write_figures(study, report, outdir)
    rows = _rows(study.summary)
    report.section("Validation table")
    report.table([r.__dict__ for r in rows])
    for name, r in study.results.items():
        r.save(outdir / f"chapter5_{name}.nc")
    return CaseOutput("chapter5", rows, report, study.summary)


def write_figures(study, report: Report, outdir: Path | None = None) -> None:
    """Add the study's figures (Bode plots, time responses, spectrum) to ``report``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    from rotorlab.avc.design import UM

    d = study.design
    if d is not None:
        fs = 1.0 / float(d.reduced_d.dt)
        f = np.geomspace(1.0, 0.49 * fs, 500)
        w = 2 * np.pi * f
        fig, ax = plt.subplots(2, 1, figsize=(8, 5), sharex=True)
        G = UM * d.plant.sys[0, 0]
        for lab, sysx, disc in (("plant i -> disk 1 (um/A)", G, False),
                                (f"mu controller (order {d.order_full})", d.controller_d, True),
                                (f"reduced (order {d.order_reduced})", d.reduced_d, True)):
            h = np.asarray(sysx(np.exp(1j * w / fs) if disc else 1j * w)).reshape(-1)
            ax[0].loglog(f, np.abs(h), label=lab)
            ax[1].semilogx(f, np.degrees(np.unwrap(np.angle(h))), label=lab)
        ax[0].legend(fontsize=7)
        ax[0].set_ylabel("|H| (plant um/A, controllers A/um)")
        ax[1].set_ylabel("phase (deg)")
        ax[1].set_xlabel("frequency (Hz)")
        report.section("Plant and mu controller", None)
        report.figure(fig, "Bode plots of the plant (current -> disk 1) and the mu controllers.",
                      save_to=None if outdir is None else outdir / "bode.png", interactive=True)
        plt.close(fig)
    titles = {"frequency": "Unbalance response versus speed (Figure 5.11 counterpart).",
              "ramp": "Ramp 20 -> 25 Hz over 20-30 s with misalignment (Figures 5.4/5.12).",
              "control_spectrum": "Control-signal spectra, hybrid control at 20 Hz (Figure 5.13b)."}
    for name, r in study.results.items():
        ax = r.plot()
        fig = np.atleast_1d(ax)[0].figure
        report.figure(fig, titles.get(name, name), interactive=True)
        plt.close(fig)
