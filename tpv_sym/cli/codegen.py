"""``tpv-sym codegen``: write the C99 controller, plant, reference and parameters."""
from __future__ import annotations

from pathlib import Path

from ..codegen.export import check_destinations, check_float_values, forget_params, generate, resolved_params
from ..params.core import Params
from .common import add_preset, load_overrides

__all__ = ["add_parser", "run"]


def add_parser(sub):
    c = sub.add_parser("codegen", help="write the C99 controller, plant, reference and parameters")
    c.add_argument("--out", default="generated", help="output directory (default ./generated)")
    c.add_argument("--real", choices=("both", "double", "float"), default="both",
                   help="C floating type: double, float (the single-precision build for an FPU without "
                        "double support such as Cortex-M4F, tpv_sym/codegen/README.md), or both (default): "
                        "double into OUT and float into OUT/float, the layout of the committed generated/")
    c.add_argument("--params", default=None, metavar="FILE",
                   help="TOML or JSON file of parameter overrides (of --preset) for tpv_params.h, e.g. a tuned "
                        "set or the params.json of a run")
    add_preset(c)
    c.set_defaults(func=run)
    return c


def run(args) -> int:
    if args.params:             # read and checked as verify's and tune's, before any folder is made
        load_overrides(args.params, Params.preset(args.preset)).validate()
    if args.real == "both":     # one command regenerates the committed generated/ (double, then float/)
        check_float_values(resolved_params(args.params, args.preset))   # the values the float build holds, and
        check_destinations(args.out, Path(args.out) / "float")    # both folders, before any file is written
        forget_params(args.out, Path(args.out) / "float")         # a stopped run leaves no old tpv_params.h
        paths = generate(args.out, preset=args.preset, real="double", params=args.params)
        paths += generate(Path(args.out) / "float", preset=args.preset, real="float", params=args.params)
    else:
        paths = generate(args.out, preset=args.preset, real=args.real, params=args.params)
    for p in paths:
        print(f"wrote {p}")
    return 0
