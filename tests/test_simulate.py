"""The Section 5 run, explicit initial states and failures."""
import numpy as np

from tpv_sym.params import Params
from tpv_sym.sim.run import initial_state, simulate


def test_section5_default_run_converges(section5_run):
    r = section5_run
    s = r.summary()
    assert r.status == "converged" and r.t[-1] == 100.0
    assert s["t_conv"] is not None and s["t_conv"] < 25.0          # paper: "about 16 s"
    assert np.all(r.p_tilde_norm[r.t >= s["t_conv"]] < 0.05)
    assert s["final_p_tilde_norm"] < 5e-3
    assert s["min_kappa1"] > 0 and s["min_kappa2"] > 0               # Fig. 4
    th = r.signals["theta_hat"]
    assert th.min() >= 10 - 4.1 and th.max() <= 10 + 4.1            # Lemma 1 p1, theta0 +- (B + eps)
    assert np.all(np.abs(r.F) < r.params.Um)                        # (9)
    assert np.allclose(np.linalg.norm(r.x[:, 6:10], axis=1), 1, atol=1e-6)
    assert r.attitude_error_norm[r.t >= 50].max() < 5e-3


def test_explicit_initial_state_reproduces_seeded_run():
    a = simulate(seed=3, t_final=0.2)
    b = simulate(x0=initial_state(3), t_final=0.2)
    assert np.array_equal(a.x, b.x) and b.seed is None


def test_initial_state_distribution():
    x = np.array([initial_state(s) for s in range(200)])
    assert np.all(np.abs(x[:, 0:3]) <= 10) and np.all(np.abs(x[:, 3:6]) <= 2)
    assert np.allclose(np.linalg.norm(x[:, 6:10], axis=1), 1)
    assert np.allclose(x[:, 10:13], [0.1, 0.2, 0.03])
    assert np.abs(x[:, 6:10].mean(axis=0)).max() < 0.1       # no preferred attitude


def test_failure_returns_partial_trajectory_with_reason():
    """Seed 0 of the Section 5 distribution: F saturates and u escapes within a second."""
    r = simulate(seed=0, t_final=5.0)
    assert r.status == "failed" and not r.success
    assert r.reason_code == "F_saturation" and "saturation" in r.reason
    assert 0 < r.t[-1] < 1.0 and r.x.shape[0] == r.t.size == r.F.shape[0]
    assert np.all(np.isfinite(r.x)) and np.abs(r.F).max() > 0.95 * r.params.Um   # close to the box, moving out


def test_not_converged_status():
    r = simulate(t_final=2.0)
    assert r.status == "not_converged" and r.t_conv is None


def test_kappa_reaching_zero_stops_the_run():
    """kappa1' <= 0 (17): with a tiny kappa1(0) and a large lambda1 it crosses 0 at once."""
    r = simulate(Params(kappa1_0=1e-3, lambda1=50.0), t_final=5.0)
    assert r.status == "failed" and r.reason_code == "kappa1_zero"
    assert np.all(r.xc[:, 3] > 0) and r.t[-1] < 1.0
