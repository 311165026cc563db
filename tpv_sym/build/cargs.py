"""Values crossing into compiled C, each checked against its C type before the call.

ctypes converts a Python int to ``c_int`` or ``c_long`` modulo 2**32 or 2**64 without
a word, while Python sizes the buffers with the true value: a count that does not fit
its C type gives a heap overflow or a run different from the one requested.  Every
ctypes call site of the package passes its arguments through ``c_args`` (with the
names the caller knows them by), so a value out of range is a ParameterError naming
it, raised before anything is computed.
"""
from __future__ import annotations

import ctypes
import math
import numbers

from ..errors import ParameterError

__all__ = ["c_args", "c_value", "int_range"]

_INTEGER_TYPES = (ctypes.c_byte, ctypes.c_short, ctypes.c_int, ctypes.c_long, ctypes.c_longlong,
                  ctypes.c_ubyte, ctypes.c_ushort, ctypes.c_uint, ctypes.c_ulong, ctypes.c_ulonglong)
_C_NAMES = {ctypes.c_int: "int", ctypes.c_long: "long", ctypes.c_uint: "unsigned int",
            ctypes.c_ulong: "unsigned long", ctypes.c_longlong: "long long", ctypes.c_short: "short"}


def int_range(ctype) -> tuple[int, int]:
    """(lowest, highest) value of the C integer type ``ctype`` on this platform."""
    bits = 8 * ctypes.sizeof(ctype)
    if ctype(-1).value < 0:
        return -(1 << (bits - 1)), (1 << (bits - 1)) - 1
    return 0, (1 << bits) - 1


def c_value(name: str, value, ctype, what: str = "the compiled code"):
    """``value`` converted for an argument of C type ``ctype``; ParameterError(name) when it
    does not fit (an integer out of range, a non-integer for an integer type, a number
    beyond the range of a double).  Pointers and other types pass unchanged."""
    if ctype in _INTEGER_TYPES:
        if isinstance(value, bool) or not isinstance(value, numbers.Integral):
            raise ParameterError(name, f"must be an integer for the C {_C_NAMES.get(ctype, ctype.__name__)} "
                                       f"of {what}, got {value!r}")
        lo, hi = int_range(ctype)
        if not lo <= int(value) <= hi:
            raise ParameterError(name, f"{int(value)} does not fit the C {_C_NAMES.get(ctype, ctype.__name__)} "
                                       f"of {what} (range {lo}..{hi})")
        return int(value)
    if ctype in (ctypes.c_double, ctypes.c_float):
        try:
            v = float(value)
        except (TypeError, ValueError, OverflowError):
            raise ParameterError(name, f"must be a number representable as a C double, got {value!r}") from None
        if ctype is ctypes.c_float and math.isfinite(v) and abs(v) > 3.4028234663852886e38:
            raise ParameterError(name, f"{v} does not fit the C float of {what}")
        return v
    return value


def c_args(argtypes, named: list[tuple[str, object]], what: str = "the compiled code") -> tuple:
    """The arguments ``named`` ((name, value), in order) of a ctypes function whose
    ``argtypes`` are given, each checked and converted by c_value; extra trailing argtypes
    (the stop flag interrupt.run_driver appends) are left to the caller."""
    types = list(argtypes)
    if len(named) > len(types):
        raise TypeError(f"{what} takes {len(types)} arguments, got {len(named)}")
    return tuple(c_value(n, v, t, what) for (n, v), t in zip(named, types))
