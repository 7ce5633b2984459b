"""Processes described by their structure: a modal table or a measured tap-test FRF.

- :func:`modal_structure` -- the :class:`~rotorlab.stability.ModalStructure` of a
  :class:`~rotorlab.machining.spec.ModalProcessSpec` (uncoupled modes, shape ``1/sqrt(m)``).
- :func:`structure_model` -- the regenerative model of a ``modal`` or ``frf`` (``model =
  "fit"``) process: orthogonal turning/boring (Tlusty & Polacek 1963) or end milling
  (Insperger & Stepan 2004), :mod:`rotorlab.stability.benchmark_models`.
- :func:`load_frf` / :func:`fit_structure` -- read the FRF file
  (:mod:`rotorlab.stability.frf_io`) and fit modes per direction
  (:func:`rotorlab.stability.frf_fit.fit_modes`, fit quality ``r2`` and ``nrmse``).
- :func:`direct_frf_lobes` -- lobes straight from an FRF (measured or modal):
  zeroth-order frequency-domain solution (:mod:`rotorlab.stability.frf_lobes`).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from rotorlab.core.errors import ParameterError, message
from rotorlab.machining.spec import FrfProcessSpec, ModalProcessSpec

__all__ = ["modal_structure", "structure_model", "load_frf", "fit_structure", "direct_frf_lobes"]

_DIRS = {"x": 0, "y": 1}


def modal_structure(proc: ModalProcessSpec):
    """Uncoupled modes, each in its direction (kg^-1/2 shapes ``1/sqrt(m)``)."""
    from rotorlab.stability import ModalStructure

    nd = proc.n_dir
    psi = np.zeros((nd, len(proc.modes)))
    for j, m in enumerate(proc.modes):
        psi[_DIRS[m.direction], j] = 1.0 / np.sqrt(m.mass)
    return ModalStructure([m.frequency_hz for m in proc.modes], [m.damping_ratio for m in proc.modes], psi)


def _model_on(structure, proc):
    from rotorlab.stability.benchmark_models import milling_model, orthogonal_turning_model

    if proc.operation == "milling":
        return milling_model(structure, proc.kt, proc.kn, proc.radial_immersion, proc.n_teeth,
                             proc.mode, name=f"{proc.process} milling")
    return orthogonal_turning_model(structure, proc.kf * proc.orientation,
                                    name=f"{proc.process} {proc.operation}")


def load_frf(proc: FrfProcessSpec, base_dir=None):
    """Read the process's FRF file (relative paths from ``base_dir``) and check its directions."""
    from rotorlab.stability.frf_io import read_frf

    p = Path(proc.file)
    if not p.is_absolute() and base_dir is not None and not p.is_file():
        p = Path(base_dir) / p
    frf = read_frf(p)
    if frf.n_dir != proc.n_dir:
        raise ParameterError(message(f"The FRF file {p.name} for {proc.operation}",
                                     f"{proc.n_dir} direction(s) ({'x, y' if proc.n_dir == 2 else 'x'})",
                                     f"{frf.n_dir}", "give one real/imaginary pair per cutting direction."))
    return frf


def fit_structure(frf, n_modes=None):
    """Fit modes to every direction; returns ``(ModalStructure, [fit report per direction])``."""
    from rotorlab.stability import ModalStructure
    from rotorlab.stability.frf_fit import fit_modes

    if frf.freq_hz.size < 8:
        raise ParameterError(message("The FRF for a modal fit", "at least 8 frequency points",
                                     frf.freq_hz.size, "use model = \"direct\" or a finer export."))
    fits = [fit_modes(frf.freq_hz, frf.G[:, d], n_modes) for d in range(frf.n_dir)]
    if any(np.any(ft.residue <= 0) for ft in fits):
        raise ParameterError(message("The fitted residues", "positive (direct FRFs)",
                                     [ft.residue.tolist() for ft in fits],
                                     "use driving-point receptances (displacement and force at the tool tip)."))
    fn = np.concatenate([ft.fn_hz for ft in fits])
    z = np.concatenate([ft.zeta for ft in fits])
    psi = np.zeros((frf.n_dir, fn.size))
    c0 = 0
    for d, ft in enumerate(fits):
        psi[d, c0:c0 + ft.fn_hz.size] = np.sqrt(ft.residue)
        c0 += ft.fn_hz.size
    reports = []
    for d, ft in enumerate(fits):
        r = ft.report()
        r["direction"] = "xy"[d]
        reports.append(r)
    return ModalStructure(fn, z, psi), reports


def structure_model(proc, base_dir=None):
    """``(RegenerativeModel, info)`` of a ``modal`` process or an ``frf`` process fitted.

    ``info`` holds ``fit`` (the fit reports) for an FRF process.
    """
    if isinstance(proc, ModalProcessSpec):
        return _model_on(modal_structure(proc), proc), {}
    if isinstance(proc, FrfProcessSpec):
        frf = load_frf(proc, base_dir)
        s, reports = fit_structure(frf, proc.n_modes)
        return _model_on(s, proc), {"fit": reports, "frf_file": frf.source}
    raise ParameterError(message("The process", "a modal or frf process", type(proc).__name__,
                                 "use rotorlab.machining.build_model for the thesis processes."))


def direct_frf_lobes(proc, speeds_rpm, depth_max: float, base_dir=None) -> dict:
    """Zeroth-order lobes of a process from its FRF: measured (``frf``) or modal.

    Returns the dict of :func:`rotorlab.stability.frf_lobes.lobes_from_frf` plus ``info``.
    """
    from rotorlab.stability.frf_lobes import average_directional_matrix, lobes_from_frf

    if isinstance(proc, FrfProcessSpec):
        frf = load_frf(proc, base_dir)
        f, Phi, info = frf.freq_hz, frf.G, {"frf_file": frf.source}
        up = max(1, int(np.ceil(20000 / max(f.size, 1))))
        structure = None
    else:
        structure = modal_structure(proc)
        ev = np.linalg.eigvals(structure.structure().A0)
        fm = np.unique(np.round(np.abs(ev.imag[ev.imag > 0]) / (2 * np.pi), 9))
        f = np.unique(np.concatenate([f0 * (1 + np.linspace(-0.5, 1.0, 12000 // max(fm.size, 1)))
                                      for f0 in fm]))
        f = f[f > 0]
        Phi = structure.structure().frf(f)
        info, up = {}, 1
    if structure is None:
        from rotorlab.stability import ModalStructure

        structure = ModalStructure([1.0] * proc.n_dir, [0.1] * proc.n_dir, np.eye(proc.n_dir))
    H0 = average_directional_matrix(_model_on(structure, proc))
    teeth = proc.n_teeth if proc.operation == "milling" else 1
    out = lobes_from_frf(H0, f, Phi, speeds_rpm, depth_max, teeth=teeth, upsample=up)
    out["info"] = info
    return out
