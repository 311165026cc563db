"""Every bad input gets one clear ParameterError naming the parameter."""
import math

import numpy as np
import pytest

from tpv_sym.model import disturbances
from tpv_sym.params import ParameterError, Params
from tpv_sym.sim.run import initial_state, simulate

X0 = initial_state(9)


def raises(param, match, **kw):
    with pytest.raises(ParameterError, match=match) as e:
        simulate(t_final=kw.pop("t_final", 1.0), **kw)
    assert e.value.parameter == param
    assert "casadi" not in str(e.value).lower()


def test_Um_not_below_g():
    raises("Um", r"Um < g", params=Params(Um=9.8))
    raises("Um", r"Um < g", params=Params(Um=12.0))


def test_um1_outside_assumption2():
    raises("um1", r"um1 > sup\|\|b\(t\)\|\| = 0.2", params=Params(um1=0.2))
    raises("um1", r"um1 \+ sup\|\|v_d'\(t\)\|\| <= Um", params=Params(um1=9.4))
    # the input that broke the condition is named: the disturbance scale, or Um
    raises("dist_scale", r"b\(t\) times 5 has sup\|\|b\(t\)\|\| = 1.299.* >= um1 = 1", dist_scale=5.0)
    raises("Um", r"um1 \+ sup\|\|v_d'\(t\)\|\| <= Um", params=Params(Um=1.1))
    # with a larger disturbance the same um1 = 1 is no longer admissible
    big = disturbances.Disturbance.from_callable(lambda t: [2 + 0 * t, 0, 0], lambda t: [0 * t, 0, 0])
    raises("um1", r"um1 > sup", disturbance=big)


@pytest.mark.parametrize("name", ["k1", "k2", "k3", "lambda1", "lambda2", "sigma1", "sigma2", "lambda_theta",
                                  "lambda_mu1", "epsilon", "c1", "c2", "kq", "lambda_vartheta1",
                                  "lambda_vartheta2", "proj_delta", "m", "g"])
@pytest.mark.parametrize("value", [0.0, -1.0])
def test_non_positive_gain(name, value):
    raises(name, r"must be > 0", params=Params(**{name: value}))


def test_non_positive_inertia():
    raises("J", r"> 0", params=Params(J=(0.25, 0.0, 0.3)))


@pytest.mark.parametrize("name", ["kappa1_0", "kappa2_0"])
def test_kappa0_not_positive(name):
    raises(name, r"must be > 0", params=Params(**{name: 0.0}))


def test_projection_lets_theta_hat_reach_zero():
    raises("proj_B", r"theta_hat .* reach .* <= 0", params=Params(proj_B=9.95))
    raises("theta0", r"need theta0 > proj_B \+ proj_eps", params=Params(theta0=4.0))   # the one changed
    raises("proj_eps", r"theta_hat", params=Params(proj_eps=6.5))
    raises("theta_bar_hat0", r"<= proj_B", params=Params(theta_bar_hat0=-4.5))


def test_bad_quaternions_and_states():
    x = X0.copy(); x[6:10] = 0
    raises("x0", r"quaternion .* is zero", x0=x)
    x = X0.copy(); x[6:10] = [0.5, 0.5, 0.5, 0.6]
    raises("x0", r"must be unit", x0=x)
    raises("x0", r"13 entries", x0=X0[:12])
    raises("x0", r"13 entries", x0=np.r_[X0, 0.0])
    raises("x0", r"sequence", x0="abc")


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
def test_nan_or_inf_anywhere(bad):
    raises("k3", r"finite", params=Params(k3=bad))
    raises("J", r"finite", params=Params(J=(0.25, bad, 0.3)))
    raises("u0", r"finite", params=Params(u0=(0, 0, bad)))
    x = X0.copy(); x[11] = bad
    raises("x0", r"not finite", x0=x)
    raises("t_final", r"finite number > 0", t_final=bad)


@pytest.mark.parametrize("t_final", [0.0, -5.0])
def test_t_final_not_positive(t_final):
    raises("t_final", r"> 0", t_final=t_final)


def test_bad_seed_and_nu_eps():
    raises("seed", r"non-negative integer", seed=-1)
    raises("nu_eps", r">= 0", params=Params(nu_eps=-1e-3))


def test_params_file_errors(tmp_path):
    p = tmp_path / "p.json"
    p.write_text('{"k1": "fast"}')
    with pytest.raises(ParameterError, match="k1: must be a number"):
        Params.load(p)
    p.write_text('{"kone": 1}')
    with pytest.raises(ParameterError, match="kone: unknown parameter"):
        Params.load(p)
    with pytest.raises(ParameterError, match="file not found"):
        Params.load(tmp_path / "missing.toml")
