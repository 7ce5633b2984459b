"""Compiled run-up kernel: the rotor right-hand side and an adaptive Dormand-Prince 8(5,3).

Right-hand side (first-order form of thesis eq 3.5 with the nonlinear elements)::

    q'' = M^-1 [ g + f_unb(phi, Omega, alpha) + f_bearing(q, phi) + Delta K_crack(phi) q
                 + f_rub(q, q', Omega) + s(t) (Cc x_c + Dc y_m) + f_ext(t)
                 - K q - C q' + Omega G q' ]
    x_c' = Ac x_c + Bc y_m,        y_m = measured entries of the state [q, q']

with ``s(t)`` a piecewise-constant controller gain multiplier (e.g. +1 / -1 for the switching
control of thesis section 3.6) and ``f_rub`` the rotor-stator rub force of
:func:`rotorlab.rotor.rub.rub_force` (penalty contact + regularised Coulomb friction,
thesis eq 4.3-4.14).

Integrator: the explicit embedded Runge-Kutta method DOP853 of Hairer, Norsett & Wanner
(*Solving ODEs I*, 2nd ed., Springer 1993, section II.10): order 8 with the 5th- and
3rd-order error estimators combined in the standard error norm, step control
``h_new = h * min(10, max(0.2, 0.9 err^(-1/8)))`` and 7th-order dense output (three extra
stages, evaluated only on steps holding output samples). The coefficient tables are taken
from :mod:`scipy.integrate._ivp.dop853_coefficients` at import time. Steps never cross a
*stop* (profile breakpoints, gain-switch times), where the first stage is re-evaluated, so
discontinuities of the right-hand side are honoured. Output samples are therefore accurate to
the 7th-order interpolant, whose error is of the order of the local step error (below the
requested tolerance at all sample times).

The integrator state (time, step, state, first stage, counters) lives in plain arrays, so
:func:`_advance` can pause after any accepted step and continue exactly where it stopped:
:func:`run` with ``chunk_steps`` runs the compiled loop in pieces of ~0.2 s and returns to
Python between them (Ctrl-C, progress) with results bit-for-bit equal to one call.

Status codes returned by :func:`integrate`: 0 success, 1 too many steps, 2 step size
underflow, 3 non-finite state, 4 state beyond ``y_limit`` (divergence); :func:`_advance`
also returns 5 (paused).
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np
from scipy.integrate._ivp import dop853_coefficients as _dc

from rotorlab.rotor.bearing import bearing_force
from rotorlab.rotor.crack import crack_loss_matrix
from rotorlab.rotor.rub import rub_force
from rotorlab.rotor.runup.profile import eval_profile_nb

__all__ = ["integrate", "rhs_nb", "STATUS_MESSAGES", "empty_params"]

A_TAB = np.ascontiguousarray(_dc.A, dtype=np.float64)
B_TAB = np.ascontiguousarray(_dc.B, dtype=np.float64)
C_TAB = np.ascontiguousarray(_dc.C, dtype=np.float64)
D_TAB = np.ascontiguousarray(_dc.D, dtype=np.float64)
E3_TAB = np.ascontiguousarray(_dc.E3, dtype=np.float64)
E5_TAB = np.ascontiguousarray(_dc.E5, dtype=np.float64)
N_STAGES = int(_dc.N_STAGES)  # 12
N_EXT = int(_dc.N_STAGES_EXTENDED)  # 16

STATUS_MESSAGES = {
    0: "success",
    1: "the maximum number of steps was reached",
    2: "the step size fell below the round-off limit",
    3: "the state became non-finite (NaN or inf)",
    4: "the state exceeded the divergence limit",
}


@nb.njit(cache=True)
def rhs_nb(t, y, P, gain, dy):
    """Evaluate ``dy = f(t, y)`` in place; ``P`` is the parameter tuple of :func:`pack`."""
    (n, K, C, G, Minv, diag_m, has_g, grav, tb, wb, pb, ub_i, ub_r, b_i, b_r,
     cr_i, cr_ix, cr_iy, cr_kb, cr_r, Ac, Bc, Cc, Dc, sens, act, ext_p, ext_f, ext_idx,
     rub_i, rub_r, r) = P
    omega, phi, alpha = eval_profile_nb(t, tb, wb, pb)
    # linear part r = g - K q - C q' + Omega G q'
    for i in range(n):
        acc = grav[i]
        for j in range(n):
            acc -= K[i, j] * y[j] + C[i, j] * y[n + j]
        r[i] = acc
    if has_g:
        for i in range(n):
            acc = 0.0
            for j in range(n):
                acc += G[i, j] * y[n + j]
            r[i] += omega * acc
    # unbalances
    w2 = omega * omega
    for k in range(ub_i.shape[0]):
        a = phi + ub_r[k, 1]
        ca = math.cos(a)
        sa = math.sin(a)
        me = ub_r[k, 0]
        r[ub_i[k, 0]] += me * (w2 * ca + alpha * sa)
        r[ub_i[k, 1]] += me * (w2 * sa - alpha * ca)
    # ball bearings
    for k in range(b_i.shape[0]):
        iu, iv, ou, ov = b_i[k, 0], b_i[k, 1], b_i[k, 2], b_i[k, 3]
        du = y[iu]
        dv = y[iv]
        if ou >= 0:
            du -= y[ou]
            dv -= y[ov]
        fu, fv = bearing_force(du, dv, b_r[k, 3] * phi, b_i[k, 4], b_r[k, 0], b_r[k, 1], b_r[k, 2])
        r[iu] += fu
        r[iv] += fv
        if ou >= 0:
            r[ou] -= fu
            r[ov] -= fv
    # breathing cracks: + Delta K(phi) q
    for k in range(cr_i.shape[0]):
        m, off, koff, law = cr_i[k, 0], cr_i[k, 1], cr_i[k, 2], cr_i[k, 3]
        l00, l01, l11 = crack_loss_matrix(phi, cr_r[k, 0], cr_r[k, 1], cr_r[k, 2], law)
        for a_ in range(m):
            sx = 0.0
            sy = 0.0
            for b_ in range(m):
                kab = cr_kb[koff + a_ * m + b_]
                sx += kab * y[cr_ix[off + b_]]
                sy += kab * y[cr_iy[off + b_]]
            r[cr_ix[off + a_]] += l00 * sx + l01 * sy
            r[cr_iy[off + a_]] += l01 * sx + l11 * sy
    # rotor-stator rub: penalty normal force + regularised Coulomb friction (eq 4.13-4.14)
    for k in range(rub_i.shape[0]):
        iu, iv = rub_i[k, 0], rub_i[k, 1]
        fu, fv, _ = rub_force(y[iu], y[iv], y[n + iu], y[n + iv], omega, rub_r[k, 0],
                              rub_r[k, 1], rub_r[k, 2], rub_r[k, 3], rub_r[k, 4], rub_r[k, 5],
                              rub_r[k, 6])
        r[iu] += fu
        r[iv] += fv
    # feedback controller (states after the plant states)
    nc = Ac.shape[0]
    ns = sens.shape[0]
    na = act.shape[0]
    if ns > 0:
        xc0 = 2 * n
        for i in range(nc):
            acc = 0.0
            for j in range(nc):
                acc += Ac[i, j] * y[xc0 + j]
            for j in range(ns):
                acc += Bc[i, j] * y[sens[j]]
            dy[xc0 + i] = acc
        for i in range(na):
            acc = 0.0
            for j in range(nc):
                acc += Cc[i, j] * y[xc0 + j]
            for j in range(ns):
                acc += Dc[i, j] * y[sens[j]]
            r[act[i]] += gain * acc
    # external sampled forces, linear interpolation, zero outside the record
    nt = ext_f.shape[0]
    if nt > 1:
        x = (t - ext_p[0]) / ext_p[1]
        if x >= 0.0 and x <= nt - 1:
            j0 = int(x)
            if j0 >= nt - 1:
                j0 = nt - 2
            w = x - j0
            for k in range(ext_idx.shape[0]):
                r[ext_idx[k]] += (1.0 - w) * ext_f[j0, k] + w * ext_f[j0 + 1, k]
    # accelerations
    for i in range(n):
        dy[i] = y[n + i]
    if diag_m:
        for i in range(n):
            dy[n + i] = Minv[i, i] * r[i]
    else:
        for i in range(n):
            acc = 0.0
            for j in range(n):
                acc += Minv[i, j] * r[j]
            dy[n + i] = acc


@nb.njit(cache=True)
def _rms(v, scale):
    s = 0.0
    for i in range(v.shape[0]):
        x = v[i] / scale[i]
        s += x * x
    return math.sqrt(s / v.shape[0])


@nb.njit(cache=True)
def _initial_step(t, y, f0, P, gain, rtol, atol, hmax, direction_len):
    n = y.shape[0]
    scale = np.empty(n)
    for i in range(n):
        scale[i] = atol[i] + abs(y[i]) * rtol
    d0 = _rms(y, scale)
    d1 = _rms(f0, scale)
    if d0 < 1e-5 or d1 < 1e-5:
        h0 = 1e-6
    else:
        h0 = 0.01 * d0 / d1
    h0 = min(h0, direction_len)
    y1 = y + h0 * f0
    f1 = np.empty(n)
    rhs_nb(t + h0, y1, P, gain, f1)
    d2 = _rms(f1 - f0, scale) / h0
    if d1 <= 1e-15 and d2 <= 1e-15:
        h1 = max(1e-6, h0 * 1e-3)
    else:
        h1 = (0.01 / max(d1, d2)) ** (1.0 / 8.0)
    return min(100 * h0, h1, hmax, direction_len)


@nb.njit(cache=True)
def _begin(t0, y, f0, t_out, out_idx, stops, stop_gain, P, rtol, atol, h_first, hmax, fixed_h,
           Y, fs, iw):
    """Start a run: outputs at ``t0``, first stop, first stage and first step (state in place).

    ``y`` holds the initial state on entry. ``fs = [t, h]`` and ``iw = [kstop, jout, n_acc,
    n_rej, nfev, done]`` are written; ``done = 1`` when there is nothing to integrate.
    """
    nsel = out_idx.shape[0]
    nout = t_out.shape[0]
    jout = 0
    while jout < nout and t_out[jout] <= t0:
        for k in range(nsel):
            Y[jout, k] = y[out_idx[k]]
        jout += 1
    kstop = 0
    while kstop < stops.shape[0] and stops[kstop] <= t0:
        kstop += 1
    iw[0] = kstop
    iw[1] = jout
    iw[2] = 0
    iw[3] = 0
    iw[4] = 0
    iw[5] = 0
    fs[0] = t0
    fs[1] = 0.0
    if kstop >= stops.shape[0]:
        iw[5] = 1
        return
    gain = stop_gain[kstop]
    rhs_nb(t0, y, P, gain, f0)
    nfev = 1
    if fixed_h > 0:
        h = fixed_h
    elif h_first > 0:
        h = h_first
    else:
        h = _initial_step(t0, y, f0, P, gain, rtol, atol, hmax, stops[kstop] - t0)
        nfev += 1
    fs[1] = h
    iw[4] = nfev


@nb.njit(cache=True)
def _advance(y, f0, t_out, out_idx, stops, stop_gain, P, rtol, atol, hmax, max_steps, fixed_h,
             y_limit, A, B, Cn, D, E3, E5, Y, fs, iw, pause_at):
    """Continue a run started by :func:`_begin` until the end, a failure or a pause.

    The whole integrator state lives in ``y``, ``f0``, ``fs`` and ``iw`` (updated in place) and
    the outputs in ``Y``, so a paused run continues exactly where it stopped: pausing changes
    no step. The run pauses after the first accepted step with ``n_acc + n_rej >= pause_at``.

    Returns
    -------
    int
        0 finished, 1-4 failure (see :data:`STATUS_MESSAGES`), 5 paused.
    """
    if iw[5] == 1:
        return 0
    n = y.shape[0]
    nsel = out_idx.shape[0]
    nout = t_out.shape[0]
    K = np.empty((N_EXT, n))
    y_new = np.empty(n)
    ytmp = np.empty(n)
    scale = np.empty(n)
    err5 = np.empty(n)
    err3 = np.empty(n)
    F = np.empty(7)
    t = fs[0]
    h = fs[1]
    kstop = iw[0]
    jout = iw[1]
    n_acc = iw[2]
    n_rej = iw[3]
    nfev = iw[4]
    gain = stop_gain[kstop]
    rejected = False
    status = 0
    eps = 2.220446049250313e-16
    while True:
        t_stop = stops[kstop]
        if n_acc + n_rej >= max_steps:
            status = 1
            break
        h_min = 10.0 * eps * max(abs(t), 1.0)
        if fixed_h <= 0 and h < h_min:
            status = 2
            break
        h_use = h
        hit = False
        if t + h_use >= t_stop - h_min:
            h_use = t_stop - t
            hit = True
        # --- stages
        for i in range(n):
            K[0, i] = f0[i]
        for s in range(1, N_STAGES):
            for i in range(n):
                acc = 0.0
                for j in range(s):
                    acc += A[s, j] * K[j, i]
                ytmp[i] = y[i] + h_use * acc
            rhs_nb(t + Cn[s] * h_use, ytmp, P, gain, K[s])
        for i in range(n):
            acc = 0.0
            for j in range(N_STAGES):
                acc += B[j] * K[j, i]
            y_new[i] = y[i] + h_use * acc
        t_new = t_stop if hit else t + h_use
        rhs_nb(t_new, y_new, P, gain, K[N_STAGES])
        nfev += N_STAGES
        # --- error
        if fixed_h > 0:
            err = 0.0
        else:
            for i in range(n):
                scale[i] = atol[i] + max(abs(y[i]), abs(y_new[i])) * rtol
                a5 = 0.0
                a3 = 0.0
                for j in range(N_STAGES + 1):
                    a5 += E5[j] * K[j, i]
                    a3 += E3[j] * K[j, i]
                err5[i] = a5 / scale[i]
                err3[i] = a3 / scale[i]
            s5 = 0.0
            s3 = 0.0
            for i in range(n):
                s5 += err5[i] * err5[i]
                s3 += err3[i] * err3[i]
            if s5 == 0.0 and s3 == 0.0:
                err = 0.0
            else:
                err = h_use * s5 / math.sqrt((s5 + 0.01 * s3) * n)
        if not (err == err):  # NaN
            status = 3
            break
        if err > 1.0:
            n_rej += 1
            h = h_use * max(0.2, 0.9 * err ** (-1.0 / 8.0))
            rejected = True
            continue
        # --- accepted
        n_acc += 1
        finite = True
        big = 0.0
        for i in range(n):
            v = y_new[i]
            if not (v == v) or v == np.inf or v == -np.inf:
                finite = False
            if abs(v) > big:
                big = abs(v)
        if not finite:
            status = 3
            break
        # dense output for the samples in (t, t_new]
        if jout < nout and t_out[jout] <= t_new:
            for s in range(N_STAGES + 1, N_EXT):
                for i in range(n):
                    acc = 0.0
                    for j in range(s):
                        acc += A[s, j] * K[j, i]
                    ytmp[i] = y[i] + h_use * acc
                rhs_nb(t + Cn[s] * h_use, ytmp, P, gain, K[s])
            nfev += N_EXT - N_STAGES - 1
            while jout < nout and t_out[jout] <= t_new:
                x = (t_out[jout] - t) / h_use
                for k in range(nsel):
                    i = out_idx[k]
                    dyk = y_new[i] - y[i]
                    F[0] = dyk
                    F[1] = h_use * K[0, i] - dyk
                    F[2] = 2.0 * dyk - h_use * (K[N_STAGES, i] + K[0, i])
                    for r_ in range(4):
                        acc = 0.0
                        for j in range(N_EXT):
                            acc += D[r_, j] * K[j, i]
                        F[3 + r_] = h_use * acc
                    v = 0.0
                    for q in range(7):
                        v += F[6 - q]
                        if q % 2 == 0:
                            v *= x
                        else:
                            v *= 1.0 - x
                    Y[jout, k] = v + y[i]
                jout += 1
        for i in range(n):
            y[i] = y_new[i]
            f0[i] = K[N_STAGES, i]
        t = t_new
        if big > y_limit:
            status = 4
            break
        # --- next step size
        if fixed_h > 0:
            h = fixed_h
        else:
            if err == 0.0:
                fac = 10.0
            else:
                fac = min(10.0, 0.9 * err ** (-1.0 / 8.0))
            if rejected:
                fac = min(1.0, fac)
            h = min(max(h_use, h if hit else 0.0) * fac, hmax)
        rejected = False
        if hit:
            kstop += 1
            if kstop >= stops.shape[0]:
                iw[5] = 1
                break
            gain = stop_gain[kstop]
            rhs_nb(t, y, P, gain, f0)  # the right-hand side may jump at a stop
            nfev += 1
        if n_acc + n_rej >= pause_at:
            status = 5
            break
    fs[0] = t
    fs[1] = h
    iw[0] = kstop
    iw[1] = jout
    iw[2] = n_acc
    iw[3] = n_rej
    iw[4] = nfev
    return status


@nb.njit(cache=True)
def integrate(t0, y0, t_out, out_idx, stops, stop_gain, P, rtol, atol, h_first, hmax,
              max_steps, fixed_h, y_limit, A, B, Cn, D, E3, E5):
    """Integrate from ``t0`` to ``stops[-1]`` with output at the sorted times ``t_out``.

    One uninterrupted call of :func:`_begin` and :func:`_advance`; :func:`run` with
    ``chunk_steps`` runs the same steps in pieces.

    Parameters
    ----------
    t0 : float
        Start time (s).
    y0 : ndarray of shape (n_state,)
        Initial state.
    t_out : ndarray of shape (n_out,)
        Output times (s), sorted, within ``[t0, stops[-1]]``.
    out_idx : ndarray of int, shape (n_sel,)
        State components to output.
    stops : ndarray of shape (n_stop,)
        Times the steps must not cross (s), sorted, the last one the end time.
    stop_gain : ndarray of shape (n_stop,)
        Controller gain multiplier on the segment ending at ``stops[k]``.
    P : tuple
        Right-hand-side parameters.
    rtol : float
        Relative tolerance (-).
    atol : ndarray of shape (n_state,)
        Absolute tolerances (state units).
    h_first, hmax : float
        First step (0: automatic) and maximum step (s).
    max_steps : int
        Maximum number of steps (accepted + rejected).
    fixed_h : float
        If > 0, take fixed steps of this size without error control (s).
    y_limit : float
        Divergence limit on ``max |y|``.
    A, B, Cn, D, E3, E5 : ndarray
        DOP853 tables.

    Returns
    -------
    (Y, y_end, status, n_accepted, n_rejected, n_fev)
        ``Y`` of shape (n_out, n_sel).
    """
    Y = np.full((t_out.shape[0], out_idx.shape[0]), np.nan)
    y = y0.copy()
    f0 = np.empty(y.shape[0])
    fs = np.zeros(2)
    iw = np.zeros(6, np.int64)
    _begin(t0, y, f0, t_out, out_idx, stops, stop_gain, P, rtol, atol, h_first, hmax, fixed_h,
           Y, fs, iw)
    status = _advance(y, f0, t_out, out_idx, stops, stop_gain, P, rtol, atol, hmax, max_steps,
                      fixed_h, y_limit, A, B, Cn, D, E3, E5, Y, fs, iw, max_steps + 1)
    return Y, y, status, iw[2], iw[3], iw[4]


def empty_params(n: int):
    """Empty optional parts (no unbalance, bearing, crack, rub, controller, external force)."""
    return {
        "ub_i": np.zeros((0, 2), np.int64), "ub_r": np.zeros((0, 2)),
        "b_i": np.zeros((0, 5), np.int64), "b_r": np.zeros((0, 4)),
        "cr_i": np.zeros((0, 4), np.int64), "cr_ix": np.zeros(0, np.int64),
        "cr_iy": np.zeros(0, np.int64), "cr_kb": np.zeros(0), "cr_r": np.zeros((0, 3)),
        "Ac": np.zeros((0, 0)), "Bc": np.zeros((0, 0)), "Cc": np.zeros((0, 0)),
        "Dc": np.zeros((0, 0)), "sens": np.zeros(0, np.int64), "act": np.zeros(0, np.int64),
        "ext_p": np.array([0.0, 1.0]), "ext_f": np.zeros((0, 0)), "ext_idx": np.zeros(0, np.int64),
        "rub_i": np.zeros((0, 2), np.int64), "rub_r": np.zeros((0, 7)),
    }


def pack(M, C, G, K, gravity, profile_tables, parts: dict):
    """Build the parameter tuple of :func:`rhs_nb` (contiguous float64 / int64 arrays).

    Parameters
    ----------
    M, C, G, K : ndarray of shape (n, n)
        Model matrices (SI).
    gravity : ndarray of shape (n,)
        Gravity force vector (N).
    profile_tables : (tb, wb, pb)
        Speed-profile breakpoints (s, rad/s, rad).
    parts : dict
        Optional parts, keys as in :func:`empty_params`.
    """
    n = M.shape[0]
    diag_m = bool(np.count_nonzero(M - np.diag(np.diag(M))) == 0)
    Minv = np.diag(1.0 / np.diag(M)) if diag_m else np.linalg.inv(M)
    has_g = bool(np.any(G != 0))
    f = lambda a: np.ascontiguousarray(a, dtype=np.float64)  # noqa: E731
    i = lambda a: np.ascontiguousarray(a, dtype=np.int64)  # noqa: E731
    p = {**empty_params(n), **parts}
    tb, wb, pb = profile_tables
    return (np.int64(n), f(K), f(C), f(G), f(Minv), diag_m, has_g, f(gravity), f(tb), f(wb),
            f(pb), i(p["ub_i"]), f(p["ub_r"]), i(p["b_i"]), f(p["b_r"]), i(p["cr_i"]),
            i(p["cr_ix"]), i(p["cr_iy"]), f(p["cr_kb"]), f(p["cr_r"]), f(p["Ac"]), f(p["Bc"]),
            f(p["Cc"]), f(p["Dc"]), i(p["sens"]), i(p["act"]), f(p["ext_p"]), f(p["ext_f"]),
            i(p["ext_idx"]), i(p["rub_i"]), f(p["rub_r"]), np.zeros(n))


def run(P, t0, y0, t_out, out_idx, stops, stop_gain, *, rtol=1e-9, atol=1e-12, h_first=0.0,
        hmax=np.inf, max_steps=10_000_000, fixed_h=0.0, y_limit=1e3, chunk_steps=0,
        between=None):
    """Call the DOP853 kernel with its tables (plain-array convenience wrapper).

    Parameters
    ----------
    P, t0, y0, t_out, out_idx, stops, stop_gain, rtol, atol, h_first, hmax, max_steps, \
fixed_h, y_limit
        As in :func:`integrate` (times in s).
    chunk_steps : int
        If > 0, run the compiled loop in pieces of about this many steps (first piece; later
        pieces are sized to take about 0.2 s of wall time) and return to Python between them.
        The integrator state is carried over exactly: the result is bit-for-bit the one of a
        single call.
    between : callable, optional
        ``between(t, n_accepted)`` called between pieces (t in s); it may raise (e.g.
        ``KeyboardInterrupt`` for a Ctrl-C noticed there) to stop the run. Implies chunking.

    Returns
    -------
    (Y, y_end, status, n_accepted, n_rejected, n_fev)
        As :func:`integrate`.
    """
    n = y0.shape[0]
    atol_a = np.broadcast_to(np.asarray(atol, dtype=float), (n,)).copy()
    y = np.array(y0, dtype=np.float64)  # a contiguous copy: the kernel updates it in place
    t_out = np.ascontiguousarray(t_out, dtype=np.float64)
    out_idx = np.ascontiguousarray(out_idx, dtype=np.int64)
    stops = np.ascontiguousarray(stops, dtype=np.float64)
    stop_gain = np.ascontiguousarray(stop_gain, dtype=np.float64)
    args = (P, float(rtol), atol_a)
    if chunk_steps <= 0 and between is None:
        return integrate(float(t0), y, t_out, out_idx, stops, stop_gain, *args, float(h_first),
                         float(hmax), int(max_steps), float(fixed_h), float(y_limit),
                         A_TAB, B_TAB, C_TAB, D_TAB, E3_TAB, E5_TAB)
    import time

    Y = np.full((t_out.shape[0], out_idx.shape[0]), np.nan)
    f0 = np.empty(n)
    fs = np.zeros(2)
    iw = np.zeros(6, np.int64)
    _begin(float(t0), y, f0, t_out, out_idx, stops, stop_gain, *args, float(h_first),
           float(hmax), float(fixed_h), Y, fs, iw)
    piece = int(chunk_steps) if chunk_steps > 0 else 2000
    while True:
        w0 = time.perf_counter()
        done = int(iw[2] + iw[3])
        status = _advance(y, f0, t_out, out_idx, stops, stop_gain, *args, float(hmax),
                          int(max_steps), float(fixed_h), float(y_limit), A_TAB, B_TAB, C_TAB,
                          D_TAB, E3_TAB, E5_TAB, Y, fs, iw, done + piece)
        if status != 5:
            break
        if between is not None:
            between(float(fs[0]), int(iw[2]))
        wall = time.perf_counter() - w0
        # aim at ~0.2 s per piece: responsive to Ctrl-C, negligible overhead
        piece = int(min(max(piece * min(4.0, 0.2 / max(wall, 1e-6)), 100), 10_000_000))
    return Y, y, status, int(iw[2]), int(iw[3]), int(iw[4])


def rhs_python(P, t, y, gain=1.0):
    """Evaluate the compiled right-hand side from Python (returns a new array)."""
    dy = np.empty_like(np.asarray(y, dtype=np.float64))
    rhs_nb(float(t), np.ascontiguousarray(y, dtype=np.float64), P, float(gain), dy)
    return dy
