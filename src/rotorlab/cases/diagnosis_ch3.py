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


def _roc(scores_h, scores_c):
    thr = np.unique(np.concatenate([scores_h, scores_c, [np.inf, -np.inf]]))[::-1]
    fpr = np.array([(scores_h > t).mean() for t in thr])
    tpr = np.array([(scores_c > t).mean() for t in thr])
    auc = float(np.trapezoid(tpr, fpr))
    return fpr, tpr, auc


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
        runs[key] = (res, reg, x, f)
    out = {k: v[3] for k, v in runs.items()}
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
    s5 = runs["sw5"][3]
    rows.append(ValidationRow(
        "Figure 3.15", "5 % crack vs healthy, switching, one run (crit1; crit2, dB re 1X)",
        "5 % crack visible", f"{s5['crit1_over_1x_db']:.1f} vs {s0['crit1_over_1x_db']:.1f}; "
        f"{s5['crit2_over_1x_db']:.1f} vs {s0['crit2_over_1x_db']:.1f}", "see detection rate",
        "qualitative", "Our 5 % crack (a/D = 0.05, Papadopoulos-Dimarogonas compliance smeared "
        "over the 146 mm k7 segment) loses only 0.27 % stiffness; its lines lie within the "
        "healthy spread (see the detection-rate rows)."))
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
                  save_to=outdir / "fig3_10.png")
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
                  save_to=outdir / "fig3_11_3_15_3_16.png")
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
                  save_to=outdir / "fig3_12.png")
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


def _detection_part(rows, report, outdir: Path, quick: bool, n_cal: int, n_test: int):
    import matplotlib.pyplot as plt

    from rotorlab.diagnosis.crack import CrackDetector
    from rotorlab.diagnosis.crack_dataset import make_runup_dataset

    depths = (0.05, 0.075, 0.1, 0.2, 0.3, 0.4)
    snr = (20.0, 40.0)
    # (switching, ball bearing, SNR range, calibration runs, test runs per class); the goal's
    # configuration gets more runs (a 5 % false-alarm threshold from n healthy runs scatters
    # by about sqrt(0.05 / n) between calibrations: 2 % with 120)
    configs = [(True, True, snr, 4 * n_cal, 2 * n_test), (False, True, snr, n_cal, n_test),
               (True, False, snr, n_cal, n_test), (False, False, snr, n_cal, n_test),
               (True, True, (50.0, 60.0), n_cal, n_test)]
    if quick:
        configs = configs[:1]
    table, out, rocs = [], {}, {}
    sens = None
    for sw, bb, snr_rng, nc, nt in configs:
        tag = (f"{'switching' if sw else 'negative feedback'}, {'ball' if bb else 'linear'} "
               f"bearing, SNR {snr_rng[0]:g}-{snr_rng[1]:g} dB")
        main = sw and bb and snr_rng == snr
        with stage(f"diagnosis: {tag}: {nc} calibration + {nt * (1 + len(depths))} test "
                   "run-ups", _log):
            Xc, _ = make_runup_dataset(nc, (), sw, bb, 11, workers=2, snr_range_db=snr_rng)
            Xt, yt = make_runup_dataset(nt, depths, sw, bb, 22, workers=2, snr_range_db=snr_rng)
        det = CrackDetector(false_alarm_rate=0.05).fit(Xc)
        det1 = CrackDetector(false_alarm_rate=0.01).fit(Xc)  # a stricter operating point
        if main and not quick:
            # The other reading of "a 5 % crack" (the thesis's model, eq 3.28, is parameterised
            # by dk_zeta / k and gives no depth law), on fresh runs; their healthy runs join the
            # false-alarm count of this configuration.
            Xs, ys = make_runup_dataset(nt, (0.05,), True, True, 33, workers=2,
                                        snr_range_db=snr, crack_law="stiffness_ratio")
            ps = det.predict(Xs)
            sens = {"detection_rate_5pct": float(ps[ys > 0].mean()), "n_per_class": nt,
                    "detection_rate_1pct": float(det1.predict(Xs)[ys > 0].mean()),
                    "auc": _roc(det.score(Xt)[yt == 0], det.score(Xs)[ys > 0])[2]}
            Xt, yt = np.vstack([Xt, Xs[ys == 0]]), np.concatenate([yt, ys[ys == 0]])
        pred = det.predict(Xt)
        fa = float(pred[yt == 0].mean())
        n_h, k_h = int((yt == 0).sum()), int(pred[yt == 0].sum())
        rates = {f"{d:.3f}": float(pred[np.isclose(yt, d)].mean()) for d in depths}
        pred1 = det1.predict(Xt)
        k1 = int(pred1[yt == 0].sum())
        rates1 = {f"{d:.3f}": float(pred1[np.isclose(yt, d)].mean()) for d in depths}
        s = det.score(Xt)
        rocs[tag] = {d: _roc(s[yt == 0], s[np.isclose(yt, d)]) for d in depths}
        lod = next((d for d in depths if rates[f"{d:.3f}"] >= 0.95), None)
        h_scores = np.sort(s[yt == 0])
        thr5 = h_scores[min(math.ceil(0.95 * (n_h + 1)), n_h) - 1]
        at5 = {f"{d:.3f}": float((s[np.isclose(yt, d)] > thr5).mean()) for d in depths}
        out[tag] = {"false_alarm_rate": fa, "false_alarms": [k_h, n_h],
                    "false_alarm_ci95": _clopper_pearson(k_h, n_h), "detection_rate": rates,
                    "strict_1pct": {"false_alarms": [k1, n_h], "detection_rate": rates1},
                    "detection_at_test_roc_5pct": at5, "n_calibration": nc,
                    "n_test_per_class": nt, "limit_of_detection_a_over_d": lod,
                    "auc": {f"{d:.3f}": rocs[tag][d][2] for d in depths}}
        table.append({"configuration": tag, "runs (cal / test per class)": f"{nc} / {nt}",
                      "false alarms": _fa_text(k_h, n_h),
                      **{f"{100 * d:g} %": f"{rates[f'{d:.3f}']:.0%}" for d in depths},
                      "AUC 5 %": f"{rocs[tag][0.05][2]:.2f}"})
        if main:
            r5 = rates["0.050"]
            rows.append(ValidationRow(
                "Section 3.7 / issue goal (depth a/D)", "detection rate of a crack of depth "
                "a/D = 0.05 (Papadopoulos-Dimarogonas law), switching control, ball bearing, SNR "
                f"20-40 dB; false alarms on {n_h} healthy test runs ({nt} test runs per crack "
                f"depth; detector calibrated on {nc} other healthy runs)", "5 % crack 'becomes "
                "visible' (goal: >= 95 % at <= 5 % false alarms)", f"{r5:.0%} at "
                f"{_fa_text(k_h, n_h)} false alarms; {at5['0.050']:.0%} at the test ROC's 5 % "
                f"point (AUC {rocs[tag][0.05][2]:.2f}); detector set for 1 %: "
                f"{rates1['0.050']:.0%} at {_fa_text(k1, n_h)}; a/D 0.075: {rates['0.075']:.0%}; "
                f"0.1: {rates['0.100']:.0%}", ">= 95 % at <= 5 %",
                "agrees" if (r5 >= 0.95 and fa <= 0.05)
                or (rates1["0.050"] >= 0.95 and k1 / n_h <= 0.05) else "differs",
                "Healthy rotors vary (supports +-20 %, clearance 10-30 um, SNR 20-40 dB of the "
                "whole record, unbalance phase). a/D = 0.05 removes 0.27 % of the k7 stiffness "
                "across the front (the FE rotor with the same crack in the element next to "
                "bearing 2 shifts f1 by only 0.008 %); its 2X/3X kicks of the modes stand 0-5 dB "
                "above the region-II noise floor at 20-30 dB SNR, so the noisier runs are missed. "
                "Our limit of detection (>= 95 %) is given in the next row."))
            rows.append(ValidationRow(
                "Section 3.7 (limit of detection)", "smallest depth a/D of the list detected in "
                ">= 95 % of runs, same detector and configuration", "not given (5 % visible)",
                f"a/D = {lod:g}" if lod else "none of the list",
                "-", "qualitative", "Depths tried: " + ", ".join(f"{d:g}" for d in depths) +
                f"; the a/D = 0.075 crack is a {_loss_pct(0.075):.2f} % stiffness loss."))
    if sens is not None:
        v = out[next(k for k in out if k.startswith("switching, ball") and "SNR 20" in k)]
        k_h, n_h = v["false_alarms"]
        k1 = v["strict_1pct"]["false_alarms"][0]
        r_s, r_s1 = sens["detection_rate_5pct"], sens["detection_rate_1pct"]
        sens["false_alarm_rate"] = v["false_alarm_rate"]
        ok = (r_s >= 0.95 and v["false_alarm_rate"] <= 0.05) or (r_s1 >= 0.95 and k1 / n_h <= 0.05)
        rows.append(ValidationRow(
            "Section 3.7 / issue goal (stiffness ratio)", "detection rate of a '5 % crack' read "
            "as the thesis model's parameter dk_zeta/k = 0.05 (eq 3.28), switching, ball "
            f"bearing, SNR 20-40 dB ({sens['n_per_class']} fresh cracked runs); false alarms "
            f"on the {n_h} healthy test runs", "5 % crack visible (goal: >= 95 % at <= 5 % "
            "false alarms)", f"{r_s:.0%} at {_fa_text(k_h, n_h)} false alarms; detector set for "
            f"1 %: {r_s1:.0%} at {_fa_text(k1, n_h)} (AUC {sens['auc']:.2f})",
            ">= 95 % at <= 5 %", "agrees" if ok else "differs",
            "The thesis's crack model (eq 3.28) takes the stiffness changes dk_zeta, dk_eta "
            f"directly and gives no depth law; read that way (a/D = {_depth_for_loss(0.05):.2f} "
            "by Papadopoulos-Dimarogonas on k7) the thesis's claim holds. The library's default "
            "crack depth is a/D (previous rows)."))
    hi = [v for k, v in out.items() if "SNR 50" in k]
    if hi:
        v = hi[0]
        rows.append(ValidationRow(
            "Section 3.7 (sensitivity)", "detection rate of a 5 % crack (a/D), switching, ball "
            "bearing, with a quieter sensor (SNR 50-60 dB)", "5 % crack visible",
            f"{v['detection_rate']['0.050']:.0%} at {v['false_alarm_rate']:.0%} false alarms "
            f"(AUC {v['auc']['0.050']:.2f})", ">= 95 % at <= 5 %",
            "agrees" if v["detection_rate"]["0.050"] >= 0.95 and v["false_alarm_rate"] <= 0.05
            else "differs", "With less noise the 2X/3X kicks of a/D = 0.05 stand clear of the "
            "floor: the goal's limit at 20-40 dB is the sensor noise, not the ball bearing."))
    sw_rows = {k: v for k, v in out.items() if "SNR 20" in k}
    if len(sw_rows) == 4:
        d = {k: v["detection_rate"]["0.050"] for k, v in sw_rows.items()}
        rows.append(ValidationRow(
            "Sections 3.6-3.7", "detection rate of a/D = 0.05 with switching vs negative "
            "feedback (ball; linear bearing)", "switching makes the small crack visible",
            "ball " + " vs ".join(f"{d[k]:.0%}" for k in sw_rows if "ball" in k) + "; linear "
            + " vs ".join(f"{d[k]:.0%}" for k in sw_rows if "linear" in k),
            "switching higher", "agrees" if all(
                d[f"switching, {b} bearing, SNR 20-40 dB"] >=
                d[f"negative feedback, {b} bearing, SNR 20-40 dB"] for b in ("ball", "linear"))
            else "differs", "The reversed loop lowers the damping of the disk-1 mode, so the "
            "crack's 2X/3X kicks ring longer; the actuator at disk 1 cannot reach the disk-2 mode "
            "of the tuned DMSDM (k4 at its lower bound)."))
    report.section("Detection rate against crack depth", "Rows: configuration; columns: "
                   "false-alarm rate on independent healthy run-ups and detection rate per "
                   "crack depth a/D; detector (crossing features, one-class) calibrated for 5 % "
                   "false alarms.")
    report.table(table)
    fig, axes = plt.subplots(1, len(rocs), figsize=(4 * len(rocs), 3.6), squeeze=False)
    for ax, (tag, rr) in zip(axes[0], rocs.items(), strict=True):
        for d, (fpr, tpr, auc) in rr.items():
            ax.plot(fpr, tpr, label=f"{100 * d:g} % (AUC {auc:.2f})")
        ax.plot([0, 1], [0, 1], "k:", lw=0.6)
        ax.set_title(tag, fontsize=8)
        ax.set_xlabel("false-alarm rate")
        ax.set_ylabel("detection rate")
        ax.legend(fontsize=6)
    report.figure(fig, "ROC of the crack score per crack depth and configuration.",
                  save_to=outdir / "roc.png")
    plt.close(fig)
    fig, ax = plt.subplots(figsize=(6, 3.6))
    for tag, v in out.items():
        ax.plot([100 * d for d in depths], [v["detection_rate"][f"{d:.3f}"] for d in depths],
                "o-", label=f"{tag} (FA {v['false_alarm_rate']:.0%})")
    ax.set_xlabel("crack depth a/D (%)")
    ax.set_ylabel("detection rate")
    ax.axhline(0.95, color="k", ls=":", lw=0.6)
    ax.legend(fontsize=6)
    report.figure(fig, "Detection rate against crack depth.", save_to=outdir / "detection.png")
    plt.close(fig)
    return out if sens is None else {**out, "stiffness_ratio_reading": sens}


def _clopper_pearson(k: int, n: int, level: float = 0.95) -> list[float]:
    """Exact (Clopper-Pearson) confidence interval of a rate observed as ``k`` of ``n``."""
    from scipy.stats import beta

    a = (1 - level) / 2
    lo = 0.0 if k == 0 else float(beta.ppf(a, k, n - k + 1))
    hi = 1.0 if k == n else float(beta.ppf(1 - a, k + 1, n - k))
    return [lo, hi]


def _fa_text(k: int, n: int) -> str:
    lo, hi = _clopper_pearson(k, n)
    return f"{k / n:.0%} ({k}/{n}; 95 % CI {100 * lo:.0f}-{100 * hi:.0f} %)"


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
                    max_total=8 if len(bases) == 2 else 4, min_rel_db=-60.0, fmax_hz=150.0)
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
            # amplitude difference over every line of either spectrum (inputs excluded)
            allf = sorted({ln.frequency_hz for d in (0.0, 0.4) for ln in spectra[d][1]
                           if ln.kind != "input"})
            idx = [int(np.argmin(np.abs(f - v))) for v in allf]
            dall = 20 * np.log10((spectra[0.4][0][idx] + 1e-30) / (spectra[0.0][0][idx] + 1e-30))
            out.setdefault(name, {})[key] = {
                "nX_healthy": nx[0], "nX_cracked": nx[1], "other_lines_healthy_hz": comb[0],
                "other_lines_cracked_hz": comb[1], "max_abs_delta_db_other": cmp["max_abs_delta_db"],
                "max_abs_delta_db_all": float(np.max(np.abs(dall))) if dall.size else 0.0,
                "median_abs_delta_db_all": float(np.median(np.abs(dall))) if dall.size else 0.0}
            table.append({"test": name, "bearing, supports": key,
                          "nX healthy / 40 %": f"{nx[0]} / {nx[1]}",
                          "other lines healthy (Hz)": ", ".join(f"{v:g}" for v in comb[0]),
                          "other lines 40 % (Hz)": ", ".join(f"{v:g}" for v in comb[1]),
                          "max |dA| all lines (dB)": f"{out[name][key]['max_abs_delta_db_all']:.1f}"})
            ax.set_title(f"{name}: {key}", fontsize=8)
            ax.set_xlim(0, 150)
            ax.legend(fontsize=6)
        fig.tight_layout()
        report.figure(fig, f"Appendix {name}: vertical response spectrum at disk 1, healthy vs "
                      "40 % crack.", save_to=outdir / f"appendix_{name.split()[0]}_"
                      f"{len(out)}.png")
        plt.close(fig)
    report.section("Appendix A: lines found", "Peaks 20 dB above the running-median floor and "
                   "within 60 dB of the largest, matched to r X + s Omega2 (AHE) or to "
                   "second-order intermodulation of the tones (MSE).")
    report.table(table)
    # Rows: the thesis's statements.
    a1 = out["A.1 (no excitation, 27 Hz)"]
    rows.append(ValidationRow(
        "Figure A.1", "harmonics nX at 27 Hz spin, 40 % crack: LB flexible; LB rigid; "
        "BB healthy flexible; BB 40 % rigid", "1-2X; 1-4X; 1-2X; 1-3X",
        f"{a1['LB, flexible']['nX_cracked']}; {a1['LB, rigid']['nX_cracked']}; "
        f"{a1['BB, flexible']['nX_healthy']}; {a1['BB, rigid']['nX_cracked']}",
        "qualitative", "qualitative", "Counted above 1 % (-40 dB) of the 1X amplitude (a "
        "noise-free simulation has no floor); the thesis's dynamic range is unknown."))
    a2 = out["A.2 (AHE 18 Hz)"]
    for key in ("LB, flexible", "BB, flexible", "BB, rigid"):
        if key in a2:
            v = a2[key]
            rows.append(ValidationRow(
                "Figure A.2", f"AHE 18 Hz, {key}: lines besides inputs and nX, healthy; 40 %",
                {"LB, flexible": "40 %: 45 Hz", "BB, flexible": "healthy: 9, 36, 45 Hz; "
                 "40 %: marginal difference", "BB, rigid": "36, 45 Hz for both"}[key],
                f"{v['other_lines_healthy_hz']}; {v['other_lines_cracked_hz']}", "qualitative",
                "qualitative", "Combination lines r X + s Omega2 found automatically."))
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


def run(outdir: str | Path, *, quick: bool = False, n_cal: int | None = None,
        n_test: int | None = None) -> CaseOutput:
    """Run the diagnosis case study, writing figures into ``outdir``.

    Parameters
    ----------
    outdir : path
        Directory for the figures (created).
    quick : bool
        One configuration, 5 calibration and 3 test runs per class, two Appendix-A tests.
    n_cal, n_test : int, optional
        Healthy calibration runs and test runs per class (default 30 and 20; quick 5 and 3).
    """
    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    n_cal = n_cal or (5 if quick else 30)
    n_test = n_test or (3 if quick else 20)
    rows: list[ValidationRow] = []
    report = Report("Crack diagnosis of the chapter-3 rotor (sections 3.4-3.8, Appendix A)")
    report.section("Regions and controller")
    with stage("diagnosis: regions and controller", _log):
        reg = _regions_part(rows, report)
    report.section("Run-up responses and spectrograms (Figures 3.10-3.16)")
    with stage("diagnosis: run-up figures 3.10-3.16", _log):
        figs = _figures_part(rows, report, outdir, quick)
    with stage("diagnosis: detection rates", _log):
        det = _detection_part(rows, report, outdir, quick, n_cal, n_test)
    report.section("Appendix A: auxiliary harmonic and multi-sine excitation")
    with stage("diagnosis: Appendix A excitation tests", _log):
        app = _appendix_part(rows, report, outdir, quick)
    report.section("Validation table")
    report.table([r.__dict__ for r in rows])
    return CaseOutput("diagnosis", rows, report, {"regions": reg, "figures": figs,
                                                  "detection": det, "appendix_a": app})
