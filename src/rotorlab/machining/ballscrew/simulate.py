"""Closed-loop time and frequency responses of the ball screw drive (thesis sec. 6.5).

Time responses are LPV simulations: the plant (and a scheduled controller) vary with the
carriage position, which is itself the state ``x2``.  The closed-loop matrices of
:func:`rotorlab.machining.ballscrew.control.closed_loop` are tabulated on a fine position
grid (exact plant, controller gains interpolated on their own design grid) and interpolated
linearly in ``x2`` at every stage of a fixed-step RK4 integrator (a small numba kernel).  The
step is shortened to ``1 / rho(A)`` for fast closed loops; a diverging run stops and is
flagged (never a NaN result).

References: the reference trajectories (abrupt 150 mm move; 7th-order smooth full-travel
move) and the one-tooth milling disturbance at the tooth-passing frequency follow thesis
sec. 6.5.1-6.5.2; the durations and the force amplitude are not given there (see
:class:`~rotorlab.machining.ballscrew.spec.BallScrewStudySpec`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rotorlab.control import lti
from rotorlab.core.errors import ParameterError, message
from rotorlab.core.result import Result
from rotorlab.machining.ballscrew.control import AxisDesign, closed_loop
from rotorlab.machining.ballscrew.model import ballscrew_model

__all__ = ["DisturbanceFrf", "LpvTables", "TimeResponse", "disturbance_frf", "lpv_tables",
           "milling_force", "reference_abrupt", "reference_smooth7", "simulate_lpv"]


def reference_abrupt(t, start: float, distance: float, duration: float) -> np.ndarray:
    """Move with an abrupt start: ``start + D sin(pi t / 2T)``, held after ``T`` (m).

    The velocity jumps to ``pi D / 2T`` at ``t = 0`` and decays smoothly to zero.

    Examples
    --------
    >>> reference_abrupt([0.0, 2.0, 3.0], 0.02, 0.15, 2.0).round(3).tolist()
    [0.02, 0.17, 0.17]
    """
    t = np.asarray(t, float)
    tau = np.clip(t / duration, 0.0, 1.0)
    return start + distance * np.sin(0.5 * np.pi * tau)


def reference_smooth7(t, start: float, end: float, duration: float) -> np.ndarray:
    """7th-order smooth move (zero velocity, acceleration and jerk at both ends) (m).

    ``s(tau) = 35 tau^4 - 84 tau^5 + 70 tau^6 - 20 tau^7``.

    Examples
    --------
    >>> reference_smooth7([0.0, 0.5, 1.0], 0.0, 1.0, 1.0).tolist()
    [0.0, 0.5, 1.0]
    """
    tau = np.clip(np.asarray(t, float) / duration, 0.0, 1.0)
    s = tau**4 * (35 - 84 * tau + 70 * tau**2 - 20 * tau**3)
    return start + (end - start) * s


def milling_force(t, spindle_hz: float, teeth: int, peak: float, immersion: float) -> np.ndarray:
    """Feed-direction cutting force on the carriage (N): a half-sine pulse per tooth pass.

    While a tooth cuts (fraction ``immersion`` of the tooth period ``1/(teeth f)``) the force
    is ``-peak sin(pi phase / immersion)`` (resisting the feed), else 0; its spectrum holds
    the tooth-passing frequency and its harmonics (thesis sec. 6.5.1).
    """
    ph = np.mod(np.asarray(t, float) * spindle_hz * teeth, 1.0)
    return np.where(ph < immersion, -peak * np.sin(np.pi * ph / immersion), 0.0)


@dataclass(frozen=True)
class LpvTables:
    """Closed-loop matrices tabulated over the carriage position.

    Attributes
    ----------
    positions : ndarray of shape (n_tab,)
        Table positions (m).
    A : ndarray of shape (n_tab, n, n)
    B : ndarray of shape (n_tab, n, 3)
        Inputs ``[r, d1, d2]``.
    C : ndarray of shape (n_tab, 5, n)
    D : ndarray of shape (n_tab, 5, 3)
        Outputs ``[x1, x2, v1, v2, F1]``.
    n_ratio : float
        Transmission ratio (rad/m), to turn F1 into torque.
    """

    positions: np.ndarray
    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    n_ratio: float


def lpv_tables(spec, axis_at, positions, mass: float) -> LpvTables:
    """Tabulate the closed loop of ``axis_at(position) -> AxisDesign`` on ``positions`` (m)."""
    pos = np.asarray(positions, float)
    mats = []
    for c in pos:
        m = ballscrew_model(spec, c, mass)
        cl = closed_loop(m, axis_at(c))
        mats.append([np.asarray(getattr(cl, k), float) for k in "ABCD"])
    n_ratio = ballscrew_model(spec, pos[0], mass).n
    A, B, C, D = (np.array([mm[i] for mm in mats]) for i in range(4))
    return LpvTables(pos, A, B, C, D, n_ratio)


def _kernel():
    from numba import njit

    @njit(cache=True)
    def interp(tab, pos, c):
        n = pos.size
        if c <= pos[0]:
            return tab[0].copy()
        if c >= pos[n - 1]:
            return tab[n - 1].copy()
        i = np.searchsorted(pos, c) - 1
        t = (c - pos[i]) / (pos[i + 1] - pos[i])
        return (1.0 - t) * tab[i] + t * tab[i + 1]

    @njit(cache=True)
    def rhs(At, Bt, pos, x, w):
        c = x[1]
        return interp(At, pos, c) @ x + interp(Bt, pos, c) @ w

    @njit(cache=True)
    def run(At, Bt, Ct, Dt, pos, x0, W, dt, n_steps, every, limit):
        nrec = n_steps // every + 1
        Y = np.empty((nrec, Ct.shape[1]))
        x = x0.copy()
        k = 0
        for s in range(n_steps + 1):
            if s % every == 0:
                c = x[1]
                Y[k] = interp(Ct, pos, c) @ x + interp(Dt, pos, c) @ W[2 * s]
                k += 1
            if s == n_steps:
                break
            w0, wh, w1 = W[2 * s], W[2 * s + 1], W[2 * s + 2]
            k1 = rhs(At, Bt, pos, x, w0)
            k2 = rhs(At, Bt, pos, x + 0.5 * dt * k1, wh)
            k3 = rhs(At, Bt, pos, x + 0.5 * dt * k2, wh)
            k4 = rhs(At, Bt, pos, x + dt * k3, w1)
            x = x + dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
            if not np.all(np.isfinite(x)) or np.max(np.abs(x)) > limit:
                return Y[:k], False
        return Y[:k], True

    return run


_RUN = None


def simulate_lpv(tables: LpvTables, t_end: float, inputs, x0=None, dt: float = 1e-4,
                 record_dt: float = 5e-4, limit: float = 1e3):
    """Integrate the LPV closed loop from ``t = 0`` to ``t_end`` (s).

    Parameters
    ----------
    tables : LpvTables
        Closed-loop matrices over the carriage position.
    t_end : float
        End time (s).
    inputs : callable
        ``inputs(t) -> ndarray of shape (n_t, 3)``: ``[r (m), d1 (N), d2 (N)]``.
    x0 : ndarray of shape (n,), optional
        Initial state; by default at rest at the initial reference (``x1 = x2 = r(0)``).
    dt : float
        Largest step (s); shortened to ``1/rho(A)`` when the loop is faster.
    record_dt : float
        Output sampling interval (s), rounded to a multiple of the step.
    limit : float
        A state above this magnitude (m, m/s, controller units) is divergence.

    Returns
    -------
    t : ndarray of shape (n_rec,)
        Times (s).
    Y : ndarray of shape (n_rec, 5)
        ``[x1, x2, v1, v2, F1]`` (m, m, m/s, m/s, N).
    ok : bool
        False when the run diverged (the arrays stop there).
    """
    global _RUN
    if not (t_end > 0 and dt > 0 and record_dt > 0):
        raise ParameterError(message("'t_end', 'dt', 'record_dt'", "positive", (t_end, dt,
                                     record_dt), "give positive times (s)."))
    rho = max(float(np.max(np.abs(np.linalg.eigvals(a)))) for a in tables.A[:: max(1, len(
        tables.A) // 8)])
    h = min(dt, 1.0 / rho)
    every = max(1, int(round(record_dt / h)))
    h = min(h, record_dt / every)
    n_steps = int(np.ceil(t_end / h))
    from rotorlab.core import budget

    n = tables.A.shape[1]
    budget.check(budget.time_steps(
        f"The ball-screw simulation ({t_end:g} s in steps of {h:.3g} s)", n_steps, n,
        "use a larger dt (1e-4 s resolves the ball-screw modes) or shorter durations.",
        stored_values=(2 * n_steps + 1) * 4 + (n_steps / every + 1) * 5,
        seconds_per_step=4 * (2.0 * n * n / budget.FLOPS + 2e-7)))
    th = np.arange(2 * n_steps + 1) * (0.5 * h)
    W = np.ascontiguousarray(np.asarray(inputs(th), float))
    if W.shape != (th.size, 3):
        raise ParameterError(message("inputs(t)", f"an array of shape ({th.size}, 3)", W.shape,
                                     "return columns [r, d1, d2]."))
    n = tables.A.shape[1]
    if x0 is None:
        x0 = np.zeros(n)
        x0[0] = x0[1] = W[0, 0]
    if _RUN is None:
        _RUN = _kernel()
    from rotorlab.core.interrupt import deferred_sigint

    with deferred_sigint():  # a Ctrl-C is raised after the compiled loop, not inside it
        Y, ok = _RUN(tables.A, tables.B, tables.C, tables.D, tables.positions,
                     np.asarray(x0, float), W, h, n_steps, every, limit)
    t = np.arange(Y.shape[0]) * every * h
    return t, Y, bool(ok)


class TimeResponse(Result):
    """Closed-loop time responses of several controllers to one scenario.

    Data variables over ``(controller, time_s)``: ``reference`` (m), ``position`` (m),
    ``error`` (m), ``motor_speed`` (rad/s), ``torque`` (N m), ``disturbance`` (N); attrs
    ``scenario``, ``transient_s`` and ``diverged`` (list of controller names).
    """

    @classmethod
    def from_runs(cls, scenario: str, runs: dict, n_ratio: float, transient_s: float,
                  spec=None) -> TimeResponse:
        """Build from ``{name: (t, Y, ok, r, d2)}`` (padded with NaN after a divergence)."""
        import xarray as xr

        names = list(runs)
        tmax = max(len(v[0]) for v in runs.values())
        t = next(v[0] for v in runs.values() if len(v[0]) == tmax)
        arr = {k: np.full((len(names), tmax), np.nan) for k in
               ("reference", "position", "motor_speed", "torque", "disturbance")}
        for i, nm in enumerate(names):
            ti, Y, ok, r, d2 = runs[nm]
            k = len(ti)
            arr["reference"][i, :k] = r[:k]
            arr["position"][i, :k] = Y[:, 1]
            arr["motor_speed"][i, :k] = n_ratio * Y[:, 2]
            arr["torque"][i, :k] = Y[:, 4] / n_ratio
            arr["disturbance"][i, :k] = d2[:k]
        ds = xr.Dataset({k: (("controller", "time_s"), v) for k, v in arr.items()},
                        coords={"controller": names, "time_s": t})
        ds["error"] = ds["reference"] - ds["position"]
        ds.attrs.update(scenario=scenario, transient_s=float(transient_s),
                        diverged=[nm for nm in names if not runs[nm][2]])
        return cls(ds, spec)

    def summary(self) -> dict:
        ds = self.data
        after = ds["time_s"] >= ds.attrs["transient_s"]
        out = {"scenario": ds.attrs["scenario"], "diverged": list(ds.attrs["diverged"])}
        for nm in ds["controller"].values.tolist():
            d = ds.sel(controller=nm).where(after, drop=True)
            tq = d["torque"].values
            tq = tq[np.isfinite(tq)]
            e_all = np.abs(ds.sel(controller=nm)["error"].values)
            out[nm] = {"max_error_um": float(np.nanmax(np.abs(d["error"].values)) * 1e6),
                       "max_error_all_um": float(np.nanmax(e_all) * 1e6),
                       "torque_peak_to_peak_Nm": float(np.ptp(tq)) if tq.size else None,
                       "speed_peak_to_peak_rad_s": float(np.nanmax(d["motor_speed"].values)
                                                         - np.nanmin(d["motor_speed"].values)),
                       "diverged": nm in ds.attrs["diverged"]}
        return out

    def plot(self, ax=None):
        import matplotlib.pyplot as plt

        if ax is None:
            _, ax = plt.subplots(2, 1, figsize=(8, 5), sharex=True)
        ds = self.data
        div = set(ds.attrs["diverged"])
        ok = [nm for nm in ds["controller"].values.tolist() if nm not in div] or \
            ds["controller"].values.tolist()
        for nm in ds["controller"].values.tolist():
            d = ds.sel(controller=nm)
            lab = nm + (" (diverged; clipped)" if nm in div else "")
            ax[0].plot(d["time_s"], 1e6 * d["error"], label=lab, lw=0.8)
            ax[1].plot(d["time_s"], d["torque"], label=lab, lw=0.8)
        # a diverging run must not flatten the others: limits from the bounded runs
        for a, var, sc in ((ax[0], "error", 1e6), (ax[1], "torque", 1.0)):
            v = np.abs(sc * ds[var].sel(controller=ok).values)
            top = float(np.nanmax(v)) if np.isfinite(v).any() else 1.0
            a.set_ylim(-1.3 * top, 1.3 * top)
        ax[0].set_ylabel("tracking error (um)")
        ax[1].set_ylabel("motor torque (N m)")
        ax[1].set_xlabel("time (s)")
        ax[0].legend(fontsize=7)
        ax[0].set_title(ds.attrs["scenario"], fontsize=9)
        return ax


class DisturbanceFrf(Result):
    """Frequency responses per controller over ``(controller, freq_hz)``.

    ``input_sensitivity`` (-, ``1/(1+L)``), ``loop`` (``L``), ``d2_to_x2`` (m/N closed loop)
    and, over ``freq_hz`` only, ``open_loop_d2_to_x2`` (m/N, the plant's G23).
    """

    def summary(self) -> dict:
        ds = self.data
        f = ds["freq_hz"].values
        out = {}
        for nm in ds["controller"].values.tolist():
            d = ds.sel(controller=nm)
            c = np.abs(d["d2_to_x2"].values)
            ratio = c / np.abs(ds["open_loop_d2_to_x2"].values)
            above = np.where(ratio >= 1.0)[0]
            out[nm] = {"peak_compliance_um_per_N": float(c.max() * 1e6),
                       "peak_compliance_hz": float(f[np.argmax(c)]),
                       "force_rejection_bandwidth_hz": float(f[above[0]]) if above.size
                       else float("inf")}
        return out

    def plot(self, ax=None):
        import matplotlib.pyplot as plt

        if ax is None:
            _, ax = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
        ds = self.data
        f = ds["freq_hz"].values
        for nm in ds["controller"].values.tolist():
            d = ds.sel(controller=nm)
            ax[0].semilogx(f, 20 * np.log10(np.abs(d["input_sensitivity"])), label=nm, lw=0.9)
            ax[1].loglog(f, 1e6 * np.abs(d["d2_to_x2"]), label=nm, lw=0.9)
        ax[1].loglog(f, 1e6 * np.abs(ds["open_loop_d2_to_x2"]), "k:", label="open loop", lw=0.9)
        ax[0].axhline(0.0, color="k", lw=0.5)
        ax[0].set_ylabel("|1/(1+L)| (dB)")
        ax[1].set_ylabel("|x2/d2| (um/N)")
        ax[1].set_xlabel("frequency (Hz)")
        ax[0].legend(fontsize=7)
        return ax


def disturbance_frf(model, axes: list[AxisDesign], freq_hz, spec=None) -> DisturbanceFrf:
    """Input sensitivity, loop gain and carriage-force compliance of each controller."""
    import xarray as xr

    from rotorlab.machining.ballscrew.control import loop_gain

    f = np.asarray(freq_hz, float)
    w = 2 * np.pi * f
    S, L, C = [], [], []
    for ax in axes:
        Lw = loop_gain(model, ax, f)
        cl = closed_loop(model, ax)
        L.append(Lw)
        S.append(1.0 / (1.0 + Lw))
        C.append(lti.freq_response(cl, w)[:, 1, 2])
    G23 = model.frf(f)[:, 1, 1]
    ds = xr.Dataset({"input_sensitivity": (("controller", "freq_hz"), np.array(S)),
                     "loop": (("controller", "freq_hz"), np.array(L)),
                     "d2_to_x2": (("controller", "freq_hz"), np.array(C)),
                     "open_loop_d2_to_x2": (("freq_hz",), G23)},
                    coords={"controller": [a.name for a in axes], "freq_hz": f})
    ds.attrs.update(position_m=float(model.position), mass_kg=float(model.mass))
    return DisturbanceFrf(ds, spec)
