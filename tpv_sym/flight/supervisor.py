"""Recovery around the sampled law: ``Controller(..., recovery=True)``.

The sampled step (tpv_sym/model/sampled.py) reports a health code and, when a
step is unhealthy, returns a hold command and freezes xc; on its own the law
then never comes back.  With ``recovery=True`` the Controller runs this
supervisor after every step.  It is not part of the paper's law (which ends at
thrust and torque inside the domain of Theorem 1); it decides what is flown when
the law leaves that domain, and brings the law back when the cause has passed.

Modes (``ctl.mode``; ``ctl.mode_steps`` counts the steps in each since reset):

``law``        healthy: the law's command and its Euler update of xc, unchanged.
``saturated``  F = f(u) (9) has reached the anti-windup limit |F_i| >= (1 - SAT_MARGIN) Um
               with w_i (29) pushing it outward.  The law's own command is flown
               (F is bounded, so thrust (63) and torque (41)-(47) are), and the
               integrators wind up no further (conditional integration):
               * u_i (10)-(11) is clamped at Um atanh(1 - SAT_MARGIN), so F_i
                 comes back as soon as w_i turns (without the clamp, u' = cosh^2(u/Um) w
                 grows with |u| and one Euler step from deep in the tanh would throw F
                 to the opposite edge);
               * kappa1, kappa2 (17), (31), mu1_hat (37) and theta_bar_hat (38)
                 keep their values from before the step: their updates integrate
                 ||s1||, ||s2|| and the thrust error that the saturation causes, not
                 the model error they estimate.
               The health code of such a step is "ok" (F stays below the sampled step's
               saturation test); the mode says that the envelope was left.
``hold``       the step was unhealthy for a cause the law cannot fly through: an
               estimate at a singularity (kappa1_zero, kappa2_zero, theta_hat_zero:
               that estimate is re-initialised to its xc(0) value, so the next step
               runs the law again) or non-finite numbers (non_finite: any non-finite
               entry of xc is re-initialised; the law resumes when the inputs are
               finite again).  The hold command is flown (hold_command below).  An
               F_saturation code (possible only from an xc set beyond the limit)
               is handled as ``saturated``: u is brought back to the limit and the
               law integrates u from there.

Transitions: every step starts from the law; its health and F, w decide the mode
of that step alone (no latching), so the law is flown again at the first step at
which its cause has passed.  ``ctl.health`` stays the sampled step's own code and
``ctl.first_fault`` the first unhealthy one.
"""
from __future__ import annotations

import math

import numpy as np

from ..layout import HEALTH_CODES, TELEMETRY, X, XC

__all__ = ["MODES", "SAT_MARGIN", "HOLD_TILT", "Supervisor", "hold_command"]

MODES = ("law", "saturated", "hold")
SAT_MARGIN = 1e-3          # anti-windup limit of F: (1 - SAT_MARGIN) Um; cosh^2(u/Um) ~ 500 there
HOLD_TILT = 0.2            # the hold's horizontal acceleration, at most HOLD_TILT g (11 deg of tilt)

_U = XC.slice("u")
_FROZEN = [XC.index(n) for n in ("kappa1", "kappa2", "mu1_hat", "theta_bar_hat")]
_REINIT = {HEALTH_CODES.index("kappa1_zero"): [XC.index("kappa1")],
           HEALTH_CODES.index("kappa2_zero"): [XC.index("kappa2")],
           HEALTH_CODES.index("theta_hat_zero"): [XC.index("theta_bar_hat")]}
_SAT, _NONFINITE = HEALTH_CODES.index("F_saturation"), HEALTH_CODES.index("non_finite")
_F, _W = TELEMETRY.slice("F"), TELEMETRY.slice("w")
_THRUST, _TORQUE = TELEMETRY.index("thrust_law"), TELEMETRY.slice("torque_law")
_P, _V, _Q, _OMEGA = X.slice("p"), X.slice("v"), X.slice("q"), X.slice("omega")


def _rotation(q):
    """R(Q), inertial -> body (quaternion.py), in NumPy."""
    v, eta = q[:3], q[3]
    s = np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])
    return (eta * eta - v @ v) * np.eye(3) + 2 * np.outer(v, v) - 2 * eta * s


def hold_command(x, params, theta_hat=None):
    """(thrust, torque) that keep the vehicle level and slow, from the state alone (paper frame:
    gravity along +z, thrust along -body z).  It asks for the acceleration a = -k_v v,
    k_v = min(k1, omega_h / 5) (the law's position-loop rate, at most a fifth of the hold's attitude
    bandwidth omega_h = 2 kp / c2, kp = (kq + c1 c2)/2, which is omega_att for Params.for_vehicle), its horizontal part at most HOLD_TILT g and its vertical part within
    the box Um, hence a thrust direction within 11 deg of vertical; the thrust is 1/theta_hat
    (g zhat - a) projected on the body axis (theta_hat: the current estimate of 1/m if it is
    positive and finite, else theta0); the torque turns the body z axis to that direction with
    the law's own attitude gains, kq and c1 c2 on the angle and c2 on the rate (the linearised
    (44)), and damps the yaw rate with c2.  Non-finite entries of x give thrust g/theta0 and
    zero torque where they enter."""
    P = params
    x = np.asarray(x, float)
    th = theta_hat if theta_hat is not None and math.isfinite(theta_hat) and theta_hat > 0 else P.theta0
    v, q, omega = x[_V], x[_Q], x[_OMEGA]
    if not np.all(np.isfinite(v)):
        v = np.zeros(3)
    kp = (P.kq + P.c1 * P.c2) / 2.0                        # the angle gain of the linearised (44)
    a = -min(P.k1, 2.0 * kp / P.c2 / 5.0) * v               # 2 kp / c2: the attitude bandwidth (J-free)
    h = math.hypot(a[0], a[1])
    if h > HOLD_TILT * P.g:
        a[:2] *= HOLD_TILT * P.g / h
    a[2] = min(max(a[2], -P.Um), P.Um)
    f = np.array([0.0, 0.0, P.g]) - a                       # -T/m R^T zhat = a - g zhat
    if not (np.all(np.isfinite(q)) and np.linalg.norm(q) > 0.5):
        return P.g / th, (-P.c2 * omega if np.all(np.isfinite(omega)) else np.zeros(3))
    R = _rotation(q / np.linalg.norm(q))
    z_body = R.T @ np.array([0.0, 0.0, 1.0])                # body z in the inertial frame (points down-ish)
    cos_tilt = max(float(z_body @ f) / float(np.linalg.norm(f)), 0.5)
    thrust = float(np.linalg.norm(f)) * cos_tilt / th        # the part along body z; >= 0
    d_body = R @ (f / np.linalg.norm(f))                   # the wanted body z, seen from the body
    e = np.cross([0.0, 0.0, 1.0], d_body)                  # axis * sin(angle) turning body z onto it
    omega = omega if np.all(np.isfinite(omega)) else np.zeros(3)
    torque = kp * e - P.c2 * omega
    return thrust, torque


class Supervisor:
    """The recovery modes of a Controller (module docstring); ``after`` post-processes one step."""

    def __init__(self, params, Ts, xc, tel, x):
        self.params, self.Ts = params, Ts
        self._xc, self._tel, self._x = xc, tel, x
        self._xc0 = params.xc0()
        self._u_lim = params.Um * math.atanh(1.0 - SAT_MARGIN)
        self._F_lim = params.Um * (1.0 - SAT_MARGIN)
        self.reset()

    def reset(self):
        self.mode = "law"
        self.mode_steps = dict.fromkeys(MODES, 0)

    def _set(self, mode):
        self.mode = mode
        self.mode_steps[mode] += 1

    def after(self, code, thrust, torque, xc_before):
        """(thrust, torque) to fly after the sampled step returned health ``code`` and the command."""
        xc, tel = self._xc, self._tel
        if code == 0 or code == _SAT:
            if code == _SAT:      # xc was frozen: integrate u alone, u' = cosh^2(u/Um) w (10)-(11)
                u, w = xc[_U], tel[_W]
                with np.errstate(over="ignore", invalid="ignore"):
                    du = self.Ts * np.cosh(np.clip(u, -self._u_lim, self._u_lim) / self.params.Um) ** 2 * w
                xc[_U] = np.clip(u, -self._u_lim, self._u_lim) + du
                thrust, torque = float(tel[_THRUST]), tel[_TORQUE].copy()
            u, F, w = xc[_U], tel[_F], tel[_W]
            outward = (np.abs(F) >= self._F_lim) & (F * w > 0)
            beyond = np.abs(u) > self._u_lim
            if beyond.any():
                xc[_U] = np.clip(u, -self._u_lim, self._u_lim)
            if outward.any() or code == _SAT:
                xc[_FROZEN] = xc_before[_FROZEN]
                if math.isfinite(thrust) and np.all(np.isfinite(torque)):
                    self._set("saturated")
                    return thrust, torque
                code = _NONFINITE
            else:
                self._set("law")
                return thrust, torque
        if code in _REINIT:
            for i in _REINIT[code]:
                xc[i] = self._xc0[i]
        bad = ~np.isfinite(xc)
        if bad.any():
            xc[bad] = self._xc0[bad]
        self._set("hold")
        th = self.params.theta0 + xc[XC.index("theta_bar_hat")]
        return hold_command(self._x, self.params, th)
