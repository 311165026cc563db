"""``tpv-sym fmu``: write an FMI 2.0 FMU of the sampled controller or of the closed loop."""
from __future__ import annotations

from ..errors import BuildError, ParameterError
from ..fmu import DEFAULT_SAMPLE_RATE, build_closed_loop_fmu, build_controller_fmu
from ..params.core import Params
from ..scenario import initial_state

__all__ = ["add_parser", "run"]

KINDS = ("controller", "closed-loop")


def add_parser(sub):
    f = sub.add_parser("fmu", help="write an FMI 2.0 FMU: the sampled controller (co-simulation) or the closed "
                                   "loop (model exchange), for Simulink, OpenModelica, Dymola")
    f.add_argument("--kind", choices=KINDS, required=True,
                   help="controller: co-simulation FMU of the sampled controller (inputs the state and the "
                        "reference, outputs T, Gx, Gy, Gz, health); closed-loop: model-exchange FMU of plant + "
                        "controller on the Section 5 helix")
    f.add_argument("--out", required=True, metavar="FILE.fmu", help="the FMU file to write")
    f.add_argument("--params", default=None, metavar="FILE",
                   help="TOML or JSON file of parameter overrides (of the preset): the FMU's default parameter values")
    f.add_argument("--sample-rate", type=float, default=None, metavar="HZ",
                   help=f"controller: sample rate = 1 / communication step (default {DEFAULT_SAMPLE_RATE:g} Hz)")
    f.add_argument("--recovery", action="store_true",
                   help="controller: the FMU's parameter recovery starts at 1, the recovery supervisor after each "
                        "sample (tpv_supervised_step, as Controller(recovery=True); not the paper's law); default 0")
    f.add_argument("--seed", type=int, default=None, metavar="N",
                   help="closed-loop: x(0) start values from the Section 5 draw of this seed (default 9, as "
                        "tpv-sym simulate)")
    f.add_argument("--preset", default="section5",
                   help="named parameter set (tpv_sym/params/presets/*.toml; default section5 = the paper's values)")
    f.set_defaults(func=run)
    return f


def run(args) -> int:
    base = Params.preset(args.preset)                 # then the overrides of --params, as every subcommand
    params = Params.load(args.params, base=base) if args.params else base
    try:
        if args.kind == "controller":
            if args.seed is not None:
                raise ParameterError("seed", "--seed sets the closed loop's x(0); the controller FMU has no plant "
                                     "state")
            rate = DEFAULT_SAMPLE_RATE if args.sample_rate is None else args.sample_rate
            path = build_controller_fmu(args.out, params=params, sample_rate=rate, recovery=args.recovery)
            what = (f"FMI 2.0 co-simulation FMU of the sampled controller, Ts = {1.0 / rate:g} s"
                    + (", recovery = 1" if args.recovery else ""))
        else:
            if args.recovery:
                raise ParameterError("recovery", "--recovery is the controller FMU's; the closed loop flies the "
                                     "paper's law")
            if args.sample_rate is not None:
                raise ParameterError("sample_rate", "--sample-rate is the controller FMU's; the closed loop is "
                                     "continuous (model exchange)")
            x0 = None if args.seed is None else initial_state(args.seed)
            path = build_closed_loop_fmu(args.out, params=params, x0=x0)
            what = "FMI 2.0 model-exchange FMU of the closed loop"
    except BuildError as e:                           # no compiler: the environment, one line, exit 2
        raise ParameterError("CC", str(e)) from None
    print(f"wrote {path} ({what}, {path.stat().st_size} bytes)")
    return 0
