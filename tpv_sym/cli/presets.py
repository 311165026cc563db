"""``tpv-sym presets``: the shipped parameter sets, one line each (name and what it is)."""
from __future__ import annotations

import re
from importlib import resources

from ..params.core import Params

__all__ = ["add_parser", "run"]


def add_parser(sub):
    p = sub.add_parser("presets", help="list the named parameter sets that --preset accepts")
    p.add_argument("--show", default=None, metavar="NAME", help="print the whole preset file NAME")
    p.set_defaults(func=run)
    return p


def _summary(text: str) -> str:
    """One line from a preset file's header comment: what it is, and for a tuned preset its
    law and its first held-out figure (converged fraction, median t_conv)."""
    header = " ".join(line.lstrip("#").strip() for line in text.splitlines() if line.startswith("#"))
    law = re.search(r"\blaw (paper|variant|search)\b", header)
    held = re.search(r"Section 5 distribution: converged (\d+/\d+)[^,]*, t_conv median ([0-9.]+ s)", header)
    if "found by `tpv-sym tune`" in header and law:
        line = f"tuned gains (law {law.group(1)}; not the paper's values)"
        if held:
            line += f"; held-out Section 5 draws: converged {held.group(1)}, median t_conv {held.group(2)}"
        return line
    first = header.split(": ", 1)[-1] if header.startswith("Preset ") else header
    return first.split(". ")[0].rstrip(".")[:150]


def run(args) -> int:
    folder = resources.files("tpv_sym.params.presets")
    if args.show is not None:
        Params.preset(args.show)                   # an unknown name: one line listing the known ones
        print(folder.joinpath(f"{args.show}.toml").read_text(), end="")
        return 0
    names = Params.presets()
    width = max(len(n) for n in names)
    for name in names:
        print(f"{name:<{width}}  {_summary(folder.joinpath(f'{name}.toml').read_text())}")
    return 0
