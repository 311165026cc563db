"""The drag extension (Params drag_ned_xy, drag_ned_z; model/translational.py), checked on the law's
own closed loop.

The plant (1a) with a known linear drag: b = -D_ned v + b_v, D_ned = diag(D_xy, D_xy, D_z) >= 0 in
the paper's inertial frame (NED), b_v the rest.  The law adds the reference's drag D_ned v_d to f_d
(15) and its exact derivative D_ned v_d' to w (29).  Then s1' is the paper's with b_v - D_ned v_tilde
in place of b (entry "14-15"), s2' is the paper's (entry "29": F' gains what f_d' gains), and the
drag left, -D_ned v_tilde, is the plant's damping of the tracking error: tanh(s1)^T (-D_ned v_tilde)
<= k1 max(D) ||tanh s1|| ||p_tilde|| (entry "21"), so (21) holds with ||b|| replaced by ||b_v|| +
k1 max(D) ||p_tilde|| and Theorem 1 needs um1 > sup ||b_v|| + k1 max(D) sup ||p_tilde|| instead of
um1 > sup ||D_ned v|| + ||b_v||: the whole velocity's drag no longer counts against um1, only the
tracking error's.  The entries substitute D into the law and into the plant (the claim's D): the checked parameters' own
drag where they set it, else DRAG; so a law compensating the drag with the wrong sign or the wrong size
is refused.
"""
import casadi as ca

from ..layout import PAR
from . import translational as steps_t

__all__ = ["DRAG", "entries", "checked_drag", "drag_extension"]

DRAG = (0.8, 1.8)        # 1/s: (D_xy, D_z) of the entries, about RotorPy's brushless Crazyflie's rotor drag


def _diag(v, D):
    return ca.vertcat(D[0] * v[0], D[0] * v[1], D[1] * v[2])


def entries(ck):
    yield from drag_extension(ck)


def checked_drag(params) -> tuple:
    """(D_xy, D_z) the entries check: the parameters' own where they set the drag extension (a report of
    ``verify --params`` certifies the law as flown), else DRAG."""
    own = (float(params.drag_ned_xy), float(params.drag_ned_z))
    return own if any(own) else DRAG


def drag_extension(ck, drag=None, w=None):
    """The entries of the drag extension with the law's and the plant's D_ned = ``drag`` (D_xy, D_z; None:
    checked_drag of the checked parameters); ``w`` replaces the law's w (29) in the entry "29" (a test hands
    one without the derivative's feedforward, which must be refused)."""
    drag = checked_drag(ck.ctx.params) if drag is None else tuple(drag)
    c, e, P, r = ck.ctx, ck.ctx.e, ck.ctx.P, ck.ctx.r
    syms = ca.vertcat(c.par[PAR.index("drag_ned_xy")], c.par[PAR.index("drag_ned_z")])
    D = ca.DM(list(drag))

    def law(expr):
        return ca.substitute(expr, syms, D)

    def paper(expr):
        return ca.substitute(expr, syms, ca.DM.zeros(2))
    t = steps_t.terms(c)
    v = c.s["v"]
    # the plant's b = b_v - D_ned v, b_v the sampled b
    s1_dot = law(ca.substitute(c.D(e["s1"]), c.b, c.b - _diag(v, drag)))
    rhs = law(e["s2"] + t["F_tilde"] - t["theta_term"] - P["k2"] * t["th"] - e["Phi1"] - c.c["b_hat"]
              + c.b - _diag(e["v_tilde"], drag))
    yield ck.identity("14-15 (drag extension)", "with f_d (15) + D_ned v_d and the plant's drag b = -D_ned v + b_v: "
                      "s1' = s2 + F_tilde - theta_tilde T R^T zhat - k2 tanh s1 - Phi1 - b_hat + b_v - D_ned v_tilde",
                      s1_dot, rhs,
                      f"D_ned = diag({drag[0]:g}, {drag[0]:g}, {drag[1]:g}) 1/s in the law and in the plant; the paper's "
                      "s1' (entries 3-5, 13-14) with b_v - D_ned v_tilde in place of b: the feedforward cancels the "
                      "reference's drag D_ned v_d exactly.")
    # w's feedforward part, w + k3 s2 + Phi2 (s2 the law's own): what it gains must be what f_d' gains
    ff = (e["w"] if w is None else w) + P["k3"] * e["s2"] + e["Phi2"]
    yield ck.identity("29 (drag extension)", "w (29) gains D_ned v_d', the time derivative of what f_d (15) gains: "
                      "w + k3 s2 + Phi2 gains what f_d' gains, so s2' = F' - f_d' is the paper's (33) in s2",
                      law(ff) - paper(ff), law(c.D(e["f_d"])) - paper(c.D(e["f_d"])),
                      "Both sides along the closed loop; the gain of f_d is D_ned v_d, a function of the reference "
                      "alone, so no unknown term enters s2' and mu1 (35) is unchanged.")
    th, vt, pt = t["th"], e["v_tilde"], e["p_tilde"]
    yield ck.inequality("21 (drag extension)", "the drag left in s1', -D_ned v_tilde, adds tanh(s1)^T (-D_ned v_tilde) "
                        "<= k1 max(D) ||tanh s1|| ||p_tilde|| to V1T'",
                        ca.dot(th, -_diag(vt, drag)), P["k1"] * max(drag) * t["nth"] * ca.norm_2(pt),
                        "v_tilde = s1 - k1 p_tilde and tanh(s1)^T D_ned s1 >= 0 (D_ned >= 0 diagonal, s tanh s >= 0): "
                        "(21) holds with ||b|| replaced by ||b_v|| + k1 max(D) ||p_tilde||, so Theorem 1 needs um1 > "
                        "sup ||b_v|| + k1 max(D) sup ||p_tilde||, where the paper's law needs um1 > sup ||-D_ned v + "
                        "b_v||: the drag of the whole velocity no longer counts against um1, only the tracking "
                        "error's, which the plant's drag damps.")
