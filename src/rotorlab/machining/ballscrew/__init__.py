"""Precision control of ball screw drives (thesis chapter 6).

``spec`` (validated drive/controller/study parameters) -> ``model`` (position- and
mass-dependent 2-DOF plant, eq 6.1-6.17) -> ``control`` (cascade P-PI, loop shaping,
interpolated gain-scheduled loop shaping, hybrid) -> ``simulate`` (LPV closed-loop time
responses, disturbance FRFs) -> ``sampled`` (discrete controller with torque saturation and
quantised encoders, recursive online mass estimate) -> ``servo`` (signed phase and delay
margins, Ms/Mt, noise-to-torque, margins over the (mass, position) range, mass-estimate
tolerance of the scheduled controllers, P-PI tuned to a stated Ms) -> ``study`` (the
chapter-6 comparisons).
"""

from rotorlab.machining.ballscrew.model import (
    BallScrewModel,
    ballscrew_model,
    equivalent_stiffness,
    frequency_map,
)
from rotorlab.machining.ballscrew.spec import (
    BallScrewControlSpec,
    BallScrewSpec,
    BallScrewStudySpec,
)

__all__ = ["BallScrewControlSpec", "BallScrewModel", "BallScrewSpec", "BallScrewStudySpec",
           "ballscrew_model", "equivalent_stiffness", "frequency_map"]
