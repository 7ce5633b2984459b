"""Chapter 3 of the thesis: the flexible rotor with ball bearing and breathing crack.

Runs, on the bundled defaults:

1. the FE rotor (``chapter3_rotor.toml``): natural frequencies (Table 3.3), mode shapes;
2. the Campbell diagram 0–60 Hz and the critical speeds;
3. the discrete model (``chapter3_dmsdm.toml``) from strength of materials, then tuned to *our*
   FE model (eq 3.12–3.13): frequencies and MAC (Table 3.3), FRFs of both (Figure 3.4);
4. the ball bearing: cage speed, varying-compliance frequency, static load–deflection;
5. run-ups 0 -> 60 Hz in 15 s (section 3.4): healthy, 10 % and 40 % crack, with a linear and
   with the ball bearing: responses (Figure 3.7) and spectrograms (Figures 3.8, 3.9), with
   measured region-II indicators.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from rotorlab.cases.base import CaseOutput, ValidationRow, compare, thesis_value
from rotorlab.data import path as data_path
from rotorlab.report import Report

STATIONS = ("pedestal1", "bearing1", "disk1", "bearing2", "pedestal2", "disk2", "coupling")


def _data(name: str) -> Path:
    return data_path(name)


def _fe_part(rows, report, outdir: Path, quick: bool) -> dict:
    from rotorlab.rotor.campbell import campbell
    from rotorlab.rotor.fe import build_fe_model
    from rotorlab.rotor.modal import modal_analysis, modal_at_stations
    from rotorlab.rotor.spec import RotorSpec

    spec = RotorSpec.from_toml(_data("chapter3_rotor.toml"), section="rotor")
    fe = build_fe_model(spec)
    f_fe, _ = modal_at_stations(fe, STATIONS, 5)
    thesis_fe = thesis_value("chapter3.fe_frequencies_hz")
    for i, (ours, th) in enumerate(zip(f_fe, thesis_fe, strict=True)):
        tol = 0.05 if i < 2 else 0.15
        status, rel = compare(float(ours), th, tol)
        rows.append(ValidationRow(
            f"Table 3.3, FE mode {i + 1}", "natural frequency (Hz)", f"{th:.1f}",
            f"{ours:.2f} ({rel:+.1%})", f"{tol:.0%}", status,
            "Layout inferred (bearing 1 at the shaft end, 1.478 m; ch. 5 section lengths); disk "
            "dimensions and Poisson ratio not given; the ball bearing enters as 4.6e7 N/m linear."
            + (" Higher modes are sensitive to the missing geometry: the 1.7 m layout of ch. 5 "
               "gives mode 3 at 88.8 Hz (see docs)." if i >= 2 else "")))
    # The same comparison with the chapter-5 layout (1.7 m, L1 overhang at the left end).
    fe5 = build_fe_model(RotorSpec.from_toml(_data("chapter5_rotor.toml"), section="rotor"))
    f5, _ = modal_at_stations(fe5, STATIONS, 5)
    devs = [(a - b) / b for a, b in zip(f5, thesis_fe, strict=True)]
    rows.append(ValidationRow(
        "Table 3.3, FE modes 1-5", "natural frequencies with the chapter-5 layout (1.7 m) (Hz)",
        ", ".join(f"{v:.1f}" for v in thesis_fe),
        ", ".join(f"{v:.1f} ({d:+.1%})" for v, d in zip(f5, devs, strict=True)), "15 %",
        "agrees" if max(abs(d) for d in devs) <= 0.15 else "differs",
        "Information: the 1.7 m rotor of Table 5.1 (16 elements) matches mode 3 of Table 3.3 far "
        "better than the 1.478 m rotor the chapter-3 text describes, which suggests Table 3.3 was "
        "computed with the L1 overhang; we keep the chapter-3 text's 1.478 m as the default."))
    modal = modal_analysis(fe, n_modes=6)
    modal.save(outdir / "fe_modal.nc")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(8, 4))
    modal.plot(ax=ax)
    report.figure(fig, "FE rotor mode shapes (vertical plane).", save_to=outdir / "fe_modes.png")

    speeds = np.linspace(0.0, 60.0, 13 if quick else 31)
    camp = campbell(fe, speeds, n_whirls=8)
    camp.save(outdir / "campbell.nc")
    crit = np.sort(np.asarray(camp.criticals(1.0, whirl=1), float))
    crit = crit[np.isfinite(crit)]
    crit_all = np.sort(np.asarray(camp.criticals(1.0), float))
    fig, ax = plt.subplots(figsize=(7, 4.5))
    camp.plot(ax=ax)
    report.figure(fig, "Campbell diagram of the FE rotor, 0–60 Hz (forward/backward whirl, 1X).",
                  save_to=outdir / "campbell.png", interactive=True)
    c1 = float(crit[0]) if crit.size else float("nan")
    c2 = float(crit[1]) if crit.size > 1 else float("nan")
    th_text = thesis_value("chapter3.first_two_modes_text")
    th1, th2 = (float(w.split()[0]) for w in th_text.split(" and "))
    rows.append(ValidationRow(
        "Section 3.4 text", "first two forward critical speeds (Hz)", th_text,
        f"{c1:.2f}, {c2:.2f} (all 1X crossings: "
        f"{', '.join(f'{c:.1f}' for c in crit_all[:4])})", "5 %",
        "agrees" if abs(c1 / th1 - 1) < 0.05 and abs(c2 / th2 - 1) < 0.05 else "differs",
        "Ours: forward-whirl 1X crossings of the Campbell diagram of our FE rotor, gyroscopic "
        "effect included; the thesis quotes the DMSDM's undamped frequencies (no gyroscopics). "
        "The overhung 19.4 kg disk 2 stiffens the first forward mode with speed."))
    return {"fe": fe, "fe_spec": spec, "f_fe": f_fe, "criticals_hz": crit[:4].tolist()}


def _dmsdm_part(rows, report, outdir: Path, quick: bool, fe_info: dict) -> dict:
    import matplotlib.pyplot as plt

    from rotorlab.rotor.dmsdm import DmsdmSpec, build_dmsdm_model, natural_frequencies_hz
    from rotorlab.rotor.frf import frf
    from rotorlab.rotor.tuning import tune_to_fe

    spec0 = DmsdmSpec.from_toml(_data("chapter3_dmsdm.toml"), section="dmsdm")
    f0 = natural_frequencies_hz(spec0)
    kw = {"pop_size": 24, "n_gen": 25} if quick else {}
    tuning = tune_to_fe(spec0, fe_info["fe"], n_modes=2, seed=0, **kw)
    tuning.save(outdir / "dmsdm_tuning.nc")
    tuned = tuning.tuned_spec
    f_t = natural_frequencies_hz(tuned)
    f_fe = fe_info["f_fe"]
    thesis_dm = thesis_value("chapter3.dmsdm_frequencies_hz")
    for i in range(5):
        th = thesis_dm[i]
        status, rel = compare(float(f_t[i]), th, 0.015 if i < 2 else 0.25)
        rel_fe = (f_t[i] - f_fe[i]) / f_fe[i]
        why = ("Ours is tuned to our FE model (first two modes fitted, as in the thesis); "
               f"relative to our FE: {rel_fe:+.2%}. ")
        if i >= 2:
            why += ("A 7-mass chain cannot represent higher modes; the thesis's DMSDM also "
                    "misses them by 5–12 %.")
        rows.append(ValidationRow(
            f"Table 3.3, DMSDM mode {i + 1}", "natural frequency (Hz)", f"{th:.1f}",
            f"{f_t[i]:.2f} ({rel:+.1%}); untuned {f0[i]:.1f}", "1.5 %" if i < 2 else "25 %",
            status, why))
    for i, m in enumerate(tuning.mac):
        rows.append(ValidationRow(
            "Section 3.2.2 (goal of the issue)", f"MAC of tuned DMSDM mode {i + 1} vs our FE",
            "(not reported)", f"{m:.4f}", "> 0.95", "agrees" if m > 0.95 else "differs",
            "Mode shapes at the 7 stations, vertical plane. Not reachable with the chain "
            "topology (see the condensed-model row); the thesis does not report MAC."))
        err = tuning.relative_frequency_error[i]
        rows.append(ValidationRow(
            "Section 3.2.2 (goal of the issue)", f"tuned DMSDM mode {i + 1} vs our FE (Hz)",
            "within 1.5 % (Table 3.3: 1.4 %, 1.5 %)", f"{err:+.3%}", "1.5 %",
            "agrees" if abs(err) <= 0.015 else "differs", ""))
    # The alternative that keeps the FE mode shapes: static condensation onto the 7 stations.
    from rotorlab.rotor.modal import mac, modal_at_stations
    from rotorlab.rotor.reduction import guyan_reduce

    cond = guyan_reduce(fe_info["fe"], STATIONS)
    f_c, s_c = modal_at_stations(cond, STATIONS, 2)
    _, s_fe = modal_at_stations(fe_info["fe"], STATIONS, 2)
    mac_c = np.diag(mac(s_fe.T, s_c.T))
    rows.append(ValidationRow(
        "Section 3.2.2 (goal of the issue)", "7-station model by Guyan condensation of our FE: "
        "modes 1-2 error vs FE; MAC", "(not in the thesis)",
        f"{(f_c[0] / f_fe[0] - 1):+.2%}, {(f_c[1] / f_fe[1] - 1):+.2%}; "
        f"{mac_c[0]:.4f}, {mac_c[1]:.4f}", "1.5 %; MAC > 0.95",
        "agrees" if (abs(f_c[:2] / f_fe[:2] - 1).max() <= 0.015 and mac_c.min() > 0.95)
        else "differs",
        "The spring chain of eq 3.10 cannot reach MAC > 0.95: its first mode is single-signed "
        "(Perron-Frobenius for a grounded chain of positive springs), while the FE first mode has "
        "disk 1 moving against the overhung disk 2 (MAC of mode 1 is bounded by 0.85). The "
        "condensed 7x7 stiffness carries the coupling terms a chain lacks "
        "(rotorlab.rotor.reduction.guyan_reduce)."))
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.8))
    tuning.plot(ax=axes)
    axes[1].set_xlabel("station")
    report.figure(fig, "DMSDM tuning to the FE model: Pareto front and mode shapes.",
                  save_to=outdir / "dmsdm_tuning.png")

    # Figure 3.4: FRFs of both models at disks 1 and 2 (vertical).
    freqs = np.linspace(1.0, 250.0, 500 if not quick else 200)
    dm = build_dmsdm_model(tuned)
    fig, axes = plt.subplots(2, 1, figsize=(8, 5.5), sharex=True)
    peaks = {}
    for out, ls in (("disk1.v", "-"), ("disk2.v", "--")):
        r_fe = frf(fe_info["fe"], ["disk1.v"], [out], freqs)
        r_dm = frf(dm, ["disk1.v"], [out], freqs)
        for res, lab in ((r_fe, "FE"), (r_dm, "DMSDM")):
            h = res.data["H"].values[:, 0, 0]
            mag = np.abs(h)
            band = freqs < 60.0
            peaks[(lab, out)] = float(freqs[band][np.argmax(mag[band])])
            axes[0].semilogy(freqs, mag, ls, label=f"{lab} {out}")
            axes[1].plot(freqs, np.degrees(np.angle(h)), ls)
    for out in ("disk1.v", "disk2.v"):
        a, b = peaks[("FE", out)], peaks[("DMSDM", out)]
        rows.append(ValidationRow(
            "Figure 3.4", f"dominant FRF peak below 60 Hz, force disk 1 -> {out} (Hz): FE; DMSDM",
            "the first two modes dominate; both models agree there", f"{a:.1f}; {b:.1f}",
            "3 %", "agrees" if abs(b / a - 1) <= 0.03 else "differs",
            "Receptance from the direct frequency-domain solution of each model."))
    axes[0].set_ylabel("|receptance| (m/N)")
    axes[1].set_ylabel("phase (deg)")
    axes[1].set_xlabel("frequency (Hz)")
    axes[0].legend(fontsize=7)
    report.figure(fig, "Figure 3.4 counterpart: FRFs of the FE and the tuned DMSDM, force at "
                  "disk 1, response at disks 1 and 2 (vertical).", save_to=outdir / "frf_fe_dmsdm.png", interactive=True)
    return {"dmsdm_spec": tuned, "f_dmsdm": f_t, "f_dmsdm_untuned": f0, "mac": tuning.mac}


def _bearing_part(rows, report, bearing) -> dict:
    from rotorlab.rotor.bearing import cage_speed, static_deflection, varying_compliance_frequency

    vc = float(varying_compliance_frequency(60.0, bearing))
    cage = float(cage_speed(60.0, bearing))
    d = static_deflection(350.0, "-v", bearing)
    defl = float(np.linalg.norm(np.atleast_1d(d.deflection if hasattr(d, "deflection") else d)))
    rows.append(ValidationRow(
        "Eq 3.14, Table 3.4", "varying-compliance frequency at 60 Hz spin (Hz)",
        "Nb x cage speed (no number given)", f"{vc:.1f} (cage {cage:.2f} Hz)", "exact",
        "qualitative", "Computed from eq 3.14 with R_i = R_o - 2 R_ball."))
    rows.append(ValidationRow(
        "Table 3.4", "static deflection under 350 N (about the share of rotor weight) (um)",
        "(not reported)", f"{defl * 1e6:.2f}", "-", "qualitative",
        "Includes the 20 um radial clearance; quasi-static equilibrium of eq 3.17-3.20."))
    return {"vc_frequency_at_60hz": vc}


def _region_rms(res, station, direction, t0, t1) -> float:
    x = res.signal(station, direction)
    t = res.data.time_s.values
    sel = (t >= t0) & (t < t1)
    y = x[sel] - np.mean(x[sel])
    return float(np.sqrt(np.mean(y**2)))


def _runup_part(rows, report, outdir: Path, quick: bool, dm_info: dict, criticals) -> dict:
    import matplotlib.pyplot as plt

    from rotorlab.core.spec import read_toml
    from rotorlab.rotor.bearing import BallBearingSpec
    from rotorlab.rotor.crack import BreathingCrackSpec
    from rotorlab.rotor.dmsdm import build_dmsdm_model
    from rotorlab.rotor.runup.simulate import RunupSpec, simulate_runup

    cfg = read_toml(_data("chapter3_runup.toml"))
    bearing = BallBearingSpec.from_dict(cfg["bearing"])
    run_cfg = dict(cfg["runup"])
    if quick:
        run_cfg["rtol"] = 1e-6
        run_cfg["atol"] = 1e-10
    run_cfg["output_stations"] = ["disk1", "disk2"]
    rspec = RunupSpec.from_dict(run_cfg)
    tuned = dm_info["dmsdm_spec"]
    crack_cfg = dict(cfg["crack"])
    out = {}
    results = {}
    for bb in (False, True):
        model = build_dmsdm_model(tuned, nonlinear_bearing=bb)
        for depth in (0.0, 0.1, 0.4):
            crack = None
            if depth > 0:
                crack = BreathingCrackSpec.from_dict({**crack_cfg, "depth_ratio": depth})
            res = simulate_runup(model, rspec, bearing=bearing if bb else None, crack=crack)
            key = f"{'ball' if bb else 'linear'}_crack{int(depth * 100)}"
            res.save(outdir / f"runup_{key}.nc")
            results[key] = res
    # Regions from the criticals of the model actually simulated (not fixed times):
    f1, f2 = (float(criticals[0]), float(criticals[1])) if len(criticals) > 1 else (34.7, 45.5)
    prof = rspec.profile
    rate = (prof.end_hz - prof.start_hz) / prof.duration_s
    t_ii0 = 0.9 * (f1 / 2) / rate
    t_ii1 = 0.85 * f1 / rate
    out["regions_s"] = {"I": [0.0, t_ii0], "II": [t_ii0, t_ii1], "III": [t_ii1, prof.duration_s]}
    th_ii = thesis_value("chapter3.region_II_s")
    rows.append(ValidationRow(
        "Section 3.4", "region II (s)", f"{th_ii[0]}–{th_ii[1]}", f"{t_ii0:.2f}–{t_ii1:.2f}",
        "0.5 s", "agrees" if abs(t_ii0 - th_ii[0]) < 0.5 and abs(t_ii1 - th_ii[1]) < 0.5 else "differs",
        "Ours: from 0.9 x half the first critical to 0.85 x the first critical of the tuned model."))
    # Indicators: vertical/horizontal RMS in region II relative to healthy.
    for bb in ("linear", "ball"):
        h = results[f"{bb}_crack0"]
        for depth in (10, 40):
            c = results[f"{bb}_crack{depth}"]
            rv = _region_rms(c, "disk1", "v", t_ii0, t_ii1) / _region_rms(h, "disk1", "v", t_ii0, t_ii1)
            ru = _region_rms(c, "disk1", "u", t_ii0, t_ii1) / _region_rms(h, "disk1", "u", t_ii0, t_ii1)
            out[f"regionII_rms_ratio_{bb}_{depth}"] = {"v": rv, "u": ru}
            rows.append(ValidationRow(
                "Figure 3.7 / section 3.4", f"region-II RMS at disk 1, {depth} % crack / healthy, "
                f"{bb} bearing (v; u)", "vertical rises, horizontal unchanged",
                f"{rv:.2f}; {ru:.2f}", "v > 1.05, |u - 1| < v - 1", "qualitative"
                if (rv > 1.05 and abs(ru - 1) < rv - 1) else "differs",
                "Crack in spring k7 (bearing 2 - disk 2). In our model the rotated stiffness loss "
                "T K_R T^-1 (eq 3.30) acting on the vertical static deflection has horizontal "
                "components too, so the horizontal response also grows; the thesis's eq "
                "3.31-3.34 carry inconsistent signs on the cross terms, which may explain why "
                "its horizontal response stays flat."))
        peak_h = float(np.max(np.abs(h.signal("disk1", "v"))))
        peak_c = float(np.max(np.abs(results[f"{bb}_crack40"].signal("disk1", "v"))))
        rows.append(ValidationRow(
            "Figure 3.7", f"peak vertical response at disk 1, 40 % crack / healthy, {bb} bearing",
            "much larger in resonance", f"{peak_c / peak_h:.2f}", "> 1", "qualitative"
            if peak_c > peak_h else "differs",
            "Our depth law (Papadopoulos-Dimarogonas compliance smeared over the 146 mm segment) "
            "gives small stiffness losses, so the resonance peaks, driven by the unbalance, "
            "barely change; the thesis does not state its law or loss values."))
    # Figures: responses and spectrograms.
    fig, axes = plt.subplots(2, 1, figsize=(9, 5.5), sharex=True)
    for key, ls in (("ball_crack0", "-"), ("ball_crack40", "-")):
        r = results[key]
        for ax, dr in zip(axes, ("u", "v"), strict=True):
            ax.plot(r.data.time_s, r.signal("disk1", dr) * 1e6, lw=0.5, ls=ls, label=key)
            ax.set_ylabel(f"disk 1 {dr} (um)")
    for ax in axes:
        for t in (t_ii0, t_ii1):
            ax.axvline(t, color="k", lw=0.6, ls=":")
    axes[0].legend(fontsize=7)
    axes[1].set_xlabel("time (s)")
    report.figure(fig, "Figure 3.7 counterpart: horizontal and vertical run-up responses at disk 1, "
                  "healthy vs 40 % crack, ball bearing; dotted lines bound region II.",
                  save_to=outdir / "runup_responses.png", interactive=True)
    fig, axes = plt.subplots(2, 3, figsize=(13, 6.5), sharex=True, sharey=True)
    for i, bb in enumerate(("linear", "ball")):
        for j, depth in enumerate((0, 10, 40)):
            sp = results[f"{bb}_crack{depth}"].spectrogram("disk1", "v", fmax_hz=150.0)
            sp.plot(ax=axes[i, j], orders=(1, 2, 3))
            axes[i, j].set_title(f"{bb} bearing, crack {depth} %", fontsize=9)
    report.figure(fig, "Figures 3.8/3.9 counterpart: spectrograms of the vertical response at "
                  "disk 1 during the run-up; order lines 1X–3X dashed.",
                  save_to=outdir / "runup_spectrograms.png", interactive=True)
    out["wall_time_s"] = {k: float(r.data.attrs.get("wall_time_s", np.nan)) for k, r in results.items()}
    return out


def run(outdir: str | Path, *, quick: bool = False) -> CaseOutput:
    """Run the chapter-3 case studies, writing data files into ``outdir``.

    Parameters
    ----------
    outdir : path
        Directory for the data files (created).
    quick : bool
        Coarser settings (fewer Campbell speeds, smaller tuning population, rtol 1e-6).
    """
    from rotorlab.core.spec import read_toml
    from rotorlab.rotor.bearing import BallBearingSpec

    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    rows: list[ValidationRow] = []
    report = Report("Chapter 3 — flexible rotor with ball bearing and breathing crack")
    report.section("Finite-element rotor", "Timoshenko elements, rigid disks, flexible pedestals, "
                   "coupling, Rayleigh damping; layout documented in chapter3_rotor.toml.")
    fe_info = _fe_part(rows, report, outdir, quick)
    report.section("Discrete mass-spring-damper model", "Seven masses per plane (eq 3.10-3.11); "
                   "shaft springs from strength of materials, then tuned to our FE model.")
    dm_info = _dmsdm_part(rows, report, outdir, quick, fe_info)
    bearing = BallBearingSpec.from_dict(read_toml(_data("chapter3_runup.toml"))["bearing"])
    report.section("Ball bearing 6014", None)
    b_info = _bearing_part(rows, report, bearing)
    report.section("Run-up 0 -> 60 Hz in 15 s", "DMSDM tuned to the FE model, gravity, unbalance "
                   "on disk 2, breathing crack in the shaft between bearing 2 and disk 2.")
    from rotorlab.rotor.dmsdm import build_dmsdm_model
    from rotorlab.rotor.modal import modal_at_stations

    dm_model = build_dmsdm_model(dm_info["dmsdm_spec"])
    f_dm, _ = modal_at_stations(dm_model, STATIONS, 2)
    r_info = _runup_part(rows, report, outdir, quick, dm_info, f_dm)
    report.section("Validation table")
    report.table([r.__dict__ for r in rows])
    summary = {
        "fe_frequencies_hz": fe_info["f_fe"].tolist(),
        "campbell_criticals_hz": fe_info["criticals_hz"],
        "dmsdm_untuned_frequencies_hz": dm_info["f_dmsdm_untuned"][:5].tolist(),
        "dmsdm_tuned_frequencies_hz": dm_info["f_dmsdm"][:5].tolist(),
        "dmsdm_mac": dm_info["mac"].tolist(),
        **b_info,
        **r_info,
    }
    return CaseOutput("chapter3", rows, report, summary)
