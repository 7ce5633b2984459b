"""Active vibration control: robust (H-infinity, mu, loop shaping, LPV) and classical/adaptive.

Submodules are imported explicitly (``from rotorlab.control.hinf import hinf_syn``); this
package imports nothing heavy so that ``import rotorlab.control`` stays cheap.

Robust part: :mod:`~rotorlab.control.lti` (LTI helpers: lft closed loop, verified peak gain,
stability, balancing), :mod:`~rotorlab.control.hinf` (verified H-infinity synthesis),
:mod:`~rotorlab.control.mu` (structured singular value bounds), :mod:`~rotorlab.control.mu_peak`
(mu peak certified between grid points: constant D,G scalings over Hamiltonian-bounded
intervals; frequency-free real stability margin), :mod:`~rotorlab.control.dk`
(mu-synthesis by D-K iteration, controller reduction), :mod:`~rotorlab.control.dgk`
(mixed-mu D,G-K synthesis with G-scales, Young 1996; nominal-performance bound),
:mod:`~rotorlab.control.ncf` (Glover-McFarlane loop shaping; ``feedback="negative"`` by
default, ``"positive"`` = MATLAB's ncfsyn), :mod:`~rotorlab.control.lpv` (controller
interpolation and polytopic LPV synthesis by LMIs with a checkable certificate).
"""
