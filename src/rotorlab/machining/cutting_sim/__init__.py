"""One compiled time simulator of regenerative cutting (turning, boring; thesis ch. 7 and 8).

A linear structure, a pluggable process geometry over one revolution, a sampled controller
(optionally with a Grunwald-Letnikov fractional term), an electromagnetic actuator in the loop
and seeded sensor noise, stepped with exact matrix exponentials.

=============  =======================================================================
module         content
=============  =======================================================================
model          CuttingPlant (x' = A x + Bf F_cut + Bu F_act; d = Cd x, y = Cy x, g = Ca x;
               optional schedule grid), ProcessGeometry (chip/force directions, width,
               feed, contact)
loop           SampledController (+ FractionalTerm, Grunwald-Letnikov), ActuatorLoop
               (force law F(i, g) of rotorlab.control.actuator, coil, amplifier, limits)
discretise     exact step matrices: ZOH structure with the instantaneous cutting stiffness
               inside the exponential, first-order hold of the delayed surface
               (Van Loan 1978; Insperger & Stepan 2004 first-order semi-discretization)
kernel         the numba step loop (surface ring buffer, controller at Ts = m dt,
               GL memory ring, actuator/coil, records, per-revolution statistics)
simulate       simulate_cutting (checks, chunked run, schedule, noise)
result         CuttingSimResult (xarray data, summary, plot), chatter_indicator
reference      reference_simulate: the same model as a plain-Python/numpy loop (tests,
               benchmark)
=============  =======================================================================

Model per step ``k`` (``dt = T / steps_per_rev``, spindle angle ``theta_k = 2 pi k / N``)::

    d = Cd x,  p = chip_dir(theta) . d,  surface ring S (one revolution long)
    h = feed * feed_dir(theta) - S(t - T) - p          (linear: S(t) = -p(t))
    fly_over: h <= 0 -> no force, S(t) = S(t - T) - feed * feed_dir   (the deepest cut stays)
    F_cut = b(theta) * force_dir(theta) * h,   b = depth_scale(s) (depth * width_scale + width_offset)
    y = Cy x + noise (at t = i Ts);  u = controller(y) (held);  F_act = actuator(u, g = Ca x)
    surface_error = -S  (material left, m)

API (exact signatures)::

    CuttingPlant(A, Bf, Bu, Cd, Cy=None, Ca=None, s_grid=None)
    CuttingPlant.stack(plants, s_grid)
    CuttingPlant.from_structure(structure, velocity_sensors=False, Ca=None)
    ProcessGeometry(chip_dir, force_dir, width_scale=None, width_offset=None, feed_dir=None,
                    contact="linear")
    ProcessGeometry.from_model(model, speed_rpm, n_theta=1, feed_axis=0, contact="linear",
                               depth_offset=True)
    FractionalTerm(gain, lam, memory, input_index=0, output_index=0)
    SampledController(Ad, Bd, Cd, Dd, Ts, fractional=None, s_grid=None)   # s_grid: LPV controller
    SampledController.static(D, Ts, fractional=None, s_grid=None)
    SampledController.stack(controllers, s_grid)
    SampledController.at(s) -> (Ad, Bd, Cd, Dd)
    SampledController.from_continuous(Ak, Bk, Ck, Dk, Ts, method="bilinear", fractional=None)
    ActuatorLoop(spec, mode="ideal", force_limit=None, current_limit=None, voltage_limit=None,
                 amplifier_gain=None, inverse="centre", plant_has_negative_stiffness=False)
    simulate_cutting(plant, geometry, speed_rpm, depth_m, feed_m_per_rev, *, duration_s=None,
                     n_revs=None, controller=None, actuator=None, noise_std=0.0, seed=0,
                     steps_per_rev=None, record_every=None, schedule_fn=None,
                     schedule_every=None, x0=None, divergence_limit=0.01, depth_scale=None,
                     progress=None)
        -> CuttingSimResult  (.data xarray Dataset, .summary(), .chatter(), .plot(), .save())
    reference_simulate(...same arguments, without record_every/progress...) -> dict of arrays

Conventions: the controller output is the desired actuator force (N), applied through ``Bu``
with its sign (a stabilising PD has negative gains, as :func:`rotorlab.stability.pd_controller`);
no computation delay (put one in the controller's state space if needed).  In the ``"current"``
and ``"voltage"`` actuator modes the applied force is the nonlinear law ``F(i, g)``, which
contains the negative stiffness: leave ``+k_x`` out of the plant or set
``plant_has_negative_stiffness=True``.  The surface before ``t = 0`` is the nominal one (full
chip at entry).  A run that exceeds ``divergence_limit`` or closes the actuator gap stops and
is flagged (``result.diverged``, ``summary()["stop_reason"]``), it does not raise.  Accuracy:
the regenerative loop is integrated exactly but for the first-order hold of the delayed
surface; about 20 steps per chatter period put the simulated stability boundary within 1-2 %
of the exact one (tests).

Example: a single-mode turning tool cutting at 600 rpm settles at the static deflection
``Kf b feed / k`` (here 1e9 * 1e-3 * 1e-4 / 2e7 = 5 um):

>>> import numpy as np
>>> from rotorlab.stability import ModalStructure
>>> plant = CuttingPlant.from_structure(ModalStructure.single(50.0, 2e7, 2000.0))
>>> geom = ProcessGeometry([[1.0]], [[1e9]])
>>> r = simulate_cutting(plant, geom, 600.0, 1e-3, 1e-4, n_revs=20, steps_per_rev=200)
>>> round(float(r.data["p_m"].values[-1]) * 1e6, 3)
5.0
>>> r.summary()["diverged"]
False
"""

from rotorlab.machining.cutting_sim.loop import (
    ACTUATOR_MODES,
    ActuatorLoop,
    FractionalTerm,
    SampledController,
)
from rotorlab.machining.cutting_sim.model import CONTACTS, CuttingPlant, ProcessGeometry
from rotorlab.machining.cutting_sim.reference import reference_simulate
from rotorlab.machining.cutting_sim.result import CuttingSimResult, chatter_indicator
from rotorlab.machining.cutting_sim.simulate import simulate_cutting

__all__ = [
    "CuttingPlant",
    "ProcessGeometry",
    "FractionalTerm",
    "SampledController",
    "ActuatorLoop",
    "simulate_cutting",
    "reference_simulate",
    "CuttingSimResult",
    "chatter_indicator",
    "CONTACTS",
    "ACTUATOR_MODES",
]
