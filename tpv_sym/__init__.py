"""tpv_sym: the TPV tracking controller of Kabiri, Atrianfar & Menhaj (Nonlinear
Dynamics, 2017) as exact CasADi models, simulated with CVODES.

The blocks of the paper's Fig. 1 are one module each in tpv_sym.model (reference,
translational with projection, extraction, attitude, plant), composed in
tpv_sym.model.closed_loop; README.md maps the other rooms.

The names below are imported on first use (PEP 562), so that ``import tpv_sym`` is
light: the command line installs its signal handling before CasADi and the models load
(``from tpv_sym import Controller, Params, simulate`` works as usual).
"""
from __future__ import annotations

import importlib
import importlib.util

from . import _moved

_moved.install()         # the old flat import paths (tpv_sym.simulate, ...) forward and warn once

# public name -> the module that defines it
_API = {
    "assumption2_bounds": ".params.assumptions",
    "controller_function": ".model.closed_loop", "plant_function": ".model.closed_loop",
    "closed_loop_function": ".model.closed_loop",
    "Controller": ".flight.controller",
    "Disturbance": ".model.disturbances",
    "ParameterError": ".errors",
    "Params": ".params.core",
    "Reference": ".model.reference", "helix": ".model.reference",
    "replay": ".sim.replay",
    "DEFAULT_SEED": ".sim.run", "SimulationResult": ".sim.run", "initial_state": ".sim.run", "simulate": ".sim.run",
}

__all__ = ["assumption2_bounds", "Params", "ParameterError", "Reference", "Disturbance", "helix", "simulate",
           "SimulationResult", "initial_state", "DEFAULT_SEED", "controller_function",
           "plant_function", "closed_loop_function", "Controller", "replay"]
__version__ = "0.1.0"


def __getattr__(name: str):
    if name in _API:
        value = getattr(importlib.import_module(_API[name], __name__), name)
        globals()[name] = value          # once: later look-ups do not come here
        return value
    if not name.startswith("_") and importlib.util.find_spec(f"{__name__}.{name}") is not None:
        return importlib.import_module(f".{name}", __name__)      # tpv_sym.sim etc., as after an eager import
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__():
    return sorted(set(globals()) | set(__all__))
