"""Validated configuration of a milling chatter study (``rotorlab chatter``, thesis chapter 9).

Parsing only, no physics: a TOML file with

``[milling]``
    The process (:class:`~rotorlab.machining.spec.MillingSpec` fields; equal pitch).
``[cut]``
    The cuts (:class:`CutSpec`): every spindle speed of ``speeds_rpm`` at every depth of
    ``depths``, the feed per tooth, simulated time, integration rate, measurement rate and
    noise of the measured channels.
``[regulate]`` (optional)
    Spindle-speed regulation of chattering cuts (:class:`RegulateSpec`).
``[cnn]`` (optional)
    A CNN trained on a simulated depth x speed grid (:class:`CNNSpec`; needs torch).

Quantities may be strings with units (``"4 mm"``, ``"2125 rpm"``, ``"20 kHz"``); plain numbers
are taken in the field's unit (m, rpm, s, Hz). Unknown keys are rejected with a close-match
suggestion.

Examples
--------
>>> cfg = ChatterConfig.from_dict({"milling": {}, "cut": {"speeds_rpm": ["2125 rpm"],
...                                                      "depths": ["4 mm"]}})
>>> cfg.cut.depths, cfg.regulate is None
([0.004], True)
"""

from __future__ import annotations

import difflib
from pathlib import Path
from typing import Annotated, Literal

from pydantic import Field, field_validator, model_validator

from rotorlab.core.errors import ConfigError, ParameterError, message
from rotorlab.core.spec import Spec, Unit, read_toml
from rotorlab.machining.spec import MillingSpec

__all__ = ["CutSpec", "RegulateSpec", "CNNSpec", "ChatterConfig", "TABLES"]

#: Top-level tables of a chatter config, and whether each is required.
TABLES = {"milling": True, "cut": True, "regulate": False, "cnn": False}


def _check_list(name: str, values: list[float], unit: str) -> None:
    if len(values) == 0 or any(not (v > 0) for v in values):
        raise ParameterError(message(f"The field '{name}'", f"a non-empty list of numbers > 0 ({unit})",
                                     values, f"write e.g. {name} = [\"4 mm\"]" if unit == "m"
                                     else f"write e.g. {name} = [\"2125 rpm\"]"))
    if len(set(values)) != len(values):
        raise ParameterError(message(f"The field '{name}'", "distinct values", values,
                                     "remove the repeated value."))


def _as_list(value):
    """Accept a single quantity where a list is expected (``depths = "4 mm"``)."""
    return [value] if isinstance(value, (str, int, float)) and not isinstance(value, bool) else value


def _tidy(value):
    """Round unit-converted values to 12 significant digits ("2075 rpm" -> 2075.0, not 2074.9999999999995)."""
    if isinstance(value, list):
        return [float(f"{v:.12g}") for v in value]
    return float(f"{value:.12g}")


class CutSpec(Spec):
    """The simulated cuts: every speed at every depth.

    Parameters
    ----------
    speeds_rpm : list of float
        Spindle speeds (rpm); strings with any speed unit are converted.
    depths : list of float
        Axial depths of cut (m), > 0.
    feed_per_tooth : float
        Feed per tooth ``a0`` (m).
    duration : float
        Simulated time per cut (s), >= 0.5 s (the indicators use the last half).
    sample_rate_hz : float
        Integration rate of the simulation (Hz).
    measurement_rate_hz : float
        Sample rate of the measured displacement fed to the STFT and HHT (Hz), 2 kHz in the
        thesis; at most ``sample_rate_hz``.
    snr_db : float, optional
        Signal-to-noise ratio of white noise added to the measured channels (dB); None: clean.
        The simulation and the verdict are not affected; at about 20 dB the once-per-revolution
        and HHT indicators of the stable 2125 rpm / 4 mm cut already read as chatter (thesis
        Figure 9.11 makes the same point for the HHT).
    seed : int
        Seed of the measurement noise.
    contact : {"fly_over", "thesis", "linear"}
        Chip model of :func:`rotorlab.machining.milling_sim.simulate_milling`.
    """

    speeds_rpm: Annotated[list[float], Unit("rpm")]
    depths: Annotated[list[float], Unit("m")]
    feed_per_tooth: Annotated[float, Unit("m"), Field(gt=0)] = 1e-4
    duration: Annotated[float, Unit("s"), Field(ge=0.5, le=60.0)] = 2.0
    sample_rate_hz: Annotated[float, Unit("Hz"), Field(gt=0)] = 20000.0
    measurement_rate_hz: Annotated[float, Unit("Hz"), Field(gt=0)] = 2000.0
    snr_db: Annotated[float, Field(gt=-20, lt=200)] | None = None
    seed: Annotated[int, Field(ge=0)] = 0
    contact: Literal["fly_over", "thesis", "linear"] = "fly_over"

    _wrap = field_validator("speeds_rpm", "depths", mode="before")(_as_list)
    _round = field_validator("speeds_rpm", "depths", "sample_rate_hz", "measurement_rate_hz",
                             mode="after")(_tidy)

    @model_validator(mode="after")
    def _lists(self):
        _check_list("speeds_rpm", self.speeds_rpm, "rpm")
        _check_list("depths", self.depths, "m")
        if self.measurement_rate_hz > self.sample_rate_hz:
            raise ParameterError(message("The field 'measurement_rate_hz'",
                                         f"at most sample_rate_hz = {self.sample_rate_hz:g} Hz",
                                         self.measurement_rate_hz, "use 2000 (the thesis's 2 kHz)."))
        return self


class RegulateSpec(Spec):
    """Spindle-speed regulation of the chattering cuts, closed loop in one simulation each
    (:func:`~rotorlab.machining.speed_regulation.regulate_closed_loop`).

    Parameters
    ----------
    enabled : bool
        Run the regulation.
    window : float
        Searched speeds ``speed (1 +- window)`` (-).
    margin : float
        Required depth margin: stable at ``depth (1 + margin)`` (-).
    n_speeds : int
        Lobe speeds in the window.
    choose : {"min_vibration", "peak"}
        Used by the open-loop :func:`~rotorlab.machining.speed_regulation.regulate_speed` only.
    n_candidates : int
        Used by the open-loop regulation only.
    speed_margin : float
        Required room, relative (-), inside the part of the pocket stable for all three natural
        frequencies (closed loop; see :func:`~rotorlab.machining.speed_regulation.choose_speed`).
    fn_tolerance : float
        Natural-frequency error the chosen speed must survive, relative (-) (closed loop).
    feed_ramp_s : float
        Feed ramp from zero at the start of the regulated cut (s); the thesis experiment reaches
        0.1 mm/rev in 4 s.
    """

    enabled: bool = True
    window: Annotated[float, Field(gt=0, lt=1)] = 0.3
    margin: Annotated[float, Field(ge=0, lt=1)] = 0.1
    n_speeds: Annotated[int, Field(ge=5, le=2001)] = 241
    choose: Literal["min_vibration", "peak"] = "min_vibration"
    n_candidates: Annotated[int, Field(ge=1, le=50)] = 7
    speed_margin: Annotated[float, Field(ge=0, lt=0.5)] = 0.005
    fn_tolerance: Annotated[float, Field(ge=0, lt=0.5)] = 0.01
    feed_ramp_s: Annotated[float, Unit("s"), Field(ge=0, le=30)] = 0.0


class CNNSpec(Spec):
    """A CNN chatter classifier trained on a simulated grid (:class:`~rotorlab.ml.cnn.ChatterCNN`).

    Parameters
    ----------
    enabled : bool
        Train and evaluate the classifier (needs the optional torch).
    image : {"stft", "locus"}
        Image kind (:mod:`rotorlab.ml.chatter_dataset`).
    depths : list of float
        Grid depths (m).
    speeds_rpm : list of float
        Grid speeds (rpm).
    epochs : int
        Training passes.
    random_state : int
        Seed of the noise, the split and the network.
    test_fraction : float
        Share of every class held out for testing (-).
    size : int
        Image side (pixels).
    transient : float
        Discarded start of every grid simulation (s), below ``cut.duration``.
    """

    enabled: bool = True
    image: Literal["stft", "locus"] = "locus"
    depths: Annotated[list[float], Unit("m")] = [0.5e-3, 1.5e-3, 2.5e-3, 3.5e-3]
    speeds_rpm: Annotated[list[float], Unit("rpm")] = [1500.0, 1800.0, 2100.0, 2400.0, 2700.0]
    epochs: Annotated[int, Field(ge=1, le=1000)] = 30
    random_state: Annotated[int, Field(ge=0)] = 0
    test_fraction: Annotated[float, Field(gt=0, lt=1)] = 0.25
    size: Annotated[int, Field(ge=8, le=256)] = 32
    transient: Annotated[float, Unit("s"), Field(ge=0)] = 0.6

    _wrap = field_validator("speeds_rpm", "depths", mode="before")(_as_list)
    _round = field_validator("speeds_rpm", "depths", mode="after")(_tidy)

    @model_validator(mode="after")
    def _lists(self):
        _check_list("speeds_rpm", self.speeds_rpm, "rpm")
        _check_list("depths", self.depths, "m")
        if len(self.depths) * len(self.speeds_rpm) < 4:
            raise ParameterError(message("The grid 'depths' x 'speeds_rpm'", "at least 4 points",
                                         len(self.depths) * len(self.speeds_rpm),
                                         "give more depths or speeds (the thesis uses 12 x 20)."))
        return self


class ChatterConfig(Spec):
    """A whole chatter study: process, cuts, optional regulation and CNN.

    Parameters
    ----------
    milling : MillingSpec
        The process (equal pitch: the time-domain simulation has one delay).
    cut : CutSpec
        The cuts.
    regulate : RegulateSpec, optional
        Speed regulation of the chattering cuts.
    cnn : CNNSpec, optional
        CNN classifier.
    """

    milling: MillingSpec
    cut: CutSpec
    regulate: RegulateSpec | None = None
    cnn: CNNSpec | None = None

    @model_validator(mode="after")
    def _equal_pitch(self):
        if self.milling.pitch_deg is not None:
            raise ParameterError(message("The field 'milling.pitch_deg'", "absent (equal pitch)",
                                         self.milling.pitch_deg,
                                         "remove pitch_deg; variable pitch is analysed by `rotorlab lobes` only."))
        if self.cnn is not None and self.cnn.enabled and self.cnn.transient >= self.cut.duration:
            raise ParameterError(message("The field 'cnn.transient'", f"below cut.duration = {self.cut.duration:g} s",
                                         self.cnn.transient, "give a shorter transient (0.6 s for a 2 s simulation)."))
        return self

    @classmethod
    def from_toml(cls, path: str | Path, section: str | None = None) -> ChatterConfig:
        """Read a chatter config file; missing or misspelled tables are reported by name.

        Parameters
        ----------
        path : path
            The TOML file.
        section : str, optional
            A top-level table holding the whole config (default: the file itself).

        Raises
        ------
        ConfigError
            Missing file, bad TOML, missing/unknown table or an invalid field.
        """
        data = read_toml(path)
        if section is not None:
            if section not in data:
                raise ConfigError(f"The config file '{path}' must contain a [{section}] table. "
                                  f"Got tables {sorted(data)}. Fix: add a [{section}] table.")
            data = data[section]
        for key in data:
            if key not in TABLES:
                close = difflib.get_close_matches(str(key), list(TABLES), n=1, cutoff=0.5)
                hint = f"did you mean [{close[0]}]?" if close else f"allowed tables: {', '.join(TABLES)}."
                raise ConfigError(f"{path}: Unknown table [{key}] in the chatter config: {hint} "
                                  "Fix: remove or rename it.")
        for key, required in TABLES.items():
            if required and key not in data:
                raise ConfigError(f"{path}: The config must contain a [{key}] table. Got tables "
                                  f"{sorted(data)}. Fix: add a [{key}] table"
                                  + (" (it may be empty for the chapter-9 defaults)." if key == "milling" else
                                     " with speeds_rpm and depths."))
        return cls.from_dict(data, source=str(path))
