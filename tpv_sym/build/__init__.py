"""Compiling generated C: the compiler, the checksummed cache, loading (L3)."""
