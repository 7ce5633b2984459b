"""Benchmark of the run-up engine (thesis section 3.4 case).

1. The 15 s DMSDM run-up (0 -> 60 Hz, ball bearing, 10 % crack, gravity) at rtol 1e-9 with the
   compiled DOP853 kernel: compile/cache-load time and run time, separately.
2. The same problem with scipy ``solve_ivp(method="DOP853")`` and a plain numpy/Python
   right-hand side, in the same run, on a shorter span (it is slow): cost per simulated
   second and the ratio.
3. Cost growth with the FE model size (20, 40, 80 elements), ball bearing at bearing2, on a
   short span.

Run: ``OMP_NUM_THREADS=1 python benchmarks/bench_runup.py [--scipy-span 0.5] [--fe-span 0.005]``

The FE runs are stiffness-bound (explicit steps limited by the highest element mode) and
use dense matrices: the 80-element model costs minutes per simulated 0.02 s.
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np


def dmsdm_case():
    from rotorlab.rotor.bearing import BallBearingSpec
    from rotorlab.rotor.crack import BreathingCrackSpec
    from rotorlab.rotor.dmsdm import DmsdmSpec, build_dmsdm_model

    model = build_dmsdm_model(DmsdmSpec(), nonlinear_bearing=True)
    return (model, BallBearingSpec(),
            BreathingCrackSpec(depth_ratio=0.1, location="k7", segment_length=0.146))


def python_rhs_factory(model, bearing, crack, profile):
    """Plain numpy right-hand side of the same equations (the scipy baseline)."""
    from rotorlab.rotor.crack import crack_site_from_model
    from rotorlab.rotor.runup.profile import evaluate_profile
    from rotorlab.rotor.runup.simulate import _bearing_damping

    n = model.n_dof
    C, _ = _bearing_damping(model, bearing, np.asarray(model.C, float))
    K, M = np.asarray(model.K), np.asarray(model.M)
    Minv = np.linalg.inv(M)
    g = np.asarray(model.gravity)
    iu, iv = model.station(bearing.inner_station)
    ou, ov = model.station(bearing.outer_station)
    th0 = 2 * np.pi * np.arange(bearing.n_balls) / bearing.n_balls
    site = crack_site_from_model(model, crack.location)
    dz, de = crack.loss_ratios(site.length)
    ub = [(model.station(u.station), u.me, u.phase) for u in model.unbalances]

    def rhs(t, y):
        q, qd = y[:n], y[n:]
        w, phi, alpha = evaluate_profile(profile, t)
        f = g - K @ q - C @ qd
        for (i, j), me, ph in ub:
            a = phi + ph
            f[i] += me * (w * w * math.cos(a) + alpha * math.sin(a))
            f[j] += me * (w * w * math.sin(a) - alpha * math.cos(a))
        th = th0 + bearing.cage_ratio * phi
        c, s = np.cos(th), np.sin(th)
        pen = np.maximum((q[iu] - q[ou]) * c + (q[iv] - q[ov]) * s - bearing.clearance, 0.0)
        lam = bearing.contact_stiffness * pen**bearing.exponent
        fu, fv = -np.sum(lam * c), -np.sum(lam * s)
        f[iu] += fu
        f[iv] += fv
        f[ou] -= fu
        f[ov] -= fv
        fb = 0.5 * (1 + math.cos(phi + crack.orientation))
        cc, ss = math.cos(phi), math.sin(phi)
        l00, l01, l11 = fb * (dz * cc * cc + de * ss * ss), fb * (dz - de) * cc * ss, fb * (dz * ss * ss + de * cc * cc)
        sx, sy = site.Kb @ q[site.ix], site.Kb @ q[site.iy]
        f[site.ix] += l00 * sx + l01 * sy
        f[site.iy] += l01 * sx + l11 * sy
        return np.concatenate([qd, Minv @ f])

    return rhs


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--scipy-span", type=float, default=0.5, help="scipy baseline span (s)")
    ap.add_argument("--fe-span", type=float, default=0.005, help="FE scaling span (s)")
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()

    from rotorlab.core.threads import single_threaded
    from rotorlab.rotor.runup.profile import ChirpProfile
    from rotorlab.rotor.runup.simulate import RunupSpec, simulate_runup

    rows = []
    model, bearing, crack = dmsdm_case()
    prof = ChirpProfile(start_hz=0, end_hz=60, duration_s=15)
    with single_threaded():
        t0 = time.perf_counter()
        simulate_runup(model, RunupSpec(profile=prof, duration_s=0.01, allow_partial=True),
                       bearing=bearing, crack=crack)
        t_first = time.perf_counter() - t0
        full = RunupSpec(profile=prof, rtol=1e-9, atol=1e-12, sample_rate_hz=1000)
        times = []
        for _ in range(args.repeats):
            t0 = time.perf_counter()
            res = simulate_runup(model, full, bearing=bearing, crack=crack)
            times.append(time.perf_counter() - t0)
        t_full = min(times)
        s = res.summary()
        rows.append(("rotorlab DOP853, DMSDM 15 s run-up", t_full, 15.0, t_full / 15.0,
                     s["steps_accepted"], s["rhs_evaluations"]))

        # the same problem, shorter span, both engines
        span = args.scipy_span
        short = RunupSpec(profile=prof, duration_s=span, allow_partial=True, rtol=1e-9,
                          atol=1e-12, sample_rate_hz=1000)
        t0 = time.perf_counter()
        rs = simulate_runup(model, short, bearing=bearing, crack=crack)
        t_ours_short = time.perf_counter() - t0
        from scipy.integrate import solve_ivp

        from rotorlab.rotor.runup.simulate import _static_state  # noqa: F401 (same y0 below)

        rhs = python_rhs_factory(model, bearing, crack, prof)
        y0 = np.zeros(2 * model.n_dof)
        from rotorlab.rotor.runup import kernel as kr
        from rotorlab.rotor.runup.profile import profile_tables
        from rotorlab.rotor.runup.simulate import _bearing_damping, _bearing_parts, _crack_parts

        C, _ = _bearing_damping(model, bearing, np.asarray(model.C, float))
        bi, br = _bearing_parts(model, bearing)
        cp, _ = _crack_parts(model, [crack])
        P = kr.pack(model.M, C, model.G, model.K, model.gravity, profile_tables(prof),
                    {"b_i": bi, "b_r": br, **cp,
                     "ub_i": np.array([model.station(u.station) for u in model.unbalances]),
                     "ub_r": np.array([[u.me, u.phase] for u in model.unbalances])})
        y0 = _static_state(P, model.n_dof, 2 * model.n_dof, 1.0)
        t_eval = np.arange(int(span * 1000) + 1) / 1000.0
        t0 = time.perf_counter()
        ref = solve_ivp(rhs, (0, span), y0, method="DOP853", rtol=1e-9, atol=1e-12, t_eval=t_eval)
        t_scipy = time.perf_counter() - t0
        iv = model.station("disk2")[1]
        ours = rs.data.displacement.sel(station="disk2", direction="v").values
        dev = np.max(np.abs(ours - ref.y[iv])) / np.max(np.abs(ref.y[iv] - ref.y[iv][0]))
        rows.append((f"rotorlab DOP853, first {span:g} s", t_ours_short, span, t_ours_short / span,
                     rs.summary()["steps_accepted"], rs.summary()["rhs_evaluations"]))
        rows.append((f"scipy solve_ivp DOP853 + numpy rhs, first {span:g} s", t_scipy, span,
                     t_scipy / span, int(ref.nfev) // 12, int(ref.nfev)))  # ~steps

        # FE scaling
        fe_rows = []
        try:
            from rotorlab.core.spec import read_toml
            from rotorlab.rotor.fe import build_fe_model
            from rotorlab.rotor.spec import RotorSpec

            base = read_toml(__import__("importlib.resources").resources.files("rotorlab.data")
                             .joinpath("chapter3_rotor.toml"))["rotor"]
            for n_el in (20, 40, 80):
                d = dict(base)
                shares = [9, 6, 2, 3]
                scale = n_el / 20
                d["shaft"] = [dict(sec, n_elements=max(1, round(sh * scale)))
                              for sec, sh in zip(base["shaft"], shares, strict=True)]
                fem = build_fe_model(RotorSpec.from_dict(d), omit_bearings=["bearing2"])
                fspec = RunupSpec(profile=prof, duration_s=args.fe_span, allow_partial=True,
                                  rtol=1e-6, atol=1e-12, sample_rate_hz=1000,
                                  output_stations=["disk1", "disk2"])
                t0 = time.perf_counter()
                fr = simulate_runup(fem, fspec, bearing=bearing)
                tf = time.perf_counter() - t0
                fs_ = fr.summary()
                fe_rows.append((n_el, fem.n_dof, tf, tf / args.fe_span, fs_["steps_accepted"],
                                fs_["rhs_evaluations"], "full"))
                # The same with static condensation onto the stations + a cracked element
                # (rotorlab.rotor.reduction.reduce_for_runup), over a 20x longer span.
                from rotorlab.rotor.crack import BreathingCrackSpec
                from rotorlab.rotor.reduction import reduce_for_runup

                ce = f"e{int(len(fem.meta['elements']) * 0.8)}"
                red = reduce_for_runup(fem, crack_elements=[ce])
                rspec = fspec.replace(duration_s=20 * args.fe_span)
                t0 = time.perf_counter()
                rr = simulate_runup(red, rspec, bearing=bearing,
                                    crack=BreathingCrackSpec(depth_ratio=0.1, location=ce))
                tr = time.perf_counter() - t0
                rs_ = rr.summary()
                fe_rows.append((n_el, red.n_dof, tr, tr / (20 * args.fe_span),
                                rs_["steps_accepted"], rs_["rhs_evaluations"], "reduced+crack"))
        except ModuleNotFoundError as exc:
            print(f"FE scaling skipped: {exc}")

    print(f"\nfirst call (numba compile or cache load + tiny run): {t_first:.2f} s")
    print(f"\n{'case':52s} {'wall s':>8s} {'sim s':>6s} {'s/sim s':>9s} {'steps':>8s} {'rhs':>9s}")
    for r in rows:
        print(f"{r[0]:52s} {r[1]:8.3f} {r[2]:6.2f} {r[3]:9.4f} {r[4]:8d} {r[5]:9d}")
    print(f"\nspeed-up per simulated second vs scipy + numpy rhs: {rows[2][3] / rows[1][3]:.0f}x "
          f"(same span {span:g} s); max deviation of disk2.v {dev:.1e} of its dynamic range")
    print(f"projected scipy time for the full 15 s: {rows[2][3] * 15:.0f} s "
          f"(ratio vs our full run {rows[2][3] * 15 / t_full:.0f}x)")
    if fe_rows:
        print(f"\nFE model, ball bearing, rtol 1e-6, first {args.fe_span:g} s of the run-up")
        print(f"{'elements':>8s} {'model':>14s} {'n_dof':>6s} {'wall s':>8s} {'s/sim s':>9s} "
              f"{'steps':>8s} {'rhs':>9s}")
        for r in fe_rows:
            print(f"{r[0]:8d} {r[6]:>14s} {r[1]:6d} {r[2]:8.3f} {r[3]:9.2f} {r[4]:8d} {r[5]:9d}")


if __name__ == "__main__":
    main()
