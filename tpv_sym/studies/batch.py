"""Monte Carlo studies over the Section 5 initial conditions (``tpv-sym montecarlo``).

Run i draws x(0) = initial_state(seed + i), the same draw ``tpv-sym simulate --seed
<seed + i>`` makes, so every row of runs.csv is reproducible alone.  Optionally the
true mass and inertia are perturbed within Assumptions 1 and 3 and the disturbances
scaled within Assumptions 2 and 4 (drawn from the same per-run seed, recorded in the
row).  Runs go through any ``concurrent.futures.Executor``: local processes by
default, or Dask distributed (``pip install tpv_sym[dask]``).  runs.csv is rewritten
atomically as runs finish; SIGINT/SIGTERM stop cleanly and keep them, with a
summary that says interrupted; local workers never outlive the parent (see
``run_study`` and tpv_sym/cli/README.md, "Reliability").
"""
from __future__ import annotations

import csv
import ctypes
import json
import math
import os
import signal
import socket
import sys
import threading
import time
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from dataclasses import dataclass, field
from pathlib import Path
from urllib.parse import urlsplit

import numpy as np

from .. import interrupt, progress as progress_mod
from ..checks import finite
from ..files import atomic_open, atomic_write, begin_run, check_output_dir, read_runs  # noqa: F401 (read_runs)
from ..errors import ParameterError
from ..params.core import Params
from ..sim.run import check_horizon, initial_state, simulate
from ..sim.sampled import check_rate

__all__ = ["ROW_FIELDS", "PERTURB_FIELDS", "Study", "run_spec", "run_one", "command_rates", "MAX_RUNS", "CHECKPOINT_S",
           "DASK_CONNECT_S", "usable_cpus", "cap_workers", "make_executor", "close_executor", "run_study",
           "summarize", "worker_init"]

ROW_FIELDS = ["index", "seed", "p0x", "p0y", "p0z", "v0x", "v0y", "v0z", "q0x", "q0y", "q0z", "q0w",
              "status", "reason", "t_fail", "t_conv", "final_error", "max_F_over_Um", "min_kappa1",
              "min_kappa2", "wall_s", "max_T", "max_Gamma", "T_rate", "Gamma_rate"]
PERTURB_FIELDS = ["m", "Jx", "Jy", "Jz", "dist_scale"]


@dataclass(frozen=True)
class Study:
    """What a batch runs: n draws from ``seed``, with optional perturbations."""

    n: int
    seed: int = 0
    t_final: float = 100.0
    params: Params = field(default_factory=Params)
    p0_box: float = 10.0           # p(0) in [-p0_box, p0_box]^3 (Section 5: 10)
    v0_box: float = 2.0            # v(0) in [-v0_box, v0_box]^3 (Section 5: 2)
    perturb_mass: float = 0.0      # relative spread of the true m, kept within Assumption 1
    perturb_inertia: float = 0.0   # relative spread of the true J (Assumption 3)
    dist_scale_max: float = 1.0    # b, d scaled by U[dist_scale_min, dist_scale_max]
    dist_scale_min: float = 1.0
    sample_rate: float | None = None  # None: continuous (CVODES); else the sampled-data mode at this rate [Hz]

    @property
    def perturbed(self) -> bool:
        return bool(self.perturb_mass or self.perturb_inertia or self.dist_scale_max != 1.0
                    or self.dist_scale_min != 1.0)

    def validate(self) -> "Study":
        self.params.validate()
        for name in ("n", "seed"):        # NumPy integers (np.int64(3) from an array) are integers too
            v = getattr(self, name)
            if isinstance(v, np.integer):
                object.__setattr__(self, name, int(v))     # a frozen dataclass
        if isinstance(self.n, bool) or not isinstance(self.n, int) or self.n < 1:
            raise ParameterError("n", f"must be a positive integer, got {self.n!r}")
        if self.n > MAX_RUNS:
            raise ParameterError("n", f"at most {MAX_RUNS} runs per study (their rows are kept in memory), "
                                 f"got {self.n}; split it into studies with different --seed")
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0:
            raise ParameterError("seed", f"must be a non-negative integer, got {self.seed!r}")
        if self.sample_rate is not None:
            check_rate(self.sample_rate, 0.01, self.t_final, 1)      # the output step of every run
        for name in ("t_final", "p0_box", "v0_box"):
            finite(name, getattr(self, name), gt=0)
        check_horizon(self.t_final, 0.01)             # each run's rows (dt = 0.01 s), up front
        if not 0 <= self.perturb_mass < 1 or not 0 <= self.perturb_inertia < 1:
            raise ParameterError("perturb_mass", "relative perturbations must be in [0, 1)")
        if not 0 <= self.dist_scale_min <= self.dist_scale_max:
            raise ParameterError("dist_scale_max", "need 0 <= dist_scale_min <= dist_scale_max")
        P, a = self.params, self.perturb_mass
        worst = max(abs(1 / (P.m * (1 - a)) - P.theta0), abs(1 / (P.m * (1 + a)) - P.theta0))
        if worst > P.proj_B:
            raise ParameterError("perturb_mass", f"a true mass within m (1 +- {a}) gives |1/m - theta0| up to "
                                 f"{worst:.4g} > proj_B = {P.proj_B}: outside Assumption 1 / Remark 1")
        return self


def run_spec(study: Study, index: int) -> dict:
    """The draw of run ``index``: seed, x(0), and the perturbed plant and disturbance scale."""
    seed = study.seed + index
    x0 = initial_state(seed, study.p0_box, study.v0_box)     # tpv-sym simulate --seed <seed> draws the same
    P = study.params
    m, J, scale = P.m, tuple(P.J), 1.0
    if study.perturbed:
        prng = np.random.default_rng([seed, 1])               # separate stream: x(0) stays the paper's draw
        m = P.m * (1 + study.perturb_mass * prng.uniform(-1, 1))
        J = tuple(float(j * (1 + study.perturb_inertia * prng.uniform(-1, 1))) for j in P.J)
        scale = float(prng.uniform(study.dist_scale_min, study.dist_scale_max))
    return {"index": index, "seed": seed, "x0": x0, "m": float(m), "J": J, "dist_scale": scale}


def run_one(study: Study, index: int) -> dict:
    """Simulate run ``index`` and return its row (a dict of ROW_FIELDS, + PERTURB_FIELDS)."""
    spec = run_spec(study, index)
    params = study.params.replace(m=spec["m"], J=spec["J"]) if study.perturbed else study.params
    t0 = time.perf_counter()
    try:
        # the scale is a runtime parameter of the compiled closed loop (p = [par, plant_par, dist_scale]):
        # a scaled Disturbance expression per run would compile a new library for every run
        r = simulate(params, x0=spec["x0"], t_final=study.t_final, dist_scale=spec["dist_scale"],
                     sample_rate=study.sample_rate)
    except ParameterError as e:         # e.g. a scaled disturbance breaking Assumption 2
        row = _row(spec, "rejected", e.parameter, None, None, math.nan, math.nan, math.nan, math.nan,
                   time.perf_counter() - t0)
        row.update({"max_T": math.nan, "max_Gamma": math.nan, "T_rate": math.nan, "Gamma_rate": math.nan})
        return row
    F = r.signals["F"]
    row = _row(spec, r.status, r.reason_code if r.status != "converged" else "",
               float(r.t[-1]) if r.status == "failed" else None, r.t_conv, float(r.p_tilde_norm[-1]),
               float(np.max(np.abs(F)) / params.Um), float(np.min(r.state("kappa1"))),
               float(np.min(r.state("kappa2"))), time.perf_counter() - t0)
    # control effort: peak thrust T (63) and peak ||Gamma|| (44) over the run
    row.update({"max_T": float(np.max(r.signals["T"])),
                "max_Gamma": float(np.max(np.linalg.norm(r.signals["Gamma"], axis=1)))})
    # smoothness: mean rates of the commands over the run, |dT/dt| [N/s] and ||dGamma/dt|| [N m/s]
    row.update(command_rates(r.t, r.signals["T"], r.signals["Gamma"]))
    if study.perturbed:
        row.update({"m": spec["m"], "Jx": spec["J"][0], "Jy": spec["J"][1], "Jz": spec["J"][2],
                    "dist_scale": spec["dist_scale"]})
    return row


def command_rates(t, T, Gamma) -> dict:
    """{"T_rate": mean |dT/dt| [N/s], "Gamma_rate": mean ||dGamma/dt|| [N m/s]} over the output
    samples ``t`` of the thrust T (63) and the body moment Gamma (44): how rough the commands are
    (NaN for fewer than two samples)."""
    t = np.asarray(t, float)
    if t.size < 2:
        return {"T_rate": math.nan, "Gamma_rate": math.nan}
    dt = np.diff(t)
    dT = np.diff(np.asarray(T, float).reshape(t.size, -1), axis=0)
    dG = np.diff(np.asarray(Gamma, float).reshape(t.size, -1), axis=0)
    return {"T_rate": float(np.mean(np.linalg.norm(dT, axis=1) / dt)),
            "Gamma_rate": float(np.mean(np.linalg.norm(dG, axis=1) / dt))}


def _row(spec, status, reason, t_fail, t_conv, final_error, max_F, k1, k2, wall):
    x0 = spec["x0"]
    row = {"index": spec["index"], "seed": spec["seed"]}
    for k, name in enumerate(["p0x", "p0y", "p0z", "v0x", "v0y", "v0z", "q0x", "q0y", "q0z", "q0w"]):
        row[name] = float(x0[k])
    row.update({"status": status, "reason": reason, "t_fail": t_fail, "t_conv": t_conv,
                "final_error": final_error, "max_F_over_Um": max_F, "min_kappa1": k1, "min_kappa2": k2,
                "wall_s": wall})
    return row


MAX_RUNS = 1_000_000   # rows of one study: ~0.9 KB each in memory, ~0.26 KB in runs.csv (measured,
                       # benchmarks/memory_per_row.py)
CHECKPOINT_S = 5.0     # runs.csv is rewritten (atomically) at most this often while a study runs
DASK_CONNECT_S = 5.0   # how long to try a --scheduler address before giving up


def _watch_parent(parent_pid: int) -> None:
    while True:
        if os.getppid() != parent_pid:
            os._exit(1)
        time.sleep(0.5)


def worker_init(parent_pid: int) -> None:
    """Initializer of local worker processes: never outlive the parent.

    SIGINT is ignored (Ctrl-C reaches the whole process group; the parent decides and
    terminates the workers), SIGTERM ends the worker.  On Linux the kernel sends
    SIGKILL when the parent dies (PR_SET_PDEATHSIG), which covers a parent killed by
    SIGKILL; a thread that polls the parent's pid covers the other platforms."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    if hasattr(signal, "SIGHUP"):              # a closed terminal: as SIGINT, the parent decides
        signal.signal(signal.SIGHUP, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    if hasattr(signal, "SIGXCPU"):             # the worker's own CPU-time limit ends the worker, as SIGTERM
        signal.signal(signal.SIGXCPU, signal.SIG_DFL)
    if sys.platform.startswith("linux"):
        try:
            ctypes.CDLL(None, use_errno=True).prctl(1, signal.SIGKILL)   # PR_SET_PDEATHSIG = 1
        except (OSError, AttributeError):
            pass
    if os.getppid() != parent_pid:             # the parent died before the prctl took effect
        os._exit(1)
    threading.Thread(target=_watch_parent, args=(parent_pid,), daemon=True).start()


def usable_cpus() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:
        return os.cpu_count() or 1


def cap_workers(requested: int, n_runs: int, kind: str = "process") -> tuple[int, str]:
    """Workers actually started: at most one per run and, for local processes, one per
    usable CPU; and the note saying so ('' if nothing was capped)."""
    if isinstance(requested, bool) or not isinstance(requested, int) or requested < 1:
        raise ParameterError("workers", f"must be a positive integer, got {requested!r}")
    limit, why = n_runs, f"{n_runs} runs"
    if kind == "process" and usable_cpus() < limit:
        limit, why = usable_cpus(), f"{usable_cpus()} usable CPUs"
    if requested <= limit:
        return requested, ""
    return limit, f"note: --workers {requested} capped at {limit} ({why})"


def _check_scheduler(address: str) -> str:
    """Fail fast on a malformed or unreachable Dask scheduler address (one line, exit 2)."""
    url = urlsplit(address if "://" in address else "tcp://" + address)
    try:
        host, port = url.hostname, url.port
    except ValueError:
        host, port = None, None
    if url.scheme not in ("tcp", "tls") or not host or port is None or url.path not in ("", "/"):
        raise ParameterError("scheduler", f"{address!r} is not a scheduler address like tcp://host:8786")
    try:
        socket.create_connection((host, port), timeout=DASK_CONNECT_S).close()
    except OSError as e:
        raise ParameterError("scheduler", f"cannot connect to {address!r} "
                             f"({e.strerror or type(e).__name__})") from None
    return f"{url.scheme}://{host}:{port}"


def make_executor(kind: str = "process", workers: int = 2, address: str | None = None):
    """A concurrent.futures.Executor: local processes, or Dask (LocalCluster or a scheduler)."""
    if kind == "process":
        return ProcessPoolExecutor(max_workers=workers, initializer=worker_init, initargs=(os.getpid(),))
    if kind == "dask":
        try:
            from dask.distributed import Client, LocalCluster
        except ModuleNotFoundError:
            raise ParameterError("executor", "dask is not installed: pip install 'tpv_sym[dask]'") from None
        if address:
            address = _check_scheduler(address)
            try:
                client = Client(address, timeout=DASK_CONNECT_S)
            except (OSError, TimeoutError) as e:
                raise ParameterError("scheduler", f"no Dask scheduler answered at {address!r} "
                                     f"within {DASK_CONNECT_S:g} s ({type(e).__name__})") from None
        else:
            client = Client(LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                                         dashboard_address=None))
        ex = client.get_executor()
        ex._tpv_client = client              # closed with the executor by run_study
        return ex
    raise ParameterError("executor", f"unknown executor {kind!r}; use 'process' or 'dask'")


def _stop_workers(executor, grace: float = 2.0) -> None:
    """Terminate the local worker processes now (runs in progress are abandoned)."""
    procs = list((getattr(executor, "_processes", None) or {}).values())
    for p in procs:
        if p.is_alive():
            p.terminate()
    deadline = time.monotonic() + grace
    for p in procs:
        p.join(max(0.0, deadline - time.monotonic()))
        if p.is_alive():
            p.kill()
            p.join(1.0)


def close_executor(executor, wait=True):
    """Shut an executor down (cancelling what has not started); close a Dask client we made."""
    if not wait:
        _stop_workers(executor)
    try:
        executor.shutdown(wait=wait, cancel_futures=True)
    except TypeError:                      # executors without cancel_futures
        executor.shutdown(wait=wait)
    client = getattr(executor, "_tpv_client", None)
    if client is not None:
        client.close()
        cluster = getattr(client, "cluster", None)
        if cluster is not None:
            cluster.close()


def _error_row(study: Study, index: int, exc: BaseException) -> dict:
    """The row of a run whose worker raised (or died): status 'error', the exception in 'reason'."""
    msg = (str(exc).strip().splitlines() or [""])[0][:200]
    return _row(run_spec(study, index), "error", f"{type(exc).__name__}: {msg}".rstrip(": "), None, None,
                math.nan, math.nan, math.nan, math.nan, 0.0)


def _write_runs(path: Path, rows: list, fields: list) -> None:
    with atomic_open(path, "w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=fields)
        writer.writeheader()
        for row in rows:
            writer.writerow({k: _fmt(row.get(k)) for k in fields})


def run_study(study: Study, out_dir, executor=None, progress=True) -> dict:
    """Run every draw of ``study`` on ``executor`` (default: 2 local processes).

    Files (tpv_sym/files.py): summary.json of a previous study in ``out_dir`` is removed first and
    written last, so it always describes the runs.csv beside it; runs.csv is rewritten
    atomically as runs finish (at most every CHECKPOINT_S) and at the end.  A run whose
    worker raises becomes a row with status 'error'; the study goes on.  On SIGINT or
    SIGTERM (KeyboardInterrupt) the workers are terminated at once, the finished rows
    kept, and summary.json says ``interrupted: true`` and by which signal.  Returns the
    summary."""
    study.validate()
    out = check_output_dir(out_dir, "out", files=("runs.csv", "summary.json"))
    begin_run(out, "summary.json")
    fields = ROW_FIELDS + (PERTURB_FIELDS if study.perturbed else [])
    own = executor is None
    executor = executor or make_executor("process", min(2, study.n))
    rows, interrupted = [], None
    bar = progress_mod.bar(study.n, "montecarlo", unit="run", quiet=not progress)
    n_conv = 0
    t0 = time.perf_counter()
    _write_runs(out / "runs.csv", rows, fields)
    last = time.monotonic()
    index, pending, every = {}, set(), CHECKPOINT_S
    # at most `window` runs submitted ahead: memory stays flat for any n, and a signal has
    # little to cancel
    window = max(8, 4 * int(getattr(executor, "_max_workers", 0) or 16))
    try:
        while pending or len(index) < study.n:
            while len(index) < study.n and len(pending) < window:
                f = executor.submit(run_one, study, len(index))
                index[f] = len(index)
                pending.add(f)
            done, pending = wait(pending, return_when=FIRST_COMPLETED)
            interrupt.check()      # a signal whose KeyboardInterrupt was swallowed elsewhere
            for f in done:
                try:
                    row = f.result()
                except Exception as e:             # a worker raised or died: record it, go on
                    row = _error_row(study, index[f], e)
                rows.append(row)
                n_conv += row["status"] == "converged"
                bar.set_postfix_str(f"converged {n_conv}")
                bar.update(1)
            if time.monotonic() - last > every:
                w0 = time.monotonic()
                _write_runs(out / "runs.csv", rows, fields)
                last = time.monotonic()
                every = max(CHECKPOINT_S, 10 * (last - w0))   # rewriting costs O(rows): <~10% of the time
    except KeyboardInterrupt as e:
        interrupted = interrupt.name(interrupt.exit_code(e))
        bar.close()
        sys.stderr.write(f"interrupted ({interrupted}): keeping the {len(rows)} finished runs\n")
    finally:
        bar.close()
        if own or interrupted:
            close_executor(executor, wait=not interrupted)
    wall = time.perf_counter() - t0
    with interrupt.finishing():        # a signal now waits for runs.csv and summary.json
        _write_runs(out / "runs.csv", rows, fields)
        summary = summarize(rows, study, wall, bool(interrupted))
        summary["interrupted_by"] = interrupted
        atomic_write(out / "summary.json", json.dumps(summary, indent=2) + "\n")
    return summary


def _fmt(v):
    if v is None:
        return ""
    if isinstance(v, float):
        return "" if math.isnan(v) else repr(v)
    return v


def summarize(rows, study: Study, wall: float, interrupted: bool = False) -> dict:
    by_status, by_reason = {}, {}
    for r in rows:
        by_status[r["status"]] = by_status.get(r["status"], 0) + 1
        if r["reason"]:
            by_reason[r["reason"]] = by_reason.get(r["reason"], 0) + 1
    tc = np.array([r["t_conv"] for r in rows if r["t_conv"] is not None], dtype=float)
    q = {f"q{int(p * 100):02d}": float(np.quantile(tc, p)) for p in (0.05, 0.25, 0.5, 0.75, 0.95)} if tc.size else {}
    return {
        "runs": len(rows), "requested": study.n, "interrupted": interrupted,
        "converged_fraction": by_status.get("converged", 0) / len(rows) if rows else None,
        "by_status": by_status, "by_reason": by_reason,
        "t_conv_quantiles": q, "wall_s": wall, "runs_per_s": len(rows) / wall if wall > 0 else None,
        "time_in_runs_s": float(sum(r["wall_s"] for r in rows)),
        "time_in_failing_runs_s": float(sum(r["wall_s"] for r in rows if r["status"] == "failed")),
        "study": {"n": study.n, "seed": study.seed, "t_final": study.t_final, "p0_box": study.p0_box,
                  "v0_box": study.v0_box, "perturb_mass": study.perturb_mass,
                  "perturb_inertia": study.perturb_inertia, "dist_scale_min": study.dist_scale_min,
                  "dist_scale_max": study.dist_scale_max, "sample_rate": study.sample_rate},
        "cost_by_status": _cost_by_status(rows),
        "params": study.params.to_dict(),
    }


def _cost_by_status(rows) -> dict:
    """Wall time per run by outcome (converged, not_converged, failed, ...): runs, total,
    mean and median seconds (what a batch spends on each kind of run)."""
    out = {}
    for status in sorted({r["status"] for r in rows}):
        w = sorted(float(r["wall_s"]) for r in rows if r["status"] == status)
        out[status] = {"runs": len(w), "total_s": float(sum(w)), "mean_s": float(sum(w) / len(w)),
                       "median_s": float(w[len(w) // 2] if len(w) % 2 else (w[len(w) // 2 - 1] + w[len(w) // 2]) / 2)}
    return out
