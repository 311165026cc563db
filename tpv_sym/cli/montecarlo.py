"""``tpv-sym montecarlo``: a batch study over the Section 5 initial-condition distribution."""
from __future__ import annotations

import sys
from pathlib import Path

from .. import interrupt
from ..errors import ParameterError
from ..files import check_output_dir
from ..studies.batch import Study, cap_workers, close_executor, make_executor, run_study
from .common import (EXIT_FAILED, EXIT_OK, PARAMS_HELP, VARIANT_HELP, add_figure_options, add_preset,
                     figure_options, params_of)

__all__ = ["add_parser", "run"]


def add_parser(sub):
    mc = sub.add_parser("montecarlo", help="batch study over the Section 5 initial-condition distribution")
    mc.add_argument("--n", type=int, required=True, help="number of runs")
    mc.add_argument("--seed", type=int, default=0, help="run i uses seed + i (default 0)")
    mc.add_argument("--workers", type=int, default=None,
                    help="parallel worker processes (default 2; not with --scheduler)")
    mc.add_argument("--executor", choices=["process", "dask"], default="process",
                    help="where runs execute: local processes, or Dask distributed (default process)")
    mc.add_argument("--scheduler", default=None, metavar="ADDRESS",
                    help="Dask scheduler address, with --executor dask (default: a LocalCluster)")
    mc.add_argument("--t-final", type=float, default=100.0, help="horizon of every run [s] (default 100)")
    mc.add_argument("--params", default=None, metavar="FILE", help=PARAMS_HELP)
    mc.add_argument("--p0-box", type=float, default=10.0, metavar="B",
                    help="p(0) in [-B, B]^3 [m] (default 10, Section 5)")
    mc.add_argument("--v0-box", type=float, default=2.0, metavar="B",
                    help="v(0) in [-B, B]^3 [m/s] (default 2, Section 5)")
    mc.add_argument("--perturb-mass", type=float, default=0.0, metavar="A",
                    help="true m = m (1 + U[-A, A]), relative [-] (default 0)")
    mc.add_argument("--perturb-inertia", type=float, default=0.0, metavar="A",
                    help="true J_i = J_i (1 + U[-A, A]), relative [-] (default 0)")
    mc.add_argument("--dist-scale", type=float, nargs=2, default=(1.0, 1.0), metavar=("MIN", "MAX"),
                    help="scale b and d by U[MIN, MAX] [-] (default 1 1)")
    mc.add_argument("--shortest-rotation", action="store_true", help=VARIANT_HELP)
    mc.add_argument("--sample-rate", type=float, default=None, metavar="HZ",
                    help="every run in the sampled-data mode at HZ (as tpv-sym simulate --sample-rate)")
    mc.add_argument("--out", default="mc", help="output directory (default ./mc)")
    add_figure_options(mc, "the region of attraction and the t_conv histogram")
    mc.add_argument("--quiet", action="store_true", help="no progress on stderr")
    add_preset(mc)
    mc.set_defaults(func=run)
    return mc


def run(args) -> int:
    if args.scheduler and args.executor != "dask":
        raise ParameterError("scheduler", "a Dask scheduler address needs --executor dask")
    if args.scheduler and args.workers is not None:
        raise ParameterError("workers", "--workers cannot be combined with --scheduler: the Dask cluster at that "
                             "address has its own workers")
    workers = 2 if args.workers is None else args.workers
    fig_kw = figure_options(args)
    params = params_of(args)
    if args.shortest_rotation:
        params = params.replace(shortest_rotation=1.0)
    study = Study(n=args.n, seed=args.seed, t_final=args.t_final, params=params, p0_box=args.p0_box,
                  v0_box=args.v0_box, perturb_mass=args.perturb_mass, perturb_inertia=args.perturb_inertia,
                  dist_scale_min=args.dist_scale[0], dist_scale_max=args.dist_scale[1],
                  sample_rate=args.sample_rate).validate()
    workers, note = cap_workers(workers, study.n, args.executor)          # a bad count before the folder is made
    check_output_dir(args.out, "out", files=("runs.csv", "summary.json"))   # before any computation
    if note:
        print(note, file=sys.stderr)
    executor = make_executor(args.executor, workers, args.scheduler)
    summary = None
    try:
        summary = run_study(study, args.out, executor, progress=not args.quiet)
    finally:                                             # after a signal: do not wait for workers
        close_executor(executor, wait=summary is not None and not summary["interrupted"])
    out = Path(args.out)
    frac = summary["converged_fraction"]
    print(f"{summary['runs']} runs in {summary['wall_s']:.1f} s ({summary['runs_per_s']:.2f} runs/s): "
          f"converged {summary['by_status'].get('converged', 0)} ({100 * (frac or 0):.1f}%), "
          f"by status {summary['by_status']}, failure reasons {summary['by_reason']}")
    q = summary["t_conv_quantiles"]
    if q:
        print("t_conv quantiles [s]: " + ", ".join(f"{k} {v:.2f}" for k, v in q.items()))
    print(f"wrote {out / 'runs.csv'} and {out / 'summary.json'}")
    if args.plot:
        from ..plots import write_study_figures          # matplotlib only when figures are asked for
        paths = write_study_figures(out / "runs.csv", out, study, **fig_kw)
        print(f"wrote {', '.join(p.name for p in paths)}")
    if summary["interrupted"]:
        return interrupt.exit_code()
    n_err = summary["by_status"].get("error", 0)
    if n_err:
        print(f"tpv-sym: {n_err} runs raised an exception (status 'error' in runs.csv)", file=sys.stderr)
        return EXIT_FAILED
    return EXIT_OK
