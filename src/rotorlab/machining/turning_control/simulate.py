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
pass in one run with the tool moving along the shaft: plant, LPV controller and width of cut
scheduled on the tool location.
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


def simulate_pass(spec: TurningControlSpec, controller, pass_number: float, n_grid: int = 41,
                  n_revs: int | None = None, record_every: int | None = None):
    """A whole pass along the shaft in one run: tool moving toward the chuck at ``feed`` per rev.

    The plant (structure at each tool location), the controller (LPV: the interpolated
    controller at each location; fixed ones unscheduled) and the width of cut (the design
    depth where the step still has stock for this pass, zero on the unturned last step) are
    tables on ``n_grid`` tool locations, interpolated by the simulator as the tool moves
    (``schedule_fn``: location versus time).

    Parameters
    ----------
    spec : TurningControlSpec
    controller : TurningController or None
    pass_number : float
        Pass in progress.
    n_grid : int
        Locations of the schedule tables.
    n_revs : int, optional
        Revolutions (default: the whole traverse from the start location to 2 % of the length).
    record_every : int, optional
        Decimation of the records (default ``simulation.record_every x 20``).

    Returns
    -------
    rotorlab.machining.cutting_sim.CuttingSimResult
    """
    from rotorlab.machining.cutting_sim import CuttingPlant, SampledController, simulate_cutting

    L = float(sum(spec.shaft.step_lengths))
    edges = np.concatenate([[0.0], np.cumsum(spec.shaft.step_lengths)])
    stock = np.asarray(spec.stock_per_pass())
    cut = np.nonzero(stock > 0)[0]
    x_end = float(edges[cut.max() + 1]) if cut.size else 0.0
    start = float(spec.simulation.start_location if spec.simulation.start_location is not None else x_end)
    stop = 0.02 * L
    if start <= stop:
        from rotorlab.core.errors import ParameterError, message

        raise ParameterError(message("The pass start location", f"beyond {stop:g} m from the chuck", start,
                                     "give simulation.start_location on the shaft."))
    grid = np.linspace(stop, start, int(n_grid))
    plants, geom = [], None
    for x in grid:
        pl, g = _plant_geom(spec, pass_number, float(x))
        plants.append(pl)
        geom = geom or g
    plant = CuttingPlant.stack(plants, grid)
    idx = np.clip(np.searchsorted(edges, grid, side="right") - 1, 0, stock.size - 1)
    scale = np.minimum(stock[idx] / spec.design_depth, 1.0)
    rev_s = 60.0 / spec.speed_rpm
    nr = int(n_revs or round((start - stop) / spec.feed))
    v = spec.feed / rev_s                                          # tool speed (m/s)

    def s_of_t(t):
        return np.clip(start - v * np.asarray(t, float), stop, start)

    kw = {}
    if controller is not None:
        if controller.scheduled:
            ctrl = SampledController.stack([sampled_controller(spec, controller.at_si(pass_number, float(x)))
                                            for x in grid], grid)
        else:
            ctrl = sampled_controller(spec, controller.at_si(pass_number, spec.nominal_location))
        kw = {"controller": ctrl, "actuator": actuator_loop(spec)}
    sim = spec.simulation
    return simulate_cutting(plant, geom, spec.speed_rpm, spec.design_depth, spec.feed, n_revs=nr,
                            noise_std=spec.sensor.noise_std if controller is not None else 0.0, seed=sim.seed,
                            steps_per_rev=sim.steps_per_rev,
                            record_every=record_every or sim.record_every * 20, schedule_fn=s_of_t,
                            depth_scale=scale, **kw)
