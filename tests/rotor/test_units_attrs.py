"""netCDF outputs of modal, Campbell and FRF results carry units attributes (issue 12).

Reference: the SI unit of each quantity as documented in the result classes.
"""

from pathlib import Path

import numpy as np

from rotorlab.core.result import Result
from rotorlab.rotor.campbell import campbell
from rotorlab.rotor.fe import build_fe_model
from rotorlab.rotor.frf import frf
from rotorlab.rotor.modal import modal_analysis
from rotorlab.rotor.ross_io import read_ross

DATA = Path(__file__).parent / "data"


def test_units_survive_save_and_load(tmp_path):
    m = build_fe_model(read_ross(DATA / "ross_rotor.toml"))
    expect = {
        "modal": (modal_analysis(m, 2), {"freq_hz": "Hz", "damped_freq_hz": "Hz",
                                         "damping_ratio": "1", "eigenvalue": "1/s"}),
        "campbell": (campbell(m, [0.0, 20.0], n_whirls=2),
                     {"freq_hz": "Hz", "log_dec": "1", "speed_hz": "Hz",
                      "critical_speed_hz": "Hz"}),
        "frf": (frf(m, ["Disk_0.v"], ["Disk_1.v"], np.linspace(1, 50, 5)),
                {"H": "m/N", "freq_hz": "Hz"}),
    }
    for name, (res, units) in expect.items():
        back = Result.load(res.save(tmp_path / f"{name}.nc"))
        for var, unit in units.items():
            key = var if var in back.data.variables else f"{var}__re"
            assert back.data[var].attrs.get("units") == unit or \
                back.data[key].attrs.get("units") == unit, (name, var)
