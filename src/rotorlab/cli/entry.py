"""The ``rotorlab`` console script: imports the command line, then runs it.

Kept apart from :mod:`rotorlab.cli.main` so that a Ctrl-C while the commands are still being
imported (a second or two on a busy machine) ends cleanly, like one during a command: one
line, exit code 130, no traceback (issue 16).
"""

from __future__ import annotations

import sys


def main() -> None:  # pragma: no cover - exercised by the subprocess tests
    """Run ``rotorlab``."""
    try:
        from rotorlab.cli.main import app
    except KeyboardInterrupt:
        sys.stderr.write("error: interrupted while starting; nothing was run or written.\n")
        raise SystemExit(130) from None
    app()
