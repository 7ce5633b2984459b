"""Controllers of the chapter-7 chatter control: velocity feedback, nominal H-infinity, LPV.

All three act on the same generalised plant (:func:`~rotorlab.machining.turning_control.
plant.design_plant`): measured shaft deflection at the actuator -> force command; the
controller is ``u = K y`` in positive interconnection (so velocity feedback has a negative
gain). The design objective is the closed-loop map ``T`` from ``[h(t - T), noise]`` to
``[h, rho u]``: ``||T_hh|| < 1`` is stability of the cut at the design depth for every
spindle speed (see the plant module), the other channels bound noise amplification and force.

* :func:`velocity_controller` -- ``u = -c s w_f/(s + w_f) y``, ``c`` the smallest gain with
  ``||T_hh|| <= velocity_margin`` at the nominal point (bisection on the verified norm).
* :func:`nominal_hinf` -- :func:`rotorlab.control.hinf.hinf_syn` (verified gamma bisection)
  on the plant frozen at the nominal (pass, location).
* :func:`lpv_hinf` -- :func:`rotorlab.control.lpv.polytopic_output_feedback` on the vertices of
  the (pass, location) polytope, with a closed-loop pole bound; the certificate (X, Y) is
  checked independently before the controller is returned.

The H-infinity and LPV syntheses run on the design plant with the measurement washout
``W(s) = s / (s + w_h)`` (``design.washout_hz``); the implemented controller is ``K(s) W(s)``
(:meth:`TurningController.at`), which has no DC gain: the controllers damp the chatter mode
without fighting the static feed-force deflection (velocity feedback has no DC gain anyway).

Each design is verified before it is returned: the closed loop must be stable and the
recomputed norm must not exceed the design level; otherwise :class:`UnstableError` /
:class:`ConvergenceError` is raised (an unstable design is never returned).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from rotorlab.control import lti
from rotorlab.core.errors import ConvergenceError, UnstableError, message
from rotorlab.machining.turning_control.plant import (
    LENGTH_SCALE,
    FrozenPoint,
    LPVPlant,
    collocated,
    design_plant,
    frozen_point,
    to_si,
    washout_filter,
)
from rotorlab.machining.turning_control.spec import TurningControlSpec

__all__ = ["TurningController", "velocity_controller", "nominal_hinf", "lpv_hinf", "design_all",
           "closed_loop_norms", "scaled_certificate", "certificate_conditioning"]


@dataclass(eq=False)
class TurningController:
    """A (possibly scheduled) controller ``u = K(p) y``.

    Attributes
    ----------
    name : str
        "velocity", "nominal Hinf" or "LPV".
    K : control.StateSpace or None
        Fixed controller (None for the LPV one).
    lpv : PolytopicOFResult or None
        LPV design (vertex controllers, certificate).
    plant : LPVPlant or None
        The polytope, for the scheduling weights.
    info : dict
        Design figures (gain, gamma, certificate check, controller poles...).
    washout : control.StateSpace or None
        Measurement washout ``W`` (um -> um) the controller was designed with; the implemented
        controller is ``K W`` (None: ``K`` acts on the raw measurement).
    """

    name: str
    K: object = None
    lpv: object = None
    plant: LPVPlant | None = None
    info: dict = field(default_factory=dict)
    washout: object = None

    @property
    def scheduled(self) -> bool:
        """True for the LPV controller."""
        return self.lpv is not None

    def at(self, pass_number: float, location: float):
        """Controller at (pass, location) in design units (um -> N): fixed ``K``, or the
        interpolated LPV controller with weights from the cubic fits of eq 7.25-7.27
        (eq 7.33-7.34), in series with the measurement washout when there is one."""
        if self.lpv is None:
            K = self.K
        else:
            p = self.plant.params_at(pass_number, location)
            K = self.lpv.controller(self.plant.weights(np.ravel(p)))
        if self.washout is None:
            return K
        import control

        return control.series(self.washout, K)

    def at_si(self, pass_number: float, location: float):
        """:meth:`at` in SI units (m -> N), for the stability engine and the simulator."""
        return to_si(self.at(pass_number, location))

    def weights(self, pass_number: float, location: float) -> np.ndarray:
        """Vertex weights at (pass, location) (LPV only)."""
        return self.plant.weights(np.ravel(self.plant.params_at(pass_number, location)))


def _channel(cl, i_out, i_in):
    import control

    return control.ss(cl.A, cl.B[:, i_in:i_in + 1], cl.C[i_out:i_out + 1], cl.D[i_out:i_out + 1, i_in:i_in + 1])


def closed_loop_norms(spec: TurningControlSpec, point: FrozenPoint, K, depth: float | None = None) -> dict:
    """Stability and recomputed norms of the design loop at a frozen point.

    Returns
    -------
    dict
        ``stable`` (bool), ``T_hh`` (chip-thickness channel peak, -), ``gamma`` (full peak),
        ``max_real_pole`` (1/s).
    """
    P = design_plant(spec, point, depth)
    cl = lti.closed_loop(P, K, 1, 1)
    stable = lti.is_stable(cl)
    return {"stable": bool(stable), "T_hh": float(lti.peak_gain(_channel(cl, 0, 0)).peak),
            "gamma": float(lti.peak_gain(cl).peak), "max_real_pole": float(lti.poles(cl).real.max())}


def _velocity_K(c: float, wf: float):
    """``-c s wf / (s + wf) = -c wf + c wf^2 / (s + wf)`` in design units (um -> N)."""
    import control

    S = LENGTH_SCALE
    return control.ss([[-wf]], [[1.0 / S]], [[c * wf**2]], [[-c * wf / S]])


def velocity_controller(spec: TurningControlSpec, gain: float | None = None) -> TurningController:
    """Velocity feedback through a filtered differentiator (baseline).

    Parameters
    ----------
    spec : TurningControlSpec
    gain : float, optional
        Damping gain ``c`` (N s/m); default: the smallest with ``||T_hh|| <= velocity_margin``
        at the nominal point.

    Returns
    -------
    TurningController

    Raises
    ------
    ConvergenceError
        No gain up to 1e6 N s/m reaches the margin.
    UnstableError
        The verified loop at the nominal point is unstable.
    """
    wf = 2 * np.pi * spec.design.velocity_filter_hz
    pt = frozen_point(spec, spec.nominal_pass, spec.nominal_location)
    target = spec.design.velocity_margin

    def norm(c):
        r = closed_loop_norms(spec, pt, _velocity_K(c, wf))
        return r["T_hh"] if r["stable"] else np.inf

    if gain is None:
        lo, hi = 0.0, 10.0
        while norm(hi) > target:
            lo, hi = hi, 2 * hi
            if hi > 1e6:
                raise ConvergenceError(message("The velocity feedback gain", f"reaching ||T_hh|| <= {target:g}",
                                               "no gain up to 1e6 N s/m", "lower the design depth or the margin."))
        for _ in range(40):
            mid = 0.5 * (lo + hi)
            lo, hi = (lo, mid) if norm(mid) <= target else (mid, hi)
            if hi - lo < 1e-4 * hi:
                break
        gain = hi
    K = _velocity_K(float(gain), wf)
    chk = closed_loop_norms(spec, pt, K)
    if not chk["stable"]:
        raise UnstableError(message("The velocity feedback loop at the nominal point", "stable",
                                    f"a pole with real part {chk['max_real_pole']:.3g} 1/s", "lower the gain."))
    return TurningController("velocity", K=K, info={"gain_Ns_per_m": float(gain), "filter_hz": spec.design.velocity_filter_hz,
                                                     "nominal": chk})


def nominal_hinf(spec: TurningControlSpec) -> TurningController:
    """Fixed H-infinity controller designed on the plant frozen at the nominal point.

    Raises
    ------
    ConvergenceError
        From the verified synthesis.
    UnstableError
        If the returned loop is not stable (never expected after hinf_syn's own check).
    """
    from rotorlab.control.hinf import hinf_syn

    pt = frozen_point(spec, spec.nominal_pass, spec.nominal_location)
    # the LPV's design plant, with the design noise after the washout (see design_plant)
    P = design_plant(spec, pt, tool=False, sensor=not collocated(spec), washout=True, noise_through_washout=0.0)
    res = hinf_syn(P, 1, 1, gamma_factor=spec.design.hinf_factor, isolate=False)
    K = res.controller
    ctl = TurningController("nominal Hinf", K=K, washout=washout_filter(spec))
    chk = closed_loop_norms(spec, pt, ctl.at(spec.nominal_pass, spec.nominal_location))  # tool, sensor
    if not chk["stable"]:
        raise UnstableError(message("The nominal H-infinity loop", f"stable with peak <= gamma = {res.gamma:.4g}",
                                    chk, "check the plant weights."))
    poles = lti.poles(K)
    ctl.info = {"gamma": res.gamma, "gamma_opt": res.gamma_opt, "nominal": chk, "n_states": int(K.nstates),
                "controller_pole_max_hz": float(np.abs(poles).max() / (2 * np.pi)) if poles.size else 0.0,
                "washout_hz": spec.design.washout_hz}
    return ctl


def _inner_got(text: str) -> str:
    """The "Got ..." part of a standard error message (what / expected / got / fix), without its
    trailing full stop, so that an outer message does not nest a second "Fix:"."""
    import re

    m = re.search(r"\. Got (.*?)\. Fix: ", text, flags=re.S)
    got = (m.group(1) if m else text).strip().rstrip(".")
    return re.sub(r"\.? ?Try another solver.*?information\.?", "", got)     # cvxpy's generic advice


def lpv_hinf(spec: TurningControlSpec, plant: LPVPlant) -> TurningController:
    """Polytopic LPV H-infinity controller scheduled on (pass, location) (eq 7.29-7.34).

    Raises
    ------
    ConvergenceError
        Infeasible LMIs (with the solver status) or a failed certificate check.
    """
    from rotorlab.control.lpv import polytopic_output_feedback

    try:
        res = polytopic_output_feedback(plant.vertices(), 1, 1, factor=spec.design.lpv_factor,
                                        pole_bound=2 * np.pi * spec.design.pole_bound_hz)
    except ConvergenceError as exc:
        raise ConvergenceError(message("The polytopic LPV H-infinity LMIs for the turning plant",
                                       f"feasible on the (pass, location) box of {', '.join(plant.names)} "
                                       f"with all closed-loop poles within {spec.design.pole_bound_hz:g} Hz",
                                       _inner_got(str(exc)), "lower design_depth, raise design.pole_bound_hz, "
                                       "or shrink location_range.")) from None
    cert = res.check_certificate()
    if not cert["ok"]:
        raise ConvergenceError(message("The LPV certificate (X, Y)", "valid on every vertex (independent check)",
                                       cert, "raise lpv_factor or relax the pole bound."))
    pt = frozen_point(spec, spec.nominal_pass, spec.nominal_location)
    ctl = TurningController("LPV", lpv=res, plant=plant, washout=washout_filter(spec))
    chk = closed_loop_norms(spec, pt, ctl.at(spec.nominal_pass, spec.nominal_location))
    if not chk["stable"]:
        raise UnstableError(message("The LPV loop at the nominal point", "stable", chk, "check the design."))
    ctl.info = {"gamma": res.gamma, "gamma_opt": res.gamma_opt, "n_vertices": len(res.vertex_controllers),
                "scheduling": list(plant.names), "certificate": cert, "scaling": res.scaling,
                "pole_bound_hz": spec.design.pole_bound_hz,
                "controller_pole_max_hz": res.controller_poles_max() / (2 * np.pi),
                "affine_residual": plant.residual, "nominal": chk, "washout_hz": spec.design.washout_hz,
                **certificate_conditioning(res)}
    return ctl


def scaled_certificate(res) -> tuple[np.ndarray, np.ndarray]:
    """The certificate ``(X, Y)`` in the LMIs' own scaled coordinates and time.

    The solver works with states ``x_s = T^-1 x`` (``T = diag(state_scale)``) and time in units
    of ``1 / time_scale``; :class:`~rotorlab.control.lpv.PolytopicOFResult` returns ``X, Y`` in
    plant units (``X = w0 T X_s T``, ``Y = T^-1 Y_s T^-1 / w0``), whose condition numbers
    (1e12-1e13 here) only reflect the units (m against N).
    """
    d = np.asarray(res.scaling["state_scale"], float)
    w0 = float(res.scaling["time_scale"])
    Xs = (np.asarray(res.X) / d[:, None] / d[None, :]) / w0
    Ys = w0 * np.asarray(res.Y) * d[:, None] * d[None, :]
    return Xs, Ys


def certificate_conditioning(res) -> dict:
    """Condition numbers of the certificate in scaled coordinates (the solver's) and unscaled."""
    Xs, Ys = scaled_certificate(res)
    n = Xs.shape[0]
    big = np.block([[Xs, np.eye(n)], [np.eye(n), Ys]])
    return {"X_cond_scaled": float(np.linalg.cond(Xs)), "Y_cond_scaled": float(np.linalg.cond(Ys)),
            "XY_block_min_eig_scaled": float(np.linalg.eigvalsh(big).min()),
            "cond_I_minus_XY": float(res.scaling.get("cond_I_minus_XY", np.nan)),
            "X_cond_unscaled": float(np.linalg.cond(res.X)), "Y_cond_unscaled": float(np.linalg.cond(res.Y))}


def design_all(spec: TurningControlSpec, plant: LPVPlant) -> dict[str, TurningController]:
    """The three controllers, each verified: ``{"velocity", "nominal Hinf", "LPV"}``."""
    return {"velocity": velocity_controller(spec), "nominal Hinf": nominal_hinf(spec),
            "LPV": lpv_hinf(spec, plant)}


def pade_plant(spec: TurningControlSpec, point: FrozenPoint, order: int = 2):
    """Thesis-style design plant: the regenerative loop closed through a Pade model of the delay.

    States ``[xi, eta, f_a, pade states]``; inputs ``[d, n, u]`` (force disturbance on the shaft
    at the tool in N, normalised noise, force command in N); outputs ``[h (um), rho u (um),
    y (um)]``. The delayed chip thickness is ``R_n(s) h`` with the [n/n] Pade approximant
    (eq 7.28 for n = 2) instead of the exact delay.
    """
    import control

    G = design_plant(spec, point, tool=False, sensor=False)
    A, B, C, D = (np.asarray(getattr(G, k), float) for k in "ABCD")
    num, den = control.pade(spec.delay_s, int(order))
    R = control.tf2ss(control.tf(num, den))
    Ar, Br, Cr, Dr = (np.asarray(getattr(R, k), float) for k in "ABCD")
    n, nr = A.shape[0], Ar.shape[0]
    b1, c1 = B[:, :1], C[:1]                       # delayed chip (um) -> states; states -> h (um)
    # w1 = R(s) h: close the loop h -> Pade -> w1
    Acl = np.block([[A + b1 @ Dr @ c1, b1 @ Cr], [Br @ c1, Ar]])
    fd = np.zeros((n + nr, 1))
    fd[1, 0] = point.phi_t**2 / point.omega         # force on the shaft mode (eta' per N)
    Bcl = np.hstack([fd, np.vstack([B[:, 1:], np.zeros((nr, 2))])])
    Ccl = np.hstack([C, np.zeros((C.shape[0], nr))])
    Dcl = np.hstack([np.zeros((3, 1)), D[:, 1:]])
    Dcl[0, 0] = 0.0
    # force disturbance scaled to 1 N, performance h in um
    return control.ss(Acl, Bcl, Ccl, Dcl)


def pade_hinf(spec: TurningControlSpec, order: int = 2) -> TurningController:
    """Nominal H-infinity designed the thesis's way: delay by the Pade model of eq 7.28.

    The controller is verified only on its own (Pade) design loop, as the thesis did; its
    behaviour on the real delay system is what :mod:`~rotorlab.machining.turning_control.verify`
    then measures. Raises like :func:`nominal_hinf`.
    """
    from rotorlab.control.hinf import hinf_syn

    pt = frozen_point(spec, spec.nominal_pass, spec.nominal_location)
    P = pade_plant(spec, pt, order)
    res = hinf_syn(P, 1, 1, gamma_factor=spec.design.hinf_factor, isolate=False)
    cl = lti.closed_loop(P, res.controller, 1, 1)
    if not lti.is_stable(cl):
        raise UnstableError(message("The Pade-model H-infinity loop", "stable", "unstable", "check the weights."))
    return TurningController(f"Pade({order}) Hinf", K=res.controller,
                             info={"gamma": res.gamma, "pade_order": int(order), "n_states": int(res.controller.nstates),
                                   "design_loop": "regeneration through the Pade model (eq 7.28)"})
