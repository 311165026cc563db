"""The ``tpv-sym`` command line (L6).

``main`` (the console script) installs the signal handling (tpv_sym.interrupt) before it
imports the subcommands, which load CasADi and the models (about a second): Ctrl-C while
a command starts is an interruption like any other, one line and exit 130, not a traceback."""
from __future__ import annotations

from .. import interrupt

__all__ = ["main"]


def main(argv=None) -> int:
    """``tpv-sym``: see tpv_sym.cli.app.main."""
    interrupt.install()
    try:
        from .app import main as run
    except KeyboardInterrupt as e:
        if argv is None:
            interrupt.ignore()
        return interrupt.report(e)
    return run(argv)
