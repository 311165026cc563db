"""Reference time scaling (tpv_sym/model/time_scaling.py, flight/time_scaling.py, generated/tpv_time_scaling.c)
and the pre-flight envelope check (flight/envelope.py)."""
import ctypes
import math
import warnings

import casadi as ca
import numpy as np
import pytest

from tpv_sym import Controller, ParameterError, Params
from tpv_sym.flight.envelope import check_reference, envelope
from tpv_sym.flight.time_scaling import TimeScaler, TimeScaling
from tpv_sym.layout import REF, TIME_SCALING
from tpv_sym.model.reference import Reference, helix
from tpv_sym.model.time_scaling import ACC_SHARE, time_scaling_function
from tpv_sym.sim.run import initial_state

from c_build import compile_shared

A, V, J, P = REF.slice("a_d"), REF.slice("v_d"), REF.slice("j_d"), REF.slice("p_d")


def circle(radius=1.0, w=2.0, yaw_rate=0.0):
    t = ca.SX.sym("t")
    return Reference(ca.vertcat(radius * ca.cos(w * t), radius * ca.sin(w * t), 0), t, "circle",
                     psi_d=yaw_rate * t)


def test_inside_the_envelope_the_reference_is_handed_on_bit_for_bit():
    f = time_scaling_function()
    ref_tau = np.asarray(helix().function(3.0)).ravel()
    ref, ts_next, s_target, _ = f(ref_tau, [0.0, 1.0, 0.0], 0.5, [8.5, 0.2, 0.8, 4.0], 1e-3)
    assert np.array_equal(np.asarray(ref).ravel(), ref_tau)
    assert np.array_equal(np.asarray(ts_next).ravel(), [0.0, 1.0, 0.0]) and float(s_target) == 1.0


def test_the_target_falls_with_the_acceleration_and_with_F_near_its_box():
    f = time_scaling_function()
    ref_tau = np.asarray(circle(1.0, 2.0).function(0.3)).ravel()        # ||a|| = 4
    par = [2.0, 0.2, 0.8, 4.0]
    target = lambda r: float(f(ref_tau, [0.0, 1.0, 0.0], r, par, 1e-3)[2])
    assert math.isclose(target(0.0), math.sqrt(ACC_SHARE * 2.0 / 4.0))
    assert target(0.9) < target(0.0) and math.isclose(target(1.0), 0.2)      # at the box: s_min
    assert target(0.8) == target(0.0)


def _run(ref, settings, n, Ts=1e-3, F_ratio=0.0):
    sc = TimeScaler(settings, Ts)
    out, lags = [], []
    for k in range(n):
        t = k * Ts
        out.append(sc.step(np.asarray(ref.function(t - sc.lag)).ravel(), F_ratio))
        lags.append(sc.lag)
    return np.array(out), np.array(lags)


def test_the_scaled_reference_is_a_re_timing_of_the_path_with_consistent_derivatives():
    """Along the run the law's v, a, j are the time derivatives of the law's p, v, a (forward
    differences, O(Ts)), the scaled acceleration settles within a_max, and p stays on the circle."""
    Ts = 1e-3
    ref = circle(1.0, 2.0, yaw_rate=0.5)                             # ||a|| = 4 m/s^2, 2 times a_max
    out, lags = _run(ref, TimeScaling(a_max=2.0, omega_s=3.0), 4000, Ts)
    for hi, lo in ((P, V), (V, A), (A, J)):
        d = np.diff(out[:, hi], axis=0) / Ts
        assert np.max(np.abs(d - out[:-1, lo])) < 0.02 * max(1.0, np.max(np.abs(out[:, lo])))
    psi, dpsi = out[:, REF.index("psi_d")], out[:, REF.index("psi_d_dot")]
    assert np.max(np.abs(np.diff(psi) / Ts - dpsi[:-1])) < 1e-3
    assert np.allclose(np.linalg.norm(out[:, P][:, :2], axis=1), 1.0)
    late = np.linalg.norm(out[2000:, A], axis=1)
    assert np.max(late) <= 2.0 * (1 + 1e-9) and np.max(late) > 0.75 * 2.0     # within a_max, not far below
    assert np.all(np.diff(lags) >= -1e-15) and lags[-1] > 0.5                 # arrives late, never early


def test_s_never_leaves_its_interval_and_comes_back_to_one():
    ref = circle(1.0, 2.0)
    sc = TimeScaler(TimeScaling(a_max=2.0, omega_s=20.0), 1e-3)
    ss = []
    for k in range(3000):                                          # F at its box, then well inside
        sc.step(np.asarray(ref.function(k * 1e-3 - sc.lag)).ravel(), 1.0 if k < 1500 else 0.0)
        ss.append(sc.s)
    ss = np.array(ss)
    assert np.all((ss >= 0.2) & (ss <= 1.0)) and ss[:1500].min() < 0.75
    hover = TimeScaler(TimeScaling(a_max=2.0, omega_s=20.0), 1e-3)
    hover.state[TIME_SCALING.index("s")] = 0.3
    for _ in range(3000):
        hover.step(np.zeros(REF.size), 0.0)
    assert hover.s == 1.0


def test_generated_c_equals_casadi(tmp_path):
    lib = ctypes.CDLL(str(compile_shared(tmp_path)))
    fn = lib.tpv_time_scaling_step
    fn.restype = ctypes.c_int
    f = time_scaling_function()
    rng = np.random.default_rng(3)
    D = ctypes.POINTER(ctypes.c_double)
    for _ in range(200):
        ref_tau = rng.normal(size=REF.size) * rng.choice([0.1, 1, 10])
        ts = np.array([abs(rng.normal()), rng.uniform(0.2, 1), rng.normal() * 0.1])
        F_ratio, par, Ts = rng.uniform(0, 1.2), np.array([rng.uniform(0.5, 5), 0.2, 0.8, rng.uniform(0.5, 5)]), 2e-3
        ref, ts_next, s_target, _ = (np.asarray(v).ravel() for v in f(ref_tau, ts, F_ratio, par, Ts))
        c_ref, c_ts, c_st = np.zeros(REF.size), ts.copy(), ctypes.c_double(0)
        assert fn(ref_tau.ctypes.data_as(D), c_ts.ctypes.data_as(D), ctypes.c_double(F_ratio),
                  par.ctypes.data_as(D), ctypes.c_double(Ts), c_ref.ctypes.data_as(D), ctypes.byref(c_st)) == 0
        assert np.allclose(c_ref, ref, rtol=1e-12, atol=1e-12) and np.allclose(c_ts, ts_next, rtol=1e-12, atol=1e-15)
        assert math.isclose(c_st.value, float(s_target[0]), rel_tol=1e-12)


def test_controller_with_time_scaling_flies_the_paper_case_unchanged():
    """Section 5's helix is far inside the envelope: Controller(time_scaling=True) gives the same bits."""
    x = initial_state(9)
    off, on = Controller(Params(), sample_rate=1000.0), Controller(Params(), sample_rate=1000.0, time_scaling=True)
    assert on.time_scaling == TimeScaling.for_params(Params()) and off.time_scaling is None
    for k in range(300):
        a, b = off.step(k * 1e-3, x, helix()), on.step(k * 1e-3, x, helix())
        assert a[0] == b[0] and np.array_equal(a[1], b[1])
    tel = on.telemetry
    assert tel["s"] == 1.0 and tel["lag"] == 0.0 and tel["tau"] == 0.299 and tel["envelope_ratio"] < 0.05


def test_controller_time_scaling_needs_a_reference_in_time_and_valid_settings():
    ctl = Controller(Params(), sample_rate=1000.0, time_scaling=True)
    with pytest.raises(ParameterError, match="needs the reference as a function of time"):
        ctl.step(0.0, initial_state(9), np.zeros(REF.size))
    assert ctl.step(0.0, initial_state(9), lambda tau: np.asarray(helix().function(tau)).ravel())[0] > 0
    for bad in ({"s_min": 0.0}, {"F_on": 1.0}, {"a_max": -1.0}, {"omega_s": math.inf}):
        with pytest.raises(ParameterError, match="time_scaling." + next(iter(bad))):
            TimeScaling.for_params(Params(), **bad)
    with pytest.raises(ParameterError, match="time_scaling"):
        Controller(Params(), time_scaling="yes")
    ctl.set_time_scaling(False)
    assert ctl.time_scaling is None and "s" not in ctl.telemetry


def test_check_reference_warns_once_with_what_to_do():
    p = Params.for_vehicle(0.5, 0.2, (2.3e-3, 2.3e-3, 4e-3), 30.0, 200.0)     # a Hummingbird-like vehicle
    env = envelope(p)
    w = math.sqrt(2.0 * env / 1.0)                                            # a circle at twice the envelope
    ctl = Controller(p, sample_rate=200.0)
    with pytest.warns(RuntimeWarning) as rec:
        out = ctl.check_reference(circle(1.0, w), 5.0, name="the circle")
    assert len(rec) == 1
    msg = str(rec[0].message)
    assert "\n" not in msg and "the circle" in msg and "2.00 times" in msg
    assert "time_scaling=True" in msg and "um_cap=" in msg
    assert out["beyond_envelope"] and math.isclose(out["acceleration_ratio"], 2.0, rel_tol=1e-6)
    assert math.isclose(out["time_scale"], math.sqrt(0.5), rel_tol=1e-6)
    assert ctl.telemetry["reference_check"] is out
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        inside = check_reference(p, circle(1.0, math.sqrt(0.5 * env)), 5.0)
    assert not inside["beyond_envelope"] and inside["message"] == ""
    with pytest.raises(ParameterError, match="reference"):
        check_reference(p, 3.0, 1.0)
