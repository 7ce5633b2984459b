"""Sweepable chapter-4 analyses: one steady-state rub regime, one coast-up feature vector.

``regime_point(config)`` (registered name ``"rub.regime"``) simulates the chapter-4 Jeffcott
rotor with its stator at one constant spin speed and classifies the steady-state orbit
(:mod:`rotorlab.diagnosis.regimes`). ``coastup_point(config)`` (``"rub.coastup"``) simulates a
constant-acceleration coast-up and returns the order-line features of
:mod:`rotorlab.diagnosis.coastup`. Both take a nested configuration::

    [rotor]                        # section 4.3 defaults
    mass = 5.0                     # kg
    stiffness = 1e5                # N/m
    damping = 225.0                # N s/m
    unbalance_me = 4.5e-4          # kg m (3e-3 kg at 0.15 m)
    gravity = false                # horizontal rotor (weight) or vertical rotor
    [rub]
    enabled = true
    clearance = "15 um"            # beyond the static deflection M g / k when gravity
    stiffness_ratio = 10.0         # ks / k
    friction = 0.115               # not given in the thesis, see rotorlab.rotor.rub
    disk_radius = "0.15 m"
    [crack]
    depth_ratio = 0.0              # 0: healthy; 0.3: the thesis's 30 % crack
    law = "papadopoulos"           # or "stiffness_ratio" (depth read as dk_zeta / k)
    [simulation]
    speed_hz = 30.0                # regime_point only
    settle_s = 2.5                 # discarded transient (s)
    max_settle_s = 0.0             # > settle_s: lengthen the settle from the growth rate
                                   # while the record is not stationary (regime_point)
    record_s = 1.5                 # analysed record (s), at least record_revs revolutions
    record_revs = 40
    sample_rate_hz = 2000.0
    rtol = 1e-7

Crack depth -> stiffness loss: the thesis gives no law for chapter 4. We use the
Papadopoulos-Dimarogonas compliance (:mod:`rotorlab.rotor.crack`) for a crack at the middle
of a simply supported steel shaft (``influence_factor = 3``) of diameter 10 mm and the length
that gives ``k = 48 E I / L^3`` (0.367 m for k = 1e5 N/m): 30 % depth -> 5.2 % / 1.4 % loss.
"""

from __future__ import annotations

import copy
import difflib
import math
from collections.abc import Mapping
from typing import Any

import numpy as np

from rotorlab.core.errors import ParameterError, message
from rotorlab.core.units import to_unit

__all__ = ["DEFAULTS", "regime_point", "coastup_point", "chapter4_crack", "build_setup",
           "merge_config"]

DEFAULTS: dict[str, dict[str, Any]] = {
    "rotor": {"mass": 5.0, "stiffness": 1e5, "damping": 225.0, "unbalance_me": 4.5e-4,
              "gravity": False},
    "rub": {"enabled": True, "clearance": 15e-6, "stiffness_ratio": 10.0, "friction": 0.115,
            "disk_radius": 0.15, "slip_velocity": 1e-3},
    "crack": {"depth_ratio": 0.0, "shaft_diameter": 0.01, "breathing": "mayes_davies",
              "law": "papadopoulos"},
    "simulation": {"speed_hz": 30.0, "settle_s": 2.5, "record_s": 1.5, "record_revs": 40.0,
                   "max_settle_s": 0.0, "sample_rate_hz": 2000.0,
                   "rtol": 1e-7, "divergence_limit": 1e4},
    "coastup": {"start_hz": 0.0, "end_hz": 60.0, "duration_s": 15.0, "sample_rate_hz": 1000.0,
                "rtol": 1e-6, "snr_db": None, "seed": 0, "window_s": 1.0},
}

_UNITS = {("rotor", "mass"): "kg", ("rotor", "stiffness"): "N/m", ("rotor", "damping"): "N*s/m",
          ("rotor", "unbalance_me"): "kg*m", ("rub", "clearance"): "m",
          ("rub", "disk_radius"): "m", ("rub", "slip_velocity"): "m/s",
          ("crack", "shaft_diameter"): "m", ("simulation", "speed_hz"): "Hz",
          ("simulation", "settle_s"): "s", ("simulation", "record_s"): "s",
          ("simulation", "max_settle_s"): "s",
          ("simulation", "sample_rate_hz"): "Hz", ("coastup", "start_hz"): "Hz",
          ("coastup", "end_hz"): "Hz", ("coastup", "duration_s"): "s",
          ("coastup", "sample_rate_hz"): "Hz", ("coastup", "window_s"): "s"}


def merge_config(config: Mapping[str, Any] | None) -> dict[str, dict[str, Any]]:
    """Defaults overridden by ``config``; unknown tables/keys raise ParameterError; units
    converted to SI."""
    out = copy.deepcopy(DEFAULTS)
    for tab, vals in (config or {}).items():
        if tab not in out:
            close = difflib.get_close_matches(tab, list(out), n=1)
            raise ParameterError(message(f"The table [{tab}]", f"one of {list(out)}", tab,
                                         f"did you mean [{close[0]}]?" if close else
                                         "remove it."))
        if not isinstance(vals, Mapping):
            raise ParameterError(message(f"The table [{tab}]", "a table", vals, "use keys."))
        for k, v in vals.items():
            if k not in out[tab]:
                close = difflib.get_close_matches(k, list(out[tab]), n=1)
                raise ParameterError(message(f"The key '{tab}.{k}'", "a known key", k,
                                             f"did you mean '{close[0]}'?" if close else
                                             f"allowed: {sorted(out[tab])}."))
            unit = _UNITS.get((tab, k))
            out[tab][k] = to_unit(v, unit, f"{tab}.{k}") if unit and v is not None else v
    return out


def chapter4_crack(depth_ratio: float, stiffness: float = 1e5, shaft_diameter: float = 0.01,
                   breathing: str = "mayes_davies", youngs_modulus: float = 210e9,
                   law: str = "papadopoulos"):
    """The chapter-4 breathing crack (see the module notes), or None for ``depth_ratio == 0``.

    ``law = "papadopoulos"``: fracture-mechanics compliance of a mid-span crack (module
    notes). ``law = "stiffness_ratio"``: the depth ratio read as the relative stiffness loss
    ``dk_zeta / k`` with ``dk_eta / k`` a quarter of it (the ratio of the Papadopoulos law at
    30 % depth): an upper-bound reading of the thesis's "30 % crack".

    Examples
    --------
    >>> dz, de = chapter4_crack(0.3).loss_ratios()
    >>> round(dz, 3), round(de, 3)
    (0.052, 0.014)
    """
    from rotorlab.rotor.crack import BreathingCrackSpec

    if depth_ratio <= 0:
        return None
    if law == "stiffness_ratio":
        return BreathingCrackSpec(depth_ratio=depth_ratio, location="shaft", breathing=breathing,
                                  stiffness_law="given", dk_zeta_ratio=depth_ratio,
                                  dk_eta_ratio=depth_ratio / 4.0)
    if law != "papadopoulos":
        raise ParameterError(message("The key 'crack.law'", "'papadopoulos' or "
                                     "'stiffness_ratio'", law, "use 'papadopoulos'."))
    inertia = math.pi * shaft_diameter**4 / 64.0
    length = (48.0 * youngs_modulus * inertia / stiffness) ** (1.0 / 3.0)
    return BreathingCrackSpec(depth_ratio=depth_ratio, location="shaft", breathing=breathing,
                              shaft_diameter=shaft_diameter, youngs_modulus=youngs_modulus,
                              segment_length=length, influence_factor=3.0)


def build_setup(cfg: dict):
    """(Chapter4Setup, rub or None, crack or None) from a merged configuration."""
    from rotorlab.rotor.rub import chapter4_rotor

    r, rb, cr = cfg["rotor"], cfg["rub"], cfg["crack"]
    setup = chapter4_rotor(gravity=bool(r["gravity"]), clearance=rb["clearance"],
                           friction=rb["friction"], stiffness_ratio=rb["stiffness_ratio"],
                           disk_radius=rb["disk_radius"], mass=r["mass"],
                           stiffness=r["stiffness"], damping=r["damping"],
                           unbalance_me=r["unbalance_me"])
    rub = setup.rub.replace(slip_velocity=rb["slip_velocity"]) if rb["enabled"] else None
    crack = chapter4_crack(float(cr["depth_ratio"]), r["stiffness"], cr["shaft_diameter"],
                           cr["breathing"], law=cr["law"])
    return setup, rub, crack


def validate_config(config: Mapping[str, Any]) -> None:
    """The input checks of :func:`regime_point` / :func:`coastup_point` without simulating
    (used to check a sweep grid before it runs).

    Raises
    ------
    ParameterError
        Unknown keys or values outside their ranges.
    """
    build_setup(merge_config(config))


def steady_inputs(cfg: dict):
    """(setup, rub, crack, RunupSpec) of the constant-speed run of a merged configuration."""
    from rotorlab.rotor.runup import ConstantProfile, RunupSpec

    setup, rub, crack = build_setup(cfg)
    sim = cfg["simulation"]
    g = bool(cfg["rotor"]["gravity"])
    spec = RunupSpec(profile=ConstantProfile(speed_hz=sim["speed_hz"]),
                     duration_s=sim["settle_s"] + max(sim["record_s"],
                                                      sim["record_revs"] / sim["speed_hz"]),
                     rtol=sim["rtol"],
                     atol=1e-12, sample_rate_hz=sim["sample_rate_hz"], gravity=g,
                     initial_state="static" if g else "zero",
                     divergence_limit=sim["divergence_limit"])
    return setup, rub, crack, spec


def simulate_steady(cfg: dict):
    """Simulate the configured rotor at constant speed; returns (t, x, y, setup, rub)."""
    from rotorlab.rotor.runup import simulate_runup

    setup, rub, crack, spec = steady_inputs(cfg)
    res = simulate_runup(setup.model, spec, rub=rub, crack=crack)
    t = res.data.time_s.values
    d = res.data.displacement.values[:, 0, :]
    keep = t >= cfg["simulation"]["settle_s"] - 1e-12
    return t[keep], d[keep, 0], d[keep, 1], setup, rub


def regime_point(config: Mapping[str, Any]) -> dict[str, Any]:
    """Steady-state regime of one configuration (sweep analysis ``"rub.regime"``).

    Returns
    -------
    dict
        ``label``, ``abbreviation`` (str), ``period``, ``n_harmonics``, ``dominant_freq_hz``
        (Hz), ``nonsync_freq_hz`` (Hz, NaN if none), power fractions ``sync_fraction``,
        ``harmonic_fraction``, ``fractional_fraction``, ``nonsync_fraction`` (-),
        ``contact_fraction`` (-, NaN without rub), ``max_radius_m`` (m, about the stator
        centre), ``dynamic_amplitude_m`` (m, half the peak-to-peak of ``y``),
        ``spectrum_orders`` (ndarray of shape (25,): Hann-corrected whirl amplitude (m) at
        orders -6 ... 6 in steps of 1/2), ``growth_rate_per_s`` (1/s), ``envelope_change``
        (-) and ``stationary`` (1/0) of :func:`rotorlab.diagnosis.regimes.envelope_trend`,
        ``settle_s`` (s) used (longer than configured when ``max_settle_s`` let the record
        grow to a stationary state).
    """
    from rotorlab.diagnosis.regimes import (
        ABBREVIATIONS,
        RegimeClassifier,
        line_amplitude,
        two_sided_spectrum,
    )

    cfg = merge_config(config)
    t, x, y, setup, rub = simulate_steady(cfg)
    spin = cfg["simulation"]["speed_hz"]
    clf = RegimeClassifier()
    clr = rub.clearance if rub is not None else None
    feats = clf.features(t, x, y, spin, clearance=clr)
    # record length from the growth rate: while the orbit still grows or decays, settle
    # three growth times longer (up to max_settle_s) and classify again
    sim = cfg["simulation"]
    while (not feats["stationary"] and feats["growth_rate_per_s"]
           and sim["settle_s"] < sim["max_settle_s"]):
        sim["settle_s"] = min(sim["max_settle_s"], sim["settle_s"]
                              + max(1.0, 3.0 / abs(feats["growth_rate_per_s"])))
        t, x, y, setup, rub = simulate_steady(cfg)
        feats = clf.features(t, x, y, spin, clearance=clr)
    lab = clf.label(feats)
    f, a = two_sided_spectrum(x, y, cfg["simulation"]["sample_rate_hz"])
    orders = np.arange(-12, 13) / 2.0
    df = f[1] - f[0]
    spec = np.array([line_amplitude(f, a, o * spin, 1.5 * df)[1] for o in orders])
    pf = feats["power_fraction"]
    nan = float("nan")
    return {"label": lab, "abbreviation": ABBREVIATIONS[lab], "period": feats["period"],
            "n_harmonics": feats["n_harmonics"], "dominant_freq_hz": feats["dominant_freq_hz"],
            "nonsync_freq_hz": (feats["nonsync_freq_hz"] if feats["nonsync_freq_hz"] is not None
                                else nan),
            "sync_fraction": pf["sync"], "harmonic_fraction": pf["harmonic"],
            "fractional_fraction": pf["fractional"], "nonsync_fraction": pf["nonsync"],
            "contact_fraction": (feats["contact_fraction"] if feats["contact_fraction"]
                                 is not None else nan),
            "max_radius_m": feats["max_radius_m"],
            "dynamic_amplitude_m": 0.5 * float(np.ptp(y)),
            "growth_rate_per_s": feats["growth_rate_per_s"],
            "envelope_change": feats["envelope_change"],
            "stationary": int(feats["stationary"]), "settle_s": float(sim["settle_s"]),
            "spectrum_orders": spec}


def coastup_point(config: Mapping[str, Any]) -> dict[str, Any]:
    """Coast-up order-line features of one configuration (sweep analysis ``"rub.coastup"``).

    Returns the feature vector of :func:`rotorlab.diagnosis.coastup.coastup_features` as
    named scalars plus ``features`` (ndarray) and ``peak_amplitude_m``.
    """
    from rotorlab.diagnosis.coastup import FEATURE_NAMES, coastup_features, simulate_coastup

    cfg = merge_config(config)
    res = simulate_coastup(cfg)
    feats = coastup_features(res, snr_db=cfg["coastup"]["snr_db"], seed=cfg["coastup"]["seed"],
                             window_s=cfg["coastup"]["window_s"])
    out = {name: float(v) for name, v in zip(FEATURE_NAMES, feats, strict=True)}
    out["features"] = np.asarray(feats, float)
    out["peak_amplitude_m"] = float(np.ptp(res.signal("disk", "v")) / 2)
    return out
