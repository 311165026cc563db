"""Translational laws (9)-(38) and the projection (6)-(8)."""
import casadi as ca
import numpy as np

from tpv_sym.model import translational as tr
from tpv_sym.layout import PAR
from tpv_sym.params import Params
from tpv_sym.model.projection import proj

P = PAR.split(ca.DM(Params().controller_vector()))


def test_F_dot_equals_w():
    """(9)-(11): dF/du u' = w, so the integrator realises F' = w exactly."""
    u, w = ca.SX.sym("u", 3), ca.SX.sym("w", 3)
    Pu = {k: float(v) for k, v in P.items()}
    F_dot = ca.jtimes(tr.f_sat(u, Pu), u, tr.u_dot(u, w, Pu))
    f = ca.Function("f", [u, w], [F_dot - w])
    rng = np.random.default_rng(0)
    for _ in range(100):
        assert np.abs(np.array(f(rng.normal(scale=15, size=3), rng.normal(size=3)))).max() < 1e-11


def test_F_bounded_by_Um():
    u = ca.DM([1e3, -1e3, 0.0])
    F = np.array(tr.f_sat(u, {"Um": 9.5})).ravel()
    assert np.all(np.abs(F) <= 9.5)


def test_kappa_laws_decrease_and_match_printed_form():
    s1 = ca.DM([0.3, -0.2, 0.1])
    k1 = 0.7
    th = np.tanh(np.array(s1).ravel())
    expect = -0.1 * 1.0 * np.linalg.norm(th) * 0.01 / np.sqrt(th @ th + (k1 * 0.01) ** 2)   # (17)
    assert abs(float(tr.kappa1_dot(s1, k1, P)) - expect) < 1e-15
    assert float(tr.kappa2_dot(s1, 2.0, 5.0, P)) < 0


def test_projection_keeps_estimate_bounded():
    """Lemma 1 p1: integrating (6) with a persistent outward update keeps |theta| <= B + eps."""
    th = ca.SX.sym("th")
    B, eps = 4.0, 0.1
    for ups in (50.0, -50.0):
        I = ca.integrator("I", "cvodes", {"x": th, "ode": 2.0 * proj(ups, th, B, eps, 1.0, 1.0)},
                          0, np.linspace(0.1, 20, 50), {"abstol": 1e-10, "reltol": 1e-10})
        traj = np.array(I(x0=0.0)["xf"]).ravel()
        assert np.abs(traj).max() <= B + eps
        assert np.abs(traj).max() > B          # it did reach the boundary layer


def test_projection_is_identity_inside_bound():
    assert float(proj(3.0, 3.9, 4.0, 0.1, 1.0, 1.0)) == 3.0
