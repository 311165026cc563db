"""The Section 5 closed loop written by hand for numba: what a performance-minded user
writes for a compiled integrator (numbalsoda's lsoda calls ``cfunc_rhs`` with no Python in
the loop; SciPy calls ``rhs``/``jac``).  Written for benchmarks/peers.py independently of
the CasADi model, in scalar code with no allocation: omega_d from the closed form (68)
with its (1,3) sign corrected, the derivatives of the helix by hand, the projection (6)-(8)
and the laws (9)-(47) as printed with the corrections of VERIFICATION.md.  peers.py checks
it against tpv_sym's right-hand side at random points before timing anything.

The parameters are baked in as constants (what a hand-written model does); ``make`` builds
the functions for one Params.
"""
import math

import numpy as np
from numba import carray, cfunc, njit
from numbalsoda import lsoda_sig

from tpv_sym.params import Params


def make(P: Params):
    g, Um, um1 = P.g, P.Um, P.um1
    k1, k2, k3 = P.k1, P.k2, P.k3
    m = P.m
    Jx, Jy, Jz = P.J
    sig1, sig2, eps = P.sigma1, P.sigma2, P.epsilon
    lam1, lam2, lth, lmu = P.lambda1, P.lambda2, P.lambda_theta, P.lambda_mu1
    lv1, lv2, c1, c2, kq = P.lambda_vartheta1, P.lambda_vartheta2, P.c1, P.c2, P.kq
    theta0, B, peps, pdel, pn = P.theta0, P.proj_B, P.proj_eps, P.proj_delta, P.proj_n
    nu_eps = P.nu_eps
    pden = 2 * (peps**2 + 2 * peps * B) ** (pn + 1) * B**2
    pi = math.pi

    @njit(cache=False, fastmath=False, inline="always")
    def rot_mul(qx, qy, qz, qw, a0, a1, a2):
        """R(Q) a, R(Q) = (eta^2 - q'q) I + 2 q q' - 2 eta [q]x (inertial -> body)."""
        s = qw * qw - (qx * qx + qy * qy + qz * qz)
        d = 2 * (qx * a0 + qy * a1 + qz * a2)
        cx, cy, cz = qy * a2 - qz * a1, qz * a0 - qx * a2, qx * a1 - qy * a0
        return s * a0 + d * qx - 2 * qw * cx, s * a1 + d * qy - 2 * qw * cy, s * a2 + d * qz - 2 * qw * cz

    @njit(cache=False)
    def rhs_into(t, z, dz):
        px, py, pz, vx, vy, vz, qx, qy, qz, qw, wx, wy, wz = (z[0], z[1], z[2], z[3], z[4], z[5], z[6], z[7],
                                                          z[8], z[9], z[10], z[11], z[12])
        u0, u1, u2, kap1, kap2, mu1, tb, th1, th2 = z[13], z[14], z[15], z[16], z[17], z[18], z[19], z[20], z[21]
        s_, c_ = math.sin(t / pi), math.cos(t / pi)
        pdx, pdy, pdz = 2 * s_, 2 * c_, 0.1 * t
        vdx, vdy, vdz = 2 / pi * c_, -2 / pi * s_, 0.1
        adx, ady, adz = -2 / pi**2 * s_, -2 / pi**2 * c_, 0.0
        jdx, jdy, jdz = -2 / pi**3 * c_, 2 / pi**3 * s_, 0.0
        bx, by, bz = 0.2 * math.sin(0.2 * t), 0.1 * math.cos(0.1 * t), 0.15 * math.cos(0.01 * t)
        dx, dy, dzz = 0.1 * math.sin(0.5 * t), 0.1 * math.cos(t), -0.15 * math.cos(0.25 * t)
        ptx, pty, ptz = px - pdx, py - pdy, pz - pdz
        vtx, vty, vtz = vx - vdx, vy - vdy, vz - vdz
        F0, F1, F2 = Um * math.tanh(u0 / Um), Um * math.tanh(u1 / Um), Um * math.tanh(u2 / Um)
        s1x, s1y, s1z = vtx + k1 * ptx, vty + k1 * pty, vtz + k1 * ptz
        hx, hy, hz = math.tanh(s1x), math.tanh(s1y), math.tanh(s1z)
        hh = hx * hx + hy * hy + hz * hz
        nth = math.sqrt(hh)
        r1 = math.sqrt(hh + (kap1 * sig1) ** 2)
        fdx = -k2 * hx - um1 * hx / r1 + adx - k1 * vtx                     # (15), Phi1 (16)
        fdy = -k2 * hy - um1 * hy / r1 + ady - k1 * vty
        fdz = -k2 * hz - um1 * hz / r1 + adz - k1 * vtz
        s2x, s2y, s2z = F0 - fdx, F1 - fdy, F2 - fdz
        ss = s2x * s2x + s2y * s2y + s2z * s2z
        ns2 = math.sqrt(ss)
        um2 = mu1 + eps
        r2 = math.sqrt(ss + (kap2 * sig2) ** 2)
        wvx = -k3 * s2x - um2 * s2x / r2 + jdx + k1 * k1 * vtx               # (29), Phi2 (30)
        wvy = -k3 * s2y - um2 * s2y / r2 + jdy + k1 * k1 * vty
        wvz = -k3 * s2z - um2 * s2z / r2 + jdz + k1 * k1 * vtz
        Fgz = F2 - g
        l1 = math.sqrt(F0 * F0 + F1 * F1 + Fgz * Fgz)
        theta_hat = theta0 + tb
        T = l1 / theta_hat                                                   # (63)
        eta_d = math.sqrt(0.5 + (g - F2) / (2 * l1))                         # (64)
        qdx, qdy, qdz, qdw = F1 / (2 * l1 * eta_d), -F0 / (2 * l1 * eta_d), 0.0, eta_d
        l2 = l1 + g - F2
        den = l1 * l1 * l2                                                   # (68), (1,3) sign corrected
        wdx = ((-F0 * F1) * wvx + (-F1 * F1 + l1 * l2) * wvy + (F1 * l2) * wvz) / den
        wdy = ((F0 * F0 - l1 * l2) * wvx + (F0 * F1) * wvy + (-F0 * l2) * wvz) / den
        wdz = ((F1 * l1) * wvx + (-F0 * l1) * wvy) / den
        # R(Q)^T zhat = third row of R(Q): (2 qx qz + 2 qw qy, 2 qy qz - 2 qw qx, qw^2 - q'q + 2 qz^2)
        qq = qx * qx + qy * qy + qz * qz
        rzx, rzy, rzz = 2 * qx * qz + 2 * qw * qy, 2 * qy * qz - 2 * qw * qx, qw * qw - qq + 2 * qz * qz
        Ups = -T * (hx * rzx + hy * rzy + hz * rzz)
        tt = tb * tb
        varpi1 = max(tt - B * B, 0.0) ** (pn + 1)                            # (7)
        varpi2 = tb * Ups + math.sqrt((tb * Ups) ** 2 + pdel * pdel)
        proj = Ups - varpi1 * varpi2 / pden * tb                             # (6)
        # Q_tilde = Q_d^-1 (.) Q, Q_d^-1 = (-q_d, eta_d)
        ax, ay, az, aw = -qdx, -qdy, -qdz, qdw
        Qtx = ax * qw + qx * aw + (ay * qz - az * qy)
        Qty = ay * qw + qy * aw + (az * qx - ax * qz)
        Qtz = az * qw + qz * aw + (ax * qy - ay * qx)
        Qtw = aw * qw - (ax * qx + ay * qy + az * qz)
        rwx, rwy, rwz = rot_mul(Qtx, Qty, Qtz, Qtw, wdx, wdy, wdz)
        wtx, wty, wtz = wx - rwx, wy - rwy, wz - rwz                         # (41)
        Ox, Oy, Oz = wtx + c1 * Qtx, wty + c1 * Qty, wtz + c1 * Qtz          # (43)
        OO = Ox * Ox + Oy * Oy + Oz * Oz
        nOm, nwt = math.sqrt(OO), math.sqrt(wtx * wtx + wty * wty + wtz * wtz)
        r = math.sqrt(OO + nu_eps * nu_eps)
        gain = (th1 + th2 * nwt) / r if r > 0 else 0.0                      # (45), smoothed
        Gx = -c2 * Ox - kq * Qtx - gain * Ox                                 # (44)
        Gy = -c2 * Oy - kq * Qty - gain * Oy
        Gz = -c2 * Oz - kq * Qtz - gain * Oz
        dz[0], dz[1], dz[2] = vx, vy, vz                                     # (1a)
        dz[3] = -T / m * rzx + bx
        dz[4] = -T / m * rzy + by
        dz[5] = g - T / m * rzz + bz
        dz[6] = 0.5 * (qw * wx + (qy * wz - qz * wy))                        # (1b)
        dz[7] = 0.5 * (qw * wy + (qz * wx - qx * wz))
        dz[8] = 0.5 * (qw * wz + (qx * wy - qy * wx))
        dz[9] = -0.5 * (qx * wx + qy * wy + qz * wz)
        dz[10] = (Gx - (wy * Jz * wz - wz * Jy * wy) + dx) / Jx
        dz[11] = (Gy - (wz * Jx * wx - wx * Jz * wz) + dy) / Jy
        dz[12] = (Gz - (wx * Jy * wy - wy * Jx * wx) + dzz) / Jz
        dz[13] = math.cosh(u0 / Um) ** 2 * wvx                               # (10), corrected
        dz[14] = math.cosh(u1 / Um) ** 2 * wvy
        dz[15] = math.cosh(u2 / Um) ** 2 * wvz
        dz[16] = -lam1 * um1 * nth * sig1 / r1                               # (17)
        dz[17] = -lam2 * um2 * ns2 * sig2 / r2                               # (31)
        dz[18] = lmu * ns2                                                   # (37)
        dz[19] = lth * proj                                                  # (38)
        dz[20] = lv1 * nOm                                                   # (46)
        dz[21] = lv2 * nwt * nOm                                             # (47)

    @njit(cache=False)
    def rhs(t, z):
        dz = np.empty(22)
        rhs_into(t, z, dz)
        return dz

    @njit(cache=False)
    def jac(t, z):
        """Forward differences of the compiled right-hand side (22 extra evaluations, in numba)."""
        J = np.empty((22, 22))
        f0 = np.empty(22)
        f1 = np.empty(22)
        zz = z.copy()
        rhs_into(t, z, f0)
        for j in range(22):
            h = 1.4901161193847656e-08 * max(1.0, abs(z[j]))
            zz[j] = z[j] + h
            rhs_into(t, zz, f1)
            zz[j] = z[j]
            for i in range(22):
                J[i, j] = (f1[i] - f0[i]) / h
        return J

    @cfunc(lsoda_sig)
    def cfunc_rhs(t, u, du, p):
        z = carray(u, (22,))
        dz = carray(du, (22,))
        c = carray(p, (1,))
        c[0] += 1.0                       # evaluation counter, read back by peers.py
        rhs_into(t, z, dz)

    return rhs, jac, cfunc_rhs
