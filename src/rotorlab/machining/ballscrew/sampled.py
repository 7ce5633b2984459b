"""The ball-screw drive under real limits: sampled controller, torque saturation, encoders.

:func:`simulate_sampled` runs one move in discrete time:

* the controller is the axis controller discretised with Tustin at ``fs_hz`` (the dSPACE
  board of thesis sec. 6.4; its rate is not given);
* measurements are quantised to the encoders of sec. 6.4 -- the linear encoder on the
  carriage (``linear_encoder_resolution``, 100 nm) and the rotary encoder on the motor
  (``rotary_encoder_resolution``, 0.001 deg); the motor speed is the backward difference of
  the quantised angle (virtual units ``x1 = theta / n``);
* the motor torque ``T = F1 / n`` is clipped to ``+-torque_limit`` (no anti-windup: the
  thesis describes none) and held over the sample (ZOH);
* the plant is advanced exactly over each sample (ZOH discretisation of eq 6.14 with the
  plant frozen at the sampled carriage position; ``(Ad, Bd)`` tabulated over the position
  and interpolated linearly).

:func:`recursive_mass_estimate` is the online carriage-mass estimate (thesis sec. 6.1) on
those noisy, quantised signals: recursive least squares on the integrated rigid-body sum of
eq 6.6 (the stiffness and the carriage mass's inertial coupling cancel, leaving
``y(t) = m_c v2(t)`` with ``y = int (F1 + F2 - c1 v1 - c2 v2) dt - (m11 + m12) v1 -
(m12 + m22 - m_c) v2``), with its convergence time (first time after which the estimate
stays within ``band`` of the truth -- known in simulation).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rotorlab.core.errors import ParameterError, message
from rotorlab.machining.ballscrew.control import AxisDesign
from rotorlab.machining.ballscrew.model import ballscrew_model

__all__ = ["SampledRun", "plant_tables", "recursive_mass_estimate", "simulate_sampled"]


@dataclass(frozen=True)
class SampledRun:
    """One sampled-loop run (arrays over the samples, SI units).

    Attributes
    ----------
    t : ndarray
        Sample times (s).
    x : ndarray of shape (n, 4)
        Plant states ``[x1, x2, v1, v2]`` (m, m/s) at the samples.
    r : ndarray
        Reference (m).
    torque : ndarray
        Applied (saturated) motor torque (N m).
    torque_cmd : ndarray
        Controller's torque command before the limit (N m).
    x2_meas, v1_meas : ndarray
        Quantised carriage position (m) and motor speed from the quantised angle (m/s,
        virtual units).
    d2 : ndarray
        Carriage force (N).
    saturated_fraction : float
        Fraction of samples at the torque limit (-).
    bounded : bool
        The run stayed within ``lost_m`` of the reference.
    """

    t: np.ndarray
    x: np.ndarray
    r: np.ndarray
    torque: np.ndarray
    torque_cmd: np.ndarray
    x2_meas: np.ndarray
    v1_meas: np.ndarray
    d2: np.ndarray
    saturated_fraction: float
    bounded: bool

    def metrics(self, transient_s: float = 0.0, tail_s: float = 0.3) -> dict:
        """Max error after ``transient_s``, tail error peak-to-peak, torque peak-to-peak."""
        sel = self.t >= transient_s
        tail = self.t >= self.t[-1] - tail_s
        e = self.r - self.x[:, 1]
        return {"max_error_um": float(1e6 * np.max(np.abs(e[sel]))),
                "tail_error_p2p_um": float(1e6 * np.ptp(e[tail])),
                "torque_peak_to_peak_Nm": float(np.ptp(self.torque[sel])),
                "tail_saturated_fraction": float(np.mean(np.abs(self.torque[tail]) >=
                                                         0.999 * np.max(np.abs(self.torque)))
                                                 if np.max(np.abs(self.torque)) > 0 else 0.0),
                "saturated_fraction": self.saturated_fraction, "bounded": self.bounded}


def plant_tables(spec, mass: float, positions, Ts: float):
    """ZOH matrices ``Ad (n_pos, 4, 4)``, ``Bd (n_pos, 4, 2)`` of eq 6.14 over the positions."""
    from scipy.linalg import expm

    Ads, Bds = [], []
    for c in positions:
        A, B = ballscrew_model(spec, c, mass).matrices()
        E = np.zeros((6, 6))
        E[:4, :4], E[:4, 4:] = A * Ts, B * Ts
        X = expm(E)
        Ads.append(X[:4, :4])
        Bds.append(X[:4, 4:])
    return np.array(Ads), np.array(Bds)


def _check_limits(torque_limit, q_lin, q_rot, fs_hz):
    for name, v in (("torque_limit", torque_limit), ("linear_encoder_resolution", q_lin),
                    ("rotary_encoder_resolution", q_rot), ("fs_hz", fs_hz)):
        if not (np.isfinite(v) and v > 0):
            raise ParameterError(message(f"'{name}'", "> 0", v, "give a positive value (e.g. "
                                         "100 nm linear, 0.001 deg rotary, 10 kHz)."))


_KERNEL = None


def _kernel():
    """Numba kernel of the sample loop (compiled once, cached)."""
    global _KERNEL
    if _KERNEL is not None:
        return _KERNEL
    from numba import njit

    @njit(cache=True)
    def run(Ak, Bk, Ck, Dk, Ad, Bd, p0, p1, dp, r, d2, n, Ts, q_lin, q_x1, tlim, lost,
            X, tq, tc, x2m, v1m):
        N = r.size
        nk = Ak.shape[0]
        xk = np.zeros(nk)
        y = np.zeros(3)
        u = np.zeros(2)
        x1q_prev = np.round(X[0, 0] / q_x1) * q_x1
        nsat = 0
        npos = Ad.shape[0]
        for k in range(N):
            x = X[k]
            x2q = np.round(x[1] / q_lin) * q_lin
            x1q = np.round(x[0] / q_x1) * q_x1
            v1q = (x1q - x1q_prev) / Ts if k > 0 else 0.0
            x1q_prev = x1q
            y[0], y[1], y[2] = r[k], x2q, v1q
            F1 = 0.0
            for j in range(3):
                F1 += Dk[0, j] * y[j]
            for i in range(nk):
                F1 += Ck[0, i] * xk[i]
            T = F1 / n
            tc[k] = T
            if abs(T) >= tlim:
                T = tlim if T > 0 else -tlim
                nsat += 1
            tq[k], x2m[k], v1m[k] = T, x2q, v1q
            if nk > 0:
                xk = Ak @ xk + Bk @ y
            if k == N - 1:
                break
            u[0], u[1] = n * T, d2[k]
            sp = (min(max(x[1], p0), p1) - p0) / dp
            i0 = min(int(sp), npos - 2)
            w = sp - i0
            A_ = (1 - w) * Ad[i0] + w * Ad[i0 + 1]
            B_ = (1 - w) * Bd[i0] + w * Bd[i0 + 1]
            xn = A_ @ x + B_ @ u
            X[k + 1] = xn
            ok = True
            for i in range(4):
                if not np.isfinite(xn[i]):
                    ok = False
            if not ok or abs(r[k + 1] - xn[1]) > lost:
                return k + 2, nsat, False
        return N, nsat, True

    _KERNEL = run
    return run


def simulate_sampled(spec, axis: AxisDesign, t_end: float, ref, dist, *, mass: float,
                     fs_hz: float, torque_limit: float, linear_encoder_resolution: float,
                     rotary_encoder_resolution: float, positions=None, lost_m: float = 0.05,
                     tables=None) -> SampledRun:
    """Sampled closed loop of one axis controller (see the module docstring).

    Parameters
    ----------
    spec : BallScrewSpec
    axis : AxisDesign
        Continuous axis controller (inputs r, x2, v1 -> F1).
    t_end : float
        Duration (s).
    ref, dist : callable
        ``ref(t)`` (m) and ``dist(t)`` carriage force (N), vectorised over t.
    mass : float
        True carriage mass (kg).
    fs_hz : float
        Controller sample rate (Hz).
    torque_limit : float
        Motor torque limit (N m).
    linear_encoder_resolution : float
        Carriage encoder step (m).
    rotary_encoder_resolution : float
        Motor encoder step (rad).
    positions : array_like, optional
        Position table for the plant (m).
    lost_m : float
        Error (m) above which the run stops as lost.
    tables : tuple, optional
        Precomputed ``(positions, Ad, Bd)`` for this mass and rate.

    Returns
    -------
    SampledRun
    """
    import control

    _check_limits(torque_limit, linear_encoder_resolution, rotary_encoder_resolution, fs_hz)
    Ts = 1.0 / fs_hz
    if tables is None:
        pos = np.linspace(0.01, spec.length, 60) if positions is None else np.asarray(positions)
        Ad, Bd = plant_tables(spec, mass, pos, Ts)
    else:
        pos, Ad, Bd = tables
    n = ballscrew_model(spec, float(pos[0]), mass).n
    K = axis.controller
    if K.nstates:
        Kd = control.sample_system(K, Ts, method="tustin")
        Ak, Bk, Ck, Dk = (np.atleast_2d(np.asarray(getattr(Kd, k), float)) for k in "ABCD")
    else:
        Ak, Bk = np.zeros((0, 0)), np.zeros((0, 3))
        Ck, Dk = np.zeros((1, 0)), np.atleast_2d(np.asarray(K.D, float))
    N = int(round(t_end / Ts)) + 1
    t = np.arange(N) * Ts
    r = np.asarray(ref(t), float)
    d2 = np.asarray(dist(t), float)
    X = np.zeros((N, 4))
    X[0, :2] = r[0]                      # at rest on the reference; controller state 0
    tq, tc, x2m, v1m = (np.zeros(N) for _ in range(4))
    q_x1 = rotary_encoder_resolution / n
    last, nsat, bounded = _kernel()(np.ascontiguousarray(Ak), np.ascontiguousarray(Bk),
                                    np.ascontiguousarray(Ck), np.ascontiguousarray(Dk),
                                    np.ascontiguousarray(Ad), np.ascontiguousarray(Bd),
                                    float(pos[0]), float(pos[-1]), float(pos[1] - pos[0]),
                                    r, d2, float(n), float(Ts), float(linear_encoder_resolution),
                                    float(q_x1), float(torque_limit), float(lost_m),
                                    X, tq, tc, x2m, v1m)
    sl = slice(0, last)
    return SampledRun(t[sl], X[sl], r[sl], tq[sl], tc[sl], x2m[sl], v1m[sl], d2[sl],
                      nsat / max(last, 1), bounded)


def recursive_mass_estimate(spec, run: SampledRun, *, mass_true: float, position: float,
                            torque_noise: float = 0.0, seed: int = 0, band: float = 0.02,
                            v_window: int = 10, forgetting: float = 1.0) -> dict:
    """Online (recursive least squares) carriage mass from a sampled run's noisy signals.

    Parameters
    ----------
    spec : BallScrewSpec
        Drive (the coefficients other than ``m_c`` of eq 6.6 are known).
    run : SampledRun
        Provides the applied torque, the quantised encoders and the carriage force.
    mass_true : float
        True mass (kg), only to measure the convergence time.
    position : float
        Carriage position used for the model coefficients (m).
    torque_noise : float
        Standard deviation of the torque measurement noise (N m).
    seed : int
        Noise seed.
    band : float
        Relative band for the convergence time (-).
    v_window : int
        Samples of the moving average applied to the differenced encoders.
    forgetting : float
        RLS forgetting factor (1 = growing window).

    Returns
    -------
    dict
        ``estimate_kg`` (final), ``convergence_time_s`` (None if it never stays in the band),
        ``t`` and ``m_hat`` (the recursion, decimated), ``band``.
    """
    rng = np.random.default_rng(seed)
    mod = ballscrew_model(spec, position, mass_true)
    M, C, n = mod.M, mod.C, mod.n
    Ts = float(run.t[1] - run.t[0])
    F1 = n * (run.torque + torque_noise * rng.standard_normal(run.torque.size))
    ker = np.ones(v_window) / v_window
    v1 = np.convolve(run.v1_meas, ker, mode="same")
    v2 = np.convolve(np.gradient(run.x2_meas, Ts), ker, mode="same")
    force = F1 + run.d2 - C[0, 0] * v1 - C[1, 1] * v2
    impulse = np.concatenate([[0.0], np.cumsum(0.5 * (force[1:] + force[:-1])) * Ts])
    # remove the start values (at rest): y(t) - y(0) = m_c (v2(t) - v2(0))
    y = impulse - (M[0, 0] + M[0, 1]) * (v1 - v1[0]) - (M[0, 1] + M[1, 1] - mod.mass) * (v2 - v2[0])
    phi = v2 - v2[0]
    th, P = 0.0, 1e6
    est = np.zeros(y.size)
    for k in range(y.size):
        g = P * phi[k] / (forgetting + phi[k] * P * phi[k])
        th += g * (y[k] - phi[k] * th)
        P = (P - g * phi[k] * P) / forgetting
        est[k] = th
    bad = np.abs(est / mass_true - 1) > band
    conv = None
    if not bad[-1]:
        i = int(np.max(np.where(bad)[0])) + 1 if bad.any() else 0
        conv = float(run.t[i])
    step = max(1, y.size // 400)
    return {"estimate_kg": float(est[-1]), "convergence_time_s": conv, "band": band,
            "t": run.t[::step].tolist(), "m_hat": est[::step].tolist()}
