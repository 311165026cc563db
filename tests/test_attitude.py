"""Attitude law (41)-(47), with the exact sign term (nu_eps = 0) and its smoothing."""
import casadi as ca
import numpy as np

from tpv_sym.model.attitude import attitude_law, unit_direction
from tpv_sym.layout import PAR
from tpv_sym.params import Params

from conftest import random_unit_quaternions


def law(Q, w, Qd, wd, nu_eps):
    P = PAR.split(ca.DM(Params(nu_eps=nu_eps).controller_vector()))
    return attitude_law(ca.DM(Q), ca.DM(w), ca.DM(Qd), ca.DM(wd), 0.1, 0.2, P)


def test_nu_is_exact_sign_term_for_nu_eps_zero():
    rng = np.random.default_rng(0)
    for Q, Qd in zip(random_unit_quaternions(rng, 50), random_unit_quaternions(rng, 50)):
        e = law(Q, rng.normal(size=3), Qd, rng.normal(size=3), 0.0)
        Om, wt = np.array(e["Omega"]).ravel(), np.array(e["omega_tilde"]).ravel()
        nu = Om / np.linalg.norm(Om) * (0.1 + 0.2 * np.linalg.norm(wt))           # (45)
        assert np.allclose(np.array(e["nu"]).ravel(), nu, rtol=1e-14, atol=1e-15)
        G = -1.0 * Om - 5.0 * np.array(e["Q_tilde"]).ravel()[:3] - nu               # (44)
        assert np.allclose(np.array(e["Gamma"]).ravel(), G, atol=1e-14)


def test_nu_zero_at_Omega_zero_and_finite():
    Q = np.array([0.1, -0.2, 0.3, 0.9]); Q /= np.linalg.norm(Q)
    for eps in (0.0, 1e-3):
        e = law(Q, [0.3, -0.1, 0.2], Q, [0.3, -0.1, 0.2], eps)   # Q = Q_d, omega = omega_d: Omega = 0
        assert np.all(np.array(e["Omega"]) == 0)
        assert np.all(np.array(e["nu"]) == 0) and np.all(np.isfinite(np.array(e["Gamma"])))
        assert np.all(np.array(e["Gamma"]) == 0)


def test_smoothing_converges_to_exact_law():
    Om = ca.DM([0.3, -0.4, 0.0])
    exact = np.array(unit_direction(Om, 0.0)).ravel()
    assert np.allclose(exact, [0.6, -0.8, 0])
    for eps in (1e-2, 1e-4, 1e-6):
        d = np.array(unit_direction(Om, eps)).ravel()
        assert np.linalg.norm(d - exact) <= eps**2 / 0.5**2   # 1 - 1/sqrt(1 + (eps/|Omega|)^2)


def test_attitude_errors_zero_when_aligned():
    Q = random_unit_quaternions(np.random.default_rng(1), 1)[0]
    e = law(Q, [0.1, 0.2, 0.3], Q, [0.1, 0.2, 0.3], 1e-3)
    assert np.allclose(np.array(e["Q_tilde"]).ravel(), [0, 0, 0, 1], atol=1e-15)
    assert np.allclose(np.array(e["omega_tilde"]).ravel(), 0, atol=1e-15)


def test_shortest_rotation_variant_is_sign_invariant_and_off_by_default():
    rng = np.random.default_rng(4)
    assert Params().shortest_rotation == 0
    for Q, Qd in zip(random_unit_quaternions(rng, 30), random_unit_quaternions(rng, 30)):
        w, wd = rng.normal(size=3), rng.normal(size=3)
        P1 = PAR.split(ca.DM(Params(nu_eps=0.0, shortest_rotation=1).controller_vector()))
        a = attitude_law(ca.DM(Q), ca.DM(w), ca.DM(Qd), ca.DM(wd), 0.1, 0.2, P1)
        b = attitude_law(ca.DM(-Q), ca.DM(w), ca.DM(Qd), ca.DM(wd), 0.1, 0.2, P1)
        assert np.allclose(np.array(a["Gamma"]), np.array(b["Gamma"]), atol=1e-14)
        assert float(a["Q_tilde"][3]) >= 0
        paper = law(Q, w, Qd, wd, 0.0)                       # the paper's law where eta_tilde >= 0 agrees
        if float(paper["Q_tilde"][3]) >= 0:
            assert np.allclose(np.array(paper["Gamma"]), np.array(a["Gamma"]), atol=1e-14)


def test_shortest_rotation_variant_converges_where_the_paper_law_saturates():
    from tpv_sym import simulate
    paper = simulate(seed=1, t_final=20.0)
    variant = simulate(Params(shortest_rotation=1), seed=1, t_final=20.0)
    assert paper.status == "failed" and paper.reason_code == "F_saturation"
    assert variant.status == "converged" and variant.t_conv < 15.0


def test_yaw_axis_gains_extension_against_numpy():
    """c1_yaw_ratio, c2_yaw_ratio: C1 = c1 diag(1, 1, r1) in (43), C2 = c2 diag(1, 1, r2) in (44);
    ratios 1, 1 are the paper's law bit for bit."""
    rng = np.random.default_rng(3)
    base = Params(nu_eps=0.0)
    ext = base.replace(c1_yaw_ratio=1.5, c2_yaw_ratio=2.0)
    for Q, Qd in zip(random_unit_quaternions(rng, 30), random_unit_quaternions(rng, 30)):
        w, wd = rng.normal(size=3), rng.normal(size=3)
        args = (ca.DM(Q), ca.DM(w), ca.DM(Qd), ca.DM(wd), 0.1, 0.2)
        e0 = attitude_law(*args, PAR.split(ca.DM(base.controller_vector())))
        e1 = attitude_law(*args, PAR.split(ca.DM(ext.controller_vector())))
        qt, wt = np.array(e1["Q_tilde"]).ravel()[:3], np.array(e1["omega_tilde"]).ravel()
        Om = wt + base.c1 * np.array([1, 1, 1.5]) * qt                                   # (43) with C1
        nu = Om / np.linalg.norm(Om) * (0.1 + 0.2 * np.linalg.norm(wt))                  # (45)
        G = -base.c2 * np.array([1, 1, 2.0]) * Om - base.kq * qt - nu                    # (44) with C2
        assert np.allclose(np.array(e1["Omega"]).ravel(), Om, atol=1e-14)
        assert np.allclose(np.array(e1["Gamma"]).ravel(), G, atol=1e-13)
        Om0 = wt + base.c1 * qt                                                          # the paper's (43)
        assert np.array_equal(np.array(e0["Omega"]).ravel(), Om0)                        # bit for bit
        assert not np.allclose(np.array(e0["Gamma"]), np.array(e1["Gamma"]))
