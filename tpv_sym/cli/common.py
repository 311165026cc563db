"""What every subcommand shares: exit codes, the one-line usage errors, --preset and
--params, the figure options."""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from ..errors import ParameterError
from ..params.core import Params

__all__ = ["EXIT_OK", "EXIT_FAILED", "EXIT_BAD_INPUT", "EXIT_INTERNAL", "EXIT_SIGPIPE", "EXIT_CODES_HELP",
           "PARAMS_HELP", "VARIANT_HELP", "Parser", "refuse_with", "load_overrides", "params_of", "add_preset",
           "add_figure_options", "figure_options"]

# Exit codes, shown by ``tpv-sym --help`` and in tpv_sym/cli/README.md ("Reliability").
EXIT_OK, EXIT_FAILED, EXIT_BAD_INPUT, EXIT_INTERNAL = 0, 1, 2, 70
EXIT_SIGPIPE = 141                       # 128 + SIGPIPE: the reader of stdout went away
EXIT_CODES_HELP = """exit codes:
  0    success
  1    integration failure (the partial result is written); montecarlo: some
       runs raised an exception (rows with status "error"; the summary is written)
  2    bad input: one line naming the parameter or path
  70   internal error: one line (the traceback with --debug or TPV_SYM_DEBUG=1)
  130  interrupted by SIGINT (Ctrl-C): finished results are kept and the
       summary says interrupted; a second signal exits at once
  143  interrupted by SIGTERM (kill, timeout, batch schedulers): as for 130
  129  interrupted by SIGHUP (a closed terminal, a dropped ssh connection): as for 143
  152  interrupted by SIGXCPU (the soft CPU-time limit, ulimit -t): as for 143
  141  stdout closed by its reader (e.g. piped into head): no message"""

PARAMS_HELP = ("TOML or JSON file of parameter overrides: its keys replace the Section 5 values (a "
               "params.json of an earlier run contributes only its parameters; --replay repeats that run)")
VARIANT_HELP = "tpv_sym's variant of the attitude law (not the paper's): turn by the shorter rotation"


class Parser(argparse.ArgumentParser):
    """Usage errors in one line (exit 2), like every other bad input: the offending
    argument and where to look, not the whole usage block.  No abbreviated options
    (``simulate --n 3`` would otherwise run as ``--nu-eps 3``); the subcommands' parsers
    are of this class too."""

    def __init__(self, *args, **kwargs):
        kwargs["allow_abbrev"] = False
        super().__init__(*args, **kwargs)

    def error(self, message):
        sys.stderr.write(f"{self.prog}: error: {message} (see {self.prog} --help)\n")
        sys.exit(EXIT_BAD_INPUT)


def refuse_with(args, name: str, flag: str, why: str, others) -> None:
    """One-line refusal when ``flag`` is combined with any of ``others`` (attribute names)."""
    for o in others:
        v = getattr(args, o, None)
        if v not in (None, False):
            raise ParameterError(name, f"--{o.replace('_', '-')} cannot be combined with {flag}: {why}")


def load_overrides(path, base: Params | None = None) -> Params:
    """--params: a TOML/JSON file of parameter overrides of the Section 5 values (or of ``base``)."""
    params = Params.load(path, base=base)
    if str(path).lower().endswith(".json"):
        try:
            doc = json.loads(Path(path).read_text())
        except ValueError:
            doc = {}
        if isinstance(doc, dict) and "x0" in doc and "settings" in doc:
            print(f"tpv-sym: note: --params takes only the parameters of {path}; "
                  f"--replay {path} repeats that run exactly (x0, seed, horizon, settings)", file=sys.stderr)
    return params


def params_of(args) -> Params:
    """The parameters of a subcommand: --preset (default section5, the paper's values), then
    the overrides of --params on top."""
    base = Params.preset(args.preset)
    return load_overrides(args.params, base) if getattr(args, "params", None) else base


def add_preset(p, default="section5", help=None):
    p.add_argument("--preset", default=default,
                   help=help or "named parameter set (tpv-sym presets lists them; default section5 = the paper's values)")


def add_figure_options(p, what: str) -> None:
    p.add_argument("--plot", action="store_true", help=f"also write {what}")
    p.add_argument("--format", choices=["png", "pdf", "svg"], default=None,
                   help="figure file format, with --plot (default png; pdf and svg are vector)")
    p.add_argument("--dpi", type=float, default=None, metavar="N",
                   help="figure resolution [dots per inch], with --plot (default 200; 300 for print)")


def figure_options(args) -> dict:
    """fmt/dpi for the plots, checked before any computation; refused without --plot."""
    if not args.plot:
        for o in ("format", "dpi"):
            if getattr(args, o) is not None:
                raise ParameterError(o, f"--{o} applies to the figures, which only --plot writes")
        return {}
    from ..plots import DPI, check_figure_options      # matplotlib only when figures are asked for
    kw = {"fmt": args.format or "png", "dpi": DPI if args.dpi is None else args.dpi}
    check_figure_options(**kw)
    return kw
