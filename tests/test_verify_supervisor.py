"""The verifier's entries for the recovery supervisor (tpv_sym/verify/supervisor.py): the bounds
are proved by the interval prover, and deliberately wrong claims are refused with a counterexample."""
import casadi as ca
import numpy as np
import pytest

from tpv_sym.model.supervisor import HOLD_TILT, U_LIMIT, hold_direction
from tpv_sym.verify import GROUPS, supervisor
from tpv_sym.verify.core import Checker, Context, Sampler

PROVED = ("supervisor (anti-windup, u of 10-11)", "supervisor (anti-windup, F of 9)", "supervisor (hold vertical)",
          "supervisor (hold thrust >= 0)", "supervisor (re-initialised estimates)")


@pytest.fixture(scope="module")
def setup():
    ctx = Context()
    return Checker(ctx, Sampler(ctx.params, 50, seed=0), method="interval", budget=30), \
        supervisor.claims(ctx.params), ctx.params


def test_registered():
    assert supervisor in GROUPS


@pytest.mark.parametrize("label", PROVED)
def test_bounds_are_proved(setup, label):
    ck, claims, _ = setup
    claim, lhs, rhs, variables, box, tol, note = claims[label]
    e = ck.proof(label, claim, lhs, rhs, variables, box, tol=tol, note=note)
    assert e.method == "interval-proof" and e.status == "holds", e.note


def test_wrong_anti_windup_claim_is_refused(setup):
    """|u_i| <= 0.99 Um atanh(1 - SAT_MARGIN) is false (the clamp is at the limit itself)."""
    ck, claims, p = setup
    claim, lhs, rhs, variables, box, tol, _ = claims["supervisor (anti-windup, u of 10-11)"]
    e = ck.proof("wrong", claim, lhs, 0.99 * rhs, variables, box, tol=tol)
    assert e.status == "violated" and e.witness is not None
    u = e.witness["point"]["u"]
    assert abs(u) > 0.99 * p.Um * U_LIMIT                        # the clamp's own neighbourhood


def test_wrong_tilt_claim_is_refused(setup):
    """Half the stated tilt, |f_h| <= HOLD_TILT/2 f_3, is exceeded: a counterexample, not an undecided proof."""
    ck, claims, p = setup
    variables, box, tol = claims["supervisor (hold tilt)"][3:6]
    x = ca.vertcat(ca.DM.zeros(3), ca.vertcat(*variables), ca.DM([0, 0, 0, 1]), ca.DM.zeros(3))
    f = hold_direction(x, ca.DM(p.controller_vector()))
    e = ck.proof("wrong", "tilt <= atan(HOLD_TILT/2)", ca.norm_2(f[:2]) - HOLD_TILT / 2 * f[2], ca.DM(0),
                 variables, box, tol=tol)
    assert e.status == "violated", e.note


def test_wrong_reinitialisation_claim_is_refused(setup):
    """kappa1 re-initialised to at least twice kappa1(0) is false."""
    ck, claims, p = setup
    claim, lhs, rhs, variables, box, tol, _ = claims["supervisor (re-initialised estimates)"]
    wrong = ca.vertcat(lhs[0] + (2 * p.kappa1_0 - 1e-150 / p.sigma1) * p.sigma1, lhs[1:])
    e = ck.proof("wrong", "kappa1 >= 2 kappa1(0)", wrong, rhs, variables, box, tol=tol)
    assert e.status == "violated"
    assert np.isfinite(e.witness["g"])
