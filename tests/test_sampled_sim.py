"""Sampled-data mode, simulate(..., sample_rate=f): the generated C controller at f Hz with a
zero-order hold and the plant by RK4, returning the continuous path's result object."""
import importlib
import json

import numpy as np
import pytest

from tpv_sym import Params, simulate
from tpv_sym.params import ParameterError

sampled_sim = importlib.import_module("tpv_sym.sim.sampled")


@pytest.fixture(scope="module")
def exact_law_run():
    return simulate(Params(nu_eps=0.0), sample_rate=1000.0)


def test_exact_sign_law_at_1khz_tracks_like_the_continuous_run(exact_law_run, section5_run):
    """nu_eps = 0 (45) at 1 kHz against CVODES with nu_eps = 1e-3 (as the SIL test): the
    zero-order hold and the smoothing differ by mm in the chattering, not after it."""
    a, b = exact_law_run, section5_run
    assert a.stats["integrator"] == "sampled" and a.stats["n_samples"] == 100000
    assert a.status == "converged" and np.array_equal(a.t, b.t)
    assert abs(a.t_conv - b.t_conv) < 0.1
    d = np.linalg.norm(a.x[:, 0:3] - b.x[:, 0:3], axis=1)
    assert d.max() < 2e-2 and d[a.t >= 25].max() < 1e-4
    assert a.settings["sample_rate"] == 1000.0 and a.settings["substeps"] == 1
    # the recorded signals are the law at the recorded states (the command of that sample)
    sig = importlib.import_module("tpv_sym.model.closed_loop").signals_function()
    vals = sig(a.x[1234], a.xc[1234], a.ref[1234], a.params.controller_vector())
    assert np.allclose(np.asarray(vals[1]).ravel(), a.T[1234], rtol=1e-12)
    assert np.allclose(np.linalg.norm(a.x[:, 6:10], axis=1), 1, atol=1e-12)     # renormalised each sample


def test_c_driver_and_python_fallback_run_the_same_scheme(monkeypatch):
    """The compiled driver and the fallback on the CasADi Function of the same sampled step
    (no compiler): the same samples, within rounding."""
    a = simulate(sample_rate=500.0, t_final=1.0, seed=3, substeps=2)
    monkeypatch.setattr(sampled_sim, "compiler_available", lambda: False)
    b = simulate(sample_rate=500.0, t_final=1.0, seed=3, substeps=2)
    assert a.stats["rhs"] != "sx" and b.stats["rhs"] == "sx" and "fallback" in b.stats
    assert a.status == b.status and a.t.size == b.t.size
    assert np.abs(a.x - b.x).max() < 1e-9 and np.abs(a.xc - b.xc).max() < 1e-9
    assert np.abs(a.F - b.F).max() < 1e-9


def test_zero_order_hold_converges_to_continuous_with_rate():
    """Halving the sample period halves the distance to the continuous run (first order, as
    a zero-order hold predicts), nu_eps matched."""
    c = simulate(t_final=3.0, seed=9)
    d = [np.abs(simulate(sample_rate=f, t_final=3.0, seed=9).x[:, 0:3] - c.x[:, 0:3]).max() for f in (500.0, 1000.0)]
    assert d[1] < 0.7 * d[0] and d[1] < 2e-3


def test_failure_stops_at_the_unhealthy_sample():
    r = simulate(seed=0, t_final=5.0, sample_rate=1000.0)
    assert r.status == "failed" and r.reason_code == "F_saturation" and "sample" in r.reason
    assert 0 < r.t[-1] < 1.0 and r.x.shape[0] == r.t.size == r.F.shape[0] and np.all(np.isfinite(r.x))
    k = simulate(Params(kappa1_0=1e-3, lambda1=50.0), t_final=2.0, sample_rate=1000.0)
    assert k.status == "failed" and k.reason_code == "kappa1_zero" and np.all(k.xc[:, 3] > 0)


@pytest.mark.parametrize("kw,param", [({"sample_rate": 0.0}, "sample_rate"), ({"sample_rate": float("nan")}, "sample_rate"),
                                      ({"sample_rate": 333.0}, "sample_rate"),   # 10 ms is not whole samples
                                      ({"sample_rate": 1000.0, "substeps": 0}, "substeps")])
def test_bad_sample_rate(kw, param):
    with pytest.raises(ParameterError) as e:
        simulate(t_final=0.1, **kw)
    assert e.value.parameter == param


def test_cli_sample_rate_and_replay(tmp_path, capsys):
    from tpv_sym.cli import main
    assert main(["simulate", "--quiet", "--sample-rate", "1000", "--nu-eps", "0", "--t-final", "2",
                 "--out", str(tmp_path / "a")]) == 0
    assert "controller at 1000 Hz (zero-order hold)" in capsys.readouterr().out
    doc = json.loads((tmp_path / "a" / "params.json").read_text())
    assert doc["settings"]["sample_rate"] == 1000.0 and doc["params"]["nu_eps"] == 0.0
    assert main(["simulate", "--quiet", "--replay", str(tmp_path / "a"), "--out", str(tmp_path / "b")]) == 0
    assert "identical to the recorded one" in capsys.readouterr().out
    assert main(["simulate", "--quiet", "--substeps", "2", "--t-final", "1", "--out", str(tmp_path / "c")]) == 2
    err = capsys.readouterr().err
    assert "substeps" in err and "Traceback" not in err


def test_montecarlo_in_sampled_mode(tmp_path):
    from tpv_sym.studies.batch import Study, run_study
    from concurrent.futures import ThreadPoolExecutor
    study = Study(n=3, seed=8, t_final=2.0, sample_rate=1000.0).validate()
    with ThreadPoolExecutor(1) as ex:
        summary = run_study(study, tmp_path, ex, progress=False)
    assert summary["runs"] == 3 and summary["study"]["sample_rate"] == 1000.0
    assert sum(v["runs"] for v in summary["cost_by_status"].values()) == 3
    with pytest.raises(ParameterError):
        Study(n=1, sample_rate=-1.0).validate()
