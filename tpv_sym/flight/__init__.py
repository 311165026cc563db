"""The controller for flight code: ``Controller`` and the frame conversions (L4)."""

__all__ = []
