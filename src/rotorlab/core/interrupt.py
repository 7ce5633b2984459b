"""Ctrl-C that is safe around compiled kernels, and what an interruption leaves behind.

A ``KeyboardInterrupt`` raised by Python's default SIGINT handler while a numba-compiled
function runs or hands its result back can crash the interpreter (a segfault seen in run-ups
interrupted several seconds in). Long kernels are therefore run in pieces inside
:func:`deferred_sigint`: SIGINT only sets a flag, and the code between two pieces calls
``check()``, which raises ``KeyboardInterrupt`` from plain Python.

:class:`Interrupted` carries a sentence saying what an interrupted command kept (a sweep's
store and how to resume); :func:`interrupt_message` turns any ``KeyboardInterrupt`` into the
CLI's message ("nothing was written" unless the exception says otherwise).
"""

from __future__ import annotations

import contextlib
import signal
import threading

__all__ = ["Interrupted", "deferred_sigint", "interrupt_message"]


class Interrupted(KeyboardInterrupt):
    """A Ctrl-C that knows what was kept.

    Parameters
    ----------
    kept : str
        What is on disk and how to continue, e.g. ``"12 finished points are kept in
        results/x/store; run the same command again to resume."``
    """

    def __init__(self, kept: str):
        super().__init__(kept)
        self.kept = kept


def interrupt_message(exc: BaseException) -> str:
    """The CLI's one-line message for an interruption.

    Examples
    --------
    >>> interrupt_message(KeyboardInterrupt())
    'interrupted; nothing was written.'
    >>> interrupt_message(Interrupted("3 finished points are kept in out/store."))
    'interrupted; 3 finished points are kept in out/store.'
    """
    kept = getattr(exc, "kept", None)
    return f"interrupted; {kept}" if kept else "interrupted; nothing was written."


class _Flag:
    """Set by the SIGINT handler; ``check()`` raises ``KeyboardInterrupt`` once it is set."""

    def __init__(self):
        self.set = False

    def check(self) -> None:
        """Raise ``KeyboardInterrupt`` if Ctrl-C was pressed since the block began."""
        if self.set:
            self.set = False
            raise KeyboardInterrupt


@contextlib.contextmanager
def deferred_sigint():
    """Within the block, SIGINT sets a flag instead of raising; the block polls ``check()``.

    Only the main thread can install signal handlers, and a process that ignores SIGINT (a
    background job, some pool workers) must keep ignoring it: in those cases nothing is
    installed and ``check()`` never raises. A Ctrl-C noticed but not yet checked when the
    block ends is raised on exit, so it is never lost.

    Yields
    ------
    flag
        An object with a ``check()`` method.

    Examples
    --------
    >>> with deferred_sigint() as flag:
    ...     flag.check()  # no Ctrl-C: returns
    """
    flag = _Flag()
    installed = False
    previous = None
    if threading.current_thread() is threading.main_thread():
        previous = signal.getsignal(signal.SIGINT)
        if previous is signal.default_int_handler:
            def _handler(signum, frame):
                flag.set = True

            signal.signal(signal.SIGINT, _handler)
            installed = True
    try:
        yield flag
    finally:
        if installed:
            signal.signal(signal.SIGINT, previous)
    flag.check()


@contextlib.contextmanager
def keeps_store(store, what: str = "points"):
    """Turn a Ctrl-C inside the block into :class:`Interrupted` naming a resumable store.

    If the store does not exist (yet), the Ctrl-C passes through unchanged ("nothing was
    written").

    Parameters
    ----------
    store : path
        The sweep store directory the finished work is in.
    what : str
        What the store holds (``"points"``, ``"lobe diagrams"``).
    """
    try:
        yield
    except Interrupted:
        raise
    except KeyboardInterrupt:
        from pathlib import Path

        if not Path(store).is_dir():  # interrupted before the store was made: nothing kept
            raise
        batches = Path(store) / "batches"
        if not (batches.is_dir() and any(batches.glob("batch-*.nc"))):
            raise Interrupted(f"no {what} had finished yet, so none are kept ({store} holds only "
                              "the sweep's description); run the same command again to start "
                              "over.") from None
        raise Interrupted(f"the finished {what} are kept in {store}; run the same command "
                          "again to resume.") from None
