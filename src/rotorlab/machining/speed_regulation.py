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

__all__ = ["stable_pockets", "regulate_speed", "SpeedRegulationResult"]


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
