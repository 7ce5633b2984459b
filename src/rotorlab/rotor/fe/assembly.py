"""Assemble the global finite-element rotor model from a :class:`~rotorlab.rotor.spec.RotorSpec`.

Thesis eq 3.1-3.5: Timoshenko shaft elements with Rayleigh damping
``C_e = alpha (M_T + M_R) + beta K_e`` (shaft only), rigid disks with gyroscopic terms, bearings
as two-node springs between the shaft and a pedestal mass on a spring to ground (or directly to
ground), lumped masses, a coupling spring to ground, and the static gravity load.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from rotorlab.core.errors import ParameterError, message
from rotorlab.rotor.fe.elements import (
    G_ACCEL,
    PLANE_U,
    PLANE_V,
    disk_matrices,
    plane_gravity_load,
    shaft_element,
)
from rotorlab.rotor.model import LinearRotorModel, Unbalance
from rotorlab.rotor.spec import POSITION_TOL, RotorSpec

#: DOF suffixes of a shaft node, in order; ``rot_u = du/dz``, ``rot_v = dv/dz`` (rad).
NODE_DOFS = ("u", "v", "rot_u", "rot_v")


def _check_size(spec: RotorSpec, n_dof: int) -> None:
    """Refuse a mesh whose dense matrices (M, C, G, K and a work copy) exhaust the memory."""
    from rotorlab.core import budget

    n_el = sum(s.n_elements for s in spec.shaft)
    budget.check(budget.dense_matrices(
        f"The FE model of '{spec.name}' ({n_el} shaft elements, {n_dof} DOFs)", n_dof, 5,
        "use fewer shaft elements: n_elements of 2-20 per section is usual (the thesis rotor "
        "has 30 in all).", seconds=5e-5 * n_el))


def build_fe_model(spec: RotorSpec, *, omit_bearings: Sequence[str] = ()) -> LinearRotorModel:
    """Build the linear finite-element rotor model.

    Parameters
    ----------
    spec : RotorSpec
        The rotor description (SI units).
    omit_bearings : sequence of str
        Names of bearings whose linear stiffness is left out (their viscous damping, the
        pedestal mass and the support spring stay). A run-up inserts the nonlinear
        ball-bearing force between the shaft station (the bearing's name) and the pedestal
        station (``meta["bearings"][name]["pedestal_station"]``, None = ground) instead.

    Returns
    -------
    LinearRotorModel
        ``M`` (kg, kg m^2), ``C`` (Rayleigh damping of the shaft plus discrete dampers,
        N s/m), ``G`` (gyroscopic, multiply by the spin speed in rad/s), ``K`` (N/m),
        ``gravity`` (N, -v). Global DOF layout: shaft node ``i`` owns DOFs ``4i .. 4i+3`` =
        ``(u, v, rot_u, rot_v)`` labelled ``"n{i}.u"`` ...; each pedestal then owns two DOFs
        ``"<pedestal>.u"``, ``"<pedestal>.v"``. Stations: every node ``"n{i}"``, every disk,
        bearing, coupling and named point mass (its node), every pedestal.

        ``meta`` holds:

        * ``"node_z"``: ndarray (n_nodes,) node positions (m);
        * ``"node_dofs"``: ndarray (n_nodes, 4) global DOF indices (u, v, rot_u, rot_v);
        * ``"dof_plane"``: ndarray (n_dof,) of ``"u"``/``"v"``, the bending plane of each DOF;
        * ``"station_node"``: dict station -> node index (shaft stations only);
        * ``"station_z"``: dict station -> axial position (m) (pedestals: their bearing's);
        * ``"elements"``: list, per shaft element, of dicts with ``"nodes"`` (i, j),
          ``"z"`` (z_i, z_j) in m, ``"dofs_u"`` and ``"dofs_v"`` (int arrays of 4: global
          indices of (w_i, w_i', w_j, w_j') in the u- and v-plane), and ``"k_plane"`` (4x4 bending
          + shear stiffness, identical for both planes, N/m). A breathing crack in element
          ``e`` with rotating-frame losses ``dk_zeta, dk_eta`` (fractions) adds, in the fixed
          frame, ``-k_plane * [[a_uu, a_uv], [a_vu, a_vv]]`` on the blocks
          ``(dofs_u|dofs_v) x (dofs_u|dofs_v)``, with ``a = T diag(f dk_zeta, f dk_eta) T^T``
          (thesis eq 3.28-3.30);
        * ``"bearings"``: dict bearing -> {``"shaft_station"``, ``"pedestal_station"`` (None
          if to ground), ``"kind"``, ``"omitted"``};
        * ``"omitted_bearings"``: list of omitted bearing names;
        * ``"shaft_mass"`` (kg) and ``"total_mass"`` (kg).

    Raises
    ------
    ParameterError
        If ``omit_bearings`` names an unknown bearing.

    Examples
    --------
    >>> from rotorlab.rotor.spec import RotorSpec
    >>> spec = RotorSpec(material={"rho": 7800, "E": 210e9},
    ...                  shaft=[{"length": 1.0, "diameter": 0.04, "n_elements": 4}],
    ...                  bearings=[{"name": "b1", "position": 0, "kxx": 1e7},
    ...                            {"name": "b2", "position": 1.0, "kxx": 1e7}])
    >>> m = build_fe_model(spec)
    >>> m.n_dof, m.station("b2")
    (20, (16, 17))
    """
    names = [b.name for b in spec.bearings]
    unknown = [n for n in omit_bearings if n not in names]
    if unknown:
        raise ParameterError(message("The bearings in 'omit_bearings'", f"among {names}",
                                     unknown, "name bearings of the rotor spec."))
    n_guess = 4 * (sum(s.n_elements for s in spec.shaft) + 1)  # before meshing: no big lists
    _check_size(spec, n_guess)
    z, elem_sec = spec.mesh()
    n_nodes = len(z)
    pedestals = [b for b in spec.bearings if b.pedestal is not None]
    n_dof = 4 * n_nodes + 2 * len(pedestals)
    _check_size(spec, n_dof)
    M = np.zeros((n_dof, n_dof))
    C = np.zeros_like(M)
    G = np.zeros_like(M)
    K = np.zeros_like(M)
    grav = np.zeros(n_dof)
    g = G_ACCEL if spec.gravity else 0.0

    dofs: list[str] = [f"n{i}.{s}" for i in range(n_nodes) for s in NODE_DOFS]
    plane = np.array(["u", "v", "u", "v"] * n_nodes + ["u", "v"] * len(pedestals))
    node_dofs = np.arange(4 * n_nodes).reshape(n_nodes, 4)

    # -- shaft ------------------------------------------------------------------------------
    elements = []
    shaft_mass = 0.0
    for e in range(n_nodes - 1):
        sec = spec.shaft[elem_sec[e]]
        mat = sec.material or spec.material
        L = z[e + 1] - z[e]
        el = shaft_element(mat.E, mat.shear_modulus, mat.rho, sec.diameter, sec.inner_diameter,
                           L, mat.nu, shear=spec.shear_deformation, rotary=spec.rotary_inertia)
        idx = np.concatenate([node_dofs[e], node_dofs[e + 1]])
        ix = np.ix_(idx, idx)
        me = el["M_T"] + el["M_R"]
        M[ix] += me
        K[ix] += el["K"]
        G[ix] += el["G"]
        C[ix] += spec.alpha * me + spec.beta * el["K"]
        q = -mat.rho * el["area"] * g
        grav[idx[PLANE_V]] += plane_gravity_load(q, L)
        shaft_mass += mat.rho * el["area"] * L
        elements.append({"nodes": (e, e + 1), "z": (float(z[e]), float(z[e + 1])),
                         "dofs_u": idx[PLANE_U].copy(), "dofs_v": idx[PLANE_V].copy(),
                         "k_plane": el["k_plane"].copy(), "section": elem_sec[e]})

    tol = POSITION_TOL * max(spec.length, 1.0)

    def node_at(pos: float) -> int:
        i = int(np.argmin(np.abs(z - pos)))
        assert abs(z[i] - pos) <= 10 * tol, "mesh lacks a node at a component position"
        return i

    stations: dict[str, tuple[int, int]] = {f"n{i}": (4 * i, 4 * i + 1) for i in range(n_nodes)}
    station_node: dict[str, int] = {f"n{i}": i for i in range(n_nodes)}
    station_z: dict[str, float] = {f"n{i}": float(z[i]) for i in range(n_nodes)}

    def add_station(name: str, node: int) -> None:
        stations[name] = (4 * node, 4 * node + 1)
        station_node[name] = node
        station_z[name] = float(z[node])

    extra_mass = 0.0
    # -- disks ---------------------------------------------------------------------------------
    for d in spec.disks:
        i = node_at(d.position)
        ip, idd = d.inertias
        Md, Gd = disk_matrices(d.mass, ip, idd)
        ix = np.ix_(node_dofs[i], node_dofs[i])
        M[ix] += Md
        G[ix] += Gd
        grav[node_dofs[i, 1]] -= d.mass * g
        extra_mass += d.mass
        add_station(d.name, i)

    # -- point masses and couplings ------------------------------------------------------------
    for p in spec.point_masses:
        i = node_at(p.position)
        for k in (0, 1):
            M[node_dofs[i, k], node_dofs[i, k]] += p.mass
        grav[node_dofs[i, 1]] -= p.mass * g
        extra_mass += p.mass
        if p.name:
            add_station(p.name, i)
    for c in spec.couplings:
        i = node_at(c.position)
        for k in (0, 1):
            j = node_dofs[i, k]
            M[j, j] += c.mass
            K[j, j] += c.stiffness
            C[j, j] += c.damping
        grav[node_dofs[i, 1]] -= c.mass * g
        extra_mass += c.mass
        add_station(c.name, i)

    # -- bearings and pedestals --------------------------------------------------------------
    bearings_meta = {}
    speed_bearings: list[dict] = []
    next_dof = 4 * n_nodes
    for b in spec.bearings:
        i = node_at(b.position)
        add_station(b.name, i)
        s_idx = node_dofs[i, :2]
        p_name = b.pedestal_name
        if b.pedestal is not None:
            ped = b.pedestal
            p_idx = np.array([next_dof, next_dof + 1])
            next_dof += 2
            dofs.extend([f"{p_name}.u", f"{p_name}.v"])
            stations[p_name] = (int(p_idx[0]), int(p_idx[1]))
            station_z[p_name] = float(z[i])
            kyy = ped.kxx if ped.kyy is None else ped.kyy
            cyy = ped.cxx if ped.cyy is None else ped.cyy
            M[p_idx, p_idx] += ped.mass
            K[p_idx, p_idx] += [ped.kxx, kyy]
            C[p_idx, p_idx] += [ped.cxx, cyy]
            grav[p_idx[1]] -= ped.mass * g
            extra_mass += ped.mass
        else:
            p_idx = None
        omitted = b.name in omit_bearings
        if not omitted:
            _add_two_node(K, s_idx, p_idx, b.stiffness_matrix())
        _add_two_node(C, s_idx, p_idx, b.damping_matrix())
        if b.table is not None and not omitted:
            # coefficients at speed 0 in K, C; speed_matrices() adds the change with speed
            speed_bearings.append({"name": b.name, "dofs": s_idx.copy(),
                                   "pedestal_dofs": None if p_idx is None else p_idx.copy(),
                                   "table": b.table, "k_ref": b.stiffness_matrix(),
                                   "c_ref": b.damping_matrix()})
        bearings_meta[b.name] = {"shaft_station": b.name, "pedestal_station": p_name,
                                 "kind": b.kind, "omitted": omitted}

    unbalances = tuple(Unbalance(u.station, u.mass * u.eccentricity, u.phase)
                       for u in spec.unbalances)
    meta = {
        "node_z": np.asarray(z), "node_dofs": node_dofs, "dof_plane": plane,
        "station_node": station_node, "station_z": station_z, "elements": elements,
        "bearings": bearings_meta, "omitted_bearings": list(omit_bearings),
        "shaft_mass": shaft_mass, "total_mass": shaft_mass + extra_mass, "kind": "fe",
    }
    if speed_bearings:
        meta["speed_bearings"] = speed_bearings
    return LinearRotorModel(M=M, C=C, G=G, K=K, dofs=tuple(dofs), stations=stations,
                            gravity=grav, unbalances=unbalances, name=spec.name, meta=meta)


def _add_two_node(A: np.ndarray, s_idx: np.ndarray, p_idx: np.ndarray | None,
                  block: np.ndarray) -> None:
    """Add a 2x2 spring/damper ``block`` between shaft DOFs and pedestal DOFs (or ground)."""
    A[np.ix_(s_idx, s_idx)] += block
    if p_idx is not None:
        A[np.ix_(p_idx, p_idx)] += block
        A[np.ix_(s_idx, p_idx)] -= block
        A[np.ix_(p_idx, s_idx)] -= block


def constrain_dofs(model: LinearRotorModel, fixed: Sequence[str]) -> LinearRotorModel:
    """Return a copy of ``model`` with DOFs removed (rigid supports: pins, clamps).

    Parameters
    ----------
    model : LinearRotorModel
        An FE model from :func:`build_fe_model` (its ``meta`` is adapted).
    fixed : sequence of str
        DOF labels to fix, e.g. ``["n0.u", "n0.v"]`` (pin) plus ``["n0.rot_u", "n0.rot_v"]``
        (clamp).

    Returns
    -------
    LinearRotorModel
        The reduced model. Stations whose translations were removed are dropped; ``meta``
        keeps ``dof_plane`` and ``node_dofs`` (-1 for a removed DOF), and ``node_z``.

    Raises
    ------
    ParameterError
        If a label is not a DOF of the model.

    Examples
    --------
    >>> from rotorlab.rotor.spec import RotorSpec
    >>> spec = RotorSpec(material={"rho": 7800, "E": 210e9},
    ...                  shaft=[{"length": 1.0, "diameter": 0.04, "n_elements": 2}])
    >>> constrain_dofs(build_fe_model(spec), ["n0.u", "n0.v"]).n_dof
    10
    """
    fixed = list(fixed)
    unknown = [f for f in fixed if f not in model.dofs]
    if unknown:
        raise ParameterError(message("The DOFs to fix", "labels of the model such as 'n0.v'",
                                     unknown, "use labels from model.dofs."))
    keep = [i for i, lab in enumerate(model.dofs) if lab not in set(fixed)]
    pos = np.full(model.n_dof, -1)
    pos[keep] = np.arange(len(keep))
    ix = np.ix_(keep, keep)
    stations = {s: (int(pos[u]), int(pos[v])) for s, (u, v) in model.stations.items()
                if pos[u] >= 0 and pos[v] >= 0}
    meta = {k: v for k, v in model.meta.items() if k in ("node_z", "station_z", "kind")}
    meta["dof_plane"] = np.asarray(model.meta["dof_plane"])[keep]
    meta["node_dofs"] = pos[np.asarray(model.meta["node_dofs"])]
    meta["fixed_dofs"] = fixed
    unb = tuple(u for u in model.unbalances if u.station in stations)
    return LinearRotorModel(M=model.M[ix], C=model.C[ix], G=model.G[ix], K=model.K[ix],
                            dofs=tuple(model.dofs[i] for i in keep), stations=stations,
                            gravity=model.gravity[keep], unbalances=unb, name=model.name, meta=meta)
