"""The vehicle (1a)-(1b).

p' = v,  v' = g zhat - (T/m) R(Q)^T zhat + b(t)                        (1a)
Q' = 1/2 [eta I + q^x; -q^T] omega,  J omega' = Gamma - omega^x J omega + d(t)  (1b)
Inertial frame with gravity along +z; thrust T >= 0 acts along -body z.
"""
from __future__ import annotations

import casadi as ca

from . import quaternion as quat
from ..layout import DIST, PLANT_PAR, X

__all__ = ["ZHAT", "plant_rhs"]

ZHAT = ca.DM([0, 0, 1])


def plant_rhs(x, thrust, torque, dist, plant_par):
    """x' of (1a)-(1b) for the layouts of layout.X, DIST, PLANT_PAR."""
    s = X.split(x)
    pp = PLANT_PAR.split(plant_par)
    dd = DIST.split(dist)
    Q, omega = s["q"], s["omega"]
    J = pp["J"]  # diagonal of the inertia matrix
    p_dot = s["v"]
    v_dot = pp["g"] * ZHAT - thrust / pp["m"] * (quat.rotation(Q).T @ ZHAT) + dd["b"]   # (1a)
    Q_dot = 0.5 * quat.kinematics_matrix(Q) @ omega                                     # (1b)
    omega_dot = (torque - ca.cross(omega, J * omega) + dd["d"]) / J                     # (1b)
    return ca.vertcat(p_dot, v_dot, Q_dot, omega_dot)
