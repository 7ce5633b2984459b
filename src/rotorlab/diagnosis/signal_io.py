"""Read and check recorded run-ups (CSV, NPZ, WAV) for crack diagnosis.

A :class:`Recording` holds uniformly sampled time (s), spin speed (Hz) and displacement
channels (m). Readers take the column names as options, so measured data with any layout can
be read; the speed may come from a speed column (Hz, rpm or rad/s) or from a tachometer pulse
channel (pulses -> speed). Every bad input raises one :class:`~rotorlab.core.errors.SignalError`
naming what is wrong: NaN/inf samples, non-monotonic or non-uniform time, mismatched channel
lengths, a record that is too short.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from rotorlab.core.errors import SignalError, message

__all__ = ["Recording", "read_recording", "write_recording", "tacho_to_speed", "SPEED_UNITS"]

#: Factor to Hz of the accepted speed units.
SPEED_UNITS = {"hz": 1.0, "rpm": 1.0 / 60.0, "rad/s": 1.0 / (2 * np.pi)}
#: Shortest record accepted (s).
MIN_DURATION_S = 2.0


@dataclass(frozen=True)
class Recording:
    """A recorded run-up.

    Attributes
    ----------
    time_s : ndarray of shape (n,)
        Sample times (s), increasing, uniform.
    speed_hz : ndarray of shape (n,)
        Spin speed (Hz).
    channels : dict of str -> ndarray of shape (n,)
        Displacement channels (m).
    source : str
        Where it came from.
    """

    time_s: np.ndarray
    speed_hz: np.ndarray
    channels: dict
    source: str = ""
    meta: dict = field(default_factory=dict)

    def __post_init__(self):
        t = _finite("time", self.time_s)
        n = t.size
        if n < 2:
            raise SignalError(message("The time channel", "at least 2 samples", n,
                                      "check the file."))
        sp = _finite("speed", self.speed_hz)
        chans = {k: _finite(k, v) for k, v in self.channels.items()}
        if not chans:
            raise SignalError(message("The recording", "at least one displacement channel",
                                      "none", "name the channels, e.g. --channels disk1.v."))
        lens = {"time": n, "speed": sp.size} | {k: v.size for k, v in chans.items()}
        if len(set(lens.values())) != 1:
            raise SignalError(message("The channel lengths", "all equal", lens,
                                      "export all channels over the same samples."))
        dt = np.diff(t)
        if np.any(dt <= 0):
            i = int(np.argmax(dt <= 0))
            raise SignalError(message("The time channel", "strictly increasing",
                                      f"t[{i + 1}] = {t[i + 1]:g} s after t[{i}] = {t[i]:g} s",
                                      "sort the samples or remove duplicated rows."))
        med = float(np.median(dt))
        if np.max(np.abs(dt - med)) > 0.01 * med:
            raise SignalError(message("The sampling", "uniform (time steps within 1 %)",
                                      f"steps from {dt.min():g} to {dt.max():g} s",
                                      "resample the record to a constant rate first."))
        if t[-1] - t[0] < MIN_DURATION_S:
            raise SignalError(message("The record", f"at least {MIN_DURATION_S:g} s long",
                                      f"{t[-1] - t[0]:.3g} s", "record the whole run-up."))
        object.__setattr__(self, "time_s", t)
        object.__setattr__(self, "speed_hz", sp)
        object.__setattr__(self, "channels", chans)

    @property
    def sample_rate_hz(self) -> float:
        """Sample rate (Hz)."""
        return float(1.0 / np.median(np.diff(self.time_s)))

    def check_rate(self, fmax_hz: float) -> None:
        """Raise SignalError if the sample rate does not resolve ``fmax_hz`` (2.5 x margin)."""
        if self.sample_rate_hz < 2.5 * fmax_hz:
            raise SignalError(message("The sample rate", f"at least {2.5 * fmax_hz:.0f} Hz to "
                                      f"resolve {fmax_hz:.0f} Hz", f"{self.sample_rate_hz:.1f} Hz",
                                      "record faster (the analysis needs 3X of the criticals)."))

    def channel(self, name: str) -> np.ndarray:
        """One displacement channel (m)."""
        if name not in self.channels:
            raise SignalError(message("The channel", f"one of {sorted(self.channels)}", name,
                                      "pick a recorded channel with --channel."))
        return self.channels[name]


def _finite(name, x) -> np.ndarray:
    try:
        a = np.asarray(x, dtype=float).ravel()
    except (TypeError, ValueError) as exc:
        raise SignalError(message(f"The '{name}' channel", "numbers", str(exc)[:60],
                                  "check the file's columns.")) from exc
    bad = ~np.isfinite(a)
    if bad.any():
        i = int(np.argmax(bad))
        raise SignalError(message(f"The '{name}' channel", "finite samples",
                                  f"{int(bad.sum())} NaN/inf samples (first at index {i})",
                                  "remove or interpolate the bad samples."))
    return a


def tacho_to_speed(time_s, pulses, pulses_per_rev: int = 1, *, level: float | None = None):
    """Spin speed (Hz) from a tachometer pulse channel (rising edges through ``level``).

    Parameters
    ----------
    time_s : array_like of shape (n,)
        Sample times (s).
    pulses : array_like of shape (n,)
        Tachometer voltage (any unit).
    pulses_per_rev : int
        Pulses per revolution (-).
    level : float, optional
        Trigger level (default midway between the minimum and maximum).

    Returns
    -------
    ndarray of shape (n,)
        Speed (Hz), interpolated between the edges (held constant before the second edge).

    Examples
    --------
    >>> t = np.arange(0, 4, 1e-4)
    >>> phase = 2 * np.pi * (5 * t + t**2)      # speed 5 + 2 t Hz
    >>> sp = tacho_to_speed(t, np.cos(phase) > 0.99)
    >>> round(float(sp[20000]), 1)
    9.0
    """
    t = np.asarray(time_s, float)
    p = np.asarray(pulses, float)
    lv = 0.5 * (p.min() + p.max()) if level is None else level
    up = np.nonzero((p[:-1] < lv) & (p[1:] >= lv))[0]
    if up.size < 3:
        raise SignalError(message("The tachometer channel", "at least 3 pulses",
                                  f"{up.size} rising edges", "check the channel and the level."))
    te = t[up] + (lv - p[up]) / (p[up + 1] - p[up]) * (t[up + 1] - t[up])
    sp = 1.0 / (np.diff(te) * pulses_per_rev)
    tm = 0.5 * (te[1:] + te[:-1])
    return np.interp(t, tm, sp)


def _speed_from(table: dict, speed_col, speed_unit, tacho_col, ppr, t):
    if tacho_col is not None:
        if tacho_col not in table:
            raise SignalError(message("The tachometer column", f"one of {sorted(table)}",
                                      tacho_col, "give --tacho NAME."))
        return tacho_to_speed(t, _finite(tacho_col, table[tacho_col]), ppr)
    if speed_col not in table:
        raise SignalError(message("The speed column", f"one of {sorted(table)}", speed_col,
                                  "give --speed NAME or --tacho NAME."))
    unit = speed_unit.lower()
    if unit not in SPEED_UNITS:
        raise SignalError(message("The speed unit", f"one of {sorted(SPEED_UNITS)}", speed_unit,
                                  "give --speed-unit rpm."))
    return _finite(speed_col, table[speed_col]) * SPEED_UNITS[unit]


def _read_table(path: Path) -> dict:
    suf = path.suffix.lower()
    if suf == ".csv":
        return _read_csv(path)
    if suf == ".npz":
        return _read_npz(path)
    raise SignalError(message("The recording file type", ".csv, .npz or .wav", suf,
                              "convert the record."))


def _read_csv(path: Path) -> dict:
    """CSV with a header row of column names and rows of numbers."""
    import warnings

    try:
        text = path.read_bytes().decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise SignalError(message(f"The CSV file {path.name}", "UTF-8 text (a header row, then "
                                  "rows of numbers)", f"a non-text byte at offset {exc.start}",
                                  "export the record as CSV text, or give the .npz/.wav file "
                                  "with its own extension.")) from None
    lines = [ln for ln in text.splitlines() if ln.strip()]
    if not lines:
        raise SignalError(message(f"The CSV file {path.name}", "a header row and rows of numbers",
                                  "an empty file", "export the record again (time_s,speed_hz,"
                                  "<channels> header)."))
    names = [h.strip() for h in lines[0].split(",")]
    if len(lines) < 2:
        raise SignalError(message(f"The CSV file {path.name}", "rows of numbers below the header",
                                  f"only the header {names}", "export the samples too."))
    if any(not n for n in names) or len(set(names)) != len(names):
        raise SignalError(message(f"The CSV file {path.name}", "a header of distinct, non-empty "
                                  "column names", names, "name every column once, e.g. "
                                  "time_s,speed_hz,disk1.v."))
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            data = np.genfromtxt(lines[1:], delimiter=",", dtype=float, invalid_raise=True)
    except ValueError as exc:
        raise SignalError(message(f"The CSV file {path.name}", "rows of numbers with the "
                                  "same number of columns as the header", str(exc)[:80],
                                  "fix the rows or export again.")) from exc
    data = np.atleast_2d(data)
    if len(names) == 1 and data.shape[0] == 1:
        data = data.T
    if data.shape[1] != len(names):
        raise SignalError(message(f"The CSV file {path.name}", f"{len(names)} columns (as the "
                                  "header)", data.shape[1], "check the header and the delimiter "
                                  "(a comma)."))
    if np.isnan(data).any():
        r, c = (int(v) for v in np.argwhere(np.isnan(data))[0])
        cells = lines[r + 1].split(",")
        cell = cells[c].strip() if c < len(cells) else ""
        got = (f"a NaN sample in row {r + 2}, column '{names[c]}'" if cell.lower() == "nan" else
               f"{'an empty cell' if not cell else repr(cell)} in row {r + 2}, column '{names[c]}'")
        raise SignalError(message(f"The CSV file {path.name}", "numbers in every cell", got,
                                  "fix or remove that row (NaN samples are not accepted)."))
    return {n: data[:, i] for i, n in enumerate(names)}


def _read_npz(path: Path) -> dict:
    """NPZ of named 1-D numeric arrays."""
    import zipfile

    try:
        with np.load(path, allow_pickle=False) as z:
            table = {k: np.asarray(z[k]) for k in z.files}
    except (ValueError, OSError, EOFError, zipfile.BadZipFile) as exc:
        raise SignalError(message(f"The NPZ file {path.name}", "a NumPy .npz archive of named "
                                  "numeric arrays", f"{type(exc).__name__}: {str(exc)[:60]}",
                                  "write it with numpy.savez(path, time_s=..., speed_hz=..., "
                                  "disk1_v=...) or rotorlab's write_recording.")) from None
    if not table:
        raise SignalError(message(f"The NPZ file {path.name}", "named arrays (time, speed, "
                                  "channels)", "an empty archive", "save the arrays into it."))
    for k, v in table.items():
        if v.dtype.kind not in "biuf" or v.ndim != 1:
            raise SignalError(message(f"The NPZ array '{k}' in {path.name}", "a 1-D numeric array",
                                      f"dtype {v.dtype}, shape {v.shape}", "save one 1-D float "
                                      "array per channel."))
    return {k: v.astype(float) for k, v in table.items()}


def read_recording(path, *, time_col: str = "time_s", speed_col: str = "speed_hz",
                   speed_unit: str = "Hz", tacho_col: str | None = None,
                   pulses_per_rev: int = 1, channels=None, wav_scale: float = 1e-6,
                   wav_columns=None) -> Recording:
    """Read a run-up record from CSV (header row), NPZ (named arrays) or WAV.

    Parameters
    ----------
    path : path
        The file.
    time_col, speed_col : str
        Names of the time (s) and speed columns (CSV/NPZ). WAV files have no time column
        (the header's sample rate is used).
    speed_unit : {"Hz", "rpm", "rad/s"}
        Unit of the speed column.
    tacho_col : str, optional
        Tachometer pulse column instead of a speed column.
    pulses_per_rev : int
        Tachometer pulses per revolution (-).
    channels : sequence of str, optional
        Displacement columns (m); default every other column.
    wav_scale : float
        Factor from WAV sample units to metres (displacement channels) (m per unit); default
        1e-6 (samples in micrometres, as :func:`write_recording` stores them).
    wav_columns : sequence of str, optional
        Names of the WAV channels in order, e.g. ``["speed_hz", "disk1.v"]`` (default
        ``["speed_hz", "ch1", "ch2", ...]``); the speed column is not scaled.

    Returns
    -------
    Recording

    Raises
    ------
    SignalError
        Missing or unreadable file/columns, NaN/inf, non-monotonic time, mismatched lengths,
        too short a record.
    """
    path = Path(path)
    if isinstance(pulses_per_rev, bool) or not isinstance(pulses_per_rev, (int, np.integer)) \
            or pulses_per_rev < 1:
        raise SignalError(message("The tachometer pulses per revolution", "an integer >= 1",
                                  pulses_per_rev, "give --ppr 1 (one pulse per revolution)."))
    if not (np.isfinite(wav_scale) and wav_scale > 0):
        raise SignalError(message("The WAV scale factor", "a finite number > 0 (m per unit)",
                                  wav_scale, "give --wav-scale 1e-6 (samples in micrometres)."))
    if not path.is_file():
        raise SignalError(message("The recording", "an existing file",
                                  f"{path} ({'a directory' if path.is_dir() else 'no such file'})",
                                  "check the path (a .csv, .npz or .wav file)."))
    if path.suffix.lower() == ".wav":
        import scipy.io.wavfile as wav

        try:
            fs, data = wav.read(path)
        except (ValueError, OSError, EOFError, UnboundLocalError) as exc:  # scipy, truncated file
            why = str(exc)[:80] if isinstance(exc, (ValueError, OSError)) else "a truncated file"
            raise SignalError(message(f"The WAV file {path.name}", "a readable WAV", why,
                                      "export it again (PCM or float WAV).")) from None
        data = np.asarray(data, float).reshape(len(data), -1)
        names = list(wav_columns) if wav_columns else \
            ["speed_hz"] + [f"ch{i}" for i in range(1, data.shape[1])]
        if len(names) != data.shape[1]:
            raise SignalError(message(f"The WAV file {path.name}", f"{len(names)} channels "
                                      "(as named by wav_columns)", data.shape[1],
                                      "name every channel."))
        table = {n: data[:, i] for i, n in enumerate(names)}
        t = np.arange(data.shape[0]) / float(fs)
        for n in names:
            if n not in (speed_col, tacho_col):
                table[n] = table[n] * wav_scale
    else:
        table = _read_table(path)
        if time_col not in table:
            raise SignalError(message("The time column", f"one of {sorted(table)}", time_col,
                                      "give --time NAME."))
        t = _finite(time_col, table[time_col])
    reserved = {time_col, speed_col, tacho_col}
    names = list(channels) if channels else [k for k in table if k not in reserved]
    missing = [c for c in names if c not in table]
    if missing:
        raise SignalError(message("The displacement channels", f"among {sorted(table)}", missing,
                                  "give --channels with existing column names."))
    chans = {c: table[c] for c in names}
    for c, v in chans.items():
        if np.size(v) != np.size(t):
            raise SignalError(message("The channel lengths", "all equal",
                                      {"time": int(np.size(t)), c: int(np.size(v))},
                                      "export all channels over the same samples."))
    _finite("time", t)
    if np.size(t) > 1 and np.any(np.diff(t) <= 0):
        Recording(t, np.zeros_like(t), {"x": np.zeros_like(t)})  # raises the time message
    sp = _speed_from(table, speed_col, speed_unit, tacho_col, pulses_per_rev, t)
    return Recording(t, sp, chans, str(path))


def write_recording(path, rec: Recording, *, wav_scale: float = 1e-6) -> Path:
    """Write a recording as CSV, NPZ or WAV (float32; displacements divided by ``wav_scale``)."""
    path = Path(path)
    suf = path.suffix.lower()
    cols = {"time_s": rec.time_s, "speed_hz": rec.speed_hz, **rec.channels}
    if suf == ".csv":
        arr = np.column_stack(list(cols.values()))
        np.savetxt(path, arr, delimiter=",", header=",".join(cols), comments="", fmt="%.9g")
    elif suf == ".npz":
        np.savez_compressed(path, **{k: np.asarray(v, np.float32 if k != "time_s" else float)
                                     for k, v in cols.items()})
    elif suf == ".wav":
        import scipy.io.wavfile as wav

        data = np.column_stack([rec.speed_hz] + [v / wav_scale for v in rec.channels.values()])
        wav.write(path, int(round(rec.sample_rate_hz)), data.astype(np.float32))
    else:
        raise SignalError(message("The output file type", ".csv, .npz or .wav", suf,
                                  "choose one of them."))
    return path
