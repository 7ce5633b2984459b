"""Glover-McFarlane normalised-coprime-factor (NCF) loop shaping ("ncfsyn").

Shaped plant ``Gs = W2 G W1`` with realisation ``(A, B, C, D)``; with ``R = I + D D^T``,
``S = I + D^T D`` the generalised control and filter Riccati equations

    (A - B S^-1 D^T C)^T X + X (A - B S^-1 D^T C) - X B S^-1 B^T X + C^T R^-1 C = 0
    (A - B S^-1 D^T C) Z + Z (A - B S^-1 D^T C)^T - Z C^T R^-1 C Z + B S^-1 B^T = 0

give the optimal robustness margin ``b_max = 1 / gamma_min``, ``gamma_min = sqrt(1 + rho(X Z))``
(McFarlane & Glover 1990). The central controller at ``gamma > gamma_min`` is
(Skogestad & Postlethwaite 2005, eq. 9.86-9.88, positive feedback)

    Ks = [A + B F + gamma^2 L^-T Z C^T (C + D F) | gamma^2 L^-T Z C^T ; B^T X | -D^T],
    F = -S^-1 (D^T C + B^T X),  L = (1 - gamma^2) I + X Z.

This module returns the **negative-feedback** controller ``K = -W1 Ks W2`` (``u = -K y``)
by default; ``ncfsyn(..., feedback="positive")`` returns MATLAB's positive-feedback
``K = W1 Ks W2`` (``u = +K y``) -- same controller, opposite sign.  It verifies the achieved margin ``b(Gs, Ks) = 1 / ||[I; Ks](I - Gs Ks)^-1 [I Gs]||_inf`` on
a refined frequency grid (:func:`rotorlab.control.lti.peak_gain`).
The observer form (S&P eq. 9.90-9.91, ``D = 0``) is available for gain scheduling
(:mod:`rotorlab.control.lpv`): ``x' = A x + B u + H (C x - y)``, ``u = Fo x`` with
``H = -Z C^T`` and ``Fo = -B^T (I - gamma^-2 I - gamma^-2 X Z)^-1 X``.

References
----------
McFarlane, D., Glover, K. (1990). Robust Controller Design Using Normalized Coprime Factor
Plant Descriptions. LNCIS 138, Springer.
Skogestad, S., Postlethwaite, I. (2005). Multivariable Feedback Control, 2nd ed., sec. 9.4.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rotorlab.control import lti
from rotorlab.core.errors import ConvergenceError, ParameterError, UnstableError, message

__all__ = ["NcfResult", "ncf_gamma_min", "ncf_margin", "ncf_observer_gains", "ncfsyn"]


def _riccatis(Gs):
    from scipy.linalg import solve_continuous_are

    A, B, C, D = (np.asarray(getattr(Gs, k), float) for k in "ABCD")
    ny, nu = D.shape
    R = np.eye(ny) + D @ D.T
    S = np.eye(nu) + D.T @ D
    Si = np.linalg.inv(S)
    Ar = A - B @ Si @ D.T @ C
    try:
        # X: Ar^T X + X Ar - X B S^-1 B^T X + C^T R^-1 C = 0
        X = solve_continuous_are(Ar, B, C.T @ np.linalg.solve(R, C), S)
        # Z: Ar Z + Z Ar^T - Z C^T R^-1 C Z + B S^-1 B^T = 0  (dual)
        Z = solve_continuous_are(Ar.T, C.T, B @ Si @ B.T, R)
    except (np.linalg.LinAlgError, ValueError) as exc:
        raise ConvergenceError(message(
            "The NCF Riccati equations", "solvable (shaped plant stabilisable and detectable)",
            str(exc), "remove uncontrollable/unobservable modes of W2 G W1 (control.minreal).")) from exc
    return A, B, C, D, R, S, X, Z


def ncf_gamma_min(Gs) -> float:
    """Optimal NCF robustness level ``gamma_min = sqrt(1 + rho(X Z))`` (-).

    Examples
    --------
    >>> import control
    >>> round(ncf_gamma_min(control.tf([1], [1, 0])), 6)     # 1/s: sqrt(2)
    1.414214
    """
    Gs = lti.as_ss(Gs, "Gs")
    *_, X, Z = _riccatis(Gs)
    return float(np.sqrt(1.0 + np.max(np.abs(np.linalg.eigvals(X @ Z)))))


def ncf_margin(G, K, positive: bool | None = None) -> float:
    """Stability margin ``b(G, K) = 1 / ||[I; K](I -+ G K)^-1 [I G]||_inf`` (-).

    Parameters
    ----------
    G : LTI
        Plant.
    K : LTI or NcfResult
        Controller. An :class:`NcfResult` carries its sign: its negative-feedback
        ``controller`` is used.
    positive : bool, optional
        ``True``: positive feedback ``u = K y``; ``False``: negative feedback ``u = -K y``.
        Default (``None``): negative feedback, and a loop that is unstable that way but stable
        with the opposite sign is refused (a positive-feedback design such as ``NcfResult.Ks``
        given without ``positive=True``) instead of reported as margin 0.

    Returns
    -------
    float
        0 when the loop is unstable.

    Raises
    ------
    ParameterError
        With ``positive=None``: the sign of ``K`` does not match negative feedback (the loop
        is stable only with ``u = +K y``).

    Examples
    --------
    >>> import control
    >>> round(ncf_margin(control.tf([1], [1, 0]), 1.0), 6)       # 1/s, u = -y: 1/sqrt(2)
    0.707107
    """
    if isinstance(K, NcfResult):
        if positive:
            raise ParameterError(message("'positive' with an NcfResult", "False or omitted (its "
                                         "controller is negative feedback)", positive,
                                         "omit 'positive', or pass result.Ks with positive=True."))
        K, positive = K.controller, False
    G, K = lti.as_ss(G, "G"), lti.as_ss(K, "K")
    if positive is None:
        b = _margin(G, K, positive=False)
        if b == 0.0 and _margin(G, K, positive=True) > 0.0:
            raise ParameterError(message(
                "The controller's feedback sign", "negative feedback u = -K y (the default)",
                "a loop that is unstable with u = -K y but stable with u = +K y",
                "pass positive=True for a positive-feedback controller (such as NcfResult.Ks), "
                "or give -K."))
        return b
    return _margin(G, K, positive=bool(positive))


def _margin(G, K, positive: bool) -> float:
    import control

    Kp = K if positive else control.ss(K.A, K.B, -K.C, -K.D)
    ny, nu = G.noutputs, G.ninputs
    # generalised plant: w = [w1 (ny); w2 (nu)], z = [y; u], y = G (u + w2) + w1
    A, B, C, D = (np.asarray(getattr(G, k), float) for k in "ABCD")
    n = A.shape[0]
    Bp = np.hstack([np.zeros((n, ny)), B, B])
    Cp = np.vstack([C, np.zeros((nu, n)), C])
    Dp = np.block([[np.eye(ny), D, D], [np.zeros((nu, ny + nu)), np.eye(nu)],
                   [np.eye(ny), D, D]])
    P = control.ss(A, Bp, Cp, Dp)
    cl = lti.closed_loop(P, Kp, ny, nu)
    if not lti.is_stable(cl):
        return 0.0
    return 1.0 / lti.peak_gain(cl).peak


def ncf_observer_gains(Gs, gamma: float):
    """Observer-form gains ``(Fo, H)`` of the loop-shaping controller (D = 0 only).

    Returns
    -------
    Fo : ndarray of shape (nu, n)
        State-feedback gain, ``u = Fo x_hat`` (positive feedback convention).
    H : ndarray of shape (n, ny)
        Observer gain, ``x_hat' = A x_hat + B u + H (C x_hat - y)``.
    """
    Gs = lti.as_ss(Gs, "Gs")
    A, B, C, D, R, S, X, Z = _riccatis(Gs)
    if np.any(D):
        raise ParameterError(message("The shaped plant's D matrix", "zero for the observer form",
                                     "a non-zero feed-through", "use ncfsyn (central form)."))
    n = A.shape[0]
    H = -Z @ C.T
    Fo = -B.T @ np.linalg.solve((1 - gamma**-2) * np.eye(n) - gamma**-2 * X @ Z, X)
    return Fo, H


@dataclass(frozen=True)
class NcfResult:
    """Loop-shaping design.

    Attributes
    ----------
    controller : control.StateSpace
        Final controller.  With ``feedback="negative"`` (default) ``K = -W1 Ks W2`` for
        ``u = -K y``; with ``feedback="positive"`` (MATLAB's ``ncfsyn`` convention)
        ``K = W1 Ks W2`` for ``u = +K y``.  The two differ only in sign.
    Ks : control.StateSpace
        Controller of the shaped plant (positive feedback).
    Gs : control.StateSpace
        Shaped plant ``W2 G W1``.
    gamma_min : float
        Optimal level (Riccati formula).
    gamma : float
        Level of the central controller (``factor * gamma_min``).
    b_max : float
        ``1 / gamma_min``.
    b_achieved : float
        Verified ``b(Gs, Ks)`` on the frequency grid (>= 1/gamma by theory).
    feedback : str
        ``"negative"`` (``u = -K y``) or ``"positive"`` (``u = +K y``, MATLAB).
    """

    controller: object
    Ks: object
    Gs: object
    gamma_min: float
    gamma: float
    b_max: float
    b_achieved: float
    feedback: str = "negative"

    def summary(self) -> dict:
        return {"gamma_min": self.gamma_min, "gamma": self.gamma, "b_max": self.b_max,
                "b_achieved": self.b_achieved, "controller_order": int(self.controller.nstates),
                "feedback": self.feedback}


def ncfsyn(G, W1=None, W2=None, factor: float = 1.1, form: str = "central",
           feedback: str = "negative") -> NcfResult:
    """Glover-McFarlane loop-shaping controller with a verified stability margin.

    Feedback sign: by default the returned ``controller`` is for **negative** feedback
    (``u = -K y``, ``K = -W1 Ks W2``), the convention of :mod:`rotorlab.control.lti`
    (:func:`~rotorlab.control.lti.loop_functions`).  MATLAB's ``ncfsyn`` assumes *positive*
    feedback and returns ``K = W1 Ks W2``; pass ``feedback="positive"`` to get that.

    Parameters
    ----------
    G : LTI
        Plant.
    W1, W2 : LTI or float, optional
        Pre- and post-compensators (shaping weights); identity by default.
    factor : float
        ``gamma = factor * gamma_min`` (> 1; 1.1 is the usual choice).
    form : {"central", "observer"}
        Controller realisation; "observer" needs a strictly proper shaped plant.
    feedback : {"negative", "positive"}
        Sign convention of the returned controller (see above; "positive" = MATLAB's).

    Returns
    -------
    NcfResult

    Raises
    ------
    ParameterError
        Bad factor/form.
    UnstableError
        If the verified closed loop is unstable or the margin is below ``1/gamma``
        (numerical failure) -- never returned silently.

    Examples
    --------
    >>> import control
    >>> res = ncfsyn(control.tf([1], [1, 0]), factor=1.1)
    >>> round(res.b_max, 4), bool(res.b_achieved >= 1 / res.gamma - 1e-6)
    (0.7071, True)
    """
    import control

    if not factor > 1.0:
        raise ParameterError(message("'factor'", "a number > 1", factor,
                                     "use 1.1 (10 % above the optimum)."))
    if form not in ("central", "observer"):
        raise ParameterError(message("'form'", "'central' or 'observer'", form, "pick one."))
    if feedback not in ("negative", "positive"):
        raise ParameterError(message("'feedback'", "'negative' (u = -K y) or 'positive' "
                                     "(u = +K y, MATLAB's ncfsyn)", feedback, "pick one."))
    G = lti.as_ss(G, "G")
    W1 = lti.as_ss(np.eye(G.ninputs) if W1 is None else W1, "W1")
    W2 = lti.as_ss(np.eye(G.noutputs) if W2 is None else W2, "W2")
    Gs = lti.as_ss(W2 * G * W1, "Gs")
    A, B, C, D, R, S, X, Z = _riccatis(Gs)
    n = A.shape[0]
    gmin = float(np.sqrt(1.0 + np.max(np.abs(np.linalg.eigvals(X @ Z)))))
    g = factor * gmin
    if form == "central":
        F = -np.linalg.solve(S, D.T @ C + B.T @ X)
        L = (1 - g**2) * np.eye(n) + X @ Z
        LiT = np.linalg.inv(L.T)
        Ak = A + B @ F + g**2 * LiT @ Z @ C.T @ (C + D @ F)
        Bk = g**2 * LiT @ Z @ C.T
        Ks = control.ss(Ak, Bk, B.T @ X, -D.T)
    else:
        Fo, H = ncf_observer_gains(Gs, g)
        Ks = control.ss(A + B @ Fo + H @ C, -H, Fo, np.zeros((Gs.ninputs, Gs.noutputs)))
    b = ncf_margin(Gs, Ks, positive=True)
    if b <= 0:
        raise UnstableError(message("The loop-shaping closed loop", "stable", "unstable",
                                    "raise 'factor' or rescale the shaped plant."))
    if b < (1.0 / g) * (1 - 1e-3):
        raise UnstableError(message("The achieved margin b(Gs, Ks)", f">= 1/gamma = {1 / g:.4g}",
                                    f"{b:.4g}", "raise 'factor'; the Riccati solutions are "
                                    "ill-conditioned (scale the plant)."))
    Kpos = W1 * Ks * W2
    K = Kpos if feedback == "positive" else -Kpos
    return NcfResult(lti.as_ss(K), Ks, Gs, gmin, g, 1.0 / gmin, b, feedback)
