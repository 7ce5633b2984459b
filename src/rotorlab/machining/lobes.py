"""Stability lobes of a :class:`~rotorlab.machining.spec.LobesSpec`, optionally swept.

:func:`compute_lobes` builds the process model, hands it to the stability engine
(:func:`rotorlab.stability.lobes.lobes`, root-finding on the depth per speed) for every value of
the optional sweep parameter, and gathers the boundaries in a :class:`MachiningLobes` result
with dimensions ``(sweep, speed_rpm)``. Sweeps go through the sweep engine
(:func:`rotorlab.sweep.run_sweep`) when a store directory is given, else run in-process.

:func:`absolute_critical_depth` is the speed-independent lower envelope of the lobes of a
constant-coefficient (turning, stationary boring) model: the exact Tlusty-Tobias limit
``b_lim = min_omega -1 / (2 Re Lambda(omega))`` over the eigenvalues ``Lambda`` of the oriented
transfer matrix ``H Phi(i omega)`` (Tlusty & Polacek 1963; Altintas & Budak 1995 for the
eigenvalue form).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from rotorlab.core.errors import ParameterError, message
from rotorlab.core.result import Result, jsonable
from rotorlab.machining.spec import LobesSpec
from rotorlab.stability.frf_lobes import lobes_from_eigenvalues

__all__ = ["ENGINE_METHODS", "absolute_critical_depth", "frequency_domain_lobes", "compute_lobes",
           "MachiningLobes", "lobes_for_process", "sweep_point", "zoa_lobes", "build_process_model",
           "stable_intervals"]

#: Spec method name -> stability engine method name.
ENGINE_METHODS = {"semi0": "sd0", "semi1": "sd1", "full": "fd1", "spectral": "spectral",
                  "collocation": "collocation", "tlusty": "tlusty", "zoa": "zoa"}


def absolute_critical_depth(model, freq_hz=None) -> dict:
    """Exact speed-independent minimum of the lobes of a constant-``H`` single-delay model.

    Parameters
    ----------
    model : rotorlab.stability.RegenerativeModel
        A model whose ``H`` does not depend on time (``period_fn is None``), one cutting edge.
    freq_hz : ndarray, optional
        Chatter-frequency grid (Hz); default 20000 points around the structure's modes.

    Returns
    -------
    dict
        ``depth_m`` (the minimum critical depth, m) and ``frequency_hz`` (chatter frequency
        at the minimum, Hz).

    Raises
    ------
    ParameterError
        If the model is time-periodic.

    Examples
    --------
    >>> from rotorlab.stability import ModalStructure, RegenerativeModel
    >>> s = ModalStructure.single(1.0, 1e6, 2 * 0.05 * 1e3)  # m 1 kg, k 1e6 N/m, zeta 0.05
    >>> m = RegenerativeModel(s, lambda t, n: np.full((np.size(t), 1, 1, 1), 1e6), lambda n: np.array([60 / n]))
    >>> round(absolute_critical_depth(m)["depth_m"], 4)  # 2 zeta (1 + zeta) k / Kf
    0.105
    """
    if model.period_fn is not None:
        raise ParameterError(message("The model for absolute_critical_depth", "a constant-coefficient model",
                                     model.name, "use the lobes of a periodic model instead."))
    st = model.closed_structure()
    H = np.asarray(model.H_fn(np.zeros(1), 1000.0))[0].sum(axis=0)
    if freq_hz is None:
        ev = np.linalg.eigvals(st.A0)
        fmax = max(np.abs(ev.imag).max() / (2 * np.pi), 1.0)
        freq_hz = np.linspace(fmax * 1e-3, 3.0 * fmax, 20000)
        # refine around each mode
        fm = np.abs(ev.imag[ev.imag > 0]) / (2 * np.pi)
        fine = [f * (1 + np.linspace(-0.3, 0.3, 4001)) for f in fm]
        freq_hz = np.unique(np.concatenate([freq_hz, *fine]))
    Phi = st.frf(freq_hz)  # (k, nd, nd)
    lam = np.linalg.eigvals(H[None] @ Phi)
    re = lam.real
    with np.errstate(divide="ignore"):
        b = np.where(re < 0, -1.0 / (2.0 * re), np.inf)
    k = np.unravel_index(np.argmin(b), b.shape)
    return {"depth_m": float(b[k]), "frequency_hz": float(np.asarray(freq_hz)[k[0]])}


def frequency_domain_lobes(model, speeds_rpm, depth_max: float, n_freq: int = 12000,
                           max_lobes: int = 400) -> dict:
    """Exact Tlusty-Tobias lobes of a constant-``H`` single-delay model on a speed grid.

    For each chatter frequency ``omega`` and eigenvalue ``Lambda`` of ``H Phi(i omega)`` with
    ``Re Lambda < 0`` the boundary is ``b = -1 / (2 Re Lambda)`` at the delays
    ``tau_k = (2 arg(Im Lambda - i Re Lambda) + 2 pi k) / omega`` (from
    ``1 + b (1 - e^{-i omega tau}) Lambda = 0``). Each lobe ``k`` is interpolated onto the
    speed grid and the lowest depth is kept.

    Parameters
    ----------
    model : rotorlab.stability.RegenerativeModel
        Constant-coefficient model with one delay ``60/n``.
    speeds_rpm : ndarray of shape (n_speed,)
        Speeds (rpm).
    depth_max : float
        Depths above this are reported as NaN (m).
    n_freq : int
        Frequency samples around the modes.
    max_lobes : int
        Highest lobe number considered.

    Returns
    -------
    dict
        ``min_depth_m`` and ``chatter_frequency_hz``, ndarrays of shape (n_speed,).
    """
    if model.period_fn is not None:
        raise ParameterError(message("The method 'tlusty'", "used with a constant-coefficient process "
                                     "(turning, stationary boring without bore errors)", model.name,
                                     "choose method = \"spectral\" or \"semi1\"."))
    speeds = np.asarray(speeds_rpm, float)
    st = model.closed_structure()
    H = np.asarray(model.H_fn(np.zeros(1), float(speeds[0])))[0].sum(axis=0)
    ev = np.linalg.eigvals(st.A0)
    fm = np.unique(np.round(np.abs(ev.imag[ev.imag > 0]) / (2 * np.pi), 9))
    f = np.unique(np.concatenate([f0 * (1 + np.linspace(-0.5, 1.0, n_freq // max(fm.size, 1)))
                                  for f0 in fm]))
    f = f[f > 0]
    r = lobes_from_eigenvalues(np.linalg.eigvals(H[None] @ st.frf(f)), f, speeds, depth_max,
                               teeth=1, max_lobes=max_lobes)
    return {"min_depth_m": r["min_depth_m"], "chatter_frequency_hz": r["chatter_frequency_hz"]}


class _Curves:
    """Stand-in of the engine's LobesResult for the frequency-domain methods (one boundary,
    the lowest, a Hopf onset by construction)."""

    def __init__(self, d):
        import xarray as xr

        w = np.asarray(d["min_depth_m"], float)
        fin = np.isfinite(w)
        self.info = d.get("info", {})
        self.data = xr.Dataset({
            "min_depth_m": (("speed_rpm",), w),
            "critical_depth_m": (("speed_rpm", "boundary"), w[:, None]),
            "chatter_frequency_hz": (("speed_rpm", "boundary"),
                                     np.asarray(d["chatter_frequency_hz"], float)[:, None]),
            "boundary_type": (("speed_rpm", "boundary"), np.where(fin, 1, 0).astype(np.int8)[:, None]),
            "direction": (("speed_rpm", "boundary"), np.where(fin, 1, 0).astype(np.int8)[:, None]),
            "error_estimate": (("speed_rpm", "boundary"), np.where(fin, 1e-4, np.nan)[:, None]),
            "within_tolerance": (("speed_rpm", "boundary"), fin.astype(np.int8)[:, None]),
        })


def zoa_lobes(model, speeds_rpm, depth_max: float, n_freq: int = 12000) -> dict:
    """Zeroth-order (period-averaged ``H``) frequency-domain lobes of any uniform-pitch model.

    Exact for constant coefficients (turning, boring); for milling the average-tooth-angle
    approximation of Altintas & Budak (1995), see :mod:`rotorlab.stability.frf_lobes`.
    """
    from rotorlab.stability.frf_lobes import average_directional_matrix, lobes_from_frf

    speeds = np.asarray(speeds_rpm, float)
    st = model.closed_structure()
    ev = np.linalg.eigvals(st.A0)
    fm = np.unique(np.round(np.abs(ev.imag[ev.imag > 0]) / (2 * np.pi), 9))
    f = np.unique(np.concatenate([f0 * (1 + np.linspace(-0.5, 1.0, n_freq // max(fm.size, 1)))
                                  for f0 in fm]))
    f = f[f > 0]
    n0 = float(speeds[0])
    teeth = int(round(60.0 / (n0 * float(np.max(model.delays_fn(n0))))))
    return lobes_from_frf(average_directional_matrix(model), f, st.frf(f), speeds, depth_max,
                          teeth=max(teeth, 1))


def _is_structure_process(process) -> bool:
    from rotorlab.machining.spec import FrfProcessSpec, ModalProcessSpec

    return isinstance(process, (FrfProcessSpec, ModalProcessSpec))


def build_process_model(process, base_dir=None):
    """``(RegenerativeModel, info)`` of any process spec (thesis processes, modal, FRF fit)."""
    if _is_structure_process(process):
        from rotorlab.machining.structure_process import structure_model

        return structure_model(process, base_dir)
    from rotorlab.machining import build_model

    return build_model(process), {}


def lobes_for_process(process, speeds_rpm, depth_max: float, method: str, resolution,
                      tol: float = 0.005, base_dir=None):
    """Lobes of one process spec: the engine's LobesResult (or its curves for "tlusty"/"zoa").

    ``method = "tlusty"`` uses :func:`frequency_domain_lobes` (exact, constant-coefficient
    models only), ``"zoa"`` the zeroth-order frequency-domain solution (measured FRF for a
    ``frf`` process with ``model = "direct"``); the other methods go to
    :func:`rotorlab.stability.lobes.lobes` with the error tolerance ``tol`` (-). The result
    carries ``info`` (e.g. the modal fit report of an FRF process).
    """
    em = ENGINE_METHODS[method]
    if em in ("tlusty", "zoa") and _is_structure_process(process) and (
            getattr(process, "model", "") == "direct" or em == "zoa"):
        from rotorlab.machining.structure_process import direct_frf_lobes

        info = {}
        if getattr(process, "model", "direct") == "fit":
            from rotorlab.machining.structure_process import structure_model

            model, info = structure_model(process, base_dir)
            c = _Curves(zoa_lobes(model, speeds_rpm, depth_max))
            c.info = info
            return c
        return _Curves(direct_frf_lobes(process, speeds_rpm, depth_max, base_dir))
    model, info = build_process_model(process, base_dir)
    if em == "tlusty":
        c = _Curves(frequency_domain_lobes(model, speeds_rpm, depth_max))
    elif em == "zoa":
        c = _Curves(zoa_lobes(model, speeds_rpm, depth_max))
    else:
        from rotorlab.stability import lobes as engine

        c = engine.lobes(model, np.asarray(speeds_rpm, float), depth_max, method=em,
                         order=resolution, tol=tol)
    c.info = info
    return c


def sweep_point(config: dict[str, Any]) -> dict[str, Any]:
    """Sweep-engine entry: one lobe diagram for ``config``.

    ``config = {"lobes": <LobesSpec dict without sweep>, "speeds_rpm": [...]}``; the sweep
    engine sets the swept process field at ``lobes.process.<field>``. Returns the arrays
    ``min_depth_m``, ``chatter_frequency_hz``, ``boundary_type`` and ``error_estimate`` of
    the first boundary, shape ``(n_speeds,)``.
    """
    spec = LobesSpec.from_dict(dict(config["lobes"]))
    speeds = np.asarray(config["speeds_rpm"], float)
    res = lobes_for_process(spec.process, speeds, spec.depth_max, spec.method, spec.resolution,
                            spec.tolerance, config.get("base_dir"))
    c = _curves(res, speeds.size)
    return {k: c[k] for k in ("min_depth_m", "chatter_frequency_hz", "boundary_type", "error_estimate")}


#: boundaries kept per speed in a MachiningLobes result (islands and re-entry)
MAX_BOUNDARIES = 8


def _curves(res, n: int) -> dict[str, np.ndarray]:
    """First-boundary curves and all boundaries (padded to :data:`MAX_BOUNDARIES`)."""
    d = res.data
    depth = np.asarray(d["min_depth_m"].values, float).reshape(n)
    out = {"min_depth_m": depth}
    names = {"critical_depth_m": ("depth", np.nan), "chatter_frequency_hz": ("frequency", np.nan),
             "boundary_type": ("type", 0), "direction": ("direction", 0),
             "error_estimate": ("error", np.nan), "within_tolerance": ("ok", 0)}
    for var, (key, fill) in names.items():
        a = np.full((n, MAX_BOUNDARIES), fill, float)
        if var in d:
            v = np.asarray(d[var].values, float).reshape(n, -1)[:, :MAX_BOUNDARIES]
            a[:, :v.shape[1]] = v
        out["all_" + key] = a
    # first boundary where it is an onset (the engine's min_depth_m), its type and error
    first = np.where(np.isfinite(depth), 0, -1)
    out["chatter_frequency_hz"] = np.where(first >= 0, out["all_frequency"][:, 0], np.nan)
    out["boundary_type"] = np.where(first >= 0, out["all_type"][:, 0], 0.0)
    out["error_estimate"] = np.where(first >= 0, out["all_error"][:, 0], np.nan)
    return out


def compute_lobes(spec: LobesSpec, store_dir=None, workers: int = 1, base_dir=None) -> MachiningLobes:
    """Compute the lobes of ``spec`` for each sweep value (one diagram if no sweep).

    Parameters
    ----------
    spec : LobesSpec
        What to compute.
    store_dir : str or Path, optional
        With a sweep: directory of the sweep engine's resumable store
        (:func:`rotorlab.sweep.run_sweep`); without it the sweep runs in this process.
    workers : int
        Worker processes for the sweep engine (1: in this process).
    base_dir : str or Path, optional
        Folder against which a relative FRF file path is resolved (the config's folder).

    Returns
    -------
    MachiningLobes
    """
    import xarray as xr

    speeds = spec.speeds()
    if spec.sweep is None:
        name, values, procs = "", [0.0], [spec.process]
    else:
        name = spec.sweep.parameter
        procs = [spec.process.replace(**{name: v}) for v in spec.sweep.values]
        values = [float(getattr(p, name)) for p in procs]
    if ENGINE_METHODS[spec.method] not in ("tlusty", "zoa"):  # the cost of every diagram, checked first
        from rotorlab.stability.lobes import estimate_cost

        estimate_cost(build_process_model(spec.process, base_dir)[0], len(procs) * speeds.size * 28,
                      ENGINE_METHODS[spec.method], spec.resolution,
                      f"The stability lobes ({len(procs)} diagram(s) of {speeds.size} speeds)")
    nv, ns, nb = len(procs), speeds.size, MAX_BOUNDARIES
    arrays = {"depth": np.full((nv, ns, nb), np.nan), "frequency": np.full((nv, ns, nb), np.nan),
              "type": np.zeros((nv, ns, nb)), "direction": np.zeros((nv, ns, nb)),
              "error": np.full((nv, ns, nb), np.nan), "ok": np.zeros((nv, ns, nb))}
    depth = np.full((nv, ns), np.nan)
    freq = np.full_like(depth, np.nan)
    info: dict = {}
    engine_used = "in-process"
    if store_dir is not None and len(procs) > 1:
        from rotorlab.sweep import Grid, run_sweep

        base = {"lobes": spec.replace(sweep=None).to_dict(), "speeds_rpm": speeds.tolist()}
        if base_dir is not None:
            base["base_dir"] = str(base_dir)
        key = f"lobes.process.{name}"
        res = run_sweep("rotorlab.machining.lobes:sweep_point", Grid({key: values}), store_dir,
                        base=base, workers=workers, progress=False)
        ds = res.raise_for_failures("The lobe sweep", "fix the process parameters of the "
                                    "failing value.").data
        order = [int(np.argmin(np.abs(ds[key].values - v))) for v in values]
        depth = np.asarray(ds["min_depth_m"].values, float)[order]
        freq = np.asarray(ds["chatter_frequency_hz"].values, float)[order]
        arrays["depth"][:, :, 0] = depth
        arrays["frequency"][:, :, 0] = freq
        if "boundary_type" in ds:
            arrays["type"][:, :, 0] = np.asarray(ds["boundary_type"].values, float)[order]
            arrays["error"][:, :, 0] = np.asarray(ds["error_estimate"].values, float)[order]
        fin = np.isfinite(depth)
        arrays["direction"][:, :, 0] = fin
        arrays["ok"][:, :, 0] = fin & (np.nan_to_num(arrays["error"][:, :, 0], nan=np.inf) <= spec.tolerance)
        engine_used = "rotorlab.sweep"
    else:
        for i, proc in enumerate(procs):
            r = lobes_for_process(proc, speeds, spec.depth_max, spec.method, spec.resolution,
                                  spec.tolerance, base_dir)
            info = getattr(r, "info", {}) or info
            c = _curves(r, ns)
            depth[i], freq[i] = c["min_depth_m"], c["chatter_frequency_hz"]
            for k in arrays:
                arrays[k][i] = c["all_" + k]
    used = int(np.max(np.nonzero(np.isfinite(arrays["depth"]).any(axis=(0, 1)))[0], initial=0)) + 1
    dims3 = ("sweep", "speed_rpm", "boundary")
    ds = xr.Dataset(
        {"critical_depth_m": (("sweep", "speed_rpm"), depth),
         "chatter_frequency_hz": (("sweep", "speed_rpm"), freq),
         "boundary_depth_m": (dims3, arrays["depth"][:, :, :used]),
         "boundary_type": (dims3, arrays["type"][:, :, :used].astype(np.int8)),
         "boundary_direction": (dims3, arrays["direction"][:, :, :used].astype(np.int8)),
         "boundary_frequency_hz": (dims3, arrays["frequency"][:, :, :used]),
         "boundary_error": (dims3, arrays["error"][:, :, :used]),
         "boundary_within_tolerance": (dims3, arrays["ok"][:, :, :used].astype(np.int8))},
        coords={"sweep": np.asarray(values, float), "speed_rpm": speeds, "boundary": np.arange(used)},
        attrs={"sweep_parameter": name, "method": spec.method,
               "resolution": -1 if spec.resolution is None else spec.resolution,
               "tolerance": spec.tolerance, "depth_max_m": spec.depth_max,
               "pocket_depth_m": np.nan if spec.pocket_depth is None else spec.pocket_depth,
               "process": spec.process.process, "sweep_engine": engine_used},
    )
    out = MachiningLobes(ds, spec)
    out.info = info
    return out


#: boundary type codes (as :data:`rotorlab.stability.lobes.BOUNDARY_TYPES`)
TYPE_NAMES = {0: "none", 1: "hopf", 2: "period doubling", 3: "fold"}


def stable_intervals(speeds, stable) -> list[list[float]]:
    """Runs of consecutive stable speeds as ``[first, last]`` intervals (rpm)."""
    out = []
    start = None
    for k, ok in enumerate(stable):
        if ok and start is None:
            start = k
        if start is not None and (not ok or k == len(stable) - 1):
            end = k if ok else k - 1
            out.append([float(speeds[start]), float(speeds[end])])
            start = None
    return out


class MachiningLobes(Result):
    """Lobe diagrams of a machining process: ``critical_depth_m (sweep, speed_rpm)``.

    ``critical_depth_m`` is the lowest depth (m) at which the process loses stability at each
    speed (NaN: stable up to ``depth_max``), ``chatter_frequency_hz`` the frequency at that
    boundary. Every boundary in the depth range (islands, re-entry) is in
    ``boundary_depth_m (sweep, speed_rpm, boundary)`` with ``boundary_type`` (1 Hopf, 2 period
    doubling, 3 fold), ``boundary_direction`` (+1 chatter above, -1 stable above),
    ``boundary_frequency_hz``, ``boundary_error`` (relative a-posteriori estimate) and
    ``boundary_within_tolerance``.
    """

    def stable_mask(self, depths_m, i: int = 0) -> np.ndarray:
        """Stability (speed_rpm x depths_m) of sweep value ``i`` implied by all boundaries."""
        d = self.data
        depths = np.asarray(depths_m, float)
        w = d["boundary_depth_m"].values[i]
        direc = d["boundary_direction"].values[i]
        st = np.ones((w.shape[0], depths.size), bool)
        for k in range(w.shape[0]):
            o = np.argsort(np.where(np.isfinite(w[k]), w[k], np.inf))
            for b in o:
                if np.isfinite(w[k, b]):
                    st[k, depths >= w[k, b]] = direc[k, b] < 0
        return st

    def stable_pockets(self, depth_m: float, i: int = 0) -> list[list[float]]:
        """Speed intervals ``[first, last]`` (rpm, grid speeds) stable at ``depth_m`` (m)."""
        st = self.stable_mask([float(depth_m)], i)[:, 0]
        return stable_intervals(self.data["speed_rpm"].values, st)

    def boundary_rows(self) -> list[dict[str, Any]]:
        """One row per boundary: sweep value, speed, depth, type, direction, frequency, error."""
        d = self.data
        w = d["boundary_depth_m"].values
        rows = []
        for i, v in enumerate(d["sweep"].values):
            for k, n in enumerate(d["speed_rpm"].values):
                for b in range(w.shape[2]):
                    if not np.isfinite(w[i, k, b]):
                        continue
                    rows.append({
                        "sweep_value": float(v), "speed_rpm": float(n), "boundary": b,
                        "depth_m": float(w[i, k, b]),
                        "type": TYPE_NAMES[int(d["boundary_type"].values[i, k, b])],
                        "direction": "chatter above" if d["boundary_direction"].values[i, k, b] > 0
                        else "stable above",
                        "chatter_frequency_hz": float(d["boundary_frequency_hz"].values[i, k, b]),
                        "error_estimate": float(d["boundary_error"].values[i, k, b]),
                        "within_tolerance": bool(d["boundary_within_tolerance"].values[i, k, b])})
        return rows

    def to_csv(self, path) -> Path:
        """Write :meth:`boundary_rows` as CSV (SI units in the header)."""
        import csv

        p = Path(path)
        cols = ["sweep_value", "speed_rpm", "boundary", "depth_m", "type", "direction",
                "chatter_frequency_hz", "error_estimate", "within_tolerance"]
        head = ["sweep_value", "speed [rpm]", "boundary", "depth [m]", "type", "direction",
                "chatter_frequency [Hz]", "error_estimate [-]", "within_tolerance"]
        with p.open("w", newline="") as fh:
            wr = csv.writer(fh)
            wr.writerow(head)
            for r in self.boundary_rows():
                wr.writerow([r[c] for c in cols])
        return p

    def summary(self) -> dict[str, Any]:
        """Minimum critical depth overall and per sweep value, every boundary, error, pockets."""
        d = self.data["critical_depth_m"].values
        sp = self.data["speed_rpm"].values
        a = self.data.attrs
        out: dict[str, Any] = {"kind": "MachiningLobes", "process": a.get("process"),
                               "method": a.get("method"), "tolerance": a.get("tolerance")}
        per = []
        pocket = a.get("pocket_depth_m")
        pocket = None if pocket is None or not np.isfinite(pocket) else float(pocket)
        for i, v in enumerate(self.data["sweep"].values):
            row = d[i]
            entry: dict[str, Any] = {"value": v}
            if np.all(np.isnan(row)):
                entry.update({"min_depth_m": None, "speed_at_min_rpm": None})
            else:
                j = int(np.nanargmin(row))
                entry.update({"min_depth_m": row[j], "speed_at_min_rpm": sp[j],
                              "max_depth_m": float(np.nanmax(row))})
            if pocket is not None:
                entry["stable_pockets_rpm"] = self.stable_pockets(pocket, i)
            per.append(entry)
        out["sweep_parameter"] = a.get("sweep_parameter") or None
        out["per_value"] = per
        finite = [p["min_depth_m"] for p in per if p["min_depth_m"] is not None]
        out["min_critical_depth_m"] = min(finite) if finite else None
        w = self.data["boundary_depth_m"].values
        fin = np.isfinite(w)
        err = self.data["boundary_error"].values[fin]
        t = self.data["boundary_type"].values[fin]
        out["boundaries"] = {
            "n": int(fin.sum()),
            "n_hopf": int((t == 1).sum()), "n_period_doubling": int((t == 2).sum()),
            "n_fold": int((t == 3).sum()),
            "max_error_estimate": float(np.nanmax(err)) if np.isfinite(err).any() else None,
            "median_error_estimate": float(np.nanmedian(err)) if np.isfinite(err).any() else None,
            "n_outside_tolerance": int((self.data["boundary_within_tolerance"].values[fin] == 0).sum()),
            "note": "boundaries outside the tolerance are moved to the safe side by their estimate",
            "list": self.boundary_rows(),
        }
        if pocket is not None:
            out["pocket_depth_m"] = pocket
            out["stable_pockets_rpm"] = per[0]["stable_pockets_rpm"]
        fit = getattr(self, "info", {}).get("fit") if hasattr(self, "info") else None
        if fit:
            out["modal_fit"] = fit
        return jsonable(out)

    def plot(self, ax=None):
        """Lobe diagram(s): critical depth (mm) versus speed (rpm); markers give the boundary type."""
        import matplotlib.pyplot as plt

        if ax is None:
            _, ax = plt.subplots(figsize=(7, 4))
        name = self.data.attrs.get("sweep_parameter") or ""
        sp = self.data["speed_rpm"].values
        nv = self.data.sizes["sweep"]
        if nv == 1:
            depths = np.linspace(0, float(self.data.attrs.get("depth_max_m", np.nanmax(
                self.data["boundary_depth_m"].values, initial=1e-3))), 300)
            st = self.stable_mask(depths)
            if sp.size > 1:
                ax.contourf(sp, depths * 1e3, st.T.astype(float), levels=[0.5, 1.5], colors=["#cfe8cf"])
        for i, v in enumerate(self.data["sweep"].values):
            label = f"{name} = {v:g}" if name else None
            ax.plot(sp, 1e3 * self.data["critical_depth_m"].values[i], lw=1.0, label=label)
        markers = {1: ("o", "tab:blue"), 2: ("s", "tab:red"), 3: ("^", "tab:green")}
        w = self.data["boundary_depth_m"].values
        t = self.data["boundary_type"].values
        for code, (mk, c) in markers.items():
            m = (t == code) & np.isfinite(w)
            if m.any():
                _, kk, _ = np.nonzero(m)
                ax.plot(sp[kk], 1e3 * w[m], mk, ms=2.5, color=c, ls="none", label=TYPE_NAMES[code])
        bad = np.isfinite(w) & (self.data["boundary_within_tolerance"].values == 0)
        if bad.any():
            _, kk, _ = np.nonzero(bad)
            ax.plot(sp[kk], 1e3 * w[bad], "x", ms=4, color="k", ls="none", label="outside tolerance (safe side)")
        ax.set_xlabel("spindle speed (rpm)")
        ax.set_ylabel("critical depth of cut (mm)")
        ax.set_title(f"{self.data.attrs.get('process', '')} stability lobes "
                     f"({self.data.attrs.get('method', '')})")
        ax.legend(fontsize=7, markerscale=2)
        ax.grid(alpha=0.3)
        return ax
