"""Run-ups of a full FE rotor: implicit HHT-alpha vs explicit DOP853 vs ROSS's Newmark (issue 12).

The rotor: steel shaft of ``n_el`` elements (1.5 m, 50 mm), two disks, two anisotropic
damped bearings (the rotor of benchmarks/bench_ross.py), full FE model (no condensation),
gravity off, unbalances 1e-3 kg m at 0.3 rad (node n_el/3) and 5e-4 kg m (node 2 n_el/3),
speed ramp 10 -> 20 Hz in ``T`` s through the first critical (~14.6 Hz), from rest.

Accuracy of every path: the largest deviation of the two disks' displacements from a
converged reference (DOP853 at rtol 1e-11), relative to the largest reference amplitude.
rotorlab paths: implicit HHT-alpha (alpha -0.05) at rtol 1e-5 / 1e-6 / 1e-7; explicit DOP853
at rtol 1e-6 (its step is set by the stiffest element mode, whatever the tolerance);
the condensed model (``reduce_for_runup``: disks and bearings kept) with DOP853.
ROSS (if importable): ``Rotor.run_time_response(speed_array, F, t, method="newmark")`` with
fixed steps dt (its Newmark is the average-acceleration rule), forces from
``unbalance_force_over_time`` (same sign convention), at several dt to find the one that
reaches the implicit path's accuracy; "equal accuracy" compares times at matching error.

Run: ``OMP_NUM_THREADS=1 python benchmarks/bench_runup_implicit.py [--quick]`` (rotorlab's venv:
rotorlab paths only) or with ``/tmp/rossvenv/bin/python`` (see bench_ross.py) for ROSS too.
Timings: best of 2 runs in this process after a warm-up (numba compile excluded).
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np


def rotor_spec(n_el: int):
    from rotorlab.rotor.spec import RotorSpec

    L = 1.5
    z = np.linspace(0, L, n_el + 1)
    return RotorSpec.from_dict({
        "name": f"bench_{n_el}",
        "material": {"rho": 7810.0, "E": 211e9, "G": 81.2e9},
        "shaft": [{"length": L, "diameter": 0.05, "n_elements": n_el}],
        "disks": [{"name": "d1", "position": float(z[n_el // 3]), "mass": 32.59, "ip": 0.329,
                   "id": 0.178},
                  {"name": "d2", "position": float(z[2 * n_el // 3]), "mass": 32.59,
                   "ip": 0.329, "id": 0.178}],
        "bearings": [{"name": "b0", "position": 0.0, "kxx": 1e6, "kyy": 8e5, "cxx": 200,
                      "cyy": 150},
                     {"name": "b1", "position": L, "kxx": 1e6, "kyy": 8e5, "cxx": 100,
                      "cyy": 80}],
        "unbalances": [{"station": "d1", "mass": 1e-3, "eccentricity": 1.0, "phase": 0.3},
                       {"station": "d2", "mass": 5e-4, "eccentricity": 1.0}]})


def best(fn, repeat=2):
    ts, out = [], None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        ts.append(time.perf_counter() - t0)
    return min(ts), out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--n-el", type=int, default=12)
    args = ap.parse_args(argv)
    from rotorlab.rotor.fe import build_fe_model
    from rotorlab.rotor.runup.profile import ChirpProfile
    from rotorlab.rotor.runup.simulate import RunupSpec, highest_frequency, simulate_runup

    T = 0.3 if args.quick else 0.5
    fs = 2000.0
    model = build_fe_model(rotor_spec(args.n_el))
    prof = ChirpProfile(start_hz=10.0, end_hz=20.0, duration_s=T)

    def run(method, rtol, atol=1e-13):
        spec = RunupSpec(profile=prof, rtol=rtol, atol=atol, sample_rate_hz=fs, gravity=False,
                         initial_state="zero", output_stations=["d1", "d2"], method=method)
        return simulate_runup(model, spec)

    short = RunupSpec(profile=ChirpProfile(start_hz=10, end_hz=20, duration_s=0.01), rtol=1e-5,
                      gravity=False, initial_state="zero", output_stations=["d1"])
    for m in ("implicit", "explicit"):  # compile / cache load
        simulate_runup(model, short.replace(method=m))
    print(f"model: {model.n_dof} DOFs, highest mode {highest_frequency(model) / 6.283:.3g} Hz; "
          f"ramp 10->20 Hz in {T:g} s")
    t_ref, ref = best(lambda: run("explicit", 1e-11, 1e-15), 1)
    xr = ref.data["displacement"].values
    scale = np.max(np.abs(xr))

    def err(res):
        return float(np.max(np.abs(res.data["displacement"].values - xr)) / scale)

    rows = [("DOP853 reference rtol 1e-11", t_ref, 0.0, ref.data.attrs["steps_accepted"])]
    for rtol in ((1e-5, 1e-6) if args.quick else (1e-5, 1e-6, 1e-7)):
        t, r = best(lambda rtol=rtol: run("implicit", rtol))
        rows.append((f"rotorlab HHT-alpha rtol {rtol:g}", t, err(r), r.data.attrs["steps_accepted"]))
    t, r = best(lambda: run("explicit", 1e-6), 1)
    rows.append(("rotorlab DOP853 rtol 1e-6", t, err(r), r.data.attrs["steps_accepted"]))
    # condensed path: static condensation onto the disks and bearings (reduce_for_runup),
    # DOP853; its error includes the condensation error against the full model
    from rotorlab.rotor.reduction import reduce_for_runup

    cond = reduce_for_runup(model)
    simulate_runup(cond, short.replace(method="explicit"))

    def run_c(rtol):
        spec = RunupSpec(profile=prof, rtol=rtol, atol=1e-13, sample_rate_hz=fs, gravity=False,
                         initial_state="zero", output_stations=["d1", "d2"], method="explicit")
        return simulate_runup(cond, spec)

    for rtol in (1e-6, 1e-9):
        t, r = best(lambda rtol=rtol: run_c(rtol))
        rows.append((f"rotorlab condensed DOP853 rtol {rtol:g}", t, err(r),
                     r.data.attrs["steps_accepted"]))
    try:
        import ross as rs
    except ImportError:
        rs = None
    if rs is not None:
        from bench_ross import ross_rotor

        rr = ross_rotor(args.n_el)
        n1, n2 = args.n_el // 3, 2 * args.n_el // 3
        t_ref_s = ref.data["time_s"].values
        for dt in ((2e-4, 1e-4) if args.quick else (4e-4, 2e-4, 1e-4, 5e-5)):
            tt = np.arange(0.0, T + dt / 2, dt)
            om = 2 * np.pi * (10.0 + 10.0 * tt / T)

            def ross_run(tt=tt, om=om):
                F = rr.unbalance_force_over_time([n1, n2], [1e-3, 5e-4], [0.3, 0.0], om, tt)
                return rr.run_time_response(om, F.T, tt, method="newmark")

            t, res = best(ross_run, 1)
            yout = np.asarray(res.yout)
            ours = np.stack([np.interp(t_ref_s, tt, yout[:, 6 * n + d]) for n in (n1, n2)
                             for d in (0, 1)], axis=1).reshape(-1, 2, 2)
            e = float(np.max(np.abs(ours - xr)) / scale)
            rows.append((f"ROSS Newmark dt {dt:g}", t, e, len(tt)))
    print(f"{'path':34s} {'time s':>9s} {'max rel error':>14s} {'steps':>9s}")
    for name, t, e, n in rows:
        print(f"{name:34s} {t:9.3f} {e:14.2e} {int(n):9d}")
    return 0


if __name__ == "__main__":
    sys.path.insert(0, str(Path(__file__).parent))
    sys.exit(main())
