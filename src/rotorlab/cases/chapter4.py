"""Chapter 4 of the thesis: rotor-stator rub of the 2-DOF Jeffcott rotor, gravity and crack.

Runs, on the section-4.3 parameter set (:func:`rotorlab.rotor.rub.chapter4_rotor`):

1. the natural frequencies (free, in contact) against the thesis's 22.5 Hz and 71.17 Hz;
2. the steady-state regimes of Figures 4.4-4.6 (vertical rotor, horizontal rotor, 30 % crack,
   12 Hz) through the sweep engine, classified by :mod:`rotorlab.diagnosis.regimes`;
3. the friction sensitivity of the vertical-rotor sequence (the thesis gives no mu);
4. a regime map over speed x clearance (vertical and horizontal rotor);
5. the coast-ups of Figures 4.7/4.8 (event times -> the thesis's acceleration);
6. the {healthy, crack, rub, crack + rub} coast-up classifier on held-out simulations.

The thesis's statements are kept in :data:`THESIS` for the side-by-side table only.
"""

from __future__ import annotations

import math
import tempfile
from pathlib import Path

import numpy as np

from rotorlab.cases.base import CaseOutput, ValidationRow
from rotorlab.report import Report

#: What the thesis reports (text), by case id; compared in the table, never asserted.
THESIS = {
    "f_free": "22.5 Hz", "f_contact": "71.17 Hz", "static": "490 um",
    "vertical_30Hz": "FAR, single frequency (30 Hz)",
    "vertical_37Hz": "PFW, 37 Hz + ~62 Hz whirl component",
    "vertical_47Hz": "PBW, 47 Hz + ~58 Hz whirl component, moderate amplitude",
    "vertical_61Hz": "dry whip at ~73 Hz only, amplitude increases dramatically",
    "horizontal_30Hz": "MHG (X, 2X, 3X ...)", "horizontal_37Hz": "MHG (X, 2X, 3X ...)",
    "horizontal_47Hz": "MHG (X, 2X, 3X ...)",
    "horizontal_61Hz": "MP, period 2 (X/2, 3X/2 ... besides X, 2X ...)",
    "crack_rub_28Hz": "MP, period 2", "crack_rub_47Hz": "MHG (period 2 fading into MHG)",
    "crack_rub_61Hz": "MHG (the crack converts MP into MHG)",
    "rub_12Hz": "MHG, significant amplitude on the first ~6 harmonics",
    "crack_12Hz": "MHG, the first two harmonics dominate",
    "crack_rub_12Hz": "shown (Fig 4.6 g, h), no statement",
    "cu_v10": "amplitude rises between 6 and 12 s, no whip",
    "cu_v6": "whip after ~16 s at ~72 Hz, independent of spin",
    "cu_h": "never whips (10 and 4 um clearance)",
    "cu_h10": "harmonic lines from 4 to 7 s", "cu_h4": "harmonic lines up to 23 s",
    "rule": "crack lines start at zero time, rub lines offset; obtuse lines if both",
}

ACCEL_HZ_S = 4.0  # our coast-up rate (the chapter-3 run-up: 0 -> 60 Hz in 15 s)


def _fmt_components(p, top: int = 4) -> str:
    so = np.asarray(p["spectrum_orders"].values, float)
    orders = np.arange(-12, 13) / 2.0
    keep = np.argsort(-so)[:top]
    keep = [i for i in keep if so[i] > 0.03 * so.max()]
    return ", ".join(f"{orders[i]:+g}X {so[i] * 1e6:.1f} um" for i in sorted(keep))


def _regime_rows(rows, report, outdir: Path, quick: bool) -> dict:
    import matplotlib.pyplot as plt

    from rotorlab.diagnosis.regime_map import CHAPTER4_CASES, chapter4_cases
    from rotorlab.diagnosis.regimes import ABBREVIATIONS, RegimeClassifier
    from rotorlab.diagnosis.sweep_points import simulate_steady

    base = {"simulation": {"settle_s": 1.5 if quick else 2.5,
                           "max_settle_s": 10.0 if quick else 40.0}}
    ids, ds = chapter4_cases(store_dir=outdir / "store_cases", base=base, workers=2)
    desc = {c[0]: c[1] for c in CHAPTER4_CASES}
    overrides = {c[0]: c[2] for c in CHAPTER4_CASES}
    over_of = overrides.__getitem__
    out = {}
    for i, cid in enumerate(ids):
        p = ds.isel(point=i)
        if str(p["status"].values) != "ok":
            rows.append(ValidationRow(f"Fig 4.4-4.6, {desc[cid]}", "regime", THESIS[cid],
                                      f"failed: {p['error'].values}", "-", "differs"))
            continue
        lab = str(p["label"].values)
        ab = ABBREVIATIONS[lab]
        ns = float(p["nonsync_freq_hz"].values)
        amp = float(p["dynamic_amplitude_m"].values)
        ours = (f"{ab}; period {int(p['period'].values) or 'none'}; "
                f"{int(p['n_harmonics'].values)} harmonics |k| >= 2 above 3 % of 1X; "
                + (f"whirl component {ns:+.1f} Hz; " if math.isfinite(ns) else "")
                + f"amplitude {amp * 1e6:.0f} um; contact {float(p['contact_fraction']):.2f}; "
                + _fmt_components(p))
        steady = "stationary" not in p or int(p["stationary"].values) == 1
        if not steady:
            g = float(p["growth_rate_per_s"].values)
            ours += (f"; NOT STATIONARY (whirl growth rate {g:+.3g} 1/s: the label describes a "
                     f"transient; settle about {3 / abs(g):.1f} s longer)" if g else
                     "; NOT STATIONARY")
        th = THESIS[cid]
        th_ab = th.split(",")[0].split(" ")[0]
        if th_ab in ("dry",):
            th_ab = "WHIP"
        status = "agrees" if th_ab == ab else ("qualitative" if th.startswith("shown") else
                                                "differs")
        why = ""
        if cid == "vertical_37Hz" and status == "differs":
            why = ("At 37 Hz our orbit is a FAR with a slowly decaying backward component "
                   f"({ns:+.1f} Hz); a partial forward whirl would need a forward "
                   "non-synchronous mode, which the contact system (backward mode destabilised "
                   "by friction) does not have with mu = 0.115. The thesis's 62 Hz is not "
                   "reproduced.")
        elif cid == "vertical_47Hz":
            why = ("Label agrees; our whirl component is backward at the contact mode "
                   f"({ns:+.1f} Hz) against the thesis's 58 Hz (sign not stated); "
                   "mu and R are our choices.")
        elif cid == "vertical_61Hz" and not steady:
            why = ("Our record (settle and record lengths of the map) ends while the backward "
                   "whirl is still growing; with a settle long enough for it to saturate the "
                   "orbit becomes the whip at the backward contact mode sqrt((k + ks)/M) = "
                   "74.6 Hz.")
        elif cid == "vertical_61Hz":
            why = ("Whip at the backward contact mode, sqrt((k + ks)/M) = 74.6 Hz; the amplitude "
                   "is limited by rolling (v_rel -> 0: r = Omega R / w_whip) with R = 0.15 m.")
        elif cid.startswith("crack_rub_") and status == "differs":
            other = _other_reading_label(base, over_of(cid))
            why = ("With the Papadopoulos depth law the 30 % mid-span crack loses only 5 % "
                   "stiffness: the rub dominates and the crack does not change the regime. "
                   "The thesis's depth -> stiffness law is not given; read as a 30 % stiffness "
                   f"loss (dk_zeta/k = 0.3) the regime is {other}, so the depth law alone does "
                   "not explain the difference.")
        rows.append(ValidationRow(f"Fig 4.4-4.6, {desc[cid]}", "regime and spectrum", th, ours,
                                  "same regime label", status, why))
        out[cid] = {"label": lab, "nonsync_hz": ns, "amplitude_m": amp}
    # figure: orbits of the vertical and horizontal cases
    fig, axes = plt.subplots(4, 6, figsize=(16, 10))
    show = [c for c in ("vertical_30Hz", "vertical_37Hz", "vertical_47Hz", "vertical_61Hz",
                        "horizontal_30Hz", "horizontal_37Hz", "horizontal_47Hz",
                        "horizontal_61Hz") if c in out]
    over = dict((c[0], c[2]) for c in CHAPTER4_CASES)
    for k, cid in enumerate(show):
        cfg = _case_config(base, over[cid])
        t, x, y, _, rub = simulate_steady(cfg)
        res = RegimeClassifier().classify(t, x, y, cfg["simulation"]["speed_hz"],
                                          rub.clearance if rub else None)
        res.plot(ax=axes[k // 2, 3 * (k % 2): 3 * (k % 2) + 3])
    report.figure(fig, "Figure 4.4 counterpart: orbit (stator dashed), two-sided spectrum "
                  "(negative = backward whirl) and Poincare points; rows 1-2 vertical rotor "
                  "30/37/47/61 Hz, rows 3-4 horizontal rotor.", save_to=outdir / "fig4_4.png", interactive=True)
    plt.close(fig)
    return out


def _case_config(base: dict, over: dict) -> dict:
    """The steady-state config of a chapter-4 case: ``base`` merged, then its dotted overrides."""
    from rotorlab.diagnosis.sweep_points import merge_config

    cfg = merge_config(base)
    for path, v in over.items():
        tab, key = path.split(".")
        cfg[tab][key] = v
    return cfg


def _other_reading_label(base: dict, over: dict) -> str:
    """Regime label of a crack case with the crack read as a stiffness ratio (dk_zeta/k)."""
    from rotorlab.diagnosis.regimes import ABBREVIATIONS
    from rotorlab.diagnosis.sweep_points import regime_point

    cfg = _case_config(base, over)
    cfg["crack"]["law"] = "stiffness_ratio"
    r = regime_point(cfg)
    lab = r.get("label")
    return ABBREVIATIONS.get(lab, str(lab)) if r.get("status", "ok") == "ok" else "not computed"


def _friction_sensitivity(rows, report, outdir: Path) -> dict:
    from rotorlab.diagnosis.regime_map import SWEEP_TARGET, _full_base
    from rotorlab.diagnosis.regimes import ABBREVIATIONS
    from rotorlab.sweep import Grid, run_sweep

    mus = [0.1, 0.11, 0.115, 0.12, 0.14]
    speeds = [30.0, 37.0, 47.0, 61.0]
    grid = Grid({"rub.friction": mus, "simulation.speed_hz": speeds})
    res = run_sweep(SWEEP_TARGET, grid, outdir / "store_mu", base=_full_base(None), workers=2,
                    progress=False).raise_for_failures("The chapter-4 friction sweep")
    lab = np.asarray(res.data["label"].values).astype(str)
    table = [{"mu": m, **{f"{f:g} Hz": ABBREVIATIONS.get(lab[i, j], "?")
                          for j, f in enumerate(speeds)}} for i, m in enumerate(mus)]
    report.section("Friction sensitivity (vertical rotor)",
                   "The thesis gives no friction coefficient. The whip threshold of the contact "
                   "system is mu = c w_c / ks = 0.105; the thesis's sequence FAR -> partial "
                   "whirl -> whip across 30-61 Hz appears only near it.")
    report.table(table)
    rows.append(ValidationRow("Section 4.3 (mu not given)", "regimes at 30/37/47/61 Hz vs mu",
                              "FAR, PFW, PBW, WHIP", "; ".join(
                                  f"mu {r['mu']:g}: " + "/".join(v for k, v in r.items()
                                                                 if k != "mu")
                                  for r in table), "-", "qualitative",
                              "mu = 0.115 is our choice: the band 0.11-0.12 gives FAR at 30 Hz "
                              "and whip at 61 Hz as in the thesis."))
    return {"friction_table": table}


def _map_part(report, outdir: Path, quick: bool) -> dict:
    import matplotlib.pyplot as plt

    from rotorlab.diagnosis.regime_map import regime_map

    speeds = [30.0, 47.0, 61.0] if quick else [25.0, 30.0, 37.0, 43.0, 47.0, 53.0, 61.0]
    clr = ["10 um", "25 um"] if quick else ["5 um", "10 um", "15 um", "25 um", "50 um"]
    res = regime_map(speeds, clr, gravity=[False, True], store_dir=outdir / "store_map",
                     workers=2, base={"simulation": {"settle_s": 1.5 if quick else 2.5,
                                                     "max_settle_s": 10.0 if quick else 40.0}})
    res.save(outdir / "regime_map.nc")
    fig, axes = plt.subplots(1, 2, figsize=(13, 4))
    for ax, g in zip(axes, (False, True), strict=True):
        res.plot(ax=ax, **{"rotor.gravity": g})
        ax.set_title("horizontal rotor (gravity)" if g else "vertical rotor (no gravity)")
    report.figure(fig, "Regime map over spin speed x clearance (beyond the static deflection "
                  "for the horizontal rotor).", save_to=outdir / "regime_map.png", interactive=True)
    plt.close(fig)
    return {"regime_map": res.summary()}


def _coastup_part(rows, report, outdir: Path, quick: bool) -> dict:
    import matplotlib.pyplot as plt

    from rotorlab.diagnosis.coastup import (
        harmonic_interval,
        infer_acceleration,
        rise_interval,
        simulate_coastup,
        whip_onset,
    )
    from rotorlab.diagnosis.sweep_points import merge_config

    T = 25.0  # to 100 Hz: the vertical rotor's whip starts near 80 Hz
    runs = {}
    fig, axes = plt.subplots(2, 4, figsize=(16, 6.5))
    for k, (grav, clr, key) in enumerate(((False, 10e-6, "cu_v10"), (False, 6e-6, "cu_v6"),
                                          (True, 10e-6, "cu_h10"), (True, 4e-6, "cu_h4"))):
        cfg = merge_config({"rotor": {"gravity": grav}, "rub": {"clearance": clr},
                            "coastup": {"end_hz": ACCEL_HZ_S * T, "duration_s": T}})
        res = simulate_coastup(cfg)
        w_t, w_f = whip_onset(res)
        rise = rise_interval(res, until_s=w_t)
        harm = harmonic_interval(res)
        runs[key] = {"whip_onset_s": w_t, "whip_hz": w_f, "rise_s": rise, "harmonic_s": harm}
        x = res.signal("disk", "v")
        axes[0, k].plot(res.data.time_s, x * 1e6, lw=0.4)
        axes[0, k].set_title(f"{'horizontal' if grav else 'vertical'}, {clr * 1e6:g} um",
                             fontsize=9)
        axes[0, k].set_ylabel("v (um)")
        axes[0, k].set_xlabel("time (s)")
        if np.isfinite(w_t):
            pre = 1e6 * np.abs(x[: int(w_t * res.sample_rate_hz)]).max()
            axes[0, k].set_ylim(-5 * pre, 5 * pre)
            axes[0, k].set_title(f"vertical, {clr * 1e6:g} um (whip clipped)", fontsize=9)
        sp = res.spectrogram("disk", "v", window_s=0.5, fmax_hz=250.0)
        sp.plot(ax=axes[1, k], orders=(1, 2, 3), floor_db=-70)
    report.figure(fig, f"Figures 4.7/4.8 counterpart: coast-ups at {ACCEL_HZ_S:g} Hz/s, "
                  "vertical response and spectrogram (order lines 1X-3X).",
                  save_to=outdir / "fig4_7_4_8.png", interactive=True)
    plt.close(fig)
    a = ACCEL_HZ_S
    v10, v6, h10, h4 = runs["cu_v10"], runs["cu_v6"], runs["cu_h10"], runs["cu_h4"]

    def spd(t):
        return a * t

    rows.append(ValidationRow(
        "Fig 4.7 (vertical, 10 um)", "amplitude rise interval", THESIS["cu_v10"],
        f"rise {v10['rise_s'][0]:.1f}-{v10['rise_s'][1]:.1f} s ({spd(v10['rise_s'][0]):.0f}-"
        f"{spd(v10['rise_s'][1]):.0f} Hz); "
        + (f"whip from {v10['whip_onset_s']:.1f} s ({spd(v10['whip_onset_s']):.0f} Hz) at "
           f"{v10['whip_hz']:+.1f} Hz" if np.isfinite(v10["whip_onset_s"]) else
           f"no whip up to {a * T:.0f} Hz"), "-", "differs",
        "Our vertical rotor whips at 10 um too once the spin passes ~80 Hz (the thesis's run may "
        "have ended earlier); our FAR amplitude grows with speed up to the whip."))
    rows.append(ValidationRow(
        "Fig 4.7 (vertical, 6 um)", "whip onset and frequency", THESIS["cu_v6"],
        f"whip from {v6['whip_onset_s']:.1f} s ({spd(v6['whip_onset_s']):.0f} Hz) at "
        f"{v6['whip_hz']:+.1f} Hz (backward), constant while the spin rises", "2 Hz on the whip "
        "frequency", "agrees" if abs(abs(v6["whip_hz"]) - 72.0) <= 2.5 else "differs",
        "Whip frequency: the backward contact mode (74.6 Hz linear, lower with partial contact)."))
    never = not (np.isfinite(h10["whip_onset_s"]) or np.isfinite(h4["whip_onset_s"]))
    rows.append(ValidationRow("Fig 4.8 (horizontal)", "whip during coast-up", THESIS["cu_h"],
                              "no whip at 10 and 4 um" if never else "whips", "-",
                              "agrees" if never else "differs",
                              "Gravity keeps the contact partial (at the bottom of the stator)."))
    rows.append(ValidationRow(
        "Fig 4.8 (horizontal, 10 / 4 um)", "harmonic (2X/3X) lines visible",
        f"10 um: {THESIS['cu_h10']}; 4 um: {THESIS['cu_h4']}",
        f"10 um: {h10['harmonic_s'][0]:.1f}-{h10['harmonic_s'][1]:.1f} s; 4 um: "
        f"{h4['harmonic_s'][0]:.1f}-{h4['harmonic_s'][1]:.1f} s (2X/3X 20 dB above the "
        "background at 40 dB SNR)", "-", "differs",
        "In our model the unbalance orbit above resonance (tending to me/M = 90 um) keeps touching "
        "a stator 10 um beyond the static deflection at every speed: the lines do not end at 7 s."))
    events = {"vertical 6 um whip onset (16 s)": (16.0, spd(v6["whip_onset_s"])),
              "vertical 10 um rise start (6 s)": (6.0, spd(v10["rise_s"][0])),
              "vertical 10 um rise end (12 s)": (12.0, spd(v10["rise_s"][1])),
              "horizontal 10 um lines start (4 s)": (4.0, spd(h10["harmonic_s"][0]))}
    acc = infer_acceleration(events)
    rows.append(ValidationRow(
        "Fig 4.7/4.8", "coast-up acceleration (not stated)", "inferred from the event times",
        "; ".join(f"{k}: {v:.1f} Hz/s" for k, v in acc.items()), "-", "qualitative",
        "a = (spin at which our model shows the event) / (thesis time). The whip onset gives "
        "~5 Hz/s, close to the chapter-3 rate of 4 Hz/s; the other events do not give one "
        "consistent rate, so the thesis's coast-ups are not reproduced in timing."))
    return {"coastups": runs, "inferred_acceleration_hz_s": acc}


def _classifier_part(rows, report, outdir: Path, quick: bool) -> dict:
    from rotorlab.diagnosis.coastup import (
        CLASSES,
        FEATURE_NAMES,
        CoastupFaultClassifier,
        confusion_matrix,
        make_coastup_dataset,
    )

    n = 16 if quick else 40
    base = {"coastup": {"end_hz": 45.0, "duration_s": 11.25}}
    Xtr, ytr = make_coastup_dataset(n, 0, base=base, workers=2,
                                    store_dir=outdir / "store_coastup_train")
    Xte, yte = make_coastup_dataset(n, 1, base=base, workers=2,
                                    store_dir=outdir / "store_coastup_test")
    clf = CoastupFaultClassifier().fit(Xtr, ytr)
    C = confusion_matrix(yte, clf.predict(Xte))
    acc = float(np.trace(C) / C.sum())
    report.section("Coast-up fault classifier",
                   f"Thresholds fitted on {n} simulated horizontal rotors (unbalance, damping, "
                   "clearance 6-20 um, crack depth 0.2-0.4, SNR 20-40 dB), tested on "
                   f"{n} others: crack threshold {clf.crack_threshold_:.1f} dB (early 2X/3X "
                   f"line level), rub threshold {clf.rub_threshold_:.1f} dB (harmonic gain).")
    report.table([{"true \\ predicted": c, **{p: int(C[i, j]) for j, p in enumerate(CLASSES)}}
                  for i, c in enumerate(CLASSES)])
    report.table([{"class": c, **{f: float(np.mean(Xte[yte == c, k]))
                                  for k, f in enumerate(FEATURE_NAMES)}} for c in CLASSES])
    rows.append(ValidationRow(
        "Section 4.5.2 / 4.6 rule", "held-out accuracy of the coast-up rule", THESIS["rule"],
        f"{acc:.0%} ({int(np.trace(C))}/{int(C.sum())}); confusion {C.tolist()}", "-",
        "qualitative",
        "The zero-time vs offset rule separates crack from rub well. It cannot separate: a shallow "
        "crack with a rub whose contact starts within the first usable speeds (crack+rub read as "
        "rub), and a rub with so small a clearance that contact starts at the first usable speed "
        "(looks like a crack). We do not see obtuse (falling) lines in our crack+rub "
        "spectrograms; that feature (offline_slope) does not separate the classes and is off by "
        "default."))
    return {"classifier_accuracy": acc, "confusion": C.tolist(),
            "crack_threshold_db": clf.crack_threshold_, "rub_threshold_db": clf.rub_threshold_}


def run(outdir: str | Path, *, quick: bool = False) -> CaseOutput:
    """Run the chapter-4 case studies, writing data files into ``outdir``.

    Parameters
    ----------
    outdir : path
        Directory for the data files (created).
    quick : bool
        Fewer map points, shorter settling and coast-ups, a smaller classifier dataset.
    """
    import matplotlib

    matplotlib.use("Agg")
    from rotorlab.rotor.rub import chapter4_rotor, contact_natural_frequency_hz

    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    rows: list[ValidationRow] = []
    report = Report("Chapter 4 — rotor-stator rub with gravity and breathing crack")
    report.section("Model", "2-DOF Jeffcott rotor (M 5 kg, k 1e5 N/m, c 225 N s/m, unbalance "
                   "3e-3 kg at 0.15 m), stator ks = 10 k, penalty contact + regularised Coulomb "
                   "friction (eq 4.3-4.14; sign -> tanh(v / 1 mm/s)), mu = 0.115 and disk "
                   "radius 0.15 m (not given by the thesis).")
    f = contact_natural_frequency_hz()
    s = chapter4_rotor(gravity=True)
    rows.append(ValidationRow("Section 4.3", "natural frequency of the free rotor (Hz)",
                              THESIS["f_free"], f"{f['free_hz']:.2f}", "1 %",
                              "agrees" if abs(f["free_hz"] - 22.5) / 22.5 < 0.01 else "differs"))
    rows.append(ValidationRow(
        "Section 4.3", "natural frequency in contact (Hz)", THESIS["f_contact"],
        f"sqrt((k+ks)/M) = {f['parallel_hz']:.2f} (damped {f['damped_parallel_hz']:.2f}; with "
        f"friction mu ks coupling {f['friction_backward_hz']:.2f}); sqrt(ks/M) = "
        f"{f['stator_only_hz']:.2f}", "1 %", "differs",
        "The thesis's 71.17 Hz equals sqrt(ks/M) = sqrt(10 k/M) to 0.01 Hz: the shaft stiffness "
        "in parallel with the stator was left out. Damping (zeta 0.048) lowers 74.65 Hz by "
        "0.1 %, friction coupling by less; partial contact lowers the effective frequency "
        "(our partial whirls sit at 68-70 Hz, the whip at 74.5 Hz)."))
    rows.append(ValidationRow("Section 4.5.1", "static deflection M g / k (um)",
                              THESIS["static"], f"{s.static_deflection * 1e6:.1f}", "1 %",
                              "agrees" if abs(s.static_deflection - 490e-6) / 490e-6 < 0.01
                              else "differs"))
    report.section("Steady-state regimes (Figures 4.4-4.6)", None)
    reg = _regime_rows(rows, report, outdir, quick)
    mu = {} if quick else _friction_sensitivity(rows, report, outdir)
    report.section("Regime map", None)
    mp = _map_part(report, outdir, quick)
    report.section("Coast-ups (Figures 4.7-4.10)", None)
    cu = _coastup_part(rows, report, outdir, quick)
    cl = _classifier_part(rows, report, outdir, quick)
    report.section("Validation table")
    report.table([r.__dict__ for r in rows])
    summary = {"contact_frequencies_hz": f, "regimes": reg, **mu, **mp, **cu, **cl}
    return CaseOutput("chapter4", rows, report, summary)


def _tmp() -> Path:  # pragma: no cover - convenience for interactive runs
    return Path(tempfile.mkdtemp(prefix="chapter4-"))
