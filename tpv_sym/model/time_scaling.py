"""Reference time scaling: a path flown slower where it asks for more than the envelope.

NOT part of the paper's law.  Theorem 1 holds for a reference whose acceleration stays
within Um - um1 (Assumption 2); beyond it F (9) sits at its box and the error grows.  A
flight stack can keep the *path* and give up the *schedule*: the law is handed
p_d(tau(t)) with tau' = s in [s_min, 1], and every derivative by the chain rule,

    v   = v_tau s
    a   = a_tau s^2 + v_tau s'
    j   = j_tau s^3 + 3 a_tau s s' + v_tau s''
    psi' = psi'_tau s,   psi'' = psi''_tau s^2 + psi'_tau s'

(v_tau, a_tau, j_tau: the reference's own derivatives at tau), so the law tracks a
reference that is exactly a re-timing of the given one (the law reads no snap).

    time_scaling(ref_tau[15], ts[3], F_ratio, ts_par[4], Ts) -> ref[15], ts_next[3], s_target, ok

ref_tau: the reference evaluated at tau = t - ts[0] (layout.REF); ts = (lag, s, s'),
layout.TIME_SCALING, the lag t - tau kept instead of tau so that tau = t exactly while s = 1; F_ratio = max_i |F_i| / Um of the last step (0 if unknown);
ts_par = (a_max, s_min, F_on, omega_s), layout.TIME_SCALING_PAR.  The rule:

* target s_target = clip(min(s_acc, s_F), s_min, 1) with
  s_acc = min(1, sqrt(ACC_SHARE a_max / ||a_tau||)), so ||a_tau|| s^2 <= ACC_SHARE a_max,
  and s_F = 1 - (1 - s_min) clip((F_ratio - F_on) / (1 - F_on), 0, 1), which slows the
  reference as F approaches its box (what the schedule costs the vehicle, disturbances
  and model error included, which a_tau alone does not see);
* s follows the target through a critically damped filter,
  s'' = omega_s^2 (s_target - s) - 2 omega_s s', with |s'| <= (1 - ACC_SHARE) a_max / ||v_tau||,
  so that ||a_tau s^2 + v_tau s'|| <= a_max once s has reached its target (the filter
  lags a target that falls faster than 1/omega_s, and the bound holds after it);
* one forward-Euler step over Ts: s' <- clip(s' + Ts s'', +-bound), s <- clip(s + Ts s',
  s_min, 1) (s' zeroed at an edge it pushes against; s within SNAP of 1 with the target at 1
  is set to 1, s' to 0), lag <- lag + Ts (1 - s); the s'' of the
  chain rule is the change of s' actually taken, (s'_next - s') / Ts.

Why this rule and not another: it needs nothing but the reference at one tau and the
last F, so it runs beside the sampled law in flight code (generated/tpv_time_scaling.c),
and with s = 1 (a reference inside the envelope, F away from its box) it hands the law
the reference unchanged, bit for bit.  Exported as C by tpv-sym codegen.
"""
from __future__ import annotations

from functools import lru_cache

import casadi as ca

from ..layout import NREF, NTIME_SCALING, NTIME_SCALING_PAR, REF, TIME_SCALING, TIME_SCALING_PAR

__all__ = ["ACC_SHARE", "SNAP", "settings_ok", "time_scaling_expressions", "time_scaling_function"]

ACC_SHARE = 0.8        # of a_max for a_tau s^2; the rest, 1 - ACC_SHARE, for v_tau s'
SNAP = 1e-6           # s within SNAP of 1, and |s'| within SNAP omega_s, is set back to 1 exactly
_TINY = 1e-9           # m/s^2, m/s: below it ||a_tau|| and ||v_tau|| are taken as 0


def _clip(x, lo, hi):
    return ca.fmin(ca.fmax(x, lo), hi)


def _finite(x):
    return ca.fabs(x) < ca.inf


def settings_ok(ts_par, Ts):
    """1 where ts_par and Ts are inside TimeScaling.validate's domain: a_max > 0, s_min in (0, 1],
    F_on in [0, 1), omega_s > 0, Ts > 0, all finite."""
    P = TIME_SCALING_PAR.split(ts_par)
    conds = [P["a_max"] > 0, P["s_min"] > 0, P["s_min"] <= 1, P["F_on"] >= 0, P["F_on"] < 1, P["omega_s"] > 0,
             Ts > 0] + [_finite(v) for v in (P["a_max"], P["omega_s"], Ts)]
    ok = conds[0]
    for c in conds[1:]:
        ok = ca.logic_and(ok, c)
    return ok


def time_scaling_expressions(ref_tau, ts, F_ratio, ts_par, Ts):
    """ref, ts_next, s_target of one step of the time scaling (module docstring).  A state entry that
    is not finite restarts from the start (lag 0, s 1, s' 0) and s is taken within [s_min, 1], so a
    corrupted or uninitialised ts cannot stay NaN (lag) or scale by more than 1; with settings outside
    settings_ok the reference is handed on unchanged and ts kept (the C entry returns 1)."""
    R, S, P = REF.split(ref_tau), TIME_SCALING.split(ts), TIME_SCALING_PAR.split(ts_par)
    v, a, j = R["v_d"], R["a_d"], R["j_d"]
    a_max, s_min, F_on, w = P["a_max"], P["s_min"], P["F_on"], P["omega_s"]
    ok = settings_ok(ts_par, Ts)
    lag = ca.if_else(_finite(S["lag"]), S["lag"], 0)
    # with bad settings s = 1, s' = 0, s'' = 0: the chain rule below hands ref_tau on unchanged
    s = ca.if_else(ca.logic_and(ok, _finite(S["s"])), _clip(S["s"], s_min, 1), 1)
    sd = ca.if_else(ca.logic_and(ok, _finite(S["s_dot"])), S["s_dot"], 0)
    na, nv = ca.norm_2(a), ca.norm_2(v)
    s_acc = ca.fmin(1, ca.sqrt(ACC_SHARE * a_max / ca.fmax(na, _TINY)))
    s_F = 1 - (1 - s_min) * _clip((F_ratio - F_on) / (1 - F_on), 0, 1)
    s_target = _clip(ca.fmin(s_acc, s_F), s_min, 1)
    sdd = w * w * (s_target - s) - 2 * w * sd
    sd_lim = (1 - ACC_SHARE) * a_max / ca.fmax(nv, _TINY)
    sd_next = _clip(sd + Ts * sdd, -sd_lim, sd_lim)
    s_raw = s + Ts * sd
    s_next = _clip(s_raw, s_min, 1)
    at_edge = ca.logic_or(ca.logic_and(s_raw >= 1, sd_next > 0), ca.logic_and(s_raw <= s_min, sd_next < 0))
    sd_next = ca.if_else(at_edge, 0, sd_next)
    # the filter only approaches 1: within SNAP of it (and as slow), s is put back at 1 exactly,
    # so that the reference is handed on unchanged again once the cause has passed
    home = ca.logic_and(ca.logic_and(s_target >= 1, 1 - s_next <= SNAP), ca.fabs(sd_next) <= SNAP * w)
    s_next, sd_next = ca.if_else(home, 1, s_next), ca.if_else(home, 0, sd_next)
    sdd_taken = ca.if_else(ok, (sd_next - sd) / Ts, 0)
    ref = ca.vertcat(R["p_d"], v * s, a * s ** 2 + v * sd, j * s ** 3 + 3 * a * s * sd + v * sdd_taken,
                     R["psi_d"], R["psi_d_dot"] * s, R["psi_d_ddot"] * s ** 2 + R["psi_d_dot"] * sd)
    ts_next = ca.vertcat(lag + Ts * (1 - s), s_next, sd_next)
    return ref, ca.if_else(ok, ts_next, ts), ca.if_else(ok, s_target, 1)


@lru_cache(maxsize=None)
def time_scaling_function() -> ca.Function:
    """The CasADi Function time_scaling(ref_tau, ts, F_ratio, ts_par, Ts) -> (ref, ts_next, s_target)."""
    ref_tau, ts = ca.SX.sym("ref_tau", NREF), ca.SX.sym("ts", NTIME_SCALING)
    F_ratio, ts_par, Ts = ca.SX.sym("F_ratio"), ca.SX.sym("ts_par", NTIME_SCALING_PAR), ca.SX.sym("Ts")
    ref, ts_next, s_target = time_scaling_expressions(ref_tau, ts, F_ratio, ts_par, Ts)
    return ca.Function("time_scaling", [ref_tau, ts, F_ratio, ts_par, Ts],
                       [ca.densify(ref), ca.densify(ts_next), s_target, settings_ok(ts_par, Ts)],
                       ["ref_tau", "ts", "F_ratio", "ts_par", "Ts"], ["ref", "ts_next", "s_target", "ok"],
                       {"cse": True})
