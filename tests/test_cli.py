"""`tpv-sym simulate`: files, summary, reproducibility, failures and bad input."""
import json
import subprocess
import sys

import numpy as np

from tpv_sym.cli import main
from tpv_sym.files import read_trajectory
from tpv_sym.layout import CSV_COLUMNS
from tpv_sym.params import Params
from tpv_sym.sim.run import simulate


def test_simulate_writes_csv_and_params(tmp_path, capsys):
    assert main(["simulate", "--t-final", "3", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "status: not_converged" in out and "min kappa1" in out and "final theta_hat" in out
    header = (tmp_path / "trajectory.csv").read_text().splitlines()[0]
    assert header.split(",") == list(CSV_COLUMNS)
    data = read_trajectory(tmp_path / "trajectory.csv")
    assert data["t"].size == 301 and data["t"][-1] == 3.0
    doc = json.loads((tmp_path / "params.json").read_text())
    assert set(Params().to_dict()) <= set(doc["params"]) and len(doc["x0"]) == 13 and doc["seed"] == 9
    # the files reproduce the run: reload parameters and x0, simulate again
    again = simulate(Params.load(tmp_path / "params.json"), x0=doc["x0"], t_final=doc["t_final"],
                     **{k: doc["settings"][k] for k in ("dt", "rtol", "atol", "chunk", "max_num_steps")})
    assert np.allclose(again.x[:, 0], data["px"], rtol=0, atol=1e-15)
    # CSV columns are what they say: thrust and F against a recomputation from the state
    assert np.allclose(data["T"], np.linalg.norm(np.c_[data["Fx"], data["Fy"], data["Fz"] - 9.8], axis=1)
                       / (10 + data["thetabar_hat"]), rtol=1e-12)


def test_params_file_toml(tmp_path, capsys):
    f = tmp_path / "p.toml"
    f.write_text("k3 = 9.0\nJ = [0.2, 0.2, 0.3]\n")
    assert main(["simulate", "--t-final", "0.5", "--params", str(f), "--out", str(tmp_path)]) == 0
    assert json.loads((tmp_path / "params.json").read_text())["params"]["k3"] == 9.0


def test_failure_exit_code_and_partial_output(tmp_path, capsys):
    assert main(["simulate", "--seed", "0", "--t-final", "5", "--out", str(tmp_path)]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("tpv-sym: simulation failed (F_saturation): F reached its saturation bound")
    assert read_trajectory(tmp_path / "trajectory.csv")["t"][-1] < 1.0


def test_bad_input_one_line_exit_2(tmp_path, capsys):
    f = tmp_path / "p.json"
    f.write_text(json.dumps({"Um": 10.0}))
    assert main(["simulate", "--params", str(f), "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [err[0]] and err[0].startswith("tpv-sym: error: Um: Theorem 1 needs Um < g")
    assert main(["simulate", "--t-final", "-1", "--out", str(tmp_path)]) == 2


def test_module_entry_point(tmp_path):
    p = subprocess.run([sys.executable, "-m", "tpv_sym", "simulate", "--t-final", "0.2", "--out", str(tmp_path)],
                       capture_output=True, text=True)
    assert p.returncode == 0 and "status:" in p.stdout


def test_plot_writes_figures_2_to_8(tmp_path, capsys):
    assert main(["simulate", "--t-final", "1", "--out", str(tmp_path), "--plot"]) == 0
    pngs = sorted(p.name for p in tmp_path.glob("fig*.png"))
    assert [n[:4] for n in pngs] == ["fig2", "fig3", "fig4", "fig5", "fig6", "fig7", "fig8"]
    assert all((tmp_path / n).stat().st_size > 5000 for n in pngs)
