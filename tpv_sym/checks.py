"""The one check of a number given by a user: finite, optionally bounded, named in the
error (ParameterError, exit code 2 in the CLI)."""
from __future__ import annotations

import math

import numpy as np

from .errors import ParameterError

__all__ = ["finite"]


def finite(name: str, value, *, gt: float | None = None, ge: float | None = None, unit: str = "") -> float:
    """``value`` as a float if it is a finite real number (Python or NumPy, not a bool) and,
    when given, > ``gt`` or >= ``ge``; else ParameterError(name, "must be a finite number > 0
    (unit), got ...")."""
    if isinstance(value, (np.floating, np.integer)) and not isinstance(value, np.bool_):
        value = float(value)
    ok = (not isinstance(value, bool) and isinstance(value, (int, float)) and math.isfinite(value)
          and (gt is None or value > gt) and (ge is None or value >= ge))
    if not ok:
        bound = f" > {gt:g}" if gt is not None else f" >= {ge:g}" if ge is not None else ""
        raise ParameterError(name, f"must be a finite number{bound}{f' ({unit})' if unit else ''}, got {value!r}")
    return float(value)
