"""Params.for_vehicle: derived values meet the conditions they are derived from."""
import math

import numpy as np
import pytest

from tpv_sym import Controller, ParameterError, Params
from tpv_sym.layout import NREF
from tpv_sym.params.vehicles import LAG_UNCERTAINTY, MOMENT_RESERVE, print_derivation

HB = dict(mass=0.5, mass_uncertainty=0.2, J=(3.65e-3, 3.68e-3, 7.03e-3), max_thrust=50.13, sample_rate=200.0,
          motor_time_constant=0.005)
CF = dict(mass=0.03, mass_uncertainty=0.2, J=(1.43e-5, 1.43e-5, 2.89e-5), max_thrust=0.575, sample_rate=200.0,
          motor_time_constant=0.072)


@pytest.mark.parametrize("v", [HB, CF], ids=["hummingbird", "crazyflie"])
def test_derived_conditions(v):
    p = Params.for_vehicle(**v)
    m, d = v["mass"], v["mass_uncertainty"]
    for mm in np.linspace(m * (1 - d), m * (1 + d), 21):            # the interval contains every 1/m
        assert abs(1 / mm - p.theta0) <= p.proj_B * (1 + 1e-12)
    th_min = p.theta0 - p.proj_B - p.proj_eps
    assert th_min > 0 and p.Um < p.g
    T_worst = math.sqrt(2 * p.Um ** 2 + (p.g + p.Um) ** 2) / th_min   # (63) at the corner of the box
    assert T_worst <= (1 - MOMENT_RESERVE) * v["max_thrust"] * (1 + 1e-9)
    assert p.theta0 + p.theta_bar_hat0 == pytest.approx(1 / m)
    D = p.derivation
    assert p.um1 + D["max_reference_acceleration"][0] == pytest.approx(p.Um)
    assert (p.k3 + p.epsilon / (p.kappa2_0 * p.sigma2)) / v["sample_rate"] < 0.5
    for name in ("Um", "um1", "k1", "k2", "k3", "c1", "c2", "kq", "theta0", "proj_B", "sigma1", "sigma2"):
        assert D[name][0] == getattr(p, name) and D[name][1]            # every value has its reason
    assert "theta0" in print_derivation(p) and print_derivation(Params()).startswith("(not")


def test_attitude_gains_scale_with_inertia():
    a = Params.for_vehicle(**HB)
    b = Params.for_vehicle(**{**HB, "J": tuple(2 * j for j in HB["J"])})
    assert b.c2 == pytest.approx(2 * a.c2) and b.kq == pytest.approx(2 * a.kq) and b.c1 == a.c1
    slow = Params.for_vehicle(**{**HB, "motor_time_constant": 0.1})   # a slower motor slows every loop
    assert slow.derivation["omega_att"][0] == pytest.approx(10.0 / LAG_UNCERTAINTY) and slow.k3 < a.k3
    plain = Params.for_vehicle(**{**HB, "motor_time_constant": 0.1}, lag_uncertainty=1)   # no margin: 1/tau_m
    assert plain.derivation["omega_att"][0] == pytest.approx(10.0) and plain.k3 > slow.k3
    for bad in (0.5, float("nan"), True):
        with pytest.raises(ParameterError, match="lag_uncertainty"):
            Params.for_vehicle(**HB, lag_uncertainty=bad)


def test_hover_thrust_is_the_weight_and_healthy():
    p = Params.for_vehicle(**HB)
    ctl = Controller(p, backend="casadi", sample_rate=HB["sample_rate"])
    x = np.r_[np.zeros(6), 0, 0, 0, 1, np.zeros(3)]
    T, G = ctl.step(0.0, x, np.zeros(NREF))
    assert T == pytest.approx(HB["mass"] * p.g, rel=1e-12) and np.allclose(G, 0, atol=1e-12)
    assert ctl.health.ok


@pytest.mark.parametrize("change, name", [
    ({"mass": -1}, "mass"), ({"mass_uncertainty": 0.6}, "mass_uncertainty"), ({"J": (1, 2)}, "J"),
    ({"J": (1, 0, 1)}, "J"), ({"max_thrust": 4.0}, "max_thrust"), ({"sample_rate": 0}, "sample_rate"),
    ({"sample_rate": "fast"}, "sample_rate"), ({"motor_time_constant": -1}, "motor_time_constant"),
    ({"disturbance_bound": 30.0}, "disturbance_bound")])
def test_bad_input_names_the_parameter(change, name):
    with pytest.raises(ParameterError) as e:
        Params.for_vehicle(**{**HB, **change})
    assert e.value.parameter == name


@pytest.mark.parametrize("v", [HB, CF], ids=["hummingbird", "crazyflie"])
def test_yaw_axis_gains_give_yaw_the_tilt_bandwidth(v):
    """yaw_axis_gains: the linearised body-z dynamics 2 J3 e'' + 2 c2_3 e' + (c1_3 c2_3 + kq) e = 0
    get the tilt axes' characteristic polynomial scaled by J3/J_ref (same omega_att, zeta = 1)."""
    paper = Params.for_vehicle(**v)
    p = Params.for_vehicle(**v, yaw_axis_gains=True)
    assert (paper.c1_yaw_ratio, paper.c2_yaw_ratio) == (1.0, 1.0)       # default: the paper's scalar gains
    Jr, J3 = max(v["J"][:2]), v["J"][2]
    w = p.derivation["omega_att"][0]
    c1_3, c2_3 = p.c1 * p.c1_yaw_ratio, p.c2 * p.c2_yaw_ratio
    assert 2 * c2_3 / (2 * J3) == pytest.approx(2 * w)                    # 2 zeta omega, zeta = 1
    assert (c1_3 * c2_3 + p.kq) / (2 * J3) == pytest.approx(w ** 2)       # omega^2
    assert (p.c1 * p.c2 + p.kq) / (2 * Jr) == pytest.approx(w ** 2)       # the tilt axes, unchanged
    for name in ("c1", "c2", "kq", "k1", "k3", "Um"):
        assert getattr(p, name) == getattr(paper, name)
    # the ratios are in the generated-C parameter vector
    from tpv_sym.layout import PAR
    vec = p.controller_vector()
    assert vec[PAR.index("c2_yaw_ratio")] == pytest.approx(J3 / Jr)


def _law(p):
    return {k: v for k, v in p.to_dict().items() if k != "derivation"}


@pytest.mark.parametrize("v", [HB, CF], ids=["hummingbird", "crazyflie"])
def test_yaw_recipe_is_one_setting(v):
    """yaw=True: yaw_tracking = shortest_rotation = 1 with the yaw-axis gains, each in the derivation;
    yaw_axis_gains=False still switches the gains off."""
    y = Params.for_vehicle(**v, yaw=True)
    by_hand = Params.for_vehicle(**v, yaw_axis_gains=True).replace(yaw_tracking=1.0, shortest_rotation=1.0)
    assert _law(y) == _law(by_hand) and _law(y) != _law(Params.for_vehicle(**v))
    assert y.derivation["yaw_tracking"][0] == y.derivation["shortest_rotation"][0] == 1.0
    plain = Params.for_vehicle(**v, yaw=True, yaw_axis_gains=False)
    assert (plain.yaw_tracking, plain.c1_yaw_ratio, plain.c2_yaw_ratio) == (1.0, 1.0, 1.0)
    assert Params.for_vehicle(**v).yaw_tracking == 0.0 and "yaw_tracking" not in Params.for_vehicle(**v).derivation


@pytest.mark.parametrize("name", ["c1_yaw_ratio", "c2_yaw_ratio"])
def test_yaw_ratios_must_be_positive(name):
    with pytest.raises(ParameterError, match=name):
        Params(**{name: 0.0}).validate()


@pytest.mark.parametrize("v", [HB, CF, {**CF, "compensated_lag": 0.018}, {**HB, "sample_rate": 50.0}],
                         ids=["hummingbird", "crazyflie", "crazyflie-compensated", "hb-50Hz"])
def test_lambda_theta_is_the_integral_action_rule(v):
    """(38) linearised about hover is integral action on s1 with K_I = lambda_theta m^2 g^2 against
    f_d's linear gain K_P = k2 + um1/sigma1: its pole K_I/K_P is k1/2, or k1/5 where the rotors lag
    at the attitude bandwidth (omega_att tau > 3/4, tau the lag the law sees), unless one Euler
    step could take theta_hat more than halfway from its band to 0."""
    p = Params.for_vehicle(**v)
    tau = v.get("compensated_lag", v["motor_time_constant"])
    div = 2 if p.derivation["omega_att"][0] * tau <= 0.75 else 5
    assert div == 2                             # with the lag margin the told rotors keep up (omega_att tau = 2/3)
    assert Params.for_vehicle(**v, lag_uncertainty=1).derivation["lambda_theta"][1].count("k1/5") == (v is CF)
    m, g = v["mass"], p.g
    K_I, K_P = p.lambda_theta * m * m * g * g, p.k2 + p.um1 / p.sigma1
    th_min = p.theta0 - p.proj_B - p.proj_eps
    T_worst = math.sqrt(2 * p.Um ** 2 + (g + p.Um) ** 2) / th_min
    step = p.lambda_theta * math.sqrt(3) * T_worst / v["sample_rate"]
    assert step <= th_min / 2 * (1 + 1e-12)
    assert K_I / K_P == pytest.approx(p.k1 / div) or step == pytest.approx(th_min / 2)
    assert p.lambda_theta > p.proj_B / (m * g)           # faster than the first rule (tpv_sym/params/README.md)


@pytest.mark.parametrize("E", [600.0, 3600.0])
def test_adaptive_layers_last_the_endurance(E):
    """kappa1' (17) and kappa2' (31) are at most lambda1 um1 sigma1 and lambda2 um2 sigma2 in size,
    whatever s1, s2 do; for_vehicle's lambdas keep both >= 1/2 for `endurance` seconds."""
    import casadi as ca
    from tpv_sym.layout import PAR
    from tpv_sym.model.translational import kappa1_dot, kappa2_dot
    p = Params.for_vehicle(**CF, endurance=E)
    P = PAR.split(ca.DM(p.controller_vector()))
    rng = np.random.default_rng(1)
    worst1 = max(abs(float(kappa1_dot(ca.DM(rng.normal(size=3) * 10 ** rng.uniform(-4, 2)), k, P)))
                 for k in np.linspace(0.5, 1, 20) for _ in range(20))
    worst2 = max(abs(float(kappa2_dot(ca.DM(rng.normal(size=3) * 10 ** rng.uniform(-4, 2)), k, p.epsilon, P)))
                 for k in np.linspace(0.5, 1, 20) for _ in range(20))          # mu1_hat = epsilon: um2 = 2 epsilon
    assert worst1 <= p.lambda1 * p.um1 * p.sigma1 * (1 + 1e-12)
    assert worst2 <= p.lambda2 * 2 * p.epsilon * p.sigma2 * (1 + 1e-12)
    assert p.kappa1_0 - E * p.lambda1 * p.um1 * p.sigma1 == pytest.approx(0.5)
    assert p.kappa2_0 - E * p.lambda2 * 2 * p.epsilon * p.sigma2 == pytest.approx(0.5)
    with pytest.raises(ParameterError, match="endurance"):
        Params.for_vehicle(**CF, endurance=0)


def test_derivation_is_a_field_kept_by_replace_and_params_json(tmp_path):
    from types import SimpleNamespace

    import numpy as np

    from tpv_sym import files
    p = Params.for_vehicle(**CF)
    assert p.derivation["theta0"][0] == p.theta0 and p.replace(k1=1.0).derivation == p.derivation
    assert "derivation" not in p.to_dict() and p == p.replace(derivation=None)   # not a parameter
    run = SimpleNamespace(params=p, x0=np.zeros(13), seed=None, t_final=1.0, settings={}, status="converged",
                          reason="", t=np.zeros(1))
    files.write_params(run, tmp_path / "params.json")
    back = Params.load(tmp_path / "params.json")
    assert back == p and back.derivation["theta0"][0] == p.theta0
    assert print_derivation(back) == print_derivation(p)


def test_compensated_lag_changes_only_the_integral_action():
    """A rotor-lag compensation outside the law (compensated_lag) leaves the bandwidth rule on
    tau_m and every other gain as they were; lambda_theta's pole moves from k1/5 to k1/2."""
    a = Params.for_vehicle(**CF, lag_uncertainty=1)        # omega_att = 1/tau_m: the rotors lag at it
    b = Params.for_vehicle(**CF, compensated_lag=0.018, lag_uncertainty=1)
    da, db = a.to_dict(), b.to_dict()
    assert [k for k in da if da[k] != db[k]] == ["lambda_theta"]
    assert b.lambda_theta / a.lambda_theta == pytest.approx(5 / 2)
    assert a.derivation["omega_att"] == b.derivation["omega_att"]
    with pytest.raises(ParameterError, match="compensated_lag"):
        Params.for_vehicle(**CF, compensated_lag=-1.0)


HB_QUAD = {"mass": 0.5, "Ixx": 3.65e-3, "Iyy": 3.68e-3, "Izz": 7.03e-3, "num_rotors": 4, "k_eta": 5.57e-06,
           "k_m": 1.36e-07, "rotor_speed_min": 0, "rotor_speed_max": 1500, "tau_m": 0.005,
           "rotor_pos": {f"r{i}": np.array([sx * 0.12020815, sy * 0.12020815, 0.0])
                         for i, (sx, sy) in enumerate(((1, 1), (1, -1), (-1, -1), (-1, 1)), 1)}}   # RotorPy's


def test_noise_aware_bandwidths_meet_the_torque_budget_and_change_nothing_without_noise():
    from tpv_sym.integrations.rotorpy import max_moment, mocap_noise, vehicle_params
    from tpv_sym.params import noise as nm
    M = max_moment(HB_QUAD)
    assert M == pytest.approx(0.5 * 9.81 / 4 * 4 * 0.12020815)        # each rotor down to 0 and up by as much
    sig = mocap_noise(200.0)
    assert sig == pytest.approx({"position": 5e-3, "velocity": 5e-2, "attitude": 5e-3, "rate": 5e-3})
    plain, noisy = vehicle_params(HB_QUAD, 200.0), vehicle_params(HB_QUAD, 200.0, noise="mocap")
    D = noisy.derivation
    w_att, w_t = D["omega_att"][0], D["omega_translational"][0]
    J = max(HB_QUAD["Ixx"], HB_QUAD["Iyy"])
    budget = nm.NOISE_TORQUE_FRACTION * M / 2
    assert nm.attitude_torque(sig, J, w_att) == pytest.approx(budget, rel=1e-6)           # the cap is active
    assert nm.translational_torque(sig, J, w_att, w_t, noisy.k1) <= budget * (1 + 1e-6)
    assert w_t < w_att < plain.derivation["omega_att"][0] and noisy.Omega_dead_zone > 0 and plain.Omega_dead_zone == 0
    assert noisy.k3 == pytest.approx(w_t / 2) and noisy.sigma1 == pytest.approx(noisy.um1 / w_t)
    same = Params.for_vehicle(0.5, 0.2, (3.65e-3, 3.68e-3, 7.03e-3), 50.1, 200.0, 0.005, noise=None)
    assert same == Params.for_vehicle(0.5, 0.2, (3.65e-3, 3.68e-3, 7.03e-3), 50.1, 200.0, 0.005)


def test_dead_zone_of_mu1_hat_only_where_its_projection_is_off():
    """Under noise the dead-zone of (37) (s2_dead_zone) is left out while mu1_hat's projection onto
    [0, epsilon] bounds it (the default, mu1_dead_zone=None); it is set at the noise level with
    estimate_bounds=False (else (37) grows without bound under noise) or mu1_dead_zone=True.  The
    dead-zone of (46)-(47) stays in every case; without noise there is none, and asking for one is
    refused (it would be ignored)."""
    from tpv_sym.integrations.rotorpy import mocap_noise, vehicle_params
    from tpv_sym.params import noise as nm
    noisy = vehicle_params(HB_QUAD, 200.0, noise="mocap")
    asked = vehicle_params(HB_QUAD, 200.0, noise="mocap", mu1_dead_zone=True)
    unbounded = vehicle_params(HB_QUAD, 200.0, noise="mocap", estimate_bounds=False)
    assert noisy.s2_dead_zone == 0 and noisy.mu1_hat_bound == noisy.epsilon > 0
    assert "mu1_dead_zone" in noisy.derivation["s2_dead_zone"][1]
    zone = nm.dead_zones(mocap_noise(200.0), vars(noisy), noisy.derivation["omega_translational"][0])
    assert asked.s2_dead_zone == pytest.approx(zone["s2_dead_zone"][0]) and asked.s2_dead_zone > 0
    assert unbounded.s2_dead_zone == pytest.approx(zone["s2_dead_zone"][0]) and unbounded.mu1_hat_bound == 0
    assert noisy.Omega_dead_zone == asked.Omega_dead_zone == unbounded.Omega_dead_zone > 0
    assert asked.replace(s2_dead_zone=0.0) == noisy.replace(derivation=asked.derivation)
    assert vehicle_params(HB_QUAD, 200.0, mu1_dead_zone=False) == vehicle_params(HB_QUAD, 200.0)
    with pytest.raises(ParameterError) as e:
        vehicle_params(HB_QUAD, 200.0, mu1_dead_zone=True)
    assert e.value.parameter == "mu1_dead_zone"
    with pytest.raises(ParameterError) as e:
        vehicle_params(HB_QUAD, 200.0, noise="mocap", mu1_dead_zone=0.5)
    assert e.value.parameter == "mu1_dead_zone"


def test_mass_estimate_pole_under_noise_follows_the_rotor_lag():
    """Under noise lambda_theta's pole K_I/K_P is k1/2 where the slowest rotors the lag margin allows
    keep up with the attitude bandwidth (L omega_att tau <= NOISE_LAGGING: the Hummingbird, tau_m =
    5 ms), k1/5 where they do not (the same vehicle with rotors ten times slower, as the Crazyflies'
    and the PX4 vehicle's)."""
    from tpv_sym.integrations.rotorpy import vehicle_params
    from tpv_sym.params.vehicles import NOISE_LAGGING

    def pole(qp):
        p = vehicle_params(qp, 200.0, noise="mocap", lag_compensation=None)
        m, g = qp["mass"], p.g
        lag = LAG_UNCERTAINTY * p.derivation["omega_att"][0] * qp["tau_m"]
        return p.lambda_theta * m * m * g * g / (p.k2 + p.um1 / p.sigma1) / p.k1, lag

    fast, lag_fast = pole(HB_QUAD)
    slow, lag_slow = pole({**HB_QUAD, "tau_m": 0.05})
    assert lag_fast <= NOISE_LAGGING < lag_slow
    assert fast == pytest.approx(1 / 2) and slow == pytest.approx(1 / 5)


CF_QUAD = {"mass": 0.03, "Ixx": 1.43e-05, "Iyy": 1.43e-05, "Izz": 2.89e-05, "num_rotors": 4, "k_eta": 2.3e-08,
           "k_m": 7.8e-10, "rotor_speed_min": 0, "rotor_speed_max": 2500, "tau_m": 0.072,
           "rotor_pos": {f"r{i}": np.array([sx * 0.03040559, sy * 0.03040559, 0.0])
                         for i, (sx, sy) in enumerate(((1, 1), (1, -1), (-1, -1), (-1, 1)), 1)}}   # RotorPy's


def test_integral_action_pole_under_noise_is_the_gated_one_where_k1_is_capped():
    """Under noise b_hat's pole lambda_b/K_P is k1/2 (B_RATE_DIVISOR_GATED, as without noise) where
    Um/V_ERR caps k1 at or below K1_RATIO k3, the noise-free position loop (RotorPy's Crazyflie), and
    k1/10 (B_RATE_DIVISOR_NOISE) where the noise's ratio 0.75 k3 sets k1 (the Hummingbird); ungated
    k1/10 under noise in both; without noise the gated pole is k1/2."""
    from tpv_sym.integrations.rotorpy import vehicle_params
    from tpv_sym.params.vehicles import B_RATE_DIVISOR_GATED, B_RATE_DIVISOR_NOISE, K1_RATIO, V_ERR

    def pole(p):
        return p.lambda_b / (p.k2 + p.um1 / p.sigma1) / p.k1

    cf, hb = vehicle_params(CF_QUAD, 200.0, noise="mocap"), vehicle_params(HB_QUAD, 200.0, noise="mocap")
    assert cf.k1 == pytest.approx(cf.Um / V_ERR) and cf.k1 <= K1_RATIO * cf.k3
    assert hb.k1 > K1_RATIO * hb.k3
    assert pole(cf) == pytest.approx(1 / B_RATE_DIVISOR_GATED) and pole(hb) == pytest.approx(1 / B_RATE_DIVISOR_NOISE)
    for q in (CF_QUAD, HB_QUAD):
        assert pole(vehicle_params(q, 200.0, noise="mocap", integral_gate=False)) == pytest.approx(1 / B_RATE_DIVISOR_NOISE)
        assert pole(vehicle_params(q, 200.0)) == pytest.approx(1 / B_RATE_DIVISOR_GATED)
    assert "noise-free position loop" in cf.derivation["lambda_b"][1]


def test_noise_pole_rule_judges_the_lag_margins_slowest_rotors():
    """With the lag margin L and a rotor-lag compensation that halves the lag the law sees
    (omega_att tau_f = 1/(2 L) = 1/3 <= NOISE_LAGGING, as RotorPy's PX4 SIH vehicle), the told rotors
    keep up but rotors L times slower do not: the pole is k1/5 (pole_lag_margin=True, the default),
    k1/2 when judged at the told lag (pole_lag_margin=False); without noise the rule is unchanged."""
    from tpv_sym.integrations.rotorpy import vehicle_params
    from tpv_sym.params.vehicles import NOISE_LAGGING

    qp = {**HB_QUAD, "tau_m": 0.05}
    def ratio(**kw):
        p = vehicle_params(qp, 200.0, lag_compensation=0.025, **kw)
        m, g = qp["mass"], p.g
        return p.lambda_theta * m * m * g * g / (p.k2 + p.um1 / p.sigma1) / p.k1, p

    margin, p = ratio(noise="mocap")
    told, _ = ratio(noise="mocap", pole_lag_margin=False)
    lag = p.derivation["omega_att"][0] * 0.025
    assert lag <= NOISE_LAGGING < LAG_UNCERTAINTY * lag
    assert margin == pytest.approx(1 / 5) and told == pytest.approx(1 / 2)
    assert ratio()[1] == ratio(pole_lag_margin=False)[1]


def test_yaw_rule_under_noise_keeps_the_yaw_noise_torque_within_its_budget():
    """Under noise with max_yaw_moment (RotorPy: n k_m/k_eta df), the scalar gains' yaw noise torque
    J_ref omega_att^2 sigma_q + 2 J_ref omega_att sigma_w exceeds half the budget
    NOISE_TORQUE_FRACTION max_yaw_moment on the Hummingbird (its drag torque is 1/5 of its tilt
    moment): the yaw-axis gains then run at omega_yaw, zeta = 1, with c1_3 c2_3 + kq = 2 J3 omega_yaw^2,
    at the slowest the scalar kq allows (c1_3 = YAW_C1_FLOOR c1) where the budget cannot be met.
    max_yaw_moment=None keeps the scalar gains; without noise nothing changes."""
    from tpv_sym.integrations.rotorpy import max_yaw_moment, mocap_noise, vehicle_params
    from tpv_sym.params import noise as nm

    sig, M3 = mocap_noise(200.0), max_yaw_moment(HB_QUAD)
    f_hover = HB_QUAD["mass"] * 9.81 / 4
    assert M3 == pytest.approx(4 * HB_QUAD["k_m"] / HB_QUAD["k_eta"] * f_hover)
    p = vehicle_params(HB_QUAD, 200.0, noise="mocap")
    off = vehicle_params(HB_QUAD, 200.0, noise="mocap", max_yaw_moment=None)
    w, Jr, J3 = p.derivation["omega_att"][0], 3.68e-3, 7.03e-3
    w3 = p.derivation["omega_yaw"][0]
    assert nm.attitude_torque(sig, Jr, w) > nm.NOISE_TORQUE_FRACTION * M3 / 2
    c1_3, c2_3 = p.c1 * p.c1_yaw_ratio, p.c2 * p.c2_yaw_ratio
    assert c2_3 == pytest.approx(2 * J3 * w3) and c1_3 * c2_3 + p.kq == pytest.approx(2 * J3 * w3 ** 2)
    assert w3 < w and c1_3 == pytest.approx(nm.YAW_C1_FLOOR * p.c1)          # floored: the budget is not met
    assert off.c1_yaw_ratio == 1 and off.c2_yaw_ratio == 1 and "omega_yaw" not in off.derivation
    assert nm.attitude_torque(sig, J3, w3) < nm.attitude_torque(sig, Jr, w)
    roomy = vehicle_params(HB_QUAD, 200.0, noise="mocap", max_yaw_moment=100 * M3)     # budget met: unchanged
    assert roomy.c1_yaw_ratio == 1 and roomy.c2_yaw_ratio == 1
    assert vehicle_params(HB_QUAD, 200.0) == vehicle_params({k: v for k, v in HB_QUAD.items() if k != "k_m"}, 200.0)
    with pytest.raises(ParameterError, match="max_yaw_moment"):
        vehicle_params(HB_QUAD, 200.0, noise="mocap", max_yaw_moment=0)


def test_noise_keeps_the_integral_action_at_a_slower_pole_and_the_lag_margin():
    """Under noise= the integral action stays on, its pole at k1/10 (k1/5
    without noise), and the lag margin stays on (its pole rule judging the slowest rotors); omega_att
    is capped at 1/(LAG_UNCERTAINTY tau_m) either way, and lag_uncertainty=1 removes the margin.
    The integral action is gated (b_hat_gate = GATE_RATIO sigma1), at the pole k1/2 without noise and k1/10 under
    it; integral_gate=False keeps the ungated k1/5 (k1/10 under noise)."""
    from tpv_sym.integrations.rotorpy import vehicle_params
    from tpv_sym.params.vehicles import B_RATE_DIVISOR, B_RATE_DIVISOR_GATED, B_RATE_DIVISOR_NOISE, GATE_RATIO

    qp = {**HB_QUAD, "tau_m": 0.05}                     # rotors slow enough for the lag cap to bind
    quiet = vehicle_params(qp, 200.0, lag_compensation=None, integral_gate=False)
    gated = vehicle_params(qp, 200.0, lag_compensation=None)
    noisy = vehicle_params(qp, 200.0, noise="mocap", lag_compensation=None)
    asked = vehicle_params(qp, 200.0, noise="mocap", lag_compensation=None, integral_action=True, lag_uncertainty=1)
    for p, div in ((quiet, B_RATE_DIVISOR), (gated, B_RATE_DIVISOR_GATED), (noisy, B_RATE_DIVISOR_NOISE),
                   (asked, B_RATE_DIVISOR_NOISE)):
        assert p.lambda_b == pytest.approx((p.k2 + p.um1 / p.sigma1) * p.k1 / div)
    assert B_RATE_DIVISOR_NOISE > B_RATE_DIVISOR > B_RATE_DIVISOR_GATED
    assert quiet.b_hat_gate == 0 and gated.b_hat_gate == pytest.approx(GATE_RATIO * gated.sigma1)
    assert noisy.b_hat_gate == pytest.approx(GATE_RATIO * noisy.sigma1)
    noisy_ungated = vehicle_params(qp, 200.0, noise="mocap", lag_compensation=None, integral_gate=False)
    assert noisy_ungated.b_hat_gate == 0 and noisy_ungated.lambda_b == noisy.lambda_b
    with pytest.raises(ParameterError, match="integral_gate"):
        vehicle_params(qp, 200.0, integral_gate="no")
    assert quiet.derivation["omega_att"][0] * qp["tau_m"] <= 1 / LAG_UNCERTAINTY + 1e-12
    w_noisy, w_asked = noisy.derivation["omega_att"][0], asked.derivation["omega_att"][0]
    assert w_noisy == pytest.approx(1 / (LAG_UNCERTAINTY * qp["tau_m"])) and w_asked == pytest.approx(1 / qp["tau_m"])


@pytest.mark.parametrize("kw, name", [({"noise": {"velocity": 0.1}}, "max_moment"),
                                      ({"noise": {"speed": 0.1}, "max_moment": 1.0}, "noise"),
                                      ({"noise": {"velocity": -1}, "max_moment": 1.0}, "noise['velocity']"),
                                      ({"noise": 0.1, "max_moment": 1.0}, "noise"),
                                      ({"noise": {"velocity": 0.1}, "max_moment": 0}, "max_moment")])
def test_noise_option_bad_input_names_the_argument(kw, name):
    with pytest.raises(ParameterError) as e:
        Params.for_vehicle(0.5, 0.2, (3.65e-3, 3.68e-3, 7.03e-3), 50.1, 200.0, 0.005, **kw)
    assert e.value.parameter == name


def test_noise_aware_derivation_passes_less_noise_to_the_torque():
    """The Controller at an exact hover fed RotorPy's mocap noise only (the same draws): the torque's
    spread with the noise-aware derivation stays within its budget, NOISE_TORQUE_FRACTION of
    max_moment, while the default derivation's is above max_moment itself (1.3 N m: the rotors
    saturate)."""
    from tpv_sym import Controller
    from tpv_sym.integrations.rotorpy import max_moment, mocap_noise, vehicle_params
    from tpv_sym.params import noise as nm
    sig, M = mocap_noise(200.0), max_moment(HB_QUAD)
    out = {}
    for name, P in (("default", vehicle_params(HB_QUAD, 200.0)), ("noise", vehicle_params(HB_QUAD, 200.0, noise="mocap"))):
        ctl = Controller(P, backend="casadi", sample_rate=200.0)
        rng = np.random.default_rng(3)
        G = []
        for k in range(600):
            e = rng.normal(size=12)
            x = np.zeros(13)
            x[0:3], x[3:6], x[10:13] = sig["position"] * e[0:3], sig["velocity"] * e[3:6], sig["rate"] * e[9:12]
            x[6:9] = sig["attitude"] * e[6:9] / 2
            x[9] = np.sqrt(1 - x[6:9] @ x[6:9])
            G.append(ctl.step(k / 200.0, x, np.zeros(15))[1])
        out[name] = np.array(G)[100:, :2].std(axis=0).max()
    assert out["default"] > M and out["noise"] < nm.NOISE_TORQUE_FRACTION * M


# a Crazyflie-class vehicle that lifts 1.49 times its weight (crazyflow's cf2x_L250)
LOW = dict(mass=0.0328, mass_uncertainty=0.2, J=(1.7e-5, 1.7e-5, 2.9e-5), max_thrust=1.4918 * 0.0328 * 9.81,
           sample_rate=500.0, motor_time_constant=0.136)


def test_heavy_reserve_covers_a_heavier_vehicle_where_the_thrust_allows():
    """The default rule keeps the moment reserve at theta_hat's lower edge: a 1.49 T/W vehicle has no
    20 % reserve at 1.2 m (it lifts 1.24 times that), so mass_uncertainty=0.2 is refused.  With
    heavy_reserve=0.05 the reserve is kept at the nominal mass and 5 % is left at the edge: the
    interval holds 1/(1.2 m), and the box's worst corner fits both thrust conditions."""
    with pytest.raises(ParameterError) as e:
        Params.for_vehicle(**LOW)
    assert e.value.parameter == "max_thrust" and "heavy_reserve" in str(e.value)
    p = Params.for_vehicle(**LOW, heavy_reserve=0.05)
    m, Tmax = LOW["mass"], LOW["max_thrust"]
    assert abs(1 / (1.2 * m) - p.theta0) <= p.proj_B * (1 + 1e-12)
    th_min = p.theta0 - p.proj_B - p.proj_eps
    corner = math.sqrt(2 * p.Um ** 2 + (p.g + p.Um) ** 2)
    assert corner * m <= (1 - MOMENT_RESERVE) * Tmax * (1 + 1e-9)
    assert corner / th_min <= 0.95 * Tmax * (1 + 1e-9)
    assert max(corner * m / ((1 - MOMENT_RESERVE) * Tmax), corner / th_min / (0.95 * Tmax)) == pytest.approx(1.0)
    assert p.Um > Params.for_vehicle(**{**LOW, "mass_uncertainty": 0.05}).Um    # a larger box than the 5 % rule's
    with pytest.raises(ParameterError) as e:     # 1.15 T/W: 20 % heavier cannot even hover
        Params.for_vehicle(**{**LOW, "max_thrust": 1.15 * m * 9.81}, heavy_reserve=0.0)
    assert e.value.parameter == "max_thrust"
    with pytest.raises(ParameterError) as e:
        Params.for_vehicle(**LOW, heavy_reserve=0.5)
    assert e.value.parameter == "heavy_reserve"


def _hover_heavier(p, mass_scale, seconds, supervised=False):
    """Hover at the origin with the simulated vehicle mass_scale times heavier than p.m (tpv_sym's
    sampled law and plant, 500 Hz; ``supervised``: with the recovery supervisor, as
    Controller(recovery=True)); (x, xc, health)."""
    import casadi as ca
    from tpv_sym.model.disturbances import Disturbance
    from tpv_sym.model.flight_loop import NNOISE, flight_chunk
    from tpv_sym.model.reference import Reference
    from tpv_sym.layout import NX
    n, rate = 500, LOW["sample_rate"]
    F = flight_chunk(Reference.from_callable(lambda t: ca.vertcat(0 * t, 0, 0)),
                     Disturbance.from_callable(lambda t: ca.vertcat(0 * t, 0, 0), lambda t: ca.vertcat(0 * t, 0, 0)), n,
                     supervised=supervised)
    x0 = np.zeros(NX)
    x0[9] = 1
    z = np.r_[x0, p.xc0(), 0.0]
    plant = np.r_[mass_scale * p.m, p.J, p.g]
    zs, hs = [], []
    for _ in range(int(seconds * rate / n)):
        Z, h, *_ = F(z, np.zeros((NNOISE, n)), p.controller_vector(), plant, 1 / rate, 1.0,
                     *([p.xc0()] if supervised else []))
        Z = np.array(Z)
        z = Z[:, -1]
        zs.append(Z.T), hs.append(np.array(h).ravel())
    Z = np.vstack(zs)
    return Z[:, :NX], Z[:, NX:-1], np.concatenate(hs)


def test_heavier_vehicle_hovers_with_the_heavy_reserve_rule_and_sags_with_a_narrow_interval():
    """The 1.49 T/W vehicle 20 % heavier than told: with the 5 % interval its theta_hat stops at the
    interval's edge (an apparent mass 1.07 m) and the vertical push it lacks is beyond the box of
    F (Um (1.07/1.2) + g (1 - 1.07/1.2) > Um), so it sinks; with mass_uncertainty=0.2 and
    heavy_reserve=0.05 the estimate reaches 1/(1.2 m) (within 0.5 % at 4 s) and the vehicle,
    after a 0.77 m sag, holds its hover (2 mm at 8 s)."""
    from tpv_sym.layout import XC
    narrow = Params.for_vehicle(**{**LOW, "mass_uncertainty": 0.05})
    wide = Params.for_vehicle(**LOW, heavy_reserve=0.05)
    x_n, xc_n, h_n = _hover_heavier(narrow, 1.2, 8.0)
    x_w, xc_w, h_w = _hover_heavier(wide, 1.2, 8.0)
    th_n = narrow.theta0 + xc_n[:, XC.index("theta_bar_hat")]
    assert th_n.min() >= narrow.theta0 - narrow.proj_B - narrow.proj_eps - 1e-9 > 1 / (1.2 * LOW["mass"])
    assert np.any(h_n != 0) and x_n[-1, 2] > 5.0                # F_saturation, sinking (z down; 47 m)
    assert np.all(h_w == 0) and np.linalg.norm(x_w[-1, 0:3]) < 0.01
    th_w = wide.theta0 + xc_w[-1, XC.index("theta_bar_hat")]
    assert 1 / th_w == pytest.approx(1.2 * LOW["mass"], rel=0.01)



def test_pair_damping_lowers_phi1s_gain_and_raises_k1_without_noise_only():
    """pair_damping (opt-in): Phi1's gain PAIR_PHI1_RATIO omega_att and k1 <= Um/PAIR_V_ERR; the
    rules built on sigma1 and k1 follow (b_hat's pole, theta_hat's pole); off it is the default,
    and under noise the switch changes nothing."""
    from tpv_sym.params.vehicles import PAIR_PHI1_RATIO, PAIR_V_ERR, V_ERR
    base, off, on = Params.for_vehicle(**CF), Params.for_vehicle(**CF, pair_damping=False), \
        Params.for_vehicle(**CF, pair_damping=True)
    assert off == base and PAIR_V_ERR < V_ERR and PAIR_PHI1_RATIO < 1
    w = base.derivation["omega_att"][0]
    assert base.k1 == pytest.approx(base.Um / V_ERR) and on.k1 == pytest.approx(min(on.k3 / 2, on.Um / PAIR_V_ERR))
    assert on.k1 > base.k1 and on.sigma1 == pytest.approx(on.um1 / (PAIR_PHI1_RATIO * w))
    K_P = on.k2 + on.um1 / on.sigma1
    assert on.lambda_theta * CF["mass"] ** 2 * on.g ** 2 / K_P == pytest.approx(on.k1 / 2)   # theta's pole k1/2
    noise = {"position": 5e-4, "velocity": 5e-3, "attitude": 5e-3, "rate": 5e-2}
    assert Params.for_vehicle(**CF, noise=noise, max_moment=0.002, pair_damping=True) == \
        Params.for_vehicle(**CF, noise=noise, max_moment=0.002)


def test_pair_damping_sinks_the_heavier_vehicle_only_without_the_supervisor():
    """With pair_damping the 1.49 T/W vehicle 20 % heavier than told reaches F's box in its sag: the
    sampled step alone holds with xc frozen for good and the vehicle sinks (51 m in 8 s), supervised
    (as Controller(recovery=True) and the integrations fly) it flies on and holds its hover after a
    1.0 m sag (3 mm at 8 s)."""
    p = Params.for_vehicle(**LOW, heavy_reserve=0.05, pair_damping=True)
    x_p, _, h_p = _hover_heavier(p, 1.2, 8.0)
    assert np.any(h_p == 4) and x_p[-1, 2] > 5.0
    x_s, xc_s, h_s = _hover_heavier(p, 1.2, 8.0, supervised=True)
    assert np.all(h_s == 0) and np.linalg.norm(x_s[-1, 0:3]) < 0.01 and x_s[:, 2].max() < 1.5


@pytest.mark.parametrize("v", [HB, CF], ids=["hummingbird", "crazyflie"])
def test_integral_action_rule(v):
    """for_vehicle's integral action (variant lambda_b, on by default): near hover b_hat' = lambda_b
    tanh(s1) against f_d's linear gain K_P, so its pole is lambda_b/K_P = k1/B_RATE_DIVISOR_GATED with
    the gate (the default, r = GATE_RATIO sigma1, at most GATE_TILT_CAP g/(omega_att lambda_b): the
    Hummingbird's omega_att = 60 rad/s binds it, the Crazyflie's does not) and k1/B_RATE_DIVISOR
    without it; it cancels pushes up to B_HAT_RATIO Um, and b_hat's ball (with the projection's
    band) stays inside the box of F.  Params() keeps the paper's law (lambda_b = 0, no gate)."""
    from tpv_sym.params.vehicles import (B_HAT_RATIO, B_RATE_DIVISOR, B_RATE_DIVISOR_GATED, GATE_RATIO,
                                         GATE_TILT_CAP)
    p = Params.for_vehicle(**v)
    K_P = p.k2 + p.um1 / p.sigma1
    assert p.lambda_b / K_P == pytest.approx(p.k1 / B_RATE_DIVISOR_GATED)
    w_att = p.derivation["omega_att"][0]
    tilt = GATE_TILT_CAP * p.g / (w_att * p.lambda_b)
    assert p.b_hat_gate == pytest.approx(min(GATE_RATIO * p.sigma1, tilt)) and GATE_RATIO >= 1
    assert (tilt < GATE_RATIO * p.sigma1) == (v is HB)          # the cap binds on the Hummingbird only
    assert ("gate_tilt_cap" in p.derivation["b_hat_gate"][1]) == (v is HB)
    uncapped = Params.for_vehicle(**v, gate_tilt_cap=None)
    assert uncapped.b_hat_gate == pytest.approx(GATE_RATIO * p.sigma1) and uncapped.lambda_b == p.lambda_b
    assert Params.for_vehicle(**v, gate_tilt_cap=1e6).b_hat_gate == pytest.approx(GATE_RATIO * p.sigma1)
    with pytest.raises(ParameterError, match=r"^gate_tilt_cap: must be a finite number > 0 \(rad/s\^2\), got "):
        Params.for_vehicle(**v, gate_tilt_cap=0)
    ungated = Params.for_vehicle(**v, integral_gate=False)
    assert ungated.lambda_b / K_P == pytest.approx(p.k1 / B_RATE_DIVISOR) and ungated.b_hat_gate == 0
    assert Params().b_hat_gate == 0
    assert p.b_hat_bound == pytest.approx(B_HAT_RATIO * p.Um) and 1.1 * p.b_hat_bound < p.Um
    off = Params.for_vehicle(**v, integral_action=False)
    assert off.lambda_b == 0 and "lambda_b" not in off.derivation and "lambda_b" in p.derivation
    assert Params().lambda_b == 0


@pytest.mark.parametrize("v", [HB, CF], ids=["hummingbird", "crazyflie"])
def test_s2_loop_gain_stays_within_the_sampled_limit(v):
    """The s2 loop's linear gain with mu1_hat at its bound (um2 = 2 epsilon), k3 + 2 epsilon/(kappa2(0)
    sigma2), stays within 2 pi f_s / S2_LOOP_SAMPLES: the limit binds on the Hummingbird (omega_att at
    its 60 rad/s cap: 1.5 omega_att = 90 rad/s under the Phi2 rule alone), not on the Crazyflie
    (omega_att 9.3 rad/s); only sigma2 and what is derived from it (lambda2, kappa2_leak) change, and
    s2_loop_samples=None is the Phi2 rule alone."""
    from tpv_sym.params.vehicles import PHI2_RATIO, S2_LOOP_SAMPLES
    p, alone = Params.for_vehicle(**v), Params.for_vehicle(**v, s2_loop_samples=None)
    limit = 2 * math.pi * v["sample_rate"] / S2_LOOP_SAMPLES

    def gain(q):
        return q.k3 + 2 * q.epsilon / (q.kappa2_0 * q.sigma2)
    assert alone.sigma2 == pytest.approx(alone.epsilon / (PHI2_RATIO * alone.derivation["omega_att"][0]))
    assert gain(p) <= limit * (1 + 1e-12)
    assert (gain(alone) > limit) == (v is HB)
    new, old = p.to_dict(), alone.to_dict()
    changed = {k for k in new if new[k] != old[k]}
    assert changed == ({"sigma2", "lambda2", "kappa2_leak"} if v is HB else set())
    if v is HB:
        assert gain(p) == pytest.approx(limit) and p.sigma2 > 1.8 * alone.sigma2
        assert "s2_loop_samples" in p.derivation["sigma2"][1]
        assert p.lambda2 == pytest.approx(0.5 / (3600.0 * 2 * p.epsilon * p.sigma2))   # the endurance rule follows
    with pytest.raises(ParameterError, match=r"^s2_loop_samples: "):
        Params.for_vehicle(**v, s2_loop_samples=0)
    with pytest.raises(ParameterError, match=r"^s2_loop_samples: .* not above k3"):
        Params.for_vehicle(**v, s2_loop_samples=1e4)
