"""Rigorous interval enclosures with double endpoints, computed with python-flint's arb.

An ``Interval`` [a, b] (a, b Python floats, possibly infinite) stands for the real numbers
between them.  Every operation returns an interval that contains the exact real result of
the operation applied to every point of its arguments:

* the result is first computed on the exact endpoints (doubles convert to arb exactly) with
  arb's ball arithmetic at ``PREC`` bits, whose error bounds are proven (FLINT/Arb);
* the ball's lower bound is rounded down, its upper bound up, to doubles (``_down``,
  ``_up``: ``float()`` then one step of ``math.nextafter`` when the double lands on the
  wrong side, decided by an exact arb comparison);
* the range of a function over an interval is taken at the endpoints where the function
  is monotone (exp, log, sqrt, tanh, sinh, atan2 at the corners of a box off its branch
  cut, powers at the corners), with the interior extremum added where there is one (cosh
  at 0, even integer powers at 0, sin and cos at k pi/2, located with arb's pi and the
  extremum included whenever its position is not decided).

Exactly representable results stay exact (arb returns a zero-radius ball), so 0 - 0 = [0, 0].
A non-finite endpoint makes the arithmetic result the whole line (never a wrong bound).
An argument outside an operation's domain raises DomainError.  Requires python-flint (the
``proof`` extra).
"""
from __future__ import annotations

import math

from flint import arb, ctx

from ..errors import DomainError

__all__ = ["PREC", "DomainError", "Interval", "point", "workprec"]

PREC = 100          # bits of arb's working precision; results are then rounded outward to doubles
INF = math.inf


class workprec:
    """Context manager: arb's precision at ``prec`` bits (flint's ``ctx.prec`` is global).  The
    outward rounding makes every precision rigorous; more bits only make enclosures tighter."""

    def __init__(self, prec=PREC):
        self.prec = prec

    def __enter__(self):
        self.old, ctx.prec = ctx.prec, self.prec

    def __exit__(self, *exc):
        ctx.prec = self.old


def _down(x: arb) -> float:
    """A double <= every point of the ball x (its lower bound rounded down)."""
    if not x.is_finite():
        return -INF
    lo = x.lower()
    f = float(lo)
    if f == INF or (math.isfinite(f) and arb(f) > lo):
        f = math.nextafter(f, -INF)
    return f


def _up(x: arb) -> float:
    """A double >= every point of the ball x (its upper bound rounded up)."""
    if not x.is_finite():
        return INF
    hi = x.upper()
    f = float(hi)
    if f == -INF or (math.isfinite(f) and arb(f) < hi):
        f = math.nextafter(f, INF)
    return f


def _hull(balls):
    return Interval(min(_down(v) for v in balls), max(_up(v) for v in balls))


def _finite(*xs):
    return all(math.isfinite(x.a) and math.isfinite(x.b) for x in xs)


ENTIRE = None     # set below


class Interval:
    """[a, b] with double endpoints; see the module docstring for what is guaranteed."""

    __slots__ = ("a", "b")

    def __init__(self, a, b=None):
        a = float(a)
        b = a if b is None else float(b)
        if math.isnan(a) or math.isnan(b):
            a, b = -INF, INF
        if a > b:
            raise ValueError(f"empty interval [{a}, {b}]")
        self.a, self.b = a, b

    def __repr__(self):
        return f"Interval({self.a!r}, {self.b!r})"

    def is_point(self):
        return self.a == self.b

    # ---- arithmetic (exact endpoints, arb, outward rounding) ---------------------------
    def __add__(self, o):
        o = _lift(o)
        if not _finite(self, o):
            return ENTIRE
        return Interval(_down(arb(self.a) + arb(o.a)), _up(arb(self.b) + arb(o.b)))

    __radd__ = __add__

    def __neg__(self):
        return Interval(-self.b, -self.a)

    def __sub__(self, o):
        return self + (-_lift(o))

    def __rsub__(self, o):
        return _lift(o) + (-self)

    def __mul__(self, o):
        o = _lift(o)
        if not _finite(self, o):
            return ENTIRE
        return _hull([arb(p) * arb(q) for p in (self.a, self.b) for q in (o.a, o.b)])

    __rmul__ = __mul__

    def __truediv__(self, o):
        o = _lift(o)
        if o.a <= 0 <= o.b:
            raise DomainError("division by an interval containing 0")
        if not _finite(self, o):
            return ENTIRE
        return _hull([arb(p) / arb(q) for p in (self.a, self.b) for q in (o.a, o.b)])

    def __rtruediv__(self, o):
        return _lift(o) / self

    def __abs__(self):
        if self.a >= 0:
            return self
        if self.b <= 0:
            return -self
        return Interval(0.0, max(-self.a, self.b))

    def __pow__(self, n):
        """Integer power n (int), exact endpoints; even powers reach 0 inside [a, b] when 0 is."""
        assert isinstance(n, int)
        if n == 0:
            return Interval(1.0)
        if n < 0:
            return Interval(1.0) / (self ** (-n))
        if not _finite(self):
            return ENTIRE
        r = _hull([arb(self.a) ** n, arb(self.b) ** n])
        if n % 2 == 0 and self.a < 0 < self.b:
            r = Interval(0.0, r.b)
        return r


ENTIRE = Interval(-INF, INF)


def _lift(x):
    return x if isinstance(x, Interval) else Interval(x)


def point(v) -> Interval:
    return Interval(v)


# ---- elementary functions -----------------------------------------------------------------
def _increasing(fn, x):
    if not _finite(x):
        raise DomainError("an elementary function of an unbounded interval")
    return Interval(_down(fn(arb(x.a))), _up(fn(arb(x.b))))


def exp(x):
    return _increasing(arb.exp, x)


def log(x):
    if x.a <= 0:
        raise DomainError("log of an interval reaching 0")
    return _increasing(arb.log, x)


def sqrt(x):
    if x.a < 0:
        raise DomainError("sqrt of an interval reaching below 0")
    return _increasing(arb.sqrt, x)


def tanh(x):
    a = -1.0 if x.a == -INF else _down(arb(x.a).tanh())
    b = 1.0 if x.b == INF else _up(arb(x.b).tanh())
    return Interval(max(a, -1.0), min(b, 1.0))


def sinh(x):
    return _increasing(arb.sinh, x)


def cosh(x):
    if not _finite(x):
        raise DomainError("cosh of an unbounded interval")
    r = _hull([arb(x.a).cosh(), arb(x.b).cosh()])
    if x.a <= 0 <= x.b:
        r = Interval(1.0, r.b)
    return Interval(max(r.a, 1.0), r.b)


def _contains_shift(x, phase):
    """Whether [a, b] may contain phase + 2 k pi for an integer k (True when undecided)."""
    two_pi = 2 * arb.pi()
    lo = (arb(x.a) - phase) / two_pi
    hi = (arb(x.b) - phase) / two_pi
    return math.floor(_up(hi)) >= math.ceil(_down(lo))


def _periodic(fn, x, at_max, at_min):
    if not _finite(x) or x.b - x.a >= 7.0:
        return Interval(-1.0, 1.0)
    r = _hull([fn(arb(x.a)), fn(arb(x.b))])
    lo, hi = r.a, r.b
    if _contains_shift(x, at_max):
        hi = 1.0
    if _contains_shift(x, at_min):
        lo = -1.0
    return Interval(max(lo, -1.0), min(hi, 1.0))


def sin(x):
    return _periodic(arb.sin, x, arb.pi() / 2, -arb.pi() / 2)


def cos(x):
    return _periodic(arb.cos, x, arb(0), arb.pi())


def atan2(y, x):
    """atan2 over a box off the branch cut (x <= 0, y = 0): continuous there, and the angle
    of a convex set not containing the origin is extremal at its corners."""
    if x.a <= 0 and y.a <= 0 <= y.b:
        raise DomainError("atan2 on a box touching its branch cut (x <= 0, y = 0)")
    if not _finite(x, y):
        raise DomainError("atan2 of an unbounded box")
    return _hull([arb.atan2(arb(p), arb(q)) for p in (y.a, y.b) for q in (x.a, x.b)])


def pow(x, y):
    """x ** y: an integer point exponent by exact powers, else exp(y log x) for x > 0 (monotone
    in each argument separately, so extremal at the corners); 0 ** y = 0 for y > 0."""
    if y.is_point() and y.a == int(y.a) and abs(y.a) < 2 ** 31:
        return x ** int(y.a)
    if x.a < 0 or (x.a == 0 and not y.a > 0):
        raise DomainError("pow with a non-integer exponent of an interval reaching below 0")
    if not _finite(x, y):
        raise DomainError("pow of an unbounded box")
    return _hull([arb(p) ** arb(q) if p > 0 else arb(0) for p in (x.a, x.b) for q in (y.a, y.b)])


def fmax(x, y):
    return Interval(max(x.a, y.a), max(x.b, y.b))


def fmin(x, y):
    return Interval(min(x.a, y.a), min(x.b, y.b))


def sign(x):
    lo = -1.0 if x.a < 0 else (0.0 if x.a == 0 else 1.0)
    hi = 1.0 if x.b > 0 else (0.0 if x.b == 0 else -1.0)
    return Interval(lo, hi)
