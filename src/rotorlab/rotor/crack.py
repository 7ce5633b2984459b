"""Breathing transverse crack: Mayes-Davies rotating-frame stiffness loss (thesis 3.2.4, 4.2.2).

A crack sits in one part of the healthy shaft whose stiffness, per bending plane, is the block
``Kb`` (m x m) acting on the DOFs ``ix`` (horizontal) and ``iy`` (vertical): a DMSDM spring
between two masses (m = 2), a finite shaft element (m = 4, translations and rotations), or a
ground-connected Jeffcott shaft (m = 1). In the frame (zeta, eta) turning with the shaft the
cracked block is (eq 3.28, 4.17)::

    K_R(phi) = Kb (x) [[1 - f(phi) dz, 0], [0, 1 - f(phi) de]],     dz = dk_zeta/k, de = dk_eta/k

with the breathing function ``f`` (eq 3.29, "mayes_davies")::

    f(phi) = (1 + cos(phi + beta)) / 2,

or the hinge ("switching", Gasch 1993) law ``f = 1 if cos(phi + beta) >= 0 else 0``. The spin
angle ``phi`` is the integral of the spin speed (not ``Omega t``), so the law stays right during
a run-up. In the fixed frame ``K(phi) = T K_R T^-1`` with ``T`` the rotation by ``phi``
(eq 3.30); the stiffness *loss* is therefore ``f(phi) L(phi) (x) Kb`` with::

    L = [[dz c^2 + de s^2, (dz - de) c s], [(dz - de) c s, dz s^2 + de c^2]],  c, s = cos, sin(phi)

and it enters the equations of motion as the extra force ``+ Delta K(phi) q``.

Depth -> stiffness loss (the thesis gives no law). ``stiffness_law = "papadopoulos"`` uses the
local flexibility of a straight-fronted crack in a circular shaft from linear fracture
mechanics (Dimarogonas & Papadopoulos 1983, J. Sound Vib. 91; Papadopoulos & Dimarogonas 1987,
J. Sound Vib. 117): the strip method with Tada's stress-intensity functions for bending
``F_b`` and tension ``F_t`` gives the additional rotational compliance, in units of
``(1 - nu^2) / (E R^3)``::

    cz = 128/pi int_{-b}^{b} (1 - x^2)^2 G_b(s(x)) dx,   ce = 128/pi int x^2 (1 - x^2) G_t(s(x)) dx,
    G(s) = int_0^s sigma F(sigma)^2 dsigma,   s(x) = (sqrt(1-x^2) - (1 - a/R)) / (2 sqrt(1-x^2)),

``cz`` for bending that opens the crack across its depth (zeta), ``ce`` along the crack front.
The crack compliance is then added to the flexural compliance ``L / (E I)`` of the segment it
belongs to (the crack smeared over the segment, scaled by ``influence_factor``)::

    dk/k = q / (1 + q),   q = influence_factor * c * E I / L.

Valid for ``0 < a/D <= 0.5`` (the range of Papadopoulos & Dimarogonas' tables and of the
strip integration; ROSS enforces the same bound).

The factor of ``ce`` (issue 12): our ``ce`` is exactly twice ROSS 2.3.0's ``c44`` table at
every depth while ``cz`` equals ROSS's ``c55`` to 4e-6. Both follow from the same steps
(Castigliano: ``c = d^2 U / dM^2 = 2 U / M^2``, ``U = (1 - nu^2)/E int_A K_I^2 dA``, plane
strain; strip ``x`` of height ``h = 2 sqrt(R^2 - x^2)``): moment about the crack-front axis
gives the strip a bending stress ``4 M sqrt(R^2 - x^2) / (pi R^4)`` at its edges (``F_b``),
moment about the other axis a uniform stress ``4 M x / (pi R^4)`` over the strip (``F_t``);
with ``int_0^alpha alpha' F^2 dalpha' = h^2 G(s)`` both give the prefactor
``(1 - nu^2)/(E R^3) 128/pi`` written above. A ``c44`` of half that value would need a
different factor for one moment than for the other, so we keep ours and attribute the
difference to ROSS's table. The primary text (J. Sound Vib. 117, 1987, section 2) is not in
the reference library beyond its first page, so this is settled by the derivation, not by
reading the paper's printed equation.

Crack position: the crack compliance is smeared over its segment (``influence_factor`` 1).
For a DMSDM shaft spring (a cantilever segment, tip load ``P``) a crack at distance ``z``
from the clamped end adds ``c P (L - z)^2`` to the tip deflection, so smearing equals the
average over ``z`` (``c L^2 / 3``); a crack at the clamped end gives ``influence_factor = 3``,
one at the loaded end 0. For the chapter-3 crack (k7, L4 = 146 mm, D = 40 mm):
``dk_zeta/k`` = 1.40 % smeared, 0 .. 4.08 % over the crack positions at a/D = 0.1; 6.6 %
(0 .. 17.6 %) at 0.2; 28.0 % (0 .. 53.9 %) at 0.4. ``stiffness_law = "given"`` takes
``dk_zeta_ratio`` and ``dk_eta_ratio`` directly.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache
from typing import Annotated, Literal

import numba as nb
import numpy as np
from pydantic import Field, model_validator

from rotorlab.core.errors import ParameterError, ShapeError, message
from rotorlab.core.spec import Spec, Unit

__all__ = [
    "BreathingCrackSpec",
    "CrackSite",
    "papadopoulos_compliance",
    "tada_bending_integral",
    "crack_loss_matrix",
    "cracked_block_fixed",
    "crack_site_from_model",
    "model_crack_sites",
    "BREATHING_LAWS",
]

#: Breathing-law codes used by the compiled kernel.
BREATHING_LAWS = {"mayes_davies": 0, "switching": 1}

#: Valid depth range of the Papadopoulos-Dimarogonas law (a/D).
PAPADOPOULOS_MAX_DEPTH = 0.5


class BreathingCrackSpec(Spec):
    """A breathing transverse crack.

    Parameters
    ----------
    depth_ratio : float
        Crack depth over shaft diameter ``a/D`` (-); 0.1 is the thesis "10 % crack".
    location : str
        Name of the shaft part holding the crack: a key of ``model.meta["crack_sites"]`` (a
        DMSDM spring such as ``"k7"`` or an FE element such as ``"e12"``) or, for the Jeffcott
        rotor, ``"shaft"``.
    orientation : float
        Crack orientation ``beta`` in the breathing function (rad).
    breathing : {"mayes_davies", "switching"}
        Breathing law: the smooth cosine law of eq 3.29 or the open/closed hinge.
    stiffness_law : {"papadopoulos", "given"}
        Depth -> stiffness-loss law (see module notes) or given ratios.
    dk_zeta_ratio, dk_eta_ratio : float or None
        Relative stiffness loss across / along the crack front (-), for ``"given"``.
    shaft_diameter : float
        Shaft diameter ``D`` at the crack (m).
    youngs_modulus : float
        Young's modulus (Pa).
    poisson : float
        Poisson's ratio (-).
    segment_length : float or None
        Length of the shaft part the stiffness block stands for (m); if omitted, taken from
        the crack site of the model.
    influence_factor : float
        Scale of the crack compliance relative to the smeared segment compliance (-): 1 for a
        crack smeared over the segment (FE element); 3 for a crack at the middle of a simply
        supported span (``dk/k`` of the mid-span stiffness ``48 EI/L^3``).

    Examples
    --------
    >>> spec = BreathingCrackSpec(depth_ratio=0.3, location="shaft", segment_length=0.1)
    >>> dz, de = spec.loss_ratios()
    >>> bool(0 < de < dz < 1)
    True
    """

    depth_ratio: Annotated[float, Field(gt=0, lt=1)]
    location: str = "shaft"
    orientation: Annotated[float, Unit("rad")] = 0.0
    breathing: Literal["mayes_davies", "switching"] = "mayes_davies"
    stiffness_law: Literal["papadopoulos", "given"] = "papadopoulos"
    dk_zeta_ratio: Annotated[float, Field(ge=0, lt=1)] | None = None
    dk_eta_ratio: Annotated[float, Field(ge=0, lt=1)] | None = None
    shaft_diameter: Annotated[float, Unit("m"), Field(gt=0)] = 0.04
    youngs_modulus: Annotated[float, Unit("Pa"), Field(gt=0)] = 210e9
    poisson: Annotated[float, Field(ge=0, lt=0.5)] = 0.3
    segment_length: Annotated[float, Unit("m"), Field(gt=0)] | None = None
    influence_factor: Annotated[float, Field(gt=0)] = 1.0

    @model_validator(mode="after")
    def _check_law(self):
        if self.stiffness_law == "papadopoulos" and self.depth_ratio > PAPADOPOULOS_MAX_DEPTH:
            raise ParameterError(message(
                "The field 'depth_ratio' of BreathingCrackSpec",
                f"in (0, {PAPADOPOULOS_MAX_DEPTH}] for the Papadopoulos-Dimarogonas law",
                self.depth_ratio, "give a shallower crack, or stiffness_law = \"given\" with "
                "dk_zeta_ratio and dk_eta_ratio."))
        if self.stiffness_law == "given" and (self.dk_zeta_ratio is None or self.dk_eta_ratio is None):
            raise ParameterError(message(
                "The fields 'dk_zeta_ratio' and 'dk_eta_ratio' of BreathingCrackSpec",
                "given when stiffness_law = \"given\"", (self.dk_zeta_ratio, self.dk_eta_ratio),
                "add both ratios (e.g. 0.1 and 0.05) or use stiffness_law = \"papadopoulos\"."))
        return self

    def loss_ratios(self, segment_length: float | None = None) -> tuple[float, float]:
        """Relative stiffness losses ``(dk_zeta/k, dk_eta/k)`` (-).

        Parameters
        ----------
        segment_length : float, optional
            Length of the cracked shaft part (m), used when the spec has none.
        """
        if self.stiffness_law == "given":
            return float(self.dk_zeta_ratio), float(self.dk_eta_ratio)
        length = self.segment_length if self.segment_length is not None else segment_length
        if length is None:
            raise ParameterError(message(
                "The field 'segment_length' of BreathingCrackSpec",
                "given (m) for the Papadopoulos law when the model's crack site has no length",
                None, "add segment_length = \"0.146 m\" (the length of the cracked shaft part)."))
        cz, ce = papadopoulos_compliance(self.depth_ratio)
        r = self.shaft_diameter / 2.0
        # c E I / L with c = cbar (1 - nu^2) / (E R^3) and I = pi R^4 / 4
        base = (1.0 - self.poisson**2) * math.pi * r / (4.0 * length) * self.influence_factor
        qz, qe = cz * base, ce * base
        return qz / (1.0 + qz), qe / (1.0 + qe)

    @property
    def law_code(self) -> int:
        """Breathing-law code of the compiled kernel."""
        return BREATHING_LAWS[self.breathing]


def _tada_fb(s):
    lam = math.pi * s / 2.0
    return math.sqrt(math.tan(lam) / lam) * (0.923 + 0.199 * (1.0 - math.sin(lam)) ** 4) / math.cos(lam)


def _tada_ft(s):
    lam = math.pi * s / 2.0
    return math.sqrt(math.tan(lam) / lam) * (0.752 + 2.02 * s + 0.37 * (1.0 - math.sin(lam)) ** 3) / math.cos(lam)


def tada_bending_integral(s: float, kind: str = "bending") -> float:
    """``G(s) = int_0^s sigma F(sigma)^2 d sigma`` with Tada's ``F_b`` or ``F_t`` (-).

    For a rectangular beam this is the dimensionless crack compliance ``f(s)`` of
    ``c = 6 pi (1 - nu^2) h f(a/h) / (E I)`` (Dimarogonas; Ostachowicz & Krawczuk 1991).
    """
    from scipy.integrate import quad

    fn = _tada_fb if kind == "bending" else _tada_ft
    if s <= 0:
        return 0.0
    val, _ = quad(lambda x: x * fn(x) ** 2 if x > 0 else 0.0, 0.0, s, epsabs=0, epsrel=1e-11)
    return val


@lru_cache(maxsize=256)
def papadopoulos_compliance(depth_ratio: float) -> tuple[float, float]:
    """Dimensionless crack compliances ``(cz, ce)`` in units of ``(1 - nu^2)/(E R^3)``.

    ``cz``: bending that opens the crack across its depth; ``ce``: bending about the depth
    axis (stress varying along the crack front). Strip-method integration of the strain
    energy release rate (Papadopoulos & Dimarogonas 1987).

    Parameters
    ----------
    depth_ratio : float
        Crack depth over diameter ``a/D`` (-), in (0, 0.5].

    Examples
    --------
    >>> cz, ce = papadopoulos_compliance(0.25)
    >>> bool(cz > ce > 0)
    True
    """
    from scipy.integrate import quad

    if not 0 < depth_ratio <= PAPADOPOULOS_MAX_DEPTH:
        raise ParameterError(message("The crack 'depth_ratio'", f"in (0, {PAPADOPOULOS_MAX_DEPTH}]",
                                     depth_ratio, "give a/D within the law's range."))
    abar = 2.0 * depth_ratio  # a / R
    b = math.sqrt(max(1.0 - (1.0 - abar) ** 2, 0.0))

    def s_of(x):
        w = math.sqrt(1.0 - x * x)
        return max(w - (1.0 - abar), 0.0) / (2.0 * w)

    cz, _ = quad(lambda x: (1 - x * x) ** 2 * tada_bending_integral(s_of(x), "bending"),
                 -b, b, epsabs=0, epsrel=1e-9, limit=100)
    ce, _ = quad(lambda x: x * x * (1 - x * x) * tada_bending_integral(s_of(x), "tension"),
                 -b, b, epsabs=0, epsrel=1e-9, limit=100)
    return 128.0 / math.pi * cz, 128.0 / math.pi * ce


@nb.njit(cache=True)
def crack_loss_matrix(phi, dz, de, beta, law):
    """Fixed-frame loss factors ``f(phi) L(phi)``: returns ``(l00, l01, l11)`` (-).

    Parameters
    ----------
    phi : float
        Spin angle (rad).
    dz, de : float
        Relative stiffness losses across / along the crack front (-).
    beta : float
        Crack orientation (rad).
    law : int
        0 Mayes-Davies cosine law, 1 switching (hinge).
    """
    cb = math.cos(phi + beta)
    if law == 0:
        f = 0.5 * (1.0 + cb)
    else:
        f = 1.0 if cb >= 0.0 else 0.0
    c = math.cos(phi)
    s = math.sin(phi)
    return f * (dz * c * c + de * s * s), f * (dz - de) * c * s, f * (dz * s * s + de * c * c)


def cracked_block_fixed(phi: float, Kb: np.ndarray, dz: float, de: float, beta: float = 0.0,
                        breathing: str = "mayes_davies") -> np.ndarray:
    """Fixed-frame stiffness of the cracked part, shape ``(2m, 2m)`` ordered ``[x..., y...]`` (N/m).

    ``K(phi) = kron(I2, Kb) - kron(f(phi) L(phi), Kb)``.

    Examples
    --------
    >>> K = cracked_block_fixed(0.0, np.array([[1e5]]), 0.2, 0.1)
    >>> K.round(1).tolist()
    [[80000.0, 0.0], [0.0, 90000.0]]
    """
    Kb = np.atleast_2d(np.asarray(Kb, dtype=float))
    l00, l01, l11 = crack_loss_matrix(phi, dz, de, beta, BREATHING_LAWS[breathing])
    return np.kron(np.eye(2), Kb) - np.kron(np.array([[l00, l01], [l01, l11]]), Kb)


@dataclass(frozen=True)
class CrackSite:
    """Where a crack acts: per-plane DOF indices and the healthy per-plane block.

    Parameters
    ----------
    ix, iy : ndarray of int, shape (m,)
        Horizontal-plane and vertical-plane DOF indices of the part.
    Kb : ndarray of shape (m, m)
        Healthy per-plane stiffness block (N/m, N/rad, N m/rad).
    length : float or None
        Length of the shaft part (m), for the Papadopoulos law.
    """

    ix: np.ndarray
    iy: np.ndarray
    Kb: np.ndarray
    length: float | None = None

    def __post_init__(self):
        ix = np.atleast_1d(np.asarray(self.ix, dtype=np.int64))
        iy = np.atleast_1d(np.asarray(self.iy, dtype=np.int64))
        Kb = np.atleast_2d(np.asarray(self.Kb, dtype=float))
        m = ix.size
        if iy.size != m or Kb.shape != (m, m):
            raise ShapeError(f"A crack site needs ix, iy of equal length m and Kb of shape (m, m). "
                             f"Got ix {ix.size}, iy {iy.size}, Kb {Kb.shape}.")
        object.__setattr__(self, "ix", ix)
        object.__setattr__(self, "iy", iy)
        object.__setattr__(self, "Kb", Kb)


def _first(get, *keys):
    for k in keys:
        v = get(k, None)
        if v is not None:
            return v
    return None


def _site_from_mapping(d) -> CrackSite:
    if isinstance(d, CrackSite):
        return d
    get = d.get if isinstance(d, dict) else (lambda k, default=None: getattr(d, k, default))
    kb = _first(get, "Kb", "block", "k_plane")
    ix = _first(get, "ix", "dofs_u")
    iy = _first(get, "iy", "dofs_v")
    length = _first(get, "length", "length_m")
    z = get("z", None)
    if length is None and z is not None:
        length = float(z[1]) - float(z[0])
    return CrackSite(np.asarray(ix), np.asarray(iy), np.asarray(kb), length)


def model_crack_sites(model) -> dict:
    """Crack sites known from ``model.meta``: name -> mapping (ix/iy/Kb or dofs_u/dofs_v/block).

    Understood: ``meta["crack_sites"]`` (dict), ``meta["crack_spring"]`` (the DMSDM k7 link,
    named by its ``"spring"`` and ``"crack_spring"``) and ``meta["elements"]`` (FE shaft
    elements, named ``"e0"``, ``"e1"``...).
    """
    meta = getattr(model, "meta", {}) or {}
    sites = {}
    if isinstance(meta.get("crack_sites"), dict):
        sites.update(meta["crack_sites"])
    cs = meta.get("crack_spring")
    if isinstance(cs, dict):
        sites["crack_spring"] = cs
        if "spring" in cs:
            sites[str(cs["spring"])] = cs
    els = meta.get("elements")
    if isinstance(els, (list, tuple)):
        for i, v in enumerate(els):
            sites[f"e{i}"] = v
    return sites


def crack_site_from_model(model, location: str) -> CrackSite:
    """Look the crack site up in ``model.meta`` (see :func:`model_crack_sites`).

    Raises
    ------
    ParameterError
        If the location is unknown, with the known names.
    """
    import difflib

    sites = model_crack_sites(model)
    if location not in sites:
        close = difflib.get_close_matches(location, list(sites), n=1)
        hint = f" Did you mean '{close[0]}'?" if close else ""
        raise ParameterError(message(
            "The crack 'location'", f"one of the model's crack sites {sorted(sites)[:12]}",
            location, f"name a shaft spring or element of the model.{hint}"))
    return _site_from_mapping(sites[location])
