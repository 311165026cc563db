"""The attitude controller (41)-(47).

Q_tilde = Q_d^-1 (.) Q, omega_tilde = omega - R(Q_tilde) omega_d        (41)-(42)
Omega = omega_tilde + c1 q_tilde                                        (43)
Gamma = -c2 Omega - kq q_tilde - nu                                     (44)
nu = Omega / ||Omega|| (vartheta1_hat + vartheta2_hat ||omega_tilde||),
     nu = 0 at Omega = 0                                                (45)
vartheta1_hat' = lambda_vartheta1 ||Omega||                             (46)
vartheta2_hat' = lambda_vartheta2 ||omega_tilde|| ||Omega||             (47)

nu_eps: (45) is discontinuous at Omega = 0.  The direction Omega/||Omega|| is
computed as Omega / sqrt(||Omega||^2 + nu_eps^2).  With nu_eps = 0 this is the
paper's law exactly, including nu = 0 at Omega = 0 (the divisor is replaced
by 1 where it is 0, and Omega is 0 there); nu_eps > 0 makes it smooth for a
variable-step integrator.

The law uses q_tilde as given: Q and -Q (the same attitude) give different
torques, as in the paper, and from eta_tilde < 0 it turns the long way round to
eta_tilde = +1 (unwinding).

Variant, not the paper's law (``shortest_rotation = 1``; default 0): Q_tilde is
taken in the hemisphere eta_tilde >= 0 (Q_tilde -> -Q_tilde when eta_tilde < 0),
so the law turns by the shorter rotation and Q, -Q give the same torque.  It is
discontinuous at eta_tilde = 0 (flight code would add hysteresis there).  It
widens the region of attraction (tpv_sym/studies/README.md).

Extension, not the paper's law (``c1_yaw_ratio``, ``c2_yaw_ratio``; default 1, 1):
per-axis gains on the body z (yaw) axis, C1 = c1 diag(1, 1, c1_yaw_ratio) in (43)
and C2 = c2 diag(1, 1, c2_yaw_ratio) in (44).  Why: with scalar gains the
linearised error dynamics of each body axis, 2 J_i e'' + 2 c2 e' + (c1 c2 + kq) e = 0,
have a bandwidth that falls with J_i, and a multirotor's yaw inertia J3 is about
twice J1, J2, so the yaw axis lags a fast heading reference (tpv_sym/params/README.md, yaw-axis gains).
Theorem 1's attitude argument survives with diagonal positive C1, C2 (kq stays a
scalar, tied to 2 kq (1 - eta_tilde) in (50)): V_R' <= -c2 min(1, r2) ||Omega||^2
- c1 kq min(1, r1) ||q_tilde||^2 when (48)-(49) hold with c1 replaced by
||C1|| = c1 max(1, r1) (checked by tpv-sym verify, entry "48-52 (axis gains)").
Ratios 1, 1 give the paper's law bit for bit (x * 1.0 == x).

Variant, not the paper's law (``vartheta1_leak``, ``vartheta2_leak``; default 0):
sigma-modification of (46)-(47), vartheta_i_hat' = lambda_vartheta_i (... - vartheta_i_leak
vartheta_i_hat).  With measurement noise ||Omega|| never settles and (46)-(47) grow without
bound; the leak keeps each estimate below max(its start, sup(...)/leak).  In V_R (50) it adds
vartheta_i_leak vartheta_tilde_i vartheta_i_hat <= vartheta_i_leak vartheta_i^2/4: V_R' <= -W + c
(uniform ultimate boundedness; verify, entries "variant").

Variants, not the paper's law (``vartheta1_hat_bound``, ``vartheta2_hat_bound``,
``Omega_dead_zone``; default 0): the projection (6)-(8) of each estimate onto [0, bound]
(projection.proj_bounded: bounded whatever the noise; Lemma 1 p2 keeps the sign of the
cancellation in V_R' while vartheta_i <= bound/1.1), and the smooth dead-zone
D(||Omega||, Omega_dead_zone) on the rates of (46)-(47): no adaptation while ||Omega|| is at
the noise level; V_R' gains (vartheta_i - vartheta_i_hat)(1 - D) ||Omega|| (x ||omega_tilde||
for vartheta2) <= |vartheta_tilde_i| 1.21 r (x ||omega_tilde||), bounded once the estimates are.
"""
from __future__ import annotations

import casadi as ca

from . import quaternion as quat
from .projection import dead_zone, proj_bounded

__all__ = ["attitude_errors", "unit_direction", "attitude_law"]


def attitude_errors(Q, omega, Q_d, omega_d):
    """Q_tilde = Q_d^-1 (.) Q and omega_tilde = omega - R(Q_tilde) omega_d (Sec. 3.2.1)."""
    Q_tilde = quat.product(quat.inverse(Q_d), Q)
    omega_tilde = omega - quat.rotation(Q_tilde) @ omega_d
    return Q_tilde, omega_tilde


def unit_direction(Omega, nu_eps):
    """The direction of the sign term nu (45): Omega/||Omega|| (nu_eps = 0, with 0 at Omega = 0) or,
    smoothed, Omega/sqrt(||Omega||^2 + nu_eps^2)."""
    r = ca.sqrt(ca.dot(Omega, Omega) + nu_eps**2)
    return Omega / ca.if_else(r > 0, r, 1)


def attitude_law(Q, omega, Q_d, omega_d, vartheta1_hat, vartheta2_hat, P):
    """Torque Gamma and the adaptation rates (43)-(47), with the errors, as a dict."""
    Q_tilde, omega_tilde = attitude_errors(Q, omega, Q_d, omega_d)
    # shortest_rotation = 0: the paper's law, factor 1; = 1: the hemisphere eta_tilde >= 0
    Q_tilde = (1 - 2 * P["shortest_rotation"] * (quat.scalar(Q_tilde) < 0)) * Q_tilde
    q_tilde = quat.vec(Q_tilde)
    C1 = P["c1"] * ca.vertcat(1, 1, P["c1_yaw_ratio"])                  # diag of C1 (1, 1 with the paper's law)
    C2 = P["c2"] * ca.vertcat(1, 1, P["c2_yaw_ratio"])                  # diag of C2
    Omega = omega_tilde + C1 * q_tilde                                               # (43)
    n_omega_tilde = ca.norm_2(omega_tilde)
    n_Omega = ca.norm_2(Omega)
    nu = unit_direction(Omega, P["nu_eps"]) * (vartheta1_hat + vartheta2_hat * n_omega_tilde)  # (45)
    Gamma = -C2 * Omega - P["kq"] * q_tilde - nu                                      # (44)
    dz = dead_zone(n_Omega, P["Omega_dead_zone"])          # 1 with the paper's law
    return {
        "Q_tilde": Q_tilde, "omega_tilde": omega_tilde, "Omega": Omega, "nu": nu, "Gamma": Gamma,
        # (46)-(47); with the variants' dead-zone on ||Omega||, leaks and projections (0: the paper's law)
        "vartheta1_hat_dot": P["lambda_vartheta1"] * proj_bounded(
            dz * n_Omega - P["vartheta1_leak"] * vartheta1_hat, vartheta1_hat, P["vartheta1_hat_bound"], P["proj_n"]),
        "vartheta2_hat_dot": P["lambda_vartheta2"] * proj_bounded(
            dz * n_omega_tilde * n_Omega - P["vartheta2_leak"] * vartheta2_hat, vartheta2_hat,
            P["vartheta2_hat_bound"], P["proj_n"]),
    }
