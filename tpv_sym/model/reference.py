"""The desired path p_d(t) and its derivatives (Sec. 3, (12), (29)).

The controller needs ref = [p_d, v_d, v_d', v_d'', psi_d, psi_d', psi_d'']
(layout.REF).  Only p_d (and optionally the heading psi_d of the yaw extension,
extraction.py; default psi_d = 0) is written by hand; v_d, v_d', v_d'' (and
v_d''' for the exact omega_d' of the analysis) and psi_d', psi_d'' (and
psi_d''') are obtained by exact differentiation with CasADi, so a user's path
needs no hand-written derivatives.

A user reference is a CasADi expression of time:

    >>> import casadi as ca
    >>> from tpv_sym.model.reference import Reference
    >>> ref = Reference.from_callable(lambda t: ca.vertcat(ca.sin(t), 0, -t), "line")
    >>> ref.function(0.0)          # DM 15x1: p_d, v_d, a_d, j_d, psi_d, psi_d', psi_d''
    DM([0, 0, -0, 1, 0, -1, -0, 0, 0, -1, 0, 0, 0, 0, 0])

or ``Reference(expr, t)`` for an expression ``expr`` (3x1) of an SX symbol ``t``.
A heading reference (it acts only with par yaw_tracking = 1) is given the same way:

    >>> turning = ref.with_yaw(lambda t: 0.2 * t)       # psi_d(t) = 0.2 t rad
    >>> turning.evaluate(1.0)[0, 12:].tolist()
    [0.2, 0.2, 0.0]
"""
from __future__ import annotations

from functools import lru_cache

import casadi as ca
import numpy as np

from ..layout import NREF, REF
from .timegrid import evaluate, sup_norm

__all__ = ["Reference", "helix"]


def _time_derivatives(expr, t, n):
    """[expr, d/dt expr, ..., d^n/dt^n expr], exact (forward AD on a scalar t)."""
    out = [expr]
    for _ in range(n):
        out.append(ca.jacobian(out[-1], t))
    return out


class Reference:
    """A desired path p_d(t), optionally with a heading psi_d(t), with exact derivatives.

    Attributes
    ----------
    function : casadi.Function ``reference(t) -> ref[15]`` = [p_d, v_d, v_d', v_d'',
        psi_d, psi_d', psi_d''] (layout.REF).
    snap : casadi.Function ``reference_snap(t) -> v_d'''[3]`` (the 4th derivative
        of p_d), used only to differentiate omega_d along the closed loop.
    ref_dot : casadi.Function ``reference_dot(t) -> d/dt ref[15]``, exact (it holds
        the snap and psi_d'''), for the same analysis.
    p_expr, psi_expr : p_d(t) and psi_d(t) as SX expressions of ``t`` (psi_d = 0 unless given).
    """

    def __init__(self, expr, t, name="reference", psi_d=None):
        if not isinstance(t, ca.SX) or not t.is_symbolic() or t.numel() != 1:
            raise ValueError("Reference: t must be a scalar casadi.SX symbol")
        expr = ca.SX(expr)
        if expr.shape != (3, 1):
            raise ValueError(f"Reference {name!r}: p_d(t) must be a 3x1 expression, got shape {expr.shape}")
        psi_d = ca.SX(0 if psi_d is None else psi_d)
        if psi_d.shape != (1, 1):
            raise ValueError(f"Reference {name!r}: psi_d(t) must be a scalar expression, got shape {psi_d.shape}")
        self.name = name
        p, v, a, j, s = _time_derivatives(expr, t, 4)
        psi, psi1, psi2, psi3 = _time_derivatives(psi_d, t, 3)
        ref = ca.densify(ca.vertcat(p, v, a, j, psi, psi1, psi2))   # dense: a C caller reads all 15 entries
        assert ref.numel() == NREF
        self.t = t
        self.p_expr, self.psi_expr = expr, psi_d
        self.expr = ref
        s = ca.densify(s)
        self.function = ca.Function("reference", [t], [ref], ["t"], ["ref"])
        self.snap = ca.Function("reference_snap", [t], [s], ["t"], ["snap"])
        self.ref_dot = ca.Function("reference_dot", [t], [ca.densify(ca.vertcat(v, a, j, s, psi1, psi2, psi3))],
                                   ["t"], ["ref_dot"])
        self._sup = {}

    @classmethod
    def from_callable(cls, p_d, name="reference", psi_d=None):
        """Build from ``p_d(t)``, a Python function of a CasADi scalar returning 3 entries,
        and optionally ``psi_d(t)`` [rad], the heading of the yaw extension."""
        t = ca.SX.sym("t")
        expr = p_d(t)
        if isinstance(expr, (list, tuple)):
            expr = ca.vertcat(*expr)
        return cls(expr, t, name, None if psi_d is None else psi_d(t))

    def with_yaw(self, psi_d, name=None) -> "Reference":
        """The same path with the heading reference ``psi_d(t)`` [rad] (a Python function of a
        CasADi scalar), derivatives exact by AD.  It acts only with par yaw_tracking = 1."""
        t = ca.SX.sym("t")
        return Reference(ca.substitute(self.p_expr, self.t, t), t, name or f"{self.name}, yaw", psi_d(t))

    def evaluate(self, times) -> np.ndarray:
        """ref at each time, shape (len(times), 15)."""
        return evaluate(self.function, times)

    def sup_acceleration(self, t_final, dt=1e-2) -> float:
        """max ||v_d'(t)|| on a grid of [0, t_final] (Assumption 2 check)."""
        return sup_norm(self._sup, self.function, REF.slice("a_d"), t_final, dt)


@lru_cache(maxsize=None)
def helix(yaw_rate: float = 0.0) -> Reference:
    """Section 5: p_d(t) = (2 sin(t/pi), 2 cos(t/pi), 0.1 t) [m], psi_d = 0.

    ``yaw_rate`` != 0 adds the heading ramp psi_d(t) = yaw_rate t [rad] (the yaw
    extension; it acts only with par yaw_tracking = 1)."""
    h = Reference.from_callable(
        lambda t: ca.vertcat(2 * ca.sin(t / ca.pi), 2 * ca.cos(t / ca.pi), 0.1 * t), "helix")
    if yaw_rate == 0:
        return h
    return h.with_yaw(lambda t: yaw_rate * t, f"helix, psi_d = {float(yaw_rate):g} t")
