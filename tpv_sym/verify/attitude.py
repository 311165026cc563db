"""(41)-(54): attitude error dynamics, V_R, and the whole V."""
import casadi as ca

from ..layout import PAR
from ..model import quaternion as quat
from . import witness
from .core import Entry
from .translational import FAMILY, mu1_note, mu1_value, s2_family, terms, v_dots, vt_dot

__all__ = ["entries"]


def entries(ck):
    c = ck.ctx
    e, P = c.e, c.P
    Qt, wt, Om = e["Q_tilde"], e["omega_tilde"], e["Omega"]
    qt, et = Qt[0:3], Qt[3]
    wd = e["omega_d"]
    wd_dot = c.D(wd)
    J = c.J
    Rt = quat.rotation(Qt)
    w = c.s["omega"]
    yield ck.identity("41", "Q_tilde' = 1/2 [eta_tilde I + q_tilde^x; -q_tilde^T] omega_tilde",
                      c.D(Qt), 0.5 * quat.kinematics_matrix(Qt) @ wt,
                      "Along the closed loop, with Q_d(F(t)) and omega_d from the exact Jacobian: this is "
                      "the check that omega_d is the angular velocity of Q_d.")
    yield ck.identity("42", "J omega_tilde' = -omega^x J omega + J (omega_tilde^x R(Q_tilde) omega_d - "
                      "R(Q_tilde) omega_d') + Gamma + d",
                      J * c.D(wt), -ca.cross(w, J * w) + J * (ca.cross(wt, Rt @ wd) - Rt @ wd_dot) + e["Gamma"] + c.d)

    nOm, nwt = ca.norm_2(Om), ca.norm_2(wt)
    th1, th2 = c.k[2], c.k[3]                      # vartheta1, vartheta2: any constants
    adapt = ((th1 - c.c["vartheta1_hat"]) ** 2 / (2 * P["lambda_vartheta1"])
             + (th2 - c.c["vartheta2_hat"]) ** 2 / (2 * P["lambda_vartheta2"]))
    eta = c.s["q"][3]                              # the vehicle's own scalar part, as (50) prints it
    VR_printed = ca.dot(Om, J * Om) + 2 * P["kq"] * (1 - eta) + adapt
    VR = 0.5 * ca.dot(Om, J * Om) + 2 * P["kq"] * (1 - et) + adapt

    def vr_dot_printed(sign):
        return (-ca.dot(Om, ca.cross(sign * Om - P["c1"] * qt + Rt @ wd, J * (wt + Rt @ wd)))
                + ca.dot(Om, J * (ca.cross(wt, Rt @ wd) - Rt @ wd_dot)) + ca.dot(Om, e["Gamma"])
                + P["c1"] / 2 * ca.dot(Om, J * ((quat.skew(qt) + et * ca.DM.eye(3)) @ wt))
                - P["c1"] * P["kq"] * ca.dot(qt, qt) + ca.dot(Om, c.d)
                - (th1 - c.c["vartheta1_hat"]) * nOm - (th2 - c.c["vartheta2_hat"]) * nOm * nwt)
    printed = vr_dot_printed(-1)
    scalar = _scalar_gains(c)
    yield ck.misprint("50", "V_R = Omega^T J Omega + 2 kq (1 - eta) + vartheta_tilde terms (50), and its "
                      "derivative as printed after (50)", None,
                      scalar(c.D(VR_printed), printed), scalar(c.D(VR), printed + P["kq"] * ca.dot(qt, Om)),
                      "Corrected: V_R = 1/2 Omega^T J Omega + 2 kq (1 - eta_tilde) + ...: the 1/2, and eta_tilde "
                      "(the attitude error's scalar part) for the printed eta (the vehicle's own). Its derivative is "
                      "the printed expression plus kq q_tilde^T Omega (which the -kq q_tilde of Gamma (44) cancels "
                      "once substituted). As printed, for the paper's scalar gains (c1_yaw_ratio = c2_yaw_ratio = 1 "
                      "substituted; the per-axis form is entry '48-52 (per-axis gains)').")
    e_slip = ck.identity("50 (V_R' with -Omega)", "the printed V_R' after (50), with (-Omega - c1 q_tilde + "
                         "R(Q_tilde) omega_d)^x, equals the same with (Omega - c1 q_tilde + R(Q_tilde) omega_d)^x = "
                         "(omega)^x", printed, vr_dot_printed(1),
                         "omega = omega_tilde + R(Q_tilde) omega_d = Omega - c1 q_tilde + R(Q_tilde) omega_d (43), so "
                         "the sign of Omega is a slip; it changes nothing, since Omega^T (Omega^x) = 0.")
    yield e_slip
    yield ck.statement("50 (V_R' slip)", "the -Omega in the first term of the printed V_R'", "misprint",
                       "A slip in the tokens only: the derived term is Omega^T (Omega - c1 q_tilde + R(Q_tilde) "
                       f"omega_d)^x J omega; both signs give the same value (entry '50 (V_R' with -Omega)': "
                       f"{e_slip.status}).")
    # (48)-(49) pointwise, with J_bar = ||J|| and d_bar = ||d||/J_bar (Assumptions 3-4)
    Jbar = ca.mmax(J)
    nwd = ca.norm_2(wd)
    th1_p = Jbar * (P["c1"] * nwd + nwd ** 2 + ca.norm_2(c.d) / Jbar + ca.norm_2(wd_dot))
    th2_p = Jbar * (P["c1"] + 2 * nwd + P["c1"] / 2)
    VR_dot = (c.D(0.5 * ca.dot(Om, J * Om) + 2 * P["kq"] * (1 - et))
              - (th1_p - c.c["vartheta1_hat"]) * e["vartheta1_hat_dot"] / P["lambda_vartheta1"]
              - (th2_p - c.c["vartheta2_hat"]) * e["vartheta2_hat_dot"] / P["lambda_vartheta2"])
    yield ck.inequality("48-52", "V_R' <= -c2 ||Omega||^2 - c1 kq ||q_tilde||^2 with vartheta1, vartheta2 of "
                        "(48)-(49) (nu_eps = 0)", *scalar(VR_dot, -P["c2"] * nOm ** 2 - P["c1"] * P["kq"] * ca.dot(qt, qt)),
                        "J_bar = ||J||, d_bar = ||d||/J_bar, evaluated pointwise: the least constants (48)-(49) "
                        "admit; a larger vartheta only lowers V_R' (it enters as -(vartheta - vartheta_hat) "
                        "vartheta_hat'/lambda), so holding here holds for every admissible constant. With V_R = 1/2 "
                        "Omega^T J Omega (see 50). As printed, for the paper's scalar gains (c1_yaw_ratio = "
                        "c2_yaw_ratio = 1 substituted).", points=witness.attitude_error_points(c),
                        label=witness.ATTITUDE_POINTS)
    if (c.params.c1_yaw_ratio, c.params.c2_yaw_ratio) != (1.0, 1.0):
        yield _per_axis(ck, VR_dot, Om, qt, wd, wd_dot)
    yield from _axis_gains(ck, VR_dot, Om, qt, wd, wd_dot, nwt)
    t = terms(c)
    dV1, dV2 = v_dots(c, t)
    mu = mu1_value(c)
    VT_dot, mu2 = vt_dot(c, t, dV1, dV2, mu["mu1"])
    d1, d2 = c.k[0], c.k[1]
    rhs54 = (-(P["k2"] - d1) * t["nth"] ** 2 - (P["um1"] - t["nb"]) * t["nth"]
             - (P["k3"] - d2) * ca.dot(e["s2"], e["s2"]) - P["epsilon"] * t["ns2"]
             - P["c2"] * nOm ** 2 - (P["c1"] * P["kq"] - mu2) * ca.dot(qt, qt))
    e54 = ck.inequality("53-54", "V' = V_T' + V_R' <= -(k2 - d1)||tanh s1||^2 - (um1 - ||b||)||tanh s1|| "
                        "- (k3 - d2)||s2||^2 - epsilon ||s2|| - c2 ||Omega||^2 - (c1 kq - mu2)||q_tilde||^2",
                        VT_dot + VR_dot, rhs54,
                        f"{mu1_note(mu)} vartheta1, vartheta2 of (48)-(49) pointwise (they multiply ||Omega||, 0 on "
                        "the family below). Inherits the gap of (39); (54) also drops the -d2 of (39) from the tanh s1 "
                        "term.")
    e54 = ck.beyond_samples(e54, VT_dot + VR_dot, rhs54, lambda r: s2_family(c, r), FAMILY)
    yield e54
    # Theorem 1's gain conditions for the Section 5 gains: k2 > d1 + d2 and c1 kq > mu2 = 12 g^2/d1
    p = c.params
    need_d1 = 12 * p.g ** 2 / (p.c1 * p.kq)
    yield Entry("Thm 1", "the gains satisfy k2 > d1 + d2 and c1 kq > mu2 = 12 g^2/d1 (40) for some d1, d2 > 0",
                "argument", "holds" if need_d1 < p.k2 else "violated", need_d1 - p.k2, 0,
                f"c1 kq > 12 g^2/d1 needs d1 > 12 g^2/(c1 kq) = {need_d1:.4g}, and k2 > d1 + d2 needs "
                f"d1 < k2 = {p.k2:g}: no d1 exists for the Section 5 gains (residual = {need_d1:.4g} - "
                f"{p.k2:g}). The Lyapunov argument cannot apply to the printed gains as stated.",
                witness={"point": {"k2": p.k2, "c1": p.c1, "kq": p.kq, "g": p.g},
                         "d1_needed_above": need_d1, "d1_needed_below": p.k2})
    yield Entry("Thm 1 (proof)", "Theorem 1's premises (Assumptions 2-4, the gain conditions) give (54) and with it the "
                "conclusion p -> p_d", "argument", "violated" if e54.status == "violated" else "holds",
                e54.residual, e54.samples,
                "The proof rests on (54); the verifier finds (54) violated, with the constant mu1 of (35), at the "
                "closed-loop point in the witness (the entry 53-54's, re-evaluated at 113 bits"
                + (f", ||s2|| = {e54.witness['s2_norm']:.4g}; (54) fails along that family from ||s2|| = "
                   f"{e54.witness['threshold_s2_norm']:.4g}, a value 'any initial conditions' allows"
                   if e54.witness and "s2_norm" in e54.witness else "")
                + "), through the step (33) (entries 33, 33 (corrected), 39). The premises also leave out Assumption 1, "
                "which Remark 1's projection bound needs. The conclusion p -> p_d also contradicts the positivity of "
                "kappa1 that the proof needs (entry 'Thm 1 (target set)').",
                witness=e54.witness)


def _scalar_gains(c):
    """The paper's scalar gains in expressions of the law: c1_yaw_ratio = c2_yaw_ratio = 1 substituted, so
    that a printed claim is checked as printed whatever yaw-axis gains the parameters carry."""
    syms = ca.vertcat(c.par[PAR.index("c1_yaw_ratio")], c.par[PAR.index("c2_yaw_ratio")])
    return lambda *xs: tuple(ca.substitute(x, syms, ca.DM([1.0, 1.0])) for x in xs)


def _per_axis(ck, VR_dot, Om, qt, wd, wd_dot):
    """(52) for the parameters' own per-axis gains C1 = c1 diag(1, 1, r1), C2 = c2 diag(1, 1, r2) (43)-(44):
    V_R' <= -Omega^T C2 Omega - kq q_tilde^T C1 q_tilde, with (48)-(49) using ||C1|| = c1 max(1, r1).  Exact
    in the quadratic terms: Omega^T Gamma gives -Omega^T C2 Omega, and 2 kq (1 - eta_tilde)' = kq q_tilde^T
    omega_tilde = kq q_tilde^T Omega - kq q_tilde^T C1 q_tilde."""
    c = ck.ctx
    P, J, e = c.P, c.J, c.e
    r1, r2 = P["c1_yaw_ratio"], P["c2_yaw_ratio"]
    C1 = P["c1"] * ca.vertcat(1, 1, r1)
    C2 = P["c2"] * ca.vertcat(1, 1, r2)
    C1n = P["c1"] * ca.fmax(1, r1)
    Jbar, nwd = ca.mmax(J), ca.norm_2(wd)
    lhs = (VR_dot       # (48)-(49) with ||C1||: replace the vartheta terms of VR_dot built with c1
           + Jbar * (P["c1"] - C1n) * nwd * e["vartheta1_hat_dot"] / P["lambda_vartheta1"]
           + Jbar * 1.5 * (P["c1"] - C1n) * e["vartheta2_hat_dot"] / P["lambda_vartheta2"])
    rhs = -ca.dot(Om, C2 * Om) - P["kq"] * ca.dot(qt, C1 * qt)
    p = c.params
    return ck.inequality("48-52 (per-axis gains)",
                         f"with the parameters' c1_yaw_ratio = {p.c1_yaw_ratio:.4g}, c2_yaw_ratio = "
                         f"{p.c2_yaw_ratio:.4g}: V_R' <= -Omega^T C2 Omega - kq q_tilde^T C1 q_tilde, C1 = c1 diag(1, 1, "
                         "c1_yaw_ratio), C2 = c2 diag(1, 1, c2_yaw_ratio), with (48)-(49) using ||C1|| = c1 max(1, "
                         "c1_yaw_ratio)", lhs, rhs,
                         "Extension, not in the paper: the derivation's form of (52) for per-axis gains (attitude.py); "
                         "entry 48-52 keeps the printed form for the paper's scalar gains. Emitted only when the "
                         "parameters' yaw ratios differ from 1.",
                         points=witness.attitude_error_points(c), label=witness.ATTITUDE_POINTS)


def _axis_gains(ck, VR_dot, Om, qt, wd, wd_dot, nwt):
    """tpv_sym's yaw-axis gain extension (attitude.py): with C1 = c1 diag(1, 1, r1), C2 = c2 diag(1, 1, r2),
    (52) becomes V_R' <= -c2 min(1, r2) ||Omega||^2 - c1 kq min(1, r1) ||q_tilde||^2 when (48)-(49) hold
    with ||C1|| = c1 max(1, r1) in place of c1.  Checked for ratios above and below 1."""
    c = ck.ctx
    P, J = c.P, c.J
    syms = ca.vertcat(c.par[PAR.index("c1_yaw_ratio")], c.par[PAR.index("c2_yaw_ratio")])
    Jbar, nwd = ca.mmax(J), ca.norm_2(wd)
    for r1, r2 in ((1.5, 2.0), (0.6, 0.7)):
        C1n = P["c1"] * max(1.0, r1)
        th1_p = Jbar * (C1n * nwd + nwd ** 2 + ca.norm_2(c.d) / Jbar + ca.norm_2(wd_dot))
        th2_p = Jbar * (C1n + 2 * nwd + C1n / 2)
        e = c.e
        lhs = (VR_dot
               # (48)-(49) with ||C1||: replace the vartheta terms of VR_dot built with c1
               + (Jbar * (P["c1"] * nwd + nwd ** 2 + ca.norm_2(c.d) / Jbar + ca.norm_2(wd_dot)) - th1_p)
               * e["vartheta1_hat_dot"] / P["lambda_vartheta1"]
               + (Jbar * (P["c1"] + 2 * nwd + P["c1"] / 2) - th2_p) * e["vartheta2_hat_dot"] / P["lambda_vartheta2"])
        rhs = -P["c2"] * min(1.0, r2) * ca.dot(Om, Om) - P["c1"] * min(1.0, r1) * P["kq"] * ca.dot(qt, qt)
        sub = [ca.substitute(x, syms, ca.DM([r1, r2])) for x in (lhs, rhs)]
        yield ck.inequality(f"48-52 (axis gains {r1:g}, {r2:g})",
                            f"with c1_yaw_ratio = {r1:g}, c2_yaw_ratio = {r2:g}: V_R' <= -c2 min(1, r2) ||Omega||^2 - "
                            "c1 kq min(1, r1) ||q_tilde||^2 with (48)-(49) using ||C1|| = c1 max(1, r1)", *sub,
                            "Extension, not in the paper: per-axis gains on body z (attitude.py). Theorem 1's "
                            "attitude argument carries over with diagonal C1, C2 (kq scalar).",
                            points=witness.attitude_error_points(c), label=witness.ATTITUDE_POINTS)
