"""The interval prover (tpv_sym/verify/interval.py) on claims with known answers."""
import math

import casadi as ca
import numpy as np
import pytest

from tpv_sym.verify import interval
from tpv_sym.verify.enclosure import Interval
from tpv_sym.verify.interval import Program, UnsupportedOp, prove


def test_true_inequalities_are_proved():
    x, y = ca.SX.sym("x"), ca.SX.sym("y")
    c = prove(-(x ** 2 - 2 * x + 1.01), [x], [(-3, 3)])             # min of x^2 - 2x + 1.01 is 0.01
    assert c.status == "proved" and c.worst_bound <= 0 and c.depth >= 1 and c.boxes >= 1
    c = prove(ca.sin(x) - x, [x], [(1e-3, 3)])                        # sin x < x for x > 0
    assert c.status == "proved"
    c = prove(ca.tanh(x) * ca.tanh(y) - 1, [x, y], [(-3, 3), (-3, 3)], tol=-1e-12)
    assert c.status == "proved"
    c = prove(ca.sqrt(x ** 2 + y ** 2) - ca.fabs(x) - ca.fabs(y) - 0.1, [x, y], [(-2, 2), (-2, 2)])   # 2-norm <= 1-norm
    assert c.status == "proved"


def test_false_inequalities_give_a_rechecked_counterexample():
    x, y = ca.SX.sym("x"), ca.SX.sym("y")
    c = prove(x ** 2 - x, [x], [(0, 2)])                              # x^2 <= x fails for x > 1
    assert c.status == "counterexample" and c.point["x"] > 1 and c.value > 0
    # a violation on a thin set that random points miss: found by branch and bound
    c = prove(x - 1.999, [x], [(0, 2)], samples=0)
    assert c.status == "counterexample" and c.point["x"] > 1.999
    c = prove(-(x * y) + 0.0, [x, y], [(-1, 1), (-1, 1)], samples=0)  # xy >= 0 is false
    assert c.status == "counterexample" and c.point["x"] * c.point["y"] < 0
    f = ca.Function("f", [x, y], [-(x * y)])
    assert float(f(c.point["x"], c.point["y"])) > 0                     # re-checked here too


def test_undecided_is_not_proved():
    x = ca.SX.sym("x")
    c = prove(ca.sin(x) - x, [x], [(0, 3)], max_boxes=50)            # tight at x = 0
    assert c.status == "undecided" and "limit" in c.reason


def test_exclusion_box_is_listed():
    x = ca.SX.sym("x")
    c = prove(ca.sin(x) - x, [x], [(0, 3)], exclude=[[(-1, 1e-3)]])
    assert c.status == "proved" and c.excluded == [[(-1.0, 1e-3)]] and "excluded" in c.summary()


def test_enclosures_contain_the_float_values():
    x, y = ca.SX.sym("x"), ca.SX.sym("y")
    e = ca.vertcat(ca.tanh(x) * ca.cosh(y), ca.sqrt(x ** 2 + 1) / (y + 3), ca.fmax(x, y) - ca.fmin(x, y),
                   ca.if_else(x < y, x ** 3, ca.exp(y)), ca.fabs(x - y) ** 1.5, ca.sign(x) * ca.log(2 + y))
    f = ca.Function("f", [ca.vertcat(x, y)], [e])
    prog = Program(f)
    rng = np.random.default_rng(0)
    for _ in range(30):
        lo = rng.uniform(-1, 1, 2)
        hi = lo + rng.uniform(0, 0.5, 2)
        enc = prog.interval([[Interval(lo[0], hi[0]), Interval(lo[1], hi[1])]])[0]
        for _ in range(5):
            p = lo + (hi - lo) * rng.uniform(size=2)
            v = np.array(f(p)).ravel()
            for k in range(len(v)):
                assert enc[k].a <= v[k] <= enc[k].b, (k, v[k], enc[k])


def test_unknown_opcode_is_refused():
    x = ca.SX.sym("x")
    with pytest.raises(UnsupportedOp, match="ATAN"):
        Program(ca.Function("f", [x], [ca.atan(x)]))


def test_mp_evaluation_separates_identity_from_rounding():
    x = ca.SX.sym("x", 1)
    vals = [np.array([[0.3], [1.7]])]
    assert interval.mp_residual([x], vals, ca.tanh(x) ** 2 + 1 / ca.cosh(x) ** 2, 1, [0, 1]) < 1e-30
    assert interval.mp_residual([x], vals, ca.tanh(x) ** 2, 1 - 1.000001 / ca.cosh(x) ** 2, [0, 1]) > 1e-8
    assert interval.symbolic_zero(2 * x - x - x) and not interval.symbolic_zero(ca.tanh(x) ** 2 + 1 / ca.cosh(x) ** 2 - 1)
    assert math.isclose(interval.MP_PREC, 113)
