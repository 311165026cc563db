"""The translational laws, (9)-(38): the virtual control F and its adaptations.

Each function is a plain function of CasADi expressions; ``P`` maps the
parameter names of ``layout.CONTROLLER_PARAMS`` to expressions.

Variants, not the paper's law (Params fields, 0 = the paper's law exactly; params/variants.py):
* kappa1_leak, kappa2_leak: (17) and (31) only decrease kappa1, kappa2, which reach 0 (Phi1,
  Phi2 singular) after a long enough flight whenever s1, s2 do not settle exactly (noise,
  sampling, rotor lag; with Section 5's gains in continuous time kappa1 reaches 0 near
  5556 s).  The leak toward kappa(0),
      kappa1' = (17) + lambda1 um1 kappa1_leak (kappa1(0) - kappa1),
      kappa2' = (31) + lambda2 um2 kappa2_leak (kappa2(0) - kappa2),
  keeps kappa1 >= kappa1(0) - sigma1/kappa1_leak and kappa2 >= kappa2(0) - sigma2/kappa2_leak
  for ever (at that floor the rate is >= 0, since (17) >= -lambda1 um1 sigma1), positive when
  kappa1_leak > sigma1/kappa1(0).  In V1T (13), V2T (22) it adds um1 kappa1_leak kappa1
  (kappa1(0) - kappa1) <= um1 kappa1_leak kappa1(0)^2/4 (and the like for kappa2): V' <= -W + c,
  uniform ultimate boundedness instead of convergence to 0 (verify, entries "variant").
* mu1_leak: sigma-modification of (37), mu1_hat' = lambda_mu1 (||s2|| - mu1_leak mu1_hat):
  with measurement noise ||s2|| never settles and (37) integrates it without bound; the leak
  keeps mu1_hat <= max(mu1_hat(0), sup||s2|| / mu1_leak), at the cost mu1_leak mu1^2/4 in V'.
* mu1_hat_bound: projection (6)-(8) of mu1_hat onto [0, mu1_hat_bound] (projection.proj_bounded):
  bounded whatever the noise, and the sign of V' kept (Lemma 1 p2) while mu1 <= mu1_hat_bound/1.1.
* s2_dead_zone: (37) with ||s2|| times the smooth dead-zone D(||s2||, r) (projection.dead_zone):
  no adaptation while ||s2|| <= r (the noise level); V' gains (mu1 - mu1_hat)(1 - D)||s2|| <=
  |mu1 - mu1_hat| 1.21 r, a bounded term once mu1_hat is (ultimate boundedness).

* lambda_b, b_hat_bound: integral action, an adaptive estimate b_hat of the constant horizontal
  part of b(t) (an xc state, b_hat_z = 0), subtracted in (15), f_d = ... - b_hat, with
      b_hat' = lambda_b proj(H tanh s1, b_hat),  H = diag(1, 1, 0)
  (the projection (6)-(8), radius b_hat_bound).  (21) needs um1 > ||b||: a constant drag beyond
  um1 + k2 makes the vehicle drift downwind.  With b = b_c + b_v (b_c constant and horizontal),
  V1T + ||b_c - b_hat||^2/(2 lambda_b) has tanh(s1)^T (b - b_hat) - (b_c - b_hat)^T H tanh(s1) =
  tanh(s1)^T b_v: only um1 > ||b_v|| is needed (Lemma 1 p2 keeps the sign with the projection
  when ||b_c|| <= b_hat_bound); the bounded b_hat' adds bounded terms to s2' (24)-(26), absorbed
  by mu1 (35) like the others.  Only the horizontal axes: along the vertical the mass estimate
  (38) already integrates s1 (near hover theta_bar_hat' ~ -lambda_theta m g s1_z), and a second
  integrator on s1_z is redundant (only the sum of the two is determined; with b_hat on all three
  axes RotorPy's Crazyflie hover oscillated vertically, 9.7 mm RMS against 3.7 mm without the
  variant); a constant vertical push is the mass estimate's, within its interval (6)-(8).  The
  recovery supervisor (model/supervisor.py) freezes b_hat while F is saturated, as theta_bar_hat.
* b_hat_gate: the gate r of the integral action, b_hat' = lambda_b rho proj(H tanh s1, b_hat) with
  rho = r/sqrt(r^2 + 2 V1T), V1T = sum log cosh s1_i (13) (rho = 1 at r = 0): a start from an
  offset winds b_hat up while ||s1|| is far outside Phi1's layer, and its tail decays at the slow
  pole.  With Gamma(V1T) = r^2 (sqrt(1 + 2 V1T/r^2) - 1), Gamma' = rho in (0, 1],
  Gamma(V1T) + ||b_c - b_hat||^2/(2 lambda_b) has the cross term cancelled as above and every
  other term of V1T' scaled by rho (verify, entries "variant lambda_b, b_hat_gate").  That leaves
  the mass estimate: Gamma(V1T)' holds rho theta_tilde Upsilon, and (38)'s term theta_tilde^2/(2
  lambda_theta) of (36) cancels only the unscaled theta_tilde Upsilon, so (rho - 1) theta_tilde
  Upsilon remains, without a sign outside the layer.
* theta_gate (0 or 1): (38) gated by the same rho, theta_bar_hat' = lambda_theta rho proj(Upsilon,
  theta_bar_hat).  Then V = Gamma(V1T) + kappa1^2/(2 lambda1) + V2T (22) + theta_tilde^2/(2
  lambda_theta) + mu1_tilde^2/(2 lambda_mu1) + ||b_c - b_hat||^2/(2 lambda_b) has
      V' = rho [-k2 ||tanh s1||^2 - tanh(s1)^T Phi1 + tanh(s1)^T (s2 + F_tilde + b_v)]
           + kappa1 kappa1'/lambda1 + rho theta_tilde (Upsilon - proj(Upsilon))
           + rho (b_c - b_hat)^T (H tanh s1 - proj(H tanh s1)) + V2T' - mu1_tilde ||s2||,
  the theta_tilde and b_c - b_hat cross terms both rho times Lemma 1 p2's sign (<= 0), and with
  (15)-(17) rho (-tanh^T Phi1) + kappa1 kappa1'/lambda1 <= -rho um1 ||tanh s1|| (rho <= 1): (21) with
  its s1 terms times rho and no theta_tilde term left, so (39) holds with -rho (k2 - d1 - d2)
  ||tanh s1||^2 - rho (um1 - ||b_v||) ||tanh s1|| (V2T' is (33): its theta_tilde term is mu1's (35)
  as in the paper, b_hat' enters s2' bounded).  The projection keeps theta_bar_hat in its interval
  (rho > 0 only rescales the rate; Lemma 1 p1).  The cost: the mass estimate slows while V1T is
  large (a take-off, a mismatch), as b_hat does (verify, entry "21, 38 (variant lambda_b,
  b_hat_gate, theta_gate)"); off in Params.for_vehicle (theta_gate=True turns it on), whose
  default is thus certified in its b_hat terms only (params README: the measured cost).
* b_hat_gate_floor: the floor rho_min in [0, 1] of the gate, rho_f = rho_min + (1 - rho_min) rho on
  b_hat' and (with theta_gate) on (38).  rho ~ r/sqrt(2 V1T) outside the layer starves both
  estimates while V1T is large (a start 0.6 m off a circle with the mass 20 % off: rho ~ 0.09 for a
  second, the mass learnt ten times slower); rho_f >= rho_min bounds that.  rho_f = Gamma_f'(V1T)
  of Gamma_f(V) = rho_min V + (1 - rho_min) Gamma(V), positive definite and radially unbounded for
  rho_min > 0 as Gamma is, Gamma_f' in [rho_min, 1]: the argument above holds with Gamma_f for Gamma
  and rho_f for rho, both estimates gated by the same rho_f (verify, entries "(variant ...,
  b_hat_gate_floor)"); rho_min = 0 is the gate above exactly, rho_min = 1 no gate.
* drag_ned_xy, drag_ned_z (the drag extension, [1/s]): the plant (1a) with a known linear drag,
  b = -D_ned v + b_v, D_ned = diag(drag_ned_xy, drag_ned_xy, drag_ned_z) in the paper's inertial
  frame (NED).  The law compensates the reference's drag:
      f_d = (15) + D_ned v_d,   w = (29) + D_ned v_d',
  the second the exact derivative of the first, so s2' is the paper's and mu1 (35) unchanged, and
  s1' is the paper's with b_v - D_ned v_tilde in place of b.  -D_ned v_tilde is the plant's damping
  of the tracking error: tanh(s1)^T (-D_ned v_tilde) <= k1 max(D) ||tanh s1|| ||p_tilde|| (v_tilde =
  s1 - k1 p_tilde, tanh(s1)^T D_ned s1 >= 0), so (21) holds with ||b|| replaced by ||b_v|| + k1
  max(D) ||p_tilde||: um1 must exceed the rest of b and the tracking error's drag, no longer the
  drag of the whole speed (verify/drag.py).  The measured velocity v in place of v_d would cancel
  the drag exactly, but it is positive velocity feedback that the rotors deliver late: on RotorPy's
  brushless Crazyflie it flew the hover in wind at 37 mm against 1.1 without (params README).

Departures from the printed text (the derivation wins; see VERIFICATION.md):
* (10)-(11): with f(u) = Um tanh(u/Um) (9), df/du = h(u/Um), not h(u); and
  the third entry of (11) is d tanh(u3)/du3 (printed with u2).  We use
  u' = h(u/Um)^-1 w = cosh^2(u/Um) w, which makes F' = w exactly.
"""
from __future__ import annotations

import casadi as ca

from .plant import ZHAT
from .projection import dead_zone, proj, proj_bounded

__all__ = ["HORIZONTAL", "theta_hat", "f_sat", "u_dot", "s1", "Phi1", "kappa1_dot", "drag_ned", "f_d", "um2", "Phi2",
           "kappa2_dot", "w_law", "mu1_hat_dot", "theta_gate_factor", "theta_bar_hat_dot", "log_cosh", "V1T", "b_hat_gate", "b_hat_dot",
           "translational_law"]

HORIZONTAL = ca.DM([1, 1, 0])      # H of the integral action (variant lambda_b): b_hat acts horizontally


def theta_hat(theta_bar_hat, P):
    """theta_hat = theta0 + theta_bar_hat, the estimate of 1/m (Sec. 3, Assumption 1)."""
    return P["theta0"] + theta_bar_hat


def f_sat(u, P):
    """F = f(u) = Um tanh(u/Um), componentwise, |F_i| < Um (9)."""
    return P["Um"] * ca.tanh(u / P["Um"])


def u_dot(u, w, P):
    """u' = h(u/Um)^-1 w (10)-(11, corrected), so that F' = w."""
    return ca.cosh(u / P["Um"]) ** 2 * w


def s1(p_tilde, v_tilde, P):
    """s1 = v_tilde + k1 p_tilde (12)."""
    return v_tilde + P["k1"] * p_tilde


def Phi1(s1_, kappa1, P):
    """Phi1 = um1 tanh(s1) / sqrt(||tanh s1||^2 + (kappa1 sigma1)^2) (16)."""
    th = ca.tanh(s1_)
    return P["um1"] * th / ca.sqrt(ca.dot(th, th) + (kappa1 * P["sigma1"]) ** 2)


def kappa1_dot(s1_, kappa1, P):
    """kappa1' = -lambda1 um1 ||tanh s1|| sigma1 / sqrt(||tanh s1||^2 + (kappa1 sigma1)^2) (17),
    plus the variant's leak lambda1 um1 kappa1_leak (kappa1(0) - kappa1) (0 with the paper's law)."""
    th = ca.tanh(s1_)
    nth2 = ca.dot(th, th)
    paper = -P["lambda1"] * P["um1"] * ca.sqrt(nth2) * P["sigma1"] / ca.sqrt(nth2 + (kappa1 * P["sigma1"]) ** 2)
    return paper + P["lambda1"] * P["um1"] * P["kappa1_leak"] * (P["kappa1_target"] - kappa1)


def drag_ned(v_ned, P):
    """D_ned v_ned, D_ned = diag(drag_ned_xy, drag_ned_xy, drag_ned_z) [1/s] (0 with the paper's law):
    the drag extension's known linear drag -D_ned v_ned, a vector and D_ned in the paper's inertial
    frame (NED)."""
    return ca.vertcat(P["drag_ned_xy"] * v_ned[0], P["drag_ned_xy"] * v_ned[1], P["drag_ned_z"] * v_ned[2])


def f_d(s1_, v_tilde, a_d, kappa1, P, b_hat=0, v_d=None):
    """f_d = -k2 tanh(s1) - Phi1 + v_d' - k1 v_tilde (15), minus the variant's b_hat (0 with the
    paper's law: lambda_b = 0 keeps b_hat at its start 0), plus the drag extension's feedforward
    D_ned v_d of the reference's drag (drag_ned; 0 with the paper's law; ``v_d`` None: no term)."""
    fd = -P["k2"] * ca.tanh(s1_) - Phi1(s1_, kappa1, P) + a_d - P["k1"] * v_tilde - b_hat
    return fd if v_d is None else fd + drag_ned(v_d, P)


def log_cosh(x):
    """log cosh x entrywise, as |x| + log(1 + exp(-2|x|)) - log 2 (cosh overflows beyond |x| ~ 710)."""
    a = ca.fabs(x)
    return a + ca.log(1 + ca.exp(-2 * a)) - ca.log(2.0)


def V1T(s1_):
    """V1T's s1 part, sum log cosh s1_i (13)."""
    return ca.sum1(log_cosh(s1_))


def b_hat_gate(s1_, P):
    """rho_f = rho_min + (1 - rho_min) rho in [rho_min, 1], rho = r/sqrt(r^2 + 2 V1T) in (0, 1], r =
    b_hat_gate (rho = 1 where r = 0, the ungated law), rho_min = b_hat_gate_floor (0: rho_f = rho
    exactly): the gate of the integral action (variant), ~ r/sqrt(r^2 + ||s1||^2) near s1 = 0, and
    Gamma_f'(V1T) of Gamma_f = rho_min V1T + (1 - rho_min) Gamma (module docstring)."""
    r, f = P["b_hat_gate"], P["b_hat_gate_floor"]
    rho = ca.if_else(r > 0, r / ca.sqrt(r * r + 2 * V1T(s1_)), 1.0)
    return f + (1 - f) * rho


def b_hat_dot(s1_, b_hat, P):
    """b_hat' = lambda_b rho proj(H tanh s1, b_hat), H = diag(1, 1, 0) (the variant's integral action on
    the horizontal axes; projection (6)-(8) onto ||b_hat|| <= b_hat_bound + eps with eps = delta =
    b_hat_bound/10, n = proj_n; b_hat_z stays at its start 0: the projection's correction is along
    b_hat), rho the gate b_hat_gate(s1) (1 when b_hat_gate = 0)."""
    B = P["b_hat_bound"]
    return P["lambda_b"] * b_hat_gate(s1_, P) * proj(HORIZONTAL * ca.tanh(s1_), b_hat, B, B / 10, B / 10,
                                                     P["proj_n"])


def um2(mu1_hat, P):
    """um2 = mu1_hat + epsilon (after (36))."""
    return mu1_hat + P["epsilon"]


def Phi2(s2_, kappa2, mu1_hat, P):
    """Phi2 = um2 s2 / sqrt(||s2||^2 + (kappa2 sigma2)^2) (30)."""
    return um2(mu1_hat, P) * s2_ / ca.sqrt(ca.dot(s2_, s2_) + (kappa2 * P["sigma2"]) ** 2)


def kappa2_dot(s2_, kappa2, mu1_hat, P):
    """kappa2' = -lambda2 um2 ||s2|| sigma2 / sqrt(||s2||^2 + (kappa2 sigma2)^2) (31),
    plus the variant's leak lambda2 um2 kappa2_leak (kappa2(0) - kappa2) (0 with the paper's law)."""
    n2 = ca.dot(s2_, s2_)
    u2 = um2(mu1_hat, P)
    paper = -P["lambda2"] * u2 * ca.sqrt(n2) * P["sigma2"] / ca.sqrt(n2 + (kappa2 * P["sigma2"]) ** 2)
    return paper + P["lambda2"] * u2 * P["kappa2_leak"] * (P["kappa2_target"] - kappa2)


def w_law(s2_, v_tilde, j_d, kappa2, mu1_hat, P, a_d=None):
    """w = -k3 s2 - Phi2 + v_d'' + k1^2 v_tilde (29); F' = w.  Plus D_ned v_d', the exact derivative
    of the drag extension's feedforward D_ned v_d in f_d (0 with the paper's law; ``a_d`` = v_d'
    None: no term), so that s2' is the paper's."""
    w = -P["k3"] * s2_ - Phi2(s2_, kappa2, mu1_hat, P) + j_d + P["k1"] ** 2 * v_tilde
    return w if a_d is None else w + drag_ned(a_d, P)


def mu1_hat_dot(s2_, P, mu1_hat=0):
    """mu1_hat' = lambda_mu1 ||s2|| (37), minus the variant's leak lambda_mu1 mu1_leak mu1_hat, with
    the variants' dead-zone D(||s2||, s2_dead_zone) on ||s2|| and projection onto [0,
    mu1_hat_bound] (projection.py; each exactly the paper's law at 0)."""
    n2 = ca.norm_2(s2_)
    Upsilon = dead_zone(n2, P["s2_dead_zone"]) * n2 - P["mu1_leak"] * mu1_hat
    return P["lambda_mu1"] * proj_bounded(Upsilon, mu1_hat, P["mu1_hat_bound"], P["proj_n"])


def theta_gate_factor(s1_, P):
    """1 + theta_gate (rho_f - 1): the gate rho_f of b_hat_gate(s1) (with its floor) with the variant
    theta_gate = 1, exactly 1 with 0 (the paper's (38)) and wherever b_hat_gate = 0 (rho = 1)."""
    return 1 + P["theta_gate"] * (b_hat_gate(s1_, P) - 1)


def theta_bar_hat_dot(T, s1_, R, theta_bar_hat, P):
    """theta_bar_hat' = lambda_theta proj(Upsilon, theta_bar_hat),
    Upsilon = -T tanh(s1)^T R(Q)^T zhat (38), with the projection (6)-(8); times the integral action's
    gate rho with the variant theta_gate = 1 (theta_gate_factor; the module docstring has the Lyapunov
    function it completes)."""
    Upsilon = -T * ca.dot(ca.tanh(s1_), R.T @ ZHAT)
    return P["lambda_theta"] * theta_gate_factor(s1_, P) * proj(Upsilon, theta_bar_hat, P["proj_B"], P["proj_eps"],
                                                                P["proj_delta"], P["proj_n"])


def translational_law(p, v, ref, xc, P):
    """Everything of (9)-(37) that does not need the extraction, as a dict.

    ``ref`` and ``xc`` are dicts of the fields of layout.REF and layout.XC.
    """
    p_tilde = p - ref["p_d"]
    v_tilde = v - ref["v_d"]
    F = f_sat(xc["u"], P)                                               # (9)
    s1_ = s1(p_tilde, v_tilde, P)                                       # (12)
    fd = f_d(s1_, v_tilde, ref["a_d"], xc["kappa1"], P, xc["b_hat"], ref["v_d"])  # (15) - b_hat + D_ned v_d
    s2_ = F - fd                                                        # s2 = f(u) - f_d, after (21)
    w = w_law(s2_, v_tilde, ref["j_d"], xc["kappa2"], xc["mu1_hat"], P, ref["a_d"])  # (29) + D_ned v_d'
    return {
        "p_tilde": p_tilde, "v_tilde": v_tilde, "F": F, "s1": s1_, "f_d": fd, "s2": s2_, "w": w,
        "Phi1": Phi1(s1_, xc["kappa1"], P),
        "Phi2": Phi2(s2_, xc["kappa2"], xc["mu1_hat"], P),
        "u_dot": u_dot(xc["u"], w, P),                                  # (10)
        "kappa1_dot": kappa1_dot(s1_, xc["kappa1"], P),                 # (17)
        "kappa2_dot": kappa2_dot(s2_, xc["kappa2"], xc["mu1_hat"], P),  # (31)
        "mu1_hat_dot": mu1_hat_dot(s2_, P, xc["mu1_hat"]),              # (37)
        "theta_hat": theta_hat(xc["theta_bar_hat"], P),
        "b_hat_dot": b_hat_dot(s1_, xc["b_hat"], P),                    # variant lambda_b
    }
