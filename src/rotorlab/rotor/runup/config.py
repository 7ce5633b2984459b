"""Run-up configuration files: parse a TOML mapping into the model and specs of a run.

The mapping has ``[runup]`` (:class:`~rotorlab.rotor.runup.simulate.RunupSpec`), ``[model]``
(``type = "dmsdm"`` or ``"fe"``, optional ``file`` = a model TOML relative to the config or a
bundled one such as ``"chapter3_dmsdm.toml"``, optional ``section`` = a table of that file
laid over its base ``[dmsdm]`` / ``[rotor]`` table, e.g. ``"dmsdm_tuned"``, optional ``reduce`` (FE: static condensation
for the time run, default true), other keys override the model fields), optional
``[bearing]`` (:class:`~rotorlab.rotor.bearing.BallBearingSpec`), ``[crack]``
(:class:`~rotorlab.rotor.crack.BreathingCrackSpec`), ``[controller]``
(:class:`~rotorlab.rotor.runup.simulate.FeedbackControllerSpec`) and ``[spectrogram]``
(:class:`SpectrogramOptions`).

:func:`sweep_metrics` is the sweep engine's ``"runup"`` analysis.
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Any, Literal

import numpy as np
from pydantic import Field

from rotorlab.core.errors import ConfigError, message
from rotorlab.core.spec import Spec, Unit, read_toml

_KNOWN = {"model", "runup", "bearing", "crack", "controller", "spectrogram"}


class SpectrogramOptions(Spec):
    """Spectrograms drawn in the report (the ``[spectrogram]`` table).

    Parameters
    ----------
    stations : list of str
        Stations to analyse (default: the first disk found, else the first output station).
    direction : {"u", "v"}
        Response direction.
    window_s : float
        STFT window (s).
    overlap : float
        Window overlap fraction (-).
    fmax_hz : float
        Highest frequency shown (Hz).
    orders : list of float
        Order lines to overlay (k x spin speed).
    """

    stations: list[str] | None = None
    direction: Literal["u", "v"] = "v"
    window_s: Annotated[float, Unit("s"), Field(gt=0)] = 0.5
    overlap: Annotated[float, Field(ge=0, lt=1)] = 0.9
    fmax_hz: Annotated[float, Unit("Hz"), Field(gt=0)] = 150.0
    orders: list[float] = [1.0, 2.0]


def _model_table(cfg: dict, config, folder: Path) -> tuple[str, dict]:
    """``config`` names the source in messages; relative model files are looked up in
    ``folder`` (then among the bundled data)."""

    if "model" not in cfg:
        raise ConfigError(f"{config}: the config must contain a [model] table with type = "
                          "\"dmsdm\" or \"fe\". Got none. Fix: add [model] type = \"dmsdm\".")
    tab = dict(cfg["model"])
    kind = tab.pop("type", None)
    if kind not in ("dmsdm", "fe"):
        raise ConfigError(message(f"{config}: [model] 'type'", "\"dmsdm\" or \"fe\"", kind,
                                  "set type = \"dmsdm\"."))
    fields: dict = {}
    reduce = tab.pop("reduce", kind == "fe")
    if not isinstance(reduce, bool):
        raise ConfigError(message(f"{config}: [model] 'reduce'", "true or false", reduce,
                                  "write reduce = true (FE models: condense for the time run)."))
    fields["__reduce__"] = reduce
    src = tab.pop("file", None)
    section = tab.pop("section", None)
    if section is not None and (not isinstance(section, str) or src is None):
        raise ConfigError(message(f"{config}: [model] 'section'", "the name of a table of the "
                                  "model file (a string, with 'file' given)", section,
                                  "write file = \"chapter3_dmsdm.toml\" and section = "
                                  "\"dmsdm_tuned\"."))
    if src is not None and not isinstance(src, str):
        raise ConfigError(message(f"{config}: [model] 'file'", "a file name (a string)", src,
                                  "write file = \"chapter3_dmsdm.toml\" (quoted)."))
    if src is not None:
        p = folder / src
        if not p.is_file():
            from rotorlab.data import available
            from rotorlab.data import path as data_path

            if src not in available():
                raise ConfigError(message(f"{config}: [model] 'file'", "a model TOML beside the "
                                          f"config or a bundled one ({', '.join(available())})",
                                          src, "check the file name."))
            p = data_path(src)
        data = read_toml(p)
        base = "dmsdm" if kind == "dmsdm" else "rotor"
        fields.update(dict(data.get(base, data)))
        if section is not None and section != base:
            # an override table (e.g. [dmsdm_tuned]) laid over the base table
            if section not in data:
                raise ConfigError(message(f"{config}: [model] 'section'", "a table of "
                                          f"{src} ({', '.join(sorted(data))})", section,
                                          "check the table name."))
            fields.update(dict(data[section]))
    fields.update(tab)
    return kind, fields


def build_inputs(config: Path):
    """Read a run-up TOML file into (model, RunupSpec, bearing, crack, controller, spectrogram)."""
    return inputs_from_dict(read_toml(config), Path(config))


def inputs_from_dict(cfg: dict[str, Any], config: Path | None = None):
    """Parse a run-up mapping into (model, RunupSpec, bearing, crack, controller, spectrogram).

    Parameters
    ----------
    cfg : dict
        The parsed TOML.
    config : Path, optional
        Where it came from: relative model files are looked up beside it (then among the
        bundled data), and error messages name it. Without it (a sweep point, a mapping
        built in Python) messages say "the run-up configuration" and relative model files
        are looked up in the working directory.
    """
    from rotorlab.rotor.bearing import BallBearingSpec
    from rotorlab.rotor.crack import BreathingCrackSpec
    from rotorlab.rotor.runup.simulate import FeedbackControllerSpec, RunupSpec

    folder = Path(config).parent if config is not None else Path(".")
    config = config if config is not None else "the run-up configuration"
    unknown = set(cfg) - _KNOWN
    if unknown:
        import difflib

        k = sorted(unknown)[0]
        close = difflib.get_close_matches(k, sorted(_KNOWN), n=1)
        hint = f" Did you mean [{close[0]}]?" if close else ""
        raise ConfigError(f"{config}: unknown table [{k}].{hint} Fix: use only "
                          f"{', '.join(sorted(_KNOWN))}.")
    src = str(config)
    runup = RunupSpec.from_dict(cfg.get("runup", {}), source=src)
    bearing = BallBearingSpec.from_dict(cfg["bearing"], source=src) if "bearing" in cfg else None
    crack = BreathingCrackSpec.from_dict(cfg["crack"], source=src) if "crack" in cfg else None
    ctrl = FeedbackControllerSpec.from_dict(cfg["controller"], source=src) if "controller" in cfg else None
    sgram = SpectrogramOptions.from_dict(cfg.get("spectrogram", {}), source=src)
    kind, fields = _model_table(cfg, config, folder)
    reduce = fields.pop("__reduce__")
    if kind == "dmsdm":
        from rotorlab.rotor.dmsdm import DmsdmSpec, build_dmsdm_model

        mspec = DmsdmSpec.from_dict(fields, source=src)
        model = build_dmsdm_model(mspec, nonlinear_bearing=bearing is not None)
    else:
        from rotorlab.rotor.fe import build_fe_model
        from rotorlab.rotor.spec import RotorSpec

        mspec = RotorSpec.from_dict(fields, source=src)
        omit = [bearing.inner_station] if bearing is not None else []
        model = build_fe_model(mspec, omit_bearings=omit)
        if reduce:
            from rotorlab.rotor.reduction import reduce_for_runup

            cracked = [crack.location] if crack is not None else []
            model = reduce_for_runup(model, crack_elements=cracked)
    return model, runup, bearing, crack, ctrl, sgram


def sweep_metrics(config: dict[str, Any]) -> dict[str, Any]:
    """The sweep engine's ``"runup"`` analysis: run one configuration, return its metrics.

    Parameters
    ----------
    config : dict
        A run-up mapping (see the module docstring) with the point's overrides applied.

    Returns
    -------
    dict
        ``peak_<station>_<dir>_m`` and ``rms_<station>_<dir>_m`` (dynamic part, m) for every
        output station and direction, ``steps``, ``wall_time_s``.
    """
    from rotorlab.rotor.runup.simulate import simulate_runup

    model, runup, bearing, crack, ctrl, _ = inputs_from_dict(config)
    res = simulate_runup(model, runup, bearing=bearing, crack=crack, controller=ctrl)
    out: dict[str, Any] = {}
    d = res.data["displacement"]
    for st in d.station.values:
        for dr in d.direction.values:
            x = res.signal(str(st), str(dr))
            dyn = x - np.mean(x)
            out[f"peak_{st}_{dr}_m"] = float(np.max(np.abs(x)))
            out[f"rms_{st}_{dr}_m"] = float(np.sqrt(np.mean(dyn**2)))
    summ = res.summary()
    out["steps"] = int(summ.get("steps_accepted", 0))
    out["wall_time_s"] = float(summ.get("wall_time_s", np.nan))
    return out
