"""Multi-objective tuning of the discrete model to reference modes (thesis eq 3.12-3.13).

The thesis fits the shaft springs of its discrete mass-spring-damper model (DMSDM,
:mod:`rotorlab.rotor.dmsdm`) to the modes of its finite-element model with a
"genetic-algorithm-based multi-objective optimization". For parameters ``x`` and each of the
first ``H`` modes ``i`` the objective is (eq 3.13)::

    Psi_i(x) = (f_i(x) - f~_i)^2 / f~_i^2  +  || phi_i(x) - phi~_i ||^2 / || phi~_i ||^2

with ``f`` the undamped natural frequencies of ``K(x) phi = w^2 M(x) phi`` (eq 3.12) and
``phi`` the mode shapes at the compared stations.

Shape normalisation
-------------------
Mode shapes have arbitrary sign and scale, so both the reference and the model shapes are
scaled to unit Euclidean norm over the compared stations, and the model shape's sign is
chosen so that ``phi . phi~ >= 0``. Then ``||phi - phi~||^2 = 2 (1 - sqrt(MAC))``: the shape
term is zero exactly when the modal assurance criterion is one. Modes are paired by their
order (mode ``i`` of the model with mode ``i`` of the reference), as in the thesis.

Optimisers
----------
* ``method="nsga2"``: pymoo's NSGA-II (Deb et al., IEEE Trans. Evol. Comp. 6 (2002) 182)
  on the ``H`` objectives gives a Pareto front. The *compromise point* is the front member
  with the smallest worst-mode objective ``max_i Psi_i`` (Chebyshev / min-max rule, ties
  broken by the smallest sum), so that no mode is sacrificed for another. With ``polish``
  that point is refined by a bounded Nelder-Mead search on ``max_i Psi_i`` and kept only if
  it improves.
* ``method="de"``: scipy's differential evolution on the scalarised objective
  ``sum_i Psi_i`` (its own L-BFGS-B polish when ``polish``); the non-dominated members of its
  final population are reported as the front and the chosen point is the front member with
  the smallest sum (the scalarisation DE minimised).

Parameters are searched in ``log10`` space between their bounds (default: a factor
``bound_factor`` either side of the starting spec's value). Both optimisers are reproducible
for a given ``seed``. ``freq_tol`` turns "every fitted frequency within x %" into a
constraint (feasible points only enter the front), which :func:`tune_to_fe` uses by default.

Limits of the chain
-------------------
The DMSDM is a grounded tree of positive springs, so its stiffness matrix is an irreducible
M-matrix and its *first* mode has all seven components of one sign (Perron-Frobenius theorem
applied to ``c I - M^-1/2 K M^-1/2``; Horn & Johnson, *Matrix Analysis*, 2nd ed., 2013, ch. 8). A reference first mode with
a sign change (the FE rotor's overhung disk 2 see-sawing about bearing 2 against disk 1)
therefore bounds the reachable MAC of mode 1 by ``||phi~+||^2`` (the squared norm of the
positive or negative part of the unit-norm reference shape), whatever the tuning.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from rotorlab.core.errors import ConvergenceError, ParameterError, ShapeError, message
from rotorlab.core.result import Result, jsonable
from rotorlab.core.threads import single_threaded
from rotorlab.rotor.dmsdm import STATIONS, DmsdmSpec, plane_stiffness

#: Parameters that may be tuned: the nine springs and the seven masses.
TUNABLE: tuple[str, ...] = tuple(f"k{i}" for i in range(1, 10)) + tuple(f"m{i}" for i in range(1, 8))

#: Objective value given to parameter sets whose eigenproblem fails.
_PENALTY = 1e6

COMPROMISE_RULE = ("min-max: the Pareto-front point with the smallest worst-mode objective "
                   "max_i Psi_i (ties: smallest sum), optionally refined by bounded Nelder-Mead")


# -- the objective ----------------------------------------------------------------------
def normalise_shapes(shapes: np.ndarray, reference: np.ndarray | None = None) -> np.ndarray:
    """Scale each column to unit norm and fix its sign.

    Parameters
    ----------
    shapes : ndarray of shape (n_stations, n_modes)
        Mode shapes, one column per mode (any unit).
    reference : ndarray of shape (n_stations, n_modes), optional
        If given, each column's sign is chosen so that its dot product with the reference
        column is >= 0; otherwise the largest-magnitude component is made positive.

    Returns
    -------
    ndarray of shape (n_stations, n_modes)
        Unit-norm shapes (-).

    Examples
    --------
    >>> normalise_shapes(np.array([[0.0], [-3.0], [4.0]])).ravel().tolist()
    [0.0, -0.6, 0.8]
    """
    s = np.array(shapes, dtype=float, copy=True)
    norms = np.linalg.norm(s, axis=0)
    norms[norms == 0] = 1.0
    s /= norms
    if reference is not None:
        sign = np.sign(np.sum(s * reference, axis=0))
    else:
        idx = np.argmax(np.abs(s), axis=0)
        sign = np.sign(s[idx, np.arange(s.shape[1])])
    sign[sign == 0] = 1.0
    return s * sign


class ModalObjective:
    """Eq 3.13 for a DMSDM whose named parameters vary (one plane; both planes are equal).

    Parameters
    ----------
    spec : DmsdmSpec
        The model; the parameters not tuned keep its values.
    parameters : sequence of str
        Names from :data:`TUNABLE` (N/m for springs, kg for masses).
    target_freqs_hz : ndarray of shape (n_modes,)
        Reference natural frequencies (Hz).
    target_shapes : ndarray of shape (n_stations, n_modes)
        Reference mode shapes at ``stations``.
    stations : sequence of str
        DMSDM stations matching the rows of ``target_shapes``.
    freq_weight : float
        Weight of the frequency term (-); eq 3.13 has 1.
    freq_tol : float, optional
        Tolerance on ``|f - f~| / f~`` of every mode (-), used as a constraint.
    """

    def __init__(self, spec: DmsdmSpec, parameters: Sequence[str], target_freqs_hz,
                 target_shapes, stations: Sequence[str], freq_weight: float = 1.0,
                 freq_tol: float | None = None):
        self.parameters = tuple(parameters)
        self.freq_weight = float(freq_weight)
        self.freq_tol = None if freq_tol is None else float(freq_tol)
        self.n_modes = len(target_freqs_hz)
        self._k0 = spec.stiffnesses()
        self._m0 = spec.masses()
        self._mcomp = np.array([float(getattr(spec, f"m{i}")) for i in range(1, 8)])
        self._rows = np.array([STATIONS.index(s) for s in stations])
        self.target_freqs_hz = np.asarray(target_freqs_hz, float)
        self.target_shapes = normalise_shapes(target_shapes)

    def matrices(self, values: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Per-plane mass vector (kg) and stiffness matrix (N/m) for parameter ``values``."""
        k = self._k0.copy()
        m = self._m0.copy()
        for name, v in zip(self.parameters, values, strict=True):
            i = int(name[1:]) - 1
            if name[0] == "k":
                k[i] = v
            else:
                m[i] += v - self._mcomp[i]
        return m, plane_stiffness(k)

    def modes(self, values: np.ndarray, n_modes: int | None = None
              ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Frequencies (Hz) of all 7 modes and the first ``n_modes`` shapes at the stations.

        Returns
        -------
        freqs_hz : ndarray of shape (7,)
        shapes : ndarray of shape (n_stations, n_modes)
            Unit-norm, sign aligned with the targets (for ``n_modes <= self.n_modes``).
        full : ndarray of shape (7, n_modes)
            The shapes at all seven stations, same scaling and sign.
        """
        n = self.n_modes if n_modes is None else n_modes
        m, K = self.matrices(values)
        r = 1.0 / np.sqrt(m)
        lam, vec = np.linalg.eigh(K * r[:, None] * r[None, :])
        phi = vec * r[:, None]
        freqs = np.sqrt(np.clip(lam, 0.0, None)) / (2.0 * np.pi)
        sub = phi[self._rows, :n]
        norms = np.linalg.norm(sub, axis=0)
        norms[norms == 0] = 1.0
        ref = self.target_shapes[:, :n] if n <= self.n_modes else None
        shapes = normalise_shapes(sub, ref)
        sign = np.sign(np.sum(sub * shapes, axis=0))
        full = phi[:, :n] / norms * sign
        return freqs, shapes, full

    def evaluate(self, values: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Objective of eq 3.13 and relative frequency errors per mode.

        Returns
        -------
        psi : ndarray of shape (n_modes,)
            ``freq_weight * ((f - f~) / f~)^2 + ||phi - phi~||^2`` (-); a large penalty if
            the eigenproblem fails.
        rel_err : ndarray of shape (n_modes,)
            ``(f - f~) / f~`` (-).
        """
        try:
            freqs, shapes, _ = self.modes(values)
        except (np.linalg.LinAlgError, ValueError, FloatingPointError):
            return np.full(self.n_modes, _PENALTY), np.full(self.n_modes, _PENALTY)
        e = (freqs[: self.n_modes] - self.target_freqs_hz) / self.target_freqs_hz
        out = self.freq_weight * e**2 + np.sum((shapes - self.target_shapes) ** 2, axis=0)
        ok = np.isfinite(out) & np.isfinite(e)
        return np.where(ok, out, _PENALTY), np.where(ok, e, _PENALTY)

    def psi(self, values: np.ndarray) -> np.ndarray:
        """Objective of eq 3.13 per mode, shape (n_modes,) (-)."""
        return self.evaluate(values)[0]

    def violation(self, rel_err: np.ndarray) -> float:
        """Amount by which ``max |rel_err|`` exceeds ``freq_tol`` (0 if met or no tolerance)."""
        if self.freq_tol is None:
            return 0.0
        return float(max(0.0, np.max(np.abs(rel_err)) - self.freq_tol))

    def scalar(self, values: np.ndarray, reduce=np.sum) -> float:
        """``reduce(psi)`` plus a penalty ``1e4 * violation`` for the frequency tolerance."""
        psi, e = self.evaluate(values)
        return float(reduce(psi)) + 1e4 * self.violation(e)


# -- the result -------------------------------------------------------------------------
class TuningResult(Result):
    """Tuned DMSDM: parameters, modal match, Pareto front and optimiser history.

    ``data`` variables: ``initial_value``, ``tuned_value``, ``lower``, ``upper``
    (``parameter``); ``target_freq_hz``, ``initial_freq_hz``, ``tuned_freq_hz``,
    ``rel_freq_error``, ``mac``, ``initial_mac``, ``psi`` (``mode``); ``target_shape``,
    ``initial_shape``, ``tuned_shape`` (``mode``, ``station``; unit norm); ``all_initial_freq_hz``,
    ``all_tuned_freq_hz`` (``model_mode``, all seven per-plane modes);
    ``reference_freq_hz`` (``reference_mode``, every target frequency passed); ``front_value``
    (``front_point``, ``parameter``), ``front_psi`` (``front_point``, ``mode``);
    ``history_best_sum``, ``history_best_max`` (best feasible sum / worst-mode objective of
    each generation), ``history_n_eval`` (cumulative optimiser evaluations; the Nelder-Mead
    polish is not counted), ``history_run`` (restart index) (``generation``).
    ``spec`` is the tuned :class:`DmsdmSpec`.
    """

    @property
    def tuned_spec(self) -> DmsdmSpec:
        """The tuned spec (shaft springs written out explicitly)."""
        return self.spec

    @property
    def frequencies_hz(self) -> np.ndarray:
        """Tuned natural frequencies of the fitted modes, shape (n_modes,) (Hz)."""
        return self.data["tuned_freq_hz"].values

    @property
    def mac(self) -> np.ndarray:
        """MAC of each fitted mode against its target, shape (n_modes,) (-)."""
        return self.data["mac"].values

    @property
    def relative_frequency_error(self) -> np.ndarray:
        """``(f - f_target) / f_target`` per fitted mode, shape (n_modes,) (-)."""
        return self.data["rel_freq_error"].values

    @property
    def tuned_parameters(self) -> dict[str, float]:
        """Tuned parameter values (N/m or kg)."""
        d = self.data
        return {str(p): float(v) for p, v in zip(d["parameter"].values, d["tuned_value"].values,
                                                 strict=True)}

    def summary(self) -> dict[str, Any]:
        d = self.data
        params = {}
        for i, p in enumerate(d["parameter"].values):
            lo, hi, v = (float(d[n].values[i]) for n in ("lower", "upper", "tuned_value"))
            span = np.log10(hi / lo)
            at_bound = min(np.log10(v / lo), np.log10(hi / v)) < 0.01 * span
            params[str(p)] = {"initial": float(d["initial_value"].values[i]), "tuned": v,
                              "lower": lo, "upper": hi, "at_bound": bool(at_bound)}
        return jsonable({
            "kind": self.kind,
            "method": d.attrs["method"],
            "seed": d.attrs["seed"],
            "compromise_rule": d.attrs["compromise_rule"],
            "parameters": params,
            "target_freq_hz": d["target_freq_hz"].values,
            "initial_freq_hz": d["initial_freq_hz"].values,
            "tuned_freq_hz": d["tuned_freq_hz"].values,
            "rel_freq_error": d["rel_freq_error"].values,
            "mac": d["mac"].values,
            "initial_mac": d["initial_mac"].values,
            "psi": d["psi"].values,
            "psi_max": float(np.max(d["psi"].values)),
            "all_tuned_freq_hz": d["all_tuned_freq_hz"].values,
            "reference_freq_hz": d["reference_freq_hz"].values,
            "freq_tol": None if d.attrs["freq_tol"] < 0 else d.attrs["freq_tol"],
            "n_front": int(d.sizes["front_point"]),
            "n_evaluations": int(d["history_n_eval"].values[-1]) if d.sizes["generation"] else 0,
        })

    def plot(self, ax=None):
        """Pareto front (left) and target vs tuned mode shapes (right).

        Parameters
        ----------
        ax : sequence of two matplotlib Axes, optional
            Where to draw; a new figure is made if omitted.

        Returns
        -------
        ndarray of Axes, shape (2,)
        """
        import matplotlib.pyplot as plt

        if ax is None:
            _, axes = plt.subplots(1, 2, figsize=(11, 4.2))
        else:
            axes = np.asarray(ax, dtype=object).ravel()
            if axes.size != 2:
                raise ShapeError(f"ax must hold 2 Axes (front, shapes). Got {axes.size}.")
        d = self.data
        a0, a1 = axes
        fp = d["front_psi"].values
        chosen = d["psi"].values
        if fp.shape[1] >= 2:
            a0.loglog(fp[:, 0], fp[:, 1], "o", ms=4, label="Pareto front")
            a0.loglog([chosen[0]], [chosen[1]], "r*", ms=12, label="chosen")
            a0.set_xlabel(r"$\Psi_1$")
            a0.set_ylabel(r"$\Psi_2$")
        else:
            a0.semilogy(d["history_best_sum"].values, label="best objective")
            a0.set_xlabel("generation")
            a0.set_ylabel(r"$\Psi_1$")
        a0.set_title(f"{d.attrs['method']} (seed {d.attrs['seed']})")
        a0.legend(fontsize=8)
        stations = [str(s) for s in d["station"].values]
        x = np.arange(len(stations))
        for j in range(d.sizes["mode"]):
            line, = a1.plot(x, d["tuned_shape"].values[j], "-o",
                            label=f"mode {j + 1} tuned {d['tuned_freq_hz'].values[j]:.1f} Hz")
            a1.plot(x, d["target_shape"].values[j], "--s", color=line.get_color(), mfc="none",
                    label=f"mode {j + 1} target {d['target_freq_hz'].values[j]:.1f} Hz")
        a1.set_xticks(x, stations, rotation=30, fontsize=8)
        a1.set_ylabel("normalised shape (-)")
        a1.axhline(0, color="0.7", lw=0.5)
        a1.legend(fontsize=7)
        return axes


# -- the tuning -------------------------------------------------------------------------
def _check_inputs(spec, target_freqs_hz, target_shapes, parameters, bounds, n_modes, stations,
                  method, bound_factor):
    if not isinstance(spec, DmsdmSpec):
        raise ParameterError(message("The 'spec'", "a DmsdmSpec", type(spec).__name__,
                                     "build one with DmsdmSpec(...) or DmsdmSpec.from_toml."))
    if method not in ("nsga2", "de"):
        raise ParameterError(message("The 'method'", "'nsga2' or 'de'", method,
                                     "choose method='nsga2' (Pareto front) or 'de'."))
    if not (isinstance(n_modes, (int, np.integer)) and 1 <= n_modes <= len(STATIONS)):
        raise ParameterError(message("The 'n_modes'", "an integer from 1 to 7", n_modes,
                                     "fit between 1 and 7 modes."))
    import difflib

    params = tuple(parameters)
    if not params:
        raise ParameterError(message("The 'parameters'", "a non-empty list of names", params,
                                     "name the parameters to tune, e.g. ('k3', 'k4')."))
    for p in params:
        if p not in TUNABLE:
            close = difflib.get_close_matches(str(p), TUNABLE, n=1)
            hint = f" (did you mean '{close[0]}'?)" if close else ""
            raise ParameterError(message("Each tuned parameter", f"one of {list(TUNABLE)}",
                                         f"'{p}'{hint}", "use k1..k9 or m1..m7."))
    if len(set(params)) != len(params):
        raise ParameterError(message("The 'parameters'", "distinct names", params,
                                     "list each parameter once."))
    stations = tuple(stations)
    for s in stations:
        if s not in STATIONS:
            close = difflib.get_close_matches(str(s), STATIONS, n=1)
            hint = f" (did you mean '{close[0]}'?)" if close else ""
            raise ParameterError(message("Each compared station", f"one of {list(STATIONS)}",
                                         f"'{s}'{hint}", "use DMSDM station names."))
    if len(set(stations)) != len(stations) or len(stations) < 2:
        raise ParameterError(message("The 'stations'", "at least two distinct stations",
                                     stations, "list each station once."))
    f = np.asarray(target_freqs_hz, dtype=float).ravel()
    f_all = f.copy()
    if f.size < n_modes:
        raise ShapeError(f"target_freqs_hz must hold at least n_modes = {n_modes} values. "
                         f"Got {f.size}. Fix: pass more target modes or lower n_modes.")
    f = f[:n_modes]
    if not np.all(np.isfinite(f) & (f > 0)):
        raise ParameterError(message("The 'target_freqs_hz'", "finite numbers > 0 (Hz)",
                                     f.tolist(), "pass the reference natural frequencies."))
    shp = np.asarray(target_shapes, dtype=float)
    if shp.ndim != 2 or shp.shape[1] != len(stations) or shp.shape[0] < n_modes:
        raise ShapeError(f"target_shapes must have shape (>= n_modes={n_modes}, "
                         f"n_stations={len(stations)}) (one row per mode, as returned by "
                         f"modal_at_stations). Got {shp.shape}. "
                         "Fix: pass one column per compared station.")
    shp = shp[:n_modes].T
    if not np.all(np.isfinite(shp)) or np.any(np.linalg.norm(shp, axis=0) == 0):
        raise ParameterError(message("The 'target_shapes'", "finite, non-zero columns",
                                     "NaN/inf or a zero column", "check the reference modes."))
    if not (np.isfinite(bound_factor) and bound_factor > 1):
        raise ParameterError(message("The 'bound_factor'", "a number > 1", bound_factor,
                                     "give e.g. bound_factor=30."))
    x0 = np.array([_value(spec, p) for p in params])
    bounds = {} if bounds is None else dict(bounds)
    for p in bounds:
        if p not in params:
            raise ParameterError(message(f"The bounds key '{p}'", f"one of the tuned parameters "
                                         f"{list(params)}", p, "bound only tuned parameters."))
    lo = np.empty(len(params))
    hi = np.empty(len(params))
    for i, p in enumerate(params):
        b = bounds.get(p, (x0[i] / bound_factor, x0[i] * bound_factor))
        try:
            lo[i], hi[i] = (float(v) for v in b)
        except (TypeError, ValueError):
            raise ParameterError(message(f"The bounds of '{p}'", "a pair (lower, upper)", b,
                                         "give bounds={'k3': (1e5, 1e7)}.")) from None
        if not (0 < lo[i] < hi[i] and np.isfinite(hi[i])):
            raise ParameterError(message(f"The bounds of '{p}'", "0 < lower < upper, finite",
                                         (lo[i], hi[i]), "give positive, increasing bounds."))
    return params, stations, f, shp, x0, lo, hi, f_all


def _value(spec: DmsdmSpec, name: str) -> float:
    if name[0] == "k":
        return float(spec.stiffnesses()[int(name[1:]) - 1])
    return float(getattr(spec, name))


def _nondominated(F: np.ndarray) -> np.ndarray:
    """Indices of the non-dominated rows of ``F`` (minimisation), first occurrence of ties."""
    keep = []
    for i in range(F.shape[0]):
        dominated = np.any(np.all(F <= F[i], axis=1) & np.any(F < F[i], axis=1))
        dup = any(np.array_equal(F[i], F[j]) for j in keep)
        if not dominated and not dup:
            keep.append(i)
    return np.array(keep, dtype=int)


def _choose(F: np.ndarray) -> int:
    worst = F.max(axis=1)
    best = np.flatnonzero(worst == worst.min())
    return int(best[np.argmin(F[best].sum(axis=1))])


def _run_nsga2(obj, lo_l, hi_l, x0_l, seed, pop_size, n_gen):
    from pymoo.algorithms.moo.nsga2 import NSGA2
    from pymoo.core.callback import Callback
    from pymoo.core.problem import Problem
    from pymoo.optimize import minimize

    n_con = 0 if obj.freq_tol is None else obj.n_modes

    class _Problem(Problem):
        def __init__(self):
            super().__init__(n_var=len(lo_l), n_obj=obj.n_modes, n_ieq_constr=n_con,
                             xl=lo_l, xu=hi_l)

        def _evaluate(self, x, out, *args, **kwargs):
            ev = [obj.evaluate(10.0 ** row) for row in np.atleast_2d(x)]
            out["F"] = np.array([p for p, _ in ev])
            if n_con:
                out["G"] = np.array([np.abs(e) - obj.freq_tol for _, e in ev])

    hist: dict[str, list] = {"sum": [], "max": [], "n_eval": []}

    class _History(Callback):
        def notify(self, algorithm):
            F = algorithm.pop.get("F")
            if n_con:
                feas = np.all(algorithm.pop.get("G") <= 0, axis=1)
                F = F[feas] if np.any(feas) else np.full((1, F.shape[1]), np.nan)
            hist["sum"].append(float(F.sum(axis=1).min()))
            hist["max"].append(float(F.max(axis=1).min()))
            hist["n_eval"].append(int(algorithm.evaluator.n_eval))

    rng = np.random.default_rng(seed)
    X0 = lo_l + rng.random((pop_size, len(lo_l))) * (hi_l - lo_l)
    X0[0] = np.clip(x0_l, lo_l, hi_l)
    algo = NSGA2(pop_size=pop_size, sampling=X0, eliminate_duplicates=True)
    res = minimize(_Problem(), algo, ("n_gen", n_gen), seed=seed, callback=_History(),
                   verbose=False)
    X = np.atleast_2d(res.pop.get("X"))
    return X, hist


def _run_de(obj, lo_l, hi_l, x0_l, seed, pop_size, n_gen, polish, de_tol):
    from scipy.optimize import differential_evolution

    hist: dict[str, list] = {"sum": [], "max": [], "n_eval": []}
    n_eval = [0]

    def f(xl):
        n_eval[0] += 1
        return obj.scalar(10.0 ** xl, np.sum)

    def record(x):
        F = obj.psi(10.0 ** x)
        hist["sum"].append(float(F.sum()))
        hist["max"].append(float(F.max()))
        hist["n_eval"].append(n_eval[0])

    popsize = max(1, int(np.ceil(pop_size / len(lo_l))))
    res = differential_evolution(
        f, list(zip(lo_l, hi_l, strict=True)), maxiter=n_gen, popsize=popsize, tol=de_tol,
        rng=np.random.default_rng(seed), polish=polish,
        callback=lambda intermediate_result: record(intermediate_result.x),
        x0=np.clip(x0_l, lo_l, hi_l), init="latinhypercube", updating="immediate")
    record(res.x)
    return np.vstack([res.x[None, :], res.population]), hist, res.x


def _polish_minmax(obj, xl, lo_l, hi_l):
    from scipy.optimize import minimize

    def g(z):
        return obj.scalar(10.0 ** np.clip(z, lo_l, hi_l), np.max)

    span = hi_l - lo_l
    simplex = np.vstack([xl] + [xl + 0.02 * span * np.eye(len(xl))[i] for i in range(len(xl))])
    simplex = np.clip(simplex, lo_l, hi_l)
    res = minimize(g, xl, method="Nelder-Mead", bounds=list(zip(lo_l, hi_l, strict=True)),
                   options={"xatol": 1e-9, "fatol": 1e-14, "maxiter": 800 * len(xl),
                            "initial_simplex": simplex})
    return np.clip(res.x, lo_l, hi_l)


def _front(obj, X):
    """Feasible, non-dominated members of the candidate set ``X`` (log10 values)."""
    ev = [obj.evaluate(10.0 ** x) for x in X]
    F = np.array([p for p, _ in ev])
    viol = np.array([obj.violation(e) for _, e in ev])
    valid = np.all(F < _PENALTY, axis=1) & (viol == 0)
    X, F = X[valid], F[valid]
    nd = _nondominated(F) if len(F) else np.array([], dtype=int)
    return X[nd], F[nd]


def tune_dmsdm(spec: DmsdmSpec, target_freqs_hz, target_shapes, *,
               parameters: Sequence[str] = ("k3", "k4", "k7", "k8"),
               bounds: Mapping[str, tuple[float, float]] | None = None,
               n_modes: int = 2, stations: Sequence[str] = STATIONS, method: str = "nsga2",
               seed: int = 0, pop_size: int = 40, n_gen: int = 80, polish: bool = True,
               bound_factor: float = 30.0, freq_weight: float = 1.0,
               freq_tol: float | None = None, max_psi: float | None = None,
               n_restarts: int = 1, de_tol: float = 1e-8) -> TuningResult:
    """Tune DMSDM parameters to reference modes (thesis eq 3.12-3.13).

    Parameters
    ----------
    spec : DmsdmSpec
        Starting model; untuned parameters keep its values. It is not modified.
    target_freqs_hz : array_like of shape (>= n_modes,)
        Reference natural frequencies (Hz), lowest first.
    target_shapes : array_like of shape (>= n_modes, n_stations)
        Reference mode shapes at ``stations``, one row per mode (any scale and sign), as
        returned by :func:`rotorlab.rotor.modal.modal_at_stations`.
    parameters : sequence of str
        Parameters to tune, from :data:`TUNABLE` (springs in N/m, masses in kg).
    bounds : mapping name -> (lower, upper), optional
        Search bounds (N/m or kg); default ``value / bound_factor`` to
        ``value * bound_factor``. The search runs in log10 space.
    n_modes : int
        Number of modes fitted ``H`` (one objective per mode).
    stations : sequence of str
        DMSDM stations matching the columns of ``target_shapes``.
    method : {"nsga2", "de"}
        NSGA-II Pareto search (pymoo) or differential evolution on ``sum_i Psi_i`` (scipy).
    seed : int
        Random seed; the result is reproducible for a given seed.
    pop_size : int
        Population size (for ``de``: the total population, rounded up to a multiple of the
        number of parameters).
    n_gen : int
        Generations (``de``: maximum iterations).
    polish : bool
        Refine the chosen point by a local search (module docstring).
    bound_factor : float
        Default bound span factor (-).
    freq_weight : float
        Weight of the frequency term of eq 3.13 (-); the thesis uses 1.
    freq_tol : float, optional
        If given, every fitted mode must satisfy ``|f - f~| / f~ <= freq_tol`` (-): a
        constraint in NSGA-II (feasibility first), a penalty ``1e4 * excess`` in differential
        evolution and in the polish; only feasible points enter the front.
    max_psi : float, optional
        If given, raise :class:`ConvergenceError` when the chosen point's worst-mode
        objective exceeds it.
    n_restarts : int
        Independent runs with seeds ``seed, seed + 1, ...``; their final populations (and
        polished points) are pooled before the front and the compromise are formed. The
        objective is multi-modal for real targets, so a few restarts make the answer far less
        seed-dependent.
    de_tol : float
        Relative population-spread tolerance of differential evolution (-).

    Returns
    -------
    TuningResult
        With the tuned spec as ``result.spec``.

    Raises
    ------
    ParameterError, ShapeError
        Bad input.
    ConvergenceError
        No valid (or, with ``freq_tol``, no feasible) parameter set was found, or
        ``max_psi`` was not met.

    Examples
    --------
    >>> from rotorlab.rotor.dmsdm import DmsdmSpec
    >>> truth = DmsdmSpec().replace(k7=2e6)
    >>> obj = ModalObjective(truth, ["k7"], [1.0, 1.0], np.ones((7, 2)), STATIONS)
    >>> f, shapes, _ = obj.modes(np.array([2e6]))
    >>> res = tune_dmsdm(truth.replace(k7=5e6), f, shapes.T, parameters=["k7"], pop_size=8,
    ...                  n_gen=5)
    >>> abs(res.tuned_parameters["k7"] / 2e6 - 1) < 1e-4
    True
    """
    for name, val, lo_ok in (("pop_size", pop_size, 4), ("n_gen", n_gen, 1),
                             ("n_restarts", n_restarts, 1)):
        if not (isinstance(val, (int, np.integer)) and val >= lo_ok):
            raise ParameterError(message(f"The '{name}'", f"an integer >= {lo_ok}", val,
                                         f"give {name} >= {lo_ok}."))
    if not (np.isfinite(freq_weight) and freq_weight >= 0):
        raise ParameterError(message("The 'freq_weight'", "a finite number >= 0", freq_weight,
                                     "give e.g. freq_weight=1 (eq 3.13)."))
    if freq_tol is not None and not (np.isfinite(freq_tol) and freq_tol > 0):
        raise ParameterError(message("The 'freq_tol'", "None or a number > 0 (-)", freq_tol,
                                     "give e.g. freq_tol=0.01 for 1 %."))
    params, stations, f_t, shp_t, x0, lo, hi, f_ref = _check_inputs(
        spec, target_freqs_hz, target_shapes, parameters, bounds, n_modes, stations, method,
        bound_factor)
    obj = ModalObjective(spec, params, f_t, shp_t, stations, freq_weight, freq_tol)
    lo_l, hi_l, x0_l = np.log10(lo), np.log10(hi), np.log10(x0)

    hist: dict[str, list] = {"sum": [], "max": [], "n_eval": [], "run": []}
    candidates = []
    with single_threaded():
        for run in range(n_restarts):
            if method == "nsga2":
                X, h = _run_nsga2(obj, lo_l, hi_l, x0_l, seed + run, pop_size, n_gen)
                Xr, Fr = _front(obj, X)
                if polish and len(Fr):
                    ir = _choose(Fr)
                    xp = _polish_minmax(obj, Xr[ir], lo_l, hi_l)
                    psi_p, e_p = obj.evaluate(10.0 ** xp)
                    if obj.violation(e_p) == 0 and psi_p.max() < Fr[ir].max():
                        X = np.vstack([X, xp[None, :]])
                        h["sum"].append(float(psi_p.sum()))
                        h["max"].append(float(psi_p.max()))
                        h["n_eval"].append(h["n_eval"][-1] if h["n_eval"] else 0)
            else:
                X, h, _ = _run_de(obj, lo_l, hi_l, x0_l, seed + run, pop_size, n_gen, polish,
                                  de_tol)
            offset = hist["n_eval"][-1] if hist["n_eval"] else 0
            hist["sum"] += h["sum"]
            hist["max"] += h["max"]
            hist["n_eval"] += [offset + n for n in h["n_eval"]]
            hist["run"] += [run] * len(h["sum"])
            candidates.append(X)
        Xf, Ff = _front(obj, np.vstack(candidates))
        if len(Ff) == 0:
            what = ("met the frequency tolerance freq_tol = "
                    f"{freq_tol}" if freq_tol is not None else "gave a valid eigenproblem")
            raise ConvergenceError(message(
                "The DMSDM tuning", "to end with at least one parameter set that " + what,
                "none in the final population",
                "widen the bounds, tune more parameters, raise n_gen/pop_size or relax freq_tol."))
        # NSGA-II: min-max compromise; DE: its own scalarisation, the smallest sum
        ic = _choose(Ff) if method == "nsga2" else int(np.argmin(Ff.sum(axis=1)))
        values = 10.0 ** Xf[ic]
        psi = obj.psi(values)

    if not np.all(np.isfinite(psi)) or np.any(psi >= _PENALTY):
        raise ConvergenceError("The DMSDM tuning must end at a valid model. Got a failed "
                               "eigenproblem at the chosen point. Fix: narrow the bounds.")
    if max_psi is not None and psi.max() > max_psi:
        raise ConvergenceError(message(
            "The worst-mode objective max_i Psi_i of the tuned DMSDM", f"<= max_psi = {max_psi}",
            f"{psi.max():.3g} (per mode {np.round(psi, 6).tolist()})",
            "widen the bounds, tune more parameters, raise n_gen/pop_size, or relax max_psi."))

    order = np.argsort(Ff[:, 0], kind="stable")
    Xf, Ff = Xf[order], Ff[order]
    ic = int(np.flatnonzero(order == ic)[0])
    tuned = spec.resolved().replace(**{p: float(v) for p, v in zip(params, values, strict=True)},
                                    name=_tuned_name(spec.name, params, len(f_t)))
    return _make_result(obj, tuned, params, stations, x0, lo, hi, values, psi,
                        10.0 ** Xf, Ff, ic, hist, method, seed, f_ref)


def _tuned_name(name: str, params, n_modes: int) -> str:
    """The tuned spec's name: the start's name without an "(untuned ...)" remark, plus what
    was tuned (a run-up file of the tuned model must not say "untuned")."""
    import re

    base = re.sub(r"\s*\((un)?tuned[^)]*\)", "", str(name)).strip() or "DMSDM"
    return f"{base} (tuned: {', '.join(params)} fitted to {n_modes} reference modes)"


def _make_result(obj, tuned, params, stations, x0, lo, hi, values, psi, front_x,
                 front_f, ic, hist, method, seed, f_ref) -> TuningResult:
    import xarray as xr

    from rotorlab.rotor.modal import mac as modal_mac

    n = obj.n_modes
    f0, s0, _ = obj.modes(x0)
    f1, s1, _ = obj.modes(values)
    tgt = obj.target_shapes
    mode = np.arange(1, n + 1)
    ds = xr.Dataset(
        {
            "initial_value": ("parameter", x0),
            "tuned_value": ("parameter", values),
            "lower": ("parameter", lo),
            "upper": ("parameter", hi),
            "target_freq_hz": ("mode", obj.target_freqs_hz),
            "initial_freq_hz": ("mode", f0[:n]),
            "tuned_freq_hz": ("mode", f1[:n]),
            "rel_freq_error": ("mode", (f1[:n] - obj.target_freqs_hz) / obj.target_freqs_hz),
            "mac": ("mode", np.diag(modal_mac(s1, tgt))),
            "initial_mac": ("mode", np.diag(modal_mac(s0, tgt))),
            "psi": ("mode", psi),
            "target_shape": (("mode", "station"), tgt.T),
            "initial_shape": (("mode", "station"), s0.T),
            "tuned_shape": (("mode", "station"), s1.T),
            "all_initial_freq_hz": ("model_mode", f0),
            "all_tuned_freq_hz": ("model_mode", f1),
            "reference_freq_hz": ("reference_mode", f_ref),
            "front_value": (("front_point", "parameter"), front_x),
            "front_psi": (("front_point", "mode"), front_f),
            "history_best_sum": ("generation", np.asarray(hist["sum"], float)),
            "history_best_max": ("generation", np.asarray(hist["max"], float)),
            "history_n_eval": ("generation", np.asarray(hist["n_eval"], np.int64)),
            "history_run": ("generation", np.asarray(hist["run"], np.int64)),
        },
        coords={"parameter": list(params), "mode": mode, "station": list(stations),
                "model_mode": np.arange(1, len(f1) + 1),
                "reference_mode": np.arange(1, len(f_ref) + 1),
                "front_point": np.arange(front_x.shape[0]),
                "generation": np.arange(len(hist["sum"]))},
        attrs={"method": method, "seed": int(seed), "compromise_rule": COMPROMISE_RULE,
               "freq_weight": obj.freq_weight,
               "freq_tol": -1.0 if obj.freq_tol is None else obj.freq_tol,
               "chosen_front_point": int(ic), "objective": "eq 3.13 per mode"},
    )
    return TuningResult(ds, spec=tuned)


#: Search effort used by :func:`tune_to_fe` unless overridden.
_FE_DEFAULTS = {"pop_size": 60, "n_gen": 120, "n_restarts": 3}


def tune_to_fe(dmsdm_spec: DmsdmSpec, fe_model, n_modes: int = 2, *,
               stations: Sequence[str] = STATIONS,
               fe_stations: Sequence[str] | None = None, direction: str = "v",
               freq_tol: float | None = 0.01, n_reference: int = 5, **kw) -> TuningResult:
    """Tune a DMSDM to the undamped modes of a finite-element rotor model.

    The FE modes of one bending plane are taken at the stations named like the DMSDM's
    (:func:`rotorlab.rotor.modal.modal_at_stations`), then :func:`tune_dmsdm` fits them.

    Parameters
    ----------
    dmsdm_spec : DmsdmSpec
        Starting discrete model.
    fe_model : LinearRotorModel
        The FE model (e.g. ``build_fe_model(RotorSpec.from_toml("chapter3_rotor.toml",
        section="rotor"))``).
    n_modes : int
        Number of modes fitted.
    stations : sequence of str
        DMSDM stations compared.
    fe_stations : sequence of str, optional
        The FE station names matching ``stations`` (default: the same names).
    direction : {"v", "u"}
        Bending plane of the FE modes (vertical by default).
    freq_tol : float or None
        Frequency tolerance constraint passed to :func:`tune_dmsdm` (-). The default 1 %
        keeps the first modes inside the 1.5 % goal of the issue while the shapes are fitted;
        ``None`` gives the unconstrained eq 3.13.
    n_reference : int
        Number of FE frequencies kept in ``reference_freq_hz`` for comparison (>= n_modes).
    **kw
        Further keyword arguments of :func:`tune_dmsdm` (``parameters``, ``bounds``,
        ``method``, ``seed``...). Unless given, ``pop_size``, ``n_gen`` and ``n_restarts``
        take the larger values of :data:`_FE_DEFAULTS` (60, 120, 3): fitting a real FE model
        is multi-modal (about 10 s on one core).

    Returns
    -------
    TuningResult
    """
    from rotorlab.rotor.modal import modal_at_stations

    stations = tuple(stations)
    fe_names = stations if fe_stations is None else tuple(fe_stations)
    if len(fe_names) != len(stations):
        raise ParameterError(message("The 'fe_stations'", f"{len(stations)} names, one per "
                                     "DMSDM station", list(fe_names),
                                     "list one FE station per compared DMSDM station."))
    if not (isinstance(n_reference, (int, np.integer)) and n_reference >= n_modes):
        raise ParameterError(message("The 'n_reference'", f"an integer >= n_modes = {n_modes}",
                                     n_reference, "give e.g. n_reference=5."))
    freqs, shapes = modal_at_stations(fe_model, fe_names, int(n_reference), direction=direction)
    for key, val in _FE_DEFAULTS.items():
        kw.setdefault(key, val)
    return tune_dmsdm(dmsdm_spec, freqs, shapes, n_modes=n_modes, stations=stations,
                      freq_tol=freq_tol, **kw)
