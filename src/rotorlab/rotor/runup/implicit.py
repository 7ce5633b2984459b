"""Implicit compiled integrator for run-ups of linear FE rotors: HHT-alpha with error control.

Equations (thesis eq 3.5 without nonlinear elements)::

    M q'' + (C - Omega(t) G) q' + K q = g + f_unb(phi, Omega, alpha)

Method: the Hilber-Hughes-Taylor alpha method (Hilber, Hughes & Taylor 1977, Earthquake Eng.
Struct. Dyn. 5, 283-292) with ``alpha in [-1/3, 0]``, ``beta = (1 - alpha)^2 / 4``,
``gamma = 1/2 - alpha``: second order, unconditionally stable, with numerical damping of the
high-frequency element modes that hold an explicit method to tiny steps (``alpha = 0`` is
the trapezoidal Newmark rule, ROSS's default). Per step the displacement increment solves::

    A(Omega_{n+1}) dq = (1+a) f_{n+1} - a f_n - M a~ - (1+a) D_{n+1} v~ - K q_n + a D_n v_n
    A(Omega) = M / (beta h^2) + (1+a) gamma / (beta h) (C - Omega G) + (1+a) K

with ``D = C - Omega G``. The constant part is factorised once per step size (the inverse of
``A`` at a reference speed); the speed-dependent gyroscopic part is handled by iterative
refinement against that factorisation, which is refreshed only when the speed has moved so
far that refinement needs more than a few sweeps (or the step size changes).

Error control: the local error estimate of Zienkiewicz & Xie (1991, Earthquake Eng. Struct.
Dyn. 20, 871-887), ``e = h^2 (beta - 1/6) (a_{n+1} - a_n)``, in the RMS norm with weights
``atol + rtol |q|`` (displacements); a step is rejected above 1 and halved; the step doubles
after 8 accepted steps with error below 0.05 (the error scales as ``h^3``), so the
factorisations stay few. Output samples between steps: cubic Hermite interpolation of
``q`` from ``(q, q')`` at both ends (third order, below the second-order step error).

Status codes: 0 success, 1 too many steps, 2 step below ``1e-14 t_end``, 3 non-finite state,
4 state beyond ``y_limit``.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from rotorlab.rotor.runup.profile import eval_profile_nb

__all__ = ["hht_integrate", "HHT_ALPHA"]

#: Default numerical damping (alpha = -0.05 damps the element modes, keeps low modes' accuracy).
HHT_ALPHA = -0.05


@nb.njit(cache=True)
def _force(t, grav, tb, wb, pb, ub_i, ub_r, f):
    om, ph, al = eval_profile_nb(t, tb, wb, pb)
    for i in range(f.shape[0]):
        f[i] = grav[i]
    w2 = om * om
    for k in range(ub_i.shape[0]):
        a = ph + ub_r[k, 1]
        ca = math.cos(a)
        sa = math.sin(a)
        me = ub_r[k, 0]
        f[ub_i[k, 0]] += me * (w2 * ca + al * sa)
        f[ub_i[k, 1]] += me * (w2 * sa - al * ca)
    return om


@nb.njit(cache=True)
def _amat(M, C, G, K, h, om, alpha, beta, gamma):
    a0 = 1.0 / (beta * h * h)
    c1 = (1.0 + alpha) * gamma / (beta * h)
    return a0 * M + c1 * (C - om * G) + (1.0 + alpha) * K


@nb.njit(cache=True)
def hht_integrate(M, C, G, K, grav, tb, wb, pb, ub_i, ub_r, q0, v0, t_out, out_idx, t_start,
                  t_end, rtol, atol, h0, hmax, alpha, max_steps, adaptive, y_limit):
    """Integrate from ``t_start`` to ``t_end``.

    Returns (Y, status, n_acc, n_rej, n_fact, n_iter, q, v, h): ``Y`` of shape
    (len(t_out), len(out_idx)) (``out_idx`` entries < n are displacements, n..2n-1
    velocities; samples at or before ``t_start`` take the initial state), the final state
    and the next step size. ``adaptive = False`` keeps the step ``h0`` (the last step is
    shortened to end at ``t_end``). The acceleration at ``t_start`` is taken from the
    equation of motion, so consecutive calls continue a run exactly.
    """
    n = M.shape[0]
    beta = (1.0 - alpha) ** 2 / 4.0
    gamma = 0.5 - alpha
    est_c = beta - 1.0 / 6.0
    Minv = np.linalg.inv(M)
    q = q0.copy()
    v = v0.copy()
    f0 = np.empty(n)
    f1 = np.empty(n)
    om0 = _force(t_start, grav, tb, wb, pb, ub_i, ub_r, f0)
    D0 = C - om0 * G
    a = Minv @ (f0 - D0 @ v - K @ q)
    Y = np.full((t_out.shape[0], out_idx.shape[0]), np.nan)
    k_out = 0
    while k_out < t_out.shape[0] and t_out[k_out] <= t_start:
        for j in range(out_idx.shape[0]):
            ix = out_idx[j]
            Y[k_out, j] = q[ix] if ix < n else v[ix - n]
        k_out += 1
    t = t_start
    h = min(h0, hmax)
    h_ref = -1.0
    om_ref = om0
    Ainv = np.empty((n, n))
    Aref = np.empty((n, n))
    n_acc = 0
    n_rej = 0
    n_fact = 0
    n_iter = 0
    status = 0
    since = 0
    c1_base = (1.0 + alpha) * gamma / beta
    while t < t_end - 1e-14 * max(t_end, 1.0):
        if n_acc + n_rej >= max_steps:
            status = 1
            break
        last = h >= t_end - t
        hs = t_end - t if last else h
        if hs < 1e-14 * max(t_end, 1.0):
            status = 2
            break
        t1 = t_end if last else t + hs
        om1 = _force(t1, grav, tb, wb, pb, ub_i, ub_r, f1)
        if hs != h_ref:
            Aref = _amat(M, C, G, K, hs, om1, alpha, beta, gamma)
            Ainv = np.ascontiguousarray(np.linalg.inv(Aref))
            h_ref = hs
            om_ref = om1
            n_fact += 1
        a0 = 1.0 / (beta * hs * hs)
        at = -a0 * hs * v - (1.0 / (2.0 * beta) - 1.0) * a
        vt = (1.0 - gamma / beta) * v + hs * (1.0 - gamma / (2.0 * beta)) * a
        D1 = C - om1 * G
        rhs = ((1.0 + alpha) * f1 - alpha * f0 - M @ at - (1.0 + alpha) * (D1 @ vt) - K @ q
               + alpha * (D0 @ v))
        # solve A(om1) dq = rhs by refinement against Ainv = A(om_ref)^-1
        cg = c1_base / hs * (om1 - om_ref)  # A(om1) = Aref - cg G
        dq = Ainv @ rhs
        ok = cg == 0.0
        if not ok:
            for _it in range(6):
                r = rhs - Aref @ dq + cg * (G @ dq)
                corr = Ainv @ r
                dq += corr
                n_iter += 1
                if np.sqrt(np.sum(corr * corr)) <= 1e-12 * (np.sqrt(np.sum(dq * dq)) + 1e-300):
                    ok = True
                    break
            if not ok:  # the speed moved too far from the factorisation: refresh it
                Aref = _amat(M, C, G, K, hs, om1, alpha, beta, gamma)
                Ainv = np.ascontiguousarray(np.linalg.inv(Aref))
                om_ref = om1
                n_fact += 1
                dq = Ainv @ rhs
        a1 = a0 * dq + at
        v1 = (gamma / (beta * hs)) * dq + vt
        q1 = q + dq
        err = 0.0
        for i in range(n):
            e = hs * hs * est_c * (a1[i] - a[i])
            w = atol + rtol * max(abs(q[i]), abs(q1[i]))
            err += (e / w) ** 2
        err = math.sqrt(err / n)
        if not math.isfinite(err):
            status = 3
            break
        if adaptive and err > 1.0:
            n_rej += 1
            h = 0.5 * hs
            since = 0
            continue
        # accepted: output samples in (t, t1] by cubic Hermite interpolation
        while k_out < t_out.shape[0] and t_out[k_out] <= t1 * (1.0 + 1e-15):
            s = (t_out[k_out] - t) / hs
            h00 = 2 * s**3 - 3 * s**2 + 1
            h10 = s**3 - 2 * s**2 + s
            h01 = -2 * s**3 + 3 * s**2
            h11 = s**3 - s**2
            d00 = (6 * s**2 - 6 * s) / hs
            d10 = 3 * s**2 - 4 * s + 1
            d01 = (-6 * s**2 + 6 * s) / hs
            d11 = 3 * s**2 - 2 * s
            for j in range(out_idx.shape[0]):
                ix = out_idx[j]
                if ix < n:
                    Y[k_out, j] = h00 * q[ix] + h10 * hs * v[ix] + h01 * q1[ix] + h11 * hs * v1[ix]
                else:
                    m = ix - n
                    Y[k_out, j] = d00 * q[m] + d10 * v[m] + d01 * q1[m] + d11 * v1[m]
            k_out += 1
        t = t1
        q = q1
        v = v1
        a = a1
        f0[:] = f1
        om0 = om1
        D0 = D1
        n_acc += 1
        big = 0.0
        for i in range(n):
            big = max(big, abs(q[i]), abs(v[i]))
        if big > y_limit:
            status = 4
            break
        since += 1
        # double after 8 steps well inside the tolerance (err ~ h^3: x8 when doubled)
        if adaptive and err < 0.05 and since >= 8 and 2.0 * hs <= hmax and hs == h:
            h = 2.0 * hs
            since = 0
    # samples at the very end (round-off in t_end)
    while status == 0 and k_out < t_out.shape[0] and t_out[k_out] <= t_end * (1.0 + 1e-12):
        for j in range(out_idx.shape[0]):
            ix = out_idx[j]
            Y[k_out, j] = q[ix] if ix < n else v[ix - n]
        k_out += 1
    return Y, status, n_acc, n_rej, n_fact, n_iter, q, v, h
