"""The acceleration envelope of a parameter set, and the pre-flight check of a reference against it.

Theorem 1 is proven for a reference whose acceleration stays within the envelope
Um - um1 (Assumption 2: sup||v_d'|| <= Um - um1; um1 is kept for the disturbance b(t)).
Beyond it F (9) reaches its box, the law can no longer follow, and the error grows
(without ``Controller(recovery=True)`` the law stops at the first saturated step).

``check_reference(params, reference, t_final)`` samples the reference before a flight
and, when it leaves the envelope, warns with one line: which reference, how far over,
and what to do (fly it slower, ``Controller(time_scaling=True)``; or widen the box,
``Params.for_vehicle(..., um_cap=...)``).  It also compares the jerk with a jerk scale,
``k3 um1``: the F loop (29)-(30) follows the reference's acceleration at about k3, so a
jerk j makes F lag it by about j / k3, and beyond um1 that lag takes the margin Assumption
2 leaves for b(t) (a rule of thumb, not a condition of Theorem 1).

A reference is any of: a ``tpv_sym.Reference``; a callable t -> ref[15] (layout.REF); an
object with ``update(t)`` returning RotorPy's flat outputs (x_ddot, x_dddot), as RotorPy's
trajectories and tpv_sym.integrations.crazyflow's Hover and Circle.  Norms do not depend on
the frame, so a reference in any frame may be checked.
"""
from __future__ import annotations

import math
import warnings

import numpy as np

from ..errors import ParameterError
from ..layout import REF

__all__ = ["envelope", "jerk_scale", "reference_samples", "check_reference", "CHECK_RATE", "MAX_SAMPLES"]

CHECK_RATE = 200.0      # Hz, the sampling of the reference by check_reference
MAX_SAMPLES = 10 ** 7   # samples check_reference takes at most (t_final x rate)


def envelope(params) -> float:
    """Um - um1 (Assumption 2): the largest reference acceleration the law is derived for
    (``max_reference_acceleration`` of Params.for_vehicle's derivation)."""
    D = getattr(params, "derivation", None) or {}
    return float(D["max_reference_acceleration"][0]) if "max_reference_acceleration" in D else params.Um - params.um1


def jerk_scale(params) -> float:
    """k3 um1 [m/s^3]: the jerk at which F lags the reference's acceleration by um1 (module docstring)."""
    return float(params.k3 * params.um1)


def reference_samples(reference, ts) -> tuple[np.ndarray, np.ndarray]:
    """(acceleration[n, 3], jerk[n, 3]) of ``reference`` at the times ``ts`` (module docstring)."""
    a, j = REF.slice("a_d"), REF.slice("j_d")
    if hasattr(reference, "function"):                 # a tpv_sym.Reference: one call for all samples
        out = np.asarray(reference.function.map(len(ts))(np.asarray(ts, float).reshape(1, -1)), float).T
        return out[:, a], out[:, j]
    if hasattr(reference, "update"):                   # RotorPy's flat outputs
        try:
            rows = [reference.update(float(t)) for t in ts]
            return (np.array([np.asarray(r["x_ddot"], float).reshape(3) for r in rows]),
                    np.array([np.asarray(r.get("x_dddot", np.zeros(3)), float).reshape(3) for r in rows]))
        except (KeyError, TypeError, ValueError, AttributeError) as e:
            raise ParameterError("reference", "update(t) must return RotorPy's flat outputs, a dict with x_ddot "
                                 f"(3 numbers) and optionally x_dddot: {type(e).__name__} {e}") from None
    if callable(reference):
        try:
            out = np.array([np.asarray(reference(float(t)), float).reshape(-1) for t in ts])
        except (TypeError, ValueError) as e:
            raise ParameterError("reference", f"a callable reference must return {REF.size} numbers (layout.REF): "
                                 f"{' '.join(str(e).split())}") from None
        if out.ndim != 2 or out.shape[1:] != (REF.size,):
            raise ParameterError("reference", f"a callable reference must return {REF.size} numbers (layout.REF), "
                                 f"got {out.shape[1:]}")
        return out[:, a], out[:, j]
    raise ParameterError("reference", "must be a tpv_sym.Reference, a callable t -> ref[15] or an object with "
                         f"update(t) (RotorPy's flat outputs), got {type(reference).__name__}")


UM_CAP_MAX = 0.9     # the largest um_cap suggested: Theorem 1 needs Um < g, and F_z <= Um leaves 0.1 g of thrust


def _um_cap_hint(params, a_max) -> str:
    """The um_cap of Params.for_vehicle that would give an envelope of a_max, when the box of these
    parameters is set by the cap (Um a round fraction of g, as um_cap g is) rather than by the
    thrust (then a wider cap changes nothing), and at most UM_CAP_MAX."""
    D = getattr(params, "derivation", None) or {}
    cap = params.Um / params.g
    if "Um" not in D or not math.isclose(cap, round(cap, 3), rel_tol=0, abs_tol=1e-12) or cap >= UM_CAP_MAX:
        return ""
    need = (a_max + params.um1) / params.g
    if need <= UM_CAP_MAX:
        return (f", or widen the box with Params.for_vehicle(..., um_cap={math.ceil(need * 100) / 100:.2f}) "
                "where the thrust allows")
    return (f", or widen the box with Params.for_vehicle(..., um_cap={UM_CAP_MAX:g}) where the thrust allows "
            f"(envelope {UM_CAP_MAX * params.g - params.um1:.3g} m/s^2)")


def check_reference(params, reference, t_final: float, *, name: str = "the reference", rate: float = CHECK_RATE,
                    time_scaling: bool = False, warn: bool = True, stacklevel: int = 2) -> dict:
    """Sample ``reference`` on [0, t_final] at ``rate`` Hz and compare it with the envelope of
    ``params``.  Returns {"name", "max_acceleration", "t_max_acceleration", "envelope",
    "acceleration_ratio", "max_jerk", "jerk_scale", "jerk_ratio", "beyond_envelope",
    "time_scale", "message"}: ``time_scale`` is the s = tau' at which the reference's
    acceleration fits the envelope (a(tau) s^2), 1 inside it.  When the reference is beyond
    the envelope (or its jerk beyond jerk_scale) and ``warn``, one RuntimeWarning line says
    which reference, how much over, and what to do; ``time_scaling=True`` says it will be
    flown time-scaled instead.  A reference that is not finite at a sample (NaN or inf in its
    acceleration or jerk), a bad ``rate`` or more than MAX_SAMPLES samples raise ParameterError."""
    if isinstance(t_final, bool) or not isinstance(t_final, (int, float)) or not math.isfinite(t_final) or t_final < 0:
        raise ParameterError("t_final", f"must be a finite number of seconds >= 0, got {t_final!r}")
    if isinstance(rate, bool) or not isinstance(rate, (int, float)) or not math.isfinite(rate) or rate <= 0:
        raise ParameterError("rate", f"must be a finite number of Hz > 0, got {rate!r}")
    n = int(t_final * rate) + 1
    if n > MAX_SAMPLES:
        raise ParameterError("t_final", f"t_final x rate = {t_final:g} s x {rate:g} Hz asks for {n:.3g} samples, "
                             f"more than {MAX_SAMPLES:.0e}: check a shorter horizon or at a lower rate")
    ts = np.linspace(0.0, float(t_final), max(2, n))
    acc, jerk = reference_samples(reference, ts)
    bad = ~(np.all(np.isfinite(acc), axis=1) & np.all(np.isfinite(jerk), axis=1))
    if bad.any():
        k = int(np.argmax(bad))
        raise ParameterError("reference", f"{name} is not finite at t = {ts[k]:.6g} s (its acceleration or jerk "
                             f"holds NaN or inf; {int(bad.sum())} of {len(ts)} samples)")
    with np.errstate(over="ignore"):
        na, nj = np.linalg.norm(acc, axis=1), np.linalg.norm(jerk, axis=1)
    i = int(np.argmax(na))
    env, js = envelope(params), jerk_scale(params)
    a_max, j_max = float(na[i]), float(np.max(nj))
    beyond = a_max > env
    jerky = j_max > js
    out = {"name": name, "max_acceleration": a_max, "t_max_acceleration": float(ts[i]), "envelope": env,
           "acceleration_ratio": a_max / env, "max_jerk": j_max, "jerk_scale": js, "jerk_ratio": j_max / js,
           "beyond_envelope": bool(beyond), "time_scale": min(1.0, math.sqrt(env / a_max)) if a_max > 0 else 1.0,
           "message": ""}
    if beyond:
        msg = (f"tpv_sym: {name} accelerates up to {a_max:.3g} m/s^2 (t = {ts[i]:.3g} s), beyond the envelope "
               f"Um - um1 = {env:.3g} m/s^2 of these parameters by {a_max / env:.2f} times (Assumption 2): F will "
               "saturate and the error grow; ")
        if time_scaling:
            msg += f"it is flown time-scaled (tau' down to about {out['time_scale']:.3g}, the path kept, the schedule not)"
        else:
            msg += (f"fly it about {math.sqrt(a_max / env):.3g} times slower, e.g. Controller(time_scaling=True)"
                    + _um_cap_hint(params, a_max))
        out["message"] = msg
    elif jerky:
        out["message"] = (f"tpv_sym: {name} has a jerk up to {j_max:.3g} m/s^3, {j_max / js:.2f} times k3 um1 = "
                          f"{js:.3g} m/s^3: F lags its acceleration by more than the margin um1; fly it slower "
                          "(flown s times slower, the jerk is s^3 times smaller)")
    if out["message"] and warn:
        warnings.warn(out["message"], RuntimeWarning, stacklevel=stacklevel + 1)
    return out
