"""tpv_sym against the strongest peers, on the same problem, in one interleaved run.

    pip install -e ".[peers]"
    python benchmarks/peers.py [--reps 5] [--t-final 100] [--seed 9] [--implicit-timeout 120]
                               [--skip-implicit] [--json FILE]

Section 5 (seed 9 by default), rtol = atol = 1e-8, nu_eps = 1e-3, output every 10 ms, for:
  * tpv_sym on the native CVODES driver (the default path) and on CasADi's CVODES interface;
  * the closed loop written independently for numba (benchmarks/numba_closed_loop.py),
    integrated by numbalsoda's lsoda (a numba cfunc right-hand side, no Python in the loop)
    and by SciPy's solve_ivp LSODA and BDF with the numba right-hand side and a numba
    Jacobian (forward differences of the compiled right-hand side, in numba);
  * the closed loop in JAX (benchmarks/jax_closed_loop.py) integrated by diffrax Tsit5 with
    a PID step-size controller, jit-compiled once (compile time reported apart), and by
    diffrax Kvaerno5 (implicit) in a child process stopped at --implicit-timeout.
Both hand-written closed loops are first checked against tpv_sym's right-hand side at 200
random points.  The runs are interleaved (rep 1 of every method, then rep 2, ...) so that
the load of a shared machine falls on all of them alike; medians are reported, with the
step and evaluation counts, the largest distance of each trajectory's position to the
native tpv_sym run over the whole grid, and the ratios.  Threads: every BLAS/OpenMP/XLA
pool is set to one thread before anything is imported (printed), so each method runs on
one core.
"""
import argparse
import json
import os
import platform
import statistics
import subprocess
import sys
import time
from pathlib import Path

THREAD_ENV = {"OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1",
              "NUMBA_NUM_THREADS": "1",
              "XLA_FLAGS": "--xla_cpu_multi_thread_eigen=false intra_op_parallelism_threads=1"}
for _k, _v in THREAD_ENV.items():
    os.environ.setdefault(_k, _v)

import numpy as np  # noqa: E402

sys.path.insert(0, str(Path(__file__).parent))

from tpv_sym import Params, closed_loop_function, helix, simulate  # noqa: E402
from tpv_sym.files import atomic_write  # noqa: E402
from tpv_sym.model.disturbances import section5  # noqa: E402
from tpv_sym.sim.run import initial_state  # noqa: E402

RTOL = ATOL = 1e-8
DT = 0.01


def check_rhs(P, rhs, name, n=200):
    """Largest relative difference to tpv_sym's closed-loop right-hand side at n random points."""
    cl = closed_loop_function(helix(), section5())
    rng = np.random.default_rng(0)
    worst = 0.0
    for k in range(n):
        z = np.r_[initial_state(k), P.xc0()]
        z[13:16] = rng.uniform(-20, 20, 3)
        z[16:18] = rng.uniform(0.01, 2, 2)
        z[19] = rng.uniform(-4, 4)
        z[20:22] = rng.uniform(0, 1, 2)
        z[10:13] = rng.uniform(-3, 3, 3)
        t = rng.uniform(0, 100)
        a = np.asarray(rhs(t, z), dtype=float)
        b = np.array(cl(t, z, P.controller_vector(), P.plant_vector())).ravel()
        worst = max(worst, float(np.max(np.abs(a - b) / np.maximum(1, np.abs(b)))))
    if not worst < 1e-10:
        raise SystemExit(f"{name} closed loop disagrees with tpv_sym's right-hand side: {worst:.3g}")
    return worst


def machine() -> dict:
    cpu = platform.processor()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return {"cpu": cpu, "cores": os.cpu_count(), "python": platform.python_version(), "platform": platform.platform()}


def versions() -> dict:
    """Versions of what this run used; a peer package that is not installed (its methods were left
    out with --only) is reported as such."""
    import casadi
    from importlib.metadata import PackageNotFoundError, version
    from tpv_sym.sim import native
    sund = native._sundials_flags()[2] or "?"
    out = {"casadi": casadi.__version__, "SUNDIALS (native driver)": sund, "numpy": np.__version__}
    for pkg in ("scipy", "numba", "numbalsoda", "jax", "diffrax"):
        try:
            out[pkg] = version(pkg)
        except PackageNotFoundError:
            out[pkg] = "not installed"
    return out


class Methods:
    def __init__(self, P, x0, t_final):
        self.P, self.t_final = P, t_final
        self.z0 = np.r_[x0, P.xc0()]
        self.x0 = x0
        self.grid = DT * np.arange(int(round(t_final / DT)) + 1)
        from numba_closed_loop import make
        self.rhs, self.jac, self.cf = make(P)
        self.rhs(0.0, self.z0)                 # compile now, not inside a timed run
        self.jac(0.0, self.z0)
        from numbalsoda import lsoda
        lsoda(self.cf.address, self.z0, self.grid[:3], data=np.zeros(1), rtol=RTOL, atol=ATOL)
        self.compile_s = {}

    def tpv_native(self):
        t0 = time.perf_counter()
        r = simulate(self.P, x0=self.x0, t_final=self.t_final)
        wall = time.perf_counter() - t0
        assert r.stats["integrator"] == "native", r.stats
        return {"wall": wall, "pos": r.x[:, 0:3], "nsteps": r.stats["n_steps"], "nfev": r.stats["n_rhs"],
                "njev": r.stats["n_jac"], "finished": r.t[-1] == self.t_final}

    def tpv_casadi(self):
        t0 = time.perf_counter()
        r = simulate(self.P, x0=self.x0, t_final=self.t_final, native=False)
        wall = time.perf_counter() - t0
        return {"wall": wall, "pos": r.x[:, 0:3], "nsteps": r.stats["n_steps"], "nfev": r.stats["n_rhs"],
                "njev": r.stats["n_jac"], "finished": r.t[-1] == self.t_final}

    def numbalsoda(self):
        from numbalsoda import lsoda
        data = np.zeros(1)
        t0 = time.perf_counter()
        usol, ok = lsoda(self.cf.address, self.z0, self.grid, data=data, rtol=RTOL, atol=ATOL, mxstep=200000)
        wall = time.perf_counter() - t0
        return {"wall": wall, "pos": usol[:, 0:3], "nfev": int(data[0]), "finished": bool(ok)}

    def _scipy(self, method):
        from scipy.integrate import solve_ivp
        t0 = time.perf_counter()
        sol = solve_ivp(self.rhs, [0.0, self.t_final], self.z0, method=method, jac=self.jac, t_eval=self.grid,
                        rtol=RTOL, atol=ATOL)
        wall = time.perf_counter() - t0
        ok = sol.status == 0
        return {"wall": wall, "pos": sol.y[0:3].T if ok else None, "nfev": sol.nfev, "njev": sol.njev,
                "finished": ok}

    def scipy_lsoda(self):
        return self._scipy("LSODA")

    def scipy_bdf(self):
        return self._scipy("BDF")

    def _diffrax_solver(self):
        if hasattr(self, "_dfx"):
            return self._dfx
        import diffrax
        import jax
        import jax.numpy as jnp
        from jax_closed_loop import make_rhs
        f = make_rhs(self.P)
        term = diffrax.ODETerm(lambda t, y, args: f(t, y))
        ts = jnp.asarray(self.grid)

        @jax.jit
        def solve(y0):
            sol = diffrax.diffeqsolve(term, diffrax.Tsit5(), t0=0.0, t1=self.t_final, dt0=1e-3, y0=y0,
                                      saveat=diffrax.SaveAt(ts=ts),
                                      stepsize_controller=diffrax.PIDController(rtol=RTOL, atol=ATOL),
                                      max_steps=4_000_000, throw=False)
            return sol.ys, sol.stats["num_steps"], sol.stats["num_accepted_steps"], sol.result == diffrax.RESULTS.successful
        t0 = time.perf_counter()
        jax.block_until_ready(solve(jnp.asarray(self.z0)))
        self.compile_s["diffrax Tsit5"] = time.perf_counter() - t0
        self._dfx = solve
        return solve

    def diffrax_tsit5(self):
        import jax
        import jax.numpy as jnp
        solve = self._diffrax_solver()
        t0 = time.perf_counter()
        ys, nst, nacc, ok = jax.block_until_ready(solve(jnp.asarray(self.z0)))
        wall = time.perf_counter() - t0
        ys = np.asarray(ys)
        return {"wall": wall, "pos": ys[:, 0:3], "nsteps": int(nst), "naccepted": int(nacc), "nfev": 6 * int(nst) + 1,
                "finished": bool(ok)}


IMPLICIT_CHILD = r"""
import json, os, sys, time
sys.path.insert(0, {bench!r})
import numpy as np, jax, jax.numpy as jnp, diffrax
from jax_closed_loop import make_rhs
from tpv_sym import Params
from tpv_sym.sim.run import initial_state
P = Params(); f = make_rhs(P)
z0 = jnp.asarray(np.r_[initial_state({seed}), P.xc0()])
ts = jnp.asarray({dt} * np.arange(int(round({t_final} / {dt})) + 1))
term = diffrax.ODETerm(lambda t, y, args: f(t, y))
@jax.jit
def solve(y0):
    sol = diffrax.diffeqsolve(term, diffrax.Kvaerno5(), t0=0.0, t1={t_final}, dt0=1e-3, y0=y0,
        saveat=diffrax.SaveAt(ts=ts), stepsize_controller=diffrax.PIDController(rtol={tol}, atol={tol}),
        max_steps=4_000_000, throw=False)
    return sol.ys, sol.stats["num_steps"], sol.result == diffrax.RESULTS.successful
t0 = time.perf_counter(); solve.lower(z0).compile(); tc = time.perf_counter() - t0
print(json.dumps({{"compile": tc}}), flush=True)
t0 = time.perf_counter(); ys, n, ok = jax.block_until_ready(solve(z0)); wall = time.perf_counter() - t0
np.save({out!r}, np.asarray(ys)[:, 0:3])
print(json.dumps({{"wall": wall, "nsteps": int(n), "finished": bool(ok)}}), flush=True)
"""


def run_implicit(args, tmp):
    out = str(Path(tmp) / "kvaerno5.npy")
    code = IMPLICIT_CHILD.format(bench=str(Path(__file__).parent), seed=args.seed, dt=DT, t_final=args.t_final,
                                 tol=RTOL, out=out)
    t0 = time.perf_counter()
    try:
        p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                           timeout=args.implicit_timeout)
    except subprocess.TimeoutExpired as e:
        lines = (e.stdout or b"").decode() if isinstance(e.stdout, bytes) else (e.stdout or "")
        compiled = [json.loads(x) for x in lines.splitlines() if x.startswith("{")]
        note = f"compiled in {compiled[0]['compile']:.1f} s, then " if compiled else ""
        return {"finished": False, "wall": time.perf_counter() - t0,
                "note": f"did not finish: {note}stopped at the {args.implicit_timeout:g} s limit"}
    if p.returncode != 0:
        return {"finished": False, "wall": None, "note": f"failed: {p.stderr.strip().splitlines()[-1][:200]}"}
    res = [json.loads(x) for x in p.stdout.splitlines() if x.startswith("{")]
    r = {**res[0], **res[1]}
    r["pos"] = np.load(out) if r["finished"] else None
    r["nfev"] = None
    return r


LABELS = {
    "tpv_native": "tpv_sym, native CVODES driver (default)",
    "tpv_casadi": "tpv_sym, CasADi CVODES interface (fallback)",
    "numbalsoda": "numbalsoda lsoda, numba cfunc rhs",
    "scipy_lsoda": "SciPy LSODA, numba rhs + numba Jacobian",
    "scipy_bdf": "SciPy BDF, numba rhs + numba Jacobian",
    "diffrax_tsit5": "diffrax Tsit5 (JAX, jit), PID controller",
}
PEERS = ("numbalsoda", "scipy_lsoda", "scipy_bdf", "diffrax_tsit5")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--reps", type=int, default=5)
    ap.add_argument("--t-final", type=float, default=100.0)
    ap.add_argument("--seed", type=int, default=9)
    ap.add_argument("--implicit-timeout", type=float, default=120.0)
    ap.add_argument("--skip-implicit", action="store_true")
    ap.add_argument("--only", nargs="*", default=None, help="a subset of the methods, e.g. tpv_native numbalsoda")
    ap.add_argument("--json", default=None)
    args = ap.parse_args()
    P = Params()
    x0 = initial_state(args.seed)
    names = [n for n in LABELS if args.only is None or n in args.only]
    jax_used = "diffrax_tsit5" in names or not args.skip_implicit       # import JAX only when a JAX peer runs
    from numba_closed_loop import make
    rhs_nb = make(P)[0]
    w_nb = check_rhs(P, lambda t, z: rhs_nb(t, z), "numba")
    w_jax = float("nan")
    if jax_used:
        from jax_closed_loop import make_rhs
        f_jax = make_rhs(P)
        w_jax = check_rhs(P, lambda t, z: np.asarray(f_jax(t, z)), "JAX", n=50)
    load0 = os.getloadavg()
    M = Methods(P, x0, args.t_final)
    simulate(P, x0=x0, t_final=1.0)                                      # build/load tpv_sym's libraries
    simulate(P, x0=x0, t_final=1.0, native=False)
    if "diffrax_tsit5" in names:
        M._diffrax_solver()
    runs = {n: [] for n in names}
    for rep in range(args.reps):
        for n in names:
            runs[n].append(getattr(M, n)())
            print(f"rep {rep + 1}/{args.reps} {n}: {runs[n][-1]['wall']:.3f} s", file=sys.stderr, flush=True)
    implicit = None
    if not args.skip_implicit:
        import tempfile
        with tempfile.TemporaryDirectory() as tmp:
            implicit = run_implicit(args, tmp)
    load1 = os.getloadavg()

    ref_pos = runs["tpv_native"][0]["pos"] if "tpv_native" in runs else None
    rows = {}
    for n, rs in runs.items():
        r0 = rs[0]
        med = statistics.median(r["wall"] for r in rs)
        dist = None
        if ref_pos is not None and r0.get("pos") is not None and r0["pos"].shape == ref_pos.shape:
            dist = float(np.abs(r0["pos"] - ref_pos).max())
        rows[n] = {"label": LABELS[n], "median_s": med, "min_s": min(r["wall"] for r in rs),
                   "max_s": max(r["wall"] for r in rs), "finished": all(r["finished"] for r in rs),
                   "nsteps": r0.get("nsteps"), "nfev": r0.get("nfev"), "njev": r0.get("njev"),
                   "max_pos_diff_to_native_m": dist}
    if implicit is not None:
        dist = None
        if ref_pos is not None and implicit.get("pos") is not None:
            dist = float(np.abs(implicit["pos"] - ref_pos).max())
        rows["diffrax_kvaerno5"] = {"label": "diffrax Kvaerno5 (implicit, JAX, jit), one run",
                                    "median_s": implicit.get("wall") if implicit["finished"] else None,
                                    "finished": implicit["finished"], "nsteps": implicit.get("nsteps"),
                                    "nfev": None, "njev": None, "max_pos_diff_to_native_m": dist,
                                    "note": implicit.get("note", "")}
    finished_peers = [rows[n]["median_s"] for n in PEERS if n in rows and rows[n]["finished"]]
    best_peer = min(finished_peers) if finished_peers else None

    print(f"\nSection 5, seed {args.seed}, {args.t_final:g} s, rtol = atol = {RTOL:g}, nu_eps = {P.nu_eps:g}, "
          f"output every {DT * 1e3:g} ms; medians of {args.reps} interleaved runs")
    mach = machine()
    print(f"machine: {mach['cpu']}, {mach['cores']} cores, load average {load0[0]:.1f} at the start, "
          f"{load1[0]:.1f} at the end; Python {mach['python']}")
    vers = versions()
    print("versions: " + ", ".join(f"{k} {v}" for k, v in vers.items()))
    print("threads: " + ", ".join(f"{k}={os.environ[k]}" for k in THREAD_ENV))
    print(f"hand-written closed loops = tpv_sym's right-hand side: numba {w_nb:.1e}, JAX {w_jax:.1e} "
          f"(largest relative difference at random points)")
    if M.compile_s:
        print("one-time jit compile (not in the times): " + ", ".join(f"{k} {v:.1f} s" for k, v in M.compile_s.items()))
    print()
    print("| run | wall (s), median | min–max | steps | rhs evals | Jacobians | µs / step | max ‖p − p_native‖ (m) "
          "| best peer / this |")
    print("|---|---|---|---|---|---|---|---|---|")
    for n, r in rows.items():
        med = r["median_s"]
        wall = f"{med:.3f}" if med is not None and r["finished"] else "–"
        rng = f"{r['min_s']:.3f}–{r['max_s']:.3f}" if "min_s" in r else ""
        per = f"{med / r['nsteps'] * 1e6:.1f}" if med and r.get("nsteps") and r["finished"] else ""
        dist = f"{r['max_pos_diff_to_native_m']:.1e}" if r.get("max_pos_diff_to_native_m") is not None else ""
        ratio = f"{best_peer / med:.2f}" if best_peer and med and r["finished"] else ""
        fmt = (lambda v: "" if v is None else f"{v:,}".replace(",", " "))
        label = r["label"] + ("" if r["finished"] else f" ({r.get('note') or 'did not finish'})")
        print(f"| {label} | {wall} | {rng} | {fmt(r['nsteps'])} | {fmt(r['nfev'])} | {fmt(r['njev'])} | {per} "
              f"| {dist} | {ratio} |")
    if best_peer and "tpv_native" in rows:
        bp = min((n for n in PEERS if n in rows and rows[n]["finished"]), key=lambda n: rows[n]["median_s"])
        print(f"\nbest peer: {LABELS[bp]}, {best_peer:.3f} s; tpv_sym native is {best_peer / rows['tpv_native']['median_s']:.2f} "
              f"times faster (target 3)")
    if args.json:
        doc = {"machine": mach, "versions": vers, "threads": {k: os.environ[k] for k in THREAD_ENV},
               "load_average": [load0, load1], "rows": rows, "args": vars(args)}
        atomic_write(args.json, json.dumps(doc, indent=2) + "\n")


if __name__ == "__main__":
    main()
