"""Reproduce Section 5 of Kabiri, Atrianfar & Menhaj (2017) and set the results beside
the paper's statements.

    python examples/paper_section5.py [OUT_DIR]      (default: out/paper_section5)

Writes Figs. 2-8 as PNG into OUT_DIR and prints a comparison table.  The figures of
tpv_sym/sim/README.md are regenerated with ``python examples/paper_section5.py examples/figures``.
"""
import sys
from pathlib import Path

import numpy as np

from tpv_sym import Params, simulate
from tpv_sym.plots import write_figures


def main(out_dir):
    params = Params()
    r = simulate(params)                      # default seed, 100 s, Section 5 reference and disturbances
    s = r.summary()
    write_figures(r, out_dir)
    th = r.signals["theta_hat"]
    # "stable after about 20 s": from when on the torque stops its large excursions
    G = np.linalg.norm(r.Gamma, axis=1)
    t_quiet = r.t[np.nonzero(G > 0.5)[0][-1] + 1] if np.any(G > 0.5) else 0.0
    rows = [
        ("position error converges", "about 16 s (Fig. 3)",
         f"||p~|| < 5 cm from t = {s['t_conv']:.2f} s on" if s["t_conv"] is not None else "never"),
        ("system stable", "after about 20 s (Fig. 4)",
         f"||Gamma|| <= 0.5 N m from t = {t_quiet:.2f} s on"),
        ("kappa1, kappa2 positive", "yes (Fig. 4)",
         f"min kappa1 = {s['min_kappa1']:.4f}, min kappa2 = {s['min_kappa2']:.4f}"),
        ("theta_hat bounded", "inside projection bound, near 1/m = 10 (Fig. 7)",
         f"theta_hat in [{th.min():.3f}, {th.max():.3f}], final {th[-1]:.3f}; bound [5.9, 14.1]"),
        ("final tracking error", "-", f"{s['final_p_tilde_norm']:.2e} m at t = 100 s"),
        ("attitude error after 50 s", "-", f"max ||q~|| = {r.attitude_error_norm[r.t >= 50].max():.2e}"),
    ]
    print(f"Section 5, seed {r.seed}, x(0) = {np.array2string(r.x0, precision=3)}")
    print(f"status: {r.status}; CVODES {s['n_steps']} steps, wall {s['wall_s']:.2f} s\n")
    w = max(len(a) for a, _, _ in rows)
    print(f"{'quantity':<{w}} | paper | tpv_sym")
    for a, b, c in rows:
        print(f"{a:<{w}} | {b} | {c}")
    return 0 if r.status == "converged" else 1


if __name__ == "__main__":
    out = Path(sys.argv[1]) if len(sys.argv) > 1 else Path("out") / "paper_section5"
    sys.exit(main(out))
