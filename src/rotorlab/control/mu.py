"""Structured singular value (mu): upper and lower bounds, mixed real/complex structures.

Block structure: a list of :class:`Block`. ``Block("complex", (m, n))`` is a full complex
``m x n`` block, ``Block("real", n)`` a repeated real scalar ``delta I_n`` and
``Block("scalar", n)`` a repeated complex scalar ``delta I_n``. ``Delta = diag(Delta_i)``
maps the outputs of ``M`` to its inputs, so ``M`` has ``sum n_i`` rows and ``sum m_i``
columns; ``mu(M) = 1 / min{ sigma_max(Delta) : det(I - M Delta) = 0 }``.

* Upper bound: SLICOT AB13MD (Fan-Tits-Doyle D,G scaling; full complex blocks and
  non-repeated real scalars) or an own D,G-scaling LMI solved with cvxpy (all block kinds,
  used as a second method in the tests).
* Lower bound: Packard-Doyle power iteration for the complex blocks, then a search over real
  parameters and complex-block phases; every lower bound is certified by an explicit
  destabilising perturbation ``Delta`` in the structure (returned), so
  ``lower <= mu <= upper`` always holds (to the ~1e-8 accuracy of AB13MD) and the gap is
  known. Limitation: for structures made *only* of real scalars a complex ``M`` rarely has
  a real eigenvalue for random real ``delta``, so the lower bound at a single frequency is
  often 0 (still valid, but useless); use
  :func:`rotorlab.control.mu_peak.real_stability_margin` (frequency-free: the smallest real
  perturbation putting a pole on the axis) for purely real uncertainty.
* Peak over frequency: :func:`mu_bounds` certifies the peak of the upper bound between the
  grid points (:func:`rotorlab.control.mu_peak.mu_peak`), refuses an unstable ``M`` and
  treats a lower bound above the upper bound as an error.

References
----------
Packard, A., Doyle, J. (1993). The complex structured singular value. Automatica 29, 71-109.
Fan, M. K. H., Tits, A. L., Doyle, J. C. (1991). Robustness in the presence of mixed
parametric uncertainty and unmodeled dynamics. IEEE Trans. Autom. Control 36, 25-38.
Young, P. M., Doyle, J. C. (1990). Computation of mu with real and complex uncertainties.
Proc. 29th IEEE CDC, 1230-1235.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from rotorlab.control import lti
from rotorlab.core.errors import ParameterError, message
from rotorlab.core.result import Result

__all__ = ["Block", "MuResult", "mu_bounds", "mu_lower", "mu_upper", "mu_upper_lmi"]


class Block(NamedTuple):
    """One uncertainty block: kind ``"complex"`` (full), ``"real"`` or ``"scalar"`` (repeated)."""

    kind: str
    size: object

    @property
    def shape(self) -> tuple[int, int]:
        """(rows m, columns n) of the block Delta_i."""
        if self.kind == "complex":
            s = self.size
            return (int(s), int(s)) if np.isscalar(s) else (int(s[0]), int(s[1]))
        return int(self.size), int(self.size)


def _check_blocks(blocks, shape):
    blocks = [b if isinstance(b, Block) else Block(*b) for b in blocks]
    for b in blocks:
        if b.kind not in ("complex", "real", "scalar"):
            raise ParameterError(message(f"Block kind {b.kind!r}", "'complex', 'real' or 'scalar'",
                                         b.kind, "use Block('complex', n) for a full block."))
        if min(b.shape) < 1:
            raise ParameterError(message("A block size", ">= 1", b.size, "give positive sizes."))
    rows = sum(b.shape[1] for b in blocks)     # M rows = Delta columns
    cols = sum(b.shape[0] for b in blocks)
    if (rows, cols) != tuple(shape):
        raise ParameterError(message("The block structure", f"sizes summing to M's shape {shape}",
                                     f"Delta columns {rows}, Delta rows {cols}",
                                     "list one Block per uncertainty channel group."))
    return blocks


def _square(M, blocks):
    """Pad non-square complex blocks with zero rows/columns (mu unchanged)."""
    if all(b.shape[0] == b.shape[1] for b in blocks):
        return M, blocks
    sizes = [max(b.shape) for b in blocks]
    N = sum(sizes)
    Mp = np.zeros((N, N), dtype=complex)
    ro = np.cumsum([0] + [b.shape[1] for b in blocks])
    co = np.cumsum([0] + [b.shape[0] for b in blocks])
    so = np.cumsum([0] + sizes)
    for i, bi in enumerate(blocks):
        for j, bj in enumerate(blocks):
            Mp[so[i]:so[i] + bi.shape[1], so[j]:so[j] + bj.shape[0]] = M[ro[i]:ro[i + 1], co[j]:co[j + 1]]
    new = [Block(b.kind, s) for b, s in zip(blocks, sizes, strict=True)]
    return Mp, new


def mu_upper(M, blocks) -> tuple[float, np.ndarray, np.ndarray]:
    """Upper bound of mu(M) by SLICOT AB13MD (D,G scaling).

    Parameters
    ----------
    M : ndarray of shape (n, n), complex
        Matrix (after padding non-square complex blocks).
    blocks : list of Block
        Full complex blocks and non-repeated real scalars (``Block("real", 1)``); use
        :func:`mu_upper_lmi` for repeated scalars.

    Returns
    -------
    bound : float
    d : ndarray of shape (n,)
        Diagonal D scaling (``sigma(D M D^-1)`` with G = 0).
    g : ndarray of shape (n,)
        Diagonal G scaling (real blocks).

    Examples
    --------
    >>> import numpy as np
    >>> M = np.array([[1.0, 2.0], [0.0, 1.0]])
    >>> round(mu_upper(M, [Block("complex", 2)])[0], 6)    # full block: sigma_max
    2.414214
    """
    from slycot import ab13md

    M = np.atleast_2d(np.asarray(M, dtype=complex))
    blocks = _check_blocks(blocks, M.shape)
    M, blocks = _square(M, blocks)
    for b in blocks:
        if b.kind == "scalar" or (b.kind == "real" and b.shape[0] > 1):
            raise ParameterError(message("A block for AB13MD", "full complex or a 1x1 real scalar",
                                         f"{b.kind} of size {b.size}",
                                         "use mu_upper_lmi for repeated scalars."))
    if not np.all(np.isfinite(M)):
        raise ParameterError(message("M", "finite", "NaN/inf entries", "check the system."))
    if M.shape == (1, 1) and blocks[0].kind == "real":
        z = M[0, 0]
        val = abs(z.real) if abs(z.imag) <= 1e-12 * max(abs(z), 1e-300) else 0.0
        return float(val), np.ones(1), np.zeros(1)
    nblock = np.array([b.shape[0] for b in blocks], dtype=int)
    itype = np.array([1 if b.kind == "real" else 2 for b in blocks], dtype=int)
    bound, d, g, _ = ab13md(M, nblock, itype)
    return float(bound), np.asarray(d), np.asarray(g)


def mu_upper_lmi(M, blocks, rtol: float = 1e-4) -> float:
    """Upper bound of mu(M) by the D,G-scaling LMI, bisection on beta (cvxpy, SCS/Clarabel).

    Feasibility of ``M^H D M + j (G M - M^H G) - beta^2 D <= 0`` with ``D > 0`` commuting with
    Delta (``d I`` for full blocks, a full Hermitian matrix for repeated scalars) and ``G``
    Hermitian, non-zero only on real blocks (Fan, Tits & Doyle 1991).

    Parameters
    ----------
    M : ndarray of shape (n, n)
    blocks : list of Block
    rtol : float
        Relative accuracy of the bisection.

    Returns
    -------
    float
    """
    import cvxpy as cp

    M = np.atleast_2d(np.asarray(M, dtype=complex))
    blocks = _check_blocks(blocks, M.shape)
    M, blocks = _square(M, blocks)
    n = M.shape[0]
    def emb(X):  # real embedding of a complex matrix: R(XY) = R(X) R(Y), R(X^H) = R(X)^T
        return np.block([[X.real, -X.imag], [X.imag, X.real]])

    # structured Hermitian D (and G) embedded as [[Sr, -Si], [Si, Sr]]
    def structured(kinds):
        Sr = [[None] * len(blocks) for _ in blocks]
        Si = [[None] * len(blocks) for _ in blocks]
        cons = []
        for i, bi in enumerate(blocks):
            for j, bj in enumerate(blocks):
                Sr[i][j] = np.zeros((bi.shape[0], bj.shape[0]))
                Si[i][j] = np.zeros((bi.shape[0], bj.shape[0]))
            sz = bi.shape[0]
            if bi.kind not in kinds:
                continue
            if bi.kind == "complex":
                d = cp.Variable()
                Sr[i][i] = d * np.eye(sz)
            else:
                r = cp.Variable((sz, sz), symmetric=True)
                Sr[i][i] = r
                if sz > 1:
                    q = cp.Variable((sz, sz))
                    cons.append(q == -q.T)
                    Si[i][i] = q
        R, Im = cp.bmat(Sr), cp.bmat(Si)
        return cp.bmat([[R, -Im], [Im, R]]), cons

    Demb, c1 = structured(("complex", "scalar", "real"))
    Gemb, c2 = structured(("real",)) if any(b.kind == "real" for b in blocks) else (np.zeros((2 * n, 2 * n)), [])
    beta2 = cp.Parameter(nonneg=True)
    Rm = emb(M)
    J = np.block([[np.zeros((n, n)), -np.eye(n)], [np.eye(n), np.zeros((n, n))]])
    L = Rm.T @ Demb @ Rm + J @ (Gemb @ Rm - Rm.T @ Gemb) - beta2 * Demb
    L = (L + L.T) / 2
    eye2 = np.eye(2 * n)
    prob = cp.Problem(cp.Minimize(0), c1 + c2 + [L << -1e-7 * eye2, Demb >> eye2,
                                                 Demb << 1e7 * eye2])

    def feasible(beta):
        import warnings

        beta2.value = beta**2
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", UserWarning)   # "may be inaccurate" -> infeasible
                prob.solve(solver=cp.CLARABEL)
        except Exception:  # noqa: BLE001 - solver failure counts as infeasible
            return False
        return prob.status == "optimal"

    hi = max(np.linalg.norm(M, 2), 1e-12) * (1 + 1e-6)
    lo = 0.0
    if not feasible(hi):
        return float(np.linalg.norm(M, 2))
    while hi - lo > rtol * hi:
        mid = 0.5 * (lo + hi)
        if feasible(mid):
            hi = mid
        else:
            lo = mid
    return float(hi)


def _delta_from_params(blocks, params):
    """Assemble block-diagonal Delta (m_i x n_i blocks) from per-block parameters."""
    rows = sum(b.shape[0] for b in blocks)
    cols = sum(b.shape[1] for b in blocks)
    Dl = np.zeros((rows, cols), dtype=complex)
    r = c = 0
    for b, p in zip(blocks, params, strict=True):
        m, n = b.shape
        Dl[r:r + m, c:c + n] = p if np.ndim(p) == 2 else p * np.eye(m)
        r += m
        c += n
    return Dl


def _rho_valid(MD, blocks, tol=1e-7):
    """Largest |lambda| of M Delta that can be made a destabilising real-positive eigenvalue."""
    lam = np.linalg.eigvals(MD)
    if all(b.kind != "real" for b in blocks):
        return float(np.max(np.abs(lam))) if lam.size else 0.0, None
    real = lam[np.abs(lam.imag) <= tol * np.maximum(np.abs(lam), 1e-300)]
    if real.size == 0:
        return 0.0, None
    i = np.argmax(np.abs(real))
    return float(abs(real[i])), real[i]


def mu_lower(M, blocks, n_iter: int = 60, n_random: int = 300, seed: int = 0):
    """Certified lower bound of mu(M) and the destabilising perturbation.

    Parameters
    ----------
    M : ndarray
        Matrix (rows = sum of block columns n_i, columns = sum of block rows m_i).
    blocks : list of Block
    n_iter : int
        Power-iteration steps (complex blocks).
    n_random : int
        Random candidates for real parameters and complex phases.
    seed : int
        Random seed.

    Returns
    -------
    lower : float
        ``max rho_R(M Delta)`` over the candidates tried (0 if none destabilises).
    Delta : ndarray or None
        Structured perturbation with ``sigma_max(Delta) = 1 / lower`` and
        ``det(I - M Delta) = 0`` (to rounding), or None when ``lower = 0``.

    Examples
    --------
    >>> import numpy as np
    >>> M = np.array([[0.5, 2.0], [0.0, 0.5]])
    >>> lo, D = mu_lower(M, [Block("scalar", 2)])          # repeated scalar: mu = rho(M)
    >>> round(lo, 6)
    0.5
    """
    M = np.atleast_2d(np.asarray(M, dtype=complex))
    blocks = _check_blocks(blocks, M.shape)
    rng = np.random.default_rng(seed)
    cand = []
    if any(b.kind != "real" for b in blocks):
        for start in range(3):
            cand.extend(_power_iteration(M, blocks, n_iter, rng, start))
    for _ in range(n_random):
        cand.append(_random_params(blocks, rng))
    best, best_params, best_lam = 0.0, None, None
    has_real = any(b.kind == "real" for b in blocks)
    for params in cand:
        variants = [params]
        if has_real and any(b.kind != "real" for b in blocks):
            for th in np.linspace(0, 2 * np.pi, 24, endpoint=False):
                variants.append([p if b.kind == "real" else p * np.exp(1j * th)
                                 for b, p in zip(blocks, params, strict=True)])
        for pr in variants:
            val, lam = _rho_valid(M @ _delta_from_params(blocks, pr), blocks)
            if val > best:
                best, best_params, best_lam = val, pr, lam
    if best <= 0:
        return 0.0, None
    Dl = _delta_from_params(blocks, best_params)
    lam = best_lam
    if lam is None:
        ev = np.linalg.eigvals(M @ Dl)
        lam = ev[np.argmax(np.abs(ev))]
        if all(b.kind != "real" for b in blocks):   # rotate so that the eigenvalue is real > 0
            Dl = Dl * np.exp(-1j * np.angle(lam))
            lam = abs(lam)
    Dl = Dl / lam                     # real lam may be negative: real blocks flip sign
    return float(best), Dl


def _random_params(blocks, rng):
    out = []
    for b in blocks:
        m, n = b.shape
        if b.kind == "real":
            out.append(float(rng.choice([-1.0, 1.0])) if rng.random() < 0.5 else float(rng.uniform(-1, 1)))
        elif b.kind == "scalar":
            out.append(np.exp(1j * rng.uniform(0, 2 * np.pi)))
        else:
            u = rng.normal(size=m) + 1j * rng.normal(size=m)
            v = rng.normal(size=n) + 1j * rng.normal(size=n)
            out.append(np.outer(u / np.linalg.norm(u), v.conj() / np.linalg.norm(v)))
    return out


def _align(blocks, a, w, ro, co):
    """Block parameters aligning Delta a with w (Packard-Doyle conditions)."""
    params = []
    for i, bl in enumerate(blocks):
        ai, wi = a[ro[i]:ro[i + 1]], w[co[i]:co[i + 1]]
        if bl.kind == "complex":
            den = max(np.linalg.norm(wi) * np.linalg.norm(ai), 1e-300)
            params.append(np.outer(wi, ai.conj()) / den)          # m_i x n_i, sigma = 1
        else:
            s = np.vdot(ai, wi)
            if bl.kind == "real":
                params.append(1.0 if s.real >= 0 else -1.0)
            else:
                params.append(s / abs(s) if abs(s) > 0 else 1.0)
    return params


def _power_iteration(M, blocks, n_iter, rng, start):
    """Packard-Doyle style power iteration; returns the block parameters of every iterate.

    ``a = M b``; ``z = Delta^H w``; ``w = M^H z``; ``b = Delta a`` with Delta re-aligned
    (``Delta_i = w_i a_i^H / (|w_i||a_i|)`` for full blocks, the phase of ``a_i^H w_i`` for
    scalars). Any iterate is a valid candidate: the bound is certified afterwards.
    """
    nr, nc = M.shape
    ro = np.cumsum([0] + [b.shape[1] for b in blocks])
    co = np.cumsum([0] + [b.shape[0] for b in blocks])
    b_vec = rng.normal(size=nc) + 1j * rng.normal(size=nc)
    w = rng.normal(size=nc) + 1j * rng.normal(size=nc)
    Mh = M.conj().T
    out = []
    for _ in range(n_iter):
        a = M @ b_vec
        a /= max(np.linalg.norm(a), 1e-300)
        params = _align(blocks, a, w, ro, co)
        z = _delta_from_params(blocks, params).conj().T @ w
        w = Mh @ z
        w /= max(np.linalg.norm(w), 1e-300)
        params = _align(blocks, a, w, ro, co)
        b_vec = _delta_from_params(blocks, params) @ a
        out.append(params)
    return out


class MuResult(Result):
    """mu bounds over frequency: variables ``upper``, ``lower``, ``dscale`` (block, omega).

    ``peak_upper`` is the certified peak (attribute ``peak_upper_certified``), which bounds
    mu between the grid points too; the grid maximum is within ``rtol`` of it.
    """

    def summary(self) -> dict:
        up, lo = self.data["upper"].values, self.data["lower"].values
        i = int(np.argmax(up))
        return {"kind": self.kind, "peak_upper": self.peak_upper, "peak_upper_grid": float(up.max()),
                "peak_lower": float(lo.max()),
                "certified": bool(self.data.attrs.get("certified", 0)),
                "n_refined": int(self.data.attrs.get("n_refined", 0)),
                "omega_peak_rad_s": float(self.data["omega"].values[i]),
                "gap_at_peak": float(up[i] - lo[i])}

    @property
    def peak_upper(self) -> float:
        """Peak upper bound: certified over all frequencies when ``certified`` (summary)."""
        return float(self.data.attrs.get("peak_upper_certified", self.data["upper"].values.max()))

    @property
    def peak_lower(self) -> float:
        return float(self.data["lower"].values.max())

    def plot(self, ax=None):
        import matplotlib.pyplot as plt

        if ax is None:
            _, ax = plt.subplots()
        w = self.data["omega"].values
        ax.semilogx(w, self.data["upper"].values, label="mu upper")
        ax.semilogx(w, self.data["lower"].values, "--", label="mu lower")
        ax.set_xlabel("frequency (rad/s)")
        ax.set_ylabel("mu")
        ax.legend()
        return ax


def mu_bounds(sys, blocks, omega=None, lower: bool = True, n_random: int = 60,
              rtol: float = 2e-3) -> MuResult:
    """Frequency sweep of the mu bounds of a stable system ``M(s)``, with a certified peak.

    For full complex blocks and 1x1 real scalars the peak of the upper bound is
    certified on the whole axis by :func:`rotorlab.control.mu_peak.mu_peak` (constant
    D,G scalings held over intervals bounded by Hamiltonian eigenvalues; gaps bisected), so
    a narrow real-mu peak between grid points cannot be missed; the points it adds are part
    of the returned grid.  Repeated scalars use :func:`mu_upper_lmi` on the grid only
    (``certified`` False in the summary).

    Parameters
    ----------
    sys : control.StateSpace
        Closed-loop interconnection seen by Delta (inputs w_Delta, outputs z_Delta); must be
        stable.
    blocks : list of Block
        Structure; repeated scalars use :func:`mu_upper_lmi` (slower, ``dscale`` = 1).
    omega : array_like, optional
        Grid (rad/s); default :func:`rotorlab.control.lti.default_grid` with 120 points.
    lower : bool
        Also compute certified lower bounds (slower).
    n_random : int
        Random candidates per frequency for the lower bound.
    rtol : float
        Relative margin of the certified peak over the grid peak (-).

    Returns
    -------
    MuResult
        ``upper``, ``lower`` (omega,), ``dscale`` (block, omega): the D-scale of each block
        normalised to the last block (1 there); attribute ``peak_upper`` is the certified
        peak.

    Raises
    ------
    UnstableError
        If ``sys`` is unstable (mu of an unstable M certifies nothing).
    ConvergenceError
        If a certified lower bound exceeds the certified upper bound (numerical failure:
        never reported as a number).
    ParameterError
        A static complex matrix (use :func:`mu_upper` / :func:`mu_lower` at one frequency);
        a real block on a complex-valued channel of it is named.
    """
    import xarray as xr

    from rotorlab.control.mu_peak import check_real_blocks, mu_peak
    from rotorlab.core.errors import ConvergenceError, UnstableError

    blocks = [b if isinstance(b, Block) else Block(*b) for b in blocks]
    if isinstance(sys, (np.ndarray, list, complex)) and np.iscomplexobj(np.asarray(sys)):
        check_real_blocks(sys, blocks)
        raise ParameterError(message("'sys'", "an LTI system with real coefficients", "a static "
                                     "complex matrix", "use mu_upper / mu_lower for one matrix."))
    sys = lti.as_ss(sys)
    if not lti.is_stable(sys):
        raise UnstableError(message("The system seen by Delta", "stable (mu bounds hold for a "
                                    "stable M only)", f"poles up to real part "
                                    f"{float(np.max(lti.poles(sys).real)):.4g}",
                                    "close the loop with a stabilising controller first."))
    _check_blocks(blocks, (sys.noutputs, sys.ninputs))
    w = lti.default_grid(sys, n=120) if omega is None else np.asarray(omega, float)
    use_lmi = any(b.kind == "scalar" or (b.kind == "real" and b.shape[0] > 1) for b in blocks)
    certified, n_ref = False, 0
    if not use_lmi:
        pk = mu_peak(sys, blocks, omega=w, rtol=rtol)
        extra = pk.omega[~np.isin(pk.omega, w)]
        extra = extra[extra > 0] if np.all(w > 0) else extra
        w = np.unique(np.concatenate([w, extra]))
        certified, n_ref = True, pk.n_refined
    H = lti.freq_response(sys, w)
    up = np.zeros(w.size)
    lo = np.zeros(w.size)
    dsc = np.ones((len(blocks), w.size))
    sq_sizes = [max(b.shape) for b in blocks]
    so = np.cumsum([0] + sq_sizes)
    for k in range(w.size):
        if use_lmi:                      # repeated scalars: own LMI, no D-scales returned
            up[k] = mu_upper_lmi(H[k], blocks, rtol=1e-3)
        else:
            up[k], d, _ = mu_upper(H[k], blocks)
            dn = np.array([d[so[i]] for i in range(len(blocks))])
            dsc[:, k] = dn / dn[-1]
        if lower:
            lo[k] = mu_lower(H[k], blocks, n_iter=25, n_random=n_random, seed=k)[0]
    peak = max(float(pk.peak), float(up.max())) if certified else float(up.max())
    if lo.max() > peak * (1 + 1e-6) + 1e-12:
        raise ConvergenceError(message("The mu bounds", "lower <= upper", f"certified lower "
                                       f"{lo.max():.6g} above upper {peak:.6g}",
                                       "report this system: the upper-bound computation failed."))
    ds = xr.Dataset({"upper": ("omega", up), "lower": ("omega", lo),
                     "dscale": (("block", "omega"), dsc)},
                    coords={"omega": w, "block": np.arange(len(blocks))},
                    attrs={"peak_upper_certified": peak, "certified": int(certified),
                           "n_refined": int(n_ref)})
    return MuResult(ds)
