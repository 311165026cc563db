"""Backend conformance: every registered backend (sim/backends.py) runs the same short
Section 5 runs and returns the same result fields, signals, settings record and failure
names.  A new backend registered there is checked here without changing this file (give it
its settings in EXTRA if it needs any)."""
import dataclasses

import numpy as np
import pytest

from tpv_sym import Params, simulate
from tpv_sym.failures import FAILURES
from tpv_sym.sim import backends
from tpv_sym.sim.run import SimulationResult

EXTRA = {"sampled": {"sample_rate": 1000.0}}        # backend -> the settings it needs
NAMES = sorted(backends.BACKENDS)
FAILURE_NAMES = {f.name for f in FAILURES}


def _run(name, params=None, t_final=0.5):
    return simulate(params, t_final=t_final, integrator=name, **EXTRA.get(name, {}))


@pytest.fixture(scope="module")
def reference_run():
    return _run("casadi")


def test_the_registry_holds_the_three_backends():
    assert {"casadi", "native", "sampled"} <= set(NAMES)


@pytest.mark.parametrize("name", NAMES)
def test_same_fields_signals_and_record(name, reference_run):
    if backends.BACKENDS[name].available():
        pytest.skip(backends.BACKENDS[name].available())
    r, ref = _run(name), reference_run
    assert isinstance(r, SimulationResult)
    assert [f.name for f in dataclasses.fields(r)] == [f.name for f in dataclasses.fields(ref)]
    assert r.status in ("converged", "not_converged") and r.reason_code in FAILURE_NAMES | {""}
    assert r.t.shape == ref.t.shape and np.array_equal(r.t, ref.t)
    assert r.x.shape == ref.x.shape and r.xc.shape == ref.xc.shape and r.ref.shape == ref.ref.shape
    assert set(r.signals) == set(ref.signals)
    for k, v in ref.signals.items():
        assert r.signals[k].shape == v.shape, k
    assert set(r.summary()) == set(ref.summary())
    assert r.settings["integrator"] == r.stats["integrator"] == name
    assert {"dt", "rtol", "atol", "chunk", "max_num_steps", "dist_scale", "scenario"} <= set(r.settings)
    assert backends.describe(r)
    # the same run: the sampled controller at 1 kHz stays within a few mm of the continuous one
    assert np.abs(r.x[:, :3] - ref.x[:, :3]).max() < 1e-2


@pytest.mark.parametrize("name", NAMES)
@pytest.mark.parametrize("params,code", [(Params(Um=0.6, um1=0.3), "F_saturation"),
                                         (Params(lambda1=50.0), "kappa1_zero")],
                         ids=["F_saturation", "kappa1_zero"])
def test_same_failure_names(name, params, code):
    if backends.BACKENDS[name].available():
        pytest.skip(backends.BACKENDS[name].available())
    r = _run(name, params, t_final=3.0)
    assert (r.status, r.reason_code) == ("failed", code) and r.reason
    assert r.reason_code in FAILURE_NAMES


def test_unknown_backend_is_one_line():
    from tpv_sym.errors import ParameterError
    with pytest.raises(ParameterError, match="integrator: must be one of casadi, native, sampled"):
        simulate(t_final=0.1, integrator="rk4")
