"""Command line: ``tpv-sym simulate ...`` (also ``python -m tpv_sym``)."""
from __future__ import annotations

import argparse
import os
import re
import sys
import traceback
from pathlib import Path

from ..errors import ParameterError
from ..params.core import Params
from . import fmu as fmu_command

VERIFY_SAMPLES = 1000
# measured: 10^4 samples took 25 s and 94 MB of peak RSS against 3 s and 58 MB for 10^3
MAX_VERIFY_SAMPLES = 1_000_000
VERIFY_BUDGET = 60.0

# Exit codes (issue #11), shown by ``tpv-sym --help`` and in README "Reliability".
EXIT_OK, EXIT_FAILED, EXIT_BAD_INPUT, EXIT_INTERNAL = 0, 1, 2, 70
EXIT_SIGPIPE = 141                       # 128 + SIGPIPE: the reader of stdout went away
EXIT_CODES_HELP = """exit codes:
  0    success
  1    integration failure (the partial result is written); montecarlo: some
       runs raised an exception (rows with status "error"; the summary is written)
  2    bad input: one line naming the parameter or path
  70   internal error: one line (the traceback with --debug or TPV_SYM_DEBUG=1)
  130  interrupted by SIGINT (Ctrl-C): finished results are kept and the
       summary says interrupted; a second signal exits at once
  143  interrupted by SIGTERM (kill, timeout, batch schedulers): as for 130
  141  stdout closed by its reader (e.g. piped into head): no message"""


_RHS = {"sx": "CasADi SX virtual machine", "built": "compiled now", "cached": "compiled, from the cache",
        "in-process": "already built in this process"}


_INTEGRATOR = {"native": "native CVODES driver", "casadi": "CasADi's CVODES interface"}


def _summary_lines(result) -> list[str]:
    s = result.summary()
    tc = s["t_conv"]
    code = f"{s['reason_code']}: " if s["reason_code"] and s["reason_code"] != s["status"] else ""
    st = result.stats
    if st.get("integrator") == "sampled":
        run = (f"sampled: controller at {st['sample_rate']:g} Hz (zero-order hold), plant RK4 x{st['substeps']}: "
               f"{st['n_samples']} samples, wall {st['wall_s']:.2f} s"
               + (f" (Python fallback: {st['fallback']})" if st.get("fallback") else ""))
    else:
        run = (f"CVODES: {s.get('n_steps', 0)} steps, {s.get('n_rhs', 0)} rhs evaluations, wall "
               f"{s.get('wall_s', 0):.2f} s ({_INTEGRATOR.get(st.get('integrator'), '?')}; right-hand side: "
               f"{_RHS.get(st.get('rhs'), '?')})")
    lines = [f"status: {s['status']}" + (f" ({code}{s['reason']})" if s["reason"] else ""),
             "||p~|| < 5 cm from t = " + (f"{tc:.2f} s on" if tc is not None else "never (does not stay below)"),
             f"final ||p~||: {s['final_p_tilde_norm']:.3g} m at t = {s['t_end']:.4g} s",
             f"min kappa1: {s['min_kappa1']:.6g}   min kappa2: {s['min_kappa2']:.6g}",
             f"final theta_hat: {s['final_theta_hat']:.6g} 1/kg (true 1/m = {1 / result.params.m:.6g})", run]
    return lines


def _yaw_line(result) -> str:
    """|heading(Q) - psi_d| (extraction.heading): final, and max over the second half of the run."""
    import numpy as np

    from ..model.extraction import heading
    from ..layout import REF, X
    e = np.abs(np.angle(np.exp(1j * (heading(result.x[:, X.slice("q")]) - result.ref[:, REF.index("psi_d")]))))
    half = result.t >= result.t[-1] / 2
    return f"yaw error |heading - psi_d|: final {e[-1]:.3g} rad, max over t >= {result.t[-1] / 2:.4g} s {e[half].max():.3g} rad"


def _write_run(result, out: Path) -> None:
    from .. import files as io

    io.write_trajectory(result, out / "trajectory.csv")
    io.write_params(result, out / "params.json", trajectory=out / "trajectory.csv")
    for line in _summary_lines(result):
        print(line)
    if result.params.yaw_tracking:
        print(_yaw_line(result))
    print(f"wrote {out / 'trajectory.csv'} and {out / 'params.json'}")


def _refuse_with(args, name: str, flag: str, why: str, others) -> None:
    """One-line refusal when ``flag`` is combined with any of ``others`` (attribute names)."""
    for o in others:
        v = getattr(args, o, None)
        if v not in (None, False):
            raise ParameterError(name, f"--{o.replace('_', '-')} cannot be combined with {flag}: {why}")


def _load_overrides(path, base: Params | None = None) -> Params:
    """--params: a TOML/JSON file of parameter overrides of the Section 5 values (or of ``base``)."""
    params = Params.load(path, base=base)
    if str(path).lower().endswith(".json"):
        import json
        try:
            doc = json.loads(Path(path).read_text())
        except ValueError:
            doc = {}
        if isinstance(doc, dict) and "x0" in doc and "settings" in doc:
            print(f"tpv-sym: note: --params takes only the parameters of {path}; "
                  f"--replay {path} repeats that run exactly (x0, seed, horizon, settings)", file=sys.stderr)
    return params


def _params(args) -> Params:
    """The parameters of a subcommand: --preset (default section5, the paper's values), then
    the overrides of --params on top."""
    base = Params.preset(args.preset)
    return _load_overrides(args.params, base) if getattr(args, "params", None) else base


def _add_preset(p):
    p.add_argument("--preset", default="section5",
                   help="named parameter set (tpv_sym/presets/*.toml; default section5 = the paper's values)")


def cmd_simulate(args) -> int:
    from .. import files as io, interrupt
    from ..sim.run import DEFAULT_SEED, simulate

    if args.replay:
        _refuse_with(args, "replay", "--replay", "a replay repeats the recorded run exactly",
                     ("seed", "x0", "t_final", "dt", "params", "nu_eps", "dist_scale", "shortest_rotation",
                      "yaw_rate", "sample_rate", "substeps"))
        from ..sim.replay import load, params_file, recorded_trajectory
        src = params_file(args.replay)
        if Path(args.out).resolve() == src.parent.resolve():
            raise ParameterError("out", f"{args.out!r} is the folder of the replayed run; write the replay elsewhere")
        kw = load(src)
        recorded = recorded_trajectory(src)
    else:
        _refuse_with(args, "seed", "--x0", "--seed draws x(0), --x0 gives it", ("seed",) if args.x0 else ())
        params = _params(args)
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
        kw = dict(params=params, seed=DEFAULT_SEED if args.seed is None else args.seed, x0=x0,
                  t_final=100.0 if args.t_final is None else args.t_final,
                  dt=0.01 if args.dt is None else args.dt,
                  dist_scale=1.0 if args.dist_scale is None else args.dist_scale)
        if args.yaw_rate is not None:   # the yaw extension: psi_d = rate t on the helix
            from ..model.reference import helix
            kw.update(params=params.replace(yaw_tracking=1.0), reference=helix(args.yaw_rate))
        if args.sample_rate is not None:
            kw.update(sample_rate=args.sample_rate, substeps=1 if args.substeps is None else args.substeps)
        elif args.substeps is not None:
            raise ParameterError("substeps", "--substeps needs --sample-rate (the sampled-data mode)")
        recorded = None
    fig_kw = _figure_options(args)
    out = io.check_output_dir(args.out, "out", files=("trajectory.csv", "params.json"))  # before computing
    io.begin_run(out, "params.json")                     # params.json is written last (io.py)
    try:
        result = simulate(**kw, progress=not args.quiet)
    except KeyboardInterrupt as e:                       # SIGINT/SIGTERM: write the partial run, then exit 130/143
        if getattr(e, "result", None) is not None:
            with interrupt.finishing():
                _write_run(e.result, out)
        raise
    with interrupt.finishing():                          # a signal now waits for the finished run's files
        _write_run(result, out)
    if recorded is not None:
        new = io.sha256_file(out / "trajectory.csv")
        same = new == recorded.get("sha256")
        print(f"replay of {src}: trajectory.csv " + ("identical to the recorded one" if same else
              f"DIFFERS from the recorded one ({recorded.get('rows')} rows, sha256 {recorded.get('sha256', '?')[:12]}"
              f" recorded, {result.t.size} rows, sha256 {new[:12]} now)"))
    if args.plot:
        from ..plots import write_figures
        paths = write_figures(result, out, **fig_kw)
        print(f"wrote {len(paths)} figures to {out}")
    if result.status == "failed":
        print(f"tpv-sym: simulation failed ({result.reason_code}): {result.reason}", file=sys.stderr)
        return 1
    return 0


def cmd_codegen(args) -> int:
    from ..codegen.export import generate

    paths = generate(args.out, preset=args.preset, real=args.real)
    for p in paths:
        print(f"wrote {p}")
    return 0


def cmd_verify(args) -> int:
    from .. import verify

    from ..files import atomic_write, check_output_file

    if args.samples < 1:
        raise ParameterError("samples", f"must be >= 1, got {args.samples}")
    if args.samples > MAX_VERIFY_SAMPLES:
        raise ParameterError("samples", f"at most {MAX_VERIFY_SAMPLES} (about 4 KB of memory and 2.5 ms each), "
                             f"got {args.samples}")
    if args.seed < 0:
        raise ParameterError("seed", f"must be a non-negative integer, got {args.seed}")
    if not args.budget > 0:
        raise ParameterError("budget", f"must be > 0 seconds, got {args.budget}")
    for name in ("out", "markdown"):                     # before any computation
        if getattr(args, name):
            check_output_file(getattr(args, name), name)
    params = Params.preset(args.preset).replace(nu_eps=0.0) if args.preset else None
    try:
        entries = verify.run(samples=args.samples, seed=args.seed, progress=not args.quiet, method=args.method,
                             budget=args.budget, params=params)
    except KeyboardInterrupt as e:      # show what was checked; no report: an incomplete one is not one
        done = getattr(e, "entries", [])
        if done:
            print(verify.table(done))
        print(f"interrupted after {len(done)} entries: no report written (an existing one is left as it was)",
              file=sys.stderr)
        raise
    print(verify.table(entries))
    meta = {"samples": args.samples, "seed": args.seed, "method": args.method, "budget": args.budget}
    from .. import interrupt
    with interrupt.finishing():                          # a signal now waits for the finished report
        if args.out:
            verify.to_json(entries, args.out, meta)
            print(f"wrote {args.out}")
        if args.markdown:
            atomic_write(args.markdown, verify.markdown(entries, args.samples, args.seed, args.method, args.budget))
            print(f"wrote {args.markdown}")
    return 0


def cmd_montecarlo(args) -> int:
    from .. import interrupt
    from ..studies.batch import Study, cap_workers, close_executor, make_executor, run_study

    if args.scheduler and args.executor != "dask":
        raise ParameterError("scheduler", "a Dask scheduler address needs --executor dask")
    if args.scheduler and args.workers is not None:
        raise ParameterError("workers", "--workers cannot be combined with --scheduler: the Dask cluster at that "
                             "address has its own workers")
    workers = 2 if args.workers is None else args.workers
    fig_kw = _figure_options(args)
    params = _params(args)
    if args.shortest_rotation:
        params = params.replace(shortest_rotation=1.0)
    study = Study(n=args.n, seed=args.seed, t_final=args.t_final, params=params, p0_box=args.p0_box,
                  v0_box=args.v0_box, perturb_mass=args.perturb_mass, perturb_inertia=args.perturb_inertia,
                  dist_scale_min=args.dist_scale[0], dist_scale_max=args.dist_scale[1],
                  sample_rate=args.sample_rate).validate()
    from ..files import check_output_dir
    check_output_dir(args.out, "out", files=("runs.csv", "summary.json"))   # before any computation
    workers, note = cap_workers(workers, study.n, args.executor)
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
        from ..plots import write_study_figures
        paths = write_study_figures(out / "runs.csv", out, study, **fig_kw)
        print(f"wrote {', '.join(p.name for p in paths)}")
    if summary["interrupted"]:
        return interrupt.exit_code()
    n_err = summary["by_status"].get("error", 0)
    if n_err:
        print(f"tpv-sym: {n_err} runs raised an exception (status 'error' in runs.csv)", file=sys.stderr)
        return EXIT_FAILED
    return EXIT_OK


PARAMS_HELP = ("TOML or JSON file of parameter overrides: its keys replace the Section 5 values (a "
               "params.json of an earlier run contributes only its parameters; --replay repeats that run)")
VARIANT_HELP = "tpv_sym's variant of the attitude law (not the paper's): turn by the shorter rotation"


def _add_figure_options(p, what: str) -> None:
    p.add_argument("--plot", action="store_true", help=f"also write {what}")
    p.add_argument("--format", choices=["png", "pdf", "svg"], default=None,
                   help="figure file format, with --plot (default png; pdf and svg are vector)")
    p.add_argument("--dpi", type=float, default=None, metavar="N",
                   help="figure resolution [dots per inch], with --plot (default 200; 300 for print)")


def _figure_options(args) -> dict:
    """fmt/dpi for the plots, checked before any computation; refused without --plot."""
    if not args.plot:
        for o in ("format", "dpi"):
            if getattr(args, o) is not None:
                raise ParameterError(o, f"--{o} applies to the figures, which only --plot writes")
        return {}
    from ..plots import DPI, check_figure_options
    kw = {"fmt": args.format or "png", "dpi": DPI if args.dpi is None else args.dpi}
    check_figure_options(**kw)
    return kw


class _Parser(argparse.ArgumentParser):
    """Usage errors in one line (exit 2), like every other bad input: the offending
    argument and where to look, not the whole usage block."""

    def error(self, message):
        sys.stderr.write(f"{self.prog}: error: {message} (see {self.prog} --help)\n")
        sys.exit(EXIT_BAD_INPUT)


def build_parser() -> argparse.ArgumentParser:
    from .. import __version__

    ap = _Parser(prog="tpv-sym", description="Kabiri et al. (2017) TPV tracking controller in CasADi",
                                 epilog=EXIT_CODES_HELP, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--version", action="version", version=f"tpv-sym {__version__}",
                    help="print the version and exit")
    sub = ap.add_subparsers(dest="command", required=True)
    s = sub.add_parser("simulate", help="simulate the closed loop with CVODES (Section 5 by default)")
    s.add_argument("--seed", type=int, default=None, metavar="N",
                   help="seed of the Section 5 initial-condition draw (default 9; not with --x0)")
    s.add_argument("--x0", default=None, metavar="P,V,Q,W",
                   help="explicit x(0): 13 comma-separated numbers, p [m] (3), v [m/s] (3), "
                        "q = (qx, qy, qz, qw) (unit), omega [rad/s, body] (3); negative first values "
                        "work as --x0 -1,2,...")
    s.add_argument("--t-final", type=float, default=None, metavar="S", help="horizon [s] (default 100)")
    s.add_argument("--dt", type=float, default=None, metavar="S", help="output step [s] (default 0.01)")
    s.add_argument("--params", default=None, metavar="FILE", help=PARAMS_HELP)
    s.add_argument("--replay", default=None, metavar="RUN",
                   help="repeat an earlier run exactly: its folder or params.json (parameters, x(0), seed, "
                        "horizon, output step, disturbance scale, integrator settings); takes no other run option")
    s.add_argument("--nu-eps", type=float, default=None, metavar="E",
                   help="smoothing of nu (45) [rad/s] (default 1e-3); 0 = the paper's law")
    s.add_argument("--dist-scale", type=float, default=None, metavar="K",
                   help="multiply b(t) and d(t) by this factor [-] (default 1)")
    s.add_argument("--shortest-rotation", action="store_true", help=VARIANT_HELP)
    s.add_argument("--yaw-rate", type=float, default=None, metavar="RAD_PER_S",
                   help="tpv_sym's yaw extension (not the paper's law): track the heading psi_d = RATE t "
                        "[rad/s] on the helix")
    s.add_argument("--sample-rate", type=float, default=None, metavar="HZ",
                   help="sampled-data mode: the generated C controller at HZ with a zero-order hold, the plant by "
                        "RK4 (the only mode for --nu-eps 0); the output step must be a whole number of samples")
    s.add_argument("--substeps", type=int, default=None, metavar="N",
                   help="RK4 steps of the plant per sample in the sampled-data mode (default 1)")
    s.add_argument("--out", default="out", metavar="DIR", help="output directory (default ./out)")
    _add_figure_options(s, "Figs. 2-8")
    s.add_argument("--quiet", action="store_true", help="no progress on stderr")
    _add_preset(s)
    s.set_defaults(func=cmd_simulate)
    c = sub.add_parser("codegen", help="write the C99 controller, plant, reference and parameters")
    c.add_argument("--out", default="generated", help="output directory (default ./generated)")
    c.add_argument("--real", choices=("double", "float"), default="double",
                   help="C floating type: double (default) or float, the single-precision build for an "
                        "FPU without double support such as Cortex-M4F (tpv_sym/codegen/README.md)")
    _add_preset(c)
    c.set_defaults(func=cmd_codegen)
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
    _add_figure_options(mc, "the region of attraction and the t_conv histogram")
    mc.add_argument("--quiet", action="store_true", help="no progress on stderr")
    _add_preset(mc)
    mc.set_defaults(func=cmd_montecarlo)
    v = sub.add_parser("verify", help="check the paper's identities and inequalities on the symbolic model")
    v.add_argument("--out", default="report.json", help="JSON report (default report.json; '' for none)")
    v.add_argument("--samples", type=int, default=VERIFY_SAMPLES, help=f"random points per claim (default {VERIFY_SAMPLES})")
    v.add_argument("--seed", type=int, default=0, help="seed of the sampler (default 0)")
    v.add_argument("--markdown", default=None, metavar="FILE",
                   help="also write the Markdown table (VERIFICATION.md)")
    v.add_argument("--method", choices=("sample", "interval", "both"), default="sample",
                   help="sample: floating point at random points (fast); interval: symbolic zero test / 113-bit "
                   "evaluation for identities and interval proofs on boxes; both (default sample)")
    v.add_argument("--budget", type=float, default=VERIFY_BUDGET,
                   help=f"CPU seconds per entry for the interval prover and the 113-bit evaluation (default {VERIFY_BUDGET:g})")
    v.add_argument("--quiet", action="store_true", help="no progress on stderr")
    v.add_argument("--preset", default=None,
                   help="check the inequalities with a preset's gains (default: the Section 5 gains)")
    v.set_defaults(func=cmd_verify)
    from .tune import add_parser as _add_tune
    _add_tune(sub, _add_preset)
    fmu_command.add_parser(sub)
    for p in sub.choices.values():                 # every subcommand's --help lists the exit codes too
        p.epilog, p.formatter_class = EXIT_CODES_HELP, argparse.RawDescriptionHelpFormatter
    return ap


def _join_negative_values(ap: argparse.ArgumentParser, argv: list[str]) -> list[str]:
    """``--x0 -1,2,...`` (or ``--nu-eps -1e-3``): argparse takes a value that starts with
    '-' and is not a plain number for an option; join such values to their single-valued
    option as ``--x0=-1,2,...`` so that negative numbers work in either spelling."""
    single = set()
    stack = [ap]
    while stack:
        p = stack.pop()
        for a in p._actions:
            if isinstance(a, argparse._SubParsersAction):
                stack.extend(a.choices.values())
            elif a.option_strings and a.nargs is None and isinstance(a, argparse._StoreAction):
                single.update(a.option_strings)
    out, i = [], 0
    while i < len(argv):
        tok = argv[i]
        if tok in single and i + 1 < len(argv) and re.match(r"^-(\d|\.\d)", argv[i + 1]):
            out.append(f"{tok}={argv[i + 1]}")
            i += 2
            continue
        out.append(tok)
        i += 1
    return out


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
    from .. import interrupt

    ap = build_parser()
    _add_debug(ap)
    args = ap.parse_args(_join_negative_values(ap, sys.argv[1:] if argv is None else list(argv)))
    debug = bool(getattr(args, "debug", False)) or os.environ.get("TPV_SYM_DEBUG", "") not in ("", "0")
    interrupt.install()
    try:
        return args.func(args)
    except ParameterError as e:
        print(f"tpv-sym: error: {e}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except BrokenPipeError:               # stdout closed early (`tpv-sym verify | head`): quietly, as cat does
        try:
            os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        except (OSError, ValueError):
            pass
        return EXIT_SIGPIPE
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
