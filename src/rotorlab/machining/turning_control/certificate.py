"""The LPV certificate as a saved, checkable result: :class:`LPVCertificate`.

Holds everything needed to re-check the polytopic H-infinity design without the solver
(Apkarian & Gahinet 1995; Boyd et al. 1994 sec. 2.7.3): the certificate ``X, Y`` (plant units
and the LMIs' scaled coordinates), the factor ``N``, the vertex controllers (design units,
um -> N, acting on the washed-out measurement), the vertex design plants, the scheduling box
and the level ``gamma``. :meth:`LPVCertificate.check` rebuilds the
:class:`~rotorlab.control.lpv.PolytopicOFResult` from the stored arrays and runs its
independent numpy check, so a file written by ``rotorlab turning`` (``certificate.nc``) can be
checked with ``Result.load("certificate.nc").check()``.
"""

from __future__ import annotations

import json

import numpy as np
import xarray as xr

from rotorlab.core.result import Result, jsonable

__all__ = ["LPVCertificate"]


def _stack(mats):
    return np.stack([np.atleast_2d(np.asarray(m, float)) for m in mats])


class LPVCertificate(Result):
    """Certificate of the polytopic LPV H-infinity controller (dims vertex, state, kstate ...).

    Variables: ``X``, ``Y`` (plant units), ``X_scaled``, ``Y_scaled`` (the solver's
    coordinates), ``N``; per vertex the controller ``AK, BK, CK, DK`` and the design plant
    ``AP, BP, CP, DP``; ``vertex_params`` (vertex, parameter). Attributes: ``gamma``,
    ``gamma_opt``, ``pole_bound_rad_s``, ``nmeas``, ``ncon``, ``scaling_json``,
    ``conditioning_json``, ``check_json`` (the check at design time).
    """

    @classmethod
    def from_controller(cls, ctl) -> LPVCertificate:
        """From the LPV :class:`~rotorlab.machining.turning_control.design.TurningController`."""
        from rotorlab.machining.turning_control.design import (
            certificate_conditioning,
            scaled_certificate,
        )

        res = ctl.lpv
        Xs, Ys = scaled_certificate(res)
        Ks, Ps = res.vertex_controllers, res.vertices
        n = Xs.shape[0]
        N = np.eye(n) if res.N is None else np.asarray(res.N, float)
        dims = {"AK": ("vertex", "kstate", "kstate_"), "BK": ("vertex", "kstate", "meas"),
                "CK": ("vertex", "con", "kstate"), "DK": ("vertex", "con", "meas"),
                "AP": ("vertex", "state", "state_"), "BP": ("vertex", "state", "pin"),
                "CP": ("vertex", "pout", "state"), "DP": ("vertex", "pout", "pin")}
        vals = {"AK": _stack([K.A for K in Ks]), "BK": _stack([K.B for K in Ks]),
                "CK": _stack([K.C for K in Ks]), "DK": _stack([K.D for K in Ks]),
                "AP": _stack([G.A for G in Ps]), "BP": _stack([G.B for G in Ps]),
                "CP": _stack([G.C for G in Ps]), "DP": _stack([G.D for G in Ps])}
        ds = xr.Dataset({k: (dims[k], v) for k, v in vals.items()})
        ds["X"] = (("state", "state_"), np.asarray(res.X, float))
        ds["Y"] = (("state", "state_"), np.asarray(res.Y, float))
        ds["X_scaled"] = (("state", "state_"), Xs)
        ds["Y_scaled"] = (("state", "state_"), Ys)
        ds["N"] = (("state", "state_"), N)
        ds["vertex_params"] = (("vertex", "parameter"), ctl.plant.vertex_params())
        ds = ds.assign_coords(parameter=list(ctl.plant.names))
        ds.attrs.update({"gamma": float(res.gamma), "gamma_opt": float(res.gamma_opt),
                         "pole_bound_rad_s": float(res.pole_bound) if res.pole_bound is not None else -1.0,
                         "nmeas": int(res.nmeas), "ncon": int(res.ncon),
                         "scaling_json": json.dumps(jsonable(res.scaling)),
                         "conditioning_json": json.dumps(jsonable(certificate_conditioning(res))),
                         "check_json": json.dumps(jsonable(res.check_certificate())),
                         "units": "plant states [xi (m), eta (m), f_a (N), y_w (m)]; controllers um -> N "
                                  "on the washed-out measurement"})
        return cls(ds)

    def to_polytopic(self):
        """Rebuild the :class:`~rotorlab.control.lpv.PolytopicOFResult` from the stored arrays."""
        import control
        from rotorlab.control.lpv import PolytopicOFResult

        ds, a = self.data, self.data.attrs
        nv = ds.sizes["vertex"]
        Ks = [control.ss(*(ds[k].values[i] for k in ("AK", "BK", "CK", "DK"))) for i in range(nv)]
        Ps = [control.ss(*(ds[k].values[i] for k in ("AP", "BP", "CP", "DP"))) for i in range(nv)]
        pb = float(a["pole_bound_rad_s"])
        return PolytopicOFResult(Ks, float(a["gamma"]), float(a["gamma_opt"]), ds["X"].values, ds["Y"].values,
                                 None if pb < 0 else pb, json.loads(a["scaling_json"]), Ps, int(a["nmeas"]),
                                 int(a["ncon"]), ds["N"].values)

    def check(self) -> dict:
        """Independent numpy check of the stored certificate (see ``PolytopicOFResult.check_certificate``)."""
        return self.to_polytopic().check_certificate()

    def summary(self) -> dict:
        a = self.data.attrs
        return jsonable({"gamma": a["gamma"], "gamma_opt": a["gamma_opt"], "n_vertices": self.data.sizes["vertex"],
                         "parameters": [str(p) for p in self.data["parameter"].values],
                         "conditioning": json.loads(a["conditioning_json"]),
                         "check_at_design": json.loads(a["check_json"])})

    def plot(self, ax=None):
        import matplotlib.pyplot as plt

        if ax is None:
            _, ax = plt.subplots(figsize=(5, 3.4))
        for k in ("X_scaled", "Y_scaled"):
            ev = np.linalg.eigvalsh(self.data[k].values)
            ax.semilogy(np.arange(1, ev.size + 1), ev, "o-", label=k)
        ax.set_xlabel("eigenvalue index")
        ax.set_ylabel("eigenvalue (scaled coordinates)")
        ax.legend(fontsize=7)
        return ax
