"""Benchmark: the compiled time-domain milling simulation vs the same algorithm in plain Python.

Run: ``python benchmarks/bench_milling_sim.py``. The chapter-9 case (one flute, 4 mm, 2125 rpm,
fly-over contact, 20 kHz steps) is integrated by the numba kernel of
:mod:`rotorlab.machining.milling_sim` (compiled before timing) and by the very same Python
functions run by the interpreter (the helpers' ``py_func``), over the same span; prints the
cost per simulated second, their ratio measured in the same run, and the largest difference.
"""

from __future__ import annotations

import math
import time

import numpy as np

import rotorlab.machining.milling_sim as ms
from rotorlab.machining.forces import immersion_angles
from rotorlab.machining.spec import MillingSpec


def _args(spec, speed_rpm, depth_m, duration_s, fs_hz=20000.0, feed=1e-4):
    n_tau = ms.steps_per_tooth(speed_rpm, spec.n_teeth, fs_hz)
    dt = 60.0 / (speed_rpm * spec.n_teeth) / n_tau
    n_steps = int(math.ceil(duration_s / dt))
    phi_st, phi_ex = immersion_angles(spec.radial_immersion, spec.mode)
    tab = ms._angle_table(spec, n_tau, dt, 2 * np.pi * speed_rpm / 60.0, phi_st, phi_ex)
    w = 2 * np.pi * spec.frequency_hz
    return [n_steps, n_tau, int(spec.n_teeth), dt, tab, depth_m, feed, w, spec.damping_ratio,
            spec.modal_mass, w, spec.damping_ratio, spec.modal_mass,
            ms.CONTACTS.index("fly_over"), np.zeros(4), np.zeros((n_steps + 1, 6))]


def main(duration_py: float = 0.05, duration_nb: float = 2.0) -> None:
    spec = MillingSpec()
    ms.simulate_milling(spec, 2125.0, 4e-3, duration_s=0.05)  # compile
    kern = ms._kernel()
    a = _args(spec, 2125.0, 4e-3, duration_nb)
    t0 = time.perf_counter()
    kern(*a)
    c_nb = (time.perf_counter() - t0) / duration_nb
    # the same functions, interpreted
    saved = {n: getattr(ms, n) for n in ("_stage_delayed", "_force", "_rhs")}
    for n, f in saved.items():
        setattr(ms, n, f.py_func)
    try:
        b = _args(spec, 2125.0, 4e-3, duration_py)
        t0 = time.perf_counter()
        ms._integrate(*b)
        c_py = (time.perf_counter() - t0) / duration_py
    finally:
        for n, f in saved.items():
            setattr(ms, n, f)
    c = _args(spec, 2125.0, 4e-3, duration_py)
    kern(*c)
    diff = float(np.max(np.abs(c[-1] - b[-1])[:, :2]))
    print(f"compiled: {c_nb * 1e3:.1f} ms per simulated second ({duration_nb:g} s run)")
    print(f"plain Python (same functions): {c_py:.2f} s per simulated second "
          f"({duration_py:g} s run) -> ratio {c_py / c_nb:.0f}x; max displacement difference "
          f"{diff:.1e} m")


if __name__ == "__main__":
    main()
