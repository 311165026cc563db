"""Exact replay of an earlier run from its params.json.

``replay(path)`` reads ``path`` (a run folder holding params.json, or the file itself),
and calls ``simulate`` with everything the file records: the parameters, x(0) (by its
seed when it had one, checked against the recorded x(0)), the horizon, the output
step, the disturbance scale, the CVODES tolerances, chunk length and step limit, and
the right-hand side used (compiled C or the SX virtual machine).  The same inputs on
the same machine and CasADi give a bit-identical trajectory (tests/test_replay.py).

Runs with a user-supplied reference or disturbance cannot be replayed from the file
(a CasADi expression of time is not recorded); they are refused with one line.
"""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from ..errors import ParameterError
from ..params.core import Params, read_json
from .run import initial_state, simulate
from .settings import Settings

__all__ = ["SETTINGS", "params_file", "load", "replay", "recorded_trajectory"]

SETTINGS = ("dt", "rtol", "atol", "chunk", "max_num_steps", "dist_scale")


def params_file(path) -> Path:
    """The params.json of ``path`` (a run folder or the file itself)."""
    p = Path(path)
    if p.is_dir():
        p = p / "params.json"
    if not p.is_file():
        raise ParameterError("replay", f"no params.json at {str(path)!r} (give a run folder or its params.json)")
    return p


def load(path) -> dict:
    """The keyword arguments of ``simulate`` that repeat the run recorded at ``path``."""
    p = params_file(path)
    try:
        text = p.read_text()
    except (OSError, UnicodeDecodeError) as e:
        raise ParameterError("replay", f"{p}: not a readable params.json ({e})") from None
    doc = read_json(text, f"{p}", "replay")
    missing = [k for k in ("params", "x0", "t_final", "settings") if k not in (doc if isinstance(doc, dict) else {})]
    if missing:
        raise ParameterError("replay", f"{p}: not the params.json of a run (missing {', '.join(missing)})")
    settings = doc["settings"]
    if not isinstance(settings, dict):
        raise ParameterError("replay", f"{p}: settings must be an object, got {type(settings).__name__}")
    if settings.get("scenario", "section5") != "section5":
        raise ParameterError("replay", f"{p}: the run used a custom reference or disturbance, which params.json "
                             "does not record; call simulate() with them and these settings")
    absent = [k for k in SETTINGS if k not in settings]
    if absent:
        raise ParameterError("replay", f"{p}: settings lack {', '.join(absent)}")
    for k in ("compiled", "native"):
        if k in settings and not isinstance(settings[k], bool):
            raise ParameterError("replay", f"{p}: settings.{k} must be true or false, got {settings[k]!r}")
    # values pass unconverted: simulate() checks each (a float() or int() here would turn a
    # mistyped "abc" into an internal error and true/false strings into True)
    kw = {"settings": Settings.from_record(settings), "dist_scale": settings["dist_scale"]}
    kw["params"] = Params.from_dict(doc["params"])
    if isinstance(doc.get("derivation"), dict):
        kw["params"] = kw["params"].replace(derivation=doc["derivation"])
    kw["t_final"] = doc["t_final"]
    seed = doc.get("seed")
    if seed is not None:
        try:
            x0 = np.asarray(doc["x0"], dtype=float)
        except (TypeError, ValueError):
            raise ParameterError("replay", f"{p}: x0 must be a list of 13 numbers") from None
        if x0.shape != initial_state(seed).shape or not np.array_equal(initial_state(seed), x0):
            raise ParameterError("replay", f"{p}: x0 is not the draw of seed {seed}")
        kw["seed"] = seed
    else:
        kw["x0"], kw["seed"] = doc["x0"], None    # checked by simulate (run.check_state)
    return kw


def replay(path, **overrides):
    """Repeat the run recorded in ``path`` (a run folder or its params.json) exactly;
    ``overrides`` (e.g. progress=True) are passed on to ``simulate``."""

    kw = load(path)
    named = {k: overrides.pop(k) for k in list(overrides) if k in Settings.__dataclass_fields__}
    if named:                                    # e.g. replay(path, dt=0.02): a changed setting
        kw["settings"] = kw["settings"].replace(**named)
    return simulate(**{**kw, **overrides})


def recorded_trajectory(path) -> dict | None:
    """The trajectory record (file, rows, sha256) of the params.json at ``path``, if any."""
    doc = json.loads(params_file(path).read_text())
    return doc.get("trajectory")
