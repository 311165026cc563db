"""tpv_sym.Controller: the sampled controller object, its C backend and its health codes."""
import ctypes
import filecmp
import math

import numpy as np
import pytest

from tpv_sym import Controller, ParameterError, Params
from tpv_sym.closed_loop import controller_function, plant_function
from tpv_sym.codegen import write_sampled
from tpv_sym.layout import HEALTH_CODES, NTELEMETRY, XC
from tpv_sym.reference import helix
from tpv_sym.simulate import initial_state

from c_build import GEN, STRICT

pytestmark = pytest.mark.filterwarnings("ignore::RuntimeWarning")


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


def test_c_backend_equals_casadi_over_a_closed_loop():
    """300 samples at 1 kHz of Section 5 (seed 9) flown by the C backend; the CasADi backend
    is fed the same (t, x, ref) and must give the same command, xc and telemetry to 1e-12."""
    p = Params()
    ref = helix()
    a, b = Controller(p, backend="casadi"), Controller(p, backend="c", sample_rate=1000.0)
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
    assert a.health.ok and b.health.ok and a.steps == 300
    assert np.linalg.norm(x[:3] - initial_state(9)[:3]) > 1e-3      # it did fly


def test_step_is_the_law_plus_forward_euler():
    """Independent of sampled.py: the command is controller_function's, xc advances by Ts xc_dot."""
    p = Params()
    ctl = Controller(p, backend="c", sample_rate=250.0)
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


@pytest.mark.parametrize("backend", ["casadi", "c"])
@pytest.mark.parametrize("code", ["non_finite", "kappa1_zero", "kappa2_zero", "theta_hat_zero", "F_saturation"])
def test_health_codes_and_hold_command(backend, code):
    p = Params()
    x, xc, r = _cases()[code]
    ctl = Controller(p, backend=backend)
    ctl.reset(xc)
    if code == "F_saturation":   # the case must really have w pushing F3 outward
        tel = Controller(p, backend=backend)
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


def test_healthy_again_and_reset_clears_first_fault():
    p = Params()
    x, r = initial_state(9), np.asarray(helix().function(0.0)).ravel()
    ctl = Controller(p, backend="c")
    bad = x.copy()
    bad[0] = np.inf
    ctl.step(0.0, bad, r)
    assert ctl.health.reason == "non_finite"
    ctl.step(ctl.Ts, x, r)
    assert ctl.health.ok and ctl.first_fault[1].reason == "non_finite"
    ctl.reset()
    assert ctl.first_fault is None and ctl.steps == 0 and np.array_equal(ctl.xc, p.xc0())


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


def test_bad_step_input():
    ctl = Controller()
    with pytest.raises(ParameterError, match="x/ref"):
        ctl.step(0.0, np.zeros(12), np.zeros(12))
