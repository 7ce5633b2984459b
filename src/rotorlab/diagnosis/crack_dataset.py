"""Simulated run-ups of healthy and cracked chapter-3 rotors for :mod:`rotorlab.diagnosis.crack`.

:func:`make_runup_dataset` samples healthy-rotor variations (supports +-20 %, bearing clearance
10-30 um, SNR 20-40 dB, unbalance phase), simulates each run-up with the controller of
:func:`~rotorlab.diagnosis.crack.design_controller` (optionally switching) through the sweep
engine (batched, resumable), adds noise, filters, and returns the region-II features.
"""

from __future__ import annotations

import logging
import tempfile
from dataclasses import asdict, dataclass

import numpy as np

from rotorlab.core.errors import ParameterError, message
from rotorlab.diagnosis.crack import (
    DEFAULT_RTOL,
    FEATURES,
    CrackDetector,
    _data,
    ball_bearing_criticals_hz,
    default_detector_path,
    default_dmsdm_spec,
    design_controller,
    model_criticals_hz,
    prepare_signal,
    region_features,
    runup_regions,
)

__all__ = ["RunupCase", "simulate_case", "runup_point", "sample_cases", "features_of_cases",
           "make_runup_dataset", "calibrate_default"]


@dataclass
class RunupCase:
    """Parameters of one simulated run-up (the sweep point).

    Attributes: crack depth a/D (-), switching (bool), ball bearing (bool), support stiffness
    scale on k1 and k6 (-), bearing clearance (m), SNR (dB), unbalance phase (rad), noise seed,
    solver rtol, channel (station.direction), low-pass cut-off (Hz), whether the controller is
    on, and the crack reading: ``"papadopoulos"`` (depth a/D through the Papadopoulos-Dimarogonas
    compliance) or ``"stiffness_ratio"`` (the depth read as the loss dk_zeta/k of the cracked
    segment's stiffness, dk_eta = 0).
    """

    depth_ratio: float = 0.0
    switching: bool = True
    ball_bearing: bool = True
    support_scale: float = 1.0
    clearance: float = 20e-6
    snr_db: float = 30.0
    unbalance_phase: float = 0.0
    seed: int = 0
    rtol: float = DEFAULT_RTOL
    channel: str = "disk1.v"
    lowpass_hz: float = 150.0
    controlled: bool = True
    crack_law: str = "papadopoulos"


def crack_spec(crack_table: dict, case: RunupCase):
    """The breathing crack of a case (None when healthy), from the bundled ``[crack]`` table.

    ``case.crack_law == "stiffness_ratio"`` is the other reading of "an x % crack": an x % loss
    of the cracked segment's stiffness across the crack front (Mayes-Davies dk_zeta/k), none
    along it; the default reads x as the depth a/D (Papadopoulos-Dimarogonas compliance).
    """
    from rotorlab.core.errors import ParameterError, message
    from rotorlab.rotor.crack import BreathingCrackSpec

    if case.depth_ratio <= 0:
        return None
    if case.crack_law == "stiffness_ratio":
        return BreathingCrackSpec.from_dict({**crack_table, "depth_ratio": case.depth_ratio,
                                             "stiffness_law": "given",
                                             "dk_zeta_ratio": case.depth_ratio,
                                             "dk_eta_ratio": 0.0})
    if case.crack_law != "papadopoulos":
        raise ParameterError(message("The 'crack_law' of a RunupCase", "'papadopoulos' or "
                                     "'stiffness_ratio'", case.crack_law, "use 'papadopoulos'."))
    return BreathingCrackSpec.from_dict({**crack_table, "depth_ratio": case.depth_ratio})


def simulate_case(case: RunupCase):
    """Simulate one run-up; returns ``(RunupResult, RunupRegions)`` (noise-free)."""
    from rotorlab.core.spec import read_toml
    from rotorlab.rotor.bearing import BallBearingSpec
    from rotorlab.rotor.dmsdm import build_dmsdm_model
    from rotorlab.rotor.runup.simulate import RunupSpec, simulate_runup

    cfg = read_toml(_data("chapter3_runup.toml"))
    nominal = default_dmsdm_spec()
    spec = nominal.replace(k1=nominal.k1 * case.support_scale, k6=nominal.k6 * case.support_scale,
                           unbalance_phase=case.unbalance_phase)
    model = build_dmsdm_model(spec, nonlinear_bearing=case.ball_bearing)
    bearing = BallBearingSpec.from_dict({**cfg["bearing"], "clearance": case.clearance}) \
        if case.ball_bearing else None
    # the criticals of the machine simulated (a real machine's are known or estimated)
    crit = ball_bearing_criticals_hz(spec, bearing) if bearing is not None \
        else model_criticals_hz(build_dmsdm_model(spec))
    crack = crack_spec(cfg["crack"], case)
    station = case.channel.split(".")[0]
    rspec = RunupSpec.from_dict({**cfg["runup"], "rtol": case.rtol,
                                 "atol": min(1e-12, case.rtol * 1e-4),
                                 "output_stations": sorted({station, "disk1", "disk2"})})
    t = np.arange(0, rspec.end_time, 1 / rspec.sample_rate_hz)
    from rotorlab.rotor.runup.profile import evaluate_profile

    sp = evaluate_profile(rspec.profile, t)[0] / (2 * np.pi)
    regions = runup_regions(t, sp, crit)
    ctrl = None
    if case.controlled:
        ctrl = design_controller(nominal).spec(case.switching, regions)
    res = simulate_runup(model, rspec, bearing=bearing, crack=crack, controller=ctrl)
    return res, regions


def runup_point(config: dict) -> dict:
    """Sweep analysis: one run-up -> its crack features (``config["case"]`` = RunupCase fields)."""
    case = RunupCase(**config["case"])
    res, regions = simulate_case(case)
    st, dr = case.channel.split(".")
    x = res.signal(st, dr)
    fs = res.sample_rate_hz
    y = prepare_signal(x, fs, snr_db=case.snr_db, lowpass_hz=case.lowpass_hz, rng=case.seed)
    t, sp = res.data.time_s.values, res.data.spin_speed_hz.values
    feats = region_features(t, sp, y, regions)
    feats["wall_time_s"] = float(res.data.attrs.get("wall_time_s", np.nan))
    return feats


def sample_cases(n: int, crack_depths, switching: bool, ball_bearing: bool, random_state=None,
                 snr_range_db=(20.0, 40.0), **fixed) -> list[RunupCase]:
    """``n`` healthy cases plus ``n`` per crack depth, with random healthy-rotor variations.

    Support stiffness scale U(0.8, 1.2), clearance U(10, 30) um, SNR U(``snr_range_db``) dB
    (default 20-40 dB; the noise power is relative to the whole record's signal power),
    unbalance phase U(0, 2 pi), noise seed; the same variations for every class.
    """
    rng = np.random.default_rng(random_state)
    depths = [0.0] + [float(d) for d in crack_depths if d > 0]
    cases = []
    for d in depths:
        for _ in range(int(n)):
            cases.append(RunupCase(depth_ratio=d, switching=bool(switching),
                                   ball_bearing=bool(ball_bearing),
                                   support_scale=float(rng.uniform(0.8, 1.2)),
                                   clearance=float(rng.uniform(10e-6, 30e-6)),
                                   snr_db=float(rng.uniform(*snr_range_db)),
                                   unbalance_phase=float(rng.uniform(0, 2 * np.pi)),
                                   seed=int(rng.integers(2**31)), **fixed))
    return cases


def features_of_cases(cases, *, store_dir=None, workers: int | None = None,
                      batch_size: int | None = None):
    """Run the cases through :func:`rotorlab.sweep.run_sweep`; returns ``(X, wall_times)``."""
    from rotorlab.sweep import Grid, run_sweep

    points = [{f"case.{k}": v for k, v in asdict(c).items()} | {"case.index": i}
              for i, c in enumerate(cases)]
    grid = Grid.from_points(points)
    tmp = None
    if store_dir is None:
        tmp = tempfile.TemporaryDirectory(prefix="rotorlab_crack_")
        store_dir = tmp.name
    try:
        from rotorlab.core.progress import bars_enabled, stage

        with stage(f"crack dataset: {len(cases)} run-ups", logging.getLogger(__name__)):
            res = run_sweep("rotorlab.diagnosis.crack_dataset:_sweep_entry", grid, store_dir,
                            workers=workers, batch_size=batch_size, progress=bars_enabled())
        res.raise_for_failures("The crack-detection run-up simulations",
                               "check the case parameters; the first error says which.")
        ds = res.data
        X = np.column_stack([np.asarray(ds[nm].values, float).ravel() for nm in FEATURES])
        wall = np.asarray(ds["wall_time_s"].values, float).ravel()
    finally:
        if tmp is not None:
            tmp.cleanup()
    return X, wall


def _sweep_entry(config: dict) -> dict:
    c = dict(config["case"])
    c.pop("index", None)
    return runup_point({"case": c})


def make_runup_dataset(n: int, crack_depths=(0.05, 0.1, 0.2, 0.3, 0.4), switching: bool = True,
                       ball_bearing: bool = True, random_state=None, *,
                       snr_range_db=(20.0, 40.0), store_dir=None,
                       workers: int | None = None, **fixed):
    """Simulated run-ups of healthy and cracked rotors and their features.

    Parameters
    ----------
    n : int
        Run-ups per class (healthy and each crack depth).
    crack_depths : sequence of float
        Crack depths a/D (-) of the cracked classes.
    switching : bool
        Switching control (sign reversed in region II) instead of plain negative feedback.
    ball_bearing : bool
        Nonlinear ball bearing 6014 at bearing 2 (else the linear 4.6e7 N/m spring).
    random_state : int or None
        Seed of the healthy-rotor variations and noise.
    store_dir : path, optional
        Resumable sweep store (default: a temporary directory).
    workers : int, optional
        Sweep worker processes.
    snr_range_db : (float, float)
        Range of the measurement SNR (dB).
    **fixed
        Other :class:`RunupCase` fields for every run (``rtol``, ``channel``, ``controlled``).

    Returns
    -------
    X : ndarray of shape (n * (1 + len(crack_depths)), len(FEATURES))
        Features (dB), columns :data:`FEATURES`.
    y : ndarray of shape (n * (1 + len(crack_depths)),)
        Crack depth a/D (-), 0 for healthy rotors.
    """
    if int(n) < 1:
        raise ParameterError(message("make_runup_dataset 'n'", "an integer >= 1", n, "use 20."))
    cases = sample_cases(n, crack_depths, switching, ball_bearing, random_state,
                         snr_range_db=snr_range_db, **fixed)
    X, _ = features_of_cases(cases, store_dir=store_dir, workers=workers)
    y = np.array([c.depth_ratio for c in cases])
    return X, y


def calibrate_default(path, n: int = 120, random_state: int = 2026, workers: int | None = None):
    """Calibrate the first (line-over-noise-floor) CrackDetector on ``n`` healthy run-ups.

    Superseded as the bundled detector by the SNR-independent
    :class:`~rotorlab.diagnosis.line_ratio.LineRatioDetector`
    (:func:`rotorlab.diagnosis.crack_study.calibrate_bundled`): this one's healthy scores grow
    with the sensor's SNR. Kept for comparison; write it elsewhere than the bundled path.

    The stored ``criticals_hz`` (nominal machine, bearing linearised at its static load) are
    information only.
    """
    X, y = make_runup_dataset(n, (), True, True, random_state, workers=workers)
    det = CrackDetector(false_alarm_rate=0.05).fit(X)
    from rotorlab.rotor.bearing import BallBearingSpec

    crit = ball_bearing_criticals_hz(default_dmsdm_spec(), BallBearingSpec(
        inner_station="bearing2", outer_station="pedestal2"))
    return det.save(path, criticals_hz=[float(c) for c in crit], lowpass_hz=150.0,
                    channel="disk1.v", calibration=f"{n} healthy run-ups, switching control, "
                    "ball bearing, support +-20 %, clearance 10-30 um, SNR 20-40 dB, random "
                    f"unbalance phase, rtol {DEFAULT_RTOL:g}, seed {random_state}")


if __name__ == "__main__":  # pragma: no cover
    import sys

    # the bundled detector is the LineRatioDetector of rotorlab.diagnosis.crack_study
    from rotorlab.diagnosis.crack_study import calibrate_bundled

    out = calibrate_bundled(sys.argv[1] if len(sys.argv) > 1 else default_detector_path(),
                            sys.argv[2] if len(sys.argv) > 2 else "results/cache/crack_runs")
    print(out)


def write_example_record(path, depth_ratio: float = 0.3, snr_db: float = 30.0, seed: int = 30):
    """Write the bundled example: a simulated cracked run-up as a measured record would be.

    Switching control, ball bearing, nominal rotor, 0 -> 60 Hz in 15 s, white noise at
    ``snr_db`` (dB, whole record) on both disk-1 channels, no filtering; NPZ with
    ``time_s``, ``speed_hz``, ``disk1.u``, ``disk1.v``. Command::

        python -c "from rotorlab.diagnosis.crack_dataset import write_example_record as w; \\
w('src/rotorlab/data/example_runup_crack.npz')"
    """
    from rotorlab.diagnosis.signal_io import Recording, write_recording

    res, _ = simulate_case(RunupCase(depth_ratio=depth_ratio))
    fs = res.sample_rate_hz
    rng = np.random.default_rng(seed)
    ch = {f"disk1.{d}": prepare_signal(res.signal("disk1", d), fs, snr_db=snr_db,
                                       lowpass_hz=None, rng=rng) for d in ("u", "v")}
    return write_recording(path, Recording(res.data.time_s.values,
                                           res.data.spin_speed_hz.values, ch))
