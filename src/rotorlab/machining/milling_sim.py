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
RK4 half steps are linear interpolations of the stored history. The kernel is compiled with
numba (about 2 ms for 2 s at 20 kHz, NOTES.md).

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

__all__ = ["simulate_milling", "MillingSimResult", "floquet_label", "LABELS", "CONTACTS"]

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

        _KERNEL = numba.njit(cache=True, nogil=True)(_integrate)
    return _KERNEL


_KERNEL = None


def _integrate(n_steps, n_tau, n_th, dt, tab, w, a0,
               wx, zx, mx, wy, zy, my, contact, state0, out):  # pragma: no cover - numba
    """RK4 over ``n_steps`` steps. ``out`` (n_steps + 1, 6): x, y, vx, vy, Fx, Fy.

    ``tab`` (2 n_th n_tau, 5): sin, cos, in-cut flag and the two force directions of tooth 0
    at every half step of one revolution (tooth j lags by j n_tau steps).
    Returns the index of the last finite step (n_steps if the run completed).
    """
    n_half = tab.shape[0]
    # surface histories: fly-over (per tooth, relative coordinate); thesis (x_T, y_T)
    surf = np.zeros((n_steps + 1, n_th))
    xt = np.zeros(n_steps + 1)
    yt = np.zeros(n_steps + 1)
    out[0, 0] = state0[0]
    out[0, 1] = state0[1]
    out[0, 2] = state0[2]
    out[0, 3] = state0[3]
    s = np.empty(4)
    k1 = np.empty(4)
    k2 = np.empty(4)
    k3 = np.empty(4)
    k4 = np.empty(4)
    tmp = np.empty(4)
    f = np.empty(2)
    dl = np.empty(4)  # delayed quantities at one stage time (x, y, xT, yT)
    sd = np.empty(n_th)  # delayed surface per tooth at one stage time

    for k in range(n_steps + 1):
        # ---- surface update at grid point k (uses the state at t_k) ----------------------
        xk = out[k, 0]
        yk = out[k, 1]
        kd = k - n_tau
        for j in range(n_th):
            hi = (2 * k - 2 * j * n_tau) % n_half
            sn = tab[hi, 0]
            cs = tab[hi, 1]
            jp = (j - 1) % n_th
            prev = surf[kd, jp] if kd >= 0 else 0.0
            cur = -(xk * sn + yk * cs)
            cand = prev - a0 * sn
            surf[k, j] = cand if cand > cur else cur
        xd = out[kd, 0] if kd >= 0 else 0.0
        yd = out[kd, 1] if kd >= 0 else 0.0
        xtd = xt[kd] if kd >= 0 else 0.0
        ytd = yt[kd] if kd >= 0 else 0.0
        xt[k] = xd if xd < a0 + xtd else a0 + xtd
        yt[k] = yd if yd < ytd else ytd
        # forces at t_k (stored)
        for q in range(4):
            s[q] = out[k, q]
        _stage_delayed(k, 0.0, n_tau, n_th, out, surf, xt, yt, dl, sd)
        _force(2 * k, s, dl, sd, tab, n_tau, w, a0, contact, f)
        out[k, 4] = f[0]
        out[k, 5] = f[1]
        if k == n_steps:
            break
        if not (abs(xk) < 1.0 and abs(yk) < 1.0):
            return k
        # ---- RK4 step k -> k + 1 ---------------------------------------------------------
        _rhs(s, f, wx, zx, mx, wy, zy, my, k1)
        _stage_delayed(k, 0.5, n_tau, n_th, out, surf, xt, yt, dl, sd)
        for q in range(4):
            tmp[q] = s[q] + 0.5 * dt * k1[q]
        _force(2 * k + 1, tmp, dl, sd, tab, n_tau, w, a0, contact, f)
        _rhs(tmp, f, wx, zx, mx, wy, zy, my, k2)
        for q in range(4):
            tmp[q] = s[q] + 0.5 * dt * k2[q]
        _force(2 * k + 1, tmp, dl, sd, tab, n_tau, w, a0, contact, f)
        _rhs(tmp, f, wx, zx, mx, wy, zy, my, k3)
        _stage_delayed(k, 1.0, n_tau, n_th, out, surf, xt, yt, dl, sd)
        for q in range(4):
            tmp[q] = s[q] + dt * k3[q]
        _force(2 * k + 2, tmp, dl, sd, tab, n_tau, w, a0, contact, f)
        _rhs(tmp, f, wx, zx, mx, wy, zy, my, k4)
        for q in range(4):
            out[k + 1, q] = s[q] + dt / 6.0 * (k1[q] + 2.0 * k2[q] + 2.0 * k3[q] + k4[q])
    return n_steps


def _stage_delayed(k, frac, n_tau, n_th, out, surf, xt, yt, dl, sd):  # pragma: no cover
    """Delayed quantities at ``t_k + frac dt - tau`` (linear interpolation of the history)."""
    ka = k - n_tau
    kb = ka + 1
    wa = 1.0 - frac
    wb = frac
    if frac == 0.0:
        kb = ka
        wb = 0.0
        wa = 1.0
    xa = out[ka, 0] if ka >= 0 else 0.0
    xb = out[kb, 0] if kb >= 0 else 0.0
    ya = out[ka, 1] if ka >= 0 else 0.0
    yb = out[kb, 1] if kb >= 0 else 0.0
    dl[0] = wa * xa + wb * xb
    dl[1] = wa * ya + wb * yb
    dl[2] = wa * (xt[ka] if ka >= 0 else 0.0) + wb * (xt[kb] if kb >= 0 else 0.0)
    dl[3] = wa * (yt[ka] if ka >= 0 else 0.0) + wb * (yt[kb] if kb >= 0 else 0.0)
    for j in range(n_th):
        jp = (j - 1) % n_th
        sa = surf[ka, jp] if ka >= 0 else 0.0
        sb = surf[kb, jp] if kb >= 0 else 0.0
        sd[j] = wa * sa + wb * sb


def _force(h2, s, dl, sd, tab, n_tau, w, a0, contact, f):  # pragma: no cover - numba
    """Cutting force (N) at half-step index ``h2`` for state ``s`` and delayed ``dl``/``sd``."""
    n_half = tab.shape[0]
    f[0] = 0.0
    f[1] = 0.0
    x = s[0]
    y = s[1]
    for j in range(sd.shape[0]):
        hi = (h2 - 2 * j * n_tau) % n_half
        if tab[hi, 2] == 0.0:
            continue
        sn = tab[hi, 0]
        cs = tab[hi, 1]
        fx = tab[hi, 3]
        fy = tab[hi, 4]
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
        f[0] += w * fx * h
        f[1] += w * fy * h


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

    Memory: the state history (6 values per step), the cut surface of every tooth and the
    result copies. Time: four force and right-hand-side evaluations per step, about
    0.1 us each per tooth (rough).
    """
    from rotorlab.core import budget

    nt = int(spec.n_teeth)
    return budget.time_steps(what, n_steps, 4,
                             "lower sample_rate_hz (20 kHz resolves the tool modes) or shorten "
                             "the duration.", stored_values=(n_steps + 1) * (8 + nt),
                             seconds_per_step=4 * (1e-7 * nt + 1e-7))


def simulate_milling(spec: MillingSpec, speed_rpm: float, depth_m: float, *,
                     feed_per_tooth_m: float = 1e-4, duration_s: float = 2.0,
                     fs_hz: float = 20000.0, contact: Literal["fly_over", "thesis", "linear"] = "fly_over",
                     initial_state=(0.0, 0.0, 0.0, 0.0)) -> MillingSimResult:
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
    _compile_helpers()
    kern = _kernel()
    n_tau = steps_per_tooth(speed_rpm, spec.n_teeth, fs_hz)
    tau = 60.0 / (speed_rpm * spec.n_teeth)
    dt = tau / n_tau
    n_steps = int(math.ceil(duration_s / dt))
    from rotorlab.core import budget

    budget.check(estimate_milling(spec, n_steps, f"The milling simulation at {speed_rpm:g} rpm "
                                  f"({duration_s:g} s in steps of {dt:.3g} s)"))
    from rotorlab.machining.forces import immersion_angles

    phi_st, phi_ex = immersion_angles(spec.radial_immersion, spec.mode)
    tab = _angle_table(spec, n_tau, dt, 2 * np.pi * speed_rpm / 60.0, phi_st, phi_ex)
    fy = spec.frequency_y_hz or spec.frequency_hz
    zy = spec.damping_ratio if spec.damping_ratio_y is None else spec.damping_ratio_y
    my = spec.modal_mass_y or spec.modal_mass
    out = np.zeros((n_steps + 1, 6))
    from rotorlab.core.interrupt import deferred_sigint

    with deferred_sigint():  # a Ctrl-C is raised after the compiled loop, not inside it
        last = kern(n_steps, n_tau, int(spec.n_teeth), dt, tab, float(depth_m),
                    float(feed_per_tooth_m), 2 * np.pi * spec.frequency_hz, spec.damping_ratio,
                    spec.modal_mass, 2 * np.pi * fy, zy, my, CONTACTS.index(contact),
                    np.asarray(initial_state, float), out)
    if last < n_steps or not np.all(np.isfinite(out)):
        raise UnstableError(message(
            "The milling simulation", "bounded tool displacements (< 1 m)",
            f"divergence at t = {last * dt:.3g} s ({speed_rpm:g} rpm, depth {depth_m * 1e3:g} mm, "
            f"contact '{contact}')",
            "the point is unstable; use contact=\"fly_over\" for the bounded chatter amplitude."))
    import xarray as xr

    t = np.arange(n_steps + 1) * dt
    ds = xr.Dataset(
        {"x": (("time_s",), out[:, 0], {"units": "m", "long_name": "tool displacement, feed"}),
         "y": (("time_s",), out[:, 1], {"units": "m", "long_name": "tool displacement, normal"}),
         "vx": (("time_s",), out[:, 2], {"units": "m/s"}),
         "vy": (("time_s",), out[:, 3], {"units": "m/s"}),
         "fx": (("time_s",), out[:, 4], {"units": "N"}),
         "fy": (("time_s",), out[:, 5], {"units": "N"})},
        coords={"time_s": t},
        attrs={"speed_rpm": float(speed_rpm), "depth_m": float(depth_m),
               "feed_per_tooth_m": float(feed_per_tooth_m), "n_teeth": int(spec.n_teeth),
               "tooth_period_s": tau, "steps_per_tooth": int(n_tau), "dt_s": dt, "contact": contact},
    )
    return MillingSimResult(ds, spec)


def _angle_table(spec, n_tau, dt, omega, phi_st, phi_ex) -> np.ndarray:
    """sin, cos, in-cut flag (eq 9.5) and force directions of tooth 0 per half step of a revolution."""
    h = np.arange(2 * spec.n_teeth * n_tau)
    ph = np.mod(omega * 0.5 * dt * h, 2 * np.pi)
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


def floquet_label(spec: MillingSpec, speed_rpm: float, depth_m: float, *, method: str = "sd1",
                  order: int | None = 60, tol: float = 1e-6) -> dict[str, Any]:
    """Ground-truth class of a point from the dominant Floquet multiplier of eq 9.14.

    Parameters
    ----------
    spec : MillingSpec
        The process.
    speed_rpm : float
        Spindle speed (rpm).
    depth_m : float
        Axial depth of cut (m).
    method : {"sd1", "sd0", "fd1", "spectral"}
        Stability method of :func:`rotorlab.stability.lobes.multipliers` (first-order
        semi-discretization by default, Insperger & Stepan 2004).
    order : int, optional
        Steps per period (semi/full discretization) or collocation order (spectral).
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

    mu = multipliers(milling_model(spec), float(speed_rpm), float(depth_m), method=method, order=order)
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
