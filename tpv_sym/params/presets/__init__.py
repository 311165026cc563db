"""The shipped parameter sets, one TOML file each (``tpv-sym presets`` lists them)."""

__all__ = []
