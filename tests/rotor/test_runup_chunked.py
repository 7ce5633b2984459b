"""The run-up kernel run in pieces (for Ctrl-C and progress) gives the single-call result exactly.

Regression for issue 16: Ctrl-C during a run-up segfaulted the interpreter because the
KeyboardInterrupt was raised while the compiled kernel ran or handed back its result. The
kernel now pauses every ~0.2 s and the Ctrl-C is raised from Python between pieces.
Reference for the equality tests: the same kernel in one uninterrupted call (bit-for-bit).
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import time

import numpy as np
import pytest

from rotorlab.core.interrupt import Interrupted, deferred_sigint, interrupt_message
from rotorlab.rotor.bearing import BallBearingSpec  # noqa: F401  (imported: compiled helpers)
from rotorlab.rotor.runup import kernel as kr
from rotorlab.rotor.runup.profile import ChirpProfile, profile_tables


def _problem():
    """Jeffcott rotor (chapter 4) on a 0 -> 40 Hz chirp with a gain-switch stop at 0.13 s."""
    m, c, k, me = 5.0, 225.0, 1e5, 3e-3 * 0.15
    z = np.zeros((2, 2))
    parts = {"ub_i": np.array([[0, 1]]), "ub_r": np.array([[me, 0.3]])}
    tabs = profile_tables(ChirpProfile(start_hz=0.0, end_hz=40.0, duration_s=0.4))
    P = kr.pack(m * np.eye(2), c * np.eye(2), z, k * np.eye(2), np.array([0.0, -49.05]), tabs,
                parts)
    t_out = np.linspace(0.0, 0.4, 401)
    stops = np.array([0.13, 0.4])
    return P, np.zeros(4), t_out, np.arange(4), stops, np.array([1.0, 1.0])


@pytest.mark.parametrize("chunk", [1, 7, 40])
def test_chunked_run_equals_single_call_bit_for_bit(chunk):
    P, y0, t_out, idx, stops, gains = _problem()
    ref = kr.run(P, 0.0, y0, t_out, idx, stops, gains, rtol=1e-9, atol=1e-12)
    calls = []
    got = kr.run(P, 0.0, y0, t_out, idx, stops, gains, rtol=1e-9, atol=1e-12,
                 chunk_steps=chunk, between=lambda t, n: calls.append((t, n)))
    assert ref[2] == got[2] == 0
    assert np.array_equal(ref[0], got[0])  # outputs, exactly
    assert np.array_equal(ref[1], got[1])  # end state, exactly
    assert ref[3:] == got[3:]  # accepted, rejected, right-hand-side evaluations
    assert len(calls) >= 1
    ts = [t for t, _ in calls]
    assert ts == sorted(ts) and 0.0 < ts[0] < 0.4


def test_chunked_run_reports_step_budget_like_single_call():
    P, y0, t_out, idx, stops, gains = _problem()
    ref = kr.run(P, 0.0, y0, t_out, idx, stops, gains, max_steps=50)
    got = kr.run(P, 0.0, y0, t_out, idx, stops, gains, max_steps=50, chunk_steps=9)
    assert ref[2] == got[2] == 1
    assert ref[3:] == got[3:]
    assert np.array_equal(ref[0], got[0], equal_nan=True)


def test_between_callback_can_stop_the_run():
    P, y0, t_out, idx, stops, gains = _problem()

    def stop(t, n):
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        kr.run(P, 0.0, y0, t_out, idx, stops, gains, chunk_steps=5, between=stop)


def test_deferred_sigint_raises_from_python_between_pieces():
    with pytest.raises(KeyboardInterrupt):
        with deferred_sigint() as flag:
            os.kill(os.getpid(), signal.SIGINT)
            time.sleep(0.05)  # the handler runs; nothing is raised here
            flag.check()
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler


def test_interrupt_message_says_what_is_kept():
    assert interrupt_message(KeyboardInterrupt()) == "interrupted; nothing was written."
    assert "out/store" in interrupt_message(Interrupted("points are kept in out/store."))


_LONG_RUNUP = textwrap.dedent("""
    [model]
    type = "dmsdm"
    file = "chapter3_dmsdm.toml"
    [runup]
    profile = { kind = "chirp", start_hz = 0.0, end_hz = 60.0, duration_s = 600.0 }
    rtol = 1e-9
    sample_rate_hz = 200.0
    output_stations = ["disk1"]
    [bearing]
    n_balls = 16
    ball_radius = "5.953 mm"
    outer_race_radius = "38.993 mm"
    clearance = "20 um"
    contact_stiffness = 4.6e7
    exponent = 1.5
    inner_station = "bearing2"
    outer_station = "pedestal2"
    """)


@pytest.mark.slow
def test_ctrl_c_during_runup_exits_130_without_crash(tmp_path):
    # Regression (issue 16): SIGINT a few seconds into the compiled kernel segfaulted (-11).
    import threading

    cfg = tmp_path / "long.toml"
    cfg.write_text(_LONG_RUNUP, encoding="utf-8")
    out = tmp_path / "out"
    env = dict(os.environ, MPLBACKEND="Agg", OMP_NUM_THREADS="1")
    # as in a terminal: SIGINT raises KeyboardInterrupt (a non-interactive shell may ignore
    # it); the rotorlab log on stderr says when the integration starts
    code = ("import signal, sys; signal.signal(signal.SIGINT, signal.default_int_handler); "
            "from rotorlab.core.progress import setup_logging; setup_logging(); "
            "from rotorlab.cli.main import app; sys.argv = ['rotorlab'] + sys.argv[1:]; app()")
    p = subprocess.Popen([sys.executable, "-c", code, "runup", str(cfg), "--out", str(out)],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
    lines: list[str] = []
    started = threading.Event()

    def read():
        for ln in p.stderr:
            lines.append(ln)
            if "integrating" in ln:
                started.set()

    reader = threading.Thread(target=read, daemon=True)
    reader.start()
    assert started.wait(timeout=120), "".join(lines)
    time.sleep(2.0)  # well inside the compiled kernel (the run takes minutes)
    assert p.poll() is None, "".join(lines)
    t0 = time.perf_counter()
    p.send_signal(signal.SIGINT)
    p.wait(timeout=60)
    latency = time.perf_counter() - t0
    reader.join(timeout=10)
    stderr = "".join(lines)
    assert p.returncode == 130, (p.returncode, stderr[-2000:])
    assert "Segmentation fault" not in stderr and "core dumped" not in stderr
    assert "Traceback" not in stderr
    errors = [ln for ln in stderr.splitlines() if ln.startswith("error:")]
    assert errors == ["error: interrupted; nothing was written."]
    assert not out.exists()
    assert latency < 10.0  # pieces of ~0.2 s: noticed at once (exit includes shutdown)
