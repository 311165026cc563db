"""Adapters that let other simulators and flight stacks call tpv_sym.Controller."""

__all__ = []
