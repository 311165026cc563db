"""tpv_sym.Controller: the sampled controller object, its C backend and its health codes."""
import ctypes
import filecmp
import math
import sys
import sysconfig
from pathlib import Path

import numpy as np
import pytest

from tpv_sym import Controller, ParameterError, Params
from tpv_sym.build import compiled
from tpv_sym.flight import controller
from tpv_sym.model.closed_loop import controller_function, plant_function
from tpv_sym.codegen.export import write_sampled
from tpv_sym.layout import HEALTH_CODES, NTELEMETRY, XC
from tpv_sym.model.reference import helix
from tpv_sym.sim.run import initial_state

from c_build import GEN, STRICT

pytestmark = pytest.mark.filterwarnings("ignore::RuntimeWarning")

# the extension binding can be built where this interpreter has its headers and gcc is there
HAS_HEADERS = Path(sysconfig.get_paths()["include"], "Python.h").is_file() and compiled.compiler_available()
C_BINDINGS = ["extension", "ctypes"]
ALL = [("casadi", None), ("c", "extension"), ("c", "ctypes")]


def make(p=None, backend="c", binding=None, **kw):
    """A Controller on the given binding; the extension binding is skipped only where it cannot
    be built (no Python.h: test_extension_is_used_where_it_can_be_built checks the fallback)."""
    if binding == "extension" and not HAS_HEADERS:
        pytest.skip("no Python.h for this interpreter: the extension binding cannot be built here")
    ctl = Controller(p or Params(), backend=backend, binding=binding, **kw)
    assert ctl.binding == (binding or "casadi")
    return ctl


def _rk4(x, T, G, pp, h):
    f = plant_function()
    d = np.zeros(6)

    def rhs(y):
        return np.asarray(f(y, T, G, d, pp)).ravel()
    k1 = rhs(x)
    k2 = rhs(x + h / 2 * k1)
    k3 = rhs(x + h / 2 * k2)
    k4 = rhs(x + h * k3)
    return x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)


@pytest.mark.parametrize("binding", C_BINDINGS)
def test_c_backend_equals_casadi_over_a_closed_loop(binding):
    """300 samples at 1 kHz of Section 5 (seed 9) flown by the C backend (each binding); the
    CasADi backend is fed the same (t, x, ref) and must give the same command, xc and
    telemetry to 1e-12."""
    p = Params()
    ref = helix()
    a, b = Controller(p, backend="casadi"), make(p, binding=binding, sample_rate=1000.0)
    x, pp = initial_state(9), p.plant_vector()
    worst = 0.0
    for k in range(300):
        t = k * b.Ts
        Ta, Ga = a.step(t, x, ref)
        Tb, Gb = b.step(t, x, ref)
        ta, tb = a.telemetry, b.telemetry
        for u, v in [(Ta, Tb), (Ga, Gb), (a.xc, b.xc)] + [(ta[k_], tb[k_]) for k_ in ("F", "Q_d", "omega_d", "s1")]:
            u, v = np.atleast_1d(u), np.atleast_1d(v)
            worst = max(worst, float(np.max(np.abs(u - v) / np.maximum(1.0, np.abs(u)))))
        x = _rk4(x, Tb, Gb, pp, b.Ts)
    assert worst <= 1e-12
    assert a.health.ok and b.health.ok and a.steps == b.steps == 300 and b.t == 299 * b.Ts
    assert np.linalg.norm(x[:3] - initial_state(9)[:3]) > 1e-3      # it did fly


def test_bindings_agree_bit_for_bit():
    """The extension and the ctypes library run the same C with the same arithmetic."""
    p = Params()
    a, b = make(p, binding="extension"), make(p, binding="ctypes")
    ref, x = helix(), initial_state(4)
    for k in range(50):
        Ta, Ga = a.step(k * a.Ts, x, ref)
        Tb, Gb = b.step(k * b.Ts, x, ref)
        assert Ta == Tb and np.array_equal(Ga, Gb) and np.array_equal(a.xc, b.xc)
        assert np.array_equal(a._tel, b._tel, equal_nan=True)
        x = _rk4(x, Ta, Ga, p.plant_vector(), a.Ts)


@pytest.mark.parametrize("binding", C_BINDINGS)
def test_step_is_the_law_plus_forward_euler(binding):
    """Independent of sampled.py: the command is controller_function's, xc advances by Ts xc_dot."""
    p = Params()
    ctl = make(p, binding=binding, sample_rate=250.0)
    x = initial_state(3)
    r = np.asarray(helix().function(0.7)).ravel()
    xc0 = ctl.xc
    T, G = ctl.step(0.7, x, r)
    T0, G0, xcd = (np.asarray(v).ravel() for v in controller_function()(x, xc0, r, p.controller_vector()))
    assert T == pytest.approx(T0[0], rel=1e-13)
    assert np.allclose(G, G0, rtol=1e-13, atol=1e-15)
    assert np.allclose(ctl.xc, xc0 + xcd / 250.0, rtol=1e-13, atol=1e-15)
    assert ctl.telemetry["thrust_law"] == pytest.approx(T)


def _cases():
    p = Params()
    x, r = initial_state(9), np.asarray(helix().function(0.0)).ravel()
    xc = p.xc0()
    nan_x = x.copy()
    nan_x[10] = np.nan                                            # a NaN body rate
    k1 = xc.copy()
    k1[XC.index("kappa1")] = 0.0
    k2 = xc.copy()
    k2[XC.index("kappa2")] = -1e-3
    th = xc.copy()
    th[XC.index("theta_bar_hat")] = -p.theta0
    sat = xc.copy()
    sat[XC.slice("u")] = [0.0, 0.0, -10 * p.Um]                   # F3 = -Um, and w3 < 0 here
    fast = x.copy()
    fast[5] = r[5] + 5.0          # v_tilde3 = 5 m/s: f_d3 (15) far below -Um, so w3 pushes F3 = -Um outward
    return {"non_finite": (nan_x, xc, r), "kappa1_zero": (x, k1, r), "kappa2_zero": (x, k2, r),
            "theta_hat_zero": (x, th, r), "F_saturation": (fast, sat, r)}


@pytest.mark.parametrize("backend, binding", ALL)
@pytest.mark.parametrize("code", ["non_finite", "kappa1_zero", "kappa2_zero", "theta_hat_zero", "F_saturation"])
def test_health_codes_and_hold_command(backend, binding, code):
    p = Params()
    x, xc, r = _cases()[code]
    ctl = make(p, backend, binding)
    ctl.reset(xc)
    if code == "F_saturation":   # the case must really have w pushing F3 outward
        tel = make(p, backend, binding)
        tel.reset(xc)
        tel.step(0.0, x, r)
        assert tel.telemetry["w"][2] * tel.telemetry["F"][2] > 0
    T, G = ctl.step(0.0, x, r)
    assert ctl.health == (False, HEALTH_CODES.index(code), code)
    assert ctl.first_fault == (0.0, ctl.health)
    assert T == pytest.approx(p.g / p.theta0)                      # hold: nominal hover thrust
    omega = x[10:13]
    assert np.array_equal(G, -p.c2 * omega) if np.all(np.isfinite(omega)) else np.array_equal(G, np.zeros(3))
    assert np.all(np.isfinite(G))
    assert np.array_equal(ctl.xc, xc)                              # integrators frozen


@pytest.mark.parametrize("backend, binding", ALL)
def test_healthy_again_and_reset_clears_first_fault(backend, binding):
    p = Params()
    x, r = initial_state(9), np.asarray(helix().function(0.0)).ravel()
    ctl = make(p, backend, binding)
    ctl.step(0.0, x, r)
    assert ctl.first_fault is None and ctl.health == (True, 0, "ok")
    bad = list(x)                                   # a list: the extension's sequence path
    bad[0] = np.inf
    T, G = ctl.step(0.5, bad, r)
    assert ctl.health.reason == "non_finite" and ctl.first_fault == (0.5, ctl.health)
    assert T == pytest.approx(p.g / p.theta0) and np.array_equal(G, -p.c2 * x[10:13])      # the hold command
    ctl.step(0.75, x, r)
    assert ctl.health.ok and ctl.first_fault[0] == 0.5 and ctl.first_fault[1].reason == "non_finite"
    assert ctl.steps == 3 and ctl.t == 0.75
    ctl.reset()
    assert ctl.first_fault is None and ctl.steps == 0 and ctl.t is None and np.array_equal(ctl.xc, p.xc0())
    assert ctl.health == (True, 0, "ok")


def test_library_source_is_the_committed_generated_file(tmp_path):
    c = write_sampled(tmp_path)
    assert filecmp.cmp(c, GEN / "tpv_sampled.c", shallow=False)
    assert filecmp.cmp(tmp_path / "tpv_sampled.h", GEN / "tpv_sampled.h", shallow=False)


def test_flat_c_function_from_generated_with_strict_flags(tmp_path):
    """Compile generated/tpv_sampled.c alone with the strict flags and call tpv_sampled_step
    as flight code would (caller-owned arrays, NULL telemetry)."""
    import subprocess
    lib = tmp_path / "libs.so"
    subprocess.run(["gcc", *STRICT, "-O2", "-fPIC", "-shared", "-o", str(lib), str(GEN / "tpv_sampled.c"), "-lm"],
                   check=True, capture_output=True, text=True)
    fn = ctypes.CDLL(str(lib)).tpv_sampled_step
    P = ctypes.POINTER(ctypes.c_double)
    fn.argtypes = [P, P, P, P, ctypes.c_double, P, P, P]
    p = Params()
    x, r, xc, par = initial_state(9), np.asarray(helix().function(0.0)).ravel(), p.xc0(), p.controller_vector()
    T, G = ctypes.c_double(), np.zeros(3)

    def ptr(a):
        return a.ctypes.data_as(P)
    ref_ctl = Controller(p, backend="casadi", sample_rate=100.0)
    for k in range(5):
        code = fn(ptr(x), ptr(xc), ptr(r), ptr(par), 0.01, ctypes.byref(T), ptr(G), None)
        Tc, Gc = ref_ctl.step(k * 0.01, x, r)
        assert code == 0 and T.value == pytest.approx(Tc, rel=1e-12) and np.allclose(G, Gc, rtol=1e-12)
        assert np.allclose(xc, ref_ctl.xc, rtol=1e-12, atol=1e-15)
    h = (GEN / "tpv_sampled.h").read_text()
    assert f"#define TPV_NTELEMETRY {NTELEMETRY}\n" in h and "#define TPV_HEALTH_F_SATURATION 4\n" in h


@pytest.mark.parametrize("kw, name", [({"backend": "fortran"}, "backend"), ({"sample_rate": 0}, "sample_rate"),
                                      ({"sample_rate": math.nan}, "sample_rate")])
def test_bad_construction(kw, name):
    with pytest.raises(ParameterError) as e:
        Controller(Params(), **kw)
    assert e.value.parameter == name


# ---- the bindings of backend "c" ----------------------------------------------
def test_extension_is_used_where_it_can_be_built(monkeypatch):
    """Not skipped anywhere: with Python.h and gcc the default binding must be the extension
    (a silent fallback to ctypes fails here); without them, ctypes."""
    monkeypatch.delenv("TPV_SYM_BINDING", raising=False)
    ctl = Controller(backend="c")
    assert ctl.binding == ("extension" if HAS_HEADERS else "ctypes")
    if HAS_HEADERS:
        assert type(ctl.step).__name__ == "builtin_function_or_method"      # the C method itself


def test_fallback_to_ctypes_when_the_extension_cannot_be_built(monkeypatch, tmp_path, capsys):
    monkeypatch.delenv("TPV_SYM_BINDING", raising=False)
    monkeypatch.setattr(controller, "_EXT", None)
    monkeypatch.setattr(controller, "_python_include", lambda: str(tmp_path))      # a folder without Python.h
    monkeypatch.setattr(compiled, "_WARNED", set())
    ctl = Controller(backend="c")
    Controller(backend="c")
    err = capsys.readouterr().err
    assert ctl.binding == "ctypes" and err.count("\n") == 1 and "Python.h is not in" in err and "ctypes" in err
    T, G = ctl.step(0.0, initial_state(9), helix())
    assert ctl.health.ok and np.all(np.isfinite(G))
    with pytest.raises(ParameterError, match="Python.h") as e:
        Controller(backend="c", binding="extension")
    assert e.value.parameter == "binding"


def test_binding_by_argument_and_environment(monkeypatch):
    monkeypatch.setenv("TPV_SYM_BINDING", "ctypes")
    assert Controller(backend="c").binding == "ctypes"
    assert Controller(backend="casadi").binding == "casadi"
    monkeypatch.setenv("TPV_SYM_BINDING", "cffi")
    with pytest.raises(ParameterError) as e:
        Controller(backend="c")
    assert e.value.parameter == "TPV_SYM_BINDING"
    monkeypatch.delenv("TPV_SYM_BINDING")
    with pytest.raises(ParameterError) as e:
        Controller(backend="c", binding="cffi")
    assert e.value.parameter == "binding"


def _inputs():
    x, r = initial_state(9), np.asarray(helix().function(0.3)).ravel()
    return x, r


@pytest.mark.parametrize("backend, binding", ALL)
def test_input_forms_give_the_float64_answer(backend, binding):
    """float32, strided, byte-swapped arrays, lists, tuples, a dict or a Reference: the same
    command as the float64 array they stand for (never bytes read as the wrong type)."""
    x, r = _inputs()
    x32 = x.astype(np.float32)
    wide = np.zeros((13, 3))
    wide[:, 1] = x
    d = {"p_d": r[0:3], "v_d": r[3:6], "a_d": r[6:9], "j_d": r[9:12]}
    cases = [(x, r, x, r), (x32, r, x32.astype(float), r), (wide[:, 1], r[::-1][::-1], x, r),
             (x.astype(">f8"), r.astype(">f8"), x, r), (list(x), tuple(r.tolist()), x, r),
             (x.tolist(), list(r), x, r), (x, d, x, r), (x, helix(), x, r), (memoryview(x), r, x, r)]
    for xin, rin, xref, rref in cases:
        a, b = make(None, backend, binding), make(None, backend, binding)
        Ta, Ga = a.step(0.3, xin, rin)
        Tb, Gb = b.step(0.3, xref, rref)
        assert Ta == Tb and np.array_equal(Ga, Gb) and np.array_equal(a.xc, b.xc), type(xin)
    ways = [lambda c: c.step(t=0.3, x=x, ref=r), lambda c: Controller.step(c, 0.3, x, r)]  # keywords, unbound
    for way in ways:
        c = make(None, backend, binding)
        assert way(c)[0] == Tb and c.steps == 1


@pytest.mark.parametrize("backend, binding", ALL)
def test_bad_step_input_is_one_line_and_changes_nothing(backend, binding):
    x, r = _inputs()
    ctl = make(None, backend, binding)
    ctl.step(0.0, x, r)
    xc = ctl.xc
    bad = [("x", np.zeros(12), r), ("x", x.reshape(1, 13), r), ("x", np.zeros((13, 13)), r), ("x", 1.0, r),
           ("x", ["a"] * 13, r), ("x", [None] * 13, r), ("x", x.astype(complex), r), ("x", {"p": 1}, r),
           ("x", [10 ** 400] + [0.0] * 12, r), ("x", "x" * 13, r), ("x", None, r),
           ("ref", x, np.zeros(12)), ("ref", x, r.reshape(15, 1)), ("ref", x, {"p_d": r[:3]}),
           ("ref['v_d']", x, {"p_d": r[:3], "v_d": [1, 2], "a_d": r[6:9], "j_d": r[9:12]}), ("ref", x, "helix")]
    for name, xin, rin in bad:
        with pytest.raises(ParameterError) as e:
            ctl.step(1.0, xin, rin)
        assert e.value.parameter == name and "\n" not in str(e.value), (name, str(e.value))
    assert ctl.steps == 1 and ctl.t == 0.0 and np.array_equal(ctl.xc, xc) and ctl.health.ok


def test_extension_returns_fresh_arrays_and_keeps_no_references():
    ctl = make(binding="extension")
    x, r = _inputs()
    t = 12345.678
    counts = [sys.getrefcount(v) for v in (x, r)]
    outs = [ctl.step(t, x, r) for _ in range(200)]
    assert [sys.getrefcount(v) for v in (x, r)] == counts
    assert outs[0][1] is not outs[1][1] and outs[0][1].dtype == np.float64 and outs[0][1].shape == (3,)
    outs[0][1][:] = 7.0
    assert not np.array_equal(outs[1][1], outs[0][1])
    del outs
    n = sys.getrefcount(t)
    for _ in range(200):
        ctl.step(t, x, r)
    assert sys.getrefcount(t) == n                  # t is kept (ctl.t), once




def test_extension_stepper_refuses_misuse():
    """The C object checks its arrays (never reads past a buffer or the wrong type) and its state."""
    ctl = make(binding="extension")
    S = type(ctl._stepper)
    arrays = [ctl._x, ctl._xc, ctl._ref, ctl._par, ctl._tel]
    for k, bad in [(0, np.zeros(12)), (0, np.zeros(13, dtype=np.float32)), (1, np.zeros(18)[::2]),
                   (3, np.zeros(3))]:
        args = list(arrays)
        args[k] = bad
        with pytest.raises((ValueError, BufferError)):
            S(*args, ctl.Ts, controller._as_vector)
    with pytest.raises(TypeError, match="not initialised"):
        S.__new__(S).step(0.0, ctl._x, ctl._ref)
    with pytest.raises(TypeError, match="already initialised"):
        ctl._stepper.__init__(*arrays, ctl.Ts, controller._as_vector)
