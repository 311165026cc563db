"""Witnesses against the paper's constants (tpv_sym/verify/witness.py, Checker.beyond_samples)."""
import math

import casadi as ca
import numpy as np
import pytest

from tpv_sym.params.core import Params
from tpv_sym.verify import witness
from tpv_sym.verify.core import Checker, Context, Sampler
from tpv_sym.verify.translational import mu1_pointwise, terms


@pytest.fixture(scope="module")
def ck():
    ctx = Context()
    return Checker(ctx, Sampler(ctx.params, 300, seed=2))


def test_mu1_constant_bounds_the_pointwise_side_of_35(ck):
    mu = witness.mu1_constant(Params())
    # kappa1 >= 1e-6 kappa1(0), the sampler's lowest: phi1_bar = sqrt(3) um1/(kappa1 sigma1)
    assert 6e10 < mu["mu1"] < 6.4e10 and math.isclose(mu["phi1_bar"], math.sqrt(3) * 1e8)
    c = ck.ctx
    (pw,) = ck.sampler.evaluate(c, [mu1_pointwise(c, terms(c))])
    assert np.all(pw <= mu["mu1"])
    # at s1 = 0 and the lowest kappa1 the first factor is at its sup; the second lacks ||b||, theta_tilde T and
    # ||phi2|| there (phi2 = 0 at s1 = 0; its sup phi2_bar is at ||tanh s1|| = kappa1 sigma1)
    (pw,) = witness.s2_family(c, [1.0]).evaluate(c, [mu1_pointwise(c, terms(c))])
    second = mu["mu1"] / mu["a_bar"] - mu["phi2_bar"] - c.params.um1 - (2 * c.params.proj_B + c.params.proj_eps) * mu["T_max"]
    assert 0.999 * mu["a_bar"] * second < pw[0, 0] < mu["mu1"]
    # a smaller kappa1 bound gives a larger constant
    assert witness.mu1_constant(Params(), kappa1_min=1e-7)["mu1"] > 9 * mu["mu1"]


def test_s2_family_is_what_it_says(ck):
    c = ck.ctx
    pts = witness.s2_family(c, [0.5, 3.0, 400.0])
    s1, s2, qt, Om, k1 = pts.evaluate(c, [c.e["s1"], c.e["s2"], c.e["Q_tilde"][0:3], c.e["Omega"], c.c["kappa1"]])
    assert np.allclose(s1, 0) and np.allclose(qt, 0, atol=1e-12) and np.allclose(Om, 0, atol=1e-9)
    assert np.allclose(s2, [[0.5, 0, 0], [3, 0, 0], [400, 0, 0]]) and np.all(k1 == witness.lowest_kappa1(c.params))


def test_beyond_samples_finds_the_threshold(ck):
    c = ck.ctx
    ns2 = ca.norm_2(c.e["s2"])
    fam = (lambda r: witness.s2_family(c, r), "the s2 family")
    # ||s2|| <= 1000 holds at every sample (||s2|| <= ~300 there) and fails along the family from 1000 on
    e = ck.inequality("t", "", ns2, 1000 + 0 * ns2)
    assert e.status == "holds"
    e = ck.beyond_samples(e, ns2, 1000 + 0 * ns2, *fam)
    assert e.status == "violated" and abs(e.witness["threshold_s2_norm"] - 1000) < 1e-6
    assert e.witness["lhs_mp"] > e.witness["rhs_mp"] and e.witness["s2_norm"] > 1000
    # a claim true along the family stays true
    e = ck.beyond_samples(ck.inequality("t", "", -ns2, 0 * ns2), -ns2, 0 * ns2, *fam)
    assert e.status == "holds" and "Also holds along the s2 family" in e.note


def test_yaw_error_points_are_what_they_say(ck):
    c = ck.ctx
    pts = witness.yaw_error_points(c, [0.5, 2.0])
    qt, Om, wt, wd = pts.evaluate(c, [c.e["Q_tilde"][0:3], c.e["Omega"], c.e["omega_tilde"], c.e["omega_d"]])
    assert np.allclose(np.abs(qt[:, 2]), np.sin([0.25, 1.0])) and np.allclose(wt, 0) and np.allclose(wd, 0)
    assert np.allclose(Om, c.params.c1 * qt)


def test_misprint_inequality_needs_the_printed_form_to_fail(ck):
    c = ck.ctx
    nwt = ca.norm_2(c.e["omega_tilde"])
    pts = witness.yaw_error_points(c, [1.0])
    zero = 0 * nwt
    ok = ck.inequality("t (corrected)", "", zero, nwt)
    assert ck.misprint_inequality("t", "", zero, nwt, ok, pts, "the yaw points").status == "holds"
    # 0 <= ||omega_tilde|| - 1e-3 holds at every sample and fails where omega_tilde = 0
    e = ck.misprint_inequality("t", "", zero, nwt - 1e-3, ok, pts, "the yaw points")
    assert e.status == "misprint" and e.witness["at"] == "the yaw points" and e.witness["lhs_mp"] > e.witness["rhs_mp"]
    bad = ck.inequality("t (corrected)", "", zero, nwt - 10)
    assert bad.status == "violated"
    assert ck.misprint_inequality("t", "", zero, nwt - 1e-3, bad, pts, "the yaw points").status == "violated"


def test_huge_gains_give_a_refusal_not_an_overflow():
    """k1 = 1e300 (Params accepts any finite gain): the s2 family's -r/k1^2 overflowed a Python float
    (OverflowError, verify exit 70); now its points are refused with the reason, and mu1 is inf, not a raise."""
    c = Context(Params(nu_eps=0.0, k1=1e300))
    assert witness.s2_family(c, [1.0, 10.0]).refused
    assert witness.mu1_constant(Params(nu_eps=0.0, Um=1e200, g=2e200))["mu1"] == float("inf")
