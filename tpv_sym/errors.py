"""Every exception tpv_sym raises on purpose, in one leaf module, so that no module
imports a heavier one just to raise or catch an error.  The modules that raised them
before re-export them (``tpv_sym.params.ParameterError`` and ``tpv_sym.ParameterError``
are this class)."""
from __future__ import annotations

__all__ = ["ParameterError", "BuildError", "NativeUnavailable", "UnsupportedOp", "DomainError",
           "Terminated"]


class ParameterError(ValueError):
    """Bad input (a parameter, an option, a path) violating a documented condition;
    ``.parameter`` names it.  The CLI prints it as one line and exits with code 2."""

    def __init__(self, parameter: str, message: str):
        self.parameter = parameter
        super().__init__(f"{parameter}: {message}")


class BuildError(RuntimeError):
    """The cache cannot provide a library: no compiler, compiler failure, unwritable cache."""


class NativeUnavailable(RuntimeError):
    """The native path cannot be built here (no compiler, no SUNDIALS, or switched off)."""


class UnsupportedOp(ValueError):
    """An instruction whose interval rule is not implemented."""


class DomainError(ArithmeticError):
    """An operation's argument leaves its domain on (part of) a box, e.g. sqrt of [-1, 2]."""


class Terminated(KeyboardInterrupt):
    """Raised by the SIGTERM (and SIGHUP, SIGXCPU) handler of tpv_sym.interrupt; ``.signum`` is the signal."""

    def __init__(self, signum: int = 15):          # signal.SIGTERM
        super().__init__()
        self.signum = int(signum)
