"""The family of flights: tpv_sym against each simulator's own controller, in two simulators, on seeds.

    nice python examples/flight_family.py [--out out] [--workers 2] [--sims rotorpy,crazyflow]
        [--cases hover,circle,...] [--vehicles crazyflie,...] [--seeds 1,2] [--t-final 10]
        [--paper-cases noise,wind,heavy] [--paper-seeds 1] [--controllers tpv_sym,reference,paper]
        [--beyond-factor 1.5] [--time-scaling auto|on|off] [--timeout 600] [--factor 3] [--resume] [--dry-run] [--quick]
        [--switches theta_gate=on,...]

Needs the rotorpy extra and/or the crazyflow extra.  tpv_sym flies every case as a user would:
parameters from the vehicle file (tpv_sym.integrations.rotorpy.vehicle_params /
tpv_sym.integrations.crazyflow.vehicle_params: Params.for_vehicle, nothing tuned per case; yaw=True
on the heading-ramp case), Controller(backend="c", recovery=True).  The reference controller is
RotorPy's SE3Control (default gains) in RotorPy and crazyflow's stock Mellinger state controller
in crazyflow, in the same simulator on the same draws.  On the --paper-cases (default noise, wind,
heavy; on the first seed) the paper's law flies the same draws too: the same vehicle parameters with every
robustness variant of tpv_sym.params.variants off, so each variant is measured against the
paper's law; examples/variant_ablation.py flies these flights with each departure of the vehicle path
turned off in turn (the ``variant`` of the flight functions, controller_params).

Vehicles: every vehicle file the simulators ship: RotorPy's crazyflie, crazyfliebrushless,
hummingbird, px4_sihsim_quadx (200 Hz); crazyflow's cf2x_L250, cf2x_P250, cf2x_T350, cf21B_500
(500 Hz, first-principles dynamics, every flight a take-off from the floor with the rotors at
0 RPM; its fifth file, hb_x500, has no first-principles parameters, so it takes no force/torque
commands).  Cases:
  hover      hover at a point (RotorPy: the origin; crazyflow: 1 m up) from a drawn offset
  rest       RotorPy only: the hover with the rotors at 0 rad/s at t = 0 (crazyflow: every case)
  circle     a horizontal circle at 0.6 of the vehicle's envelope Um - um1 (radius 1 m RotorPy,
             0.5 m crazyflow)
  beyond     the circle at 1.5 times the envelope (--beyond-factor): beyond what the law is derived
             for; tpv_sym flies it through fly()'s default time scaling where the integration has
             one ("auto": the reference re-timed where it leaves the envelope, --time-scaling
             on|off forces it), so it follows the path behind the schedule, and its error on
             this case is the distance to the path (path_error_late, for the reference
             controller too; the schedule error and tpv_sym's lag are in the CSV)
  wind       the hover in a constant 2 m/s wind from a drawn direction (crazyflow: through its
             body drag)
  noise      the hover with measurement noise (RotorPy's motion-capture noise densities, which
             tpv_sym is told: vehicle_params(..., noise="mocap"), the noise-aware derivation;
             crazyflow: 1 mm, 1 mm/s, 1 mrad, 1 mrad/s standard deviations, which tpv_sym is
             told likewise: crazyflow.vehicle_params(..., noise=1e-3)) drawn from the seed
  heavy      the circle with the simulated vehicle 20 % heavier than the controller's model
             (RotorPy: and 1.5 times the inertia, rotors twice as slow)
  yaw_ramp   the circle with a heading ramp yaw = 0.5 t rad (past +-pi at 6.3 s)
Every case is flown on each seed of --seeds: the seed draws the initial position offset
(horizontal 0.2-0.5 m in a random direction; RotorPy also -0.3..0.3 m vertically, crazyflow
starts on the floor), the initial heading (uniform in +-90 degrees), the wind's direction and the
noise; the draws depend on the seed and the case only, so every controller and every vehicle
flies the same draws.

Per flight: status (ok; crash: a safety exit, or on the floor after the take-off; fly-away: an
error above 5 m or non-finite; unhealthy: tpv_sym's supervisor not in the law's mode at the end;
timeout: the flight ran longer than --timeout s and was stopped; error: it raised), the RMS
position error after the transient (t >= t_final / 2), the fraction of samples with a rotor
command at a limit after the transient and the longest such stretch, the mean and median
rotor-command rates (|d command / dt|, rad/s^2 or RPM/s), the largest adaptive estimate, its
relative increase over the last quarter of the flight and whether it is still growing there
(estimate_drift), which estimate that is and, where a variant projects it onto [0, bound]
(mu1_hat_bound, vartheta1_hat_bound, vartheta2_hat_bound), its value at the end over that bound
(rising_estimate), the fractions of samples tpv_sym's supervisor spent saturated and
holding, and the first unhealthy step (first_unhealthy, _code, _t: its health name, code and
time; "none": healthy throughout; "n/a" for the reference controllers, which report no health;
"unknown" where a row does not say): the status judges the end, so an "ok" flight may have
passed through an unhealthy step and recovered.  The summary states, per condition of the
flight-grade criterion, whether it is met (a "small factor" is --factor), and names the flights
that ended ok after an unhealthy step; "estimates stay bounded" counts the flights with an
estimate still growing towards its projection bound (bounded by construction: it cannot pass
the bound) and those with one growing without a bound separately, and is met only without the
latter.

Writes, under --out (default out/): flight_family.jsonl (one line per flight, rewritten
atomically after each flight, with the settings on its first line and per flight a digest of
what it depends on, params_sha: tpv_sym's parameters, or the reference controller's settings and
the path tpv_sym's envelope times; --resume skips the flights it holds, flies again those that did
not finish (timeout, error: noted) and those whose digest today's code derives otherwise, and
refuses such a flight outside the run's selection: the table holds one law; a row without a
digest, from an older journal, is kept, with a note where it flew a circle timed by another
envelope than today's; a journal holding a flight twice is refused), flight_family.csv (one row per paired case and seed), flight_family.md (the table
per case over the seeds, and the summary).  A flight that raises, hangs or kills its worker is a
row, never the end of the run.  Exit status 0 (also when flights failed: the table says so),
2 for bad options (one line), 130 when interrupted by SIGINT, 143 by SIGTERM, 129 by SIGHUP (the
finished flights are kept: --resume; the workers end with the run, also when it is SIGKILLed).
"""
from __future__ import annotations

import os

os.environ.setdefault("SCIPY_ARRAY_API", "1")       # crazyflow needs it before SciPy's first import

import argparse  # noqa: E402
import csv  # noqa: E402
import io  # noqa: E402
import json  # noqa: E402
import math  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
import warnings  # noqa: E402
import zlib  # noqa: E402

import numpy as np  # noqa: E402

SIMS = ("rotorpy", "crazyflow")
ROTORPY_VEHICLES = ("crazyflie", "crazyfliebrushless", "hummingbird", "px4_sihsim_quadx")
CRAZYFLOW_DRONES = ("cf2x_L250", "cf2x_P250", "cf2x_T350", "cf21B_500")   # hb_x500: crazyflow.DRONES says why
VEHICLES = {"rotorpy": ROTORPY_VEHICLES, "crazyflow": CRAZYFLOW_DRONES}
CRAZYFLOW_NOISE = 1e-3      # the crazyflow noise case's standard deviation [m, m/s, rad, rad/s]
CASES = ("hover", "rest", "circle", "beyond", "wind", "noise", "heavy", "yaw_ramp")
CONTROLLERS = ("tpv_sym", "reference", "paper")
SEEDS = (1, 2)
PAPER_CASES = ("noise", "wind", "heavy")
YAW_RATE = 0.5
WIND_SPEED = 2.0
FACTOR = 3.0               # a "small factor" of the criterion
SATURATED_LATE = 0.2       # rotors "persistently saturated": at a limit on more than this fraction after the transient
SATURATED_RUN = 1.0        # ... or for longer than this [s] at a stretch
DRIFT = 0.1                # estimates "growing": an |estimate| up by more than this fraction over the last quarter
FAILED = ("crash", "fly-away", "unhealthy", "timeout", "error")
KEY = ("sim", "vehicle", "case", "seed", "controller")
MAX_T_FINAL = 3600.0       # s: --t-final at most an hour of flight (the family flies 10 s)
MAX_BEYOND_FACTOR = 100.0  # --beyond-factor at most 100 times the envelope (1e308 was accepted)
CIRCLE_RADIUS = {"rotorpy": 1.0, "crazyflow": 0.5}       # m, the circle cases' radius per simulator
CIRCLE_FACTOR = 0.6        # the circle's centripetal acceleration, times the envelope (beyond: --beyond-factor)
HOVER_CASES = ("hover", "rest", "wind", "noise")
HEAVY = {"rotorpy": {"mass_scale": 1.2, "inertia_scale": 1.5, "motor_lag_scale": 2.0},     # the mismatched vehicle
         "crazyflow": {"mass_scale": 1.2}}


class RampYaw:
    """yaw = rate t (a RotorPy yaw_traj)."""

    def __init__(self, rate=YAW_RATE):
        self.r = rate

    def update(self, t, x_dot=None):
        return {"yaw": self.r * t, "yaw_dot": self.r, "yaw_ddot": 0.0}


def _circle_freq(envelope, radius, factor):
    """The frequency of a circle of ``radius`` whose centripetal acceleration is factor * envelope."""
    return math.sqrt(factor * envelope / radius) / (2 * math.pi)


def circle(sim, case, envelope, beyond=1.5):
    """(radius [m], frequency [Hz]) of a circle case's path in ``sim``: its centripetal acceleration
    CIRCLE_FACTOR (beyond: ``beyond``) times tpv_sym's ``envelope``, for every controller; None for
    the hover cases."""
    if case in HOVER_CASES:
        return None
    r = CIRCLE_RADIUS[sim]
    return r, _circle_freq(envelope, r, beyond if case == "beyond" else CIRCLE_FACTOR)


def draws(case: str, seed: int) -> dict:
    """The seeded conditions of a flight: initial offset [m] (horizontal 0.2-0.5 m, vertical
    -0.3..0.3 m), initial heading [rad] in +-pi/2, wind direction [rad], noise seed.  They depend on
    (case, seed) only, so every controller and vehicle flies the same draws."""
    rng = np.random.default_rng([int(seed), zlib.crc32(case.encode())])
    a, r, dz = rng.uniform(-math.pi, math.pi), rng.uniform(0.2, 0.5), rng.uniform(-0.3, 0.3)
    return {"offset": [r * math.cos(a), r * math.sin(a), dz], "yaw0": float(rng.uniform(-math.pi / 2, math.pi / 2)),
            "wind_direction": float(rng.uniform(-math.pi, math.pi)), "noise_seed": int(rng.integers(2 ** 31))}


def jobs(sims=SIMS, cases=CASES, seeds=SEEDS, vehicles=None, paper_cases=PAPER_CASES, paper_seeds=None):
    """Every flight as (sim, vehicle, case, seed, controller): each case on each seed by tpv_sym and
    by the reference controller, and by the paper's law on ``paper_cases`` (on ``paper_seeds``,
    default the first seed)."""
    paper_seeds = seeds[:1] if paper_seeds is None else paper_seeds
    out = []
    for sim in SIMS:
        if sim not in sims:
            continue
        for v in VEHICLES[sim]:
            if vehicles and v not in vehicles:
                continue
            for c in CASES:
                if c not in cases or (sim == "crazyflow" and c == "rest"):
                    continue
                for seed in seeds:
                    for ctl in CONTROLLERS:
                        if ctl != "paper" or (c in paper_cases and seed in paper_seeds):
                            out.append((sim, v, c, int(seed), ctl))
    return out


def flying_order(todo, seeds):
    """The order the flights are flown in, so that a run cut short misses whole seeds and the
    paper's law last: seed by seed, the paper's law after all the others; crazyflow (the slower)
    first within a seed."""
    return sorted(todo, key=lambda j: (j[4] == "paper", seeds.index(j[3]) if j[3] in seeds else len(seeds),
                                       j[0] != "crazyflow"))


def status(m: dict, crashed_on_floor: bool = False) -> str:
    """ok, crash, fly-away or unhealthy from a flight's metrics (flight_metrics)."""
    if m.get("fly_away"):
        return "fly-away"
    if m.get("exit") != "TIMEOUT" or crashed_on_floor:
        return "crash"
    if "law_at_end" in m and not m["law_at_end"]:
        return "unhealthy"
    return "ok"


def late_saturation(t, saturated, t_transient: float) -> tuple[float, float]:
    """(fraction of the samples t >= t_transient with a rotor at a limit, longest such stretch [s])."""
    t, s = np.asarray(t, float), np.asarray(saturated, bool)
    late = t >= t_transient
    if not late.any():
        return float("nan"), float("nan")
    t, s = t[late], s[late]
    dt = float(np.median(np.diff(t))) if len(t) > 1 else 0.0
    longest = run = 0
    for x in s:
        run = run + 1 if x else 0
        longest = max(longest, run)
    return float(np.mean(s)), longest * dt


# the estimates whose laws can grow without bound: kappa1, kappa2 (17), (31), mu1_hat (37),
# vartheta1_hat, vartheta2_hat (46), (47); theta_bar_hat (38) and b_hat are projected onto
# bounded sets by their laws (columns 3 and 6-8 of the telemetry's estimates: xc[3:])
UNPROJECTED = (0, 1, 2, 4, 5)
ESTIMATES = ("kappa1", "kappa2", "mu1_hat", "theta_bar_hat", "vartheta1_hat", "vartheta2_hat")
# the variants' projections onto [0, bound] of (37), (46), (47) (params/variants.py; 0 = off, the paper's law)
BOUNDS = {"mu1_hat": "mu1_hat_bound", "vartheta1_hat": "vartheta1_hat_bound", "vartheta2_hat": "vartheta2_hat_bound"}


def _drift(t, e):
    """Per column of UNPROJECTED: the rise over the last quarter relative to the value there (at
    least 0.1), whether it is still growing, and the column's index."""
    cols = [i for i in UNPROJECTED if i < e.shape[1]]
    e = e[:, cols]
    i2, i3 = (min(int(np.searchsorted(t, t[0] + f * (t[-1] - t[0]))), len(t) - 1) for f in (0.5, 0.75))
    last, third = e[-1] - e[i3], e[i3] - e[i2]
    rel = last / np.maximum(e[i3], 0.1)
    return rel, (rel > DRIFT) & (last >= 0.5 * third), cols


def estimate_drift(t, estimates) -> tuple[float, bool]:
    """(the largest increase of an |estimate| over the last quarter of the flight, relative to its
    value there (at least 0.1), and whether one is still growing: up by more than DRIFT over the
    last quarter and by at least half its increase over the third quarter (a converging estimate
    slows down; one growing without bound, as (37) under noise, does not).  Over the columns
    UNPROJECTED (the others are bounded by their projections).  (inf, True) for a non-finite
    estimate."""
    t, e = np.asarray(t, float), np.abs(np.asarray(estimates, float))
    if not np.all(np.isfinite(e)):
        return float("inf"), True
    rel, growing, _ = _drift(t, e)
    return float(np.max(rel)), bool(np.any(growing))


def rising_estimate(t, estimates, params=None) -> tuple[str | None, float | None]:
    """(the name of the estimate that rises most among those still growing (estimate_drift), and
    its |value| at the end over its projection bound where ``params`` projects it onto [0, bound]
    (BOUNDS; None: no bound, it can grow without one)); (None, None) when none is growing."""
    t, e = np.asarray(t, float), np.abs(np.asarray(estimates, float))
    if not np.all(np.isfinite(e)):
        return "non-finite", None
    rel, growing, cols = _drift(t, e)
    if not np.any(growing):
        return None, None
    j = int(np.argmax(np.where(growing, rel, -np.inf)))
    name = ESTIMATES[cols[j]]
    bound = float(getattr(params, BOUNDS[name], 0.0)) if params is not None and name in BOUNDS else 0.0
    return name, (float(e[-1, cols[j]]) / bound if bound > 0 else None)


NOT_APPLICABLE = "n/a"      # first_unhealthy of the reference controllers: they report no health
UNKNOWN = "unknown"         # ... of a row written before it was recorded (or a flight that did not finish)


def first_unhealthy(t, health) -> dict:
    """The first step whose health is not ok: {"first_unhealthy": its health name (Controller.health's;
    "none" when every step was healthy), "first_unhealthy_code": its code (0: none),
    "first_unhealthy_t": its time [s] (None: none)}.  A flight's status judges its end, so a flight
    that passes through an unhealthy step and recovers is "ok": this says that it did and when.
    ``health`` None (a controller without a supervisor): NOT_APPLICABLE."""
    if health is None:
        return {"first_unhealthy": NOT_APPLICABLE, "first_unhealthy_code": None, "first_unhealthy_t": None}
    from tpv_sym.failures import CONTROLLER_HEALTH        # Controller.health's codes: the law's, then its own
    names = dict(enumerate(CONTROLLER_HEALTH))
    h = np.asarray(health).astype(int).reshape(-1)
    bad = np.flatnonzero(h != 0)
    if bad.size == 0:
        return {"first_unhealthy": "none", "first_unhealthy_code": 0, "first_unhealthy_t": None}
    k = int(bad[0])
    code = int(h[k])
    return {"first_unhealthy": names.get(code, f"code {code}"), "first_unhealthy_code": code,
            "first_unhealthy_t": float(np.asarray(t, float)[k])}


def _extra(res, limits, t_final, m, params=None):
    """Late saturation and estimate drift from a flight's arrays (``params``: the Controller's, for
    the estimates' projection bounds)."""
    t = np.asarray(res["time"], float)
    c = res["control"]
    speeds = np.asarray(c["cmd_motor_speeds"], float)
    w_lo, w_hi = limits["rotor_speed_min"], limits["rotor_speed_max"]     # at a limit counts (flight_metrics)
    sat = np.any((speeds >= w_hi - 1e-9 * abs(w_hi)) | (speeds <= w_lo + 1e-9 * abs(w_hi)), axis=1)
    if "tpv_alloc_reduced" in c:
        sat = sat | np.asarray(c["tpv_alloc_reduced"], bool)
    frac, run = late_saturation(t, sat, t_final / 2)
    out = {"rotor_saturation_late": frac, "saturated_run_s": run, **first_unhealthy(t, c.get("tpv_health"))}
    if "tpv_estimates" in c:
        est = np.asarray(c["tpv_estimates"], float)
        out["estimates_drift"], out["estimates_growing"] = estimate_drift(t, est)
        out["estimate_rising"], out["estimate_bound_fraction"] = rising_estimate(t, est, params)
    return out


def _paper_law(params):
    """The same vehicle parameters with every robustness variant off: the paper's adaptive laws."""
    from tpv_sym.params.variants import VARIANTS
    return params.replace(**{name: 0.0 for name in VARIANTS})


RATES = {"rotorpy": 200.0, "crazyflow": 500.0}        # Hz, the controllers' sample rates


def vehicle_path(sim, vehicle, case, **switches):
    """The vehicle path's Params for a flight, as a user derives them (the integrations'
    vehicle_params; the noise case told the noise), with for_vehicle's ``switches``."""
    yaw = case == "yaw_ramp"
    if sim == "rotorpy":
        import importlib

        from tpv_sym.integrations.rotorpy import vehicle_params
        qp = importlib.import_module(f"rotorpy.vehicles.{vehicle}_params").quad_params
        return vehicle_params(qp, RATES[sim], yaw=yaw, noise="mocap" if case == "noise" else None, **switches)
    from tpv_sym.integrations import crazyflow as cfm
    # the noise case tells the derivation the sensor's noise, as in RotorPy (vehicle_params(..., noise=))
    return cfm.vehicle_params(vehicle, RATES[sim], yaw=yaw, noise=CRAZYFLOW_NOISE if case == "noise" else None,
                              **switches)


def controller_params(sim, vehicle, case, ctl_name, variant=None, params=None):
    """The Params tpv_sym's Controller flies: the vehicle path's (``params``, or vehicle_path's),
    the paper's law from them (``ctl_name`` 'paper'), or, with ``variant`` = (for_vehicle switches,
    Params field values), derived again with those switches and then those fields set (the
    departures turned off one at a time by examples/variant_ablation.py)."""
    params = vehicle_path(sim, vehicle, case) if params is None else params
    if ctl_name == "paper":
        return _paper_law(params)
    if variant is None:
        return params
    switches, fields = variant
    p = vehicle_path(sim, vehicle, case, **switches) if switches else params
    return p.replace(**fields) if fields else p


TIME_SCALING = {"auto": None, "on": True, "off": False}     # None: fly()'s default


def fly_rotorpy(vname, case, seed, ctl_name, t_final, beyond=1.5, time_scaling="auto", variant=None):
    import importlib

    from rotorpy.controllers.quadrotor_control import SE3Control
    from rotorpy.trajectories.circular_traj import ThreeDCircularTraj
    from rotorpy.trajectories.hover_traj import HoverTraj

    from tpv_sym import Controller
    from tpv_sym.integrations.rotorpy import RotorPyController, envelope, flight_metrics, fly, perturbed
    qp = importlib.import_module(f"rotorpy.vehicles.{vname}_params").quad_params
    rate = RATES["rotorpy"]
    d = draws(case, seed)
    yaw = case == "yaw_ramp"
    # the noise case tells the derivation the sensor's noise, as a user of a mocap system would
    params = vehicle_path("rotorpy", vname, case)
    env = envelope(params)
    kw, sim_q = {"yaw0": d["yaw0"]}, qp
    path = circle("rotorpy", case, env, beyond)
    if path is None:
        traj = HoverTraj(x0=np.zeros(3))
        kw["x0"] = np.asarray(d["offset"])
        if case == "rest":
            kw["rotor_start"] = "rest"
            kw["x0"][2] = 0.0               # a take-off: from the ground plane of the reference
    else:
        radius, f = path
        traj = ThreeDCircularTraj(center=np.zeros(3), radius=np.array([radius, radius, 0.0]), freq=np.array([f, f, f]),
                                  **({"yaw_traj": RampYaw()} if yaw else {}))
        kw["x0"] = np.asarray(traj.update(0.0)["x"], float) + np.asarray(d["offset"])
    if case == "wind":
        a = d["wind_direction"]
        kw["wind"] = [WIND_SPEED * math.cos(a), WIND_SPEED * math.sin(a), 0.0]
    if case == "noise":
        kw["noise"], kw["seed"] = "mocap", d["noise_seed"]
    if case == "heavy":
        sim_q = perturbed(qp, **HEAVY["rotorpy"])
    p = None
    if ctl_name == "reference":
        ctl = SE3Control(qp)
    else:
        p = controller_params("rotorpy", vname, case, ctl_name, variant, params)
        ctl = RotorPyController(Controller(p, backend="c", sample_rate=rate, recovery=True), qp)
        if TIME_SCALING[time_scaling] is not None:
            kw["time_scaling"] = TIME_SCALING[time_scaling]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = fly(sim_q, ctl, traj, t_final, rate, **kw)
    m = flight_metrics(res, sim_q, t_transient=t_final / 2)
    m.update(_extra(res, sim_q, t_final, m, p))
    return m, status(m), env


def fly_crazyflow(drone, case, seed, ctl_name, t_final, beyond=1.5, time_scaling="auto", variant=None):
    from tpv_sym import Controller
    from tpv_sym.integrations import crazyflow as cfm
    from tpv_sym.integrations.rotorpy import envelope
    rate = RATES["crazyflow"]
    d = draws(case, seed)
    yaw = case == "yaw_ramp"
    params = vehicle_path("crazyflow", drone, case)
    env = envelope(params)
    kw = {"yaw0": d["yaw0"]}
    path = circle("crazyflow", case, env, beyond)
    if path is None:
        ref = cfm.Hover((0.0, 0.0, 1.0))
    else:
        radius, f = path
        ref = cfm.Circle(radius, f, (0.0, 0.0, 1.0), yaw_rate=YAW_RATE if yaw else 0.0)
    x_start = np.asarray(ref.update(0.0)["x"], float)
    kw["p0"] = [x_start[0] + d["offset"][0], x_start[1] + d["offset"][1], 0.0]
    if case == "wind":
        a = d["wind_direction"]
        kw["wind"] = [WIND_SPEED * math.cos(a), WIND_SPEED * math.sin(a), 0.0]
    if case == "noise":
        kw["noise"], kw["seed"] = CRAZYFLOW_NOISE, d["noise_seed"]
    if case == "heavy":
        kw.update(HEAVY["crazyflow"])
    p = None
    if ctl_name == "reference":
        ctl = "stock"
    else:
        p = controller_params("crazyflow", drone, case, ctl_name, variant, params)
        ctl = Controller(p, backend="c", sample_rate=rate, recovery=True)
        if TIME_SCALING[time_scaling] is not None:
            kw["time_scaling"] = TIME_SCALING[time_scaling]
    res = cfm.fly(drone, ctl, ref, t_final, rate, **kw)
    m = cfm.metrics(res, drone, t_transient=t_final / 2)
    dp = cfm.drone_params(drone)       # the RPM limits; p stays the Controller's Params (its estimates' bounds)
    m.update(_extra(res, {"rotor_speed_min": dp["rpm_min"] * (1 + 1e-4), "rotor_speed_max": dp["rpm_max"] * (1 - 1e-4)},
                    t_final, m, p))
    z, t = res["state"]["x"][:, 2], res["time"]
    return m, status(m, crashed_on_floor=bool(np.any(z[t >= 3.0] < 0.02))), env


METRICS = ("rms_error_late", "max_error_late", "rotor_saturation", "rotor_saturation_late", "saturated_run_s",
           "command_rate", "command_rate_mean", "estimates_max", "estimates_drift", "estimates_growing",
           "estimate_rising", "estimate_bound_fraction", "saturated_fraction",
           "hold_fraction", "health", "path_error_late", "lag_end", "first_unhealthy", "first_unhealthy_code",
           "first_unhealthy_t")


def fingerprint(params) -> str:
    """A digest of the Params a flight flew (its journal row's "params_sha"): --resume keeps a flight
    only while today's code derives the same parameters for it."""
    import hashlib
    return hashlib.sha256(json.dumps(params.to_dict(), sort_keys=True).encode()).hexdigest()[:16]


def _plain(x):
    """``x`` as JSON's types (NumPy arrays as lists, dict keys as strings), for a digest."""
    if isinstance(x, dict):
        return {str(k): _plain(v) for k, v in x.items()}
    if isinstance(x, np.ndarray):
        return _plain(x.tolist())
    if isinstance(x, (list, tuple)):
        return [_plain(v) for v in x]
    if isinstance(x, (np.floating, np.integer, np.bool_)):
        return x.item()
    # another object by its type's name: a repr may hold its address, which would change the digest every run
    return x if isinstance(x, (str, int, float, bool)) or x is None else type(x).__qualname__


def _version(package):
    from importlib.metadata import PackageNotFoundError, version
    try:
        return version(package)
    except PackageNotFoundError:
        return None


def reference_inputs(sim, vehicle, case, beyond=1.5) -> dict:
    """What a reference controller's flight depends on besides the draws and the journal's
    settings: the path (a circle case's radius and frequency, set by tpv_sym's envelope: circle),
    the case's wind, noise, mismatch and heading ramp, the sample rate, and the controller's
    settings (RotorPy: SE3Control's gains and vehicle parameters, the vehicle file; crazyflow:
    its version and the drone's parameters; its Mellinger gains are the version's)."""
    from tpv_sym.integrations.rotorpy import envelope
    path = circle(sim, case, envelope(vehicle_path(sim, vehicle, case)), beyond)
    out = {"sim": sim, "rate": RATES[sim], "path": path, "wind": WIND_SPEED if case == "wind" else None,
           "noise": (CRAZYFLOW_NOISE if sim == "crazyflow" else "mocap") if case == "noise" else None,
           "mismatch": HEAVY[sim] if case == "heavy" else None, "yaw_rate": YAW_RATE if case == "yaw_ramp" else None,
           "rest": case == "rest"}
    if sim == "rotorpy":
        import importlib

        from rotorpy.controllers.quadrotor_control import SE3Control
        qp = importlib.import_module(f"rotorpy.vehicles.{vehicle}_params").quad_params
        out["controller"] = {"name": "SE3Control", "rotorpy": _version("rotorpy"), "settings": vars(SE3Control(qp)),
                             "quad_params": qp}
    else:
        from tpv_sym.integrations import crazyflow as cfm
        out["controller"] = {"name": "stock", "crazyflow": _version("crazyflow"), "drone": cfm.drone_params(vehicle)}
    return _plain(out)


def params_sha(sim, vehicle, case, ctl, variant=None, beyond=1.5):
    """The digest of what a flight depends on (its journal row's "params_sha"): tpv_sym's Params
    (fingerprint; ``variant`` as controller_params), or for the reference controller
    reference_inputs (its settings and the path tpv_sym's envelope times; ``beyond``: the beyond
    case's factor)."""
    if ctl == "reference":
        import hashlib
        return hashlib.sha256(json.dumps(reference_inputs(sim, vehicle, case, beyond), sort_keys=True)
                              .encode()).hexdigest()[:16]
    return fingerprint(controller_params(sim, vehicle, case, ctl, variant))


def stale_flights(journal, sha_of=None) -> list:
    """The journal's flights whose row's "params_sha" is not today's, ``sha_of(job)`` (default
    params_sha of the job with the run's switches and beyond factor; None: not known, kept); rows
    without one (written before it was recorded; the reference controller's before it had one) are
    kept."""
    if sha_of is None:            # the run's for_vehicle switches (settings "switches") are part of its flights
        switches = journal.settings.get("switches") or None
        variant = (dict(switches), {}) if switches else None
        beyond = journal.settings.get("beyond_factor", 1.5)

        def sha_of(j):
            return params_sha(*j[:3], j[4], variant, beyond)
    today, out = {}, []
    for j, row in journal.rows.items():
        old = row.get("params_sha")
        if old is not None:
            if j[:3] + j[4:] not in today:
                try:
                    today[j[:3] + j[4:]] = sha_of(j)
                except Exception:         # not derivable here (a vehicle file gone, an extra missing): kept
                    today[j[:3] + j[4:]] = None
            if today[j[:3] + j[4:]] not in (None, old):
                out.append(j)
    return out


def envelope_changed(journal) -> list:
    """(job, envelope flown, today's) of the journal's rows without a digest (older journals) on a
    circle case whose recorded envelope, which timed their path, is not today's: they are kept
    (drop_stale notes them), since nothing else says what they flew."""
    from tpv_sym.integrations.rotorpy import envelope
    today, out = {}, []
    for j, row in journal.rows.items():
        old = row.get("envelope")
        if row.get("params_sha") is not None or j[2] in HOVER_CASES or not isinstance(old, (int, float)):
            continue
        if j[:3] not in today:
            try:
                today[j[:3]] = envelope(vehicle_path(*j[:3]))
            except Exception:             # not derivable here (an extra missing): nothing to say
                today[j[:3]] = None
        if today[j[:3]] is not None and not math.isclose(old, today[j[:3]], rel_tol=1e-9):
            out.append((j, float(old), today[j[:3]]))
    return out


def drop_stale(journal, todo, prog, sha_of=None) -> None:
    """--resume: the journal's flights flown with other parameters than today's code derives (a law
    changed since) are flown again when this run asks for them, so the table holds one law; one
    outside this run's flights is refused (exit 2, one line), since it would stay in the table."""
    stale = stale_flights(journal, sha_of)
    outside = [j for j in stale if j not in set(todo)]
    if outside:
        from tpv_sym.errors import ParameterError
        raise ParameterError("--resume", f"{len(outside)} flights of {str(journal.path)!r} outside this run were "
                             f"flown with other parameters than today's code derives (first: "
                             f"{' '.join(map(str, outside[0]))}): include them in this run, or fly into another --out")
    for j in stale:
        del journal.rows[j]
    if stale:
        print(f"{prog}: --resume: {len(stale)} flights were flown with other parameters than today's code derives; "
              "they are flown again", file=sys.stderr)
    moved = envelope_changed(journal) if sha_of is None else []
    if moved:
        j, old, new = moved[0]
        print(f"{prog}: --resume: note: {len(moved)} flights without a digest (an older journal) flew a circle timed "
              f"by another envelope than today's (first: {' '.join(map(str, j))}, {old:.6g} m/s^2, today "
              f"{new:.6g}); they are kept: delete their lines to fly them again", file=sys.stderr)


RETRIED = ("timeout", "error")      # statuses of a flight that did not finish: --resume flies it again


def retry_unfinished(journal, todo, prog) -> None:
    """--resume: the journal's flights that did not finish (a timeout, an error: a hung or killed worker, a
    crash of the machine, a flight that raised) are flown again when this run asks for them, with a note
    naming how many and the first; those outside this run's flights stay in the table as they are, noted."""
    failed = [j for j, r in journal.rows.items() if str(r.get("status") or "").startswith(RETRIED)]
    wanted = set(todo)
    again, kept = [j for j in failed if j in wanted], [j for j in failed if j not in wanted]
    if again:
        j = again[0]
        print(f"{prog}: --resume: {len(again)} flights of the journal did not finish (timeout or error; first: "
              f"{' '.join(map(str, j))}: {' '.join(str(journal.rows[j]['status']).split())[:80]}); they are flown "
              "again", file=sys.stderr)
    for j in again:
        del journal.rows[j]
    if kept:
        print(f"{prog}: --resume: note: {len(kept)} flights that did not finish are outside this run's selection "
              f"({'first: ' + ' '.join(map(str, kept[0]))}); they stay in the table as they are", file=sys.stderr)


def run_job(job, t_final, beyond=1.5, time_scaling="auto", variant=None):
    """Fly one job; a flight that raises is a row with status 'error: ...'.  ``variant``: tpv_sym's
    parameters changed as controller_params says.  The row records the digest of what it flew
    ("params_sha": params_sha)."""
    sim, v, case, seed, ctl = job
    fn = fly_rotorpy if sim == "rotorpy" else fly_crazyflow
    row = dict(zip(KEY, job))
    t0 = time.monotonic()
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            m, st, env = fn(v, case, seed, ctl, t_final, beyond, time_scaling, variant)
    except Exception as e:                                  # a flight that cannot run is a row, not a crash
        row["status"] = f"error: {type(e).__name__}: {' '.join(str(e).split())[:120]}"
    else:
        row.update(status=st, envelope=env, **{k: m.get(k) for k in METRICS})
    row["wall_s"] = time.monotonic() - t0
    try:
        sha = params_sha(sim, v, case, ctl, variant, beyond)
    except Exception:                     # parameters that cannot be derived: the row's error says why
        sha = None
    if sha is not None:
        row["params_sha"] = sha
    return row


# ---------------------------------------------------------------- running: workers, timeouts, the journal

def _worker(conn, t_final, flight, options, parent_pid=None):
    """A worker process: say it is ready, then fly the jobs it is sent until it is sent None.  It never
    outlives the run (tpv_sym.studies.batch.worker_init: SIGINT left to the parent, SIGKILL when the
    parent dies, also by SIGKILL), so a killed run leaves no flight going on behind it."""
    os.environ.setdefault("SCIPY_ARRAY_API", "1")
    if parent_pid is not None:
        from tpv_sym.studies.batch import worker_init
        worker_init(parent_pid)
    conn.send("ready")
    while True:
        job = conn.recv()
        if job is None:
            return
        conn.send(flight(tuple(job), t_final, **options))


def run_jobs(todo, t_final, workers, timeout, on_row, flight=run_job, context="spawn", options=None):
    """Fly ``todo`` in ``workers`` processes; ``on_row(row)`` is called as each flight ends.  A
    flight running longer than ``timeout`` s (from when its worker was sent it), or whose process
    dies, is a row with status 'timeout: ...' / 'error: worker died ...', and its worker is
    replaced.  ``options``: keyword arguments of ``flight`` besides the job and t_final."""
    import multiprocessing as mp
    from multiprocessing.connection import wait
    ctx = mp.get_context(context)
    queue, slots = list(todo), []

    def start():
        parent, child = ctx.Pipe()
        p = ctx.Process(target=_worker, args=(child, t_final, flight, options or {}, os.getpid()), daemon=True)
        p.start()
        child.close()
        return {"proc": p, "conn": parent, "job": None, "t0": 0.0, "ready": False}

    def stop(slot):
        slot["proc"].kill()
        slot["proc"].join(5)
        slot["conn"].close()

    def receive(s):
        """The worker's message, or None when it died."""
        try:
            return s["conn"].recv() if s["conn"].poll() else None
        except (EOFError, OSError):
            return None

    try:
        slots = [start() for _ in range(min(workers, len(queue)))]
        while True:
            for s in slots:
                if s["ready"] and s["job"] is None and queue:
                    s["job"], s["t0"] = queue.pop(0), time.monotonic()
                    s["conn"].send(s["job"])
            live = [s for s in slots if s["job"] is not None or not s["ready"]]
            if not live:
                break
            ready = wait([s["conn"] for s in live] + [s["proc"].sentinel for s in live], timeout=1.0)
            for i, s in enumerate(slots):
                if s not in live:
                    continue
                row = None
                if s["conn"] in ready or s["proc"].sentinel in ready:
                    msg = receive(s)
                    if msg is None and not s["ready"]:
                        raise RuntimeError(f"a flight worker could not start (exit code {s['proc'].exitcode})")
                    if msg == "ready":
                        s["ready"] = True
                        continue
                    if msg is None:
                        s["proc"].join(5)
                        msg = dict(zip(KEY, s["job"]), status=f"error: worker died (exit code {s['proc'].exitcode})")
                    row = msg
                elif s["job"] is not None and time.monotonic() - s["t0"] > timeout:
                    row = dict(zip(KEY, s["job"]), status=f"timeout: stopped after {timeout:g} s")
                if row is None:
                    continue
                row.setdefault("wall_s", time.monotonic() - s["t0"])
                s["job"] = None
                if row["status"].startswith(("timeout", "error: worker died")):
                    stop(s)                                  # a hung or dead worker is replaced
                    slots[i] = start()
                on_row(row)
        for s in slots:
            s["conn"].send(None)
            s["proc"].join(10)
    finally:
        for s in slots:
            if s["proc"].is_alive():
                s["proc"].kill()


TEXT_FIELDS = ("status", "params_sha", "estimate_rising", "first_unhealthy", "health")   # a string or null


def row_error(r) -> str | None:
    """Why a journal line is not a flight (None: it is one): a JSON object with KEY's sim, vehicle,
    case, controller as strings and seed an integer (a string "1" or true would be another flight
    than seed 1, or the same: the table would hold it twice or mix it up), and TEXT_FIELDS strings
    or null (the table reads them as text)."""
    if not isinstance(r, dict):
        return f"not a JSON object with {', '.join(KEY)}"
    for k in KEY:
        v = r.get(k)
        if not (isinstance(v, int) and not isinstance(v, bool) if k == "seed" else isinstance(v, str)):
            return f"{k} must be {'an integer' if k == 'seed' else 'a string'}, got {json.dumps(v)[:40]}"
    for k in TEXT_FIELDS:
        if r.get(k) is not None and not isinstance(r[k], str):
            return f"{k} must be a string or null, got {json.dumps(r[k])[:40]}"
    return None


class Journal:
    """The flights flown so far (flight_family.jsonl): the settings on the first line, then one
    flight a line; the file is rewritten atomically after each flight, so a killed run leaves
    every finished flight readable."""

    NAME = "flight_family.jsonl"

    def __init__(self, folder, settings: dict, resume: bool):
        from pathlib import Path

        from tpv_sym.errors import ParameterError
        self.path = Path(folder) / self.NAME
        self.settings, self.rows = dict(settings), {}
        if resume and self.path.exists():
            try:
                lines = [ln for ln in self.path.read_text(encoding="utf-8").splitlines() if ln.strip()]
            except (OSError, UnicodeDecodeError) as e:       # a folder in its place, binary bytes
                raise ParameterError("--resume", f"{str(self.path)!r} cannot be read as a flight journal "
                                     f"({' '.join(str(e).split())[:120]})") from None
            try:
                first = json.loads(lines[0]) if lines else {"settings": {}}
                rows = [json.loads(ln) for ln in lines[1:]]
            except json.JSONDecodeError as e:
                raise ParameterError("--resume", f"{str(self.path)!r} is not a flight journal ({e})") from None
            if not isinstance(first, dict) or not isinstance(first.get("settings"), dict):
                # a flight as the first line (the settings line deleted) would be taken for the settings and lost
                raise ParameterError("--resume", f"{str(self.path)!r} is not a flight journal (its first line is "
                                     "not the settings, {\"settings\": {...}})")
            old = first["settings"]
            for k in ("t_final", "beyond_factor", "time_scaling"):
                if k in old and k in settings and old[k] != settings[k]:
                    raise ParameterError("--resume", f"{str(self.path)!r} was flown with {k} = {old[k]}, "
                                         f"not {settings[k]}")
            if old.get("switches", {}) != settings.get("switches", {}):
                raise ParameterError("--resume", f"{str(self.path)!r} was flown with --switches "
                                     f"{old.get('switches', {})}, not {settings.get('switches', {})}")
            line_of = {}
            for i, r in enumerate(rows, 2):     # a line that is not a flight: one line, not a traceback
                why = row_error(r)
                if why:
                    raise ParameterError("--resume", f"{str(self.path)!r} line {i} is not a flight ({why}): "
                                         f"{json.dumps(r)[:80]}")
                key = tuple(r[k] for k in KEY)
                if key in line_of:              # the journal writes each flight once: two lines are an edit
                    raise ParameterError("--resume", f"{str(self.path)!r} line {i} repeats the flight of line "
                                         f"{line_of[key]} ({' '.join(map(str, key))}): delete one of the two")
                line_of[key] = i
                self.rows[key] = r

    def done(self, job) -> bool:
        return tuple(job) in self.rows

    def add(self, row) -> None:
        self.rows[tuple(row[k] for k in KEY)] = row
        self.write()

    def write(self) -> None:
        from tpv_sym.files import atomic_write
        lines = [json.dumps({"settings": self.settings})]
        lines += [json.dumps(r, default=_json_default, allow_nan=True) for r in self.rows.values()]
        atomic_write(self.path, "\n".join(lines) + "\n")


def _json_default(x):
    if isinstance(x, (np.floating, np.integer)):
        return x.item()
    if isinstance(x, np.bool_):
        return bool(x)
    return str(x)


# ---------------------------------------------------------------- pairing, the table, the summary

def _num(x):
    try:
        x = float(x)
    except (TypeError, ValueError):
        return float("nan")
    return x


def _ratio(x, y):
    x, y = _num(x), _num(y)
    return x / y if math.isfinite(x) and math.isfinite(y) and y > 0 else float("nan")


def _short(st):
    return None if st is None else st.split(":")[0]


def unhealthy_event(row) -> tuple:
    """(health name, time [s] or None) of a journal row's first unhealthy step (first_unhealthy):
    "none" when every step was healthy, NOT_APPLICABLE for the reference controller, UNKNOWN where
    the row does not say (a flight that did not finish; a row of an older journal without the
    field nor flight_metrics' "health", which names the same first step to 0.01 s); (None, None)
    for no row."""
    if not row:
        return None, None
    if row.get("controller") == "reference":
        return NOT_APPLICABLE, None
    name = row.get("first_unhealthy")
    if isinstance(name, str):
        t = row.get("first_unhealthy_t")
        return name, float(t) if isinstance(t, (int, float)) and math.isfinite(t) else None
    h = row.get("health")                   # older rows: "ok" or "NAME at t = 0.24 s"
    if h == "ok":
        return "none", None
    if isinstance(h, str):
        name, sep, rest = h.partition(" at t = ")
        try:
            return (name, float(rest.removesuffix(" s"))) if sep and name.isidentifier() else (UNKNOWN, None)
        except ValueError:
            pass
    return UNKNOWN, None


def _event(name, t):
    return name if t is None else f"{name} at {t:.2f} s"


def pair(rows):
    """One row per (sim, vehicle, case, seed): tpv_sym next to the reference controller (and the
    paper's law where it flew)."""
    by = {}
    for r in rows:
        by.setdefault((r["sim"], r["vehicle"], r["case"], r["seed"]), {})[r["controller"]] = r
    out = []
    order = {(s, v, c): i for i, (s, v, c, _, _) in enumerate(jobs(vehicles=None, paper_cases=()))}
    for key in sorted(by, key=lambda k: (order.get(k[:3], 1e9), k)):
        d = by[key]
        a, b, p = d.get("tpv_sym", {}), d.get("reference", {}), d.get("paper", {})
        ok_a = a.get("status") == "ok"
        events = {k: unhealthy_event(r) for k, r in (("tpv", a), ("ref", b), ("paper", p))}
        # beyond the envelope the path is the measure (time scaling trades the schedule for it)
        err = "path_error_late" if key[2] == "beyond" and a.get("path_error_late") is not None \
            and b.get("path_error_late") is not None else "rms_error_late"
        out.append({"sim": key[0], "vehicle": key[1], "case": key[2], "seed": key[3],
                    "tpv_status": _short(a.get("status")), "ref_status": _short(b.get("status")),
                    "paper_status": _short(p.get("status")),
                    "error": "path" if err == "path_error_late" else "time",
                    "tpv_err_mm": 1e3 * _num(a.get(err)), "ref_err_mm": 1e3 * _num(b.get(err)),
                    "paper_err_mm": 1e3 * _num(p.get(err)),
                    "err_ratio": _ratio(a.get(err), b.get(err)) if ok_a else float("nan"),
                    "vs_paper": _ratio(a.get(err), p.get(err)),
                    "tpv_time_err_mm": 1e3 * _num(a.get("rms_error_late")),
                    "ref_time_err_mm": 1e3 * _num(b.get("rms_error_late")),
                    "tpv_path_mm": 1e3 * _num(a.get("path_error_late")),
                    "ref_path_mm": 1e3 * _num(b.get("path_error_late")), "lag_s": _num(a.get("lag_end")),
                    "tpv_rotor_sat": _num(a.get("rotor_saturation_late")),
                    "ref_rotor_sat": _num(b.get("rotor_saturation_late")),
                    "tpv_sat_run_s": _num(a.get("saturated_run_s")),
                    "tpv_cmd_rate": _num(a.get("command_rate")), "ref_cmd_rate": _num(b.get("command_rate")),
                    "cmd_rate_ratio": _ratio(a.get("command_rate_mean"), b.get("command_rate_mean")),
                    "estimates_max": _num(a.get("estimates_max")), "estimates_drift": _num(a.get("estimates_drift")),
                    "estimates_growing": a.get("estimates_growing"), "estimate_rising": a.get("estimate_rising"),
                    "estimate_bound_fraction": _num(a.get("estimate_bound_fraction")),
                    "paper_estimates_max": _num(p.get("estimates_max")),
                    "saturated": _num(a.get("saturated_fraction")), "hold": _num(a.get("hold_fraction")),
                    "envelope": _num(a.get("envelope")),
                    **{f"{k}_first_unhealthy": ev[0] for k, ev in events.items()},
                    **{f"{k}_first_unhealthy_t": ev[1] for k, ev in events.items() if k != "ref"},
                    "tpv_detail": a.get("status"), "ref_detail": b.get("status")})
    return out


COLUMNS = ["sim", "vehicle", "case", "seed", "tpv_status", "ref_status", "paper_status", "error", "tpv_err_mm",
           "ref_err_mm", "paper_err_mm", "err_ratio", "tpv_time_err_mm", "ref_time_err_mm", "tpv_path_mm", "ref_path_mm",
           "lag_s", "vs_paper", "tpv_rotor_sat", "ref_rotor_sat", "tpv_sat_run_s", "tpv_cmd_rate",
           "ref_cmd_rate", "cmd_rate_ratio", "estimates_max", "estimates_drift", "estimates_growing",
           "estimate_rising", "estimate_bound_fraction", "paper_estimates_max", "saturated",
           "hold", "envelope", "tpv_first_unhealthy", "tpv_first_unhealthy_t", "paper_first_unhealthy",
           "paper_first_unhealthy_t", "ref_first_unhealthy", "tpv_detail", "ref_detail"]


def _fmt(v):
    if v is None:
        return ""
    if isinstance(v, float):
        if not math.isfinite(v):
            return "-"
        return f"{v:.3g}" if abs(v) < 1e4 else f"{v:.2e}"
    return str(v)


def _span(vals):
    vals = [v for v in vals if isinstance(v, float) and math.isfinite(v)]
    if not vals:
        return "-"
    lo, hi = min(vals), max(vals)
    return _fmt(lo) if _fmt(lo) == _fmt(hi) else f"{_fmt(lo)}–{_fmt(hi)}"


def _worst(vals):
    vals = [v for v in vals if isinstance(v, float) and math.isfinite(v)]
    return max(vals) if vals else float("nan")


def _statuses(sts):
    sts = [s or "not flown" for s in sts]
    if all(s == "ok" for s in sts):
        return "ok"
    return ", ".join(f"{s} {sts.count(s)}/{len(sts)}" for s in dict.fromkeys(sts))


def by_case(paired):
    """The paired rows grouped per (sim, vehicle, case), seeds in order."""
    g = {}
    for r in paired:
        g.setdefault((r["sim"], r["vehicle"], r["case"]), []).append(r)
    return g


def markdown(paired):
    """The table per case over its seeds: statuses, the span of the errors over the seeds, the
    worst ratios, saturation, estimates, and the paper's law where it flew."""
    head = ["sim", "vehicle", "case", "seeds", "tpv_sym", "ref.", "tpv_sym err [mm]", "ref. err [mm]", "ratio (worst)",
            "rotor sat. late tpv/ref (worst)", "cmd rate ratio (worst)", "max estimate", "est. drift (last quarter)",
            "saturated", "hold", "paper's law: status, err [mm]", "first unhealthy step (tpv_sym; paper's law)"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for (sim, v, c), rs in by_case([r for r in paired if r["tpv_status"] is not None]).items():
        paper = ""
        ps = [r for r in rs if r["paper_status"]]
        if ps:
            paper = f"{_statuses([r['paper_status'] for r in ps])}, {_span([r['paper_err_mm'] for r in ps])}" + (
                f" (seed {','.join(str(r['seed']) for r in ps)})" if len(ps) < len(rs) else "")
        if any(r["error"] == "path" for r in rs):
            c = f"{c} (path error; lag {_span([r['lag_s'] for r in rs])} s)"
        lines.append("| " + " | ".join([
            sim, v, c, ",".join(str(r["seed"]) for r in rs), _statuses([r["tpv_status"] for r in rs]),
            _statuses([r["ref_status"] for r in rs]), _span([r["tpv_err_mm"] for r in rs]),
            _span([r["ref_err_mm"] for r in rs]), _fmt(_worst([r["err_ratio"] for r in rs])),
            f"{_fmt(_worst([r['tpv_rotor_sat'] for r in rs]))} / {_fmt(_worst([r['ref_rotor_sat'] for r in rs]))}",
            _fmt(_worst([r["cmd_rate_ratio"] for r in rs])), _fmt(_worst([r["estimates_max"] for r in rs])),
            _drift_cell(rs), _fmt(_worst([r["saturated"] for r in rs])),
            _fmt(_worst([r["hold"] for r in rs])), paper, _events_cell(rs)]) + " |")
    return "\n".join(lines)


def _events(rs, who):
    """The first unhealthy steps of ``who`` (tpv, paper) over the seeds of a case: one text where
    they agree, else per seed."""
    ev = [(r["seed"], r[f"{who}_first_unhealthy"], r[f"{who}_first_unhealthy_t"]) for r in rs
          if r[f"{who}_first_unhealthy"] is not None]
    texts = [_event(n, t) for _, n, t in ev]
    if len(set(texts)) <= 1:                # the same on every seed it flew (the status cell names the seeds)
        return texts[0] if texts else ""
    return ", ".join(f"seed {seed}: {x}" for (seed, _, _), x in zip(ev, texts))


def _events_cell(rs):
    """The table's cell: tpv_sym's first unhealthy steps, then the paper's law's where it flew."""
    paper = _events(rs, "paper")
    return _events(rs, "tpv") + (f"; paper's law: {paper}" if paper else "")


def _recovered(paired, who):
    """The paired rows where ``who`` ended ok after an unhealthy step (the status judges the end)."""
    return [r for r in paired if r[f"{who}_status"] == "ok"
            and r[f"{who}_first_unhealthy"] not in (None, "none", UNKNOWN, NOT_APPLICABLE)]


def _recovered_text(rs, who):
    return ", ".join(f"{r['vehicle']} {r['case']} seed {r['seed']}: "
                     f"{_event(r[who + '_first_unhealthy'], r[who + '_first_unhealthy_t'])}" for r in rs[:6]) + (
        f" and {len(rs) - 6} more" if len(rs) > 6 else "")


def _toward_bound(r) -> bool:
    """A growing estimate that its projection bounds (rising_estimate found its bound)."""
    f = r.get("estimate_bound_fraction")
    return r.get("estimate_rising") in BOUNDS and isinstance(f, float) and math.isfinite(f)


def _count(names) -> dict:
    out = {}
    for n in names:
        out[n] = out.get(n, 0) + 1
    return out


def _drift_cell(rs):
    """The worst drift, and which estimate rises (and how near its bound it ends) where one grows."""
    cell = _fmt(_worst([r["estimates_drift"] for r in rs]))
    up = [r for r in rs if r.get("estimates_growing")]
    if up:
        names = sorted({r.get("estimate_rising") or "?" for r in up})
        fr = [r["estimate_bound_fraction"] for r in up if _toward_bound(r)]
        cell += f" ({', '.join(names)}" + (f" at {_fmt(max(fr))} of its bound" if fr else "") + ")"
    return cell


def criteria(paired, factor=FACTOR):
    """Each condition of the flight-grade criterion: (name, met, what was measured), over the cases
    tpv_sym has flown (the others are the summary's INCOMPLETE line)."""
    paired = [r for r in paired if r["tpv_status"] is not None]
    n = len(paired)
    tpv = [r["tpv_status"] for r in paired]
    counts = {s: tpv.count(s) for s in FAILED}
    missing = tpv.count(None)
    rec = _recovered(paired, "tpv")
    unknown = sum(r["tpv_first_unhealthy"] == UNKNOWN for r in paired if r["tpv_status"] == "ok")
    out = [("no crash, fly-away or unhealthy end", n > 0 and not any(counts.values()) and not missing,
            f"{n} paired flights: tpv_sym ok on {tpv.count('ok')}; "
            + ", ".join(f"{k} {v}" for k, v in counts.items()) + (f", not flown {missing}" if missing else "")
            + f" (reference not ok on {sum(r['ref_status'] != 'ok' for r in paired)})"
            + f"; ok at the end after an unhealthy step (recovered) on {len(rec)}"
            + (f" ({_recovered_text(rec, 'tpv')})" if rec else "")
            + (f"; first unhealthy step not recorded on {unknown}" if unknown else ""))]
    both = [r for r in paired if r["ref_status"] == "ok"]
    ratios = [r["err_ratio"] for r in both if math.isfinite(r["err_ratio"])]
    lost = len(both) - len(ratios)                        # tpv_sym failed where the reference flew
    wins = sum(x <= 1 for x in ratios)
    worst = max(ratios) if ratios else float("nan")
    above = sum(x > factor for x in ratios) + lost
    small = sum(r["err_ratio"] > factor and r["tpv_err_mm"] < 10 for r in both)
    most = len(both) > 0 and wins > len(both) / 2
    out.append((f"error after the transient at most the reference's on most cases, within {factor:g}x on all",
                most and above == 0,
                f"at most the reference's on {wins}/{len(both)} (where the reference flew ok); ratio median "
                f"{_fmt(float(np.median(ratios))) if ratios else '-'}, worst {_fmt(worst)}; above {factor:g}x on "
                f"{above}" + (f" ({lost} of them tpv_sym not ok)" if lost else "")
                + f"; of those above {factor:g}x, tpv_sym under 1 cm on {small}"))
    est = [r["estimates_max"] for r in paired if not math.isnan(r["estimates_max"])]     # nan: not flown
    finite = all(math.isfinite(x) for x in est)
    gr = [r for r in paired if r["estimates_growing"] is not None]
    growing = [r for r in gr if r["estimates_growing"]]
    toward = [r for r in growing if _toward_bound(r)]
    unbounded = len(growing) - len(toward)
    out.append(("estimates stay bounded (one rising towards its projection bound counts as bounded: it cannot pass it)",
                (bool(est) and finite and unbounded == 0) if gr or not finite else None,
                f"largest |estimate| {_fmt(max(est) if est and finite else float('inf'))}"
                f"{'' if finite else ' (non-finite on ' + str(sum(not math.isfinite(x) for x in est)) + ')'}; "
                f"still growing at the end (up by more than {DRIFT:.0%} over the last quarter of the flight, "
                f"not slowing down) on {len(growing)}/{len(gr)}: towards its projection bound on {len(toward)}"
                + (" (" + ", ".join(f"{k} {v}" for k, v in _count(r["estimate_rising"] for r in toward).items())
                   + f"; at the end at {_span([r['estimate_bound_fraction'] for r in toward])} of the bound)"
                   if toward else "")
                + f", without a bound on {unbounded}"
                + (" (" + ", ".join(f"{k} {v}" for k, v in _count(r.get("estimate_rising") or "not recorded"
                                                                  for r in growing if not _toward_bound(r)).items())
                   + ")" if unbounded else "")))
    sat = [r for r in paired if math.isfinite(r["tpv_rotor_sat"])]
    pers = [r for r in sat if r["tpv_rotor_sat"] > SATURATED_LATE or r["tpv_sat_run_s"] > SATURATED_RUN]
    out.append(("rotors not persistently saturated", bool(sat) and not pers,
                f"rotor at a limit after the transient: median {_fmt(float(np.median([r['tpv_rotor_sat'] for r in sat])) if sat else float('nan'))}, "
                f"worst {_fmt(max((r['tpv_rotor_sat'] for r in sat), default=float('nan')))}; on more than "
                f"{SATURATED_LATE:g} of the samples or for more than {SATURATED_RUN:g} s at a stretch on "
                f"{len(pers)}/{len(sat)} (reference: {sum(r['ref_rotor_sat'] > SATURATED_LATE for r in paired if math.isfinite(r['ref_rotor_sat']))})"))
    cmd = [r["cmd_rate_ratio"] for r in paired if math.isfinite(r["cmd_rate_ratio"])]
    out.append((f"command smoothness within {factor:g}x of the reference's", bool(cmd) and max(cmd) <= factor,
                f"mean rotor-command rate ratio: median {_fmt(float(np.median(cmd))) if cmd else '-'}, worst "
                f"{_fmt(max(cmd) if cmd else float('nan'))}; above {factor:g}x on {sum(x > factor for x in cmd)}/{len(cmd)}"))
    vp = [r for r in paired if r["paper_status"] is not None]
    if vp:
        ratios = [r["vs_paper"] for r in vp if math.isfinite(r["vs_paper"])]
        out.append(("(the variants against the paper's law on the same draws)", None,
                    f"{len(vp)} flights: paper's law not ok on {sum(r['paper_status'] != 'ok' for r in vp)}, "
                    f"tpv_sym not ok on {sum(r['tpv_status'] != 'ok' for r in vp)}; tpv_sym's error over the paper "
                    f"law's: median {_fmt(float(np.median(ratios))) if ratios else '-'}, at most 1 on "
                    f"{sum(x <= 1 for x in ratios)}/{len(ratios)}; largest estimate "
                    f"{_fmt(_worst([r['paper_estimates_max'] for r in vp]))} (paper) against "
                    f"{_fmt(_worst([r['estimates_max'] for r in vp]))}; paper's law ok at the end after an "
                    f"unhealthy step on {len(_recovered(vp, 'paper'))}"
                    + (f" ({_recovered_text(_recovered(vp, 'paper'), 'paper')})" if _recovered(vp, "paper") else "")))
    return out


def missing(rows, expected) -> list:
    """The (sim, vehicle, case) of the expected flights that have no row."""
    have = {tuple(r[k] for k in KEY) for r in rows}
    return sorted({j[:3] for j in expected if tuple(j) not in have})


def summary(rows, factor=FACTOR, expected=None):
    """The criteria, one line each; the cases not (yet) flown first."""
    paired, lines = pair(rows), []
    gone = missing(rows, expected or ())
    if gone:
        n = len(set(map(tuple, expected)) - {tuple(r[k] for k in KEY) for r in rows})
        lines.append(f"- INCOMPLETE: no row yet for {n} flights, of the cases " + ", ".join("/".join(g) for g in gone[:12])
                     + (f" and {len(gone) - 12} more" if len(gone) > 12 else ""))
    for name, met, text in criteria(paired, factor):
        mark = "" if met is None else ("met: " if met else "NOT met: ")
        lines.append(f"- {name}: {mark}{text}")
    return "\n".join(lines)


OUTPUTS = ("flight_family.jsonl", "flight_family.csv", "flight_family.md")     # what a run writes under --out


def write_outputs(folder, rows, factor=FACTOR, expected=None):
    from tpv_sym.files import atomic_write
    paired = pair(rows)
    buf = io.StringIO()
    w = csv.DictWriter(buf, COLUMNS, extrasaction="ignore")
    w.writeheader()
    w.writerows({k: _fmt(v) if isinstance(v, float) else v for k, v in r.items()} for r in paired)
    atomic_write(folder / "flight_family.csv", buf.getvalue())
    text = markdown(paired) + "\n\n" + summary(rows, factor, expected) + "\n"
    atomic_write(folder / "flight_family.md", text)
    return text


# ---------------------------------------------------------------- the command line

def _list(text, allowed, option):
    items = [x.strip() for x in text.split(",") if x.strip()]
    bad = [x for x in items if x not in allowed]
    if bad or not items:
        raise SystemExit(f"flight_family: {option}: {', '.join(bad) or 'empty'} not among {', '.join(allowed)}")
    return items


SWITCHES = ("integral_action", "integral_gate", "theta_gate", "gate_floor", "theta_clip", "estimate_bounds", "pole_lag_margin", "pair_damping",
            "yaw_axis_gains")          # Params.for_vehicle's switches --switches may set
_ON_OFF = {"on": True, "off": False}


def _switches(text):
    """--switches NAME=on|off,...: for_vehicle switches of tpv_sym's flights (SWITCHES), as a dict."""
    out = {}
    for item in (x.strip() for x in text.split(",") if x.strip()):
        name, _, value = item.partition("=")
        if name not in SWITCHES or value not in _ON_OFF or name in out:
            raise SystemExit(f"flight_family: --switches: {item!r} is not NAME=on|off with NAME one of "
                             f"{', '.join(SWITCHES)} (each once)")
        out[name] = _ON_OFF[value]
    return out


def parse(argv=None):
    """The options, checked: a bad one is one line on stderr and exit status 2."""
    class Parser(argparse.ArgumentParser):
        def error(self, message):
            print(f"flight_family: {message}", file=sys.stderr)
            raise SystemExit(2)

    ap = Parser(description=__doc__.splitlines()[0], allow_abbrev=False)
    ap.add_argument("--out", default="out")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--sims", default=",".join(SIMS))
    ap.add_argument("--cases", default=",".join(CASES))
    ap.add_argument("--vehicles", default=None, help="a subset of the vehicle files (default: all)")
    ap.add_argument("--seeds", default=",".join(map(str, SEEDS)))
    ap.add_argument("--paper-cases", default=",".join(PAPER_CASES),
                    help="cases the paper's law (variants off) also flies; 'none' for none")
    ap.add_argument("--paper-seeds", default=None, help="seeds the paper's law flies (default: the first of --seeds)")
    ap.add_argument("--controllers", default=",".join(CONTROLLERS),
                    help="which controllers fly (e.g. tpv_sym alone after a change of the law, with --resume)")
    ap.add_argument("--beyond-factor", type=float, default=1.5, help="the beyond case's circle, times the envelope")
    ap.add_argument("--time-scaling", default="auto", choices=sorted(TIME_SCALING),
                    help="tpv_sym's time scaling: auto (fly()'s default), on, off")
    ap.add_argument("--t-final", type=float, default=10.0)
    ap.add_argument("--timeout", type=float, default=None, help="s per flight (default 60 t_final)")
    ap.add_argument("--factor", type=float, default=FACTOR, help="the 'small factor' of the criterion")
    ap.add_argument("--resume", action="store_true", help="keep the flights in OUT/flight_family.jsonl, fly the rest")
    ap.add_argument("--dry-run", action="store_true", help="print the flights that would be flown, fly none")
    ap.add_argument("--quick", action="store_true", help="one vehicle per simulator, one seed, 4 s flights")
    ap.add_argument("--switches", default="", help="for_vehicle switches of tpv_sym's flights, NAME=on|off,... "
                    "(e.g. theta_gate=on; the journal records them)")
    a = ap.parse_args(argv)
    try:
        a.sims = _list(a.sims, SIMS, "--sims")
        a.cases = _list(a.cases, CASES, "--cases")
        a.vehicles = None if a.vehicles is None else _list(a.vehicles, ROTORPY_VEHICLES + CRAZYFLOW_DRONES, "--vehicles")
        a.paper_cases = [] if a.paper_cases == "none" else _list(a.paper_cases, CASES, "--paper-cases")
        a.controllers = _list(a.controllers, CONTROLLERS, "--controllers")
        a.switches = _switches(a.switches)
        try:
            a.seeds = [int(s) for s in a.seeds.split(",")]
        except ValueError:
            raise SystemExit(f"flight_family: --seeds: {a.seeds!r} is not a comma-separated list of integers") from None
        if len(set(a.seeds)) != len(a.seeds) or any(s < 0 for s in a.seeds):
            raise SystemExit(f"flight_family: --seeds: {a.seeds} must be distinct integers >= 0")
        try:
            a.paper_seeds = a.seeds[:1] if a.paper_seeds is None else [int(s) for s in a.paper_seeds.split(",")]
        except ValueError:
            raise SystemExit(f"flight_family: --paper-seeds: {a.paper_seeds!r} is not a comma-separated list of "
                             "integers") from None
        if not set(a.paper_seeds) <= set(a.seeds):
            raise SystemExit(f"flight_family: --paper-seeds: {a.paper_seeds} must be among --seeds {a.seeds}")
    except SystemExit as e:
        print(e.code, file=sys.stderr)
        raise SystemExit(2) from None
    if a.quick:
        a.vehicles, a.seeds, a.t_final = ["crazyflie", "cf21B_500"], a.seeds[:1], min(a.t_final, 4.0)
        a.paper_seeds = a.paper_seeds[:1]
    for name, ok in (("--workers", a.workers >= 1), ("--t-final", math.isfinite(a.t_final) and 0 < a.t_final <= MAX_T_FINAL),
                     ("--factor", math.isfinite(a.factor) and a.factor >= 1),
                     ("--beyond-factor", 0 < a.beyond_factor <= MAX_BEYOND_FACTOR),    # NaN fails both
                     ("--timeout", a.timeout is None or (math.isfinite(a.timeout) and a.timeout > 0))):
        if not ok:
            print(f"flight_family: {name}: {getattr(a, name[2:].replace('-', '_'))} is out of range", file=sys.stderr)
            raise SystemExit(2)
    if a.timeout is None:
        a.timeout = 60.0 * a.t_final
    return a


def main(argv=None) -> int:
    a = parse(argv)
    from tpv_sym import interrupt
    interrupt.install()              # SIGTERM, SIGHUP as SIGINT: the flights flown are kept; a second signal exits
    todo = flying_order([j for j in jobs(a.sims, a.cases, a.seeds, a.vehicles, a.paper_cases, a.paper_seeds)
                         if j[4] in a.controllers], a.seeds)
    from pathlib import Path

    from tpv_sym.errors import ParameterError
    from tpv_sym.files import check_output_dir
    settings = {"t_final": a.t_final, "beyond_factor": a.beyond_factor, "time_scaling": a.time_scaling}
    if a.switches:
        settings["switches"] = a.switches
    try:
        out = Path(a.out) if a.dry_run else check_output_dir(a.out, "--out", files=OUTPUTS)
        journal = Journal(out, settings, a.resume)
        drop_stale(journal, todo, "flight_family")
        retry_unfinished(journal, todo, "flight_family")
    except ParameterError as e:
        print(f"flight_family: {e}", file=sys.stderr)
        return 2
    rest = [j for j in todo if not journal.done(j)]
    expected = set(todo) | set(journal.rows)
    if a.dry_run:
        for j in rest:
            print(" ".join(map(str, j)))
        print(f"{len(rest)} flights to fly ({len(todo) - len(rest)} of {len(todo)} already in the journal)")
        return 0
    journal.write()
    t0, n = time.monotonic(), len(rest)
    from tpv_sym.studies.batch import cap_workers
    workers, note = cap_workers(a.workers, max(1, n))         # at most one per flight and per usable CPU
    if note:
        print(f"flight_family: {note}", file=sys.stderr)

    def on_row(row):
        journal.add(row)
        write_outputs(out, list(journal.rows.values()), a.factor, expected)
        k = n - sum(1 for j in rest if not journal.done(j))
        print(f"[{k}/{n} {time.monotonic() - t0:.0f} s] {' '.join(map(str, (row[x] for x in KEY)))}: {row['status']}"
              f" ({row.get('wall_s', 0):.0f} s)", flush=True)

    options = {"beyond": a.beyond_factor, "time_scaling": a.time_scaling}
    if a.switches:
        options["variant"] = (a.switches, {})
    try:
        run_jobs(rest, a.t_final, workers, a.timeout, on_row, flight=run_job, options=options)
    except KeyboardInterrupt as e:                  # SIGINT, or SIGTERM/SIGHUP as tpv_sym.interrupt's Terminated
        journal.write()                             # the file holds what memory holds (a signal mid-write)
        print(f"flight_family: interrupted; {len(journal.rows)} flights kept in {journal.path} (--resume)",
              file=sys.stderr)
        return 128 + getattr(e, "signum", 2)
    print(write_outputs(out, list(journal.rows.values()), a.factor, expected))
    return 0


if __name__ == "__main__":
    sys.exit(main())
