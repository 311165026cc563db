"""The compile cache under faults: it verifies what it loads, rebuilds a
corrupted or truncated library with one warning line, and falls back to the SX virtual
machine with one warning line when it cannot build or write.  A tiny ODE stands in for
the closed loop, so each build takes a fraction of a second; the last test runs the real
simulate() once."""
import os
import subprocess
import sys

import casadi as ca
from pathlib import Path
import numpy as np
import pytest

from tpv_sym.build import compiled
from tpv_sym.files import sha256_file


def tiny_dae(k=1.0):
    t, x, p = ca.SX.sym("t"), ca.SX.sym("x", 2), ca.SX.sym("p")
    return {"t": t, "x": x, "p": p, "ode": ca.vertcat(x[1], -p * x[0] - k * x[1])}


def solve(oracle):
    F = ca.integrator("F", "cvodes", oracle, 0.0, [1.0], {"abstol": 1e-10, "reltol": 1e-10})
    return np.asarray(F(x0=[1, 0], p=4.0)["xf"]).ravel()


@pytest.fixture
def cache(tmp_path, monkeypatch):
    monkeypatch.setenv("TPV_SYM_CACHE", str(tmp_path / "cache"))
    compiled._WARNED.clear()
    return tmp_path / "cache"


def warnings_of(capfd):
    return [line for line in capfd.readouterr().err.splitlines() if "warning" in line]


EXPECTED = solve(tiny_dae())


def test_build_records_checksum_and_reloads_from_cache(cache, capfd):
    ext, info = compiled.compiled_dae(tiny_dae())
    assert info["source"] == "built" and np.allclose(solve(ext), EXPECTED, atol=1e-9)
    (lib,) = cache.glob("*.so")
    assert (cache / (lib.name + ".sha256")).read_text().split()[0] == sha256_file(lib)
    ext, info = compiled.compiled_dae(tiny_dae())
    assert info["source"] == "cached" and warnings_of(capfd) == []


@pytest.mark.parametrize("damage", ["truncate", "flip", "empty", "no_checksum"])
def test_damaged_library_is_rebuilt_with_one_warning(cache, capfd, damage):
    compiled.compiled_dae(tiny_dae())
    (lib,) = cache.glob("*.so")
    data = lib.read_bytes()
    if damage == "truncate":
        lib.write_bytes(data[: len(data) // 2])
    elif damage == "flip":
        lib.write_bytes(data[:1000] + bytes(b ^ 0xFF for b in data[1000:1100]) + data[1100:])
    elif damage == "empty":
        lib.write_bytes(b"")
    else:
        (cache / (lib.name + ".sha256")).unlink()
    capfd.readouterr()
    ext, info = compiled.compiled_dae(tiny_dae())
    assert info["source"] == "built" and np.allclose(solve(ext), EXPECTED, atol=1e-9)
    (w,) = warnings_of(capfd)
    assert "rebuilding" in w and lib.name in w
    assert lib.read_bytes() == data


def test_load_failure_is_rebuilt(cache, capfd):
    """A library whose checksum matches but that does not load (e.g. copied from another
    machine together with its checksum) is rebuilt."""
    compiled.compiled_dae(tiny_dae())
    (lib,) = cache.glob("*.so")
    lib.write_bytes(b"not an ELF file")
    (cache / (lib.name + ".sha256")).write_text(sha256_file(lib) + "\n")
    capfd.readouterr()
    ext, info = compiled.compiled_dae(tiny_dae())
    assert np.allclose(solve(ext), EXPECTED, atol=1e-9)
    (w,) = warnings_of(capfd)
    assert "loading" in w and "failed" in w and "rebuilding" in w


def fallback(capfd, dae=None):
    oracle, info = compiled.compiled_dae(dae or tiny_dae())
    assert info["source"] == "sx" and isinstance(oracle, dict)
    assert np.allclose(solve(oracle), EXPECTED, atol=1e-9)
    (w,) = warnings_of(capfd)
    assert "SX virtual machine" in w
    return w


def test_unwritable_cache_falls_back_to_sx(tmp_path, monkeypatch, capfd):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    monkeypatch.setenv("TPV_SYM_CACHE", str(blocker / "cache"))      # under a regular file
    compiled._WARNED.clear()
    assert "not writable" in fallback(capfd)
    monkeypatch.setenv("TPV_SYM_CACHE", "/proc/1")                    # exists, refuses files, even for root
    compiled._WARNED.clear()
    assert "not writable" in fallback(capfd, tiny_dae(k=1.0 + 1e-12))


@pytest.mark.parametrize("cc", ["false", "/nonexistent/gcc"])
def test_failing_compiler_falls_back_to_sx(cache, monkeypatch, capfd, cc):
    monkeypatch.setenv("CC", cc)
    w = fallback(capfd)
    assert "C compiler" in w and cc in w
    assert list(cache.glob("*.so")) == []


def test_simulate_without_compiler_on_path_runs_on_sx(tmp_path):
    """PATH without gcc: the closed loop runs on the SX VM, exit 0 (one warning line on stderr)."""
    env = {**os.environ, "PATH": str(tmp_path), "TPV_SYM_CACHE": str(tmp_path / "c")}
    env.pop("CC", None)
    p = subprocess.run([sys.executable, "-m", "tpv_sym", "simulate", "--t-final", "0.2", "--out",
                        str(tmp_path / "o")], capture_output=True, text=True, env=env)
    assert p.returncode == 0, p.stderr
    assert "right-hand side: CasADi SX virtual machine" in p.stdout
