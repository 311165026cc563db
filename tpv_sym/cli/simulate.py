"""``tpv-sym simulate``: one closed-loop run (Section 5 by default), or the replay of one."""
from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

from .. import files as io, interrupt
from ..checks import finite
from ..errors import ParameterError
from ..layout import REF, X
from ..model.extraction import heading
from ..model.reference import helix
from ..params.core import Params
from ..params.fields import help_text
from ..scenario import DEFAULT_SEED
from ..sim.replay import load as load_replay, params_file, recorded_trajectory
from ..sim import backends
from ..sim.run import simulate
from .common import (PARAMS_HELP, VARIANT_HELP, add_figure_options, add_preset, figure_options, params_of,
                     refuse_with)

__all__ = ["add_parser", "run", "summary_lines"]



def add_parser(sub):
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
    s.add_argument("--nu-eps", type=float, default=None, metavar="E", help=help_text("nu_eps", Params().nu_eps, "0 = the paper's law"))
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
    add_figure_options(s, "Figs. 2-8")
    s.add_argument("--quiet", action="store_true", help="no progress on stderr")
    add_preset(s)
    s.set_defaults(func=run)
    return s


def summary_lines(result) -> list[str]:
    """The lines `tpv-sym simulate` prints about a result."""
    s = result.summary()
    tc = s["t_conv"]
    code = f"{s['reason_code']}: " if s["reason_code"] and s["reason_code"] != s["status"] else ""
    return [f"status: {s['status']}" + (f" ({code}{s['reason']})" if s["reason"] else ""),
            "||p~|| < 5 cm from t = " + (f"{tc:.2f} s on" if tc is not None else "never (does not stay below)"),
            f"final ||p~||: {s['final_p_tilde_norm']:.3g} m at t = {s['t_end']:.4g} s",
            f"min kappa1: {s['min_kappa1']:.6g}   min kappa2: {s['min_kappa2']:.6g}",
            f"final theta_hat: {s['final_theta_hat']:.6g} 1/kg (true 1/m = {1 / result.params.m:.6g})",
            backends.describe(result)]


def _yaw_line(result) -> str:
    """|heading(Q) - psi_d| (extraction.heading): final, and max over the second half of the run."""
    e = np.abs(np.angle(np.exp(1j * (heading(result.x[:, X.slice("q")]) - result.ref[:, REF.index("psi_d")]))))
    half = result.t >= result.t[-1] / 2
    return f"yaw error |heading - psi_d|: final {e[-1]:.3g} rad, max over t >= {result.t[-1] / 2:.4g} s {e[half].max():.3g} rad"


def _write_run(result, out: Path) -> None:
    io.write_trajectory(result, out / "trajectory.csv")
    io.write_params(result, out / "params.json", trajectory=out / "trajectory.csv")
    for line in summary_lines(result):
        print(line)
    if result.params.yaw_tracking:
        print(_yaw_line(result))
    print(f"wrote {out / 'trajectory.csv'} and {out / 'params.json'}")


def run(args) -> int:
    if args.replay:
        refuse_with(args, "replay", "--replay", "a replay repeats the recorded run exactly",
                    ("seed", "x0", "t_final", "dt", "params", "nu_eps", "dist_scale", "shortest_rotation",
                     "yaw_rate", "sample_rate", "substeps"))
        src = params_file(args.replay)
        if Path(args.out).resolve() == src.parent.resolve():
            raise ParameterError("out", f"{args.out!r} is the folder of the replayed run; write the replay elsewhere")
        kw = load_replay(src)
        recorded = recorded_trajectory(src)
    else:
        refuse_with(args, "seed", "--x0", "--seed draws x(0), --x0 gives it", ("seed",) if args.x0 else ())
        params = params_of(args)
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
            finite("yaw_rate", args.yaw_rate, unit="rad/s")     # NaN was a CVODES failure, exit 1
            kw.update(params=params.replace(yaw_tracking=1.0), reference=helix(args.yaw_rate))
        if args.sample_rate is not None:
            kw.update(sample_rate=args.sample_rate, substeps=1 if args.substeps is None else args.substeps)
        elif args.substeps is not None:
            raise ParameterError("substeps", "--substeps needs --sample-rate (the sampled-data mode)")
        recorded = None
    fig_kw = figure_options(args)
    out = io.check_output_dir(args.out, "out", files=("trajectory.csv", "params.json"))  # before computing
    io.begin_run(out, "params.json")                     # params.json is written last (files.py)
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
        from ..plots import write_figures                # matplotlib only when figures are asked for
        paths = write_figures(result, out, **fig_kw)
        print(f"wrote {len(paths)} figures to {out}")
    if result.status == "failed":
        print(f"tpv-sym: simulation failed ({result.reason_code}): {result.reason}", file=sys.stderr)
        return 1
    return 0
