"""Boring with a flexible cantilever bar: stationary (SB) and rotating (RB) bar (thesis chapter 8).

Structure (thesis section 8.4)
    The bar (0.6 m, D 70 mm, steel) is a clamped-free Euler-Bernoulli beam
    (:mod:`rotorlab.machining.beam`); its first mode gives the frequency ``omega``, the
    mass-normalised tip deflection ``psi1``, tip slope ``psi2`` and the deflection ``psi3`` at the
    actuator (60 mm from the clamp). As in eq 8.19-8.21 the three coordinates — tip slope
    ``theta``, tip deflections ``x`` (radial) and ``y`` (tangential) — each follow the first mode:
    ``theta'' + 2 zeta omega theta' + omega^2 theta = psi2^2 mu Fz``, ``x'' + ... = psi1^2 Fx``,
    ``y'' + ... = psi1^2 Fy``, where ``mu`` is the distance of the cutting edge from the bar axis,
    so that the edge moves by ``mu theta`` in the feed direction z.

Cutting force
    The oblique force of chapter 7 (eq 7.20-7.22) on the displacements ``(mu theta, x)``; one
    delay ``T = 60/n``. The directional matrix is rank one, ``G = f c^T``
    (:func:`cutting_vectors`: force direction ``f`` (N/m^2), chip direction ``c``), the chip
    thickness ``h = f0 cos(alpha) - c . (d(t) - d(t - T))``.

Bore errors (eq 8.6-8.14), exact additive form
    Ovality and eccentricity make the width of cut periodic: ``b(t) = w + delta(chi t)`` with
    ``w`` the minimum width (the lobe parameter) and ``delta >= 0`` the bore error
    (:func:`bore_error`): ``delta = R_max - R(chi t)`` on the ellipse of eq 8.8 (twice per
    revolution), and eq 8.14 minus its minimum for the eccentric bore (once per revolution, semi
    axes ``R_min + b`` and ``R_min + b + 2 Delta``, evaluated at ``b = reference_depth``; the
    dependence of ``delta`` on ``b`` is of relative order ``b / R`` ~ 0.2 %). The engine takes
    this depth-independent offset exactly (``RegenerativeModel.depth_offset_fn``). The former
    proportional form ``b(t) = w s(chi t)`` (:func:`width_ratio`), exact only at
    ``w = reference_depth``, is kept for comparison (``bore_error_model = "ratio"``).

Rotating bar (eq 8.15-8.18, 8.37), two chip models
    The forces Fx, Fy rotate with the bar angle ``chi t``. ``rb_frame = "thesis"`` (eq 8.17-8.18,
    8.37): the chip thickness uses the fixed x deflection, ``H = R(chi t) G``.
    ``rb_frame = "rotating"`` (physically consistent): the chip thickness is measured along the
    rotating cutting direction too, ``H = R G R^T``. The bar is axisymmetric (equal x and y
    modes), so in coordinates that rotate with the bar, ``xi = R^T [x, y]``, the consistent model
    is *autonomous*: ``xi'' + (2 zeta w + 2 chi J) xi' + ((w^2 - chi^2) + 2 zeta w chi J) xi =
    psi1^2 G (xi(t - T) - xi(t))`` with ``J = [[0, -1], [1, 0]]`` (``R(t - T) = R(t)``), so its
    lobes follow exactly from the frequency-domain method (:func:`rotating_frame_structure`,
    :func:`rotating_frame_critical_depth`), open loop. A controller acting along the fixed x
    axis only breaks the symmetry (periodic again).

Control (eq 8.29-8.33)
    The actuator force enters the x equation with ``psi1 psi3`` (eq 8.30); the controller
    measures the tip deflection x (``sensor = "tip"``, eq 8.30) or the bar at the actuator.
"""

from __future__ import annotations

import numpy as np

from rotorlab.machining.beam import stepped_beam
from rotorlab.machining.forces import edge_directional_matrix, rotating_force_matrix
from rotorlab.machining.spec import BoringSpec

__all__ = ["bar_modes", "width_ratio", "bore_error", "cutting_vectors", "boring_H", "boring_structure",
           "boring_model", "rotating_frame_structure", "rotating_frame_critical_depth"]


def bar_modes(spec: BoringSpec, n_modes: int = 4) -> dict:
    """Natural frequencies and first-mode shape coefficients of the cantilever bar.

    Returns
    -------
    dict
        ``frequencies_hz`` (n_modes,) (Hz), ``psi1`` tip deflection, ``psi2`` tip slope (per m),
        ``psi3`` deflection at the actuator (kg^-1/2), all of the first mode, computed from the
        FE model (overrides in the spec are *not* applied here).

    Examples
    --------
    >>> m = bar_modes(BoringSpec())
    >>> round(float(m["frequencies_hz"][0]), 1), round(float(m["psi1"]), 4)
    (141.1, 0.4713)
    """
    beam = stepped_beam([spec.bar_length], [spec.bar_diameter], spec.E, spec.rho, "clamped", "free",
                        spec.n_elements)
    f, V = beam.modes(n_modes)
    L = spec.bar_length
    return {
        "frequencies_hz": f,
        "psi1": float(beam.mode_shape(V, L)[0, 0]),
        "psi2": float(beam.mode_shape(V, L, slope=True)[0, 0]),
        "psi3": float(beam.mode_shape(V, spec.actuator_location)[0, 0]),
    }


def _modal_parameters(spec: BoringSpec) -> tuple[float, float, float, float]:
    m = bar_modes(spec, 1)
    f = spec.frequency_hz if spec.frequency_hz is not None else float(m["frequencies_hz"][0])
    if spec.mode_shapes is not None:
        p1, p2, p3 = spec.mode_shapes
    else:
        p1, p2, p3 = m["psi1"], m["psi2"], m["psi3"]
    return f, p1, p2, p3


def width_ratio(spec: BoringSpec, angle) -> np.ndarray:
    """Width of cut over the reference width, ``b(t)/b_ref``, at spindle angle ``chi t`` (rad).

    Ovality (eq 8.9): ``b = b_ref + R_max - R(chi t)`` with the ellipse radius ``R``.
    Eccentricity (eq 8.14): ``b = R_e(chi t / 2) - R_min`` with semi-axes ``R_min + b_ref`` and
    ``R_min + b_ref + 2 Delta``. Without bore errors the ratio is 1.

    Examples
    --------
    >>> s = width_ratio(BoringSpec(ovality={}), np.array([0.0, np.pi / 2]))
    >>> s.round(6).tolist()  # 0.2 mm at the major axis, 0.3 mm at the minor axis
    [1.0, 1.5]
    """
    ang = np.asarray(angle, dtype=float)
    b0 = spec.reference_depth
    if spec.ovality is not None:
        a, b = spec.ovality.major_radius, spec.ovality.minor_radius
        R = a * b / np.sqrt(a**2 * np.sin(ang) ** 2 + b**2 * np.cos(ang) ** 2)
        return (b0 + a - R) / b0
    if spec.eccentricity is not None:
        r0, d = spec.eccentricity.bore_radius, spec.eccentricity.eccentricity
        aa, bb = r0 + b0, r0 + b0 + 2 * d
        th = ang / 2.0
        R = aa * bb / np.sqrt(aa**2 * np.sin(th) ** 2 + bb**2 * np.cos(th) ** 2)
        return (R - r0) / b0
    return np.ones_like(ang)


def bore_error(spec: BoringSpec, angle) -> np.ndarray:
    """Additive bore error ``delta(chi t) = b(t) - b_min >= 0`` (m) at spindle angle ``chi t`` (rad).

    Ovality (eq 8.8-8.9): ``delta = R_max - R(chi t)``, ``R`` on the ellipse with semi-axes
    ``major_radius`` > ``minor_radius``. Eccentricity (eq 8.12-8.14): ``delta = R_e(chi t/2) -
    (R_min + b)``, semi-axes ``R_min + b`` and ``R_min + b + 2 Delta`` with ``b`` the
    ``reference_depth``. Zero without bore errors.

    Parameters
    ----------
    spec : BoringSpec
        Process with ``ovality`` or ``eccentricity``.
    angle : array_like
        Spindle (workpiece or bar) angle ``chi t`` (rad).

    Returns
    -------
    ndarray
        ``delta`` (m), same shape as ``angle``.

    Examples
    --------
    >>> d = bore_error(BoringSpec(ovality={}), np.array([0.0, np.pi / 2]))
    >>> (1e3 * d).round(6).tolist()   # 0 at the major axis, 0.1 mm at the minor axis
    [0.0, 0.1]
    """
    ang = np.asarray(angle, dtype=float)
    if spec.ovality is not None:
        a, b = spec.ovality.major_radius, spec.ovality.minor_radius
        R = a * b / np.sqrt(a**2 * np.sin(ang) ** 2 + b**2 * np.cos(ang) ** 2)
        return a - R
    if spec.eccentricity is not None:
        r0, d = spec.eccentricity.bore_radius, spec.eccentricity.eccentricity
        aa, bb = r0 + spec.reference_depth, r0 + spec.reference_depth + 2 * d
        th = ang / 2.0
        R = aa * bb / np.sqrt(aa**2 * np.sin(th) ** 2 + bb**2 * np.cos(th) ** 2)
        return R - aa
    return np.zeros_like(ang)


def cutting_vectors(spec: BoringSpec) -> tuple[np.ndarray, np.ndarray, float]:
    """Rank-one factors of the directional matrix: ``G3 = outer(force, chip)``.

    Returns
    -------
    force : ndarray of shape (3,)
        Force per unit width and chip thickness on (z, x, y) (N/m^2): ``X cos(alpha)``.
    chip : ndarray of shape (3,)
        Chip-thickness direction on the edge displacements (z, x, y) (-): ``(cos a, sin a, 0)``.
    feed_factor : float
        ``cos(alpha)``: the static chip thickness is ``f0 cos(alpha)`` (eq 7.17).

    Examples
    --------
    >>> f, c, k = cutting_vectors(BoringSpec())
    >>> bool(np.allclose(np.outer(f, c), boring_H(BoringSpec())))
    True
    """
    from rotorlab.machining.forces import tool_rotation

    co = spec.coefficients
    a = np.radians(co.alpha_deg)
    X = tool_rotation(a, np.radians(co.beta_deg), np.radians(co.gamma_deg)) @ np.array([co.kn, co.kr, co.kt])
    return X * np.cos(a), np.array([np.cos(a), np.sin(a), 0.0]), float(np.cos(a))


def boring_H(spec: BoringSpec) -> np.ndarray:
    """Constant part of the 3 x 3 directional matrix on the edge displacements (mu theta, x, y) (N/m^2)."""
    return edge_directional_matrix(spec.coefficients)


def boring_structure(spec: BoringSpec):
    """Three-coordinate modal structure (theta, x, y) of eq 8.19-8.21 with actuator and sensor in x.

    Returns
    -------
    rotorlab.stability.ModalStructure
        Directions (z at the edge = mu theta, x, y); mode shapes ``mu psi2``, ``psi1``, ``psi1``.
    """
    from rotorlab.stability import ModalStructure

    f, p1, p2, p3 = _modal_parameters(spec)
    mu = spec.edge_radius
    shapes = np.diag([mu * p2, p1, p1])
    act = np.array([[0.0, p3, 0.0]])
    sens = np.array([[0.0, p1 if spec.sensor == "tip" else p3, 0.0]])
    return ModalStructure([f, f, f], [spec.damping_ratio] * 3, shapes, actuator_shapes=act,
                          sensor_shapes=sens)


def boring_model(spec: BoringSpec):
    """The regenerative boring model (SB eq 8.22-8.28, RB eq 8.37) as a RegenerativeModel.

    Examples
    --------
    >>> model = boring_model(BoringSpec(rotating=True))
    >>> round(model.period_fn(600.0), 6)
    0.1
    """
    from rotorlab.machining.controllers import build_controller
    from rotorlab.stability import RegenerativeModel

    H3 = boring_H(spec)
    bore = spec.ovality is not None or spec.eccentricity is not None
    periodic = spec.rotating or bore
    consistent = spec.rb_frame == "rotating"
    ratio = bore and spec.bore_error_model == "ratio"

    def H_fn(t, speed_rpm):
        t = np.atleast_1d(np.asarray(t, float))
        ang = 2 * np.pi * speed_rpm / 60.0 * t
        if spec.rotating:
            H = rotating_force_matrix(H3, ang, consistent)
        else:
            H = np.broadcast_to(H3, (t.size, 3, 3))
        if ratio:
            H = H * width_ratio(spec, ang)[:, None, None]
        return H[:, None]

    def offset(t, speed_rpm):
        return bore_error(spec, 2 * np.pi * speed_rpm / 60.0 * np.atleast_1d(np.asarray(t, float)))

    kind = "RB" if spec.rotating else "SB"
    return RegenerativeModel(boring_structure(spec), H_fn, lambda n: np.array([60.0 / n]),
                             (lambda n: 60.0 / n) if periodic else None,
                             controller=build_controller(spec.controller),
                             name=f"boring ({kind})",
                             depth_offset_fn=offset if (bore and not ratio) else None)


def rotating_frame_structure(spec: BoringSpec, speed_rpm: float):
    """The rotating bar in coordinates that turn with it: an autonomous structure (open loop).

    State ``[q_theta, xi_1, xi_2, q_theta', xi_1', xi_2']`` with ``xi = R(chi t)^T [q_x, q_y]``;
    see the module docstring. Used with the constant matrix ``G3`` (:func:`boring_H`), this is
    the ``rb_frame = "rotating"`` model exactly.

    Parameters
    ----------
    spec : BoringSpec
        Rotating bar (``rotating = True``, ``rb_frame = "rotating"``), no controller, no bore
        error.
    speed_rpm : float
        Bar speed (rpm).

    Returns
    -------
    rotorlab.stability.Structure
    """
    from rotorlab.core.errors import ParameterError, message
    from rotorlab.stability import Structure

    if not spec.rotating or spec.rb_frame != "rotating" or spec.controller is not None \
            or spec.ovality is not None or spec.eccentricity is not None:
        raise ParameterError(message("The rotating-frame formulation", "a rotating bar with "
                                     "rb_frame = 'rotating', open loop, no bore error",
                                     f"rotating={spec.rotating}, rb_frame={spec.rb_frame!r}, "
                                     f"controller={spec.controller is not None}",
                                     "use boring_model (periodic) for the other cases."))
    f, p1, p2, _ = _modal_parameters(spec)
    w = 2 * np.pi * f
    z = spec.damping_ratio
    chi = 2 * np.pi * float(speed_rpm) / 60.0
    J = np.array([[0.0, -1.0], [1.0, 0.0]])
    K = np.zeros((3, 3))
    C = np.zeros((3, 3))
    K[0, 0], C[0, 0] = w**2, 2 * z * w
    K[1:, 1:] = (w**2 - chi**2) * np.eye(2) + 2 * z * w * chi * J
    C[1:, 1:] = 2 * z * w * np.eye(2) + 2 * chi * J
    A0 = np.block([[np.zeros((3, 3)), np.eye(3)], [-K, -C]])
    psi = np.diag([spec.edge_radius * p2, p1, p1])
    Bf = np.vstack([np.zeros((3, 3)), psi.T])
    Cf = np.hstack([psi, np.zeros((3, 3))])
    return Structure(A0, Bf, Cf)


def rotating_frame_critical_depth(spec: BoringSpec, speeds_rpm) -> tuple[np.ndarray, np.ndarray]:
    """Exact open-loop critical depth (m) of the consistent rotating-bar model per speed.

    Frequency-domain D-subdivision (:func:`rotorlab.stability.tlusty.critical_depth`) on the
    autonomous rotating-frame structure, one speed at a time (the structure depends on the
    speed through the frame rotation).

    Returns
    -------
    depth_m, frequency_hz : ndarray of shape (n_speed,)
        Critical depth (m) and the chatter frequency seen in the rotating frame (Hz).
    """
    from rotorlab.stability.tlusty import critical_depth

    speeds = np.atleast_1d(np.asarray(speeds_rpm, float))
    H3 = boring_H(spec)
    b = np.empty(speeds.size)
    fc = np.empty(speeds.size)
    for i, n in enumerate(speeds):
        st = rotating_frame_structure(spec, n)
        with np.errstate(divide="ignore", invalid="ignore"):
            bi, fi = critical_depth(H3, [n], structure=st, n_freq=8000, return_frequency=True)
        b[i], fc[i] = bi[0], fi[0]
    return b, fc
