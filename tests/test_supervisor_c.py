"""The recovery supervisor's generated C (generated/tpv_supervisor.c, both builds) against
Controller(recovery=True) on a recovery scenario: F saturated and back, singular estimates
re-initialised, non-finite input."""
import ctypes
import subprocess

import numpy as np
import pytest

from c_build import GEN, STRICT
from float_build import FLOAT_FLAGS, GEN_FLOAT, gcc_available
from tpv_sym import Controller, Params
from tpv_sym.layout import NTELEMETRY, TELEMETRY, XC
from tpv_sym.model.closed_loop import plant_function
from tpv_sym.model.supervisor import MODES, OMEGA_MAX, SAT_MARGIN

pytestmark = [pytest.mark.skipif(not gcc_available(), reason="gcc not installed"),
              pytest.mark.filterwarnings("ignore::RuntimeWarning")]
_P = ctypes.POINTER


def _library(tmp, gen, flags, dtype):
    lib = tmp / f"libsup_{np.dtype(dtype).name}.so"
    subprocess.run(["gcc", *flags, "-ffp-contract=off", "-O2", "-fPIC", "-shared", "-o", str(lib),
                    str(gen / "tpv_sampled.c"), str(gen / "tpv_supervisor.c"), "-lm"],
                   check=True, capture_output=True, text=True)
    ct = ctypes.c_float if dtype == np.float32 else ctypes.c_double
    dll = ctypes.CDLL(str(lib))
    step = dll.tpv_supervised_step
    step.restype = ctypes.c_int
    step.argtypes = [_P(ct)] * 5 + [ct] + [_P(ct)] * 3 + [_P(ctypes.c_int)]
    alone = dll.tpv_supervisor_step
    alone.restype = ctypes.c_int
    alone.argtypes = [_P(ct)] * 3 + [ctypes.c_int] + [_P(ct)] * 3 + [ct] + [_P(ct)] * 2
    return step, alone, ct


def _vehicle():
    return Params.for_vehicle(0.5, 0.2, (3.65e-3, 3.68e-3, 7.03e-3), 2.5 * 0.5 * 9.81, 500.0)


def _faults(k, x, ctl):
    """Faults injected into the Controller at step k (the C copy gets the same x and xc)."""
    if k == 300:
        ctl._xc[XC.index("kappa1")] = 0.0                      # singular estimates
    if k == 400:
        ctl._xc[XC.index("theta_bar_hat")] = -10.0
    if 500 <= k < 505:
        x[3] = np.nan                                           # non-finite input
    return x


def test_supervised_step_in_c_equals_the_controller(tmp_path):
    """tpv_supervised_step (double build) in closed loop with the Controller's casadi and c backends:
    the same modes at every step and the same command and xc to 1e-12, through a saturated start
    (4 m/s over a hover reference), two singular estimates and five NaN inputs."""
    step, _, ct = _library(tmp_path, GEN, STRICT, np.float64)
    p = _vehicle()
    ctls = [Controller(p, backend=b, sample_rate=500.0, recovery=True) for b in ("casadi", "c")]
    par, xc0 = p.controller_vector(), p.xc0()
    xc = xc0.copy()
    x = np.zeros(13)
    x[9], x[3] = 1.0, 4.0
    f, pp, h = plant_function(), p.plant_vector(), 1 / 500.0
    thrust, torque, tel, mode = ct(0), np.zeros(3), np.zeros(NTELEMETRY), ctypes.c_int(-1)
    c = lambda a: a.ctypes.data_as(_P(ct))
    seen = set()
    for k in range(2500):
        xin = x.copy()
        for ctl in ctls:
            _faults(k, xin, ctl)
        if k == 300:
            xc[XC.index("kappa1")] = 0.0
        if k == 400:
            xc[XC.index("theta_bar_hat")] = -10.0
        outs = [ctl.step(k * h, xin, np.zeros(15)) for ctl in ctls]
        health = step(c(xin), c(xc), c(np.zeros(15)), c(par), c(xc0), h, ctypes.byref(thrust), c(torque), c(tel),
                      ctypes.byref(mode))
        for ctl, (T, G) in zip(ctls, outs):
            assert MODES[mode.value] == ctl.mode and health == ctl.health.code, k
            assert abs(T - thrust.value) <= 1e-12 * abs(T) and np.allclose(G, torque, rtol=1e-12, atol=1e-15), k
            assert np.allclose(ctl.xc, xc, rtol=1e-12, atol=1e-15), k
        seen.add(ctl.mode)
        T, G = outs[0]
        for _ in range(4):
            x = x + h / 4 * np.asarray(f(x, T, G, np.zeros(6), pp)).ravel()
            x[6:10] /= np.linalg.norm(x[6:10])
    assert seen == set(MODES) and ctls[1].mode == "law"
    assert np.linalg.norm(x[:3]) < 0.05 and np.all(np.abs(xc[XC.slice("u")]) <= p.Um * np.arctanh(1 - SAT_MARGIN))


def test_float_supervisor_follows_the_double_one(tmp_path):
    """tpv_supervisor_step of the float build (-Wdouble-promotion -Werror) fed the double run's
    inputs step by step (the sampled step's health and telemetry): the same mode at every step, the
    command within float rounding."""
    _, alone_f, ctf = _library(tmp_path, GEN_FLOAT, FLOAT_FLAGS, np.float32)
    p = _vehicle()
    ctl = Controller(p, backend="casadi", sample_rate=500.0, recovery=True)
    par, xc0 = p.controller_vector().astype(np.float32), p.xc0().astype(np.float32)
    x = np.zeros(13)
    x[9], x[3] = 1.0, 4.0
    f, pp, h = plant_function(), p.plant_vector(), 1 / 500.0
    c = lambda a: a.ctypes.data_as(_P(ctf))
    thrust, torque = ctf(0), np.zeros(3, np.float32)
    modes, ties = [], 0
    for k in range(1200):
        xin = _faults(k, x.copy(), ctl)
        before = ctl.xc
        ctl._stepper.step(k * h, xin, np.zeros(15))          # the sampled step alone, then both supervisors
        after, tel, code = ctl.xc, ctl._tel.copy(), ctl._stepper.code
        xc_f = after.astype(np.float32)
        mode_f = alone_f(c(xin.astype(np.float32)), c(before.astype(np.float32)), c(xc_f), code,
                         c(tel.astype(np.float32)), c(par), c(xc0), np.float32(h), ctypes.byref(thrust), c(torque))
        ctl._supervisor._before[:] = before                   # what Controller.step's before() keeps
        T, G = ctl._supervisor.after(code)
        modes.append(ctl.mode)
        # with u at its clamp F sits at the anti-windup limit to rounding, where float and double
        # may decide the tie |F_i| >= (1 - SAT_MARGIN) Um differently: only there may the modes differ
        tie = np.min(np.abs(np.abs(tel[TELEMETRY.slice("F")]) - p.Um * (1 - SAT_MARGIN))) <= 1e-5 * p.Um
        if MODES[mode_f] != ctl.mode:
            assert tie and code == 0, k
            ties += 1
        else:
            assert abs(thrust.value - T) <= 1e-5 * abs(T) and np.allclose(torque, G, rtol=1e-4, atol=1e-5), k
            assert np.allclose(xc_f, ctl.xc, rtol=1e-5, atol=1e-6), k
        for _ in range(4):
            x = x + h / 4 * np.asarray(f(x, T, G, np.zeros(6), pp)).ravel()
            x[6:10] /= np.linalg.norm(x[6:10])
    print(f"\nfloat supervisor: {ties} mode ties of {len(modes)} steps ({modes.count('saturated')} saturated)")
    assert set(modes) == set(MODES) and ties <= 2, (ties, modes.count("saturated"))


def test_command_is_finite_for_junk_inputs(tmp_path):
    """tpv_supervisor_step (double) on random inputs with NaN, inf and huge entries sprinkled in (omega
    too) and every health code: the command is finite, the hold's thrust >= 0 and its torque at most
    kp + c2 OMEGA_MAX per axis; a saturated or law step
    leaves |u_i| <= Um atanh(1 - SAT_MARGIN)."""
    _, alone, ct = _library(tmp_path, GEN, STRICT, np.float64)
    rng = np.random.default_rng(4)
    c = lambda a: a.ctypes.data_as(_P(ct))
    for p in (Params(), _vehicle()):
        par, xc0 = p.controller_vector(), p.xc0()
        t_max = (p.kq + p.c1 * p.c2) / 2 + p.c2 * OMEGA_MAX          # kp |e| + c2 OMEGA_MAX, |e_i| <= 1
        thrust, torque = ct(0), np.zeros(3)
        for _ in range(3000):
            def junk(n, scale):
                v = rng.normal(size=n) * scale * 10 ** rng.uniform(-3, 3, n)
                pick = rng.uniform(size=n)
                v[pick < 0.05] = np.nan
                v[(pick >= 0.05) & (pick < 0.1)] = np.inf * rng.choice([-1, 1])
                v[(pick >= 0.1) & (pick < 0.12)] = 1e200
                return v
            x, xb, xc, tel = junk(13, 1.0), junk(12, 1.0), junk(12, 1.0), junk(NTELEMETRY, 1.0)
            health = int(rng.integers(0, 7))
            xn = xc.copy()
            mode = alone(c(x), c(xb), c(xn), health, c(tel), c(par), c(xc0), 1e-3, ctypes.byref(thrust), c(torque))
            assert np.isfinite(thrust.value) and np.all(np.isfinite(torque)), (health, x, tel)
            if MODES[mode] == "hold":                  # omega unbounded (1e200 included): the torque is not
                assert thrust.value >= 0 and np.all(np.abs(torque) <= t_max * (1 + 1e-12)), torque
            elif health in (0, 4):
                assert np.all(np.abs(xn[:3]) <= p.Um * np.arctanh(1 - SAT_MARGIN)), xn[:3]


@pytest.mark.parametrize("build", ["double", "float"])
def test_bad_quaternion_is_the_supervisors_own_check(tmp_path, build):
    """A quaternion of x that is not unit (scaled by 0.9 or 1.1, zero, inf) makes tpv_supervised_step
    return bad_quaternion (6) in mode hold with xc kept and the hold command flown without the attitude,
    as Controller(recovery=True) (casadi and c) does; within QUAT_TOL (|q| = 1.0005) it is the law's
    step.  The double build equals the Controller to 1e-12, the float build to float rounding; the law
    resumes at the first unit quaternion."""
    from tpv_sym.failures import QUAT_TOL
    dtype = np.float64 if build == "double" else np.float32
    step, _, ct = _library(tmp_path, GEN if build == "double" else GEN_FLOAT,
                           STRICT if build == "double" else FLOAT_FLAGS, dtype)
    rtol = 1e-12 if build == "double" else 1e-5
    p = _vehicle()
    ctls = [Controller(p, backend=b, sample_rate=500.0, recovery=True) for b in ("casadi", "c")]
    par, xc0 = p.controller_vector().astype(dtype), p.xc0().astype(dtype)
    xc = xc0.copy()
    thrust, torque, tel, mode = ct(0), np.zeros(3, dtype), np.zeros(NTELEMETRY, dtype), ctypes.c_int(-1)
    c = lambda a: a.ctypes.data_as(_P(ct))
    ref = np.zeros(15)
    ref[0] = 0.3
    theta_hat = p.theta0 + p.xc0()[XC.index("theta_bar_hat")]
    scales = [1.0] * 5 + [0.9, 1.1, 0.0, np.inf, 1.0 + QUAT_TOL / 2] + [1.0] * 3
    for k, scale in enumerate(scales):
        x = np.zeros(13)
        x[9], x[3], x[10:13] = 1.0, 0.5, (0.1, -0.2, 0.3)
        x[6:10] = np.array([0.1, 0.0, 0.0, 1.0]) / np.hypot(0.1, 1.0) * scale if np.isfinite(scale) \
            else (np.inf, 0.0, 0.0, 1.0)                                  # |q| = inf, no NaN entry
        xc_before = xc.copy()
        outs = [ctl.step(k / 500.0, x, ref) for ctl in ctls]
        with np.errstate(invalid="ignore"):
            xin = x.astype(dtype)
        health = step(c(xin), c(xc), c(ref.astype(dtype)), c(par), c(xc0), dtype(1 / 500.0),
                      ctypes.byref(thrust), c(torque), c(tel), ctypes.byref(mode))
        bad = abs(scale - 1.0) > QUAT_TOL
        assert (health == 6) == bad and (MODES[mode.value] == "hold") == bad, (k, scale, health, mode.value)
        if bad:
            assert np.array_equal(xc, xc_before), k                      # the step's update discarded
            assert abs(thrust.value - p.g / theta_hat) <= rtol * thrust.value
            assert np.allclose(torque, -p.c2 * x[10:13], rtol=rtol, atol=0), k
        for ctl, (T, G) in zip(ctls, outs):
            assert ctl.health.code == health and ctl.mode == MODES[mode.value], (k, ctl.backend)
            assert abs(T - thrust.value) <= rtol * abs(T) and np.allclose(G, torque, rtol=rtol, atol=1e-6 * rtol), k
            assert np.allclose(ctl.xc, xc, rtol=rtol, atol=1e-3 * rtol), k
    assert MODES[mode.value] == "law" and health == 0
