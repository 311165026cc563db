"""tpv_sym: the TPV tracking controller of Kabiri, Atrianfar & Menhaj (Nonlinear
Dynamics, 2017) as exact CasADi models, simulated with CVODES.

Blocks of the paper's Fig. 1, one module each: reference, translational
(+ projection), extraction, attitude, plant; composed in closed_loop.
"""
from .params.assumptions import assumption2_bounds
from .model.closed_loop import controller_function, plant_function, closed_loop_function
from .flight.controller import Controller
from .model.disturbances import Disturbance
from .errors import ParameterError
from .params.core import Params
from .model.reference import Reference, helix
from .sim.replay import replay
from .sim.run import DEFAULT_SEED, SimulationResult, initial_state, simulate

__all__ = ["assumption2_bounds", "Params", "ParameterError", "Reference", "Disturbance", "helix", "simulate",
           "SimulationResult", "initial_state", "DEFAULT_SEED", "controller_function",
           "plant_function", "closed_loop_function", "Controller", "replay"]
__version__ = "0.1.0"
