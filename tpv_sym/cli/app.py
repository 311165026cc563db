"""Command line: ``tpv-sym <subcommand> ...`` (also ``python -m tpv_sym``).

One module per subcommand in this folder, each with ``add_parser(sub)`` and
``run(args)``, listed in COMMANDS; ``main()`` maps every outcome to an exit code."""
from __future__ import annotations

import argparse
import os
import re
import sys
import traceback

from .. import __version__, interrupt
from ..errors import ParameterError
from . import codegen, fmu, montecarlo, presets, simulate, tune, verify
from .common import (EXIT_BAD_INPUT, EXIT_CODES_HELP, EXIT_FAILED, EXIT_INTERNAL, EXIT_OK,  # noqa: F401
                     EXIT_SIGPIPE, Parser)
from .verify import MAX_VERIFY_SAMPLES, VERIFY_BUDGET, VERIFY_SAMPLES  # noqa: F401

__all__ = ["main", "build_parser", "COMMANDS", "EXIT_CODES_HELP", "EXIT_OK", "EXIT_FAILED", "EXIT_BAD_INPUT",
           "EXIT_INTERNAL", "EXIT_SIGPIPE"]

# The subcommands, in the order of --help.  A new subcommand: a module here with
# add_parser(sub) and run(args), added to this tuple (tests/test_architecture.py checks).
COMMANDS = (simulate, codegen, montecarlo, verify, tune, fmu, presets)


def build_parser() -> argparse.ArgumentParser:
    ap = Parser(prog="tpv-sym", description="Kabiri et al. (2017) TPV tracking controller in CasADi",
                epilog=EXIT_CODES_HELP, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--version", action="version", version=f"tpv-sym {__version__}",
                    help="print the version and exit")
    sub = ap.add_subparsers(dest="command", required=True)
    for command in COMMANDS:
        command.add_parser(sub)
    for p in sub.choices.values():                 # every subcommand's --help lists the exit codes too
        p.epilog, p.formatter_class = EXIT_CODES_HELP, argparse.RawDescriptionHelpFormatter
    return ap


def _join_negative_values(ap: argparse.ArgumentParser, argv: list[str]) -> list[str]:
    """``--x0 -1,2,...`` (or ``--nu-eps -1e-3``): argparse takes a value that starts with
    '-' and is not a plain number for an option; join such values to their single-valued
    option as ``--x0=-1,2,...`` so that negative numbers work in either spelling."""
    single = set()
    stack = [ap]
    while stack:
        p = stack.pop()
        for a in p._actions:
            if isinstance(a, argparse._SubParsersAction):
                stack.extend(a.choices.values())
            elif a.option_strings and a.nargs is None and isinstance(a, argparse._StoreAction):
                single.update(a.option_strings)
    out, i = [], 0
    while i < len(argv):
        tok = argv[i]
        if tok in single and i + 1 < len(argv) and re.match(r"^-(\d|\.\d)", argv[i + 1]):
            out.append(f"{tok}={argv[i + 1]}")
            i += 2
            continue
        out.append(tok)
        i += 1
    return out


def _add_debug(ap: argparse.ArgumentParser) -> None:
    """--debug on the top level and on every subcommand (also those added later)."""
    ap.add_argument("--debug", action="store_true", help="show the traceback of an internal error")
    for action in ap._actions:
        if isinstance(action, argparse._SubParsersAction):
            for sp in action.choices.values():
                if "--debug" not in sp._option_string_actions:
                    sp.add_argument("--debug", action="store_true", default=argparse.SUPPRESS,
                                    help="show the traceback of an internal error")


def main(argv=None) -> int:
    """Run one subcommand and map every outcome to the documented exit code
    (EXIT_CODES_HELP): no traceback unless --debug."""
    interrupt.install()
    try:
        try:
            ap = build_parser()
            _add_debug(ap)
            args = ap.parse_args(_join_negative_values(ap, sys.argv[1:] if argv is None else list(argv)))
        except KeyboardInterrupt as e:
            return interrupt.report(e)
        debug = bool(getattr(args, "debug", False)) or os.environ.get("TPV_SYM_DEBUG", "") not in ("", "0")
        return _run(args, debug)
    finally:
        if argv is None:                  # the process exits with the code now: a late signal must not
            interrupt.ignore()            # end it as killed after the work is written


def _raised_by_a_signal(e: BaseException) -> bool:
    """Whether a KeyboardInterrupt is among the causes or contexts of ``e``."""
    seen = set()
    while e is not None and id(e) not in seen:
        seen.add(id(e))
        if isinstance(e, KeyboardInterrupt):
            return True
        e = e.__cause__ or e.__context__
    return False


def _run(args, debug: bool) -> int:
    try:
        return args.func(args)
    except ParameterError as e:
        print(f"tpv-sym: error: {e}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except BrokenPipeError:               # stdout closed early (`tpv-sym verify | head`): quietly, as cat does
        try:
            os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        except (OSError, ValueError):
            pass
        return EXIT_SIGPIPE
    except KeyboardInterrupt as e:
        return interrupt.report(e)
    except OSError as e:                  # a file or folder that cannot be read or written
        if debug:
            traceback.print_exc()
        where = f"{e.filename}: " if e.filename else ""
        print(f"tpv-sym: error: {where}{e.strerror or e}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except Exception as e:                # a bug: one line, the traceback only with --debug
        if interrupt.received() is not None or _raised_by_a_signal(e):
            # the signal's KeyboardInterrupt raised inside a C extension's callback comes out as
            # another exception ("SystemError: ... returned a result with an exception set")
            return interrupt.report()
        if debug:
            traceback.print_exc()
        msg = str(e).strip().splitlines()
        print(f"tpv-sym: internal error: {type(e).__name__}: {msg[0][:300] if msg else ''}"
              + ("" if debug else " (run with --debug for the traceback)"), file=sys.stderr)
        return EXIT_INTERNAL


if __name__ == "__main__":
    sys.exit(main())
