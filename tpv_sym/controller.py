"""Moved to ``tpv_sym.flight.controller``; this old path forwards there and warns once."""
from ._moved import forward

forward(__name__, "tpv_sym.flight.controller")
