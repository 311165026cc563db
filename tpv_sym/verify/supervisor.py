"""The recovery supervisor's claims (tpv_sym/model/supervisor.py, generated/tpv_supervisor.c), proved
on boxes by the interval prover on the supervisor's own expressions with the Context's parameters.

Not part of the paper: the supervisor decides what is flown when the law leaves Theorem 1's
domain.  Its claims: the anti-windup clamp keeps |u_i| <= Um atanh(1 - SAT_MARGIN), hence
|F_i| <= (1 - SAT_MARGIN) Um, after every step the law flies (health ok or F_saturation, any
u, w, F, Ts); the hold's thrust direction f = g zhat - a is within atan(HOLD_TILT) of vertical
and its thrust is finite and >= 0; an estimate re-initialised at its singularity is back inside
the law's domain (kappa_i sigma_i >= 1e-150, theta0 + theta_bar_hat > 0); theta_bar_hat stays
in the interval its projection keeps it in (the supervisor clamps the Euler step back).  ``claims`` builds
them (a test hands a deliberately wrong one to the prover, which must refuse it).
"""
import math

import casadi as ca

from ..layout import HEALTH_CODES, NTELEMETRY, PAR, TELEMETRY, XC
from ..model.supervisor import HOLD_TILT, SAT_MARGIN, THETA_MIN, U_LIMIT, hold_direction, hold_expressions, \
    supervisor_expressions
from ..model.translational import f_sat

__all__ = ["claims", "entries"]

_TOL = 1e-12         # relative slack of a claim that holds with equality (outward rounding of the constants)


def _hover(_par):
    x = ca.DM.zeros(13)
    x[9] = 1.0
    return x


def claims(params):
    """{label: (claim, lhs, rhs, variables, box, tol, note)} of the supervisor for ``params``."""
    par = ca.DM(params.controller_vector())
    P = {k: float(v) for k, v in PAR.split(par).items()}
    g, Um, theta0 = P["g"], P["Um"], P["theta0"]
    xc0 = ca.DM(params.xc0())
    u_lim = Um * U_LIMIT
    out = {}

    # ---- anti-windup: u after a step the law flies, one axis (the axes do not mix) ---------------
    u, w, F, Ts = (ca.SX.sym(n) for n in ("u", "w", "F", "Ts"))
    tel = ca.SX.zeros(NTELEMETRY)
    tel[TELEMETRY.slice("F").start] = F
    tel[TELEMETRY.slice("w").start] = w
    tel[TELEMETRY.index("thrust_law")] = g / theta0              # a finite command (the hold's otherwise)
    xc = ca.vertcat(u, xc0[1:])
    u_next = []
    for code in (0, HEALTH_CODES.index("F_saturation")):
        _, _, xn, _ = supervisor_expressions(_hover(par), ca.vertcat(u, xc0[1:]), xc, ca.DM(code), tel, par, xc0, Ts)
        u_next.append(xn[0])
    u_next = ca.vertcat(*u_next)
    box = [(-1e3 * Um, 1e3 * Um), (-1e4, 1e4), (-Um, Um), (1e-5, 0.1)]
    note = ("u, F, w of one axis (the others at xc(0), F = w = 0), Ts in [1e-5, 0.1] s; components: health ok, "
            "F_saturation (u integrated over Ts, then clamped).  Tight by construction (fmin/fmax): proved with "
            f"the right side raised by {_TOL:g} Um for the outward rounding of Um atanh(1 - SAT_MARGIN).")
    out["supervisor (anti-windup, u of 10-11)"] = (
        "after a step the law flies, |u_i| <= Um atanh(1 - SAT_MARGIN)", ca.fabs(u_next), ca.DM([u_lim, u_lim]),
        [u, w, F, Ts], box, _TOL * Um, note)
    out["supervisor (anti-windup, F of 9)"] = (
        "after a step the law flies, |F_i| = Um |tanh(u_i/Um)| <= (1 - SAT_MARGIN) Um",
        ca.fabs(f_sat(u_next, P)), ca.DM([(1 - SAT_MARGIN) * Um] * 2), [u, w, F, Ts], box, _TOL * Um,
        note.replace("Um atanh(1 - SAT_MARGIN)", "(1 - SAT_MARGIN) Um"))

    # ---- the hold: thrust direction and thrust --------------------------------------------------
    v = ca.SX.sym("v", 3)
    x = ca.vertcat(ca.DM.zeros(3), v, ca.DM([0, 0, 0, 1]), ca.DM.zeros(3))
    f = hold_direction(x, par)
    out["supervisor (hold vertical)"] = (
        "the hold's thrust direction f = g zhat - a has f_3 >= g - Um > 0 (it always lifts)",
        -f[2], ca.DM(-(g - Um)), [v[0], v[1], v[2]], [(-100.0, 100.0)] * 3, _TOL * g,
        "v in [-100, 100]^3 m/s (f does not depend on p, q, omega); tight where a_3 is clamped at Um: the right "
        f"side raised by {_TOL:g} g.")
    out["supervisor (hold tilt)"] = (
        f"the hold's thrust direction f = g zhat - a: |f_horizontal| <= HOLD_TILT f_3 (tilt <= "
        f"{math.degrees(math.atan(HOLD_TILT)):.1f} deg)",
        ca.norm_2(f[:2]) - HOLD_TILT * f[2], ca.DM(0.0), [v[0], v[1], v[2]], [(-100.0, 100.0)] * 3, 1e-9 * g,
        "v in [-100, 100]^3 m/s.  Where the hold limits the horizontal part (beyond |v_h| = HOLD_TILT f_3/k_v) "
        "the two sides are equal on a whole region, which no enclosure proves (the interval prover is "
        "left undecided with a small box budget): sampled, with the right side raised by 1e-9 g.")
    q, th = ca.SX.sym("q", 4), ca.SX.sym("theta_hat")
    xq = ca.vertcat(ca.DM.zeros(3), v, q, ca.DM.zeros(3))
    thrust, _ = hold_expressions(xq, par, th)
    common = ("v in [-100, 100]^3 m/s, q in [-0.6, 0.6]^3 x [0.6, 1] (not normalised: the hold divides by |q|), "
              "theta_hat in [2 THETA_MIN, 10] theta0 (below THETA_MIN theta0 or not finite the hold uses theta0, "
              "inside this range; the box starts at twice the switch so that it is decided).")
    variables = [v[0], v[1], v[2], q[0], q[1], q[2], q[3], th]
    box = [(-100.0, 100.0)] * 3 + [(-0.6, 0.6)] * 3 + [(0.6, 1.0), (2 * THETA_MIN * theta0, 10.0 * theta0)]
    out["supervisor (hold thrust >= 0)"] = ("the hold's thrust is >= 0", -thrust, ca.DM(0.0), variables, box, 0.0,
                                            common)
    t_max = math.hypot(HOLD_TILT, 1.0) * (g + Um) / (THETA_MIN * theta0)
    # the bound is attained at theta_hat = THETA_MIN theta0, the switch itself: theta_hat = theta0 10^l with l
    # uniform from log10(THETA_MIN/2) to 1, so that the samples cover both sides of the switch closely
    lt = ca.SX.sym("log10_theta_hat_over_theta0")
    out["supervisor (hold thrust, bound)"] = (
        f"the hold's thrust is at most sqrt(1 + HOLD_TILT^2) (g + Um)/(THETA_MIN theta0) = {t_max:.4g} N (finite)",
        ca.substitute(thrust, th, theta0 * 10 ** lt), ca.DM(t_max), variables[:-1] + [lt],
        box[:-1] + [(math.log10(THETA_MIN / 2), 1.0)], 1e-9 * t_max,
        "v in [-100, 100]^3 m/s, q in [-0.6, 0.6]^3 x [0.6, 1] (not normalised: the hold divides by |q|), "
        "theta_hat = theta0 10^l, l in [log10(THETA_MIN/2), 1]: across the switch at THETA_MIN theta0 (below it "
        "the hold uses theta0), where the bound is attained with the body axis along f.  The enclosure of "
        "the cosine over a q box exceeds 1, so the prover (small box budget) leaves it to the samples; the "
        "C is checked finite on junk inputs (tests/test_supervisor_c.py).")

    # ---- re-initialised estimates are in the law's domain ----------------------------------------
    k1, k2, tb = ca.SX.sym("kappa1"), ca.SX.sym("kappa2"), ca.SX.sym("theta_bar_hat")
    tel_ok = ca.DM.zeros(NTELEMETRY)
    rows = []
    for code, name, sym in (("kappa1_zero", "kappa1", k1), ("kappa2_zero", "kappa2", k2),
                            ("theta_hat_zero", "theta_bar_hat", tb)):
        xcs = ca.SX(xc0)
        xcs[XC.index(name)] = sym
        _, _, xn, _ = supervisor_expressions(_hover(par), xcs, xcs, ca.DM(HEALTH_CODES.index(code)), tel_ok, par,
                                             xc0, 1e-3)
        rows.append(xn[XC.index(name)])
    lhs = ca.vertcat(1e-150 - rows[0] * P["sigma1"], 1e-150 - rows[1] * P["sigma2"], -(theta0 + rows[2]))
    out["supervisor (re-initialised estimates)"] = (
        "at kappa1_zero, kappa2_zero, theta_hat_zero the estimate is re-initialised inside the law's domain: "
        "kappa_i sigma_i >= 1e-150, theta0 + theta_bar_hat > 0", lhs, ca.DM([0.0, 0.0, -1e-9]),
        [k1, k2, tb], [(-10.0, 0.0), (-10.0, 0.0), (-10.0 * theta0, -theta0)], 0.0,
        "Each component at its own health code, the estimate anywhere in its singular range (kappa_i <= 0, "
        "theta0 + theta_bar_hat <= 0); the values are xc(0)'s (params.xc0()), which tpv_sym.Params.validate keeps "
        "inside the domain.  Non-finite entries (re-initialised too) are outside what intervals represent: "
        "tests/test_supervisor_c.py checks them.")

    return out


_MAX_BOXES = {"supervisor (hold tilt)": 500, "supervisor (hold thrust, bound)": 500}   # see their notes


def entries(ck):
    for label, (claim, lhs, rhs, variables, box, tol, note) in claims(ck.ctx.params).items():
        yield ck.proof(label, claim, lhs, rhs, variables, box, tol=tol, note=note,
                       max_boxes=_MAX_BOXES.get(label, 20000))
