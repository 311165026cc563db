"""The Section 5 closed loop in JAX, for diffrax (benchmarks/peers.py): the NumPy closed loop
of benchmarks/numpy_closed_loop.py written with jax.numpy (same equations, branch-free), in
float64.  peers.py checks it against tpv_sym's right-hand side at random points.
"""
import math

import jax
import jax.numpy as jnp

from tpv_sym.params import Params

jax.config.update("jax_enable_x64", True)
ZHAT = jnp.array([0.0, 0.0, 1.0])


def skew(x):
    return jnp.array([[0.0, -x[2], x[1]], [x[2], 0.0, -x[0]], [-x[1], x[0], 0.0]])


def rot(q):
    v, e = q[:3], q[3]
    return (e * e - v @ v) * jnp.eye(3) + 2 * jnp.outer(v, v) - 2 * e * skew(v)


def qmul(a, b):
    va, ea, vb, eb = a[:3], a[3], b[:3], b[3]
    return jnp.concatenate([va * eb + vb * ea + jnp.cross(va, vb), jnp.array([ea * eb - va @ vb])])


def make_rhs(P: Params):
    g, Um, um1 = P.g, P.Um, P.um1
    k1, k2, k3 = P.k1, P.k2, P.k3
    m, J = P.m, jnp.array(P.J)
    pi = math.pi

    def rhs(t, z, args=None):
        p, v, q, w = z[0:3], z[3:6], z[6:10], z[10:13]
        u, kap1, kap2, mu1, tb, th1, th2 = z[13:16], z[16], z[17], z[18], z[19], z[20], z[21]
        s, c = jnp.sin(t / pi), jnp.cos(t / pi)
        pd = jnp.array([2 * s, 2 * c, 0.1 * t])
        vd = jnp.array([2 / pi * c, -2 / pi * s, 0.1])
        ad = jnp.array([-2 / pi**2 * s, -2 / pi**2 * c, 0.0])
        jd = jnp.array([-2 / pi**3 * c, 2 / pi**3 * s, 0.0])
        b = jnp.array([0.2 * jnp.sin(0.2 * t), 0.1 * jnp.cos(0.1 * t), 0.15 * jnp.cos(0.01 * t)])
        d = jnp.array([0.1 * jnp.sin(0.5 * t), 0.1 * jnp.cos(t), -0.15 * jnp.cos(0.25 * t)])
        pt, vt = p - pd, v - vd
        F = Um * jnp.tanh(u / Um)
        s1 = vt + k1 * pt
        th = jnp.tanh(s1)
        nth = jnp.sqrt(th @ th)
        r1 = jnp.sqrt(th @ th + (kap1 * P.sigma1) ** 2)
        Phi1 = um1 * th / r1
        fd = -k2 * th - Phi1 + ad - k1 * vt
        s2 = F - fd
        ns2 = jnp.sqrt(s2 @ s2)
        um2 = mu1 + P.epsilon
        r2 = jnp.sqrt(s2 @ s2 + (kap2 * P.sigma2) ** 2)
        wv = -k3 * s2 - um2 * s2 / r2 + jd + k1**2 * vt
        Fg = F - g * ZHAT
        l1 = jnp.sqrt(Fg @ Fg)
        theta_hat = P.theta0 + tb
        T = l1 / theta_hat
        eta_d = jnp.sqrt(0.5 + (g - F[2]) / (2 * l1))
        Qd = jnp.concatenate([jnp.array([F[1], -F[0], 0.0]) / (2 * l1 * eta_d), jnp.array([eta_d])])
        l2 = l1 + g - F[2]
        F1, F2 = F[0], F[1]
        Xi = jnp.array([[-F1 * F2, -F2**2 + l1 * l2, F2 * l2],
                       [F1**2 - l1 * l2, F1 * F2, -F1 * l2],
                       [F2 * l1, -F1 * l1, 0.0]]) / (l1**2 * l2)
        wd = Xi @ wv
        R = rot(q)
        Ups = -T * th @ (R.T @ ZHAT)
        tt = tb * tb
        varpi1 = jnp.maximum(tt - P.proj_B**2, 0.0) ** (P.proj_n + 1)
        varpi2 = tb * Ups + jnp.sqrt((tb * Ups) ** 2 + P.proj_delta**2)
        proj = Ups - varpi1 * varpi2 / (2 * (P.proj_eps**2 + 2 * P.proj_eps * P.proj_B) ** (P.proj_n + 1)
                                        * P.proj_B**2) * tb
        Qt = qmul(jnp.concatenate([-Qd[:3], Qd[3:]]), q)
        qt = Qt[:3]
        wt = w - rot(Qt) @ wd
        Om = wt + P.c1 * qt
        nOm, nwt = jnp.sqrt(Om @ Om), jnp.sqrt(wt @ wt)
        r = jnp.sqrt(Om @ Om + P.nu_eps**2)
        nu = jnp.where(r > 0, Om / jnp.where(r > 0, r, 1.0), 0 * Om) * (th1 + th2 * nwt)
        Gam = -P.c2 * Om - P.kq * qt - nu
        E = jnp.vstack([q[3] * jnp.eye(3) + skew(q[:3]), -q[:3]])
        return jnp.concatenate([
            v, g * ZHAT - T / m * (R.T @ ZHAT) + b, 0.5 * E @ w, (Gam - jnp.cross(w, J * w) + d) / J,
            jnp.cosh(u / Um) ** 2 * wv,
            jnp.array([-P.lambda1 * um1 * nth * P.sigma1 / r1, -P.lambda2 * um2 * ns2 * P.sigma2 / r2,
                       P.lambda_mu1 * ns2, P.lambda_theta * proj, P.lambda_vartheta1 * nOm,
                       P.lambda_vartheta2 * nwt * nOm])])

    return rhs
