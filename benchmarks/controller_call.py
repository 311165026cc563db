"""Cost of one tpv_controller call: generated C at -O2 against the CasADi Python call.

    python benchmarks/controller_call.py [--calls 2000000] [--reps 5]

In one run: builds a small C driver against generated/ at -O2, times tpv_controller over a
ring of 1024 random inputs (so nothing is constant-folded), and in the same C program times
each operation class the controller uses (add, mul, div, sqrt, tanh, cosh, pow) in a
dependent chain; the operation counts of the CasADi Function then predict the cost of one
call.  Beside it: the same Function called from Python (casadi.Function on NumPy arrays),
and through ca.external on the compiled library.  Medians over --reps.
"""
import argparse
import statistics
import subprocess
import tempfile
import time
from collections import Counter
from pathlib import Path

import casadi as ca
import numpy as np

from tpv_sym.model.closed_loop import controller_function
from tpv_sym.params import Params
from tpv_sym.sim.run import initial_state

ROOT = Path(__file__).resolve().parents[1]
GEN = ROOT / "generated"

DRIVER = r"""
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>
#include "tpv_controller.h"
#include "tpv_params.h"
#define RING 1024
static double now(void) { struct timespec t; clock_gettime(CLOCK_MONOTONIC, &t); return t.tv_sec + 1e-9 * t.tv_nsec; }
static double X[RING][13], XC[RING][TPV_NXC], REF[RING][15];
volatile double sink;
int main(int argc, char **argv) {
  long n = atol(argv[1]), k; int i, j; double T, G[3], xcd[TPV_NXC], acc = 0, t0, ns, a, b;
  long long iw[1]; double w[1];
  FILE *f = fopen(argv[2], "r");
  for (i = 0; i < RING; ++i) { for (j = 0; j < 13; ++j) if (fscanf(f, "%lf", &X[i][j]) != 1) return 2;
    for (j = 0; j < 9; ++j) if (fscanf(f, "%lf", &XC[i][j]) != 1) return 2;
    for (j = 0; j < 15; ++j) if (fscanf(f, "%lf", &REF[i][j]) != 1) return 2; }
  fclose(f);
  t0 = now();
  for (k = 0; k < n; ++k) {
    const double *arg[4]; double *res[3];
    i = (int)(k & (RING - 1));
    arg[0] = X[i]; arg[1] = XC[i]; arg[2] = REF[i]; arg[3] = tpv_par_default;
    res[0] = &T; res[1] = G; res[2] = xcd;
    tpv_controller(arg, res, iw, w, 0);
    acc += T + G[0] + xcd[8];
  }
  ns = (now() - t0) / n * 1e9; sink = acc;
  printf("controller %.3f\n", ns);
#define CHAIN(NAME, EXPR) a = 0.37; t0 = now(); for (k = 0; k < n; ++k) { EXPR; } \
  sink = a; printf(NAME " %.4f\n", (now() - t0) / n * 1e9);
  b = 1.0000001;
  CHAIN("add", a = a + b)
  CHAIN("mul", a = a * b)
  CHAIN("div", a = a / b)
  CHAIN("sqrt", a = sqrt(a + 1.0))
  CHAIN("tanh", a = tanh(a) + 0.5)
  CHAIN("cosh", a = 1.0 / cosh(a))
  CHAIN("pow", a = pow(a + 0.5, 2.0) * 0.5)
  return 0;
}
"""

# instruction class -> timed operation (the cost of one of its kind)
OP_CLASS = {"OP_ADD": "add", "OP_SUB": "add", "OP_NEG": "add", "OP_TWICE": "add", "OP_FMAX": "add",
            "OP_LT": "add", "OP_NOT": "add", "OP_IF_ELSE_ZERO": "add",
            "OP_MUL": "mul", "OP_SQ": "mul", "OP_DIV": "div", "OP_INV": "div",
            "OP_SQRT": "sqrt", "OP_TANH": "tanh", "OP_COSH": "cosh", "OP_POW": "pow"}


def op_counts(f):
    names = {getattr(ca, k): k for k in dir(ca) if k.startswith("OP_")}
    return Counter(names[f.instruction_id(k)] for k in range(f.n_instructions()))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--calls", type=int, default=2_000_000)
    ap.add_argument("--reps", type=int, default=5)
    args = ap.parse_args()
    rng = np.random.default_rng(0)
    P = Params()
    x = np.array([initial_state(s) for s in range(1024)])
    xc = np.tile(P.xc0(), (1024, 1)); xc[:, :3] = rng.uniform(-5, 5, (1024, 3))
    ref = rng.uniform(-2, 2, (1024, 15))
    with tempfile.TemporaryDirectory() as d:
        d = Path(d)
        (d / "drv.c").write_text(DRIVER)
        np.savetxt(d / "inputs.txt", np.c_[x, xc, ref])
        subprocess.run(["gcc", "-std=c99", "-O2", "-D_POSIX_C_SOURCE=199309L", f"-I{GEN}", "-o", str(d / "drv"),
                        str(d / "drv.c"), str(GEN / "tpv_controller.c"), "-lm"], check=True)
        subprocess.run(["gcc", "-std=c99", "-O2", "-fPIC", "-shared", "-o", str(d / "libc.so"),
                        str(GEN / "tpv_controller.c"), "-lm"], check=True)
        runs = []
        for _ in range(args.reps):
            out = subprocess.run([str(d / "drv"), str(args.calls), str(d / "inputs.txt")],
                                 capture_output=True, text=True, check=True).stdout
            runs.append({ln.split()[0]: float(ln.split()[1]) for ln in out.splitlines()})
        c = {k: statistics.median(r[k] for r in runs) for k in runs[0]}

        f = controller_function()
        par = P.controller_vector()
        ext = ca.external("tpv_controller", str(d / "libc.so"))

        def per_call(fun, n=20000):
            t0 = time.perf_counter()
            for k in range(n):
                fun(x[k & 1023], xc[k & 1023], ref[k & 1023], par)
            return (time.perf_counter() - t0) / n * 1e9

        py = statistics.median(per_call(f) for _ in range(args.reps))
        py_ext = statistics.median(per_call(ext) for _ in range(args.reps))
        mapped = f.map(1024)
        t0 = time.perf_counter()
        for _ in range(20):
            mapped(x.T, xc.T, ref.T, np.tile(par[:, None], (1, 1024)))
        py_map = (time.perf_counter() - t0) / (20 * 1024) * 1e9

    counts = op_counts(f)
    predicted = sum(n * c[OP_CLASS[op]] for op, n in counts.items() if op in OP_CLASS)
    print(f"tpv_controller: {f.n_instructions()} instructions; "
          + ", ".join(f"{op[3:].lower()} {n}" for op, n in counts.most_common()))
    print("dependent-chain cost per operation (ns): " + ", ".join(f"{k} {c[k]:.2f}" for k in
                                                                 ("add", "mul", "div", "sqrt", "tanh", "cosh", "pow")))
    print(f"{'call':<44} {'ns/call':>10} {'ratio to C':>11}")
    for name, v in (("C, -O2 (generated tpv_controller)", c["controller"]),
                    ("predicted from the operation counts", predicted),
                    ("Python: casadi.Function (SX virtual machine)", py),
                    ("Python: ca.external of the compiled C", py_ext),
                    ("Python: Function.map(1024), per point", py_map)):
        print(f"{name:<44} {v:>10.1f} {v / c['controller']:>11.1f}")


if __name__ == "__main__":
    main()
