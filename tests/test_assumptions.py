"""validate(): the projection interval contains the plant's 1/m; Assumption 2 against a given
reference and disturbance, with sup||b||, sup||v_d'|| from assumption2_bounds at a fixed cost."""
import doctest

import casadi as ca
import numpy as np
import pytest

import tpv_sym.params.assumptions as assumptions
import tpv_sym.model.reference as reference_mod
from tpv_sym import Disturbance, ParameterError, Params, Reference, assumption2_bounds, helix
from tpv_sym.model.disturbances import section5


def test_docstring_examples_hold():
    for mod in (assumptions, reference_mod):
        assert doctest.testmod(mod).failed == 0, mod.__name__


@pytest.mark.parametrize("m", [1 / 14, 0.1, 1 / 6])          # 1/m = 14, 10, 6: the edges of 10 +- 4
def test_mass_inside_the_projection_interval(m):
    Params(m=m).validate()


@pytest.mark.parametrize("m", [0.05, 0.2, 1 / 14.01])
def test_mass_outside_the_projection_interval(m):
    with pytest.raises(ParameterError) as e:
        Params(m=m).validate()
    assert e.value.parameter == "proj_B" and "does not contain the plant's 1/m" in str(e.value)
    assert "\n" not in str(e.value)
    # a wider interval around the right centre accepts it
    Params(m=m, theta0=1 / m, proj_B=min(4.0, 0.9 / m - 0.2)).validate()


def test_known_plant_mass_checked_as_well():
    Params().validate(plant_mass=0.12)                         # 1/m = 8.33 in [6, 14]
    with pytest.raises(ParameterError, match="plant_mass = 0.5 kg"):
        Params().validate(plant_mass=0.5)
    with pytest.raises(ParameterError) as e:
        Params().validate(plant_mass=-1.0)
    assert e.value.parameter == "plant_mass"


def test_section5_bounds_and_um1_interval():
    b = assumption2_bounds()
    assert b.sup_a_d == pytest.approx(2 / np.pi ** 2, rel=1e-6)      # ||v_d'|| = 2/pi^2 on the helix
    t = np.linspace(0, 1000, 100_001)
    bv = np.c_[0.2 * np.sin(0.2 * t), 0.1 * np.cos(0.1 * t), 0.15 * np.cos(0.01 * t)]
    assert b.sup_b == pytest.approx(np.linalg.norm(bv, axis=1).max(), rel=1e-12)
    assert 0.25 < b.sup_b < 0.269                                    # below the componentwise bound
    lo, hi = b.um1_interval(9.5)
    assert lo == b.sup_b and hi == pytest.approx(9.5 - 2 / np.pi ** 2)
    assert assumption2_bounds(dist_scale=2.0).sup_b == 2 * b.sup_b


def test_assumption2_against_a_given_reference_and_disturbance():
    fast = Reference.from_callable(lambda t: ca.vertcat(5 * ca.cos(1.5 * t), 5 * ca.sin(1.5 * t), 0 * t))
    assert assumption2_bounds(fast).sup_a_d == pytest.approx(5 * 1.5 ** 2, rel=1e-9)   # 11.25 > Um
    with pytest.raises(ParameterError) as e:
        Params().validate(reference=fast)
    assert e.value.parameter == "um1" and "sup||v_d'(t)||" in str(e.value)
    strong = Disturbance.from_callable(lambda t: [2 * ca.sin(t), 0, 0], lambda t: [0, 0, 0 * t])
    with pytest.raises(ParameterError, match=r"sup\|\|b\(t\)\|\| = 2"):
        Params().validate(disturbance=strong)
    Params().validate(reference=helix(), disturbance=section5())    # Section 5 satisfies it
    Params(um1=3.0).validate(disturbance=strong)                      # um1 > 2: fine


def test_assumption2_cost_does_not_grow_with_the_horizon(monkeypatch):
    """The grids have at most 2 x 100 001 points whatever the horizon (counted, not timed)."""
    counts = []
    orig = Reference.evaluate

    def counting(self, times):
        counts.append(np.size(times))
        return orig(self, times)

    monkeypatch.setattr(Reference, "evaluate", counting)
    for horizon in (10.0, 1e3, 1e8):
        ref = Reference.from_callable(lambda t: ca.vertcat(ca.sin(t), 0 * t, 0 * t))   # fresh: no memo
        counts.clear()
        b = assumption2_bounds(ref, horizon=horizon)
        assert sum(counts) <= 2 * 100_001, (horizon, counts)
        assert b.horizon == max(horizon, 1000.0) and b.sup_a_d == pytest.approx(1.0, abs=1e-4)
    # a peak late in a long horizon is still seen by the coarse grid when it is wide enough
    late = Reference.from_callable(lambda t: ca.vertcat(ca.exp(-((t - 5e4) / 50) ** 2) * 1e4, 0 * t, 0 * t))
    assert assumption2_bounds(late, horizon=1e5).sup_a_d > 1.0
    assert assumption2_bounds(late, horizon=1e3).sup_a_d < 1e-6


def test_simulate_uses_the_same_check():
    fast = Reference.from_callable(lambda t: ca.vertcat(5 * ca.cos(1.5 * t), 5 * ca.sin(1.5 * t), 0 * t))
    from tpv_sym import simulate
    with pytest.raises(ParameterError) as e:
        simulate(reference=fast, t_final=1.0)
    assert e.value.parameter == "um1"
    with pytest.raises(ParameterError) as e:
        simulate(Params(m=0.05), t_final=1.0)
    assert e.value.parameter == "proj_B"
