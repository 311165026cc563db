"""Closed-loop simulation: ``simulate()``, the result object, and the three backends' runs.

``simulate()`` validates its inputs once and hands a Job to a backend of the registry
(backends.py): "native" (the SUNDIALS CVODES driver of native.py), "casadi" (below:
CasADi's CVODES interface, BDF with Newton on the exact Jacobian of the SX expressions)
or "sampled" (the sampled-data driver of sampled.py).  Every backend keeps the states
z = [x, xc] computed before a failure and says why it stopped (the diagnosis below is
shared); the two CVODES backends integrate in chunks, restarting at each.  The result holds
named arrays; plotting and file output live in tpv_sym/plots.py and tpv_sym/files.py.
"""
from __future__ import annotations

import math
import re
import time
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from ..model import disturbances as dist_mod
from .. import interrupt
from ..checks import finite
from .. import progress as progress_mod
from ..build.compiled import compiled_dae, compiler_available, warn
from ..model import reference as ref_mod
from ..params.assumptions import check_assumption2
from ..model.closed_loop import SIGNALS, closed_loop_expressions, signals_function
from ..layout import LOOP_PAR, NLOOP_PAR, NX, NXC, X, XC
from ..errors import NativeUnavailable, ParameterError
from ..failures import by_code, failure, reason_code
from ..params.core import Params
from ..scenario import (DEFAULT_SEED, OMEGA0, P0_BOX, QUAT_TOL, V0_BOX, check_state,  # noqa: F401
                        initial_state, random_unit_quaternion)
from . import backends
from . import native as native_mod
from .backends import Job, Outcome
from .native import CV_FLAGS, DOMAIN_CODES
from .sampled import HEALTH_REASONS, check_rate, simulate_sampled
from .settings import MAX_NUM_STEPS_LIMIT, Settings, positive  # noqa: F401 (MAX_NUM_STEPS_LIMIT)

__all__ = ["DEFAULT_SEED", "initial_state", "check_state", "random_unit_quaternion", "CONVERGENCE_RADIUS",
           "MAX_ROWS", "BYTES_PER_ROW", "MAX_NUM_STEPS_LIMIT", "check_horizon", "SimulationResult",
           "convergence_time", "simulate", "DRAG_WITHOUT_PLANT_DRAG"]

CONVERGENCE_RADIUS = 0.05  # m: "converged" means ||p_tilde|| stays below 5 cm
# Limits checked before any computation (tpv_sym/cli/README.md, "Reliability").  Measured
# (tpv-sym 2026-12, x86-64): a run holds ~3.5 KB of memory per output row at its peak
# and trajectory.csv takes ~930 bytes per row.
MAX_ROWS = 2_000_000         # output rows t_final/dt + 1: ~7 GB of memory, ~1.9 GB of CSV
BYTES_PER_ROW = 4096         # memory estimate per output row (measured ~3.5 KB, rounded up)
# The drag extension assumes a plant b = -D_ned v + b_v; the simulated plant (1a) has only b(t)
DRAG_WITHOUT_PLANT_DRAG = ("drag_ned_xy = {:g}, drag_ned_z = {:g} 1/s: the simulated plant (1a) has no linear drag "
                           "(its b is the disturbance b(t)), so the drag extension's feedforward D_ned v_d acts on it "
                           "as an unmodelled push; the extension is for a vehicle with that drag (RotorPy's "
                           "vehicle_params)")


def _available_memory() -> int | None:
    try:
        with open("/proc/meminfo") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    return None


def check_horizon(t_final: float, dt: float) -> int:
    """The number of output steps t_final/dt, after checking that dt divides t_final
    and that the rows fit the limits (MAX_ROWS, and memory: BYTES_PER_ROW per row within
    80% of the available memory).  Raises ParameterError before anything is computed."""
    t_final, dt = positive("t_final", t_final), positive("dt", dt)
    if dt > t_final:
        raise ParameterError("dt", f"output step {dt} exceeds t_final {t_final}")
    ratio = t_final / dt
    if ratio + 1 > MAX_ROWS:
        raise ParameterError("dt", f"t_final / dt = {ratio:.4g} output rows exceed the limit of {MAX_ROWS} "
                             f"(~{MAX_ROWS * BYTES_PER_ROW / 1e9:.0f} GB of memory); use a larger dt or a "
                             f"shorter t_final")
    n = int(round(ratio))
    if abs(n * dt - t_final) > 1e-9 * t_final:
        raise ParameterError("dt", f"must divide t_final: t_final / dt = {ratio:.12g} is not an integer "
                             f"(the run would end at {n * dt:.12g} s instead of {t_final:.12g} s)")
    avail = _available_memory()
    if avail is not None and (n + 1) * BYTES_PER_ROW > 0.8 * avail:
        raise ParameterError("dt", f"{n + 1} output rows need ~{(n + 1) * BYTES_PER_ROW / 1e9:.1f} GB, more "
                             f"than 80% of the {avail / 1e9:.1f} GB of memory available; use a larger dt "
                             f"or a shorter t_final")
    return n


@dataclass
class SimulationResult:
    """One closed-loop run.  Arrays have one row per output time.

    status: "converged" (||p_tilde|| stays below 5 cm from t_conv on),
            "not_converged" (horizon reached without that), or
            "failed" (integration stopped early; ``reason`` says why, and the
            arrays hold everything up to the last good output time), or
            "interrupted" (SIGINT/SIGTERM: never returned; simulate() re-raises the
            KeyboardInterrupt with this partial result as its ``.result``).
    reason_code: "" or a name of the failure table (tpv_sym.failures): "F_saturation",
            "kappa1_zero", "kappa2_zero", "theta_hat_zero", "step_size", "too_much_work",
            "non_finite" (also equal to its old spelling "nan", for one release), "cvodes",
            "not_converged", "interrupted".
    """

    t: np.ndarray
    x: np.ndarray
    xc: np.ndarray
    ref: np.ndarray
    signals: dict
    status: str
    reason: str
    reason_code: str
    params: Params
    x0: np.ndarray
    seed: int | None
    t_final: float
    settings: dict = field(default_factory=dict)
    stats: dict = field(default_factory=dict)

    def __repr__(self) -> str:               # concise: print(result) must not dump the arrays
        n = self.t.size
        span = f"t = 0..{self.t[-1]:.4g} s ({n} samples)" if n else "no samples"
        parts = [f"status={self.status!r}"]
        if self.reason_code:
            parts.append(f"reason_code={self.reason_code!r}")
        parts.append(span)
        parts.append(f"seed={self.seed}" if self.seed is not None else "x0 given")
        if self.status == "converged":
            parts.append(f"t_conv={self.t_conv:.4g} s")
        if n:
            parts.append(f"final ||p~||={self.p_tilde_norm[-1]:.3g} m")
        if "n_steps" in self.stats:
            parts.append(f"{self.stats['n_steps']} CVODES steps")
        return "SimulationResult(" + ", ".join(parts) + ")"

    def __getattr__(self, name):            # result.F, result.T, result.Gamma, ...
        sig = self.__dict__.get("signals", {})
        if name in sig:
            return sig[name]
        raise AttributeError(name)

    @property
    def success(self) -> bool:
        return self.status != "failed"

    @property
    def p_tilde_norm(self) -> np.ndarray:
        return np.linalg.norm(self.signals["p_tilde"], axis=1)

    @property
    def attitude_error_norm(self) -> np.ndarray:
        """||q_tilde||, the vector part of Q_tilde = Q_d^-1 (.) Q (Fig. 6)."""
        return np.linalg.norm(self.signals["Q_tilde"][:, :3], axis=1)

    def state(self, name):
        """A field of x or xc by its layout name, e.g. result.state('kappa1')."""
        for lay, arr in ((X, self.x), (XC, self.xc)):
            if name in dict(lay.fields):
                return arr[:, lay.slice(name)].squeeze()
        raise KeyError(name)

    @property
    def t_conv(self) -> float | None:
        """Time after which ||p_tilde|| stays below 5 cm (None if it never does)."""
        return convergence_time(self.t, self.p_tilde_norm)

    def summary(self) -> dict:
        th = self.signals["theta_hat"]
        return {
            "status": self.status, "reason_code": self.reason_code, "reason": self.reason,
            "t_end": float(self.t[-1]) if self.t.size else 0.0,
            "t_conv": self.t_conv,
            "final_p_tilde_norm": float(self.p_tilde_norm[-1]) if self.t.size else math.nan,
            "min_kappa1": float(np.min(self.state("kappa1"))),
            "min_kappa2": float(np.min(self.state("kappa2"))),
            "final_theta_hat": float(th[-1]) if self.t.size else math.nan,
            **{k: self.stats[k] for k in ("wall_s", "n_steps", "n_rhs", "n_jac") if k in self.stats},
        }


def convergence_time(t, err, radius=CONVERGENCE_RADIUS):
    above = np.nonzero(err >= radius)[0]
    if above.size == 0:
        return float(t[0]) if t.size else None
    if above[-1] + 1 >= t.size:
        return None
    return float(t[above[-1] + 1])


class _Integrators:
    """CVODES integrators of the closed loop over a fixed local grid, built once per length.

    The time of the ODE is t = t_offset + tau, with t_offset a parameter, so one
    integrator serves every chunk of the same length; the disturbance gain is a
    parameter too, so a batch study that scales b and d reuses one compiled library.
    """

    def __init__(self, reference, disturbance, dt, opts, compiled=False):
        tau = ca.SX.sym("tau")
        z = ca.SX.sym("z", NX + NXC)
        t_off = ca.SX.sym("t_off")
        p = ca.SX.sym("p", NLOOP_PAR)          # layout.LOOP_PAR, after the chunk's time offset
        blk = LOOP_PAR.split(p)
        x_dot, xc_dot = closed_loop_expressions(t_off + tau, z[:NX], z[NX:], blk["par"], blk["plant_par"],
                                                reference, disturbance, blk["dist_scale"])
        self.dae = {"t": tau, "x": z, "p": ca.vertcat(t_off, p), "ode": ca.vertcat(x_dot, xc_dot)}
        self.dt, self.opts, self.cache = dt, opts, {}
        self.oracle, self.build = self.dae, {"source": "sx", "build_s": 0.0}
        if compiled:
            self.oracle, self.build = compiled_dae(self.dae)

    def get(self, n, max_num_steps):
        key = (n, max_num_steps)
        if key not in self.cache:
            grid = self.dt * np.arange(1, n + 1)
            opts = {**self.opts, "max_num_steps": max_num_steps}
            self.cache[key] = ca.integrator(f"tpv_cvodes_{n}", "cvodes", self.oracle, 0.0, grid, opts)
        return self.cache[key]


# Integrators of recent (reference, disturbance, settings), so that repeated runs in one
# process (batch workers, examples) do not rebuild them.  The key holds the objects alive.
_INTEGRATOR_CACHE: dict = {}


def _integrators(reference, disturbance, dt, opts, compiled) -> _Integrators:
    key = (reference, disturbance, dt, tuple(sorted(opts.items())), compiled)
    if key not in _INTEGRATOR_CACHE:
        if len(_INTEGRATOR_CACHE) >= 8:
            _INTEGRATOR_CACHE.pop(next(iter(_INTEGRATOR_CACHE)))
        _INTEGRATOR_CACHE[key] = _Integrators(reference, disturbance, dt, opts, compiled)
        _INTEGRATOR_CACHE[key].fresh = True
    else:
        _INTEGRATOR_CACHE[key].fresh = False
    return _INTEGRATOR_CACHE[key]


_CVODES_HINTS = {
    "CV_TOO_MUCH_WORK": ("too_much_work", "CVODES took max_num_steps steps (its step limit) without reaching the "
                                          "next output time"),
    "CV_CONV_FAILURE": ("step_size", "CVODES Newton iteration failed repeatedly (step size collapsed)"),
    "CV_ERR_FAILURE": ("step_size", "CVODES error test failed repeatedly (step size collapsed)"),
    "CV_RHSFUNC_FAIL": ("non_finite", "the closed-loop right-hand side returned non-finite values"),
    "CV_FIRST_RHSFUNC_ERR": ("non_finite", "the closed-loop right-hand side returned non-finite values"),
    "CV_REPTD_RHSFUNC_ERR": ("non_finite", "the closed-loop right-hand side returned non-finite values"),
}


def _time_to_saturation(z, t, reference, params) -> float:
    """How soon F = f(u) reaches its box |F_i| = Um if F' = w (9)-(10) holds on; inf if never.

    F' = w is finite, but u' = cosh^2(u/Um) w (10) is not once F_i = +-Um: when w pushes
    F outward, u escapes to infinity in finite time, which is what CVODES then reports."""
    x, xc = z[:NX], z[NX:]
    vals = signals_function()(x, xc, reference.function(t), params.controller_vector())
    sig = dict(zip(SIGNALS, vals))
    F, w = np.asarray(sig["F"]).ravel(), np.asarray(sig["w"]).ravel()
    outward = F * w > 0
    if not np.any(outward):
        return math.inf
    return float(np.min((params.Um - np.abs(F[outward])) / np.abs(w[outward])))


def _cvodes_failure(err, z, t, dt, reference, params, budget) -> tuple[str, str]:
    """(reason_code, reason) for a CVODES failure after the last good state z at time t;
    ``budget`` is the step limit of the call that failed (max_num_steps for a chunk, the
    smaller per-output-step budget when a failed chunk is redone step by step)."""
    msg = str(err)
    flags = re.findall(r"CV_[A-Z_]+", msg)
    return _failure_reason(flags, msg.splitlines()[-1][:200], _time_to_saturation(z, t, reference, params),
                           z, dt, params, budget)


def _failure_reason(flags, message, t_sat, z, dt, params, budget) -> tuple[str, str]:
    """(reason_code, reason) from the CVODES flags of a failure, and t_sat, the time F = f(u)
    needs to reach its box from the last good state z (shared by the CasADi and native paths)."""
    code, text = "cvodes", f"CVODES failed: {flags[0] if flags else message}"
    for fl in flags:
        if fl in _CVODES_HINTS:
            code, text = _CVODES_HINTS[fl]
            text = f"{text.replace('max_num_steps', str(budget))} ({fl})"
            break
    if t_sat <= 2 * dt:
        ratio = float(np.max(np.abs(np.tanh(z[NX:][XC.slice("u")] / params.Um))))
        code = "F_saturation"
        text = (f"F reached its saturation bound (max |F_i|/Um = {ratio:.6f} and F' = w pushing outward "
                f"would reach Um within {t_sat:.2g} s), so u of (10) escapes to infinity; {text}")
    return code, text


# the domain of Theorem 1, in the order _diagnose tests it
_DOMAIN_EXITS = tuple(failure(n) for n in ("non_finite", "kappa1_zero", "kappa2_zero", "theta_hat_zero"))


def _diagnose(zs: np.ndarray, theta0) -> tuple[int, str, str] | None:
    """(index, reason_code, reason) of the first of the states zs (one per row) that has
    left the theorem's domain, or None."""
    xc = zs[:, NX:]
    bad = np.c_[~np.all(np.isfinite(zs), axis=1), xc[:, XC.index("kappa1")] <= 0,
                xc[:, XC.index("kappa2")] <= 0, theta0 + xc[:, XC.index("theta_bar_hat")] <= 0]
    rows = np.nonzero(bad.any(axis=1))[0]
    if rows.size == 0:
        return None
    i = int(rows[0])
    f = _DOMAIN_EXITS[int(np.argmax(bad[i]))]
    return i, f.name, f.message


def simulate(params: Params | None = None, *, seed: int | None = DEFAULT_SEED, x0=None,
             t_final: float = 100.0, dt: float = 0.01, reference=None, disturbance=None,
             rtol: float = 1e-8, atol: float = 1e-8, chunk: float = 0.25,
             max_num_steps: int = 20000, compiled: bool | None = None,
             dist_scale: float = 1.0, progress: bool = False, native: bool | None = None,
             sample_rate: float | None = None, substeps: int = 1, integrator: str | None = None,
             settings: Settings | None = None) -> SimulationResult:
    """Simulate the closed loop (1), (9)-(47), (63)-(64) with CVODES.

    params      Params (default: Section 5).  Validated, with Assumption 2 checked
                on [0, max(t_final, 1000 s)] for the given reference and disturbance.
    seed / x0   x(0) is ``initial_state(seed)`` unless ``x0`` (13 numbers) is given.
    t_final     horizon [s] (> 0); ``dt`` the output step [s].
    reference   reference.Reference (default: the Section 5 helix).
    disturbance disturbances.Disturbance (default: Section 5); ``dist_scale`` multiplies it.
    max_num_steps  CVODES step budget of one chunk.
    rtol, atol  CVODES tolerances; ``chunk`` the length [s] integrated per call (CVODES
                restarts at each chunk; of 0.05 to 5 s, 0.25 s gave the fewest steps on
                Section 5, 58k against 71k for 1 s and 89k for one call, because the
                restarts reset the step-size controller after the chattering of the
                boundary layers).
    compiled    integrate a gcc-compiled right-hand side and Jacobian (compiled.py, cached
                across processes); None: whenever a C compiler is available.  Same
                expressions, same trajectory within the tolerances; False uses CasADi's
                SX virtual machine.
    progress    show progress (simulated seconds, ETA) on stderr (progress.py): per chunk, or
                for the one C call of the native and sampled drivers every 0.5 s from the
                row count the driver keeps up to date.
    native      drive SUNDIALS CVODES from compiled C over the whole horizon (native.py: the
                same expressions, chunk restarts, diagnosis and signals in one call, the
                same result); None: whenever it can be built (gcc and SUNDIALS present,
                TPV_SYM_NATIVE not 0) and ``compiled`` is not False, else the CasADi path.
                True insists (native.NativeUnavailable if it cannot be built).
    sample_rate sampled-data mode (sim/sampled.py): the generated C controller at this rate
                [Hz] with a zero-order hold, the plant by RK4 with ``substeps`` steps per
                sample; dt must be a whole number of samples.  The same result object; the
                only mode that runs nu_eps = 0.  rtol, atol, chunk, max_num_steps, compiled
                and native do not apply.
    integrator  a backend by name (sim.backends.BACKENDS: "casadi", "native", "sampled");
                None: the choice above.
    settings    a sim.settings.Settings holding all of dt, rtol, atol, chunk, max_num_steps,
                compiled, integrator, sample_rate and substeps; when given, those keywords
                are not read (replay passes the recorded settings this way).
    """
    if settings is None:
        if integrator is None and native is not None and sample_rate is None:
            integrator = "native" if native else "casadi"
        settings = Settings(integrator=integrator, dt=dt, rtol=rtol, atol=atol, chunk=chunk,
                            max_num_steps=max_num_steps, compiled=compiled, sample_rate=sample_rate,
                            substeps=substeps)
    scenario = "section5" if reference is None and disturbance is None else "custom"
    params = (params or Params()).validate()
    reference = reference or ref_mod.helix()
    disturbance = disturbance or dist_mod.section5()
    dist_scale = finite("dist_scale", dist_scale, ge=0)
    positive("rtol", settings.rtol), positive("atol", settings.atol), positive("chunk", settings.chunk)
    n_total = check_horizon(t_final, settings.dt)   # limits first: nothing below runs for a bad horizon
    if settings.sample_rate is not None:
        check_rate(settings.sample_rate, settings.dt, t_final, settings.substeps)
    settings = settings.checked()
    t_final = float(t_final)
    name = _choose(settings)
    # Assumption 2 bounds b and v_d' for all t > 0: sampled on a 10 ms grid over [0, 1000 s]
    # and, for a longer horizon, 1e5 evenly spaced samples, so its cost does not grow with the
    # horizon (tpv_sym.params.assumptions).
    check_assumption2(params, reference, disturbance, t_final, dist_scale)
    if params.drag_ned_xy or params.drag_ned_z:
        warn(DRAG_WITHOUT_PLANT_DRAG.format(params.drag_ned_xy, params.drag_ned_z))
    if x0 is None:
        x0 = initial_state(seed)
    else:
        x0, seed = check_state(x0), None
    job = Job(params, reference, disturbance, x0, t_final, n_total, dist_scale, settings, progress,
              insist=settings.integrator is not None)
    try:
        out = backends.get(name).run(job)
    except NativeUnavailable as e:
        if job.insist:
            raise
        if not native_mod.switched_off():      # the one line the fallback promises (once per reason)
            warn(f"the native CVODES driver is unavailable ({e}); simulating with CasADi's CVODES "
                 "interface instead (slower)")
        name, out = "casadi", backends.get("casadi").run(job)
    t = settings.dt * np.arange(out.Z.shape[0])
    record = {"dt": settings.dt, "rtol": settings.rtol, "atol": settings.atol, "chunk": settings.chunk,
              "max_num_steps": settings.max_num_steps, "dist_scale": dist_scale, **out.record,
              "scenario": scenario, "integrator": name}
    out.stats["integrator"] = name
    return _result(t, out.Z[:, :NX], out.Z[:, NX:], out.ref, out.signals, out.status, out.code, out.reason,
                   params, x0, seed, t_final, out.stats, record, out.interrupted)


def _choose(settings: Settings) -> str:
    """The backend of these settings (Settings.integrator, or the automatic choice)."""
    if settings.integrator is not None:
        name = backends.get(settings.integrator).name
        if (settings.sample_rate is not None) != (name == "sampled"):
            raise ParameterError("sample_rate", "the sampled backend needs a sample_rate, and only it takes one"
                                 f" (integrator {name!r}, sample_rate {settings.sample_rate!r})")
        return name
    if settings.sample_rate is not None:
        return "sampled"
    return "native" if settings.compiled is not False else "casadi"


def _run_casadi(job: Job) -> Outcome:
    """CasADi's CVODES interface, chunk by chunk (a failed chunk is redone step by step)."""
    st, params, dt = job.settings, job.params, job.settings.dt
    max_num_steps, n_total = st.max_num_steps, job.n_total
    n_chunk = _n_chunk(st.chunk, dt, n_total)
    # lapacklu: dense LU for the (NX + NXC)-square Newton matrix, ~10% faster here than the default QR
    opts = {"abstol": st.atol, "reltol": st.rtol, "linear_solver": "lapacklu",
            "disable_internal_warnings": True, "show_eval_warnings": False}
    compiled = compiler_available() if st.compiled is None else st.compiled
    integ = _integrators(job.reference, job.disturbance, dt, opts, bool(compiled))
    step_budget = _step_budget(max_num_steps, dt)
    p_fixed = params.loop_vector(job.dist_scale)
    z = np.concatenate([job.x0, params.xc0()])
    Z = [z]
    status, code, reason = None, "", ""
    stats = {"n_steps": 0, "n_rhs": 0, "n_jac": 0}
    wall0 = time.perf_counter()
    k = 0
    interrupted = None
    bar = progress_mod.bar(float(job.t_final), "simulate", unit="s", quiet=not job.progress)
    with interrupt.guard() as sig:      # a signal raises at a chunk boundary, never inside CasADi
        try:
            while k < n_total:
                sig.check()
                n = min(n_chunk, n_total - k)
                zs, err = _integrate(integ, n, max_num_steps, k * dt, z, p_fixed, stats)
                sig.check()
                budget = max_num_steps
                if err is not None and n > 1:
                    budget = step_budget
                    # Redo the failed chunk one output step at a time to keep every good sample.
                    zs, err = [], None
                    zk = z
                    for j in range(n):
                        one, err = _integrate(integ, 1, step_budget, (k + j) * dt, zk, p_fixed, stats)
                        sig.check()
                        if err is not None:
                            break
                        zk = one[0]
                        zs.append(zk)
                why = _diagnose(np.array(zs), params.theta0) if zs else None
                if why:
                    i, code, text = why
                    Z.extend(zs[:i])
                    status, reason = "failed", f"{text} at t = {len(Z) * dt:.4g} s"
                    break
                Z.extend(zs)
                if err is not None:
                    code, reason = _cvodes_failure(err, Z[-1], (len(Z) - 1) * dt, dt, job.reference, params, budget)
                    status, reason = "failed", f"{reason}; stopped after t = {(len(Z) - 1) * dt:.4g} s"
                    break
                z = Z[-1]
                k += n
                bar.update(n * dt)
        except KeyboardInterrupt as e:  # SIGINT / SIGTERM: keep what is integrated, re-raised below
            interrupted = e
        finally:
            bar.close()
    stats["wall_s"] = time.perf_counter() - wall0
    stats["rhs"] = integ.build["source"] if integ.fresh else "in-process"   # sx | built | cached | in-process
    stats["build_s"] = integ.build["build_s"] if integ.fresh else 0.0

    Z = np.array(Z)
    t = dt * np.arange(Z.shape[0])
    x, xc = Z[:, :NX], Z[:, NX:]
    with interrupt.guard() as post:     # CasADi evaluations and conversions: a signal waits for them
        ref = job.reference.evaluate(t)
        par = params.controller_vector()
        sig_fn = signals_function().map(t.size)
        vals = sig_fn(x.T, xc.T, ref.T, np.tile(par[:, None], (1, t.size)))
        signals = {name: np.asarray(v).T.reshape(t.size, -1) for name, v in zip(SIGNALS, vals)}
    try:
        post.check()
    except KeyboardInterrupt as e:      # the run is whole: kept, marked interrupted
        interrupted = interrupted or e
    signals["T"] = signals["T"].reshape(-1)
    signals["theta_hat"] = signals["theta_hat"].reshape(-1)
    return Outcome(Z, ref, signals, status, code, reason, stats, {"compiled": bool(compiled), "native": False},
                   interrupted)


def _n_chunk(chunk, dt, n_total) -> int:
    """Output steps per chunk, at most the horizon (chunk / dt can exceed any C int: 1e-300 s steps)."""
    per_chunk = chunk / dt
    return n_total if not per_chunk < n_total else max(1, int(round(per_chunk)))


def _step_budget(max_num_steps, dt) -> int:
    """CVODES steps for one output step before a failing run is stopped.  Redoing a failed
    chunk one output step at a time (CasADi path), or before checking whether F is
    saturating (native path), a step of dt that needs more than 2e5 dt CVODES steps (2000
    for 10 ms: 5 us per step, against ~1 ms in the chattering of Section 5) is a step-size
    collapse: stop there instead of spending the whole budget."""
    return int(min(max_num_steps, max(100, 2e5 * dt)))


def _run_native(job: Job) -> Outcome:
    """The native CVODES driver (native.py): one compiled call for the horizon."""
    sim, fresh = native_mod.simulator(job.reference, job.disturbance)
    st, params, dt = job.settings, job.params, job.settings.dt
    wall0 = time.perf_counter()
    # One C call for the horizon: a SIGINT/SIGTERM arriving during it stops the driver at the
    # next output step (interrupt.c_call()); the rows so far are kept as an interrupted run.
    # Progress: a thread reads the driver's row count every 0.5 s (progress.poll).
    with progress_mod.bar(float(job.t_final), "simulate", unit="s", quiet=not job.progress) as bar:
        run = sim.run(params.loop_vector(job.dist_scale), np.concatenate([job.x0, params.xc0()]), job.n_total,
                      dt, _n_chunk(st.chunk, dt, job.n_total), st.rtol, st.atol, st.max_num_steps,
                      _step_budget(st.max_num_steps, dt), params.theta0, params.Um,
                      on_rows=progress_mod.rows_to_bar(bar, dt) if job.progress else None)
    stats = run.stats
    stats["wall_s"] = time.perf_counter() - wall0
    stats["rhs"] = sim.source if fresh else "in-process"
    stats["build_s"] = sim.build_s if fresh else 0.0
    Z, rc = run.Z, run.code
    status, code, reason = None, "", ""
    if rc in DOMAIN_CODES:          # the first state outside the domain is not kept, as in _diagnose
        code, text = DOMAIN_CODES[rc], by_code(rc).message
        status, reason = "failed", f"{text} at t = {Z.shape[0] * dt:.4g} s"
    elif rc < 0:
        flag = CV_FLAGS.get(rc, f"CVODES flag {rc}")
        # the native driver stops a saturating run after step_budget steps, others after max_num_steps
        budget = _step_budget(st.max_num_steps, dt) if run.t_sat <= 2 * dt else st.max_num_steps
        code, reason = _failure_reason([flag], flag, run.t_sat, Z[-1], dt, params, budget)
        status, reason = "failed", f"{reason}; stopped after t = {(Z.shape[0] - 1) * dt:.4g} s"
    ref, signals = sim.signals(run.S)
    return Outcome(Z, ref, signals, status, code, reason, stats, {"compiled": True, "native": True},
                   run.interrupted)


def _run_sampled(job: Job) -> Outcome:
    """The sampled-data run (sampled.py): the generated C controller with a zero-order hold."""
    st, params, dt = job.settings, job.params, job.settings.dt
    with progress_mod.bar(float(job.t_final), "simulate", unit="s", quiet=not job.progress) as bar:
        run = simulate_sampled(params, job.reference, job.disturbance, job.x0, dt, job.t_final, st.sample_rate,
                               st.substeps, job.dist_scale,
                               on_rows=progress_mod.rows_to_bar(bar, dt) if job.progress else None)
    Z, S, offsets = run.Z, run.S, run.offsets
    status, code, reason = None, "", ""
    if run.code:
        why = _diagnose(Z, params.theta0)     # a recorded state already outside the domain is not kept
        if why:
            Z, S = Z[:why[0]], S[:why[0]]
        code, text = HEALTH_REASONS.get(run.code, ("non_finite", f"sampled controller health {run.code}"))
        status, reason = "failed", f"{text} at the sample t = {run.t_fail:.6g} s"
    ref = S[:, offsets["ref"][0]:offsets["ref"][0] + offsets["ref"][1]].copy()
    signals = {name: S[:, o:o + n].copy() for name, (o, n) in offsets.items() if name != "ref"}
    signals["T"] = signals["T"].reshape(-1)
    signals["theta_hat"] = signals["theta_hat"].reshape(-1)
    return Outcome(Z, ref, signals, status, code, reason, run.stats,
                   {"sample_rate": float(st.sample_rate), "substeps": int(st.substeps)}, run.interrupted)


_RHS = {"sx": "CasADi SX virtual machine", "built": "compiled now", "cached": "compiled, from the cache",
        "in-process": "already built in this process"}


def _describe_cvodes(what):
    def describe(st) -> str:
        return (f"CVODES: {st.get('n_steps', 0)} steps, {st.get('n_rhs', 0)} rhs evaluations, wall "
                f"{st.get('wall_s', 0):.2f} s ({what}; right-hand side: {_RHS.get(st.get('rhs'), '?')})")
    return describe


def _describe_sampled(st) -> str:
    return (f"sampled: controller at {st['sample_rate']:g} Hz (zero-order hold), plant RK4 x{st['substeps']}: "
            f"{st['n_samples']} samples, wall {st['wall_s']:.2f} s"
            + (f" (Python fallback: {st['fallback']})" if st.get("fallback") else ""))


backends.register("casadi", _run_casadi, _describe_cvodes("CasADi's CVODES interface"))
backends.register("native", _run_native, _describe_cvodes("native CVODES driver"), native_mod.unavailable_reason)
backends.register("sampled", _run_sampled, _describe_sampled)


def _result(t, x, xc, ref, signals, status, code, reason, params, x0, seed, t_final, stats, settings,
            interrupted=None):
    result = SimulationResult(t=t, x=x, xc=xc, ref=ref, signals=signals, status="failed", reason=reason,
                              reason_code=reason_code(code), params=params, x0=x0, seed=seed, t_final=float(t_final),
                              stats=stats, settings=settings)
    if interrupted is not None:
        # the caller (cli) can write the partial run from the exception: e.result
        result.status, result.reason_code = "interrupted", reason_code("interrupted")
        result.reason = f"{interrupt.name(interrupt.exit_code(interrupted))} after t = {t[-1]:.4g} s"
        interrupted.result = result
        raise interrupted
    if status != "failed":
        if result.t_conv is None:
            result.status, result.reason_code, result.reason = "not_converged", reason_code("not_converged"), (
                f"||p_tilde|| does not stay below {CONVERGENCE_RADIUS} m by t = {t[-1]:.4g} s")
        else:
            result.status, result.reason = "converged", ""
    return result


def _integrate(integ, n, max_num_steps, t_off, z, p_fixed, stats):
    """Integrate n output steps from t_off; return (list of states, error or None)."""
    F = integ.get(n, max_num_steps)
    try:
        out = F(x0=z, p=np.concatenate([[t_off], p_fixed]))
    except RuntimeError as e:
        return [], e
    finally:
        s = F.stats()
        stats["n_steps"] += int(s.get("nsteps", 0))
        stats["n_rhs"] += int(s.get("nfevals", 0))
        stats["n_jac"] += int(s.get("njevals", s.get("nlinsetups", 0)))
    xf = np.asarray(out["xf"])
    return [xf[:, j] for j in range(n)], None
