"""Bad input files and paths: one line naming the parameter
or path, exit 2, and nothing computed before the check."""
import os

import numpy as np
import pytest

from tpv_sym.studies import batch
from tpv_sym.cli import app as cli
from tpv_sym.params import ParameterError, Params
from tpv_sym.sim.run import simulate


def run(capsys, *argv):
    code = cli.main(list(argv))
    err = capsys.readouterr().err
    return code, err


def one_line_error(capsys, *argv, match):
    code, err = run(capsys, *argv)
    assert code == 2, err
    lines = [line for line in err.splitlines() if line.strip()]
    assert len(lines) == 1 and lines[0].startswith("tpv-sym: error: "), err
    assert "Traceback" not in err and match in lines[0], lines[0]
    return lines[0]


@pytest.mark.parametrize("name,content,match", [
    ("p.toml", b"k1 = = 4\n", "is not valid TOML"),
    ("p.toml", b"", "is empty"),
    ("p.json", b"   \n", "is empty"),
    ("p.json", b'{"k1": 4,', "is not valid JSON"),
    ("p.json", b"[1, 2, 3]", "got a list"),
    ("p.json", b"42", "got a int"),
    ("p.toml", b"\x89PNG\r\n\x1a\n\x00\x00\xff\xfe", "not UTF-8"),
    ("p.json", b'{"J": "heavy"}', "J: must be a list of 3 numbers"),
    ("p.toml", b"k1 = true\n", "k1: must be a number"),
    ("p.toml", b"wrong = 1\n", "wrong: unknown parameter"),
    ("p.yaml", b"k1: 4\n", "expected a .toml or .json file"),
])
@pytest.mark.parametrize("command", ["simulate", "montecarlo", "tune", "codegen", "verify"])
def test_malformed_parameter_files(tmp_path, capsys, name, content, match, command):
    f = tmp_path / name
    f.write_bytes(content)
    extra = {"montecarlo": ["--n", "1"], "verify": ["--quiet"]}.get(command, [])
    one_line_error(capsys, command, *extra, "--params", str(f), "--out", str(tmp_path / "o"), match=match)
    assert not (tmp_path / "o").exists() or not any((tmp_path / "o").iterdir())


def test_unreadable_parameter_files(tmp_path, capsys):
    one_line_error(capsys, "simulate", "--params", str(tmp_path / "none.toml"), match="file not found")
    d = tmp_path / "dir.toml"
    d.mkdir()
    one_line_error(capsys, "simulate", "--params", str(d), match="is a directory")
    # unreadable even for root: a name that leads to /proc/self/mem (reading offset 0 fails)
    link = tmp_path / "mem.json"
    link.symlink_to("/proc/self/mem")
    one_line_error(capsys, "simulate", "--params", str(link), match="cannot be read")


def test_out_that_is_a_file_under_a_file_or_read_only(tmp_path, capsys):
    f = tmp_path / "file"
    f.write_text("keep")
    for cmd in (["simulate"], ["montecarlo", "--n", "1"], ["codegen"]):
        one_line_error(capsys, *cmd, "--out", str(f), match="not a directory")
        one_line_error(capsys, *cmd, "--out", str(f / "sub"), match="which is a file")
        # read-only: /proc/1 is a directory nobody, root included, can create files in
        one_line_error(capsys, *cmd, "--out", "/proc/1", match="not writable")
    assert f.read_text() == "keep"


def test_verify_outputs_checked_before_computing(tmp_path, capsys):
    one_line_error(capsys, "verify", "--samples", "1", "--out", str(tmp_path / "missing" / "r.json"),
                   match="does not exist")
    one_line_error(capsys, "verify", "--samples", "1", "--out", "", "--markdown", str(tmp_path),
                   match="is a directory")
    one_line_error(capsys, "verify", "--samples", "1", "--seed", "-1", match="seed: must be a non-negative")


@pytest.mark.parametrize("argv,match", [
    (["--t-final", "1e9"], "exceed the limit"),
    (["--t-final", "10", "--dt", "1e-7"], "exceed the limit"),
    (["--t-final", "1", "--dt", "0.3"], "must divide t_final"),
    (["--t-final", "nan"], "t_final: must be a finite number"),
    (["--dt", "0"], "dt: must be a finite number"),
])
def test_horizon_and_output_step_limits(tmp_path, capsys, argv, match):
    one_line_error(capsys, "simulate", *argv, "--out", str(tmp_path), match=match)
    assert list(tmp_path.iterdir()) == []


def test_montecarlo_horizon_checked_up_front(tmp_path, capsys):
    one_line_error(capsys, "montecarlo", "--n", "3", "--t-final", "1e9", "--out", str(tmp_path),
                   match="exceed the limit")


def test_dask_scheduler_address_fails_fast(tmp_path, capsys, monkeypatch):
    pytest.importorskip("dask.distributed")
    import dask.distributed

    def no_client(*a, **k):                 # the slow path (Client's 30 s connect timeout) is never taken
        raise AssertionError("Client was constructed")
    monkeypatch.setattr(dask.distributed, "Client", no_client)
    for address, match in (("tcp://127.0.0.1:1", "cannot connect"), ("not an address::", "not a scheduler"),
                           ("tcp://host:port", "not a scheduler"), ("http://x:1/path", "not a scheduler")):
        one_line_error(capsys, "montecarlo", "--n", "2", "--executor", "dask", "--scheduler", address,
                       "--out", str(tmp_path), match=match)


def test_workers_1000_for_2_runs(tmp_path, capsys):
    code = cli.main(["montecarlo", "--n", "2", "--t-final", "0.2", "--workers", "1000", "--quiet",
                     "--out", str(tmp_path)])
    err = capsys.readouterr().err
    assert code == 0 and f"--workers 1000 capped at {min(2, batch.usable_cpus())}" in err


def test_python_api_accepts_lists_arrays_and_numpy_scalars():
    p = Params(J=[0.25, 0.15, 0.3], k1=np.float32(4.0), proj_n=np.int64(1), u0=np.zeros(3)).validate()
    assert p.J == (0.25, 0.15, 0.3) and type(p.k1) is float and p.u0 == (0.0, 0.0, 0.0)
    assert Params(J=np.array([0.25, 0.15, 0.3])) == Params()
    assert Params.from_dict({"J": np.array([0.25, 0.15, 0.3]), "k1": np.float64(4)}) == Params()
    r = simulate(Params(J=[0.25, 0.15, 0.3]), t_final=np.float32(0.5), dt=np.float64(0.01),
                 max_num_steps=np.int64(20000))
    assert r.t.size == 51
    for bad, name in ((dict(J="abc"), "J"), (dict(J=[1.0, 2.0]), "J"), (dict(k1=True), "k1"),
                      (dict(J=np.ones((3, 1))), "J")):
        with pytest.raises(ParameterError) as e:
            Params(**bad).validate()
        assert e.value.parameter == name


@pytest.mark.parametrize("bad", [0, -5, 2.5, True, "100", 10**12])
def test_max_num_steps_validated(bad):
    with pytest.raises(ParameterError) as e:
        simulate(t_final=0.1, max_num_steps=bad)
    assert e.value.parameter == "max_num_steps"


def test_no_traceback_when_run_as_a_program(tmp_path):
    """The installed entry point, not just main(): bad input is one line and exit 2."""
    import subprocess
    import sys
    f = tmp_path / "bad.json"
    f.write_bytes(b"\xff\xfe{")
    p = subprocess.run([sys.executable, "-m", "tpv_sym", "simulate", "--params", str(f)], capture_output=True,
                       text=True, env={**os.environ, "TPV_SYM_DEBUG": ""})
    assert p.returncode == 2 and p.stderr.count("\n") == 1 and "bad.json" in p.stderr


def test_study_and_verify_size_limits(tmp_path, capsys):
    one_line_error(capsys, "montecarlo", "--n", str(batch.MAX_RUNS + 1), "--out", str(tmp_path),
                   match=f"at most {batch.MAX_RUNS} runs")
    one_line_error(capsys, "verify", "--samples", str(cli.MAX_VERIFY_SAMPLES + 1), "--out", "",
                   match="samples: at most")


def test_runs_are_submitted_in_a_bounded_window(tmp_path, monkeypatch):
    """A large n does not create n futures up front: memory stays flat, a signal has little
    to cancel."""
    import threading
    from concurrent.futures import ThreadPoolExecutor
    live, peak, lock = [0], [0], threading.Lock()

    def run_one(study, index):
        with lock:
            peak[0] = max(peak[0], live[0])
        spec = batch.run_spec(study, index)
        return batch._row(spec, "converged", "", None, 1.0, 0.0, 0.5, 0.9, 1.9, 0.0)

    class Counting(ThreadPoolExecutor):
        def submit(self, fn, *a):
            with lock:
                live[0] += 1
            f = super().submit(fn, *a)
            f.add_done_callback(lambda _: self._done())
            return f

        def _done(self):
            with lock:
                live[0] -= 1
    monkeypatch.setattr(batch, "run_one", run_one)
    with Counting(2) as ex:
        summary = batch.run_study(batch.Study(n=300, t_final=0.2), tmp_path, ex, progress=False)
    assert summary["runs"] == 300 and len(batch.read_runs(tmp_path / "runs.csv")) == 300
    assert peak[0] <= max(8, 4 * 2)


@pytest.mark.parametrize("command,name", [("simulate", "trajectory.csv"), ("simulate", "params.json"),
                                          ("montecarlo", "runs.csv"), ("montecarlo", "summary.json")])
def test_output_file_name_taken_by_a_directory(tmp_path, capsys, command, name):
    (tmp_path / name).mkdir()
    extra = ["--n", "1"] if command == "montecarlo" else []
    one_line_error(capsys, command, *extra, "--out", str(tmp_path), match=f"{name} cannot be written")
    assert sorted(f.name for f in tmp_path.iterdir()) == [name]


@pytest.mark.parametrize("where", ["tpv_params.h", "tpv_controller.c", "float/tpv_params.h", "float/Makefile"])
def test_codegen_checks_every_destination_before_writing(tmp_path, capsys, where):
    """A FIFO among the files `codegen --out` (double and float/) would write: one line, exit 2, and
    no file written (before: the files ahead of it were written, then the error)."""
    out = tmp_path / "gen"
    (out / "float").mkdir(parents=True)
    os.mkfifo(out / where)
    one_line_error(capsys, "codegen", "--out", str(out), match=f"{where}' is a FIFO")
    assert sorted(str(p.relative_to(out)) for p in out.rglob("*")) == sorted(["float", where])
    (out / where).unlink()
    (out / where).mkdir()            # a directory where a file goes
    one_line_error(capsys, "codegen", "--out", str(out), match="is a directory")
    assert sorted(str(p.relative_to(out)) for p in out.rglob("*")) == sorted(["float", where])
