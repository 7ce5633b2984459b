"""Sweeps on a real dask cluster on loopback: `dask scheduler` + `dask worker` subprocesses.

The cluster is started inside the test (free ports on 127.0.0.1) and always torn down:
SIGTERM to each process group, SIGKILL after a timeout, so nothing outlives the test.
"""

import os
import shutil
import signal
import socket
import subprocess
import sys
import time

import numpy as np
import pytest

from rotorlab.sweep.engine import run_sweep
from rotorlab.sweep.grid import Grid
from rotorlab.sweep.store import SweepStore

pytestmark = pytest.mark.cluster
distributed = pytest.importorskip("distributed")

sys.path.insert(0, os.path.dirname(__file__))
from test_engine import BASE, GRID, _calls, kill_driver_mid_run  # noqa: E402


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _dask_exe() -> list[str]:
    exe = os.path.join(os.path.dirname(sys.executable), "dask")
    exe = exe if os.path.exists(exe) else shutil.which("dask")
    if exe is None:
        pytest.skip("the `dask` command is not installed")
    return [exe]


def _stop(proc: subprocess.Popen, timeout: float = 10.0) -> None:
    if proc.poll() is not None:
        return
    try:
        os.killpg(proc.pid, signal.SIGTERM)  # the group we created for this process
        proc.wait(timeout=timeout)
    except (subprocess.TimeoutExpired, ProcessLookupError):
        try:
            os.killpg(proc.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
        proc.wait(timeout=timeout)


@pytest.fixture(scope="module")
def cluster(tmp_path_factory):
    """Address of a scheduler with 2 single-threaded worker processes on 127.0.0.1."""
    logs = tmp_path_factory.mktemp("dask-logs")
    port = _free_port()
    address = f"tcp://127.0.0.1:{port}"
    env = dict(os.environ, OMP_NUM_THREADS="1", OPENBLAS_NUM_THREADS="1")
    env.pop("DASK_SCHEDULER_ADDRESS", None)
    dask = _dask_exe()
    procs = []
    try:
        procs.append(subprocess.Popen(
            [*dask, "scheduler", "--host", "127.0.0.1", "--port", str(port), "--no-dashboard"],
            stdout=subprocess.DEVNULL, stderr=open(logs / "scheduler.log", "w"),  # noqa: SIM115
            env=env, start_new_session=True, cwd=logs))
        procs.append(subprocess.Popen(
            [*dask, "worker", address, "--nworkers", "2", "--nthreads", "1", "--no-dashboard",
             "--host", "127.0.0.1", "--death-timeout", "60"],
            stdout=subprocess.DEVNULL, stderr=open(logs / "worker.log", "w"),  # noqa: SIM115
            env=env, start_new_session=True, cwd=logs))
        client = distributed.Client(address, timeout="60s", set_as_default=False)
        try:
            client.wait_for_workers(2, timeout=90)
        finally:
            client.close()
        yield address
    finally:
        for p in reversed(procs):
            _stop(p)


def _scheduler_idle(address: str, timeout: float = 30.0) -> None:
    """Wait until the scheduler holds no tasks (orphans of a killed client are released)."""
    with distributed.Client(address, timeout="30s", set_as_default=False) as c:
        t0 = time.monotonic()
        while time.monotonic() - t0 < timeout:
            n = c.run_on_scheduler(lambda dask_scheduler: len(dask_scheduler.tasks))
            if n == 0:
                return
            time.sleep(0.05)
    raise AssertionError("scheduler still busy")


def test_cluster_sweep_equals_serial(cluster, tmp_path):
    # validate=False: the negative damping column fails at run time, on the workers
    serial = run_sweep("demo.oscillator", GRID, tmp_path / "a", base=BASE, workers=1,
                       progress=False, validate=False)
    dist = run_sweep("demo.oscillator", GRID, tmp_path / "b", base=BASE, scheduler=cluster,
                     batch_size=4, progress=False, validate=False)
    a = dist.data.attrs
    assert a["run_backend"] == "dask" and a["run_workers"] == 2 and a["run_tasks"] == 9
    for name in ("amplitude_m", "phase_rad", "response_m"):
        np.testing.assert_array_equal(dist.data[name].values, serial.data[name].values)
    assert (dist.data["status"] == serial.data["status"]).all()
    assert dist.summary()["n_failed"] == 12  # the negative damping column, as in serial


def test_dask_workers_compile_numba_functions(cluster, tmp_path):
    """Regression (issue 16): a dask sweep on a cold numba cache failed every point. Each
    worker compiles a new function here; reference x**3."""
    grid = Grid({"demo.x": [1.0, 2.0, 3.0, 4.0, 5.0]})
    res = run_sweep("demo.numba", grid, tmp_path / "s", scheduler=cluster, batch_size=1,
                    progress=False)
    assert res.summary()["n_failed"] == 0, res.data["error"].values
    np.testing.assert_allclose(res.data["x_cubed"].values, np.arange(1.0, 6.0) ** 3)


def test_scheduler_from_environment(cluster, tmp_path, monkeypatch):
    monkeypatch.setenv("DASK_SCHEDULER_ADDRESS", cluster)
    res = run_sweep("demo.sleep", Grid({"demo.x": [1.0, 2.0]}), tmp_path / "s", progress=False)
    assert res.data.attrs["run_backend"] == "dask"
    np.testing.assert_array_equal(res.data["x_squared"].values, [1.0, 4.0])


def test_kill_driver_then_resume_on_the_cluster(cluster, tmp_path):
    store, log, n = tmp_path / "s", tmp_path / "log", 80
    done = kill_driver_mid_run(store, log, n, f"{{'scheduler': {cluster!r}}}")
    assert 0 < len(done) < n
    _scheduler_idle(cluster)  # tasks of the dead driver finished or were dropped
    t_mark = time.time()
    grid = Grid({"demo.x": [float(i) for i in range(n)]})
    base = {"demo": {"x": 0.0, "duration": 0.04, "log_dir": str(log)}}
    res = run_sweep("demo.sleep", grid, store, base=base, batch_size=2, scheduler=cluster,
                    progress=False)
    key_of = {p.values["demo.x"]: p.key for p in grid}
    recomputed = {key_of[c["x"]] for c in _calls(log) if c["t_start"] >= t_mark}
    assert recomputed.isdisjoint(done)              # finished points not recomputed
    assert recomputed | done == set(grid.keys())    # none lost
    # final result equals the serial reference (x^2, exact)
    reference = run_sweep("demo.sleep", Grid({"demo.x": [float(i) for i in range(n)]}),
                          tmp_path / "ref", workers=1, progress=False)
    np.testing.assert_array_equal(res.data["x_squared"].values,
                                  reference.data["x_squared"].values)
    assert SweepStore(store).merge().attrs["n_ok"] == n


def test_unreachable_scheduler_is_a_clear_error(tmp_path, monkeypatch):
    from rotorlab.core.errors import ParameterError
    from rotorlab.sweep import engine

    monkeypatch.setattr(engine, "CONNECT_TIMEOUT_S", 2.0)
    with pytest.raises(ParameterError, match="dask scheduler address"):
        run_sweep("demo.sleep", Grid({"demo.x": [1.0]}), tmp_path / "s",
                  scheduler=f"tcp://127.0.0.1:{_free_port()}", progress=False)
    assert not (tmp_path / "s").exists()  # nothing written (issue 16: a store was left behind)


def test_a_port_where_another_program_answers_fails_within_the_deadline(tmp_path, monkeypatch):
    """Regression (issue 16 review): a scheduler address where an HTTP server listens hung
    for more than 10 minutes; now one error within CONNECT_TIMEOUT_S + 5 s, nothing written."""
    import http.server
    import threading

    from rotorlab.core.errors import ParameterError
    from rotorlab.sweep import engine

    server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), http.server.BaseHTTPRequestHandler)
    server.daemon_threads = True  # a handler blocked on the dask client must not block shutdown
    threading.Thread(target=server.serve_forever, daemon=True).start()
    monkeypatch.setattr(engine, "CONNECT_TIMEOUT_S", 2.0)
    t0 = time.perf_counter()
    try:
        with pytest.raises(ParameterError, match="dask scheduler address"):
            run_sweep("demo.sleep", Grid({"demo.x": [1.0]}), tmp_path / "s",
                      scheduler=f"tcp://127.0.0.1:{server.server_address[1]}", progress=False)
    finally:
        server.shutdown()
    assert time.perf_counter() - t0 < 2.0 + 5.0 + 3.0
    assert not (tmp_path / "s").exists()
