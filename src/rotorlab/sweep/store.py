"""The on-disk store of a sweep: a manifest plus one small netCDF file per finished batch.

Layout of a store directory::

    store/
      manifest.json        grid, function, base configuration and their fingerprint
      batches/
        batch-000001.nc    the points of one finished batch (keys, status, metrics)
        ...
      .lock                held (flock) by the sweep that is running on the store

Every file is written under a temporary name, flushed to disk and then renamed into place
with :func:`os.replace`, which is atomic on POSIX and Windows: a batch file either exists
complete or not at all, so a sweep killed at any moment loses at most the batches that
were being computed. Left-over temporary files (``*.partial``) are ignored and removed
when the store is opened again; a batch file that cannot be read is renamed
``*.corrupt`` (with a :class:`RuntimeWarning`) and its points are computed again.

:meth:`SweepStore.merge` joins all batches into one labelled :class:`xarray.Dataset`
with one dimension per grid dimension (or a ``point`` dimension for irregular grids) and
one variable per metric, plus ``status`` (``"ok"``, ``"failed"``, ``"pending"``),
``error`` (the failure message) and ``elapsed_s`` (compute time of each point, s).

The batch files are written by the driver process only (results come back from the
workers), so the store needs no shared file system on a cluster. The files are netCDF-4
(HDF5), written with netCDF4 if it is installed, else with h5netcdf (see
:func:`netcdf_engine`).
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
import shutil
import warnings
from collections.abc import Iterable, Iterator, Mapping
from dataclasses import dataclass
from datetime import UTC, datetime
from functools import lru_cache
from pathlib import Path
from typing import Any

import numpy as np

from rotorlab.core.errors import ParameterError, message
from rotorlab.sweep.grid import Grid

#: Version of the on-disk layout.
STORE_FORMAT = 1
#: Names used by the store itself; metrics may not use them.
RESERVED = frozenset({"key", "ok", "error", "elapsed_s", "status", "point", "point_key"})
_PREFIX = "m__"


@dataclass(frozen=True)
class PointRecord:
    """The outcome of one point.

    Parameters
    ----------
    key : str
        The point's key (:func:`rotorlab.sweep.grid.point_key`).
    metrics : dict of str to ndarray, or None
        Metric name -> value (float64 or complex128 array, possibly 0-d, or a 0-d string
        array for a label such as a method name); None if failed.
    error : str or None
        ``"ExceptionType: message"`` if the point failed, else None.
    elapsed_s : float
        Compute time of the point (s).
    """

    key: str
    metrics: dict[str, np.ndarray] | None
    error: str | None
    elapsed_s: float

    @property
    def ok(self) -> bool:
        """True if the point finished without error."""
        return self.error is None

    def failed(self, error: str) -> PointRecord:
        """The same point recorded as failed with ``error``."""
        return PointRecord(self.key, None, error, self.elapsed_s)


@lru_cache(maxsize=1)
def netcdf_engine() -> str:
    """The xarray netCDF engine for sweep files: netCDF4 if installed, else h5netcdf.

    Both write netCDF-4 (HDF5) files that either can read; netCDF4 is preferred because it
    wrote and read small batch files 4-5 times faster than h5netcdf on this kind of machine
    (13 ms vs 58 ms to write, 10 ms vs 53 ms to read 80 points).
    """
    try:
        import netCDF4  # noqa: F401

        return "netcdf4"
    except ImportError:
        pass
    try:
        import h5py  # noqa: F401

        return "h5netcdf"
    except ImportError:
        raise ImportError("writing sweep stores needs netCDF4, or h5netcdf with h5py; install "
                          "one of them (pip install h5py)") from None


def _atomic_write_text(path: Path, text: str) -> None:
    tmp = path.with_name(f".{path.name}.{os.getpid()}.partial")
    with open(tmp, "w", encoding="utf-8") as fh:
        fh.write(text)
        fh.flush()
        os.fsync(fh.fileno())
    os.replace(tmp, path)


def _fsync(path: Path) -> None:
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


@contextlib.contextmanager
def store_lock(path: str | Path):
    """Hold the lock of the store directory ``path`` (created if missing).

    One sweep at a time may run on a store; the lock (``flock`` on ``path/.lock``) is
    released by the kernel if the process dies, so a killed sweep never leaves it stale.

    Raises
    ------
    ParameterError
        If another process holds the lock.
    """
    import fcntl

    path = Path(path)
    path.mkdir(parents=True, exist_ok=True)
    fh = open(path / ".lock", "a+")  # noqa: SIM115 - held for the block
    try:
        try:
            fcntl.flock(fh.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            raise ParameterError(message(
                f"The sweep store '{path}'", "free (not in use by another running sweep)",
                "locked", "wait for the other sweep or use another output directory.")
            ) from None
        yield path
    finally:
        fh.close()


def fingerprint_parts(grid: Grid, function: str, base: Mapping[str, Any] | None) -> dict[str, str]:
    """The parts of a sweep's identity: grid hash, function identity, base-config hash."""
    base_text = json.dumps(base, sort_keys=True, default=str) if base is not None else "null"
    return {"grid": grid.fingerprint(), "function": function,
            "base": hashlib.sha256(base_text.encode()).hexdigest()[:16]}


def _fingerprint(parts: Mapping[str, str]) -> str:
    text = json.dumps(dict(parts), sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


class SweepStore:
    """A sweep's store directory (see the module docstring for the layout).

    Use :meth:`open` to create or resume a store for a given grid and function; the
    constructor only reads an existing one (for example to merge it).

    Parameters
    ----------
    path : str or Path
        The store directory.
    """

    def __init__(self, path: str | Path):
        self.path = Path(path)
        self.batch_dir = self.path / "batches"
        mf = self.path / "manifest.json"
        if not mf.is_file():
            raise ParameterError(message(f"The sweep store '{self.path}'", "a directory with a "
                                         "manifest.json", "no manifest",
                                         "run the sweep first (rotorlab sweep CONFIG)."))
        self.manifest = json.loads(mf.read_text(encoding="utf-8"))
        self.grid = Grid.from_dict(self.manifest["grid"])
        self.corrupt_files: list[Path] = []
        self._index: dict[str, tuple[int, bool]] = {}   # key -> (seq, ok)
        self._shapes: dict[str, tuple[tuple[int, ...], str]] = {}  # name -> (shape, kind)
        self._seq = 0
        self._cache: dict[str, Any] = {}  # batch file name -> its dataset (read or written)
        self._scan()

    # -- creation / resume ----------------------------------------------------------------
    @classmethod
    def open(cls, path: str | Path, *, grid: Grid, function: str,
             base: Mapping[str, Any] | None = None, resume: bool = True,
             force: bool = False) -> SweepStore:
        """Create a store, or reopen one made by the same grid, function and base config.

        Parameters
        ----------
        path : str or Path
            The store directory (created if missing).
        grid : Grid
            The sweep grid.
        function : str
            Identity of the swept function (``"module:qualname"`` or analysis name).
        base : dict, optional
            The base configuration the points override.
        resume : bool
            Keep the finished points of an existing store. False deletes them.
        force : bool
            Adopt an existing store made with a different grid/function/base: its finished
            points whose parameter values are in ``grid`` are kept (use it after extending
            a grid, when the function is unchanged).

        Raises
        ------
        ParameterError
            If the store exists with a different fingerprint and neither ``force`` nor
            ``resume=False`` is given, or if ``path`` is a non-empty directory that is not a
            sweep store.
        """
        path = Path(path)
        parts = fingerprint_parts(grid, function, base)
        fp = _fingerprint(parts)
        mf = path / "manifest.json"
        if path.exists() and not mf.is_file() and any(
                p.name not in ("batches", ".lock") for p in path.iterdir()):
            raise ParameterError(message(f"The sweep store directory '{path}'", "empty or a "
                                         "sweep store", "a directory with other files",
                                         "choose another output directory."))
        if mf.is_file():
            old = json.loads(mf.read_text(encoding="utf-8"))
            if resume:  # finished points of an incompatible rotorlab are not reused
                from rotorlab.core.result import check_saved_version

                check_saved_version(old.get("rotorlab_version"), f"The sweep store '{path}' "
                                    "(to resume; --no-resume starts over)")
            if not resume:
                shutil.rmtree(path / "batches", ignore_errors=True)
            elif old.get("fingerprint") != fp and not force:
                diff = [k for k, v in parts.items() if old.get("parts", {}).get(k) != v]
                raise ParameterError(message(
                    f"The sweep store '{path}'", "made by the same grid, function and base "
                    "configuration in order to resume", f"a store whose {', '.join(diff)} "
                    "differ(s)", "use --no-resume (resume=False) to start over, another "
                    "output directory, or --force to keep the finished points that are in "
                    "the new grid."))
        path.mkdir(parents=True, exist_ok=True)
        (path / "batches").mkdir(exist_ok=True)
        from rotorlab import __version__

        manifest = {
            "format": STORE_FORMAT, "rotorlab_version": __version__, "fingerprint": fp,
            "parts": parts, "function": function,
            "grid": grid.to_dict(), "base": base,
            "created": datetime.now(UTC).isoformat(timespec="seconds"),
        }
        _atomic_write_text(mf, json.dumps(manifest, indent=1, default=str))
        return cls(path)

    def locked(self):
        """Hold the store's lock (one running sweep per store); released even on SIGKILL."""
        return store_lock(self.path)

    # -- reading --------------------------------------------------------------------------
    def _batch_files(self) -> list[Path]:
        return sorted(self.batch_dir.glob("batch-*.nc"))

    def _scan(self) -> None:
        if not self.batch_dir.is_dir():
            return
        for tmp in self.batch_dir.glob(".*.partial"):
            with contextlib.suppress(OSError):
                tmp.unlink()  # a write interrupted before its rename: never part of the store
        for f in self._batch_files():
            seq = int(f.stem.split("-")[1])
            self._seq = max(self._seq, seq)
            try:
                ds = self._read(f)
            except Exception as exc:  # unreadable: set aside, recompute its points
                bad = f.with_suffix(".nc.corrupt")
                os.replace(f, bad)
                self.corrupt_files.append(bad)
                warnings.warn(f"sweep store: unreadable batch file {f.name} set aside as "
                              f"{bad.name} ({type(exc).__name__}); its points will be "
                              "computed again.", RuntimeWarning, stacklevel=3)
                continue
            self._cache[f.name] = ds
            for k, ok in zip(_text(ds["key"].values), ds["ok"].values, strict=True):
                self._index[str(k)] = (seq, bool(ok))
            for name, spec in _metric_shapes(ds).items():
                self._shapes.setdefault(name, spec)

    @staticmethod
    def _read(path: Path):
        import xarray as xr

        with xr.open_dataset(path, engine=netcdf_engine()) as ds:
            ds = ds.load()
        if "key" not in ds or "ok" not in ds:
            raise ValueError("not a batch file")
        return ds

    def completed_keys(self, include_failed: bool = True) -> set[str]:
        """Keys of the points already recorded (finished or, optionally, failed)."""
        return {k for k, (_, ok) in self._index.items() if ok or include_failed}

    def failed_keys(self) -> set[str]:
        """Keys of the points recorded as failed."""
        return {k for k, (_, ok) in self._index.items() if not ok}

    def _datasets(self) -> Iterator[Any]:
        """The batch datasets, oldest first (read once, then cached)."""
        for f in self._batch_files():
            ds = self._cache.get(f.name)
            if ds is None:
                ds = self._cache[f.name] = self._read(f)
            yield ds

    def records(self) -> Iterator[PointRecord]:
        """All stored records, oldest batch first (a later record of a key supersedes)."""
        for ds in self._datasets():
            shapes = _metric_shapes(ds)
            errors = _text(ds["error"].values)
            for i, key in enumerate(_text(ds["key"].values)):
                ok = bool(ds["ok"].values[i])
                metrics = None
                if ok:
                    metrics = {}
                    for name, (_, kind) in shapes.items():
                        metrics[name] = np.asarray(_values(ds, name, kind)[i])
                err = None if ok else str(errors[i])
                yield PointRecord(str(key), metrics, err, float(ds["elapsed_s"].values[i]))

    # -- writing --------------------------------------------------------------------------
    def normalize(self, rec: PointRecord) -> PointRecord:
        """Check a record's metrics against the store's (names, fixed shapes); a record
        that does not fit becomes a failed record explaining why."""
        if rec.metrics is None:
            return rec
        axis_names = set(self.grid.names)
        for name, value in rec.metrics.items():
            if name in RESERVED or name in axis_names or "/" in name or not name:
                return rec.failed(f"ParameterError: the metric name {name!r} is reserved or "
                                  "invalid; rename it (not a grid axis, no '/').")
            shape, kind = value.shape, _kind(value)
            if kind == "U" and shape != ():
                return rec.failed(f"ShapeError: text metric {name!r} must be a single string.")
            known = self._shapes.get(name)
            if known is not None and known[0] != shape:
                return rec.failed(f"ShapeError: metric {name!r} has shape {shape}, earlier "
                                  f"points gave {known[0]}; metrics must have a fixed shape.")
            if known is not None and kind != known[1] and {kind, known[1]} != {"f", "c"}:
                return rec.failed(f"ShapeError: metric {name!r} is of kind {kind!r}, earlier "
                                  f"points gave {known[1]!r} (f: real, c: complex, U: text).")
            if known is not None and kind == "c" and known[1] == "f":
                return rec.failed(f"ShapeError: metric {name!r} is complex, earlier points "
                                  "gave real values.")
        for name, value in rec.metrics.items():
            self._shapes.setdefault(name, (value.shape, _kind(value)))
        return rec

    def write_batch(self, records: Iterable[PointRecord]) -> list[PointRecord]:
        """Write records as one new batch file (atomically); return them as stored.

        Records whose metrics do not fit the store are stored as failed (see
        :meth:`normalize`).
        """
        recs = [self.normalize(r) for r in records]
        if not recs:
            return []
        self._seq += 1
        final = self.batch_dir / f"batch-{self._seq:06d}.nc"
        tmp = self.batch_dir / f".{final.name}.{os.getpid()}.partial"
        ds = self._to_dataset(recs)
        ds.to_netcdf(tmp, engine=netcdf_engine())
        _fsync(tmp)
        os.replace(tmp, final)
        self._cache[final.name] = ds
        for r in recs:
            self._index[r.key] = (self._seq, r.ok)
        return recs

    def _to_dataset(self, recs: list[PointRecord]):
        import xarray as xr

        n = len(recs)
        data: dict[str, Any] = {
            # bytes, not str: fixed-width char arrays write 2-5x faster than netCDF strings
            "key": (("point",), np.array([r.key.encode() for r in recs], dtype=bytes)),
            "ok": (("point",), np.array([r.ok for r in recs], dtype=np.int8)),
            "error": (("point",), np.array([(r.error or "").encode() for r in recs],
                                           dtype=bytes)),
            "elapsed_s": (("point",), np.array([r.elapsed_s for r in recs], dtype=float)),
        }
        names = sorted({m for r in recs if r.metrics for m in r.metrics})
        for name in names:
            shape, kind = self._shapes[name]
            arr = _empty((n, *shape), kind)
            for i, r in enumerate(recs):
                if r.metrics and name in r.metrics:
                    arr[i] = r.metrics[name]
            dims = ("point", *(f"{_PREFIX}{name}__d{j}" for j in range(len(shape))))
            if kind == "c":
                data[f"{_PREFIX}{name}__re"] = (dims, arr.real, {"complex": 1})
                data[f"{_PREFIX}{name}__im"] = (dims, arr.imag)
            elif kind == "U":
                data[_PREFIX + name] = (dims, arr.astype(str), {"text": 1})
            else:
                data[_PREFIX + name] = (dims, arr)
        return xr.Dataset(data, attrs={"store_format": STORE_FORMAT,
                                       "fingerprint": self.manifest["fingerprint"]})

    # -- merging --------------------------------------------------------------------------
    def merge(self, units: Mapping[str, str] | None = None):
        """Join all batches into one labelled :class:`xarray.Dataset` over the grid.

        Parameters
        ----------
        units : mapping, optional
            Metric name -> unit declared by the analysis (its ``metric_units``); other
            metrics get theirs from :func:`rotorlab.sweep.analyses.metric_unit`.

        Returns
        -------
        xarray.Dataset
            Dimensions: the grid's :attr:`~rotorlab.sweep.grid.Grid.dims` (plus
            ``<metric>_dim<i>`` for array metrics). Variables: one per metric (NaN where
            a point failed or is pending; a ``units`` attribute where the unit is known),
            ``status``, ``error``, ``elapsed_s`` (s);
            coordinate ``point_key``. Attributes: ``function``, ``fingerprint``,
            ``n_points``, ``n_ok``, ``n_failed``, ``n_pending``.
        """
        import xarray as xr

        grid = self.grid
        n = len(grid)
        status = np.full(n, "pending", dtype=object)
        error = np.full(n, "", dtype=object)
        elapsed = np.full(n, np.nan)
        metrics: dict[str, np.ndarray] = {}
        for ds in self._datasets():  # oldest first: a later record of a point supersedes
            idx = np.array([grid.flat_index(k) for k in _text(ds["key"].values)], dtype=object)
            keep = np.array([i is not None for i in idx], dtype=bool)  # False: not in grid
            if not keep.any():
                continue
            ok = ds["ok"].values.astype(bool)[keep]
            at = idx[keep].astype(np.int64)
            elapsed[at] = ds["elapsed_s"].values[keep]
            status[at] = np.where(ok, "ok", "failed")
            error[at] = np.where(ok, "", _text(ds["error"].values)[keep])
            for arr in metrics.values():
                arr[at] = "" if arr.dtype == object else np.nan
            for name, (mshape, kind) in _metric_shapes(ds).items():
                if name not in metrics:
                    shape_, kind_ = self._shapes.get(name, (mshape, kind))
                    metrics[name] = _empty((n, *shape_), kind_)
                metrics[name][at[ok]] = _values(ds, name, kind)[keep][ok]
        from rotorlab.sweep.analyses import metric_unit

        shape = grid.shape
        dims = grid.dims
        data = {}
        for name in sorted(metrics):
            arr = metrics[name]
            if arr.dtype == object:
                arr = arr.astype(str)
            mshape = arr.shape[1:]
            mdims = tuple(f"{name}_dim{j}" for j in range(len(mshape)))
            unit = None if arr.dtype.kind == "U" else metric_unit(
                name, self.manifest.get("function"), units)
            data[name] = (dims + mdims, arr.reshape(shape + mshape),
                          {"units": unit} if unit is not None else {})
        data["status"] = (dims, status.astype(str).reshape(shape))
        data["error"] = (dims, error.astype(str).reshape(shape))
        data["elapsed_s"] = (dims, elapsed.reshape(shape), {"units": "s"})
        coords: dict[str, Any] = {}
        for name, (dim, values, attrs) in grid.coords().items():
            coords[name] = (dim, values, attrs)
        coords["point_key"] = (dims, np.array(grid.keys(), dtype=str).reshape(shape))
        ds = xr.Dataset(data, coords=coords)
        counts = {s: int(np.sum(status == s)) for s in ("ok", "failed", "pending")}
        ds.attrs.update({"function": self.manifest["function"],
                         "fingerprint": self.manifest["fingerprint"], "n_points": n,
                         "n_ok": counts["ok"], "n_failed": counts["failed"],
                         "n_pending": counts["pending"]})
        return ds


def _text(values: np.ndarray) -> np.ndarray:
    """Strings from a stored text array (UTF-8 bytes or str)."""
    if values.dtype.kind == "S":
        return np.char.decode(values, "utf-8")
    return values.astype(str)


def _kind(value: np.ndarray) -> str:
    return {"c": "c", "U": "U", "S": "U", "O": "U"}.get(value.dtype.kind, "f")


def _empty(shape: tuple[int, ...], kind: str) -> np.ndarray:
    if kind == "U":
        return np.full(shape, "", dtype=object)
    return np.full(shape, np.nan, dtype=complex if kind == "c" else float)


def _values(ds, name: str, kind: str) -> np.ndarray:
    if kind == "c":
        return ds[f"{_PREFIX}{name}__re"].values + 1j * ds[f"{_PREFIX}{name}__im"].values
    return ds[_PREFIX + name].values


def _metric_shapes(ds) -> dict[str, tuple[tuple[int, ...], str]]:
    """Metric name -> (shape of one point's value, kind 'f' real / 'c' complex / 'U' text)."""
    out = {}
    for var in ds.data_vars:
        if not var.startswith(_PREFIX):
            continue
        name = var[len(_PREFIX):]
        attrs = ds[var].attrs
        if name.endswith("__im") and ds.get(var[:-4] + "__re") is not None \
                and ds[var[:-4] + "__re"].attrs.get("complex", 0) == 1:
            continue
        if name.endswith("__re") and attrs.get("complex", 0) == 1:
            out[name[:-4]] = (tuple(ds[var].shape[1:]), "c")
        elif attrs.get("text", 0) == 1 or ds[var].dtype.kind in "UO":
            out[name] = (tuple(ds[var].shape[1:]), "U")
        else:
            out[name] = (tuple(ds[var].shape[1:]), "f")
    return out


__all__ = ["PointRecord", "SweepStore", "fingerprint_parts", "netcdf_engine", "store_lock"]
