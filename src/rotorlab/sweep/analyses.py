"""Registry of named sweepable analyses, resolved lazily by dotted import path.

A sweepable analysis is a function ``f(config: dict) -> dict[str, float | ndarray]``: it
takes a nested configuration (the base TOML with one point's overrides applied) and returns
named metrics (scalars or fixed-shape arrays). It must be importable by name so that worker
processes can load it. The registry maps short names to ``"module:function"`` paths; the
module is imported only when the analysis is used, so an analysis whose module is missing
(an optional part not installed) only fails when it is asked for, with a clear message.
Each metric's unit (the ``units`` attribute of the merged sweep dataset) comes from the
function's ``metric_units`` attribute, :data:`METRIC_UNITS` or the name's unit suffix
(:func:`metric_unit`).

Two analytic analyses are built in for tests and benchmarks:

``demo.oscillator``
    Steady-state response of a damped single-degree-of-freedom oscillator to a harmonic
    force (amplitude, phase, dynamic amplification and one sampled period).
``demo.numba``
    Compiles a new numba function in the worker (:mod:`rotorlab.sweep.numba_probe`).
``demo.sleep``
    Sleeps for a given time and returns ``x**2``; can log each call to a directory (used
    to count computations in resume tests).

Examples
--------
>>> f = resolve("demo.oscillator")
>>> m = f({"oscillator": {"frequency": "0 Hz", "stiffness": 1e4, "force": 2.0}})
>>> float(m["amplitude_m"])  # static deflection F/k
0.0002
"""

from __future__ import annotations

import difflib
import importlib
import json
import math
import os
import time
import uuid
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

import numpy as np

from rotorlab.core.errors import ParameterError, message

#: Short name -> "module:function".
ANALYSES: dict[str, str] = {
    "runup": "rotorlab.rotor.runup.config:sweep_metrics",
    "modal": "rotorlab.rotor.modal:sweep_metrics",
    "lobes": "rotorlab.stability.lobes:sweep_metrics",
    "rub.regime": "rotorlab.diagnosis.sweep_points:regime_point",
    "rub.coastup": "rotorlab.diagnosis.sweep_points:coastup_point",
    "demo.oscillator": "rotorlab.sweep.analyses:demo_oscillator",
    "demo.sleep": "rotorlab.sweep.analyses:demo_sleep",
    "demo.numba": "rotorlab.sweep.numba_probe:demo_numba",
}


#: Analysis target -> "module:function" of its validator: the analysis's own input parsing
#: without the computation (raises ParameterError); used to check a grid before it runs.
VALIDATORS: dict[str, str] = {
    "rotorlab.rotor.runup.config:sweep_metrics": "rotorlab.rotor.runup.config:inputs_from_dict",
    "rotorlab.rotor.modal:sweep_metrics": "rotorlab.rotor.modal:validate_sweep_config",
    "rotorlab.stability.lobes:sweep_metrics": "rotorlab.stability.lobes:validate_sweep_config",
    "rotorlab.diagnosis.sweep_points:regime_point":
        "rotorlab.diagnosis.sweep_points:validate_config",
    "rotorlab.diagnosis.sweep_points:coastup_point":
        "rotorlab.diagnosis.sweep_points:validate_config",
    "rotorlab.sweep.analyses:demo_oscillator": "rotorlab.sweep.analyses:demo_oscillator",
}


#: Analysis target -> {metric name: unit} for metrics whose name does not end in a unit
#: suffix (see :func:`metric_unit`); "1" marks a dimensionless number.
METRIC_UNITS: dict[str, dict[str, str]] = {
    "rotorlab.rotor.modal:sweep_metrics": {"frequency_hz": "Hz", "damping_ratio": "1"},
    "rotorlab.rotor.runup.config:sweep_metrics": {"steps": "1"},
    "rotorlab.stability.lobes:sweep_metrics": {"speed_at_min_rpm": "rpm",
                                               "speed_at_max_rpm": "rpm", "n_speeds": "1"},
    "rotorlab.diagnosis.sweep_points:regime_point": {
        "period": "1", "n_harmonics": "1", "envelope_change": "1", "stationary": "1",
        "spectrum_orders": "m"},
    "rotorlab.sweep.analyses:demo_oscillator": {"amplification": "1"},
    "rotorlab.sweep.analyses:demo_sleep": {"x_squared": "1"},
}

#: Name endings that state a metric's unit (checked in this order).
UNIT_SUFFIXES: tuple[tuple[str, str], ...] = (
    ("_per_s", "1/s"), ("_rpm", "rpm"), ("_hz", "Hz"), ("_rad", "rad"), ("_deg", "deg"),
    ("_mm", "mm"), ("_m", "m"), ("_s", "s"), ("_ratio", "1"), ("_fraction", "1"),
)


def metric_unit(name: str, function: str | None = None,
                declared: Mapping[str, str] | None = None) -> str | None:
    """The unit of a sweep metric, or None if it is not known.

    Looked up in ``declared`` (an analysis function's own ``metric_units`` attribute),
    then in :data:`METRIC_UNITS` for the analysis ``function`` (``"module:function"``),
    then from the name's ending (:data:`UNIT_SUFFIXES`: ``frequency_hz`` -> ``Hz``,
    ``peak_disk_v_m`` -> ``m``, ``growth_rate_per_s`` -> ``1/s``).

    Examples
    --------
    >>> metric_unit("amplitude_m"), metric_unit("damping_ratio"), metric_unit("label")
    ('m', '1', None)
    >>> metric_unit("steps", "rotorlab.rotor.runup.config:sweep_metrics")
    '1'
    """
    if declared and name in declared:
        return str(declared[name])
    table = METRIC_UNITS.get(function or "", {})
    if name in table:
        return table[name]
    for suffix, unit in UNIT_SUFFIXES:
        if name.endswith(suffix):
            return unit
    return None


def validator_for(func: Callable | str) -> Callable[[dict], Any] | None:
    """The input check of an analysis (``None`` if it has none).

    A registered name or ``"module:function"`` path is looked up in :data:`VALIDATORS`; a
    callable may carry its own as a ``validate`` attribute.

    Examples
    --------
    >>> check = validator_for("demo.oscillator")
    >>> check({"oscillator": {"stiffness": -1.0, "frequency": "5 Hz"}})  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    rotorlab.core.errors.ParameterError: The 'oscillator.stiffness' ...
    """
    if callable(func) and not isinstance(func, str):
        return getattr(func, "validate", None)
    target = VALIDATORS.get(target_of(func))
    if target is None:
        return None
    mod_name, _, attr = target.partition(":")
    return getattr(importlib.import_module(mod_name), attr)


def register(name: str, target: str) -> None:
    """Register (or replace) a named analysis ``name -> "module:function"``.

    Registration is per process: for pool or cluster workers to see it, give the
    ``"module:function"`` path itself to :func:`resolve` instead.
    """
    if ":" not in target:
        raise ParameterError(message(f"The target of analysis '{name}'", "'module:function'",
                                     target, "write e.g. 'mypkg.mymod:metrics'."))
    ANALYSES[name] = target


def available() -> dict[str, str]:
    """The registered analyses (name -> import path)."""
    return dict(ANALYSES)


def target_of(name: str) -> str:
    """The ``"module:function"`` path of a registered name (or of a path given directly).

    Raises
    ------
    ParameterError
        If ``name`` is neither registered nor a ``module:function`` path; the message
        suggests the closest registered name.
    """
    if name in ANALYSES:
        return ANALYSES[name]
    if isinstance(name, str) and ":" in name:
        return name
    close = difflib.get_close_matches(str(name), list(ANALYSES), n=1, cutoff=0.5)
    hint = (f"did you mean '{close[0]}'?" if close else
            f"use one of {', '.join(sorted(ANALYSES))} or a 'module:function' path.")
    raise ParameterError(message("The sweep analysis", f"one of {sorted(ANALYSES)}", name, hint))


def resolve(name: str) -> Callable[[dict], dict]:
    """Import and return the analysis function called ``name``.

    Parameters
    ----------
    name : str
        A registered name (``"runup"``, ``"demo.oscillator"``) or ``"module:function"``.

    Raises
    ------
    ParameterError
        Unknown name (with a close-match suggestion), or its module/function is not
        available in this installation.
    """
    target = target_of(name)
    mod_name, _, attr = target.partition(":")
    try:
        mod = importlib.import_module(mod_name)
    except ModuleNotFoundError as exc:
        raise ParameterError(message(
            f"The module of the sweep analysis '{name}'", f"importable ({target})",
            f"ModuleNotFoundError: {exc}", "install the part of rotorlab that provides it, "
            "or choose another analysis.")) from None
    fn = getattr(mod, attr, None)
    if not callable(fn):
        raise ParameterError(message(f"The sweep analysis '{name}'", f"a function '{attr}' in "
                                     f"module '{mod_name}'", "no such function",
                                     "check the registry entry or the module."))
    return fn


# -- built-in analytic analyses -----------------------------------------------------------
def _table(config: Mapping[str, Any], name: str, allowed: set[str]) -> dict[str, Any]:
    table = config.get(name)
    if not isinstance(table, Mapping):
        raise ParameterError(message(f"The [{name}] table of the configuration", "present",
                                     sorted(config), f"add a [{name}] table."))
    for k in table:
        if k not in allowed:
            close = difflib.get_close_matches(k, sorted(allowed), n=1)
            hint = f"did you mean '{close[0]}'?" if close else f"allowed: {sorted(allowed)}."
            raise ParameterError(message(f"The key '{name}.{k}'", "a known key", k, hint))
    return dict(table)


def demo_oscillator(config: Mapping[str, Any]) -> dict[str, Any]:
    """Steady-state response of ``m x'' + c x' + k x = F cos(2 pi f t)`` (analytic).

    Configuration table ``[oscillator]``: ``mass`` (kg, default 1), ``stiffness`` (N/m,
    default 1e4), ``damping_ratio`` (-, default 0.02, >= 0), ``force`` (N, default 1),
    ``frequency`` (Hz; units allowed, required).

    Returns
    -------
    dict
        ``amplitude_m`` (m), ``phase_rad`` (rad, lag of the response behind the force),
        ``amplification`` (amplitude / static deflection F/k), ``response_m`` (ndarray of
        shape (8,), displacement at 8 equally spaced instants of one period, m).

    Notes
    -----
    X = (F/k) / sqrt((1 - r^2)^2 + (2 zeta r)^2), phi = atan2(2 zeta r, 1 - r^2), with
    r = omega / omega_n (Rao, *Mechanical Vibrations*, 6th ed., Sec. 3.4).
    """
    from rotorlab.core.units import to_unit

    t = _table(config, "oscillator", {"mass", "stiffness", "damping_ratio", "force",
                                      "frequency"})
    if "frequency" not in t:
        raise ParameterError(message("The key 'oscillator.frequency'", "given (Hz)", "nothing",
                                     "add frequency = \"10 Hz\"."))
    m = to_unit(t.get("mass", 1.0), "kg", "oscillator.mass")
    k = to_unit(t.get("stiffness", 1.0e4), "N/m", "oscillator.stiffness")
    zeta = t.get("damping_ratio", 0.02)
    if isinstance(zeta, bool) or not isinstance(zeta, (int, float)):
        raise ParameterError(message("The 'oscillator.damping_ratio'", "a number (-)", zeta,
                                     "give e.g. damping_ratio = 0.02."))
    force = to_unit(t.get("force", 1.0), "N", "oscillator.force")
    f_hz = to_unit(t["frequency"], "Hz", "oscillator.frequency")
    for name, v, ok in (("mass", m, m > 0), ("stiffness", k, k > 0),
                        ("damping_ratio", zeta, zeta >= 0), ("frequency", f_hz, f_hz >= 0)):
        if not ok:
            raise ParameterError(message(f"The 'oscillator.{name}'", "positive (>= 0 for "
                                         "damping_ratio and frequency)", v, "fix the value."))
    r = 2.0 * math.pi * f_hz / math.sqrt(k / m)
    den = math.hypot(1.0 - r * r, 2.0 * zeta * r)
    if den == 0.0:
        raise ParameterError(message("The undamped oscillator at resonance", "damped "
                                     "(damping_ratio > 0) or off resonance", f"r = {r}",
                                     "give a damping ratio > 0."))
    amp = force / k / den
    phase = math.atan2(2.0 * zeta * r, 1.0 - r * r)
    theta = 2.0 * math.pi * np.arange(8) / 8.0
    return {"amplitude_m": amp, "phase_rad": phase, "amplification": amp * k / force,
            "response_m": amp * np.cos(theta - phase)}


def demo_sleep(config: Mapping[str, Any]) -> dict[str, Any]:
    """Sleep ``demo.duration`` (s; units allowed) and return ``x_squared = demo.x ** 2``.

    Optional keys: ``log_dir`` (a directory; each call writes one small JSON file there
    with ``x``, the process id and the start time, so that tests can count computations),
    ``fail_above`` (raise :class:`ValueError` if ``x`` exceeds it).
    """
    from rotorlab.core.units import to_unit

    t = _table(config, "demo", {"duration", "x", "log_dir", "fail_above"})
    t0 = time.time()
    x = float(t.get("x", 0.0))
    duration = to_unit(t.get("duration", 0.0), "s", "demo.duration")
    if t.get("log_dir"):
        d = Path(t["log_dir"])
        d.mkdir(parents=True, exist_ok=True)
        name = d / f"call-{os.getpid()}-{uuid.uuid4().hex}.json"
        name.write_text(json.dumps({"x": x, "pid": os.getpid(), "t_start": t0}))
    if duration > 0:
        time.sleep(duration)
    if "fail_above" in t and x > float(t["fail_above"]):
        raise ValueError(f"x = {x} is above fail_above = {t['fail_above']}")
    return {"x_squared": x * x, "duration_s": duration}


__all__ = ["ANALYSES", "METRIC_UNITS", "available", "demo_oscillator", "demo_sleep",
           "metric_unit", "register", "resolve", "target_of"]
