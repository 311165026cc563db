"""Gain search for the region of attraction (``tpv-sym tune``).

A multi-objective Optuna study over the controller's gains (k1, k2, k3, c1, c2, kq,
um1, sigma1, sigma2, epsilon by default; any numeric parameter can be added with a
bound).  Every trial simulates the same ``draws`` initial conditions (seeds
``search_seed`` ...) on a short horizon, through the executors of ``montecarlo``
(batch.run_one on a process pool or Dask), and scores

  1. the converged fraction (maximised),
  2. the median t_conv of its converged runs (minimised; the horizon if none converges),
  3. max |F_i|/Um over its runs: how close F (9) comes to its box, the margin against
     the failure mode F_saturation (minimised),

and records peak thrust T (63), peak ||Gamma|| (44), t_conv q95 and the failures by
reason, and the smoothness of the commands: per run the mean rates |dT/dt| [N/s] and
||dGamma/dt|| [N m/s] over the output samples (batch.command_rates), per trial their medians
over the draws (``T_rate_q50``, ``Gamma_rate_q50``; ``command_rate`` = Gamma_rate_q50, the
body moment, where the limit cycles of an attitude loop show).  ``max_command_rate`` [N m/s]
(``--max-command-rate``) makes it a constraint: a trial whose command_rate exceeds it is
infeasible (Optuna's constraints_func, so TPE learns it), ranked after every feasible trial and
never validated while a feasible one exists.  A trial whose first ``prune_after`` draws
all fail is hopeless and is pruned (state PRUNED, the rest of its draws cancelled).

The study lives in ``out/optuna.db`` (SQLite): Ctrl-C keeps every finished trial and
rerunning the same command resumes the study until ``n_trials`` trials are finished.

Held-out validation: the best ``validate_top`` trials (most converged, then fastest)
and the baseline (the preset ``base``, the paper's ``section5`` by default, with the
overrides of ``--params FILE``, which are trial 0 of the search too) are re-run with ``batch.run_study``
on ``validate_draws`` fresh draws of the Section 5 distribution over the full
horizon (seeds ``validate_seed`` ..., disjoint from the search seeds, checked), and
the best validated one also on as many fresh draws of the wide distribution
(p(0) in [-20, 20]^3, v(0) in [-4, 4]^3; seeds after those).  Only these figures are
reported; a set whose validated fraction lies below the 95 % Wilson interval of its
search fraction is flagged ``overfitted``.  Outputs (all under ``out``): trials.csv,
summary.json, pareto.png, region_of_attraction_section5.png and _wide.png, validation/<name>/
(the runs.csv and summary.json of montecarlo) and preset_<name>.toml.
"""
from __future__ import annotations

import contextlib
import csv
import fcntl
import io
import json
import math
import os
import re
import shlex
import sys
import time
from concurrent.futures import wait
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from .. import interrupt, verify
from ..checks import finite
from ..files import atomic_write, check_output_dir, read_runs
from ..model.disturbances import section5
from ..model.reference import helix
from ..progress import bar as progress_bar
from .batch import Study, close_executor, make_executor, run_one, run_study
from ..errors import ParameterError
from ..params.core import Params

__all__ = ["DEFAULT_BOUNDS", "LAWS", "WIDE_P0", "WIDE_V0", "TRIAL_FIELDS", "TuneConfig", "wilson", "metrics",
           "evaluate", "open_study", "finished", "search", "trial_rows", "write_trials", "ranked",
           "validate_one", "run", "targets", "feasible", "THEOREM_ENTRIES", "theory_conditions", "write_preset",
           "command_line", "markdown_table"]

# name -> (low, high, log): the default search space.  Bounds: wide enough to contain the
# paper's value and an order of magnitude around the parameters that decide saturation
# (k1 in f_d (15), um1 against Um, kq/c2 for the attitude turn, sigma1/sigma2 the
# boundary layers of (16), (30)); um1 stays inside Assumption 2 (> sup||b|| = 0.26).
DEFAULT_BOUNDS = {
    "k1": (0.1, 8.0, True), "k2": (0.1, 10.0, True), "k3": (0.5, 50.0, True),
    "c1": (0.2, 10.0, True), "c2": (0.2, 20.0, True), "kq": (0.5, 50.0, True),
    "um1": (0.3, 5.0, True), "sigma1": (1e-3, 1.0, True), "sigma2": (1e-3, 1.0, True),
    "epsilon": (0.5, 20.0, True),
}
LAWS = ("paper", "variant", "search")   # shortest_rotation 0, 1, or a categorical choice
WIDE_P0, WIDE_V0 = 20.0, 4.0
TRIAL_FIELDS = ["number", "state", "pruned", "n_draws", "converged", "converged_fraction", "t_conv_q50",
                "t_conv_q95", "peak_T", "peak_Gamma_q50", "peak_Gamma", "max_F_over_Um", "T_rate_q50",
                "Gamma_rate_q50", "command_rate", "feasible", "failures", "wall_s"]


@dataclass
class TuneConfig:
    """Every bound, prior and budget of a search (the CLI options of ``tpv-sym tune``)."""

    out: str = "tune"
    n_trials: int = 24               # finished (complete or pruned) trials of the study
    draws: int = 24                  # initial conditions per trial (the same for every trial)
    horizon: float = 40.0            # s, search horizon (convergence = ||p~|| < 5 cm until then)
    prune_after: int = 6             # prune a trial whose first prune_after draws all fail (0: never)
    search_seed: int = 0             # search draws: seeds search_seed ... search_seed + draws - 1
    sampler_seed: int = 0            # seed of Optuna's TPE sampler
    startup_trials: int = 12         # random trials before TPE models the front
    law: str = "paper"               # paper (shortest_rotation = 0), variant (1), search (categorical)
    bounds: dict = field(default_factory=lambda: dict(DEFAULT_BOUNDS))
    fixed: dict = field(default_factory=dict)
    p0_box: float = 10.0             # search distribution (Section 5 by default)
    v0_box: float = 2.0
    perturb_mass: float = 0.0
    perturb_inertia: float = 0.0
    dist_scale: tuple = (1.0, 1.0)
    validate_top: int = 1            # how many of the best trials are validated
    validate_draws: int = 1000       # fresh draws per validation distribution
    validate_seed: int = 1_000_000   # Section 5 validation: seeds validate_seed ...; wide: the next block
    validate_horizon: float = 100.0
    wide: bool = True                # also validate the best on the wide distribution
    preset_name: str = "tuned"
    base: str = "section5"           # preset the search starts from (and the baseline it is measured against)
    overrides: dict = field(default_factory=dict)   # values over the base preset (--params FILE): the start too
    overrides_from: str = ""         # the file the overrides came from (for the reports)
    theory_samples: int = 1000       # verifier samples per preset for Theorem 1's conditions (item 4)
    max_command_rate: float | None = None   # N m/s: constraint on a trial's median mean ||dGamma/dt|| (None: off)

    # ---- derived ---------------------------------------------------------------
    def search_seeds(self) -> range:
        return range(self.search_seed, self.search_seed + self.draws)

    def validation_seeds(self) -> range:
        return range(self.validate_seed, self.validate_seed + self.validate_draws)

    def wide_seeds(self) -> range:
        return range(self.validate_seed + self.validate_draws, self.validate_seed + 2 * self.validate_draws)

    def validate(self) -> "TuneConfig":
        for name in ("n_trials", "draws", "validate_draws", "theory_samples"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int) or v < 1:
                raise ParameterError(name, f"must be a positive integer, got {v!r}")
        for name in ("prune_after", "search_seed", "sampler_seed", "startup_trials", "validate_top",
                     "validate_seed"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int) or v < 0:
                raise ParameterError(name, f"must be a non-negative integer, got {v!r}")
        for name in ("horizon", "validate_horizon", "p0_box", "v0_box"):
            finite(name, getattr(self, name), gt=0)
        if self.max_command_rate is not None:
            finite("max_command_rate", self.max_command_rate, gt=0, unit="N m/s")
        if not isinstance(self.overrides, dict):
            raise ParameterError("params", f"overrides must be a dict of name: value, got {type(self.overrides).__name__}")
        if not isinstance(self.preset_name, str) or not re.fullmatch(r"[A-Za-z0-9_][A-Za-z0-9_.-]{0,63}",
                                                                      self.preset_name):
            # it names out/preset_<name>.toml, written after the whole search: a '/' or a newline
            # would fail there (or write elsewhere), so it is checked now
            raise ParameterError("preset_name", f"must be letters, digits, '_', '.' or '-' (at most 64, not starting "
                                 f"with '.' or '-'), got {self.preset_name!r}")
        if self.law not in LAWS:
            raise ParameterError("law", f"must be one of {', '.join(LAWS)}, got {self.law!r}")
        known = set(Params().to_dict())
        for name, (lo, hi, log) in self.bounds.items():
            if name not in known or name in ("J", "u0", "shortest_rotation"):
                raise ParameterError("bound", f"{name!r} is not a scalar parameter of Params")
            if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi) or (log and lo <= 0):
                raise ParameterError("bound", f"{name}: need finite low < high (and low > 0 for a log prior), "
                                     f"got {lo}:{hi}")
        for name in self.fixed:
            if name not in known:
                raise ParameterError("fix", f"{name!r} is not a parameter of Params")
        seeds = [("search", self.search_seeds()), ("validation", self.validation_seeds())]
        if self.wide:
            seeds.append(("wide validation", self.wide_seeds()))
        for i, (na, a) in enumerate(seeds):
            for nb, b in seeds[i + 1:]:
                if a.start < b.stop and b.start < a.stop:
                    raise ParameterError("validate_seed", f"the {na} seeds [{a.start}, {a.stop}) overlap the {nb} "
                                         f"seeds [{b.start}, {b.stop}): held-out draws must be fresh")
        base = self.base_params()
        # the limits of every study the search and the validation will run, before any work:
        # horizon rows (sim.run.check_horizon), the perturbations within Assumption 1, run counts
        _checked("horizon", self.search_study(base).validate)
        if self.validate_top:
            for wide in ((False, True) if self.wide else (False,)):
                _checked("validate_horizon", _validation_study(self, base, wide).validate)
        return self

    def start_params(self) -> Params:
        """The base preset with the overrides: trial 0 of the search and the baseline of the validation."""
        return Params.from_dict(self.overrides, base=Params.preset(self.base)).validate()

    def baseline_name(self) -> str:
        """The baseline's name in the validation and the reports: the preset, and the overrides' file."""
        if not self.overrides:
            return self.base
        return f"{self.base}+{Path(self.overrides_from).stem or 'overrides'}"

    def base_params(self) -> Params:
        """start_params with the fixed values and the law of the search."""
        P = self.start_params()
        if self.fixed:
            P = Params.from_dict(self.fixed, base=P)
        if self.law != "search":
            P = P.replace(shortest_rotation=1.0 if self.law == "variant" else 0.0)
        return P.validate()

    def search_study(self, params: Params) -> Study:
        return Study(n=self.draws, seed=self.search_seed, t_final=self.horizon, params=params,
                     p0_box=self.p0_box, v0_box=self.v0_box, perturb_mass=self.perturb_mass,
                     perturb_inertia=self.perturb_inertia, dist_scale_min=self.dist_scale[0],
                     dist_scale_max=self.dist_scale[1])

    def to_dict(self) -> dict:
        d = asdict(self)
        d["bounds"] = {k: list(v) for k, v in self.bounds.items()}
        d["dist_scale"] = list(self.dist_scale)
        return d


def _checked(horizon_name: str, check) -> None:
    """check(), its errors about a run's horizon named as the tune option that sets it."""
    try:
        check()
    except ParameterError as e:
        if e.parameter not in ("t_final", "dt"):
            raise
        raise ParameterError(horizon_name, str(e).split(": ", 1)[-1] + " (output step 0.01 s)") from None


def wilson(k: int, n: int, z: float = 1.959964) -> tuple[float, float]:
    """95 % Wilson score interval of a binomial proportion k/n."""
    if n == 0:
        return (0.0, 1.0)
    p = k / n
    d = 1 + z * z / n
    c = (p + z * z / (2 * n)) / d
    h = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / d
    return (max(0.0, c - h), min(1.0, c + h))


def metrics(rows, horizon: float) -> dict:
    """Scores of a set of runs (rows of batch.run_one)."""
    conv = [r for r in rows if r["status"] == "converged"]
    tc = np.array([r["t_conv"] for r in conv], dtype=float)
    fails: dict = {}
    for r in rows:
        if r["status"] != "converged":
            key = r["reason"] or r["status"]
            fails[key] = fails.get(key, 0) + 1

    def _finite(key, agg):
        v = np.array([r.get(key, math.nan) for r in rows], dtype=float)
        v = v[np.isfinite(v)]
        return float(agg(v)) if v.size else math.nan
    return {"n_draws": len(rows), "converged": len(conv),
            "converged_fraction": len(conv) / len(rows) if rows else 0.0,
            "t_conv_q50": float(np.median(tc)) if tc.size else float(horizon),
            "t_conv_q95": float(np.quantile(tc, 0.95)) if tc.size else float(horizon),
            "peak_T": _finite("max_T", np.max), "peak_Gamma": _finite("max_Gamma", np.max),
            "peak_Gamma_q50": _finite("max_Gamma", np.median),
            "max_F_over_Um": _finite("max_F_over_Um", np.max),
            "T_rate_q50": _finite("T_rate", np.median), "Gamma_rate_q50": _finite("Gamma_rate", np.median),
            "command_rate": _finite("Gamma_rate", np.median), "failures": fails}


def feasible(m: dict, max_command_rate: float | None) -> bool:
    """Whether a trial's metrics meet the smoothness constraint (always, without one; a trial
    without a finite command_rate, every draw rejected, only when unconstrained)."""
    if max_command_rate is None:
        return True
    r = m.get("command_rate", math.nan)
    return bool(math.isfinite(r) and r <= max_command_rate)


def _constraints_kw(optuna, cfg) -> dict:
    """TPESampler's keyword for the smoothness constraint: none with Optuna >= 5, whose trials
    carry their constraint (Trial.set_constraint), or without a constraint; else constraints_func."""
    if cfg.max_command_rate is None or hasattr(optuna.trial.Trial, "set_constraint"):
        return {}
    return {"constraints_func": _constraint}


def _constraint(trial) -> tuple:
    """Optuna's constraints_func: <= 0 is feasible (command_rate - max_command_rate)."""
    return (float(trial.user_attrs.get("constraint", 0.0)),)


def evaluate(study: Study, executor, prune_after: int = 0) -> tuple[dict, bool]:
    """Run the draws of ``study``; return (metrics, pruned).  Pruned: the first
    ``prune_after`` draws (by index) all failed, and the rest were cancelled."""
    futures = [executor.submit(run_one, study, i) for i in range(study.n)]

    def results(fs):
        pending = set(fs)
        while pending:           # short waits: a swallowed signal ends the trial, not only the next one
            _, pending = wait(pending, timeout=0.5)
            interrupt.check()
        return [f.result() for f in fs]
    try:
        if 0 < prune_after < study.n:
            rows = results(futures[:prune_after])
            if not any(r["status"] == "converged" for r in rows):
                for f in futures[prune_after:]:
                    f.cancel()
                return metrics(rows, study.t_final), True
        rows = results(futures)
    except BaseException:
        for f in futures:
            f.cancel()
        raise
    return metrics(rows, study.t_final), False


# ---- the Optuna study -----------------------------------------------------------------
def _optuna():
    try:
        import optuna
    except ModuleNotFoundError:
        raise ParameterError("tune", "optuna is not installed: pip install 'tpv_sym[tune]'") from None
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    return optuna


def _suggest(trial, cfg: TuneConfig, base: Params) -> Params:
    kw = {}
    for name, (lo, hi, log) in cfg.bounds.items():
        if name not in cfg.fixed:
            kw[name] = trial.suggest_float(name, lo, hi, log=log)
    if cfg.law == "search":
        kw["shortest_rotation"] = float(trial.suggest_categorical("shortest_rotation", [0, 1]))
    return base.replace(**kw)


def open_study(cfg: TuneConfig, n_existing_hint: int = 0):
    optuna = _optuna()
    out = Path(cfg.out)
    out.mkdir(parents=True, exist_ok=True)
    db = out / "optuna.db"
    storage = f"sqlite:///{db.resolve()}"
    try:
        probe = optuna.create_study(study_name="tpv_tune", storage=storage, load_if_exists=True,
                                    directions=["maximize", "minimize", "minimize"])
        n_old = len(probe.trials)
        # Reseed by the number of stored trials, so a resumed run does not repeat the random start.
        sampler = optuna.samplers.TPESampler(seed=cfg.sampler_seed + n_old, n_startup_trials=cfg.startup_trials,
                                             multivariate=True,
                                             **_constraints_kw(optuna, cfg))
        study = optuna.load_study(study_name="tpv_tune", storage=storage, sampler=sampler)
        stored = study.user_attrs.get("config")
    except KeyboardInterrupt:
        raise
    except Exception as e:        # SQLAlchemy/sqlite3/Optuna errors: a damaged or foreign file
        if isinstance(e, ParameterError):
            raise
        msg = " ".join(str(e).split())[:160]
        raise ParameterError("out", f"{str(db)!r} is not a readable Optuna study of tpv-sym ({type(e).__name__}: "
                             f"{msg}); move it away to start a new study, or use another --out") from None
    key = {k: v for k, v in cfg.to_dict().items() if k in ("draws", "horizon", "search_seed", "law", "bounds",
                                                           "fixed", "p0_box", "v0_box", "base")}
    if cfg.overrides:                           # (absent: a study stored before --params existed)
        key["overrides"] = cfg.overrides
    if cfg.max_command_rate is not None:        # (absent: a study stored before the constraint existed)
        key["max_command_rate"] = cfg.max_command_rate
    if stored is None:
        study.set_user_attr("config", key)
        # trial 0: the base preset's own gains (Section 5 by default), the reference point of the front
        base = cfg.base_params()
        point = {k: getattr(base, k) for k in cfg.bounds if k not in cfg.fixed
                 and cfg.bounds[k][0] <= getattr(base, k) <= cfg.bounds[k][1]}
        if cfg.law == "search":
            point["shortest_rotation"] = 0
        study.enqueue_trial(point)
    elif stored != key:
        diff = sorted(k for k in key if stored.get(k) != key[k])
        raise ParameterError("out", f"{out} holds a study with other settings ({', '.join(diff)}); "
                             f"use another --out or the same settings to resume")
    return study


def finished(study) -> list:
    from optuna.trial import TrialState
    return [t for t in study.trials if t.state in (TrialState.COMPLETE, TrialState.PRUNED)]


def search(cfg: TuneConfig, executor, progress=True) -> tuple[object, bool]:
    """Run (or resume) the study until cfg.n_trials trials are finished.  Returns
    (study, interrupted)."""
    optuna = _optuna()
    study = open_study(cfg)
    base = cfg.base_params()
    remaining = cfg.n_trials - len(finished(study))
    bar = _bar(max(remaining, 0), "search", "trial", not progress)

    def objective(trial):
        interrupt.check()      # a signal whose KeyboardInterrupt was swallowed (e.g. in SQLAlchemy's GC callbacks)
        P = _suggest(trial, cfg, base)
        t0 = time.perf_counter()
        m, pruned = evaluate(cfg.search_study(P), executor, cfg.prune_after)
        m["wall_s"] = time.perf_counter() - t0
        m["feasible"] = feasible(m, cfg.max_command_rate)
        if cfg.max_command_rate is not None:
            r = m["command_rate"]
            c = float(r - cfg.max_command_rate) if math.isfinite(r) else 1.0
            trial.set_user_attr("constraint", c)
            if hasattr(trial, "set_constraint"):            # Optuna >= 5 (older ones: constraints_func)
                trial.set_constraint("command_rate", c)
        for k, v in m.items():
            trial.set_user_attr(k, v)
        trial.set_user_attr("pruned", pruned)
        trial.set_user_attr("params", {k: getattr(P, k) for k in list(cfg.bounds) + ["shortest_rotation"]})
        if pruned:
            raise optuna.TrialPruned()
        return m["converged_fraction"], m["t_conv_q50"], m["max_F_over_Um"]

    def tick(study_, trial):
        interrupt.check()
        best = max((t.user_attrs.get("converged_fraction", 0) for t in finished(study_)), default=0)
        bar.update(1)
        bar.set_postfix_str(f"best {100 * best:.0f}% converged")

    interrupted = False
    try:
        # Optuna's bookkeeping between trials must not be interrupted in the middle (a
        # KeyboardInterrupt inside its _tell_with_warning ends in "UnboundLocalError:
        # updated_state", exit 70): the signal waits for interrupt.check() in the objective,
        # in its waits for the draws (every 0.5 s) or in the callback after the trial.
        if remaining > 0:
            with interrupt.guard():
                study.optimize(objective, n_trials=remaining, callbacks=[tick], catch=())
        interrupt.check()
    except KeyboardInterrupt:
        interrupted = True
        sys.stderr.write(f"\ninterrupted: keeping the {len(finished(study))} finished trials in "
                         f"{Path(cfg.out) / 'optuna.db'}\n")
    finally:
        bar.close()
    return study, interrupted


def _bar(total, desc, unit, quiet):
    return progress_bar(total, desc, unit=unit, quiet=quiet)


def trial_rows(study) -> list[dict]:
    rows = []
    for t in study.trials:
        a = t.user_attrs
        row = {"number": t.number, "state": t.state.name, "pruned": a.get("pruned", "")}
        for k in TRIAL_FIELDS[3:]:
            v = a.get(k, "")
            row[k] = ";".join(f"{r}:{n}" for r, n in sorted(v.items())) if k == "failures" and v != "" else v
        row.update(a.get("params", t.params))
        rows.append(row)
    return rows


def write_trials(study, cfg: TuneConfig, path) -> Path:
    rows = trial_rows(study)
    gains = list(cfg.bounds) + ["shortest_rotation"]
    fields = TRIAL_FIELDS[:3] + gains + TRIAL_FIELDS[3:]
    return _atomic_csv(path, fields, rows)


def ranked(study) -> list:
    """Finished, unpruned trials, best first: feasible (the smoothness constraint) before
    infeasible, then most converged, then the largest margin of F to its box (the failure
    mode), then the fastest median t_conv."""
    from optuna.trial import TrialState
    done = [t for t in study.trials if t.state == TrialState.COMPLETE]
    return sorted(done, key=lambda t: (not t.user_attrs.get("feasible", True), -t.values[0], t.values[2],
                                       t.values[1], t.number))


# ---- held-out validation ----------------------------------------------------------------
def _validation_study(cfg: TuneConfig, P: Params, wide: bool) -> Study:
    seeds = cfg.wide_seeds() if wide else cfg.validation_seeds()
    return Study(n=cfg.validate_draws, seed=seeds.start, t_final=cfg.validate_horizon, params=P,
                 p0_box=WIDE_P0 if wide else 10.0, v0_box=WIDE_V0 if wide else 2.0)


def validate_one(cfg: TuneConfig, name: str, P: Params, wide: bool, executor, progress=True) -> dict:
    """montecarlo on the held-out draws; reuses a finished earlier validation of the same
    parameters in the same folder (so a resumed tune does not redo it)."""
    study = _validation_study(cfg, P, wide)
    folder = Path(cfg.out) / "validation" / f"{name}_{'wide' if wide else 'section5'}"
    old = folder / "summary.json"
    if old.is_file():
        s = json.loads(old.read_text())
        if not s.get("interrupted") and s.get("params") == P.to_dict() and s.get("study", {}).get("seed") == study.seed \
                and s.get("runs") == study.n and s.get("study", {}).get("t_final") == study.t_final:
            return _validated(folder, s, study)
    s = run_study(study, folder, executor, progress=progress)
    v = _validated(folder, s, study)
    if v["interrupted"]:            # montecarlo kept its finished rows; stop here (the pool is gone)
        raise KeyboardInterrupt
    return v


def _validated(folder, summary, study) -> dict:
    rows = read_runs(folder / "runs.csv")
    for r in rows:
        for k in ("t_conv", "max_T", "max_Gamma", "max_F_over_Um", "T_rate", "Gamma_rate"):
            r[k] = float(r[k]) if r.get(k) not in ("", None) else (None if k == "t_conv" else math.nan)
    m = metrics(rows, study.t_final)
    conv = [r for r in rows if r["status"] == "converged"]
    m["peak_T_converged"] = max((r["max_T"] for r in conv), default=math.nan)
    m["peak_Gamma_converged"] = max((r["max_Gamma"] for r in conv), default=math.nan)
    m["ci95"] = list(wilson(m["converged"], m["n_draws"]))
    m["seeds"] = [study.seed, study.seed + study.n]
    m["interrupted"] = bool(summary.get("interrupted"))
    m["folder"] = str(folder)
    k1 = [float(r["min_kappa1"]) for r in rows if r.get("min_kappa1") not in ("", None)]
    m["min_kappa1"] = min(k1) if k1 else None
    m["unexplained_failures"] = sum(1 for r in rows if r["status"] == "failed" and not r["reason"])
    return m


@contextlib.contextmanager
def _exclusive(out: Path):
    """Hold out/.tpv-tune.lock (an flock, released by the kernel however the process ends):
    a second tune on the same folder would share optuna.db and overwrite the same outputs."""
    path = out / ".tpv-tune.lock"
    fd = os.open(path, os.O_RDWR | os.O_CREAT | os.O_NOFOLLOW, 0o644)
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            raise ParameterError("out", f"another tpv-sym tune is running on {str(out)!r} (it holds {path.name}); "
                                 "wait for it or use another --out") from None
        yield
    finally:
        os.close(fd)


def run(cfg: TuneConfig, executor=None, progress=True, command: str | None = None) -> dict:
    """Search, validate, write the outputs; returns summary.json's content.  One run per
    ``cfg.out`` at a time (a second is refused with ParameterError)."""
    cfg.validate()
    out = check_output_dir(cfg.out, "out")
    with _exclusive(out):
        return _run(cfg, executor, progress, command)


def _run(cfg: TuneConfig, executor, progress, command) -> dict:
    out = Path(cfg.out)
    own = executor is None
    executor = executor or make_executor("process", 2)
    t0 = time.perf_counter()
    summary = {"command": command, "config": cfg.to_dict(), "interrupted": False, "search": {}, "validation": {}}
    try:
        study, interrupted = search(cfg, executor, progress)
        write_trials(study, cfg, out / "trials.csv")
        summary["search"] = _search_summary(study, cfg)
        if interrupted:
            summary["interrupted"] = True
            return _finish(summary, cfg, t0)
        if cfg.validate_top == 0:                    # search only: nothing validated, nothing reported
            return _finish(summary, cfg, t0)
        best = ranked(study)[:cfg.validate_top]
        base_name = cfg.baseline_name()
        cands = [(f"trial{t.number}", cfg.base_params().replace(**_trial_changes(t, cfg)), t) for t in best]
        val = summary["validation"]
        try:
            val[base_name] = {}
            for name, P, t in cands:
                v = validate_one(cfg, name, P, False, executor, progress)
                lo, hi = wilson(t.user_attrs["converged"], t.user_attrs["n_draws"])
                v["search_fraction"] = t.user_attrs["converged_fraction"]
                v["overfitted"] = v["converged_fraction"] < lo
                val[name] = {"section5": v, "params": _trial_changes(t, cfg), "trial": t.number}
            if cands:
                chosen = max(cands, key=lambda c: (val[c[0]]["section5"]["converged_fraction"],
                                                   -val[c[0]]["section5"]["t_conv_q50"]))
                summary["best"] = chosen[0]
                # the best first (its figures are the ones the targets are about), then the
                # paper's gains on the same draws
                if cfg.wide:
                    val[chosen[0]]["wide"] = validate_one(cfg, chosen[0], chosen[1], True, executor, progress)
                val[base_name]["section5"] = validate_one(cfg, base_name, cfg.start_params(), False,
                                                          executor, progress)
                if cfg.wide:
                    val[base_name]["wide"] = validate_one(cfg, base_name, cfg.start_params(), True,
                                                          executor, progress)
                summary["targets"] = targets(val[chosen[0]], val[base_name])
                write_preset(out / f"preset_{cfg.preset_name}.toml", cfg, chosen[1], val[chosen[0]],
                             val[base_name], command, chosen[0])
        except KeyboardInterrupt:
            summary["interrupted"] = True
        if any(v.get(k, {}).get("interrupted") for v in val.values() for k in ("section5", "wide")):
            summary["interrupted"] = True
        val = summary["validation"] = {k: v for k, v in val.items() if v.get("section5")}
        summary["theory"] = {name: theory_conditions(cfg.start_params() if name == base_name else
                                                     cfg.base_params().replace(**val[name]["params"]),
                                                     val[name], cfg.theory_samples) for name in val}
        if not summary["interrupted"]:
            _plots(study, cfg, summary)
    finally:
        if own:
            close_executor(executor, wait=not summary["interrupted"])
    return _finish(summary, cfg, t0)


def _trial_changes(t, cfg: TuneConfig) -> dict:
    p = dict(t.user_attrs.get("params") or t.params)
    if cfg.law != "search":
        p.pop("shortest_rotation", None)
        p["shortest_rotation"] = 1.0 if cfg.law == "variant" else 0.0
    return {k: float(v) for k, v in p.items()}


def _search_summary(study, cfg) -> dict:
    from optuna.trial import TrialState
    states: dict = {}
    for t in study.trials:
        states[t.state.name] = states.get(t.state.name, 0) + 1
    r = ranked(study)
    return {"trials": len(study.trials), "by_state": states, "seeds": [cfg.search_seeds().start,
                                                                       cfg.search_seeds().stop],
            "best": [{"trial": t.number, "values": list(t.values), "converged": t.user_attrs["converged"],
                      "n_draws": t.user_attrs["n_draws"], "command_rate": t.user_attrs.get("command_rate"),
                      "feasible": t.user_attrs.get("feasible", True)} for t in r[:5]],
            "max_command_rate": cfg.max_command_rate,
            "feasible_trials": sum(bool(t.user_attrs.get("feasible", True)) for t in r),
            "pareto": [t.number for t in study.best_trials if t.state == TrialState.COMPLETE],
            "wall_s": float(sum(t.user_attrs.get("wall_s", 0.0) for t in study.trials))}


def targets(best: dict, paper: dict) -> dict:
    """The tuning targets, measured on the held-out draws: >= 99 % of the Section 5 draws converge, the
    median t_conv no slower than the paper's gains', >= 95 % of the wide draws, every failure explained."""
    s5, wide = best["section5"], best.get("wide")
    p5 = paper["section5"]
    return {
        "section5_99pct": {"value": s5["converged_fraction"], "met": s5["converged_fraction"] >= 0.99},
        "median_t_conv_not_slower": {"value": s5["t_conv_q50"], "paper": p5["t_conv_q50"] if p5["converged"] else None,
                                     "met": bool(p5["converged"]) and s5["t_conv_q50"] <= p5["t_conv_q50"]},
        "wide_95pct": {"value": wide["converged_fraction"] if wide else None,
                       "met": bool(wide) and wide["converged_fraction"] >= 0.95},
        "every_failure_has_a_reason": {"met": s5["unexplained_failures"] == 0
                                       and (not wide or wide["unexplained_failures"] == 0)},
    }


THEOREM_ENTRIES = ("Thm 1", "39", "35-39", "33 (corrected)", "48-52", "53-54")


def theory_conditions(P: Params, val: dict, samples: int = 1000, seed: int = 0) -> dict:
    """Item 4: which of Theorem 1's conditions, as corrected in VERIFICATION.md, the gains meet.

    Runs the verifier (tpv_sym.verify.run) with these gains (nu_eps = 0, the paper's law of
    (45)) and keeps its entries on Theorem 1's gain condition and the Lyapunov inequalities
    (39), (33 corrected), (52), (54); adds Assumption 2 / Um < g, and the k3 that the
    corrected (39) needs: k3 > lambda_max(A) + d2 with A = k2 h(s1) + phi1 + k1 I and
    ||phi1|| up to um1/(kappa1 sigma1) (VERIFICATION.md, '33 (corrected)'), so
    k3 > k2 + k1 + um1/(kappa1 sigma1) for the smallest kappa1 the runs reach (kappa1' <= 0
    (17), so kappa1 only decays; kappa1(0) gives the most favourable bound)."""
    out = {}
    try:
        P.replace(nu_eps=0.0).validate()
        P.check_assumption2(section5().sup_b(1000.0), helix().sup_acceleration(1000.0))
        out["assumption2_and_Um"] = {"holds": True}
    except ParameterError as e:
        out["assumption2_and_Um"] = {"holds": False, "why": str(e)}
    for e in verify.run(samples=samples, seed=seed, params=P.replace(nu_eps=0.0)):
        d = e.to_dict()
        if d["equation"] in THEOREM_ENTRIES:
            out[d["equation"]] = {"status": d["status"], "residual": d["residual"], "samples": d["samples"]}
    out["c1_kq_k2"] = {"value": P.c1 * P.kq * P.k2, "needed_above": 12 * P.g ** 2,
                       "holds": P.c1 * P.kq * P.k2 > 12 * P.g ** 2}
    k1min = [v.get("min_kappa1") for v in val.values() if isinstance(v, dict) and v.get("min_kappa1")]
    kmin = min(k1min) if k1min else None
    k3_at_k0 = P.k2 + P.k1 + P.um1 / (P.kappa1_0 * P.sigma1)
    out["k3_corrected_39"] = {"k3": P.k3, "needed_at_kappa1_0": k3_at_k0, "holds_at_kappa1_0": P.k3 > k3_at_k0,
                              "min_kappa1_measured": kmin,
                              "needed_at_min_kappa1": P.k2 + P.k1 + P.um1 / (kmin * P.sigma1) if kmin else None}
    if kmin:
        out["k3_corrected_39"]["holds_at_min_kappa1"] = P.k3 > out["k3_corrected_39"]["needed_at_min_kappa1"]
    return out


def _finish(summary, cfg, t0) -> dict:
    summary["wall_s"] = time.perf_counter() - t0
    with interrupt.finishing():        # a signal now waits for summary.json
        atomic_write(Path(cfg.out) / "summary.json", json.dumps(summary, indent=2, default=_json) + "\n")
    return summary


def _json(o):
    if isinstance(o, (np.floating, np.integer)):
        return o.item()
    if isinstance(o, range):
        return [o.start, o.stop]
    raise TypeError(type(o))


def _plots(study, cfg, summary):
    from ..plots import write_pareto, write_roa_comparison
    out = Path(cfg.out)
    paths = [write_pareto(trial_rows(study), out / "pareto.png", summary.get("best"))]
    best = summary.get("best")
    if best:
        for dist in ("section5", "wide"):
            a = summary["validation"][cfg.baseline_name()].get(dist)
            b = summary["validation"][best].get(dist)
            if a and b:
                paths.append(write_roa_comparison(
                    [Path(a["folder"]) / "runs.csv", Path(b["folder"]) / "runs.csv"],
                    [f"{cfg.baseline_name()} (the baseline)", f"{best} ({cfg.preset_name})"],
                    [cfg.start_params(), cfg.base_params().replace(**summary["validation"][best]["params"])],
                    out / f"region_of_attraction_{dist}.png"))
    summary["figures"] = [str(p) for p in paths]


# ---- presets ------------------------------------------------------------------------------
def write_preset(path, cfg: TuneConfig, P: Params, val: dict, paper: dict, command, trial_name) -> Path:
    """A preset TOML whose header says how it was found and what it achieved on held-out draws."""
    s5_values = Params().to_dict()            # the file lists every value that is not Section 5's
    changes = {k: v for k, v in P.to_dict().items() if v != s5_values[k]}

    def line(tag, v):
        if not v:
            return f"#   {tag}: not run"
        lo, hi = v["ci95"]
        return (f"#   {tag}: converged {v['converged']}/{v['n_draws']} = {100 * v['converged_fraction']:.1f} % "
                f"(95 % Wilson CI {100 * lo:.1f}-{100 * hi:.1f} %), t_conv median {v['t_conv_q50']:.2f} s, "
                f"q95 {v['t_conv_q95']:.2f} s, peak T {v['peak_T_converged']:.3g} N, peak ||Gamma|| "
                f"{v['peak_Gamma_converged']:.3g} N m, command rate {v.get('command_rate', math.nan):.3g} N m/s, "
                f"failures {v['failures'] or 'none'}, "
                f"seeds [{v['seeds'][0]}, {v['seeds'][1]})")
    head = [f"# Preset '{cfg.preset_name}': found by `tpv-sym tune` (tpv_sym/studies/tune.py), not the paper's values.",
            f"# Command: {command or '(Python API)'}",
            f"# Search: {cfg.n_trials} trials, {cfg.draws} draws per trial (seeds [{cfg.search_seed}, "
            f"{cfg.search_seed + cfg.draws})), horizon {cfg.horizon:g} s, TPE sampler seed {cfg.sampler_seed}, "
            f"law {cfg.law}" + ("" if cfg.max_command_rate is None else
                                f", command rate (median mean ||dGamma/dt||) <= {cfg.max_command_rate:g} N m/s")
            + f"; chosen: {trial_name}.",
            f"# Held-out validation ({cfg.validate_horizon:g} s; seeds never seen by the search):",
            line("Section 5 distribution", val.get("section5")),
            line("wide distribution p(0) in [-20,20]^3, v(0) in [-4,4]^3", val.get("wide")),
            f"# The baseline ({cfg.baseline_name()}) on the same draws:",
            line("Section 5 distribution", paper.get("section5")),
            line("wide distribution", paper.get("wide")),
            "# shortest_rotation = 1 is tpv_sym's variant of the attitude law (tpv_sym/model/README.md), "
            "not the paper's (44)." if P.shortest_rotation else "# The paper's law exactly (shortest_rotation = 0); "
            "only gains differ.",
            "# Keys not listed keep their Section 5 values."]
    body = [f"{k} = {_toml_value(v)}" for k, v in sorted(changes.items())]
    return atomic_write(path, "\n".join(head + [""] + body) + "\n")


def _toml_value(v):
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(repr(float(x)) for x in v) + "]"
    return repr(float(v))


# ---- files ----------------------------------------------------------------------------------
def _atomic_csv(path, fields, rows) -> Path:
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=fields, extrasaction="ignore")
    w.writeheader()
    for r in rows:
        w.writerow({k: ("" if r.get(k) is None else r.get(k)) for k in fields})
    return atomic_write(path, buf.getvalue())


def command_line(argv) -> str:
    return "tpv-sym tune " + " ".join(shlex.quote(a) for a in argv)


def markdown_table(summary: dict, names: dict | None = None) -> str:
    """The table of tpv_sym/studies/README.md ("Choosing gains") from summary.json's held-out validation."""
    names = names or {}
    head = ("| preset | distribution | converged (95 % CI) | t_conv median | t_conv q95 | peak T | peak ‖Γ‖ "
            "| failures by reason |\n|---|---|---|---|---|---|---|---|")
    lines = [head]
    for name, v in summary.get("validation", {}).items():
        for dist in ("section5", "wide"):
            r = v.get(dist)
            if not r:
                continue
            lo, hi = r["ci95"]
            fails = ", ".join(f"{k} {n}" for k, n in sorted(r["failures"].items())) or "none"
            conv = r["converged"] > 0
            lines.append(f"| {names.get(name, name)} | {'Section 5' if dist == 'section5' else 'wide'} "
                         f"| {r['converged']}/{r['n_draws']} = {100 * r['converged_fraction']:.1f} % "
                         f"[{100 * lo:.1f}, {100 * hi:.1f}] "
                         f"| {r['t_conv_q50']:.2f} s | {r['t_conv_q95']:.2f} s |" if conv else
                         f"| {names.get(name, name)} | {'Section 5' if dist == 'section5' else 'wide'} | 0/{r['n_draws']} | – | – |")
            lines[-1] += (f" {r['peak_T_converged']:.3g} N | {r['peak_Gamma_converged']:.3g} N m | {fails} |"
                          if conv else f" – | – | {fails} |")
    return "\n".join(lines)
