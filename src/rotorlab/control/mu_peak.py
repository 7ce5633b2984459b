"""Peak of the mu upper bound over *all* frequencies, and the real-parameter stability margin.

A gridded mu sweep can miss a peak between grid points; with real parameters the mu peak
of a lightly damped mode can be ~1e-4 wide in frequency.  :func:`mu_peak` therefore gives a
bound that holds on the whole axis ``omega in [0, inf)``:

1. at each grid point ``omega_k`` AB13MD gives ``b_k`` and scalings ``D_k, G_k`` with
   ``Phi_k(omega) = M^H D^2 M + j (G M - M^H G) - beta^2 D^2 <= 0`` at ``omega_k``
   (Fan, Tits & Doyle 1991);
2. with ``D_k, G_k`` *held constant*, ``Phi_k(omega) < 0`` (hence ``mu(M(j omega)) < beta``)
   on the whole interval around ``omega_k`` bounded by the frequencies where ``det Phi_k``
   vanishes; these are the imaginary eigenvalues of a Hamiltonian matrix built from the
   state-space data (KYP / Popov function, e.g. Zhou, Doyle & Glover 1996, ch. 13), so no
   frequency is sampled there;
3. the level ``beta`` is the grid peak times ``1 + rtol``; where the certified intervals
   leave a gap, the gap is bisected (and ``beta`` raised if a new point exceeds it) until
   ``[0, inf)`` is covered.

The returned ``peak`` is then a guaranteed upper bound of ``sup_omega mu`` (to rounding of
the eigenvalue computations), and the grid max is within ``rtol`` of it.

:func:`real_stability_margin` is the independent, frequency-free lower bound for real
scalar parameters: the smallest ``max_i |delta_i|`` (searched along directions of the cube
boundary, bisection on the scale, then a local refinement of the direction) for which the
closed loop ``A + B1 Delta (I - D11 Delta)^-1 C1`` has an eigenvalue on the imaginary axis;
``1 / alpha`` is a certified lower bound of real mu (the destabilising ``Delta`` and the
crossing frequency are returned), and that frequency is where a grid must look.

References
----------
Fan, M. K. H., Tits, A. L., Doyle, J. C. (1991). Robustness in the presence of mixed
parametric uncertainty and unmodeled dynamics. IEEE Trans. Autom. Control 36, 25-38.
Zhou, K., Doyle, J. C., Glover, K. (1996). Robust and Optimal Control. Prentice Hall.
Young, P. M., Newlin, M. P., Doyle, J. C. (1995). Computing bounds for the mixed mu problem.
Int. J. Robust Nonlinear Control 5, 573-590.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from rotorlab.control import lti
from rotorlab.control.mu import Block, _check_blocks, _square, mu_upper
from rotorlab.core.errors import ConvergenceError, ParameterError, UnstableError, message

__all__ = ["MuPeak", "RealMargin", "check_real_blocks", "mu_peak", "real_stability_margin"]


class MuPeak(NamedTuple):
    """Certified peak of the mu upper bound.

    Attributes
    ----------
    peak : float
        Upper bound of ``sup_omega mu(M(j omega))`` valid on all of ``[0, inf)``.
    omega_peak : float
        Grid frequency of the largest AB13MD bound (rad/s).
    omega : ndarray
        Final (refined) grid (rad/s).
    upper : ndarray
        AB13MD bound on ``omega``.
    intervals : ndarray of shape (k, 2)
        Certified intervals (rad/s) covering ``[0, inf)``.
    n_refined : int
        Points added to the initial grid.
    """

    peak: float
    omega_peak: float
    omega: np.ndarray
    upper: np.ndarray
    intervals: np.ndarray
    n_refined: int


class RealMargin(NamedTuple):
    """Smallest destabilising real perturbation found.

    Attributes
    ----------
    mu_lower : float
        ``1 / alpha``: certified lower bound of real mu (0 if nothing up to ``alpha_max``).
    alpha : float
        ``max |delta_i|`` of the destabilising perturbation (-).
    delta : ndarray or None
        The perturbation (diagonal entries).
    omega_cross : float
        Frequency of the eigenvalue on the imaginary axis (rad/s).
    n_evaluations : int
    """

    mu_lower: float
    alpha: float
    delta: np.ndarray | None
    omega_cross: float
    n_evaluations: int


def check_real_blocks(M, blocks, tol: float = 1e-9) -> None:
    """Refuse a real block on a complex-valued channel of a *static* matrix ``M``.

    A real parameter between real signals of a static system has a real gain; a complex
    entry on its row/column means the channel carries a phase, and the real-mu bound would
    then be for a different problem.

    Raises
    ------
    ParameterError
        Naming the block and the largest imaginary part.
    """
    M = np.atleast_2d(np.asarray(M))
    blocks = _check_blocks(blocks, M.shape)
    r = c = 0
    for i, b in enumerate(blocks):
        m, n = b.shape
        if b.kind == "real":
            rows, cols = M[r:r + n, :], M[:, c:c + m]
            im = max(np.max(np.abs(np.imag(rows)), initial=0), np.max(np.abs(np.imag(cols)), initial=0))
            if im > tol * max(np.max(np.abs(M)), 1e-300):
                raise ParameterError(message(
                    f"Block {i} (real) of a static matrix", "real-valued rows and columns for its "
                    "channel", f"imaginary parts up to {im:.3g}",
                    "declare it Block('complex', ...) or pass the real-valued matrix."))
        r += n
        c += m


def _pad_ss(sys, blocks):
    """State-space data with non-square complex blocks padded (zero rows / columns)."""
    A, B, C, D = (np.asarray(getattr(sys, k), float) for k in "ABCD")
    sizes = [max(b.shape) for b in blocks]
    N = sum(sizes)
    Pr = np.zeros((N, C.shape[0]))
    Pc = np.zeros((B.shape[1], N))
    ro = co = so = 0
    for b, s in zip(blocks, sizes, strict=True):
        m, n = b.shape
        Pr[so:so + n, ro:ro + n] = np.eye(n)
        Pc[co:co + m, so:so + m] = np.eye(m)
        ro, co, so = ro + n, co + m, so + s
    new = [Block(b.kind, s) for b, s in zip(blocks, sizes, strict=True)]
    return A, B @ Pc, Pr @ C, Pr @ D @ Pc, new


def _crossings(A, B, C, Dm, d, g, beta):
    """Frequencies >= 0 where det Phi(omega) = 0 for fixed D = diag(d), G = diag(g)."""
    Q = np.diag(d ** 2).astype(complex)
    S = -1j * np.diag(g)
    R = -beta ** 2 * Q
    Qt = C.T @ Q @ C
    St = C.T @ (Q @ Dm + S)
    Rt = Dm.T @ Q @ Dm + Dm.T @ S + S.conj().T @ Dm + R
    Rt = 0.5 * (Rt + Rt.conj().T)
    try:
        Ri = np.linalg.inv(Rt)
    except np.linalg.LinAlgError:
        return None
    Ah = A - B @ Ri @ St.conj().T
    H = np.block([[Ah, -B @ Ri @ B.T], [-(Qt - St @ Ri @ St.conj().T), -Ah.conj().T]])
    lam = np.linalg.eigvals(H)
    scale = max(np.linalg.norm(A, 1), 1.0)
    tol = 1e-7 * np.maximum(np.abs(lam), scale)
    return np.sort(np.abs(lam[np.abs(lam.real) <= tol].imag))


def _phi_max(H, d, g, beta):
    D2 = np.diag(d ** 2)
    G = np.diag(g)
    Hh = H.conj().T
    P = Hh @ D2 @ H + 1j * (G @ H - Hh @ G) - beta ** 2 * D2
    return float(np.max(np.linalg.eigvalsh(0.5 * (P + P.conj().T))))


def _spot_check(sys, blocks, d, g, beta, w0, iv):
    """Phi < 0 at w0 and at sample points of the claimed interval (guards rounding)."""
    lo, hi = iv
    hi_f = hi if np.isfinite(hi) else max(1e3 * max(w0, 1.0), 10 * lo)
    ws = [w0] + list(np.linspace(lo, hi_f, 9)[1:-1])
    if lo > 0:
        ws += list(np.geomspace(lo, hi_f, 9)[1:-1])
    Hs = lti.freq_response(sys, np.asarray(ws))
    return all(_phi_max(_square(h, blocks)[0], d, g, beta) < 0 for h in Hs)


def _real_crossings(sys, n_real):
    """Frequencies (rad/s) where the real-parameter problem can lose stability.

    One real scalar: the frequencies where ``M(j omega)`` is real, the imaginary-axis zeros of
    ``M(s) - M(-s)`` (exact).  Several: the crossing frequency of the smallest destabilising
    perturbation found by :func:`real_stability_margin`.
    """
    from scipy.linalg import eigvals

    if n_real > 1:
        try:
            wc = real_stability_margin(sys, n_real, n_grid=5, refine=False).omega_cross
        except (ParameterError, UnstableError):
            return np.zeros(0)
        return np.array([wc]) if np.isfinite(wc) else np.zeros(0)
    A, B, C = (np.asarray(getattr(sys, k), float) for k in "ABC")
    n = A.shape[0]
    if n == 0:
        return np.zeros(0)
    A2 = np.block([[A, np.zeros((n, n))], [np.zeros((n, n)), -A]])
    B2 = np.vstack([B[:, :1], B[:, :1]])
    C2 = np.hstack([C[:1], C[:1]])
    Mx = np.block([[A2, B2], [C2, np.zeros((1, 1))]])
    Nx = np.zeros_like(Mx)
    Nx[:2 * n, :2 * n] = np.eye(2 * n)
    z = eigvals(Mx, Nx)
    z = z[np.isfinite(z)]
    z = z[np.abs(z.real) <= 1e-6 * np.maximum(np.abs(z), 1.0)]
    return np.unique(np.abs(z.imag))


def _interval(w0, cross):
    if cross is None:
        return (w0, w0)
    below = cross[cross < w0]
    above = cross[cross > w0]
    return (float(below.max()) if below.size else 0.0, float(above.min()) if above.size else np.inf)


def mu_peak(sys, blocks, omega=None, rtol: float = 2e-3, max_points: int = 3000) -> MuPeak:
    """Upper bound of the mu peak valid between and beyond the grid points.

    Parameters
    ----------
    sys : control.StateSpace
        Stable system ``M(s)`` seen by Delta.
    blocks : list of Block
        Full complex blocks and 1x1 real scalars (the AB13MD structures).
    omega : array_like, optional
        Initial grid (rad/s); default :func:`rotorlab.control.lti.default_grid`, 80 points.
    rtol : float
        Relative margin of the certified level over the grid peak (-).
    max_points : int
        Largest grid size before giving up.

    Returns
    -------
    MuPeak

    Raises
    ------
    UnstableError
        If ``sys`` is not stable (mu of an unstable ``M`` certifies nothing).
    ConvergenceError
        If the certified intervals do not cover the axis within ``max_points`` points.

    Examples
    --------
    >>> import control
    >>> g = control.ss(control.tf([1], [1, 1e-3, 1]))      # |g| peaks at 1000 at 1 rad/s
    >>> r = mu_peak(g, [Block("real", 1)], omega=[0.5, 2.0])
    >>> round(r.peak, 1)                                  # real mu: |g| where g is real
    1.0
    """
    sys = lti.as_ss(sys)
    blocks = [b if isinstance(b, Block) else Block(*b) for b in blocks]
    _check_blocks(blocks, (sys.noutputs, sys.ninputs))
    if not lti.is_stable(sys):
        raise UnstableError(message("The system seen by Delta", "stable (mu bounds hold for a "
                                    "stable M only)", f"poles up to real part "
                                    f"{float(np.max(lti.poles(sys).real)):.4g}",
                                    "close the loop with a stabilising controller first."))
    for b in blocks:
        if b.kind == "scalar" or (b.kind == "real" and b.shape[0] > 1):
            raise ParameterError(message("A block for the certified peak", "full complex or a "
                                         "1x1 real scalar", f"{b.kind} of size {b.size}",
                                         "split a repeated real scalar into 1x1 blocks "
                                         "(a conservative bound) or use mu_upper_lmi on a grid."))
    A, B, C, Dm, sq = _pad_ss(sys, blocks)
    w = lti.default_grid(sys, n=80) if omega is None else np.asarray(omega, float).ravel()
    w = np.unique(np.concatenate([[0.0], np.abs(w)]))
    pts: dict[float, tuple] = {}
    nsq = C.shape[0]
    scalar_real = len(sq) == 1 and sq[0].kind == "real"

    def evaluate(ws):
        H = lti.freq_response(sys, ws)
        for wk, Hk in zip(ws, H, strict=True):
            if scalar_real:                      # AB13MD returns no useful G for 1x1 real
                # Phi = |z|^2 - 2 g Im z - beta^2: g = 1e4 |z| sign(Im z) gives a bound that is
                # continuous in z (|z| when real); if that is 0, g puts Phi(omega_k) at -beta^2.
                z = complex(Hk[0, 0])
                sgn = 1.0 if z.imag >= 0 else -1.0
                b2 = abs(z) ** 2 - 2e4 * abs(z) * abs(z.imag)
                if z.imag == 0:
                    b, d, g = abs(z.real), np.ones(1), np.zeros(1)
                elif b2 > 0:
                    b, d, g = np.sqrt(b2), np.ones(1), np.array([1e4 * abs(z) * sgn])
                else:
                    b, d, g = 0.0, np.ones(1), np.array([abs(z) ** 2 / (2 * z.imag)])
            else:
                Hp = Hk if Hk.shape == (nsq, nsq) else _square(Hk, blocks)[0]
                b, d, g = mu_upper(Hp, sq)
            g = np.asarray(g, float) if np.size(g) else np.zeros(nsq)
            pts[float(wk)] = (float(b), np.asarray(d, float), g)

    n0 = len(w)
    if all(b.kind == "real" for b in sq):            # seed where the real problem crosses
        w = np.unique(np.concatenate([w, _real_crossings(sys, len(sq))]))
    evaluate(w)
    cmax = max(float(np.max(np.abs(lti.freq_response(sys, w)))), 1e-300)
    for _ in range(200):
        ws = np.array(sorted(pts))
        ub = np.array([pts[x][0] for x in ws])
        level = max(float(ub.max()), 1e-9 * cmax) * (1 + rtol)
        ivs = []
        for wk in ws:
            _, d, g = pts[float(wk)]
            iv = (wk, wk)
            if np.all(d > 0):
                iv = _interval(wk, _crossings(A, B, C, Dm, d, g, level))
                if not _spot_check(sys, blocks, d, g, level, wk, iv):
                    iv = (wk, wk)
            ivs.append(iv)
        ivs = np.array(ivs)
        gaps = []
        reach = 0.0 if ivs[0, 0] <= 0.0 else None
        if reach is None:
            gaps.append((0.0, ws[0]))
            reach = ws[0]
        for (lo, hi), wk in zip(ivs, ws, strict=True):
            if lo > reach * (1 + 1e-12) + 1e-300:
                gaps.append((reach, wk))
            reach = max(reach, hi)
        if np.isfinite(reach):
            gaps.append((reach, np.inf))
        if not gaps:
            i = int(np.argmax(ub))
            return MuPeak(level, float(ws[i]), ws, ub, ivs, len(pts) - n0)
        if len(pts) > max_points:
            raise ConvergenceError(message("The certified mu peak", f"the axis covered within "
                                           f"{max_points} points", f"{len(gaps)} uncovered gaps, "
                                           f"first {gaps[0]}", "raise max_points or rtol."))
        new = []
        for lo, hi in gaps:
            if not np.isfinite(hi):
                new.append(max(10 * lo, 1.0))
            elif lo <= 0:
                new.append(0.5 * hi)
            else:
                new.append(np.sqrt(lo * hi) if hi / lo > 1.01 else 0.5 * (lo + hi))
        new = [x for x in new if x not in pts]
        if not new:
            raise ConvergenceError(message("The certified mu peak", "gaps that can be bisected",
                                           f"gaps at machine precision, first {gaps[0]}",
                                           "check the scaling of the system."))
        evaluate(np.array(new))
    raise ConvergenceError(message("The certified mu peak", "the axis covered in 200 rounds",
                                   "gaps remain", "raise rtol."))


def real_stability_margin(sys, n_real: int, n_grid: int = 9, alpha_max: float = 100.0,
                          refine: bool = True) -> RealMargin:
    """Smallest real ``delta`` (max-norm) putting a pole of ``F_u(sys, diag(delta))`` on the axis.

    Parameters
    ----------
    sys : control.StateSpace
        Stable system; its first ``n_real`` inputs/outputs are the channels of the real
        scalars (``w_i = delta_i z_i``).
    n_real : int
        Number of real scalars.
    n_grid : int
        Grid points per parameter; directions are the grid points on the cube boundary.
    alpha_max : float
        Largest scale searched (-).
    refine : bool
        Refine the best direction by a local (Nelder-Mead) search.

    Returns
    -------
    RealMargin
    """
    from scipy.optimize import minimize

    N = lti.as_ss(sys, "sys")
    if not lti.is_stable(N):
        raise UnstableError(message("The nominal system (delta = 0)", "stable", "unstable",
                                    "stabilise the nominal loop first."))
    nr = int(n_real)
    if not 1 <= nr <= min(N.ninputs, N.noutputs):
        raise ParameterError(message("'n_real'", f"1..{min(N.ninputs, N.noutputs)}", n_real,
                                     "count the real-parameter channels."))
    A = np.asarray(N.A, float)
    B1 = np.asarray(N.B, float)[:, :nr]
    C1 = np.asarray(N.C, float)[:nr]
    D11 = np.asarray(N.D, float)[:nr, :nr]
    count = [0]

    def maxre(delta):
        count[0] += 1
        Dl = np.diag(delta)
        E = np.eye(nr) - D11 @ Dl
        if np.linalg.cond(E) > 1e12:
            return np.inf, np.inf
        lam = np.linalg.eigvals(A + B1 @ Dl @ np.linalg.solve(E, C1))
        i = int(np.argmax(lam.real))
        return float(lam[i].real), float(abs(lam[i].imag))

    def scale(v):
        if maxre(alpha_max * v)[0] < 0:
            return np.inf
        lo, hi = 0.0, alpha_max
        for _ in range(45):
            mid = 0.5 * (lo + hi)
            if maxre(mid * v)[0] >= 0:
                hi = mid
            else:
                lo = mid
        return hi

    g = np.linspace(-1, 1, n_grid)
    mesh = np.array(np.meshgrid(*([g] * nr), indexing="ij")).reshape(nr, -1).T
    dirs = mesh[np.max(np.abs(mesh), axis=1) > 1 - 1e-12]
    best, bv = np.inf, None
    for v in dirs:
        a = scale(v)
        if a < best:
            best, bv = a, v
    if bv is None:
        return RealMargin(0.0, np.inf, None, float("nan"), count[0])
    if refine and nr > 1:
        def f(x):
            v = np.tanh(x)
            v = v / max(np.max(np.abs(v)), 1e-12)
            return min(scale(v), 10 * alpha_max)
        x0 = np.arctanh(np.clip(bv, -0.999, 0.999))
        r = minimize(f, x0, method="Nelder-Mead", options={"maxfev": 60 * nr, "xatol": 1e-4,
                                                              "fatol": 1e-6 * best})
        if r.fun < best:
            v = np.tanh(r.x)
            best, bv = float(r.fun), v / np.max(np.abs(v))
    delta = best * bv
    _, wc = maxre(delta)
    return RealMargin(1.0 / best, float(best), delta, wc, count[0])
