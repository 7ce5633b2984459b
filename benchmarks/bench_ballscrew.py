"""Benchmark: the compiled LPV simulation of the ball screw drive vs scipy ``solve_ivp``.

Run: ``OMP_NUM_THREADS=1 python benchmarks/bench_ballscrew.py``. The closed loop (cascade P-PI
on the position-dependent plant, carriage moving 0.02 -> 0.62 m with a 7th-order profile and a
30 Hz force) is simulated by :func:`rotorlab.machining.ballscrew.simulate.simulate_lpv`
(numba fixed-step RK4, compiled before timing) and by ``solve_ivp`` (LSODA and DOP853,
rtol 1e-9) on the same interpolated state-space tables; prints wall times, ratios measured in
the same run, and the largest difference of the carriage position.
"""

from __future__ import annotations

import time

import numpy as np
from scipy.integrate import solve_ivp

from rotorlab.machining.ballscrew.control import design_ppi
from rotorlab.machining.ballscrew.simulate import lpv_tables, reference_smooth7, simulate_lpv
from rotorlab.machining.ballscrew.spec import BallScrewControlSpec, BallScrewSpec


def main(duration: float = 1.0) -> None:
    spec, cspec = BallScrewSpec(), BallScrewControlSpec()
    ppi = design_ppi(cspec)
    pos = np.linspace(0.02, 0.92, 10)
    tab = lpv_tables(spec, lambda _p: ppi, pos, 25.0)

    def inputs(t):
        t = np.atleast_1d(t)
        ref = 0.02 + 0.6 * reference_smooth7(t, 0.0, 1.0, 0.8 * duration)
        return np.column_stack([ref, np.zeros_like(t), 50 * np.sin(2 * np.pi * 30 * t)])

    x0 = np.zeros(tab.A.shape[1])
    x0[:2] = 0.02
    simulate_lpv(tab, 0.01, inputs, dt=2e-5, record_dt=1e-3)  # compile
    t0 = time.perf_counter()
    t, Y, ok = simulate_lpv(tab, duration, inputs, dt=2e-5, record_dt=1e-3)
    t_ours = time.perf_counter() - t0
    assert ok

    def rhs(tt, x):
        c = np.clip(x[1], pos[0], pos[-1])
        i = min(int(np.searchsorted(pos, c, side="right")) - 1, pos.size - 2)
        w = (c - pos[i]) / (pos[i + 1] - pos[i])
        A = (1 - w) * tab.A[i] + w * tab.A[i + 1]
        B = (1 - w) * tab.B[i] + w * tab.B[i + 1]
        return A @ x + B @ inputs(tt)[0]

    print(f"compiled LPV RK4 (dt 20 us), {duration:g} s simulated: {t_ours:.3f} s")
    for method in ("LSODA", "DOP853"):
        t0 = time.perf_counter()
        sol = solve_ivp(rhs, (0, t[-1]), x0, t_eval=t, rtol=1e-9, atol=1e-12, method=method)
        t_ref = time.perf_counter() - t0
        err = float(np.max(np.abs(Y[:, 1] - sol.y[1])))
        print(f"solve_ivp {method:6s}: {t_ref:.3f} s -> ratio {t_ref / t_ours:.0f}x; "
              f"max position difference {err:.1e} m")


if __name__ == "__main__":
    main()
