"""Real-time factor of the sampled-data mode, simulate(..., sample_rate=f).

    python benchmarks/sampled_rtf.py [--reps 7] [--rates 1000 4000] [--t-final 100]

Section 5 (seed 9), the exact sign law nu_eps = 0, the generated C controller at each rate
with a zero-order hold, the plant by RK4 (1 substep).  Reported per rate: the median wall
time of the whole simulate() call and of the compiled call alone, the real-time factor
t_final / wall, the cost per sample and the CPU time of the process during the call
(which, on a shared machine, is what the run itself used).  Repetitions are interleaved
across rates.
"""
import argparse
import os
import statistics
import time

from tpv_sym import Params, simulate

ap = argparse.ArgumentParser()
ap.add_argument("--reps", type=int, default=7)
ap.add_argument("--rates", type=float, nargs="*", default=[1000.0, 4000.0])
ap.add_argument("--t-final", type=float, default=100.0)
args = ap.parse_args()
P = Params(nu_eps=0.0)
for f in args.rates:
    simulate(P, sample_rate=f, t_final=1.0)          # build/load the library outside the timings
runs = {f: [] for f in args.rates}
load0 = os.getloadavg()[0]
for _ in range(args.reps):
    for f in args.rates:
        c0, t0 = time.process_time(), time.perf_counter()
        r = simulate(P, sample_rate=f, t_final=args.t_final)
        runs[f].append((time.perf_counter() - t0, r.stats["wall_s"], time.process_time() - c0, r))
print(f"Section 5, seed 9, nu_eps = 0, {args.t_final:g} s, medians of {args.reps}; load average {load0:.1f} "
      f"at the start, {os.getloadavg()[0]:.1f} at the end")
print("| rate (Hz) | status | wall of simulate() (s) | of which the C call (s) | real-time factor | "
      "CPU time (s) | real-time factor on CPU time | ns / sample (wall) |")
print("|---|---|---|---|---|---|---|---|")
for f, rs in runs.items():
    wall = statistics.median(x[0] for x in rs)
    call = statistics.median(x[1] for x in rs)
    cpu = statistics.median(x[2] for x in rs)
    r = rs[0][3]
    print(f"| {f:g} | {r.status} (t_conv {r.t_conv}) | {wall:.3f} | {call:.3f} | {args.t_final / wall:.0f} | "
          f"{cpu:.3f} | {args.t_final / cpu:.0f} | {wall / r.stats['n_samples'] * 1e9:.0f} |")
