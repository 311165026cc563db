"""The controller at a fixed sample rate with a zero-order hold: one sampled step.

This is the one implementation of "the controller at f Hz": a CasADi Function

    sampled_step(x[13], xc[NXC], ref[15], par[NPAR], Ts)
        -> thrust, torque[3], xc_next[9], health, telemetry[NTELEMETRY]

that ``tpv_sym.Controller`` evaluates (CasADi backend), that ``tpv-sym codegen``
exports as ``generated/tpv_sampled.c`` (C backend, flat wrapper
``tpv_sampled_step``), and that a sampled-data simulation reuses.

Scheme (as in examples/embed_c/sil.c): at the sample time t_k the law
(9)-(47), (63)-(66) is evaluated at (x(t_k), xc_k, ref(t_k)); the command
(thrust, torque) is held constant over [t_k, t_k + Ts) by the caller (zero-order
hold); the controller's own integrators advance by one forward-Euler step,
xc_{k+1} = xc_k + Ts xc_dot_k; with the variant theta_clip = 1 (0 = the paper's law)
theta_bar_hat_{k+1} is clipped to [-(B + eps), B + eps], the interval in which Lemma 1 p1
keeps it in continuous time (projection.clip_to_band: a large Euler step of (38) overshoots
the projection's band and the next one throws theta_hat across 0).

Health (layout.HEALTH_CODES; the first that applies is reported):
  1 kappa1_zero     kappa1 <= 0 before or after the step: Phi1 (16) is singular
  2 kappa2_zero     kappa2 <= 0 before or after the step: Phi2 (30) is singular
  3 theta_hat_zero  theta0 + theta_bar_hat <= 0 before or after: T (63) is singular
  4 F_saturation    some |F_i| >= Um (1 - SAT_TOL) with F_i w_i > 0: F is at its
                    box (9) and w pushes it outward, so u of (10) escapes to
                    infinity (the failure mode of the paper's law, tpv_sym/sim/README.md)
  5 non_finite      a NaN or inf in x, xc, ref, Ts, or in the law's outputs
When the step is unhealthy it returns the *hold command* instead of the law's:
thrust = g / theta0 (the hover thrust of the nominal mass m = 1/theta0) and
torque = -c2 omega (rate damping with the law's own gain c2; 0 if omega is not
finite), and xc_next = xc (the integrators are frozen).  The hold keeps a
caller from flying on NaN; it is not a recovery law: the caller should switch to
its failsafe when health != 0.  The law's own outputs stay in the telemetry.
"""
from __future__ import annotations

from functools import lru_cache

import casadi as ca

from .closed_loop import CSE, controller_expressions
from .projection import clip_to_band
from ..layout import NPAR, NREF, NX, NXC, PAR, TELEMETRY, X, XC

__all__ = ["SAT_TOL", "sampled_expressions", "sampled_step_function"]

# F_i is "at its box" when |F_i| >= Um (1 - SAT_TOL), i.e. |u_i| >= 7.25 Um.
SAT_TOL = 1e-6


def _finite(*vs):
    """1 where every entry of every expression is finite (|v| < inf is false for NaN and inf)."""
    ok = 1
    for v in vs:
        for i in range(v.numel()):
            ok = ca.logic_and(ok, ca.fabs(v[i]) < ca.inf)
    return ok


def sampled_expressions(x, xc, ref, par, Ts):
    """thrust, torque, xc_next, health, telemetry of one sampled step (module docstring)."""
    P = PAR.split(par)
    e = controller_expressions(x, xc, ref, par)
    c = XC.split(xc)
    xc_euler = xc + Ts * e["xc_dot"]                                   # forward Euler over Ts
    i = XC.index("theta_bar_hat")                                      # variant theta_clip (projection.py)
    xc_euler = ca.vertcat(xc_euler[:i], clip_to_band(xc_euler[i], P["proj_B"], P["proj_eps"], P["theta_clip"]),
                          xc_euler[i + 1:])
    n = XC.split(xc_euler)

    def theta_hat_bad(v):
        return P["theta0"] + v <= 0

    k1_bad = ca.logic_or(c["kappa1"] <= 0, n["kappa1"] <= 0)
    k2_bad = ca.logic_or(c["kappa2"] <= 0, n["kappa2"] <= 0)
    th_bad = ca.logic_or(theta_hat_bad(c["theta_bar_hat"]), theta_hat_bad(n["theta_bar_hat"]))
    F, w = e["F"], e["w"]
    sat = 0
    for i in range(3):
        sat = ca.logic_or(sat, ca.logic_and(ca.fabs(F[i]) >= P["Um"] * (1 - SAT_TOL), F[i] * w[i] > 0))
    finite = _finite(x, xc, ref, Ts, e["T"], e["Gamma"], xc_euler)
    health = ca.if_else(k1_bad, 1, ca.if_else(k2_bad, 2, ca.if_else(th_bad, 3, ca.if_else(
        sat, 4, ca.if_else(finite, 0, 5)))))
    ok = health == 0
    omega = X.split(x)["omega"]
    hold_torque = ca.if_else(_finite(omega), -P["c2"] * omega, ca.DM.zeros(3))
    thrust = ca.if_else(ok, e["T"], P["g"] / P["theta0"])
    torque = ca.if_else(ok, e["Gamma"], hold_torque)
    xc_next = ca.if_else(ok, xc_euler, xc)
    tel = {"F": F, "f_d": e["f_d"], "Q_d": e["Q_d"], "omega_d": e["omega_d"], "s1": e["s1"], "s2": e["s2"],
           "w": w, "p_tilde": e["p_tilde"], "Q_tilde": e["Q_tilde"], "Omega": e["Omega"],
           "theta_hat": e["theta_hat"], "thrust_law": e["T"], "torque_law": e["Gamma"]}
    telemetry = ca.vertcat(*[tel[f] for f, _ in TELEMETRY.fields])
    return thrust, torque, xc_next, health, telemetry


@lru_cache(maxsize=None)
def sampled_step_function() -> ca.Function:
    """sampled_step(x, xc, ref, par, Ts) -> (thrust, torque, xc_next, health, telemetry)."""
    x, xc, ref, par = (ca.SX.sym("x", NX), ca.SX.sym("xc", NXC), ca.SX.sym("ref", NREF),
                       ca.SX.sym("par", NPAR))
    Ts = ca.SX.sym("Ts")
    outs = sampled_expressions(x, xc, ref, par, Ts)
    return ca.Function("sampled_step", [x, xc, ref, par, Ts], [ca.densify(o) for o in outs],
                       ["x", "xc", "ref", "par", "Ts"], ["thrust", "torque", "xc_next", "health", "telemetry"],
                       CSE)
