"""The closed loop as the CasADi Functions every compiled backend shares: the right-hand
side f(t, z, p) of z = [x, xc], its dense state Jacobian and the recorded signals, all
with the one packing p = [par, plant_par, dist_scale] (layout.LOOP_PAR)."""
from __future__ import annotations

import casadi as ca

from ..layout import LOOP_PAR, NLOOP_PAR, NREF, NX, NXC
from .closed_loop import SIGNALS, closed_loop_expressions, signals_function

__all__ = ["loop_functions", "signal_blocks"]


def signal_blocks() -> tuple[list[tuple[str, int]], int]:
    """(name, size) of the blocks of the signals Function's output: the reference, then
    closed_loop.SIGNALS; and their total size."""
    f = signals_function()
    blocks = [("ref", NREF)] + [(n, f.numel_out(i)) for i, n in enumerate(SIGNALS)]
    return blocks, sum(n for _, n in blocks)


def loop_functions(reference, disturbance) -> list[ca.Function]:
    """[rhs(t, z, p), its dense state Jacobian, signals(t, z, p)] for this reference and
    disturbance (named tpv_nat_rhs, tpv_nat_jac, tpv_nat_sig in the generated C)."""
    t = ca.SX.sym("t")
    z = ca.SX.sym("z", NX + NXC)
    p = ca.SX.sym("p", NLOOP_PAR)
    blk = LOOP_PAR.split(p)
    par, pp, k = blk["par"], blk["plant_par"], blk["dist_scale"]
    x_dot, xc_dot = closed_loop_expressions(t, z[:NX], z[NX:], par, pp, reference, disturbance, k)
    ode = ca.vertcat(x_dot, xc_dot)
    ref = reference.function(t)
    sig = signals_function()(z[:NX], z[NX:], ref, par)
    opts = {"cse": True}
    return [ca.Function("tpv_nat_rhs", [t, z, p], [ode], opts),
            ca.Function("tpv_nat_jac", [t, z, p], [ca.densify(ca.jacobian(ode, z))], opts),
            ca.Function("tpv_nat_sig", [t, z, p], [ca.vertcat(ref, *[ca.vec(s) for s in sig])], opts)]
