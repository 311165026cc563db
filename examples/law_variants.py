"""The robustness variants of the adaptive laws against the paper's law on the same draws.

    python examples/law_variants.py heading  [--rate 0.5] [--t-final 30]
    python examples/law_variants.py endurance [--hours 3] [--seeds 0-2]
    python examples/law_variants.py noise    [--vehicle crazyflie|hummingbird|section5] [--t-final 120] [--seeds 9]
    python examples/law_variants.py drag     [--t-final 30] [--section5-drag 3] [--crazyflie-drag 1,2]

Every flight is the sampled controller at 100 Hz (zero-order hold, tpv_sym.model.sampled)
against the plant (1) integrated by RK4 (tpv_sym.model.flight_loop), from the Section 5
initial-condition draws (tpv_sym.sim.run.initial_state(seed)) unless said otherwise.

heading    hover at the origin with psi_d = rate t, the state quaternion reported with
           eta >= 0: the yaw extension with its heading wrap (the law) against the same
           flight with psi_d wrapped to (-pi, pi] by the caller and against the heading error
           the unwrapped psi_d gives; max |heading error| after 5 s.
endurance  Section 5 (helix, b(t), d(t)) for hours: the paper's law against the variants
           (params.variants.robust_adaptation); min kappa1, kappa2 and the time kappa first
           reaches 0 (health kappa1_zero / kappa2_zero).
noise      additive measurement noise (position 1 cm, velocity 5 cm/s, attitude 0.01 rad, body
           rate 0.05 rad/s, Gaussian, fresh per sample, the same draws for both laws) on
           RotorPy's Crazyflie or Hummingbird parameters (200 Hz, 0.5 m circle) or Section 5
           (1 kHz): the paper's adaptive laws against the sigma-modification (forgetting time
           20 s), the projections of the estimates (for_vehicle's default) and the noise-aware
           derivation (for_vehicle(noise=..., max_moment=...): bandwidths and dead-zones);
           mu1_hat, vartheta1_hat, vartheta2_hat, RMS position error and the spread of the
           body rate over the second half.
drag       hover at the origin under a constant b = (drag, 0, 0) m/s^2 beyond um1 (Section 5 at
           1 kHz, and RotorPy's Crazyflie parameters through Params.for_vehicle at 200 Hz): the
           paper's law against the integral action (variant lambda_b); position error.
Prints a Markdown table.
"""
from __future__ import annotations

import argparse
import sys
import time

import casadi as ca
import numpy as np

from tpv_sym.layout import NX, XC
from tpv_sym.model.disturbances import Disturbance, section5
from tpv_sym.model.flight_loop import NNOISE, flight_chunk
from tpv_sym.model.reference import Reference, helix
from tpv_sym.params import Params
from tpv_sym.params.variants import LEAK_TIME, kappa_floors, robust_adaptation
from tpv_sym.scenario import initial_state

RATE = 100.0
CHUNK = 1000
NOISE_STD = np.r_[[0.01] * 3, [0.05] * 3, [0.01] * 3, [0.05] * 3]


def fly(params, reference, disturbance, x0, t_final, noise_std=None, seed=0, qw_positive=True, rate=RATE,
        stop_on_fault=False, keep_every=1):
    """A sampled flight; returns a dict of the per-sample arrays t, x, xc, health, heading_error
    (every ``keep_every``-th sample, and the chunk of the first fault whole; with
    ``stop_on_fault`` the flight ends with the chunk of the first unhealthy step)."""
    key = (id(reference), id(disturbance))
    if key not in _CHUNKS:
        _CHUNKS[key] = flight_chunk(reference, disturbance, CHUNK)
    F = _CHUNKS[key]
    rng = np.random.default_rng(seed)
    n_chunks = int(np.ceil(t_final * rate / CHUNK))
    z = np.r_[x0, params.xc0(), 0.0]
    par, pp = params.controller_vector(), params.plant_vector()
    out = {k: [] for k in ("z", "health", "heading_error")}
    for _ in range(n_chunks):
        noise = np.zeros((NNOISE, CHUNK)) if noise_std is None else rng.normal(size=(NNOISE, CHUNK)) * noise_std[:, None]
        zs, h, e = F(z, noise, par, pp, 1.0 / rate, float(qw_positive))
        zs = np.array(zs)
        z = zs[:, -1]
        h, e = np.array(h).ravel(), np.array(e).ravel()
        k = 1 if np.any(h != 0) else keep_every
        out["z"].append(zs.T[k - 1::k])
        out["health"].append(h[k - 1::k])
        out["heading_error"].append(e[k - 1::k])
        if stop_on_fault and np.any(h != 0):
            break
    Z = np.vstack(out["z"])
    return {"t": Z[:, -1], "x": Z[:, :NX], "xc": Z[:, NX:-1], "health": np.concatenate(out["health"]),
            "heading_error": np.concatenate(out["heading_error"])}


_CHUNKS: dict = {}


def first_fault(r):
    bad = np.nonzero(r["health"] != 0)[0]
    return (float(r["t"][bad[0]]), int(r["health"][bad[0]])) if bad.size else (None, 0)


def _seeds(text):
    a, _, b = text.partition("-")
    return list(range(int(a), int(b or a) + 1))


def _zero():
    return Disturbance.from_callable(lambda t: ca.vertcat(0 * t, 0, 0), lambda t: ca.vertcat(0 * t, 0, 0), "none")


def _hover_x0():
    x0 = np.zeros(NX)
    x0[9] = 1.0
    return x0


def heading(args):
    P = Params(yaw_tracking=1)
    wrapped = Reference.from_callable(lambda t: ca.vertcat(0 * t, 0, 0), "hover",
                                      psi_d=lambda t: ca.atan2(ca.sin(args.rate * t), ca.cos(args.rate * t)))
    ramp = Reference.from_callable(lambda t: ca.vertcat(0 * t, 0, 0), "hover", psi_d=lambda t: args.rate * t)
    dist = _zero()
    print(f"hover, psi_d = {args.rate:g} t rad, {args.t_final:g} s at {RATE:g} Hz, state quaternion with eta >= 0\n")
    print("| psi_d given as | max |heading error|, t >= 5 s [rad] | max ||p~|| [m] | health |")
    print("|---|---|---|---|")
    for name, ref in (("rate t (ramp past pi)", ramp), ("rate t wrapped to (-pi, pi]", wrapped)):
        r = fly(P, ref, dist, _hover_x0(), args.t_final)
        late = r["t"] >= 5
        pt = np.linalg.norm(r["x"][:, 0:3], axis=1)
        print(f"| {name} | {np.abs(r['heading_error'][late]).max():.4g} | {pt.max():.3g} | "
              f"{first_fault(r)[1] or 'ok'} |")


def endurance(args):
    ref, dist = helix(), section5()
    t_final = args.hours * 3600
    print(f"Section 5 (helix, b(t), d(t)), {args.hours:g} h at {args.rate:g} Hz, lambda1 x {args.lambda_scale:g}, "
          f"lambda2 x {args.lambda_scale:g}; the variant is the kappa leaks only (floor kappa(0)/2)\n")
    print("| seed | law | kappa1_zero/kappa2_zero at [s] | min kappa1 | min kappa2 | guaranteed floor | "
          "RMS ||p~||, last hour flown [m] | CPU [s] |")
    print("|---|---|---|---|---|---|---|---|")
    for seed in args.seeds:
        base = Params().replace(lambda1=Params().lambda1 * args.lambda_scale,
                                lambda2=Params().lambda2 * args.lambda_scale)
        for name, P in (("paper", base), ("kappa leaks", robust_adaptation(base, leak_time=None))):
            c0 = time.process_time()
            r = fly(P, ref, dist, initial_state(seed), t_final, rate=args.rate, stop_on_fault=True, keep_every=100)
            cpu = time.process_time() - c0
            tf, code = first_fault(r)
            k1, k2 = r["xc"][:, XC.index("kappa1")], r["xc"][:, XC.index("kappa2")]
            last = r["t"] >= r["t"][-1] - min(3600, r["t"][-1] / 2)
            err = np.linalg.norm(r["x"][:, 0:3] - _ref_positions(ref, r["t"]), axis=1)
            fl = kappa_floors(P)
            fault = f"{tf:.0f} ({'kappa1' if code == 1 else 'kappa2' if code == 2 else code})" if tf else "never"
            print(f"| {seed} | {name} | {fault} | {k1.min():.4g} | {k2.min():.4g} | "
                  f"{'–' if fl[0] == -np.inf else f'{fl[0]:.3g}, {fl[1]:.3g}'} | "
                  f"{np.sqrt(np.mean(err[last] ** 2)):.3g} | {cpu:.0f} |")


def _ref_positions(ref, times):
    """p_d at the given times (in chunks: the map of a long horizon)."""
    out = []
    for i in range(0, len(times), 100000):
        out.append(ref.evaluate(times[i:i + 100000])[:, 0:3])
    return np.vstack(out)


def noise(args):
    if args.vehicle in ("crazyflie", "hummingbird"):
        import importlib

        from tpv_sym.integrations.rotorpy import max_moment, vehicle_params
        quad = importlib.import_module(f"rotorpy.vehicles.{args.vehicle}_params").quad_params
        ref = Reference.from_callable(lambda t: ca.vertcat(0.5 * ca.sin(t), 0.5 * ca.cos(t) - 0.5, 0 * t), "circle")
        dist, rate = _zero(), 200.0
        sig = dict(zip(("position", "velocity", "attitude", "rate"), NOISE_STD[[0, 3, 6, 9]]))
        off = dict(estimate_bounds=False)
        laws = (("paper's adaptive laws", vehicle_params(quad, rate, **off)),
                ("sigma-modification (20 s)", vehicle_params(quad, rate, leak_time=LEAK_TIME, **off)),
                ("projections (default)", vehicle_params(quad, rate)),
                ("noise-aware (noise=...)", vehicle_params(quad, rate, noise=sig, max_moment=max_moment(quad))))
        x0s = {seed: _hover_x0() for seed in args.seeds}
        what = (f"RotorPy's {args.vehicle} parameters (Params.for_vehicle), 0.5 m circle at 1 rad/s, no "
                "disturbance")
    else:
        ref, dist, rate = helix(), section5(), 1000.0
        laws = (("paper", Params()), ("sigma-modification", robust_adaptation(Params(), kappa_floor=None)))
        x0s = {seed: initial_state(seed) for seed in args.seeds}
        what = "Section 5 (helix, b(t), d(t), x(0) of the seed)"
    print(f"{what}, {rate:g} Hz, {args.t_final:g} s, with measurement noise (std: p 0.01 m, v 0.05 m/s, attitude "
          f"0.01 rad, omega 0.05 rad/s, Gaussian, fresh per sample, the same draws for every law)\n")
    print("| seed | law | health | mu1_hat at t/2 | mu1_hat end | vartheta1_hat end | vartheta2_hat end | "
          "RMS ||p~||, 2nd half [m] | std of omega, 2nd half [rad/s] |")
    print("|---|---|---|---|---|---|---|---|---|")
    for seed in args.seeds:
        for name, P in laws:
            r = fly(P, ref, dist, x0s[seed], args.t_final, NOISE_STD, seed=1000 + seed, rate=rate, keep_every=10)
            tf, code = first_fault(r)
            xc = r["xc"]
            half = r["t"] >= args.t_final / 2
            mu = xc[:, XC.index("mu1_hat")]
            err = np.linalg.norm(r["x"][:, 0:3] - _ref_positions(ref, r["t"]), axis=1)
            W = r["x"][half, 10:13]
            print(f"| {seed} | {name} | {'ok' if not tf else f'{code} at {tf:.1f} s'} | {mu[half][0]:.4g} | "
                  f"{mu[-1]:.4g} | {xc[-1, XC.index('vartheta1_hat')]:.4g} | {xc[-1, XC.index('vartheta2_hat')]:.4g} | "
                  f"{np.sqrt(np.mean(err[half] ** 2)):.3g} | {np.linalg.norm(W.std(axis=0)):.3g} |")


def drag(args):
    ref = Reference.from_callable(lambda t: ca.vertcat(0 * t, 0, 0), "hover")
    x0 = _hover_x0()
    print(f"hover at the origin under a constant b = (drag, 0, 0) m/s^2, {args.t_final:g} s; ||p~|| [m] at 5 s, "
          f"15 s and the end\n")
    print("| vehicle | drag [m/s^2] | um1 [m/s^2] | law | ||p~||(5 s) | ||p~||(15 s) | ||p~|| end | b_hat_x end | health |")
    print("|---|---|---|---|---|---|---|---|---|")
    from rotorpy.vehicles.crazyflie_params import quad_params
    from tpv_sym.integrations.rotorpy import vehicle_params
    cases = [("Section 5", 1000.0, d, Params(), Params(lambda_b=SECTION5_LAMBDA_B, b_hat_bound=4.0))
             for d in args.section5_drag]
    cases += [("Crazyflie", 200.0, d, vehicle_params(quad_params, 200.0, integral_action=False),
               vehicle_params(quad_params, 200.0))
              for d in args.crazyflie_drag]
    for vehicle, rate, b, paper, variant in cases:
        dist = Disturbance.from_callable(lambda t: ca.vertcat(b + 0 * t, 0, 0), lambda t: ca.vertcat(0 * t, 0, 0),
                                         "drag")
        for name, P in (("paper", paper), ("integral action", variant)):
            r = fly(P, ref, dist, x0, args.t_final, rate=rate)
            pt = np.linalg.norm(r["x"][:, 0:3], axis=1)
            at = [pt[min(len(pt) - 1, int(s * rate) - 1)] for s in (5, 15, args.t_final)]
            tf, code = first_fault(r)
            print(f"| {vehicle} | {b:g} | {P.um1:.3g} | {name} | {at[0]:.3g} | {at[1]:.3g} | {at[2]:.3g} | "
                  f"{r['xc'][-1, XC.slice('b_hat')][0]:.3g} | {'ok' if not tf else f'{code} at {tf:.2f} s'} |")


SECTION5_LAMBDA_B = 8.0     # Section 5: the vehicle rule's K_P k1/50 with K_P = k2 + um1/(kappa1 sigma1) = 101


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = ap.add_subparsers(dest="study", required=True)
    h = sub.add_parser("heading")
    h.add_argument("--rate", type=float, default=0.5)
    h.add_argument("--t-final", type=float, default=30.0)
    e = sub.add_parser("endurance")
    e.add_argument("--hours", type=float, default=3.0)
    e.add_argument("--seeds", type=_seeds, default=_seeds("9"))
    e.add_argument("--lambda-scale", type=float, default=1.0, help="lambda1, lambda2 times this (default 1)")
    e.add_argument("--rate", type=float, default=1000.0, help="sample rate [Hz] (default 1000: Section 5's gains "
                   "with nu_eps = 1e-3 blow up at 100 Hz, vartheta2_hat (47) growing without bound)")
    n = sub.add_parser("noise")
    n.add_argument("--vehicle", choices=("crazyflie", "hummingbird", "section5"), default="crazyflie")
    n.add_argument("--t-final", type=float, default=120.0)
    n.add_argument("--seeds", type=_seeds, default=_seeds("9"))
    d = sub.add_parser("drag")
    d.add_argument("--t-final", type=float, default=30.0)
    d.add_argument("--section5-drag", type=lambda s: [float(v) for v in s.split(",")], default=[3.0])
    d.add_argument("--crazyflie-drag", type=lambda s: [float(v) for v in s.split(",")], default=[1.0, 2.0])
    args = ap.parse_args(argv)
    {"heading": heading, "endurance": endurance, "noise": noise, "drag": drag}[args.study](args)
    return 0


if __name__ == "__main__":
    sys.exit(main())
