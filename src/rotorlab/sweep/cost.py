"""The cost of a sweep before it runs: points x the estimated cost of one point.

:func:`check_sweep` estimates one point of the grid with the analysis's own estimator
(:data:`ESTIMATORS`: analysis target -> function ``config -> Estimate``), multiplies by the
points still to compute and the workers sharing them, and applies the policy of
:mod:`rotorlab.core.budget` (memory refused, hours need ``--yes`` on the CLI). Analyses
without an estimator are not checked here (each point still checks itself).
"""

from __future__ import annotations

import os
from collections.abc import Callable, Mapping
from typing import Any

__all__ = ["ESTIMATORS", "check_sweep"]


def _runup(config: dict[str, Any]):
    from rotorlab.rotor.runup.config import inputs_from_dict
    from rotorlab.rotor.runup.simulate import estimate_runup

    model, runup, bearing, _, ctrl, _ = inputs_from_dict(config)
    n_ch = 2 * len(runup.output_stations or model.stations)
    if ctrl is not None:
        n_ch += len(ctrl.sensors) + len(ctrl.A)
    return estimate_runup(model, runup, n_ch, n_balls=bearing.n_balls if bearing else 0,
                          what="A run-up point", check=False)


def _rub_regime(config: dict[str, Any]):
    from rotorlab.diagnosis.sweep_points import merge_config, steady_inputs
    from rotorlab.rotor.runup.simulate import estimate_runup

    setup, rub, _, spec = steady_inputs(merge_config(config))
    n_ch = 2 * len(spec.output_stations or setup.model.stations) * (2 if rub else 1)
    return estimate_runup(setup.model, spec, n_ch, what="A rub-regime point", check=False)


def _lobes(config: dict[str, Any]):
    from rotorlab.stability.lobes import estimate_cost, validate_sweep_config

    model = validate_sweep_config(config)
    n_speeds = int(config.get("n_speeds", 100))
    return estimate_cost(model, n_speeds * (int(config.get("n_scan", 8)) + 12),
                         config.get("method", "spectral"), config.get("order"),
                         "A lobes point", check=False)


def _modal(config: dict[str, Any]):
    from rotorlab.core import budget
    from rotorlab.rotor.modal import _sweep_inputs

    spec, _, _ = _sweep_inputs(config)
    n_dof = 4 * (sum(s.n_elements for s in spec.shaft) + 1) + 2 * len(spec.bearings)
    return budget.eigen_solves("A modal point", 2 * n_dof, 3,
                               "use fewer shaft elements (n_elements).")


#: Analysis target ("module:function") -> estimator of one point's cost.
ESTIMATORS: dict[str, Callable[[dict], Any]] = {
    "rotorlab.rotor.runup.config:sweep_metrics": _runup,
    "rotorlab.diagnosis.sweep_points:regime_point": _rub_regime,
    "rotorlab.stability.lobes:sweep_metrics": _lobes,
    "rotorlab.rotor.modal:sweep_metrics": _modal,
}


def check_sweep(func, grid, base: Mapping[str, Any] | None, n_todo: int,
                workers: int | None):
    """Estimate and check a sweep of ``n_todo`` points (the costlier of the first and the last
    grid point stands for all).

    Parameters
    ----------
    func : callable or str
        The analysis (a registered name, a ``"module:function"`` path or a function).
    grid : Grid
        The points.
    base : dict, optional
        Base configuration.
    n_todo : int
        Points still to compute.
    workers : int, optional
        Workers sharing them (None: one per core).

    Returns
    -------
    Estimate or None
        None when the analysis has no estimator.

    Raises
    ------
    ParameterError
        If the sweep would exhaust memory, or run for hours without ``--yes`` on the CLI.
    """
    from rotorlab.core import budget
    from rotorlab.sweep.analyses import target_of
    from rotorlab.sweep.grid import apply_overrides, unflatten

    if n_todo <= 0:
        return None
    if isinstance(func, str):
        target = target_of(func)
    else:
        target = f"{getattr(func, '__module__', '')}:{getattr(func, '__name__', '')}"
    est_fn = ESTIMATORS.get(target)
    if est_fn is None:
        return None
    ests = []
    for i in sorted({0, len(grid) - 1}):  # the first and the last point: the grid's corners
        point = grid.point(i)
        config = apply_overrides(base, point) if base is not None else unflatten(point.values)
        ests.append(est_fn(config))
    one = max(ests, key=lambda e: (e.memory_bytes, e.seconds))
    one = budget.Estimate(one.what, one.memory_bytes, max(e.seconds for e in ests), one.counts,
                          one.fix)
    par = workers if workers and workers > 0 else (os.cpu_count() or 1)
    total = one.times(n_todo, parallel=par,
                      what=f"The sweep of {n_todo} points ({par} worker(s))",
                      fix=f"use fewer grid values, or make each point cheaper ({one.fix})")
    return budget.check(total)
