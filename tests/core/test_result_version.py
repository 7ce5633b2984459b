"""Results carry the rotorlab version and the spec; another version's file says so (issue 17).

References: the version string written by :meth:`Result.save` is ``rotorlab.__version__``;
the compatibility rule of semantic versioning (same major; before 1.0 the same minor too).
"""

import json
import warnings

import numpy as np
import pytest
import xarray as xr

import rotorlab
from rotorlab.core.result import (
    IncompatibleVersionError,
    Result,
    RotorlabVersionWarning,
    check_saved_version,
    compatible,
)


class _VDemo(Result):
    pass


def _saved(tmp_path, version=None, monkeypatch=None):
    from rotorlab.rotor.spec import DiskSpec  # any small spec

    spec = DiskSpec(name="d", position=0.1, mass="2 kg", ip=0.01, id=0.005)
    if version is not None:
        monkeypatch.setattr(rotorlab, "__version__", version)
    p = _VDemo(xr.Dataset({"x": (("t",), np.arange(3.0))}), spec).save(tmp_path / "r.nc")
    return p, spec


@pytest.mark.parametrize("saved, current, ok", [
    ("0.1.0", "0.1.0", True), ("0.1.0", "0.1.7", True), ("0.1.9", "0.1.0", True),
    ("0.1.0", "0.2.0", False), ("0.2.0", "0.1.0", False), ("1.0.0", "1.9.2", True),
    ("1.4.0", "2.0.0", False), ("0.9.0", "1.0.0", False), ("garbage", "0.1.0", False),
])
def test_compatibility_rule(saved, current, ok):
    assert compatible(saved, current) is ok


def test_result_carries_version_and_spec(tmp_path):
    p, spec = _saved(tmp_path)
    with xr.open_dataset(p, engine="h5netcdf") as ds:
        assert ds.attrs["rotorlab_version"] == rotorlab.__version__
        assert json.loads(ds.attrs["spec_json"]) == spec.to_dict()
    back = Result.load(p)
    assert back.spec == spec


def test_incompatible_version_is_one_clear_error(tmp_path, monkeypatch):
    p, _ = _saved(tmp_path, "0.0.3", monkeypatch)
    monkeypatch.setattr(rotorlab, "__version__", "0.1.0")
    with pytest.raises(IncompatibleVersionError) as err:
        Result.load(p)
    text = str(err.value)
    assert "0.0.3" in text and "0.1.0" in text and "Fix:" in text and str(p) in text
    assert isinstance(Result.load(p, check_version=False), _VDemo)  # at the user's risk


def test_newer_compatible_version_warns(tmp_path, monkeypatch):
    p, _ = _saved(tmp_path, "0.1.5", monkeypatch)
    monkeypatch.setattr(rotorlab, "__version__", "0.1.0")
    with pytest.warns(RotorlabVersionWarning, match="0.1.5.*0.1.0"):
        Result.load(p)
    monkeypatch.setattr(rotorlab, "__version__", "0.1.7")  # older files load silently
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        Result.load(p)


def test_unknown_spec_class_is_one_clear_error(tmp_path):
    ds = xr.Dataset({"x": (("t",), np.arange(3.0))})
    ds.attrs.update(rotorlab_result="_VDemo", rotorlab_version="0.1.0",
                    spec_class="rotorlab.nowhere:GoneSpec", spec_json="{}")
    ds.to_netcdf(tmp_path / "r.nc", engine="h5netcdf")
    with pytest.raises(IncompatibleVersionError, match="GoneSpec"):
        Result.load(tmp_path / "r.nc")


def test_no_recorded_version_is_accepted():
    check_saved_version(None, "x")


def test_sweep_result_and_store_check_the_version(tmp_path, monkeypatch):
    from rotorlab.sweep import Grid, run_sweep
    from rotorlab.sweep.engine import SweepResult

    grid = Grid({"demo.x": [1.0, 2.0]})
    res = run_sweep("demo.sleep", grid, tmp_path / "store", base={"demo": {"x": 0.0}},
                    workers=1, progress=False)
    res.save(tmp_path / "sweep.nc")
    manifest = json.loads((tmp_path / "store" / "manifest.json").read_text())
    assert manifest["rotorlab_version"] == rotorlab.__version__
    monkeypatch.setattr(rotorlab, "__version__", "0.9.0")
    with pytest.raises(IncompatibleVersionError, match="0.9.0"):
        SweepResult.load(tmp_path / "sweep.nc")
    with pytest.raises(IncompatibleVersionError, match="--no-resume"):
        run_sweep("demo.sleep", grid, tmp_path / "store", base={"demo": {"x": 0.0}},
                  workers=1, progress=False)
    again = run_sweep("demo.sleep", grid, tmp_path / "store", base={"demo": {"x": 0.0}},
                      workers=1, progress=False, resume=False)
    np.testing.assert_allclose(again.data["x_squared"].values, [1.0, 4.0])


def test_summary_json_carries_version_and_spec(tmp_path):
    from rotorlab.cli.common import write_summary
    from rotorlab.rotor.spec import DiskSpec

    spec = DiskSpec(name="d", position=0.1, mass="2 kg", ip=0.01, id=0.005)
    data = json.loads(write_summary(tmp_path / "s.json", {"a": np.float64(1.5)}, spec=spec)
                      .read_text())
    assert data == {"rotorlab_version": rotorlab.__version__, "a": 1.5, "spec": spec.to_dict()}
