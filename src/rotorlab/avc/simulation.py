"""Sampled-loop simulations of the chapter-5 rotor: open loop, feedback, AFFC, hybrid.

The continuous reduced plant (:mod:`rotorlab.avc.plant`) runs under a discrete
controller at ``fs`` with a zero-order hold (:func:`rotorlab.control.discrete.simulate_loop`);
the disturbances are the unbalance (eq 5.11), the coupling misalignment (eq 5.1b) and an
optional crack-equivalent 2X force, for a speed profile with the 20 -> 25 Hz ramp.

Schemes (:func:`simulate_avc`): open loop; feedback only (the mu or derivative controller);
the conventional AFFC of Figure 5.2a (eq 5.16, fixed frequency, or eq 5.17-5.19 tracking);
the hybrid of Figure 5.2b / 5.9: feedback plus the multi-harmonic AFFC restarted by the
Figure 5.6 supervisor (ANF change detection + Goertzel refinement,
:class:`rotorlab.control.estimators.FeedforwardSupervisor`).  Two additions to Figure 5.6,
both switchable in :class:`~rotorlab.avc.design.AvcSpec`: the ANF and the Goertzel
record see the *estimated disturbance* ``e - g * u_ff`` (``g`` the discrete loop model), so a
converged canceller does not blind the change detector; and a low-pass in front of the ANF
keeps it on 1X when the misalignment 2X dominates.

Also: :func:`harmonic_amplitudes`, :func:`control_spectrum` (measurements) and
:func:`robust_grid_simulation` (the hybrid on rebuilt plants over the stiffness range).
"""

from __future__ import annotations

from typing import Literal

import numpy as np

from rotorlab.avc.design import UM, AvcSpec, _sampled_plant, closed_loop_plant_d
from rotorlab.avc.plant import (
    RotorPlant,
    build_rotor_plant,
    misalignment_force,
    unbalance_force_signal,
)
from rotorlab.core.errors import ParameterError, UnstableError, message

__all__ = ["simulate_avc", "harmonic_amplitudes", "control_spectrum", "robust_grid_simulation"]


def robust_grid_simulation(spec: AvcSpec, Kd, mode: str = "hybrid", n_grid: int = 3,
                           t_end_s: float = 8.0) -> dict:
    """Time simulation of the controlled rotor on a grid of the support-stiffness range.

    The controllers (feedback ``Kd`` and, for the hybrid, the canceller tuned on the
    *nominal* plant) run on plants rebuilt at each grid point (own modes, ``n_modes + 4``
    modes: spill-over included) at the steady speed with unbalance and misalignment.

    Returns
    -------
    dict
        ``grid``; ``diverged`` (list of bool: UnstableError raised); ``reduction_db`` (1X at
        disk 1 over the last 2 s relative to the open loop of the same plant, dB);
        ``all_bounded``.
    """
    import itertools

    lo, hi = spec.plant.stiffness_range
    nominal = build_rotor_plant(spec.plant)
    pspec = spec.plant.replace(n_modes=spec.plant.n_modes + 4)
    out = {"grid": [], "diverged": [], "reduction_db": []}
    for g in itertools.product(np.linspace(lo, hi, n_grid), repeat=len(spec.plant.uncertain_supports)):
        pl = build_rotor_plant(pspec, support_scale=g)
        out["grid"].append([float(v) for v in g])
        try:
            r = simulate_avc(spec, mode, Kd, pl, t_end_s=t_end_s, ramp=False,
                             tuning_plant=nominal)
            o = simulate_avc(spec, "open", None, pl, t_end_s=t_end_s, ramp=False)
        except UnstableError:
            out["diverged"].append(True)
            out["reduction_db"].append(None)
            continue
        a = harmonic_amplitudes(r.data["y"].values[:, 0], spec.fs_hz, spec.speed_hz, (1,),
                                t_end_s - 2.0)[0]
        a0 = harmonic_amplitudes(o.data["y"].values[:, 0], spec.fs_hz, spec.speed_hz, (1,),
                                 t_end_s - 2.0)[0]
        out["diverged"].append(False)
        out["reduction_db"].append(float(20 * np.log10(max(a, 1e-300) / a0)))
    out["all_bounded"] = not any(out["diverged"])
    return out


# ------------------------------------------------------------------------ simulation
def _disturbances(spec: AvcSpec, t, misalignment: bool, crack: bool):
    prof = spec.speed_profile
    fu = unbalance_force_signal(t, prof, spec.unbalance_me)
    if crack and spec.crack_force > 0:
        # crack-equivalent 2X force at the unbalance station (breathing crack, see module doc)
        _, th = _angle(t, prof)
        fu = fu + spec.crack_force * np.cos(2 * th)
    fc = (misalignment_force(t, prof, spec.plant.misalignment_force,
                             spec.plant.misalignment_harmonics, spec.plant.weights,
                             plane=spec.plant.plane) if misalignment else np.zeros_like(t))
    return np.vstack([fu, fc])


def _angle(t, prof):
    f = prof(t)
    dt = np.diff(t, prepend=t[0])
    return f, 2 * np.pi * np.cumsum(f * dt)


def _filtered_supervisor_class():
    from rotorlab.control.estimators import FeedforwardSupervisor

    class _Filtered(FeedforwardSupervisor):
        """Figure 5.6 supervisor whose ANF and Goertzel record see the *estimated disturbance*.

        ``d_hat(n) = e(n) - (g * u_ff)(n)`` removes the canceller's own contribution through
        the discrete loop model ``g`` (internal-model disturbance estimate), so that the
        converged canceller does not blind the change detector; an optional low-pass keeps
        the ANF on 1X when 2X dominates.
        """

        def __init__(self, *a, lowpass=None, model=None, smoothing=0.0, **kw):
            super().__init__(*a, **kw)
            self._alpha = 0.0 if smoothing <= 0 else float(np.exp(-1.0 / (smoothing * self.fs)))
            self._fs_smooth = None
            self._sos = lowpass
            self._zi = None if lowpass is None else np.zeros((lowpass.shape[0], 2))
            self._model = model
            if model is not None:
                self._mA, self._mB, self._mC = (np.asarray(getattr(model, k), float)
                                                for k in "ABC")
                self._mx = np.zeros(self._mA.shape[0])

        def estimator_input(self, e):
            ef = e
            if self._model is not None:
                ef -= float(self._mC[0] @ self._mx)
            if self._sos is not None:
                from scipy.signal import sosfilt

                out, self._zi = sosfilt(self._sos, [ef], zi=self._zi)
                ef = float(out[0])
            return ef

        def track_frequency(self, f_raw):
            if self._fs_smooth is None:
                self._fs_smooth = f_raw
            self._fs_smooth = self._alpha * self._fs_smooth + (1 - self._alpha) * f_raw
            return self._fs_smooth

        def after_control(self, u):
            if self._model is not None:
                self._mx = self._mA @ self._mx + self._mB[:, 0] * u

    return _Filtered


class _Hybrid:
    """u = K_fb(e) + u_ff(e), e in um; K_fb discrete (positive interconnection)."""

    def __init__(self, Kd, ff):
        from rotorlab.control.discrete import DiscreteLTIController

        self.fb = None if Kd is None else DiscreteLTIController(Kd)
        self.ff = ff
        self.states = []

    def step(self, y):
        e = UM * float(y)
        u = 0.0 if self.fb is None else float(self.fb.step(e))
        if self.ff is not None:
            out = self.ff.step(e)
            if isinstance(out, tuple):
                u += out[0]
                self.states.append(out[1])
            else:
                u += out
        return u


def _affc(spec: AvcSpec, plant: RotorPlant, Kd, freq_hz, harmonics, track=False):
    """Fixed-frequency (or tracking) multi-harmonic AFFC tuned on the loop at ``freq_hz``."""
    import control
    from rotorlab.control.adaptive import (
        AdaptiveFeedforward,
        frequency_gain_guess,
        lms_max_step,
        plant_response,
    )

    fs = spec.fs_hz
    if Kd is None:
        g = UM * _sampled_plant(plant, fs)[0, plant.input_names.index("i")]
    else:
        g = closed_loop_plant_d(plant, Kd)
    g = control.ss(g)
    hs = tuple(harmonics)
    G = np.array([plant_response(g, h * freq_hz) for h in hs])
    ph = np.angle(G)
    mu = spec.affc_mu_factor * lms_max_step(g, fs, freq_hz, ph, hs)
    mu_f = 0.0
    if track:
        amp = spec.unbalance_me * (2 * np.pi * freq_hz) ** 2 * 0.01   # A of current, rough
        mu_f = frequency_gain_guess(float(mu[0]), float(abs(G[0])), max(amp, 1e-3), fs)
    affc = AdaptiveFeedforward(fs, freq_hz, mu, ph, harmonics=hs, mu_freq=mu_f)

    def phase_fn(f):
        return np.angle([plant_response(g, h * f) for h in hs])

    return affc, phase_fn, g


def simulate_avc(spec: AvcSpec, mode: Literal["open", "feedback", "affc", "affc_tracking",
                                              "hybrid"],
                 Kd=None, plant: RotorPlant | None = None, *, t_end_s: float | None = None,
                 misalignment: bool = True, crack: bool = False, ramp: bool = True,
                 design_freq_hz: float | None = None, actual_speed_hz: float | None = None,
                 seed: int = 0, tuning_plant: RotorPlant | None = None):
    """Sampled simulation of the rotor with one of the control schemes.

    Parameters
    ----------
    spec : AvcSpec
        Study configuration.
    mode : str
        ``"open"``; ``"feedback"`` (``Kd`` only); ``"affc"`` (conventional fixed-frequency
        AFFC at ``design_freq_hz``, feedback ``Kd`` if given); ``"affc_tracking"`` (eq 5.17-5.19
        frequency tracking); ``"hybrid"`` (``Kd`` + Figure 5.6 supervisor with the AFFC of
        ``spec.harmonics``).
    Kd : control.LTI or None
        Discrete feedback controller (um -> A, positive interconnection), dt = 1/fs.
    plant : RotorPlant or None
        The plant (default: built from ``spec.plant``).
    t_end_s : float or None
        Duration (s), default ``spec.t_end_s``.
    misalignment, crack, ramp : bool
        Include the misalignment forces, the crack-equivalent 2X force, the speed ramp.
    design_freq_hz : float or None
        AFFC design frequency (Hz), default ``spec.speed_hz``.
    actual_speed_hz : float or None
        Constant actual speed (Hz) when ``ramp`` is False (default ``spec.speed_hz``).
    seed : int
        Sensor-noise seed.
    tuning_plant : RotorPlant or None
        Plant the canceller is tuned on (plant phase, step size); default ``plant``.  Pass the
        nominal plant to test a controller on a perturbed one.

    Returns
    -------
    LoopResult
        With attrs ``mode``; for the hybrid also ``supervisor_restarts``.
    """
    from rotorlab.control.actuator import actuator_preset
    from rotorlab.control.discrete import simulate_loop
    from rotorlab.control.estimators import AdaptiveNotchFilter

    plant = build_rotor_plant(spec.plant) if plant is None else plant
    fs = spec.fs_hz
    T = spec.t_end_s if t_end_s is None else float(t_end_s)
    if not ramp:
        f0 = spec.speed_hz if actual_speed_hz is None else float(actual_speed_hz)
        spec = spec.replace(speed_hz=f0, ramp_to_hz=f0, ramp_start_s=0.0, ramp_end_s=0.0,
                            t_end_s=max(T, 1e-9))
    else:
        spec = spec.replace(t_end_s=max(T, spec.ramp_end_s))
    fdes = spec.speed_hz if design_freq_hz is None else float(design_freq_hz)
    tune = plant if tuning_plant is None else tuning_plant
    ff = None
    if mode in ("affc", "affc_tracking"):
        ff, _, _ = _affc(spec, tune, Kd, fdes, (1,), track=(mode == "affc_tracking"))
    elif mode == "hybrid":
        affc, phase_fn, gmodel = _affc(spec, tune, Kd, fdes, spec.harmonics)
        anf = AdaptiveNotchFilter(fs, fdes, xi=0.1, gamma=20.0)
        sos = None
        if spec.anf_lowpass_hz is not None:
            from scipy.signal import butter

            sos = butter(4, min(spec.anf_lowpass_hz, 0.45 * fs), fs=fs, output="sos")
        ff = _filtered_supervisor_class()(
            affc, anf, window=int(round(spec.supervisor_window_s * fs)),
            change_threshold_hz=spec.change_threshold_hz,
            record_length=int(round(spec.supervisor_record_s * fs)), plant_phase_fn=phase_fn,
            lowpass=sos, model=gmodel if spec.disturbance_estimate else None,
            smoothing=spec.anf_smoothing_s)
    elif mode not in ("open", "feedback"):
        raise ParameterError(message("The simulation 'mode'", "'open', 'feedback', 'affc', "
                                     "'affc_tracking' or 'hybrid'", mode, "pick one of these."))
    if mode == "open":
        Kd = None
    ctrl = _Hybrid(Kd, ff)
    n = int(round(T * fs)) * spec.substeps
    t_fine = np.arange(n) / (fs * spec.substeps)
    w = _disturbances(spec, t_fine, misalignment, crack)
    ilim = (spec.current_limit if spec.current_limit is not None
            else actuator_preset(spec.plant.actuator_preset).i_max)
    res = simulate_loop(plant.sys, ctrl, fs, T, control_inputs=(0,), measured_outputs=(0,),
                        disturbance=w, substeps=spec.substeps, u_limits=(-ilim, ilim),
                        noise_std=spec.noise_um / UM, seed=seed)
    res.data.attrs["mode"] = mode
    res.data["speed_hz"] = ("time_s", spec.speed_profile(res.data["time_s"].values))
    if mode == "hybrid":
        res.data.attrs["supervisor_restarts"] = [[int(a), float(b)] for a, b in ff.restarts]
    return res


def harmonic_amplitudes(y, fs, freq_hz, harmonics=(1, 2, 3), t0: float = 0.0,
                        t1: float | None = None):
    """Amplitudes of the harmonics of ``freq_hz`` in ``y`` over ``[t0, t1)`` by least squares.

    Parameters
    ----------
    y : array_like of shape (n_time,)
        Signal sampled at ``fs`` from t = 0.
    fs : float
        Sample rate (Hz).
    freq_hz : float
        Fundamental (Hz).
    harmonics : sequence of int
    t0, t1 : float
        Window (s).

    Returns
    -------
    ndarray of shape (n_harmonics,)
        Amplitudes (units of y).

    Examples
    --------
    >>> t = np.arange(0, 1, 1 / 200)
    >>> a = harmonic_amplitudes(2 * np.cos(2 * np.pi * 20 * t) + 0.5 * np.sin(2 * np.pi * 40 * t),
    ...                         200.0, 20.0, (1, 2))
    >>> np.round(a, 9).tolist()
    [2.0, 0.5]
    """
    y = np.asarray(y, float)
    t = np.arange(y.size) / fs
    sel = (t >= t0) & (t < (t[-1] + 1 / fs if t1 is None else t1))
    tt, yy = t[sel], y[sel]
    cols = [np.ones_like(tt)]
    for h in harmonics:
        cols += [np.cos(2 * np.pi * h * freq_hz * tt), np.sin(2 * np.pi * h * freq_hz * tt)]
    X = np.column_stack(cols)
    c, *_ = np.linalg.lstsq(X, yy, rcond=None)
    return np.hypot(c[1::2], c[2::2])


def control_spectrum(u, fs, t0: float = 0.0):
    """One-sided amplitude spectrum of ``u`` from ``t0`` (Hann window, amplitude-corrected).

    Returns
    -------
    freqs_hz : ndarray
    amplitude : ndarray
        Sinusoid amplitude at each bin (units of u).
    """
    u = np.asarray(u, float)[int(round(t0 * fs)):]
    win = np.hanning(u.size)
    X = np.fft.rfft((u - u.mean()) * win)
    return np.fft.rfftfreq(u.size, 1 / fs), 2 * np.abs(X) / win.sum()
