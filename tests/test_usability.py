"""Exact replay, CLI conventions, progress of simulate/verify, concise repr."""
import argparse
import json

import numpy as np
import pytest

from tpv_sym import ParameterError, Params, progress, replay, simulate
from tpv_sym.cli.app import build_parser, main

# x(0) next to the start of the helix: converges at once (||p~|| < 5 cm throughout), first entry negative
X0_NEAR = [-0.01, 2, 0, 0.6366, 0, 0.1, 0, 0, 0, 1, 0.1, 0.2, 0.03]
X0_ARG = ",".join(str(v) for v in X0_NEAR)


def _same_run(a, b):
    assert a.status == b.status and a.reason_code == b.reason_code and a.reason == b.reason
    assert a.seed == b.seed and a.t_final == b.t_final and a.settings == b.settings
    for name in ("t", "x", "xc", "ref"):
        assert np.array_equal(getattr(a, name), getattr(b, name)), name     # bit-identical
    for name in a.signals:
        assert np.array_equal(a.signals[name], b.signals[name]), name


def test_replay_converging_run_is_bit_identical(tmp_path, capsys):
    assert main(["simulate", "--x0", X0_ARG, "--t-final", "2", "--dt", "0.02",
                 "--nu-eps", "0.01", "--out", str(tmp_path / "a")]) == 0
    doc = json.loads((tmp_path / "a" / "params.json").read_text())
    assert doc["status"] == "converged" and doc["seed"] is None and doc["params"]["nu_eps"] == 0.01
    original = simulate(Params(nu_eps=0.01), x0=X0_NEAR, t_final=2.0, dt=0.02)
    _same_run(replay(tmp_path / "a"), original)
    _same_run(replay(tmp_path / "a" / "params.json"), original)


def test_replay_failing_run_cli(tmp_path, capsys):
    assert main(["simulate", "--seed", "0", "--t-final", "1", "--dist-scale", "0.5", "--out",
                 str(tmp_path / "a")]) == 1
    assert main(["simulate", "--replay", str(tmp_path / "a"), "--out", str(tmp_path / "b")]) == 1
    out = capsys.readouterr().out
    assert "trajectory.csv identical to the recorded one" in out
    a, b = (json.loads((tmp_path / d / "params.json").read_text()) for d in "ab")
    assert a["status"] == b["status"] == "failed" and a["seed"] == b["seed"] == 0
    assert a["settings"] == b["settings"] and a["settings"]["dist_scale"] == 0.5
    assert (tmp_path / "a" / "trajectory.csv").read_bytes() == (tmp_path / "b" / "trajectory.csv").read_bytes()
    _same_run(replay(tmp_path / "a"), simulate(seed=0, t_final=1.0, dist_scale=0.5))


def test_replay_refusals(tmp_path, capsys):
    assert main(["simulate", "--t-final", "0.1", "--out", str(tmp_path / "a")]) == 0
    capsys.readouterr()
    for extra, name in ((["--seed", "3"], "replay"), (["--t-final", "5"], "replay"),
                        (["--params", "x.toml"], "replay")):
        assert main(["simulate", "--replay", str(tmp_path / "a"), *extra, "--out", str(tmp_path / "b")]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and err[0].startswith(f"tpv-sym: error: {name}: --")
    assert main(["simulate", "--replay", str(tmp_path / "a"), "--out", str(tmp_path / "a")]) == 2
    assert "out: " in capsys.readouterr().err
    assert main(["simulate", "--replay", str(tmp_path / "nothing"), "--out", str(tmp_path / "b")]) == 2
    assert "replay: no params.json" in capsys.readouterr().err
    doc = json.loads((tmp_path / "a" / "params.json").read_text())
    doc["settings"]["scenario"] = "custom"
    (tmp_path / "c").mkdir()
    (tmp_path / "c" / "params.json").write_text(json.dumps(doc))
    with pytest.raises(ParameterError, match="custom reference"):
        replay(tmp_path / "c")


def test_params_of_a_run_are_overrides_and_say_so(tmp_path, capsys):
    assert main(["simulate", "--t-final", "0.1", "--out", str(tmp_path / "a")]) == 0
    capsys.readouterr()
    assert main(["simulate", "--params", str(tmp_path / "a" / "params.json"), "--t-final", "0.1",
                 "--out", str(tmp_path / "b")]) == 0
    assert "--replay" in capsys.readouterr().err
    helps = {a.dest: a.help for a in _subparser("simulate")._actions}
    assert "parameter overrides" in helps["params"]


def _subparser(name):
    for a in build_parser()._actions:
        if isinstance(a, argparse._SubParsersAction):
            return a.choices[name]
    raise KeyError(name)


def test_every_option_has_help_text():
    missing = []
    for a in build_parser()._actions:
        if isinstance(a, argparse._SubParsersAction):
            for cmd, sp in a.choices.items():
                missing += [f"{cmd} {opt.option_strings[0]}" for opt in sp._actions
                            if opt.option_strings and not (opt.help or "").strip()]
    assert missing == []


def test_version(capsys):
    from tpv_sym import __version__
    with pytest.raises(SystemExit) as e:
        main(["--version"])
    assert e.value.code == 0 and capsys.readouterr().out.strip() == f"tpv-sym {__version__}"


def _one_line_error(argv, capsys, starts):
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith(starts), err


def test_negative_values_and_one_line_refusals(tmp_path, capsys):
    out = ["--out", str(tmp_path)]
    # a value list starting with a negative number, in both spellings
    assert main(["simulate", "--x0", X0_ARG, "--t-final", "0.1", *out]) == 0
    assert main(["simulate", f"--x0={X0_ARG}", "--t-final", "0.1", *out]) == 0
    capsys.readouterr()
    _one_line_error(["simulate", "--nu-eps", "-1e-3", *out], capsys, "tpv-sym: error: nu_eps: must be >= 0")
    _one_line_error(["simulate", "--seed", "3", "--x0", X0_ARG, *out], capsys,
                    "tpv-sym: error: seed: --seed cannot be combined with --x0")
    _one_line_error(["montecarlo", "--n", "2", "--scheduler", "tcp://127.0.0.1:1", "--out", str(tmp_path)],
                    capsys, "tpv-sym: error: scheduler: a Dask scheduler address needs --executor dask")
    _one_line_error(["montecarlo", "--n", "2", "--executor", "dask", "--scheduler", "tcp://127.0.0.1:1",
                     "--workers", "3", "--out", str(tmp_path)], capsys, "tpv-sym: error: workers:")
    # the parameter that broke a condition is the one named
    _one_line_error(["simulate", "--dist-scale", "5", *out], capsys, "tpv-sym: error: dist_scale: b(t) times 5")
    f = tmp_path / "p.toml"
    f.write_text("theta0 = 4\n")
    _one_line_error(["simulate", "--params", str(f), *out], capsys, "tpv-sym: error: theta0:")
    _one_line_error(["simulate", "--plot", "--dpi", "0", *out], capsys, "tpv-sym: error: dpi:")
    _one_line_error(["simulate", "--format", "pdf", *out], capsys, "tpv-sym: error: format: --format applies")


def test_reason_code_printed_with_the_prose(tmp_path, capsys):
    assert main(["simulate", "--seed", "0", "--t-final", "1", "--out", str(tmp_path)]) == 1
    cap = capsys.readouterr()
    assert "status: failed (F_saturation: F reached its saturation bound" in cap.out
    assert cap.err.startswith("tpv-sym: simulation failed (F_saturation): ")
    # the redone chunk's step limit is the one reported (2000 for dt = 10 ms), not max_num_steps
    assert "CVODES took 2000 steps (its step limit)" in cap.err


def test_simulate_progress_plain_lines_and_quiet(tmp_path, capsys, monkeypatch):
    monkeypatch.setenv("TPV_SYM_NATIVE", "0")     # per-chunk progress is the CasADi path's (native: one call)
    monkeypatch.setattr(progress, "DELAY", 0.0)
    monkeypatch.setattr(progress, "INTERVAL", 0.0)
    assert main(["simulate", "--t-final", "1", "--out", str(tmp_path)]) == 0
    err = capsys.readouterr().err
    lines = err.splitlines()
    assert "\r" not in err and len(lines) == 5          # one line per 0.25 s chunk and a last one
    assert lines[0].startswith("simulate: 0.25/1 s (25%)") and lines[-1].startswith("simulate: 1/1 s (100%)")
    assert main(["simulate", "--t-final", "1", "--quiet", "--out", str(tmp_path)]) == 0
    assert capsys.readouterr().err == ""


def test_verify_progress_per_entry(capsys, monkeypatch):
    from tpv_sym import verify
    monkeypatch.setattr(progress, "DELAY", 0.0)
    monkeypatch.setattr(progress, "INTERVAL", 0.0)
    entries = verify.run(samples=4, progress=True)
    lines = capsys.readouterr().err.splitlines()
    assert len(lines) == len(entries) + 1
    assert lines[0].startswith(f"verify: 1/{len(entries)} entry") and lines[0].endswith(f"({entries[0].equation})")


def test_concise_repr():
    r = simulate(seed=0, t_final=1.0)
    text = repr(r)
    assert text == str(r) and len(text) < 200 and "array" not in text
    assert text.startswith("SimulationResult(status='failed', reason_code='F_saturation', t = 0..0.38 s")
    assert "seed=0" in text


@pytest.mark.parametrize("argv", [["simulate", "--x0"], ["bogus"], ["montecarlo"], ["simulate", "--format", "jpg"],
                                  ["simulate", "--seed", "x"]])
def test_usage_errors_are_one_line(argv, capsys):
    with pytest.raises(SystemExit) as e:
        main(argv)
    err = capsys.readouterr().err.strip().splitlines()
    assert e.value.code == 2 and len(err) == 1 and "error: " in err[0] and err[0].endswith("--help)")
