"""Benchmark: one full chapter-7 turning pass with the LPV controller (issue 14).

Run: ``OMP_NUM_THREADS=1 python benchmarks/bench_turning_pass.py [--quick]``.

The pass of :func:`rotorlab.machining.turning_control.simulate.simulate_pass`: 600 rpm,
100 um/rev, the tool moving from the end of the turned steps (0.4 m) to 0.01 m from the chuck
(3900 revolutions, 390 s of cutting), plant and width of cut scheduled on 41 tool locations,
the polytopic LPV controller (interpolated at each location, Tustin at 20 kHz) and the Table
7.1 actuator in voltage mode, probe noise. Printed: the wall time of the whole pass (set-up,
discretisation of the 41 plants and controllers, compiled kernel, result), its ratio to the
cutting time, and the ratio against the same simulator on the plain-Python reference loop
timed on a short span in the same process (``reference_simulate``), extrapolated per
simulated second.
"""

from __future__ import annotations

import sys
import time

from threadpoolctl import threadpool_limits


def main(quick: bool = False) -> None:
    from rotorlab.machining.turning_control import design, plant
    from rotorlab.machining.turning_control.simulate import simulate_pass
    from rotorlab.machining.turning_control.spec import TurningControlSpec

    spec = TurningControlSpec()
    lp = plant.lpv_plant(spec)
    lpv = design.lpv_hinf(spec, lp)
    simulate_pass(spec, lpv, 10.0, n_revs=5)                      # warm-up: compile/load the kernel
    n_revs = 400 if quick else None
    t0 = time.perf_counter()
    res = simulate_pass(spec, lpv, 10.0, n_revs=n_revs)
    wall = time.perf_counter() - t0
    sm = res.summary()
    cut_s = sm["simulated_s"]
    print(f"pass: {cut_s / spec.delay_s:.0f} revolutions ({cut_s:.0f} s of cutting), "
          f"{spec.simulation.steps_per_rev} steps/rev: {wall:.2f} s wall "
          f"({cut_s / wall:.1f}x faster than real time); diverged={sm['diverged']}, "
          f"peak force {sm['peak_force_n']:.1f} N, peak current {sm['peak_current_a']:.2f} A, "
          f"peak voltage {sm['peak_voltage_v']:.0f} V")
    # baseline: the plain-Python loop of the same simulator on a few revolutions
    try:
        import rotorlab.machining.turning_control.simulate as S
        from rotorlab.machining.cutting_sim import reference_simulate  # noqa: F401

        spec_b = spec.replace(simulation=spec.simulation.replace(steps_per_rev=2000))
        n_ref = 2
        t1 = time.perf_counter()
        _reference_pass(S, spec_b, lpv, n_ref)
        ref = (time.perf_counter() - t1) / (n_ref * spec.delay_s)
        print(f"plain-Python reference loop: {ref:.1f} s per simulated second; compiled pass "
              f"{wall / cut_s:.4f} s per simulated second -> ratio {ref / (wall / cut_s):.0f}x")
    except Exception as exc:  # noqa: BLE001 - the baseline is informative only
        print(f"(reference loop not run: {exc})")


def _reference_pass(S, spec, lpv, n_revs):
    """The same scheduled pass through ``reference_simulate`` (Python loop)."""
    import numpy as np

    from rotorlab.machining.cutting_sim import CuttingPlant, SampledController, reference_simulate

    grid = np.linspace(0.01, 0.4, 41)
    plants, geom = [], None
    for x in grid:
        pl, g = S._plant_geom(spec, 10.0, float(x))
        plants.append(pl)
        geom = geom or g
    ctrl = SampledController.stack([S.sampled_controller(spec, lpv.at_si(10.0, float(x))) for x in grid], grid)
    v = spec.feed * spec.speed_rpm / 60.0
    reference_simulate(CuttingPlant.stack(plants, grid), geom, spec.speed_rpm, spec.design_depth, spec.feed,
                       n_revs=n_revs, controller=ctrl, actuator=S.actuator_loop(spec), noise_std=2e-7, seed=0,
                       steps_per_rev=spec.simulation.steps_per_rev, schedule_fn=lambda t: 0.4 - v * np.asarray(t))


if __name__ == "__main__":
    with threadpool_limits(1):
        main(quick="--quick" in sys.argv)
