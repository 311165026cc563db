"""Fault probes of the newest surfaces, as a user would hit them (tests/README.md, "Reliability cases"):
bad noise for Params.for_vehicle, bad references for the pre-flight check, the reference time
scaling (Function and generated C) with bad settings, a corrupted state and non-finite references;
Params.for_vehicle's switches, max_yaw_moment and an attitude bandwidth that underflows; RotorPy
quad_params dicts with missing or bad keys; crazyflow's sample rate; examples/flight_family.py's
journal and its crazyflow rows' estimate bound; the generated C's check of par (tpv_par_check,
tpv_supervisor_step alone) and its Python mirror; the adapters' shared rules and the options they
would ignore; the PX4 glue's layout; the controller FMU's sample time and b_hat(0)."""
import ctypes
import json
import math
import re
import sys
from pathlib import Path

import numpy as np
import pytest

from tpv_sym import ParameterError, Params
from tpv_sym.flight.envelope import check_reference
from tpv_sym.flight.time_scaling import TimeScaling
from tpv_sym.layout import REF
from tpv_sym.model.supervisor import OMEGA_MAX
from tpv_sym.model.time_scaling import time_scaling_function

from c_build import compile_shared
from float_build import gcc_available

VEHICLE = dict(mass=0.5, mass_uncertainty=0.2, J=(3.65e-3, 3.68e-3, 7.03e-3), max_thrust=2.5 * 0.5 * 9.81,
               sample_rate=500.0)


# ---- Params.for_vehicle(noise=...) -----------------------------------------------------------
@pytest.mark.parametrize("noise, max_moment, match", [
    ({1: 0.1, "x": 0.2}, 0.01, r"noise: unknown key 'x'"),                  # keys of mixed types: not a TypeError
    ({"attitude": -1.0}, 0.01, r"noise\['attitude'\]: must be a finite number >= 0"),
    ({"rate": math.nan}, 0.01, r"noise\['rate'\]: must be a finite number >= 0"),
    ({"position": 1e300}, 0.01, r"noise: \(position 1e\+300\) leaves no translational bandwidth of at least 0.01"),
    ({"velocity": 1e9}, 0.01, r"leaves no translational bandwidth"),
    ({"attitude": 1e6}, 0.01, r"leaves no attitude bandwidth"),
    ({"attitude": 0.01}, 1e-300, r"leaves no attitude bandwidth"),          # was a ZeroDivisionError
    ({"attitude": 0.01}, None, r"max_moment: is needed with noise"),
])
def test_bad_noise_is_one_line(noise, max_moment, match):
    with pytest.raises(ParameterError, match=match) as e:
        Params.for_vehicle(**VEHICLE, noise=noise, max_moment=max_moment)
    assert "\n" not in str(e.value)


def test_mocap_sized_noise_still_derives():
    p = Params.for_vehicle(**VEHICLE, noise={"position": 5e-4, "velocity": 5e-3, "attitude": 5e-3, "rate": 5e-2},
                           max_moment=0.02)
    assert p.k1 > 0 and p.derivation["omega_translational"][0] >= 0.01


# ---- Params.for_vehicle's switches, max_yaw_moment, an underflowing attitude bandwidth --------------
_NOISE = {"position": 5e-4, "velocity": 5e-3, "attitude": 5e-3, "rate": 5e-2}


@pytest.mark.parametrize("name, value", [(n, v) for n in ("theta_clip", "pole_lag_margin", "estimate_bounds", "yaw",
                                                       "yaw_axis_gains", "integral_action", "integral_gate",
                                                       "theta_gate", "mu1_dead_zone", "pair_damping")
                                          for v in ("no", math.nan, None, 2, 0.5)
                                          if (n, v) not in (("yaw_axis_gains", None), ("integral_action", None),
                                                            ("mu1_dead_zone", None))])
def test_for_vehicle_switches_are_true_or_false(name, value):
    """theta_clip="no" or NaN turned the variant on (truthy), None turned it off, silently; now one line.
    (integral_action and integral_gate: the same, "yes" / NaN / 2 turned the integral action or its
    gate on, found after the others; None is integral_action's default.)"""
    kw = {"noise": _NOISE, "max_moment": 0.02} if name == "pole_lag_margin" else {}
    with pytest.raises(ParameterError, match=rf"^{name}: must be True or False, got ") as e:
        Params.for_vehicle(**VEHICLE, motor_time_constant=0.02, **kw, **{name: value})
    assert "\n" not in str(e.value)


@pytest.mark.parametrize("kw, match", [({"leak_time": "20"}, r"^leak_time: must be a finite number > 0 \(s\)"),
                                       ({"kappa_floor": "x"}, r"^kappa_floor: must be a fraction in \[0, 1\)"),
                                       ({"J": "abc"}, r"^J: must be 3 numbers")])
def test_for_vehicle_string_inputs_are_one_line(kw, match):
    """leak_time="20" and kappa_floor="x" were a TypeError ('>' between str and int), J="abc" a
    ValueError (float('a')); now one line naming the input."""
    with pytest.raises(ParameterError, match=match):
        Params.for_vehicle(**{**VEHICLE, **kw})


def test_for_vehicle_switches_take_bools_and_0_or_1():
    on, off = (Params.for_vehicle(**VEHICLE, theta_clip=v) for v in (np.True_, 0))
    assert on.theta_clip == 1.0 and off.theta_clip == 0.0


@pytest.mark.parametrize("kw, name", [({"max_yaw_moment": 0.01}, "max_yaw_moment"),
                                      ({"max_yaw_moment": "x"}, "max_yaw_moment"),
                                      ({"max_yaw_moment": math.nan}, "max_yaw_moment"),
                                      ({"max_moment": 0.02}, "max_moment")])
def test_noise_rule_inputs_without_noise_are_refused(kw, name):
    """max_yaw_moment (or max_moment) without noise= was ignored, whatever its value ('x', NaN)."""
    with pytest.raises(ParameterError, match=rf"^{name}: is used only with noise="):
        Params.for_vehicle(**VEHICLE, **kw)


@pytest.mark.parametrize("kw, name", [({"motor_time_constant": 1e300}, "motor_time_constant"),
                                      ({"motor_time_constant": 0.02, "lag_uncertainty": 1e300}, "lag_uncertainty")])
def test_an_attitude_bandwidth_whose_gains_underflow_names_its_input(kw, name):
    """tau_m = 1e300 s or lag_uncertainty = 1e300 said "kq: must be > 0, got 0.0", a parameter the user
    never gave; now the input that set omega_att."""
    with pytest.raises(ParameterError, match=rf"^{name}: leaves an attitude bandwidth of .* is 0 in double"):
        Params.for_vehicle(**VEHICLE, **kw)


# ---- RotorPy quad_params dicts -------------------------------------------------------------------
_QUAD = {"mass": 0.5, "Ixx": 3.65e-3, "Iyy": 3.68e-3, "Izz": 7.03e-3, "num_rotors": 4, "k_eta": 5.57e-06,
         "k_m": 1.36e-07, "rotor_speed_min": 0.0, "rotor_speed_max": 1500.0, "tau_m": 0.005,
         "rotor_pos": {f"r{i}": np.array([0.17 * math.cos(a), 0.17 * math.sin(a), 0.0])
                       for i, a in enumerate(np.arange(4) * math.pi / 2 + math.pi / 4)}}
_GONE = object()


_BAD_QUADS = [({"k_m": _GONE}, "k_m"), ({"k_eta": _GONE}, "k_eta"), ({"num_rotors": 0}, "num_rotors"),
              ({"num_rotors": 4.5}, "num_rotors"), ({"k_eta": 0.0}, "k_eta"), ({"k_m": -1e-8}, "k_m"),
              ({"k_m": "x"}, "k_m"), ({"rotor_speed_min": 2000.0}, "rotor_speed_min"), ({"mass": math.nan}, "mass"),
              ({"rotor_pos": {"r0": [0, 0]}}, "rotor_pos"), ({"tau_m": "x"}, "tau_m")]


@pytest.mark.parametrize("change, key, call", [
    (c, k, call) for c, k in _BAD_QUADS for call in ("max_moment", "max_yaw_moment", "vehicle_params")
    if not (call == "max_moment" and k == "k_m") and not (call == "max_yaw_moment" and k == "rotor_pos")
    and not (call == "vehicle_params" and c == {"k_m": _GONE})])      # keys the call does not read / needs
def test_bad_rotorpy_quad_params_are_one_line(change, key, call):
    """A quad_params dict without k_m or k_eta, with zero rotors or a string k_m: KeyError,
    ZeroDivisionError, TypeError or a negative / NaN max_yaw_moment before; now one line naming the key.
    (vehicle_params without k_m stays valid: the yaw rule is off, tests/test_vehicles.py.)"""
    from tpv_sym.integrations import rotorpy as R
    name = f"quad_params[{key!r}]"
    q = {k: v for k, v in _QUAD.items() if change.get(k, v) is not _GONE}
    q.update({k: v for k, v in change.items() if v is not _GONE})
    f = {"max_moment": R.max_moment, "max_yaw_moment": R.max_yaw_moment,
         "vehicle_params": lambda q: R.vehicle_params(q, 200.0, noise="mocap")}[call]
    with pytest.raises(ParameterError, match=rf"^{re.escape(name)}: ") as e:
        f(q)
    assert "\n" not in str(e.value)


def test_quad_params_that_is_not_a_dict_is_one_line():
    from tpv_sym.integrations.rotorpy import vehicle_params
    with pytest.raises(ParameterError, match=r"^quad_params: must be a RotorPy vehicle dict"):
        vehicle_params([1, 2], 200.0)


@pytest.mark.parametrize("quad, tau_f, says", [({"tau_m": None}, 0.01, "needs the rotors' tau_m > 0"),
                                                ({"tau_m": 0.0}, 0.01, "needs the rotors' tau_m > 0"),
                                                ({"tau_m": 0.005}, 0.01, "must be < the rotors' tau_m = 0.005 s"),
                                                ({"tau_m": 0.005}, 1e9, "must be < the rotors' tau_m")])
def test_an_explicit_lag_compensation_that_cannot_act_is_refused(quad, tau_f, says):
    """lag_compensation = tau_f [s] with no rotor time constant, or tau_f >= tau_m: the compensation was
    dropped silently (for_vehicle then derived for uncompensated rotors while the user asked for a
    compensation); now one line.  "auto" and 0 still mean none where there is nothing to compensate."""
    from tpv_sym.integrations.rotorpy import compensated_lag, vehicle_params
    q = {**_QUAD, **quad}
    with pytest.raises(ParameterError, match=rf"^lag_compensation: .*{re.escape(says)}"):
        vehicle_params(q, 200.0, lag_compensation=tau_f)
    assert compensated_lag("auto", q, 1 / 200.0) is None and compensated_lag(0.0, q, 1 / 200.0) is None
    with pytest.raises(ParameterError, match=r"^quad_params\['tau_m'\]"):
        compensated_lag("auto", {"tau_m": "x"}, 1 / 200.0)                    # a ValueError before


@pytest.mark.parametrize("change, name, says", [
    ({"mass": 6.0}, "mass", "needs a hover thrust mass g = 58.86 N, not below the rotors' maximum"),
    ({"mass": 50.13 / 9.81}, "mass", "not below the rotors' maximum"),                  # hover at the limit
    ({"rotor_speed_min": 1400.0}, "rotor_speed_min", "minimum thrust num_rotors k_eta rotor_speed_min^2 = 43.67 N")])
@pytest.mark.parametrize("call", ["max_moment", "max_yaw_moment", "vehicle_params", "vehicle_params noise"])
def test_a_hover_thrust_outside_the_rotor_range_names_the_input(change, name, says, call):
    """A quad_params whose hover thrust is at or beyond the rotors' maximum, or below their minimum:
    max_moment / max_yaw_moment returned 0 and vehicle_params(noise=) said "max_moment: must be a
    finite number > 0 (N m), got 0.0", a value the user never gave; without noise a minimum thrust
    above the weight derived silently.  Now one line naming the key and the condition."""
    from tpv_sym.integrations import rotorpy as R
    f = {"max_moment": R.max_moment, "max_yaw_moment": R.max_yaw_moment,
         "vehicle_params": lambda q: R.vehicle_params(q, 200.0),
         "vehicle_params noise": lambda q: R.vehicle_params(q, 200.0, noise="mocap")}[call]
    with pytest.raises(ParameterError, match=rf"^quad_params\['{name}'\]: .*{re.escape(says)}") as e:
        f({**_QUAD, **change})
    assert "\n" not in str(e.value)
    assert R.hover_force_margin(_QUAD) == pytest.approx(0.5 * 9.81 / 4)      # f_hover - f_min, f_min = 0


# ---- crazyflow's sample rate -------------------------------------------------------------------
@pytest.mark.parametrize("rate", [0, "500"])
def test_crazyflow_vehicle_params_bad_sample_rate_is_one_line(rate):
    """sample_rate = 0 was a ZeroDivisionError (1 / sample_rate before for_vehicle's check), "500" a
    TypeError; now checked first, before crazyflow (JAX) is imported."""
    from tpv_sym.integrations import crazyflow as cfm
    with pytest.raises(ParameterError, match=r"^sample_rate: must be a finite number > 0 \(Hz\)"):
        cfm.vehicle_params("cf2x_L250", rate)
    with pytest.raises(ParameterError, match=r"^rate: must be a finite number > 0 \(Hz\)"):
        cfm.fly("cf2x_L250", "stock", cfm.Hover(), 1.0, rate=rate)                # ZeroDivisionError in crazyflow


# ---- crazyflow's vehicle_params: a told lag without its compensation, bad noise ------------------
@pytest.mark.parametrize("kw, match", [
    ({"compensated_lag": 0.05, "lag_compensation": None},                     # accepted before: told a lag nothing makes
     r"^compensated_lag: is the time constant of fly\(\)'s rotor-lag compensation, which lag_compensation=None turns off"),
    ({"compensated_lag": 0.05, "lag_compensation": 0},
     r"^compensated_lag: .*lag_compensation=0 turns off"),
    ({"noise": -1e-3}, r"^noise: must be a finite number >= 0"),
    ({"noise": math.nan}, r"^noise: must be a finite number >= 0"),
    ({"noise": "mocap"}, r"^noise: must be None, a standard deviation >= 0"),   # RotorPy's word, not crazyflow's
    ({"noise": True}, r"^noise: must be None, a standard deviation >= 0"),
    ({"noise": [1e-3]}, r"^noise: must be None, a standard deviation >= 0"),
    ({"noise": {"pos": 1e-3}}, r"^noise: unknown key 'pos' \(known: position, velocity, attitude, rate\)"),
    ({"noise": {"rate": -1.0}}, r"^noise\['rate'\]: must be a finite number >= 0"),
])
def test_crazyflow_vehicle_params_contradiction_and_bad_noise_are_one_line(kw, match):
    """ParameterError (the CLI's one line and exit code 2), checked before crazyflow (JAX) is imported;
    fly() takes the same noise (noise_sigmas)."""
    from tpv_sym.integrations import crazyflow as cfm
    with pytest.raises(ParameterError, match=match) as e:
        cfm.vehicle_params("cf2x_L250", 500.0, **kw)
    assert "\n" not in str(e.value)
    if "noise" in kw:
        with pytest.raises(ParameterError, match=match):
            cfm.fly("cf2x_L250", "stock", cfm.Hover(), 1.0, noise=kw["noise"])


def test_crazyflow_noise_sigmas():
    from tpv_sym.integrations.crazyflow import noise_sigmas
    assert noise_sigmas(None) is None and noise_sigmas(0) is None and noise_sigmas({"rate": 0.0}) is None
    assert noise_sigmas(1e-3) == dict.fromkeys(("position", "velocity", "attitude", "rate"), 1e-3)
    assert noise_sigmas({"attitude": 2e-3}) == {"position": 0.0, "velocity": 0.0, "attitude": 2e-3, "rate": 0.0}


# ---- check_reference -------------------------------------------------------------------------
def _const(v):
    return lambda t: np.full(REF.size, v)


@pytest.mark.parametrize("reference, kw, match", [
    (_const(math.nan), {}, r"reference: the reference is not finite at t = 0 s"),     # passed silently before
    (lambda t: np.full(REF.size, math.nan) if t == 0.5 else np.zeros(REF.size), {}, r"not finite at t = 0.5 s"),
    (_const(math.inf), {}, r"not finite"),                                                # ZeroDivisionError before
    (lambda t: ["a"] * REF.size, {}, r"a callable reference must return 15 numbers"),    # ValueError before
    (type("R", (), {"update": lambda self, t: {}})(), {}, r"update\(t\) must return RotorPy's flat outputs"),
    (_const(0.0), {"rate": math.nan}, r"rate: must be a finite number of Hz > 0"),       # ValueError before
    (_const(0.0), {"rate": -1.0}, r"rate: must be a finite number of Hz > 0"),           # 2 samples before
    (_const(0.0), {"t_final": 1e9}, r"t_final: .* samples, more than 1e\+07"),
])
def test_bad_references_are_one_line(reference, kw, match):
    kw = {"t_final": 1.0, **kw}
    with pytest.raises(ParameterError, match=match) as e:
        check_reference(Params(), reference, kw.pop("t_final"), warn=False, **kw)
    assert "\n" not in str(e.value)


def test_a_huge_reference_warns_without_dividing_by_zero():
    out = check_reference(Params(), _const(1e150), 1.0, warn=False)
    assert out["beyond_envelope"] and "times slower" in out["message"]


# ---- the time scaling: the Function and tpv_time_scaling_step -----------------------------------
def _ts(ref_tau, ts, F_ratio, par, Ts=1e-3):
    ref, nxt, s_target, ok = time_scaling_function()(ref_tau, ts, F_ratio, par, Ts)
    return np.asarray(ref).ravel(), np.asarray(nxt).ravel(), float(s_target), int(ok)


_REF = np.r_[np.zeros(3), np.ones(3), 20.0 * np.ones(3), np.zeros(6)]     # beyond the envelope
_PAR = TimeScaling.for_params(Params()).vector()


@pytest.mark.parametrize("par, Ts", [([0.0, 0.2, 0.8, 1.0], 1e-3), ([-1.0, 0.2, 0.8, 1.0], 1e-3),
                                     ([math.nan, 0.2, 0.8, 1.0], 1e-3), ([8.5, 0.0, 0.8, 1.0], 1e-3),
                                     ([8.5, 0.2, 1.0, 1.0], 1e-3), ([8.5, 0.2, 0.8, 0.0], 1e-3),
                                     ([8.5, 0.2, 0.8, math.inf], 1e-3), (list(_PAR), 0.0), (list(_PAR), math.nan)])
def test_time_scaling_with_bad_settings_hands_the_reference_on(par, Ts):
    """Settings outside TimeScaling.validate's domain (a_max = 0 froze s at 1, a negative a_max slowed
    to a meaningless target): ok = 0, ref = ref_tau, ts kept, s_target = 1."""
    ts = np.array([0.3, 0.7, 0.01])
    ref, nxt, s_target, ok = _ts(_REF, ts, 0.9, np.array(par), Ts)
    assert ok == 0 and np.array_equal(ref, _REF) and np.array_equal(nxt, ts) and s_target == 1.0


@pytest.mark.parametrize("ts", [[math.nan, 1.0, 0.0], [0.0, math.nan, 0.0], [0.0, 0.5, math.nan],
                                [math.inf, 1.0, 0.0], [0.0, 2.0, 0.0], [0.0, 0.0, 0.0]])
def test_time_scaling_recovers_from_a_corrupted_state(ts):
    """A non-finite entry of ts restarts it from (0, 1, 0) (a NaN lag stayed NaN for ever: tau = t - lag,
    so the reference was never finite again), and s outside [s_min, 1] is taken within it."""
    ref, nxt, _, ok = _ts(_REF, np.array(ts), 0.0, _PAR)
    assert ok == 1 and np.all(np.isfinite(nxt)) and np.all(np.isfinite(ref))
    assert _PAR[1] <= nxt[1] <= 1.0 and np.linalg.norm(ref[3:6]) <= np.linalg.norm(_REF[3:6]) + 1e-12


@pytest.mark.parametrize("entry", ["v_d", "a_d", "j_d"])
def test_time_scaling_state_stays_finite_on_a_non_finite_reference(entry):
    """NaN or inf in the reference: the law receives it (and reports non_finite) but the time scaling's
    state stays finite, so it goes on when the reference is finite again."""
    for bad in (math.nan, math.inf):
        r = _REF.copy()
        r[REF.slice(entry)] = bad
        ts = np.array([0.0, 1.0, 0.0])
        for _ in range(50):
            _, ts, _, _ = _ts(r, ts, 0.0, _PAR)
        assert np.all(np.isfinite(ts)) and _PAR[1] <= ts[1] <= 1.0


@pytest.mark.skipif(not gcc_available(), reason="gcc not installed")
def test_generated_time_scaling_step_returns_1_for_bad_settings(tmp_path):
    fn = ctypes.CDLL(str(compile_shared(tmp_path))).tpv_time_scaling_step
    fn.restype = ctypes.c_int
    D = ctypes.POINTER(ctypes.c_double)
    for par, code in ((_PAR, 0), (np.array([0.0, 0.2, 0.8, 1.0]), 1), (np.array([8.5, 0.2, 0.8, -1.0]), 1)):
        ts, ref, st = np.array([math.nan, 0.5, 0.0]), np.zeros(REF.size), ctypes.c_double(0)
        rc = fn(_REF.ctypes.data_as(D), ts.ctypes.data_as(D), ctypes.c_double(0.0), par.ctypes.data_as(D),
                ctypes.c_double(1e-3), ref.ctypes.data_as(D), ctypes.byref(st))
        assert rc == code
        want = _ts(_REF, np.array([math.nan, 0.5, 0.0]), 0.0, par)
        assert np.allclose(ref, want[0], rtol=1e-12) and np.array_equal(np.isnan(ts), np.isnan(want[1]))
        if code == 0:
            assert np.all(np.isfinite(ts))


# ---- tpv-sym codegen --params / verify --params with an unphysical file ---------------------------
@pytest.mark.parametrize("text, name", [("k1 = 1e300\n", "k1"), ("sigma1 = 1e-310\n", "sigma1")])
def test_codegen_refuses_values_the_float_build_cannot_hold(tmp_path, capsys, text, name):
    """k1 = 1e300 was written into generated/float/tpv_params.h as 1e300f (inf), sigma1 = 1e-310 as a
    float 0 (Phi1 (16) singular); now exit 2, one line, before any file is written; --real double
    still writes them (representable in double)."""
    from tpv_sym.cli.app import main
    f = tmp_path / "p.toml"
    f.write_text(text)
    assert main(["codegen", "--params", str(f), "--out", str(tmp_path / "gen")]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith(f"tpv-sym: error: {name}: ") and "not representable in the float build" in err
    assert "\n" not in err and not (tmp_path / "gen").exists()
    assert main(["codegen", "--params", str(f), "--out", str(tmp_path / "gen"), "--real", "float"]) == 2
    assert main(["codegen", "--params", str(f), "--out", str(tmp_path / "dbl"), "--real", "double"]) == 0


def test_verify_refuses_a_parameter_file_outside_the_laws_domain(tmp_path, capsys):
    """verify --params with k1 = -1 checked the claims with that gain and exited 0; now exit 2 in one line."""
    from tpv_sym.cli.app import main
    f = tmp_path / "p.toml"
    f.write_text("k1 = -1\n")
    assert main(["verify", "--params", str(f), "--samples", "5", "--out", "", "--quiet"]) == 2
    err = capsys.readouterr().err.strip()
    assert err == "tpv-sym: error: k1: must be > 0, got -1.0"


# ---- tpv-sym tune --max-command-rate --------------------------------------------------------------
@pytest.mark.parametrize("value, says", [("nan", "max_command_rate: must be a finite number > 0 (N m/s), got nan"),
                                         ("inf", "got inf"), ("1e400", "got inf"), ("-1", "got -1.0"),
                                         ("0", "got 0.0"), ("abc", "invalid float value: 'abc'")])
def test_tune_max_command_rate_bad_values_are_one_line(tmp_path, capsys, value, says):
    pytest.importorskip("optuna")
    from tpv_sym.cli.app import main
    try:
        rc = main(["tune", "--max-command-rate", value, "--trials", "1", "--out", str(tmp_path / "t")])
    except SystemExit as e:                               # argparse's own refusal of a non-number
        rc = e.code
    assert rc == 2
    err = capsys.readouterr().err.strip()
    assert says in err and "\n" not in err and not (tmp_path / "t").exists()


# ---- the supervisor in closed loop: faults for 10 steps, then the law again --------------------------
@pytest.mark.skipif(not gcc_available(), reason="gcc not installed")
@pytest.mark.parametrize("fault", ["nan_x", "inf_v", "huge_v", "bad_q", "nan_ref", "inf_ref", "huge_ref", "huge_omega"])
def test_recovery_through_ten_faulty_steps(fault):
    """Controller(recovery=True, backend='c') hovering, 10 faulty samples at 0.4 s: the command is finite
    at every step and the law flies again from the first good sample (mode law from then on, the
    vehicle back within 1 cm).  A rate measurement of 1e300 rad/s: the hold damps it clamped at
    OMEGA_MAX (before: a torque of 1e297 N m); still far beyond any rotor, so the simulated plant,
    which has no actuator limit, diverges after it (a mixer must clip the command)."""
    from tpv_sym import Controller
    from tpv_sym.model.closed_loop import plant_function
    p = Params.for_vehicle(**VEHICLE)
    ctl = Controller(p, backend="c", sample_rate=500.0, recovery=True)
    f, pp, h = plant_function(), p.plant_vector(), 1 / 500.0
    x = np.zeros(13)
    x[9] = 1.0
    modes = []
    for k in range(1000):
        xin, ref = x.copy(), np.zeros(REF.size)
        if 200 <= k < 210:
            {"nan_x": lambda: xin.__setitem__(0, math.nan), "inf_v": lambda: xin.__setitem__(4, math.inf),
             "huge_v": lambda: xin.__setitem__(3, 1e300), "bad_q": lambda: xin.__setitem__(slice(6, 10), xin[6:10] / 2),
             "nan_ref": lambda: ref.__setitem__(0, math.nan), "inf_ref": lambda: ref.__setitem__(6, math.inf),
             "huge_ref": lambda: ref.__setitem__(0, 1e300),
             "huge_omega": lambda: xin.__setitem__(10, 1e300)}[fault]()
        T, G = ctl.step(k * h, xin, ref)
        assert math.isfinite(T) and np.all(np.isfinite(G)) and T >= 0, (k, fault)
        modes.append(ctl.mode)
        for _ in range(4):
            x = x + h / 4 * np.asarray(f(x, T, G, np.zeros(6), pp)).ravel()
            x[6:10] /= np.linalg.norm(x[6:10])
        if 200 <= k < 210 and fault == "huge_omega":     # the hold damps the rate clamped at OMEGA_MAX
            assert abs(G[0]) <= (p.kq + p.c1 * p.c2) / 2 + p.c2 * OMEGA_MAX
            if k == 209:       # hundreds of N m all the same: this plant has no actuator limit and diverges
                return
    if fault != "huge_ref":                               # 1e300 m of position error: the law's own bounded command
        assert set(modes[200:210]) == {"hold"}
    assert set(modes[210:]) == {"law"} and np.linalg.norm(x[:3]) < 0.01 and np.all(np.isfinite(ctl.xc))


# ---- examples/flight_family.py: the journal of --resume and the crazyflow rows' estimate bound --------
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "examples"))
import flight_family as ff  # noqa: E402

_SETTINGS = {"t_final": 10.0, "beyond_factor": 1.5, "time_scaling": "auto"}


@pytest.mark.parametrize("line", ["[1, 2]", "null", '"x"', '{"sim": "rotorpy"}',
                                  '{"sim": "rotorpy", "vehicle": "crazyflie", "case": "hover", "seed": [1], '
                                  '"controller": "tpv_sym"}'])
def test_a_journal_line_that_is_not_a_flight_is_one_line(tmp_path, line):
    """--resume on a journal with a line that is not a flight: a TypeError or KeyError traceback before;
    now ParameterError naming the line (the CLI: exit 2, one line)."""
    row = {"sim": "rotorpy", "vehicle": "crazyflie", "case": "hover", "seed": 1, "controller": "tpv_sym"}
    (tmp_path / ff.Journal.NAME).write_text("\n".join([json.dumps({"settings": _SETTINGS}), json.dumps(row), line]))
    with pytest.raises(ParameterError, match=r"--resume: .* line 3 is not a flight") as e:
        ff.Journal(tmp_path, _SETTINGS, resume=True)
    assert "\n" not in str(e.value)
    (tmp_path / ff.Journal.NAME).write_text("[]\n")
    with pytest.raises(ParameterError, match=r"is not a flight journal"):
        ff.Journal(tmp_path, _SETTINGS, resume=True)


def test_a_journal_of_the_previous_version_resumes_and_summarises(tmp_path):
    """Rows written before estimate_rising / estimate_bound_fraction existed: kept by --resume; the
    table marks the rising estimate unknown ('?') and the criterion counts it as not recorded."""
    rows = [{"sim": "rotorpy", "vehicle": "crazyflie", "case": "hover", "seed": 1, "controller": c, "status": "ok",
             "rms_error_late": 0.01, "command_rate_mean": 1.0, "command_rate": 1.0, "rotor_saturation_late": 0.0,
             "saturated_run_s": 0.0, "estimates_max": 2.0, "estimates_drift": 0.3, "estimates_growing": True,
             "saturated_fraction": 0.0, "hold_fraction": 0.0, "envelope": 1.0} for c in ("tpv_sym", "reference")]
    (tmp_path / ff.Journal.NAME).write_text("\n".join(json.dumps(r) for r in [{"settings": _SETTINGS}, *rows]))
    j = ff.Journal(tmp_path, _SETTINGS, resume=True)
    assert len(j.rows) == 2
    paired = ff.pair(list(j.rows.values()))
    assert "0.3 (?)" in ff.markdown(paired)
    crit = {name.split(" (")[0]: (ok, text) for name, ok, text in ff.criteria(paired)}
    assert crit["estimates stay bounded"][0] is False and "(not recorded 1)" in crit["estimates stay bounded"][1]


def test_crazyflow_rows_judge_the_rising_estimate_against_the_controllers_bound(monkeypatch):
    """fly_crazyflow handed _extra crazyflow's drone parameters instead of the Controller's Params, so
    a mu1_hat rising towards its projection bound was recorded as rising without a bound
    (estimate_bound_fraction None) on every crazyflow row; now the fraction of its bound."""
    from tpv_sym.integrations import crazyflow as cfm
    import tpv_sym
    P = Params.for_vehicle(**VEHICLE)
    assert P.mu1_hat_bound > 0
    t = np.arange(0, 10, 0.01)
    est = np.column_stack([1 + 0 * t, 2 + 0 * t, 0.5 * P.mu1_hat_bound * t / t[-1], 0 * t, 0 * t, 0 * t])

    class FakeController:
        def __init__(self, params, **kw):
            self.params = params

    def fake_fly(drone, ctl, ref, t_final, rate, **kw):
        return {"time": t, "control": {"cmd_motor_speeds": np.full((len(t), 4), 2e4), "tpv_estimates": est},
                "state": {"x": np.ones((len(t), 3))}}

    monkeypatch.setattr(cfm, "vehicle_params", lambda drone, rate, yaw=False, noise=None: P)
    monkeypatch.setattr(cfm, "fly", fake_fly)
    monkeypatch.setattr(cfm, "metrics", lambda res, drone, t_transient: {"exit": "TIMEOUT"})
    monkeypatch.setattr(cfm, "drone_params", lambda drone: {"rpm_min": 1e3, "rpm_max": 3e4})
    monkeypatch.setattr(tpv_sym, "Controller", FakeController)
    m, status, _ = ff.fly_crazyflow("cf2x_L250", "hover", 1, "tpv_sym", 10.0)
    assert status == "ok" and m["estimate_rising"] == "mu1_hat"
    assert m["estimate_bound_fraction"] == pytest.approx(0.5)


# ---- the verifier: the yaw-axis gains, the interval prover's and run's inputs -----------------------
def test_verify_with_the_yaw_axis_gains_of_the_noise_rule():
    """verify --params of a for_vehicle(noise=...) derivation (the yaw rule sets c1_yaw_ratio = 0.1 on
    RotorPy's Hummingbird) stopped with "internal error: AssertionError: the yaw-error family left
    its construction" (exit 70): the witness assumed Omega = c1 q_tilde, but C1 = c1 diag(1, 1,
    c1_yaw_ratio) (43).  Now every entry is checked: the scalar-gain claims of (48)-(52) as printed
    (ratios 1 substituted), and the per-axis form of (52) for the parameters' ratios as one more entry."""
    from tpv_sym.verify import run
    yaw, plain = (run(samples=5, params=Params(nu_eps=0.0, c1_yaw_ratio=r)) for r in (0.1, 1.0))
    extra = [e.equation for e in yaw if e.equation not in {p.equation for p in plain}]
    assert extra == ["48-52 (per-axis gains)"] and len(yaw) == len(plain) + 1 > 100


def test_verify_params_with_a_yaw_ratio_is_not_an_internal_error(tmp_path, capsys):
    from tpv_sym.cli.app import main
    f = tmp_path / "p.toml"
    f.write_text("c1_yaw_ratio = 0.1\n")
    assert main(["verify", "--params", str(f), "--samples", "5", "--out", "", "--quiet"]) == 0     # 70 before
    assert "internal error" not in capsys.readouterr().err


@pytest.mark.parametrize("kw, match", [({"tol": math.inf}, r"^tol: must be a finite number"),   # "proved" any g
                                       ({"tol": math.nan}, r"^tol: must be a finite number"),
                                       ({"box": [(math.nan, 1.0)]}, r"^box: must be a finite number"),
                                       ({"box": [(1.0, 0.0)]}, r"^box: interval \[1, 0\] has lo > hi"),  # ValueError
                                       ({"box": [(0.0, 1.0)] * 2}, r"^box: has 2 intervals for 1 variables"),
                                       ({"budget": math.nan}, r"^budget: must be > 0")])
def test_interval_prove_refuses_what_it_cannot_decide(kw, match):
    """interval.prove called directly (the Checker validates before calling it): tol = inf certified a
    false claim as proved; lo > hi was a ValueError, a box of the wrong length a CasADi RuntimeError."""
    import casadi as ca
    from tpv_sym.verify.interval import prove
    x = ca.SX.sym("x")
    with pytest.raises(ParameterError, match=match):
        prove(x - 5.0, [x], **{"box": [(0.0, 10.0)], **kw})
    assert prove(x - 5.0, [x], [(0.0, 10.0)], tol=6.0).status == "proved"
    assert prove(x - 5.0, [x], [(0.0, 10.0)], budget=math.inf).status == "counterexample"


@pytest.mark.parametrize("kw, match", [({"seed": -1}, r"^seed: must be a non-negative integer"),    # ValueError
                                       ({"budget": math.nan}, r"^budget: must be > 0 seconds"),     # ran
                                       ({"params": {"k1": 1.0}}, r"^params: must be a Params")])    # AttributeError
def test_verify_run_refuses_bad_arguments(kw, match):
    from tpv_sym.verify import run
    with pytest.raises(ParameterError, match=match):
        run(samples=2, **kw)


# ---- the generated C's check of par: tpv_par_check, and the steps given a bad par ---------------------
@pytest.fixture(scope="module")
def par_libs(tmp_path_factory):
    """(dtype, CDLL) of the double and float builds of tpv_sampled.c + tpv_supervisor.c."""
    import subprocess
    from c_build import GEN, STRICT
    from float_build import FLOAT_FLAGS, GEN_FLOAT
    tmp_path = tmp_path_factory.mktemp("par")
    out = []
    for dtype, gen, flags in ((np.float64, GEN, STRICT), (np.float32, GEN_FLOAT, FLOAT_FLAGS)):
        lib = tmp_path / f"libpar_{np.dtype(dtype).name}.so"
        subprocess.run(["gcc", *flags, "-ffp-contract=off", "-O2", "-fPIC", "-shared", "-o", str(lib),
                        str(gen / "tpv_sampled.c"), str(gen / "tpv_supervisor.c"), "-lm"], check=True)
        out.append((np.dtype(dtype), ctypes.CDLL(str(lib))))
    return out


def _c(a, dtype):
    ct = ctypes.c_float if dtype == np.float32 else ctypes.c_double
    return a.ctypes.data_as(ctypes.POINTER(ct))


def _par_check(lib, dtype, par):
    first = ctypes.c_int(-99)
    par = np.array(par, dtype)
    code = lib.tpv_par_check(_c(par, dtype), ctypes.byref(first))
    return code, first.value


_PAR_NAMES = [n for n, _ in __import__("tpv_sym.layout", fromlist=["PAR"]).PAR.fields]
_BAD_VALUES = (math.nan, math.inf, -math.inf, -1.0, 0.0, -0.0, 0.5, 2.0, 1e30)


@pytest.mark.skipif(not gcc_available(), reason="gcc not installed")
def test_tpv_par_check_is_params_validate_on_par(par_libs):
    """The generated tpv_par_check (both builds) against params.fields.par_domain_error for every par
    entry set to NaN, inf, -inf, -1, 0, -0, 0.5, 2, 1e30 in the Section 5 values and a for_vehicle
    derivation, 300 random corruptions of 1-3 entries, and the links Um < g, theta0 > proj_B +
    proj_eps; and par_domain_error against Params.validate for the single-entry corruptions."""
    from tpv_sym.params.fields import par_domain_error
    rng = np.random.default_rng(4)
    bases = [Params(), Params.for_vehicle(**VEHICLE, motor_time_constant=0.02, integral_gate=True)]
    for dtype, lib in par_libs:
        lib.tpv_par_check.restype = ctypes.c_int
        for p in bases:
            base = p.controller_vector()
            assert _par_check(lib, dtype, base) == (0, -1) and par_domain_error(base) is None
            cases = [(i, v) for i in range(base.size) for v in _BAD_VALUES]
            for i, v in cases:
                par = base.copy()
                par[i] = v
                want = par_domain_error(par)
                assert _par_check(lib, dtype, par) == ((0, -1) if want is None else (7, want)), (dtype, _PAR_NAMES[i], v)
                if dtype == np.float64 and _PAR_NAMES[i] not in ("kappa1_target", "kappa2_target"):
                    try:                                       # the mirror is Params.validate on par
                        # xc(0) and the true mass inside par's bounds: their conditions are not par's
                        q = p.replace(**{_PAR_NAMES[i]: v}, theta_bar_hat0=0.0, mu1_hat0=0.0, vartheta1_hat0=0.0,
                                      vartheta2_hat0=0.0)
                        if math.isfinite(q.theta0) and q.theta0 > 0:
                            q = q.replace(m=1 / q.theta0)
                        q.validate()
                        valid = True
                    except ParameterError as e:
                        valid = "the plant's 1/m" in str(e)        # the true mass's condition, not par's
                    assert valid == (want is None), (_PAR_NAMES[i], v)
            for _ in range(300):
                par = base.copy()
                idx = rng.choice(base.size, rng.integers(1, 4), replace=False)
                par[idx] = rng.choice(_BAD_VALUES, idx.size)
                want = par_domain_error(par)
                assert _par_check(lib, dtype, par) == ((0, -1) if want is None else (7, want))
            for link in ({"Um": p.g}, {"theta0": p.proj_B + p.proj_eps / 2}):
                par = base.copy()
                for k, v in link.items():
                    par[_PAR_NAMES.index(k)] = v
                assert _par_check(lib, dtype, par) == (7, _PAR_NAMES.index(next(iter(link))))
            assert lib.tpv_par_check(_c(np.array(base, dtype), dtype), None) == 0     # first may be NULL


@pytest.mark.skipif(not gcc_available(), reason="gcc not installed")
@pytest.mark.parametrize("name, value", [("theta_clip", 0.5), ("k1", math.nan), ("lambda_b", math.inf),
                                         ("s2_dead_zone", -1e-3), ("c1_yaw_ratio", 0.0), ("yaw_tracking", 2.0),
                                         ("b_hat_gate", -0.1), ("theta_gate", 0.5), ("drag_ned_xy", -0.1),
                                         ("b_hat_gate_floor", 1.5), ("b_hat_gate_floor", -0.1),
                                         ("Um", 9.81)])
def test_the_c_steps_refuse_a_bad_par(par_libs, name, value):
    """tpv_sampled_step with par outside its domain (a switch at 0.5 or 2, a NaN or inf gain, a negative
    dead-zone or gate, a zero yaw ratio, Um = g) evaluated the law with it: health 0 and a command
    (theta_clip = 0.5 flew the clip: its > 0 test), or for NaN / inf health 5 non_finite and the
    hold command, the cause unnamed.  Now health 7 bad_par, thrust 0, torque 0, telemetry 0, xc
    unchanged, in both builds; tpv_supervised_step the same in mode hold, and
    tpv_supervisor_step given health 7 commands 0."""
    from tpv_sym.layout import NTELEMETRY, NXC
    p = Params.for_vehicle(**VEHICLE)
    par = p.controller_vector()
    par[_PAR_NAMES.index(name)] = value
    x = np.zeros(13)
    x[9], x[0] = 1.0, 0.3
    for dtype, lib in par_libs:
        ct = ctypes.c_float if dtype == np.float32 else ctypes.c_double
        args = [np.array(a, dtype) for a in (x, p.xc0(), np.zeros(REF.size), par)]
        xc = args[1].copy()
        for supervised in (False, True):
            T, G, tel, mode = np.full(1, 5, dtype), np.full(3, 5, dtype), np.full(NTELEMETRY, 5, dtype), ctypes.c_int(-1)
            if supervised:
                code = lib.tpv_supervised_step(*(_c(a, dtype) for a in args), _c(np.array(p.xc0(), dtype), dtype),
                                               ct(2e-3), _c(T, dtype), _c(G, dtype), _c(tel, dtype), ctypes.byref(mode))
                assert mode.value == 2                         # TPV_MODE_HOLD
            else:
                code = lib.tpv_sampled_step(*(_c(a, dtype) for a in args), ct(2e-3), _c(T, dtype), _c(G, dtype),
                                            _c(tel, dtype))
            assert code == 7 and T[0] == 0 and not G.any() and not tel.any() and np.array_equal(args[1], xc)
        T, G = np.full(1, 5, dtype), np.full(3, 5, dtype)
        xcs = np.array(p.xc0(), dtype)
        mode = lib.tpv_supervisor_step(_c(args[0], dtype), _c(xcs.copy(), dtype), _c(xcs, dtype), 7,
                                       _c(np.zeros(NTELEMETRY, dtype), dtype), _c(args[3], dtype), _c(xcs, dtype),
                                       ct(2e-3), _c(T, dtype), _c(G, dtype))
        assert mode == 2 and T[0] == 0 and not G.any() and xcs.size == NXC


# ---- the flight API: rotorpy.fly and crazyflow.fly arguments -------------------------------------
@pytest.mark.parametrize("kw, name", [({"sim_rate": 0.0}, "sim_rate"), ({"sim_rate": math.nan}, "sim_rate"),
                                      ({"sim_rate": -100.0}, "sim_rate"), ({"t_final": math.inf}, "t_final"),
                                      ({"x0": [0, 0]}, "x0"), ({"x0": [math.nan, 0, 0]}, "x0"),
                                      ({"yaw0": math.nan}, "yaw0"), ({"yaw0": "x"}, "yaw0"),
                                      ({"rotor_start": -5.0}, "rotor_start"), ({"rotor_start": math.nan}, "rotor_start"),
                                      ({"seed": -1}, "seed"), ({"seed": 1.5}, "seed"), ({"wind": [1, 2]}, "wind"),
                                      ({"wind": [math.nan, 0, 0]}, "wind"), ({"wind": "strong"}, "wind"),
                                      ({"noise": {"pos_noise_density": -1}}, "noise['pos_noise_density']"),
                                      ({"aero": "no"}, "aero")])
def test_rotorpy_fly_arguments_are_one_line(kw, name):
    """rotorpy.fly with sim_rate 0 (ZeroDivisionError), NaN or negative (LinAlgError in RotorPy), an x0 or
    wind of 2 entries or with a NaN (ValueError from NumPy / SciPy's solver), yaw0 NaN or a string, a
    NaN rotor_start, seed -1 or 1.5, a string wind: tracebacks before; a negative rotor_start, a
    negative noise density and aero="no" (truthy: aero on) were flown.  Now one line, before flying."""
    pytest.importorskip("rotorpy")
    from rotorpy.trajectories.hover_traj import HoverTraj
    from tpv_sym.integrations import rotorpy as R
    args = {"t_final": 0.05, "sim_rate": 200.0, **kw}
    with pytest.raises(ParameterError, match=rf"^{re.escape(name)}: ") as e:
        R.fly(_QUAD, "se3", HoverTraj(), args.pop("t_final"), args.pop("sim_rate"), **args)
    assert "\n" not in str(e.value)


@pytest.mark.parametrize("kw, name", [({"rate": 500.5}, "rate"), ({"t_final": math.nan}, "t_final"),
                                      ({"t_final": math.inf}, "t_final"), ({"p0": [0, 0]}, "p0"),
                                      ({"wind": [math.nan, 0, 0]}, "wind"), ({"yaw0": "x"}, "yaw0"),
                                      ({"noise": math.nan}, "noise"), ({"noise": -0.1}, "noise"),
                                      ({"noise": [1e-3, 1e-3]}, "noise"), ({"noise": np.full(4, 1e-3)}, "noise"),
                                      ({"noise": {"pos_noise_density": 1e-3}}, "noise"),
                                      ({"mass_scale": 0.0}, "mass_scale"), ({"mass_scale": math.nan}, "mass_scale"),
                                      ({"seed": -1}, "seed")])
def test_crazyflow_fly_arguments_are_one_line(kw, name):
    """crazyflow.fly: noise = NaN is truthy and drew NaN noise (normal(0, nan)) into every state the
    controller read, a rate of 500.5 Hz ran crazyflow at int(rate) = 500 Hz against a 500.5 Hz clock,
    mass_scale 0 or NaN went to crazyflow's mass unchecked; t_final NaN / inf (int(round(nan))), a
    2-entry p0, a NaN wind, a string yaw0, a negative noise (scale < 0), seed -1: tracebacks from
    NumPy.  Now one line, before crazyflow (JAX) is imported."""
    from tpv_sym.integrations import crazyflow as cfm
    args = {"t_final": 1.0, "rate": 500.0, **kw}
    with pytest.raises(ParameterError, match=rf"^{name}: ") as e:
        cfm.fly("cf2x_L250", "stock", cfm.Hover(), args.pop("t_final"), **args)
    assert "\n" not in str(e.value)


# ---- examples/verify_mutations.py and Context.mutate_law ---------------------------------------------
@pytest.mark.parametrize("argv, says", [(["--factor", "nan", "k1"], "--factor: must be a finite number other than 1"),
                                        (["--factor", "1", "k1"], "(1 mutates nothing), got 1.0"),
                                        (["--samples", "0", "k1"], "samples: must be a whole number >= 1"),
                                        (["bogus", "k1"], "gains: bogus: not controller parameters")])
def test_verify_mutations_bad_arguments_are_one_line(argv, says):
    """--samples 0 and an unknown gain were tracebacks (ParameterError, KeyError; exit 1); --factor nan
    or inf counted a NaN law as 'refused' by 74 entries, --factor 1 swept 20 laws that were not
    mutated.  Now exit 2, one line, before the sweep."""
    import subprocess
    root = Path(__file__).resolve().parents[1]
    p = subprocess.run([sys.executable, str(root / "examples" / "verify_mutations.py"), *argv], capture_output=True,
                       text=True, env={**__import__("os").environ, "PYTHONPATH": str(root)}, timeout=120)
    assert p.returncode == 2 and p.stdout == ""
    assert p.stderr.strip().startswith("verify_mutations: ") and says in p.stderr and p.stderr.count("\n") == 1


@pytest.mark.parametrize("name, factor, match", [("bogus", 1.1, r"^name: must be a controller parameter"),
                                                 ("k1", math.nan, r"^factor: must be a finite number")])
def test_mutate_law_refuses_an_unknown_gain_or_a_non_finite_factor(name, factor, match):
    from tpv_sym.verify.core import Context
    with pytest.raises(ParameterError, match=match):
        Context().mutate_law(name, factor)


# ---- the command line: an empty --out, a non-finite --yaw-rate ------------------------------------------
@pytest.mark.parametrize("argv, says", [(["simulate", "--t-final", "0.1"], "out: is empty: give a folder"),
                                        (["codegen"], "out: is empty: give a folder"),
                                        (["montecarlo", "--n", "2"], "out: is empty: give a folder"),
                                        (["fmu", "--kind", "controller"], "out: is empty: give a file name")])
def test_an_empty_out_is_refused(tmp_path, monkeypatch, capsys, argv, says):
    """--out '' (an unset shell variable) wrote simulate's, codegen's and montecarlo's files into the
    current folder (Path('') is '.'); fmu said "'.' is a directory".  Now exit 2, one line, nothing
    written (verify keeps --out '' for no report)."""
    from tpv_sym.cli.app import main
    monkeypatch.chdir(tmp_path)
    assert main([*argv, "--out", ""]) == 2
    err = capsys.readouterr().err.strip()
    assert err == f"tpv-sym: error: {says} ('.' for the current one)" or err == f"tpv-sym: error: {says}"
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("value", ["nan", "inf"])
def test_simulate_yaw_rate_must_be_finite(tmp_path, capsys, value):
    """--yaw-rate nan ran and failed in CVODES (step_size, exit 1); now exit 2, one line."""
    from tpv_sym.cli.app import main
    assert main(["simulate", "--yaw-rate", value, "--t-final", "0.1", "--out", str(tmp_path / "o")]) == 2
    assert capsys.readouterr().err.strip() == f"tpv-sym: error: yaw_rate: must be a finite number (rad/s), got {value}"


@pytest.mark.parametrize("args, says", [(["--vehicles", ""], "--vehicles: empty not among"),
                                        (["--beyond-factor", "1e308"], "--beyond-factor: 1e+308 is out of range")])
def test_flight_family_empty_vehicles_and_a_huge_beyond_factor(args, says, capsys):
    """--vehicles '' flew every vehicle (the empty string was the default 'all'; --controllers '' and
    --cases '' are refused); --beyond-factor 1e308 was accepted.  Now exit 2, one line."""
    with pytest.raises(SystemExit) as e:
        ff.main(["--dry-run", *args])
    err = capsys.readouterr().err
    assert e.value.code == 2 and says in err and len(err.strip().splitlines()) == 1


def test_a_stopped_codegen_leaves_no_tpv_params_h_of_the_old_parameters(tmp_path, monkeypatch, capsys):
    """codegen --params into a folder generated before, stopped (SIGKILL, a full disk) while it writes the
    float build: the double build had the new tpv_params.h and float/ still the previous one, beside
    sources of either run, so the two builds silently held different parameters.  Now both
    tpv_params.h are removed first and each is written after its build's sources: the stopped run
    leaves float/ without one (a compile error, not other numbers)."""
    from tpv_sym.cli.app import main
    from tpv_sym.codegen import export
    out = tmp_path / "gen"
    assert main(["codegen", "--out", str(out)]) == 0
    f = tmp_path / "p.toml"
    f.write_text("k1 = 2.0\n")
    real_write = export.atomic_write

    def write(path, text, *a, **k):
        if Path(path).parent.name == "float":
            raise OSError(28, "No space left on device")
        return real_write(path, text, *a, **k)

    monkeypatch.setattr(export, "atomic_write", write)
    assert main(["codegen", "--params", str(f), "--out", str(out)]) == 2
    capsys.readouterr()
    assert "  2.0, /* k1 */" in (out / "tpv_params.h").read_text() and not (out / "float" / "tpv_params.h").exists()


@pytest.mark.parametrize("workers", ["0", "-3"])
def test_montecarlo_bad_workers_makes_no_folder(tmp_path, capsys, workers):
    """montecarlo --workers 0 refused the count (exit 2) after it had created the --out folder; now
    before, so a refused command leaves nothing behind."""
    from tpv_sym.cli.app import main
    assert main(["montecarlo", "--n", "2", "--workers", workers, "--out", str(tmp_path / "m")]) == 2
    assert "workers: must be a positive integer" in capsys.readouterr().err and not (tmp_path / "m").exists()



# ---- one definition of what the adapters share: no private name imported across modules ----------------
def test_no_module_imports_a_private_name_of_another():
    """crazyflow.py imported rotorpy.py's private _set_time_scaling (a rename in rotorpy.py would have
    broken crazyflow's flights only); the rule both adapters share is now
    flight.time_scaling.apply_time_scaling.  No module of the package imports a leading-underscore
    name from another module (a private submodule such as tpv_sym._moved may be imported)."""
    import ast
    root = Path(__file__).resolve().parents[1] / "tpv_sym"
    bad = []
    for path in root.rglob("*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ImportFrom):
                base = path.parent
                for _ in range(node.level - 1):
                    base = base.parent
                mod = base.joinpath(*(node.module or "").split(".")) if node.level else None
                for a in node.names:
                    sub = mod is not None and ((mod / a.name).with_suffix(".py").exists() or (mod / a.name).is_dir())
                    if a.name.startswith("_") and not a.name.startswith("__") and not sub:
                        bad.append(f"{path.relative_to(root)}: {node.module}.{a.name}")
    assert bad == []


def test_scripts_write_the_files_a_user_names_atomically():
    """make_params.py, choosing_gains.py and benchmarks/peers.py wrote their --out/--json files with
    Path.write_text: a killed run could leave half a header or half a JSON document.  No example or
    benchmark writes a file named by its command line (``--out``, ``--json``) other than through
    tpv_sym.files (atomic_write / atomic_open)."""
    repo = Path(__file__).resolve().parents[1]
    pattern = re.compile(r"(Path\(args\.\w+\)|\bout)\.write_(text|bytes)\(|open\(args\.\w+, *[\"'][wa]")
    bad = [f"{path.relative_to(repo)}:{i}" for folder in ("examples", "benchmarks") for path in (repo / folder).rglob("*.py")
           for i, line in enumerate(path.read_text().splitlines(), 1) if pattern.search(line)]
    assert bad == []


@pytest.mark.parametrize("option", ["AUTO", 1, 0, "on", math.nan, [True]])
def test_apply_time_scaling_refuses_an_unknown_option(option):
    """fly(time_scaling=...)'s rule: 'AUTO' or 1 slipped through a membership test (1 == True), now
    one line naming time_scaling."""
    from tpv_sym.flight.controller import Controller
    from tpv_sym.flight.time_scaling import apply_time_scaling
    ctl = Controller(Params.for_vehicle(**VEHICLE), sample_rate=500.0)
    with pytest.raises(ParameterError, match=r"^time_scaling: must be 'auto', True, False, None or a TimeScaling"):
        apply_time_scaling(ctl, lambda t: np.zeros(REF.size), 1.0, option)


# ---- examples/px4: sizes and indices from the generated header (layout.py) --------------------------------
def test_px4_glue_takes_its_sizes_and_indices_from_the_generated_header():
    """examples/px4 (and the Crazyflie's tpv_cf_frames.h) wrote x[13], ref[15], xc[12] and x[9] (qw),
    x[10 + i] (omega) as literals: a layout change in tpv_sym/layout.py would have compiled and
    silently mis-packed the state.  Now every size and index is TPV_NX, TPV_NXC, TPV_NREF, TPV_X_*,
    TPV_REF_* of the generated tpv_params.h, whose offsets are layout.py's (both builds)."""
    from tpv_sym.layout import X, XC
    root = Path(__file__).resolve().parents[1]
    for name in ("px4/tpv_px4.c", "px4/tpv_px4.h", "px4/tpv_px4_step.c", "crazyflie/tpv_cf_frames.h"):
        code = re.sub(r"/\*.*?\*/", "", (root / "examples" / name).read_text(), flags=re.S)
        assert not re.search(r"\b(x|ref|xc|xc0)\[\s*\d", code), name              # x[13], ref[6 + i], xc[12]
    for gen in ("generated", "generated/float"):
        text = (root / gen / "tpv_params.h").read_text()
        defs = dict(re.findall(r"#define (TPV_(?:X|XC|REF)_\w+) (\d+)", text))
        want = {f"TPV_{lay.name.upper()}_{f.upper()}": str(lay.slice(f).start) for lay in (X, XC, REF)
                for f, _ in lay.fields}
        assert defs == want, gen


# ---- compensated_lag above the rotors' lag -------------------------------------------------------------
@pytest.mark.parametrize("kw", [{"motor_time_constant": 0.02, "compensated_lag": 0.05},
                                {"motor_time_constant": 0.02, "compensated_lag": 1e9},
                                {"compensated_lag": 0.01}, {"motor_time_constant": 0.0, "compensated_lag": 0.01}])
def test_a_compensated_lag_above_the_rotors_lag_is_refused(kw):
    """Params.for_vehicle(compensated_lag=) larger than motor_time_constant (a compensation that would
    make the rotors slower), or without one to compensate, derived theta_hat's pole for a lag the
    bandwidth rule never saw; now one line.  Equal (a compensation that does nothing) and smaller
    derive."""
    with pytest.raises(ParameterError, match=r"^compensated_lag: .* must be <= motor_time_constant") as e:
        Params.for_vehicle(**VEHICLE, **kw)
    assert "\n" not in str(e.value)
    for lag in (0.02, 0.01, 0.0):
        Params.for_vehicle(**VEHICLE, motor_time_constant=0.02, compensated_lag=lag)


def test_rotorpy_vehicle_params_refuses_a_told_lag_above_tau_m():
    from tpv_sym.integrations.rotorpy import vehicle_params
    with pytest.raises(ParameterError, match=r"^compensated_lag: 0\.05 s must be <= motor_time_constant"):
        vehicle_params(_QUAD, 200.0, compensated_lag=0.05)                       # tau_m = 5 ms


# ---- the Python mirror of tpv_par_check, parameter files ------------------------------------------------
_NPAR = len(Params().controller_vector())


@pytest.mark.parametrize("par", ["abc", None, 5.0, {}, [None] * _NPAR, ["1.5"] * _NPAR, [complex(1, 1)] * _NPAR,
                                 [True] * _NPAR, np.zeros((2, _NPAR)), list(range(_NPAR - 1)), list(range(_NPAR + 1))])
def test_par_domain_error_refuses_what_is_not_a_par_vector(par):
    """params.fields.par_domain_error (Python's tpv_par_check): a string, None, a matrix or a list of
    None was a TypeError or ValueError of float(); ["1.5"] * n (strings) and [True] * n were read as
    numbers.  Now one ParameterError naming par; NaN and inf stay numbers outside the domain."""
    from tpv_sym.params.fields import par_domain_error
    with pytest.raises(ParameterError, match=rf"^par: must be {_NPAR} real numbers") as e:
        par_domain_error(par)
    assert "\n" not in str(e.value)
    base = Params().controller_vector()
    assert par_domain_error(tuple(base)) is None and par_domain_error(base.astype(np.float32)) is None
    assert par_domain_error(np.r_[math.nan, base[1:]]) == 0


def test_a_json_key_given_twice_is_refused_and_a_bom_is_read(tmp_path, capsys):
    """{"k1": 2.0, "k1": 3.0} flew k1 = 3 silently (json keeps the last; TOML refuses a duplicate);
    a TOML file saved with a UTF-8 byte-order mark was 'Invalid statement (at line 1, column 1)'."""
    from tpv_sym.cli.app import main
    (tmp_path / "dup.json").write_text('{"k1": 2.0, "k2": 1.0, "k1": 3.0}')
    with pytest.raises(ParameterError, match=r"^params: .*dup\.json: key 'k1' is given twice in one object$"):
        Params.load(tmp_path / "dup.json")
    assert main(["verify", "--params", str(tmp_path / "dup.json"), "--out", "", "--quiet"]) == 2
    assert capsys.readouterr().err.count("\n") == 1
    (tmp_path / "bom.toml").write_bytes(b"\xef\xbb\xbfk1 = 2.0\n")
    assert Params.load(tmp_path / "bom.toml").k1 == 2.0


# ---- tpv_supervisor_step checks par itself ---------------------------------------------------------------
@pytest.fixture(scope="module")
def supervisor_alone_libs(tmp_path_factory):
    """tpv_supervisor.c alone (-DTPV_SUPERVISOR_ALONE, no tpv_sampled.c), both builds."""
    import subprocess
    from c_build import GEN, STRICT
    from float_build import FLOAT_FLAGS, GEN_FLOAT
    if not gcc_available():
        pytest.skip("gcc not installed")
    tmp, out = tmp_path_factory.mktemp("alone"), []
    for dtype, gen, flags in ((np.float64, GEN, STRICT), (np.float32, GEN_FLOAT, FLOAT_FLAGS)):
        lib = tmp / f"libalone_{np.dtype(dtype).name}.so"
        subprocess.run(["gcc", *flags, "-DTPV_SUPERVISOR_ALONE", "-O2", "-fPIC", "-shared", "-o", str(lib),
                        str(gen / "tpv_supervisor.c"), "-lm"], check=True)
        out.append((np.dtype(dtype), ctypes.CDLL(str(lib))))
    return out


@pytest.mark.parametrize("name, value", [("k1", math.nan), ("theta_clip", 0.5), ("Um", 9.81), ("c2", -1.0),
                                         ("proj_n", 1.5)])
def test_tpv_supervisor_step_alone_refuses_a_bad_par(par_libs, supervisor_alone_libs, name, value):
    """tpv_supervisor_step after a step of the user's own, given health 0 and a par outside its domain
    (a NaN gain, a switch at 0.5, Um = g), flew the supervisor's law or hold with that par (a NaN gain:
    a NaN command; c2 < 0: a hold torque pushing the rates up).  Now, as tpv_sampled_step: mode hold,
    thrust 0, torque 0, xc = xc_before; with TPV_SUPERVISOR_ALONE through its own copy of
    tpv_par_check (the same domain), without it through tpv_par_check itself; a valid par is
    supervised as before."""
    from tpv_sym.layout import NTELEMETRY, TELEMETRY
    p = Params.for_vehicle(**VEHICLE)
    good = p.controller_vector()
    tel = np.zeros(NTELEMETRY)
    tel[TELEMETRY.slice("thrust_law")] = 3.0                   # the law's thrust, which mode law flies
    bad = good.copy()
    bad[_PAR_NAMES.index(name)] = value
    x = np.zeros(13)
    x[9], x[0] = 1.0, 0.3
    for dtype, lib in [*par_libs, *supervisor_alone_libs]:
        ct = ctypes.c_float if dtype == np.float32 else ctypes.c_double
        for par, refused in ((bad, True), (good, False)):
            xb = np.array(p.xc0(), dtype)
            xc = xb + dtype.type(0.25)                     # what the user's step wrote
            T, G = np.full(1, 5, dtype), np.full(3, 5, dtype)
            mode = lib.tpv_supervisor_step(_c(np.array(x, dtype), dtype), _c(xb, dtype), _c(xc, dtype), 0,
                                           _c(np.array(tel, dtype), dtype), _c(np.array(par, dtype), dtype),
                                           _c(xb, dtype), ct(2e-3), _c(T, dtype), _c(G, dtype))
            if refused:
                assert mode == 2 and T[0] == 0 and not G.any() and np.array_equal(xc, xb), (dtype, name)
            else:
                assert mode == 0 and T[0] == 3 and not np.array_equal(xc, xb), (dtype, name)


# ---- the controller FMU: a sample time the gains cannot take, b_hat(0) ------------------------------------
@pytest.fixture(scope="module")
def probe_fmus(tmp_path_factory):
    pytest.importorskip("fmpy")
    from tpv_sym.fmu import build_closed_loop_fmu, build_controller_fmu
    if not gcc_available():
        pytest.skip("gcc not installed")
    d = tmp_path_factory.mktemp("fmu")
    return {"controller": build_controller_fmu(d / "c.fmu"), "closed_loop": build_closed_loop_fmu(d / "cl.fmu")}


def _fmu_start(path, model_exchange=False, **values):
    """(status of fmi2ExitInitializationMode or of the set, the last logger line) after setting values."""
    from fmpy.fmi1 import FMICallException
    from fmpy.fmi2 import FMU2Model, FMU2Slave
    from test_fmu import Instance
    inst = Instance(path, cls=FMU2Model if model_exchange else FMU2Slave)
    try:
        inst.fmu.setupExperiment(startTime=0.0)
        inst.fmu.enterInitializationMode()
        try:
            inst.set(**values)
            inst.fmu.exitInitializationMode()
            return 0, inst.log.last()
        except FMICallException as e:
            return e.status, inst.log.last()
    finally:
        inst.close()


@pytest.mark.parametrize("values, says", [
    ({"Ts": 1000.0}, "Ts = 1000 s is too slow for c1 = 1: the sampling rule Ts c1 <= pi/20"),
    ({"Ts": 0.16}, "needs Ts <= 0.15707963267948966 s"),
    ({"c1": 20.0}, "Ts = 0.01 s is too slow for c1 = 20"),
    ({"b_hat0x": 1e6}, "b_hat(0) = (1000000, 0, 0) must be 0 with lambda_b = 0"),
    ({"b_hat0z": 0.1}, "b_hat(0) z = 0.10000000000000001 must be 0 (the integral action is horizontal"),
    ({"lambda_b": 1.0, "b_hat0x": 0.8, "b_hat0y": 0.8}, "||b_hat(0)|| = 1.131370849898476 must be <= b_hat_bound = 1"),
])
def test_controller_fmu_refuses_a_sample_time_or_b_hat_start_that_makes_no_sense(probe_fmus, values, says):
    """The controller FMU took Ts = 1000 s (one sample per 17 min for gains whose attitude rate c1 is
    1/s) and any b_hat(0): 1e6 m/s^2 with lambda_b = 0 (the paper's law) subtracted a constant from
    (15) that nothing updates, a z part a constant vertical push, one outside b_hat_bound's disc
    started the projection outside its set.  Now fmi2ExitInitializationMode is fmi2Error with one
    logger line; Ts c1 <= pi/20 is Params.for_vehicle's sampling rule (omega_att = 2 c1)."""
    status, line = _fmu_start(probe_fmus["controller"], **values)
    assert status == 3 and line.startswith("fmi2ExitInitializationMode: ") and says in line and "\n" not in line
    for ok in ({"Ts": 0.15}, {"lambda_b": 1.0, "b_hat0x": -0.6, "b_hat0y": 0.8}):
        assert _fmu_start(probe_fmus["controller"], **ok)[0] == 0


def test_closed_loop_fmu_refuses_a_b_hat_start_outside_its_set(probe_fmus):
    status, line = _fmu_start(probe_fmus["closed_loop"], model_exchange=True, bz_hat=0.5)
    assert status == 3 and "b_hat(0) z = 0.5 must be 0" in line


@pytest.mark.parametrize("rate", [0.001, 6.0])
def test_build_controller_fmu_refuses_a_sample_rate_below_the_sampling_rule(tmp_path, rate):
    pytest.importorskip("fmpy")
    from tpv_sym.fmu import build_controller_fmu
    with pytest.raises(ParameterError, match=r"^sample_rate: .* is too slow for these gains: the sampling rule Ts "
                                             r"c1 <= pi/20 .* needs >= 6\.3662 Hz$"):
        build_controller_fmu(tmp_path / "c.fmu", sample_rate=rate)
    assert not (tmp_path / "c.fmu").exists()


@pytest.mark.parametrize("fs", [13.7, 50.0, 77.0, 500.0])
def test_a_for_vehicle_set_passes_the_fmu_sampling_rule_at_its_own_rate(fs):
    """The rule is for_vehicle's own (omega_att <= 2 pi f_s / 20, c1 = omega_att / 2): a set derived at
    f_s builds at f_s (at 77 Hz Ts c1 is pi/20 to one ulp above) and, where the sample rate set its
    bandwidth, is refused 10 % slower."""
    from tpv_sym.fmu.export import controller_sources
    p = Params.for_vehicle(**{**VEHICLE, "sample_rate": fs})
    controller_sources(p, fs)
    if p.derivation["omega_att"][1].startswith("attitude bandwidth, limited by the sample rate"):
        with pytest.raises(ParameterError, match=r"^sample_rate: "):
            controller_sources(p, 0.9 * fs)


# ---- the adapters: arguments the controller would ignore, or that crash in flight ---------------------------
def _rotorpy():
    pytest.importorskip("rotorpy")
    from rotorpy.controllers.quadrotor_control import SE3Control
    from rotorpy.trajectories.hover_traj import HoverTraj
    from rotorpy.vehicles.hummingbird_params import quad_params
    from tpv_sym.integrations import rotorpy as R
    return R, quad_params, SE3Control(quad_params), HoverTraj()


@pytest.mark.parametrize("change, match", [
    ({"trajectory": None}, r"^trajectory: must have update\(t\)"),                      # AttributeError in RotorPy
    ({"controller": None}, r"^controller: must be a RotorPy controller"),
    ({"time_scaling": True}, r"^time_scaling: is a RotorPyController's"),               # ignored with SE3Control
    ({"time_scaling": "AUTO"}, r"^time_scaling: is a RotorPyController's"),
    ({"noise": {"pos_density": 1e-3}}, r"^noise: unknown key 'pos_density' of MotionCapture's mocap_params"),  # ignored
    ({"noise": {"pos_noise_density": [1e-3, 2e-3]}}, r"^noise\['pos_noise_density'\]: must be finite and >= 0, a "
                                                     r"number or 3"),                    # a NumPy broadcast error
    ({"noise": {"vel_artifact_max": "5"}}, r"^noise\['vel_artifact_max'\]: must be finite and >= 0, a number")])
def test_rotorpy_fly_refuses_what_it_would_ignore_or_crash_on(change, match):
    """rotorpy.fly with no trajectory or controller: AttributeError inside RotorPy's loop;
    time_scaling=True (or 'AUTO') with SE3Control and a misspelt mocap_params key were ignored
    silently (exact measurements instead of the noise asked for); a 2-vector density a broadcast
    error.  Now one line before flying."""
    R, q, se3, traj = _rotorpy()
    args = {"controller": se3, "trajectory": traj, **change}
    with pytest.raises(ParameterError, match=match) as e:
        R.fly(q, args.pop("controller"), args.pop("trajectory"), 0.05, 200.0, **args)
    assert "\n" not in str(e.value)


def test_rotorpy_controller_and_its_rate_are_checked_before_flying():
    """RotorPyController(Params) was AttributeError: 'Params' object has no attribute 'Ts'; a
    Controller at 200 Hz flown at sim_rate 100 was a ParameterError from inside RotorPy's loop after
    the first step.  Now both before flying."""
    from tpv_sym import Controller
    R, q, _, traj = _rotorpy()
    p = R.vehicle_params(q, 200.0)
    with pytest.raises(ParameterError, match=r"^controller: must be a tpv_sym Controller .* got Params$"):
        R.RotorPyController(p, q)
    ctl = R.RotorPyController(Controller(p, sample_rate=200.0), q)
    with pytest.raises(ParameterError, match=r"^sim_rate: 100 Hz but the Controller samples at 200 Hz"):
        R.fly(q, ctl, traj, 0.05, 100.0)


@pytest.mark.parametrize("noise, match", [
    ({"pos_noise_density": -1e-3}, r"^noise\['pos_noise_density'\]: must be finite and >= 0"),   # |.| made it +1e-3
    ({"position": 1e-3, "pos_noise_density": 1e-3}, r"^noise: unknown key 'position' of MotionCapture's"),  # dropped
    ({"att_noise_density": "x"}, r"^noise\['att_noise_density'\]: ")])                             # a TypeError
def test_rotorpy_vehicle_params_checks_mocap_densities(noise, match):
    R, q, _, _ = _rotorpy()
    with pytest.raises(ParameterError, match=match):
        R.vehicle_params(q, 200.0, noise=noise)


@pytest.mark.parametrize("kw, match", [
    ({"controller": None}, r"^controller: must be a tpv_sym Controller or 'stock', got None"),   # AttributeError
    ({"reference": None}, r"^reference: must have update\(t\)"),
    ({"time_scaling": True}, r"^time_scaling: is a tpv_sym Controller's; the stock controller"),   # ignored
    ({"lag_compensation": 0.05}, r"^lag_compensation: is a tpv_sym Controller's"),                   # ignored
    ({"lag_compensation": "x"}, r"^lag_compensation: is a tpv_sym Controller's")])
def test_crazyflow_fly_refuses_what_the_controller_would_ignore(kw, match):
    """crazyflow.fly('stock', time_scaling=True or lag_compensation=...) ignored the option, a None
    controller or reference was an AttributeError after crazyflow (JAX) had been imported.  Now one
    line before the import."""
    from tpv_sym.integrations import crazyflow as cfm
    args = {"controller": "stock", "reference": cfm.Hover(), **kw}
    with pytest.raises(ParameterError, match=match):
        cfm.fly("cf2x_L250", args.pop("controller"), args.pop("reference"), 0.1, **args)


# ---- examples/variant_ablation.py and flight_family.py --resume after the law changed ----------------------
def test_ablation_resume_flies_again_the_flights_of_other_parameters(tmp_path, capsys, monkeypatch):
    """A killed ablation resumed after a change of the code (a landed gain rule) kept the old flights
    beside new ones: one table silently mixing two laws.  Each row now carries a digest of the
    Params it flew (flight_family.run_job), and --resume flies again a row that today's code would
    fly with other parameters (one note on stderr), and refuses one outside this run's selection
    (exit 2, one line: it would stay in the table); rows without a digest (older journals) and
    rows of today's parameters are kept."""
    pytest.importorskip("rotorpy")
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "examples"))
    import variant_ablation as va
    monkeypatch.setattr(va.ff, "fly_rotorpy", lambda *args: ({}, "ok", 1.0))          # no flight: its row
    row = va.run_flight(("rotorpy", "hummingbird", "noise", 1, "theta_clip"), 1.0)
    today = va.fingerprint(va.params_of("rotorpy", "hummingbird", "noise", "theta_clip"))
    assert row["controller"] == "theta_clip" and row["params_sha"] == today == va.sha_of(
        ("rotorpy", "hummingbird", "noise", 1, "theta_clip"))
    assert today != va.fingerprint(va.params_of("rotorpy", "hummingbird", "noise", "full"))
    argv = ["--sims", "rotorpy", "--vehicles", "hummingbird", "--cases", "noise", "--seeds", "1", "--variants",
            "theta_clip", "--t-final", "1", "--out", str(tmp_path), "--resume", "--dry-run"]

    def listed(sha, seed=1):
        rows = [{"settings": {"t_final": 1.0}}, {**row, "seed": seed, "params_sha": sha}]
        (tmp_path / "variant_ablation.jsonl").write_text("\n".join(json.dumps(r) for r in rows) + "\n")
        assert va.main(argv) == 0
        out, err = capsys.readouterr()
        return [ln for ln in out.splitlines() if ln.startswith("rotorpy")], err
    for sha in (today, None):
        jobs, err = listed(sha)
        assert "rotorpy hummingbird noise 1 full" in jobs and not any(j.endswith(" theta_clip") for j in jobs)
        assert err == ""
    jobs, err = listed("0123456789abcdef")
    assert "rotorpy hummingbird noise 1 theta_clip" in jobs
    assert err == "variant_ablation: --resume: 1 flights were flown with other parameters than today's code derives; " \
                  "they are flown again\n"
    with pytest.raises(SystemExit) as e:
        listed("0123456789abcdef", seed=2)                             # seed 2 is not in this run
    err = capsys.readouterr().err
    assert e.value.code == 2 and err.count("\n") == 1 and "1 flights of" in err and "outside this run were flown " \
        "with other parameters than today's code derives (first: rotorpy hummingbird noise 2 theta_clip)" in err


def test_flight_family_resume_flies_again_the_flights_of_other_parameters(tmp_path, capsys, monkeypatch):
    """The same for examples/flight_family.py --resume (the family's table mixed two laws after a landed
    rule change; re-flying tpv_sym alone meant editing the journal by hand); the reference
    controller's row carries the digest of its own inputs (flight_family.reference_inputs), today's
    here, so it is kept."""
    pytest.importorskip("rotorpy")
    monkeypatch.setattr(ff, "fly_rotorpy", lambda *args: ({}, "ok", 1.0))
    rows = [ff.run_job(("rotorpy", "hummingbird", "hover", 1, c), 1.0) for c in ("tpv_sym", "reference")]
    assert rows[0]["params_sha"] == ff.fingerprint(ff.controller_params("rotorpy", "hummingbird", "hover", "tpv_sym"))
    assert rows[1]["params_sha"] == ff.params_sha("rotorpy", "hummingbird", "hover", "reference")
    argv = ["--sims", "rotorpy", "--vehicles", "hummingbird", "--cases", "hover", "--seeds", "1", "--controllers",
            "tpv_sym,reference", "--t-final", "1", "--out", str(tmp_path), "--resume", "--dry-run"]
    settings = {"t_final": 1.0, "beyond_factor": 1.5, "time_scaling": "auto"}     # the defaults
    for sha, left in ((rows[0]["params_sha"], 0), ("0123456789abcdef", 1)):
        lines = [{"settings": settings}, {**rows[0], "params_sha": sha}, rows[1]]
        (tmp_path / "flight_family.jsonl").write_text("\n".join(json.dumps(r) for r in lines) + "\n")
        assert ff.main(argv) == 0
        out, err = capsys.readouterr()
        assert out.splitlines()[-1].startswith(f"{left} flights to fly")
        assert (out.splitlines()[0] == "rotorpy hummingbird hover 1 tpv_sym") == (left == 1) and \
            ("flown again" in err) == (left == 1)


def test_flight_family_stale_flights_judge_a_row_with_the_runs_switches(tmp_path):
    """A run with for_vehicle switches (the journal's settings "switches", flight_family --switches)
    records the switched parameters' digest (run_job's variant); --resume judges its rows with the
    same switches, so it re-flies none of them (judged without, every tpv_sym row looked stale)."""
    pytest.importorskip("rotorpy")
    job = ("rotorpy", "hummingbird", "hover", 1, "tpv_sym")
    switched = ff.params_sha(*job[:3], job[4], ({"theta_clip": False}, {}))
    assert switched != ff.params_sha(*job[:3], job[4])
    settings = {"t_final": 1.0, "switches": {"theta_clip": False}}
    for sha, stale in ((switched, []), (ff.params_sha(*job[:3], job[4]), [job])):
        rows = [{"settings": settings}, {**dict(zip(ff.KEY, job)), "status": "ok", "params_sha": sha}]
        (tmp_path / "flight_family.jsonl").write_text("\n".join(json.dumps(r) for r in rows) + "\n")
        assert ff.stale_flights(ff.Journal(tmp_path, settings, resume=True)) == stale


# ---- probes6: the newest par entries in the FMUs ----------------------------------------------------------------
def test_both_fmus_refuse_every_switch_of_par_between_0_and_1(probe_fmus):
    """theta_gate = 0.5 (inside the declared [0, 1] that fmi2SetReal checks) initialised the closed-loop
    FMU, which then integrated (38) times 1 + 0.5 (rho - 1), a law Params.validate refuses; the
    controller FMU refused it as "par entry 38 is outside the domain of tpv_par_check", an index.
    Now every whole-number par entry (each switch, from its declaration's rule; a new one needs no
    C) is checked on leaving initialization in both FMUs: fmi2Error, one logger line naming it."""
    from tpv_sym.layout import CONTROLLER_PARAMS
    from tpv_sym.params.fields import DECLARATIONS
    whole = [n for n in CONTROLLER_PARAMS if n in DECLARATIONS and DECLARATIONS[n].rule.integer]
    assert {"theta_gate", "theta_clip", "shortest_rotation", "yaw_tracking", "proj_n"} <= set(whole)
    for kind in ("controller", "closed_loop"):
        for name in whole:
            status, line = _fmu_start(probe_fmus[kind], model_exchange=kind == "closed_loop", **{name: 0.5})
            assert status == 3 and line.startswith(f"fmi2ExitInitializationMode: {name} = 0.5 must be") and \
                "\n" not in line, (kind, name, line)
        for ok in (0.0, 1.0):
            assert _fmu_start(probe_fmus[kind], model_exchange=kind == "closed_loop", theta_gate=ok)[0] == 0


def test_both_fmus_take_the_gate_floor_in_0_1_and_refuse_it_outside(probe_fmus):
    """b_hat_gate_floor (rule [0, 1], not a switch: 0.5 is a floor) is a parameter of both FMUs: 0, 0.28 and 1
    initialise; -0.1 and 1.5 are refused when set (the declared min/max), with one logger line naming it."""
    for kind in ("controller", "closed_loop"):
        me = kind == "closed_loop"
        for ok in (0.0, 0.28, 1.0):
            assert _fmu_start(probe_fmus[kind], model_exchange=me, lambda_b=1.0, b_hat_gate=0.5, theta_gate=1.0,
                              b_hat_gate_floor=ok)[0] == 0, (kind, ok)
        for bad in (-0.1, 1.5):
            status, line = _fmu_start(probe_fmus[kind], model_exchange=me, b_hat_gate_floor=bad)
            assert status == 3 and "b_hat_gate_floor" in line and "\n" not in line, (kind, bad, line)


# ---- probes6: hand-edited and damaged journals of flight_family.py / variant_ablation.py ---------------------------
_ROW = {"sim": "rotorpy", "vehicle": "crazyflie", "case": "hover", "seed": 1, "controller": "reference", "status": "ok"}


@pytest.mark.parametrize("bad, says", [
    ({"seed": "1"}, 'seed must be an integer, got "1"'),
    ({"seed": True}, "seed must be an integer, got true"),
    ({"seed": 1.0}, "seed must be an integer, got 1.0"),
    ({"controller": 3}, "controller must be a string, got 3"),
    ({"status": 5}, "status must be a string or null, got 5"),
    ({"params_sha": [1, 2]}, "params_sha must be a string or null, got [1, 2]"),
    ({"estimate_rising": 3}, "estimate_rising must be a string or null, got 3"),
    ({"first_unhealthy": 3}, "first_unhealthy must be a string or null, got 3"),
])
def test_a_journal_row_of_the_wrong_types_is_refused_before_flying(tmp_path, bad, says):
    """A hand-edited journal row with seed "1" (or true) was kept beside the flight of seed 1, which
    --resume flew again, and the table then raised TypeError sorting 1 against "1" (after the
    flights: the run's table lost); a status or estimate_rising of another type raised
    AttributeError / TypeError there.  Now --resume refuses the line up front: one line naming it
    and the field."""
    lines = [{"settings": _SETTINGS}, _ROW, {**_ROW, "seed": 2, **bad}]
    (tmp_path / ff.Journal.NAME).write_text("\n".join(json.dumps(r) for r in lines) + "\n")
    with pytest.raises(ParameterError, match="line 3 is not a flight") as e:
        ff.Journal(tmp_path, _SETTINGS, resume=True)
    assert says in str(e.value) and "\n" not in str(e.value)
    del lines[2]
    (tmp_path / ff.Journal.NAME).write_text("\n".join(json.dumps(r) for r in lines) + "\n")
    assert list(ff.Journal(tmp_path, _SETTINGS, resume=True).rows) == [tuple(_ROW[k] for k in ff.KEY)]


@pytest.mark.parametrize("first", [_ROW, {"settings": [1]}, {"settings": None}, {"t_final": 1.0}])
def test_a_journal_without_its_settings_line_is_refused_not_eaten(tmp_path, first):
    """With its settings line deleted, a journal's first flight was taken for the settings: --resume
    flew it again and the rewritten journal had lost the row; {"settings": [1]} or null raised
    AttributeError / TypeError.  Now: one line, the journal untouched."""
    text = "\n".join(json.dumps(r) for r in [first, {**_ROW, "seed": 2}]) + "\n"
    (tmp_path / ff.Journal.NAME).write_text(text)
    with pytest.raises(ParameterError, match=r"is not a flight journal \(its first line is not the settings"):
        ff.Journal(tmp_path, _SETTINGS, resume=True)
    assert (tmp_path / ff.Journal.NAME).read_text() == text


def test_a_journal_that_cannot_be_read_is_one_line(tmp_path, capsys):
    """Binary bytes in the journal (UnicodeDecodeError) or a folder in its place (IsADirectoryError):
    tracebacks before, with --resume and without (the first write).  Now exit 2, one line, before
    any flight; variant_ablation.py alike."""
    import variant_ablation as va
    (tmp_path / "bin").mkdir()
    (tmp_path / "bin" / ff.Journal.NAME).write_bytes(b'{"settings": {}}\n\xff\xfe\n')
    (tmp_path / "dir" / ff.Journal.NAME).mkdir(parents=True)
    (tmp_path / "dir" / va.Journal.NAME).mkdir(parents=True)
    argv = ["--sims", "rotorpy", "--vehicles", "crazyflie", "--cases", "hover", "--seeds", "1"]
    for out, extra, says in (("bin", ["--resume"], "cannot be read as a flight journal ('utf-8' codec"),
                             ("dir", ["--resume", "--dry-run"], "cannot be read as a flight journal ([Errno 21] Is a "
                                                                "directory"),
                             ("dir", ["--resume"], "flight_family.jsonl' is a directory, so flight_family.jsonl cannot"),
                             ("dir", [], "flight_family.jsonl' is a directory, so flight_family.jsonl cannot be written")):
        assert ff.main(argv + extra + ["--out", str(tmp_path / out)]) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and says in err, err
    with pytest.raises(SystemExit) as e:
        va.main(argv[:6] + ["--out", str(tmp_path / "dir")])
    err = capsys.readouterr().err
    assert e.value.code == 2 and err.count("\n") == 1 and "variant_ablation.jsonl' is a directory" in err


def test_flight_family_switches_are_boolean_switches_of_for_vehicle():
    """--switches NAME=on|off hands for_vehicle NAME=True/False: each NAME must be a switch of the
    derivation (default a bool, or None for 'decided by the noise'), never a number such as
    gate_tilt_cap or lag_uncertainty (True would be refused in every flight, each row an error), and
    not yaw (set by the heading-ramp case)."""
    import inspect

    from tpv_sym.params import vehicles
    keywords = inspect.signature(vehicles.derive).parameters
    for name in ff.SWITCHES:
        assert name in keywords and (keywords[name].default is None or isinstance(keywords[name].default, bool)), name
    assert "yaw" not in ff.SWITCHES and "gate_tilt_cap" not in ff.SWITCHES
    for text, says in (("gate_tilt_cap=on", "'gate_tilt_cap=on' is not NAME=on|off"),
                       ("yaw=on", "'yaw=on' is not NAME=on|off"), ("theta_gate=on=off", "is not NAME=on|off")):
        with pytest.raises(SystemExit) as e:
            ff._switches(text)
        assert says in str(e.value)


# ---- probes7: the surfaces of the drag extension, verify.statuses / settle, codegen's outputs, journals ----------
def test_for_vehicle_drag_ned_is_two_numbers_not_a_string_or_bools():
    """drag_ned="12" was read as (1, 2) (a string is a sequence of digits), (True, False) as (1, 0)."""
    for bad in ("12", (True, False), (np.True_, 0.5), ("0.5", 1.0)):
        with pytest.raises(ParameterError, match=r"^drag_ned: must be 2 numbers") as e:
            Params.for_vehicle(**VEHICLE, drag_ned=bad)
        assert "\n" not in str(e.value)
    p = Params.for_vehicle(**VEHICLE, drag_ned=[np.float64(0.5), 1])
    assert (p.drag_ned_xy, p.drag_ned_z) == (0.5, 1.0)


def test_rotorpy_vehicle_params_refuses_drag_off_with_a_drag_given():
    """vehicle_params(drag=False, drag_ned=(0.1, 0.2)) flew the drag extension at (0.1, 0.2), silently over
    the drag=False asked for; now one line naming drag.  drag=True with drag_ned given takes drag_ned."""
    from tpv_sym.integrations.rotorpy import vehicle_params
    with pytest.raises(ParameterError, match=r"^drag: False turns the drag extension off, but drag_ned = "):
        vehicle_params(_QUAD, 200.0, drag=False, drag_ned=(0.1, 0.2))
    on = vehicle_params(_QUAD, 200.0, drag_ned=(0.1, 0.2))
    assert (on.drag_ned_xy, on.drag_ned_z) == (0.1, 0.2)
    assert vehicle_params(_QUAD, 200.0, drag=False).drag_ned_xy == 0.0     # no k_d, k_z: 0 either way


def test_simulate_with_the_drag_extension_says_the_simulated_plant_has_no_drag(monkeypatch, capsys):
    """Params with drag_ned_xy > 0 in simulate (`tpv-sym simulate --params`, montecarlo) flew the law's
    feedforward D_ned v_d against the plant (1a), which has no drag: a push the law's argument does not
    cover, reported as the extension's result with nothing said.  Now one warning line; none without."""
    from tpv_sym.build import compiled
    from tpv_sym.sim.run import simulate
    monkeypatch.setattr(compiled, "_WARNED", set())
    simulate(Params(), t_final=0.05, dt=0.01, seed=1)
    assert "drag" not in capsys.readouterr().err
    simulate(Params(drag_ned_xy=0.5), t_final=0.05, dt=0.01, seed=1)
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "drag_ned_xy = 0.5, drag_ned_z = 0 1/s: the simulated plant (1a) has no " \
        "linear drag" in err, err


def test_the_drag_entries_check_the_drag_of_verify_params():
    """verify --params with drag_ned_xy = 0.3, drag_ned_z = 0.5 checked the drag extension's entries at
    D = (0.8, 1.8) (verify/drag.py's DRAG), not the law the report is of; now at the parameters' own D
    (DRAG where they have none)."""
    from tpv_sym.verify import Checker, Context, Sampler, drag
    for params, D in ((Params(nu_eps=0.0, drag_ned_xy=0.3, drag_ned_z=0.5), "diag(0.3, 0.3, 0.5)"),
                      (Params(nu_eps=0.0), "diag(0.8, 0.8, 1.8)")):
        c = Context(params)
        got = list(drag.entries(Checker(c, Sampler(c.params, 30, seed=0))))
        assert [e.status for e in got] == ["holds"] * 3
        assert f"D_ned = {D} 1/s in the law and in the plant" in got[0].note, got[0].note


def test_settle_an_argument_holds_only_through_premises_that_hold_and_never_in_a_circle():
    """settle read the premises' statuses before settling them: A resting on B resting on a violated C
    still held (B became not checkable, A kept its holds); A and B resting on each other (or A on itself)
    both held, an argument certified from itself; rests_on='13 (box)' (a string) was read character by
    character by Checker.statement."""
    from tpv_sym.verify import Entry, settle

    def E(eq, status="holds", rests_on=()):
        return Entry(eq, "", "argument", status, 0.0, 0, rests_on=rests_on)
    chain = settle([E("A", rests_on=["B"]), E("B", rests_on=["C"]), E("C", "violated")])
    assert [e.status for e in chain] == ["not checkable", "not checkable", "violated"]
    assert "B (not checkable)" in chain[0].note
    cycle = settle([E("A", rests_on=["B"]), E("B", rests_on=["A"]), E("D", rests_on=["A"])])
    assert [e.status for e in cycle] == ["not checkable"] * 3 and "circular: A -> B -> A" in cycle[1].note
    assert settle([E("A", rests_on=["A"])])[0].status == "not checkable"
    good = settle([E("A", rests_on=["B"]), E("B", rests_on=["C"]), E("C", "holds")])
    assert [e.status for e in good] == ["holds"] * 3
    from tpv_sym.verify import Checker, Context, Sampler
    c = Context()
    e = Checker(c, Sampler(c.params, 1, seed=0)).statement("61", "", "holds", "", rests_on="59 (box)")
    assert e.rests_on == ["59 (box)"]


def test_statuses_refuses_an_unknown_group_and_takes_a_groups_name():
    """verify.statuses(ck, groups=["drag"]) reported {"'drag'": "raised TypeError"} as if the group had
    refused the law, skip=["drag"] skipped nothing, until=61 (a number) ran every group; now one line
    naming groups / skip / until, and a group may be named as its module ("drag", "tpv_sym.verify.drag")."""
    from tpv_sym.verify import Checker, Context, Sampler, statuses
    c = Context()
    ck = Checker(c, Sampler(c.params, 10, seed=0))
    for kw, says in (({"groups": ["bogus"]}, "groups: unknown group 'bogus'; the groups are kinematics, "),
                     ({"skip": ["drag2"]}, "skip: unknown group 'drag2'"),
                     ({"groups": [5]}, "groups: 5 is not a group"), ({"groups": 5}, "groups: must be groups"),
                     ({"until": 61}, "until: must be the equation of an entry")):
        with pytest.raises(ParameterError) as e:
            statuses(ck, **kw)
        assert str(e.value).startswith(says) and "\n" not in str(e.value), e.value
    drag_eqs = ["14-15 (drag extension)", "29 (drag extension)", "21 (drag extension)"]
    assert list(statuses(ck, groups=["drag"])) == drag_eqs == list(statuses(ck, groups="tpv_sym.verify.drag"))
    assert statuses(ck, groups=["drag", "projection"], skip=["projection"]).keys() == set(drag_eqs)
    assert list(statuses(ck, groups=["drag"], until="29 (drag extension)")) == drag_eqs[:2]


def test_verify_markdown_into_the_reports_file_is_refused(tmp_path, capsys):
    """verify --out r.txt --markdown ./r.txt wrote the JSON report, then the table over it: 'wrote' twice,
    the report gone.  Now exit 2, one line, before any computation."""
    from tpv_sym.cli.app import main
    r = tmp_path / "r.txt"
    assert main(["verify", "--samples", "1", "--quiet", "--out", str(r), "--markdown", str(tmp_path / "." / "r.txt")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "markdown: " in err and "is the --out report's file too" in err
    assert not r.exists()


@pytest.fixture
def signal_state():
    """A test that signals this process (through the command line's handlers): the received signal is
    cleared afterwards (interrupt.install() resets it), so no later interrupt.check() in this process
    raises it."""
    yield
    from tpv_sym import interrupt
    interrupt.install()


def test_a_signal_while_codegen_computes_leaves_the_folders_as_they_were(tmp_path, monkeypatch, capsys, signal_state):
    """SIGTERM to `codegen --params` into a generated folder while it computed the float build: the double
    build was already rewritten (its tpv_params.h new) and float/ held no tpv_params.h (exit 143): half a
    regeneration.  Now every file is computed first and written as one step: a signal while computing
    leaves both folders byte for byte as they were."""
    import os
    import signal

    from tpv_sym.cli.app import main
    from tpv_sym.codegen import export
    out = tmp_path / "gen"
    assert main(["codegen", "--out", str(out)]) == 0
    before = {p.relative_to(out): p.read_bytes() for p in out.rglob("*") if p.is_file()}
    f = tmp_path / "p.toml"
    f.write_text("k1 = 2.0\n")
    real_c = export.casadi_c

    def casadi_c(stem, funs, real="double"):
        if real == "float" and stem == "tpv_plant":
            os.kill(os.getpid(), signal.SIGTERM)        # tpv_sym.interrupt's handler raises Terminated here
        return real_c(stem, funs, real)

    monkeypatch.setattr(export, "casadi_c", casadi_c)
    assert main(["codegen", "--params", str(f), "--out", str(out)]) == 143
    assert "interrupted (SIGTERM)" in capsys.readouterr().err
    assert {p.relative_to(out): p.read_bytes() for p in out.rglob("*") if p.is_file()} == before


def _ff_journal(tmp_path, rows):
    (tmp_path / ff.Journal.NAME).write_text("\n".join(json.dumps(r) for r in [{"settings": _SETTINGS}, *rows]) + "\n")


_FF_ARGV = ["--sims", "rotorpy", "--vehicles", "crazyflie", "--cases", "hover", "--seeds", "1", "--paper-cases",
            "none", "--resume", "--dry-run"]


def test_resume_flies_again_the_flights_that_did_not_finish(tmp_path, capsys):
    """--resume kept a row 'timeout: stopped after 600 s' (or 'error: worker died', after a crash) as a
    finished flight: the table held the timeout for good, with nothing said.  Now it is flown again, with
    a note; one outside the run's selection stays, noted."""
    rows = [{**_ROW, "controller": "tpv_sym", "status": "timeout: stopped after 600 s"},
            {**_ROW, "controller": "reference", "status": "ok"},
            {**_ROW, "seed": 2, "controller": "tpv_sym", "status": "error: worker died (exit code -9)"}]
    _ff_journal(tmp_path, rows)
    assert ff.main(_FF_ARGV + ["--out", str(tmp_path)]) == 0
    out, err = capsys.readouterr()
    assert out.splitlines() == ["rotorpy crazyflie hover 1 tpv_sym", "1 flights to fly (1 of 2 already in the journal)"]
    assert "--resume: 1 flights of the journal did not finish (timeout or error; first: rotorpy crazyflie hover 1 " \
        "tpv_sym: timeout: stopped after 600 s); they are flown again" in err
    assert "1 flights that did not finish are outside this run's selection (first: rotorpy crazyflie hover 2 " \
        "tpv_sym)" in err


def test_resume_refuses_a_journal_holding_a_flight_twice(tmp_path, capsys):
    """A journal with two lines of one flight (two journals concatenated, a hand edit) kept the last line
    silently; the journal itself never writes a flight twice.  Now exit 2, one line naming both lines."""
    _ff_journal(tmp_path, [{**_ROW, "status": "ok", "rms_error_late": 0.01}, {**_ROW, "seed": 2, "status": "ok"},
                           {**_ROW, "status": "crash"}])
    assert ff.main(_FF_ARGV + ["--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "line 4 repeats the flight of line 2 (rotorpy crazyflie hover 1 reference): " \
        "delete one of the two" in err, err


# the signal is raised inside a weakref callback, whose exception Python swallows (prints as unraisable):
# that is the lost signal these tests stage, so the warning pytest makes of it is expected
@pytest.mark.filterwarnings("ignore::pytest.PytestUnraisableExceptionWarning")
def test_a_signal_casadi_loses_while_the_fmu_is_built_ends_the_build(tmp_path, monkeypatch, capsys, signal_state):
    """SIGTERM to `tpv-sym fmu` about 6 s in (while CasADi generated the sources) was lost inside CasADi's
    code and the FMU was written, exit 0 (measured: 1 of 5 delays).  Now the build checks for a signal
    before it writes the file: exit 143, the previous file kept.  The lost exception is made here as
    tune's was (a handler raising inside a weakref callback)."""
    import signal
    import weakref

    from tpv_sym.cli.app import main
    from tpv_sym.fmu import export
    pytest.importorskip("fmpy")
    if not gcc_available():
        pytest.skip("gcc not installed")
    out = tmp_path / "c.fmu"
    out.write_bytes(b"previous")
    real = export._compile

    def compile_losing_a_signal(*a, **k):
        class Box:
            pass
        b = Box()
        ref = weakref.ref(b, lambda _: signal.raise_signal(signal.SIGTERM))    # noqa: F841 (its callback runs)
        del b                                    # the handler's Terminated is printed "Exception ignored", lost
        return real(*a, **k)

    monkeypatch.setattr(export, "_compile", compile_losing_a_signal)
    assert main(["fmu", "--kind", "controller", "--out", str(out)]) == 143
    assert "interrupted (SIGTERM)" in capsys.readouterr().err and out.read_bytes() == b"previous"


# the signal is raised inside a weakref callback, whose exception Python swallows (prints as unraisable):
# that is the lost signal these tests stage, so the warning pytest makes of it is expected
@pytest.mark.filterwarnings("ignore::pytest.PytestUnraisableExceptionWarning")
def test_a_signal_casadi_loses_while_codegen_computes_ends_it_before_writing(tmp_path, monkeypatch, capsys, signal_state):
    """The same for `codegen`: a signal whose exception CasADi's code generation lost was never seen (every
    file written, exit 0); now checked after each file's sources are computed: exit 143, nothing written."""
    import signal
    import weakref

    from tpv_sym.cli.app import main
    from tpv_sym.codegen import export
    out = tmp_path / "gen"
    real_c = export.casadi_c
    lost = []

    def casadi_c(stem, funs, real="double"):
        if stem == "tpv_plant" and not lost:         # once: a second signal would end the process at once
            lost.append(stem)

            class Box:
                pass
            b = Box()
            ref = weakref.ref(b, lambda _: signal.raise_signal(signal.SIGTERM))    # noqa: F841
            del b
        return real_c(stem, funs, real)

    monkeypatch.setattr(export, "casadi_c", casadi_c)
    assert main(["codegen", "--out", str(out)]) == 143
    assert "interrupted (SIGTERM)" in capsys.readouterr().err
    assert not [p for p in out.rglob("*") if p.is_file()]
