"""The compiled right-hand side: same trajectory as the SX path, cached across processes."""
import json
import subprocess
import sys

import casadi as ca
import numpy as np

import importlib

from tpv_sym import Disturbance, Params, simulate

simulate_module = importlib.import_module("tpv_sym.sim.run")


def test_fast_path_matches_plain_path():
    """Same expressions compiled by gcc: the trajectory agrees within the integrator tolerances."""
    a = simulate(Params(), t_final=20.0, compiled=True, native=False)
    b = simulate(Params(), t_final=20.0, compiled=False)
    assert a.stats["rhs"] in ("built", "cached", "in-process") and b.stats["rhs"] in ("sx", "in-process")
    assert a.status == b.status and a.t.size == b.t.size
    # Measured: bit-identical on x86-64 with gcc -O2 (same operations in the same order, no
    # FMA contraction).  Another compiler may contract or reorder; then the round-off
    # histories separate, which the integrator tolerance (1e-8 per step) bounds loosely.
    assert np.abs(a.x[:, 0:3] - b.x[:, 0:3]).max() < 1e-6
    assert np.abs(a.x - b.x).max() < 1e-4


SCRIPT = """
import json, sys
from tpv_sym import simulate
r = simulate(t_final=0.5, native=False)
print(json.dumps({"rhs": r.stats["rhs"], "build_s": r.stats["build_s"]}))
"""


def run_child(cache, extra=""):
    env = {"TPV_SYM_CACHE": str(cache), "PATH": "/usr/bin:/bin", "HOME": str(cache)}
    import os
    env = {**os.environ, **env}
    p = subprocess.run([sys.executable, "-c", SCRIPT.replace("native=False)", f"native=False{extra})")],
                       capture_output=True, text=True, env=env, check=True)
    return json.loads(p.stdout.strip().splitlines()[-1])


def test_cache_across_processes(tmp_path):
    first = run_child(tmp_path)
    second = run_child(tmp_path)
    assert first["rhs"] == "built" and second["rhs"] == "cached"
    assert second["build_s"] < first["build_s"]
    libs = sorted(tmp_path.glob("tpv_dae_*.so"))
    assert len(libs) == 1


def test_changed_expressions_never_use_a_stale_library(tmp_path, monkeypatch):
    monkeypatch.setenv("TPV_SYM_CACHE", str(tmp_path))
    monkeypatch.setattr(simulate_module, "_INTEGRATOR_CACHE", {})   # forget this process's integrators
    r1 = simulate(t_final=0.2, native=False)
    other = Disturbance.from_callable(lambda t: [0.1 * ca.sin(t), 0, 0], lambda t: [0 * t, 0, 0])
    r2 = simulate(t_final=0.2, disturbance=other, native=False)
    monkeypatch.setattr(simulate_module, "_INTEGRATOR_CACHE", {})
    r3 = simulate(Params(k3=9.0), t_final=0.2, dist_scale=0.5, native=False)   # parameters are inputs: same library
    assert r1.stats["rhs"] == "built" and r2.stats["rhs"] == "built" and r3.stats["rhs"] == "cached"
    assert len(list(tmp_path.glob("tpv_dae_*.so"))) == 2
    assert not np.allclose(r1.x, r2.x)
