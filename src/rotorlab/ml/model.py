"""A saved, versioned chatter detector: train, predict on recorded signals, monitor in windows.

:class:`ChatterModel` is the features + gradient-boosting classifier of
:mod:`rotorlab.ml.evaluation` (two stages: stable vs chatter, then the chatter type) trained on
simulated records of one process (:mod:`rotorlab.ml.chatter_dataset`), together with what it
needs to be used honestly later:

- ``meta``: the model format, the rotorlab version that trained it, the process spec, the
  classes (:data:`rotorlab.ml.features.SIGNAL_CLASSES`), the features, and the *input settings*
  (sampling rate, window length, SNR of the training noise);
- :meth:`ChatterModel.save` writes one zip file (``meta.json`` + the scikit-learn estimator,
  pickled: load only model files you trust); :meth:`ChatterModel.load` refuses another format
  and says so for another rotorlab version (``allow_other_version`` turns that into a note);
- :meth:`ChatterModel.predict` classifies one record (its last ``window_s``); a record at
  another sampling rate is resampled to the model's rate and the note says so;
- :meth:`ChatterModel.monitor` slides the window over a record (hop ``hop_s``), raises the
  alarm after ``confirm`` consecutive chatter windows and reports the detection time and, with a
  known onset, the latency.

:func:`read_record` loads CSV, NPZ and WAV recordings of the two displacement channels.
"""

from __future__ import annotations

import json
import time
import zipfile
from pathlib import Path
from typing import Any

import numpy as np

from rotorlab.core.errors import ParameterError, SignalError, message

__all__ = ["ChatterModel", "read_record", "MODEL_FORMAT"]

#: Version of the saved-model layout.
MODEL_FORMAT = 1


def _version() -> str:
    from rotorlab import __version__

    return __version__


def read_record(path, *, fs_hz: float | None = None, speed_rpm: float | None = None) -> dict[str, Any]:
    """Read a two-channel displacement record.

    Formats
    -------
    ``.npz``
        Arrays ``x``, ``y`` and optionally scalars ``fs_hz``, ``speed_rpm``, ``onset_s``.
    ``.csv``
        Columns ``x`` and ``y`` (header names), optionally ``time_s`` (then ``fs_hz`` is
        1 / its mean step); ``#`` comment lines are skipped.
    ``.wav``
        Two channels (any scale: the features are scale-free); ``fs_hz`` is the file's rate.

    Parameters
    ----------
    path : path
        The file.
    fs_hz : float, optional
        Sampling rate (Hz) if the file has none (overrides nothing: a conflict is an error).
    speed_rpm : float, optional
        Spindle speed (rpm) if the file has none.

    Returns
    -------
    dict
        ``x``, ``y`` (arrays), ``fs_hz``, ``speed_rpm``, ``onset_s`` (or None), ``source``.
    """
    p = Path(path)
    if not p.is_file():
        raise ParameterError(message("The signal file", "an existing file", str(p), "check the path."))
    ext = p.suffix.lower()
    if ext not in (".npz", ".csv", ".wav"):
        raise ParameterError(message("The signal file type", "one of .csv, .npz, .wav", ext or "(none)",
                                     "convert the recording."))
    onset = None
    f_file = s_file = None
    try:
        if ext == ".npz":
            with np.load(p) as z:
                if "x" not in z or "y" not in z:
                    raise SignalError(message(f"The NPZ file {p.name}", "arrays 'x' and 'y'", sorted(z.files),
                                              "save with np.savez(path, x=x, y=y, fs_hz=fs, speed_rpm=n)."))
                x, y = np.asarray(z["x"], float), np.asarray(z["y"], float)
                f_file = float(z["fs_hz"]) if "fs_hz" in z else None
                s_file = float(z["speed_rpm"]) if "speed_rpm" in z else None
                onset = float(z["onset_s"]) if "onset_s" in z else None
        elif ext == ".csv":
            a = np.genfromtxt(p, delimiter=",", names=True, comments="#")
            names = a.dtype.names or ()
            if "x" not in names or "y" not in names:
                raise SignalError(message(f"The CSV file {p.name}", "a header with columns x and y (optional time_s)",
                                          list(names), "write a header line: time_s,x,y"))
            x, y = np.atleast_1d(a["x"]).astype(float), np.atleast_1d(a["y"]).astype(float)
            if "time_s" in names and x.size > 1:
                f_file = float(1.0 / np.mean(np.diff(np.atleast_1d(a["time_s"]))))
        elif ext == ".wav":
            from scipy.io import wavfile

            rate, d = wavfile.read(p)
            d = np.asarray(d, float)
            if d.ndim != 2 or d.shape[1] < 2:
                raise SignalError(message(f"The WAV file {p.name}", "two channels (x, y)",
                                          f"shape {d.shape}", "record both displacement channels."))
            x, y, f_file = d[:, 0], d[:, 1], float(rate)
    except SignalError:
        raise
    except (ValueError, OSError, zipfile.BadZipFile) as exc:
        raise SignalError(message(f"The signal file {p.name}", f"a readable {ext} file", str(exc).split("\n")[0],
                                  "check the file.")) from exc
    for name, given, inside, unit in (("fs_hz", fs_hz, f_file, "Hz"), ("speed_rpm", speed_rpm, s_file, "rpm")):
        if given is not None and inside is not None and abs(given - inside) > 1e-6 * abs(inside):
            raise ParameterError(message(f"The '{name}'", f"the file's value {inside:g} {unit}", given,
                                         f"omit --{name.replace('_', '-')} or fix the file."))
    fs = f_file if f_file is not None else fs_hz
    sp = s_file if s_file is not None else speed_rpm
    if fs is None:
        raise ParameterError(message(f"The sampling rate of {p.name}", "in the file or given", "missing",
                                     "pass --fs-hz (Hz) or add a time_s column / fs_hz array."))
    if sp is None:
        raise ParameterError(message(f"The spindle speed of {p.name}", "in the file or given", "missing",
                                     "pass --speed-rpm."))
    return {"x": x, "y": y, "fs_hz": float(fs), "speed_rpm": float(sp), "onset_s": onset, "source": str(p)}


class ChatterModel:
    """A trained chatter detector with its metadata (see the module docstring).

    Use :meth:`train` or :meth:`load`; ``meta`` holds the version, spec, classes and input settings.
    """

    def __init__(self, classifier, meta: dict):
        self.classifier = classifier
        self.meta = meta

    # -- training ----------------------------------------------------------------------------
    @classmethod
    def train(cls, spec=None, depths_m=None, speeds_rpm=None, *, fs_hz: float = 2000.0, window_s: float = 1.0,
              snr_db: float = 20.0, duration_s: float = 2.0, jitter: float = 0.0, n_jittered: int = 0,
              random_state: int = 0, workers: int = 2) -> ChatterModel:
        """Simulate a grid (and optionally jittered points) of ``spec`` and fit the detector.

        Parameters
        ----------
        spec : MillingSpec, optional
            The process (default: the chapter-9 case).
        depths_m, speeds_rpm : sequence of float, optional
            Grid (m, rpm); default the thesis's 12 x 20 grid.
        fs_hz, window_s, snr_db : float
            Input settings: measurement rate (Hz), analysed window (s), noise (dB).
        duration_s : float
            Simulated time per point (s), more than ``window_s`` + 0.2 s.
        jitter : float
            Structure jitter of the extra points (-).
        n_jittered : int
            Extra random points with jittered structure (robustness to model error).
        random_state : int
            Seeds.
        workers : int
            Threads.
        """
        from rotorlab.machining.spec import MillingSpec
        from rotorlab.ml.chatter_dataset import (
            THESIS_DEPTHS_M,
            THESIS_SPEEDS_RPM,
            grid_points,
            independent_points,
            simulate_dataset,
        )
        spec = MillingSpec() if spec is None else spec
        depths = THESIS_DEPTHS_M if depths_m is None else depths_m
        speeds = THESIS_SPEEDS_RPM if speeds_rpm is None else speeds_rpm
        pts = grid_points(depths, speeds, random_state)
        if n_jittered:
            pts += independent_points(int(n_jittered), spec=spec, jitter=jitter, random_state=random_state + 7919,
                                      speed_range_rpm=(min(speeds), max(speeds)),
                                      depth_range_m=(min(depths), max(depths)))
        t0 = time.perf_counter()
        ds = simulate_dataset(points=pts, spec=spec, duration_s=duration_s, window_s=window_s, snr_db=snr_db,
                              fs_hz=fs_hz, images=False, floquet=False, random_state=random_state, workers=workers)
        t_data = time.perf_counter() - t0
        m = cls.from_dataset(ds, spec, fs_hz=fs_hz, window_s=window_s, snr_db=snr_db, random_state=random_state)
        m.meta["training"].update({"n_jittered": int(n_jittered), "jitter": float(jitter), "data_wall_s": t_data})
        return m

    @classmethod
    def from_dataset(cls, ds, spec, *, fs_hz: float, window_s: float, snr_db: float,
                     random_state: int = 0) -> ChatterModel:
        """Fit the detector on a simulated data set (:func:`rotorlab.ml.chatter_dataset.simulate_dataset`)
        made with the given input settings (Hz, s, dB)."""
        from rotorlab.ml.evaluation import FeatureBoosting
        from rotorlab.ml.features import FEATURE_NAMES, SIGNAL_CLASSES

        speeds, depths = ds["speed_rpm"].values, ds["depth_m"].values
        X = np.asarray(ds["features"].values, float)
        y = np.asarray(ds["label"].values, int)
        if y.size < 20:
            raise ParameterError(message("The training set", "at least 20 simulated points (the boosting's "
                                         "leaves hold 5 or more)", y.size, "give more depths or speeds (the thesis "
                                         "grid is 12 x 20)."))
        if np.unique(y > 0).size < 2:
            raise ParameterError(message("The training grid", "stable and chattering points",
                                         f"only {'chatter' if y[0] else 'stable'} points",
                                         "widen the depth range (include depths above the lobes)."))
        c0 = time.process_time()
        clf = FeatureBoosting(random_state).fit(X, y)
        fit_cpu = time.process_time() - c0
        meta = {"format": MODEL_FORMAT, "rotorlab_version": _version(), "kind": "features+gradient_boosting",
                "classes": list(SIGNAL_CLASSES), "features": list(FEATURE_NAMES), "spec": spec.to_dict(),
                "input": {"fs_hz": float(fs_hz), "window_s": float(window_s), "snr_db": float(snr_db),
                          "channels": ["x (feed)", "y (normal)"], "n_teeth": int(spec.n_teeth)},
                "training": {"n_points": int(y.size), "class_counts": np.bincount(y, minlength=3).tolist(),
                             "speed_range_rpm": [float(min(speeds)), float(max(speeds))],
                             "depth_range_m": [float(min(depths)), float(max(depths))],
                             "fit_cpu_s": fit_cpu, "random_state": int(random_state)}}
        return cls(clf, meta)

    # -- persistence -------------------------------------------------------------------------
    def save(self, path) -> Path:
        """Write the model as one zip file (``meta.json`` + ``model.pkl``); returns the path."""
        import pickle

        p = Path(path)
        with zipfile.ZipFile(p, "w", compression=zipfile.ZIP_DEFLATED) as z:
            z.writestr("meta.json", json.dumps(self.meta, indent=1))
            z.writestr("model.pkl", pickle.dumps(self.classifier, protocol=4))
        return p

    @classmethod
    def load(cls, path, *, allow_other_version: bool = False) -> ChatterModel:
        """Read a saved model; another format or rotorlab version is refused with the reason.

        With ``allow_other_version`` a version mismatch is accepted and recorded in
        ``meta["notes"]`` (the features or classes may have changed: check the results).
        """
        import pickle

        p = Path(path)
        if not p.is_file():
            raise ParameterError(message("The model file", "an existing file", str(p),
                                         "train one: rotorlab chatter train --model model.zip"))
        try:
            with zipfile.ZipFile(p) as z:
                meta = json.loads(z.read("meta.json"))
                payload = z.read("model.pkl")
        except (zipfile.BadZipFile, KeyError, json.JSONDecodeError) as exc:
            raise ParameterError(message("The model file", "a rotorlab chatter model (zip with meta.json)",
                                         f"{p.name}: {exc}", "train one with rotorlab chatter train.")) from exc
        if meta.get("format") != MODEL_FORMAT:
            raise ParameterError(message("The model file format", f"{MODEL_FORMAT}", meta.get("format"),
                                         "retrain the model with this rotorlab."))
        notes = []
        if meta.get("rotorlab_version") != _version():
            txt = (f"the model was trained with rotorlab {meta.get('rotorlab_version')}, this is rotorlab "
                   f"{_version()}")
            if not allow_other_version:
                raise ParameterError(message("The model's rotorlab version", _version(), meta.get("rotorlab_version"),
                                             f"{txt}: retrain it (rotorlab chatter train) or pass "
                                             "--allow-other-version to use it anyway."))
            notes.append(txt)
        from rotorlab.ml.features import FEATURE_NAMES, SIGNAL_CLASSES

        if meta.get("features") != list(FEATURE_NAMES) or meta.get("classes") != list(SIGNAL_CLASSES):
            raise ParameterError(message("The model's features and classes", f"{list(FEATURE_NAMES)} / "
                                         f"{list(SIGNAL_CLASSES)}", (meta.get("features"), meta.get("classes")),
                                         "retrain the model with this rotorlab."))
        m = cls(pickle.loads(payload), dict(meta, notes=notes))  # noqa: S301 - own format, documented
        return m

    # -- use -------------------------------------------------------------------------------------
    def _prepare(self, x, y, fs_hz, speed_rpm):
        """Resample to the model's rate if needed; returns (x, y, notes)."""
        from rotorlab.ml.features import check_record

        fs_m = float(self.meta["input"]["fs_hz"])
        x, y, _ = check_record(x, y, fs_hz, speed_rpm, int(self.meta["input"]["n_teeth"]), "The signal")
        notes = list(self.meta.get("notes", []))
        lo, hi = self.meta.get("training", {}).get("speed_range_rpm", (speed_rpm, speed_rpm))
        if not lo <= speed_rpm <= hi:
            notes.append(f"spindle speed {speed_rpm:g} rpm is outside the training range {lo:.0f}-{hi:.0f} rpm: "
                         "the classification is an extrapolation")
        if abs(fs_hz - fs_m) > 1e-9 * fs_m:
            from fractions import Fraction

            from scipy.signal import resample_poly

            fr = Fraction(fs_m / fs_hz).limit_denominator(1000)
            x = resample_poly(x, fr.numerator, fr.denominator)
            y = resample_poly(y, fr.numerator, fr.denominator)
            notes.append(f"signal at {fs_hz:g} Hz resampled to the model's {fs_m:g} Hz")
        return x, y, notes

    def _window_n(self, fs):
        return int(round(float(self.meta["input"]["window_s"]) * fs))

    def _check_length(self, n, fs):
        w = float(self.meta["input"]["window_s"])
        if n < self._window_n(fs):
            raise SignalError(message("The signal", f"at least one window of the model ({w:g} s = "
                                      f"{self._window_n(fs)} samples at {fs:g} Hz)", f"{n / fs:.3g} s ({n} samples)",
                                      "record longer, or train a model with a shorter window_s."))

    def _classify(self, xw, yw, fs, speed_rpm):
        from rotorlab.ml.features import chatter_features, feature_vector

        f = chatter_features(xw, yw, fs, speed_rpm, int(self.meta["input"]["n_teeth"]))
        proba = self.classifier.predict_proba(feature_vector(f)[None])[0]
        return int(np.argmax(proba)), proba, f

    def predict(self, x, y, fs_hz: float, speed_rpm: float) -> dict[str, Any]:
        """Classify the last window of a record.

        Returns
        -------
        dict
            ``label`` (class name), ``chatter`` (bool), ``probabilities`` (per class),
            ``features``, ``window_s``, ``notes``.
        """
        x, y, notes = self._prepare(x, y, fs_hz, speed_rpm)
        fs = float(self.meta["input"]["fs_hz"])
        self._check_length(x.size, fs)
        n = self._window_n(fs)
        k, proba, f = self._classify(x[-n:], y[-n:], fs, speed_rpm)
        cl = self.meta["classes"]
        return {"label": cl[k], "chatter": k > 0, "probabilities": dict(zip(cl, proba.tolist(), strict=True)),
                "features": f, "window_s": float(self.meta["input"]["window_s"]), "notes": notes}

    def monitor(self, x, y, fs_hz: float, speed_rpm: float, *, hop_s: float = 0.1, confirm: int | None = None,
                onset_s: float | None = None, start_s: float = 0.0) -> dict[str, Any]:
        """Classify sliding windows; the alarm is the end of the first ``confirm`` chatter windows in a row.

        Any change of the cut (a depth step, the entry into the material) leaves a decaying
        non-synchronous transient that reads as chatter in every window containing it, i.e. for
        one window length after the change. The default ``confirm`` therefore spans one window
        plus one hop, so that only chatter that persists after the change raises the alarm
        (measured: a depth step into a stable cut alarms at 0.2-0.3 s with ``confirm=2``, and
        never with the default; the latency into chatter is then about ``window_s + hop_s``).

        Parameters
        ----------
        x, y : array_like
            The record (any common unit).
        fs_hz : float
            Its sampling rate (Hz).
        speed_rpm : float
            Spindle speed (rpm).
        hop_s : float
            Window step (s).
        confirm : int, optional
            Consecutive chatter windows needed for the alarm (default: ``ceil(window_s / hop_s) + 1``).
        onset_s : float, optional
            Known chatter onset (s from the record start): the latency is ``alarm - onset``.
        start_s : float
            Warm-up: windows ending before ``start_s`` (s) are classified but cannot raise the
            alarm (the entry of the tool into the cut is a decaying transient).

        Returns
        -------
        dict
            ``windows`` (end time s, class, P(chatter)), ``alarm_s`` (or None), ``latency_s``
            (or None; negative: the alarm came before the onset), ``false_alarm`` (alarm before
            ``onset_s``), ``label_at_alarm``, ``notes``, ``compute_s_per_window`` (s, measured).
        """
        if confirm is None and np.isfinite(hop_s) and hop_s > 0:
            confirm = int(np.ceil(float(self.meta["input"]["window_s"]) / hop_s - 1e-9)) + 1
        if not (np.isfinite(hop_s) and hop_s > 0) or confirm is None or int(confirm) != confirm or confirm < 1:
            raise ParameterError(message("The monitor settings", "hop_s > 0 (s) and confirm >= 1",
                                         (hop_s, confirm), "use hop_s = 0.1, confirm = 2."))
        x, y, notes = self._prepare(x, y, fs_hz, speed_rpm)
        fs = float(self.meta["input"]["fs_hz"])
        self._check_length(x.size, fs)
        n = self._window_n(fs)
        hop = max(int(round(hop_s * fs)), 1)
        cl = self.meta["classes"]
        wins, run, alarm, lab_alarm = [], 0, None, None
        c0 = time.perf_counter()
        for end in range(n, x.size + 1, hop):
            k, proba, _ = self._classify(x[end - n:end], y[end - n:end], fs, speed_rpm)
            t_end = end / fs
            wins.append({"end_s": t_end, "label": cl[k], "p_chatter": float(1 - proba[0])})
            run = run + 1 if (k > 0 and t_end >= start_s) else 0
            if alarm is None and run >= confirm:
                alarm, lab_alarm = t_end, cl[k]
        per = (time.perf_counter() - c0) / max(len(wins), 1)
        lat = None if (alarm is None or onset_s is None) else alarm - float(onset_s)
        return {"windows": wins, "alarm_s": alarm, "latency_s": lat, "false_alarm": lat is not None and lat < 0,
                "label_at_alarm": lab_alarm,
                "onset_s": onset_s, "window_s": n / fs, "hop_s": hop / fs, "confirm": int(confirm),
                "notes": notes, "compute_s_per_window": per}
