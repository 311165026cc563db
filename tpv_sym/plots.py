"""The paper's Figs. 2-8 from a SimulationResult (plotting only; no simulation here)."""
from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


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
        fig.savefig(p, dpi=110)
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
