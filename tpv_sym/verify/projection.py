"""Lemma 1: properties p1-p4 of the smooth projection (6)-(8), on the code's Upsilon (38)."""
import casadi as ca

from ..layout import PAR, XC
from ..model import quaternion as quat
from ..model.projection import proj
from ..model.plant import ZHAT

__all__ = ["entries"]


def entries(ck):
    c = ck.ctx
    e, P = c.e, c.P
    Ups = -e["T"] * ca.dot(ca.tanh(e["s1"]), quat.rotation(c.s["q"]).T @ ZHAT)      # (38)
    B, eps, dl, n = P["proj_B"], P["proj_eps"], P["proj_delta"], P["proj_n"]
    th = c.c["theta_bar_hat"]

    def pr(u, t):
        return proj(u, t, B, eps, dl, n)

    edge = ca.sign(th) * (B + eps)
    yield ck.inequality("6-8 p1", "||theta_hat|| <= B + eps: at ||theta_hat|| = B + eps, theta_hat proj(Upsilon, "
                        "theta_hat) <= 0, so the bound is invariant", edge * pr(Ups, edge), 0 * th,
                        "Checked on the boundary with the code's Upsilon (38); a trajectory starting inside "
                        "cannot leave.")
    theta_bar = 1 / c.m - P["theta0"]
    tt = theta_bar - th
    yield ck.inequality("6-8 p2", "theta_tilde^T proj(Upsilon, theta_hat) >= theta_tilde^T Upsilon",
                        tt * Ups, tt * pr(Ups, th), "For |theta_bar| <= B (Remark 1) and |theta_hat| <= B + eps.")
    yield ck.inequality("6-8 p3", "||proj|| <= ||Upsilon|| (1 + (B + eps)/B)^2 + (B + eps)/(2 B^2) delta",
                        ca.fabs(pr(Ups, th)), ca.fabs(Ups) * (1 + (B + eps) / B) ** 2 + (B + eps) / (2 * B**2) * dl,
                        "The derivation gives the tighter ||Upsilon|| (1 + ((B + eps)/B)^2) + ...; the printed "
                        "bound is looser, so it holds as well.")
    K = 2 * (eps ** 2 + 2 * eps * B) ** (n + 1) * B ** 2
    varpi1 = ca.if_else(th ** 2 > B ** 2, (th ** 2 - B ** 2) ** (n + 1), 0)             # (7), exponent n + 1
    varpi2 = th * Ups + ca.sqrt((th * Ups) ** 2 + dl ** 2)                              # (8)
    yield ck.identity("6-8 (factored)", "proj(Upsilon, theta_hat) = Upsilon - varpi1 varpi2 theta_hat / (2 (eps^2 + "
                      "2 eps B)^(n+1) B^2) with varpi1, varpi2 as printed in (7)-(8): the code against the formula",
                      pr(Ups, th), Ups - varpi1 * varpi2 * th / K,
                      "The factored form the '6-8 p2 (box)' proofs use; samples on both sides of |theta_hat| = B.")
    ts, us = ca.SX.sym("ts"), ca.SX.sym("us")
    dpr = ca.Function("dpr", [ts, c.par, us], [ca.jacobian(proj(us, ts, B, eps, dl, n), ts)])
    h = 1e-14
    yield ck.identity("6-8 p4", "proj is C^n (n = 1): d proj/d theta_hat is continuous at theta_hat^2 = B^2",
                      dpr(B * (1 + h), c.par, Ups), dpr(B * (1 - h), c.par, Ups), mp=False, note=
                      "One-sided derivatives at B (1 +- 1e-14), with the code's Upsilon, equal to rounding in floating "
                      "point (a continuity check, not an identity: no 113-bit evaluation). The derivative of "
                      "max(t^2 - B^2, 0)^(n+1) is (n+1) max(.)^n 2t, continuous for n >= 1. (7) is printed with the "
                      "exponent 2 = n + 1 for n = 1; the code uses n + 1.")

    # ---- tpv_sym's sampled projection (variant theta_clip, model/sampled.py) --------------------
    # the law's own sampled step (Context.sampled_step) with theta_clip = 1, at the sampled states with a
    # period Ts from 1 ms to 10 s (log-uniform, from the sampled d): Euler steps of (38) inside and far
    # beyond the interval; the true theta_bar = 1/m - theta0 in [-B, B] (Remark 1)
    i = XC.index("theta_bar_hat")
    Ts = 10 ** (-3 + 4 * (c.d[0] + 0.5))
    clip = c.par[PAR.index("theta_clip")]

    def law(on, k=i):
        st = c.sampled_step(Ts)
        return [ca.substitute(v, clip, ca.DM(on)) for v in (st["xc_next"][k], st["health"])]
    euler = th + Ts * e["xc_dot"][i]                   # the step of (38) without the clip
    nxt, health = law(1.0)
    yield ck.inequality("6-8 p1, 38 (variant theta_clip)", "the law's sampled step with theta_clip lies in "
                        "[-(B + eps), B + eps] (p1 in sampled time: theta_hat >= theta0 - B - eps > 0)",
                        ca.fabs(nxt), B + eps + 0 * th,
                        "On the law's own sampled step (model/sampled.py), Ts from 1 ms to 10 s: a forward-Euler step "
                        "of (38) can leave the interval p1 keeps in continuous time; the clip puts it back.")
    yield ck.inequality("38 (variant theta_clip, V)", "(theta_bar - theta_bar_hat_next)^2 <= (theta_bar - step)^2 "
                        "for |theta_bar| <= B, step the unclipped Euler step: the clip never increases theta_tilde^2 "
                        "/ (2 lambda_theta) in V",
                        ca.if_else(health == 0, (theta_bar - nxt) ** 2, (theta_bar - euler) ** 2),
                        (theta_bar - euler) ** 2,
                        "The clip is the Euclidean projection onto a convex set that holds theta_bar, so it is "
                        "non-expansive toward it: the sampled step's V is at most the unclipped one's (where the "
                        "step is taken: health ok; the supervisor's hold keeps theta_bar_hat).")
    nxt0, health0 = law(0.0, slice(None))
    euler_all = c.xc + Ts * e["xc_dot"]              # every integrator of the law: (10), (17), (31), (37), (38), ...
    yield ck.identity("38 (variant theta_clip, off)", "with theta_clip = 0 the law's sampled step is the forward-Euler "
                      "step of every integrator of the law (xc + Ts xc'; (38)'s the paper's), bit for bit",
                      ca.if_else(health0 == 0, nxt0, euler_all), euler_all, mp=False,
                      note="Where the step is taken (health ok; the supervisor's hold keeps xc).  The other entries "
                      "are on the continuous law: this ties the sampled step the controller flies to it.")

    # ---- the integral action's projection (variant lambda_b, model/translational.py b_hat_dot) -----------
    # the law's own b_hat' (lambda_b = 1 substituted, as the paper's law has it at 0) on the edge of its disc,
    # the direction from the sampled d
    lam_b, bh = c.par[PAR.index("lambda_b")], c.c["b_hat"]
    direction = ca.vertcat(c.d[0], c.d[1], 0)
    edge_b = 1.1 * P["b_hat_bound"] * direction / ca.norm_2(direction)
    rate_b = ca.substitute(ca.substitute(e["b_hat_dot"], lam_b, ca.DM(1)), bh, edge_b)
    yield ck.inequality("6-8 p1, 15 (variant lambda_b)", "at ||b_hat|| = 1.1 b_hat_bound (B + eps of its projection "
                        "(6)-(8), eps = b_hat_bound/10), b_hat^T b_hat' <= 0 and b_hat_z' = 0: b_hat stays horizontal "
                        "in its disc", ca.vertcat(ca.dot(edge_b, rate_b), ca.fabs(rate_b[2])), ca.DM.zeros(2),
                        "On the law's own b_hat' (Lemma 1 p1): the disc the sampler draws b_hat from under the "
                        "integral action.")
