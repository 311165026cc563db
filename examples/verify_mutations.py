"""Each controller gain mutated in the law only (the claims keep it), every closed-loop group of
`tpv-sym verify` run on the mutated law: how many entries stop holding.

    python examples/verify_mutations.py [--factor 1.1 ...] [--samples 200] [--variants] [GAIN ...]

A gain whose mutation changes no entry would be one the verifier does not look at; the table is
in tpv_sym/verify/README.md ("The verifier against an adversary").  ``--factor`` may be given more
than once (1.1, 0.5, -1: a wrong factor, a halved gain, a sign flip).  ``--variants`` mutates the
robustness variants' gains (leaks, projection bounds, dead-zones, integral action and its gate (on b_hat'
and (38)), theta_clip, the yaw-axis ratios) of a law with every variant on (VARIANT_LAW; the paper's law has
them at 0, where a factor changes nothing).  The groups on boxes of their own symbols (bounds,
supervisor) are left out: they do not read the closed loop.  A group that raises on a mutated law
is counted as refusing it and named ("raised ..."); the witness families report a refusal as a
verdict instead (witness.Points.refused), so none is expected to.
"""
import argparse
import math
import sys

from tpv_sym import verify
from tpv_sym.params.core import Params
from tpv_sym.params.variants import leak_fields
from tpv_sym.errors import ParameterError
from tpv_sym.layout import PAR
from tpv_sym.verify.core import Checker, Context, Sampler

GAINS = ("k1", "k2", "k3", "lambda1", "lambda2", "sigma1", "sigma2", "lambda_theta", "lambda_mu1", "epsilon",
         "c1", "c2", "kq", "lambda_vartheta1", "lambda_vartheta2", "theta0", "proj_B", "um1", "Um", "g")
VARIANT_GAINS = ("kappa1_leak", "kappa2_leak", "mu1_leak", "vartheta1_leak", "vartheta2_leak", "mu1_hat_bound",
                 "vartheta1_hat_bound", "vartheta2_hat_bound", "s2_dead_zone", "Omega_dead_zone", "lambda_b",
                 "b_hat_bound", "b_hat_gate", "theta_gate", "b_hat_gate_floor", "theta_clip", "c1_yaw_ratio",
                 "c2_yaw_ratio")


def variant_law() -> Params:
    """Section 5's gains with every variant on (values of the order for_vehicle derives)."""
    p = Params(nu_eps=0.0)
    return p.replace(**leak_fields(vars(p)), mu1_hat_bound=p.epsilon, vartheta1_hat_bound=0.2,
                     vartheta2_hat_bound=p.c2, s2_dead_zone=0.05, Omega_dead_zone=0.05, lambda_b=0.2,
                     b_hat_bound=1.0, b_hat_gate=0.5, theta_gate=1.0, b_hat_gate_floor=0.25, theta_clip=1.0,
                     c1_yaw_ratio=0.5, c2_yaw_ratio=1.5)


def statuses(samples, name=None, factor=1.0, params=None, seed=0, skip=(verify.bounds, verify.supervisor)):
    """verify.statuses of the groups not in ``skip`` for the law with ``name`` x ``factor`` ({its module:
    'raised ...'} for a group refusing the mutated law); verify_law_mutations uses it too."""
    ctx = Context(params)
    if name:
        ctx.mutate_law(name, factor)
    return verify.statuses(Checker(ctx, Sampler(ctx.params, samples, seed), method="sample"), skip)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("gains", nargs="*")
    ap.add_argument("--factor", type=float, action="append")
    ap.add_argument("--samples", type=int, default=200)
    ap.add_argument("--variants", action="store_true", help="mutate the variants' gains of VARIANT_LAW")
    a = ap.parse_args()
    params = variant_law() if a.variants else None
    gains = list(dict.fromkeys(a.gains or (VARIANT_GAINS if a.variants else GAINS)))     # each gain once
    try:
        for factor in a.factor or []:
            if not math.isfinite(factor) or factor == 1:
                raise ParameterError("--factor", f"must be a finite number other than 1 (1 mutates nothing), got {factor!r}")
        unknown = [g for g in gains if g not in dict(PAR.fields)]
        if unknown:
            raise ParameterError("gains", f"{', '.join(unknown)}: not controller parameters (layout.CONTROLLER_PARAMS)")
        base = statuses(a.samples, params=params)
    except ParameterError as e:
        print(f"verify_mutations: {e}", file=sys.stderr)
        sys.exit(2)
    print(f"| gain x factor in the law{' (variant law)' if a.variants else ''} | entries no longer holding | e.g. |")
    print("|---|---|---|")
    for factor in a.factor or [1.1]:
        for name in gains:
            got = statuses(a.samples, name, factor, params)
            changed = [k for k in got if base.get(k) != got[k]]
            print(f"| {name} x {factor:g} | {len(changed)} | {'; '.join(changed[:3])} |", flush=True)


if __name__ == "__main__":
    main()
