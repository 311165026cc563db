"""(2)-(40): translational error dynamics, the V1T and V2T steps, and VT."""
import casadi as ca

from ..model import quaternion as quat
from ..model.plant import ZHAT
from ..model.projection import proj
from ..model.translational import Phi1
from . import witness

__all__ = ["terms", "mu1_pointwise", "vt_dot", "v_dots", "entries"]


def _h(x):
    """h(x) = diag(d tanh(x_i)/dx_i) of (11)."""
    return ca.diag(1 - ca.tanh(x) ** 2)


def terms(c):
    """Shared quantities of the proof, from the code's expressions."""
    e, P = c.e, c.P
    th = ca.tanh(e["s1"])
    R = quat.rotation(c.s["q"])
    Rd = quat.rotation(e["Q_d"])
    F_tilde = e["theta_hat"] * e["T"] * (Rd.T - R.T) @ ZHAT               # (5), T the thrust
    theta_term = c.theta_tilde * e["T"] * (R.T @ ZHAT)                    # theta_tilde T R(Q)^T zhat
    nth2 = ca.dot(th, th)
    rt1 = ca.sqrt(nth2 + (c.c["kappa1"] * P["sigma1"]) ** 2)
    ns2 = ca.norm_2(e["s2"])
    um2 = c.c["mu1_hat"] + P["epsilon"]
    s1_dot = c.D(e["s1"])
    # corrected (25)-(26): the exact partial derivatives of Phi1 (16)
    phi1 = P["um1"] * (_h(e["s1"]) / rt1 - (th @ th.T) @ _h(e["s1"]) / rt1**3)
    phi2 = -P["um1"] * c.c["kappa1"] * e["kappa1_dot"] * P["sigma1"] ** 2 * th / rt1**3
    A = P["k2"] * _h(e["s1"]) + phi1 + P["k1"] * ca.DM.eye(3)
    q_tilde = e["Q_tilde"][0:3]
    return dict(th=th, R=R, Rd=Rd, F_tilde=F_tilde, theta_term=theta_term, nth=ca.sqrt(nth2), rt1=rt1,
                ns2=ns2, um2=um2, s1_dot=s1_dot, phi1=phi1, phi2=phi2, A=A, q_tilde=q_tilde,
                nq=ca.norm_2(q_tilde), nb=ca.norm_2(c.b), nFg=ca.norm_2(e["F"] - P["g"] * ZHAT))


def mu1_pointwise(c, t):
    """The left side of (35) at the point, phi1_bar = ||phi1||_F, phi2_bar = ||phi2|| (a lower bound
    of the constant mu1; see witness.mu1_constant for the constant itself)."""
    e, P = c.e, c.P
    return (P["k2"] + ca.norm_fro(t["phi1"]) + P["k1"]) * (
        ca.sqrt(3) * P["k2"] + ca.sqrt(3) * (1 + P["um1"]) + t["nb"] + ca.sqrt(3) + ca.norm_2(t["phi2"])
        + 2 * ca.sqrt(12) * P["g"] + ca.fabs(c.theta_tilde) * e["T"])


def mu1_value(c):
    """The constant mu1 of (35) on the sampler's domain (witness.mu1_constant)."""
    return witness.mu1_constant(c.params)


def vt_dot(c, t, dV1, dV2, mu1):
    """V_T' of (36) for the constant mu1 of (35), and mu2 of (40).

    V_T' contains -(mu1 - mu1_hat) mu1_hat'/lambda_mu1 = -(mu1 - mu1_hat) ||s2||: a larger mu1 only
    lowers it, so a violation of (39) found with the sup that (35) asks for is one for every
    admissible constant, while the pointwise left side of (35) (a smaller mu1) would not be."""
    e, P = c.e, c.P
    VT_dot = (dV1 + dV2 + c.D(c.theta_tilde ** 2 / (2 * P["lambda_theta"]))
              - (mu1 - c.c["mu1_hat"]) * e["mu1_hat_dot"] / P["lambda_mu1"])
    return VT_dot, 12 * P["g"] ** 2 / c.k[0]


def v_dots(c, t):
    """V1T' (13) and V2T' (22, with the 1/2 of the correction), exact."""
    e, P = c.e, c.P
    V1 = ca.sum1(ca.log(ca.cosh(e["s1"]))) + c.c["kappa1"] ** 2 / (2 * P["lambda1"])
    V2 = 0.5 * ca.dot(e["s2"], e["s2"]) + c.c["kappa2"] ** 2 / (2 * P["lambda2"])
    return c.D(V1), c.D(V2)


def entries(ck):
    c = ck.ctx
    e, P, r = c.e, c.P, c.r
    t = terms(c)
    th, s2, A = t["th"], e["s2"], t["A"]
    d1, d2 = c.k[0], c.k[1]

    # ---- error dynamics (2)-(5) ------------------------------------------------------
    yield ck.identity("2", "p_tilde' = v_tilde", c.D(e["p_tilde"]), e["v_tilde"])
    yield ck.identity("3-5", "v_tilde' = -v_d' + F + F_tilde - theta_tilde T R(Q)^T zhat + b, "
                      "F_tilde = theta_hat T (R(Q_d)^T - R(Q)^T) zhat",
                      c.D(e["v_tilde"]), -r["a_d"] + e["F"] + t["F_tilde"] - t["theta_term"] + c.b,
                      "The 'theta_hat T' of (4)-(5) is theta_hat times the thrust T.")

    # ---- (9)-(11): F' = w --------------------------------------------------------------
    u = c.c["u"]
    Um = P["Um"]
    F_dot_printed = (1 - ca.tanh(u / Um) ** 2) * (e["w"] / (1 - ca.tanh(u) ** 2))
    yield ck.misprint("10-11", "F' = w for F = Um tanh(u/Um) (9) and u' = h(.)^-1 w (10)",
                      c.D(e["F"]), F_dot_printed, e["w"],
                      "Printed u' = h(u)^-1 w; df/du = h(u/Um), so the corrected law is "
                      "u' = h(u/Um)^-1 w = cosh^2(u/Um) w, which the code uses (its D(F) is compared with w).")
    h_printed = ca.vertcat(1 - ca.tanh(u[0] / Um) ** 2, 1 - ca.tanh(u[1] / Um) ** 2, 1 - ca.tanh(u[1] / Um) ** 2)
    yield ck.misprint("11", "h(u) = diag(d tanh(u1)/du1, d tanh(u2)/du2, d tanh(u3)/du3)",
                      ca.diag(ca.jacobian(e["F"], u)), h_printed, 1 - ca.tanh(u / Um) ** 2,
                      "The third entry is printed with u2; it is d tanh(u3)/du3.")
    yield ck.inequality("9, 65", "|F_i| < Um < g keeps ||F - g zhat|| >= g - Um > 0, so F != g zhat (65)",
                        P["g"] - P["Um"] + 0 * t["nFg"], t["nFg"])

    # ---- V1T (13)-(21) ---------------------------------------------------------------
    V1 = ca.sum1(ca.log(ca.cosh(e["s1"]))) + c.c["kappa1"] ** 2 / (2 * P["lambda1"])
    dV1 = c.D(V1)
    yield ck.identity("13-14", "V1T' = tanh(s1)^T (-v_d' + k1 v_tilde + f(u) + F_tilde - theta_tilde T R^T zhat + b)"
                      " + kappa1 kappa1'/lambda1", dV1,
                      ca.dot(th, -r["a_d"] + P["k1"] * e["v_tilde"] + e["F"] + t["F_tilde"] - t["theta_term"] + c.b)
                      + c.c["kappa1"] * e["kappa1_dot"] / P["lambda1"])
    yield ck.inequality("18", "||tanh s1||^2/sqrt(||tanh s1||^2 + (kappa1 sigma1)^2) >= "
                        "||tanh s1|| (1 - kappa1 sigma1/sqrt(||tanh s1||^2 + (kappa1 sigma1)^2))",
                        t["nth"] * (1 - c.c["kappa1"] * P["sigma1"] / t["rt1"]), t["nth"] ** 2 / t["rt1"],
                        "The first square root is printed with kappa for kappa1.")
    yield ck.inequality("15-17", "with Phi1 (16) and kappa1' (17): -tanh(s1)^T Phi1 + kappa1 kappa1'/lambda1 "
                        "<= -um1 ||tanh s1||",
                        -ca.dot(th, e["Phi1"]) + c.c["kappa1"] * e["kappa1_dot"] / P["lambda1"],
                        -P["um1"] * t["nth"])
    yield ck.inequality("19", "||F_tilde|| <= 2 sqrt(2) ||F - g zhat|| ||q_tilde||  (theta_hat T = ||F - g zhat||)",
                        ca.norm_2(t["F_tilde"]), 2 * ca.sqrt(2) * t["nFg"] * t["nq"],
                        "Holds with room: ||(R(Q_d)^T - R(Q)^T) zhat|| <= 2 ||q_tilde|| already. Printed without "
                        "the norm on F_tilde.")
    yield ck.inequality("20", "0 < d tanh(x)/dx <= 1 (at x = s1, s2 and u/Um)",
                        ca.vertcat(-ca.diag(_h(e["s1"])), ca.diag(_h(s2)) - 1),
                        ca.vertcat(0 * e["s1"], 0 * s2))
    rhs21 = (-(P["k2"] - d1 - d2) * t["nth"] ** 2 - (P["um1"] - t["nb"]) * t["nth"]
             + ca.dot(s2, s2) / (4 * d2) + 2 / d1 * t["nFg"] ** 2 * t["nq"] ** 2 - ca.dot(th, t["theta_term"]))
    yield ck.inequality("21", "V1T' <= -(k2 - d1 - d2)||tanh s1||^2 - (um1 - ||b||)||tanh s1|| + ||s2||^2/(4 d2) "
                        "+ (2/d1)||F - g zhat||^2 ||q_tilde||^2 - tanh(s1)^T theta_tilde T R^T zhat", dV1, rhs21,
                        "For any d1, d2 > 0 (sampled in [0.01, 1]).")

    # ---- V2T (22)-(33) ---------------------------------------------------------------
    s2_dot = c.D(s2)
    v2_inner = e["w"] + P["k2"] * _h(e["s1"]) @ t["s1_dot"] + c.D(e["Phi1"]) - r["j_d"] \
        + P["k1"] * t["s1_dot"] - P["k1"] ** 2 * e["v_tilde"]
    yield ck.identity("23", "s2' = w + k2 h(s1) s1' + Phi1' - v_d'' + k1 s1' - k1^2 v_tilde", s2_dot, v2_inner)
    kap2 = c.c["kappa2"] ** 2 / (2 * P["lambda2"])
    V2_printed = ca.dot(s2, s2) + kap2
    V2 = 0.5 * ca.dot(s2, s2) + kap2
    rhs23 = ca.dot(s2, v2_inner) + c.c["kappa2"] * e["kappa2_dot"] / P["lambda2"]
    yield ck.misprint("22", "V2T' = s2^T (w + k2 h(s1) s1' + Phi1' - v_d'' + k1 s1' - k1^2 v_tilde) "
                      "+ kappa2 kappa2'/lambda2, the derivative of V2T (22)", None,
                      (c.D(V2_printed), rhs23), (c.D(V2), rhs23),
                      "(23) is the derivative of V2T = 1/2 s2^T s2 + kappa2^2/(2 lambda2); (22) prints s2^T s2. "
                      "The rest of the proof ((27)-(39)) uses the 1/2 form.")
    yield ck.identity("24", "Phi1' = phi1 s1' + phi2 with phi1 = dPhi1/ds1, phi2 = dPhi1/dkappa1 kappa1'",
                      c.D(e["Phi1"]), t["phi1"] @ t["s1_dot"] + t["phi2"],
                      "With the corrected phi1, phi2 of (25)-(26).")
    s1_sym = ca.SX.sym("s1", 3)
    k1_sym = ca.SX.sym("kappa1")
    Pn = {k: c.P[k] for k in ("um1", "sigma1")}
    J_phi = ca.Function("J", [s1_sym, k1_sym, c.par], [ca.jacobian(Phi1(s1_sym, k1_sym, Pn), s1_sym),
                                                       ca.jacobian(Phi1(s1_sym, k1_sym, Pn), k1_sym)])
    dPhi_ds1, dPhi_dk1 = J_phi(e["s1"], c.c["kappa1"], c.par)
    phi1_printed = P["um1"] * (_h(e["s1"]) / t["rt1"] + _h(e["s1"]) @ (th @ th.T) / t["rt1"] ** 3)
    yield ck.misprint("25", "phi1 = dPhi1/ds1", ca.vec(dPhi_ds1), ca.vec(phi1_printed), ca.vec(t["phi1"]),
                      "Printed um1 (h/sqrt(.) + h tanh tanh^T/(.)^(3/2)); corrected "
                      "um1 (h(s1)/sqrt(.) - tanh(s1) tanh(s1)^T h(s1)/(.)^(3/2)): minus sign, h on the right.")
    phi2_printed = P["um1"] * 2 * c.c["kappa1"] * e["kappa1_dot"] * P["sigma1"] * th / t["rt1"] ** 3
    yield ck.misprint("26", "phi2 = (dPhi1/dkappa1) kappa1'", dPhi_dk1 * e["kappa1_dot"], phi2_printed, t["phi2"],
                      "Printed um1 2 kappa1 kappa1' sigma1 tanh(s1)/(.)^(3/2); corrected "
                      "-um1 kappa1 kappa1' sigma1^2 tanh(s1)/(.)^(3/2).")
    rhs27 = ca.dot(s2, e["w"] + A @ t["s1_dot"] + t["phi2"] - r["j_d"] - P["k1"] ** 2 * e["v_tilde"]) \
        + c.c["kappa2"] * e["kappa2_dot"] / P["lambda2"]
    dV2 = c.D(V2)
    yield ck.identity("27", "V2T' = s2^T (w + (k2 h(s1) + phi1 + k1 I) s1' + phi2 - v_d'' - k1^2 v_tilde) "
                      "+ kappa2 kappa2'/lambda2", dV2, rhs27,
                      "With V2T = 1/2 s2^T s2 (22) and the corrected phi1, phi2 (25)-(26).")
    inner28 = (e["w"] - P["k2"] * A @ th + A @ s2 + A @ t["F_tilde"] - A @ t["theta_term"]
               - A @ e["Phi1"] + t["phi2"] - r["j_d"] - P["k1"] ** 2 * e["v_tilde"])
    k2t = c.c["kappa2"] * e["kappa2_dot"] / P["lambda2"]
    yield ck.misprint("28", "V2T' = s2^T [w - k2 A tanh s1 + A s2 + A F_tilde - A (theta_tilde T R^T zhat "
                      "+/- b) - A Phi1 + phi2 - v_d'' - k1^2 v_tilde] + kappa2 kappa2'/lambda2, "
                      "A = k2 h(s1) + phi1 + k1 I", dV2,
                      ca.dot(s2, inner28 - A @ c.b) + k2t, ca.dot(s2, inner28 + A @ c.b) + k2t,
                      "s1' = s2 - k2 tanh s1 - Phi1 + F_tilde - theta_tilde T R^T zhat + b, so the b term "
                      "enters as + A b (an equality); printed '-A(... + ||b||)' (read as -A b here).")
    yield ck.identity("29", "with w of (29): V2T' = s2^T (-k3 s2 - Phi2 + A s1' + phi2) + kappa2 kappa2'/lambda2",
                      dV2, ca.dot(s2, -P["k3"] * s2 - e["Phi2"] + A @ t["s1_dot"] + t["phi2"]) + k2t)
    rt2 = ca.sqrt(ca.dot(s2, s2) + (c.c["kappa2"] * P["sigma2"]) ** 2)
    yield ck.inequality("32", "||s2||^2/sqrt(||s2||^2 + (kappa2 sigma2)^2) >= "
                        "||s2|| (1 - kappa2 sigma2/sqrt(||s2||^2 + (kappa2 sigma2)^2))",
                        t["ns2"] * (1 - c.c["kappa2"] * P["sigma2"] / rt2), t["ns2"] ** 2 / rt2)
    yield ck.inequality("30-31", "with Phi2 (30), kappa2' (31), um2 = mu1_hat + epsilon: "
                        "-s2^T Phi2 + kappa2 kappa2'/lambda2 <= -um2 ||s2||",
                        -ca.dot(s2, e["Phi2"]) + k2t, -t["um2"] * t["ns2"])
    yield ck.inequality("40", "(2/d1) ||F - g zhat||^2 <= 12 g^2/d1 = mu2 (||F - g zhat||^2 < 6 g^2 for |F_i| < g)",
                        t["nFg"] ** 2, 6 * P["g"] ** 2 + 0 * t["nFg"])

    # ---- VT (36)-(39) ----------------------------------------------------------------
    Ups = -e["T"] * ca.dot(th, t["R"].T @ ZHAT)
    yield ck.identity("38", "the theta terms of V1T' are theta_tilde Upsilon with Upsilon = -T tanh(s1)^T R^T zhat, "
                      "and (1/(2 lambda_theta)) theta_tilde^2 has derivative -theta_tilde proj(Upsilon, theta_bar_hat)",
                      ca.vertcat(-ca.dot(th, t["theta_term"]), c.D(c.theta_tilde ** 2 / (2 * P["lambda_theta"]))),
                      ca.vertcat(c.theta_tilde * Ups,
                                 -c.theta_tilde * proj(Ups, c.c["theta_bar_hat"], P["proj_B"], P["proj_eps"],
                                                       P["proj_delta"], P["proj_n"])),
                      "The second component on the law's own rate (the derivative along the closed loop) against "
                      "the printed (38), so that it checks the law, not only the chain rule.")
    mu = mu1_value(c)
    mu1 = mu["mu1"]
    VT_dot, mu2 = vt_dot(c, t, dV1, dV2, mu1)
    rhs39 = (-(P["k2"] - d1 - d2) * t["nth"] ** 2 - (P["um1"] - t["nb"]) * t["nth"]
             - (P["k3"] - d2) * ca.dot(s2, s2) - P["epsilon"] * t["ns2"] + mu2 * t["nq"] ** 2)
    e39 = ck.inequality("39", "V_T' <= -(k2 - d1 - d2)||tanh s1||^2 - (um1 - ||b||)||tanh s1|| - (k3 - d2)||s2||^2 "
                        "- epsilon ||s2|| + mu2 ||q_tilde||^2, with mu1 of (35) and mu2 of (40)", VT_dot, rhs39,
                        f"{mu1_note(mu)} The step (33) bounds s2^T A s2 by a term linear in ||s2|| (it writes "
                        "||tanh(s2)||), but s2^T A s2 is quadratic, with A = k2 + k1 + um1/(kappa1 sigma1) times I at "
                        "s1 = 0, so -k3 ||s2||^2 + mu1 ||s2|| does not dominate it once ||s2|| exceeds about "
                        "mu1/(um1/(kappa1 sigma1)) (see '39 (quadratic term put back)'). (21) also leaves "
                        "+||s2||^2/(4 d2), which (39) writes as +d2 ||s2||^2.")
    yield ck.beyond_samples(e39, VT_dot, rhs39, lambda r: s2_family(c, r), FAMILY)
    yield ck.inequality("39 (quadratic term put back)", "V_T' <= right side of (39) + max(s2^T A s2, 0): (39) "
                        "with the quadratic term that (33) bounds linearly put back", VT_dot,
                        rhs39 + ca.fmax(ca.dot(s2, A @ s2), 0),
                        "Holding where (39) does not locates the gap in the step (33). Closing it needs k3 > "
                        "lambda_max(A) + ..., with A = k2 h(s1) + phi1 + k1 I, phi1 up to um1/(kappa1 sigma1): a "
                        "condition Theorem 1 does not state.")


FAMILY = ("the family s1 = 0, kappa1 = KAPPA_LOW kappa1(0) (the sampler's lower end), q_tilde = 0, Omega = 0, F = 0, b = d = 0, s2 = (r, 0, 0) "
          "(witness.s2_family; delta1 = 0.01, delta2 = 0.99)")


def s2_family(c, radii):
    return witness.s2_family(c, radii)


def mu1_note(mu):
    return (f"mu1 = {mu['mu1']:.4g}, the constant (35) gives on the sampler's domain (kappa1 >= {mu['kappa1_min']:g}: "
            f"phi1_bar = sqrt(3) um1/(kappa1 sigma1) = {mu['phi1_bar']:.6g} (Frobenius norm, >= the 2-norm), "
            f"phi2_bar = {mu['phi2_bar']:.3g}, ||b|| < um1, |theta_tilde| T <= (2B + eps) T_max, T_max = "
            f"{mu['T_max']:.4g}; witness.mu1_constant); a larger mu1 only lowers V_T', so a violation with it is "
            "one for every admissible constant.")
