"""Each controller gain mutated in the law only (the claims keep it), every closed-loop group of
`tpv-sym verify` run on the mutated law: how many entries stop holding.

    python examples/verify_mutations.py [--factor 1.1] [--samples 200] [GAIN ...]

A gain whose mutation changes no entry would be one the verifier does not look at; the table is
in tpv_sym/verify/README.md ("The verifier against an adversary").  The groups on boxes of their
own symbols (bounds, supervisor) are left out: they do not read the closed loop.  A group that
raises on a mutated law (a witness family whose construction assumes the law's gains) is counted
as refusing it.
"""
import argparse

from tpv_sym import verify
from tpv_sym.verify.core import Checker, Context, Sampler

GAINS = ("k1", "k2", "k3", "lambda1", "lambda2", "sigma1", "sigma2", "lambda_theta", "lambda_mu1", "epsilon",
         "c1", "c2", "kq", "lambda_vartheta1", "lambda_vartheta2", "theta0", "proj_B", "um1", "Um", "g")


def statuses(samples, name=None, factor=1.0):
    ctx = Context()
    if name:
        ctx.mutate_law(name, factor)
    ck = Checker(ctx, Sampler(ctx.params, samples, 0), method="sample")
    out = {}
    for group in verify.GROUPS:
        if group in (verify.bounds, verify.supervisor):
            continue
        try:
            out.update((e.equation, e.status) for e in group.entries(ck))
        except Exception as exc:        # noqa: BLE001 - a group refusing the mutated law
            out[group.__name__] = f"raised {type(exc).__name__}"
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("gains", nargs="*", default=GAINS)
    ap.add_argument("--factor", type=float, default=1.1)
    ap.add_argument("--samples", type=int, default=200)
    a = ap.parse_args()
    base = statuses(a.samples)
    print(f"| gain x {a.factor:g} in the law | entries no longer holding | e.g. |")
    print("|---|---|---|")
    for name in a.gains:
        got = statuses(a.samples, name, a.factor)
        changed = [k for k in got if base.get(k) != got[k]]
        print(f"| {name} | {len(changed)} | {'; '.join(changed[:3])} |", flush=True)


if __name__ == "__main__":
    main()
