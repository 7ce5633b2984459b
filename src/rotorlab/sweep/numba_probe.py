"""A sweep analysis that compiles a numba function in the worker (``demo.numba``).

Its module imports numba at the top, as rotorlab's simulation modules do: a worker that
unpickles the function loads numba *before* the sweep limits the worker's threads. That order
once made every point fail on a cold numba cache (issue 16: the thread limit changed
``NUMBA_NUM_THREADS`` after numba was loaded, and numba re-reads it at every compilation).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numba


def demo_numba(config: Mapping[str, Any]) -> dict[str, Any]:
    """Compile a new function and return ``x_cubed = demo.x ** 3`` and ``numba_threads``.

    Examples
    --------
    >>> float(demo_numba({"demo": {"x": 2.0}})["x_cubed"])
    8.0
    """
    x = float(config.get("demo", {}).get("x", 0.0))

    @numba.njit(cache=False)
    def cube(v):  # pragma: no cover - compiled
        return v * v * v

    return {"x_cubed": cube(x), "numba_threads": numba.get_num_threads()}
