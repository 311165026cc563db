"""Parameters: ``Params`` (the Section 5 values by default), the assumptions they must
satisfy, the vehicle derivation and the shipped presets (L2)."""
from .core import POSITIVE, ParameterError, Params

__all__ = ["Params", "ParameterError", "POSITIVE"]
