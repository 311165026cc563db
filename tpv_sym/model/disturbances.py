"""The disturbances b(t) (1a) and d(t) (1b); Section 5's by default.

A user disturbance is, like a reference, a CasADi expression of time:
``Disturbance(b_expr, d_expr, t)`` or ``Disturbance.from_callable(b, d)`` with
``b(t)``, ``d(t)`` Python functions of a CasADi scalar returning 3 entries.
"""
from __future__ import annotations

from functools import lru_cache

import casadi as ca
import numpy as np

from .timegrid import evaluate, sup_norm

__all__ = ["Disturbance", "section5"]


def _vec3(e, what):
    if isinstance(e, (list, tuple)):
        e = ca.vertcat(*e)
    e = ca.SX(e)
    if e.shape != (3, 1):
        raise ValueError(f"Disturbance: {what}(t) must be a 3x1 expression, got shape {e.shape}")
    return e


class Disturbance:
    """b(t) [m/s^2] of (1a) and d(t) [N m] of (1b) as ``function(t) -> dist[6] = [b, d]``."""

    def __init__(self, b, d, t, name="disturbance"):
        if not isinstance(t, ca.SX) or not t.is_symbolic() or t.numel() != 1:
            raise ValueError("Disturbance: t must be a scalar casadi.SX symbol")
        self.name = name
        self.t = t
        self.expr = ca.densify(ca.vertcat(_vec3(b, "b"), _vec3(d, "d")))
        self.function = ca.Function("disturbance", [t], [self.expr], ["t"], ["dist"])
        self._sup = {}

    @classmethod
    def from_callable(cls, b, d, name="disturbance"):
        t = ca.SX.sym("t")
        return cls(b(t), d(t), t, name)

    def evaluate(self, times) -> np.ndarray:
        """dist = [b, d] at each time, shape (len(times), 6)."""
        return evaluate(self.function, times)

    def sup_b(self, t_final, dt=1e-2) -> float:
        """max ||b(t)|| on a grid of [0, t_final] (Assumption 2 check)."""
        return sup_norm(self._sup, self.function, slice(0, 3), t_final, dt)


@lru_cache(maxsize=None)
def section5() -> Disturbance:
    """Section 5: b = (0.2 sin 0.2t, 0.1 cos 0.1t, 0.15 cos 0.01t),
    d = (0.1 sin 0.5t, 0.1 cos t, -0.15 cos 0.25t)."""
    return Disturbance.from_callable(
        lambda t: ca.vertcat(0.2 * ca.sin(0.2 * t), 0.1 * ca.cos(0.1 * t), 0.15 * ca.cos(0.01 * t)),
        lambda t: ca.vertcat(0.1 * ca.sin(0.5 * t), 0.1 * ca.cos(t), -0.15 * ca.cos(0.25 * t)),
        "section5")

