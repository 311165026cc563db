"""The blocks of the paper's Fig. 1 as plain functions of CasADi symbols, and the closed-loop
Functions every backend shares (L1: imports casadi, numpy and the leaves only)."""

__all__ = []
