"""The yaw extension against the paper's law on the same draws (tpv_sym/model/README.md, "Yaw reference").

    python examples/yaw_reference.py --seeds 0-19 --rate 0.2

For each seed of the Section 5 initial-condition distribution it simulates the paper's
law (yaw_tracking = 0, the helix with psi_d = 0, heading left to the extraction (64))
and the yaw extension (yaw_tracking = 1, psi_d(t) = rate t), 100 s each, and prints a
Markdown table: status and convergence time t_conv (||p~|| stays below 5 cm) of both,
the RMS position error over t >= 20 s, and for the extension the heading error
|heading(Q) - psi_d| (extraction.heading) at the end and its max over t >= 50 s.
"""
from __future__ import annotations

import argparse
import sys

import numpy as np
from tqdm import tqdm

from tpv_sym.model.extraction import heading
from tpv_sym.layout import REF, X
from tpv_sym.params import Params
from tpv_sym.model.reference import helix
from tpv_sym.sim.run import simulate


def _seeds(text):
    a, _, b = text.partition("-")
    return list(range(int(a), int(b or a) + 1))


def _rms_after(r, t0):
    m = r.t >= t0
    return float(np.sqrt(np.mean(r.p_tilde_norm[m] ** 2))) if m.any() else float("nan")


def _yaw_error(r):
    return np.abs(np.angle(np.exp(1j * (heading(r.x[:, X.slice("q")]) - r.ref[:, REF.index("psi_d")]))))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=_seeds, default=_seeds("0-19"), help="a seed or a range a-b (default 0-19)")
    ap.add_argument("--rate", type=float, default=0.2, help="psi_d = rate t [rad/s] (default 0.2)")
    ap.add_argument("--t-final", type=float, default=100.0)
    ap.add_argument("--quiet", action="store_true")
    args = ap.parse_args(argv)
    rows = []
    for seed in tqdm(args.seeds, desc="seeds", unit="seed", file=sys.stderr, disable=args.quiet):
        off = simulate(Params(), seed=seed, t_final=args.t_final)
        on = simulate(Params(yaw_tracking=1), seed=seed, t_final=args.t_final, reference=helix(args.rate))
        e = _yaw_error(on)
        late = on.t >= 50
        rows.append((seed, off, on, e[-1], e[late].max() if late.any() else float("nan")))

    def tc(r):
        return f"{r.t_conv:.2f}" if r.t_conv is not None else "–"

    print(f"psi_d = {args.rate:g} t rad, {args.t_final:g} s, seeds {args.seeds[0]}-{args.seeds[-1]}\n")
    print("| seed | paper: status | t_conv [s] | RMS p~, t>=20 [m] | yaw on: status | t_conv [s] | "
          "RMS p~, t>=20 [m] | yaw err. final [rad] | yaw err. max t>=50 [rad] |")
    print("|---|---|---|---|---|---|---|---|---|")
    for seed, off, on, ef, em in rows:
        print(f"| {seed} | {off.status} | {tc(off)} | {_rms_after(off, 20):.3g} | {on.status} | {tc(on)} | "
              f"{_rms_after(on, 20):.3g} | {ef:.3g} | {em:.3g} |")
    both = [(off, on) for _, off, on, _, _ in rows if off.t_conv is not None and on.t_conv is not None]
    n_off = sum(off.status == "converged" for _, off, _, _, _ in rows)
    n_on = sum(on.status == "converged" for _, _, on, _, _ in rows)
    same = sum(off.status == on.status for _, off, on, _, _ in rows)
    print(f"\nconverged: paper {n_off}/{len(rows)}, yaw on {n_on}/{len(rows)}; same status on {same}/{len(rows)} draws")
    if both:
        d = np.array([on.t_conv - off.t_conv for off, on in both])
        rr = np.array([_rms_after(on, 20) / _rms_after(off, 20) for off, on in both])
        em = np.array([em for _, off, on, _, em in rows if off.t_conv is not None and on.t_conv is not None])
        print(f"on the {len(both)} draws both converge: t_conv(on) - t_conv(paper) in [{d.min():.2f}, {d.max():.2f}] s "
              f"(median {np.median(d):.2f}); RMS p~ (t>=20) ratio on/paper in [{rr.min():.3f}, {rr.max():.3f}]; "
              f"max yaw error over t>=50 s at most {em.max():.3g} rad")
    return 0


if __name__ == "__main__":
    sys.exit(main())
