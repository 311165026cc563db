"""The paper's Figs. 2-8 from a SimulationResult (plotting only; no simulation here)."""
from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from .io import save_figure  # noqa: E402


def _fig(title):
    fig, ax = plt.subplots(figsize=(7, 4))
    ax.set_title(title)
    ax.grid(True, alpha=0.3)
    return fig, ax


def _lines(ax, t, y, labels, ylabel):
    for k, lab in enumerate(labels):
        ax.plot(t, y[:, k] if y.ndim > 1 else y, label=lab)
    ax.set_xlabel("time [s]")
    ax.set_ylabel(ylabel)
    ax.legend()


def write_figures(result, out_dir) -> list[Path]:
    """Write fig2_path3d.png ... fig8_inputs.png into out_dir; return the paths."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    t, s, paths = result.t, result.signals, []

    def save(fig, name):
        fig.tight_layout()
        p = out_dir / name
        save_figure(fig, p, dpi=110)
        plt.close(fig)
        paths.append(p)

    fig = plt.figure(figsize=(6, 6))
    ax = fig.add_subplot(projection="3d")
    ax.plot(*result.x[:, 0:3].T, label="vehicle p(t)")
    ax.plot(*result.ref[:, 0:3].T, "--", label="desired p_d(t)")
    ax.scatter(*result.x[0, 0:3], marker="o", label="p(0)")
    ax.set_xlabel("x [m]"); ax.set_ylabel("y [m]"); ax.set_zlabel("z [m] (down)")
    ax.invert_zaxis()
    ax.set_title("Fig. 2: vehicle path and desired path")
    ax.legend()
    save(fig, "fig2_path3d.png")

    fig, ax = _fig("Fig. 3: tracking error p - p_d")
    _lines(ax, t, s["p_tilde"], ["p~x", "p~y", "p~z"], "[m]")
    save(fig, "fig3_tracking_error.png")

    fig, ax = _fig("Fig. 4: kappa1, kappa2")
    _lines(ax, t, result.xc[:, 3:5], ["kappa1", "kappa2"], "")
    save(fig, "fig4_kappa.png")

    fig, ax = _fig("Fig. 5: estimates mu1_hat, vartheta1_hat, vartheta2_hat")
    _lines(ax, t, result.xc[:, [5, 7, 8]], ["mu1_hat", "vartheta1_hat", "vartheta2_hat"], "")
    save(fig, "fig5_estimates.png")

    fig, ax = _fig("Fig. 6: attitude error ||q~||, Q~ = Q_d^-1 (.) Q")
    _lines(ax, t, result.attitude_error_norm, ["||q~||"], "")
    save(fig, "fig6_attitude_error.png")

    fig, ax = _fig("Fig. 7: theta_hat, the estimate of 1/m")
    _lines(ax, t, s["theta_hat"], ["theta_hat"], "[1/kg]")
    ax.axhline(1 / result.params.m, color="k", ls=":", label="1/m")
    ax.legend()
    save(fig, "fig7_theta_hat.png")

    fig, (a1, a2) = plt.subplots(2, 1, figsize=(7, 6), sharex=True)
    a1.set_title("Fig. 8: thrust T and torque Gamma")
    a1.plot(t, s["T"], label="T [N]"); a1.legend(); a1.grid(True, alpha=0.3)
    _lines(a2, t, s["Gamma"], ["Gx", "Gy", "Gz"], "[N m]")
    a2.grid(True, alpha=0.3)
    save(fig, "fig8_inputs.png")
    return paths


REASON_COLORS = {"converged": "tab:green", "F_saturation": "tab:red", "kappa1_zero": "tab:orange",
                 "kappa2_zero": "tab:olive", "theta_hat_zero": "tab:brown", "step_size": "tab:purple",
                 "too_much_work": "tab:pink", "nan": "black", "not_converged": "tab:blue",
                 "rejected": "tab:gray", "cvodes": "tab:cyan"}


def write_study_figures(runs_csv, out_dir, study=None) -> list[Path]:
    """Region of attraction (||p~(0)|| against ||v~(0)||, and against the initial tilt) and
    the histogram of convergence times of a batch study, as PNG."""
    import numpy as np

    from .batch import read_runs
    from .reference import helix

    rows = read_runs(runs_csv)
    out_dir = Path(out_dir)
    r0 = helix().evaluate([0.0])[0]
    pt = np.array([[float(r[k]) for k in ("p0x", "p0y", "p0z")] for r in rows]) - r0[0:3]
    vt = np.array([[float(r[k]) for k in ("v0x", "v0y", "v0z")] for r in rows]) - r0[3:6]
    import casadi as ca

    from . import quaternion as quat
    from .extraction import desired_attitude
    from .params import Params

    q = np.array([[float(r[k]) for k in ("q0x", "q0y", "q0z", "q0w")] for r in rows])
    P = study.params if study is not None else Params()
    Qd0 = desired_attitude(P.Um * np.tanh(np.array(P.u0) / P.Um), P.g)      # Q_d(0) from F(0) = f(u0) (64)
    eta_t = np.array([float(quat.product(quat.inverse(Qd0), ca.DM(qi))[3]) for qi in q])
    turn = np.degrees(2 * np.arccos(np.clip(eta_t, -1, 1)))   # the law steers Q_tilde to eta_tilde = +1
    label = np.array(["converged" if r["status"] == "converged" else (r["reason"] or r["status"]) for r in rows])
    paths = []
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(11, 4.5))
    for lab in sorted(set(label)):
        m = label == lab
        kw = dict(s=14, color=REASON_COLORS.get(lab, "gray"), label=f"{lab} ({m.sum()})")
        a1.scatter(np.linalg.norm(pt[m], axis=1), np.linalg.norm(vt[m], axis=1), **kw)
        a2.scatter(turn[m], np.linalg.norm(vt[m], axis=1), **kw)
    a1.set_xlabel("||p~(0)|| [m]"); a1.set_ylabel("||v~(0)|| [m/s]")
    a2.set_xlabel("rotation to eta_tilde = +1, 2 arccos(eta_tilde(0)) [deg]"); a2.set_ylabel("||v~(0)|| [m/s]")
    a1.set_title("Region of attraction: outcome by initial errors")
    a2.set_title("Outcome by initial attitude")
    for a in (a1, a2):
        a.grid(True, alpha=0.3)
    a1.legend(fontsize=8)
    fig.tight_layout()
    p = out_dir / "region_of_attraction.png"
    save_figure(fig, p, dpi=110); plt.close(fig); paths.append(p)

    tc = np.array([float(r["t_conv"]) for r in rows if r["t_conv"] not in ("", None)])
    fig, ax = _fig(f"Convergence times ({tc.size} of {len(rows)} runs converge)")
    if tc.size:
        ax.hist(tc, bins=min(30, max(5, tc.size // 2)), color="tab:green")
    ax.set_xlabel("t_conv: ||p~|| < 5 cm from then on [s]"); ax.set_ylabel("runs")
    fig.tight_layout()
    p = out_dir / "t_conv_histogram.png"
    save_figure(fig, p, dpi=110); plt.close(fig); paths.append(p)
    return paths
