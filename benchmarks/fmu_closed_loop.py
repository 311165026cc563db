"""The closed-loop FMU in FMPy against tpv_sym.simulate: agreement and FMPy's wall time.

    python benchmarks/fmu_closed_loop.py [--t-final 100] [--rtol 1e-8]

Builds the model-exchange FMU of `tpv-sym fmu --kind closed-loop` (Section 5, seed-9 x(0)),
runs it with fmpy.simulate_fmu (FMPy's CVode: BDF, difference-quotient Jacobian, absolute
tolerance = rtol x nominal 1) and compares with simulate() (CVODES, rtol = atol = 1e-8) at the
0.01 s output grid.  Needs FMPy (the fmu extra).  tpv_sym/fmu/README.md quotes its output.
"""
import argparse
import tempfile
import time
from pathlib import Path

import numpy as np
from fmpy import __version__ as fmpy_version
from fmpy import simulate_fmu

from tpv_sym.fmu import build_closed_loop_fmu
from tpv_sym.sim.run import simulate

ap = argparse.ArgumentParser()
ap.add_argument("--t-final", type=float, default=100.0)
ap.add_argument("--rtol", type=float, default=1e-8)
args = ap.parse_args()
with tempfile.TemporaryDirectory() as tmp:
    fmu = build_closed_loop_fmu(Path(tmp, "tpv_closed_loop.fmu"))
    names = ["px", "py", "pz", "qx", "qy", "qz", "qw", "T", "Gx", "Gy", "Gz"]
    t0 = time.perf_counter()
    res = simulate_fmu(str(fmu), stop_time=args.t_final, relative_tolerance=args.rtol, output_interval=0.01,
                       solver="CVode", output=names)
    wall = time.perf_counter() - t0
r = simulate(t_final=args.t_final, dt=0.01)
n = min(len(res), r.x.shape[0])
dp = np.abs(np.c_[res["px"], res["py"], res["pz"]][:n] - r.x[:n, :3]).max()
dq = np.abs(np.c_[res["qx"], res["qy"], res["qz"], res["qw"]][:n] - r.x[:n, 6:10]).max()
dT = np.abs(res["T"][:n] - r.T[:n]).max()
dG = np.abs(np.c_[res["Gx"], res["Gy"], res["Gz"]][:n] - r.Gamma[:n]).max()
print(f"FMPy {fmpy_version}, CVode rtol {args.rtol:g}, {args.t_final:g} s: {wall:.1f} s wall; simulate(): {r.status}")
print(f"max |dp| = {dp:.2g} m, max |dq| = {dq:.2g}, max |dT| = {dT:.2g} N, max |dGamma| = {dG:.2g} N m")
