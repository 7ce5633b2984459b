"""Crack diagnosis of the chapter-3 rotor: run-up detection (3.4-3.8) and Appendix A.

Runs, on the tuned chapter-3 DMSDM (crack in spring k7, Papadopoulos law, actuator at disk 1):

1. regions I/II/III from the criticals; the loop-shaping controller and its checks;
2. Figures 3.10-3.16 counterparts: open/closed-loop response of a 40 % crack, region-II
   spectrograms and spectra (healthy, 5, 10, 30 %), negative feedback vs switching control;
3. detection rate against crack depth, with/without switching and ball bearing, false alarms,
   ROC (the issue's goal: 5 % crack detected in >= 95 % of runs at <= 5 % false alarms);
4. Appendix A: AHE at 18/45/72 Hz and the two multi-sine series at 27/30 Hz spin, combination
   lines found automatically, healthy vs 40 % crack with linear/ball bearing, flexible/rigid
   supports (Figures A.1-A.4).
"""

from __future__ import annotations

import logging
import math
from pathlib import Path

import numpy as np

from rotorlab.cases.base import CaseOutput, ValidationRow, thesis_value
from rotorlab.core.progress import stage
from rotorlab.report import Report

_log = logging.getLogger("rotorlab.cases.diagnosis")
#: Appendix A: a line counts when it stands this far above the local floor (dB).
LINE_SNR_DB = 20.0


def _db(v: float) -> float:
    """10 log10 of a power ratio; NaN for a non-positive (noise-only) excess."""
    return 10 * math.log10(v) if v > 0 else float("nan")


def _db_text(v: float) -> str:
    return f"{v:.1f}" if math.isfinite(v) else "below noise"


def _regions_part(rows, report):
    from rotorlab.diagnosis.crack import (
        ball_bearing_criticals_hz,
        default_dmsdm_spec,
        design_controller,
        model_criticals_hz,
        runup_regions,
    )
    from rotorlab.rotor.bearing import BallBearingSpec
    from rotorlab.rotor.dmsdm import build_dmsdm_model

    spec = default_dmsdm_spec()
    t = np.linspace(0, 15, 15001)
    out = {}
    th = thesis_value("chapter3.region_II_s")
    for name, crit in (("linear bearing", model_criticals_hz(build_dmsdm_model(spec))),
                       ("ball bearing", ball_bearing_criticals_hz(
                           spec, BallBearingSpec(inner_station="bearing2",
                                                 outer_station="pedestal2")))):
        reg = runup_regions(t, 4.0 * t, crit)
        out[name] = {"criticals_hz": [float(c) for c in crit],
                     "region_II_s": [reg.t_ii_start, reg.t_ii_end]}
        ok = abs(reg.t_ii_start - th[0]) < 0.5 and abs(reg.t_ii_end - th[1]) < 0.5
        rows.append(ValidationRow(
            "Section 3.4", f"region II (s), {name}", f"{th[0]}-{th[1]} (criticals 34.75, "
            "45.54 Hz)", f"{reg.t_ii_start:.2f}-{reg.t_ii_end:.2f} (criticals "
            f"{crit[0]:.2f}, {crit[1]:.2f} Hz)", "0.5 s", "agrees" if ok else "differs",
            "From 0.9 x f1/2 to halfway between f2/2 and f1 of the model simulated. With the "
            "ball bearing linearised at its static load (tangent Hertz stiffness, about 40 % of "
            "the 4.6e7 N/m linear value) the disk-2 mode drops to 30 Hz, so region II ends "
            "earlier."))
    d = design_controller()
    out["controller"] = {"gain_Ns_per_m": d.gain, "zeta_open": d.zeta_open,
                         "zeta_negative": d.zeta_negative, "zeta_positive": d.zeta_positive,
                         "peak_reduction_db": d.peak_reduction_db,
                         "stable_negative": d.stable_negative,
                         "stable_positive": d.stable_positive}
    rows.append(ValidationRow(
        "Sections 3.5-3.6", "controller at disk 1: closed-loop stability with +K and -K",
        "robust controller; sign reversed in region II", f"stable {d.stable_negative}/"
        f"{d.stable_positive}; disk-1 mode damping {d.zeta_open:.4f} -> {d.zeta_negative:.4f} "
        f"(reversed {d.zeta_positive:.4f}); peak receptance {d.peak_reduction_db:+.1f} dB",
        "both stable", "agrees" if d.stable_negative and d.stable_positive else "differs",
        "Loop-shaping velocity feedback (python-control), gain the largest keeping 30 % of the "
        "open-loop damping when reversed, checked on supports +-20 %. The thesis does not give "
        "its controller. In the tuned DMSDM disk 1 is nearly decoupled from disk 2 (k4 on its "
        "lower bound, see dmsdm_report), so the actuator at disk 1 cannot damp the disk-2 mode "
        "(its damping stays 0.0075 whatever the gain)."))
    return out


def _figures_part(rows, report, outdir: Path, quick: bool):
    import matplotlib.pyplot as plt

    from rotorlab.diagnosis.crack import prepare_signal, region_features
    from rotorlab.diagnosis.crack_dataset import RunupCase, simulate_case
    from rotorlab.diagnosis.line_ratio import LINE_FEATURES, line_ratio_features

    runs = {}
    for key, kw in {"open40": dict(depth_ratio=0.4, controlled=False),
                    "neg40": dict(depth_ratio=0.4, switching=False),
                    "neg0": dict(depth_ratio=0.0, switching=False),
                    "neg10": dict(depth_ratio=0.1, switching=False),
                    "sw0": dict(depth_ratio=0.0), "sw5": dict(depth_ratio=0.05),
                    "sw10": dict(depth_ratio=0.1), "sw30": dict(depth_ratio=0.3)}.items():
        res, reg = simulate_case(RunupCase(**kw))
        x = prepare_signal(res.signal("disk1", "v"), res.sample_rate_hz, snr_db=30.0,
                           lowpass_hz=150.0, rng=1)
        f = region_features(res.data.time_s.values, res.data.spin_speed_hz.values, x, reg)
        f.update(line_ratio_features(res.data.time_s.values, res.data.spin_speed_hz.values, x,
                                     reg))
        runs[key] = (res, reg, x, f)
    out = {k: {n: v for n, v in r[3].items() if not n.startswith(("R_", "sigma_"))}
           | {f"{n}_re1x_db": _db(r[3][f"R_{n}"]) for n in LINE_FEATURES}
           for k, r in runs.items()}
    o, c = runs["open40"][0], runs["neg40"][0]
    pk = [float(np.max(np.abs(r.signal("disk1", d)))) for r in (o, c) for d in ("u", "v")]
    rows.append(ValidationRow(
        "Figure 3.10", "peak disk-1 response, 40 % crack, closed / open loop (u; v)",
        "controller reduces the amplitudes", f"{pk[2] / pk[0]:.2f}; {pk[3] / pk[1]:.2f}",
        "< 1", "agrees" if pk[2] < pk[0] and pk[3] < pk[1] else "differs",
        "Ball bearing, run-up 0-60 Hz in 15 s; the peak is the disk-1 mode resonance in "
        "region III."))
    f0, f10 = runs["neg0"][3], runs["neg10"][3]
    rows.append(ValidationRow(
        "Figure 3.11", "region-II line at the criticals, 10 % crack vs healthy, negative "
        "feedback, ball bearing (crit1; crit2, dB re 1X)", "additional line for 10 % crack",
        f"{f10['crit1_over_1x_db']:.1f} vs {f0['crit1_over_1x_db']:.1f}; "
        f"{f10['crit2_over_1x_db']:.1f} vs {f0['crit2_over_1x_db']:.1f}", "> healthy",
        "agrees" if max(f10["crit1_over_1x_db"] - f0["crit1_over_1x_db"],
                        f10["crit2_over_1x_db"] - f0["crit2_over_1x_db"]) > 3 else "differs",
        "SNR 30 dB, low-pass 150 Hz; features of rotorlab.diagnosis.crack.region_features."))
    s10, n10 = runs["sw10"][3], runs["neg10"][3]
    rows.append(ValidationRow(
        "Figure 3.14 / section 3.7", "10 % crack: switching vs negative feedback, region-II "
        "line at crit2 (dB re 1X)", "first-mode amplitude enhanced by switching",
        f"{s10['crit2_over_1x_db']:.1f} vs {n10['crit2_over_1x_db']:.1f} (crit1 "
        f"{s10['crit1_over_1x_db']:.1f} vs {n10['crit1_over_1x_db']:.1f})", "> 3 dB",
        "agrees" if s10["crit2_over_1x_db"] - n10["crit2_over_1x_db"] > 3 else "differs",
        "Switching lowers the damping of the mode the actuator sees (disk 1, 46.7 Hz); the "
        "disk-2 mode (30 Hz with the ball bearing) is not controllable from disk 1 in the tuned "
        "DMSDM, so its line is unchanged. The thesis's 'first mode' is ours at disk 1."))
    s30, s0 = runs["sw30"][3], runs["sw0"][3]
    rows.append(ValidationRow(
        "Figure 3.16", "third order line, 30 % crack vs healthy, switching (dB re 1X)",
        "third inclined line appears, faint", f"{s30['order3_over_1x_db']:.1f} vs "
        f"{s0['order3_over_1x_db']:.1f}", "> healthy + 3 dB",
        "agrees" if s30["order3_over_1x_db"] > s0["order3_over_1x_db"] + 3 else "differs", ""))
    s5, h0 = out["sw5"], out["sw0"]
    # a line above the noise where the healthy run has none (NaN: no excess over the noise
    # floor) counts as visible
    gain = {n: s5[f"{n}_re1x_db"] - (h0[f"{n}_re1x_db"] if math.isfinite(h0[f"{n}_re1x_db"])
                                     else -math.inf)
            for n in LINE_FEATURES if math.isfinite(s5[f"{n}_re1x_db"])}
    best = max(gain, key=gain.get) if gain else None
    rows.append(ValidationRow(
        "Figure 3.15", "5 % crack (a/D 0.05) vs healthy, switching, one run at SNR 30 dB: "
        "kX/1X power near the crossings (dB re 1X)", "5 % crack visible",
        "; ".join(f"{n} {_db_text(s5[f'{n}_re1x_db'])} vs {_db_text(h0[f'{n}_re1x_db'])}"
                  for n in LINE_FEATURES), "> healthy + 3 dB on one line",
        "agrees" if best and gain[best] > 3 else "differs",
        "Our a/D = 0.05 (Papadopoulos-Dimarogonas compliance smeared over the 146 mm k7 "
        "segment) loses 0.27 % stiffness; the detection statistics below give its rate over "
        "fresh rotors and SNRs ('below noise' = no excess over the noise floor)."))
    # figures: responses and region-II spectrograms
    fig, axes = plt.subplots(2, 1, figsize=(9, 5), sharex=True)
    for key, lab in (("open40", "open loop"), ("neg40", "closed loop")):
        r = runs[key][0]
        for ax, d in zip(axes, "uv", strict=True):
            ax.plot(r.data.time_s, r.signal("disk1", d) * 1e6, lw=0.5, label=lab)
            ax.set_ylabel(f"disk 1 {d} (um)")
    axes[0].legend(fontsize=7)
    axes[1].set_xlabel("time (s)")
    report.figure(fig, "Figure 3.10 counterpart: 40 % crack, ball bearing, open vs closed loop.",
                  save_to=outdir / "fig3_10.png", interactive=True)
    plt.close(fig)
    from rotorlab.signal.stft import spectrogram

    fig, axes = plt.subplots(2, 3, figsize=(13, 6.5), sharey=True)
    for ax, key, title in zip(axes.ravel(), ("neg0", "neg10", "sw0", "sw5", "sw10", "sw30"),
                              ("healthy, negative", "10 %, negative", "healthy, switching",
                               "5 %, switching", "10 %, switching", "30 %, switching"),
                              strict=True):
        res, reg, x, _ = runs[key]
        t = res.data.time_s.values
        sel = (t >= reg.t_ii_start) & (t <= reg.t_ii_end)
        sp = spectrogram(x[sel], res.sample_rate_hz, window_s=0.5, overlap=0.9, fmax_hz=100.0,
                         spin_hz=res.data.spin_speed_hz.values[sel])
        sp.plot(ax=ax, orders=(1, 2, 3), frequencies=reg.criticals_hz, floor_db=-60)
        ax.set_title(title, fontsize=9)
    fig.tight_layout()
    report.figure(fig, "Figures 3.11/3.15/3.16 counterparts: region-II spectrograms at disk 1 "
                  "(ball bearing, SNR 30 dB, low-pass 150 Hz); criticals dotted.",
                  save_to=outdir / "fig3_11_3_15_3_16.png", interactive=True)
    plt.close(fig)
    # Figure 3.12: region-II FFT vs crack depth (negative feedback)
    fig, ax = plt.subplots(figsize=(8, 4))
    depths = (0.0, 0.1, 0.2, 0.4) if not quick else (0.0, 0.4)
    fig12 = {}
    for dpt in depths:
        res, reg = simulate_case(RunupCase(depth_ratio=dpt, switching=False))
        t = res.data.time_s.values
        sel = (t >= reg.t_ii_start) & (t <= reg.t_ii_end)
        x = res.signal("disk1", "v")[sel]
        fr = np.fft.rfftfreq(x.size, 1e-3)
        a = np.abs(np.fft.rfft((x - x.mean()) * np.hanning(x.size))) * 4 / x.size
        ax.semilogy(fr, a, lw=0.7, label=f"{dpt:.0%}")
        fig12[dpt] = [float(a[np.abs(fr - c) < 1.5].max()) for c in reg.criticals_hz]
    ax.set_xlim(0, 80)
    ax.set_xlabel("frequency (Hz)")
    ax.set_ylabel("amplitude (m)")
    ax.legend(title="crack depth", fontsize=7)
    report.figure(fig, "Figure 3.12 counterpart: spectrum of the region-II vertical response at "
                  "disk 1 (negative feedback, ball bearing) against crack depth.",
                  save_to=outdir / "fig3_12.png", interactive=True)
    plt.close(fig)
    hi = max(depths)
    r1 = fig12[hi][0] / fig12[0.0][0]
    r2 = fig12[hi][1] / fig12[0.0][1]
    rows.append(ValidationRow(
        "Figure 3.12", f"region-II spectrum at the criticals, {hi:.0%} crack / healthy "
        "(mode 1; mode 2)", "both modes excited, growing with depth", f"{r1:.1f}; {r2:.1f}",
        "> 1", "agrees" if r1 > 1 and r2 > 1 else "differs", "Noise-free spectra."))
    out["fig3_12_amplitudes_m"] = {f"{k:.2f}": v for k, v in fig12.items()}
    return out


def _detection_part(rows, report, outdir: Path, quick: bool, cache_dir: Path):
    import matplotlib.pyplot as plt

    from rotorlab.diagnosis.crack_study import DEPTHS, rate_text, run_study

    st = run_study(cache_dir, quick=quick, workers=2)
    det = st["detector"]
    n = st["sizes"]
    fa, lod, dr = st["false_alarms"], st["limit_of_detection"], st["detection"]
    levels = list(fa)
    worst = max(fa.values(), key=lambda v: v["rate"])
    report.section("Detection statistics", (
        f"Detector: crossing line ratios (kX power over 1X near the crossings, noise "
        f"subtracted), z against the healthy population of {n['calibration']} noise-free "
        f"healthy rotors with the record's own noise deviation; threshold the conformal "
        f"{100 * det.false_alarm_rate:g} % rank of {det.n_calibration_} noisy calibration "
        f"records (whole-run-up SNR 20-60 dB). False alarms on {n['test']} FRESH healthy rotors "
        "(other seeds, other noise) at each SNR; detection on "
        f"{n['cracked']} fresh rotors per crack depth at each SNR; 95 % Clopper-Pearson "
        f"intervals. Simulated run-ups cached in {cache_dir} (reused when present)."))
    report.table([{"whole-run-up SNR (dB)": k, "false alarms": rate_text(v),
                   **{f"a/D {d:g}": f"{100 * dr[f'{d:g}'][k]['rate']:.0f} %" for d in DEPTHS},
                   "limit of detection (a/D, >= 95 %)": f"{lod[k]:g}" if lod[k] else "> 0.1"}
                  for k, v in fa.items()]
                 + [{"whole-run-up SNR (dB)": "no noise",
                     "false alarms": rate_text(st["false_alarm_noise_free"])},
                    {"whole-run-up SNR (dB)": "random 20-60",
                     "false alarms": rate_text(st["false_alarm_random_snr"])}])
    snr = [float(k) for k in levels]
    fig, axes = plt.subplots(1, 3, figsize=(14, 3.8))
    ax = axes[0]
    for d in DEPTHS:
        ax.plot(snr, [dr[f"{d:g}"][k]["rate"] for k in levels], "o-", label=f"a/D {d:g}")
    ax.axhline(0.95, color="k", ls=":", lw=0.6)
    ax.set_xlabel("whole-run-up SNR (dB)")
    ax.set_ylabel("detection rate")
    ax.legend(fontsize=6)
    ax = axes[1]
    ax.plot(snr, [lod[k] if lod[k] else np.nan for k in levels], "o-")
    ax.set_xlabel("whole-run-up SNR (dB)")
    ax.set_ylabel("limit of detection a/D (>= 95 %)")
    ax.set_ylim(0, max(DEPTHS) * 1.1)
    ax = axes[2]
    sc = np.asarray(st["test_scores"]["levels"])
    ss = np.asarray(st["test_scores"]["snr_set"])
    from rotorlab.diagnosis.crack_cache import REGION_II_OFFSET_DB

    fin = np.isfinite(ss)
    ax.plot(ss[fin] + REGION_II_OFFSET_DB, sc[fin], ".", ms=3, alpha=0.5, label="fresh healthy")
    ax.axhline(det.threshold_, color="r", lw=0.8, label="threshold")
    ax.set_xlabel("whole-run-up SNR (dB)")
    ax.set_ylabel("score (largest z)")
    ax.legend(fontsize=6)
    fig.tight_layout()
    report.figure(fig, "Left: detection rate against SNR per crack depth a/D (fresh rotors). "
                  "Middle: limit of detection (smallest a/D of the list detected in >= 95 %) "
                  f"against SNR ({min(DEPTHS):g}, the smallest tried, is an upper bound). Right: scores of fresh healthy rotors against SNR with the "
                  "threshold: the healthy distribution does not move with the sensor's SNR.",
                  save_to=outdir / "detection_vs_snr.png")
    plt.close(fig)
    goal_lv = [k for k in levels if float(k) <= 40]
    r5 = {k: dr["0.05"][k] for k in goal_lv}
    r75 = {k: dr["0.075"][k] for k in levels}
    ok5 = all(v["rate"] >= 0.95 for v in r5.values()) and worst["rate"] <= 0.05
    rows.append(ValidationRow(
        "Section 3.7 / issue goal (depth a/D)", "detection rate of a crack of depth a/D = 0.05 "
        "(Papadopoulos-Dimarogonas law), switching control, ball bearing, at whole-run-up SNR "
        f"{', '.join(goal_lv)} dB ({n['cracked']} fresh rotors each); false alarms on "
        f"{n['test']} fresh healthy rotors, worst SNR level", "5 % crack 'becomes visible' "
        "(goal: >= 95 % at <= 5 % false alarms)", "; ".join(
            f"{k} dB: {100 * v['rate']:.0f} %" for k, v in r5.items()) + f"; false alarms "
        f"(worst level) {rate_text(worst)}", ">= 95 % at <= 5 %",
        "agrees" if ok5 else "differs",
        "Healthy rotors vary (supports +-20 %, clearance 10-30 um, unbalance phase); features "
        "are kX/1X power ratios near the crossings with the noise subtracted, so the healthy "
        "score does not drift with the SNR (see the detection-statistics figure)."))
    ok75 = all(v["rate"] >= 0.95 for v in r75.values())
    rows.append(ValidationRow(
        "Section 3.7 (limit of detection)", "smallest depth a/D of "
        f"{', '.join(f'{d:g}' for d in DEPTHS)} detected in >= 95 % of fresh rotors, per "
        "whole-run-up SNR (dB)", "not given (5 % visible)", "; ".join(
            f"{k} dB: {lod[k] if lod[k] else '> 0.1'}" for k in levels) +
        f" (a/D 0.075: detected in at least {min(v['rate'] for v in r75.values()):.0%} of the "
        "fresh rotors at every level)", "a/D 0.075 >= 95 % at every level",
        "agrees" if ok75 else "differs",
        f"The a/D = 0.075 crack is a {_loss_pct(0.075):.2f} % stiffness loss of k7, a/D = 0.05 "
        f"{_loss_pct(0.05):.2f} %. Issue goal: a/D >= 0.075 detected in >= 95 %."))
    from rotorlab.diagnosis.crack_study import COMPARE_DEPTHS, run_switching_comparison

    with stage("diagnosis: negative feedback instead of switching", _log):
        neg = run_switching_comparison(cache_dir, quick=quick, workers=2)
    pairs = [(d, k, dr[f"{d:g}"][k]["rate"], v["rate"]) for d in COMPARE_DEPTHS
             for k, v in neg["detection"][f"{d:g}"].items()]
    rows.append(ValidationRow(
        "Sections 3.6-3.7", "detection rate of small cracks with switching vs negative feedback "
        "(each with its own detector, same recipe and nominal threshold rank; ball bearing; "
        f"{n['cracked']} / {neg['sizes']['cracked']} fresh rotors)",
        "switching makes the small crack visible", "; ".join(
            f"a/D {d:g} at {k} dB: {100 * a:.0f} % vs {100 * b:.0f} %" for d, k, a, b in pairs),
        "switching higher", "agrees" if all(a >= b for *_, a, b in pairs)
        and any(a > b for *_, a, b in pairs) else "differs",
        "With the crossing line ratios switching shows no advantage here. The negative-feedback "
        f"detector ({neg['sizes']['calibration']} calibration rotors, threshold "
        f"{neg['threshold']:.2f} z against {det.threshold_:.2f} for switching) has no "
        "fresh false-alarm test, so the rates compare at the same nominal rank only. The "
        "reversed loop lowers the damping of the disk-1 mode for healthy rotors too; the "
        "actuator at disk 1 cannot reach the disk-2 mode of the tuned DMSDM (k4 at its lower "
        "bound)."))
    return {"switching_vs_negative": {"negative_feedback": neg, "switching": {
                f"{d:g}": dr[f"{d:g}"] for d in COMPARE_DEPTHS}},
            "false_alarms": fa, "false_alarm_random_snr": st["false_alarm_random_snr"],
            "false_alarm_noise_free": st["false_alarm_noise_free"], "detection": dr,
            "limit_of_detection": lod, "sizes": n, "threshold": det.threshold_,
            "detector": det.to_dict()}


def _depth_for_loss(loss: float) -> float:
    """Depth a/D of the bundled k7 crack whose stiffness loss across the front is ``loss``."""
    from scipy.optimize import brentq

    return float(brentq(lambda a: _loss_pct(a) / 100 - loss, 0.01, 0.5, xtol=1e-4))


def _loss_pct(depth_ratio: float) -> float:
    """Stiffness loss across the front (%) of the bundled k7 crack of depth ``depth_ratio``."""
    from rotorlab.core.spec import read_toml
    from rotorlab.data import path
    from rotorlab.rotor.crack import BreathingCrackSpec

    table = read_toml(path("chapter3_runup.toml"))["crack"]
    return 100 * BreathingCrackSpec.from_dict({**table, "depth_ratio": depth_ratio}
                                              ).loss_ratios()[0]


def _appendix_part(rows, report, outdir: Path, quick: bool):
    import matplotlib.pyplot as plt

    from rotorlab.diagnosis.steady import (
        ahe_excitation,
        amplitude_spectrum,
        compare_lines,
        find_combination_lines,
        multisine_excitation,
        steady_response,
    )

    tests = {"A.1 (no excitation, 27 Hz)": (27.0, None, [27.0], ()),
             "A.2 (AHE 18 Hz)": (27.0, ahe_excitation(18.0), [27.0, 18.0], (18.0,)),
             "A.3 (AHE 45 Hz)": (27.0, ahe_excitation(45.0), [27.0, 45.0], (45.0,)),
             "A.3 (AHE 72 Hz)": (27.0, ahe_excitation(72.0), [27.0, 72.0], (72.0,)),
             "A.4 (MSE 3/15/27/39 Hz)": (27.0, multisine_excitation([3, 15, 27, 39],
                                                                    [0, 90, 180, 270]),
                                         [27.0, 3.0, 15.0, 39.0], (3.0, 15.0, 27.0, 39.0)),
             "A.4 (MSE 2/6/14/22/30 Hz)": (30.0, multisine_excitation([2, 6, 14, 22, 30],
                                                                      [0, 90, 180, 270, 360]),
                                           [30.0, 2.0, 6.0, 14.0, 22.0],
                                           (2.0, 6.0, 14.0, 22.0, 30.0))}
    if quick:
        tests = dict(list(tests.items())[:2])
    configs = [(False, False), (True, False), (False, True), (True, True)]
    out = {}
    table = []
    for name, (spin, exc, bases, inputs) in tests.items():
        fig, axes = plt.subplots(2, 2, figsize=(11, 6), sharex=True)
        for ax, (bb, rigid) in zip(axes.ravel(), configs, strict=True):
            spectra = {}
            for depth in (0.0, 0.4):
                _, x = steady_response(spin, exc, depth_ratio=depth, ball_bearing=bb,
                                       rigid_supports=rigid, settle_s=3.0 if quick else 4.0,
                                       record_s=2.0)
                f, a = amplitude_spectrum(x, 1000.0)
                lines = find_combination_lines(
                    f, a, bases, inputs_hz=inputs, max_order=(6, 4) if len(bases) == 2 else (4, 2),
                    max_total=8 if len(bases) == 2 else 4, min_rel_db=-300.0, fmax_hz=150.0,
                    snr_db=LINE_SNR_DB)
                spectra[depth] = (a, lines)
                ax.semilogy(f, np.maximum(a, 1e-14), lw=0.6, label=f"crack {depth:.0%}")
            cmp = compare_lines(f, spectra[0.0][0], spectra[0.4][0], spectra[0.0][1],
                                spectra[0.4][1])
            key = f"{'BB' if bb else 'LB'}, {'rigid' if rigid else 'flexible'}"
            # harmonics "generated": nX lines above 1 % (-40 dB) of the 1X line
            i1 = int(np.argmin(np.abs(f - spin)))
            nx = [[k for k in range(1, 7) if spectra[d][0][int(np.argmin(np.abs(f - k * spin)))]
                   >= 0.01 * spectra[d][0][i1]] for d in (0.0, 0.4)]
            comb = [sorted(ln.frequency_hz for ln in spectra[d][1]
                           if ln.kind in ("combination", "unmatched")) for d in (0.0, 0.4)]
            latt = [sorted(ln.frequency_hz for ln in spectra[d][1] if ln.kind == "combination")
                    for d in (0.0, 0.4)]
            lvl = [{f"{ln.frequency_hz:g}": 20 * math.log10(ln.amplitude / spectra[d][0].max())
                    for ln in spectra[d][1] if ln.kind in ("combination", "unmatched")}
                   for d in (0.0, 0.4)]
            # amplitude difference over every line of either spectrum (inputs excluded)
            allf = sorted({ln.frequency_hz for d in (0.0, 0.4) for ln in spectra[d][1]
                           if ln.kind != "input"})
            idx = [int(np.argmin(np.abs(f - v))) for v in allf]
            dall = 20 * np.log10((spectra[0.4][0][idx] + 1e-30) / (spectra[0.0][0][idx] + 1e-30))
            out.setdefault(name, {})[key] = {
                "nX_healthy": nx[0], "nX_cracked": nx[1], "other_lines_healthy_hz": comb[0],
                "other_lines_cracked_hz": comb[1], "combination_lines_healthy_hz": latt[0],
                "combination_lines_cracked_hz": latt[1], "line_level_db_healthy": lvl[0],
                "line_level_db_cracked": lvl[1], "max_abs_delta_db_other": cmp["max_abs_delta_db"],
                "max_abs_delta_db_all": float(np.max(np.abs(dall))) if dall.size else 0.0,
                "median_abs_delta_db_all": float(np.median(np.abs(dall))) if dall.size else 0.0}
            table.append({"test": name, "bearing, supports": key,
                          "nX healthy / 40 %": f"{nx[0]} / {nx[1]}",
                          "other lines healthy (Hz)": ", ".join(f"{v:g}" for v in comb[0]),
                          "other lines 40 % (Hz)": ", ".join(f"{v:g}" for v in comb[1]),
                          "max |dA| all lines (dB)":
                              f"{out[name][key]['max_abs_delta_db_all']:.1f}"})
            ax.set_title(f"{name}: {key}", fontsize=8)
            if ax.get_subplotspec().is_last_row():
                ax.set_xlabel("frequency (Hz)")
            ax.set_ylabel("amplitude (m)")
            ax.set_xlim(0, 150)
            ax.legend(fontsize=6)
        fig.tight_layout()
        report.figure(fig, f"Appendix {name}: vertical response spectrum at disk 1, healthy vs "
                      "40 % crack.", save_to=outdir / f"appendix_{name.split()[0]}_"
                      f"{len(out)}.png", interactive=True)
        plt.close(fig)
    report.section("Appendix A: lines found", f"Peaks {LINE_SNR_DB:g} dB above the local "
                   "noise floor (running median of the spectrum over +-25 bins; in these "
                   "noise-free simulations the solver's floor, about 130 dB below the 1X line) "
                   "with no cut relative to the largest line (a -60 dB cut relative to the "
                   "excitation's own response dropped the crack's lines), matched to r X + s "
                   "Omega2 (AHE) or to second-order intermodulation of the tones (MSE). "
                   "'unmatched' lines (e.g. the ball-pass lines of the ball bearing) are listed "
                   "with the others; the JSON summary has each line's level below the largest.")
    report.table(table)
    # Rows: the thesis's statements.
    a1 = out["A.1 (no excitation, 27 Hz)"]
    ours_a1 = [a1["LB, flexible"]["nX_cracked"], a1["LB, rigid"]["nX_cracked"],
               a1["BB, flexible"]["nX_healthy"], a1["BB, rigid"]["nX_cracked"]]
    th_a1 = thesis_value("chapter3.appendix_a1_harmonics")
    rows.append(ValidationRow(
        "Figure A.1", "harmonics nX at 27 Hz spin, 40 % crack: LB flexible; LB rigid; "
        "BB healthy flexible; BB 40 % rigid", "1-2X; 1-4X; 1-2X; 1-3X",
        "; ".join(str(v) for v in ours_a1), "same harmonic lists",
        "agrees" if ours_a1 == th_a1 else "differs", "Counted above 1 % (-40 dB) of the 1X "
        "amplitude (a noise-free simulation has no floor); the thesis's dynamic range is "
        "unknown."))
    a2 = out["A.2 (AHE 18 Hz)"]
    # the thesis's lists (lattice frequencies besides inputs and nX) per configuration:
    # (healthy, 40 %); None = not stated
    rigid = thesis_value("chapter3.appendix_a2_bb_rigid_hz")
    th_a2 = {"LB, flexible": (None, thesis_value("chapter3.appendix_a2_lb_flexible_cracked_hz")),
             "BB, flexible": (thesis_value("chapter3.appendix_a2_bb_flexible_healthy_hz"), None),
             "BB, rigid": (rigid, rigid)}
    for key in ("LB, flexible", "BB, flexible", "BB, rigid"):
        if key in a2:
            v = a2[key]
            th_h, th_c = th_a2[key]
            same = ((th_h is None or v["combination_lines_healthy_hz"] == th_h)
                    and (th_c is None or v["combination_lines_cracked_hz"] == th_c))
            lv = {**v["line_level_db_healthy"], **v["line_level_db_cracked"]}
            unm = [sorted(set(v[f"other_lines_{h}_hz"]) - set(v[f"combination_lines_{h}_hz"]))
                   for h in ("healthy", "cracked")]
            rows.append(ValidationRow(
                "Figure A.2", f"AHE 18 Hz, {key}: combination lines r X + s Omega2 besides "
                "inputs and nX, healthy; 40 % (Hz)",
                f"{th_h if th_h is not None else 'not stated'}; "
                f"{th_c if th_c is not None else 'not stated (marginal difference)'}",
                f"{v['combination_lines_healthy_hz']}; {v['combination_lines_cracked_hz']}"
                + (f" (unmatched lines too: healthy {unm[0]}, 40 % {unm[1]})"
                   if key.startswith("BB") else ""),
                "same lists", "agrees" if same else "differs",
                f"Lines {LINE_SNR_DB:g} dB above the local floor, at "
                + (f"{min(lv.values()):.0f} to {max(lv.values()):.0f} dB" if lv else "-")
                + " below the largest line: a sensor needs that dynamic range to see them."))
    lb = [v["LB, flexible"]["max_abs_delta_db_all"] for v in out.values()]
    bb = [v["BB, flexible"]["max_abs_delta_db_all"] for v in out.values()]
    bbm = [v["BB, flexible"]["median_abs_delta_db_all"] for v in out.values()]
    lbm = [v["LB, flexible"]["median_abs_delta_db_all"] for v in out.values()]
    rows.append(ValidationRow(
        "Appendix A conclusion", "amplitude change healthy -> 40 % crack over all lines, "
        "flexible supports, median |dA| (dB) per test: LB; BB",
        "little difference healthy vs 40 % crack with ball bearings",
        f"LB {', '.join(f'{v:.1f}' for v in lbm)}; BB {', '.join(f'{v:.1f}' for v in bbm)} "
        f"(max: LB {max(lb):.1f}, BB {max(bb):.1f})", "BB < LB", "agrees"
        if np.median(bbm) < np.median(lbm) else "differs",
        "Our crack changes the ball-bearing spectra by a few dB where the linear-bearing rotor "
        "shows new lines tens of dB above the floor: the bearing's own harmonics and "
        "combination lines mask the crack's."))
    return out


def run(outdir: str | Path, *, quick: bool = False, cache_dir: str | Path | None = None
        ) -> CaseOutput:
    """Run the diagnosis case study, writing figures into ``outdir``.

    Parameters
    ----------
    outdir : path
        Directory for the figures (created).
    quick : bool
        Small detector study (10 / 10 / 4 rotors), two Appendix-A tests.
    cache_dir : path, optional
        Where the simulated run-ups of the detector study are cached (default
        ``outdir/../cache/crack_runs``, i.e. ``OUT/cache/crack_runs`` under ``rotorlab
        reproduce --out OUT``: kept when the chapter is recomputed, reused when present).
    """
    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    cache = Path(cache_dir) if cache_dir is not None else outdir.parent / "cache" / "crack_runs"
    rows: list[ValidationRow] = []
    report = Report("Crack diagnosis of the chapter-3 rotor (sections 3.4-3.8, Appendix A)")
    report.section("Regions and controller")
    with stage("diagnosis: regions and controller", _log):
        reg = _regions_part(rows, report)
    report.section("Run-up responses and spectrograms (Figures 3.10-3.16)")
    with stage("diagnosis: run-up figures 3.10-3.16", _log):
        figs = _figures_part(rows, report, outdir, quick)
    with stage("diagnosis: detection rates", _log):
        det = _detection_part(rows, report, outdir, quick, cache)
    report.section("Appendix A: auxiliary harmonic and multi-sine excitation")
    with stage("diagnosis: Appendix A excitation tests", _log):
        app = _appendix_part(rows, report, outdir, quick)
    report.section("Validation table")
    report.table([r.__dict__ for r in rows])
    return CaseOutput("diagnosis", rows, report, {"regions": reg, "figures": figs,
                                                  "detection": det, "appendix_a": app})
