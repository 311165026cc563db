"""One short flight in RotorPy (an independent simulator), with parameters from Params.for_vehicle."""
import numpy as np
import pytest

rotorpy = pytest.importorskip("rotorpy")

from tpv_sym import Controller, ParameterError  # noqa: E402
from tpv_sym.integrations.rotorpy import RotorPyController, flight_metrics, fly, vehicle_params  # noqa: E402


def test_hummingbird_hover_from_offset():
    from rotorpy.trajectories.hover_traj import HoverTraj
    from rotorpy.vehicles.hummingbird_params import quad_params as hb
    rate = 200.0
    ctl = RotorPyController(Controller(vehicle_params(hb, rate), backend="c", sample_rate=rate), hb)
    res = fly(hb, ctl, HoverTraj(x0=np.zeros(3)), 3.5, rate, x0=[0.5, -0.5, 0.3])
    m = flight_metrics(res, hb)
    assert m["exit"] == "TIMEOUT" and not m["fly_away"]        # ran to the end, no safety exit
    assert m["health"] == "ok" and m["max_F_over_Um"] < 1
    assert m["final_error"] < 0.05 < 0.77                        # from 0.77 m to within 5 cm in 3.5 s
    assert np.all(np.isfinite(res["control"]["cmd_thrust"]))


def test_rate_mismatch_is_reported():
    from rotorpy.vehicles.hummingbird_params import quad_params as hb
    ctl = RotorPyController(Controller(vehicle_params(hb, 200.0), sample_rate=200.0))
    st = {"x": np.zeros(3), "v": np.zeros(3), "q": np.array([0, 0, 0, 1.0]), "w": np.zeros(3)}
    fl = {"x": np.zeros(3), "x_dot": np.zeros(3), "x_ddot": np.zeros(3), "x_dddot": np.zeros(3)}
    ctl.update(0.0, st, fl)
    with pytest.raises(ParameterError, match="sample_rate"):
        ctl.update(0.01, st, fl)
