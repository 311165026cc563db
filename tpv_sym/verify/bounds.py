"""Inequalities on explicit boxes that the paper's assumptions define (method interval-proof).

Each claim is built from the package's own laws (translational, projection,
extraction, quaternion, disturbances, reference) with the Section 5 constants
(ctx.params) on a few scalar variables, and handed to ``Checker.proof``: the
interval prover of interval.py (and/or uniform samples of the same box).

Where the paper's inequality is tight (both sides equal) on a face of the
domain, e.g. ||tanh s1|| = 0 in (18), no interval enclosure can prove it up to
that face; the box then starts at a stated margin (1e-3) and the note says so
(at the face itself both sides are 0).  The expressions (16)-(17), (30)-(31) depend
on s1 (s2) only through the vector tanh(s1) (s2) and its norm, and the claims only
through the norm: claims in s2 use s2 = (s, 0, 0), claims in s1 use s1 = (s, s, s),
whose ||tanh s1|| = sqrt(3) tanh(s) reaches the whole range up to sqrt(3).
"""
import math

import casadi as ca

from ..model import quaternion as quat
from ..model.disturbances import section5
from ..model.extraction import desired_attitude, thrust
from ..layout import PAR
from ..model.projection import proj
from ..model.reference import helix
from ..model.translational import Phi1, Phi2, f_sat, kappa1_dot, kappa2_dot, theta_hat
from ..model.plant import ZHAT
from .core import KAPPA_LOW, kappa_range

__all__ = ["MARGIN", "KAPPA_MARGIN", "S2_MAX", "MU1_HAT", "UPS_MAX", "entries"]

MARGIN = 1e-3          # distance from the face where a claim is tight (see the module docstring)
S2_MAX = 10.0          # ||s2|| box of (30)-(32), (60)
KAPPA_MARGIN = 1e-2    # kappa_i/kappa_i(0) where the box of a claim tight at kappa_i = 0 starts
TIGHT = ("Both sides meet as kappa -> 0, which no enclosure proves up to that face: the box starts at "
         f"kappa = {KAPPA_MARGIN:g} kappa(0); the samples cover (0, {KAPPA_MARGIN:g} kappa(0)] down to "
         f"KAPPA_LOW kappa(0) = {KAPPA_LOW:g} kappa(0) (core.Sampler).")
MU1_HAT = 5.0          # mu1_hat(0) of Sec. 5: (30)-(31), (60) are linear in um2 = mu1_hat + epsilon > 0
UPS_MAX = 10.0         # |Upsilon| <= sqrt(3) T_max = 6.9 (T_max from the (63) entry): box [-10, 10]


def _sym(*names):
    return [ca.SX.sym(n) for n in names]


def entries(ck):
    p = ck.ctx.params
    P = {k: float(v) for k, v in PAR.split(ca.DM(p.controller_vector())).items()}
    g, Um, um1 = P["g"], P["Um"], P["um1"]
    B, eps, dl, n = P["proj_B"], P["proj_eps"], P["proj_delta"], P["proj_n"]
    # kappa_i in (0, kappa_i(0)], the set the law reaches ((17), (31) only decrease it); the box from the
    # sampler's lower end KAPPA_LOW kappa_i(0), near 0, where (15)-(17) and (59) become tight
    (lo1, hi1), (lo2, hi2) = kappa_range(p, 1), kappa_range(p, 2)      # [floor, kappa(0)] with the leaks
    kap1, kap2 = (max(lo1, KAPPA_LOW * hi1), hi1), (max(lo2, KAPPA_LOW * hi2), hi2)
    # where both sides meet at kappa = 0 ((15)-(17), (18), (30)-(32)) the box starts at KAPPA_MARGIN kappa_i(0)
    tight1, tight2 = (max(lo1, KAPPA_MARGIN * hi1), hi1), (max(lo2, KAPPA_MARGIN * hi2), hi2)

    # ---- (9), (20): saturation and the slope of tanh -----------------------------------
    u, = _sym("u")
    yield ck.proof("9 (box)", "|F_i| = |Um tanh(u_i/Um)| < Um (9), |u_i| <= 10 Um",
                   ca.fabs(f_sat(u, P)), Um, [u], [(-10 * Um, 10 * Um)], tol=-1e-12 * Um,
                   note="Strict: proved with the right side lowered by 1e-12 Um.")
    x, = _sym("x")
    h = 1 - ca.tanh(x) ** 2
    yield ck.proof("20 (box)", "0 < d tanh(x)/dx <= 1 (20), |x| <= 10",
                   ca.vertcat(-h, h), ca.vertcat(-1e-12, 1), [x], [(-10, 10)],
                   note="Two components: -h <= -1e-12 (strict positivity, h(10) = 8.2e-9) and h <= 1.")

    # ---- (13): V1T >= 0 -----------------------------------------------------------------
    s, = _sym("s")
    yield ck.proof("13 (box)", "V1T of (13) is nonnegative: ln cosh(s_1i) >= 0, |s_1i| <= 20",
                   -ca.log(ca.cosh(s)), 0, [s], [(-20, 20)],
                   note="kappa1^2/(2 lambda1) >= 0 needs no proof.")

    # ---- (18), (32) ---------------------------------------------------------------------
    xn, k1, k2 = _sym("norm_tanh_s1", "kappa1", "kappa2")
    c = k1 * P["sigma1"]
    r = ca.sqrt(xn ** 2 + c ** 2)
    yield ck.proof("18 (box)", "||tanh s1||^2/sqrt(||tanh s1||^2 + (kappa1 sigma1)^2) >= ||tanh s1|| (1 - kappa1 "
                   "sigma1/sqrt(.)) (18)", xn * (1 - c / r), xn ** 2 / r, [xn, k1],
                   [(MARGIN, math.sqrt(3)), tight1], note=f"At ||tanh s1|| = 0 both sides are 0. {TIGHT}")
    sn, = _sym("norm_s2")
    c2_ = k2 * P["sigma2"]
    r2 = ca.sqrt(sn ** 2 + c2_ ** 2)
    yield ck.proof("32 (box)", "||s2||^2/sqrt(||s2||^2 + (kappa2 sigma2)^2) >= ||s2|| (1 - kappa2 sigma2/sqrt(.)) (32)",
                   sn * (1 - c2_ / r2), sn ** 2 / r2, [sn, k2], [(MARGIN, S2_MAX), tight2],
                   note=f"||s2|| <= {S2_MAX:g}; at ||s2|| = 0 both sides are 0. {TIGHT}")

    # ---- (15)-(17), (30)-(31), (59)-(60) on the code's Phi1, kappa1', Phi2, kappa2' -------------
    # s1 = (s, s, s): ||tanh s1|| = sqrt(3) tanh(s) covers the whole range (0, sqrt(3)) (on one axis
    # ||tanh s1|| < 1 only); both claims depend on s1 only through tanh(s1) and its norm
    s1 = ca.vertcat(s, s, s)
    th = ca.tanh(s1)
    nth = ca.norm_2(th)
    S1_MAX = 20.0
    cover = (f"s1 = (s, s, s), s in [{MARGIN:g}, {S1_MAX:g}]: ||tanh s1|| = sqrt(3) tanh(s) runs over "
             f"[{math.sqrt(3) * math.tanh(MARGIN):.4g}, sqrt(3) tanh({S1_MAX:g}) = sqrt(3) (1 - "
             f"{2 * math.exp(-2 * S1_MAX):.2g})], "
             "i.e. up to sqrt(3) (the claim depends on s1 only through tanh(s1) and its norm); at s1 = 0 both "
             "sides are 0.")
    yield ck.proof("15-17 (box)", "-tanh(s1)^T Phi1 + kappa1 kappa1'/lambda1 <= -um1 ||tanh s1|| with Phi1 (16), "
                   "kappa1' (17)", -ca.dot(th, Phi1(s1, k1, P)) + k1 * kappa1_dot(s1, k1, P) / P["lambda1"],
                   -um1 * nth, [s, k1], [(MARGIN, S1_MAX), tight1], note=f"{cover} {TIGHT}")
    yield ck.proof("59 (box)", "kappa1 kappa1' >= -lambda1 um1 ||tanh s1|| (59) with kappa1' (17)",
                   -P["lambda1"] * um1 * nth, k1 * kappa1_dot(s1, k1, P), [s, k1], [(MARGIN, S1_MAX), kap1],
                   note=cover)
    mu, = _sym("mu1_hat")
    s2 = ca.vertcat(s, 0, 0)
    um2 = mu + P["epsilon"]
    yield ck.proof("30-31 (box)", "-s2^T Phi2 + kappa2 kappa2'/lambda2 <= -um2 ||s2|| with Phi2 (30), kappa2' (31), "
                   "um2 = mu1_hat + epsilon", -ca.dot(s2, Phi2(s2, k2, mu, P)) + k2 * kappa2_dot(s2, k2, mu, P)
                   / P["lambda2"], -um2 * ca.norm_2(s2), [s, k2, mu], [(MARGIN, S2_MAX), tight2, (MU1_HAT, MU1_HAT)],
                   note="s2 = (s, 0, 0); both sides are um2 times a function of (s2, kappa2) ((30)-(31) are linear "
                   "in um2), so one value of mu1_hat > -epsilon stands for all; at s2 = 0 both sides are 0. " + TIGHT)
    yield ck.proof("60 (box)", "kappa2 kappa2' >= -lambda2 um2 ||s2|| (60) with kappa2' (31)",
                   -P["lambda2"] * um2 * ca.norm_2(s2), k2 * kappa2_dot(s2, k2, mu, P), [s, k2, mu],
                   [(MARGIN, S2_MAX), kap2, (MU1_HAT, MU1_HAT)],
                   note="s2 = (s, 0, 0); linear in um2 as in (30-31), so one mu1_hat stands for all; at s2 = 0 both "
                   "sides are 0.")

    # ---- F in the saturation box: (35), (40), (63)-(65), (68) -------------------------------
    F = ca.SX.sym("F", 3)
    Fv = [F[0], F[1], F[2]]
    Fbox = [(-Um, Um)] * 3
    Fn = ["F1", "F2", "F3"]
    nFg = ca.norm_2(F - g * ZHAT)
    yield ck.proof("40 (box)", "||F - g zhat||^2 <= 6 g^2, so (2/d1) ||F - g zhat||^2 <= 12 g^2/d1 = mu2 (40), "
                   "|F_i| <= Um", nFg ** 2, 6 * g ** 2, Fv, Fbox, names=Fn)
    qn, = _sym("norm_q_tilde")
    yield ck.proof("35 (box)", "||F - g zhat|| ||q_tilde|| <= sqrt(6) g, used for (35), |F_i| <= Um, ||q_tilde|| <= 1",
                   nFg * qn, math.sqrt(6) * g, Fv + [qn], Fbox + [(0.0, 1.0)], names=Fn + ["norm_q_tilde"])
    yield ck.proof("65 (box)", "||F - g zhat|| >= g - Um > 0, so F != g zhat (65), |F_i| <= Um",
                   (g - Um) * (1 - 1e-12), nFg, Fv, Fbox, names=Fn,
                   note="Tight at F = (0, 0, Um): proved with the left side lowered by 1e-12 (g - Um).")
    tb, = _sym("theta_bar_hat")
    T = thrust(F, theta_hat(tb, P), g)
    t_lo = (g - Um) / (P["theta0"] + B + eps)
    t_hi = math.sqrt(2 * Um ** 2 + (g + Um) ** 2) / (P["theta0"] - B - eps)
    yield ck.proof("63 (box)", f"T = ||F - g zhat||/theta_hat (63) lies in [{t_lo:.4g}, {t_hi:.4g}] N for |F_i| <= Um, "
                   "|theta_bar_hat| <= B + eps (Lemma 1 p1)", ca.vertcat(t_lo * (1 - 1e-9) - T, T - t_hi * (1 + 1e-9)),
                   ca.DM.zeros(2), Fv + [tb], Fbox + [(-(B + eps), B + eps)], names=Fn + ["theta_bar_hat"],
                   note="T > 0 and bounded (the a priori bound used after (35)); bounds widened by 1e-9 (tight at corners).")
    eta_d = desired_attitude(F, g)[3]
    yield ck.proof("64 (box)", "eta_d of (64) is real and >= 1/sqrt(2) for |F_i| <= Um", 1 / math.sqrt(2), eta_d,
                   Fv, Fbox, names=Fn)
    l1 = nFg
    l2 = l1 + (g - F[2])
    yield ck.proof("68 (box)", "l2 = l1 + (g - F3) >= g - Um > 0, so Xi(F) of (68) is defined, |F_i| <= Um",
                   g - Um, l2, Fv, Fbox, names=Fn)

    # ---- (19) on unit quaternions ------------------------------------------------------------
    phi, th_ = _sym("phi", "theta")
    axis = ca.vertcat(ca.sin(th_), 0, ca.cos(th_))
    Qt = ca.vertcat(ca.sin(phi / 2) * axis, ca.cos(phi / 2))
    Qd = ca.DM([0, 0, 0, 1])
    Q = quat.product(Qd, Qt)
    d19 = (quat.rotation(Qd).T - quat.rotation(Q).T) @ ZHAT
    lhs19 = ca.dot(d19, d19)
    two_pi = 2 * math.pi
    yield ck.proof("19 (box)", "||F_tilde|| <= 2 sqrt(2) ||F - g zhat|| ||q_tilde|| (19): "
                   "||(R(Q_d)^T - R(Q)^T) zhat|| <= 2 sqrt(2) ||q_tilde||, Q = Q_d Q_tilde",
                   lhs19, 8 * ca.dot(Qt[0:3], Qt[0:3]), [phi, th_],
                   [(0.0, two_pi), (0.0, math.pi)],
                   exclude=[[(-1.0, MARGIN), (-1.0, 4.0)], [(two_pi - MARGIN, 7.0), (-1.0, 4.0)]],
                   note="Proved squared (both sides >= 0): ||.||^2 <= 8 ||q_tilde||^2. "
                   "theta_hat T = ||F - g zhat|| by (63). Q_d = identity without loss of generality: "
                   "R(Q_d Q_tilde) = R(Q_tilde) R(Q_d) (entry '19 (reduction)') and the norm is rotation invariant. "
                   "Q_tilde = (sin(phi/2) a, cos(phi/2)), a = (sin theta, 0, cos theta): the left side is invariant "
                   "under rotations of the axis about zhat, so this covers every unit quaternion. "
                   "At q_tilde = 0 (phi = 0, 2 pi) both sides are 0.")
    Pq, Qq = ca.SX.sym("P", 4), ca.SX.sym("Q", 4)
    c_ = ck.ctx
    # the reduction as an identity of the code's quaternion functions (sampled on the closed-loop points)
    yield ck.identity("19 (reduction)", "R(Q_d Q_tilde) = R(Q_tilde) R(Q_d), so ||(R(Q_d)^T - R(Q)^T) zhat|| "
                      "= ||(I - R(Q_tilde)^T) zhat|| for Q = Q_d Q_tilde",
                      ca.vec(quat.rotation(quat.product(c_.e["Q_d"], c_.e["Q_tilde"]))),
                      ca.vec(quat.rotation(c_.e["Q_tilde"]) @ quat.rotation(c_.e["Q_d"])),
                      "At the sampled closed-loop points (unit Q_d, Q_tilde).")
    del Pq, Qq
    eta_t = Qt[3]
    yield ck.proof("50 (box)", "V_R of (50) is nonnegative: 1 - eta_tilde >= 0 for a unit Q_tilde", eta_t, 1,
                   [phi], [(0.0, two_pi)], note="Q_tilde as in '19 (box)'; the other terms are squares.")

    # ---- Lemma 1 and Remark 1 on the projection (6)-(8) ------------------------------------
    ups, tbar = _sym("Upsilon", "theta_bar")
    for sgn, tag in ((1, "+"), (-1, "-")):
        edge = sgn * (B + eps)
        yield ck.proof(f"6-8 p1 (box {tag})", f"at theta_hat = {edge:g} (= {'+' if sgn > 0 else '-'}(B + eps)): "
                       "theta_hat proj(Upsilon, theta_hat) < 0, so |theta_hat| <= B + eps is invariant (p1)",
                       edge * proj(ups, edge, B, eps, dl, n), 0, [ups], [(-UPS_MAX, UPS_MAX)],
                       tol=-1e-12, note=f"|Upsilon| <= {UPS_MAX:g}.")
    yield ck.proof("6-8 p3 (box)", "|proj(Upsilon, theta_hat)| <= |Upsilon| (1 + (B + eps)/B)^2 + (B + eps) delta/(2 B^2) "
                   "(p3), |theta_hat| <= B + eps", ca.fabs(proj(ups, tb, B, eps, dl, n)),
                   ca.fabs(ups) * (1 + (B + eps) / B) ** 2 + (B + eps) / (2 * B ** 2) * dl, [ups, tb],
                   [(-UPS_MAX, UPS_MAX), (-(B + eps), B + eps)], names=["Upsilon", "theta_bar_hat"], tol=1e-12,
                   note="Tight at Upsilon = 0, |theta_bar_hat| = B + eps (equality): proved with tolerance 1e-12.")
    tt = tbar - tb
    p2_l, p2_r = tt * ups, tt * proj(ups, tb, B, eps, dl, n)
    # p2 through the factored form of (6): proj - Upsilon = -varpi1 varpi2 theta_hat / K, K = 2 (eps^2 + 2 eps B)^(n+1) B^2.
    # The printed (7)-(8) (with n + 1 for the exponent) written out here; projection.py ties it to the code.
    varpi1 = ca.if_else(tb ** 2 > B ** 2, (tb ** 2 - B ** 2) ** (n + 1), 0)
    y, = _sym("theta_hat_Upsilon")
    yield ck.proof("8 (box)", "varpi2 = theta_hat Upsilon + sqrt((theta_hat Upsilon)^2 + delta^2) > 0 (8), "
                   "|theta_hat Upsilon| <= (B + eps) 10", -(y + ca.sqrt(y ** 2 + dl ** 2)), 0, [y],
                   [(-(B + eps) * UPS_MAX, (B + eps) * UPS_MAX)], tol=-1e-12, names=["theta_hat_Upsilon"],
                   note="Strict: proved with the bound lowered by 1e-12.")
    for lo_hi, tag in (((B, B + eps), "+"), ((-(B + eps), -B), "-")):
        yield ck.proof(f"6-8 p2 (box {tag})", "theta_tilde proj(Upsilon, theta_hat) >= theta_tilde Upsilon (p2), "
                       "|theta_bar| <= B, where the projection acts (B <= |theta_bar_hat| <= B + eps): by the factored "
                       "form theta_tilde (proj - Upsilon) = -theta_tilde theta_hat varpi1 varpi2 / K, with varpi2 > 0 "
                       "('8 (box)') and K > 0, this is theta_tilde theta_hat varpi1 <= 0",
                       tt * tb * varpi1, 0, [tbar, tb], [(-B, B), lo_hi], names=["theta_bar", "theta_bar_hat"],
                       note="With the factored form of (6) (entry '6-8 (factored)'). Where |theta_bar_hat| <= B, "
                       "varpi1 = 0 by (7) and p2 is an equality.")
    e = ck.proof("Rem 1 + p2", "Remark 1 chooses B = (1/mL - 1/mU)/2 - eps, so Assumption 1 allows |theta_bar| up to "
                 "B + eps; p2 on that range", p2_l, p2_r, [ups, tbar, tb],
                 [(-UPS_MAX, UPS_MAX), (-(B + eps), B + eps), (B * (1 + MARGIN), B + eps)],
                 names=["Upsilon", "theta_bar", "theta_bar_hat"])
    if e.status == "violated":
        e.status = "inconsistent"
        e.note = ("Lemma 1's p2 needs the true parameter inside the ball of radius B ([9]); Remark 1's choice "
                  "B = (1/mL - 1/mU)/2 - eps leaves |theta_bar| <= B + eps only, and the prover finds p2 false "
                  "there: " + e.note + " The consistent choice is B = (1/mL - 1/mU)/2 (then p1 bounds the "
                  "estimate by B + eps and theta_hat >= theta0 - B - eps = 1/mU - eps, positive for eps < 1/mU).")
    yield e
    m_, = _sym("m")
    mL, mU = 1 / (P["theta0"] + B + eps), 1 / (P["theta0"] - B - eps)
    yield ck.proof("A1", "1/m = theta0 + theta_bar with theta0 = (1/mL + 1/mU)/2 and |theta_bar| <= (1/mL - 1/mU)/2 for "
                   f"mL <= m <= mU (Assumption 1; Sec. 5: 1/mL = theta0 + B + eps = {1 / mL:g}, 1/mU = {1 / mU:g} by "
                   "Remark 1's choice of B)", ca.fabs(1 / m_ - (1 / mL + 1 / mU) / 2), (1 / mL - 1 / mU) / 2, [m_],
                   [(mL, mU)], tol=1e-12, note="Tight at m = mL, mU: tolerance 1e-12. Section 5's m = 0.1 gives "
                   "theta_bar = 0. The text writes 'theta is an unknown constant' for theta_bar.")
    yield ck.proof("Rem 1 (box)", "theta_hat = theta0 + theta_bar_hat >= theta0 - (B + eps) > 0: never touches zero "
                   "(Remark 1), |theta_bar_hat| <= B + eps", (P["theta0"] - B - eps) * (1 - 1e-12),
                   theta_hat(tb, P), [tb], [(-(B + eps), B + eps)], names=["theta_bar_hat"],
                   note=f"theta0 - B - eps = {P['theta0'] - B - eps:g} for Section 5.")

    # ---- Assumptions 2 and 4 for Section 5's b(t), d(t), p_d(t) --------------------------------
    dist, ref = section5(), helix()
    t_d = dist.t
    yield ck.proof("A2 (b)", f"sup ||b(t)|| < um1 = {um1:g} (Assumption 2), Section 5's b(t), 0 <= t <= 1e6",
                   ca.norm_2(dist.expr[0:3]), um1, [t_d], [(0.0, 1e6)], names=["t"], tol=-1e-9,
                   note="um1 is not in the paper; the package's default (tpv_sym/params/README.md, "
                        "'Section 5 defaults', u_m1).")
    t_r = ref.t
    yield ck.proof("A2 (v_d')", "sup ||v_d'(t)|| + um1 < Um < g (Assumption 2), Section 5's helix, 0 <= t <= 1e6",
                   ca.vertcat(ca.norm_2(ref.expr[6:9]) + um1 - Um, Um - g), ca.DM.zeros(2), [t_r], [(0.0, 1e6)],
                   names=["t"], tol=-1e-9, note="v_d'' and v_d''' are bounded as well (sines of t/pi).")
    yield ck.proof("A4", "sup ||d(t)|| = J_bar d_bar is finite (Assumption 4): ||d(t)|| <= 0.21 N m, Section 5's d(t)",
                   ca.norm_2(dist.expr[3:6]), 0.21, [t_d], [(0.0, 1e6)], names=["t"])
