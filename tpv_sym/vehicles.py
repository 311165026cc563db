"""Moved to ``tpv_sym.params.vehicles``; this old path forwards there and warns once."""
from ._moved import forward

forward(__name__, "tpv_sym.params.vehicles")


def for_vehicle(*args, **kwargs):
    """The old spelling of ``Params.for_vehicle(...)``."""
    from .params.core import Params
    return Params.for_vehicle(*args, **kwargs)
