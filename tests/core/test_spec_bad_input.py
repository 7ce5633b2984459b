"""Spec-level bad input (issue 16): non-finite numbers, encodings, union members, choices."""

import math

import pytest

from rotorlab.core.errors import ConfigError, ParameterError
from rotorlab.core.spec import read_toml
from rotorlab.core.units import to_unit
from rotorlab.machining.spec import LobesSpec
from rotorlab.rotor.spec import MaterialSpec


@pytest.mark.parametrize("value", [math.inf, -math.inf, math.nan, "inf Pa", "nan GPa"])
def test_non_finite_numbers_are_refused_in_specs(value):
    with pytest.raises(ParameterError, match="finite"):
        MaterialSpec(rho=7800.0, E=value)


@pytest.mark.parametrize("value", [math.inf, math.nan, "inf mm", "-inf m"])
def test_to_unit_refuses_non_finite(value):
    with pytest.raises(ParameterError, match="finite"):
        to_unit(value, "m", "length")


def test_read_toml_names_the_non_finite_key_and_the_bad_byte(tmp_path):
    p = tmp_path / "a.toml"
    p.write_text("[rotor.material]\nE = inf\n")
    with pytest.raises(ConfigError, match=r"'rotor\.material\.E' must be a finite number"):
        read_toml(p)
    p.write_text("[a]\nvalues = [1.0, nan]\n")
    with pytest.raises(ConfigError, match=r"'a\.values\[1\]'"):
        read_toml(p)
    p.write_bytes(b"[a]\nx = 1\n# caf\xe9\n")
    with pytest.raises(ConfigError, match="UTF-8.*line 3"):
        read_toml(p)
    with pytest.raises(ConfigError, match="a directory"):
        read_toml(tmp_path)


def test_unknown_key_of_a_union_member_lists_that_member_s_keys():
    # the member is chosen by process = "boring": its own fields are listed, not LobesSpec's
    with pytest.raises(ParameterError) as err:
        LobesSpec(process={"process": "boring", "zzzz": 1})
    text = str(err.value)
    assert "Unknown key 'process.zzzz' in BoringSpec" in text
    assert "bar_length" in text and "allowed keys: ." not in text


def test_choices_and_tags_suggest_the_closest_option():
    with pytest.raises(ParameterError, match="did you mean 'semi1'"):
        LobesSpec(process={"process": "milling"}, method="semi2")
    with pytest.raises(ParameterError, match="write process = \"turning\""):
        LobesSpec(process={"process": "turnin"})


def test_misspelt_nested_table_is_reported_once_with_the_right_name():
    with pytest.raises(ParameterError) as err:
        LobesSpec.from_dict({"proces": {"process": "milling"}})
    text = str(err.value)
    assert text.count("\n") == 0 and "did you mean 'process'" in text
