"""Progress of long work: one log line per stage (the ``rotorlab`` logger), bars on a terminal.

Library code logs through ``logging.getLogger("rotorlab.<module>")`` and wraps each long
stage in :func:`stage`, which logs when it starts and when it ends, with the elapsed time.
Nothing is printed unless the application configures logging: the CLI calls
:func:`setup_logging` (stderr, and optionally a log file). Progress bars (tqdm) are drawn
only when :func:`bars_enabled` (stderr is a terminal), so logs and CI output stay clean.

Examples
--------
>>> import logging
>>> with stage("fitting", logging.getLogger("rotorlab.example")):
...     pass
"""

from __future__ import annotations

import contextlib
import logging
import sys
import time
from pathlib import Path

__all__ = ["stage", "setup_logging", "close_logging", "logging_closed", "bars_enabled",
           "LOG_FORMAT"]

#: Format of the CLI's log lines: time, then the message.
LOG_FORMAT = "%(asctime)s %(message)s"
_DATE = "%H:%M:%S"


def bars_enabled() -> bool:
    """Draw progress bars: only when stderr is a terminal."""
    try:
        return sys.stderr.isatty()
    except (AttributeError, ValueError):
        return False


@contextlib.contextmanager
def stage(name: str, logger: logging.Logger | None = None):
    """Log ``name ...`` when the block starts and ``name done in 12.3 s`` when it ends.

    A block left by an exception logs ``name stopped after 12.3 s (ErrorType)`` and re-raises.

    Parameters
    ----------
    name : str
        The stage, as a user reads it (``"diagnosis: detection rates"``).
    logger : logging.Logger, optional
        Default ``logging.getLogger("rotorlab")``.
    """
    log = logger or logging.getLogger("rotorlab")
    log.info("%s ...", name)
    t0 = time.perf_counter()
    try:
        yield
    except BaseException as exc:
        log.info("%s stopped after %.1f s (%s)", name, time.perf_counter() - t0,
                 type(exc).__name__)
        raise
    log.info("%s done in %.1f s", name, time.perf_counter() - t0)


class _StderrHandler(logging.StreamHandler):
    """Writes to the *current* ``sys.stderr`` (test runners and typer swap it)."""

    def __init__(self):
        super().__init__(sys.stderr)

    @property
    def stream(self):
        return sys.stderr

    @stream.setter
    def stream(self, value):  # StreamHandler.__init__ assigns it; always follow sys.stderr
        pass


def setup_logging(logfile: str | Path | None = None, level: int = logging.INFO) -> None:
    """Send the ``rotorlab`` logger's records to stderr and, optionally, to ``logfile``.

    Calling it again replaces the handlers it added before (no duplicated lines);
    :func:`close_logging` (or a command decorated with :func:`logging_closed`) removes them.

    Parameters
    ----------
    logfile : path, optional
        File the lines are appended to as well (its directory must exist).
    level : int
        Lowest level shown (``logging.INFO``: one line per stage).
    """
    root = logging.getLogger("rotorlab")
    _remove_handlers()
    fmt = logging.Formatter(LOG_FORMAT, _DATE)
    handlers: list[logging.Handler] = [_StderrHandler()]
    if logfile is not None:
        handlers.append(logging.FileHandler(logfile, encoding="utf-8"))
    for h in handlers:
        h.setFormatter(fmt)
        h._rotorlab_cli = True  # type: ignore[attr-defined]
        root.addHandler(h)
    global _previous_level
    if _previous_level is None:
        _previous_level = root.level
    root.setLevel(level)


_previous_level: int | None = None


def close_logging() -> None:
    """Remove the handlers of :func:`setup_logging` and restore the logger's level."""
    global _previous_level
    _remove_handlers()
    if _previous_level is not None:
        logging.getLogger("rotorlab").setLevel(_previous_level)
        _previous_level = None


def logging_closed(fn):
    """Decorate a CLI command that calls :func:`setup_logging`: close it when the command ends."""
    import functools

    @functools.wraps(fn)
    def wrapper(*args, **kwargs):
        try:
            return fn(*args, **kwargs)
        finally:
            close_logging()

    return wrapper


def _remove_handlers() -> None:
    root = logging.getLogger("rotorlab")
    for h in list(root.handlers):
        if getattr(h, "_rotorlab_cli", False):
            root.removeHandler(h)
            h.close()
