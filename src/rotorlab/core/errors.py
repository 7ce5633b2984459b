"""Error hierarchy of rotorlab.

Every error subclasses a built-in so that callers can catch either the rotorlab type or the
built-in one. Messages follow one shape: *what* is wrong, what was *expected*, what was
*got*, and *how to fix* it (see :func:`message`).
"""

from __future__ import annotations


class ParameterError(ValueError):
    """A parameter (of a spec, a function or a config file) is invalid."""


class ConfigError(ParameterError):
    """A configuration file cannot be read or does not describe a valid spec."""


class ShapeError(ValueError):
    """An array has the wrong shape or length."""


class SignalError(ValueError):
    """A measured or simulated signal is unusable (NaN, non-monotonic time, too short...)."""


class ConvergenceError(RuntimeError):
    """A numerical method did not converge (integrator step underflow, optimiser failure)."""


class UnstableError(RuntimeError):
    """A system is unstable where stability was required (diverging simulation, bad controller)."""


class PointsFailedError(RuntimeError):
    """Points of a sweep (or simulations of a data set) failed: the message says how many,
    the first distinct errors and what to do; the finished points stay in the store."""


def message(what: str, expected: str, got: object, fix: str) -> str:
    """Compose an error message of the standard shape.

    Parameters
    ----------
    what : str
        What is wrong, naming the field or parameter (``"The 'mass' of disk 'D1'"``).
    expected : str
        What was expected (``"a number > 0 in kg"``).
    got : object
        What was received; ``repr`` is used for non-strings.
    fix : str
        How to fix it, as an imperative sentence.

    Returns
    -------
    str
        ``"<what> must be <expected>. Got <got>. Fix: <fix>"``

    Examples
    --------
    >>> message("The 'mass' of disk 'D1'", "a number > 0 (kg)", -5.0, "give a positive mass.")
    "The 'mass' of disk 'D1' must be a number > 0 (kg). Got -5.0. Fix: give a positive mass."
    """
    got_s = got if isinstance(got, str) else repr(got)
    return f"{what} must be {expected}. Got {got_s}. Fix: {fix}"
