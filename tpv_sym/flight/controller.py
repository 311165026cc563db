"""``tpv_sym.Controller``: the control law as a stateful object for sampled use.

    ctl = Controller(Params.for_vehicle(...), backend="c", sample_rate=500.0)
    ctl.reset()
    thrust, torque = ctl.step(t, x, ref)      # every 1/sample_rate seconds
    ctl.health, ctl.telemetry

Scheme (tpv_sym/model/sampled.py, the one implementation, also exported as
generated/tpv_sampled.c): at each call the law (9)-(47), (63)-(66) is evaluated
at (x, xc, ref); the returned command is meant to be held by the caller until
the next call (zero-order hold); the controller state xc advances by one
forward-Euler step over Ts = 1/sample_rate, xc <- xc + Ts xc_dot.  The sample
period is fixed: call ``step`` every Ts seconds (t is recorded, not used to
change Ts).

Frames: the paper's (gravity along +z, thrust along -body z, quaternion
(qx, qy, qz, qw) mapping body to inertial vectors as R(Q)^T); tpv_sym.flight.frames
converts from ENU/FLU and NED/FRD.

Health: ``ctl.health`` is a ``Health(ok, code, reason)`` of the last step (codes of
the failure table, failures.CONTROLLER_HEALTH: the law's kappa1_zero, kappa2_zero,
theta_hat_zero, F_saturation, non_finite, and bad_quaternion (6), a quaternion of x
whose norm differs from 1 by more than QUAT_TOL = 1e-3, zero included, which the law's
R(Q) would silently scale).  When a step is unhealthy it returns the hold command, thrust =
g/theta0 and torque = -c2 omega, and leaves xc unchanged, so a caller never
receives NaN; the first fault is kept in ``ctl.first_fault`` until ``reset()``.
With ``recovery=True`` a supervisor (tpv_sym/model/supervisor.py, the same Function as
generated/tpv_supervisor.c; tpv_sym/flight/supervisor.py runs it) runs after every
step: anti-windup of F (9)-(11) and of the adaptive estimates while F is at its box
(mode "saturated", the law's own command), re-initialisation of an estimate at a
singularity and a hold that keeps the vehicle level and slow (mode "hold"), and the
law again at the first step at which the cause has passed (mode "law");
``ctl.mode``, ``ctl.mode_steps`` and the telemetry's "mode" report it.  Off by
default: the paper's law and its health codes alone, as generated/tpv_sampled.c.

Backends: ``"c"`` calls tpv_sampled_step, compiled from the same generated C into the
cache directory of tpv_sym.build.compiled (needs gcc), about 1 us a step;
``"casadi"`` evaluates the CasADi Function (about 100 us a call).  Both give the same
outputs to rounding (tested to 1e-12).  The default (``backend=None``) is "c" when it
can be built, else "casadi" with one warning line saying why.

Threads: one Controller may be stepped from several threads; each step is whole (the
extension holds the GIL from its copy of x and ref to its bookkeeping, the other
bindings take a lock), so every call returns the command for its own x and ref.
The steps still share one controller state xc, advanced once per call in the order
the calls take: a controller per vehicle, not per thread, is what the law assumes.

Bindings of backend "c" (``ctl.binding``): ``"extension"``, a CPython extension
(tpv_sym/flight/_sampled_ext.c compiled with generated/tpv_sampled.c at first use, against
this interpreter's and NumPy's headers): ``ctl.step`` is then one C method that copies
x and ref, calls the C and keeps the health bookkeeping, because through ctypes the
foreign call alone costs about 1 us (benchmarks/controller_step.py).  ``"ctypes"``,
the fallback when the extension cannot be built (no Python.h, e.g. Debian's python3
without python3-dev), with one warning line.  Choose with ``binding="auto"`` (default:
the extension, else ctypes), ``"extension"`` (an error if unavailable) or ``"ctypes"``;
``$TPV_SYM_BINDING`` sets the default.  ``binding`` is ignored by backend "casadi"
(``ctl.binding == "casadi"``).
"""
from __future__ import annotations

import ctypes
import importlib.machinery
import importlib.util
import math
import os
import sysconfig
import threading
from collections import namedtuple
from importlib import resources
from pathlib import Path

import casadi as ca
import numpy as np

from ..build.compiled import CFLAGS, BuildError, build, casadi_source, compiler_available, warn
from ..codegen import export as codegen
from ..build.cargs import c_value
from ..layout import NREF, NTELEMETRY, NX, NXC, REF, TELEMETRY, X, XC
from ..errors import ParameterError
from ..failures import CONTROLLER_HEALTH, QUAT_TOL, failure
from ..model.sampled import sampled_step_function
from ..params.core import Params
from .c_entry import HIDDEN, c_entry
from .envelope import check_reference, envelope
from .supervisor import Supervisor
from .time_scaling import TimeScaler, TimeScaling

__all__ = ["Health", "REASONS", "DEFAULT_SAMPLE_RATE", "BINDINGS", "HIDDEN", "Controller"]

Health = namedtuple("Health", "ok code reason")

REASONS = {name: failure(name).message for name in CONTROLLER_HEALTH}     # the failure table (failures.py)

DEFAULT_SAMPLE_RATE = 1000.0   # Hz, as examples/embed_c/sil.c
BINDINGS = ("auto", "extension", "ctypes")
HEALTH_NAMES = CONTROLLER_HEALTH      # failures.py: the law's health codes, then the Controller's own
BAD_QUATERNION = failure("bad_quaternion").health
_Q = X.slice("q")
_A_D, _F = REF.slice("a_d"), TELEMETRY.slice("F")
_HEALTH = tuple(Health(c == 0, c, name) for c, name in enumerate(HEALTH_NAMES))


def _resolve_params(params) -> Params:
    if params is None:
        return Params()
    if isinstance(params, Params):
        return params
    if isinstance(params, str):
        if params == "section5":
            return Params()
        return Params.preset(params)
    raise ParameterError("params", f"must be a Params or a preset name, got {type(params).__name__}")


# ---- inputs ------------------------------------------------------------------
def _ref_from_dict(ref: dict) -> np.ndarray:
    out = np.zeros(NREF)
    for f, n in REF.fields:                              # the yaw fields (psi_d, ...) default to 0
        if f not in ref and not f.startswith("psi_d"):
            names = ", ".join(g for g, _ in REF.fields)
            raise ParameterError("ref", f"the dict has no field {f!r} (layout.REF: {names})")
        out[REF.slice(f)] = _as_vector(None, ref.get(f, 0.0), None, n, f"ref[{f!r}]")
    return out


def _as_vector(t, value, which, n=None, name=None) -> np.ndarray:
    """``value`` as a C-contiguous float64 vector: x (which 0, 13 numbers, layout.X) or ref
    (which 1: 15 numbers, layout.REF, a dict of its fields or a tpv_sym.Reference evaluated
    at t).  Raises ParameterError (one line) for anything else: the wrong length, a 2-D
    array, non-numbers.  The one converter of both bindings (the extension calls it for
    whatever is not already a float64 vector or a list of floats)."""
    if which is not None:
        n, name = (NX, "x") if which == 0 else (NREF, "ref")
    if which == 1 and not isinstance(value, np.ndarray):
        if hasattr(value, "function"):                   # a tpv_sym.Reference, compiled once
            value = _reference_values(value, t)
            if value.shape == (NREF,):
                return value
        elif isinstance(value, dict):
            return _ref_from_dict(value)
    what = f"must be {n} numbers" + (" (layout.X)" if name == "x" else " (layout.REF)" if name == "ref" else "")
    try:
        a = np.asarray(value)
        if a.dtype.kind == "O":                          # float() of each: None or a str is an error, not NaN
            items = a.ravel().tolist()
            if any(isinstance(v, (str, bytes)) for v in items):
                raise TypeError("got a string")
            a = np.array([float(v) for v in items]).reshape(a.shape)
        if a.dtype.kind not in "biuf":
            raise TypeError(f"got dtype {a.dtype}")
        a = np.ascontiguousarray(a, dtype=np.float64)
    except (TypeError, ValueError, OverflowError) as e:
        raise ParameterError(name, f"{what}: {' '.join(str(e).split())}") from None      # one line
    if n == 1 and a.ndim == 0:
        a = a.reshape(1)
    if a.shape != (n,):
        raise ParameterError(name, f"{what} in a 1-D sequence, got shape {a.shape}")
    return a


# ---- a tpv_sym.Reference given to step(): its Function compiled once --------------------------
_REF_EVALUATORS: dict = {}


class _CompiledReference:
    """t -> ref[15] of a tpv_sym.Reference: its CasADi Function generated as C, compiled into
    the cache of tpv_sym.build.compiled and called through ctypes (about 2 us a call against
    about 80 us for the CasADi Function's own call, benchmarks/controller_step.py)."""

    def __init__(self, function):
        t = ca.SX.sym("t")
        f = ca.Function("tpv_ref_eval", [t], [ca.densify(ca.vec(function(t)))])
        self._dll, _ = build("tpv_ref_eval", lambda folder: casadi_source(folder, "tpv_ref_eval", [f]),
                             CFLAGS + ["-std=c99"], entry="tpv_ref_eval")
        n = ctypes.c_longlong
        sizes = [n(0) for _ in range(4)]
        self._dll.tpv_ref_eval_work(*[ctypes.byref(s) for s in sizes])
        sz_arg, sz_res, sz_iw, sz_w = (max(1, s.value) for s in sizes)
        self._t = ctypes.c_double(0.0)
        self._out = np.zeros(f.numel_out(0))
        self._arg = (ctypes.c_void_p * sz_arg)(ctypes.addressof(self._t))
        self._res = (ctypes.c_void_p * sz_res)(self._out.ctypes.data)
        self._iw = (n * sz_iw)()
        self._w = (ctypes.c_double * sz_w)()
        self._fn = self._dll.tpv_ref_eval
        self._fn.argtypes = [ctypes.c_void_p] * 4 + [ctypes.c_int]
        self._fn.restype = ctypes.c_int
        self._lock = threading.Lock()

    def __call__(self, t):
        if type(t) is not float:
            t = c_value("t", t, ctypes.c_double, "the reference")
        with self._lock:                      # one scratch buffer: threads take turns
            self._t.value = t
            self._fn(self._arg, self._res, self._iw, self._w, 0)
            return self._out.copy()


def _reference_values(reference, t) -> np.ndarray:
    """reference.function(t) as a float vector, through its compiled copy where a compiler is
    available (built once per Reference and process), else the CasADi call."""
    ev = _REF_EVALUATORS.get(id(reference))
    if ev is None or ev[0] is not reference:
        fast = None
        if compiler_available():
            try:
                fast = _CompiledReference(reference.function)
            except (BuildError, OSError, AttributeError):
                fast = None
        if len(_REF_EVALUATORS) >= 16:
            _REF_EVALUATORS.pop(next(iter(_REF_EVALUATORS)))
        ev = _REF_EVALUATORS[id(reference)] = (reference, fast)
    if ev[1] is not None:
        return ev[1](t)
    return np.asarray(reference.function(t), dtype=float).ravel()


# ---- the C library through ctypes (the fallback binding) ----------------------
def _c_library():
    """ctypes handle of tpv_sampled_step, compiled once into the cache (compiled.cache_dir)."""
    p = ctypes.c_void_p
    return c_entry("tpv_sampled", codegen.write_sampled, "tpv_sampled_step", [p, p, p, p, ctypes.c_double, p, p, p])


# ---- the CPython extension (the default binding) ------------------------------
_EXT = None             # the module, or the BuildError that prevented it (not retried in this process)
_EXT_NAME = "tpv_sym._sampled_ext"
_EXT_MARK = '#include "tpv_sampled.c"\n'


def _python_include() -> str:
    return sysconfig.get_paths()["include"]


def _load_extension(path: str):
    """Import the compiled extension from ``path`` (the module name matches PyInit__sampled_ext)."""
    loader = importlib.machinery.ExtensionFileLoader(_EXT_NAME, path)
    spec = importlib.util.spec_from_file_location(_EXT_NAME, path, loader=loader)
    module = importlib.util.module_from_spec(spec)
    loader.exec_module(module)
    return module


def _extension():
    """tpv_sym._sampled_ext, built once into the cache of tpv_sym.build.compiled: the wrapper
    with generated/tpv_sampled.c pasted in, against this interpreter's Python.h and
    NumPy's headers.  Raises compiled.BuildError if it cannot be built or loaded."""
    global _EXT
    if _EXT is None:
        try:
            include = _python_include()
            if not Path(include, "Python.h").is_file():
                raise BuildError(f"Python.h is not in {include} (install the Python headers, e.g. python3-dev)")
            wrapper = resources.files("tpv_sym.flight").joinpath("_sampled_ext.c").read_text()
            # the ABI in the source, hence in the cache key (compiled.cached_library)
            abi = (f"/* built for {sysconfig.get_config_var('EXT_SUFFIX')}, Python {sysconfig.get_python_version()}"
                   f", NumPy {np.__version__} */\n")

            def write(folder):
                return abi + wrapper.replace(_EXT_MARK, codegen.write_sampled(folder).read_text())
            # no -std=c99 (Python.h needs C11 or GNU C), so no fused multiply-adds either: the same
            # arithmetic as the ctypes library and a -std=c99 flight build (tested bit for bit)
            flags = CFLAGS + HIDDEN + ["-ffp-contract=off", "-I", include, "-I", np.get_include(),
                                       f"-DTPV_QUAT_TOL={QUAT_TOL!r}", f"-DTPV_BAD_QUATERNION={BAD_QUATERNION}"]
            _EXT, _ = build("tpv_sampled_ext", write, flags, loader=_load_extension, entry="Stepper")
        except BuildError as e:
            _EXT = e
    if isinstance(_EXT, BuildError):
        raise _EXT
    return _EXT


# ---- the step, per binding: same interface as _sampled_ext.Stepper -------------
def _bad_quaternion(x) -> bool:
    """True when the quaternion of x is not unit within QUAT_TOL (a NaN is non_finite)."""
    a, b, c, d = x[_Q].tolist()
    return abs(math.sqrt(a * a + b * b + c * c + d * d) - 1.0) > QUAT_TOL


class _PyStepper:
    """Health bookkeeping of the Python bindings (what the extension's Stepper keeps in C),
    and the lock that makes each step whole when threads share the Controller."""

    def step(self, t, x, ref):
        with self._lock:
            self._fill(t, x, ref)
            bad_q = _bad_quaternion(self._x)
            if bad_q:
                self._x[_Q] = np.nan                   # the law's hold command, xc unchanged
            thrust, torque, code = self._call()
            self._book(t, BAD_QUATERNION if bad_q and code else code)
            return thrust, torque

    def reset(self):
        self.t, self.steps, self.code, self.fault_code, self.fault_t = None, 0, 0, -1, None

    def _book(self, t, code):
        self.t = t
        self.steps += 1
        self.code = code
        if code and self.fault_code < 0:
            self.fault_code, self.fault_t = code, t

    def _fill(self, t, x, ref):
        if type(x) is np.ndarray and x.shape == (NX,) and x.dtype.kind == "f":
            self._x[:] = x
        else:
            self._x[:] = _as_vector(t, x, 0)
        if type(ref) is np.ndarray and ref.shape == (NREF,) and ref.dtype.kind == "f":
            self._ref[:] = ref
        else:
            self._ref[:] = _as_vector(t, ref, 1)


class _CtypesStepper(_PyStepper):
    def __init__(self, x, xc, ref, par, tel, Ts):
        self._fn = _c_library()
        self._x, self._ref = x, ref
        self._torque = np.zeros(3)
        self._thrust = ctypes.c_double(0.0)
        # the call's arguments as ready ctypes objects: no conversion per call (benchmarks/controller_step.py)
        ptrs = [a.ctypes.data for a in (x, xc, ref, par)]
        outs = [ctypes.addressof(self._thrust), self._torque.ctypes.data, tel.ctypes.data]
        self._cargs = (tuple(ctypes.c_void_p(a) for a in ptrs)
                       + (ctypes.c_double(c_value("sample_rate", Ts, ctypes.c_double, "tpv_sampled_step()")),)
                       + tuple(ctypes.c_void_p(a) for a in outs))
        self._lock = threading.Lock()
        self.reset()

    def _call(self):
        code = self._fn(*self._cargs)
        return self._thrust.value, self._torque.copy(), code


class _CasadiStepper(_PyStepper):
    def __init__(self, x, xc, ref, par, tel, Ts):
        self._fun = sampled_step_function()
        self._x, self._xc, self._ref, self._par, self._tel, self._Ts = x, xc, ref, par, tel, Ts
        self._lock = threading.Lock()
        self.reset()

    def _call(self):
        T, G, xcn, h, tel = self._fun(self._x, self._xc, self._ref, self._par, self._Ts)
        self._xc[:] = np.asarray(xcn).ravel()
        self._tel[:] = np.asarray(tel).ravel()
        return float(T), np.asarray(G, dtype=float).ravel(), int(h)


def _resolve_binding(binding) -> str:
    name = "binding"
    if binding is None:
        binding, name = os.environ.get("TPV_SYM_BINDING") or "auto", "TPV_SYM_BINDING"
    if binding not in BINDINGS:
        raise ParameterError(name, f"must be one of {', '.join(BINDINGS)}, got {binding!r}")
    return binding


def _c_stepper(binding: str, arrays, Ts):
    """(stepper, binding name) of backend "c" (module docstring)."""
    if not compiler_available():
        raise ParameterError("backend", "backend='c' needs a C compiler (gcc, or $CC); use backend='casadi'")
    if binding != "ctypes":
        try:
            ext = _extension()
        except BuildError as e:
            if binding == "extension":
                raise ParameterError("binding", f"the extension binding is unavailable: {e}") from None
            warn(f"the extension binding of Controller(backend='c') cannot be built ({e}); "
                 "using ctypes instead (about 3 us more per step)")
        else:
            return ext.Stepper(*arrays, Ts, _as_vector), "extension"
    return _CtypesStepper(*arrays, Ts), "ctypes"


class Controller:
    """The paper's controller sampled at ``sample_rate`` Hz (module docstring)."""

    def __init__(self, params=None, backend: str | None = None, sample_rate: float = DEFAULT_SAMPLE_RATE,
                 binding: str | None = None, recovery: bool = False, time_scaling=False):
        self.params = _resolve_params(params).validate()
        if backend not in (None, "casadi", "c"):
            raise ParameterError("backend", f"must be 'c', 'casadi' or None (the fastest available), got {backend!r}")
        if isinstance(sample_rate, bool) or not isinstance(sample_rate, (int, float)) \
                or not math.isfinite(sample_rate) or sample_rate <= 0 or not math.isfinite(1.0 / sample_rate):
            raise ParameterError("sample_rate", f"must be a finite number of Hz > 0 with a finite period "
                                 f"1/sample_rate, got {sample_rate!r}")
        binding = _resolve_binding(binding)
        self.sample_rate = float(sample_rate)
        self.Ts = 1.0 / self.sample_rate
        self._par = np.ascontiguousarray(self.params.controller_vector(), dtype=float)
        self._x = np.zeros(NX)
        self._xc = np.zeros(NXC)
        self._ref = np.zeros(NREF)
        self._tel = np.full(NTELEMETRY, np.nan)
        arrays = (self._x, self._xc, self._ref, self._par, self._tel)
        stepper = None
        if backend in (None, "c"):
            try:
                stepper, self.binding = _c_stepper(binding, arrays, self.Ts)
                backend = "c"
            except ParameterError as e:
                if backend == "c" or e.parameter == "binding":
                    raise
                # the default: the fastest available, saying why not
                warn(f"Controller: backend 'c' is unavailable ({str(e).split(': ', 1)[-1]}); using backend="
                     "'casadi' (about 100 us a step against about 1 us)")
                backend = "casadi"
        if stepper is None:
            stepper, self.binding = _CasadiStepper(*arrays, self.Ts), "casadi"
        self._stepper, self.backend = stepper, backend
        # ctl.step is the binding's step itself (for the extension, one C method): no Python
        # frame in between (benchmarks/controller_step.py); Controller.step documents it
        if not isinstance(recovery, bool):
            raise ParameterError("recovery", f"must be True or False, got {recovery!r}")
        self.recovery = recovery
        self._supervisor = (Supervisor(self.params, self.Ts, self._xc, self._tel, self._x, backend) if recovery
                            else None)
        self._law_step = self._recovering_step if recovery else self._stepper.step
        self.step = self._law_step
        self._scaler, self.reference_check = None, None
        self._envelope = envelope(self.params)
        self.set_time_scaling(time_scaling)

    # ---- state --------------------------------------------------------------
    def reset(self, xc0=None) -> None:
        """Restart from xc(0) (the params' initial estimates, or ``xc0``, 9 numbers)."""
        xc0 = self.params.xc0() if xc0 is None else np.asarray(xc0, dtype=float)
        if xc0.shape != (NXC,) or not np.all(np.isfinite(xc0)):
            raise ParameterError("xc0", f"must be {NXC} finite numbers (layout.XC), got shape {xc0.shape}")
        self._xc[:] = xc0
        self._tel[:] = np.nan
        self._stepper.reset()
        if self._supervisor is not None:
            self._supervisor.reset()
        if self._scaler is not None:
            self._scaler.reset()
        self._ts_tel = (math.nan, 1.0, 1.0, 0.0)

    # ---- the reference: the envelope check and the time scaling ----------------
    def set_time_scaling(self, time_scaling) -> None:
        """Turn the reference time scaling (flight/time_scaling.py) on (True: TimeScaling.for_params,
        or a TimeScaling) or off (False, the default), and reset.  With it on, ``step`` takes the
        reference as a function of time (a tpv_sym.Reference or a callable tau -> ref[15]), evaluates
        it at tau and hands the law the time-scaled reference."""
        if time_scaling is True:
            time_scaling = TimeScaling.for_params(self.params)
        if time_scaling is False or time_scaling is None:
            self._scaler, self.step = None, self._law_step
        elif isinstance(time_scaling, TimeScaling):
            self._scaler, self.step = TimeScaler(time_scaling.validate(), self.Ts), self._time_scaled_step
        else:
            raise ParameterError("time_scaling", f"must be True, False or a TimeScaling, got {time_scaling!r}")
        self.reset()

    @property
    def time_scaling(self):
        """The TimeScaling settings in use, or None (off)."""
        return None if self._scaler is None else self._scaler.settings

    def check_reference(self, reference, t_final: float, name: str = "the reference", warn: bool = True) -> dict:
        """The pre-flight check of tpv_sym.flight.envelope.check_reference against these parameters (one
        warning line beyond the envelope); kept in ``ctl.reference_check`` and the telemetry."""
        self.reference_check = check_reference(self.params, reference, t_final, name=name,
                                               time_scaling=self._scaler is not None, warn=warn, stacklevel=3)
        return self.reference_check

    @property
    def mode(self) -> str:
        """Mode of the last step: "law", "saturated" or "hold" (supervisor.py); "law" without recovery
        unless the last step was unhealthy ("hold")."""
        if self._supervisor is not None:
            return self._supervisor.mode
        return "law" if self._stepper.code == 0 else "hold"

    @property
    def mode_steps(self) -> dict:
        """Steps since reset in each mode (recovery=True only; None otherwise)."""
        return None if self._supervisor is None else dict(self._supervisor.mode_steps)

    @property
    def health(self) -> Health:
        """Health(ok, code, reason) of the last step (Health(True, 0, 'ok') after reset)."""
        return _HEALTH[self._stepper.code]

    @property
    def first_fault(self):
        """(t, Health) of the first unhealthy step since reset, or None."""
        s = self._stepper
        return None if s.fault_code < 0 else (s.fault_t, _HEALTH[s.fault_code])

    @property
    def t(self):
        """t of the last step (None after reset)."""
        return self._stepper.t

    @property
    def steps(self) -> int:
        """Steps since reset."""
        return self._stepper.steps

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
        d["mode"] = self.mode
        d["envelope_ratio"] = float(np.linalg.norm(self._ref[_A_D])) / self._envelope
        d["reference_check"] = self.reference_check
        if self._scaler is not None:
            tau, s, s_target, lag = self._ts_tel
            d.update(tau=tau, s=s, s_target=s_target, lag=lag)
        return d

    # ---- the sampled step ---------------------------------------------------
    def step(self, t, x, ref):
        """One sample at time t: x (13, paper frame), ref (15 = p_d, v_d, a_d, j_d, psi_d,
        psi_d', psi_d''; or a dict of those, the psi_d fields optional, or a tpv_sym.Reference
        evaluated at t).  Returns (thrust [N], torque[3] [N m], a fresh array).  Bad x or ref
        (wrong length, 2-D, not numbers) raise ParameterError.  (Each instance binds
        ``step`` to its binding's step in __init__; this method is the same call.)"""
        return self._stepper.step(t, x, ref)

    def _time_scaled_step(self, t, x, reference):
        sc = self._scaler
        tau, s = t - sc.lag, sc.s
        if isinstance(reference, (np.ndarray, list, tuple, dict)) or not (hasattr(reference, "function")
                                                                          or callable(reference)):
            raise ParameterError("ref", "Controller(time_scaling=...) needs the reference as a function of time "
                                 "(a tpv_sym.Reference or a callable tau -> ref[15]), got "
                                 f"{type(reference).__name__}")
        ref_tau = _as_vector(tau, reference if hasattr(reference, "function") else reference(tau), 1)
        F = self._tel[_F]
        F_ratio = float(np.max(np.abs(F))) / self.params.Um if np.all(np.isfinite(F)) else 0.0
        ref = sc.step(ref_tau, F_ratio)
        self._ts_tel = (tau, s, sc.s_target, t - tau)
        return self._law_step(t, x, ref)

    def _recovering_step(self, t, x, ref):
        self._supervisor.before()
        self._stepper.step(t, x, ref)
        return self._supervisor.after(self._stepper.code)
