"""Generate the configuration reference (``reference/config.md``) from the pydantic specs.

Every :class:`rotorlab.core.spec.Spec` subclass in the package gets a table of its fields:
TOML key, type, unit, allowed range, default and the description from its numpydoc
``Parameters`` section. Nothing is typed by hand except which command reads which table.

Run ``python docs/gen_config_reference.py > config.md`` to see the page; ``mkdocs build`` makes
it through ``docs/hooks/generate.py`` (it is not a file in ``docs/``).
"""

from __future__ import annotations

import importlib
import inspect
import pkgutil
import re
import types
import typing
from typing import Annotated, Any, Literal, Union

#: command -> [(TOML table, "module:Class")]; the tables each command reads.
COMMANDS: dict[str, list[tuple[str, str]]] = {
    "rotorlab modal": [("[rotor]", "rotorlab.rotor.spec:RotorSpec"),
                       ("[modal]", "rotorlab.cli.modal:ModalStudySpec")],
    "rotorlab unbalance": [("[rotor]", "rotorlab.rotor.spec:RotorSpec"),
                           ("[unbalance]", "rotorlab.cli.unbalance:UnbalanceStudySpec")],
    "rotorlab runup": [("[runup]", "rotorlab.rotor.runup.simulate:RunupSpec"),
                       ("[bearing]", "rotorlab.rotor.bearing:BallBearingSpec"),
                       ("[crack]", "rotorlab.rotor.crack:BreathingCrackSpec"),
                       ("[controller]", "rotorlab.rotor.runup.simulate:FeedbackControllerSpec"),
                       ("[spectrogram]", "rotorlab.rotor.runup.config:SpectrogramOptions")],
    "rotorlab rub": [("[rub]", "rotorlab.rotor.rub:RubSpec")],
    "rotorlab lobes": [("[lobes]", "rotorlab.machining.spec:LobesSpec")],
    "rotorlab avc": [("[avc]", "rotorlab.avc.design:AvcSpec")],
    "rotorlab ballscrew": [("[ballscrew]", "rotorlab.machining.ballscrew.spec:BallScrewStudySpec")],
    "rotorlab turning": [("[turning]",
                          "rotorlab.machining.turning_control.spec:TurningControlSpec")],
    "rotorlab boring": [("[boring]", "rotorlab.machining.boring_control.spec:BoringControlSpec")],
    "rotorlab chatter": [("(whole file)", "rotorlab.machining.chatter_config:ChatterConfig")],
}

_SKIP_MODULES = ("rotorlab.cli.entry", "rotorlab.cli.main")


def spec_classes() -> list[type]:
    """Import every rotorlab module that imports cleanly and return the Spec subclasses."""
    import rotorlab
    from rotorlab.core.spec import Spec

    for info in pkgutil.walk_packages(rotorlab.__path__, "rotorlab."):
        if info.name.startswith(_SKIP_MODULES):
            continue
        try:
            importlib.import_module(info.name)
        except Exception:  # optional extras (torch, ...) missing: their specs are skipped
            continue
    seen, out, todo = set(), [], list(Spec.__subclasses__())
    while todo:
        cls = todo.pop()
        if cls in seen:
            continue
        seen.add(cls)
        todo.extend(cls.__subclasses__())
        if cls.__module__.startswith("rotorlab.") and not cls.__name__.startswith("_"):
            out.append(cls)
    return sorted(out, key=lambda c: (c.__module__, c.__name__))


def anchor(cls: type) -> str:
    """The heading anchor of a class's table."""
    return f"{cls.__module__}.{cls.__name__}".replace(".", "-").lower()


def _unit(annotation) -> str | None:
    from rotorlab.core.spec import Unit

    if typing.get_origin(annotation) is Annotated:
        for meta in annotation.__metadata__:
            if isinstance(meta, Unit):
                return meta.unit
    for arg in typing.get_args(annotation):
        found = _unit(arg)
        if found:
            return found
    return None


def _bounds(metadata) -> list[str]:
    out = []
    for meta in metadata:
        for attr, sym in (("gt", ">"), ("ge", ">="), ("lt", "<"), ("le", "<="),
                          ("min_length", "length >="), ("max_length", "length <=")):
            value = getattr(meta, attr, None)
            if value is not None:
                out.append(f"{sym} {value:g}" if isinstance(value, float) else f"{sym} {value}")
        if getattr(meta, "multiple_of", None) is not None:
            out.append(f"multiple of {meta.multiple_of}")
    return out


def _nested_bounds(annotation) -> list[str]:
    out = []
    if typing.get_origin(annotation) is Annotated:
        out += _bounds(annotation.__metadata__)
    for arg in typing.get_args(annotation):
        if not isinstance(arg, (str, int, float)):
            out += _nested_bounds(arg)
    return out


def type_name(annotation, links: dict[type, str]) -> str:
    """A readable type: ``float``, ``list[DiskSpec]``, ``"a" | "b"``, with links to specs."""
    origin = typing.get_origin(annotation)
    if origin is Annotated:
        return type_name(annotation.__origin__, links)
    if origin is Literal:
        return " | ".join(f'`{a!r}`'.replace("'", '"') for a in typing.get_args(annotation))
    if origin in (Union, types.UnionType):
        return " | ".join(type_name(a, links) for a in typing.get_args(annotation))
    if origin is not None:
        args = ", ".join(type_name(a, links) for a in typing.get_args(annotation))
        return f"{getattr(origin, '__name__', str(origin))}[{args}]"
    if annotation is type(None):
        return "none"
    if isinstance(annotation, type):
        if annotation in links:
            return f"[{annotation.__name__}](#{links[annotation]})"
        return annotation.__name__
    return str(annotation).replace("typing.", "")


def _default(field) -> str:
    from pydantic_core import PydanticUndefined

    if field.default is PydanticUndefined:
        if field.default_factory is not None:
            try:
                value = field.default_factory()
            except TypeError:
                return "(computed)"
            return _fmt(value)
        return "**required**"
    return _fmt(field.default)


def _fmt(value: Any) -> str:
    if value is None:
        return "none"
    if hasattr(value, "model_dump"):
        return "(defaults)"
    if isinstance(value, float):
        return f"`{value:g}`"
    if isinstance(value, str):
        return f'`"{value}"`'
    if isinstance(value, bool):
        return f"`{str(value).lower()}`"
    text = repr(value)
    return f"`{text}`" if len(text) < 60 else f"`{text[:57]}...`"


def parameter_docs(cls: type) -> dict[str, str]:
    """Field descriptions from the class docstring's numpydoc ``Parameters`` section."""
    doc = inspect.getdoc(cls) or ""
    m = re.search(r"^Parameters\n-+\n(.*?)(?=^\w[\w ]*\n-+\n|\Z)", doc, flags=re.S | re.M)
    if not m:
        return {}
    out: dict[str, str] = {}
    names: list[str] = []
    for line in m.group(1).splitlines():
        if line and not line.startswith(" "):
            names = [n.strip() for n in line.split(":")[0].split(",")]
            for n in names:
                out[n] = ""
        elif line.strip():
            for n in names:
                out[n] = (out[n] + " " + line.strip()).strip()
    return out


def _cell(text: str) -> str:
    return str(text).replace("|", "\\|").replace("\n", " ")


def class_table(cls: type, links: dict[type, str]) -> str:
    """The markdown section for one spec class."""
    docs = parameter_docs(cls)
    summary = (inspect.getdoc(cls) or "").split("\n\n")[0].replace("\n", " ")
    lines = [f"### {cls.__name__} {{#{anchor(cls)}}}", "",
             f"`{cls.__module__}.{cls.__name__}` — {summary}", "",
             "| key | type | unit | range | default | description |",
             "|---|---|---|---|---|---|"]
    for name, field in cls.model_fields.items():
        key = field.alias or name
        unit = _unit(field.annotation) or ""
        for meta in field.metadata:
            if type(meta).__name__ == "Unit":
                unit = meta.unit
        rng = ", ".join(dict.fromkeys(_bounds(field.metadata) + _nested_bounds(field.annotation)))
        desc = field.description or docs.get(name, "")
        lines.append("| " + " | ".join(_cell(x) for x in (
            f"`{key}`", type_name(field.annotation, links), f"`{unit}`" if unit else "",
            rng, _default(field), desc)) + " |")
    return "\n".join(lines) + "\n"


def generate() -> str:
    """Return the whole configuration-reference page (markdown)."""
    classes = spec_classes()
    links = {c: anchor(c) for c in classes}
    parts = ["# Configuration reference", "",
             "Generated from the pydantic specs by `docs/gen_config_reference.py` at every "
             "documentation build: every field with its TOML key, type, unit, allowed range "
             "and default. Quantities may be given with units in a config file (`\"20 um\"`, "
             "`\"3000 rpm\"`); they are stored in the unit shown. A key not listed is an error "
             "(with the closest valid name suggested).", "",
             "## Which command reads which table", "",
             "| command | table | spec |", "|---|---|---|"]
    by_path = {f"{c.__module__}:{c.__name__}": c for c in classes}
    for command, tables in COMMANDS.items():
        for table, path in tables:
            cls = by_path.get(path)
            spec = f"[{path.split(':')[1]}](#{links[cls]})" if cls else f"`{path}`"
            parts.append(f"| `{command}` | `{table}` | {spec} |")
    parts += ["", "`rotorlab sweep` reads a `[sweep]` table (`base`, `grid`, `zip`) over any "
              "of the above; the grid keys are dotted paths into the base configuration.", ""]
    module = None
    for cls in classes:
        if cls.__module__ != module:
            module = cls.__module__
            parts += [f"## `{module}`", ""]
        parts.append(class_table(cls, links))
    return "\n".join(parts)


if __name__ == "__main__":
    print(generate())
