"""Measured tap-test FRFs: strict readers for CSV and UFF 58, with units.

:func:`read_frf` returns an :class:`FRFData` (frequencies in Hz, receptance ``G`` in m/N,
one column per cutting direction) from

- a CSV file whose header names the unit of every column, e.g.::

      frequency [Hz], x_real [m/N], x_imag [m/N], y_real [m/N], y_imag [m/N]

  (frequency units Hz, kHz, rad/s; receptance m/N, mm/N, um/N, nm/N; one real/imaginary
  pair per direction, in the order x, y);
- a Universal File Format data set 58 (``.uff``/``.unv``, ASCII or binary) through the
  maintained ``pyuff`` package (optional dependency ``rotorlab[uff]``): the direct
  (driving-point) FRFs, function type 4, displacement / velocity / acceleration over force
  (converted to receptance by ``1``, ``1/(i w)``, ``-1/w^2``), ordered by response
  direction (1 = x, 2 = y, 3 = z).

Bad input (missing units, non-monotonic or duplicate frequencies, NaNs, fewer than two
points) raises :class:`~rotorlab.core.errors.ParameterError` naming the row or column.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from rotorlab.core.errors import ParameterError, message

__all__ = ["FRFData", "read_frf", "read_frf_csv_units", "read_uff58", "write_frf_csv"]

_FREQ_UNITS = {"hz": 1.0, "khz": 1e3, "rad/s": 1.0 / (2 * np.pi)}
_RECEPTANCE_UNITS = {"m/n": 1.0, "mm/n": 1e-3, "um/n": 1e-6, "µm/n": 1e-6, "μm/n": 1e-6,
                     "nm/n": 1e-9}


@dataclass(frozen=True)
class FRFData:
    """A measured FRF: ``freq_hz (k,)`` (Hz), ``G (k, n_dir)`` receptance (m/N), its source."""

    freq_hz: np.ndarray
    G: np.ndarray
    source: str = ""
    directions: tuple[str, ...] = ()

    @property
    def n_dir(self) -> int:
        """Number of directions (columns of ``G``)."""
        return self.G.shape[1]


def _unit_of(name: str) -> tuple[str, str | None]:
    m = re.search(r"[\[(]\s*([^\])]+?)\s*[\])]", name)
    if m:
        return name[:m.start()].strip().lower(), m.group(1).strip().lower().replace(" ", "")
    return name.strip().lower(), None


def _check_freq(f: np.ndarray, where: str) -> None:
    if f.size < 2:
        raise ParameterError(message(f"The FRF {where}", "at least 2 frequency points (8 or more "
                                     "for a modal fit)", f"{f.size} point(s)",
                                     "export the whole measured band."))
    d = np.diff(f)
    if np.any(d == 0):
        k = int(np.nonzero(d == 0)[0][0])
        raise ParameterError(message(f"The FRF {where}", "strictly increasing frequencies",
                                     f"duplicate frequency {f[k]:g} Hz (points {k + 1} and {k + 2})",
                                     "remove the repeated row (average the two if they differ)."))
    if np.any(d < 0):
        k = int(np.nonzero(d < 0)[0][0])
        raise ParameterError(message(f"The FRF {where}", "strictly increasing frequencies",
                                     f"{f[k]:g} Hz followed by {f[k + 1]:g} Hz (points {k + 1}, {k + 2})",
                                     "sort the rows by frequency."))
    if f[0] < 0:
        raise ParameterError(message(f"The FRF {where}", "frequencies >= 0 (Hz)", f"{f[0]:g}",
                                     "give the frequency column in Hz."))


def read_frf_csv_units(path) -> FRFData:
    """Read a CSV tap-test FRF with units in the header (see module docstring).

    Parameters
    ----------
    path : str or Path
        The CSV file.

    Returns
    -------
    FRFData

    Raises
    ------
    ParameterError
        Missing file or header units, malformed columns, NaNs, < 2 points, frequencies not
        strictly increasing.
    """
    path = Path(path)
    if not path.is_file():
        raise ParameterError(message("The FRF file", "an existing CSV file", str(path), "check the path."))
    lines = [ln for ln in path.read_text(encoding="utf-8", errors="replace").splitlines()
             if ln.strip() and not ln.lstrip().startswith("#")]
    if not lines:
        raise ParameterError(message(f"The FRF file {path.name}", "a header and data rows", "an empty file",
                                     "export the FRF as CSV."))
    header = [h.strip() for h in lines[0].split(",")]
    try:
        [float(h) for h in header]
        numeric = True
    except ValueError:
        numeric = False
    example = "frequency [Hz], x_real [m/N], x_imag [m/N]"
    if numeric:
        raise ParameterError(message(f"The FRF file {path.name}", f"a header row with units, e.g. '{example}'",
                                     f"a numeric first row ({lines[0][:40]})",
                                     "add the header line naming each column and its unit."))
    if len(header) < 3 or (len(header) - 1) % 2:
        raise ParameterError(message(f"The FRF file {path.name}", "columns frequency, then a real and an "
                                     "imaginary column per direction", f"{len(header)} columns",
                                     f"write e.g. '{example}'."))
    scales = []
    names = []
    for j, h in enumerate(header):
        nm, unit = _unit_of(h)
        table = _FREQ_UNITS if j == 0 else _RECEPTANCE_UNITS
        if unit is None or unit not in table:
            kind = "frequency" if j == 0 else "receptance"
            raise ParameterError(message(f"The unit of column {j + 1} ('{h}') of {path.name}",
                                         f"a {kind} unit in brackets, one of {sorted(table)}",
                                         "no unit" if unit is None else unit,
                                         f"write the header as '{example}'."))
        scales.append(table[unit])
        names.append(nm)
    rows = []
    for i, ln in enumerate(lines[1:], start=2):
        parts = ln.split(",")
        if len(parts) != len(header):
            raise ParameterError(message(f"Row {i} of {path.name}", f"{len(header)} values", len(parts),
                                         "complete or remove the row."))
        try:
            vals = [float(v) for v in parts]
        except ValueError:
            raise ParameterError(message(f"Row {i} of {path.name}", "numbers", ln.strip()[:60],
                                         "remove text from the data rows.")) from None
        if not all(np.isfinite(vals)):
            raise ParameterError(message(f"Row {i} of {path.name}", "finite numbers", ln.strip()[:60],
                                         "remove or re-measure the rows with NaN/inf."))
        rows.append(vals)
    raw = np.asarray(rows, float).reshape(-1, len(header))
    f = raw[:, 0] * scales[0]
    _check_freq(f, f"file {path.name}")
    G = raw[:, 1::2] * np.asarray(scales[1::2]) + 1j * raw[:, 2::2] * np.asarray(scales[2::2])
    dirs = tuple(re.split(r"[_\s]", names[k])[0] for k in range(1, len(names), 2))
    return FRFData(f, G, str(path), dirs)


def read_uff58(path, directions=None) -> FRFData:
    """Direct receptance FRFs from the data sets 58 of a UFF file (``pyuff``).

    Parameters
    ----------
    path : str or Path
        UFF file.
    directions : sequence of int, optional
        Response directions to keep (1 x, 2 y, 3 z), in this order; default all direct FRFs.
    """
    try:
        import pyuff
    except ImportError:
        raise ParameterError(message("Reading a UFF file", "the optional package pyuff",
                                     "not installed", "pip install 'rotorlab[uff]' (or pyuff), or "
                                     "export the FRF as CSV.")) from None
    path = Path(path)
    if not path.is_file():
        raise ParameterError(message("The FRF file", "an existing UFF file", str(path), "check the path."))
    try:
        sets = pyuff.UFF(str(path)).read_sets()
    except Exception as exc:  # pyuff raises many types on malformed files
        raise ParameterError(message(f"The UFF file {path.name}", "readable UFF data sets",
                                     f"{type(exc).__name__}: {exc}", "check the export.")) from None
    sets = [sets] if isinstance(sets, dict) else list(sets)
    frfs = {}
    for s in sets:
        if int(s.get("type", 0)) != 58 or int(s.get("func_type", 0)) not in (3, 4):
            continue
        rd, fd = abs(int(s.get("rsp_dir", 0))), abs(int(s.get("ref_dir", 0)))
        if rd != fd or s.get("rsp_node") != s.get("ref_node"):
            continue
        sign = np.sign(int(s["rsp_dir"])) * np.sign(int(s["ref_dir"]))
        f = np.asarray(s["x"], float)
        abscissa = int(s.get("abscissa_spec_data_type", 18))
        if abscissa not in (18, 0):
            raise ParameterError(message(f"The UFF file {path.name}", "FRFs over frequency "
                                         "(abscissa data type 18)", f"abscissa type {abscissa}",
                                         "export frequency-domain FRFs."))
        _check_freq(f, f"file {path.name} (direction {rd})")
        d = np.asarray(s["data"], complex) * sign
        if d.shape != f.shape or np.any(~np.isfinite(d)):
            raise ParameterError(message(f"The UFF file {path.name} direction {rd}", "finite FRF values, "
                                         "one per frequency", f"{d.shape} values, NaN: {bool(np.any(~np.isfinite(d)))}",
                                         "re-export the measurement."))
        kind = int(s.get("ordinate_spec_data_type", 8))
        w = 2 * np.pi * f
        with np.errstate(divide="ignore", invalid="ignore"):
            if kind == 8:
                G = d
            elif kind == 11:
                G = d / (1j * w)
            elif kind == 12:
                G = -d / w**2
            else:
                raise ParameterError(message(f"The UFF file {path.name}", "displacement (8), velocity (11) "
                                             "or acceleration (12) over force", f"ordinate type {kind}",
                                             "export a receptance, mobility or accelerance FRF."))
        lab = str(s.get("ordinate_axis_units_lab", "")).strip().lower().replace(" ", "")
        if kind == 12 and lab.startswith("g/"):
            G = G * 9.80665
        elif lab in _RECEPTANCE_UNITS:
            G = G * _RECEPTANCE_UNITS[lab]
        if kind != 8 and f[0] == 0:
            f, G = f[1:], G[1:]
        frfs[rd] = (f, G)
    if not frfs:
        raise ParameterError(message(f"The UFF file {path.name}", "direct FRF data sets (type 58, "
                                     "response = reference node and direction)", "none",
                                     "export the driving-point FRFs."))
    keys = sorted(frfs) if directions is None else list(directions)
    missing = [k for k in keys if k not in frfs]
    if missing:
        raise ParameterError(message(f"The UFF file {path.name}", f"direct FRFs in directions {keys}",
                                     f"only {sorted(frfs)}", "measure every cutting direction."))
    f0 = frfs[keys[0]][0]
    for k in keys[1:]:
        if frfs[k][0].shape != f0.shape or not np.allclose(frfs[k][0], f0):
            raise ParameterError(message(f"The UFF file {path.name}", "the same frequencies in every direction",
                                         f"direction {k} differs", "export all FRFs on one frequency grid."))
    G = np.stack([frfs[k][1] for k in keys], axis=1)
    return FRFData(f0, G, str(path), tuple("xyz"[k - 1] for k in keys))


def read_frf(path) -> FRFData:
    """Read a tap-test FRF: CSV with units (``.csv``) or UFF 58 (``.uff``, ``.unv``, ``.58``)."""
    p = Path(path)
    if p.suffix.lower() in (".uff", ".unv", ".58"):
        return read_uff58(p)
    if p.suffix.lower() in (".csv", ".txt"):
        return read_frf_csv_units(p)
    raise ParameterError(message("The FRF file type", "a .csv file (with units) or a UFF 58 file "
                                 "(.uff, .unv)", p.suffix or p.name, "export the FRF in one of these formats."))


def write_frf_csv(path, freq_hz, G, directions=("x", "y")) -> Path:
    """Write ``freq_hz`` (Hz) and receptances ``G (k, n_dir)`` (m/N) in the CSV format above."""
    G = np.asarray(G, complex).reshape(len(freq_hz), -1)
    head = ["frequency [Hz]"] + [f"{d}_{c} [m/N]" for d in directions[:G.shape[1]] for c in ("real", "imag")]
    cols = [np.asarray(freq_hz, float)] + [a for j in range(G.shape[1]) for a in (G[:, j].real, G[:, j].imag)]
    p = Path(path)
    np.savetxt(p, np.column_stack(cols), delimiter=",", header=", ".join(head), comments="", fmt="%.10e")
    return p
