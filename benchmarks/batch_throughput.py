"""Batch throughput: runs per second serially and with 2 workers, and the time spent on failing runs.

    python benchmarks/batch_throughput.py [--n 40] [--t-final 100] [--seed 0]

The same study (Section 5 distribution) is run with 1 and 2 local worker processes in one
run of this script; the speed-up is the ratio of the two.  Each configuration starts its own
worker processes, so both include the per-worker start-up (building the CasADi Functions,
loading the cached compiled library).
"""
import argparse
import tempfile

from tpv_sym.batch import Study, close_executor, make_executor, run_study

ap = argparse.ArgumentParser()
ap.add_argument("--n", type=int, default=40)
ap.add_argument("--t-final", type=float, default=100.0)
ap.add_argument("--seed", type=int, default=0)
args = ap.parse_args()
study = Study(n=args.n, seed=args.seed, t_final=args.t_final)
res = {}
for workers in (1, 2):
    ex = make_executor("process", workers)
    with tempfile.TemporaryDirectory() as d:
        try:
            res[workers] = run_study(study, d, ex, progress=False)
        finally:
            close_executor(ex)
print(f"{args.n} runs of the Section 5 distribution (seed {args.seed}, {args.t_final:g} s horizon)")
print(f"{'workers':>7} {'wall (s)':>9} {'runs/s':>7} {'speed-up':>8} {'failed':>6} {'time in failed runs':>20} "
      f"{'time in all runs':>17}")
for w, s in res.items():
    print(f"{w:>7} {s['wall_s']:>9.1f} {s['runs_per_s']:>7.2f} {res[1]['wall_s'] / s['wall_s']:>8.2f} "
          f"{s['by_status'].get('failed', 0):>6} {s['time_in_failing_runs_s']:>18.1f} s {s['time_in_runs_s']:>15.1f} s")
