"""C export of the controller, plant, reference, allocation and sampled step (L3)."""
from .export import exported_functions, generate, write_sampled

__all__ = ["generate", "write_sampled", "exported_functions"]
