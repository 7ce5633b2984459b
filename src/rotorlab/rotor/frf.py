"""Receptance frequency-response functions of a rotor at a fixed spin speed.

Direct method: for each frequency ``w`` (rad/s) solve the frequency-domain equations

    (K - w^2 M + i w (C - Omega G)) X = F

for unit forces at the input DOFs, and read the output DOFs: ``H[w, out, in]`` in m/N.

Modal method (a second, independent path): the first-order modes ``(lambda_r, x_r, y_r)`` of
the state matrix give ``H(i w) = sum_r c x_r (y_r^H b) / ((i w - lambda_r) y_r^H x_r)``, exact
with all ``2 n_dof`` modes, an approximation when truncated.

A channel is written ``"station.dir"`` with ``dir`` ``u`` (horizontal) or ``v`` (vertical),
for example ``"disk2.v"``.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from rotorlab.core.errors import ParameterError, message
from rotorlab.core.result import Result, jsonable
from rotorlab.rotor.modal import state_matrix
from rotorlab.rotor.model import LinearRotorModel, speed_matrices


def channel_index(model: LinearRotorModel, channel: str | tuple[str, str]) -> int:
    """Global DOF index of a channel ``"station.u"``/``"station.v"`` or ``(station, dir)``."""
    if isinstance(channel, str):
        st, sep, d = channel.rpartition(".")
        if not sep:
            st, d = channel, ""
    else:
        st, d = channel
    if d not in ("u", "v"):
        raise ParameterError(message(f"The channel '{channel}'", "'<station>.u' or '<station>.v'",
                                     channel, "write e.g. 'disk2.v' (vertical) or 'disk2.u'."))
    iu, iv = model.station(st)
    return iu if d == "u" else iv


def _channel_names(chs) -> list[str]:
    return [c if isinstance(c, str) else f"{c[0]}.{c[1]}" for c in chs]


class FRFResult(Result):
    """Receptance FRFs.

    Data: ``H`` (freq_hz, output, input), complex, m/N; attribute ``speed_hz``.
    """

    def summary(self) -> dict[str, Any]:
        d = self.data
        f = d["freq_hz"].values
        H = d["H"].values
        peaks = []
        for i, o in enumerate(d["output"].values):
            for j, n in enumerate(d["input"].values):
                mag = np.abs(H[:, i, j])
                k = int(np.argmax(mag))
                peaks.append({"output": str(o), "input": str(n), "peak_freq_hz": float(f[k]),
                              "peak_receptance_m_per_n": float(mag[k])})
        return jsonable({"kind": self.kind, "speed_hz": float(d.attrs.get("speed_hz", 0.0)),
                         "freq_range_hz": [float(f[0]), float(f[-1])], "peaks": peaks})

    def plot(self, ax=None):
        """Bode plot (magnitude in m/N on a log scale, phase in degrees) of every pair."""
        import matplotlib.pyplot as plt

        if ax is None:
            fig, ax = plt.subplots(2, 1, sharex=True, figsize=(7, 5))
        d = self.data
        f = d["freq_hz"].values
        H = d["H"].values
        for i, o in enumerate(d["output"].values):
            for j, n in enumerate(d["input"].values):
                ax[0].semilogy(f, np.abs(H[:, i, j]), label=f"{o} / {n}")
                ax[1].plot(f, np.degrees(np.angle(H[:, i, j])))
        ax[0].set_ylabel("|H| (m/N)")
        ax[1].set_ylabel("phase (deg)")
        ax[1].set_xlabel("frequency (Hz)")
        ax[0].set_title(f"Receptance at spin speed {float(d.attrs.get('speed_hz', 0.0)):g} Hz")
        ax[0].legend(fontsize=8)
        return ax


def frf(model: LinearRotorModel, inputs: Sequence[str], outputs: Sequence[str],
        freqs_hz: Sequence[float], speed_hz: float = 0.0, *, method: str = "direct",
        n_modes: int | None = None) -> FRFResult:
    """Receptance FRFs between named channels at a spin speed.

    Parameters
    ----------
    model : LinearRotorModel
        The rotor model (not modified).
    inputs, outputs : sequence of str
        Force and response channels, ``"station.u"`` or ``"station.v"``.
    freqs_hz : sequence of float
        Excitation frequencies (Hz), >= 0.
    speed_hz : float
        Spin speed (Hz) in the gyroscopic term.
    method : {"direct", "modal"}
        Direct solution of the frequency-domain equations, or first-order modal
        superposition.
    n_modes : int, optional
        With ``method="modal"``: keep the ``n_modes`` complex-conjugate pairs of lowest
        ``|lambda|`` (all if None).

    Returns
    -------
    FRFResult

    Examples
    --------
    >>> import numpy as np
    >>> from rotorlab.rotor.model import LinearRotorModel
    >>> z = np.zeros((2, 2))
    >>> m = LinearRotorModel(np.eye(2), z, z, 4 * np.eye(2), ("a.u", "a.v"), {"a": (0, 1)}, np.zeros(2))
    >>> r = frf(m, ["a.u"], ["a.u"], [0.0])
    >>> complex(r.data["H"].values[0, 0, 0])
    (0.25+0j)
    """
    f = np.atleast_1d(np.asarray(freqs_hz, dtype=float))
    if f.ndim != 1 or f.size == 0 or np.any(f < 0) or not np.all(np.isfinite(f)):
        raise ParameterError(message("The 'freqs_hz'", "a non-empty list of frequencies >= 0 (Hz)",
                                     freqs_hz, "give e.g. np.linspace(1, 200, 400)."))
    if not inputs or not outputs:
        raise ParameterError(message("The FRF 'inputs' and 'outputs'", "non-empty channel lists",
                                     (list(inputs), list(outputs)), "give e.g. inputs=['disk2.v']."))
    ii = [channel_index(model, c) for c in inputs]
    oo = [channel_index(model, c) for c in outputs]
    omega = 2 * np.pi * speed_hz
    w = 2 * np.pi * f
    if method == "direct":
        H = _direct(model, ii, oo, w, omega)
    elif method == "modal":
        H = _modal(model, ii, oo, w, omega, n_modes)
    else:
        raise ParameterError(message("The FRF 'method'", "'direct' or 'modal'", method,
                                     "pass method='direct'."))
    import xarray as xr

    ds = xr.Dataset({"H": (("freq_hz", "output", "input"), H,
                           {"units": "m/N", "long_name": "receptance"})},
                    coords={"freq_hz": f, "output": _channel_names(outputs),
                            "input": _channel_names(inputs)},
                    attrs={"speed_hz": float(speed_hz), "model": model.name, "method": method,
                           "units": "m/N"})
    ds["freq_hz"].attrs["units"] = "Hz"
    return FRFResult(ds)


def _direct(model, ii, oo, w, omega) -> np.ndarray:
    n = model.n_dof
    B = np.zeros((n, len(ii)))
    B[ii, np.arange(len(ii))] = 1.0
    Ks, Cs = speed_matrices(model, omega)  # speed-dependent bearing tables
    D = Cs - omega * model.G
    H = np.empty((len(w), len(oo), len(ii)), dtype=complex)
    for k, wk in enumerate(w):
        Z = Ks - wk**2 * model.M + 1j * wk * D
        try:
            X = np.linalg.solve(Z, B)
        except np.linalg.LinAlgError:
            raise ParameterError(message(
                f"The dynamic stiffness at {wk / (2 * np.pi):g} Hz", "non-singular",
                "a singular matrix (undamped resonance or rigid-body mode at 0 Hz)",
                "add damping or avoid that frequency.")) from None
        H[k] = X[oo]
    return H


def _modal(model, ii, oo, w, omega, n_modes) -> np.ndarray:
    import scipy.linalg as sla

    n = model.n_dof
    A = state_matrix(model, omega)
    lam, Y, X = sla.eig(A, left=True, right=True)
    if n_modes is not None:
        order = np.argsort(np.abs(lam))
        keep = order[: 2 * n_modes]
        lam, X, Y = lam[keep], X[:, keep], Y[:, keep]
    Bs = np.zeros((2 * n, len(ii)))
    Minv = np.linalg.inv(model.M)
    Bs[n:] = Minv[:, ii]
    cx = X[oo]                       # (n_out, m)
    yb = Y.conj().T @ Bs             # (m, n_in)
    norm = np.sum(Y.conj() * X, axis=0)  # y_r^H x_r
    res = cx[:, :, None] * (yb / norm[:, None])[None, :, :]  # (n_out, m, n_in)
    H = np.einsum("omi,km->koi", res, 1.0 / (1j * w[:, None] - lam[None, :]))
    return H
