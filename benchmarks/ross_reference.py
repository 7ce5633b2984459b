"""Generate the ROSS 2.3.0 reference data of tests/rotor/data/ (issue 12).

Run in a separate environment with ROSS (it pins plotly and others; keep it out of rotorlab's
venv)::

    python3 -m venv /tmp/rossvenv
    /tmp/rossvenv/bin/pip install ross-rotordynamics==2.3.0 "plotly<6"
    /tmp/rossvenv/bin/python benchmarks/ross_reference.py

Writes (numpy .npz, SI units, speeds in rad/s as ROSS takes them):

* ``ross_unbalance_reference.npz``: ``Rotor.run_unbalance_response`` of the rotor in
  ``ross_rotor.toml`` (unbalances 1e-3 kg m at 0.3 rad on node 2 and 5e-4 kg m at 0 on node 4),
  complex ``x``/``y`` response of every node (n_speeds, n_nodes);
* ``ross_campbell_reference.npz``: ``Rotor.run_campbell`` damped frequencies ``wd`` (rad/s)
  and log decrements of the same rotor;
* ``ross_table_rotor.toml``: the same rotor with speed-dependent bearing tables (saved by
  ``Rotor.save``: read back by rotorlab's ROSS reader), ``ross_table_campbell.npz`` with its
  Campbell ``wd`` and log decrements, and ``ross_table_unbalance.npz`` with its unbalance
  response (same unbalances and speeds as above).
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import ross as rs

DATA = Path(__file__).resolve().parents[1] / "tests" / "rotor" / "data"
NDOF = 6  # ROSS 2.x: x, y, z, alpha, beta, theta per node


def main() -> int:
    rotor = rs.Rotor.load(str(DATA / "ross_rotor.toml"))
    nn = len(rotor.nodes)
    speeds = np.linspace(0.0, 2 * np.pi * 150.0, 301)
    resp = rotor.run_unbalance_response(node=[2, 4], unbalance_magnitude=[1e-3, 5e-4],
                                        unbalance_phase=[0.3, 0.0], frequency=speeds)
    fr = np.asarray(resp.forced_resp)  # (ndof, n_speeds)
    x = fr[0::NDOF][:nn].T
    y = fr[1::NDOF][:nn].T
    np.savez(DATA / "ross_unbalance_reference.npz", speeds_rad_s=speeds, x=x, y=y,
             nodes=np.arange(nn), unbalance_nodes=[2, 4], me=[1e-3, 5e-4], phase=[0.3, 0.0],
             ross_version=rs.__version__)

    cs = np.linspace(0.0, 2 * np.pi * 60.0, 13)
    camp = rotor.run_campbell(cs, frequencies=8)
    np.savez(DATA / "ross_campbell_reference.npz", speeds_rad_s=cs,
             wd=np.asarray(camp.wd), log_dec=np.asarray(camp.log_dec),
             ross_version=rs.__version__)

    # speed-dependent bearings: 5 speeds, 8 coefficients each, cross-coupled stiffness
    f = np.array([0.0, 100.0, 200.0, 300.0, 400.0])  # rad/s
    b0 = rs.BearingElement(n=0, kxx=1e6 * (1 + 0.5 * f / 400), kyy=8e5 * (1 + 0.8 * f / 400),
                           kxy=2e4 * f / 400, kyx=-3e4 * f / 400,
                           cxx=200 + 300 * f / 400, cyy=150 + 250 * f / 400,
                           cxy=10 * f / 400, cyx=-5 * f / 400, frequency=f, tag="Bearing 0")
    b1 = rs.BearingElement(n=nn - 1, kxx=1e6, kyy=8e5, cxx=100, cyy=80, tag="Bearing 1")
    table_rotor = rs.Rotor(rotor.shaft_elements, rotor.disk_elements, [b0, b1])
    table_rotor.save(str(DATA / "ross_table_rotor.toml"))
    ts = np.linspace(0.0, 400.0, 9)
    camp = table_rotor.run_campbell(ts, frequencies=8)
    np.savez(DATA / "ross_table_campbell.npz", speeds_rad_s=ts,
             wd=np.asarray(camp.wd), log_dec=np.asarray(camp.log_dec),
             kxx_at=np.array([b0.kxx_interpolated(s) for s in ts]),
             ross_version=rs.__version__)
    resp = table_rotor.run_unbalance_response(node=[2, 4], unbalance_magnitude=[1e-3, 5e-4],
                                              unbalance_phase=[0.3, 0.0], frequency=speeds)
    fr = np.asarray(resp.forced_resp)
    np.savez(DATA / "ross_table_unbalance.npz", speeds_rad_s=speeds, x=fr[0::NDOF][:nn].T,
             y=fr[1::NDOF][:nn].T, ross_version=rs.__version__)
    print("wrote", DATA)
    return 0


if __name__ == "__main__":
    sys.exit(main())
