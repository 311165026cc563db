"""(63)-(69): extraction, Xi(F), omega_d and Appendix B."""
import casadi as ca

from ..model import quaternion as quat
from ..model.extraction import Xi
from ..model.plant import ZHAT

__all__ = ["entries"]


def entries(ck):
    c = ck.ctx
    e, P = c.e, c.P
    F, g = e["F"], P["g"]
    Qd = e["Q_d"]
    yield ck.identity("63-64", "theta_hat T R(Q_d)^T zhat = g zhat - F (4) and ||Q_d|| = 1",
                      ca.vertcat(e["theta_hat"] * e["T"] * quat.rotation(Qd).T @ ZHAT, ca.dot(Qd, Qd)),
                      ca.vertcat(g * ZHAT - F, 1))
    yield ck.identity("66", "omega_d = Xi(F) F' is the angular velocity of Q_d: Q_d' = 1/2 E(Q_d) omega_d",
                      c.D(Qd), 0.5 * quat.kinematics_matrix(Qd) @ e["omega_d"])
    F1, F2, F3 = F[0], F[1], F[2]
    l1 = ca.norm_2(F - g * ZHAT)
    l2 = l1 + (g - F3)
    rows = lambda s13: ca.vertcat(ca.horzcat(-F1 * F2, -F2**2 + l1 * l2, s13 * F2 * l2),  # noqa: E731
                                  ca.horzcat(F1**2 - l1 * l2, F1 * F2, -F1 * l2),
                                  ca.horzcat(F2 * l1, -F1 * l1, 0)) / (l1**2 * l2)
    yield ck.misprint("68", "Xi(F) = 1/(l1^2 l2) [[-F1F2, -F2^2 + l1 l2, -F2 l2], [F1^2 - l1 l2, F1F2, -F1 l2], "
                      "[F2 l1, -F1 l1, 0]], l1 = ||F - g zhat||, l2 = l1 + (g - mu3)",
                      ca.vec(Xi(F, g)), ca.vec(rows(-1)), ca.vec(rows(+1)),
                      "Compared with the exact Jacobian 2 E(Q_d)^T dQ_d/dF of (64), reading mu3 as F3. The "
                      "(1,3) entry is +F2 l2, not -F2 l2; every other entry is as printed.")
    w = e["w"]
    yield ck.identity("67", "omega_d' = Xi'(F, F') F' + Xi(F) F''", c.D(e["omega_d"]),
                      c.D(Xi(F, g)) @ w + Xi(F, g) @ c.D(w))
    # Appendix B
    s2, k2_, um2 = e["s2"], c.c["kappa2"], c.c["mu1_hat"] + P["epsilon"]
    s2_dot = c.D(s2)
    rt2sq = ca.dot(s2, s2) + (k2_ * P["sigma2"]) ** 2
    s1_dot = c.D(e["s1"])
    eq23 = (w + P["k2"] * ca.diag(1 - ca.tanh(e["s1"]) ** 2) @ s1_dot + c.D(e["Phi1"]) - c.r["j_d"]
            + P["k1"] * s1_dot - P["k1"] ** 2 * e["v_tilde"])
    yield ck.misprint("B (s2')", "s2' = f(u)' - f_d' = w + k2 tanh(s1) + Phi1 - v_d' + k1 v_tilde", s2_dot,
                      w - e["f_d"], eq23,
                      "Printed w - f_d; it is w - f_d', given by (23) (checked there).")
    yield ck.identity("B (w')", "w' = -k3 s2' - Phi2' + v_d''' + k1^2 v_tilde'", c.D(w),
                      -P["k3"] * s2_dot - c.D(e["Phi2"]) + c.snap + P["k1"] ** 2 * c.D(e["v_tilde"]))
    printed = um2 * (s2_dot * rt2sq - s2 * (ca.dot(s2, s2_dot) + k2_ * e["kappa2_dot"] * P["sigma2"])) / rt2sq**1.5
    corrected = (um2 * (s2_dot * rt2sq - s2 * (ca.dot(s2, s2_dot) + k2_ * e["kappa2_dot"] * P["sigma2"] ** 2))
                 / rt2sq**1.5 + e["mu1_hat_dot"] * s2 / ca.sqrt(rt2sq))
    yield ck.misprint("69", "Phi2' = um2 (s2' (||s2||^2 + (kappa2 sigma2)^2) - s2 (s2^T s2' + kappa2 kappa2' sigma2))"
                      " / (||s2||^2 + (kappa2 sigma2)^2)^(3/2)", c.D(e["Phi2"]), printed, corrected,
                      "Read without the transposes the print puts on the vectors s2' and s2 in the numerator. "
                      "Corrected: sigma2^2 in place of sigma2, plus mu1_hat' s2/sqrt(.) because um2 = mu1_hat + "
                      "epsilon varies (37).")
