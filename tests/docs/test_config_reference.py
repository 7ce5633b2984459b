"""The generated configuration reference covers every field of every spec.

Reference: pydantic's own ``model_fields`` of each :class:`rotorlab.core.spec.Spec` subclass
(the generator reads annotations and docstrings; the test counts the fields independently)
and the units declared by ``Unit(...)`` annotations.
"""

import importlib
import importlib.util
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def gen():
    spec = importlib.util.spec_from_file_location("gen_config_reference",
                                                  ROOT / "docs" / "gen_config_reference.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


@pytest.fixture(scope="module")
def page(gen):
    return gen.generate()


def _section(page: str, cls) -> str:
    head = f"### {cls.__name__} {{#"
    start = page.index(head, page.index(f"## `{cls.__module__}`"))
    end = page.find("\n### ", start + 1)
    return page[start:end if end > 0 else None]


def test_every_field_of_every_spec_is_listed(gen, page):
    from rotorlab.core.spec import Spec
    from rotorlab.machining.spec import LobesSpec
    from rotorlab.rotor.spec import RotorSpec

    classes = gen.spec_classes()
    assert RotorSpec in classes and LobesSpec in classes and len(classes) >= 40
    for cls in classes:
        assert issubclass(cls, Spec)
        section = _section(page, cls)
        rows = [line for line in section.splitlines() if line.startswith("| `")]
        assert len(rows) == len(cls.model_fields), cls.__name__
        for name, field in cls.model_fields.items():
            assert f"| `{field.alias or name}` |" in section, (cls.__name__, name)


def test_units_ranges_and_defaults_shown(page):
    from rotorlab.machining.spec import LobesSpec

    section = _section(page, LobesSpec)
    row = next(line for line in section.splitlines() if line.startswith("| `depth_max` |"))
    default = LobesSpec.model_fields["depth_max"].default
    assert "`m`" in row and "> 0" in row and f"`{default:g}`" in row
    n_row = next(line for line in section.splitlines() if line.startswith("| `n_speeds` |"))
    assert ">= 2" in n_row


def test_commands_table_links_resolve(gen, page):
    for tables in gen.COMMANDS.values():
        for _, path in tables:
            module, name = path.split(":")
            cls = getattr(importlib.import_module(module), name)
            assert f"{{#{gen.anchor(cls)}}}" in page, path

