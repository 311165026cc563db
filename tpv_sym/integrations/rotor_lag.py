"""Rotor-lag compensation for the simulator adapters (rotorpy.py, crazyflow.py): the lead that
makes first-order rotors follow their speed command faster, and the time constant it gives.

``lag_compensation=`` of the adapters (with RotorPy's prioritized allocation only; not part of
the paper): RotorPy's rotors follow their speed command with the time constant tau_m
(omega' = (omega_cmd - omega)/tau_m), 72 ms on the Crazyflie, which the attitude loop sees as a
lag at its bandwidth.  ``RotorLagCompensation`` sends instead of the allocated speed w the
command that makes a model of the rotors follow w with the shorter time constant tau_f: the
lead-lag (1 + tau_m s)/(1 + tau_f s), discretised exactly for the zero-order hold at Ts, its
model updated with the clipped command (so a command at a rotor limit does not wind it up).
``"auto"`` (default) takes tau_f = max(tau_m / LEAD_GAIN, 2 Ts): the lead multiplies a step (and
measurement noise) by at most tau_m / tau_f = LEAD_GAIN = 2, and is off where tau_m <= 2 Ts
(RotorPy's Hummingbird); a number is tau_f in seconds; None or 0 sends w unchanged.  (With
LEAD_GAIN = 4 the noise-free flights were as precise, but RotorPy's motion-capture noise reached
the rotor commands four times over: the PX4 SIH vehicle's hover error with noise went from 8.1
to 16 mm; with 2, 7.0 mm: tpv_sym/integrations/README.md.)
"""
from __future__ import annotations

import numpy as np

from ..checks import finite
from ..errors import ParameterError

__all__ = ["LEAD_GAIN", "RotorLagCompensation", "compensated_lag"]


LEAD_GAIN = 2.0        # the largest tau_m / tau_f of the "auto" rotor-lag compensation (module docstring)


class RotorLagCompensation:
    """Rotor speed commands that make first-order rotors (time constant ``tau_m``, sampled with a
    zero-order hold every ``Ts``) follow the wanted speeds w with the time constant ``tau_f``.

    The model rotor speed x (the rotors' speed if the model is right) moves, over one sample,
    x+ = a x + (1 - a) c under the command c (a = exp(-Ts/tau_m)); the command is the one that
    gives x+ = f x + (1 - f) w (f = exp(-Ts/tau_f)), clipped to [w_min, w_max], and x is updated
    with the clipped command.  In continuous time the lead-lag (1 + tau_m s)/(1 + tau_f s)."""

    def __init__(self, tau_m: float, tau_f: float, Ts: float, w_min: float = 0.0, w_max: float = np.inf):
        if not (tau_f > 0 and tau_m > 0 and Ts > 0):
            raise ParameterError("lag_compensation", f"needs tau_m, tau_f, Ts > 0, got {tau_m!r}, {tau_f!r}, {Ts!r}")
        self.tau_m, self.tau_f, self.Ts = float(tau_m), float(tau_f), float(Ts)
        self._a, self._f = np.exp(-Ts / tau_m), np.exp(-Ts / tau_f)
        self.w_min, self.w_max = w_min, w_max
        self.x = None

    def reset(self, rotor_speeds=None):
        """Start from the rotors' speeds (None: from the first wanted speeds)."""
        self.x = None if rotor_speeds is None else np.asarray(rotor_speeds, float).copy()

    def __call__(self, w) -> np.ndarray:
        w = np.asarray(w, float)
        if self.x is None:
            self.x = w.copy()
        target = self._f * self.x + (1 - self._f) * w
        c = np.clip((target - self._a * self.x) / (1 - self._a), self.w_min, self.w_max)
        self.x = self._a * self.x + (1 - self._a) * c
        return c


def compensated_lag(option, quad_params, Ts) -> float | None:
    """The time constant tau_f [s] the rotors follow with under ``RotorPyController(lag_compensation=
    option)`` at the sample period ``Ts``, or None where the compensation is off ("auto" or 0 where
    there is nothing to compensate).  An explicit tau_f > 0 without the rotors' tau_m, or not below
    it, is a ParameterError (it cannot make the rotors follow faster)."""
    if option is None or quad_params is None:
        return None
    tau_m = finite("quad_params['tau_m']", quad_params.get("tau_m") or 0.0, ge=0, unit="s")
    if isinstance(option, str):
        if option != "auto":
            raise ParameterError("lag_compensation", f"must be 'auto', None or a time constant tau_f [s], got {option!r}")
        tau_f = max(tau_m / LEAD_GAIN, 2 * Ts)
    else:
        tau_f = finite("lag_compensation", option, ge=0, unit="s")
        # an explicit tau_f that cannot act was dropped silently: no rotor time constant to compensate, or a
        # tau_f that would slow the rotors down
        if tau_f > 0 and not tau_m > 0:
            raise ParameterError("lag_compensation", f"a time constant tau_f = {tau_f:g} s needs the rotors' tau_m > 0 "
                                 "(quad_params['tau_m'] is missing or 0); None or 'auto' for no compensation")
        if tau_f > 0 and tau_f >= tau_m:
            raise ParameterError("lag_compensation", f"tau_f = {tau_f:g} s must be < the rotors' tau_m = {tau_m:g} s "
                                 "(it makes them follow faster); None or 'auto' for no compensation")
    if tau_m <= 0 or tau_f == 0 or tau_f >= tau_m:       # "auto" or 0: nothing to compensate
        return None
    return tau_f
