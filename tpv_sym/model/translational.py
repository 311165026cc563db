"""The translational laws, (9)-(38): the virtual control F and its adaptations.

Each function is a plain function of CasADi expressions; ``P`` maps the
parameter names of ``layout.CONTROLLER_PARAMS`` to expressions.

Departures from the printed text (the derivation wins; see VERIFICATION.md):
* (10)-(11): with f(u) = Um tanh(u/Um) (9), df/du = h(u/Um), not h(u); and
  the third entry of (11) is d tanh(u3)/du3 (printed with u2).  We use
  u' = h(u/Um)^-1 w = cosh^2(u/Um) w, which makes F' = w exactly.
"""
from __future__ import annotations

import casadi as ca

from .projection import proj

__all__ = ["ZHAT", "theta_hat", "f_sat", "u_dot", "s1", "Phi1", "kappa1_dot", "f_d", "um2", "Phi2",
           "kappa2_dot", "w_law", "mu1_hat_dot", "theta_bar_hat_dot", "translational_law"]

ZHAT = ca.DM([0, 0, 1])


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
    """kappa1' = -lambda1 um1 ||tanh s1|| sigma1 / sqrt(||tanh s1||^2 + (kappa1 sigma1)^2) (17)."""
    th = ca.tanh(s1_)
    nth2 = ca.dot(th, th)
    return -P["lambda1"] * P["um1"] * ca.sqrt(nth2) * P["sigma1"] / ca.sqrt(nth2 + (kappa1 * P["sigma1"]) ** 2)


def f_d(s1_, v_tilde, a_d, kappa1, P):
    """f_d = -k2 tanh(s1) - Phi1 + v_d' - k1 v_tilde (15)."""
    return -P["k2"] * ca.tanh(s1_) - Phi1(s1_, kappa1, P) + a_d - P["k1"] * v_tilde


def um2(mu1_hat, P):
    """um2 = mu1_hat + epsilon (after (36))."""
    return mu1_hat + P["epsilon"]


def Phi2(s2_, kappa2, mu1_hat, P):
    """Phi2 = um2 s2 / sqrt(||s2||^2 + (kappa2 sigma2)^2) (30)."""
    return um2(mu1_hat, P) * s2_ / ca.sqrt(ca.dot(s2_, s2_) + (kappa2 * P["sigma2"]) ** 2)


def kappa2_dot(s2_, kappa2, mu1_hat, P):
    """kappa2' = -lambda2 um2 ||s2|| sigma2 / sqrt(||s2||^2 + (kappa2 sigma2)^2) (31)."""
    n2 = ca.dot(s2_, s2_)
    return -P["lambda2"] * um2(mu1_hat, P) * ca.sqrt(n2) * P["sigma2"] / ca.sqrt(n2 + (kappa2 * P["sigma2"]) ** 2)


def w_law(s2_, v_tilde, j_d, kappa2, mu1_hat, P):
    """w = -k3 s2 - Phi2 + v_d'' + k1^2 v_tilde (29); F' = w."""
    return -P["k3"] * s2_ - Phi2(s2_, kappa2, mu1_hat, P) + j_d + P["k1"] ** 2 * v_tilde


def mu1_hat_dot(s2_, P):
    """mu1_hat' = lambda_mu1 ||s2|| (37)."""
    return P["lambda_mu1"] * ca.norm_2(s2_)


def theta_bar_hat_dot(T, s1_, R, theta_bar_hat, P):
    """theta_bar_hat' = lambda_theta proj(Upsilon, theta_bar_hat),
    Upsilon = -T tanh(s1)^T R(Q)^T zhat (38), with the projection (6)-(8)."""
    Upsilon = -T * ca.dot(ca.tanh(s1_), R.T @ ZHAT)
    return P["lambda_theta"] * proj(Upsilon, theta_bar_hat, P["proj_B"], P["proj_eps"],
                                    P["proj_delta"], P["proj_n"])


def translational_law(p, v, ref, xc, P):
    """Everything of (9)-(37) that does not need the extraction, as a dict.

    ``ref`` and ``xc`` are dicts of the fields of layout.REF and layout.XC.
    """
    p_tilde = p - ref["p_d"]
    v_tilde = v - ref["v_d"]
    F = f_sat(xc["u"], P)                                               # (9)
    s1_ = s1(p_tilde, v_tilde, P)                                       # (12)
    fd = f_d(s1_, v_tilde, ref["a_d"], xc["kappa1"], P)                 # (15)
    s2_ = F - fd                                                        # s2 = f(u) - f_d, after (21)
    w = w_law(s2_, v_tilde, ref["j_d"], xc["kappa2"], xc["mu1_hat"], P)  # (29)
    return {
        "p_tilde": p_tilde, "v_tilde": v_tilde, "F": F, "s1": s1_, "f_d": fd, "s2": s2_, "w": w,
        "Phi1": Phi1(s1_, xc["kappa1"], P),
        "Phi2": Phi2(s2_, xc["kappa2"], xc["mu1_hat"], P),
        "u_dot": u_dot(xc["u"], w, P),                                  # (10)
        "kappa1_dot": kappa1_dot(s1_, xc["kappa1"], P),                 # (17)
        "kappa2_dot": kappa2_dot(s2_, xc["kappa2"], xc["mu1_hat"], P),  # (31)
        "mu1_hat_dot": mu1_hat_dot(s2_, P),                             # (37)
        "theta_hat": theta_hat(xc["theta_bar_hat"], P),
    }
