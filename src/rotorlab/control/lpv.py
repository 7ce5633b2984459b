"""Gain scheduling: interpolated loop-shaping controllers and polytopic LPV H-infinity by LMIs.

* :class:`ScheduledNcf` -- the thesis's interpolated gain-scheduled loop shaping (IGSLS,
  ch. 6.3.3, eq. 6.19) done in a realisation where interpolation is meaningful: the
  **observer form** of the Glover-McFarlane controller (:func:`rotorlab.control.ncf.
  ncf_observer_gains`). The controller state is an estimate of the shaped plant's state in
  the plant's own (physical) coordinates, so the gains ``Fo(theta)``, ``H(theta)`` designed
  on a parameter grid are interpolated (piecewise linear) and combined with the plant
  matrices at the current ``theta``. Interpolating the matrices of independently computed
  central controllers would mix unrelated state coordinates.
* :func:`polytopic_output_feedback` -- polytopic LPV H-infinity output feedback (thesis
  eq. 7.29-7.34, Apkarian & Gahinet 1995) in the change-of-variables form of Scherer,
  Gahinet & Chilali (1997): common ``X, Y`` and vertex ``(A^, B^, C^, D^)``; with B2, C2, D12,
  D21 parameter independent the reconstructed vertex controllers combine with the *same*
  convex weights as the plant (eq. 7.33-7.34), and quadratic H-infinity performance holds
  on the whole polytope.
* :func:`polytopic_state_feedback` -- H-infinity state feedback ``u = K x`` for a polytope of
  plants (thesis eq. 7.29-7.31) with a common Lyapunov matrix: the bounded-real-lemma LMI
  on every vertex (quadratic stability, valid for arbitrarily fast parameter variation).
  With ``scheduled=True`` a vertex gain ``K_i = Y_i Q^-1`` is returned (the controller is
  the same convex combination of the vertex gains as the plant, eq. 7.33-7.34; this needs
  a parameter-independent B2).

References
----------
Scherer, C., Gahinet, P., Chilali, M. (1997). Multiobjective output-feedback control via
LMI optimization. IEEE Trans. Autom. Control 42, 896-911.
Apkarian, P., Gahinet, P. (1995). A convex characterization of gain-scheduled H-infinity
controllers. IEEE Trans. Autom. Control 40, 853-864.
Boyd, S., El Ghaoui, L., Feron, E., Balakrishnan, V. (1994). Linear Matrix Inequalities in
System and Control Theory. SIAM, sec. 7.2 (polytopic state feedback).
Skogestad, S., Postlethwaite, I. (2005). Multivariable Feedback Control, sec. 9.4.3
(observer form of the loop-shaping controller, for scheduling).
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np

from rotorlab.control import lti, ncf
from rotorlab.core.errors import ConvergenceError, ParameterError, message

__all__ = ["PolytopicOFResult", "PolytopicResult", "ScheduledNcf", "polytopic_output_feedback",
           "polytopic_state_feedback"]


class ScheduledNcf:
    """Loop-shaping controller scheduled on a 1-D parameter by interpolating observer gains.

    Parameters
    ----------
    plant : callable
        ``plant(theta) -> control.StateSpace`` with the same state coordinates for every theta.
    grid : array_like of shape (n_grid,)
        Design points (parameter unit), increasing.
    W1, W2 : LTI or float, optional
        Shaping weights (fixed).
    factor : float
        ``gamma = factor * gamma_min`` at each design point.

    Examples
    --------
    >>> import control
    >>> sched = ScheduledNcf(lambda k: control.ss([[0, 1], [-k, -0.1]], [[0], [1]], [[1, 0]], 0),
    ...                      grid=[1.0, 4.0])
    >>> bool(sched.margin(2.5) > 0)
    True
    """

    def __init__(self, plant, grid, W1=None, W2=None, factor: float = 1.2):
        self.plant = plant
        self.grid = np.asarray(grid, float)
        if self.grid.ndim != 1 or self.grid.size < 2 or np.any(np.diff(self.grid) <= 0):
            raise ParameterError(message("'grid'", "an increasing sequence of >= 2 values",
                                         grid, "give the design points in increasing order."))
        self.W1, self.W2, self.factor = W1, W2, factor
        self.Fo, self.H, self.gamma, self.b_design = [], [], [], []
        for th in self.grid:
            Gs = self._shaped(th)
            g = factor * ncf.ncf_gamma_min(Gs)
            Fo, H = ncf.ncf_observer_gains(Gs, g)
            self.Fo.append(Fo)
            self.H.append(H)
            self.gamma.append(g)
            self.b_design.append(1.0 / g)

    def _shaped(self, theta):
        G = lti.as_ss(self.plant(theta), "plant(theta)")
        W1 = lti.as_ss(np.eye(G.ninputs) if self.W1 is None else self.W1, "W1")
        W2 = lti.as_ss(np.eye(G.noutputs) if self.W2 is None else self.W2, "W2")
        return lti.as_ss(W2 * G * W1)

    def gains(self, theta):
        """Interpolated ``(Fo, H)`` at ``theta`` (piecewise linear in the grid)."""
        if not (self.grid[0] <= theta <= self.grid[-1]):
            raise ParameterError(message("'theta'", f"in [{self.grid[0]:g}, {self.grid[-1]:g}]",
                                         theta, "stay inside the design grid (no extrapolation)."))
        i = min(int(np.searchsorted(self.grid, theta, side="right")) - 1, self.grid.size - 2)
        t = (theta - self.grid[i]) / (self.grid[i + 1] - self.grid[i])
        Fo = (1 - t) * self.Fo[i] + t * self.Fo[i + 1]
        H = (1 - t) * self.H[i] + t * self.H[i + 1]
        return Fo, H

    def shaped_controller(self, theta):
        """Observer-form controller of the shaped plant at ``theta`` (positive feedback)."""
        import control

        Gs = self._shaped(theta)
        Fo, H = self.gains(theta)
        A, B, C = (np.asarray(getattr(Gs, k), float) for k in "ABC")
        return control.ss(A + B @ Fo + H @ C, -H, Fo, np.zeros((B.shape[1], C.shape[0])))

    def controller(self, theta, feedback: str = "negative"):
        """Controller at ``theta``: ``K = -W1 Ks W2`` for ``u = -K y`` (default, negative
        feedback) or, with ``feedback="positive"`` (MATLAB's ``ncfsyn`` convention),
        ``K = W1 Ks W2`` for ``u = +K y``."""
        if feedback not in ("negative", "positive"):
            raise ParameterError(message("'feedback'", "'negative' or 'positive'", feedback,
                                         "pick one."))
        G = lti.as_ss(self.plant(theta))
        W1 = lti.as_ss(np.eye(G.ninputs) if self.W1 is None else self.W1)
        W2 = lti.as_ss(np.eye(G.noutputs) if self.W2 is None else self.W2)
        K = W1 * self.shaped_controller(theta) * W2
        return lti.as_ss(K if feedback == "positive" else -K)

    def margin(self, theta) -> float:
        """Verified ``b(Gs(theta), Ks(theta))`` of the interpolated controller (-)."""
        return ncf.ncf_margin(self._shaped(theta), self.shaped_controller(theta), positive=True)


@dataclass(frozen=True)
class PolytopicResult:
    """Polytopic state-feedback design.

    Attributes
    ----------
    K : ndarray of shape (nu, n) or list of them
        Common gain (or vertex gains when scheduled), ``u = K x``.
    gamma : float
        Guaranteed H-infinity bound on the whole polytope.
    Q : ndarray of shape (n, n)
        Common Lyapunov matrix (inverse of ``P``).
    """

    K: object
    gamma: float
    Q: np.ndarray

    def gain(self, weights):
        """Gain for convex weights ``p_i`` of the vertices (scheduled case)."""
        if isinstance(self.K, list):
            p = np.asarray(weights, float)
            return sum(pi * Ki for pi, Ki in zip(p, self.K, strict=True))
        return self.K


def polytopic_state_feedback(vertices, gamma: float | None = None, scheduled: bool = False,
                             eps: float = 1e-6) -> PolytopicResult:
    """H-infinity state feedback for a polytope of plants by the bounded-real-lemma LMI.

    For every vertex ``(A, B1, B2, C1, D11, D12)``, with ``Q > 0`` common and ``Y`` common
    (or ``Y_i`` per vertex when ``scheduled``):

        [[A Q + Q A^T + B2 Y + Y^T B2^T, B1, (C1 Q + D12 Y)^T],
         [B1^T, -gamma I, D11^T],
         [C1 Q + D12 Y, D11, -gamma I]] < 0

    then ``K = Y Q^-1``; ``gamma`` is minimised when not given.

    Parameters
    ----------
    vertices : list of tuple of ndarray
        ``(A, B1, B2, C1, D11, D12)`` at each vertex.
    gamma : float, optional
        Fixed level (feasibility problem).
    scheduled : bool
        Vertex-dependent gains (requires the same B2 and D12 at every vertex).
    eps : float
        Strictness margin of the LMIs.

    Returns
    -------
    PolytopicResult

    Raises
    ------
    ConvergenceError
        If the LMIs are infeasible (no common quadratic Lyapunov function at this gamma,
        e.g. a vertex that cannot be stabilised) -- with the solver status.
    """
    import cvxpy as cp

    if not vertices:
        raise ParameterError(message("'vertices'", "a non-empty list", vertices, "give the polytope."))
    verts = [tuple(np.atleast_2d(np.asarray(m, float)) for m in v) for v in vertices]
    A0, B10, B20, C10, D110, D120 = verts[0]
    n, nw, nu, nz = A0.shape[0], B10.shape[1], B20.shape[1], C10.shape[0]
    for v in verts:
        shapes = tuple(x.shape for x in v)
        if shapes != ((n, n), (n, nw), (n, nu), (nz, n), (nz, nw), (nz, nu)):
            raise ParameterError(message("A vertex", "matrices shaped like the first vertex",
                                         shapes, "use one state/input/output ordering."))
    if scheduled and any(not (np.allclose(v[2], B20) and np.allclose(v[5], D120)) for v in verts):
        raise ParameterError(message("B2/D12 for a scheduled polytopic gain", "the same at every vertex",
                                     "parameter-dependent B2 or D12",
                                     "use scheduled=False (one robust gain) or filter the input."))
    Q = cp.Variable((n, n), symmetric=True)
    Ys = [cp.Variable((nu, n)) for _ in verts] if scheduled else [cp.Variable((nu, n))] * len(verts)
    g = cp.Variable(nonneg=True) if gamma is None else float(gamma)
    cons = [Q >> eps * np.eye(n)]
    for (A, B1, B2, C1, D11, D12), Y in zip(verts, Ys, strict=True):
        blk = cp.bmat([
            [A @ Q + Q @ A.T + B2 @ Y + Y.T @ B2.T, B1, (C1 @ Q + D12 @ Y).T],
            [B1.T, -g * np.eye(nw), D11.T],
            [C1 @ Q + D12 @ Y, D11, -g * np.eye(nz)],
        ])
        blk = (blk + blk.T) / 2
        cons.append(blk << -eps * np.eye(n + nw + nz))
    prob = cp.Problem(cp.Minimize(g if gamma is None else 0), cons)
    try:
        prob.solve(solver=cp.CLARABEL)
    except cp.error.SolverError as exc:
        raise ConvergenceError(message(
            "The polytopic H-infinity LMIs", "solvable", f"a solver failure ({exc})",
            "check that every vertex is stabilisable (B2 non-zero where A is unstable), "
            "raise gamma or shrink the parameter box.")) from exc
    if prob.status not in ("optimal",):
        raise ConvergenceError(message(
            "The polytopic H-infinity LMIs", "feasible",
            f"solver status {prob.status!r}" + ("" if gamma is None else f" at gamma = {gamma:g}"),
            "raise gamma, shrink the parameter box, or check that every vertex is stabilisable."))
    Qv = Q.value
    Ks = [np.linalg.solve(Qv.T, Y.value.T).T for Y in (Ys if scheduled else Ys[:1])]
    gam = float(g.value) if gamma is None else float(gamma)
    return PolytopicResult(Ks if scheduled else Ks[0], gam, Qv)


@dataclass(frozen=True)
class PolytopicOFResult:
    """Polytopic LPV output-feedback design with its certificate.

    Attributes
    ----------
    vertex_controllers : list of control.StateSpace
        ``K(Pi_i)`` (positive interconnection ``u = K y`` with the generalised plant).
    gamma : float
        Guaranteed level on the polytope (quadratic H-infinity performance).
    gamma_opt : float
        Smallest level found by the LMI (the controllers use ``gamma >= gamma_opt``).
    X, Y : ndarray of shape (n, n)
        The certificate in the plant's own (unscaled) coordinates and time: ``Y`` is the
        plant block of the closed-loop Lyapunov matrix ``P_cl``, ``X`` the plant block of
        ``P_cl^-1`` (Scherer et al. 1997 notation); ``[[X, I], [I, Y]] > 0``.
    pole_bound : float or None
        Radius (rad/s) of the disk that contains every closed-loop pole on the polytope
        (LMI region of Chilali & Gahinet 1996), if one was imposed.
    scaling : dict
        ``time_scale`` (rad/s) and ``state_scale`` (diagonal, plant units per scaled unit)
        used to condition the LMIs; ``condition_margin`` (smallest eigenvalue of
        ``[[X, I], [I, Y]]`` in the scaled problem).
    vertices : list of control.StateSpace
        The generalised plants the design was made for (for :meth:`check_certificate`).
    nmeas, ncon : int
        Partition of the generalised plant.
    N : ndarray of shape (n, n), optional
        Controller-coordinate factor of the certificate (``M N^T = I - X Y``; identity when
        omitted) in the coordinates of :attr:`vertex_controllers`.
    """

    vertex_controllers: list
    gamma: float
    gamma_opt: float
    X: np.ndarray | None = None
    Y: np.ndarray | None = None
    pole_bound: float | None = None
    scaling: dict | None = None
    vertices: list | None = None
    nmeas: int = 1
    ncon: int = 1
    N: np.ndarray | None = None

    def controller(self, weights):
        """Interpolated controller ``sum p_i K(Pi_i)`` (eq. 7.33-7.34) for convex weights."""
        import control

        p = np.asarray(weights, float)
        if p.shape != (len(self.vertex_controllers),) or np.any(p < -1e-12) or abs(p.sum() - 1) > 1e-9:
            raise ParameterError(message("'weights'", f"{len(self.vertex_controllers)} convex weights "
                                         "(>= 0, summing to 1)", weights, "normalise the weights."))
        mats = [sum(pi * np.asarray(getattr(K, k), float) for pi, K in
                    zip(p, self.vertex_controllers, strict=True)) for k in "ABCD"]
        return control.ss(*mats)

    def controller_poles_max(self) -> float:
        """Largest modulus of the vertex controllers' poles (rad/s)."""
        return float(max((np.abs(np.linalg.eigvals(np.asarray(K.A, float))).max()
                          for K in self.vertex_controllers if K.nstates), default=0.0))

    def check_certificate(self) -> dict:
        """Independent check of the certificate (numpy only, no solver).

        Rebuilds the closed-loop Lyapunov matrix ``P_cl = Pi2 Pi1^-1`` from ``(X, Y, N)`` with
        ``M = (I - X Y) N^-T`` and, at every vertex with its vertex controller, the
        bounded-real-lemma matrix ``[[A^T P + P A, P B, C^T], [B^T P, -g I, D^T], [C, D, -g I]]``
        (Boyd et al. 1994, sec. 2.7.3); quadratic H-infinity performance on the polytope holds
        when ``P_cl > 0`` and every such matrix is negative definite (the matrices are affine
        in the convex weights because B2, C2, D12, D21 are parameter independent). With a
        pole bound ``r`` it also checks ``[[-r P, P A], [A^T P, -r P]] < 0``.

        Returns
        -------
        dict
            ``P_min_eig`` (> 0 required), ``brl_max_eig`` (largest over the vertices of the
            largest eigenvalue; < 0 required), ``region_max_eig`` (same for the disk; None
            without a bound), ``ok`` (bool). The matrices are first brought to unit diagonal
            by diagonal congruences (which preserve definiteness), so the numbers are
            relative margins independent of the state units.
        """
        if self.X is None or self.vertices is None:
            raise ParameterError(message("check_certificate()", "a result holding X, Y and the vertices",
                                         "a result without them", "re-run polytopic_output_feedback."))
        X, Y = self.X, self.Y
        n = X.shape[0]
        In = np.eye(n)
        N = In if self.N is None else np.asarray(self.N, float)
        M = np.linalg.solve(N, (In - X @ Y).T).T
        Pi1 = np.block([[X, In], [M.T, np.zeros((n, n))]])
        Pi2 = np.block([[In, Y], [np.zeros((n, n)), N.T]])
        P = np.linalg.solve(Pi1.T, Pi2.T).T
        P = 0.5 * (P + P.T)
        # Jacobi (diagonal) congruence: definiteness is unchanged, and the eigenvalues become
        # comparable across states of very different units (m next to N)
        dj = 1.0 / np.sqrt(np.maximum(np.abs(np.diag(P)), 1e-300))
        Ps = dj[:, None] * P * dj[None, :]
        out = {"P_min_eig": float(np.linalg.eigvalsh(Ps).min()), "brl_max_eig": -np.inf,
               "region_max_eig": None if self.pole_bound is None else -np.inf}
        for G, K in zip(self.vertices, self.vertex_controllers, strict=True):
            cl = lti.closed_loop(G, K, self.nmeas, self.ncon)
            A, B, C, D = (np.asarray(getattr(cl, k), float) for k in "ABCD")
            nz, nw = D.shape
            g = self.gamma
            Lm = np.block([[A.T @ P + P @ A, P @ B, C.T], [B.T @ P, -g * np.eye(nw), D.T],
                           [C, D, -g * np.eye(nz)]])
            dl = np.concatenate([dj, np.ones(nw + nz)])
            Lm = dl[:, None] * (0.5 * (Lm + Lm.T)) * dl[None, :]
            dg = np.sqrt(np.maximum(np.abs(np.diag(Lm)), 1e-300))
            Lm = Lm / dg[:, None] / dg[None, :]          # diagonal congruence: unit |diagonal|
            out["brl_max_eig"] = max(out["brl_max_eig"], float(np.linalg.eigvalsh(Lm).max()))
            if self.pole_bound is not None:
                r = self.pole_bound
                R = np.block([[-r * P, P @ A], [A.T @ P, -r * P]])
                dr = np.concatenate([dj, dj])
                R = dr[:, None] * (0.5 * (R + R.T)) * dr[None, :] / r
                out["region_max_eig"] = max(out["region_max_eig"], float(np.linalg.eigvalsh(R).max()))
        out["ok"] = bool(out["P_min_eig"] > 0 and out["brl_max_eig"] < 0
                         and (out["region_max_eig"] is None or out["region_max_eig"] < 0))
        return out


#: Weight of the state-matrix entries against the input/output entries in the equilibration.
_A_WEIGHT = 10.0


def _common_scaling(parts, n):
    """Common diagonal scalings of states, controls and measurements, and a time scale.

    Curtis-Reid style equilibration (Curtis & Reid 1972): with ``x = T x_b``,
    ``u = S_u u_b`` and ``y_b = S_y y``, the logarithms of the scalings minimise the sum of
    squared log-magnitudes of the non-zero entries (off-diagonal state-matrix entries weighted
    ``_A_WEIGHT`` times, so that coupled pairs such as an oscillator's position and velocity stay
    balanced) of the vertex envelope
    ``[[A, B1, B2], [C1, D11, D12], [C2, D21, 0]]`` -- a linear least-squares problem. The
    exogenous ``w`` and performance ``z`` keep their units (the H-infinity norm depends on
    them); ``u`` and ``y`` may be rescaled freely because the controller absorbs it. The time
    scale ``w0`` is the geometric mean of the vertex pole moduli.

    Returns
    -------
    d : ndarray of shape (n,)
        ``T = diag(d)``.
    su, sy : ndarray
        Control and measurement scalings (``S_u``, ``S_y`` diagonals).
    w0 : float
        Time scale (rad/s).
    """
    ev = np.concatenate([np.abs(np.linalg.eigvals(q["A"])) for q in parts])
    ev = ev[ev > 1e-9 * max(ev.max(initial=0.0), 1e-300)]
    w0 = float(np.exp(np.mean(np.log(ev)))) if ev.size else 1.0
    # equilibrate the time-scaled plant (A, B divided by w0)
    A = np.mean([np.abs(q["A"]) for q in parts], axis=0) / w0
    B1 = np.max([np.abs(q["B1"]) for q in parts], axis=0) / w0
    C1 = np.max([np.abs(q["C1"]) for q in parts], axis=0)
    B2, C2 = np.abs(parts[0]["B2"]) / w0, np.abs(parts[0]["C2"])
    D12, D21 = np.abs(parts[0]["D12"]), np.abs(parts[0]["D21"])
    nu, ny = B2.shape[1], C2.shape[0]
    nv = n + nu + ny                     # unknowns: log d (n), log su (nu), log sy (ny)
    rows, rhs = [], []

    def add(coefs, val, wgt=1.0):
        r = np.zeros(nv)
        for k, c in coefs:
            r[k] += wgt * c
        rows.append(r)
        rhs.append(-wgt * np.log(val))

    for i in range(n):
        for j in range(n):
            if i != j and A[i, j] > 0:
                # A_b = T^-1 A T, weighted: coupled pairs (oscillators) stay balanced
                add([(j, 1), (i, -1)], A[i, j], _A_WEIGHT)
        for j in range(B1.shape[1]):
            if B1[i, j] > 0:
                add([(i, -1)], B1[i, j])
        for j in range(nu):
            if B2[i, j] > 0:
                add([(i, -1), (n + j, 1)], B2[i, j])      # T^-1 B2 S_u
    for k in range(C1.shape[0]):
        for i in range(n):
            if C1[k, i] > 0:
                add([(i, 1)], C1[k, i])
        for j in range(nu):
            if D12[k, j] > 0:
                add([(n + j, 1)], D12[k, j])
    for k in range(ny):
        for i in range(n):
            if C2[k, i] > 0:
                add([(i, 1), (n + nu + k, 1)], C2[k, i])  # S_y C2 T
        for j in range(D21.shape[1]):
            if D21[k, j] > 0:
                add([(n + nu + k, 1)], D21[k, j])
    if rows:
        M = np.vstack(rows + [1e-6 * np.eye(nv)])          # small ridge fixes free directions
        x, *_ = np.linalg.lstsq(M, np.concatenate([rhs, np.zeros(nv)]), rcond=None)
    else:
        x = np.zeros(nv)
    d, su, sy = np.exp(x[:n]), np.exp(x[n:n + nu]), np.exp(x[n + nu:])
    return d, su, sy, w0


def polytopic_output_feedback(vertices, nmeas: int, ncon: int, factor: float = 1.1,
                              eps: float = 1e-7, *, scale: bool = True,
                              pole_bound: float | None = None, condition: float = 1e-2,
                              gamma_max: float | None = None, x_bound: float = 1e4) -> PolytopicOFResult:
    """Polytopic LPV H-infinity output feedback by LMIs (Scherer-Gahinet-Chilali variables).

    Conditioning (``scale=True``): the LMIs are solved for a rescaled plant with common
    diagonal state, control and measurement scalings (log least-squares equilibration of the
    vertex envelope, see ``_common_scaling``) and time measured in units of ``1/w0`` (``w0``
    the geometric mean of the vertex pole moduli): a structural
    plant with poles near 2000 rad/s and states in micrometres otherwise puts entries from
    1e-6 to 1e7 in the LMIs and the interior-point solver returns inaccurate, ill-conditioned
    ``X, Y``. Neither scaling changes the H-infinity norm or the controller's input/output
    behaviour (the controller absorbs the control/measurement scaling); the controllers and the
    certificate are mapped back. At the final level
    ``gamma = factor * gamma_opt`` the solver keeps ``[[X, I], [I, Y]] >= condition I`` (in the
    scaled problem) while minimising ``max(||X||, ||Y||)``: that keeps ``I - X Y`` well
    invertible, which is what keeps the controller's own poles moderate.

    Parameters
    ----------
    vertices : list of control.StateSpace
        Generalised plants ``G(Pi_i)`` (``[w; u] -> [z; y]``) at the corners of the parameter
        box; B2, C2, D12, D21 must be the same at every vertex and D22 = 0.
    nmeas, ncon : int
        Numbers of measurements and controls.
    factor : float
        The controllers are built at ``gamma = factor * gamma_opt`` (>= 1) with bounded
        ``X, Y`` -- the exactly optimal LMI solution gives ill-conditioned controllers.
    eps : float
        Strictness margin.
    scale : bool
        Condition the problem as described above.
    pole_bound : float, optional
        Keep every closed-loop pole inside the disk ``|s| < pole_bound`` (rad/s) on the whole
        polytope (LMI region, Chilali & Gahinet 1996); bounds the closed-loop bandwidth and
        with it the controller's fast poles.
    condition : float
        Margin of ``[[X, I], [I, Y]]`` in the scaled final problem (-); relaxed to
        ``condition / 100`` and then to ``eps`` when it cannot be met (the value used and the
        condition number of ``I - X Y`` are reported in ``scaling``).
    gamma_max : float, optional
        Raise :class:`ConvergenceError` if the optimal level exceeds it.
    x_bound : float
        Bound on ``||X||`` and ``||Y||`` in the scaled problem while minimising gamma: the
        infimum is usually approached only with unbounded ``X, Y`` (singular problems), where
        interior-point solvers stall; ``gamma_opt`` is the best level with a bounded
        certificate.

    Returns
    -------
    PolytopicOFResult
        With the certificate ``X, Y`` (see :meth:`PolytopicOFResult.check_certificate`).

    Raises
    ------
    ParameterError
        Parameter-dependent B2/C2/D12/D21 or non-zero D22.
    ConvergenceError
        Infeasible LMIs (or a level above ``gamma_max``).

    References
    ----------
    Chilali, M., Gahinet, P. (1996). H-infinity design with pole placement constraints: an LMI
    approach. IEEE Trans. Autom. Control 41, 358-367.
    """
    import cvxpy as cp

    import control

    P = [lti.as_ss(v, "vertex") for v in vertices]
    if len(P) < 1:
        raise ParameterError(message("'vertices'", "a non-empty list", vertices, "give the polytope."))
    if not factor >= 1.0:
        raise ParameterError(message("'factor'", "a number >= 1", factor, "use e.g. 1.1."))
    if pole_bound is not None and not (np.isfinite(pole_bound) and pole_bound > 0):
        raise ParameterError(message("'pole_bound'", "a number > 0 (rad/s) or None", pole_bound,
                                     "give the closed-loop pole radius in rad/s."))
    n = P[0].nstates
    parts = []
    for Pi in P:
        A, B, C, D = (np.asarray(getattr(Pi, k), float) for k in "ABCD")
        if A.shape != (n, n):
            raise ParameterError(message("The vertex state dimension", f"{n} at every vertex", A.shape,
                                         "use one state ordering for all vertices."))
        nz, nw = D.shape[0] - nmeas, D.shape[1] - ncon
        parts.append(dict(A=A, B1=B[:, :nw], B2=B[:, nw:], C1=C[:nz], C2=C[nz:], D11=D[:nz, :nw],
                          D12=D[:nz, nw:], D21=D[nz:, :nw], D22=D[nz:, nw:]))
    p0 = parts[0]
    for q in parts:
        for key in ("B2", "C2", "D12", "D21"):
            if q[key].shape != p0[key].shape or not np.allclose(q[key], p0[key]):
                raise ParameterError(message(f"{key} of the polytope vertices", "the same at every vertex",
                                             "parameter-dependent", "filter the control input/"
                                             "measurement so that the parameter enters A, B1, C1, D11 only."))
        if np.any(q["D22"]):
            raise ParameterError(message("D22", "zero", "non-zero", "loop-shift D22 out first."))
    # -- conditioning: common diagonal state scaling and time scaling ------------------------
    if scale:
        d, su_v, sy_v, w0 = _common_scaling(parts, n)
    else:
        d, su_v, sy_v, w0 = np.ones(n), np.ones(ncon), np.ones(nmeas), 1.0
    Ti, Tm = np.diag(1.0 / d), np.diag(d)
    sparts = []
    for q in parts:
        r = dict(q)
        r["A"] = Ti @ q["A"] @ Tm / w0
        r["B1"], r["B2"] = Ti @ q["B1"] / w0, Ti @ q["B2"] / w0
        r["C1"], r["C2"] = q["C1"] @ Tm, q["C2"] @ Tm
        sparts.append(r)
    # measurement and control scaling (free: the controller absorbs it, K = Su K' Sy)
    su, sy = np.diag(su_v), np.diag(sy_v)
    for r in sparts:
        r["B2"], r["D12"] = r["B2"] @ su, r["D12"] @ su
        r["C2"], r["D21"] = sy @ r["C2"], sy @ r["D21"]
    rb = None if pole_bound is None else pole_bound / w0
    B2, C2, D12, D21 = sparts[0]["B2"], sparts[0]["C2"], sparts[0]["D12"], sparts[0]["D21"]
    nw, nz = p0["B1"].shape[1], p0["C1"].shape[0]
    nu, ny = ncon, nmeas
    X = cp.Variable((n, n), symmetric=True)
    Y = cp.Variable((n, n), symmetric=True)
    hat = [(cp.Variable((n, n)), cp.Variable((n, ny)), cp.Variable((nu, n)), cp.Variable((nu, ny)))
           for _ in sparts]
    g = cp.Variable(nonneg=True)
    In = np.eye(n)

    def lmis(gam, bound=None, strict=None):
        st = eps if strict is None else strict
        Pxy = cp.bmat([[X, In], [In, Y]])
        cons = [Pxy >> (condition if bound is not None else eps) * np.eye(2 * n)]
        for q, (Ah, Bh, Ch, Dh) in zip(sparts, hat, strict=True):
            A, B1, C1, D11 = q["A"], q["B1"], q["C1"], q["D11"]
            L = cp.bmat([
                [A @ X + X @ A.T + B2 @ Ch + (B2 @ Ch).T, Ah.T + A + B2 @ Dh @ C2,
                 B1 + B2 @ Dh @ D21, (C1 @ X + D12 @ Ch).T],
                [(Ah.T + A + B2 @ Dh @ C2).T, A.T @ Y + Y @ A + Bh @ C2 + (Bh @ C2).T,
                 Y @ B1 + Bh @ D21, (C1 + D12 @ Dh @ C2).T],
                [(B1 + B2 @ Dh @ D21).T, (Y @ B1 + Bh @ D21).T, -gam * np.eye(nw),
                 (D11 + D12 @ Dh @ D21).T],
                [C1 @ X + D12 @ Ch, C1 + D12 @ Dh @ C2, D11 + D12 @ Dh @ D21, -gam * np.eye(nz)],
            ])
            cons.append((L + L.T) / 2 << -st * np.eye(2 * n + nw + nz))
            if rb is not None:
                Mh = cp.bmat([[A @ X + B2 @ Ch, A + B2 @ Dh @ C2], [Ah, Y @ A + Bh @ C2]])
                R = cp.bmat([[-rb * Pxy, Mh], [Mh.T, -rb * Pxy]])
                cons.append((R + R.T) / 2 << -st * np.eye(4 * n))
        if bound is not None:
            cons += [X << bound * In, Y << bound * In]
        return cons

    def solve(prob, strict=True):
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", UserWarning)   # "may be inaccurate": checked below
                prob.solve(solver=cp.CLARABEL)
        except cp.error.SolverError as exc:
            if not strict:
                return False
            raise ConvergenceError(message("The polytopic output-feedback LMIs", "solvable",
                                           f"a solver failure ({exc})", "scale the plant.")) from exc
        return prob.status in ("optimal", "optimal_inaccurate")

    prob = cp.Problem(cp.Minimize(g), lmis(g) + [X << x_bound * In, Y << x_bound * In])
    solve(prob)
    if prob.status not in ("optimal", "optimal_inaccurate") or g.value is None:
        raise ConvergenceError(message("The polytopic output-feedback LMIs", "feasible",
                                       f"status {prob.status!r}", "check stabilisability/detectability "
                                       "at every vertex, relax the pole bound or shrink the parameter box."))
    gopt = float(g.value)
    if gamma_max is not None and gopt > gamma_max:
        raise ConvergenceError(message("The optimal polytopic H-infinity level", f"<= gamma_max = {gamma_max:g}",
                                       f"{gopt:.4g}", "relax the performance weights, shrink the parameter "
                                       "box or lower the design depth."))
    gam = factor * gopt
    t = cp.Variable(nonneg=True)
    # conditioning stage at gamma = factor * gamma_opt; relax the margin if the solver stalls
    ok2, cond_used = False, condition
    for cond_used in (condition, condition * 1e-2, eps):
        # a margin of 1e-3 gamma keeps the certificate strictly feasible (checkable in floats)
        cons = lmis(gam, bound=t, strict=max(eps, 1e-3 * gam * (factor - 1.0)))
        cons[0] = cp.bmat([[X, In], [In, Y]]) >> cond_used * np.eye(2 * n)
        ok2 = solve(cp.Problem(cp.Minimize(t), cons), strict=False)
        if ok2:
            break
    if not ok2:
        solve(prob)
        gam = gopt
    Xv, Yv = X.value, Y.value
    Mm = In - Xv @ Yv                    # M N^T = I - X Y with N = I
    Ks = []
    for q, (Ah, Bh, Ch, Dh) in zip(sparts, hat, strict=True):
        Dk = Dh.value
        Ck = np.linalg.solve(Mm, (Ch.value - Dk @ C2 @ Xv).T).T        # (C^ - Dk C2 X) M^-T
        Bk = Bh.value - Yv @ B2 @ Dk
        Ak = (Ah.value - Bk @ C2 @ Xv - Yv @ B2 @ Ck @ Mm.T
              - Yv @ (q["A"] + B2 @ Dk @ C2) @ Xv)
        Ak = np.linalg.solve(Mm, Ak.T).T
        Ks.append(control.ss(w0 * Ak, w0 * Bk @ sy, su @ Ck, su @ Dk @ sy))   # real time and units
    cond = float(np.linalg.eigvalsh(np.block([[Xv, In], [In, Yv]])).min())
    if not ok2:
        cond_used = 0.0
    X0 = w0 * Tm @ Xv @ Tm                                          # unscaled certificate
    Y0 = Ti @ Yv @ Ti / w0
    return PolytopicOFResult(Ks, float(gam), gopt, X0, Y0, pole_bound,
                             {"time_scale": w0, "state_scale": d.tolist(), "condition_margin": cond,
                              "condition_imposed": cond_used, "io_scale": [su_v.tolist(), sy_v.tolist()],
                              "cond_I_minus_XY": float(np.linalg.cond(Mm))},
                             P, int(nmeas), int(ncon), Ti / w0)
