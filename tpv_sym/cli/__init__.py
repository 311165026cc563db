"""The ``tpv-sym`` command line (L6)."""
from .app import main

__all__ = ["main"]
