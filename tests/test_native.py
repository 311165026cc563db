"""The native CVODES driver (native.py): same trajectory, failures and result as the CasADi
path, cached across processes, and a clean fallback when it cannot be built."""
import importlib
import os
import subprocess
import sys

import numpy as np
import pytest

from conftest import SIGNAL_DURING_NATIVE_RUN
from tpv_sym import Params, simulate
from tpv_sym.sim import native
from tpv_sym.build.compiled import cache_dir

simulate_module = importlib.import_module("tpv_sym.sim.run")


def _native_or_skip():
    try:
        native.simulator(simulate_module.ref_mod.helix(), simulate_module.dist_mod.section5())
    except native.NativeUnavailable as e:      # reported as a skip, never as a pass
        pytest.skip(f"native path not buildable here: {e}")


def test_native_matches_casadi_path():
    """Section 5, seed 9, 25 s (through the torque chattering of 15-24 s): both paths take
    their own CVODES steps (the native one reuses Jacobians, CasADi's re-evaluates one per
    setup), so the trajectories agree to the integrator tolerances, not bit for bit."""
    _native_or_skip()
    a = simulate(t_final=25.0)
    b = simulate(t_final=25.0, native=False)
    assert a.stats["integrator"] == "native" and b.stats["integrator"] == "casadi"
    assert a.status == b.status and a.t.size == b.t.size and np.array_equal(a.t, b.t)
    assert abs(a.t_conv - b.t_conv) < 0.02
    # Yardstick: the CasADi path against itself with chunk = 0.5 s instead of 0.25 s differs
    # by 3.3e-6 (p), 4.6e-5 (v), 3.9e-5 (q), 1.6e-3 (omega, in the 15-24 s chattering of the
    # boundary layers) and 1.4e-3 (xc); native against CasADi, measured: 7.9e-7, 1.1e-5,
    # 9.4e-6, 3.8e-4, 3.4e-4.  The bounds sit at the yardstick's level.
    d = np.abs(a.x - b.x)
    assert d[:, 0:3].max() < 5e-6 and d[:, 3:10].max() < 1e-4 and d[:, 10:13].max() < 2e-3
    assert np.abs(a.xc - b.xc).max() < 2e-3 * max(1.0, np.abs(b.xc).max())
    assert np.abs(a.ref - b.ref).max() < 1e-12          # reference evaluated in C at the same times
    for name in ("F", "T", "Q_d", "p_tilde", "theta_hat"):
        assert np.abs(a.signals[name] - b.signals[name]).max() < 1e-3, name
    # Signals of the native path are those of the recorded states (same pass, in C)
    vals = simulate_module.signals_function()(a.x[100], a.xc[100], a.ref[100], a.params.controller_vector())
    assert np.allclose(np.asarray(vals[0]).ravel(), a.F[100], rtol=1e-12, atol=1e-12)
    assert set(a.summary()) == set(b.summary())
    assert a.settings == {**b.settings, "native": True, "integrator": "native"}   # recorded, for replay


def test_native_failures_match_casadi_path():
    _native_or_skip()
    for kw in ({"seed": 0, "t_final": 5.0}, {"params": Params(kappa1_0=1e-3, lambda1=50.0), "t_final": 5.0}):
        a = simulate(**kw)
        b = simulate(**kw, native=False)
        assert a.stats["integrator"] == "native"
        assert a.status == b.status == "failed" and a.reason_code == b.reason_code
        assert a.t.size == b.t.size and abs(a.t[-1] - b.t[-1]) < 1e-12
        assert np.abs(a.x - b.x).max() < 1e-4
    # the step-size collapse of a saturating run costs step_budget steps, not max_num_steps
    a = simulate(seed=0, t_final=5.0)
    assert a.reason_code == "F_saturation" and a.stats["n_steps"] < 20000


def test_native_library_cached_on_disk(tmp_path, monkeypatch):
    """Built once into the cache (atomically renamed), then loaded from disk, as a second
    process finds it (simulated by forgetting this process's drivers)."""
    _native_or_skip()
    monkeypatch.setenv("TPV_SYM_CACHE", str(tmp_path))
    monkeypatch.setattr(native, "_SIMULATORS", {})
    first = simulate(t_final=0.3)
    monkeypatch.setattr(native, "_SIMULATORS", {})
    second = simulate(t_final=0.3)
    third = simulate(t_final=0.3)
    assert [r.stats["rhs"] for r in (first, second, third)] == ["built", "cached", "in-process"]
    assert {r.stats["integrator"] for r in (first, second, third)} == {"native"}
    assert len(list(tmp_path.glob("tpv_native_*.so"))) == 1
    assert np.array_equal(first.x, second.x)


def test_fallback_when_switched_off(monkeypatch):
    monkeypatch.setenv("TPV_SYM_NATIVE", "0")
    assert not native.available() and "TPV_SYM_NATIVE" in native.unavailable_reason()
    r = simulate(t_final=0.5)
    assert r.stats["integrator"] == "casadi" and r.status == "not_converged"
    with pytest.raises(native.NativeUnavailable):
        simulate(t_final=0.5, native=True)


def test_fallback_when_sundials_is_missing(tmp_path, monkeypatch):
    """SUNDIALS headers absent (as on a machine without libsundials-dev; simulated by a
    driver that includes a header that does not exist): simulate falls back to the CasADi
    path and gives the same run; native=True says why it cannot."""
    driver = tmp_path / "driver.c"
    driver.write_text("#include <sundials_absent_for_the_test.h>\n" + native.DRIVER.read_text())
    monkeypatch.setattr(native, "DRIVER", driver)
    monkeypatch.setattr(native, "_SIMULATORS", {})
    monkeypatch.setattr(native, "_unavailable", None)
    r = simulate(t_final=0.5)
    assert r.stats["integrator"] == "casadi" and r.status == "not_converged" and r.t[-1] == 0.5
    assert "native CVODES driver failed" in native.unavailable_reason() \
        and "libsundials-dev" in native.unavailable_reason()
    assert not list(cache_dir().glob(f"tpv_native_*.{os.getpid()}*tmp*"))   # nothing half-built left
    with pytest.raises(native.NativeUnavailable, match="native CVODES driver"):
        simulate(t_final=0.5, native=True)
    ref = simulate(t_final=0.5, native=False)
    assert np.array_equal(r.x, ref.x)


def test_fallback_without_compiler(monkeypatch):
    monkeypatch.setattr(native, "compiler_available", lambda: False)
    assert native.unavailable_reason().startswith("no C compiler")
    r = simulate(t_final=0.3)
    assert r.stats["integrator"] == "casadi"


def test_cli_on_the_fallback(tmp_path, capsys, monkeypatch):
    from tpv_sym.cli import main
    monkeypatch.setenv("TPV_SYM_NATIVE", "0")
    assert main(["simulate", "--quiet", "--t-final", "0.5", "--out", str(tmp_path)]) == 0
    assert "CasADi" in capsys.readouterr().out and (tmp_path / "trajectory.csv").is_file()


# a signal arriving while the native driver runs (sent as its C call returns, which is when
# Python runs the handler): the run is kept, marked interrupted, and the CLI exits 130/143.


@pytest.mark.parametrize("sig,code", [("SIGINT", 130), ("SIGTERM", 143)])
def test_signal_during_the_native_call(tmp_path, sig, code):
    _native_or_skip()
    p = subprocess.run([sys.executable, "-c", SIGNAL_DURING_NATIVE_RUN, sig, str(tmp_path)], capture_output=True, text=True, timeout=60)
    assert p.returncode == code, p.stderr[-800:]
    assert f"interrupted ({sig})" in p.stderr and "Traceback" not in p.stderr
    doc = __import__("json").loads((tmp_path / "params.json").read_text())
    assert doc["status"] == "interrupted" and sig in doc["reason"]
    data = np.loadtxt(tmp_path / "trajectory.csv", delimiter=",", skiprows=1)
    assert data.shape[0] == 201 and np.array_equal(data[:, 1:14], simulate(t_final=2.0).x)
