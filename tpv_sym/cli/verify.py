"""``tpv-sym verify``: check the paper's identities and inequalities on the symbolic model."""
from __future__ import annotations

import sys
from pathlib import Path

from .. import interrupt, verify
from ..errors import ParameterError
from ..files import atomic_write, check_output_file
from ..params.core import Params
from .common import load_overrides

__all__ = ["add_parser", "run", "VERIFY_SAMPLES", "MAX_VERIFY_SAMPLES", "VERIFY_BUDGET"]

VERIFY_SAMPLES = 1000
# measured: 10^4 samples took 25 s and 94 MB of peak RSS against 3 s and 58 MB for 10^3
MAX_VERIFY_SAMPLES = 1_000_000
VERIFY_BUDGET = 60.0


def add_parser(sub):
    v = sub.add_parser("verify", help="check the paper's identities and inequalities on the symbolic model")
    v.add_argument("--out", default="report.json", help="JSON report (default report.json; '' for none)")
    v.add_argument("--samples", type=int, default=VERIFY_SAMPLES, help=f"random points per claim (default {VERIFY_SAMPLES})")
    v.add_argument("--seed", type=int, default=0, help="seed of the sampler (default 0)")
    v.add_argument("--markdown", default=None, metavar="FILE",
                   help="also write the Markdown table (VERIFICATION.md)")
    v.add_argument("--method", choices=("sample", "interval", "both"), default="sample",
                   help="sample: floating point at random points (fast); interval: symbolic zero test / 113-bit "
                   "evaluation for identities and interval proofs on boxes; both (default sample)")
    v.add_argument("--budget", type=float, default=VERIFY_BUDGET,
                   help=f"CPU seconds per entry for the interval prover and the 113-bit evaluation (default {VERIFY_BUDGET:g})")
    v.add_argument("--quiet", action="store_true", help="no progress on stderr")
    v.add_argument("--preset", default=None,
                   help="check the inequalities with a preset's gains (default: the Section 5 gains)")
    v.add_argument("--params", default=None, metavar="FILE",
                   help="check the inequalities with the gains of a TOML/JSON file of overrides (of --preset, "
                        "default the Section 5 gains)")
    v.set_defaults(func=run)
    return v


def run(args) -> int:
    if args.samples < 1:
        raise ParameterError("samples", f"must be >= 1, got {args.samples}")
    if args.samples > MAX_VERIFY_SAMPLES:
        raise ParameterError("samples", f"at most {MAX_VERIFY_SAMPLES} (about 4 KB of memory and 2.5 ms each), "
                             f"got {args.samples}")
    if args.seed < 0:
        raise ParameterError("seed", f"must be a non-negative integer, got {args.seed}")
    if not args.budget > 0:
        raise ParameterError("budget", f"must be > 0 seconds, got {args.budget}")
    for name in ("out", "markdown"):                     # before any computation
        if getattr(args, name):
            check_output_file(getattr(args, name), name)
    if args.out and args.markdown and Path(args.out).resolve() == Path(args.markdown).resolve():
        raise ParameterError("markdown", f"{args.markdown!r} is the --out report's file too: the table would "
                             "replace the JSON report; give another name")
    params = None
    if args.preset or args.params:
        base = Params.preset(args.preset or "section5")
        # validated: a gain outside the law's domain (k1 = -1) would be "verified" against claims that assume it
        params = (load_overrides(args.params, base) if args.params else base).replace(nu_eps=0.0).validate()
    try:
        entries = verify.run(samples=args.samples, seed=args.seed, progress=not args.quiet, method=args.method,
                             budget=args.budget, params=params)
    except KeyboardInterrupt as e:      # show what was checked; no report: an incomplete one is not one
        done = getattr(e, "entries", [])
        if done:
            print(verify.table(done))
        print(f"interrupted after {len(done)} entries: no report written (an existing one is left as it was)",
              file=sys.stderr)
        raise
    print(verify.table(entries))
    meta = {"samples": args.samples, "seed": args.seed, "method": args.method, "budget": args.budget}
    with interrupt.finishing():                          # a signal now waits for the finished report
        if args.out:
            verify.to_json(entries, args.out, meta)
            print(f"wrote {args.out}")
        if args.markdown:
            atomic_write(args.markdown, verify.markdown(entries, args.samples, args.seed, args.method, args.budget))
            print(f"wrote {args.markdown}")
    return 0
