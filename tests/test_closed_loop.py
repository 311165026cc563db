"""The named Functions: signatures, and the closed loop = plant o controller."""
import numpy as np

from tpv_sym.layout import NPAR, NXC
from tpv_sym.model import disturbances, reference
from tpv_sym.model.closed_loop import closed_loop_function, controller_function, omega_d_dot_function, plant_function
from tpv_sym.params import Params
from tpv_sym.sim.run import initial_state, simulate


def test_signatures():
    c = controller_function()
    assert c.name_in() == ["x", "xc", "ref", "par"] and c.name_out() == ["thrust", "torque", "xc_dot"]
    assert [c.size1_in(i) for i in range(4)] == [13, NXC, 15, NPAR]
    p = plant_function()
    assert p.name_in() == ["x", "thrust", "torque", "dist", "plant_par"] and p.name_out() == ["x_dot"]
    assert c.has_free() is False and p.has_free() is False


def test_closed_loop_composes_controller_and_plant():
    P = Params()
    ref, dist = reference.helix(), disturbances.section5()
    cl = closed_loop_function(ref, dist)
    for seed in range(5):
        t = 0.37 * seed
        x, xc = initial_state(seed), P.xc0()
        T, G, xc_dot = controller_function()(x, xc, ref.function(t), P.controller_vector())
        x_dot = plant_function()(x, T, G, dist.function(t), P.plant_vector())
        z_dot = np.array(cl(t, np.r_[x, xc], P.controller_vector(), P.plant_vector())).ravel()
        assert np.allclose(z_dot, np.r_[np.array(x_dot).ravel(), np.array(xc_dot).ravel()], rtol=1e-15)


def test_omega_d_dot_matches_finite_difference():
    """The exact omega_d' along the closed loop (67) = central difference of recorded omega_d.

    A fine output step (1 ms) and tight tolerances, so that the difference quotient is
    accurate to ~1e-4 relative while omega_d' varies by three orders of magnitude."""
    h = 1e-3
    r = simulate(Params(), t_final=8.0, dt=h, rtol=1e-11, atol=1e-11)
    f = omega_d_dot_function(reference.helix(), disturbances.section5())
    P = r.params
    for tk in (0.5, 1.0, 2.0, 3.0, 5.0, 7.0):
        k = int(round(tk / h))
        wdd = np.array(f(r.t[k], np.r_[r.x[k], r.xc[k]], P.controller_vector(), P.plant_vector())).ravel()
        fd = (r.omega_d[k + 1] - r.omega_d[k - 1]) / (2 * h)
        assert np.abs(wdd - fd).max() < 1e-3 * np.abs(wdd).max()
