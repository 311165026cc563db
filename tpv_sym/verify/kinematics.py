"""(1a)-(1b): the plant, quaternion kinematics and the rotation matrix."""
import casadi as ca

from ..model import quaternion as quat
from ..model.plant import ZHAT
from ..layout import X

__all__ = ["entries"]


def entries(ck):
    c = ck.ctx
    e, P = c.e, c.P
    xd = X.split(c.x_dot)
    yield ck.identity("1a", "p' = v, v' = g zhat - (T/m) R(Q)^T zhat + b (1a): the plant the verifier differentiates along",
                      ca.vertcat(xd["p"], xd["v"]),
                      ca.vertcat(c.s["v"], P["g"] * ZHAT - e["T"] / c.m * quat.rotation(c.s["q"]).T @ ZHAT + c.b))
    Q, w = c.s["q"], c.s["omega"]
    R = quat.rotation(Q)
    Q_dot = c.D(Q)
    yield ck.identity("1b", "d/dt ||Q||^2 = 0 along (1b): the unit norm is conserved",
                      c.D(ca.dot(Q, Q)), 0 * ca.dot(Q, Q))
    yield ck.identity("1b", "R(Q)' = -omega^x R(Q) for R(Q) = (eta^2 - q^T q) I + 2 q q^T - 2 eta q^x",
                      ca.reshape(ca.jtimes(ca.vec(R), Q, Q_dot), 3, 3), -quat.skew(w) @ R)
    E = quat.kinematics_matrix(Q)
    yield ck.identity("1b", "omega = 2 E(Q)^T Q' (E^T E = I on the unit sphere), used for omega_d",
                      2 * E.T @ Q_dot, w)
