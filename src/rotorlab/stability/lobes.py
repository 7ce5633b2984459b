"""Stability lobe diagrams: critical depth of cut versus spindle speed.

For each spindle speed the stability boundaries along the depth ``w`` are the roots of
``log rho(w) = 0`` (``rho`` = spectral radius of the monodromy, i.e. the largest
characteristic multiplier modulus). They are bracketed by a scan on ``[0, depth_max]`` and
refined by the Illinois (modified regula falsi) method; all speeds are processed in lock-step
so that every scan/refinement step is one batched linear-algebra call.

With ``method="spectral"`` and a :class:`RegenerativeModel` whose delay is the period (uniform
pitch milling, turning, boring) a fast path is used: the collocation system of
:mod:`rotorlab.stability.spectral` is affine in the depth, ``G(w) = G0 + w G1``,
``F(w) = F0 + w F1``; ``G0, G1, F0, F1`` are built once per speed and each evaluation costs one
batched solve and one batched eigenvalue call of a small matrix (the tool-out-of-cut part of
the period is one exact exponential and carries no history). Other methods (``"sd0"``,
``"sd1"``, ``"fd1"``, and ``"spectral"`` on other systems) evaluate the monodromy point by
point.

Bifurcation at a boundary (thesis section 9.5): the critical multiplier ``mu`` is a complex
pair (secondary Hopf), real near -1 (period doubling, flip) or real near +1 (fold). Chatter
frequencies: Hopf ``f = +-arg(mu)/(2 pi T) + k/T`` (eq 9.20); period doubling
``f = (1/2 + k)/T`` (eq 9.21), ``T`` the principal period (tooth passing period in milling).
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
import xarray as xr
from scipy.linalg import expm

from rotorlab.core.errors import ConfigError, ConvergenceError, ParameterError, message
from rotorlab.core.result import Result, jsonable
from rotorlab.core.threads import single_threaded
from rotorlab.stability import adaptive as _ad
from rotorlab.stability import fulldiscretization as _fd
from rotorlab.stability import semidiscretization as _sd
from rotorlab.stability import spectral as _sp
from rotorlab.stability.system import DelaySystem, RegenerativeModel

__all__ = ["LobesResult", "StabilityMapResult", "lobes", "multipliers", "stability_map",
           "sweep_metrics", "METHODS", "BOUNDARY_TYPES"]

#: method name -> default order (steps per period m, or collocation intervals p per piece)
METHODS = {"spectral": None, "sd0": 40, "sd1": 40, "fd1": 40, "exact": None}
#: codes of ``boundary_type``
BOUNDARY_TYPES = {0: "none", 1: "hopf", 2: "period doubling", 3: "fold"}


def _check_method(method: str):
    if method not in METHODS:
        import difflib

        close = difflib.get_close_matches(str(method), METHODS, n=1)
        hint = f"did you mean '{close[0]}'?" if close else f"choose one of {sorted(METHODS)}."
        raise ParameterError(message("The lobes 'method'", f"one of {sorted(METHODS)}", method, hint))


def _auto_p(length: float, fmax_hz: float, p_min: int = 6) -> int:
    """Collocation intervals for a piece of ``length`` (s): 6 per vibration cycle + 4, >= 6.

    Chosen from the convergence study of the 2-DOF milling benchmark (``benchmarks/
    bench_lobes.py``; 5 % immersion: p = 8 gives < 1 %, p = 10 < 0.05 % over the whole lobe
    curve, against p = 24) and the Tlusty-Tobias tests (< 1e-6 for long delays).
    """
    return int(max(p_min, np.ceil(6.0 * length * fmax_hz) + 4))


def _auto_p_controlled(length: float, fmax_hz: float, p_min: int = 4) -> int:
    """Starting order under error control: as :func:`_auto_p` up to 2 vibration cycles per
    piece, then 4 per cycle + 8 (long delays of turning/boring; the second resolution checks
    it: measured on the rotating-bar boring config, estimates stay below 1e-4)."""
    c = length * fmax_hz
    if c <= 2.0:
        return _auto_p(length, fmax_hz, p_min)
    return int(np.ceil(4.0 * c) + 8)


def _oscillation_frequency_hz(A: np.ndarray) -> float:
    """Highest oscillation frequency (Hz) of ``x' = A x``: ``max |Im lambda| / (2 pi)``.

    The collocation order is chosen to resolve oscillations; real (overdamped) eigenvalues,
    such as the fast poles of a band-pass filter or of an Oustaloup block, need no nodes
    (Chebyshev-Lobatto collocation damps them; measured on the boring bar with a PD^0.5
    controller: the dominant multiplier agrees to 1e-9 between p = 90 and p = 140 although
    the fastest pole, 8 kHz, is far from resolved). Sizing ``p`` on ``|lambda|`` instead asked
    for p ~ 9000 and 115 GiB there.
    """
    return float(np.abs(np.linalg.eigvals(A).imag).max()) / (2 * np.pi)


def _system_multipliers(system: DelaySystem, method: str, order, dominant_only: bool = False) -> np.ndarray:
    if method == "exact":
        raise ParameterError(message("method='exact'", "used by lobes() only", "a multiplier request",
                                     "use method='spectral' for multipliers and stability maps."))
    if method == "spectral":
        if order is None:
            fmax = _oscillation_frequency_hz(system.A(np.zeros(1))[0])
            edges = system.breakpoints if system.period is not None else [0, system.delays.max()]
            order = _auto_p(float(np.diff(edges).max()), fmax)
        if dominant_only and (system.period is not None or system.n_delay == 1):
            return _sp.dominant_multipliers(system, int(order), k=4)
        return _sp.multipliers(system, int(order))
    m = METHODS[method] if order is None else int(order)
    if method == "sd0":
        return _sd.multipliers(system, m, order=0)
    if method == "sd1":
        return _sd.multipliers(system, m, order=1)
    return _fd.multipliers(system, m)


def multipliers(model, speed_rpm: float | None = None, depth_m: float | None = None,
                method: str = "spectral", order: int | None = None) -> np.ndarray:
    """The multiplier spectrum at one point, sorted by decreasing modulus.

    Parameters
    ----------
    model : RegenerativeModel or DelaySystem
        The model (then ``speed_rpm`` and ``depth_m`` are required) or a ready system.
    speed_rpm : float, optional
        Spindle speed (rpm).
    depth_m : float, optional
        Depth (width) of cut (m).
    method : {"spectral", "sd0", "sd1", "fd1"}
        Discretisation.
    order : int, optional
        ``p`` (spectral, per active piece; automatic by default) or ``m`` (steps per period).

    Returns
    -------
    ndarray of complex
        Multipliers; for an autonomous system ``exp(lambda tau_max)``.

    Examples
    --------
    >>> from rotorlab.stability.benchmark_models import insperger_benchmark
    >>> mu = multipliers(insperger_benchmark(0.05), 10000.0, 1e-3)
    >>> bool(abs(mu[0]) < 1)
    True
    """
    _check_method(method)
    if isinstance(model, RegenerativeModel):
        if speed_rpm is None or depth_m is None:
            raise ParameterError(message("multipliers(model, ...)", "speed_rpm and depth_m",
                                         (speed_rpm, depth_m), "give the point to analyse."))
        system = model.system(speed_rpm, depth_m)
    elif isinstance(model, DelaySystem):
        system = model
    else:
        raise ParameterError(message("'model'", "a RegenerativeModel or DelaySystem",
                                     type(model).__name__, "build one with rotorlab.stability."))
    with single_threaded():
        return _system_multipliers(system, method, order)


# ---------------------------------------------------------------------------------------------
# Evaluators: rho and the critical multiplier for arrays of (speed index, depth)
# ---------------------------------------------------------------------------------------------
class _PointEvaluator:
    """Generic evaluator: one monodromy per (speed, depth)."""

    def __init__(self, model, speeds, method, order):
        self.model, self.speeds, self.method, self.order = model, speeds, method, order
        self.n_eval = 0

    def __call__(self, idx, w):
        rho = np.empty(idx.size)
        mu = np.empty(idx.size, complex)
        for k, (i, wk) in enumerate(zip(idx, w, strict=True)):
            try:
                o = self.order if self.order is None or np.ndim(self.order) == 0 else int(self.order[i])
                m = _system_multipliers(self.model.system(self.speeds[i], wk), self.method, o,
                                        dominant_only=True)
            except np.linalg.LinAlgError as exc:
                raise ConvergenceError(f"{self.method} monodromy failed at {self.speeds[i]:.6g} rpm, "
                                       f"depth {wk:.3g} m ({exc}).") from None
            rho[k], mu[k] = abs(m[0]), m[0]
        self.n_eval += idx.size
        _check_finite(rho)
        return rho, mu


class _CollocationEvaluator:
    """Fast path: affine-in-depth collocation systems, batched over speeds and depths.

    The collocation is written in normalised time ``t / T`` (so that all speeds with the same
    relative breakpoints share one layout and one batched assembly): on a piece the ODE
    becomes ``dx/ds = T A x + T Bd y``; idle pieces keep their exact exponentials.
    """

    def __init__(self, model: RegenerativeModel, speeds, order, chunk: int = 4096,
                 max_bytes: float = 3e8, max_nX: int = 400, cache: dict | None = None,
                 p_min: int = 6):
        s = model.closed_structure()
        cache = {} if cache is None else cache     # speed -> (T, edges, active pieces, auto p)
        s7 = np.linspace(-0.96, 0.96, 7)[None, :]
        self.n_eval = 0
        self.chunk = chunk
        self.chunk_bytes = 6e7          # working memory per batched solve/eig call
        fmax = _oscillation_frequency_hz(s.A0)
        groups: dict = {}
        orders = None if order is None else np.broadcast_to(np.asarray(order, int), speeds.shape)
        self.orders = np.zeros(speeds.size, int)     # the collocation order used per speed
        for i, n_rpm in enumerate(speeds):
            hit = cache.get(float(n_rpm))
            if hit is None:
                T, edges = _period_edges(model, float(n_rpm))
                d_e = np.diff(edges)
                ts = ((edges[:-1] + 0.5 * d_e)[:, None] + (0.5 * d_e)[:, None] * s7).ravel()
                Hs = np.asarray(model.H_fn(ts, float(n_rpm))).reshape(edges.size - 1, -1)
                act = np.any(Hs != 0, axis=1)
                L_act = float(d_e[act].max()) if act.any() else T
                p_auto = _auto_p(L_act, fmax, p_min) if p_min >= 6 else _auto_p_controlled(L_act, fmax, p_min)
                hit = cache[float(n_rpm)] = (T, edges, act, p_auto)
            T, edges, act, p_auto = hit
            p = int(orders[i]) if orders is not None else p_auto
            self.orders[i] = p
            key = (tuple(np.round(edges / T, 12)), tuple(act), p)
            g = groups.setdefault(key, {"idx": [], "T": [], "edges": edges / T, "act": act, "p": p})
            g["idx"].append(i)
            g["T"].append(T)
        n = s.n
        Tall = np.empty(speeds.size)
        for g in groups.values():
            Tall[np.asarray(g["idx"])] = g["T"]
        # long pieces (large nX): batching no longer pays (LAPACK work dominates) and costs
        # memory; those speeds go point-wise (one LU, ARPACK for large monodromies)
        mem = 0.0
        self.point_speeds = np.zeros(speeds.size, bool)
        for key in list(groups):
            g = groups[key]
            nX = n * (g["p"] * int(np.sum(g["act"])) + int(np.sum(~g["act"])))
            N = n + s.n_dir * g["p"] * int(np.sum(g["act"]))
            need = 8.0 * len(g["idx"]) * 2 * (nX * nX + nX * N)
            if nX > max_nX or mem + need > max_bytes:
                self.point_speeds[np.asarray(g["idx"])] = True
                del groups[key]
            else:
                mem += need
        self.point = _PointEvaluator(model, speeds, "spectral", self.orders) if self.point_speeds.any() else None
        self.where = np.full((speeds.size, 2), -1, int)
        self.groups = []
        if model.depth_offset_fn is None:
            # at w = 0 the monodromy is e^{A0 T} (plus zeros): log rho = T max Re eig(A0)
            self.log_rho_at_zero = Tall * np.linalg.eigvals(s.A0).real.max()
        for gid, g in enumerate(groups.values()):
            lay = _sp.CollocationLayout(1.0, np.asarray(g["edges"], float), g["act"], g["p"])
            Ts = np.asarray(g["T"])
            tn = lay.node_times()                                   # normalised node times
            H = np.stack([np.asarray(model.H_fn(tn * T, float(speeds[i])))[:, 0]
                          for i, T in zip(g["idx"], Ts, strict=True)]) if tn.size else \
                np.zeros((Ts.size, 0, s.n_dir, s.n_dir))
            B1 = (s.Bf @ H) * Ts[:, None, None, None]               # (S, k, n, nd)
            A1 = B1 @ s.Cf
            A0n = s.A0 * Ts[:, None, None, None] * np.ones((1, tn.size, 1, 1))
            B0 = np.zeros_like(B1)
            if model.depth_offset_fn is not None and tn.size:      # width w + delta(t)
                dl = np.stack([np.asarray(model.depth_offset_fn(tn * T, float(speeds[i])), float).reshape(-1)
                               for i, T in zip(g["idx"], Ts, strict=True)])[:, :, None, None]
                A0n = A0n - dl * A1
                B0 = dl * B1
            L = lay.idle_lengths()
            if L.size:
                E = expm(s.A0[None, None] * (L[None, :] * Ts[:, None])[:, :, None, None])
            else:
                E = np.zeros((Ts.size, 0, n, n))
            G0, F0 = lay.assemble(A0n, B0, E, n)
            Gt, Ft = lay.assemble(A0n - A1, B0 + B1, E, n)
            self.groups.append({"lay": lay, "G0": G0, "G1": Gt - G0, "F0": F0, "F1": Ft - F0})
            self.where[np.asarray(g["idx"]), 0] = gid
            self.where[np.asarray(g["idx"]), 1] = np.arange(len(g["idx"]))
        self.Cd = s.Cf

    def __call__(self, idx, w):
        rho = np.empty(idx.size)
        mu = np.empty(idx.size, complex)
        if self.point is not None:
            pt = self.point_speeds[idx]
            if pt.any():
                rho[pt], mu[pt] = self.point(idx[pt], w[pt])   # counted in self.n_eval below
        else:
            pt = np.zeros(idx.size, bool)
        gi = np.where(pt, -1, self.where[idx, 0])
        for g_id, g in enumerate(self.groups):
            sel = np.nonzero(gi == g_id)[0]
            nX, N = g["F0"].shape[1:]
            chunk = max(1, min(self.chunk, int(self.chunk_bytes // (16 * (nX * nX + 2 * nX * N)))))
            for c0 in range(0, sel.size, chunk):
                s_ = sel[c0:c0 + chunk]
                j = self.where[idx[s_], 1]
                ww = w[s_][:, None, None]
                G = np.take(g["G1"], j, axis=0)
                G *= ww
                G += np.take(g["G0"], j, axis=0)
                F = np.take(g["F1"], j, axis=0)
                F *= ww
                F += np.take(g["F0"], j, axis=0)
                try:
                    X = np.linalg.solve(G, F)
                    U = g["lay"].monodromy_from_solution(X, self.Cd)
                    ev = np.linalg.eigvals(U)
                except np.linalg.LinAlgError as exc:
                    raise ConvergenceError(f"collocation system singular or eigenvalues failed ({exc}); "
                                           "try a different 'order' or method='sd1'.") from None
                k = np.argmax(np.abs(ev), axis=1)
                mu[s_] = ev[np.arange(ev.shape[0]), k]
                rho[s_] = np.abs(mu[s_])
        self.n_eval += idx.size
        _check_finite(rho)
        return rho, mu


def _check_finite(rho):
    if not np.all(np.isfinite(rho)):
        raise ConvergenceError("the spectral radius is not finite (overflow in the discretised "
                               "monodromy); check the model (units of H, depth range) or the order.")


class _NotApplicable(Exception):
    pass


def _period_edges(model: RegenerativeModel, speed_rpm: float):
    """``(T, edges)`` of the monodromy collocation at ``speed_rpm`` (as :class:`DelaySystem`
    would build them), or :class:`_NotApplicable` (several delays, delay != period)."""
    delays = np.atleast_1d(np.asarray(model.delays_fn(speed_rpm), float))
    if model.period_fn is None:
        T = float(delays.max())
        edges = np.array([0.0, T])
    else:
        T = float(model.period_fn(speed_rpm))
        bp = np.asarray([] if model.breakpoints_fn is None else model.breakpoints_fn(speed_rpm), float)
        bp = np.concatenate([[0.0, T], np.minimum(np.maximum(bp, 0.0), T)])
        bp.sort()
        keep = np.empty(bp.size, bool)
        keep[0] = True
        keep[1:] = bp[1:] - bp[:-1] > 1e-12 * T
        edges = bp[keep]
        edges[-1] = T
    if delays.size != 1 or abs(delays[0] - T) > 1e-9 * T:
        raise _NotApplicable
    return T, edges


def _evaluator(model, speeds, method, order, cache=None, p_min: int = 6):
    if method == "spectral" and isinstance(model, RegenerativeModel):
        try:
            return _CollocationEvaluator(model, speeds, order, cache=cache, p_min=p_min)
        except _NotApplicable:
            pass
    return _PointEvaluator(model, speeds, method, order)


# ---------------------------------------------------------------------------------------------
# Root finding
# ---------------------------------------------------------------------------------------------
def _find_boundaries(ev, n_speed, depth_max, n_scan, rtol, max_iter=60):
    """Adaptive scan + lock-step Illinois refinement.

    Returns ``(found, stable_at_max)``: per speed a list of ``(w, mu, direction)``.

    The scan starts from ``n_scan`` equal intervals on ``(0, depth_max]`` and ``w ~ 0``; it
    then adds points (all speeds in one batch per level) (a) geometrically towards zero while
    the first scan point is already unstable (lobes far below ``depth_max``), (b) bisecting
    twice every interval with a sign change or with ``|log rho| < 0.05`` at an end, and (c) on both
    sides of a sampled local minimum of ``log rho`` that is positive but smaller than the
    local variation (a stable island may dip below 1 between samples), and symmetrically of a
    negative local maximum (a thin unstable island).
    """
    W, F = _scan(ev, n_speed, depth_max, n_scan)
    valid = np.isfinite(W)
    pair = valid[:, 1:] & valid[:, :-1] & (np.sign(F[:, :-1]) != np.sign(F[:, 1:]))
    s_idx, g = np.nonzero(pair)
    lo, hi = W[s_idx, g], W[s_idx, g + 1]
    flo, fhi = F[s_idx, g], F[s_idx, g + 1]
    n_valid = valid.sum(axis=1)
    stable_at_max_arr = F[np.arange(n_speed), n_valid - 1] < 0
    direction = np.where(fhi > flo, 1, -1)
    root, mu = _illinois(ev, s_idx, lo, hi, flo, fhi, rtol, depth_max, max_iter)
    out = [[] for _ in range(n_speed)]
    for k in range(root.size):
        out[s_idx[k]].append((root[k], mu[k], direction[k]))
    return out, stable_at_max_arr


def _merge(W, F, add_i, add_w, add_f):
    """Insert points (speed index, w, log rho) into the padded, sorted rows of ``W``, ``F``."""
    n_speed = W.shape[0]
    cnt = np.bincount(add_i, minlength=n_speed)
    k_new = int(cnt.max())
    Wn = np.full((n_speed, k_new), np.inf)
    Fn = np.full((n_speed, k_new), np.nan)
    o = np.argsort(add_i, kind="stable")
    ai = add_i[o]
    start = np.concatenate([[0], np.cumsum(cnt)[:-1]])
    col = np.arange(ai.size) - start[ai]
    Wn[ai, col] = add_w[o]
    Fn[ai, col] = add_f[o]
    W2 = np.concatenate([W, Wn], axis=1)
    F2 = np.concatenate([F, Fn], axis=1)
    srt = np.argsort(W2, axis=1, kind="stable")
    W2 = np.take_along_axis(W2, srt, axis=1)
    F2 = np.take_along_axis(F2, srt, axis=1)
    dup = np.zeros_like(W2, bool)
    with np.errstate(invalid="ignore"):
        dup[:, 1:] = np.isfinite(W2[:, 1:]) & ~(W2[:, 1:] - W2[:, :-1] > 0)
    if dup.any():
        W2[dup], F2[dup] = np.inf, np.nan
        srt = np.argsort(W2, axis=1, kind="stable")
        W2 = np.take_along_axis(W2, srt, axis=1)
        F2 = np.take_along_axis(F2, srt, axis=1)
    keep = np.isfinite(W2).any(axis=0)
    return W2[:, keep], F2[:, keep]


def _scan(ev, n_speed, depth_max, n_scan):
    """The adaptive depth scan of :func:`_find_boundaries`, vectorised over speeds.

    Returns ``W, F`` of shape ``(n_speed, K)``: sorted depths (m; ``inf`` padding) and
    ``log rho`` (NaN padding).
    """
    base = np.linspace(0.0, depth_max, n_scan + 1)
    base[0] = depth_max * 1e-9
    f0 = getattr(ev, "log_rho_at_zero", None)
    first = 0 if f0 is None else 1      # rho at w = 0 known in closed form: skip it
    ii = np.repeat(np.arange(n_speed), base.size - first)
    ww = np.tile(base[first:], n_speed)
    rho, _ = ev(ii, ww)
    F = np.log(np.maximum(rho, 1e-300)).reshape(n_speed, base.size - first)
    if first:
        F = np.concatenate([f0[:, None], F], axis=1)
    W = np.tile(base, (n_speed, 1))
    rows = np.arange(n_speed)
    for level in range(12):
        add_i, add_w = [], []
        valid = np.isfinite(W)
        if level < 8:       # (a) towards zero while the first scan point is unstable
            a = (F[:, 0] < 0) & (F[:, 1] > 0) & (W[:, 1] > depth_max * 1e-5)
            add_i.append(rows[a])
            add_w.append(W[a, 1] / 4)
        if level < 3 and W.shape[1] >= 3:   # (b) near-extrema that may hide an island
            fl, fc, fr = F[:, :-2], F[:, 1:-1], F[:, 2:]
            okj = valid[:, 2:]
            d = np.maximum(np.abs(fl - fc), np.abs(fr - fc))
            with np.errstate(invalid="ignore"):
                ext = okj & ((((fc < fl) & (fc < fr) & (fc > 0)) | ((fc > fl) & (fc > fr) & (fc < 0)))
                             & (np.abs(fc) < d))
            si, j = np.nonzero(ext)
            j = j + 1
            add_i += [si, si]
            add_w += [0.5 * (W[si, j - 1] + W[si, j]), 0.5 * (W[si, j] + W[si, j + 1])]
        if level < 2:       # (c) bisect near-marginal intervals (several roots in one bracket)
            okp = valid[:, 1:] & valid[:, :-1]
            with np.errstate(invalid="ignore"):
                near = okp & ((np.sign(F[:, :-1]) != np.sign(F[:, 1:]))
                              | (np.minimum(np.abs(F[:, :-1]), np.abs(F[:, 1:])) < 0.05)) \
                    & (W[:, 1:] - W[:, :-1] > depth_max / (3 * n_scan))
            si, j = np.nonzero(near)
            add_i.append(si)
            add_w.append(0.5 * (W[si, j] + W[si, j + 1]))
        add_i = np.concatenate(add_i).astype(int) if add_i else np.zeros(0, int)
        if add_i.size == 0:
            break
        add_w = np.concatenate(add_w)
        r_new, _ = ev(add_i, add_w)
        W, F = _merge(W, F, add_i, add_w, np.log(np.maximum(r_new, 1e-300)))
    return W, F


def _illinois(ev, s_idx, lo, hi, flo, fhi, rtol, depth_max, max_iter=60, mu_lo=None, mu_hi=None):
    """Lock-step Illinois (modified regula falsi) on ``log rho`` over brackets ``[lo, hi]``.

    Returns ``(root, mu)``: the bracket end with the smaller ``|log rho|`` and its critical
    multiplier (evaluated once more only where neither end was ever evaluated here).
    """
    lo, hi, flo, fhi = (np.array(a, float) for a in (lo, hi, flo, fhi))
    mlo = np.full(lo.size, np.nan + 0j) if mu_lo is None else np.array(mu_lo, complex)
    mhi = np.full(lo.size, np.nan + 0j) if mu_hi is None else np.array(mu_hi, complex)
    side = np.zeros(lo.size, int)
    active = np.ones(lo.size, bool)
    for _ in range(max_iter):
        act = np.nonzero(active)[0]
        if act.size == 0:
            break
        a, b, fa, fb = lo[act], hi[act], flo[act], fhi[act]
        x = b - fb * (b - a) / (fb - fa)
        bad = ~np.isfinite(x) | (x <= a) | (x >= b)
        x[bad] = 0.5 * (a[bad] + b[bad])
        r_x, m_x = ev(s_idx[act], x)
        fx = np.log(np.maximum(r_x, 1e-300))
        left = np.sign(fx) == np.sign(fa)
        # Illinois: halve the retained end's value when the same side is kept twice
        keep_hi = left
        lo[act[left]], flo[act[left]], mlo[act[left]] = x[left], fx[left], m_x[left]
        hi[act[~left]], fhi[act[~left]], mhi[act[~left]] = x[~left], fx[~left], m_x[~left]
        k_hi = act[keep_hi & (side[act] == 1)]
        fhi[k_hi] *= 0.5
        k_lo = act[~keep_hi & (side[act] == -1)]
        flo[k_lo] *= 0.5
        side[act] = np.where(left, 1, -1)
        done = (hi[act] - lo[act] <= rtol * np.maximum(hi[act], depth_max * 1e-6)) | (fx == 0)
        active[act[done]] = False
    use_lo = np.abs(flo) < np.abs(fhi)
    root = np.where(use_lo, lo, hi)
    mu = np.where(use_lo, mlo, mhi)
    miss = ~np.isfinite(mu)
    if miss.any():
        mu[miss] = ev(s_idx[miss], root[miss])[1]
    return root, mu


def _exact_boundaries(model: RegenerativeModel, speeds, depth_max):
    """First boundary of an autonomous single-delay model by exact D-subdivision."""
    from rotorlab.stability.tlusty import critical_depth

    if model.period_fn is not None or model.depth_offset_fn is not None:
        raise ParameterError(message("method='exact'", "an autonomous model (constant H, period_fn=None)",
                                     "a periodic model", "use method='spectral' for periodic models."))
    n0 = float(speeds[0])
    H = np.asarray(model.H_fn(np.zeros(1), n0))[0]
    tau0 = np.atleast_1d(model.delays_fn(n0))
    if H.shape[0] != 1 or tau0.size != 1:
        raise ParameterError(message("method='exact'", "a single cutting edge and delay",
                                     f"{H.shape[0]} edges, {tau0.size} delays", "use method='spectral'."))
    teeth = 60.0 / (n0 * tau0[0])
    b, fc = critical_depth(H[0], speeds, structure=model.closed_structure(), teeth=teeth,
                           return_frequency=True)
    found = []
    for n, bk, fk in zip(speeds, b, fc, strict=True):
        if np.isfinite(bk) and bk <= depth_max:
            tau = 60.0 / (teeth * n)
            found.append([(bk, complex(np.exp(2j * np.pi * fk * tau)), 1)])
        else:
            found.append([])
    return found, np.array([len(v) == 0 for v in found]), 0


def _autonomous_frequency(s, H, w: float, T: float, base: float, guess: float) -> float:
    """The family member ``+-base + k/T`` (Hz) that solves the characteristic equation.

    For a constant-coefficient single-delay model the chatter frequency is unique: the one
    where ``det(I + w (1 - e^{-i omega T}) Phi(i omega) H)`` vanishes (Phi the closed-loop
    cutting-point FRF). Candidates up to twice the highest structural frequency are tested;
    the smallest singular value picks the member (``guess`` if none is clearly better).
    """
    fmax = 2.0 * max(_oscillation_frequency_hz(s.A0), guess, 1.0 / T)
    k = np.arange(0, int(np.ceil(fmax * T)) + 2)
    cand = np.concatenate([base + k / T, -base + k / T])
    cand = cand[(cand > 0) & (cand <= fmax)]
    if cand.size == 0 or cand.size > 20000:
        return guess
    Phi = s.frf(cand)
    om = 2 * np.pi * cand
    M = np.eye(H.shape[0])[None] + w * (1 - np.exp(-1j * om * T))[:, None, None] * (Phi @ H)
    sv = np.linalg.svd(M, compute_uv=False)[:, -1]
    return float(cand[np.argmin(sv)])


def _classify(mu: complex, tol: float = 1e-7) -> int:
    if abs(mu.imag) <= tol * max(abs(mu), 1e-300):
        return 2 if mu.real < 0 else 3
    return 1


# ---------------------------------------------------------------------------------------------
# Results
# ---------------------------------------------------------------------------------------------
class LobesResult(Result):
    """Stability lobes: critical depths (m) per boundary versus spindle speed (rpm).

    Data variables (coordinates ``speed_rpm``, ``boundary``): ``critical_depth_m``,
    ``boundary_type`` (codes in :data:`BOUNDARY_TYPES`), ``direction`` (+1: unstable above,
    -1: stable above), ``multiplier`` (critical, complex), ``chatter_frequency_hz`` (the family
    member nearest ``reference_frequency_hz``); per speed: ``min_depth_m`` (first boundary,
    NaN when stable up to ``depth_max_m``), ``period_s``.
    """

    def summary(self):
        d = self.data
        first = d["min_depth_m"].values
        ok = np.isfinite(first)
        t = d["boundary_type"].values
        out = {
            "kind": self.kind,
            "method": d.attrs.get("method"),
            "order": d.attrs.get("order"),
            "n_speeds": int(d.sizes["speed_rpm"]),
            "depth_max_m": d.attrs.get("depth_max_m"),
            "min_critical_depth_m": float(np.nanmin(first)) if ok.any() else None,
            "speed_at_min_rpm": float(d["speed_rpm"].values[np.nanargmin(first)]) if ok.any() else None,
            "max_critical_depth_m": float(np.nanmax(first)) if ok.any() else None,
            "speed_at_max_rpm": float(d["speed_rpm"].values[np.nanargmax(first)]) if ok.any() else None,
            "n_hopf_points": int((t == 1).sum()),
            "n_period_doubling_points": int((t == 2).sum()),
            "n_fold_points": int((t == 3).sum()),
            "n_evaluations": d.attrs.get("n_evaluations"),
            "wall_time_s": d.attrs.get("wall_time_s"),
        }
        return jsonable(out)

    def stable_mask(self, depths_m) -> np.ndarray:
        """Boolean stability on the grid (speed_rpm x depths_m) implied by the boundaries."""
        d = self.data
        depths = np.asarray(depths_m, float)
        w = d["critical_depth_m"].values
        direc = d["direction"].values
        stable = np.ones((w.shape[0], depths.size), bool)
        for i in range(w.shape[0]):
            for b in range(w.shape[1]):
                if np.isfinite(w[i, b]):
                    stable[i, depths >= w[i, b]] = direc[i, b] < 0
        return stable

    def chatter_frequencies(self, k=range(-2, 3)) -> xr.DataArray:
        """All family members ``(speed_rpm, boundary, k)`` (Hz) of eq 9.20/9.21 (Hopf: the
        ``+`` branch; the ``-`` branch is its mirror ``-f``)."""
        d = self.data
        kk = np.asarray(list(k))
        T = d["period_s"].values[:, None, None]
        mu = d["multiplier"].values[:, :, None]
        t = d["boundary_type"].values[:, :, None]
        base = np.where(t == 2, 0.5 / T, np.abs(np.angle(mu)) / (2 * np.pi * T))
        f = base + kk[None, None, :] / T
        f = np.where(np.isfinite(d["critical_depth_m"].values)[:, :, None], f, np.nan)
        return xr.DataArray(f, dims=("speed_rpm", "boundary", "k"),
                            coords={"speed_rpm": d["speed_rpm"].values, "k": kk}, name="chatter_frequency_hz")

    def plot(self, ax=None, depth_unit: str = "mm"):
        import matplotlib.pyplot as plt

        if ax is None:
            _, ax = plt.subplots(figsize=(7, 4))
        d = self.data
        scale = 1e3 if depth_unit == "mm" else 1.0
        n = d["speed_rpm"].values
        depths = np.linspace(0, float(d.attrs["depth_max_m"]), 300)
        st = self.stable_mask(depths)
        ax.contourf(n, depths * scale, st.T.astype(float), levels=[0.5, 1.5], colors=["#cfe8cf"])
        colors = {1: "tab:blue", 2: "tab:red", 3: "tab:green"}
        w = d["critical_depth_m"].values
        t = d["boundary_type"].values
        for code, c in colors.items():
            msk = t == code
            if msk.any():
                ii, bb = np.nonzero(msk)
                ax.plot(n[ii], w[ii, bb] * scale, ".", ms=2.5, color=c, label=BOUNDARY_TYPES[code])
        ax.set_xlabel("spindle speed (rpm)")
        ax.set_ylabel(f"depth of cut ({depth_unit})")
        ax.set_ylim(0, float(d.attrs["depth_max_m"]) * scale)
        ax.set_title(str(d.attrs.get("model", "stability lobes")), fontsize=9)
        ax.legend(loc="upper left", fontsize=8, markerscale=3)
        return ax


class StabilityMapResult(Result):
    """Spectral radius on a (speed_rpm, depth_m) grid; stable where < 1."""

    def summary(self):
        r = self.data["spectral_radius"].values
        return jsonable({"kind": self.kind, "method": self.data.attrs.get("method"),
                         "stable_fraction": float((r < 1).mean()), "shape": list(r.shape),
                         "wall_time_s": self.data.attrs.get("wall_time_s")})

    def plot(self, ax=None):
        import matplotlib.pyplot as plt

        if ax is None:
            _, ax = plt.subplots(figsize=(7, 4))
        d = self.data
        ax.contourf(d["speed_rpm"].values, d["depth_m"].values * 1e3,
                    (d["spectral_radius"].values < 1).T.astype(float), levels=[0.5, 1.5], colors=["#cfe8cf"])
        ax.contour(d["speed_rpm"].values, d["depth_m"].values * 1e3, d["spectral_radius"].values.T,
                   levels=[1.0], colors="k", linewidths=0.8)
        ax.set_xlabel("spindle speed (rpm)")
        ax.set_ylabel("depth of cut (mm)")
        return ax


def _orders_of(ev, n_speed: int, method: str, order) -> np.ndarray:
    """Resolution per speed used by an evaluator (automatic spectral orders resolved)."""
    if isinstance(ev, _CollocationEvaluator):
        return ev.orders.copy()
    if order is not None:
        return np.broadcast_to(np.asarray(order, int), (n_speed,)).copy()
    if method != "spectral":
        return np.full(n_speed, METHODS[method])
    from rotorlab.stability.adaptive import auto_order

    return np.array([auto_order(ev.model, float(n)) or 12 for n in ev.speeds])


def _check_grid(speeds_rpm, depth_max_m):
    speeds = np.atleast_1d(np.asarray(speeds_rpm, float))
    if speeds.ndim != 1 or speeds.size == 0 or np.any(~np.isfinite(speeds)) or np.any(speeds <= 0):
        raise ParameterError(message("'speeds_rpm'", "a 1-D array of numbers > 0 (rpm)",
                                     speeds_rpm, "give spindle speeds in rpm."))
    if not (np.isfinite(depth_max_m) and depth_max_m > 0):
        raise ParameterError(message("'depth_max_m'", "a number > 0 (m)", depth_max_m,
                                     "give the largest depth of cut to search, e.g. 0.01."))
    return speeds


def estimate_cost(model: RegenerativeModel, n_evaluations: int, method: str, order,
                  what: str, check: bool = True):
    """Rough cost of ``n_evaluations`` stability evaluations (:mod:`rotorlab.core.budget`).

    An evaluation is the spectral radius of a monodromy matrix of size ``N``: ``N = d + m
    d / 2`` for the step methods (``d`` structure states, ``m`` steps per period, the delayed
    positions kept; Insperger & Stepan, *Semi-Discretization for Time-Delay Systems*,
    Springer 2011, ch. 3) and ``N = d p / 2`` for the collocation (``p`` intervals, default
    12), eigenvalues at ``25 N^3`` flop plus ``m`` structured products of ``2 d N^2`` flop.
    Measured on the bundled configs with 40 speeds (semi1, m = 40): 10-20 ms per
    evaluation against 8.5-29 ms predicted. With ``check`` the policy of
    :func:`rotorlab.core.budget.check` is applied (else only the estimate is returned).
    """
    from rotorlab.core import budget

    d = int(model.closed_structure().A0.shape[0])
    if method == "exact":
        N, m = d, 1
    elif method == "spectral":
        m = int(order) if order is not None else 12
        N = max(d, d * m // 2)
    else:
        m = int(order) if order is not None else 40
        N = d + m * d // 2
    per = (25.0 * N**3 + 2.0 * m * d * N**2) / budget.FLOPS
    est = budget.Estimate(what, 6 * 16.0 * N * N, n_evaluations * per,
                          f"{n_evaluations} evaluations of a {N} x {N} monodromy matrix",
                          "use fewer speeds (n_speeds) or depths, or a smaller resolution.")
    return budget.check(est) if check else est


def lobes(model: RegenerativeModel, speeds_rpm, depth_max_m: float, method: str = "spectral",
          order: int | None = None, n_scan: int = 8, rtol: float | None = None,
          reference_frequency_hz: float | None = None, tol: float = 5e-3,
          error_control: bool = True) -> LobesResult:
    """Stability lobe diagram by root-finding on the depth at each speed.

    Parameters
    ----------
    model : RegenerativeModel
        The cutting model.
    speeds_rpm : array_like of shape (n_speed,)
        Spindle speeds (rpm).
    depth_max_m : float
        Largest depth searched (m).
    method : {"spectral", "sd0", "sd1", "fd1", "exact"}
        Discretisation (see module docstring); ``"exact"``: D-subdivision for autonomous
        single-delay models (turning, boring without ovality), first boundary only.
    order : int, optional
        Collocation intervals per active piece (spectral; automatic: 6 per vibration cycle
        + 4, at least 6) or steps per period (others; default 40).
    n_scan : int
        Initial depth scan intervals used to bracket the boundaries; the scan is refined
        adaptively near zero and around sampled near-crossings (islands thinner than about
        ``depth_max_m / n_scan`` that do not show in the samples may still be missed).
    rtol : float, optional
        Relative tolerance of the root-finding on each critical depth (the discretisation
        error is separate: see ``tol``); default ``tol / 20`` (1e-5 without error control).
    reference_frequency_hz : float, optional
        Chatter frequencies are reported as the family member nearest to this frequency (Hz);
        default: the lowest natural frequency of the structure.
    tol : float
        Relative tolerance (-) of the discretisation error of every critical depth, > 0
        (default 0.5 %). Each boundary is located again at a finer resolution
        (:func:`rotorlab.stability.adaptive.control_boundaries`) and ``error_estimate`` is
        the difference; with the automatic spectral order the resolution is raised until
        the estimate is within ``tol``. With a given ``order`` (or a step method) the value
        at the second resolution (``p + p/4``, ``2 m``) is returned with its estimate, not
        refined further. Boundaries that do not meet ``tol`` are moved to the safe side by
        the estimate and flagged (``within_tolerance`` = 0).
    error_control : bool
        False skips the second resolution (``error_estimate`` NaN; for convergence studies).

    Returns
    -------
    LobesResult

    Examples
    --------
    >>> from rotorlab.stability.benchmark_models import insperger_benchmark
    >>> res = lobes(insperger_benchmark(0.05), [10000.0, 20000.0], 0.01, n_scan=10)
    >>> res.data["min_depth_m"].shape
    (2,)
    """
    _check_method(method)
    speeds = _check_grid(speeds_rpm, depth_max_m)
    if int(n_scan) != n_scan or n_scan < 2:
        raise ParameterError(message("'n_scan'", "an integer >= 2", n_scan, "give e.g. n_scan=24."))
    if isinstance(tol, bool) or not isinstance(tol, (int, float, np.floating)) or not (0 < tol < 1):
        raise ParameterError(message("The lobe tolerance 'tol'", "a number in (0, 1) (relative "
                                     "error of the critical depth)", tol, "give e.g. tol = 0.005."))
    if rtol is None:
        rtol = min(float(tol), 0.1) / 20.0 if error_control else 1e-5
    if not (0 < rtol < 0.1):
        raise ParameterError(message("'rtol'", "a number in (0, 0.1)", rtol, "give e.g. 1e-6."))
    # about 20 evaluations per speed (scan + refinement) on the bundled configs
    estimate_cost(model, speeds.size * (int(n_scan) + 12), method, order,
                  f"The stability lobes of '{model.name}' ({speeds.size} speeds)")
    t0 = time.perf_counter()
    ev = None
    with single_threaded():
        if method == "exact":
            found, stable_at_max, n_eval = _exact_boundaries(model, speeds, float(depth_max_m))
            err = [[rtol] * len(v) for v in found]
            okb = [[True] * len(v) for v in found]
            orders = np.full(speeds.size, -1)
        else:
            cache: dict = {}
            # with error control the automatic order may start lower (4 intervals on short
            # cuts): the second resolution raises it where the estimate asks for it
            ev = _evaluator(model, speeds, method, order, cache, 4 if error_control else 6)
            rt0 = max(rtol, tol / 5.0) if error_control else rtol
            found, stable_at_max = _find_boundaries(ev, speeds.size, float(depth_max_m), int(n_scan), rt0)
            n_eval = ev.n_eval
            orders = _orders_of(ev, speeds.size, method, order)
            if error_control:
                counter = [0]

                def make_ev(idx, o):
                    e = _evaluator(model, speeds[idx], method, o, cache)
                    counter.append(e)
                    return e

                found, err, okb, orders = _ad.control_boundaries(
                    make_ev, found, orders, "spectral" if method == "spectral" else method, float(tol),
                    float(depth_max_m), rtol, refine=(order is None and method == "spectral"))
                n_eval += sum(e.n_eval for e in counter[1:])
            else:
                err = [[np.nan] * len(v) for v in found]
                okb = [[False] * len(v) for v in found]
    wall = time.perf_counter() - t0
    s = model.closed_structure()
    if reference_frequency_hz is None:
        f_nat = np.abs(np.linalg.eigvals(s.A0).imag) / (2 * np.pi)
        f_nat = f_nat[f_nat > 0]
        reference_frequency_hz = float(f_nat.min()) if f_nat.size else 0.0
    autonomous = model.period_fn is None and model.depth_offset_fn is None
    if autonomous:
        H0 = np.asarray(model.H_fn(np.zeros(1), float(speeds[0])))[0]
        autonomous = H0.shape[0] == 1
        H0 = H0[0]
    nb = max([len(v) for v in found] + [1])
    W = np.full((speeds.size, nb), np.nan)
    typ = np.zeros((speeds.size, nb), np.int8)
    dirn = np.zeros((speeds.size, nb), np.int8)
    MU = np.full((speeds.size, nb), np.nan + 0j)
    FC = np.full((speeds.size, nb), np.nan)
    ERR = np.full((speeds.size, nb), np.nan)
    OK = np.zeros((speeds.size, nb), np.int8)
    period = np.empty(speeds.size)
    for i, v in enumerate(found):
        T = float(model.period_fn(float(speeds[i]))) if model.period_fn is not None else \
            float(np.max(model.delays_fn(float(speeds[i]))))
        period[i] = T
        for b, (w, mu, d) in enumerate(v):
            W[i, b], MU[i, b], dirn[i, b] = w, mu, d
            ERR[i, b], OK[i, b] = err[i][b], okb[i][b]
            typ[i, b] = _classify(mu)
            base = 0.5 / T if typ[i, b] == 2 else abs(np.angle(mu)) / (2 * np.pi * T)
            kk = np.round((reference_frequency_hz - base) / (1 / T))
            cand = np.array([base + kk / T, -base + (kk + 1) / T, -base + kk / T])
            FC[i, b] = cand[np.argmin(np.abs(cand - reference_frequency_hz))]
            if autonomous and np.isfinite(w):
                FC[i, b] = _autonomous_frequency(s, H0, w, T, base, FC[i, b])
    first = np.where(np.isfinite(W[:, 0]) & (dirn[:, 0] > 0), W[:, 0], np.nan)
    ds = xr.Dataset(
        {
            "critical_depth_m": (("speed_rpm", "boundary"), W),
            "boundary_type": (("speed_rpm", "boundary"), typ),
            "direction": (("speed_rpm", "boundary"), dirn),
            "multiplier": (("speed_rpm", "boundary"), MU),
            "chatter_frequency_hz": (("speed_rpm", "boundary"), FC),
            "min_depth_m": (("speed_rpm",), first),
            "stable_at_depth_max": (("speed_rpm",), stable_at_max.astype(np.int8)),
            "period_s": (("speed_rpm",), period),
            "error_estimate": (("speed_rpm", "boundary"), ERR),
            "within_tolerance": (("speed_rpm", "boundary"), OK),
            "order_used": (("speed_rpm",), np.asarray(orders, int)),
        },
        coords={"speed_rpm": speeds, "boundary": np.arange(nb)},
        attrs={"method": method, "order": -1 if order is None else int(order),
               "depth_max_m": float(depth_max_m), "n_scan": int(n_scan), "rtol": float(rtol),
               "model": model.name, "n_evaluations": int(n_eval), "wall_time_s": wall,
               "reference_frequency_hz": float(reference_frequency_hz),
               "tol": float(tol), "error_control": int(bool(error_control)),
               "fast_path": int(method == "exact" or isinstance(ev, _CollocationEvaluator))},
    )
    return LobesResult(ds)


def stability_map(model: RegenerativeModel, speeds_rpm, depths_m, method: str = "spectral",
                  order: int | None = None) -> StabilityMapResult:
    """Spectral radius on a full (speed, depth) grid (for comparison with the lobes).

    Parameters
    ----------
    model : RegenerativeModel
    speeds_rpm : array_like of shape (n_speed,)
        Spindle speeds (rpm).
    depths_m : array_like of shape (n_depth,)
        Depths of cut (m), >= 0.
    method, order
        As in :func:`lobes`.

    Returns
    -------
    StabilityMapResult
    """
    _check_method(method)
    depths = np.atleast_1d(np.asarray(depths_m, float))
    speeds = _check_grid(speeds_rpm, float(depths.max()) if depths.size else -1.0)
    estimate_cost(model, speeds.size * depths.size, method, order,
                  f"The stability map of '{model.name}' ({speeds.size} speeds x "
                  f"{depths.size} depths)")
    t0 = time.perf_counter()
    with single_threaded():
        ev = _evaluator(model, speeds, method, order)
        ii = np.repeat(np.arange(speeds.size), depths.size)
        rho, _ = ev(ii, np.tile(depths, speeds.size))
    ds = xr.Dataset({"spectral_radius": (("speed_rpm", "depth_m"), rho.reshape(speeds.size, depths.size))},
                    coords={"speed_rpm": speeds, "depth_m": depths},
                    attrs={"method": method, "order": -1 if order is None else int(order),
                           "wall_time_s": time.perf_counter() - t0, "model": model.name})
    return StabilityMapResult(ds)


# ---------------------------------------------------------------------------------------------
# Sweep engine entry point
# ---------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class _SweepKeys:
    required = ("model", "speed_rpm_min", "speed_rpm_max", "depth_max_m")
    optional = ("n_speeds", "method", "order", "n_scan")


def validate_sweep_config(config: dict):
    """The input checks of :func:`sweep_metrics` (keys, model) without the computation.

    Returns the process model; used to check a sweep grid before it runs.

    Parameters
    ----------
    config : dict
        As for :func:`sweep_metrics`.

    Raises
    ------
    ConfigError
        Unknown or missing keys, or the machining models are not available.
    """
    import difflib

    if not isinstance(config, dict):
        raise ConfigError(message("The 'lobes' sweep config", "a dict", type(config).__name__,
                                  "pass a mapping of config keys."))
    allowed = _SweepKeys.required + _SweepKeys.optional
    for k in config:
        if k not in allowed:
            close = difflib.get_close_matches(k, allowed, n=1)
            raise ConfigError(message(f"The 'lobes' config key '{k}'", f"one of {list(allowed)}", k,
                                      f"did you mean '{close[0]}'?" if close else "remove it."))
    missing = [k for k in _SweepKeys.required if k not in config]
    if missing:
        raise ConfigError(message("The 'lobes' config", f"keys {list(_SweepKeys.required)}",
                                  f"missing {missing}", "add the missing keys."))
    try:
        from rotorlab.machining import model_from_config
    except ImportError as exc:
        raise ConfigError(message("The 'lobes' sweep", "rotorlab.machining.model_from_config",
                                  f"not importable ({exc})", "install/implement the machining "
                                  "models (colleague's room) before sweeping lobes.")) from None
    model = model_from_config(config["model"])
    for key in ("speed_rpm_min", "speed_rpm_max", "depth_max_m"):
        v = config[key]
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not np.isfinite(v) or v <= 0:
            raise ConfigError(message(f"The 'lobes' config key '{key}'", "a finite number > 0",
                                      v, "give a positive value (rpm for speeds, m for depth)."))
    if config["speed_rpm_max"] < config["speed_rpm_min"]:
        raise ConfigError(message("The 'lobes' speed range", "speed_rpm_max >= speed_rpm_min",
                                  (config["speed_rpm_min"], config["speed_rpm_max"]),
                                  "swap the two values."))
    return model


def sweep_metrics(config: dict) -> dict:
    """Headline lobe figures for one sweep point (the sweep engine's ``"lobes"`` metric).

    Parameters
    ----------
    config : dict
        ``model`` (dict for ``rotorlab.machining.model_from_config``), ``speed_rpm_min``,
        ``speed_rpm_max`` (rpm), ``depth_max_m`` (m); optional ``n_speeds`` (100),
        ``method`` ("spectral"), ``order``, ``n_scan`` (8).

    Returns
    -------
    dict
        ``min_critical_depth_m``, ``speed_at_min_rpm``, ``max_critical_depth_m``,
        ``speed_at_max_rpm``, ``n_speeds``, ``method``.

    Raises
    ------
    ConfigError
        Unknown or missing keys, or the machining models are not available.
    """
    model = validate_sweep_config(config)
    speeds = np.linspace(float(config["speed_rpm_min"]), float(config["speed_rpm_max"]),
                         int(config.get("n_speeds", 100)))
    res = lobes(model, speeds, float(config["depth_max_m"]), method=config.get("method", "spectral"),
                order=config.get("order"), n_scan=int(config.get("n_scan", 8)))
    s = res.summary()
    keys = ("min_critical_depth_m", "speed_at_min_rpm", "max_critical_depth_m", "speed_at_max_rpm",
            "n_speeds", "method")
    return {k: s[k] for k in keys}
