"""Active vibration control of the chapter-5 rotor: mu feedback design and analyses.

Analyses on the plant of :mod:`rotorlab.avc.plant` (thesis sec. 5.3-5.9):

* :func:`design_mu` -- mu-synthesis by D-K iteration (eq 5.6-5.10, :mod:`rotorlab.control.dk`)
  on a generalised plant (:func:`generalized_plant`) with the support-stiffness parameters
  ``delta_1, delta_6``, an unbalance-like force at disk 2 (weight ``wd``), sensor noise and
  weighted outputs ``Wp x_disk1, Wp x_disk2, Wu u``.  The controller runs at ``fs`` (200 Hz
  in the thesis) with modes up to 80 Hz, so the design is a sampled-data one: the plant is
  sampled with a ZOH and mapped to the w-plane (:func:`w_plane`, exact inverse Tustin), the
  continuous D-K design there is mapped back with Tustin.  Then order reduction
  (:func:`rotorlab.control.dk.reduce_controller`) to ``reduced_order`` states.
  D-K treats the real parameters as complex, and in the w-plane plant the stiffness channel
  passes through the hold (a design device, not physics).  Robust stability over the *real*
  range is therefore verified separately: the mixed-mu upper bound of the sampled-data loop
  with continuous uncertainty (:func:`sampled_rs_mu`) and the eigenvalues of the sampled loop
  with independently rebuilt plants on a grid of the range (:func:`robust_grid_check`).
  Robust performance with the parameters kept real: the certified mixed-mu peak of the D-K
  controller (:func:`rotorlab.control.mu_peak.mu_peak`), the nominal-performance bound
  (:func:`rotorlab.control.dgk.nominal_performance_bound`: no controller can go below it)
  and optionally D,G-K iterations (:func:`rotorlab.control.dgk.dgk_iteration`).  The
  frequency-free check of robust stability is :func:`sampled_real_margin` (discrete
  closed-loop eigenvalues along real-parameter directions, bisection on the scale).
* :func:`match_derivative` -- a derivative (velocity) feedback with the same peak unbalance
  response at disk 1 as a given controller, for Figure 5.11.
* :func:`unbalance_response` -- sampled-data unbalance response (fundamental component) at
  both disks and of the control current versus speed.
* :func:`cancellation_study` -- S/KS mixed sensitivity versus the input-disturbance
  formulation on this plant (:mod:`rotorlab.control.hinf`).

Simulations are in :mod:`rotorlab.avc.simulation`, the whole study in
:mod:`rotorlab.avc.study`.  Units: SI at the interfaces; inside the designs
displacements are in micrometres (the controllers take um and return A), which keeps the
H-infinity problems well scaled.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass
from typing import Annotated

import numpy as np
from pydantic import Field, model_validator

from rotorlab.avc.plant import (
    PlantSpec,
    RotorPlant,
    build_rotor_plant,
    uncertain_plant,
)
from rotorlab.core.errors import ParameterError, message
from rotorlab.core.spec import Spec, Unit

__all__ = ["MuWeights", "AvcSpec", "MuDesign", "design_mu", "generalized_plant",
           "discretise", "robust_grid_check", "match_derivative", "derivative_controller",
           "unbalance_response",
           "cancellation_study", "closed_loop_plant_d", "UM",
           "check_open_loop_range", "sampled_rs_mu", "sampled_real_margin", "w_plane",
           "sampled_generalized_plant"]

UM = 1e6
"""Micrometres per metre: the controllers' measurement unit."""


class MuWeights(Spec):
    """Weights of the mu design (controller input in um, output in A).

    Parameters
    ----------
    wp : float
        Performance weight on disk-1 displacement at low frequency (1/um).
    wp_disk2 : float
        Relative weight of disk 2 (-).
    wp_bandwidth_hz : float
        Corner of the first-order low-pass performance weight (Hz).
    wp_dc_boost : float
        Factor on the performance weight below ``wp_dc_corner_hz`` (-): keeps the controller
        from trading static stiffness for resonance damping (1 = no boost).
    wp_dc_corner_hz : float
        Corner of the low-frequency boost (Hz).
    wd : float
        Disturbance force scale at the unbalance station (N).
    wu : float
        Control weight at low frequency (1/A).
    wu_corner_hz : float
        Frequency above which the control weight rises (x10 over a decade) (Hz).
    wn : float
        Sensor noise scale (um).
    wz : float
        Scale of the stiffness-uncertainty channels in the design (1 = the full range).
    """

    wp: Annotated[float, Field(gt=0)] = 0.02
    wp_disk2: Annotated[float, Field(ge=0)] = 1.0
    wp_bandwidth_hz: Annotated[float, Unit("Hz"), Field(gt=0)] = 80.0
    wp_dc_boost: Annotated[float, Field(ge=1)] = 30.0
    wp_dc_corner_hz: Annotated[float, Unit("Hz"), Field(gt=0)] = 5.0
    wd: Annotated[float, Unit("N"), Field(gt=0)] = 10.0
    wu: Annotated[float, Field(gt=0)] = 1.0
    wu_corner_hz: Annotated[float, Unit("Hz"), Field(gt=0)] = 30.0
    wn: Annotated[float, Field(gt=0)] = 0.1
    wz: Annotated[float, Field(gt=0)] = 1.0


class AvcSpec(Spec):
    """Configuration of the chapter-5 AVC study.

    Parameters
    ----------
    plant : PlantSpec
        The plant.
    fs_hz : float
        Controller sample rate (Hz); the thesis uses 200 Hz.
    speed_hz : float
        Steady spin speed (Hz).
    ramp_to_hz, ramp_start_s, ramp_end_s : float
        Linear speed ramp (Hz, s, s); thesis 20 -> 25 Hz over 20-30 s.
    t_end_s : float
        Simulated time of the ramp study (s).
    harmonics : list of int
        Harmonics the feed-forward cancels (1X, 2X, 3X).
    unbalance_me : float
        Unbalance m eps at the unbalance station (kg m); thesis 3e-3 kg x 0.2 m.
    crack_force : float
        Amplitude of the crack-equivalent 2X force at the unbalance station (N), 0 = no crack.
        A breathing crack under gravity modulates the shaft stiffness with the spin angle;
        the product with the static sag gives forcing at 1X, 2X, 3X..., the 2X term being the
        classical crack signature (Mayes & Davies 1984; Penny & Friswell 2002, "Simplified
        modelling of rotor cracks").  Only the 2X term is kept here (the 1X term is
        indistinguishable from unbalance): a linear stand-in, not the chapter-3 crack model.
    weights : MuWeights
        mu design weights.
    dk_iterations : int
        D-K iterations after the initial H-infinity step.
    reduced_order : int
        Controller order after reduction (thesis 10).
    affc_mu_factor : float
        LMS step as a fraction of the exact stability limit (:func:`lms_max_step`) (-).
    supervisor_window_s, supervisor_record_s : float
        Figure 5.6 window N and Goertzel record length (s).
    change_threshold_hz : float
        ANF spread that counts as a speed change (Hz).
    anf_smoothing_s : float
        Time constant of a first-order smoothing of the ANF estimate before the spread test
        (s); removes the harmonic ripple of the estimate (0: none).
    disturbance_estimate : bool
        Feed the ANF/record with ``e - g * u_ff`` (the loop model removes the canceller's
        contribution), so that a converged canceller does not trigger false speed changes.
        An addition to Figure 5.6.
    anf_lowpass_hz : float or None
        Corner of a 4th-order Butterworth low-pass in front of the ANF and the Goertzel
        record (Hz), so that they lock on 1X when the misalignment 2X dominates the error
        (None: no filter).  An addition to Figure 5.6.
    noise_um : float
        Sensor noise standard deviation (um).
    grid_points : int
        Points per uncertain support in the robustness grid (-).
    current_limit : float or None
        Actuator current saturation (A); None: the actuator's bias current.
    substeps : int
        Disturbance holds per sample in the simulation (-).
    max_gamma : float or None
        Largest acceptable H-infinity level of the weighted problem (1 = the weights must be
        met); a design above it is refused as infeasible.  None: no limit.
    dgk_iterations : int
        Mixed-mu D,G-K iterations (:func:`rotorlab.control.dgk.dgk_iteration`, real
        parameters kept real) started from the D-K controller (0: skip; ~1 min each).
    """

    plant: PlantSpec = Field(default_factory=PlantSpec)
    fs_hz: Annotated[float, Unit("Hz"), Field(gt=0)] = 200.0
    speed_hz: Annotated[float, Unit("Hz"), Field(gt=0)] = 20.0
    ramp_to_hz: Annotated[float, Unit("Hz"), Field(gt=0)] = 25.0
    ramp_start_s: Annotated[float, Unit("s"), Field(ge=0)] = 20.0
    ramp_end_s: Annotated[float, Unit("s"), Field(ge=0)] = 30.0
    t_end_s: Annotated[float, Unit("s"), Field(gt=0)] = 40.0
    harmonics: list[int] = Field(default_factory=lambda: [1, 2, 3], min_length=1)
    unbalance_me: Annotated[float, Unit("kg m"), Field(ge=0)] = 6e-4
    crack_force: Annotated[float, Unit("N"), Field(ge=0)] = 0.0
    weights: MuWeights = Field(default_factory=MuWeights)
    dk_iterations: Annotated[int, Field(ge=0, le=10)] = 3
    reduced_order: Annotated[int, Field(ge=1)] = 10
    affc_mu_factor: Annotated[float, Field(gt=0, lt=1)] = 0.4
    supervisor_window_s: Annotated[float, Unit("s"), Field(gt=0)] = 0.3
    supervisor_record_s: Annotated[float, Unit("s"), Field(gt=0)] = 0.5
    change_threshold_hz: Annotated[float, Unit("Hz"), Field(gt=0)] = 0.1
    anf_lowpass_hz: Annotated[float, Unit("Hz"), Field(gt=0)] | None = 26.0
    disturbance_estimate: bool = True
    anf_smoothing_s: Annotated[float, Unit("s"), Field(ge=0)] = 0.1
    noise_um: Annotated[float, Field(ge=0)] = 0.0
    grid_points: Annotated[int, Field(ge=2, le=21)] = 5
    current_limit: Annotated[float, Unit("A"), Field(gt=0)] | None = None
    substeps: Annotated[int, Field(ge=1, le=50)] = 4
    max_gamma: Annotated[float, Field(gt=0)] | None = None
    dgk_iterations: Annotated[int, Field(ge=0, le=5)] = 0

    @model_validator(mode="after")
    def _check(self):
        top = max(self.speed_hz, self.ramp_to_hz) * max(self.harmonics)
        if self.fs_hz <= 2 * top:
            raise ParameterError(message(
                "The sample rate 'fs_hz'", f"> 2 x the highest harmonic to cancel "
                f"({max(self.harmonics)} x {max(self.speed_hz, self.ramp_to_hz):g} Hz = {top:g} Hz)",
                self.fs_hz, f"raise fs_hz above {2 * top:g} Hz or cancel fewer harmonics."))
        if not self.ramp_start_s <= self.ramp_end_s <= self.t_end_s:
            raise ParameterError(message("The ramp times", "ramp_start_s <= ramp_end_s <= t_end_s",
                                         (self.ramp_start_s, self.ramp_end_s, self.t_end_s),
                                         "order the ramp inside the simulated time."))
        if any(h < 1 for h in self.harmonics) or len(set(self.harmonics)) != len(self.harmonics):
            raise ParameterError(message("The 'harmonics'", "distinct integers >= 1",
                                         self.harmonics, "use [1, 2, 3]."))
        return self

    def speed_profile(self, t):
        """Spin speed (Hz) at times ``t`` (s)."""
        t = np.asarray(t, float)
        if self.ramp_end_s <= self.ramp_start_s:
            return np.full(t.shape, self.speed_hz)
        r = np.clip((t - self.ramp_start_s) / (self.ramp_end_s - self.ramp_start_s), 0.0, 1.0)
        return self.speed_hz + r * (self.ramp_to_hz - self.speed_hz)


# ----------------------------------------------------------------------------- design
def generalized_plant(spec: AvcSpec):
    """Generalised plant of the mu design and the nominal plant.

    Inputs ``[w_1, w_2, d, n, u]`` (uncertainty N, disturbance -, noise -, current A),
    outputs ``[z_1, z_2, e_1, e_2, e_u, y_m]`` with ``y_m = 1e6 x_disk1 + wn n`` (um).

    Returns
    -------
    P : control.StateSpace
    blocks : list of Block
        Two real scalars and the (2 x 3) complex performance block.
    plant : RotorPlant
    """
    import control
    from rotorlab.control.mu import Block

    w = spec.weights
    unc, plant = uncertain_plant(spec.plant)
    m = len(spec.plant.uncertain_supports)
    if len(spec.plant.sensor_stations) < 2:
        raise ParameterError(message("The 'sensor_stations' of the plant", "two stations (disk 1 "
                                     "measured, disk 2 for performance)",
                                     spec.plant.sensor_stations, "use ['disk1', 'disk2']."))
    A, B, C = (np.asarray(getattr(unc, k), float) for k in "ABC")
    iu, ifu = m, m + 1
    Bc = np.column_stack([B[:, :m], B[:, ifu], B[:, iu]])
    Cc = np.vstack([C[:m], UM * C[m], UM * C[m + 1]])
    zn = [f"z{j}" for j in range(m)]
    wn_ = [f"w{j}" for j in range(m)]
    G = control.ss(A, Bc, Cc, np.zeros((Cc.shape[0], Bc.shape[1])), inputs=wn_ + ["Fu", "i"],
                   outputs=zn + ["y1", "y2"], name="G")
    dl = control.ss(np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), [[1.0]], inputs="u",
                    outputs="i", name="dl")
    wb = 2 * np.pi * w.wp_bandwidth_hz
    wc = 2 * np.pi * w.wu_corner_hz
    wl = 2 * np.pi * w.wp_dc_corner_hz
    boost = control.tf([1 / wl, w.wp_dc_boost], [1 / wl, 1])
    Wp1 = control.ss(control.tf([w.wp], [1 / wb, 1]) * boost, inputs="y1", outputs="e1",
                     name="Wp1")
    Wp2 = control.ss(control.tf([w.wp * max(w.wp_disk2, 1e-6)], [1 / wb, 1]) * boost,
                     inputs="y2", outputs="e2", name="Wp2")
    Wu = control.ss(control.tf([w.wu * 10 / wc, w.wu], [1 / (10 * wc), 1]), inputs="u",
                    outputs="eu", name="Wu")
    Sd = control.ss(np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), [[w.wd]], inputs="d",
                    outputs="Fu", name="Sd")
    Sz = control.ss(np.zeros((0, 0)), np.zeros((0, m)), np.zeros((m, 0)), w.wz * np.eye(m),
                    inputs=zn, outputs=[f"zz{j}" for j in range(m)], name="Sz")
    Sn = control.ss(np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), [[w.wn]], inputs="n",
                    outputs="nn", name="Sn")
    ym = control.summing_junction(inputs=["y1", "nn"], output="ym", name="ysum")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        P = control.interconnect([G, dl, Wp1, Wp2, Wu, Sd, Sz, Sn, ym],
                                 inplist=wn_ + ["d", "n", "u"],
                                 outlist=[f"zz{j}" for j in range(m)] + ["e1", "e2", "eu", "ym"])
    P = control.ss(P.A, P.B, P.C, P.D)
    blocks = [Block("real", 1)] * m + [Block("complex", (2, 3))]
    return P, blocks, plant


def w_plane(sys_d):
    """Continuous system whose response at ``nu = (2/T) tan(omega T/2)`` is ``sys_d(e^{j omega T})``.

    The inverse of the Tustin map (``s = (2/T)(z-1)/(z+1)``): H-infinity norms, stability and
    mu are preserved, so a continuous design on ``w_plane(c2d(P, 'zoh'))`` mapped back with
    Tustin is an exact sampled-data (ZOH) design at the sample instants.
    """
    import control

    T = float(sys_d.dt)
    Ad, Bd, Cd, Dd = (np.asarray(getattr(sys_d, k), float) for k in "ABCD")
    E = np.linalg.inv(Ad + np.eye(Ad.shape[0]))
    A = (2 / T) * (Ad - np.eye(Ad.shape[0])) @ E
    B = (2 / T) * E @ Bd
    C = 2 * Cd @ E
    D = Dd - Cd @ E @ Bd
    return control.ss(A, B, C, D)


def sampled_generalized_plant(spec: AvcSpec):
    """:func:`generalized_plant` sampled with a ZOH at ``fs`` and mapped to the w-plane."""
    import control

    P, blocks, plant = generalized_plant(spec)
    Pd = control.sample_system(P, 1.0 / spec.fs_hz, method="zoh")
    return w_plane(Pd), blocks, plant


@dataclass
class MuDesign:
    """Outcome of :func:`design_mu`.

    Attributes
    ----------
    controller : control.StateSpace
        Full-order w-plane controller, ``u = K y_m`` (um -> A, positive interconnection).
    reduced : control.StateSpace
        Reduced w-plane controller.
    controller_d, reduced_d : control.StateSpace
        The same, discrete at ``fs`` (Tustin): the controllers to implement.
    order_full, order_reduced : int
    peak_mu_complex : float
        D-K peak (all blocks complex).
    dk_history : list of float
    peak_mu_reduced : float
        Complex-mu peak with the reduced controller.
    rs_mixed_mu : float
        Peak mixed (real-parameter) mu upper bound of the robust-stability channel of the
        sampled-data loop (continuous stiffness uncertainty, discrete reduced controller),
        :func:`sampled_rs_mu` (< 1: robustly stable over the range).
    rs_complex_mu : float
        The same with the parameters treated as complex (conservative).
    rp_mixed_mu : float
        Certified mixed-mu peak (real parameters real, performance block complex) of the
        full D-K controller on the design plant (:func:`rotorlab.control.mu_peak.mu_peak`).
    nominal_performance : dict
        :func:`rotorlab.control.dgk.nominal_performance_bound` of the design plant: the
        H-infinity optimum of the performance channels alone, a lower bound of mu_RP for
        every controller.
    dgk : dict or None
        Summary of the D,G-K iteration (``dgk_iterations`` > 0).
    rs_real_margin : dict
        :func:`sampled_real_margin` of the reduced discrete controller: the frequency-free
        check of the robust-stability verdict.
    P : control.StateSpace
    plant : RotorPlant
    elapsed_s : float
    """

    controller: object
    reduced: object
    controller_d: object
    reduced_d: object
    order_full: int
    order_reduced: int
    peak_mu_complex: float
    dk_history: list
    peak_mu_reduced: float
    rs_mixed_mu: float
    rs_complex_mu: float
    P: object
    plant: RotorPlant
    elapsed_s: float
    rp_mixed_mu: float = float("nan")
    nominal_performance: dict | None = None
    dgk: dict | None = None
    rs_real_margin: dict | None = None

    @property
    def robust_performance_possible(self) -> bool:
        """False when the weights exclude robust performance for *any* controller.

        ``mu_RP >= ||M22||_inf >= gamma_opt`` of the nominal (performance-only) problem;
        a ``gamma_lower > 1`` (largest level the synthesis found infeasible) rules it out.
        """
        return bool(self.nominal_performance is None
                    or self.nominal_performance["robust_performance_possible"])

    @property
    def static_stiffness_change(self) -> float:
        """Static stiffness the reduced controller adds at disk 1, relative to the rotor's (-)."""
        G = self.plant.sys[0, self.plant.input_names.index("i")]
        g0 = float(np.real(G(0.0)))                       # m/A
        kc = -float(np.real(self.reduced_d(1.0))) * UM * self.plant.k_i
        return kc / (self.plant.k_i / g0)

    def summary(self) -> dict:
        return {"order_full": self.order_full, "order_reduced": self.order_reduced,
                "static_stiffness_change_disk1": self.static_stiffness_change,
                "peak_mu_complex": self.peak_mu_complex, "dk_history": list(self.dk_history),
                "peak_mu_complex_reduced": self.peak_mu_reduced,
                "robust_stability_mixed_mu": self.rs_mixed_mu,
                "robust_stability_complex_mu": self.rs_complex_mu,
                "robust_performance_mixed_mu": self.rp_mixed_mu,
                "nominal_performance_bound": self.nominal_performance,
                "robust_performance_possible": self.robust_performance_possible,
                "dgk": self.dgk, "robust_stability_real_margin": self.rs_real_margin,
                "elapsed_s": self.elapsed_s}


def sampled_rs_mu(spec: AvcSpec, Kd, omega=None) -> dict:
    """mu of the stiffness-uncertainty channel of the sampled-data loop (fundamental approx.).

    The uncertainty stays continuous (a stiffness acts instantly); the controller is the
    discrete ``Kd`` behind a ZOH, represented at the forcing frequency by
    ``k(jw) = Kd(e^{jwT}) (1 - e^{-jwT})/(jwT)`` (aliased components neglected).  With the
    continuous LFT plant of :func:`rotorlab.avc.plant.uncertain_plant`,
    ``M11 = G_zw + G_zi k UM G_yw / (1 - UM G_yi k)`` and the mixed-mu upper bound (real
    scalar blocks, SLICOT AB13MD) is evaluated on a dense grid up to fs/2.

    Returns
    -------
    dict
        ``mu_mixed``, ``mu_complex`` (peaks), ``omega`` (rad/s), ``mu_mixed_curve``.
    """
    from rotorlab.control.mu import Block, mu_upper

    unc, plant = uncertain_plant(spec.plant)
    m = len(spec.plant.uncertain_supports)
    fs = 1.0 / float(Kd.dt)
    if omega is None:
        wn = plant.omega
        base = np.geomspace(2 * np.pi * 1.0, 2 * np.pi * 0.499 * fs, 500)
        extra = np.concatenate([wn * (1 + d) for d in np.linspace(-0.05, 0.05, 41)])
        omega = np.unique(np.concatenate([base, extra[extra < np.pi * fs]]))
    w = np.asarray(omega, float)
    H = np.asarray(unc(1j * w))                      # (m + ns, m + 3, nw)
    T = 1.0 / fs
    k = np.asarray(Kd(np.exp(1j * w * T))).reshape(-1) * (1 - np.exp(-1j * w * T)) / (1j * w * T)
    Gzw, Gzi = H[:m, :m, :], H[:m, m, :]
    Gyw, Gyi = H[m, :m, :], H[m, m, :]
    gain = k * UM / (1 - UM * Gyi * k)               # (nw,)
    M = Gzw + Gzi[:, None, :] * gain[None, None, :] * Gyw[None, :, :]
    rb, cb = [Block("real", 1)] * m, [Block("complex", 1)] * m
    mm = np.array([mu_upper(M[:, :, i], rb)[0] for i in range(w.size)])
    mc = np.array([mu_upper(M[:, :, i], cb)[0] for i in range(w.size)])
    return {"mu_mixed": float(mm.max()), "mu_complex": float(mc.max()), "omega": w,
            "mu_mixed_curve": mm}


def sampled_real_margin(spec: AvcSpec, Kd, n_grid: int = 9) -> dict:
    """Frequency-free robust-stability margin of the sampled loop for real stiffness changes.

    For a real ``delta`` the continuous LFT plant (:func:`rotorlab.avc.plant.uncertain_plant`)
    is closed with ``w = diag(delta) z``, sampled with a ZOH and closed with the discrete
    controller ``Kd``; the loop is stable when every eigenvalue has ``|z| < 1``.  Along
    directions of the cube boundary (``n_grid`` points per parameter) the smallest scale
    ``alpha`` that destabilises is found by bisection (:func:`rotorlab.control.mu_peak.
    real_stability_margin` in discrete time): no frequency grid, so no narrow real-mu peak
    can be missed.  Robust stability over the range needs ``alpha > 1``; ``1/alpha`` is a
    lower bound of the loop's real mu.

    Returns
    -------
    dict
        ``alpha`` (inf if nothing up to 100 destabilises), ``mu_lower`` (1/alpha), ``delta``
        (the destabilising direction scaled) and ``robustly_stable`` (alpha > 1).
    """
    from scipy.linalg import expm

    unc, _ = uncertain_plant(spec.plant)
    m = len(spec.plant.uncertain_supports)
    A, B, C, D = (np.asarray(getattr(unc, k), float) for k in "ABCD")
    Bw, Bi, Cz, Cy = B[:, :m], B[:, m:m + 1], C[:m], C[m:m + 1]
    Dzw = D[:m, :m]
    T = float(Kd.dt)
    Ak, Bk, Ck, Dk = (np.atleast_2d(np.asarray(getattr(Kd, k), float)) for k in "ABCD")
    n, nk = A.shape[0], Ak.shape[0]

    def radius(delta):
        Dl = np.diag(delta)
        Ad_ = A + Bw @ Dl @ np.linalg.solve(np.eye(m) - Dzw @ Dl, Cz)
        E = np.zeros((n + 1, n + 1))
        E[:n, :n], E[:n, n:] = Ad_ * T, Bi * T
        X = expm(E)
        Ad, Bd = X[:n, :n], X[:n, n:]
        Acl = np.block([[Ad + Bd @ Dk * UM @ Cy, Bd @ Ck], [Bk * UM @ Cy, Ak]]) if nk else \
            Ad + Bd @ Dk * UM @ Cy
        return float(np.max(np.abs(np.linalg.eigvals(Acl))))

    if radius(np.zeros(m)) >= 1:
        return {"alpha": 0.0, "mu_lower": float("inf"), "delta": [0.0] * m,
                "robustly_stable": False}
    g = np.linspace(-1, 1, n_grid)
    mesh = np.array(np.meshgrid(*([g] * m), indexing="ij")).reshape(m, -1).T
    dirs = mesh[np.max(np.abs(mesh), axis=1) > 1 - 1e-12]
    best, bv = np.inf, None
    amax = 100.0
    for v in dirs:
        if radius(amax * v) < 1:
            continue
        lo_, hi_ = 0.0, amax
        for _ in range(40):
            mid = 0.5 * (lo_ + hi_)
            lo_, hi_ = (lo_, mid) if radius(mid * v) >= 1 else (mid, hi_)
        if hi_ < best:
            best, bv = hi_, v
    return {"alpha": float(best), "mu_lower": 0.0 if not np.isfinite(best) else 1.0 / best,
            "delta": None if bv is None else (best * bv).tolist(),
            "robustly_stable": bool(best > 1.0)}


def design_mu(spec: AvcSpec, total_timeout: float = 300.0) -> MuDesign:
    """mu controller by D-K iteration, reduced and checked for robust stability.

    Parameters
    ----------
    spec : AvcSpec
        Study configuration (plant, weights, sample rate, orders).
    total_timeout : float
        Deadline of the D-K iteration (s).

    Returns
    -------
    MuDesign

    Raises
    ------
    ParameterError
        If the weights make the problem infeasible (no stabilising H-infinity controller
        found), with the tried levels in the message.
    UnstableError
        If the reduced controller destabilises the nominal loop.
    """
    import time

    from rotorlab.control import dk
    from rotorlab.core.errors import ConvergenceError

    t0 = time.perf_counter()
    P, blocks, plant = sampled_generalized_plant(spec)
    try:
        kw = {} if spec.max_gamma is None else {"hinf_kw": {"gamma_max": spec.max_gamma}}
        res = dk.dk_iteration(P, 1, 1, blocks, max_iter=spec.dk_iterations,
                              total_timeout=total_timeout, **kw)
    except ConvergenceError as exc:
        raise ParameterError(message(
            "The mu design with these weights", "a feasible H-infinity problem (a stabilising "
            "controller" + ("" if spec.max_gamma is None else f" with gamma <= {spec.max_gamma:g}")
            + ")", "no verified controller (" + str(exc).splitlines()[0][:160] + ")",
            "relax the weights (lower weights.wp or wd, raise weights.wu_corner_hz) or raise "
            "max_gamma.")) from exc
    K = res.controller
    order = min(spec.reduced_order, int(K.nstates))
    red = dk.reduce_controller(K, order, P, 1, 1, blocks=blocks, max_increase=0.5)
    Kr = red.controller
    Krd = discretise(Kr, spec.fs_hz)
    rs = sampled_rs_mu(spec, Krd)
    rm = sampled_real_margin(spec, Krd)
    from rotorlab.control import dgk, lti
    from rotorlab.control.mu_peak import mu_peak

    m = len(spec.plant.uncertain_supports)
    rp = mu_peak(lti.closed_loop(P, K, 1, 1), blocks, omega=np.geomspace(1.0, 3e3, 80)).peak
    nom = dgk.nominal_performance_bound(P, 1, 1, m, m)
    dg = None
    if spec.dgk_iterations > 0:
        r = dgk.dgk_iteration(P, 1, 1, blocks, omega=np.geomspace(1.0, 3e3, 80),
                              max_iter=spec.dgk_iterations, d_order=1, g_poles=6, K0=K,
                              total_timeout=total_timeout)
        dg = r.summary()
    return MuDesign(K, Kr, discretise(K, spec.fs_hz), discretise(Kr, spec.fs_hz), int(K.nstates), int(Kr.nstates), float(res.peak_mu),
                    [float(h) for h in res.history], float(red.peak),
                    rs["mu_mixed"], rs["mu_complex"], P, plant,
                    time.perf_counter() - t0, float(rp), nom, dg, rm)


def _dense_grid(sys, n=600):
    from rotorlab.control import lti

    return lti.default_grid(sys, n=n)


def discretise(K, fs):
    """Tustin discretisation of a continuous controller at ``fs`` (Hz)."""
    import control

    return control.sample_system(K, 1.0 / fs, method="tustin")


def derivative_controller(kd: float, fs: float, rolloff_hz: float | None = None):
    """Discrete velocity feedback ``u = -kd s/(s/w_f + 1) y`` (Tustin at ``fs``; y um, u A).

    Parameters
    ----------
    kd : float
        Derivative gain (A s/um).
    fs : float
        Sample rate (Hz); the roll-off defaults to fs/4.
    rolloff_hz : float or None
        Roll-off corner (Hz).
    """
    import control

    wf = 2 * np.pi * (fs / 4 if rolloff_hz is None else rolloff_hz)
    # -kd wf s/(s + wf) = -kd wf + kd wf^2/(s + wf)
    return discretise(control.ss([[-wf]], [[1.0]], [[kd * wf ** 2]], [[-kd * wf]]), fs)


def _fundamental_loop(plant: RotorPlant, Kd, freqs_hz):
    """Sampled-data response at the forcing frequency (fundamental, aliases neglected).

    ``x = G_F F + G_i ZOH(jw) K_d(e^{jwT}) UM x_1``, so with ``L = UM G_i1 ZOH K_d``
    ``x_1 = G_F1 F / (1 - L)`` and ``x_k = G_Fk F + G_ik ZOH K_d UM x_1``.
    Returns ``H`` of shape (n_freq, n_sensors + 1): displacements (m/N) and current (A/N).
    """
    f = np.asarray(freqs_hz, float)
    w = 2 * np.pi * f
    G = plant.sys
    iu = plant.input_names.index("i")
    ifu = plant.input_names.index("F_unbalance")
    Hg = np.asarray(G(1j * w))                     # (n_out, n_in, n_freq)
    Gi, Gf = Hg[:, iu, :], Hg[:, ifu, :]
    if Kd is None:
        return np.vstack([Gf, np.zeros((1, f.size))]).T
    T = float(Kd.dt)
    z = np.exp(1j * w * T)
    zoh = np.where(w > 0, (1 - np.exp(-1j * w * T)) / np.where(w > 0, 1j * w * T, 1.0), 1.0)
    k = np.asarray(Kd(z)).reshape(-1) * zoh        # A per um, with the hold
    x1 = Gf[0] / (1 - UM * Gi[0] * k)
    u = k * UM * x1
    xs = Gf + Gi * u[None, :]
    return np.vstack([xs, u]).T


def unbalance_response(plant: RotorPlant, Kd, freqs_hz, me: float):
    """Steady unbalance response amplitudes versus speed with a discrete controller.

    Parameters
    ----------
    plant : RotorPlant
    Kd : control.LTI or None
        Discrete controller (um -> A, positive interconnection); None: open loop.
    freqs_hz : array_like
        Spin speeds (Hz), below fs/2.
    me : float
        Unbalance (kg m).

    Returns
    -------
    ndarray of shape (n_freq, n_sensors + 1)
        Amplitudes of the sensor displacements (m) and of the current (A).
    """
    f = np.asarray(freqs_hz, float)
    return np.abs(_fundamental_loop(plant, Kd, f)) * (me * (2 * np.pi * f) ** 2)[:, None]


def _stable_d(plant, Kd):
    import control

    Gd = UM * _sampled_plant(plant, 1.0 / Kd.dt)[0, plant.input_names.index("i")]
    return float(np.max(np.abs(control.poles(control.feedback(Gd, Kd, sign=+1))))) < 1.0


def match_derivative(plant: RotorPlant, Kd, freqs_hz, me, kd_max: float = 1e-2,
                     at_speed_hz: float | None = None,
                     rolloff_fractions=(0.1, 0.15, 0.25, 0.35, 0.45)):
    """Derivative feedback whose disk-1 unbalance response equals that of ``Kd``.

    With ``at_speed_hz=None`` the peak over ``freqs_hz`` is matched, else the amplitude at that
    spin speed.  For each roll-off corner (fractions of fs) the gain is found by bisection
    between 0 and the gain of the smallest achievable value (a logarithmic grid of stable
    gains); among the roll-offs that match, the one with the smallest peak current is kept.
    If none matches, the derivative of smallest disk-1 value is returned with
    ``matched=False``.

    Returns
    -------
    kd : float
        Gain (A s/um).
    Kder : control.StateSpace
        The discrete derivative controller.
    matched : bool
    rolloff_hz : float
    """
    fs = 1.0 / float(Kd.dt)
    fv = np.asarray(freqs_hz, float)
    f = fv if at_speed_hz is None else np.array([float(at_speed_hz)])
    target = unbalance_response(plant, Kd, f, me)[:, 0].max()
    best_match, best_any = None, None
    for frac in rolloff_fractions:
        ro = frac * fs

        def value(kd, ro=ro):
            K = derivative_controller(kd, fs, ro)
            if not _stable_d(plant, K):
                return np.inf
            return unbalance_response(plant, K, f, me)[:, 0].max()

        kds = np.geomspace(1e-7, kd_max, 50)
        pk = np.array([value(k) for k in kds])
        j = int(np.argmin(pk))
        if best_any is None or pk[j] < best_any[0]:
            best_any = (pk[j], float(kds[j]), ro)
        if pk[j] > target:
            continue
        lo, hi = 0.0, float(kds[j])
        for _ in range(60):
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if value(mid) > target else (lo, mid)
        force = unbalance_response(plant, derivative_controller(hi, fs, ro), fv, me)[:, -1].max()
        if best_match is None or force < best_match[0]:
            best_match = (force, hi, ro)
    if best_match is None:
        _, kd, ro = best_any
        return kd, derivative_controller(kd, fs, ro), False, ro
    _, kd, ro = best_match
    return kd, derivative_controller(kd, fs, ro), True, ro


# --------------------------------------------------------------- discrete loop checks
def _sampled_plant(plant: RotorPlant, fs):
    import control

    return control.sample_system(control.ss(plant.sys), 1.0 / fs, method="zoh")


def closed_loop_plant_d(plant: RotorPlant, Kd):
    """Discrete SISO transfer from the feed-forward current to the measured um, feedback closed.

    ``Kd`` is the discrete feedback controller (um -> A, positive interconnection); ``None``
    gives the open-loop sampled plant.
    """
    import control

    if Kd is None or Kd.isctime():
        raise ParameterError(message("'Kd'", "a discrete controller", Kd, "discretise it first."))
    g = UM * _sampled_plant(plant, 1.0 / Kd.dt)[0, plant.input_names.index("i")]
    return control.feedback(g, Kd, sign=+1)


def robust_grid_check(spec: AvcSpec, Kd, n_modes_check: int | None = None, n_grid: int | None = None
                      ) -> dict:
    """Eigenvalues of the sampled loop on a grid of the support-stiffness range.

    Each grid point rebuilds the FE model with those support stiffnesses and reduces it with
    its *own* modes (``n_modes_check`` modes, default plant modes + 4: spill-over included),
    samples it with a ZOH and closes the loop with the discrete controller ``Kd``: an
    independent check of the mu analysis.

    Returns
    -------
    dict
        ``grid`` (list of support scales), ``max_radius`` (largest closed-loop pole modulus
        per point), ``stable`` (all < 1), ``worst`` (scale of the largest radius).
    """
    import itertools

    import control

    lo, hi = spec.plant.stiffness_range
    ng = spec.grid_points if n_grid is None else n_grid
    nm = (spec.plant.n_modes + 4) if n_modes_check is None else n_modes_check
    pspec = spec.plant.replace(n_modes=nm)
    grid = list(itertools.product(np.linspace(lo, hi, ng), repeat=len(spec.plant.uncertain_supports)))
    radii = []
    for g in grid:
        pl = build_rotor_plant(pspec, support_scale=g)
        Gd = UM * _sampled_plant(pl, 1.0 / Kd.dt)[0, pl.input_names.index("i")]
        cl = control.feedback(Gd, Kd, sign=+1)
        radii.append(float(np.max(np.abs(control.poles(cl)))))
    j = int(np.argmax(radii))
    return {"grid": [list(map(float, g)) for g in grid], "max_radius": radii,
            "stable": bool(max(radii) < 1.0), "worst": list(map(float, grid[j])),
            "worst_radius": radii[j], "n_modes_check": nm}


def check_open_loop_range(spec: PlantSpec, n_grid: int = 5) -> None:
    """Raise ParameterError if a plant in the support-stiffness range is unstable.

    The open-loop plant (with the actuator's negative stiffness) must be stable over the whole
    range for the robust design to make sense; each grid point's lowest eigenvalue is checked.
    """
    import itertools

    lo, hi = spec.stiffness_range
    for g in itertools.product(np.linspace(lo, hi, n_grid), repeat=len(spec.uncertain_supports)):
        try:
            build_rotor_plant(spec.replace(n_modes=1), support_scale=g)
        except ParameterError as exc:
            got = str(exc).split("Got ", 1)[-1].split(". Fix", 1)[0]
            raise ParameterError(message(
                "The support-stiffness range 'stiffness_range'", "only stable open-loop plants",
                f"{list(spec.stiffness_range)}, unstable at the support scales "
                f"{[round(float(v), 3) for v in g]} ({got})",
                "narrow the range or lower the actuator bias (negative stiffness).")) from exc


# --------------------------------------------------------------- S/KS versus input disturbance
def cancellation_study(plant: RotorPlant, fs: float, isolate: bool = True) -> dict:
    """S/KS mixed sensitivity versus the input-disturbance formulation on the rotor plant.

    S/KS: ``W1 = 0.5 (s/wb + 1)/(s/wb + 1e-3)`` with ``wb`` twice the first natural frequency,
    ``W2 = 0.05`` (1/A); input disturbance (:func:`rotorlab.control.hinf.disturbance_syn`):
    ``W1 = 0.02`` (1/um), ``W2 = 0.05``, ``Wd = 1`` A, ``Wn = 0.01`` um.  The plant is
    current -> disk-1 displacement in um (no delay: the effect is structural).

    Returns
    -------
    dict
        Per design: ``min_zeta`` (smallest damping ratio among the closed-loop poles near the
        plant's modes), ``zero_pole_distance`` (smallest relative distance of a controller
        zero to a lightly damped plant pole), ``sg_peak`` (peak of |S G|, um/A); and the plant
        ``zeta_plant`` (per mode) and ``open_loop_peak``.
    """
    import control
    from rotorlab.control import hinf, lti

    G = control.ss(UM * plant.sys[0, plant.input_names.index("i")])
    gp = lti.poles(G)
    wb = 2.0 * float(np.abs(gp).min())
    W1 = control.tf([0.5 / wb, 0.5], [1 / wb, 1e-3])
    out = {"zeta_plant": (-gp.real / np.abs(gp))[::2].tolist(),
           "open_loop_peak": lti.peak_gain(G).peak}
    designs = {"mixsyn": hinf.mixsyn_safe(G, W1=W1, W2=0.05, isolate=isolate),
               "disturbance": hinf.disturbance_syn(G, W1=0.02, W2=0.05, Wd=1.0, Wn=1e-2,
                                                   isolate=isolate)}
    for name, res in designs.items():
        K = res.controller
        z = np.atleast_1d(control.zeros(K)) if K.nstates else np.zeros(0)
        z = z[np.isfinite(z)]
        dist = min(np.min(np.abs(z - p)) / abs(p) for p in gp) if z.size else np.inf
        loops = lti.loop_functions(G, K)
        SG = loops["SG"]
        cp = lti.poles(SG)
        # closed-loop poles near each plant mode (within 30 % in modulus) -- the modes a
        # disturbance on the rotor excites; their damping is what the controller achieved
        near = [c for c in cp if np.min(np.abs(np.abs(c) - np.abs(gp)) / np.abs(gp)) < 0.3
                and abs(c.imag) > 0]
        vis = _visible(SG, near)
        out[name] = {"gamma": float(res.gamma), "zero_pole_distance": float(dist),
                     "min_zeta": float(np.min(-vis.real / np.abs(vis))) if vis.size else float("nan"),
                     "sg_peak": float(lti.peak_gain(SG).peak)}
    return out


def _visible(sys, poles, rel=1e-3):
    """Poles of ``sys`` among ``poles`` whose residue contributes > rel of the largest peak."""
    import scipy.linalg as sla

    A, B, C = (np.asarray(getattr(sys, k), complex) for k in "ABC")
    lam, V = sla.eig(A)
    W = np.linalg.inv(V)
    contrib = np.abs((C @ V)[0] * (W @ B)[:, 0]) / np.maximum(np.abs(lam.real), 1e-300)
    keep = contrib > rel * contrib.max()
    sel = [lam_k for lam_k, k in zip(lam, keep, strict=True)
           if k and np.min(np.abs(lam_k - np.asarray(poles))) < 1e-6 * abs(lam_k) + 1e-9] \
        if len(poles) else []
    return np.asarray(sel)
