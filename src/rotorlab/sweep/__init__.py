"""Parameter sweeps: grids of points, a resumable on-disk store, serial/pool/dask execution.

::

    from rotorlab.sweep import Grid, run_sweep
    grid = Grid({"crack.depth_ratio": [0.1, 0.2, 0.3], "rotor.speed": ["1000 rpm", "2000 rpm"]})
    result = run_sweep("runup", grid, "out/store", base=config_dict)
    result.data          # xarray.Dataset: one dimension per axis, one variable per metric

See :mod:`rotorlab.sweep.grid` (axes, points, overrides), :mod:`rotorlab.sweep.store`
(manifest + per-batch netCDF files, merge), :mod:`rotorlab.sweep.engine` (execution) and
:mod:`rotorlab.sweep.analyses` (named sweepable analyses), :mod:`rotorlab.sweep.cost`
(points x the cost of one point, checked before a sweep runs), :mod:`rotorlab.sweep.security`
(TLS certificates for a ``tls://`` dask scheduler).
"""

from rotorlab.sweep.analyses import available, resolve
from rotorlab.sweep.engine import SweepResult, run_sweep
from rotorlab.sweep.grid import Grid, Point, apply_overrides, point_key
from rotorlab.sweep.store import SweepStore

__all__ = ["Grid", "Point", "SweepResult", "SweepStore", "apply_overrides", "available",
           "point_key", "resolve", "run_sweep"]
