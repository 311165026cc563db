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

Yaw reference (tpv_sym's extension, not in the paper; par ``yaw_tracking``,
default 0).  (64) has q_d3 = 0: Q_d is the tilt-only attitude that turns zhat
into the thrust direction, so the heading is whatever that tilt implies.  With
yaw_tracking = 1 the desired attitude is

    Q_d = Q_d^(64)(F) (.) Q_z(psi_d),   Q_z(psi) = (0, 0, sin(psi/2), cos(psi/2)),

a rotation by psi_d about the body thrust axis (right-multiplication: R(Q (.) P)
= R(P) R(Q), so R(Q_d)^T zhat = R(Q_d^(64))^T zhat and the thrust direction, T
(63) and the translational loop are unchanged).  The heading of an attitude Q is
defined as its twist about its own body z axis relative to the tilt-only
attitude with the same thrust axis (swing-twist decomposition),

    heading(Q) = 2 atan2(q_z, eta)  wrapped to (-pi, pi],

so heading(Q_d) = psi_d exactly; at zero tilt it is the usual yaw, the angle
from the inertial x axis to the body x axis about +z (with gravity along +z,
z points down: positive psi turns x towards y, as the NED yaw).  omega_d is the
angular velocity of Q_d, by the exact Jacobian through F and psi_d:
omega_d = 2 E(Q_d)^T (dQ_d/dF F' + dQ_d/dpsi psi_d'); by the product rule this
is R(Q_z(psi_d)) omega_d^(66) + psi_d' zhat, the closed form the law evaluates
(cheaper; the tests and the verifier check it against the Jacobian form and
check (41) along the closed loop with yaw on).  With yaw_tracking = 0 the law selects (64) and (66)
themselves, so it is the paper's law exactly whatever ref holds for psi_d.

The heading error is wrapped (wrapped_heading_reference): the law uses psi_d + 2 pi k with k
chosen so that psi_d + 2 pi k lies within pi of the state's twist angle 2 atan2(q_z, eta).
Q_z(psi + 2 pi) = -Q_z(psi), and the paper's attitude law drives eta_tilde to +1, so without
the wrap the sign of Q_d relative to the state quaternion was left to psi_d's representative:
a heading reference ramping past pi, against a state quaternion reported with eta >= 0,
turned the vehicle the long way round.  With it Q_d follows the sign of Q, the law is the same
for Q and -Q, and the vehicle turns by the shorter heading change.
"""
from __future__ import annotations

import casadi as ca
import numpy as np

from . import quaternion as quat
from .plant import ZHAT
from .quaternion import kinematics_matrix

__all__ = ["thrust", "desired_attitude", "Xi", "omega_d", "yaw_rotation", "desired_attitude_yaw",
           "heading", "omega_d_yaw_jacobian", "omega_d_yaw", "desired"]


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


# ---- yaw reference (extension, see the module docstring) --------------------

def yaw_rotation(psi):
    """Q_z(psi) = (0, 0, sin(psi/2), cos(psi/2)): rotation by psi about body z (the yaw extension
    turns Q_d of (64) by it)."""
    return ca.vertcat(0, 0, ca.sin(psi / 2), ca.cos(psi / 2))


def desired_attitude_yaw(F, g, psi_d):
    """Q_d = Q_d^(64)(F) (.) Q_z(psi_d): the extraction's attitude turned by psi_d about its thrust axis."""
    return quat.product(desired_attitude(F, g), yaw_rotation(psi_d))


def heading(Q):
    """The twist angle of Q about its body z axis, 2 atan2(q_z, eta) wrapped to (-pi, pi].

    Q = S (.) Q_z(psi) with S tilt-only (s_z = 0) gives heading(Q) = psi (mod 2 pi); Q and -Q
    give the same heading.  Undefined only at q_z = eta = 0 (thrust axis turned upside down).
    A NumPy array of quaternions (..., 4) gives a NumPy array of headings."""
    if isinstance(Q, np.ndarray):
        a = 2 * np.arctan2(Q[..., 2], Q[..., 3])
        return np.arctan2(np.sin(a), np.cos(a))
    a = 2 * ca.atan2(Q[2], Q[3])
    return ca.atan2(ca.sin(a), ca.cos(a))


def _build_xi_yaw():
    F = ca.SX.sym("F", 3)
    g = ca.SX.sym("g")
    psi = ca.SX.sym("psi")
    Qd = desired_attitude_yaw(F, g, psi)
    E2 = 2 * kinematics_matrix(Qd).T
    return ca.Function("Xi_yaw", [F, g, psi], [E2 @ ca.jacobian(Qd, F), E2 @ ca.jacobian(Qd, psi)],
                       ["F", "g", "psi"], ["Xi_F", "Xi_psi"])


_XI_YAW = _build_xi_yaw()


def omega_d_yaw_jacobian(F, F_dot, g, psi_d, psi_d_dot):
    """omega_d (66) = 2 E(Q_d)^T (dQ_d/dF F' + dQ_d/dpsi psi_d') for Q_d = desired_attitude_yaw: the exact
    Jacobian, the definition the law's closed form (omega_d_yaw) is checked against."""
    Xi_F, Xi_psi = _XI_YAW(F, g, psi_d)
    return Xi_F @ F_dot + Xi_psi * psi_d_dot


def _yaw_closed_form(F, F_dot, g, psi_d, psi_d_dot):
    """(Q_d, omega_d) of the yaw extension from (64), (66) and psi_d, psi_d'.

    Q_d^(64) = (a, b, 0, eta) and Q_z = (0, 0, S, C), S = sin(psi_d/2), C = cos(psi_d/2):
        Q_d = (a C + b S, b C - a S, eta S, eta C)                       (product, Sec. 2.1)
    and, differentiating Q_d = Q_d^(64) (.) Q_z by the product rule,
        omega_d = R(Q_z) omega_d^(66) + psi_d' zhat,  R(Q_z) = [[c, s, 0], [-s, c, 0], [0, 0, 1]],
    c = cos psi_d, s = sin psi_d.  Equal to omega_d_yaw_jacobian (tests, verifier); the whole
    controller takes 505 CasADi instructions with this form against 663 with the Jacobian form
    in the law and 467 without the extension."""
    Q0, w0 = desired_attitude(F, g), omega_d(F, F_dot, g)
    S, C = ca.sin(psi_d / 2), ca.cos(psi_d / 2)
    c, s = C * C - S * S, 2 * S * C
    Q1 = ca.vertcat(Q0[0] * C + Q0[1] * S, Q0[1] * C - Q0[0] * S, Q0[3] * S, Q0[3] * C)
    w1 = ca.vertcat(c * w0[0] + s * w0[1], c * w0[1] - s * w0[0], w0[2] + psi_d_dot)
    return Q0, w0, Q1, w1


def omega_d_yaw(F, F_dot, g, psi_d, psi_d_dot):
    """omega_d (66) of the yaw extension (closed form, equal to the exact Jacobian)."""
    return _yaw_closed_form(F, F_dot, g, psi_d, psi_d_dot)[3]


def twist_angle(Q):
    """2 atan2(q_z, eta) in (-2 pi, 2 pi], not wrapped: the twist of Q about its body z axis,
    which tells Q from -Q (they differ by 2 pi); ``heading`` is this angle wrapped."""
    return 2 * ca.atan2(Q[2], Q[3])


def wrapped_heading_reference(psi_d, Q):
    """psi_d + 2 pi k with the integer k that puts it within pi of twist_angle(Q) of the state.

    Q_z(psi + 2 pi) = -Q_z(psi): the representative of psi_d modulo 2 pi picks the sign of
    Q_d = Q_d^(64) (.) Q_z(psi_d).  The paper's attitude law is not invariant to Q_d -> -Q_d
    (it steers eta_tilde to +1, (50)), so with psi_d taken as given a heading reference
    that ramps past pi, read against a state quaternion kept with eta >= 0 (as simulators and
    estimators report it), made the law turn the long way round.  With this representative the
    heading error psi_d - twist_angle(Q) lies in [-pi, pi), Q_d follows the sign of Q (Q -> -Q
    gives Q_d -> -Q_d and the same Q_tilde, Gamma) and, where the tilts agree, eta_tilde =
    cos(heading error / 2) >= 0.  k is piecewise constant: omega_d and (41) are unchanged; Q_d
    jumps to its other sign only where the heading error crosses pi.  The law applies it as the
    sign (-1)^k of Q_d (heading_sign), exactly."""
    return psi_d - 2 * ca.pi * _wrap_turns(psi_d, Q)


def _wrap_turns(psi_d, Q):
    """The integer k of wrapped_heading_reference."""
    return ca.floor((psi_d - twist_angle(Q)) / (2 * ca.pi) + 0.5)


def heading_sign(psi_d, Q):
    """(-1)^k for the k of wrapped_heading_reference: Q_z(psi_d + 2 pi k) = (-1)^k Q_z(psi_d).  The law
    multiplies Q_d by it, which is exact (no rounding of 2 pi k enters the attitude)."""
    k = _wrap_turns(psi_d, Q)
    return 1 - 2 * (k - 2 * ca.floor(k / 2))


def desired(F, F_dot, g, psi_d, psi_d_dot, yaw_tracking, Q=None):
    """(Q_d, omega_d): (64), (66) when yaw_tracking = 0, the yaw extension when yaw_tracking = 1,
    with psi_d wrapped against the state attitude ``Q`` (wrapped_heading_reference) when given.

    Off, psi_d and psi_d' are replaced by exact zeros (a select, so junk or NaN in ref's psi
    entries does not reach the law), S = 0, C = c = 1, s = 0, and every product and sum with
    them reproduces (64), (66) exactly (equal values; tested with ==)."""
    on = yaw_tracking != 0
    psi, psi_dot = ca.if_else(on, psi_d, 0), ca.if_else(on, psi_d_dot, 0)
    _, _, Q1, w1 = _yaw_closed_form(F, F_dot, g, psi, psi_dot)
    if Q is not None:             # off: psi = 0 and the wrap's k = 0 while |twist(Q)| < pi (sign 1)
        Q1 = ca.if_else(on, heading_sign(psi, Q), 1) * Q1
    return Q1, w1
