"""Unit-quaternion algebra with the paper's conventions (Sec. 2.1).

Q = (q, eta): vector part q first, scalar eta last.  R(Q) maps the inertial
frame into the body frame, omega is the body angular velocity.  Every function
takes and returns CasADi expressions (SX/MX/DM), so they compose into the
symbolic blocks and also evaluate numerically.
"""
from __future__ import annotations

import casadi as ca

__all__ = ["skew", "vec", "scalar", "product", "inverse", "rotation", "kinematics_matrix"]


def skew(x):
    """x^x, the matrix with skew(x) @ y = x cross y (Sec. 2.1)."""
    return ca.vertcat(
        ca.horzcat(0, -x[2], x[1]),
        ca.horzcat(x[2], 0, -x[0]),
        ca.horzcat(-x[1], x[0], 0),
    )


def vec(Q):
    return Q[0:3]


def scalar(Q):
    return Q[3]


def product(Q, P):
    """Q (.) P = (q eta_P + p eta + q x p, eta eta_P - q^T p) (Sec. 2.1)."""
    q, eta = vec(Q), scalar(Q)
    p, eta_p = vec(P), scalar(P)
    return ca.vertcat(q * eta_p + p * eta + ca.cross(q, p), eta * eta_p - ca.dot(q, p))


def inverse(Q):
    """Q^-1 = (-q, eta) for a unit quaternion (Sec. 2.1)."""
    return ca.vertcat(-vec(Q), scalar(Q))


def rotation(Q):
    """R(Q) = (eta^2 - q^T q) I + 2 q q^T - 2 eta q^x, inertial -> body (Sec. 2.1)."""
    q, eta = vec(Q), scalar(Q)
    return (eta**2 - ca.dot(q, q)) * ca.DM.eye(3) + 2 * (q @ q.T) - 2 * eta * skew(q)


def kinematics_matrix(Q):
    """E(Q) = [eta I + q^x; -q^T], so that Q' = 1/2 E(Q) omega (1b).

    E(Q)^T E(Q) = I for a unit quaternion, hence omega = 2 E(Q)^T Q'.
    """
    q, eta = vec(Q), scalar(Q)
    return ca.vertcat(eta * ca.DM.eye(3) + skew(q), -q.T)
