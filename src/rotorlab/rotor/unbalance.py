"""Steady-state unbalance response versus speed, with an API 684-style report.

At each spin speed ``Omega`` (rad/s) the synchronous response of (thesis eq 3.5)::

    (K(Omega) - Omega^2 M + i Omega (C(Omega) - Omega G)) X = F(Omega)

is solved directly, with the unbalance ``m e`` at phase ``beta`` giving
``F_u = m e Omega^2 exp(i beta)`` and ``F_v = -i m e Omega^2 exp(i beta)`` (the force
``m e Omega^2 (cos, sin)(Omega t + beta)``; the physical response is ``Re(X exp(i Omega t))``).
``K`` and ``C`` include speed-dependent bearing tables (:func:`rotorlab.rotor.model.speed_matrices`).
This is the form of ROSS's ``Rotor.run_unbalance_response`` (petrobras/ross, ROSS 2.3.0),
against which tests/rotor/test_unbalance.py checks it.

Per station the result holds the complex amplitudes ``X_u``, ``X_v`` (m), their amplitudes and
phases, and the orbit's forward/backward radii and major semi-axis
``a = |X_u + i X_v|/2 + |X_u - i X_v|/2`` (m, 0-peak).

API 684 report (API Standard 684, 2nd ed. 2005, and API 617 section 2.6 for the margins):

* peaks: local maxima of the major semi-axis at a probe station;
* amplification factor by the half-power method, ``AF = N_c / (N_2 - N_1)`` with ``N_1, N_2``
  the speeds where the amplitude is ``peak / sqrt(2)`` (linear interpolation between speeds);
* separation margin of each peak from the operating range ``[N_min, N_max]``:
  ``SM = 100 (N_min - N_c) / N_min`` below it, ``100 (N_c - N_max) / N_max`` above it (%), and
  the margin API 617 requires: none for ``AF < 2.5``; otherwise ``16 (1 - 1/(AF - 1.5))`` below
  and ``10 + 17 (1 - 1/(AF - 1.5))`` above the operating range (%) (capped at 16 / 26 %).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from rotorlab.core.errors import ParameterError, message
from rotorlab.core.result import Result, jsonable
from rotorlab.rotor.model import LinearRotorModel, Unbalance, speed_matrices

__all__ = ["unbalance_response", "UnbalanceResult", "half_power_af", "api_required_margin"]

_UNITS = {"X_u": "m", "X_v": "m", "amp_u": "m", "amp_v": "m", "phase_u": "rad",
          "phase_v": "rad", "major": "m", "minor": "m", "forward": "m", "backward": "m"}


def api_required_margin(af: float, below: bool) -> float:
    """Separation margin (%) API 617 requires for a resonance of amplification factor ``af``.

    Parameters
    ----------
    af : float
        Amplification factor (-).
    below : bool
        The resonance lies below the operating range (else above).

    Examples
    --------
    >>> api_required_margin(2.0, True), round(api_required_margin(5.0, False), 3)
    (0.0, 22.143)
    """
    if not np.isfinite(af) or af < 2.5:
        return 0.0
    f = 1.0 - 1.0 / (af - 1.5)
    return min(16.0, 16.0 * f) if below else min(26.0, 10.0 + 17.0 * f)


def half_power_af(speeds: np.ndarray, amp: np.ndarray, k: int) -> dict[str, float]:
    """Half-power points and amplification factor of the peak at index ``k``.

    Parameters
    ----------
    speeds : ndarray of shape (n,)
        Speeds (Hz), ascending.
    amp : ndarray of shape (n,)
        Response amplitude (m).
    k : int
        Index of the peak.

    Returns
    -------
    dict
        ``n1_hz``, ``n2_hz`` (NaN if the curve does not fall to ``peak / sqrt(2)`` on that
        side before the speed range ends or the curve rises again towards a neighbouring
        resonance), ``af`` (-, NaN then).

    Examples
    --------
    >>> s = np.linspace(0.5, 1.5, 2001)
    >>> a = 1 / np.sqrt((1 - s**2) ** 2 + (2 * 0.05 * s) ** 2)  # zeta 0.05: AF ~ 1/(2 zeta) = 10
    >>> round(half_power_af(s, a, int(np.argmax(a)))["af"], 1)
    9.9
    """
    level = amp[k] / np.sqrt(2.0)
    n1 = n2 = np.nan
    for j in range(k, 0, -1):
        if amp[j - 1] > amp[j]:
            break  # rising again (a neighbouring resonance) before the half-power level
        if amp[j - 1] <= level:
            n1 = np.interp(level, [amp[j - 1], amp[j]], [speeds[j - 1], speeds[j]])
            break
    for j in range(k, len(amp) - 1):
        if amp[j + 1] > amp[j]:
            break
        if amp[j + 1] <= level:
            n2 = np.interp(level, [amp[j + 1], amp[j]], [speeds[j + 1], speeds[j]])
            break
    af = speeds[k] / (n2 - n1) if np.isfinite(n1) and np.isfinite(n2) and n2 > n1 else np.nan
    return {"n1_hz": float(n1), "n2_hz": float(n2), "af": float(af)}


class UnbalanceResult(Result):
    """Synchronous unbalance response versus speed.

    Data: ``X_u``, ``X_v`` (speed_hz, station) complex amplitudes (m); ``amp_u``, ``amp_v``
    (m), ``phase_u``, ``phase_v`` (rad), ``major``, ``minor``, ``forward``, ``backward`` (m)
    (speed_hz, station). Every variable carries a ``units`` attribute. Attributes: ``model``,
    ``probe`` (station of the API report), ``operating_range_hz`` (or empty),
    ``unbalances`` (list of [station, m e (kg m), phase (rad)]).
    """

    def peaks(self, station: str | None = None) -> list[dict[str, Any]]:
        """API 684 table of the response peaks at ``station`` (default: the probe).

        Each entry: ``speed_hz``, ``amplitude_m`` (major semi-axis, 0-peak), ``n1_hz``,
        ``n2_hz``, ``af``, and with an operating range ``separation_margin_pct``,
        ``required_margin_pct``, ``margin_ok``.
        """
        d = self.data
        st = station or str(d.attrs["probe"])
        s = d["speed_hz"].values
        a = d["major"].sel(station=st).values
        idx = [k for k in range(1, len(a) - 1) if a[k] > a[k - 1] and a[k] >= a[k + 1]]
        out = []
        opr = list(np.atleast_1d(d.attrs.get("operating_range_hz", [])))
        for k in idx:
            hp = half_power_af(s, a, k)
            if not (np.isfinite(hp["n1_hz"]) or np.isfinite(hp["n2_hz"])):
                continue  # a ripple, not a resonance
            row = {"station": st, "speed_hz": float(s[k]), "amplitude_m": float(a[k]), **hp}
            if len(opr) == 2:
                lo, hi = float(opr[0]), float(opr[1])
                nc = float(s[k])
                if nc < lo:
                    sm, below = 100 * (lo - nc) / lo, True
                elif nc > hi:
                    sm, below = 100 * (nc - hi) / hi, False
                else:
                    sm, below = 0.0, nc < 0.5 * (lo + hi)
                req = api_required_margin(hp["af"], below)
                inside = lo <= nc <= hi
                # a resonance with AF < 2.5 is critically damped (API 684): no margin needed
                ok = req == 0.0 if inside else sm >= req
                row.update({"separation_margin_pct": sm, "required_margin_pct": req,
                            "inside_operating_range": inside, "margin_ok": bool(ok)})
            out.append(row)
        return out

    def summary(self) -> dict[str, Any]:
        d = self.data
        s = d["speed_hz"].values
        stations = [str(x) for x in d["station"].values
                    if not (str(x).startswith("n") and str(x)[1:].isdigit())] \
            or [str(x) for x in d["station"].values]
        maxima = {st: {"max_major_m": float(np.max(d["major"].sel(station=st).values)),
                       "at_speed_hz": float(s[int(np.argmax(d["major"].sel(station=st).values))])}
                  for st in stations}
        return jsonable({
            "kind": self.kind, "model": d.attrs.get("model", ""),
            "speed_range_hz": [float(s[0]), float(s[-1])], "n_speeds": len(s),
            "probe": d.attrs.get("probe"),
            "operating_range_hz": list(np.atleast_1d(d.attrs.get("operating_range_hz", []))),
            "unbalances": d.attrs.get("unbalances", []),
            "peaks": self.peaks(), "max_response": maxima,  # named stations (not n<i>)
            "amplitude": "major semi-axis of the orbit, 0-peak (m)",
        })

    def plot(self, ax=None, stations: Sequence[str] | None = None):
        """Bode plot: major semi-axis (log) and vertical phase (deg) versus speed.

        Parameters
        ----------
        ax : array of 2 Axes, optional
        stations : sequence of str, optional
            Stations to draw (default: the probe and up to 3 more).
        """
        import matplotlib.pyplot as plt

        if ax is None:
            _, ax = plt.subplots(2, 1, sharex=True, figsize=(7.5, 5.5))
        d = self.data
        s = d["speed_hz"].values
        sts = list(stations) if stations else _default_plot_stations(d)
        for st in sts:
            ax[0].semilogy(s, d["major"].sel(station=st).values, label=st)
            ax[1].plot(s, np.degrees(np.unwrap(d["phase_v"].sel(station=st).values)))
        opr = list(np.atleast_1d(d.attrs.get("operating_range_hz", [])))
        if len(opr) == 2:
            for a in ax:
                a.axvspan(float(opr[0]), float(opr[1]), color="0.9", zorder=0)
        for p in self.peaks():
            ax[0].plot(p["speed_hz"], p["amplitude_m"], "ko", ms=4)
        ax[0].set_ylabel("major semi-axis (m, 0-pk)")
        ax[1].set_ylabel("phase v (deg)")
        ax[1].set_xlabel("spin speed (Hz)")
        ax[0].set_title("Unbalance response (Bode)")
        ax[0].legend(fontsize=8)
        return ax

    def plot_polar(self, ax=None, station: str | None = None, direction: str = "v"):
        """Polar (Nyquist) plot of the response at one station and direction."""
        import matplotlib.pyplot as plt

        if ax is None:
            _, ax = plt.subplots(subplot_kw={"projection": "polar"}, figsize=(5, 5))
        d = self.data
        st = station or str(d.attrs["probe"])
        X = d[f"X_{direction}"].sel(station=st).values
        ax.plot(np.angle(X), np.abs(X), "-", lw=1.2)
        ax.plot(np.angle(X[:1]), np.abs(X[:1]), "go", ms=4, label="first speed")
        ax.plot(np.angle(X[-1:]), np.abs(X[-1:]), "rs", ms=4, label="last speed")
        ax.set_title(f"Polar plot {st}.{direction} (m)")
        ax.legend(fontsize=7, loc="lower right")
        return ax


def _default_plot_stations(d) -> list[str]:
    probe = str(d.attrs["probe"])
    rest = [str(x) for x in d["station"].values if str(x) != probe
            and not (str(x).startswith("n") and str(x)[1:].isdigit())]
    return [probe] + rest[:3]


def _check_unbalances(model: LinearRotorModel, unbalances) -> tuple[Unbalance, ...]:
    ubs = tuple(model.unbalances if unbalances is None else unbalances)
    if not ubs:
        raise ParameterError(message("The unbalance response's 'unbalances'", "at least one "
                                     "Unbalance(station, me, phase)", "none (and the model has "
                                     "none)", "pass unbalances=[Unbalance('disk1', 1e-4)] or add "
                                     "[[rotor.unbalances]] to the spec."))
    out = []
    for u in ubs:
        if not isinstance(u, Unbalance):
            try:
                u = Unbalance(*u) if isinstance(u, (tuple, list)) else Unbalance(**u)
            except TypeError:
                raise ParameterError(message("Each unbalance", "Unbalance(station, me, phase) or "
                                             "(station, me, phase)", u, "pass e.g. "
                                             "('disk1', 1e-4, 0.0).")) from None
        model.station(u.station)
        if not np.isfinite(u.me) or u.me < 0 or not np.isfinite(u.phase):
            raise ParameterError(message(f"The unbalance at '{u.station}'", "m e >= 0 (kg m) and "
                                         "a finite phase (rad)", (u.me, u.phase),
                                         "give e.g. me = 1e-4."))
        out.append(u)
    return tuple(out)


def unbalance_response(model: LinearRotorModel, speeds_hz: Sequence[float],
                       unbalances: Sequence[Unbalance] | None = None, *,
                       stations: Sequence[str] | None = None, probe: str | None = None,
                       operating_range_hz: Sequence[float] | None = None) -> UnbalanceResult:
    """Steady synchronous response to unbalances at every station, versus spin speed.

    Parameters
    ----------
    model : LinearRotorModel
        The rotor model (not modified); speed-dependent bearing tables are honoured.
    speeds_hz : sequence of float
        Spin speeds (Hz), finite, >= 0, strictly ascending.
    unbalances : sequence of Unbalance, optional
        ``Unbalance(station, me (kg m), phase (rad))``; default: the model's.
    stations : sequence of str, optional
        Stations reported (default: every station of the model).
    probe : str, optional
        Station of the API 684 peak table (default: the first unbalance's station).
    operating_range_hz : (float, float), optional
        Minimum and maximum continuous speed (Hz) for the separation margins; must lie
        inside the computed speeds.

    Returns
    -------
    UnbalanceResult

    Examples
    --------
    >>> z = np.zeros((2, 2))
    >>> m = LinearRotorModel(np.eye(2), 0.1 * np.eye(2), z, 100 * np.eye(2), ("a.u", "a.v"),
    ...                      {"a": (0, 1)}, np.zeros(2))
    >>> r = unbalance_response(m, np.linspace(0.5, 3, 200), [Unbalance("a", 1e-3)])
    >>> round(r.peaks()[0]["speed_hz"], 1)   # sqrt(100) / (2 pi) = 1.59 Hz
    1.6
    """
    s = np.atleast_1d(np.asarray(speeds_hz, dtype=float))
    if s.ndim != 1 or s.size < 2 or not np.all(np.isfinite(s)) or s[0] < 0 \
            or np.any(np.diff(s) <= 0):
        raise ParameterError(message("The 'speeds_hz'", "at least 2 finite, strictly ascending "
                                     "speeds >= 0 (Hz)", np.atleast_1d(speeds_hz).tolist()[:6],
                                     "give e.g. np.linspace(0, 100, 501)."))
    ubs = _check_unbalances(model, unbalances)
    sts = list(model.stations) if stations is None else list(stations)
    for st in sts:
        model.station(st)
    probe = probe or ubs[0].station
    model.station(probe)
    if probe not in sts:
        sts.append(probe)
    opr: list[float] = []
    if operating_range_hz is not None:
        opr = [float(x) for x in operating_range_hz]
        if len(opr) != 2 or not opr[0] <= opr[1] or not (s[0] <= opr[0] and opr[1] <= s[-1]):
            raise ParameterError(message(
                "The 'operating_range_hz'", f"[min, max] inside the computed speeds "
                f"{s[0]:g}..{s[-1]:g} Hz", list(operating_range_hz),
                "extend the speeds beyond the operating range (margins are measured from "
                "resonances on both sides) or correct the range."))
    n = model.n_dof
    b = np.zeros(n, dtype=complex)
    for u in ubs:
        iu, iv = model.station(u.station)
        e = u.me * np.exp(1j * u.phase)
        b[iu] += e
        b[iv] += -1j * e
    iu_ = np.array([model.station(st)[0] for st in sts])
    iv_ = np.array([model.station(st)[1] for st in sts])
    Xu = np.empty((s.size, len(sts)), complex)
    Xv = np.empty_like(Xu)
    for k, w in enumerate(2 * np.pi * s):
        K, C = speed_matrices(model, w)
        Z = K - w * w * model.M + 1j * w * (C - w * model.G)
        try:
            x = np.linalg.solve(Z, w * w * b)
        except np.linalg.LinAlgError:
            raise ParameterError(message(
                f"The dynamic stiffness at {s[k]:g} Hz", "non-singular", "a singular matrix "
                "(undamped resonance, or a free rigid-body mode at 0 Hz)",
                "add damping or leave that speed out.")) from None
        Xu[k], Xv[k] = x[iu_], x[iv_]
    fwd = np.abs(Xu + 1j * Xv) / 2
    bwd = np.abs(Xu - 1j * Xv) / 2
    import xarray as xr

    dims = ("speed_hz", "station")
    ds = xr.Dataset(
        {"X_u": (dims, Xu), "X_v": (dims, Xv), "amp_u": (dims, np.abs(Xu)),
         "amp_v": (dims, np.abs(Xv)), "phase_u": (dims, np.angle(Xu)),
         "phase_v": (dims, np.angle(Xv)), "major": (dims, fwd + bwd),
         "minor": (dims, np.abs(fwd - bwd)), "forward": (dims, fwd), "backward": (dims, bwd)},
        coords={"speed_hz": s, "station": sts},
        attrs={"model": model.name, "probe": probe, "operating_range_hz": opr,
               "unbalances": [[u.station, float(u.me), float(u.phase)] for u in ubs]})
    for k, unit in _UNITS.items():
        ds[k].attrs["units"] = unit
    ds["speed_hz"].attrs["units"] = "Hz"
    return UnbalanceResult(ds)
