"""tpv_sym.flight.frames against scipy's rotations and an independent ENU/FLU rigid-body model."""
import casadi as ca
import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.spatial.transform import Rotation

from tpv_sym.flight import frames
from tpv_sym.model import quaternion as quat
from tpv_sym.model.closed_loop import plant_function

from conftest import random_unit_quaternions


def test_nwu_attitude_map_is_N_R_N():
    rng = np.random.default_rng(2)
    for q in random_unit_quaternions(rng, 20):
        R = Rotation.from_quat(q).as_matrix()
        Q = frames.quat_zup_to_paper(q, "nwu")
        assert np.allclose(Rotation.from_quat(Q).as_matrix(), frames.N_FLU_FRD @ R @ frames.N_FLU_FRD, atol=1e-12)
        back = frames.quat_paper_to_zup(Q, "nwu")
        assert np.allclose(back, q if q[3] >= 0 else -q, atol=1e-12)
    with pytest.raises(Exception, match="world"):
        frames.world_to_paper([1, 2, 3], "xyz")


def test_attitude_map_is_M_R_N():
    rng = np.random.default_rng(1)
    for q in random_unit_quaternions(rng, 50):
        Q = frames.quat_enu_flu_to_ned_frd(q)
        R_enu = Rotation.from_quat(q).as_matrix()                 # FLU -> ENU (RotorPy's convention)
        R_paper = np.array(quat.rotation(ca.DM(Q)))              # the package's own R(Q): NED -> FRD
        assert np.allclose(R_paper.T, frames.M_ENU_NED @ R_enu @ frames.N_FLU_FRD, atol=1e-12)
        assert np.allclose(frames.rotation_inertial_to_body(Q), R_paper, atol=1e-12)
        assert np.allclose(Rotation.from_quat(Q).as_matrix(), R_paper.T, atol=1e-12)   # scipy order = paper order
        back = frames.quat_ned_frd_to_enu_flu(Q)
        assert np.allclose(back, q if q[3] >= 0 else -q, atol=1e-12)
        assert np.allclose(frames.wxyz_to_xyzw(frames.xyzw_to_wxyz(Q)), Q)


def test_hover_and_yaw():
    # level, nose east in ENU (yaw 0): thrust up; in NED the body points east: yaw pi/2 about down
    Q = frames.quat_enu_flu_to_ned_frd([0, 0, 0, 1])
    R_b2i = Rotation.from_quat(Q).as_matrix()
    assert np.allclose(R_b2i @ [0, 0, -1], [0, 0, -1])           # thrust (-body z) points up (-z NED)
    assert np.allclose(R_b2i @ [1, 0, 0], [0, 1, 0])             # nose east
    for psi in (0.0, 0.4, -2.0):
        q = Rotation.from_euler("z", psi).as_quat()
        for world in ("enu", "nwu"):
            yaw_ned = Rotation.from_quat(frames.quat_zup_to_paper(q, world)).as_euler("ZYX")[0]
            assert np.isclose(np.angle(np.exp(1j * (yaw_ned - frames.yaw_zup_to_paper(psi, world)))), 0, atol=1e-12)
    assert np.allclose(frames.quat_zup_to_paper([0, 0, 0, 1], "nwu"), [0, 0, 0, 1])   # yaw 0 = the identity


def _enu_rigid_body(m, J, g, thrust, moment):
    """Independent Newton-Euler model in ENU/FLU: m v' = -m g z + R (0, 0, T), J w' = tau - w x J w,
    q' = 1/2 q (x) (w, 0), quaternions (x, y, z, w) as scipy/RotorPy."""
    def rhs(t, s):
        v, q, w = s[3:6], s[6:10], s[10:13]
        R = Rotation.from_quat(q).as_matrix()
        a = np.array([0, 0, -g]) + R @ np.array([0, 0, thrust(t)]) / m
        wq = np.r_[w, 0.0]
        qdot = 0.5 * np.r_[q[3] * wq[:3] + np.cross(q[:3], wq[:3]), -q[:3] @ wq[:3]]
        wdot = (moment(t) - np.cross(w, J * w)) / J
        return np.r_[v, a, qdot, wdot]
    return rhs


@pytest.mark.parametrize("world", ["enu", "nwu"])
def test_same_motion_in_both_frames(world):
    """A tumbling flight with time-varying thrust and moments, integrated in ENU/FLU by the model
    above and in the paper's frame by tpv_sym's plant (1a)-(1b); frames.state_from_enu maps one
    onto the other along the whole path."""
    m, J, g = 0.5, np.array([3.65e-3, 3.68e-3, 7.03e-3]), 9.81
    thrust = lambda t: m * g * (1.0 + 0.3 * np.sin(2 * t))                       # noqa: E731
    moment = lambda t: 1e-3 * np.array([np.sin(3 * t), np.cos(2 * t), 0.5 * np.sin(t)])  # noqa: E731
    rng = np.random.default_rng(4)
    q0 = random_unit_quaternions(rng, 1)[0]
    s0 = np.r_[[0.3, -1.0, 2.0], [0.5, 0.2, -0.1], q0, [0.4, -0.3, 1.0]]
    t_eval = np.linspace(0, 3, 31)
    enu = solve_ivp(_enu_rigid_body(m, J, g, thrust, moment), (0, 3), s0, t_eval=t_eval, rtol=1e-11, atol=1e-12)
    plant = plant_function()
    pp = np.r_[m, J, g]

    def paper_rhs(t, x):
        tau_frd = frames.flu_to_frd(moment(t))
        return np.asarray(plant(x, thrust(t), tau_frd, np.zeros(6), pp)).ravel()
    x0 = frames.state_from_zup(s0[:3], s0[3:6], s0[6:10], s0[10:13], world)
    ned = solve_ivp(paper_rhs, (0, 3), x0, t_eval=t_eval, rtol=1e-11, atol=1e-12)
    assert np.max(np.abs(enu.y[:3] - enu.y[:3, :1])) > 1.0               # it moved (and fell/climbed)
    for k in range(len(t_eval)):
        s = enu.y[:, k]
        xk = frames.state_from_zup(s[:3], s[3:6], s[6:10] / np.linalg.norm(s[6:10]), s[10:13], world)
        xn = ned.y[:, k]
        xn_q = xn[6:10] * np.sign(xn[9])
        assert np.allclose(xk[:6], xn[:6], atol=1e-7), k
        assert np.allclose(xk[6:10], xn_q, atol=1e-7), k
        assert np.allclose(xk[10:], xn[10:], atol=1e-7), k
        p, v, q, w = frames.state_to_zup(xn, world)
        assert np.allclose(p, s[:3], atol=1e-7) and np.allclose(w, s[10:13], atol=1e-7)


def test_px4_state_and_reference():
    Q = np.array([0.1, -0.2, 0.3, 0.9])
    Q /= np.linalg.norm(Q)
    x = frames.state_from_ned([1, 2, 3], [0, 0, 1], frames.xyzw_to_wxyz(Q), [0.1, 0.2, 0.3])
    assert np.allclose(x[6:10], Q) and np.allclose(x[:3], [1, 2, 3])
    ref = frames.ref_from_enu([1, 2, 3], [4, 5, 6], [7, 8, 9], [1, 1, 1])
    assert np.allclose(ref, [2, 1, -3, 5, 4, -6, 8, 7, -9, 1, 1, -1, 0, 0, 0])   # psi_d entries 0 without a yaw
    T, tau = frames.command_to_flu(2.0, [1.0, 2.0, 3.0])
    assert T == 2.0 and np.allclose(tau, [1, -2, -3])
    with pytest.raises(Exception):
        frames.quat_product([1, 0, 0], [0, 0, 0, 1])
