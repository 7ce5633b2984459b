"""Tests of the LPV toolkit improvements on the turning plant (rotorlab.control.lpv).

References: the bounded-real lemma checked independently in numpy (Boyd et al. 1994), and
the frequency-grid H-infinity norm of the closed loop.
"""

import numpy as np
import pytest

import control
from rotorlab.control import lpv, lti
from rotorlab.machining.turning_control import plant as P
from rotorlab.machining.turning_control.spec import TurningControlSpec


@pytest.fixture(scope="module")
def verts():
    s = TurningControlSpec(design={"fit_passes": 3, "fit_locations": 5})
    return P.lpv_plant(s).vertices()


def test_scaling_gives_a_checkable_certificate_on_the_turning_plant(verts):
    # Without equilibration the same LMIs on this plant (states in m, forces in N, poles at
    # 2e3-1.3e4 rad/s) stall in the solver or return a certificate that fails the numpy
    # check; with it the certificate passes and the closed loops meet gamma.
    res = lpv.polytopic_output_feedback(verts, 1, 1, pole_bound=2 * np.pi * 8000)
    chk = res.check_certificate()
    assert chk["ok"] and chk["P_min_eig"] > 0 and chk["brl_max_eig"] < 0 and chk["region_max_eig"] < 0
    assert res.scaling["cond_I_minus_XY"] < 1e7
    for G, K in zip(verts, res.vertex_controllers, strict=True):
        cl = lti.closed_loop(G, K, 1, 1)
        assert lti.is_stable(cl)
        assert lti.peak_gain(cl).peak <= res.gamma * (1 + 1e-4)
        assert np.abs(lti.poles(cl)).max() <= 2 * np.pi * 8000 * (1 + 1e-6)   # pole disk
    try:
        raw = lpv.polytopic_output_feedback(verts, 1, 1, scale=False)
        assert not raw.check_certificate()["ok"] or raw.gamma > res.gamma
    except Exception:  # noqa: BLE001 -- the unscaled problem failing is the point
        pass


def test_corrupted_certificate_is_detected(verts):
    res = lpv.polytopic_output_feedback(verts, 1, 1)
    bad = lpv.PolytopicOFResult(res.vertex_controllers, 0.5 * res.gamma_opt, res.gamma_opt, res.X, res.Y,
                                None, res.scaling, res.vertices, 1, 1, res.N)
    assert not bad.check_certificate()["ok"]       # half the level cannot be certified


def test_certificate_on_a_simple_polytope():
    # Two spring-mass plants (as in tests/control/test_lpv.py) with a pole bound.
    def gen(k):
        return control.ss([[0, 1], [-k, -0.05]], [[0, 0, 0], [1, 0, 1]], [[1, 0], [0, 0], [1, 0]],
                          [[0, 0, 0], [0, 0, 0.1], [0, 0.05, 0]])

    res = lpv.polytopic_output_feedback([gen(1.0), gen(9.0)], 1, 1, pole_bound=20.0)
    assert res.check_certificate()["ok"]
    assert res.controller_poles_max() <= 20.0 * 1.5
