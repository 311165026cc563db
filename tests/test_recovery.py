"""Controller(recovery=True): the supervisor's modes (tpv_sym/flight/supervisor.py) on forced faults and
in closed loop with the tpv_sym plant (no simulator needed)."""
import numpy as np
import pytest

from tpv_sym import Controller, ParameterError, Params
from tpv_sym.flight.supervisor import SAT_MARGIN, hold_command
from tpv_sym.layout import XC
from tpv_sym.model.closed_loop import plant_function
from tpv_sym.model.reference import helix
from tpv_sym.sim.run import initial_state

pytestmark = pytest.mark.filterwarnings("ignore::RuntimeWarning")
BACKENDS = ["casadi", "c"]


def _vehicle(rate=500.0):
    """A 0.5 kg quadrotor (RotorPy's Hummingbird numbers), thrust 2.5 times its weight."""
    return Params.for_vehicle(0.5, 0.2, (3.65e-3, 3.68e-3, 7.03e-3), 2.5 * 0.5 * 9.81, rate)


def _fly(ctl, p, x, ref, seconds):
    """Euler-integrated tpv_sym plant (1a)-(1b) of the true mass p.m under ctl at ctl.Ts; returns the
    states, the modes and the health codes."""
    f, pp, h = plant_function(), p.plant_vector(), ctl.Ts
    xs, modes, codes = [], [], []
    for k in range(int(seconds / h)):
        T, G = ctl.step(k * h, x, ref)
        for _ in range(4):                                     # 4 substeps per sample
            x = x + h / 4 * np.asarray(f(x, T, G, np.zeros(6), pp)).ravel()
            x[6:10] /= np.linalg.norm(x[6:10])
        xs.append(x.copy())
        modes.append(ctl.mode)
        codes.append(ctl.health.code)
    return np.array(xs), modes, codes


@pytest.mark.parametrize("backend", BACKENDS)
def test_saturation_from_a_fast_start_recovers(backend):
    """At 4 m/s towards +x over a hover reference, F reaches its box: without recovery the first
    saturated step stops the law for good (hold, xc frozen); with it the law flies its own command
    with u clamped (anti-windup), comes back and brings the vehicle to the reference."""
    p = _vehicle()
    x0 = np.zeros(13)
    x0[9], x0[3] = 1.0, 4.0
    ref = np.zeros(15)
    plain = Controller(p, backend=backend, sample_rate=500.0)
    xs, _, codes = _fly(plain, p, x0.copy(), ref, 4.0)
    assert plain.first_fault[1].reason == "F_saturation" and codes[-1] != 0     # never comes back
    ctl = Controller(p, backend=backend, sample_rate=500.0, recovery=True)
    xs, modes, codes = _fly(ctl, p, x0.copy(), ref, 4.0)
    assert "saturated" in modes and modes[-1] == "law" and ctl.health.ok
    n_sat = ctl.mode_steps["saturated"]
    assert 0 < n_sat < len(modes) / 2 and ctl.mode_steps["law"] + n_sat + ctl.mode_steps["hold"] == len(modes)
    assert np.max(np.abs(ctl.xc[XC.slice("u")])) <= p.Um * np.arctanh(1 - SAT_MARGIN) + 1e-12
    assert np.linalg.norm(xs[-1, :3]) < 0.05 and np.linalg.norm(xs[-1, 3:6]) < 0.05
    assert np.all(np.isfinite(xs))


@pytest.mark.parametrize("backend", BACKENDS)
def test_saturated_step_flies_the_law_and_freezes_the_estimates(backend):
    """The forced F_saturation case of test_controller: u deep in the tanh, w pushing F3 outward."""
    p = Params()
    x, r = initial_state(9), np.asarray(helix().function(0.0)).ravel()
    x[5] = r[5] + 5.0
    xc = p.xc0()
    xc[XC.slice("u")] = [0.0, 0.0, -10 * p.Um]
    ctl = Controller(p, backend=backend, recovery=True)
    ctl.reset(xc)
    T, G = ctl.step(0.0, x, r)
    tel = ctl.telemetry
    assert ctl.health.reason == "F_saturation" and ctl.mode == "saturated" and tel["mode"] == "saturated"
    assert T == tel["thrust_law"] and np.array_equal(G, tel["torque_law"])          # the law's own command
    assert ctl.xc[XC.slice("u")][2] == pytest.approx(-p.Um * np.arctanh(1 - SAT_MARGIN))
    frozen = [XC.index(n) for n in ("kappa1", "kappa2", "mu1_hat", "theta_bar_hat")]
    assert np.array_equal(ctl.xc[frozen], xc[frozen])


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("field, value", [("kappa1", 0.0), ("kappa2", -1e-3), ("theta_bar_hat", None)])
def test_singular_estimate_is_reinitialised_and_the_law_resumes(backend, field, value):
    p = Params()
    x, r = initial_state(9), np.asarray(helix().function(0.0)).ravel()
    xc = p.xc0()
    xc[XC.index(field)] = -p.theta0 if value is None else value
    ctl = Controller(p, backend=backend, recovery=True)
    ctl.reset(xc)
    ctl.step(0.0, x, r)
    assert not ctl.health.ok and ctl.mode == "hold"
    assert ctl.xc[XC.index(field)] == p.xc0()[XC.index(field)]
    ctl.step(0.001, x, r)
    assert ctl.health.ok and ctl.mode == "law" and ctl.mode_steps == {"law": 1, "saturated": 0, "hold": 1}


@pytest.mark.parametrize("backend", BACKENDS)
def test_non_finite_input_holds_then_resumes(backend):
    p = Params()
    x, r = initial_state(9), np.asarray(helix().function(0.0)).ravel()
    ctl = Controller(p, backend=backend, recovery=True)
    bad = x.copy()
    bad[0] = np.nan
    T, G = ctl.step(0.0, bad, r)
    assert ctl.mode == "hold" and np.isfinite(T) and np.all(np.isfinite(G)) and np.all(np.isfinite(ctl.xc))
    ctl.step(0.001, x, r)
    assert ctl.mode == "law" and ctl.health.ok and ctl.first_fault[1].reason == "non_finite"
    ctl.reset()
    assert ctl.mode == "law" and ctl.mode_steps["hold"] == 0


def test_hold_command_levels_and_slows_a_tilted_moving_vehicle():
    """The hold alone, from 0.5 rad of roll at 1.1 m/s: level (tilt < 1 deg) and slow (< 2 cm/s)
    within 8 s, on Section 5's body and on a 0.5 kg vehicle."""
    f = plant_function()
    for p in (Params(), _vehicle()):
        pp, h = p.plant_vector(), 1e-3
        x = np.zeros(13)
        x[6:10] = [np.sin(0.25), 0, 0, np.cos(0.25)]
        x[3:6] = [1.0, 0.5, 0.0]
        for _ in range(8000):
            T, G = hold_command(x, p, 1 / p.m)
            x = x + h * np.asarray(f(x, T, G, np.zeros(6), pp)).ravel()
            x[6:10] /= np.linalg.norm(x[6:10])
        tilt = 2 * np.arcsin(np.linalg.norm(x[6:8]))
        assert tilt < np.radians(1) and np.linalg.norm(x[3:6]) < 0.02, (p.m, tilt, x[3:6])


def test_recovery_must_be_a_bool():
    with pytest.raises(ParameterError, match="recovery"):
        Controller(Params(), recovery="yes")


def test_um_cap_widens_the_envelope_where_the_thrust_allows():
    J, Tmax = (3.65e-3, 3.68e-3, 7.03e-3), 5 * 0.5 * 9.81               # thrust 5 times the weight
    low, high = Params.for_vehicle(0.5, 0.2, J, Tmax, 500.0), Params.for_vehicle(0.5, 0.2, J, Tmax, 500.0, um_cap=0.9)
    assert low.Um == pytest.approx(0.5 * 9.81) and high.Um > low.Um
    assert high.derivation["max_reference_acceleration"][0] > low.derivation["max_reference_acceleration"][0]
    with pytest.raises(ParameterError, match="um_cap"):
        Params.for_vehicle(0.5, 0.2, (3.65e-3, 3.68e-3, 7.03e-3), 12.0, 500.0, um_cap=1.0)
