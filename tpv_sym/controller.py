"""``tpv_sym.Controller``: the control law as a stateful object for sampled use.

    ctl = Controller(Params.for_vehicle(...), backend="c", sample_rate=500.0)
    ctl.reset()
    thrust, torque = ctl.step(t, x, ref)      # every 1/sample_rate seconds
    ctl.health, ctl.telemetry

Scheme (tpv_sym/sampled.py, the one implementation, also exported as
generated/tpv_sampled.c): at each call the law (9)-(47), (63)-(66) is evaluated
at (x, xc, ref); the returned command is meant to be held by the caller until
the next call (zero-order hold); the controller state xc advances by one
forward-Euler step over Ts = 1/sample_rate, xc <- xc + Ts xc_dot.  The sample
period is fixed: call ``step`` every Ts seconds (t is recorded, not used to
change Ts).

Frames: the paper's (gravity along +z, thrust along -body z, quaternion
(qx, qy, qz, qw) mapping body to inertial vectors as R(Q)^T); tpv_sym.frames
converts from ENU/FLU and NED/FRD.

Health: ``ctl.health`` is a ``Health(ok, code, reason)`` of the last step (codes
in layout.HEALTH_CODES: kappa1_zero, kappa2_zero, theta_hat_zero, F_saturation,
non_finite).  When a step is unhealthy it returns the hold command, thrust =
g/theta0 and torque = -c2 omega, and leaves xc unchanged, so a caller never
receives NaN; the first fault is kept in ``ctl.first_fault`` until ``reset()``.

Backends: ``"casadi"`` evaluates the CasADi Function (about 50 us a call);
``"c"`` calls tpv_sampled_step through ctypes from a library compiled from the
same generated C into the cache directory of tpv_sym.compiled (needs gcc).  Both
give the same outputs to rounding (tested to 1e-12).
"""
from __future__ import annotations

import ctypes
import math
import tempfile
from collections import namedtuple

import numpy as np

from .layout import HEALTH_CODES, NREF, NTELEMETRY, NX, NXC, REF, TELEMETRY, XC
from .params import ParameterError, Params

Health = namedtuple("Health", "ok code reason")

REASONS = {
    "ok": "healthy",
    "kappa1_zero": "kappa1 reached 0 (Phi1 (16) singular)",
    "kappa2_zero": "kappa2 reached 0 (Phi2 (30) singular)",
    "theta_hat_zero": "theta_hat reached 0 (T (63) singular)",
    "F_saturation": "F at its box (9) with w pushing outward: u of (10) escapes",
    "non_finite": "NaN or inf in the inputs or the law's outputs",
}

DEFAULT_SAMPLE_RATE = 1000.0   # Hz, as examples/embed_c/sil.c


def _resolve_params(params) -> Params:
    if params is None:
        return Params()
    if isinstance(params, Params):
        return params
    if isinstance(params, str):
        if params == "section5":
            return Params()
        preset = getattr(Params, "preset", None)
        if preset is None:
            raise ParameterError("params", f"unknown preset {params!r} (this version knows only 'section5')")
        return preset(params)
    raise ParameterError("params", f"must be a Params or a preset name, got {type(params).__name__}")


_LIB = None


def _c_library():
    """ctypes handle of tpv_sampled_step, compiled once into the cache (compiled.cache_dir)."""
    global _LIB
    if _LIB is None:
        from . import codegen
        from .compiled import CFLAGS, BuildError, compiler_available, load_library
        if not compiler_available():
            raise ParameterError("backend", "backend='c' needs a C compiler (gcc, or $CC); use backend='casadi'")
        with tempfile.TemporaryDirectory() as tmp:
            c_file = codegen.write_sampled(tmp)
            try:
                dll, _ = load_library(ctypes.CDLL, c_file, "tpv_sampled", CFLAGS + ["-std=c99"])
            except BuildError as e:
                raise ParameterError("backend", f"backend='c' is unavailable: {e}; use backend='casadi'") from None
        fn = dll.tpv_sampled_step
        p = ctypes.c_void_p
        fn.argtypes = [p, p, p, p, ctypes.c_double, p, p, p]
        fn.restype = ctypes.c_int
        _LIB = (dll, fn)
    return _LIB[1]


class Controller:
    """The paper's controller sampled at ``sample_rate`` Hz (module docstring)."""

    def __init__(self, params=None, backend: str = "casadi", sample_rate: float = DEFAULT_SAMPLE_RATE):
        self.params = _resolve_params(params).validate()
        if backend not in ("casadi", "c"):
            raise ParameterError("backend", f"must be 'casadi' or 'c', got {backend!r}")
        if isinstance(sample_rate, bool) or not isinstance(sample_rate, (int, float)) \
                or not math.isfinite(sample_rate) or sample_rate <= 0:
            raise ParameterError("sample_rate", f"must be a finite number of Hz > 0, got {sample_rate!r}")
        self.backend = backend
        self.sample_rate = float(sample_rate)
        self.Ts = 1.0 / self.sample_rate
        self._par = np.ascontiguousarray(self.params.controller_vector(), dtype=float)
        self._x = np.zeros(NX)
        self._xc = np.zeros(NXC)
        self._ref = np.zeros(NREF)
        self._torque = np.zeros(3)
        self._thrust = ctypes.c_double(0.0)
        self._tel = np.full(NTELEMETRY, np.nan)
        if backend == "c":
            self._fn = _c_library()
            self._ptrs = [a.ctypes.data for a in (self._x, self._xc, self._ref, self._par)]
            self._out_ptrs = [ctypes.addressof(self._thrust), self._torque.ctypes.data, self._tel.ctypes.data]
            # the call's arguments as ready ctypes objects: no conversion per call (benchmarks/controller_step.py)
            self._cargs = (tuple(ctypes.c_void_p(a) for a in self._ptrs) + (ctypes.c_double(self.Ts),)
                           + tuple(ctypes.c_void_p(a) for a in self._out_ptrs))
        else:
            from .sampled import sampled_step_function
            self._fun = sampled_step_function()
        self.reset()

    # ---- state --------------------------------------------------------------
    def reset(self, xc0=None) -> None:
        """Restart from xc(0) (the params' initial estimates, or ``xc0``, 9 numbers)."""
        xc0 = self.params.xc0() if xc0 is None else np.asarray(xc0, dtype=float)
        if xc0.shape != (NXC,) or not np.all(np.isfinite(xc0)):
            raise ParameterError("xc0", f"must be {NXC} finite numbers (layout.XC), got shape {xc0.shape}")
        self._xc[:] = xc0
        self._tel[:] = np.nan
        self.t = None
        self.steps = 0
        self.health = Health(True, 0, "ok")
        self.first_fault = None      # (t, Health) of the first unhealthy step since reset

    @property
    def xc(self) -> np.ndarray:
        """The controller state (layout.XC), a copy."""
        return self._xc.copy()

    @property
    def telemetry(self) -> dict:
        """Signals of the last step, at (x, xc) before the update: layout.TELEMETRY (F, f_d, Q_d,
        omega_d, s1, s2, w, p_tilde, Q_tilde, Omega, theta_hat, thrust_law, torque_law), and the
        estimates after the update (kappa1, kappa2, mu1_hat, theta_bar_hat, vartheta1_hat,
        vartheta2_hat, u), t and health."""
        d = {f: (v.copy() if v.size > 1 else float(v[0])) for f, v in TELEMETRY.split(self._tel).items()}
        for f, v in XC.split(self._xc).items():
            d[f] = v.copy() if v.size > 1 else float(v[0])
        d["t"] = self.t
        d["health"] = self.health.reason
        return d

    # ---- the sampled step ---------------------------------------------------
    def _set_ref(self, t, ref):
        if hasattr(ref, "function"):                      # a tpv_sym.Reference
            self._ref[:] = np.asarray(ref.function(t), dtype=float).ravel()
        elif isinstance(ref, dict):
            for f, _ in REF.fields:                      # the yaw fields (psi_d, ...) default to 0
                self._ref[REF.slice(f)] = ref.get(f, 0.0) if f.startswith("psi_d") else ref[f]
        else:
            self._ref[:] = ref

    def step(self, t, x, ref):
        """One sample at time t: x (13, paper frame), ref (15 = p_d, v_d, a_d, j_d, psi_d,
        psi_d', psi_d''; or a dict of those, the psi_d fields optional, or a tpv_sym.Reference
        evaluated at t).  Returns (thrust [N], torque[3] [N m])."""
        try:
            self._x[:] = x
            if type(ref) is np.ndarray:
                self._ref[:] = ref
            else:
                self._set_ref(t, ref)
        except (ValueError, TypeError, KeyError) as e:
            raise ParameterError("x/ref", f"x must be {NX} numbers and ref {NREF} (layout.REF): {e}") from None
        if self.backend == "c":
            code = self._fn(*self._cargs)
            thrust = self._thrust.value
        else:
            T, G, xcn, h, tel = self._fun(self._x, self._xc, self._ref, self._par, self.Ts)
            thrust = float(T)
            self._torque[:] = np.asarray(G).ravel()
            self._xc[:] = np.asarray(xcn).ravel()
            self._tel[:] = np.asarray(tel).ravel()
            code = int(h)
        self.t = t
        self.steps += 1
        if code != self.health.code:
            name = HEALTH_CODES[code]
            self.health = Health(code == 0, code, name)
        if code and self.first_fault is None:
            self.first_fault = (t, self.health)
        return thrust, self._torque.copy()

