"""Unit conversion at the boundary: strings such as ``"1478 mm"`` or ``"3000 rpm"`` to SI.

rotorlab works in SI internally. Configuration files may give a quantity as a plain number
(taken to be already in the field's unit) or as a string with a unit, parsed by ``pint``.

Rotational speeds need care: ``pint`` treats the radian as dimensionless, so ``"50 Hz"``
converted to ``rad/s`` would silently give 50. :func:`to_unit` therefore treats speeds
specially: a value given in an *angular* unit (``rpm``, ``rad/s``, ``deg/s``) is converted
through radians, a value given in a *cycle* unit (``Hz``, ``kHz``, ``1/s``) is taken as
cycles per second.
"""

from __future__ import annotations

import math
from functools import lru_cache

from rotorlab.core.errors import ParameterError, message

#: Units that denote a rotational speed or frequency; the field's unit must be one of these
#: for the angular/cycle handling to apply.
SPEED_UNITS = {"Hz": ("cycle", 1.0), "rpm": ("cycle", 1.0 / 60.0), "rad/s": ("angle", 1.0)}


@lru_cache(maxsize=1)
def registry():
    """Return the shared ``pint`` unit registry (created on first use)."""
    import pint

    ureg = pint.UnitRegistry()
    ureg.define("rev = revolution")
    return ureg


def _is_angular(q) -> bool:
    root = q.to_root_units()
    return "radian" in str(root.units)


def to_unit(value: object, unit: str, field: str = "value") -> float:
    """Convert ``value`` to a float in ``unit``.

    Parameters
    ----------
    value : float, int or str
        A number (already in ``unit``) or a string such as ``"20 um"``.
    unit : str
        Target unit understood by pint (``"m"``, ``"N/m"``, ``"N/m^1.5"``), or one of the
        speed units ``"Hz"``, ``"rpm"``, ``"rad/s"``.
    field : str
        Name of the field, used in error messages.

    Returns
    -------
    float
        The value in ``unit``.

    Raises
    ------
    ParameterError
        If the string cannot be parsed, has the wrong dimension, or the value is not finite
        (``inf``, ``nan``).

    Examples
    --------
    >>> to_unit("1478 mm", "m")
    1.478
    >>> round(to_unit("3000 rpm", "Hz"), 6)
    50.0
    >>> round(to_unit("50 Hz", "rad/s"), 4)
    314.1593
    >>> to_unit(7e8, "N/m")
    700000000.0
    """
    if isinstance(value, bool):
        raise ParameterError(
            message(f"The '{field}' field", f"a number or a string with a unit ({unit})",
                    value, f"write e.g. {field} = \"1.0 {unit}\".")
        )
    if isinstance(value, (int, float)):
        return _finite(float(value), unit, field, value)
    if not isinstance(value, str):
        raise ParameterError(
            message(f"The '{field}' field", f"a number or a string with a unit ({unit})",
                    value, f"write e.g. {field} = \"1.0 {unit}\".")
        )
    ureg = registry()
    text = value.strip()
    try:
        q = ureg.Quantity(text)
    except Exception as exc:  # pint raises several unrelated types
        raise ParameterError(
            message(f"The '{field}' field", f"a number with a unit convertible to {unit}",
                    value, f"check the spelling of the unit ({exc.__class__.__name__}).")
        ) from None
    if not hasattr(q, "units"):
        return _finite(float(q), unit, field, value)
    if unit in SPEED_UNITS:
        return _finite(_clean(_speed(q, unit, field, value)), unit, field, value)
    try:
        out = _clean(float(q.to(unit).magnitude))
    except Exception:
        raise ParameterError(
            message(f"The '{field}' field", f"a quantity convertible to {unit}", value,
                    f"give the value in {unit} or a compatible unit.")
        ) from None
    return _finite(out, unit, field, value)


def _finite(x: float, unit: str, field: str, raw: object) -> float:
    """Return ``x``; raise :class:`ParameterError` if it is inf or nan."""
    if not math.isfinite(x):
        raise ParameterError(
            message(f"The '{field}' field", f"a finite number ({unit})", raw,
                    f"give a finite value, e.g. {field} = \"1.0 {unit}\".")
        )
    return x


def _clean(x: float) -> float:
    """Drop the last-digit noise of unit conversions ("2075 rpm" -> 2075.0, not 2074.9999...)."""
    return float(f"{x:.15g}")


def _speed(q, unit: str, field: str, raw: str) -> float:
    ureg = registry()
    if q.dimensionality != ureg.Quantity(1, "1/s").dimensionality:
        raise ParameterError(
            message(f"The '{field}' field", f"a rotational speed or frequency ({unit})", raw,
                    "use Hz, rpm or rad/s, e.g. \"3000 rpm\".")
        )
    if _is_angular(q):
        rad_s = float(q.to("rad/s").magnitude)
    else:
        rad_s = float(q.to("1/s").magnitude) * 2.0 * math.pi
    kind, factor = SPEED_UNITS[unit]
    if kind == "angle":
        return rad_s
    return rad_s / (2.0 * math.pi) / factor
