"""The flight-stack glue of examples/crazyflie/ and examples/px4/: the frame conversions in C
equal tpv_sym.flight.frames, the Crazyflie out-of-tree controller feeds the float build as
tpv_sym does and holds its command between samples, the PX4 setpoints are normalized and
clipped as documented, and both compile warning-free for the host and for Cortex-M4F."""
import ctypes
import importlib.util
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

from c_build import ROOT
from conftest import random_unit_quaternions
from float_build import GEN_FLOAT, SampledStep, compile_float_shared, gcc_available
from tpv_sym.flight import frames

pytestmark = pytest.mark.skipif(not gcc_available(), reason="gcc not installed")
CF, PX4 = ROOT / "examples" / "crazyflie", ROOT / "examples" / "px4"
ARM_GCC = shutil.which("arm-none-eabi-gcc")
M4 = ["-mcpu=cortex-m4", "-mthumb", "-mfloat-abi=hard", "-mfpu=fpv4-sp-d16", "-fno-math-errno"]
# the firmware's -Os -Werror with gnu11 (its anonymous unions), and the float build's own checks
CF_FLAGS = ["-std=gnu11", "-Os", "-Wall", "-Wextra", "-Werror", "-Wdouble-promotion", "-Wconversion",
            "-ffp-contract=off"]
PX4_FLAGS = ["-std=c99", "-Os", "-Wall", "-Wextra", "-Wpedantic", "-Werror", "-Wdouble-promotion", "-Wconversion",
             "-ffp-contract=off"]
CF_INC = ["-I", str(CF / "standin"), "-I", str(CF), "-I", str(GEN_FLOAT)]
F = ctypes.POINTER(ctypes.c_float)


def run(cmd):
    p = subprocess.run([str(c) for c in cmd], capture_output=True, text=True)
    assert p.returncode == 0 and p.stderr == "", f"{' '.join(map(str, cmd))}\n{p.stderr}"


def fptr(a):
    return a.ctypes.data_as(F)


def f32(*shape):
    return np.zeros(shape, np.float32)


def test_crazyflie_params_header_is_fresh():
    spec = importlib.util.spec_from_file_location("make_params", CF / "make_params.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    assert (CF / "tpv_crazyflie_params.h").read_text() == mod.header(), \
        "examples/crazyflie/tpv_crazyflie_params.h is stale; run: python examples/crazyflie/make_params.py"


@pytest.fixture(scope="module")
def cf_lib(tmp_path_factory):
    """The Crazyflie frames and controller on the host, with a harness that fills the firmware's
    structs from arrays and returns the control_t."""
    d = tmp_path_factory.mktemp("cf")
    (d / "harness.c").write_text("""
#include "controller.h"
#include "tpv_cf_frames.h"
void h_state(const float *p, const float *v, const float *pd, const float *vd, const float *q, const float *g,
             float *x) { tpv_cf_state(p, v, pd, vd, q, g, x); }
void h_ref(const float *a, const float *j, float yaw, float yaw_rate, float *ref) {
  tpv_cf_reference(a, j, yaw, yaw_rate, ref); }
void h_torque(const float *g, float *out) { tpv_cf_torque_to_flu(g, out); }
/* in[0..2] p, [3..5] v, [6..9] q xyzw, [10..12] gyro deg/s, [13..15] p_d, [16..18] v_d, [19..21] a_d,
   [22..24] j_d, [25] yaw deg, [26] yaw rate deg/s; out = thrustSi, torque[3], controlMode */
void h_control(const float *in, int position_mode, unsigned tick, float *out) {
  state_t s = {0}; sensorData_t sens = {0}; setpoint_t sp = {0}; control_t c = {0};
  s.position.x = in[0]; s.position.y = in[1]; s.position.z = in[2];
  s.velocity.x = in[3]; s.velocity.y = in[4]; s.velocity.z = in[5];
  s.attitudeQuaternion.x = in[6]; s.attitudeQuaternion.y = in[7]; s.attitudeQuaternion.z = in[8];
  s.attitudeQuaternion.w = in[9];
  sens.gyro.x = in[10]; sens.gyro.y = in[11]; sens.gyro.z = in[12];
  sp.position.x = in[13]; sp.position.y = in[14]; sp.position.z = in[15];
  sp.velocity.x = in[16]; sp.velocity.y = in[17]; sp.velocity.z = in[18];
  sp.acceleration.x = in[19]; sp.acceleration.y = in[20]; sp.acceleration.z = in[21];
  sp.jerk.x = in[22]; sp.jerk.y = in[23]; sp.jerk.z = in[24];
  sp.attitude.yaw = in[25]; sp.attitudeRate.yaw = in[26];
  sp.mode.x = sp.mode.y = sp.mode.z = position_mode ? modeAbs : modeDisable;
  controllerOutOfTree(&c, &sp, &sens, &s, tick);
  out[0] = c.thrustSi; out[1] = c.torque[0]; out[2] = c.torque[1]; out[3] = c.torque[2];
  out[4] = (float)c.controlMode;
}
""")
    lib = d / "libcf.so"
    run(["gcc", *CF_FLAGS, "-fPIC", "-shared", *CF_INC, d / "harness.c", CF / "tpv_oot_controller.c",
         GEN_FLOAT / "tpv_sampled.c", GEN_FLOAT / "tpv_supervisor.c", "-o", lib, "-lm"])
    return ctypes.CDLL(str(lib))


def random_cf_inputs(rng, n):
    return (rng.uniform(-3, 3, (n, 3)), rng.uniform(-2, 2, (n, 3)), rng.uniform(-3, 3, (n, 3)),
            rng.uniform(-2, 2, (n, 3)), random_unit_quaternions(rng, n) * rng.choice([-1, 1], (n, 1)),
            rng.uniform(-300, 300, (n, 3)))


def test_crazyflie_frames_equal_tpv_sym_frames(cf_lib):
    rng = np.random.default_rng(5)
    for p, v, pd, vd, q, gyro in zip(*random_cf_inputs(rng, 200)):
        x = f32(13)
        args = [np.array(a, np.float32) for a in (p, v, pd, vd, q, gyro)]
        cf_lib.h_state(*map(fptr, args), fptr(x))
        a32 = [a.astype(float) for a in args]
        want = frames.state_from_zup(a32[0] - a32[2], a32[1] - a32[3], a32[4], np.deg2rad(a32[5]), world="nwu")
        assert np.allclose(x, want, rtol=1e-6, atol=1e-6), (x, want)
        a_d, j_d, yaw, yaw_rate = rng.uniform(-5, 5, 3), rng.uniform(-5, 5, 3), rng.uniform(-180, 180), rng.uniform(-90, 90)
        ref = f32(15)
        cf_lib.h_ref(fptr(np.float32(a_d)), fptr(np.float32(j_d)), ctypes.c_float(yaw), ctypes.c_float(yaw_rate),
                     fptr(ref))
        want = frames.ref_from_zup(np.zeros(3), np.zeros(3), a_d, j_d, world="nwu", yaw=np.deg2rad(yaw),
                                   yaw_dot=np.deg2rad(yaw_rate))
        assert np.allclose(ref, want, rtol=1e-6, atol=1e-6), (ref, want)
        g, out = np.float32(rng.uniform(-1, 1, 3)), f32(3)
        cf_lib.h_torque(fptr(g), fptr(out))
        assert np.allclose(out, frames.frd_to_flu(g.astype(float)), rtol=0, atol=0)


def test_crazyflie_self_test_checks_the_parameters(cf_lib):
    """controllerOutOfTreeTest returned true whatever tpv_cf_par held; now tpv_par_check's verdict
    (true for the committed header, whose values come from a validated Params)."""
    cf_lib.controllerOutOfTreeTest.restype = ctypes.c_bool
    assert cf_lib.controllerOutOfTreeTest() is True


def test_crazyflie_controller_feeds_the_float_build_and_holds(cf_lib, tmp_path):
    """Tick 0: the command is tpv_sampled_step's on the converted state (bit for bit, the same float
    code) with the torque in FLU; tick 1: held; non-position setpoints: zero and xc reset."""
    from tpv_sym.params import Params
    spec = importlib.util.spec_from_file_location("make_params", CF / "make_params.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    P = Params.for_vehicle(**mod.VEHICLE)
    step = SampledStep(compile_float_shared(tmp_path), np.float32)
    cf_lib.controllerOutOfTreeInit()
    rng = np.random.default_rng(6)
    p, v, pd, vd, q, gyro = (a[0] for a in random_cf_inputs(rng, 1))
    p, pd = pd + rng.uniform(-0.05, 0.05, 3), pd                     # near the setpoint: health OK
    v, q, gyro = vd + rng.uniform(-0.1, 0.1, 3), np.r_[0.02, -0.03, 0.1, 1.0] / np.linalg.norm([0.02, 0.03, 0.1, 1]), gyro / 30
    a_d, j_d = rng.uniform(-1, 1, 3), rng.uniform(-1, 1, 3)
    inp = np.float32(np.r_[p, v, q, gyro, pd, vd, a_d, j_d, 10.0, 5.0])
    out0, out1, out2 = f32(5), f32(5), f32(5)
    cf_lib.h_control(fptr(inp), 1, 0, fptr(out0))
    x, ref = f32(13), f32(15)
    cf_lib.h_state(*[fptr(inp[i:j]) for i, j in ((0, 3), (3, 6), (13, 16), (16, 19), (6, 10), (10, 13))], fptr(x))
    cf_lib.h_ref(fptr(inp[19:22]), fptr(inp[22:25]), ctypes.c_float(inp[25]), ctypes.c_float(inp[26]), fptr(ref))
    h, T, G, xc1, _ = step(x, P.xc0(), ref, P.controller_vector(), np.float32(1 / 500))
    assert h == 0 and out0[4] == 1                                    # controlModeForceTorque
    assert out0[0] == np.float32(T) and np.array_equal(out0[1:4], np.float32(frames.frd_to_flu(G)))
    inp2 = inp.copy()
    inp2[0] += 0.5                                                    # changed state, odd tick: held
    cf_lib.h_control(fptr(inp2), 1, 1, fptr(out1))
    assert np.array_equal(out1, out0)
    cf_lib.h_control(fptr(inp), 0, 2, fptr(out2))                     # position mode off
    assert np.array_equal(out2[:4], np.zeros(4)) and out2[4] == 1
    cf_lib.h_control(fptr(inp), 1, 2, fptr(out2))                     # xc was reset: the first command again
    assert np.array_equal(out2, out0)


def test_crazyflie_controller_holds_through_a_non_finite_state_and_resumes(cf_lib):
    """A NaN position: the supervisor's hold (mode 2, finite thrust near hover, torque finite), the
    law again (mode 0, health OK) at the next sample with a finite state."""
    cf_lib.controllerOutOfTreeInit()
    q = np.r_[0.02, -0.03, 0.1, 1.0] / np.linalg.norm([0.02, 0.03, 0.1, 1])
    inp = np.float32(np.r_[0.01, 0.02, 0.5, 0, 0, 0, q, 0, 0, 0, 0, 0, 0.5, np.zeros(12), 0, 0])
    out = f32(5)
    cf_lib.h_control(fptr(inp), 1, 0, fptr(out))
    assert cf_lib.tpv_cf_health() == 0 and cf_lib.tpv_cf_mode() == 0
    bad = inp.copy()
    bad[0] = np.nan
    cf_lib.h_control(fptr(bad), 1, 2, fptr(out))
    assert cf_lib.tpv_cf_health() == 5 and cf_lib.tpv_cf_mode() == 2
    assert np.all(np.isfinite(out)) and 0.2 < out[0] < 0.4             # about the 30 g vehicle's weight
    cf_lib.h_control(fptr(inp), 1, 4, fptr(out))
    assert cf_lib.tpv_cf_health() == 0 and cf_lib.tpv_cf_mode() == 0 and np.all(np.isfinite(out))


@pytest.mark.skipif(ARM_GCC is None, reason="arm-none-eabi-gcc not installed")
def test_crazyflie_controller_compiles_for_cortex_m4(tmp_path):
    obj = tmp_path / "oot.o"
    run([ARM_GCC, *M4, *CF_FLAGS, *CF_INC, "-c", CF / "tpv_oot_controller.c", "-o", obj])
    run([ARM_GCC, *M4, *CF_FLAGS, "-c", GEN_FLOAT / "tpv_sampled.c", "-o", tmp_path / "s.o"])
    run([ARM_GCC, *M4, *CF_FLAGS, "-c", GEN_FLOAT / "tpv_supervisor.c", "-o", tmp_path / "v.o"])
    nm = subprocess.run(["arm-none-eabi-nm", obj, tmp_path / "s.o", tmp_path / "v.o"], capture_output=True,
                        text=True).stdout
    assert " T controllerOutOfTree\n" in nm and " T controllerOutOfTreeInit\n" in nm and "__aeabi_d" not in nm
    assert " U tpv_supervised_step\n" in nm and " T tpv_supervised_step\n" in nm


@pytest.fixture(scope="module")
def px4_lib(tmp_path_factory):
    lib = tmp_path_factory.mktemp("px4") / "libpx4.so"
    run(["gcc", *PX4_FLAGS, "-fPIC", "-shared", "-I", GEN_FLOAT, PX4 / "tpv_px4.c", "-o", lib, "-lm"])
    return ctypes.CDLL(str(lib))


def test_px4_state_and_reference_equal_tpv_sym_frames(px4_lib):
    rng = np.random.default_rng(7)
    for p, v, ps, vs, q, w in zip(*random_cf_inputs(rng, 200)):
        q_wxyz = np.float32(frames.xyzw_to_wxyz(q))
        args = [np.float32(a) for a in (p, v, ps, vs)] + [q_wxyz, np.float32(w)]
        x = f32(13)
        px4_lib.tpv_px4_state(*map(fptr, args), fptr(x))
        a = [b.astype(float) for b in args]
        want = frames.state_from_ned(a[0] - a[2], a[1] - a[3], a[4], a[5])
        assert np.allclose(x, want, rtol=1e-6, atol=1e-6)
    ref = f32(15)
    px4_lib.tpv_px4_reference(fptr(np.float32([1, 2, 3])), fptr(np.float32([4, 5, 6])), ctypes.c_float(0.5),
                              ctypes.c_float(0.25), fptr(ref))
    assert np.array_equal(ref, np.float32([0, 0, 0, 0, 0, 0, 1, 2, 3, 4, 5, 6, 0.5, 0.25, 0]))


def test_px4_setpoints_normalized_and_clipped(px4_lib):
    px4_lib.tpv_px4_setpoints.argtypes = [ctypes.c_float, F, ctypes.c_float, F, F, F]
    mx = np.float32([0.2, 0.2, 0.05])

    def sp(T, G, max_T=10.0, max_G=mx):
        th, tq = f32(3), f32(3)
        bits = px4_lib.tpv_px4_setpoints(T, fptr(np.float32(G)), max_T, fptr(np.float32(max_G)), fptr(th), fptr(tq))
        return bits, th, tq
    bits, th, tq = sp(4.0, [0.1, -0.05, 0.01])
    assert bits == 0 and np.allclose(th, [0, 0, -0.4]) and np.allclose(tq, [0.5, -0.25, 0.2])
    bits, th, tq = sp(12.0, [0.3, -0.05, -0.1])
    assert bits == 3 and th[2] == -1 and tq[0] == 1 and tq[2] == -1
    bits, th, _ = sp(-1.0, [0, 0, 0])
    assert bits == 1 and th[2] == 0                                   # no reverse thrust
    bits, th, tq = sp(4.0, [0, 0, 0], max_T=0.0, max_G=[0.2, -1, 0.05])
    assert bits == 3 and np.isnan(th[2]) and np.isnan(tq[1]) and not np.isnan(tq[0])


def test_px4_step_is_the_pieces_with_the_supervisor(tmp_path):
    """tpv_px4_step equals tpv_px4_state, tpv_px4_reference, tpv_supervised_step and
    tpv_px4_setpoints called one by one (bit for bit, one library), through a start at 4 m/s over
    the setpoint (F at its limit: mode saturated), a NaN position (hold) and back to the law."""
    from tpv_sym.params import Params
    lib = tmp_path / "libpx4step.so"
    run(["gcc", *PX4_FLAGS, "-fPIC", "-shared", "-I", GEN_FLOAT, PX4 / "tpv_px4.c", PX4 / "tpv_px4_step.c",
         GEN_FLOAT / "tpv_sampled.c", GEN_FLOAT / "tpv_supervisor.c", "-o", lib, "-lm"])
    px4 = ctypes.CDLL(str(lib))
    P = Params.for_vehicle(0.5, 0.2, (3.65e-3, 3.68e-3, 7.03e-3), 2.5 * 0.5 * 9.81, 500.0)
    par, xc0 = np.float32(P.controller_vector()), np.float32(P.xc0())
    xc_a, xc_b = xc0.copy(), xc0.copy()
    mx_T, mx_G = np.float32(2.5 * 0.5 * 9.81), np.float32([0.3, 0.3, 0.05])
    I = ctypes.c_int
    px4.tpv_px4_step.argtypes = [F] * 8 + [ctypes.c_float] * 2 + [F] * 3 + [ctypes.c_float, ctypes.c_float] + [F] * 3 \
        + [ctypes.POINTER(I)]
    px4.tpv_px4_reference.argtypes = [F, F, ctypes.c_float, ctypes.c_float, F]
    px4.tpv_supervised_step.argtypes = [F] * 5 + [ctypes.c_float] + [F] * 3 + [ctypes.POINTER(I)]
    px4.tpv_px4_setpoints.argtypes = [ctypes.c_float, F, ctypes.c_float, F, F, F]
    zero, q = f32(3), np.float32([1, 0, 0, 0])
    modes = []
    for k in range(200):
        pos, vel = np.float32([0.1, -0.1, 0.0]), np.float32([4.0 if k < 50 else 0.0, 0.0, 0.0])
        if k == 120:
            pos[0] = np.nan
        th_a, tq_a, mode_a = f32(3), f32(3), I(-1)
        h_a = px4.tpv_px4_step(fptr(pos), fptr(vel), fptr(q), fptr(zero), fptr(zero), fptr(zero), fptr(zero),
                               fptr(zero), 0.0, 0.0, fptr(xc_a), fptr(par), fptr(xc0), np.float32(1 / 500), mx_T,
                               fptr(mx_G), fptr(th_a), fptr(tq_a), ctypes.byref(mode_a))
        x, ref, T, G, th_b, tq_b, mode_b = f32(13), f32(15), ctypes.c_float(0), f32(3), f32(3), f32(3), I(-1)
        px4.tpv_px4_state(fptr(pos), fptr(vel), fptr(zero), fptr(zero), fptr(q), fptr(zero), fptr(x))
        px4.tpv_px4_reference(fptr(zero), fptr(zero), 0.0, 0.0, fptr(ref))
        h_b = px4.tpv_supervised_step(fptr(x), fptr(xc_b), fptr(ref), fptr(par), fptr(xc0), np.float32(1 / 500),
                                      ctypes.byref(T), fptr(G), None, ctypes.byref(mode_b))
        px4.tpv_px4_setpoints(T, fptr(G), mx_T, fptr(mx_G), fptr(th_b), fptr(tq_b))
        assert (h_a, mode_a.value) == (h_b, mode_b.value), k
        assert np.array_equal(th_a, th_b) and np.array_equal(tq_a, tq_b) and np.array_equal(xc_a, xc_b), k
        assert np.all(np.isfinite(th_a)) and np.all(np.isfinite(tq_a)), k
        modes.append(mode_a.value)
    assert 1 in modes[:50] and modes[120] == 2 and modes[121] == 0


@pytest.mark.skipif(ARM_GCC is None, reason="arm-none-eabi-gcc not installed")
def test_px4_helper_compiles_for_cortex_m4(tmp_path):
    run([ARM_GCC, *M4, *PX4_FLAGS, "-I", GEN_FLOAT, "-c", PX4 / "tpv_px4.c", "-o", tmp_path / "px4.o"])
    run([ARM_GCC, *M4, *PX4_FLAGS, "-I", GEN_FLOAT, "-c", PX4 / "tpv_px4_step.c", "-o", tmp_path / "step.o"])
    nm = subprocess.run(["arm-none-eabi-nm", tmp_path / "px4.o", tmp_path / "step.o"], capture_output=True,
                        text=True).stdout
    assert "__aeabi_d" not in nm and " T tpv_px4_setpoints\n" in nm and " T tpv_px4_step\n" in nm
