"""Exact step matrices of the cutting simulator (ZOH structure, first-order hold of the delay).

Over one step ``[t_k, t_k + dt]`` at table angle ``j`` the in-cut dynamics are linear:

    x' = (A - b_j Bf f_j c_j^T Cd) x + b_j Bf f_j (e_j - S(t - T)) + Bu F_act,

with ``b_j`` the width, ``f_j`` the force direction, ``c_j`` the chip direction, ``e_j`` the feed
term and ``S(t - T)`` the surface left one revolution earlier, linear between its two grid
values (first-order hold, as in the first-order semi-discretization of Insperger & Stepan
2004), and ``F_act`` held (zero-order hold).  With ``Ac`` the bracket and
``M = [[Ac, I, 0], [0, 0, I/dt], [0, 0, 0]]``, ``expm(M dt)`` gives
``Phi = e^{Ac dt}``, ``G0 = int_0^dt e^{Ac (dt - s)} ds`` and
``G1 = int_0^dt e^{Ac (dt - s)} s / dt ds`` (Van Loan 1978), so that

    x_{k+1} = Phi x_k + q0 (e_j - S0) + q1 (S0 - S1) + Gu F_act,
    q0 = G0 g_j,  q1 = G1 g_j,  Gu = G0 Bu,  g_j = b_j Bf f_j.

The instantaneous cutting stiffness is therefore integrated exactly (no step delay in the
regenerative loop); out of the cut (fly-over) the matrices of ``A`` alone are used.  A
scheduled plant is discretised at each grid point and the step matrices are interpolated
linearly in ``s`` (:func:`interpolate_tables`).
"""

from __future__ import annotations

import numpy as np
from scipy.linalg import expm

from rotorlab.core.errors import ParameterError, message

__all__ = ["step_integrals", "discretise", "interpolate_tables"]

_MAX_EXPM = 200_000


def step_integrals(Ac: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``Phi``, ``G0``, ``G1`` (each (n, n)) of ``Ac`` (1/s) over ``dt`` (s) by one matrix exponential.

    Examples
    --------
    >>> Phi, G0, G1 = step_integrals(np.array([[-2.0]]), 0.5)
    >>> bool(np.isclose(Phi[0, 0], np.exp(-1.0)) and np.isclose(G0[0, 0], (1 - np.exp(-1.0)) / 2))
    True
    """
    n = Ac.shape[0]
    M = np.zeros((3 * n, 3 * n))
    M[:n, :n] = Ac * dt
    M[:n, n:2 * n] = np.eye(n) * dt
    M[n:2 * n, 2 * n:] = np.eye(n)
    E = expm(M)
    return E[:n, :n], E[:n, n:2 * n], E[:n, 2 * n:]


def discretise(plant, tables: dict, depth_m: float, dt: float, constant: bool, depth_scale=None) -> dict:
    """Step matrices on the schedule grid and (if periodic) per step angle.

    Parameters
    ----------
    plant : CuttingPlant
        The structure.
    tables : dict
        :meth:`ProcessGeometry.on_steps` tables (length ``N`` = steps per revolution).
    depth_m : float
        Depth of cut (m).
    dt : float
        Step (s).
    constant : bool
        The geometry is constant: one angle entry instead of ``N``.
    depth_scale : ndarray of shape (n_s,), optional
        Width multiplier per grid point (-), default 1.

    Returns
    -------
    dict
        ``Phi`` (n_s, n_th, n, n), ``q0``, ``q1`` (n_s, n_th, n), ``Gu`` (n_s, n_th, n, n_u),
        ``Phi0`` (n_s, n, n), ``Gu0`` (n_s, n, n_u) (out of cut), ``width`` (N,) (m) before the
        ``depth_scale`` (n_s,) multiplier.
    """
    ns, n, nu = plant.n_s, plant.n, plant.n_u
    width = depth_m * tables["width_scale"] + tables["width_offset"]
    nth = 1 if constant else width.size
    if ns * (nth + 1) > _MAX_EXPM:
        raise ParameterError(message("The number of step matrices n_s x steps_per_rev",
                                     f"at most {_MAX_EXPM}", ns * (nth + 1),
                                     "use a coarser schedule grid or fewer steps per revolution."))
    Phi = np.empty((ns, nth, n, n))
    q0 = np.empty((ns, nth, n))
    q1 = np.empty((ns, nth, n))
    Gu = np.empty((ns, nth, n, nu))
    Phi0 = np.empty((ns, n, n))
    Gu0 = np.empty((ns, n, nu))
    dsc = np.ones(ns) if depth_scale is None else np.asarray(depth_scale, float)
    from threadpoolctl import threadpool_limits

    with threadpool_limits(1):  # small matrices: threaded BLAS is much slower (NOTES.md)
        _fill(plant, tables, width, dt, nth, dsc, Phi, q0, q1, Gu, Phi0, Gu0)
    return {"Phi": Phi, "q0": q0, "q1": q1, "Gu": Gu, "Phi0": Phi0, "Gu0": Gu0, "width": width,
            "depth_scale": dsc}


def _fill(plant, tables, width, dt, nth, dsc, Phi, q0, q1, Gu, Phi0, Gu0):
    for i in range(plant.n_s):
        A, Bf, Bu, Cd = plant.A[i], plant.Bf[i], plant.Bu[i], plant.Cd[i]
        P, G0, _ = step_integrals(A, dt)
        Phi0[i], Gu0[i] = P, G0 @ Bu
        for j in range(nth):
            g = dsc[i] * width[j] * (Bf @ tables["force_dir"][j])
            Ac = A - np.outer(g, tables["chip_dir"][j] @ Cd)
            P, G0, G1 = step_integrals(Ac, dt)
            Phi[i, j], q0[i, j], q1[i, j], Gu[i, j] = P, G0 @ g, G1 @ g, G0 @ Bu


def interpolate_tables(mats: dict, plant, s: float) -> dict:
    """Step and output matrices at scheduling value ``s`` (linear interpolation, clipped to the grid).

    Returns
    -------
    dict
        The entries of :func:`discretise` without the grid axis, plus ``Cd``, ``Cy``, ``Ca``.
    """
    keys = ("Phi", "q0", "q1", "Gu", "Phi0", "Gu0", "depth_scale")
    out = {k: mats[k][0] for k in keys}
    out.update(Cd=plant.Cd[0], Cy=plant.Cy[0], Ca=plant.Ca[0])
    if plant.n_s == 1:
        return out
    i, w = schedule_index(plant.s_grid, np.atleast_1d(float(s)))
    i, w = int(i[0]), float(w[0])
    for k in keys:
        out[k] = (1 - w) * mats[k][i] + w * mats[k][i + 1]
    for k in ("Cd", "Cy", "Ca"):
        M = getattr(plant, k)
        out[k] = (1 - w) * M[i] + w * M[i + 1]
    return out


def schedule_index(s_grid: np.ndarray, s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Lower grid index and weight in ``[0, 1]`` of each ``s`` (values outside are clipped)."""
    s = np.clip(np.asarray(s, float), s_grid[0], s_grid[-1])
    i = np.clip(np.searchsorted(s_grid, s, side="right") - 1, 0, s_grid.size - 2)
    w = (s - s_grid[i]) / (s_grid[i + 1] - s_grid[i])
    return i.astype(np.int64), np.clip(w, 0.0, 1.0)
