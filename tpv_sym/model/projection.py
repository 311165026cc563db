"""The smooth projection operator of Lemma 1, (6)-(8) (Cai, de Queiroz, Dawson 2006).

proj(Upsilon, theta_hat) = Upsilon - varpi1 varpi2 / (2 (eps^2 + 2 eps B)^(n+1) B^2) theta_hat   (6)
varpi1 = (theta_hat^T theta_hat - B^2)^(n+1) if theta_hat^T theta_hat > B^2, else 0            (7)
varpi2 = theta_hat^T Upsilon + sqrt((theta_hat^T Upsilon)^2 + delta^2)                        (8)

Printed (7) has the exponent 2, which is n + 1 for the paper's n = 1; the
general operator of [9] (C^n, property p4) needs n + 1, which is what is coded.
The ``if`` of (7) is written as max(., 0)^(n+1): the same values, no branch,
and no pow of a negative base for non-integer n.
"""
from __future__ import annotations

import casadi as ca

__all__ = ["proj", "proj_bounded", "dead_zone", "DEAD_ZONE_BOUND", "clip_to_band"]


def proj(Upsilon, theta_hat, B, eps, delta, n):
    """(6)-(8) for a vector or scalar estimate ``theta_hat`` and update ``Upsilon``."""
    tt = ca.dot(theta_hat, theta_hat)
    ty = ca.dot(theta_hat, Upsilon)
    varpi1 = ca.fmax(tt - B**2, 0) ** (n + 1)                      # (7)
    varpi2 = ty + ca.sqrt(ty**2 + delta**2)                        # (8)
    return Upsilon - varpi1 * varpi2 / (2 * (eps**2 + 2 * eps * B) ** (n + 1) * B**2) * theta_hat  # (6)


def proj_bounded(Upsilon, estimate, bound, n):
    """The projection (6)-(8) of a scalar estimate of a nonnegative bound onto [0, ``bound``]
    (tpv_sym's variant, params/variants.py): B = bound/1.1, eps = B/10, delta = B/10, so that
    B + eps = bound (p1); Upsilon itself with bound = 0 (the paper's law, no projection).

    The laws it is used on, (37), (46)-(47), have Upsilon >= 0 at estimate = 0 (their rates are
    norms, the leaks vanish there), so an estimate starting in [0, bound] stays there; Lemma 1
    p2, theta_tilde proj >= theta_tilde Upsilon, holds for a true bound in [0, B]; p4: C^n."""
    on = bound > 0
    B = ca.if_else(on, bound, 1) / 1.1
    return ca.if_else(on, proj(Upsilon, estimate, B, B / 10, B / 10, n), Upsilon)


DEAD_ZONE_BOUND = (1 + 2 ** 0.5) / 2      # sup over x >= 0 of (1 - dead_zone(x, r)) x / r


def dead_zone(x, r):
    """The smooth dead-zone factor of tpv_sym's variant (params/variants.py): for a norm x >= 0,
    D = u^2 / (u^2 + r^2), u = max(x - r, 0): 0 on x <= r (adaptation off inside the noise ball),
    C^1 across x = r, -> 1 as x grows; (1 - D) x <= DEAD_ZONE_BOUND r.  r = 0: exactly 1 (the
    paper's law)."""
    on = r > 0
    u = ca.fmax(x - r, 0)
    rs = ca.if_else(on, r, 1)
    return ca.if_else(on, u ** 2 / (u ** 2 + rs ** 2), 1)


def clip_to_band(theta_hat, B, eps, on):
    """tpv_sym's sampled projection (variant theta_clip, model/sampled.py): ``theta_hat`` clipped to
    [-(B + eps), B + eps] where ``on`` > 0, else unchanged (the paper's law).

    In continuous time (6)-(8) keeps theta_hat in that interval (Lemma 1 p1) and the clip never
    acts.  A forward-Euler step of theta_hat' = lambda proj(Upsilon, theta_hat) can leave it: in the
    band B < |theta_hat| < B + eps the correction of (6) has the slope about 27.5 |Upsilon| / B
    (eps = B/10), so a step with lambda Ts |Upsilon| beyond about eps overshoots the band, where
    varpi1 (7) grows as (theta_hat^2 - B^2)^(n+1) and the next step throws theta_hat across 0.
    The clip is the Euclidean projection onto the interval: for a true value |theta| <= B
    (Remark 1) it never increases |theta - theta_hat|, so the step keeps the sign of the
    theta_tilde^2 / (2 lambda) term of V (verify/projection.py)."""
    edge = B + eps
    return ca.if_else(on > 0, ca.fmin(ca.fmax(theta_hat, -edge), edge), theta_hat)
