"""The prioritized allocation (tpv_sym/model/allocation.py) and its generated C (generated/tpv_allocation.c)."""
import casadi as ca
import numpy as np
import pytest

from tpv_sym.model.allocation import allocation_function, prioritized_allocation

from c_build import compile_shared


def quad_x(arm=0.17, k=0.0244):
    """[T, Mx, My, Mz] = f_to_TM @ forces for an X quadrotor (FLU), and its inverse."""
    a = arm / np.sqrt(2)
    pos = np.array([[a, -a], [-a, -a], [-a, a], [a, a]])          # rotor (x, y)
    spin = np.array([1, -1, 1, -1])                               # +1: reaction moment along +z
    f_to_TM = np.vstack([np.ones(4), pos[:, 1], -pos[:, 0], k * spin])
    return f_to_TM, np.linalg.inv(f_to_TM)


F_MAX = 12.5


def test_feasible_command_is_the_exact_inverse():
    f_to_TM, A = quad_x()
    cmd = np.array([4.9, 0.05, -0.08, 0.02])
    f, reduced = prioritized_allocation(A, cmd[0], cmd[1:], 0.0, F_MAX)
    assert not reduced and np.allclose(f_to_TM @ f, cmd, atol=1e-12) and np.allclose(f, A @ cmd)


def test_yaw_is_given_up_first_then_tilt():
    f_to_TM, A = quad_x()
    T, M = 4.9, np.array([0.3, -0.2, 1.5])                      # a yaw moment far beyond the rotors
    f, reduced = prioritized_allocation(A, T, M, 0.0, F_MAX)
    TM = f_to_TM @ f
    assert reduced and np.all((f >= 0) & (f <= F_MAX))
    assert np.allclose(TM[:3], [T, 0.3, -0.2], atol=1e-12) and 0 < TM[3] < 1.5
    assert np.any(np.isclose(f, 0.0, atol=1e-12) | np.isclose(f, F_MAX))   # the largest yaw that fits
    # a clip of the unconstrained solution changes thrust and tilt instead
    TMc = f_to_TM @ np.clip(A @ np.r_[T, M], 0.0, F_MAX)
    assert not np.allclose(TMc[:3], [T, 0.3, -0.2], atol=1e-3)
    # an impossible tilt: thrust kept, tilt scaled down, no yaw left
    f, reduced = prioritized_allocation(A, T, np.array([40.0, 0.0, 0.5]), 0.0, F_MAX)
    TM = f_to_TM @ f
    assert reduced and np.isclose(TM[0], T) and 0 < TM[1] < 40 and abs(TM[3]) < 1e-12


@pytest.mark.parametrize("T, T_kept", [(-1.0, 0.0), (60.0, 4 * F_MAX)])
def test_thrust_outside_the_rotors_range_is_clipped(T, T_kept):
    f_to_TM, A = quad_x()
    f, reduced = prioritized_allocation(A, T, np.zeros(3), 0.0, F_MAX)
    assert reduced and np.isclose((f_to_TM @ f)[0], T_kept)


def test_generated_c_equals_python(tmp_path):
    lib = compile_shared(tmp_path)
    rng = np.random.default_rng(5)
    n = 500
    _, A = quad_x()
    args = [A, rng.uniform(-5, 60, (n, 1)),
            rng.normal(size=(n, 3)) * rng.choice([0.01, 0.1, 1, 10], (n, 1)), np.zeros((n, 1)),
            np.full((n, 1), F_MAX)]
    f_c, f_py = ca.external("tpv_allocation", str(lib)), allocation_function()
    ins = [args[0]] + [a.T for a in args[1:]]               # TM_to_f repeated for every column
    out_c = f_c.map(n)(*ins)
    out_py = f_py.map(n)(*ins)
    for c, p in zip(out_c, out_py):
        assert np.array_equal(np.array(c), np.array(p))
    assert 0 < np.mean(np.array(out_py[1])) < 1            # both reduced and untouched commands were drawn
