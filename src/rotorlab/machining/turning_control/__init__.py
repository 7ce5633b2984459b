"""Active chatter control in turning of a flexible stepped shaft (thesis chapter 7).

Modules
-------
spec      TurningControlSpec: shaft + cutting case, actuator loop (eq 7.1-7.3, Table 7.1),
          sensor, design weights and grids, lobes and simulation settings
plant     frozen (pass, location) FE points, rank-one cutting force, generalised design plant
          (eq 7.23 with the delayed chip as exogenous input), Pade error bound (eq 7.28),
          affine LPV polytope in (pass, location) (eq 7.24-7.31)
design    velocity feedback, nominal H-infinity (verified synthesis), polytopic LPV
          H-infinity by LMIs (eq 7.29-7.34, Scherer-Gahinet-Chilali variables)
verify    dense frozen-grid verification, closed-loop lobes of the delay system (exact
          D-subdivision and spectral collocation), productivity maps
simulate  frozen-point runs and whole passes (tool moving, scheduled plant and LPV controller,
          stock) on the shared cutting simulator (rotorlab.machining.cutting_sim)
certificate LPVCertificate: the LPV certificate (X, Y scaled and unscaled, vertex controllers
          and plants) as a saved Result with an independent re-check (certificate.nc)
study     run_turning_study: the whole chapter-7 workflow as one API function; actuator
          authority (eq 7.1-7.3) and inverse-force-model accuracy

Example: ``run_turning_study(TurningControlSpec(), quick=True).summary["case"]``.
"""

from rotorlab.machining.turning_control.spec import TurningControlSpec

__all__ = ["TurningControlSpec"]
