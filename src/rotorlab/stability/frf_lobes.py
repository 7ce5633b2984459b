"""Frequency-domain lobes straight from an FRF (measured or modal): zeroth-order solution.

For a constant directional matrix ``H`` (turning, boring) or its average over the tooth
period ``H0 = (1/T) int_0^T H(t) dt`` (milling: the zeroth-order / average-tooth-angle
approximation of Altintas & Budak 1995, CIRP Annals 44, 357-362) the characteristic
equation is ``det(I + w (1 - e^{-i omega tau}) H G(i omega)) = 0``; with ``Lambda`` an
eigenvalue of ``H G(i omega)`` the boundary is ``w = -1 / (2 Re Lambda)`` (``Re Lambda < 0``)
at the delays ``tau_k = (2 arg(Im Lambda - i Re Lambda) + 2 pi k) / omega`` and the speeds
``n = 60 / (N tau_k)`` (Tlusty & Polacek 1963; Altintas 2012, *Manufacturing Automation*,
ch. 3-4). For a one-direction turning FRF ``G`` and force coefficient ``Kf`` this is the
classical ``b_lim = -1 / (2 Kf Re G)``.

The zeroth-order solution is exact for constant coefficients; for milling it is accurate
at moderate and large radial immersion and misses the period-doubling (flip) lobes of
low immersion, which need the time-periodic engine (:mod:`rotorlab.stability.lobes`).
The multi-frequency solution (Budak & Altintas 1998) is not implemented.
"""

from __future__ import annotations

import numpy as np

from rotorlab.core.errors import ParameterError, message

__all__ = ["average_directional_matrix", "lobes_from_frf"]


def average_directional_matrix(model, n_samples: int = 4096) -> np.ndarray:
    """``H0`` (N/m^2): the period average of ``sum_j H_j(t)`` of a uniform-pitch model.

    Constant-coefficient models (``period_fn is None``) return their ``H``.
    """
    if model.period_fn is None:
        return np.asarray(model.H_fn(np.zeros(1), 1000.0))[0].sum(axis=0)
    n = 1000.0
    T = float(model.period_fn(n))
    t = (np.arange(n_samples) + 0.5) / n_samples * T
    return np.asarray(model.H_fn(t, n)).sum(axis=1).mean(axis=0)


def lobes_from_frf(H, freq_hz, Phi, speeds_rpm, depth_max: float, teeth: int = 1,
                   max_lobes: int = 400, upsample: int = 1) -> dict:
    """Zeroth-order lobes from an FRF on a frequency grid (lowest boundary per speed).

    Parameters
    ----------
    H : array_like of shape (n_dir, n_dir)
        Directional matrix (N/m^2), constant or period-averaged.
    freq_hz : array_like of shape (k,)
        Frequencies (Hz), increasing.
    Phi : array_like of shape (k, n_dir, n_dir) or (k, n_dir)
        FRF matrix (m/N); a 2-D array is taken as the diagonal (uncoupled directions).
    speeds_rpm : array_like of shape (n_speed,)
        Speeds (rpm).
    depth_max : float
        Depths above this are NaN (m).
    teeth : int
        Delays per revolution (milling teeth; 1 for turning/boring).
    max_lobes : int
        Highest lobe number considered.
    upsample : int
        Linear interpolation of the FRF onto a grid ``upsample`` times finer (smooth lobes
        from a coarse measurement).

    Returns
    -------
    dict
        ``min_depth_m``, ``chatter_frequency_hz`` and ``lobe_number``, shape (n_speed,).

    Examples
    --------
    >>> f = np.linspace(50.0, 150.0, 2001)
    >>> w, wn, z, k = 2 * np.pi * f, 2 * np.pi * 100.0, 0.05, 1e6
    >>> G = 1 / (k * (1 - (w / wn) ** 2 + 2j * z * w / wn))
    >>> r = lobes_from_frf([[1e9]], f, G[:, None], np.linspace(600.0, 6000.0, 400), 1.0)
    >>> b_abs = 2 * z * (1 + z) * k / 1e9         # Tlusty's absolute limit of one mode
    >>> bool(abs(np.nanmin(r["min_depth_m"]) / b_abs - 1) < 1e-3)
    True
    """
    H = np.atleast_2d(np.asarray(H, float))
    f = np.asarray(freq_hz, float)
    Phi = np.asarray(Phi, complex)
    if Phi.ndim == 2:
        Phi = Phi[:, :, None] * np.eye(Phi.shape[1])[None]
    if Phi.shape != (f.size, H.shape[0], H.shape[0]):
        raise ParameterError(message("The FRF matrix 'Phi'", f"shape ({f.size}, {H.shape[0]}, {H.shape[0]})",
                                     Phi.shape, "give one FRF per cutting direction."))
    speeds = np.atleast_1d(np.asarray(speeds_rpm, float))
    if upsample > 1 and f.size > 1:
        fu = np.linspace(f[0], f[-1], (f.size - 1) * int(upsample) + 1)
        flat = Phi.reshape(f.size, -1)
        Phi = np.stack([np.interp(fu, f, flat[:, j].real) + 1j * np.interp(fu, f, flat[:, j].imag)
                        for j in range(flat.shape[1])], axis=1).reshape(fu.size, *Phi.shape[1:])
        f = fu
    keep = f > 0
    f, Phi = f[keep], Phi[keep]
    return lobes_from_eigenvalues(np.linalg.eigvals(H[None] @ Phi), f, speeds, depth_max,
                                  teeth=teeth, max_lobes=max_lobes)


def lobes_from_eigenvalues(lam, freq_hz, speeds_rpm, depth_max: float, *, teeth: int = 1,
                           max_lobes: int = 200) -> dict:
    """Lobe envelope from the eigenvalues of ``H G(i omega)`` over frequency (zeroth order).

    Each eigenvalue branch with ``Re Lambda < 0`` gives the depth ``-1 / (2 Re Lambda)`` at the
    speeds ``60 / (teeth tau_k)`` of every lobe ``k``; the envelope is the smallest depth at each
    requested speed (monotone pieces interpolated). Shared by the FRF lobes and the
    Tlusty–Tobias path of :mod:`rotorlab.machining.lobes`.

    Parameters
    ----------
    lam : ndarray of shape (k, n_dir)
        Eigenvalues of ``H G(i omega)`` at each frequency (m^2/m^2 per m of depth: 1/m).
    freq_hz : ndarray of shape (k,)
        Frequencies (Hz), increasing, positive.
    speeds_rpm : ndarray of shape (n_speed,)
        Speeds (rpm).
    depth_max : float
        Depths above this are NaN (m).
    teeth : int
        Delays per revolution (1 for turning/boring).
    max_lobes : int
        Highest lobe number considered.

    Returns
    -------
    dict
        ``min_depth_m``, ``chatter_frequency_hz`` and ``lobe_number``, shape (n_speed,).
    """
    f = np.asarray(freq_hz, float)
    speeds = np.atleast_1d(np.asarray(speeds_rpm, float))
    lam = np.take_along_axis(lam, np.argsort(lam.real, axis=1), axis=1)
    tol = 1e-9 * np.abs(lam).max()
    lam = np.where(np.abs(lam) > tol, lam, 0.0)
    lam = lam[:, np.any(lam.real < 0, axis=0)]
    tau_max = 60.0 / (teeth * speeds.min())
    tau_min = 60.0 / (teeth * speeds.max())
    best = np.full(speeds.size, np.inf)
    freq = np.full(speeds.size, np.nan)
    lobe = np.full(speeds.size, -1)
    w = 2 * np.pi * f
    for j in range(lam.shape[1]):
        L = lam[:, j]
        ok = L.real < 0
        if not ok.any():
            continue
        with np.errstate(divide="ignore", invalid="ignore"):
            b = np.where(ok, -1.0 / (2.0 * L.real), np.inf)
        phase = np.mod(2 * np.angle(L.imag - 1j * L.real), 2 * np.pi)
        k_lo = int(max(0, np.floor((tau_min * w.min() - 2 * np.pi) / (2 * np.pi))))
        k_hi = int(min(max_lobes, np.ceil(tau_max * w.max() / (2 * np.pi))))
        cut = np.flatnonzero(np.diff(ok.astype(int)) != 0) + 1
        bands = [r for r in np.split(np.arange(f.size), cut) if ok[r[0]] and r.size > 1]
        for k in range(k_lo, k_hi + 1):
            with np.errstate(divide="ignore", invalid="ignore"):
                n_k = 60.0 * w / (teeth * (phase + 2 * np.pi * k))
            pieces = []
            for band in bands:
                d = np.sign(np.diff(n_k[band]))
                seg = np.flatnonzero(np.diff(d) != 0) + 1
                pieces.extend(np.split(band, seg))
            for piece in pieces:
                if piece.size < 2:
                    continue
                x, y, fz = n_k[piece], b[piece], f[piece]
                if not np.all(np.isfinite(x)):
                    continue
                if x[0] > x[-1]:
                    x, y, fz = x[::-1], y[::-1], fz[::-1]
                inside = (speeds >= x[0]) & (speeds <= x[-1])
                if not inside.any():
                    continue
                yi = np.interp(speeds[inside], x, y)
                fi = np.interp(speeds[inside], x, fz)
                better = yi < best[inside]
                idx = np.flatnonzero(inside)[better]
                best[idx] = yi[better]
                freq[idx] = fi[better]
                lobe[idx] = k
    best[~np.isfinite(best) | (best > depth_max)] = np.nan
    return {"min_depth_m": best, "chatter_frequency_hz": freq, "lobe_number": lobe}
