"""Noise-free simulated run-ups cached on disk, and noisy records drawn from them.

The crack-detector statistics need many run-ups (healthy-rotor variations and crack depths)
at many sensor SNRs. The simulation is the expensive part (15-30 s per run-up); the noise is
cheap. So each rotor variation is simulated once, without noise and only up to the end of
region II plus a margin (the features never look later), and stored as one ``.npz`` file
named by a hash of its parameters and :data:`CACHE_VERSION`. Noisy records at any SNR and
noise seed are then drawn from the cached signals (:func:`noisy_record`).

The SNR of these records is the **region-II SNR** (signal power over region II against white
noise power), the quantity :func:`rotorlab.diagnosis.line_ratio.record_snr_db` measures on any
record; for the chapter-3 rotor it is about 8 dB below the SNR of the whole run-up (the
region-III resonances dominate the whole record's power).
"""

from __future__ import annotations

import hashlib
import json
import logging
import time
from dataclasses import asdict, replace
from pathlib import Path

import numpy as np

from rotorlab.diagnosis.crack_dataset import RunupCase

__all__ = ["CACHE_VERSION", "simulate_region_ii", "cached_runs", "noisy_record", "case_key",
           "REGION_II_OFFSET_DB"]

_log = logging.getLogger(__name__)

#: Bumped whenever the simulated physics changes (2: the unbalance angular-acceleration sign
#: fixed in the run-up kernel, commit 3b6d22d).
CACHE_VERSION = "2"
#: Whole-record SNR minus region-II SNR of the chapter-3 run-up (dB), measured on the bundled
#: example (``10 log10(var(whole) / var(region II))`` of the noise-free part): 8.3 dB.
REGION_II_OFFSET_DB = 8.3
_NOISE_FIELDS = ("snr_db", "seed")


def case_key(case: RunupCase) -> str:
    """Hash of the simulated (noise-free) part of a case and the cache version."""
    d = {k: v for k, v in asdict(case).items() if k not in _NOISE_FIELDS}
    d["version"] = CACHE_VERSION
    return hashlib.sha1(json.dumps(d, sort_keys=True).encode()).hexdigest()[:16]


def simulate_region_ii(case: RunupCase, margin_s: float = 1.0) -> dict:
    """Simulate one run-up up to the end of region II + ``margin_s`` (s); noise-free arrays.

    Returns a dict with ``time_s`` (s), ``speed_hz`` (Hz), ``disk1.u``, ``disk1.v`` (m) and
    ``criticals_hz``, ``t_ii`` (region II start/end, s), ``wall_time_s``.
    """
    from rotorlab.core.spec import read_toml
    from rotorlab.diagnosis.crack import (
        _data,
        ball_bearing_criticals_hz,
        default_dmsdm_spec,
        design_controller,
        model_criticals_hz,
        runup_regions,
    )
    from rotorlab.diagnosis.crack_dataset import crack_spec
    from rotorlab.rotor.bearing import BallBearingSpec
    from rotorlab.rotor.dmsdm import build_dmsdm_model
    from rotorlab.rotor.runup.profile import evaluate_profile
    from rotorlab.rotor.runup.simulate import RunupSpec, simulate_runup

    cfg = read_toml(_data("chapter3_runup.toml"))
    nominal = default_dmsdm_spec()
    spec = nominal.replace(k1=nominal.k1 * case.support_scale, k6=nominal.k6 * case.support_scale,
                           unbalance_phase=case.unbalance_phase)
    model = build_dmsdm_model(spec, nonlinear_bearing=case.ball_bearing)
    bearing = BallBearingSpec.from_dict({**cfg["bearing"], "clearance": case.clearance}) \
        if case.ball_bearing else None
    crit = ball_bearing_criticals_hz(spec, bearing) if bearing is not None \
        else model_criticals_hz(build_dmsdm_model(spec))
    full = RunupSpec.from_dict({**cfg["runup"]})
    t = np.arange(0, full.end_time, 1 / full.sample_rate_hz)
    sp = evaluate_profile(full.profile, t)[0] / (2 * np.pi)
    regions = runup_regions(t, sp, crit)
    end = min(full.end_time, regions.t_ii_end + margin_s)
    rspec = RunupSpec.from_dict({**cfg["runup"], "rtol": case.rtol,
                                 "atol": min(1e-12, case.rtol * 1e-4), "duration_s": end,
                                 "allow_partial": True, "output_stations": ["disk1"]})
    ctrl = design_controller(nominal).spec(case.switching, regions) if case.controlled else None
    t0 = time.perf_counter()
    res = simulate_runup(model, rspec, bearing=bearing, crack=crack_spec(cfg["crack"], case),
                         controller=ctrl)
    return {"time_s": res.data.time_s.values, "speed_hz": res.data.spin_speed_hz.values,
            "disk1.u": res.signal("disk1", "u"), "disk1.v": res.signal("disk1", "v"),
            "criticals_hz": np.asarray(crit, float),
            "t_ii": np.array([regions.t_ii_start, regions.t_ii_end]),
            "wall_time_s": time.perf_counter() - t0}


def _load(path: Path) -> dict | None:
    try:
        with np.load(path) as z:
            return {k: z[k] for k in z.files}
    except (OSError, ValueError, KeyError):
        return None


def _store(cache_dir: Path, case: RunupCase, d: dict) -> None:
    tmp = cache_dir / f"{case_key(case)}.tmp.npz"
    np.savez(tmp, **d)
    tmp.replace(cache_dir / f"{case_key(case)}.npz")


def cached_runs(cases, cache_dir, *, progress: bool = True, label: str = "run-ups",
                workers: int = 1) -> list:
    """The noise-free runs of ``cases``, simulated where not yet in ``cache_dir``.

    Parameters
    ----------
    cases : sequence of RunupCase
    cache_dir : path
        Directory of the ``<key>.npz`` files (created); reused across calls and sessions.
    progress : bool
        Log one line per simulated run (count, elapsed, estimated remaining).
    label : str
        Name of the set in the progress lines.
    workers : int
        Worker processes for the missing runs (1: in this process).

    Returns
    -------
    list of dict
        One :func:`simulate_region_ii` dict per case (order kept).
    """
    cache_dir = Path(cache_dir)
    cache_dir.mkdir(parents=True, exist_ok=True)
    out, todo = [None] * len(cases), []
    for i, c in enumerate(cases):
        d = _load(cache_dir / f"{case_key(c)}.npz")
        if d is None:
            todo.append(i)
        else:
            out[i] = d
    if todo and progress:
        _log.info("%s: %d of %d cached, simulating %d in %s", label, len(cases) - len(todo),
                  len(cases), len(todo), cache_dir)
    t0 = time.perf_counter()

    def done(j, i, d):
        _store(cache_dir, cases[i], d)
        out[i] = d
        if progress:
            el = time.perf_counter() - t0
            _log.info("%s: simulated %d/%d (%.0f s elapsed, about %.0f s left)", label, j + 1,
                      len(todo), el, el / (j + 1) * (len(todo) - j - 1))

    if workers > 1 and len(todo) > 1:
        from concurrent.futures import ProcessPoolExecutor, as_completed

        with ProcessPoolExecutor(max_workers=int(workers)) as ex:
            futs = {ex.submit(simulate_region_ii, cases[i]): i for i in todo}
            for j, fu in enumerate(as_completed(futs)):
                done(j, futs[fu], fu.result())
    else:
        for j, i in enumerate(todo):
            done(j, i, simulate_region_ii(cases[i]))
    return out


def noisy_record(run: dict, snr_db: float | None, seed: int, *, channel: str = "disk1.v",
                 lowpass_hz: float | None = 150.0):
    """A noisy, filtered record from a cached run: ``(time_s, speed_hz, x)``.

    White Gaussian noise of power ``P_II / 10^(snr_db / 10)`` is added, ``P_II`` the
    noise-free signal's variance over region II (so ``snr_db`` is the region-II SNR); then
    the 4th-order zero-phase low-pass of :func:`rotorlab.diagnosis.crack.prepare_signal`.
    ``snr_db=None`` adds no noise.
    """
    from rotorlab.diagnosis.crack import prepare_signal

    t, sp, x = run["time_s"], run["speed_hz"], np.asarray(run[channel], float)
    y = x.copy()
    if snr_db is not None:
        sel = (t >= run["t_ii"][0]) & (t <= run["t_ii"][1])
        sigma = np.sqrt(np.var(x[sel]) / 10 ** (snr_db / 10))
        y = y + np.random.default_rng(seed).normal(0.0, sigma, size=y.shape)
    fs = 1.0 / float(np.median(np.diff(t)))
    return t, sp, prepare_signal(y, fs, snr_db=None, lowpass_hz=lowpass_hz)


def with_depth(cases, depth: float, law: str = "papadopoulos"):
    """The same rotor variations with a crack of depth ``depth`` (a/D or dk/k)."""
    return [replace(c, depth_ratio=float(depth), crack_law=law) for c in cases]
