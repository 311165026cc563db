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


LOOP = Path(__file__).with_name("float_vs_double_loop.c")
GEN = ROOT / "generated"


def _loop(tmp: Path, real: str):
    ctrl = GEN / ("float" if real == "float" else "") / "tpv_sampled.c"
    lib = tmp / f"loop_{real}.so"
    subprocess.run(["gcc", "-std=c99", "-O2", "-ffp-contract=off", "-fPIC", "-shared", "-o", str(lib),
                    *(["-DTPV_FLOAT"] if real == "float" else []), str(LOOP), str(ctrl),
                    str(GEN / "tpv_plant.c"), str(GEN / "tpv_reference.c"), "-lm"], check=True)
    f = ctypes.CDLL(str(lib)).tpv_fvd_run
    f.restype = ctypes.c_int
    P = ctypes.POINTER(ctypes.c_double)
    f.argtypes = [P, P, P, P, ctypes.c_long, ctypes.c_double, ctypes.c_int, P]

    def run(P_, x0, rate, t_final, out_every):
        n = int(round(rate * t_final))
        out = np.zeros((n // out_every + 1, 17))
        c = lambda a: np.ascontiguousarray(a, float).ctypes.data_as(P)
        args = [np.array(P_.controller_vector()), np.array(P_.plant_vector()), np.array(x0), np.array(P_.xc0())]
        code = f(*[c(a) for a in args], n, 1.0 / rate, out_every, out.ctypes.data_as(P))
        return code, out[: n // out_every]
    return run


def closed_loop(tmp: Path, t_final: float, rates):
    from tpv_sym.model import reference
    from tpv_sym.scenario import DEFAULT_SEED, initial_state
    P_, x0 = Params(), initial_state(DEFAULT_SEED)
    runs = {real: _loop(tmp, real) for real in ("double", "float")}
    helix = reference.helix().function
    print(f"# Section 5 (seed {DEFAULT_SEED}), t_final {t_final:g} s, RK4 one step per sample, nu_eps {P_.nu_eps:g}")
    print("| rate (Hz) | max ||p_f - p_d|| (m) | max ||q_f - q_d|| | max |T_f - T_d| (N) | max |Gamma_f - Gamma_d|, all / t >= 50 s (N m) "
          "| ||p~|| at t_final, double / float (m) | max ||p~|| over t >= 50 s, double / float (m) | "
          "double's own max |Gamma_k+1 - Gamma_k| over t >= 50 s (N m) | double loop vs simulate(sample_rate) (m) |")
    print("|---|---|---|---|---|---|---|---|---|")
    for rate in rates:
        out_every = 1                                       # every sample
        res = {}
        for real, run in runs.items():
            code, out = run(P_, x0, rate, t_final, out_every)
            assert code == 0, f"{real} at {rate} Hz: health {code}"
            res[real] = out
        t = np.arange(res["double"].shape[0]) * out_every / rate
        pd = np.array(helix.map(t.size)(t[None, :]))[:3].T
        ptil = {k: np.linalg.norm(v[:, :3] - pd, axis=1) for k, v in res.items()}
        d, f = res["double"], res["float"]
        late = t >= min(50.0, t[-1])
        sim = simulate(P_, sample_rate=rate, t_final=t_final, dt=0.01)    # the package's sampled loop
        d_sub = d[:: int(round(0.01 * rate))]
        m = min(sim.x.shape[0], d_sub.shape[0])
        check = np.abs(sim.x[:m, :3] - d_sub[:m, :3]).max()
        print(f"| {rate:g} | {np.linalg.norm(f[:, :3] - d[:, :3], axis=1).max():.2g} "
              f"| {np.linalg.norm(f[:, 6:10] - d[:, 6:10], axis=1).max():.2g} | {np.abs(f[:, 13] - d[:, 13]).max():.2g} "
              f"| {np.abs(f[:, 14:17] - d[:, 14:17]).max():.2g} / {np.abs(f[late, 14:17] - d[late, 14:17]).max():.2g} | {ptil['double'][-1]:.2g} / {ptil['float'][-1]:.2g} "
              f"| {ptil['double'][late].max():.2g} / {ptil['float'][late].max():.2g} "
              f"| {np.abs(np.diff(d[late, 14:17], axis=0)).max():.2g} | {check:.2g} |")


if __name__ == "__main__":
    main()
