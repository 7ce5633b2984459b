"""A catalogue of the mistakes a user makes, across every command (issue 16).

Each case runs the CLI in-process (``typer.testing.CliRunner``) and asserts what every bad
input must get: exit code 2, exactly one ``error:`` line, a fix in the message, a word naming
what is wrong, no traceback, and nothing written to ``--out``. Kinds of mistake: missing,
empty, binary and non-UTF-8 files, a directory instead of a file, TOML syntax errors,
misspelt tables and keys, wrong types and units, negative/zero/NaN/inf values, absurd sizes,
a bad ``--out`` (an existing file, a path through a file, an unwritable place), bad signals for
``diagnose``, malformed ``--scheduler`` addresses and command-line usage errors. Two cases run
the real ``rotorlab`` entry point in a subprocess to show that no traceback escapes there
either.

Every case must fail before any computation starts, so the whole catalogue is fast.
"""

from __future__ import annotations

import copy
import json
import re
import subprocess
import sys
from collections.abc import Callable
from dataclasses import dataclass, field
from importlib.resources import files
from pathlib import Path

import numpy as np
import pytest
import tomli_w
from typer.testing import CliRunner

from rotorlab.cli.main import app
from rotorlab.core.spec import read_toml

DATA = Path(str(files("rotorlab.data")))
#: Bundled config of each config-file command.
BUNDLED = {
    "modal": "chapter3_rotor.toml",
    "unbalance": "chapter3_rotor.toml",
    "runup": "chapter3_runup.toml",
    "lobes": "lobes_milling_ch9.toml",
    "rub": "rub_chapter4.toml",
    "avc": "avc_chapter5.toml",
    "ballscrew": "ballscrew_chapter6.toml",
    "chatter": "chatter_chapter9.toml",
    "boring": "boring_chapter8.toml",
    "turning": "turning_chapter7.toml",
    "sweep": None,  # written by _sweep_cfg (its base is the run-up config)
}
#: A numeric entry of each command's config, for the inf / nan cases.
NUMBER = {
    "modal": "rotor.material.E",
    "unbalance": "rotor.material.E",
    "runup": "bearing.contact_stiffness",
    "lobes": "lobes.process.kt",
    "rub": "rub.friction",
    "avc": "avc.fs_hz",
    "ballscrew": "ballscrew.immersion",
    "chatter": "milling.kt",
    "boring": "boring.duration_s",
    "turning": "turning.shaft.coefficients.kt",
    "sweep": "base.runup.rtol",
}
COMMANDS = [c for c in BUNDLED if c in {cmd.name for cmd in app.registered_commands}]


# -- config builders ---------------------------------------------------------------------------
def _bundled(command: str) -> dict:
    if command == "sweep":
        return _sweep_cfg()
    return read_toml(DATA / BUNDLED[command])


def _sweep_cfg() -> dict:
    return {"sweep": {"analysis": "runup", "grid": {"crack.depth_ratio": [0.1, 0.2]}},
            "base": read_toml(DATA / "chapter3_runup.toml")}


def _split(path: str) -> list:
    out = []
    for part in path.split("."):
        m = re.fullmatch(r"(.+?)((?:\[\d+\])*)", part)
        out.append(m.group(1))
        out += [int(i) for i in re.findall(r"\[(\d+)\]", m.group(2))]
    return out


def _set(d: dict, path: str, value) -> dict:
    *head, last = _split(path)
    for k in head:
        d = d.setdefault(k, {}) if isinstance(k, str) else d[k]
    d[last] = value
    return d


def _delete(d: dict, path: str) -> None:
    *head, last = _split(path)
    for k in head:
        d = d[k]
    del d[last]


def _rename(d: dict, path: str, new: str) -> None:
    *head, last = _split(path)
    for k in head:
        d = d[k]
    d[new] = d.pop(last)


@dataclass
class Case:
    """One bad input: the argv (with ``{cfg}``, ``{out}`` and ``{tmp}`` placeholders), how to
    write the config file, and a word the error message must contain."""

    command: str
    needle: str
    args: list[str] = field(default_factory=lambda: ["{cfg}", "--out", "{out}"])
    config: dict | None = None  # written as TOML to {cfg}
    text: str | None = None  # or written verbatim
    raw: bytes | None = None  # or written as bytes
    cfg_name: str = "bad.toml"
    prepare: Callable[[Path], None] | None = None  # extra files in tmp
    env: dict | None = None


def _mut(command: str, needle: str, *changes, args=None, **kw) -> Case:
    """A bundled config with ``changes``: ``("set", path, value)``, ``("del", path)``,
    ``("ren", path, new_name)``."""
    cfg = copy.deepcopy(_bundled(command))
    for op, path, *val in changes:
        if op == "set":
            _set(cfg, path, val[0])
        elif op == "del":
            _delete(cfg, path)
        else:
            _rename(cfg, path, val[0])
    extra = {"args": args} if args is not None else {}
    return Case(command, needle, config=cfg, **extra, **kw)


def _valid(command: str, args: list[str], needle: str, **kw) -> Case:
    """The bundled (valid) config with other arguments: the arguments are what is wrong."""
    return Case(command, needle, args=args, config=copy.deepcopy(_bundled(command)), **kw)


# -- cases common to every config-file command -------------------------------------------------
def _generic(command: str) -> list:
    out = []

    def add(name, case):
        out.append(pytest.param(case, id=f"{command}-{name}"))

    add("missing-file", Case(command, "must exist", args=["{tmp}/nope.toml", "--out", "{out}"]))
    add("directory-as-config", Case(command, "directory", args=["{tmp}", "--out", "{out}"]))
    add("empty-file", Case(command, "empty", text=""))
    add("comments-only", Case(command, "only comments", text="\n   \n# only a comment\n"))
    add("binary-file", Case(command, "utf-8", raw=b"\x89PNG\r\n\x1a\n\x00\x00\x00\rIHDR\xff\xfe"))
    add("latin-1-text", Case(command, "utf-8", raw="# r\xe9glage\n[x]\na = 1\n".encode("latin-1")))
    add("syntax-unquoted-unit", Case(command, "valid toml", text="[x]\nclearance = 20 um\n"))
    add("syntax-unclosed-table", Case(command, "valid toml", text="[rotor\nname = 'a'\n"))
    add("inf-value", _mut(command, NUMBER[command].split(".")[-1], ("set", NUMBER[command], float("inf"))))
    add("nan-value", _mut(command, NUMBER[command].split(".")[-1], ("set", NUMBER[command], float("nan"))))
    add("minus-inf-value", _mut(command, "finite", ("set", NUMBER[command], float("-inf"))))
    add("out-is-a-file", _valid(command, ["{cfg}", "--out", "{tmp}/taken"], "existing file",
                                prepare=lambda t: (t / "taken").write_text("keep me")))
    add("out-through-a-file", _valid(command, ["{cfg}", "--out", "{tmp}/taken/sub"], "is a file",
                                     prepare=lambda t: (t / "taken").write_text("keep me")))
    add("out-unwritable", _valid(command, ["{cfg}", "--out", "/proc/rotorlab-nope/out"], "writable"))
    return out


# -- cases specific to each command ------------------------------------------------------------
def _specific() -> list:
    c = []

    def add(name, case):
        c.append(pytest.param(case, id=f"{case.command}-{name}"))

    # modal
    add("no-rotor-table", Case("modal", "[rotor]", text="[modal]\nn_modes = 4\n"))
    # unbalance (issue 12)
    add("operating-range-outside-speeds", _mut("unbalance", "operating_range_hz",
                                               ("set", "unbalance", {"speed_max_hz": 50.0,
                                                                     "operating_range_hz": [40.0, 90.0]})))
    add("misspelt-unbalance-table", _mut("unbalance", "rename [unbalnce] to [unbalance]",
                                         ("set", "unbalnce", {"n_speeds": 50})))
    add("misspelt-top-table", _mut("modal", "rename [rotr] to [rotor]", ("ren", "rotor", "rotr")))
    add("misspelt-sub-table", _mut("modal", "'material'", ("ren", "rotor.material", "materail")))
    add("unknown-disk-key", _mut("modal", "'mass'", ("ren", "rotor.disks[0].mass", "mas")))
    add("negative-disk-mass", _mut("modal", "disks[0].mass", ("set", "rotor.disks[0].mass", -5.0)))
    add("missing-disk-mass", _mut("modal", "disks[0].mass", ("del", "rotor.disks[0].mass")))
    add("absurd-shaft-diameter", _mut("modal", "overflow", ("set", "rotor.shaft[0].diameter", 1e300)))
    add("zero-shaft-diameter", _mut("modal", "diameter", ("set", "rotor.shaft[0].diameter", 0.0)))
    add("wrong-unit-youngs", _mut("modal", "e", ("set", "rotor.material.E", "210 kg")))
    add("word-for-number", _mut("modal", "rho", ("set", "rotor.material.rho", "heavy")))
    add("string-for-int", _mut("modal", "n_elements", ("set", "rotor.shaft[0].n_elements", "nine")))
    add("zero-elements", _mut("modal", "n_elements", ("set", "rotor.shaft[0].n_elements", 0)))
    add("bool-wrong-type", _mut("modal", "gravity", ("set", "rotor.gravity", 3)))
    add("disk-off-shaft", _mut("modal", "disk2", ("set", "rotor.disks[1].position", 2.5)))
    add("zero-bearing-stiffness", _mut("modal", "kxx", ("set", "rotor.bearings[0].kxx", 0.0)))
    add("unbalance-unknown-station", _mut("modal", "disk9", ("set", "rotor.unbalances[0].station", "disk9")))
    add("disks-as-table", _mut("modal", "disks", ("set", "rotor.disks", {"mass": 5.0})))
    add("modal-n-modes-zero", _mut("modal", "n_modes", ("set", "modal.n_modes", 0)))
    add("modal-n-modes-huge", _mut("modal", "n_modes", ("set", "modal.n_modes", 1000)))
    add("modal-unknown-key", _mut("modal", "n_modes", ("set", "modal.n_mode", 4)))
    add("modal-absurd-n-speeds", _mut("modal", "n_speeds", ("set", "modal.n_speeds", 10_000_000)))
    add("absurd-n-elements", _mut("modal", "n_elements", ("set", "rotor.shaft[0].n_elements", 1_000_000)))
    add("speeds-absurd-count", _valid("modal", ["{cfg}", "--out", "{out}", "--speeds", "0:60:10000000"],
                                      "--speeds"))
    add("speeds-not-numbers", _valid("modal", ["{cfg}", "--out", "{out}", "--speeds", "zero:sixty"],
                                     "--speeds"))
    add("speeds-inf", _valid("modal", ["{cfg}", "--out", "{out}", "--speeds", "0:inf:10"], "finite"))
    add("speeds-nan", _valid("modal", ["{cfg}", "--out", "{out}", "--speeds", "nan,10"], "finite"))
    add("speeds-descending", _valid("modal", ["{cfg}", "--out", "{out}", "--speeds", "60,30,0"],
                                    "speeds"))

    # runup
    add("crack-too-deep", _mut("runup", "depth", ("set", "crack.depth_ratio", 0.7)))
    add("negative-clearance", _mut("runup", "clearance", ("set", "bearing.clearance", "-5 um")))
    add("wrong-unit-clearance", _mut("runup", "clearance", ("set", "bearing.clearance", "20 kg")))
    add("misspelt-key", _mut("runup", "n_balls", ("ren", "bearing.n_balls", "n_ball")))
    add("misspelt-table", _mut("runup", "[bearing]", ("ren", "bearing", "bearings")))
    add("model-type", _mut("runup", "type", ("set", "model.type", "finite-element")))
    add("model-file-missing", _mut("runup", "file", ("set", "model.file", "my_rotor.toml")))
    add("model-file-number", _mut("runup", "file", ("set", "model.file", 5)))
    add("no-model-table", _mut("runup", "[model]", ("del", "model")))
    add("profile-never-reaches", _mut("runup", "duration_s", ("set", "runup.duration_s", 5.0)))
    add("zero-rtol", _mut("runup", "rtol", ("set", "runup.rtol", 0.0)))
    add("zero-sample-rate", _mut("runup", "sample_rate_hz", ("set", "runup.sample_rate_hz", 0.0)))
    add("unknown-output-station", _mut("runup", "disk9", ("set", "runup.output_stations", ["disk9"])))
    add("unknown-spectrogram-station", _mut("runup", "disk7", ("set", "spectrogram.stations", ["disk7"])))
    add("spectrogram-overlap-one", _mut("runup", "overlap", ("set", "spectrogram.overlap", 1.0)))
    add("crack-unknown-location", _mut("runup", "k99", ("set", "crack.location", "k99")))
    add("absurd-duration", _mut("runup", "duration", ("set", "runup.profile.duration_s", 1e6),
                                ("set", "runup.profile.end_hz", 60.0)))

    # lobes
    add("zero-speed", _mut("lobes", "zero or negative speed", ("set", "lobes.speed_min_rpm", 0.0)))
    add("speeds-swapped", _mut("lobes", "speed_max_rpm", ("set", "lobes.speed_min_rpm", 5000.0)))
    add("one-speed", _mut("lobes", "n_speeds", ("set", "lobes.n_speeds", 1)))
    add("absurd-n-speeds", _mut("lobes", "n_speeds", ("set", "lobes.n_speeds", 10_000_000)))
    add("absurd-resolution-needs-yes", _mut("lobes", "--yes", ("set", "lobes.method", "semi1"),
                                            ("set", "lobes.resolution", 2000), ("set", "lobes.n_speeds", 5000)))
    add("unknown-method", _mut("lobes", "method", ("set", "lobes.method", "semi2")))
    add("unknown-process", _mut("lobes", "process", ("set", "lobes.process.process", "drilling")))
    add("misspelt-process-key", _mut("lobes", "n_teeth", ("ren", "lobes.process.n_teeth", "n_teth")))
    add("unknown-process-key-lists-keys", _mut("lobes", "modal_mass, modal_mass_y",
                                               ("set", "lobes.process.zzzz", 1)))
    add("misspelt-process-table", _mut("lobes", "'process'", ("ren", "lobes.process", "proces")))
    add("misspelt-top-table", _mut("lobes", "rename [lobs] to [lobes]", ("ren", "lobes", "lobs")))
    add("negative-modal-mass", _mut("lobes", "modal_mass", ("set", "lobes.process.modal_mass", "-2.6 kg")))
    add("mass-and-stiffness", _mut("lobes", "either modal_mass", ("set", "lobes.process.stiffness", 2e6)))
    add("immersion-above-one", _mut("lobes", "radial_immersion", ("set", "lobes.process.radial_immersion", 1.5)))
    add("zero-depth-max", _mut("lobes", "depth_max", ("set", "lobes.depth_max", "0 mm")))
    add("cli-method", _valid("lobes", ["{cfg}", "--out", "{out}", "--method", "semi9"], "method"))
    add("cli-resolution", _valid("lobes", ["{cfg}", "--out", "{out}", "--resolution", "1"], "resolution"))
    turning = read_toml(DATA / "lobes_turning_ch7.toml")
    bad_sweep = copy.deepcopy(turning)
    bad_sweep["lobes"]["sweep"]["parameter"] = "tool_locaton"
    add("sweep-parameter-typo", Case("lobes", "tool_location", config=bad_sweep))
    bad_loc = copy.deepcopy(turning)
    bad_loc["lobes"]["process"]["tool_location"] = "900 mm"
    add("tool-off-shaft", Case("lobes", "tool_location", config=bad_loc))
    bad_coef = copy.deepcopy(turning)
    bad_coef["lobes"]["process"]["coefficients"]["alpha_deg"] = 95
    add("tool-angle", Case("lobes", "alpha_deg", config=bad_coef))

    # rub
    add("no-map-table", _mut("rub", "map", ("del", "map")))
    add("empty-speeds", _mut("rub", "speeds_hz", ("set", "map.speeds_hz", [])))
    add("negative-clearance", _mut("rub", "clearance", ("set", "map.clearances", ["-10 um"])))
    add("wrong-unit-clearance", _mut("rub", "clearance", ("set", "map.clearances", ["10 kg"])))
    add("misspelt-rub-key", _mut("rub", "friction", ("ren", "rub.friction", "frictio")))
    add("negative-friction", _mut("rub", "friction", ("set", "rub.friction", -0.1)))
    add("zero-rotor-mass", _mut("rub", "mass", ("set", "rotor.mass", "0 kg")))
    add("unknown-table", _mut("rub", "rubb", ("ren", "rub", "rubb")))

    # avc
    add("zero-sample-rate", _mut("avc", "fs_hz", ("set", "avc.fs_hz", 0.0)))
    add("negative-speed", _mut("avc", "speed_hz", ("set", "avc.speed_hz", -20.0)))
    add("plant-zero-modes", _mut("avc", "n_modes", ("set", "avc.plant.n_modes", 0)))
    add("plant-bad-plane", _mut("avc", "plane", ("set", "avc.plant.plane", "z")))
    add("misspelt-key", _mut("avc", "speed_hz", ("ren", "avc.speed_hz", "speed_h")))
    add("misspelt-top-table", _mut("avc", "rename [acv] to [avc]", ("ren", "avc", "acv")))
    add("weights-string", _mut("avc", "wp", ("set", "avc.weights.wp", "big")))

    # ballscrew
    add("wrong-unit-lead", _mut("ballscrew", "lead", ("set", "ballscrew.drive.lead", "5 kg")))
    add("zero-carriage-mass", _mut("ballscrew", "carriage_mass", ("set", "ballscrew.drive.carriage_mass", 0.0)))
    add("bad-far-end", _mut("ballscrew", "far_end", ("set", "ballscrew.drive.far_end", "glued")))
    add("misspelt-table", _mut("ballscrew", "drive", ("ren", "ballscrew.drive", "drve")))
    add("misspelt-key", _mut("ballscrew", "kp_position", ("ren", "ballscrew.control.kp_position", "kp_positon")))
    add("absurd-time-step", _mut("ballscrew", "dt", ("set", "ballscrew.dt", "1e-12 s")))

    # chatter
    add("negative-depth", _mut("chatter", "depth", ("set", "cut.depths", ["-4 mm"])))
    add("no-speeds", _mut("chatter", "speeds_rpm", ("set", "cut.speeds_rpm", [])))
    add("zero-duration", _mut("chatter", "duration", ("set", "cut.duration", "0 s")))
    add("zero-teeth", _mut("chatter", "n_teeth", ("set", "milling.n_teeth", 0)))
    add("bad-mode", _mut("chatter", "mode", ("set", "milling.mode", "side")))
    add("misspelt-table", _mut("chatter", "milling", ("ren", "milling", "miling")))
    add("regulate-window", _mut("chatter", "window", ("set", "regulate.window", 2.0)))
    add("snr-word", _mut("chatter", "snr_db", ("set", "cut.snr_db", "loud")))

    # boring (the command of the boring-bar control study)
    if "boring" in COMMANDS:
        add("negative-depth", _mut("boring", "depth", ("set", "boring.depth", "-0.6 mm")))
        add("misspelt-key", _mut("boring", "speed_rpm", ("ren", "boring.speed_rpm", "speed_rp")))

    # turning (the command of the turning control study)
    if "turning" in COMMANDS:
        add("negative-design-depth", _mut("turning", "design_depth", ("set", "turning.design_depth", "-250 um")))
        add("misspelt-key", _mut("turning", "speed_rpm", ("ren", "turning.speed_rpm", "speed_rp")))
        add("misspelt-top-table", _mut("turning", "rename [turnig] to [turning]", ("ren", "turning", "turnig")))

    # sweep
    add("no-sweep-table", Case("sweep", "[sweep]", config={"base": _sweep_cfg()["base"]}))
    add("unknown-analysis", _mut("sweep", "analysis", ("set", "sweep.analysis", "runupp")))
    add("no-grid", _mut("sweep", "grid", ("del", "sweep.grid")))
    add("grid-path-typo", _mut("sweep", "depth_ratio", ("set", "sweep.grid", {"crack.depth_ration": [0.1]})))
    add("grid-wrong-unit", _mut("sweep", "clearance", ("set", "sweep.grid", {"bearing.clearance": ["20 kg"]})))
    add("grid-out-of-range", _mut("sweep", "depth", ("set", "sweep.grid", {"crack.depth_ratio": [0.1, 0.9]})))
    add("unknown-sweep-key", _mut("sweep", "analysis", ("set", "sweep.analysys", "runup")))
    add("base-file-missing", _mut("sweep", "must exist", ("del", "base"), ("set", "sweep.base", "nope.toml")))
    add("base-twice", _mut("sweep", "once", ("set", "sweep.base", "chapter3_runup.toml")))
    for name, addr in [("no-port", "tcp://10.0.0.5"), ("port-only", "8786"), ("http", "http://x:8786"),
                       ("port-too-big", "tcp://h:99999"), ("one-slash", "tcp:/h:8786"),
                       ("space", "tcp://h :8786")]:
        add(f"scheduler-{name}", _valid("sweep", ["{cfg}", "--out", "{out}", "--scheduler", addr],
                                        "scheduler"))
    add("scheduler-env", _valid("sweep", ["{cfg}", "--out", "{out}"], "scheduler",
                                env={"DASK_SCHEDULER_ADDRESS": "tcp//10.0.0.5:8786"}))

    # diagnose
    rec = str(DATA / "example_runup_crack.npz")
    d = "diagnose"

    def sig(name, needle, content, *extra, mode="text"):
        kw = {"text": content} if mode == "text" else {"raw": content}
        add(name, Case(d, needle, args=["{cfg}", "--out", "{out}", *extra], cfg_name=_sig_name(name), **kw))

    add("missing-signal", Case(d, "existing file", args=["{tmp}/nope.npz", "--out", "{out}"]))
    add("directory-signal", Case(d, "existing file", args=["{tmp}", "--out", "{out}"]))
    sig("wrong-extension", ".csv, .npz or .wav", "time_s,speed_hz,x\n0,0,0\n")
    sig("garbage-npz", "npz", b"definitely not a zip archive", mode="raw")
    sig("truncated-npz", "npz", b"PK\x03\x04\x14\x00\x00\x00", mode="raw")
    sig("empty-csv", "empty", "")
    sig("header-only-csv", "only the header", "time_s,speed_hz,disk1.v\n")
    sig("binary-csv", "utf-8", b"\x00\x01\xff\xfe\x80garbage", mode="raw")
    sig("text-in-csv", "row", "time_s,speed_hz,disk1.v\n0,1,0\n0.001,abc,0\n")
    sig("ragged-csv", "columns", "time_s,speed_hz,disk1.v\n0,1,0\n0.001,1\n")
    sig("duplicate-header", "header", "time_s,time_s,disk1.v\n0,1,0\n0.001,1,0\n")
    sig("time-backwards", "increasing", _csv(np.r_[np.arange(0, 2.5, 1e-3)[::-1]]))
    sig("too-short", "long", _csv(np.arange(0, 0.5, 1e-3)))
    sig("non-uniform-time", "uniform", _csv(np.cumsum(np.r_[0, np.tile([1e-3, 3e-3], 1500)])))
    sig("nan-sample", "nan", _csv(np.arange(0, 3, 1e-3), nan_at=100))
    sig("inf-sample", "inf", _csv(np.arange(0, 3, 1e-3), inf_at=10))
    sig("no-time-column", "time", _csv(np.arange(0, 3, 1e-3), time="t"))
    sig("no-speed-column", "speed", _csv(np.arange(0, 3, 1e-3), speed="rpm"))
    sig("garbage-wav", "wav", b"RIFF\x00\x00\x00\x00WAVEjunk", mode="raw")
    add("empty-npz", Case(d, "npz", args=["{tmp}/empty.npz", "--out", "{out}"],
                          prepare=lambda t: np.savez(t / "empty.npz")))
    add("npz-2d-array", Case(d, "1-d", args=["{tmp}/two_d.npz", "--out", "{out}"],
                             prepare=lambda t: np.savez(t / "two_d.npz", time_s=np.zeros((3, 3)))))
    add("npz-strings", Case(d, "numeric", args=["{tmp}/words.npz", "--out", "{out}"],
                            prepare=lambda t: np.savez(t / "words.npz", time_s=np.array(["a", "b"]))))
    add("speed-unit", Case(d, "speed unit", args=[rec, "--out", "{out}", "--speed-unit", "furlong/s"]))
    add("criticals-words", Case(d, "--criticals", args=[rec, "--out", "{out}", "--criticals", "low,high"]))
    add("criticals-negative", Case(d, "--criticals", args=[rec, "--out", "{out}", "--criticals", "-5,40"]))
    add("unknown-channel", Case(d, "disk9", args=[rec, "--out", "{out}", "--channel", "disk9.v"]))
    add("unknown-channels", Case(d, "channels", args=[rec, "--out", "{out}", "--channels", "a,b"]))
    add("unknown-tacho", Case(d, "tachometer", args=[rec, "--out", "{out}", "--tacho", "pulses"]))
    add("missing-detector", Case(d, "detector", args=[rec, "--out", "{out}", "--detector", "{tmp}/nope.json"]))
    add("garbage-detector", Case(d, "detector", args=[rec, "--out", "{out}", "--detector", "{tmp}/det.json"],
                                 prepare=lambda t: (t / "det.json").write_text("{not json")))
    add("detector-missing-fields", Case(d, "detector", args=[rec, "--out", "{out}", "--detector",
                                                              "{tmp}/det.json"],
                                        prepare=lambda t: (t / "det.json").write_text(json.dumps({"a": 1}))))
    add("out-is-a-file", Case(d, "existing file", args=[rec, "--out", "{tmp}/taken"],
                              prepare=lambda t: (t / "taken").write_text("keep me")))
    add("out-unwritable", Case(d, "writable", args=[rec, "--out", "/proc/rotorlab-nope/out"]))

    # reproduce
    r = "reproduce"
    add("unknown-chapter", Case(r, "chapter3", args=["--only", "chapter33", "--out", "{out}"]))
    add("out-is-a-file", Case(r, "existing file", args=["--only", "chapter3", "--out", "{tmp}/taken"],
                              prepare=lambda t: (t / "taken").write_text("keep me")))
    add("out-through-a-file", Case(r, "is a file", args=["--only", "chapter3", "--out", "{tmp}/taken/x"],
                                   prepare=lambda t: (t / "taken").write_text("keep me")))
    add("out-unwritable", Case(r, "writable", args=["--only", "chapter3", "--out", "/proc/rotorlab-nope"]))
    add("validation-md-directory", Case(r, "directory", args=["--only", "chapter3", "--out", "{out}",
                                                               "--validation-md", "{tmp}"]))
    add("validation-md-binary", Case(r, "utf-8", args=["--only", "chapter3", "--out", "{out}",
                                                        "--validation-md", "{tmp}/v.md"],
                                     prepare=lambda t: (t / "v.md").write_bytes(b"\xff\xfe\x00bin")))
    add("validation-md-through-file", Case(r, "is a file", args=["--only", "chapter3", "--out", "{out}",
                                                                  "--validation-md", "{tmp}/taken/v.md"],
                                           prepare=lambda t: (t / "taken").write_text("keep me")))
    add("validation-md-unwritable", Case(r, "writable", args=["--only", "chapter3", "--out", "{out}",
                                                               "--validation-md", "/proc/rotorlab-nope/v.md"]))

    # worker counts and option values checked before anything is created
    add("workers-zero", _valid("sweep", ["{cfg}", "--out", "{out}", "--workers", "0"], "workers"))
    add("batch-size-zero", _valid("sweep", ["{cfg}", "--out", "{out}", "--batch-size", "0"], "batch_size"))
    add("map-workers-zero", _mut("rub", "workers", ("set", "map.workers", 0)))
    add("sweep-workers-zero", Case("lobes", "workers", args=["{cfg}", "--out", "{out}", "--workers", "0"],
                                   config=copy.deepcopy(turning)))
    add("workers-zero", _valid("chatter", ["{cfg}", "--out", "{out}", "--workers", "0"], "--workers"))
    add("ppr-zero", Case(d, "pulses per revolution", args=[rec, "--out", "{out}", "--ppr", "0"]))
    add("wav-scale-zero", Case(d, "wav scale", args=[rec, "--out", "{out}", "--wav-scale", "0"]))
    add("wav-scale-nan", Case(d, "wav scale", args=[rec, "--out", "{out}", "--wav-scale", "nan"]))
    add("criticals-nan", Case(d, "--criticals", args=[rec, "--out", "{out}", "--criticals", "nan,40"]))
    add("criticals-empty", Case(d, "--criticals", args=[rec, "--out", "{out}", "--criticals", ","]))
    add("ross-flag-on-rotorlab-toml", _valid("modal", ["{cfg}", "--ross", "--out", "{out}"], "ross"))
    add("model-file-binary", _mut("runup", "utf-8", ("set", "model.file", "{tmp}/image.bin"),
                                  prepare=lambda t: (t / "image.bin").write_bytes(b"\x00\xff\xfe")))
    add("base-file-binary", _mut("sweep", "utf-8", ("del", "base"), ("set", "sweep.base", "image.bin"),
                                 prepare=lambda t: (t / "image.bin").write_bytes(b"\x00\xff\xfe")))

    # usage errors (click), any command
    add("usage-missing-argument", Case("modal", "missing argument", args=[]))
    add("usage-misspelt-option", Case("modal", "--out", args=["{cfg}", "--outt", "{out}"],
                                      config=_bundled("modal")))
    add("usage-int-option", Case("diagnose", "--ppr", args=[rec, "--out", "{out}", "--ppr", "two"]))
    add("usage-workers-word", Case("lobes", "--workers", args=["{cfg}", "--out", "{out}", "--workers", "many"],
                                   config=_bundled("lobes")))
    add("usage-extra-argument", Case("runup", "unexpected extra argument", args=["{cfg}", "{cfg}", "--out", "{out}"],
                                     config=_bundled("runup")))
    c.append(pytest.param(Case("", "modl", args=["modl", "x.toml"]), id="usage-misspelt-command"))
    return c


def _sig_name(name: str) -> str:
    ext = {"garbage-npz": ".npz", "truncated-npz": ".npz", "garbage-wav": ".wav",
           "wrong-extension": ".txt"}
    return "signal" + ext.get(name, ".csv")


def _csv(t, *, nan_at=None, inf_at=None, time="time_s", speed="speed_hz") -> str:
    """A small run-up record: time, speed ramp, one displacement channel."""
    t = np.asarray(t, float)
    x = 1e-5 * np.sin(2 * np.pi * 20 * t)
    if nan_at is not None:
        x[nan_at] = np.nan
    if inf_at is not None:
        x[inf_at] = np.inf
    rows = "\n".join(f"{a:.6f},{10 + 5 * a:.4f},{b:.6g}" for a, b in zip(t, x, strict=True))
    return f"{time},{speed},disk1.v\n{rows}\n"


CASES = [p for cmd in COMMANDS for p in _generic(cmd)] + _specific()


def _prepare(case: Case, tmp_path: Path) -> tuple[list[str], Path]:
    """Write the case's files into ``tmp_path``; return the argv and the --out directory."""
    cfg = tmp_path / case.cfg_name
    if case.config is not None:
        cfg.write_text(tomli_w.dumps(case.config).replace("{tmp}", str(tmp_path)), encoding="utf-8")
    elif case.text is not None:
        cfg.write_text(case.text, encoding="utf-8")
    elif case.raw is not None:
        cfg.write_bytes(case.raw)
    if case.prepare is not None:
        case.prepare(tmp_path)
    out = tmp_path / "out"
    subs = {"{cfg}": str(cfg), "{out}": str(out), "{tmp}": str(tmp_path)}
    args = [re.sub(r"\{cfg\}|\{out\}|\{tmp\}", lambda m: subs[m.group(0)], a) for a in case.args]
    return ([case.command] if case.command else []) + args, out


def _check(code: int, text: str, needle: str) -> None:
    assert code == 2, text
    assert "Traceback" not in text, text
    lines = [ln for ln in text.splitlines() if ln.startswith("error:")]
    assert len(lines) == 1, text
    message = text[text.index("error:"):]
    assert re.search(r"\bfix\b", message, re.IGNORECASE), message
    assert needle.lower() in message.lower(), (needle, message)


def _snapshot(tmp_path: Path) -> dict:
    return {p: p.read_bytes() for p in tmp_path.rglob("*") if p.is_file()}


@pytest.mark.parametrize("case", CASES)
def test_bad_input(case: Case, tmp_path):
    argv, out = _prepare(case, tmp_path)
    before = _snapshot(tmp_path)
    res = CliRunner().invoke(app, argv, env=case.env)
    _check(res.exit_code, res.output, case.needle)
    assert res.exception is None or isinstance(res.exception, SystemExit), repr(res.exception)
    assert not out.exists() or not any(out.iterdir()), sorted(out.rglob("*"))
    assert not list(tmp_path.glob(".rotorlab-*")), "a staging or probe directory was left behind"
    assert _snapshot(tmp_path) == before  # nothing written or changed anywhere


def test_catalogue_is_large_and_covers_every_command():
    ids = [p.id for p in CASES]
    assert len(ids) == len(set(ids))
    assert len(CASES) >= 150, len(CASES)
    covered = {p.values[0].command for p in CASES}
    registered = {cmd.name for cmd in app.registered_commands}
    assert registered <= covered, registered - covered


def _entry_point() -> list[str]:
    exe = Path(sys.executable).with_name("rotorlab")
    return [str(exe)] if exe.exists() else [sys.executable, "-c",
                                             "from rotorlab.cli.main import main; main()"]


@pytest.mark.parametrize("argv, needle", [
    (["modal", "{tmp}/image.toml", "--out", "{tmp}/out"], "utf-8"),
    (["sweep", "{tmp}/sweep.toml", "--out", "{tmp}/out", "--scheduler", "tcp://10.0.0.5"], "scheduler"),
], ids=["binary-config", "malformed-scheduler"])
def test_real_entry_point_prints_no_traceback(argv, needle, tmp_path):
    (tmp_path / "image.toml").write_bytes(b"\x89PNG\r\n\x1a\n\x00\x00\xff")
    (tmp_path / "sweep.toml").write_text(tomli_w.dumps(_sweep_cfg()), encoding="utf-8")
    args = [a.replace("{tmp}", str(tmp_path)) for a in argv]
    proc = subprocess.run(_entry_point() + args, capture_output=True, text=True, timeout=60)
    _check(proc.returncode, proc.stdout + proc.stderr, needle)
    assert proc.stdout == ""  # the error goes to stderr
    assert not (tmp_path / "out").exists()


# -- help and version (issue 16: rich markup swallowed the [table] names) -----------------------
def test_version():
    from rotorlab import __version__

    res = CliRunner().invoke(app, ["--version"])
    assert res.exit_code == 0 and res.output.strip() == f"rotorlab {__version__}"


def test_root_help_shows_the_ml_install_hint_and_table_names():
    res = CliRunner().invoke(app, ["--help"])
    assert res.exit_code == 0
    text = " ".join(res.output.split())
    assert 'pip install -c constraints.txt -e ".[ml]"' in text
    assert "[rotor]" in text and "[lobes.sweep]" in text


@pytest.mark.parametrize("command", sorted(cmd.name for cmd in app.registered_commands))
def test_help_keeps_every_table_name(command):
    # Reference: the help text as written in the source; every "[table]" it names must be
    # printed (none swallowed as markup) and no escaping backslash may show.
    import inspect

    from typer.models import ParameterInfo

    info = next(c for c in app.registered_commands if c.name == command)
    sources = [info.help or inspect.getdoc(info.callback) or ""]
    sources += [p.default.help or "" for p in inspect.signature(info.callback).parameters.values()
                if isinstance(p.default, ParameterInfo)]
    names = set(re.findall(r"\[\[?[a-z_]+(?:\.[a-z_]+)*\]\]?", " ".join(sources)))
    res = CliRunner().invoke(app, [command, "--help"], terminal_width=200)
    assert res.exit_code == 0
    printed = " ".join(res.output.split())
    assert "\\[" not in printed
    for name in names:
        assert name in printed, (name, printed)
    if command == "lobes":
        assert "[lobes.sweep]" in printed and "[lobes]" in printed
    if command == "modal":
        assert "[rotor]" in printed and "[modal]" in printed
