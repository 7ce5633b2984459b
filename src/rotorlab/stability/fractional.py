"""Oustaloup rational approximation of s^lambda for delay-system controllers (band in Hz).

The algorithm has one home, :mod:`rotorlab.control.fractional` (Oustaloup, Levron, Mathieu &
Nanot 2000, IEEE Trans. Circuits Syst. I 47(1), 25-39: over ``[w_b, w_h]``
``s^lam ~ w_h^lam prod_{k=-N}^{N} (s + w'_k)/(s + w_k)``).  This module is the stability
engine's thin entry to it: the band is given in Hz (the engine's convention), the order is
restricted to ``0 < lam < 1`` (a strictly fractional block; ``lam >= 1`` is ``s`` times a
block of order ``lam - 1``, which is improper and has no state-space form), and the
realisation is returned as plain arrays for :class:`rotorlab.stability.StateSpaceController`.

Accuracy: within the band the magnitude error falls geometrically with N (about 0.1 dB at
N = 5 over four decades).
"""

from __future__ import annotations

import numpy as np

from rotorlab.control import fractional as _cf
from rotorlab.core.errors import ParameterError, message

__all__ = ["oustaloup_zpk", "oustaloup_ss"]


def _check(lam: float, band_hz, order: int):
    fb, fh = (float(v) for v in band_hz)
    if not (0 < lam < 2):
        raise ParameterError(message("'lam'", "a number in (0, 2)", lam, "give the derivative order."))
    if not (0 < fb < fh) or int(order) != order or order < 1:
        raise ParameterError(message("'band_hz'/'order'", "0 < f_low < f_high (Hz), order >= 1",
                                     (band_hz, order), "give a valid band and order."))
    if lam >= 1:
        raise ParameterError(message("'lam'", "a number in (0, 1) for the Oustaloup block",
                                     lam, "write D^lam = D * D^(lam-1) outside this helper."))
    return 2 * np.pi * fb, 2 * np.pi * fh, int(order)


def oustaloup_zpk(lam: float, band_hz=(1.0, 1e4), order: int = 5):
    """Zeros, poles (rad/s) and gain of the Oustaloup approximation of ``s^lam``.

    Parameters
    ----------
    lam : float
        Fractional order, ``0 < lam < 1``.
    band_hz : tuple of float
        ``(f_low, f_high)`` fitting band (Hz), ``0 < f_low < f_high``.
    order : int
        N >= 1; the filter has ``2N + 1`` zeros and poles.

    Returns
    -------
    z, p : ndarray of shape (2N+1,)
        Zeros and poles (rad/s, negative real).
    k : float
        Gain.
    """
    wb, wh, n = _check(lam, band_hz, order)
    return _cf.oustaloup_zpk(lam, wb, wh, n)


def oustaloup_ss(lam: float, band_hz=(1.0, 1e4), order: int = 5):
    """State-space ``(A, B, C, D)`` of the Oustaloup approximation of ``s^lam``.

    The realisation of :func:`rotorlab.control.fractional.oustaloup_abcd` (a cascade of
    first-order sections), with the band in Hz.

    Examples
    --------
    >>> A, B, C, D = oustaloup_ss(0.5, (1.0, 1e3), 4)
    >>> w = 2 * np.pi * 30.0
    >>> g = (C @ np.linalg.solve(1j * w * np.eye(A.shape[0]) - A, B) + D)[0, 0]
    >>> bool(abs(abs(g) / w**0.5 - 1) < 0.02)
    True
    """
    wb, wh, n = _check(lam, band_hz, order)
    return _cf.oustaloup_abcd(lam, wb, wh, n)
