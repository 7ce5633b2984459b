"""Run-up simulation: a linear rotor model plus ball bearings, breathing cracks, feedback control.

``simulate_runup(model, spec, bearing=..., crack=..., controller=..., external=...)`` integrates::

    M q'' + (C - Omega(t) G) q' + K q = gravity + unbalance(phi, Omega, alpha)
                                        + ball-bearing force + crack force + rub force
                                        + control + external

with the compiled DOP853 kernel of :mod:`rotorlab.rotor.runup.kernel`, and returns a
:class:`RunupResult` (xarray: ``displacement`` (time_s, station, direction), ``spin_speed_hz``,
optional ``control_force``; with a rub also ``velocity`` and ``rub_normal_force``). The same engine runs the DMSDM and the FE rotor; the model is a
:class:`~rotorlab.rotor.model.LinearRotorModel` built without the ball-bearing link.
"""

from __future__ import annotations

import logging
import time as _time
from dataclasses import dataclass
from typing import Annotated, Literal

import numpy as np
from pydantic import Field, model_validator

from rotorlab.core.errors import (
    ConvergenceError,
    ParameterError,
    ShapeError,
    UnstableError,
    message,
)
from rotorlab.core.interrupt import deferred_sigint
from rotorlab.core.result import Result, jsonable
from rotorlab.core.spec import Spec, Unit
from rotorlab.rotor.bearing import BallBearingSpec
from rotorlab.rotor.crack import CrackSite, crack_site_from_model
from rotorlab.rotor.rub import RubSpec, rub_force_array, rub_parts
from rotorlab.rotor.runup import kernel as _k
from rotorlab.rotor.runup.profile import (
    ChirpProfile,
    SpeedProfile,
    evaluate_profile,
    profile_tables,
    time_to_final_speed,
)

_log = logging.getLogger(__name__)
#: Run-ups estimated to take at least this long (s) log a stage line at INFO level.
LOG_RUNUP_ABOVE_S = 10.0

__all__ = ["RunupSpec", "FeedbackControllerSpec", "ExternalForce", "RunupResult", "simulate_runup"]


class RunupSpec(Spec):
    """What to simulate and how.

    Parameters
    ----------
    profile : ChirpProfile, ConstantProfile, TableProfile or CoastDownProfile
        Spin-speed profile (table with ``kind = "chirp"`` ...). Default: 0 -> 60 Hz in 15 s.
    duration_s : float or None
        Simulated time (s); default the time the profile reaches its final speed.
    allow_partial : bool
        Accept a duration shorter than the profile's ramp (the final speed is then never
        reached); otherwise that is an error.
    rtol : float
        Relative tolerance of the integrator (-).
    atol : float
        Absolute tolerance on every state (m, m/s) (-).
    sample_rate_hz : float
        Output sample rate (Hz).
    output_stations : list of str or None
        Stations in the output (default all).
    gravity : bool
        Apply the model's gravity vector.
    initial_state : {"static", "zero"}
        Start from the static equilibrium under gravity (with the nonlinear elements at spin
        angle 0) or from rest at q = 0.
    max_steps : int
        Step budget; exceeding it raises :class:`ConvergenceError`.
    divergence_limit : float
        ``max |state|`` above which the run is declared divergent (m, m/s).
    method : {"auto", "explicit", "implicit"}
        ``"explicit"``: the compiled adaptive DOP853 (any model and element);
        ``"implicit"``: the compiled HHT-alpha integrator with error control
        (:mod:`rotorlab.rotor.runup.implicit`; linear models with unbalance and gravity only,
        no ball bearing, crack, rub, controller or external force); ``"auto"``: implicit when
        the model allows it and is stiff (its estimated cost below half the explicit one,
        see :func:`choose_method`), else explicit.
    hht_alpha : float
        Numerical damping of the implicit method, in [-1/3, 0] (0 = trapezoidal Newmark) (-).
    """

    profile: SpeedProfile = ChirpProfile()
    duration_s: Annotated[float, Unit("s"), Field(gt=0)] | None = None
    allow_partial: bool = False
    rtol: Annotated[float, Field(ge=1e-13, le=1e-2)] = 1e-9
    atol: Annotated[float, Field(gt=0, le=1.0)] = 1e-12
    sample_rate_hz: Annotated[float, Unit("Hz"), Field(gt=0, le=1e6)] = 1000.0
    output_stations: list[str] | None = None
    gravity: bool = True
    initial_state: Literal["static", "zero"] = "static"
    max_steps: Annotated[int, Field(gt=0)] = 20_000_000
    divergence_limit: Annotated[float, Field(gt=0)] = 10.0
    method: Literal["auto", "explicit", "implicit"] = "auto"
    hht_alpha: Annotated[float, Field(ge=-1.0 / 3.0, le=0.0)] = -0.05

    @model_validator(mode="after")
    def _check_duration(self):
        ramp = time_to_final_speed(self.profile)
        if self.duration_s is None and ramp <= 0:
            raise ParameterError(message("The field 'duration_s' of RunupSpec",
                                         "given (s) for a constant-speed profile", None,
                                         "add duration_s = 2.0."))
        if self.duration_s is not None and self.duration_s < ramp - 1e-12 and not self.allow_partial:
            _, w = self.profile.breakpoints()
            raise ParameterError(message(
                "The field 'duration_s' of RunupSpec",
                f"at least {ramp:g} s, the time the profile needs to reach {w[-1]:g} Hz",
                self.duration_s, "lengthen the run, shorten the ramp, or set allow_partial = true."))
        return self

    @property
    def end_time(self) -> float:
        """Simulated duration (s)."""
        return float(self.duration_s if self.duration_s is not None else time_to_final_speed(self.profile))


class FeedbackControllerSpec(Spec):
    """Linear state-space feedback ``x' = A x + B y``, ``f = s(t) (C x + D y)`` in the loop.

    Parameters
    ----------
    A, B, C, D : list of list of float
        Controller matrices, shapes (nc, nc), (nc, ns), (na, nc), (na, ns) (SI: the inputs
        are displacements (m) or velocities (m/s), the outputs forces (N)). A static gain
        has ``nc = 0`` (give ``A = []``, ``B = []``, ``C = []``).
    sensors : list of str
        Measured DOFs as ``"station.u"`` / ``"station.v"``.
    measure : {"displacement", "velocity"}
        What the sensors measure.
    actuators : list of str
        Force inputs as ``"station.u"`` / ``"station.v"``.
    gain_schedule : list of (time_s, gain)
        Piecewise-constant multiplier ``s(t)``: ``gain`` from ``time_s`` on; e.g.
        ``[[0, 1], [4, -1], [7.5, 1]]`` for the switching control of thesis section 3.6.
    """

    A: list[list[float]] = []
    B: list[list[float]] = []
    C: list[list[float]] = []
    D: list[list[float]]
    sensors: list[str]
    measure: Literal["displacement", "velocity"] = "displacement"
    actuators: list[str]
    gain_schedule: list[tuple[float, float]] = [(0.0, 1.0)]

    @model_validator(mode="after")
    def _check(self):
        ns, na = len(self.sensors), len(self.actuators)
        nc = len(self.A)
        shapes = {"A": (nc, nc), "B": (nc, ns), "C": (na, nc), "D": (na, ns)}
        for nm, shp in shapes.items():
            rows = getattr(self, nm)
            if nc == 0 and nm in ("A", "B", "C") and all(len(r) == 0 for r in rows):
                continue
            got = (len(rows), sorted({len(r) for r in rows}))
            if len(rows) != shp[0] or any(len(r) != shp[1] for r in rows):
                raise ParameterError(message(f"The field '{nm}' of FeedbackControllerSpec",
                                             f"a matrix of shape {shp}", got,
                                             "match nc states, ns sensors, na actuators."))
        ts = [t for t, _ in self.gain_schedule]
        if not ts or ts[0] > 0 or np.any(np.diff(ts) <= 0):
            raise ParameterError(message("The field 'gain_schedule' of FeedbackControllerSpec",
                                         "(time_s, gain) pairs with increasing times from 0",
                                         self.gain_schedule, "start with [0, 1]."))
        return self

    def matrices(self):
        """``(A, B, C, D)`` as float arrays."""
        ns, na, nc = len(self.sensors), len(self.actuators), len(self.A)
        return (np.asarray(self.A, float).reshape(nc, nc), np.asarray(self.B, float).reshape(nc, ns),
                np.asarray(self.C, float).reshape(na, nc), np.asarray(self.D, float).reshape(na, ns))


@dataclass(frozen=True)
class ExternalForce:
    """Sampled external forces (e.g. an AMB's auxiliary or multi-sine excitation, Appendix A).

    Parameters
    ----------
    forces : ndarray of shape (n_samples, n_targets)
        Force samples (N), linearly interpolated in time, zero outside the record.
    sample_rate_hz : float
        Sample rate (Hz).
    targets : tuple of str
        DOFs the columns act on, ``"station.u"`` / ``"station.v"``.
    t0 : float
        Time of the first sample (s).
    """

    forces: np.ndarray
    sample_rate_hz: float
    targets: tuple[str, ...]
    t0: float = 0.0

    def __post_init__(self):
        f = np.asarray(self.forces, dtype=float)
        if f.ndim == 1:
            f = f[:, None]
        if f.ndim != 2 or f.shape[1] != len(self.targets) or f.shape[0] < 2:
            raise ShapeError(f"ExternalForce.forces must have shape (n_samples >= 2, "
                             f"{len(self.targets)}). Got {np.shape(self.forces)}.")
        if not np.all(np.isfinite(f)):
            raise ParameterError("ExternalForce.forces must be finite. Got NaN/inf. Fix: clean the record.")
        if not self.sample_rate_hz > 0:
            raise ParameterError(message("ExternalForce 'sample_rate_hz'", "> 0 (Hz)",
                                         self.sample_rate_hz, "give the sample rate."))
        object.__setattr__(self, "forces", f)


def _dof_index(model, name: str) -> int:
    if "." not in name or name.rsplit(".", 1)[1] not in ("u", "v"):
        raise ParameterError(message(f"The DOF name '{name}'", "'station.u' or 'station.v'", name,
                                     "write e.g. 'disk1.v'."))
    st, d = name.rsplit(".", 1)
    iu, iv = model.station(st)
    return iu if d == "u" else iv


def _bearing_parts(model, bearing: BallBearingSpec):
    iu, iv = model.station(bearing.inner_station)
    if bearing.outer_station == "ground":
        ou, ov = -1, -1
    else:
        ou, ov = model.station(bearing.outer_station)
    b_i = np.array([[iu, iv, ou, ov, bearing.n_balls]], np.int64)
    b_r = np.array([[bearing.contact_stiffness, bearing.exponent, bearing.clearance,
                     bearing.cage_ratio]])
    return b_i, b_r


def _bearing_damping(model, bearing: BallBearingSpec, C: np.ndarray) -> tuple[np.ndarray, float]:
    """Add the bearing's viscous damper c5 when the model left the whole link out (DMSDM)."""
    bm = (model.meta or {}).get("bearing")
    if not isinstance(bm, dict) or bm.get("included_in_K", True):
        return C, 0.0
    if (bm.get("inner"), bm.get("outer")) != (bearing.inner_station, bearing.outer_station):
        return C, 0.0
    c = float(bm.get("damping", 0.0))
    if c <= 0:
        return C, 0.0
    C = C.copy()
    for pair in (bm["dofs_u"], bm["dofs_v"]):
        i, j = int(pair[0]), int(pair[1])
        C[i, i] += c
        C[j, j] += c
        C[i, j] -= c
        C[j, i] -= c
    return C, c


def _crack_parts(model, cracks):
    rows, ix, iy, kb, rr = [], [], [], [], []
    info = []
    for cr in cracks:
        if isinstance(cr, tuple):
            spec, site = cr
        else:
            spec, site = cr, crack_site_from_model(model, cr.location)
        if not isinstance(site, CrackSite):
            raise ParameterError("A crack site must be a CrackSite. Fix: pass (spec, CrackSite(...)).")
        dz, de = spec.loss_ratios(site.length)
        m = site.ix.size
        rows.append([m, sum(len(a) for a in ix), sum(len(a) for a in kb), spec.law_code])
        ix.append(site.ix)
        iy.append(site.iy)
        kb.append(site.Kb.ravel())
        rr.append([dz, de, spec.orientation])
        info.append({"location": spec.location, "depth_ratio": spec.depth_ratio,
                     "dk_zeta_ratio": dz, "dk_eta_ratio": de, "breathing": spec.breathing})
    return {"cr_i": np.array(rows, np.int64).reshape(-1, 4),
            "cr_ix": np.concatenate(ix) if ix else np.zeros(0, np.int64),
            "cr_iy": np.concatenate(iy) if iy else np.zeros(0, np.int64),
            "cr_kb": np.concatenate(kb) if kb else np.zeros(0),
            "cr_r": np.array(rr, float).reshape(-1, 3)}, info


def _static_state(P, n, n_state, gain):
    """Static equilibrium q (zero velocity, spin speed taken at t = 0) by root finding."""
    from scipy.optimize import root

    K = P[1]
    g = P[7]
    Minv = P[4]
    try:
        q0 = np.linalg.solve(K, g)
    except np.linalg.LinAlgError:
        q0 = np.zeros(n)
    y = np.zeros(n_state)

    def resid(q):
        y[:n] = q
        dy = _k.rhs_python(P, 0.0, y, gain)
        return np.linalg.solve(Minv, dy[n:2 * n]) if not P[5] else dy[n:2 * n] / np.diag(Minv)

    scale = max(np.max(np.abs(g)), 1.0)
    sol = root(resid, q0, method="hybr", options={"xtol": 1e-13})
    if np.max(np.abs(resid(sol.x))) > 1e-7 * scale:
        raise ConvergenceError(f"No static equilibrium found for the initial state ({sol.message}). "
                               "Fix: use initial_state = \"zero\".")
    y[:n] = sol.x
    return y


def highest_frequency(model) -> float:
    """Highest undamped natural frequency of the linear model (rad/s), for step estimates.

    Exact (eigenvalues of ``M^-1 K``) up to 400 DOFs, else the Gershgorin bound
    ``max_i sum_j |K_ij| / M_ii`` on ``omega^2`` (an upper bound for a diagonal ``M``).
    """
    M = np.asarray(model.M, float)
    K = np.asarray(model.K, float)
    n = M.shape[0]
    if n <= 400:
        try:
            w2 = np.linalg.eigvals(np.linalg.solve(M, K))
            return float(np.sqrt(np.max(np.abs(w2))))
        except np.linalg.LinAlgError:
            pass
    d = np.abs(np.diag(M))
    d[d == 0] = np.inf
    return float(np.sqrt(np.max(np.sum(np.abs(K), axis=1) / d)))


def runup_steps(model, spec: RunupSpec) -> float:
    """Rough number of integrator steps of a run-up (see :func:`estimate_runup`)."""
    _, w = spec.profile.breakpoints()
    f_spin = float(np.max(np.abs(w))) if len(w) else 0.0
    return spec.end_time * max(highest_frequency(model) / 3.5, 10.0 * f_spin, 1.0)


def implicit_steps(model, spec: RunupSpec) -> float:
    """Rough number of HHT-alpha steps of a run-up: about 2500 steps per period of the
    fastest spin speed at rtol 1e-6, scaling as ``rtol^(-1/3)`` (second-order local error
    ``h^3``; measured: a Jeffcott rotor at 17 Hz 720 at 1e-6 and 3000 at 1e-8, a 40-DOF FE
    rotor ramped 10 -> 20 Hz through its first critical 2600 at 1e-6)."""
    _, w = spec.profile.breakpoints()
    f_spin = max(float(np.max(np.abs(w))) if len(w) else 0.0, 1.0)
    return spec.end_time * 2500.0 * f_spin * (1e-6 / spec.rtol) ** (1.0 / 3.0)


def choose_method(model, spec: RunupSpec, nonlinear: bool) -> str:
    """The integrator of a run-up: ``spec.method`` unless ``"auto"``.

    ``"auto"`` picks the implicit HHT-alpha path when the run has no nonlinear element
    (ball bearing, crack, rub, controller, external force) and its estimated cost,
    ``implicit_steps x 12 n^2`` flop, is below half the explicit one,
    ``runup_steps x 52 n^2`` (13 stages of ~4 n^2): the case of full FE models, whose
    highest element mode holds DOP853 to tiny steps.

    Raises
    ------
    ParameterError
        ``method = "implicit"`` with nonlinear elements.
    """
    if spec.method == "implicit" and nonlinear:
        raise ParameterError(message(
            "RunupSpec.method = \"implicit\"", "a linear model (unbalance and gravity only)",
            "a ball bearing, crack, rub, controller or external force",
            "use method = \"explicit\" (or \"auto\") for nonlinear run-ups."))
    if spec.method != "auto":
        return spec.method
    if nonlinear:
        return "explicit"
    return "implicit" if 12 * implicit_steps(model, spec) < 0.5 * 52 * runup_steps(model, spec) \
        else "explicit"


def estimate_runup(model, spec: RunupSpec, n_channels: int, *, n_balls: int = 0,
                   what: str = "The run-up", check: bool = True):
    """Estimate and check the cost of a run-up before it runs (:mod:`rotorlab.core.budget`).

    Steps: the explicit DOP853 step is bounded by its stability limit, about
    ``3.5 / omega_max`` on the imaginary axis (Hairer & Wanner, *Solving ODEs II*, section
    IV.2), and accuracy asks for at least 10 steps per period of the fastest spin speed;
    on the chapter-3 DMSDM (0 -> 60 Hz in 15 s) this predicts 1.0e5 steps against 9.7e4
    taken. Time per step: 13 right-hand sides of ``4 (2 n_dof)^2`` flop, 0.3 us overhead
    and 0.1 us per ball (45 us predicted, 34 us measured on the chapter-3 run-up).

    Parameters
    ----------
    model : LinearRotorModel
        The rotor model.
    spec : RunupSpec
        The run.
    n_channels : int
        Output channels (state components recorded at every sample).
    n_balls : int
        Balls of the nonlinear bearings (each costs a contact-force evaluation).
    what : str
        The request's name in messages.
    check : bool
        Apply :func:`rotorlab.core.budget.check` and the step-budget check (False: only
        estimate, e.g. to add up the points of a sweep).

    Returns
    -------
    Estimate

    Raises
    ------
    ParameterError
        If the outputs would exhaust the memory, the step budget ``max_steps`` is far too
        small for the run, or (on the CLI, without ``--yes``) it would run for hours.
    """
    from rotorlab.core import budget

    t_end = spec.end_time
    n_samp = t_end * spec.sample_rate_hz + 1
    steps = runup_steps(model, spec)
    n = model.n_dof
    sps = 13 * (4.0 * (2 * n) ** 2 / budget.FLOPS + 3e-7 + 1e-7 * n_balls)
    fix = ("shorten duration_s or lower sample_rate_hz" if n_samp * n_channels > 1e8
           else "shorten duration_s, or use a reduced model (fewer DOFs)")
    est = budget.time_steps(what, min(steps, spec.max_steps), 2 * n, fix + ".",
                            stored_values=n_samp * (n_channels + 3), seconds_per_step=sps)
    # plus about 0.5 s per run for the set-up (static state, kernel loading, labelled output)
    est = budget.Estimate(est.what, est.memory_bytes, est.seconds + 0.5, est.counts, est.fix)
    if not check:
        return est
    budget.check(est)
    if steps > 2 * spec.max_steps:
        raise ParameterError(message(
            f"{what}: the step budget max_steps", f"enough for the about {steps:.2g} steps the "
            f"run needs (highest natural frequency {highest_frequency(model) / (2 * np.pi):.4g} Hz)",
            spec.max_steps, "shorten duration_s or raise max_steps (each step takes about "
            f"{sps * 1e6:.2g} us)."))
    return est


def simulate_runup(model, spec: RunupSpec, *, bearing: BallBearingSpec | None = None,
                   crack=None, controller: FeedbackControllerSpec | None = None,
                   external: ExternalForce | None = None, progress: bool = False,
                   rub: RubSpec | list[RubSpec] | None = None) -> RunupResult:
    """Simulate a run-up (or any speed profile) of a rotor with nonlinear elements.

    Parameters
    ----------
    model : LinearRotorModel
        The linear model, built without the ball-bearing link when ``bearing`` is given.
    spec : RunupSpec
        Profile, tolerances, output.
    bearing : BallBearingSpec, optional
        Nonlinear ball bearing between ``inner_station`` and ``outer_station``.
    crack : BreathingCrackSpec, (BreathingCrackSpec, CrackSite) or a list of them, optional
        Breathing crack(s); the site is looked up in ``model.meta`` by ``location``.
    controller : FeedbackControllerSpec, optional
        In-loop linear feedback controller.
    external : ExternalForce, optional
        Sampled external forces.
    progress : bool
        Show a progress bar of the simulated time on stderr (the result does not depend on
        it).
    rub : RubSpec or list of RubSpec, optional
        Rotor-stator rub(s) (:mod:`rotorlab.rotor.rub`, eq 4.3-4.14). The result then also
        holds the velocities of the output stations and the normal force of each rub.

    Returns
    -------
    RunupResult

    Raises
    ------
    ConvergenceError
        Step budget exhausted or step-size underflow.
    UnstableError
        Divergent or non-finite state.

    Examples
    --------
    >>> from rotorlab.rotor.runup.jeffcott import jeffcott_model
    >>> from rotorlab.rotor.runup.profile import ConstantProfile
    >>> spec = RunupSpec(profile=ConstantProfile(speed_hz=10), duration_s=0.2, rtol=1e-6,
    ...                  sample_rate_hz=500, gravity=False, initial_state="zero")
    >>> res = simulate_runup(jeffcott_model(), spec)
    >>> res.data["displacement"].shape
    (101, 1, 2)
    """
    t_wall = _time.perf_counter()
    n = model.n_dof
    C = np.array(model.C, dtype=float)
    parts = {}
    ub_i = [model.station(u.station) for u in model.unbalances]
    parts["ub_i"] = np.array(ub_i, np.int64).reshape(-1, 2)
    parts["ub_r"] = np.array([[u.me, u.phase] for u in model.unbalances], float).reshape(-1, 2)
    info: dict = {"model": model.name, "n_dof": n}
    if bearing is not None:
        parts["b_i"], parts["b_r"] = _bearing_parts(model, bearing)
        C, cb = _bearing_damping(model, bearing, C)
        info["bearing"] = {"inner": bearing.inner_station, "outer": bearing.outer_station,
                           "cage_ratio": bearing.cage_ratio, "added_damping": cb}
    if crack is not None:
        cracks = crack if isinstance(crack, list) else [crack]
        cparts, info["cracks"] = _crack_parts(model, cracks)
        parts.update(cparts)
    rubs = [] if rub is None else (list(rub) if isinstance(rub, (list, tuple)) else [rub])
    if rubs:
        rparts, info["rubs"] = rub_parts(model, rubs)
        parts.update(rparts)
    nc = 0
    stops_extra: list[tuple[float, float]] = []
    if controller is not None:
        Ac, Bc, Cc, Dc = controller.matrices()
        nc = Ac.shape[0]
        sens = np.array([_dof_index(model, s) for s in controller.sensors], np.int64)
        if controller.measure == "velocity":
            sens = sens + n
        parts.update(Ac=Ac, Bc=Bc, Cc=Cc, Dc=Dc, sens=sens,
                     act=np.array([_dof_index(model, s) for s in controller.actuators], np.int64))
        stops_extra = list(controller.gain_schedule)
    if external is not None:
        parts.update(ext_p=np.array([external.t0, 1.0 / external.sample_rate_hz]),
                     ext_f=external.forces,
                     ext_idx=np.array([_dof_index(model, s) for s in external.targets], np.int64))
    n_balls = int(parts["b_i"][:, 4].sum()) if "b_i" in parts else 0
    n_sel_guess = 2 * len(spec.output_stations or model.stations) * (2 if rubs else 1) + (
        0 if controller is None else len(controller.sensors) + len(controller.A))
    nonlinear = bool(bearing is not None or crack is not None or rubs or controller is not None
                     or external is not None)
    method = choose_method(model, spec, nonlinear)
    info["integrator"] = "HHT-alpha" if method == "implicit" else "DOP853"
    what = f"The run-up of '{model.name}' ({spec.end_time:g} s simulated)"
    est = estimate_runup(model, spec, n_sel_guess, n_balls=n_balls, check=method == "explicit",
                         what=what)
    if method == "implicit":  # its own cost: ~12 n^2 flop per step (no stability limit)
        from rotorlab.core import budget

        est = budget.time_steps(what, min(implicit_steps(model, spec), spec.max_steps), 2 * n,
                                "loosen rtol (the implicit path's steps grow as rtol^(-1/3)) "
                                "or shorten duration_s.",
                                stored_values=(spec.end_time * spec.sample_rate_hz + 1)
                                * (n_sel_guess + 3),
                                seconds_per_step=12.0 * n * n / budget.FLOPS + 1e-6)
        budget.check(est)
    gravity = np.asarray(model.gravity, float) if spec.gravity else np.zeros(n)
    tabs = profile_tables(spec.profile)
    P = _k.pack(np.asarray(model.M, float), C, np.asarray(model.G, float),
                np.asarray(model.K, float), gravity, tabs, parts)
    n_state = 2 * n + nc

    # stops: profile breakpoints, gain switches, end
    t_end = spec.end_time
    sched_t = np.array([t for t, _ in stops_extra] or [0.0])
    sched_g = np.array([g for _, g in stops_extra] or [1.0])
    cand = set(float(t) for t in tabs[0] if 0 < t < t_end) | set(float(t) for t in sched_t if 0 < t < t_end)
    stops = np.array(sorted(cand) + [t_end])
    # gain on the segment ending at stops[k] = schedule value in force at its start
    seg_start = np.concatenate([[0.0], stops[:-1]])
    stop_gain = sched_g[np.searchsorted(sched_t, seg_start, side="right") - 1]

    y0 = np.zeros(n_state)
    if spec.initial_state == "static":
        y0 = _static_state(P, n, n_state, float(stop_gain[0]))

    stations = spec.output_stations or list(model.stations)
    st_idx = np.array([model.station(s) for s in stations], np.int64)  # (ns, 2)
    out_idx = list(st_idx.ravel())
    if rubs:  # velocities of the output stations (the rub stations must be among them)
        missing = [r.station for r in rubs if r.station not in stations]
        if missing:
            raise ParameterError(message("The rub station(s)", f"among the output stations "
                                         f"{list(stations)}", missing,
                                         "add them to output_stations."))
        vel_st = list(stations)
        out_idx += list((np.array([model.station(s) for s in vel_st], np.int64) + n).ravel())
    ctrl_sel = []
    if controller is not None:
        ctrl_sel = list(parts["sens"]) + list(range(2 * n, 2 * n + nc))
        out_idx += ctrl_sel
    out_idx = np.array(out_idx, np.int64)
    n_samp = int(np.floor(t_end * spec.sample_rate_hz + 1e-9)) + 1
    # clipped to the end time: round-off in t_end * rate must not leave the last sample unset
    t_out = np.minimum(np.arange(n_samp) / spec.sample_rate_hz, t_end)

    t_int = _time.perf_counter()
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=round(t_end, 6), desc="run-up", unit="s", leave=False,
                   bar_format="{l_bar}{bar}| {n:.2f}/{total:.2f} s simulated [{elapsed}<{remaining}]")
    # the compiled loop runs in pieces of ~0.2 s: Ctrl-C is noticed between pieces and raised
    # from Python (a KeyboardInterrupt inside the kernel can crash the interpreter)
    from rotorlab.core.budget import format_seconds

    # a stage line only for a long run-up: studies run hundreds of short ones, whose lines
    # would bury the stages a user follows (they stay at DEBUG level)
    _log.log(logging.INFO if est.seconds >= LOG_RUNUP_ABOVE_S else logging.DEBUG,
             "run-up of '%s': integrating %g s (estimated %s)", model.name, t_end,
             format_seconds(est.seconds))
    if method == "implicit":
        Y, status, n_acc, n_rej, nfev, n_fact = _run_implicit(
            model, spec, C, gravity, tabs, parts, y0[:n], t_out, out_idx, bar)
        info["factorisations"] = n_fact
    else:
        Y, status, n_acc, n_rej, nfev = _run_explicit(P, y0, t_out, out_idx, stops, stop_gain,
                                                      spec, bar)
    t_int = _time.perf_counter() - t_int
    return _finish(model, spec, Y, status, n_acc, n_rej, nfev, stations, t_out, n_samp, rubs,
                   info, controller, sched_t, sched_g, t_int, t_wall)


def _run_implicit(model, spec, C, gravity, tabs, parts, q0, t_out, out_idx, bar):
    """The HHT-alpha path in pieces of ~1/20 of the run (Ctrl-C between pieces)."""
    from rotorlab.rotor.runup.implicit import hht_integrate

    n = model.n_dof
    M = np.ascontiguousarray(model.M, float)
    G = np.ascontiguousarray(model.G, float)
    K = np.ascontiguousarray(model.K, float)
    C = np.ascontiguousarray(C, float)
    t_end = spec.end_time
    _, w = spec.profile.breakpoints()
    f_max = max(float(np.max(np.abs(w))) if len(w) else 0.0, 1.0)
    h = 1.0 / (200.0 * f_max)
    hmax = min(1.0 / (20.0 * f_max), t_end / 10.0)
    # pieces end at profile breakpoints too (the speed's slope changes there)
    marks = set(np.linspace(0.0, t_end, 21)[1:].tolist())
    marks |= {float(t) for t in tabs[0] if 0.0 < t < t_end}
    marks = sorted(marks)
    Y = np.full((len(t_out), len(out_idx)), np.nan)
    q = np.ascontiguousarray(q0, float)
    v = np.zeros(n)
    tot = np.zeros(4, np.int64)
    status = 0
    t0 = 0.0
    with deferred_sigint() as flag:
        for t1 in marks:
            sel = np.flatnonzero((t_out > t0) | ((t0 == 0.0) & (t_out <= 0.0)))
            sel = sel[t_out[sel] <= t1 + 1e-12 * max(t_end, 1.0)]
            Yk, status, na, nr, nf, ni, q, v, h = hht_integrate(
                M, C, G, K, gravity, tabs[0], tabs[1], tabs[2], parts["ub_i"], parts["ub_r"],
                q, v, np.ascontiguousarray(t_out[sel]), out_idx, t0, t1, spec.rtol, spec.atol,
                h, hmax, spec.hht_alpha, max(spec.max_steps - int(tot[0] + tot[1]), 1), True,
                spec.divergence_limit)
            Y[sel] = Yk
            tot += (na, nr, nf, ni)
            t0 = t1
            flag.check()
            if bar is not None:
                bar.update(round(t1, 6) - bar.n)
            if status != 0:
                break
    if bar is not None:
        bar.close()
    return Y, status, int(tot[0]), int(tot[1]), int(tot[0] + tot[1]), int(tot[2])


def _run_explicit(P, y0, t_out, out_idx, stops, stop_gain, spec, bar):
    """The DOP853 path in pieces of 200 steps (Ctrl-C between pieces)."""
    with deferred_sigint() as flag:
        def _between(t, n_accepted):
            flag.check()
            if bar is not None:
                bar.update(round(t, 6) - bar.n)

        try:
            Y, y, status, n_acc, n_rej, nfev = _k.run(
                P, 0.0, y0, t_out, out_idx, stops, stop_gain, rtol=spec.rtol, atol=spec.atol,
                max_steps=spec.max_steps, y_limit=spec.divergence_limit, chunk_steps=200,
                between=_between)
        finally:
            if bar is not None:
                bar.close()
    return Y, status, n_acc, n_rej, nfev


def _finish(model, spec, Y, status, n_acc, n_rej, nfev, stations, t_out, n_samp, rubs, info,
            controller, sched_t, sched_g, t_int, t_wall):
    """Status checks and the labelled result."""
    if status in (1, 2):
        raise ConvergenceError(f"The run-up integration stopped: {_k.STATUS_MESSAGES[status]} "
                               f"after {n_acc} accepted steps. Fix: loosen rtol, raise max_steps, "
                               "or check the model for very stiff elements.")
    if status in (3, 4):
        raise UnstableError(f"The run-up diverged: {_k.STATUS_MESSAGES[status]} (limit "
                            f"{spec.divergence_limit:g}). Fix: check the controller sign, the "
                            "gains and the model stability.")

    import xarray as xr

    ns = len(stations)
    disp = Y[:, : 2 * ns].reshape(n_samp, ns, 2)
    omega, _, _ = evaluate_profile(spec.profile, t_out)
    data = {"displacement": (("time_s", "station", "direction"), disp,
                             {"units": "m", "long_name": "displacement"}),
            "spin_speed_hz": (("time_s",), omega / (2 * np.pi), {"units": "Hz"})}
    coords = {"time_s": t_out, "station": list(stations), "direction": ["u", "v"]}
    c0 = 2 * ns
    if rubs:
        vel_st = list(stations)
        nv = len(vel_st)
        vel = Y[:, c0: c0 + 2 * nv].reshape(n_samp, nv, 2)
        c0 += 2 * nv
        data["velocity"] = (("time_s", "station", "direction"), vel[:, :ns],
                            {"units": "m/s", "long_name": "velocity"})
        fn = np.empty((n_samp, len(rubs)))
        for j, (rb, ri) in enumerate(zip(rubs, info["rubs"], strict=True)):
            k_st = vel_st.index(rb.station)
            xs = disp[:, stations.index(rb.station)]
            fn[:, j] = rub_force_array(xs[:, 0], xs[:, 1], vel[:, k_st, 0], vel[:, k_st, 1],
                                       omega, ri["stator_stiffness"], rb)[:, 2]
        data["rub_normal_force"] = (("time_s", "rub"), fn, {"units": "N"})
        coords["rub"] = [f"{r.station}#{i}" for i, r in enumerate(rubs)]
    if controller is not None:
        Ac, Bc, Cc, Dc = controller.matrices()
        ym = Y[:, c0: c0 + len(controller.sensors)]
        xc = Y[:, c0 + len(controller.sensors):]
        g = sched_g[np.searchsorted(sched_t, t_out, side="right") - 1]
        u = g[:, None] * (xc @ Cc.T + ym @ Dc.T)
        data["control_force"] = (("time_s", "actuator"), u, {"units": "N"})
        coords["actuator"] = list(controller.actuators)
    ds = xr.Dataset(data, coords=coords)
    wall = _time.perf_counter() - t_wall
    ds.attrs.update({"steps_accepted": int(n_acc), "steps_rejected": int(n_rej),
                     "rhs_evaluations": int(nfev), "wall_time_s": wall,
                     "integration_time_s": t_int, "rtol": spec.rtol,
                     "info": jsonable(info)})
    return RunupResult(ds, spec)


class RunupResult(Result):
    """Result of :func:`simulate_runup`.

    ``data``: ``displacement`` (time_s, station, direction) (m), ``spin_speed_hz`` (time_s)
    (Hz), optionally ``control_force`` (time_s, actuator) (N). Attributes: steps taken,
    right-hand-side evaluations, wall time.
    """

    def summary(self) -> dict:
        """Peak amplitudes per station and direction (m), solver statistics, wall time (s)."""
        d = self.data["displacement"]
        x = d - d.isel(time_s=0)
        peaks = {str(s): {str(dr): float(np.abs(x.sel(station=s, direction=dr)).max())
                          for dr in d.direction.values} for s in d.station.values}
        out = {"kind": self.kind, "duration_s": float(self.data.time_s[-1]),
               "n_samples": int(self.data.sizes["time_s"]),
               "final_speed_hz": float(self.data.spin_speed_hz[-1]),
               "peak_dynamic_amplitude_m": peaks,
               "steps_accepted": int(self.data.attrs.get("steps_accepted", 0)),
               "steps_rejected": int(self.data.attrs.get("steps_rejected", 0)),
               "rhs_evaluations": int(self.data.attrs.get("rhs_evaluations", 0)),
               "wall_time_s": float(self.data.attrs.get("wall_time_s", np.nan))}
        info = self.data.attrs.get("info", {})
        if isinstance(info, dict) and "integrator" in info:
            out["integrator"] = info["integrator"]
        if "control_force" in self.data:
            out["peak_control_force_N"] = float(np.abs(self.data.control_force).max())
        return jsonable(out)

    def signal(self, station: str, direction: str = "v", *, detrend: bool = True) -> np.ndarray:
        """Displacement history of one station and direction (m), minus its start value."""
        d = self.data["displacement"]
        if station not in d.station.values:
            raise ParameterError(message("The 'station'", f"one of {list(d.station.values)}",
                                         station, "pick an output station."))
        if direction not in ("u", "v"):
            raise ParameterError(message("The 'direction'", "'u' or 'v'", direction, "use 'v'."))
        x = d.sel(station=station, direction=direction).values
        return x - x[0] if detrend else x

    @property
    def sample_rate_hz(self) -> float:
        """Output sample rate (Hz)."""
        t = self.data.time_s.values
        return float(1.0 / (t[1] - t[0]))

    def spectrogram(self, station: str, direction: str = "v", **kw):
        """STFT spectrogram of one response (see :func:`rotorlab.signal.stft.spectrogram`).

        The spin speed is attached so that ``plot(orders=[1, 2])`` draws order lines.
        """
        from rotorlab.signal.stft import spectrogram

        x = self.signal(station, direction, detrend=False)
        return spectrogram(x, self.sample_rate_hz, spin_hz=self.data.spin_speed_hz.values,
                           label=f"{station}.{direction}", **kw)

    def plot(self, ax=None, stations=None, direction: str = "v"):
        """Time histories of the chosen stations (default all) in one direction."""
        import matplotlib.pyplot as plt

        if ax is None:
            _, ax = plt.subplots(figsize=(8, 3.5))
        d = self.data["displacement"]
        for s in stations or list(d.station.values):
            ax.plot(d.time_s, d.sel(station=s, direction=direction) * 1e6, lw=0.6, label=str(s))
        ax.set_xlabel("time (s)")
        ax.set_ylabel(f"{direction} displacement (um)")
        ax.legend(fontsize=7, ncol=4)
        return ax
