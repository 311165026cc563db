"""The registry of simulation backends.  ``simulate()`` validates its inputs once, then
hands a Job to the backend that Settings.integrator names (or the automatic choice);
every backend returns an Outcome, from which simulate builds the one SimulationResult.

A new backend: a function ``run(job) -> Outcome`` registered here with ``register(name,
run, describe, available)``; tests/test_backends.py then runs it on Section 5 and checks
it returns the same fields and failure names as the others."""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, NamedTuple

import numpy as np

from ..errors import ParameterError

__all__ = ["Job", "Outcome", "Backend", "BACKENDS", "register", "get", "describe"]


@dataclass(frozen=True)
class Job:
    """A validated run: everything a backend needs."""

    params: object           # Params
    reference: object
    disturbance: object
    x0: np.ndarray
    t_final: float
    n_total: int             # output steps t_final / dt
    dist_scale: float
    settings: object         # Settings (checked)
    progress: bool
    insist: bool = False     # the backend was asked for by name: do not fall back


class Outcome(NamedTuple):
    """What a backend computed: the states z = [x, xc] and the reference and signals at the
    output times, and how the run ended (status None unless it failed)."""

    Z: np.ndarray
    ref: np.ndarray
    signals: dict
    status: str | None
    code: str
    reason: str
    stats: dict
    record: dict             # backend-specific entries of result.settings
    interrupted: BaseException | None = None


@dataclass(frozen=True)
class Backend:
    name: str
    run: Callable            # Job -> Outcome
    describe: Callable       # stats -> one line for `tpv-sym simulate`
    available: Callable      # () -> None, or why not


BACKENDS: dict[str, Backend] = {}


def register(name: str, run, describe, available=lambda: None) -> Backend:
    BACKENDS[name] = Backend(name, run, describe, available)
    return BACKENDS[name]


def get(name: str) -> Backend:
    if name not in BACKENDS:
        raise ParameterError("integrator", f"must be one of {', '.join(BACKENDS)}, got {name!r}")
    return BACKENDS[name]


def describe(result) -> str:
    """The backend's line about a result (what integrated it, how much work, how long)."""
    name = result.stats.get("integrator")
    return BACKENDS[name].describe(result.stats) if name in BACKENDS else ""
