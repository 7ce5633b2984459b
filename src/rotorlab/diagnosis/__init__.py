"""Fault diagnosis from vibration responses: rub regimes, regime maps, coast-up fault rules.

* :mod:`rotorlab.diagnosis.regimes` -- classify a steady-state orbit (FAR, PFW, PBW, dry
  whip, multiple harmonics, multi-periodic) from its two-sided spectrum and Poincare section.
* :mod:`rotorlab.diagnosis.regime_map` -- regime maps over spin speed x clearance (gravity,
  crack) through the sweep engine (thesis chapter 4 tables).
* :mod:`rotorlab.diagnosis.coastup` -- coast-up spectrograms and the {healthy, crack, rub,
  crack + rub} classifier built on the thesis's order-line rule.
* :mod:`rotorlab.diagnosis.crack` -- run-up regions, switching controller, region features
  (thesis 3.4-3.8); :mod:`rotorlab.diagnosis.line_ratio` -- the SNR-independent crossing line
  ratios, the region-II SNR and the noise-aware :class:`LineRatioDetector` (the bundled
  detector); :mod:`rotorlab.diagnosis.domain` -- the checks before a verdict ("cannot
  judge"); :mod:`rotorlab.diagnosis.diagnose` -- the verdict for a recorded run-up.
* :mod:`rotorlab.diagnosis.crack_cache` -- noise-free simulated run-ups cached on disk, noisy
  records drawn from them; :mod:`rotorlab.diagnosis.crack_study` -- calibration, false-alarm
  rate on fresh healthy rotors and limit of detection against SNR (Clopper-Pearson intervals).
* :mod:`rotorlab.diagnosis.steady` -- Appendix A: auxiliary-harmonic and multi-sine
  excitation, combination lines judged against the local noise floor.
"""

from rotorlab.diagnosis.regimes import (
    ABBREVIATIONS,
    REGIMES,
    RegimeClassifier,
    RegimeResult,
    classify_regime,
)

__all__ = ["ABBREVIATIONS", "REGIMES", "RegimeClassifier", "RegimeResult", "classify_regime"]
