"""Spec validation: constraints, units, unknown keys with suggestions, frozen specs."""

from typing import Annotated

import pytest
from pydantic import Field, ValidationError

from rotorlab.core.errors import ConfigError, ParameterError
from rotorlab.core.spec import Spec, Unit


class _Disk(Spec):
    name: str = "D"
    mass: Annotated[float, Unit("kg"), Field(gt=0)]
    position: Annotated[float, Unit("m"), Field(ge=0)] = 0.0


class _Rotor(Spec):
    disks: list[_Disk]
    speed_hz: Annotated[float, Unit("Hz"), Field(gt=0)] = 1.0


def test_units_converted_once_to_si():
    r = _Rotor(disks=[{"mass": "5000 g", "position": "10 mm"}], speed_hz="3000 rpm")
    assert r.disks[0].mass == pytest.approx(5.0)
    assert r.disks[0].position == pytest.approx(0.01)
    assert r.speed_hz == pytest.approx(50.0)


def test_negative_mass_message_names_field_and_fix():
    with pytest.raises(ParameterError) as ei:
        _Rotor(disks=[{"mass": -5}])
    msg = str(ei.value)
    assert "disks[0].mass" in msg and "> 0" in msg and "-5" in msg and "Fix" in msg


def test_unknown_key_suggests_close_match():
    with pytest.raises(ParameterError, match="did you mean 'mass'"):
        _Rotor(disks=[{"mas": 5}])
    with pytest.raises(ParameterError, match="did you mean 'speed_hz'"):
        _Rotor(disks=[{"mass": 5}], sped_hz=3)


def test_frozen_and_replace_revalidates():
    r = _Rotor(disks=[{"mass": 5}])
    with pytest.raises(ValidationError):
        r.speed_hz = 3  # type: ignore[misc]
    assert r.replace(speed_hz=2.0).speed_hz == 2.0
    with pytest.raises(ParameterError):
        r.replace(speed_hz=-1.0)


def test_toml_errors_are_config_errors(tmp_path):
    p = tmp_path / "bad.toml"
    p.write_text("[rotor\nmass = 3\n")
    with pytest.raises(ConfigError, match="valid TOML"):
        _Rotor.from_toml(p)
    with pytest.raises(ConfigError, match="must exist"):
        _Rotor.from_toml(tmp_path / "missing.toml")
    q = tmp_path / "ok.toml"
    q.write_text('[rotr]\nspeed_hz = "10 Hz"\n[[rotr.disks]]\nmass = 1\n')
    with pytest.raises(ConfigError, match=r"rename \[rotr\] to \[rotor\]"):
        _Rotor.from_toml(q, section="rotor")
    assert _Rotor.from_toml(q, section="rotr").speed_hz == 10.0


class _Opt(Spec):
    length: Annotated[float, Unit("m"), Field(gt=0)] | None = None


def test_unit_named_for_optional_fields():
    with pytest.raises(ParameterError, match=r"> 0 \(m\)"):
        _Opt(length=-1.0)
    assert _Opt(length="20 mm").length == pytest.approx(0.02)


def test_a_misspelt_union_table_gets_one_line_naming_the_right_one(tmp_path):
    """Regression (issue 16 review): [lobes.proces] beside [lobes.process.coefficients] printed
    pydantic's 'Unable to extract tag using discriminator' before the useful hint."""
    from importlib.resources import files

    from rotorlab.core.errors import ParameterError
    from rotorlab.machining.spec import LobesSpec

    text = files("rotorlab.data").joinpath("lobes_turning_ch7.toml").read_text()
    cfg = tmp_path / "l.toml"
    cfg.write_text(text.replace("[lobes.process]", "[lobes.proces]"))
    with pytest.raises(ParameterError) as info:
        LobesSpec.from_toml(cfg, section="lobes")
    msg = str(info.value)
    assert "discriminator" not in msg and "rename 'proces' to 'process'" in msg
    assert msg.count("\n") == 0
