"""One settings object for a run: which backend and how it integrates.  ``simulate()``
takes it (or builds it from its keywords), the result records it (``result.settings``,
params.json) and ``replay`` reads it back."""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from ..errors import ParameterError
from ..checks import finite

__all__ = ["Settings", "MAX_NUM_STEPS_LIMIT", "positive"]

MAX_NUM_STEPS_LIMIT = 10**9


def positive(name, val) -> float:
    """A finite number > 0 (Python or NumPy scalar), as float; else ParameterError naming it."""
    return finite(name, val, gt=0)


@dataclass(frozen=True)
class Settings:
    """integrator: a name of sim.backends.BACKENDS ("casadi", "native", "sampled"), or None for
    the automatic choice (sampled with a sample_rate; else native when it can be built and
    ``compiled`` is not False; else casadi).  dt: the output step [s]; rtol, atol, chunk [s],
    max_num_steps, compiled: CVODES (casadi and native); sample_rate [Hz], substeps: the
    sampled-data backend."""

    integrator: str | None = None
    dt: float = 0.01
    rtol: float = 1e-8
    atol: float = 1e-8
    chunk: float = 0.25
    max_num_steps: int = 20000
    compiled: bool | None = None
    sample_rate: float | None = None
    substeps: int = 1

    def checked(self) -> "Settings":
        """The settings with numbers as floats/ints; ParameterError naming a bad one."""
        mns = self.max_num_steps
        if isinstance(mns, np.integer):
            mns = int(mns)
        if isinstance(mns, bool) or not isinstance(mns, int) or not 1 <= mns <= MAX_NUM_STEPS_LIMIT:
            raise ParameterError("max_num_steps", f"must be an integer in [1, {MAX_NUM_STEPS_LIMIT}], got {mns!r}")
        return dataclasses.replace(self, dt=positive("dt", self.dt), rtol=positive("rtol", self.rtol),
                                   atol=positive("atol", self.atol), chunk=positive("chunk", self.chunk),
                                   max_num_steps=mns)

    def replace(self, **changes) -> "Settings":
        return dataclasses.replace(self, **changes)

    @classmethod
    def from_record(cls, record: dict) -> "Settings":
        """The settings of a run's recorded ``settings`` (params.json), old records included
        (without "integrator": native False keeps the CasADi path, a sample_rate the sampled one).
        A native run is replayed by the automatic choice, which takes the native driver where it
        can be built and the same CVODES settings on CasADi's interface elsewhere."""
        kw = {f.name: record[f.name] for f in dataclasses.fields(cls) if record.get(f.name) is not None}
        if "integrator" not in kw and record.get("native") is False and record.get("sample_rate") is None:
            kw["integrator"] = "casadi"
        if kw.get("integrator") == "native":
            kw.pop("integrator")
        return cls(**kw)          # values unconverted: simulate() checks each
