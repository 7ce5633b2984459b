"""rotorlab vs ROSS 2.3.0 on the same rotors: Campbell diagram and unbalance response (issue 12).

Needs ROSS and rotorlab in one environment (ROSS stays out of rotorlab's venv)::

    python3 -m venv /tmp/rossvenv
    /tmp/rossvenv/bin/pip install ross-rotordynamics==2.3.0 "plotly<6"
    /tmp/rossvenv/bin/pip install -e .
    OMP_NUM_THREADS=1 /tmp/rossvenv/bin/python benchmarks/bench_ross.py [--quick]

The rotor: a steel shaft of ``n_el`` elements (1.5 m, 50 mm), two disks, two anisotropic
bearings (1e6 / 8e5 N/m, damped), built in ROSS, saved with ``Rotor.save`` and read by
``rotorlab.rotor.ross_io.read_ross`` (identical matrices). Timings are the best of
3 runs in this process (1 for ROSS's Campbell, which takes seconds, on a fresh ROSS rotor
warmed up at two other speeds: ROSS caches the modes of every speed it has solved, so a
warm-up at the timed speeds would time cache hits); the ratio is ROSS time / rotorlab time
(> 1: rotorlab faster). ``--repeat-campbell N`` gives N Campbell rows per rotor.
Agreement is the largest relative difference of the damped frequencies (Campbell) and of the
complex response (unbalance).
"""

# ruff: noqa: B023  (the timing lambdas are called at once, inside their loop iteration)
from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

import numpy as np


def best(fn, repeat):
    t = []
    out = None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        t.append(time.perf_counter() - t0)
    return min(t), out


def ross_rotor(n_el: int):
    import ross as rs

    steel = rs.Material(name="steel_b", rho=7810, E=211e9, G_s=81.2e9)
    L = 1.5 / n_el
    shaft = [rs.ShaftElement(L, idl=0.0, odl=0.05, material=steel, shear_effects=True,
                             rotary_inertia=True, gyroscopic=True) for _ in range(n_el)]
    disks = [rs.DiskElement(n=n_el // 3, m=32.59, Id=0.178, Ip=0.329),
             rs.DiskElement(n=2 * n_el // 3, m=32.59, Id=0.178, Ip=0.329)]
    bearings = [rs.BearingElement(n=0, kxx=1e6, kyy=8e5, cxx=200, cyy=150),
                rs.BearingElement(n=n_el, kxx=1e6, kyy=8e5, cxx=100, cyy=80)]
    return rs.Rotor(shaft, disks, bearings)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--campbell-only", action="store_true", help="skip the unbalance rows")
    ap.add_argument("--repeat-campbell", type=int, default=1,
                    help="Campbell rows per rotor (each: a fresh ROSS rotor, one ROSS run, "
                         "best of 3 rotorlab runs)")
    args = ap.parse_args(argv)
    import ross  # noqa: F401  (fail early without ROSS)

    from rotorlab.rotor.campbell import campbell
    from rotorlab.rotor.fe import build_fe_model
    from rotorlab.rotor.model import Unbalance
    from rotorlab.rotor.ross_io import read_ross
    from rotorlab.rotor.unbalance import unbalance_response

    repeat = 1 if args.quick else 3
    rows = []
    for n_el in ((12,) if args.quick else (12, 30)):
        rr = ross_rotor(n_el)
        with tempfile.TemporaryDirectory() as tmp:
            p = Path(tmp) / "rotor.toml"
            rr.save(str(p))
            model = build_fe_model(read_ross(p))
        n_speeds = 21
        speeds = np.linspace(0.0, 2 * np.pi * 60.0, n_speeds)
        nf = 6
        warm = np.array([1.0, 2.0])  # rad/s, not among the timed speeds: ROSS caches the
        campbell(model, warm / (2 * np.pi), n_whirls=nf)  # modes of every speed it solved
        for _ in range(args.repeat_campbell):  # ROSS and rotorlab alternate (same load)
            rr = ross_rotor(n_el)  # a fresh ROSS rotor: its per-speed mode cache is empty
            rr.run_campbell(warm, frequencies=nf)  # ROSS's first call (imports, numba)
            t_ross, camp = best(lambda: rr.run_campbell(speeds, frequencies=nf), 1)
            t_ours, res = best(lambda: campbell(model, speeds / (2 * np.pi), n_whirls=nf),
                               repeat)
            f = res.data["freq_hz"].values
            wd = np.asarray(camp.wd) / (2 * np.pi)
            err = max(np.min(np.abs(wd[k] - f[k, m])) / f[k, m]
                      for k in range(n_speeds) for m in range(nf) if f[k, m] > 1.0)
            rows.append(("campbell", n_el, model.n_dof, n_speeds, t_ross, t_ours, err))
        if args.campbell_only:
            continue

        us = np.linspace(2 * np.pi * 1.0, 2 * np.pi * 150.0, 301 if not args.quick else 101)
        n1, n2 = n_el // 3, 2 * n_el // 3
        ubs = [Unbalance(f"n{n1}", 1e-3, 0.3), Unbalance(f"n{n2}", 5e-4, 0.0)]
        t_ross, ur = best(lambda: rr.run_unbalance_response([n1, n2], [1e-3, 5e-4], [0.3, 0.0],
                                                            frequency=us), repeat)
        t_ours, uo = best(lambda: unbalance_response(model, us / (2 * np.pi), ubs,
                                                     stations=[f"n{i}" for i in range(n_el + 1)]),
                          repeat)
        x = np.asarray(ur.forced_resp)[0::6][: n_el + 1].T
        err = np.max(np.abs(uo.data["X_u"].values - x)) / np.max(np.abs(x))
        rows.append(("unbalance", n_el, model.n_dof, len(us), t_ross, t_ours, err))
    print(f"{'analysis':10s} {'n_el':>5s} {'n_dof':>6s} {'points':>7s} {'ROSS s':>9s} "
          f"{'rotorlab s':>11s} {'ratio':>7s} {'max rel diff':>13s}")
    for a, n_el, nd, npts, tr, to, e in rows:
        print(f"{a:10s} {n_el:5d} {nd:6d} {npts:7d} {tr:9.3f} {to:11.4f} {tr / to:7.1f} {e:13.2e}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
