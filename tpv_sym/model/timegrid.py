"""Functions of time on a grid: a CasADi ``Function`` of t evaluated at many times at once,
and the memoized sup of a norm over [0, t_final] that the Assumption 2 check uses
(``Reference.sup_acceleration``, ``Disturbance.sup_b``; params/assumptions.py)."""
from __future__ import annotations

import casadi as ca
import numpy as np

__all__ = ["evaluate", "sup_norm"]


def evaluate(function: ca.Function, times) -> np.ndarray:
    """``function(t)`` at each time, one row a time: shape (len(times), function's output size)."""
    times = np.atleast_1d(np.asarray(times, dtype=float))
    return np.asarray(function.map(times.size)(times.reshape(1, -1))).T


def sup_norm(memo: dict, function: ca.Function, rows: slice, t_final, dt=1e-2) -> float:
    """max ||function(t)[rows]|| on the grid of [0, t_final] with step at most ``dt``, kept in
    ``memo`` (batch runs check the same horizon every time).  A sampled sup: a lower estimate."""
    key = (rows.start, rows.stop, float(t_final), float(dt))
    if key not in memo:
        times = np.linspace(0.0, t_final, max(int(np.ceil(t_final / dt)) + 1, 2))
        memo[key] = float(np.max(np.linalg.norm(evaluate(function, times)[:, rows], axis=1)))
    return memo[key]
