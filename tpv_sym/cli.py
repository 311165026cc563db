"""Command line: ``tpv-sym simulate ...`` (also ``python -m tpv_sym``)."""
from __future__ import annotations

import argparse
import os
import sys
import traceback
from pathlib import Path

from .params import ParameterError, Params

VERIFY_SAMPLES = 1000

# Exit codes (issue #11), shown by ``tpv-sym --help`` and in README "Reliability".
EXIT_OK, EXIT_FAILED, EXIT_BAD_INPUT, EXIT_INTERNAL = 0, 1, 2, 70
EXIT_CODES_HELP = """exit codes:
  0    success
  1    integration failure (the partial result is written)
  2    bad input: one line naming the parameter or path
  70   internal error: one line (the traceback with --debug or TPV_SYM_DEBUG=1)
  130  interrupted by SIGINT (Ctrl-C): finished results are kept and the
       summary says interrupted; a second signal exits at once
  143  interrupted by SIGTERM (kill, timeout, batch schedulers): as for 130"""


_RHS = {"sx": "CasADi SX virtual machine", "built": "compiled now", "cached": "compiled, from the cache",
        "in-process": "already built in this process"}


def _summary_lines(result) -> list[str]:
    s = result.summary()
    tc = s["t_conv"]
    lines = [f"status: {s['status']}" + (f" ({s['reason']})" if s["reason"] else ""),
             "||p~|| < 5 cm from t = " + (f"{tc:.2f} s on" if tc is not None else "never (does not stay below)"),
             f"final ||p~||: {s['final_p_tilde_norm']:.3g} m at t = {s['t_end']:.4g} s",
             f"min kappa1: {s['min_kappa1']:.6g}   min kappa2: {s['min_kappa2']:.6g}",
             f"final theta_hat: {s['final_theta_hat']:.6g} 1/kg (true 1/m = {1 / result.params.m:.6g})",
             f"CVODES: {s.get('n_steps', 0)} steps, {s.get('n_rhs', 0)} rhs evaluations, wall {s.get('wall_s', 0):.2f} s"
             f" (right-hand side: {_RHS.get(result.stats.get('rhs'), '?')})"]
    return lines


def _write_run(result, out: Path) -> None:
    from . import io

    io.write_trajectory(result, out / "trajectory.csv")
    io.write_params(result, out / "params.json", trajectory=out / "trajectory.csv")
    for line in _summary_lines(result):
        print(line)
    print(f"wrote {out / 'trajectory.csv'} and {out / 'params.json'}")


def cmd_simulate(args) -> int:
    from . import io
    from .simulate import DEFAULT_SEED, simulate

    params = Params.load(args.params) if args.params else Params()
    if args.nu_eps is not None:
        params = params.replace(nu_eps=args.nu_eps)
    if args.shortest_rotation:
        params = params.replace(shortest_rotation=1.0)
    x0 = None
    if args.x0:
        try:
            x0 = [float(v) for v in args.x0.split(",")]
        except ValueError:
            raise ParameterError("x0", f"expected 13 comma-separated numbers, got {args.x0!r}") from None
    out = io.check_output_dir(args.out, "out")          # before any computation
    io.begin_run(out, "params.json")                     # params.json is written last (io.py)
    try:
        result = simulate(params, seed=DEFAULT_SEED if args.seed is None else args.seed, x0=x0,
                          t_final=args.t_final, dt=args.dt, dist_scale=args.dist_scale)
    except KeyboardInterrupt as e:                       # SIGINT/SIGTERM: write the partial run, then exit 130/143
        if getattr(e, "result", None) is not None:
            _write_run(e.result, out)
        raise
    _write_run(result, out)
    if args.plot:
        from .plots import write_figures
        paths = write_figures(result, out)
        print(f"wrote {len(paths)} figures to {out}")
    if result.status == "failed":
        print(f"tpv-sym: simulation failed: {result.reason}", file=sys.stderr)
        return 1
    return 0


def cmd_codegen(args) -> int:
    from .codegen import generate

    paths = generate(args.out)
    for p in paths:
        print(f"wrote {p}")
    return 0


def cmd_verify(args) -> int:
    from . import verify

    from .io import atomic_write, check_output_file

    if args.samples < 1:
        raise ParameterError("samples", f"must be >= 1, got {args.samples}")
    if args.seed < 0:
        raise ParameterError("seed", f"must be a non-negative integer, got {args.seed}")
    for name in ("out", "markdown"):                     # before any computation
        if getattr(args, name):
            check_output_file(getattr(args, name), name)
    entries = verify.run(samples=args.samples, seed=args.seed)
    print(verify.table(entries))
    if args.out:
        verify.to_json(entries, args.out)
        print(f"wrote {args.out}")
    if args.markdown:
        atomic_write(args.markdown, verify.markdown(entries, args.samples, args.seed))
        print(f"wrote {args.markdown}")
    return 0


def cmd_montecarlo(args) -> int:
    from . import interrupt
    from .batch import Study, cap_workers, close_executor, make_executor, run_study

    params = Params.load(args.params) if args.params else Params()
    if args.shortest_rotation:
        params = params.replace(shortest_rotation=1.0)
    study = Study(n=args.n, seed=args.seed, t_final=args.t_final, params=params, p0_box=args.p0_box,
                  v0_box=args.v0_box, perturb_mass=args.perturb_mass, perturb_inertia=args.perturb_inertia,
                  dist_scale_min=args.dist_scale[0], dist_scale_max=args.dist_scale[1]).validate()
    from .io import check_output_dir
    check_output_dir(args.out, "out")                    # before any computation
    workers, note = cap_workers(args.workers, study.n, args.executor)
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
        from .plots import write_study_figures
        paths = write_study_figures(out / "runs.csv", out, study)
        print(f"wrote {', '.join(p.name for p in paths)}")
    if summary["interrupted"]:
        return interrupt.exit_code()
    n_err = summary["by_status"].get("error", 0)
    if n_err:
        print(f"tpv-sym: {n_err} runs raised an exception (status 'error' in runs.csv)", file=sys.stderr)
        return EXIT_FAILED
    return EXIT_OK


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="tpv-sym", description="Kabiri et al. (2017) TPV tracking controller in CasADi",
                                 epilog=EXIT_CODES_HELP, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="command", required=True)
    s = sub.add_parser("simulate", help="simulate the closed loop with CVODES (Section 5 by default)")
    s.add_argument("--seed", type=int, default=None, help="seed of the Section 5 initial-condition draw (default 9)")
    s.add_argument("--x0", default=None, help="explicit x(0): 13 comma-separated numbers p,v,q(x,y,z,w),omega")
    s.add_argument("--t-final", type=float, default=100.0, help="horizon [s] (default 100)")
    s.add_argument("--dt", type=float, default=0.01, help="output step [s] (default 0.01)")
    s.add_argument("--params", default=None, help="TOML or JSON file of parameter overrides")
    s.add_argument("--nu-eps", type=float, default=None, help="smoothing of nu (45); 0 = the paper's law")
    s.add_argument("--dist-scale", type=float, default=1.0, help="multiply b(t) and d(t) by this (default 1)")
    s.add_argument("--shortest-rotation", action="store_true",
                   help="tpv_sym's variant of the attitude law (not the paper's): turn by the shorter rotation")
    s.add_argument("--out", default="out", help="output directory (default ./out)")
    s.add_argument("--plot", action="store_true", help="also write Figs. 2-8 as PNG")
    s.set_defaults(func=cmd_simulate)
    c = sub.add_parser("codegen", help="write the C99 controller, plant, reference and parameters")
    c.add_argument("--out", default="generated", help="output directory (default ./generated)")
    c.set_defaults(func=cmd_codegen)
    mc = sub.add_parser("montecarlo", help="batch study over the Section 5 initial-condition distribution")
    mc.add_argument("--n", type=int, required=True, help="number of runs")
    mc.add_argument("--seed", type=int, default=0, help="run i uses seed + i (default 0)")
    mc.add_argument("--workers", type=int, default=2, help="parallel workers (default 2)")
    mc.add_argument("--executor", choices=["process", "dask"], default="process")
    mc.add_argument("--scheduler", default=None, help="Dask scheduler address (default: a LocalCluster)")
    mc.add_argument("--t-final", type=float, default=100.0)
    mc.add_argument("--params", default=None, help="TOML or JSON file of parameter overrides")
    mc.add_argument("--p0-box", type=float, default=10.0, help="p(0) in [-B, B]^3 (default 10, Section 5)")
    mc.add_argument("--v0-box", type=float, default=2.0, help="v(0) in [-B, B]^3 (default 2, Section 5)")
    mc.add_argument("--perturb-mass", type=float, default=0.0, help="true m = m (1 + U[-a, a]) (default 0)")
    mc.add_argument("--perturb-inertia", type=float, default=0.0, help="true J_i = J_i (1 + U[-a, a])")
    mc.add_argument("--dist-scale", type=float, nargs=2, default=(1.0, 1.0), metavar=("MIN", "MAX"),
                    help="scale b and d by U[MIN, MAX] (default 1 1)")
    mc.add_argument("--shortest-rotation", action="store_true",
                    help="tpv_sym's variant of the attitude law (not the paper's): turn by the shorter rotation")
    mc.add_argument("--out", default="mc", help="output directory (default ./mc)")
    mc.add_argument("--plot", action="store_true", help="region of attraction and t_conv histogram as PNG")
    mc.add_argument("--quiet", action="store_true", help="no progress on stderr")
    mc.set_defaults(func=cmd_montecarlo)
    v = sub.add_parser("verify", help="check the paper's identities and inequalities on the symbolic model")
    v.add_argument("--out", default="report.json", help="JSON report (default report.json; '' for none)")
    v.add_argument("--samples", type=int, default=VERIFY_SAMPLES, help=f"random points per claim (default {VERIFY_SAMPLES})")
    v.add_argument("--seed", type=int, default=0, help="seed of the sampler (default 0)")
    v.add_argument("--markdown", default=None, help="also write the Markdown table (VERIFICATION.md)")
    v.set_defaults(func=cmd_verify)
    return ap


def _add_debug(ap: argparse.ArgumentParser) -> None:
    """--debug on the top level and on every subcommand (also those added later)."""
    ap.add_argument("--debug", action="store_true", help="show the traceback of an internal error")
    for action in ap._actions:
        if isinstance(action, argparse._SubParsersAction):
            for sp in action.choices.values():
                if "--debug" not in sp._option_string_actions:
                    sp.add_argument("--debug", action="store_true", default=argparse.SUPPRESS,
                                    help="show the traceback of an internal error")


def main(argv=None) -> int:
    """Run one subcommand and map every outcome to the documented exit code
    (EXIT_CODES_HELP): no traceback unless --debug."""
    from . import interrupt

    ap = build_parser()
    _add_debug(ap)
    args = ap.parse_args(argv)
    debug = bool(getattr(args, "debug", False)) or os.environ.get("TPV_SYM_DEBUG", "") not in ("", "0")
    interrupt.install()
    try:
        return args.func(args)
    except ParameterError as e:
        print(f"tpv-sym: error: {e}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt as e:
        code = interrupt.exit_code(e)
        print(f"tpv-sym: interrupted ({interrupt.name(code)})", file=sys.stderr)
        return code
    except OSError as e:                  # a file or folder that cannot be read or written
        if debug:
            traceback.print_exc()
        where = f"{e.filename}: " if e.filename else ""
        print(f"tpv-sym: error: {where}{e.strerror or e}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except Exception as e:                # a bug: one line, the traceback only with --debug
        if debug:
            traceback.print_exc()
        msg = str(e).strip().splitlines()
        print(f"tpv-sym: internal error: {type(e).__name__}: {msg[0][:300] if msg else ''}"
              + ("" if debug else " (run with --debug for the traceback)"), file=sys.stderr)
        return EXIT_INTERNAL


if __name__ == "__main__":
    sys.exit(main())
