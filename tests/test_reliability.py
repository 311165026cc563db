"""Bad input, signals, special files and other users on the newer surfaces (sampled
driver, replay, tune, Controller, cache): each case of the reliability table in
tpv_sym/cli/README.md has its test here."""
import ctypes
import json

import numpy as np
import pytest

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
