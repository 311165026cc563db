"""Compiling generated C: the compiler, the checksummed cache, loading (L3)."""

__all__ = []
