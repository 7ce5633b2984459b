"""Time-domain simulation of 2-DOF milling with the fly-over nonlinearity (thesis eq 9.1-9.13).

The tool (modes in the feed direction x and the normal direction y, eq 9.6) is driven by the
cutting force of every tooth ``j`` in the cut (``g_j = 1``, eq 9.5)::

    F = w sum_j g_j [Kt cos phi_j + Kn sin phi_j, -Kt sin phi_j + Kn cos phi_j] h_j(t)

with the chip thickness ``h_j`` (m) along the tooth's radial direction. Three chip models
(``contact``):

``"linear"``
    eq 9.1 as written: ``h = (a0 + x(t - tau) - x(t)) sin phi + (y(t - tau) - y(t)) cos phi``,
    negative chips allowed. Its stability is exactly that of eq 9.14 (Floquet multipliers of
    the semi-discretization / spectral method); chatter grows without bound.
``"fly_over"`` (default)
    The tool leaves the cut: the surface seen by a tooth is the deepest of all previous
    passes (Jemielniak & Widota 1989; eq 9.8-9.9 applied along the radial direction, as in
    Insperger, Mann, Stepan & Bayly 2003), and the force is zero when ``h <= 0``. In the
    relative coordinate ``s(t)`` of the surface (m) the minimum over passes is the recursion
    ``s_j(t) = max(s_{j-1}(t - tau) - a0 sin phi, -(x sin phi + y cos phi))`` and
    ``h = max(0, a0 sin phi - (x sin phi + y cos phi) - s_{j-1}(t - tau))``.
``"thesis"``
    eq 9.8-9.13 literally: ``x_T = min(x(t-tau), a0 + x_T(t-tau))`` and
    ``y_T = min(y(t-tau), y_T(t-tau))`` component by component, ``x* = a0 + x_T - x``,
    ``y* = y_T - y`` and ``F = w H [max(x*, 0), max(y*, 0)]`` (the case table of eq 9.10-9.11).
    Without a feed offset in eq 9.9, ``y_T`` is a running minimum that never recovers, and
    the x and y surfaces are tracked separately although the chip is one thickness; chatter
    amplitudes are therefore larger than with ``"fly_over"`` (kept for comparison).

The sign convention is that of eq 9.1 and :mod:`rotorlab.machining.forces`: positive ``x``
moves the tool away from the uncut material. Integration is fixed-step RK4 with exactly
``n_tau`` steps per tooth period (a multiple of 100, so that the tool locus at 100 samples
per revolution and the once-per-revolution samples fall on the grid); delayed values at the
RK4 half steps are linear interpolations of the stored history. The grid is one of equal
spindle angle, so a spindle-speed change (:class:`MillingRun`, closed-loop regulation) changes
the step duration, never the delay in steps; only the history of the contact model in use is
updated. The kernel is compiled with numba (a few ms for 2 s at 20 kHz;
``benchmarks/bench_milling_sim.py``). A feed ramp (``feed_ramp_s``) reproduces the thesis
experiment (0.1 mm/rev reached in 4 s).

:func:`floquet_label` gives the ground-truth class of a point from the dominant Floquet
multiplier ``mu`` of eq 9.14 (stable ``|mu| < 1``; period doubling: ``mu`` real and negative;
Hopf: complex pair), with the chatter-frequency families of eq 9.20 and 9.21.
"""

from __future__ import annotations

import math
from typing import Any, Literal

import numpy as np

from rotorlab.core.errors import ParameterError, UnstableError, message
from rotorlab.core.result import Result, jsonable
from rotorlab.machining.spec import MillingSpec

__all__ = ["simulate_milling", "MillingRun", "MillingSimResult", "floquet_label", "LABELS", "CONTACTS"]

#: Class names of the chatter labels (index = class code).
LABELS = ("stable", "period_doubling", "hopf")
#: Chip/contact models of :func:`simulate_milling`.
CONTACTS = ("fly_over", "thesis", "linear")

_DIVERGED = 1.0  # m: displacements beyond this are a numerical/physical blow-up


def _kernel():
    """The compiled integrator (numba ``njit(cache=True)``), built on first use."""
    global _KERNEL
    if _KERNEL is None:
        import numba

        _compile_helpers()
        _KERNEL = numba.njit(cache=True, nogil=True)(_integrate)
    return _KERNEL


_KERNEL = None


def _integrate(k0, k1, n_tau, n_th, dts, ws, a0s, tab, wx, zx, mx, wy, zy, my, contact,
               out, surf, xt, yt):  # pragma: no cover - numba
    """RK4 from grid point ``k0`` to ``k1`` (angle grid: ``n_tau`` steps per tooth period).

    ``out`` (n + 1, 6): x, y, vx, vy, Fx, Fy; ``out[k0, :4]`` holds the start state. ``dts``,
    ``ws``, ``a0s`` (n + 1,): step duration (s), depth (m) and feed (m) at every grid point, so a
    spindle-speed change is a change of ``dts`` (the regenerative delay is always ``n_tau``
    steps of angle). Only the history of the chosen ``contact`` is updated: ``surf``
    (n + 1, n_th) for the fly-over model (0), ``xt``/``yt`` (n + 1,) for the thesis model (1),
    none for the linear model (2). Returns the last finite grid point (``k1`` when complete).
    """
    n_half = tab.shape[0]
    s = np.empty(4)
    k1s = np.empty(4)
    k2s = np.empty(4)
    k3s = np.empty(4)
    k4s = np.empty(4)
    tmp = np.empty(4)
    f = np.empty(2)
    dl = np.empty(4)  # delayed x, y (linear) or x_T, y_T (thesis) at one stage time
    sd = np.empty(n_th)  # delayed surface per tooth at one stage time (fly-over)
    for k in range(k0, k1 + 1):
        xk = out[k, 0]
        yk = out[k, 1]
        kd = k - n_tau
        a0 = a0s[k]
        w = ws[k]
        base = (2 * k) % n_half
        # ---- history update at grid point k (only the model in use) -------------------
        if contact == 0:
            for j in range(n_th):
                hi = base - 2 * j * n_tau
                if hi < 0:
                    hi += n_half
                sn = tab[hi, 0]
                cs = tab[hi, 1]
                jp = j - 1 if j > 0 else n_th - 1
                prev = surf[kd, jp] if kd >= 0 else 0.0
                cur = -(xk * sn + yk * cs)
                cand = prev - a0 * sn
                surf[k, j] = cand if cand > cur else cur
        elif contact == 1:
            xd = out[kd, 0] if kd >= 0 else 0.0
            yd = out[kd, 1] if kd >= 0 else 0.0
            xtd = xt[kd] if kd >= 0 else 0.0
            ytd = yt[kd] if kd >= 0 else 0.0
            xt[k] = xd if xd < a0 + xtd else a0 + xtd
            yt[k] = yd if yd < ytd else ytd
        for q in range(4):
            s[q] = out[k, q]
        _stage_delayed(k, 0.0, n_tau, n_th, contact, out, surf, xt, yt, dl, sd)
        _force(base, s, dl, sd, tab, n_tau, w, a0, contact, f)
        out[k, 4] = f[0]
        out[k, 5] = f[1]
        if k == k1:
            break
        if not (abs(xk) < 1.0 and abs(yk) < 1.0):
            return k
        dt = dts[k]
        # ---- RK4 step k -> k + 1 ------------------------------------------------------
        _rhs(s, f, wx, zx, mx, wy, zy, my, k1s)
        _stage_delayed(k, 0.5, n_tau, n_th, contact, out, surf, xt, yt, dl, sd)
        for q in range(4):
            tmp[q] = s[q] + 0.5 * dt * k1s[q]
        _force(base + 1, tmp, dl, sd, tab, n_tau, w, a0, contact, f)
        _rhs(tmp, f, wx, zx, mx, wy, zy, my, k2s)
        for q in range(4):
            tmp[q] = s[q] + 0.5 * dt * k2s[q]
        _force(base + 1, tmp, dl, sd, tab, n_tau, w, a0, contact, f)
        _rhs(tmp, f, wx, zx, mx, wy, zy, my, k3s)
        _stage_delayed(k, 1.0, n_tau, n_th, contact, out, surf, xt, yt, dl, sd)
        for q in range(4):
            tmp[q] = s[q] + dt * k3s[q]
        _force(base + 2, tmp, dl, sd, tab, n_tau, w, a0, contact, f)
        _rhs(tmp, f, wx, zx, mx, wy, zy, my, k4s)
        for q in range(4):
            out[k + 1, q] = s[q] + dt / 6.0 * (k1s[q] + 2.0 * k2s[q] + 2.0 * k3s[q] + k4s[q])
    return k1


def _stage_delayed(k, frac, n_tau, n_th, contact, out, surf, xt, yt, dl, sd):  # pragma: no cover
    """Delayed quantities one tooth period of angle before ``k + frac`` (linear interpolation)."""
    ka = k - n_tau
    kb = ka + 1
    wa = 1.0 - frac
    wb = frac
    if frac == 0.0:
        kb = ka
    if contact == 0:
        for j in range(n_th):
            jp = j - 1 if j > 0 else n_th - 1
            sa = surf[ka, jp] if ka >= 0 else 0.0
            sb = surf[kb, jp] if kb >= 0 else 0.0
            sd[j] = wa * sa + wb * sb
    elif contact == 1:
        dl[2] = wa * (xt[ka] if ka >= 0 else 0.0) + wb * (xt[kb] if kb >= 0 else 0.0)
        dl[3] = wa * (yt[ka] if ka >= 0 else 0.0) + wb * (yt[kb] if kb >= 0 else 0.0)
    else:
        dl[0] = wa * (out[ka, 0] if ka >= 0 else 0.0) + wb * (out[kb, 0] if kb >= 0 else 0.0)
        dl[1] = wa * (out[ka, 1] if ka >= 0 else 0.0) + wb * (out[kb, 1] if kb >= 0 else 0.0)


def _force(h2, s, dl, sd, tab, n_tau, w, a0, contact, f):  # pragma: no cover - numba
    """Cutting force (N) at half-step index ``h2`` for state ``s`` and delayed ``dl``/``sd``."""
    n_half = tab.shape[0]
    f[0] = 0.0
    f[1] = 0.0
    x = s[0]
    y = s[1]
    if h2 >= n_half:
        h2 -= n_half
    for j in range(sd.shape[0]):
        hi = h2 - 2 * j * n_tau
        if hi < 0:
            hi += n_half
        if tab[hi, 2] == 0.0:
            continue
        sn = tab[hi, 0]
        cs = tab[hi, 1]
        if contact == 2:  # linear, eq 9.1
            h = (a0 + dl[0] - x) * sn + (dl[1] - y) * cs
        elif contact == 0:  # fly-over along the radial direction
            h = a0 * sn - (x * sn + y * cs) - sd[j]
            if h < 0.0:
                h = 0.0
        else:  # thesis eq 9.8-9.13
            xs = a0 + dl[2] - x
            ys = dl[3] - y
            if xs < 0.0:
                xs = 0.0
            if ys < 0.0:
                ys = 0.0
            h = xs * sn + ys * cs
        f[0] += w * tab[hi, 3] * h
        f[1] += w * tab[hi, 4] * h


def _rhs(s, f, wx, zx, mx, wy, zy, my, d):  # pragma: no cover - numba
    d[0] = s[2]
    d[1] = s[3]
    d[2] = f[0] / mx - 2.0 * zx * wx * s[2] - wx * wx * s[0]
    d[3] = f[1] / my - 2.0 * zy * wy * s[3] - wy * wy * s[1]


def _compile_helpers():
    import numba

    g = globals()
    for name in ("_stage_delayed", "_force", "_rhs"):
        fn = g[name]
        if not hasattr(fn, "py_func"):
            g[name] = numba.njit(cache=True, nogil=True, inline="always")(fn)


def steps_per_tooth(speed_rpm: float, n_teeth: int, fs_hz: float) -> int:
    """Integration steps per tooth period: ``>= tau fs``, rounded up to a multiple of 100.

    Examples
    --------
    >>> steps_per_tooth(2000.0, 1, 20000.0)
    600
    """
    tau = 60.0 / (speed_rpm * n_teeth)
    return int(100 * math.ceil(tau * fs_hz / 100.0 - 1e-9))


def estimate_milling(spec: MillingSpec, n_steps: int, what: str = "The milling simulation"):
    """Cost of a milling simulation of ``n_steps`` RK4 steps (:mod:`rotorlab.core.budget`).

    Memory: the state history (6 values per step), the step, depth and feed schedules, the cut
    surface of every tooth and the result copies. Time: four force and right-hand-side
    evaluations per step, about 0.1 us each per tooth (rough).
    """
    from rotorlab.core import budget

    nt = int(spec.n_teeth)
    return budget.time_steps(what, n_steps, 4,
                             "lower sample_rate_hz (20 kHz resolves the tool modes) or shorten "
                             "the duration.", stored_values=(n_steps + 1) * (11 + nt),
                             seconds_per_step=4 * (1e-7 * nt + 1e-7))


def _schedule_times(t0: float, t_end: float, dphi: float, rpm_a: float, rpm_b: float,
                    ramp_s: float) -> np.ndarray:
    """Grid times (s) of equal angle steps ``dphi`` (rad) from ``t0`` until ``t_end`` is reached.

    The speed goes linearly from ``rpm_a`` to ``rpm_b`` over ``ramp_s`` (s) and then holds; the
    angle is its exact integral, inverted in closed form (quadratic during the ramp).
    """
    oa, ob = 2 * np.pi * rpm_a / 60.0, 2 * np.pi * rpm_b / 60.0
    if oa == ob or ramp_s <= 0:
        n = int(math.ceil((t_end - t0) * ob / dphi - 1e-9))
        return t0 + np.arange(n + 1) * (dphi / ob)
    r = min(ramp_s, t_end - t0)
    alpha = (ob - oa) / ramp_s
    o_r = oa + alpha * r
    phi_r = oa * r + 0.5 * alpha * r * r
    phi_end = phi_r + o_r * (t_end - t0 - r)
    n = int(math.ceil(phi_end / dphi - 1e-9))
    phi = np.arange(n + 1) * dphi
    t = np.empty(n + 1)
    m = phi <= phi_r
    t[m] = 2 * phi[m] / (oa + np.sqrt(np.maximum(oa * oa + 2 * alpha * phi[m], 0.0)))  # stable root
    t[~m] = r + (phi[~m] - phi_r) / o_r
    return t0 + t


class MillingRun:
    """A milling simulation advanced in chunks (closed-loop spindle control, schedules).

    The time-domain kernel steps on an angle grid: ``steps_per_tooth`` steps per tooth period,
    chosen at ``max_speed_rpm`` so the time step stays at or below ``1 / fs_hz``. A speed change
    changes the duration of the steps, never the regenerative delay in steps, so the cut surface
    of the previous passes stays exact across speed changes.

    Parameters
    ----------
    spec : MillingSpec
        The process (equal pitch).
    max_speed_rpm : float
        Highest spindle speed of the run (rpm).
    max_duration_s : float
        Longest simulated time (s): sets the preallocated history.
    fs_hz : float
        Target integration rate (Hz).
    contact : {"fly_over", "thesis", "linear"}
        Chip model.
    feed_per_tooth_m : float
        Feed per tooth (m) once the feed ramp is over.
    feed_ramp_s : float
        Feed ramp from zero to ``feed_per_tooth_m`` (s); 0: full feed from the start (the
        thesis experiment reaches 0.1 mm/rev in 4 s).
    initial_state : sequence of 4 floats
        ``x, y`` (m), ``x', y'`` (m/s) at t = 0.

    Examples
    --------
    >>> run = MillingRun(MillingSpec(), 2300.0, 0.4)
    >>> run.advance(0.2, 2125.0, 1e-3); run.advance(0.2, 2200.0, 1e-3, ramp_s=0.05)
    >>> r = run.result(); round(float(r.data["spindle_rpm"].values[-1]))
    2200
    """

    def __init__(self, spec: MillingSpec, max_speed_rpm: float, max_duration_s: float, *,
                 fs_hz: float = 20000.0, contact: str = "fly_over", feed_per_tooth_m: float = 1e-4,
                 feed_ramp_s: float = 0.0, initial_state=(0.0, 0.0, 0.0, 0.0)):
        _check(spec, max_speed_rpm, 0.0, feed_per_tooth_m, max_duration_s, fs_hz, contact, initial_state)
        if not (np.isfinite(feed_ramp_s) and feed_ramp_s >= 0):
            raise ParameterError(message("The 'feed_ramp_s'", "a number >= 0 (s)", feed_ramp_s,
                                         "use 0 (full feed at once) or e.g. 4 s (thesis experiment)."))
        self.spec = spec
        self.contact = contact
        self.n_th = int(spec.n_teeth)
        self.n_tau = steps_per_tooth(max_speed_rpm, self.n_th, fs_hz)
        self.dphi = 2 * np.pi / (self.n_th * self.n_tau)
        self.max_speed_rpm = float(max_speed_rpm)
        self.feed = float(feed_per_tooth_m)
        self.feed_ramp_s = float(feed_ramp_s)
        dt_min = self.dphi / (2 * np.pi * max_speed_rpm / 60.0)
        n_max = int(math.ceil(max_duration_s / dt_min * 1.000001)) + 2
        from rotorlab.core import budget

        budget.check(estimate_milling(spec, n_max, f"The milling simulation up to {max_speed_rpm:g} rpm "
                                      f"({max_duration_s:g} s in steps of {dt_min:.3g} s)"))
        self.out = np.zeros((n_max + 1, 6))
        self.out[0, :4] = np.asarray(initial_state, float)
        self.t = np.zeros(n_max + 1)
        self.rpm = np.zeros(n_max + 1)
        self.ws = np.zeros(n_max + 1)
        self.a0s = np.zeros(n_max + 1)
        self.dts = np.zeros(n_max + 1)
        self.surf = np.zeros((n_max + 1, self.n_th) if contact == "fly_over" else (1, 1))
        self.xt = np.zeros(n_max + 1 if contact == "thesis" else 1)
        self.yt = np.zeros_like(self.xt)
        from rotorlab.machining.forces import immersion_angles

        phi_st, phi_ex = immersion_angles(spec.radial_immersion, spec.mode)
        self.tab = _angle_table(spec, self.n_tau, phi_st, phi_ex)
        fy = spec.frequency_y_hz or spec.frequency_hz
        zy = spec.damping_ratio if spec.damping_ratio_y is None else spec.damping_ratio_y
        my = spec.modal_mass_y or spec.modal_mass
        self._modal = (2 * np.pi * spec.frequency_hz, spec.damping_ratio, spec.modal_mass, 2 * np.pi * fy, zy, my)
        self.k = 0  # last computed grid point
        self.speed0 = None

    @property
    def time_s(self) -> float:
        """Simulated time so far (s)."""
        return float(self.t[self.k])

    @property
    def steps_per_rev(self) -> int:
        """Grid points per spindle revolution."""
        return self.n_tau * self.n_th

    def advance(self, duration_s: float, speed_rpm: float, depth_m: float, *,
                speed_to_rpm: float | None = None, ramp_s: float = 0.0) -> None:
        """Simulate ``duration_s`` (s) more at ``depth_m`` (m).

        The spindle is at ``speed_rpm`` (rpm) at the start of the chunk; with ``speed_to_rpm`` it
        moves linearly to that speed over ``ramp_s`` (s) (or over the whole chunk if 0) and holds.
        With ``ramp_s`` alone the speed ramps from the current speed to ``speed_rpm``.
        """
        if self.speed0 is None:
            self.speed0 = float(speed_rpm)
        t0 = self.time_s
        cur = float(self.rpm[self.k]) if self.k > 0 else float(speed_rpm)
        if speed_to_rpm is not None:
            a, b, r = float(speed_rpm), float(speed_to_rpm), ramp_s or duration_s
        elif ramp_s > 0:
            a, b, r = cur, float(speed_rpm), ramp_s
        else:
            a, b, r = float(speed_rpm), float(speed_rpm), duration_s
        for name, v in (("speed_rpm", a), ("speed_to_rpm", b)):
            if not (np.isfinite(v) and 0 < v <= self.max_speed_rpm * (1 + 1e-9)):
                raise ParameterError(message(f"The '{name}'", f"in (0, {self.max_speed_rpm:g}] rpm "
                                             "(the run's max_speed_rpm)", v, "raise max_speed_rpm."))
        if not (np.isfinite(depth_m) and depth_m >= 0 and duration_s > 0):
            raise ParameterError(message("The chunk", "depth_m >= 0 (m) and duration_s > 0 (s)",
                                         (depth_m, duration_s), "give a positive duration."))
        tg = _schedule_times(t0, t0 + duration_s, self.dphi, a, b, r)
        n_new = tg.size - 1
        k0, k1 = self.k, self.k + n_new
        if k1 >= self.out.shape[0]:
            raise ParameterError(message("The simulated time", f"at most the run's max_duration_s "
                                         f"(room for {self.out.shape[0] - 1} steps)", f"{k1} steps",
                                         "create the MillingRun with a longer max_duration_s."))
        self.t[k0:k1 + 1] = tg
        self.dts[k0:k1] = np.diff(tg)
        self.rpm[k0:k1 + 1] = np.interp(tg, [t0, t0 + r], [a, b])
        self.ws[k0:k1 + 1] = float(depth_m)
        ramp = self.feed_ramp_s
        self.a0s[k0:k1 + 1] = self.feed * (np.clip(tg / ramp, 0.0, 1.0) if ramp > 0 else 1.0)
        kern = _kernel()
        from rotorlab.core.interrupt import deferred_sigint

        with deferred_sigint():  # a Ctrl-C is raised after the compiled loop, not inside it
            last = kern(k0, k1, self.n_tau, self.n_th, self.dts, self.ws, self.a0s, self.tab,
                        *self._modal, CONTACTS.index(self.contact), self.out, self.surf, self.xt, self.yt)
        if last < k1 or not np.all(np.isfinite(self.out[k0:k1 + 1])):
            raise UnstableError(message(
                "The milling simulation", "bounded tool displacements (< 1 m)",
                f"divergence at t = {self.t[last]:.3g} s ({self.rpm[last]:g} rpm, depth "
                f"{depth_m * 1e3:g} mm, contact '{self.contact}')",
                "the point is unstable; use contact=\"fly_over\" for the bounded chatter amplitude."))
        self.k = k1

    def arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(t, x, y)`` so far (s, m, m): views, without building a result (fast path)."""
        n = self.k + 1
        return self.t[:n], self.out[:n, 0], self.out[:n, 1]

    def result(self) -> MillingSimResult:
        """The simulated record so far as a :class:`MillingSimResult` (copies)."""
        import xarray as xr

        n = self.k + 1
        o = self.out[:n]
        data = {"x": (("time_s",), o[:, 0].copy(), {"units": "m", "long_name": "tool displacement, feed"}),
                "y": (("time_s",), o[:, 1].copy(), {"units": "m", "long_name": "tool displacement, normal"}),
                "vx": (("time_s",), o[:, 2].copy(), {"units": "m/s"}),
                "vy": (("time_s",), o[:, 3].copy(), {"units": "m/s"})}
        data["fx"] = (("time_s",), o[:, 4].copy(), {"units": "N"})
        data["fy"] = (("time_s",), o[:, 5].copy(), {"units": "N"})
        rpm, ws, a0 = self.rpm[:n], self.ws[:n], self.a0s[:n]
        scheduled = bool(np.ptp(rpm) > 0 or np.ptp(ws) > 0 or np.ptp(a0) > 0)
        if scheduled:
            data["spindle_rpm"] = (("time_s",), rpm.copy(), {"units": "rpm"})
            data["depth"] = (("time_s",), ws.copy(), {"units": "m"})
            data["feed_per_tooth"] = (("time_s",), a0.copy(), {"units": "m"})
        tau = 60.0 / (self.speed0 * self.n_th)
        ds = xr.Dataset(data, coords={"time_s": self.t[:n].copy()}, attrs={
            "speed_rpm": float(self.speed0), "depth_m": float(ws[0]), "feed_per_tooth_m": self.feed,
            "n_teeth": self.n_th, "tooth_period_s": tau, "steps_per_tooth": int(self.n_tau),
            "dt_s": float(self.dts[0]), "contact": self.contact, "scheduled": int(scheduled),
            "feed_ramp_s": self.feed_ramp_s})
        return MillingSimResult(ds, self.spec)


def simulate_milling(spec: MillingSpec, speed_rpm: float, depth_m: float, *,
                     feed_per_tooth_m: float = 1e-4, duration_s: float = 2.0,
                     fs_hz: float = 20000.0, contact: Literal["fly_over", "thesis", "linear"] = "fly_over",
                     initial_state=(0.0, 0.0, 0.0, 0.0), feed_ramp_s: float = 0.0) -> MillingSimResult:
    """Simulate the milling process at one (speed, depth) point.

    Parameters
    ----------
    spec : MillingSpec
        Tool, modes, cutting coefficients, immersion (equal pitch only).
    speed_rpm : float
        Spindle speed (rpm).
    depth_m : float
        Axial depth of cut ``w`` (m), >= 0.
    feed_per_tooth_m : float
        Feed per tooth pass ``a0`` (m); 0.1 mm per revolution with one flute in the thesis.
    duration_s : float
        Simulated time (s).
    fs_hz : float
        Target integration rate (Hz); the step is ``tau / n_tau`` with ``n_tau`` the next
        multiple of 100 of ``tau fs_hz``.
    contact : {"fly_over", "thesis", "linear"}
        Chip model (see the module docstring).
    initial_state : sequence of 4 floats
        ``x, y`` (m) and ``x', y'`` (m/s) at t = 0.
    feed_ramp_s : float
        Feed ramp from zero to ``feed_per_tooth_m`` (s), as in the thesis experiment (0.1 mm/rev
        reached in 4 s); 0: full feed from the start.

    Returns
    -------
    MillingSimResult

    Raises
    ------
    ParameterError
        Bad speed, depth, feed, duration, rate, contact or a variable-pitch spec.
    UnstableError
        The displacement exceeded 1 m (only the unbounded ``"linear"`` model does this).

    Examples
    --------
    >>> r = simulate_milling(MillingSpec(), 2125.0, 1e-3, duration_s=0.2)
    >>> r.data["x"].dims
    ('time_s',)
    """
    _check(spec, speed_rpm, depth_m, feed_per_tooth_m, duration_s, fs_hz, contact, initial_state)
    run = MillingRun(spec, speed_rpm, duration_s, fs_hz=fs_hz, contact=contact,
                     feed_per_tooth_m=feed_per_tooth_m, feed_ramp_s=feed_ramp_s, initial_state=initial_state)
    run.advance(duration_s, speed_rpm, depth_m)
    return run.result()


def _angle_table(spec, n_tau, phi_st, phi_ex) -> np.ndarray:
    """sin, cos, in-cut flag (eq 9.5) and force directions of tooth 0 per half step of a revolution."""
    h = np.arange(2 * spec.n_teeth * n_tau)
    ph = np.mod(2 * np.pi * h / (2 * spec.n_teeth * n_tau), 2 * np.pi)
    sn, cs = np.sin(ph), np.cos(ph)
    g = ((ph > phi_st) & (ph < phi_ex)).astype(float)
    return np.ascontiguousarray(np.stack([sn, cs, g, spec.kt * cs + spec.kn * sn,
                                          -spec.kt * sn + spec.kn * cs], axis=1))


def _check(spec, speed_rpm, depth_m, feed, duration_s, fs_hz, contact, initial_state):
    if not isinstance(spec, MillingSpec):
        raise ParameterError(message("The 'spec'", "a MillingSpec", type(spec).__name__,
                                     "build one with MillingSpec(...)."))
    if spec.pitch_deg is not None:
        raise ParameterError(message("The MillingSpec 'pitch_deg'", "None (equal pitch) for the "
                                     "time-domain simulation", spec.pitch_deg,
                                     "remove pitch_deg; variable pitch is analysed by the lobes only."))
    checks = (("speed_rpm", speed_rpm, "rpm", False), ("depth_m", depth_m, "m", True),
              ("feed_per_tooth_m", feed, "m", True), ("duration_s", duration_s, "s", False),
              ("fs_hz", fs_hz, "Hz", False))
    for name, v, unit, zero_ok in checks:
        ok = isinstance(v, (int, float, np.floating, np.integer)) and np.isfinite(v) and (
            v >= 0 if zero_ok else v > 0)
        if not ok:
            raise ParameterError(message(f"The '{name}'", f"a finite number {'>=' if zero_ok else '>'} 0 ({unit})",
                                         v, f"give {name} in {unit}."))
    if fs_hz < 20 * max(spec.frequency_hz, spec.frequency_y_hz or 0):
        raise ParameterError(message("The 'fs_hz'", "at least 20 x the natural frequency", fs_hz,
                                     "use fs_hz = 20000 (RK4 needs about 20 steps per vibration period)."))
    if duration_s * fs_hz > 2e7:
        raise ParameterError(message("The simulation size duration_s * fs_hz", "<= 2e7 steps",
                                     duration_s * fs_hz, "shorten the simulation or lower fs_hz."))
    if contact not in CONTACTS:
        import difflib

        close = difflib.get_close_matches(str(contact), CONTACTS, n=1)
        raise ParameterError(message("The 'contact'", f"one of {CONTACTS}", contact,
                                     f"use {close[0]!r}." if close else "use 'fly_over'."))
    if np.shape(initial_state) != (4,) or not np.all(np.isfinite(np.asarray(initial_state, float))):
        raise ParameterError(message("The 'initial_state'", "4 finite numbers (x, y in m; x', y' in m/s)",
                                     initial_state, "give e.g. (0, 0, 0, 0)."))


class MillingSimResult(Result):
    """Simulated tool motion ``x, y`` (m), velocities and cutting forces ``fx, fy`` (N).

    Attributes of ``data``: ``speed_rpm``, ``depth_m``, ``tooth_period_s``, ``steps_per_tooth``.
    """

    @property
    def steady(self) -> slice:
        """Index slice of the analysed part: the last half of the record, whole revolutions."""
        n = self.data.sizes["time_s"]
        per_rev = int(self.data.attrs["steps_per_tooth"]) * int(self.data.attrs["n_teeth"])
        n_rev = (n - 1) // per_rev
        start = (n_rev - max(n_rev // 2, 1)) * per_rev
        return slice(start, n)

    def sampled(self, fs_hz: float, start_s: float = 0.0):
        """``(t, x, y)`` resampled at ``fs_hz`` (Hz) by linear interpolation from ``start_s`` (s)."""
        t = self.data["time_s"].values
        tt = np.arange(start_s, t[-1], 1.0 / fs_hz)
        return tt, np.interp(tt, t, self.data["x"].values), np.interp(tt, t, self.data["y"].values)

    def per_revolution(self, samples_per_rev: int = 1, steady: bool = True):
        """``(x, y)`` sampled ``samples_per_rev`` times per revolution (on the grid).

        ``samples_per_rev`` must divide the steps per revolution (a multiple of 100).
        """
        per_rev = int(self.data.attrs["steps_per_tooth"]) * int(self.data.attrs["n_teeth"])
        if samples_per_rev < 1 or per_rev % samples_per_rev:
            raise ParameterError(message("The 'samples_per_rev'", f"a divisor of {per_rev}",
                                         samples_per_rev, "use 1, 10, 50 or 100."))
        sl = self.steady if steady else slice(0, None)
        idx = np.arange(sl.start or 0, self.data.sizes["time_s"], per_rev // samples_per_rev)
        return self.data["x"].values[idx], self.data["y"].values[idx]

    def summary(self) -> dict[str, Any]:
        """Peak-to-peak amplitudes (um), maximum force (N), once-per-revolution verdict.

        Computed over :attr:`steady` (the last half). The verdict needs a record long enough
        for the start-up transient to decay (about 1 s or more for this lightly damped tool;
        a short record of a stable point can still read as chatter).
        """
        from rotorlab.signal.indicators import once_per_rev_indicator

        sl = self.steady
        x = self.data["x"].values[sl]
        y = self.data["y"].values[sl]
        xs, ys = self.per_revolution(1)
        ind = once_per_rev_indicator(xs, ys, x, y)
        a = self.data.attrs
        return jsonable({
            "kind": self.kind, "speed_rpm": a["speed_rpm"], "depth_m": a["depth_m"],
            "contact": a["contact"],
            "peak_to_peak_x_um": 1e6 * float(np.ptp(x)), "peak_to_peak_y_um": 1e6 * float(np.ptp(y)),
            "max_force_N": float(np.hypot(self.data["fx"].values[sl], self.data["fy"].values[sl]).max()),
            "chatter": ind["verdict"] != "stable", "verdict": ind["verdict"],
            "once_per_rev_spread": ind["spread"], "period_two_ratio": ind["period_two_ratio"],
        })

    def plot(self, ax=None):
        """Feed-direction displacement (um) with the once-per-revolution samples."""
        import matplotlib.pyplot as plt

        if ax is None:
            _, ax = plt.subplots(figsize=(7, 3))
        t = self.data["time_s"].values
        ax.plot(t, 1e6 * self.data["x"].values, lw=0.5, label="x (feed)")
        per_rev = int(self.data.attrs["steps_per_tooth"]) * int(self.data.attrs["n_teeth"])
        ax.plot(t[::per_rev], 1e6 * self.data["x"].values[::per_rev], ".", ms=3, color="tab:red",
                label="once per revolution")
        a = self.data.attrs
        ax.set_title(f"{a['speed_rpm']:.0f} rpm, depth {1e3 * a['depth_m']:.2f} mm ({a['contact']})", fontsize=9)
        ax.set_xlabel("time (s)")
        ax.set_ylabel("x (um)")
        ax.legend(fontsize=7)
        return ax


def floquet_label(spec: MillingSpec, speed_rpm: float, depth_m: float, *, method: str = "controlled",
                  order: int | None = None, tol: float = 1e-6) -> dict[str, Any]:
    """Ground-truth class of a point from the dominant Floquet multiplier of eq 9.14.

    Parameters
    ----------
    spec : MillingSpec
        The process.
    speed_rpm : float
        Spindle speed (rpm).
    depth_m : float
        Axial depth of cut (m).
    method : {"controlled", "sd1", "sd0", "fd1", "spectral"}
        "controlled" (default): the error-controlled multiplier of
        :func:`rotorlab.stability.adaptive.controlled_multiplier` (spectral collocation at two
        resolutions, refined until ``| |mu| - 1 |`` exceeds the error estimate, 1e-4 target);
        the others: one evaluation of :func:`rotorlab.stability.lobes.multipliers`.
    order : int, optional
        Steps per period (semi/full discretization) or collocation order (spectral); for
        "controlled" the starting order (automatic by default).
    tol : float
        ``|Im mu| <= tol |mu|`` counts as real.

    Returns
    -------
    dict
        ``label`` (one of :data:`LABELS`), ``code`` (its index), ``multiplier`` (complex),
        ``modulus``, ``chatter_frequencies_hz`` (eq 9.20 ``+-omega + n 2 pi / tau`` for Hopf
        or eq 9.21 ``pi/tau + n 2 pi / tau`` for period doubling, n = 0..4, in Hz, positive).

    Examples
    --------
    >>> floquet_label(MillingSpec(), 2125.0, 1e-3)["label"]
    'stable'
    """
    from rotorlab.machining.milling import milling_model
    from rotorlab.stability.lobes import multipliers

    if method == "controlled":
        from rotorlab.stability.adaptive import controlled_multiplier

        m0 = controlled_multiplier(milling_model(spec), float(speed_rpm), float(depth_m), tol=1e-4,
                                   order=order)["multiplier"]
    else:
        mu = multipliers(milling_model(spec), float(speed_rpm), float(depth_m), method=method,
                         order=order)
        m0 = complex(mu[0])
    tau = 60.0 / (speed_rpm * spec.n_teeth)
    real = abs(m0.imag) <= tol * max(abs(m0), 1e-300)
    if abs(m0) < 1.0:
        label = "stable"
    elif real and m0.real < 0:
        label = "period_doubling"
    else:
        label = "hopf"
    return {"label": label, "code": LABELS.index(label), "multiplier": m0, "modulus": abs(m0),
            "chatter_frequencies_hz": chatter_frequency_family(m0, tau)}


def chatter_frequency_family(mu: complex, tau: float, n_max: int = 4) -> list[float]:
    """Positive chatter frequencies (Hz) of multiplier ``mu`` for delay ``tau`` (s), eq 9.20/9.21.

    ``f = (+-arg(mu)/tau + 2 pi n / tau) / (2 pi)``; for ``mu = -1`` this is eq 9.21
    ``(pi/tau + 2 pi n/tau) / (2 pi)``.

    Examples
    --------
    >>> chatter_frequency_family(-1.0 + 0j, 0.01, n_max=2)
    [50.0, 150.0, 250.0]
    """
    base = float(abs(np.angle(mu))) / (2 * np.pi * tau)
    fam = set()
    for n in range(n_max + 1):
        for f in (base + n / tau, -base + n / tau):
            if f > 1e-9:
                fam.add(round(f, 9))
    return sorted(fam)
