"""One short flight in RotorPy (an independent simulator), with parameters from Params.for_vehicle."""
import math

import numpy as np
import pytest

rotorpy = pytest.importorskip("rotorpy")

from tpv_sym import Controller, ParameterError  # noqa: E402
from tpv_sym.integrations.rotorpy import (RotorPyController, flight_metrics, fly,  # noqa: E402
                                          prioritized_allocation, vehicle_params)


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
    ctl = RotorPyController(Controller(vehicle_params(hb, 200.0), sample_rate=200.0), hb)
    st = {"x": np.zeros(3), "v": np.zeros(3), "q": np.array([0, 0, 0, 1.0]), "w": np.zeros(3)}
    fl = {"x": np.zeros(3), "x_dot": np.zeros(3), "x_ddot": np.zeros(3), "x_dddot": np.zeros(3)}
    ctl.update(0.0, st, fl)
    with pytest.raises(ParameterError, match="sample_rate"):
        ctl.update(0.01, st, fl)


def _allocation(quad_params):
    from rotorpy.controllers.quadrotor_control import SE3Control
    se3 = SE3Control(quad_params)
    k = quad_params["k_eta"]
    return se3.TM_to_f, se3.f_to_TM if hasattr(se3, "f_to_TM") else np.linalg.inv(se3.TM_to_f), \
        k * quad_params["rotor_speed_min"] ** 2, k * quad_params["rotor_speed_max"] ** 2


def test_prioritized_allocation_keeps_thrust_then_tilt_then_yaw():
    from rotorpy.vehicles.hummingbird_params import quad_params as hb
    TM_to_f, f_to_TM, lo, hi = _allocation(hb)
    T = 0.5 * 9.81
    # feasible: exactly RotorPy's unconstrained solution, nothing reduced
    f, reduced = prioritized_allocation(TM_to_f, T, np.array([0.01, -0.02, 0.005]), lo, hi)
    assert not reduced and np.allclose(f_to_TM @ f, [T, 0.01, -0.02, 0.005], atol=1e-12)
    # a yaw moment 10x what the rotors can give: thrust and tilt kept exactly, yaw scaled down
    M = np.array([0.05, -0.03, 1.4])
    f, reduced = prioritized_allocation(TM_to_f, T, M, lo, hi)
    TM = f_to_TM @ f
    assert reduced and np.all((f >= lo) & (f <= hi))
    assert np.allclose(TM[:3], [T, 0.05, -0.03], atol=1e-9) and 0 < TM[3] < 1.4
    assert np.any(np.isclose(f, lo) | np.isclose(f, hi))        # the largest yaw that fits: a rotor at a limit
    # RotorPy's cmd_ctbm clips rotor by rotor: thrust and tilt are not kept
    clipped = np.clip(TM_to_f @ np.r_[T, M], lo, hi)
    assert not np.allclose((f_to_TM @ clipped)[:3], [T, 0.05, -0.03], atol=1e-3)
    # an impossible tilt moment: thrust kept, tilt scaled, no yaw left
    f, reduced = prioritized_allocation(TM_to_f, T, np.array([50.0, 0.0, 0.3]), lo, hi)
    TM = f_to_TM @ f
    assert reduced and np.isclose(TM[0], T) and 0 < TM[1] < 50 and abs(TM[3]) < 1e-9


def test_fast_yaw_start_flies_with_prioritized_allocation_only():
    """The Hummingbird on RotorPy's fast-yaw circle (3.1 rad/s demanded at t = 0): with RotorPy's
    cmd_ctbm allocation the clipped yaw demand tips the thrust and F reaches its box within 0.2 s
    (tpv_sym/flight/README.md, "Allocation"); with the prioritized allocation the law stays healthy."""
    import sys
    from pathlib import Path
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "examples"))
    import rotorpy_flights as rf
    from rotorpy.vehicles.hummingbird_params import quad_params as hb
    rate = 200.0
    # the allocation alone: without the integral action (on by default, whose start takes the plain
    # law's F to its box here at 0.09 s: b_hat integrates the start's error; with recovery=True the
    # supervisor flies that, below)
    p = vehicle_params(hb, rate, yaw_axis_gains=True, integral_action=False).replace(yaw_tracking=1.0)
    out = {}
    for alloc in ("rotorpy", "prioritized"):
        traj, _ = rf.paths(["circle_fastyaw"])["circle_fastyaw"]
        ctl = RotorPyController(Controller(p, backend="c", sample_rate=rate), hb, allocation=alloc)
        out[alloc] = flight_metrics(fly(hb, ctl, traj, 1.0, rate), hb, t_transient=0.5)
    assert out["rotorpy"]["health"].startswith("F_saturation")
    assert out["prioritized"]["health"] == "ok" and out["prioritized"]["max_F_over_Um"] < 0.9
    assert out["prioritized"]["max_error_late"] < 0.3
    traj, _ = rf.paths(["circle_fastyaw"])["circle_fastyaw"]
    p = vehicle_params(hb, rate, yaw_axis_gains=True).replace(yaw_tracking=1.0)
    m = flight_metrics(fly(hb, RotorPyController(Controller(p, backend="c", sample_rate=rate, recovery=True), hb),
                           traj, 1.0, rate), hb, t_transient=0.5)
    assert m["law_at_end"] and not m["fly_away"] and m["max_error_late"] < 0.3


def test_bad_allocation_is_one_line():
    from rotorpy.vehicles.hummingbird_params import quad_params as hb
    with pytest.raises(ParameterError, match="allocation"):
        RotorPyController(Controller(vehicle_params(hb, 200.0), sample_rate=200.0), hb, allocation="pid")
    with pytest.raises(ParameterError, match="needs quad_params"):
        RotorPyController(Controller(vehicle_params(hb, 200.0), sample_rate=200.0))


def _circle(f, **kw):
    from rotorpy.trajectories.circular_traj import ThreeDCircularTraj
    return ThreeDCircularTraj(center=np.zeros(3), radius=np.array([1.0, 1.0, 0.0]), freq=np.array([f, f, f]), **kw)


def test_beyond_the_envelope_warns_and_recovery_keeps_the_crazyflie_on_the_circle():
    """A 0.3 Hz circle asks for 3.55 m/s^2, 2.8 times the Crazyflie's envelope (1.26): a warning at
    set-up; without recovery the first saturated step (0.12 s) ends the law for good; with it the
    saturated law follows the circle (43 mm at most from 5 s to 10 s, SE3 107 mm: README).  On that
    infeasible schedule the integral action (on by default) integrates the persistent lag for a
    push: 745 mm at most in the last 0.5 s of 5 s with for_vehicle's lag margin (439 mm without
    the margin; 56 mm without the integral action) (bounded, no hold);
    fly()'s default time scaling re-times the circle and the path error is 9 mm."""
    from rotorpy.vehicles.crazyflie_params import quad_params as cf
    rate = 500.0
    out = {}
    for rec, seconds, ia, ts in ((False, 0.6, False, False), (True, 5.0, False, False), ("ia", 5.0, True, False),
                                 ("timed", 5.0, True, None)):
        ctl = RotorPyController(Controller(vehicle_params(cf, rate, integral_action=ia), backend="c", sample_rate=rate,
                                           recovery=bool(rec)), cf)
        with pytest.warns(RuntimeWarning, match="beyond the envelope"):
            # on the circle's schedule, or re-timed (fly()'s default)
            res = fly(cf, ctl, _circle(0.3), seconds, rate, **({} if ts is None else {"time_scaling": ts}))
        assert res["checks"]["beyond_envelope"] and res["checks"]["max_reference_acceleration"] > 3.5
        out[rec] = flight_metrics(res, cf, t_transient=seconds - 0.5)
    assert out[False]["health"].startswith("F_saturation") and not out[False]["law_at_end"]
    assert out[True]["saturated_fraction"] > 0.1 and out[True]["hold_fraction"] == 0
    assert out[True]["max_error_late"] < 0.1 and not out[True]["fly_away"]
    assert out["ia"]["hold_fraction"] == 0 and out["ia"]["max_error_late"] < 1.0 and not out["ia"]["fly_away"]
    assert out["timed"]["hold_fraction"] == 0 and out["timed"]["path_error_late"] < 0.03


def test_forgotten_yaw_setting_is_one_error_and_yaw_true_sets_both():
    from rotorpy.vehicles.hummingbird_params import quad_params as hb
    rate = 200.0
    ctl = RotorPyController(Controller(vehicle_params(hb, rate), sample_rate=rate), hb)
    with pytest.raises(ParameterError, match="yaw_tracking"):
        fly(hb, ctl, _circle(0.15, yaw_bool=True), 0.1, rate)
    p = vehicle_params(hb, rate, yaw=True)
    assert p.yaw_tracking == 1 and p.shortest_rotation == 1
    assert p.c2_yaw_ratio != 1 and "c2_yaw_ratio" in p.derivation
    ignoring = RotorPyController(Controller(vehicle_params(hb, rate), sample_rate=rate), hb, ignore_yaw=True)
    assert fly(hb, ignoring, _circle(0.15, yaw_bool=True), 0.05, rate)["exit"].name == "TIMEOUT"


def test_fly_options_wind_noise_heading_rest_and_mismatch():
    """Take-off from rotors at rest with a 90 deg heading error, a 1 m/s wind and a vehicle 20 %
    heavier than the controller's: within 5 cm after 3 s; motion-capture noise reaches the law."""
    from rotorpy.trajectories.hover_traj import HoverTraj
    from rotorpy.vehicles.hummingbird_params import quad_params as hb
    from tpv_sym.integrations.rotorpy import perturbed
    rate = 200.0
    ctl = RotorPyController(Controller(vehicle_params(hb, rate), backend="c", sample_rate=rate, recovery=True), hb)
    heavy = perturbed(hb, mass_scale=1.2)
    assert heavy["mass"] == pytest.approx(1.2 * hb["mass"]) and hb["mass"] != heavy["mass"]
    res = fly(heavy, ctl, HoverTraj(x0=np.zeros(3)), 4.0, rate, wind=[1.0, 0.0, 0.0], yaw0=np.pi / 2,
              rotor_start="rest")
    assert np.all(res["state"]["rotor_speeds"][0] == 0) and np.allclose(res["state"]["wind"][5], [1, 0, 0])
    m = flight_metrics(res, heavy, t_transient=3.0)
    assert not m["fly_away"] and m["max_error_late"] < 0.05 and m["law_at_end"]
    assert np.isfinite(m["command_rate"]) and m["estimates_max"] < 10
    noisy = [fly(hb, ctl, HoverTraj(x0=np.zeros(3)), 0.1, rate, noise="mocap", seed=s) for s in (1, 1, 2)]
    thrust = [np.asarray(r["control"]["cmd_thrust"]) for r in noisy]
    assert np.array_equal(thrust[0], thrust[1]) and not np.array_equal(thrust[0], thrust[2])   # seeded noise
    with pytest.raises(ParameterError, match="rotor_start"):
        fly(hb, ctl, HoverTraj(x0=np.zeros(3)), 0.1, rate, rotor_start="spinning")
    with pytest.raises(ParameterError, match="noise"):
        fly(hb, ctl, HoverTraj(x0=np.zeros(3)), 0.1, rate, noise="lots")


def test_rotor_lag_compensation_makes_a_first_order_rotor_follow_faster():
    """First-order rotors (tau_m, zero-order hold at Ts, exact): with the compensation a step of
    the wanted speed is followed with tau_f, x_k = w (1 - exp(-k Ts/tau_f)); a command clipped at
    the rotor limit updates the model with the clipped value, so nothing winds up."""
    from tpv_sym.integrations.rotorpy import LEAD_GAIN, RotorLagCompensation, _lag_compensation
    tau_m, tau_f, Ts = 0.072, 0.018, 0.005
    a = np.exp(-Ts / tau_m)

    def follow(comp, w, n):
        rotor, out = np.full(4, 1000.0), []
        comp.reset(rotor)
        for _ in range(n):
            rotor = a * rotor + (1 - a) * comp(w)
            out.append(rotor.copy())
        return np.array(out)
    k = np.arange(1, 41)
    x = follow(RotorLagCompensation(tau_m, tau_f, Ts), np.full(4, 1100.0), 40)
    assert np.allclose(x[:, 0], 1000 + 100 * (1 - np.exp(-k * Ts / tau_f)), rtol=0, atol=1e-9)
    plain = 1000 + 100 * (1 - a ** k)                       # without it: tau_m
    assert x[8, 0] - 1000 > 80 > plain[8] - 1000            # 90 % of the step after 9 samples, against 46 %
    clipped = RotorLagCompensation(tau_m, tau_f, Ts, 0.0, 1050.0)
    xc = follow(clipped, np.full(4, 1040.0), 200)
    assert np.all(xc <= 1050.0 + 1e-9) and abs(xc[-1, 0] - 1040.0) < 1e-6 and abs(clipped.x[0] - 1040.0) < 1e-6
    from rotorpy.vehicles.crazyflie_params import quad_params as cf
    from rotorpy.vehicles.hummingbird_params import quad_params as hb
    auto = _lag_compensation("auto", cf, 1 / 200.0)
    assert auto.tau_f == pytest.approx(cf["tau_m"] / LEAD_GAIN)
    assert _lag_compensation("auto", hb, 1 / 200.0) is None          # tau_m = 5 ms <= 2 Ts: nothing to gain
    assert _lag_compensation(None, cf, 1 / 200.0) is None and _lag_compensation(0.0, cf, 1 / 200.0) is None
    with pytest.raises(ParameterError, match="lag_compensation"):
        _lag_compensation("fast", cf, 1 / 200.0)
    with pytest.raises(ParameterError, match="lag_compensation"):
        RotorPyController(Controller(vehicle_params(cf, 200.0), sample_rate=200.0), cf, allocation="rotorpy",
                          lag_compensation=0.01)


def test_lag_compensation_settles_the_crazyflie_hover():
    """RotorPy's Crazyflie (tau_m = 72 ms at omega_att = 1/tau_m) hovering from the offset: without
    the compensation its rotor commands keep oscillating (the README's 2.4 Hz); with it (and the
    derivation told so) they settle, and the position with them."""
    from rotorpy.trajectories.hover_traj import HoverTraj
    from rotorpy.vehicles.crazyflie_params import quad_params as cf
    rate, out = 200.0, {}
    for lag in (None, "auto"):
        ctl = RotorPyController(Controller(vehicle_params(cf, rate, lag_compensation=lag), backend="c",
                                           sample_rate=rate), cf, lag_compensation=lag)
        assert (ctl.lag_compensation is None) == (lag is None)
        res = fly(cf, ctl, HoverTraj(x0=np.zeros(3)), 6.0, rate, x0=[0.5, -0.5, 0.3])
        late = res["time"] >= 4.0
        cmd = np.asarray(res["control"]["cmd_motor_speeds"])[late]
        e = np.linalg.norm(res["state"]["x"][late], axis=1)
        out[lag] = (np.mean(np.abs(np.diff(cmd, axis=0))) * rate, np.sqrt(np.mean(e ** 2)))
    assert out["auto"][0] < out[None][0] / 3            # command rate from t = 4 s
    assert out["auto"][1] < out[None][1]                # and the error


def test_time_scaling_auto_keeps_the_hummingbird_on_a_circle_at_twice_its_envelope():
    """A circle at twice the envelope: fly(time_scaling="auto") turns the time scaling on (the
    pre-flight check finds it beyond), the reference is re-timed (a lag, flat_tau), and the vehicle
    stays near the path (README: 3.5 mm RMS from the path over 5-10 s; it flew away without).  6 s:
    the gated integral action approaches the path more slowly than the ungated windup pushed it
    (68 mm from the path over 2-4 s; the family's beyond case 1.4 mm over 5-10 s)."""
    import math
    from rotorpy.vehicles.hummingbird_params import quad_params as hb
    from tpv_sym.flight.envelope import envelope
    rate = 200.0
    p = vehicle_params(hb, rate)
    f = math.sqrt(2.0 * envelope(p)) / (2 * math.pi)
    ctl = RotorPyController(Controller(p, backend="c", sample_rate=rate, recovery=True), hb)
    with pytest.warns(RuntimeWarning, match="flown time-scaled"):
        res = fly(hb, ctl, _circle(f), 6.0, rate, time_scaling="auto")
    m = flight_metrics(res, hb, t_transient=3.0)
    assert ctl.controller.time_scaling is not None and res["checks"]["acceleration_ratio"] > 1.9
    assert "flat_tau" in res and 0.2 < m["lag_end"] < 6.0 * 0.8
    assert not m["fly_away"] and m["path_error_late"] < 0.05 and m["scaled_error_late"] < 0.1
    assert m["rms_error_late"] > m["path_error_late"]                 # behind the schedule, on the path
    inside = RotorPyController(Controller(p, backend="c", sample_rate=rate), hb)
    fly(hb, inside, _circle(0.15), 0.05, rate, time_scaling="auto")
    assert inside.controller.time_scaling is None


def test_path_distance_is_the_distance_to_the_polyline():
    from tpv_sym.integrations.rotorpy import path_distance
    path = np.array([[0.0, 0, 0], [1, 0, 0], [1, 1, 0]])
    pts = np.array([[0.5, 0.2, 0], [1.3, 0.5, 0], [2, 2, 0], [0.5, 0, 1]])
    assert np.allclose(path_distance(pts, path), [0.2, 0.3, math.sqrt(2), 1.0])


@pytest.mark.parametrize("vehicle", ["crazyflie", "crazyfliebrushless", "hummingbird", "px4_sihsim_quadx"])
def test_rotor_drag_ned_is_rotorpys_own_drag_at_hover(vehicle):
    """rotor_drag_ned against RotorPy's own wrench (Multirotor.compute_body_wrench, aero on) at hover rotor
    speeds, level, no body rates: the central difference of the force over a small body airspeed along x
    and z, per unit mass, is -D_xy and -D_z (the odd quadratic parasitic drag c_D |v| v is below 1e-6 of
    it at 0.01 mm/s; the translational lift k_h v^2 is even and cancels)."""
    import importlib

    from rotorpy.vehicles.multirotor import Multirotor

    from tpv_sym.integrations.rotorpy import hover_rotor_speed, rotor_drag_ned
    qp = importlib.import_module(f"rotorpy.vehicles.{vehicle}_params").quad_params
    body = Multirotor(qp, aero=True)
    w = np.full(qp["num_rotors"], hover_rotor_speed(qp))
    h = 1e-5

    def slope(axis):
        e = np.zeros(3)
        e[axis] = h
        return -(body.compute_body_wrench(np.zeros(3), w, e)[0][axis]
                 - body.compute_body_wrench(np.zeros(3), w, -e)[0][axis]) / (2 * h * qp["mass"])
    D_xy, D_z = rotor_drag_ned(qp)
    assert D_xy == pytest.approx(slope(0), rel=1e-6, abs=1e-6) and D_xy == pytest.approx(slope(1), rel=1e-6, abs=1e-6)
    assert D_z == pytest.approx(slope(2), rel=1e-6, abs=1e-6)
    assert (D_xy > 0.1) == (vehicle != "px4_sihsim_quadx")        # the PX4 SIH file has no rotor drag


def test_vehicle_params_turns_the_drag_extension_on_from_the_vehicle_file():
    """vehicle_params(drag=True) (default) sets drag_ned_xy, drag_ned_z = rotor_drag_ned and changes no other
    field; drag=False and a file without rotor drag (PX4 SIH) give the Params without the extension."""
    from rotorpy.vehicles.crazyfliebrushless_params import quad_params as bcf
    from rotorpy.vehicles.px4_sihsim_quadx_params import quad_params as px4

    from tpv_sym.integrations.rotorpy import rotor_drag_ned
    on, off = vehicle_params(bcf, 200.0), vehicle_params(bcf, 200.0, drag=False)
    assert (on.drag_ned_xy, on.drag_ned_z) == rotor_drag_ned(bcf) and (off.drag_ned_xy, off.drag_ned_z) == (0, 0)
    assert on.replace(drag_ned_xy=0.0, drag_ned_z=0.0).to_dict() == off.to_dict()
    assert vehicle_params(px4, 200.0).to_dict() == vehicle_params(px4, 200.0, drag=False).to_dict()
    assert "drag_ned_xy" not in vehicle_params(px4, 200.0).derivation
    with pytest.raises(ParameterError) as e:
        vehicle_params(bcf, 200.0, drag=2)
    assert e.value.parameter == "drag"
