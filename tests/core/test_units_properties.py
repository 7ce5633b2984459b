"""Property-based tests of unit parsing (:func:`rotorlab.core.units.to_unit`), issue 17.

References: a table of exact SI conversion factors typed from the SI brochure (independent
of pint), and a fresh ``pint.UnitRegistry`` (a second implementation path: rotorlab's shared
registry and its speed handling are not used) for the non-speed units; the round trip
x -> SI -> x; and the rule that any input gives a finite float or one ParameterError.
"""

import functools
import math

import pint
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from rotorlab.core.errors import ParameterError
from rotorlab.core.units import to_unit

#: (unit in the file, SI unit of the field, exact factor) — SI brochure / definitions.
FACTORS = [
    ("mm", "m", 1e-3), ("um", "m", 1e-6), ("cm", "m", 1e-2), ("km", "m", 1e3),
    ("g", "kg", 1e-3), ("t", "kg", 1e3), ("MPa", "Pa", 1e6), ("GPa", "Pa", 1e9),
    ("kN/m", "N/m", 1e3), ("N/um", "N/m", 1e6), ("ms", "s", 1e-3), ("min", "s", 60.0),
    ("kHz", "Hz", 1e3), ("rpm", "Hz", 1 / 60), ("Hz", "rad/s", 2 * math.pi),
    ("rpm", "rad/s", 2 * math.pi / 60), ("deg/s", "rad/s", math.pi / 180),
    ("rad/s", "Hz", 1 / (2 * math.pi)), ("kg*mm^2", "kg*m^2", 1e-6), ("N*s/mm", "N*s/m", 1e3),
]
#: Units without rotational-speed handling (pint converts them directly).
PLAIN = [f for f in FACTORS if f[1] not in ("Hz", "rad/s")]

magnitudes = st.floats(min_value=-1e12, max_value=1e12, allow_nan=False,
                       allow_infinity=False).filter(lambda x: x == 0 or abs(x) > 1e-12)
FAST = settings(max_examples=150, deadline=None,
                suppress_health_check=[HealthCheck.too_slow])


@FAST
@given(x=magnitudes, case=st.sampled_from(FACTORS))
def test_conversion_matches_the_si_factor(x, case):
    unit, si, factor = case
    got = to_unit(f"{x!r} {unit}", si, "q")
    assert got == pytest.approx(x * factor, rel=1e-12, abs=1e-300)


@functools.lru_cache(maxsize=1)
def _fresh_registry():
    return pint.UnitRegistry()  # not rotorlab's shared one


@FAST
@given(x=magnitudes, case=st.sampled_from(PLAIN))
def test_conversion_agrees_with_a_fresh_pint_registry(x, case):
    unit, si, _ = case
    ref = _fresh_registry().Quantity(x, unit).to(si).magnitude
    assert to_unit(f"{x!r} {unit}", si, "q") == pytest.approx(ref, rel=1e-12, abs=1e-300)


@FAST
@given(x=magnitudes, case=st.sampled_from(FACTORS))
def test_round_trip_through_si(x, case):
    unit, si, _ = case
    y = to_unit(f"{x!r} {unit}", si, "q")
    back = to_unit(f"{y!r} {si}", unit, "q")
    assert back == pytest.approx(x, rel=1e-12, abs=1e-300)


@FAST
@given(x=st.one_of(st.integers(min_value=-10**15, max_value=10**15), magnitudes),
       unit=st.sampled_from(["m", "kg", "Pa", "N/m", "N/m^1.5", "Hz", "rpm", "rad/s"]))
def test_plain_numbers_are_in_the_field_unit(x, unit):
    assert to_unit(x, unit, "q") == float(x)


@FAST
@given(x=magnitudes, spaces=st.sampled_from(["", " ", "  ", "\t"]))
def test_spacing_does_not_matter(x, spaces):
    assert to_unit(f"{spaces}{x!r}{spaces}mm{spaces}", "m", "q") == \
        pytest.approx(to_unit(f"{x!r} mm", "m", "q"), rel=1e-15, abs=0)


@FAST
@given(x=magnitudes, case=st.sampled_from([("s", "m"), ("kg", "m"), ("Pa", "N/m"),
                                           ("m", "Hz"), ("N", "rad/s")]))
def test_wrong_dimension_is_one_parameter_error(x, case):
    unit, field_unit = case
    with pytest.raises(ParameterError, match="'q'"):
        to_unit(f"{x!r} {unit}", field_unit, "q")


def _clear(exc: Exception) -> None:
    text = str(exc)
    assert isinstance(exc, ParameterError)
    assert text and "Traceback" not in text and "'q'" in text and "Fix:" in text


UNIT_WORDS = ["m", "mm", "um", "Hz", "rpm", "kg", "N", "Pa", "s", "rad", "deg", "/", "*", "^",
              "**", "(", ")", "e", "E", "-", "+", ".", " ", "1", "0", "9", "inf", "nan", "j",
              "__import__", "lambda", "[", "]", ",", "%", "'", '"', "\\", "\x00", "µ"]


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(text=st.one_of(st.text(max_size=40),
                      st.lists(st.sampled_from(UNIT_WORDS), max_size=12).map("".join)),
       unit=st.sampled_from(["m", "N/m", "Hz", "rad/s", "kg*m^2"]))
def test_any_string_gives_a_finite_float_or_one_clear_error(text, unit):
    try:
        value = to_unit(text, unit, "q")
    except ParameterError as exc:
        _clear(exc)
    else:
        assert isinstance(value, float) and math.isfinite(value)


@FAST
@given(value=st.one_of(st.none(), st.booleans(), st.lists(st.integers(), max_size=3),
                       st.dictionaries(st.text(max_size=3), st.integers(), max_size=2),
                       st.complex_numbers(), st.just(float("inf")), st.just(float("nan"))))
def test_non_quantities_are_one_clear_error(value):
    with pytest.raises(ParameterError) as err:
        to_unit(value, "m", "q")
    _clear(err.value)
