"""Position- and mass-dependent two-degree-of-freedom model of a ball screw drive (eq 6.1-6.17).

Coordinates (thesis eq 6.1-6.2, Varanasi & Nayfeh 2004): the motor angle is expressed as the
*virtual displacement* ``x1 = theta / n`` and the motor torque as the *virtual force*
``F1 = n T`` with the transmission ratio ``n = 2 pi / l`` (rad/m); ``x2`` is the carriage
displacement and ``F2`` a force on the carriage (the cutting force ``d2``).

Stiffness (eq 6.3-6.5).  The load path from the motor to the carriage is a chain of springs
in series: coupling ``k_c`` and screw torsion ``G J_p / c`` (mapped to the axial direction by
``(l / 2 pi)^2``), the nut balls ``k_n``, and the screw's axial support, which is the screw
segment on each side of the nut in series with its support bearing, the two sides in
parallel::

    k_t(c) = [ 1/(k_1 + k_2) + 1/k_n + (l/2pi)^2 (1/k_c + c/(G J_p)) ]^-1
    k_1 = [ c/(E A) + 1/k_b1 ]^-1,   k_2 = [ (L - c)/(E A) + 1/k_b2 ]^-1

The thesis prints ``c/(E I)`` in eq 6.4-6.5; the axial compliance of a bar segment is
``c/(E A)`` (``c/(E I)`` has the wrong unit), so ``A = pi d^2/4`` is used.  With clearance in
the far-end bearing (``far_end="clearance"``, thesis Figure 6.3) ``k_2 = 0``.

Inertia (eq 6.7-6.8).  ``m11 = n^2 (J + J11) + m``, ``m12 = n^2 J12 - m``,
``m22 = n^2 J22 + m + m_c``.  The thesis leaves ``J11, J12, J22, m`` to Varanasi & Nayfeh;
we obtain them by the Rayleigh-Ritz (Galerkin) method with the *static deflection shapes*
of the screw under the transmitted force: with ``delta = x1 - x2`` and the compliance
fractions ``a(z)`` of the torsional path, the screw rotation (in virtual-displacement units)
is ``x1 (1 - a(z)) + x2 a(z)`` and its axial displacement ``delta w(z)``, so that

    J11 = rho J_p int (1-a)^2 dz,  J12 = rho J_p int a (1-a) dz,  J22 = rho J_p int a^2 dz,
    m = rho A int w^2 dz

(``J11 + 2 J12 + J22 = rho J_p L``: a rigid motion carries the whole screw inertia).
Damping (eq 6.9): ``c1 = n^2 C_1``, ``c2 = C_2``, plus an optional modal damping across
``k_t`` (not in the thesis).  State space (eq 6.14-6.17): states ``[x1, x2, x1', x2']``,
inputs ``[F1, F2]``, outputs the four states.

References
----------
Varanasi, K. K., Nayfeh, S. A. (2004). The dynamics of lead-screw drives: low-order modeling
and experiments. J. Dyn. Sys., Meas., Control 126, 388-396.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from rotorlab.core.errors import ParameterError, message
from rotorlab.machining.ballscrew.spec import BallScrewSpec

__all__ = ["BallScrewModel", "StiffnessParts", "ballscrew_model", "equivalent_stiffness",
           "frequency_map", "stiffness_parts", "transmission_ratio"]


def transmission_ratio(spec: BallScrewSpec) -> float:
    """``n = 2 pi / l`` (rad/m): motor angle per carriage displacement.

    Examples
    --------
    >>> round(transmission_ratio(BallScrewSpec()), 2)
    1256.64
    """
    return 2.0 * math.pi / spec.lead


@dataclass(frozen=True)
class StiffnessParts:
    """Compliances of the load path at one carriage position (m/N unless noted).

    Attributes
    ----------
    k1, k2 : float
        Axial stiffness of the motor-side and far-side screw support paths (N/m).
    c_axial : float
        ``1/(k1 + k2)``.
    c_nut : float
        ``1/k_n``.
    c_coupling : float
        ``(l/2pi)^2 / k_c``.
    c_torsion : float
        ``(l/2pi)^2 c/(G J_p)``.
    k_t : float
        Equivalent stiffness, the inverse of the sum (N/m).
    """

    k1: float
    k2: float
    c_axial: float
    c_nut: float
    c_coupling: float
    c_torsion: float

    @property
    def compliance(self) -> float:
        return self.c_axial + self.c_nut + self.c_coupling + self.c_torsion

    @property
    def k_t(self) -> float:
        return 1.0 / self.compliance


def _section(spec: BallScrewSpec):
    d = spec.screw_diameter
    return math.pi * d**2 / 4.0, math.pi * d**4 / 32.0


def stiffness_parts(spec: BallScrewSpec, position: float) -> StiffnessParts:
    """Series/parallel parts of eq 6.3-6.5 at carriage position ``position`` (m)."""
    c = spec.check_position(position)
    A, Jp = _section(spec)
    EA, GJ = spec.E * A, spec.G * Jp
    r2 = (spec.lead / (2.0 * math.pi)) ** 2
    k1 = 1.0 / (c / EA + 1.0 / spec.k_bearing_left)
    k2 = 0.0 if spec.far_end == "clearance" else 1.0 / ((spec.length - c) / EA
                                                        + 1.0 / spec.k_bearing_right)
    return StiffnessParts(k1, k2, 1.0 / (k1 + k2), 1.0 / spec.k_nut, r2 / spec.k_coupling,
                          r2 * c / GJ)


def equivalent_stiffness(spec: BallScrewSpec, position: float) -> float:
    """Equivalent stiffness ``k_t(c)`` of eq 6.3 (N/m).

    Examples
    --------
    >>> round(equivalent_stiffness(BallScrewSpec(), 0.02) / 1e6, 1)
    39.6
    """
    return stiffness_parts(spec, position).k_t


def _shape_integrals(spec: BallScrewSpec, c: float, p: StiffnessParts):
    """Ritz integrals (J11, J12, J22) in kg m^2 and the axial mass m in kg."""
    A, Jp = _section(spec)
    L = spec.length
    ct = p.compliance
    a0 = p.c_coupling / ct
    a1 = (p.c_coupling + p.c_torsion) / ct

    def quad(u, v, length):          # int of (linear u->v)^2 over ``length``
        return length * (u * u + u * v + v * v) / 3.0

    def cross(u0, u1, v0, v1, length):  # int of (linear u) (linear v)
        return length * (2 * u0 * v0 + u0 * v1 + u1 * v0 + 2 * u1 * v1) / 6.0

    rest = L - c
    I_aa = quad(a0, a1, c) + rest * a1**2
    I_a1 = cross(a0, a1, 1 - a0, 1 - a1, c) + rest * a1 * (1 - a1)
    I_11 = quad(1 - a0, 1 - a1, c) + rest * (1 - a1) ** 2
    # axial displacement per unit delta: nut end u_c, supports u_0 (left), u_L (right)
    uc = p.c_axial / ct
    u0 = uc * p.k1 / spec.k_bearing_left
    uL = uc if spec.far_end == "clearance" else uc * p.k2 / spec.k_bearing_right
    m_ax = spec.rho * A * (quad(u0, uc, c) + quad(uc, uL, rest))
    rj = spec.rho * Jp
    return rj * I_11, rj * I_a1, rj * I_aa, m_ax


@dataclass(frozen=True)
class BallScrewModel:
    """Two-DOF ball screw model at one carriage position and mass (eq 6.6-6.15).

    Attributes
    ----------
    M, C, K : ndarray of shape (2, 2)
        Mass (kg), damping (N s/m) and stiffness (N/m) matrices in ``[x1, x2]``.
    position : float
        Carriage position c from the motor-side bearing (m).
    mass : float
        Carriage mass m_c (kg).
    k_t : float
        Equivalent stiffness (N/m).
    n : float
        Transmission ratio ``2 pi / l`` (rad/m).
    spec : BallScrewSpec
        The drive.
    """

    M: np.ndarray
    C: np.ndarray
    K: np.ndarray
    position: float
    mass: float
    k_t: float
    n: float
    spec: BallScrewSpec

    @property
    def rigid_mass(self) -> float:
        """Mass of the rigid-body motion ``m11 + 2 m12 + m22`` (kg)."""
        return float(self.M.sum())

    def natural_frequency(self) -> float:
        """Undamped frequency of the flexible (axial) mode (Hz).

        The non-zero root of ``det(K - w^2 M) = 0``:
        ``w^2 = k_t (m11 + 2 m12 + m22) / det(M)``.
        """
        M = self.M
        w2 = self.k_t * M.sum() / (M[0, 0] * M[1, 1] - M[0, 1] ** 2)
        return math.sqrt(w2) / (2.0 * math.pi)

    def matrices(self):
        """State matrices ``(A, B)`` of eq 6.15 (states ``[x1, x2, x1', x2']``)."""
        Mi = np.linalg.inv(self.M)
        Z, I2 = np.zeros((2, 2)), np.eye(2)
        A = np.block([[Z, I2], [-Mi @ self.K, -Mi @ self.C]])
        B = np.vstack([Z, Mi])
        return A, B

    def state_space(self):
        """``control.StateSpace`` of eq 6.14: inputs ``[F1, F2]`` (N), outputs the states."""
        import control

        A, B = self.matrices()
        return control.ss(A, B, np.eye(4), np.zeros((4, 2)),
                          inputs=["F1", "F2"], outputs=["x1", "x2", "v1", "v2"])

    def torque_plant(self):
        """Motor torque T (N m) -> motor angle (rad), motor speed (rad/s), carriage x2 (m)."""
        import control

        A, B = self.matrices()
        n = self.n
        C = np.array([[n, 0, 0, 0], [0, 0, n, 0], [0, 1, 0, 0]], float)
        return control.ss(A, B[:, :1] * n, C, np.zeros((3, 1)),
                          inputs=["T"], outputs=["theta", "omega", "x2"])

    def frf(self, freq_hz) -> np.ndarray:
        """Receptances ``(M s^2 + C s + K)^-1`` (m/N), ndarray of shape (n_freq, 2, 2)."""
        s = 2j * np.pi * np.atleast_1d(np.asarray(freq_hz, float))
        D = (s[:, None, None] ** 2 * self.M + s[:, None, None] * self.C + self.K)
        return np.linalg.inv(D)


def ballscrew_model(spec: BallScrewSpec, position: float, mass: float | None = None
                    ) -> BallScrewModel:
    """Build the model at carriage position ``position`` (m) and carriage mass ``mass`` (kg).

    Parameters
    ----------
    spec : BallScrewSpec
        The drive (not modified).
    position : float
        Carriage distance from the motor-side bearing (m), in (0, L].
    mass : float, optional
        Carriage mass (kg); ``spec.carriage_mass`` by default.

    Returns
    -------
    BallScrewModel

    Raises
    ------
    ParameterError
        For a position outside the screw or a non-positive mass.

    Examples
    --------
    >>> m = ballscrew_model(BallScrewSpec(), 0.02)
    >>> round(m.natural_frequency())
    210
    """
    c = spec.check_position(position)
    mc = spec.carriage_mass if mass is None else float(mass)
    if not (mc > 0 and math.isfinite(mc)):
        raise ParameterError(message("The carriage 'mass'", "a positive number (kg)", mass,
                                     "give e.g. 25."))
    n = transmission_ratio(spec)
    parts = stiffness_parts(spec, c)
    kt = parts.k_t
    J11, J12, J22, m_ax = _shape_integrals(spec, c, parts)
    M = np.array([[n**2 * (spec.motor_inertia + J11) + m_ax, n**2 * J12 - m_ax],
                  [n**2 * J12 - m_ax, n**2 * J22 + m_ax + mc]])
    E = np.array([[1.0, -1.0], [-1.0, 1.0]])
    C = np.diag([n**2 * spec.motor_damping, spec.carriage_damping])
    if spec.transmission_damping_ratio > 0:
        w = math.sqrt(kt * M.sum() / np.linalg.det(M))
        C = C + 2.0 * spec.transmission_damping_ratio * kt / w * E
    return BallScrewModel(M, C, kt * E, c, mc, kt, n, spec)


def frequency_map(spec: BallScrewSpec, positions, masses) -> np.ndarray:
    """Flexible-mode frequency (Hz), ndarray of shape (n_masses, n_positions)."""
    pos = np.atleast_1d(np.asarray(positions, float))
    ms = np.atleast_1d(np.asarray(masses, float))
    return np.array([[ballscrew_model(spec, c, m).natural_frequency() for c in pos]
                     for m in ms])
