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

__all__ = ["proj"]


def proj(Upsilon, theta_hat, B, eps, delta, n):
    """(6)-(8) for a vector or scalar estimate ``theta_hat`` and update ``Upsilon``."""
    tt = ca.dot(theta_hat, theta_hat)
    ty = ca.dot(theta_hat, Upsilon)
    varpi1 = ca.fmax(tt - B**2, 0) ** (n + 1)                      # (7)
    varpi2 = ty + ca.sqrt(ty**2 + delta**2)                        # (8)
    return Upsilon - varpi1 * varpi2 / (2 * (eps**2 + 2 * eps * B) ** (n + 1) * B**2) * theta_hat  # (6)
