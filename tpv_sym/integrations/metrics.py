"""Flight metrics of a flight in RotorPy's result layout (time, state, control, flat, exit), which
every adapter here returns (rotorpy.fly, crazyflow.fly): position, path and yaw errors, rotor
commands at a limit, command rate, and tpv_sym's health, modes and estimates."""
from __future__ import annotations

import numpy as np

from ..flight.controller import HEALTH_NAMES
from ..flight.supervisor import MODES

__all__ = ["MODE_CODES", "command_rate", "path_distance", "flight_metrics"]

MODE_CODES = {m: i for i, m in enumerate(MODES)}       # the supervisor's mode names -> the tpv_mode column


def command_rate(t, speeds, statistic=np.median) -> float:
    """Median (or ``statistic``) over samples and rotors of |d speed command / dt| [rad/s^2]: how rough
    the commands are."""
    t, speeds = np.asarray(t, float), np.asarray(speeds, float)
    if len(t) < 2:
        return float("nan")
    return float(statistic(np.abs(np.diff(speeds, axis=0)) / np.diff(t)[:, None]))


def path_distance(points, path, chunk: int = 256) -> np.ndarray:
    """Distance [m] of each of ``points`` (n x 3) to the polyline through ``path`` (m x 3, in order):
    the error from the geometric path, whatever the schedule along it."""
    P, A = np.asarray(points, float), np.asarray(path, float)
    if len(A) == 1:
        return np.linalg.norm(P - A[0], axis=1)
    a, d = A[:-1], np.diff(A, axis=0)
    dd = np.maximum(np.einsum("ij,ij->i", d, d), 1e-300)
    out = np.empty(len(P))
    for k in range(0, len(P), chunk):
        p = P[k:k + chunk, None, :]
        u = np.clip(np.einsum("nmj,mj->nm", p - a[None], d) / dd, 0.0, 1.0)
        out[k:k + chunk] = np.min(np.linalg.norm(p - (a[None] + u[..., None] * d[None]), axis=2), axis=1)
    return out


def _stay_within(t, e, tol):
    """First time from which e stays below tol to the end (nan if it never does)."""
    above = np.nonzero(e >= tol)[0]
    if above.size == 0:
        return float(t[0])
    return float(t[above[-1] + 1]) if above[-1] + 1 < len(t) else float("nan")


def flight_metrics(result: dict, quad_params: dict, t_transient: float = 5.0, tol: float = 0.05) -> dict:
    """Position error ||x - x_d|| (final, RMS overall and for t >= t_transient), the time from which it
    stays below ``tol``, the yaw error (RMS and max of the wrapped difference between the vehicle's
    ZYX yaw and the flat output's, for t >= t_transient), the fraction of samples with a commanded
    rotor speed at or outside [rotor_speed_min, rotor_speed_max] (RotorPy clips those beyond), the largest
    |F_i|/Um and the worst health code (tpv_sym only), and RotorPy's exit status."""
    from scipy.spatial.transform import Rotation

    t = np.asarray(result["time"])
    e = np.linalg.norm(result["state"]["x"] - result["flat"]["x"], axis=1)
    late = t >= t_transient
    yaw = Rotation.from_quat(result["state"]["q"]).as_euler("ZYX")[:, 0]
    dyaw = np.abs(np.angle(np.exp(1j * (yaw - np.asarray(result["flat"]["yaw"], float)))))
    c = result["control"]
    speeds = np.asarray(c["cmd_motor_speeds"])
    # at a limit counts too: tpv_sym's commands are clipped to the limits before RotorPy sees them
    # (the allocation, the rotor-lag compensation), SE3's are clipped by RotorPy
    w_lo, w_hi = quad_params["rotor_speed_min"], quad_params["rotor_speed_max"]
    sat = np.any((speeds >= w_hi - 1e-9 * abs(w_hi)) | (speeds <= w_lo + 1e-9 * abs(w_hi)), axis=1)
    if "tpv_alloc_reduced" in c:            # prioritized allocation: commands it had to reduce
        sat = sat | np.asarray(c["tpv_alloc_reduced"], bool)
    finite = bool(np.all(np.isfinite(result["state"]["x"])))
    out = {
        "exit": getattr(result["exit"], "name", str(result["exit"])),
        "t_end": float(t[-1]),
        "final_error": float(e[-1]),
        "rms_error": float(np.sqrt(np.mean(e ** 2))),
        "rms_error_late": float(np.sqrt(np.mean(e[late] ** 2))) if late.any() else float("nan"),
        "max_error_late": float(np.max(e[late])) if late.any() else float("nan"),
        "t_within_5cm" if tol == 0.05 else "t_within": _stay_within(t, e, tol),
        "yaw_rms_late": float(np.sqrt(np.mean(dyaw[late] ** 2))) if late.any() else float("nan"),
        "yaw_max_late": float(np.max(dyaw[late])) if late.any() else float("nan"),
        "rotor_saturation": float(np.mean(sat)),
        "fly_away": (not finite) or float(np.max(e)) > 5.0,
    }
    # the error from the geometric path (the trajectory's points over the flight), and with time
    # scaling the error from the re-timed reference p(tau) and the lag t - tau
    path = path_distance(result["state"]["x"], result["flat"]["x"]) if finite else np.full(len(t), np.inf)
    out["path_error_late"] = float(np.sqrt(np.mean(path[late] ** 2))) if late.any() else float("nan")
    out["path_error_max_late"] = float(np.max(path[late])) if late.any() else float("nan")
    if "flat_tau" in result:
        e_tau = np.linalg.norm(result["state"]["x"] - result["flat_tau"]["x"], axis=1)
        out["scaled_error_late"] = float(np.sqrt(np.mean(e_tau[late] ** 2))) if late.any() else float("nan")
    else:
        out["scaled_error_late"] = out["rms_error_late"]
    lag = np.asarray(c.get("tpv_lag", np.zeros(len(t))), float)
    out["lag_end"], out["lag_max"] = float(lag[-1]), float(np.max(lag))
    out["command_rate"] = command_rate(t, speeds)
    out["command_rate_mean"] = command_rate(t, speeds, np.mean)
    if "tpv_health" in c:
        out["max_F_over_Um"] = float(np.max(c["tpv_F_over_Um"]))
        h = np.asarray(c["tpv_health"]).astype(int)
        if "tpv_mode" in c:
            mode = np.asarray(c["tpv_mode"]).astype(int)
            for i, name in enumerate(MODES[1:], 1):
                out[f"{name}_fraction"] = float(np.mean(mode == i))
            out["law_at_end"] = bool(mode[-1] == 0)
        est = np.asarray(c["tpv_estimates"], float)
        out["estimates_max"] = float(np.max(np.abs(est))) if np.all(np.isfinite(est)) else float("inf")
        out["kappa_min"] = float(np.min(est[:, :2]))
        out["health"] = "ok" if not h.any() else f"{HEALTH_NAMES[int(h[np.argmax(h > 0)])]} at t = {t[np.argmax(h > 0)]:.2f} s"
    return out
