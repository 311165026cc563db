"""Fly RotorPy's Crazyflie and Hummingbird with tpv_sym and with RotorPy's SE3 controller.

    python examples/rotorpy_flights.py [--out out] [--t-final 15] [--rate 200] [--quiet]
                                       [--vehicles crazyflie,hummingbird]
                                       [--paths hover,circle,minsnap,circle_yaw,circle_fastyaw] [--workers N]

Needs the rotorpy extra (pip install -e ".[rotorpy]").  For each vehicle, tpv_sym's
parameters come from Params.for_vehicle (tpv_sym.integrations.rotorpy.vehicle_params:
nominal mass known within +-20 %, inertia, maximum thrust, rotor time constant,
the sample rate; nothing tuned per case) and the law runs as tpv_sym.Controller
(C backend) at the simulator rate through RotorPyController.  SE3Control
is RotorPy's own controller with its default gains, same simulator, same rate.
Paths (RotorPy's trajectory classes):
  hover    HoverTraj at the origin, from the offset (0.5, -0.5, 0.3) m, at rest
  circle   ThreeDCircularTraj, radius 1 m in the x-y plane, 0.15 Hz (|a_d| = 0.89 m/s^2)
  minsnap  MinSnap through 5 waypoints of a 1 m box, v_avg = 0.5 m/s
  circle_yaw  the circle with the yaw reference yaw = (pi/4) sin(0.5 t) (SineYaw below)
  circle_fastyaw  the circle with RotorPy's own yaw reference (yaw_bool: yaw =
           0.4 pi sin 2.5t, yaw rate up to 3.1 rad/s from t = 0)
  tpv_sym flies the two yaw paths with the yaw extension (yaw_tracking = 1) and the
  yaw-axis gains (Params.for_vehicle(..., yaw_axis_gains=True)), the paper's law
  (yaw_tracking = 0, heading from the extraction (64), scalar gains) on the others,
  always through the adapter's prioritized allocation with its rotor-lag compensation
  (lag_compensation="auto", tpv_sym/integrations/rotorpy.py).  Measured against them on the
  same paths: "tpv_sym (scalar gains)" (the yaw paths with the paper's scalar c1, c2)
  and "tpv_sym (RotorPy alloc.)" (circle_fastyaw through RotorPy's cmd_ctbm allocation).
Every flight starts level and at rest with the rotors at hover speed; no wind, exact
state feedback, RotorPy's aerodynamics on.  Writes, under --out (default out/):
rotorpy_flights.csv (one row per flight), rotorpy_flights.md (the table), and
rotorpy_flights.png (position error against time).
Exit status 0, or 2 for bad options (one line).
"""
from __future__ import annotations

import argparse
import csv
import io
import sys

import numpy as np

PATHS = ("hover", "circle", "minsnap", "circle_yaw", "circle_fastyaw")


class SineYaw:
    """A yaw_traj for RotorPy's trajectories: yaw = A sin(w t) with exact rates."""

    def __init__(self, amplitude=np.pi / 4, rate=0.5):
        self.a, self.w = amplitude, rate

    def update(self, t, x_dot=None):
        a, w = self.a, self.w
        return {"yaw": a * np.sin(w * t), "yaw_dot": a * w * np.cos(w * t), "yaw_ddot": -a * w * w * np.sin(w * t)}


COLUMNS = ["vehicle", "path", "controller", "exit", "fly_away", "final_error", "rms_error", "rms_error_late",
           "t_within_5cm", "yaw_rms_late", "rotor_saturation", "max_F_over_Um", "health"]


def paths(names):
    from rotorpy.trajectories.circular_traj import ThreeDCircularTraj
    from rotorpy.trajectories.hover_traj import HoverTraj
    from rotorpy.trajectories.minsnap import MinSnap
    out = {}
    for n in names:
        if n == "hover":
            out[n] = (HoverTraj(x0=np.zeros(3)), np.array([0.5, -0.5, 0.3]))
        elif n == "circle":
            f = 0.15
            out[n] = (ThreeDCircularTraj(center=np.zeros(3), radius=np.array([1.0, 1.0, 0.0]),
                                         freq=np.array([f, f, f])), None)
        elif n in ("circle_yaw", "circle_fastyaw"):
            f = 0.15
            yaw = {"yaw_traj": SineYaw()} if n == "circle_yaw" else {"yaw_bool": True}
            out[n] = (ThreeDCircularTraj(center=np.zeros(3), radius=np.array([1.0, 1.0, 0.0]),
                                         freq=np.array([f, f, f]), **yaw), None)
        elif n == "minsnap":
            pts = np.array([[0, 0, 0], [1, 0, 0.5], [1, 1, 1], [0, 1, 0.5], [0, 0, 0]], float)
            out[n] = (MinSnap(points=pts, v_avg=0.5, verbose=False), None)
    return out


def vehicles(names):
    from rotorpy.vehicles.crazyflie_params import quad_params as cf
    from rotorpy.vehicles.hummingbird_params import quad_params as hb
    return {n: {"crazyflie": cf, "hummingbird": hb}[n] for n in names}


def controllers(pname):
    """The controllers flown on a path: tpv_sym and SE3 everywhere, and the departures measured
    against the paper's law (scalar gains on the yaw paths, RotorPy's allocation on the fast yaw)."""
    out = ["tpv_sym"]
    if "yaw" in pname:
        out.append("tpv_sym (scalar gains)")
    if pname == "circle_fastyaw":
        out.append("tpv_sym (RotorPy alloc.)")
    return out + ["SE3"]


def fly_one(vname, pname, cname, t_final, rate):
    """One flight: (row dict, result)."""
    from rotorpy.controllers.quadrotor_control import SE3Control

    from tpv_sym import Controller
    from tpv_sym.integrations.rotorpy import RotorPyController, flight_metrics, fly, vehicle_params
    qp = vehicles([vname])[vname]
    traj, x0 = paths([pname])[pname]                       # a fresh trajectory object per flight
    if cname.startswith("tpv_sym"):
        yaw = "yaw" in pname
        alloc = "rotorpy" if "RotorPy" in cname else "prioritized"
        # RotorPy's allocation takes thrust and moments: no rotor-lag compensation, and the
        # derivation is told so
        params = vehicle_params(qp, rate, yaw_axis_gains=yaw and "scalar" not in cname,
                                lag_compensation="auto" if alloc == "prioritized" else None)
        p = params.replace(yaw_tracking=1.0) if yaw else params
        ctl = RotorPyController(Controller(p, backend="c", sample_rate=rate), qp, allocation=alloc)
    else:
        ctl = SE3Control(qp)
    res = fly(qp, ctl, traj, t_final, rate, x0=x0)
    keep = {"time": res["time"], "state": {k: res["state"][k] for k in ("x", "q")},
            "flat": {k: res["flat"][k] for k in ("x", "yaw")}}
    return {"vehicle": vname, "path": pname, "controller": cname, **flight_metrics(res, qp)}, keep


def fly_all(vehicle_names, path_names, t_final, rate, quiet=False, workers=1):
    """Every (vehicle, path, controller) flight, in this order: list of (row dict, result)."""
    from concurrent.futures import ProcessPoolExecutor

    from tpv_sym.progress import bar
    jobs = [(v, p, c) for v in vehicle_names for p in path_names for c in controllers(p)]
    out = [None] * len(jobs)
    with bar(len(jobs), "RotorPy flights", unit="flight", quiet=quiet) as pb:
        if workers <= 1:
            done = ((i, fly_one(*j, t_final, rate)) for i, j in enumerate(jobs))
            for i, r in done:
                out[i] = r
                pb.update(1)
                pb.set_postfix_str(f"{' '.join(jobs[i])}: rms(t>=5) {r[0]['rms_error_late']:.4f} m")
        else:
            with ProcessPoolExecutor(max_workers=workers) as ex:
                futs = {ex.submit(fly_one, *j, t_final, rate): i for i, j in enumerate(jobs)}
                from concurrent.futures import as_completed
                for f in as_completed(futs):
                    i = futs[f]
                    out[i] = f.result()
                    pb.update(1)
                    pb.set_postfix_str(f"{' '.join(jobs[i])}: rms(t>=5) {out[i][0]['rms_error_late']:.4f} m")
    return out


def _fmt(v):
    if isinstance(v, float):
        return "–" if np.isnan(v) else f"{v:.4g}"
    return str(v)


def table_markdown(rows, command):
    head = ["vehicle", "path", "controller", "exit", "final ‖p̃‖ (m)", "RMS ‖p̃‖ (m)", "RMS ‖p̃‖, t ≥ 5 s (m)",
            "within 5 cm from (s)", "yaw RMS, t ≥ 5 s (rad)", "rotor sat.", "max ‖F‖∞/U_m", "health"]
    keys = ["vehicle", "path", "controller", "exit", "final_error", "rms_error", "rms_error_late", "t_within_5cm",
            "yaw_rms_late", "rotor_saturation", "max_F_over_Um", "health"]
    lines = [f"Produced by `{command}`.", "", "| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for r in rows:
        vals = []
        for k in keys:
            v = r.get(k, "–")
            if k == "exit" and r.get("fly_away"):
                v = f"{v} (fly-away)"
            if k == "rotor_saturation" and isinstance(v, float):
                v = f"{100 * v:.1f} %"
            vals.append(_fmt(v))
        lines.append("| " + " | ".join(vals) + " |")
    return "\n".join(lines) + "\n"


def plot(flights, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from tpv_sym.files import save_figure
    vnames = sorted({r["vehicle"] for r, _ in flights})
    pnames = list(dict.fromkeys(r["path"] for r, _ in flights))
    fig, axes = plt.subplots(len(vnames), len(pnames), figsize=(4.2 * len(pnames), 3.0 * len(vnames)),
                             squeeze=False, sharex=True)
    for r, res in flights:
        ax = axes[vnames.index(r["vehicle"]), pnames.index(r["path"])]
        if "yaw" in r["path"]:      # the yaw cases: the heading error
            from scipy.spatial.transform import Rotation
            yaw = Rotation.from_quat(res["state"]["q"]).as_euler("ZYX")[:, 0]
            e = np.abs(np.angle(np.exp(1j * (yaw - np.asarray(res["flat"]["yaw"], float)))))
            ax.set_title(f"{r['vehicle']}, {r['path']}: |ψ − ψ_d| (rad)")
        else:
            e = np.linalg.norm(res["state"]["x"] - res["flat"]["x"], axis=1)
            ax.set_title(f"{r['vehicle']}, {r['path']}")
        ax.semilogy(res["time"], np.maximum(e, 1e-6), label=r["controller"])
        ax.axhline(0.05, color="grey", lw=0.5, ls="--")
        ax.axvline(5.0, color="grey", lw=0.5, ls=":")
    for ax in axes[-1]:
        ax.set_xlabel("t (s)")
    for ax in axes[:, 0]:
        ax.set_ylabel("‖p − p_d‖ (m)")
    for ax in axes.flat:
        ax.legend(fontsize=7)
    fig.tight_layout()
    save_figure(fig, path, dpi=110)
    plt.close(fig)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="out")
    ap.add_argument("--t-final", type=float, default=15.0)
    ap.add_argument("--rate", type=float, default=200.0, help="simulator = controller rate (Hz)")
    ap.add_argument("--vehicles", default="crazyflie,hummingbird")
    ap.add_argument("--paths", default=",".join(PATHS))
    ap.add_argument("--workers", type=int, default=1, help="flights in parallel processes")
    ap.add_argument("--quiet", action="store_true")
    a = ap.parse_args(argv)
    vn, pn = a.vehicles.split(","), a.paths.split(",")
    bad = [v for v in vn if v not in ("crazyflie", "hummingbird")] + [p for p in pn if p not in PATHS]
    if bad or not (a.t_final > 0) or not (a.rate > 0):
        print(f"rotorpy_flights: bad option ({bad[0] if bad else 't-final and rate must be > 0'})", file=sys.stderr)
        return 2
    try:
        import rotorpy  # noqa: F401
    except ImportError:
        print("rotorpy_flights: needs RotorPy: pip install -e \".[rotorpy]\"", file=sys.stderr)
        return 2
    from tpv_sym.files import atomic_write, check_output_dir
    out = check_output_dir(a.out, "out")
    if a.workers < 1:
        print("rotorpy_flights: bad option (--workers must be >= 1)", file=sys.stderr)
        return 2
    flights = fly_all(vn, pn, a.t_final, a.rate, a.quiet, a.workers)
    rows = [r for r, _ in flights]
    command = "python examples/rotorpy_flights.py" + ("" if argv is None and len(sys.argv) == 1 else
                                                      " " + " ".join(argv if argv is not None else sys.argv[1:]))
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=COLUMNS, extrasaction="ignore")
    w.writeheader()
    for r in rows:
        w.writerow(r)
    atomic_write(out / "rotorpy_flights.csv", buf.getvalue())
    md = table_markdown(rows, command)
    atomic_write(out / "rotorpy_flights.md", md)
    plot(flights, out / "rotorpy_flights.png")
    if not a.quiet:
        print(md)
        print(f"wrote {out / 'rotorpy_flights.csv'}, {out / 'rotorpy_flights.md'} and {out / 'rotorpy_flights.png'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
