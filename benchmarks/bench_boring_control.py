"""Benchmark: the chapter-8 boring simulations with the designed controllers (issue 15).

Run: ``OMP_NUM_THREADS=1 python benchmarks/bench_boring_control.py``. Times, end to end through
:func:`rotorlab.machining.boring_control.simulate.simulate_boring` (shared cutting simulator:
set-up, exact discretisation, compiled kernel, result), 2 s of stationary-bar boring at 600 rpm,
0.6 mm, 20 um/rev, controller at 10 kHz, 2000 steps per revolution (40 000 steps), Table 8.1
actuator in current mode, with

* PD (baseline in the same process: no fractional memory),
* PD^lambda with lambda = 0.54 (the optimised design's order) and lambda = 0.2, each with the
  GL short memory of :func:`rotorlab.control.fractional.gl_memory_highpassed` (force error
  <= 0.5 N),

after one warm-up run of each (numba compilation / cache load). Prints seconds per run, the GL
memory and the ratio to the PD baseline; the issue's goal is <= 2 s for the fractional run.
"""

from __future__ import annotations

import time

from threadpoolctl import threadpool_limits

from rotorlab.machining.boring_control.plant import Controller
from rotorlab.machining.boring_control.simulate import gl_memory, simulate_boring
from rotorlab.machining.spec import BoringSpec


def _time(ctrl, n=3):
    kw = dict(speed_rpm=600.0, depth=6e-4, feed=2e-5, duration_s=2.0)
    simulate_boring(BoringSpec(), ctrl, **kw)            # warm-up
    best = float("inf")
    for _ in range(n):
        t0 = time.perf_counter()
        r = simulate_boring(BoringSpec(), ctrl, **kw)
        best = min(best, time.perf_counter() - t0)
    return best, r.summary()["peak_force_n"]


def main():
    cases = {"PD (baseline)": Controller("pd", 4.2e4, 3.4e4),
             "PD^0.54": Controller("fopd", 8.1e4, 1.0e6, 0.54),
             "PD^0.2": Controller("fopd", 4.2e4, 1.2e7, 0.2)}
    with threadpool_limits(1):
        base = None
        for name, c in cases.items():
            t, peak = _time(c)
            base = t if base is None else base
            mem = gl_memory(c, 1e-4, 0.5, 1e-5) if c.kind == "fopd" else 0
            print(f"{name:14s} 2 s simulated in {t:.3f} s (memory {mem} samples, peak force {peak:.0f} N), "
                  f"{t / base:.1f} x the PD run; goal <= 2 s: {'met' if t <= 2.0 else 'NOT met'}")


if __name__ == "__main__":
    main()
