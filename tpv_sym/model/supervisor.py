"""The recovery supervisor around the sampled step, as one CasADi Function.

Not part of the paper's law (which ends at thrust and torque inside the domain of
Theorem 1): it decides what is flown when the law leaves that domain and brings the
law back when the cause has passed.  ``tpv_sym.Controller(recovery=True)`` evaluates it
after every sampled step (tpv_sym/flight/supervisor.py), and ``tpv-sym codegen`` exports
it as generated/tpv_supervisor.c (``tpv_supervisor_step``, and ``tpv_supervised_step``
= tpv_sampled_step followed by it).

    supervisor(x[13], xc_before[12], xc[12], health, telemetry[NTELEMETRY], par[NPAR],
               xc0[12], Ts) -> thrust, torque[3], xc_next[12], mode

x, xc_before, health and telemetry are the sampled step's input, its xc before the step,
its health code and telemetry; xc its xc after the step; xc0 the initial estimates
(re-initialisation values).  Modes (MODES; the mode of a step is decided by that step
alone, no latching, so the law is flown again at the first step at which the cause has
passed):

0 ``law``        healthy: the law's command and its Euler update of xc, unchanged.
1 ``saturated``  F = f(u) (9) has reached the anti-windup limit |F_i| >= (1 - SAT_MARGIN) Um
                 (to LIMIT_TOL: the clamp puts F there to rounding) with w_i (29) pushing it outward (or the step reported F_saturation).  The
                 law's own command is flown (F is bounded, so thrust (63) and torque
                 (41)-(47) are) and the integrators wind up no further:
                 * u_i (10)-(11) is clamped at Um atanh(1 - SAT_MARGIN), so F_i comes back as
                   soon as w_i turns (u' = cosh^2(u/Um) w grows with |u|: one Euler step
                   from deep in the tanh would throw F to the opposite edge); on an
                   F_saturation step (xc frozen by the sampled step) u alone is integrated,
                   from the clamp;
                 * kappa1, kappa2 (17), (31), mu1_hat (37), theta_bar_hat (38) and the
                   integral action's b_hat (variant lambda_b, translational.py) keep their
                   values from before the step: their updates integrate the ||s1||, ||s2||
                   and thrust error that the saturation causes, not the model error.
2 ``hold``       the step was unhealthy (or the law's command not finite) for a cause the law cannot fly through: an estimate at
                 a singularity (kappa1_zero, kappa2_zero, theta_hat_zero: that estimate is
                 re-initialised to xc0) or non-finite numbers (every non-finite entry of xc
                 is re-initialised; the law resumes when the inputs are finite again), or
                 any other non-zero code.  The hold command (hold_expressions) is flown.

A quaternion of x that is not unit (| ||q|| - 1 | > QUAT_TOL of tpv_sym/failures.py, zero and
inf included; a NaN one is the sampled step's non_finite) is the supervisor's own check,
bad_quaternion (health 6), shared by Controller(recovery=True) and the C tpv_supervised_step:
the law's R(Q) would silently scale such a q, so the step's update of xc is discarded
(xc_before is kept), the mode is hold and the hold flies without the attitude (thrust
g/theta_hat, torque -c2 omega), as for a non-finite quaternion.  The Function's output
``health_out`` is the sampled step's code, or bad_quaternion.

theta_bar_hat is not clamped here: the sampled step keeps it in its projection interval
[-(proj_B + proj_eps), proj_B + proj_eps] with the variant theta_clip (model/projection.py,
on in Params.for_vehicle), and the supervisor only chooses between that step's xc, xc_before
and xc0, each inside the interval.
"""
from __future__ import annotations

import math
from functools import lru_cache

import casadi as ca

from . import quaternion as quat
from .plant import ZHAT
from ..failures import QUAT_TOL, failure
from ..layout import HEALTH_CODES, NPAR, NTELEMETRY, NX, NXC, PAR, TELEMETRY, X, XC

__all__ = ["MODES", "SAT_MARGIN", "HOLD_TILT", "U_LIMIT", "LIMIT_TOL", "V_MAX", "OMEGA_MAX", "THETA_MIN", "QUAT_TOL",
           "BAD_QUATERNION", "bad_quaternion", "supervised_health", "hold_direction", "hold_expressions",
           "hold_command_function",
           "supervisor_expressions", "supervisor_function"]

MODES = ("law", "saturated", "hold")
SAT_MARGIN = 1e-3          # anti-windup limit of F: (1 - SAT_MARGIN) Um; cosh^2(u/Um) ~ 500 there
HOLD_TILT = 0.2            # the hold's thrust direction: horizontal at most HOLD_TILT vertical (11.3 deg)
U_LIMIT = math.atanh(1.0 - SAT_MARGIN)     # the clamp of u_i, in units of Um
# F at the clamp equals (1 - SAT_MARGIN) Um only to rounding (tanh(atanh(.))), which may fall either
# side of the limit; the test "F at the limit" allows LIMIT_TOL (relative) so that it finds F there
# in the float build as in the double one
LIMIT_TOL = 1e-6
V_MAX = 1e6                # m/s: the hold clamps each velocity entry here (its arithmetic stays finite)
OMEGA_MAX = 1e3            # rad/s: the hold damps each body rate clamped here (a rate sensor fault of 1e300
                           # rad/s asked for a torque of 1e297 N m; no vehicle turns at 160 rev/s)
THETA_MIN = 1e-2           # the hold uses theta_hat only if >= THETA_MIN theta0 (a mass at most 100 m0)

_U = XC.slice("u")
# frozen while saturated: the paper's estimates and kappas, and the integral action's b_hat (variant
# lambda_b: an integrator of tanh s1 that would wind up on the error the saturation causes)
_FROZEN = [XC.index(n) for n in ("kappa1", "kappa2", "mu1_hat", "theta_bar_hat")] + list(
    range(XC.slice("b_hat").start, XC.slice("b_hat").stop))
_REINIT = {HEALTH_CODES.index("kappa1_zero"): XC.index("kappa1"),
           HEALTH_CODES.index("kappa2_zero"): XC.index("kappa2"),
           HEALTH_CODES.index("theta_hat_zero"): XC.index("theta_bar_hat")}
_SAT = HEALTH_CODES.index("F_saturation")
BAD_QUATERNION = failure("bad_quaternion").health        # 6: the supervisor's own health code


def _all_finite(v):
    ok = 1
    for i in range(v.numel()):
        ok = ca.logic_and(ok, ca.fabs(v[i]) < ca.inf)
    return ok


def _unit_error(x):
    return ca.fabs(ca.norm_2(X.split(x)["q"]) - 1.0)


def bad_quaternion(x):
    """1 where the quaternion of x is not unit: | ||q|| - 1 | > QUAT_TOL (zero and inf included; a NaN
    compares false: the sampled step reports it as non_finite)."""
    return _unit_error(x) > QUAT_TOL


def supervised_health(x, health):
    """The health of a supervised step: bad_quaternion where x's quaternion is not unit, else the
    sampled step's code."""
    return ca.if_else(bad_quaternion(x), BAD_QUATERNION, health)


def _clamp(v, lim):
    """v clamped to [-lim, lim] entrywise (C fmin/fmax: for v not NaN)."""
    return ca.fmin(ca.fmax(v, -lim), lim)


def _hold_gains(P):
    kp = (P["kq"] + P["c1"] * P["c2"]) / 2.0               # the angle gain of the linearised (44)
    kv = ca.fmin(P["k1"], 2.0 * kp / P["c2"] / 5.0)        # 2 kp / c2: the attitude bandwidth (J-free)
    return kp, kv


def hold_direction(x, par):
    """f = g zhat - a, the direction (and size, per unit mass) of the thrust the hold asks for:
    a = -k_v v with its vertical part clamped to [-Um, Um], so f_3 = g - a_3 >= g - Um > 0, and its
    horizontal part scaled down to at most HOLD_TILT f_3, so the tilt of f is at most
    atan(HOLD_TILT) (hold_expressions).  v is taken as 0 if
    not finite and clamped to +-V_MAX (the hold's arithmetic stays finite)."""
    P = PAR.split(par)
    g, Um = P["g"], P["Um"]
    v = X.split(x)["v"]
    v = ca.if_else(_all_finite(v), _clamp(v, V_MAX), ca.DM.zeros(3))
    _, kv = _hold_gains(P)
    a = -kv * v
    f3 = g - _clamp(a[2], Um)                               # >= g - Um > 0
    h, h_max = ca.sqrt(a[0] ** 2 + a[1] ** 2), HOLD_TILT * f3
    scale = h_max / ca.fmax(h, h_max)                       # min(1, h_max/h); exactly 1 when h <= h_max
    return ca.vertcat(-(a[0] * scale), -(a[1] * scale), f3)   # -T/m R^T zhat = a - g zhat


def hold_expressions(x, par, theta_hat, q_usable=None):
    """(thrust, torque) that keep the vehicle level and slow, from the state alone (paper frame:
    gravity along +z, thrust along -body z).  The hold asks for the acceleration a = -k_v v,
    k_v = min(k1, omega_h / 5) (the law's position-loop rate, at most a fifth of the hold's
    attitude bandwidth omega_h = 2 kp / c2, kp = (kq + c1 c2)/2), its vertical part within
    [-Um, Um] and its horizontal part at most HOLD_TILT (g - a_3), hence a thrust direction
    f = g zhat - a (hold_direction) within atan(HOLD_TILT) = 11.3 deg of vertical; thrust = the part of f
    along the body z axis over theta_hat (theta_hat: the estimate of 1/m if finite and at least
    THETA_MIN theta0, else theta0), >= 0; the torque turns the body z axis towards f with the
    law's attitude gains (kp on the angle, c2 on the rate: the linearised (44)) and damps the
    rate with c2 (omega clamped to +-OMEGA_MAX, so the torque stays below kp + c2 OMEGA_MAX per axis).
    A non-finite quaternion (or |q| <= 0.5) gives thrust g/theta_hat and torque -c2 omega (0 for a
    non-finite omega).  q_usable, if given, replaces that test of q (the supervisor
    passes | ||q|| - 1 | <= QUAT_TOL: the attitude is used only for a unit quaternion)."""
    P = PAR.split(par)
    g, c2 = P["g"], P["c2"]
    s = X.split(x)
    th_ok = ca.logic_and(theta_hat >= THETA_MIN * P["theta0"], ca.fabs(theta_hat) < ca.inf)
    th = ca.if_else(th_ok, theta_hat, P["theta0"])
    omega = ca.if_else(_all_finite(s["omega"]), _clamp(s["omega"], OMEGA_MAX), ca.DM.zeros(3))
    kp, _ = _hold_gains(P)
    f = hold_direction(x, par)
    nf = ca.norm_2(f)
    q = s["q"]
    nq = ca.norm_2(q)
    q_ok = ca.logic_and(_all_finite(q), nq > 0.5) if q_usable is None else q_usable
    R = quat.rotation(q / nq)                               # used only where q_ok
    z_body = R.T @ ZHAT                                    # body z in the inertial frame
    cos_tilt = ca.fmax(ca.dot(z_body, f) / nf, 0.5)
    d_body = R @ (f / nf)                                   # the wanted body z, seen from the body
    e = ca.vertcat(-d_body[1], d_body[0], 0.0)              # zhat x d_body: axis * sin(angle)
    thrust = ca.if_else(q_ok, nf * cos_tilt / th, g / th)
    torque = ca.if_else(q_ok, kp * e - c2 * omega, -c2 * omega)
    return thrust, torque


def supervisor_expressions(x, xc_before, xc, health, tel, par, xc0, Ts):
    """thrust, torque, xc_next, mode of one supervised step (module docstring)."""
    health = supervised_health(x, health)          # bad_quaternion: not lawful, so xc_before is kept
    P = PAR.split(par)
    Um = P["Um"]
    u_lim, F_lim = Um * U_LIMIT, Um * ((1.0 - SAT_MARGIN) * (1.0 - LIMIT_TOL))
    t = TELEMETRY.split(tel)
    F, w = t["F"], t["w"]
    is_sat = health == _SAT
    lawful = ca.logic_or(health == 0, is_sat)
    # u of a lawful step is never NaN (a NaN u makes F NaN, hence health non_finite), so the clamp
    # may be fmin/fmax.  F_saturation: the sampled step froze xc; integrate u alone from the clamp,
    # u' = cosh^2(u/Um) w (10)-(11), and clamp again
    uc = _clamp(xc[_U], u_lim)
    u = ca.if_else(is_sat, _clamp(uc + Ts * ca.cosh(uc / Um) ** 2 * w, u_lim), uc)
    outward = 0
    for i in range(3):
        outward = ca.logic_or(outward, ca.logic_and(ca.fabs(F[i]) >= F_lim, F[i] * w[i] > 0))
    saturated = ca.logic_or(outward, is_sat)
    cmd_ok = _all_finite(ca.vertcat(t["thrust_law"], t["torque_law"]))
    mode = ca.if_else(ca.logic_and(lawful, cmd_ok), ca.if_else(saturated, 1, 0), 2)
    hold = mode == 2
    flows = ca.logic_and(lawful, ca.logic_not(saturated))     # the estimates' updates are kept

    def finite_or_xc0(v, i):
        return ca.if_else(ca.fabs(v) < ca.inf, v, xc0[i])

    # a step that is not lawful keeps xc_before: the sampled step froze xc, and the update of a
    # bad_quaternion step is discarded
    nxt = []
    for i in range(NXC):
        if i < 3:                                  # u: clamped on a lawful step
            v = ca.if_else(lawful, u[i], xc_before[i])
        elif i in _FROZEN:                         # frozen while saturated; re-initialised at its singularity
            v = ca.if_else(flows, xc[i], xc_before[i])
            for code, j in _REINIT.items():
                if j == i:
                    v = ca.if_else(ca.logic_and(hold, health == code), xc0[i], v)
        else:
            v = ca.if_else(lawful, xc[i], xc_before[i])
        nxt.append(ca.if_else(hold, finite_or_xc0(v, i), v))
    xc_next = ca.vertcat(*nxt)
    hold_thrust, hold_torque = hold_expressions(x, par, P["theta0"] + xc_next[XC.index("theta_bar_hat")],
                                                q_usable=_unit_error(x) <= QUAT_TOL)
    thrust = ca.if_else(hold, hold_thrust, t["thrust_law"])
    torque = ca.if_else(hold, hold_torque, t["torque_law"])
    return thrust, torque, xc_next, mode


@lru_cache(maxsize=None)
def supervisor_function() -> ca.Function:
    """supervisor(x, xc_before, xc, health, telemetry, par, xc0, Ts) -> (thrust, torque, xc_next, mode,
    health_out): health_out is supervised_health (the step's code, or bad_quaternion)."""
    x, xb, xc = ca.SX.sym("x", NX), ca.SX.sym("xc_before", NXC), ca.SX.sym("xc", NXC)
    health, tel = ca.SX.sym("health"), ca.SX.sym("telemetry", NTELEMETRY)
    par, xc0, Ts = ca.SX.sym("par", NPAR), ca.SX.sym("xc0", NXC), ca.SX.sym("Ts")
    outs = (*supervisor_expressions(x, xb, xc, health, tel, par, xc0, Ts), supervised_health(x, health))
    return ca.Function("supervisor", [x, xb, xc, health, tel, par, xc0, Ts], [ca.densify(o) for o in outs],
                       ["x", "xc_before", "xc", "health", "telemetry", "par", "xc0", "Ts"],
                       ["thrust", "torque", "xc_next", "mode", "health_out"], {"cse": True})


@lru_cache(maxsize=None)
def hold_command_function() -> ca.Function:
    """hold_command(x, par, theta_hat) -> (thrust, torque): hold_expressions."""
    x, par, th = ca.SX.sym("x", NX), ca.SX.sym("par", NPAR), ca.SX.sym("theta_hat")
    T, G = hold_expressions(x, par, th)
    return ca.Function("hold_command", [x, par, th], [ca.densify(T), ca.densify(G)],
                       ["x", "par", "theta_hat"], ["thrust", "torque"], {"cse": True})
