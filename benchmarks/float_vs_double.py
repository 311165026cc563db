"""The single-precision C build (generated/float/) against the double build (generated/).

    python benchmarks/float_vs_double.py --pointwise [--t-final 100]
    python benchmarks/float_vs_double.py --closed-loop [--t-final 100] [--rates 500 1000]

--pointwise: the default Section 5 run (seed 9, the double sampled controller at 500 Hz,
states recorded every 10 ms) evaluated by both builds' tpv_sampled_step, with positions
absolute or relative to the reference, for several nu_eps: the largest errors of the
thrust T (relative) and the torque Gamma (N m).

--closed-loop: both builds fly the same Section 5 scenario (seed 9, helix, disturbances)
in the sampled closed loop (examples of flight code: zero-order hold at the rate, the plant
(1a)-(1b) in double by classical RK4, one step per sample, quaternion renormalised), the
float controller fed relative positions; the largest differences of position, attitude
and commands between the two runs.  The loop is benchmarks/float_vs_double_loop.c.

Both builds are compiled by gcc -O2 -ffp-contract=off (no FMA contraction).
"""
import argparse
import ctypes
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))
from float_build import (SampledStep, compile_double_shared, compile_float_shared,  # noqa: E402
                         relative_inputs)

from tpv_sym import Params, simulate  # noqa: E402

TS = 0.002


def pointwise(tmp: Path, t_final: float):
    flt = SampledStep(compile_float_shared(tmp), np.float32)
    dbl = SampledStep(compile_double_shared(tmp), np.float64)
    r = simulate(Params(), sample_rate=500, t_final=t_final, dt=0.01)
    x_rel, ref_rel = relative_inputs(r.x, r.ref)
    print(f"# {r}")
    print("| inputs | nu_eps | max rel. error of T | max abs. error of Gamma (N m) | median (N m) |")
    print("|---|---|---|---|---|")
    for inputs in ("absolute", "relative"):
        for eps in (0.0, 1e-4, 1e-3, 1e-2):
            par = Params(nu_eps=eps).controller_vector()
            eT, eG = [], []
            for k in range(r.t.size):
                _, Td, Gd, _, _ = dbl(r.x[k], r.xc[k], r.ref[k], par, TS)
                x, ref = (x_rel[k], ref_rel[k]) if inputs == "relative" else (r.x[k], r.ref[k])
                _, Tf, Gf, _, _ = flt(x, r.xc[k], ref, par, TS)
                eT.append(abs(Tf - Td) / abs(Td))
                eG.append(np.abs(Gf - Gd).max())
            print(f"| {inputs} | {eps:g} | {max(eT):.2g} | {max(eG):.2g} | {np.median(eG):.2g} |")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--pointwise", action="store_true")
    ap.add_argument("--closed-loop", action="store_true")
    ap.add_argument("--t-final", type=float, default=100.0)
    ap.add_argument("--rates", type=float, nargs="+", default=[500.0, 1000.0])
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        if args.pointwise or not args.closed_loop:
            pointwise(Path(tmp), args.t_final)
        if args.closed_loop:
            closed_loop(Path(tmp), args.t_final, args.rates)


def closed_loop(tmp: Path, t_final: float, rates):
    raise SystemExit("closed loop: not built yet")


if __name__ == "__main__":
    main()
