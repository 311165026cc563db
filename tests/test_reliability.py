"""Bad input, signals, special files and other users on the newer surfaces (sampled
driver, replay, tune, Controller, cache): each case of the reliability table in
tpv_sym/cli/README.md has its test here."""
import ctypes
import json

import numpy as np
import pytest

from conftest import SIGNAL_DURING_NATIVE_RUN
from tpv_sym.build.cargs import c_args, c_value, int_range
from tpv_sym.cli import app as cli
from tpv_sym.params import ParameterError, Params
from tpv_sym.sim.run import simulate

INT_MAX = int_range(ctypes.c_int)[1]


def one_line_error(capsys, *argv, match, code=2):
    rc = cli.main(list(argv))
    err = capsys.readouterr().err
    lines = [line for line in err.splitlines() if line.strip()]
    assert rc == code, err
    assert len(lines) == 1 and lines[0].startswith("tpv-sym: error: ") and match in lines[0], err
    return lines[0]


# ---- 1. integers crossing into C ------------------------------------------------------

def test_c_value_refuses_what_does_not_fit():
    assert c_value("n", INT_MAX, ctypes.c_int) == INT_MAX
    for bad in (INT_MAX + 1, 2**32, 2**32 + 1, -(2**31) - 1):
        with pytest.raises(ParameterError, match="does not fit the C int"):
            c_value("n", bad, ctypes.c_int)
    with pytest.raises(ParameterError, match="must be an integer"):
        c_value("n", 3.0, ctypes.c_long)
    with pytest.raises(ParameterError, match="representable as a C double"):
        c_value("x", 10**400, ctypes.c_double)
    assert c_args([ctypes.c_int, ctypes.c_double], [("v", -3), ("x", 2)], "f()") == (-3, 2.0)
    with pytest.raises(ParameterError, match="^v: 4294967297 does not fit the C int of f"):
        c_args([ctypes.c_int], [("v", 2**32 + 1)], "f()")


@pytest.mark.parametrize("rate", [4294967297, 4294967296, 2**31])
def test_sample_rate_beyond_c_int_is_refused(capsys, tmp_path, rate):
    # wrapped modulo 2**32 these were a heap overflow (SIGSEGV) and a division by zero (SIGFPE)
    one_line_error(capsys, "simulate", "--t-final", "2", "--dt", "1", "--sample-rate", str(rate),
                   "--out", str(tmp_path / "o"), match="the C int of the sampled driver")


def test_substeps_beyond_c_int_is_refused():
    with pytest.raises(ParameterError, match="substeps: 4294967297 exceeds"):
        simulate(t_final=2, dt=1, sample_rate=2, substeps=2**32 + 1)


# ---- 2. hangs -----------------------------------------------------------------------

def test_chunk_beyond_c_int_runs_the_horizon_in_one_chunk():
    # chunk / dt = 2**32 wrapped to 0 output steps per chunk: the driver looped forever
    r = simulate(t_final=0.5, dt=0.01, chunk=42949672.96)
    ref = simulate(t_final=0.5, dt=0.01, chunk=0.5)
    assert r.t.size == 51 and np.array_equal(r.x, ref.x)


def test_tiny_step_ends():
    # t_final / dt = 1 but chunk / dt = 2.5e299: looped forever, ignoring SIGINT
    r = simulate(t_final=1e-300, dt=1e-300)
    assert r.t.size >= 1


def test_chunk_from_replay_settings(tmp_path, capsys):
    assert cli.main(["simulate", "--t-final", "0.5", "--out", str(tmp_path / "a")]) == 0
    doc = json.loads((tmp_path / "a" / "params.json").read_text())
    doc["settings"]["chunk"] = 42949672.96
    (tmp_path / "b").mkdir()
    (tmp_path / "b" / "params.json").write_text(json.dumps(doc))
    capsys.readouterr()
    assert cli.main(["simulate", "--replay", str(tmp_path / "b"), "--out", str(tmp_path / "c")]) == 0


# ---- 5. exit 70 for bad input: parameter files and replay settings ------------------------

@pytest.mark.parametrize("name,text,match", [
    ("deep.json", '{"k1": ' + "[" * 100000 + "]" * 100000 + "}", "nested too deeply"),
    ("deep.toml", "k1 = " + "[" * 100000 + "]" * 100000, "nested too deeply"),
    ("big.json", '{"k1": 1' + "0" * 400 + "}", "k1: must be a finite number, got an integer of 401 digits"),
    ("huge.json", '{"k1": 1' + "0" * 5000 + "}", "is not valid JSON"),
])
def test_hostile_parameter_files(capsys, tmp_path, name, text, match):
    (tmp_path / name).write_text(text)
    one_line_error(capsys, "simulate", "--params", str(tmp_path / name), "--out", str(tmp_path / "o"),
                   match=match)


@pytest.mark.parametrize("key,value,match", [
    ("settings", 5, "settings must be an object"),
    ("settings.dist_scale", "abc", "dist_scale: must be a finite number"),
    ("settings.max_num_steps", "x", "max_num_steps: must be an integer"),
    ("settings.max_num_steps", 1e400, "max_num_steps: must be an integer"),
    ("settings.sample_rate", [1], "sample_rate: must be a finite number"),
    ("settings.compiled", "no", "settings.compiled must be true or false"),
    ("settings.substeps", "x", "substeps: must be an integer"),
    ("x0", "abc", "x0 must be a list of 13 numbers"),
    ("params", [1], "params: must be a dict"),
])
def test_mistyped_replay_settings(capsys, tmp_path, key, value, match):
    assert cli.main(["simulate", "--t-final", "0.1", "--out", str(tmp_path / "a")]) == 0
    doc = json.loads((tmp_path / "a" / "params.json").read_text())
    if "." in key:
        a, b = key.split(".")
        doc[a][b] = value
        if b == "substeps":
            doc[a]["sample_rate"] = 100.0
    else:
        doc[key] = value
    (tmp_path / "b").mkdir()
    (tmp_path / "b" / "params.json").write_text(json.dumps(doc))
    capsys.readouterr()
    one_line_error(capsys, "simulate", "--replay", str(tmp_path / "b"), "--out", str(tmp_path / "c"),
                   match=match)


# ---- 9. leftovers ----------------------------------------------------------------------

def test_from_dict_of_a_non_dict():
    with pytest.raises(ParameterError, match="params: must be a dict"):
        Params.from_dict(5)


# ---- 3. special files and other users -------------------------------------------------

@pytest.mark.parametrize("kind", ["devnull", "symlink", "fifo"])
def test_verify_writes_only_regular_files(capsys, tmp_path, kind):
    import os
    target = tmp_path / "report.json"
    if kind == "devnull":
        target = "/dev/null"
    elif kind == "symlink":
        os.symlink("/dev/stdout", target)
    else:
        os.mkfifo(target)
    before = os.lstat(target)
    one_line_error(capsys, "verify", "--samples", "2", "--quiet", "--out", str(target),
                   match="tpv_sym writes only regular files")
    after = os.lstat(target)
    assert (after.st_mode, after.st_ino, after.st_rdev) == (before.st_mode, before.st_ino, before.st_rdev)


def test_markdown_to_dev_stdout_refused(capsys, tmp_path):
    one_line_error(capsys, "verify", "--samples", "2", "--quiet", "--out", str(tmp_path / "r.json"),
                   "--markdown", "/dev/stdout", match="'/dev/stdout' is a symbolic link")


def test_fifo_in_a_run_folder_refused(capsys, tmp_path):
    import os
    os.mkfifo(tmp_path / "trajectory.csv")
    one_line_error(capsys, "simulate", "--t-final", "0.1", "--out", str(tmp_path), match="is a FIFO")


def test_atomic_write_never_replaces_a_special_file(tmp_path):
    import os
    from tpv_sym.files import atomic_write
    os.symlink(tmp_path / "elsewhere", tmp_path / "link")
    with pytest.raises(ParameterError, match="is a symbolic link"):
        atomic_write(tmp_path / "link", "x")
    assert os.path.islink(tmp_path / "link") and not (tmp_path / "elsewhere").exists()


def test_fallback_cache_is_private(tmp_path, monkeypatch):
    import os
    from pathlib import Path
    from tpv_sym.build import compiled
    monkeypatch.delenv("TPV_SYM_CACHE", raising=False)
    monkeypatch.setattr(Path, "home", classmethod(lambda cls: (_ for _ in ()).throw(RuntimeError("no home"))))
    monkeypatch.setattr(compiled.tempfile, "gettempdir", lambda: str(tmp_path))
    d = compiled.cache_dir()
    assert d.parent == tmp_path and (os.stat(d).st_mode & 0o777) == 0o700 and os.stat(d).st_uid == os.getuid()
    os.chmod(d, 0o777)              # a folder others can write (as one planted by another user)
    with pytest.raises(compiled.BuildError, match="not a private folder"):
        compiled.cache_dir()
    os.chmod(d, 0o700)
    os.rmdir(d)
    os.symlink(tmp_path, d)         # a link planted under the predictable name
    with pytest.raises(compiled.BuildError, match="not a private folder"):
        compiled.cache_dir()


# ---- 5. a cached library that loads but lacks its entry point is rebuilt -------------------

def test_cached_library_without_its_entry_point_is_rebuilt(tmp_path, monkeypatch, capsys):
    import hashlib
    import subprocess
    from tpv_sym.build import compiled
    if not compiled.compiler_available():
        pytest.skip("no C compiler")
    monkeypatch.setenv("TPV_SYM_CACHE", str(tmp_path / "cache"))
    src = tmp_path / "f.c"
    src.write_text("int tpv_f(void) { return 42; }\n")
    lib, _ = compiled.cached_library(src, "tpv_entry")
    other = tmp_path / "other.c"
    other.write_text("int tpv_g(void) { return 1; }\n")
    subprocess.run([compiled.compiler(), *compiled.CFLAGS, "-o", str(lib), str(other)], check=True)
    (lib.parent / (lib.name + ".sha256")).write_text(hashlib.sha256(lib.read_bytes()).hexdigest() + "\n")
    handle, how = compiled.load_library(ctypes.CDLL, src, "tpv_entry", entry="tpv_f")
    assert how == "built" and handle.tpv_f() == 42
    assert "rebuilding it" in capsys.readouterr().err


# ---- 4. finished work discarded ----------------------------------------------------------

# the signal arrives in the middle of writing trajectory.csv of a finished run
DURING_WRITE = """
import os, signal, sys
from tpv_sym import files
real = files.write_trajectory
def hooked(result, path):
    os.kill(os.getpid(), getattr(signal, sys.argv[1]))
    return real(result, path)
files.write_trajectory = hooked
from tpv_sym.cli import main
sys.exit(main(["simulate", "--quiet", "--t-final", "1", "--out", sys.argv[2]]))
"""


def _sighup_default():
    """The child's SIGHUP at its default: in a suite started with nohup the child would inherit
    it ignored, which the command line keeps ignoring by design (test_nohup_keeps_sighup_ignored)."""
    import signal
    signal.signal(signal.SIGHUP, signal.SIG_DFL)


@pytest.mark.parametrize("sig,code", [("SIGINT", 130), ("SIGTERM", 143), ("SIGHUP", 129)])
def test_signal_during_the_write_keeps_the_finished_run(tmp_path, sig, code):
    import hashlib
    import subprocess
    import sys
    p = subprocess.run([sys.executable, "-c", DURING_WRITE, sig, str(tmp_path)], capture_output=True, text=True,
                       timeout=120, preexec_fn=_sighup_default)
    assert p.returncode == code, p.stderr[-800:]
    assert f"interrupted ({sig})" in p.stderr
    doc = json.loads((tmp_path / "params.json").read_text())
    assert doc["status"] != "interrupted" and doc["trajectory"]["rows"] == 101
    assert doc["trajectory"]["sha256"] == hashlib.sha256((tmp_path / "trajectory.csv").read_bytes()).hexdigest()


# SIGHUP (a closed terminal) during the run: handled as SIGTERM, the partial run is written


def test_sighup_during_the_run_is_handled_as_sigterm(tmp_path):
    import subprocess
    import sys
    from tpv_sym.sim import native
    if not native.available():
        pytest.skip(native.unavailable_reason())
    p = subprocess.run([sys.executable, "-c", SIGNAL_DURING_NATIVE_RUN, "SIGHUP", str(tmp_path)], capture_output=True,
                       text=True, timeout=120, preexec_fn=_sighup_default)
    assert p.returncode == 129, p.stderr[-800:]
    doc = json.loads((tmp_path / "params.json").read_text())
    assert doc["status"] == "interrupted" and "SIGHUP" in doc["reason"]


def test_nohup_keeps_sighup_ignored(tmp_path):
    """Started with SIGHUP ignored (nohup), a SIGHUP during the run changes nothing: the run ends
    normally (before: the handler replaced the ignored disposition, exit 129, run cut short)."""
    import signal as sig
    import subprocess
    import sys
    from tpv_sym.sim import native
    if not native.available():
        pytest.skip(native.unavailable_reason())
    p = subprocess.run([sys.executable, "-c", SIGNAL_DURING_NATIVE_RUN, "SIGHUP", str(tmp_path)], capture_output=True,
                       text=True, timeout=120, preexec_fn=lambda: sig.signal(sig.SIGHUP, sig.SIG_IGN))
    assert p.returncode == 0, p.stderr[-800:]
    doc = json.loads((tmp_path / "params.json").read_text())
    assert doc["status"] != "interrupted" and doc["trajectory"]["rows"] == 201


# ---- 7. Controller ------------------------------------------------------------------------

def _bindings():
    from tpv_sym.build.compiled import compiler_available
    out = [("casadi", None)]
    if compiler_available():
        out += [("c", "ctypes"), ("c", "extension")]
    return out


@pytest.mark.parametrize("backend,binding", _bindings())
@pytest.mark.parametrize("q", [(0, 0, 0, 0), (0, 0, 0, 2), (0.5, 0.5, 0.5, 0.4)])
def test_controller_reports_a_non_unit_quaternion(backend, binding, q):
    from tpv_sym.flight.controller import Controller
    from tpv_sym.sim.run import initial_state
    ctl = Controller(backend=backend, binding=binding)
    x = initial_state(3)
    T0, G0 = ctl.step(0.0, x, np.zeros(15))
    assert ctl.health.ok
    xc = ctl.xc
    x[6:10] = q
    T, G = ctl.step(0.001, x, np.zeros(15))
    assert not ctl.health.ok and ctl.health.reason == "bad_quaternion"
    p = ctl.params
    assert T == pytest.approx(p.g / p.theta0) and np.allclose(G, -p.c2 * x[10:13])     # the hold command
    assert np.array_equal(ctl.xc, xc)                                                  # xc unchanged


def _shared_steps(ctl, xs, ref, n):
    """Step one Controller from len(xs) threads at once; the commands each thread got."""
    import threading
    outs = [[] for _ in xs]
    barrier = threading.Barrier(len(xs))

    def run(i):
        barrier.wait()
        for _ in range(n):
            T, G = ctl.step(0.0, xs[i], ref)
            outs[i].append((T, G.copy()))
    threads = [threading.Thread(target=run, args=(i,)) for i in range(len(xs))]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    return outs


@pytest.mark.parametrize("backend,binding", _bindings())
def test_controller_shared_by_two_threads(backend, binding):
    """Every command a thread gets is the step of its own x from some order of the calls:
    replayed against a second Controller, taking the calls in an order that matches."""
    from tpv_sym.flight.controller import Controller
    from tpv_sym.sim.run import initial_state
    n = 200 if backend == "casadi" else 3000
    ctl = Controller(backend=backend, binding=binding)
    xs = [initial_state(1), initial_state(2)]
    ref = np.zeros(15)
    outs = _shared_steps(ctl, xs, ref, n)
    oracle = Controller(backend=backend, binding=binding)
    state, done = oracle.xc, [0, 0]
    while done != [n, n]:
        for i in (0, 1):
            if done[i] < n:
                oracle.reset(xc0=state)
                T, G = oracle.step(0.0, xs[i], ref)
                want = outs[i][done[i]]
                if T == want[0] and np.array_equal(G, want[1]):
                    state, done[i] = oracle.xc, done[i] + 1
                    break
        else:
            pytest.fail(f"thread commands match no order of the calls after {done} steps")


def test_controller_default_backend_is_the_fastest_available(monkeypatch, capsys):
    from tpv_sym.build import compiled
    from tpv_sym.flight.controller import Controller
    if compiled.compiler_available():
        assert Controller().backend == "c"
    monkeypatch.setenv("CC", "/nonexistent/cc")
    ctl = Controller()
    assert ctl.backend == "casadi"
    err = capsys.readouterr().err
    assert "backend 'c' is unavailable" in err and "C compiler" in err
    with pytest.raises(ParameterError, match="backend"):
        Controller(backend="c")


# ---- 5 and 6. tune: bad input and limits before the work ------------------------------------

TUNE = ["tune", "--quiet", "--draws", "2", "--trials", "1", "--validate-top", "0", "--horizon", "1"]


@pytest.mark.parametrize("extra,match", [
    (["--horizon", "1e9"], "horizon: t_final / dt = 1e+11 output rows exceed"),
    (["--perturb-mass", "2"], "perturb_mass: relative perturbations must be in [0, 1)"),
    (["--validate-top", "1", "--validate-horizon", "1e12"], "validate_horizon: t_final / dt"),
    (["--validate-draws", "0"], "validate_draws: must be a positive integer"),
])
def test_tune_limits_checked_before_the_search(capsys, tmp_path, extra, match):
    pytest.importorskip("optuna")
    one_line_error(capsys, *TUNE, "--out", str(tmp_path / "t"), *extra, match=match)
    assert not (tmp_path / "t" / "optuna.db").exists()


def test_tune_workers_capped(capsys, tmp_path):
    pytest.importorskip("optuna")
    assert cli.main([*TUNE, "--out", str(tmp_path / "t"), "--workers", "40"]) == 0
    assert "--workers 40 capped at 2" in capsys.readouterr().err


def test_tune_corrupt_optuna_db(capsys, tmp_path):
    pytest.importorskip("optuna")
    (tmp_path / "t").mkdir()
    (tmp_path / "t" / "optuna.db").write_bytes(b"not a database, something else entirely" * 10)
    one_line_error(capsys, *TUNE, "--out", str(tmp_path / "t"), match="is not a readable Optuna study")


def test_two_tunes_on_one_out(capsys, tmp_path):
    pytest.importorskip("optuna")
    from tpv_sym.studies.tune import _exclusive
    (tmp_path / "t").mkdir()
    with _exclusive(tmp_path / "t"):            # as a first tune run holds it
        one_line_error(capsys, *TUNE, "--out", str(tmp_path / "t"), match="another tpv-sym tune is running")
    assert not (tmp_path / "t" / "optuna.db").exists()


# ---- 5. a signal in the set-up, where CasADi turns its KeyboardInterrupt into another error ------

def test_error_raised_by_a_signal_is_an_interruption(capsys, monkeypatch):
    from tpv_sym.cli import app

    def setup_interrupted(args):
        try:
            raise KeyboardInterrupt
        except KeyboardInterrupt:
            raise SystemError("<method 'get' of 'dict' objects> returned a result with an exception set")
    parser = app.build_parser
    monkeypatch.setattr(app, "build_parser", lambda: _with_func(parser(), "codegen", setup_interrupted))
    assert app.main(["codegen", "--out", "x"]) == 130
    assert "tpv-sym: interrupted (SIGINT)" in capsys.readouterr().err


def _with_func(ap, command, func):
    import argparse
    for a in ap._actions:
        if isinstance(a, argparse._SubParsersAction):
            a.choices[command].set_defaults(func=func)
    return ap


# ---- 8. quiet fallbacks ------------------------------------------------------------------------

def test_no_compiler_is_one_warning_line(tmp_path):
    import os
    import subprocess
    import sys
    env = {**os.environ, "CC": "/nonexistent/cc", "TPV_SYM_CACHE": str(tmp_path / "c")}
    env.pop("TPV_SYM_NATIVE", None)
    for extra in ([], ["--sample-rate", "100"]):
        p = subprocess.run([sys.executable, "-m", "tpv_sym", "simulate", "--quiet", "--t-final", "0.2", "--out",
                            str(tmp_path / "o"), *extra], capture_output=True, text=True, env=env, timeout=300)
        assert p.returncode == 0, p.stderr
        lines = [line for line in p.stderr.splitlines() if line.strip()]
        assert len(lines) == 1 and lines[0].startswith("tpv_sym: warning: ") and "no C compiler" in lines[0], p.stderr


def test_directory_at_the_native_library_is_one_warning_line(tmp_path):
    import os
    import subprocess
    import sys
    from tpv_sym.build.compiled import cache_dir
    from tpv_sym.sim import native
    if not native.available():
        pytest.skip(native.unavailable_reason())
    cache = tmp_path / "c"
    env = {**os.environ, "TPV_SYM_CACHE": str(cache)}
    run = [sys.executable, "-m", "tpv_sym", "simulate", "--quiet", "--t-final", "0.2", "--out", str(tmp_path / "o")]
    names = [p.name for p in cache_dir().glob("tpv_native_*.so")]
    if not names:                       # a fresh machine: build the library once to learn its name
        assert subprocess.run(run, capture_output=True, env=env, timeout=600).returncode == 0
        names = [p.name for p in cache.glob("tpv_native_*.so")]
        for n in names:
            (cache / n).unlink()
    cache.mkdir(exist_ok=True)
    for n in names:                     # a directory where the native library should be
        (cache / n).mkdir()
    p = subprocess.run(run, capture_output=True, text=True, env=env, timeout=600)
    assert p.returncode == 0, p.stderr
    lines = [line for line in p.stderr.splitlines() if line.strip()]
    assert len(lines) == 1 and "native CVODES driver is unavailable" in lines[0] and "is a directory" in lines[0], \
        p.stderr


# ---- 9. leftovers and what a new user met --------------------------------------------------------

def test_study_accepts_numpy_integers():
    from tpv_sym.studies.batch import Study
    s = Study(n=np.int64(2), seed=np.int64(3), t_final=1.0).validate()
    assert s.seed == 3 and type(s.seed) is int and type(s.n) is int
    with pytest.raises(ParameterError, match="seed"):
        Study(n=1, seed=True).validate()


@pytest.mark.parametrize("argv,typo", [
    (["simulate", "--n", "3"], "--n"),                   # would have run as --nu-eps 3
    (["simulate", "--t-fin", "3"], "--t-fin"),
    (["montecarlo", "--n", "2", "--work", "2"], "--work"),
    (["verify", "--sam", "2"], "--sam"),
    (["tune", "--hor", "2"], "--hor"),
])
def test_no_abbreviated_options(capsys, tmp_path, argv, typo):
    with pytest.raises(SystemExit) as e:
        cli.main([*argv, "--out", str(tmp_path / "o")])
    assert e.value.code == 2 and f"unrecognized arguments: {typo}" in capsys.readouterr().err


def test_presets_listed(capsys):
    assert cli.main(["presets"]) == 0
    out = capsys.readouterr().out.splitlines()
    assert [line.split()[0] for line in out] == Params.presets()
    assert any(line.startswith("section5") and "Section 5" in line for line in out)
    assert cli.main(["presets", "--show", "robust"]) == 0
    assert "Preset 'robust'" in capsys.readouterr().out
    one_line_error(capsys, "presets", "--show", "nope", match="unknown preset 'nope'")


def test_frames_inverses():
    from tpv_sym.flight import frames
    rng = np.random.default_rng(5)
    p, v, w = rng.normal(size=(3, 3))
    q = rng.normal(size=4)
    q = q / np.linalg.norm(q) * (1 if q[0] >= 0 else -1)
    for a, b in zip(frames.state_to_ned(frames.state_from_ned(p, v, q, w)), (p, v, q, w)):
        assert np.allclose(a, b)
    back = frames.ref_to_enu(frames.ref_from_enu(p, v, w, p, yaw=0.3, yaw_dot=0.1, yaw_ddot=-0.2))
    for a, b in zip(back, (p, v, w, p, 0.3, 0.1, -0.2)):
        assert np.allclose(a, b)
    back = frames.ref_to_zup(frames.ref_from_zup(p, v, w, p, "nwu", yaw=0.3), "nwu")
    assert np.allclose(back[0], p) and np.isclose(back[4], 0.3)
    T, G = frames.command_from_flu(*frames.command_to_flu(1.5, w))
    assert T == 1.5 and np.allclose(G, w)


def test_venv_ignored():
    from pathlib import Path
    lines = (Path(__file__).resolve().parents[1] / ".gitignore").read_text().splitlines()
    assert ".venv/" in lines


# ---- further cases: a careful user, a batch scheduler, a hostile neighbour -------------------------

def test_parameter_file_that_is_a_fifo(capsys, tmp_path):
    import os
    os.mkfifo(tmp_path / "p.toml")           # reading it would block until a writer comes
    one_line_error(capsys, "simulate", "--params", str(tmp_path / "p.toml"), "--out", str(tmp_path / "o"),
                   match="is not a regular file")


def test_controller_sample_rate_with_an_infinite_period():
    from tpv_sym.flight.controller import Controller
    with pytest.raises(ParameterError, match="sample_rate"):
        Controller(backend="casadi", sample_rate=1e-320)     # 1/sample_rate overflows to inf


@pytest.mark.parametrize("name", ["../elsewhere", "a/b", "two\nlines", ".hidden", ""])
def test_tune_preset_name_checked_before_the_search(capsys, tmp_path, name):
    pytest.importorskip("optuna")
    one_line_error(capsys, *TUNE, "--out", str(tmp_path / "t"), "--preset-name", name, match="preset_name")


@pytest.mark.parametrize("backend,binding", _bindings())
def test_controller_with_a_reference_object_equals_the_array(backend, binding):
    """A tpv_sym.Reference given to step() is evaluated through its compiled copy (benchmarks:
    about 8 us a step against about 60 us for the CasADi call): the same commands, bit for bit."""
    from tpv_sym.build.compiled import compiler_available
    from tpv_sym.flight import controller as ctl_mod
    from tpv_sym.model.reference import helix
    from tpv_sym.sim.run import initial_state
    ref, x = helix(0.3), initial_state(4)
    a = ctl_mod.Controller(backend=backend, binding=binding)
    b = ctl_mod.Controller(backend=backend, binding=binding)
    for k in range(20):
        t = 0.37 * k
        Ta, Ga = a.step(t, x, ref)
        Tb, Gb = b.step(t, x, np.asarray(ref.function(t), dtype=float).ravel())
        assert Ta == Tb and np.array_equal(Ga, Gb)
    assert (ctl_mod._REF_EVALUATORS[id(ref)][1] is not None) == compiler_available()
