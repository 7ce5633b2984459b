"""Rub-regime maps over spin speed x clearance (gravity, crack) through the sweep engine.

:func:`regime_map` runs :func:`rotorlab.diagnosis.sweep_points.regime_point` (sweep analysis
``"rub.regime"``) over a regular grid with :func:`rotorlab.sweep.run_sweep` (serial, process
pool or dask; resumable store) and returns a :class:`RegimeMapResult` whose plot is a
categorical map of the regimes. :data:`CHAPTER4_CASES` lists the configurations of the
thesis's chapter-4 figures (4.4-4.6) and :func:`chapter4_cases` runs them as one irregular
sweep.

Examples
--------
>>> import tempfile
>>> res = regime_map([30.0], ["15 um"], store_dir=tempfile.mkdtemp(), workers=1,
...                  base={"simulation": {"settle_s": 0.5, "record_s": 1.2}})
>>> res.labels().ravel().tolist()
['forward_annular_rub']
"""

from __future__ import annotations

import copy
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from rotorlab.core.result import Result
from rotorlab.diagnosis.regimes import ABBREVIATIONS, REGIMES
from rotorlab.diagnosis.sweep_points import DEFAULTS

__all__ = ["regime_map", "RegimeMapResult", "CHAPTER4_CASES", "chapter4_cases",
           "SWEEP_TARGET", "map_from_config", "example_orbits"]

#: Import path of the sweep analysis (works in pool/dask workers without registration).
SWEEP_TARGET = "rotorlab.diagnosis.sweep_points:regime_point"


def _coord_si(da, dim: str, unit: str) -> np.ndarray:
    """Values of a grid coordinate in SI ``unit`` (the sweep keeps e.g. "15 um" as 15 + attrs)."""
    from rotorlab.core.units import to_unit

    c = da[dim]
    u = c.attrs.get("units")
    vals = np.asarray(c.values)
    if u is None or vals.dtype == bool:
        return vals
    return np.array([to_unit(f"{float(v)!r} {u}", unit, dim) for v in vals])


def _full_base(base: Mapping[str, Any] | None) -> dict:
    """The defaults with ``base`` on top (every grid path then exists in the base)."""
    out = copy.deepcopy(DEFAULTS)
    for tab, vals in (base or {}).items():
        out.setdefault(tab, {}).update(vals)
    return out


def regime_map(speeds_hz: Sequence[Any], clearances: Sequence[Any], *,
               gravity: Sequence[bool] = (False,), crack_depths: Sequence[float] = (0.0,),
               base: Mapping[str, Any] | None = None, store_dir: str | Path,
               workers: int | None = 1, scheduler: Any = None, progress: bool = False,
               resume: bool = True) -> RegimeMapResult:
    """Regime of the chapter-4 rotor at every (speed, clearance, gravity, crack depth).

    Parameters
    ----------
    speeds_hz : sequence of float or str
        Spin speeds (Hz, or strings with units).
    clearances : sequence of float or str
        Clearances beyond the static deflection (m, or ``"15 um"``).
    gravity : sequence of bool
        Vertical (False) and/or horizontal (True) rotor.
    crack_depths : sequence of float
        Crack depth ratios a/D (0 = healthy).
    base : dict, optional
        Configuration overrides (tables of :data:`~rotorlab.diagnosis.sweep_points.DEFAULTS`).
    store_dir : str or Path
        Resumable sweep store.
    workers, scheduler, progress, resume
        Passed to :func:`rotorlab.sweep.run_sweep`.

    Returns
    -------
    RegimeMapResult
    """
    from rotorlab.sweep import Grid, run_sweep

    grid = Grid({"simulation.speed_hz": list(speeds_hz), "rub.clearance": list(clearances),
                 "rotor.gravity": [bool(g) for g in gravity],
                 "crack.depth_ratio": [float(c) for c in crack_depths]})
    res = run_sweep(SWEEP_TARGET, grid, store_dir, base=_full_base(base), workers=workers,
                    scheduler=scheduler, progress=progress, resume=resume)
    res.raise_for_failures("The regime map", "correct the cause and rerun: the finished points "
                           "are kept in the store and are not computed again.")
    return RegimeMapResult(res.data)


class RegimeMapResult(Result):
    """A regime map: the merged sweep dataset (``label``, ``abbreviation``, features ...)."""

    def labels(self) -> np.ndarray:
        """Regime labels, array over the grid dimensions."""
        return np.asarray(self.data["label"].values).astype(str)

    def summary(self) -> dict:
        """Counts of each regime and the number of points / failures."""
        lab = self.labels().ravel()
        counts = {r: int(np.sum(lab == r)) for r in REGIMES if np.any(lab == r)}
        return {"kind": self.kind, "n_points": int(lab.size),
                "n_failed": int(self.data.attrs.get("n_failed", 0)), "regime_counts": counts,
                "dims": {d: int(n) for d, n in self.data["label"].sizes.items()},
                "non_stationary": self.non_stationary()}

    def non_stationary(self) -> list[dict]:
        """Points whose record was still changing (growing or decaying whirl) when classified.

        Each: the grid coordinates, the label, the growth rate (1/s) and the extra settling
        time it suggests, three growth (or decay) times ``3 / |g|`` (s).
        """
        d = self.data
        if "stationary" not in d:
            return []
        st = np.asarray(d["stationary"].values).ravel()
        g = np.asarray(d["growth_rate_per_s"].values, float).ravel()
        lab = self.labels().ravel()
        dims = list(d["label"].dims)
        coords = np.meshgrid(*[np.asarray(d[k].values) for k in dims], indexing="ij")
        out = []
        for i in np.flatnonzero(st == 0):
            pt = {k: (c.ravel()[i].item() if hasattr(c.ravel()[i], "item") else c.ravel()[i])
                  for k, c in zip(dims, coords, strict=True)}
            out.append({**pt, "label": str(lab[i]), "growth_rate_per_s": float(g[i]),
                        "settle_more_s": float(3 / abs(g[i])) if g[i] else None})
        return out

    def plot(self, ax=None, **select):
        """Categorical map over speed (x) and clearance (y) for one gravity/crack setting.

        ``select`` picks the other dimensions (``{"rotor.gravity": True}``); default the first
        value of each.
        """
        import matplotlib.pyplot as plt
        from matplotlib.colors import ListedColormap

        da = self.data["label"]
        for d in da.dims:
            if d not in ("simulation.speed_hz", "rub.clearance"):
                da = da.sel({d: select[d]}) if d in select else da.isel({d: 0})
        da = da.transpose("rub.clearance", "simulation.speed_hz")
        codes = np.vectorize(lambda s: REGIMES.index(s) if s in REGIMES else -1)(
            np.asarray(da.values).astype(str))
        if ax is None:
            _, ax = plt.subplots(figsize=(7, 3.8))
        cmap = ListedColormap(plt.get_cmap("tab10").colors[:len(REGIMES)])
        sp = _coord_si(da, "simulation.speed_hz", "Hz")
        cl = _coord_si(da, "rub.clearance", "m") * 1e6
        ax.pcolormesh(np.arange(sp.size + 1), np.arange(cl.size + 1),
                      np.ma.masked_less(codes, 0), cmap=cmap, vmin=0, vmax=len(REGIMES) - 1)
        for i in range(cl.size):
            for j in range(sp.size):
                c = codes[i, j]
                ax.text(j + 0.5, i + 0.5, ABBREVIATIONS[REGIMES[c]] if c >= 0 else "?",
                        ha="center", va="center", fontsize=8)
        ax.set_xticks(np.arange(sp.size) + 0.5, [f"{v:g}" for v in sp])
        ax.set_yticks(np.arange(cl.size) + 0.5, [f"{v:g}" for v in cl])
        ax.set_xlabel("spin speed (Hz)")
        ax.set_ylabel("clearance beyond static deflection (um)")
        return ax


#: The configurations of thesis Figures 4.4-4.6: (case id, description, overrides).
CHAPTER4_CASES: list[tuple[str, str, dict]] = [
    *[(f"vertical_{f:g}Hz", f"vertical rotor (no gravity), {f:g} Hz, clearance 15 um",
       {"rotor.gravity": False, "simulation.speed_hz": f, "crack.depth_ratio": 0.0,
        "rub.enabled": True}) for f in (30.0, 37.0, 47.0, 61.0)],
    *[(f"horizontal_{f:g}Hz", f"horizontal rotor (gravity), {f:g} Hz, clearance 490 + 15 um",
       {"rotor.gravity": True, "simulation.speed_hz": f, "crack.depth_ratio": 0.0,
        "rub.enabled": True}) for f in (30.0, 37.0, 47.0, 61.0)],
    *[(f"crack_rub_{f:g}Hz", f"horizontal rotor, 30 % crack + rub, {f:g} Hz",
       {"rotor.gravity": True, "simulation.speed_hz": f, "crack.depth_ratio": 0.3,
        "rub.enabled": True}) for f in (28.0, 47.0, 61.0)],
    ("rub_12Hz", "horizontal rotor, rub, no crack, 12 Hz",
     {"rotor.gravity": True, "simulation.speed_hz": 12.0, "crack.depth_ratio": 0.0,
      "rub.enabled": True}),
    ("crack_12Hz", "horizontal rotor, 30 % crack, no rub, 12 Hz",
     {"rotor.gravity": True, "simulation.speed_hz": 12.0, "crack.depth_ratio": 0.3,
      "rub.enabled": False}),
    ("crack_rub_12Hz", "horizontal rotor, 30 % crack + rub, 12 Hz",
     {"rotor.gravity": True, "simulation.speed_hz": 12.0, "crack.depth_ratio": 0.3,
      "rub.enabled": True}),
]


def chapter4_cases(*, store_dir: str | Path, base: Mapping[str, Any] | None = None,
                   cases: Sequence[str] | None = None, workers: int | None = 1,
                   progress: bool = False) -> tuple[list[str], Any]:
    """Run the :data:`CHAPTER4_CASES` (or the named subset) as one irregular sweep.

    Returns
    -------
    (case_ids, dataset)
        The case ids in the order of the sweep's ``point`` dimension and the merged dataset.
    """
    from rotorlab.sweep import Grid, run_sweep

    chosen = [c for c in CHAPTER4_CASES if cases is None or c[0] in cases]
    grid = Grid.from_points([c[2] for c in chosen])
    res = run_sweep(SWEEP_TARGET, grid, store_dir, base=_full_base(base), workers=workers,
                    progress=progress)
    res.raise_for_failures("The chapter-4 regime cases")
    return [c[0] for c in chosen], res.data


# -- configuration-file front end (used by ``rotorlab rub``) ---------------------------------
_MAP_KEYS = {"speeds_hz", "clearances", "gravity", "crack_depths", "workers", "examples"}


def map_from_config(data: Mapping[str, Any], *, store_dir: str | Path,
                    workers: int | None = None, progress: bool = False) -> RegimeMapResult:
    """Run the regime map described by a parsed TOML table.

    ``data`` has a ``[map]`` table (``speeds_hz``, ``clearances``, optional ``gravity``,
    ``crack_depths``, ``workers``, ``examples``) and optional tables of
    :data:`~rotorlab.diagnosis.sweep_points.DEFAULTS` (``[rotor]``, ``[rub]``, ``[crack]``,
    ``[simulation]``) as the base configuration.

    Raises
    ------
    ConfigError
        Missing ``[map]`` or axes, unknown keys or tables.
    """
    import difflib

    from rotorlab.core.errors import ConfigError, message
    from rotorlab.diagnosis.sweep_points import merge_config

    if not isinstance(data.get("map"), Mapping):
        raise ConfigError(message("The configuration", "a [map] table", sorted(data),
                                  "add [map] with speeds_hz and clearances."))
    mp = data["map"]
    for k in mp:
        if k not in _MAP_KEYS:
            close = difflib.get_close_matches(k, sorted(_MAP_KEYS), n=1)
            raise ConfigError(message(f"The key 'map.{k}'", "a known key", k,
                                      f"did you mean '{close[0]}'?" if close else
                                      f"allowed: {sorted(_MAP_KEYS)}."))
    for k in ("speeds_hz", "clearances"):
        if not isinstance(mp.get(k), list) or not mp[k]:
            raise ConfigError(message(f"The key 'map.{k}'", "a non-empty list", mp.get(k),
                                      "write e.g. speeds_hz = [30, 47, 61]."))
    base = {k: v for k, v in data.items() if k != "map"}
    merge_config(base)  # validates tables and keys early
    return regime_map(mp["speeds_hz"], mp["clearances"], gravity=mp.get("gravity", [False]),
                      crack_depths=mp.get("crack_depths", [0.0]), base=base,
                      store_dir=store_dir,
                      workers=workers if workers is not None else mp.get("workers", 1),
                      progress=progress)


def example_orbits(result: RegimeMapResult, base: Mapping[str, Any] | None = None,
                   max_examples: int = 6) -> list[tuple[dict, Any]]:
    """One classified orbit (:class:`~rotorlab.diagnosis.regimes.RegimeResult`) per distinct
    regime of a map (the first grid point showing it), re-simulated from its configuration."""
    from rotorlab.diagnosis.regimes import RegimeClassifier
    from rotorlab.diagnosis.sweep_points import merge_config, simulate_steady

    da = result.data["label"]
    si = {d: _coord_si(da, d, u) for d, u in (("simulation.speed_hz", "Hz"),
                                              ("rub.clearance", "m"))}
    seen: dict[str, dict] = {}
    for idx in np.ndindex(da.shape):
        lab = str(da.values[idx])
        if lab in seen or lab not in REGIMES:
            continue
        seen[lab] = {d: (si[d][i] if d in si else da[d].values[i]).item()
                     for d, i in zip(da.dims, idx, strict=True)}
        if len(seen) >= max_examples:
            break
    out = []
    for point in seen.values():
        cfg = merge_config(base)
        cfg["simulation"]["speed_hz"] = float(point["simulation.speed_hz"])
        cfg["rub"]["clearance"] = float(point["rub.clearance"])
        cfg["rotor"]["gravity"] = bool(point["rotor.gravity"])
        cfg["crack"]["depth_ratio"] = float(point["crack.depth_ratio"])
        t, x, y, _, rub = simulate_steady(cfg)
        res = RegimeClassifier().classify(t, x, y, cfg["simulation"]["speed_hz"],
                                          rub.clearance if rub is not None else None)
        out.append((point, res))
    return out
