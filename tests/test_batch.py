"""Batch studies: rows reproducible alone, every run classified, executors agree, Ctrl-C keeps rows."""
import json
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from tpv_sym import simulate
from tpv_sym.studies.batch import ROW_FIELDS, Study, close_executor, make_executor, read_runs, run_one, run_study
from tpv_sym.cli import main


def comparable(rows):
    """Rows without the wall time, by index."""
    return sorted(({k: v for k, v in r.items() if k != "wall_s"} for r in rows), key=lambda r: int(r["index"]))


def test_rows_classified_and_reproducible_alone(tmp_path):
    study = Study(n=12, seed=0, t_final=20.0)
    summary = run_study(study, tmp_path, progress=False)
    rows = read_runs(tmp_path / "runs.csv")
    assert len(rows) == 12 and list(rows[0]) == ROW_FIELDS
    assert {r["status"] for r in rows} <= {"converged", "not_converged", "failed"}
    assert all(r["reason"] for r in rows if r["status"] != "converged")
    assert summary["runs"] == 12 and sum(summary["by_status"].values()) == 12
    assert json.loads((tmp_path / "summary.json").read_text())["by_status"] == summary["by_status"]
    # any row alone: `simulate --seed <seed>` gives the same trajectory and outcome
    for r in rows[:4]:
        res = simulate(seed=int(r["seed"]), t_final=20.0)
        assert np.allclose(res.x0[:10], [float(r[k]) for k in ROW_FIELDS[2:12]], rtol=0, atol=0)
        assert res.status == r["status"]
        assert abs(float(res.p_tilde_norm[-1]) - float(r["final_error"])) <= 1e-12 * max(1.0, float(r["final_error"]))


def test_failures_stop_early_with_reason():
    row = run_one(Study(n=1, seed=0, t_final=100.0), 0)       # seed 0: F saturates before 0.4 s
    assert row["status"] == "failed" and row["reason"] == "F_saturation"
    assert row["t_fail"] < 1.0 and row["wall_s"] < 5.0


def test_perturbed_study_records_plant(tmp_path):
    study = Study(n=3, seed=5, t_final=2.0, perturb_mass=0.2, perturb_inertia=0.3, dist_scale_min=0.5,
                  dist_scale_max=1.5)
    run_study(study, tmp_path, progress=False)
    rows = read_runs(tmp_path / "runs.csv")
    for r in rows:
        assert 0.08 <= float(r["m"]) <= 0.12 and 0.5 <= float(r["dist_scale"]) <= 1.5
    r = rows[0]
    res = simulate(study.params.replace(m=float(r["m"]), J=(float(r["Jx"]), float(r["Jy"]), float(r["Jz"]))),
                   seed=int(r["seed"]), t_final=2.0, dist_scale=float(r["dist_scale"]))
    assert abs(float(res.p_tilde_norm[-1]) - float(r["final_error"])) < 1e-12


def test_dask_local_cluster_gives_same_rows(tmp_path):
    pytest.importorskip("dask.distributed", reason="the dask extra is installed by .ci/run")
    study = Study(n=6, seed=7, t_final=5.0)
    run_study(study, tmp_path / "local", progress=False)
    ex = make_executor("dask", 2)
    try:
        run_study(study, tmp_path / "dask", ex, progress=False)
    finally:
        close_executor(ex)
    assert comparable(read_runs(tmp_path / "local" / "runs.csv")) == comparable(read_runs(tmp_path / "dask" / "runs.csv"))


def test_cli_montecarlo_with_plots(tmp_path, capsys, monkeypatch):
    from tpv_sym import progress
    monkeypatch.setattr(progress, "DELAY", 0.0)          # show progress even for this short study
    monkeypatch.setattr(progress, "INTERVAL", 0.0)
    assert main(["montecarlo", "--n", "4", "--t-final", "3", "--out", str(tmp_path), "--plot"]) == 0
    out = capsys.readouterr()
    assert "run/s" in out.err and "ETA" in out.err and "\r" not in out.err   # plain lines on stderr
    assert "4 runs in" in out.out
    assert (tmp_path / "region_of_attraction.png").stat().st_size > 10000
    assert (tmp_path / "t_conv_histogram.png").is_file()


def test_ctrl_c_keeps_finished_rows(tmp_path):
    p = subprocess.Popen([sys.executable, "-m", "tpv_sym", "montecarlo", "--n", "400", "--t-final", "100",
                          "--out", str(tmp_path)], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                         start_new_session=True)
    runs = tmp_path / "runs.csv"
    deadline = time.time() + 120
    while time.time() < deadline and (not runs.exists() or len(runs.read_text().splitlines()) < 6):
        time.sleep(0.2)
    os.killpg(p.pid, signal.SIGINT)
    _, err = p.communicate(timeout=120)
    assert p.returncode == 130, err
    assert "interrupted (SIGINT): keeping the" in err
    rows = read_runs(runs)
    assert 5 <= len(rows) < 400
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["interrupted"] is True and summary["runs"] == len(rows)


def test_scaled_disturbance_is_a_runtime_parameter(monkeypatch):
    """--dist-scale: every run passes its scale as simulate's dist_scale (a parameter of the compiled
    closed loop), not as a new Disturbance expression, which compiled a library per run (1 run/s)."""
    from tpv_sym.studies import batch
    calls = []
    real = batch.simulate

    def spy(*a, **kw):
        calls.append(kw)
        return real(*a, **kw)
    monkeypatch.setattr(batch, "simulate", spy)
    study = Study(n=3, seed=5, t_final=0.5, dist_scale_min=0.2, dist_scale_max=1.8)
    rows = [run_one(study, i) for i in range(3)]
    assert len(calls) == 3 and all(kw.get("disturbance") is None for kw in calls)
    scales = [kw["dist_scale"] for kw in calls]
    assert len(set(scales)) == 3 and all(0.2 <= k <= 1.8 for k in scales)
    assert [r["dist_scale"] for r in rows] == scales
