"""Verification of the chapter-7 controllers on the delay system itself.

* :func:`engine_model` -- the full regenerative model of eq 7.23 at a frozen (pass, location)
  (tool + shaft x and y modes, ``n_shaft_modes`` bending modes per direction) with the
  controller in the loop as a :class:`~rotorlab.stability.StateSpaceController`: probe filter,
  controller, current loop and the actuator's negative stiffness ``k_x`` (always present
  with the bias current, also "open loop").
* :func:`critical_depths` -- closed-loop critical depth per speed by the exact
  D-subdivision of the delay system (:func:`rotorlab.stability.tlusty.critical_depth`, the
  engine's ``"exact"`` method) or by spectral collocation (``lobes(method="spectral")``);
  a boundary beyond ``depth_max`` is reported as ``depth_max`` with ``stable_up_to_max``.
* :func:`verify_grid` -- dense frozen grid: delay-free closed-loop stability at the design
  depth, recomputed chip-thickness norm ``||T_hh||`` (< 1: stable at every speed), closed-loop
  critical depth at the case speed and the productivity gain ``b_cl / b_ol``.
* :func:`lobes_two_methods` -- closed-loop lobes by the exact method and by spectral
  collocation of the monodromy (the second engine method) at a few speeds, with their
  largest relative difference.
"""

from __future__ import annotations

import numpy as np
import xarray as xr

from rotorlab.core.result import Result, jsonable
from rotorlab.machining.turning_control.design import TurningController, closed_loop_norms
from rotorlab.machining.turning_control.plant import _shaft_at, frozen_point
from rotorlab.machining.turning_control.spec import TurningControlSpec

__all__ = ["engine_model", "loop_controller", "critical_depths", "verify_grid", "VerificationResult",
           "lobes_two_methods", "closed_loop_lobes"]


def loop_controller(spec: TurningControlSpec, K_si=None):
    """Engine controller ``F_act = k_x y + F_a(s) K(s) F_s(s) y`` (SI, m -> N).

    Parameters
    ----------
    spec : TurningControlSpec
    K_si : control.StateSpace, optional
        Controller (m -> N); None: no feedback (only the negative stiffness).

    Returns
    -------
    rotorlab.stability.StateSpaceController
    """
    import control
    from rotorlab.stability import StateSpaceController

    kx = spec.actuator.actuator().negative_stiffness
    if K_si is None:
        return StateSpaceController(np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), [[kx]])
    wa = 2 * np.pi * spec.actuator.current_loop_hz
    ws = 2 * np.pi * spec.sensor.bandwidth_hz
    Fa = control.ss([[-wa]], [[wa]], [[1.0]], [[0.0]])
    Fs = control.ss([[-ws]], [[ws]], [[1.0]], [[0.0]])
    L = control.series(Fs, K_si, Fa)
    return StateSpaceController(np.asarray(L.A), np.asarray(L.B), np.asarray(L.C), np.asarray(L.D) + kx)


def engine_model(spec: TurningControlSpec, pass_number: float, location: float, K_si=None,
                 n_shaft_modes: int | None = None):
    """Regenerative model (eq 7.23) with the controller in the loop at a frozen point."""
    from rotorlab.machining.turning import turning_H, turning_structure
    from rotorlab.stability import RegenerativeModel

    sh = _shaft_at(spec, pass_number, location)
    if n_shaft_modes is not None:
        sh = sh.replace(n_shaft_modes=int(n_shaft_modes))
    H = turning_H(sh)[None, None]
    return RegenerativeModel(turning_structure(sh), lambda t, n: np.broadcast_to(H, (np.size(t), 1, 3, 3)),
                             lambda n: np.array([60.0 / n]), None, controller=loop_controller(spec, K_si),
                             name=f"turning closed loop, pass {pass_number:g}, {location:g} m")


def critical_depths(model, speeds_rpm, depth_max: float, method: str = "exact", order=None) -> dict:
    """Critical depth (m) per speed; beyond ``depth_max`` -> ``depth_max`` and flagged.

    Returns
    -------
    dict
        ``depth_m`` (ndarray), ``stable_up_to_max`` (bool ndarray), ``lobes`` (LobesResult).
    """
    sp = np.atleast_1d(np.asarray(speeds_rpm, float))
    if method == "exact":
        import warnings

        from rotorlab.stability.tlusty import critical_depth

        H = np.asarray(model.H_fn(np.zeros(1), float(sp[0])))[0, 0]
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            d = critical_depth(H, sp, structure=model.closed_structure(), n_freq=2000)
        res = None
    else:
        from rotorlab.stability.lobes import lobes

        res = lobes(model, sp, depth_max, method=method, order=order)
        d = res.data["min_depth_m"].values
    beyond = ~np.isfinite(d) | (d > depth_max)
    return {"depth_m": np.where(beyond, depth_max, d), "stable_up_to_max": beyond, "lobes": res}


class VerificationResult(Result):
    """Dense frozen-grid verification of the controllers (coords controller, pass, location_m).

    Variables: ``stable`` (delay-free loop at the design depth), ``T_hh`` (-), ``gamma`` (-),
    ``critical_depth_m`` at the case speed (exact), ``stable_up_to_max`` (1 where no boundary up
    to depth_max), ``gain`` (productivity b_cl / b_ol, -), ``stable_at_design`` (the case speed,
    design depth below the critical depth).
    """

    def summary(self) -> dict:
        ds = self.data
        out = {"speed_rpm": ds.attrs.get("speed_rpm"), "design_depth_m": ds.attrs.get("design_depth_m"),
               "n_points": int(ds.sizes["pass_number"] * ds.sizes["location_m"])}
        for c in ds["controller"].values:
            sel = ds.sel(controller=c)
            g = sel["gain"].values
            i = np.unravel_index(np.nanargmin(g), g.shape)
            crit = sel["critical_depth_m"].values
            j = np.unravel_index(np.nanargmin(crit), crit.shape)
            out[str(c)] = {
                "all_stable_delay_free": bool(np.all(sel["stable"].values)),
                "max_T_hh": float(np.nanmax(sel["T_hh"].values)),
                "fraction_T_hh_below_1": float(np.mean(sel["T_hh"].values < 1.0)),
                "min_critical_depth_m": float(crit[j]),
                "at_min": {"pass": float(ds["pass_number"].values[j[0]]),
                           "location_m": float(ds["location_m"].values[j[1]])},
                "min_gain": float(g[i]),
                "at_min_gain": {"pass": float(ds["pass_number"].values[i[0]]),
                                "location_m": float(ds["location_m"].values[i[1]])},
                "stable_at_design_everywhere": bool(np.all(sel["stable_at_design"].values)),
                **_in_box(ds, sel),
                **_pass_productivity(ds, sel),
                "first_unstable_pass_at_nominal": _first_unstable(ds, c),
            }
        return jsonable(out)

    def plot(self, ax=None):
        import matplotlib.pyplot as plt

        ds = self.data
        ctl = [c for c in ds["controller"].values if c != "open loop"]
        if ax is None:
            _, ax = plt.subplots(1, len(ctl) + 1, figsize=(4 * (len(ctl) + 1), 3.4))
        ax = np.atleast_1d(ax)
        x, p = ds["location_m"].values, ds["pass_number"].values
        im = ax[0].pcolormesh(x, p, 1e6 * ds["critical_depth_m"].sel(controller="open loop").values, shading="auto")
        ax[0].set_title("open-loop critical depth (um)")
        plt.colorbar(im, ax=ax[0], label="critical depth (um)")
        for a, c in zip(ax[1:], ctl, strict=False):
            im = a.pcolormesh(x, p, ds["gain"].sel(controller=c).values, shading="auto")
            a.set_title(f"{c}: gain b_cl/b_ol")
            plt.colorbar(im, ax=a, label="b_cl / b_ol (-)")
        for a in ax:
            a.set_xlabel("tool location (m from chuck)")
            a.set_ylabel("pass")
        return ax


def _pass_productivity(ds, sel):
    """Per pass: the depth stable along the whole shaft, closed / open loop, and where the
    open loop needs control (b_ol < design depth) the smallest local gain."""
    ol = ds["critical_depth_m"].sel(controller="open loop").values
    cl = sel["critical_depth_m"].values
    per_pass = cl.min(axis=1) / ol.min(axis=1)
    need = ol < ds.attrs["design_depth_m"]
    g_need = sel["gain"].values[need]
    return {"pass_gain": per_pass.tolist(), "min_pass_gain": float(per_pass.min()),
            "depth_range_by_pass_m": [[float(a), float(b)] for a, b in zip(cl.min(axis=1), cl.max(axis=1),
                                                                          strict=True)],
            "min_gain_where_needed": float(g_need.min()) if g_need.size else None,
            "whole_pass_depth_m": cl.min(axis=1).tolist()}


def _in_box(ds, sel):
    lo, hi = ds.attrs.get("location_range_m", (-np.inf, np.inf))
    m = (ds["location_m"].values >= lo) & (ds["location_m"].values <= hi)
    if not m.any():
        return {}
    g = sel["gain"].values[:, m]
    i = np.unravel_index(np.nanargmin(g), g.shape)
    return {"min_gain_in_lpv_range": float(g[i]),
            "at_min_gain_in_lpv_range": {"pass": float(ds["pass_number"].values[i[0]]),
                                         "location_m": float(ds["location_m"].values[m][i[1]])},
            "stable_at_design_in_lpv_range": bool(np.all(sel["stable_at_design"].values[:, m]))}


def _first_unstable(ds, c):
    x0 = ds.attrs.get("nominal_location_m")
    if x0 is None:
        return None
    j = int(np.argmin(np.abs(ds["location_m"].values - x0)))
    ok = ds["stable_at_design"].sel(controller=c).values[:, j]
    bad = np.nonzero(~ok.astype(bool))[0]
    return None if bad.size == 0 else float(ds["pass_number"].values[bad[0]])


def verify_grid(spec: TurningControlSpec, controllers: dict[str, TurningController], passes=None,
                locations=None) -> VerificationResult:
    """Verify every controller on a dense frozen grid (see :class:`VerificationResult`).

    Parameters
    ----------
    spec : TurningControlSpec
    controllers : dict of str to TurningController
        The designs ("open loop" is added).
    passes, locations : array_like, optional
        Grid (default ``spec.design.verify_passes`` x ``verify_locations`` over the whole
        cutting zone, 0.04 L to 0.96 L, not only the LPV box).
    """
    L = float(sum(spec.shaft.step_lengths))
    ps = np.linspace(0, spec.shaft.n_passes, spec.design.verify_passes) if passes is None else np.asarray(passes, float)
    xs = (np.linspace(0.04 * L, 0.96 * L, spec.design.verify_locations) if locations is None
          else np.asarray(locations, float))
    names = ["open loop", *controllers]
    shape = (len(names), ps.size, xs.size)
    stable = np.ones(shape, bool)
    thh = np.full(shape, np.nan)
    gam = np.full(shape, np.nan)
    crit = np.full(shape, np.nan)
    upto = np.zeros(shape, bool)
    for i, p in enumerate(ps):
        for j, x in enumerate(xs):
            pt = frozen_point(spec, p, x)
            for k, nm in enumerate(names):
                K = None if nm == "open loop" else controllers[nm].at(p, x)
                if K is not None:
                    r = closed_loop_norms(spec, pt, K)
                else:
                    import control

                    r = closed_loop_norms(spec, pt, control.ss([], [], [], [[0.0]]))
                stable[k, i, j], thh[k, i, j], gam[k, i, j] = r["stable"], r["T_hh"], r["gamma"]
                Ksi = None if nm == "open loop" else controllers[nm].at_si(p, x)
                cd = critical_depths(engine_model(spec, p, x, Ksi), [spec.speed_rpm], spec.depth_max)
                crit[k, i, j], upto[k, i, j] = cd["depth_m"][0], cd["stable_up_to_max"][0]
    gain = crit / crit[0][None]
    ds = xr.Dataset(
        {"stable": (("controller", "pass_number", "location_m"), stable.astype(np.int8)),
         "T_hh": (("controller", "pass_number", "location_m"), thh),
         "gamma": (("controller", "pass_number", "location_m"), gam),
         "critical_depth_m": (("controller", "pass_number", "location_m"), crit),
         "stable_up_to_max": (("controller", "pass_number", "location_m"), upto.astype(np.int8)),
         "gain": (("controller", "pass_number", "location_m"), gain),
         "stable_at_design": (("controller", "pass_number", "location_m"),
                              (crit > spec.design_depth).astype(np.int8))},
        coords={"controller": names, "pass_number": ps, "location_m": xs},
        attrs={"speed_rpm": spec.speed_rpm, "design_depth_m": spec.design_depth,
               "depth_max_m": spec.depth_max, "nominal_location_m": spec.nominal_location,
               "location_range_m": list(spec.location_range)})
    return VerificationResult(ds)


def closed_loop_lobes(spec: TurningControlSpec, controllers: dict[str, TurningController], points,
                      speeds_rpm=None) -> xr.Dataset:
    """Exact closed-loop lobes per controller at (pass, location) points.

    Returns
    -------
    xarray.Dataset
        ``critical_depth_m`` (controller, point, speed_rpm) with ``depth_max`` where stable up
        to it, ``stable_up_to_max`` (int8); coordinates ``point_pass``, ``point_location_m``.
    """
    sp = (np.linspace(*spec.lobes_speed_range_rpm, spec.lobes_n_speeds) if speeds_rpm is None
          else np.asarray(speeds_rpm, float))
    names = ["open loop", *controllers]
    D = np.full((len(names), len(points), sp.size), np.nan)
    U = np.zeros_like(D, dtype=np.int8)
    for k, nm in enumerate(names):
        for i, (p, x) in enumerate(points):
            Ksi = None if nm == "open loop" else controllers[nm].at_si(p, x)
            cd = critical_depths(engine_model(spec, p, x, Ksi), sp, spec.depth_max)
            D[k, i], U[k, i] = cd["depth_m"], cd["stable_up_to_max"]
    return xr.Dataset({"critical_depth_m": (("controller", "point", "speed_rpm"), D),
                       "stable_up_to_max": (("controller", "point", "speed_rpm"), U)},
                      coords={"controller": names, "point": np.arange(len(points)), "speed_rpm": sp,
                              "point_pass": ("point", [float(p) for p, _ in points]),
                              "point_location_m": ("point", [float(x) for _, x in points])},
                      attrs={"depth_max_m": spec.depth_max})


def lobes_two_methods(spec: TurningControlSpec, controllers: dict[str, TurningController], points,
                      speeds_rpm, order: int | None = None) -> dict:
    """Exact (D-subdivision) against spectral collocation of the closed-loop delay system.

    Parameters
    ----------
    points : list of (pass, location)
    speeds_rpm : array_like
        A few speeds (spectral collocation of a 0.1 s delay needs about 6 nodes per chatter
        cycle: ``order`` defaults to ``6 f T + 10`` with f the highest shaft frequency + 20 %).
    order : int, optional
        Collocation intervals.

    Returns
    -------
    dict
        Per controller and point: ``exact_m``, ``spectral_m`` (lists), ``max_rel_diff``.
    """
    out = {}
    names = ["open loop", *controllers]
    for nm in names:
        rows = []
        for p, x in points:
            Ksi = None if nm == "open loop" else controllers[nm].at_si(p, x)
            m = engine_model(spec, p, x, Ksi)
            ex = critical_depths(m, speeds_rpm, spec.depth_max)["depth_m"]
            sp = []
            for n in np.atleast_1d(speeds_rpm):
                f = 1.2 * frozen_point(spec, p, x).omega / (2 * np.pi)
                o = order if order is not None else int(6 * f * 60.0 / n + 10)
                sp.append(critical_depths(m, [n], spec.depth_max, method="spectral", order=o)["depth_m"][0])
            sp = np.asarray(sp)
            rows.append({"pass": float(p), "location_m": float(x), "exact_m": ex.tolist(),
                         "spectral_m": sp.tolist(), "max_rel_diff": float(np.max(np.abs(sp - ex) / ex))})
        out[nm] = rows
    return out
