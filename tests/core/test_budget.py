"""Cost estimates and the one policy of rotorlab.core.budget (issue 16: sizes checked first).

References: /proc/meminfo and os.sysconf for the memory; the integrator's own step count for
the run-up step estimate; for the refusals, that they happen at once (no allocation: the
requests below would need terabytes or run for days).
"""

from __future__ import annotations

import os
import time

import numpy as np
import pytest

from rotorlab.core import budget
from rotorlab.core.budget import Estimate, check, confirm_long
from rotorlab.core.errors import ParameterError


def _est(mem=1e6, sec=1.0):
    return Estimate("The test request", memory_bytes=mem, seconds=sec, counts="3 things",
                    fix="ask for less.")


def test_available_memory_is_between_zero_and_physical_memory():
    avail = budget.available_memory_bytes()
    phys = os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    assert avail is not None and 0 < avail <= phys


def test_memory_beyond_the_available_share_is_refused_with_the_standard_message():
    check(_est(mem=0.79e9), available=10**9)
    with pytest.raises(ParameterError) as ei:
        check(_est(mem=0.81e9), available=10**9)
    msg = str(ei.value)
    assert msg.startswith("The test request must be small enough")
    assert "Got a request needing about 772.5 MiB (3 things)" in msg
    assert msg.endswith("Fix: ask for less.")


def test_long_runs_need_yes_only_on_the_command_line():
    long = _est(sec=budget.LONG_RUN_S * 2)
    check(long)  # from Python: nothing is asked
    with confirm_long(True):
        check(long)
    with confirm_long(False):
        check(_est(sec=budget.LONG_RUN_S / 2))
        with pytest.raises(ParameterError, match="pass --yes to run it anyway"):
            check(long)
    check(long)  # the context is reset


def test_estimates_combine_in_sequence_and_in_parallel():
    e = _est(mem=10.0, sec=2.0)
    assert (e + _est(mem=30.0, sec=1.0)).memory_bytes == 30.0
    assert (e + _est(mem=30.0, sec=1.0)).seconds == 3.0
    p = e.times(8, parallel=2)
    assert (p.memory_bytes, p.seconds) == (20.0, 8.0)


def test_dense_matrix_and_eigen_estimates_count_bytes():
    # 5 float64 matrices of 1000 x 1000 = 4e7 bytes exactly
    assert budget.dense_matrices("x", 1000, 5, "f").memory_bytes == 4e7
    e = budget.eigen_solves("x", 100, 10, "f")
    assert e.memory_bytes == 6 * 16 * 100**2
    assert e.seconds == pytest.approx(10 * 25 * 100**3 / budget.FLOPS)


def test_formatting():
    assert budget.format_bytes(1536) == "1.5 KiB"
    assert budget.format_seconds(7200) == "2 h"
    assert budget.format_seconds(86400 * 10) == "10 days"


def _fe_spec(n_elements):
    from rotorlab.rotor.spec import RotorSpec

    return RotorSpec(material={"rho": 7800, "E": 210e9},
                     shaft=[{"length": 1.0, "diameter": 0.04, "n_elements": n_elements}],
                     bearings=[{"name": "b1", "position": 0, "kxx": 1e8},
                               {"name": "b2", "position": 1.0, "kxx": 1e8}])


def test_fe_model_with_a_million_elements_is_refused_before_meshing():
    # Regression (issue 16): n_elements = 1000000 raised MemoryError after a long wait.
    from rotorlab.rotor.fe import build_fe_model

    t0 = time.perf_counter()
    with pytest.raises(ParameterError, match="use fewer shaft elements"):
        build_fe_model(_fe_spec(1_000_000))
    assert time.perf_counter() - t0 < 3.0
    assert build_fe_model(_fe_spec(4)).n_dof == 20


def test_campbell_with_ten_million_speeds_is_refused_before_any_solve():
    from rotorlab.rotor.campbell import campbell
    from rotorlab.rotor.fe import build_fe_model

    model = build_fe_model(_fe_spec(4))
    with confirm_long(False), pytest.raises(ParameterError, match="use fewer speeds"):
        campbell(model, np.linspace(0, 60, 10_000_000), 2)


def test_cli_speeds_meet_the_modal_table_limit():
    from rotorlab.cli.modal import parse_speeds

    with pytest.raises(ParameterError, match="limits of n_speeds in the \\[modal\\] table"):
        parse_speeds("0:60:10000000")
    assert parse_speeds("0:60:2000")[-1] == 60.0


@pytest.mark.parametrize("stiffness", [1e5, 1e10])
def test_runup_step_estimate_within_a_factor_3_of_the_steps_taken(stiffness):
    # Reference: the number of steps the DOP853 kernel actually accepts (accuracy-limited
    # soft shaft, stability-limited stiff shaft).
    from rotorlab.rotor.runup.jeffcott import jeffcott_model
    from rotorlab.rotor.runup.profile import ChirpProfile
    from rotorlab.rotor.runup.simulate import RunupSpec, runup_steps, simulate_runup

    model = jeffcott_model(stiffness=stiffness)
    spec = RunupSpec(profile=ChirpProfile(start_hz=0, end_hz=30, duration_s=1.0), rtol=1e-9,
                     sample_rate_hz=500, gravity=False, initial_state="zero")
    taken = simulate_runup(model, spec).summary()["steps_accepted"]
    assert 1 / 3 < runup_steps(model, spec) / taken < 3


def test_runup_of_a_million_seconds_is_refused_before_it_runs():
    # Regression (issue 16): a run-up of 1e6 s raised MemoryError (1e9 samples).
    from rotorlab.rotor.runup.jeffcott import jeffcott_model
    from rotorlab.rotor.runup.profile import ConstantProfile
    from rotorlab.rotor.runup.simulate import RunupSpec, simulate_runup

    spec = RunupSpec(profile=ConstantProfile(speed_hz=30), duration_s=1e6, gravity=False)
    t0 = time.perf_counter()
    with pytest.raises(ParameterError, match="memory|max_steps"):
        simulate_runup(jeffcott_model(), spec.replace(sample_rate_hz=1e6))
    with pytest.raises(ParameterError, match="max_steps"):
        simulate_runup(jeffcott_model(), spec.replace(sample_rate_hz=10.0))
    assert time.perf_counter() - t0 < 2.0


def test_milling_simulation_with_a_picosecond_step_is_refused_before_allocating():
    # Regression (issue 16): a 1e-12 s step (fs = 1e12 Hz) raised MemoryError.
    from rotorlab.machining.milling_sim import simulate_milling
    from rotorlab.machining.spec import MillingSpec

    t0 = time.perf_counter()
    with pytest.raises(ParameterError, match="lower (fs_hz|sample_rate_hz)"):
        simulate_milling(MillingSpec(), 2125.0, 1e-3, duration_s=2.0, fs_hz=1e12)
    assert time.perf_counter() - t0 < 2.0


def test_ballscrew_simulation_with_a_picosecond_step_is_refused_before_allocating():
    from types import SimpleNamespace

    from rotorlab.machining.ballscrew.simulate import simulate_lpv

    n = 5
    A = np.stack([-np.eye(n), -np.eye(n)])  # spectral radius 1: the step stays dt
    tables = SimpleNamespace(A=A, B=np.zeros((2, n, 3)), C=np.zeros((2, 5, n)),
                             D=np.zeros((2, 5, 3)), positions=np.array([0.0, 1.0]))

    def inputs(t):
        raise AssertionError("the inputs must not be sampled: the request is refused first")

    with pytest.raises(ParameterError, match="use a larger dt"):
        simulate_lpv(tables, 7.0, inputs, dt=1e-12)


def test_sweep_of_runups_is_points_times_one_point():
    # Reference: the sweep estimate is n_points / workers x the single run-up estimate.
    from rotorlab.core.spec import read_toml
    from rotorlab.data import path as data_path
    from rotorlab.sweep import Grid
    from rotorlab.sweep.cost import _runup, check_sweep

    base = read_toml(data_path("chapter3_runup.toml"))
    grid = Grid({"crack.depth_ratio": list(np.linspace(0.01, 0.4, 20))})
    one = _runup(base)
    est = check_sweep("runup", grid, base, 20, 2)
    assert est.seconds == pytest.approx(10 * one.seconds, rel=0.05)
    assert est.memory_bytes == pytest.approx(2 * one.memory_bytes, rel=0.05)
    n_hours = int(2 * 3 * budget.LONG_RUN_S / one.seconds)  # about 3 h on 2 workers
    with confirm_long(False), pytest.raises(ParameterError, match="pass --yes"):
        check_sweep("runup", grid, base, n_hours, 2)
    assert check_sweep("demo.oscillator", grid, None, 20, 2) is None  # no estimator: unchecked


def test_lobes_grid_of_absurd_resolution_needs_yes_on_the_cli(tmp_path):
    from typer.testing import CliRunner

    from rotorlab.cli.main import app
    from rotorlab.data import path as data_path

    cfg = data_path("lobes_milling_ch9.toml")
    out = tmp_path / "out"
    args = ["lobes", str(cfg), "--out", str(out), "--method", "semi1", "--resolution", "2000"]
    res = CliRunner().invoke(app, args)
    assert res.exit_code == 2, res.output
    err = [ln for ln in res.output.splitlines() if ln.startswith("error:")]
    assert len(err) == 1 and "pass --yes to run it anyway" in err[0] and "Fix:" in err[0]
    assert "Traceback" not in res.output and not out.exists()


def test_rub_regime_sweep_is_estimated_from_its_steady_run():
    # Reference: the steady run of the chapter-4 rotor at 61 Hz, 10 um (3186 steps taken).
    from rotorlab.core.spec import read_toml
    from rotorlab.data import path as data_path
    from rotorlab.sweep import Grid
    from rotorlab.sweep.cost import check_sweep

    cfg = read_toml(data_path("rub_chapter4.toml"))
    base = {k: v for k, v in cfg.items() if k != "map"}
    base["rub"]["clearance"] = "10 um"
    base["simulation"]["speed_hz"] = 61.0
    grid = Grid({"simulation.speed_hz": [61.0, 62.0]})
    est = check_sweep("rub.regime", grid, base, 2, 1)
    steps = float(est.counts.split("(")[1].split(" steps")[0])
    assert 3186 / 3 < steps < 3 * 3186


def test_ballscrew_study_with_a_picosecond_step_is_refused_when_the_spec_is_built():
    # Regression (issue 16): the design ran for half a minute before the memory error.
    from rotorlab.machining.ballscrew.spec import BallScrewStudySpec

    t0 = time.perf_counter()
    with pytest.raises(ParameterError, match="use a larger dt"):
        BallScrewStudySpec(dt=1e-12)
    assert time.perf_counter() - t0 < 2.0
    assert BallScrewStudySpec().dt == 1e-4


def test_modal_sweep_of_huge_meshes_is_refused_before_any_point():
    from rotorlab.sweep import Grid
    from rotorlab.sweep.cost import check_sweep

    base = {"rotor": {"material": {"rho": 7800.0, "E": 2.1e11, "nu": 0.3},
                      "shaft": [{"length": 1.0, "diameter": 0.05, "n_elements": 6}],
                      "bearings": [{"name": "b1", "position": 0.0, "kxx": 1e9},
                                   {"name": "b2", "position": 1.0, "kxx": 1e9}]},
            "modal": {"n_modes": 2}}
    grid = Grid({"rotor.shaft.0.n_elements": [6, 100_000]})
    small = check_sweep("modal", Grid({"rotor.shaft.0.n_elements": [6]}), base, 1, 1)
    assert small.memory_bytes == 6 * 16 * (2 * (4 * 7 + 4)) ** 2  # 6 complex (2 n_dof)^2
    with pytest.raises(ParameterError, match="memory"):  # the grid's last point decides
        check_sweep("modal", grid, base, 2, 1)


def test_runup_cli_asks_for_yes_before_hours_of_work(tmp_path):
    # 2e4 s of the chapter-3 run-up: about 1.4e8 steps at ~45 us, hours: refused at once
    # without --yes, with one error line naming the option.
    from typer.testing import CliRunner

    from rotorlab.cli.main import app
    from rotorlab.data import path as data_path

    text = data_path("chapter3_runup.toml").read_text(encoding="utf-8")
    text = text.replace('sample_rate_hz = 1000.0', 'sample_rate_hz = 10.0\nduration_s = 2e4\n'
                        'max_steps = 1000000000')
    cfg = tmp_path / "long.toml"
    cfg.write_text(text, encoding="utf-8")
    out = tmp_path / "out"
    t0 = time.perf_counter()
    res = CliRunner().invoke(app, ["runup", str(cfg), "--out", str(out)])
    assert res.exit_code == 2, res.output
    err = [ln for ln in res.output.splitlines() if ln.startswith("error:")]
    assert len(err) == 1 and "pass --yes to run it anyway" in err[0], res.output
    assert "h of computing" in err[0] and not out.exists()
    assert time.perf_counter() - t0 < 10.0
