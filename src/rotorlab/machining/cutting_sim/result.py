"""Result of :func:`~rotorlab.machining.cutting_sim.simulate_cutting`: records, per-revolution
statistics and the summary (actuator use against its limits, divergence, chatter, surface)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from rotorlab.core.result import Result, jsonable
from rotorlab.machining.cutting_sim import kernel as K

__all__ = ["CuttingSimResult", "build_result", "chatter_indicator"]

_STOP = {K.OK: "completed", K.DIVERGED: "diverged", K.GAP_CLOSED: "actuator gap closed"}


def build_result(pr, rec, rev, acc, code, done, seed) -> CuttingSimResult:
    """Assemble the xarray Dataset from the kernel outputs."""
    import xarray as xr

    p = pr["plant"]
    nd, ny, nu, nf = p.n_d, p.n_y, p.n_u, p.n_f
    rec = rec[np.isfinite(rec[:, 0])]
    rev = rev[np.isfinite(rev[:, 1])]
    c = 5
    sl = {}
    for name, size in (("d_m", nd), ("y", ny), ("u_cmd_n", nu), ("current_a", nu), ("voltage_v", nu),
                       ("f_act_n", nu), ("gap_m", nu), ("f_cut_n", nf)):
        sl[name] = rec[:, c:c + size]
        c += size
    t = rec[:, 0]
    dims = {"d_m": "edge", "y": "sensor", "u_cmd_n": "actuator", "current_a": "actuator",
            "voltage_v": "actuator", "f_act_n": "actuator", "gap_m": "actuator",
            "f_cut_n": "force"}
    units = {"d_m": "m", "y": "sensor units", "u_cmd_n": "N", "current_a": "A", "voltage_v": "V",
             "f_act_n": "N", "gap_m": "m", "f_cut_n": "N"}
    vars_ = {k: (("time_s", dims[k]), v, {"units": units[k]}) for k, v in sl.items()}
    vars_.update({
        "p_m": (("time_s",), rec[:, 1], {"units": "m", "long_name": "edge displacement along the chip"}),
        "h_m": (("time_s",), rec[:, 2], {"units": "m", "long_name": "chip thickness"}),
        "surface_error_m": (("time_s",), rec[:, 3], {"units": "m", "long_name": "material left (+) "
                                                     "relative to the nominal surface"}),
        "s": (("time_s",), rec[:, 4], {"long_name": "scheduling variable"}),
    })
    for i, name in enumerate(K.REV_COLS):
        vars_[f"rev_{name}"] = (("rev",), rev[:, i])
    vars_["rev_d_start_m"] = (("rev", "edge"), rev[:, K.REV_D0:K.REV_D0 + nd], {"units": "m"})
    a = pr["act"]
    act = pr["actuator"]
    ctrl = pr["controller"]
    n_done = max(acc[7], 1.0)
    attrs = {
        "speed_rpm": pr["speed_rpm"], "depth_m": pr["depth_m"], "feed_m_per_rev": pr["feed_m_per_rev"],
        "revolution_s": pr["T"], "dt_s": pr["dt"], "steps_per_rev": pr["N"], "record_every": pr["record_every"],
        "n_steps_requested": pr["n_steps"], "n_steps_done": done, "seed": -1 if seed is None else int(seed),
        "contact": pr["geometry"].contact, "controller_ts_s": None if ctrl is None else float(ctrl.Ts),
        "fractional": ctrl is not None and ctrl.fractional is not None,
        "actuator_mode": "none" if act is None else act.mode,
        "diverged": code != K.OK, "stop_reason": _STOP[code],
        "diverged_time_s": done * pr["dt"] if code != K.OK else None,
        "force_limit_n": None if not math.isfinite(a["f_lim"]) or act is None or act.mode != "ideal" else a["f_lim"],
        "current_limit_a": None if act is None or not math.isfinite(a["i_lim"]) or act.mode == "ideal" else a["i_lim"],
        "voltage_limit_v": None if act is None or not math.isfinite(a["v_lim"]) else a["v_lim"],
        "peak_force_n": acc[0], "rms_force_n": math.sqrt(acc[1] / (n_done * max(nu, 1))),
        "peak_current_a": acc[2], "rms_current_a": math.sqrt(acc[3] / (n_done * max(nu, 1))),
        "peak_voltage_v": acc[4], "rms_voltage_v": math.sqrt(acc[5] / (n_done * max(nu, 1))),
        "peak_command_n": acc[11], "saturation_fraction": acc[6] / n_done,
        "peak_cutting_force_n": acc[8], "peak_displacement_m": acc[9], "in_cut_fraction": acc[10] / n_done,
        "current_model": "none" if act is None else ("linear equivalent F/k_i" if act.mode == "ideal"
                                                      else act.mode),
        "noise_std": pr["noise_std"].tolist(),
    }
    ds = xr.Dataset(vars_, coords={"time_s": t, "rev": np.arange(rev.shape[0])}, attrs=attrs)
    return CuttingSimResult(ds)


def chatter_indicator(p_start, p_min, p_max) -> dict[str, float]:
    """Non-synchronous motion from once-per-revolution samples (a Poincare section).

    Forced (revolution-periodic) motion repeats every revolution, so the once-per-revolution
    samples ``p_start`` of the edge displacement do not move; chatter (or a transient) makes them
    wander.  ``spread = rms(diff(p_start)) / (sqrt 2 * mean(p_max - p_min))`` compares the
    revolution-to-revolution change with the motion inside a revolution (differences make it
    insensitive to a slow drift such as the static deflection along a shaft); ``growth`` is the
    per-revolution factor of the within-revolution peak-to-peak ``p_max - p_min``
    (log-linear fit; < 1 decays).

    Returns
    -------
    dict
        ``spread`` (-), ``growth_per_rev`` (-), ``growth_lower`` (-, the growth factor's lower
    bound: the fitted log-slope minus three standard errors, so that a stationary noisy
    vibration is not read as growth), ``amplitude_m`` (mean half peak-to-peak, m).
    """
    ps, lo, hi = (np.asarray(a, float) for a in (p_start, p_min, p_max))
    nan = float("nan")
    if ps.size < 3:
        return {"spread": nan, "growth_per_rev": nan, "growth_lower": nan, "amplitude_m": nan}
    ptp = hi - lo
    size = max(float(np.mean(ptp)), 1e-300)
    spread = float(np.sqrt(np.mean(np.diff(ps) ** 2)) / (math.sqrt(2.0) * size))
    k = np.arange(ptp.size, dtype=float)[ptp > 0]
    y = np.log(ptp[ptp > 0])
    growth = lower = nan
    if k.size >= 2:
        slope, icept = np.polyfit(k, y, 1)
        growth = float(np.exp(slope))
        if k.size >= 3:
            resid = y - (slope * k + icept)
            se = math.sqrt(float(resid @ resid) / (k.size - 2) / float(((k - k.mean()) ** 2).sum()))
            lower = float(np.exp(slope - 3.0 * se))
        else:
            lower = growth
    return {"spread": spread, "growth_per_rev": growth, "growth_lower": lower,
            "amplitude_m": 0.5 * size}


class CuttingSimResult(Result):
    """Records (every ``record_every`` steps) and per-revolution statistics of a cutting run.

    ``data`` variables over ``time_s``: ``d_m`` (edge, m), ``y`` (sensor), ``u_cmd_n``,
    ``current_a``, ``voltage_v``, ``f_act_n``, ``gap_m`` (actuator: displacement ``Ca x``), ``f_cut_n`` (force, N), ``p_m``, ``h_m``,
    ``surface_error_m`` (m), ``s``; over ``rev``: ``rev_<name>`` for the per-revolution columns
    (``p_start``, ``p_min``, ``p_max``, ``h_min``, ``h_max``, ``surf_mean``, ``surf_min``,
    ``surf_max``, ``f_act_max``, ``f_act_rms``, ``current_max``, ``voltage_max``, ``f_cut_max``,
    ``sat_fraction``, ``h_fluct_rms``: RMS of the chip-thickness fluctuation ``h - feed``) and
    ``rev_d_start_m``. Peaks and RMS in ``attrs`` cover every step.
    """

    @property
    def diverged(self) -> bool:
        """True if the run was stopped (divergence or closed actuator gap)."""
        return bool(self.data.attrs["diverged"])

    def revolutions(self, last_fraction: float = 0.5) -> slice:
        """Slice of the last ``last_fraction`` of the complete revolutions."""
        n = self.data.sizes["rev"]
        return slice(n - max(int(round(n * last_fraction)), min(n, 3)), n)

    def chatter(self, last_fraction: float = 0.5, threshold: float = 0.02,
                growth_tol: float = 2e-3) -> dict[str, Any]:
        """:func:`chatter_indicator` over the last part of the run with a verdict.

        Chatter: the run diverged, or the once-per-revolution spread exceeds ``threshold`` and
        either the vibration grows significantly (``growth_lower > 1 + growth_tol``: the growth
        factor minus three standard errors of its fit) or the tool leaves the cut (some chip
        ``h <= 0``: the fly-over limit cycle).  A decaying transient or a stationary noise-driven
        vibration that keeps the tool in the cut is not chatter (regression: a stationary run
        with probe noise once fitted growth 1.0024 and was flagged).  Also returns
        ``left_cut`` and ``frequency_hz``, the largest non-synchronous peak of the recorded edge
        displacement (:func:`rotorlab.signal.indicators.dominant_chatter_frequency`; NaN when the
        record is too short or too coarse).
        """
        sl = self.revolutions(last_fraction)
        d = self.data
        ind = chatter_indicator(d["rev_p_start"].values[sl], d["rev_p_min"].values[sl], d["rev_p_max"].values[sl])
        left = bool(np.any(d["rev_h_min"].values[sl] <= 0.0))
        chat = self.diverged or (ind["spread"] > threshold and (ind["growth_lower"] > 1 + growth_tol or left))
        return {**ind, "left_cut": left, "chatter": bool(chat), "frequency_hz": self._frequency(last_fraction)}

    def _frequency(self, last_fraction: float) -> float:
        from rotorlab.signal.indicators import dominant_chatter_frequency

        a = self.data.attrs
        t = self.data["time_s"].values
        p = self.data["p_m"].values
        sel = t >= t[-1] * (1 - last_fraction) if t.size else t
        fs = 1.0 / (a["dt_s"] * a["record_every"])
        if sel.sum() < 64 or not np.all(np.isfinite(p[sel])):
            return float("nan")
        try:
            return float(dominant_chatter_frequency(p[sel] - p[sel].mean(), fs, 1.0 / a["revolution_s"]))
        except ValueError:
            return float("nan")

    def summary(self) -> dict[str, Any]:
        """Actuator peaks/RMS vs limits, saturation, divergence, chatter and surface-error figures.

        Surface figures use the last half of the complete revolutions: ``surface_error_mean_m``
        (material left on average), ``surface_error_std_m`` (spread of the per-revolution means),
        ``surface_peak_to_valley_m``.
        """
        a = self.data.attrs
        d = self.data
        sl = self.revolutions(0.5)
        out = {k: a[k] for k in ("speed_rpm", "depth_m", "feed_m_per_rev", "steps_per_rev", "dt_s",
                                 "controller_ts_s", "actuator_mode", "current_model", "contact",
                                 "diverged", "stop_reason", "diverged_time_s", "peak_force_n", "rms_force_n",
                                 "force_limit_n", "peak_command_n", "peak_current_a", "rms_current_a",
                                 "current_limit_a", "peak_voltage_v", "rms_voltage_v", "voltage_limit_v",
                                 "saturation_fraction", "peak_cutting_force_n", "peak_displacement_m",
                                 "in_cut_fraction")}
        out["kind"] = self.kind
        out["simulated_s"] = a["n_steps_done"] * a["dt_s"]
        for name, lim, peak in (("force", "force_limit_n", "peak_force_n"),
                                ("current", "current_limit_a", "peak_current_a"),
                                ("voltage", "voltage_limit_v", "peak_voltage_v")):
            out[f"{name}_peak_over_limit"] = None if a[lim] is None else a[peak] / a[lim]
        if d.sizes["rev"] >= 3:
            ch = self.chatter()
            out.update({"chatter": ch["chatter"], "once_per_rev_spread": ch["spread"],
                        "growth_per_rev": ch["growth_per_rev"], "vibration_amplitude_m": ch["amplitude_m"],
                        "tool_left_cut": ch["left_cut"], "chatter_frequency_hz": ch["frequency_hz"]})
            sm = d["rev_surf_mean"].values[sl]
            out.update({"surface_error_mean_m": float(np.mean(sm)), "surface_error_std_m": float(np.std(sm)),
                        "surface_peak_to_valley_m": float(np.max(d["rev_surf_max"].values[sl])
                                                          - np.min(d["rev_surf_min"].values[sl]))})
        else:
            out.update({"chatter": bool(a["diverged"]), "once_per_rev_spread": None, "growth_per_rev": None,
                        "vibration_amplitude_m": None, "tool_left_cut": None, "chatter_frequency_hz": None, "surface_error_mean_m": None, "surface_error_std_m": None,
                        "surface_peak_to_valley_m": None})
        return jsonable(out)

    def plot(self, ax=None):
        """Edge displacement along the chip (um) and, if present, the actuator force (N)."""
        import matplotlib.pyplot as plt

        if ax is None:
            _, ax = plt.subplots(figsize=(7, 3))
        t = self.data["time_s"].values
        ax.plot(t, 1e6 * self.data["p_m"].values, lw=0.5, label="edge displacement (um)")
        ax.set_xlabel("time (s)")
        ax.set_ylabel("p (um)")
        if self.data.sizes.get("actuator", 0):
            ax2 = ax.twinx()
            ax2.plot(t, self.data["f_act_n"].values[:, 0], lw=0.5, color="tab:red", label="actuator force")
            ax2.set_ylabel("actuator force (N)")
        a = self.data.attrs
        ax.set_title(f"{a['speed_rpm']:.0f} rpm, depth {1e3 * a['depth_m']:.3g} mm"
                     + (" (diverged)" if a["diverged"] else ""), fontsize=9)
        return ax
