"""Run-up (and coast-down, constant-speed) time simulation of a rotor with nonlinear elements.

``simulate_runup(model, RunupSpec(...), bearing=..., crack=..., controller=..., external=...)``
integrates thesis eq 3.5 with the ball bearing (eq 3.14-3.24), the breathing crack
(eq 3.25-3.34), an in-loop feedback controller and sampled external forces, with a compiled
adaptive Dormand-Prince 8(5,3) integrator (:mod:`rotorlab.rotor.runup.kernel`), or, for linear
runs of stiff (full FE) models, the compiled implicit HHT-alpha integrator with error control
(:mod:`rotorlab.rotor.runup.implicit`; ``RunupSpec.method``, chosen by
:func:`rotorlab.rotor.runup.simulate.choose_method`).
"""

from rotorlab.rotor.runup.profile import (
                                          ChirpProfile,
                                          CoastDownProfile,
                                          ConstantProfile,
                                          TableProfile,
)
from rotorlab.rotor.runup.simulate import (
                                          ExternalForce,
                                          FeedbackControllerSpec,
                                          RunupResult,
                                          RunupSpec,
                                          simulate_runup,
)

__all__ = ["simulate_runup", "RunupSpec", "RunupResult", "FeedbackControllerSpec",
           "ExternalForce", "ChirpProfile", "ConstantProfile", "TableProfile", "CoastDownProfile"]
