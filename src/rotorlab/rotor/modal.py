"""Modal analysis of a linear rotor: undamped modes, damped complex modes, MAC.

* Undamped natural frequencies and mass-normalised mode shapes from the generalised symmetric
  eigenproblem ``K phi = w^2 M phi`` (thesis eq 3.12; :func:`scipy.linalg.eigh`).
* Damped complex eigenvalues at a spin speed from the first-order form of
  ``M q'' + (C - Omega G) q' + K q = 0``: ``x = (q, q')``,
  ``x' = [[0, I], [-M^-1 K, -M^-1 (C - Omega G)]] x``.
* The modal assurance criterion ``MAC = |a^H b|^2 / ((a^H a) (b^H b))`` (Allemang & Brown 1982).

An isotropic rotor without gyroscopic coupling has its two bending planes uncoupled, so every
undamped frequency appears twice in the full model; the functions taking a ``plane`` solve one
plane only and return each frequency once.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
import scipy.linalg as sla

from rotorlab.core.errors import ParameterError, message
from rotorlab.core.result import Result, jsonable
from rotorlab.rotor.model import LinearRotorModel, speed_matrices

_PLANES = ("u", "v")


# -- helpers ----------------------------------------------------------------------------------
def dof_planes(model: LinearRotorModel) -> np.ndarray:
    """Bending plane (``"u"`` or ``"v"``) of every DOF, shape (n_dof,).

    Taken from ``model.meta["dof_plane"]`` when present, else from the DOF label suffix
    (``.u``/``.rot_u`` -> ``"u"``, ``.v``/``.rot_v`` -> ``"v"``).
    """
    if "dof_plane" in model.meta:
        return np.asarray(model.meta["dof_plane"])
    out = []
    for lab in model.dofs:
        suffix = lab.rsplit(".", 1)[-1]
        if suffix in ("u", "rot_u", "x"):
            out.append("u")
        elif suffix in ("v", "rot_v", "y"):
            out.append("v")
        else:
            raise ParameterError(message(f"The DOF label '{lab}'", "ending in .u, .v, .rot_u or .rot_v",
                                         lab, "label the DOFs by plane or set meta['dof_plane']."))
    return np.asarray(out)


def plane_indices(model: LinearRotorModel, plane: str) -> np.ndarray:
    """Global DOF indices of one bending plane (``"u"`` horizontal, ``"v"`` vertical)."""
    if plane not in _PLANES:
        raise ParameterError(message("The 'direction'/'plane'", "'u' (horizontal) or 'v' (vertical)",
                                     plane, "pass 'u' or 'v'."))
    return np.flatnonzero(dof_planes(model) == plane)


def planes_uncoupled(model: LinearRotorModel, tol: float = 1e-12) -> bool:
    """True if ``M`` and ``K`` have no coupling between the u- and v-plane DOFs."""
    iu, iv = plane_indices(model, "u"), plane_indices(model, "v")
    for A in (model.M, model.K):
        scale = np.max(np.abs(A)) or 1.0
        if np.max(np.abs(A[np.ix_(iu, iv)]), initial=0.0) > tol * scale:
            return False
    return True


def planes_identical(model: LinearRotorModel, tol: float = 1e-12) -> bool:
    """True if the planes are uncoupled and the u-plane ``M``, ``K`` equal the v-plane ones
    (an isotropic rotor: each undamped frequency appears once per plane)."""
    if not planes_uncoupled(model, tol):
        return False
    iu, iv = plane_indices(model, "u"), plane_indices(model, "v")
    if len(iu) != len(iv):
        return False
    for A in (model.M, model.K):
        scale = np.max(np.abs(A)) or 1.0
        if np.max(np.abs(A[np.ix_(iu, iu)] - A[np.ix_(iv, iv)]), initial=0.0) > tol * scale:
            return False
    return True


def mac(phi_a: np.ndarray, phi_b: np.ndarray) -> np.ndarray:
    """Modal assurance criterion between two sets of mode shapes.

    Parameters
    ----------
    phi_a : ndarray of shape (n, ma) or (n,)
        Mode shapes as columns (real or complex).
    phi_b : ndarray of shape (n, mb) or (n,)
        Mode shapes as columns.

    Returns
    -------
    ndarray of shape (ma, mb)
        ``MAC[i, j] = |a_i^H b_j|^2 / ((a_i^H a_i)(b_j^H b_j))``, in [0, 1].

    Examples
    --------
    >>> import numpy as np
    >>> mac(np.array([1.0, 2.0]), np.array([-2.0, -4.0]))
    array([[1.]])
    """
    a = np.asarray(phi_a)
    b = np.asarray(phi_b)
    a = a[:, None] if a.ndim == 1 else a
    b = b[:, None] if b.ndim == 1 else b
    if a.shape[0] != b.shape[0]:
        raise ParameterError(message("The mode shapes given to mac()", "of equal length",
                                     (a.shape, b.shape), "compare shapes on the same DOFs."))
    num = np.abs(a.conj().T @ b) ** 2
    den = np.outer(np.sum(np.abs(a) ** 2, axis=0), np.sum(np.abs(b) ** 2, axis=0))
    return np.real(num / np.where(den > 0, den, 1.0))


# -- undamped ---------------------------------------------------------------------------------
def undamped_modes(model: LinearRotorModel, n_modes: int | None = None,
                   plane: str | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Undamped natural frequencies and mass-normalised mode shapes.

    Parameters
    ----------
    model : LinearRotorModel
        The rotor model (``C`` and ``G`` are ignored).
    n_modes : int, optional
        Number of lowest modes (all if None).
    plane : {"u", "v"}, optional
        Solve one bending plane only (requires uncoupled planes); None solves the full model.

    Returns
    -------
    freqs_hz : ndarray of shape (n_modes,)
        Natural frequencies (Hz), ascending; rigid-body modes give 0.
    shapes : ndarray of shape (n_dof, n_modes)
        Mode shapes on the full DOF vector (zero outside ``plane``), ``phi^T M phi = 1``.
    idx : ndarray of int
        The DOF indices that were solved.

    Raises
    ------
    ParameterError
        If ``plane`` is given but the planes are coupled, or ``n_modes`` is out of range.
    """
    if plane is not None:
        if not planes_uncoupled(model):
            raise ParameterError(message(
                "The model passed with a single plane", "uncoupled between the u and v planes "
                "(isotropic, no cross-coupled bearings)", "coupled M or K",
                "pass plane=None to solve the full model."))
        idx = plane_indices(model, plane)
    else:
        idx = np.arange(model.n_dof)
    n = len(idx)
    n_modes = n if n_modes is None else int(n_modes)
    if not 1 <= n_modes <= n:
        raise ParameterError(message("The 'n_modes'", f"an integer in [1, {n}]", n_modes,
                                     "ask for fewer modes or refine the mesh."))
    Ms = model.M[np.ix_(idx, idx)]
    Ks = model.K[np.ix_(idx, idx)]
    w2, vec = sla.eigh(Ks, Ms, subset_by_index=[0, n_modes - 1])
    freqs = np.sqrt(np.clip(w2, 0.0, None)) / (2.0 * np.pi)
    shapes = np.zeros((model.n_dof, n_modes))
    shapes[idx] = _fix_sign(vec)
    return freqs, shapes, idx


def _fix_sign(vec: np.ndarray) -> np.ndarray:
    """Make the largest-magnitude component of each column positive (deterministic signs)."""
    out = np.array(vec, copy=True)
    k = np.argmax(np.abs(out), axis=0)
    s = np.sign(out[k, np.arange(out.shape[1])])
    s[s == 0] = 1.0
    return out * s


def modal_at_stations(model: LinearRotorModel, stations: Sequence[str], n_modes: int,
                      direction: str = "v", normalize: str = "max") -> tuple[np.ndarray, np.ndarray]:
    """Undamped frequencies and mode-shape components at named stations, one plane only.

    Used to tune a discrete model to the FE model (thesis eq 3.12-3.13). The two planes of an
    isotropic rotor are uncoupled at standstill, so one plane is solved and each frequency is
    returned once.

    Parameters
    ----------
    model : LinearRotorModel
        The rotor model.
    stations : sequence of str
        Station names (e.g. ``["pedestal1", "bearing1", "disk1", "bearing2", "pedestal2",
        "disk2", "coupling"]``).
    n_modes : int
        Number of lowest modes.
    direction : {"v", "u"}
        Vertical (default) or horizontal translational DOF of the stations.
    normalize : {"max", "mass"}
        ``"max"``: each mode scaled so that its largest-magnitude station component is +1;
        ``"mass"``: mass-normalised over the whole plane (``phi^T M phi = 1``, kg^-1/2), sign
        fixed so the largest station component is positive.

    Returns
    -------
    freqs_hz : ndarray of shape (n_modes,)
        Natural frequencies (Hz), ascending.
    shapes : ndarray of shape (n_modes, n_stations)
        Mode-shape components at the stations (m per unit modal coordinate).

    Examples
    --------
    >>> from rotorlab.rotor.spec import RotorSpec
    >>> from rotorlab.rotor.fe import build_fe_model
    >>> spec = RotorSpec(material={"rho": 7800, "E": 210e9},
    ...     shaft=[{"length": 1.0, "diameter": 0.04, "n_elements": 6}],
    ...     disks=[{"name": "d", "position": 0.5, "mass": 5, "ip": 0.01, "id": 0.005}],
    ...     bearings=[{"name": "b1", "position": 0, "kxx": 1e9}, {"name": "b2", "position": 1, "kxx": 1e9}])
    >>> f, s = modal_at_stations(build_fe_model(spec), ["b1", "d", "b2"], 2)
    >>> s.shape, float(s[0, 1])
    ((2, 3), 1.0)
    """
    if normalize not in ("max", "mass"):
        raise ParameterError(message("The 'normalize' option", "'max' or 'mass'", normalize,
                                     "pass normalize='max' or 'mass'."))
    col = 0 if direction == "u" else 1
    plane_indices(model, direction)  # validates direction
    idx = [model.station(s)[col] for s in stations]
    freqs, shapes, _ = undamped_modes(model, n_modes, plane=direction)
    st = shapes[idx].T.copy()  # (n_modes, n_stations)
    for r in range(st.shape[0]):
        k = int(np.argmax(np.abs(st[r])))
        peak = st[r, k]
        if peak == 0:
            continue
        st[r] *= (1.0 / peak) if normalize == "max" else np.sign(peak)
    return freqs, st


# -- damped -----------------------------------------------------------------------------------
def state_matrix(model: LinearRotorModel, omega: float = 0.0) -> np.ndarray:
    """First-order system matrix ``A`` (2 n_dof x 2 n_dof) at spin speed ``omega`` (rad/s)."""
    n = model.n_dof
    K, C = speed_matrices(model, omega)  # speed-dependent bearing tables
    Minv_K = np.linalg.solve(model.M, K)
    Minv_D = np.linalg.solve(model.M, C - omega * model.G)
    A = np.zeros((2 * n, 2 * n))
    A[:n, n:] = np.eye(n)
    A[n:, :n] = -Minv_K
    A[n:, n:] = -Minv_D
    return A


def damped_modes(model: LinearRotorModel, omega: float = 0.0, n_modes: int | None = None,
                 *, return_left: bool = False, start: tuple | None = None):
    """Damped complex eigenvalues and eigenvectors at spin speed ``omega``.

    Parameters
    ----------
    model : LinearRotorModel
        The rotor model.
    omega : float
        Spin speed (rad/s).
    n_modes : int, optional
        Keep the ``n_modes`` oscillatory eigenvalues of lowest ``|lambda|`` (all if None).
        Ordering by ``|lambda|`` (the undamped natural frequency for proportional damping)
        keeps the nearly critically damped high-frequency modes, whose damped frequency
        ``Im(lambda)`` can be small, out of the low-frequency set.
    return_left : bool
        Also return the full right and left state eigenvector matrices (for modal
        superposition).
    start : (lam, vecs), optional
        Modes of a nearby speed (e.g. the previous Campbell speed): the start vector of the
        Arnoldi iteration (fewer iterations, same result).

    Returns
    -------
    lam : ndarray of shape (m,)
        Eigenvalues ``sigma + i w_d`` (1/s) with ``w_d > 0``, ascending ``|lambda|``.
    vecs : ndarray of shape (n_dof, m)
        Displacement part of the right eigenvectors, each scaled to unit norm.
    (lam_all, X, Y) : only with ``return_left``
        All 2 n_dof eigenvalues, right eigenvectors and left eigenvectors of ``A``.
    """
    if return_left:
        lam_all, Y, X = sla.eig(state_matrix(model, omega), left=True, right=True)
    else:
        lam_all, X = _eig_lowest(model, omega, n_modes, start)
    scale = np.max(np.abs(lam_all)) if lam_all.size else 1.0
    keep = np.flatnonzero(lam_all.imag > 1e-9 * max(scale, 1.0))
    keep = keep[np.argsort(np.abs(lam_all[keep]), kind="stable")]
    if n_modes is not None:
        keep = keep[:n_modes]
    n = model.n_dof
    vecs = X[:n, keep]
    vecs = vecs / np.linalg.norm(vecs, axis=0)
    if return_left:
        return lam_all[keep], vecs, (lam_all, X, Y)
    return lam_all[keep], vecs


#: State sizes from which a few lowest modes are found by shift-invert Krylov iteration
#: (below it LAPACK's dense solver is faster; measured on 52- and 124-DOF rotors).
ARNOLDI_MIN_STATES = 80

#: Relative residual ``||T x - mu x|| / |mu|`` at which a Ritz pair counts as converged.
KRYLOV_RTOL = 1e-12

#: Relative distance below which two wanted eigenvalues count as repeated: the Krylov
#: iteration resolves such clusters poorly (an isotropic rotor at standstill, a free-free
#: shaft's rigid-body modes), so those speeds go to the dense solver.
KRYLOV_CLUSTER = 1e-6

#: Krylov vectors beyond the ``2 n_modes + 8`` returned ones before the first convergence test.
KRYLOV_EXTRA = 32


def _shift(model: LinearRotorModel, K: np.ndarray) -> float:
    """The small negative real shift of the shift-invert iteration (1/s)."""
    dm = np.diag(model.M)
    scale = float(np.sqrt(np.max(np.abs(np.diag(K)) / np.where(dm > 0, dm, np.inf))) + 1.0)
    return -1e-3 * scale


def _eig_lowest(model: LinearRotorModel, omega: float, n_modes: int | None,
                start: tuple | None = None):
    """Eigenvalues/vectors of the state matrix at ``omega``: all (dense LAPACK), or, for large
    models and few modes, the ``2 n_modes + 8`` of lowest ``|lambda|`` by a shift-invert
    Krylov iteration around a small negative real shift ``sigma``
    (:func:`_eig_krylov`). The dense solver is the fallback."""
    n = model.n_dof
    m = 2 * n
    if n_modes is None or m < ARNOLDI_MIN_STATES or 2 * (2 * n_modes + 8) >= m:
        return np.linalg.eig(state_matrix(model, omega))
    out = _eig_krylov(model, omega, n_modes, start)
    return out if out is not None else np.linalg.eig(state_matrix(model, omega))


def _qr2(Z: np.ndarray, V: np.ndarray, tiny: float, rng) -> tuple[np.ndarray, np.ndarray]:
    """QR of two row vectors orthogonal to the rows of ``V``: ``Z^T = Q^T R`` by Gram-Schmidt
    (repeated once), ``Q`` (2, m) orthonormal rows, ``R`` (2, 2) upper triangular. A direction
    of norm <= ``tiny`` (deflation: an invariant subspace) gets ``R[c, c] = 0`` and a fresh
    random row orthogonal to ``V`` and the other row."""
    m = Z.shape[1]
    Q = np.zeros((2, m))
    R = np.zeros((2, 2))
    for c in (0, 1):
        z = Z[c].copy()
        for _ in range(2):
            h = Q[:c] @ z
            z -= h @ Q[:c]
            R[:c, c] += h
        nz = float(np.sqrt(z @ z))
        if nz > tiny:
            R[c, c] = nz
            Q[c] = z / nz
            continue
        f = rng.standard_normal(m)
        for _ in range(2):
            f -= (V @ f) @ V + (Q[:c] @ f) @ Q[:c]
        Q[c] = f / np.linalg.norm(f)
    return Q, R


def _eig_krylov(model: LinearRotorModel, omega: float, n_modes: int, start: tuple | None):
    """Lowest-``|lambda|`` eigenpairs by Arnoldi on the explicit shift-inverted operator.

    ``T = (A - sigma I)^-1`` is formed once per speed through the n x n quadratic pencil:
    ``T [a; b] = [x; a + sigma x]`` with ``x = -Q^-1 (E a + M b)``, ``Q = K + sigma D +
    sigma^2 M``, ``E = D + sigma M``, ``D = C - Omega G`` (one real solve with 2n right-hand
    sides). A block Arnoldi basis (block size 2, so the double eigenvalues of an isotropic
    rotor are found; classical Gram-Schmidt twice) grows by 16 vectors until the
    wanted Ritz pairs (the lowest ``|lambda|`` up to the ``n_modes``-th oscillatory one, and
    their conjugates) have relative residuals below :data:`KRYLOV_RTOL` (Saad 2011,
    *Numerical methods for large eigenvalue problems*, ch. 6). Started from the previous
    speed's modes (``start``) plus a seeded random part. Returns None when it does not
    converge within ``2 n`` vectors, ``Q`` is singular or wanted eigenvalues are (nearly)
    repeated (:data:`KRYLOV_CLUSTER`); the caller then solves densely.
    """
    n = model.n_dof
    m = 2 * n
    K, C = speed_matrices(model, omega)
    M = model.M
    D = C - omega * model.G
    sig = _shift(model, K)
    try:
        X = -sla.solve(K + sig * D + sig * sig * M, np.hstack([D + sig * M, M]),
                       check_finite=False)
    except (ValueError, np.linalg.LinAlgError):
        return None
    if not np.all(np.isfinite(X)):
        return None
    T = np.empty((m, m))
    T[:n] = X
    T[n:] = sig * X
    T[n:, :n] += np.eye(n)
    rng = np.random.default_rng(12345)  # reproducible start
    V0 = rng.standard_normal((2, m))
    if start is not None:  # the previous speed's modes span nearly the wanted subspace
        lam0, vec0 = start
        w = np.concatenate([vec0.sum(axis=1), (vec0 * lam0[None, :]).sum(axis=1)
                            / max(float(np.max(np.abs(lam0))), 1.0)])
        for r, part in enumerate((w.real, w.imag)):
            if np.all(np.isfinite(part)) and np.any(part):
                V0[r] = part / np.linalg.norm(part) + 0.1 * V0[r] / np.linalg.norm(V0[r])
    k = 2 * n_modes + 8
    pmax = m - m % 2
    V = np.zeros((pmax + 2, m))  # basis vectors as rows
    W = np.zeros((pmax, m))      # T applied to them
    V[:2] = np.linalg.qr(V0.T)[0].T
    j = 0
    B = np.zeros((2, 2))  # T V_p = V_p H_p + [v_p, v_p+1] B E_p^T
    p = min(k + KRYLOV_EXTRA + (k + KRYLOV_EXTRA) % 2, pmax)
    while True:
        while j < p:  # block Arnoldi, block size 2 (finds double eigenvalues)
            Wb = V[j:j + 2] @ T.T
            W[j:j + 2] = Wb
            Vj = V[:j + 2]
            for _ in range(2):  # classical Gram-Schmidt, twice
                Wb = Wb - (Wb @ Vj.T) @ Vj
            q, B = _qr2(Wb, Vj, 1e-13 * float(np.max(np.abs(W[j:j + 2]))), rng)
            V[j + 2:j + 4] = q
            j += 2
        Vp = V[:p]
        mu, Y = np.linalg.eig(Vp @ W[:p].T)
        lam = sig + 1.0 / mu
        order = np.argsort(np.abs(lam), kind="stable")
        scale = max(float(np.max(np.abs(lam))), 1.0)
        osc = np.flatnonzero(lam[order].imag > 1e-9 * scale)
        if len(osc) >= n_modes and int(osc[n_modes - 1]) + 2 < p:
            want = order[:int(osc[n_modes - 1]) + 2]
            res = np.linalg.norm(B @ Y[p - 2:, want], axis=0) / np.abs(mu[want])
            if np.all(res < KRYLOV_RTOL):
                lw = lam[want][lam[want].imag >= 0]  # conjugates share the real part
                dist = np.abs(lw[:, None] - lw[None, :]) + np.diag(np.full(len(lw), np.inf))
                if np.any(dist <= KRYLOV_CLUSTER * np.abs(lw)[:, None]):
                    return None  # (nearly) repeated eigenvalues: solved densely
                keep = order[:min(k, p)]
                return lam[keep], Vp.T @ Y[:, keep]
        if p >= pmax:
            return None
        p = min(p + 16, pmax)


def damping_ratio(lam: np.ndarray) -> np.ndarray:
    """Damping ratios ``-Re(lam) / |lam|`` (-) of complex eigenvalues."""
    lam = np.asarray(lam)
    return -lam.real / np.abs(lam)


# -- analysis + result ------------------------------------------------------------------------
class ModalResult(Result):
    """Undamped and damped modes of a rotor.

    Data variables: ``freq_hz`` (mode), ``shape`` (mode, dof) mass-normalised undamped shapes,
    ``shape_u``/``shape_v`` (mode, node) translational components along the shaft,
    ``damped_freq_hz``, ``damping_ratio`` (damped_mode), coordinates ``node_z_m``.
    """

    def summary(self) -> dict[str, Any]:
        d = self.data
        return jsonable({
            "kind": self.kind,
            "model": d.attrs.get("model", ""),
            "plane": d.attrs.get("plane", "both"),
            "speed_hz": float(d.attrs.get("speed_hz", 0.0)),
            "natural_frequencies_hz": np.round(d["freq_hz"].values, 4),
            "mode_planes": [str(x) for x in d["mode_plane"].values] if "mode_plane" in d else
            [d.attrs.get("plane", "v")] * d.sizes["mode"],
            "damped_frequencies_hz": np.round(d["damped_freq_hz"].values, 4),
            "damping_ratios": np.round(d["damping_ratio"].values, 6),
            "damped_whirl": [str(x) for x in d["whirl"].values] if "whirl" in d else [],
        })

    def plot(self, ax=None, n_modes: int | None = None):
        """Plot the undamped mode shapes (vertical plane) along the shaft."""
        import matplotlib.pyplot as plt

        if ax is None:
            _, ax = plt.subplots(figsize=(7, 4))
        d = self.data
        z = d["node_z_m"].values
        nm = d.sizes["mode"] if n_modes is None else min(n_modes, d.sizes["mode"])
        comp = "shape_v" if d.attrs.get("plane", "v") != "u" else "shape_u"
        planes = [str(x) for x in d["mode_plane"].values] if "mode_plane" in d else [comp[-1]] * nm
        for r in range(nm):
            pl = planes[r] if planes[r] in ("u", "v") else comp[-1]
            s = d[f"shape_{pl}"].values[r]
            peak = np.max(np.abs(s)) or 1.0
            ax.plot(z, s / peak, marker=".", label=f"{d['freq_hz'].values[r]:.1f} Hz ({planes[r]})")
        groups: dict[float, list[str]] = {}
        for name, zz in zip(_attr_list(d, "station_names"), _attr_list(d, "station_z"), strict=False):
            groups.setdefault(round(float(zz), 9), []).append(str(name))
        for zz, names in groups.items():
            ax.axvline(zz, color="0.8", lw=0.8)
            ax.text(zz, 1.05, "/".join(names), rotation=90, fontsize=7, va="bottom", ha="center")
        ax.axhline(0, color="k", lw=0.5)
        ax.set_xlabel("axial position (m)")
        ax.set_ylabel("normalised deflection in the mode's plane (-)")
        ax.set_title("Undamped mode shapes")
        ax.legend(fontsize=8)
        return ax


def _attr_list(ds, key: str) -> list:
    """A list attribute, also when it was stored as a JSON string in a netCDF file."""
    v = ds.attrs.get(key, [])
    if isinstance(v, str):
        import json

        try:
            v = json.loads(v)
        except ValueError:
            v = [v]
    return list(np.atleast_1d(v)) if not isinstance(v, list) else v


def modal_analysis(model: LinearRotorModel, n_modes: int = 6, omega: float = 0.0,
                   plane: str | None = "auto") -> ModalResult:
    """Undamped modes (one plane if uncoupled) and damped modes at spin speed ``omega``.

    Parameters
    ----------
    model : LinearRotorModel
        The rotor model (not modified).
    n_modes : int
        Number of undamped modes (distinct ones when a single plane is solved); the damped
        analysis keeps ``2 n_modes`` (forward and backward, or both planes).
    omega : float
        Spin speed for the damped analysis (rad/s).
    plane : {"auto", "u", "v", "both", None}
        ``"auto"``: the vertical plane if the two planes are uncoupled and identical
        (isotropic: each frequency once), both planes solved separately if uncoupled but
        different (anisotropic bearings: ``n_modes`` per plane, labelled ``u``/``v``), else
        the full model (coupled planes, labelled by the plane holding most of the shape, or
        ``uv`` if neither holds 90 %).

    Returns
    -------
    ModalResult
        ``mode_plane`` (mode) labels each undamped mode's plane; ``whirl`` (damped_mode) each
        damped mode's whirl at ``omega`` (``forward``, ``backward`` or ``planar``, from the
        orbit of its eigenvector, :func:`rotorlab.rotor.campbell.whirl_directions`).
    """
    import xarray as xr

    if plane == "auto":
        if planes_identical(model):
            plane = "v"
        elif planes_uncoupled(model):
            plane = "both"
        else:
            plane = None
    from rotorlab.core import budget

    budget.check(budget.eigen_solves(f"The modal analysis of '{model.name}' ({model.n_dof} DOFs)",
                                     2 * model.n_dof, 2, "use fewer shaft elements "
                                     "(n_elements) or a reduced model."))
    if plane == "both":
        parts = []
        for pl in _PLANES:
            n_pl = len(plane_indices(model, pl))
            f_pl, s_pl, _ = undamped_modes(model, min(n_modes, n_pl), plane=pl)
            parts += [(f, s_pl[:, i], pl) for i, f in enumerate(f_pl)]
        parts.sort(key=lambda t: t[0])
        freqs = np.array([t[0] for t in parts])
        shapes = np.column_stack([t[1] for t in parts])
        planes = [t[2] for t in parts]
        n_damped = 2 * n_modes
    else:
        n_avail = len(plane_indices(model, plane)) if plane else model.n_dof
        freqs, shapes, _ = undamped_modes(model, min(n_modes, n_avail), plane=plane)
        planes = [plane] * len(freqs) if plane else _shape_planes(model, shapes)
        n_damped = 2 * n_modes
    lam, vecs = damped_modes(model, omega, n_damped)
    from rotorlab.rotor.campbell import whirl_directions

    w, _, _ = whirl_directions(model, lam, vecs)
    whirl = np.array([{1: "forward", -1: "backward"}.get(int(x), "planar") for x in w])
    nm = len(freqs)
    coords: dict[str, Any] = {"mode": np.arange(1, nm + 1), "dof": list(model.dofs),
                              "damped_mode": np.arange(1, len(lam) + 1)}
    data_vars: dict[str, Any] = {
        "freq_hz": ("mode", freqs, {"units": "Hz"}),
        "mode_plane": ("mode", np.array(planes, dtype=str)),
        "shape": (("mode", "dof"), shapes.T, {"units": "1/sqrt(kg)",
                                              "normalisation": "phi^T M phi = 1"}),
        "damped_freq_hz": ("damped_mode", lam.imag / (2 * np.pi), {"units": "Hz"}),
        "damping_ratio": ("damped_mode", damping_ratio(lam), {"units": "1"}),
        "eigenvalue": ("damped_mode", lam, {"units": "1/s"}),
        "whirl": ("damped_mode", whirl),
    }
    attrs: dict[str, Any] = {"model": model.name, "plane": plane or "both",
                             "speed_hz": omega / (2 * np.pi)}
    if "node_dofs" in model.meta:
        nd = np.asarray(model.meta["node_dofs"])
        coords["node_z_m"] = ("node", np.asarray(model.meta["node_z"]))
        padded = np.vstack([shapes, np.zeros((1, nm))])  # index -1 (fixed DOF) -> zero row
        data_vars["shape_u"] = (("mode", "node"), padded[np.where(nd[:, 0] >= 0, nd[:, 0], -1)].T)
        data_vars["shape_v"] = (("mode", "node"), padded[np.where(nd[:, 1] >= 0, nd[:, 1], -1)].T)
        named = {k: v for k, v in model.meta.get("station_z", {}).items()
                 if not (k.startswith("n") and k[1:].isdigit())}
        attrs["station_names"] = list(named)
        attrs["station_z"] = [float(v) for v in named.values()]
    else:
        st = list(model.stations)
        coords["node_z_m"] = ("node", np.arange(len(st), dtype=float))
        data_vars["shape_u"] = (("mode", "node"), shapes[[model.stations[s][0] for s in st]].T)
        data_vars["shape_v"] = (("mode", "node"), shapes[[model.stations[s][1] for s in st]].T)
        attrs["station_names"] = st
        attrs["station_z"] = list(range(len(st)))
    ds = xr.Dataset(data_vars, coords=coords, attrs=attrs)
    return ModalResult(ds)


def _shape_planes(model: LinearRotorModel, shapes: np.ndarray) -> list[str]:
    """Plane label of each (full-model) mode shape: the plane with >= 90 % of its squared
    norm, else ``"uv"``."""
    iu, iv = plane_indices(model, "u"), plane_indices(model, "v")
    out = []
    for r in range(shapes.shape[1]):
        eu = float(np.sum(shapes[iu, r] ** 2))
        ev = float(np.sum(shapes[iv, r] ** 2))
        tot = eu + ev or 1.0
        out.append("u" if eu / tot >= 0.9 else "v" if ev / tot >= 0.9 else "uv")
    return out


def validate_sweep_config(config: dict) -> None:
    """The input checks of :func:`sweep_metrics` without the computation (grid validation).

    Raises
    ------
    ParameterError
        A missing [rotor] table, a bad rotor spec, or bad ``[modal]`` options.
    """
    _sweep_inputs(config)


def _sweep_inputs(config: dict):
    from rotorlab.rotor.spec import RotorSpec

    if "rotor" not in config:
        raise ParameterError(message("The sweep's base config", "a [rotor] table", sorted(config),
                                     "point base at a rotor TOML (e.g. chapter3_rotor.toml)."))
    opts = dict(config.get("modal", {}))
    n, speed_hz = opts.pop("n_modes", 6), opts.pop("speed_hz", 0.0)
    if isinstance(n, bool) or not isinstance(n, int) or n < 1:
        raise ParameterError(message("The key 'modal.n_modes'", "an integer >= 1", n,
                                     "write e.g. n_modes = 6."))
    if isinstance(speed_hz, bool) or not isinstance(speed_hz, (int, float)) \
            or not np.isfinite(speed_hz) or speed_hz < 0:
        raise ParameterError(message("The key 'modal.speed_hz'", "a finite number >= 0 (Hz)",
                                     speed_hz, "write e.g. speed_hz = 20.0."))
    if opts:
        raise ParameterError(message("The [modal] table of the sweep", "only n_modes and "
                                     "speed_hz", sorted(opts), "remove the other keys."))
    return RotorSpec.from_dict(config["rotor"]), n, float(speed_hz)


def sweep_metrics(config: dict) -> dict[str, Any]:
    """The sweep engine's ``"modal"`` analysis: natural frequencies of an FE rotor config.

    Parameters
    ----------
    config : dict
        A mapping with a ``[rotor]`` table (:class:`rotorlab.rotor.spec.RotorSpec`) and an
        optional ``[modal]`` table with ``n_modes`` (default 6) and ``speed_hz`` (default 0).

    Returns
    -------
    dict
        ``frequency_hz`` (array of shape (n_modes,), damped natural frequencies at the speed)
        and ``damping_ratio`` (same shape).

    Examples
    --------
    >>> cfg = {"rotor": {"material": {"rho": 7800.0, "E": 2.1e11, "nu": 0.3},
    ...        "shaft": [{"length": 1.0, "diameter": 0.05, "n_elements": 6}],
    ...        "bearings": [{"name": "b1", "position": 0.0, "kxx": 1e9},
    ...                     {"name": "b2", "position": 1.0, "kxx": 1e9}]},
    ...        "modal": {"n_modes": 2}}
    >>> m = sweep_metrics(cfg)
    >>> m["frequency_hz"].shape
    (2,)
    """
    from rotorlab.rotor.fe import build_fe_model

    spec, n, speed_hz = _sweep_inputs(config)
    model = build_fe_model(spec)
    lam, _ = damped_modes(model, omega=2 * np.pi * speed_hz, n_modes=n)
    return {"frequency_hz": np.abs(lam.imag) / (2 * np.pi), "damping_ratio": damping_ratio(lam)}
