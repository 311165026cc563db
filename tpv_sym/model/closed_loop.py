"""The blocks of Fig. 1 as named CasADi Functions, and their composition.

controller(x, xc, ref, par) -> (thrust, torque, xc_dot)
plant(x, thrust, torque, dist, plant_par) -> x_dot
closed_loop(t, z, par, plant_par) -> z_dot, z = [x, xc], with the reference and
    disturbance evaluated at t.
These Functions hold no Python-side state; they are what the simulation
integrates and what the C export generates.
"""
from __future__ import annotations

from functools import lru_cache

import casadi as ca

from . import quaternion as quat
from .attitude import attitude_law
from .extraction import desired, thrust
from ..layout import NDIST, NPAR, NPLANT_PAR, NREF, NX, NXC, PAR, REF, X, XC
from .plant import plant_rhs
from .translational import theta_bar_hat_dot, translational_law

__all__ = ["CSE", "controller_expressions", "controller_function", "SIGNALS", "signals_function",
           "plant_function", "closed_loop_expressions", "closed_loop_function", "omega_d_dot_function"]

# Common-subexpression elimination: tanh(s1), ||F - g zhat|| and the like appear in
# several laws; CSE evaluates each once (542 -> 459 instructions for the controller).
CSE = {"cse": True}


def controller_expressions(x, xc, ref, par):
    """Every signal of the controller, (9)-(47) and (63)-(66), as a dict of expressions of (x, xc, ref, par)."""
    P = PAR.split(par)
    s, c, r = X.split(x), XC.split(xc), REF.split(ref)
    out = translational_law(s["p"], s["v"], r, c, P)                     # (9)-(37)
    F, w = out["F"], out["w"]
    out["T"] = thrust(F, out["theta_hat"], P["g"])                       # (63)
    # (64), (66) by the exact Jacobian; with yaw_tracking = 1 turned by psi_d, wrapped against the
    # state's heading (extraction.py)
    out["Q_d"], out["omega_d"] = desired(F, w, P["g"], r["psi_d"], r["psi_d_dot"], P["yaw_tracking"], s["q"])
    out["theta_bar_hat_dot"] = theta_bar_hat_dot(                        # (38)
        out["T"], out["s1"], quat.rotation(s["q"]), c["theta_bar_hat"], P)
    out.update(attitude_law(s["q"], s["omega"], out["Q_d"], out["omega_d"],
                            c["vartheta1_hat"], c["vartheta2_hat"], P))  # (41)-(47)
    out["xc_dot"] = ca.vertcat(out["u_dot"], out["kappa1_dot"], out["kappa2_dot"], out["mu1_hat_dot"],
                               out["theta_bar_hat_dot"], out["vartheta1_hat_dot"], out["vartheta2_hat_dot"],
                               out["b_hat_dot"])
    return out


def _symbols():
    return (ca.SX.sym("x", NX), ca.SX.sym("xc", NXC), ca.SX.sym("ref", NREF), ca.SX.sym("par", NPAR))


@lru_cache(maxsize=None)
def controller_function() -> ca.Function:
    """controller(x[13], xc[NXC], ref[15], par[NPAR]) -> (thrust, torque[3], xc_dot[NXC]): the law of
    Fig. 1, translational (9)-(38), extraction (63)-(66), attitude (41)-(47)."""
    x, xc, ref, par = _symbols()
    e = controller_expressions(x, xc, ref, par)
    return ca.Function("controller", [x, xc, ref, par], [e["T"], e["Gamma"], e["xc_dot"]],
                       ["x", "xc", "ref", "par"], ["thrust", "torque", "xc_dot"], CSE)


# Signals recorded along a simulation, besides the states and the reference.
SIGNALS = ("F", "T", "Gamma", "Q_d", "omega_d", "p_tilde", "v_tilde", "s1", "s2", "w",
           "Q_tilde", "omega_tilde", "Omega", "theta_hat")


@lru_cache(maxsize=None)
def signals_function() -> ca.Function:
    """signals(x, xc, ref, par) -> every entry of SIGNALS (for results and plots)."""
    x, xc, ref, par = _symbols()
    e = controller_expressions(x, xc, ref, par)
    return ca.Function("signals", [x, xc, ref, par], [e[k] for k in SIGNALS],
                       ["x", "xc", "ref", "par"], list(SIGNALS), CSE)


@lru_cache(maxsize=None)
def plant_function() -> ca.Function:
    """plant(x[13], thrust, torque[3], dist[6], plant_par[5]) -> x_dot[13] (1a)-(1b)."""
    x = ca.SX.sym("x", NX)
    T = ca.SX.sym("thrust")
    G = ca.SX.sym("torque", 3)
    dist = ca.SX.sym("dist", NDIST)
    pp = ca.SX.sym("plant_par", NPLANT_PAR)
    return ca.Function("plant", [x, T, G, dist, pp], [plant_rhs(x, T, G, dist, pp)],
                       ["x", "thrust", "torque", "dist", "plant_par"], ["x_dot"], CSE)


def closed_loop_expressions(t, x, xc, par, plant_par, reference, disturbance, dist_scale=1):
    """z' = [x', xc'] of the closed loop at time t, as expressions (disturbance times dist_scale)."""
    ref = reference.function(t)
    T, Gamma, xc_dot = controller_function()(x, xc, ref, par)
    x_dot = plant_function()(x, T, Gamma, dist_scale * disturbance.function(t), plant_par)
    return x_dot, xc_dot


def closed_loop_function(reference, disturbance) -> ca.Function:
    """closed_loop(t, z[NX + NXC], par, plant_par) -> z_dot, z = [x, xc]: the plant (1a)-(1b) under
    the controller, with the reference and disturbance as functions of t."""
    t = ca.SX.sym("t")
    z = ca.SX.sym("z", NX + NXC)
    par = ca.SX.sym("par", NPAR)
    pp = ca.SX.sym("plant_par", NPLANT_PAR)
    x_dot, xc_dot = closed_loop_expressions(t, z[:NX], z[NX:], par, pp, reference, disturbance)
    return ca.Function("closed_loop", [t, z, par, pp], [ca.vertcat(x_dot, xc_dot)],
                       ["t", "z", "par", "plant_par"], ["z_dot"], CSE)


def omega_d_dot_function(reference, disturbance) -> ca.Function:
    """omega_d'(t, z, par, plant_par): the exact time derivative of omega_d along the
    closed loop (67), for analysis only; the law never uses it.  It needs the true
    plant (m, b(t)) and the fourth derivative of p_d, which is why it is not an input
    of the controller."""
    t = ca.SX.sym("t")
    z = ca.SX.sym("z", NX + NXC)
    par = ca.SX.sym("par", NPAR)
    pp = ca.SX.sym("plant_par", NPLANT_PAR)
    ref = ca.SX.sym("ref", NREF)
    wd = controller_expressions(z[:NX], z[NX:], ref, par)["omega_d"]
    x_dot, xc_dot = closed_loop_expressions(t, z[:NX], z[NX:], par, pp, reference, disturbance)
    ref_t = reference.function(t)
    ref_dot = reference.ref_dot(t)                       # d/dt ref, exact (snap, psi_d third derivative)
    wd_dot = ca.jtimes(wd, ca.vertcat(z, ref), ca.vertcat(x_dot, xc_dot, ref_dot))
    wd_dot = ca.Function("g", [t, z, par, pp, ref], [wd_dot])(t, z, par, pp, ref_t)
    return ca.Function("omega_d_dot", [t, z, par, pp], [wd_dot],
                       ["t", "z", "par", "plant_par"], ["omega_d_dot"])
