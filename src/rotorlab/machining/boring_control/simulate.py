"""Boring time responses through the shared cutting simulator (:mod:`rotorlab.machining.cutting_sim`).

Nothing here steps a model: this module only builds the simulator's inputs.

* Plant: the bar of :class:`~.plant.BarPlant` with the band-pass filter appended as two analog
  states driven by the tip deflection (the filter sits between the sensor and the sampled
  controller); sensor outputs ``[y_f, y_f']`` (the filtered deflection and its exact
  derivative), ``Ca`` the bar deflection at the actuator (air-gap change).
* Geometry over the spindle angle ``theta`` (bar angle for RB): SB ``chip = c``,
  ``force = f``; RB thesis form (eq 8.17-8.18): ``force = R(theta) f``, ``chip = c``; RB
  consistent form: ``force = R f``, ``chip = R c``; bore error as ``width_offset``
  (:func:`rotorlab.machining.boring.bore_error`); ``feed_dir = cos(alpha)``.
* Controller, sampled at ``sample_rate_hz``: PD static ``u = -(kp y_f + kd y_f')``; PD^lambda
  static ``-kp y_f`` plus the simulator's Grunwald-Letnikov term ``-kd D^lam y_f`` with the
  short memory of :func:`rotorlab.control.fractional.gl_memory_highpassed` (error bound on
  the force ``force_tolerance``); loop shaping discretised by Tustin.
* Actuator: Table 8.1 preset, ``"current"`` mode (nonlinear force law with the gap
  displacement, current saturated at the bias current) or ``"ideal"`` (force limited to the
  actuator's maximum force).

The tool enters the cut at full depth at ``t = 0`` with the bar at rest (no earlier surface).
"""

from __future__ import annotations

import numpy as np

from rotorlab.machining.boring import bore_error
from rotorlab.machining.boring_control.plant import BarPlant, Controller, band_pass_abcd
from rotorlab.machining.spec import BoringSpec

__all__ = ["cutting_plant", "geometry", "sampled_controller", "simulate_boring", "gl_memory",
           "deflection_bound"]


def cutting_plant(plant: BarPlant, filter_hz):
    """The simulator plant: bar + band-pass filter states, outputs ``[y_f, y_f']``."""
    from rotorlab.machining.cutting_sim import CuttingPlant

    Af, Bf_, Cf_, _ = band_pass_abcd(*filter_hz)
    n = plant.A0.shape[0]
    A = np.block([[plant.A0, np.zeros((n, 2))], [Bf_ @ plant.Cs, Af]])
    Bcut = np.vstack([plant.Bf, np.zeros((2, 3))])
    Bu = np.vstack([plant.Ba, np.zeros((2, 1))])
    Cd = np.hstack([plant.Cf, np.zeros((3, 2))])
    y = np.hstack([np.zeros((1, n)), Cf_])
    ydot = y @ A
    Ca = np.hstack([plant.Ca, np.zeros((1, 2))])
    return CuttingPlant(A, Bcut, Bu, Cd, np.vstack([y, ydot]), Ca)


def geometry(spec: BoringSpec, plant: BarPlant, speed_rpm: float, n_theta: int = 720):
    """:class:`~rotorlab.machining.cutting_sim.ProcessGeometry` of the SB / RB cut with bore error."""
    from rotorlab.machining.cutting_sim import ProcessGeometry

    bore = spec.ovality is not None or spec.eccentricity is not None
    nt = n_theta if (spec.rotating or bore) else 1
    th = 2 * np.pi * np.arange(nt) / nt
    c, s = np.cos(th), np.sin(th)

    def rot(v):
        out = np.repeat(v[None, :], nt, axis=0)
        out[:, 1] = c * v[1] - s * v[2]
        out[:, 2] = s * v[1] + c * v[2]
        return out

    f = np.repeat(plant.force[None], nt, 0)
    ch = np.repeat(plant.chip[None], nt, 0)
    if spec.rotating:
        f = rot(plant.force)
        if spec.rb_frame == "rotating":
            ch = rot(plant.chip)
    off = bore_error(spec, th) if bore else None
    return ProcessGeometry(ch, f, None, off, np.full(nt, plant.feed_factor), "linear")


def deflection_bound(plant: BarPlant, depth: float, feed: float) -> float:
    """Bound (m) on the measured tip deflection used by the GL memory: twice the first-mode static
    deflection under the largest static force component in the x-y plane (a step's overshoot)."""
    F = plant.static_force(depth, feed)
    return max(2.0 * float(np.abs(F[1:]).max()) * plant.psi1**2 / (2 * np.pi * plant.frequency_hz) ** 2, 1e-9)


def gl_memory(ctrl: Controller, Ts: float, force_tolerance: float, y_bound: float) -> int:
    """GL memory (samples) so that the dropped history changes the force by < ``force_tolerance`` (N)."""
    from rotorlab.control.fractional import gl_memory_highpassed

    tol = force_tolerance / max(abs(ctrl.kd), 1e-300)
    return gl_memory_highpassed(ctrl.lam, Ts, tol, y_bound, ctrl.filter_hz[0])


def sampled_controller(ctrl: Controller, Ts: float, force_tolerance: float = 0.5, y_bound: float = 1e-5):
    """:class:`~rotorlab.machining.cutting_sim.SampledController` of the law (inputs ``[y_f, y_f']``)."""
    from rotorlab.machining.cutting_sim import FractionalTerm, SampledController

    if ctrl.kind == "pd" or (ctrl.kind == "fopd" and ctrl.lam == 1.0):
        return SampledController.static([[-ctrl.kp, -ctrl.kd]], Ts)
    if ctrl.kind == "fopd":
        L = gl_memory(ctrl, Ts, force_tolerance, y_bound)
        fr = FractionalTerm(-ctrl.kd, ctrl.lam, L, input_index=0, output_index=0)
        return SampledController.static([[-ctrl.kp, 0.0]], Ts, fractional=fr)
    A, B, C, D = (np.atleast_2d(np.asarray(m, float)) for m in ctrl.K)
    Bk = np.hstack([B, np.zeros_like(B)])
    Dk = np.hstack([D, np.zeros_like(D)])
    return SampledController.from_continuous(A, Bk, -C, -Dk, Ts, method="bilinear")


def simulate_boring(spec: BoringSpec, ctrl: Controller | None, *, speed_rpm: float, depth: float,
                    feed: float, duration_s: float, actuator=None, actuator_mode: str = "current",
                    sample_rate_hz: float = 1e4, steps_per_rev: int | None = None,
                    force_tolerance: float = 0.5, noise_std: float = 0.0, seed: int = 0,
                    record_every: int | None = None, filter_hz=None):
    """One boring time response (bar, cut, filter, sampled controller, actuator).

    Parameters
    ----------
    spec : BoringSpec
        Process (SB/RB, chip form, bore error).
    ctrl : Controller or None
        Feedback law (``None``: open loop).
    speed_rpm, depth, feed, duration_s : float
        rpm, m, m/rev, s.
    actuator : ActuatorSpec, optional
        Default Table 8.1.
    actuator_mode : {"current", "ideal"}
        See the module docstring.
    sample_rate_hz : float
        Controller rate (Hz); ``60 / speed / Ts`` must be an integer.
    steps_per_rev : int, optional
        Default: two steps per controller sample.
    force_tolerance : float
        GL memory bound on the force (N).
    noise_std : float
        Sensor noise (m) on the filtered deflection.
    seed : int
    record_every : int, optional
        Record decimation (default: every controller sample).
    filter_hz : tuple, optional
        Band-pass corners (Hz) (default the controller's, else 5-2000 Hz).

    Returns
    -------
    rotorlab.machining.cutting_sim.CuttingSimResult
    """
    from rotorlab.control.actuator import actuator_preset
    from rotorlab.machining.cutting_sim import ActuatorLoop, simulate_cutting

    plant = BarPlant.from_spec(spec)
    fhz = filter_hz or (ctrl.filter_hz if ctrl is not None else (5.0, 2000.0))
    cp = cutting_plant(plant, fhz)
    geom = geometry(spec, plant, speed_rpm)
    Ts = 1.0 / sample_rate_hz
    T = 60.0 / speed_rpm
    if steps_per_rev is None:
        steps_per_rev = 2 * int(round(T / Ts))
    act_spec = actuator if actuator is not None else actuator_preset("table_8_1")
    if actuator_mode == "ideal":
        act = ActuatorLoop(act_spec, mode="ideal", force_limit=act_spec.max_force)
    else:
        act = ActuatorLoop(act_spec, mode="current")
    sc = None if ctrl is None else sampled_controller(ctrl, Ts, force_tolerance,
                                                      deflection_bound(plant, depth, feed))
    rec = record_every if record_every is not None else max(1, steps_per_rev // int(round(T / Ts)))
    return simulate_cutting(cp, geom, float(speed_rpm), float(depth), float(feed), duration_s=float(duration_s),
                            controller=sc, actuator=None if ctrl is None else act,
                            noise_std=noise_std, seed=seed, steps_per_rev=int(steps_per_rev),
                            record_every=int(rec))
