"""Chapter 9 of the thesis: milling chatter in the time domain, indicators, CNN, speed regulation.

Reproduces the time-domain claims of chapter 9 (sections 9.3.4-9.7) on the validation case
(:class:`~rotorlab.machining.spec.MillingSpec` defaults: one effective flute, up-milling,
a/D 0.237, Kn 2.1e8, Kt 5.6e8 N/m^2, 146 Hz, zeta 0.003, 2.6 kg, feed 0.1 mm/rev):

- the 4 mm depth points of Figure 9.8 (2075 / 2125 / 2200 / 2225 rpm): Floquet class,
  simulated verdict and amplitude (:mod:`rotorlab.machining.milling_sim`, fly-over model);
- the chatter type at 3300 / 3650 rpm (Figures 9.4-9.6), with the two equal modes of eq 9.1
  and with a feed-direction-only flexure (the experiments of Insperger et al. 2003);
- chatter frequencies from simulation against eq 9.20 / 9.21 (Floquet multipliers);
- HHT instantaneous frequency, STFT and tool-locus indicators (:mod:`rotorlab.signal.indicators`);
- chatter detection evaluated honestly (:mod:`rotorlab.ml.evaluation`): labels are the classes
  the clean simulated signals show (stable / period two / quasi-periodic) next to the Floquet
  types; speed-blocked and depth-blocked folds of the 12 x 20 grid and an independent set (other
  seeds, structure jittered +-5 %), 20 dB SNR; one-feature thresholds and features + gradient
  boosting beside the CNNs (tool locus, STFT; optional torch), Wilson 95 % intervals;
- a streaming monitor with a saved model (:mod:`rotorlab.ml.model`): latency after depth steps;
- spindle-speed regulation inside one simulation (:func:`rotorlab.machining.speed_regulation.
  regulate_closed_loop`).

Thesis values appear only in the "thesis" column of the table.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from rotorlab.cases.base import CaseOutput, ValidationRow, thesis_value
from rotorlab.report import Report

__all__ = ["run"]

#: Thesis reference claims (sections 9.3-9.7), read from thesis_figures.toml -- "thesis" column only.
_T = thesis_value("chapter9")
THESIS_4MM = {float(n): (st, (f"about {_T['amplitude_4mm_um'][n]:.0f} um" if n in _T["amplitude_4mm_um"]
                              else "minimum amplitude")) for n, st in _T["states_4mm"].items()}
THESIS_HHT_BAND = tuple(_T["hht_band_2125_hz"])
THESIS_HHT_2125 = f"{THESIS_HHT_BAND[0]:.0f}-{THESIS_HHT_BAND[1]:.0f} Hz"
THESIS_CNN = {"stft": f"{_T['cnn_stft_accuracy_percent']:g} % overall (Table 9.1)",
              "locus": f"{_T['cnn_locus_accuracy_percent']:g} % (Table 9.2; abstract: up to "
                       f"{_T['cnn_best_accuracy_percent']:g} %)"}
THESIS_TRAINING = f"{_T['cnn_training_minutes'][0]:g}-{_T['cnn_training_minutes'][1]:g} min (MATLAB, i7 laptop)"
HHT_SPEEDS = (1950.0, 2075.0, 2125.0, 2200.0, 2225.0, 2300.0, 2400.0, 2500.0)
LOCUS_SPEEDS = (2075.0, 2125.0, 2175.0, 2225.0)
NAMES = {"stable": "stable", "period_doubling": "period doubling", "hopf": "Hopf"}


def _spec(**kw):
    from rotorlab.machining.spec import MillingSpec

    return MillingSpec(**kw)


def _sim(spec, n, w, **kw):
    from rotorlab.machining.milling_sim import simulate_milling

    return simulate_milling(spec, float(n), float(w), **kw)


def _chatter_freq(sim):
    from rotorlab.signal.indicators import dominant_chatter_frequency

    fs = 1.0 / sim.data.attrs["dt_s"]
    return dominant_chatter_frequency(sim.data["x"].values[sim.steady], fs,
                                      1.0 / sim.data.attrs["tooth_period_s"], fmax_hz=1000.0)


# -- sections ------------------------------------------------------------------------------------
def _four_mm(rows, rep, out, summary):
    import matplotlib.pyplot as plt

    from rotorlab.machining.milling_sim import floquet_label

    spec = _spec()
    fig, axes = plt.subplots(2, 2, figsize=(11, 6), sharex=True)
    pts = {}
    for ax, n in zip(axes.ravel(), THESIS_4MM, strict=True):
        sim = _sim(spec, n, 4e-3)
        sim.save(out / f"chapter9_sim_{int(n)}rpm_4mm.nc")
        s = sim.summary()
        lab = floquet_label(spec, n, 4e-3)
        pts[n] = {"label": lab["label"], "modulus": lab["modulus"], "verdict": s["verdict"],
                  "ptp_um": s["peak_to_peak_x_um"], "spread": s["once_per_rev_spread"]}
        sim.plot(ax=ax)
        th_state, th_amp = THESIS_4MM[n]
        ours_chatter = lab["label"] != "stable"
        agree = ours_chatter == (th_state == "chatter") and (s["verdict"] != "stable") == ours_chatter
        rows.append(ValidationRow(
            "Figure 9.7 / 9.8", f"{n:.0f} rpm, 4 mm: state and peak-to-peak x amplitude",
            f"{th_state}, {th_amp}",
            f"Floquet: {NAMES[lab['label']]} (|mu| = {lab['modulus']:.3f}); simulation: "
            f"{NAMES[s['verdict']]}, {s['peak_to_peak_x_um']:.0f} um",
            "same state; amplitude qualitative", "agrees" if agree else "differs",
            "Amplitudes from our fly-over model (chip along the radial direction, eq 9.8-9.13) over "
            "the last second; the thesis does not say how its amplitude is measured." if agree else
            f"Our first lobe crosses 4 mm at about 2190 rpm (|mu| = {lab['modulus']:.3f} at 2200 rpm): "
            "a marginal point, growth over 2 s is small; the thesis's zone 1 ends at 2200 rpm."))
    rep.figure(fig, "Figure 9.8 counterpart: feed-direction displacement at 4 mm depth (fly-over "
               "model) with the once-per-revolution samples.", save_to=out / "chapter9_time_4mm.png", interactive=True)
    plt.close(fig)
    # amplitude is not the chatter criterion (section 9.4): over the HHT speeds
    amp = {}
    for n in HHT_SPEEDS + (2175.0,):
        sim = _sim(spec, n, 4e-3)
        amp[n] = (floquet_label(spec, n, 4e-3)["label"], sim.summary()["peak_to_peak_x_um"])
    st = [a for lab, a in amp.values() if lab == "stable"]
    ch = [a for lab, a in amp.values() if lab != "stable"]
    ok = bool(st and ch and max(st) > min(ch))
    rows.append(ValidationRow(
        "Section 9.4", "largest stable vs smallest chatter amplitude at 4 mm, 1950-2500 rpm (um)",
        f"stable 2200 rpm (~{_T['amplitude_4mm_um']['2200']:.0f} um) far above chatter 2075 rpm "
        f"(~{_T['amplitude_4mm_um']['2075']:.0f} um): amplitude is not the criterion",
        f"stable max {max(st) if st else float('nan'):.0f} um vs chatter min {min(ch) if ch else float('nan'):.0f} um "
        f"({', '.join(f'{n:.0f}: {a:.0f}' for n, (_, a) in sorted(amp.items()))})",
        "qualitative: stable max > chatter min", "agrees" if ok else "differs",
        "The tooth-pass harmonic 4 x 36.5 Hz meets the 146 Hz mode near 2190 rpm: the forced response "
        "inside zone 1 is large (largest at its right end)."
        + ("" if ok else " But 4 mm is 4-15 times the lobe minimum (0.26 mm), so our fly-over chatter "
           "amplitudes are larger still: the thesis's 200 um at 2075 rpm is not reproduced.")))
    summary["four_mm"] = pts
    summary["amplitude_4mm_um"] = {f"{n:.0f}": a for n, (_, a) in amp.items()}


def _types_3300_3650(rows, summary):
    from rotorlab.machining.milling import milling_model
    from rotorlab.machining.milling_sim import floquet_label
    from rotorlab.signal.indicators import nearest_member
    from rotorlab.stability.lobes import lobes

    out = {}
    freq_rows = []
    for name, spec in (("2-DOF (eq 9.1)", _spec()), ("1-DOF feed flexure", _spec(modal_mass_y=1e6))):
        lob = lobes(milling_model(spec), [3300.0, 3650.0], 0.01, n_scan=30)
        res = []
        for n, wc in zip((3300.0, 3650.0), lob.data["min_depth_m"].values, strict=True):
            w = 1.5 * float(wc)
            lab = floquet_label(spec, n, w)
            sim = _sim(spec, n, w)
            s = sim.summary()
            f = _chatter_freq(sim)
            res.append((n, w, lab, s, f))
            freq_rows.append((f"{name}, {n:.0f} rpm, {1e3 * w:.2f} mm", lab, f,
                              nearest_member(f, lab["chatter_frequencies_hz"])))
        out[name] = {f"{n:.0f}": {"depth_mm": 1e3 * w, "floquet": lab["label"], "simulated": s["verdict"],
                                  "period_two_ratio": s["period_two_ratio"]} for n, w, lab, s, _ in res}
        txt = "; ".join(f"{n:.0f} rpm ({1e3 * w:.2f} mm = 1.5 x lobe): Floquet {NAMES[lab['label']]}, "
                        f"simulated {NAMES[s['verdict']]}" for n, w, lab, s, _ in res)
        pd_ok = res[1][2]["label"] == "period_doubling" and res[1][3]["verdict"] == "period_doubling"
        rows.append(ValidationRow(
            "Figures 9.4-9.6", f"chatter type at 3300 / 3650 rpm, {name}",
            "chatter at both; 3650 rpm period doubling (Figure 9.6)", txt, "qualitative",
            "agrees" if pd_ok else "differs",
            "" if pd_ok else "With two equal modes (eq 9.1) the boundary at 3650 rpm is a Hopf one; the "
            "period-doubling island of Insperger et al. (2003) belongs to their single-DOF flexure "
            "(next row)."))
    summary["types_3300_3650"] = out
    return freq_rows


def _frequencies(rows, rep, out, summary, freq_rows):
    import matplotlib.pyplot as plt

    from rotorlab.machining.milling import milling_model
    from rotorlab.machining.milling_sim import floquet_label
    from rotorlab.signal.indicators import nearest_member
    from rotorlab.stability.lobes import lobes

    spec = _spec()
    for n in (2075.0, 2225.0, 2300.0):
        lab = floquet_label(spec, n, 4e-3)
        if lab["label"] != "stable":
            f = _chatter_freq(_sim(spec, n, 4e-3))
            freq_rows.append((f"2-DOF, {n:.0f} rpm, 4 mm", lab, f, nearest_member(f, lab["chatter_frequencies_hz"])))
    near = [r for r in freq_rows if "4 mm" not in r[0]]
    deep = [r for r in freq_rows if "4 mm" in r[0]]
    dev = max(abs(f - g) for _, _, f, g in near)
    rows.append(ValidationRow(
        "Eq 9.20 / 9.21", "simulated chatter frequency vs nearest Floquet family member, 1.5 x lobe depth (Hz)",
        "chatter at +-omega + n 2 pi/tau (Hopf) or pi/tau + n 2 pi/tau (period doubling)",
        "; ".join(f"{lbl}: {f:.1f} vs {g:.1f} ({NAMES[lab['label']]})" for lbl, lab, f, g in near),
        "within 1 Hz (spectral resolution 1 Hz over the last second)", "agrees" if dev <= 1.0 else "differs",
        "Simulated frequency: largest non-tooth-harmonic peak of x over the last second (fly-over model)."))
    ok = all(abs(f - g) < 0.25 * float(lbl.split(", ")[1].split()[0]) / 60.0 for lbl, _, f, g in deep)
    rows.append(ValidationRow(
        "Eq 9.20, Figure 9.9", "simulated chatter frequency at 4 mm (deep in the unstable zone) vs Floquet (Hz)",
        "multiple chatter frequencies of the eq 9.20 family",
        "; ".join(f"{lbl}: {f:.1f} vs {g:.1f}" for lbl, _, f, g in deep),
        "same family member: closer than a quarter of the tooth-passing frequency",
        "agrees" if ok else "differs",
        "The fly-over limit cycle shifts the frequency of the linear (Floquet) solution by a few Hz."))
    summary["chatter_frequencies"] = [{"case": lbl, "simulated_hz": f, "floquet_hz": g} for lbl, _, f, g in freq_rows]
    # Figure 9.9 counterpart: family of the critical multiplier along the lobe, 2200-2500 rpm
    sp = np.linspace(2200, 2500, 61)
    lob = lobes(milling_model(spec), sp, 0.01, n_scan=16)
    fam = lob.chatter_frequencies(k=range(0, 10)).values[:, 0, :]
    fig, ax = plt.subplots(figsize=(7, 4))
    T = lob.data["period_s"].values
    for j in range(fam.shape[1]):
        ax.plot(sp, fam[:, j], "b-", lw=0.8)
        ax.plot(sp, 2 * j / T - fam[:, j], "b--", lw=0.6)  # the -omega branch of eq 9.20
    sims = [(n, _chatter_freq(_sim(spec, n, 4e-3))) for n in np.arange(2225.0, 2501.0, 25.0)]
    ax.plot([n for n, _ in sims], [f for _, f in sims], "ro", label="simulation, 4 mm (fly-over)")
    ax.set_ylim(0, 400)
    ax.set_xlabel("spindle speed (rpm)")
    ax.set_ylabel("chatter frequency (Hz)")
    ax.set_title("Figure 9.9 counterpart: eq 9.20 family at the stability boundary (lines)", fontsize=9)
    ax.legend(fontsize=7)
    rep.figure(fig, "Chatter frequencies versus speed: Floquet families of the boundary multiplier "
               "(solid +omega, dashed -omega branch) and the dominant simulated frequency at 4 mm.",
               save_to=out / "chapter9_chatter_frequencies.png", interactive=True)
    plt.close(fig)


def _indicators(rows, rep, out, summary, quick):
    import matplotlib.pyplot as plt

    from rotorlab.machining.milling_sim import floquet_label
    from rotorlab.signal.indicators import hht, locus_image, stft_image
    from rotorlab.signal.stft import add_noise

    spec = _spec()
    speeds = HHT_SPEEDS[1:5] if quick else HHT_SPEEDS
    fig_h, ax_h = plt.subplots(2, (len(speeds) + 1) // 2, figsize=(13, 5.5), sharey=True)
    fig_s, ax_s = plt.subplots(2, (len(speeds) + 1) // 2, figsize=(13, 5.5), sharey=True)
    ranges = {}
    for k, n in enumerate(speeds):
        sim = _sim(spec, n, 4e-3)
        t, x, _ = sim.sampled(2000.0, start_s=0.6)
        h = hht(x, 2000.0, max_imf=5)
        ranges[n] = h.frequency_range()
        a = ax_h.ravel()[k]
        h.plot(ax=a)
        a.set_ylim(0, 400)
        a.set_title(f"{n:.0f} rpm ({NAMES[floquet_label(spec, n, 4e-3)['label']]})", fontsize=8)
        img = stft_image(x, 2000.0, size=128, fmax_hz=500.0)
        b = ax_s.ravel()[k]
        b.imshow(img, origin="lower", aspect="auto", extent=(0.6, 2.0, 0, 500))
        b.set_title(f"{n:.0f} rpm", fontsize=8)
        b.set_xlabel("time (s)")
    for b in ax_s.reshape(2, -1)[:, 0]:
        b.set_ylabel("frequency (Hz)")
    rep.figure(fig_h, "Figure 9.10 counterpart: HHT instantaneous frequency of the dominant IMF, 4 mm.",
               save_to=out / "chapter9_hht.png", interactive=True)
    rep.figure(fig_s, "Figure 9.12 counterpart: STFT (2 kHz sampling, 0.2 s window, dB), 4 mm.",
               save_to=out / "chapter9_stft.png", interactive=True)
    plt.close(fig_h)
    plt.close(fig_s)
    lo, hi = ranges[2125.0]
    rows.append(ValidationRow(
        "Figure 9.10", "HHT instantaneous frequency at 2125 rpm, 4 mm (stable), 5-95 % range of the dominant IMF",
        THESIS_HHT_2125, f"{lo:.0f}-{hi:.0f} Hz", "overlap with the thesis band",
        "agrees" if lo < THESIS_HHT_BAND[1] and hi > THESIS_HHT_BAND[0] else "differs",
        "Dominant IMF of x sampled at 2 kHz after 0.6 s (PyEMD EMD + Hilbert). Other speeds: "
        + ", ".join(f"{n:.0f}: {a:.0f}-{b:.0f}" for n, (a, b) in ranges.items())))
    summary["hht_range_hz"] = {f"{n:.0f}": list(v) for n, v in ranges.items()}
    # effect of noise on the HHT (Figure 9.11): 2175 rpm (stable) vs 2225 rpm (chatter)
    rng_n = np.random.default_rng(1)
    noise = {}
    for n in (2175.0, 2225.0):
        _, x, _ = _sim(spec, n, 4e-3).sampled(2000.0, start_s=0.6)
        for snr in (None, 20.0):
            xx = x if snr is None else add_noise(x, snr, rng_n)
            noise[(n, snr)] = hht(xx, 2000.0, max_imf=5).frequency_range()
    txt = "; ".join(f"{'clean' if snr is None else '20 dB'} {n:.0f} rpm: {a:.0f}-{b:.0f} Hz"
                    for (n, snr), (a, b) in noise.items())
    rows.append(ValidationRow(
        "Figure 9.11", "HHT instantaneous-frequency band (5-95 %), 2175 rpm (stable) vs 2225 rpm (chatter), clean and 20 dB",
        "at 20 dB SNR chatter-free and chatter cases become hard to distinguish", txt, "qualitative",
        "qualitative", "Dominant IMF; with noise the EMD puts the broadband noise into the first IMFs and the "
        "band of the dominant IMF widens."))
    summary["hht_noise_hz"] = {f"{n:.0f}_{'clean' if snr is None else int(snr)}": list(v) for (n, snr), v in noise.items()}
    # tool loci, clean and at 20 dB (Figures 9.15 / 9.16)
    fig, axes = plt.subplots(2, len(LOCUS_SPEEDS), figsize=(13, 6))
    rng = np.random.default_rng(0)
    verdicts = {}
    for j, n in enumerate(LOCUS_SPEEDS):
        sim = _sim(spec, n, 4e-3)
        x, y = sim.per_revolution(100)
        xs, ys = sim.per_revolution(1)
        verdicts[n] = sim.summary()
        for i, noisy in enumerate((False, True)):
            xx, yy = (add_noise(x, 20.0, rng), add_noise(y, 20.0, rng)) if noisy else (x, y)
            img = locus_image(xx, yy, xx[::100], yy[::100], size=96)
            axes[i, j].imshow(img[0] + img[1], origin="lower", cmap="magma")
            axes[i, j].set_title(f"{n:.0f} rpm{' , 20 dB' if noisy else ''}: {NAMES[verdicts[n]['verdict']]}",
                                 fontsize=8)
            axes[i, j].set_xticks([])
            axes[i, j].set_yticks([])
    rep.figure(fig, "Figures 9.15 / 9.16 counterpart: tool locus (100 samples per revolution, last "
               "second) and once-per-revolution points, clean and with 20 dB noise.",
               save_to=out / "chapter9_tool_locus.png", interactive=True)
    plt.close(fig)
    v = verdicts
    rows.append(ValidationRow(
        "Figure 9.15", "tool-locus type at 2075 / 2125 / 2175 / 2225 rpm, 4 mm",
        "period two / chatter-free / chatter-free / Hopf",
        " / ".join(f"{NAMES[v[n]['verdict']]} (spread {v[n]['once_per_rev_spread']:.3f}, P2 ratio "
                   f"{v[n]['period_two_ratio']:.2f})" for n in LOCUS_SPEEDS),
        "same class at each speed",
        "agrees" if [v[n]["verdict"] for n in LOCUS_SPEEDS] == ["period_doubling", "stable", "stable", "hopf"]
        else "differs",
        "Our dominant multiplier at 2075 rpm is a complex pair (arg about 132 deg), a Hopf (quasi-periodic) "
        "motion whose once-per-revolution points lie on a closed curve, not two points; the thesis's "
        "period-two reading is not reproduced by eq 9.14 with these parameters."))


def _num(v, fmt=".2f"):
    return "n/a" if v is None or (isinstance(v, float) and not np.isfinite(v)) else format(v, fmt)


def _ci(r, key="binary"):
    v = r["binary_accuracy"] if key == "binary" else r["accuracy"]
    lo, hi = r["binary_ci"] if key == "binary" else r["ci"]
    return f"{100 * v:.1f} % [{100 * lo:.1f}, {100 * hi:.1f}]"


def _cnn(rows, rep, out, summary, quick):
    """Detection: signal-class labels, blocked folds, independent jittered set, baselines vs CNN."""
    import matplotlib.pyplot as plt

    from rotorlab.ml.chatter_dataset import (
        THESIS_DEPTHS_M,
        THESIS_SPEEDS_RPM,
        independent_points,
        simulate_dataset,
    )
    from rotorlab.ml.evaluation import evaluate, score_on

    depths = THESIS_DEPTHS_M[::2] if quick else THESIS_DEPTHS_M
    speeds = THESIS_SPEEDS_RPM[::2] if quick else THESIS_SPEEDS_RPM
    t0 = time.perf_counter()
    train = simulate_dataset(depths, speeds, size=32, random_state=0, workers=2, floquet=False)
    t_data = time.perf_counter() - t0
    t0 = time.perf_counter()
    from rotorlab.machining.milling_sim import LABELS, floquet_label

    train["floquet"] = ("point",), np.array([LABELS.index(floquet_label(_spec(), s, d)["label"]) for s, d in
                                             zip(train["speed_rpm"].values, train["depth_m"].values, strict=True)], float)
    t_floq = time.perf_counter() - t0
    ind = simulate_dataset(points=independent_points(40 if quick else 120, random_state=1), size=32, workers=2)
    names = ("knn_coordinates", "threshold_spread", "threshold_coherent", "boosting", "cnn_locus") + (
        () if quick else ("cnn_stft",))
    ev = evaluate(train, ind, classifiers=names, speed_blocks=5, depth_blocks=3 if quick else 4,
                  cnn_epochs=8 if quick else 20)
    ev.save(out / "chapter9_detection.nc")
    s = ev.summary()
    summary["detection"] = s
    summary["dataset"] = {"n_points": int(train.sizes["point"]), "wall_s_images_features_labels": t_data,
                          "wall_s_floquet_labels": t_floq}
    d = s["data"]["train"]
    di = s["data"]["independent"]
    rows.append(ValidationRow(
        "Figure 9.18", "training grid: points; signal classes (stable / period two / quasi-periodic) next to Floquet types",
        "12 x 20 = 240 points, 3 classes",
        f"{d['n_points']} points: signal {'/'.join(str(v) for v in d['signal_class_counts'].values())}, Floquet "
        f"{'/'.join(str(v) for v in d['floquet_counts'].values())} (stable/PD/Hopf); stable-vs-chatter agreement "
        f"{100 * d['signal_vs_floquet_stable_chatter_agreement']:.1f} %; Floquet-vs-signal confusion "
        f"{d['floquet_vs_signal_confusion']}; independent set ({di['n_points']} jittered points): signal "
        f"{'/'.join(str(v) for v in di['signal_class_counts'].values())}, agreement "
        f"{100 * di['signal_vs_floquet_stable_chatter_agreement']:.1f} %", "same grid",
        "qualitative" if quick else ("agrees" if d["n_points"] == 240 else "differs"),
        "The classifiers learn the class the clean simulated signal shows (once-per-revolution section of the "
        "last second: spread <= 0.02 or a decaying residual = stable; period-two ratio < 0.3 = period two; else "
        "quasi-periodic). Deep in the unstable zone the saturated fly-over motion does not keep the type of the "
        "linear multiplier (most Floquet 'PD' points are quasi-periodic in the signal)."))
    sb, db, ii = s["schemes"]["speed_blocked"], s["schemes"]["depth_blocked"], s["schemes"]["independent"]
    best = max(("threshold_spread", "threshold_coherent", "boosting"), key=lambda n: sb[n]["binary_accuracy"])
    goal = all(x[best]["binary_accuracy"] >= 0.98 for x in (sb, ii))
    rows.append(ValidationRow(
        "Section 9.7 (goal of issue 10)", "stable vs chatter at 20 dB, speed-blocked folds / depth-blocked / independent "
        "jittered set (95 % Wilson CI)", THESIS_CNN["locus"] + ", split not stated",
        "; ".join(f"{n}: {_ci(sb[n])} / {_ci(db[n])} / {_ci(ii[n])}" for n in names if n in sb),
        ">= 98 % on speed-blocked folds and the independent set", "agrees" if goal else "differs",
        f"Best non-deep classifier: {best}. Errors are points at the stability boundary (| |mu| - 1 | < 0.02 or a "
        "clean spread below 0.1): slowly growing or decaying motion whose non-synchronous part is at the 20 dB noise "
        "level in 1 s."))
    if "boosting" in sb:
        rows.append(ValidationRow(
            "Tables 9.1 / 9.2", "chatter type (3 signal classes) accuracy, features + gradient boosting: speed-blocked / "
            "depth-blocked / independent", THESIS_CNN["locus"],
            f"{_ci(sb['boosting'], '3')} / {_ci(db['boosting'], '3')} / {_ci(ii['boosting'], '3')}; period-two recall "
            f"{_num(sb['boosting']['recall']['period_two']['value'])} (n={sb['boosting']['recall']['period_two']['n']}) "
            "speed-blocked", "measured", "qualitative",
            "Period-two chatter occupies one speed band of the grid: with that band held out no period-two example "
            "is seen in training, so speed-blocked period-two recall is a genuine extrapolation test."))
    for n, tab in (("cnn_locus", "Table 9.2"), ("cnn_stft", "Table 9.1")):
        if n in sb:
            r_sb, r_ii = sb[n], ii[n]
            thesis = THESIS_CNN["locus" if n == "cnn_locus" else "stft"]
            matched = sb["boosting"]["binary_accuracy"] >= r_sb["binary_accuracy"] - 0.01 if "boosting" in sb else False
            rows.append(ValidationRow(
                tab, f"{n}: 3-class and stable-vs-chatter accuracy, speed-blocked / independent, 20 dB", thesis,
                f"3 classes {_ci(r_sb, '3')} / {_ci(r_ii, '3')}; binary {_ci(r_sb)} / {_ci(r_ii)}; max fit "
                f"{s['fit_cpu_s'][n]['max']:.1f} CPU-s", "measured; baseline comparison", "qualitative",
                ("A baseline (features + gradient boosting) matches or beats the CNN on stable vs chatter. "
                 if matched else "") + "3-block CNN on 32 x 32 images, labels = signal classes."))
    if "cnn_locus" in sb:
        cnn = sb["cnn_locus"]["binary_accuracy"]
        base = {n: sb[n]["binary_accuracy"] for n in ("threshold_spread", "threshold_coherent", "boosting") if n in sb}
        match = [n for n, v in base.items() if v >= cnn - 0.01]
        rows.append(ValidationRow(
            "Section 9.8", "does a non-deep baseline match the locus CNN? (stable vs chatter, speed-blocked folds)",
            "CNN on the tool locus is the recommended detector",
            f"CNN {100 * cnn:.1f} %; " + ", ".join(f"{n} {100 * v:.1f} %" for n, v in base.items()),
            "report honestly", "qualitative",
            ("Yes: " + ", ".join(match) + " match or beat the CNN within 1 point; " if match else "No; ")
            + "the detection needs no deep network once the once-per-revolution section and the synchronous "
              "residual are measured (the CNN learns the same from the locus image)."))
    # Confirmation set seen once, after the non-deep classifiers were designed on the folds above and
    # on the seed-1 independent set: new seed, new jittered structures, no images needed.
    fresh = simulate_dataset(points=independent_points(60 if quick else 200, random_state=2), images=False,
                             workers=2, floquet=False)
    fr = score_on(train, fresh, classifiers=("threshold_spread", "threshold_coherent", "boosting"))
    summary["detection_confirmation"] = fr
    rows.append(ValidationRow(
        "Section 9.7 (goal of issue 10)", f"stable vs chatter at 20 dB on a fresh confirmation set "
        f"({fr['data']['n_points']} jittered points, seed 2, 95 % Wilson CI)", THESIS_CNN["locus"] + ", split not stated",
        "; ".join(f"{n}: {_ci(fr[n])}" for n in ("threshold_spread", "threshold_coherent", "boosting"))
        + f"; boosting 3 classes {_ci(fr['boosting'], '3')}, period-two recall "
        f"{_num(fr['boosting']['recall']['period_two']['value'])} (n={fr['boosting']['recall']['period_two']['n']})",
        ">= 98 %", "qualitative" if quick else ("agrees" if fr["boosting"]["binary_accuracy"] >= 0.98 else "differs"),
        "Model selection: the two-stage boosting (and its feature set) was chosen while looking at the blocked folds "
        "and the seed-1 independent set above, so those numbers are optimistic for it; this set (other seed, other "
        "structures) was not used for any choice."))
    rows.append(ValidationRow(
        "Section 9.7", "training time per fit (CPU s, max over folds)", THESIS_TRAINING,
        ", ".join(f"{n}: {v['max']:.2f}" for n, v in s["fit_cpu_s"].items()), "<= 60 s",
        "agrees" if all(v["max"] <= 60 for v in s["fit_cpu_s"].values()) else "differs", "time.process_time of fit()."))
    fig, axes = plt.subplots(1, sum(1 for n in sb if "confusion" in sb[n]), figsize=(12, 3.4))
    ev.plot(ax=axes, scheme="speed_blocked")
    rep.figure(fig, "Confusion matrices (signal classes), speed-blocked folds, 20 dB SNR.",
               save_to=out / "chapter9_confusion.png")
    plt.close(fig)
    rep.table(ev.table())
    return train


def _monitor(rows, rep, out, summary, train, quick):
    """Streaming detection latency: depth steps from stable into chatter -- and, as controls, into
    stable cuts (a step leaves a decaying transient) -- with a saved model and sliding windows."""
    import matplotlib.pyplot as plt

    from rotorlab.machining.milling_sim import MillingRun
    from rotorlab.ml.features import signal_class
    from rotorlab.ml.model import ChatterModel
    from rotorlab.signal.stft import add_noise

    model = ChatterModel.from_dataset(train, _spec(), fs_hz=2000.0, window_s=1.0, snr_db=20.0)
    model.save(out / "chapter9_chatter_model.zip")
    model = ChatterModel.load(out / "chapter9_chatter_model.zip")
    rng = np.random.default_rng(3)
    cases = [(2225.0, 3e-3), (2400.0, 3e-3), (1950.0, 2e-3)] + ([] if quick else [(2500.0, 2e-3), (1700.0, 3e-3)])
    cases += [(2158.0, 3e-3), (2225.0, 0.25e-3)] + ([] if quick else [(2150.0, 2e-3), (1800.0, 0.25e-3)])
    onset, res = 2.5, []
    fig, axes = plt.subplots(len(cases), 1, figsize=(8, 1.5 * len(cases)), sharex=True)
    for ax, (n, w) in zip(np.atleast_1d(axes), cases, strict=True):
        run = MillingRun(_spec(), n, 4.5)
        run.advance(onset, n, 0.2e-3)  # below the lobe minimum (0.26 mm): stable
        run.advance(2.0, n, w)
        t, x, y = run.arrays()
        tt = np.arange(0, t[-1], 1 / 2000.0)
        xc, yc = np.interp(tt, t, x), np.interp(tt, t, y)
        truth = signal_class(xc[-2000:], yc[-2000:], 2000.0, n)["label"]  # what the clean end of the cut shows
        xm, ym = add_noise(xc, 20.0, rng), add_noise(yc, 20.0, rng)
        m = model.monitor(xm, ym, 2000.0, n, hop_s=0.1, onset_s=onset, start_s=1.5)  # default confirm
        m2 = model.monitor(xm, ym, 2000.0, n, hop_s=0.1, confirm=2, onset_s=onset, start_s=1.5)
        res.append({"speed_rpm": n, "depth_m": w, "clean_class_end": truth, "chatter": truth != "stable",
                    "confirm": m["confirm"], "alarm_s": m["alarm_s"], "latency_s": m["latency_s"],
                    "label": m["label_at_alarm"], "false_alarm": m["alarm_s"] is not None and m["alarm_s"] < onset,
                    "alarm_s_confirm_2": m2["alarm_s"], "ms_per_window": 1e3 * m["compute_s_per_window"]})
        ax.plot(tt, 1e6 * xm, lw=0.3)
        ax.axvline(onset, color="k", ls="--", lw=0.8)
        if m["alarm_s"] is not None:
            ax.axvline(m["alarm_s"], color="tab:red", lw=1.0)
        ax.set_ylabel("x (um)", fontsize=7)
        alarm = "none" if m["alarm_s"] is None else f"{m['alarm_s']:.2f} s"
        ax.set_title(f"{n:.0f} rpm: 0.2 -> {1e3 * w:g} mm at {onset} s (end: {truth}); alarm {alarm}", fontsize=8)
    np.atleast_1d(axes)[-1].set_xlabel("time (s)")
    rep.figure(fig, f"Streaming monitor (saved model, 1 s windows every 0.1 s, {res[0]['confirm']} in a row): depth "
               "steps from 0.2 mm (stable) at 2.5 s into chatter and, as controls, into stable cuts; 20 dB noise, "
               "monitoring from 1.5 s (after the entry transient); dashed: step, red: alarm.",
               save_to=out / "chapter9_monitor.png", interactive=True)
    plt.close(fig)
    ch = [r for r in res if r["chatter"]]
    st = [r for r in res if not r["chatter"]]
    lat = [r["latency_s"] for r in ch if r["latency_s"] is not None and not r["false_alarm"]]
    missed = sum(r["alarm_s"] is None for r in ch)
    false = sum(r["false_alarm"] for r in res) + sum(r["alarm_s"] is not None for r in st)
    false2 = sum(r["alarm_s_confirm_2"] is not None for r in st)
    summary["monitor"] = res
    rows.append(ValidationRow(
        "Section 9.7 (online detection)", "streaming monitor: detection latency after a depth step into chatter (s); "
        "false alarms after steps into stable cuts",
        "online detection (no latency stated)",
        f"latency median {np.median(lat) if lat else float('nan'):.2f} s, max {max(lat) if lat else float('nan'):.2f} s "
        f"over {len(lat)} steps into chatter ({res[0]['confirm']} windows in a row); missed {missed}; false alarms "
        f"{false} (steps into stable cuts: {len(st)}); with 2 windows in a row: {false2} of {len(st)} stable steps "
        f"alarm; {np.mean([r['ms_per_window'] for r in res]):.1f} ms per window",
        "every step into chatter detected, no false alarm", "agrees" if (missed == 0 and false == 0) else "differs",
        "Latency = end of the confirming window minus the step. A step leaves a decaying transient that reads as "
        "chatter in every 1 s window containing it, so the alarm needs one window + one hop of chatter windows; "
        "the latency is therefore about 1.1 s. Ground truth: the class of the clean last second."))


def _regulation(rows, rep, out, summary, quick):
    """Closed-loop regulation inside one simulation (detect, choose with margin, ramp, verify)."""
    import matplotlib.pyplot as plt

    from rotorlab.machining.speed_regulation import regulate_closed_loop

    res = {}
    for n in ((2225.0,) if quick else (2225.0, 2075.0)):
        r = regulate_closed_loop(_spec(), n, 4e-3, duration_s=3.0)
        res[n] = r.summary()
        r.save(out / f"chapter9_regulation_{int(n)}rpm.nc")
        ax = r.plot()
        rep.figure(ax.figure, f"Closed-loop regulation from {n:.0f} rpm at 4 mm (one simulation): x and spindle "
                   "speed; dotted: detection and speed command.", save_to=out / f"chapter9_regulation_{int(n)}rpm.png", interactive=True)
        plt.close(ax.figure)
        rep.text(" | ".join(res[n]["report"]))
    ok = all(v["suppressed"] for v in res.values())
    rows.append(ValidationRow(
        "Section 9.8 / ref. 11", "spindle-speed regulation from chatter at 4 mm",
        "the process is moved from chatter into a stable zone",
        "; ".join(f"{n:.0f} rpm: detected at {v['events'][0]['t_s']:.1f} s -> {v['final_speed_rpm']:.0f} rpm (pocket "
                  f"{v['choice']['pocket_rpm'][0]:.0f}-{v['choice']['pocket_rpm'][1]:.0f}, margin "
                  f"{100 * v['choice']['speed_margin']:.1f} % speed / {100 * v['choice']['depth_margin']:.0f} % depth, "
                  f"|mu| at fn +-1 %: {max(v['choice']['check'].values()):.3f}); end: {v['signal_class_end']}, "
                  f"{v['ptp_end_um']:.0f} um p-p (was {v['ptp_before_um']:.0f})" if v["detected"] else
                  f"{n:.0f} rpm: no chatter detected" for n, v in res.items()),
        "chatter gone in the same run's time signal; choice stable for fn +-1 %", "agrees" if ok else "differs",
        "One simulation: chatter detected on the noisy measured channels (2 kHz, 20 dB), the speed chosen with a 10 % "
        "depth margin and +-1 % speed room robust to +-1 % natural frequency (three lobe diagrams, checked by "
        "Floquet multipliers), the spindle ramped in 0.2 s. The remaining vibration is forced (tooth-periodic) and "
        "flagged when above 100 um."))
    summary["regulation"] = {f"{n:.0f}": v for n, v in res.items()}


def _timing(rows, summary):
    from rotorlab.machining.milling_sim import simulate_milling

    spec = _spec()
    simulate_milling(spec, 2125.0, 4e-3, duration_s=0.1)
    t = []
    for _ in range(5):
        t0 = time.perf_counter()
        simulate_milling(spec, 2125.0, 4e-3, duration_s=2.0)
        t.append(time.perf_counter() - t0)
    best = min(t)
    summary["sim_2s_ms"] = 1e3 * best
    rows.append(ValidationRow(
        "NOTES.md", "compiled 2 s simulation at ~20 kHz (ms)", "about 2 ms (NOTES.md, not the thesis)",
        f"{1e3 * best:.1f} ms (best of 5, 2125 rpm: {int(round(2.0 / (60 / 2125 / 600)))} RK4 steps)",
        "same order", "agrees" if best < 0.05 else "differs",
        "Shared 2-core machine; includes the xarray result assembly."))


def run(outdir: str | Path, *, quick: bool = False) -> CaseOutput:
    """Run the chapter-9 time-domain case study, writing data and figures into ``outdir``.

    Parameters
    ----------
    outdir : path
        Directory for data files and figures (created).
    quick : bool
        Fewer speeds, a 6 x 10 dataset with 32 x 32 images and shorter training.
    """
    import matplotlib

    matplotlib.use("Agg")
    out = Path(outdir)
    out.mkdir(parents=True, exist_ok=True)
    rows: list[ValidationRow] = []
    summary: dict = {"quick": bool(quick)}
    rep = Report("Chapter 9 — milling chatter: simulation, indicators, CNN detection, speed regulation")
    rep.section("Time-domain simulation at 4 mm", "Fly-over model (eq 9.6-9.13, chip along the radial "
                "direction), RK4 at about 20 kHz, 2 s; labels from the Floquet multipliers of eq 9.14.")
    t0 = time.perf_counter()
    _four_mm(rows, rep, out, summary)
    freq_rows = _types_3300_3650(rows, summary)
    rep.section("Chatter frequencies")
    _frequencies(rows, rep, out, summary, freq_rows)
    rep.section("Chatter indicators")
    _indicators(rows, rep, out, summary, quick)
    rep.section("Chatter detection: blocked folds, independent set, baselines and CNN")
    train = _cnn(rows, rep, out, summary, quick)
    rep.section("Streaming monitor")
    _monitor(rows, rep, out, summary, train, quick)
    rep.section("Spindle-speed regulation")
    _regulation(rows, rep, out, summary, quick)
    _timing(rows, summary)
    summary["wall_s"] = time.perf_counter() - t0
    rep.section("Validation table")
    rep.table([r.__dict__ for r in rows])
    return CaseOutput("chapter9", rows, rep, summary)
