"""Controller designs of the active boring bar (thesis sec. 8.5.3, Figure 8.8).

* **Loop shaping** (:func:`design_loop_shaping`): Glover-McFarlane NCF synthesis
  (:func:`rotorlab.control.ncf.ncfsyn`) on the Pade design model (:func:`~.plant.pade_plant`,
  order 11) with the band-pass filter as part of the plant; candidate pre-compensator gains
  ``W1 = g / |G(i w_n)|``; each candidate is verified on the exact delay system and simulated,
  the stable one with the smallest peak force is kept.
* **PD** (:func:`design_pd`): stability map of the exact delay system over ``(kp, kd)``, the
  smallest-gain point with the required depth margin as first guess, then
  :func:`scipy.optimize.minimize` (Nelder-Mead or Powell) on the simulated peak control force
  subject to stability (depth margin) and a settling bound.
* **PD^lambda** (:func:`design_fopd`): map over ``(kd, lam)`` at the PD's ``kp`` for the first
  guess (the thesis's ``sqrt(Kd)`` rule is dimensionally inconsistent; we take the smallest
  stabilising ``kd`` at ``lam_initial`` from the map); the PD design itself, ``(kp_pd, kd_pd,
  lam = 1)``, is a second start candidate (``lam = 1`` lies in the search interval), and the
  same optimiser (bounded in ``lam``) runs over ``(kp, kd, lam)`` from the cheaper of the two.
  Since the best feasible point of all evaluations is kept, the PD^lambda never needs more
  peak force than the PD on the same problem; with this model its optimum is at or near
  ``lam = 1`` (at the chatter frequency a PD^lambda buys damping ``kd w^lam sin(lam pi/2)`` for
  a force ``kd w^lam |x|``: ``1/sin(lam pi/2)`` times the PD's force per damping).

Each record carries ``optimiser_evaluations`` (``res.nfev`` of that optimisation, not a shared
count), ``evaluations`` (with the start and fallback points) and ``converged``
(``res.success``: ``False`` when the optimiser stopped at ``max_evaluations``).

Constraints are handled by penalties; the optimiser's best *feasible* point is returned and
verified again. A design that cannot be made stable raises
:class:`~rotorlab.core.errors.UnstableError`; an unstable controller is never returned.
"""

from __future__ import annotations

import numpy as np

from rotorlab.core.errors import UnstableError, message
from rotorlab.machining.boring_control.plant import BarPlant, Controller, band_pass_abcd, pade_plant
from rotorlab.machining.boring_control.spec import BoringControlSpec
from rotorlab.machining.boring_control.verify import SBStability

__all__ = ["response_metrics", "why_infeasible", "Evaluator", "design_pd", "design_fopd", "design_loop_shaping",
           "stability_map"]


def response_metrics(res, settle_time_s: float) -> dict:
    """Peak actuator force (N), force envelope after ``settle_time_s`` relative to the peak, RMS;
    ``diverged`` with the simulator's ``stop_reason`` and the current ``saturation_fraction``."""
    d = res.data
    t = d["time_s"].values
    u = np.abs(d["f_act_n"].values[:, 0])
    peak = float(u.max()) if u.size else 0.0
    late = u[t >= settle_time_s]
    env = float(late.max()) if late.size else 0.0
    sm = res.summary()
    return {"peak_force_n": peak, "late_force_n": env, "settle_ratio": env / peak if peak > 0 else 0.0,
            "diverged": bool(sm["diverged"]), "stop_reason": str(sm.get("stop_reason", "")),
            "diverged_time_s": sm.get("diverged_time_s"),
            "saturation_fraction": float(sm.get("saturation_fraction") or 0.0)}


def why_infeasible(records: list[dict], spec: BoringControlSpec,
                   default_fix: str = "change loop_shaping.weight_gains or the Pade order, or reduce the "
                                      "depth of cut.") -> tuple[str, str]:
    """Compact count of why candidate records were infeasible, and the fix.

    Returns
    -------
    (got, fix) : tuple of str
        e.g. ``"6 candidates: 1 unstable or below the depth margin, 5 simulations stopped
        (actuator gap closed 5, at t <= 0.0001 s)"`` and the matching remedy.
    """
    n_err = sum(1 for r in records if "error" in r)
    n_unst = sum(1 for r in records if "error" not in r and (not r.get("stable")
                                                            or r.get("depth_margin", 0.0) < spec.depth_margin))
    sims = [r for r in records if "diverged" in r]
    stopped = [r for r in sims if r["diverged"]]
    reasons: dict[str, int] = {}
    for r in stopped:
        reasons[r.get("stop_reason") or "diverged"] = reasons.get(r.get("stop_reason") or "diverged", 0) + 1
    n_slow = sum(1 for r in sims if not r["diverged"] and r["settle_ratio"] > spec.settle_fraction)
    n_sat = sum(1 for r in sims if r.get("saturation_fraction", 0.0) > 0.0)
    parts = [f"{len(records)} candidates"]
    if n_err:
        parts.append(f"{n_err} synthesis failed")
    if n_unst:
        parts.append(f"{n_unst} unstable or below the depth margin {spec.depth_margin:g}")
    if stopped:
        t_max = max((r.get("diverged_time_s") or 0.0) for r in stopped)
        why = ", ".join(f"{k} {v}" for k, v in reasons.items())
        parts.append(f"{len(stopped)} stable but the simulation stopped ({why}"
                     + (f", by t = {t_max:.2g} s" if t_max > 0 else "") + ")")
    if n_slow:
        parts.append(f"{n_slow} not settling (force after {spec.settle_time_s:g} s above "
                     f"{spec.settle_fraction:g} x the peak)")
    if n_sat:
        parts.append(f"{n_sat} with current saturation")
    if reasons.get("actuator gap closed"):
        fix = (f"the bar's motion at the actuator closes its air gap ({spec.gap:.3g} m): use a larger "
               "actuator_gap (Table 8.1: 1 mm) or a lighter cut.")
    elif stopped or n_sat:
        fix = ("the actuator saturates or the response diverges: use a larger actuator (current / force "
               "limit), a lighter cut, or other controller settings.")
    elif n_slow:
        fix = "relax settle_fraction / settle_time_s, or simulate longer (design_duration_s)."
    else:
        fix = default_fix
    return "; ".join(parts), fix


class Evaluator:
    """Stability + short simulation of candidate controllers on the SB case of ``spec``.

    Counts evaluations; ``best`` keeps the best feasible candidate seen (the optimiser may end on
    a penalised point).
    """

    def __init__(self, spec: BoringControlSpec, plant: BarPlant | None = None):
        self.spec = spec
        self.proc = spec.process.replace(rotating=False, controller=None)
        self.plant = BarPlant.from_spec(self.proc) if plant is None else plant
        self.stab = SBStability(self.plant, spec.speed_rpm)
        self.n_eval = 0
        self.history: list[dict] = []

    def stability(self, ctrl: Controller) -> dict:
        return self.stab(ctrl, self.spec.depth)

    def simulate(self, ctrl: Controller, duration_s: float | None = None):
        from rotorlab.machining.boring_control.simulate import simulate_boring

        s = self.spec
        return simulate_boring(self.proc, ctrl, speed_rpm=s.speed_rpm, depth=s.depth, feed=s.feed,
                               duration_s=s.design_duration_s if duration_s is None else duration_s,
                               actuator=s.actuator_spec(), actuator_mode=s.actuator_mode,
                               sample_rate_hz=s.sample_rate_hz, steps_per_rev=s.steps_per_rev,
                               force_tolerance=s.fopd.force_tolerance, noise_std=s.noise_std, seed=s.seed)

    def cost(self, ctrl: Controller) -> tuple[float, dict]:
        """Penalised cost (N) and the record of one candidate."""
        s = self.spec
        self.n_eval += 1
        st = self.stability(ctrl)
        rec = {"controller": ctrl.summary(), "depth_margin": st["depth_margin"], "stable": st["stable"]}
        need = s.depth_margin
        if not st["stable"] or st["depth_margin"] < need:
            short = need - min(st["depth_margin"], need) if st["stable"] else need
            c = 1e4 * (1.0 + short)
            rec.update(cost=c, feasible=False)
            self.history.append(rec)
            return c, rec
        m = response_metrics(self.simulate(ctrl), s.settle_time_s)
        rec.update(m)
        viol = max(0.0, m["settle_ratio"] - s.settle_fraction)
        feasible = (not m["diverged"]) and viol == 0.0
        c = m["peak_force_n"] * (1.0 + 20.0 * viol) + (1e4 if m["diverged"] else 0.0)
        rec.update(cost=c, feasible=feasible)
        self.history.append(rec)
        return c, rec


def stability_map(ev: Evaluator, make, xs, ys) -> np.ndarray:
    """Depth margin (critical depth / depth; 0 where unstable) of ``make(x, y)`` on a grid."""
    out = np.zeros((len(xs), len(ys)))
    for i, x in enumerate(xs):
        for j, y in enumerate(ys):
            r = ev.stability(make(x, y))
            out[i, j] = r["depth_margin"] if r["stable"] else 0.0
    return out


def _optimise(ev: Evaluator, make, x0, scale, what: str, fallback=(), starts=(), bounds=None):
    """Minimise the penalised cost; the best *feasible* point of all evaluations is kept.

    ``starts`` (points, unscaled) are evaluated first and the optimiser starts from the cheapest
    of them and ``x0``; if no feasible point was met, ``fallback`` (map points, in order) is
    tried before giving up with :class:`UnstableError`. ``bounds`` (unscaled ``(lo, hi)`` per
    coordinate) are passed to the optimiser.

    Returns
    -------
    best : dict
        ``cost``, ``ctrl``, ``rec`` of the best feasible point.
    info : dict
        ``optimiser_evaluations`` (``res.nfev`` of this optimisation), ``start_evaluations``,
        ``fallback_evaluations``, ``evaluations`` (their sum), ``converged`` (``res.success``),
        ``optimiser_message``, ``start`` (the optimiser's unscaled start point).
    """
    from scipy.optimize import minimize

    best = {"cost": np.inf, "ctrl": None, "rec": None}

    def f(z):
        ctrl = make(*(np.asarray(z) * scale))
        if ctrl is None:
            return 1e5
        c, rec = ev.cost(ctrl)
        if rec.get("feasible") and c < best["cost"]:
            best.update(cost=c, ctrl=ctrl, rec=rec)
        return c

    s = ev.spec
    h0 = len(ev.history)
    cands = [np.asarray(x0, float)] + [np.asarray(x, float) for x in starts]
    if len(cands) > 1:
        costs = [f(x / scale) for x in cands]
        x_start = cands[int(np.argmin(costs))]
    else:
        x_start = cands[0]
    n_start = len(cands) if len(cands) > 1 else 0
    opts = {"maxfev": s.max_evaluations, "xatol": 1e-3, "fatol": 0.05} if s.optimiser == "Nelder-Mead" \
        else {"maxfev": s.max_evaluations, "xtol": 1e-3, "ftol": 1e-4}
    zb = None if bounds is None else [(lo / sc, hi / sc) for (lo, hi), sc in zip(bounds, scale, strict=True)]
    res = minimize(f, x_start / scale, method=s.optimiser, options=opts, bounds=zb)
    n_fb = 0
    for x in fallback:
        if best["ctrl"] is not None:
            break
        f(np.asarray(x, float) / scale)
        n_fb += 1
    n_total = int(res.nfev) + n_start + n_fb
    if best["ctrl"] is None:
        got, fix = why_infeasible(ev.history[h0:], s, "raise the gain bounds, relax settle_fraction "
                                  "/ settle_time_s, or reduce the depth of cut.")
        raise UnstableError(message(f"The {what} design", "a stabilising controller meeting the depth "
                                    f"margin {s.depth_margin:g} and the settling bound", "no feasible point "
                                    f"in {n_total} evaluations ({got})", fix))
    info = {"optimiser_evaluations": int(res.nfev), "start_evaluations": n_start, "fallback_evaluations": n_fb,
            "evaluations": n_total, "converged": bool(res.success), "optimiser_message": str(res.message),
            "start": [float(v) for v in x_start]}
    return best, info


def _final_check(ev: Evaluator, ctrl: Controller, what: str) -> dict:
    st = ev.stability(ctrl)
    if not st["stable"] or st["depth_margin"] < ev.spec.depth_margin:
        raise UnstableError(message(f"The {what} controller", f"stable with depth margin >= {ev.spec.depth_margin:g}",
                                    st, "this is a bug: report it with the config."))
    return st


def design_pd(spec: BoringControlSpec, ev: Evaluator | None = None) -> tuple[Controller, dict]:
    """PD design (map first guess, then optimiser on the peak force); returns (controller, record)."""
    ev = Evaluator(spec) if ev is None else ev
    fz = (spec.filter.low_hz, spec.filter.high_hz)
    p = spec.pd
    kps = np.linspace(0.0, p.kp_max, p.n_grid)
    kds = np.linspace(p.kd_max / p.n_grid, p.kd_max, p.n_grid)

    def make(kp, kd):
        if kp < 0 or kd <= 0:
            return None
        return Controller("pd", float(kp), float(kd), filter_hz=fz)

    M = stability_map(ev, make, kps, kds)
    ok = M >= spec.depth_margin * 1.02
    if not ok.any():
        raise UnstableError(message("The PD stability map", f"a point with depth margin >= {spec.depth_margin:g}",
                                    f"max margin {M.max():.3g} on kp <= {p.kp_max:g}, kd <= {p.kd_max:g}",
                                    "raise kd_max (N s/m) or reduce the depth of cut."))
    # first guess: the smallest kd that works (its kp), i.e. the least control effort
    i, j = min(zip(*np.nonzero(ok), strict=True), key=lambda ij: (kds[ij[1]], kps[ij[0]]))
    x0 = np.array([kps[i], kds[j]])
    scale = np.array([max(p.kp_max, 1.0), p.kd_max]) * 0.1
    order = sorted(zip(*np.nonzero(ok), strict=True), key=lambda ij: (kds[ij[1]], kps[ij[0]]))
    fb = [np.array([kps[a], kds[b]]) for a, b in order[1:12]]
    best, info = _optimise(ev, make, x0 + np.array([0.02 * scale[0], 0.0]), scale, "PD", fb)
    ctrl = best["ctrl"]
    st = _final_check(ev, ctrl, "PD")
    rec = {"map": {"kp": kps.tolist(), "kd": kds.tolist(), "depth_margin": M.tolist()},
           "first_guess": {"kp": float(x0[0]), "kd": float(x0[1])}, "optimiser": spec.optimiser,
           **info, **best["rec"], "verified": st}
    return Controller("pd", ctrl.kp, ctrl.kd, filter_hz=fz, info={"design": "map + " + spec.optimiser}), rec


def design_fopd(spec: BoringControlSpec, kp0: float, ev: Evaluator | None = None,
                pd: Controller | None = None) -> tuple[Controller, dict]:
    """PD^lambda design (Figure 8.8): map over (kd, lam) at ``kp0`` (N/m), then the optimiser.

    Parameters
    ----------
    spec : BoringControlSpec
    kp0 : float
        Proportional gain of the map (N/m) (the PD design's).
    ev : Evaluator, optional
        Shared evaluator (the same problem as the PD design's).
    pd : Controller, optional
        The PD design. If given and ``lam = 1`` lies in ``lam_bounds``, ``(kp_pd, kd_pd, 1)``
        (exactly the PD) is a start candidate: the optimiser starts from the cheaper of it and
        the map guess, and the best feasible point of all evaluations is returned, so the
        PD^lambda design never needs more peak force than the PD on the same problem.

    Returns
    -------
    (Controller, dict)
        The design and its record (map, first guess, ``optimiser_evaluations`` of this
        optimisation, ``converged``, ``optimiser_message``, ``lam_at_bound``, metrics, ``verified``).
    """
    ev = Evaluator(spec) if ev is None else ev
    fz = (spec.filter.low_hz, spec.filter.high_hz)
    lo, hi = spec.fopd.lam_bounds
    lams = np.unique(np.concatenate([np.linspace(lo, hi, 8), [spec.fopd.lam_initial]]))
    w0 = 2 * np.pi * ev.plant.frequency_hz
    kd_pd = spec.pd.kd_max
    kd_grid = np.geomspace(0.02, 2.0, 25)       # times kd_pd w0^(1 - lam) / sin(lam pi / 2)

    def kd_of(lam, r):
        return r * kd_pd * w0 ** (1 - lam) / np.sin(lam * np.pi / 2)

    def make(kp, kd, lam=None):
        lam = spec.fopd.lam_initial if lam is None else lam
        if kp < 0 or kd <= 0 or not (lo <= lam <= hi):
            return None
        return Controller("fopd", float(kp), float(kd), float(lam), filter_hz=fz)

    M = np.zeros((lams.size, kd_grid.size))
    for a, lam in enumerate(lams):
        for b, r in enumerate(kd_grid):
            st = ev.stability(make(kp0, kd_of(lam, r), lam))
            M[a, b] = st["depth_margin"] if st["stable"] else 0.0
    a0 = int(np.argmin(np.abs(lams - spec.fopd.lam_initial)))
    good = np.nonzero(M[a0] >= spec.depth_margin * 1.02)[0]
    starts = []
    if pd is not None and lo <= 1.0 <= hi:
        starts.append(np.array([pd.kp, pd.kd, 1.0]))
    if good.size == 0 and not starts:
        raise UnstableError(message("The PD^lambda stability map", f"a stabilising kd at lam = {lams[a0]:.3g}",
                                    f"max margin {M[a0].max():.3g}", "widen lam_bounds or raise pd.kd_max."))
    if good.size:
        x0 = np.array([kp0, kd_of(lams[a0], kd_grid[good[0]]), lams[a0]])
        fb = [np.array([kp0, kd_of(lams[a0], kd_grid[b]), lams[a0]]) for b in good[1:12]]
        x_map = x0 + np.array([0.02 * max(spec.pd.kp_max, 1.0) * 0.1, 0.0, 0.0])
    else:                                       # no map point: start at the PD
        x0 = starts[0]
        fb, x_map = [], starts.pop(0)
    scale = np.array([max(spec.pd.kp_max, 1.0) * 0.1, x0[1], 0.2])
    bounds = [(0.0, np.inf), (0.0, np.inf), (lo, hi)]
    best, info = _optimise(ev, make, x_map, scale, "PD^lambda", fb, starts=starts, bounds=bounds)
    ctrl = best["ctrl"]
    st = _final_check(ev, ctrl, "PD^lambda")
    rec = {"map": {"lam": lams.tolist(), "kd_ratio": kd_grid.tolist(), "depth_margin": M.tolist()},
           "first_guess": {"kp": float(x0[0]), "kd": float(x0[1]), "lam": float(x0[2])},
           "pd_start": None if pd is None else {"kp": pd.kp, "kd": pd.kd, "lam": 1.0},
           "optimiser": spec.optimiser, **info, **best["rec"], "verified": st,
           "lam_at_bound": bool(ctrl.lam <= lo + 1e-6 or ctrl.lam >= hi - 1e-6)}
    return Controller("fopd", ctrl.kp, ctrl.kd, ctrl.lam, filter_hz=fz,
                      info={"design": "map + " + spec.optimiser}), rec


def design_loop_shaping(spec: BoringControlSpec, ev: Evaluator | None = None) -> tuple[Controller, dict]:
    """Glover-McFarlane loop shaping on the Pade model; verified on the exact delay system."""
    import control
    from rotorlab.control import lti
    from rotorlab.control.ncf import ncfsyn

    ev = Evaluator(spec) if ev is None else ev
    fz = (spec.filter.low_hz, spec.filter.high_hz)
    G = pade_plant(ev.plant, spec.speed_rpm, spec.depth, spec.loop_shaping.pade_order)
    Gf = control.ss(*band_pass_abcd(*fz)) * G
    w0 = 2 * np.pi * ev.plant.frequency_hz
    g0 = float(np.abs(lti.freq_response(Gf, [w0])).ravel()[0])
    W2 = 1.0 / g0                                   # scale: shaped plant ~1 at the bar mode
    cands = []
    for k in spec.loop_shaping.weight_gains:
        try:
            r = ncfsyn(Gf, W1=float(k), W2=W2, factor=spec.loop_shaping.factor)
        except (UnstableError, ValueError, np.linalg.LinAlgError) as exc:  # noqa: PERF203
            cands.append({"weight_gain": k, "error": str(exc)})
            continue
        K = r.controller                             # u = -K y_f, y_f the filtered deflection (W2 inside)
        Kss = lti.as_ss(K)
        ctrl = Controller("loop_shaping", K=(np.asarray(Kss.A), np.asarray(Kss.B), np.asarray(Kss.C),
                                             np.asarray(Kss.D)), filter_hz=fz,
                          info={"weight_gain": float(k), "b_max": r.b_max, "gamma": r.gamma})
        # the Pade model is order 11 (6 bar + 5 delay); the filter adds 2
        c, rec = ev.cost(ctrl)
        rec.update(weight_gain=k, b_max=r.b_max, plant_order=int(G.nstates))
        cands.append({**rec, "ctrl": ctrl})
    ok = [c for c in cands if c.get("feasible")]
    if not ok:
        ok = [c for c in cands if c.get("stable") and c.get("depth_margin", 0) >= spec.depth_margin
              and not c.get("diverged", True)]
    if not ok:
        got, fix = why_infeasible(cands, spec)
        raise UnstableError(message("The loop-shaping design", "a candidate weight whose controller is stable "
                                    f"on the exact delay system (depth margin >= {spec.depth_margin:g}) with a "
                                    "non-diverging, settling simulated response", "none: " + got, fix))
    best = min(ok, key=lambda c: c["peak_force_n"])
    ctrl = best["ctrl"]
    st = _final_check(ev, ctrl, "loop-shaping")
    rec = {"candidates": [{k: v for k, v in c.items() if k != "ctrl"} for c in cands],
           "pade_order": spec.loop_shaping.pade_order, "plant_order": int(G.nstates),
           "controller_order": int(ctrl.K[0].shape[0]),
           **{k: v for k, v in best.items() if k != "ctrl"}, "verified": st}
    return ctrl, rec
