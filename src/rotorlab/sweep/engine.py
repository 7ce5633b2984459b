"""Run a function over a parameter grid: serial, local process pool or a dask cluster.

:func:`run_sweep` evaluates ``func`` at every point of a :class:`~rotorlab.sweep.grid.Grid`
and returns a :class:`SweepResult` holding one labelled :class:`xarray.Dataset`.

* **Execution.** ``workers=1`` runs in this process; otherwise a local
  :class:`concurrent.futures.ProcessPoolExecutor` (one process per core by default); with
  ``scheduler="tcp://host:8786"`` (or the ``DASK_SCHEDULER_ADDRESS`` environment variable)
  the points run on a dask.distributed cluster through ``Client.get_executor()``.
* **Batching.** Points are sent to the workers in batches so that the per-task overhead
  (tens of microseconds for a process pool, about 2 ms for dask on this kind of machine)
  stays a small fraction of the work. With ``batch_size=None`` the batch size adapts to the
  measured cost per point (median of recent points): a batch aims at about 0.25 s of work
  (0.5 s on dask), and at most 1/(4 x workers) of the remaining points so that the load
  stays balanced to the end.
* **Durability.** Finished batches are written to the store as they arrive (one small
  netCDF file, written under a temporary name and renamed atomically; see
  :mod:`rotorlab.sweep.store`). When batches finish faster than files can be written,
  the batches that finished during one write go into the next file: a write happens at
  the latest 10 write-durations (and at most 2 s) after a batch finished, so writing stays
  a small part of the driver's time. A sweep that is interrupted keeps every written
  batch (Ctrl-C also writes what has finished); running it again computes only the
  missing points.
* **Failures.** A point whose function raises is recorded as failed with its message
  (NaN metrics) and the sweep goes on. A worker process that dies takes its batch with it:
  those points are retried alone, and recorded as failed after three attempts.
* **Threads.** Pool workers limit BLAS/OpenMP pools (threadpoolctl) and numba to one thread
  each: parallelism comes from the points, not from nested threads.

Examples
--------
>>> import tempfile
>>> from rotorlab.sweep.grid import Grid
>>> grid = Grid({"oscillator.frequency": [5.0, 10.0, 20.0]})
>>> res = run_sweep("demo.oscillator", grid, tempfile.mkdtemp(), workers=1, progress=False)
>>> res.data["amplitude_m"].dims, int(res.data.attrs["n_ok"])
(('oscillator.frequency',), 3)
"""

from __future__ import annotations

import collections
import concurrent.futures as cf
import contextlib
import copy
import functools
import math
import os
import pickle
import re
import statistics
import sys
import time
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

import numpy as np

from rotorlab.core.errors import ParameterError, PointsFailedError, message
from rotorlab.core.result import Result
from rotorlab.sweep.grid import Grid, apply_overrides, check_paths, unflatten
from rotorlab.sweep.store import PointRecord, SweepStore, netcdf_engine, store_lock

#: Target compute time of one batch (s) for the local pool and for dask.
TARGET_BATCH_S = {"serial": 0.25, "processes": 0.25, "dask": 0.5}
#: The record buffer is written after FLUSH_FACTOR x the previous write's duration, at most
#: after MAX_FLUSH_S seconds (s).
FLUSH_FACTOR = 10.0
MAX_FLUSH_S = 2.0
#: Time allowed to connect to a dask scheduler (s).
CONNECT_TIMEOUT_S = 10.0
#: Address forms accepted for a dask scheduler: ``[protocol://]host:port``.
_SCHEDULER_RE = re.compile(r"^(?:(tcp|tls|ws|wss|ucx)://)?(\[[0-9A-Fa-f:.]+\]|[A-Za-z0-9_.-]+):(\d{1,5})/?$")


def _unreachable(address: str, got: str) -> ParameterError:
    return ParameterError(message(
        "The dask scheduler address", "a running `dask scheduler`", f"{address}: {got}",
        "start `dask scheduler` (it prints its address) and `dask worker ADDRESS`, or unset "
        "DASK_SCHEDULER_ADDRESS / --scheduler to use local processes."))


def connect_scheduler(address: str, timeout: float | None = None, security: Any = None):
    """A ``distributed.Client`` on ``address``, or one clear error within ``timeout`` seconds.

    ``security`` (a :class:`distributed.security.Security`, see
    :func:`rotorlab.sweep.security.scheduler_security`) is required for a ``tls://``
    scheduler; one that refuses the client's certificate is reported like an unreachable one.

    A refused or unreachable port fails at once (a plain TCP connection first); the dask
    handshake then runs in a daemon thread with a hard deadline, because ``Client(timeout=)``
    does not bound it: a port where something else answers (an HTTP server) hung for more
    than 10 minutes (issue 16 review).

    Raises
    ------
    ParameterError
        Nothing listens there, the handshake failed, or no answer within ``timeout``.
    """
    import socket
    import threading

    from distributed import Client

    timeout = CONNECT_TIMEOUT_S if timeout is None else float(timeout)
    m = _SCHEDULER_RE.match(address)
    if m is not None and m.group(1) in (None, "tcp", "tls"):
        try:
            socket.create_connection((m.group(2).strip("[]"), int(m.group(3))),
                                     timeout=min(5.0, timeout)).close()
        except OSError as exc:
            raise _unreachable(address, f"nothing answers ({exc})") from None
    box: dict[str, Any] = {}

    def attempt():
        try:
            box["client"] = Client(address, timeout=timeout, set_as_default=False,
                                   **({"security": security} if security is not None else {}))
        except BaseException as exc:  # reported below, in the caller's thread
            box["error"] = exc

    thread = threading.Thread(target=attempt, name="rotorlab-dask-connect", daemon=True)
    thread.start()
    thread.join(timeout + 5.0)
    if thread.is_alive():
        raise _unreachable(address, f"no dask scheduler answered within {timeout + 5.0:g} s "
                           "(is another program listening on that port?)")
    if "error" in box:
        exc = box["error"]
        got = f"{type(exc).__name__}: {str(exc)[:200]}"
        if address.startswith("tls://") or security is not None:
            raise ParameterError(message(
                "The TLS connection to the dask scheduler", "a scheduler that accepts this "
                "client's certificate", f"{address}: {got}", "give --tls-ca-file (the CA that "
                "signed the scheduler's certificate) and --tls-cert/--tls-key (a client "
                "certificate signed by the cluster's CA), and check the address is the "
                "scheduler's tls:// address.")) from None
        raise _unreachable(address, got) from None
    return box["client"]


def check_scheduler_address(address: str) -> str:
    """Check the form of a dask scheduler address before connecting (no timeout on a typo).

    Parameters
    ----------
    address : str
        ``"tcp://host:port"``, ``"host:port"`` (another dask protocol such as ``tls://`` is
        allowed), or ``"local"`` for local processes.

    Returns
    -------
    str
        The address, stripped.

    Raises
    ------
    ParameterError
        If the address does not have that form or the port is not in 1..65535.
    """
    text = str(address).strip()
    if text == "local":
        return text
    m = _SCHEDULER_RE.match(text)
    if m is None or not 1 <= int(m.group(3)) <= 65535:
        raise ParameterError(message(
            "The dask scheduler address", "of the form tcp://HOST:PORT or HOST:PORT (port "
            "1-65535)", repr(address), "give the address `dask scheduler` prints, e.g. "
            "--scheduler tcp://127.0.0.1:8786 (or unset DASK_SCHEDULER_ADDRESS for local "
            "processes)."))
    return text
#: Values of one grid axis checked by :func:`validate_grid` before a sweep (the rest run
#: unchecked; the analysis still validates each point when it runs).
MAX_VALIDATED_PER_AXIS = 200
#: Time budget of the grid check (s): beyond it the remaining values are checked as they run.
MAX_VALIDATION_S = 10.0
#: Attempts of a point whose worker died before it is recorded as failed.
MAX_ATTEMPTS = 3


# -- worker side --------------------------------------------------------------------------
_THREADS_LIMITED = False
_NUMBA_LIMITED = False


def limit_worker_threads() -> None:
    """Limit BLAS/OpenMP (threadpoolctl, environment) and numba to one thread in this process.

    Meant for worker processes; idempotent and cheap after the first call.
    """
    global _THREADS_LIMITED, _NUMBA_LIMITED
    # The flags are per process: a forked worker inherits the parent's flags but not
    # necessarily its limits (the parent may have restored them since), so key them by pid.
    if _THREADS_LIMITED != os.getpid():
        for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS",
                    "VECLIB_MAXIMUM_THREADS"):
            os.environ[var] = "1"  # for libraries loaded later in this process
        # NUMBA_NUM_THREADS only before numba is imported: numba re-reads the environment at
        # every compilation and raises if the value differs from the one its thread pool was
        # launched with (issue 16: every point failed on a cold numba cache). Once numba is
        # loaded, set_num_threads below limits it instead.
        if "numba" not in sys.modules:
            os.environ["NUMBA_NUM_THREADS"] = "1"
        _THREADS_LIMITED = os.getpid()
    # Every call (once per batch, about 1 ms): a library loaded since the last call, or a
    # context manager in the task that restored its own limits, may have more threads again.
    from threadpoolctl import threadpool_limits

    threadpool_limits(limits=1)
    if _NUMBA_LIMITED != os.getpid() and "numba" in sys.modules:
        with contextlib.suppress(Exception):
            sys.modules["numba"].set_num_threads(1)
        _NUMBA_LIMITED = os.getpid()


def _pool_initializer() -> None:
    """Set up a pool worker: ignore Ctrl-C (the driver handles it), die with the driver."""
    import signal

    signal.signal(signal.SIGINT, signal.SIG_IGN)
    if sys.platform.startswith("linux"):
        with contextlib.suppress(Exception):
            import ctypes

            ctypes.CDLL("libc.so.6", use_errno=True).prctl(1, signal.SIGKILL)  # PDEATHSIG
    limit_worker_threads()


def _clean_metrics(res: Any) -> dict[str, np.ndarray]:
    if not isinstance(res, Mapping):
        raise TypeError(f"the sweep function must return a dict of metrics, got "
                        f"{type(res).__name__}")
    out = {}
    for name, value in res.items():
        if not isinstance(name, str):
            raise TypeError(f"metric names must be strings, got {name!r}")
        arr = np.asarray(value)
        if arr.dtype.kind in "biuf":
            arr = arr.astype(np.float64)
        elif arr.dtype.kind == "c":
            arr = arr.astype(np.complex128)
        elif isinstance(value, str):
            arr = np.asarray(value, dtype=object)  # a label (e.g. the method used)
        else:
            raise TypeError(f"metric {name!r} must be a number, a numeric array or a string, "
                            f"got {type(value).__name__}")
        out[name] = arr
    return out


def run_batch(func: Callable, base: Mapping[str, Any] | None,
              items: list[tuple[str, dict[str, Any]]], limit_threads: bool = True
              ) -> list[PointRecord]:
    """Evaluate ``func`` on a batch of points (runs in a worker).

    Parameters
    ----------
    func : callable
        ``func(config) -> dict of metrics``.
    base : dict or None
        Base configuration; each point's values are set into a copy of it. If None, the
        function receives the point's values as a nested dict.
    items : list of (key, values)
        The points.
    limit_threads : bool
        Call :func:`limit_worker_threads` first (True in workers).

    Returns
    -------
    list of PointRecord
        One record per point; a point whose function raised is a failed record.
    """
    if limit_threads:
        limit_worker_threads()
    out = []
    for key, values in items:
        t0 = time.perf_counter()
        try:
            config = apply_overrides(base, values) if base is not None else unflatten(values)
            metrics = _clean_metrics(func(config))
            out.append(PointRecord(key, metrics, None, time.perf_counter() - t0))
        except Exception as exc:
            msg = f"{type(exc).__name__}: {exc}".strip()
            out.append(PointRecord(key, None, msg, time.perf_counter() - t0))
    return out


# -- execution back ends ------------------------------------------------------------------
class _InlineExecutor:
    """Runs submitted calls immediately in this process (``workers=1``)."""

    def submit(self, fn, *args, **kwargs) -> cf.Future:
        fut: cf.Future = cf.Future()
        try:
            fut.set_result(fn(*args, **kwargs))
        except Exception as exc:
            fut.set_exception(exc)
        return fut

    def shutdown(self, wait: bool = True, cancel_futures: bool = False) -> None:
        pass


class _Backend:
    """An executor plus what the driver needs to know about it."""

    def __init__(self, workers: int | None, scheduler: Any, mp_context: str | None,
                 security: Any = None):
        self.client = None
        self.security = security
        self._own_client = False
        self.address = None
        if scheduler is None:
            scheduler = os.environ.get("DASK_SCHEDULER_ADDRESS") or None
        if scheduler == "local":
            scheduler = None
        self.mp_context = mp_context
        if scheduler is not None:
            self.kind = "dask"
            self._connect(scheduler)
        else:
            n = workers if workers is not None else _cpu_count()
            if not isinstance(n, int) or n < 1:
                raise ParameterError(message("The number of sweep workers", "an integer >= 1",
                                             workers, "give e.g. workers=2."))
            self.slots = n
            if n == 1:
                self.kind = "serial"
                self.executor = _InlineExecutor()
            else:
                self.kind = "processes"
                self.executor = self._new_pool()

    def _new_pool(self):
        import multiprocessing as mp

        ctx = mp.get_context(self.mp_context) if self.mp_context else None
        return cf.ProcessPoolExecutor(max_workers=self.slots, mp_context=ctx,
                                      initializer=_pool_initializer)

    def _connect(self, scheduler) -> None:
        try:
            from distributed import Client
        except ImportError:
            raise ParameterError(message("Running a sweep on a dask scheduler", "dask."
                                         "distributed installed", "not installed",
                                         "pip install 'rotorlab[cluster]'.")) from None
        if isinstance(scheduler, Client):
            self.client = scheduler
        else:
            self.client = connect_scheduler(check_scheduler_address(scheduler),
                                            security=self.security)
            self._own_client = True
        self.address = self.client.scheduler.address
        try:
            self.client.wait_for_workers(1, timeout=60)
        except Exception:
            self.close()
            raise ParameterError(message("The dask cluster", "at least one worker", "none "
                                         f"within 60 s at {self.address}", "start `dask worker "
                                         f"{self.address}`.")) from None
        self.slots = max(1, sum(self.client.nthreads().values()))
        self.executor = self.client.get_executor(pure=False)

    @property
    def max_inflight(self) -> int:
        return 1 if self.kind == "serial" else 2 * self.slots

    def restart(self) -> None:
        """Replace a broken process pool."""
        if self.kind == "processes":
            self._kill_pool()
            self.executor = self._new_pool()

    def _kill_pool(self) -> None:
        procs = list(getattr(self.executor, "_processes", {}).values())
        self.executor.shutdown(wait=False, cancel_futures=True)
        for p in procs:
            with contextlib.suppress(Exception):
                p.terminate()
        for p in procs:
            with contextlib.suppress(Exception):
                p.join(timeout=5)

    def close(self, kill: bool = False) -> None:
        if getattr(self, "_closed", False):
            return
        self._closed = True
        if self.kind == "processes":
            if kill:
                self._kill_pool()
            else:
                self.executor.shutdown(wait=True)
        elif self.kind == "dask" and self.client is not None:
            with contextlib.suppress(Exception):
                self.executor.shutdown(wait=False)
            if self._own_client:
                with contextlib.suppress(Exception):
                    self.client.close(timeout=10)


def _cpu_count() -> int:
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not Linux
        return max(1, os.cpu_count() or 1)


class _BatchSizer:
    """Batch size from the measured cost per point (median of the last 256 points)."""

    def __init__(self, fixed: int | None, slots: int, target_s: float):
        self.fixed, self.slots, self.target_s = fixed, slots, target_s
        self.costs: collections.deque[float] = collections.deque(maxlen=256)

    def update(self, records: list[PointRecord]) -> None:
        self.costs.extend(r.elapsed_s for r in records)

    def next(self, remaining: int) -> int:
        if self.fixed:
            return self.fixed
        cap = max(1, math.ceil(remaining / (4 * self.slots)))
        if not self.costs:
            return 1
        cost = max(statistics.median(self.costs), 1e-7)
        return max(1, min(cap, math.ceil(self.target_s / cost)))


# -- the driver ---------------------------------------------------------------------------
def function_identity(func: Callable | str) -> str:
    """A stable name of the swept function (for the store fingerprint)."""
    if isinstance(func, str):
        from rotorlab.sweep.analyses import target_of

        return target_of(func)
    if isinstance(func, functools.partial):
        return (f"partial({function_identity(func.func)}, args={func.args!r}, "
                f"kwargs={sorted(func.keywords.items())!r})")
    mod = getattr(func, "__module__", None) or "?"
    name = getattr(func, "__qualname__", None) or type(func).__qualname__
    return f"{mod}:{name}"


def _resolve(func: Callable | str) -> tuple[Callable, str]:
    if isinstance(func, str):
        from rotorlab.sweep.analyses import resolve

        fn = resolve(func)
    elif callable(func):
        fn = func
    else:
        raise ParameterError(message("The sweep function", "a callable or an analysis name",
                                     func, "pass e.g. 'demo.oscillator'."))
    identity = function_identity(func)
    try:
        pickle.dumps(fn)
    except Exception:
        raise ParameterError(message(
            "The sweep function", "importable (a function defined at the top level of a "
            "module) so that worker processes can load it", repr(fn),
            "move it to module level, or use a registered analysis name.")) from None
    return fn, identity


def validate_grid(func: Callable | str, grid: Grid, base: Mapping[str, Any] | None) -> None:
    """Check every value of every grid axis with the analysis's own input checks, before any
    point runs (issue 16: a wrong unit in a grid was N failed points, not one error).

    Each axis value is applied to the base (the other axes at their first value) and given to
    the analysis's validator (:func:`rotorlab.sweep.analyses.validator_for`: the same spec
    parsing the analysis does, without computing). Functions without a validator are not
    checked here.

    Raises
    ------
    ParameterError
        Naming the axis, the value and the spec's own message.
    """
    from rotorlab.sweep.analyses import validator_for

    check = validator_for(func)
    if check is None:
        return
    axes = grid.axes
    first = {name: values[0] for name, values in axes.items()}

    def config_of(point):
        return apply_overrides(base, point) if base is not None else unflatten(point)

    # Each value goes into the base alone when the base itself passes, so that the error names
    # the right axis; otherwise the other axes take their first grid values, and a failure of
    # that combination is reported as such (the base or a first value may be at fault).
    try:
        check(config_of({} if base is not None else first))
        others: dict[str, Any] = {} if base is not None else first
    except ParameterError:
        try:
            check(config_of(first))
        except ParameterError as exc:
            shown = ", ".join(f"{k} = {v!r}" for k, v in first.items())
            raise ParameterError(
                f"The sweep's base configuration, with every grid axis at its first value "
                f"({shown}), is not valid for this analysis (checked before running any "
                f"point): {exc}") from None
        others = first
    deadline = time.perf_counter() + MAX_VALIDATION_S
    for group in grid.groups:  # zipped axes (and explicit point lists) advance together
        for i in range(min(len(axes[group[0]]), MAX_VALIDATED_PER_AXIS)):
            if time.perf_counter() > deadline:
                return  # the remaining values are checked by each point as it runs
            point = {**others, **{name: axes[name][i] for name in group}}
            try:
                check(config_of(point))
            except ParameterError as exc:
                where = ", ".join(f"{name} = {axes[name][i]!r}" for name in group)
                raise ParameterError(
                    f"The sweep grid value {where} is not valid for this analysis (checked "
                    f"before running any point): {exc}") from None


def _show_progress(progress: bool | str) -> bool:
    if progress == "always":
        return True
    if progress is True:
        return sys.stderr.isatty()
    return False


def run_sweep(func: Callable | str, grid: Grid, store_dir: str | Path, *,
              base: Mapping[str, Any] | None = None, batch_size: int | None = None,
              workers: int | None = None, scheduler: Any = None,
              progress: bool | str = True, resume: bool = True, force: bool = False,
              retry_failed: bool = False, mp_context: str | None = None,
              validate: bool = True, security: Any = None) -> SweepResult:
    """Evaluate ``func`` at every point of ``grid``, storing each finished batch on disk.

    Parameters
    ----------
    func : callable or str
        ``func(config: dict) -> dict[str, float | ndarray]``, importable (picklable), or
        the name of a registered analysis (:mod:`rotorlab.sweep.analyses`).
    grid : Grid
        The points.
    store_dir : str or Path
        Directory of the resumable store (:class:`~rotorlab.sweep.store.SweepStore`).
    base : dict, optional
        Base configuration (not modified). Each point's values are set at their dotted
        paths in a copy of it; every path must exist in it. Without a base the function
        receives the point's values as a nested dict.
    batch_size : int, optional
        Points per task; None adapts it to the measured cost per point.
    workers : int, optional
        Local worker processes (default: one per available core); 1 runs in this process.
        Ignored with a dask scheduler.
    scheduler : str or distributed.Client, optional
        Dask scheduler address (``"tcp://127.0.0.1:8786"``) or a client. Default: the
        ``DASK_SCHEDULER_ADDRESS`` environment variable if set, else local processes
        (``"local"`` forces local processes).
    progress : bool or "always"
        Progress bar on stderr: True shows it when stderr is a terminal, "always" shows it
        anyway, False never.
    resume : bool
        Keep finished points of an existing store (False starts over).
    force : bool
        Adopt a store made with another grid/function/base (finished points whose values
        are in ``grid`` are kept).
    retry_failed : bool
        Compute again the points recorded as failed.
    mp_context : str, optional
        Multiprocessing start method for the local pool (``"fork"``, ``"spawn"``...).
    validate : bool
        Check every grid value with the analysis's own input checks before any point runs
        (:func:`validate_grid`); False leaves it to each point (a bad value is then a failed
        point, recorded with its message).
    security : distributed.security.Security, optional
        TLS certificates for a ``tls://`` scheduler
        (:func:`rotorlab.sweep.security.scheduler_security`).

    Returns
    -------
    SweepResult
        The merged dataset (all points of the store) and run statistics.

    Raises
    ------
    ParameterError
        Bad function, a grid path missing from ``base``, a store made by another sweep,
        an unreachable scheduler.
    KeyboardInterrupt
        Re-raised after the finished batches are written and the workers stopped.
    """
    if not isinstance(grid, Grid):
        raise ParameterError(message("The sweep grid", "a rotorlab.sweep.Grid", type(grid)
                                     .__name__, "build one with Grid({...})."))
    if batch_size is not None and (not isinstance(batch_size, int) or batch_size < 1):
        raise ParameterError(message("The sweep batch_size", "an integer >= 1 or None",
                                     batch_size, "give e.g. batch_size=20, or leave it out."))
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int)
                                or workers < 1):  # checked before the store is created
        raise ParameterError(message("The number of sweep workers", "an integer >= 1", workers,
                                     "give e.g. workers=2 (--workers 2)."))
    fn, identity = _resolve(func)
    if base is not None:
        base = copy.deepcopy(dict(base))
        check_paths(base, grid.names)
    if validate:
        validate_grid(func, grid, base)
    # a dask cluster is connected before the store is created: a bad scheduler is one error
    # and leaves nothing behind (local pools start lazily and cannot fail that way)
    address = scheduler if scheduler is not None else os.environ.get("DASK_SCHEDULER_ADDRESS")
    early = (_Backend(workers, scheduler, mp_context, security) if address and address != "local"
             else None)
    try:
        return _run_with_store(fn, identity, grid, store_dir, base, func, batch_size, workers,
                               scheduler, mp_context, progress, resume, force, retry_failed, early)
    finally:
        if early is not None:
            early.close()


def _run_with_store(fn, identity, grid, store_dir, base, func, batch_size, workers, scheduler,
                    mp_context, progress, resume, force, retry_failed, early) -> SweepResult:
    t_start = time.perf_counter()
    with store_lock(store_dir):
        store = SweepStore.open(store_dir, grid=grid, function=identity, base=base,
                                resume=resume, force=force)
        done = store.completed_keys(include_failed=not retry_failed)
        todo = collections.deque((p.key, p.values) for p in grid.points() if p.key not in done)
        n_before = len(grid) - len(todo)
        from rotorlab.sweep.cost import check_sweep  # points x cost, before any point runs

        check_sweep(func, grid, base, len(todo), None if scheduler is not None else workers)
        stats = {"points_computed": 0, "points_failed_now": 0, "tasks": 0}
        backend = None
        bar = None
        try:
            if todo:
                backend = early if early is not None else _Backend(workers, scheduler, mp_context)
                from tqdm.auto import tqdm

                bar = tqdm(total=len(grid), initial=n_before, desc="sweep", unit="pt",
                           file=sys.stderr, disable=not _show_progress(progress),
                           mininterval=0.5, dynamic_ncols=True)
                _drive(fn, base, todo, backend, store, batch_size, bar, stats)
        finally:
            if bar is not None:
                bar.close()
        t_run = time.perf_counter() - t_start
        ds = store.merge(units=getattr(fn, "metric_units", None))
    n_tasks = stats["tasks"]
    ds.attrs.update({
        "run_points_computed": stats["points_computed"], "run_wall_s": t_run,
        "run_points_per_s": stats["points_computed"] / t_run if t_run > 0 else 0.0,
        "run_tasks": n_tasks,
        "run_mean_batch_size": stats["points_computed"] / n_tasks if n_tasks else 0.0,
        "run_backend": backend.kind if backend else "none",
        "run_workers": backend.slots if backend else 0,
        "run_scheduler": (backend.address or "") if backend else "",
        "run_store": str(Path(store_dir).resolve()),
    })
    return SweepResult(ds)


def _drive(fn, base, todo: collections.deque, backend: _Backend, store: SweepStore,
           batch_size: int | None, bar, stats: dict) -> None:
    """Keep the workers fed, collect finished batches, write them to the store.

    Finished records are buffered for at most ``FLUSH_FACTOR`` times the duration of the
    previous write (capped at ``MAX_FLUSH_S``), so that writing stays a small part of the
    driver's time however small the tasks are; every record is on disk within that delay.
    """
    sizer = _BatchSizer(batch_size, backend.slots, TARGET_BATCH_S[backend.kind])
    limit = backend.kind != "serial"
    attempts: collections.Counter[str] = collections.Counter()
    retry: collections.deque = collections.deque()  # points of lost tasks, sent one by one
    inflight: dict[cf.Future, list] = {}
    suspects: set[cf.Future] = set()  # tasks retrying points of a lost task
    buffer: list[PointRecord] = []
    flush = {"last": time.perf_counter(), "cost": 0.0, "n": 0}
    write_costs: collections.deque[float] = collections.deque(maxlen=3)
    context = contextlib.nullcontext()
    if backend.kind == "serial":
        from rotorlab.core.threads import single_threaded

        context = single_threaded()

    def submit_more() -> None:
        while (retry or todo) and len(inflight) < backend.max_inflight:
            if suspects & inflight.keys():
                return
            suspect = bool(retry)
            if suspect:
                # Points of a lost task run alone, one at a time, so that a point that kills
                # its worker is identified and the others are not charged for it.
                if inflight:
                    return
                chunk = [retry.popleft()]
            else:
                n = min(sizer.next(len(todo)), len(todo))
                chunk = [todo.popleft() for _ in range(n)]
            fut = backend.executor.submit(run_batch, fn, base, chunk, limit)
            inflight[fut] = chunk
            if suspect:
                suspects.add(fut)
            stats["tasks"] += 1

    def lost(chunk, exc) -> None:
        for item in chunk:
            attempts[item[0]] += 1
            if attempts[item[0]] >= MAX_ATTEMPTS:
                buffer.append(PointRecord(item[0], None, "WorkerError: the worker died or was "
                                          f"lost computing this point {MAX_ATTEMPTS} times "
                                          f"({exc!r})", 0.0))
            else:
                retry.append(item)

    def harvest(finished) -> None:
        broken = None
        for fut in finished:
            chunk = inflight.pop(fut)
            suspects.discard(fut)
            try:
                records = fut.result()
            except Exception as exc:  # the task itself failed (worker died, lost, ...)
                if isinstance(exc, cf.process.BrokenProcessPool):
                    broken = exc
                lost(chunk, exc)
                continue
            buffer.extend(records)
            sizer.update(records)
            n_failed = sum(not r.ok for r in records)
            stats["points_failed_now"] += n_failed
            bar.update(len(records))
            if stats["points_failed_now"]:
                bar.set_postfix(failed=stats["points_failed_now"], refresh=False)
        if broken is not None:
            for fut in list(inflight):  # the pool is gone: its other tasks are lost too
                suspects.discard(fut)
                lost(inflight.pop(fut), broken)
            backend.restart()

    def flush_due() -> float:
        """Seconds until the buffer must be written (0: now)."""
        interval = min(FLUSH_FACTOR * flush["cost"], MAX_FLUSH_S)
        return max(0.0, flush["last"] + interval - time.perf_counter())

    def write(force: bool = False) -> None:
        if not buffer or (not force and flush_due() > 0):
            return
        t0 = time.perf_counter()
        stored = store.write_batch(buffer)
        buffer.clear()
        now = time.perf_counter()
        flush["n"] += 1
        if flush["n"] > 1:  # the first write pays one-off imports: not representative
            write_costs.append(now - t0)
            flush["cost"] = min(write_costs)
        flush["last"] = now
        stats["points_computed"] += len(stored)

    interrupted = False
    try:
        with context:
            while todo or retry or inflight:
                submit_more()
                timeout = flush_due() if buffer else None
                finished, _ = cf.wait(list(inflight), timeout=timeout,
                                      return_when=cf.FIRST_COMPLETED)
                harvest(finished)
                if backend.kind != "serial":
                    submit_more()  # keep the workers busy while the buffer is written
                write()
            write(force=True)
    except KeyboardInterrupt:
        interrupted = True
        for fut in [f for f in inflight if f.done()]:
            with contextlib.suppress(BaseException):
                buffer.extend(fut.result())
        with contextlib.suppress(Exception):
            write(force=True)
        raise
    finally:
        backend.close(kill=interrupted)


# -- the result ---------------------------------------------------------------------------
class SweepResult(Result):
    """The merged outcome of a sweep.

    ``data`` is the labelled dataset of :meth:`rotorlab.sweep.store.SweepStore.merge`
    (one variable per metric, ``status``, ``error``, ``elapsed_s``), with the run
    statistics in its attributes (``run_points_per_s``, ``run_tasks``...).
    """

    @property
    def scalar_metrics(self) -> list[str]:
        """Names of the metrics with one value per point."""
        dims = set(self.data["status"].dims)
        return [v for v in self.data.data_vars
                if v not in ("status", "error", "elapsed_s") and set(self.data[v].dims) == dims
                and self.data[v].dtype.kind in "fc"]

    def failures(self) -> list[dict[str, Any]]:
        """The failed points: their axis values and error messages."""
        ds = self.data
        status = ds["status"].values.ravel()
        errors = ds["error"].values.ravel()
        axes = [c for c in ds.coords if c != "point_key" and c not in ds.dims
                or c in ds["status"].dims]
        out = []
        flat = {c: np.broadcast_to(ds[c].broadcast_like(ds["status"]).values,
                                   ds["status"].shape).ravel() for c in axes}
        for i in np.flatnonzero(status == "failed"):
            row = {c: _plain(flat[c][i]) for c in axes}
            row["error"] = str(errors[i])
            out.append(row)
        return out

    def distinct_errors(self, n: int = 5) -> list[dict[str, Any]]:
        """The first ``n`` distinct error messages of the failed points, with their counts
        (most frequent first)."""
        errors = self.data["error"].values.ravel()[self.data["status"].values.ravel() == "failed"]
        counts = collections.Counter(str(e) for e in errors)
        return [{"error": e, "count": c} for e, c in counts.most_common(n)]

    def failure_message(self) -> str | None:
        """One paragraph on the failed points (how many, the distinct errors), or None."""
        s = self.summary()
        if not s["n_failed"]:
            return None
        errs = "; ".join(f"{d['count']} x {d['error']}" for d in s["failed_errors"])
        return (f"{s['n_failed']} of {s['n_points']} sweep points failed. First distinct "
                f"errors: {errs}")

    def raise_for_failures(self, what: str = "The sweep",
                           fix: str = "correct the cause and run again (finished points are "
                           "kept in the store).") -> SweepResult:
        """Raise :class:`~rotorlab.core.errors.PointsFailedError` if any point failed (for
        callers that need every point); return ``self`` otherwise."""
        msg = self.failure_message()
        if msg is not None:
            store = self.data.attrs.get("run_store", "")
            where = f" The store is {store}." if store else ""
            raise PointsFailedError(f"{what}: {msg}.{where} Fix: {fix}")
        return self

    def summary(self) -> dict[str, Any]:
        """Points done/failed/pending, throughput of this run, range of scalar metrics,
        the first distinct errors of the failed points."""
        a = self.data.attrs
        out = {"kind": self.kind, "function": a.get("function"),
               "n_points": int(a.get("n_points", 0)), "n_ok": int(a.get("n_ok", 0)),
               "n_failed": int(a.get("n_failed", 0)), "n_pending": int(a.get("n_pending", 0)),
               "points_computed": int(a.get("run_points_computed", 0)),
               "wall_s": float(a.get("run_wall_s", 0.0)),
               "points_per_s": float(a.get("run_points_per_s", 0.0)),
               "tasks": int(a.get("run_tasks", 0)),
               "mean_batch_size": float(a.get("run_mean_batch_size", 0.0)),
               "backend": a.get("run_backend"), "workers": int(a.get("run_workers", 0)),
               "dims": {d: int(n) for d, n in self.data.sizes.items()
                        if d in self.data["status"].dims},
               "metrics": {}}
        out["failed_errors"] = self.distinct_errors() if out["n_failed"] else []
        ok = self.data["status"] == "ok"
        for name in self.scalar_metrics:
            v = self.data[name].where(ok).values
            v = v[np.isfinite(v)] if not np.iscomplexobj(v) else np.abs(v[np.isfinite(v)])
            out["metrics"][name] = ({"min": float(v.min()), "max": float(v.max())} if v.size
                                    else {"min": None, "max": None})
        return out

    def plot(self, ax=None, metrics: list[str] | None = None):
        """Plot each scalar metric against the first axis, one line per value of the second.

        Further dimensions are shown at their first value. Returns an array of Axes.
        """
        import matplotlib.pyplot as plt

        names = metrics or self.scalar_metrics
        if not names:
            raise ParameterError(message("Plotting the sweep", "at least one scalar metric",
                                         "none", "return scalar metrics from the function."))
        if ax is None:
            _, axs = plt.subplots(len(names), 1, figsize=(6.4, 2.6 * len(names)),
                                  squeeze=False)
            axs = axs[:, 0]
        else:
            axs = np.atleast_1d(ax)
        ds = self.data
        dims = list(ds["status"].dims)
        for a, name in zip(axs, names, strict=False):
            da = ds[name]
            if np.iscomplexobj(da.values):
                da = abs(da)
            extra = {d: 0 for d in dims[2:]}
            da = da.isel(extra) if extra else da
            xdim = dims[0]
            xlabel = _label(ds, xdim)
            xv = ds[xdim].values if dims[0] != "point" else None
            order = np.argsort(xv) if xv is not None and xv.dtype.kind in "iuf" else slice(None)
            if len(dims) >= 2 and dims[0] != "point":
                ldim = dims[1]
                for j in range(da.sizes[ldim]):
                    line = da.isel({ldim: j}).values
                    a.plot(xv[order], line[order], marker="o", ms=3,
                           label=f"{ldim} = {_with_unit(ds, ldim, ds[ldim].values[j])}")
                a.legend(fontsize=7)
            elif dims[0] == "point":
                axes = [c for c in ds.coords if ds[c].dims == ("point",) and c != "point_key"]
                x = ds[axes[0]].values if axes else np.arange(ds.sizes["point"])
                xlabel = _label(ds, axes[0]) if axes else "point"
                c = ds[axes[1]].values if len(axes) > 1 else None
                a.scatter(x, da.values, c=c if c is not None and c.dtype.kind in "if" else None,
                          s=12)
            else:
                a.plot(xv[order], da.values[order], marker="o", ms=3)
            a.set_xlabel(xlabel)
            a.set_ylabel(name)
            a.grid(True, alpha=0.3)
        if ax is None:
            axs[0].figure.tight_layout()
        return axs

    # -- persistence: a netCDF4 fallback where h5netcdf has no h5py ------------------------
    def save(self, path: str | Path) -> Path:
        """Write the result to netCDF (see :meth:`rotorlab.core.result.Result.save`)."""
        try:
            import h5py  # noqa: F401  (Result.save writes with h5netcdf, which needs it)

            return super().save(path)
        except ImportError:
            pass
        import json

        from rotorlab import __version__

        path = Path(path)
        ds = self.data.copy()
        for name in list(ds.data_vars):
            if np.iscomplexobj(ds[name].values):
                ds[f"{name}__re"], ds[f"{name}__im"] = ds[name].real, ds[name].imag
                ds = ds.drop_vars(name)
        attrs = {k: (json.dumps(v) if isinstance(v, (dict, list, tuple, bool)) or v is None
                     else v) for k, v in ds.attrs.items()}
        attrs.update(rotorlab_result=self.kind, rotorlab_version=__version__)
        ds.attrs = attrs
        path.parent.mkdir(parents=True, exist_ok=True)
        ds.to_netcdf(path, engine="netcdf4")
        return path

    @staticmethod
    def load(path: str | Path, check_version: bool = True) -> SweepResult:
        """Load a saved sweep result (refused if written by an incompatible rotorlab version;
        see :func:`rotorlab.core.result.check_saved_version`)."""
        import xarray as xr

        from rotorlab.core.result import check_saved_version

        with xr.open_dataset(path, engine=netcdf_engine()) as ds_in:
            ds = ds_in.load()
        if check_version:
            check_saved_version(ds.attrs.get("rotorlab_version"),
                                f"The sweep result file '{path}'")
        for name in list(ds.data_vars):
            if name.endswith("__re") and name[:-4] + "__im" in ds:
                ds[name[:-4]] = ds[name] + 1j * ds[name[:-4] + "__im"]
                ds = ds.drop_vars([name, name[:-4] + "__im"])
        ds.attrs.pop("rotorlab_result", None)
        return SweepResult(ds)


def _label(ds, name: str) -> str:
    units = ds[name].attrs.get("units") if name in ds.coords else None
    return f"{name} ({units})" if units else name


def _plain(v: Any) -> Any:
    return v.item() if isinstance(v, np.generic) else v


def _with_unit(ds, name: str, v: Any) -> str:
    """A grid value with its unit for a legend (``bearing.clearance = 10 um``)."""
    units = ds[name].attrs.get("units") if name in ds.coords else None
    v = _plain(v)
    if not units or isinstance(v, bool) or not isinstance(v, (int, float)):
        return f"{v}"
    if units == "m" and 0 < abs(v) < 1e-3:
        return f"{v * 1e6:g} um"
    if units == "m" and 0 < abs(v) < 1:
        return f"{v * 1e3:g} mm"
    return f"{v:g} {units}"


__all__ = ["SweepResult", "function_identity", "limit_worker_threads", "run_batch",
           "run_sweep"]
