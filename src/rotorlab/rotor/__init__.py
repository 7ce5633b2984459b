"""Rotor models (finite-element and discrete), nonlinear elements, and their analyses.

Import from the submodules: ``rotorlab.rotor.spec`` (FE rotor spec), ``rotorlab.rotor.fe``
(finite-element model), ``rotorlab.rotor.dmsdm`` (discrete model), ``rotorlab.rotor.bearing``,
``rotorlab.rotor.crack``, ``rotorlab.rotor.runup``, ``rotorlab.rotor.modal``...

* ``unbalance`` -- steady unbalance response versus speed, API 684 peak table (half-power
  amplification factor, API 617 separation margins), Bode and polar plots;
* ``bearing_table`` -- bearings with speed-dependent coefficient tables (8 coefficients,
  linear or ROSS interpolation), read from ROSS files; the ball bearing linearised at its
  static load; ``model.speed_matrices`` evaluates them for modal, Campbell, FRF, unbalance;
* ``campbell`` -- Campbell diagram with log decrement; ``modal`` -- both planes of
  anisotropic rotors, whirl labels, shift-invert Arnoldi for large models.
"""
