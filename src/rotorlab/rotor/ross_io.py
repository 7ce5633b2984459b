"""Read a rotor saved by ROSS (its TOML save format) into a :class:`RotorSpec`.

ROSS (Timbo et al. 2020, J. Open Source Softw. 5, 2120; https://github.com/petrobras/ross)
saves a rotor as one TOML table per element, keyed ``"<ElementClass>_<tag>"``:

* ``ShaftElement``: ``L`` (m), ``idl``/``odl``/``idr``/``odr`` (m), ``n`` (element index;
  concentric layers share one ``n``), flags ``shear_effects``, ``rotary_inertia``,
  ``gyroscopic``, Rayleigh ``alpha``/``beta``, and a ``material`` sub-table (``rho``, ``E``,
  ``G_s``);
* ``DiskElement``: ``n`` (node), ``m`` (kg), ``Id``, ``Ip`` (kg m^2);
* ``BearingElement``: ``n`` (node), coefficient lists ``kxx``, ``kyy``, ``kxy``, ``kyx``,
  ``cxx`` ... (one value per entry of ``frequency``), ``mxx`` ... (bearing mass);
* ``PointMass``: ``n``, ``m`` or ``mx``/``my``.

Supported here: cylindrical shaft elements (layers of one material merged when they form a
single annulus), disks, linear bearings to ground (coefficients that vary over ``frequency``
become a speed table, :func:`rotorlab.rotor.bearing_table.table_from_ross`, interpolated by
ROSS's rule), point masses on shaft nodes. Anything else (seals, fluid-film, magnetic or
6-DOF bearings, tapered elements, bearings linked to support nodes, multi-material layers) raises a :class:`ParameterError` naming the elements. The shear
coefficient is always Cowper's (ROSS's default, ``shear_method_calc = "cowper"``).
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

import numpy as np

from rotorlab.core.errors import ConfigError, ParameterError
from rotorlab.core.spec import read_toml
from rotorlab.rotor.spec import RotorSpec

SUPPORTED = ("ShaftElement", "DiskElement", "BearingElement", "PointMass")


def _element_type(key: str) -> str:
    return key.split("_", 1)[0]


def _tag(key: str, table: dict) -> str:
    raw = str(table.get("tag", key.split("_", 1)[-1]))
    return re.sub(r"\s+", "_", raw.strip()) or key


def _varies(table: dict) -> bool:
    """True if any of the eight bearing coefficients changes over the ``frequency`` list."""
    for name in ("kxx", "kxy", "kyx", "kyy", "cxx", "cxy", "cyx", "cyy"):
        arr = np.atleast_1d(np.asarray(table.get(name, 0.0), dtype=float))
        if arr.size > 1 and np.ptp(arr) > 1e-12 * max(np.max(np.abs(arr)), 1.0):
            return True
    return False


def _scalar(table: dict, name: str, key: str, default: float = 0.0) -> float:
    """Single value of a ROSS coefficient (list or number); lists must be constant."""
    v = table.get(name, default)
    arr = np.atleast_1d(np.asarray(v, dtype=float))
    if arr.size == 0:
        return float(default)
    if np.ptp(arr) > 1e-12 * max(np.max(np.abs(arr)), 1.0):
        raise ParameterError(
            f"The ROSS element '{key}' has frequency-dependent '{name}' ({arr.size} values). "
            "rotorlab's FE model takes constant bearing coefficients. Fix: save the bearing "
            "with one coefficient set, or pick a value for the speed of interest.")
    return float(arr[0])


def read_ross(path: str | Path, *, name: str | None = None) -> RotorSpec:
    """Read a ROSS rotor TOML file into a :class:`RotorSpec`.

    Parameters
    ----------
    path : str or Path
        The ROSS save file.
    name : str, optional
        Name of the rotor spec (default: the file stem).

    Returns
    -------
    RotorSpec
        One shaft section per ROSS shaft element (``n_elements = 1``), so the mesh is kept;
        disks, bearings and point masses named after their ROSS tags at their node positions.

    Raises
    ------
    ConfigError
        If the file is missing or not TOML, or holds no shaft elements.
    ParameterError
        If it contains element types or features that are not supported (named in the
        message).
    """
    data = read_toml(path)
    return ross_dict_to_spec(data, name=name or Path(path).stem, source=str(path))


def ross_dict_to_spec(data: dict[str, Any], *, name: str = "ross_rotor",
                      source: str = "ROSS data") -> RotorSpec:
    """Convert a parsed ROSS TOML mapping to a :class:`RotorSpec` (see :func:`read_ross`)."""
    tables = {k: v for k, v in data.items() if isinstance(v, dict) and k != "parameters"}
    shafts = [(k, v) for k, v in tables.items() if _element_type(k) == "ShaftElement"]
    if not shafts:
        raise ConfigError(f"{source}: no ShaftElement tables found; this does not look like a "
                          "ROSS rotor save file. Fix: pass a file written by ross.Rotor.save() (a rotorlab config with a [rotor] table is read without --ross).")
    unsupported = sorted(k for k in tables if _element_type(k) not in SUPPORTED)
    if unsupported:
        kinds = sorted({_element_type(k) for k in unsupported})
        raise ParameterError(
            f"{source}: the ROSS element types {kinds} are not supported by rotorlab's FE import "
            f"(elements {unsupported}). Supported: {list(SUPPORTED)}. Fix: remove them from the "
            "ROSS rotor, or write a rotorlab [rotor] TOML with the equivalent components.")
    sections, flags, rayleigh = _shaft_sections(shafts, source)
    edges = np.concatenate([[0.0], np.cumsum([s["length"] for s in sections])])
    n_nodes = len(edges)

    def node_z(key: str, n: Any) -> float:
        n = int(n)
        if not 0 <= n < n_nodes:
            raise ParameterError(
                f"{source}: the element '{key}' sits on node {n}, which is not a shaft node "
                f"(0..{n_nodes - 1}); elements on support (link) nodes are not supported. Fix: "
                "model the support in a rotorlab [rotor] TOML as a bearing pedestal.")
        return float(edges[n])

    disks, bearings, masses = [], [], []
    for key, t in tables.items():
        typ = _element_type(key)
        if typ == "DiskElement":
            disks.append({"name": _tag(key, t), "position": node_z(key, t["n"]),
                          "mass": float(t["m"]), "ip": float(t["Ip"]), "id": float(t["Id"])})
        elif typ == "BearingElement":
            if t.get("n_link") not in (None, -1, "None"):
                raise ParameterError(
                    f"{source}: the bearing '{key}' links node {t['n']} to node {t['n_link']} "
                    "(a support/pedestal chain), which the ROSS import does not support. Fix: "
                    "describe the pedestal in a rotorlab [rotor] TOML (bearings.pedestal).")
            for mname in ("mxx", "myy", "mxy", "myx"):
                if _scalar(t, mname, key) != 0.0:
                    raise ParameterError(
                        f"{source}: the bearing '{key}' has a mass coefficient '{mname}', which "
                        "is not supported. Fix: add the mass as a PointMass instead.")
            if _varies(t):
                from rotorlab.rotor.bearing_table import table_from_ross

                bearings.append({"name": _tag(key, t), "position": node_z(key, t["n"]),
                                 "table": table_from_ross(t, key).to_dict()})
                continue
            kxx = _scalar(t, "kxx", key)
            bearings.append({
                "name": _tag(key, t), "position": node_z(key, t["n"]),
                "kxx": kxx, "kyy": _scalar(t, "kyy", key, kxx), "kxy": _scalar(t, "kxy", key),
                "kyx": _scalar(t, "kyx", key), "cxx": _scalar(t, "cxx", key),
                "cyy": _scalar(t, "cyy", key), "cxy": _scalar(t, "cxy", key),
                "cyx": _scalar(t, "cyx", key)})
        elif typ == "PointMass":
            mx = float(t.get("mx", t.get("m", 0.0)))
            my = float(t.get("my", t.get("m", mx)))
            if abs(mx - my) > 1e-12 * max(mx, 1.0):
                raise ParameterError(f"{source}: the point mass '{key}' has mx != my; only equal "
                                     "masses are supported. Fix: use one mass.")
            masses.append({"name": _tag(key, t), "position": node_z(key, t["n"]), "mass": mx})
    spec_dict = {
        "name": name, "material": sections[0]["material"],
        "shaft": sections, "disks": disks, "bearings": bearings, "point_masses": masses,
        "alpha": rayleigh[0], "beta": rayleigh[1],
        "shear_deformation": flags["shear_effects"], "rotary_inertia": flags["rotary_inertia"],
    }
    return RotorSpec.from_dict(spec_dict, source=source)


def _material(mat: dict, key: str, source: str) -> dict:
    try:
        rho, E = float(mat["rho"]), float(mat["E"])
    except (KeyError, TypeError):
        raise ParameterError(f"{source}: the shaft element '{key}' lacks a material with rho "
                             "and E. Fix: save the rotor with its materials.") from None
    G = float(mat.get("G_s", E / 2.6))
    nu = E / (2 * G) - 1
    out = {"rho": rho, "E": E, "G": G}
    if -1 < nu < 0.5:
        out["nu"] = nu
    return out


def _shaft_sections(shafts, source):
    by_n: dict[int, list[tuple[str, dict]]] = {}
    for key, t in shafts:
        by_n.setdefault(int(t["n"]), []).append((key, t))
    order = sorted(by_n)
    if order != list(range(len(order))):
        raise ParameterError(f"{source}: the shaft element indices n must run 0, 1, 2 ... without "
                             f"gaps; got {order}. Fix: save a complete rotor.")
    sections = []
    flag_vals: dict[str, set] = {"shear_effects": set(), "rotary_inertia": set(), "gyroscopic": set()}
    ray = set()
    for n in order:
        layers = by_n[n]
        for key, t in layers:
            if abs(float(t["idl"]) - float(t["idr"])) > 1e-12 or abs(float(t["odl"]) - float(t["odr"])) > 1e-12:
                raise ParameterError(f"{source}: the shaft element '{key}' is tapered (idl/odl != "
                                     "idr/odr), which is not supported. Fix: split it into "
                                     "cylindrical elements.")
            for f in flag_vals:
                flag_vals[f].add(bool(t.get(f, True)))
            ray.add((float(t.get("alpha", 0.0)), float(t.get("beta", 0.0))))
        mats = [_material(t.get("material", {}), key, source) for key, t in layers]
        if any(m != mats[0] for m in mats[1:]):
            raise ParameterError(f"{source}: the shaft elements {[k for k, _ in layers]} are "
                                 "concentric layers of different materials, which are not "
                                 "supported. Fix: use one material per axial position.")
        annuli = sorted((float(t["idl"]), float(t["odl"])) for _, t in layers)
        for (_a0, b0), (a1, _b1) in zip(annuli, annuli[1:], strict=False):
            if abs(a1 - b0) > 1e-9:
                raise ParameterError(f"{source}: the layers {[k for k, _ in layers]} do not form "
                                     "one annulus. Fix: make the layers touch.")
        lengths = {float(t["L"]) for _, t in layers}
        if len(lengths) != 1:
            raise ParameterError(f"{source}: the layers {[k for k, _ in layers]} differ in length.")
        sections.append({"length": lengths.pop(), "diameter": annuli[-1][1],
                         "inner_diameter": annuli[0][0], "n_elements": 1, "material": mats[0]})
    for f, vals in flag_vals.items():
        if len(vals) > 1:
            raise ParameterError(f"{source}: the shaft elements mix {f} = true and false. Fix: use "
                                 "one setting for all elements.")
    if flag_vals["gyroscopic"] == {False}:
        raise ParameterError(f"{source}: gyroscopic = false is not supported (rotorlab always "
                             "builds G; pass spin speed 0 instead). Fix: save with gyroscopic = true.")
    if len(ray) > 1:
        raise ParameterError(f"{source}: the shaft elements have different Rayleigh alpha/beta "
                             f"{sorted(ray)}. Fix: use one pair for the whole shaft.")
    flags = {f: next(iter(v)) for f, v in flag_vals.items()}
    return sections, flags, next(iter(ray))
