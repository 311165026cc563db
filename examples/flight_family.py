"""The family of flights: tpv_sym against each simulator's own controller, in two simulators.

    nice python examples/flight_family.py [--out out] [--workers 2] [--sims rotorpy,crazyflow]
                                          [--t-final 10] [--cases hover,circle,...] [--quick]

Needs the rotorpy extra and/or the crazyflow extra.  tpv_sym flies every case as a user would:
parameters from the vehicle file (tpv_sym.integrations.rotorpy.vehicle_params /
tpv_sym.integrations.crazyflow.vehicle_params: Params.for_vehicle, nothing tuned per case; yaw=True
on the heading-ramp case: yaw tracking, yaw-axis gains, shortest rotation), Controller(backend="c",
recovery=True).  The reference controller is
RotorPy's SE3Control (default gains) in RotorPy and crazyflow's stock Mellinger state controller
in crazyflow, in the same simulator on the same case.

Vehicles: every vehicle file the simulators ship: RotorPy's crazyflie, crazyfliebrushless,
hummingbird, px4_sihsim_quadx (200 Hz); crazyflow's cf2x_L250, cf2x_P250, cf2x_T350, cf21B_500
(500 Hz, first-principles dynamics, every flight a take-off from the floor with the rotors at
0 RPM; its fifth file, hb_x500, has no first-principles parameters, so it takes no force/torque
commands).  Cases:
  hover      hover at 1 m (RotorPy: from the offset (0.5, -0.5, 0.3) m, rotors at hover speed)
  rest       RotorPy only: the hover with the rotors at 0 rad/s at t = 0 (crazyflow: every case)
  circle     a horizontal circle at 0.6 of the vehicle's envelope Um - um1 (radius 1 m RotorPy,
             0.5 m crazyflow)
  beyond     the circle at 1.5 times the envelope (F saturates; the degradation)
  wind       the hover in a constant 2 m/s wind along x (crazyflow: through its body drag)
  noise      the hover with measurement noise (RotorPy's motion-capture noise densities; crazyflow:
             1 mm, 1 mm/s, 1 mrad, 1 mrad/s standard deviations), seeds 1 and 2
  heavy      the circle with the simulated vehicle 20 % heavier than the controller's model
             (RotorPy: and 1.5 times the inertia, rotors twice as slow)
  yaw_ramp   the circle with a heading ramp yaw = 0.5 t rad (past +-pi at 6.3 s)
Per case: status (ok; crash: a safety exit or on the floor after the take-off; fly-away: an
error above 5 m or non-finite; unhealthy: tpv_sym's supervisor not in the law's mode at the end),
the RMS position error after the transient (t >= t_final / 2) of tpv_sym and of the reference
controller and their ratio, the fractions of samples with a rotor command at a limit, the median
rotor-command rate (|d command / dt|, rad/s^2 or RPM/s) of both, the ratio of the mean rates
(the median is 0 for a controller whose command is constant between its own, slower samples), the
largest adaptive estimate |xc[3:]| (bounded?), and the fractions of samples tpv_sym's supervisor
spent saturated and holding.  Writes, under --out (default out/): flight_family.csv,
flight_family.md.  Exit status 0, or 2 for bad options (one line).
"""
from __future__ import annotations

import os

os.environ.setdefault("SCIPY_ARRAY_API", "1")       # crazyflow needs it before SciPy's first import

import argparse  # noqa: E402
import csv  # noqa: E402
import io  # noqa: E402
import math  # noqa: E402
import sys  # noqa: E402
import warnings  # noqa: E402

import numpy as np  # noqa: E402

ROTORPY_VEHICLES = ("crazyflie", "crazyfliebrushless", "hummingbird", "px4_sihsim_quadx")
CRAZYFLOW_DRONES = ("cf2x_L250", "cf2x_P250", "cf2x_T350", "cf21B_500")   # hb_x500: crazyflow.DRONES says why
CASES = ("hover", "rest", "circle", "beyond", "wind", "noise", "heavy", "yaw_ramp")
NOISE_SEEDS = (1, 2)
YAW_RATE = 0.5


class RampYaw:
    """yaw = rate t (a RotorPy yaw_traj)."""

    def __init__(self, rate=YAW_RATE):
        self.r = rate

    def update(self, t, x_dot=None):
        return {"yaw": self.r * t, "yaw_dot": self.r, "yaw_ddot": 0.0}


def _circle_freq(envelope, radius, factor):
    """The frequency of a circle of ``radius`` whose centripetal acceleration is factor * envelope."""
    return math.sqrt(factor * envelope / radius) / (2 * math.pi)


def jobs(sims, cases):
    out = []
    for sim, vehicles in (("rotorpy", ROTORPY_VEHICLES), ("crazyflow", CRAZYFLOW_DRONES)):
        if sim not in sims:
            continue
        for v in vehicles:
            for c in cases:
                if sim == "crazyflow" and c == "rest":
                    continue
                for seed in (NOISE_SEEDS if c == "noise" else (0,)):
                    for ctl in ("tpv_sym", "reference"):
                        out.append((sim, v, c, seed, ctl))
    return out


def _status(m, sim, result):
    if m["fly_away"]:
        return "fly-away"
    if m["exit"] != "TIMEOUT":
        return "crash"
    if sim == "crazyflow":
        z, t = result["state"]["x"][:, 2], result["time"]
        if np.any(z[t >= 3.0] < 0.02):
            return "crash"
    if "law_at_end" in m and not m["law_at_end"]:
        return "unhealthy"
    return "ok"


def fly_rotorpy(vname, case, seed, ctl_name, t_final):
    import importlib

    from rotorpy.controllers.quadrotor_control import SE3Control
    from rotorpy.trajectories.circular_traj import ThreeDCircularTraj
    from rotorpy.trajectories.hover_traj import HoverTraj

    from tpv_sym import Controller
    from tpv_sym.integrations.rotorpy import (RotorPyController, envelope, flight_metrics, fly, perturbed,
                                              vehicle_params)
    qp = importlib.import_module(f"rotorpy.vehicles.{vname}_params").quad_params
    rate = 200.0
    yaw = case == "yaw_ramp"
    params = vehicle_params(qp, rate, yaw=yaw)
    env = envelope(params)
    kw, sim_q = {}, qp
    if case in ("hover", "wind", "noise"):
        traj, kw["x0"] = HoverTraj(x0=np.zeros(3)), np.array([0.5, -0.5, 0.3])
    elif case == "rest":
        traj, kw["rotor_start"] = HoverTraj(x0=np.zeros(3)), "rest"
    else:
        f = _circle_freq(env, 1.0, 1.5 if case == "beyond" else 0.6)
        traj = ThreeDCircularTraj(center=np.zeros(3), radius=np.array([1.0, 1.0, 0.0]), freq=np.array([f, f, f]),
                                  **({"yaw_traj": RampYaw()} if yaw else {}))
    if case == "wind":
        kw["wind"] = [2.0, 0.0, 0.0]
    if case == "noise":
        kw["noise"], kw["seed"] = "mocap", seed
    if case == "heavy":
        sim_q = perturbed(qp, mass_scale=1.2, inertia_scale=1.5, motor_lag_scale=2.0)
    if ctl_name == "tpv_sym":
        ctl = RotorPyController(Controller(params, backend="c", sample_rate=rate, recovery=True), qp)
    else:
        ctl = SE3Control(qp)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = fly(sim_q, ctl, traj, t_final, rate, **kw)
    m = flight_metrics(res, sim_q, t_transient=t_final / 2)
    return m, _status(m, "rotorpy", res), env


def fly_crazyflow(drone, case, seed, ctl_name, t_final):
    from tpv_sym import Controller
    from tpv_sym.integrations import crazyflow as cfm
    from tpv_sym.integrations.rotorpy import envelope
    rate = 500.0
    yaw = case == "yaw_ramp"
    params = cfm.vehicle_params(drone, rate, yaw=yaw)
    env = envelope(params)
    kw = {}
    if case in ("hover", "wind", "noise"):
        ref = cfm.Hover((0.0, 0.0, 1.0))
    else:
        radius = 0.5
        f = _circle_freq(env, radius, 1.5 if case == "beyond" else 0.6)
        ref = cfm.Circle(radius, f, (0.0, 0.0, 1.0), yaw_rate=YAW_RATE if yaw else 0.0)
    if case == "wind":
        kw["wind"] = [2.0, 0.0, 0.0]
    if case == "noise":
        kw["noise"], kw["seed"] = 1e-3, seed
    if case == "heavy":
        kw["mass_scale"] = 1.2
    ctl = Controller(params, backend="c", sample_rate=rate, recovery=True) if ctl_name == "tpv_sym" else "stock"
    res = cfm.fly(drone, ctl, ref, t_final, rate, **kw)
    m = cfm.metrics(res, drone, t_transient=t_final / 2)
    return m, _status(m, "crazyflow", res), env


def run_job(job, t_final):
    sim, v, case, seed, ctl = job
    fn = fly_rotorpy if sim == "rotorpy" else fly_crazyflow
    try:
        m, status, env = fn(v, case, seed, ctl, t_final)
    except Exception as e:                                  # a flight that cannot run is a row, not a crash
        return {"sim": sim, "vehicle": v, "case": case, "seed": seed, "controller": ctl,
                "status": f"error: {type(e).__name__}: {' '.join(str(e).split())[:120]}"}
    return {"sim": sim, "vehicle": v, "case": case, "seed": seed, "controller": ctl, "status": status,
            "envelope": env, **{k: m.get(k) for k in ("rms_error_late", "max_error_late", "rotor_saturation",
                                                      "command_rate", "command_rate_mean", "estimates_max", "saturated_fraction",
                                                      "hold_fraction", "health")}}


def pair(rows):
    """One row per (sim, vehicle, case, seed): tpv_sym next to the reference controller."""
    by = {}
    for r in rows:
        by.setdefault((r["sim"], r["vehicle"], r["case"], r["seed"]), {})[r["controller"]] = r
    out = []
    for key, d in by.items():
        a, b = d.get("tpv_sym", {}), d.get("reference", {})

        def ratio(k):
            x, y = a.get(k), b.get(k)
            return x / y if x is not None and y and math.isfinite(x) and math.isfinite(y) and y > 0 else float("nan")
        out.append({"sim": key[0], "vehicle": key[1], "case": key[2], "seed": key[3],
                    "tpv_status": a.get("status"), "ref_status": b.get("status"),
                    "tpv_err_mm": 1e3 * (a.get("rms_error_late") or float("nan")),
                    "ref_err_mm": 1e3 * (b.get("rms_error_late") or float("nan")),
                    "err_ratio": ratio("rms_error_late"),
                    "tpv_rotor_sat": a.get("rotor_saturation"), "ref_rotor_sat": b.get("rotor_saturation"),
                    "tpv_cmd_rate": a.get("command_rate"), "ref_cmd_rate": b.get("command_rate"),
                    "cmd_rate_ratio": ratio("command_rate_mean"), "estimates_max": a.get("estimates_max"),
                    "saturated": a.get("saturated_fraction"), "hold": a.get("hold_fraction"),
                    "envelope": a.get("envelope")})
    return out


COLUMNS = ["sim", "vehicle", "case", "seed", "tpv_status", "ref_status", "tpv_err_mm", "ref_err_mm", "err_ratio",
           "tpv_rotor_sat", "ref_rotor_sat", "tpv_cmd_rate",
           "ref_cmd_rate", "cmd_rate_ratio", "estimates_max", "saturated", "hold", "envelope"]


def _fmt(v):
    if v is None:
        return ""
    if isinstance(v, float):
        if not math.isfinite(v):
            return "-"
        return f"{v:.3g}" if abs(v) < 1e4 else f"{v:.2e}"
    return str(v)


def markdown(rows):
    head = ["sim", "vehicle", "case", "seed", "tpv_sym", "ref.", "tpv_sym err [mm]", "ref. err [mm]", "ratio",
            "rotor sat. tpv/ref", "cmd rate tpv/ref (median)", "cmd rate ratio (mean)", "max estimate", "saturated", "hold"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for r in rows:
        lines.append("| " + " | ".join([r["sim"], r["vehicle"], r["case"], str(r["seed"]), _fmt(r["tpv_status"]),
                                         _fmt(r["ref_status"]), _fmt(r["tpv_err_mm"]), _fmt(r["ref_err_mm"]),
                                         _fmt(r["err_ratio"]),
                                         f"{_fmt(r['tpv_rotor_sat'])} / {_fmt(r['ref_rotor_sat'])}",
                                         f"{_fmt(r['tpv_cmd_rate'])} / {_fmt(r['ref_cmd_rate'])}",
                                         _fmt(r["cmd_rate_ratio"]), _fmt(r["estimates_max"]), _fmt(r["saturated"]),
                                         _fmt(r["hold"])]) + " |")
    return "\n".join(lines)


def summary(rows):
    n = len(rows)
    ok = [r for r in rows if r["tpv_status"] == "ok"]
    bad = {s: sum(r["tpv_status"] == s for r in rows) for s in ("crash", "fly-away", "unhealthy")}
    ratios = [r["err_ratio"] for r in rows if math.isfinite(r["err_ratio"])]
    wins = sum(x <= 1 for x in ratios)
    cmd = [r["cmd_rate_ratio"] for r in rows if math.isfinite(r["cmd_rate_ratio"])]
    return (f"{n} paired cases: tpv_sym ok on {len(ok)}, " + ", ".join(f"{k} {v}" for k, v in bad.items())
            + f"; reference not ok on {sum(r['ref_status'] != 'ok' for r in rows)}; "
            + f"error after the transient at most the reference's on {wins}/{len(ratios)}"
            + (f" (median ratio {np.median(ratios):.2g}, worst {max(ratios):.3g})" if ratios else "")
            + (f"; mean command-rate ratio: median {np.median(cmd):.3g}, worst {max(cmd):.3g}" if cmd else ""))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="out")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--sims", default="rotorpy,crazyflow")
    ap.add_argument("--cases", default=",".join(CASES))
    ap.add_argument("--t-final", type=float, default=10.0)
    ap.add_argument("--quick", action="store_true", help="one vehicle per simulator, 4 s flights")
    a = ap.parse_args(argv)
    sims, cases = a.sims.split(","), a.cases.split(",")
    bad = [s for s in sims if s not in ("rotorpy", "crazyflow")] + [c for c in cases if c not in CASES]
    if bad or a.workers < 1 or not a.t_final > 0:
        print(f"flight_family: bad option: {bad or ('--workers' if a.workers < 1 else '--t-final')}", file=sys.stderr)
        return 2
    todo = jobs(sims, cases)
    if a.quick:
        todo = [j for j in todo if j[1] in ("crazyflie", "cf21B_500")]
        a.t_final = min(a.t_final, 4.0)
    from functools import partial
    from pathlib import Path

    from tpv_sym.files import atomic_write
    if a.workers > 1:
        import multiprocessing as mp
        with mp.get_context("spawn").Pool(a.workers) as pool:
            rows = pool.map(partial(run_job, t_final=a.t_final), todo, chunksize=1)
    else:
        rows = [run_job(j, a.t_final) for j in todo]
    paired = pair(rows)
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    buf = io.StringIO()
    w = csv.DictWriter(buf, COLUMNS)
    w.writeheader()
    w.writerows(paired)
    atomic_write(out / "flight_family.csv", buf.getvalue())
    text = markdown(paired) + "\n\n" + summary(paired) + "\n"
    atomic_write(out / "flight_family.md", text)
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
