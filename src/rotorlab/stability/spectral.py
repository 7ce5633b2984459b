"""Spectral (Chebyshev) collocation methods for delay systems.

Two discretisations, both with spectral (faster than any power of 1/p) convergence for
smooth coefficients:

1. **Monodromy collocation** for periodic systems whose delay equals the period (milling
   with uniform pitch: ``tau = T``; turning/boring with a periodic width of cut:
   ``tau = T``), after Butcher, Ma, Bueler, Averina & Szabo (2004), IJNME 59, 895-922
   ("Stability of linear time-periodic delay-differential equations via Chebyshev
   polynomials") and the pseudo-spectral monodromy discretisation of Breda, Maset &
   Vermiglio (2012), SIAM J. Numer. Anal. 50, 1456-1483. The period is split at the
   coefficient breakpoints (tooth entry/exit); on each piece where the delayed coupling is
   active the solution is collocated at ``p + 1`` Chebyshev-Lobatto nodes; on a piece where
   it vanishes identically (the tool out of the cut) the ODE ``x' = A x`` is solved exactly
   by a matrix exponential, and no history is stored for it. Since ``tau = T``, the delayed
   values on an active piece are the node values of the same piece one period earlier, so
   the discrete monodromy maps ``[x(0), y at the active nodes]`` to itself: dimension
   ``n + r p n_active`` (for 5 % immersion milling with p = 10: 24, against 84 for a
   uniform m = 40 semi-discretization whose grid puts only 6 points in the cut).
   Error: exponential in ``p`` (``tests/stability/test_spectral.py``).

2. **Infinitesimal-generator collocation** for autonomous systems with any number of
   delays: Breda, Maset & Vermiglio (2005), SIAM J. Sci. Comput. 27, 482-495. The generator
   of the solution semigroup on ``C([-tau_max, 0])`` is collocated at ``N + 1``
   Chebyshev nodes; its eigenvalues approximate the rightmost characteristic roots with
   spectral accuracy.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.linalg import expm

from rotorlab.core.errors import ParameterError, message

__all__ = [
    "cheb_nodes",
    "diff_matrix",
    "CollocationLayout",
    "collocation_system",
    "monodromy",
    "dominant_multipliers",
    "multipliers",
    "generator_matrix",
    "generator_eigenvalues",
    "operator_bytes",
    "check_operator_memory",
    "MAX_OPERATOR_BYTES",
]

#: Largest working memory (bytes) a collocation operator may take before it is built
#: (override with the environment variable ``ROTORLAB_MAX_OPERATOR_BYTES``).
MAX_OPERATOR_BYTES = 2.0 * 2**30


def operator_bytes(n: int, r: int, p: int, n_active: int = 1, n_idle: int = 0) -> float:
    """Working memory (bytes) of one monodromy collocation: ``G`` (nX x nX), ``F`` and ``X``
    (nX x N) and the LU copy of ``G``, in float64.

    ``nX = n (p n_active + n_idle)``, ``N = n + r p n_active`` (see :meth:`CollocationLayout.assemble`).

    Examples
    --------
    >>> round(operator_bytes(17, 3, 9000) / 2**30)   # a fractional controller at p = 9000
    410
    """
    nX = n * (p * n_active + n_idle)
    N = n + r * p * n_active
    return 8.0 * (2.0 * nX * nX + 2.0 * nX * N)


def check_operator_memory(n: int, r: int, p: int, n_active: int = 1, n_idle: int = 0,
                          what: str = "The spectral collocation operator") -> float:
    """Raise a :class:`ParameterError` *before* building an operator that will not fit.

    Returns the estimate (bytes) when it fits the budget :data:`MAX_OPERATOR_BYTES`.
    """
    import os

    need = operator_bytes(n, r, p, n_active, n_idle)
    budget = float(os.environ.get("ROTORLAB_MAX_OPERATOR_BYTES", MAX_OPERATOR_BYTES))
    if need > budget:
        raise ParameterError(message(
            what, f"at most {budget / 2**30:.3g} GiB (ROTORLAB_MAX_OPERATOR_BYTES)",
            f"{need / 2**30:.3g} GiB for n = {n} states, p = {p} collocation intervals x "
            f"{n_active} active pieces",
            "give a smaller 'order'/'resolution', use method 'sd1' (semi-discretization, memory "
            "n + r m), or 'exact'/'tlusty' for an autonomous model."))
    return need


def cheb_nodes(a: float, b: float, p: int) -> np.ndarray:
    """``p + 1`` Chebyshev-Lobatto nodes on ``[a, b]``, increasing from ``a`` to ``b``."""
    return a + (b - a) * (1 - np.cos(np.pi * np.arange(p + 1) / p)) / 2


def _bary_weights(p: int) -> np.ndarray:
    w = (-1.0) ** np.arange(p + 1)
    w[0] *= 0.5
    w[-1] *= 0.5
    return w


def diff_matrix(a: float, b: float, p: int) -> np.ndarray:
    """Differentiation matrix on the nodes :func:`cheb_nodes` (barycentric form, Berrut &
    Trefethen 2004), shape ``(p + 1, p + 1)``.

    Examples
    --------
    >>> t = cheb_nodes(0.0, 2.0, 6)
    >>> bool(np.allclose(diff_matrix(0.0, 2.0, 6) @ t**3, 3 * t**2))
    True
    """
    x = cheb_nodes(a, b, p)
    w = _bary_weights(p)
    dx = x[:, None] - x[None, :]
    np.fill_diagonal(dx, 1.0)
    D = (w[None, :] / w[:, None]) / dx
    np.fill_diagonal(D, 0.0)
    np.fill_diagonal(D, -D.sum(axis=1))
    return D


def _lagrange_row(nodes: np.ndarray, w: np.ndarray, s: float) -> np.ndarray:
    """Values of the Lagrange basis on ``nodes`` (barycentric weights ``w``) at ``s``."""
    d = s - nodes
    hit = np.abs(d) < 1e-14 * max(1.0, np.abs(nodes).max())
    if hit.any():
        row = np.zeros_like(nodes)
        row[np.argmax(hit)] = 1.0
        return row
    c = w / d
    return c / c.sum()


# ---------------------------------------------------------------------------------------------
# Monodromy collocation (periodic, tau = T)
# ---------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class CollocationLayout:
    """Pieces of the period and the collocation nodes on the active ones.

    Attributes
    ----------
    T : float
        Period (s).
    edges : ndarray of shape (n_piece + 1,)
        Piece boundaries (s), from 0 to ``T``.
    active : ndarray of bool, shape (n_piece,)
        Whether the delayed coupling is active on each piece.
    p : int
        Collocation intervals per active piece (``p + 1`` nodes).
    """

    T: float
    edges: np.ndarray
    active: np.ndarray
    p: int

    @property
    def n_active(self) -> int:
        """Number of active pieces."""
        return int(self.active.sum())

    def node_times(self, inset: float = 1e-9) -> np.ndarray:
        """Collocated node times (s) of all active pieces (nodes 1..p), shape ``(n_active p,)``.

        The end node of each piece is moved inside by ``inset`` times the piece length so that
        coefficients that jump at a breakpoint are evaluated by their limit from inside the
        piece (tooth exit).
        """
        out = []
        for q in range(self.active.size):
            if self.active[q]:
                a, b = self.edges[q], self.edges[q + 1]
                t = cheb_nodes(a, b, self.p)[1:]
                t[-1] = b - inset * (b - a)
                out.append(t)
        return np.concatenate(out) if out else np.zeros(0)

    def idle_lengths(self) -> np.ndarray:
        """Durations (s) of the idle pieces."""
        return np.diff(self.edges)[~self.active]

    def idle_midpoints(self) -> np.ndarray:
        """Mid times (s) of the idle pieces."""
        mid = 0.5 * (self.edges[1:] + self.edges[:-1])
        return mid[~self.active]

    def assemble(self, A_nodes, Bd_nodes, E_idle, n: int):
        """Global collocation system ``G X = F z`` (batched over leading dimensions).

        Parameters
        ----------
        A_nodes : ndarray of shape (..., n_active p, n, n)
            ``A`` at :meth:`node_times` (1/s).
        Bd_nodes : ndarray of shape (..., n_active p, n, r)
            Delayed factor at the node times (1/s).
        E_idle : ndarray of shape (..., n_idle, n, n)
            Transition matrices of the idle pieces.
        n : int
            State dimension.

        Returns
        -------
        G : ndarray of shape (..., nX, nX)
        F : ndarray of shape (..., nX, n + r n_active p)
        """
        p = self.p
        r = Bd_nodes.shape[-1]
        batch = np.broadcast_shapes(A_nodes.shape[:-3], Bd_nodes.shape[:-3], E_idle.shape[:-3])
        n_act, n_idle = self.n_active, int((~self.active).sum())
        nX = n * (p * n_act + n_idle)
        N = n + r * p * n_act
        G = np.zeros(batch + (nX, nX))
        F = np.zeros(batch + (nX, N))
        eye = np.eye(n)
        row = 0           # also the unknown offset (square system, pieces in order)
        prev = None       # unknown offset of the previous piece's end value; None: x(0) from z
        a_i = i_idle = 0
        for q in range(self.active.size):
            if self.active[q]:
                D = diff_matrix(self.edges[q], self.edges[q + 1], p)
                blk = slice(row, row + n * p)
                G[..., blk, blk] += np.kron(D[1:, 1:], eye)
                # block diagonal -A_k and the delayed blocks Bd_k, by index arrays (vectorised)
                k_, a_, b_ = np.meshgrid(np.arange(p), np.arange(n), np.arange(n), indexing="ij")
                G[..., (row + n * k_ + a_).ravel(), (row + n * k_ + b_).ravel()] -= \
                    np.broadcast_to(A_nodes[..., a_i * p:(a_i + 1) * p, :, :],
                                    batch + (p, n, n)).reshape(batch + (p * n * n,))
                c0 = n + r * a_i * p
                k_, a_, b_ = np.meshgrid(np.arange(p), np.arange(n), np.arange(r), indexing="ij")
                F[..., (row + n * k_ + a_).ravel(), (c0 + r * k_ + b_).ravel()] += \
                    np.broadcast_to(Bd_nodes[..., a_i * p:(a_i + 1) * p, :, :],
                                    batch + (p, n, r)).reshape(batch + (p * n * r,))
                if prev is None:
                    F[..., blk, :n] -= np.kron(D[1:, :1], eye)
                else:
                    G[..., blk, prev:prev + n] += np.kron(D[1:, :1], eye)
                prev = row + n * (p - 1)
                row += n * p
                a_i += 1
            else:
                rk = slice(row, row + n)
                G[..., rk, rk] += eye
                E = E_idle[..., i_idle, :, :]
                if prev is None:
                    F[..., rk, :n] += E
                else:
                    G[..., rk, prev:prev + n] -= E
                prev = row
                row += n
                i_idle += 1
        return G, F

    def monodromy_from_solution(self, X: np.ndarray, Cd: np.ndarray) -> np.ndarray:
        """``U = S X``: ``X = G^-1 F`` (..., nX, N) -> monodromy (..., N, N)."""
        n = Cd.shape[1]
        p = self.p
        parts = [X[..., -n:, :]]
        row = 0
        for q in range(self.active.size):
            if self.active[q]:
                blk = X[..., row:row + n * p, :]
                blk = blk.reshape(blk.shape[:-2] + (p, n, blk.shape[-1]))
                y = np.einsum("rn,...knN->...krN", Cd, blk)
                parts.append(y.reshape(y.shape[:-3] + (p * Cd.shape[0], y.shape[-1])))
                row += n * p
            else:
                row += n
        return np.concatenate(parts, axis=-2)


def _layout(system, p: int, active=None) -> CollocationLayout:
    if int(p) != p or p < 2:
        raise ParameterError(message("The collocation order 'p'", "an integer >= 2", p, "give e.g. p=12."))
    if system.is_autonomous:
        T = float(system.delays.max())
        edges = np.array([0.0, T])
    else:
        T = float(system.period)
        edges = np.asarray(system.breakpoints, float)
    if system.n_delay != 1 or abs(system.delays[0] - T) > 1e-9 * T:
        raise ParameterError(message("The monodromy collocation", "a single delay equal to the period",
                                     f"delays {system.delays.tolist()}, period {T}",
                                     "use method='sd1'/'fd1' (any delays) or generator_eigenvalues "
                                     "for an autonomous system."))
    if active is None:
        if system.is_autonomous:
            active = np.array([bool(np.any(system.Bd_const != 0))])
        else:
            act = []
            for q in range(edges.size - 1):
                ts = edges[q] + (edges[q + 1] - edges[q]) * np.linspace(0.02, 0.98, 7)
                Bd = system.Bd(ts)
                A = system.A(ts)
                act.append(bool(np.any(Bd != 0) or not np.allclose(A, A[3], rtol=1e-12, atol=0)))
            active = np.array(act)
    return CollocationLayout(T, edges, np.asarray(active, bool), int(p))


def collocation_system(system, p: int = 12):
    """The collocation system ``G X = F z`` of :func:`monodromy` and its layout.

    Returns
    -------
    G : ndarray of shape (nX, nX)
    F : ndarray of shape (nX, N)
    layout : CollocationLayout
    """
    lay = _layout(system, p)
    n = system.n
    check_operator_memory(n, system.r, lay.p, lay.n_active, int((~lay.active).sum()))
    t = lay.node_times()
    if system.is_autonomous:
        A = np.broadcast_to(system.A_const, (t.size, n, n))
        Bd = np.broadcast_to(system.Bd_const[0], (t.size, n, system.r))
    else:
        A = system.A(t) if t.size else np.zeros((0, n, n))
        Bd = system.Bd(t)[:, 0] if t.size else np.zeros((0, n, system.r))
    L = lay.idle_lengths()
    if L.size:
        Am = system.A(lay.idle_midpoints()) if not system.is_autonomous else \
            np.broadcast_to(system.A_const, (L.size, n, n))
        E = expm(Am * L[:, None, None])
    else:
        E = np.zeros((0, n, n))
    G, F = lay.assemble(A, Bd, E, n)
    return G, F, lay


def monodromy(system, p: int = 12) -> np.ndarray:
    """Monodromy matrix by piecewise Chebyshev collocation (delay = period).

    Parameters
    ----------
    system : DelaySystem
        Periodic system with one delay equal to its period, or an autonomous system with one
        delay (then ``T = tau``).
    p : int
        Collocation intervals per active piece.

    Returns
    -------
    ndarray of shape (n + r p n_active, n + r p n_active)

    Examples
    --------
    >>> from rotorlab.stability.system import DelaySystem
    >>> s = DelaySystem.constant([[0.0]], [[[-1.0]]], [1.0])   # x' = -x(t-1)
    >>> bool(np.abs(np.linalg.eigvals(monodromy(s, 10))).max() < 1)
    True
    """
    G, F, lay = collocation_system(system, p)
    X = np.linalg.solve(G, F)
    return lay.monodromy_from_solution(X, system.Cd)


def dominant_multipliers(system, p: int = 12, k: int = 4, dense_below: int = 160) -> np.ndarray:
    """The ``k`` largest-modulus multipliers (sorted), matrix-free for large discretisations.

    For a monodromy dimension ``N >= dense_below`` the collocation matrix is LU-factorised once
    and ARPACK (implicitly restarted Arnoldi, ``scipy.sparse.linalg.eigs``) runs on
    ``v -> S G^-1 F v`` without forming the monodromy: ``O(nX^3/3 + iters nX^2)`` instead of
    ``O(nX^2 N + 10 N^3)``. Falls back to dense eigenvalues if ARPACK does not converge.
    """
    from scipy.linalg import lu_factor, lu_solve
    from scipy.sparse.linalg import ArpackNoConvergence, LinearOperator, eigs

    G, F, lay = collocation_system(system, p)
    N = F.shape[1]
    Cd = system.Cd
    if N < dense_below:
        mu = np.linalg.eigvals(lay.monodromy_from_solution(np.linalg.solve(G, F), Cd))
    else:
        lu = lu_factor(G, check_finite=False)

        def mv(v):
            X = lu_solve(lu, F @ np.asarray(v).reshape(-1), check_finite=False)
            return lay.monodromy_from_solution(X[:, None], Cd)[:, 0]

        op = LinearOperator((N, N), matvec=mv, dtype=float)
        try:
            mu = eigs(op, k=min(k, N - 2), which="LM", ncv=min(N - 1, max(2 * k + 1, 24)),
                      tol=1e-12, return_eigenvectors=False, maxiter=50 * N)
        except ArpackNoConvergence:
            mu = np.linalg.eigvals(lay.monodromy_from_solution(np.linalg.solve(G, F), Cd))
    mu = mu[np.argsort(-np.abs(mu))]
    return mu[:k]


def multipliers(system, p: int = 12) -> np.ndarray:
    """Characteristic multipliers (sorted by decreasing modulus).

    Periodic systems: eigenvalues of :func:`monodromy`. Autonomous systems:
    ``exp(lambda tau_max)`` of the generator eigenvalues (:func:`generator_eigenvalues`).
    """
    if system.is_autonomous and (system.n_delay > 1):
        lam = generator_eigenvalues(system, p)
        mu = np.exp(lam * system.delays.max())
    else:
        mu = np.linalg.eigvals(monodromy(system, p))
    return mu[np.argsort(-np.abs(mu))]


# ---------------------------------------------------------------------------------------------
# Infinitesimal generator (autonomous, any delays)
# ---------------------------------------------------------------------------------------------
def generator_matrix(system, N: int = 20) -> np.ndarray:
    """Collocated infinitesimal generator (Breda, Maset & Vermiglio 2005).

    Parameters
    ----------
    system : DelaySystem
        Autonomous system.
    N : int
        Chebyshev intervals on ``[-tau_max, 0]``.

    Returns
    -------
    ndarray of shape (n (N + 1), n (N + 1))
    """
    if not system.is_autonomous:
        raise ParameterError(message("The generator collocation", "an autonomous DelaySystem",
                                     "a periodic one", "use monodromy collocation for periodic systems."))
    if int(N) != N or N < 2:
        raise ParameterError(message("'N'", "an integer >= 2", N, "give e.g. N=20."))
    n = system.n
    tm = float(system.delays.max())
    # nodes theta_0 = 0 > ... > theta_N = -tau_max  (mirror of cheb_nodes on [-tm, 0])
    theta = -cheb_nodes(0.0, tm, N)
    D = -diff_matrix(0.0, tm, N)     # d/dtheta with theta = -s
    w = _bary_weights(N)
    Ad = system.Bd_const @ system.Cd  # (nd, n, n)
    G = np.kron(D, np.eye(n))
    G[:n, :] = 0.0
    G[:n, :n] = system.A_const
    for j, tau in enumerate(system.delays):
        ell = _lagrange_row(theta, w, -tau)
        G[:n, :] += np.kron(ell[None, :], Ad[j])
    return G


def generator_eigenvalues(system, N: int = 20) -> np.ndarray:
    """Approximate characteristic roots (1/s), sorted by decreasing real part.

    Examples
    --------
    >>> from rotorlab.stability.system import DelaySystem
    >>> from scipy.special import lambertw
    >>> s = DelaySystem.constant([[-1.0]], [[[-2.0]]], [1.0])
    >>> lam = generator_eigenvalues(s, 24)[0]
    >>> exact = -1.0 + lambertw(-2.0 * np.exp(1.0), 0)
    >>> bool(abs(lam.real - exact.real) < 1e-8)
    True
    """
    lam = np.linalg.eigvals(generator_matrix(system, N))
    return lam[np.argsort(-lam.real)]
