"""Batch throughput: runs per second of `tpv-sym montecarlo` on each path, and the cost per run
by outcome.

    python benchmarks/batch_throughput.py [--n 200] [--t-final 100] [--seed 0]
                                          [--configs native:2 native:1 casadi:2 sampled:2]

The same study (Section 5 distribution, seeds seed .. seed + n - 1) is run for each
configuration path:workers in one run of this script: ``native`` = the default native
CVODES driver, ``casadi`` = CasADi's CVODES interface (TPV_SYM_NATIVE=0 in the workers),
``sampled`` = the sampled-data mode at 1 kHz (`--sample-rate 1000`).  Each configuration
starts its own worker processes, so its wall time includes the per-worker start-up
(importing CasADi, building the Functions, loading the cached libraries); the libraries
are built once beforehand, so no configuration pays a compile.
"""
import argparse
import os
import tempfile
import time

from tpv_sym.studies.batch import Study, close_executor, make_executor, run_study
from tpv_sym.sim.run import simulate

ap = argparse.ArgumentParser()
ap.add_argument("--n", type=int, default=200)
ap.add_argument("--t-final", type=float, default=100.0)
ap.add_argument("--seed", type=int, default=0)
ap.add_argument("--configs", nargs="*", default=["native:2", "native:1", "casadi:2", "sampled:2"])
args = ap.parse_args()
simulate(t_final=0.5)                                   # build the libraries once, outside the timings
simulate(t_final=0.5, native=False)
simulate(t_final=0.5, sample_rate=1000.0)
print(f"{args.n} runs of the Section 5 distribution (seeds {args.seed}..{args.seed + args.n - 1}, "
      f"{args.t_final:g} s horizon); load average {os.getloadavg()[0]:.1f} at the start")
print("| path | workers | wall (s) | runs / s | converged | failed | mean s / converged run | "
      "mean s / failed run | time in failed runs (s) | time in all runs (s) |")
print("|---|---|---|---|---|---|---|---|---|---|")
for cfg in args.configs:
    path, workers = cfg.split(":")
    workers = int(workers)
    old = os.environ.get("TPV_SYM_NATIVE")
    if path == "casadi":
        os.environ["TPV_SYM_NATIVE"] = "0"
    study = Study(n=args.n, seed=args.seed, t_final=args.t_final,
                  sample_rate=1000.0 if path == "sampled" else None)
    ex = make_executor("process", workers)
    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory() as d:
        try:
            s = run_study(study, d, ex, progress=False)
        finally:
            close_executor(ex)
    if old is None:
        os.environ.pop("TPV_SYM_NATIVE", None)
    else:
        os.environ["TPV_SYM_NATIVE"] = old
    c = s["cost_by_status"]

    def mean(status):
        return f"{c[status]['mean_s']:.3f}" if status in c else "–"
    print(f"| {path} | {workers} | {s['wall_s']:.1f} | {s['runs_per_s']:.1f} | {s['by_status'].get('converged', 0)} | "
          f"{s['by_status'].get('failed', 0)} | {mean('converged')} | {mean('failed')} | "
          f"{s['time_in_failing_runs_s']:.1f} | {s['time_in_runs_s']:.1f} |", flush=True)
print(f"load average {os.getloadavg()[0]:.1f} at the end")
