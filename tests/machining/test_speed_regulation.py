"""Spindle-speed regulation (rotorlab.machining.speed_regulation), open and closed loop.

References: Floquet multipliers of eq 9.14 by spectral collocation (rotorlab.stability.lobes,
a second method beside the lobes used for the choice) at the chosen speed for the natural
frequency x 0.99 / 1 / 1.01; the clean signal's class over the last window.
"""

import numpy as np
import pytest

from rotorlab.core.errors import ParameterError
from rotorlab.machining.milling import milling_model
from rotorlab.machining.spec import MillingSpec
from rotorlab.machining.speed_regulation import (
    _scaled,
    choose_speed,
    regulate_closed_loop,
    regulate_speed,
)
from rotorlab.stability.lobes import multipliers


def test_choice_has_margin_and_survives_fn_error():
    spec = MillingSpec()
    c = choose_speed(spec, 2225.0, 4e-3, n_speeds=81)
    assert c["found"] and c["pocket_rpm"][0] < c["speed_rpm"] < c["pocket_rpm"][1]
    assert c["speed_margin"] >= 0.01 - 1e-9 and c["depth_margin"] >= 0.1
    for fac in (0.99, 1.0, 1.01):  # independent re-check at the margin depth
        mu = multipliers(milling_model(_scaled(spec, fac)), c["speed_rpm"], 4.4e-3, method="spectral", order=40)
        assert abs(mu[0]) < 1.0


@pytest.mark.slow
def test_closed_loop_removes_chatter_in_one_run():
    r = regulate_closed_loop(None, 2225.0, 4e-3, duration_s=2.5, n_speeds=81)
    s = r.summary()
    assert s["detected"] and s["final_speed_rpm"] != 2225.0
    assert s["signal_class_end"] == "stable" and s["suppressed"]
    rpm = r.data["spindle_rpm"].values
    assert rpm[0] == pytest.approx(2225.0) and rpm[-1] == pytest.approx(s["final_speed_rpm"])
    assert any("pocket" in line for line in s["report"]) and any("why:" in line for line in s["report"])


def test_open_loop_and_errors():
    r = regulate_speed(MillingSpec(), 2125.0, 1e-3, n_speeds=21, verify=False, duration_s=1.0)
    assert r.summary()["new_speed_rpm"] == 2125.0  # stable: left alone
    with pytest.raises(ParameterError, match="window"):
        regulate_speed(MillingSpec(), 2225.0, 4e-3, window=1.5)
    with pytest.raises(ParameterError, match="speed_margin"):
        choose_speed(MillingSpec(), 2225.0, 4e-3, speed_margin=0.7)
    with pytest.raises(ParameterError, match="timing"):
        regulate_closed_loop(None, 2225.0, 4e-3, duration_s=0.5)
    assert np.isfinite(r.summary()["ptp_before_um"])


def test_feed_ramp_is_not_read_as_chatter():
    # Reference: 2125 rpm / 4 mm is Floquet-stable (|mu| ~ 0.9); during a feed ramp the forced
    # response grows, which must not trigger the regulation.
    r = regulate_closed_loop(None, 2125.0, 4e-3, duration_s=2.5, feed_ramp_s=2.0, n_speeds=41)
    s = r.summary()
    assert not s["detected"] and s["final_speed_rpm"] == 2125.0 and s["signal_class_end"] == "stable"
    assert r.data["feed_per_tooth"].values[0] == 0.0  # the ramp starts from zero feed
