"""Property-based tests and a bounded fuzz run of the config loader (issue 17).

The loader is :func:`rotorlab.core.spec.read_toml` + ``Spec.from_dict`` / ``Spec.from_toml``
of the specs the commands use. Starting from the bundled configurations, hypothesis deletes
keys, replaces values by values of any TOML type (numbers of any size, strings with and
without units, tables, arrays), adds unknown and misspelt keys, and edits the TOML text.

Properties checked (references: the loader's contract in ``rotorlab.core.spec`` — "every
problem is reported as what / expected / got / fix in one ParameterError" — and the
idempotence of validation):

* any input gives a valid spec or one :class:`ParameterError` (``ConfigError`` for files)
  whose message is clear (non-empty, names a field, says how to fix it, no pydantic URL or
  traceback), never another exception from inside;
* a valid spec round-trips: ``from_dict(spec.to_dict()) == spec`` and through TOML text;
* a bundled config loads unchanged (the fuzz starts from valid inputs).

The fuzz run has a fixed budget (``max_examples`` per target, no per-example deadline) and
is marked slow; it stays well under a minute on two cores.
"""

from __future__ import annotations

import copy
import importlib
import os
import re
import tomllib
from importlib.resources import files

import pytest
import tomli_w
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from rotorlab.core.errors import ParameterError
from rotorlab.core.spec import read_toml

#: (spec class, bundled file, table) — the specs behind the commands.
TARGETS = [
    ("rotorlab.rotor.spec:RotorSpec", "chapter3_rotor.toml", "rotor"),
    ("rotorlab.machining.spec:LobesSpec", "lobes_milling_benchmark.toml", "lobes"),
    ("rotorlab.machining.spec:LobesSpec", "lobes_turning_ch7.toml", "lobes"),
    ("rotorlab.avc.design:AvcSpec", "avc_chapter5.toml", "avc"),
    ("rotorlab.machining.turning_control.spec:TurningControlSpec", "turning_chapter7.toml",
     "turning"),
    ("rotorlab.machining.boring_control.spec:BoringControlSpec", "boring_chapter8.toml",
     "boring"),
    ("rotorlab.machining.ballscrew.spec:BallScrewStudySpec", "ballscrew_chapter6.toml",
     "ballscrew"),
    ("rotorlab.rotor.dmsdm:DmsdmSpec", "chapter3_dmsdm.toml", "dmsdm_tuned"),
]
IDS = [f"{t[1]}[{t[2]}]" for t in TARGETS]
#: The fuzz budget: examples per fuzz test (per spec for the mutation fuzz). Raise it for a
#: longer local run: ROTORLAB_FUZZ_EXAMPLES=1000 pytest tests/core/test_spec_properties.py
BUDGET = int(os.environ.get("ROTORLAB_FUZZ_EXAMPLES", "60"))


def _cls(path: str):
    mod, name = path.split(":")
    return getattr(importlib.import_module(mod), name)


def _bundled(fname: str, section: str | None) -> dict:
    with files("rotorlab.data").joinpath(fname).open("rb") as fh:
        data = tomllib.load(fh)
    return data[section] if section else data


def _no_none(tree):
    """TOML has no null: drop the keys whose value is None (a field left at its default)."""
    if isinstance(tree, dict):
        return {k: _no_none(v) for k, v in tree.items() if v is not None}
    if isinstance(tree, list):
        return [_no_none(v) for v in tree]
    return tree


def assert_clear(exc: BaseException) -> None:
    """One clear ParameterError: what / expected / got / fix, no internals."""
    assert isinstance(exc, ParameterError), f"{type(exc).__name__}: {exc}"
    text = str(exc)
    assert text.strip(), "empty message"
    assert "Traceback" not in text and "errors.pydantic.dev" not in text, text
    assert "Fix" in text or "fix" in text or "did you mean" in text.lower(), text
    assert len(text) < 3000, text[:300]
    # a field path, not a Python value, is named (a key the input itself calls 'None' aside)
    assert "'None'" not in re.sub(r"(key|table|rename) 'None'", "", text), text


# -- values and mutations -------------------------------------------------------------------
scalars = st.one_of(
    st.integers(min_value=-(2**63), max_value=2**63 - 1),
    st.floats(allow_nan=False, allow_infinity=False),
    st.booleans(),
    st.text(max_size=12),
    st.builds(lambda x, u: f"{x!r} {u}", st.floats(allow_nan=False, allow_infinity=False),
              st.sampled_from(["m", "mm", "um", "kg", "Hz", "rpm", "rad/s", "N/m", "Pa", "s",
                               "N", "deg", "banana", "", "m/s^2", "kg*m^2"])),
)
values = st.recursive(scalars, lambda inner: st.one_of(
    st.lists(inner, max_size=3),
    st.dictionaries(st.text(min_size=1, max_size=6), inner, max_size=3)), max_leaves=6)


def _paths(node, prefix=()):
    """Every (path, value) in a nested dict/list tree."""
    yield prefix, node
    if isinstance(node, dict):
        for k, v in node.items():
            yield from _paths(v, (*prefix, k))
    elif isinstance(node, list):
        for i, v in enumerate(node):
            yield from _paths(v, (*prefix, i))


def _parent(tree, path):
    node = tree
    for p in path[:-1]:
        node = node[p]
    return node


@st.composite
def mutated(draw, base: dict):
    """``base`` with 1-3 random mutations (a deep copy)."""
    tree = copy.deepcopy(base)
    for _ in range(draw(st.integers(1, 3))):
        paths = [p for p, _ in _paths(tree) if p]
        if not paths:
            break
        path = draw(st.sampled_from(paths))
        parent, key = _parent(tree, path), path[-1]
        op = draw(st.sampled_from(["delete", "replace", "unknown", "misspell", "scale"]))
        if op == "delete":
            del parent[key]
        elif op == "replace":
            parent[key] = draw(values)
        elif op == "unknown" and isinstance(parent, dict):
            parent[draw(st.text(min_size=1, max_size=8))] = draw(values)
        elif op == "misspell" and isinstance(parent, dict) and isinstance(key, str):
            parent[key[:-1] + draw(st.sampled_from("xyz_"))] = parent.pop(key)
        elif op == "scale" and isinstance(parent[key], (int, float)) \
                and not isinstance(parent[key], bool):
            parent[key] = parent[key] * draw(st.sampled_from([-1, 0, 1e-30, 1e30, 1e300]))
    return tree


def _load_or_clear_error(cls, data):
    try:
        return cls.from_dict(data, source="fuzz.toml")
    except ParameterError as exc:
        assert_clear(exc)
        return None


# -- properties -----------------------------------------------------------------------------
@pytest.mark.parametrize("target", TARGETS, ids=IDS)
def test_bundled_config_round_trips(target):
    """Reference: validation is idempotent — a spec's SI dict validates to the same spec."""
    cls = _cls(target[0])
    spec = cls.from_dict(_bundled(target[1], target[2]))
    assert cls.from_dict(spec.to_dict()) == spec
    assert cls.from_dict(tomllib.loads(tomli_w.dumps(_no_none(spec.to_dict())))) == spec


@pytest.mark.slow
@pytest.mark.parametrize("target", TARGETS, ids=IDS)
def test_fuzz_mutated_configs_give_a_spec_or_one_clear_error(target):
    """Fixed budget: BUDGET mutated configs per spec (60: 8 specs in about 20 s)."""
    cls = _cls(target[0])
    base = _bundled(target[1], target[2])

    @settings(max_examples=BUDGET, deadline=None, database=None,
              suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
    @given(data=mutated(base))
    def run(data):
        spec = _load_or_clear_error(cls, data)
        if spec is not None:  # a valid spec round-trips
            assert cls.from_dict(spec.to_dict()) == spec

    run()


@pytest.mark.slow
@settings(max_examples=2 * BUDGET, deadline=None, database=None,
          suppress_health_check=[HealthCheck.too_slow])
@given(data=st.dictionaries(st.text(min_size=1, max_size=8), values, max_size=4),
       target=st.sampled_from(TARGETS))
def test_any_toml_table_gives_a_spec_or_one_clear_error(data, target):
    _load_or_clear_error(_cls(target[0]), data)


#: Edits of a TOML text: (operation, where, where else / how much, junk), positions as
#: fractions of the length, so that the draws do not depend on the text (stable shrinking).
edits = st.lists(st.tuples(st.sampled_from(["drop", "dup", "cut", "junk", "swap"]),
                           st.floats(0, 1, exclude_max=True), st.floats(0, 1, exclude_max=True),
                           st.text(max_size=6)), min_size=1, max_size=3)


def _edit_text(text: str, ops) -> str:
    lines = text.splitlines()
    for op, a, b, junk in ops:
        if not lines:
            break
        i = int(a * len(lines))
        if op == "drop":
            del lines[i]
        elif op == "dup":
            lines.insert(i, lines[i])
        elif op == "cut":
            lines[i] = lines[i][:int(b * len(lines[i]))]
        elif op == "junk":
            lines[i] = lines[i] + junk
        else:
            j = int(b * len(lines))
            lines[i], lines[j] = lines[j], lines[i]
    return "\n".join(lines) + "\n"


@pytest.mark.slow
@settings(max_examples=3 * BUDGET, deadline=None, database=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])
@given(target=st.sampled_from(TARGETS), ops=edits)
def test_fuzz_edited_toml_files_give_a_spec_or_one_clear_error(tmp_path, target, ops):
    """The TOML text itself is edited (lines dropped, duplicated, cut, swapped, junk added)."""
    cls, fname, section = _cls(target[0]), target[1], target[2]
    text = files("rotorlab.data").joinpath(fname).read_text(encoding="utf-8")
    path = tmp_path / "fuzz.toml"
    path.write_text(_edit_text(text, ops), encoding="utf-8")
    try:
        if section is None:
            cls.from_dict(read_toml(path), source=str(path))
        else:
            cls.from_toml(path, section=section)
    except ParameterError as exc:
        assert_clear(exc)


@pytest.mark.slow
@settings(max_examples=3 * BUDGET, deadline=None, database=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])
@given(raw=st.one_of(st.binary(max_size=200),
                     st.text(max_size=200).map(lambda s: s.encode("utf-8"))))
def test_fuzz_any_bytes_are_read_or_one_clear_error(tmp_path, raw):
    path = tmp_path / "fuzz.toml"
    path.write_bytes(raw)
    try:
        data = read_toml(path)
    except ParameterError as exc:
        assert_clear(exc)
    else:
        assert isinstance(data, dict) and data
