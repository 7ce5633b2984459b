"""Plant of the chapter-7 chatter control: frozen points, design plant, LPV polytope, delay model.

Frozen point (pass q1, tool location q2)
    The FE modes of the partly machined stepped shaft (:func:`rotorlab.machining.turning.
    shaft_modes`): first bending frequency ``omega`` (rad/s), mass-normalised shapes at the
    tool ``phi_t`` and at the actuator/sensor ``phi_a`` (kg^-1/2) -- the quantities the
    thesis fits by cubics, eq 7.25-7.27 (:func:`rotorlab.machining.turning.lpv_fit`).

Cutting force (eq 7.20-7.22)
    The directional matrix is rank one, ``H = v w^T`` with the chip direction
    ``w = (cos a, sin a, 0)`` on (z, x, y) and ``v = H[:, 0] / cos a`` (N/m^2): the force is
    ``F = b v (h(t - T) - h(t))`` with the chip-thickness variation ``h = w . d``.

Design plant (physical coordinates, states ``[z, z', xi, eta, f_a, y_f]``)
    tool ``z`` (m); shaft deflection at the tool ``xi = phi_t q`` (m) and its energy-normalised
    velocity ``eta = xi'/omega`` (m); actuator force ``f_a``
    (N) following the command ``u`` through the current loop ``w_a / (s + w_a)``; sensor state
    ``y_f`` (first-order probe bandwidth ``w_s``) measured with noise. The instantaneous part of
    the cutting force at the design depth ``b`` is in ``A`` (eq 7.23's ``A``); the delayed part
    is the exogenous input ``w1 = h(t - T)`` and the chip thickness the output ``z1 = h(t)``.
    The y mode is dropped (it is driven by Fy but neither changes the chip nor is sensed).
    For the H-infinity/LPV syntheses a measurement washout state ``y_w`` is appended
    (:func:`washout_filter`): the controllers then have (almost) no DC gain.

Delay model (eq 7.28)
    Regeneration closes ``h(t - T) = e^{-sT} h``: with ``T_hh`` the closed-loop map
    ``w1 -> z1``, the characteristic equation is ``1 - T_hh(s) e^{-sT} = 0``. If ``T_hh`` is
    stable and ``||T_hh||_inf < 1`` the cut is stable for **every** delay (small gain), and for
    this SISO loop ``|b g_b| < 1`` is exactly Tlusty's ``b < -1/(2 Re g)``: the absolute
    (speed-independent) critical depth. A Pade approximant ``R_n`` (eq 7.28: n = 2) is only
    useful where ``|e^{-iwT} - R_n(iw)|`` is small: :func:`pade_error` measures it and
    :func:`delay_model` picks the smallest adequate order, or -- when none up to
    ``pade_max_order`` is -- models the delay as the unit-norm uncertainty above (the uniform
    error of approximating an all-pass that turns much faster than ``R_n`` over the band is
    ``1 + |R_n|``, smallest for ``R_n = 0``: order 0 with error bound exactly 1). At 600 rpm
    (T = 0.1 s) and a 300 Hz chatter band the adequate order is about 110.

LPV polytope (eq 7.29-7.31)
    In the coordinates ``(xi, xi'/omega)`` the plant matrices are exactly affine in the
    scheduling vector ``p = (omega, phi_t^2/omega, phi_t phi_a/omega, phi_a^2/omega,
    phi_a/phi_t)`` (constant and duplicated entries removed: collocated, ``phi_a = phi_t``,
    leaves two, four vertices). In the plain ``(xi, xi')`` coordinates the family
    ``xi'' + 2 zeta omega xi' + omega^2 xi`` has no common quadratic Lyapunov function once the
    frequency spread exceeds roughly the damping ratio (here +-8 % against 2 %), and the LMIs
    are infeasible wherever the actuator has little authority (near the chuck); the
    normalised coordinates make the common certificate a frequency-dependent one in physical
    coordinates, valid for frozen parameters and for the slow variation of a turning pass
    (the neglected term is ``omega'/omega``, about 1e-4 1/s here). The polytope is the box of
    ``p`` over the (pass, location) grid and the vertex weights are multilinear in ``p``.
    :class:`LPVPlant` fits the affine map on the grid (residual reported), gives the vertex
    plants and the weights, with ``p`` computed from the cubic fits of eq 7.25-7.27 or the FE.
"""

from __future__ import annotations

import itertools
import json
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from rotorlab.core.errors import ParameterError, message
from rotorlab.machining.turning import turning_H
from rotorlab.machining.turning_control.spec import TurningControlSpec

__all__ = ["FrozenPoint", "frozen_point", "force_vectors", "design_plant", "pade_error",
           "delay_model", "LPVPlant", "lpv_plant", "static_deflection", "to_si", "LENGTH_SCALE",
           "washout_filter", "WASHOUT_LEAK", "LPV_NOISE_THROUGH"]


@dataclass(frozen=True)
class FrozenPoint:
    """Shaft modal data at one (pass, location).

    Attributes
    ----------
    pass_number : float
        Pass in progress (-).
    location : float
        Tool location from the chuck (m).
    omega : float
        First shaft bending frequency (rad/s).
    phi_t, phi_a : float
        Mass-normalised shape at the tool and at the actuator (kg^-1/2).
    """

    pass_number: float
    location: float
    omega: float
    phi_t: float
    phi_a: float


def _shaft_at(spec: TurningControlSpec, pass_number: float, location: float):
    L = float(sum(spec.shaft.step_lengths))
    if not (0.0 <= location <= L):
        raise ParameterError(message("The tool location", f"on the shaft, within [0, {L:g}] m from the chuck",
                                     location, "give a location on the shaft in metres."))
    if not (0.0 <= pass_number <= spec.shaft.n_passes):
        raise ParameterError(message("The pass number", f"between 0 and n_passes = {spec.shaft.n_passes} "
                                     "(a later pass would remove more than the remaining radius)",
                                     pass_number, "give a pass of the machining plan."))
    return spec.shaft.replace(pass_number=float(pass_number), tool_location=float(location), controller=None)


def frozen_point(spec: TurningControlSpec, pass_number: float, location: float) -> FrozenPoint:
    """FE modal data at (pass, location) (see :class:`FrozenPoint`).

    Same FE model and sign convention as :func:`rotorlab.machining.turning.shaft_modes`
    (largest nodal deflection positive), evaluated with one shape-function call per point and
    cached (the dense verification grids need hundreds of points).
    """
    sh = _shaft_at(spec, pass_number, location)
    om, pt, pa = _first_mode(sh.to_json(), float(location), float(location + sh.actuator_offset))
    return FrozenPoint(float(pass_number), float(location), om, pt, pa)


@lru_cache(maxsize=8192)
def _first_mode(shaft_json: str, x_tool: float, x_act: float) -> tuple[float, float, float]:
    import scipy.linalg

    from rotorlab.machining.beam import hermite
    from rotorlab.machining.spec import TurningSpec
    from rotorlab.machining.turning import shaft_beam

    sh = TurningSpec(**json.loads(shaft_json)["spec"])
    beam = shaft_beam(sh)
    if not (0.0 <= x_act <= beam.length):
        raise ParameterError(message("The actuator position tool_location + actuator_offset",
                                     f"within the shaft [0, {beam.length:g}] m", x_act,
                                     "reduce the actuator offset."))
    lam, V = scipy.linalg.eigh(beam.K, beam.M, subset_by_index=[0, 0])
    full = np.zeros(2 * beam.nodes.size)
    full[beam.free] = V[:, 0]
    w_nodes = full[0::2]
    sgn = np.sign(w_nodes[np.argmax(np.abs(w_nodes))]) or 1.0
    full *= sgn
    out = []
    for x in (x_tool, x_act):
        e = int(np.clip(np.searchsorted(beam.nodes, x, side="right") - 1, 0, beam.EI.size - 1))
        Le = beam.nodes[e + 1] - beam.nodes[e]
        N, _ = hermite((x - beam.nodes[e]) / Le, Le)
        out.append(float(N[0] @ full[2 * e:2 * e + 4]))
    return float(np.sqrt(max(lam[0], 0.0))), out[0], out[1]


def force_vectors(spec: TurningControlSpec) -> tuple[np.ndarray, np.ndarray]:
    """Rank-one factors ``H = v w^T`` of the turning force matrix (eq 7.20-7.22).

    Returns
    -------
    v : ndarray of shape (3,)
        Force per unit chip thickness and depth on (z, x, y) (N/m^2).
    w : ndarray of shape (3,)
        Chip direction on (z, x, y) (-): ``h = w . d``.
    """
    H = turning_H(spec.shaft)
    a = np.deg2rad(spec.shaft.coefficients.alpha_deg)
    w = np.array([np.cos(a), np.sin(a), 0.0])
    v = H[:, 0] / np.cos(a)
    if not np.allclose(np.outer(v, w), H, rtol=1e-9, atol=1e-6 * np.abs(H).max()):
        raise ParameterError(message("The turning force matrix", "rank one (eq 7.20-7.22)", H.round(1).tolist(),
                                     "check the cutting coefficients."))
    return v, w


def collocated(spec: TurningControlSpec) -> bool:
    """True when the actuator/sensor sits at the tool (``actuator_offset == 0``)."""
    return spec.shaft.actuator_offset == 0.0


def _actuator_constants(spec: TurningControlSpec) -> tuple[float, float]:
    act = spec.actuator.actuator()
    return act.current_gain, act.negative_stiffness


def design_plant(spec: TurningControlSpec, point: FrozenPoint, depth: float | None = None,
                 tool: bool = True, sensor: bool = True, washout: bool = False,
                 noise_through_washout: float = 1.0):
    """Generalised plant ``[h(t-T), n, u] -> [h, rho u, y]`` at a frozen point.

    Parameters
    ----------
    spec : TurningControlSpec
        Study spec (tool, force, actuator, sensor, weights).
    point : FrozenPoint
        Shaft modal data.
    depth : float, optional
        Depth of cut in the plant (m); default ``spec.design_depth``.
    tool : bool
        Keep the tool mode (states ``z, z'``). The syntheses use ``tool=False``: the tool
        (100 Hz, k = 2e7 N/m) is barely controllable from the actuator on the shaft and makes
        the LMIs stiff (its certificate entries are 1e4 times the shaft's); every design is
        then verified on the plant with the tool (and on the full engine model).
    sensor : bool
        Keep the probe's first-order bandwidth (state ``y_f``). The syntheses drop it when the
        sensor is collocated with the tool (``actuator_offset = 0``: the measurement matrix is
        then parameter independent); its 5 kHz pole would otherwise sit outside any useful
        closed-loop pole bound. Verification keeps it.
    washout : bool
        Append the measurement washout ``(s + r w_h) / (s + w_h)`` (``w_h = 2 pi
        design.washout_hz``, ``r`` = :data:`WASHOUT_LEAK`, state ``y_w``, m): the measured
        output becomes ``y - (1 - r) y_w`` with ``y_w' = w_h (y - y_w)``. The H-infinity and LPV syntheses use it (their controllers
        then have no DC gain, see :func:`washout_filter`); the verification plant leaves it
        out and puts the filter into the controller instead (same loop).
    noise_through_washout : float
        With ``washout``: the fraction of the design noise that passes through the filter
        (the rest enters after it) (-). With all of it through (1, the physical order), the
        noise-to-control channel does not see the controller's gain below the washout corner
        and the syntheses cancel the washout's zero ``-r w_h``: the Riccati (central)
        controller inverts it completely (the same 1.0e5 N/m DC gain as without a washout),
        the LPV one keeps ~0.8 N/um down to 0.5 Hz. The noise weight then penalises the
        controller's low-frequency gain. The nominal design uses 0 (noise after the filter);
        the LPV one :data:`LPV_NOISE_THROUGH` = 0.1 (with 0 the LMI solver fails on this
        plant; 0.1 gives 0.16 N/um at 0.5 Hz and the same gamma).

    Returns
    -------
    control.StateSpace
        States ``[z, z', xi, eta, f_a, y_f]`` (m, m/s, m, m, N, m); inputs ``w1`` delayed chip
        thickness (um), ``w2`` normalised sensor noise (-), ``u`` force command (N); outputs
        ``z1`` chip thickness (um), ``z2 = effort_weight * u`` (um), ``y`` measured deflection
        (um). Lengths at the ports are in micrometres (:data:`LENGTH_SCALE`) so that D12 and D21
        are O(0.1) rather than O(1e-7): a controller of this plant maps um to N (see
        :func:`to_si`).
    """
    import control

    b = spec.design_depth if depth is None else float(depth)
    sh = spec.shaft
    m, c, k = sh.tool_mass, sh.tool_damping, sh.tool_stiffness
    v, w = force_vectors(spec)
    _, kx = _actuator_constants(spec)
    wa = 2 * np.pi * spec.actuator.current_loop_hz
    ws = 2 * np.pi * spec.sensor.bandwidth_hz
    om, pt, pa = point.omega, point.phi_t, point.phi_a
    zeta = sh.shaft_damping_ratio
    A = np.zeros((6, 6))
    A[0, 1] = A[2, 3] = 1.0
    A[1] = [-(k + b * v[0] * w[0]) / m, -c / m, -b * v[0] * w[1] / m, 0, 0, 0]
    A[3] = [-b * pt**2 * v[1] * w[0], 0, -om**2 - b * pt**2 * v[1] * w[1] + pa**2 * kx, -2 * zeta * om,
            pt * pa, 0]
    A[4, 4] = -wa
    A[5, 2], A[5, 5] = ws * pa / pt, -ws
    B = np.zeros((6, 3))
    B[1, 0], B[3, 0] = b * v[0] / m, b * pt**2 * v[1]
    B[4, 2] = wa
    C = np.zeros((3, 6))
    C[0, 0], C[0, 2] = w[0], w[1]
    C[2, 5] = 1.0
    D = np.zeros((3, 3))
    D[1, 2] = spec.design.effort_weight
    D[2, 1] = spec.design.noise_weight
    S = LENGTH_SCALE
    B[:, 0] /= S
    C *= S
    D[1:, :] *= S
    # energy-normalised shaft velocity eta = xi'/omega: the oscillator block becomes
    # [[0, omega], [-omega, -2 zeta omega]] (affine in omega; V = xi^2 + eta^2 is a common
    # Lyapunov function of the undamped family for every omega)
    Sd = np.ones(6)
    Sd[3] = 1.0 / om
    A = (Sd[:, None] * A) / Sd[None, :]
    B = Sd[:, None] * B
    C = C / Sd[None, :]
    keep = [0, 1, 2, 3, 4, 5] if tool else [2, 3, 4, 5]
    if not sensor:
        # y = xi (phi_a / phi_t) + noise directly; exact only when collocated
        C[2] = 0.0
        C[2, 2] = LENGTH_SCALE * pa / pt
        keep = keep[:-1]
    A, B, C = A[np.ix_(keep, keep)], B[keep], C[:, keep]
    if washout:
        wh = 2 * np.pi * spec.design.washout_hz
        n = A.shape[0]
        # y_w in metres like the plant states (an um state would put 1e7 entries into A)
        A = np.block([[A, np.zeros((n, 1))], [wh * C[2:3] / S, -wh * np.ones((1, 1))]])
        B = np.vstack([B, (float(noise_through_washout) * wh / S) * D[2:3]])
        C = np.hstack([C, np.array([[0.0], [0.0], [-(1.0 - WASHOUT_LEAK) * S]])])
    return control.ss(A, B, C, D)


#: Fraction of the design noise through the washout in the LPV design plant (see design_plant).
LPV_NOISE_THROUGH = 0.1

#: DC gain of the washout ``(s + r w_h) / (s + w_h)`` (-): a pure ``s / (s + w_h)`` puts an
#: invariant zero of the measurement channel at s = 0, which the Riccati/LMI syntheses reject.
WASHOUT_LEAK = 1e-3


def washout_filter(spec: TurningControlSpec):
    """The measurement washout ``W = (s + r w_h) / (s + w_h)`` (um -> um), ``r`` = :data:`WASHOUT_LEAK`.

    A controller designed on ``design_plant(..., washout=True)`` is implemented as
    ``K(s) W(s)`` on the raw measurement; ``W(0) = r = 1e-3``, so the implemented controller's
    DC gain is 1e-3 of the design's (practically no static actuator force against the
    feed-force deflection).
    """
    import control

    wh = 2 * np.pi * spec.design.washout_hz
    return control.ss([[-wh]], [[wh]], [[-(1.0 - WASHOUT_LEAK)]], [[1.0]])


#: Port length unit of the design plant: 1e6 (micrometres).
LENGTH_SCALE = 1e6


def to_si(K):
    """Controller of the design plant (um -> N) as an SI controller (m -> N)."""
    import control

    return control.ss(K.A, np.asarray(K.B) * LENGTH_SCALE, K.C, np.asarray(K.D) * LENGTH_SCALE)


def static_deflection(spec: TurningControlSpec, point: FrozenPoint, depth: float | None = None) -> float:
    """Static shaft deflection at the actuator under the feed force (m), first mode.

    ``x_a = phi_a phi_t Fx / omega^2`` with ``Fx = b f0 v_x cos(alpha)`` (the static part of
    eq 7.21); the tool deflection's feedback on the chip is neglected (a few per cent).
    """
    b = spec.design_depth if depth is None else float(depth)
    v, w = force_vectors(spec)
    Fx = b * spec.feed * v[1] * w[0]
    return abs(point.phi_a * point.phi_t * Fx / point.omega**2)


# -- delay model -----------------------------------------------------------------------------
def pade_error(delay: float, order: int, band_hz, n: int = 4001) -> float:
    """Largest ``|exp(-i w T) - R_n(i w)|`` over a frequency band (-).

    ``R_n`` is the diagonal [n/n] Pade approximant (eq 7.28 for n = 2); ``order = 0`` is
    ``R_0 = 0`` (the delay as a unit-norm uncertainty, error exactly 1).

    Parameters
    ----------
    delay : float
        Delay T (s).
    order : int
        Pade order (0 = no approximant).
    band_hz : tuple of float
        Frequency band (Hz).
    n : int
        Frequency samples.

    Examples
    --------
    >>> round(pade_error(0.1, 2, (0.0, 1.0)), 6) < 1e-3
    True
    >>> pade_error(0.1, 0, (100.0, 400.0))
    1.0
    """
    if order == 0:
        return 1.0
    x = 2 * np.pi * np.linspace(band_hz[0], band_hz[1], n) * delay
    # R_n(s) = theta_n(-sT/2) / theta_n(sT/2) with the reverse Bessel polynomials
    # theta_k = (2k - 1) theta_{k-1} + y^2 theta_{k-2} (theta_0 = 1, theta_1 = 1 + y); on the
    # imaginary axis theta_n(-y) = conj(theta_n(y)), so R = exp(-2 i arg theta_n(i x / 2)).
    # The recurrence is run with rescaling (no overflow, no cancelling polynomial sum).
    y = 0.5j * x
    t0 = np.ones_like(y)
    t1 = 1.0 + y
    for kk in range(2, int(order) + 1):
        t0, t1 = t1, (2 * kk - 1) * t1 + y * y * t0
        sc = np.maximum(np.abs(t1), 1e-300)
        t0, t1 = t0 / sc, t1 / sc
    R = np.exp(-2j * np.angle(t1))
    return float(np.max(np.abs(np.exp(-1j * x) - R)))


def delay_model(spec: TurningControlSpec, band_hz=None) -> dict:
    """Choose how the delay enters the design plant (eq 7.28), justified by an error bound.

    Returns
    -------
    dict
        ``order`` (None: no Pade model used, the delay is a unit-norm uncertainty),
        ``pade_used`` (bool), ``reason`` (text), ``error_bound`` (max |e^{-iwT} - R_n| over the
        band), ``band_hz``, ``errors_by_order`` {n: error}, ``order_needed`` (smallest order
        meeting ``pade_tolerance``, by doubling up to 256), ``thesis_order_error`` (n = 2).
    """
    T = spec.delay_s
    if band_hz is None:
        pts = [frozen_point(spec, p, x) for p in (0.0, spec.shaft.n_passes) for x in spec.location_range]
        f = [pt.omega / (2 * np.pi) for pt in pts]
        band_hz = (0.8 * min(f), 1.2 * max(f))
    tol = spec.design.pade_tolerance
    errs = {n: pade_error(T, n, band_hz) for n in range(1, spec.design.pade_max_order + 1)}
    ok = [n for n, e in errs.items() if e <= tol]
    need = None
    nn = spec.design.pade_max_order
    while need is None and nn <= 256:
        nn *= 2
        if pade_error(T, nn, band_hz) <= tol:
            lo = nn // 2
            while lo < nn and pade_error(T, lo, band_hz) > tol:
                lo += max(1, (nn - lo) // 8)
            need = lo
    order = ok[0] if ok else None
    reason = (f"Pade order {order}: max error {errs[order]:.3g} <= tolerance {tol:g} over the band" if ok else
              f"unit-norm delay uncertainty: no Pade order <= pade_max_order = {spec.design.pade_max_order} "
              f"meets the tolerance {tol:g} over {band_hz[0]:.0f}-{band_hz[1]:.0f} Hz (order "
              f"{spec.design.pade_max_order}: {errs[spec.design.pade_max_order]:.2f}; needed: {need}); the designs "
              "require ||T_hh|| < 1 instead (stability for every delay)")
    return {"order": order, "pade_used": bool(ok), "reason": reason,
            "error_bound": errs[order] if ok else 1.0, "band_hz": list(band_hz),
            "errors_by_order": errs, "order_needed": ok[0] if ok else need,
            "thesis_order_error": pade_error(T, 2, band_hz), "tolerance": tol}


# -- LPV polytope -------------------------------------------------------------------------------
_PARAM_NAMES = ("omega", "phi_t^2/omega", "phi_t*phi_a/omega", "phi_a^2/omega", "phi_a/phi_t")


def _raw_params(omega, phi_t, phi_a) -> np.ndarray:
    om, pt, pa = (np.asarray(x, float) for x in (omega, phi_t, phi_a))
    return np.stack([om, pt**2 / om, pt * pa / om, pa**2 / om, pa / pt], axis=-1)


@dataclass(frozen=True, eq=False)
class LPVPlant:
    """Affine LPV design plant over a box of scheduling parameters.

    Attributes
    ----------
    names : tuple of str
        Scheduling parameters kept (a subset of ``omega, phi_t^2/omega, phi_t*phi_a/omega,
        phi_a^2/omega, phi_a/phi_t``).
    keep : ndarray of int
        Their indices in that list.
    lower, upper : ndarray of shape (n_p,)
        Box (parameter units: rad/s, s/(kg rad), -).
    coef : ndarray of shape (1 + n_p, n_entries)
        Affine map of ``[A.ravel(), B.ravel()]`` on ``[1, p]``.
    residual : float
        Largest relative error of the affine map on the grid (-).
    template : control.StateSpace
        A plant of the family (fixed C, D).
    fit : rotorlab.machining.turning.LPVFit
        Cubic fits of eq 7.25-7.27 used for scheduling.
    grid_points : list of FrozenPoint
        The FE grid the box and the map were built on.
    """

    names: tuple
    keep: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    coef: np.ndarray
    residual: float
    template: object
    fit: object
    grid_points: list

    @property
    def n_vertices(self) -> int:
        """Number of vertices ``2^n_p``."""
        return 2 ** self.lower.size

    def params(self, omega, phi_t, phi_a) -> np.ndarray:
        """Scheduling vector(s) of shape (..., n_p)."""
        return _raw_params(omega, phi_t, phi_a)[..., self.keep]

    def params_at(self, pass_number, location, source: str = "fit") -> np.ndarray:
        """Scheduling vector at (pass, location) from the cubic fits of eq 7.25-7.27."""
        if source == "fit":
            ev = self.fit.evaluate(pass_number, location)
            return self.params(ev["f1"], ev["f2"], ev["f3"])
        raise ParameterError(message("'source'", "'fit'", source, "use the FE through frozen_point()."))

    def plant(self, p):
        """Design plant at scheduling vector ``p`` (affine map)."""
        import control

        t = self.template
        n, nin = t.nstates, t.ninputs
        vec = np.concatenate([[1.0], np.asarray(p, float)]) @ self.coef
        A = vec[:n * n].reshape(n, n)
        B = vec[n * n:].reshape(n, nin)
        return control.ss(A, B, np.asarray(t.C), np.asarray(t.D))

    def vertex_params(self) -> np.ndarray:
        """Corners of the box, shape (2^n_p, n_p), binary order (last parameter fastest)."""
        corners = np.array(list(itertools.product((0, 1), repeat=self.lower.size)), float)
        return self.lower + corners * (self.upper - self.lower)

    def vertices(self) -> list:
        """Vertex plants ``G(Pi_i)``."""
        return [self.plant(p) for p in self.vertex_params()]

    def weights(self, p) -> np.ndarray:
        """Multilinear convex weights of the vertices for ``p`` (clipped into the box)."""
        p = np.asarray(p, float)
        span = np.where(self.upper > self.lower, self.upper - self.lower, 1.0)
        t = np.clip((p - self.lower) / span, 0.0, 1.0)
        corners = np.array(list(itertools.product((0, 1), repeat=self.lower.size)))
        return np.prod(np.where(corners == 1, t, 1.0 - t), axis=1)

    def inside(self, p, rtol: float = 1e-9) -> bool:
        """Whether ``p`` lies in the box (relative tolerance)."""
        p = np.asarray(p, float)
        tol = rtol * np.maximum(np.abs(self.upper), np.abs(self.lower))
        return bool(np.all(p >= self.lower - tol) and np.all(p <= self.upper + tol))


def lpv_plant(spec: TurningControlSpec, margin: float = 0.02) -> LPVPlant:
    """Build the LPV polytope of the design plant over passes x locations.

    Parameters
    ----------
    spec : TurningControlSpec
        Study spec (grid sizes in ``spec.design``).
    margin : float
        Relative widening of the box beyond the FE grid's range (covers the cubic fits'
        scheduling error and the points between grid nodes).

    Returns
    -------
    LPVPlant
    """
    return _lpv_cached(spec.to_json(), float(margin))


def _fit_from_points(pts):
    """Cubic fits of eq 7.25-7.27 (same basis as :func:`rotorlab.machining.turning.lpv_fit`)."""
    from rotorlab.machining.turning import LPVFit

    q1 = np.array([q.pass_number for q in pts])
    q2 = np.array([q.location for q in pts])
    X = LPVFit._basis(q1, q2)
    coefs, errs = {}, {}
    for key, vals in (("f1", [q.omega for q in pts]), ("f2", [q.phi_t for q in pts]),
                      ("f3", [q.phi_a for q in pts])):
        y = np.asarray(vals)
        c, *_ = np.linalg.lstsq(X, y, rcond=None)
        coefs[key] = c
        errs[key] = float(np.max(np.abs(X @ c - y)) / np.max(np.abs(y)))
    return LPVFit(coefs, errs)


@lru_cache(maxsize=4)
def _lpv_cached(spec_json: str, margin: float) -> LPVPlant:
    spec = TurningControlSpec(**json.loads(spec_json)["spec"])
    passes = np.linspace(0.0, spec.shaft.n_passes, spec.design.fit_passes)
    locs = np.linspace(*spec.location_range, spec.design.fit_locations)
    pts = [frozen_point(spec, p, x) for p in passes for x in locs]
    raw = _raw_params([q.omega for q in pts], [q.phi_t for q in pts], [q.phi_a for q in pts])
    keep = []
    for j in range(raw.shape[1]):
        col = raw[:, j]
        if np.ptp(col) <= 1e-9 * max(np.abs(col).max(), 1e-300):
            continue                                                  # constant
        if any(np.allclose(col, raw[:, i], rtol=1e-9, atol=0) for i in keep):
            continue                                                  # duplicate
        keep.append(j)
    keep = np.asarray(keep, int)
    P = raw[:, keep]
    plants = [design_plant(spec, q, tool=False, sensor=not collocated(spec), washout=True,
                           noise_through_washout=LPV_NOISE_THROUGH) for q in pts]
    vecs = np.array([np.concatenate([np.asarray(g.A).ravel(), np.asarray(g.B).ravel()]) for g in plants])
    Phi = np.column_stack([np.ones(len(pts)), P])
    coef, *_ = np.linalg.lstsq(Phi, vecs, rcond=None)
    err = np.abs(Phi @ coef - vecs).max(axis=0) / np.maximum(np.abs(vecs).max(axis=0), 1e-300)
    lo, hi = P.min(axis=0), P.max(axis=0)
    # widen the box multiplicatively: the parameters are positive (omega, 1/modal mass)
    lo, hi = lo * (1 - margin), hi * (1 + margin)
    pad = 0.0
    fit = _fit_from_points(pts)
    return LPVPlant(tuple(_PARAM_NAMES[j] for j in keep), keep, lo - pad, hi + pad, coef,
                    float(err.max()), plants[0], fit, pts)
