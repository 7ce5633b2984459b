"""The ball-screw loops as a servo engineer reads them (thesis sec. 6.5, issue 13).

* :func:`servo_margins` -- signed phase margin at every gain crossover (the sign of the
  phase is kept: ``PM = ((arg L + 360) mod 360) - 180`` deg), delay margin (smallest delay
  that brings a crossover to -180 deg: ``min_i ((PM_i mod 360) / omega_i)``), peak
  sensitivity ``Ms``, peak complementary sensitivity ``Mt``, the controller's noise-to-torque
  gain (encoder noise on ``x2`` to motor torque, N m per um) and the slowest closed-loop pole;
* :func:`grid_margins` -- the same over the whole (mass, position) range;
* :func:`mass_tolerance` -- the range of mass-estimate error a scheduled controller
  tolerates: for each true mass and position, the estimates ``m_hat`` in the scheduled range
  that keep the loop stable (bisection from ``m_hat = m``), worst case over the range;
* :func:`tune_ppi` -- the cascade P-PI tuned by a routine to a stated peak sensitivity over
  the whole (mass, position) range (largest outer gain for which ``max Ms <= target``);
* :class:`LoopBode` -- loop gain (magnitude and phase), S and T, noise-to-torque for the
  plot.

Loop convention: ``L = -K_y G_y`` broken at the actuator (:func:`.control.loop_gain`), so the
loop is stable-and-robust when ``1 + L`` stays away from 0.

References
----------
Skogestad, S., Postlethwaite, I. (2005). Multivariable Feedback Control, 2nd ed., sec. 2.4
(margins, Ms, Mt, delay margin).
Astrom, K. J., Murray, R. M. (2008). Feedback Systems, sec. 9.3 (delay margin).
"""

from __future__ import annotations

import numpy as np

from rotorlab.control import lti, pid
from rotorlab.core.errors import ParameterError, message
from rotorlab.core.result import Result
from rotorlab.machining.ballscrew.control import AxisDesign, closed_loop, loop_gain
from rotorlab.machining.ballscrew.model import ballscrew_model

__all__ = ["LoopBode", "grid_margins", "loop_bode", "mass_tolerance", "servo_margins",
           "signed_phase_margin", "tune_ppi"]


def signed_phase_margin(L) -> np.ndarray:
    """Signed phase margin (deg) of complex loop-gain values: ``((arg L + 360) mod 360) - 180``.

    Examples
    --------
    >>> import numpy as np
    >>> signed_phase_margin(np.exp(1j * np.radians([-150.0, 150.0]))).round(6).tolist()
    [30.0, -30.0]
    """
    return np.mod(np.degrees(np.angle(np.asarray(L))) + 360.0, 360.0) - 180.0


def _crossings(f, L, Lfun=None):
    """Gain crossovers (Hz) and signed margins; refined by Brent's method when ``Lfun`` given."""
    from scipy.optimize import brentq

    mag = np.abs(L)
    out = []
    for i in np.where(np.diff(np.sign(np.log(mag))) != 0)[0]:
        if Lfun is not None:
            g = lambda lf: float(np.log(np.abs(Lfun(np.exp(lf)))))  # noqa: E731
            fc = float(np.exp(brentq(g, np.log(f[i]), np.log(f[i + 1]), xtol=1e-12)))
            Lc = complex(Lfun(fc))
        else:
            t = -np.log(mag[i]) / (np.log(mag[i + 1]) - np.log(mag[i]))
            fc = float(np.exp(np.log(f[i]) + t * (np.log(f[i + 1]) - np.log(f[i]))))
            Lc = L[i] * (L[i + 1] / L[i]) ** t
        out.append((fc, float(signed_phase_margin(Lc))))
    return out


def _grid(models, f=None, n=1500):
    """Log grid plus dense points around each plant's first natural frequency (Hz)."""
    f = np.geomspace(0.05, 5000.0, n) if f is None else np.asarray(f, float)
    extra = [m.natural_frequency() * np.linspace(0.8, 1.2, 801) for m in models]
    return np.unique(np.concatenate([f, *extra]))


def servo_margins(model, axis: AxisDesign, freq_hz=None, refine: bool = True) -> dict:
    """Margins of one loop (see the module docstring).

    Parameters
    ----------
    model : BallScrewModel
        Plant at one (mass, position).
    axis : AxisDesign
        Axis controller.
    freq_hz : array_like, optional
        Grid (Hz); default 0.05-5000 Hz, 3000 points plus 801 around the plant resonance.
    refine : bool
        Refine each gain crossover by Brent's method (else log-linear interpolation).

    Returns
    -------
    dict
        ``stable``, ``phase_margin_deg`` (signed, smallest), ``crossovers`` ([f Hz, PM deg]),
        ``delay_margin_s``, ``peak_sensitivity``, ``peak_complementary``,
        ``noise_to_torque_Nm_per_um`` (peak), ``slowest_pole_per_s`` (real part, 1/s),
        ``slowest_time_constant_s``.
    """
    f = _grid([model], None if freq_hz is None else freq_hz, n=3000)
    L = loop_gain(model, axis, f)
    cl = closed_loop(model, axis)
    poles = lti.poles(cl)
    stable = bool(np.all(poles.real < 0))
    cr = _crossings(f, L, (lambda x: loop_gain(model, axis, [x])[0]) if refine else None)
    dm = [np.radians(np.mod(pm, 360.0)) / (2 * np.pi * fc) for fc, pm in cr]
    # reference-to-F1 closed loop = -(noise on x2 to F1); torque = F1 / n
    nt = lti.freq_response(cl[4, 0], 2 * np.pi * f)[:, 0, 0] / model.n
    slow = float(np.max(poles.real))
    return {"stable": stable,
            "phase_margin_deg": float(min((pm for _, pm in cr), key=abs)) if cr else float("inf"),
            "crossovers": [[fc, pm] for fc, pm in cr],
            "delay_margin_s": float(min(dm)) if (dm and stable) else (0.0 if not stable else float("inf")),
            "peak_sensitivity": float(np.max(np.abs(1 / (1 + L)))),
            "peak_complementary": float(np.max(np.abs(L / (1 + L)))),
            "noise_to_torque_Nm_per_um": float(np.max(np.abs(nt))) * 1e-6,
            "slowest_pole_per_s": slow,
            "slowest_time_constant_s": float(-1.0 / slow) if slow < 0 else float("inf")}


def grid_margins(spec, axis_at, masses, positions, freq_hz=None) -> dict:
    """:func:`servo_margins` over a (mass, position) grid.

    Parameters
    ----------
    spec : BallScrewSpec
    axis_at : callable
        ``axis_at(mass, position) -> AxisDesign`` (a fixed controller ignores both).
    masses, positions : array_like
        Grid (kg, m).

    Returns
    -------
    dict
        ``all_stable``; worst ``peak_sensitivity``, ``phase_margin_deg`` (smallest signed),
        ``delay_margin_s`` over the stable points; ``stable`` map (mass x position) and the
        per-point ``peak_sensitivity`` map.
    """
    f = freq_hz
    st, ms, pm, dm = [], [], [], []
    for m in masses:
        rs, rm = [], []
        for c in positions:
            mod = ballscrew_model(spec, c, m)
            r = servo_margins(mod, axis_at(m, c), _grid([mod], f, n=1200), refine=False)
            rs.append(r["stable"])
            rm.append(r["peak_sensitivity"])
            if r["stable"]:
                pm.append(r["phase_margin_deg"])
                dm.append(r["delay_margin_s"])
        st.append(rs)
        ms.append(rm)
    st = np.array(st)
    msa = np.array(ms)
    return {"all_stable": bool(st.all()), "fraction_stable": float(st.mean()),
            "worst_peak_sensitivity": float(msa[st].max()) if st.any() else float("inf"),
            "worst_phase_margin_deg": float(min(pm)) if pm else float("nan"),
            "worst_delay_margin_s": float(min(dm)) if dm else 0.0,
            "masses_kg": [float(x) for x in masses], "positions_m": [float(x) for x in positions],
            "stable": st.tolist(), "peak_sensitivity": msa.tolist()}


def mass_tolerance(spec, sched, masses, positions, with_ppi: AxisDesign | None = None,
                   n_bisect: int = 14) -> dict:
    """Mass-estimate error a scheduled controller tolerates (stability), worst over the range.

    Parameters
    ----------
    spec : BallScrewSpec
    sched : ScheduledLoopShaping
        Scheduled controller; the estimate ``m_hat`` stays inside its mass grid.
    masses, positions : array_like
        True masses (kg) and positions (m) checked.
    with_ppi : AxisDesign, optional
        Add this P-PI in parallel (the hybrid).
    n_bisect : int
        Bisection steps per side.

    Returns
    -------
    dict
        ``over_percent`` / ``under_percent``: the largest over-/underestimate (% of the true
        mass) tolerated at *every* checked point (limited by the scheduled range where the
        loop is stable up to its edge: ``*_limited_by_grid``); ``worst_point``; per-point
        ``over_map`` / ``under_map`` (%).
    """
    from rotorlab.machining.ballscrew.control import hybrid

    lo_g, hi_g = float(sched.masses[0]), float(sched.masses[-1])

    def ok(m, c, mh):
        a = sched.axis(mh, c)
        a = hybrid(with_ppi, a) if with_ppi is not None else a
        return lti.is_stable(closed_loop(ballscrew_model(spec, c, m), a))

    def edge(m, c, end):
        if ok(m, c, end):
            return end, True
        good, bad = m, end
        for _ in range(n_bisect):
            mid = 0.5 * (good + bad)
            good, bad = (mid, bad) if ok(m, c, mid) else (good, mid)
        return good, False

    over, under = np.zeros((len(masses), len(positions))), np.zeros((len(masses), len(positions)))
    lim_o, lim_u = True, True
    for i, m in enumerate(masses):
        for j, c in enumerate(positions):
            if not ok(m, c, m):
                over[i, j] = under[i, j] = np.nan
                continue
            e, g1 = edge(m, c, hi_g)
            over[i, j] = 100 * (e / m - 1)
            lim_o &= g1 or m >= hi_g
            e, g2 = edge(m, c, lo_g)
            under[i, j] = 100 * (1 - e / m)
            lim_u &= g2 or m <= lo_g
    # at the grid edge no error in that direction is possible: exclude those points
    o_valid = over[np.asarray(masses)[:, None].repeat(len(positions), 1) < hi_g]
    u_valid = under[np.asarray(masses)[:, None].repeat(len(positions), 1) > lo_g]
    io = np.unravel_index(np.nanargmin(np.where(np.asarray(masses)[:, None] < hi_g, over, np.inf)),
                          over.shape)
    return {"over_percent": float(np.nanmin(o_valid)) if o_valid.size else float("nan"),
            "under_percent": float(np.nanmin(u_valid)) if u_valid.size else float("nan"),
            "over_limited_by_grid": bool(lim_o), "under_limited_by_grid": bool(lim_u),
            "worst_point": {"mass_kg": float(masses[io[0]]), "position_m": float(positions[io[1]])},
            "masses_kg": [float(x) for x in masses], "positions_m": [float(x) for x in positions],
            "over_map": over.tolist(), "under_map": under.tolist()}


def tune_ppi(spec, cspec, target_ms: float = 1.7, masses=None, positions=None,
             kp2_grid=None, freq_hz=None) -> dict:
    """Cascade P-PI gains for a stated peak sensitivity over the (mass, position) range.

    The velocity-loop integral corner is kept at the thesis ratio ``K_i / K_p2``; for each
    ``K_p2`` on a log grid the outer gain ``K_p1'`` (1/s) is the largest with every grid loop
    stable and ``max Ms <= target_ms`` (bisection), and the ``K_p2`` with the largest
    ``K_p1'`` (position bandwidth) is chosen.

    Parameters
    ----------
    spec : BallScrewSpec
    cspec : BallScrewControlSpec
        Thesis gains (the comparison and the integral ratio).
    target_ms : float
        Peak sensitivity (-), 1.5-2 in industry (thesis sec. 6.5.1).
    masses, positions : array_like, optional
        Range checked; default the scheduling grid's ends and middle.
    kp2_grid : array_like, optional
        Velocity gains tried (N s/m).

    Returns
    -------
    dict
        ``kp1_outer_per_s``, ``kp2_N_s_per_m``, ``ki_N_per_m``, ``kp_position_N_per_m``
        (= K_p1' K_p2, the thesis's K_p1 reading), ``worst_ms``, ``target_ms`` and
        ``thesis`` (the thesis gains' worst Ms over the same range).

    Raises
    ------
    ParameterError
        If ``target_ms`` is not in (1, 10] or no gain meets it.
    """
    if not (1.0 < target_ms <= 10.0):
        raise ParameterError(message("'target_ms'", "in (1, 10] (1.5-2 in industry)", target_ms,
                                     "use e.g. 1.7."))
    mg, pg = cspec.mass_grid, cspec.position_grid
    masses = [mg[0], 0.5 * (mg[0] + mg[-1]), mg[-1]] if masses is None else masses
    positions = [pg[0], 0.35, 0.6, pg[-1]] if positions is None else positions
    models = [ballscrew_model(spec, c, m) for m in masses for c in positions]
    f = _grid(models, freq_hz)
    frs = []
    for mod in models:
        H = lti.freq_response(mod.state_space(), 2 * np.pi * f)[:, :, 0]
        frs.append((H[:, 1], H[:, 2]))                      # x2 and v1 per F1
    ratio = cspec.ki_velocity / cspec.kp_velocity
    s = 2j * np.pi * f

    def worst(kp1, kp2):
        ki = ratio * kp2
        C = kp2 + ki / s
        w = 0.0
        for gx, gv in frs:
            w = max(w, float(np.max(np.abs(1 / (1 + C * (kp1 * gx + gv))))))
        return w

    def stable(kp1, kp2):
        ax = AxisDesign("P-PI", lti.as_ss(pid.cascade_ppi_ss(kp1, kp2, ratio * kp2)))
        return all(lti.is_stable(closed_loop(mod, ax)) for mod in models)

    kp2s = np.geomspace(3e3, 3e5, 9) if kp2_grid is None else np.asarray(kp2_grid, float)
    best = None
    for kp2 in kp2s:
        lo, hi = 1e-2, 1e4
        if not (stable(lo, kp2) and worst(lo, kp2) <= target_ms):
            continue
        for _ in range(30):
            mid = np.sqrt(lo * hi)
            lo, hi = (mid, hi) if (worst(mid, kp2) <= target_ms and stable(mid, kp2)) else (lo, mid)
        if best is None or lo > best[0]:
            best = (lo, kp2)
    if best is None:
        raise ParameterError(message("The P-PI tuning", f"some gain with Ms <= {target_ms:g} "
                                     "over the range", "none on the K_p2 grid",
                                     "raise target_ms or widen kp2_grid."))
    kp1, kp2 = best
    thesis_kp1 = cspec.kp_position / cspec.kp_velocity
    return {"kp1_outer_per_s": float(kp1), "kp2_N_s_per_m": float(kp2),
            "ki_N_per_m": float(ratio * kp2), "kp_position_N_per_m": float(kp1 * kp2),
            "worst_ms": worst(kp1, kp2), "target_ms": float(target_ms),
            "thesis": {"kp1_outer_per_s": thesis_kp1, "kp2_N_s_per_m": cspec.kp_velocity,
                       "worst_ms": worst(thesis_kp1, cspec.kp_velocity),
                       "stable": stable(thesis_kp1, cspec.kp_velocity)}}


class LoopBode(Result):
    """Loop gain, S, T and noise-to-torque of several controllers at one plant.

    Variables over ``(controller, freq_hz)``: ``L_mag``, ``L_phase_deg`` (unwrapped),
    ``S_mag``, ``T_mag``, ``noise_to_torque_Nm_per_um``.
    """

    def summary(self) -> dict:
        d = self.data
        return {str(c): {"peak_T": float(d["T_mag"].sel(controller=c).max()),
                         "peak_noise_to_torque_Nm_per_um":
                             float(d["noise_to_torque_Nm_per_um"].sel(controller=c).max())}
                for c in d["controller"].values}

    def plot(self, ax=None):
        import matplotlib.pyplot as plt

        if ax is None:
            _, ax = plt.subplots(2, 2, figsize=(11, 7))
        ax = np.asarray(ax).ravel()
        d = self.data
        f = d["freq_hz"].values
        for i, c in enumerate(d["controller"].values):
            s = d.sel(controller=c)
            col = f"C{i}"                                # one colour per controller
            ax[0].loglog(f, s["L_mag"], color=col, label=str(c), lw=0.9)
            ax[1].semilogx(f, s["L_phase_deg"], color=col, lw=0.9)
            ax[2].loglog(f, s["S_mag"], color=col, lw=0.9)
            ax[2].loglog(f, s["T_mag"], "--", color=col, lw=0.9)
            ax[3].loglog(f, s["noise_to_torque_Nm_per_um"], color=col, lw=0.9)
        ax[0].axhline(1.0, color="k", lw=0.5)
        ax[0].set_ylabel("|L|")
        ax[0].legend(fontsize=7)
        for y in (-180, -540):
            ax[1].axhline(y, color="k", lw=0.5)
        ax[1].set_ylabel("phase of L (deg)")
        ax[2].set_ylabel("|S| (solid), |T| (dashed)")
        ax[3].set_ylabel("encoder noise -> torque (N m/um)")
        for a in ax:
            a.set_xlabel("frequency (Hz)")
        return ax


def loop_bode(model, axes, freq_hz=None) -> LoopBode:
    """:class:`LoopBode` of the axis controllers ``axes`` on ``model``."""
    import xarray as xr

    f = np.geomspace(0.5, 3000.0, 1200) if freq_hz is None else np.asarray(freq_hz, float)
    Lm, Lp, S, T, N = [], [], [], [], []
    for a in axes:
        L = loop_gain(model, a, f)
        Lm.append(np.abs(L))
        Lp.append(np.degrees(np.unwrap(np.angle(L))))
        S.append(np.abs(1 / (1 + L)))
        T.append(np.abs(L / (1 + L)))
        cl = closed_loop(model, a)
        N.append(np.abs(lti.freq_response(cl[4, 0], 2 * np.pi * f)[:, 0, 0]) / model.n * 1e-6)
    dims = ("controller", "freq_hz")
    return LoopBode(xr.Dataset({"L_mag": (dims, np.array(Lm)), "L_phase_deg": (dims, np.array(Lp)),
                                "S_mag": (dims, np.array(S)), "T_mag": (dims, np.array(T)),
                                "noise_to_torque_Nm_per_um": (dims, np.array(N))},
                               coords={"controller": [a.name for a in axes], "freq_hz": f}))
