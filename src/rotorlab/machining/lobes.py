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

from typing import Any

import numpy as np

from rotorlab.core.errors import ParameterError, message
from rotorlab.core.result import Result, jsonable
from rotorlab.machining.spec import LobesSpec

__all__ = ["ENGINE_METHODS", "absolute_critical_depth", "frequency_domain_lobes", "compute_lobes",
           "MachiningLobes", "lobes_for_process", "sweep_point"]

#: Spec method name -> stability engine method name.
ENGINE_METHODS = {"semi0": "sd0", "semi1": "sd1", "full": "fd1", "spectral": "spectral",
                  "collocation": "collocation", "tlusty": "tlusty"}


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
    lam = np.linalg.eigvals(H[None] @ st.frf(f))  # (k, nd)
    # order the branches by real part (most negative first) so that each column is continuous
    lam = np.take_along_axis(lam, np.argsort(lam.real, axis=1), axis=1)
    tol = 1e-9 * np.abs(lam).max()
    lam = np.where(np.abs(lam) > tol, lam, 0.0)  # round-off eigenvalues of a low-rank H
    lam = lam[:, np.any(lam.real < 0, axis=0)]
    tau_max = 60.0 / speeds.min()
    tau_min = 60.0 / speeds.max()
    best = np.full(speeds.size, np.inf)
    freq = np.full(speeds.size, np.nan)
    w = 2 * np.pi * f
    for j in range(lam.shape[1]):
        L = lam[:, j]
        ok = L.real < 0
        if not ok.any():
            continue
        with np.errstate(divide="ignore", invalid="ignore"):
            b = np.where(ok, -1.0 / (2.0 * L.real), np.inf)
        phase = np.mod(2 * np.angle(L.imag - 1j * L.real), 2 * np.pi)
        k_lo = int(max(0, np.floor((tau_min * w.min() - 2 * np.pi) / (2 * np.pi))))
        k_hi = int(min(max_lobes, np.ceil(tau_max * w.max() / (2 * np.pi))))
        # contiguous frequency bands where the eigenvalue can cause chatter
        cut = np.flatnonzero(np.diff(ok.astype(int)) != 0) + 1
        bands = [r for r in np.split(np.arange(f.size), cut) if ok[r[0]] and r.size > 1]
        for k in range(k_lo, k_hi + 1):
            with np.errstate(divide="ignore", invalid="ignore"):
                n_k = 60.0 * w / (phase + 2 * np.pi * k)
            pieces = []
            for band in bands:  # split into monotone pieces
                d = np.sign(np.diff(n_k[band]))
                seg = np.flatnonzero(np.diff(d) != 0) + 1
                pieces.extend(np.split(band, seg))
            for piece in pieces:
                if piece.size < 2:
                    continue
                x, y, fz = n_k[piece], b[piece], f[piece]
                if not np.all(np.isfinite(x)):
                    continue
                if x[0] > x[-1]:
                    x, y, fz = x[::-1], y[::-1], fz[::-1]
                inside = (speeds >= x[0]) & (speeds <= x[-1])
                if not inside.any():
                    continue
                yi = np.interp(speeds[inside], x, y)
                fi = np.interp(speeds[inside], x, fz)
                better = yi < best[inside]
                idx = np.flatnonzero(inside)[better]
                best[idx] = yi[better]
                freq[idx] = fi[better]
    best[~np.isfinite(best) | (best > depth_max)] = np.nan
    return {"min_depth_m": best, "chatter_frequency_hz": freq}


class _Curves:
    """Minimal stand-in of the engine's LobesResult for the frequency-domain method."""

    def __init__(self, d):
        import xarray as xr

        self.data = xr.Dataset({k: (("speed_rpm",), v) for k, v in d.items()})


def lobes_for_process(process, speeds_rpm, depth_max: float, method: str, resolution):
    """Lobes of one process spec; the engine's LobesResult (or its curves for "tlusty").

    ``method = "tlusty"`` uses :func:`frequency_domain_lobes` (exact, constant-coefficient
    models only); the other methods go to :func:`rotorlab.stability.lobes.lobes`.
    """
    from rotorlab.machining import build_model

    model = build_model(process)
    em = ENGINE_METHODS[method]
    if em == "tlusty":
        return _Curves(frequency_domain_lobes(model, speeds_rpm, depth_max))
    from rotorlab.stability import lobes as engine

    return engine.lobes(model, np.asarray(speeds_rpm, float), depth_max, method=em,
                        order=resolution)


def sweep_point(config: dict[str, Any]) -> dict[str, Any]:
    """Sweep-engine entry: one lobe diagram for ``config``.

    ``config = {"lobes": <LobesSpec dict without sweep>, "speeds_rpm": [...]}``; the sweep
    engine sets the swept process field at ``lobes.process.<field>``. Returns the arrays
    ``min_depth_m`` and ``chatter_frequency_hz`` of shape ``(n_speeds,)``.
    """
    spec = LobesSpec.from_dict(dict(config["lobes"]))
    speeds = np.asarray(config["speeds_rpm"], float)
    res = lobes_for_process(spec.process, speeds, spec.depth_max, spec.method, spec.resolution)
    return _curves(res, speeds.size)


def _curves(res, n: int) -> dict[str, np.ndarray]:
    d = res.data
    depth = np.asarray(d["min_depth_m"].values, float).reshape(n)
    freq = np.full(n, np.nan)
    if "chatter_frequency_hz" in d:
        cf = np.asarray(d["chatter_frequency_hz"].values, float)
        freq = (cf[:, 0] if cf.ndim == 2 else cf).reshape(n)
    return {"min_depth_m": depth, "chatter_frequency_hz": freq}


def compute_lobes(spec: LobesSpec, store_dir=None, workers: int = 1) -> MachiningLobes:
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

    Returns
    -------
    MachiningLobes
    """
    import xarray as xr

    speeds = np.linspace(spec.speed_min_rpm, spec.speed_max_rpm, spec.n_speeds)
    if spec.sweep is None:
        name, values, procs = "", [0.0], [spec.process]
    else:
        name = spec.sweep.parameter
        procs = [spec.process.replace(**{name: v}) for v in spec.sweep.values]
        values = [float(getattr(p, name)) for p in procs]
    if ENGINE_METHODS[spec.method] != "tlusty":  # the cost of every diagram, checked first
        from rotorlab.machining import build_model
        from rotorlab.stability.lobes import estimate_cost

        estimate_cost(build_model(spec.process), len(procs) * speeds.size * 20,
                      ENGINE_METHODS[spec.method], spec.resolution,
                      f"The stability lobes ({len(procs)} diagram(s) of {speeds.size} speeds)")
    depth = np.full((len(procs), speeds.size), np.nan)
    freq = np.full_like(depth, np.nan)
    engine_used = "in-process"
    if store_dir is not None and len(procs) > 1:
        from rotorlab.sweep import Grid, run_sweep

        base = {"lobes": spec.replace(sweep=None).to_dict(), "speeds_rpm": speeds.tolist()}
        key = f"lobes.process.{name}"
        res = run_sweep("rotorlab.machining.lobes:sweep_point", Grid({key: values}), store_dir,
                        base=base, workers=workers, progress=False)
        ds = res.raise_for_failures("The lobe sweep", "fix the process parameters of the "
                                    "failing value.").data
        order = [int(np.argmin(np.abs(ds[key].values - v))) for v in values]
        depth = np.asarray(ds["min_depth_m"].values, float)[order]
        freq = np.asarray(ds["chatter_frequency_hz"].values, float)[order]
        engine_used = "rotorlab.sweep"
    else:
        for i, proc in enumerate(procs):
            c = _curves(lobes_for_process(proc, speeds, spec.depth_max, spec.method, spec.resolution),
                        speeds.size)
            depth[i], freq[i] = c["min_depth_m"], c["chatter_frequency_hz"]
    ds = xr.Dataset(
        {"critical_depth_m": (("sweep", "speed_rpm"), depth),
         "chatter_frequency_hz": (("sweep", "speed_rpm"), freq)},
        coords={"sweep": np.asarray(values, float), "speed_rpm": speeds},
        attrs={"sweep_parameter": name, "method": spec.method, "resolution": spec.resolution,
               "process": spec.process.process, "sweep_engine": engine_used},
    )
    return MachiningLobes(ds, spec)


class MachiningLobes(Result):
    """Lobe diagrams of a machining process: ``critical_depth_m (sweep, speed_rpm)``.

    ``critical_depth_m`` is the lowest depth (m) at which the process loses stability at each
    speed (NaN: stable up to ``depth_max``), ``chatter_frequency_hz`` the frequency at the
    boundary.
    """

    def summary(self) -> dict[str, Any]:
        """Minimum critical depth overall and per sweep value, with the speed where it occurs."""
        d = self.data["critical_depth_m"].values
        sp = self.data["speed_rpm"].values
        out: dict[str, Any] = {"kind": "MachiningLobes", "process": self.data.attrs.get("process"),
                               "method": self.data.attrs.get("method")}
        per = []
        for i, v in enumerate(self.data["sweep"].values):
            row = d[i]
            if np.all(np.isnan(row)):
                per.append({"value": v, "min_depth_m": None, "speed_at_min_rpm": None})
                continue
            j = int(np.nanargmin(row))
            per.append({"value": v, "min_depth_m": row[j], "speed_at_min_rpm": sp[j],
                        "max_depth_m": float(np.nanmax(row))})
        out["sweep_parameter"] = self.data.attrs.get("sweep_parameter") or None
        out["per_value"] = per
        finite = [p["min_depth_m"] for p in per if p["min_depth_m"] is not None]
        out["min_critical_depth_m"] = min(finite) if finite else None
        return jsonable(out)

    def plot(self, ax=None):
        """Lobe diagram(s): critical depth (mm) versus speed (rpm), one line per sweep value."""
        import matplotlib.pyplot as plt

        if ax is None:
            _, ax = plt.subplots(figsize=(7, 4))
        name = self.data.attrs.get("sweep_parameter") or ""
        for i, v in enumerate(self.data["sweep"].values):
            label = f"{name} = {v:g}" if name else None
            ax.plot(self.data["speed_rpm"].values, 1e3 * self.data["critical_depth_m"].values[i],
                    lw=1.2, label=label)
        ax.set_xlabel("spindle speed (rpm)")
        ax.set_ylabel("critical depth of cut (mm)")
        ax.set_title(f"{self.data.attrs.get('process', '')} stability lobes "
                     f"({self.data.attrs.get('method', '')})")
        if name:
            ax.legend(fontsize=7)
        ax.grid(alpha=0.3)
        return ax
