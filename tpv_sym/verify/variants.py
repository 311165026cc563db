"""tpv_sym's robustness variants of the adaptive laws and the heading wrap (params/variants.py,
model/extraction.py), checked on the law's own expressions.

The Context's par is symbolic with the leaks at the sampler's value 0 (the paper's law); here
they are set to the values of params.variants.robust_adaptation for Section 5 (kappa floors
kappa(0)/2, forgetting time 20 s), and yaw_tracking to 1 for the heading entries.  What each
leak changes in Theorem 1: V' gains a term bounded by a constant (entries "13, 17", "22, 31",
"36-37", "50, 46-47"), so where the paper's argument gives V' <= -W the variants give
V' <= -W + c: ultimate boundedness instead of convergence to 0 (entry "Thm 1 (variant)"); the floors of kappa1, kappa2 hold for every s1,
s2 (entries "17", "31"; kappa1's also proved on a box of ||tanh s1||).
"""
import casadi as ca

from ..layout import PAR, REF, X, XC
from ..model.extraction import wrapped_heading_reference
from ..model.projection import DEAD_ZONE_BOUND, dead_zone
from ..model.plant import ZHAT
from ..model.translational import V1T, b_hat_gate
from . import translational as steps_t
from .witness import mu1_constant
from ..params.variants import robust_adaptation
from . import witness

__all__ = ["entries", "paper_part", "VARIANT_FIELDS", "kappa1_floor_box", "integral_action", "gate_range", "GATE",
           "GATE_FLOOR", "complete_gate", "own_gate", "OWN_GATE", "bounded_estimates"]


def _premises():
    """(list, keep): keep(entry) records an entry a conclusion below rests on and returns it."""
    kept = []

    def keep(entry):
        kept.append(entry)
        return entry
    return kept, keep


def _conclusion(ck, eq, claim, premises, note):
    """A statement decided by the argument ``note`` on the entries ``premises``: it holds only while
    every one of them does (a mutated law that breaks one leaves the conclusion unsupported)."""
    failing = [e.equation for e in premises if e.status != "holds"]
    if failing:
        return ck.statement(eq, claim, "not checkable", f"The argument rests on entries that do not hold here: "
                            f"{'; '.join(failing)}.  {note}")
    return ck.statement(eq, claim, "holds", note)


def entries(ck):
    c = ck.ctx
    premises, keep = _premises()
    P, e = c.P, c.e
    R = robust_adaptation(c.params)
    names = ("kappa1_leak", "kappa2_leak", "mu1_leak", "vartheta1_leak", "vartheta2_leak")
    leak_syms = ca.vertcat(*[c.par[PAR.index(n)] for n in names])
    leak_vals = ca.DM([getattr(R, n) for n in names])

    def on(expr):
        return ca.substitute(expr, leak_syms, leak_vals)

    def off(expr):
        return ca.substitute(expr, leak_syms, ca.DM.zeros(len(names)))

    L = dict(zip(names, (float(v) for v in leak_vals.nonzeros())))
    yield keep(paper_part(ck))
    xc_dot = e["xc_dot"]
    k1, k2, mu = c.c["kappa1"], c.c["kappa2"], c.c["mu1_hat"]
    v1, v2 = c.c["vartheta1_hat"], c.c["vartheta2_hat"]
    dk1 = on(xc_dot[XC.index("kappa1")]) - off(xc_dot[XC.index("kappa1")])
    dk2 = on(xc_dot[XC.index("kappa2")]) - off(xc_dot[XC.index("kappa2")])
    k10, k20 = P["kappa1_target"], P["kappa2_target"]
    um1, um2 = P["um1"], mu + P["epsilon"]

    # ---- kappa leaks: the floor, and the term they add to V1T (13), V2T (22) -------------------
    floor1 = k10 - P["sigma1"] / L["kappa1_leak"]
    floor2 = k20 - P["sigma2"] / L["kappa2_leak"]
    yield keep(ck.inequality("17 (variant kappa1_leak)", "at the floor kappa1 = kappa1(0) - sigma1/kappa1_leak, "
                        "kappa1' >= 0 whatever s1 (kappa1 never goes below it)",
                        -ca.substitute(on(xc_dot[XC.index("kappa1")]), k1, floor1), ca.DM(0),
                        "kappa1' = (17) + lambda1 um1 kappa1_leak (kappa1(0) - kappa1) and (17) >= -lambda1 um1 "
                        f"sigma1; Section 5 with kappa1_leak = {L['kappa1_leak']:g}: floor kappa1(0)/2."))
    yield keep(ck.inequality("31 (variant kappa2_leak)", "at the floor kappa2 = kappa2(0) - sigma2/kappa2_leak, "
                        "kappa2' >= 0 whatever s2 and mu1_hat >= 0",
                        -ca.substitute(on(xc_dot[XC.index("kappa2")]), k2, floor2), ca.DM(0),
                        "kappa2' = (31) + lambda2 um2 kappa2_leak (kappa2(0) - kappa2) and (31) >= -lambda2 um2 "
                        "sigma2 with um2 = mu1_hat + epsilon > 0.  (Not proved on a box as kappa1's is: the "
                        "margin 1 - ||s2||/sqrt(||s2||^2 + (kappa2 sigma2)^2) is positive but below 1e-4 beyond "
                        "||s2|| = 1, too thin for the box prover.)"))
    yield keep(ck.identity("13, 17 (variant kappa1_leak)", "the leak adds kappa1 (leak term)/lambda1 = um1 kappa1_leak "
                      "(kappa1(0)^2/4 - (kappa1 - kappa1(0)/2)^2) <= um1 kappa1_leak kappa1(0)^2/4 to V1T'",
                      k1 * dk1 / P["lambda1"],
                      um1 * L["kappa1_leak"] * (k10 ** 2 / 4 - (k1 - k10 / 2) ** 2),
                      "A constant bound, not a sign: V1T' <= (the paper's (21)) + um1 kappa1_leak kappa1(0)^2/4."))
    yield keep(ck.identity("22, 31 (variant kappa2_leak)", "the leak adds kappa2 (leak term)/lambda2 = um2 kappa2_leak "
                      "(kappa2(0)^2/4 - (kappa2 - kappa2(0)/2)^2) <= um2 kappa2_leak kappa2(0)^2/4 to V2T'",
                      k2 * dk2 / P["lambda2"],
                      um2 * L["kappa2_leak"] * (k20 ** 2 / 4 - (k2 - k20 / 2) ** 2),
                      "um2 = mu1_hat + epsilon is bounded when mu1_hat is (its leak, entry 36-37)."))

    # ---- the floor of kappa1 on a box of s1 (every s1): proved on the law's own kappa1' ----------
    yield keep(kappa1_floor_box(ck))

    # ---- sigma-modification: the term each leak adds to V_T (36), V_R (50) -----------------------
    mu1, vt1, vt2 = c.k[4], c.k[2], c.k[3]           # the true bounds mu1 (35), vartheta1, vartheta2 (48)-(49)
    # the leak's part of the rate before the projection onto [0, bound] (bounds at 0: proj_bounded is then the
    # identity): the derivation puts the leak into Upsilon and the projection's effect is Lemma 1 p2's (the entries
    # 'p2' of bounded_estimates); with the projection on, on - off also holds the projection's nonlinearity
    bound_syms = ca.vertcat(*[c.par[PAR.index(n)] for n in ("mu1_hat_bound", "vartheta1_hat_bound",
                                                            "vartheta2_hat_bound")])

    def leak_part(k):
        rate = ca.substitute(xc_dot[XC.index(k)], bound_syms, ca.DM.zeros(3))
        return on(rate) - off(rate)
    dmu, dv1, dv2 = leak_part("mu1_hat"), leak_part("vartheta1_hat"), leak_part("vartheta2_hat")
    for eq, est, true, d, lam, leak in (("36-37 (variant mu1_leak)", mu, mu1, dmu, "lambda_mu1", "mu1_leak"),
                                        ("50, 46 (variant vartheta1_leak)", v1, vt1, dv1, "lambda_vartheta1",
                                         "vartheta1_leak"),
                                        ("50, 47 (variant vartheta2_leak)", v2, vt2, dv2, "lambda_vartheta2",
                                         "vartheta2_leak")):
        added = -(true - est) * d / P[lam]              # -(1/lambda) tilde * (leak part of hat')
        bound = L[leak] * true ** 2 / 4
        # also at true = 2 hat, where the bound is attained (a leak too strong shows there), and at true = 0, the
        # end of the true bound's domain where the leak's term must be <= 0 (a leak of the wrong sign shows there;
        # the sampled true bound in [0, 20] is rarely below the estimate's [0, bound])
        tight = [ca.substitute(x, true, 2 * est) for x in (added, bound)]
        zero = [ca.substitute(x, true, ca.DM(0)) for x in (added, bound)]
        yield keep(ck.inequality(eq, f"the leak adds {leak} (true - hat) hat <= {leak} true^2/4 to V'",
                            ca.vertcat(added, tight[0], zero[0]), ca.vertcat(bound, tight[1], zero[1]),
                            f"V has tilde^2/(2 {lam}); hat' = {lam} (paper's rate - {leak} hat), so V' gains "
                            f"{leak} (true - hat) hat = {leak} (true^2/4 - (hat - true/2)^2); checked at the sampled "
                            "true bound, at true = 2 hat, where it is attained, and at true = 0. The law's rate with its "
                            "projection off: the projection acts on the leaked rate, and what it adds is entry p2's."))

    yield _conclusion(ck, "Thm 1 (variant)", "the leaks change the paper's bound on V' ((39), (54)) only by a "
                      "constant c", premises,
                      "By the entries above: c = um1 kappa1_leak kappa1(0)^2/4 + sup um2 kappa2_leak kappa2(0)^2/4 "
                      "+ mu1_leak mu1^2/4 + sum vartheta_i_leak vartheta_i^2/4.  Where the paper's argument gives "
                      "V' <= -W (this report finds (33), (34), (39), (53)-(54) and Theorem 1's gain conditions "
                      "violated for Section 5's gains: see those entries), the variants give V' <= -W + c: V "
                      "decreases outside {W <= c}, a residual set that shrinks to the paper's as the leaks go "
                      "to 0, so the errors are ultimately bounded instead of converging (Barbalat's s1, s2, "
                      "Omega -> 0 is lost).  Independently of that argument, kappa_i stays in [floor_i, "
                      "kappa_i(0)] (entries 17, 31) and each leaked estimate below max(its start, "
                      "sup(rate)/leak), where (17), (31), (37), (46)-(47) alone only decrease or grow.")

    yield from bounded_estimates(ck)

    # ---- integral action (lambda_b): b_hat cancels the constant horizontal part of b in V1T' -----
    yield integral_action(ck)
    yield integral_action(ck, gate=GATE)
    yield gate_range(ck)
    yield from complete_gate(ck)
    # the gate with its floor (b_hat_gate_floor): Gamma_f = rho_min V1T + (1 - rho_min) Gamma on both rates
    yield integral_action(ck, gate=GATE, floor=GATE_FLOOR)
    yield gate_range(ck, floor=GATE_FLOOR)
    yield from complete_gate(ck, floor=GATE_FLOOR)
    yield own_gate(ck)
    bh = c.c["b_hat"]
    yield ck.identity("15 (variant lambda_b)", "f_d of the law is (15) minus b_hat (so lambda_b = 0, b_hat(0) = 0 "
                      "is the paper's f_d)", e["f_d"] + bh, ca.substitute(e["f_d"], bh, ca.DM.zeros(3)))

    # ---- heading wrap of the yaw extension ------------------------------------------------------
    yaw = c.par[PAR.index("yaw_tracking")]
    q = c.x[6:10]

    def yaw_on(expr):
        return ca.substitute(expr, yaw, ca.DM(1))

    def flipped(expr):
        return ca.substitute(expr, q, -q)

    outs = ca.vertcat(e["T"], e["Gamma"], e["xc_dot"])
    yield ck.identity("41, 44 (yaw, heading wrap)", "with yaw_tracking = 1 the law is the same for Q and -Q "
                      "(Q_d takes the state quaternion's sign)", yaw_on(outs), yaw_on(flipped(outs)),
                      "psi_d + 2 pi k within pi of 2 atan2(q_z, eta): -Q shifts that angle by 2 pi, k by 1, "
                      "and Q_z(psi_d + 2 pi k) changes sign with Q; the paper's (44) alone depends on the sign "
                      "(it steers eta_tilde to +1).")
    # against the verifier's own twist of Q about body z, not the law's twist_angle (a law reading the twist about
    # another axis would pass its own)
    err = wrapped_heading_reference(c.r["psi_d"], q) - 2 * ca.atan2(q[2], q[3])
    yield ck.inequality("64 (yaw, heading wrap)", "the heading reference the law uses lies within pi of the vehicle's "
                        "heading 2 atan2(q_z, eta) (its twist about body z)",
                        ca.fabs(err), ca.DM(ca.pi) * (1 + 1e-12),
                        "A heading reference ramping past pi is followed the short way round. The twist is the "
                        "verifier's own formula, not the law's.")


# every variant of the adaptive laws (params/variants.py) and the integral action, at 0 in paper_part
VARIANT_FIELDS = ("kappa1_leak", "kappa2_leak", "mu1_leak", "vartheta1_leak", "vartheta2_leak", "mu1_hat_bound",
                  "vartheta1_hat_bound", "vartheta2_hat_bound", "s2_dead_zone", "Omega_dead_zone", "lambda_b",
                  "drag_ned_xy", "drag_ned_z")


def paper_part(ck):
    """The law with its variants at 0 (and b_hat at its start 0) against the printed (15)-(17), (30)-(31), (37),
    (46)-(47): the variants' entries check what each variant adds to the law; the paper's entries check the
    law as it is, which with the variants on is not the paper's.  Without this entry a wrong paper part of a
    rate whose variant is on would be checked by neither."""
    c = ck.ctx
    e, P = c.e, c.P
    # b_hat stays as sampled (lambda_b = 0 keeps it constant; f_d - b_hat has entry '15 (variant lambda_b)'), so that
    # s2 = F - f_d is the state's: the samples near s2 = 0 stay near it here
    syms = ca.vertcat(*[c.par[PAR.index(n)] for n in VARIANT_FIELDS])
    at0 = lambda x: ca.substitute(x, syms, ca.DM.zeros(syms.numel()))      # noqa: E731
    th = ca.tanh(e["s1"])
    nth = ca.norm_2(th)
    rt1 = ca.sqrt(nth ** 2 + (c.c["kappa1"] * P["sigma1"]) ** 2)
    s2, um2 = e["s2"], c.c["mu1_hat"] + P["epsilon"]
    ns2 = ca.norm_2(s2)
    rt2 = ca.sqrt(ns2 ** 2 + (c.c["kappa2"] * P["sigma2"]) ** 2)
    nOm, nwt = ca.norm_2(e["Omega"]), ca.norm_2(e["omega_tilde"])
    xd = e["xc_dot"]
    law = ca.vertcat(e["f_d"], e["Phi1"], e["kappa1_dot"], e["Phi2"], e["kappa2_dot"], e["mu1_hat_dot"],
                     e["vartheta1_hat_dot"], e["vartheta2_hat_dot"], e["b_hat_dot"], xd[XC.slice("b_hat")], e["w"])
    printed = ca.vertcat(-P["k2"] * th - e["Phi1"] + c.r["a_d"] - P["k1"] * e["v_tilde"] - c.c["b_hat"],
                         P["um1"] * th / rt1,
                         -P["lambda1"] * P["um1"] * nth * P["sigma1"] / rt1, um2 * s2 / rt2,
                         -P["lambda2"] * um2 * ns2 * P["sigma2"] / rt2, P["lambda_mu1"] * ns2,
                         P["lambda_vartheta1"] * nOm, P["lambda_vartheta2"] * nwt * nOm, ca.DM.zeros(6),
                         -P["k3"] * s2 - um2 * s2 / rt2 + c.r["j_d"] + P["k1"] ** 2 * e["v_tilde"])
    return ck.identity("15-17, 30-31, 37, 46-47 (variants at 0)", "the law with every variant at 0 (leaks, "
                       "projection bounds, dead-zones, lambda_b, drag_ned) is the printed (15) minus the constant "
                       "b_hat, (16)-(17), (29)-(31), (37), (46)-(47), and b_hat' = 0", at0(law), at0(printed),
                       "What the variants' entries rest on: each of them checks the term its variant adds (the "
                       "difference of the law with and without it); this checks what remains.")


def kappa1_floor_box(ck, law=None):
    """kappa1' >= 0 at the floor kappa1(0) - sigma1/kappa1_leak for every s1, proved on a box on the
    law's own kappa1' (``law``: the context's xc_dot, or a test's mutated one), with the variant's
    parameters: s1 = (s, s, s) (p = p_d, v = v_d + s1), s in [0, 20], whose ||tanh s1|| = sqrt(3) tanh(s)
    runs over [0, sqrt 3) (kappa1' depends on s1 only through ||tanh s1||, bounds.py).  A law whose
    kappa1' depends on anything else is not what the claim is about: not checkable."""
    c = ck.ctx
    R = robust_adaptation(c.params)
    rate = (c.e["xc_dot"] if law is None else law)[XC.index("kappa1")]
    s = ca.SX.sym("s")
    x, ref = X.split(c.x), REF.split(c.ref)
    syms = ca.vertcat(c.par, c.xc[XC.index("kappa1")], x["p"], x["v"], ref["p_d"], ref["v_d"])
    vals = ca.vertcat(ca.DM(R.controller_vector()), R.kappa1_0 - R.sigma1 / R.kappa1_leak, ca.DM.zeros(3),
                      ca.vertcat(s, s, s), ca.DM.zeros(6))
    rate = ca.substitute(rate, syms, vals)
    eq, claim = ("17 (variant kappa1_leak, box)", "kappa1' >= 0 at the floor for every ||tanh s1|| in [0, sqrt 3)")
    others = [str(v) for v in ca.symvar(rate) if not ca.is_equal(v, s)]
    if others:
        return ck.statement(eq, claim, "not checkable", f"kappa1' depends on {', '.join(others)} besides s1: the "
                            "box in ||tanh s1|| does not cover it.")
    return ck.proof(eq, claim, -rate, 0, [s], [(0.0, 20.0)], tol=1e-15,
                    note="The law's own kappa1' (17) + leak, at the floor, with the variant's parameters (Section 5 "
                    "gains), on s1 = (s, s, s), s in [0, 20]: ||tanh s1|| = sqrt(3) tanh(s) up to sqrt(3) (1 - 8.5e-18).")


GATE = 0.5      # m/s: the gate radius r of the integral action's gated entry (b_hat_gate)
GATE_FLOOR = 0.25   # the floor rho_min of the floored entries (b_hat_gate_floor; 0: the gate without a floor)


def _with_gate(expr, ck, gate, floor=0.0):
    """expr with b_hat_gate = gate and b_hat_gate_floor = floor."""
    par = ck.ctx.par
    return ca.substitute(expr, ca.vertcat(par[PAR.index("b_hat_gate")], par[PAR.index("b_hat_gate_floor")]),
                         ca.vertcat(gate, floor))


def _claim_gate(s1_, gate, floor=0.0):
    """The verifier's own Gamma_f'(V1T) = rho_min + (1 - rho_min) r/sqrt(r^2 + 2 V1T) (1 where r = 0), the gate
    the claims' Gamma_f(V) = rho_min V + (1 - rho_min) r^2 (sqrt(1 + 2 V/r^2) - 1) differentiates to: not the
    law's b_hat_gate, so that a law whose gate drops the floor (or mis-states rho) is refused, not echoed."""
    rho = gate / ca.sqrt(gate ** 2 + 2 * V1T(s1_)) if gate else ca.DM(1)
    return floor + (1 - floor) * rho


def _floor_tag(floor):
    return f", b_hat_gate_floor" if floor else ""


def integral_action(ck, law=None, claim_b=None, gate=0.0, floor=0.0):
    """The Lyapunov entry of the horizontal integral action (variant lambda_b): with f_d - b_hat and
    b_hat' = lambda_b rho proj(H tanh s1, b_hat), rho tanh(s1)^T (b - b_hat) - (b - b_hat)^T
    b_hat'/lambda_b <= 0 for a constant horizontal b, rho the gate of b_hat_gate = ``gate`` (1 at
    0, the ungated law) with the floor b_hat_gate_floor = ``floor`` (rho_min + (1 - rho_min) rho, the
    claim's own Gamma_f').  ``law`` replaces the law's b_hat' and ``claim_b`` the disturbance the
    claim is made for (a test hands wrong ones, which must be refused)."""
    c, e = ck.ctx, ck.ctx.e
    lam_b = c.par[PAR.index("lambda_b")]
    bh = c.c["b_hat"]
    H = ca.DM([1, 1, 0])
    bh_s = 2 * H * c.d                               # b_hat drawn as 2 d, horizontal: inside, across and outside the ball
    b_c = H * c.b if claim_b is None else claim_b    # the constant part b_hat estimates: horizontal
    th = ca.tanh(e["s1"])
    rate = ca.substitute(ca.substitute(e["b_hat_dot"] if law is None else law, lam_b, ca.DM(1)), bh, bh_s)
    rho = _claim_gate(e["s1"], gate, floor)
    rate = _with_gate(rate, ck, gate, floor)
    gated = (f", gated at b_hat_gate = {gate:g} m/s: V = Gamma(V1T) + ||b_c - b_hat||^2/(2 lambda_b), "
             "Gamma' = rho = r/sqrt(r^2 + 2 V1T)") if gate else ""
    if gate and floor:
        gated = (f", gated at b_hat_gate = {gate:g} m/s with the floor b_hat_gate_floor = rho_min = {floor:g}: V = "
                 "Gamma_f(V1T) + ||b_c - b_hat||^2/(2 lambda_b), Gamma_f = rho_min V1T + (1 - rho_min) Gamma, Gamma_f' "
                 "= rho = rho_min + (1 - rho_min) r/sqrt(r^2 + 2 V1T)")
    return ck.inequality("21, 15 (variant lambda_b" + (", b_hat_gate" + _floor_tag(floor) + ")" if gate else ")"),
                         "with f_d - b_hat and b_hat' = lambda_b rho proj(H tanh s1, "
                         "b_hat), H = diag(1, 1, 0): rho tanh(s1)^T (b - b_hat) - (b - b_hat)^T b_hat'/lambda_b <= 0 "
                         "for a constant horizontal b, ||b|| <= b_hat_bound" + gated,
                         rho * ca.dot(th, b_c - bh_s) - ca.dot(b_c - bh_s, rate), ca.DM(0),
                         "The law's own b_hat' with b_hat = 2 H d in [-1, 1]^2 x {0} (across the projection's "
                         "ball, radius b_hat_bound = 1) and b the sampled H b, ||b|| < um1 = 1: Lemma 1 p2 for "
                         "the projection (6)-(8).  So V1T + ||b_c - b_hat||^2/(2 lambda_b) sees only the varying "
                         "part b - b_c, and (21) needs um1 > ||b - b_c|| instead of um1 > ||b||.  A vertical "
                         "constant part stays with um1 and the mass estimate (38), which integrates s1_z "
                         "already (b_hat_z' = 0 at b_hat_z = 0: the projection's correction is along b_hat); "
                         "the recovery supervisor freezes b_hat while F saturates, which keeps b_hat in its "
                         "ball and V1T's extra term constant over those steps.  With the gate, Gamma(V1T) = "
                         "r^2 (sqrt(1 + 2 V1T/r^2) - 1) is radially unbounded and Gamma' = rho in (0, 1] "
                         "(entry 'gate'): Gamma(V1T)' = rho V1T', every term of the paper's V1T' scaled by "
                         "rho, the coupling rho tanh(s1)^T s2 bounded as tanh(s1)^T s2 is.  Not covered by this "
                         "entry: with the paper's (38) (theta_gate = 0) the mass estimate cancels its cross term "
                         "against the unscaled V1T', so with the gate (rho - 1) theta_tilde Upsilon remains in V', "
                         "without a sign outside the layer while theta_tilde != 0; the entry certifies the b_hat "
                         "terms only.  With theta_gate = 1, (38) times rho, the whole V' is certified (entries "
                         "'21, 38 (variant lambda_b, b_hat_gate, theta_gate)' and '39 (variant ...)').")


def gate_range(ck, gate=GATE, floor=0.0):
    """0 < rho <= 1 for the integral action's gate rho = r/sqrt(r^2 + 2 V1T) (b_hat_gate = r); with the floor
    b_hat_gate_floor = ``floor`` = rho_min > 0, rho_min <= rho <= 1 (the law's own gate, with its floor)."""
    rho = _with_gate(b_hat_gate(ck.ctx.e["s1"], ck.ctx.P), ck, gate, floor)
    if floor:
        return ck.inequality("13, 15 (variant lambda_b, gate, b_hat_gate_floor)", f"the floored gate rho of b_hat' "
                             f"(b_hat_gate = {gate:g} m/s, b_hat_gate_floor = {floor:g}) lies in [rho_min, 1]: "
                             "|rho - (1 + rho_min)/2| <= (1 - rho_min)/2",
                             ca.fabs(rho - (1 + floor) / 2) - (1 - floor) / 2, ca.DM(0),
                             "Gamma_f' = rho >= rho_min > 0: Gamma_f(V) >= rho_min V grows at least linearly "
                             "(V radially unbounded, the estimates learn at least rho_min of their rate however "
                             "large V1T is), and rho <= 1 keeps the coupling term rho tanh(s1)^T s2 within the "
                             "paper's bound.  On the law's own gate: a floor the law ignores fails the lower "
                             "edge wherever r/sqrt(r^2 + 2 V1T) < rho_min.")
    return ck.inequality("13, 15 (variant lambda_b, gate)", f"the gate rho of b_hat' (b_hat_gate = {gate:g} m/s) "
                         "lies in (0, 1]: |rho - 1/2| <= 1/2 and rho > 0", ca.fabs(rho - 0.5) - 0.5 + ca.if_else(rho > 0, 0, 1),
                         ca.DM(0), "Gamma' = rho > 0 keeps Gamma increasing (V radially unbounded) and rho <= 1 "
                         "keeps the coupling term rho tanh(s1)^T s2 within the paper's bound.")


# the variants the gated argument does not need, at 0 in it (each has entries of its own, and a term bounded by a
# constant, entry 'Thm 1 (variant)'): so the gate's entries check the gate on a law with them on too
OTHER_VARIANTS = tuple(n for n in VARIANT_FIELDS if n != "lambda_b")


def _gate_law(expr, ck, gate, theta_gate, floor=0.0):
    """expr with lambda_b = 1, b_hat_gate = gate, theta_gate = theta_gate, b_hat_gate_floor = floor, b_hat = 2 H d
    (horizontal, in [-1, 1]^2 x {0}: inside, across and outside its ball of radius b_hat_bound = 1) and the other
    variants (OTHER_VARIANTS: leaks, projection bounds, dead-zones) at 0."""
    c = ck.ctx
    names = ("lambda_b", "b_hat_gate", "theta_gate", "b_hat_gate_floor") + OTHER_VARIANTS
    syms = ca.vertcat(*[c.par[PAR.index(n)] for n in names], c.c["b_hat"])
    return ca.substitute(expr, syms, ca.vertcat(1.0, gate, theta_gate, floor, ca.DM.zeros(len(OTHER_VARIANTS)),
                                                2 * ca.DM([1, 1, 0]) * c.d))


def complete_gate(ck, gate=GATE, theta_gate=1.0, floor=0.0):
    """The gated integral action's complete Lyapunov argument (variant theta_gate = 1: (38) times the same
    rho as b_hat'), on the law's own closed loop: V1 = Gamma(V1T) + kappa1^2/(2 lambda1) +
    theta_tilde^2/(2 lambda_theta) + ||b_c - b_hat||^2/(2 lambda_b), Gamma(v) = r^2 (sqrt(1 + 2 v/r^2) - 1),
    differentiated exactly; and V = V1 + V2T (22) + mu1_tilde^2/(2 lambda_mu1).  ``theta_gate`` is the value
    substituted into the law (a test mutates the law instead: Context.mutate_law("theta_gate", 0) flies (38)
    ungated, which the first entry must refuse).  ``floor`` = rho_min > 0 (b_hat_gate_floor): the same
    argument with Gamma_f(v) = rho_min v + (1 - rho_min) Gamma(v) for Gamma and its derivative rho_min + (1 -
    rho_min) rho for rho, both rates floored (entries named '..., b_hat_gate_floor)')."""
    c, e, P = ck.ctx, ck.ctx.e, ck.ctx.P
    tag = _floor_tag(floor)
    premises, keep = _premises()
    t = steps_t.terms(c)
    th, s2, A = t["th"], e["s2"], t["A"]
    H = ca.DM([1, 1, 0])
    b_c, b_v = H * c.b, (1 - H) * c.b          # the constant horizontal part b_hat estimates, the rest
    r = P["b_hat_gate"]
    # Gamma_f = rho_min V1T + (1 - rho_min) Gamma (Gamma at rho_min = 0), differentiated exactly below
    Gamma = floor * V1T(e["s1"]) + (1 - floor) * r ** 2 * (ca.sqrt(1 + 2 * V1T(e["s1"]) / r ** 2) - 1)
    bt = b_c - c.c["b_hat"]
    V1 = (Gamma + c.c["kappa1"] ** 2 / (2 * P["lambda1"]) + c.theta_tilde ** 2 / (2 * P["lambda_theta"])
          + ca.dot(bt, bt) / (2 * P["lambda_b"]))
    dV1 = c.D(V1)
    rho = floor + (1 - floor) * r / ca.sqrt(r ** 2 + 2 * V1T(e["s1"]))    # Gamma_f', the claim's own (not the law's)
    # V1' with every cross term gone: the s1 terms of (14)-(17) times rho, Young's steps (18)-(21) not yet taken
    rest = rho * (-P["k2"] * t["nth"] ** 2 - P["um1"] * t["nth"] + ca.norm_2(b_v) * t["nth"]
                  + ca.dot(th, s2 + t["F_tilde"]))

    def law(expr):
        return _gate_law(expr, ck, gate, theta_gate, floor)
    floored = (f"  With the floor rho_min = b_hat_gate_floor = {floor:g}: Gamma_f = rho_min V1T + (1 - rho_min) Gamma "
               "for Gamma and rho = Gamma_f' = rho_min + (1 - rho_min) r/sqrt(r^2 + 2 V1T) in [rho_min, 1] on both "
               "rates; a law that floors one rate and not the other keeps (rho_f - rho) times that cross term.") \
        if floor else ""
    E1 = keep(ck.inequality(
        "21, 38 (variant lambda_b, b_hat_gate, theta_gate" + tag + ")",
        "with theta_bar_hat' = lambda_theta rho proj(Upsilon, theta_bar_hat) and b_hat' = lambda_b rho proj(H tanh "
        f"s1, b_hat), rho = r/sqrt(r^2 + 2 V1T) (r = b_hat_gate = {gate:g} m/s): V1 = Gamma(V1T) + kappa1^2/(2 "
        "lambda1) + theta_tilde^2/(2 lambda_theta) + ||b_c - b_hat||^2/(2 lambda_b) has V1' <= rho [-k2 ||tanh s1||^2 "
        "- (um1 - ||b_v||) ||tanh s1|| + tanh(s1)^T (s2 + F_tilde)]: no theta_tilde or b_c - b_hat term left",
        law(dV1), law(rest),
        "V1' exactly along the law's closed loop; b = b_c + b_v with b_c = H b (constant, horizontal, ||b_c|| <= "
        "b_hat_bound = 1) and b_v its vertical part; lambda_b = 1, b_hat = 2 H d.  Gamma' = rho, so Gamma(V1T)' = "
        "rho tanh(s1)^T s1' (14): rho theta_tilde Upsilon (38) meets -theta_tilde theta_bar_hat'/lambda_theta = "
        "-rho theta_tilde proj(Upsilon), and rho tanh(s1)^T (b_c - b_hat) meets -(b_c - b_hat)^T b_hat'/lambda_b = "
        "-rho (b_c - b_hat)^T proj(H tanh s1): each rho times Lemma 1 p2's sign (<= 0, 0 inside the balls).  "
        "rho (-tanh(s1)^T Phi1) + kappa1 kappa1'/lambda1 = -um1 ||tanh s1|| (rho ||tanh s1|| + kappa1 sigma1)/"
        "sqrt(||tanh s1||^2 + (kappa1 sigma1)^2) <= -rho um1 ||tanh s1|| (15)-(17), 0 < rho <= 1 (entry 'gate').  "
        "The bound is tight (only these two steps and tanh(s1)^T b_v <= ||b_v|| ||tanh s1|| give room), so a law "
        "that leaves (38) ungated under the gate, whose V1' keeps (rho - 1) theta_tilde Upsilon, fails it.  "
        "(18)-(21) then bound the bracket as for the paper's law, times rho." + floored))
    yield E1
    dV2 = steps_t.v_dots(c, t)[1]
    mu = mu1_constant(c.params)
    # (35) for the variant: s1' holds -b_hat (a_bar ||b_hat||, ||b_hat|| <= sqrt 2 here) and s2' holds +b_hat'
    # (||b_hat'|| <= lambda_b ||H tanh s1|| <= sqrt 2): mu1 + (a_bar + 1) sqrt 2
    mu1 = mu["mu1"] + (mu["a_bar"] + 1) * 2 ** 0.5
    VT_dot = dV1 + dV2 - (mu1 - c.c["mu1_hat"]) * e["mu1_hat_dot"] / P["lambda_mu1"]
    rhs39 = rest - P["k3"] * ca.dot(s2, s2) - P["epsilon"] * t["ns2"] + ca.fmax(ca.dot(s2, A @ s2), 0)
    E2 = keep(ck.inequality(
        "39 (variant lambda_b, b_hat_gate, theta_gate" + tag + ")",
        "V = V1 + V2T + mu1_tilde^2/(2 lambda_mu1) of the gated law has V' <= rho [-k2 ||tanh s1||^2 - (um1 - "
        "||b_v||) ||tanh s1|| + tanh(s1)^T (s2 + F_tilde)] - k3 ||s2||^2 - epsilon ||s2|| + max(s2^T A s2, 0)",
        law(VT_dot), law(rhs39),
        f"The whole V' of the gated law, exactly, with mu1 = {mu1:.4g}: (35) at its sup on the sampler's domain "
        f"({mu['mu1']:.4g}) plus a_bar sup||b_hat|| and sup||b_hat'|| (b_hat enters s1', b_hat' enters s2').  V2T "
        "(22) and the mu1 term (36)-(37) are the paper's, unscaled: the gate scales only V1T's terms.  "
        "max(s2^T A s2, 0), A = k2 h(s1) + phi1 + k1 I, is the term the step (33) bounds linearly, which fails "
        "for the paper's law as well ('39 (quadratic term put back)'); with it, every term but rho tanh(s1)^T "
        "(s2 + F_tilde) (Young's (21): rho d ||tanh s1||^2 + ||s2||^2/(4 d2), the q_tilde term mu2 ||q_tilde||^2 "
        "of (40), which the attitude's V_R takes in (54)) is <= 0." + floored))
    yield E2
    # Lemma 1 p1 for the law's gated (38): the Lyapunov entries hold for a rate without its projection too (the
    # cross term then cancels exactly), but theta_hat = theta0 + theta_bar_hat must stay > 0 for T (63)
    i = XC.index("theta_bar_hat")
    th = c.c["theta_bar_hat"]
    edge = ca.if_else(th < 0, -1, 1) * (P["proj_B"] + P["proj_eps"])
    E3 = keep(ck.inequality(
        "6-8 p1, 38 (variant theta_gate" + tag + ")", "at |theta_bar_hat| = B + eps the law's gated theta_bar_hat' points "
        "inward (theta_bar_hat theta_bar_hat' <= 0): theta_hat stays in theta0 + [-(B + eps), B + eps], > 0",
        law(edge * ca.substitute(e["xc_dot"][i], th, edge)), ca.DM(0),
        "On the law's own rate with the gate on (theta_gate = 1, r = b_hat_gate), at the edge of the sampled sign: "
        "rho > 0 times proj (6)-(8) keeps p1.  The entries on V1', V' hold for a gated rate without the projection "
        "as well (its cross term cancels exactly), which would let theta_hat reach 0, where T (63) is not defined."))
    yield E3
    yield _conclusion(ck, "Thm 1 (variant lambda_b, b_hat_gate, theta_gate" + tag + ")", "with the gate"
                      + (f" (floor rho_min = {floor:g}, Gamma_f for Gamma)" if floor else "") + " on b_hat' and (38), "
                      "V = Gamma(V1T) + kappa1^2/(2 lambda1) + V2T + theta_tilde^2/(2 lambda_theta) + mu1_tilde^2/"
                      "(2 lambda_mu1) + ||b_c - b_hat||^2/(2 lambda_b) is a Lyapunov function of the translational "
                      "loop as V_T (36) is of the paper's", premises + [gate_range(ck, gate, floor)],
                      "By the entries above: V is positive definite and radially unbounded (Gamma(0) = 0, Gamma' = "
                      "rho > 0, Gamma(v) ~ r sqrt(2 v) for v >> r^2), and V' is the paper's "
                      "(39) with its s1 terms times rho in (0, 1] and ||b|| replaced by the non-constant part "
                      "||b_v||: the paper's conclusions (as far as (33), (39) hold for its own law) carry over, "
                      "the decrease in s1 slowed by rho while V1T is large.  With theta_gate = 0 the entry on V1' "
                      "fails: (38) ungated leaves (rho - 1) theta_tilde Upsilon.")


OWN_GATE = "21, 38 (variant of --params: its own lambda_b, b_hat_gate, theta_gate)"


def own_gate(ck):
    """The entry on V1' of complete_gate for the checked parameters' own law (``verify --params``): their lambda_b,
    b_hat_gate = r, theta_gate and b_hat_gate_floor = rho_min in the law, the other variants at 0 (each has entries
    of its own), b_hat and b as the sampler draws them for these parameters (b_hat = 0 while lambda_b = 0).  The
    claim: V1 = Gamma_f(V1T) + kappa1^2/(2 lambda1) + theta_tilde^2/(2 lambda_theta) (+ ||b_c - b_hat||^2/(2
    lambda_b) where lambda_b > 0, b_c the horizontal part of b within b_hat's ball) has V1' <= rho [-k2 ||tanh
    s1||^2 - (um1 - ||b_v||) ||tanh s1|| + tanh(s1)^T (s2 + F_tilde)], b_v = b - b_c, rho = Gamma_f' the
    verifier's own (1 where the law has no gate acting: r = 0, or lambda_b = theta_gate = 0).  For the paper's
    law (every variant 0) it is (21) before Young's steps; for the gated b_hat with (38) ungated (theta_gate =
    0, for_vehicle's default) (rho - 1) theta_tilde Upsilon is left in V1' and the entry is violated."""
    c, e, P, p = ck.ctx, ck.ctx.e, ck.ctx.P, ck.ctx.params
    lam_b, r, tg, floor = (float(p.lambda_b), float(p.b_hat_gate), float(p.theta_gate), float(p.b_hat_gate_floor))
    gated = r > 0 and (lam_b > 0 or tg > 0)          # the gate acts on a rate of the law
    t = steps_t.terms(c)
    th, s2 = t["th"], e["s2"]
    H = ca.DM([1, 1, 0])
    hb = H * c.b
    B = P["b_hat_bound"]
    # the constant part b_hat estimates: horizontal and within its ball (Lemma 1 p2's domain); none without b_hat'
    b_c = hb * ca.fmin(1, B / ca.fmax(ca.norm_2(hb), 1e-300)) if lam_b > 0 else ca.DM.zeros(3)
    b_v = c.b - b_c
    v1t = V1T(e["s1"])
    Gamma = floor * v1t + (1 - floor) * r ** 2 * (ca.sqrt(1 + 2 * v1t / r ** 2) - 1) if gated else v1t
    rho = floor + (1 - floor) * r / ca.sqrt(r ** 2 + 2 * v1t) if gated else ca.DM(1)
    V1 = Gamma + c.c["kappa1"] ** 2 / (2 * P["lambda1"]) + c.theta_tilde ** 2 / (2 * P["lambda_theta"])
    if lam_b > 0:
        bt = b_c - c.c["b_hat"]
        V1 += ca.dot(bt, bt) / (2 * P["lambda_b"])
    rest = rho * (-P["k2"] * t["nth"] ** 2 - P["um1"] * t["nth"] + ca.norm_2(b_v) * t["nth"] + ca.dot(th, s2 + t["F_tilde"]))
    names = ("lambda_b", "b_hat_gate", "theta_gate", "b_hat_gate_floor") + OTHER_VARIANTS
    syms = ca.vertcat(*[c.par[PAR.index(n)] for n in names])
    vals = ca.vertcat(lam_b, r, tg, floor, ca.DM.zeros(len(OTHER_VARIANTS)))

    def law(expr):
        return ca.substitute(expr, syms, vals)
    own = f"lambda_b = {lam_b:.4g}, b_hat_gate = {r:.4g} m/s, theta_gate = {tg:g}, b_hat_gate_floor = {floor:g}"
    if not gated:
        why = ("No gate acts (b_hat_gate = 0, or no b_hat' and theta_gate = 0): rho = 1, V1 without Gamma; with "
               "lambda_b = 0 (no integral action) b_hat = 0, b_v = b and this is the paper's (21) before Young's steps.")
    elif tg == 1:
        why = ("b_hat' and (38) are gated by the same rho (theta_gate = 1): both cross terms cancel (Lemma 1 p2), "
               "as in '21, 38 (variant lambda_b, b_hat_gate, theta_gate)'.")
    else:
        why = (f"theta_gate = {tg:g} with the gate on: (38) is not gated by b_hat's rho, so its cross term cancels "
               "against the unscaled V1T' and (rho - 1) theta_tilde Upsilon is left uncancelled in V1' (no sign "
               "outside Phi1's layer while theta_tilde != 0): this law's whole V' has no certified Lyapunov function.")
    return ck.inequality(OWN_GATE, "the checked parameters' own law (" + own + "): V1 = Gamma_f(V1T) + kappa1^2/(2 "
                         "lambda1) + theta_tilde^2/(2 lambda_theta) + ||b_c - b_hat||^2/(2 lambda_b) has V1' <= rho "
                         "[-k2 ||tanh s1||^2 - (um1 - ||b_v||) ||tanh s1|| + tanh(s1)^T (s2 + F_tilde)]",
                         law(c.D(V1)), law(rest),
                         why + "  V1' exactly along the law's closed loop with these parameters' own gate values, the "
                         "other variants (leaks, bounds, dead-zones, drag) at 0 (each has entries of its own); b_c = "
                         "the horizontal part of b within b_hat_bound, b_v = b - b_c; rho = Gamma_f' the verifier's own.")


DEAD_ZONE_PROVED = 1.21        # > DEAD_ZONE_BOUND = (1 + sqrt 2)/2 = 1.2071: the box proof needs a margin
BOUNDS = {"mu1_hat": 1.0, "vartheta1_hat": 0.5, "vartheta2_hat": 0.3}   # the projections' bounds checked here


def bounded_estimates(ck, law=None):
    """The projections of mu1_hat, vartheta1_hat, vartheta2_hat onto [0, bound] and the dead-zones of
    (37), (46)-(47) (params/variants.py), on the law's own rates ``law`` (default: xc_dot of the
    context; a test passes a wrong law to see the entries fail).  Each estimate is drawn uniformly
    in [0, bound] (from the sampled d), its true bound in [0, bound/1.1] (Lemma 1 p2's domain)."""
    c = ck.ctx
    P = c.P
    premises, keep = _premises()
    xc_dot = c.e["xc_dot"] if law is None else law
    sym = {n: c.par[PAR.index(n)] for n in ("mu1_hat_bound", "vartheta1_hat_bound", "vartheta2_hat_bound",
                                           "s2_dead_zone", "Omega_dead_zone", "mu1_leak", "vartheta1_leak",
                                           "vartheta2_leak")}
    leaks = {n: getattr(robust_adaptation(c.params), n) for n in ("mu1_leak", "vartheta1_leak", "vartheta2_leak")}

    def with_(expr, **vals):
        names = list(vals)
        return ca.substitute(expr, ca.vertcat(*[sym[n] for n in names]), ca.vertcat(*[vals[n] for n in names]))

    small = witness.small_error_points(c, ck.sampler)     # where the dead-zones act and Phi2's layer turns
    pt = {"points": small, "label": witness.SMALL_ERRORS}
    s2n = ca.norm_2(c.e["s2"])
    On = ca.norm_2(c.e["Omega"])
    otn = ca.norm_2(c.e["omega_tilde"])
    rows = (("37", "mu1_hat", "mu1_hat_bound", "lambda_mu1", "mu1_leak", "s2_dead_zone", s2n, 1, c.k[4]),
            ("46", "vartheta1_hat", "vartheta1_hat_bound", "lambda_vartheta1", "vartheta1_leak", "Omega_dead_zone",
             On, 1, c.k[2]),
            ("47", "vartheta2_hat", "vartheta2_hat_bound", "lambda_vartheta2", "vartheta2_leak", "Omega_dead_zone",
             On, otn, c.k[3]))
    for i, (eq, est, bname, lam, leak, dz, x, factor, true) in enumerate(rows):
        hat = c.c[est]
        rate = xc_dot[XC.index(est)]
        bound = BOUNDS[est]
        B = bound / 1.1
        hat_s = bound * (c.d[i] + 0.5)                   # uniform in [0, bound]
        true_s = B * (c.d[(i + 1) % 3] + 0.5)            # uniform in [0, B]
        # every variant of the rate on: leak, dead-zone at a third of the noise norm's sample, projection
        on = {bname: bound, leak: leaks[leak], dz: x / 3}
        yield keep(ck.inequality(f"{eq}, 6-8 (variant {bname}, p1)", f"at {est} = {bname} the rate is <= 0, with the "
                            "leak and the dead-zone on as well: the estimate never exceeds its bound",
                            ca.substitute(with_(rate, **on), hat, ca.DM(bound)), ca.DM(0),
                            f"The law's own rate at the edge B + eps = {bname} (B = {bname}/1.1, eps = B/10) of the "
                            "projection (6)-(8): at the edge varpi1 = (eps^2 + 2 eps B)^(n+1), so hat proj <= hat "
                            "Upsilon (1 - hat^2/B^2) <= 0 (Lemma 1 p1).", **pt))
        yield keep(ck.inequality(f"{eq}, 6-8 (variant {bname}, lower edge)", f"at {est} = 0 the rate is >= 0: the "
                            "estimate stays >= 0",
                            -ca.substitute(with_(rate, **on), hat, ca.DM(0)), ca.DM(0),
                            "The paper's rate is a norm, the leak and the projection vanish at 0 (varpi1 = 0 "
                            "inside the ball).", **pt))
        noproj = with_(rate, **{**on, bname: 0})
        yield keep(ck.inequality(f"{eq}, 6-8 (variant {bname}, p2)", f"(true - {est}) (projected rate - rate) >= 0: the "
                            "projection keeps the cancellation of V's cross term (Lemma 1 p2)",
                            ca.substitute(-(true_s - hat) * (with_(rate, **on) - noproj) / P[lam], hat, hat_s),
                            ca.DM(0),
                            f"{est} uniform in [0, {bname}] and its true bound in [0, {bname}/1.1]: where the "
                            "projection acts (hat > B >= true) it subtracts a nonnegative multiple of hat.", **pt))
        # dead-zone: r drawn from 0 to twice the sampled norm, so that points lie inside and outside the ball
        r_s = 2 * (c.d[i] + 0.5) * x
        paper = with_(rate, **{bname: 0, leak: 0, dz: 0})
        zoned = with_(rate, **{bname: 0, leak: 0, dz: r_s})
        yield keep(ck.inequality(f"{eq} (variant {dz})", f"the dead-zone adds (true - {est}) (1 - D) x <= |true - {est}| "
                            f"{DEAD_ZONE_PROVED} r{' ||omega_tilde||' if est == 'vartheta2_hat' else ''} to V' "
                            "(x the norm it watches)",
                            (paper - zoned) / P[lam], DEAD_ZONE_PROVED * r_s * factor,
                            f"V has (true - {est})^2/(2 {lam}); the paper's rate cancels the cross term, the zoned "
                            "rate leaves (true - hat) (1 - D) x, bounded by the sup of (1 - D(x, r)) x = "
                            f"{DEAD_ZONE_BOUND:.5g} r (the box proof below).  With the estimate bounded (the "
                            "projection) V' <= -W + c: ultimate boundedness.", **pt))
        yield keep(ck.inequality(f"{eq} (variant {dz}, sign)", "the zoned rate lies between 0 and the paper's "
                            "(0 <= D <= 1: the dead-zone only slows the adaptation)",
                            ca.fabs(zoned - paper / 2), paper / 2 * (1 + 1e-12),
                            "D = u^2/(u^2 + r^2) in [0, 1]; the paper's rate is >= 0.", **pt))
        inside = with_(rate, **{bname: 0, leak: 0, dz: 1e9})
        yield keep(ck.identity(f"{eq} (variant {dz}, off inside)", f"with the norm inside the ball the rate of {est} is 0",
                          inside, ca.DM(0), "r = 1e9 above every sampled norm: u = 0, D = 0 exactly.", mp=False))
    # the box proof below is at r = 1: it covers every r only if D(x, r) = D(x/r, 1), which is checked on the law's
    # dead_zone (a radius entering otherwise, e.g. r for r^2, would pass the box at r = 1)
    xs = ca.norm_2(c.e["s2"]) * 10 ** (6 * c.d[0])
    rs = 10 ** (6 * c.d[1])
    yield keep(ck.identity("37, 46-47 (variant dead-zones, scale)", "D(x, r) = D(x/r, 1) for x, r > 0 (the dead-zone "
                           "depends on x/r only, so the box at r = 1 covers every radius)", dead_zone(xs, rs),
                           dead_zone(xs / rs, ca.DM(1)), "x = ||s2|| 10^(6 d1), r = 10^(6 d2) (d the sampled torque): "
                           "x/r across many decades either side of 1."))
    # C^1 across x = r, as model.projection.dead_zone states: one-sided values and slopes (times r) at r (1 +- h)
    ts, rr = ca.SX.sym("ts"), ca.SX.sym("rr")
    D = ca.Function("D", [ts, rr], [dead_zone(ts, rr), rr * ca.jacobian(dead_zone(ts, rr), ts)])
    h = 1e-12
    above, below = D(rs * (1 + h), rs), D(rs * (1 - h), rs)
    yield ck.identity("37, 46-47 (variant dead-zones, C1)", "D(x, r) and its slope are continuous across x = r "
                      "(the dead-zone is C^1: D = 0 and dD/dx = 0 on both sides)", ca.vertcat(*above),
                      ca.vertcat(*below), "One-sided values and r dD/dx at x = r (1 +- 1e-12), r = 10^(6 d2) from the "
                      "sampled torque, on the law's dead_zone (a continuity check, not an identity: no 113-bit "
                      "evaluation).  A switch (D = 1 beyond r) or u/(u + r) breaks it: the rates (37), (46)-(47) "
                      "would jump or kink where the noise ball ends.", mp=False)
    t = ca.SX.sym("t")
    yield keep(ck.proof("37, 46-47 (variant dead-zones, box)", f"(1 - D(t, 1)) t <= {DEAD_ZONE_PROVED} for t in [0, 50] "
                   "(t = x/r; D(x, r) = D(x/r, 1))", (1 - dead_zone(t, ca.DM(1))) * t, DEAD_ZONE_PROVED, [t],
                   [(0.0, 50.0)], note="The law's dead_zone itself.  Beyond t = 50, (1 - D) t = t/((t - 1)^2 + 1) "
                   "< 1/40.  The sup is (1 + sqrt 2)/2, at t = sqrt 2."))
    yield _conclusion(ck, "Thm 1 (variant projections, dead-zones)", "the projections keep V's sign; the dead-zones "
                      "change the bound on V' by a constant", premises,
                      "By the entries above: each projected estimate stays in [0, bound] (p1, lower edge) and the "
                      "cross term of V_T (36), V_R (50) keeps its sign (p2) while the true bound is <= bound/1.1, so "
                      "the paper's argument is unchanged there; each dead-zone adds at most |true - hat| 1.21 r "
                      "(x ||omega_tilde|| for vartheta2) to V', bounded when the estimate is (projection or "
                      "leak): V' <= -W + c, ultimate boundedness in a set that shrinks to the paper's as r -> 0.")
