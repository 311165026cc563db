"""Moved to ``tpv_sym.cli.tune``; this old path forwards there and warns once."""
from ._moved import forward

forward(__name__, "tpv_sym.cli.tune")
