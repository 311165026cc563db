"""tpv_sym's CVODES simulation against scipy.integrate.solve_ivp on a NumPy closed loop.

    python benchmarks/sim_vs_scipy.py [--t-final 100] [--seed 9] [--reps 3] [--scipy-reps 1]
                                      [--scipy-timeout 1200]

Needs SciPy (``pip install -e ".[bench]"``).  In one run on this machine: the Section 5
scenario (fixed seed) with
  * tpv_sym, compiled right-hand side and Jacobian (the default path), warm cache;
  * tpv_sym, CasADi SX virtual machine (compiled=False);
  * solve_ivp LSODA and RK45 on benchmarks/numpy_closed_loop.py, checked first against
    tpv_sym's right-hand side at 200 random points;
all at rtol = atol = 1e-8, the same nu_eps and the same output grid (10 ms).  Medians over
the repetitions; a SciPy run longer than --scipy-timeout is stopped and reported as a lower
bound.  The one-time cost of generating and compiling the C is measured separately, into
an empty cache directory.
"""
import argparse
import importlib
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
from numpy_closed_loop import make_rhs  # noqa: E402

from tpv_sym import Params, closed_loop_function, helix, simulate  # noqa: E402
from tpv_sym.model.disturbances import section5  # noqa: E402
from tpv_sym.sim.run import initial_state  # noqa: E402

simulate_module = importlib.import_module("tpv_sym.sim.run")


class Timeout(Exception):
    pass


def check_baseline(P, rhs):
    cl = closed_loop_function(helix(), section5())
    rng = np.random.default_rng(0)
    worst = 0.0
    for k in range(200):
        z = np.r_[initial_state(k), P.xc0()]
        z[13:16] = rng.uniform(-20, 20, 3)
        z[16:18] = rng.uniform(0.01, 2, 2)
        z[19] = rng.uniform(-4, 4)
        t = rng.uniform(0, 100)
        a = rhs(t, z)
        b = np.array(cl(t, z, P.controller_vector(), P.plant_vector())).ravel()
        worst = max(worst, float(np.max(np.abs(a - b) / np.maximum(1, np.abs(b)))))
    assert worst < 1e-10, f"NumPy baseline disagrees with tpv_sym: {worst}"
    return worst


def run_scipy(method, rhs, z0, t_final, timeout):
    from scipy.integrate import solve_ivp
    t_start = time.perf_counter()
    calls = [0]

    def guarded(t, z):
        calls[0] += 1
        if calls[0] % 1000 == 0 and time.perf_counter() - t_start > timeout:
            raise Timeout
        return rhs(t, z)

    try:
        sol = solve_ivp(guarded, [0, t_final], z0, method=method, rtol=1e-8, atol=1e-8,
                        t_eval=np.arange(0, t_final + 1e-9, 0.01))
    except Timeout:
        return {"wall": time.perf_counter() - t_start, "finished": False, "nfev": calls[0]}
    return {"wall": time.perf_counter() - t_start, "finished": sol.status == 0, "nfev": sol.nfev,
            "njev": sol.njev, "p_end": sol.y[0:3, -1]}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--t-final", type=float, default=100.0)
    ap.add_argument("--seed", type=int, default=9)
    ap.add_argument("--reps", type=int, default=3)
    ap.add_argument("--scipy-reps", type=int, default=1)
    ap.add_argument("--scipy-timeout", type=float, default=1200.0)
    args = ap.parse_args()
    P = Params()
    x0 = initial_state(args.seed)
    z0 = np.r_[x0, P.xc0()]
    rhs = make_rhs(P)
    worst = check_baseline(P, rhs)
    print(f"NumPy baseline = tpv_sym right-hand side at 200 random points (worst relative difference {worst:.1e})")

    with tempfile.TemporaryDirectory() as cache:          # cold start: an empty cache
        os.environ["TPV_SYM_CACHE"] = cache
        t0 = time.perf_counter()
        cold = simulate(P, x0=x0, t_final=args.t_final, native=False)
        cold_total = time.perf_counter() - t0
        warm_runs = []
        for _ in range(args.reps):
            simulate_module._INTEGRATOR_CACHE.clear()      # as a new process: load the library from disk
            t0 = time.perf_counter()
            r = simulate(P, x0=x0, t_final=args.t_final, native=False)
            assert r.stats["rhs"] == "cached"
            warm_runs.append((time.perf_counter() - t0, r.stats["wall_s"], r))
    sx_runs = []
    simulate_module._INTEGRATOR_CACHE.clear()
    for _ in range(args.reps):
        t0 = time.perf_counter()
        rs = simulate(P, x0=x0, t_final=args.t_final, compiled=False)
        sx_runs.append((time.perf_counter() - t0, rs.stats["wall_s"]))
    fast_total = statistics.median(w[0] for w in warm_runs)
    fast_integ = statistics.median(w[1] for w in warm_runs)
    sx_total = statistics.median(w[0] for w in sx_runs)
    sx_integ = statistics.median(w[1] for w in sx_runs)
    r = warm_runs[0][2]

    scipy = {}
    for method in ("LSODA", "RK45"):
        runs = [run_scipy(method, rhs, z0, args.t_final, args.scipy_timeout) for _ in range(args.scipy_reps)]
        scipy[method] = {"wall": statistics.median(x["wall"] for x in runs),
                         "finished": all(x["finished"] for x in runs), "nfev": runs[0]["nfev"],
                         "njev": runs[0].get("njev"), "p_end": runs[0].get("p_end")}
    best = min(scipy.values(), key=lambda v: v["wall"])

    print(f"\nSection 5, seed {args.seed}, {args.t_final:g} s, rtol = atol = 1e-8, nu_eps = {P.nu_eps:g}, "
          f"output every 10 ms; medians of {args.reps} (tpv_sym) and {args.scipy_reps} (SciPy) runs")
    print(f"CVODES: {r.stats['n_steps']} steps, {r.stats['n_rhs']} rhs evaluations, {r.stats['n_jac']} Jacobian "
          f"evaluations")
    print(f"cold start (generate + compile the C, empty cache): {cold.stats['build_s']:.2f} s "
          f"(whole first call {cold_total:.2f} s); with the library cached on disk, as a second process "
          f"finds it: {statistics.median(w[2].stats['build_s'] for w in warm_runs) * 1e3:.0f} ms")
    print("wall = the whole simulate() call (checks, integration, recorded signals); real-time factor and "
          "ratios use it")
    print(f"{'run':<42} {'wall (s)':>10} {'integration (s)':>16} {'real-time factor':>17} {'SciPy best / this':>18}")
    rows = [("tpv_sym, compiled rhs + Jacobian (disk cache)", fast_total, fast_integ),
            ("tpv_sym, SX virtual machine", sx_total, sx_integ)]
    for name, tot, integ in rows:
        print(f"{name:<42} {tot:>10.3f} {integ:>16.3f} {args.t_final / tot:>17.0f} {best['wall'] / tot:>18.0f}")
    for m, v in scipy.items():
        wall = f"{v['wall']:.1f}" + ("" if v["finished"] else "+")
        extra = f"nfev {v['nfev']}" + (f", njev {v['njev']}" if v.get("njev") is not None else "")
        dist = ""
        if v.get("p_end") is not None:
            dist = f", |p_end - tpv_sym p_end| = {np.linalg.norm(v['p_end'] - r.x[-1, 0:3]):.1e} m"
        status = "" if v["finished"] else f" (stopped at the {args.scipy_timeout:g} s limit: a lower bound)"
        print(f"{'solve_ivp ' + m + ', NumPy rhs':<42} {wall:>10} {'':>16} {args.t_final / v['wall']:>17.2f} "
              f"{best['wall'] / v['wall']:>18.2f}   {extra}{dist}{status}")


if __name__ == "__main__":
    main()
