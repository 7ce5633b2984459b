"""Saved chatter detector (rotorlab.ml.model): round trip, resampling, monitor timing, records.

References: the model's own predictions before saving (a save/load round trip must reproduce
them exactly); synthetic records whose chatter onset is known by construction (a tooth-periodic
forced motion plus a 146 Hz tone switched on at t0): the alarm must come after t0 and within
one window plus the confirmation time; the file formats written here with numpy/scipy.
"""

import numpy as np
import pytest

from rotorlab.core.errors import ParameterError, SignalError

pytest.importorskip("sklearn")
from rotorlab.ml.model import ChatterModel, read_record  # noqa: E402

FS, RPM = 2000.0, 2225.0


@pytest.fixture(scope="module")
def model():
    return ChatterModel.train(None, [0.1e-3, 0.2e-3, 2e-3, 4e-3], [1800.0, 2000.0, 2225.0, 2400.0, 2600.0], workers=2)


def _synthetic(t0, dur=4.0, seed=0):
    t = np.arange(0, dur, 1 / FS)
    f0 = RPM / 60
    x = np.cos(2 * np.pi * f0 * t) + 0.4 * np.cos(2 * np.pi * 4 * f0 * t + 1.0)
    y = np.sin(2 * np.pi * f0 * t)
    tone = 0.8 * np.cos(2 * np.pi * 146.0 * t) * (t >= t0)
    rng = np.random.default_rng(seed)
    return x + tone + rng.normal(0, 0.05, t.size), y + 0.7 * tone + rng.normal(0, 0.05, t.size)


def test_round_trip_and_meta(model, tmp_path):
    x, y = _synthetic(1.0)
    before = model.predict(x, y, FS, RPM)
    m2 = ChatterModel.load(model.save(tmp_path / "m.zip"))
    after = m2.predict(x, y, FS, RPM)
    assert after["probabilities"] == before["probabilities"] and after["chatter"]
    assert m2.meta["input"] == model.meta["input"] and m2.meta["classes"][0] == "stable"


def test_other_rate_is_resampled_with_a_note(model):
    x, y = _synthetic(0.5)
    t = np.arange(x.size) / FS
    t5 = np.arange(0, t[-1], 1 / 5000.0)
    p = model.predict(np.interp(t5, t, x), np.interp(t5, t, y), 5000.0, RPM)
    assert p["chatter"] and any("resampled" in n for n in p["notes"])


def test_monitor_alarm_after_the_onset(model):
    x, y = _synthetic(2.0)
    r = model.monitor(x, y, FS, RPM, hop_s=0.1, confirm=2, onset_s=2.0)
    assert r["alarm_s"] is not None and 2.0 < r["alarm_s"] <= 2.0 + 1.0 + 0.2 + 1e-9
    assert r["latency_s"] == pytest.approx(r["alarm_s"] - 2.0)
    assert all(w["label"] == "stable" for w in r["windows"] if w["end_s"] <= 2.0)


def test_records_and_errors(model, tmp_path):
    x, y = _synthetic(10.0, dur=1.5)
    np.savez(tmp_path / "a.npz", x=x, y=y, fs_hz=FS, speed_rpm=RPM)
    r = read_record(tmp_path / "a.npz")
    assert r["fs_hz"] == FS and r["speed_rpm"] == RPM and np.array_equal(r["x"], x)
    with pytest.raises(ParameterError, match="file's value"):
        read_record(tmp_path / "a.npz", fs_hz=1000.0)
    with pytest.raises(SignalError, match="at least one window"):
        model.predict(x[:1500], y[:1500], FS, RPM)
    with pytest.raises(ParameterError, match="monitor settings"):
        model.monitor(x, y, FS, RPM, hop_s=0.0)
