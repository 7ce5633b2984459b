"""Spindle-speed regulation (rotorlab.machining.speed_regulation).

Reference: the Floquet class of the chosen speed (dominant multiplier of eq 9.14 by spectral
collocation, a computation independent of the time-domain verification).
"""

import pytest

from rotorlab.core.errors import ParameterError
from rotorlab.machining.milling_sim import floquet_label
from rotorlab.machining.spec import MillingSpec
from rotorlab.machining.speed_regulation import regulate_speed, stable_pockets


@pytest.mark.parametrize("choose", ["min_vibration", "peak"])
def test_regulation_moves_chatter_into_a_stable_pocket(choose):
    spec = MillingSpec()
    r = regulate_speed(spec, 2225.0, 4e-3, n_speeds=81, duration_s=1.5, choose=choose)
    s = r.summary()
    assert s["chatter_before"] and s["suppressed"]
    lo, hi = s["pocket_rpm"]
    assert lo <= s["new_speed_rpm"] <= hi
    lab = floquet_label(spec, s["new_speed_rpm"], 4e-3 * 1.05, method="spectral", order=None)
    assert lab["label"] == "stable"


def test_stable_point_is_left_alone_and_errors():
    r = regulate_speed(MillingSpec(), 2125.0, 4e-3, n_speeds=21, duration_s=1.0)
    assert r.summary()["new_speed_rpm"] == 2125.0 and not r.summary()["chatter_before"]
    assert stable_pockets([1, 2, 3], [False, True, True]) == [(1, 2)]
    with pytest.raises(ParameterError, match="window"):
        regulate_speed(MillingSpec(), 2125.0, 4e-3, window=1.5)
    with pytest.raises(ParameterError, match="choose"):
        regulate_speed(MillingSpec(), 2125.0, 4e-3, choose="fastest")
