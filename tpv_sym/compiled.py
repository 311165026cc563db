"""Compiled closed-loop right-hand side for CVODES, cached across processes.

The CasADi SX virtual machine evaluates the closed loop in ~5 us; the same
expressions compiled by gcc -O2 take ~1 us, and so does their Jacobian.  This
module generates C for the integrator's DAE function and its state Jacobian,
compiles it once into a shared library in a cache directory and loads it with
``casadi.external``.

Cache: ``$TPV_SYM_CACHE`` or ``~/.cache/tpv_sym``.  The file name is the SHA-256
of the generated C source together with the compiler command, flags, CasADi
version and platform, so any change of the expressions (reference, disturbance,
laws) or of the build gives a new key: a stale library is never loaded.  The
library is written to a temporary name and renamed into place, so concurrent
processes (batch workers) never see a half-written file.
"""
from __future__ import annotations

import hashlib
import os
import platform
import shutil
import subprocess
import tempfile
import time
from pathlib import Path

import casadi as ca

CC = os.environ.get("CC", "gcc")
CFLAGS = ["-O2", "-fPIC", "-shared"]


def cache_dir() -> Path:
    d = os.environ.get("TPV_SYM_CACHE")
    return Path(d) if d else Path.home() / ".cache" / "tpv_sym"


def compiler_available() -> bool:
    return shutil.which(CC) is not None


def _dae_function(dae: dict) -> tuple[ca.Function, ca.Function]:
    """The integrator oracle (t, x, z, p, u) -> (ode, alg, quad, zero) and its Jacobian.

    The Jacobian function 'jac_<name>' gives d ode/d x, the only block CVODES uses;
    the blocks for t and p are declared structurally zero instead of computed, which is
    valid for forward simulation only (no parametric sensitivities are ever asked of
    this oracle; it never leaves simulate.py)."""
    t, x, p, ode = dae["t"], dae["x"], dae["p"], dae["ode"]
    empty = ca.SX(0, 1)
    names_in = ["t", "x", "z", "p", "u"]
    f = ca.Function("tpv_dae", [t, x, empty, p, empty], [ode, empty, empty, empty],
                    names_in, ["ode", "alg", "quad", "zero"], {"cse": True})
    outs = [ca.SX.sym(f"out_{n}", f.sparsity_out(i)) for i, n in enumerate(f.name_out())]
    jac_blocks, jac_names = [], []
    for o, oname in enumerate(f.name_out()):
        for i, iname in enumerate(names_in):
            n_o, n_i = f.size1_out(o), f.size1_in(i)
            if oname == "ode" and iname == "x":
                jac_blocks.append(ca.jacobian(ode, x))
            else:
                jac_blocks.append(ca.SX(n_o, n_i))
            jac_names.append(f"jac_{oname}_{iname}")
    jac = ca.Function("jac_tpv_dae", [t, x, empty, p, empty] + outs, jac_blocks,
                      names_in + [f"out_{n}" for n in f.name_out()], jac_names, {"cse": True})
    return f, jac


def cached_library(c_file: Path, stem: str, flags=None) -> tuple[Path, str]:
    """Compile the C file into ``cache_dir()/<stem>_<key>.so`` unless it is there already.

    key = SHA-256 of the source, compiler, flags, CasADi version and platform; the library
    is written under a temporary name and renamed into place.  Returns (path, 'cached' |
    'built')."""
    flags = list(CFLAGS if flags is None else flags)
    source = Path(c_file).read_text()
    key = hashlib.sha256("\n".join([source, CC, " ".join(flags), ca.__version__, platform.platform(),
                                    platform.machine()]).encode()).hexdigest()[:24]
    lib = cache_dir() / f"{stem}_{key}.so"
    if lib.is_file():
        return lib, "cached"
    lib.parent.mkdir(parents=True, exist_ok=True)
    partial = lib.with_name(f"{lib.name}.{os.getpid()}.tmp")
    proc = subprocess.run([CC, *flags, "-o", str(partial), str(c_file), "-lm"], capture_output=True, text=True)
    if proc.returncode != 0:
        partial.unlink(missing_ok=True)
        raise RuntimeError(f"compiling {stem} failed: {proc.stderr[-500:]}")
    os.replace(partial, lib)
    return lib, "built"


def compiled_dae(dae: dict) -> tuple[ca.Function, dict]:
    """The DAE oracle as a compiled external Function, and what it cost: 'source' =
    'cached' or 'built', 'build_s' the time to generate, compile (if needed) and load."""
    t0 = time.perf_counter()
    f, jac = _dae_function(dae)
    with tempfile.TemporaryDirectory() as tmp:
        cg = ca.CodeGenerator("tpv_dae.c")
        cg.add(f)
        cg.add(jac)
        cg.generate(tmp + "/")
        lib, how = cached_library(Path(tmp, "tpv_dae.c"), "tpv_dae")
    ext = ca.external("tpv_dae", str(lib))
    return ext, {"source": how, "build_s": time.perf_counter() - t0, "library": str(lib)}
