"""Cost of tpv_sym.Controller.step beyond the controller itself.

    python benchmarks/controller_step.py [--calls 200000] [--reps 5]

In one run, interleaved, over the same ring of 1024 random inputs (Section 5 parameters):
  C               tpv_sampled_step called in a C loop (generated/tpv_sampled.c, gcc -O2, the
                  flags of the Controller's cached library): the controller itself
  raw ctypes      the same function called from Python through ctypes with ready-made
                  arguments (the fallback binding's call): C + the foreign call
  step(extension) Controller(backend="c").step(t, x, ref) on NumPy arrays with the default
                  binding, the CPython extension (tpv_sym/flight/_sampled_ext.c)
  step(ctypes)    the same with binding="ctypes" (the fallback when the extension cannot be built)
  step(casadi)    Controller(backend="casadi").step (for scale; 1/100 of the calls)
and, to show what bounds it: the benchmark loop alone (the same loop with no call: t and
the ring index are in every step row), np.empty(3) (one small array, as step returns)
and step(extension, C stubbed): the same extension compiled here with tpv_sampled_step
replaced by a stub that writes a constant command (the binding's own cost + the loop).
step(extension) - step(extension, C stubbed) - C is then what the C step costs more when
called between interpreter work than in a tight C loop (colder caches).  Medians over
--reps; "beyond the C step" = row - C.  The target: step beyond the C < 1000 ns.
"""
import argparse
import statistics
import subprocess
import tempfile
import time
from pathlib import Path

import numpy as np

from tpv_sym import Controller, Params
from tpv_sym.flight import controller
from tpv_sym.build.compiled import CFLAGS, compiler
from tpv_sym.model.reference import helix
from tpv_sym.sim.run import initial_state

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
static double X[RING][13], XC[RING][TPV_NXC], REF[RING][15];
volatile double sink;
int main(int argc, char **argv) {
  long n = atol(argv[1]), k; int i, j, h = 0; double T, G[3], xc[TPV_NXC], tel[TPV_NTELEMETRY], acc = 0, t0;
  FILE *f = fopen(argv[2], "r");
  (void)argc;
  for (i = 0; i < RING; ++i) { for (j = 0; j < 13; ++j) if (fscanf(f, "%lf", &X[i][j]) != 1) return 2;
    for (j = 0; j < 9; ++j) if (fscanf(f, "%lf", &XC[i][j]) != 1) return 2;
    for (j = 0; j < 15; ++j) if (fscanf(f, "%lf", &REF[i][j]) != 1) return 2; }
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


STUB = """static int stub_step(const double *x, double *xc, const double *ref, const double *par, double Ts,
                     double *thrust, double *torque, double *tel) {
  (void)x; (void)xc; (void)ref; (void)par; (void)Ts; (void)tel;
  *thrust = 1.0; torque[0] = torque[1] = torque[2] = 0.0; return 0;
}
"""


def stub_stepper(tmp, ctl):
    """A Stepper of tpv_sym/flight/_sampled_ext.c whose C call is a stub, on copies of ctl's arrays."""
    import sysconfig
    src = (ROOT / "tpv_sym" / "flight" / "_sampled_ext.c").read_text()
    src = src.replace(controller._EXT_MARK, (GEN / "tpv_sampled.c").read_text() + STUB)
    src = src.replace("code = tpv_sampled_step(", "code = stub_step(")
    (tmp / "stub.c").write_text(src)
    subprocess.run([compiler(), *CFLAGS, *controller.HIDDEN, "-I", sysconfig.get_paths()["include"], "-I",
                    np.get_include(), "-o", str(tmp / "stub.so"), str(tmp / "stub.c"), "-lm"], check=True)
    mod = controller._load_extension(str(tmp / "stub.so"))
    return mod.Stepper(*(a.copy() for a in (ctl._x, ctl._xc, ctl._ref, ctl._par, ctl._tel)), ctl.Ts,
                       controller._as_vector)


def timed(fn, n):
    t0 = time.perf_counter()
    fn(n)
    return (time.perf_counter() - t0) / n * 1e9


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--calls", type=int, default=200000)
    ap.add_argument("--reps", type=int, default=5)
    a = ap.parse_args()
    X, XC, R = ring_inputs(np.random.default_rng(0))
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        data = tmp / "ring.txt"
        data.write_text("\n".join(" ".join(repr(float(v)) for v in np.r_[X[i], XC[i], R[i]]) for i in range(RING)))
        exe = tmp / "bench"
        flags = [f for f in CFLAGS if f not in ("-fPIC", "-shared")] + ["-std=c99"]
        (tmp / "d.c").write_text(DRIVER)
        subprocess.run([compiler(), *flags, "-I", str(GEN), "-o", str(exe), str(tmp / "d.c"), str(GEN / "tpv_sampled.c"),
                        "-lm"], check=True)
        ext = Controller(Params(), backend="c", sample_rate=1000.0, binding="extension")
        cty = Controller(Params(), backend="c", sample_rate=1000.0, binding="ctypes")
        fn, cargs = cty._stepper._fn, cty._stepper._cargs          # the very call the ctypes binding makes
        cas = Controller(Params(), backend="casadi", sample_rate=1000.0)
        stub = stub_stepper(tmp, ext)
        Xl, Rl = list(X), list(R)

        def loop(n):
            for k in range(n):
                i = k & (RING - 1)
                k * 1e-3, Xl[i], Rl[i]

        def raw(n):
            for k in range(n):
                fn(*cargs)

        def stepper(ctl):
            def run(n):
                step = ctl.step
                for k in range(n):
                    i = k & (RING - 1)
                    step(k * 1e-3, Xl[i], Rl[i])
            return run

        def alloc(n):
            empty = np.empty
            for k in range(n):
                empty(3)

        res = {k: [] for k in ("C", "raw ctypes", "step(extension)", "step(ctypes)", "step(casadi)", "loop alone",
                               "np.empty(3)", "step(extension, C stubbed)")}
        faults = 0
        for _ in range(a.reps):
            out = subprocess.run([str(exe), str(a.calls * 10), str(data)], capture_output=True, text=True, check=True)
            res["C"].append(float(out.stdout.split()[0]))
            faults = int(out.stdout.split()[1])
            res["raw ctypes"].append(timed(raw, a.calls))
            res["step(extension)"].append(timed(stepper(ext), a.calls))
            res["step(ctypes)"].append(timed(stepper(cty), a.calls))
            res["step(casadi)"].append(timed(stepper(cas), max(1, a.calls // 100)))
            res["loop alone"].append(timed(loop, a.calls))
            res["np.empty(3)"].append(timed(alloc, a.calls))
            res["step(extension, C stubbed)"].append(timed(stepper(stub), a.calls))
    med = {k: statistics.median(v) for k, v in res.items()}
    c = med["C"]
    print(f"| call | ns / call | beyond the C step (ns) |   [medians of {a.reps} reps, {a.calls} calls each; "
          f"C loop: {a.calls * 10} calls, sum of health codes {faults}]")
    print("|---|---|---|")
    for k, v in med.items():
        print(f"| {k} | {v:,.0f} | |" if k in ("loop alone", "np.empty(3)", "step(extension, C stubbed)")
              else f"| {k} | {v:,.0f} | {v - c:,.0f} |")
    for b in ("extension", "ctypes"):
        over = med[f"step({b})"] - c
        print(f"Controller.step ({b} binding) costs {over:,.0f} ns beyond the controller itself; "
              f"target < 1000 ns: {'met' if over < 1000 else 'NOT met'}")
    own = med["step(extension, C stubbed)"] - med["loop alone"]
    cold = med["step(extension)"] - med["step(extension, C stubbed)"] - c
    print(f"extension beyond the C = loop {med['loop alone']:,.0f} + the binding itself {own:,.0f} "
          f"+ the C step running colder than in the C loop {cold:,.0f} ns; "
          f"raw ctypes call alone: {med['raw ctypes'] - c:,.0f} ns beyond the C")


if __name__ == "__main__":
    main()
