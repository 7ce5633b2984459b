"""Fractional-order PD^lambda: Grunwald-Letnikov discrete form and Oustaloup approximation.

The controller of thesis eq 8.31 is ``u = Kp e + Kd D^lambda e``.  Two realisations:

* **Grunwald-Letnikov** (eq 8.32-8.33), the sampled form used in real time:

  .. math:: D^\\lambda e(t_n) \\approx h^{-\\lambda} \\sum_{j=0}^{L} w_j e(t_{n-j}),\\quad
            w_0 = 1,\\; w_j = \\left(1 - \\frac{\\lambda + 1}{j}\\right) w_{j-1}

  (``w_j = (-1)^j binom(lambda, j)``), first-order accurate in ``h``.  The memory ``L``
  follows Podlubny's *short-memory principle* (Podlubny 1999, *Fractional Differential
  Equations*, sec. 7.3): for ``|e| <= M`` dropping the history older than ``T_L`` costs at
  most ``M T_L^(-lambda) / |Gamma(1 - lambda)|``, so a requested accuracy ``eps`` needs
  ``T_L >= (M / (eps |Gamma(1-lambda)|))^(1/lambda)`` (:func:`short_memory_length`).  The
  exact discrete tail ``M h^-lambda sum_{j>L} |w_j| = M h^-lambda
  Gamma(L+1-lambda)/(|Gamma(1-lambda)| L!)`` is never larger (Gautschi's inequality) and
  is returned by :func:`gl_tail_bound`.
  With ``-2 <= lambda < 0`` the same recursion gives the fractional *integral* of order
  ``-lambda`` (the I of a PI^lambda controller; whole history, no short memory); the
  short-memory routines and :class:`FractionalPD` are for derivatives (0 < lambda <= 2)
  and say so.
* **Oustaloup** recursive filter (Oustaloup, Levron, Mathieu & Nanot 2000, IEEE TCAS-I 47):
  ``s^lambda ~ wh^lambda prod_{k=-N}^{N} (s + w'_k)/(s + w_k)`` with
  ``w'_k = wb (wh/wb)^((k+N+(1-lambda)/2)/(2N+1))`` and
  ``w_k = wb (wh/wb)^((k+N+(1+lambda)/2)/(2N+1))``, for frequency analysis and state-space
  embedding (a biproper rational filter of order 2N+1).  The refined variant of Xue et al.
  is not implemented.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.signal import oaconvolve

from rotorlab.core.errors import ParameterError, ShapeError, message

__all__ = [
    "gl_weights",
    "short_memory_length",
    "gl_tail_bound",
    "gl_memory_highpassed",
    "gl_derivative",
    "FractionalPD",
    "oustaloup_zpk",
    "oustaloup_freqresp",
    "oustaloup_tf",
    "oustaloup_abcd",
    "oustaloup_ss",
    "fractional_pd_ss",
]

_MAX_MEMORY = 2_000_000


def _check_lam(lam, integral: bool = False):
    """Order check; ``integral=True`` also admits ``-2 <= lam < 0`` (fractional integral)."""
    lam = float(lam)
    ok = math.isfinite(lam) and (0.0 < lam <= 2.0 or (integral and -2.0 <= lam < 0.0))
    if not ok:
        if lam < 0 and not integral:
            raise ParameterError(message(
                "The fractional order 'lam'", "in (0, 2] here (a derivative; short memory)", lam,
                "for a fractional integral (lam < 0, the I of PI^lam) use gl_weights / "
                "gl_derivative with -2 <= lam < 0 and the full history (memory=None)."))
        raise ParameterError(message(
            "The fractional order 'lam'", "in (0, 2] (derivative)" + (" or [-2, 0) (integral)"
                                                                     if integral else ""),
            lam, "use 0 < lam <= 2 (thesis: 0 < lam < 1); lam = 0 is the identity."))
    return lam


def _positive(name, value):
    v = float(value)
    if not (v > 0.0 and math.isfinite(v)):
        raise ParameterError(message(f"The parameter {name!r}", "a finite number > 0", value, f"give a positive {name}."))
    return v


def gl_weights(lam: float, n: int) -> np.ndarray:
    """Grunwald-Letnikov weights ``w_0 .. w_n`` by the recursion of eq 8.33.

    Parameters
    ----------
    lam : float
        Order lambda (-): 0 < lam <= 2 (derivative) or -2 <= lam < 0 (fractional integral
        of order -lam; the weights then decay like ``j^(-lam-1)`` and are not summable, so
        the whole history must be kept).
    n : int
        Last index (memory length in samples).

    Returns
    -------
    ndarray of shape (n + 1,)

    Examples
    --------
    >>> gl_weights(0.5, 3).round(4).tolist()
    [1.0, -0.5, -0.125, -0.0625]
    >>> gl_weights(-1.0, 3).tolist()                # order-1 integral: rectangle rule
    [1.0, 1.0, 1.0, 1.0]
    """
    lam = _check_lam(lam, integral=True)
    n = int(n)
    if n < 0:
        raise ParameterError(message("The memory length 'n'", "an integer >= 0", n, "give n >= 0."))
    j = np.arange(1, n + 1, dtype=float)
    w = np.empty(n + 1)
    w[0] = 1.0
    w[1:] = np.cumprod(1.0 - (lam + 1.0) / j)
    return w


def short_memory_length(lam: float, h: float, tol: float, bound: float = 1.0) -> int:
    """Memory length (samples) giving a truncation error below ``tol`` (Podlubny 1999).

    Parameters
    ----------
    lam : float
        Order (-), 0 < lam <= 2.
    h : float
        Sample period (s).
    tol : float
        Accepted truncation error of ``D^lam e`` (units of e / s^lam).
    bound : float
        Bound M on |e| (units of e).

    Returns
    -------
    int
        ``ceil(T_L / h)`` with ``T_L = (M / (tol |Gamma(1-lam)|))^(1/lam)``; an integer
        order needs ``lam`` samples only.

    Raises
    ------
    ParameterError
        If the memory exceeds 2e6 samples (ask for a looser ``tol`` or a larger ``h``).

    Examples
    --------
    >>> short_memory_length(0.5, 1e-3, tol=0.05, bound=1.0)
    127324
    """
    lam = _check_lam(lam)
    h, tol, bound = _positive("h", h), _positive("tol", tol), _positive("bound", bound)
    if lam == int(lam):
        return int(lam)
    t_l = (bound / (tol * abs(math.gamma(1.0 - lam)))) ** (1.0 / lam)
    n = math.ceil(t_l / h)
    if n > _MAX_MEMORY:
        raise ParameterError(
            message(
                "The short-memory length for the requested 'tol'",
                f"at most {_MAX_MEMORY} samples",
                n,
                "relax tol, lower bound, or sample more slowly (memory time T_L = "
                f"{t_l:.3g} s).",
            )
        )
    return n


def gl_tail_bound(lam: float, n: int, h: float, bound: float = 1.0) -> float:
    """Exact worst-case truncation error of the GL sum kept to ``n`` past samples.

    ``M h^-lam sum_{j>n} |w_j| = M h^-lam Gamma(n+1-lam) / (|Gamma(1-lam)| n!)`` for
    non-integer lam (the weights beyond j = 1 (lam < 1) or j = 2 (lam > 1) share one sign
    and sum to zero with the rest).

    Parameters
    ----------
    lam : float
        Order (-).
    n : int
        Memory (samples), n >= 2.
    h : float
        Sample period (s).
    bound : float
        Bound M on |e|.

    Returns
    -------
    float
        Error bound (units of e / s^lam).
    """
    lam = _check_lam(lam)
    if lam == int(lam):
        return 0.0
    val = math.exp(math.lgamma(n + 1 - lam) - math.lgamma(n + 1)) / abs(math.gamma(1 - lam))
    return bound * h ** (-lam) * val


def gl_memory_highpassed(lam: float, h: float, tol: float, bound: float, low_hz: float) -> int:
    """Short memory (samples) for a *high-pass filtered* signal (no DC), with its error bound.

    If ``e`` is the output of a first-order high-pass ``s / (s + w_l)`` (``w_l = 2 pi low_hz``)
    driven by a signal bounded by ``M``, then ``int_0^t e = x_1(t)`` with ``|x_1| <= M / w_l``
    (the filter state), so the partial sums of the samples are bounded by ``M / (w_l h)``.
    For ``j >= 2`` the weights share one sign and decrease in modulus, so by Abel summation the
    dropped tail obeys

        |h^-lam sum_{j > L} w_j e_{k-j}| <= 2 |w_{L+1}| M / (w_l h^(1+lam)),

    which decays like ``L^(-1-lam)`` instead of the ``L^(-lam)`` of the general short-memory
    bound (Podlubny 1999), because the filtered signal has no DC to accumulate.  A further
    low-pass after the high-pass keeps the bound (it filters ``x_1`` too).  Returns the
    smallest ``L`` with the bound below ``tol``.

    Parameters
    ----------
    lam : float
        Order (-), 0 < lam < 1 (for 1 <= lam <= 2 use :func:`short_memory_length`).
    h : float
        Sample period (s).
    tol : float
        Accepted error of ``D^lam e`` (units of e / s^lam).
    bound : float
        Bound M on the signal *before* the high-pass (units of e).
    low_hz : float
        High-pass corner (Hz).

    Examples
    --------
    >>> L = gl_memory_highpassed(0.5, 1e-4, tol=1e-6, bound=1e-5, low_hz=5.0)
    >>> 1000 < L < 20000
    True
    """
    lam = _check_lam(lam)
    h, tol, bound, low_hz = (_positive(n, v) for n, v in (("h", h), ("tol", tol), ("bound", bound),
                                                         ("low_hz", low_hz)))
    if lam >= 1:
        return short_memory_length(lam, h, tol, bound)
    c = 2.0 * bound / (2 * math.pi * low_hz * h ** (1.0 + lam))
    # |w_j| = Gamma(j - lam) / (|Gamma(-lam)| j!) (exact); bisection on log L
    def err(L):
        return c * math.exp(math.lgamma(L + 1 - lam) - math.lgamma(L + 2)) / abs(math.gamma(-lam))
    lo, hi = 1, 2
    while err(hi) > tol:
        hi *= 2
        if hi > _MAX_MEMORY:
            raise ParameterError(message("The short memory for the requested 'tol'", f"at most {_MAX_MEMORY} samples",
                                         f"> {_MAX_MEMORY}", "relax tol or raise the high-pass corner."))
    while hi - lo > 1:
        mid = (lo + hi) // 2
        lo, hi = (mid, hi) if err(mid) > tol else (lo, mid)
    return hi


def gl_derivative(signal, h: float, lam: float, memory: int | None = None) -> np.ndarray:
    """Grunwald-Letnikov fractional derivative of a sampled signal (eq 8.32).

    The signal is taken as zero before its first sample (lower terminal ``t_0``).

    Parameters
    ----------
    signal : array_like of shape (n_time,)
        Samples e(t_0 + k h).
    h : float
        Sample period (s).
    lam : float
        Order (-), 0 < lam <= 2; -2 <= lam < 0 gives the fractional *integral* of order
        ``-lam`` (``I^alpha e``, the integral action of a PI^alpha controller), first-order
        accurate, with the whole history (``memory`` must be None: an integral has no short
        memory).
    memory : int or None
        Samples of history kept (short memory); ``None`` keeps all.

    Returns
    -------
    ndarray of shape (n_time,)
        ``D^lam e`` at the sample instants (units of e / s^lam; e s^alpha for an integral).

    Examples
    --------
    >>> t = np.arange(0, 1.0001, 1e-3)
    >>> d = gl_derivative(t, 1e-3, 1.0)  # backward difference of t
    >>> bool(np.allclose(d[1:], 1.0))
    True
    """
    lam = _check_lam(lam, integral=True)
    if lam < 0 and memory is not None:
        raise ParameterError(message("'memory' for a fractional integral (lam < 0)", "None (the "
                                     "whole history)", memory, "drop memory: the integral's "
                                     "weights are not summable, truncation biases it."))
    h = _positive("h", h)
    x = np.asarray(signal, dtype=float)
    if x.ndim != 1:
        raise ShapeError(message("The 'signal'", "a 1-D array (n_time,)", x.shape, "pass one channel."))
    n = x.size - 1 if memory is None else min(int(memory), x.size - 1)
    w = gl_weights(lam, max(n, 0))
    return oaconvolve(x, w)[: x.size] * h ** (-lam)


class FractionalPD:
    """Discrete fractional-order PD^lambda controller ``u = Kp e + Kd D^lam e`` (eq 8.31).

    The derivative is the short-memory Grunwald-Letnikov sum (eq 8.32-8.33).

    Parameters
    ----------
    kp : float
        Proportional gain (units of u per unit of e).
    kd : float
        Fractional derivative gain (units of u s^lam per unit of e).
    lam : float
        Order (-), 0 < lam <= 2.
    fs : float
        Sample rate (Hz).
    memory : int or None
        History length (samples).  If ``None``, computed from ``tol`` and ``bound`` by
        :func:`short_memory_length`.
    tol : float or None
        Accepted truncation error of ``D^lam e`` (units of e / s^lam).
    bound : float
        Bound on |e| used with ``tol`` (units of e).

    Examples
    --------
    >>> c = FractionalPD(kp=2.0, kd=0.5, lam=1.0, fs=100.0, memory=1)
    >>> c.step(1.0), c.step(1.0)   # 2*1 + 0.5*(1-0)*100, then 2*1 + 0
    (52.0, 2.0)
    """

    def __init__(self, kp, kd, lam, fs, memory=None, tol=None, bound=1.0):
        self.kp, self.kd = float(kp), float(kd)
        self.lam = _check_lam(lam)
        self.fs = _positive("fs", fs)
        self.h = 1.0 / self.fs
        if memory is None:
            if tol is None:
                raise ParameterError(
                    message(
                        "The memory of FractionalPD",
                        "given as 'memory' (samples) or via 'tol' (and 'bound')",
                        "memory=None, tol=None",
                        "pass memory=... or tol=... (short-memory principle).",
                    )
                )
            memory = short_memory_length(self.lam, self.h, tol, bound)
        self.memory = int(memory)
        if self.memory < 1:
            raise ParameterError(message("The 'memory' of FractionalPD", "an integer >= 1", memory, "give memory >= 1."))
        self.weights = gl_weights(self.lam, self.memory)
        self._scale = self.h ** (-self.lam)
        self.reset()

    def reset(self):
        """Clear the history (signal zero before now)."""
        m = self.memory + 1
        self._buf = np.zeros(2 * m)  # doubled ring buffer: contiguous newest-first slice
        self._pos = 0

    def step(self, e: float) -> float:
        """Advance one sample: take error e (units of e), return control u."""
        m = self.memory + 1
        self._pos = (self._pos - 1) % m
        self._buf[self._pos] = e
        self._buf[self._pos + m] = e
        d = self._scale * float(self.weights @ self._buf[self._pos : self._pos + m])
        return self.kp * float(e) + self.kd * d

    def run(self, e) -> np.ndarray:
        """Batch response from a zero history (does not change the stepping state).

        Parameters
        ----------
        e : array_like of shape (n_time,)

        Returns
        -------
        ndarray of shape (n_time,)
        """
        e = np.asarray(e, dtype=float)
        return self.kp * e + self.kd * gl_derivative(e, self.h, self.lam, self.memory)


# ---------------------------------------------------------------------------- Oustaloup
def _check_band(wb, wh, order):
    wb, wh = _positive("wb", wb), _positive("wh", wh)
    if wh <= wb:
        raise ParameterError(message("The Oustaloup band 'wh'", f"> wb = {wb:g} rad/s", wh, "give wb < wh."))
    if int(order) != order or order < 1:
        raise ParameterError(message("The Oustaloup 'order' N", "an integer >= 1", order, "use N = 3..7."))
    return wb, wh, int(order)


def oustaloup_zpk(lam: float, wb: float, wh: float, order: int = 5):
    """Zeros, poles and gain of Oustaloup's approximation of ``s^lam`` on [wb, wh].

    Parameters
    ----------
    lam : float
        Order (-), 0 < lam <= 2 (best for 0 < lam < 1).
    wb, wh : float
        Band edges (rad/s).
    order : int
        N: 2N+1 zero/pole pairs.

    Returns
    -------
    zeros, poles : ndarray of shape (2N+1,)
        Real, negative (rad/s).
    gain : float
        ``wh^lam``.
    """
    lam = _check_lam(lam)
    wb, wh, n = _check_band(wb, wh, order)
    k = np.arange(-n, n + 1)
    ratio = wh / wb
    wz = wb * ratio ** ((k + n + 0.5 * (1 - lam)) / (2 * n + 1))
    wp = wb * ratio ** ((k + n + 0.5 * (1 + lam)) / (2 * n + 1))
    return -wz, -wp, wh**lam


def oustaloup_freqresp(lam, wb, wh, order, w) -> np.ndarray:
    """Complex response of the Oustaloup filter at ``w`` (rad/s), by the product form."""
    z, p, g = oustaloup_zpk(lam, wb, wh, order)
    s = 1j * np.asarray(w, dtype=float)[..., None]
    return g * np.prod((s - z) / (s - p), axis=-1)


def oustaloup_tf(lam, wb, wh, order=5):
    """Oustaloup filter as a ``control.TransferFunction`` (use the ss form for high N)."""
    import control

    z, p, g = oustaloup_zpk(lam, wb, wh, order)
    return control.zpk(z, p, g)


def oustaloup_abcd(lam, wb, wh, order=5):
    """Oustaloup filter as plain arrays ``(A, B, C, D)``: a cascade of first-order sections.

    The one realisation of the package: :func:`oustaloup_ss` wraps it in a
    ``control.StateSpace`` and :mod:`rotorlab.stability.fractional` (delay-system controllers)
    calls it with the band in Hz.  Each section ``(s + a)/(s + b)`` is
    ``x' = -b x + u, y = (a - b) x + u``; the cascade is well conditioned even for bands of
    many decades.

    Parameters
    ----------
    lam : float
        Order (-), 0 < lam <= 2.
    wb, wh : float
        Band edges (rad/s).
    order : int
        N: 2N+1 sections.

    Returns
    -------
    A : ndarray of shape (2N+1, 2N+1)
    B : ndarray of shape (2N+1, 1)
    C : ndarray of shape (1, 2N+1)
    D : ndarray of shape (1, 1)

    Examples
    --------
    >>> A, B, C, D = oustaloup_abcd(0.5, 1.0, 1e4, 4)
    >>> w = 100.0
    >>> g = (C @ np.linalg.solve(1j * w * np.eye(A.shape[0]) - A, B) + D)[0, 0]
    >>> bool(abs(abs(g) / w**0.5 - 1) < 0.02)
    True
    """
    z, p, g = oustaloup_zpk(lam, wb, wh, order)
    m = z.size
    a_mat = np.zeros((m, m))
    b_vec = np.ones((m, 1))
    c_vec = np.zeros((1, m))
    # section i input = output of section i-1 = sum_{k<i} (a_k - b_k) x_k + u
    for i in range(m):
        a_mat[i, i] = p[i]
        a_mat[i, :i] = c_vec[0, :i]
        c_vec[0, i] = p[i] - z[i]  # (a - b) with a = -z, b = -p
    return a_mat, b_vec, g * c_vec, np.array([[g]])


def oustaloup_ss(lam, wb, wh, order=5):
    """Oustaloup filter as a ``control.StateSpace`` (the realisation of :func:`oustaloup_abcd`).

    Returns
    -------
    control.StateSpace
        SISO, order 2N+1.
    """
    import control

    return control.ss(*oustaloup_abcd(lam, wb, wh, order))


def fractional_pd_ss(kp, kd, lam, wb, wh, order=5):
    """Rational PD^lam ``kp + kd * Oustaloup(s^lam)`` as ``control.StateSpace``.

    Parameters
    ----------
    kp, kd : float
        Gains (as in :class:`FractionalPD`).
    lam : float
        Order (-).
    wb, wh : float
        Approximation band (rad/s); put the loop's crossover well inside.
    order : int
        Oustaloup N.

    Returns
    -------
    control.StateSpace
    """
    import control

    return control.parallel(control.ss([], [], [], [[float(kp)]]), float(kd) * oustaloup_ss(lam, wb, wh, order))
