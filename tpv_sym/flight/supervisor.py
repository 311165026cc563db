"""Recovery around the sampled law: ``Controller(..., recovery=True)``.

The sampled step (tpv_sym/model/sampled.py) reports a health code and, when a step is
unhealthy, returns a hold command and freezes xc; on its own the law then never comes back.
With ``recovery=True`` the Controller runs the recovery supervisor after every step: one
CasADi Function, tpv_sym/model/supervisor.py (its docstring defines the modes law, saturated,
hold, the anti-windup of u (9)-(11), the frozen and re-initialised estimates and the hold
command), exported as generated/tpv_supervisor.c.  This module evaluates it as that Function
(backend "casadi") or as its generated C, ``tpv_supervisor_step`` through ctypes (backend "c"),
and keeps the bookkeeping: ``ctl.mode`` and ``ctl.mode_steps`` (steps in each mode since
reset).  Every step starts from the law and its health, F and w decide the mode of that step
alone (no latching), so the law is flown again at the first step at which its cause has
passed.  ``ctl.health`` stays the sampled step's own code and ``ctl.first_fault`` the first
unhealthy one.  Not part of the paper's law (which ends at thrust and torque inside the domain
of Theorem 1).
"""
from __future__ import annotations

import ctypes

import numpy as np

from ..codegen import export as codegen
from ..layout import NXC
from .c_entry import c_entry
from ..model.supervisor import HOLD_TILT, MODES, SAT_MARGIN, hold_command_function, supervisor_function

__all__ = ["MODES", "SAT_MARGIN", "HOLD_TILT", "Supervisor", "hold_command"]

def _c_supervisor():
    """ctypes handle of the generated tpv_supervisor_step, compiled once into the cache."""
    p = ctypes.c_void_p
    return c_entry("tpv_supervisor", codegen.write_supervisor, "tpv_supervisor_step",
                   [p, p, p, ctypes.c_int, p, p, p, ctypes.c_double, p, p], defines=["-DTPV_SUPERVISOR_ALONE"])


def hold_command(x, params, theta_hat=None):
    """(thrust, torque[3]) of the hold (tpv_sym.model.supervisor.hold_expressions) at the state x for
    the estimate theta_hat of 1/m (theta0 when None, not finite or not positive)."""
    th = np.nan if theta_hat is None else float(theta_hat)
    T, G = hold_command_function()(np.asarray(x, float), params.controller_vector(), th)
    return float(T), np.asarray(G, float).ravel()


class Supervisor:
    """The recovery modes of a Controller (module docstring): ``before()`` ahead of each sampled step,
    ``after(code)`` behind it returns the (thrust, torque) to fly and updates xc in place."""

    def __init__(self, params, Ts, xc, tel, x, backend="casadi"):
        self.params, self.Ts = params, Ts
        self._xc, self._tel, self._x = xc, tel, x
        self._par = np.ascontiguousarray(params.controller_vector(), dtype=float)
        self._xc0 = np.ascontiguousarray(params.xc0(), dtype=float)
        self._before = np.zeros(NXC)
        self._thrust, self._torque = ctypes.c_double(0.0), np.zeros(3)
        if backend == "c":
            fn = _c_supervisor()
            v = ctypes.c_void_p
            head = (v(x.ctypes.data), v(self._before.ctypes.data), v(xc.ctypes.data))
            tail = (v(tel.ctypes.data), v(self._par.ctypes.data), v(self._xc0.ctypes.data), ctypes.c_double(Ts),
                    v(ctypes.addressof(self._thrust)), v(self._torque.ctypes.data))
            self._evaluate = lambda code: fn(*head, code, *tail)
        else:
            fun = supervisor_function()

            def evaluate(code):
                T, G, xcn, mode, _ = fun(x, self._before, xc, code, tel, self._par, self._xc0, Ts)
                xc[:] = np.asarray(xcn).ravel()
                self._thrust.value = float(T)
                self._torque[:] = np.asarray(G).ravel()
                return int(mode)
            self._evaluate = evaluate
        self.reset()

    def reset(self):
        self.mode = "law"
        self.mode_steps = dict.fromkeys(MODES, 0)

    def before(self):
        """Keep xc before the sampled step (the values the saturated mode freezes)."""
        self._before[:] = self._xc

    def after(self, code):
        """(thrust, torque) to fly after the sampled step returned health ``code``; xc updated."""
        mode = MODES[self._evaluate(int(code))]
        self.mode = mode
        self.mode_steps[mode] += 1
        return self._thrust.value, self._torque.copy()
