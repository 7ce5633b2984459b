"""Result containers: labelled data + the spec that produced it; summarise, plot, save, load.

Every analysis returns a subclass of :class:`Result`. The data live in an
:class:`xarray.Dataset` with named coordinates (``time_s``, ``speed_hz``, ``mode``...), so
results save to netCDF losslessly (complex variables are split into real and imaginary parts
on disk and joined again on load) and carry their spec as JSON and the rotorlab version that
wrote them in the file attributes. Loading a file written by an incompatible rotorlab version
(:func:`compatible`: another major version, or another minor version before 1.0) raises
:class:`IncompatibleVersionError` naming both versions; a file from a newer compatible
version loads with a :class:`RotorlabVersionWarning`.
"""

from __future__ import annotations

import importlib
import json
import re
import warnings
from pathlib import Path
from typing import Any, ClassVar

import numpy as np

from rotorlab.core.errors import ParameterError, message

_REGISTRY: dict[str, type[Result]] = {}


class Result:
    """Base class of analysis results.

    Parameters
    ----------
    data : xarray.Dataset
        The labelled result data.
    spec : Spec, optional
        The spec that produced the result; saved with it.
    """

    #: Registry key used when saving/loading; defaults to the class name.
    kind: ClassVar[str] = "Result"

    def __init_subclass__(cls, **kw):
        super().__init_subclass__(**kw)
        cls.kind = cls.__name__
        _REGISTRY[cls.__name__] = cls

    def __init__(self, data, spec=None):
        self.data = data
        self.spec = spec

    # -- to be specialised ----------------------------------------------------------------
    def summary(self) -> dict[str, Any]:
        """Headline figures, JSON-safe. Subclasses override."""
        return {"kind": self.kind, "variables": sorted(self.data.data_vars)}

    def plot(self, ax=None):
        """Plot the result; returns the matplotlib Axes (or array of Axes). Subclasses override."""
        raise NotImplementedError(f"{self.kind} has no default plot")

    # -- persistence ----------------------------------------------------------------------
    def save(self, path: str | Path) -> Path:
        """Write the result to a netCDF file and return its path."""
        path = Path(path)
        ds = self.data.copy()
        for name in list(ds.data_vars) + [c for c in ds.coords if c not in ds.dims]:
            var = ds[name]
            if np.iscomplexobj(var.values):
                ds[f"{name}__re"] = var.real
                ds[f"{name}__im"] = var.imag
                ds = ds.drop_vars(name)
        attrs = dict(ds.attrs)
        encoded = []
        for k, v in list(attrs.items()):
            if isinstance(v, (dict, list, tuple, bool)) or v is None:
                attrs[k] = json.dumps(jsonable(v))
                encoded.append(k)
        if encoded:
            attrs["rotorlab_json_attrs"] = json.dumps(encoded)
        attrs["rotorlab_result"] = self.kind
        if self.spec is not None:
            cls = type(self.spec)
            attrs["spec_class"] = f"{cls.__module__}:{cls.__qualname__}"
            attrs["spec_json"] = json.dumps(self.spec.to_dict())
        from rotorlab import __version__

        attrs["rotorlab_version"] = __version__
        ds.attrs = attrs
        path.parent.mkdir(parents=True, exist_ok=True)
        ds.to_netcdf(path, engine="h5netcdf")
        return path

    @staticmethod
    def load(path: str | Path, check_version: bool = True) -> Result:
        """Load a result saved by :meth:`save`, returning an instance of the saved class.

        Parameters
        ----------
        path : str or Path
            The netCDF file.
        check_version : bool
            Refuse a file written by an incompatible rotorlab version
            (:func:`check_saved_version`); False loads it anyway (at your own risk).

        Raises
        ------
        IncompatibleVersionError
            The file was written by an incompatible rotorlab version (both are named).
        """
        import xarray as xr

        with xr.open_dataset(path, engine="h5netcdf") as ds_in:
            ds = ds_in.load()
        saved = ds.attrs.get("rotorlab_version")
        if check_version:
            check_saved_version(saved, f"The result file '{path}'")
        for name in list(ds.data_vars) + list(ds.coords):
            if name.endswith("__re") and name[:-4] + "__im" in ds.variables:
                base = name[:-4]
                ds[base] = ds[name] + 1j * ds[base + "__im"]
                ds = ds.drop_vars([name, base + "__im"])
        for k in json.loads(ds.attrs.pop("rotorlab_json_attrs", "[]")):
            if k in ds.attrs:
                ds.attrs[k] = json.loads(ds.attrs[k])
        kind = ds.attrs.pop("rotorlab_result", "Result")
        spec = None
        if "spec_json" in ds.attrs:
            spec = _load_spec(ds.attrs.pop("spec_class"), ds.attrs.pop("spec_json"), saved,
                              path)
        cls = _REGISTRY.get(kind, Result)
        obj = cls.__new__(cls)
        Result.__init__(obj, ds, spec)
        obj._post_load()
        return obj

    def _post_load(self) -> None:
        """Hook for subclasses to rebuild derived attributes after :meth:`load`."""


class IncompatibleVersionError(ParameterError):
    """A saved result or model was written by an incompatible rotorlab version."""


class RotorlabVersionWarning(UserWarning):
    """A saved result or model was written by a newer (compatible) rotorlab version."""


def _version_tuple(version: str) -> tuple[int, ...] | None:
    m = re.match(r"^\s*v?(\d+)(?:\.(\d+))?(?:\.(\d+))?", str(version))
    if m is None:
        return None
    return tuple(int(g or 0) for g in m.groups())


def compatible(saved: str, current: str) -> bool:
    """Whether files written by rotorlab ``saved`` can be read by rotorlab ``current``.

    Same major version from 1.0 on; before 1.0, the same minor version too (semantic
    versioning: 0.x releases may change file layouts).

    Examples
    --------
    >>> compatible("0.1.0", "0.1.3"), compatible("0.1.0", "0.2.0"), compatible("1.2", "1.4")
    (True, False, True)
    """
    a, b = _version_tuple(saved), _version_tuple(current)
    if a is None or b is None:
        return False
    return a[:2] == b[:2] if b[0] == 0 or a[0] == 0 else a[0] == b[0]


def check_saved_version(saved: str | None, what: str, current: str | None = None) -> None:
    """Refuse (or warn about) something saved by another rotorlab version.

    Parameters
    ----------
    saved : str or None
        The version recorded in the file (``None``: not recorded, accepted as is).
    what : str
        What is loaded, for the message (``"The result file 'x.nc'"``).
    current : str, optional
        This rotorlab's version (default: ``rotorlab.__version__``).

    Raises
    ------
    IncompatibleVersionError
        ``saved`` is not :func:`compatible` with ``current``.

    Warns
    -----
    RotorlabVersionWarning
        ``saved`` is compatible but newer than ``current``.
    """
    if saved is None:
        return
    if current is None:
        from rotorlab import __version__ as current
    saved = str(saved)
    if not compatible(saved, current):
        raise IncompatibleVersionError(message(
            what, f"written by a rotorlab version compatible with this rotorlab {current}",
            f"written by rotorlab {saved}",
            f"read it with rotorlab {saved} (pip install 'rotorlab=={saved}'), or compute it "
            f"again with rotorlab {current}; Result.load(path, check_version=False) loads it "
            "at your own risk."))
    a, b = _version_tuple(saved), _version_tuple(current)
    if a > b:
        warnings.warn(f"{what} was written by rotorlab {saved}, newer than this rotorlab "
                      f"{current}: fields added since may be ignored; upgrade rotorlab to "
                      "read it fully.", RotorlabVersionWarning, stacklevel=3)


def _load_spec(spec_class: str, spec_json: str, saved: str | None, path) -> Any:
    """Rebuild a result's spec; a spec this version cannot rebuild is one clear error."""
    from rotorlab import __version__

    made_by = f" (written by rotorlab {saved}, this is {__version__})" if saved else ""
    try:
        mod, qual = spec_class.split(":")
        spec_cls = getattr(importlib.import_module(mod), qual)
    except (ValueError, ImportError, AttributeError):
        raise IncompatibleVersionError(message(
            f"The spec of the result file '{path}'", "a spec class of this rotorlab",
            f"{spec_class}{made_by}", "compute the result again with this rotorlab, or "
            "read it with the rotorlab version that wrote it.")) from None
    try:
        return spec_cls.from_dict(json.loads(spec_json))
    except ParameterError as exc:
        if saved is not None and saved != __version__:
            raise IncompatibleVersionError(f"The spec of the result file '{path}'{made_by} "
                                           f"does not validate here: {exc}") from None
        raise


def jsonable(obj: Any) -> Any:
    """Convert numpy scalars/arrays (recursively) to JSON-safe Python values.

    Examples
    --------
    >>> jsonable({"a": np.float64(1.5), "b": np.arange(2)})
    {'a': 1.5, 'b': [0, 1]}
    """
    if isinstance(obj, dict):
        return {str(k): jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return jsonable(obj.tolist())
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, float) and not np.isfinite(obj):
        return None
    if isinstance(obj, complex):
        return {"re": obj.real, "im": obj.imag}
    return obj


def write_versioned_json(path, payload: dict) -> Path:
    """Write ``payload`` as JSON with this rotorlab's version first (read back with
    :func:`check_saved_version`); returns the path."""
    import json

    from rotorlab import __version__

    path = Path(path)
    path.write_text(json.dumps({"rotorlab_version": __version__, **payload}, indent=1))
    return path
