"""Reference derivatives are exact: compared with finite differences of p_d."""
import casadi as ca
import numpy as np
import pytest

from tpv_sym.model.reference import Reference, helix


def fd_check(ref, times, h=1e-4):
    """Each derivative block equals the central difference of the block before it."""
    for t in times:
        r0 = ref.evaluate([t])[0]
        rp, rm = ref.evaluate([t + h])[0], ref.evaluate([t - h])[0]
        for k in range(3):                        # p->v, v->a, a->j
            fd = (rp[3 * k:3 * k + 3] - rm[3 * k:3 * k + 3]) / (2 * h)
            assert np.allclose(fd, r0[3 * k + 3:3 * k + 6], rtol=1e-6, atol=1e-8)
        snap_fd = (np.array(ref.snap(t + h)).ravel() - np.array(ref.snap(t - h)).ravel())  # exists & finite
        assert np.all(np.isfinite(snap_fd))


def test_helix_matches_section5_and_finite_differences():
    ref = helix()
    t = 1.7
    r = ref.evaluate([t])[0]
    assert np.allclose(r[0:3], [2 * np.sin(t / np.pi), 2 * np.cos(t / np.pi), 0.1 * t], atol=1e-15)
    fd_check(ref, np.linspace(0.1, 50, 17))
    # sup ||v_d'|| = 2/pi^2 for the helix (Assumption 2)
    assert abs(ref.sup_acceleration(100) - 2 / np.pi**2) < 1e-12


def test_user_reference_from_expression():
    t = ca.SX.sym("t")
    ref = Reference(ca.vertcat(ca.cos(0.5 * t), t**2 / 10, ca.exp(-t)), t, "user")
    fd_check(ref, [0.3, 2.0, 5.0])
    r = ref.evaluate([2.0])[0]
    assert np.allclose(r[9:12], [0.125 * np.sin(1.0), 0, -np.exp(-2.0)], atol=1e-14)


def test_bad_reference_shape():
    with pytest.raises(ValueError, match="3x1"):
        Reference.from_callable(lambda t: ca.vertcat(t, t))
