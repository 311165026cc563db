"""Self-test of the interval prover's soundness (tpv_sym/verify/interval.py, enclosure.py).

False claims it must refuse (jumps the AD Jacobian does not see, violations on thin sets that
random points miss, margins below one ulp) and true ones of the same shape it must prove.
Exact values are computed with mpmath at 300 bits."""
import math

import casadi as ca
import numpy as np
import pytest
from mpmath import mp

from tpv_sym.verify import enclosure as E
from tpv_sym.verify.interval import Program, prove

x, y = ca.SX.sym("x"), ca.SX.sym("y")


def refused(cert):
    return cert.status != "proved"


# ---- jumps: the mean-value form must not be used across them ---------------------------------
JUMPS = [
    ("sign(x - 0.9999999) <= 0", ca.sign(x - 0.9999999), [x], [(0, 1)]),
    ("if_else(x > 0.9999999, 1, 0) <= 0", ca.if_else(x > 0.9999999, 1, 0), [x], [(0, 1)]),
    ("if_else(x^2 + y^2 > 1.9999, 10, 0) - 1 <= 0", ca.if_else(x ** 2 + y ** 2 > 1.9999, 10, 0) - 1, [x, y],
     [(-1, 1), (-1, 1)]),
    ("if_else(x >= 0.5, 1, 0) - 0.5 <= 0", ca.if_else(x >= 0.5, 1, 0) - 0.5, [x], [(0, 1)]),
    ("(x > 0.25) * (y < -0.7) - 0.5 <= 0", (x > 0.25) * (y < -0.7) - 0.5, [x, y], [(-1, 1), (-1, 1)]),
    ("x + sign(x - 0.3) <= 1.2", x + ca.sign(x - 0.3) - 1.2, [x], [(0, 1)]),
    ("floor-like step: x - if_else(x > 0.6, 0.5, 0) <= 0.55", x - ca.if_else(x > 0.6, 0.5, 0) - 0.55, [x],
     [(0, 1)]),
]


@pytest.mark.parametrize("name, g, xs, box", JUMPS, ids=[j[0] for j in JUMPS])
@pytest.mark.parametrize("samples", [0, 4096])
def test_false_claims_with_jumps_are_refused(name, g, xs, box, samples):
    c = prove(g, xs, box, samples=samples, max_boxes=5000)
    assert refused(c), c.summary()
    assert c.status == "counterexample", c.summary()          # and the violation is found
    f = ca.Function("f", [ca.vertcat(*xs)], [g])
    assert float(f([c.point[str(v)] for v in xs])) > 0


CONTINUOUS_KINKS = [
    ("fmax(x, y) - fabs(x) - fabs(y) <= 0.01", ca.fmax(x, y) - ca.fabs(x) - ca.fabs(y) - 0.01, [x, y],
     [(-1, 1), (-1, 1)]),
    ("if_else(x > 0, x^2, 0) - fabs(x) <= 0.01", ca.if_else(x > 0, x ** 2, 0) - ca.fabs(x) - 0.01, [x], [(-1, 1)]),
    ("sign(x) * x <= 1.0001", ca.sign(x) * x - 1.0001, [x], [(-1, 1)]),
    ("if_else(x > 0.5, 1, 0) + x <= 2.0001", ca.if_else(x > 0.5, 1, 0) + x - 2.0001, [x], [(0, 1)]),
    ("if_else(x > 0.5, 1, 0) - 1 <= 0", ca.if_else(x > 0.5, 1, 0) - 1, [x], [(0, 1)]),
    ("sign(x - 0.9999999) - 1 <= 0", ca.sign(x - 0.9999999) - 1, [x], [(0, 1)]),
]


@pytest.mark.parametrize("name, g, xs, box", CONTINUOUS_KINKS, ids=[j[0] for j in CONTINUOUS_KINKS])
def test_true_claims_with_kinks_and_jumps_are_proved(name, g, xs, box):
    c = prove(g, xs, box, max_boxes=5000)
    assert c.status == "proved", c.summary()


def test_smooth_flag_marks_undecided_jumps():
    prog = Program(ca.Function("g", [ca.vertcat(x, y)], [ca.if_else(x > 0.5, y, 2 * y), ca.sign(y)]))
    _, smooth = prog.interval([[E.Interval(0, 1), E.Interval(0, 1)]], smooth=True)
    assert not smooth                                   # x > 0.5 switches inside x in [0, 1]
    _, smooth = prog.interval([[E.Interval(0.6, 1), E.Interval(-1, 1)]], smooth=True)
    assert smooth                                       # decided; sign(y) feeds only the 2nd output


# ---- narrow windows ---------------------------------------------------------------------------
NARROW = [
    ("1e-12 - (x - 0.3)^2 <= 0", 1e-12 - (x - 0.3) ** 2, [x], [(0, 1)]),
    ("x - 1.9999999 <= 0", x - 1.9999999, [x], [(0, 2)]),
    ("exp(-((x - 0.7)^2 + (y + 0.2)^2) * 1e10) - 0.5 <= 0", ca.exp(-((x - 0.7) ** 2 + (y + 0.2) ** 2) * 1e10) - 0.5,
     [x, y], [(-1, 1), (-1, 1)]),
    ("tanh(1e6 (x - 0.123)) - 0.99 <= 0", ca.tanh(1e6 * (x - 0.123)) - 0.99, [x], [(0, 0.1231)]),
]


@pytest.mark.parametrize("name, g, xs, box", NARROW, ids=[j[0] for j in NARROW])
def test_false_claims_on_thin_sets_are_refused(name, g, xs, box):
    c = prove(g, xs, box, samples=0, max_boxes=5000)
    assert c.status == "counterexample", c.summary()


# ---- margins below one ulp ---------------------------------------------------------------------
mp.prec = 300


def _neighbours(t):
    """(largest double < t, smallest double > t) for an exact real t (mpmath, not a double)."""
    d = float(t)
    if mp.mpf(d) > t:
        return math.nextafter(d, -math.inf), d
    if mp.mpf(d) < t:
        return d, math.nextafter(d, math.inf)
    return math.nextafter(d, -math.inf), math.nextafter(d, math.inf)


def _exact(fn, *args):
    with mp.workprec(300):
        return fn(*[mp.mpf(a) for a in args])


UNARY = [
    ("exp", ca.exp, mp.exp, (-700, 700)), ("exp tiny", ca.exp, mp.exp, (-330, -320)),
    ("log", ca.log, mp.log, (1e-3, 1e3)), ("sqrt", ca.sqrt, mp.sqrt, (0, 1e4)),
    ("tanh", ca.tanh, mp.tanh, (-20, 20)), ("sinh", ca.sinh, mp.sinh, (-50, 50)),
    ("cosh", ca.cosh, mp.cosh, (-50, 50)), ("sin", ca.sin, mp.sin, (-10, 10)), ("cos", ca.cos, mp.cos, (-10, 10)),
    ("pow 1.5", lambda v: v ** 1.5, lambda v: v ** mp.mpf(1.5), (0, 100)),
    ("pow -0.5", lambda v: v ** -0.5, lambda v: v ** mp.mpf(-0.5), (1e-3, 100)),
    ("inv", lambda v: 1 / v, lambda v: 1 / v, (0.1, 10)),
]


@pytest.mark.parametrize("name, cfn, mfn, rng_", UNARY, ids=[u[0] for u in UNARY])
def test_point_enclosures_are_rigorous_and_within_an_ulp(name, cfn, mfn, rng_):
    prog = Program(ca.Function("f", [x], [cfn(x)]))
    rng = np.random.default_rng(hash(name) % 2 ** 32)
    for v in rng.uniform(*rng_, 300):
        v = float(v)
        t = _exact(mfn, v)
        enc = prog.interval([[E.Interval(v)]])[0][0]
        below, above = _neighbours(t)
        assert mp.mpf(enc.a) <= t <= mp.mpf(enc.b), (name, v)               # contains the exact value
        assert below <= enc.a and enc.b <= above, (name, v, enc)             # and is at most 1 ulp wide


@pytest.mark.parametrize("name, cfn, mfn, rng_", UNARY[:4] + UNARY[5:9], ids=[u[0] for u in UNARY[:4] + UNARY[5:9]])
def test_sub_ulp_margins_decided_both_ways(name, cfn, mfn, rng_):
    """f(x) - d <= 0 at a point: refused with d the double just below f(x) (false by less than an
    ulp: 1e-158 for exp near -325), proved with the double just above."""
    rng = np.random.default_rng(1 + hash(name) % 2 ** 32)
    d = ca.SX.sym("d")
    for v in rng.uniform(*rng_, 20):
        v = float(v)
        below, above = _neighbours(_exact(mfn, v))
        assert refused(prove(cfn(x) - d, [x, d], [(v, v), (below, below)], samples=64, max_depth=4)), (name, v)
        assert prove(cfn(x) - d, [x, d], [(v, v), (above, above)], samples=64, max_depth=4).status == "proved"


@pytest.mark.parametrize("v", [-325.17, -353.9611364486205, -334.8328256555843, -331.5625877641031])
def test_exp_false_by_less_than_an_ulp_is_refused(v):
    """exp(v) - d <= 0 with d the double just below exp(v), false by < 1e-157; at the last three
    points mpmath's iv.exp (53 bits) returns an interval that misses exp(v)."""
    t = _exact(mp.exp, v)
    below, above = _neighbours(t)
    with mp.workprec(300):
        gap = float(t - mp.mpf(below))
    assert 0 < gap < 1e-157
    c = prove(ca.exp(x) - below, [x], [(v, v)])
    assert refused(c), c.summary()
    assert prove(ca.exp(x) - above, [x], [(v, v)]).status == "proved"


def test_atan2_enclosures_and_margins():
    prog = Program(ca.Function("f", [ca.vertcat(y, x)], [ca.atan2(y, x)]))
    rng = np.random.default_rng(3)
    d = ca.SX.sym("d")
    for yy, xx in rng.uniform(-5, 5, (300, 2)):
        yy, xx = float(yy), float(xx)
        t = _exact(mp.atan2, yy, xx)
        below, above = _neighbours(t)
        enc = prog.interval([[E.Interval(yy), E.Interval(xx)]])[0][0]
        assert mp.mpf(enc.a) <= t <= mp.mpf(enc.b) and below <= enc.a and enc.b <= above
    for yy, xx in rng.uniform(-5, 5, (20, 2)):
        below, above = _neighbours(_exact(mp.atan2, float(yy), float(xx)))
        box = [(float(yy),) * 2, (float(xx),) * 2]
        assert refused(prove(ca.atan2(y, x) - d, [y, x, d], box + [(below, below)], samples=64, max_depth=4))
        assert prove(ca.atan2(y, x) - d, [y, x, d], box + [(above, above)], samples=64, max_depth=4).status == "proved"


def test_atan2_on_boxes():
    pi_below, pi_above = _neighbours(mp.pi)
    # the angle tends to pi as y -> 0+ on x < 0: sup = pi, not attained
    assert prove(ca.atan2(y, x) - pi_above, [y, x], [(1e-300, 1), (-1, -0.5)]).status == "proved"
    # pi itself exceeds the double just below pi: false on the closed box touching y = 0 ... by 1e-16
    assert refused(prove(ca.atan2(y, x) - pi_below, [y, x], [(0, 1), (-1, -0.5)], max_boxes=500))
    assert refused(prove(ca.atan2(y, x) - 3.1415, [y, x], [(1e-12, 1), (-1, -0.5)], samples=0))
    # across the branch cut: never proved
    assert refused(prove(ca.atan2(y, x) - 4, [y, x], [(-1, 1), (-1, -0.5)], max_boxes=200))


def test_exact_results_stay_exact():
    for g in (ca.sqrt(x) - 2, ca.exp(x - 4) - 1, ca.log(x - 3), x * x - 16, (x - 4) * 1e300):
        assert prove(g, [x], [(4, 4)]).status == "proved"
        assert prove(-g, [x], [(4, 4)]).status == "proved"


# ---- box enclosures against exact values at random points --------------------------------------
def test_box_enclosures_contain_the_exact_values():
    e = ca.vertcat(ca.tanh(x) * ca.cosh(y), ca.sqrt(x ** 2 + 1) / (y + 3), ca.sin(3 * x) * ca.cos(2 * y),
                   ca.atan2(y + 2.5, x), ca.exp(x * y) - ca.sinh(y), ca.fabs(x - y) ** 1.5, ca.log(2 + y) ** 3)
    m = [lambda a, b: mp.tanh(a) * mp.cosh(b), lambda a, b: mp.sqrt(a ** 2 + 1) / (b + 3),
         lambda a, b: mp.sin(3 * a) * mp.cos(2 * b), lambda a, b: mp.atan2(b + mp.mpf(2.5), a),
         lambda a, b: mp.exp(a * b) - mp.sinh(b), lambda a, b: abs(a - b) ** mp.mpf(1.5),
         lambda a, b: mp.log(2 + b) ** 3]
    prog = Program(ca.Function("f", [ca.vertcat(x, y)], [e]))
    rng = np.random.default_rng(0)
    for _ in range(60):
        lo = rng.uniform(-1.5, 1.5, 2)
        hi = lo + rng.uniform(0, 1, 2) * rng.choice([1e-12, 1e-3, 1])
        enc = prog.interval([[E.Interval(lo[0], hi[0]), E.Interval(lo[1], hi[1])]])[0]
        for p in [lo, hi] + [lo + (hi - lo) * rng.uniform(size=2) for _ in range(4)]:
            with mp.workprec(300):
                for k, fn in enumerate(m):
                    t = fn(mp.mpf(float(p[0])), mp.mpf(float(p[1])))
                    assert mp.mpf(enc[k].a) <= t <= mp.mpf(enc[k].b), (k, p, enc[k])


def test_sin_cos_extrema_inside_the_interval():
    enc = Program(ca.Function("f", [x], [ca.vertcat(ca.sin(x), ca.cos(x))])).interval([[E.Interval(1.5, 1.6)]])[0]
    assert enc[0].b == 1.0 and enc[0].a < math.sin(1.5)
    assert enc[1].a <= math.cos(1.6) and enc[1].b >= math.cos(1.5)


# ---- a proof never overrides a sampled violation ------------------------------------------------
def _checker(method):
    from tpv_sym.verify.core import Checker
    ck = object.__new__(Checker)
    ck.sampler = type("S", (), {"n": 500})()
    ck.method, ck.budget = method, 5.0
    ck.sample, ck.interval = method in ("sample", "both"), method in ("interval", "both")
    return ck


def test_a_proof_contradicted_by_a_sample_is_an_error(monkeypatch):
    from tpv_sym.verify import interval
    real = interval.prove

    def lying(g, variables, box, **kw):             # a prover that claims everything
        c = real(g, variables, box, **kw)
        c.status = "proved"
        return c

    monkeypatch.setattr(interval, "prove", lying)
    with pytest.raises(interval.Inconsistent, match="not rounding"):
        _checker("both").proof("t", "x^2 <= x", x ** 2, x, [x], [(0, 2)])
    # a float excess that the rigorous enclosure at the point shows to be rounding is stated as such
    e = _checker("both").proof("t", "cancellation", (x + 1e10) ** 2 - 1e20 - 2e10 * x, x ** 2 + 1e-30, [x], [(0, 2)])
    assert e.status == "holds" and "is rounding" in e.note


def test_honest_prover_entries():
    ck = _checker("both")
    assert ck.proof("t", "x^2 <= x", x ** 2, x, [x], [(0, 2)]).status == "violated"
    assert ck.proof("t", "x^2 <= x", x ** 2, x, [x], [(0, 1)]).status == "holds"
    e = ck.proof("t", "jump", ca.sign(x - 0.9999999), 0, [x], [(0, 1)])
    assert e.status == "violated" and e.witness["point"]["x"] > 0.9999999
