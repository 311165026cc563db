"""The extraction map (63)-(68): thrust T, desired attitude Q_d and omega_d from F.

F = g zhat - theta_hat T R(Q_d)^T zhat (4) is inverted by
    T = ||F - g zhat|| / theta_hat                                        (63)
    eta_d = sqrt(1/2 + (g - F3) / (2 ||F - g zhat||)),
    q_d = (F2, -F1, 0) / (2 ||F - g zhat|| eta_d)                          (64)
well defined while F != g zhat (65); the saturation |F_i| < Um < g of (9)
keeps ||F - g zhat|| >= g - Um > 0 and eta_d >= 1/sqrt(2).

omega_d is not taken from the printed Xi(F) (68): it is the exact Jacobian of
Q_d(F) carried along F' = w, omega_d = 2 E(Q_d)^T (dQ_d/dF) F'  (so Xi(F) =
2 E(Q_d)^T dQ_d/dF, to be compared with (68) by the verifier).
"""
from __future__ import annotations

import casadi as ca

from .quaternion import kinematics_matrix

ZHAT = ca.DM([0, 0, 1])


def thrust(F, theta_hat, g):
    """T = ||F - g zhat|| / theta_hat (63)."""
    return ca.norm_2(F - g * ZHAT) / theta_hat


def desired_attitude(F, g):
    """Q_d = (q_d, eta_d) of (64)."""
    ell1 = ca.norm_2(F - g * ZHAT)
    eta_d = ca.sqrt(0.5 + (g - F[2]) / (2 * ell1))
    q_d = ca.vertcat(F[1], -F[0], 0) / (2 * ell1 * eta_d)
    return ca.vertcat(q_d, eta_d)


def _build_xi():
    F = ca.SX.sym("F", 3)
    g = ca.SX.sym("g")
    Qd = desired_attitude(F, g)
    Xi = 2 * kinematics_matrix(Qd).T @ ca.jacobian(Qd, F)
    return ca.Function("Xi", [F, g], [Xi], ["F", "g"], ["Xi"])


_XI = _build_xi()


def Xi(F, g):
    """Xi(F) = 2 E(Q_d)^T dQ_d/dF, the exact Jacobian form of (66)-(68)."""
    return _XI(F, g)


def omega_d(F, F_dot, g):
    """omega_d = Xi(F) F' (66), F' = w by (9)-(10)."""
    return Xi(F, g) @ F_dot
