"""The cutting model as a plain Python / numpy loop, for tests and the benchmark baseline.

Written independently of the compiled kernel: full histories instead of ring buffers, matrix
products with numpy, the actuator force from :meth:`ActuatorSpec.force` and its exact inverse
from :meth:`ActuatorSpec.current_for_force`, the fractional term as an explicit
Grunwald-Letnikov sum over the stored error samples.  It shares only the checked inputs and the
step matrices of :func:`~rotorlab.machining.cutting_sim.simulate.prepare`.  Slow (about 10^4
steps per second): use short runs.
"""

from __future__ import annotations

import math

import numpy as np

from rotorlab.machining.cutting_sim.discretise import interpolate_tables
from rotorlab.machining.cutting_sim.simulate import prepare, schedule_values

__all__ = ["reference_simulate"]


def reference_simulate(plant, geometry, speed_rpm, depth_m, feed_m_per_rev, *, duration_s=None, n_revs=None,
                       controller=None, actuator=None, noise_std=0.0, seed=0, steps_per_rev=None,
                       schedule_fn=None, schedule_every=None, x0=None, divergence_limit=0.01,
                       depth_scale=None) -> dict:
    """Run the model step by step in Python (same arguments as :func:`simulate_cutting`).

    Returns
    -------
    dict of ndarray
        Per step (state at the step start): ``time_s``, ``d_m`` (n_steps, n_d), ``p_m``, ``h_m``,
        ``surface_error_m``, ``u_cmd_n``, ``current_a``, ``voltage_v``, ``f_act_n`` (n_steps, n_u),
        ``f_cut_n`` (n_steps, n_f), ``x`` (n_steps + 1, n); ``stopped_at`` (step index or None).
    """
    pr = prepare(plant, geometry, speed_rpm, depth_m, feed_m_per_rev, duration_s=duration_s, n_revs=n_revs,
                 controller=controller, actuator=actuator, noise_std=noise_std, steps_per_rev=steps_per_rev,
                 record_every=1, schedule_fn=schedule_fn, schedule_every=schedule_every, x0=x0,
                 divergence_limit=divergence_limit, depth_scale=depth_scale)
    N, n_steps, dt, m, se = pr["N"], pr["n_steps"], pr["dt"], pr["m_ctrl"], pr["schedule_every"]
    tb, mats, fe = pr["tables"], pr["mats"], pr["fe"]
    width = mats["width"]
    fly = geometry.contact == "fly_over"
    nu, ny = plant.n_u, plant.n_y
    c = controller
    rng = np.random.default_rng(seed)
    n_samp = -(-n_steps // m)
    noise = rng.standard_normal((n_samp, ny)) * pr["noise_std"] if (c is not None and ny) else None
    fr = None if c is None else c.fractional
    w_gl = fr.weights() if fr is not None else None
    e_hist = np.zeros(n_samp)            # GL input samples e_0, e_1, ...
    n_e = 0
    xc = np.zeros(0 if c is None else c.nc)
    u_cmd = np.zeros(nu)
    current = np.zeros(nu)
    a = pr["act"]
    mode = "none" if actuator is None else actuator.mode
    spec = None if actuator is None else actuator.spec
    x = pr["x0"].copy()
    S_hist = np.zeros(n_steps)             # S_k for k >= 0; S = 0 before the start
    out = {k: [] for k in ("time_s", "d_m", "p_m", "h_m", "surface_error_m", "u_cmd_n", "current_a",
                           "voltage_v", "f_act_n", "gap_m", "f_cut_n")}
    xs = [x.copy()]
    M = interpolate_tables(mats, plant, 0.0)
    K = None if c is None else c.at(0.0)
    stopped = None
    for k in range(n_steps):
        if pr["scheduled"] and k % se == 0:
            s_k = float(schedule_values(pr, np.array([k * dt]))[0])
            M = interpolate_tables(mats, plant, s_k)
            K = None if c is None else c.at(s_k)
        j = k % N
        jj = 0 if pr["constant"] else j
        d = M["Cd"] @ x
        p = float(tb["chip_dir"][j] @ d)
        if not np.max(np.abs(d), initial=0.0) <= pr["divergence_limit"]:
            stopped = k
            break
        if c is not None and k % m == 0:
            y = M["Cy"] @ x + (noise[k // m] if noise is not None else 0.0)
            u_cmd = K[2] @ xc + K[3] @ y
            if fr is not None:
                e_hist[n_e] = y[fr.input_index]
                n_e += 1
                L1 = min(fr.memory + 1, n_e)     # e_{k-j}, j = 0 .. L (zero before the start)
                u_cmd = u_cmd.copy()
                u_cmd[fr.output_index] += fr.gain * c.Ts ** (-fr.lam) * float(
                    w_gl[:L1] @ e_hist[n_e - 1::-1][:L1])
            xc = K[0] @ xc + K[1] @ y
        g = M["Ca"] @ x
        f_act = np.zeros(nu)
        volt = np.zeros(nu)
        amps = np.zeros(nu)
        for i in range(nu):
            cmd = float(u_cmd[i])
            if mode in ("none", "ideal"):
                f_act[i] = min(max(cmd, -a["f_lim"]), a["f_lim"])
                amps[i] = f_act[i] / a["k_i"]
                volt[i] = a["R"] * amps[i]
            else:
                if abs(g[i]) >= spec.gap:
                    stopped = k
                    break
                if actuator.inverse == "gap":
                    try:
                        iref = spec.current_for_force(cmd, float(g[i]), saturate=False)
                    except ValueError:
                        iref = math.copysign(a["i_lim"], cmd)
                else:
                    iref = cmd / a["k_i"]
                iref = min(max(iref, -a["i_lim"]), a["i_lim"])
                if mode == "current":
                    amps[i] = iref
                    volt[i] = a["R"] * iref + a["L"] * (iref - current[i]) / dt
                    current[i] = iref
                else:
                    amps[i] = current[i]
                    v = a["Ka"] * (iref - current[i])
                    tau_c = a["L"] / (a["R"] + a["Ka"])
                    if abs(v) > a["v_lim"]:
                        v = math.copysign(a["v_lim"], v)
                        # di/dt = (v - R i) / L with v held: exact exponential
                        i_inf = v / a["R"]
                        current[i] = i_inf + (current[i] - i_inf) * math.exp(-a["R"] * dt / a["L"])
                    else:
                        i_inf = a["Ka"] * iref / (a["R"] + a["Ka"])
                        current[i] = i_inf + (current[i] - i_inf) * math.exp(-dt / tau_c)
                    volt[i] = v
                f_act[i] = spec.force(amps[i], float(g[i]))
            if actuator is not None and actuator.plant_has_negative_stiffness:
                f_act[i] -= a["k_x"] * g[i]
        if stopped is not None:
            break
        S_del0 = S_hist[k - N] if k >= N else 0.0
        S_del1 = S_hist[k - N + 1] if k - N + 1 >= 0 else 0.0
        h = fe[j] - S_del0 - p
        in_cut = not (fly and h <= 0.0)
        if in_cut:
            S_hist[k] = -p
        else:
            h = 0.0
            S_hist[k] = S_del0 - fe[j]
        for key, val in (("time_s", k * dt), ("d_m", d), ("p_m", p), ("h_m", h), ("surface_error_m", -S_hist[k]),
                         ("u_cmd_n", u_cmd.copy()), ("current_a", amps), ("voltage_v", volt), ("f_act_n", f_act), ("gap_m", g),
                         ("f_cut_n", M["depth_scale"] * width[j] * tb["force_dir"][j] * h)):
            out[key].append(val)
        if in_cut:
            x = (M["Phi"][jj] @ x + M["q0"][jj] * (fe[j] - S_del0) + M["q1"][jj] * (S_del0 - S_del1)
                 + M["Gu"][jj] @ f_act)
        else:
            x = M["Phi0"] @ x + M["Gu0"] @ f_act
        xs.append(x.copy())
    res = {k: np.asarray(v, float) for k, v in out.items()}
    res["x"] = np.asarray(xs)
    res["stopped_at"] = stopped
    return res
