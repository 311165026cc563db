"""A sampled flight as one CasADi Function: the sampled step (sampled.py) against the plant (1).

flight_chunk(reference, disturbance, n) -> Function(z0 = [x0[13], xc0[NXC], t0], noise[12 x n], par,
    plant_par, Ts, qw_positive) -> (z = [x; xc; t] [(13 + NXC + 1) x n], health[1 x n], heading_error[1 x n])

Each of the n steps: the controller reads the measured state (x plus ``noise``: position,
velocity and body rate additively, the attitude turned by the small rotation noise[6:9];
with qw_positive = 1 its quaternion is reported with eta >= 0, as simulators and estimators
report it), the command is held over Ts (zero-order hold) and the plant advances by two RK4
substeps with b(t_k), d(t_k) held; the plant's quaternion is renormalised.  The columns are
the state after each step; heading_error = heading(Q) - psi_d(t_k) wrapped to (-pi, pi].
Used by the variant studies (examples/law_variants.py) and their tests: hours of flight
cost seconds (the loop is evaluated by CasADi's virtual machine, n steps per call).

supervised=True flies the step as ``Controller(recovery=True)`` and the integrations do: the
recovery supervisor (supervisor.py: anti-windup of u (9)-(11) and frozen estimates while F is
at its box, the hold and re-initialisation) after each sampled step; the chunk then takes xc0
(the supervisor's re-initialisation values, Params.xc0()) as a last input and returns the
supervisor's mode (supervisor.MODES: 0 law, 1 saturated, 2 hold) as a last output.  Without it
an unhealthy step returns the sampled step's hold command with xc frozen, so a single
F_saturation step (u of (10) escaping) ends the law for the rest of the flight.
"""
from __future__ import annotations

import casadi as ca

from . import quaternion as quat
from .closed_loop import plant_function
from .sampled import sampled_step_function
from .supervisor import supervisor_function
from ..layout import NPAR, NPLANT_PAR, NX, NXC, REF, X

__all__ = ["flight_step_function", "flight_chunk"]

NNOISE = 12
SUBSTEPS = 2


def flight_step_function(reference, disturbance, supervised: bool = False) -> ca.Function:
    """One sample: (x, xc, t, noise, par, plant_par, Ts, qw_positive) -> (x_next, xc_next, t_next,
    health, heading_error); supervised: (..., xc0) -> (..., mode) (module docstring)."""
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
    T, G, xc_next, health, tel = sampled_step_function()(x_meas, xc, ref, par, Ts)
    xc0 = ca.SX.sym("xc0", NXC)
    if supervised:
        T, G, xc_next, mode, health = supervisor_function()(x_meas, xc, xc_next, health, tel, par, xc0, Ts)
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
    ins, outs = [x, xc, t, noise, par, pp, Ts, qwp], [xn, xc_next, t + Ts, health, err]
    names_in = ["x", "xc", "t", "noise", "par", "plant_par", "Ts", "qw_positive"]
    names_out = ["x_next", "xc_next", "t_next", "health", "heading_error"]
    if supervised:
        ins, outs, names_in, names_out = ins + [xc0], outs + [mode], names_in + ["xc0"], names_out + ["mode"]
    return ca.Function("flight_step", ins, outs, names_in, names_out, {"cse": True})


def flight_chunk(reference, disturbance, n: int, supervised: bool = False) -> ca.Function:
    """n samples of flight_step_function as one Function (mapaccum over x, xc, t); supervised:
    xc0 a last input, the mode a last output (module docstring)."""
    step = flight_step_function(reference, disturbance, supervised)
    x, xc, t = ca.MX.sym("x", NX), ca.MX.sym("xc", NXC), ca.MX.sym("t")
    noise = ca.MX.sym("noise", NNOISE)
    par, pp, Ts, qwp = ca.MX.sym("par", NPAR), ca.MX.sym("plant_par", NPLANT_PAR), ca.MX.sym("Ts"), ca.MX.sym("q")
    xc0 = [ca.MX.sym("xc0", NXC)] if supervised else []
    out = step(x, xc, t, noise, par, pp, Ts, qwp, *xc0)
    body = ca.Function("body", [ca.vertcat(x, xc, t), noise, par, pp, Ts, qwp, *xc0],
                       [ca.vertcat(out[0], out[1], out[2]), *out[3:]])
    acc = body.mapaccum("flight", n, [0], [0])
    return acc
