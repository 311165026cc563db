"""Old import paths of modules that moved into the package's rooms: ``tpv_sym.<old>`` (a name of
MOVED) is a module that forwards every attribute to the new one and warns once
(DeprecationWarning) when first imported.  One import hook (installed by tpv_sym/__init__.py)
makes them all; they will be removed in a later release."""
from __future__ import annotations

import importlib
import importlib.abc
import importlib.util
import sys
import types
import warnings

# old module name under tpv_sym -> the module it moved to
MOVED = {
    "allocation": "tpv_sym.model.allocation",
    "assumptions": "tpv_sym.params.assumptions",
    "attitude": "tpv_sym.model.attitude",
    "batch": "tpv_sym.studies.batch",
    "closed_loop": "tpv_sym.model.closed_loop",
    "compiled": "tpv_sym.build.compiled",
    "controller": "tpv_sym.flight.controller",
    "disturbances": "tpv_sym.model.disturbances",
    "extraction": "tpv_sym.model.extraction",
    "frames": "tpv_sym.flight.frames",
    "io": "tpv_sym.files",
    "native": "tpv_sym.sim.native",
    "plant": "tpv_sym.model.plant",
    "projection": "tpv_sym.model.projection",
    "quaternion": "tpv_sym.model.quaternion",
    "reference": "tpv_sym.model.reference",
    "replay": "tpv_sym.sim.replay",
    "sampled": "tpv_sym.model.sampled",
    "sampled_sim": "tpv_sym.sim.sampled",
    "simulate": "tpv_sym.sim.run",
    "translational": "tpv_sym.model.translational",
    "tune": "tpv_sym.studies.tune",
    "tune_cli": "tpv_sym.cli.tune",
    "vehicles": "tpv_sym.params.vehicles",
}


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


class _OldPaths(importlib.abc.MetaPathFinder, importlib.abc.Loader):
    """The import hook: finds ``tpv_sym.<old>`` for every name of MOVED, loads it with forward()."""

    def find_spec(self, fullname, path=None, target=None):
        package, _, name = fullname.rpartition(".")
        if package == __package__ and name in MOVED:
            return importlib.util.spec_from_loader(fullname, self)
        return None

    def create_module(self, spec):
        return None                      # the default module; exec_module turns it into a forward

    def exec_module(self, module):
        forward(module.__name__, MOVED[module.__name__.rpartition(".")[2]])


def install() -> None:
    """Put the hook on sys.meta_path (once)."""
    if not any(isinstance(f, _OldPaths) for f in sys.meta_path):
        sys.meta_path.append(_OldPaths())
