"""A small convolutional classifier of chatter images (thesis section 9.7, Figure 9.17).

:class:`ChatterCNN` follows the scikit-learn estimator contract (hyper-parameters in
``__init__`` only, ``fit`` returns ``self``, learned attributes end in ``_``, ``predict``,
``predict_proba``, ``score`` = accuracy, ``get_params`` / ``set_params``). The network is
the thesis's pattern at a smaller scale (its MATLAB network has 5 blocks of 64-384 channels on
227 x 227 images): blocks ``Conv 3x3 -> BatchNorm -> ReLU -> MaxPool 2`` with ``channels``
filters, global average pooling, one hidden fully connected layer and a softmax output,
trained with Adam on the cross-entropy (class-balanced weights by default) after standardising
each input channel with the training-set mean and standard deviation; the BatchNorm statistics
are recomputed over the training set with the final weights (see ``_recalibrate_batchnorm``).

PyTorch is an optional dependency, imported only inside the methods; it runs with one thread
(``torch.set_num_threads(1)``: NOTES.md measured two threads far slower on a busy machine).
Training is deterministic for a given ``random_state``.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from rotorlab.core.errors import ParameterError, ShapeError, message

__all__ = ["ChatterCNN", "require_torch", "confusion_matrix"]


def require_torch():
    """Import and return ``torch``, or raise a ParameterError saying how to install it."""
    try:
        import torch
    except ImportError as exc:
        raise ParameterError(message("The CNN classifier", "PyTorch installed (optional 'ml' extra)",
                                     "torch is not installed",
                                     'run  pip install -c constraints.txt -e ".[ml]"  in the rotorlab '
                                     "checkout.")) from exc
    return torch


def confusion_matrix(y_true, y_pred, labels) -> np.ndarray:
    """Counts ``C[i, j]`` of true class ``labels[i]`` predicted as ``labels[j]``.

    Examples
    --------
    >>> confusion_matrix([0, 1, 1], [0, 1, 0], [0, 1]).tolist()
    [[1, 0], [1, 1]]
    """
    lab = list(labels)
    C = np.zeros((len(lab), len(lab)), int)
    for t, p in zip(np.asarray(y_true).tolist(), np.asarray(y_pred).tolist(), strict=True):
        C[lab.index(t), lab.index(p)] += 1
    return C


class ChatterCNN:
    """CNN image classifier with the scikit-learn estimator interface.

    Parameters
    ----------
    channels : tuple of int
        Filters of the convolution blocks.
    hidden : int
        Units of the hidden fully connected layer.
    epochs : int
        Passes over the training set.
    batch_size : int
        Mini-batch size.
    learning_rate : float
        Adam step size.
    weight_decay : float
        L2 penalty.
    class_weight : {"balanced", None}
        Weight the loss by inverse class frequency.
    random_state : int
        Seed of the weight initialisation and of the mini-batch order.
    verbose : bool
        Print the loss per epoch.

    Attributes
    ----------
    classes_ : ndarray
        Class labels seen in ``fit``.
    n_channels_, image_shape_ : int, tuple
        Input layout seen in ``fit``.
    loss_curve_ : list of float
        Mean training loss per epoch.
    mean_, scale_ : ndarray of shape (C, 1, 1)
        Per-channel standardisation of the inputs.

    Examples
    --------
    >>> clf = ChatterCNN(epochs=3)
    >>> clf.get_params()["epochs"]
    3
    """

    def __init__(self, channels=(16, 32, 64), hidden: int = 64, epochs: int = 30, batch_size: int = 16,
                 learning_rate: float = 2e-3, weight_decay: float = 1e-4, class_weight="balanced",
                 random_state: int = 0, verbose: bool = False):
        self.channels = channels
        self.hidden = hidden
        self.epochs = epochs
        self.batch_size = batch_size
        self.learning_rate = learning_rate
        self.weight_decay = weight_decay
        self.class_weight = class_weight
        self.random_state = random_state
        self.verbose = verbose

    # -- scikit-learn plumbing -------------------------------------------------------------
    _PARAMS = ("channels", "hidden", "epochs", "batch_size", "learning_rate", "weight_decay",
               "class_weight", "random_state", "verbose")

    def get_params(self, deep: bool = True) -> dict[str, Any]:
        """Hyper-parameters as a dict."""
        return {k: getattr(self, k) for k in self._PARAMS}

    def set_params(self, **params) -> ChatterCNN:
        """Set hyper-parameters; unknown names raise ParameterError."""
        for k, v in params.items():
            if k not in self._PARAMS:
                import difflib

                close = difflib.get_close_matches(k, self._PARAMS, n=1)
                raise ParameterError(message(f"The ChatterCNN parameter '{k}'", f"one of {self._PARAMS}", k,
                                             f"did you mean '{close[0]}'?" if close else "check the name."))
            setattr(self, k, v)
        return self

    def __repr__(self) -> str:
        return f"ChatterCNN({', '.join(f'{k}={getattr(self, k)!r}' for k in self._PARAMS)})"

    # -- checks -----------------------------------------------------------------------------
    def _check_params(self):
        ch = tuple(self.channels)
        if not ch or any(int(c) != c or c < 1 for c in ch):
            raise ParameterError(message("The ChatterCNN 'channels'", "a non-empty tuple of integers >= 1",
                                         self.channels, "use (16, 32, 64)."))
        for name, lo in (("hidden", 1), ("epochs", 1), ("batch_size", 1)):
            v = getattr(self, name)
            if int(v) != v or v < lo:
                raise ParameterError(message(f"The ChatterCNN '{name}'", f"an integer >= {lo}", v,
                                             f"give a positive {name}."))
        if not (self.learning_rate > 0 and self.weight_decay >= 0):
            raise ParameterError(message("The ChatterCNN 'learning_rate'/'weight_decay'", "> 0 / >= 0",
                                         (self.learning_rate, self.weight_decay), "use 2e-3 and 1e-4."))
        if self.class_weight not in ("balanced", None):
            raise ParameterError(message("The ChatterCNN 'class_weight'", "'balanced' or None",
                                         self.class_weight, "use 'balanced'."))

    @staticmethod
    def _as_images(X) -> np.ndarray:
        a = np.asarray(X, dtype=np.float32)
        if a.ndim == 3:
            a = a[:, None]
        if a.ndim != 4 or min(a.shape[2:]) < 4:
            raise ShapeError(message("The images 'X'", "an array of shape (n, H, W) or (n, C, H, W), H, W >= 4",
                                     a.shape, "stack the images along the first axis."))
        if not np.all(np.isfinite(a)):
            raise ShapeError(message("The images 'X'", "finite values", "NaN or inf", "clean the images."))
        return a

    def _net(self, torch, n_in, n_out):
        nn = torch.nn
        layers = []
        c_prev = n_in
        for c in self.channels:
            layers += [nn.Conv2d(c_prev, int(c), 3, padding=1), nn.BatchNorm2d(int(c)), nn.ReLU(),
                       nn.MaxPool2d(2)]
            c_prev = int(c)
        layers += [nn.AdaptiveAvgPool2d(1), nn.Flatten(), nn.Linear(c_prev, int(self.hidden)), nn.ReLU(),
                   nn.Linear(int(self.hidden), n_out)]
        return nn.Sequential(*layers)

    # -- estimator API ----------------------------------------------------------------------
    def fit(self, X, y) -> ChatterCNN:
        """Train on images ``X`` (n, [C,] H, W) with labels ``y`` (n,). Returns ``self``."""
        torch = require_torch()
        self._check_params()
        Xa = self._as_images(X)
        ya = np.asarray(y)
        if ya.shape != (Xa.shape[0],):
            raise ShapeError(message("The labels 'y'", f"shape ({Xa.shape[0]},)", ya.shape, "give one label per image."))
        self.classes_, yi = np.unique(ya, return_inverse=True)
        if self.classes_.size < 2:
            raise ParameterError(message("The labels 'y'", "at least two classes", self.classes_.tolist(),
                                         "include examples of every class."))
        need = 2 ** len(tuple(self.channels))
        if min(Xa.shape[2:]) < need:
            raise ShapeError(message("The image size", f"at least {need} x {need} pixels for "
                                     f"{len(tuple(self.channels))} pooling blocks (each halves the side)",
                                     f"{Xa.shape[2]} x {Xa.shape[3]}", f"make images of size >= {need} or use fewer "
                                     "channels blocks."))
        self.n_channels_ = Xa.shape[1]
        self.image_shape_ = tuple(Xa.shape[2:])
        n_threads = torch.get_num_threads()
        torch.set_num_threads(1)
        try:
            gen = torch.Generator().manual_seed(int(self.random_state))
            torch.manual_seed(int(self.random_state))
            net = self._net(torch, self.n_channels_, self.classes_.size)
            counts = np.bincount(yi, minlength=self.classes_.size).astype(np.float32)
            wts = (counts.sum() / (counts.size * counts)) if self.class_weight == "balanced" else np.ones_like(counts)
            lossf = torch.nn.CrossEntropyLoss(weight=torch.tensor(wts, dtype=torch.float32))
            opt = torch.optim.Adam(net.parameters(), lr=float(self.learning_rate),
                                   weight_decay=float(self.weight_decay))
            self.mean_ = Xa.mean(axis=(0, 2, 3), keepdims=True)[0]
            self.scale_ = Xa.std(axis=(0, 2, 3), keepdims=True)[0] + 1e-6
            Xt = torch.from_numpy((Xa - self.mean_) / self.scale_)
            yt = torch.from_numpy(yi.astype(np.int64))
            n = Xt.shape[0]
            self.loss_curve_ = []
            for epoch in range(int(self.epochs)):
                net.train()
                perm = torch.randperm(n, generator=gen)
                tot = 0.0
                for i in range(0, n, int(self.batch_size)):
                    b = perm[i:i + int(self.batch_size)]
                    if b.numel() < 2:  # BatchNorm needs two samples
                        continue
                    opt.zero_grad()
                    loss = lossf(net(Xt[b]), yt[b])
                    loss.backward()
                    opt.step()
                    tot += float(loss.detach()) * b.numel()
                self.loss_curve_.append(tot / n)
                if self.verbose:
                    print(f"epoch {epoch + 1}: loss {self.loss_curve_[-1]:.4f}")
            _recalibrate_batchnorm(torch, net, Xt, int(self.batch_size))
            net.eval()
            self.model_ = net
        finally:
            torch.set_num_threads(n_threads)
        return self

    def _check_fitted(self):
        if not hasattr(self, "model_"):
            raise ParameterError(message("The ChatterCNN", "fitted", "not fitted", "call fit(X, y) first."))

    def predict_proba(self, X) -> np.ndarray:
        """Class probabilities, shape (n, n_classes), columns in ``classes_`` order."""
        self._check_fitted()
        torch = require_torch()
        Xa = self._as_images(X)
        if Xa.shape[1] != self.n_channels_ or tuple(Xa.shape[2:]) != self.image_shape_:
            raise ShapeError(message("The images 'X'", f"shape (n, {self.n_channels_}, {self.image_shape_[0]}, "
                                     f"{self.image_shape_[1]}) as in fit", Xa.shape, "use the training layout."))
        n_threads = torch.get_num_threads()
        torch.set_num_threads(1)
        try:
            with torch.no_grad():
                Xn = ((Xa - self.mean_) / self.scale_).astype(np.float32)
                out = [torch.softmax(self.model_(torch.from_numpy(Xn[i:i + 256])), dim=1).numpy()
                       for i in range(0, Xa.shape[0], 256)]
        finally:
            torch.set_num_threads(n_threads)
        return np.concatenate(out) if out else np.zeros((0, self.classes_.size))

    def predict(self, X) -> np.ndarray:
        """Predicted labels, shape (n,)."""
        proba = self.predict_proba(X)
        return self.classes_[np.argmax(proba, axis=1)]

    def score(self, X, y) -> float:
        """Accuracy (fraction of correct predictions)."""
        y = np.asarray(y)
        return float(np.mean(self.predict(X) == y))


def _recalibrate_batchnorm(torch, net, Xt, batch_size: int) -> None:
    """Replace the BatchNorm running statistics by exact averages over the training set.

    The exponential running averages of the last epochs can lag the trained weights badly on
    small data sets (the evaluation-mode network then predicts one class); a cumulative pass
    over the training images with the final weights removes that mismatch.
    """
    bns = [m for m in net.modules() if isinstance(m, torch.nn.modules.batchnorm._BatchNorm)]
    if not bns:
        return
    saved = [m.momentum for m in bns]
    for m in bns:
        m.reset_running_stats()
        m.momentum = None  # cumulative moving average
    net.train()
    with torch.no_grad():
        for i in range(0, Xt.shape[0], max(batch_size, 2)):
            if Xt[i:i + max(batch_size, 2)].shape[0] >= 2:
                net(Xt[i:i + max(batch_size, 2)])
    for m, mom in zip(bns, saved, strict=True):
        m.momentum = mom
