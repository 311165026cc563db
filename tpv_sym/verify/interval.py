"""Interval arithmetic over CasADi's instruction list, branch-and-bound proofs, and
high-precision evaluation (the `interval` method of `tpv-sym verify`).

A claim ``g(x) <= tol`` (every component of an SX column ``g``) over a box of its
variables is decided by:

* **Evaluation** of the CasADi Function's instruction list (``f.instruction_id(k)``,
  ``instruction_input``, ``instruction_output``, ``instruction_constant``), one
  instruction at a time, on rigorous intervals (``enclosure.Interval``: double endpoints,
  every operation computed with python-flint's arb, whose error bounds are proven, and
  rounded outward, so each enclosure contains the exact real result of the instruction
  list on every point of the box; see enclosure.py for each function's rule).
  fmax/fmin/fabs/sign/comparisons/if_else are exact on endpoints.  An opcode not in
  ``IV_OPS`` is refused with ``UnsupportedOp`` (never guessed).  What is proved is the
  claim about the real-number function the instruction list denotes (CasADi's float
  constants taken exactly), not about its floating-point evaluation.
* **Enclosures**: the natural extension, intersected with the mean-value (centered) form
  ``g(m) + J(X) (X - m)``, ``J`` the Jacobian by CasADi AD, only on boxes where ``g`` is
  smooth: every jump op it depends on (sign, comparisons, logical ops, the condition of
  if_else: ``JUMP_OPS``) is constant on the box.  Across a jump the AD Jacobian is 0 and
  the centered form would not enclose ``g``; continuous kinks (fabs, fmax, fmin) are
  fine (their AD derivative's enclosure contains the one-sided derivatives).
* **Branch and bound**: a box is proved when every component's upper bound is
  <= tol; otherwise its midpoint is tested (a point whose interval lower bound
  exceeds tol is a rigorous counterexample; it is re-checked in floating point
  with the plain CasADi Function) and the box is bisected where the Jacobian says the
  enclosure is widest (else along its widest dimension relative to the initial box), down to ``max_depth`` levels or until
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
from mpmath import mp

from .. import interrupt
from ..checks import finite
from ..errors import DomainError, ParameterError, UnsupportedOp
from . import enclosure as E

__all__ = ["UnsupportedOp", "DomainError", "MP_PREC", "IV_OPS", "MP_OPS", "Program",
           "symbolic_zero", "mp_residual", "Certificate", "prove"]

MP_PREC = 113          # bits of the high-precision (mp) evaluation of identities


class Inconsistent(RuntimeError):
    """A box proved while a point of it violates the claim: a fault of the verifier, never a verdict."""


_OPNAME = {getattr(ca, k): k[3:] for k in dir(ca) if k.startswith("OP_")}


# ---- interval rules (enclosure.py) ---------------------------------------------------------
def _I(lo, hi=None):
    return E.Interval(lo, hi)


def _bool(true, false):
    if true:
        return _I(1.0)
    if false:
        return _I(0.0)
    return _I(0.0, 1.0)


def _if_else_zero(c, x):
    if c.a == 0 and c.b == 0:
        return _I(0.0)
    if c.a > 0 or c.b < 0:
        return x
    return _I(min(x.a, 0.0), max(x.b, 0.0))


IV_OPS = {
    ca.OP_ADD: lambda x, y: x + y, ca.OP_SUB: lambda x, y: x - y, ca.OP_MUL: lambda x, y: x * y,
    ca.OP_DIV: lambda x, y: x / y, ca.OP_NEG: lambda x: -x, ca.OP_SQ: lambda x: x ** 2,
    ca.OP_TWICE: lambda x: x + x, ca.OP_INV: lambda x: _I(1.0) / x, ca.OP_SQRT: E.sqrt, ca.OP_EXP: E.exp,
    ca.OP_LOG: E.log, ca.OP_TANH: E.tanh, ca.OP_SINH: E.sinh, ca.OP_COSH: E.cosh, ca.OP_SIN: E.sin,
    ca.OP_COS: E.cos, ca.OP_FABS: abs, ca.OP_POW: E.pow, ca.OP_CONSTPOW: E.pow, ca.OP_FMAX: E.fmax,
    ca.OP_FMIN: E.fmin, ca.OP_SIGN: E.sign,
    ca.OP_LT: lambda x, y: _bool(x.b < y.a, x.a >= y.b), ca.OP_LE: lambda x, y: _bool(x.b <= y.a, x.a > y.b),
    ca.OP_EQ: lambda x, y: _bool(x.a == x.b == y.a == y.b, x.b < y.a or y.b < x.a),
    ca.OP_NE: lambda x, y: _bool(x.b < y.a or y.b < x.a, x.a == x.b == y.a == y.b),
    ca.OP_NOT: lambda x: _bool(x.a == 0 and x.b == 0, x.a > 0 or x.b < 0),
    ca.OP_AND: lambda x, y: _bool((x.a > 0 or x.b < 0) and (y.a > 0 or y.b < 0),
                                  (x.a == x.b == 0) or (y.a == y.b == 0)),
    ca.OP_OR: lambda x, y: _bool((x.a > 0 or x.b < 0) or (y.a > 0 or y.b < 0),
                                 (x.a == x.b == 0) and (y.a == y.b == 0)),
    ca.OP_IF_ELSE_ZERO: _if_else_zero, ca.OP_ASSIGN: lambda x: x,
    ca.OP_ATAN2: E.atan2,
    # floor is monotone and exact on double endpoints (the heading wrap of the yaw extension)
    ca.OP_FLOOR: lambda x: _I(*(float(math.floor(v)) if math.isfinite(v) else v for v in (x.a, x.b))),
}

# Operations with jumps: the AD Jacobian is 0 across them, so the mean-value form is valid on a
# box only where each of them is decided (constant) on the box (Program.interval, ``smooth``).
JUMP_OPS = frozenset({ca.OP_SIGN, ca.OP_LT, ca.OP_LE, ca.OP_EQ, ca.OP_NE, ca.OP_NOT, ca.OP_AND, ca.OP_OR,
                      ca.OP_IF_ELSE_ZERO, ca.OP_FLOOR})


def _decided(op, args, out):
    """Whether a jump op is constant on the box: its condition excludes 0 or is exactly 0."""
    if op == ca.OP_IF_ELSE_ZERO:
        c = args[0]
        return c.a > 0 or c.b < 0 or (c.a == 0 and c.b == 0)
    return out.a == out.b


# ---- ball rules: a point evaluation at high precision (Program.ball) ------------------------------
def _b_bool(true, false):
    from flint import arb
    return arb(1) if true else arb(0) if false else arb(0.5, 0.5)


def _b_if_else_zero(c, x):
    from flint import arb
    if c > 0 or c < 0:
        return x
    if c.is_zero():
        return arb(0)
    return arb.union(x, arb(0))


def _ball_ops():
    from flint import arb
    return {
        ca.OP_ADD: lambda x, y: x + y, ca.OP_SUB: lambda x, y: x - y, ca.OP_MUL: lambda x, y: x * y,
        ca.OP_DIV: lambda x, y: x / y, ca.OP_NEG: lambda x: -x, ca.OP_SQ: lambda x: x * x,
        ca.OP_TWICE: lambda x: 2 * x, ca.OP_INV: lambda x: 1 / x, ca.OP_SQRT: arb.sqrt, ca.OP_EXP: arb.exp,
        ca.OP_LOG: arb.log, ca.OP_TANH: arb.tanh, ca.OP_SINH: arb.sinh, ca.OP_COSH: arb.cosh, ca.OP_SIN: arb.sin,
        ca.OP_COS: arb.cos, ca.OP_FABS: abs, ca.OP_POW: lambda x, y: x ** y, ca.OP_CONSTPOW: lambda x, y: x ** y,
        ca.OP_FMAX: arb.max, ca.OP_FMIN: arb.min, ca.OP_SIGN: arb.sgn,
        ca.OP_LT: lambda x, y: _b_bool(x < y, x >= y), ca.OP_LE: lambda x, y: _b_bool(x <= y, x > y),
        ca.OP_EQ: lambda x, y: _b_bool(x == y, x != y), ca.OP_NE: lambda x, y: _b_bool(x != y, x == y),
        ca.OP_NOT: lambda x: _b_bool(x.is_zero(), x > 0 or x < 0),
        ca.OP_AND: lambda x, y: _b_bool((x > 0 or x < 0) and (y > 0 or y < 0), x.is_zero() or y.is_zero()),
        ca.OP_OR: lambda x, y: _b_bool((x > 0 or x < 0) or (y > 0 or y < 0), x.is_zero() and y.is_zero()),
        ca.OP_IF_ELSE_ZERO: _b_if_else_zero, ca.OP_ASSIGN: lambda x: x, ca.OP_ATAN2: arb.atan2,
        ca.OP_FLOOR: lambda x: x.floor(),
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
    ca.OP_ATAN2: mp.atan2, ca.OP_FLOOR: mp.floor,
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
        self.feeds_first = self._feeds_first()

    def _run(self, inputs, ops, const, track=False):
        w = [None] * self.sz_w
        out = [[None] * n for n in self.n_out]
        smooth = True
        for k, (op, o, i, c) in enumerate(self.code):
            if op == ca.OP_CONST:
                w[o] = const(c)
            elif op == ca.OP_INPUT:
                w[o[0]] = inputs[i[0]][i[1]]
            elif op == ca.OP_OUTPUT:
                out[o[0]][o[1]] = w[i[0]]
            else:
                args = [w[j] for j in i]
                w[o] = ops[op](*args)
                if track and smooth and op in JUMP_OPS and k in self.feeds_first and not _decided(op, args, w[o]):
                    smooth = False
        zero = const(0.0)
        res = [[zero if v is None else v for v in col] for col in out]
        return (res, smooth) if track else res

    def _feeds_first(self):
        """Indices of the instructions the first output depends on (backward liveness; CasADi
        reuses work-vector slots, so a slot is live only until the instruction that writes it)."""
        live, marked = set(), set()
        for k in range(len(self.code) - 1, -1, -1):
            op, o, i, _ = self.code[k]
            if op == ca.OP_OUTPUT:
                if o[0] == 0:
                    live.add(i[0])
            elif op in (ca.OP_CONST, ca.OP_INPUT):
                live.discard(o if op == ca.OP_CONST else o[0])
            elif o in live:
                marked.add(k)
                live.discard(o)
                live.update(i)
        return marked

    def interval(self, inputs, smooth=False, prec=E.PREC):
        """inputs: one list of enclosure.Interval per Function input (dense); returns one list of
        Intervals per output (each containing the exact real results, enclosure.py).  With
        ``smooth``, returns (outputs, s): s is True when every jump op (JUMP_OPS) that the first
        output depends on is constant on the box, so that output is smooth there."""
        with E.workprec(prec):
            return self._run(inputs, IV_OPS, lambda c: E.Interval(c), track=smooth)

    def ball(self, inputs, prec=300):
        """inputs: float columns, taken exactly; returns arb balls (python-flint) at ``prec`` bits:
        a rigorous enclosure of the exact value at the point, without rounding to doubles between
        the instructions (a comparison arb cannot decide gives the ball [0, 1])."""
        from flint import arb
        with E.workprec(prec):
            cols = [[arb(float(v)) for v in col] for col in inputs]
            return self._run(cols, _ball_ops(), arb)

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
    instruction list with ``prec``-bit mpmath numbers (the inputs are the exact floats); inf
    where a side is not finite (a NaN would otherwise drop out of the max)."""
    f = ca.Function("mp_identity", inputs, [ca.densify(ca.vec(lhs)), ca.densify(ca.vec(rhs))])
    prog = Program(f)
    worst = mp.mpf(0)
    with mp.workprec(prec):
        for k in points:
            cols = [np.asarray(v[k]).ravel().tolist() for v in values]
            a, b = prog.mp(cols, prec, prep)
            for x, y in zip(a, b):
                if not (mp.isfinite(x) and mp.isfinite(y)):
                    return math.inf          # undefined at the point: never a rounding-level residual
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
    ``variables``), outside the ``exclude`` boxes.  See the module docstring for the method.  A
    non-finite ``tol`` or box, lo > hi, a box of another length or a ``budget`` not > 0 (inf: no
    limit) is a ParameterError: nothing is certified."""
    t0 = time.process_time()
    x = ca.vertcat(*variables)
    g = ca.densify(ca.vec(ca.SX(g)))
    names = names or [str(v) for v in variables]
    # a claim that cannot be decided as stated is refused, not certified: tol = inf "proved" any g,
    # lo > hi was a ValueError, a box of the wrong length a CasADi RuntimeError
    tol = finite("tol", tol)
    if isinstance(budget, bool) or not isinstance(budget, (int, float)) or not budget > 0:    # inf: no limit
        raise ParameterError("budget", f"must be > 0 CPU seconds, got {budget!r}")
    if len(box) != x.numel():
        raise ParameterError("box", f"has {len(box)} intervals for {x.numel()} variables")
    box = [(finite("box", lo), finite("box", hi)) for lo, hi in box]
    for lo, hi in box:
        if not lo <= hi:
            raise ParameterError("box", f"interval [{lo:g}, {hi:g}] has lo > hi")
    exclude = [[(float(lo), float(hi)) for lo, hi in e] for e in exclude]
    cert = Certificate("undecided", dict(zip(names, [list(b) for b in box])), tol, excluded=exclude)
    f_num = ca.Function("g", [x], [g])
    prog_g = Program(ca.Function("g", [x], [g]))
    prog_j = Program(ca.Function("j", [x], [ca.densify(ca.jacobian(g, x))]))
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
        X = [_I(lo, hi) for lo, hi in b]
        score = [(hi - lo) / w0 for (lo, hi), w0 in zip(b, width0)]
        mid = [(lo + hi) / 2 for lo, hi in b]
        try:
            G, smooth = prog_g.interval([X], smooth=True)
            G = G[0]
        except DomainError:
            G, smooth = None, False
        ub_j = [v.b for v in G] if G is not None else [math.inf] * m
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
        # The mean-value form g(m) + J(X) (X - m), intersected with the natural one, only where g is
        # smooth on X: every jump op g depends on is constant on X (the AD Jacobian is 0 across a jump).
        if max(ub_j) > tol and smooth and Gm is not None:
            try:
                Jx = prog_j.interval([X])[0]
                for j in range(m):
                    cen = Gm[j]
                    for i in range(n):
                        cen = cen + Jx[j + i * m] * (X[i] - _I(mid[i]))
                    ub_j[j] = min(ub_j[j], cen.b)
                jmax = int(np.argmax(ub_j))
                sc = [abs(Jx[jmax + i * m]).b * (b[i][1] - b[i][0]) for i in range(n)]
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
        if not lo < c < hi:          # a point (or the doubles run out): nothing left to bisect
            cert.reason = (f"undecided at a point: upper bound {ub:.3g} > tol and lower bound <= tol "
                           "(the margin is below the enclosure's rounding)")
            cert.point = dict(zip(names, [list(bb) for bb in b]))
            break
        for part in ((c, hi), (lo, c)):
            nb = list(b)
            nb[i] = part
            tick += 1
            heapq.heappush(stack, (-ub, tick, nb, depth + 1))
    else:
        if cert.boxes:
            cert.status = "proved"
        else:                        # every box excluded: nothing was shown
            cert.reason = "the exclude boxes cover the whole box: nothing left to prove"
    cert.seconds = time.process_time() - t0
    return cert
