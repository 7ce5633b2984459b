"""The chapter-5 control plant: reduced FE rotor + electromagnetic actuator + fault forces.

The 16-element FE rotor of Table 5.1 (:func:`rotorlab.rotor.fe.build_fe_model`) is reduced to
its first ``r`` undamped modes (thesis eq 5.2-5.5): mass-normalised shapes ``Phi``, modal
stiffness ``diag(omega_r^2)`` and modal damping ``2 xi_r omega_r`` taken from the diagonal of
``Phi^T C Phi`` (Rayleigh shaft damping plus the discrete bearing/pedestal/coupling dampers;
``modal_damping="full"`` keeps the off-diagonal terms).  The gyroscopic term is neglected by
the thesis for small speed changes; ``gyroscopic=True`` builds a two-plane model with
``-Omega Phi^T G Phi`` at ``speed_hz`` instead.

Actuator (eq 5.23-5.24, Table 5.2) at disk 1, linearised at the centre:
``F = k_i i + k_x x`` with current gain ``k_i`` (N/A) and negative stiffness ``k_x`` (N/m).
The negative stiffness is added to the FE stiffness *before* the modal analysis, so the modes
are those of the rotor with the biased actuator.

Fault forces (all in one bending plane, the vertical ``v`` unless ``plane="u"``):

* unbalance at disk 2: ``m eps Omega^2 cos(Omega t + beta)`` (eq 5.11);
* coupling misalignment at the coupling node, eq 5.1b: ``F_x sum_h sin(h Omega t)``
  (horizontal) and ``F_x sum_h cos(h Omega t)`` (vertical) for ``h = 1, 2, 3``.  The thesis
  takes it from Jalan & Mohanty (2009, J. Sound Vib. 327, 604-622, model-based fault
  diagnosis of a rotor-bearing system for misalignment and unbalance), with one amplitude
  ``F_x`` for all three harmonics.  Other models weight the harmonics differently: Sekhar &
  Prabhu (1995, Mech. Mach. Theory 30(8), 1203-1212) derive 2X-dominant forces and moments
  from the coupling stiffness and the misalignment angle; Lees (2007, J. Phys. Conf. Ser. 90,
  012016) shows that misaligned rigid/flexible couplings give 1X, 2X and higher harmonics
  through the bearing load changes; Srinivas, Tiwari & Kannababu (2021, J. Dyn. Sys. Meas.
  Control 143, 011007) use a multi-harmonic additive coupling stiffness.  We follow eq 5.1b
  (amplitude ``misalignment_force``) and allow per-harmonic weights
  (``misalignment_weights``) for the other models; no amplitude is given in the thesis
  (assumption: 5 N, comparable to the 20 Hz unbalance force of 9.5 N).

Uncertainty: the support stiffnesses k1, k6 (pedestals 1 and 2, bolt looseness) vary in a
relative range ``stiffness_range`` (default -40 %..0 %).  The nominal model is built at the
centre of the range; :func:`uncertain_plant` adds the two real scalar parameters
``delta_j in [-1, 1]`` as an LFT (``w_j = delta_j z_j``, ``z_j = s_j k_j x_pedestal_j``,
force ``-w_j`` on the pedestal), projected on the nominal modes.

Units: SI inside (m, N, A, s).  Plant inputs ``[i (A), F_unbalance (N), F_coupling (N)]``,
outputs ``[x_disk1, x_disk2]`` (m) (the sensor stations, in order).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Annotated, Literal

import numpy as np
from pydantic import Field, model_validator

from rotorlab.core.errors import ParameterError, message
from rotorlab.core.spec import Spec, Unit
from rotorlab.data import path as data_path
from rotorlab.rotor.model import LinearRotorModel

__all__ = ["PlantSpec", "RotorPlant", "build_rotor_plant", "plant_fe_model", "uncertain_plant",
           "misalignment_force", "unbalance_force_signal", "default_rotor_config"]


def default_rotor_config() -> Path:
    """Path of the bundled chapter-5 rotor (Table 5.1, 16 elements, 1.7 m)."""
    return data_path("chapter5_rotor.toml")


class PlantSpec(Spec):
    """Configuration of the chapter-5 plant.

    Parameters
    ----------
    rotor_config : str or None
        Rotor TOML with a ``[rotor]`` table; None takes the bundled ``chapter5_rotor.toml``.
    n_modes : int
        Modes kept per plane, r of eq 5.4 (-).
    plane : {"v", "u"}
        Bending plane of the single-plane model.
    gyroscopic : bool
        Keep ``-Omega G`` (two planes) at ``speed_hz``; the thesis neglects it.
    speed_hz : float
        Spin speed for the gyroscopic term (Hz).
    modal_damping : {"diagonal", "full"}
        Keep only the diagonal of ``Phi^T C Phi`` (eq 5.4) or the full projection.
    actuator_station, unbalance_station, coupling_station : str
        Stations of the actuator, the unbalance and the misaligned coupling.
    sensor_stations : list of str
        Displacement sensors (outputs in this order).
    actuator_preset : str
        Actuator table (:func:`rotorlab.control.actuator.actuator_preset`).
    negative_stiffness : bool
        Include the actuator's negative stiffness ``k_x``.
    uncertain_supports : list of str
        Pedestal stations whose ground stiffness is uncertain (k1, k6).
    stiffness_range : tuple of float
        Relative change of those stiffnesses, (low, high), e.g. (-0.4, 0.0) (-).
    misalignment_force : float
        Amplitude ``F_x`` of eq 5.1b per harmonic (N).
    misalignment_harmonics : list of int
        Harmonics of eq 5.1b (1X, 2X, 3X).
    misalignment_weights : list of float or None
        Relative weight of each harmonic (None: all 1, eq 5.1b).
    """

    rotor_config: str | None = None
    n_modes: Annotated[int, Field(ge=1, le=20)] = 4
    plane: Literal["v", "u"] = "v"
    gyroscopic: bool = False
    speed_hz: Annotated[float, Unit("Hz"), Field(ge=0)] = 20.0
    modal_damping: Literal["diagonal", "full"] = "diagonal"
    actuator_station: str = "disk1"
    sensor_stations: list[str] = Field(default_factory=lambda: ["disk1", "disk2"])
    unbalance_station: str = "disk2"
    coupling_station: str = "coupling"
    actuator_preset: str = "table_5_2"
    negative_stiffness: bool = True
    uncertain_supports: list[str] = Field(default_factory=lambda: ["pedestal1", "pedestal2"])
    stiffness_range: tuple[float, float] = (-0.4, 0.0)
    misalignment_force: Annotated[float, Unit("N"), Field(ge=0)] = 5.0
    misalignment_harmonics: list[int] = Field(default_factory=lambda: [1, 2, 3])
    misalignment_weights: list[float] | None = None

    @model_validator(mode="after")
    def _check(self):
        lo, hi = self.stiffness_range
        if not lo <= hi:
            raise ParameterError(message("The 'stiffness_range'", "(low, high) with low <= high",
                                         self.stiffness_range, "write e.g. [-0.4, 0.0]."))
        if lo <= -1.0:
            raise ParameterError(message(
                "The 'stiffness_range'", "a relative change > -1 (a support stiffness must stay "
                "positive)", self.stiffness_range,
                "a loose bolt lowers k1, k6 by a fraction: use e.g. [-0.4, 0.0]."))
        if not self.sensor_stations:
            raise ParameterError(message("The 'sensor_stations'", "at least one station", [],
                                         "give e.g. ['disk1', 'disk2']."))
        if any(h < 1 for h in self.misalignment_harmonics) or not self.misalignment_harmonics:
            raise ParameterError(message("The 'misalignment_harmonics'", "integers >= 1",
                                         self.misalignment_harmonics, "use [1, 2, 3]."))
        w = self.misalignment_weights
        if w is not None and len(w) != len(self.misalignment_harmonics):
            raise ParameterError(message("The 'misalignment_weights'",
                                         f"{len(self.misalignment_harmonics)} values (one per "
                                         "harmonic)", w, "give one weight per harmonic or omit it."))
        return self

    @property
    def weights(self) -> np.ndarray:
        """Per-harmonic weights of the misalignment force (-)."""
        if self.misalignment_weights is None:
            return np.ones(len(self.misalignment_harmonics))
        return np.asarray(self.misalignment_weights, float)


@dataclass(frozen=True)
class RotorPlant:
    """A reduced rotor plant as a python-control state space with its bookkeeping.

    Attributes
    ----------
    sys : control.StateSpace
        Inputs ``[i (A), F_unbalance (N), F_coupling (N)]`` per plane, outputs the sensor
        displacements (m) per plane (single plane: ``[x_s1, x_s2, ...]``).
    omega : ndarray
        Kept natural frequencies (rad/s).
    zeta : ndarray
        Modal damping ratios (-).
    phi : ndarray of shape (n_dof, n_modes)
        Mass-normalised mode shapes on the FE DOFs.
    k_i, k_x : float
        Actuator current gain (N/A) and negative stiffness (N/m).
    input_names, output_names : tuple of str
    support_scale : tuple of float
        Relative support stiffness change of this model (-).
    fe : LinearRotorModel
        The modified FE model (actuator stiffness, support scale) the modes came from.
    """

    sys: object
    omega: np.ndarray
    zeta: np.ndarray
    phi: np.ndarray
    k_i: float
    k_x: float
    input_names: tuple
    output_names: tuple
    support_scale: tuple
    fe: LinearRotorModel = field(repr=False)

    @property
    def n_states(self) -> int:
        return int(self.sys.nstates)

    def channel(self, inp: str, out: str):
        """SISO sub-system from input name to output name."""
        return self.sys[self.output_names.index(out), self.input_names.index(inp)]


def _rotor_spec(spec: PlantSpec):
    from rotorlab.rotor.spec import RotorSpec

    path = default_rotor_config() if spec.rotor_config is None else Path(spec.rotor_config)
    return RotorSpec.from_toml(path, section="rotor")


def _support_stiffness(rspec, name: str) -> float:
    for b in rspec.bearings:
        if b.pedestal is not None and b.pedestal_name == name:
            return float(b.pedestal.kxx)
    raise ParameterError(message(f"The uncertain support '{name}'", "a pedestal of the rotor",
                                 name, "use the pedestal names of the rotor TOML (pedestal1, ...)."))


def plant_fe_model(spec: PlantSpec, support_scale=None) -> LinearRotorModel:
    """FE model with the actuator negative stiffness and scaled support stiffnesses.

    Parameters
    ----------
    spec : PlantSpec
        Plant configuration.
    support_scale : sequence of float or None
        Relative stiffness change of each uncertain support (-); None: the centre of
        ``spec.stiffness_range``.

    Returns
    -------
    LinearRotorModel
        A new model (the cached FE model is not modified).
    """
    from rotorlab.control.actuator import actuator_preset
    from rotorlab.rotor.fe import build_fe_model

    rspec = _rotor_spec(spec)
    fe = build_fe_model(rspec)
    K = fe.K.copy()
    act = actuator_preset(spec.actuator_preset)
    if spec.negative_stiffness:
        for idx in fe.station(spec.actuator_station):
            K[idx, idx] -= act.negative_stiffness
    if support_scale is None:
        c = 0.5 * sum(spec.stiffness_range)
        support_scale = [c] * len(spec.uncertain_supports)
    if len(support_scale) != len(spec.uncertain_supports):
        raise ParameterError(message("'support_scale'", f"{len(spec.uncertain_supports)} values",
                                     support_scale, "give one relative change per support."))
    for name, s in zip(spec.uncertain_supports, support_scale, strict=True):
        k = _support_stiffness(rspec, name)
        for idx in fe.station(name):
            K[idx, idx] += float(s) * k
    from dataclasses import replace

    return replace(fe, K=K)


def _modes(fe: LinearRotorModel, spec: PlantSpec):
    import scipy.linalg as sla

    from rotorlab.rotor.modal import plane_indices

    if spec.gyroscopic:
        idx = np.arange(fe.n_dof)
        n = 2 * spec.n_modes
    else:
        idx = plane_indices(fe, spec.plane)
        n = spec.n_modes
    if n > idx.size:
        raise ParameterError(message("'n_modes'", f"at most {idx.size}", spec.n_modes,
                                     "keep fewer modes."))
    w2, vec = sla.eigh(fe.K[np.ix_(idx, idx)], fe.M[np.ix_(idx, idx)], subset_by_index=[0, n - 1])
    if np.any(w2 <= 0):
        raise ParameterError(message(
            "The rotor with the actuator's negative stiffness", "positive definite stiffness "
            "(a stable open-loop plant)", f"lowest omega^2 = {w2.min():.3g} rad^2/s^2",
            "lower the bias current (negative stiffness) or stiffen the supports."))
    phi = np.zeros((fe.n_dof, n))
    phi[idx] = vec
    return np.sqrt(w2), phi


def _dof(fe: LinearRotorModel, station: str, plane: str) -> int:
    iu, iv = fe.station(station)
    return iv if plane == "v" else iu


def build_rotor_plant(spec: PlantSpec, support_scale=None) -> RotorPlant:
    """Reduced modal state-space plant (eq 5.4-5.5) of the chapter-5 rotor.

    Parameters
    ----------
    spec : PlantSpec
        Plant configuration.
    support_scale : sequence of float or None
        Relative change of the uncertain support stiffnesses (-); None: range centre.

    Returns
    -------
    RotorPlant

    Examples
    --------
    >>> p = build_rotor_plant(PlantSpec(n_modes=2))
    >>> p.input_names, p.output_names
    (('i', 'F_unbalance', 'F_coupling'), ('disk1', 'disk2'))
    >>> [round(float(f), 1) for f in p.omega / (2 * 3.141592653589793)]
    [33.1, 41.8]
    """
    import control
    from rotorlab.control.actuator import actuator_preset

    fe = plant_fe_model(spec, support_scale)
    omega, phi = _modes(fe, spec)
    n = omega.size
    act = actuator_preset(spec.actuator_preset)
    k_i, k_x = act.current_gain, act.negative_stiffness
    Ct = phi.T @ fe.C @ phi
    if spec.modal_damping == "diagonal":
        Ct = np.diag(np.diag(Ct))
    Kt = np.diag(omega ** 2)
    planes = ("u", "v") if spec.gyroscopic else (spec.plane,)
    if spec.gyroscopic:
        Ct = Ct - 2 * np.pi * spec.speed_hz * (phi.T @ fe.G @ phi)
    b_cols, in_names = [], []
    for kind, st, gain in (("i", spec.actuator_station, k_i),
                           ("F_unbalance", spec.unbalance_station, 1.0),
                           ("F_coupling", spec.coupling_station, 1.0)):
        for pl in planes:
            b_cols.append(gain * phi[_dof(fe, st, pl)])
            in_names.append(kind if len(planes) == 1 else f"{kind}.{pl}")
    c_rows, out_names = [], []
    for st in spec.sensor_stations:
        for pl in planes:
            c_rows.append(phi[_dof(fe, st, pl)])
            out_names.append(st if len(planes) == 1 else f"{st}.{pl}")
    Bq = np.column_stack(b_cols)
    Cq = np.vstack(c_rows)
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-Kt, -Ct]])
    B = np.vstack([np.zeros_like(Bq), Bq])
    C = np.hstack([Cq, np.zeros_like(Cq)])
    sys = control.ss(A, B, C, np.zeros((C.shape[0], B.shape[1])))
    zeta = np.diag(phi.T @ fe.C @ phi) / (2 * omega)
    if support_scale is None:
        support_scale = [0.5 * sum(spec.stiffness_range)] * len(spec.uncertain_supports)
    return RotorPlant(sys, omega, zeta, phi, float(k_i), float(k_x), tuple(in_names),
                      tuple(out_names), tuple(float(s) for s in support_scale), fe)


def uncertain_plant(spec: PlantSpec):
    """Nominal plant with the support-stiffness uncertainty pulled out as an LFT.

    With the range ``[lo, hi]`` the stiffness of support ``j`` is ``k_j (1 + c + s delta_j)``,
    ``c = (lo + hi)/2``, ``s = (hi - lo)/2``, ``delta_j in [-1, 1]`` (real).

    Returns
    -------
    sys : control.StateSpace
        Inputs ``[w_1..w_m, i, F_unbalance, F_coupling]``, outputs
        ``[z_1..z_m, sensors...]`` (z in N, w in N); closing ``w = diag(delta) z`` gives the
        perturbed plant projected on the nominal modes.
    plant : RotorPlant
        The nominal plant.

    Raises
    ------
    ParameterError
        For the gyroscopic two-plane model (not supported here).
    """
    import control

    if spec.gyroscopic:
        raise ParameterError(message("'gyroscopic' with the uncertain plant", "False", True,
                                     "the robust design uses the one-plane model (thesis eq 5.4)."))
    plant = build_rotor_plant(spec)
    rspec = _rotor_spec(spec)
    lo, hi = spec.stiffness_range
    s = 0.5 * (hi - lo)
    n = plant.omega.size
    rows = []
    for name in spec.uncertain_supports:
        k = _support_stiffness(rspec, name)
        rows.append(s * k * plant.phi[_dof(plant.fe, name, spec.plane)])
    Ez = np.vstack(rows)                          # (m, n): z = Ez q
    A, B, C = (np.asarray(plant.sys.A), np.asarray(plant.sys.B), np.asarray(plant.sys.C))
    Bw = np.vstack([np.zeros((n, len(rows))), -plant.phi[[_dof(plant.fe, nm, spec.plane)
                                                          for nm in spec.uncertain_supports]].T])
    Bf = np.hstack([Bw, B])
    Cf = np.vstack([np.hstack([Ez, np.zeros_like(Ez)]), C])
    sys = control.ss(A, Bf, Cf, np.zeros((Cf.shape[0], Bf.shape[1])))
    return sys, plant


def unbalance_force_signal(t, speed_hz, me: float, phase: float = 0.0):
    """Unbalance force in one plane, ``m eps Omega^2 cos(theta + phase)`` (eq 5.11) (N).

    Parameters
    ----------
    t : array_like
        Time (s).
    speed_hz : callable or float
        Speed (Hz), constant or a function of time; theta is its integral.
    me : float
        Unbalance mass times eccentricity (kg m).
    phase : float
        Phase (rad).
    """
    t = np.asarray(t, float)
    f, theta = _speed_and_angle(t, speed_hz)
    return me * (2 * np.pi * f) ** 2 * np.cos(theta + phase)


def _speed_and_angle(t, speed_hz):
    if callable(speed_hz):
        f = np.asarray(speed_hz(t), float)
        dt = np.diff(t, prepend=t[0])
        theta = 2 * np.pi * np.cumsum(f * dt)
    else:
        f = np.full(t.shape, float(speed_hz))
        theta = 2 * np.pi * f * t
    return f, theta


def misalignment_force(t, speed_hz, amplitude: float, harmonics=(1, 2, 3), weights=None,
                       plane: str = "v"):
    """Coupling misalignment force of eq 5.1b in one plane (N).

    ``v``: ``F_x sum_h w_h cos(h theta)``; ``u``: ``F_x sum_h w_h sin(h theta)``.

    Parameters
    ----------
    t : array_like
        Time (s).
    speed_hz : callable or float
        Spin speed (Hz), constant or a function of time.
    amplitude : float
        ``F_x`` (N).
    harmonics : sequence of int
        Harmonic numbers.
    weights : sequence of float or None
        Relative weights (default 1).
    plane : {"v", "u"}
        Plane.

    Examples
    --------
    >>> round(float(misalignment_force(0.0, 20.0, 5.0)), 6)
    15.0
    """
    t = np.asarray(t, float)
    _, theta = _speed_and_angle(np.atleast_1d(t), speed_hz)
    w = np.ones(len(harmonics)) if weights is None else np.asarray(weights, float)
    trig = np.cos if plane == "v" else np.sin
    out = amplitude * sum(wk * trig(h * theta) for h, wk in zip(harmonics, w, strict=True))
    return out.reshape(t.shape) if t.ndim else float(out[0])
