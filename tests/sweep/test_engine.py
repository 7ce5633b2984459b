"""The sweep engine: pool == serial == analytic, failures, resume without recomputation."""

import json
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest

from rotorlab.core.errors import ParameterError
from rotorlab.sweep.engine import _BatchSizer, run_sweep
from rotorlab.sweep.grid import Grid
from rotorlab.sweep.store import PointRecord, SweepStore

BASE = {"oscillator": {"mass": 2.0, "stiffness": 8.0e3, "damping_ratio": 0.05, "force": 3.0,
                       "frequency": "1 Hz"}}
GRID = Grid({"oscillator.frequency": [f"{f:.3f} Hz" for f in np.linspace(1.0, 20.0, 12)],
             "oscillator.damping_ratio": [-0.1, 0.02, 0.3]})


def _receptance_amplitude(f_hz, zeta, m=2.0, k=8.0e3, force=3.0):
    """Second method: |F / (k - m w^2 + i c w)| with c = 2 zeta sqrt(k m)."""
    w = 2 * np.pi * f_hz
    return abs(force / (k - m * w**2 + 1j * 2 * zeta * np.sqrt(k * m) * w))


def _calls(log_dir: Path) -> list[dict]:
    return [json.loads(f.read_text()) for f in sorted(log_dir.glob("call-*.json"))]


def test_pool_equals_serial_equals_analytic(tmp_path):
    serial = run_sweep("demo.oscillator", GRID, tmp_path / "a", base=BASE, workers=1,
                       progress=False, validate=False)
    pool = run_sweep("demo.oscillator", GRID, tmp_path / "b", base=BASE, workers=2,
                     progress=False, batch_size=5, validate=False)
    assert pool.data.attrs["run_backend"] == "processes" and pool.data.attrs["run_tasks"] == 8
    for name in ("amplitude_m", "phase_rad", "response_m"):
        np.testing.assert_array_equal(pool.data[name].values, serial.data[name].values)
    assert (pool.data["status"].values == serial.data["status"].values).all()
    ds = serial.data
    f = ds["oscillator.frequency"].values
    assert ds["oscillator.frequency"].attrs["units"] == "Hz"
    for j, zeta in enumerate(ds["oscillator.damping_ratio"].values):
        if zeta < 0:
            continue
        np.testing.assert_allclose(ds["amplitude_m"].values[:, j],
                                   _receptance_amplitude(f, zeta), rtol=1e-12)
    # response_m samples X cos(theta - phi): its maximum over 8 samples is <= X
    assert np.all(ds["response_m"].max("response_m_dim0") <= ds["amplitude_m"] * (1 + 1e-12)
                  ) or np.isnan(ds["amplitude_m"]).any()


def test_a_bad_grid_value_is_one_error_before_any_point_runs(tmp_path):
    """Issue 16: the grid is checked with the analysis's own checks before running."""
    with pytest.raises(ParameterError, match=r"oscillator.damping_ratio = -0.1.*before running"):
        run_sweep("demo.oscillator", GRID, tmp_path / "s", base=BASE, workers=2,
                  progress=False)
    assert not (tmp_path / "s" / "manifest.json").exists()


def test_failing_points_are_recorded_and_do_not_stop_the_sweep(tmp_path):
    # validate=False: the bad value reaches the points and fails there, at run time
    res = run_sweep("demo.oscillator", GRID, tmp_path / "s", base=BASE, workers=2,
                    progress=False, validate=False)
    ds = res.data
    neg = ds.sel({"oscillator.damping_ratio": -0.1})
    assert (neg["status"] == "failed").all() and np.isnan(neg["amplitude_m"]).all()
    assert all("damping_ratio" in str(e) and e.startswith("ParameterError")
               for e in neg["error"].values)
    ok = ds.sel({"oscillator.damping_ratio": [0.02, 0.3]})
    assert (ok["status"] == "ok").all() and np.isfinite(ok["amplitude_m"]).all()
    s = res.summary()
    assert (s["n_ok"], s["n_failed"], s["n_pending"]) == (24, 12, 0)
    assert len(res.failures()) == 12 and res.failures()[0]["oscillator.damping_ratio"] == -0.1
    # failed points are finished: a rerun computes nothing; retry_failed computes them again
    again = run_sweep("demo.oscillator", GRID, tmp_path / "s", base=BASE, workers=1,
                      progress=False, validate=False)
    assert again.summary()["points_computed"] == 0
    retry = run_sweep("demo.oscillator", GRID, tmp_path / "s", base=BASE, workers=1,
                      progress=False, retry_failed=True, validate=False)
    assert retry.summary()["points_computed"] == 12


_INTERRUPT_AT: dict = {"x": None}


def interrupting_sleep(config):
    """demo.sleep, but raises KeyboardInterrupt (like Ctrl-C) at one x value."""
    from rotorlab.sweep.analyses import demo_sleep

    out = demo_sleep(config)
    if config["demo"]["x"] == _INTERRUPT_AT["x"]:
        raise KeyboardInterrupt
    return out


def test_resume_after_keyboard_interrupt_does_not_recompute(tmp_path):
    log = tmp_path / "log"
    base = {"demo": {"x": 0.0, "log_dir": str(log)}}
    grid = Grid({"demo.x": [float(i) for i in range(20)]})
    _INTERRUPT_AT["x"] = 7.0
    with pytest.raises(KeyboardInterrupt):
        run_sweep(interrupting_sleep, grid, tmp_path / "s", base=base, workers=1,
                  batch_size=2, progress=False)
    # batches [0,1] [2,3] [4,5] finished; [6,7] was interrupted and is lost
    assert sorted(c["x"] for c in _calls(log)) == [float(i) for i in range(8)]
    store = SweepStore(tmp_path / "s")
    assert len(store.completed_keys()) == 6
    for f in log.iterdir():
        f.unlink()
    _INTERRUPT_AT["x"] = None
    res = run_sweep(interrupting_sleep, grid, tmp_path / "s", base=base, workers=1,
                    batch_size=2, progress=False)
    assert sorted(c["x"] for c in _calls(log)) == [float(i) for i in range(6, 20)]
    np.testing.assert_array_equal(res.data["x_squared"].values, np.arange(20.0) ** 2)
    assert res.summary()["points_computed"] == 14


_DRIVER = textwrap.dedent("""
    import sys
    import rotorlab.sweep.engine
    from rotorlab.sweep import Grid, run_sweep
    rotorlab.sweep.engine.MAX_FLUSH_S = 0.25  # several batch files even on a busy machine
    base = {"demo": {"x": 0.0, "duration": 0.04, "log_dir": sys.argv[2]}}
    grid = Grid({"demo.x": [float(i) for i in range(int(sys.argv[3]))]})
    run_sweep("demo.sleep", grid, sys.argv[1], base=base, batch_size=2, progress=False,
              **eval(sys.argv[4]))
""")


def kill_driver_mid_run(store: Path, log: Path, n: int, kwargs: str, min_batches: int = 2,
                        timeout: float = 60.0) -> set[str]:
    """Start a sweep driver process, SIGKILL it once ``min_batches`` batches are on disk.

    Returns the keys that were on disk after the kill.
    """
    proc = subprocess.Popen([sys.executable, "-c", _DRIVER, str(store), str(log), str(n),
                             kwargs], stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    try:
        t0 = time.monotonic()
        while time.monotonic() - t0 < timeout:
            if len(list((store / "batches").glob("batch-*.nc"))) >= min_batches:
                break
            if proc.poll() is not None:
                raise AssertionError(f"driver ended early: {proc.communicate()[1].decode()}")
            time.sleep(0.01)
        else:
            raise AssertionError("driver wrote no batches in time")
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait(timeout=10)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait(timeout=10)
    assert proc.returncode == -signal.SIGKILL
    return SweepStore(store).completed_keys()


def test_sigkill_of_a_pool_sweep_then_resume(tmp_path):
    store, log, n = tmp_path / "s", tmp_path / "log", 80
    done = kill_driver_mid_run(store, log, n, "{'workers': 2}")
    grid = Grid({"demo.x": [float(i) for i in range(n)]})
    assert 0 < len(done) < n
    time.sleep(0.3)  # pool workers die with their driver (PDEATHSIG): no late calls
    t_mark = time.time()
    base = {"demo": {"x": 0.0, "duration": 0.04, "log_dir": str(log)}}
    res = run_sweep("demo.sleep", grid, store, base=base, batch_size=2, workers=2,
                    progress=False)
    rerun = [c for c in _calls(log) if c["t_start"] >= t_mark]
    key_of = {p.values["demo.x"]: p.key for p in grid}
    recomputed = {key_of[c["x"]] for c in rerun}
    assert recomputed.isdisjoint(done)              # finished points not recomputed
    assert recomputed | done == set(grid.keys())    # and none lost
    assert len(rerun) == len(recomputed)            # each missing point computed once
    np.testing.assert_array_equal(res.data["x_squared"].values, np.arange(float(n)) ** 2)


def test_sigint_keeps_finished_batches(tmp_path):
    store, log = tmp_path / "s", tmp_path / "log"
    proc = subprocess.Popen([sys.executable, "-c", _DRIVER, str(store), str(log), "80",
                             "{'workers': 2}"], stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    try:
        t0 = time.monotonic()
        while len(list((store / "batches").glob("batch-*.nc"))) < 2:
            assert time.monotonic() - t0 < 60 and proc.poll() is None
            time.sleep(0.01)
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait(timeout=10)
    assert proc.returncode != 0 and b"KeyboardInterrupt" in err
    assert 2 <= len(SweepStore(store).completed_keys()) < 80


def test_bad_inputs_fail_before_running(tmp_path):
    with pytest.raises(ParameterError, match="importable"):
        run_sweep(lambda c: {"y": 1.0}, GRID, tmp_path / "a", workers=1)
    with pytest.raises(ParameterError, match=r"'oscillator\.frequency'"):
        run_sweep("demo.oscillator", GRID, tmp_path / "b", base={"oscillator": {"mass": 1.0}})
    with pytest.raises(ParameterError, match="did you mean 'demo.oscillator'"):
        run_sweep("demo.oscilator", GRID, tmp_path / "c", base=BASE)
    with pytest.raises(ParameterError, match="batch_size"):
        run_sweep("demo.oscillator", GRID, tmp_path / "d", base=BASE, batch_size=0)
    assert not (tmp_path / "b").exists()


def test_without_base_the_function_gets_the_point(tmp_path):
    grid = Grid({"demo.x": [1.0, 2.0, 3.0]})
    res = run_sweep("demo.sleep", grid, tmp_path / "s", workers=1, progress=False)
    np.testing.assert_array_equal(res.data["x_squared"].values, [1.0, 4.0, 9.0])


def test_adaptive_batch_size_follows_the_measured_cost():
    sizer = _BatchSizer(None, slots=2, target_s=0.25)
    assert sizer.next(remaining=1000) == 1  # nothing measured yet
    sizer.update([PointRecord("k", {}, None, 1e-3)] * 9 + [PointRecord("k", {}, None, 5.0)])
    # median cost 1 ms -> 250 points per batch, capped at 1000 / (4 * 2) = 125
    assert sizer.next(remaining=1000) == 125
    assert sizer.next(remaining=100000) == 250
    assert sizer.next(remaining=3) == 1
    assert _BatchSizer(7, 2, 0.25).next(10) == 7


def test_auto_batching_uses_few_tasks_for_cheap_points(tmp_path):
    grid = Grid({"oscillator.frequency": list(np.linspace(1.0, 30.0, 400))})
    res = run_sweep("demo.oscillator", grid, tmp_path / "s", base=BASE, workers=2,
                    progress=False)
    assert res.summary()["n_ok"] == 400
    assert res.data.attrs["run_tasks"] < 100  # about 15 on this machine; 400 without batching


def test_progress_bar_only_when_asked_off_a_terminal(tmp_path, capsys):
    grid = Grid({"demo.x": [1.0, 2.0]})
    run_sweep("demo.sleep", grid, tmp_path / "a", workers=1, progress=True)
    assert "sweep" not in capsys.readouterr().err  # stderr is not a TTY under pytest
    run_sweep("demo.sleep", grid, tmp_path / "b", workers=1, progress="always")
    assert "2/2" in capsys.readouterr().err


def thread_report(config):
    """Thread pools seen inside a worker: BLAS/OpenMP (threadpoolctl) and numba."""
    import numba
    from threadpoolctl import threadpool_info

    blas = [p["num_threads"] for p in threadpool_info()]
    return {"blas_max": max(blas, default=1), "numba": numba.get_num_threads()}


def test_pool_workers_run_single_threaded(tmp_path):
    grid = Grid({"demo.x": [1.0, 2.0, 3.0, 4.0]})
    res = run_sweep(thread_report, grid, tmp_path / "s", workers=2, batch_size=1,
                    progress=False)
    assert res.data.attrs["run_backend"] == "processes"
    np.testing.assert_array_equal(res.data["blas_max"].values, 1.0)
    np.testing.assert_array_equal(res.data["numba"].values, 1.0)


def test_compiling_in_a_limited_worker_works(tmp_path):
    """Regression (issue 16): the worker limit once set NUMBA_NUM_THREADS after numba was
    imported; numba re-reads the environment at every compilation and raised, so on a cold
    numba cache every point failed. Reference: x**3 computed here."""
    import numba  # noqa: F401  - loaded in the driver, as rotorlab's kernels are: forked
    # workers inherit it, which is what made the environment change fatal
    grid = Grid({"demo.x": [1.0, 2.0, 3.0, 4.0]})
    for workers in (2, 1):
        res = run_sweep("demo.numba", grid, tmp_path / f"s{workers}", workers=workers,
                        batch_size=2, progress=False)
        assert res.summary()["n_failed"] == 0, res.data["error"].values
        np.testing.assert_allclose(res.data["x_cubed"].values, np.array([1.0, 8.0, 27.0, 64.0]))
    assert res.data["numba_threads"].values.max() >= 1.0


def crash_at_three(config):
    """Kills its worker process at x == 3 (like a segfault); x**2 otherwise."""
    x = config["demo"]["x"]
    if x == 3.0:
        os._exit(13)
    return {"x_squared": x * x}


def test_a_dying_worker_fails_only_its_point(tmp_path):
    grid = Grid({"demo.x": [float(i) for i in range(8)]})
    res = run_sweep(crash_at_three, grid, tmp_path / "s", workers=2, batch_size=2,
                    progress=False)
    ds = res.data
    assert ds["status"].values.tolist() == ["ok"] * 3 + ["failed"] + ["ok"] * 4
    assert ds["error"].values[3].startswith("WorkerError")
    expected = np.arange(8.0) ** 2
    expected[3] = np.nan
    np.testing.assert_array_equal(ds["x_squared"].values, expected)


def test_a_running_sweep_locks_its_store(tmp_path):
    from rotorlab.sweep.store import store_lock

    with store_lock(tmp_path / "s"), pytest.raises(ParameterError, match="locked"):
        run_sweep("demo.sleep", Grid({"demo.x": [1.0]}), tmp_path / "s", workers=1)
    res = run_sweep("demo.sleep", Grid({"demo.x": [1.0]}), tmp_path / "s", workers=1)
    assert res.summary()["n_ok"] == 1


def test_an_invalid_base_is_not_blamed_on_a_grid_value(tmp_path):
    """A bad value in the base (not in the grid) is reported as the base's, with the first
    grid values it was checked with (review of issue 16's grid check)."""
    base = {"oscillator": {**BASE["oscillator"], "mass": -2.0}}
    grid = Grid({"oscillator.frequency": ["1 Hz", "2 Hz"]})
    with pytest.raises(ParameterError, match=r"base configuration.*oscillator.frequency = "
                       r"'1 Hz'.*oscillator.mass"):
        run_sweep("demo.oscillator", grid, tmp_path / "s", base=base, workers=1,
                  progress=False)
