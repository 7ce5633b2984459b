"""Benchmark: the compiled milling kernel vs a plain list-based Python loop; the 240-point data set.

Run: ``python benchmarks/bench_milling_sim.py`` (``--quick`` for a short run).

1. The chapter-9 case (one flute, 4 mm, 2125 rpm, fly-over contact, 600 steps per tooth) is
   integrated by the numba kernel of :mod:`rotorlab.machining.milling_sim` (compiled before
   timing) and by :func:`plain_python`, an independent plain-Python implementation of the same
   scheme (RK4 on the angle grid, linear interpolation of the delayed surface at the half steps,
   the fly-over recursion) written with Python lists and floats -- the honest interpreted
   baseline, not the compiled code run under the interpreter. Both run in this process; the
   ratio and the largest displacement difference are printed.
2. The thesis's 12 x 20 = 240-point data set (2 s fly-over simulations, signal-class labels,
   features, STFT and tool-locus images at 20 dB) on 2 threads, wall time; the Floquet labels
   (linear type, recorded next to the signal class) timed separately.

The machine load average is printed: the project machine is shared, so wall times there are
upper bounds.
"""

from __future__ import annotations

import math
import os
import sys
import time

import numpy as np

import rotorlab.machining.milling_sim as ms
from rotorlab.machining.forces import immersion_angles
from rotorlab.machining.spec import MillingSpec


def plain_python(spec: MillingSpec, speed_rpm: float, depth_m: float, duration_s: float,
                 feed: float = 1e-4, fs_hz: float = 20000.0) -> list[float]:
    """Fly-over milling by RK4 with lists (the scheme of the kernel); returns x at every step (m)."""
    nt = int(spec.n_teeth)
    n_tau = ms.steps_per_tooth(speed_rpm, nt, fs_hz)
    dt = 60.0 / (speed_rpm * nt) / n_tau
    n_steps = int(math.ceil(duration_s / dt))
    phi_st, phi_ex = immersion_angles(spec.radial_immersion, spec.mode)
    n_half = 2 * nt * n_tau
    sn, cs, cut, fxd, fyd = [], [], [], [], []
    for h in range(n_half):
        p = (2 * math.pi * h / n_half) % (2 * math.pi)
        sn.append(math.sin(p))
        cs.append(math.cos(p))
        cut.append(phi_st < p < phi_ex)
        fxd.append(spec.kt * math.cos(p) + spec.kn * math.sin(p))
        fyd.append(-spec.kt * math.sin(p) + spec.kn * math.cos(p))
    w = 2 * math.pi * spec.frequency_hz
    z, m = spec.damping_ratio, spec.modal_mass
    xs, ys = [0.0] * (n_steps + 1), [0.0] * (n_steps + 1)
    surf = [[0.0] * nt for _ in range(n_steps + 1)]

    def delayed(k, frac):
        ka = k - n_tau
        kb = ka if frac == 0.0 else ka + 1
        out = []
        for j in range(nt):
            jp = (j - 1) % nt
            sa = surf[ka][jp] if ka >= 0 else 0.0
            sb = surf[kb][jp] if kb >= 0 else 0.0
            out.append((1 - frac) * sa + frac * sb)
        return out

    def force(h2, x, y, sd):
        fx = fy = 0.0
        for j in range(nt):
            hi = (h2 - 2 * j * n_tau) % n_half
            if not cut[hi]:
                continue
            h = feed * sn[hi] - (x * sn[hi] + y * cs[hi]) - sd[j]
            if h > 0.0:
                fx += depth_m * fxd[hi] * h
                fy += depth_m * fyd[hi] * h
        return fx, fy

    def rhs(s, f):
        return [s[2], s[3], f[0] / m - 2 * z * w * s[2] - w * w * s[0], f[1] / m - 2 * z * w * s[3] - w * w * s[1]]

    s = [0.0, 0.0, 0.0, 0.0]
    for k in range(n_steps + 1):
        for j in range(nt):
            hi = (2 * k - 2 * j * n_tau) % n_half
            prev = surf[k - n_tau][(j - 1) % nt] if k >= n_tau else 0.0
            surf[k][j] = max(prev - feed * sn[hi], -(s[0] * sn[hi] + s[1] * cs[hi]))
        if k == n_steps:
            break
        k1 = rhs(s, force(2 * k, s[0], s[1], delayed(k, 0.0)))
        sd = delayed(k, 0.5)
        t2 = [a + 0.5 * dt * b for a, b in zip(s, k1, strict=True)]
        k2 = rhs(t2, force(2 * k + 1, t2[0], t2[1], sd))
        t3 = [a + 0.5 * dt * b for a, b in zip(s, k2, strict=True)]
        k3 = rhs(t3, force(2 * k + 1, t3[0], t3[1], sd))
        t4 = [a + dt * b for a, b in zip(s, k3, strict=True)]
        k4 = rhs(t4, force(2 * k + 2, t4[0], t4[1], delayed(k, 1.0)))
        s = [a + dt / 6 * (b + 2 * c + 2 * d + e) for a, b, c, d, e in zip(s, k1, k2, k3, k4, strict=True)]
        xs[k + 1], ys[k + 1] = s[0], s[1]
    return xs


def kernel_vs_python(duration_py: float, duration_nb: float) -> None:
    spec = MillingSpec()
    ms.simulate_milling(spec, 2125.0, 4e-3, duration_s=0.05)  # compile
    t_nb, p_nb = [], []
    for _ in range(5):
        run = ms.MillingRun(spec, 2125.0, duration_nb)
        t0, c0 = time.perf_counter(), time.process_time()
        run.advance(duration_nb, 2125.0, 4e-3)
        t_nb.append(time.perf_counter() - t0)
        p_nb.append(time.process_time() - c0)
    c_nb = min(t_nb) / duration_nb
    t0, c0 = time.perf_counter(), time.process_time()
    xp = plain_python(spec, 2125.0, 4e-3, duration_py)
    c_py = (time.perf_counter() - t0) / duration_py
    p_py = (time.process_time() - c0) / duration_py
    ref = ms.simulate_milling(spec, 2125.0, 4e-3, duration_s=duration_py).data["x"].values
    n = min(len(xp), ref.size)
    diff = float(np.max(np.abs(np.asarray(xp[:n]) - ref[:n])))
    print(f"compiled kernel: {c_nb * 1e3:.2f} ms wall / {min(p_nb) / duration_nb * 1e3:.2f} ms CPU per simulated "
          f"second (best of 5, {duration_nb:g} s runs)")
    print(f"plain list-based Python, same scheme: {c_py:.2f} s wall / {p_py:.2f} s CPU per simulated second "
          f"({duration_py:g} s run)")
    print(f"  -> ratio {c_py / c_nb:.0f}x wall, {p_py / (min(p_nb) / duration_nb):.0f}x CPU; max |x| difference "
          f"{diff:.1e} m over {n} steps")


def dataset(quick: bool) -> None:
    from rotorlab.machining.milling_sim import LABELS, floquet_label
    from rotorlab.ml.chatter_dataset import THESIS_DEPTHS_M, THESIS_SPEEDS_RPM, simulate_dataset

    d, s = (THESIS_DEPTHS_M[::3], THESIS_SPEEDS_RPM[::4]) if quick else (THESIS_DEPTHS_M, THESIS_SPEEDS_RPM)
    simulate_dataset(d[:1], s[:1], workers=1, floquet=False)  # warm up
    c0, t0 = time.process_time(), time.perf_counter()
    ds = simulate_dataset(d, s, workers=2, images=True, floquet=False, size=32)
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    print(f"data set {ds.sizes['point']} points (2 s simulations at 20 kHz, labels, features, STFT + locus 32x32 "
          f"images, 20 dB), 2 threads: {wall:.2f} s wall, {cpu:.2f} CPU-s")
    c0, t0 = time.process_time(), time.perf_counter()
    d10 = simulate_dataset(d, s, workers=2, images=True, floquet=False, size=32, sim_fs_hz=10000.0)
    agree = float(np.mean(d10["label"].values == ds["label"].values))
    print(f"  the same at 10 kHz integration: {time.perf_counter() - t0:.2f} s wall, {time.process_time() - c0:.2f} "
          f"CPU-s; signal classes equal to the 20 kHz ones for {100 * agree:.1f} % of the points")
    t0 = time.perf_counter()
    spec = MillingSpec()
    for sp, dp in zip(ds["speed_rpm"].values, ds["depth_m"].values, strict=True):
        LABELS.index(floquet_label(spec, float(sp), float(dp))["label"])
    print(f"  Floquet labels (floquet_label, one thread): {time.perf_counter() - t0:.2f} s wall")


def main() -> None:
    quick = "--quick" in sys.argv
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    print(f"load average (1 min): {load:.1f} on {os.cpu_count()} cores")
    kernel_vs_python(0.05 if quick else 0.2, 2.0)
    dataset(quick)


if __name__ == "__main__":
    main()
