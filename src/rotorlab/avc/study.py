"""The chapter-5 AVC study as one call: designs, simulations, measured goals, results.

:func:`run_avc_study` chains the analyses of :mod:`rotorlab.avc.design` for an
:class:`~rotorlab.avc.design.AvcSpec` and returns labelled results
(:class:`AvcFrequencyResult`, :class:`AvcTimeResult`, :class:`AvcSpectrumResult`) and a
JSON-safe summary of every measured figure.  The CLI (``rotorlab avc``) and the thesis case
runner (:mod:`rotorlab.cases.chapter5`) both call it.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from rotorlab.avc import design as avc
from rotorlab.avc import simulation as sim
from rotorlab.core.result import Result, jsonable

__all__ = ["AvcFrequencyResult", "AvcTimeResult", "AvcSpectrumResult", "AvcStudy",
           "run_avc_study", "db"]


def db(ratio: float) -> float:
    """20 log10 of an amplitude ratio (dB)."""
    return float(20 * np.log10(max(float(ratio), 1e-300)))


class AvcFrequencyResult(Result):
    """Unbalance responses versus speed (``freq_hz``) per ``case`` and ``channel`` (m or A)."""

    def summary(self) -> dict:
        a = self.data["amplitude"]
        return jsonable({str(c): {str(ch): float(a.sel(case=c, channel=ch).max())
                                  for ch in a["channel"].values} for c in a["case"].values})

    def plot(self, ax=None):
        import matplotlib.pyplot as plt

        if ax is None:
            _, ax = plt.subplots(1, 3, figsize=(12, 3.6))
        a = self.data["amplitude"]
        f = self.data["freq_hz"].values
        for k, ch in enumerate(a["channel"].values):
            for c in a["case"].values:
                y = a.sel(case=c, channel=ch).values
                ax[k].semilogy(f, (1e6 * y) if ch != "current" else y, label=str(c))
            ax[k].set_xlabel("speed (Hz)")
            ax[k].set_ylabel(f"{ch} ({'A' if ch == 'current' else 'um'})")
        ax[0].legend(fontsize=7)
        return ax


class AvcTimeResult(Result):
    """Time responses (``time_s``) per ``case``: ``x_disk1``, ``x_disk2`` (m), ``current`` (A)."""

    def summary(self) -> dict:
        d = self.data
        return jsonable({str(c): {"peak_disk1_um": 1e6 * float(np.abs(d["x_disk1"].sel(case=c)).max()),
                                  "peak_current_a": float(np.abs(d["current"].sel(case=c)).max())}
                         for c in d["case"].values})

    def plot(self, ax=None):
        import matplotlib.pyplot as plt

        if ax is None:
            _, ax = plt.subplots(2, 1, figsize=(9, 5), sharex=True)
        t = self.data["time_s"].values
        for c in self.data["case"].values:
            ax[0].plot(t, 1e6 * self.data["x_disk1"].sel(case=c).values, lw=0.6, label=str(c))
            ax[1].plot(t, self.data["current"].sel(case=c).values, lw=0.6, label=str(c))
        ax[0].set_ylabel("disk 1 (um)")
        ax[1].set_ylabel("current (A)")
        ax[1].set_xlabel("time (s)")
        ax[0].legend(fontsize=7)
        return ax


class AvcSpectrumResult(Result):
    """Amplitude spectra (``freq_hz``) of the control current per ``case`` (A)."""

    def summary(self) -> dict:
        return jsonable(self.data.attrs.get("lines", {}))

    def plot(self, ax=None):
        import matplotlib.pyplot as plt

        if ax is None:
            _, ax = plt.subplots(figsize=(8, 3.5))
        f = self.data["freq_hz"].values
        for c in self.data["case"].values:
            ax.semilogy(f, np.maximum(self.data["amplitude"].sel(case=c).values, 1e-9), label=str(c))
        ax.set_xlabel("frequency (Hz)")
        ax.set_ylabel("control current amplitude (A)")
        ax.legend(fontsize=7)
        return ax


@dataclass
class AvcStudy:
    """Everything the study produced."""

    summary: dict[str, Any]
    results: dict[str, Result] = field(default_factory=dict)
    design: Any = None


def _time_result(sims: dict, spec) -> AvcTimeResult:
    import xarray as xr

    cases = list(sims)
    t = sims[cases[0]].data["time_s"].values
    x1 = np.stack([sims[c].data["y"].values[:, 0] for c in cases])
    x2 = np.stack([sims[c].data["y"].values[:, 1] for c in cases])
    cu = np.stack([sims[c].data["u_applied"].values[:, 0] for c in cases])
    ds = xr.Dataset({"x_disk1": (("case", "time_s"), x1), "x_disk2": (("case", "time_s"), x2),
                     "current": (("case", "time_s"), cu),
                     "speed_hz": ("time_s", sims[cases[0]].data["speed_hz"].values)},
                    coords={"case": cases, "time_s": t})
    return AvcTimeResult(ds, spec=spec)


def _lines(u, fs, t0, f0, hs=(1, 2, 3, 4)):
    return {f"{h}X": float(v) for h, v in zip(hs, sim.harmonic_amplitudes(u, fs, f0, hs, t0), strict=True)}


def run_avc_study(spec: avc.AvcSpec, *, quick: bool = False, parts=("all",)) -> AvcStudy:
    """Run the chapter-5 study.

    Parameters
    ----------
    spec : AvcSpec
        Configuration.
    quick : bool
        Shorter simulations and coarser grids (tests, smoke runs).
    parts : sequence of str
        ``"all"`` or a subset of ``"design"``, ``"feedforward"``, ``"anf"``, ``"ramp"``,
        ``"misalignment"``, ``"cancellation"`` (the design always runs).

    Returns
    -------
    AvcStudy
    """
    import xarray as xr

    from rotorlab.control.adaptive import lms_sensitivity
    from rotorlab.control.estimators import AdaptiveNotchFilter, anf_bias

    want = set(parts)
    every = "all" in want
    fs = spec.fs_hz
    s: dict[str, Any] = {"config": spec.to_dict()}
    res: dict[str, Result] = {}
    avc.check_open_loop_range(spec.plant, n_grid=3)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", FutureWarning)
        des = avc.design_mu(spec)
    plant = des.plant
    s["plant"] = {"natural_frequencies_hz": (plant.omega / (2 * np.pi)).tolist(),
                  "damping_ratios": plant.zeta.tolist(), "k_i_N_per_A": plant.k_i,
                  "k_x_N_per_m": plant.k_x, "n_states": plant.n_states}
    s["mu_design"] = des.summary()
    grid = avc.robust_grid_check(spec, des.reduced_d, n_grid=3 if quick else spec.grid_points)
    grid_full = avc.robust_grid_check(spec, des.controller_d, n_grid=3 if quick else spec.grid_points)
    s["robust_grid_simulation"] = sim.robust_grid_simulation(
        spec, des.reduced_d, "hybrid", n_grid=2 if quick else 3, t_end_s=6.0 if quick else 10.0)
    s["robust_grid"] = {"reduced": {k: grid[k] for k in ("stable", "worst", "worst_radius",
                                                          "n_modes_check")},
                        "full": {k: grid_full[k] for k in ("stable", "worst", "worst_radius")},
                        "n_points": len(grid["grid"])}
    # ---- mu versus derivative (Figure 5.11)
    f = np.linspace(5.0, 0.45 * fs, 300 if quick else 700)
    me = spec.unbalance_me
    kd, Kder, matched, ro = avc.match_derivative(plant, des.reduced_d, f, me)
    cases = {"open loop": None, f"mu (order {des.order_full})": des.controller_d,
             f"mu reduced (order {des.order_reduced})": des.reduced_d, "derivative": Kder}
    amp = np.stack([avc.unbalance_response(plant, K, f, me) for K in cases.values()])
    chans = list(plant.output_names) + ["current"]
    res["frequency"] = AvcFrequencyResult(xr.Dataset(
        {"amplitude": (("case", "freq_hz", "channel"), amp)},
        coords={"case": list(cases), "freq_hz": f, "channel": chans}), spec=spec)
    pk = amp.max(axis=1)                                  # (case, channel)
    i_mu, i_d = 2, 3
    s["mu_vs_derivative"] = {
        "kd_A_s_per_um": kd, "matched_disk1": matched, "rolloff_hz": ro,
        "peak_disk1_um": {c: 1e6 * float(pk[j, 0]) for j, c in enumerate(cases)},
        "peak_disk2_um": {c: 1e6 * float(pk[j, 1]) for j, c in enumerate(cases)},
        "peak_force_N": {c: plant.k_i * float(pk[j, 2]) for j, c in enumerate(cases)},
        "disk2_reduction_mu_vs_derivative": float(1 - pk[i_mu, 1] / pk[i_d, 1]),
        "force_ratio_mu_over_derivative": float(pk[i_mu, 2] / pk[i_d, 2]),
    }
    Kd = des.reduced_d
    # ---- conventional AFFC at 20 Hz and off-frequency (Figure 5.3)
    if every or "feedforward" in want:
        T = 12.0 if quick else 40.0
        rows = {}
        base = sim.simulate_avc(spec, "open", None, plant, t_end_s=T, ramp=False,
                                misalignment=False)
        a0 = sim.harmonic_amplitudes(base.data["y"].values[:, 0], fs, spec.speed_hz, (1,),
                                     T - 4.0)[0]
        affc, _, g = sim._affc(spec, plant, None, spec.speed_hz, (1,))
        for df in (0.0, 0.005, 0.05):
            fa = spec.speed_hz - df
            r = sim.simulate_avc(spec, "affc", None, plant, t_end_s=T, ramp=False,
                                 misalignment=False, actual_speed_hz=fa,
                                 design_freq_hz=spec.speed_hz)
            ref = sim.simulate_avc(spec, "open", None, plant, t_end_s=T, ramp=False,
                                   misalignment=False, actual_speed_hz=fa) if df else base
            y = r.data["y"].values[:, 0]
            a = sim.harmonic_amplitudes(y, fs, fa, (1,), T - 4.0)[0]
            ar = sim.harmonic_amplitudes(ref.data["y"].values[:, 0], fs, fa, (1,), T - 4.0)[0]
            sens = lms_sensitivity(g, fs, spec.speed_hz, affc.mu, affc.plant_phase, (1,))
            an = abs(complex(sens(np.exp(2j * np.pi * fa / fs))))
            rows[f"{fa:g} Hz"] = {"residual_db": db(a / ar), "analytic_db": db(an) if an > 0
                                  else -300.0, "open_loop_um": 1e6 * ar}
        s["conventional_affc"] = rows
        s["conventional_affc"]["open_loop_1x_um_at_design"] = 1e6 * a0
    # ---- ANF error at 200 Hz (Figure 5.5)
    if every or "anf" in want:
        freqs = np.array([5, 10, 20, 30, 40, 50, 60, 70, 80], float)
        freqs = freqs[freqs < 0.45 * fs]
        est = []
        for fr in freqs:
            anf = AdaptiveNotchFilter(fs, fr * 0.9, xi=0.1, gamma=20.0)
            t = np.arange(0, 4.0 if quick else 10.0, 1 / fs)
            est.append(float(anf.run(np.sin(2 * np.pi * fr * t))[-1]))
        s["anf"] = {"freq_hz": freqs.tolist(), "estimate_hz": est,
                    "predicted_hz": [float(anf_bias(fr, fs)) for fr in freqs],
                    "error_percent": [100 * (e - fr) / fr for e, fr in zip(est, freqs, strict=True)]}
    # ---- ramp 20 -> 25 Hz (Figures 5.4, 5.12) with misalignment
    if every or "ramp" in want:
        T = spec.t_end_s
        sims = {"open": sim.simulate_avc(spec, "open", None, plant, t_end_s=T),
                # the conventional AFFC of Figure 5.2a runs without feedback
                "affc_tracking": sim.simulate_avc(spec, "affc_tracking", None, plant, t_end_s=T)}
        for m in ("feedback", "hybrid"):
            sims[m] = sim.simulate_avc(spec, m, Kd, plant, t_end_s=T)
        res["ramp"] = _time_result(sims, spec)
        t = sims["open"].data["time_s"].values
        win = (t >= spec.ramp_start_s) & (t < min(spec.ramp_end_s + 2.0, t[-1] + 1))
        y = {m: 1e6 * sims[m].data["y"].values[:, 0] for m in sims}
        f1 = spec.ramp_to_hz
        t_a = spec.ramp_end_s + 2.0
        one_x = {m: sim.harmonic_amplitudes(y[m], fs, f1, (1,), t_a, t_a + 1.0)[0] for m in sims}
        t_e = max(t[-1] - 2.0, spec.ramp_end_s)
        one_x_end = {m: sim.harmonic_amplitudes(y[m], fs, f1, (1,), t_e)[0] for m in sims}
        s["ramp"] = {
            "peak_disk1_um": {m: float(np.abs(y[m][win]).max()) for m in sims},
            "peak_reduction": {m: float(1 - np.abs(y[m][win]).max() / np.abs(y["open"][win]).max())
                               for m in sims},
            "one_x_reduction_db_2s_after": {m: db(one_x[m] / one_x["open"]) for m in sims},
            "one_x_reduction_db_end": {m: db(one_x_end[m] / one_x_end["open"]) for m in sims},
            "supervisor_restarts": sims["hybrid"].data.attrs.get("supervisor_restarts", []),
            "peak_current_A": {m: float(np.abs(sims[m].data["u_applied"].values).max())
                               for m in sims},
        }
    # ---- misalignment at 20 Hz steady and crack: reductions and control spectra (Fig 5.13)
    if every or "misalignment" in want:
        T = 12.0 if quick else 20.0
        t0 = T - (4.0 if quick else 8.0)
        runs = {
            "misalignment open": sim.simulate_avc(spec, "open", None, plant, t_end_s=T, ramp=False),
            "misalignment hybrid": sim.simulate_avc(spec, "hybrid", Kd, plant, t_end_s=T, ramp=False),
        }
        cspec = spec.replace(crack_force=spec.crack_force or spec.plant.misalignment_force)
        runs["crack open"] = sim.simulate_avc(cspec, "open", None, plant, t_end_s=T, ramp=False,
                                              misalignment=False, crack=True)
        runs["crack hybrid"] = sim.simulate_avc(cspec, "hybrid", Kd, plant, t_end_s=T,
                                                ramp=False, misalignment=False, crack=True)
        f0 = spec.speed_hz
        red = {}
        for kind in ("misalignment", "crack"):
            ao = sim.harmonic_amplitudes(runs[f"{kind} open"].data["y"].values[:, 0], fs, f0,
                                         (1, 2, 3), t0)
            ah = sim.harmonic_amplitudes(runs[f"{kind} hybrid"].data["y"].values[:, 0], fs, f0,
                                         (1, 2, 3), t0)
            red[kind] = {f"{h}X": {"open_um": 1e6 * float(o), "hybrid_um": 1e6 * float(c),
                                   "reduction_db": db(c / o) if o > 1e-15 else None}
                         for h, o, c in zip((1, 2, 3), ao, ah, strict=True)}
        spectra, lines = [], {}
        for kind in ("misalignment", "crack"):
            u = runs[f"{kind} hybrid"].data["u_applied"].values[:, 0]
            fr, A = sim.control_spectrum(u, fs, t0)
            spectra.append(A)
            lines[kind] = _lines(u, fs, t0, f0)
        res["control_spectrum"] = AvcSpectrumResult(xr.Dataset(
            {"amplitude": (("case", "freq_hz"), np.stack(spectra))},
            coords={"case": ["misalignment", "crack"], "freq_hz": fr}, attrs={"lines": lines}),
            spec=spec)
        s["misalignment"] = {"reduction": red, "control_lines_A": lines}
    if every or "cancellation" in want:
        s["cancellation"] = avc.cancellation_study(plant, fs)
    # ---- goals
    g = {}
    if "ramp" in s:
        r = s["ramp"]
        g["steady_1x_30db_within_2s"] = {"measured_db": r["one_x_reduction_db_2s_after"]["hybrid"],
                                         "met": r["one_x_reduction_db_2s_after"]["hybrid"] <= -30.0}
        g["ramp_peak_50_percent"] = {"measured": r["peak_reduction"]["hybrid"],
                                     "met": r["peak_reduction"]["hybrid"] >= 0.5}
    sim_ok = s["robust_grid_simulation"]["all_bounded"]
    rm = des.rs_real_margin or {}
    g["robust_stability"] = {"mixed_mu": des.rs_mixed_mu, "grid_stable": grid["stable"],
                             "grid_simulation_bounded": sim_ok,
                             "real_margin_alpha": rm.get("alpha"),
                             "met": bool(des.rs_mixed_mu < 1.0 and grid["stable"] and sim_ok
                                         and rm.get("robustly_stable", True))}
    s["goals"] = g
    return AvcStudy(jsonable(s), res, des)
