"""Machining process models: turning (ch. 7), boring (ch. 8) and milling (ch. 9) of the thesis.

Each process spec (:mod:`rotorlab.machining.spec`) builds a
:class:`~rotorlab.stability.RegenerativeModel` (structure + directional force matrix per
cutting edge + delays) for the stability engine :mod:`rotorlab.stability`:

=============  ==============================================  ==========================
module         content                                         thesis
=============  ==============================================  ==========================
forces         turning/boring force matrix, milling H(t)       eq 7.6-7.22, 8.15-8.18, 9.3
beam           planar Euler-Bernoulli stepped beam FE          eq 7.5, section 8.4
turning        stepped shaft + tool, LPV fits                  eq 7.23-7.27
boring         SB/RB boring bar, ovality, eccentricity, PD     eq 8.19-8.37
milling        2-DOF milling, variable pitch                   eq 9.1-9.5, 9.14
spec           validated specs of the processes and lobes
lobes          lobe diagrams for a LobesSpec (+ sweeps)
milling_sim    compiled time-domain milling with fly-over        eq 9.6-9.13
cutting_sim/   the one compiled cutting time simulator of        eq 7.1-7.3, 7.23, 8.26-8.37
               turning and boring: scheduled structure,
               pluggable geometry tables (rotating bar, bore
               error), sampled (fractional) controller,
               actuator with coil and saturation, noise
=============  ==============================================  ==========================

Applications of the engines (each a room of its own): ``turning_control/`` (chapter 7, LPV
active chatter control of the stepped shaft), ``boring_control/`` (chapter 8, loop shaping,
PD and PD^lambda on the boring bar), ``ballscrew/`` (chapter 6, feed drive control).
"""

from __future__ import annotations

from typing import Any

__all__ = ["build_model", "model_from_config"]


def build_model(spec):
    """Build the :class:`~rotorlab.stability.RegenerativeModel` of a process spec.

    Parameters
    ----------
    spec : TurningSpec | BoringSpec | MillingSpec

    Returns
    -------
    rotorlab.stability.RegenerativeModel

    Examples
    --------
    >>> from rotorlab.machining.spec import MillingSpec
    >>> build_model(MillingSpec()).delays_fn(3000.0).tolist()
    [0.02]
    """
    from rotorlab.machining.spec import BoringSpec, MillingSpec, TurningSpec

    if isinstance(spec, TurningSpec):
        from rotorlab.machining.turning import turning_model

        return turning_model(spec)
    if isinstance(spec, BoringSpec):
        from rotorlab.machining.boring import boring_model

        return boring_model(spec)
    if isinstance(spec, MillingSpec):
        from rotorlab.machining.milling import milling_model

        return milling_model(spec)
    from rotorlab.core.errors import ParameterError, message

    raise ParameterError(message("The process spec", "a TurningSpec, BoringSpec or MillingSpec",
                                 type(spec).__name__, "build the spec from a [process] table."))


def model_from_config(config: dict[str, Any]):
    """Build a model from a plain dict (the sweep engine's entry point, see ``stability_api.md``).

    ``config`` is a process table: ``{"process": "turning" | "boring" | "milling", ...fields}``.

    Raises
    ------
    ParameterError
        If the table is not a valid process spec.

    Examples
    --------
    >>> model_from_config({"process": "milling", "n_teeth": 2}).delays_fn(3000.0).tolist()
    [0.01]
    """
    from rotorlab.core.errors import ParameterError, message
    from rotorlab.machining.spec import BoringSpec, MillingSpec, TurningSpec

    kinds = {"turning": TurningSpec, "boring": BoringSpec, "milling": MillingSpec}
    kind = config.get("process") if isinstance(config, dict) else None
    if kind not in kinds:
        raise ParameterError(message("The model config's 'process'", f"one of {sorted(kinds)}",
                                     kind, "add process = \"milling\" (or turning, boring)."))
    return build_model(kinds[kind].from_dict(dict(config)))
