"""The heading wrap of the yaw extension and the robustness variants of the adaptive laws
(tpv_sym.params.variants): off by default, on in for_vehicle, and doing what they claim in
short sampled flights against the paper's law on the same draws."""
import casadi as ca
import numpy as np
import pytest

from tpv_sym.layout import NPAR, NREF, NX, NXC, PAR, XC
from tpv_sym.model.closed_loop import controller_function
from tpv_sym.model.disturbances import Disturbance, section5
from tpv_sym.model.flight_loop import NNOISE, flight_chunk
from tpv_sym.model.reference import Reference, helix
from tpv_sym.params import ParameterError, Params
from tpv_sym.params.variants import VARIANTS, is_paper_law, kappa_floors, robust_adaptation
from tpv_sym.params.vehicles import THETA_RATE_DIVISOR, THETA_RATE_DIVISOR_GATED
from tpv_sym.scenario import initial_state


def _points(n, seed=0):
    rng = np.random.default_rng(seed)
    x = rng.normal(size=(n, NX))
    x[:, 6:10] /= np.linalg.norm(x[:, 6:10], axis=1, keepdims=True)
    xc = rng.normal(size=(n, NXC))
    xc[:, XC.index("kappa1")] = rng.uniform(0.1, 2, n)
    xc[:, XC.index("kappa2")] = rng.uniform(0.1, 2, n)
    xc[:, XC.index("mu1_hat")] = rng.uniform(0, 10, n)
    xc[:, XC.index("vartheta1_hat")] = rng.uniform(0, 2, n)
    xc[:, XC.index("vartheta2_hat")] = rng.uniform(0, 2, n)
    ref = rng.normal(size=(n, NREF)) * 3
    return x, xc, ref


def _eval(P, x, xc, ref):
    f = controller_function()
    out = f.map(len(x))(x.T, xc.T, ref.T, np.tile(P.controller_vector(), (len(x), 1)).T)
    return [np.array(o) for o in out]


def test_params_default_is_the_paper_law_and_variant_targets_do_not_matter_when_off():
    P = Params()
    assert is_paper_law(P) and all(getattr(P, n) == 0 for n in VARIANTS)
    x, xc, ref = _points(200)
    a = _eval(P, x, xc, ref)
    b = _eval(P.replace(kappa1_0=0.3, kappa2_0=7.0), x, xc, ref)   # the leak targets are read only when on
    for u, v in zip(a, b):
        assert np.array_equal(u, v)


def test_for_vehicle_turns_the_kappa_leaks_on_and_the_leaks_on_request():
    args = (0.03, 0.1, (1.4e-5, 1.4e-5, 2.2e-5), 0.6, 200, 0.05)
    default, off = Params.for_vehicle(*args), Params.for_vehicle(*args, kappa_floor=None, estimate_bounds=False,
                                                                 integral_action=False, theta_clip=False)
    on = Params.for_vehicle(*args, leak_time=20.0, estimate_bounds=False, integral_action=False)
    assert is_paper_law(off) and not is_paper_law(default) and default.lambda_b > 0
    assert default.kappa1_leak > 0 and default.mu1_leak == 0 and on.mu1_leak == pytest.approx(1 / (on.lambda_mu1 * 20))
    assert kappa_floors(default) == pytest.approx((0.5 * default.kappa1_0, 0.5 * default.kappa2_0))
    assert "kappa1_leak" in default.derivation and "kappa1_leak" not in off.derivation
    assert "mu1_leak" in on.derivation and "mu1_leak" not in default.derivation
    same = [n for n in Params().__dataclass_fields__ if n not in VARIANTS and n != "derivation"]
    assert {n: getattr(on, n) for n in same} == {n: getattr(off, n) for n in same}


@pytest.mark.parametrize("name", sorted(VARIANTS))
def test_negative_leak_is_rejected(name):
    with pytest.raises(ParameterError) as e:
        Params(**{name: -0.1}).validate()
    assert e.value.parameter == name


def test_leak_terms_are_the_documented_ones():
    P = robust_adaptation(Params())
    x, xc, ref = _points(100, seed=1)
    d_on = _eval(P, x, xc, ref)[2]
    d_off = _eval(Params(), x, xc, ref)[2]
    k1, k2, mu = (xc[:, XC.index(n)] for n in ("kappa1", "kappa2", "mu1_hat"))
    um2 = mu + P.epsilon
    np.testing.assert_allclose(d_on[XC.index("kappa1")] - d_off[XC.index("kappa1")],
                               P.lambda1 * P.um1 * P.kappa1_leak * (P.kappa1_0 - k1), rtol=1e-9, atol=1e-15)
    np.testing.assert_allclose(d_on[XC.index("kappa2")] - d_off[XC.index("kappa2")],
                               P.lambda2 * um2 * P.kappa2_leak * (P.kappa2_0 - k2), rtol=1e-9, atol=1e-15)
    np.testing.assert_allclose(d_on[XC.index("mu1_hat")] - d_off[XC.index("mu1_hat")],
                               -P.lambda_mu1 * P.mu1_leak * mu, rtol=1e-9, atol=1e-15)
    for i in (1, 2):
        n = f"vartheta{i}_hat"
        np.testing.assert_allclose(d_on[XC.index(n)] - d_off[XC.index(n)],
                                   -getattr(P, f"lambda_vartheta{i}") * getattr(P, f"vartheta{i}_leak") * xc[:, XC.index(n)],
                                   rtol=1e-9, atol=1e-15)


def test_yaw_law_is_the_same_for_q_and_minus_q():
    """With the heading wrap, Q_d takes the sign of the state quaternion: the torque and the
    rates are the same for Q and -Q (the paper's law alone is not: it steers eta_tilde to +1)."""
    x, xc, ref = _points(300, seed=2)
    xm = x.copy()
    xm[:, 6:10] *= -1
    P = Params(yaw_tracking=1, nu_eps=0.0)
    a, b = _eval(P, x, xc, ref), _eval(P, xm, xc, ref)
    for u, v in zip(a, b):
        np.testing.assert_allclose(u, v, rtol=1e-9, atol=1e-9)
    paper_a, paper_b = _eval(Params(nu_eps=0.0), x, xc, ref)[1], _eval(Params(nu_eps=0.0), xm, xc, ref)[1]
    assert np.max(np.abs(paper_a - paper_b)) > 1e-3          # the check can fail: (44) depends on the sign


def _fly(P, ref, dist, x0, seconds, rate=100.0, noise=None, seed=0, modes=None):
    """(t, x, xc, health, heading_error) of a sampled flight (flight_loop.flight_chunk); with a list
    ``modes`` the flight is supervised (as Controller(recovery=True)) and its modes are appended."""
    n = 500
    sup = modes is not None
    F = flight_chunk(ref, dist, n, supervised=sup)
    z = np.r_[x0, P.xc0(), 0.0]
    rng = np.random.default_rng(seed)
    zs, hs, es = [], [], []
    for _ in range(int(round(seconds * rate / n))):
        w = np.zeros((NNOISE, n)) if noise is None else rng.normal(size=(NNOISE, n)) * noise[:, None]
        Z, h, e, *m = F(z, w, P.controller_vector(), P.plant_vector(), 1 / rate, 1.0, *([P.xc0()] if sup else []))
        Z = np.array(Z)
        z = Z[:, -1]
        zs.append(Z.T), hs.append(np.array(h).ravel()), es.append(np.array(e).ravel())
        if sup:
            modes.extend(np.array(m[0]).ravel().astype(int))
    Z = np.vstack(zs)
    return Z[:, -1], Z[:, :NX], Z[:, NX:-1], np.concatenate(hs), np.concatenate(es)


def _zero():
    return Disturbance.from_callable(lambda t: ca.vertcat(0 * t, 0, 0), lambda t: ca.vertcat(0 * t, 0, 0))


def _level():
    x0 = np.zeros(NX)
    x0[9] = 1
    return x0


def test_heading_ramp_past_pi_is_followed_the_short_way():
    """Hover with psi_d = 0.5 t for 15 s (past pi at 6.3 s and past 2 pi), the state quaternion
    reported with eta >= 0: the heading error stays at the ramp's lag, and the law's Q_d and
    psi_d wrapped by the caller give the same flight."""
    rate = 0.5
    ramp = Reference.from_callable(lambda t: ca.vertcat(0 * t, 0, 0), psi_d=lambda t: rate * t)
    wrapped = Reference.from_callable(lambda t: ca.vertcat(0 * t, 0, 0),
                                      psi_d=lambda t: ca.atan2(ca.sin(rate * t), ca.cos(rate * t)))
    P = Params(yaw_tracking=1)
    t, x, _, h, e = _fly(P, ramp, _zero(), _level(), 15.0)
    assert t[-1] > 4 * np.pi / rate - 15 and np.all(h == 0)
    assert np.max(np.abs(e[t >= 3])) < 0.02                 # 0.005 rad measured; long way round: pi
    _, x2, _, _, e2 = _fly(P, wrapped, _zero(), _level(), 15.0)
    np.testing.assert_allclose(e2, e, atol=1e-4)       # 7e-6: rounding of psi_d + 2 pi k


def test_kappa_leak_keeps_kappa_off_zero_where_the_paper_law_reaches_it():
    """Section 5 at 1 kHz with lambda1, lambda2 times 300: the paper's kappa1 reaches 0 at 3 s (at
    5392 s with the paper's lambdas, examples/law_variants.py endurance), kappa1_zero; with the
    kappa leaks kappa stays above its floor kappa(0)/2 for 40 s (it touches 0.5001)."""
    base = Params(lambda1=30.0, lambda2=3.0)
    ref, dist = helix(), section5()
    _, _, xc_p, h_p, _ = _fly(base, ref, dist, initial_state(9), 30.0, rate=1000.0)
    assert np.any(h_p == 1) or np.any(h_p == 2)              # kappa1_zero / kappa2_zero
    V = robust_adaptation(base, leak_time=None)              # the kappa leaks only
    t, _, xc_v, h_v, _ = _fly(V, ref, dist, initial_state(9), 40.0, rate=1000.0)
    f1, f2 = kappa_floors(V)
    assert np.all(h_v == 0)
    assert xc_v[:, XC.index("kappa1")].min() >= f1 and xc_v[:, XC.index("kappa2")].min() >= f2


def test_sigma_modification_bounds_the_estimates_under_noise():
    """The Crazyflie (for_vehicle at 200 Hz) on a 0.5 m circle with Gaussian measurement noise,
    the same draws for both: the paper's mu1_hat (37) grows at a steady rate, the variant's
    levels off (to about 0.85 after 120 s, against the paper's 5.1 and growing)."""
    from tpv_sym.integrations.rotorpy import vehicle_params
    quad = {"mass": 0.03, "Ixx": 1.43e-5, "Iyy": 1.43e-5, "Izz": 2.89e-5, "num_rotors": 4, "k_eta": 2.3e-08,
            "rotor_speed_max": 2500, "tau_m": 0.072}   # RotorPy crazyflie_params
    ref = Reference.from_callable(lambda t: ca.vertcat(0.5 * ca.sin(t), 0.5 * ca.cos(t) - 0.5, 0 * t))
    noise = np.r_[[0.01] * 3, [0.05] * 3, [0.01] * 3, [0.05] * 3]
    runs = {}
    for rob in (False, True):
        P = vehicle_params(quad, 200.0, leak_time=20.0 if rob else None, estimate_bounds=False)
        t, x, xc, h, _ = _fly(P, ref, _zero(), _level(), 60.0, rate=200.0, noise=noise, seed=5)
        assert np.all(h == 0)
        mu = xc[:, XC.index("mu1_hat")]
        runs[rob] = (mu[t.searchsorted(30.0)], mu[-1], P)
    (p30, p60, _), (v30, v60, V) = runs[False], runs[True]
    assert p60 - p30 > 0.5 * p30                              # grows on: about doubles in 30 s
    assert v60 - v30 < 0.25 * (p60 - p30) and v60 < 0.5 * p60  # levelling off (forgetting time 20 s), well below


def _crazyflie_hover(push, seconds=15.0, modes=None, **kw):
    """Hover at the origin under the constant push b = ``push`` [m/s^2] with the Crazyflie's
    vehicle_params at 200 Hz (``kw``: for_vehicle options; ``modes``: a list, the flight supervised,
    _fly); (params, x, xc, health)."""
    from tpv_sym.integrations.rotorpy import vehicle_params
    quad = {"mass": 0.03, "Ixx": 1.43e-5, "Iyy": 1.43e-5, "Izz": 2.89e-5, "num_rotors": 4, "k_eta": 2.3e-08,
            "rotor_speed_max": 2500, "tau_m": 0.072}
    ref = Reference.from_callable(lambda t: ca.vertcat(0 * t, 0, 0))
    drag = Disturbance.from_callable(lambda t: ca.vertcat(push[0] + 0 * t, push[1], push[2]),
                                     lambda t: ca.vertcat(0 * t, 0, 0))
    P = vehicle_params(quad, 200.0, **kw)
    _, x, xc, h, _ = _fly(P, ref, drag, _level(), seconds, rate=200.0, modes=modes)
    return P, x, xc, h


def test_integral_action_removes_a_constant_drag_beyond_the_bound():
    """Hover under a constant b = (1.5, 0, 0) m/s^2, 1.5 um1 (Crazyflie, for_vehicle at 200 Hz): the
    paper's law drifts downwind (k2 tanh + Phi1 <= k2 + um1 < 1.5), the vehicle path's default
    integral action holds (b_hat cancels the push: it is inside b_hat_bound = 0.8 Um)."""
    paper, x_p, _, h_p = _crazyflie_hover((1.5, 0.0, 0.0), integral_action=False)
    variant, x_v, xc_v, h_v = _crazyflie_hover((1.5, 0.0, 0.0))
    assert paper.lambda_b == 0 and variant.lambda_b > 0 and variant.um1 < 1.0
    assert variant.b_hat_bound > 1.5 > variant.um1 + variant.k2
    assert np.all(h_p == 0) and np.all(h_v == 0)
    assert np.linalg.norm(x_p[-1, 0:3]) > 1.0                 # drifting
    assert np.linalg.norm(x_v[-1, 0:3]) < 0.01
    b_hat = xc_v[:, XC.slice("b_hat")]
    assert np.max(np.linalg.norm(b_hat, axis=1)) <= variant.b_hat_bound * 1.1 + 1e-9   # projection (6)-(8) p1
    assert b_hat[-1, 0] == pytest.approx(1.5, abs=0.02)       # the whole push, once p_tilde has settled


def test_a_faster_k1_saturates_F_briefly_and_the_supervisor_flies_on(monkeypatch):
    """The same push with k1 = Um/(1 m/s) = 2.24/s (vehicles.V_ERR 1.0 instead of 1.5): F reaches
    its box at 0.675 s.  The sampled step alone then returns its hold command with xc frozen, the
    box stays reached, so the law never comes back (healthy on 1 later step of 2866) and the vehicle
    ends about 100 m away; supervised, as Controller(recovery=True) and the integrations fly it,
    the saturated steps fly the law's own command with u clamped and the estimates frozen, no step
    holds, and the vehicle holds the push (1.4 mm at 15 s, b_hat 1.486)."""
    from tpv_sym.params import vehicles
    from tpv_sym.model.supervisor import MODES
    monkeypatch.setattr(vehicles, "V_ERR", 1.0)
    P, x_p, _, h_p = _crazyflie_hover((1.5, 0.0, 0.0))
    assert P.k1 == pytest.approx(P.Um / 1.0) and P.k1 < P.k3 / 2
    first = int(np.argmax(h_p != 0))
    assert h_p[first] == 4 and np.mean(h_p[first:] != 0) > 0.99   # F_saturation, then (1 step of 2866) never the law
    assert np.linalg.norm(x_p[-1, 0:3]) > 10.0
    modes = []
    _, x_s, xc_s, h_s = _crazyflie_hover((1.5, 0.0, 0.0), modes=modes)
    modes = np.array(modes)
    assert np.all(h_s == 0) and np.any(modes == MODES.index("saturated")) and not np.any(modes == MODES.index("hold"))
    assert np.linalg.norm(x_s[-1, 0:3]) < 0.01
    assert xc_s[-1, XC.slice("b_hat")][0] == pytest.approx(1.5, abs=0.03)


def test_integral_action_is_horizontal_and_the_mass_estimate_takes_the_vertical():
    """A push (1, -0.8, 0.6) m/s^2 (z down): b_hat takes the horizontal part (as the thrust sees it,
    scaled by theta_hat/theta), b_hat_z stays 0, and the vertical part is the mass estimate's (38):
    at hover theta T = g + b_z with T = g/theta_hat, so theta_hat settles at 1/(m (g + b_z)/g), an
    apparent mass 6 % heavier (inside its interval)."""
    P, x, xc, h = _crazyflie_hover((1.0, -0.8, 0.6))
    assert np.all(h == 0) and np.linalg.norm(x[-1, 0:3]) < 0.01
    b_hat = xc[:, XC.slice("b_hat")]
    assert np.all(b_hat[:, 2] == 0)
    np.testing.assert_allclose(b_hat[-1, :2] * (P.g + 0.6) / P.g, [1.0, -0.8], atol=0.01)   # F scaled by theta/theta_hat
    theta_hat = P.theta0 + xc[-1, XC.index("theta_bar_hat")]
    assert theta_hat * P.m * (P.g + 0.6) == pytest.approx(P.g, rel=2e-3)


def test_verifier_entry_of_the_integral_action_holds_and_wrong_claims_are_refused():
    """The horizontal integral action's Lyapunov entry holds on the law's own b_hat'; it is refused
    for a b_hat' of the wrong sign, and for a vertical constant push, which the horizontal b_hat
    does not cancel (that part is left to um1 and the mass estimate (38))."""
    from tpv_sym.verify.core import Checker, Context, Sampler
    from tpv_sym.verify.variants import integral_action
    ctx = Context()
    ck = Checker(ctx, Sampler(ctx.params, 150, 0), method="sample")
    assert integral_action(ck).status == "holds"
    assert integral_action(ck, law=-ctx.e["b_hat_dot"]).status == "violated"
    assert integral_action(ck, claim_b=ctx.b).status == "violated"       # b with a vertical part
    from tpv_sym.verify.variants import GATE, gate_range
    assert integral_action(ck, gate=GATE).status == "holds" and gate_range(ck).status == "holds"
    assert integral_action(ck, law=-ctx.e["b_hat_dot"], gate=GATE).status == "violated"


def test_integral_action_gate_entry_refuses_a_gate_that_is_not_gamma_prime():
    """The gated entry holds only when b_hat' is gated by Gamma'(V1T) = rho itself: a b_hat' gated by
    rho^2 (a stronger gate without its own Gamma), or left ungated under the gated V, is refused."""
    import casadi as ca

    from tpv_sym.model.translational import b_hat_gate
    from tpv_sym.verify.core import Checker, Context, Sampler
    from tpv_sym.verify.variants import GATE, integral_action
    ctx = Context()
    ck = Checker(ctx, Sampler(ctx.params, 150, 0), method="sample")
    rho = b_hat_gate(ctx.e["s1"], ctx.P)
    assert integral_action(ck, gate=GATE).status == "holds"
    assert integral_action(ck, law=rho * ctx.e["b_hat_dot"], gate=GATE).status == "violated"
    ungated = ca.substitute(ctx.e["b_hat_dot"], ctx.par[PAR.index("b_hat_gate")], ca.DM(0))
    assert integral_action(ck, law=ungated, gate=GATE).status == "violated"


def test_integral_action_gate_scales_the_rate_by_rho():
    """b_hat_gate = 0 is the ungated b_hat'; r > 0 multiplies it by rho = r/sqrt(r^2 + 2 sum log cosh
    s1_i), which is 1 at s1 = 0, in (0, 1], and small where ||s1|| is far outside r (a start's
    transient), also for s1 far beyond cosh's overflow."""
    from tpv_sym.layout import REF, X
    P0 = Params(lambda_b=2.0, b_hat_bound=1.0)
    P1 = P0.replace(b_hat_gate=0.1)
    x, xc, ref = _points(200, seed=3)
    for a, sl in ((x, X.slice("v")), (ref, REF.slice("v_d")), (x, X.slice("p")), (ref, REF.slice("p_d"))):
        a[:, sl] *= 0.05                        # ||s1|| from inside the gate's radius to far outside
    xc[:, XC.slice("b_hat")] = 0.0
    d0 = _eval(P0, x, xc, ref)[2]
    d1 = _eval(P1, x, xc, ref)[2]
    s1 = (x[:, X.slice("v")] - ref[:, REF.slice("v_d")] + P0.k1 * (x[:, X.slice("p")] - ref[:, REF.slice("p_d")])).T
    rho = 0.1 / np.sqrt(0.01 + 2 * np.sum(np.log(np.cosh(s1)), axis=0))
    b = XC.slice("b_hat")
    np.testing.assert_allclose(d1[b], rho * d0[b], rtol=1e-9, atol=1e-15)
    assert np.all((rho > 0) & (rho <= 1)) and np.any(rho < 0.2)
    from tpv_sym.model.translational import b_hat_gate
    P = {"b_hat_gate": ca.DM(0.1), "b_hat_gate_floor": ca.DM(0.0)}
    assert float(b_hat_gate(ca.DM([0, 0, 0]), P)) == 1.0
    big = float(b_hat_gate(ca.DM([1e4, -1e4, 0]), P))
    assert 0 < big < 1e-3 and np.isfinite(big)
    assert float(b_hat_gate(ca.DM([5, 0, 0]), {**P, "b_hat_gate": ca.DM(0.0)})) == 1.0


def test_gate_floor_lifts_both_rates_by_the_same_rho():
    """b_hat_gate_floor = 0 is today's gate bit for bit; rho_min > 0 multiplies b_hat' and (with theta_gate) (38)
    by rho_min + (1 - rho_min) rho instead of rho, in [rho_min, 1], and changes no other rate; without the gate
    (b_hat_gate = 0, rho = 1) the floor changes nothing.  Params() keeps it at 0."""
    from tpv_sym.layout import REF, X
    P0 = Params(lambda_b=2.0, b_hat_bound=1.0, b_hat_gate=0.1, theta_gate=1.0)
    P1 = P0.replace(b_hat_gate_floor=0.3)
    x, xc, ref = _points(200, seed=5)
    for a, sl in ((x, X.slice("v")), (ref, REF.slice("v_d")), (x, X.slice("p")), (ref, REF.slice("p_d"))):
        a[:, sl] *= 0.05
    xc[:, XC.slice("b_hat")] = 0.0
    ungated = P0.replace(b_hat_gate=0.0, theta_gate=0.0)
    d0, d1, du = (_eval(p, x, xc, ref)[2] for p in (P0, P1, ungated))
    s1 = (x[:, X.slice("v")] - ref[:, REF.slice("v_d")] + P0.k1 * (x[:, X.slice("p")] - ref[:, REF.slice("p_d")])).T
    rho = 0.1 / np.sqrt(0.01 + 2 * np.sum(np.log(np.cosh(s1)), axis=0))
    rho_f = 0.3 + 0.7 * rho
    rates = [XC.index("theta_bar_hat")] + list(range(*XC.slice("b_hat").indices(XC.size)))
    np.testing.assert_allclose(d1[rates], rho_f * du[rates], rtol=1e-9, atol=1e-15)
    np.testing.assert_allclose(d0[rates], rho * du[rates], rtol=1e-9, atol=1e-15)
    assert np.any(rho < 0.2) and np.all((rho_f >= 0.3) & (rho_f <= 1))
    others = [k for k in range(XC.size) if k not in rates]
    np.testing.assert_array_equal(d1[others], d0[others])
    np.testing.assert_array_equal(_eval(P0.replace(b_hat_gate_floor=0.0), x, xc, ref)[2], d0)
    no_gate = P1.replace(b_hat_gate=0.0)
    np.testing.assert_array_equal(_eval(no_gate, x, xc, ref)[2], _eval(no_gate.replace(b_hat_gate_floor=0.0), x, xc, ref)[2])
    assert Params().b_hat_gate_floor == 0.0
    for bad in (-0.1, 1.5, float("nan")):
        with pytest.raises(ParameterError, match="b_hat_gate_floor"):
            Params(b_hat_gate_floor=bad).validate()


def test_theta_gate_scales_the_mass_estimate_by_the_same_rho():
    """theta_gate = 0 is the paper's (38) exactly (also with the b_hat gate on); theta_gate = 1 multiplies
    theta_bar_hat' by the rho that gates b_hat', and changes no other rate; without the b_hat gate
    (b_hat_gate = 0, rho = 1) it changes nothing."""
    from tpv_sym.layout import REF, X
    P0 = Params(lambda_b=2.0, b_hat_bound=1.0, b_hat_gate=0.1)
    P1 = P0.replace(theta_gate=1.0)
    x, xc, ref = _points(200, seed=4)
    for a, sl in ((x, X.slice("v")), (ref, REF.slice("v_d")), (x, X.slice("p")), (ref, REF.slice("p_d"))):
        a[:, sl] *= 0.05
    d0, d1 = _eval(P0, x, xc, ref)[2], _eval(P1, x, xc, ref)[2]
    s1 = (x[:, X.slice("v")] - ref[:, REF.slice("v_d")] + P0.k1 * (x[:, X.slice("p")] - ref[:, REF.slice("p_d")])).T
    rho = 0.1 / np.sqrt(0.01 + 2 * np.sum(np.log(np.cosh(s1)), axis=0))
    i = XC.index("theta_bar_hat")
    np.testing.assert_allclose(d1[i], rho * d0[i], rtol=1e-9, atol=1e-15)
    assert np.any(rho < 0.2) and np.any(np.abs(d0[i]) > 1e-3)
    others = [k for k in range(XC.size) if k != i]
    np.testing.assert_array_equal(d1[others], d0[others])
    ungated = P0.replace(b_hat_gate=0.0)
    np.testing.assert_array_equal(_eval(ungated.replace(theta_gate=1.0), x, xc, ref)[2], _eval(ungated, x, xc, ref)[2])
    paper = Params()
    np.testing.assert_array_equal(_eval(paper.replace(theta_gate=1.0), x, xc, ref)[2], _eval(paper, x, xc, ref)[2])


def test_for_vehicle_theta_gate_switch():
    """for_vehicle's theta_gate (default False: (38) ungated under the integral gate) puts theta_gate = 1
    with True, only where the integral action's gate is on (rho = 1 elsewhere anyway), and changes no
    other field but lambda_theta: the gated (38)'s pole near hover is k1/1.4 instead of k1/2 (without
    noise and where the rotors keep up; under noise the rule is unchanged)."""
    args = dict(mass=0.03, mass_uncertainty=0.2, J=(1.4e-5, 1.4e-5, 2.2e-5), max_thrust=0.6, sample_rate=500.0)
    default, on = Params.for_vehicle(**args), Params.for_vehicle(**args, theta_gate=True)
    assert (default.theta_gate, on.theta_gate) == (0.0, 1.0) and on.b_hat_gate == default.b_hat_gate > 0
    assert Params.for_vehicle(**args, theta_gate=False).theta_gate == 0.0
    assert Params.for_vehicle(**args, theta_gate=True, integral_gate=False).theta_gate == 0.0
    assert Params.for_vehicle(**args, theta_gate=True, integral_action=False).theta_gate == 0.0
    assert on.replace(theta_gate=0.0, lambda_theta=default.lambda_theta).to_dict() == default.to_dict()
    assert on.lambda_theta == pytest.approx(default.lambda_theta * THETA_RATE_DIVISOR / THETA_RATE_DIVISOR_GATED)
    assert THETA_RATE_DIVISOR_GATED < THETA_RATE_DIVISOR
    assert Params.for_vehicle(**args, theta_gate=True, integral_gate=False).to_dict() == \
        Params.for_vehicle(**args, integral_gate=False).to_dict()
    noisy = dict(noise={"position": 1e-3, "velocity": 1e-2, "attitude": 1e-3, "rate": 1e-2}, max_moment=0.01)
    noisy_on = Params.for_vehicle(**args, **noisy, theta_gate=True)
    assert noisy_on.theta_gate == 1.0 and noisy_on.lambda_theta == Params.for_vehicle(**args, **noisy).lambda_theta
    assert Params().theta_gate == 0.0


def test_for_vehicle_gate_floor_rule():
    """for_vehicle(theta_gate=True, gate_floor=True) adds the gate's floor GATE_FLOOR = THETA_RATE_DIVISOR_GATED /
    THETA_RATE_DIVISOR_LAGGING (the gated (38) at its floor learns at the lagging rotors' pole k1/5) and changes
    nothing else; without theta_gate (or the gate) the switch changes nothing, and the default has no floor."""
    from tpv_sym.params.vehicles import B_RATE_DIVISOR, B_RATE_DIVISOR_GATED, GATE_FLOOR, THETA_RATE_DIVISOR_LAGGING
    assert GATE_FLOOR == pytest.approx(THETA_RATE_DIVISOR_GATED / THETA_RATE_DIVISOR_LAGGING, rel=1e-12)
    assert GATE_FLOOR * B_RATE_DIVISOR < B_RATE_DIVISOR_GATED        # b_hat at its floor slower than the ungated k1/5
    args = dict(mass=0.03, mass_uncertainty=0.2, J=(1.4e-5, 1.4e-5, 2.2e-5), max_thrust=0.6, sample_rate=500.0)
    gated, floored = Params.for_vehicle(**args, theta_gate=True), Params.for_vehicle(**args, theta_gate=True, gate_floor=True)
    assert (gated.b_hat_gate_floor, floored.b_hat_gate_floor) == (0.0, GATE_FLOOR)
    assert floored.replace(b_hat_gate_floor=0.0).to_dict() == gated.to_dict()
    assert "b_hat_gate_floor" in floored.derivation
    for kw in ({}, {"integral_gate": False}, {"integral_action": False}):
        assert Params.for_vehicle(**args, **kw, gate_floor=True).to_dict() == Params.for_vehicle(**args, **kw).to_dict()
    assert Params.for_vehicle(**args).b_hat_gate_floor == 0.0
    with pytest.raises(ParameterError, match="gate_floor"):
        Params.for_vehicle(**args, gate_floor="yes")


# ---- projections of mu1_hat, vartheta_i_hat and dead-zones (params/variants.py) ---------------------

BOUNDED = ("mu1_hat_bound", "vartheta1_hat_bound", "vartheta2_hat_bound", "s2_dead_zone", "Omega_dead_zone")


def _law_without_bounded_variants(monkeypatch):
    """controller_expressions as if the projections and dead-zones were not in the code."""
    import tpv_sym.model.attitude as att
    import tpv_sym.model.translational as tr
    for mod in (att, tr):
        monkeypatch.setattr(mod, "dead_zone", lambda x, r: 1)
        monkeypatch.setattr(mod, "proj_bounded", lambda ups, est, bound, n: ups)
    from tpv_sym.model.closed_loop import controller_expressions
    x, xc, ref, par = ca.SX.sym("x", NX), ca.SX.sym("xc", NXC), ca.SX.sym("ref", NREF), ca.SX.sym("par", NPAR)
    e = controller_expressions(x, xc, ref, par)
    return ca.Function("plain", [x, xc, ref, par], [e["T"], e["Gamma"], e["xc_dot"]])


def test_bounds_and_dead_zones_at_zero_are_the_paper_law_bit_for_bit(monkeypatch):
    """With every bound and dead-zone 0 the law's outputs equal, bit for bit, those of the law
    built without the variants' code (so a sampled flight, xc included, is identical)."""
    x, xc, ref = _points(300, seed=4)
    for P in (Params(), robust_adaptation(Params())):      # the paper's law, and the leaks on
        assert all(getattr(P, n) == 0 for n in BOUNDED)
        a = _eval(P, x, xc, ref)
        plain = _law_without_bounded_variants(monkeypatch)
        b = [np.array(o) for o in plain.map(len(x))(x.T, xc.T, ref.T, np.tile(P.controller_vector(), (len(x), 1)).T)]
        for u, v in zip(a, b):
            assert np.array_equal(u, v)
        monkeypatch.undo()
    on = _eval(Params(mu1_hat_bound=1.0, s2_dead_zone=0.5), x, xc, ref)[2]     # the check can fail
    assert not np.array_equal(on, _eval(Params(), x, xc, ref)[2])


def test_for_vehicle_bounds_the_estimates_by_default():
    args = (0.03, 0.1, (1.4e-5, 1.4e-5, 2.2e-5), 0.6, 200, 0.05)
    p, off = Params.for_vehicle(*args), Params.for_vehicle(*args, estimate_bounds=False)
    assert p.mu1_hat_bound == p.epsilon and p.vartheta1_hat_bound == pytest.approx(p.c2 * p.nu_eps)
    assert p.vartheta2_hat_bound == p.c2 and off.mu1_hat_bound == 0 and p.s2_dead_zone == 0
    assert "mu1_hat_bound" in p.derivation and "mu1_hat_bound" not in off.derivation
    with pytest.raises(ParameterError) as e:
        p.replace(mu1_hat0=2 * p.mu1_hat_bound).validate()
    assert e.value.parameter == "mu1_hat0"


def test_projections_and_dead_zones_bound_the_estimates_under_noise():
    """The Crazyflie's circle with strong Gaussian noise for 30 s, the same draws: the paper's
    estimates grow past the bounds; projected, each stays in [0, bound]; with the dead-zones as
    well they grow less still."""
    from tpv_sym.integrations.rotorpy import vehicle_params
    quad = {"mass": 0.03, "Ixx": 1.43e-5, "Iyy": 1.43e-5, "Izz": 2.89e-5, "num_rotors": 4, "k_eta": 2.3e-08,
            "rotor_speed_max": 2500, "tau_m": 0.072}
    ref = Reference.from_callable(lambda t: ca.vertcat(0.5 * ca.sin(t), 0.5 * ca.cos(t) - 0.5, 0 * t))
    noise = np.r_[[0.01] * 3, [0.05] * 3, [0.01] * 3, [0.05] * 3]
    paper = vehicle_params(quad, 200.0, estimate_bounds=False)
    bounds = vehicle_params(quad, 200.0).replace(mu1_hat_bound=0.3, vartheta1_hat_bound=1e-4,
                                                 vartheta2_hat_bound=5e-6)
    zoned = bounds.replace(s2_dead_zone=1.0, Omega_dead_zone=0.5)
    est = ("mu1_hat", "vartheta1_hat", "vartheta2_hat")
    top = {}
    for name, P in (("paper", paper), ("bounds", bounds), ("zoned", zoned)):
        t, x, xc, h, _ = _fly(P, ref, _zero(), _level(), 30.0, rate=200.0, noise=noise, seed=7)
        assert np.all(h == 0)
        top[name] = {n: xc[:, XC.index(n)].max() for n in est}
        assert min(xc[:, XC.index(n)].min() for n in est) >= 0
    for n in est:
        b = getattr(bounds, n + "_bound")
        assert top["paper"][n] > b                 # the check can fail: the paper's law exceeds the bound
        assert top["bounds"][n] <= b * (1 + 1e-9) and top["zoned"][n] <= top["bounds"][n]
    assert top["zoned"]["mu1_hat"] < 0.5 * top["bounds"]["mu1_hat"]


def test_verifier_entries_of_the_projections_and_dead_zones_hold_and_a_wrong_law_fails():
    from tpv_sym.verify.core import Checker, Context, Sampler
    from tpv_sym.verify.variants import bounded_estimates
    ctx = Context()
    ck = Checker(ctx, Sampler(ctx.params, 150, 0), method="sample")
    good = list(bounded_estimates(ck))
    assert len(good) >= 19 and all(e.status == "holds" for e in good)
    par = ctx.par
    wrong = ca.substitute(ctx.e["xc_dot"], ca.vertcat(par[PAR.index("mu1_hat_bound")], par[PAR.index("Omega_dead_zone")]),
                          ca.vertcat(0, 10 * par[PAR.index("Omega_dead_zone")]))   # no projection; zone 10x wider
    bad = {e.equation: e.status for e in bounded_estimates(ck, law=wrong)}
    assert bad["37, 6-8 (variant mu1_hat_bound, p1)"] == "violated"
    assert bad["46 (variant Omega_dead_zone)"] == "violated" and bad["47 (variant Omega_dead_zone)"] == "violated"
    assert bad["46, 6-8 (variant vartheta1_hat_bound, p1)"] == "holds"


def test_theta_clip_keeps_the_sampled_step_in_the_band_and_is_the_paper_step_inside():
    """A forward-Euler step of (38) at 200 Hz from theta_bar_hat in the projection's band, with the
    Hummingbird's derived gains, leaves [-(B + eps), B + eps] under the paper's step; with the
    variant theta_clip (on in for_vehicle) it never does, and where the paper's step stays inside
    the two are equal bit for bit."""
    from tpv_sym.model.sampled import sampled_step_function
    p = Params.for_vehicle(0.5, 0.2, (0.00365, 0.00368, 0.00703), 50.1, 200.0, motor_time_constant=0.005)
    assert p.theta_clip == 1 and Params().theta_clip == 0 and "theta_clip" in p.derivation
    assert Params.for_vehicle(0.5, 0.2, (0.00365, 0.00368, 0.00703), 50.1, 200.0, theta_clip=False).theta_clip == 0
    n = 400
    x, xc, ref = _points(n, seed=7)
    x[:, 3:6] *= 3                                      # velocity errors: large s1, Upsilon (38)
    edge = p.proj_B + p.proj_eps
    rng = np.random.default_rng(7)
    xc[:, XC.index("theta_bar_hat")] = rng.choice([-1, 1], n) * rng.uniform(p.proj_B, edge, n)
    xc[:, XC.index("kappa1")] = xc[:, XC.index("kappa2")] = 1.0
    i = XC.index("theta_bar_hat")
    f = sampled_step_function().map(n)
    out = {}
    for clip in (1.0, 0.0):
        par = np.tile(p.replace(theta_clip=clip).controller_vector(), (n, 1)).T
        _, _, xc_next, health, _ = f(x.T, xc.T, ref.T, par, 0.005)
        out[clip] = (np.array(xc_next)[i], np.array(health).ravel())
    (clipped, h1), (paper, h0) = out[1.0], out[0.0]
    ok = (h1 == 0) & (h0 == 0)
    assert np.sum(ok & (np.abs(paper) > edge)) > 10          # the paper's step leaves the band
    assert np.all(np.abs(clipped[h1 == 0]) <= edge)
    inside = ok & (np.abs(paper) <= edge)
    assert inside.sum() > 10 and np.array_equal(clipped[inside], paper[inside])


# The Hummingbird 20 % heavy take-off (examples/flight_family.py, rotorpy hummingbird heavy, seed 2, 200 Hz,
# theta_clip = 0): the sampled step at t = 0.02 s that first left [-(B + eps), B + eps] (B + eps = 0.4583),
# theta_bar_hat -0.379 -> -0.467; its inputs as the Controller saw them (paper frame)
_OVERSHOOT = dict(
    vehicle=((0.5, 0.2, (0.00365, 0.00368, 0.00703), 50.13, 200.0), {"motor_time_constant": 0.005}),
    x=[0.6203630074565385, -0.2614710097937451, 0.24673161483951933, -0.00010503538638635665, -0.0003864268465405956,
       0.02338347754309114, -0.003986871519630876, -0.001255074425960523, -0.5500752983208582, 0.8351046017241733,
       -0.6819087798779052, -0.8147492246180896, 0.01369292083543049],
    xc=[-0.45604137616236007, -2.7861744840598472, -0.4679105623046223, 0.9999972224696793, 0.9999986081764214,
        0.005094630420060951, -0.37931353854043337, 0.009533759438959398, 0.0020180662662907787, -0.6664584226705491,
        0.4873030393931869, 0.0],
    ref=[0.9995291569535023, -0.030683291867413566, 0.0, -0.047080609415536434, -1.53368295818173, 0.0,
         -2.353291447131326, 0.07224074237263851, 0.0, 0.11084658680793899, 3.610903156743065, 0.0, 0.0, 0.0, 0.0])


def test_bare_sampled_step_keeps_theta_in_its_interval_on_the_overshoot_case(tmp_path):
    """The bare sampled step, without the recovery supervisor (the CasADi Function and the compiled
    generated/tpv_sampled.c, tpv_sampled_step), on the step of the Hummingbird's heavy take-off that
    left theta_bar_hat's projection interval: with theta_clip = 1 (for_vehicle's default) it ends on
    the edge -(B + eps), with theta_clip = 0 (the paper's Euler step of (38)) beyond it; the two
    builds agree."""
    from float_build import SampledStep, compile_double_shared
    from tpv_sym.model.sampled import sampled_step_function
    args, kw = _OVERSHOOT["vehicle"]
    p = Params.for_vehicle(*args, **kw)
    assert p.theta_clip == 1
    edge, i = p.proj_B + p.proj_eps, XC.index("theta_bar_hat")
    x, xc, ref = (np.array(_OVERSHOOT[k], float) for k in ("x", "xc", "ref"))
    assert abs(xc[i]) < p.proj_B                                  # starts inside the interval
    c_step = SampledStep(compile_double_shared(tmp_path), np.float64)
    Ts = 1 / 200.0
    after = {}
    for clip in (1.0, 0.0):
        par = p.replace(theta_clip=clip).controller_vector()
        _, _, xc_py, health, _ = sampled_step_function()(x, xc, ref, par, Ts)
        code, _, _, xc_c, _ = c_step(x, xc, ref, par, Ts)
        assert int(health) == 0 and code == 0
        assert xc_c[i] == pytest.approx(float(xc_py[i]), rel=1e-12)
        after[clip] = xc_c[i]
    assert after[1.0] == pytest.approx(-edge, rel=1e-12)          # clipped onto the edge
    assert after[0.0] < -edge - 0.1 * p.proj_eps                  # the paper's step leaves the interval
