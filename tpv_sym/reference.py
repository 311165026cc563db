"""The desired path p_d(t) and its derivatives (Sec. 3, (12), (29)).

The controller needs ref = [p_d, v_d, v_d', v_d''] (layout.REF).  Only p_d is
written by hand; v_d, v_d', v_d'' (and v_d''' for the exact omega_d' of the
analysis) are obtained by exact differentiation with CasADi, so a user's path
needs no hand-written derivatives.

A user reference is a CasADi expression of time:

    >>> import casadi as ca
    >>> from tpv_sym.reference import Reference
    >>> ref = Reference.from_callable(lambda t: ca.vertcat(ca.sin(t), 0, -t), "line")
    >>> ref.function(0.0)          # DM 12x1: p_d, v_d, a_d, j_d
    DM([0, 0, -0, 1, 0, -1, -0, 0, 0, -1, 0, 0])

or ``Reference(expr, t)`` for an expression ``expr`` (3x1) of an SX symbol ``t``.
"""
from __future__ import annotations

from functools import lru_cache

import casadi as ca
import numpy as np

from .layout import NREF


def _time_derivatives(expr, t, n):
    """[expr, d/dt expr, ..., d^n/dt^n expr], exact (forward AD on a scalar t)."""
    out = [expr]
    for _ in range(n):
        out.append(ca.jacobian(out[-1], t))
    return out


class Reference:
    """A desired path p_d(t) with exact derivatives.

    Attributes
    ----------
    function : casadi.Function ``reference(t) -> ref[12]`` = [p_d, v_d, v_d', v_d''].
    snap : casadi.Function ``reference_snap(t) -> v_d'''[3]`` (the 4th derivative
        of p_d), used only to differentiate omega_d along the closed loop.
    """

    def __init__(self, expr, t, name="reference"):
        if not isinstance(t, ca.SX) or not t.is_symbolic() or t.numel() != 1:
            raise ValueError("Reference: t must be a scalar casadi.SX symbol")
        expr = ca.SX(expr)
        if expr.shape != (3, 1):
            raise ValueError(f"Reference {name!r}: p_d(t) must be a 3x1 expression, got shape {expr.shape}")
        self.name = name
        p, v, a, j, s = _time_derivatives(expr, t, 4)
        ref = ca.densify(ca.vertcat(p, v, a, j))   # dense: a C caller reads all 12 entries
        assert ref.numel() == NREF
        self.t = t
        self.expr = ref
        s = ca.densify(s)
        self.function = ca.Function("reference", [t], [ref], ["t"], ["ref"])
        self.snap = ca.Function("reference_snap", [t], [s], ["t"], ["snap"])
        self._sup = {}

    @classmethod
    def from_callable(cls, p_d, name="reference"):
        """Build from ``p_d(t)``, a Python function of a CasADi scalar returning 3 entries."""
        t = ca.SX.sym("t")
        expr = p_d(t)
        if isinstance(expr, (list, tuple)):
            expr = ca.vertcat(*expr)
        return cls(expr, t, name)

    def evaluate(self, times) -> np.ndarray:
        """ref at each time, shape (len(times), 12)."""
        times = np.atleast_1d(np.asarray(times, dtype=float))
        return np.asarray(self.function.map(times.size)(times.reshape(1, -1))).T

    def sup_acceleration(self, t_final, dt=1e-2) -> float:
        """max ||v_d'(t)|| on a grid of [0, t_final] (Assumption 2 check)."""
        key = ("sup_acceleration", float(t_final), float(dt))
        if key not in self._sup:        # memoized: batch runs check the same horizon every time
            times = np.linspace(0.0, t_final, max(int(np.ceil(t_final / dt)) + 1, 2))
            self._sup[key] = float(np.max(np.linalg.norm(self.evaluate(times)[:, 6:9], axis=1)))
        return self._sup[key]


@lru_cache(maxsize=None)
def helix() -> Reference:
    """Section 5: p_d(t) = (2 sin(t/pi), 2 cos(t/pi), 0.1 t) [m]."""
    return Reference.from_callable(
        lambda t: ca.vertcat(2 * ca.sin(t / ca.pi), 2 * ca.cos(t / ca.pi), 0.1 * t), "helix")
