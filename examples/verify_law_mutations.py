"""Plausible bugs in the variants' laws (a sign, a factor, a missing term, an axis, a term of the wrong
estimate, a variant's term dropped), each put into the law's own function in tpv_sym/model/ (every
module that imported it sees the mutated one), and every closed-loop group of `tpv-sym verify` (and the
box group, which reads the same functions) run on a law with every variant on: a mutation is refused
when an entry that holds for the law stops holding.

    python examples/verify_law_mutations.py [--samples 150] [--seed 0] [NAME ...]

Prints one row per mutation (refused or not, the entries that stopped holding) and the count.  A
mutation that makes no claim false (the law changes, each claim about it stays true) is marked
``valid`` in MUTATIONS and counted apart: refusing it would be a false verdict.  The table and the
counts are in tpv_sym/verify/README.md ("The verifier against an adversary").
"""
import argparse
import contextlib
import sys
from pathlib import Path

import casadi as ca

sys.path.insert(0, str(Path(__file__).resolve().parent))
import verify_mutations  # noqa: E402
from verify_mutations import variant_law  # noqa: E402

from tpv_sym import verify  # noqa: E402
from tpv_sym.errors import ParameterError  # noqa: E402
from tpv_sym.layout import PAR, XC  # noqa: E402
from tpv_sym.model import attitude, extraction, projection, sampled, translational  # noqa: E402
from tpv_sym.model.closed_loop import controller_expressions  # noqa: E402
from tpv_sym.model.plant import ZHAT  # noqa: E402

H = translational.HORIZONTAL


def _kappa1_dot(change):
    """kappa1' (17) with its leak term L = lambda1 um1 kappa1_leak (kappa1_target - kappa1) replaced by change(L, P, kappa1)."""
    orig = translational.kappa1_dot

    def f(s1_, kappa1, P):
        leak = P["lambda1"] * P["um1"] * P["kappa1_leak"] * (P["kappa1_target"] - kappa1)
        return orig(s1_, kappa1, P) - leak + change(leak, P, kappa1)
    return f


def _kappa2_dot(change):
    orig = translational.kappa2_dot

    def f(s2_, kappa2, mu1_hat, P):
        leak = P["lambda2"] * translational.um2(mu1_hat, P) * P["kappa2_leak"] * (P["kappa2_target"] - kappa2)
        return orig(s2_, kappa2, mu1_hat, P) - leak + change(leak, P, kappa2, mu1_hat)
    return f


def _mu1_hat_dot(body):
    """(37) with its variant terms rebuilt by body(n2, P, mu1_hat) (the unmutated body is the law's)."""
    def f(s2_, P, mu1_hat=0):
        return body(ca.norm_2(s2_), P, mu1_hat)
    return f


def _mu1_law(n2, P, mu, dz=None, leak_sign=-1, proj=None):
    dz = projection.dead_zone(n2, P["s2_dead_zone"]) if dz is None else dz
    ups = dz * n2 + leak_sign * P["mu1_leak"] * mu
    return P["lambda_mu1"] * (proj or projection.proj_bounded)(ups, mu, P["mu1_hat_bound"], P["proj_n"])


def _b_hat_dot(body):
    def f(s1_, b_hat, P):
        B = P["b_hat_bound"]
        return P["lambda_b"] * translational.b_hat_gate(s1_, P) * body(s1_, b_hat, B, P)
    return f


def _attitude_rates(rates):
    """attitude_law with (46)-(47) rebuilt by rates(out, v1, v2, P) -> (v1', v2')."""
    orig = attitude.attitude_law

    def f(Q, omega, Q_d, omega_d, v1, v2, P):
        out = orig(Q, omega, Q_d, omega_d, v1, v2, P)
        out["vartheta1_hat_dot"], out["vartheta2_hat_dot"] = rates(out, v1, v2, P)
        return out
    return f


def _rates(out, v1, v2, P, dz_norm=None, leak1=None, est2=None, bound1=None):
    """The law's (46)-(47) with one part replaceable (the default arguments give the law itself)."""
    nO, nw = ca.norm_2(out["Omega"]), ca.norm_2(out["omega_tilde"])
    dz = projection.dead_zone(nO if dz_norm is None else dz_norm, P["Omega_dead_zone"])
    pb = projection.proj_bounded
    r1 = P["lambda_vartheta1"] * pb(dz * nO - (P["vartheta1_leak"] * v1 if leak1 is None else leak1), v1,
                                    P["vartheta1_hat_bound"] if bound1 is None else bound1, P["proj_n"])
    r2 = P["lambda_vartheta2"] * pb(dz * nw * nO - P["vartheta2_leak"] * (v2 if est2 is None else est2), v2,
                                    P["vartheta2_hat_bound"], P["proj_n"])
    return r1, r2


def _proj_bounded(B_of, eps_of=lambda B: B / 10):
    def f(Upsilon, estimate, bound, n):
        on = bound > 0
        B = B_of(ca.if_else(on, bound, 1))
        return ca.if_else(on, projection.proj(Upsilon, estimate, B, eps_of(B), B / 10, n), Upsilon)
    return f


def _proj_exponent_n(Upsilon, theta_hat, B, eps, delta, n):
    tt, ty = ca.dot(theta_hat, theta_hat), ca.dot(theta_hat, Upsilon)
    varpi1 = ca.fmax(tt - B**2, 0) ** n                              # (7) with the exponent n, not n + 1
    varpi2 = ty + ca.sqrt(ty**2 + delta**2)
    return Upsilon - varpi1 * varpi2 / (2 * (eps**2 + 2 * eps * B) ** (n + 1) * B**2) * theta_hat


def _dead_zone(D):
    def f(x, r):
        on = r > 0
        return ca.if_else(on, D(ca.fmax(x - r, 0), ca.if_else(on, r, 1), x), 1)
    return f


def _clip_first(x, xc, ref, par, Ts):
    """The sampled step with theta_bar_hat clipped before the Euler step instead of after it."""
    thrust, torque, xc_next, health, tel = _SAMPLED(x, xc, ref, par, Ts)
    P = PAR.split(par)
    i = XC.index("theta_bar_hat")
    rate = controller_expressions(x, xc, ref, par)["xc_dot"][i]
    first = projection.clip_to_band(xc[i], P["proj_B"], P["proj_eps"], P["theta_clip"]) + Ts * rate
    return thrust, torque, ca.vertcat(xc_next[:i], first, xc_next[i + 1:]), health, tel


def _clip(body):
    def f(theta_hat, B, eps, on):
        return ca.if_else(on > 0, body(theta_hat, B, eps), theta_hat)
    return f


T = translational
_F_D, _K1, _SAMPLED = T.f_d, T.kappa1_dot, sampled.sampled_expressions
_RHO = T.b_hat_gate


def _theta_factor(f):
    """theta_gate_factor with rho replaced by f(rho): 1 + theta_gate (f(rho) - 1)."""
    return lambda s1_, P: 1 + P["theta_gate"] * (f(_RHO(s1_, P)) - 1)


def _theta_rate(gated):
    """(38) with its gated part rebuilt: lambda_theta [(1 - theta_gate) proj(Upsilon) + theta_gate gated(rho,
    Upsilon, proj)] (gated = rho proj(Upsilon) is the law)."""
    def f(thrust, s1_, R, th, P):
        ups = -thrust * ca.dot(ca.tanh(s1_), R.T @ ZHAT)

        def pr(u):
            return projection.proj(u, th, P["proj_B"], P["proj_eps"], P["proj_delta"], P["proj_n"])
        return P["lambda_theta"] * ((1 - P["theta_gate"]) * pr(ups) + P["theta_gate"] * gated(_RHO(s1_, P), ups, pr))
    return f


def _guarded(orig, norm, radius):
    """orig returning 0 where the norm of norm(args) is below radius: a guard against 0/0 that changes the law
    only near its target."""
    def f(*args):
        out = orig(*args)
        return ca.if_else(ca.norm_2(norm(args)) < radius, 0 * out, out)
    return f


def _K1_PAPER(s1_, kappa1, P):
    """The paper's part of the law's kappa1' (17): the leak at 0."""
    return _K1(s1_, kappa1, {**P, "kappa1_leak": 0 * P["kappa1_leak"]})
# name: (module, attribute, replacement, valid); valid: the mutated law keeps every claim true (see docstring)
MUTATIONS = {
    # ---- kappa leaks (17), (31)
    "kappa1 leak: sign flipped": (T, "kappa1_dot", _kappa1_dot(lambda L, P, k: -L), False),
    "kappa1 leak: toward 0, not kappa1(0)": (T, "kappa1_dot", _kappa1_dot(
        lambda L, P, k: -P["lambda1"] * P["um1"] * P["kappa1_leak"] * k), False),
    "kappa1 leak: lambda1 missing": (T, "kappa1_dot", _kappa1_dot(lambda L, P, k: L / P["lambda1"]), False),
    "kappa1 leak: kappa2's target": (T, "kappa1_dot", _kappa1_dot(
        lambda L, P, k: P["lambda1"] * P["um1"] * P["kappa1_leak"] * (P["kappa2_target"] - k)), False),
    "kappa1 leak: dropped": (T, "kappa1_dot", _kappa1_dot(lambda L, P, k: 0 * L), False),
    "kappa2 leak: sign flipped": (T, "kappa2_dot", _kappa2_dot(lambda L, P, k, mu: -L), False),
    "kappa2 leak: um1 for um2": (T, "kappa2_dot", _kappa2_dot(
        lambda L, P, k, mu: P["lambda2"] * P["um1"] * P["kappa2_leak"] * (P["kappa2_target"] - k)), False),
    "kappa2 leak: kappa1's target": (T, "kappa2_dot", _kappa2_dot(
        lambda L, P, k, mu: L / (P["kappa2_target"] - k) * (P["kappa1_target"] - k)), False),
    "kappa2 leak: dropped": (T, "kappa2_dot", _kappa2_dot(lambda L, P, k, mu: 0 * L), False),
    # ---- (37): leak, dead-zone, projection
    "mu1 leak: sign flipped": (T, "mu1_hat_dot", _mu1_hat_dot(lambda n2, P, mu: _mu1_law(n2, P, mu, leak_sign=1)),
                               False),
    "mu1 leak: outside the projection": (T, "mu1_hat_dot", _mu1_hat_dot(
        lambda n2, P, mu: _mu1_law(n2, P, mu, leak_sign=0) - P["lambda_mu1"] * P["mu1_leak"] * mu), True),
    "mu1 dead-zone: on ||s2||^2": (T, "mu1_hat_dot", _mu1_hat_dot(
        lambda n2, P, mu: _mu1_law(n2, P, mu, dz=projection.dead_zone(n2 ** 2, P["s2_dead_zone"]))), False),
    "mu1 dead-zone: dropped": (T, "mu1_hat_dot", _mu1_hat_dot(lambda n2, P, mu: _mu1_law(n2, P, mu, dz=1)), False),
    "mu1 projection: onto [0, 1.1 bound]": (T, "mu1_hat_dot", _mu1_hat_dot(lambda n2, P, mu: _mu1_law(
        n2, P, mu, proj=_proj_bounded(lambda b: b))), False),
    "mu1 projection: dropped": (T, "mu1_hat_dot", _mu1_hat_dot(
        lambda n2, P, mu: _mu1_law(n2, P, mu, proj=lambda u, e, b, n: u)), False),
    # ---- integral action (b_hat', f_d)
    "b_hat: vertical axis integrated too (no H)": (T, "b_hat_dot", _b_hat_dot(
        lambda s1_, bh, B, P: projection.proj(ca.tanh(s1_), bh, B, B / 10, B / 10, P["proj_n"])), False),
    "b_hat: s1 for tanh s1": (T, "b_hat_dot", _b_hat_dot(
        lambda s1_, bh, B, P: projection.proj(H * s1_, bh, B, B / 10, B / 10, P["proj_n"])), False),
    "b_hat: disc 10 % wider": (T, "b_hat_dot", _b_hat_dot(
        lambda s1_, bh, B, P: projection.proj(H * ca.tanh(s1_), bh, 1.1 * B, 0.11 * B, B / 10, P["proj_n"])), False),
    "b_hat: eps = B (disc 2 B)": (T, "b_hat_dot", _b_hat_dot(
        lambda s1_, bh, B, P: projection.proj(H * ca.tanh(s1_), bh, B, B, B / 10, P["proj_n"])), False),
    "b_hat: projection dropped": (T, "b_hat_dot", _b_hat_dot(lambda s1_, bh, B, P: H * ca.tanh(s1_)), False),
    "b_hat: sign flipped": (T, "b_hat_dot", _b_hat_dot(
        lambda s1_, bh, B, P: -projection.proj(H * ca.tanh(s1_), bh, B, B / 10, B / 10, P["proj_n"])), False),
    "f_d: plus b_hat": (T, "f_d", lambda s1_, v, a, k, P, b_hat=0: _F_D(s1_, v, a, k, P, -b_hat), False),
    # ---- (6)-(8) and the bounded projection of (37), (46)-(47)
    "proj: exponent n in (7)": (projection, "proj", _proj_exponent_n, False),
    "proj_bounded: B = bound (edge 1.1 bound)": (projection, "proj_bounded", _proj_bounded(lambda b: b), False),
    "proj_bounded: eps = B": (projection, "proj_bounded", _proj_bounded(lambda b: b / 1.1, lambda B: B), False),
    # ---- dead-zone
    "dead_zone: u = max(x - 2 r, 0)": (projection, "dead_zone", _dead_zone(
        lambda u, r, x: ca.fmax(x - 2 * r, 0) ** 2 / (ca.fmax(x - 2 * r, 0) ** 2 + r ** 2)), False),
    "dead_zone: r for r^2": (projection, "dead_zone", _dead_zone(lambda u, r, x: u ** 2 / (u ** 2 + r)), False),
    "dead_zone: u/(u + r), not squared (not C^1)": (projection, "dead_zone", _dead_zone(lambda u, r, x: u / (u + r)),
                                                    False),
    "dead_zone: a switch at r (not smooth)": (projection, "dead_zone", _dead_zone(
        lambda u, r, x: ca.if_else(x > r, 1, 0)), False),
    # ---- theta_clip (the sampled step's clip)
    "clip: to [0, B + eps]": (projection, "clip_to_band", _clip(lambda t, B, eps: ca.fmin(ca.fmax(t, 0), B + eps)),
                              False),
    "clip: fmin/fmax swapped": (projection, "clip_to_band", _clip(
        lambda t, B, eps: ca.fmax(ca.fmin(t, -(B + eps)), B + eps)), False),
    "clip: edge B + 2 eps": (projection, "clip_to_band", _clip(
        lambda t, B, eps: ca.fmin(ca.fmax(t, -(B + 2 * eps)), B + 2 * eps)), False),
    "clip: to [-B, B]": (projection, "clip_to_band", _clip(lambda t, B, eps: ca.fmin(ca.fmax(t, -B), B)), True),
    "clip: dropped": (projection, "clip_to_band", _clip(lambda t, B, eps: t), False),
    "clip: on and off inverted": (projection, "clip_to_band", lambda t, B, eps, on: ca.if_else(
        on > 0, t, ca.fmin(ca.fmax(t, -(B + eps)), B + eps)), False),
    "clip: before the Euler step": (sampled, "sampled_expressions", _clip_first, False),
    "b_hat: H after the projection": (T, "b_hat_dot", _b_hat_dot(
        lambda s1_, bh, B, P: H * projection.proj(ca.tanh(s1_), bh, B, B / 10, B / 10, P["proj_n"])), True),
    "kappa2 leak: lambda1 for lambda2": (T, "kappa2_dot", _kappa2_dot(
        lambda L, P, k, mu: L / P["lambda2"] * P["lambda1"]), False),
    "vartheta dead-zone: radius doubled": (attitude, "attitude_law", _attitude_rates(
        lambda o, v1, v2, P: _rates({**o}, v1, v2, {**P, "Omega_dead_zone": 2 * P["Omega_dead_zone"]})), False),
    "vartheta2 projection: vartheta1's bound": (attitude, "attitude_law", _attitude_rates(
        lambda o, v1, v2, P: (_rates(o, v1, v2, P)[0], _rates(o, v1, v2, {**P, "vartheta2_hat_bound":
                                                                       P["vartheta1_hat_bound"]})[1])), False),
    # ---- (46)-(47): dead-zone, leaks, projections
    "vartheta dead-zone: on ||omega_tilde||": (attitude, "attitude_law", _attitude_rates(
        lambda o, v1, v2, P: _rates(o, v1, v2, P, dz_norm=ca.norm_2(o["omega_tilde"]))), False),
    "vartheta dead-zone: dropped": (attitude, "attitude_law", _attitude_rates(
        lambda o, v1, v2, P: _rates(o, v1, v2, P, dz_norm=ca.DM(1e12))), False),
    "vartheta1 leak: sign flipped": (attitude, "attitude_law", _attitude_rates(
        lambda o, v1, v2, P: _rates(o, v1, v2, P, leak1=-P["vartheta1_leak"] * v1)), False),
    "vartheta2 leak: on vartheta1_hat": (attitude, "attitude_law", _attitude_rates(
        lambda o, v1, v2, P: _rates(o, v1, v2, P, est2=v1)), False),
    "vartheta1 projection: vartheta2's bound": (attitude, "attitude_law", _attitude_rates(
        lambda o, v1, v2, P: _rates(o, v1, v2, P, bound1=P["vartheta2_hat_bound"])), False),
    # ---- the paper's part of a rate whose variants are on (the paper's entries fail for the variant law anyway)
    "kappa1 rate: sigma1 missing": (T, "kappa1_dot", lambda s1_, k, P: _K1(s1_, k, P) * (
        1 + 0 * k) + _K1_PAPER(s1_, k, P) * (1 / P["sigma1"] - 1), False),
    "mu1 rate: ||s2||^2 for ||s2||": (T, "mu1_hat_dot", _mu1_hat_dot(lambda n2, P, mu: P["lambda_mu1"] * (
        projection.proj_bounded(projection.dead_zone(n2, P["s2_dead_zone"]) * n2 ** 2 - P["mu1_leak"] * mu, mu,
                                P["mu1_hat_bound"], P["proj_n"]))), False),
    "vartheta2 rate: ||Omega||^2 for ||omega_tilde|| ||Omega||": (attitude, "attitude_law", _attitude_rates(
        lambda o, v1, v2, P: (_rates(o, v1, v2, P)[0], P["lambda_vartheta2"] * projection.proj_bounded(
            projection.dead_zone(ca.norm_2(o["Omega"]), P["Omega_dead_zone"]) * ca.norm_2(o["Omega"]) ** 2
            - P["vartheta2_leak"] * v2, v2, P["vartheta2_hat_bound"], P["proj_n"]))), False),
    "f_d: k1 v_tilde dropped": (T, "f_d", lambda s1_, v, a, k, P, b_hat=0: _F_D(s1_, v, a, k, P, b_hat)
                                + P["k1"] * v, False),
    # ---- the gated (38) (theta_gate) and the gate rho itself
    "theta gate: rho^2": (T, "theta_gate_factor", _theta_factor(lambda r: r ** 2), False),
    "theta gate: rho of the wrong sign": (T, "theta_gate_factor", _theta_factor(lambda r: -r), False),
    "theta gate: 2 - rho": (T, "theta_gate_factor", _theta_factor(lambda r: 2 - r), False),
    "theta gate: radius 2 r": (T, "theta_gate_factor", lambda s1_, P: 1 + P["theta_gate"] * (
        T.b_hat_gate(s1_, {**P, "b_hat_gate": 2 * P["b_hat_gate"]}) - 1), False),
    "theta gate: gated rate without proj": (T, "theta_bar_hat_dot", _theta_rate(lambda r, u, pr: r * u), False),
    "theta gate: rho inside proj": (T, "theta_bar_hat_dot", _theta_rate(lambda r, u, pr: pr(r * u)), True),
    "b_hat gate: dropped (theta gated)": (T, "b_hat_dot", lambda s1_, bh, P: P["lambda_b"] * projection.proj(
        H * ca.tanh(s1_), bh, P["b_hat_bound"], P["b_hat_bound"] / 10, P["b_hat_bound"] / 10, P["proj_n"]), False),
    "gate: rho = r/sqrt(r^2 + V1T)": (T, "b_hat_gate", lambda s1_, P: ca.if_else(
        P["b_hat_gate"] > 0, P["b_hat_gate"] / ca.sqrt(P["b_hat_gate"] ** 2 + T.V1T(s1_)), 1.0), False),
    # ---- a law wrong only near its targets (0/0 guards)
    "Phi2: 0 for ||s2|| < 1e-3": (T, "Phi2", _guarded(T.Phi2, lambda a: a[0], 1e-3), False),
    "kappa2': 0 for ||s2|| < 1e-3": (T, "kappa2_dot", _guarded(T.kappa2_dot, lambda a: a[0], 1e-3), False),
    "nu direction: 0 for ||Omega|| < 1e-3": (attitude, "unit_direction", _guarded(attitude.unit_direction,
                                                                                  lambda a: a[0], 1e-3), False),
    # ---- heading wrap (yaw extension)
    "heading wrap: floor without + 1/2": (extraction, "_wrap_turns", lambda psi_d, Q: ca.floor(
        (psi_d - extraction.twist_angle(Q)) / (2 * ca.pi)), False),
    "heading wrap: + 2 pi k": (extraction, "wrapped_heading_reference", lambda psi_d, Q: psi_d + 2 * ca.pi
                               * extraction._wrap_turns(psi_d, Q), False),
    "heading: twist about body x": (extraction, "twist_angle", lambda Q: 2 * ca.atan2(Q[0], Q[3]), False),
    "heading: sign of Q_d not applied": (extraction, "heading_sign", lambda psi_d, Q: 1 + 0 * psi_d, False),
}


@contextlib.contextmanager
def mutated(module, attr, new):
    """``module.attr`` replaced by ``new`` in every tpv_sym module that holds the original object."""
    orig = getattr(module, attr)
    held = [m for m in list(sys.modules.values()) if getattr(m, "__name__", "").startswith("tpv_sym")
            and getattr(m, attr, None) is orig]
    for m in held:
        setattr(m, attr, new)
    try:
        yield
    finally:
        for m in held:
            setattr(m, attr, orig)


def statuses(samples, seed, params):
    """verify_mutations.statuses of the unmutated Context (the mutation is patched into the model
    modules), with the interval bounds group too."""
    return verify_mutations.statuses(samples, params=params, seed=seed, skip=(verify.supervisor,))


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("names", nargs="*")
    ap.add_argument("--samples", type=int, default=150)
    ap.add_argument("--seed", type=int, default=0)
    a = ap.parse_args()
    unknown = [n for n in a.names if n not in MUTATIONS]
    if unknown:
        print(f"verify_law_mutations: {', '.join(unknown)}: not in MUTATIONS", file=sys.stderr)
        sys.exit(2)
    params = variant_law().replace(yaw_tracking=1.0)
    try:
        base = statuses(a.samples, a.seed, params)
    except ParameterError as e:
        print(f"verify_law_mutations: {e}", file=sys.stderr)
        sys.exit(2)
    held = {k for k, v in base.items() if v == "holds"}
    print("| mutation of the law | refused by | e.g. |")
    print("|---|---|---|")
    tried = refused = valid_tried = valid_refused = 0
    for name in a.names or MUTATIONS:
        module, attr, new, valid = MUTATIONS[name]
        with mutated(module, attr, new):
            got = statuses(a.samples, a.seed, params)
        lost = [k for k in held if got.get(k) != "holds"]
        if valid:
            valid_tried += 1
            valid_refused += bool(lost)
        else:
            tried += 1
            refused += bool(lost)
        tag = " (valid)" if valid else ""
        print(f"| {name}{tag} | {len(lost)} | {'; '.join(f'{k}: {got.get(k)}' for k in lost[:3])} |", flush=True)
    print(f"\n{refused} of {tried} mutations refused; {valid_refused} of {valid_tried} valid mutations refused "
          f"({a.samples} samples, seed {a.seed})")


if __name__ == "__main__":
    main()
