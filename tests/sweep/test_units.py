"""Units attributes of the merged sweep metrics: from the analysis table, the name's unit
suffix or the function's own ``metric_units``; kept through save/load and resume.

Reference: the units stated in each analysis's docstring (demo.oscillator: amplitude_m in
m, phase_rad in rad, amplification dimensionless; demo.sleep: duration_s in s).
"""

import numpy as np

from rotorlab.core.result import Result
from rotorlab.sweep.analyses import demo_oscillator, metric_unit, target_of
from rotorlab.sweep.engine import run_sweep
from rotorlab.sweep.grid import Grid
from rotorlab.sweep.store import PointRecord, SweepStore

BASE = {"oscillator": {"mass": 2.0, "stiffness": 8.0e3, "force": 3.0, "frequency": "1 Hz"}}


def declared_units(config):
    """A user analysis declaring its units (module level: workers import it)."""
    x = float(config["x"])
    return {"speed": x, "gap": 2 * x, "label_count": 3.0}


declared_units.metric_units = {"speed": "m/s", "gap": "mm"}


def test_metric_unit_rules():
    assert metric_unit("frequency_hz") == "Hz"
    assert metric_unit("growth_rate_per_s") == "1/s"
    assert metric_unit("peak_disk_v_m") == "m"
    assert metric_unit("speed_at_min_rpm") == "rpm"
    assert metric_unit("frequency_hz", "rotorlab.rotor.modal:sweep_metrics") == "Hz"
    assert metric_unit("damping_ratio", "rotorlab.rotor.modal:sweep_metrics") == "1"
    assert metric_unit("speed", declared={"speed": "m/s"}) == "m/s"
    assert metric_unit("label") is None


def test_units_survive_save_load_and_resume(tmp_path):
    grid = Grid({"oscillator.frequency": [5.0, 10.0, 15.0]})
    res = run_sweep("demo.oscillator", grid, tmp_path / "s", base=BASE, workers=1,
                    progress=False)
    expect = {"amplitude_m": "m", "phase_rad": "rad", "amplification": "1", "response_m": "m"}
    for name, unit in expect.items():
        assert res.data[name].attrs["units"] == unit
    assert res.data["elapsed_s"].attrs["units"] == "s"
    path = res.save(tmp_path / "sweep.nc")
    back = Result.load(path)
    for name, unit in expect.items():
        assert back.data[name].attrs["units"] == unit
    np.testing.assert_allclose(back.data["amplitude_m"].values, res.data["amplitude_m"].values)
    # resume on the same store: nothing recomputed, the merged result keeps its units
    again = run_sweep("demo.oscillator", grid, tmp_path / "s", base=BASE, workers=1,
                      progress=False)
    assert again.data.attrs["run_points_computed"] == 0
    for name, unit in expect.items():
        assert again.data[name].attrs["units"] == unit


def test_units_after_a_resumed_partial_store(tmp_path):
    """A store holding one finished point (an interrupted sweep) resumed by run_sweep."""
    grid = Grid({"oscillator.frequency": [5.0, 10.0, 15.0]})
    st = SweepStore.open(tmp_path / "s", grid=grid, function=target_of("demo.oscillator"),
                         base=BASE)
    p0 = next(iter(grid))
    cfg = {"oscillator": {**BASE["oscillator"], "frequency": p0.values["oscillator.frequency"]}}
    st.write_batch([PointRecord(p0.key, {k: np.asarray(v) for k, v in
                                         demo_oscillator(cfg).items()}, None, 0.01)])
    del st
    again = run_sweep("demo.oscillator", grid, tmp_path / "s", base=BASE, workers=1,
                      progress=False)
    assert again.data.attrs["run_points_computed"] == 2
    expect = {"amplitude_m": "m", "phase_rad": "rad", "amplification": "1", "response_m": "m"}
    for name, unit in expect.items():
        assert again.data[name].attrs["units"] == unit


def test_declared_units_of_a_user_function(tmp_path):
    res = run_sweep(declared_units, Grid({"x": [1.0, 2.0]}), tmp_path / "u", workers=1,
                    progress=False)
    assert res.data["speed"].attrs["units"] == "m/s"
    assert res.data["gap"].attrs["units"] == "mm"
    assert "units" not in res.data["label_count"].attrs  # unknown: no unit invented


def test_sweep_plot_legend_values_carry_their_unit():
    # Reference: the grid coordinate's own units attribute (SI metres shown in um / mm).
    import xarray as xr

    from rotorlab.sweep.engine import _with_unit

    ds = xr.Dataset(coords={
        "bearing.clearance": ("a", np.array([10.0, 20.0]), {"units": "um"}),
        "gap": ("b", np.array([1e-5, 2e-3]), {"units": "m"}),
        "n": ("c", np.array([3]))})
    assert _with_unit(ds, "bearing.clearance", ds["bearing.clearance"].values[0]) == "10 um"
    assert _with_unit(ds, "gap", ds["gap"].values[0]) == "10 um"
    assert _with_unit(ds, "gap", ds["gap"].values[1]) == "2 mm"
    assert _with_unit(ds, "n", ds["n"].values[0]) == "3"
