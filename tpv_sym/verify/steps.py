"""Numbered steps and stated conditions checked apart from the blocks' modules:
the definitions of Sec. 3 and 3.1, the laws (15)-(17), (30)-(31), (37), (43)-(47)
against their printed formulas, (33), (34), (36)-(37), (51), (55)-(62), Assumptions 1 and 3,
Remark 1 of Sec. 4 and Theorem 1's proof."""
import casadi as ca
import numpy as np

from ..layout import PAR, X
from ..model.disturbances import section5
from ..model.plant import ZHAT
from . import witness
from .translational import FAMILY, mu1_note, mu1_pointwise, mu1_value, s2_family, terms, v_dots

__all__ = ["translational", "attitude", "per_axis_gains", "stability", "entries"]


def translational(ck):
    c = ck.ctx
    e, P, r = c.e, c.P, c.r
    xd = X.split(c.x_dot)
    yield ck.identity("1b", "J omega' = Gamma - omega^x J omega + d (1b), J = diag(J)",
                      c.J * xd["omega"], e["Gamma"] - ca.cross(c.s["omega"], c.J * c.s["omega"]) + c.d)
    yield ck.identity("Sec 3 (theta_hat)", "theta_hat = theta0 + theta_bar_hat, theta_tilde = theta_bar_tilde (Sec. 3)",
                      e["theta_hat"], P["theta0"] + c.c["theta_bar_hat"])
    yield ck.identity("12", "s1 = v_tilde + k1 p_tilde (12), p_tilde = p - p_d, v_tilde = v - v_d",
                      ca.vertcat(e["s1"], e["p_tilde"], e["v_tilde"]),
                      ca.vertcat(e["v_tilde"] + P["k1"] * e["p_tilde"], c.s["p"] - r["p_d"], c.s["v"] - r["v_d"]))
    th = ca.tanh(e["s1"])
    nth2 = ca.dot(th, th)
    rt1 = ca.sqrt(nth2 + (c.c["kappa1"] * P["sigma1"]) ** 2)
    yield ck.identity("15", "f_d = -k2 tanh(s1) - Phi1 + v_d' - k1 v_tilde (15)", e["f_d"],
                      -P["k2"] * th - e["Phi1"] + r["a_d"] - P["k1"] * e["v_tilde"])
    yield ck.identity("16-17", "Phi1 = um1 tanh(s1)/sqrt(||tanh s1||^2 + (kappa1 sigma1)^2) (16), kappa1' = "
                      "-lambda1 um1 ||tanh s1|| sigma1/sqrt(.) (17): the code against the printed formulas",
                      ca.vertcat(e["Phi1"], e["kappa1_dot"]),
                      ca.vertcat(P["um1"] * th / rt1, -P["lambda1"] * P["um1"] * ca.sqrt(nth2) * P["sigma1"] / rt1))
    yield ck.identity("16-17 (kappa1' and Phi1)", "kappa1' = -lambda1 sigma1 ||Phi1||: (16)-(17) tie the decrease of "
                      "kappa1 to the size of Phi1", e["kappa1_dot"], -P["lambda1"] * P["sigma1"] * ca.norm_2(e["Phi1"]),
                      "So kappa1(t) = kappa1(0) - lambda1 sigma1 int_0^t ||Phi1||: kappa1 stays positive only while "
                      "that integral stays below kappa1(0)/(lambda1 sigma1) (entry 'Thm 1 (target set)').")
    yield ck.statement("Sec 3.1 (f_d after (17))", "'Hence f_d = -Phi1 - v_d'' after (17), for s1 -> 0", "misprint",
                       "(15) at s1 = 0, v_tilde = 0 gives f_d = -Phi1 + v_d' (entry '15': the code's f_d is (15) with "
                       "+v_d'), the sign of v_d' is printed wrong. The bound ||f_d|| <= um1 + ||v_d'|| drawn from it "
                       "holds either way (||Phi1|| <= um1).")
    yield ck.identity("Sec 3.1 (s2)", "s2 = f(u) - f_d (after (21)), f(u) = F (9)", e["s2"], e["F"] - e["f_d"])
    s2 = e["s2"]
    ns2 = ca.norm_2(s2)
    um2 = c.c["mu1_hat"] + P["epsilon"]
    rt2 = ca.sqrt(ns2 ** 2 + (c.c["kappa2"] * P["sigma2"]) ** 2)
    yield ck.identity("30-31, 37", "Phi2 = um2 s2/sqrt(||s2||^2 + (kappa2 sigma2)^2) (30), kappa2' = -lambda2 um2 ||s2|| "
                      "sigma2/sqrt(.) (31), um2 = mu1_hat + epsilon, mu1_hat' = lambda_mu1 ||s2|| (37)",
                      ca.vertcat(e["Phi2"], e["kappa2_dot"], e["mu1_hat_dot"]),
                      ca.vertcat(um2 * s2 / rt2, -P["lambda2"] * um2 * ns2 * P["sigma2"] / rt2,
                                 P["lambda_mu1"] * ns2))

    t = terms(c)
    A = t["A"]
    mu = mu1_value(c)
    a_bar, phi2_bar = mu["a_bar"], mu["phi2_bar"]      # (35)'s constants on the sampler's domain
    fam = (lambda r: s2_family(c, r), FAMILY)
    dV1, dV2 = v_dots(c, t)
    nts2 = ca.norm_2(ca.tanh(s2))
    theta_A = -ca.dot(s2, A @ t["theta_term"])          # -s2^T A theta_tilde T R^T zhat, from (28)
    k2t = c.c["kappa2"] * e["kappa2_dot"] / P["lambda2"]
    rhs33 = (-P["k3"] * ns2 ** 2 + ca.sqrt(3) * P["k2"] * a_bar * nts2 + 2 * ca.sqrt(2) * a_bar * t["nFg"] * t["nq"]
             + a_bar * nts2 * ns2 + a_bar * t["nb"] * nts2 - um2 * ns2 + a_bar * P["um1"] + theta_A)
    e33 = ck.inequality("33", "V2T' <= -k3||s2||^2 + sqrt(3) k2 (k2 + phi1_bar + k1)||tanh(s2)|| + 2 sqrt(2) (k2 + "
                        "phi1_bar + k1)||F - g zhat|| ||q_tilde|| + (k2 + phi1_bar + k1)||tanh(s2)|| ||s2|| + (k2 + "
                        "phi1_bar + k1)||b|| ||tanh(s2)|| - um2 ||s2|| + (k2 h(s1) + phi1 + k1) um1 - (k2 h(s1) + phi1 + "
                        "k1) theta_tilde T R^T zhat (33), as printed", dV2, rhs33,
                        f"phi1_bar = {mu['phi1_bar']:.6g}, phi2_bar = {phi2_bar:.3g}: the constants (35) needs on the "
                        "sampler's domain (see '39'). Read as a scalar: the matrix (k2 h(s1) + phi1 + k1) in the um1 term "
                        "as k2 + phi1_bar + k1, the theta term as -s2^T A theta_tilde T R^T zhat (the term of (28) it "
                        "comes from). Against the derivation (entry '33 (corrected)'): ||tanh(s2)|| stands where "
                        "s2^T A s2, s2^T A tanh(s1) and s2^T A b give ||s2|| (three times, so the quadratic term "
                        "becomes linear), the F_tilde and um1 (Phi1) terms lack their factor ||s2||, and the s2^T phi2 "
                        "term of (27) is dropped.")
    yield ck.beyond_samples(e33, dV2, rhs33, *fam)
    a_pt = P["k2"] + ca.norm_fro(t["phi1"]) + P["k1"]
    rhs33c = (-(P["k3"] - a_pt) * ns2 ** 2
              + (ca.sqrt(3) * P["k2"] * a_pt + 2 * ca.sqrt(2) * a_pt * t["nFg"] * t["nq"] + a_pt * t["nb"]
                 + a_pt * P["um1"] + ca.norm_2(t["phi2"]) - um2) * ns2 + theta_A)
    yield ck.inequality("33 (corrected)", "V2T' <= -(k3 - a)||s2||^2 + (sqrt(3) k2 a + 2 sqrt(2) a ||F - g zhat|| "
                        "||q_tilde|| + a ||b|| + a um1 + ||phi2|| - um2)||s2|| - s2^T A theta_tilde T R^T zhat, "
                        "a = k2 + ||phi1||_F + k1 >= ||A||: what (27)-(32) give", dV2, rhs33c,
                        "From (27) with w of (29): s2^T A s1' with s1' = s2 - k2 tanh s1 - Phi1 + F_tilde - theta_tilde "
                        "T R^T zhat + b, ||Phi1|| <= um1, (19), and (30)-(32) for -s2^T Phi2 + kappa2 kappa2'/lambda2 <= "
                        "-um2 ||s2||; pointwise a and ||phi2|| (the constants phi1_bar, phi2_bar only enlarge the right "
                        "side). The term -(k3 - a)||s2||^2 is positive where a > k3: (33)'s conclusion needs k3 above "
                        "k2 + phi1_bar + k1.")
    e_step = ck.inequality("33 (step)", "the step of (33) that bounds s2^T A s2 (A = k2 h(s1) + phi1 + k1 I): "
                      "s2^T A s2 <= (k2 + phi1_bar + k1) ||tanh(s2)|| ||s2||", ca.dot(s2, A @ s2),
                      a_bar * nts2 * ns2,
                      f"phi1_bar = {mu['phi1_bar']:.6g} (the constant, see '33'). s2^T A s2 is quadratic in s2 and "
                      "(33) bounds it by a term that grows linearly (||tanh s2|| <= sqrt 3).")
    yield ck.beyond_samples(e_step, ca.dot(s2, A @ s2), a_bar * nts2 * ns2, *fam)
    d1, d2 = c.k[0], c.k[1]
    Ups = -e["T"] * ca.dot(th, t["R"].T @ ZHAT)
    rhs34 = (-(P["k2"] - d1 - d2) * t["nth"] ** 2 - (P["um1"] - t["nb"]) * t["nth"] - P["k3"] * ns2 ** 2
             + mu["mu1"] * ns2 + 2 / d1 * t["nFg"] ** 2 * t["nq"] ** 2 - um2 * ns2 + c.theta_tilde * Ups)
    e34 = ck.inequality("34", "V1T' + V2T' <= -(k2 - d1 - d2)||tanh s1||^2 - (um1 - ||b||)||tanh s1|| - k3 ||s2||^2 "
                        "+ mu1 ||s2|| + (2/d1) ||F - g zhat||^2 ||q_tilde||^2 - um2 ||s2|| + theta_tilde Upsilon",
                        dV1 + dV2, rhs34,
                        f"{mu1_note(mu)} The last term is read as the theta_tilde terms of (21) and (33), "
                        "theta_tilde Upsilon with Upsilon of (38) (printed -k2 h(s1) theta_tilde R^T zhat, a vector); "
                        "(34) also drops the +||s2||^2/(4 d2) of (21) and the theta term of (33). Inherits the gap of "
                        "(33).")
    yield ck.beyond_samples(e34, dV1 + dV2, rhs34, *fam)
    yield ck.statement("34 (citation)", "'Putting (14) and (33) together' (before (34))", "misprint",
                       "(34) carries the delta1, delta2 and (um1 - ||b||) terms of (21), the bound of (14) after "
                       "(15)-(20): it puts (21) and (33) together; (14) itself is an equality without them.")
    mu1_c = c.k[4]
    yield ck.identity("36-37", "with um2 = mu1_hat + epsilon and mu1_hat' of (37): mu1 ||s2|| - um2 ||s2|| "
                      "- (mu1 - mu1_hat) mu1_hat'/lambda_mu1 = -epsilon ||s2|| (the mu terms of (36) in (39))",
                      mu1_c * ns2 - um2 * ns2 - (mu1_c - c.c["mu1_hat"]) * e["mu1_hat_dot"] / P["lambda_mu1"],
                      -P["epsilon"] * ns2, "mu1 any constant (sampled in [0, 20]).")
    yield ck.statement("36", "V_T of (36) is positive definite", "holds",
                       "A sum of ln cosh(s1i) >= 0 (entry '13 (box)'), 1/2 ||s2||^2 and squares of kappa1, kappa2, "
                       "theta_bar_tilde, mu1_tilde over positive constants; zero only at the origin of (s1, s2) with "
                       "zero kappas and estimation errors.", rests_on=["13 (box)"])
    yield ck.inequality("35 (mu1 on the domain)", f"the left side of (35) at each point <= mu1 = {mu['mu1']:.6g}, the "
                        "constant with every term at its sup on the sampler's domain (witness.mu1_constant)",
                        mu1_pointwise(c, t), mu["mu1"] + 0 * ns2,
                        f"{mu1_note(mu)} The pointwise side uses ||phi1||_F and ||phi2||; the bound is attained "
                        "as s1 -> 0 at the sampler's lowest kappa1.")
    yield ck.statement("35 (mu1 constant)", "mu1 of (35) is a constant", "not checkable",
                       "mu1 bounds a function of phi1_bar = sup ||phi1|| and phi2_bar, which are finite only if kappa1 "
                       "stays away from 0 (phi1 grows like um1/(kappa1 sigma1)); that is (61), derived in Sec. 4 from "
                       "(57), i.e. from the Lyapunov bound (54) that uses mu1: the argument is circular, and along "
                       "trajectories it is not a property of the expressions. The bound ||F - g zhat|| ||q_tilde|| "
                       "<= sqrt(6) g that (35) uses is proved ('35 (box)').")


def citations(ck):
    yield ck.statement("27 (citation)", "'Substituting (24)-(25) in (27) leads to (27)'", "misprint",
                       "The sentence cites the equation it derives: (27) follows from substituting (24)-(26) (phi2 of "
                       "(26) appears in (27)) in (23). (27) itself holds (entry '27').")


def attitude(ck):
    c = ck.ctx
    e, P = c.e, c.P
    Om, wt, qt = e["Omega"], e["omega_tilde"], e["Q_tilde"][0:3]
    nOm, nwt = ca.norm_2(Om), ca.norm_2(wt)
    # the paper's scalar gains: the yaw-axis ratios (tpv_sym's extension, attitude.py) at 1, symbolically
    ratios = ca.vertcat(c.par[PAR.index("c1_yaw_ratio")], c.par[PAR.index("c2_yaw_ratio")])

    def paper(x):
        return ca.substitute(x, ratios, ca.DM([1, 1]))
    yield ck.identity("43", "Omega = omega_tilde + c1 q_tilde (43)", paper(Om), wt + P["c1"] * qt)
    yield ck.identity("44-45", "Gamma = -c2 Omega - kq q_tilde - nu (44), nu = Omega/||Omega|| (vartheta1_hat + "
                      "vartheta2_hat ||omega_tilde||) for Omega != 0 (45) (nu_eps = 0)",
                      paper(ca.vertcat(e["Gamma"], e["nu"])),
                      paper(ca.vertcat(-P["c2"] * Om - P["kq"] * qt - e["nu"],
                                       Om / nOm * (c.c["vartheta1_hat"] + c.c["vartheta2_hat"] * nwt))),
                      "At the samples Omega != 0; at Omega = 0 the code sets nu = 0 as (45) does.")
    yield ck.identity("46-47", "vartheta1_hat' = lambda_vartheta1 ||Omega|| (46), vartheta2_hat' = lambda_vartheta2 "
                      "||omega_tilde|| ||Omega|| (47)", ca.vertcat(e["vartheta1_hat_dot"], e["vartheta2_hat_dot"]),
                      ca.vertcat(P["lambda_vartheta1"] * nOm, P["lambda_vartheta2"] * nwt * nOm))
    yield per_axis_gains(ck)
    # (51) with the corrected V_R (1/2 Omega^T J Omega, see 50), ||J|| = max J_i, J_bar d_bar >= ||d||
    Qt = e["Q_tilde"]
    J = c.J
    wd = e["omega_d"]
    nwd, nwdd = ca.norm_2(wd), ca.norm_2(c.D(wd))
    th1, th2 = c.k[2], c.k[3]
    VR = (0.5 * ca.dot(Om, J * Om) + 2 * P["kq"] * (1 - Qt[3])
          + (th1 - c.c["vartheta1_hat"]) ** 2 / (2 * P["lambda_vartheta1"])
          + (th2 - c.c["vartheta2_hat"]) ** 2 / (2 * P["lambda_vartheta2"]))
    Jn = ca.mmax(J)
    rhs51 = (nOm * Jn * ((P["c1"] + nwd) * (nwt + nwd) + nwd * nwt + nwdd + P["c1"] / 2 * nwt) + nOm * ca.norm_2(c.d)
             - P["c1"] * P["kq"] * ca.dot(qt, qt) + ca.dot(Om, e["Gamma"])
             - (th1 - c.c["vartheta1_hat"]) * nOm - (th2 - c.c["vartheta2_hat"]) * nOm * nwt)
    claim51 = ("V_R' <= ||Omega|| ||J|| ((c1 + ||omega_d||)(||omega_tilde|| + ||omega_d||) + ||omega_d|| "
               "||omega_tilde|| + ||omega_d'|| + c1/2 ||omega_tilde||) + ||Omega|| J_bar d_bar - c1 kq ||q_tilde||^2 "
               "+ Omega^T Gamma - vartheta1_tilde ||Omega|| - vartheta2_tilde ||Omega|| ||omega_tilde||")
    note51 = ("With the corrected V_R (entry 50); ||J|| = max J_i and J_bar d_bar = ||d(t)|| (the least values "
              "Assumptions 3-4 allow).")
    # the printed claim for the paper's scalar gains (the per-axis form: attitude.py), tried also where it has
    # no slack, with vartheta_i = 1 above the points' vartheta_i_hat (a law not cancelling vartheta_tilde shows)
    pts = witness.attitude_error_points(c, k=(0.5, 0.5, 1.0, 1.0, 0.0))
    e_der = ck.inequality("51 (corrected)", f"{claim51} + kq q_tilde^T Omega: (51) with the term the derivative "
                          "of 2 kq (1 - eta_tilde) gives", paper(c.D(VR)), paper(rhs51 + P["kq"] * ca.dot(qt, Om)),
                          f"{note51} For the paper's scalar gains (c1_yaw_ratio = c2_yaw_ratio = 1 substituted).",
                          points=pts, label=witness.ATTITUDE_POINTS)
    yield ck.misprint_inequality("51", f"{claim51} (51), as printed", paper(c.D(VR)), paper(rhs51), e_der,
                                 pts, witness.ATTITUDE_POINTS,
                                 f"{note51} The printed right side lacks + kq q_tilde^T Omega, the term the printed "
                                 "derivative after (50) also lacks (entry 50); Omega^T Gamma, with Gamma of (44), "
                                 "cancels it once substituted, so (52) is unaffected. With omega_tilde = omega_d = 0 "
                                 "and Omega = c1 q_tilde the printed side is short by c1 kq ||q_tilde||^2.")
    yield e_der


# the variants of (46)-(47) (params/variants.py), at the paper's 0 in the per-axis entry: they have entries of their own
RATE_VARIANTS = ("vartheta1_leak", "vartheta2_leak", "vartheta1_hat_bound", "vartheta2_hat_bound", "Omega_dead_zone")


def per_axis_gains(ck):
    """(43)-(47) and the terms of V_R' (50)-(52) they give, with tpv_sym's per-axis gains C1 = c1 diag(1, 1, r1),
    C2 = c2 diag(1, 1, r2) (model/attitude.py; for_vehicle's yaw_axis_gains and noise yaw rule set r1, r2): the
    law against the formulas with the matrix gains, at ratios drawn per sample, log-uniform in [0.1, 10] (from
    the sampled d, which none of these expressions reads), whatever the parameters' ratios.  The Lyapunov
    terms are exact: Omega^T Gamma = -Omega^T C2 Omega - kq q_tilde^T Omega - ||Omega|| (vartheta1_hat +
    vartheta2_hat ||omega_tilde||) and 2 kq (1 - eta_tilde)' = kq q_tilde^T omega_tilde = kq q_tilde^T Omega -
    kq q_tilde^T C1 q_tilde, the quadratic terms of (52) in its per-axis form."""
    c = ck.ctx
    e, P = c.e, c.P
    ratios = ca.vertcat(c.par[PAR.index("c1_yaw_ratio")], c.par[PAR.index("c2_yaw_ratio")])
    drawn = 10 ** (2 * c.d[0:2])                  # d_i in [-0.5, 0.5]: ratios in [0.1, 10]
    rate_syms = ca.vertcat(*[c.par[PAR.index(n)] for n in RATE_VARIANTS])
    Om, wt, Qt = e["Omega"], e["omega_tilde"], e["Q_tilde"]
    qt = Qt[0:3]
    nOm, nwt = ca.norm_2(Om), ca.norm_2(wt)
    C1 = P["c1"] * ca.vertcat(1, 1, ratios[0])
    C2 = P["c2"] * ca.vertcat(1, 1, ratios[1])
    nu = Om / nOm * (c.c["vartheta1_hat"] + c.c["vartheta2_hat"] * nwt)
    law = ca.vertcat(Om, e["Gamma"], e["nu"], e["vartheta1_hat_dot"], e["vartheta2_hat_dot"],
                     ca.dot(Om, e["Gamma"]), c.D(2 * P["kq"] * (1 - Qt[3])))
    formula = ca.vertcat(wt + C1 * qt, -C2 * Om - P["kq"] * qt - nu, nu,
                         P["lambda_vartheta1"] * nOm, P["lambda_vartheta2"] * nwt * nOm,
                         -ca.dot(Om, C2 * Om) - P["kq"] * ca.dot(qt, Om) - nOm * (c.c["vartheta1_hat"]
                                                                                + c.c["vartheta2_hat"] * nwt),
                         P["kq"] * ca.dot(qt, Om) - P["kq"] * ca.dot(qt, C1 * qt))

    def at_own(x):
        return ca.substitute(x, rate_syms, ca.DM.zeros(len(RATE_VARIANTS)))

    def at_drawn(x):
        return ca.substitute(at_own(x), ratios, drawn)
    # at the drawn ratios, and at the parameters' own (where the Sampler's rows near Omega = 0 are, built with them)
    return ck.identity("43-47 (per-axis yaw gains)", "with C1 = c1 diag(1, 1, c1_yaw_ratio), C2 = c2 diag(1, 1, "
                       "c2_yaw_ratio): Omega = omega_tilde + C1 q_tilde (43), Gamma = -C2 Omega - kq q_tilde - nu (44), "
                       "nu (45), vartheta_i_hat' (46)-(47); Omega^T Gamma = -Omega^T C2 Omega - kq q_tilde^T Omega - "
                       "||Omega|| (vartheta1_hat + vartheta2_hat ||omega_tilde||) and (2 kq (1 - eta_tilde))' = "
                       "kq q_tilde^T Omega - kq q_tilde^T C1 q_tilde (the terms of V_R' (50)-(52))",
                       ca.vertcat(at_drawn(law), at_own(law)), ca.vertcat(at_drawn(formula), at_own(formula)),
                       "Extension, not in the paper: the per-axis gains of model/attitude.py, with c1_yaw_ratio, "
                       "c2_yaw_ratio drawn per sample log-uniform in [0.1, 10] whatever the parameters', and at the "
                       "parameters' own ratios (where the samples near Omega = 0 lie) (entries "
                       "43, 44-45 check the paper's scalar gains); the variants of (46)-(47) at the paper's 0 (their "
                       "own entries). The two Lyapunov terms give the quadratic part of (52) with matrix gains: "
                       "-Omega^T C2 Omega - kq q_tilde^T C1 q_tilde (entry '48-52 (per-axis gains)').")


def _mean_b_time(P, kappa1_0, lambda1, sigma1, t_max=2e4, dt=0.1):
    """The time at which lambda1 sigma1 int_0^t ||b(tau)|| dtau reaches kappa1(0), for Section 5's b (1a)."""
    ts = np.arange(0.0, t_max, dt)
    nb = np.linalg.norm(section5().evaluate(ts)[:, 0:3], axis=1)
    area = np.cumsum(nb) * dt
    k = int(np.searchsorted(area, kappa1_0 / (lambda1 * sigma1)))
    return (float(ts[k]) if k < len(ts) else float("inf")), float(nb.mean())


def stability(ck):
    p = ck.ctx.params
    t_zero, nb_mean = _mean_b_time(p, p.kappa1_0, p.lambda1, p.sigma1)
    yield ck.statement("Thm 1 (target set)", "the conclusion p -> p_d (s1, s2, q_tilde -> 0) is compatible with "
                       "kappa1 > 0 for all t (Sec. 4, after (62))", "violated",
                       "On s1 = 0 one has Phi1 = 0, so s1' = s2 - k2 tanh s1 - Phi1 + F_tilde - theta_tilde T R^T zhat + b "
                       "(entry '3-5') reduces to s2 + F_tilde - theta_tilde T R^T zhat + b, which is not 0 while b(t) "
                       "is not cancelled by the thrust-axis term in theta_tilde; with s2, q_tilde -> 0 the surface is "
                       "held only by Phi1 -> b - theta_tilde T R^T zhat. By '16-17 (kappa1' and Phi1)', kappa1(t) = "
                       "kappa1(0) - lambda1 sigma1 int ||Phi1||: keeping s1 near 0 makes kappa1 decrease without bound, "
                       "so it reaches 0 in finite time (where Phi1 (16) is singular) unless int ||b - theta_tilde T "
                       "R^T zhat|| stays below kappa1(0)/(lambda1 sigma1) = "
                       f"{p.kappa1_0 / (p.lambda1 * p.sigma1):.4g}. For Section 5's b (mean ||b|| = {nb_mean:.4f}) "
                       f"and theta_tilde -> 0 that integral reaches it at t = {t_zero:.5g} s. So p_tilde -> 0 forces "
                       "kappa1 -> 0: the sentence after (62), 'kappa1 and kappa2 are always greater than zero', "
                       "contradicts the theorem's conclusion. The package's own simulator shows it with the paper's "
                       "law and gains, no sampling and no rotor lag: `tpv-sym simulate --seed 9 --t-final 6000 --dt 1` "
                       "stops with kappa1_zero (tpv_sym/verify/README.md, 'Violated, inconsistent, or needing conditions').")
    yield ck.statement("62 (kappa1, kappa2 > 0)", "'Therefore, kappa1 and kappa2 are always greater than zero' (after "
                       "(62))", "violated",
                       "(61)-(62) bound kappa1, kappa2 below by square roots that are real only if kappa1(0)^2 > "
                       "2 um1 lambda1 gamma1 (and the same for kappa2), with gamma1, gamma2 unknown; the sentence "
                       "draws positivity without that condition, and along the conclusion of Theorem 1 gamma1 = "
                       "int ||tanh s1|| is exactly what drives kappa1 to 0 (entry 'Thm 1 (target set)').")
    yield ck.statement("55 (divisor)", "(55) divides by um1 - ||b||", "misprint",
                       "||b(t)|| varies in time and sits inside the integral in (54); integrating -(um1 - ||b(t)||) "
                       "||tanh s1|| <= -(um1 - sup ||b||) ||tanh s1|| gives (55) with the constant um1 - sup||b|| > 0 "
                       "(Assumption 2), which is what is meant.")
    yield ck.statement("55-56", "integrals of ||tanh s1|| and ||s2|| bounded by (V(0) - V(inf))/(um1 - ||b||) and "
                       "/epsilon", "not checkable",
                       "Statements about trajectories (integrals over [0, inf)); they follow from (54) by integration "
                       "with V >= 0, and (54) itself is violated (entry 53-54), so their premise fails.")
    yield ck.statement("57-58", "there exist gamma1, gamma2 bounding those integrals", "not checkable",
                       "Existence of constants along trajectories, from (55)-(56); same premise as there.")
    yield ck.statement("61", "kappa1(t) >= sqrt(kappa1(0)^2 - 2 um1 lambda1 gamma1) (61)", "holds",
                       "d(kappa1^2)/dt = 2 kappa1 kappa1' >= -2 lambda1 um1 ||tanh s1|| by (59) (proved, '59 (box)'); "
                       "integrating and using (57) gives (61) as an inequality. Conditional on (57), which rests on "
                       "(54) (violated, '53-54'); the bound gives kappa1 > 0 only if kappa1(0)^2 > 2 um1 lambda1 gamma1, "
                       "and along the theorem's own conclusion kappa1 reaches 0 in finite time (entry 'Thm 1 (target "
                       "set)').", rests_on=["59 (box)"])
    yield ck.statement("62", "kappa2(t)^2 >= kappa2(0)^2 - 2 lambda2 epsilon gamma2^2 and kappa2(t) >= sqrt(kappa2(0)^2 "
                       "- 2 um2 lambda2 epsilon gamma2^2) (62)", "inconsistent",
                       "Integrating (60) needs an upper bound of um2(t) = mu1_hat(t) + epsilon; by (37) and (58) "
                       "mu1_hat(t) <= mu1_hat(0) + lambda_mu1 gamma2, so kappa2(t)^2 >= kappa2(0)^2 - 2 lambda2 "
                       "(mu1_hat(0) + epsilon + lambda_mu1 gamma2) gamma2. The text uses um2 >= epsilon + lambda_mu1 "
                       "gamma2 (printed 'm2 >= epsilon + k_mu1 gamma2'; a lower bound, the wrong direction), and its "
                       "two printed forms disagree with each "
                       "other (epsilon gamma2^2 vs um2 epsilon gamma2^2).")
    yield ck.statement("A3", "||J|| < J_bar for some constant (Assumption 3)", "holds",
                       "J is constant; Section 5's J = diag(0.25, 0.15, 0.3) has ||J|| = 0.3. The verifier leaves J "
                       "free (J_i in [0.05, 1]) in every closed-loop entry.")
    yield ck.statement("p2 (hypothesis)", "Lemma 1 as printed: p1-p4 for the adaptation law (6)-(8)",
                       "misprint",
                       "p2 needs the true parameter inside the ball, ||theta|| <= B, a hypothesis Lemma 1 does not "
                       "state (it calls B 'the bound on the estimation'); without it p2 is false (entry 'Rem 1 + p2', "
                       "a counterexample with |theta_bar| > B), with it p2 is proved ('6-8 p2 (box +/-)').")
    yield ck.statement("Rem 1 (Sec. 4)", "theta_hat converges to a neighbourhood of theta; exact estimation is not "
                       "needed", "not checkable",
                       "A statement about trajectories, not about the expressions; the simulations "
                       "(tpv_sym/sim/README.md, 'Section 5 reproduced') show theta_hat inside its projection bound.")


def entries(ck):
    yield from translational(ck)
    yield from citations(ck)
    yield from attitude(ck)
    yield from stability(ck)
