"""Bearings with speed-dependent stiffness and damping tables (8 coefficients versus speed).

A :class:`BearingTableSpec` holds ``kxx, kxy, kyx, kyy`` (N/m) and ``cxx, cxy, cyx, cyy``
(N s/m) at ascending spin speeds; :meth:`BearingTableSpec.coefficients` interpolates them:

* ``interpolation = "linear"`` (default): piecewise linear between the tabulated speeds, the
  end values held outside the table (no extrapolation);
* ``interpolation = "ross"``: ROSS 2.3.0's rule (``BearingElement._process_coefficient``,
  petrobras/ross): a smoothing cubic spline ``scipy.interpolate.UnivariateSpline`` with its
  default smoothing for >= 4 speeds, linear (2 speeds) or quadratic (3 speeds) ``interp1d``,
  extrapolated outside the table; one speed = constant.

A bearing of a :class:`~rotorlab.rotor.spec.RotorSpec` takes one as ``table``; the FE model
then holds the coefficients at speed 0 in ``K``/``C`` and lists the bearing in
``meta["speed_bearings"]``, and :func:`rotorlab.rotor.model.speed_matrices` gives ``K, C`` at
any speed, used by the damped modes, the Campbell diagram, FRFs and the unbalance response.

:func:`ball_bearing_table` linearises the Hertzian ball bearing
(:func:`rotorlab.rotor.bearing.bearing_force`) at its static load: the tangent stiffness
``-dF/dq`` at the static deflection, averaged over one ball pass (the varying compliance),
as a one-speed table. :func:`table_from_ross` reads ROSS's ``BearingElement`` coefficient lists
(``frequency`` in rad/s).
"""

from __future__ import annotations

from typing import Annotated, Literal

import numpy as np
from pydantic import model_validator

from rotorlab.core.errors import ParameterError, message
from rotorlab.core.spec import Spec, Unit

__all__ = ["BearingTableSpec", "ball_bearing_table", "table_from_ross", "COEFFS"]

#: The eight coefficients, in table order.
COEFFS = ("kxx", "kxy", "kyx", "kyy", "cxx", "cxy", "cyx", "cyy")

_CACHE: dict = {}  # interpolants per table (the specs are frozen and compared by value)
_K = list[Annotated[float, Unit("N/m")]]
_C = list[Annotated[float, Unit("N*s/m")]]


class BearingTableSpec(Spec):
    """Bearing coefficients tabulated against spin speed.

    Parameters
    ----------
    speeds_hz : list of float
        Spin speeds (Hz), strictly increasing, >= 0.
    kxx, kxy, kyx, kyy : list of float
        Stiffness (N/m) at each speed (one value = constant); ``kyy`` defaults to ``kxx``,
        cross terms to 0. Direct stiffness must be >= 0.
    cxx, cxy, cyx, cyy : list of float
        Damping (N s/m) at each speed; ``cyy`` defaults to ``cxx``, the rest to 0.
    interpolation : {"linear", "ross"}
        Linear with end values held, or ROSS's spline rule (see the module docstring).
    """

    speeds_hz: list[Annotated[float, Unit("Hz")]]
    kxx: _K
    kxy: _K | None = None
    kyx: _K | None = None
    kyy: _K | None = None
    cxx: _C | None = None
    cxy: _C | None = None
    cyx: _C | None = None
    cyy: _C | None = None
    interpolation: Literal["linear", "ross"] = "linear"

    @model_validator(mode="after")
    def _check(self):
        s = np.asarray(self.speeds_hz, float)
        if s.size == 0 or not np.all(np.isfinite(s)) or s[0] < 0 or np.any(np.diff(s) <= 0):
            bad = int(np.flatnonzero(np.diff(s) <= 0)[0]) + 1 if s.size > 1 and np.any(
                np.diff(s) <= 0) else None
            where = f" (entry {bad}: {s[bad]:g} after {s[bad - 1]:g})" if bad else ""
            raise ParameterError(message(
                "The bearing table's 'speeds_hz'", "strictly increasing speeds >= 0 (Hz)",
                f"{s.tolist()}{where}", "sort the table rows by speed and remove repeated speeds."))
        for name in COEFFS:
            v = getattr(self, name)
            if v is None:
                continue
            a = np.asarray(v, float)
            if a.size not in (1, s.size) or not np.all(np.isfinite(a)):
                raise ParameterError(message(
                    f"The bearing table's '{name}'", f"1 or {s.size} finite values (one per "
                    "speed)", f"{a.size} values", f"give {name} at every speed of speeds_hz."))
            if name in ("kxx", "kyy") and np.any(a < 0):
                i = int(np.flatnonzero(a < 0)[0])
                raise ParameterError(message(
                    f"The bearing table's direct stiffness '{name}'", ">= 0 (N/m) at every speed",
                    f"{a[i]:g} at {s[min(i, s.size - 1)]:g} Hz",
                    "check the sign and units of the table (negative direct stiffness is not "
                    "a bearing; cross-coupled kxy/kyx may be negative)."))
        return self

    def table(self) -> np.ndarray:
        """All eight coefficients at the tabulated speeds, shape (n_speeds, 8)."""
        n = len(self.speeds_hz)
        defaults = {"kyy": self.kxx, "cyy": self.cxx}
        out = np.zeros((n, 8))
        for j, name in enumerate(COEFFS):
            v = getattr(self, name)
            if v is None:
                v = defaults.get(name)
            if v is None:
                continue
            out[:, j] = np.broadcast_to(np.asarray(v, float), (n,))
        return out

    def _interpolants(self):
        tab = self.table()
        key = (tuple(self.speeds_hz), tab.tobytes(), self.interpolation)
        fn = _CACHE.get(key)
        if fn is None:
            if len(_CACHE) > 256:
                _CACHE.clear()
            fn = _CACHE[key] = _build_interpolants(np.asarray(self.speeds_hz, float) * 2 * np.pi,
                                                   tab, self.interpolation)
        return fn

    def coefficients(self, omega: float) -> tuple[np.ndarray, np.ndarray]:
        """2x2 stiffness (N/m) and damping (N s/m) matrices at spin speed ``omega`` (rad/s)."""
        v = self._interpolants()(float(omega))
        return (np.array([[v[0], v[1]], [v[2], v[3]]]), np.array([[v[4], v[5]], [v[6], v[7]]]))


def _build_interpolants(w: np.ndarray, tab: np.ndarray, kind: str):
    if w.size == 1:
        const = tab[0].copy()
        return lambda _w: const
    if kind == "linear":
        return lambda x: np.array([np.interp(x, w, tab[:, j]) for j in range(8)])
    import warnings

    from scipy import interpolate

    fns = []
    for j in range(8):
        col = tab[:, j]
        if np.ptp(col) == 0.0:
            fns.append(lambda _x, c=float(col[0]): c)
            continue
        f = None
        try:  # ROSS 2.3.0 BearingElement._process_coefficient
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                f = interpolate.UnivariateSpline(w, col)
        except Exception:  # fitpack refuses < 4 points
            f = interpolate.interp1d(w, col, kind=len(w) - 1, fill_value="extrapolate")
        fns.append(lambda x, f=f: float(f(x)))
    return lambda x: np.array([fn(x) for fn in fns])


def table_from_ross(table: dict, key: str = "BearingElement") -> BearingTableSpec:
    """A :class:`BearingTableSpec` (``interpolation="ross"``) from a ROSS ``BearingElement``
    save table (coefficient lists, ``frequency`` in rad/s)."""
    freq = table.get("frequency")
    coeffs = {n: [float(x) for x in np.atleast_1d(table.get(n, 0.0))] for n in COEFFS}
    if freq in (None, "None") or len(np.atleast_1d(freq)) <= 1:
        speeds = [0.0]
        coeffs = {n: v[:1] for n, v in coeffs.items()}
    else:
        speeds = [float(x) / (2 * np.pi) for x in np.atleast_1d(freq)]
    try:
        return BearingTableSpec(speeds_hz=speeds, interpolation="ross", **coeffs)
    except ParameterError as exc:
        raise ParameterError(f"The ROSS bearing '{key}': {exc}") from None


def ball_bearing_table(spec, load_N: float, direction="-v", *, damping: float = 0.0,
                       n_cage: int = 16) -> BearingTableSpec:
    """Linearise a ball bearing at its static load as a (one-speed) bearing table.

    Parameters
    ----------
    spec : rotorlab.rotor.bearing.BallBearingSpec
        The ball bearing.
    load_N : float
        Static load (N), > 0.
    direction : str or (float, float)
        Direction of the load (e.g. ``"-v"``, gravity).
    damping : float
        Viscous damping to put on the diagonal (N s/m), >= 0.
    n_cage : int
        Cage positions over one ball pass the tangent stiffness is averaged over.

    Returns
    -------
    BearingTableSpec
        ``-dF/dq`` at the static deflection of each cage position (central differences,
        step 1e-4 of the deflection), averaged over the ball pass; cross terms kept.
    """
    from rotorlab.rotor.bearing import bearing_force, static_deflection

    if not np.isfinite(load_N) or load_N <= 0:
        raise ParameterError(message("The 'load_N'", "a static load > 0 (N)", load_N,
                                     "give the bearing's share of the rotor weight."))
    if damping < 0:
        raise ParameterError(message("The 'damping'", ">= 0 (N s/m)", damping, "give damping >= 0."))
    Ksum = np.zeros((2, 2))
    pitch = 2 * np.pi / spec.n_balls
    args = (spec.n_balls, spec.contact_stiffness, spec.exponent, spec.clearance)
    for th in np.linspace(0.0, pitch, n_cage, endpoint=False):
        q0 = np.asarray(static_deflection(load_N, direction, spec, theta_cage=float(th)), float)
        h = 1e-4 * max(float(np.linalg.norm(q0)), 1e-9)
        for j in range(2):
            e = np.zeros(2)
            e[j] = h
            fp = np.array(bearing_force(q0[0] + e[0], q0[1] + e[1], th, *args))
            fm = np.array(bearing_force(q0[0] - e[0], q0[1] - e[1], th, *args))
            Ksum[:, j] -= (fp - fm) / (2 * h)
    K = Ksum / n_cage
    return BearingTableSpec(speeds_hz=[0.0], kxx=[K[0, 0]], kxy=[K[0, 1]], kyx=[K[1, 0]],
                            kyy=[K[1, 1]], cxx=[damping], cyy=[damping])

