"""Witnesses against the paper's constants: the constant mu1 of (35) on the sampler's domain, and a
one-parameter family of closed-loop points along which ||s2|| grows.

mu1 of (35) is "an unknown constant" bounding a function of phi1_bar = sup ||phi1||,
phi2_bar = sup ||phi2||, ||b|| and |theta_tilde| T.  ``mu1_constant`` evaluates that bound
with each term at its sup over the domain the sampler draws from (core.Sampler): kappa1 >=
lowest_kappa1 = KAPPA_LOW kappa1(0) (no constant exists on all of (0, kappa1(0)]: phi1_bar grows like
1/kappa1), ||b|| < um1, |theta_tilde| <= 2 B + eps, T <= T_max of (63).  V_T' (36) contains
-(mu1 - mu1_hat) mu1_hat'/lambda_mu1 = -(mu1 - mu1_hat) ||s2||, so a larger mu1 only lowers V_T':
a violation of (34), (39) or (54) with this mu1 is one for every admissible smaller constant too,
and phi1_bar is taken as the Frobenius norm's sup (>= the 2-norm's) for the same reason.

``s2_family`` is the family of closed-loop points on the sliding surface (s1 = 0, kappa1 =
lowest_kappa1, Q = Q_d so q_tilde = 0, omega = omega_d so Omega = 0, F = 0, b = d = 0, the
Section 5 reference at rest, mass and initial estimates) with s2 = (r, 0, 0): there
phi1 = um1/(kappa1 sigma1) I, and s2^T A s2 ~ (k2 + k1 + um1/(kappa1 sigma1)) r^2 grows
faster than any term linear in ||s2||.  ``Checker.beyond_samples`` (core.py) locates the
smallest r at which a claim fails along it and keeps that point, re-evaluated at 113 bits,
as the witness.

``yaw_error_points`` are hover points (the reference at rest, s1 = s2 = 0, F = 0, b = d = 0, the
true mass equal to the estimate's 1/theta_hat) turned about the thrust axis by an angle a, with
omega = 0: the thrust direction is that of Q_d, so omega_d = omega_d' = 0, omega_tilde = 0 and
Omega = c1 q_tilde, q_tilde = (0, 0, sin(a/2)).  There every omega term of (51) vanishes and V_R'
differs from the printed right side of (51) by exactly kq q_tilde^T Omega = c1 kq ||q_tilde||^2.
``tilt_error_points`` are the same hover points tilted about a horizontal axis, held at rest by the
disturbance b that cancels the tilted thrust (||b|| < um1): again omega_d = omega_d' = 0, so (52) has
no slack on the tilt axes either.  ``attitude_error_points`` adds copies with the disturbance torque d
along Omega (where (48)'s vartheta1 = ||d|| is attained) and with a projected vartheta_i_hat in its
projection band.

A family is built for the parameters' gains; under a law with other gains (core.Context.mutate_law)
its points lose their property, and ``Points.refused`` says which (core.Checker then reports the
refusal as a verdict, never an exception).
"""
from __future__ import annotations

import math

import numpy as np

from ..layout import NREF, NX, NXC, X, XC
from .core import KAPPA_LOW, Sampler, kappa_range

__all__ = ["lowest_kappa1", "small_error_points", "SMALL_ERRORS", "mu1_constant", "s2_family", "yaw_error_points", "tilt_limit", "tilt_error_points",
           "attitude_error_points", "ATTITUDE_POINTS", "D_ALONG_OMEGA", "Points"]

def lowest_kappa1(params) -> float:
    """The sampler's lower end of kappa1: KAPPA_LOW kappa1(0) (core.Sampler: kappa1 in (0, kappa1(0)]), or the
    leak's floor (core.kappa_range)."""
    lo, hi = kappa_range(params, 1)
    return max(lo, KAPPA_LOW * hi)


def mu1_constant(params, kappa1_min: float | None = None) -> dict:
    """The left side of (35) with every term at its sup on the sampler's domain.

    phi1_bar: ||phi1||_F <= sqrt(3) um1/(kappa1 sigma1), attained at s1 = 0 ((25) corrected:
    phi1 = um1 (I - tanh tanh^T/r^2) h(s1)/r, r = sqrt(||tanh s1||^2 + (kappa1 sigma1)^2));
    phi2_bar: ||phi2|| = um1^2 lambda1 kappa1 sigma1^3 ||tanh s1||^2/r^4 <= um1^2 lambda1 sigma1/(4 kappa1)
    (max of u/(u + a^2)^2 at u = a^2); ||b|| < um1; |theta_tilde| <= 2 B + eps (|theta_bar| <= B,
    |theta_bar_hat| <= B + eps, Lemma 1 p1); T = ||F - g zhat||/theta_hat <= sqrt(2 Um^2 + (g + Um)^2)
    /(theta0 - B - eps) (63)."""
    P = params
    kappa1_min = lowest_kappa1(P) if kappa1_min is None else kappa1_min
    with np.errstate(over="ignore", invalid="ignore"):      # huge gains: inf, not OverflowError
        return _mu1_constant(P, np.float64(kappa1_min))


def _mu1_constant(P, kappa1_min):
    um1, Um = np.float64(P.um1), np.float64(P.Um)
    phi1_bar = math.sqrt(3) * um1 / (kappa1_min * P.sigma1)
    phi2_bar = um1 ** 2 * P.lambda1 * P.sigma1 / (4 * kappa1_min)
    T_max = np.sqrt(2 * Um ** 2 + (P.g + Um) ** 2) / (P.theta0 - P.proj_B - P.proj_eps)
    theta_T = (2 * P.proj_B + P.proj_eps) * T_max
    s3 = math.sqrt(3)
    second = (s3 * P.k2 + s3 * (1 + P.um1) + P.um1 + s3 + phi2_bar + 2 * math.sqrt(12) * P.g + theta_T)
    a_bar = P.k2 + phi1_bar + P.k1
    return {k: float(v) for k, v in (("mu1", a_bar * second), ("a_bar", a_bar), ("phi1_bar", phi1_bar),
                                     ("phi2_bar", phi2_bar), ("T_max", T_max), ("kappa1_min", kappa1_min))}


class Points:
    """Explicit closed-loop points in the sampler's layout (core.Context.inputs), evaluated like a
    Sampler (``values`` a list of (n, size) arrays).  ``refused``: None, or the one-line reason why
    the points do not have the property their family is built for (a law whose gains differ from
    the parameters' it was constructed with): they are still closed-loop points, so a violation
    there stands, but a claim holding there proves no more than the samples (core.Checker makes
    the entry not checkable)."""

    def __init__(self, values, refused=None):
        self.values = [np.asarray(v, float) for v in values]
        self.n = len(self.values[0])
        self.refused = refused

    evaluate = Sampler.evaluate

    def __add__(self, other):
        """The points of both (refused if either is)."""
        return Points([np.r_[a, b] for a, b in zip(self.values, other.values)],
                      "; ".join(r for r in (self.refused, other.refused) if r) or None)


def s2_family(ctx, radii, k=(0.01, 0.99, 0.0, 0.0, 0.0)):
    """Points of the family of the module docstring, one per radius r = ||s2||.  ``k`` =
    (delta1, delta2, vartheta1, vartheta2, mu1) of core.Context.k: delta2 close to its
    largest value k2 - delta1 that Theorem 1 allows (the most favourable to (39), (54))."""
    P = ctx.params
    n = len(radii)
    r = np.asarray(radii, float)
    x, ref, xc = np.zeros((n, NX)), np.zeros((n, NREF)), np.zeros((n, NXC))
    # s2 = F - f_d with F = 0 (u = 0), s1 = 0: f_d = v_d' - k1 v_tilde = k1^2 p_tilde (15), so
    # p_tilde = -s2/k1^2 and v_tilde = -k1 p_tilde (12).
    p = np.zeros((n, 3))
    with np.errstate(over="ignore"):          # a huge k1 (a Python float's ** would raise): p -> 0, refused below
        p[:, 0] = -r / np.float64(P.k1) ** 2
    x[:, X.slice("p")] = p
    x[:, X.slice("v")] = -P.k1 * p
    x[:, X.slice("q")] = [0, 0, 0, 1]
    xc[:, XC.slice("kappa1")] = lowest_kappa1(P)
    xc[:, XC.slice("kappa2")] = P.kappa2_0
    xc[:, XC.slice("mu1_hat")] = P.mu1_hat0
    xc[:, XC.slice("theta_bar_hat")] = P.theta_bar_hat0
    xc[:, XC.slice("vartheta1_hat")] = P.vartheta1_hat0
    xc[:, XC.slice("vartheta2_hat")] = P.vartheta2_hat0
    values = [x, xc, ref, np.zeros((n, 3)), np.zeros((n, 3)), np.zeros((n, 3)), np.full((n, 1), P.m),
              np.tile(np.asarray(P.J, float), (n, 1)), np.tile(P.controller_vector(), (n, 1)),
              np.tile(np.asarray(k, float), (n, 1)), np.zeros((n, 1))]
    pts = Points(values)
    # Q = Q_d (q_tilde = 0), then omega = omega_d (omega_tilde = 0, Omega = 0); omega_d does not
    # depend on omega, the second pass only confirms it
    for _ in range(2):
        qd, wd = pts.evaluate(ctx, [ctx.e["Q_d"], ctx.e["omega_d"]])
        pts.values[0][:, X.slice("q")] = qd
        pts.values[0][:, X.slice("omega")] = wd
    s2, om = pts.evaluate(ctx, [ctx.e["s2"], ctx.e["Omega"]])
    if not (np.allclose(np.linalg.norm(s2, axis=1), r, rtol=1e-9) and np.max(np.abs(om)) < 1e-9 * max(1, r.max())):
        pts.refused = ("the s2 family left its construction (||s2|| = r, Omega = 0 from the parameters' k1: "
                       f"||s2|| off by up to {np.max(np.abs(np.linalg.norm(s2, axis=1) - r)):.3g}, ||Omega|| up to "
                       f"{np.max(np.abs(om)):.3g}): the law's gains are not the parameters'")
    return pts


def _rest(ctx, n, k):
    """n copies of the hover point at rest (all zero, Q = identity, the initial estimates)."""
    P = ctx.params
    x, ref, xc = np.zeros((n, NX)), np.zeros((n, NREF)), np.zeros((n, NXC))
    x[:, X.slice("q")] = [0, 0, 0, 1]
    xc[:, XC.slice("kappa1")] = P.kappa1_0
    xc[:, XC.slice("kappa2")] = P.kappa2_0
    xc[:, XC.slice("mu1_hat")] = P.mu1_hat0
    xc[:, XC.slice("theta_bar_hat")] = P.theta_bar_hat0
    xc[:, XC.slice("vartheta1_hat")] = P.vartheta1_hat0
    xc[:, XC.slice("vartheta2_hat")] = P.vartheta2_hat0
    m = 1 / (P.theta0 + P.theta_bar_hat0)           # the estimate exact: the hover is an equilibrium
    return [x, xc, ref, np.zeros((n, 3)), np.zeros((n, 3)), np.zeros((n, 3)), np.full((n, 1), m),
            np.tile(np.asarray(P.J, float), (n, 1)), np.tile(P.controller_vector(), (n, 1)),
            np.tile(np.asarray(k, float), (n, 1)), np.zeros((n, 1))]


def yaw_error_points(ctx, angles, k=(0.5, 0.5, 0.0, 0.0, 0.0)):
    """Points of the yaw-error family of the module docstring, one per angle a (rad)."""
    a = np.asarray(angles, float)
    return _turned(ctx, np.c_[np.zeros((len(a), 2)), np.sin(a / 2)], np.cos(a / 2), k, "yaw-error")


def tilt_limit(params) -> float:
    """The largest tilt of tilt_error_points: the disturbance that holds the tilted hover at rest,
    ||b|| = 2 g sin(a/2), stays below um1 (Assumption 2) up to a = 2 asin(um1/(2 g))."""
    return 2 * math.asin(min(1.0, params.um1 / (2 * params.g)))


def tilt_error_points(ctx, fractions=(0.3, 0.6, 0.9), axes=((1, 0, 0), (0, 1, 0), (1, 1, 0)),
                      k=(0.5, 0.5, 0.0, 0.0, 0.0)):
    """Hover points (as yaw_error_points) tilted about horizontal ``axes`` by the angles ``fractions``
    of tilt_limit, with omega = 0 and the disturbance b that cancels the tilted thrust's acceleration,
    so that the vehicle is at rest (v' = 0): Q_d stays the identity and omega_d = omega_d' = 0,
    omega_tilde = 0, Omega = C1 q_tilde with q_tilde horizontal.  There, as at the yaw-error points,
    every omega term of (51) and the slack of (48)-(49) vanish (d = 0): V_R' = -Omega^T C2 Omega -
    kq q_tilde^T C1 q_tilde exactly, now on the tilt axes (the yaw-error points see only body z)."""
    a = np.asarray(fractions, float) * tilt_limit(ctx.params)
    n = np.asarray(axes, float)
    n = n / np.linalg.norm(n, axis=1, keepdims=True)
    ang = np.repeat(a, len(n))
    vec = np.tile(n, (len(a), 1)) * np.sin(ang / 2)[:, None]
    return _turned(ctx, vec, np.cos(ang / 2), k, "tilt-error", at_rest=True)


D_ALONG_OMEGA = 0.4     # N m: ||d|| of the attitude-error points with d along Omega (the sampler's |d_i| <= 0.5)


def attitude_error_points(ctx, k=(0.5, 0.5, 0.0, 0.0, 0.0)):
    """The yaw-error points (a = 0.5, 1, 2 rad) and the tilt-error points, each also with the disturbance
    torque d = D_ALONG_OMEGA Omega/||Omega||: where (48)-(52) have no slack on any body axis.  With that
    d, (48)'s vartheta1 = J_bar d_bar = ||d|| is attained (Omega^T d = ||Omega|| ||d||), so a law whose
    adaptation does not cancel vartheta1_tilde ||Omega|| (a dead-zone on (46), a wrong rate) shows too.
    ``k`` as in s2_family (vartheta1, vartheta2 = k[2], k[3] for the claims that take them as constants)."""
    pts = yaw_error_points(ctx, [0.5, 1.0, 2.0], k) + tilt_error_points(ctx, k=k)
    along = _d_along_omega(ctx, pts)
    return pts + along + _in_projection_band(ctx, along)


def _in_projection_band(ctx, pts):
    """A copy of ``pts`` with each projected vartheta_i_hat (vartheta_i_hat_bound > 0) in the middle of
    its projection's band [B, B + eps] = [bound/1.1, bound], where the projection slows the adaptation
    (no points when neither estimate is projected): there the cancellation of vartheta_tilde needs the
    true vartheta_i <= B (Lemma 1 p2), which d along Omega with ||d|| > bound does not give."""
    P = ctx.params
    out = Points([v[:0].copy() for v in pts.values], pts.refused)
    for name in ("vartheta1_hat", "vartheta2_hat"):
        bound = getattr(P, f"{name}_bound")
        if bound > 0:
            out = Points([v.copy() for v in pts.values], pts.refused) if not out.n else out
            out.values[1][:, XC.index(name)] = bound * (1 + 1.1) / (2 * 1.1)
    return out


def _d_along_omega(ctx, pts):
    """A copy of ``pts`` with d = D_ALONG_OMEGA Omega/||Omega|| (refused if that moves omega_d or omega_d')."""
    out = Points([v.copy() for v in pts.values], pts.refused)
    (Om,) = out.evaluate(ctx, [ctx.e["Omega"]])
    n = np.linalg.norm(Om, axis=1, keepdims=True)
    out.values[5][:] = D_ALONG_OMEGA * np.divide(Om, n, out=np.zeros_like(Om), where=n > 0)
    wd, wd_dot = out.evaluate(ctx, [ctx.e["omega_d"], ctx.D(ctx.e["omega_d"])])
    if not out.refused and np.max(np.abs(np.c_[wd, wd_dot])) >= 1e-9:
        out.refused = "the attitude-error points with d along Omega left their construction (omega_d or omega_d' is not 0)"
    return out


ATTITUDE_POINTS = ("the yaw- and tilt-error points (d = 0, d along Omega, projected vartheta_hat in its band; "
                   "witness.py)")


def _turned(ctx, q_vec, q_eta, k, name, at_rest=False):
    """The hover point of _rest turned by the unit quaternion (q_vec, q_eta); ``at_rest``: b set to
    cancel the thrust's acceleration.  ``refused`` names the first property of the family the law
    does not give (Points)."""
    n = len(q_eta)
    pts = Points(_rest(ctx, n, k))
    (qd,) = pts.evaluate(ctx, [ctx.e["Q_d"]])
    pts.values[0][:, X.slice("q")] = np.c_[q_vec, q_eta]
    if at_rest:
        (v_dot,) = pts.evaluate(ctx, [ctx.x_dot[X.slice("v")]])       # b = 0 at _rest: b enters v' with factor 1
        pts.values[4][:] = -v_dot
    qt, Om, wd, wd_dot, wt = pts.evaluate(ctx, [ctx.e["Q_tilde"][0:3], ctx.e["Omega"], ctx.e["omega_d"],
                                               ctx.D(ctx.e["omega_d"]), ctx.e["omega_tilde"]])
    C1 = ctx.params.c1 * np.array([1.0, 1.0, ctx.params.c1_yaw_ratio])
    checks = (("Q_d at hover is not the identity", np.allclose(qd, [0, 0, 0, 1], atol=1e-12)),
              ("q_tilde is not the turn", np.allclose(np.abs(qt), np.abs(q_vec), atol=1e-12)),
              ("omega_d, omega_d' or omega_tilde is not 0", np.max(np.abs(np.c_[wd, wd_dot, wt])) < 1e-9),
              ("Omega is not C1 q_tilde (43) with the parameters' c1, c1_yaw_ratio",
               np.allclose(Om, C1 * qt, atol=1e-12)))
    bad = [why for why, ok in checks if not ok]
    if bad:
        pts.refused = f"the {name} points left their construction ({bad[0]}): the law's gains are not the parameters'"
    return pts


SMALL_ERRORS = ("the small-error points (the samples with ||s2|| and ||Omega|| set to 0.1 to 10 times the law's "
                "dead-zone radii, or Phi2's layer kappa2 sigma2 and 0.05 rad/s where a dead-zone is off; witness.py)")


def small_error_points(ctx, sampler, seed=1):
    """Copies of the samples with s2 and Omega small: ||s2|| = r2 10^U(-1, 1), r2 = s2_dead_zone (or the
    sample's kappa2 sigma2, Phi2's layer, with the dead-zone off), and ||Omega|| = rO 10^U(-1, 1),
    rO = Omega_dead_zone (or 0.05 rad/s), in random directions; u (F = f_d + s2, |F_i| < Um) and omega
    (Omega is omega plus terms that do not depend on omega) are set to give them, and the samples where F
    would leave the saturation box are dropped.  At the samples themselves ||s2|| is seldom below 1 and
    the dead-zones' radii are small: a rate whose dead-zone or layer is wrong only near 0 shows here.
    ``refused`` when the law does not give the targets (a mutated law)."""
    P = ctx.params
    rng = np.random.default_rng(seed)
    pts = Points([v.copy() for v in sampler.values])
    n = pts.n

    def directions():
        d = rng.normal(size=(n, 3))
        return d / np.linalg.norm(d, axis=1, keepdims=True)
    xc = pts.values[1]
    r2 = P.s2_dead_zone if P.s2_dead_zone > 0 else xc[:, XC.index("kappa2")] * P.sigma2
    rO = P.Omega_dead_zone if P.Omega_dead_zone > 0 else 0.05
    s2_t = directions() * (r2 * 10 ** rng.uniform(-1, 1, n))[:, None]
    Om_t = directions() * (rO * 10 ** rng.uniform(-1, 1, n))[:, None]
    (fd,) = pts.evaluate(ctx, [ctx.e["f_d"]])
    F = fd + s2_t
    keep = np.all(np.abs(F) < P.Um * (1 - 1e-6), axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        xc[:, XC.slice("u")] = np.where(keep[:, None], P.Um * np.arctanh(F / P.Um), xc[:, XC.slice("u")])
    (Om,) = pts.evaluate(ctx, [ctx.e["Omega"]])
    pts.values[0][:, X.slice("omega")] += Om_t - Om
    out = Points([v[keep] for v in pts.values])
    if not out.n:                     # every sample's f_d outside the saturation box (few samples): no point
        return out
    s2, Om = out.evaluate(ctx, [ctx.e["s2"], ctx.e["Omega"]])
    if not (np.allclose(s2, s2_t[keep], rtol=1e-6, atol=1e-9) and np.allclose(Om, Om_t[keep], rtol=1e-6, atol=1e-9)):
        out.refused = ("the small-error points left their construction (s2 = F - f_d or Omega affine in omega with "
                       "slope 1 does not give the targets): the law is not the one they were built for")
    return out
