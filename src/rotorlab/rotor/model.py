"""The linear second-order rotor model shared by every rotor analysis.

Both the finite-element model and the discrete mass-spring-damper model build a
:class:`LinearRotorModel`; modal analysis, Campbell diagrams, frequency responses and the
run-up simulation take one. The equations of motion are (thesis eq 3.5)::

    M q'' + (C - Omega G) q' + K q = f_gravity + f_unbalance(t) + f_nonlinear(q, q', t) + B u(t)

with ``q`` of shape ``(n_dof,)`` in m and rad, ``Omega`` the spin speed in rad/s.

Conventions
-----------
* ``u`` is horizontal (x), ``v`` vertical (y, positive up); gravity acts in ``-v``.
* The rotor spins about the positive axial direction; a forward whirl turns from ``+u`` to
  ``+v``. An unbalance ``m e`` at phase ``beta`` gives the force
  ``m e (Omega^2 cos(phi + beta) + Omega' sin(phi + beta),
  Omega^2 sin(phi + beta) - Omega' cos(phi + beta))`` with ``phi`` the spin angle: minus the
  mass times the acceleration of the point ``e (cos, sin)(phi + beta)`` (see
  :func:`unbalance_force`).
* A *station* is a named point of the model (a disk, a bearing, a pedestal) with the indices
  of its horizontal and vertical translational DOFs.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from rotorlab.core.errors import ParameterError, ShapeError


@dataclass(frozen=True)
class Unbalance:
    """A point unbalance.

    Parameters
    ----------
    station : str
        Station carrying the unbalance.
    me : float
        Unbalance mass times eccentricity (kg m).
    phase : float
        Angular position at zero spin angle (rad).
    """

    station: str
    me: float
    phase: float = 0.0


@dataclass(frozen=True, eq=False)
class LinearRotorModel:
    """Matrices and labels of a linear rotor model.

    Parameters
    ----------
    M, C, G, K : ndarray of shape (n_dof, n_dof)
        Mass (kg, kg m^2), damping (N s/m), gyroscopic (multiplied by the spin speed in
        rad/s; kg m^2) and stiffness (N/m, N m/rad) matrices.
    dofs : tuple of str
        DOF labels, length ``n_dof`` (e.g. ``"n3.u"``, ``"n3.v"``, ``"n3.rot_u"``).
    stations : dict of str -> (int, int)
        Station name -> (index of horizontal DOF, index of vertical DOF).
    gravity : ndarray of shape (n_dof,)
        Static gravity force vector (N), zero if gravity is off.
    unbalances : tuple of Unbalance
        Point unbalances.
    name : str
        Model name for reports.
    """

    M: np.ndarray
    C: np.ndarray
    G: np.ndarray
    K: np.ndarray
    dofs: tuple[str, ...]
    stations: dict[str, tuple[int, int]]
    gravity: np.ndarray
    unbalances: tuple[Unbalance, ...] = ()
    name: str = "rotor"
    meta: dict = field(default_factory=dict)

    def __post_init__(self):
        n = len(self.dofs)
        for nm in ("M", "C", "G", "K"):
            a = getattr(self, nm)
            if a.shape != (n, n):
                raise ShapeError(f"{nm} must have shape ({n}, {n}) to match the {n} DOF labels. "
                                 f"Got {a.shape}. Fix: build the matrices from the same DOF list.")
        if self.gravity.shape != (n,):
            raise ShapeError(f"gravity must have shape ({n},). Got {self.gravity.shape}.")
        for st, (iu, iv) in self.stations.items():
            if not (0 <= iu < n and 0 <= iv < n):
                raise ParameterError(f"Station '{st}' refers to DOFs ({iu}, {iv}) outside 0..{n - 1}.")
        for ub in self.unbalances:
            self.station(ub.station)

    def __repr__(self) -> str:
        """A one-line summary (the matrices would print hundreds of lines)."""
        extra = []
        if np.any(self.gravity):
            extra.append("gravity")
        if self.unbalances:
            extra.append(f"{len(self.unbalances)} unbalance{'s' if len(self.unbalances) > 1 else ''}")
        import re

        named = [s for s in self.stations if not re.fullmatch(r"n\d+", s)]
        n_nodes = len(self.stations) - len(named)
        shown = ", ".join(named[:8]) + (", ..." if len(named) > 8 else "")
        nodes = f" + {n_nodes} nodes" if n_nodes else ""
        return (f"LinearRotorModel(name={self.name!r}, n_dof={self.n_dof}, stations=[{shown}]"
                f"{nodes}" + "".join(f", {e}" for e in extra) + ")")

    __str__ = __repr__

    @property
    def n_dof(self) -> int:
        """Number of degrees of freedom."""
        return len(self.dofs)

    def station(self, name: str) -> tuple[int, int]:
        """Return the (u, v) DOF indices of a station, with a clear error if unknown."""
        try:
            return self.stations[name]
        except KeyError:
            import difflib

            close = difflib.get_close_matches(name, list(self.stations), n=1)
            hint = f" Did you mean '{close[0]}'?" if close else ""
            raise ParameterError(
                f"The station '{name}' must be one of {sorted(self.stations)}. Got '{name}'.{hint} "
                "Fix: use a station name of the model.") from None


def unbalance_force(model: LinearRotorModel, phi: float, omega: float, alpha: float) -> np.ndarray:
    """Unbalance force vector (N) at spin angle ``phi`` (rad), speed ``omega`` (rad/s) and
    angular acceleration ``alpha`` (rad/s^2).

    The force is the inertia force ``-m d^2/dt^2 [e cos(phi + beta), e sin(phi + beta)]`` of
    the eccentric mass: the centrifugal term ``m e omega^2 [cos, sin](phi + beta)`` and the
    tangential term ``m e alpha [sin, -cos](phi + beta)`` (a mass being spun up lags and
    pushes the shaft against the rotation; ROSS uses the same form).

    Examples
    --------
    >>> import numpy as np
    >>> z = np.zeros((2, 2))
    >>> m = LinearRotorModel(np.eye(2), z, z, np.eye(2), ("u", "v"), {"d": (0, 1)},
    ...                      np.zeros(2), (Unbalance("d", 1e-3),))
    >>> unbalance_force(m, 0.0, 10.0, 0.0)
    array([0.1, 0. ])
    """
    f = np.zeros(model.n_dof)
    for ub in model.unbalances:
        iu, iv = model.station(ub.station)
        a = phi + ub.phase
        f[iu] += ub.me * (omega**2 * np.cos(a) + alpha * np.sin(a))
        f[iv] += ub.me * (omega**2 * np.sin(a) - alpha * np.cos(a))
    return f


def speed_matrices(model: LinearRotorModel, omega: float) -> tuple[np.ndarray, np.ndarray]:
    """Stiffness (N/m) and damping (N s/m) matrices at spin speed ``omega`` (rad/s).

    Equal to ``(model.K, model.C)`` unless the model has bearings with speed-dependent
    coefficient tables (``model.meta["speed_bearings"]``, see
    :mod:`rotorlab.rotor.bearing_table`): ``K`` and ``C`` then hold those bearings at their
    reference speed and the difference to the coefficients at ``omega`` is added here.
    """
    tabs = model.meta.get("speed_bearings") if isinstance(model.meta, dict) else None
    if not tabs:
        return model.K, model.C
    K = model.K.copy()
    C = model.C.copy()
    for b in tabs:
        k, c = b["table"].coefficients(omega)
        for A, blk in ((K, k - b["k_ref"]), (C, c - b["c_ref"])):
            s = b["dofs"]
            p = b.get("pedestal_dofs")
            A[np.ix_(s, s)] += blk
            if p is not None:
                A[np.ix_(p, p)] += blk
                A[np.ix_(s, p)] -= blk
                A[np.ix_(p, s)] -= blk
    return K, C
