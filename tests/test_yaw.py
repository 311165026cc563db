"""The yaw reference (tpv_sym's extension, extraction.py): off is the paper's law exactly,
on turns Q_d about the thrust axis to the heading psi_d with the exact omega_d."""
import casadi as ca
import numpy as np
import pytest

import tpv_sym.model.closed_loop as cl
from tpv_sym.model import quaternion as quat
from tpv_sym.model.extraction import desired_attitude, desired_attitude_yaw, heading, omega_d, omega_d_yaw, omega_d_yaw_jacobian
from tpv_sym.layout import NPAR, NREF, NX, NXC, REF
from tpv_sym.params import ParameterError, Params
from tpv_sym.model.disturbances import section5
from tpv_sym.model.reference import Reference, helix
from tpv_sym.sim.run import simulate

from conftest import random_unit_quaternions

G, UM = 9.8, 9.5
ZHAT = np.array([0.0, 0.0, 1.0])


def _inputs(rng, n):
    x = np.c_[rng.uniform(-10, 10, (n, 6)), random_unit_quaternions(rng, n), rng.uniform(-3, 3, (n, 3))]
    xc = np.c_[rng.uniform(-3 * UM, 3 * UM, (n, 3)), rng.uniform(0.01, 2, (n, 2)), rng.uniform(0, 50, n),
               rng.uniform(-4.1, 4.1, n), rng.uniform(0, 5, (n, 2)), np.zeros((n, 3))]   # b_hat = 0: the paper's
    ref = rng.uniform(-3, 3, (n, NREF))
    return x, xc, ref


def _papers_controller():
    """The controller with (64), (66) written in directly, as before the extension existed."""
    x, xc, ref, par = (ca.SX.sym("x", NX), ca.SX.sym("xc", NXC), ca.SX.sym("ref", NREF), ca.SX.sym("par", NPAR))
    orig = cl.desired
    cl.desired = lambda F, w, g, *_: (desired_attitude(F, g), omega_d(F, w, g))
    try:
        e = cl.controller_expressions(x, xc, ref, par)
    finally:
        cl.desired = orig
    names = ["T", "Gamma", "xc_dot", "Q_d", "omega_d", "F"]
    return ca.Function("paper", [x, xc, ref, par], [e[k] for k in names]), names


def test_yaw_off_is_the_papers_law_exactly():
    """yaw_tracking = 0: thrust, torque, xc_dot, Q_d, omega_d equal (==) the paper's law, whatever
    (even NaN) the reference holds for psi_d, psi_d', psi_d''."""
    rng = np.random.default_rng(0)
    n = 2000
    x, xc, ref = _inputs(rng, n)
    ref[n // 2:, REF.slice("psi_d").start:] = np.nan
    par = np.tile(Params(nu_eps=0.0).controller_vector(), (n, 1))
    paper, names = _papers_controller()
    sig = cl.signals_function()
    ours_c = cl.controller_function().map(n)(x.T, xc.T, ref.T, par.T)
    ours_s = dict(zip(sig.name_out(), sig.map(n)(x.T, xc.T, ref.T, par.T)))
    theirs = dict(zip(names, paper.map(n)(x.T, xc.T, ref.T, par.T)))
    ours = dict(zip(["T", "Gamma", "xc_dot"], ours_c), Q_d=ours_s["Q_d"], omega_d=ours_s["omega_d"], F=ours_s["F"])
    for k in names:
        a, b = np.array(ours[k]), np.array(theirs[k])
        assert np.all(np.isfinite(a)), k
        assert np.array_equal(a, b), (k, np.max(np.abs(a - b)))
    # on, the same inputs give other attitudes: the comparison above can fail
    par_on = np.tile(Params(nu_eps=0.0, yaw_tracking=1).controller_vector(), (n // 2, 1))
    Q_on = np.array(sig.map(n // 2)(x[:n // 2].T, xc[:n // 2].T, ref[:n // 2].T, par_on.T)[3])
    assert np.max(np.abs(Q_on - np.array(theirs["Q_d"])[:, :n // 2])) > 0.5


def test_heading_equals_psi_d_and_thrust_direction_is_kept():
    rng = np.random.default_rng(1)
    for _ in range(150):
        F = ca.DM(rng.uniform(-UM, UM, 3))
        psi = rng.uniform(-3 * np.pi, 3 * np.pi)
        Q0, Q1 = desired_attitude(F, G), desired_attitude_yaw(F, G, psi)
        assert abs(float(ca.norm_2(Q1)) - 1) < 1e-15
        assert np.allclose(np.array(quat.rotation(Q1)).T @ ZHAT, np.array(quat.rotation(Q0)).T @ ZHAT, atol=1e-15)
        wrapped = np.angle(np.exp(1j * psi))
        assert abs(np.angle(np.exp(1j * (float(heading(Q1)) - wrapped)))) < 1e-12
        assert abs(float(heading(-Q1)) - float(heading(Q1))) < 1e-12 or \
            abs(abs(float(heading(-Q1)) - float(heading(Q1))) - 2 * np.pi) < 1e-12
        assert abs(float(heading(Q0))) < 1e-15     # (64) itself has heading 0 (q_d3 = 0)
    # at zero tilt the heading is the angle from the inertial x axis to the body x axis about +z
    Q = desired_attitude_yaw(ca.DM.zeros(3), G, 0.7)
    b1 = np.array(quat.rotation(Q)).T @ [1, 0, 0]
    assert np.allclose(b1, [np.cos(0.7), np.sin(0.7), 0], atol=1e-15)


def test_omega_d_closed_form_equals_exact_jacobian():
    rng = np.random.default_rng(2)
    for _ in range(300):
        F, Fd = ca.DM(rng.uniform(-UM, UM, 3)), ca.DM(rng.normal(size=3) * 5)
        psi, psid = rng.uniform(-4, 4), rng.normal() * 3
        a = np.array(omega_d_yaw(F, Fd, G, psi, psid)).ravel()
        b = np.array(omega_d_yaw_jacobian(F, Fd, G, psi, psid)).ravel()
        assert np.allclose(a, b, rtol=1e-13, atol=1e-13)


def test_reference_yaw_derivatives_by_ad():
    ref = helix().with_yaw(lambda t: 0.5 * ca.sin(2 * t))
    r = ref.evaluate([0.3])[0]
    assert np.allclose(r[:12], helix().evaluate([0.3])[0][:12], atol=0, rtol=0)
    s = REF.slice("psi_d").start
    assert np.allclose(r[s:s + 3], [0.5 * np.sin(0.6), np.cos(0.6), -2 * np.sin(0.6)], atol=1e-15)
    rd = np.array(ref.ref_dot(0.3)).ravel()
    assert np.allclose(rd[:12], r[3:15][:12] if False else np.r_[r[3:12], np.array(ref.snap(0.3)).ravel()])
    assert np.allclose(rd[12:], [np.cos(0.6), -2 * np.sin(0.6), -4 * np.cos(0.6)], atol=1e-15)
    assert np.all(helix().evaluate([0.0, 5.0])[:, s:] == 0)       # the Section 5 helix: psi_d = 0
    with pytest.raises(ValueError, match="psi_d"):
        Reference.from_callable(lambda t: ca.vertcat(t, 0, 0), psi_d=lambda t: ca.vertcat(t, t))


def test_yaw_tracking_validated():
    with pytest.raises(ParameterError, match="yaw_tracking"):
        Params(yaw_tracking=0.5).validate()


def test_omega_d_matches_finite_difference_with_yaw_on():
    """omega_d recorded along a run with yaw on = 2 E(Q_d)^T dQ_d/dt by central differences, and
    the exact omega_d' of the analysis (closed_loop.omega_d_dot_function, through psi_d'') = the
    central difference of omega_d; psi_d(t) = 0.5 t + 0.4 sin 2t has psi_d'' != 0."""
    h = 1e-3
    ref = helix().with_yaw(lambda t: 0.5 * t + 0.4 * ca.sin(2 * t))
    r = simulate(Params(yaw_tracking=1), reference=ref, t_final=2.0, dt=h, rtol=1e-10, atol=1e-10)
    f = cl.omega_d_dot_function(ref, section5())
    P = r.params
    for tk in (0.5, 1.0, 1.5):
        k = int(round(tk / h))
        wdd = np.array(f(r.t[k], np.r_[r.x[k], r.xc[k]], P.controller_vector(), P.plant_vector())).ravel()
        fd_dot = (r.omega_d[k + 1] - r.omega_d[k - 1]) / (2 * h)
        assert np.abs(wdd - fd_dot).max() < 1e-3 * np.abs(wdd).max(), (tk, wdd, fd_dot)
    Qd = r.Q_d
    dQ = (Qd[2:] - Qd[:-2]) / (2 * h)
    E = np.stack([np.array(quat.kinematics_matrix(ca.DM(q))) for q in Qd[1:-1]])
    w_fd = np.einsum("nij,ni->nj", E, dQ) * 2
    err = np.abs(w_fd - r.omega_d[1:-1]).max(axis=1)
    scale = np.abs(r.omega_d).max()
    assert scale > 0.5
    assert np.median(err) < 1e-5 * scale
    assert err.max() < 2e-3 * scale
    # the heading of Q_d follows psi_d = 0.5 t exactly
    psi = r.ref[:, REF.index("psi_d")]
    assert np.allclose(np.angle(np.exp(1j * (heading(Qd) - psi))), 0, atol=1e-12)


def test_closed_loop_tracks_a_yaw_ramp(section5_run):
    """psi_d = 0.2 t on the helix (default draw, seed 9): the vehicle's heading converges to
    psi_d with the attitude error; the position error is the paper's law's on the same draw."""
    on = simulate(Params(yaw_tracking=1), reference=helix(0.2), t_final=30.0)
    off = section5_run                       # the paper's law, same draw, 100 s
    n = on.t.size
    assert on.success and np.array_equal(off.t[:n], on.t)
    err = np.abs(np.angle(np.exp(1j * (heading(on.x[:, 6:10]) - on.ref[:, REF.index("psi_d")]))))
    assert err[on.t >= 15].max() < 0.05, err[on.t >= 15].max()
    assert err[on.t >= 25].max() < 0.01, err[on.t >= 25].max()
    assert err[-1] < 0.2 * err[on.t >= 15].max()      # still converging, with the attitude error
    err_off = np.abs(np.angle(np.exp(1j * (heading(off.x[:n, 6:10]) - 0.2 * on.t))))
    assert err_off[on.t >= 15].max() > 0.5            # without the extension the heading does not follow
    late = on.t >= 20
    assert abs(on.p_tilde_norm[late].max() - off.p_tilde_norm[:n][late].max()) < 0.02
    assert on.t_conv is not None and abs(on.t_conv - off.t_conv) < 1.0


def test_cli_yaw_rate(tmp_path, capsys):
    from tpv_sym.cli import main
    from tpv_sym.files import read_trajectory
    assert main(["simulate", "--yaw-rate", "0.2", "--t-final", "1", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "yaw error |heading - psi_d|" in out
    data = read_trajectory(tmp_path / "trajectory.csv")
    assert np.allclose(data["psid"], 0.2 * data["t"], atol=1e-14) and np.all(data["psid_dot"] == 0.2)
    assert '"yaw_tracking": 1.0' in (tmp_path / "params.json").read_text()


@pytest.mark.parametrize("world", ["enu", "nwu"])
def test_frames_yaw_maps_to_psi_d(world):
    """A z-up world's yaw through frames.ref_from_zup: at zero tilt the body x axis of Q_d, taken
    back to that world, points at the world's heading yaw."""
    from tpv_sym.flight import frames
    for yaw in (0.0, 0.4, -2.0, 3.0):
        ref = frames.ref_from_zup([1, 2, 3], [0, 0, 0], [0, 0, 0], [0, 0, 0], world, yaw=yaw, yaw_dot=0.3)
        assert ref.size == NREF and ref[REF.index("psi_d_dot")] == -0.3
        Q = desired_attitude_yaw(ca.DM.zeros(3), G, ref[REF.index("psi_d")])
        b1 = frames.paper_to_world(np.array(quat.rotation(Q)).T @ [1, 0, 0], world)
        assert np.allclose(b1, [np.cos(yaw), np.sin(yaw), 0], atol=1e-15)
    assert np.all(frames.ref_from_zup([1, 2, 3], [0] * 3, [0] * 3, [0] * 3, world)[12:] == 0)


def test_heading_versus_zyx_yaw():
    """heading (the twist about the thrust axis) and the ZYX-Euler yaw agree at zero tilt and
    differ by O(tilt^2): at most 0.0020 rad at 5 deg and 0.075 rad at 30 deg of tilt (tpv_sym/model/README.md)."""
    from scipy.spatial.transform import Rotation
    F, psi = ca.SX.sym("F", 3), ca.SX.sym("psi")
    f = ca.Function("Qd", [F, psi], [desired_attitude_yaw(F, G, psi)]).map(2000)
    rng = np.random.default_rng(0)
    worst = {}
    for tilt in (0.0, 5.0, 30.0):
        a, phi, yaw = np.radians(tilt), rng.uniform(0, 2 * np.pi, 2000), rng.uniform(-np.pi, np.pi, 2000)
        d = np.c_[np.sin(a) * np.cos(phi), np.sin(a) * np.sin(phi), np.full(2000, np.cos(a))]
        Q = np.array(f((G * ZHAT - 5.0 * d).T, yaw[None, :])).T           # thrust axis tilted by a
        zyx = Rotation.from_quat(Q).as_euler("ZYX")[:, 0]
        assert np.allclose(np.angle(np.exp(1j * (heading(Q) - yaw))), 0, atol=1e-12)
        worst[tilt] = np.abs(np.angle(np.exp(1j * (zyx - yaw)))).max()
    assert worst[0.0] < 1e-12 and 1e-3 < worst[5.0] < 0.0020 and 0.05 < worst[30.0] < 0.075, worst
