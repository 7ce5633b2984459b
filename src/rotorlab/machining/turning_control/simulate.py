"""Time simulation of the chapter-7 turning cases on the shared cutting simulator.

Glue only: the physics and the compiled loop are :mod:`rotorlab.machining.cutting_sim`.

* structure: the full eq 7.23 structure at the frozen (pass, location) (tool, shaft x and y
  modes), sensor and actuator at the tool (:func:`rotorlab.machining.turning.turning_structure`);
* process: rank-one oblique turning force (``ProcessGeometry.from_model``), feed and depth;
* controller: probe filter + controller, discretised (Tustin) at ``sample_rate_hz``;
* actuator: coil ``v = R i + L di/dt`` with a current amplifier (gain set for the
  ``current_loop_hz`` corner), current and voltage limits, nonlinear force law of eq 7.1
  (which contains the negative stiffness); seeded sensor noise.

:func:`simulate_point` runs one controller at one frozen point (the thesis's Figure 7.10
cases: first and tenth pass at 0.2 m from the right end). :func:`simulate_pass` runs a whole
pass as consecutive segments along the shaft (plant, LPV controller and depth per segment,
the structure state carried over; the controller state restarts each segment, which the
slowly varying LPV interpolation makes a small perturbation).
"""

from __future__ import annotations

import numpy as np

from rotorlab.machining.turning_control.spec import TurningControlSpec

__all__ = ["simulate_point", "simulate_pass", "actuator_loop", "sampled_controller"]


def actuator_loop(spec: TurningControlSpec, mode: str | None = None):
    """The simulator's :class:`ActuatorLoop` for the Table 7.1 actuator with R, L and limits."""
    from rotorlab.machining.cutting_sim import ActuatorLoop

    act = spec.actuator.actuator()
    gain = max(2 * np.pi * spec.actuator.current_loop_hz * act.inductance - act.resistance, act.resistance)
    return ActuatorLoop(act, mode=mode or spec.simulation.actuator_mode, current_limit=spec.actuator.current_limit,
                        voltage_limit=spec.actuator.voltage_limit, amplifier_gain=gain)


def sampled_controller(spec: TurningControlSpec, K_si):
    """Probe filter + controller (m -> N), Tustin-discretised at the sample rate."""
    import control
    from rotorlab.machining.cutting_sim import SampledController

    ws = 2 * np.pi * spec.sensor.bandwidth_hz
    Fs = control.ss([[-ws]], [[ws]], [[1.0]], [[0.0]])
    L = control.series(Fs, K_si)
    return SampledController.from_continuous(np.asarray(L.A), np.asarray(L.B), np.asarray(L.C), np.asarray(L.D),
                                             1.0 / spec.simulation.sample_rate_hz, method="bilinear")


def _plant_geom(spec, pass_number, location):
    from rotorlab.machining.cutting_sim import CuttingPlant, ProcessGeometry
    from rotorlab.machining.turning_control.verify import engine_model

    m = engine_model(spec, pass_number, location, None)
    return CuttingPlant.from_structure(m.structure), ProcessGeometry.from_model(m, spec.speed_rpm)


def simulate_point(spec: TurningControlSpec, controller, pass_number: float, location: float,
                   depth: float | None = None, n_revs: int = 200):
    """One controller (or None: open loop) at one frozen point.

    Returns
    -------
    rotorlab.machining.cutting_sim.CuttingSimResult
    """
    from rotorlab.machining.cutting_sim import simulate_cutting

    plant, geom = _plant_geom(spec, pass_number, location)
    sim = spec.simulation
    kw = {}
    if controller is not None:
        kw = {"controller": sampled_controller(spec, controller.at_si(pass_number, location)),
              "actuator": actuator_loop(spec)}
    return simulate_cutting(plant, geom, spec.speed_rpm, spec.design_depth if depth is None else depth,
                            spec.feed, n_revs=int(n_revs), noise_std=spec.sensor.noise_std if controller else 0.0,
                            seed=sim.seed, steps_per_rev=sim.steps_per_rev, record_every=sim.record_every, **kw)


def simulate_pass(spec: TurningControlSpec, controller, pass_number: float, n_segments: int = 20,
                  n_revs: int | None = None) -> dict:
    """A pass along the shaft in ``n_segments`` frozen segments (tool toward the chuck).

    The depth is the design depth where the step still has stock for this pass and zero
    elsewhere (the last step of the thesis's shaft is not turned).

    Returns
    -------
    dict
        ``segments``: per segment ``location_m``, ``depth_m`` and the simulator summary;
        ``diverged`` (bool), ``peak_force_n``, ``peak_current_a``, ``peak_voltage_v``,
        ``wall_time_s``.
    """
    import time

    from rotorlab.machining.cutting_sim import simulate_cutting

    t0 = time.perf_counter()
    L = float(sum(spec.shaft.step_lengths))
    edges = np.concatenate([[0.0], np.cumsum(spec.shaft.step_lengths)])
    stock = spec.stock_per_pass()
    cut = [i for i, st in enumerate(stock) if st > 0]
    x_end = float(edges[max(cut) + 1]) if cut else 0.0
    start = min(spec.simulation.start_location or x_end, L)
    rev_total = int(n_revs or round((start - 0.02 * L) / spec.feed))
    xs = np.linspace(start, 0.02 * L, n_segments + 1)
    revs = np.diff(np.linspace(0, rev_total, n_segments + 1).round().astype(int))
    sim = spec.simulation
    x0 = None
    out = {"segments": [], "diverged": False}
    peaks = {"f_act_n": 0.0, "current_a": 0.0, "voltage_v": 0.0}
    for a, b, nr in zip(xs[:-1], xs[1:], revs, strict=True):
        xm = 0.5 * (a + b)
        i = int(np.clip(np.searchsorted(edges, xm, side="right") - 1, 0, len(stock) - 1))
        depth = min(spec.design_depth, stock[i])
        plant, geom = _plant_geom(spec, pass_number, xm)
        kw = {}
        if controller is not None:
            kw = {"controller": sampled_controller(spec, controller.at_si(pass_number, xm)),
                  "actuator": actuator_loop(spec)}
        res = simulate_cutting(plant, geom, spec.speed_rpm, max(depth, 0.0), spec.feed, n_revs=max(int(nr), 1),
                               noise_std=spec.sensor.noise_std if controller else 0.0, seed=sim.seed,
                               steps_per_rev=sim.steps_per_rev, record_every=sim.record_every * 10, x0=x0, **kw)
        sm = res.summary()
        out["segments"].append({"location_m": float(xm), "depth_m": float(depth), "n_revs": int(nr),
                                "diverged": bool(sm.get("diverged")), "chatter": sm.get("chatter")})
        for k in peaks:
            if k in res.data:
                peaks[k] = max(peaks[k], float(np.nanmax(np.abs(res.data[k].values))))
        if sm.get("diverged"):
            out["diverged"] = True
            break
        x0 = getattr(res, "final_state", None)
    out.update({"peak_force_n": peaks["f_act_n"], "peak_current_a": peaks["current_a"],
                "peak_voltage_v": peaks["voltage_v"], "wall_time_s": time.perf_counter() - t0,
                "n_revs": int(sum(s["n_revs"] for s in out["segments"]))})
    return out
