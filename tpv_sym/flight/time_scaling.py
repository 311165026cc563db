"""``Controller(time_scaling=True)``: the reference flown slower where it leaves the envelope.

NOT part of the paper's law (which takes the reference's schedule as given); a named,
switchable option of the Controller, off by default.  The rule is
tpv_sym/model/time_scaling.py (also exported as generated/tpv_time_scaling.c): the law is
handed the reference at tau(t), tau' = s in [s_min, 1], with its derivatives by the chain
rule, and s falls where the reference's acceleration a(tau) s^2 + v(tau) s' would exceed
a_max, or where |F_i| / Um of the last step exceeds F_on.  Why: past the envelope
Um - um1 (Assumption 2) F sits at its box and the law falls behind a schedule it cannot
keep; given a slower schedule along the same path it tracks a reference inside the
envelope, so the vehicle stays on the path and arrives late (the lag t - tau) instead of
cutting corners or flying away.

``TimeScaling.for_params(params)`` derives the settings from a parameter set:
a_max = the envelope Um - um1 (flight/envelope.py), s_min = S_MIN, F_on = F_ON,
omega_s = k1 (the position loop's rate: s moves no faster than the law closes the
position error it causes).  A reference inside the envelope, with F below F_on Um, is
handed to the law unchanged (s = 1), bit for bit.
"""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

from ..errors import ParameterError
from ..layout import NTIME_SCALING, TIME_SCALING
from ..model.time_scaling import time_scaling_function
from .envelope import check_reference, envelope

__all__ = ["S_MIN", "F_ON", "TimeScaling", "TimeScaler", "TIME_SCALING_OPTIONS", "apply_time_scaling"]

S_MIN = 0.2        # the reference never runs slower than a fifth of its schedule
F_ON = 0.8         # |F_i| / Um beyond which the reference slows (1: at the box)


@dataclass(frozen=True)
class TimeScaling:
    """Settings of the time scaling (layout.TIME_SCALING_PAR): a_max [m/s^2], s_min, F_on, omega_s [rad/s]."""

    a_max: float
    s_min: float = S_MIN
    F_on: float = F_ON
    omega_s: float = 1.0

    @classmethod
    def for_params(cls, params, **overrides) -> "TimeScaling":
        """a_max = Um - um1, s_min = S_MIN, F_on = F_ON, omega_s = k1 (module docstring); keywords override."""
        return cls(**{"a_max": envelope(params), "omega_s": float(params.k1), **overrides}).validate()

    def validate(self) -> "TimeScaling":
        for name, ok, rule in (("a_max", self.a_max > 0, "> 0 m/s^2"), ("s_min", 0 < self.s_min <= 1, "in (0, 1]"),
                               ("F_on", 0 <= self.F_on < 1, "in [0, 1)"), ("omega_s", self.omega_s > 0, "> 0 rad/s")):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or not ok:
                raise ParameterError(f"time_scaling.{name}", f"must be a finite number {rule}, got {v!r}")
        return self

    def vector(self) -> np.ndarray:
        return np.array([self.a_max, self.s_min, self.F_on, self.omega_s], dtype=float)

    def as_dict(self) -> dict:
        return asdict(self)


class TimeScaler:
    """The state (lag = t - tau, s, s') of the time scaling and its step, through the CasADi Function of
    tpv_sym/model/time_scaling.py (the same expressions as generated/tpv_time_scaling.c)."""

    def __init__(self, settings: TimeScaling, Ts: float):
        self.settings, self.Ts = settings, float(Ts)
        self._par = settings.vector()
        self._fun = time_scaling_function()
        self.state = np.zeros(NTIME_SCALING)
        self.s_target = 1.0
        self.reset()

    def reset(self):
        self.state[:] = (0.0, 1.0, 0.0)
        self.s_target = 1.0

    @property
    def lag(self) -> float:
        """t - tau [s]."""
        return float(self.state[TIME_SCALING.index("lag")])

    @property
    def s(self) -> float:
        return float(self.state[TIME_SCALING.index("s")])

    def step(self, ref_tau: np.ndarray, F_ratio: float) -> np.ndarray:
        """The reference for the law at this sample (from ref_tau, the reference at t - self.lag); advances the state."""
        ref, nxt, s_target, _ = self._fun(ref_tau, self.state, F_ratio if math.isfinite(F_ratio) else 0.0, self._par,
                                       self.Ts)
        self.state[:] = np.asarray(nxt).ravel()
        self.s_target = float(s_target)
        return np.asarray(ref, dtype=float).ravel()


TIME_SCALING_OPTIONS = ("auto", True, False, None)     # apply_time_scaling's options besides a TimeScaling


def apply_time_scaling(controller, reference, t_final: float, option) -> None:
    """A flight's ``time_scaling`` option on a Controller (the simulator adapters' fly(): RotorPy's and
    crazyflow's): None leaves it as it is; True, False or a TimeScaling set it
    (Controller.set_time_scaling); "auto" turns it on (TimeScaling.for_params) when ``reference``
    leaves the envelope over [0, t_final] (the pre-flight check, flight/envelope.py) and the
    Controller has none, else leaves it.  Anything else: one ParameterError naming time_scaling."""
    if not (isinstance(option, TimeScaling) or any(option is o for o in (True, False, None))
            or (isinstance(option, str) and option == "auto")):
        raise ParameterError("time_scaling", f"must be 'auto', True, False, None or a TimeScaling, got {option!r}"[:300])
    if option is None:
        return
    if isinstance(option, str):
        if controller.time_scaling is not None or \
                not check_reference(controller.params, reference, t_final, warn=False)["beyond_envelope"]:
            return
        option = True
    controller.set_time_scaling(option)
