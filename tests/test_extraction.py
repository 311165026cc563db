"""Extraction (63)-(64) inverts (4); omega_d from the exact Jacobian (66) matches finite differences."""
import casadi as ca
import numpy as np

from tpv_sym.model import quaternion as quat
from tpv_sym.model.extraction import Xi, desired_attitude, thrust
from tpv_sym.params import Params
from tpv_sym.sim.run import simulate

G, UM = 9.8, 9.5


def test_extraction_inverts_virtual_control():
    """theta_hat T R(Q_d)^T zhat = g zhat - F, with Q_d unit and eta_d >= 1/sqrt(2)."""
    rng = np.random.default_rng(0)
    for _ in range(500):
        F = rng.uniform(-UM, UM, 3)
        th = rng.uniform(5.9, 14.1)
        T = float(thrust(ca.DM(F), th, G))
        Qd = ca.DM(desired_attitude(ca.DM(F), G))
        Rd = np.array(quat.rotation(Qd))
        assert np.allclose(th * T * Rd.T @ [0, 0, 1], np.array([0, 0, G]) - F, atol=1e-13)
        q = np.array(Qd).ravel()
        assert abs(np.linalg.norm(q) - 1) < 1e-15 and q[3] >= 1 / np.sqrt(2) - 1e-15 and q[2] == 0


def test_xi_is_jacobian_of_desired_attitude():
    """Xi(F) dF = 2 E(Q_d)^T (Q_d(F + dF) - Q_d(F - dF)) / 2 for small dF."""
    rng = np.random.default_rng(1)
    for _ in range(100):
        F, dF = rng.uniform(-UM, UM, 3), rng.normal(size=3)
        h = 1e-6
        Qp = np.array(desired_attitude(ca.DM(F + h * dF), G)).ravel()
        Qm = np.array(desired_attitude(ca.DM(F - h * dF), G)).ravel()
        E = np.array(quat.kinematics_matrix(desired_attitude(ca.DM(F), G)))
        fd = 2 * E.T @ (Qp - Qm) / (2 * h)
        assert np.allclose(np.array(Xi(ca.DM(F), G)) @ dF, fd, atol=1e-7)


def test_omega_d_matches_finite_difference_along_trajectory():
    """omega_d recorded along a closed-loop run = 2 E(Q_d)^T dQ_d/dt by central differences."""
    h = 1e-3
    r = simulate(Params(), t_final=3.0, dt=h, rtol=1e-10, atol=1e-10)
    Qd = r.Q_d
    dQ = (Qd[2:] - Qd[:-2]) / (2 * h)
    E = [np.array(quat.kinematics_matrix(ca.DM(q))) for q in Qd[1:-1]]
    w_fd = np.array([2 * e.T @ d for e, d in zip(E, dQ)])
    err = np.abs(w_fd - r.omega_d[1:-1]).max(axis=1)
    scale = np.abs(r.omega_d).max()
    assert scale > 0.5                      # a real transient, not a trivial constant
    assert np.median(err) < 1e-5 * scale    # O(h^2) truncation where omega_d is smooth
    assert err.max() < 2e-3 * scale         # the fast transients of the first second
