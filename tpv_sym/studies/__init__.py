"""Studies over many runs: Monte Carlo batches, executors, gain tuning (L5)."""

__all__ = []
