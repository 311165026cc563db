"""tpv_sym: the TPV tracking controller of Kabiri, Atrianfar & Menhaj (Nonlinear
Dynamics, 2017) as exact CasADi models, simulated with CVODES.

Blocks of the paper's Fig. 1, one module each: reference, translational
(+ projection), extraction, attitude, plant; composed in closed_loop.
"""
from .assumptions import assumption2_bounds
from .closed_loop import controller_function, plant_function, closed_loop_function
from .controller import Controller
from .disturbances import Disturbance
from .params import ParameterError, Params
from .reference import Reference, helix
from .replay import replay
from .simulate import DEFAULT_SEED, SimulationResult, initial_state, simulate

__all__ = ["assumption2_bounds", "Params", "ParameterError", "Reference", "Disturbance", "helix", "simulate",
           "SimulationResult", "initial_state", "DEFAULT_SEED", "controller_function",
           "plant_function", "closed_loop_function", "Controller", "replay"]
__version__ = "0.1.0"
