"""The one check of a number given by a user: finite, optionally bounded, named in the
error (ParameterError, exit code 2 in the CLI); and of a vector, a seed and an on/off switch."""
from __future__ import annotations

import math

import numpy as np

from .errors import ParameterError

__all__ = ["finite", "vector", "seed", "switch"]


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


def vector(name: str, value, n: int = 3, unit: str = "") -> np.ndarray:
    """``value`` as a float array of ``n`` finite numbers, else ParameterError naming ``name``."""
    try:
        a = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        a = None
    if a is None or a.shape != (n,) or not np.all(np.isfinite(a)) or isinstance(value, (str, bytes)):
        raise ParameterError(name, f"must be {n} finite numbers{f' ({unit})' if unit else ''}, got {value!r}"[:200])
    return a


def seed(name: str, value) -> int | None:
    """``value`` as a seed of NumPy's generators: None, or an integer in [0, 2^32)."""
    if value is None:
        return None
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)) or not 0 <= value < 2 ** 32:
        raise ParameterError(name, f"must be an integer in [0, 2^32) or None, got {value!r}")
    return int(value)


def switch(name: str, value) -> bool:
    """An on/off option: True or False (NumPy's too, or 0 / 1); anything else one ParameterError (a
    string or NaN would be truthy)."""
    if isinstance(value, (bool, np.bool_)) or (isinstance(value, (int, np.integer)) and value in (0, 1)):
        return bool(value)
    raise ParameterError(name, f"must be True or False, got {value!r}")
