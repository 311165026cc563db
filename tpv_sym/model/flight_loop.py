"""A sampled flight as one CasADi Function: the sampled step (sampled.py) against the plant (1).

flight_chunk(n) -> Function(x0[13], xc0[NXC], t0, noise[12 x n], par, plant_par, Ts, qw_positive)
    -> (x[13 x n], xc[NXC x n], health[1 x n], heading_error[1 x n])

Each of the n steps: the controller reads the measured state (x plus ``noise``: position,
velocity and body rate additively, the attitude turned by the small rotation noise[6:9];
with qw_positive = 1 its quaternion is reported with eta >= 0, as simulators and estimators
report it), the command is held over Ts (zero-order hold) and the plant advances by two RK4
substeps with b(t_k), d(t_k) held; the plant's quaternion is renormalised.  The columns are
the state after each step; heading_error = heading(Q) - psi_d(t_k) wrapped to (-pi, pi].
Used by the variant studies (examples/law_variants.py) and their tests: hours of flight
cost seconds (the loop is evaluated by CasADi's virtual machine, n steps per call).
"""
from __future__ import annotations

import casadi as ca

from . import quaternion as quat
from .closed_loop import plant_function
from .sampled import sampled_step_function
from ..layout import NPAR, NPLANT_PAR, NX, NXC, REF, X

__all__ = ["flight_step_function", "flight_chunk"]

NNOISE = 12
SUBSTEPS = 2


def flight_step_function(reference, disturbance) -> ca.Function:
    """One sample: (x, xc, t, noise, par, plant_par, Ts, qw_positive) -> (x_next, xc_next, t_next,
    health, heading_error)."""
    x, xc = ca.SX.sym("x", NX), ca.SX.sym("xc", NXC)
    t, Ts, qwp = ca.SX.sym("t"), ca.SX.sym("Ts"), ca.SX.sym("qw_positive")
    noise = ca.SX.sym("noise", NNOISE)
    par, pp = ca.SX.sym("par", NPAR), ca.SX.sym("plant_par", NPLANT_PAR)
    s = X.split(x)
    dq = ca.vertcat(noise[6:9] / 2, 1)
    Qm = quat.product(s["q"], dq / ca.norm_2(dq))
    Qm = ca.if_else(ca.logic_and(qwp != 0, Qm[3] < 0), -Qm, Qm)
    x_meas = ca.vertcat(s["p"] + noise[0:3], s["v"] + noise[3:6], Qm, s["omega"] + noise[9:12])
    ref = reference.function(t)
    T, G, xc_next, health, _ = sampled_step_function()(x_meas, xc, ref, par, Ts)
    dist = disturbance.function(t)
    f = plant_function()
    h = Ts / SUBSTEPS
    xn = x
    for _ in range(SUBSTEPS):
        k1 = f(xn, T, G, dist, pp)
        k2 = f(xn + h / 2 * k1, T, G, dist, pp)
        k3 = f(xn + h / 2 * k2, T, G, dist, pp)
        k4 = f(xn + h * k3, T, G, dist, pp)
        xn = xn + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    sn = X.split(xn)
    q = sn["q"] / ca.norm_2(sn["q"])
    xn = ca.vertcat(sn["p"], sn["v"], q, sn["omega"])
    a = 2 * ca.atan2(q[2], q[3]) - ref[REF.index("psi_d")]
    err = ca.atan2(ca.sin(a), ca.cos(a))
    return ca.Function("flight_step", [x, xc, t, noise, par, pp, Ts, qwp], [xn, xc_next, t + Ts, health, err],
                       ["x", "xc", "t", "noise", "par", "plant_par", "Ts", "qw_positive"],
                       ["x_next", "xc_next", "t_next", "health", "heading_error"], {"cse": True})


def flight_chunk(reference, disturbance, n: int) -> ca.Function:
    """n samples of flight_step_function as one Function (mapaccum over x, xc, t)."""
    step = flight_step_function(reference, disturbance)
    x, xc, t = ca.MX.sym("x", NX), ca.MX.sym("xc", NXC), ca.MX.sym("t")
    noise = ca.MX.sym("noise", NNOISE)
    par, pp, Ts, qwp = ca.MX.sym("par", NPAR), ca.MX.sym("plant_par", NPLANT_PAR), ca.MX.sym("Ts"), ca.MX.sym("q")
    out = step(x, xc, t, noise, par, pp, Ts, qwp)
    body = ca.Function("body", [ca.vertcat(x, xc, t), noise, par, pp, Ts, qwp],
                       [ca.vertcat(out[0], out[1], out[2]), out[3], out[4]])
    acc = body.mapaccum("flight", n, [0], [0])
    return acc
