"""Files: trajectory.csv and params.json of a run (issue #2, item 7)."""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from .layout import CSV_COLUMNS


def trajectory_table(result) -> np.ndarray:
    """The rows of trajectory.csv: t, x, xc, ref, F, T, Gamma, Q_d, omega_d."""
    s = result.signals
    table = np.column_stack([result.t, result.x, result.xc, result.ref, s["F"], s["T"],
                             s["Gamma"], s["Q_d"], s["omega_d"]])
    assert table.shape[1] == len(CSV_COLUMNS)
    return table


def write_trajectory(result, path) -> Path:
    path = Path(path)
    np.savetxt(path, trajectory_table(result), delimiter=",", header=",".join(CSV_COLUMNS),
               comments="", fmt="%.17g")
    return path


def read_trajectory(path) -> dict:
    """trajectory.csv as a dict column -> array."""
    data = np.genfromtxt(path, delimiter=",", names=True)
    return {name: data[name] for name in data.dtype.names}


def write_params(result, path) -> Path:
    """Every parameter, the initial state and the run settings, to reproduce the run."""
    path = Path(path)
    doc = {"params": result.params.to_dict(), "x0": result.x0.tolist(), "seed": result.seed,
           "t_final": result.t_final, "settings": result.settings,
           "status": result.status, "reason": result.reason}
    path.write_text(json.dumps(doc, indent=2) + "\n")
    return path
