"""Outcome of the paper's law for the first N seeds of the Section 5 draw.

    python examples/seed_survey.py [N=20] [t_final=100] [um1 ...]

One line per seed: status, reason code, time of failure or of convergence. The
Monte Carlo study (`tpv-sym montecarlo`, tpv_sym/studies/README.md) measures the same thing at scale; this script
is what tpv_sym/sim/README.md's statements about the default seed rest on.
"""
import sys
from collections import Counter

from tpv_sym import Params, simulate

n = int(sys.argv[1]) if len(sys.argv) > 1 else 20
t_final = float(sys.argv[2]) if len(sys.argv) > 2 else 100.0
um1s = [float(v) for v in sys.argv[3:]] or [Params().um1]
for um1 in um1s:
    counts = Counter()
    print(f"um1 = {um1}")
    for seed in range(n):
        r = simulate(Params(um1=um1), seed=seed, t_final=t_final)
        counts[r.status] += 1
        detail = f"t_conv = {r.t_conv:.2f} s" if r.status == "converged" else f"{r.reason_code} at t = {r.t[-1]:.2f} s"
        print(f"  seed {seed:3d}: {r.status:13s} {detail}")
    print(f"  => {dict(counts)} of {n}")
