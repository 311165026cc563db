"""Signals: SIGINT/SIGTERM to simulate and montecarlo, a killed parent,
a second signal.  Each case runs in a subprocess and the signal arrives at a point the
test controls (a hook installed by the test script, not by tpv_sym)."""
import csv
import json
import os
import signal
import subprocess
import sys
import textwrap
import time
from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pytest

from tpv_sym.studies import batch
from tpv_sym.sim.run import simulate

# simulate, with a signal sent to itself when CVODES is called for the 3rd time (after 2
# chunks of 0.25 s): the run must stop, write the partial run and exit 130/143.
SIM = textwrap.dedent("""
    import importlib, os, signal, sys
    S = importlib.import_module("tpv_sym.sim.run")
    real, calls = S._integrate, []
    def hooked(*a, **k):
        calls.append(1)
        if len(calls) == 3:
            os.kill(os.getpid(), getattr(signal, sys.argv[1]))
        return real(*a, **k)
    S._integrate = hooked
    from tpv_sym.cli import main
    sys.exit(main(["simulate", "--t-final", "5", "--out", sys.argv[2]]))
""")


@pytest.mark.parametrize("sig,code", [("SIGINT", 130), ("SIGTERM", 143), ("SIGXCPU", 152)])
def test_signal_to_simulate_is_not_swallowed(tmp_path, sig, code):
    # the hook is in the CasADi path's chunk loop (the native path is one C call: test_native.py)
    p = subprocess.run([sys.executable, "-c", SIM, sig, str(tmp_path)], capture_output=True, text=True,
                       timeout=60, env={**os.environ, "TPV_SYM_NATIVE": "0"})
    assert p.returncode == code, p.stderr[-800:]
    assert f"interrupted ({sig})" in p.stderr and "Traceback" not in p.stderr
    doc = json.loads((tmp_path / "params.json").read_text())
    assert doc["status"] == "interrupted" and sig in doc["reason"]
    data = np.loadtxt(tmp_path / "trajectory.csv", delimiter=",", skiprows=1)
    assert data.shape[0] == doc["trajectory"]["rows"] == 51        # x(0) + the 2 finished chunks
    # what is kept is exactly the uninterrupted run up to there
    ref = simulate(t_final=0.5, native=False)
    assert np.array_equal(data[:, 1:14], ref.x)


# the console script (`from tpv_sym.cli import main; sys.exit(main())`) with the first import of
# CasADi held up until the test has sent SIGINT: a Ctrl-C while the command starts
DURING_IMPORT = textwrap.dedent("""
    import importlib.abc, os, sys, time
    ready, out = sys.argv[1], sys.argv[2]
    class HoldCasadi(importlib.abc.MetaPathFinder):
        def find_spec(self, name, path=None, target=None):
            if name == "casadi":
                open(ready, "w").close()
                time.sleep(120)
            return None
    sys.meta_path.insert(0, HoldCasadi())
    sys.argv = ["tpv-sym", "simulate", "--t-final", "1", "--out", out]
    from tpv_sym.cli import main
    sys.exit(main())
""")


def test_sigint_while_the_command_imports(tmp_path):
    ready = tmp_path / "importing"
    p = subprocess.Popen([sys.executable, "-c", DURING_IMPORT, str(ready), str(tmp_path / "run")],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 120
        while not ready.exists() and p.poll() is None and time.monotonic() < deadline:
            time.sleep(0.05)
        assert ready.exists(), p.communicate(timeout=10)
        p.send_signal(signal.SIGINT)
        _, err = p.communicate(timeout=60)
    finally:
        if p.poll() is None:
            p.kill()
    assert p.returncode == 130 and err.strip() == "tpv-sym: interrupted (SIGINT)", err[-800:]
    assert not (tmp_path / "run").exists()


def test_import_tpv_sym_is_light():
    code = ("import sys, tpv_sym, tpv_sym.cli; assert 'casadi' not in sys.modules, 'casadi imported'; "
            "from tpv_sym import Controller, Params, simulate, __version__; import tpv_sym.sim.run as r; "
            "assert simulate is r.simulate and callable(Controller) and Params().k1 > 0; "
            "import tpv_sym as t; assert t.sim.run is r and 'Controller' in dir(t)")
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert p.returncode == 0, p.stderr[-800:]


# montecarlo with 2 local workers: run 0 is real and short; runs >= 1 announce themselves
# with a file and then hang, so when the test signals the parent, 1 row is finished and
# 2 workers are busy.
MC = textwrap.dedent("""
    import os, sys, time
    import tpv_sym.studies.batch as B
    real = B.run_one
    def run_one(study, index):
        if index == 0:
            return real(study, 0)
        open(os.path.join(sys.argv[1], f"started_{index}"), "w").close()
        time.sleep(120)
    B.run_one = run_one
    from tpv_sym.cli import main
    sys.exit(main(["montecarlo", "--n", "6", "--workers", "2", "--t-final", "0.3", "--quiet",
                   "--out", os.path.join(sys.argv[1], "mc")]))
""")


def _children(pid):
    kids = []
    for d in os.listdir("/proc"):
        if d.isdigit():
            try:
                with open(f"/proc/{d}/stat") as fh:
                    fields = fh.read().rsplit(")", 1)[1].split()
            except OSError:
                continue
            if int(fields[1]) == pid:
                kids.append(int(d))
    return kids


def _alive(pid):
    try:
        with open(f"/proc/{pid}/stat") as fh:
            return fh.read().rsplit(")", 1)[1].split()[0] != "Z"
    except OSError:
        return False


def _start_batch(tmp_path, env=None):
    (tmp_path / "mc").mkdir()
    (tmp_path / "mc" / "summary.json").write_text('{"runs": 99, "from": "an earlier study"}')
    proc = subprocess.Popen([sys.executable, "-c", MC, str(tmp_path)], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, env=env)
    deadline = time.monotonic() + 60
    while len(list(tmp_path.glob("started_*"))) < 2:
        assert proc.poll() is None and time.monotonic() < deadline, proc.communicate()[1][-800:]
        time.sleep(0.05)
    workers = _children(proc.pid)
    assert len([w for w in workers if _alive(w)]) >= 2
    return proc, workers


def _no_orphans(workers, within=5.0):
    deadline = time.monotonic() + within
    while any(_alive(w) for w in workers) and time.monotonic() < deadline:
        time.sleep(0.05)
    return [w for w in workers if _alive(w)]


def test_sigterm_to_montecarlo_writes_summary_and_stops_workers(tmp_path):
    proc, workers = _start_batch(tmp_path)
    proc.send_signal(signal.SIGTERM)
    out, err = proc.communicate(timeout=20)
    assert proc.returncode == 143, err[-800:]
    assert "Traceback" not in err and "interrupted (SIGTERM)" in err
    summary = json.loads((tmp_path / "mc" / "summary.json").read_text())
    assert summary["interrupted"] is True and summary["interrupted_by"] == "SIGTERM"
    assert summary["runs"] == 1 and summary["requested"] == 6
    with open(tmp_path / "mc" / "runs.csv", newline="") as fh:
        assert [r["index"] for r in csv.DictReader(fh)] == ["0"]
    assert _no_orphans(workers) == []


def test_killed_parent_takes_its_workers_along(tmp_path):
    proc, workers = _start_batch(tmp_path)
    proc.kill()                                   # SIGKILL: no handler runs in the parent
    proc.communicate(timeout=20)
    assert _no_orphans(workers) == []
    # the earlier study's summary was removed before the first run: the folder says "unfinished"
    assert not (tmp_path / "mc" / "summary.json").exists()


def test_second_signal_ends_at_once(tmp_path):
    # make the clean-up after the first signal hang, as a stuck worker or file system would
    hang = MC.replace("B.run_one = run_one", "B.run_one = run_one\nB._stop_workers = lambda *a, **k: "
                      "time.sleep(120)")
    proc = subprocess.Popen([sys.executable, "-c", hang, str(tmp_path)], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    while len(list(tmp_path.glob("started_*"))) < 2:
        assert proc.poll() is None
        time.sleep(0.05)
    workers = _children(proc.pid)
    proc.send_signal(signal.SIGINT)
    time.sleep(0.5)
    t0 = time.monotonic()
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=10)
    assert time.monotonic() - t0 < 5 and proc.returncode == 130
    assert "second signal" in err
    assert _no_orphans(workers) == []


def test_worker_exception_becomes_an_error_row_and_the_study_goes_on(tmp_path, monkeypatch):
    real = batch.run_one

    def run_one(study, index):
        if index == 1:
            raise ZeroDivisionError("boom in a worker")
        return real(study, index)
    monkeypatch.setattr(batch, "run_one", run_one)
    (tmp_path / "summary.json").write_text('{"stale": true}')
    with ThreadPoolExecutor(1) as ex:
        summary = batch.run_study(batch.Study(n=3, t_final=0.2), tmp_path, ex, progress=False)
    assert summary["runs"] == 3 and summary["by_status"]["error"] == 1
    rows = batch.read_runs(tmp_path / "runs.csv")
    err = [r for r in rows if r["status"] == "error"]
    assert len(err) == 1 and err[0]["index"] == "1" and "ZeroDivisionError: boom" in err[0]["reason"]
    assert json.loads((tmp_path / "summary.json").read_text())["runs"] == 3


def test_workers_capped_at_runs_and_cpus():
    assert batch.cap_workers(1000, 12)[0] == min(12, batch.usable_cpus())
    assert "capped" in batch.cap_workers(1000, 12)[1]
    assert batch.cap_workers(1, 12) == (1, "")
    assert batch.cap_workers(8, 3, "dask")[0] == 3


VERIFY = textwrap.dedent("""
    import importlib, os, signal, sys
    V = importlib.import_module("tpv_sym.verify")
    real = V.GROUPS[1].entries
    def hooked(ck):
        for i, e in enumerate(real(ck)):
            yield e
            if i == 1:
                os.kill(os.getpid(), signal.SIGTERM)
    V.GROUPS[1].entries = hooked
    from tpv_sym.cli import main
    sys.exit(main(["verify", "--samples", "3", "--quiet", "--out", sys.argv[1]]))
""")


def test_sigterm_to_verify_keeps_the_previous_report(tmp_path):
    report = tmp_path / "report.json"
    report.write_text('["the previous report"]\n')
    p = subprocess.run([sys.executable, "-c", VERIFY, str(report)], capture_output=True, text=True, timeout=120)
    assert p.returncode == 143, p.stderr[-800:]
    assert "entries: " in p.stdout and "interrupted after" in p.stderr and "Traceback" not in p.stderr
    assert report.read_text() == '["the previous report"]\n'
    assert [f.name for f in tmp_path.iterdir()] == ["report.json"]


# A long C call that releases the GIL (as the native CVODES driver does): Python runs
# signal handlers only when it returns, so the second signal must be seen elsewhere.
SPIN = textwrap.dedent("""
    import ctypes, subprocess, sys, tempfile, os
    d = tempfile.mkdtemp()
    open(os.path.join(d, "spin.c"), "w").write(
        "#include <time.h>\\nvoid spin(double s){struct timespec a,b;clock_gettime(CLOCK_MONOTONIC,&a);"
        "do clock_gettime(CLOCK_MONOTONIC,&b); while(b.tv_sec-a.tv_sec+1e-9*(b.tv_nsec-a.tv_nsec)<s);}")
    subprocess.run(["gcc", "-O1", "-shared", "-fPIC", "-o", os.path.join(d, "spin.so"), os.path.join(d, "spin.c")],
                   check=True)
    spin = ctypes.CDLL(os.path.join(d, "spin.so")).spin
    spin.argtypes = [ctypes.c_double]
    from tpv_sym import interrupt
    interrupt.install()
    print("ready", flush=True)
    spin(60.0)
    print("returned", flush=True)
""")


def test_second_signal_ends_a_long_c_call_at_once():
    proc = subprocess.Popen([sys.executable, "-c", SPIN], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True)
    assert proc.stdout.readline().strip() == "ready"
    time.sleep(0.3)
    proc.send_signal(signal.SIGINT)          # the first: waits for the C call (60 s)
    time.sleep(0.5)
    assert proc.poll() is None
    proc.send_signal(signal.SIGINT)          # the second: ends the process now
    out, err = proc.communicate(timeout=20)  # far less than the 60 s the call would take
    assert proc.returncode == 130 and "second signal" in err and "returned" not in out


# verify (which tune runs for every validated preset, among SQLAlchemy's GC callbacks): a
# SIGINT that arrives in a weakref callback while the second entry is computed (where a
# KeyboardInterrupt would be printed and lost) stops it when that entry is done: verify.run
# defers it (interrupt.guard) to interrupt.check() after every entry (without the check all
# 4 entries of the group ran).
VERIFY_SWALLOWED = textwrap.dedent("""
    import signal, weakref
    from tpv_sym import interrupt, verify
    real = verify.kinematics.entries
    class A: pass
    def hooked(ck):
        for i, e in enumerate(real(ck)):
            yield e
            if i == 0:
                a = A()
                r = weakref.ref(a, lambda _: signal.raise_signal(signal.SIGINT))
                del a                                  # the handler's exception is printed, then lost
    verify.kinematics.entries = hooked
    verify.GROUPS = (verify.kinematics,)
    interrupt.install()
    try:
        entries = verify.run(samples=5)
        print("finished", len(entries))
    except KeyboardInterrupt as e:
        print("interrupted after", len(e.entries), interrupt.exit_code())
""")


def test_swallowed_signal_stops_verify_at_the_next_entry():
    r = subprocess.run([sys.executable, "-c", VERIFY_SWALLOWED], capture_output=True, text=True, timeout=60)
    assert r.stdout.strip() == "interrupted after 2 130", (r.stdout, r.stderr[-800:])
    assert "Exception ignored" not in r.stderr      # deferred: nothing raised in the callback


# interrupt.guard (the CasADi chunk loop, the sampled Python loop): the first signal raises
# nothing where it lands (inside CasADi that made a solver failure, or "SystemError:
# DM.__array__ returned a result with an exception set", exit 70, seen once in the sampled
# fallback); g.check() raises it at the loop boundary; a second one is not deferred.
GUARD = textwrap.dedent("""
    import signal, sys
    from tpv_sym import interrupt
    if sys.argv[1] == "cli":
        interrupt.install()
    with interrupt.guard() as g:
        signal.raise_signal(getattr(signal, sys.argv[2]))     # the handler runs here
        print("deferred", flush=True)
        try:
            g.check()
        except KeyboardInterrupt as e:
            print("check raised", type(e).__name__, interrupt.exit_code(e), flush=True)
        signal.raise_signal(signal.SIGINT)                    # a second signal
        print("went on after the second", flush=True)
""")


@pytest.mark.parametrize("mode,sig,expect,code", [
    ("cli", "SIGINT", "check raised KeyboardInterrupt 130", 130),
    ("cli", "SIGTERM", "check raised Terminated 143", 130),
    ("library", "SIGINT", "check raised KeyboardInterrupt 130", -signal.SIGINT)])
def test_guard_defers_the_first_signal_to_check(mode, sig, expect, code):
    r = subprocess.run([sys.executable, "-c", GUARD, mode, sig], capture_output=True, text=True, timeout=60)
    assert r.stdout.splitlines() == ["deferred", expect], (r.stdout, r.stderr[-800:])
    # the second signal: under install() an exit at once (130, SIGINT), with Python's default
    # handler a KeyboardInterrupt where it lands (uncaught here: Python ends by SIGINT)
    assert r.returncode == code and ("second signal" in r.stderr) == (mode == "cli"), r.stderr[-800:]


# tune: a SIGINT landing in Optuna's bookkeeping after a trial (its _tell_with_warning) ended
# in "UnboundLocalError: updated_state", exit 70 (seen in test_tune's Ctrl-C test); the hook
# sends it there, at the end of the first trial's bookkeeping.
TUNE_TELL = textwrap.dedent("""
    import signal, sys
    import optuna.study._optimize as O
    real = O._tell_with_warning
    def tell(*a, **k):
        signal.raise_signal(signal.SIGINT)
        return real(*a, **k)
    O._tell_with_warning = tell
    from tpv_sym.cli import main
    sys.exit(main(["tune", "--out", sys.argv[1], "--draws", "1", "--horizon", "0.2", "--prune-after", "0",
                   "--startup-trials", "5", "--validate-top", "0", "--quiet", "--workers", "1", "--trials", "5"]))
""")


def test_sigint_in_optunas_bookkeeping_ends_tune_with_130(tmp_path):
    pytest.importorskip("optuna")
    r = subprocess.run([sys.executable, "-c", TUNE_TELL, str(tmp_path / "t")], capture_output=True, text=True,
                       timeout=120)
    assert r.returncode == 130 and "internal error" not in r.stderr, r.stderr[-800:]
    assert json.loads((tmp_path / "t" / "summary.json").read_text())["interrupted"] is True
    rows = list(csv.DictReader(open(tmp_path / "t" / "trials.csv", newline="")))
    assert [row["state"] for row in rows] == ["COMPLETE"]       # the trial that was being recorded is kept


# a signal during an interval proof (verify --method interval, up to --budget CPU seconds
# each) is taken at the next box of the branch and bound, not at the end of the proof.
VERIFY_PROOF = textwrap.dedent("""
    import signal
    from tpv_sym import interrupt, verify
    from tpv_sym.verify import interval
    real, calls = interval.Program.interval, []
    def counted(self, inputs, **kw):
        calls.append(1)
        if len(calls) == 20:
            signal.raise_signal(signal.SIGINT)
        return real(self, inputs, **kw)
    interval.Program.interval = counted
    verify.GROUPS = (verify.bounds,)
    interrupt.install()
    try:
        verify.run(samples=5, method="interval", budget=60)
        print("finished", len(calls))
    except KeyboardInterrupt as e:
        print("interrupted", len(calls) - 20, interrupt.exit_code(e))
""")


def test_signal_during_an_interval_proof_stops_at_the_next_box():
    r = subprocess.run([sys.executable, "-c", VERIFY_PROOF], capture_output=True, text=True, timeout=120)
    words = r.stdout.split()
    assert words[0] == "interrupted" and words[2] == "130", (r.stdout, r.stderr[-800:])
    assert int(words[1]) <= 3          # interval evaluations after the signal: those of the box in hand


def test_check_raises_after_a_swallowed_signal():
    """A KeyboardInterrupt raised inside a weakref callback (as SQLAlchemy's run during
    garbage collection) is printed as "Exception ignored" and lost; interrupt.check() at a
    loop boundary must still end the loop (this is how tune lost a Ctrl-C)."""
    code = (
        "import signal, weakref\n"
        "from tpv_sym import interrupt\n"
        "interrupt.install()\n"
        "class A: pass\n"
        "a = A()\n"
        "r = weakref.ref(a, lambda _: signal.raise_signal(signal.SIGINT))\n"
        "del a\n"
        "print('went on')\n"
        "try:\n"
        "    interrupt.check()\n"
        "except KeyboardInterrupt:\n"
        "    print('check raised', interrupt.exit_code())\n"
    )
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert "Exception ignored" in r.stderr          # the handler's own exception was lost ...
    assert r.stdout.split("\n")[:2] == ["went on", "check raised 130"], (r.stdout, r.stderr)


# The first signal during the one C call of the native CVODES driver (or of the sampled-data
# driver) must stop it promptly, not when the whole horizon is done: the hook only marks the
# moment the call starts; the driver itself must notice the flag interrupt.py sets.
LONG_CALL = textwrap.dedent("""
    import os, sys
    from tpv_sym.sim.run import dist_mod, ref_mod
    out, mode = sys.argv[2], sys.argv[3]
    if mode == "native":
        from tpv_sym.sim import native
        lib, _ = native.simulator(ref_mod.helix(), dist_mod.section5())
        args = ["--t-final", "10000", "--dt", "0.05"]
    elif mode == "sampled":
        from tpv_sym.sim import sampled as sampled_sim
        lib, _ = sampled_sim.library(ref_mod.helix(), dist_mod.section5())
        # 5000 s (Section 5's law sampled at 1 kHz fails at 5392 s: kappa1 decays to 0)
        args = ["--t-final", "5000", "--dt", "0.5", "--sample-rate", "1000", "--substeps", "4"]
    else:   # the Python loop of the sampled mode without a compiler (TPV_SYM_NATIVE=0): ~1000 samples/s
        from tpv_sym.sim import sampled as lib
        lib.fn = lib._python_run
        args = ["--t-final", "100", "--dt", "0.01", "--sample-rate", "1000"]
    assert lib is not None, "no compiled driver"
    real = lib.fn
    def marked(*a):
        open(os.path.join(out, "..", "started"), "w").close()
        return real(*a)
    lib.fn = marked
    if mode == "fallback":
        lib._python_run = marked
    from tpv_sym.cli import main
    sys.exit(main(["simulate", "--quiet", *args, "--out", out]))
""")


def _cpu_seconds(pid):
    """User + system CPU time of process ``pid`` (Linux /proc), None where unreadable."""
    try:
        fields = open(f"/proc/{pid}/stat").read().rsplit(")", 1)[1].split()
    except OSError:
        return None
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def _wait_cpu(pid, seconds, deadline):
    """Until ``pid`` has used ``seconds`` more of CPU (a wall-clock sleep elsewhere): on a loaded
    machine a wall-clock second may hold a tenth of the work."""
    start = _cpu_seconds(pid)
    if start is None:
        time.sleep(seconds)
        return
    while time.monotonic() < deadline:
        now = _cpu_seconds(pid)
        if now is None or now - start >= seconds:
            return
        time.sleep(0.05)


@pytest.mark.parametrize("mode,sig,code", [("native", "SIGINT", 130), ("sampled", "SIGTERM", 143),
                                           ("fallback", "SIGINT", 130)])
def test_first_signal_stops_a_long_driver_call(tmp_path, monkeypatch, mode, sig, code):
    from tpv_sym import files as io
    from tpv_sym.sim import native
    if mode == "native" and not native.available():
        pytest.skip(f"native path not available here: {native.unavailable_reason()}")
    out = tmp_path / "run"
    out.mkdir()
    env = {**os.environ, "TPV_SYM_NATIVE": "0"} if mode == "fallback" else None
    proc = subprocess.Popen([sys.executable, "-c", LONG_CALL, sig, str(out), mode], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, env=env)
    deadline = time.monotonic() + 60
    while not (tmp_path / "started").exists():
        assert proc.poll() is None and time.monotonic() < deadline, proc.communicate()[1][-800:]
        time.sleep(0.05)
    _wait_cpu(proc.pid, 1.0, deadline=time.monotonic() + 60)     # ~1 s of the driver's work, whatever the load
    proc.send_signal(getattr(signal, sig))
    try:   # the whole call takes ~40 s native (10^4 s), ~10 s sampled, ~90 s fallback; stopping ~1 s
        _, err = proc.communicate(timeout=20)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.communicate()
        pytest.fail(f"the first {sig} did not stop the {mode} driver's C call within 20 s")
    assert proc.returncode == code, err[-800:]
    assert f"interrupted ({sig})" in err and "Traceback" not in err
    doc = json.loads((out / "params.json").read_text())
    assert doc["status"] == "interrupted" and sig in doc["reason"]
    data = np.loadtxt(out / "trajectory.csv", delimiter=",", skiprows=1)
    dt = doc["settings"]["dt"]
    # a part of the horizon (at most half: a run that went on would have more rows), consistent
    # with params.json (rows, SHA-256) and with its own times
    assert 20 < data.shape[0] == doc["trajectory"]["rows"] < int(doc["t_final"] / dt) // 2
    assert doc["trajectory"]["sha256"] == io.sha256_file(out / "trajectory.csv")
    assert np.allclose(data[:, 0], dt * np.arange(data.shape[0]))
    assert f"after t = {data[-1, 0]:.4g} s" in doc["reason"]
    # the rows kept are the run's own: the start equals a short run with the same settings
    kw = {"native": mode == "native"}
    if mode != "native":
        kw = {"sample_rate": 1000.0, "substeps": 4 if mode == "sampled" else 1}
    if mode == "fallback":
        monkeypatch.setenv("TPV_SYM_NATIVE", "0")
    ref = simulate(t_final=20 * dt, dt=dt, **kw)
    assert np.array_equal(data[:21, 1:14], ref.x)


def _descendants(pid):
    out, todo = [], [pid]
    while todo:
        kids = _children(todo.pop())
        out += kids
        todo += kids
    return out


def _cmdline(pid):
    try:
        with open(f"/proc/{pid}/cmdline") as fh:
            return fh.read().replace("\0", " ")
    except OSError:
        return ""


def test_killed_parent_takes_its_dask_workers_along(tmp_path):
    """SIGKILL to `montecarlo --executor dask` (a LocalCluster: its nannies live in the parent,
    its 2 worker processes are spawned children): no process of it is left (~4 s in all)."""
    pytest.importorskip("distributed")
    proc = subprocess.Popen([sys.executable, "-m", "tpv_sym", "montecarlo", "--executor", "dask", "--workers", "2",
                             "--n", "64", "--t-final", "300", "--quiet", "--out", str(tmp_path / "mc")],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    deadline = time.monotonic() + 60
    while sum("spawn_main" in _cmdline(p) for p in _descendants(proc.pid) if _alive(p)) < 2:
        assert proc.poll() is None and time.monotonic() < deadline, proc.communicate()[1].decode()[-800:]
        time.sleep(0.1)
    time.sleep(2.0)                               # the workers are running the study's draws
    tree = _descendants(proc.pid)
    assert proc.poll() is None and sum("spawn_main" in _cmdline(p) for p in tree) >= 2
    proc.kill()                                   # nothing runs in the parent after this
    proc.communicate(timeout=20)
    assert _no_orphans(tree, within=10.0) == []


# Library use (no interrupt.install(), Python's default SIGINT handler): Ctrl-C during the
# native driver's call stops it too, and simulate raises KeyboardInterrupt with the partial run.
LIBRARY_CALL = textwrap.dedent("""
    import os, sys, time
    from tpv_sym.sim import native
    from tpv_sym.sim.run import dist_mod, ref_mod, simulate
    lib, _ = native.simulator(ref_mod.helix(), dist_mod.section5())
    real = lib.fn
    def marked(*a):
        open(sys.argv[1], "w").close()
        return real(*a)
    lib.fn = marked
    t0 = time.monotonic()
    try:
        simulate(t_final=10000.0, dt=0.05)
        print("finished")
    except KeyboardInterrupt as e:
        r = e.result
        print(r.status, r.t.size, r.t[-1] < 5000, f"{time.monotonic() - t0:.1f}")
    r = simulate(t_final=1.0)                          # the next run is not stopped by a stale flag
    print(r.t.size)
""")


def test_ctrl_c_stops_a_long_native_call_in_library_use(tmp_path):
    from tpv_sym.sim import native
    if not native.available():
        pytest.skip(f"native path not available here: {native.unavailable_reason()}")
    marker = tmp_path / "started"
    proc = subprocess.Popen([sys.executable, "-c", LIBRARY_CALL, str(marker)], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 60
    while not marker.exists():
        assert proc.poll() is None and time.monotonic() < deadline, proc.communicate()[1][-800:]
        time.sleep(0.05)
    time.sleep(1.0)
    proc.send_signal(signal.SIGINT)
    try:                                      # the whole call takes ~40 s
        out, err = proc.communicate(timeout=20)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.communicate()
        pytest.fail("Ctrl-C did not stop the native driver's call within 20 s")
    lines = out.split()
    assert proc.returncode == 0 and lines[0] == "interrupted" and lines[2] == "True", (out, err[-800:])
    assert int(lines[1]) > 20 and lines[-1] == "101"
