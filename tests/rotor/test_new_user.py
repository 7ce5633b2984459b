"""What a new user meets first (issue 16): a short model repr, and the modal study saying what
it does not use (unbalances) and what it assumes (zero default shaft damping)."""

from importlib.resources import files

from rotorlab.cli.modal import study_notes
from rotorlab.core.spec import read_toml
from rotorlab.rotor.fe import build_fe_model
from rotorlab.rotor.spec import RotorSpec


def _rotor(**changes):
    data = read_toml(str(files("rotorlab.data").joinpath("chapter3_rotor.toml")))["rotor"]
    data.update(changes)
    return RotorSpec.from_dict(data)


def test_model_repr_is_one_short_line():
    model = build_fe_model(_rotor())
    text = repr(model)
    assert "\n" not in text and len(text) < 200, text
    assert str(model) == text
    assert f"n_dof={model.n_dof}" in text and "disk1" in text and "1 unbalance" in text


def test_modal_notes_name_ignored_unbalances_and_zero_shaft_damping():
    notes = study_notes(_rotor())  # bundled rotor: one unbalance, Rayleigh damping given
    assert len(notes) == 1 and "[[rotor.unbalances]]" in notes[0] and "disk2" in notes[0]
    undamped = study_notes(_rotor(alpha=0.0, beta=0.0, unbalances=[]))
    assert len(undamped) == 1 and "shaft damping is zero" in undamped[0]
    assert study_notes(_rotor(unbalances=[])) == []


def test_rotor_spec_docstring_mentions_the_zero_default_damping():
    assert RotorSpec.model_fields["alpha"].default == 0.0
    assert "undamped unless alpha or beta" in " ".join(RotorSpec.__doc__.split())
