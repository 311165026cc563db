"""tpv_sym in crazyflow (a second independent simulator: JAX/MuJoCo, first-principles rotors):
a take-off from rotors at rest.  Skipped without the crazyflow extra (pip install -e
".[crazyflow]"; not in the default test command: it brings JAX and MuJoCo).  The flights run in
a process of their own: crazyflow needs SCIPY_ARRAY_API=1 before SciPy's first import, which
this process has long done.  examples/flight_family.py flies the whole family."""
import importlib.util
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

pytestmark = pytest.mark.skipif(importlib.util.find_spec("crazyflow") is None,
                                reason="crazyflow is not installed (the crazyflow extra)")
ROOT = Path(__file__).resolve().parents[1]

FLIGHTS = r"""
import json, warnings
import numpy as np
warnings.simplefilter("ignore")
from tpv_sym import Controller, ParameterError, Params
from tpv_sym.integrations import crazyflow as cfm
rate = 500.0
p = cfm.vehicle_params("cf21B_500", rate)
out = {"envelopes": [cfm.vehicle_params(d, rate).derivation["max_reference_acceleration"][0] for d in cfm.DRONES],
       "Um": [cfm.vehicle_params(d, rate).Um for d in cfm.DRONES]}
ps = [cfm.vehicle_params(d, rate) for d in cfm.DRONES]
pp = [cfm.drone_params(d) for d in cfm.DRONES]
out["thrust_to_weight"] = [4 * float(q["thrust_max"]) / (float(q["mass"]) * 9.81) for q in pp]
out["theta_hat_min_times_m"] = [(v.theta0 - v.proj_B - v.proj_eps) * v.m for v in ps]
out["heavy_reserve"] = ["the nominal mass" in v.derivation["Um"][1] for v in ps]
plain = Controller(p, backend="c", sample_rate=rate)
res = cfm.fly("cf21B_500", plain, cfm.Hover((0, 0, 1.0)), 1.2, rate)
h = res["control"]["tpv_health"]
out["plain_fault"] = plain.first_fault is not None
out["plain_unhealthy_after_fault"] = float(np.mean(h[np.argmax(h != 0):] != 0)) if np.any(h != 0) else 0.0
ctl = Controller(p, backend="c", sample_rate=rate, recovery=True)
res = cfm.fly("cf21B_500", ctl, cfm.Hover((0, 0, 1.0)), 6.0, rate)
m = cfm.metrics(res, "cf21B_500", t_transient=5.0)
out.update({k: m[k] for k in ("saturated_fraction", "law_at_end", "fly_away", "max_error_late", "estimates_max")})
out["start_z"] = float(res["state"]["x"][0, 2])
out["start_rpm"] = float(np.max(res["control"]["cmd_motor_speeds"][0]))
# the rotor-lag compensation: its allocation is crazyflow's, its rotor model crazyflow's rotors
from crazyflow.control import Control
from crazyflow.control.mellinger.control import force_torque2rotor_vel
from crazyflow.drones import Drone
from crazyflow.dynamics import Dynamics
from crazyflow.sim import Sim
import jax.numpy as jnp
d = "cf2x_L250"
q = cfm.drone_params(d)
sim = Sim(drone=Drone(d), dynamics=Dynamics.first_principles, control=Control.force_torque, freq=500,
          attitude_freq=500, force_torque_freq=500)
ft = {k: np.asarray(v) for k, v in sim.data.controls.force_torque.params.items()}
tau_f = cfm.compensated_lag("auto", q, 1 / rate)
lead = cfm.RotorLagCompensation(q, ft, tau_f, 1 / rate)
T, tq = 0.3, np.array([1e-4, -2e-4, 5e-5])
out["alloc_err"] = float(np.max(np.abs(np.asarray(force_torque2rotor_vel(jnp.array([T]), jnp.array(tq), **ft)).ravel()
                                       - lead.rpm(np.clip(lead.A @ np.r_[T, tq], lead.f_lo, lead.f_hi)))))
hover = float(q["mass"]) * 9.81
rpm, model = [], []
for k in range(150):
    sim.force_torque_control(np.r_[lead(hover, np.zeros(3) if k < 100 else tq)].reshape(1, 1, 4))
    sim.step(1)
    rpm.append(np.asarray(sim.data.states.rotor_vel, float).ravel())
    model.append(lead.x.copy())
sim.close()
rpm, w_h = np.array(rpm), float(lead.rpm(hover / 4))
out["model_err"] = float(np.max(np.abs(rpm - np.array(model))) / w_h)
out["t_half"] = float(np.argmax(rpm[:, 0] > w_h / 2) / rate)
out["tau"] = [cfm.motor_time_constant(q), tau_f]
out["derivations"] = [{k: cfm.vehicle_params(d, rate, lag_compensation=c).derivation[k] for k in ("omega_att", "lambda_theta")}
                      for c in (None, "auto")]
# the noise= pass-through: for_vehicle's noise rules with crazyflow's own max_moment, max_yaw_moment
d = "cf21B_500"
exact, noisy = cfm.vehicle_params(d, rate), cfm.vehicle_params(d, rate, noise=1e-3)
q = cfm.drone_params(d)
sig = dict.fromkeys(("position", "velocity", "attitude", "rate"), 1e-3)
direct = Params.for_vehicle(float(q["mass"]), 0.2, tuple(float(j) for j in np.diag(np.asarray(q["J"]).reshape(3, 3))),
                            4 * float(q["thrust_max"]), rate, g=9.81, motor_time_constant=cfm.motor_time_constant(q),
                            compensated_lag=cfm.compensated_lag("auto", q, 1 / rate),
                            lag_uncertainty=cfm.COMPENSATED_LAG_UNCERTAINTY_NOISE, pole_lag_margin=False, noise=sig,
                            max_moment=cfm.max_moment(d), max_yaw_moment=cfm.max_yaw_moment(d))
out["noise_derivations"] = [{k: list(v) for k, v in p.derivation.items()} for p in (exact, noisy, direct)]
out["noise_tau_m"] = cfm.motor_time_constant(q)
# max_moment, max_yaw_moment: crazyflow's own allocation at the hover thrust reaches a rotor limit there
a = cfm.allocation_params(d)
M, L, t2t, k = a["mixing_matrix"], float(a["L"]), float(a["thrust2torque"]), np.ravel(a["rpm2thrust"])
achieved = []
for axis, moment in ((0, cfm.max_moment(d)), (2, cfm.max_yaw_moment(d))):
    row = []
    for scale in (0.99, 1.05):
        tq = np.zeros(3)
        tq[axis] = scale * moment
        w = np.asarray(force_torque2rotor_vel(jnp.array([float(q["mass"]) * 9.81]), jnp.array(tq), **a), float).ravel()
        f = k[0] + k[1] * w + k[2] * w * w
        row.append(float(M[axis] @ f * (L if axis < 2 else t2t)) / (scale * moment))
    achieved.append(row)
out["moment_achieved"] = achieved
errors = []
for call in (lambda: cfm.vehicle_params("hb_x500", rate),
             lambda: cfm.vehicle_params("cf2x_L250", rate, compensated_lag=0.01),    # not the compensation's tau_f
             lambda: cfm.fly("cf21B_500", Controller(cfm.vehicle_params("cf21B_500", 250.0), sample_rate=250.0),
                             cfm.Hover(), 0.1, rate)):
    try:
        call()
    except ParameterError as e:
        errors.append(e.parameter)
out["errors"] = errors
out["told_lag_ok"] = cfm.vehicle_params("cf2x_L250", rate, compensated_lag=cfm.compensated_lag(
    "auto", cfm.drone_params("cf2x_L250"), 1 / rate)).derivation == cfm.vehicle_params("cf2x_L250", rate).derivation
print("RESULT " + json.dumps(out))
"""


@pytest.fixture(scope="module")
def flights(tmp_path_factory):
    env = {**os.environ, "SCIPY_ARRAY_API": "1", "PYTHONPATH": str(ROOT)}
    p = subprocess.run([sys.executable, "-c", FLIGHTS], cwd=tmp_path_factory.mktemp("crazyflow"), env=env, capture_output=True, text=True,
                       timeout=600)
    assert p.returncode == 0, p.stderr[-2000:]
    (line,) = [ln for ln in p.stdout.splitlines() if ln.startswith("RESULT ")]
    return json.loads(line[len("RESULT "):])


def test_take_off_from_rest_recovers(flights):
    """cf21B_500 from the floor, rotors at 0 RPM, to a hover at 1 m: without recovery the first
    saturated step (the rotors cannot yet lift it) leaves it unhealthy on nearly every later step
    (the law runs only on a step whose check passes with xc frozen); with it the supervisor
    flies the saturated law (mode "saturated"), the law comes back and holds within 3 cm from
    5 s to 6 s (the stock controller: 9 cm, tpv_sym/integrations/README.md)."""
    f = flights
    assert f["plain_fault"] and f["plain_unhealthy_after_fault"] > 0.9
    assert f["start_z"] == 0 and f["start_rpm"] == 0
    assert f["saturated_fraction"] > 0 and f["law_at_end"] and not f["fly_away"]
    assert f["max_error_late"] < 0.03 and f["estimates_max"] < 10


def test_low_thrust_to_weight_rule(flights):
    """The drones that lift less than 1.71 times their weight (cf2x_L250, P250) keep +-20 % with the
    heavy reserve, the others the plain reserve rule; on every drone theta_hat can reach the 1/m of
    a 20 % heavier drone (at +-5 % the L250 20 % heavy never left the floor)."""
    f = flights
    assert f["heavy_reserve"] == [tw < 1.71 for tw in f["thrust_to_weight"]] == [True, True, False, False]
    assert all(t <= 1 / 1.2 for t in f["theta_hat_min_times_m"])


def test_vehicle_params_and_bad_input(flights):
    assert all(0 < e < u for e, u in zip(flights["envelopes"], flights["Um"]))
    assert flights["errors"] == ["drone", "compensated_lag", "rate"]
    assert flights["told_lag_ok"]            # the compensation's own tau_f, told again, is no contradiction


def test_rotor_lag_compensation(flights):
    """The compensation inverts crazyflow's own allocation, its model of the rotors follows
    crazyflow's rotors (to float32 rounding), a take-off from 0 RPM reaches half the hover speed
    in less than the uncompensated first-order's tau_m ln 2 (the lead, clipped at the RPM limit),
    and vehicle_params tells for_vehicle the compensated lag tau_f = tau_m / 2 with the
    compensated-lag rule's margin (lag_uncertainty 1: omega_att = 1/tau_m, 1.5 times the
    uncompensated 1/(1.5 tau_m); theta_hat's pole rule sees omega_att tau_f = 1/2)."""
    f = flights
    tau_m, tau_f = f["tau"]
    assert f["alloc_err"] < 1e-3 and f["model_err"] < 1e-4
    assert tau_f == pytest.approx(tau_m / 2) and f["t_half"] < 0.693 * tau_m
    plain, lead = f["derivations"]
    assert plain["omega_att"][0] == pytest.approx(1 / (1.5 * tau_m)) and lead["omega_att"][0] == pytest.approx(1 / tau_m)
    assert "omega_att tau = 0.667" in plain["lambda_theta"][1] and "omega_att tau = 0.5 " in lead["lambda_theta"][1]


def test_noise_is_passed_to_for_vehicle(flights):
    """vehicle_params(noise=) is for_vehicle's noise derivation with crazyflow's max_moment and
    max_yaw_moment: the same Params as for_vehicle called with them, and the noise rules act (the
    integral action's pole the gated k1/2 as without noise, k1 being capped at Um/V_ERR <= k3/2, the dead-zones
    of (37), (46)-(47)), with the lag
    margin COMPENSATED_LAG_UNCERTAINTY_NOISE and theta_hat's pole judged at the compensated lag.  max_moment and
    max_yaw_moment are what crazyflow's own allocation delivers at the hover thrust before a rotor
    reaches a limit: 99 % of them arrives whole, 105 % does not."""
    f = flights
    exact, noisy, direct = f["noise_derivations"]
    assert noisy == direct
    assert "k1/2" in exact["lambda_b"][1] and "k1/2" in noisy["lambda_b"][1]
    assert "noise-free position loop" in noisy["lambda_b"][1] and noisy["k1"][0] <= noisy["k3"][0] / 2
    # theta_hat's pole rule under noise judges the compensated lag as told: omega_att tau_f = 1/(2 L) = 1/3 <= 3/8
    assert "pole K_I/K_P = k1/2 (omega_att tau = 0.5 " in exact["lambda_theta"][1]
    assert "pole K_I/K_P = k1/2 (omega_att tau = 0.333 " in noisy["lambda_theta"][1]
    assert "s2_dead_zone" in noisy and "Omega_dead_zone" in noisy and "s2_dead_zone" not in exact
    tau_m = f["noise_tau_m"]
    assert exact["omega_att"][0] == pytest.approx(1 / tau_m)
    from tpv_sym.integrations.crazyflow import COMPENSATED_LAG_UNCERTAINTY_NOISE   # crazyflow itself is not imported
    assert noisy["omega_att"][0] == pytest.approx(1 / (COMPENSATED_LAG_UNCERTAINTY_NOISE * tau_m))
    for (inside, beyond) in f["moment_achieved"]:
        assert inside == pytest.approx(1.0, abs=1e-4) and beyond < 0.99
