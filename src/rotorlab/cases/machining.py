"""Thesis machining case studies (chapters 7 and 9): lobes of turning and milling.

``run(outdir, quick=False)`` computes each case on the bundled defaults and returns a
:class:`~rotorlab.cases.base.CaseOutput`: validation rows (thesis value as text, ours, the
tolerance, agreement and why they differ) and a report section with the figures. The thesis
values below are transcribed from ``CASES.md`` for the side-by-side table only; nothing is
computed from them.

Cases
-----
* Figure 7.5 / 7.7 — turning: critical depth and stiffness versus tool location, lobes;
* chapter 8 (boring) moved to :mod:`rotorlab.cases.chapter8` (with the active-control study);
* Figures 9.4 and 9.7 — milling lobes (2900-3800 rpm; 1500-2800 rpm, stable zones at 4 mm).
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from rotorlab.cases.base import CaseOutput, ValidationRow
from rotorlab.machining import build_model
from rotorlab.machining.lobes import absolute_critical_depth, frequency_domain_lobes
from rotorlab.machining.spec import (
    CuttingCoefficients,
    MillingSpec,
    TurningSpec,
)
from rotorlab.machining.turning import location_stiffness, lpv_fit, shaft_modes
from rotorlab.report import Report

__all__ = ["run"]


def _rel(ours: float, thesis: float) -> float:
    return (ours - thesis) / abs(thesis)


def _status(ours: float, thesis: float, tol: float) -> str:
    return "agrees" if np.isfinite(ours) and abs(_rel(ours, thesis)) <= tol else "differs"


def _ranges(speeds, stable):
    """Contiguous speed ranges (rpm) where ``stable`` is True."""
    out, start, prev = [], None, None
    for s, ok in zip(speeds, stable, strict=True):
        if ok and start is None:
            start = s
        if not ok and start is not None:
            out.append((start, prev))
            start = None
        prev = s
    if start is not None:
        out.append((start, prev))
    return out


def _engine_lobes(model, speeds, depth_max, method="spectral", order=None, n_scan=16):
    from rotorlab.stability.lobes import lobes

    return lobes(model, np.asarray(speeds, float), depth_max, method=method, order=order, n_scan=n_scan)


# -- turning -----------------------------------------------------------------------------------
def _turning_cases(rows, rep, quick, out):
    import matplotlib.pyplot as plt

    locs = np.linspace(0.05, 0.45, 17 if quick else 41)
    base = TurningSpec()
    crit = np.array([absolute_critical_depth(build_model(base.replace(tool_location=x)))["depth_m"]
                     for x in locs])
    stiff = location_stiffness(base, locs)
    i_min = int(np.argmin(crit))
    rows.append(ValidationRow("Figure 7.5", "turning critical depth versus tool location (um)", "70-370, minimum near the centre",
                              f"{1e6 * crit.min():.0f}-{1e6 * crit.max():.0f}, minimum at {locs[i_min]:.3f} m "
                              f"of 0.5 m (stiffness minimum at {locs[int(np.argmin(stiff))]:.3f} m)",
                              "range within a factor 2", "differs" if crit.max() > 2 * 370e-6 else "agrees",
                              "near the chuck the tool (k 2e7 N/m) limits at ~1 mm; the shaft's damping (0.02), "
                              "supports (clamped-pinned) and material are assumptions; one shaft mode (eq 7.23)."))
    x03 = absolute_critical_depth(build_model(base.replace(tool_location=0.3)))["depth_m"]
    rows.append(ValidationRow("Section 7.5", "open-loop critical depth, tool 0.2 m from the right end (um)", "72",
                              f"{1e6 * x03:.0f}", "30 %", _status(1e6 * x03, 72.0, 0.3),
                              "critical depth scales with the assumed shaft damping ratio (0.02; 0.01 would "
                              f"give ~{0.5e6 * x03:.0f} um); Kn 544e6 gives "
                              f"{1e6 * absolute_critical_depth(build_model(base.replace(tool_location=0.3, coefficients=CuttingCoefficients(kn=544e6))))['depth_m']:.0f} um"))
    # Figure 7.4 / 7.8: natural frequency over passes and locations, LPV fit quality.
    f0 = shaft_modes(base.replace(pass_number=0.0))["frequencies_hz"][0]
    f10 = shaft_modes(base.replace(pass_number=10.0))["frequencies_hz"][0]
    fit = lpv_fit(base, passes=[0, 2, 4, 6, 8, 10] if quick else None,
                  locations=np.linspace(0.05, 0.45, 9) if quick else None)
    rows.append(ValidationRow("Figures 7.4, 7.8", "first shaft frequency, pass 0 -> pass 10, tool at 0.3 m (Hz)",
                              "decreases with passes (values only in a figure)",
                              f"{f0:.1f} -> {f10:.1f}; cubic LPV fit error f1 {100 * fit.max_relative_error['f1']:.2f} %, "
                              f"f2 {100 * fit.max_relative_error['f2']:.1f} %", "qualitative", "qualitative",
                              "eq 7.25-7.27 coefficients are not printed; ours are fitted to the FE model"))
    # Figure 7.7: lobes at a few locations (exact frequency-domain lobes).
    speeds = np.linspace(400, 2400, 801 if quick else 2001)
    fig, a1 = plt.subplots(figsize=(7, 4))
    for x in (0.1, 0.2, 0.3, 0.4):
        d = frequency_domain_lobes(build_model(base.replace(tool_location=x)), speeds, 0.003)["min_depth_m"]
        a1.plot(speeds, 1e6 * d, lw=0.8, label=f"tool at {x:g} m")
    a1.set_xlabel("spindle speed (rpm)")
    a1.set_ylabel("critical depth (um)")
    a1.legend(fontsize=7)
    a1.set_title("Figure 7.7: lobes versus tool location")
    rep.figure(fig, "Turning of the stepped shaft (exact frequency-domain lobes; spectral gives the same, see tests).",
               save_to=out / "turning_lobes.png", interactive=True)
    fig, a2 = plt.subplots(figsize=(6, 4))  # twin axis: stays a PNG
    a2.plot(locs, 1e6 * crit, "o-", label="critical depth (um)")
    a2.set_xlabel("tool location from the chuck (m)")
    a2.set_ylabel("critical depth (um)")
    a3 = a2.twinx()
    a3.plot(locs, stiff / 1e6, "s--", color="C1", label="stiffness (N/um)")
    a3.set_ylabel("static stiffness (N/um)")
    a3.set_yscale("log")
    a2.set_title("Figure 7.5: stiffness and critical depth")
    rep.figure(fig, "Figure 7.5 counterpart: critical depth (exact lobes) and static stiffness along the shaft.",
               save_to=out / "turning_stiffness.png")
    # Pseudo-spectral check at one location and a few speeds.
    sp = np.linspace(2000, 2400, 2 if quick else 9)
    ps = _engine_lobes(build_model(base), sp, 0.003).data["min_depth_m"].values
    ex = frequency_domain_lobes(build_model(base), sp, 0.003)["min_depth_m"]
    rep.text(f"Turning at 0.3 m, 2000-2400 rpm: pseudo-spectral vs exact max relative difference "
             f"{float(np.nanmax(np.abs(ps - ex) / ex)):.1e}.")


# -- milling -----------------------------------------------------------------------------------
def _milling_cases(rows, rep, quick, out):
    import matplotlib.pyplot as plt

    spec = MillingSpec()
    model = build_model(spec)
    s94 = np.linspace(2900, 3800, 46 if quick else 181)
    r94 = _engine_lobes(model, s94, 0.01, n_scan=20)
    d94 = r94.data["min_depth_m"].values
    types = r94.data["boundary_type"].values[:, 0]
    kinds = {}
    for s in (3300.0, 3650.0):
        j = int(np.argmin(np.abs(s94 - s)))
        kinds[s] = {1: "Hopf", 2: "period doubling", 3: "fold"}.get(int(types[j]), "none")
    rows.append(ValidationRow("Figure 9.4", "milling lobes 2900-3800 rpm: boundary type at 3300 / 3650 rpm",
                              "chatter at 3300 rpm and 3650 rpm (3650: period doubling)",
                              f"{kinds[3300.0]} / {kinds[3650.0]}; min critical depth {1e3 * np.nanmin(d94):.2f} mm "
                              f"at {s94[int(np.nanargmin(d94))]:.0f} rpm", "qualitative",
                              "agrees" if kinds[3650.0] == "period doubling" else "differs",
                              "2-DOF equal modes (eq 9.1); Insperger et al. 2003 use one DOF"))
    one = _engine_lobes(build_model(spec.replace(modal_mass_y=1e6)), [3300.0, 3650.0], 0.01, n_scan=30)
    t1 = one.data["boundary_type"].values[:, 0]
    names = {0: "none", 1: "Hopf", 2: "period doubling", 3: "fold"}
    rows.append(ValidationRow("Figure 9.4 / Section 9.3.4", "1-DOF (feed-direction flexure) boundary type at 3300 / 3650 rpm",
                              "3650 rpm: period doubling (Figure 9.6)",
                              f"{names[int(t1[0])]} / {names[int(t1[1])]}", "qualitative",
                              "agrees" if int(t1[1]) == 2 else "differs",
                              "the experiments of Insperger et al. (2003) use a single-DOF flexure; with the "
                              "two equal modes of eq 9.1 the first boundary at 3650 rpm is a Hopf one"))
    s97 = np.linspace(1500, 2800, 131 if quick else 261)
    d97 = _engine_lobes(model, s97, 0.01, n_scan=20).data["min_depth_m"].values
    stable4 = (d97 > 4e-3) | np.isnan(d97)
    zones = [z for z in _ranges(s97, stable4) if z[0] > s97[0] and z[1] < s97[-1]]
    txt = ", ".join(f"{a:.0f}-{b:.0f}" for a, b in zones)
    rows.append(ValidationRow("Figure 9.7", "speeds stable at 4 mm depth (rpm)", "2125-2200 (zone 1) and 1700-1750",
                              txt or "none", "25 rpm (grid step)", "agrees" if any(2100 <= a <= 2150 and 2175 <= b <= 2225
                                                                                   for a, b in zones) else "differs",
                              "speed grid 5-10 rpm; spectral collocation between tooth entry/exit"))
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(11, 4))
    a1.plot(s94, 1e3 * d94)
    a1.set_title("Figure 9.4 (up-milling, a/D 0.237, 1 flute)")
    a2.plot(s97, 1e3 * d97)
    a2.axhline(4.0, color="k", lw=0.6, ls="--")
    a2.set_title("Figure 9.7 (4 mm line)")
    for a in (a1, a2):
        a.set_xlabel("spindle speed (rpm)")
        a.set_ylabel("critical depth (mm)")
        a.grid(alpha=0.3)
    rep.figure(fig, "Milling lobes of the chapter 9 validation case (spectral collocation).",
               save_to=out / "milling_lobes.png", interactive=True)


def run(outdir: str | Path, *, quick: bool = False) -> CaseOutput:
    """Run the machining case studies and return rows and a report section.

    Parameters
    ----------
    outdir : str or Path
        Directory for the figures (``turning_lobes.png``, ``turning_stiffness.png``,
        ``milling_lobes.png``; created).
    quick : bool
        Coarser grids (smoke tests; about a minute).

    Returns
    -------
    CaseOutput
    """
    out = Path(outdir)
    out.mkdir(parents=True, exist_ok=True)
    rows: list[ValidationRow] = []
    rep = Report("Machining: turning and milling stability (thesis chapters 7 and 9; boring: chapter8)")
    timings = {}
    for name, fn in (("turning", lambda: _turning_cases(rows, rep, quick, out)),
                     ("milling", lambda: _milling_cases(rows, rep, quick, out))):
        rep.section(name)
        t0 = time.perf_counter()
        fn()
        timings[name] = round(time.perf_counter() - t0, 2)
    rep.section("Validation")
    rep.table([{k: getattr(r, k) for k in ("figure", "quantity", "thesis", "ours", "status")} for r in rows])
    return CaseOutput("machining", rows, rep, {"timings_s": timings, "n_rows": len(rows)})
