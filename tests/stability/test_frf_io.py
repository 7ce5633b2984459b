"""Tap-test FRF readers (CSV with units, UFF 58) and zeroth-order FRF lobes (issue 9).

References: the analytic receptance of one mode ``G = 1 / (k (1 - r^2 + 2 i zeta r))`` and the
Tlusty-Tobias tangency solution of ``1 + Kf b (1 - e^{-i w tau}) G = 0``:
``b = -1 / (2 Kf Re G)``, ``w tau = 3 pi + 2 arg G + 2 pi k`` (Tlusty & Polacek 1963).
"""

import numpy as np
import pytest

from rotorlab.core.errors import ParameterError
from rotorlab.stability.frf_io import read_frf, read_frf_csv_units, read_uff58, write_frf_csv
from rotorlab.stability.frf_lobes import lobes_from_frf

M, K, C, KF = 50.0, 2e7, 2000.0, 1e9
WN = np.sqrt(K / M)
ZETA = C / (2 * np.sqrt(K * M))


def receptance(f_hz):
    r = 2 * np.pi * np.asarray(f_hz) / WN
    return 1 / (K * (1 - r**2 + 2j * ZETA * r))


def tangency(ratios, lobe):
    """Exact (speed rpm, depth m) points of the Tlusty-Tobias lobe ``lobe``."""
    w = WN * np.asarray(ratios)
    G = receptance(w / (2 * np.pi))
    eps = 3 * np.pi + 2 * np.angle(G)
    return 60 * w / (eps + 2 * np.pi * lobe), -1 / (2 * KF * G.real)


def test_csv_round_trip_and_units(tmp_path):
    f = np.linspace(50.0, 200.0, 301)
    G = receptance(f)
    p = write_frf_csv(tmp_path / "tap.csv", f, G[:, None], directions=("x",))
    d = read_frf(p)
    np.testing.assert_allclose(d.freq_hz, f)
    np.testing.assert_allclose(d.G[:, 0], G, rtol=1e-9)
    # um/N and kHz are converted
    txt = "frequency [kHz], x_real [um/N], x_imag [um/N]\n" + "\n".join(
        f"{a / 1e3:.12g}, {g.real * 1e6:.12g}, {g.imag * 1e6:.12g}" for a, g in zip(f, G, strict=True))
    (tmp_path / "b.csv").write_text(txt)
    d2 = read_frf_csv_units(tmp_path / "b.csv")
    np.testing.assert_allclose(d2.freq_hz, f, rtol=1e-10)
    np.testing.assert_allclose(d2.G[:, 0], G, rtol=1e-9)


@pytest.mark.parametrize("body, match", [
    ("frequency [Hz], x_real [m/N], x_imag [m/N]\n10, 1e-6, -1e-6\n9, 1e-6, -1e-6\n", "increasing"),
    ("frequency [Hz], x_real [m/N], x_imag [m/N]\n10, 1e-6, -1e-6\n10, 1e-6, -1e-6\n", "duplicate"),
    ("frequency [Hz], x_real [m/N], x_imag [m/N]\n10, nan, -1e-6\n11, 1e-6, -1e-6\n", "NaN"),
    ("frequency [Hz], x_real [m/N], x_imag [m/N]\n10, 1e-6, -1e-6\n", "at least 2"),
    ("frequency, x_real, x_imag\n10, 1e-6, -1e-6\n11, 1e-6, -1e-6\n", "unit"),
    ("10, 1e-6, -1e-6\n11, 1e-6, -1e-6\n", "header"),
])
def test_bad_csv_is_one_clear_error(tmp_path, body, match):
    p = tmp_path / "bad.csv"
    p.write_text(body)
    with pytest.raises(ParameterError, match=match):
        read_frf(p)


def test_uff58_round_trip(tmp_path):
    pyuff = pytest.importorskip("pyuff")
    f = np.linspace(50.0, 200.0, 151)
    G = receptance(f)
    sets = []
    for d in (1, 2):
        sets.append(pyuff.prepare_58(
            binary=0, id1="tap test", func_type=4, ver_num=1, load_case_id=0, rsp_ent_name="tool",
            rsp_node=1, rsp_dir=d, ref_ent_name="tool", ref_node=1, ref_dir=d,
            ord_data_type=5, num_pts=f.size, abscissa_spacing=1, abscissa_min=float(f[0]),
            abscissa_inc=float(f[1] - f[0]), abscissa_spec_data_type=18, ordinate_spec_data_type=8,
            orddenom_spec_data_type=13, abscissa_axis_units_lab="Hz", ordinate_axis_units_lab="m/N",
            data=G * d, x=f))
    u = pyuff.UFF(str(tmp_path / "tap.uff"))
    u.write_sets(sets, "add")
    d = read_uff58(tmp_path / "tap.uff")
    assert d.directions == ("x", "y")
    np.testing.assert_allclose(d.freq_hz, f, rtol=1e-9)
    np.testing.assert_allclose(d.G[:, 0], G, rtol=1e-6)
    np.testing.assert_allclose(d.G[:, 1], 2 * G, rtol=1e-6)


def test_zeroth_order_lobes_from_a_sampled_frf_match_tangency():
    # the measured-FRF path on a 0.25 Hz grid (half-power band 2.8 Hz), upsampled x8 by linear
    # interpolation: points of lobes 0-2 within 0.2 %
    f = np.arange(60.0, 160.0, 0.25)
    for lobe in (0, 1, 2):
        n, b = tangency([1.03, 1.06, 1.1], lobe)
        r = lobes_from_frf([[KF]], f, receptance(f)[:, None], n, 1.0, upsample=8)
        np.testing.assert_allclose(r["min_depth_m"], b, rtol=2e-3)
