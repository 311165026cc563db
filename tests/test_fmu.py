"""The FMUs of `tpv-sym fmu` (tpv_sym/fmu/), validated and run by FMPy.

- both FMUs pass fmpy.validation.validate_fmu; their variables are the layouts' (trajectory.csv's
  names), their start values the Params and the seed-9 draw of `tpv-sym simulate`;
- the controller FMU stepped by FMPy, with the plant by RK4 as tpv_sym's sampled mode does it,
  equals simulate(sample_rate=100) bit for bit on the same arithmetic (the Python path) and to
  1e-13 m against the compiled driver (measured 2.8e-15 m over 10 s);
- fmpy.simulate_fmu of the closed loop (FMPy's CVode, BDF, rtol = atol = 1e-8) equals
  simulate() (CVODES, rtol = atol = 1e-8) to 5e-6 m over 10 s (measured 4.7e-7 m; 3.4e-6 m over
  100 s, in tpv_sym/fmu/README.md);
- two instances, reset, FMU states, and bad values give FMI status codes with a logger line.
"""
from __future__ import annotations

import ctypes
import shutil
import subprocess
import zipfile
from pathlib import Path

import numpy as np
import pytest

fmpy = pytest.importorskip("fmpy", reason="the fmu extra (FMPy) is not installed (.ci/run installs it)")
from fmpy import extract, read_model_description  # noqa: E402
from fmpy.fmi1 import FMICallException  # noqa: E402
from fmpy.fmi2 import (FMU2Model, FMU2Slave, calloc, fmi2CallbackAllocateMemoryTYPE,  # noqa: E402
                       fmi2CallbackFreeMemoryTYPE, fmi2CallbackFunctions, fmi2CallbackLoggerTYPE, free)
from fmpy.validation import validate_fmu  # noqa: E402

from tpv_sym.build.compiled import compiler_available  # noqa: E402
from tpv_sym.layout import CONTROLLER_PARAMS, CSV_COLUMNS, NX, NXC  # noqa: E402
from tpv_sym.params.core import Params  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
X = list(CSV_COLUMNS[1:1 + NX])
XC = list(CSV_COLUMNS[1 + NX:1 + NX + NXC])
REF = list(CSV_COLUMNS[1 + NX + NXC:1 + NX + NXC + 15])
RATE = 100.0

pytestmark = pytest.mark.skipif(not compiler_available(), reason="no C compiler to build the FMUs' binaries")


@pytest.fixture(scope="module")
def fmus(tmp_path_factory):
    from tpv_sym.fmu import build_closed_loop_fmu, build_controller_fmu
    d = tmp_path_factory.mktemp("fmu")
    return {"controller": build_controller_fmu(d / "controller.fmu", sample_rate=RATE),
            "controller_recovery": build_controller_fmu(d / "controller_recovery.fmu", sample_rate=RATE,
                                                        recovery=True),
            "closed_loop": build_closed_loop_fmu(d / "closed_loop.fmu")}


class Logged:
    """FMPy callbacks that keep the FMU's logger lines (status, message)."""

    def __init__(self):
        from fmpy.logging import addLoggerProxy
        self.lines = []

        def logger(env, name, status, category, message):
            self.lines.append((status, message.decode()))
        self.cb = fmi2CallbackFunctions()
        self.cb.logger = fmi2CallbackLoggerTYPE(logger)
        self.cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        self.cb.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        addLoggerProxy(ctypes.byref(self.cb))

    def last(self) -> str:
        return self.lines[-1][1] if self.lines else ""


class Instance:
    def __init__(self, path, name="a", cls=FMU2Slave, logged=None, unzipdir=None):
        self.md = read_model_description(str(path))
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        iface = self.md.coSimulation if cls is FMU2Slave else self.md.modelExchange
        self.fmu = cls(guid=self.md.guid, unzipDirectory=unzipdir or extract(str(path)),
                       modelIdentifier=iface.modelIdentifier, instanceName=name)
        self.log = logged or Logged()
        self.fmu.instantiate(callbacks=self.log.cb)

    def start(self, **params):
        self.fmu.setupExperiment(startTime=0.0)
        self.fmu.enterInitializationMode()
        if params:
            self.set(**params)
        self.fmu.exitInitializationMode()
        return self

    def set(self, **values):
        self.fmu.setReal([self.vr[k] for k in values], [float(v) for v in values.values()])

    def get(self, *names):
        return np.array(self.fmu.getReal([self.vr[k] for k in names]))

    def set_inputs(self, x, ref):
        self.fmu.setReal([self.vr[n] for n in X + REF], [float(v) for v in np.concatenate([x, ref])])

    def close(self):
        self.fmu.freeInstance()


def _helix_ref(t):
    from tpv_sym.model import reference
    return np.asarray(reference.helix().evaluate(np.array([t]))).reshape(-1)


# ---------------------------------------------------------------- both FMUs

@pytest.mark.parametrize("kind", ["controller", "controller_recovery", "closed_loop"])
def test_fmpy_validates_the_fmu(fmus, kind):
    assert validate_fmu(str(fmus[kind])) == []


@pytest.mark.parametrize("kind", ["controller", "closed_loop"])
def test_sources_inside_rebuild_the_binary_warning_free(fmus, kind, tmp_path):
    """sources/ holds everything: the listed .c files compile alone under -Werror, and the
    library exports the FMI 2.0 functions and nothing else."""
    md = read_model_description(str(fmus[kind]))
    iface = md.coSimulation or md.modelExchange
    with zipfile.ZipFile(fmus[kind]) as zf:
        zf.extractall(tmp_path)
        names = zf.namelist()
    assert f"binaries/linux64/{iface.modelIdentifier}.so" in names
    assert "documentation/licenses/fmi2-headers-BSD-2-Clause.txt" in names
    lib = tmp_path / "rebuilt.so"
    cmd = ["gcc", "-std=c99", "-Wall", "-Wextra", "-Wpedantic", "-Werror", "-O2", "-fPIC", "-shared",
           "-fvisibility=hidden", "-o", str(lib), *md.buildConfigurations[0].sourceFileSets[0].sourceFiles, "-lm"]
    r = subprocess.run(cmd, cwd=tmp_path / "sources", capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    if shutil.which("nm"):
        syms = subprocess.run(["nm", "-D", "--defined-only", str(lib)], capture_output=True, text=True).stdout
        exported = {ln.split()[-1] for ln in syms.splitlines() if ln.strip()}
        assert exported and all(s.startswith("fmi2") for s in exported), sorted(exported)
        assert {"fmi2Instantiate", "fmi2DoStep", "fmi2GetDerivatives", "fmi2Reset"} <= exported


def test_controller_sources_are_the_generated_c(fmus):
    with zipfile.ZipFile(fmus["controller"]) as zf:
        for name in ("tpv_sampled.c", "tpv_sampled.h", "tpv_supervisor.c", "tpv_supervisor.h"):
            assert zf.read(f"sources/{name}").decode() == (ROOT / "generated" / name).read_text()


def test_variables_follow_the_layouts_and_params(fmus):
    p = Params()
    md = read_model_description(str(fmus["controller"]))
    by = {v.name: v for v in md.modelVariables}
    assert [v.name for v in md.modelVariables if v.causality == "input"] == X + REF
    assert [v.name for v in md.modelVariables if v.causality == "output"] == ["T", "Gx", "Gy", "Gz", "health",
                                                                              "mode"]
    assert float(by["recovery"].start) == 0.0 and by["recovery"].variability == "fixed"
    assert [float(by[n].start) for n in CONTROLLER_PARAMS] == list(p.controller_vector())
    assert float(by["Ts"].start) == 1 / RATE and md.defaultExperiment.stepSize == str(1 / RATE)
    assert md.coSimulation.canHandleVariableCommunicationStepSize is False
    assert (by["px"].unit, by["T"].unit, by["Gx"].unit, by["k1"].variability) == ("m", "N", "N.m", "fixed")
    assert all(by[n].causality == "local" for n in XC)

    from tpv_sym.scenario import initial_state
    md = read_model_description(str(fmus["closed_loop"]))
    by = {v.name: v for v in md.modelVariables}
    states = [sv.variable.name for sv in md.derivatives]
    assert states == ["der(" + n + ")" for n in X + XC]
    assert [v.name for v in md.modelVariables if v.initial == "exact" and v.causality == "local"] == X + XC
    assert X + XC + [v.name for v in md.modelVariables if v.causality == "output"] == list(CSV_COLUMNS[1:])
    assert np.array_equal([float(by[n].start) for n in X], initial_state(9))
    assert np.array_equal([float(by[n].start) for n in XC], p.xc0())
    assert (float(by["m"].start), float(by["Jz"].start), md.defaultExperiment.tolerance) == (p.m, p.J[2], None)


# ---------------------------------------------------------------- controller (co-simulation)

def _step_controller(inst, t_final, rate=RATE):
    """The sampled-data loop of tpv_sym.sim.sampled (Python path), the controller being the FMU:
    at t_k the command is read for x(t_k), ref(t_k), held while RK4 integrates the plant over
    one sample, |q| renormalised, then fmi2DoStep advances xc."""
    from tpv_sym.model import disturbances
    from tpv_sym.model.closed_loop import plant_function
    from tpv_sym.scenario import initial_state
    plant, pp, dist = plant_function(), Params().plant_vector(), disturbances.section5()

    def f(t, x, T, G):
        d = 1.0 * np.asarray(dist.evaluate(np.array([t]))).reshape(-1)
        return np.asarray(plant(x, T, G, d, pp)).ravel()
    Ts = 1.0 / rate
    x = initial_state(9)
    rows = [x.copy()]
    for k in range(int(round(t_final * rate))):
        t = k * Ts
        inst.set_inputs(x, _helix_ref(t))
        T, Gx, Gy, Gz = inst.get("T", "Gx", "Gy", "Gz")
        G = np.array([Gx, Gy, Gz])
        k1 = f(t, x, T, G)
        k2 = f(t + Ts / 2, x + Ts / 2 * k1, T, G)
        k3 = f(t + Ts / 2, x + Ts / 2 * k2, T, G)
        k4 = f(t + Ts, x + Ts * k3, T, G)
        x = x + Ts / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        x[6:10] /= np.linalg.norm(x[6:10])
        inst.fmu.doStep(t, Ts)                  # raises on a status above fmi2Warning
        rows.append(x.copy())
    return np.array(rows), inst.get(*XC)


@pytest.fixture(scope="module")
def stepped(fmus):
    inst = Instance(fmus["controller"]).start()
    try:
        return _step_controller(inst, 5.0)
    finally:
        inst.fmu.terminate()
        inst.close()


def test_controller_fmu_equals_the_sampled_simulation_bit_for_bit(stepped, monkeypatch):
    from tpv_sym.sim.run import simulate
    Z, xc = stepped
    monkeypatch.setenv("TPV_SYM_NATIVE", "0")          # the sampled mode's Python path: the same arithmetic
    r = simulate(Params(), t_final=5.0, dt=1 / RATE, sample_rate=RATE)
    assert r.stats["rhs"] == "sx" and r.x.shape == Z.shape
    assert np.array_equal(r.x, Z) and np.array_equal(r.xc[-1], xc)


def test_controller_fmu_matches_the_compiled_sampled_driver(stepped):
    from tpv_sym.sim.run import simulate
    Z, xc = stepped
    r = simulate(Params(), t_final=5.0, dt=1 / RATE, sample_rate=RATE)
    assert r.x.shape == Z.shape
    assert np.abs(r.x - Z).max() < 1e-13 and np.abs(r.xc[-1] - xc).max() < 1e-13


def test_two_instances_are_independent_and_reset_restarts(fmus):
    from tpv_sym.scenario import initial_state
    a, b = Instance(fmus["controller"], "a").start(), Instance(fmus["controller"], "b").start(k1=2.0)
    try:
        x, ref = initial_state(9), _helix_ref(0.0)
        for inst in (a, b):
            inst.set_inputs(x, ref)
        first = a.get("T", "Gx", "Gy", "Gz")
        assert not np.array_equal(first, b.get("T", "Gx", "Gy", "Gz"))     # b has its own k1
        for k in range(3):
            a.fmu.doStep(k / RATE, 1 / RATE)
        stepped_xc = a.get(*XC)
        assert not np.array_equal(stepped_xc, b.get(*XC))
        state = a.fmu.getFMUstate()
        blob = a.fmu.serializeFMUstate(state)
        a.fmu.doStep(3 / RATE, 1 / RATE)
        a.fmu.setFMUstate(a.fmu.deSerializeFMUstate(blob))             # back to t = 3 Ts
        assert np.array_equal(a.get(*XC), stepped_xc)
        a.fmu.freeFMUstate(state)
        a.fmu.reset()                                                  # start values again
        a.start()
        a.set_inputs(x, ref)
        assert np.array_equal(a.get("T", "Gx", "Gy", "Gz"), first)
        assert np.array_equal(a.get(*XC), Params().xc0())
    finally:
        a.close()
        b.close()


def _status(call):
    with pytest.raises(FMICallException) as e:
        call()
    return e.value.status


def test_bad_values_give_fmi2Error_with_a_logger_line(fmus):
    from tpv_sym.scenario import initial_state
    inst = Instance(fmus["controller"]).start()
    log = inst.log
    try:
        x = initial_state(9)
        x[0] = np.nan
        assert _status(lambda: inst.set_inputs(x, _helix_ref(0.0))) == 3
        assert log.last() == "fmi2SetReal: px = nan is not finite"
        assert _status(lambda: inst.fmu.doStep(0.0, 1 / RATE)) == 3           # refused until a reset
        assert "must not be called in state error" in log.last()
        inst.fmu.reset()

        inst.fmu.setupExperiment(startTime=0.0)
        inst.fmu.enterInitializationMode()
        assert _status(lambda: inst.set(k1=-1.0)) == 3
        assert log.last() == "fmi2SetReal: k1 = -1 is out of range: must be > 0"
        inst.fmu.reset()
        inst.fmu.setupExperiment(startTime=0.0)
        inst.fmu.enterInitializationMode()
        assert _status(lambda: inst.set(shortest_rotation=2.0)) == 3
        assert log.last() == "fmi2SetReal: shortest_rotation = 2 is out of range: must lie in [0, 1]"
        inst.fmu.reset()
        inst.fmu.setupExperiment(startTime=0.0)
        inst.fmu.enterInitializationMode()
        inst.set(Um=9.9)                                                 # alone in range, but >= g
        assert _status(inst.fmu.exitInitializationMode) == 3
        assert log.last().startswith("fmi2ExitInitializationMode: Um = 9.9000000000000004 must be < g = 9.8")
        inst.fmu.reset()

        inst.start()
        assert _status(lambda: inst.set(k1=2.0)) == 3                   # fixed after initialization
        assert "k1 can only be set before fmi2ExitInitializationMode" in log.last()
        inst.fmu.reset()
        inst.start()
        assert _status(lambda: inst.set(T=1.0)) == 3
        assert log.last() == "fmi2SetReal: T is calculated by the FMU and cannot be set"
        inst.fmu.reset()
        inst.start()
        assert _status(lambda: inst.fmu.doStep(0.0, 0.02)) == 3
        assert "communicationStepSize = 0.02 s differs from the sample period Ts = 0.01 s" in log.last()
        inst.fmu.reset()
        inst.start()
        assert _status(lambda: inst.fmu.doStep(0.5, 1 / RATE)) == 3
        assert "currentCommunicationPoint = 0.5 s, expected the FMU's time 0 s" in log.last()
    finally:
        inst.close()


def test_a_sample_outside_the_domain_discards_the_step_with_the_hold_command(fmus):
    """Finite inputs for which the law overflows (a velocity of 1e200 m/s): health 5, the hold
    command T = g/theta0, xc kept, fmi2Discard, fmi2Terminated true; the instance can be reset."""
    from fmpy.fmi2 import fmi2Terminated
    from tpv_sym.scenario import initial_state
    inst = Instance(fmus["controller"]).start()
    try:
        x = initial_state(9)
        x[3] = 1e200
        inst.set_inputs(x, _helix_ref(0.0))
        p = Params()
        assert inst.get("T")[0] == p.g / p.theta0
        assert inst.fmu.getInteger([inst.vr["health"]]) == [5]
        assert _status(lambda: inst.fmu.doStep(0.0, 1 / RATE)) == 2
        assert "health 5 (non_finite) at t = 0 s" in inst.log.last()
        assert inst.fmu.getBooleanStatus(fmi2Terminated) and np.array_equal(inst.get(*XC), p.xc0())
        inst.fmu.reset()
        inst.start()
        inst.set_inputs(initial_state(9), _helix_ref(0.0))
        inst.fmu.doStep(0.0, 1 / RATE)
        assert inst.fmu.getInteger([inst.vr["health"]]) == [0]
    finally:
        inst.close()


def test_instantiate_refuses_a_wrong_guid_or_interface(fmus):
    md = read_model_description(str(fmus["controller"]))
    d = extract(str(fmus["controller"]))
    log = Logged()
    wrong = FMU2Slave(guid="{00000000-0000-4000-8000-000000000000}", unzipDirectory=d,
                      modelIdentifier=md.coSimulation.modelIdentifier, instanceName="w")
    with pytest.raises(Exception, match="Failed to instantiate"):
        wrong.instantiate(callbacks=log.cb)
    assert "does not match this binary's" in log.last()
    as_me = FMU2Model(guid=md.guid, unzipDirectory=d, modelIdentifier=md.coSimulation.modelIdentifier,
                      instanceName="m")
    with pytest.raises(Exception, match="Failed to instantiate"):
        as_me.instantiate(callbacks=log.cb)
    assert "is a co-simulation FMU" in log.last()


# ---------------------------------------------------------------- closed loop (model exchange)

def test_closed_loop_fmu_equals_simulate(fmus):
    from tpv_sym.sim.run import simulate
    res = fmpy.simulate_fmu(str(fmus["closed_loop"]), stop_time=10.0, relative_tolerance=1e-8, output_interval=0.01,
                            solver="CVode", output=X + XC + ["T", "Gx", "Gy", "Gz"])
    r = simulate(Params(), t_final=10.0, dt=0.01)
    assert res.shape[0] == r.x.shape[0] and np.allclose(res["time"], r.t, rtol=0, atol=1e-9)
    p = np.c_[res["px"], res["py"], res["pz"]]
    assert np.abs(p - r.x[:, :3]).max() < 5e-6                                    # measured 4.7e-7 m
    assert np.abs(res["T"] - r.T).max() < 5e-6                                    # measured 3.6e-7 N
    assert np.abs(np.c_[res["Gx"], res["Gy"], res["Gz"]] - r.Gamma).max() < 1e-4
    assert np.abs(np.c_[[res[n] for n in XC]].T - r.xc).max() < 1e-5


def test_closed_loop_start_values_are_settable_and_checked(fmus):
    from tpv_sym.sim.run import simulate
    x0 = [1.0, -2.0, 0.5, 0, 0, 0, 0, 0, 0, 1, 0, 0, 0]
    start = dict(zip(X, x0))
    res = fmpy.simulate_fmu(str(fmus["closed_loop"]), stop_time=1.0, relative_tolerance=1e-8, output_interval=0.01,
                            start_values=start, output=["px", "py", "pz"])
    r = simulate(Params(), x0=x0, t_final=1.0, dt=0.01)
    assert np.abs(np.c_[res["px"], res["py"], res["pz"]] - r.x[:, :3]).max() < 1e-6

    inst = Instance(fmus["closed_loop"], cls=FMU2Model)
    try:
        inst.fmu.setupExperiment(startTime=0.0)
        assert _status(lambda: inst.set(px=np.nan)) == 3
        assert inst.log.last() == "fmi2SetReal: px = nan is not finite"
        inst.fmu.reset()
        inst.fmu.setupExperiment(startTime=0.0)
        inst.fmu.enterInitializationMode()
        inst.set(kappa1=-1.0)
        assert _status(inst.fmu.exitInitializationMode) == 3
        assert "kappa1(0) = -1 and kappa2(0) = 2 must be > 0" in inst.log.last()
        inst.fmu.reset()
        inst.fmu.setupExperiment(startTime=0.0)
        inst.fmu.enterInitializationMode()
        inst.set(m=1.0)                                   # 1/m = 1 outside theta0 +- proj_B = [6, 14]
        assert _status(inst.fmu.exitInitializationMode) == 3
        assert "must contain the plant's 1/m = 1 1/kg" in inst.log.last()
        inst.fmu.reset()
        inst.fmu.setupExperiment(startTime=0.0)
        inst.fmu.enterInitializationMode()
        inst.set(qx=0.0, qy=0.0, qz=0.0, qw=0.5)
        assert _status(inst.fmu.exitInitializationMode) == 3
        assert inst.log.last().endswith("must be unit, ||q|| = 0.5")
    finally:
        inst.close()


# ---------------------------------------------------------------- command line

def test_cli_writes_each_fmu_and_refuses_bad_options(tmp_path, capsys):
    from tpv_sym.cli.app import main
    (tmp_path / "p.toml").write_text("kq = 7.5\n")
    assert main(["fmu", "--kind", "controller", "--out", str(tmp_path / "c.fmu"), "--sample-rate", "250",
                 "--preset", "fast_paper_law", "--params", str(tmp_path / "p.toml")]) == 0
    md = read_model_description(str(tmp_path / "c.fmu"))
    by = {v.name: float(v.start) for v in md.modelVariables if v.start is not None}
    preset = Params.preset("fast_paper_law")
    assert md.defaultExperiment.stepSize == "0.004" and by["Ts"] == 0.004
    assert (by["k1"], by["c1"], by["kq"]) == (preset.k1, preset.c1, 7.5)
    assert main(["fmu", "--kind", "closed-loop", "--out", str(tmp_path / "cl.fmu"), "--seed", "3"]) == 0
    assert validate_fmu(str(tmp_path / "cl.fmu")) == []
    capsys.readouterr()
    assert main(["fmu", "--kind", "controller", "--out", str(tmp_path / "no" / "c.fmu")]) == 2
    assert "out: folder" in capsys.readouterr().err
    assert main(["fmu", "--kind", "controller", "--out", str(tmp_path / "x.fmu"), "--seed", "3"]) == 2
    assert main(["fmu", "--kind", "closed-loop", "--out", str(tmp_path / "x.fmu"), "--sample-rate", "50"]) == 2
    assert main(["fmu", "--kind", "closed-loop", "--out", str(tmp_path / "x.fmu"), "--recovery"]) == 2
    assert main(["fmu", "--kind", "controller", "--out", str(tmp_path / "r.fmu"), "--recovery"]) == 0
    md = read_model_description(str(tmp_path / "r.fmu"))
    assert [float(v.start) for v in md.modelVariables if v.name == "recovery"] == [1.0]
    assert main(["fmu", "--kind", "controller", "--out", str(tmp_path / "x.fmu"), "--sample-rate", "0"]) == 2
    assert "sample_rate: must be a finite number > 0" in capsys.readouterr().err


def test_recovery_fmu_flies_the_supervised_step_as_the_controller(fmus):
    """The controller FMU with recovery = 1 (tpv_supervised_step), stepped by FMPy in closed loop with
    the plant, against Controller(recovery=True) fed the same x: the same health and mode at every
    sample and the same command to 1e-12, through a saturated start (6 m/s), a quaternion input that
    is not unit (|q| = 0.9: health 6, hold) and a velocity of 1e200 m/s (non_finite, hold) - each
    step fmi2OK, where recovery = 0 discards - and the law again afterwards (mode 0 at the end)."""
    from tpv_sym import Controller
    from tpv_sym.model.closed_loop import plant_function
    from tpv_sym.model.supervisor import MODES
    p = Params()
    ctl = Controller(p, backend="c", sample_rate=RATE, recovery=True)
    inst = Instance(fmus["controller_recovery"]).start()
    plant, pp, h = plant_function(), p.plant_vector(), 1 / RATE
    x = np.zeros(13)
    x[9], x[3] = 1.0, 6.0
    ref = np.zeros(15)
    seen = set()
    try:
        assert float(inst.get("recovery")[0]) == 1.0
        for k in range(400):
            xin = x.copy()
            if 150 <= k < 153:
                xin[6:10] *= 0.9
            if 200 <= k < 203:
                xin[3] = 1e200
            T, G = ctl.step(k * h, xin, ref)
            inst.set_inputs(xin, ref)
            Tf, Gx, Gy, Gz = inst.get("T", "Gx", "Gy", "Gz")
            health, mode = inst.fmu.getInteger([inst.vr["health"], inst.vr["mode"]])
            assert (health, MODES[mode]) == (ctl.health.code, ctl.mode), k
            assert abs(Tf - T) <= 1e-12 * abs(T) and np.allclose([Gx, Gy, Gz], G, rtol=1e-12, atol=1e-15), k
            if 150 <= k < 153:
                assert (health, MODES[mode]) == (6, "hold"), k
            inst.fmu.doStep(k * h, h)                    # raises on a status above fmi2Warning
            assert np.allclose(inst.get(*XC), ctl.xc, rtol=1e-12, atol=1e-15), k
            seen.add(ctl.mode)
            for _ in range(4):
                x = x + h / 4 * np.asarray(plant(x, T, G, np.zeros(6), pp)).ravel()
                x[6:10] /= np.linalg.norm(x[6:10])
        assert seen == set(MODES) and ctl.mode == "law"
    finally:
        inst.close()


@pytest.mark.parametrize("kind", ["controller", "closed_loop"])
def test_theta_clip_between_0_and_1_is_refused(fmus, kind):
    """theta_clip = 0.5 is inside the declared range [0, 1] that fmi2SetReal checks, and the sampled
    step tests theta_clip > 0, so it flew the variant silently; now exitInitializationMode returns
    fmi2Error with a logger line, as Params.validate refuses it (0 and 1 still initialise)."""
    inst = Instance(fmus[kind], cls=FMU2Slave if kind == "controller" else FMU2Model)
    try:
        inst.fmu.setupExperiment(startTime=0.0)
        inst.fmu.enterInitializationMode()
        inst.set(theta_clip=0.5)
        assert _status(inst.fmu.exitInitializationMode) == 3
        assert "theta_clip = 0.5 must be 0 (the paper's law) or 1" in inst.log.last()
        for ok in (0.0, 1.0):
            inst.fmu.reset()
            inst.fmu.setupExperiment(startTime=0.0)
            inst.fmu.enterInitializationMode()
            inst.set(theta_clip=ok)
            inst.fmu.exitInitializationMode()
    finally:
        inst.close()


@pytest.mark.parametrize("kind", ["controller", "closed_loop"])
@pytest.mark.parametrize("est", ["mu1_hat", "vartheta1_hat", "vartheta2_hat"])
def test_an_estimate_starting_above_its_bound_is_refused(fmus, kind, est):
    """mu1_hat(0) = 1 with mu1_hat_bound = 0.5 (and vartheta1_hat, vartheta2_hat alike) initialised
    and flew, though Params.validate refuses it (the projection keeps the estimate in [0, bound]
    from a start inside); now exitInitializationMode returns fmi2Error with a logger line; a
    bound of 0 (the projection off) still accepts any start."""
    start = f"{est}0" if kind == "controller" else est
    inst = Instance(fmus[kind], cls=FMU2Slave if kind == "controller" else FMU2Model)
    try:
        inst.fmu.setupExperiment(startTime=0.0)
        inst.fmu.enterInitializationMode()
        inst.set(**{f"{est}_bound": 0.5, start: 1.0})
        assert _status(inst.fmu.exitInitializationMode) == 3
        assert f"{est}(0) = 1 must be <= {est}_bound = 0.5" in inst.log.last()
        inst.fmu.reset()
        inst.fmu.setupExperiment(startTime=0.0)
        inst.fmu.enterInitializationMode()
        inst.set(**{f"{est}_bound": 0.0, start: 1.0})
        inst.fmu.exitInitializationMode()
    finally:
        inst.close()


def test_recovery_parameter_is_checked(fmus):
    inst = Instance(fmus["controller"])
    try:
        inst.fmu.setupExperiment(startTime=0.0)
        inst.fmu.enterInitializationMode()
        inst.set(recovery=0.5)
        assert _status(inst.fmu.exitInitializationMode) == 3
        assert "recovery = 0.5 must be 0 (the paper's sampled law) or 1" in inst.log.last()
        inst.fmu.reset()
        inst.fmu.setupExperiment(startTime=0.0)
        inst.fmu.enterInitializationMode()
        assert _status(lambda: inst.set(recovery=2.0)) == 3
        inst.fmu.reset()
        inst.start(recovery=1.0)                         # the plain FMU switched to the supervisor
        x = np.zeros(13)
        x[9], x[3] = 1.0, 1e200
        inst.set_inputs(x, np.zeros(15))
        inst.fmu.doStep(0.0, 1 / RATE)                   # fmi2OK: the supervisor's hold, not a discard
        assert inst.fmu.getInteger([inst.vr["health"], inst.vr["mode"]]) == [5, 2]
    finally:
        inst.close()
