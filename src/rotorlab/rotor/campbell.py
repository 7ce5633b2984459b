"""Campbell diagram: damped eigenvalues versus spin speed, whirl direction, critical speeds.

At each spin speed the damped complex modes of ``M q'' + (C - Omega G) q' + K q = 0`` are
computed (:func:`rotorlab.rotor.modal.damped_modes`) and matched to the modes of the previous
speed by eigenvector continuity (MAC, with a small frequency-distance term, solved as a linear
assignment), so a track follows one physical mode through veerings and crossings.

Whirl direction from the orbit of the eigenvector: a station with complex amplitudes
``(x_u, x_v)`` whirls forward (``+u -> +v``, with the spin) when ``Im(x_u conj(x_v)) > 0``
(forward radius ``|x_u + i x_v|/2``, backward ``|x_u - i x_v|/2``; Friswell et al. 2010,
sec. 3.6). Degenerate pairs (isotropic rotor at standstill) are rotated within their
two-dimensional eigenspace into a pure forward and a pure backward vector first.

Critical speeds are the intersections of each track with the ``n X`` lines
``f = n * speed``, located by linear interpolation between the speed samples.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from scipy.optimize import linear_sum_assignment

from rotorlab.core.errors import ParameterError, message
from rotorlab.core.result import Result, jsonable
from rotorlab.rotor.modal import _attr_list, damped_modes, damping_ratio, mac
from rotorlab.rotor.model import LinearRotorModel

#: Colours of the whirl classes in the plot.
WHIRL_COLOURS = {1: "tab:red", -1: "tab:blue", 0: "0.5"}


def _whirl_pairs(model: LinearRotorModel, station: str | None) -> np.ndarray:
    """(u, v) DOF index pairs used for the whirl direction, shape (n_pairs, 2)."""
    if station is not None:
        return np.array([model.station(station)])
    if "node_dofs" in model.meta:
        nd = np.asarray(model.meta["node_dofs"])[:, :2]
        return nd[np.all(nd >= 0, axis=1)]  # constrained nodes have -1
    return np.array(list(model.stations.values()))


def whirl_measure(vecs: np.ndarray, pairs: np.ndarray) -> np.ndarray:
    """Signed forward-whirl fraction of each column of ``vecs`` in [-1, 1] (-).

    ``(sum |fwd|^2 - sum |bwd|^2) / (sum |fwd|^2 + sum |bwd|^2)`` over the station pairs;
    +1 is a pure forward whirl, -1 pure backward, 0 a straight-line (planar) orbit.
    """
    xu = vecs[pairs[:, 0]]
    xv = vecs[pairs[:, 1]]
    fwd = np.abs(xu + 1j * xv) ** 2
    bwd = np.abs(xu - 1j * xv) ** 2
    tot = np.sum(fwd + bwd, axis=0)
    return np.sum(fwd - bwd, axis=0) / np.where(tot > 0, tot, 1.0)


def _split_degenerate(lam: np.ndarray, vecs: np.ndarray, pairs: np.ndarray,
                      rtol: float = 1e-6) -> np.ndarray:
    """Rotate eigenvectors of (near) repeated eigenvalues into forward/backward circular pairs."""
    vecs = vecs.copy()
    n = vecs.shape[0]
    P = np.zeros((n, n), dtype=complex)
    P[pairs[:, 0], pairs[:, 1]] = 0.5j
    P[pairs[:, 1], pairs[:, 0]] = -0.5j
    i = 0
    while i < len(lam) - 1:
        j = i + 1
        while j < len(lam) and abs(lam[j] - lam[i]) <= rtol * abs(lam[i]):
            j += 1
        if j - i == 2:
            V = vecs[:, i:j]
            Q = V.conj().T @ P @ V
            Q = 0.5 * (Q + Q.conj().T)
            gram = V.conj().T @ V
            from scipy.linalg import eigh

            w, c = eigh(Q, gram)
            W = V @ c[:, ::-1]  # forward (largest measure) first
            vecs[:, i:j] = W / np.linalg.norm(W, axis=0)
        i = j
    return vecs


def whirl_directions(model: LinearRotorModel, lam: np.ndarray, vecs: np.ndarray,
                     station: str | None = None, threshold: float = 0.05):
    """Classify damped modes as forward (+1), backward (-1) or planar (0).

    Parameters
    ----------
    model : LinearRotorModel
        The model the eigenvectors belong to.
    lam : ndarray of shape (m,)
        Eigenvalues (1/s).
    vecs : ndarray of shape (n_dof, m)
        Displacement eigenvectors.
    station : str, optional
        Judge the orbit at one station only; default: all shaft nodes (or all stations).
    threshold : float
        ``|measure|`` below which an orbit counts as planar (-).

    Returns
    -------
    whirl : ndarray of int, shape (m,)
    measure : ndarray of shape (m,)
        Signed forward fraction (see :func:`whirl_measure`).
    vecs : ndarray
        The eigenvectors with degenerate pairs split into circular whirls.
    """
    pairs = _whirl_pairs(model, station)
    vecs = _split_degenerate(lam, vecs, pairs)
    meas = whirl_measure(vecs, pairs)
    whirl = np.where(meas > threshold, 1, np.where(meas < -threshold, -1, 0))
    return whirl, meas, vecs


def critical_speeds(speed_hz: np.ndarray, freq_hz: np.ndarray,
                    harmonics: Sequence[float] = (1.0,)) -> list[dict[str, float]]:
    """Intersections of frequency tracks with the ``n X`` excitation lines.

    Parameters
    ----------
    speed_hz : ndarray of shape (n_speed,)
        Spin speeds (Hz), ascending.
    freq_hz : ndarray of shape (n_speed, n_modes)
        Tracked damped natural frequencies (Hz).
    harmonics : sequence of float
        Engine orders ``n`` (1 for synchronous).

    Returns
    -------
    list of dict
        ``{"speed_hz", "mode" (0-based track), "harmonic"}`` per intersection, sorted by speed.

    Examples
    --------
    >>> import numpy as np
    >>> s = np.linspace(0, 100, 11)
    >>> critical_speeds(s, np.full((11, 1), 42.0))
    [{'speed_hz': 42.0, 'mode': 0, 'harmonic': 1.0}]
    """
    out = []
    for n in harmonics:
        g = freq_hz - n * speed_hz[:, None]
        for m in range(freq_hz.shape[1]):
            gm = g[:, m]
            for k in range(len(speed_hz) - 1):
                a, b = gm[k], gm[k + 1]
                if not (np.isfinite(a) and np.isfinite(b)):
                    continue
                if a == 0.0:
                    out.append({"speed_hz": float(speed_hz[k]), "mode": m, "harmonic": float(n)})
                elif a * b < 0:
                    t = a / (a - b)
                    s = speed_hz[k] + t * (speed_hz[k + 1] - speed_hz[k])
                    out.append({"speed_hz": float(s), "mode": m, "harmonic": float(n)})
            if gm[-1] == 0.0:
                out.append({"speed_hz": float(speed_hz[-1]), "mode": m, "harmonic": float(n)})
    return sorted(out, key=lambda d: d["speed_hz"])


class CampbellResult(Result):
    """Campbell diagram data.

    Data variables over (``speed_hz``, ``mode``): ``freq_hz`` (damped natural frequency, Hz),
    ``damping_ratio`` (-), ``log_dec`` (logarithmic decrement ``-2 pi Re(lam)/Im(lam)``, -),
    ``whirl`` (+1 forward, -1 backward, 0 planar), ``eigenvalue`` (complex, 1/s), each with a
    ``units`` attribute; speed-dependent bearing tables are evaluated at each speed; over ``critical``: ``critical_speed_hz``, ``critical_mode``,
    ``critical_harmonic``, ``critical_whirl``.
    """

    def criticals(self, harmonic: float | None = 1.0, whirl: int | None = None) -> np.ndarray:
        """Critical speeds (Hz), optionally filtered by harmonic and whirl direction."""
        d = self.data
        if "critical" not in d.dims or d.sizes["critical"] == 0:
            return np.zeros(0)
        mask = np.ones(d.sizes["critical"], bool)
        if harmonic is not None:
            mask &= np.isclose(d["critical_harmonic"].values, harmonic)
        if whirl is not None:
            mask &= d["critical_whirl"].values == whirl
        return d["critical_speed_hz"].values[mask]

    def summary(self) -> dict[str, Any]:
        d = self.data
        rows = []
        if "critical" in d.dims:
            for k in range(d.sizes["critical"]):
                w = int(d["critical_whirl"].values[k])
                rows.append({"speed_hz": round(float(d["critical_speed_hz"].values[k]), 4),
                             "speed_rpm": round(60 * float(d["critical_speed_hz"].values[k]), 2),
                             "mode": int(d["critical_mode"].values[k]) + 1,
                             "harmonic": float(d["critical_harmonic"].values[k]),
                             "whirl": {1: "forward", -1: "backward", 0: "planar"}[w]})
        return jsonable({
            "kind": self.kind,
            "speed_range_hz": [float(d["speed_hz"].values[0]), float(d["speed_hz"].values[-1])],
            "n_whirls": int(d.sizes["mode"]),
            "n_modes": int(d.sizes["mode"]),  # deprecated name of n_whirls (tracked whirls)
            "frequencies_at_lowest_speed_hz": np.round(d["freq_hz"].values[0], 4),
            "frequencies_at_highest_speed_hz": np.round(d["freq_hz"].values[-1], 4),
            "critical_speeds": rows,
            "min_log_dec": _min_log_dec(d),
        })

    def plot_log_dec(self, ax=None):
        """Logarithmic decrement of each tracked whirl versus speed (stability chart)."""
        import matplotlib.pyplot as plt

        if ax is None:
            _, ax = plt.subplots(figsize=(7, 4))
        d = self.data
        s = d["speed_hz"].values
        ld = _log_dec(d)
        for m in range(ld.shape[1]):
            w = int(np.round(np.mean(d["whirl"].values[:, m])))
            ax.plot(s, ld[:, m], color=WHIRL_COLOURS.get(w, "0.5"), lw=1.2,
                    label=f"whirl {m + 1}")
        ax.axhline(0.0, color="k", lw=0.6)
        ax.set_xlabel("spin speed (Hz)")
        ax.set_ylabel("log decrement (-)")
        ax.set_title("Log decrement vs speed (forward red, backward blue)")
        ax.legend(fontsize=7, ncol=2)
        return ax

    def plot(self, ax=None, harmonics: Sequence[float] | None = None):
        """Campbell plot: forward whirl red, backward blue, nX lines, criticals marked."""
        import matplotlib.pyplot as plt

        if ax is None:
            _, ax = plt.subplots(figsize=(7, 5))
        d = self.data
        s = d["speed_hz"].values
        f = d["freq_hz"].values
        w = d["whirl"].values
        for m in range(f.shape[1]):
            ax.plot(s, f[:, m], color="0.85", lw=0.8, zorder=1)
            for cls, col in WHIRL_COLOURS.items():
                sel = w[:, m] == cls
                if sel.any():
                    ax.scatter(s[sel], f[sel, m], s=6, color=col, zorder=2)
        hs = harmonics if harmonics is not None else sorted(
            {float(h) for h in _attr_list(d, "harmonics")} or {1.0})
        fmax = np.nanmax(f) * 1.05
        for n in hs:
            ax.plot(s, n * s, "k--" if n == 1 else "k:", lw=1)
            ax.text(s[-1], min(n * s[-1], fmax), f"{n:g}X", fontsize=8)
        cs = d["critical_speed_hz"].values if "critical" in d.dims else []
        for k, c in enumerate(cs):
            n = float(d["critical_harmonic"].values[k])
            ax.plot(c, n * c, "ko", mfc="none", ms=7)
        for cls, lab in ((1, "forward"), (-1, "backward")):
            ax.scatter([], [], color=WHIRL_COLOURS[cls], label=lab)
        ax.set_xlim(s[0], s[-1])
        ax.set_ylim(0, fmax)
        ax.set_xlabel("spin speed (Hz)")
        ax.set_ylabel("damped natural frequency (Hz)")
        ax.set_title("Campbell diagram")
        ax.legend(fontsize=8, loc="upper left")
        return ax


def _log_dec(d) -> np.ndarray:
    if "log_dec" in d:
        return d["log_dec"].values
    lam = d["eigenvalue"].values  # files written before log_dec was stored
    return -2 * np.pi * lam.real / np.abs(lam.imag)


def _min_log_dec(d) -> dict[str, Any]:
    """Smallest log decrement over the speeds and whirls, where it occurs."""
    ld = _log_dec(d)
    if ld.size == 0 or not np.any(np.isfinite(ld)):
        return {}
    k, m = np.unravel_index(np.nanargmin(ld), ld.shape)
    w = int(d["whirl"].values[k, m])
    return {"log_dec": float(ld[k, m]), "speed_hz": float(d["speed_hz"].values[k]),
            "whirl_index": int(m) + 1, "freq_hz": float(d["freq_hz"].values[k, m]),
            "whirl": {1: "forward", -1: "backward", 0: "planar"}[w]}


def _whirl_count(n_whirls: int | None, n_modes: int | None) -> int:
    """``n_whirls`` of :func:`campbell`, taking the deprecated ``n_modes`` keyword."""
    if n_modes is not None:
        import warnings

        if n_whirls is not None:
            raise ParameterError(message("The Campbell whirl count", "given once", "both "
                                         "n_whirls and n_modes", "give only n_whirls."))
        warnings.warn("campbell(n_modes=...) is deprecated: it counts whirl branches; use "
                      "n_whirls=... (= 2 x the [modal] table's n_modes)", DeprecationWarning,
                      stacklevel=3)
        return n_modes
    return 6 if n_whirls is None else n_whirls


def campbell(model: LinearRotorModel, speeds_hz: Sequence[float], n_whirls: int | None = None, *,
             harmonics: Sequence[float] = (1.0,), station: str | None = None,
             freq_weight: float = 0.2, n_modes: int | None = None) -> CampbellResult:
    """Damped eigenvalues versus spin speed with mode tracking and whirl classification.

    Parameters
    ----------
    model : LinearRotorModel
        The rotor model (not modified).
    speeds_hz : sequence of float
        Spin speeds (Hz), ascending, at least 2.
    n_whirls : int
        Number of tracked whirl branches (each forward and each backward whirl counts as
        one), default 6; ``n_modes`` distinct modes of a ``[modal]`` table give
        ``n_whirls = 2 n_modes``.
    harmonics : sequence of float
        Excitation orders for the critical speeds (1 = synchronous unbalance).
    station : str, optional
        Station at which the whirl direction is judged (default: whole shaft).
    freq_weight : float
        Weight of the relative frequency distance against ``1 - MAC`` in the matching (-).
    n_modes : int, optional
        Deprecated alias of ``n_whirls`` (it counted whirls, unlike the ``n_modes`` of the
        ``[modal]`` table).

    Returns
    -------
    CampbellResult

    Raises
    ------
    ParameterError
        If the speeds are not ascending or fewer than 2, or ``n_whirls`` < 1.

    Examples
    --------
    >>> from rotorlab.rotor.spec import RotorSpec
    >>> from rotorlab.rotor.fe import build_fe_model
    >>> spec = RotorSpec(material={"rho": 7800, "E": 210e9},
    ...     shaft=[{"length": 1.0, "diameter": 0.04, "n_elements": 4}],
    ...     disks=[{"name": "d", "position": 0.5, "mass": 5, "ip": 0.02, "id": 0.01}],
    ...     bearings=[{"name": "b1", "position": 0, "kxx": 1e8}, {"name": "b2", "position": 1, "kxx": 1e8}])
    >>> res = campbell(build_fe_model(spec), [0, 20, 40], n_whirls=2)
    >>> res.data["freq_hz"].shape
    (3, 2)
    """
    n_modes = _whirl_count(n_whirls, n_modes)
    s = np.asarray(speeds_hz, dtype=float)
    if s.ndim != 1 or len(s) < 2 or not np.all(np.isfinite(s)) or np.any(np.diff(s) <= 0) or s[0] < 0:
        raise ParameterError(message("The 'speeds_hz'", "at least 2 finite ascending speeds >= 0 (Hz)",
                                     np.atleast_1d(s).tolist(), "give e.g. speeds_hz = [0, 10, 20]."))
    if n_modes < 1:
        raise ParameterError(message("The 'n_whirls'", "an integer >= 1", n_modes,
                                     "ask for >= 1 whirl branch."))
    from rotorlab.core import budget

    budget.check(budget.eigen_solves(
        f"The Campbell diagram of '{model.name}' ({len(s)} speeds, {model.n_dof} DOFs)",
        2 * model.n_dof, len(s), "use fewer speeds (41-200 draw a smooth diagram) or fewer "
        "shaft elements."))
    n_cand = n_modes + max(4, n_modes // 2)
    ns, nm = len(s), n_modes
    freq = np.full((ns, nm), np.nan)
    lam_out = np.full((ns, nm), np.nan + 0j)
    whirl = np.zeros((ns, nm), dtype=int)
    prev_vecs = None
    prev_f = None
    start = None
    for k, sp in enumerate(s):
        lam, vecs = damped_modes(model, 2 * np.pi * sp, n_cand, start=start)
        start = (lam, vecs)
        w, _, vecs = whirl_directions(model, lam, vecs, station)
        f = lam.imag / (2 * np.pi)
        if len(lam) < nm:
            raise ParameterError(message("The 'n_whirls'", f"at most {len(lam)} (oscillatory "
                                         "whirls of the model)", n_modes, "ask for fewer whirls."))
        if prev_vecs is None:
            order = np.arange(nm)
        else:
            cost = 1.0 - mac(prev_vecs, vecs)
            rel = np.abs(prev_f[:, None] - f[None, :]) / np.maximum(prev_f[:, None], 1e-9)
            cost = cost + freq_weight * rel
            rows, cols = linear_sum_assignment(cost)
            order = cols[np.argsort(rows)]
        freq[k] = f[order]
        lam_out[k] = lam[order]
        whirl[k] = w[order]
        prev_vecs = vecs[:, order]
        prev_f = f[order]
    crit = critical_speeds(s, freq, harmonics)
    for c in crit:
        k = int(np.clip(np.searchsorted(s, c["speed_hz"]), 0, ns - 1))
        ww = whirl[max(k - 1, 0):k + 1, c["mode"]]
        c["whirl"] = int(ww[np.argmax(np.abs(ww))]) if len(ww) else 0
    return _make_result(model, s, freq, lam_out, whirl, crit, harmonics)


def _make_result(model, s, freq, lam, whirl, crit, harmonics) -> CampbellResult:
    import xarray as xr

    nm = freq.shape[1]
    ds = xr.Dataset(
        {
            "freq_hz": (("speed_hz", "mode"), freq, {"units": "Hz"}),
            "damping_ratio": (("speed_hz", "mode"), damping_ratio(lam), {"units": "1"}),
            # logarithmic decrement -2 pi Re(lam) / Im(lam) (ROSS's log_dec)
            "log_dec": (("speed_hz", "mode"), -2 * np.pi * lam.real / np.abs(lam.imag),
                        {"units": "1"}),
            "whirl": (("speed_hz", "mode"), whirl),
            "eigenvalue": (("speed_hz", "mode"), lam, {"units": "1/s"}),
            "critical_speed_hz": ("critical", np.array([c["speed_hz"] for c in crit], float),
                                  {"units": "Hz"}),
            "critical_mode": ("critical", np.array([c["mode"] for c in crit], int)),
            "critical_harmonic": ("critical", np.array([c["harmonic"] for c in crit], float)),
            "critical_whirl": ("critical", np.array([c["whirl"] for c in crit], int)),
        },
        coords={"speed_hz": s, "mode": np.arange(nm)},
        attrs={"model": model.name, "harmonics": [float(h) for h in harmonics]},
    )
    ds["speed_hz"].attrs["units"] = "Hz"
    return CampbellResult(ds)
