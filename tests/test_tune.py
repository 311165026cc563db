"""tpv-sym tune: the search plumbing, held-out seeds, presets, Ctrl-C and resume."""
import csv
import json
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from tpv_sym import Params
from tpv_sym.cli import main
from tpv_sym.params import ParameterError

optuna = pytest.importorskip("optuna")
from tpv_sym.studies.tune import TuneConfig, run, wilson  # noqa: E402

TINY = dict(n_trials=3, draws=2, horizon=1.0, prune_after=0, startup_trials=2, validate_draws=2,
            validate_horizon=1.0, validate_seed=500, theory_samples=20)


def _complete_trials(db: Path) -> int:
    """COMPLETE trials in an Optuna SQLite study, read without writing (0 while it has no table yet)."""
    import sqlite3
    if not db.exists():
        return 0
    try:
        con = sqlite3.connect(f"file:{db}?mode=ro", uri=True, timeout=1.0)
        try:
            return con.execute("SELECT COUNT(*) FROM trials WHERE state = 'COMPLETE'").fetchone()[0]
        finally:
            con.close()
    except sqlite3.Error:         # not created yet, or locked for longer than the timeout
        return 0


def _trials(path):
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


def test_tiny_search_end_to_end(tmp_path):
    from tpv_sym.studies.batch import make_executor, close_executor
    cfg = TuneConfig(out=str(tmp_path / "t"), law="variant", preset_name="tiny", **TINY)
    ex = make_executor("process", 2)
    try:
        s = run(cfg, ex, progress=False, command="tpv-sym tune (test)")
    finally:
        close_executor(ex)
    out = Path(cfg.out)
    rows = _trials(out / "trials.csv")
    assert len(rows) == 3 and [r["number"] for r in rows] == ["0", "1", "2"]
    # trial 0 is the paper's gains (the reference point of the front)
    assert float(rows[0]["k1"]) == 4.0 and float(rows[0]["kq"]) == 5.0
    assert all(r["state"] == "COMPLETE" and int(r["n_draws"]) == 2 for r in rows)
    # on a 1 s horizon nothing converges, and every run has a reason
    assert all(float(r["converged_fraction"]) == 0.0 and r["failures"] for r in rows)
    assert s["best"].startswith("trial") and not s["interrupted"]
    v = s["validation"]
    assert set(v) == {"section5", s["best"]}
    for name in v:
        for dist in ("section5", "wide"):
            r = v[name][dist]
            assert r["n_draws"] == 2 and r["unexplained_failures"] == 0
            assert sum(r["failures"].values()) + r["converged"] == 2
    assert v["section5"]["section5"]["seeds"] == [500, 502] and v["section5"]["wide"]["seeds"] == [502, 504]
    assert s["targets"]["section5_99pct"]["met"] is False           # measured, not assumed
    assert (out / "pareto.png").stat().st_size > 0 and (out / "region_of_attraction_section5.png").is_file()
    preset = (out / "preset_tiny.toml").read_text()
    assert "# Command: tpv-sym tune (test)" in preset and "shortest_rotation = 1.0" in preset
    P = Params.load(out / "preset_tiny.toml")
    assert P.shortest_rotation == 1.0 and P.validate()
    th = s["theory"][s["best"]]
    assert {"Thm 1", "39", "33 (corrected)", "k3_corrected_39"} <= set(th)
    assert json.loads((out / "summary.json").read_text())["best"] == s["best"]


def test_held_out_seeds_are_disjoint():
    cfg = TuneConfig().validate()
    search, val, wide = set(cfg.search_seeds()), set(cfg.validation_seeds()), set(cfg.wide_seeds())
    assert len(val) >= 1000 and len(wide) >= 1000
    assert not (search & val) and not (search & wide) and not (val & wide)
    with pytest.raises(ParameterError, match="overlap"):
        TuneConfig(draws=24, validate_seed=10).validate()
    with pytest.raises(ParameterError, match="overlap"):
        TuneConfig(search_seed=1_000_500).validate()


def test_bad_options_name_the_parameter(tmp_path, capsys):
    assert main(["tune", "--out", str(tmp_path), "--bound", "k1=3"]) == 2
    assert "bound" in capsys.readouterr().err
    assert main(["tune", "--out", str(tmp_path), "--bound", "nope=1:2"]) == 2
    assert main(["tune", "--out", str(tmp_path), "--draws", "0"]) == 2
    assert main(["tune", "--out", str(tmp_path), "--preset", "nope"]) == 2
    assert "preset" in capsys.readouterr().err


def test_params_file_is_the_start_and_the_baseline(tmp_path):
    """--params FILE (as codegen's and verify's): its values over --preset are trial 0 of the
    search and the baseline the validation measures the best trial against."""
    from tpv_sym.studies.batch import close_executor, make_executor
    cfg = TuneConfig(out=str(tmp_path / "t"), overrides={"k1": 2.5, "kq": 7.0}, overrides_from="gains.toml",
                     preset_name="g", **{**TINY, "n_trials": 1}, validate_top=1)
    assert cfg.validate().start_params() == Params(k1=2.5, kq=7.0) and cfg.baseline_name() == "section5+gains"
    ex = make_executor("process", 2)
    try:
        s = run(cfg, ex, progress=False)
    finally:
        close_executor(ex)
    rows = _trials(Path(cfg.out) / "trials.csv")
    assert (float(rows[0]["k1"]), float(rows[0]["kq"])) == (2.5, 7.0)
    assert set(s["validation"]) == {"section5+gains", "trial0"} and s["best"] == "trial0"
    preset = (Path(cfg.out) / "preset_g.toml").read_text()
    assert "# The baseline (section5+gains) on the same draws:" in preset
    assert Params.load(Path(cfg.out) / "preset_g.toml") == Params(k1=2.5, kq=7.0)


def test_params_file_on_the_cli(tmp_path, capsys):
    f = tmp_path / "gains.toml"
    f.write_text("k1 = 2.5\n")
    tiny = ["--trials", "1", "--draws", "1", "--horizon", "0.5", "--prune-after", "0", "--startup-trials", "1",
            "--validate-top", "0", "--workers", "1", "--quiet"]
    assert main(["tune", "--out", str(tmp_path / "t"), "--params", str(f), *tiny]) == 0
    summary = json.loads((tmp_path / "t" / "summary.json").read_text())
    assert summary["config"]["overrides"] == {"k1": 2.5} and summary["config"]["overrides_from"] == str(f)
    assert float(_trials(tmp_path / "t" / "trials.csv")[0]["k1"]) == 2.5
    f.write_text("k1 = 3.0\n")                 # another start: the stored study is not resumed with it
    capsys.readouterr()
    assert main(["tune", "--out", str(tmp_path / "t"), "--params", str(f), *tiny]) == 2
    assert "other settings (overrides)" in capsys.readouterr().err
    f.write_text("k1 = -1\n")
    assert main(["tune", "--out", str(tmp_path / "u"), "--params", str(f), *tiny]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("tpv-sym: error: k1: must be > 0") and not (tmp_path / "u").exists()


def test_wilson_interval():
    lo, hi = wilson(990, 1000)
    assert 0.981 < lo < 0.99 < hi < 0.996
    assert wilson(0, 10)[0] == 0.0 and wilson(10, 10)[1] == pytest.approx(1.0)


# ---- presets --------------------------------------------------------------------------
def test_presets_load_in_python():
    names = Params.presets()
    assert "section5" in names
    assert Params.preset("section5") == Params()
    for name in names:
        P = Params.preset(name).validate()
        if name != "section5":
            assert P != Params()
            text = (Path(__file__).parents[1] / "tpv_sym" / "params" / "presets" / f"{name}.toml").read_text()
            assert "# Command: tpv-sym tune" in text and "held-out" in text.lower()
    with pytest.raises(ParameterError, match="unknown preset"):
        Params.preset("no_such_preset")


@pytest.mark.parametrize("name", Params.presets())
def test_preset_on_the_cli(tmp_path, name):
    assert main(["simulate", "--preset", name, "--t-final", "0.05", "--out", str(tmp_path / "s")]) == 0
    saved = json.loads((tmp_path / "s" / "params.json").read_text())["params"]
    assert Params.from_dict(saved) == Params.preset(name)


def test_preset_over_params_file(tmp_path):
    f = tmp_path / "p.toml"
    f.write_text("k2 = 2.5\n")
    name = Params.presets()[-1]
    P = Params.load(f, base=Params.preset(name))
    assert P.k2 == 2.5 and P.kq == Params.preset(name).kq


def test_codegen_preset(tmp_path):
    name = next((n for n in Params.presets() if n != "section5"), None)
    if name is None:
        pytest.skip("no tuned preset shipped yet")
    assert main(["codegen", "--preset", name, "--out", str(tmp_path / "g")]) == 0
    h = (tmp_path / "g" / "tpv_params.h").read_text()
    ref = (Path(__file__).parents[1] / "generated" / "tpv_params.h").read_text()
    assert h != ref and f"PRESET '{name}'" in h and "NOT the paper's Section 5 values" in h
    P = Params.preset(name)
    assert f"  {P.kq!r}, /* kq */" in h and f"  {P.k1!r}, /* k1 */" in h
    # the committed generated/ stays section5
    assert f"  {Params().kq!r}, /* kq */" in ref
    for stem in ("tpv_controller.c", "tpv_plant.c"):
        assert (tmp_path / "g" / stem).read_text() == (Path(__file__).parents[1] / "generated" / stem).read_text()


# ---- Ctrl-C keeps the trials, a rerun resumes -----------------------------------------
def test_sigint_keeps_trials_and_resume_continues(tmp_path):
    out = tmp_path / "t"
    args = [sys.executable, "-m", "tpv_sym", "tune", "--out", str(out), "--draws", "2", "--horizon", "0.3",
            "--prune-after", "0", "--startup-trials", "50", "--validate-top", "0", "--quiet", "--workers", "1"]
    proc = subprocess.Popen(args + ["--trials", "200"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    # Wait for 2 finished trials (a few seconds each, even at load 10) by reading the study's
    # database read-only: opening it with optuna.load_study while the tuner creates it could create
    # the schema itself, racing the tuner (which then failed, and no trial ever finished).
    deadline = time.monotonic() + 600
    n = 0
    while n < 2:
        assert proc.poll() is None, f"tune ended before 2 trials finished: {proc.communicate()[1][-800:]}"
        assert time.monotonic() < deadline, "no 2 trials finished within 600 s"
        time.sleep(0.2)
        n = _complete_trials(out / "optuna.db")
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, err
    s = json.loads((out / "summary.json").read_text())
    assert s["interrupted"] is True
    first = _trials(out / "trials.csv")
    done = [r for r in first if r["state"] == "COMPLETE"]
    assert len(done) >= 2
    target = len(done) + 2
    r = subprocess.run(args + ["--trials", str(target)], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    again = _trials(out / "trials.csv")
    done2 = [r for r in again if r["state"] == "COMPLETE"]
    assert len(done2) == target
    # the finished trials of the first run are kept as they were
    keep = ("number", "k1", "kq", "converged_fraction")
    assert [{k: r[k] for k in keep} for r in done] == [{k: r[k] for k in keep} for r in done2[:len(done)]]
    # a different search on the same folder is refused, not mixed in
    r = subprocess.run(args + ["--draws", "3", "--trials", "1"], capture_output=True, text=True, timeout=60)
    assert r.returncode == 2 and "other settings" in r.stderr


def test_fast_paper_law_converges_on_held_out_seeds():
    """The shipped preset fast_paper_law is the paper's law (only gains differ) and converges, fast,
    from the first held-out Section 5 draws its header reports (seeds 1 000 000 ...)."""
    from tpv_sym import simulate
    P = Params.preset("fast_paper_law")
    assert P.shortest_rotation == 0 and P.yaw_tracking == 0 and P.replace(
        **{k: getattr(Params(), k) for k in ("c1", "c2", "epsilon", "k1", "k2", "k3", "kq", "sigma1", "sigma2",
                                             "um1")}) == Params()
    for seed in range(1_000_000, 1_000_005):
        r = simulate(P, seed=seed)
        assert r.status == "converged" and r.t_conv < 15.5, (seed, r.status, r.t_conv)


def test_command_rates_measure_the_commands():
    import numpy as np
    from tpv_sym.studies.batch import command_rates
    t = np.linspace(0.0, 1.0, 101)
    r = command_rates(t, 2.0 * t, np.c_[np.zeros_like(t), 3.0 * t, 4.0 * t])
    assert r["T_rate"] == pytest.approx(2.0) and r["Gamma_rate"] == pytest.approx(5.0)
    assert all(np.isnan(v) for v in command_rates(t[:1], t[:1], np.zeros((1, 3))).values())


def test_stiffer_attitude_gains_give_rougher_commands():
    # the smoothness tune reports is a property of the gains: the same draw with the attitude
    # gains c2, kq four times the paper's moves Gamma faster
    from tpv_sym.studies.batch import Study, run_one
    P = Params()
    rows = [run_one(Study(n=1, seed=3, t_final=2.0, params=p), 0) for p in (P, P.replace(c2=4 * P.c2, kq=4 * P.kq))]
    assert all(np.isfinite(r["Gamma_rate"]) and r["Gamma_rate"] > 0 for r in rows)
    assert rows[1]["Gamma_rate"] > 1.5 * rows[0]["Gamma_rate"]


def test_smoothness_constraint_marks_and_ranks_trials(tmp_path):
    from types import SimpleNamespace

    from optuna.trial import TrialState

    from tpv_sym.studies.batch import close_executor, make_executor
    from tpv_sym.studies.tune import feasible, ranked
    assert feasible({"command_rate": 2.0}, None) and feasible({"command_rate": 2.0}, 2.0)
    assert not feasible({"command_rate": 2.1}, 2.0) and not feasible({"command_rate": float("nan")}, 2.0)
    trials = [SimpleNamespace(number=0, state=TrialState.COMPLETE, values=(1.0, 1.0, 0.5), user_attrs={"feasible": False}),
              SimpleNamespace(number=1, state=TrialState.COMPLETE, values=(0.5, 1.0, 0.5), user_attrs={"feasible": True})]
    assert [t.number for t in ranked(SimpleNamespace(trials=trials))] == [1, 0]   # feasible first, though less converged
    with pytest.raises(ParameterError, match="max_command_rate"):
        TuneConfig(max_command_rate=-1.0).validate()
    ex = make_executor("process", 2)
    try:
        cfg = TuneConfig(out=str(tmp_path / "t"), max_command_rate=1e-9, **{**TINY, "n_trials": 2}, validate_top=0)
        s = run(cfg, ex, progress=False)
    finally:
        close_executor(ex)
    rows = _trials(Path(cfg.out) / "trials.csv")
    assert all(float(r["command_rate"]) > 1e-9 and r["feasible"] == "False" for r in rows)
    assert s["search"]["feasible_trials"] == 0 and s["search"]["max_command_rate"] == 1e-9
    with pytest.raises(ParameterError, match="other settings"):      # a resumed study keeps its constraint
        run(TuneConfig(out=cfg.out, max_command_rate=1.0, **{**TINY, "n_trials": 2}, validate_top=0), progress=False)
