"""Cost of tpv_sym.Controller.step beyond the controller itself.

    python benchmarks/controller_step.py [--calls 200000] [--reps 5]

In one run, over the same ring of 1024 random inputs (Section 5 parameters):
  C        tpv_sampled_step called in a C loop (generated/tpv_sampled.c, gcc -O2, the
           flags of the Controller's cached library): the controller itself
  ctypes   the same library function called from Python through ctypes with the
           Controller's ready-made arguments: C + the ctypes call
  step(c)  Controller(backend="c").step(t, x, ref) on NumPy arrays: the whole object path
  step(casadi)  Controller(backend="casadi").step (for scale)
Medians over --reps; the overhead of step(c) is step(c) - C, and its parts ctypes - C
(the foreign call) and step(c) - ctypes (the Python wrapper: copying x and ref into the
buffers, the health bookkeeping, the returned torque array).
"""
import argparse
import ctypes
import statistics
import subprocess
import tempfile
import time
from pathlib import Path

import numpy as np

from tpv_sym import Controller, Params
from tpv_sym.compiled import CFLAGS, compiler
from tpv_sym.reference import helix
from tpv_sym.simulate import initial_state

ROOT = Path(__file__).resolve().parents[1]
GEN = ROOT / "generated"
RING = 1024

DRIVER = r"""#define _POSIX_C_SOURCE 199309L
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include "tpv_sampled.h"
#include "tpv_params.h"
#define RING 1024
static double now(void) { struct timespec t; clock_gettime(CLOCK_MONOTONIC, &t); return t.tv_sec + 1e-9 * t.tv_nsec; }
static double X[RING][13], XC[RING][9], REF[RING][12];
volatile double sink;
int main(int argc, char **argv) {
  long n = atol(argv[1]), k; int i, j, h = 0; double T, G[3], xc[9], tel[TPV_NTELEMETRY], acc = 0, t0;
  FILE *f = fopen(argv[2], "r");
  (void)argc;
  for (i = 0; i < RING; ++i) { for (j = 0; j < 13; ++j) if (fscanf(f, "%lf", &X[i][j]) != 1) return 2;
    for (j = 0; j < 9; ++j) if (fscanf(f, "%lf", &XC[i][j]) != 1) return 2;
    for (j = 0; j < 12; ++j) if (fscanf(f, "%lf", &REF[i][j]) != 1) return 2; }
  fclose(f);
  t0 = now();
  for (k = 0; k < n; ++k) {
    i = (int)(k & (RING - 1));
    memcpy(xc, XC[i], sizeof xc);
    h += tpv_sampled_step(X[i], xc, REF[i], tpv_par_default, 1e-3, &T, G, tel);
    acc += T + G[0] + xc[8] + tel[0];
  }
  printf("%.3f %d\n", (now() - t0) / n * 1e9, h);
  sink = acc;
  return 0;
}
"""


def ring_inputs(rng):
    p = Params()
    ref = helix()
    X, XC, R = [], [], []
    for i in range(RING):
        x = initial_state(int(rng.integers(1 << 30)))
        x[:6] *= 0.1
        X.append(x)
        xc = p.xc0()
        xc[:3] = rng.uniform(-2, 2, 3)
        XC.append(xc)
        R.append(np.asarray(ref.function(rng.uniform(0, 100))).ravel())
    return np.array(X), np.array(XC), np.array(R)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--calls", type=int, default=200000)
    ap.add_argument("--reps", type=int, default=5)
    a = ap.parse_args()
    X, XC, R = ring_inputs(np.random.default_rng(0))
    res = {"C": [], "ctypes": [], "step(c)": [], "step(casadi)": []}
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        data = tmp / "ring.txt"
        data.write_text("\n".join(" ".join(repr(float(v)) for v in np.r_[X[i], XC[i], R[i]]) for i in range(RING)))
        exe = tmp / "bench"
        flags = [f for f in CFLAGS if f not in ("-fPIC", "-shared")] + ["-std=c99"]
        (tmp / "d.c").write_text(DRIVER)
        subprocess.run([compiler(), *flags, "-I", str(GEN), "-o", str(exe), str(tmp / "d.c"), str(GEN / "tpv_sampled.c"),
                        "-lm"], check=True)
        ctl = Controller(Params(), backend="c", sample_rate=1000.0)
        fn, cargs = ctl._fn, ctl._cargs          # the very call Controller.step makes
        cas = Controller(Params(), backend="casadi", sample_rate=1000.0)
        Xl, Rl = list(X), list(R)
        for _ in range(a.reps):
            out = subprocess.run([str(exe), str(a.calls * 10), str(data)], capture_output=True, text=True, check=True)
            res["C"].append(float(out.stdout.split()[0]))
            n = a.calls
            t0 = time.perf_counter()
            for k in range(n):
                fn(*cargs)
            res["ctypes"].append((time.perf_counter() - t0) / n * 1e9)
            t0 = time.perf_counter()
            for k in range(n):
                i = k & (RING - 1)
                ctl.step(k * 1e-3, Xl[i], Rl[i])
            res["step(c)"].append((time.perf_counter() - t0) / n * 1e9)
            m = max(1, n // 100)
            t0 = time.perf_counter()
            for k in range(m):
                i = k & (RING - 1)
                cas.step(k * 1e-3, Xl[i], Rl[i])
            res["step(casadi)"].append((time.perf_counter() - t0) / m * 1e9)
    med = {k: statistics.median(v) for k, v in res.items()}
    c = med["C"]
    print("| call | ns / call | beyond the C step (ns) |")
    print("|---|---|---|")
    for k, v in med.items():
        print(f"| {k} | {v:,.0f} | {v - c:,.0f} |")
    print(f"\nController.step(c) costs {med['step(c)'] - c:,.0f} ns beyond the controller itself "
          f"(ctypes call {med['ctypes'] - c:,.0f} ns, Python wrapper {med['step(c)'] - med['ctypes']:,.0f} ns); "
          f"target < 1000 ns: {'met' if med['step(c)'] - c < 1000 else 'NOT met'}")


if __name__ == "__main__":
    main()
