"""Cost of a request before it runs: memory and a rough run time from counts, and one policy.

Every long analysis builds an :class:`Estimate` from its counts (points x steps, matrix
sizes) *before* allocating or computing anything, and passes it to :func:`check`:

* what would need more than :data:`MEMORY_FRACTION` of the machine's available memory
  (``MemAvailable`` of ``/proc/meminfo``, else the physical memory from ``os.sysconf``) is
  refused with a :class:`~rotorlab.core.errors.ParameterError` (what / expected / got / fix);
* what would run for more than :data:`LONG_RUN_S` is refused on the command line unless the
  user passed ``--yes`` (the CLI runs its command inside :func:`confirm_long`); from Python
  nothing is asked.

Estimates are rough on purpose (a factor of a few): they tell "seconds" from "days" and
"megabytes" from "terabytes". The time model counts floating-point work at
:data:`FLOPS` per second on one core; the constants are documented where they are used.

Examples
--------
>>> est = Estimate("A run-up", memory_bytes=8e6, seconds=2.0, counts="1e6 samples",
...                fix="shorten the run.")
>>> check(est) is est
True
"""

from __future__ import annotations

import contextlib
import contextvars
import logging
import os
from dataclasses import dataclass

from rotorlab.core.errors import ParameterError, message

__all__ = [
    "Estimate", "check", "confirm_long", "available_memory_bytes", "format_bytes",
    "format_seconds", "dense_matrices", "eigen_solves", "time_steps", "LONG_RUN_S",
    "MEMORY_FRACTION", "FLOPS",
]

log = logging.getLogger("rotorlab.budget")

#: Share of the available memory a single request may claim (-).
MEMORY_FRACTION = 0.8
#: Estimated run time above which the CLI asks for ``--yes`` (s): one hour.
LONG_RUN_S = 3600.0
#: Sustained floating-point rate assumed for dense linear algebra on one core (flop/s).
FLOPS = 2e9

_confirm: contextvars.ContextVar[bool | None] = contextvars.ContextVar("rotorlab_confirm_long",
                                                                       default=None)


@dataclass(frozen=True)
class Estimate:
    """The estimated cost of one request.

    Parameters
    ----------
    what : str
        The request, as the user named it (``"The run-up of 'chapter3'"``).
    memory_bytes : float
        Peak memory it needs (bytes).
    seconds : float
        Rough run time on one core (s).
    counts : str
        The counts behind the figures (``"1e9 samples x 8 channels"``).
    fix : str
        How to make it smaller, as an imperative sentence.
    """

    what: str
    memory_bytes: float
    seconds: float
    counts: str
    fix: str

    def __add__(self, other: Estimate) -> Estimate:
        """Two requests run one after the other: times add, the larger memory counts."""
        return Estimate(self.what, max(self.memory_bytes, other.memory_bytes),
                        self.seconds + other.seconds, f"{self.counts}; {other.counts}", self.fix)

    def times(self, n: int, *, what: str | None = None, parallel: int = 1,
              fix: str | None = None) -> Estimate:
        """``n`` such requests on ``parallel`` workers (memory x workers, time x n / workers)."""
        par = max(1, min(int(parallel), int(n)))
        return Estimate(what or self.what, self.memory_bytes * par,
                        self.seconds * n / par, f"{n} x ({self.counts})", fix or self.fix)


def available_memory_bytes() -> int | None:
    """Memory available to a new request (bytes), or None if the system does not say.

    ``MemAvailable`` of ``/proc/meminfo`` (Linux), else the physical memory
    ``SC_PHYS_PAGES x SC_PAGE_SIZE``.
    """
    try:
        with open("/proc/meminfo", encoding="ascii") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    try:
        return int(os.sysconf("SC_PHYS_PAGES")) * int(os.sysconf("SC_PAGE_SIZE"))
    except (ValueError, OSError, AttributeError):
        return None


def format_bytes(n: float) -> str:
    """``1.5e9`` -> ``"1.4 GiB"``.

    Examples
    --------
    >>> format_bytes(3 * 2**20)
    '3.0 MiB'
    """
    for unit in ("B", "KiB", "MiB", "GiB", "TiB", "PiB"):
        if abs(n) < 1024 or unit == "PiB":
            return f"{n:.0f} {unit}" if unit == "B" else f"{n:.1f} {unit}"
        n /= 1024
    return f"{n:.1f} PiB"  # pragma: no cover


def format_seconds(s: float) -> str:
    """``5400`` -> ``"1.5 h"``.

    Examples
    --------
    >>> format_seconds(90)
    '1.5 min'
    """
    if s < 60:
        return f"{s:.2g} s"
    if s < 3600:
        return f"{s / 60:.2g} min"
    if s < 86400 * 2:
        return f"{s / 3600:.2g} h"
    if s < 86400 * 365 * 2:
        return f"{s / 86400:.3g} days"
    return f"{s / (86400 * 365):.3g} years"


@contextlib.contextmanager
def confirm_long(yes: bool):
    """Within the block, a run longer than :data:`LONG_RUN_S` needs ``yes`` (the CLI's ``--yes``).

    Parameters
    ----------
    yes : bool
        The user agreed to long runs.
    """
    token = _confirm.set(bool(yes))
    try:
        yield
    finally:
        _confirm.reset(token)


def check(est: Estimate, *, available: int | None = None) -> Estimate:
    """Apply the policy to an estimate: refuse what exhausts memory or runs for hours unasked.

    Parameters
    ----------
    est : Estimate
        The request's cost.
    available : int, optional
        Available memory (bytes); default :func:`available_memory_bytes`.

    Returns
    -------
    Estimate
        ``est`` (so that calls can be chained).

    Raises
    ------
    ParameterError
        If ``est.memory_bytes`` exceeds :data:`MEMORY_FRACTION` of the available memory, or
        ``est.seconds`` exceeds :data:`LONG_RUN_S` inside ``confirm_long(False)``.
    """
    avail = available_memory_bytes() if available is None else available
    log.debug("%s: about %s, %s (%s)", est.what, format_seconds(est.seconds),
              format_bytes(est.memory_bytes), est.counts)
    if avail is not None and est.memory_bytes > MEMORY_FRACTION * avail:
        raise ParameterError(message(
            est.what, f"small enough for this machine's memory (at most about "
            f"{format_bytes(MEMORY_FRACTION * avail)} of the {format_bytes(avail)} available)",
            f"a request needing about {format_bytes(est.memory_bytes)} ({est.counts})", est.fix))
    if est.seconds > LONG_RUN_S and _confirm.get() is False:
        raise ParameterError(message(
            est.what, f"expected to finish within {format_seconds(LONG_RUN_S)}, or confirmed "
            "with --yes", f"an estimated {format_seconds(est.seconds)} of computing "
            f"({est.counts})", f"pass --yes to run it anyway, or {est.fix}"))
    return est


# -- estimators from counts ----------------------------------------------------------------

def dense_matrices(what: str, n: int, count: int, fix: str, *, dtype_bytes: int = 8,
                   seconds: float = 0.0) -> Estimate:
    """``count`` dense ``n x n`` matrices (e.g. the M, C, G, K of an FE model).

    Parameters
    ----------
    what : str
        The request.
    n : int
        Matrix size (DOFs).
    count : int
        Number of matrices alive at once.
    fix : str
        How to reduce it.
    dtype_bytes : int
        Bytes per entry (8: float64, 16: complex128).
    seconds : float
        Time to build them (s).
    """
    return Estimate(what, float(count) * n * n * dtype_bytes, seconds,
                    f"{count} dense matrices of {n} x {n}", fix)


def eigen_solves(what: str, n_state: int, count: int, fix: str) -> Estimate:
    """``count`` dense non-symmetric eigenproblems of size ``n_state`` with eigenvectors.

    Memory: about 6 complex ``n_state^2`` arrays (the matrix, left and right vectors, LAPACK
    work). Time: about ``25 n_state^3`` flop each (Golub & Van Loan, *Matrix Computations*,
    4th ed., section 7.5.6: QR algorithm with eigenvectors), at :data:`FLOPS`.
    """
    n = float(n_state)
    return Estimate(what, 6 * 16 * n * n, count * 25 * n**3 / FLOPS,
                    f"{count} eigenproblems of size {n_state}", fix)


def time_steps(what: str, n_steps: float, n_state: int, fix: str, *, stored_values: float = 0.0,
               seconds_per_step: float | None = None) -> Estimate:
    """A time-stepping run of ``n_steps`` steps of an ``n_state`` system.

    Parameters
    ----------
    what : str
        The request.
    n_steps : float
        Number of time steps (-).
    n_state : int
        State size (-).
    fix : str
        How to reduce it.
    stored_values : float
        Number of float64 values kept in memory (samples x channels), counted 3 times for
        the copies made while labelling and saving the result.
    seconds_per_step : float, optional
        Cost of one step (s); default ``(4 n_state^2 + 200) / FLOPS`` x 13 stages.
    """
    sps = seconds_per_step if seconds_per_step is not None else 13 * (4.0 * n_state**2 + 200) / FLOPS
    return Estimate(what, 3 * 8 * float(stored_values) + 8 * 20 * n_state,
                    float(n_steps) * sps,
                    f"{n_steps:.3g} steps of a {n_state}-state system, "
                    f"{stored_values:.3g} stored values", fix)


#: Help text of the CLI's ``--yes`` option (commands whose runs can take hours).
YES_HELP = ("Run even if the estimated run time exceeds an hour (without it such a request is "
            "refused before it starts).")
