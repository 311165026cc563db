"""Faults: the atomic-write helper (tpv_sym/files.py) under a kill during a write, the
exit-code framework (cli.main), a closed stdout, a missing home directory."""
import json
import os
import signal
import subprocess
import sys
import tempfile
import textwrap

import numpy as np
import pytest

from tpv_sym.cli import app as cli
from tpv_sym import files as io
from tpv_sym.params import ParameterError


def test_atomic_write_replaces_whole_file_and_leaves_no_temporary(tmp_path):
    p = tmp_path / "a.txt"
    io.atomic_write(p, "old\n")
    io.atomic_write(p, "new\n")
    io.atomic_write(tmp_path / "b.bin", b"\x00\x01")
    assert p.read_text() == "new\n" and (tmp_path / "b.bin").read_bytes() == b"\x00\x01"
    assert sorted(f.name for f in tmp_path.iterdir()) == ["a.txt", "b.bin"]
    assert oct(p.stat().st_mode & 0o777) == oct(0o666 & ~io._umask())


def test_atomic_open_failure_keeps_previous_file(tmp_path):
    p = tmp_path / "runs.csv"
    p.write_text("complete\n")
    with pytest.raises(RuntimeError):
        with io.atomic_open(p) as fh:
            fh.write("half")
            raise RuntimeError("killed")
    assert p.read_text() == "complete\n" and list(tmp_path.iterdir()) == [p]


def test_atomic_path_keeps_the_suffix_for_format_sniffing_writers(tmp_path):
    with io.atomic_path(tmp_path / "fig.png") as tmp:
        assert tmp.suffix == ".png" and tmp.parent == tmp_path and tmp.name.startswith(".fig.png.")
        tmp.write_bytes(b"png")
    assert (tmp_path / "fig.png").read_bytes() == b"png"


# A simulate run killed (SIGKILL, nothing can be cleaned up) at a controlled point: just
# before the rename of a given file.  The hook is installed by the test, not by tpv_sym.
KILL_AT = textwrap.dedent("""
    import os, signal, sys
    import tpv_sym.files as io
    real = os.replace
    def replace(src, dst):
        if os.path.basename(str(dst)) == sys.argv[1]:
            os.kill(os.getpid(), signal.SIGKILL)
        real(src, dst)
    io.os.replace = replace
    from tpv_sym.cli import main
    sys.exit(main(["simulate", "--t-final", sys.argv[2], "--out", sys.argv[3]]))
""")


def _run_killed(target, t_final, out):
    p = subprocess.run([sys.executable, "-c", KILL_AT, target, str(t_final), str(out)], capture_output=True)
    assert p.returncode == -signal.SIGKILL, p.stderr.decode()[-500:]


@pytest.mark.parametrize("target", ["trajectory.csv", "params.json"])
def test_kill_during_write_leaves_consistent_files(tmp_path, target):
    assert cli.main(["simulate", "--t-final", "0.5", "--out", str(tmp_path)]) == 0  # a previous run: 51 rows
    _run_killed(target, 1, tmp_path)                                                # the new one: 101 rows
    names = {f.name for f in tmp_path.iterdir() if not f.name.startswith(".")}
    # no partial file under a final name; params.json (written last) is gone, so the
    # folder says "unfinished" instead of pairing old metadata with other data
    assert "params.json" not in names
    rows = np.loadtxt(tmp_path / "trajectory.csv", delimiter=",", skiprows=1).shape[0]
    assert rows == (51 if target == "trajectory.csv" else 101)        # old or new, complete either way
    # a run that finishes restores a consistent pair, with the trajectory's checksum
    assert cli.main(["simulate", "--t-final", "1", "--out", str(tmp_path)]) == 0
    doc = json.loads((tmp_path / "params.json").read_text())
    assert doc["trajectory"]["rows"] == 101 and doc["t_final"] == 1.0
    assert doc["trajectory"]["sha256"] == io.sha256_file(tmp_path / "trajectory.csv")


def test_output_dir_checks(tmp_path):
    f = tmp_path / "file"
    f.write_text("x")
    with pytest.raises(ParameterError, match="exists and is not a directory"):
        io.check_output_dir(f)
    with pytest.raises(ParameterError, match="which is a file"):
        io.check_output_dir(f / "sub" / "deeper")
    # /proc/1 exists and is a directory but nobody, root included, can create files in it
    if os.path.isdir("/proc/1"):
        with pytest.raises(ParameterError, match="not writable"):
            io.check_output_dir("/proc/1")
    with pytest.raises(ParameterError, match="does not exist"):
        io.check_output_file(tmp_path / "missing" / "report.json", "out")
    with pytest.raises(ParameterError, match="is a directory"):
        io.check_output_file(tmp_path, "markdown")


def test_exit_code_internal_error_is_one_line(monkeypatch, capsys):
    def boom(args):
        raise ZeroDivisionError("a bug\nsecond line")
    monkeypatch.delenv("TPV_SYM_DEBUG", raising=False)
    real = cli.build_parser

    def parser():
        ap = real()
        ap._subparsers._group_actions[0].choices["codegen"].set_defaults(func=boom)
        return ap
    monkeypatch.setattr(cli, "build_parser", parser)
    assert cli.main(["codegen"]) == cli.EXIT_INTERNAL == 70
    err = capsys.readouterr().err
    assert err.strip().count("\n") == 0 and "ZeroDivisionError: a bug" in err and "--debug" in err
    assert cli.main(["codegen", "--debug"]) == 70
    err = capsys.readouterr().err
    assert "Traceback" in err and "boom" in err


def test_exit_codes_in_help(capsys):
    with pytest.raises(SystemExit) as e:
        cli.main(["--help"])
    out = capsys.readouterr().out
    assert e.value.code == 0
    for code in ("0 ", "1 ", "2 ", "70 ", "130 ", "143 "):
        assert f"\n  {code}" in out, code


@pytest.mark.parametrize("sub", ["simulate", "codegen", "montecarlo", "verify", "tune"])
def test_exit_codes_in_every_subcommands_help(capsys, sub):
    with pytest.raises(SystemExit) as e:
        cli.main([sub, "--help"])
    out = capsys.readouterr().out
    assert e.value.code == 0 and "exit codes:" in out and "\n  130 " in out and "\n  2 " in out


def test_readme_exit_code_table_is_the_help_text():
    from pathlib import Path
    readme = (Path(__file__).resolve().parents[1] / "tpv_sym" / "cli" / "README.md").read_text()
    block = readme.split("## Reliability", 1)[1].split("```text\n", 1)[1].split("```", 1)[0]
    assert block.strip() in cli.EXIT_CODES_HELP


def test_closed_stdout_is_not_an_error(tmp_path):
    """`tpv-sym verify | head -1`: the reader goes away; exit 141 (128 + SIGPIPE), no message."""
    p = subprocess.Popen([sys.executable, "-m", "tpv_sym", "verify", "--samples", "2", "--out", "", "--quiet"],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    p.stdout.close()                     # before the child writes anything (it is still importing)
    err = p.stderr.read()
    assert p.wait(timeout=120) == cli.EXIT_SIGPIPE == 141, err
    assert err == ""


def test_cache_without_a_home_directory(monkeypatch, tmp_path):
    from pathlib import Path

    from tpv_sym.build import compiled

    def no_home():
        raise RuntimeError("Could not determine home directory.")
    monkeypatch.delenv("TPV_SYM_CACHE", raising=False)
    monkeypatch.setattr(Path, "home", staticmethod(no_home))
    d = compiled.cache_dir()
    assert d.name == f"tpv_sym-cache-{os.getuid()}" and str(d).startswith(tempfile.gettempdir())


FULL_DISK = textwrap.dedent("""
    import resource, sys
    resource.setrlimit(resource.RLIMIT_FSIZE, (500000, 500000))  # files above 500 kB fail: EFBIG
    from tpv_sym.cli import main
    sys.exit(main(["simulate", "--t-final", "6", "--out", sys.argv[1]]))   # 601 rows, ~560 kB
""")


def test_full_disk_while_writing(tmp_path):
    """A write that fails half-way (RLIMIT_FSIZE stands in for a full disk: the same
    OSError from write()) leaves the previous trajectory intact, no params.json, no
    temporary file, and one line naming the file."""
    assert cli.main(["simulate", "--t-final", "0.1", "--out", str(tmp_path)]) == 0      # 11 rows, ~10 kB
    before = (tmp_path / "trajectory.csv").read_bytes()
    p = subprocess.run([sys.executable, "-c", FULL_DISK, str(tmp_path)], capture_output=True, text=True)
    assert p.returncode == 2, p.stderr[-800:]
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1 and "trajectory.csv: File too large" in lines[0], p.stderr
    assert (tmp_path / "trajectory.csv").read_bytes() == before
    assert sorted(f.name for f in tmp_path.iterdir()) == ["trajectory.csv"]


# A writer that stops half-way through a large atomic write: prints "writing" once 1 MB is
# in its temporary file, then waits for a line on stdin before finishing.
WRITER = textwrap.dedent("""
    import sys
    from tpv_sym import files as io
    with io.atomic_open(sys.argv[1]) as fh:
        for i in range(16):
            fh.write("x" * 65536 + "\\n")
        fh.flush()
        print("writing", flush=True)
        sys.stdin.readline()
        fh.write("end\\n")
""")


def _writer(path):
    p = subprocess.Popen([sys.executable, "-c", WRITER, str(path)], stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                         text=True)
    assert p.stdout.readline().strip() == "writing"
    return p


def _temporaries(folder, name):
    return sorted(f.name for f in folder.iterdir() if f.name.startswith(f".{name}.") and ".tmp" in f.name)


def test_stale_temporary_of_a_killed_writer_is_removed_by_the_next_write(tmp_path):
    (tmp_path / "big.csv").write_text("the previous big.csv\n")
    killed = _writer(tmp_path / "big.csv")
    live = _writer(tmp_path / "other.csv")
    killed.kill()                                      # SIGKILL mid-write: nothing cleans up
    killed.wait()
    [stale] = _temporaries(tmp_path, "big.csv")
    assert f"-{killed.pid}-" in stale and (tmp_path / stale).stat().st_size >= 16 * 65536
    [pending] = _temporaries(tmp_path, "other.csv")
    # a temporary of the same form from another host (or PID namespace) sharing the folder
    foreign = tmp_path / f".x.csv.tpv-{'0' if io._HOST[0] != '0' else '1'}{io._HOST[1:]}-{killed.pid}-abc.tmp.csv"
    foreign.write_text("not ours to judge")
    # the next write into the folder (a simulate run) removes the dead writer's temporary only
    assert cli.main(["simulate", "--quiet", "--t-final", "0.1", "--out", str(tmp_path)]) == 0
    assert _temporaries(tmp_path, "big.csv") == [] and (tmp_path / "big.csv").read_text() == "the previous big.csv\n"
    assert _temporaries(tmp_path, "other.csv") == [pending] and foreign.exists()
    doc = json.loads((tmp_path / "params.json").read_text())
    assert doc["trajectory"]["rows"] == 11 and doc["trajectory"]["sha256"] == io.sha256_file(tmp_path / "trajectory.csv")
    # the live writer was not disturbed: it finishes its file
    live.communicate("\n", timeout=30)
    assert live.returncode == 0 and (tmp_path / "other.csv").read_text().endswith("end\n")
    assert _temporaries(tmp_path, "other.csv") == []
    assert sorted(f.name for f in tmp_path.iterdir()) == sorted(
        [foreign.name, "big.csv", "other.csv", "params.json", "trajectory.csv"])
