"""What one call of a compiled driver (native.py, sampled.py) returns, by name."""
from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

__all__ = ["DriverRun"]


class DriverRun(NamedTuple):
    """One driver call: its return code (0, a failure-table code, or a negative CVODES flag),
    the recorded states Z and signal rows S, the counters, and the interrupt (or None)."""

    code: int
    Z: np.ndarray
    S: np.ndarray
    stats: dict
    interrupted: BaseException | None = None
    t_sat: float = math.inf        # native: how soon F would reach its box from the last state
    t_fail: float | None = None    # sampled: the sample time at which the run stopped
    offsets: dict | None = None    # sampled: (offset, size) of each block of S
