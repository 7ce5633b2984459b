"""The compiled step loop of the cutting simulator (numba ``njit(cache=True)``), one chunk per call.

Plain-array signature; all state that outlives a chunk (structure state, controller state,
surface ring buffer, Grunwald-Letnikov history, actuator command/current) is passed in and
updated in place, so the driver can run a long pass chunk by chunk with bounded memory.

Layout of the integer parameters ``ip``: see ``IP``; of the float parameters ``fp``: ``FP``.
Per-revolution columns: ``REV_COLS`` (+ the displacements at the revolution start); global
accumulators: ``ACC``.
"""

from __future__ import annotations

import math

import numpy as np

IP = ("k0", "n_steps", "N", "m_ctrl", "rec_every", "sch_every", "periodic", "fly_over", "mode",
      "inv_gap", "stiff_in_plant", "scheduled", "first_sample", "first_sched", "first_rev", "has_ctrl",
      "gl_on", "gl_in", "gl_out", "gl_L")
FP = ("dt", "div_limit", "k", "i0", "gap", "k_i", "k_x", "f_lim", "i_lim", "v_lim", "R", "L", "Ka",
      "a_R", "a_c", "gl_scale")
REV_COLS = ("p_start", "p_mean", "p_min", "p_max", "h_min", "h_max", "surf_mean", "surf_min",
            "surf_max", "f_act_max", "f_act_rms", "current_max", "voltage_max", "f_cut_max",
            "sat_fraction", "h_fluct_rms")
#: first per-revolution column of the displacements at the revolution start
REV_D0 = len(REV_COLS)
ACC = ("f_act_max", "f_act_sq", "current_max", "current_sq", "voltage_max", "voltage_sq", "n_sat",
       "n_steps", "f_cut_max", "d_max", "n_in_cut", "u_cmd_max")
#: stop codes
OK, DIVERGED, GAP_CLOSED = 0, 1, 2

_KERNEL = None


def kernel():
    """The compiled :func:`run_chunk`, built (or loaded from the on-disk cache) on first use."""
    global _KERNEL
    if _KERNEL is None:
        import numba

        _KERNEL = numba.njit(cache=True, nogil=True)(run_chunk)
    return _KERNEL


def run_chunk(ip, fp, Phi, q0, q1, Gu, Phi0, Gu0, Cd, Cy, Ca, sidx, swt, sval,
              chip, fdir, width, fe, dsc, Adc, Bdc, Cdc, Ddc, csidx, cswt, glw, noise,
              x, xc, ring, glbuf, ust, yh, istate, acc, rec, rev):  # pragma: no cover - numba
    """Advance ``ip[1]`` steps from global step ``ip[0]``; returns ``(code, steps_done)``."""
    k0, n_steps, N, m_ctrl, rec_every, se = ip[0], ip[1], ip[2], ip[3], ip[4], ip[5]
    periodic, fly, mode, inv_gap, stiff, sched = ip[6], ip[7], ip[8], ip[9], ip[10], ip[11]
    ns = Phi.shape[0]
    ncs = Adc.shape[0]
    first_sample, first_sched, first_rev, has_ctrl = ip[12], ip[13], ip[14], ip[15]
    gl_on, gl_in, gl_out, gl_L = ip[16], ip[17], ip[18], ip[19]
    dt, div_limit, kf, i0, gap, k_i, k_x = fp[0], fp[1], fp[2], fp[3], fp[4], fp[5], fp[6]
    f_lim, i_lim, v_lim, R, L, Ka, a_R, a_c, gl_scale = (fp[7], fp[8], fp[9], fp[10], fp[11],
                                                        fp[12], fp[13], fp[14], fp[15])
    n = x.shape[0]
    nd = Cd.shape[1]
    ny = Cy.shape[1]
    nu = Ca.shape[1]
    nf = fdir.shape[1]
    nc = xc.shape[0]
    Adw = np.empty((nc, nc))
    Bdw = np.empty((nc, ny))
    Cdw_c = np.empty((nu, nc))
    Ddw = np.empty((nu, ny))
    nth = Phi.shape[1]
    # working (interpolated) matrices
    Pw = np.empty((nth, n, n))
    q0w = np.empty((nth, n))
    q1w = np.empty((nth, n))
    Guw = np.empty((nth, n, nu))
    P0w = np.empty((n, n))
    Gu0w = np.empty((n, nu))
    Cdw = np.empty((nd, n))
    Cyw = np.empty((ny, n))
    Caw = np.empty((nu, n))
    d = np.empty(nd)
    y = yh  # held sensor sample (persists across chunks)
    fa = np.zeros(nu)
    cur_i = np.zeros(nu)
    cur_v = np.zeros(nu)
    gg = np.zeros(nu)
    fc = np.zeros(nf)
    xn = np.empty(n)
    xcn = np.empty(nc)
    u = np.empty(nu)
    s_now = 0.0
    nrc = rec.shape[1]
    LL = gl_L + 1
    # per-revolution accumulators
    r_psum = 0.0
    r_pmin = 0.0
    r_pmax = 0.0
    r_hmin = 0.0
    r_hmax = 0.0
    r_ssum = 0.0
    r_smin = 0.0
    r_smax = 0.0
    r_fmax = 0.0
    r_fsq = 0.0
    r_imax = 0.0
    r_vmax = 0.0
    r_cmax = 0.0
    r_sat = 0.0
    r_hsq = 0.0
    wsc = dsc[0]
    for kk in range(n_steps):
        k = k0 + kk
        # ---- schedule: interpolate the step matrices ------------------------------------------
        if kk == 0 or (sched == 1 and k % se == 0):
            iu = k // se - first_sched
            if sched == 1:
                s_now = sval[iu]
            # controller matrices
            c1 = csidx[iu] if ncs > 1 else 0
            cw1 = cswt[iu] if ncs > 1 else 0.0
            c2 = c1 + 1 if ncs > 1 else 0
            cw0 = 1.0 - cw1
            for a in range(nc):
                for b in range(nc):
                    Adw[a, b] = cw0 * Adc[c1, a, b] + cw1 * Adc[c2, a, b]
                for b in range(ny):
                    Bdw[a, b] = cw0 * Bdc[c1, a, b] + cw1 * Bdc[c2, a, b]
            for a in range(nu):
                for b in range(nc):
                    Cdw_c[a, b] = cw0 * Cdc[c1, a, b] + cw1 * Cdc[c2, a, b]
                for b in range(ny):
                    Ddw[a, b] = cw0 * Ddc[c1, a, b] + cw1 * Ddc[c2, a, b]
            # plant step matrices
            i1 = sidx[iu] if ns > 1 else 0
            w1 = swt[iu] if ns > 1 else 0.0
            i2 = i1 + 1 if ns > 1 else 0
            w0 = 1.0 - w1
            wsc = w0 * dsc[i1] + w1 * dsc[i2]
            for jt in range(nth):
                for a in range(n):
                    q0w[jt, a] = w0 * q0[i1, jt, a] + w1 * q0[i2, jt, a]
                    q1w[jt, a] = w0 * q1[i1, jt, a] + w1 * q1[i2, jt, a]
                    for b in range(n):
                        Pw[jt, a, b] = w0 * Phi[i1, jt, a, b] + w1 * Phi[i2, jt, a, b]
                    for b in range(nu):
                        Guw[jt, a, b] = w0 * Gu[i1, jt, a, b] + w1 * Gu[i2, jt, a, b]
            for a in range(n):
                for b in range(n):
                    P0w[a, b] = w0 * Phi0[i1, a, b] + w1 * Phi0[i2, a, b]
                for b in range(nu):
                    Gu0w[a, b] = w0 * Gu0[i1, a, b] + w1 * Gu0[i2, a, b]
            for b in range(n):
                for a in range(nd):
                    Cdw[a, b] = w0 * Cd[i1, a, b] + w1 * Cd[i2, a, b]
                for a in range(ny):
                    Cyw[a, b] = w0 * Cy[i1, a, b] + w1 * Cy[i2, a, b]
                for a in range(nu):
                    Caw[a, b] = w0 * Ca[i1, a, b] + w1 * Ca[i2, a, b]
        j = k % N
        jj = j if periodic == 1 else 0
        # ---- displacements at the edge, divergence check ----------------------------------------
        p = 0.0
        dmax = 0.0
        for a in range(nd):
            s = 0.0
            for b in range(n):
                s += Cdw[a, b] * x[b]
            d[a] = s
            p += chip[j, a] * s
            if abs(s) > dmax:
                dmax = abs(s)
        if not (dmax <= div_limit):
            return DIVERGED, kk
        # ---- sampled controller ----------------------------------------------------------------
        if has_ctrl == 1 and k % m_ctrl == 0:
            isamp = k // m_ctrl - first_sample
            for a in range(ny):
                s = noise[isamp, a]
                for b in range(n):
                    s += Cyw[a, b] * x[b]
                y[a] = s
            for a in range(nu):
                s = 0.0
                for b in range(nc):
                    s += Cdw_c[a, b] * xc[b]
                for b in range(ny):
                    s += Ddw[a, b] * y[b]
                u[a] = s
            if gl_on == 1:
                pos = istate[0]
                glbuf[pos] = y[gl_in]
                glbuf[pos + LL] = y[gl_in]
                # glbuf[pos + LL - jl] = e_{k - jl}
                s = 0.0
                base = pos + LL
                for jl in range(LL):
                    s += glw[jl] * glbuf[base - jl]
                u[gl_out] += gl_scale * s
                istate[0] = (pos + 1) % LL
            for a in range(nc):
                s = 0.0
                for b in range(nc):
                    s += Adw[a, b] * xc[b]
                for b in range(ny):
                    s += Bdw[a, b] * y[b]
                xcn[a] = s
            for a in range(nc):
                xc[a] = xcn[a]
            for a in range(nu):
                ust[0, a] = u[a]
        # ---- actuator ----------------------------------------------------------------------------
        sat = 0
        for a in range(nu):
            g = 0.0
            for b in range(n):
                g += Caw[a, b] * x[b]
            uc = ust[0, a]
            if mode == 0:
                F = uc
                if F > f_lim:
                    F = f_lim
                    sat = 1
                elif F < -f_lim:
                    F = -f_lim
                    sat = 1
                ia = F / k_i
                va = R * ia
            else:
                if abs(g) >= gap:
                    return GAP_CLOSED, kk
                if inv_gap == 1:
                    aa = 1.0 / ((gap - g) * (gap - g))
                    bb = 1.0 / ((gap + g) * (gap + g))
                    qa = aa - bb
                    qb = 2.0 * i0 * (aa + bb)
                    qc = i0 * i0 * (aa - bb) - uc / kf
                    disc = qb * qb - 4.0 * qa * qc
                    if disc < 0.0:
                        iref = i_lim if uc > 0 else -i_lim
                        sat = 1
                    else:
                        iref = (-2.0 * qc) / (qb + math.sqrt(disc))
                else:
                    iref = uc / k_i
                if iref > i_lim:
                    iref = i_lim
                    sat = 1
                elif iref < -i_lim:
                    iref = -i_lim
                    sat = 1
                if mode == 1:
                    ia = iref
                    va = R * ia + L * (ia - ust[1, a]) / dt
                    ust[1, a] = ia
                else:
                    ia = ust[1, a]
                    va = Ka * (iref - ia)
                    if va > v_lim or va < -v_lim:
                        va = v_lim if va > 0 else -v_lim
                        sat = 1
                        ust[1, a] = a_R * ia + (1.0 - a_R) * va / R
                    else:
                        ust[1, a] = a_c * ia + (1.0 - a_c) * Ka * iref / (R + Ka)
                F = kf * ((ia + i0) * (ia + i0) / ((gap - g) * (gap - g))
                          - (ia - i0) * (ia - i0) / ((gap + g) * (gap + g)))
            if stiff == 1:
                F -= k_x * g
            fa[a] = F
            gg[a] = g
            cur_i[a] = ia
            cur_v[a] = va
        # ---- regenerative chip and the surface ring buffer ---------------------------------------
        S0 = ring[j]
        S1 = ring[(j + 1) % N]
        fej = fe[j]
        h = fej - S0 - p
        incut = True
        if fly == 1 and h <= 0.0:
            incut = False
            h = 0.0
            Snew = S0 - fej
        else:
            Snew = -p
        fcn = 0.0
        for a in range(nf):
            fc[a] = wsc * width[j] * fdir[j, a] * h
            fcn += fc[a] * fc[a]
        fcn = math.sqrt(fcn)
        # ---- records (state at the step start) ---------------------------------------------------
        if k % rec_every == 0:
            ir = k // rec_every - (k0 + rec_every - 1) // rec_every
            if ir < rec.shape[0]:
                rec[ir, 0] = k * dt
                rec[ir, 1] = p
                rec[ir, 2] = h
                rec[ir, 3] = -Snew
                rec[ir, 4] = s_now
                c = 5
                for a in range(nd):
                    rec[ir, c] = d[a]
                    c += 1
                for a in range(ny):
                    rec[ir, c] = y[a]
                    c += 1
                for a in range(nu):
                    rec[ir, c] = ust[0, a]
                    rec[ir, c + nu] = cur_i[a]
                    rec[ir, c + 2 * nu] = cur_v[a]
                    rec[ir, c + 3 * nu] = fa[a]
                    rec[ir, c + 4 * nu] = gg[a]
                    c += 1
                c += 4 * nu
                for a in range(nf):
                    if c < nrc:
                        rec[ir, c] = fc[a]
                    c += 1
        # ---- statistics --------------------------------------------------------------------------
        fam = 0.0
        fsq = 0.0
        iam = 0.0
        vam = 0.0
        for a in range(nu):
            fam = max(fam, abs(fa[a]))
            fsq += fa[a] * fa[a]
            iam = max(iam, abs(cur_i[a]))
            vam = max(vam, abs(cur_v[a]))
            acc[3] += cur_i[a] * cur_i[a]
            acc[5] += cur_v[a] * cur_v[a]
            acc[11] = max(acc[11], abs(ust[0, a]))
        acc[0] = max(acc[0], fam)
        acc[1] += fsq
        acc[2] = max(acc[2], iam)
        acc[4] = max(acc[4], vam)
        acc[6] += sat
        acc[7] += 1.0
        acc[8] = max(acc[8], fcn)
        acc[9] = max(acc[9], dmax)
        if incut:
            acc[10] += 1.0
        se_k = -Snew
        if j == 0:
            r_psum = 0.0
            r_pmin = p
            r_pmax = p
            r_hmin = h
            r_hmax = h
            r_ssum = 0.0
            r_smin = se_k
            r_smax = se_k
            r_fmax = 0.0
            r_fsq = 0.0
            r_imax = 0.0
            r_vmax = 0.0
            r_cmax = 0.0
            r_sat = 0.0
            r_hsq = 0.0
            irv = k // N - first_rev
            if irv < rev.shape[0]:
                rev[irv, 0] = p
                for a in range(nd):
                    rev[irv, 16 + a] = d[a]
        r_psum += p
        r_pmin = min(r_pmin, p)
        r_pmax = max(r_pmax, p)
        r_hmin = min(r_hmin, h)
        r_hmax = max(r_hmax, h)
        r_ssum += se_k
        r_smin = min(r_smin, se_k)
        r_smax = max(r_smax, se_k)
        r_fmax = max(r_fmax, fam)
        r_fsq += fsq
        r_imax = max(r_imax, iam)
        r_vmax = max(r_vmax, vam)
        r_cmax = max(r_cmax, fcn)
        r_sat += sat
        r_hsq += (h - fej) * (h - fej)
        if j == N - 1:
            irv = k // N - first_rev
            if irv < rev.shape[0]:
                rev[irv, 1] = r_psum / N
                rev[irv, 2] = r_pmin
                rev[irv, 3] = r_pmax
                rev[irv, 4] = r_hmin
                rev[irv, 5] = r_hmax
                rev[irv, 6] = r_ssum / N
                rev[irv, 7] = r_smin
                rev[irv, 8] = r_smax
                rev[irv, 9] = r_fmax
                rev[irv, 10] = math.sqrt(r_fsq / (N * max(nu, 1)))
                rev[irv, 11] = r_imax
                rev[irv, 12] = r_vmax
                rev[irv, 13] = r_cmax
                rev[irv, 14] = r_sat / N
                rev[irv, 15] = math.sqrt(r_hsq / N)
        # ---- state update (exact for the in-cut linear dynamics over the step) -------------------
        if incut:
            e0 = fej - S0
            e1 = S0 - S1
            for a in range(n):
                s = q0w[jj, a] * e0 + q1w[jj, a] * e1
                for b in range(n):
                    s += Pw[jj, a, b] * x[b]
                for b in range(nu):
                    s += Guw[jj, a, b] * fa[b]
                xn[a] = s
        else:
            for a in range(n):
                s = 0.0
                for b in range(n):
                    s += P0w[a, b] * x[b]
                for b in range(nu):
                    s += Gu0w[a, b] * fa[b]
                xn[a] = s
        for a in range(n):
            x[a] = xn[a]
        ring[j] = Snew
    return OK, n_steps
