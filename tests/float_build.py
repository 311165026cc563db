"""Helpers for the single-precision build generated/float/ (tpv-sym codegen --real float)."""
import ctypes
import shutil
import subprocess
from pathlib import Path

import numpy as np

from c_build import GEN, SOURCES, STRICT
from tpv_sym.layout import NTELEMETRY, NXC

GEN_FLOAT = GEN / "float"
FLOAT_FLAGS = [*STRICT, "-Wdouble-promotion", "-ffp-contract=off"]   # no FMA: host and MCU round alike
_P = ctypes.POINTER


def gcc_available() -> bool:
    return shutil.which("gcc") is not None


def compile_float_shared(out_dir: Path, opt="-O2") -> Path:
    lib = out_dir / "libtpv_float.so"
    subprocess.run(["gcc", *FLOAT_FLAGS, opt, "-fPIC", "-shared", "-o", str(lib),
                    *[str(GEN_FLOAT / s) for s in SOURCES], "-lm"], check=True, capture_output=True, text=True)
    return lib


def compile_double_shared(out_dir: Path, opt="-O2") -> Path:
    """The double build compiled the same way (no FMA contraction) for comparisons."""
    lib = out_dir / "libtpv_double.so"
    subprocess.run(["gcc", *STRICT, "-ffp-contract=off", opt, "-fPIC", "-shared", "-o", str(lib),
                    str(GEN / "tpv_sampled.c"), "-lm"], check=True, capture_output=True, text=True)
    return lib


class SampledStep:
    """tpv_sampled_step of one build through ctypes; inputs are copied, never changed."""

    def __init__(self, lib_path: Path, dtype):
        self.dtype = np.dtype(dtype)
        self.ct = ctypes.c_float if self.dtype == np.float32 else ctypes.c_double
        f = ctypes.CDLL(str(lib_path)).tpv_sampled_step
        f.restype = ctypes.c_int
        f.argtypes = [_P(self.ct)] * 4 + [self.ct] + [_P(self.ct)] * 3
        self._f = f

    def __call__(self, x, xc, ref, par, Ts):
        """-> (health, thrust, torque[3], xc_next[NXC], telemetry[NTELEMETRY]) as float64 arrays."""
        x, xc, ref, par = (np.array(a, self.dtype) for a in (x, xc, ref, par))
        thrust, torque, tel = np.zeros(1, self.dtype), np.zeros(3, self.dtype), np.zeros(NTELEMETRY, self.dtype)
        c = lambda a: a.ctypes.data_as(_P(self.ct))
        h = self._f(c(x), c(xc), c(ref), c(par), self.ct(Ts), c(thrust), c(torque), c(tel))
        assert xc.size == NXC
        return h, float(thrust[0]), torque.astype(float), xc.astype(float), tel.astype(float)


def relative_inputs(x, ref):
    """(x, ref) with p, v replaced by p - p_d, v - v_d and p_d = v_d = 0: the law depends on them
    only through these differences (bit for bit in double), and in float the differences keep
    their precision where absolute positions of metres would round to ~1e-6 m."""
    x, ref = np.array(x, float), np.array(ref, float)
    x[..., 0:6] -= ref[..., 0:6]
    ref[..., 0:6] = 0.0
    return x, ref
