"""Simulation of the closed loop: ``simulate()`` and its backends, results, replay (L4)."""

__all__ = []
