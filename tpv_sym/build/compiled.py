"""The one build path for compiled code: generate C, compile, cache (checksummed), load.

``build()`` / ``build_file()`` (and ``cached_library``, ``load_library`` beneath them)
serve every compiled artefact: the native and sampled-data drivers, the Controller's
bindings, and the closed-loop right-hand side for CVODES (``compiled_dae``).  The CasADi
SX virtual machine evaluates the closed loop in ~5 us; the same expressions compiled by
gcc -O2 take ~1 us, and so does their Jacobian: ``compiled_dae`` generates C for the
integrator's DAE function and its state Jacobian, compiles it once into a shared library
in the cache directory and loads it with ``casadi.external``.

Cache: ``$TPV_SYM_CACHE`` or ``~/.cache/tpv_sym``.  The file name is the SHA-256
of the generated C source together with the compiler command, flags, CasADi
version and platform, so any change of the expressions (reference, disturbance,
laws) or of the build gives a new key: a stale library is never loaded.  The
library is written to a temporary name and renamed into place, so concurrent
processes (batch workers) never see a half-written file.

Trust: beside each library ``<name>.so.sha256`` records the SHA-256 of
the binary at build time; it is checked before every load, so a truncated or
corrupted file is never mapped (which could end the process with SIGBUS/SIGSEGV).
A mismatch, a missing checksum or a failed load rebuilds the library, with one
warning line.  When the library cannot be built or written (no compiler, a failing
compiler, an unwritable cache), the closed loop runs on the CasADi SX virtual
machine instead, again with one warning line: same expressions, slower.
"""
from __future__ import annotations

import _ctypes
import ctypes
import hashlib
import os
import platform
import re
import shutil
import stat
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import casadi as ca

from ..errors import BuildError
from ..files import atomic_path, atomic_write, sha256_file

__all__ = ["build", "build_file", "casadi_source", "BuildError", "CFLAGS", "compiler", "warn", "cache_dir", "compiler_available", "cached_library",
           "load_library", "compiled_dae", "inline_headers"]

CFLAGS = ["-O2", "-fPIC", "-shared"]


def compiler() -> str:
    """The C compiler: $CC (read at each call) or gcc."""
    return os.environ.get("CC") or "gcc"


_WARNED: set = set()


def warn(message: str) -> None:
    """One warning line on stderr (once per message and process)."""
    if message not in _WARNED:
        _WARNED.add(message)
        sys.stderr.write(f"tpv_sym: warning: {message}\n")
        sys.stderr.flush()


def cache_dir() -> Path:
    """$TPV_SYM_CACHE, else ~/.cache/tpv_sym; without a home directory (a container user
    without a passwd entry and no $HOME) a per-user folder in the temporary directory."""
    d = os.environ.get("TPV_SYM_CACHE")
    if d:
        return Path(d)
    try:
        return Path.home() / ".cache" / "tpv_sym"
    except (RuntimeError, KeyError):
        return private_dir(Path(tempfile.gettempdir()) / f"tpv_sym-cache-{os.getuid()}")


def private_dir(path: Path) -> Path:
    """``path`` as a folder only this user can use, created with mode 0700 if absent.  A
    name in a shared temporary folder is predictable: another user may have made it first
    and planted a library with a matching checksum in it.  So, as pip and matplotlib do
    with their cache folders, it is used only if it is a directory (not a link) owned by
    this user with no access for group or others; otherwise BuildError (the callers then
    run without the compiled code, with one warning line)."""
    try:
        os.mkdir(path, 0o700)
    except FileExistsError:
        pass
    except OSError as e:
        raise BuildError(f"the fallback compile cache {str(path)!r} cannot be created ({e.strerror}); "
                         "set TPV_SYM_CACHE to a private folder") from None
    st = os.lstat(path)
    if not stat.S_ISDIR(st.st_mode) or st.st_uid != os.getuid() or st.st_mode & 0o077:
        raise BuildError(f"the fallback compile cache {str(path)!r} is not a private folder of this user "
                         f"(owner uid {st.st_uid}, mode {stat.filemode(st.st_mode)}): not used; set "
                         "TPV_SYM_CACHE to a private folder")
    return path


def compiler_available() -> bool:
    return shutil.which(compiler()) is not None


def _dae_function(dae: dict) -> tuple[ca.Function, ca.Function]:
    """The integrator oracle (t, x, z, p, u) -> (ode, alg, quad, zero) and its Jacobian.

    The Jacobian function 'jac_<name>' gives d ode/d x, the only block CVODES uses;
    the blocks for t and p are declared structurally zero instead of computed, which is
    valid for forward simulation only (no parametric sensitivities are ever asked of
    this oracle; it never leaves sim/run.py)."""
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


def _checksum_file(lib: Path) -> Path:
    return lib.with_name(lib.name + ".sha256")


def _why_untrusted(lib: Path) -> str | None:
    """Why the cached ``lib`` must not be loaded (None: its checksum matches)."""
    try:
        recorded = _checksum_file(lib).read_text().split()[0]
    except (OSError, IndexError):
        return "has no recorded checksum"
    try:
        actual = sha256_file(lib)
    except OSError as e:
        return f"cannot be read ({e.strerror})"
    return None if actual == recorded else "does not match its recorded checksum (truncated or corrupted)"


def _build(c_file: Path, lib: Path, flags: list) -> None:
    """Compile into a temporary file beside ``lib``, record its checksum, rename it into place."""
    cc = compiler()
    try:
        lib.parent.mkdir(parents=True, exist_ok=True)
        with atomic_path(lib) as partial:
            try:
                proc = subprocess.run([cc, *flags, "-o", str(partial), str(c_file), "-lm"], capture_output=True,
                                      text=True)
            except OSError as e:
                raise BuildError(f"the C compiler {cc!r} cannot be run ({e.strerror})") from None
            if proc.returncode != 0:
                last = (proc.stderr.strip().splitlines() or [f"exit status {proc.returncode}"])[-1][:200]
                raise BuildError(f"the C compiler {cc!r} failed: {last}")
            atomic_write(_checksum_file(lib), sha256_file(partial) + "\n")
    except OSError as e:
        raise BuildError(f"the compile cache {str(lib.parent)!r} is not writable ({e.strerror}); "
                         "set TPV_SYM_CACHE to a writable folder") from None
    except ValueError as e:         # files.ParameterError: a link, device or FIFO at the library's name
        raise BuildError(f"the compile cache cannot hold {lib.name}: {e}") from None


def cached_library(c_file: Path, stem: str, flags=None, rebuild: bool = False) -> tuple[Path, str]:
    """Compile the C file into ``cache_dir()/<stem>_<key>.so`` unless a verified copy is there.

    key = SHA-256 of the source, compiler, flags, CasADi version and platform.  A cached
    file whose checksum does not match is rebuilt (one warning line).  Returns (path,
    'cached' | 'built'); raises BuildError if it cannot be built or written.  ``rebuild``
    builds even over a verified copy."""
    flags = list(CFLAGS if flags is None else flags)
    source = Path(c_file).read_text()
    key = hashlib.sha256("\n".join([source, compiler(), " ".join(flags), ca.__version__, platform.platform(),
                                    platform.machine()]).encode()).hexdigest()[:24]
    lib = cache_dir() / f"{stem}_{key}.so"
    if lib.is_file() and not rebuild:
        why = _why_untrusted(lib)
        if why is None:
            return lib, "cached"
        warn(f"cached library {lib} {why}; rebuilding it")
    _build(Path(c_file), lib, flags)
    return lib, "built"


def load_library(loader, c_file: Path, stem: str, flags=None, entry: str | None = None):
    """``loader(path)`` of the verified cached library (cached_library); if loading fails,
    or the handle lacks the attribute ``entry`` (a library that loads but is not the one
    built from this source), rebuild once (one warning line) and load again.  Returns
    (handle, 'cached' | 'built'); raises BuildError when no library can be built or loaded."""
    if entry is not None:
        plain = loader

        def loader(path):
            handle = plain(path)
            if not hasattr(handle, entry):
                if hasattr(handle, "_handle"):   # a ctypes CDLL: unmap it, or dlopen of the rebuilt
                    _ctypes.dlclose(handle._handle)   # file under the same name returns this handle again
                raise AttributeError(f"{path} has no entry point {entry}")
            return handle
    lib, how = cached_library(c_file, stem, flags)
    try:
        return loader(str(lib)), how
    except Exception as e:                      # casadi RuntimeError, ctypes OSError
        warn(f"loading {lib} failed ({type(e).__name__}); rebuilding it")
    lib, how = cached_library(c_file, stem, flags, rebuild=True)
    try:
        return loader(str(lib)), "built"
    except Exception as e:
        raise BuildError(f"the rebuilt library {lib} cannot be loaded either ({type(e).__name__})") from None


def build(stem: str, write, flags=None, loader=None, entry: str | None = None):
    """The one build path of every compiled artefact: generate -> compile -> checksummed
    cache -> load.  ``write(folder)`` writes what it needs into a fresh temporary folder and
    returns the text of the translation unit (compiled as ``<stem>.c``; the cache key is its
    text, the compiler, the flags, CasADi and the platform: cached_library); ``loader(path)``
    opens the library (default ctypes.CDLL), ``entry`` an attribute it must have
    (load_library).  Returns (handle, 'cached' | 'built'); raises BuildError."""
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        unit = folder / f"{stem}.c"
        text = write(folder)
        unit.write_text(text)
        return load_library(ctypes.CDLL if loader is None else loader, unit, stem, flags, entry)


def build_file(stem: str, write, flags=None) -> Path:
    """As build(), for an artefact shipped rather than loaded (an FMU's binary): the verified
    cached library's path."""
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        unit = folder / f"{stem}.c"
        unit.write_text(write(folder))
        return cached_library(unit, stem, flags)[0]


def casadi_source(folder: Path, name: str, functions, header: bool = False) -> str:
    """CasADi's C for ``functions`` written into folder as <name>.c (and .h); returns the .c text."""
    cg = ca.CodeGenerator(f"{name}.c", {"with_header": True} if header else {})
    for f in functions:
        cg.add(f)
    cg.generate(str(folder) + "/")
    return (Path(folder) / f"{name}.c").read_text()


def compiled_dae(dae: dict) -> tuple[ca.Function, dict]:
    """The DAE oracle as a compiled external Function, and what it cost: 'source' =
    'cached' or 'built', 'build_s' the time to generate, compile (if needed) and load."""
    t0 = time.perf_counter()
    f, jac = _dae_function(dae)
    try:
        ext, how = build("tpv_dae", lambda folder: casadi_source(folder, "tpv_dae", [f, jac]),
                         loader=lambda path: ca.external("tpv_dae", path))
    except BuildError as e:
        warn(f"{e}; running the closed loop on the CasADi SX virtual machine instead (slower)")
        return dae, {"source": "sx", "build_s": time.perf_counter() - t0, "fallback": str(e)}
    return ext, {"source": how, "build_s": time.perf_counter() - t0}


def inline_headers(sources: list[str], folder: Path) -> str:
    """The sources as one translation unit, each local ``#include "name.h"`` of folder
    replaced by the header's text the first time (so the unit, hence its cache key, does
    not depend on where the temporary folder was)."""
    seen: set = set()

    def repl(m):
        name = m.group(1)
        if name in seen or not (folder / name).is_file():
            return "" if name in seen else m.group(0)
        seen.add(name)
        return (folder / name).read_text()
    return "\n".join(re.sub(r'^#include "([^"/]+\.h)"[^\n]*$', repl, s, flags=re.M) for s in sources)
