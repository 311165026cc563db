"""One generated C entry point as a ctypes function, built once per process into the cache.

The ctypes bindings of the Controller (tpv_sampled_step) and of its recovery supervisor
(tpv_supervisor_step) load their generated C the same way: through the one build path
(build.compiled.build), exporting only the entry point, with a failed build reported as the
``backend`` parameter a user can change.
"""
from __future__ import annotations

import ctypes

from ..build.compiled import CFLAGS, BuildError, build
from ..errors import ParameterError

__all__ = ["HIDDEN", "c_entry"]

# The libraries export only their entry points (the generated CASADI_SYMBOL_EXPORT functions): the
# generated code's helpers (casadi_sq, ...) are then called directly and inlined rather than through
# the PLT of a -fPIC -shared build, about 190 ns less per step (benchmarks/controller_step.py).
HIDDEN = ["-fvisibility=hidden"]
_LOADED: dict = {}


def c_entry(name: str, write, entry: str, argtypes, defines=()):
    """The ctypes function ``entry`` of the library ``name`` whose source ``write(folder)`` writes
    (a Path), compiled once into the cache with ``defines`` added; returns int."""
    if name not in _LOADED:
        try:
            dll, _ = build(name, lambda folder: write(folder).read_text(),
                           CFLAGS + ["-std=c99"] + HIDDEN + ["-DGCC_HASCLASSVISIBILITY", *defines], entry=entry)
        except BuildError as e:
            raise ParameterError("backend", f"backend='c' is unavailable: {e}; use backend='casadi'") from None
        fn = getattr(dll, entry)
        fn.argtypes = list(argtypes)
        fn.restype = ctypes.c_int
        _LOADED[name] = (dll, fn)       # the dll is kept alive with its function
    return _LOADED[name][1]
