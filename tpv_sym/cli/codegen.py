"""``tpv-sym codegen``: write the C99 controller, plant, reference and parameters."""
from __future__ import annotations

from pathlib import Path

from .. import interrupt
from ..codegen.export import check_destinations, check_float_values, render, resolved_params, write_rendered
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
        builds = [(args.out, "double"), (Path(args.out) / "float", "float")]
    else:
        check_destinations(args.out)
        builds = [(args.out, args.real)]
    # every file computed first, then written as one step (a signal while computing leaves the folders as
    # they were; one while writing waits for the last file; each build's tpv_params.h is written last)
    rendered = [(folder, render(preset=args.preset, real=real, params=args.params)) for folder, real in builds]
    with interrupt.finishing():         # a first signal now waits for the last file and its line
        for p in write_rendered(rendered):
            print(f"wrote {p}")
    return 0
