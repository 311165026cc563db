"""Prioritized control allocation: (thrust, body moments) -> rotor forces within their limits.

Not part of the paper, whose law ends at the thrust T (63) and the torque Gamma (44);
a flight stack turns those into rotor commands.  When the rotors cannot deliver
the whole command, this allocation keeps, in this order,
  1. the collective thrust, clipped to [n f_min, n f_max];
  2. the roll and pitch moments (the thrust direction the translational loop
     (9)-(38) relies on), scaled together by the largest alpha_rp in [0, 1] that
     keeps every rotor force in [f_min, f_max];
  3. the yaw moment, scaled likewise by alpha_y,
as flight stacks do (PX4's mixer gives up yaw first).  A rotor-by-rotor clip of
the unconstrained solution (RotorPy's ``cmd_ctbm``) instead changes the thrust
and the tilt moments whenever a rotor saturates; on RotorPy's Hummingbird with a
fast yaw reference that flew the vehicle away (tpv_sym/flight/README.md, "Allocation").

    prioritized(TM_to_f[n x 4], thrust, moment[3], f_min, f_max) -> forces[n], reduced

TM_to_f maps [thrust, M_x, M_y, M_z] to the n rotor forces (the inverse of the
vehicle's allocation matrix), in whatever body frame the moments are expressed
(FLU for RotorPy; the paper's torque is FRD: convert with tpv_sym.flight.frames first).
``reduced`` is 1 when the thrust was clipped or a moment scaled.  One CasADi
Function, evaluated by ``prioritized_allocation`` and exported by ``tpv-sym
codegen`` as generated/tpv_allocation.c (``tpv_allocation``, flat, no heap).
"""
from __future__ import annotations

from functools import lru_cache

import casadi as ca
import numpy as np

__all__ = ["N_ROTORS", "allocation_expressions", "allocation_function", "prioritized_allocation"]

N_ROTORS = 4          # the exported Function's size (quadrotors; n_rotors= for others)


def _largest_fraction(f, b, f_min, f_max):
    """Largest alpha in [0, 1] with f_min <= f_i + alpha b_i <= f_max for every i (f inside the box)."""
    alpha = ca.DM(1)
    for i in range(f.numel()):
        up = (f_max - f[i]) / ca.if_else(b[i] > 0, b[i], 1)
        down = (f_min - f[i]) / ca.if_else(b[i] < 0, b[i], -1)
        alpha = ca.fmin(alpha, ca.if_else(b[i] > 0, up, ca.if_else(b[i] < 0, down, 1)))
    return ca.fmax(alpha, 0)


def allocation_expressions(TM_to_f, thrust, moment, f_min, f_max):
    """forces, reduced of the prioritized allocation (module docstring), as expressions."""
    n = TM_to_f.shape[0]
    T = ca.fmin(ca.fmax(thrust, n * f_min), n * f_max)
    f = TM_to_f[:, 0] * T
    b_rp = TM_to_f[:, 1:3] @ moment[0:2]
    a_rp = _largest_fraction(f, b_rp, f_min, f_max)
    f = f + a_rp * b_rp
    b_y = TM_to_f[:, 3] * moment[2]
    a_y = _largest_fraction(f, b_y, f_min, f_max)
    f = ca.fmin(ca.fmax(f + a_y * b_y, f_min), f_max)        # rounding only: f is in range by construction
    reduced = ca.logic_or(T != thrust, ca.logic_or(a_rp < 1, a_y < 1))
    return f, reduced


@lru_cache(maxsize=None)
def allocation_function(n_rotors: int = N_ROTORS) -> ca.Function:
    """allocation(TM_to_f[n x 4], thrust, moment[3], f_min, f_max) -> (forces[n], reduced)."""
    A = ca.SX.sym("TM_to_f", n_rotors, 4)
    T, M = ca.SX.sym("thrust"), ca.SX.sym("moment", 3)
    lo, hi = ca.SX.sym("f_min"), ca.SX.sym("f_max")
    f, reduced = allocation_expressions(A, T, M, lo, hi)
    return ca.Function("allocation", [A, T, M, lo, hi], [f, reduced],
                       ["TM_to_f", "thrust", "moment", "f_min", "f_max"], ["forces", "reduced"])


def prioritized_allocation(TM_to_f, thrust, moment, f_min, f_max):
    """Rotor forces (NumPy, n) and whether the command was reduced (bool); module docstring."""
    A = np.asarray(TM_to_f, dtype=float)
    f, reduced = allocation_function(A.shape[0])(A, float(thrust), np.asarray(moment, float), f_min, f_max)
    return np.asarray(f).ravel(), bool(reduced)
