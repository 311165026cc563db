"""The Section 5 closed loop written by hand in NumPy: what a user without tpv_sym would
write for scipy.integrate.solve_ivp.  Written for the benchmark, independently of the
CasADi model (omega_d from the closed form (68) with its (1,3) sign corrected, derivatives
of the helix by hand), and checked against tpv_sym's right-hand side at random points.
"""
import math

import numpy as np

from tpv_sym.params import Params

ZHAT = np.array([0.0, 0.0, 1.0])


def skew(x):
    return np.array([[0, -x[2], x[1]], [x[2], 0, -x[0]], [-x[1], x[0], 0]])


def rot(q):
    v, e = q[:3], q[3]
    return (e * e - v @ v) * np.eye(3) + 2 * np.outer(v, v) - 2 * e * skew(v)


def qmul(a, b):
    va, ea, vb, eb = a[:3], a[3], b[:3], b[3]
    return np.r_[va * eb + vb * ea + np.cross(va, vb), ea * eb - va @ vb]


def make_rhs(P: Params):
    g, Um, um1 = P.g, P.Um, P.um1
    k1, k2, k3 = P.k1, P.k2, P.k3
    m, J = P.m, np.array(P.J)
    pi = math.pi

    def rhs(t, z):
        p, v, q, w = z[0:3], z[3:6], z[6:10], z[10:13]
        u, kap1, kap2, mu1, tb, th1, th2 = z[13:16], z[16], z[17], z[18], z[19], z[20], z[21]
        s, c = math.sin(t / pi), math.cos(t / pi)
        pd = np.array([2 * s, 2 * c, 0.1 * t])
        vd = np.array([2 / pi * c, -2 / pi * s, 0.1])
        ad = np.array([-2 / pi**2 * s, -2 / pi**2 * c, 0.0])
        jd = np.array([-2 / pi**3 * c, 2 / pi**3 * s, 0.0])
        b = np.array([0.2 * math.sin(0.2 * t), 0.1 * math.cos(0.1 * t), 0.15 * math.cos(0.01 * t)])
        d = np.array([0.1 * math.sin(0.5 * t), 0.1 * math.cos(t), -0.15 * math.cos(0.25 * t)])
        pt, vt = p - pd, v - vd
        F = Um * np.tanh(u / Um)
        s1 = vt + k1 * pt
        th = np.tanh(s1)
        nth = math.sqrt(th @ th)
        r1 = math.sqrt(th @ th + (kap1 * P.sigma1) ** 2)
        Phi1 = um1 * th / r1
        fd = -k2 * th - Phi1 + ad - k1 * vt
        s2 = F - fd
        ns2 = math.sqrt(s2 @ s2)
        um2 = mu1 + P.epsilon
        r2 = math.sqrt(s2 @ s2 + (kap2 * P.sigma2) ** 2)
        wv = -k3 * s2 - um2 * s2 / r2 + jd + k1**2 * vt
        Fg = F - g * ZHAT
        l1 = math.sqrt(Fg @ Fg)
        theta_hat = P.theta0 + tb
        T = l1 / theta_hat
        eta_d = math.sqrt(0.5 + (g - F[2]) / (2 * l1))
        Qd = np.r_[np.array([F[1], -F[0], 0.0]) / (2 * l1 * eta_d), eta_d]
        l2 = l1 + g - F[2]
        F1, F2 = F[0], F[1]
        Xi = np.array([[-F1 * F2, -F2**2 + l1 * l2, F2 * l2],
                       [F1**2 - l1 * l2, F1 * F2, -F1 * l2],
                       [F2 * l1, -F1 * l1, 0.0]]) / (l1**2 * l2)
        wd = Xi @ wv
        R = rot(q)
        Ups = -T * th @ (R.T @ ZHAT)
        tt = tb * tb
        varpi1 = max(tt - P.proj_B**2, 0.0) ** (P.proj_n + 1)
        varpi2 = tb * Ups + math.sqrt((tb * Ups) ** 2 + P.proj_delta**2)
        proj = Ups - varpi1 * varpi2 / (2 * (P.proj_eps**2 + 2 * P.proj_eps * P.proj_B) ** (P.proj_n + 1)
                                        * P.proj_B**2) * tb
        Qt = qmul(np.r_[-Qd[:3], Qd[3]], q)
        qt = Qt[:3]
        wt = w - rot(Qt) @ wd
        Om = wt + P.c1 * qt
        nOm, nwt = math.sqrt(Om @ Om), math.sqrt(wt @ wt)
        r = math.sqrt(Om @ Om + P.nu_eps**2)
        nu = (Om / r if r > 0 else 0 * Om) * (th1 + th2 * nwt)
        Gam = -P.c2 * Om - P.kq * qt - nu
        E = np.vstack([q[3] * np.eye(3) + skew(q[:3]), -q[:3]])
        return np.r_[
            v, g * ZHAT - T / m * (R.T @ ZHAT) + b, 0.5 * E @ w, (Gam - np.cross(w, J * w) + d) / J,
            np.cosh(u / Um) ** 2 * wv,
            -P.lambda1 * um1 * nth * P.sigma1 / r1,
            -P.lambda2 * um2 * ns2 * P.sigma2 / r2,
            P.lambda_mu1 * ns2,
            P.lambda_theta * proj,
            P.lambda_vartheta1 * nOm,
            P.lambda_vartheta2 * nwt * nOm]

    return rhs
