"""Campbell diagram: gyroscopic splitting against analytic results, whirl, tracking, criticals.

References
----------
* Simply supported spinning Timoshenko shaft (Zu & Han, J. Appl. Mech. 59, 1992; Friswell et
  al. 2010, sec. 5.6): for mode ``n`` (``k = n pi / L``) and whirl ``w`` with spin ``Omega``,
  ``(kGA k^2 - rho A w^2)(E I k^2 + kGA - rho I (w^2 -/+ 2 Omega w)) - (kGA k)^2 = 0`` with
  ``-`` for forward, ``+`` for backward whirl.
* Rigid disk at the tip of a massless cantilever (Friswell et al. 2010, sec. 3.5, the
  overhung-rotor example): ``(k11 - m w^2)(k22 - Id w^2 + Ip Omega w) - k12^2 = 0``; positive
  roots are forward, negative roots backward whirls.
"""

import numpy as np
import pytest
from scipy.optimize import brentq

from rotorlab.core.errors import ParameterError
from rotorlab.rotor.campbell import CampbellResult, campbell, critical_speeds, whirl_directions
from rotorlab.rotor.fe import build_fe_model, constrain_dofs
from rotorlab.rotor.fe.elements import section_properties, shear_coefficient, shear_parameter
from rotorlab.rotor.modal import damped_modes
from rotorlab.rotor.spec import RotorSpec

E, RHO, NU = 210e9, 7800.0, 0.3


def _ss_spinning(n, L, d, omega, sign):
    A, Ia = section_properties(d)
    kGA = shear_coefficient(NU) * E / (2 * (1 + NU)) * A
    k = n * np.pi / L

    def det(w):
        return ((kGA * k**2 - RHO * A * w**2) * (E * Ia * k**2 + kGA - RHO * Ia * (w**2 - sign * 2 * omega * w))
                - (kGA * k) ** 2)

    w0 = np.sqrt(E * Ia * k**4 / (RHO * A))
    ws = np.linspace(1e-3 * w0, 2 * w0, 4001)
    v = det(ws)
    i = np.flatnonzero(np.sign(v[:-1]) != np.sign(v[1:]))[0]
    return brentq(det, ws[i], ws[i + 1]) / (2 * np.pi)


def _ss_shaft(L=0.5, d=0.1, n=30):
    spec = RotorSpec(material={"rho": RHO, "E": E, "nu": NU},
                     shaft=[{"length": L, "diameter": d, "n_elements": n}])
    return constrain_dofs(build_fe_model(spec), ["n0.u", "n0.v", f"n{n}.u", f"n{n}.v"])


def test_spinning_simply_supported_timoshenko_shaft():
    L, d = 0.5, 0.1
    model = _ss_shaft(L, d)
    speeds = np.linspace(0, 2000, 5)
    res = campbell(model, speeds, n_whirls=4)
    f = res.data["freq_hz"].values
    w = res.data["whirl"].values
    for k, sp in enumerate(speeds):
        om = 2 * np.pi * sp
        ref = [_ss_spinning(1, L, d, om, +1), _ss_spinning(1, L, d, om, -1),
               _ss_spinning(2, L, d, om, +1), _ss_spinning(2, L, d, om, -1)]
        assert f[k] == pytest.approx(ref, rel=2e-3)
    # tracks keep their whirl direction: forward rises, backward falls
    assert np.all(w[1:] == [1, -1, 1, -1])
    assert np.all(np.diff(f[:, 0]) > 0) and np.all(np.diff(f[:, 1]) < 0)
    # gyroscopic splitting itself is resolved far better than the frequency error
    split = f[-1, 0] - f[-1, 1]
    ref_split = _ss_spinning(1, L, d, 2 * np.pi * 2000, 1) - _ss_spinning(1, L, d, 2 * np.pi * 2000, -1)
    assert split == pytest.approx(ref_split, rel=1e-2)


def test_overhung_disk_on_massless_cantilever():
    L, d, m, R, h = 0.3, 0.03, 10.0, 0.15, 0.02
    ip, idd = m * R**2 / 2, m * (3 * R**2 + h**2) / 12
    spec = RotorSpec(material={"rho": 1e-3, "E": E, "nu": NU},
                     shaft=[{"length": L, "diameter": d, "n_elements": 1}],
                     disks=[{"name": "disk", "position": L, "mass": m, "ip": ip, "id": idd}])
    model = constrain_dofs(build_fe_model(spec), ["n0.u", "n0.v", "n0.rot_u", "n0.rot_v"])
    A, Ia = section_properties(d)
    phi = shear_parameter(E, Ia, shear_coefficient(NU), E / 2.6, A, L)
    c = E * Ia / ((1 + phi) * L**3)
    k11, k12, k22 = 12 * c, -6 * L * c, (4 + phi) * L**2 * c
    speeds = np.array([0.0, 50.0, 150.0, 300.0])
    res = campbell(model, speeds, n_whirls=4)
    for k, sp in enumerate(speeds):
        om = 2 * np.pi * sp
        roots = np.roots([m * idd, -m * ip * om, -(k11 * idd + m * k22), k11 * ip * om, k11 * k22 - k12**2])
        fwd = np.sort(roots[roots.real > 0].real) / (2 * np.pi)
        bwd = np.sort(-roots[roots.real < 0].real) / (2 * np.pi)
        got = res.data["freq_hz"].values[k]
        wh = res.data["whirl"].values[k]
        if sp > 0:
            assert np.sort(got[wh == 1]) == pytest.approx(fwd, rel=1e-6)
            assert np.sort(got[wh == -1]) == pytest.approx(bwd, rel=1e-6)
        else:
            assert np.sort(got) == pytest.approx(np.sort(np.r_[fwd, bwd]), rel=1e-6)


def test_whirl_of_degenerate_pairs_at_standstill_is_split_into_circles():
    model = _ss_shaft(n=10)
    lam, vecs = damped_modes(model, 0.0, 4)
    w, meas, _ = whirl_directions(model, lam, vecs)
    assert sorted(w[:2]) == [-1, 1] and np.allclose(np.abs(meas), 1.0, atol=1e-6)


def test_critical_speed_interpolation_is_exact_for_linear_tracks():
    s = np.linspace(0, 100, 11)
    f = np.stack([30 + 0.2 * s, 80 - 0.1 * s], axis=1)
    crit = critical_speeds(s, f, harmonics=(1.0, 2.0))
    got = sorted((c["harmonic"], c["mode"], round(c["speed_hz"], 9)) for c in crit)
    # 1X: 30 + 0.2 s = s -> 37.5; 80 - 0.1 s = s -> 72.727...; 2X: 30 + 0.2 s = 2 s -> 16.667,
    # 80 - 0.1 s = 2 s -> 38.095
    assert got == [(1.0, 0, 37.5), (1.0, 1, round(80 / 1.1, 9)),
                   (2.0, 0, round(30 / 1.8, 9)), (2.0, 1, round(80 / 2.1, 9))]


def test_chapter3_campbell_summary_and_plot():
    from importlib.resources import files

    spec = RotorSpec.from_toml(files("rotorlab.data") / "chapter3_rotor.toml", section="rotor")
    res = campbell(build_fe_model(spec), np.linspace(0, 60, 13), n_whirls=4)
    assert isinstance(res, CampbellResult)
    s = res.summary()
    assert s["n_modes"] == 4 and s["n_whirls"] == 4
    fwd = res.criticals(1.0, whirl=1)
    # the forward first mode crosses 1X above its standstill frequency (gyroscopic stiffening)
    f0 = res.data["freq_hz"].values[0, 0]
    assert np.any((fwd > f0) & (fwd < 1.2 * f0))
    ax = res.plot()
    assert ax.get_xlabel().startswith("spin speed")


def test_bad_speeds_rejected():
    model = _ss_shaft(n=4)
    for bad in ([10.0], [0, 20, 10], [-1, 5]):
        with pytest.raises(ParameterError, match="speeds_hz"):
            campbell(model, bad, 2)
    with pytest.raises(ParameterError, match="n_whirls"):
        campbell(model, [0, 1], 0)


def test_n_modes_is_a_deprecated_alias_of_n_whirls():
    # Reference: the same call with the new name (identical tracked frequencies).
    model = _ss_shaft(n=4)
    new = campbell(model, [0, 10, 20], n_whirls=2)
    with pytest.warns(DeprecationWarning, match="n_whirls"):
        old = campbell(model, [0, 10, 20], n_modes=2)
    np.testing.assert_array_equal(old.data["freq_hz"].values, new.data["freq_hz"].values)
    with pytest.raises(ParameterError, match="given once"):
        campbell(model, [0, 10], n_whirls=2, n_modes=2)


@pytest.mark.parametrize("iso, speed_hz", [(False, 30.0), (False, 0.0), (True, 0.0)])
def test_krylov_eigen_path_equals_dense_solver(iso, speed_hz):
    """The shift-invert block Krylov path of large models (``modal._eig_krylov``) against
    LAPACK's dense eigensolver of the full state matrix (reference: the second method), 1e-8;
    the isotropic rotor at standstill (double eigenvalues) is handed to the dense solver."""
    from rotorlab.rotor import modal

    kyy, c1, c2 = (1e6, 200, 100) if iso else (8e5, 150, 80)
    spec = RotorSpec(material={"rho": RHO, "E": E, "nu": NU},
                     shaft=[{"length": 1.5, "diameter": 0.05, "n_elements": 24}],
                     disks=[{"name": "d1", "position": 0.5, "mass": 32.6, "ip": 0.33, "id": 0.18}],
                     bearings=[{"name": "b1", "position": 0.0, "kxx": 1e6, "kyy": kyy, "cxx": 200, "cyy": c1},
                               {"name": "b2", "position": 1.5, "kxx": 1e6, "kyy": kyy, "cxx": 100, "cyy": c2}])
    model = build_fe_model(spec)
    assert 2 * model.n_dof >= modal.ARNOLDI_MIN_STATES
    om = 2 * np.pi * speed_hz
    lam, vecs = damped_modes(model, om, 10)
    lam_all = np.linalg.eigvals(modal.state_matrix(model, om))
    ref = lam_all[lam_all.imag > 1e-6]
    ref = ref[np.argsort(np.abs(ref))][:10]
    assert lam == pytest.approx(ref, rel=1e-8)
    kry = modal._eig_krylov(model, om, 10, None)
    assert (kry is None) == iso  # repeated eigenvalues -> dense solver
