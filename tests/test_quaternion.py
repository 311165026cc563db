"""Quaternion algebra and kinematics (Sec. 2.1, (1b)) against facts of SO(3)."""
import casadi as ca
import numpy as np

from tpv_sym.model import quaternion as quat
from tpv_sym.model.closed_loop import plant_function
from tpv_sym.layout import NDIST, X

from conftest import random_unit_quaternions


def R(q):
    return np.array(ca.DM(quat.rotation(ca.DM(q))))


def test_rotation_orthogonal_det_one():
    for q in random_unit_quaternions(np.random.default_rng(0), 200):
        M = R(q)
        assert np.allclose(M @ M.T, np.eye(3), atol=1e-14)
        assert abs(np.linalg.det(M) - 1) < 1e-14


def test_rotation_is_inertial_to_body_and_product_composes():
    rng = np.random.default_rng(1)
    for a, b in zip(random_unit_quaternions(rng, 50), random_unit_quaternions(rng, 50)):
        ab = np.array(ca.DM(quat.product(ca.DM(a), ca.DM(b)))).ravel()
        # R(Q (.) P) = R(P) R(Q) for this product (frames compose right to left)
        assert np.allclose(R(ab), R(b) @ R(a), atol=1e-14)
        qt = np.array(ca.DM(quat.product(quat.inverse(ca.DM(b)), ca.DM(a)))).ravel()
        assert np.allclose(R(qt), R(a) @ R(b).T, atol=1e-14)   # R(Q_tilde) = R(Q) R(Q_d)^T
        ident = np.array(ca.DM(quat.product(quat.inverse(ca.DM(a)), ca.DM(a)))).ravel()
        assert np.allclose(ident, [0, 0, 0, 1], atol=1e-15)


def test_rotation_about_z_matches_passive_convention():
    th = 0.3   # Q = (sin(th/2) z, cos(th/2)): body frame rotated by +th about z
    M = R([0, 0, np.sin(th / 2), np.cos(th / 2)])
    e1 = np.array([np.cos(th), np.sin(th), 0])   # body x axis in inertial coordinates
    assert np.allclose(M @ e1, [1, 0, 0], atol=1e-15)


def test_kinematics_give_R_dot_equal_minus_omega_cross_R():
    Q = ca.SX.sym("Q", 4)
    w = ca.SX.sym("w", 3)
    Rs = quat.rotation(Q)
    Q_dot = 0.5 * quat.kinematics_matrix(Q) @ w                       # (1b)
    R_dot = ca.reshape(ca.jtimes(ca.vec(Rs), Q, Q_dot), 3, 3)
    f = ca.Function("res", [Q, w], [R_dot + quat.skew(w) @ Rs])
    rng = np.random.default_rng(2)
    for q in random_unit_quaternions(rng, 100):
        assert np.abs(np.array(f(q, rng.normal(size=3)))).max() < 1e-13


def test_kinematics_matrix_is_isometry():
    for q in random_unit_quaternions(np.random.default_rng(3), 50):
        E = np.array(ca.DM(quat.kinematics_matrix(ca.DM(q))))
        assert np.allclose(E.T @ E, np.eye(3), atol=1e-14)


def test_plant_conserves_quaternion_norm():
    """d/dt ||Q||^2 = 2 Q^T Q' = 0 by (1b), symbolically and along a CVODES run."""
    x = ca.SX.sym("x", 13)
    f = plant_function()
    xd = f(x, 1.0, ca.DM([0.1, -0.2, 0.05]), ca.DM.zeros(NDIST), ca.DM([0.1, 0.25, 0.15, 0.3, 9.8]))
    q, qd = x[X.slice("q")], xd[X.slice("q")]
    g = ca.Function("g", [x], [ca.dot(q, qd)])
    rng = np.random.default_rng(4)
    for _ in range(50):
        assert abs(float(g(rng.normal(size=13)))) < 1e-13   # zero even off the unit sphere
    I = ca.integrator("I", "cvodes", {"x": x, "ode": xd}, 0, 5.0, {"abstol": 1e-11, "reltol": 1e-11, "max_num_steps": 100000})
    x0 = np.r_[0, 0, 0, 0, 0, 0, random_unit_quaternions(rng, 1)[0], 1.0, -2.0, 0.5]
    xf = np.array(I(x0=x0)["xf"]).ravel()
    assert abs(np.linalg.norm(xf[X.slice("q")]) - 1) < 1e-9
