"""Interval arithmetic over CasADi's instruction list, branch-and-bound proofs, and
high-precision evaluation (the `interval` method of `tpv-sym verify`).

A claim ``g(x) <= tol`` (every component of an SX column ``g``) over a box of its
variables is decided by:

* **Evaluation** of the CasADi Function's instruction list (``f.instruction_id(k)``,
  ``instruction_input``, ``instruction_output``, ``instruction_constant``), one
  instruction at a time, with mpmath's interval type ``mpmath.iv`` (53-bit
  endpoints, every elementary operation rounded outward by mpmath, so each
  enclosure contains the exact real result).  Operations ``mpmath.iv`` lacks
  (tanh, cosh, sinh) are built from its ``exp`` at the interval's endpoints,
  using their monotonicity (cosh: minimum 1 inside an interval containing 0);
  fmax/fmin/sign/comparisons/if_else are exact on endpoints.  An opcode not in
  ``IV_OPS`` is refused with ``UnsupportedOp`` (never guessed).
* **Enclosures**: the natural extension, intersected with the mean-value
  (centered) form ``g(m) + J(X) (X - m)``, ``J`` the exact Jacobian by CasADi AD.
* **Branch and bound**: a box is proved when every component's upper bound is
  <= tol; otherwise its midpoint is tested (a point whose interval lower bound
  exceeds tol is a rigorous counterexample; it is re-checked in floating point
  with the plain CasADi Function) and the box is bisected along its widest
  dimension (relative to the initial box), down to ``max_depth`` levels or until
  the time budget is spent ("undecided", with the worst bound left).
  Boxes inside an ``exclude`` box are skipped and the certificate lists them.

The same instruction list is also run with ``mpmath.mp`` numbers at
``MP_PREC`` bits (``mp_eval``): the high-precision fallback for identities that
CasADi's ``simplify`` does not reduce to zero.
"""
from __future__ import annotations

import heapq
import math
import time
from dataclasses import asdict, dataclass, field

import casadi as ca
import numpy as np
from mpmath import iv, mp

from .. import interrupt
from ..errors import DomainError, UnsupportedOp

MP_PREC = 113          # bits of the high-precision (mp) evaluation of identities
IV_PREC = 53           # bits of the interval endpoints (mpmath.iv, outward rounding)


_OPNAME = {getattr(ca, k): k[3:] for k in dir(ca) if k.startswith("OP_")}


# ---- interval rules -------------------------------------------------------------------
def _I(lo, hi=None):
    return iv.mpf([lo, lo if hi is None else hi])


def _mono(fn, up=True):
    """Extension of a monotone function from point evaluations at the two endpoints."""
    def rule(x):
        a, b = fn(x.a), fn(x.b)
        return iv.mpf([a.a, b.b]) if up else iv.mpf([b.a, a.b])
    return rule


def _tanh_pt(x):
    e = iv.exp(2 * x)
    return 1 - 2 / (e + 1)


def _cosh(x):
    a = (iv.exp(x.a) + iv.exp(-x.a)) / 2
    b = (iv.exp(x.b) + iv.exp(-x.b)) / 2
    hi = max(a.b, b.b)
    lo = _I(1).a if (x.a <= 0 <= x.b) else min(a.a, b.a)
    return iv.mpf([lo, hi])


def _sqrt(x):
    if x.a < 0:
        raise DomainError("sqrt of an interval reaching below 0")
    return iv.sqrt(x)


def _log(x):
    if x.a <= 0:
        raise DomainError("log of an interval reaching 0")
    return iv.log(x)


def _div(x, y):
    if y.a <= 0 <= y.b:
        raise DomainError("division by an interval containing 0")
    return x / y


def _pow(x, y):
    if y.a == y.b and y.a == int(y.a):
        return x ** int(y.a)
    if x.a < 0 or (x.a == 0 and not y.a > 0):
        raise DomainError("pow with a non-integer exponent of an interval reaching below 0")
    return x ** y          # mpmath.iv power, outward rounded


def _fmax(x, y):
    return iv.mpf([max(x.a, y.a), max(x.b, y.b)])


def _fmin(x, y):
    return iv.mpf([min(x.a, y.a), min(x.b, y.b)])


def _bool(true, false):
    if true:
        return _I(1)
    if false:
        return _I(0)
    return _I(0, 1)


def _if_else_zero(c, x):
    if c.a == 0 and c.b == 0:
        return _I(0)
    if c.a > 0 or c.b < 0:
        return x
    return iv.mpf([min(x.a, 0), max(x.b, 0)])


def _atan2(y, x):
    if x.a <= 0 and y.a <= 0 <= y.b:
        raise DomainError("atan2 on a box touching its branch cut (x <= 0, y = 0)")
    return iv.atan2(y, x)


def _sign(x):
    lo = -1 if x.a < 0 else (0 if x.a == 0 else 1)
    hi = 1 if x.b > 0 else (0 if x.b == 0 else -1)
    return _I(lo, hi)


IV_OPS = {
    ca.OP_ADD: lambda x, y: x + y, ca.OP_SUB: lambda x, y: x - y, ca.OP_MUL: lambda x, y: x * y,
    ca.OP_DIV: _div, ca.OP_NEG: lambda x: -x, ca.OP_SQ: lambda x: x ** 2, ca.OP_TWICE: lambda x: 2 * x,
    ca.OP_INV: lambda x: _div(_I(1), x), ca.OP_SQRT: _sqrt, ca.OP_EXP: iv.exp, ca.OP_LOG: _log,
    ca.OP_TANH: _mono(_tanh_pt), ca.OP_SINH: _mono(lambda t: (iv.exp(t) - iv.exp(-t)) / 2),
    ca.OP_COSH: _cosh, ca.OP_SIN: iv.sin, ca.OP_COS: iv.cos, ca.OP_FABS: abs,
    ca.OP_POW: _pow, ca.OP_CONSTPOW: _pow, ca.OP_FMAX: _fmax, ca.OP_FMIN: _fmin, ca.OP_SIGN: _sign,
    ca.OP_LT: lambda x, y: _bool(x.b < y.a, x.a >= y.b), ca.OP_LE: lambda x, y: _bool(x.b <= y.a, x.a > y.b),
    ca.OP_EQ: lambda x, y: _bool(x.a == x.b == y.a == y.b, x.b < y.a or y.b < x.a),
    ca.OP_NE: lambda x, y: _bool(x.b < y.a or y.b < x.a, x.a == x.b == y.a == y.b),
    ca.OP_NOT: lambda x: _bool(x.a == 0 and x.b == 0, x.a > 0 or x.b < 0),
    ca.OP_AND: lambda x, y: _bool((x.a > 0 or x.b < 0) and (y.a > 0 or y.b < 0),
                                  (x.a == x.b == 0) or (y.a == y.b == 0)),
    ca.OP_OR: lambda x, y: _bool((x.a > 0 or x.b < 0) or (y.a > 0 or y.b < 0),
                                 (x.a == x.b == 0) and (y.a == y.b == 0)),
    ca.OP_IF_ELSE_ZERO: _if_else_zero, ca.OP_ASSIGN: lambda x: x,
    ca.OP_ATAN2: lambda y, x: _atan2(y, x),
}


def _mp_bool(v):
    return mp.mpf(1) if v else mp.mpf(0)


MP_OPS = {
    ca.OP_ADD: lambda x, y: x + y, ca.OP_SUB: lambda x, y: x - y, ca.OP_MUL: lambda x, y: x * y,
    ca.OP_DIV: lambda x, y: x / y, ca.OP_NEG: lambda x: -x, ca.OP_SQ: lambda x: x * x,
    ca.OP_TWICE: lambda x: 2 * x, ca.OP_INV: lambda x: 1 / x, ca.OP_SQRT: mp.sqrt, ca.OP_EXP: mp.exp,
    ca.OP_LOG: mp.log, ca.OP_TANH: mp.tanh, ca.OP_SINH: mp.sinh, ca.OP_COSH: mp.cosh, ca.OP_SIN: mp.sin,
    ca.OP_COS: mp.cos, ca.OP_FABS: abs, ca.OP_POW: lambda x, y: x ** y, ca.OP_CONSTPOW: lambda x, y: x ** y,
    ca.OP_FMAX: max, ca.OP_FMIN: min, ca.OP_SIGN: mp.sign,
    ca.OP_LT: lambda x, y: _mp_bool(x < y), ca.OP_LE: lambda x, y: _mp_bool(x <= y),
    ca.OP_EQ: lambda x, y: _mp_bool(x == y), ca.OP_NE: lambda x, y: _mp_bool(x != y),
    ca.OP_NOT: lambda x: _mp_bool(x == 0), ca.OP_AND: lambda x, y: _mp_bool(x != 0 and y != 0),
    ca.OP_OR: lambda x, y: _mp_bool(x != 0 or y != 0),
    ca.OP_IF_ELSE_ZERO: lambda c, x: x if c != 0 else mp.mpf(0), ca.OP_ASSIGN: lambda x: x,
    ca.OP_ATAN2: mp.atan2,
}


class Program:
    """The instruction list of a CasADi SX Function, runnable on intervals or mp numbers."""

    def __init__(self, f: ca.Function):
        self.name = f.name()
        self.sz_w = f.sz_w()
        self.n_out = [f.nnz_out(i) for i in range(f.n_out())]
        self.code = []
        for k in range(f.n_instructions()):
            op = f.instruction_id(k)
            ins, outs = list(f.instruction_input(k)), list(f.instruction_output(k))
            if op == ca.OP_CONST:
                self.code.append((op, outs[0], (), float(f.instruction_constant(k))))
            elif op in (ca.OP_INPUT, ca.OP_OUTPUT):
                self.code.append((op, outs, ins, None))
            elif op in IV_OPS:
                self.code.append((op, outs[0], tuple(ins[:_arity(op)]), None))
            else:
                raise UnsupportedOp(f"{self.name}: opcode {_OPNAME.get(op, op)} has no interval rule; "
                                    "add one to tpv_sym/verify/interval.py (IV_OPS and MP_OPS)")

    def _run(self, inputs, ops, const):
        w = [None] * self.sz_w
        out = [[None] * n for n in self.n_out]
        for op, o, i, c in self.code:
            if op == ca.OP_CONST:
                w[o] = const(c)
            elif op == ca.OP_INPUT:
                w[o[0]] = inputs[i[0]][i[1]]
            elif op == ca.OP_OUTPUT:
                out[o[0]][o[1]] = w[i[0]]
            else:
                w[o] = ops[op](*[w[j] for j in i])
        zero = const(0.0)
        return [[zero if v is None else v for v in col] for col in out]

    def interval(self, inputs):
        """inputs: one list of iv.mpf per Function input (dense); returns one list per output."""
        old, iv.prec = iv.prec, IV_PREC
        try:
            return self._run(inputs, IV_OPS, lambda c: iv.mpf(c))
        finally:
            iv.prec = old

    def mp(self, inputs, prec=MP_PREC, prep=None):
        """inputs: float columns, converted exactly; ``prep`` may then adjust the mp columns
        (e.g. project a quaternion onto the unit sphere at full precision)."""
        with mp.workprec(prec):
            cols = [[mp.mpf(float(v)) for v in col] for col in inputs]
            return self._run(prep(cols) if prep else cols, MP_OPS, mp.mpf)


def _arity(op):
    return 2 if op in (ca.OP_ADD, ca.OP_SUB, ca.OP_MUL, ca.OP_DIV, ca.OP_POW, ca.OP_CONSTPOW, ca.OP_FMAX,
                       ca.OP_FMIN, ca.OP_LT, ca.OP_LE, ca.OP_EQ, ca.OP_NE, ca.OP_AND, ca.OP_OR,
                       ca.OP_IF_ELSE_ZERO, ca.OP_ATAN2) else 1


# ---- identities ----------------------------------------------------------------------
def symbolic_zero(expr) -> bool:
    """CasADi decides expr == 0: ``simplify`` of the SX after densifying, then ``is_zero``.
    False means "not decided", not "nonzero"."""
    try:
        return bool(ca.simplify(ca.densify(ca.SX(expr))).is_zero())
    except Exception:  # noqa: BLE001 - simplification is best effort
        return False


def mp_residual(inputs, values, lhs, rhs, points, prec=MP_PREC, prep=None):
    """max |lhs - rhs| / max(1, |lhs|, |rhs|) at the given sample points, evaluated on the
    instruction list with ``prec``-bit mpmath numbers (the inputs are the exact floats)."""
    f = ca.Function("mp_identity", inputs, [ca.densify(ca.vec(lhs)), ca.densify(ca.vec(rhs))])
    prog = Program(f)
    worst = mp.mpf(0)
    with mp.workprec(prec):
        for k in points:
            cols = [np.asarray(v[k]).ravel().tolist() for v in values]
            a, b = prog.mp(cols, prec, prep)
            for x, y in zip(a, b):
                r = abs(x - y) / max(mp.mpf(1), abs(x), abs(y))
                worst = max(worst, r)
    return float(worst)


# ---- branch and bound ----------------------------------------------------------------
@dataclass
class Certificate:
    status: str                      # "proved" | "counterexample" | "undecided"
    box: dict                        # variable -> [lo, hi]
    tol: float
    depth: int = 0                   # deepest bisection level reached
    boxes: int = 0                   # boxes evaluated
    worst_bound: float = -math.inf   # max over the proved leaves of the upper bound of g
    seconds: float = 0.0
    excluded: list = field(default_factory=list)
    point: dict | None = None        # counterexample, or the box left undecided
    value: float | None = None       # g at the counterexample (float re-check)
    reason: str = ""

    def to_dict(self):
        return asdict(self)

    def summary(self) -> str:
        box = ", ".join(f"{k} in [{lo:.6g}, {hi:.6g}]" for k, (lo, hi) in self.box.items())
        ex = f"; excluded {self._ex()}" if self.excluded else ""
        if self.status == "proved":
            return (f"proved on {box}{ex} (depth {self.depth}, {self.boxes} boxes, worst upper bound "
                    f"{self.worst_bound:.3g} <= tol {self.tol:g})")
        if self.status == "counterexample":
            pt = ", ".join(f"{k} = {v:.17g}" for k, v in self.point.items())
            return f"counterexample at {pt}: g = {self.value:.6g} > tol {self.tol:g} (re-checked in floating point)"
        return f"undecided on {box}{ex}: {self.reason}"

    def _ex(self):
        return "; ".join("{" + ", ".join(f"{k} in [{lo:.3g}, {hi:.3g}]" for k, (lo, hi) in zip(self.box, e)) + "}"
                         for e in self.excluded)


def prove(g, variables, box, *, tol=0.0, exclude=(), max_depth=40, budget=20.0, samples=4096,
          seed=0, names=None, max_boxes=20000) -> Certificate:
    """Decide ``g(x) <= tol`` for every x in ``box`` (list of (lo, hi), one per scalar symbol in
    ``variables``), outside the ``exclude`` boxes.  See the module docstring for the method."""
    t0 = time.process_time()
    x = ca.vertcat(*variables)
    g = ca.densify(ca.vec(ca.SX(g)))
    names = names or [str(v) for v in variables]
    box = [(float(lo), float(hi)) for lo, hi in box]
    exclude = [[(float(lo), float(hi)) for lo, hi in e] for e in exclude]
    cert = Certificate("undecided", dict(zip(names, [list(b) for b in box])), tol, excluded=exclude)
    f_num = ca.Function("g", [x], [g])
    prog_g = Program(ca.Function("g", [x], [g]))
    prog_gj = Program(ca.Function("gj", [x], [g, ca.densify(ca.jacobian(g, x))]))
    n, m = x.numel(), g.numel()
    width0 = [max(hi - lo, 1e-300) for lo, hi in box]

    def inside_excluded(b):
        return any(all(elo <= lo and hi <= ehi for (lo, hi), (elo, ehi) in zip(b, e)) for e in exclude)

    def pt_excluded(p):
        return any(all(elo < v < ehi for v, (elo, ehi) in zip(p, e)) for e in exclude)

    def counterexample(p):
        """p is a rigorous counterexample if the interval at the point exceeds tol; re-checked in float."""
        try:
            vals = prog_g.interval([[_I(v) for v in p]])[0]
        except DomainError:
            return None
        if any(v.a > tol for v in vals):
            fv = np.array(f_num(p)).ravel()
            if np.any(fv > tol):
                return float(np.max(fv))
        return None

    def found(p, val):
        cert.status, cert.point, cert.value = "counterexample", dict(zip(names, map(float, p))), val
        cert.seconds = time.process_time() - t0
        return cert

    # a quick floating-point search first: a false claim usually shows at random points
    rng = np.random.default_rng(seed)
    lo_, hi_ = np.array([b[0] for b in box]), np.array([b[1] for b in box])
    pts = lo_ + (hi_ - lo_) * rng.uniform(size=(samples, n))
    vals = np.array(f_num.map(samples)(pts.T)).reshape(m, samples) if samples else np.zeros((m, 0))
    for k in np.argsort(-np.max(vals, axis=0))[:16] if samples else ():
        if np.max(vals[:, k]) > tol and not pt_excluded(pts[k]):
            v = counterexample(pts[k])
            if v is not None:
                return found(pts[k], v)

    # best first: the box with the largest upper bound next (a false claim shows soonest; a true
    # one needs every box anyway)
    stack = [(-math.inf, 0, box, 0)]
    tick = 0
    while stack:
        interrupt.check()             # verify.run defers a signal to here (interrupt.guard)
        if time.process_time() - t0 > budget:
            cert.reason = f"time budget {budget:g} s spent after {cert.boxes} boxes (depth {cert.depth})"
            cert.point = dict(zip(names, [list(b) for b in stack[0][2]]))
            break
        if cert.boxes >= max_boxes:
            cert.reason = f"box limit {max_boxes} reached (depth {cert.depth})"
            cert.point = dict(zip(names, [list(b) for b in stack[0][2]]))
            break
        _, _, b, depth = heapq.heappop(stack)
        cert.depth = max(cert.depth, depth)
        if inside_excluded(b):
            continue
        cert.boxes += 1
        X = [iv.mpf([lo, hi]) for lo, hi in b]
        score = [(hi - lo) / w0 for (lo, hi), w0 in zip(b, width0)]
        mid = [(lo + hi) / 2 for lo, hi in b]
        try:
            G, Jx = prog_gj.interval([X])
        except DomainError:
            G = Jx = None
        if G is None:
            try:
                G = prog_g.interval([X])[0]
            except DomainError:
                G = None
        ub_j = [float(v.b) for v in G] if G is not None else [math.inf] * m
        Gm = None
        if max(ub_j) > tol:
            try:
                Gm = prog_g.interval([[_I(v) for v in mid]])[0]
            except DomainError:
                pass
        if Gm is not None and not pt_excluded(mid) and any(v.a > tol for v in Gm):
            fv = np.array(f_num(mid)).ravel()          # rigorous at the point; re-checked in float
            if np.any(fv > tol):
                return found(mid, float(np.max(fv)))
        if max(ub_j) > tol and Jx is not None and Gm is not None:
            try:   # mean-value form g(m) + J(X) (X - m), intersected with the natural one
                for j in range(m):
                    cen = Gm[j]
                    for i in range(n):
                        cen = cen + Jx[j + i * m] * (X[i] - _I(mid[i]))
                    ub_j[j] = min(ub_j[j], float(cen.b))
                jmax = int(np.argmax(ub_j))
                sc = [float(abs(Jx[jmax + i * m]).b) * (b[i][1] - b[i][0]) for i in range(n)]
                if all(math.isfinite(v) for v in sc) and max(sc) > 0:
                    score = sc
            except DomainError:
                pass
        ub = max(ub_j)
        if ub <= tol:
            cert.worst_bound = max(cert.worst_bound, ub)
            continue
        if depth >= max_depth:
            cert.reason = f"depth limit {max_depth} reached with upper bound {ub:.3g} > tol"
            cert.point = dict(zip(names, [list(bb) for bb in b]))
            break
        # bisect where the Jacobian says the enclosure is widest (|J_i| w_i), else the widest side
        i = max(range(n), key=lambda k: score[k] if b[k][1] > b[k][0] else -1.0)
        lo, hi = b[i]
        c = (lo + hi) / 2
        for part in ((c, hi), (lo, c)):
            nb = list(b)
            nb[i] = part
            tick += 1
            heapq.heappush(stack, (-ub, tick, nb, depth + 1))
    else:
        cert.status = "proved"
    cert.seconds = time.process_time() - t0
    return cert
