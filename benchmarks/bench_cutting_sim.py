"""Benchmark: the shared cutting simulator (compiled) vs the plain-Python loop of the same model.

Run: ``OMP_NUM_THREADS=1 python benchmarks/bench_cutting_sim.py [--quick]``. Two cases of the
issues' speed goals, each timed end to end through :func:`simulate_cutting` (set-up, exact
discretisation, chunked kernel, result) after a warm-up that compiles/loads the kernel, and per
simulated second against :func:`reference_simulate` (the same model as a Python/numpy loop) on a
shorter span in the same process:

(a) issue 14 - one turning pass along the stepped shaft (TurningSpec, pass 0): 600 rpm,
    100 um/rev, 5000 revolutions (500 s), tool + shaft x/y modes (6 states) scheduled on the tool
    location (21 grid points, updated once per revolution), a 4-state discrete controller
    (velocity feedback through a band-pass, Tustin) at the step rate, the Table 7.1 actuator in
    voltage mode (assumed coil R = 2 ohm, L = 10 mH; 3 A, 100 V limits), sensor noise, fly-over
    contact; goal <= 10 s.
(b) issue 15 - 2 s of stationary-bar boring (BoringSpec, 6 states) at 600 rpm with a fractional
    PD^0.5 (Grunwald-Letnikov, memory 0.5 s = 5000 samples at 10 kHz) and the Table 8.1
    actuator in current mode; goal <= 2 s.
"""

from __future__ import annotations

import sys
import time

import numpy as np
from threadpoolctl import threadpool_limits

from rotorlab.control.actuator import actuator_preset
from rotorlab.machining.cutting_sim import (
    ActuatorLoop,
    CuttingPlant,
    FractionalTerm,
    ProcessGeometry,
    SampledController,
    reference_simulate,
    simulate_cutting,
)


def turning_case(steps_per_rev: int = 300):
    """Arguments of case (a)."""
    from scipy.linalg import matrix_balance
    from scipy.signal import tf2ss

    from rotorlab.machining.spec import TurningSpec
    from rotorlab.machining.turning import turning_model, turning_structure

    spec = TurningSpec()
    grid = np.linspace(0.02, 0.48, 21)
    plants = [CuttingPlant.from_structure(turning_structure(spec.replace(tool_location=float(x))),
                                          velocity_sensors=True) for x in grid]
    plant = CuttingPlant.stack(plants, grid)
    geom = ProcessGeometry.from_model(turning_model(spec), 600.0, contact="fly_over")
    # velocity feedback -kd v through a band-pass (50-1000 Hz, two 2nd-order sections)
    w1, w2, kd = 2 * np.pi * 50.0, 2 * np.pi * 1000.0, 200.0
    num = np.polymul([1.0, 0.0, 0.0], [w2 ** 2])
    den = np.polymul([1.0, 2 * 0.7 * w1, w1 ** 2], [1.0, 2 * 0.7 * w2, w2 ** 2])
    A, B, C, D = tf2ss(-kd * num, den)
    A, (sc, _) = matrix_balance(A, permute=False, separate=True)  # companion form is badly scaled
    B, C = B / sc[:, None], C * sc[None, :]
    Ts = 0.1 / steps_per_rev
    ctrl = SampledController.from_continuous(A, np.hstack([np.zeros_like(B), B]), C, np.hstack([[[0.0]], D]), Ts)
    act = ActuatorLoop(actuator_preset("table_7_1", resistance=2.0, inductance=0.01), mode="voltage",
                       current_limit=3.0, voltage_limit=100.0)
    feed = 1e-4
    kw = dict(controller=ctrl, actuator=act, noise_std=[1e-7, 1e-4], seed=0, steps_per_rev=steps_per_rev,
              schedule_fn=lambda t: 0.48 - feed * t / 0.1)
    return (plant, geom, 600.0, 1e-4, feed), kw


def boring_case():
    """Arguments of case (b)."""
    from rotorlab.machining.boring import boring_model
    from rotorlab.machining.spec import BoringSpec

    model = boring_model(BoringSpec())
    plant = CuttingPlant.from_structure(model.structure)
    geom = ProcessGeometry.from_model(model, 600.0, contact="fly_over")
    Ts = 1e-4
    ctrl = SampledController.static([[-2e5]], Ts, fractional=FractionalTerm(-2e3, 0.5, 5000))
    act = ActuatorLoop(actuator_preset("table_8_1"), mode="current", current_limit=3.0)
    kw = dict(controller=ctrl, actuator=act, noise_std=1e-7, seed=0, steps_per_rev=1000)
    return (plant, geom, 600.0, 6e-4, 2e-5), kw


def _time(fn):
    t0 = time.perf_counter()
    out = fn()
    return time.perf_counter() - t0, out


def run(name, args, kw, n_revs_full, n_revs_py, goal_s):
    simulate_cutting(*args, n_revs=2, **kw)  # compile / load the kernel
    t_nb, res = _time(lambda: simulate_cutting(*args, n_revs=n_revs_full, **kw))
    T = 60.0 / args[2]
    t_py, _ = _time(lambda: reference_simulate(*args, n_revs=n_revs_py, **kw))
    t_nb_short, _ = _time(lambda: simulate_cutting(*args, n_revs=n_revs_py, **kw))
    c_nb, c_py = t_nb / (n_revs_full * T), t_py / (n_revs_py * T)
    s = res.summary()
    print(f"{name}: {n_revs_full} rev ({n_revs_full * T:g} s simulated, {res.data.attrs['steps_per_rev']} "
          f"steps/rev) in {t_nb:.2f} s (goal <= {goal_s:g} s) -> {c_nb * 1e3:.2f} ms per simulated s")
    print(f"   plain-Python loop, {n_revs_py} rev: {t_py:.2f} s -> {c_py:.2f} s per simulated s; "
          f"ratio {c_py / c_nb:.0f}x (compiled on the same short span: {t_nb_short:.3f} s)")
    import resource

    rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    print(f"   summary: diverged={s['diverged']}, peak force {s['peak_force_n']:.1f} N, peak current "
          f"{s['peak_current_a']:.3f} A, peak voltage {s['peak_voltage_v']:.2f} V, saturation "
          f"{s['saturation_fraction']:.3f}, records {res.data.sizes['time_s']}, revs {res.data.sizes['rev']}; "
          f"peak RSS of the process so far {rss:.0f} MB")


def main(quick: bool = False) -> None:
    with threadpool_limits(1):
        for n in (300, 600):
            args, kw = turning_case(n)
            run(f"(a) turning pass, {n} steps/rev", args, kw, 500 if quick else 5000, 10, 10.0)
        args, kw = boring_case()
        run("(b) boring, fractional PD", args, kw, 2 if quick else 20, 5, 2.0)


if __name__ == "__main__":
    main("--quick" in sys.argv)
