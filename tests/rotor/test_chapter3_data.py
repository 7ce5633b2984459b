"""Chapter-3 data paths (issue 12): the bundled run-up loads the *tuned* DMSDM, and a tuned
spec is not labelled "untuned".

Reference: the tuning routine itself (:func:`rotorlab.rotor.tuning.tune_to_fe` on the bundled
untuned DMSDM and the chapter-3 FE model, the procedure that produced ``[dmsdm_tuned]``), whose
first two frequencies are compared with those of the model the bundled run-up builds; no
frequencies are typed in.
"""

from importlib.resources import files

import numpy as np
import pytest

from rotorlab.core.spec import read_toml
from rotorlab.rotor.dmsdm import DmsdmSpec, natural_frequencies_hz
from rotorlab.rotor.modal import undamped_modes
from rotorlab.rotor.runup.config import build_inputs, inputs_from_dict
from rotorlab.rotor.tuning import tune_to_fe

DATA = files("rotorlab.data")


@pytest.fixture(scope="module")
def tuning():
    from rotorlab.rotor.fe import build_fe_model
    from rotorlab.rotor.spec import RotorSpec

    fe = build_fe_model(RotorSpec.from_toml(str(DATA / "chapter3_rotor.toml"), section="rotor"))
    start = DmsdmSpec.from_toml(str(DATA / "chapter3_dmsdm.toml"), section="dmsdm")
    # small population: the 1 % frequency constraint is what matters here
    return start, tune_to_fe(start, fe, n_modes=2, seed=0, pop_size=24, n_gen=25)


def test_bundled_runup_model_is_the_tuned_dmsdm(tuning):
    start, res = tuning
    model, _, bearing, *_ = build_inputs(DATA / "chapter3_runup.toml")
    assert bearing is not None and "untuned" not in model.name
    # the same file's model with the linear bearing spring in place of the ball bearing
    cfg = read_toml(DATA / "chapter3_runup.toml")
    del cfg["bearing"], cfg["crack"]
    model, *_ = inputs_from_dict(cfg, DATA / "chapter3_runup.toml")
    f_run, _, _ = undamped_modes(model, 2, plane="v")
    f_tuned = natural_frequencies_hz(res.tuned_spec)[:2]
    f_untuned = natural_frequencies_hz(start)[:2]
    # both tunings satisfy |f / f_FE - 1| <= 1 % (the routine's constraint) -> within ~2 %
    np.testing.assert_allclose(f_run, f_tuned, rtol=0.021)
    # and far from the untuned chain (which puts mode 2 above the 60 Hz ramp)
    assert np.all(np.abs(f_run / f_untuned - 1) > 0.2)
    assert f_run[1] < 60.0 < f_untuned[1]
    assert "untuned" not in model.name


def test_tuned_spec_is_not_named_untuned(tuning):
    start, res = tuning
    assert "untuned" in start.name
    assert "untuned" not in res.tuned_spec.name and "tuned" in res.tuned_spec.name
