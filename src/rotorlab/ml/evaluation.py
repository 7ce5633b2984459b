"""Honest evaluation of chatter classifiers: blocked folds, an independent set, baselines, CIs.

A random split of a regular speed x depth grid measures interpolation (a nearest-neighbour
classifier on the grid coordinates alone scores as well as a CNN). Here:

- **speed-blocked folds**: the grid speeds are cut into ``n_blocks`` contiguous bands and each
  band is held out in turn (a classifier never sees the test speeds, nor their tooth-passing
  frequency); **depth-blocked folds** likewise over depths;
- an **independent test set** (:func:`rotorlab.ml.chatter_dataset.independent_points`): other
  seeds, random speeds and depths, and each point with its own structure (natural frequency,
  damping and both cutting coefficients jittered +-5 %), scored by classifiers trained on the
  whole grid;
- a sanity check, **1-nearest neighbour on the grid coordinates alone** (no signal): it scores well
  on a random split of a regular grid (interpolation) and must fall on blocked folds;
- the classifiers side by side: a **one-feature threshold** (log once-per-revolution spread, the
  baseline of the issue; and the log coherent non-synchronous residual), **features + gradient
  boosting** (scikit-learn ``HistGradientBoostingClassifier`` on
  :data:`rotorlab.ml.features.FEATURE_NAMES`) and the **CNN** on tool-locus images
  (:class:`rotorlab.ml.cnn.ChatterCNN`, optional torch);
- every accuracy and recall with its **Wilson score interval** (95 %; Wilson 1927), confusion
  matrices for stable-vs-chatter and for the three signal classes.

The labels are the classes the clean simulated signals show (:func:`rotorlab.ml.features.
signal_class`); the Floquet type is reported next to them (their agreement is a number of the
result). Training time is CPU time (``time.process_time``) of the fit.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from rotorlab.core.errors import ParameterError, message
from rotorlab.core.result import Result, jsonable

__all__ = ["wilson_interval", "blocked_folds", "ThresholdClassifier", "FeatureBoosting", "evaluate",
           "score_on", "EvaluationResult", "CLASSIFIERS"]

#: Classifier keys of :func:`evaluate` and their descriptions.
CLASSIFIERS = {
    "knn_coordinates": "1-nearest neighbour on (speed, depth) alone, no signal (interpolation check)",
    "threshold_spread": "one-feature threshold: log once-per-revolution spread",
    "threshold_coherent": "one-feature threshold: log coherent non-synchronous residual",
    "boosting": "features + gradient boosting (HistGradientBoostingClassifier)",
    "cnn_locus": "CNN on tool-locus images (ChatterCNN)",
    "cnn_stft": "CNN on STFT images (ChatterCNN)",
}


def wilson_interval(k: int, n: int, z: float = 1.96) -> tuple[float, float]:
    """Wilson score interval of a proportion ``k / n`` (z = 1.96: 95 %).

    Examples
    --------
    >>> [round(v, 3) for v in wilson_interval(95, 100)]
    [0.888, 0.978]
    """
    if n <= 0:
        return float("nan"), float("nan")
    p = k / n
    den = 1 + z * z / n
    c = (p + z * z / (2 * n)) / den
    h = z * np.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / den
    return float(max(0.0, c - h)), float(min(1.0, c + h))


def blocked_folds(values, n_blocks: int) -> np.ndarray:
    """Fold index per sample: the distinct ``values`` cut into ``n_blocks`` contiguous bands.

    Examples
    --------
    >>> blocked_folds([1, 2, 3, 4, 1, 2, 3, 4], 2).tolist()
    [0, 0, 1, 1, 0, 0, 1, 1]
    """
    v = np.asarray(values, float)
    u = np.unique(v)
    if not 2 <= int(n_blocks) <= u.size:
        raise ParameterError(message("The 'n_blocks'", f"between 2 and the {u.size} distinct values",
                                     n_blocks, "use 4 or 5."))
    band = np.floor(np.arange(u.size) * int(n_blocks) / u.size).astype(int)
    return band[np.searchsorted(u, v)]


class ThresholdClassifier:
    """Stable-vs-chatter by one feature: chatter when ``feature > threshold_``.

    ``fit`` places the threshold midway between the two training samples that bound the
    best-accuracy cut (ties: the middle one).
    """

    def __init__(self, feature: int = 0):
        self.feature = feature

    def fit(self, X, y):
        x = np.asarray(X, float)[:, self.feature]
        yb = np.asarray(y) > 0
        xs = np.sort(np.unique(x))
        cuts = np.concatenate([[xs[0] - 1.0], 0.5 * (xs[1:] + xs[:-1]), [xs[-1] + 1.0]])
        acc = np.array([np.mean((x > c) == yb) for c in cuts])
        best = np.flatnonzero(acc == acc.max())
        self.threshold_ = float(cuts[best[best.size // 2]])
        return self

    def predict(self, X):
        return (np.asarray(X, float)[:, self.feature] > self.threshold_).astype(int)


class FeatureBoosting:
    """Gradient boosting on the chatter features (scikit-learn, optional ``ml`` extra).

    Two stages: stable-vs-chatter by a binary ``HistGradientBoostingClassifier`` on the
    noise-corrected residual features only (:attr:`BINARY`), constrained to be monotone
    increasing in each (a larger or growing coherent non-synchronous motion never makes a point
    more stable, so the model extrapolates sanely to speeds it has not seen, and white noise --
    removed from ``log_coherent`` -- does not read as chatter at a lower SNR; the spread and the
    raw residual fraction are noise-sensitive, the residual correlation depends on the speed); then the chatter type (period two /
    quasi-periodic) by a second one on the chatter points with the shape features (:attr:`TYPE`).
    """

    BINARY = ("log_coherent", "residual_growth")
    TYPE = ("period_two_ratio", "period_two_share", "half_harmonic_offset", "log_spread")

    def __init__(self, random_state: int = 0, max_iter: int = 150):
        self.random_state = random_state
        self.max_iter = max_iter

    def _hgb(self, monotone):
        try:
            from sklearn.ensemble import HistGradientBoostingClassifier
        except ImportError as exc:
            raise ParameterError(message("The gradient-boosting classifier", "scikit-learn installed",
                                         "not installed", 'pip install -c constraints.txt -e ".[ml]"')) from exc
        return HistGradientBoostingClassifier(max_iter=self.max_iter, learning_rate=0.1, class_weight="balanced",
                                              min_samples_leaf=5, monotonic_cst=monotone,
                                              random_state=self.random_state)

    def fit(self, X, y):
        from rotorlab.ml.features import FEATURE_NAMES

        X, y = np.asarray(X, float), np.asarray(y, int)
        if X.shape[1] != len(FEATURE_NAMES):
            raise ParameterError(message("The features 'X'", f"{len(FEATURE_NAMES)} columns ({FEATURE_NAMES})",
                                         X.shape, "use rotorlab.ml.features.feature_vector."))
        self._ib = [FEATURE_NAMES.index(n) for n in self.BINARY]
        self._it = [FEATURE_NAMES.index(n) for n in self.TYPE]
        self.binary_ = self._hgb([1] * len(self._ib)).fit(X[:, self._ib], (y > 0).astype(int))
        ch = y > 0
        types = np.unique(y[ch])
        self.type_ = self._hgb(None).fit(X[ch][:, self._it], y[ch]) if types.size > 1 else None
        self.only_type_ = int(types[0]) if types.size == 1 else 2
        self.classes_ = np.array([0, 1, 2])
        return self

    def predict(self, X):
        X = np.asarray(X, float)
        p = self.binary_.predict(X[:, self._ib]).astype(int)
        if p.any():
            p[p > 0] = self.type_.predict(X[p > 0][:, self._it]) if self.type_ is not None else self.only_type_
        return p

    def predict_proba(self, X):
        """``(n, 3)``: P(stable), P(period two), P(quasi-periodic)."""
        X = np.asarray(X, float)
        pc = self.binary_.predict_proba(X[:, self._ib])[:, 1]
        out = np.zeros((X.shape[0], 3))
        out[:, 0] = 1 - pc
        if self.type_ is not None:
            pt = self.type_.predict_proba(X[:, self._it])
            for j, c in enumerate(self.type_.classes_):
                out[:, int(c)] = pc * pt[:, j]
        else:
            out[:, self.only_type_] = pc
        return out


def _confusion(y, p, k):
    C = np.zeros((k, k), int)
    for a, b in zip(np.asarray(y, int), np.asarray(p, int), strict=True):
        C[a, b] += 1
    return C


def _scores(y, p) -> dict[str, Any]:
    """Binary and three-class accuracies with Wilson intervals, confusions and recalls."""
    y, p = np.asarray(y, int), np.asarray(p, int)
    n = y.size
    out: dict[str, Any] = {"n": int(n)}
    yb, pb = (y > 0).astype(int), (p > 0).astype(int)
    kb = int(np.sum(yb == pb))
    out["binary_accuracy"] = kb / n if n else float("nan")
    out["binary_ci"] = wilson_interval(kb, n)
    Cb = _confusion(yb, pb, 2)
    out["binary_confusion"] = Cb.tolist()
    out["binary_recall"] = {lab: {"value": Cb[i, i] / Cb[i].sum() if Cb[i].sum() else float("nan"),
                                  "ci": wilson_interval(int(Cb[i, i]), int(Cb[i].sum()))}
                            for i, lab in enumerate(("stable", "chatter"))}
    if p.max(initial=0) <= 1 and y.max(initial=0) > 1:  # binary-only classifier
        return out
    k3 = int(np.sum(y == p))
    out["accuracy"] = k3 / n if n else float("nan")
    out["ci"] = wilson_interval(k3, n)
    C = _confusion(y, p, 3)
    out["confusion"] = C.tolist()
    from rotorlab.ml.features import SIGNAL_CLASSES

    out["recall"] = {lab: {"value": C[i, i] / C[i].sum() if C[i].sum() else float("nan"),
                           "ci": wilson_interval(int(C[i, i]), int(C[i].sum())), "n": int(C[i].sum())}
                     for i, lab in enumerate(SIGNAL_CLASSES)}
    ch = y > 0  # chatter type among the truly chattering points that were flagged as chatter
    sel = ch & (p > 0)
    kt = int(np.sum(y[sel] == p[sel]))
    out["type_accuracy_given_chatter"] = kt / int(sel.sum()) if sel.any() else float("nan")
    out["type_ci"] = wilson_interval(kt, int(sel.sum()))
    return out


def _make(name, random_state, cnn_epochs):
    from rotorlab.ml.features import FEATURE_NAMES

    if name == "knn_coordinates":
        from sklearn.neighbors import KNeighborsClassifier

        return KNeighborsClassifier(n_neighbors=1), "coordinates"
    if name == "threshold_spread":
        return ThresholdClassifier(FEATURE_NAMES.index("log_spread")), "features"
    if name == "threshold_coherent":
        return ThresholdClassifier(FEATURE_NAMES.index("log_coherent")), "features"
    if name == "boosting":
        return FeatureBoosting(random_state), "features"
    if name == "cnn_locus":
        from rotorlab.ml.cnn import ChatterCNN

        return ChatterCNN(epochs=cnn_epochs, random_state=random_state), "locus"
    if name == "cnn_stft":
        from rotorlab.ml.cnn import ChatterCNN

        return ChatterCNN(epochs=cnn_epochs, random_state=random_state), "stft"
    raise ParameterError(message("The classifier", f"one of {sorted(CLASSIFIERS)}", name, "check the name."))


def _inputs(ds, kind):
    from rotorlab.ml.chatter_dataset import dataset_arrays

    if kind == "coordinates":  # speed in krpm, depth in mm: comparable scales
        return np.stack([np.asarray(ds["speed_rpm"].values, float) / 1e3,
                         np.asarray(ds["depth_m"].values, float) * 1e3], axis=1)
    return dataset_arrays(ds, kind)[0]


def evaluate(train, independent=None, *, classifiers=("threshold_spread", "threshold_coherent", "boosting",
                                                      "cnn_locus"),
             speed_blocks: int = 5, depth_blocks: int = 4, random_state: int = 0, cnn_epochs: int = 20,
             progress=None) -> EvaluationResult:
    """Score classifiers on speed-/depth-blocked folds of ``train`` and on ``independent``.

    Parameters
    ----------
    train : xarray.Dataset
        Grid data set (:func:`rotorlab.ml.chatter_dataset.simulate_dataset`), with ``locus``
        images if a CNN is evaluated.
    independent : xarray.Dataset, optional
        Independent test set (jittered structure, other seeds).
    classifiers : sequence of str
        Keys of :data:`CLASSIFIERS`; ``cnn_locus`` is skipped (with a note) without torch.
    speed_blocks, depth_blocks : int
        Contiguous bands of grid speeds / depths held out in turn.
    random_state : int
        Seed of the classifiers.
    cnn_epochs : int
        CNN training passes.
    progress : callable, optional
        ``progress(text)`` called per fit.

    Returns
    -------
    EvaluationResult
    """
    notes = []
    names = list(classifiers)
    if any(n.startswith("cnn") for n in names):
        try:
            from rotorlab.ml.cnn import require_torch

            require_torch()
        except ParameterError:
            names = [n for n in names if not n.startswith("cnn")]
            notes.append("CNN not evaluated: torch is not installed")
    y = np.asarray(train["label"].values, int)
    schemes = {"speed_blocked": blocked_folds(train["speed_rpm"].values, speed_blocks),
               "depth_blocked": blocked_folds(train["depth_m"].values, depth_blocks)}
    res: dict[str, dict] = {}
    preds: dict[str, dict] = {}
    fit_cpu: dict[str, list] = {n: [] for n in names}
    for name in names:
        X = None
        for scheme, fold in schemes.items():
            clf, kind = _make(name, random_state, cnn_epochs)
            X = _inputs(train, kind) if X is None else X
            p = np.full(y.size, -1)
            for f in np.unique(fold):
                te = fold == f
                if np.unique(y[~te] > 0).size < 2:
                    notes.append(f"{name}, {scheme} fold {f}: training part has one class; predicted its class")
                    p[te] = int(y[~te][0])
                    continue
                clf, _ = _make(name, random_state, cnn_epochs)
                c0 = time.process_time()
                clf.fit(X[~te], y[~te])
                fit_cpu[name].append(time.process_time() - c0)
                p[te] = clf.predict(X[te])
                if progress:
                    progress(f"{name} {scheme} fold {f}")
            res.setdefault(scheme, {})[name] = _scores(y, p)
            preds.setdefault(scheme, {})[name] = p
        if independent is not None:
            clf, kind = _make(name, random_state, cnn_epochs)
            c0 = time.process_time()
            clf.fit(X, y)
            fit_cpu[name].append(time.process_time() - c0)
            yi = np.asarray(independent["label"].values, int)
            p = clf.predict(_inputs(independent, kind))
            res.setdefault("independent", {})[name] = _scores(yi, p)
            preds.setdefault("independent", {})[name] = p
            if progress:
                progress(f"{name} independent")
    summary = {"classifiers": {n: CLASSIFIERS[n] for n in names}, "schemes": res,
               "fit_cpu_s": {n: {"max": float(max(v)) if v else float("nan"), "total": float(sum(v))}
                             for n, v in fit_cpu.items()},
               "folds": {"speed_blocks": int(speed_blocks), "depth_blocks": int(depth_blocks)},
               "notes": notes}
    summary["data"] = {"train": _describe(train)}
    if independent is not None:
        summary["data"]["independent"] = _describe(independent)
    return EvaluationResult.from_parts(summary, preds, train, independent)


def score_on(train, test, *, classifiers=("threshold_spread", "threshold_coherent", "boosting"),
             random_state: int = 0, cnn_epochs: int = 20) -> dict[str, dict]:
    """Fit each classifier on all of ``train`` and score it on ``test`` (no folds).

    For a confirmation set seen once, after the classifiers were designed on :func:`evaluate`'s
    folds and independent set (e.g. ``independent_points(200, random_state=2)``).

    Parameters
    ----------
    train, test : xarray.Dataset
        Data sets of :func:`rotorlab.ml.chatter_dataset.simulate_dataset` (images only if a CNN
        is scored).
    classifiers : sequence of str
        Keys of :data:`CLASSIFIERS`.
    random_state : int
        Seed of the classifiers.
    cnn_epochs : int
        CNN training passes.

    Returns
    -------
    dict
        Per classifier, the scores of :func:`evaluate` (accuracies with 95 % Wilson intervals,
        confusions, recalls) and ``data``: the test set's signal-class counts.
    """
    y = np.asarray(train["label"].values, int)
    yt = np.asarray(test["label"].values, int)
    out = {}
    for name in classifiers:
        clf, kind = _make(name, random_state, cnn_epochs)
        clf.fit(_inputs(train, kind), y)
        out[name] = _scores(yt, clf.predict(_inputs(test, kind)))
    out["data"] = _describe(test)
    return out


def _describe(ds) -> dict:
    from rotorlab.machining.milling_sim import LABELS
    from rotorlab.ml.features import SIGNAL_CLASSES

    y = np.asarray(ds["label"].values, int)
    out = {"n_points": int(y.size),
           "signal_class_counts": dict(zip(SIGNAL_CLASSES, np.bincount(y, minlength=3).tolist(), strict=True))}
    fq = np.asarray(ds["floquet"].values, int)
    if np.all(fq >= 0):
        out["floquet_counts"] = dict(zip(LABELS, np.bincount(fq, minlength=3).tolist(), strict=True))
        agree = int(np.sum((fq > 0) == (y > 0)))
        out["signal_vs_floquet_stable_chatter_agreement"] = agree / y.size
        out["signal_vs_floquet_ci"] = wilson_interval(agree, int(y.size))
        C = _confusion(fq, y, 3)
        out["floquet_vs_signal_confusion"] = C.tolist()  # rows Floquet, columns signal class
    return out


class EvaluationResult(Result):
    """Scores of :func:`evaluate` (``summary()``) and the predictions per scheme (``data``)."""

    @classmethod
    def from_parts(cls, summary, preds, train, independent):
        import json

        import xarray as xr

        data = {}
        for scheme, d in preds.items():
            dim = "independent_point" if scheme == "independent" else "point"
            for name, p in d.items():
                data[f"{scheme}__{name}"] = ((dim,), np.asarray(p, np.int16))
        data["label"] = (("point",), np.asarray(train["label"].values, np.int16))
        coords = {"speed_rpm": (("point",), np.asarray(train["speed_rpm"].values, float)),
                  "depth_m": (("point",), np.asarray(train["depth_m"].values, float))}
        if independent is not None:
            data["independent_label"] = (("independent_point",), np.asarray(independent["label"].values, np.int16))
        ds = xr.Dataset(data, coords=coords, attrs={"summary_json": json.dumps(jsonable(summary))})
        return cls(ds)

    def summary(self) -> dict[str, Any]:
        import json

        return {"kind": self.kind, **json.loads(self.data.attrs["summary_json"])}

    def table(self) -> list[dict]:
        """One row per (scheme, classifier): accuracies with their 95 % Wilson intervals (%)."""
        s = self.summary()
        rows = []
        for scheme, d in s["schemes"].items():
            for name, r in d.items():
                lo, hi = r["binary_ci"]
                row = {"evaluation": scheme.replace("_", " "), "classifier": s["classifiers"][name],
                       "n": r["n"], "stable vs chatter (%)": f"{100 * r['binary_accuracy']:.1f} [{100 * lo:.1f}, {100 * hi:.1f}]"}
                if "accuracy" in r:
                    lo3, hi3 = r["ci"]
                    row["3 classes (%)"] = f"{100 * r['accuracy']:.1f} [{100 * lo3:.1f}, {100 * hi3:.1f}]"
                    rec = r["recall"]
                    row["recall stable / period two / quasi-periodic (%)"] = " / ".join(
                        ("n/a" if rec[c]["value"] is None else f"{100 * rec[c]['value']:.0f}") + f" (n={rec[c]['n']})"
                        for c in rec)
                else:
                    row["3 classes (%)"] = "binary only"
                    row["recall stable / period two / quasi-periodic (%)"] = "-"
                rows.append(row)
        return rows

    def plot(self, ax=None, scheme: str = "speed_blocked"):
        """Three-class confusion matrices of every classifier for one scheme."""
        import matplotlib.pyplot as plt

        from rotorlab.ml.features import SIGNAL_CLASSES

        s = self.summary()["schemes"][scheme]
        names = [n for n, r in s.items() if "confusion" in r]
        if ax is None:
            _, ax = plt.subplots(1, max(len(names), 1), figsize=(3.6 * max(len(names), 1), 3.4))
        axes = np.atleast_1d(ax)
        for a, n in zip(axes, names, strict=False):
            C = np.asarray(s[n]["confusion"])
            a.imshow(C, cmap="Blues")
            for i in range(3):
                for j in range(3):
                    a.text(j, i, str(C[i, j]), ha="center", va="center", fontsize=8)
            a.set_xticks(range(3), [c.replace("_", " ") for c in SIGNAL_CLASSES], fontsize=6)
            a.set_yticks(range(3), [c.replace("_", " ") for c in SIGNAL_CLASSES], fontsize=6)
            a.set_xlabel("predicted", fontsize=7)
            a.set_ylabel("signal class", fontsize=7)
            a.set_title(f"{n}: {100 * s[n]['accuracy']:.1f} %", fontsize=8)
        return axes
