"""FMI 2.0 export: the sampled controller (co-simulation) and the closed loop (model exchange) (L3).

See tpv_sym/fmu/README.md for the variables, how each FMU was tested and how to import it
into Simulink, OpenModelica or Dymola."""
from .export import (CLOSED_LOOP_ID, CONTROLLER_ID, DEFAULT_SAMPLE_RATE, build_closed_loop_fmu,
                     build_controller_fmu)

__all__ = ["build_controller_fmu", "build_closed_loop_fmu", "CONTROLLER_ID", "CLOSED_LOOP_ID",
           "DEFAULT_SAMPLE_RATE"]
