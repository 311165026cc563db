"""Old import paths of modules that moved into the package's rooms: each old path is a
thin module that forwards every attribute to the new one and warns once
(DeprecationWarning) when first imported.  They will be removed in a later release."""
from __future__ import annotations

import importlib
import sys
import types
import warnings


class _Forward(types.ModuleType):
    """A module whose attributes are those of the new module (read through, so a value
    monkeypatched on the new module is seen here too)."""

    def __getattr__(self, name):
        return getattr(importlib.import_module(self.__dict__["_target"]), name)

    def __dir__(self):
        return dir(importlib.import_module(self.__dict__["_target"]))


class _CallableForward(_Forward):
    """The old module ``tpv_sym.simulate`` / ``tpv_sym.replay`` shared its name with the
    package's function; importing it rebinds ``tpv_sym.<name>`` to the module, so the module
    also calls the function, and ``tpv_sym.simulate(...)`` keeps working."""

    def __call__(self, *args, **kwargs):
        return getattr(importlib.import_module(self.__dict__["_target"]), self.__name__.rsplit(".", 1)[1])(
            *args, **kwargs)


def forward(old: str, new: str) -> None:
    """Make module ``old`` (being imported) forward to ``new``, with one DeprecationWarning."""
    module = sys.modules[old]
    callable_ = old.rsplit(".", 1)[1] in ("simulate", "replay")
    module.__class__ = _CallableForward if callable_ else _Forward
    module._target = new
    warnings.warn(f"{old} moved to {new}; the old path will be removed in a later release",
                  DeprecationWarning, stacklevel=3)
