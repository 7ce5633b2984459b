"""Frozen, validated specifications with units.

A *spec* is the validated description of something to model or analyse: parameters in SI
units, checked once when the spec is built. Specs are immutable (``frozen``); change one with
:meth:`Spec.replace`, which validates again.

Fields declare their unit and constraints next to the name, as data::

    class Disk(Spec):
        mass: Annotated[float, Unit("kg"), Field(gt=0)]

A config file may then give ``mass = 5`` (taken in kg) or ``mass = "5000 g"``.
Unknown keys are rejected with a close-match suggestion; every problem is reported as
*what / expected / got / fix* in one :class:`~rotorlab.core.errors.ParameterError`.
"""

from __future__ import annotations

import difflib
import json
import re
import types
import typing
from dataclasses import dataclass
from pathlib import Path
from typing import Any, ClassVar

from pydantic import BaseModel, ConfigDict, ValidationError
from pydantic._internal._model_construction import ModelMetaclass
from pydantic_core import core_schema

from rotorlab.core.errors import ConfigError, ParameterError, message
from rotorlab.core.units import to_unit


@dataclass(frozen=True)
class Unit:
    """Annotation marking a float field with its SI (or speed) unit.

    Values given as strings with units are converted by :func:`rotorlab.core.units.to_unit`.

    Parameters
    ----------
    unit : str
        The unit the field is stored in (``"m"``, ``"kg"``, ``"N/m^1.5"``, ``"Hz"``...).
    """

    unit: str

    def __get_pydantic_core_schema__(self, source, handler):
        unit = self.unit

        def convert(value, info):
            name = info.field_name or "value"
            if isinstance(value, (list, tuple)):
                return [to_unit(v, unit, name) for v in value]
            return to_unit(value, unit, name)

        return core_schema.with_info_before_validator_function(convert, handler(source))

    def __get_pydantic_json_schema__(self, schema, handler):
        out = handler(schema)
        out["unit"] = self.unit
        return out


class _SpecMeta(ModelMetaclass):
    """Turn validation errors of a top-level construction into one :class:`ParameterError`.

    Done in the metaclass (not ``__init__``) so that nested specs keep the full field path.
    """

    def __call__(cls, *args, **kwargs):
        try:
            return super().__call__(*args, **kwargs)
        except ValidationError as exc:
            raise ParameterError(format_validation_error(exc, cls)) from None


class Spec(BaseModel, metaclass=_SpecMeta):
    """Base class of all rotorlab specs: frozen, no unknown fields, readable errors."""

    model_config = ConfigDict(frozen=True, extra="forbid", validate_default=True,
                              allow_inf_nan=False)

    #: Example value shown in "fix" hints for missing fields, keyed by field name.
    _examples: ClassVar[dict[str, str]] = {}

    # -- construction -------------------------------------------------------------------
    @classmethod
    def from_dict(cls, data: dict[str, Any], *, source: str | None = None):
        """Build the spec from a plain mapping (for example a parsed TOML table).

        Parameters
        ----------
        data : dict
            Field values; quantities may be strings with units.
        source : str, optional
            Where the data came from (a file name), prefixed to error messages.

        Raises
        ------
        ParameterError
            With one line per problem found.
        """
        if not isinstance(data, dict):
            raise ParameterError(f"{cls.__name__} expects a table of fields, got {data!r}")
        try:
            return cls(**data)
        except ParameterError as exc:
            if source:
                raise ConfigError(f"{source}: {exc}") from None
            raise

    @classmethod
    def from_toml(cls, path: str | Path, section: str | None = None):
        """Read the spec from a TOML file (optionally one top-level table of it).

        Raises
        ------
        ConfigError
            If the file is missing, is not valid TOML, lacks ``section``, or holds an
            invalid spec.
        """
        data = read_toml(path)
        if section is not None:
            if section not in data:
                raise ConfigError(_missing_section(path, section, data))
            data = data[section]
        return cls.from_dict(data, source=str(path))

    def replace(self, **changes: Any):
        """Return a validated copy with some fields changed."""
        merged = {**self.model_dump(), **changes}
        return type(self)(**merged)

    def to_json(self) -> str:
        """Serialise to JSON (SI floats), including the spec type for reloading."""
        return json.dumps({"type": type(self).__name__, "spec": self.model_dump(mode="json")})

    def to_dict(self) -> dict[str, Any]:
        """Return a JSON-safe dict of the fields."""
        return self.model_dump(mode="json")


def read_toml(path: str | Path) -> dict[str, Any]:
    """Parse a TOML file, turning I/O, encoding and syntax problems into :class:`ConfigError`.

    Also rejects non-finite numbers (``inf``, ``nan``) anywhere in the file: no rotorlab
    quantity can be infinite, and a NaN would only surface later as a numerical failure.
    """
    import tomllib

    p = Path(path)
    if p.is_dir():
        raise ConfigError(message(f"The config file '{p}'", "a TOML file", "a directory",
                                  "give the path of the .toml file inside it."))
    if not p.is_file():
        raise ConfigError(
            f"The config file '{p}' must exist. Got no such file. "
            "Fix: check the path (see `rotorlab --help` for bundled examples)."
        )
    try:
        raw = p.read_bytes()
    except OSError as exc:
        raise ConfigError(message(f"The config file '{p}'", "readable", exc.strerror or str(exc),
                                  "check the file's permissions.")) from None
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = raw[:exc.start].count(b"\n") + 1
        raise ConfigError(message(
            f"The config file '{p}'", "UTF-8 text (TOML)",
            f"a non-UTF-8 byte 0x{raw[exc.start]:02x} on line {line}",
            "save the file as UTF-8, or check that this is the config and not a binary file."
        )) from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(
            f"The config file '{p}' must be valid TOML. Got a syntax error: {exc}. "
            "Fix: correct the line named above (strings with units need quotes: \"20 um\")."
        ) from None
    if not data:
        raise ConfigError(message(f"The config file '{p}'", "a TOML file with tables",
                                  "an empty file" if not text.strip() else "only comments",
                                  "write the tables of the command, e.g. copy a bundled "
                                  "example from src/rotorlab/data/."))
    bad = _non_finite(data)
    if bad is not None:
        key, value = bad
        raise ConfigError(message(f"{p}: The value of '{key}'", "a finite number", value,
                                  f"give a finite value for '{key}' (inf and nan are not "
                                  "accepted anywhere in a config)."))
    return data


def _non_finite(obj, path: str = "") -> tuple[str, float] | None:
    """First ``(dotted key, value)`` holding a non-finite float in a parsed TOML tree."""
    import math

    if isinstance(obj, float):
        return None if math.isfinite(obj) else (path or "value", obj)
    if isinstance(obj, dict):
        for k, v in obj.items():
            found = _non_finite(v, f"{path}.{k}" if path else str(k))
            if found:
                return found
    elif isinstance(obj, list):
        for i, v in enumerate(obj):
            found = _non_finite(v, f"{path}[{i}]")
            if found:
                return found
    return None


def missing_table_message(path, section: str, data: dict, alternative: str = "") -> str:
    """Message for a missing top-level table; names the right table, not the user's typo.

    Parameters
    ----------
    path : path
        The config file.
    section : str
        The table that is required (``"rotor"``).
    data : dict
        The parsed file.
    alternative : str
        Appended to the fix (e.g. ``" or pass --ross for a ROSS file"``).
    """
    close = difflib.get_close_matches(section, list(data), n=1)
    if close:
        return (f"The config file '{path}' must contain a [{section}] table. Got a table "
                f"[{close[0]}] instead (tables {sorted(data)}). Fix: rename [{close[0]}] to "
                f"[{section}]{alternative}.")
    return (f"The config file '{path}' must contain a [{section}] table. Got tables "
            f"{sorted(data)}. Fix: add a [{section}] table{alternative}.")


_missing_section = missing_table_message


# -- error formatting -------------------------------------------------------------------
def _loc_to_path(loc: tuple) -> str:
    out = ""
    for part in loc:
        if isinstance(part, int):
            out += f"[{part}]"
        else:
            out += ("." if out else "") + str(part)
    return out


def _unwrap(tp):
    """Reduce an annotation to the spec class (or item type) it refers to."""
    origin = typing.get_origin(tp)
    if origin is typing.Annotated:
        return _unwrap(typing.get_args(tp)[0])
    if origin in (typing.Union, types.UnionType):
        args = [a for a in typing.get_args(tp) if a is not type(None)]
        for a in args:
            u = _unwrap(a)
            if isinstance(u, type) and issubclass(u, BaseModel):
                return u
        return _unwrap(args[0]) if args else tp
    return tp


def _models_in(tp) -> list:
    """The spec classes an annotation can hold (several for a union), through list/dict/Optional."""
    origin = typing.get_origin(tp)
    if origin is typing.Annotated:
        return _models_in(typing.get_args(tp)[0])
    if origin in (typing.Union, types.UnionType):
        return [m for a in typing.get_args(tp) if a is not type(None) for m in _models_in(a)]
    if origin in (list, tuple, dict, typing.Sequence):
        args = [a for a in typing.get_args(tp) if a is not Ellipsis]
        return _models_in(args[-1]) if args else []
    return [tp] if isinstance(tp, type) and issubclass(tp, BaseModel) else []


def _tag_of(model) -> set[str]:
    """Names pydantic uses for a union member in an error location (class name, literal tag)."""
    tags = {model.__name__}
    for field in model.model_fields.values():
        if typing.get_origin(field.annotation) is typing.Literal:
            tags.update(str(v) for v in typing.get_args(field.annotation))
    return tags


def _resolve(root: type, loc: tuple) -> tuple[tuple, Any]:
    """Follow ``loc`` from ``root``: the location without union tags and the model owning its end.

    Pydantic puts the chosen member of a union into the location (``process.milling.n_teeth``);
    the member is taken as the model and the tag dropped (``process.n_teeth`` of MillingSpec).
    """
    cls: Any = root
    clean: list = []
    candidates: list = []
    for i, part in enumerate(loc):
        last = i == len(loc) - 1
        if candidates and isinstance(part, str):
            hit = [m for m in candidates if part in _tag_of(m)]
            if hit:
                cls, candidates = hit[0], []
                continue
        if candidates:
            cls, candidates = candidates[0], []
        clean.append(part)
        if last or isinstance(part, int):
            continue
        if not (isinstance(cls, type) and issubclass(cls, BaseModel)):
            cls = None
            continue
        field = cls.model_fields.get(part)
        models = _models_in(field.annotation) if field is not None else []
        if len(models) == 1:
            cls = models[0]
        elif models:
            candidates = models
        else:
            cls = None
    return tuple(clean), (cls if isinstance(cls, type) and issubclass(cls, BaseModel) else None)


def _model_at(root: type, loc: tuple):
    """Find the model class that owns the last element of ``loc``."""
    return _resolve(root, loc)[1]


def _find_unit(tp) -> str | None:
    """Search an annotation (``Annotated``, ``Optional``, ``list`` ...) for a :class:`Unit`."""
    if typing.get_origin(tp) is typing.Annotated:
        for meta in typing.get_args(tp)[1:]:
            if isinstance(meta, Unit):
                return meta.unit
    for arg in typing.get_args(tp):
        found = _find_unit(arg)
        if found:
            return found
    return None


def _field_unit(model, name) -> str | None:
    if model is None or name not in model.model_fields:
        return None
    field = model.model_fields[name]
    for meta in field.metadata:
        if isinstance(meta, Unit):
            return meta.unit
    return _find_unit(field.annotation)


_CONSTRAINTS = {
    "greater_than": ("gt", ">"),
    "greater_than_equal": ("ge", ">="),
    "less_than": ("lt", "<"),
    "less_than_equal": ("le", "<="),
}


#: Problems listed in one error message; the rest are counted.
MAX_ERROR_LINES = 12


def format_validation_error(exc: ValidationError, root: type) -> str:
    """Turn a pydantic ``ValidationError`` into rotorlab's what/expected/got/fix lines."""
    lines = []
    listed: set[str] = set()  # tables whose allowed keys were listed already
    errors = exc.errors()
    resolved = [_resolve(root, tuple(e["loc"])) if e["loc"] else ((), root) for e in errors]
    # a misspelt key (or table) also makes the right one "missing": report the typo once
    renamed = set()
    for err, (loc, model) in zip(errors, resolved, strict=True):
        if err["type"] == "extra_forbidden" and model is not None and loc:
            close = difflib.get_close_matches(str(loc[-1]), sorted(model.model_fields), n=1,
                                              cutoff=0.5)
            if close:
                renamed.add((loc[:-1], close[0]))
    for err, (loc, model) in zip(errors, resolved, strict=True):
        path = _loc_to_path(loc) or root.__name__
        name = loc[-1] if loc and isinstance(loc[-1], str) else None
        unit = _field_unit(model, name) if name else None
        ustr = f" ({unit})" if unit else ""
        kind = err["type"]
        got = err.get("input")
        owner = model.__name__ if model is not None else root.__name__
        if kind in ("missing", "union_tag_not_found") and (loc[:-1], name) in renamed:
            continue  # a consequence of the typo ([lobes.proces] leaves 'process' without a tag)
        if kind == "extra_forbidden":
            allowed = sorted(model.model_fields) if model is not None else []
            close = difflib.get_close_matches(str(name), allowed, n=1, cutoff=0.5)
            what = "table" if isinstance(got, dict) or (
                isinstance(got, list) and got and all(isinstance(g, dict) for g in got)) else "key"
            if close:
                lines.append(f"Unknown {what} '{path}' in {owner}: did you mean '{close[0]}'? "
                             f"Fix: rename '{name}' to '{close[0]}'.")
            elif owner in listed:  # the allowed keys once per table keep the message short
                lines.append(f"Unknown {what} '{path}' in {owner} (allowed keys above). "
                             f"Fix: remove or rename it.")
            else:
                listed.add(owner)
                lines.append(f"Unknown {what} '{path}' in {owner}: allowed keys: "
                             f"{', '.join(allowed) or '(none)'}. Fix: remove or rename it.")
        elif kind in ("literal_error", "enum"):
            expected = str(err.get("ctx", {}).get("expected", ""))
            options = re.findall(r"'([^']*)'", expected)
            close = difflib.get_close_matches(str(got), options, n=1)
            hint = f"did you mean '{close[0]}'? " if close else ""
            lines.append(f"The field '{path}' of {owner} must be one of {expected}. Got {got!r}. "
                         f"Fix: {hint}write {name} = \"{close[0] if close else options[0] if options else ''}\".")
        elif kind == "union_tag_invalid":
            ctx = err.get("ctx", {})
            tag_key = str(ctx.get("discriminator", "")).strip("'")
            options = re.findall(r"'([^']*)'", str(ctx.get("expected_tags", "")))
            close = difflib.get_close_matches(str(ctx.get("tag")), options, n=1)
            hint = f"did you mean '{close[0]}'? " if close else ""
            lines.append(f"The '{tag_key}' of the '{path}' table must be one of {ctx.get('expected_tags')}. "
                         f"Got {ctx.get('tag')!r}. Fix: {hint}write {tag_key} = "
                         f"\"{close[0] if close else options[0] if options else ''}\".")
        elif kind in ("bool_parsing", "bool_type"):
            lines.append(f"The field '{path}' of {owner} must be true or false. Got {got!r}. "
                         f"Fix: write {name} = true or {name} = false (no quotes).")
        elif kind in ("list_type", "tuple_type"):
            tables = isinstance(got, dict)
            lines.append(f"The field '{path}' of {owner} must be a list. Got {got!r}. Fix: "
                         + (f"write [[...{name}]] (double brackets) for each entry of a list of "
                            "tables." if tables else f"write {name} = [value, value, ...]."))
        elif kind in ("model_type", "model_attributes_type", "dict_type"):
            lines.append(f"The field '{path}' of {owner} must be a table. Got {got!r}. Fix: write "
                         f"it as a [...{name}] table (or an inline table {name} = {{ key = value }}).")
        elif kind in ("string_type", "str_type"):
            lines.append(f"The field '{path}' of {owner} must be a string. Got {got!r}. Fix: put "
                         f"the value in quotes: {name} = \"...\".")
        elif kind == "finite_number":
            lines.append(f"The field '{path}' of {owner} must be a finite number{ustr}. "
                         f"Got {got!r}. Fix: give a finite value{ustr}.")
        elif kind == "missing" and loc and isinstance(loc[-1], int):  # a short tuple
            whole = _loc_to_path(loc[:-1])
            lines.append(f"The field '{whole}' of {owner} must have more items: item "
                         f"[{loc[-1]}] is missing. Got too few values. Fix: give every item of "
                         f"'{whole}' (see the field's documentation or a bundled example).")
        elif kind == "missing":
            lines.append(f"The field '{path}' of {owner} is required{ustr}. Got nothing. "
                         f"Fix: add '{name}' to the {owner} table.")
        elif kind in _CONSTRAINTS:
            key, sym = _CONSTRAINTS[kind]
            bound = err.get("ctx", {}).get(key)
            lines.append(f"The field '{path}' of {owner} must be a number {sym} {bound}{ustr}. "
                         f"Got {got!r}. Fix: give a value {sym} {bound}{ustr}.")
        elif kind in ("value_error", "assertion_error"):
            msg = str(err.get("ctx", {}).get("error", err["msg"]))
            if name and f"The '{name}' field" in msg:
                lines.append(msg.replace(f"The '{name}' field", f"The field '{path}'"))
            else:
                lines.append(f"{path}: {msg}" if loc else msg)
        elif kind in ("float_parsing", "float_type", "int_parsing", "int_type"):
            lines.append(f"The field '{path}' of {owner} must be a number{ustr}. Got {got!r}. "
                         f"Fix: write a number, or a quoted value with a unit like \"1 {unit or 'm'}\".")
        else:
            lines.append(f"The field '{path}' of {owner} is invalid: {err['msg']}. Got {got!r}. "
                         "Fix: see the field's documentation.")
    if len(lines) > MAX_ERROR_LINES:  # e.g. a dropped [table] header: every key is unknown
        rest = len(lines) - MAX_ERROR_LINES + 1
        lines = lines[:MAX_ERROR_LINES - 1] + [
            f"... and {rest} more problems. Fix: correct the ones above first (a missing or "
            "misspelt [table] header makes every key under it unknown)."]
    return "\n".join(lines)
