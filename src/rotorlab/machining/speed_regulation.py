"""Spindle-speed regulation: move a chattering milling process into a stable lobe pocket.

When chatter is detected at ``(speed, depth)`` (here by the once-per-revolution spread of the
simulated tool motion, thesis section 9.6.3), the lobes of the process
(:func:`rotorlab.stability.lobes.lobes`) over a speed window give the speeds that are stable at
this depth with a margin; the pocket nearest the current speed is chosen and, inside it, the
speed either where the critical depth is largest (``choose="peak"``, the most robust to
model error; Smith & Tlusty 1992 pick the tooth-passing frequency from the chatter frequency
instead) or, by default (``choose="min_vibration"``), the candidate speed of the pocket whose
simulated forced vibration is smallest (section 9.4: inside a pocket the amplitude varies a lot
and should be kept minimal for the surface finish). The new speed is then verified by
simulation: the chatter must disappear (thesis conclusion: "an algorithm
... so that a system can be dragged to the chatter-free zone", sections 1.x and 9.8).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from rotorlab.core.errors import ParameterError, message
from rotorlab.core.result import Result, jsonable
from rotorlab.machining.spec import MillingSpec

__all__ = ["stable_pockets", "regulate_speed", "SpeedRegulationResult", "choose_speed", "regulate_closed_loop",
           "RegulationRunResult"]


def stable_pockets(speeds_rpm, stable) -> list[tuple[int, int]]:
    """Index ranges ``(i0, i1)`` (inclusive) of consecutive True values of ``stable``.

    Examples
    --------
    >>> stable_pockets([1, 2, 3, 4, 5], [True, False, True, True, False])
    [(0, 0), (2, 3)]
    """
    st = np.asarray(stable, bool)
    out, start = [], None
    for i, ok in enumerate(st):
        if ok and start is None:
            start = i
        if not ok and start is not None:
            out.append((start, i - 1))
            start = None
    if start is not None:
        out.append((start, st.size - 1))
    return out


def regulate_speed(spec: MillingSpec, speed_rpm: float, depth_m: float, *, window: float = 0.3,
                   n_speeds: int = 241, margin: float = 0.1, verify: bool = True,
                   duration_s: float = 2.0, feed_per_tooth_m: float = 1e-4,
                   lobe_method: str = "spectral", choose: str = "min_vibration",
                   n_candidates: int = 7) -> SpeedRegulationResult:
    """Detect chatter at a point and pick a new spindle speed in the nearest stable pocket.

    Parameters
    ----------
    spec : MillingSpec
        The process.
    speed_rpm : float
        Current spindle speed (rpm).
    depth_m : float
        Axial depth of cut (m), kept constant.
    window : float
        Searched speeds ``speed_rpm * (1 +- window)`` (-).
    n_speeds : int
        Lobe speeds in the window.
    margin : float
        Required stability margin on the depth: stable at ``depth_m (1 + margin)`` (-).
    verify : bool
        Simulate the new speed and check that the chatter has gone.
    duration_s : float
        Simulated time of the detection and verification runs (s).
    feed_per_tooth_m : float
        Feed per tooth (m).
    lobe_method : str
        Method of :func:`rotorlab.stability.lobes.lobes`.
    choose : {"min_vibration", "peak"}
        Speed inside the pocket: smallest simulated peak-to-peak vibration among
        ``n_candidates`` evenly spaced speeds, or the lobe peak.
    n_candidates : int
        Candidate speeds simulated with ``choose="min_vibration"``.

    Returns
    -------
    SpeedRegulationResult

    Raises
    ------
    ParameterError
        Bad window, margin or grid size.

    Examples
    --------
    >>> r = regulate_speed(MillingSpec(), 2225.0, 4e-3, n_speeds=61, verify=False, duration_s=1.0)
    >>> 2100 < r.summary()["new_speed_rpm"] < 2200
    True
    """
    from rotorlab.machining.milling import milling_model
    from rotorlab.machining.milling_sim import simulate_milling
    from rotorlab.stability.lobes import lobes

    if not 0 < window < 1:
        raise ParameterError(message("The 'window'", "a fraction in (0, 1)", window, "use 0.3."))
    if not 0 <= margin < 1:
        raise ParameterError(message("The 'margin'", "a fraction in [0, 1)", margin, "use 0.1."))
    if choose not in ("min_vibration", "peak"):
        raise ParameterError(message("The 'choose'", "'min_vibration' or 'peak'", choose, "use 'min_vibration'."))
    if int(n_speeds) != n_speeds or n_speeds < 5:
        raise ParameterError(message("The 'n_speeds'", "an integer >= 5", n_speeds, "use 241."))
    kw = {"duration_s": duration_s, "feed_per_tooth_m": feed_per_tooth_m}
    before = simulate_milling(spec, speed_rpm, depth_m, **kw)
    sb = before.summary()
    speeds = np.linspace(speed_rpm * (1 - window), speed_rpm * (1 + window), int(n_speeds))
    lob = lobes(milling_model(spec), speeds, max(3.0 * depth_m, 1e-3), method=lobe_method, n_scan=16)
    stable = lob.stable_mask([depth_m * (1 + margin)])[:, 0]
    crit = lob.data["min_depth_m"].values
    crit_inf = np.where(np.isnan(crit), np.inf, crit)
    pockets = stable_pockets(speeds, stable)
    new = float(speed_rpm)
    pocket = (np.nan, np.nan)
    if sb["chatter"] and pockets:
        dist = [0.0 if speeds[a] <= speed_rpm <= speeds[b] else min(abs(speeds[a] - speed_rpm), abs(speeds[b] - speed_rpm))
                for a, b in pockets]
        a, b = pockets[int(np.argmin(dist))]
        seg = crit_inf[a:b + 1]
        best = np.flatnonzero(seg == seg.max())
        new = float(speeds[a + int(best[best.size // 2])])
        pocket = (float(speeds[a]), float(speeds[b]))
        if choose == "min_vibration":
            cand = np.unique(np.linspace(a, b, max(int(n_candidates), 1)).round().astype(int))
            best_ptp = np.inf
            for i in cand:
                s_i = simulate_milling(spec, float(speeds[i]), depth_m, **kw).summary()
                if not s_i["chatter"] and s_i["peak_to_peak_x_um"] < best_ptp:
                    best_ptp, new = s_i["peak_to_peak_x_um"], float(speeds[i])
    after = simulate_milling(spec, new, depth_m, **kw) if verify and new != speed_rpm else None
    import xarray as xr

    ds = xr.Dataset({"critical_depth_m": (("speed_rpm",), crit),
                     "stable_at_depth": (("speed_rpm",), stable.astype(np.int8))},
                    coords={"speed_rpm": speeds},
                    attrs={"speed_rpm": float(speed_rpm), "depth_m": float(depth_m), "new_speed_rpm": new,
                           "pocket_rpm": list(pocket), "margin": float(margin),
                           "chatter_before": int(sb["chatter"]), "verdict_before": sb["verdict"],
                           "ptp_before_um": sb["peak_to_peak_x_um"]})
    if after is not None:
        sa = after.summary()
        ds.attrs.update({"chatter_after": int(sa["chatter"]), "verdict_after": sa["verdict"],
                         "ptp_after_um": sa["peak_to_peak_x_um"]})
    res = SpeedRegulationResult(ds, spec)
    res.before, res.after = before, after
    return res


class SpeedRegulationResult(Result):
    """Lobes around the operating point, the chosen speed and the verification.

    ``before`` / ``after``: the :class:`~rotorlab.machining.milling_sim.MillingSimResult` of the
    detection and verification runs (not saved).
    """

    before = None
    after = None

    def summary(self) -> dict[str, Any]:
        a = self.data.attrs
        out = {"kind": self.kind, "speed_rpm": a["speed_rpm"], "depth_m": a["depth_m"],
               "chatter_before": bool(a["chatter_before"]), "verdict_before": a["verdict_before"],
               "new_speed_rpm": a["new_speed_rpm"], "pocket_rpm": list(a["pocket_rpm"]),
               "ptp_before_um": a["ptp_before_um"]}
        if "chatter_after" in a:
            out.update({"chatter_after": bool(a["chatter_after"]), "verdict_after": a["verdict_after"],
                        "ptp_after_um": a["ptp_after_um"],
                        "suppressed": bool(a["chatter_before"]) and not bool(a["chatter_after"])})
        return jsonable(out)

    def plot(self, ax=None):
        """Lobes (mm) with the operating point and the new speed; time responses if present."""
        import matplotlib.pyplot as plt

        if ax is None:
            n = 2 if self.before is not None else 1
            _, ax = plt.subplots(1, n, figsize=(5.5 * n, 3.5))
        axes = np.atleast_1d(ax)
        a = self.data.attrs
        s = self.data["speed_rpm"].values
        axes[0].plot(s, 1e3 * self.data["critical_depth_m"].values, lw=1.0)
        axes[0].plot([a["speed_rpm"]], [1e3 * a["depth_m"]], "rx", label="chatter detected")
        axes[0].plot([a["new_speed_rpm"]], [1e3 * a["depth_m"]], "go", label="new speed")
        axes[0].set_xlabel("spindle speed (rpm)")
        axes[0].set_ylabel("critical depth (mm)")
        axes[0].set_ylim(0, 3e3 * a["depth_m"])
        axes[0].legend(fontsize=7)
        if self.before is not None and axes.size > 1:
            for r, lab in ((self.before, f"{a['speed_rpm']:.0f} rpm"), (self.after, f"{a['new_speed_rpm']:.0f} rpm")):
                if r is not None:
                    axes[1].plot(r.data["time_s"].values, 1e6 * r.data["x"].values, lw=0.5, label=lab)
            axes[1].set_xlabel("time (s)")
            axes[1].set_ylabel("x (um)")
            axes[1].legend(fontsize=7)
        return axes


# -- closed-loop regulation inside one simulation -------------------------------------------------
def _scaled(spec: MillingSpec, fn_factor: float) -> MillingSpec:
    d = spec.to_dict()
    d["frequency_hz"] = spec.frequency_hz * fn_factor
    if spec.frequency_y_hz:
        d["frequency_y_hz"] = spec.frequency_y_hz * fn_factor
    return MillingSpec.from_dict(d)


def choose_speed(spec: MillingSpec, speed_rpm: float, depth_m: float, *, window: float = 0.3,
                 n_speeds: int = 161, depth_margin: float = 0.1, speed_margin: float = 0.005,
                 fn_tolerance: float = 0.01) -> dict[str, Any]:
    """A new spindle speed with margin in speed and depth, robust to the natural frequency.

    A speed qualifies when every speed within ``+-speed_margin`` of it is stable at
    ``depth_m (1 + depth_margin)`` for the natural frequency scaled by ``1 - fn_tolerance``, 1 and
    ``1 + fn_tolerance`` (three lobe diagrams, :func:`rotorlab.stability.lobes.lobes`). Of the
    qualifying speeds, the pocket nearest the current speed is taken and, inside it, the speed
    farthest from the pocket's edges. The choice is then checked independently: the dominant
    Floquet multiplier (:func:`rotorlab.stability.lobes.multipliers`, spectral method) at the
    chosen speed and ``depth_m (1 + depth_margin)`` must be inside the unit circle for the three
    natural frequencies.

    Parameters
    ----------
    spec : MillingSpec
        The process.
    speed_rpm : float
        Current speed (rpm).
    depth_m : float
        Depth of cut (m).
    window : float
        Searched speeds ``speed_rpm (1 +- window)`` (-).
    n_speeds : int
        Lobe speeds in the window.
    depth_margin : float
        Required depth margin (-).
    speed_margin : float
        Required room, relative (-), to the edges of the part of the pocket that is stable for all
        three natural frequencies (the fn error already shifts the lobes by about +-fn_tolerance in
        speed, so the room to the nominal pocket edges is about fn_tolerance + speed_margin).
    fn_tolerance : float
        Relative natural-frequency error the choice must survive (-).

    Returns
    -------
    dict
        ``found`` (bool), ``speed_rpm``, ``pocket_rpm`` (nominal pocket stable at the margin
        depth), ``speed_margin`` (distance to the nearer pocket edge / speed, -),
        ``depth_margin`` (critical depth / depth - 1 at the chosen speed, -),
        ``check`` (``fn_factor -> |mu|``), ``why`` (text lines).
    """
    from rotorlab.machining.milling import milling_model
    from rotorlab.stability.lobes import lobes, multipliers

    for name, v, lo, hi in (("window", window, 0, 1), ("depth_margin", depth_margin, 0, 1),
                            ("speed_margin", speed_margin, 0, 0.5), ("fn_tolerance", fn_tolerance, 0, 0.5)):
        if not lo <= v < hi:
            raise ParameterError(message(f"The '{name}'", f"a fraction in [{lo}, {hi})", v, "see the docstring."))
    speeds = np.linspace(speed_rpm * (1 - window), speed_rpm * (1 + window), int(n_speeds))
    dm = depth_m * (1 + depth_margin)
    masks, crit = [], None
    for fac in (1.0, 1 - fn_tolerance, 1 + fn_tolerance):
        lob = lobes(milling_model(_scaled(spec, fac)), speeds, max(3.0 * depth_m, 1e-3), n_scan=16)
        masks.append(lob.stable_mask([dm])[:, 0])
        if fac == 1.0:
            crit = np.where(np.isnan(lob.data["min_depth_m"].values), np.inf, lob.data["min_depth_m"].values)
    robust = masks[0] & masks[1] & masks[2]
    ok = np.array([bool(np.all(robust[(speeds >= n * (1 - speed_margin)) & (speeds <= n * (1 + speed_margin))]))
                   for n in speeds])
    why = [f"lobes over {speeds[0]:.0f}-{speeds[-1]:.0f} rpm at {1e3 * dm:.2f} mm (depth {1e3 * depth_m:g} mm "
           f"+ {100 * depth_margin:g} % margin), natural frequency x {1 - fn_tolerance:g} / 1 / {1 + fn_tolerance:g}"]
    if not ok.any():
        why.append(f"no speed stays stable within +-{100 * speed_margin:g} % for all three: no robust pocket "
                   "in the window; reduce the depth or widen the window")
        return {"found": False, "speed_rpm": float(speed_rpm), "pocket_rpm": [float("nan")] * 2,
                "speed_margin": float("nan"), "depth_margin": float("nan"), "check": {}, "why": why}
    pockets = stable_pockets(speeds, ok)
    dist = [0.0 if speeds[a] <= speed_rpm <= speeds[b] else min(abs(speeds[a] - speed_rpm), abs(speeds[b] - speed_rpm))
            for a, b in pockets]
    a, b = pockets[int(np.argmin(dist))]
    i = (a + b) // 2
    new = float(speeds[i])
    nominal = [p for p in stable_pockets(speeds, masks[0]) if p[0] <= i <= p[1]][0]
    lo_n, hi_n = float(speeds[nominal[0]]), float(speeds[nominal[1]])
    s_margin = min(new - lo_n, hi_n - new) / new
    d_margin = float(crit[i] / depth_m - 1) if np.isfinite(crit[i]) else float("inf")
    check = {}
    for fac in (1 - fn_tolerance, 1.0, 1 + fn_tolerance):
        check[f"{fac:g}"] = float(abs(multipliers(milling_model(_scaled(spec, fac)), new, dm, method="spectral")[0]))
    why += [f"nominal pocket {lo_n:.0f}-{hi_n:.0f} rpm; speeds robust to the frequency error with +-{100 * speed_margin:g} % "
            f"room: {speeds[a]:.0f}-{speeds[b]:.0f} rpm",
            f"chosen {new:.0f} rpm, the middle of the robust part nearest {speed_rpm:g} rpm: {100 * s_margin:.1f} % "
            f"from the nearer pocket edge, critical depth {1e3 * crit[i]:.2f} mm = {100 * d_margin:.0f} % above the cut",
            "check (Floquet, spectral): |mu| at " + ", ".join(f"fn x {k}: {v:.3f}" for k, v in check.items())
            + f" at {1e3 * dm:.2f} mm"]
    return {"found": all(v < 1 for v in check.values()), "speed_rpm": new, "pocket_rpm": [lo_n, hi_n],
            "robust_rpm": [float(speeds[a]), float(speeds[b])], "speed_margin": s_margin, "depth_margin": d_margin,
            "check": check, "why": why}


def _detect(t, x, y, speed_rpm, n_teeth, fs_hz, window_s, snr_db, rng, model=None):
    """Chatter verdict of the last ``window_s`` of the measured (noisy) channels."""
    from rotorlab.ml.features import chatter_features
    from rotorlab.signal.stft import add_noise

    n = int(round(window_s * fs_hz))
    tt = t[-1] - window_s + np.arange(n) / fs_hz
    xm, ym = np.interp(tt, t, x), np.interp(tt, t, y)
    if snr_db is not None:
        xm, ym = add_noise(xm, snr_db, rng), add_noise(ym, snr_db, rng)
    if model is not None:
        p = model.predict(xm, ym, fs_hz, speed_rpm)
        return p["chatter"], p["label"]
    f = chatter_features(xm, ym, fs_hz, speed_rpm, n_teeth, detrend=True)  # robust to a feed ramp
    ch = f["log_coherent"] > -1.5 and f["residual_growth"] > -0.1
    return ch, ("period_two" if f["period_two_ratio"] < 0.3 else "quasi_periodic") if ch else "stable"


def regulate_closed_loop(spec: MillingSpec | None, speed_rpm: float, depth_m: float, *, duration_s: float = 3.0,
                         chunk_s: float = 0.1, window_s: float = 0.5, start_s: float = 0.6, confirm: int = 2,
                         ramp_s: float = 0.2, feed_ramp_s: float = 0.0, snr_db: float | None = 20.0,
                         fs_meas_hz: float = 2000.0, model=None, seed: int = 0, **choose_kw) -> RegulationRunResult:
    """Detect chatter, choose a speed, ramp the spindle and verify -- in one simulation.

    The cut runs in chunks of ``chunk_s`` (:class:`rotorlab.machining.milling_sim.MillingRun`).
    After ``start_s`` every chunk ends with a detection on the last ``window_s`` of the measured
    channels (2 kHz, ``snr_db`` noise): a trained :class:`rotorlab.ml.model.ChatterModel`, or by
    default the rule "coherent non-synchronous residual above 3 % of the motion and not decaying"
    (:func:`rotorlab.ml.features.chatter_features` with ``detrend``: a forced response growing
    during a feed ramp is not read as chatter). After ``confirm`` chatter windows in a row
    the speed is chosen by :func:`choose_speed` and the spindle ramps to it over ``ramp_s`` in
    the same run; the run goes on to ``duration_s``. Verification: the class the clean signal
    shows over the last ``window_s`` (:func:`rotorlab.ml.features.signal_class`) and the detector
    on the noisy one; the remaining vibration is reported and flagged when it is large.

    Parameters
    ----------
    spec : MillingSpec or None
        The process (None: the chapter-9 case).
    speed_rpm, depth_m : float
        Starting speed (rpm) and depth of cut (m).
    duration_s, chunk_s, window_s, start_s, ramp_s, feed_ramp_s : float
        Simulated time, control period, detection window, first detection, spindle ramp and feed
        ramp (s).
    confirm : int
        Consecutive chatter windows before acting.
    snr_db : float or None
        Measurement noise (dB).
    fs_meas_hz : float
        Measurement rate (Hz).
    model : ChatterModel, optional
        Trained detector. Its window length replaces ``window_s`` when longer, and ``start_s``
        moves by the same amount (the first window still starts after the entry transient).
    seed : int
        Noise seed.
    **choose_kw
        Passed to :func:`choose_speed` (``window``, ``depth_margin``, ``speed_margin``, ``fn_tolerance``).

    Returns
    -------
    RegulationRunResult
    """
    from rotorlab.machining.milling_sim import MillingRun
    from rotorlab.ml.features import signal_class

    spec = MillingSpec() if spec is None else spec
    if model is not None:  # the model classifies its own window length; the first one must follow the entry
        w_m = float(model.meta["input"]["window_s"])
        start_s = max(start_s, start_s - window_s + w_m)
        window_s = max(window_s, w_m)
    if not (0 < chunk_s <= window_s <= start_s < duration_s) or int(confirm) != confirm or confirm < 1:
        raise ParameterError(message("The regulation timing", "0 < chunk_s <= window_s <= start_s < duration_s, "
                                     "confirm >= 1", (chunk_s, window_s, start_s, duration_s, confirm),
                                     "use chunk 0.1 s, window 0.5 s, start 0.6 s, duration 3 s."))
    win = choose_kw.get("window", 0.3)
    run = MillingRun(spec, speed_rpm * (1 + win), duration_s + chunk_s, feed_ramp_s=feed_ramp_s)
    rng = np.random.default_rng(seed)
    cur, streak, events = float(speed_rpm), 0, []
    decided = None
    ptp_before = None
    while run.time_s < duration_s - 1e-9:
        step = min(chunk_s, duration_s - run.time_s)
        run.advance(step, cur, depth_m)
        t, x, y = run.arrays()
        if decided is not None or run.time_s < start_s - 1e-9:
            continue
        ch, lab = _detect(t, x, y, cur, spec.n_teeth, fs_meas_hz, window_s, snr_db, rng, model)
        streak = streak + 1 if ch else 0
        if streak >= confirm:
            sel = t >= t[-1] - window_s
            ptp_before = 1e6 * float(np.ptp(x[sel]))
            events.append({"t_s": run.time_s, "event": "chatter detected", "label": lab})
            decided = choose_speed(spec, cur, depth_m, **choose_kw)
            if decided["found"] and decided["speed_rpm"] != cur:
                new = decided["speed_rpm"]
                events.append({"t_s": run.time_s, "event": f"spindle {cur:.0f} -> {new:.0f} rpm over {ramp_s:g} s"})
                run.advance(min(ramp_s, max(duration_s - run.time_s, chunk_s)), cur, depth_m, speed_to_rpm=new,
                            ramp_s=ramp_s)
                cur = new
            else:
                events.append({"t_s": run.time_s, "event": "no robust speed found: spindle unchanged"})
    res = run.result()
    t, x, y = run.arrays()
    sel = t >= t[-1] - window_s
    n = int(round(window_s * fs_meas_hz))
    tt = t[-1] - window_s + np.arange(n) / fs_meas_hz
    clean = signal_class(np.interp(tt, t, x), np.interp(tt, t, y), fs_meas_hz, cur, spec.n_teeth)
    det_after, lab_after = _detect(t, x, y, cur, spec.n_teeth, fs_meas_hz, window_s, snr_db, rng, model)
    ptp_after = 1e6 * float(np.ptp(x[sel]))
    summ = {"speed_rpm": float(speed_rpm), "depth_m": float(depth_m), "final_speed_rpm": cur,
            "detected": decided is not None, "events": events, "choice": decided,
            "signal_class_end": clean["label"], "detector_end": lab_after, "chatter_end": bool(det_after),
            "suppressed": decided is not None and clean["label"] == "stable" and not det_after,
            "ptp_before_um": ptp_before, "ptp_end_um": ptp_after, "feed_ramp_s": float(feed_ramp_s),
            "detector": "ChatterModel" if model is not None else "rule: log_coherent > -1.5 and not decaying"}
    rep = [f"start {speed_rpm:g} rpm, depth {1e3 * depth_m:g} mm, {duration_s:g} s simulated"
           + (f", feed ramp {feed_ramp_s:g} s" if feed_ramp_s else "")]
    rep += [f"t = {e['t_s']:.2f} s: {e['event']}" + (f" ({e['label']})" if "label" in e else "") for e in events]
    if decided is not None:
        rep += ["why: " + w for w in decided["why"]]
        if decided["found"]:
            rep.append(f"pocket {decided['pocket_rpm'][0]:.0f}-{decided['pocket_rpm'][1]:.0f} rpm, margin "
                       f"{100 * decided['speed_margin']:.1f} % in speed and {100 * decided['depth_margin']:.0f} % in depth")
    else:
        rep.append("no chatter detected: spindle unchanged")
    rep.append(f"end ({window_s:g} s window): signal {clean['label']} (once-per-rev spread {clean['spread']:.3f}), "
               f"detector {lab_after}; x {ptp_after:.0f} um peak-to-peak"
               + ("" if ptp_before is None else f" (was {ptp_before:.0f} um)"))
    if clean["label"] == "stable" and ptp_after > 100.0:
        rep.append(f"flag: {ptp_after:.0f} um of forced (tooth-periodic) vibration remain: a tooth-passing harmonic "
                   "is near the mode at this speed; it is not chatter, but it marks the surface")
        summ["forced_vibration_flag"] = True
    summ["report"] = rep
    out = RegulationRunResult(res.data, spec)
    import json

    from rotorlab.core.result import jsonable as _j

    out.data.attrs["summary_json"] = json.dumps(_j(summ))
    return out


class RegulationRunResult(Result):
    """One closed-loop regulated cut: the time signals (``spindle_rpm`` when it moved) and the summary."""

    def summary(self) -> dict[str, Any]:
        import json

        return {"kind": self.kind, **json.loads(self.data.attrs["summary_json"])}

    def plot(self, ax=None):
        """Feed displacement (um) and spindle speed (rpm) over time, with the events."""
        import matplotlib.pyplot as plt

        if ax is None:
            _, ax = plt.subplots(figsize=(8, 3.2))
        t = self.data["time_s"].values
        ax.plot(t, 1e6 * self.data["x"].values, lw=0.4, label="x (feed)")
        ax.set_xlabel("time (s)")
        ax.set_ylabel("x (um)")
        if "spindle_rpm" in self.data:
            a2 = ax.twinx()
            a2.plot(t, self.data["spindle_rpm"].values, color="tab:red", lw=1.0, label="spindle")
            a2.set_ylabel("spindle speed (rpm)", color="tab:red")
        for e in self.summary()["events"]:
            ax.axvline(e["t_s"], color="0.5", ls=":", lw=0.8)
        s = self.summary()
        ax.set_title(f"{s['speed_rpm']:.0f} -> {s['final_speed_rpm']:.0f} rpm at {1e3 * s['depth_m']:g} mm: "
                     f"end {s['signal_class_end']}", fontsize=9)
        return ax
