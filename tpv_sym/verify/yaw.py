"""The yaw reference (tpv_sym's extension, extraction.py), checked with yaw_tracking = 1.

The Context's expressions are the law with par symbolic; here yaw_tracking is set to 1
in them (the sampled par has the default 0), so every entry checks the extension along
the closed loop with psi_d, psi_d', psi_d'' and psi_d''' free (sampled in [-3, 3]).
"""
import casadi as ca

from ..model import quaternion as quat
from ..model.extraction import desired_attitude, heading, omega_d, omega_d_yaw_jacobian
from ..layout import PAR
from ..model.plant import ZHAT

__all__ = ["entries"]


def entries(ck):
    c = ck.ctx
    yaw = c.par[PAR.index("yaw_tracking")]

    def on(expr):
        return ca.substitute(expr, yaw, ca.DM(1))

    def off(expr):
        return ca.substitute(expr, yaw, ca.DM(0))

    e, P, r = c.e, c.P, c.r
    Qd, wd = on(e["Q_d"]), on(e["omega_d"])
    Qt, wt = on(e["Q_tilde"]), on(e["omega_tilde"])
    F, w = e["F"], e["w"]
    yield ck.identity("41 (yaw)", "with yaw_tracking = 1: Q_tilde' = 1/2 [eta_tilde I + q_tilde^x; -q_tilde^T] "
                      "omega_tilde along the closed loop",
                      on(c.D(Qt)), 0.5 * quat.kinematics_matrix(Qt) @ wt,
                      "Extension, not in the paper: Q_d = Q_d(64) (.) Q_z(psi_d). The attitude error dynamics "
                      "(41) still hold, i.e. omega_d is the angular velocity of the turned Q_d.")
    yield ck.identity("66 (yaw)", "with yaw_tracking = 1: omega_d = 2 E(Q_d)^T Q_d' along the closed loop "
                      "(= the exact Jacobian through F and psi_d)",
                      wd, 2 * quat.kinematics_matrix(Qd).T @ on(c.D(e["Q_d"])),
                      "The law's closed form R(Q_z(psi_d)) omega_d(66) + psi_d' zhat against the time "
                      "derivative of Q_d(F(t), psi_d(t)).")
    yield ck.identity("66 (yaw, Jacobian)", "the closed form equals 2 E(Q_d)^T (dQ_d/dF F' + dQ_d/dpsi psi_d')",
                      wd, omega_d_yaw_jacobian(F, w, P["g"], r["psi_d"], r["psi_d_dot"]))
    yield ck.identity("63-64 (yaw)", "with yaw_tracking = 1 the thrust direction R(Q_d)^T zhat is that of (64) "
                      "and the heading 2 atan2(q_d3, eta_d) is psi_d",
                      ca.vertcat(quat.rotation(Qd).T @ ZHAT, ca.sin(heading(Qd) - r["psi_d"]),
                                 ca.cos(heading(Qd) - r["psi_d"])),
                      ca.vertcat(quat.rotation(desired_attitude(F, P["g"])).T @ ZHAT, 0, 1),
                      "So T (63), the translational loop (9)-(38) and the thrust axis are unchanged.")
    yield ck.identity("64, 66 (yaw off)", "with yaw_tracking = 0, Q_d and omega_d are (64) and (66) for any psi_d",
                      off(ca.vertcat(e["Q_d"], e["omega_d"])),
                      ca.vertcat(desired_attitude(F, P["g"]), omega_d(F, w, P["g"])),
                      "The default is the paper's law (tests/test_yaw.py checks equality bit for bit).")
