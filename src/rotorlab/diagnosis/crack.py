"""Crack detection from run-ups (thesis sections 3.4-3.8): regions, switching control, detector.

The thesis's idea: a breathing crack makes the shaft stiffness vary at twice the spin speed, so
during a run-up the 2X (and kX) forcing excites mode ``i`` when the spin passes
``f_i / k``. In the pre-resonance region II (spin between about half the first critical and the
first critical) a healthy rotor responds at 1X only, a cracked one also near its criticals.
The switching control of section 3.6 reverses the sign of the vibration-suppressing feedback in
region II, which lowers the damping there and makes those resonances larger.

Pipeline (every step works on a measured record as well as on our simulations):

* :func:`runup_regions` - regions I/II/III from the critical speeds and the speed record
  (not from fixed times);
* :func:`design_controller` - loop-shaping velocity feedback through the actuator at disk 1,
  designed on the linear DMSDM plant with python-control; both signs are checked stable;
* :func:`region_features` - the crack indicators from the region-II STFT: line amplitudes
  relative to 1X, and (the default detector's) the power along 2X/3X near the instants they
  cross each critical relative to the measured noise floor (:func:`crossing_features`);
* :class:`CrackDetector` - the first one-class detector on the line-over-noise-floor
  features (kept for comparison; its healthy scores grow with the sensor's SNR); the bundled
  detector is :class:`rotorlab.diagnosis.line_ratio.LineRatioDetector`;
* :func:`make_runup_dataset` - simulated healthy/cracked run-ups through the sweep engine.

References: Silani et al. (2013) for STFT of cracked run-ups; Mayes & Davies (1984) for the
breathing law; Papadopoulos & Dimarogonas (1987) for the depth -> compliance law
(:mod:`rotorlab.rotor.crack`).
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path

import numpy as np

from rotorlab.core.errors import ParameterError, SignalError, message
from rotorlab.data import path as data_path

__all__ = ["RunupRegions", "runup_regions", "model_criticals_hz", "ControllerDesign",
           "design_controller", "region_features", "crossing_features", "FEATURES",
           "DEFAULT_FEATURES", "CrackDetector", "estimate_criticals", "ball_bearing_criticals_hz",
           "prepare_signal", "default_detector_path", "DEFAULT_RTOL"]

#: Feature names, in column order of the feature matrices: four region-II line amplitudes
#: relative to 1X (the first detector) and four crossing local SNRs (the default detector).
FEATURES = ("crit1_over_1x_db", "crit2_over_1x_db", "order2_over_1x_db", "order3_over_1x_db",
            "x2c1_snr_db", "x2c2_snr_db", "x3c1_snr_db", "x3c2_snr_db")
#: Features of the default detector: kX-band power over the measured noise floor near the
#: instants where the 2X/3X lines cross the criticals (see :func:`region_features`).
DEFAULT_FEATURES = ("x2c1_snr_db", "x2c2_snr_db", "x3c1_snr_db", "x3c2_snr_db")
#: Loosest solver tolerance whose features agree with rtol 1e-9 (see the diagnosis report).
DEFAULT_RTOL = 1e-4


# -- regions -----------------------------------------------------------------------------------
@dataclass(frozen=True)
class RunupRegions:
    """Regions of a run-up (thesis section 3.4), as time intervals (s).

    Attributes
    ----------
    t_ii_start, t_ii_end : float
        Start and end of region II (s); region I is before, region III after.
    t_end : float
        End of the record (s).
    criticals_hz : tuple of float
        Critical frequencies used (Hz), ascending.
    crossings_s : dict
        ``"k<order>_c<i>"`` -> time at which spin = critical_i / order (s), for orders 2, 3.
    """

    t_ii_start: float
    t_ii_end: float
    t_end: float
    criticals_hz: tuple[float, ...]
    crossings_s: dict = field(default_factory=dict)

    def label(self, t):
        """Region number (1, 2, 3) of each time in ``t`` (s)."""
        t = np.asarray(t, float)
        return np.where(t < self.t_ii_start, 1, np.where(t < self.t_ii_end, 2, 3))


def _first_time_reaching(t, speed, level):
    idx = np.nonzero(speed >= level)[0]
    if idx.size == 0:
        return None
    i = int(idx[0])
    if i == 0:
        return float(t[0])
    s0, s1 = speed[i - 1], speed[i]
    return float(t[i - 1] + (level - s0) / (s1 - s0) * (t[i] - t[i - 1]))


def runup_regions(time_s, speed_hz, criticals_hz, *, start_factor: float = 0.9) -> RunupRegions:
    """Regions I/II/III of a run-up from the critical frequencies and the speed record.

    Region II (pre-resonance) starts when the spin first reaches ``start_factor * f1 / 2`` and
    ends when it reaches ``(f_last / 2 + f1) / 2``, halfway between half the highest critical
    used and the first critical (so that it covers ``f_i / 2`` of all criticals used and stops
    before the 1X line reaches the first resonance). With the thesis's 34.75 / 45.54 Hz and
    4 Hz/s this gives 3.9-7.2 s (thesis: about 4-7.5 s).

    Parameters
    ----------
    time_s : array_like of shape (n,)
        Sample times (s), increasing.
    speed_hz : array_like of shape (n,)
        Spin speed (Hz).
    criticals_hz : sequence of float
        Critical frequencies (Hz); the lowest two are used (one is enough).
    start_factor : float
        Fraction of half the first critical at which region II starts (-).

    Returns
    -------
    RunupRegions

    Raises
    ------
    SignalError
        The speed never reaches the end of region II (the record does not pass the criticals'
        halves), or fewer than one positive critical.

    Examples
    --------
    >>> t = np.linspace(0, 15, 1501)
    >>> r = runup_regions(t, 4.0 * t, [34.75, 45.54])
    >>> round(r.t_ii_start, 2), round(r.t_ii_end, 2)
    (3.91, 7.19)
    """
    t = np.asarray(time_s, float)
    sp = np.maximum.accumulate(np.asarray(speed_hz, float))
    crit = np.sort(np.asarray([c for c in np.atleast_1d(criticals_hz) if c > 0], float))[:2]
    if crit.size == 0:
        raise SignalError(message("The critical frequencies", "at least one positive value (Hz)",
                                  list(np.atleast_1d(criticals_hz)), "give --criticals 34,46."))
    f1, fl = float(crit[0]), float(crit[-1])
    lo, hi = start_factor * f1 / 2.0, (fl / 2.0 + f1) / 2.0
    t0, t1 = _first_time_reaching(t, sp, lo), _first_time_reaching(t, sp, hi)
    if t0 is None or t1 is None:
        raise SignalError(message(
            "The speed channel", f"to reach {hi:.1f} Hz (between half the criticals "
            f"{', '.join(f'{c:.1f}' for c in crit)} Hz and the first critical)",
            f"a maximum of {float(sp.max()):.2f} Hz", "record a run-up through the first "
            "critical speed, or check the speed units/pulses per revolution."))
    cross = {}
    for k in (2, 3):
        for i, c in enumerate(crit):
            tc = _first_time_reaching(t, sp, c / k)
            if tc is not None:
                cross[f"k{k}_c{i + 1}"] = tc
    return RunupRegions(t0, t1, float(t[-1]), tuple(float(c) for c in crit), cross)


def ball_bearing_criticals_hz(dm_spec, bearing, n: int = 2, iterations: int = 3) -> np.ndarray:
    """Critical speeds of the DMSDM with the ball bearing linearised at its static load (Hz).

    The bearing-2 reaction under gravity is taken from the linear model, the Hertzian
    bearing's static deflection under it (:func:`rotorlab.rotor.bearing.static_deflection`),
    and its tangent stiffness along the load (central difference of the continuous
    load-distribution law) replaces k5; repeated ``iterations`` times (the reaction depends
    weakly on k5). Vertical plane.
    """
    from rotorlab.rotor.bearing import load_for_deflection_continuous, static_deflection
    from rotorlab.rotor.dmsdm import natural_frequencies_hz, plane_matrices

    spec = dm_spec
    for _ in range(iterations):
        M, _, K = plane_matrices(spec)
        q = np.linalg.solve(K, -9.81 * np.diag(M))
        load = abs(spec.k5 * (q[3] - q[4]))
        d = float(abs(static_deflection(load, "down", bearing)[1]))
        h = 1e-3 * d
        kt = (load_for_deflection_continuous(d + h, bearing)
              - load_for_deflection_continuous(d - h, bearing)) / (2 * h)
        spec = spec.replace(k5=float(kt))
    return natural_frequencies_hz(spec)[:n]


def model_criticals_hz(model, n: int = 2) -> np.ndarray:
    """Lowest ``n`` undamped natural frequencies of a model without gyroscopic terms (Hz).

    For the DMSDM (G = 0, section 3.6) these are its critical speeds; for a gyroscopic FE rotor
    use the forward-whirl 1X crossings of :func:`rotorlab.rotor.campbell.campbell` instead.
    """
    import scipy.linalg

    lam = scipy.linalg.eigh(np.asarray(model.K, float), np.asarray(model.M, float),
                            eigvals_only=True)
    f = np.sqrt(np.clip(lam, 0, None)) / (2 * np.pi)
    f = np.unique(np.round(f, 6))  # the u and v planes repeat every frequency
    return f[:n]


# -- controller --------------------------------------------------------------------------------
@dataclass(frozen=True)
class ControllerDesign:
    """A feedback controller through the actuator at disk 1 and its checks.

    Attributes
    ----------
    gain : float
        Velocity-feedback gain ``c`` (N s/m) of ``K(s) = c s^2/(s+wl)^2 * wh/(s+wh)`` (on
        the velocity).
    matrices : tuple of ndarray
        ``(A, B, C, D)`` of one plane's SISO controller (velocity in, force out; the force
        sign is already negative feedback).
    stable_negative, stable_positive : bool
        Closed-loop stability with the controller and with its sign reversed, on the nominal
        plant and on the support-stiffness corners +-20 %.
    zeta_open, zeta_negative, zeta_positive : float
        Damping ratio of the disk-1 mode open loop, with the controller, reversed (-).
    peak_reduction_db : float
        Reduction of the peak disk-1 receptance (dB, negative = smaller) by the controller.
    """

    gain: float
    matrices: tuple
    stable_negative: bool
    stable_positive: bool
    zeta_open: float
    zeta_negative: float
    zeta_positive: float
    peak_reduction_db: float

    def spec(self, switching: bool, regions: RunupRegions | None = None, station: str = "disk1"):
        """The :class:`FeedbackControllerSpec` for both planes (u and v) at ``station``.

        ``switching`` reverses the sign in region II (``regions`` required).
        """
        from rotorlab.rotor.runup.simulate import FeedbackControllerSpec

        A, B, C, D = (np.asarray(m, float) for m in self.matrices)
        nc = A.shape[0]
        z = np.zeros_like(A)
        A2 = np.block([[A, z], [z, A]])
        B2 = np.block([[B, np.zeros_like(B)], [np.zeros_like(B), B]])
        C2 = np.block([[C, np.zeros_like(C)], [np.zeros_like(C), C]])
        D2 = np.block([[D, np.zeros_like(D)], [np.zeros_like(D), D]])
        sched = [(0.0, 1.0)]
        if switching:
            if regions is None:
                raise ParameterError(message("ControllerDesign.spec 'regions'",
                                             "given for switching control", None,
                                             "pass runup_regions(...)."))
            sched = [(0.0, 1.0), (regions.t_ii_start, -1.0), (regions.t_ii_end, 1.0)]
        assert nc == A.shape[0]
        return FeedbackControllerSpec(A=A2.tolist(), B=B2.tolist(), C=C2.tolist(), D=D2.tolist(),
                                      sensors=[f"{station}.u", f"{station}.v"], measure="velocity",
                                      actuators=[f"{station}.u", f"{station}.v"],
                                      gain_schedule=sched)


def _plane_plant(dm_spec, station_index: int = 2):
    import control as ct
    from rotorlab.rotor.dmsdm import plane_matrices

    M, C, K = plane_matrices(dm_spec)
    n = M.shape[0]
    Mi = np.linalg.inv(M)
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-Mi @ K, -Mi @ C]])
    B = np.zeros((2 * n, 1))
    B[n + station_index, 0] = 1.0 / M[station_index, station_index]
    Cd = np.zeros((1, 2 * n))
    Cd[0, station_index] = 1.0
    Cv = np.zeros((1, 2 * n))
    Cv[0, n + station_index] = 1.0
    return ct.ss(A, B, Cv, 0.0), ct.ss(A, B, Cd, 0.0)


def _mode_zeta(sys, f_target):
    p = np.asarray(sys.poles())
    p = p[p.imag > 0]
    i = int(np.argmin(np.abs(np.abs(p) / (2 * np.pi) - f_target)))
    return float(-p[i].real / abs(p[i]))


def design_controller(dm_spec=None, *, positive_margin: float = 0.3, f_low_hz: float = 5.0,
                      f_high_hz: float = 300.0) -> ControllerDesign:
    """Loop-shaping velocity feedback at disk 1 on the linear DMSDM plant (python-control).

    ``K(s) = c s^2/(s + wl)^2 wh/(s + wh)`` acting on the disk-1 velocity: damping in the band
    ``[f_low, f_high]`` (wash-out at low frequency so the static gravity sag and the switching
    instants inject no force, roll-off above). Negative feedback adds damping to every mode the
    actuator sees (a collocated velocity feedback is passive, hence robustly stable); reversed
    (region II of the switching strategy) it removes damping. The gain ``c`` is the largest for
    which the reversed loop keeps ``positive_margin`` of the open-loop damping of the weakest
    mode, on the nominal plant and with the support springs k1, k6 at +-20 % (bisection).

    Parameters
    ----------
    dm_spec : DmsdmSpec, optional
        The plant (default: the tuned chapter-3 DMSDM, linear bearing).
    positive_margin : float
        Fraction of the open-loop damping the reversed loop must keep (-), in (0, 1).
    f_low_hz, f_high_hz : float
        Wash-out and roll-off corner frequencies (Hz).

    Returns
    -------
    ControllerDesign

    Examples
    --------
    >>> d = design_controller()
    >>> d.stable_negative and d.stable_positive and d.zeta_negative > d.zeta_open
    True
    """
    return _design_cached(dm_spec if dm_spec is not None else default_dmsdm_spec(),
                          float(positive_margin), float(f_low_hz), float(f_high_hz))


@lru_cache(maxsize=8)
def _design_cached(dm_spec, positive_margin, f_low_hz, f_high_hz) -> ControllerDesign:
    import control as ct

    if not 0 < positive_margin < 1:
        raise ParameterError(message("design_controller 'positive_margin'", "in (0, 1)",
                                     positive_margin, "use 0.3."))
    wl, wh = 2 * np.pi * f_low_hz, 2 * np.pi * f_high_hz
    shape = ct.tf([1, 0, 0], [1, 2 * wl, wl**2]) * ct.tf([wh], [1, wh])
    plants = []
    for s in (1.0, 0.8, 1.2):
        sp = dm_spec.replace(k1=dm_spec.k1 * s, k6=dm_spec.k6 * s)
        plants.append(_plane_plant(sp))
    Gv0 = plants[0][0]
    p_open = np.asarray(Gv0.poles())
    zeta_open_all = -p_open.real / np.abs(p_open)
    zmin_open = float(zeta_open_all.min())

    def min_zeta(c, sign):
        out = np.inf
        for Gv, _ in plants:
            cl = ct.feedback(Gv, sign * c * shape, sign=-1)
            p = np.asarray(cl.poles())
            out = min(out, float((-p.real / np.abs(p)).min()))
        return out

    lo, hi = 0.0, 1.0
    while min_zeta(hi, -1.0) > positive_margin * zmin_open and hi < 1e6:
        lo, hi = hi, hi * 2
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        if min_zeta(mid, -1.0) > positive_margin * zmin_open:
            lo = mid
        else:
            hi = mid
    c = lo
    Kc = ct.ss(c * shape)
    stable_neg = all(np.all(np.asarray(ct.feedback(Gv, Kc).poles()).real < 0) for Gv, _ in plants)
    stable_pos = all(np.all(np.asarray(ct.feedback(Gv, -Kc).poles()).real < 0) for Gv, _ in plants)
    # disk-1 mode: the open-loop mode with the largest disk-1 receptance peak
    f = np.linspace(1.0, 120.0, 3000)
    w = 2 * np.pi * f
    h0 = np.abs(np.asarray(Gv0(1j * w))).ravel() / w  # receptance = mobility / (j w)
    f_disk1 = float(f[np.argmax(h0)])
    cl_neg = ct.feedback(Gv0, Kc)
    h1 = np.abs(np.asarray(cl_neg(1j * w))).ravel() / w
    cl_pos = ct.feedback(Gv0, -Kc)
    A, B, C, D = (np.asarray(m) for m in ct.ssdata(Kc))
    # force = -K(s) v (negative feedback), the kernel adds f = C x + D y
    return ControllerDesign(float(c), (A.tolist(), B.tolist(), (-C).tolist(), (-D).tolist()),
                            bool(stable_neg), bool(stable_pos), _mode_zeta(Gv0, f_disk1),
                            _mode_zeta(cl_neg, f_disk1), _mode_zeta(cl_pos, f_disk1),
                            float(20 * np.log10(h1.max() / h0.max())))


# -- signal preparation and features ------------------------------------------------------------
def prepare_signal(x, fs: float, *, snr_db: float | None = None, lowpass_hz: float | None = 150.0,
                   rng=None) -> np.ndarray:
    """Add measurement noise at ``snr_db`` (optional) and low-pass filter a displacement record.

    Parameters
    ----------
    x : array_like of shape (n,)
        Displacement (m).
    fs : float
        Sample rate (Hz).
    snr_db : float, optional
        Signal-to-noise power ratio of added white noise (dB); the signal power is that of
        the whole record about its mean.
    lowpass_hz : float, optional
        Cut-off of a 4th-order zero-phase Butterworth low-pass (Hz).
    rng : int or numpy.random.Generator, optional
        Noise seed.

    Returns
    -------
    ndarray of shape (n,)
        The processed signal (m), mean removed.
    """
    import scipy.signal as sps

    from rotorlab.signal.stft import add_noise

    y = np.asarray(x, float)
    if snr_db is not None:
        y = add_noise(y, snr_db, rng=rng)
    if lowpass_hz is not None:
        if not 0 < lowpass_hz < fs / 2:
            raise ParameterError(message("The 'lowpass_hz'", f"in (0, {fs / 2:g}) Hz", lowpass_hz,
                                         "use a cut-off below the Nyquist frequency."))
        y = sps.sosfiltfilt(sps.butter(4, lowpass_hz, fs=fs, output="sos"), y)
    return y - y.mean()


def _band_amp(a, f, fc, bw):
    sel = np.abs(f[:, None] - np.atleast_1d(fc)[None, :]) <= bw
    return np.where(sel, a, 0.0).max(axis=0)


def region_features(time_s, speed_hz, x, regions: RunupRegions, *, window_s: float = 0.5,
                    overlap: float = 0.9, bandwidth_hz: float = 2.0, x_other=None,
                    lead_s: float = 1.0, crossing_window_s: tuple[float, float] = (0.25, 0.75)
                    ) -> dict:
    """Crack indicator features from the region-II STFT of one displacement channel.

    * ``crit<i>_over_1x_db``: mean amplitude within ``bandwidth_hz`` of critical ``i`` over
      the region-II frames after the 2X line crossed it (spin >= f_i / 2), relative to the mean
      1X amplitude of region II (dB). A crack's 2X forcing excites mode ``i`` there; a healthy
      linear rotor has only the 1X line, far below the criticals in region II.
    * ``order<k>_over_1x_db``: mean amplitude along the kX order line over region II relative
      to the 1X line (dB), k = 2, 3.
    * ``x<k>c<i>_snr_db`` (the default detector's): power in the ``bandwidth_hz`` band along the
      kX line over the frames from ``crossing_window_s[0]`` before to ``crossing_window_s[1]``
      after the instant at which kX crosses critical ``i`` (spin = f_i / k), relative to the
      noise power expected in that band (dB), k = 2, 3 and i = 1, 2. The noise floor is
      measured per frame as the median STFT power of the bins away from every order line
      (k = 1..8) and critical (median / ln 2 = mean for chi-square noise bins), so the feature
      is about 0 dB where only noise is, whatever the sensor's noise level; a crossing outside
      ``[t_II_start - lead_s, t_II_end]`` gives 0 dB. A crack's kX forcing kicks mode ``i``
      as kX passes through it: a short transient, which these windows match (a mean over the
      whole region dilutes it several times). With ``x_other`` (the orthogonal displacement
      of the same station) the band and noise powers of both channels are added.

    Parameters
    ----------
    time_s, speed_hz, x : array_like of shape (n,)
        Times (s, uniformly sampled), spin speed (Hz), displacement (m, noise/filtering done).
    regions : RunupRegions
        From :func:`runup_regions`.
    window_s, overlap : float
        STFT segment length (s) and overlap fraction (-).
    bandwidth_hz : float
        Half-width of the bands around the lines (Hz).
    x_other : array_like of shape (n,), optional
        Orthogonal displacement channel (m), for the crossing features.
    lead_s : float
        How long before region II the crossing windows may start (s): the 2X line crosses the
        first critical at spin = f1 / 2, close to the start of region II.
    crossing_window_s : (float, float)
        Window before and after each crossing instant (s).

    Returns
    -------
    dict
        Feature name -> value (dB), the names of :data:`FEATURES`.

    Examples
    --------
    >>> fs = 500.0
    >>> t = np.arange(0, 10, 1 / fs)
    >>> sp = 3.0 * t
    >>> phase = 2 * np.pi * np.cumsum(sp) / fs
    >>> reg = runup_regions(t, sp, [30.0, 40.0])
    >>> f = region_features(t, sp, np.sin(phase) + 0.1 * np.sin(2 * phase), reg)
    >>> round(f["order2_over_1x_db"])
    -20
    """
    from rotorlab.signal.stft import spectrogram

    t = np.asarray(time_s, float)
    fs = 1.0 / float(np.median(np.diff(t)))
    sel = (t >= regions.t_ii_start - window_s / 2) & (t <= regions.t_ii_end + window_s / 2)
    xs = np.asarray(x, float)[sel]
    sp = np.asarray(speed_hz, float)[sel]
    if xs.size < int(2 * window_s * fs):
        raise SignalError(message("Region II of the record", f"at least {2 * window_s:g} s long",
                                  f"{xs.size / fs:.2f} s", "record a slower run-up, or give "
                                  "a shorter window."))
    s = spectrogram(xs, fs, window_s=window_s, overlap=overlap, db=False, spin_hz=sp,
                    fmax_hz=min(fs / 2, 4 * regions.criticals_hz[-1]))
    a = s.data["amplitude"].values
    f = s.data.frequency_hz.values
    tf = s.data.time_s.values + t[sel][0]
    spin = s.data["spin_speed_hz"].values
    keep = (tf >= regions.t_ii_start) & (tf <= regions.t_ii_end)
    a, tf, spin = a[:, keep], tf[keep], spin[keep]
    tiny = 1e-30
    one = _band_amp(a, f, spin, bandwidth_hz)
    ref = float(one.mean()) + tiny
    out = {}
    for i in range(2):
        c = regions.criticals_hz[min(i, len(regions.criticals_hz) - 1)]
        frames = spin >= c / 2 - bandwidth_hz / 2
        frames &= np.abs(spin - c) > 2 * bandwidth_hz  # the 1X line itself stays away
        if not np.any(frames):
            frames = np.abs(spin - c) > 2 * bandwidth_hz
        val = float(_band_amp(a[:, frames], f, np.full(int(frames.sum()), c), bandwidth_hz).mean())
        out[f"crit{i + 1}_over_1x_db"] = 20 * math.log10((val + tiny) / ref)
    for k in (2, 3):
        ok = k * spin < f[-1] - bandwidth_hz
        val = float(_band_amp(a[:, ok], f, k * spin[ok], bandwidth_hz).mean()) if ok.any() else 0.0
        out[f"order{k}_over_1x_db"] = 20 * math.log10((val + tiny) / ref)
    out.update(crossing_features(t, np.asarray(speed_hz, float), np.asarray(x, float), regions,
                                 x_other=x_other, window_s=window_s, overlap=overlap,
                                 bandwidth_hz=bandwidth_hz, lead_s=lead_s,
                                 window_after_s=crossing_window_s))
    return out


def _stft_power(x, fs, window_s, overlap):
    import scipy.signal as sps

    nper = int(round(window_s * fs))
    f, tt, z = sps.stft(x, fs, window="hann", nperseg=nper, noverlap=int(round(overlap * nper)),
                        boundary=None, padded=False, detrend=False)
    return f, tt, np.abs(z) ** 2


def crossing_features(time_s, speed_hz, x, regions: RunupRegions, *, x_other=None,
                      window_s: float = 0.5, overlap: float = 0.9, bandwidth_hz: float = 2.0,
                      lead_s: float = 1.0, window_after_s: tuple[float, float] = (0.25, 0.75),
                      max_order: int = 8) -> dict:
    """The ``x<k>c<i>_snr_db`` features of :func:`region_features` (see there) (dB).

    Examples
    --------
    Pure noise reads near 0 dB (a few dB either way: the windows are short); a 2X tone in
    the window reads well above:

    >>> fs = 1000.0
    >>> t = np.arange(0, 12, 1 / fs)
    >>> sp = 4.0 * t
    >>> reg = runup_regions(t, sp, [30.0, 46.0])
    >>> noise = np.random.default_rng(0).normal(0, 1, t.size)
    >>> f0 = crossing_features(t, sp, noise, reg)
    >>> bool(abs(f0["x2c1_snr_db"]) < 6)
    True
    >>> tone = 2 * np.sin(2 * np.pi * np.cumsum(2 * sp) / fs)
    >>> bool(crossing_features(t, sp, noise + tone, reg)["x2c1_snr_db"] > 10)
    True
    """
    t = np.asarray(time_s, float)
    sp = np.maximum.accumulate(np.asarray(speed_hz, float))
    fs = 1.0 / float(np.median(np.diff(t)))
    t_lo = regions.t_ii_start - lead_s
    sel = (t >= t_lo - window_s / 2) & (t <= regions.t_ii_end + window_s / 2)
    if int(sel.sum()) < int(2 * window_s * fs):
        raise SignalError(message("Region II of the record", f"at least {2 * window_s:g} s long",
                                  f"{sel.sum() / fs:.2f} s", "record a slower run-up."))
    chans = [np.asarray(x, float)] + ([np.asarray(x_other, float)] if x_other is not None else [])
    powers = []
    for c in chans:
        seg = c[sel] - c[sel].mean()
        f, tt, p = _stft_power(seg, fs, window_s, overlap)
        powers.append(p)
    tf = tt + t[sel][0]
    spin = np.interp(tf, t, sp)
    fmax = min(0.45 * fs, 3.0 * max(regions.criticals_hz))
    away = (f[:, None] > 2.0) & (f[:, None] < fmax) & np.ones((1, tf.size), bool)
    for k in range(1, max_order + 1):
        away &= np.abs(f[:, None] - k * spin[None, :]) > bandwidth_hz + 1.0
    for c in regions.criticals_hz:
        away &= np.abs(f[:, None] - c) > bandwidth_hz + 1.0
    cols = away.any(axis=0)
    floor = np.zeros(tf.size)
    for p in powers:
        pf = np.where(away, p, np.nan)
        floor[cols] += np.nanmedian(pf[:, cols], axis=0) / math.log(2.0)
    out = {}
    for k in (2, 3):
        band = np.abs(f[:, None] - k * spin[None, :]) <= bandwidth_hz
        pw = sum(np.where(band, p, 0.0).sum(axis=0) for p in powers)
        nz = band.sum(axis=0) * floor
        for i in range(2):
            name = f"x{k}c{i + 1}_snr_db"
            if i >= len(regions.criticals_hz):
                out[name] = 0.0
                continue
            tc = regions.crossings_s.get(f"k{k}_c{i + 1}")
            if tc is None:  # regions built by hand without crossings
                tc = _first_time_reaching(t, sp, regions.criticals_hz[i] / k)
            if tc is None:
                out[name] = 0.0
                continue
            fr = (tf >= max(tc - window_after_s[0], t_lo)) & (tf <= min(tc + window_after_s[1],
                                                                        regions.t_ii_end))
            fr &= cols & (k * spin < fmax - bandwidth_hz)
            if int(fr.sum()) < 2 or float(nz[fr].mean()) <= 0:
                out[name] = 0.0
                continue
            out[name] = 10.0 * math.log10(float(pw[fr].mean()) / float(nz[fr].mean()))
    return out


def estimate_criticals(time_s, speed_hz, x, *, n: int = 2, window_s: float = 0.5,
                       min_separation_hz: float = 4.0) -> np.ndarray:
    """Critical speeds of a run-up record from its 1X resonance peaks (order tracking).

    The 1X amplitude (STFT along the spin line) is taken against the spin speed; its ``n``
    most prominent peaks are the critical speeds (Hz), ascending.

    Raises
    ------
    SignalError
        No resonance peak found.
    """
    import scipy.signal as sps

    from rotorlab.signal.stft import spectrogram

    t = np.asarray(time_s, float)
    fs = 1.0 / float(np.median(np.diff(t)))
    s = spectrogram(np.asarray(x, float), fs, window_s=window_s, overlap=0.9, db=False,
                    spin_hz=np.asarray(speed_hz, float))
    a = s.data["amplitude"].values
    f = s.data.frequency_hz.values
    spin = s.data["spin_speed_hz"].values
    ok = spin > 2.0 / window_s
    amp1 = _band_amp(a[:, ok], f, spin[ok], 1.5 / window_s)
    sp = spin[ok]
    if sp.size < 5:
        raise SignalError(message("The record", "a run-up long enough to track the 1X line",
                                  f"{sp.size} usable STFT frames", "record the whole run-up "
                                  "from standstill through the criticals."))
    grid = np.linspace(sp.min(), sp.max(), 400)
    order = np.argsort(sp)
    prof = np.interp(grid, sp[order], amp1[order])
    dist = max(1, int(min_separation_hz / (grid[1] - grid[0])))
    pk, props = sps.find_peaks(prof, prominence=0.05 * prof.max(), distance=dist)
    if pk.size == 0:
        raise SignalError(message("The 1X response of the record", "peaked at one or more "
                                  "resonances (the critical speeds)", "no resonance peak",
                                  "give the critical speeds with --criticals."))
    best = pk[np.argsort(props["prominences"])[::-1][:n]]
    return np.sort(grid[best])


# -- detector ----------------------------------------------------------------------------------
class CrackDetector:
    """One-class crack detector calibrated on healthy run-ups (scikit-learn estimator style).

    The score of a run-up is the largest robust z-score of its features over the healthy
    population (median, MAD-based scale); the threshold is the ``k``-th smallest of the ``n``
    healthy scores with ``k = ceil((n + 1)(1 - false_alarm_rate))`` (the split-conformal
    rule: for a new healthy run exchangeable with the calibration runs the false-alarm
    probability is at most ``false_alarm_rate``; Vovk et al. 2005 -- approximately, as the
    median and scale come from the same runs), times ``margin``. With too few runs for that
    rank (``k > n``) the largest score is used.

    Parameters
    ----------
    false_alarm_rate : float
        Target false-alarm rate on healthy rotors (-), in (0, 0.5).
    features : sequence of str or None
        Feature columns to use (default :data:`DEFAULT_FEATURES`).
    margin : float
        Factor (>= 1) on the calibrated threshold (-).
    min_scale_db : float
        Floor of the per-feature scale (dB), against degenerate healthy sets.

    Attributes
    ----------
    center_, scale_ : ndarray of shape (n_features,)
        Healthy median and robust scale of each feature (dB).
    threshold_ : float
        Decision threshold on the score (-).
    feature_names_ : tuple of str

    Examples
    --------
    >>> rng = np.random.default_rng(0)
    >>> det = CrackDetector(false_alarm_rate=0.05).fit(rng.normal(0, 1, (200, 8)))
    >>> int(det.predict(np.array([[0.0] * 8, [0.0] * 5 + [12.0, 0, 0]])).sum())
    1
    """

    def __init__(self, false_alarm_rate: float = 0.05, features=None, margin: float = 1.0,
                 min_scale_db: float = 0.5):
        self.false_alarm_rate = false_alarm_rate
        self.features = features
        self.margin = margin
        self.min_scale_db = min_scale_db

    def _columns(self, X):
        X = np.asarray(X, float)
        if X.ndim != 2 or X.shape[1] != len(FEATURES):
            raise ParameterError(message("The feature matrix 'X'", f"shape (n, {len(FEATURES)}) "
                                         f"with columns {FEATURES}", X.shape,
                                         "build it with make_runup_dataset or region_features."))
        names = tuple(self.features) if self.features is not None else DEFAULT_FEATURES
        bad = [n for n in names if n not in FEATURES]
        if bad:
            raise ParameterError(message("CrackDetector 'features'", f"names from {FEATURES}",
                                         bad, "fix the feature names."))
        return X[:, [FEATURES.index(n) for n in names]], names

    def fit(self, X, y=None):
        """Calibrate on healthy feature rows ``X`` (n, len(FEATURES)); rows with ``y > 0`` are ignored."""
        if not 0 < self.false_alarm_rate < 0.5:
            raise ParameterError(message("CrackDetector 'false_alarm_rate'", "in (0, 0.5)",
                                         self.false_alarm_rate, "use 0.05."))
        Xc, names = self._columns(X)
        if y is not None:
            Xc = Xc[np.asarray(y) <= 0]
        if Xc.shape[0] < 5:
            raise ParameterError(message("CrackDetector.fit healthy rows", "at least 5",
                                         Xc.shape[0], "simulate or record more healthy run-ups."))
        self.feature_names_ = names
        self.center_ = np.median(Xc, axis=0)
        mad = np.median(np.abs(Xc - self.center_), axis=0) * 1.4826
        self.scale_ = np.maximum(mad, self.min_scale_db)
        scores = self._score(Xc)
        k = math.ceil((scores.size + 1) * (1.0 - self.false_alarm_rate) - 1e-9)
        self.threshold_ = float(np.sort(scores)[min(k, scores.size) - 1]
                                ) * self.margin
        self.n_healthy_ = int(Xc.shape[0])
        return self

    def _score(self, Xc):
        return np.max((Xc - self.center_) / self.scale_, axis=1)

    def _check_fitted(self):
        if not hasattr(self, "threshold_"):
            raise ParameterError("This CrackDetector is not fitted yet. Fix: call fit(X_healthy) "
                                 "or CrackDetector.load(path).")

    def score(self, X) -> np.ndarray:
        """Raw score (largest feature z-score) per row (-)."""
        self._check_fitted()
        return self._score(self._columns(X)[0])

    def decision_function(self, X) -> np.ndarray:
        """Score minus threshold per row (> 0 means cracked) (-)."""
        return self.score(X) - self.threshold_

    def predict(self, X) -> np.ndarray:
        """1 for a detected crack, 0 for healthy, per row."""
        return (self.decision_function(X) > 0).astype(int)

    def to_dict(self) -> dict:
        """Hyper-parameters and learned attributes, JSON-safe."""
        self._check_fitted()
        return {"kind": "CrackDetector", "false_alarm_rate": self.false_alarm_rate,
                "features": list(self.feature_names_), "margin": self.margin,
                "min_scale_db": self.min_scale_db, "center": self.center_.tolist(),
                "scale": self.scale_.tolist(), "threshold": self.threshold_,
                "n_healthy": self.n_healthy_}

    def save(self, path, **extra) -> Path:
        """Write the detector (and ``extra`` metadata, e.g. criticals, filter) as JSON."""
        from rotorlab.core.result import write_versioned_json

        return write_versioned_json(path, {**self.to_dict(), **extra})

    @classmethod
    def load(cls, path) -> tuple[CrackDetector, dict]:
        """Read a detector JSON; returns ``(detector, metadata)``."""
        try:
            d = json.loads(Path(path).read_text())
            det = cls(d["false_alarm_rate"], d["features"], d["margin"], d["min_scale_db"])
            det.feature_names_ = tuple(d["features"])
            det.center_ = np.asarray(d["center"], float)
            det.scale_ = np.asarray(d["scale"], float)
            det.threshold_ = float(d["threshold"])
            det.n_healthy_ = int(d["n_healthy"])
        except (OSError, ValueError, KeyError, TypeError) as exc:
            raise ParameterError(message("The detector file", "a CrackDetector JSON", str(path),
                                         f"regenerate it ({type(exc).__name__}: {exc}).")) from exc
        from rotorlab.core.result import check_saved_version

        check_saved_version(d.get("rotorlab_version"), f"The detector file '{path}'")
        meta = {k: v for k, v in d.items() if k not in det.to_dict() and k != "rotorlab_version"}
        return det, meta


def default_detector_path() -> Path:
    """The bundled calibrated detector ``crack_detector_default.json``."""
    return data_path("crack_detector_default.json")


# -- model defaults ----------------------------------------------------------------------------
def _data(name: str) -> str:
    return str(data_path(name))


@lru_cache(maxsize=1)
def default_dmsdm_spec():
    """The tuned chapter-3 DMSDM (``chapter3_dmsdm.toml``, ``[dmsdm_tuned]``)."""
    from rotorlab.rotor.dmsdm import DmsdmSpec

    return DmsdmSpec.from_toml(_data("chapter3_dmsdm.toml"), section="dmsdm_tuned")


# The simulated data set lives in crack_dataset (kept apart for size); re-exported here lazily,
# so that importing either module first works (crack_dataset imports this module).
_DATASET_NAMES = ("RunupCase", "calibrate_default", "features_of_cases", "make_runup_dataset",
                  "runup_point", "sample_cases", "simulate_case")


def __getattr__(name):
    if name in _DATASET_NAMES:
        from rotorlab.diagnosis import crack_dataset

        return getattr(crack_dataset, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
