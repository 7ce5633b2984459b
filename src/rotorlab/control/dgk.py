"""Mixed-mu synthesis by D,G-K iteration (real parametric uncertainty kept real).

:func:`rotorlab.control.dk.dk_iteration` treats every block as complex; for real
parameters that is conservative.  Here the real scalars keep their G-scales (Young 1996):
with the AB13MD scalings of the closed loop ``M`` at level ``beta``,
``M^H D^2 M + j (G M - M^H G) - beta^2 D^2 <= 0`` is equivalent to

    sigma_max( (D M D^-1 / beta - j Gt) Gh ) <= 1,   Gt = G / (beta D^2),  Gh = (I + Gt^2)^-1/2

so the K-step is an H-infinity synthesis on the scaled plant
``diag(D(s), I) P diag(D(s)^-1 Gh(s), I) + [Psi(s) 0; 0 0]`` where ``D(s)`` and ``Gh(s)``
are stable minimum-phase magnitude fits (:func:`rotorlab.control.dk.fit_dscale`) and
``Psi(s)`` is a stable rational fit (fixed real poles, least-squares residues) of the
constant-in-K term ``-j beta Gt(omega) Gh(omega)`` on the real-block channels.

The fits are only a device for the K-step: every iterate is judged by the **certified**
mixed-mu peak of the true closed loop (:func:`rotorlab.control.mu_peak.mu_peak`, real
blocks real), and the best controller is returned.  The nominal-performance bound of
:func:`nominal_performance_bound` (``mu_RP >= ||M22||_inf >= gamma_opt`` of the performance
channels alone) says when no controller can reach robust performance with the weights.

References
----------
Young, P. M. (1996). Controller design with real parametric uncertainty. Int. J. Control
65, 469-509.
Fan, M. K. H., Tits, A. L., Doyle, J. C. (1991). IEEE Trans. Autom. Control 36, 25-38.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from rotorlab.control import hinf, lti
from rotorlab.control.dk import fit_dscale, k_step
from rotorlab.control.mu import Block, mu_upper
from rotorlab.core.errors import ParameterError, UnstableError, message

__all__ = ["DGKResult", "dgk_iteration", "fit_complex", "nominal_performance_bound"]


def fit_complex(omega, values, n_poles: int = 6):
    """Stable real-rational SISO fit ``sum_k r_k/(s + p_k) + d`` of complex data on ``j omega``.

    Poles ``p_k > 0`` are fixed, log-spaced over the grid; residues and ``d`` solve a linear
    least-squares problem on the real and imaginary parts, so the fit is stable by
    construction.

    Parameters
    ----------
    omega : ndarray of shape (n,)
        Frequencies (rad/s), > 0.
    values : ndarray of shape (n,), complex
        Data to fit (-).
    n_poles : int
        Number of real poles.

    Returns
    -------
    control.StateSpace

    Examples
    --------
    >>> import numpy as np, control
    >>> w = np.logspace(-1, 2, 60)
    >>> true = control.tf([2.0], [1, 3.0])
    >>> fit = fit_complex(w, true(1j * w), n_poles=12)
    >>> bool(np.max(np.abs(fit(1j * w) - true(1j * w))) < 1e-2)
    True
    """
    import control

    w = np.asarray(omega, float)
    v = np.asarray(values, complex)
    keep = w > 0
    w, v = w[keep], v[keep]
    p = np.geomspace(w.min(), w.max(), n_poles)
    Phi = np.column_stack([1.0 / (1j * w[:, None] + p[None, :]), np.ones((w.size, 1))])
    scale = 1.0 / np.maximum(np.abs(v), 1e-3 * np.max(np.abs(v)) + 1e-300)  # relative error
    Ar = np.vstack([(Phi * scale[:, None]).real, (Phi * scale[:, None]).imag])
    br = np.concatenate([(v * scale).real, (v * scale).imag])
    x = np.linalg.lstsq(Ar, br, rcond=None)[0]
    return control.ss(-np.diag(p), np.ones((n_poles, 1)), x[None, :n_poles], [[x[-1]]])


def nominal_performance_bound(P, nmeas: int, ncon: int, n_unc_in: int, n_unc_out: int,
                              hinf_kw: dict | None = None) -> dict:
    """Best achievable nominal performance: H-infinity optimum of the performance channels.

    ``mu_RP(M) >= sigma_max(M22)`` for any structure with a full performance block, so if
    ``gamma_opt > 1`` no controller reaches robust performance (peak mu < 1) with these
    weights -- D-K or D,G-K alike.

    Parameters
    ----------
    P : control.StateSpace
        Generalised plant ``[w_Delta; w_perf; u] -> [z_Delta; z_perf; y]``.
    nmeas, ncon : int
    n_unc_in, n_unc_out : int
        Numbers of uncertainty inputs (w_Delta) and outputs (z_Delta), dropped.

    Returns
    -------
    dict
        ``gamma_opt`` (verified level), ``gamma_lower`` (largest level found infeasible),
        ``peak`` (verified closed-loop peak of the returned controller),
        ``robust_performance_possible`` (gamma_lower < 1).
    """
    import control

    P = lti.as_ss(P, "P")
    Pn = control.ss(P.A, P.B[:, n_unc_in:], P.C[n_unc_out:], P.D[n_unc_out:, n_unc_in:])
    r = hinf.hinf_syn(Pn, nmeas, ncon, **dict(hinf_kw or {}))
    return {"gamma_opt": float(r.gamma_opt), "gamma_lower": float(r.gamma_lower),
            "peak": float(r.peak), "robust_performance_possible": bool(r.gamma_lower < 1.0)}


@dataclass
class DGKResult:
    """D,G-K iteration outcome.

    Attributes
    ----------
    controller : control.StateSpace
        Best controller (positive interconnection ``u = K y``).
    peak_mu : float
        Certified mixed-mu peak (real blocks real) of ``F_l(P, controller)``.
    history : list of float
        Certified mixed-mu peak after each K-step (index 0: the start controller).
    gammas : list of float
        H-infinity level of each K-step on the scaled plant.
    stop_reason : str
    elapsed_s : float
    """

    controller: object
    peak_mu: float
    history: list = field(default_factory=list)
    gammas: list = field(default_factory=list)
    stop_reason: str = ""
    elapsed_s: float = 0.0

    @property
    def robust_performance(self) -> bool:
        """True when the certified mixed-mu peak is below 1 (eq. 5.6)."""
        return self.peak_mu < 1.0

    def summary(self) -> dict:
        return {"peak_mu_mixed": self.peak_mu, "robust_performance": self.robust_performance,
                "history": [float(h) for h in self.history],
                "gammas": [float(g) for g in self.gammas], "stop_reason": self.stop_reason,
                "controller_order": int(self.controller.nstates), "elapsed_s": self.elapsed_s}


def _scalings(cl, blocks, w, beta):
    """Per-block d (normalised to the last block), Gt, Gh on ``w`` (AB13MD, real blocks real)."""
    H = lti.freq_response(cl, w)
    sizes = [max(b.shape) for b in blocks]
    so = np.cumsum([0] + sizes)
    nb = len(blocks)
    d = np.ones((nb, w.size))
    gt = np.zeros((nb, w.size))
    for k in range(w.size):
        _, dk_, gk = mu_upper(H[k], blocks)
        dl = dk_[so[-2]]
        for i, b in enumerate(blocks):
            d[i, k] = dk_[so[i]] / dl
            if b.kind == "real" and np.size(gk):
                gt[i, k] = (gk[so[i]] / dl ** 2) / (beta * d[i, k] ** 2)
    return d, gt, 1.0 / np.sqrt(1.0 + gt ** 2)


def _scaled_plant(P, blocks, dfits, hfits, psis, nmeas, ncon):
    import control

    one = control.ss([], [], [], [[1.0]])
    outs, ins = [], []
    for b, d, h in zip(blocks, dfits, hfits, strict=True):
        m, n = b.shape
        dinv = lti.as_ss(1 / control.ss2tf(d)) if d.nstates else control.ss([], [], [], 1 / d.D)
        outs += [d] * n
        ins += [lti.as_ss(dinv * h)] * m
    Dout = control.append(*(outs + [one] * nmeas))
    Din = control.append(*(ins + [one] * ncon))
    Ps = lti.as_ss(Dout * P * Din)
    nz, nw = Ps.noutputs, Ps.ninputs
    if not psis:
        return Ps
    # add Psi on the real-block diagonal channels (w_i -> z_i): parallel static-structure system
    parts = []
    r = 0
    for b, psi in zip(blocks, psis, strict=True):
        if psi is not None:
            parts.append((r, psi))
        r += b.shape[0]
    add = None
    for idx, psi in parts:
        Bsel = np.zeros((1, nw))
        Bsel[0, idx] = 1.0
        Csel = np.zeros((nz, 1))
        Csel[idx, 0] = 1.0
        term = lti.as_ss(control.ss([], [], [], Csel) * psi * control.ss([], [], [], Bsel))
        add = term if add is None else lti.as_ss(control.parallel(add, term))
    return lti.as_ss(control.parallel(Ps, add))


def dgk_iteration(P, nmeas: int, ncon: int, blocks, omega=None, max_iter: int = 4,
                  d_order: int = 2, g_poles: int = 10, tol: float = 0.005, K0=None,
                  hinf_kw: dict | None = None, total_timeout: float = 300.0) -> DGKResult:
    """Mixed-mu synthesis by D,G-K iteration with G-scales for the real blocks.

    Parameters
    ----------
    P : control.StateSpace
        Generalised plant ``[w_Delta; w_perf; u] -> [z_Delta; z_perf; y]``.
    nmeas, ncon : int
    blocks : list of Block
        Uncertainty blocks (``Block("real", 1)`` for real parameters, complex blocks), then
        the complex performance block last.
    omega : array_like, optional
        Grid for the D,G-step (rad/s); default 80 points of :func:`lti.default_grid`.
    max_iter : int
        D,G-K iterations after the start controller.
    d_order : int
        Order of each D-scale and Gh fit.
    g_poles : int
        Poles of each Psi fit.
    tol : float
        Stop when the certified peak improves by less than this fraction.
    K0 : control.StateSpace, optional
        Start controller (e.g. a D-K design); default plain H-infinity.
    hinf_kw : dict, optional
        Options for :func:`rotorlab.control.hinf.hinf_syn`.
    total_timeout : float
        Deadline (s).

    Returns
    -------
    DGKResult

    Raises
    ------
    UnstableError
        If the start controller does not stabilise ``P``.
    """
    from rotorlab.control.mu_peak import mu_peak

    t0 = time.perf_counter()
    P = lti.as_ss(P, "P")
    blocks = [b if isinstance(b, Block) else Block(*b) for b in blocks]
    nz = sum(b.shape[1] for b in blocks)
    nw = sum(b.shape[0] for b in blocks)
    if (P.noutputs - nmeas, P.ninputs - ncon) != (nz, nw):
        raise ParameterError(message("The block structure", f"{P.noutputs - nmeas} z and "
                                     f"{P.ninputs - ncon} w channels (plant)", f"{nz} z, {nw} w",
                                     "include the performance block last."))
    if blocks[-1].kind != "complex":
        raise ParameterError(message("The last block", "the complex performance block",
                                     blocks[-1].kind, "append Block('complex', (n_w, n_z))."))
    hinf_kw = dict(hinf_kw or {})
    w = lti.default_grid(P, n=80) if omega is None else np.asarray(omega, float)
    w = w[w > 0]
    K = hinf.hinf_syn(P, nmeas, ncon, **hinf_kw).controller if K0 is None else lti.as_ss(K0)
    cl = lti.closed_loop(P, K, nmeas, ncon)
    if not lti.is_stable(cl):
        raise UnstableError(message("The start controller", "stabilising", "an unstable closed "
                                    "loop", "start from a stabilising design (K0=None)."))
    peak = mu_peak(cl, blocks, omega=w).peak
    best = (peak, K)
    history, gammas, reason = [peak], [], "max_iter reached"
    for _ in range(max_iter):
        if time.perf_counter() - t0 > total_timeout:
            reason = "deadline"
            break
        d, gt, gh = _scalings(cl, blocks, w, peak)
        # fit on the upper 5 decades only: slower fitted poles would sit "on the axis" for
        # the synthesis' stabilisability test (relative to the fastest plant mode)
        fw = w >= 1e-5 * w.max()
        wf, d, gt, gh = w[fw], d[:, fw], gt[:, fw], gh[:, fw]
        dfits, hfits, psis = [], [], []
        one = __import__("control").ss([], [], [], [[1.0]])
        for i, b in enumerate(blocks):
            last = i == len(blocks) - 1
            dfits.append(fit_dscale(wf, d[i], order=0 if last else d_order))
            if b.kind == "real" and np.max(gt[i]) > 1e-6:
                hfits.append(fit_dscale(wf, gh[i], order=d_order))
                psis.append(fit_complex(wf, -1j * peak * gt[i] * gh[i], n_poles=g_poles))
            else:
                hfits.append(one)
                psis.append(None)
        Pd = _scaled_plant(P, blocks, dfits, hfits, psis, nmeas, ncon)
        r, cln, reason = k_step(P, Pd, nmeas, ncon, hinf_kw)
        if reason is not None:
            break
        Kn = r.controller
        pn = mu_peak(cln, blocks, omega=w).peak
        history.append(pn)
        gammas.append(float(r.gamma))
        improved = pn < best[0] * (1 - tol)
        if pn < best[0]:
            best = (pn, Kn)
        if not improved:
            reason = "no further improvement"
            break
        K, cl, peak = Kn, cln, pn
    return DGKResult(best[1], float(best[0]), history, gammas, reason, time.perf_counter() - t0)
