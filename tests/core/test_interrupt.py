"""Ctrl-C messages say what is kept, and only where something is (issue 16)."""

import pytest

from rotorlab.core.interrupt import Interrupted, interrupt_message, keeps_store


def _interrupt_in(store):
    with pytest.raises(BaseException) as info, keeps_store(store):
        raise KeyboardInterrupt
    return info.value


def test_no_store_means_nothing_was_written(tmp_path):
    exc = _interrupt_in(tmp_path / "missing")
    assert type(exc) is KeyboardInterrupt
    assert "nothing was written" in interrupt_message(exc)


def test_a_store_without_finished_batches_keeps_nothing(tmp_path):
    """Regression (issue 16 review): a sweep interrupted before its first batch claimed that
    'the finished points are kept'."""
    store = tmp_path / "store"
    (store / "batches").mkdir(parents=True)
    (store / "batches" / "batch-000001.nc.partial").write_bytes(b"")
    exc = _interrupt_in(store)
    assert isinstance(exc, Interrupted)
    assert "no points had finished" in interrupt_message(exc)


def test_finished_batches_are_named_with_how_to_resume(tmp_path):
    store = tmp_path / "store"
    (store / "batches").mkdir(parents=True)
    (store / "batches" / "batch-000001.nc").write_bytes(b"")
    msg = interrupt_message(_interrupt_in(store))
    assert "are kept in" in msg and "resume" in msg
