"""What the smoothing nu_eps of the sign term (45) costs and changes.

    python benchmarks/nu_eps.py [--t-final 100] [--seed 9] [--reps 3]

For each nu_eps: CVODES steps, rhs evaluations, median wall time over --reps runs,
and the tracking errors; ratios are against the default nu_eps measured in the same run.
nu_eps = 0 (the paper's law exactly) is included: CVODES is expected to stall on it.
"""
import argparse
import statistics


from tpv_sym import Params, simulate

ap = argparse.ArgumentParser()
ap.add_argument("--t-final", type=float, default=100.0)
ap.add_argument("--seed", type=int, default=9)
ap.add_argument("--reps", type=int, default=3)
args = ap.parse_args()

default = Params().nu_eps
rows = []
for eps in (1e-1, 1e-2, 1e-3, 1e-4, 1e-5, 0.0):
    walls, r = [], None
    for _ in range(args.reps):
        r = simulate(Params(nu_eps=eps), seed=args.seed, t_final=args.t_final)
        walls.append(r.stats["wall_s"])
    late = r.t >= min(50.0, r.t[-1])
    rows.append((eps, r, statistics.median(walls),
                 r.p_tilde_norm[late].max(), r.attitude_error_norm[late].max()))
base = next(row for row in rows if row[0] == default)
print(f"seed {args.seed}, t_final {args.t_final} s, median of {args.reps} runs; ratios vs nu_eps = {default:g}")
print(f"{'nu_eps':>8} {'status':>13} {'t_end':>6} {'t_conv':>7} {'steps':>7} {'rhs':>7} {'wall_s':>7} "
      f"{'wall/base':>9} {'max|p~| t>=50':>14} {'max|q~| t>=50':>14}")
for eps, r, wall, pe, qe in rows:
    tc = r.t_conv
    print(f"{eps:>8g} {r.status:>13} {r.t[-1]:>6.1f} {tc if tc is None else round(tc, 2)!s:>7} "
          f"{r.stats['n_steps']:>7} {r.stats['n_rhs']:>7} {wall:>7.2f} {wall / base[2]:>9.2f} {pe:>14.3e} {qe:>14.3e}")
