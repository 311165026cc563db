"""``tpv-sym tune``: the command-line layer of studies/tune.py (options -> TuneConfig -> tune.run)."""
from __future__ import annotations

import sys

from .. import interrupt
from ..errors import ParameterError
from ..params.core import Params
from ..studies.batch import cap_workers, close_executor, make_executor
from ..studies.tune import DEFAULT_BOUNDS, LAWS, TuneConfig, command_line, markdown_table
from ..studies.tune import run as run_tune
from .common import add_preset, load_overrides

__all__ = ["add_parser", "run"]


def _bound(text):
    """NAME=LOW:HIGH[:log|lin]"""
    try:
        name, rng = text.split("=", 1)
        parts = rng.split(":")
        lo, hi = float(parts[0]), float(parts[1])
        prior = parts[2] if len(parts) > 2 else "log"
        if prior not in ("log", "lin") or len(parts) > 3:
            raise ValueError
    except (ValueError, IndexError):
        raise ParameterError("bound", f"expected NAME=LOW:HIGH[:log|lin], got {text!r}") from None
    return name.strip(), (lo, hi, prior == "log")


def _fix(text):
    try:
        name, val = text.split("=", 1)
        return name.strip(), float(val)
    except ValueError:
        raise ParameterError("fix", f"expected NAME=VALUE, got {text!r}") from None


def add_parser(sub):
    d = TuneConfig()
    t = sub.add_parser("tune", help="search the gains for the region of attraction, validate on held-out draws")
    t.add_argument("--out", default=d.out, help=f"output folder, also the resumable study (default ./{d.out})")
    t.add_argument("--trials", type=int, default=d.n_trials, help=f"finished trials of the study (default {d.n_trials})")
    t.add_argument("--draws", type=int, default=d.draws, help=f"initial conditions per trial (default {d.draws})")
    t.add_argument("--horizon", type=float, default=d.horizon, help=f"search horizon [s] (default {d.horizon:g})")
    t.add_argument("--prune-after", type=int, default=d.prune_after,
                   help=f"prune a trial whose first N draws all fail (default {d.prune_after}; 0 never)")
    t.add_argument("--search-seed", type=int, default=d.search_seed,
                   help=f"search draws use seeds S ... S + draws - 1 (default {d.search_seed})")
    t.add_argument("--sampler-seed", type=int, default=d.sampler_seed, help="seed of the TPE sampler (default 0)")
    t.add_argument("--startup-trials", type=int, default=d.startup_trials,
                   help=f"random trials before TPE (default {d.startup_trials})")
    t.add_argument("--law", choices=LAWS, default=d.law,
                   help="paper: the paper's attitude law (default); variant: shortest_rotation = 1; "
                        "search: a categorical choice")
    t.add_argument("--bound", action="append", default=[], metavar="NAME=LOW:HIGH[:log|lin]",
                   help="search bound and prior of a parameter (repeatable; adds or replaces). Defaults: "
                        + ", ".join(f"{k} {lo:g}:{hi:g}" for k, (lo, hi, _) in DEFAULT_BOUNDS.items()) + " (log)")
    t.add_argument("--fix", action="append", default=[], metavar="NAME=VALUE",
                   help="hold a parameter at a value, out of the search (repeatable)")
    t.add_argument("--p0-box", type=float, default=d.p0_box, help="search p(0) in [-B, B]^3 (default 10)")
    t.add_argument("--v0-box", type=float, default=d.v0_box, help="search v(0) in [-B, B]^3 (default 2)")
    t.add_argument("--perturb-mass", type=float, default=0.0, help="as in montecarlo (default 0)")
    t.add_argument("--perturb-inertia", type=float, default=0.0, help="as in montecarlo (default 0)")
    t.add_argument("--dist-scale", type=float, nargs=2, default=(1.0, 1.0), metavar=("MIN", "MAX"),
                   help="search with b and d scaled by U[MIN, MAX], as in montecarlo (default 1 1)")
    t.add_argument("--max-command-rate", type=float, default=None, metavar="N_M_PER_S",
                   help="smoothness constraint: a trial whose median (over its draws) mean ||dGamma/dt|| exceeds "
                        "this is infeasible, ranked after every feasible trial (default: none; the rate is "
                        "reported either way)")
    t.add_argument("--validate-top", type=int, default=d.validate_top,
                   help=f"best trials validated on held-out draws (default {d.validate_top}; 0 none)")
    t.add_argument("--validate-draws", type=int, default=d.validate_draws,
                   help=f"held-out draws per distribution (default {d.validate_draws})")
    t.add_argument("--validate-seed", type=int, default=d.validate_seed,
                   help=f"held-out Section 5 seeds V ... V + draws - 1, wide the next block (default {d.validate_seed})")
    t.add_argument("--validate-horizon", type=float, default=d.validate_horizon, help="[s] (default 100)")
    t.add_argument("--no-wide", action="store_true", help="skip the wide-distribution validation")
    t.add_argument("--preset-name", default=d.preset_name, help="name of the preset file written (default tuned)")
    add_preset(t)
    t.add_argument("--params", default=None, metavar="FILE",
                   help="TOML or JSON file of parameter overrides (of --preset): the search starts from them "
                        "(trial 0) and the validation measures the best trial against them")
    t.add_argument("--workers", type=int, default=2, help="parallel workers (default 2)")
    t.add_argument("--executor", choices=["process", "dask"], default="process",
                   help="where the trials' runs go: local processes (default) or Dask, as in montecarlo")
    t.add_argument("--scheduler", default=None, help="Dask scheduler address (default: a LocalCluster)")
    t.add_argument("--quiet", action="store_true", help="no progress on stderr")
    t.set_defaults(func=run)
    return t


def run(args) -> int:
    bounds = dict(DEFAULT_BOUNDS)
    bounds.update(dict(_bound(b) for b in args.bound))
    fixed = dict(_fix(f) for f in args.fix)
    overrides = {}
    if args.params:                     # read and checked as codegen's and verify's, before any work
        base = Params.preset(args.preset)
        start = load_overrides(args.params, base).to_dict()
        overrides = {k: v for k, v in start.items() if v != base.to_dict()[k]}
    cfg = TuneConfig(out=args.out, n_trials=args.trials, draws=args.draws, horizon=args.horizon,
                     prune_after=args.prune_after, search_seed=args.search_seed, sampler_seed=args.sampler_seed,
                     startup_trials=args.startup_trials, law=args.law, bounds=bounds, fixed=fixed,
                     p0_box=args.p0_box, v0_box=args.v0_box, perturb_mass=args.perturb_mass,
                     perturb_inertia=args.perturb_inertia, dist_scale=tuple(args.dist_scale),
                     validate_top=args.validate_top, validate_draws=args.validate_draws,
                     validate_seed=args.validate_seed, validate_horizon=args.validate_horizon,
                     wide=not args.no_wide, preset_name=args.preset_name, base=args.preset,
                     overrides=overrides, overrides_from=args.params or "",
                     max_command_rate=args.max_command_rate).validate()
    runs = max(cfg.draws, cfg.validate_draws if cfg.validate_top else 0)   # the most runs in flight at once
    workers, note = cap_workers(args.workers, runs, args.executor)          # capped as montecarlo's
    if note:
        print(note, file=sys.stderr)
    executor = make_executor(args.executor, workers, args.scheduler)
    argv = sys.argv[sys.argv.index("tune") + 1:] if "tune" in sys.argv else []
    interrupted = True
    try:
        summary = run_tune(cfg, executor, progress=not args.quiet, command=command_line(argv))
        interrupted = summary["interrupted"]
    finally:
        close_executor(executor, wait=not interrupted)
    _report(summary, cfg)
    if summary["interrupted"]:
        return interrupt.exit_code()
    return 0


def _report(s, cfg):
    se = s["search"]
    print(f"search: {se.get('trials', 0)} trials {se.get('by_state', {})}, draws seeds "
          f"{se.get('seeds')}, simulation time {se.get('wall_s', 0):.0f} s")
    if se.get("max_command_rate") is not None:
        print(f"smoothness constraint: command rate <= {se['max_command_rate']:g} N m/s, met by "
              f"{se.get('feasible_trials', 0)} complete trials")
    for name, v in s.get("validation", {}).items():
        for dist in ("section5", "wide"):
            r = v.get(dist)
            if r:
                lo, hi = r["ci95"]
                flag = "  OVERFITTED (below the search fraction's 95 % interval)" if r.get("overfitted") else ""
                print(f"{name:>10} {dist:>8}: converged {r['converged']}/{r['n_draws']} "
                      f"({100 * r['converged_fraction']:.1f} %, 95 % CI {100 * lo:.1f}-{100 * hi:.1f}), "
                      f"t_conv median {r['t_conv_q50']:.2f} s q95 {r['t_conv_q95']:.2f} s, peak T "
                      f"{r['peak_T_converged']:.3g} N, peak |Gamma| {r['peak_Gamma_converged']:.3g} N m, "
                      f"command rate |dGamma/dt| {r.get('command_rate', float('nan')):.3g} N m/s, "
                      f"failures {r['failures'] or 'none'}{flag}")
    if s.get("best"):
        print(f"best: {s['best']}; targets: " + ", ".join(f"{k} {'met' if v['met'] else 'NOT met'}"
                                                          for k, v in s.get("targets", {}).items()))
        print(f"wrote {cfg.out}/preset_{cfg.preset_name}.toml")
    if s.get("validation"):
        print(markdown_table(s, {s.get("best"): cfg.preset_name}))
    print(f"wrote {cfg.out}/trials.csv and {cfg.out}/summary.json" + (" (interrupted)" if s["interrupted"] else ""))
