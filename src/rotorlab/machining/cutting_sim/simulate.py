"""``simulate_cutting``: checks, set-up of the step tables, the chunked compiled run, the result."""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from rotorlab.core.errors import ParameterError, message
from rotorlab.machining.cutting_sim import kernel as K
from rotorlab.machining.cutting_sim.discretise import discretise, schedule_index
from rotorlab.machining.cutting_sim.loop import ActuatorLoop, SampledController
from rotorlab.machining.cutting_sim.model import CuttingPlant, ProcessGeometry

__all__ = ["simulate_cutting", "prepare", "MIN_STEPS_PER_REV"]

#: Smallest accepted number of steps per revolution.
MIN_STEPS_PER_REV = 8
_CHUNK_STEPS = 250_000
_MAX_RECORDS = 2_000_000


def _num(name, v, unit, zero_ok=False):
    ok = isinstance(v, (int, float, np.floating, np.integer)) and not isinstance(v, bool) and \
        math.isfinite(v) and (v >= 0 if zero_ok else v > 0)
    if not ok:
        raise ParameterError(message(f"The '{name}'", f"a finite number {'>=' if zero_ok else '>'} 0 ({unit})",
                                     v, f"give {name} in {unit}."))
    return float(v)


def _steps_per_rev(steps_per_rev, T, controller):
    if steps_per_rev is None:
        if controller is None:
            return 256
        r = T / controller.Ts
        if abs(r - round(r)) > 1e-6 * r or round(r) < 1:
            raise ParameterError(message("The controller sample time 'Ts'", "a divisor of the revolution "
                                         f"period T = {T:.6g} s (or give steps_per_rev)", controller.Ts,
                                         "choose Ts = T / integer, or pass steps_per_rev so that "
                                         "Ts / (T / steps_per_rev) is an integer."))
        r = int(round(r))
        return r * max(1, math.ceil(200 / r))
    if isinstance(steps_per_rev, bool) or int(steps_per_rev) != steps_per_rev or steps_per_rev < MIN_STEPS_PER_REV:
        raise ParameterError(message("The 'steps_per_rev'", f"an integer >= {MIN_STEPS_PER_REV}", steps_per_rev,
                                     "use a few hundred steps per revolution (e.g. 300)."))
    return int(steps_per_rev)


def prepare(plant, geometry, speed_rpm, depth_m, feed_m_per_rev, *, duration_s=None, n_revs=None,
            controller=None, actuator=None, noise_std=0.0, steps_per_rev=None, record_every=None,
            schedule_fn=None, schedule_every=None, x0=None, divergence_limit=0.01, depth_scale=None) -> dict:
    """Validate the inputs and build everything the step loop needs (shared with the reference loop).

    Returns
    -------
    dict
        Step size ``dt`` (s), ``N`` steps per revolution, ``n_steps``, ``m_ctrl``, the geometry
        tables on the steps, the step matrices of :func:`~.discretise.discretise`, the actuator
        constants and the checked options.
    """
    if not isinstance(plant, CuttingPlant):
        raise ParameterError(message("The 'plant'", "a CuttingPlant", type(plant).__name__,
                                     "build one with CuttingPlant(A, Bf, Bu, Cd, Cy, Ca)."))
    if not isinstance(geometry, ProcessGeometry):
        raise ParameterError(message("The 'geometry'", "a ProcessGeometry", type(geometry).__name__,
                                     "build one with ProcessGeometry(chip_dir, force_dir, ...)."))
    speed = _num("speed_rpm", speed_rpm, "rpm")
    depth = _num("depth_m", depth_m, "m", zero_ok=True)
    feed = _num("feed_m_per_rev", feed_m_per_rev, "m", zero_ok=True)
    if geometry.chip_dir.shape[1] != plant.n_d or geometry.force_dir.shape[1] != plant.n_f:
        raise ParameterError(message("The geometry tables chip_dir / force_dir", f"{plant.n_d} / {plant.n_f} "
                                     "columns (plant n_d / n_f)", (geometry.chip_dir.shape, geometry.force_dir.shape),
                                     "match the plant's Cd rows and Bf columns."))
    if controller is not None and not isinstance(controller, SampledController):
        raise ParameterError(message("The 'controller'", "a SampledController or None", type(controller).__name__,
                                     "wrap the controller in SampledController(Ad, Bd, Cd, Dd, Ts)."))
    if actuator is not None and not isinstance(actuator, ActuatorLoop):
        raise ParameterError(message("The 'actuator'", "an ActuatorLoop or None", type(actuator).__name__,
                                     "use ActuatorLoop(actuator_preset('table_7_1'), mode=...)."))
    if controller is not None and (controller.n_y != plant.n_y or controller.n_u != plant.n_u):
        raise ParameterError(message("The controller size (n_u, n_y)", f"the plant's ({plant.n_u}, {plant.n_y})",
                                     (controller.n_u, controller.n_y), "match Dd to the plant's Bu and Cy."))
    if actuator is not None and plant.n_u == 0:
        raise ParameterError(message("The plant of an actuated simulation", "an actuator input Bu", None,
                                     "give Bu (and Ca) or drop the actuator."))
    T = 60.0 / speed
    N = _steps_per_rev(steps_per_rev, T, controller)
    dt = T / N
    m_ctrl = 1
    if controller is not None:
        r = controller.Ts / dt
        m_ctrl = int(round(r))
        if m_ctrl < 1 or abs(r - m_ctrl) > 1e-6 * max(r, 1.0):
            raise ParameterError(message("The controller sample time 'Ts'", f"a multiple of the step dt = "
                                         f"{dt:.6g} s (T / steps_per_rev)", controller.Ts,
                                         "choose steps_per_rev so that Ts * steps_per_rev / T is an integer."))
    lam = np.linalg.eigvals(plant.A.reshape(-1, plant.n, plant.n)) if plant.n else np.zeros(0)
    f_max = float(np.max(np.abs(lam.imag), initial=0.0)) / (2 * np.pi)
    if f_max * dt > 0.5:
        raise ParameterError(message("The 'steps_per_rev'", f"enough to resolve the highest plant frequency "
                                     f"{f_max:.4g} Hz (>= 2 steps per period, dt <= {0.5 / f_max:.3g} s)", N,
                                     f"use steps_per_rev >= {math.ceil(2 * f_max * T)} (10-20 steps per period "
                                     "of the chatter mode for accurate growth rates)."))
    if (duration_s is None) == (n_revs is None):
        raise ParameterError(message("The run length", "exactly one of duration_s (s) or n_revs",
                                     (duration_s, n_revs), "give one of them."))
    if n_revs is not None:
        if isinstance(n_revs, bool) or int(n_revs) != n_revs or n_revs < 1:
            raise ParameterError(message("The 'n_revs'", "an integer >= 1", n_revs, "give whole revolutions."))
        n_steps = int(n_revs) * N
    else:
        n_steps = max(1, int(round(_num("duration_s", duration_s, "s") / dt)))
    if record_every is None:
        record_every = max(1, math.ceil(n_steps / 200_000))
    if isinstance(record_every, bool) or int(record_every) != record_every or record_every < 1:
        raise ParameterError(message("The 'record_every'", "an integer >= 1 (steps)", record_every,
                                     "record every few steps, e.g. 10."))
    if n_steps // int(record_every) > _MAX_RECORDS:
        raise ParameterError(message("The number of recorded samples", f"<= {_MAX_RECORDS}",
                                     n_steps // int(record_every), "increase record_every."))
    x0 = np.zeros(plant.n) if x0 is None else np.array(x0, float)
    if x0.shape != (plant.n,) or not np.all(np.isfinite(x0)):
        raise ParameterError(message("The initial state 'x0'", f"{plant.n} finite numbers", x0.shape,
                                     "give the plant state at t = 0."))
    noise = np.broadcast_to(np.asarray(noise_std, float), (plant.n_y,)).copy() if np.ndim(noise_std) == 0 \
        else np.asarray(noise_std, float)
    if noise.shape != (plant.n_y,) or np.any(~np.isfinite(noise)) or np.any(noise < 0):
        raise ParameterError(message("The 'noise_std'", f"a number >= 0 or {plant.n_y} numbers >= 0 (sensor units)",
                                     noise_std, "give the standard deviation of each sensor's noise."))
    scheduled = plant.n_s > 1 or (controller is not None and controller.n_s > 1)
    if scheduled and schedule_fn is None:
        raise ParameterError(message("The 'schedule_fn' of a scheduled plant/controller",
                                     "a callable s(t) or a table (t, s)", None,
                                     "give e.g. lambda t: x_start - feed * speed_rpm / 60 * t."))
    if not scheduled and schedule_fn is not None:
        raise ParameterError(message("The 'schedule_fn'", "None without a scheduled plant or controller",
                                     "a schedule", "give CuttingPlant(..., s_grid=...) with stacked matrices."))
    se = N if schedule_every is None else schedule_every
    if isinstance(se, bool) or int(se) != se or se < 1:
        raise ParameterError(message("The 'schedule_every'", "an integer >= 1 (steps)", schedule_every,
                                     "update the schedule e.g. once per revolution."))
    div = _num("divergence_limit", divergence_limit, "m")
    tables = geometry.on_steps(N)
    constant = geometry.is_constant
    if depth_scale is not None:
        ds = np.asarray(depth_scale, float)
        if plant.n_s == 1 or ds.shape != (plant.n_s,) or not np.all(np.isfinite(ds)) or np.any(ds < 0):
            raise ParameterError(message("The 'depth_scale'", f"{plant.n_s} finite numbers >= 0 on the plant's "
                                         "s_grid (a scheduled plant)", np.shape(depth_scale),
                                         "give one width multiplier per grid point, e.g. 0 where there is no stock."))
        depth_scale = ds
    mats = discretise(plant, tables, depth, dt, constant, depth_scale)
    act = dict(mode=0, inv_gap=0, stiff=0, k=1.0, i0=0.0, gap=1.0, k_i=math.inf, k_x=0.0, f_lim=math.inf,
               i_lim=math.inf, v_lim=math.inf, R=0.0, L=0.0, Ka=0.0, a_R=1.0, a_c=1.0)
    if actuator is not None:
        pr = actuator.params
        act.update({k: pr[k] for k in ("k", "i0", "gap", "k_i", "k_x", "f_lim", "i_lim", "v_lim", "R", "L", "Ka")})
        act["mode"] = ("ideal", "current", "voltage").index(actuator.mode)
        act["inv_gap"] = int(actuator.inverse == "gap")
        act["stiff"] = int(actuator.plant_has_negative_stiffness)
        if act["L"] > 0:
            act["a_R"] = math.exp(-act["R"] * dt / act["L"])
            act["a_c"] = math.exp(-(act["R"] + act["Ka"]) * dt / act["L"])
    return dict(plant=plant, geometry=geometry, controller=controller, actuator=actuator, speed_rpm=speed,
                depth_m=depth, feed_m_per_rev=feed, T=T, N=N, dt=dt, m_ctrl=m_ctrl, n_steps=n_steps,
                record_every=int(record_every), schedule_every=int(se), schedule_fn=schedule_fn, x0=x0,
                noise_std=noise, divergence_limit=div, tables=tables, constant=constant, mats=mats, act=act,
                fe=feed * tables["feed_dir"], scheduled=scheduled)


def schedule_values(prep, t) -> np.ndarray:
    """Scheduling variable at times ``t`` (s) from a callable or a ``(t_table, s_table)`` pair."""
    fn = prep["schedule_fn"]
    if callable(fn):
        s = np.asarray(fn(np.asarray(t, float)), float)
        s = np.broadcast_to(s, np.shape(t)) if s.ndim == 0 else s
    else:
        tt, ss = (np.asarray(a, float) for a in fn)
        s = np.interp(t, tt, ss)
    if s.shape != np.shape(t) or not np.all(np.isfinite(s)):
        raise ParameterError(message("The 'schedule_fn' values", f"finite, one per time (shape {np.shape(t)})",
                                     f"shape {s.shape}", "return s(t) elementwise for an array t."))
    return s


def _ceil_div(a, b):
    return -(-a // b)


def simulate_cutting(plant: CuttingPlant, geometry: ProcessGeometry, speed_rpm: float, depth_m: float,
                     feed_m_per_rev: float, *, duration_s: float | None = None, n_revs: int | None = None,
                     controller: SampledController | None = None, actuator: ActuatorLoop | None = None,
                     noise_std=0.0, seed: int | None = 0, steps_per_rev: int | None = None,
                     record_every: int | None = None, schedule_fn=None, schedule_every: int | None = None,
                     x0=None, divergence_limit: float = 0.01, depth_scale=None,
                     progress: Callable[[float], None] | bool | None = None):
    """Simulate regenerative cutting with a sampled controller and an actuator in the loop.

    Parameters
    ----------
    plant : CuttingPlant
        Linear structure (optionally scheduled on ``s_grid``).
    geometry : ProcessGeometry
        Chip/force directions, width and contact over one revolution.
    speed_rpm : float
        Spindle speed (rpm); the delay is one revolution ``T = 60 / speed_rpm`` (s).
    depth_m : float
        Depth (width) of cut (m), >= 0.
    feed_m_per_rev : float
        Feed per revolution (m), >= 0.
    duration_s : float, optional
        Simulated time (s) (or ``n_revs``).
    n_revs : int, optional
        Simulated revolutions.
    controller : SampledController, optional
        Discrete controller from the sensors to the actuator commands (N).
    actuator : ActuatorLoop, optional
        Actuator model; with a controller but no actuator the force equals the command.
    noise_std : float or array_like of shape (n_y,)
        Standard deviation of white sensor noise at the controller samples (sensor units).
    seed : int, optional
        Seed of the noise generator (``numpy.random.default_rng``).
    steps_per_rev : int, optional
        Steps per revolution ``N`` (>= 8; ``dt = T / N``); default: 256 without a controller,
        else the smallest multiple of ``T / Ts`` that is >= 200.
    record_every : int, optional
        Record every this many steps (default: at most about 200 000 records).
    schedule_fn : callable or tuple of arrays, optional
        ``s(t)`` (t in s, vectorised) or ``(t_table, s_table)`` for a scheduled plant and/or
        controller (the same variable ``s`` for both, each on its own grid).
    schedule_every : int, optional
        Steps between schedule updates (default: once per revolution).
    x0 : array_like of shape (n,), optional
        Initial plant state.
    divergence_limit : float
        |d| (m) beyond which the run stops and is flagged as diverged.
    depth_scale : array_like of shape (n_s,), optional
        Width multiplier on the plant's ``s_grid`` (-): ``b = depth_scale(s) (depth width_scale
        + width_offset)``, interpolated like the step matrices (e.g. 0 where there is no stock).
    progress : callable or bool, optional
        Called with the completed fraction after each chunk (``True`` prints it).

    Returns
    -------
    CuttingSimResult

    Raises
    ------
    ParameterError
        Bad shapes, non-positive step/speed, too few steps per revolution, a sample time that
        is not a multiple of the step, a missing schedule, ...
    """
    from rotorlab.machining.cutting_sim.result import build_result

    pr = prepare(plant, geometry, speed_rpm, depth_m, feed_m_per_rev, duration_s=duration_s, n_revs=n_revs,
                 controller=controller, actuator=actuator, noise_std=noise_std, steps_per_rev=steps_per_rev,
                 record_every=record_every, schedule_fn=schedule_fn, schedule_every=schedule_every, x0=x0,
                 divergence_limit=divergence_limit, depth_scale=depth_scale)
    kern = K.kernel()
    N, n_steps, m, re_, se = pr["N"], pr["n_steps"], pr["m_ctrl"], pr["record_every"], pr["schedule_every"]
    p, mats, a, tb = pr["plant"], pr["mats"], pr["act"], pr["tables"]
    c = controller
    nc = 0 if c is None else c.nc
    ny, nu, nd, nf = p.n_y, p.n_u, p.n_d, p.n_f
    if c is not None:
        Adc, Bdc, Cdc, Ddc = c.stacked()
    else:
        Adc, Bdc, Cdc, Ddc = np.zeros((1, 0, 0)), np.zeros((1, 0, ny)), np.zeros((1, nu, 0)), np.zeros((1, nu, ny))
    fr = None if c is None else c.fractional
    glw = fr.weights() if fr is not None else np.zeros(1)
    gl_scale = fr.gain * c.Ts ** (-fr.lam) if fr is not None else 0.0
    rng = np.random.default_rng(seed)
    x = pr["x0"].copy()
    xc = np.zeros(nc)
    ring = np.zeros(N)
    glbuf = np.zeros(2 * glw.size)
    ust = np.zeros((2, nu))
    yh = np.zeros(ny)
    istate = np.zeros(1, np.int64)
    acc = np.zeros(len(K.ACC))
    ncol = 5 + nd + ny + 5 * nu + nf
    fp = np.array([pr["dt"], pr["divergence_limit"], a["k"], a["i0"], a["gap"], a["k_i"], a["k_x"], a["f_lim"],
                   a["i_lim"], a["v_lim"], a["R"], a["L"], a["Ka"], a["a_R"], a["a_c"], gl_scale])
    chunk = max(1, _CHUNK_STEPS // N) * N
    recs, revs = [], []
    code, done = K.OK, 0
    from rotorlab.core.interrupt import deferred_sigint

    with deferred_sigint() as flag:  # Ctrl-C is raised between chunks, never inside the kernel
        k0 = 0
        while k0 < n_steps:
            n = min(chunk, n_steps - k0)
            k1 = k0 + n
            n_rec = _ceil_div(k1, re_) - _ceil_div(k0, re_)
            first_sample = _ceil_div(k0, m)
            n_samp = _ceil_div(k1, m) - first_sample
            noise = rng.standard_normal((n_samp, ny)) * pr["noise_std"] if (c is not None and ny) \
                else np.zeros((max(n_samp, 1), ny))
            first_sched, sval = 0, np.zeros(1)
            sidx, swt, csidx, cswt = np.zeros(1, np.int64), np.zeros(1), np.zeros(1, np.int64), np.zeros(1)
            if pr["scheduled"]:
                first_sched = k0 // se
                ku = np.arange(first_sched, (k1 - 1) // se + 1) * se
                sval = schedule_values(pr, ku * pr["dt"])
                if p.n_s > 1:
                    sidx, swt = schedule_index(p.s_grid, sval)
                if c is not None and c.n_s > 1:
                    csidx, cswt = schedule_index(c.s_grid, sval)
            rec = np.full((n_rec, ncol), np.nan)
            rev = np.full((_ceil_div(n, N), K.REV_D0 + nd), np.nan)
            ip = np.array([k0, n, N, m, re_, se, int(not pr["constant"]), int(pr["geometry"].contact == "fly_over"),
                           a["mode"], a["inv_gap"], a["stiff"], int(pr["scheduled"]), first_sample, first_sched, k0 // N,
                           int(c is not None), int(fr is not None), 0 if fr is None else fr.input_index,
                           0 if fr is None else fr.output_index, glw.size - 1], np.int64)
            args = (ip, fp, mats["Phi"], mats["q0"], mats["q1"], mats["Gu"], mats["Phi0"], mats["Gu0"],
                    p.Cd, p.Cy, p.Ca, sidx, swt, sval, tb["chip_dir"], tb["force_dir"], mats["width"],
                    pr["fe"], mats["depth_scale"], Adc, Bdc, Cdc, Ddc, csidx, cswt, glw, noise, x, xc, ring,
                    glbuf, ust, yh, istate, acc, rec, rev)
            # one array layout (C-contiguous, writeable) -> one compiled signature, cached on disk
            code, done = kern(*(v if (v.flags.c_contiguous and v.flags.writeable) else np.require(
                v, v.dtype, ["C", "W", "A"]) for v in args))
            recs.append(rec)
            revs.append(rev)
            if progress:
                frac = (k0 + done) / n_steps
                progress(frac) if callable(progress) else print(f"cutting simulation: {100 * frac:.0f} %")
            if code != K.OK:
                done = k0 + done
                break
            done = k1
            k0 = k1
            flag.check()
    return build_result(pr, np.concatenate(recs), np.concatenate(revs), acc, int(code), int(done), seed)
