"""The paper's Figs. 2-8 from a SimulationResult, and the batch-study figures
(plotting only; no simulation here).

Every figure uses the paper's symbols (matplotlib mathtext), labels and units on
every axis, and a footer with the seed, the parameter preset and the run's status;
a failed run marks its failure time on every time axis.  The tracking and attitude
errors get a log-scale panel, so the steady error is visible.  ``make_figures``
builds the figures (tested for this metadata), ``write_figures`` saves them as
png, pdf or svg at a chosen resolution.

Units of the adaptive quantities: kappa1, kappa2 multiply sigma1 ||.||, sigma2 ||.||
inside the boundary layers of (16), (30), and the paper applies tanh to p_tilde
and s1 directly, so its laws are not dimensionally homogeneous; the gains are
plotted as pure numbers [-].  mu1_hat bounds a term of w = F' (29), so it is in
m/s^3; vartheta1_hat, vartheta2_hat multiply ||Omega|| and ||Omega|| ||omega_tilde||
in V_R' (48)-(49), so they are in N m and N m s.
"""
from __future__ import annotations

from pathlib import Path

import casadi as ca
import matplotlib
import numpy as np

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.ticker import MaxNLocator  # noqa: E402

from .errors import ParameterError  # noqa: E402
from .files import read_runs, save_figure  # noqa: E402
from .model import quaternion as quat  # noqa: E402
from .model.extraction import desired_attitude  # noqa: E402
from .model.reference import helix  # noqa: E402
from .params.core import Params  # noqa: E402

__all__ = ["FORMATS", "DPI", "FIGURES", "preset_name", "failure_time", "footer", "make_figures",
           "check_figure_options", "write_figures", "REASON_COLORS", "study_footer", "make_study_figures",
           "write_study_figures", "write_roa_comparison", "write_pareto"]

FORMATS = ("png", "pdf", "svg")
DPI = 200
FIGURES = ("fig2_path3d", "fig3_tracking_error", "fig4_kappa", "fig5_estimates", "fig6_attitude_error",
           "fig7_theta_hat", "fig8_inputs")


def preset_name(params) -> str:
    """The shipped preset (Params.presets()) whose values these are, "section5" for the
    paper's; "custom" for anything else."""
    values = params.to_dict()
    for name in ["section5"] + [n for n in Params.presets() if n != "section5"]:
        if Params.preset(name).to_dict() == values:
            return name
    return "custom"


def failure_time(result) -> float | None:
    """The time at which a failed run stopped (its last good sample), else None."""
    if result.status != "failed" or not result.t.size:
        return None
    return float(result.t[-1])


def footer(result) -> str:
    """Seed (or "x(0) given"), preset, status with the reason code and times."""
    seed = f"seed {result.seed}" if result.seed is not None else "x(0) given"
    status = f"status: {result.status}"
    if result.status == "converged" and result.t_conv is not None:
        status += f" ($\\|\\tilde{{p}}\\|$ < 5 cm from t = {result.t_conv:.2f} s)"
    elif result.status == "failed":
        status += f" ({result.reason_code} at t = {failure_time(result):.3g} s)"
    elif result.reason_code:
        status += f" ({result.reason_code})"
    variant = "  |  variant: shortest rotation" if getattr(result.params, "shortest_rotation", 0) else ""
    return f"{seed}  |  preset: {preset_name(result.params)}{variant}  |  {status}"


def _finish(fig, text):
    fig.tight_layout(rect=(0, 0.045, 1, 1))
    fig.text(0.5, 0.012, text, ha="center", va="bottom", fontsize=8, color="0.25")


def _mark_failure(ax, result):
    tf = failure_time(result)
    if tf is not None:
        ax.axvline(tf, color="tab:red", ls="--", lw=1.2, label=f"failure ({result.reason_code})")


def _time_axes(ax, result, ylabel, log=False, legend="best"):
    ax.set_xlabel("time $t$ [s]")
    ax.set_ylabel(ylabel)
    if log:
        ax.set_yscale("log")
    ax.grid(True, alpha=0.3, which="both" if log else "major")
    _mark_failure(ax, result)
    ax.legend(fontsize=8, loc=legend)


def _positive(y):
    """For a log axis: exact zeros (e.g. at an equilibrium) would vanish; show them at the floor."""
    y = np.asarray(y, dtype=float)
    pos = y[y > 0]
    return np.maximum(y, pos.min() if pos.size else 1e-300)


def make_figures(result, only=None) -> dict:
    """{name: matplotlib Figure} for Figs. 2-8 of the paper (names as in FIGURES; ``only``:
    a subset of the names)."""
    t, s, P = result.t, result.signals, result.params
    foot = footer(result)
    figs = {}
    unknown = set(only or ()) - set(FIGURES)
    if unknown:
        raise ValueError(f"unknown figures {sorted(unknown)}; known: {FIGURES}")

    def want(name):
        return only is None or name in only

    if want("fig2_path3d"):
        fig = plt.figure(figsize=(6.4, 6.4))
        ax = fig.add_subplot(projection="3d")
        ax.plot(*result.x[:, 0:3].T, label="vehicle $p(t)$")
        ax.plot(*result.ref[:, 0:3].T, "--", label="desired $p_d(t)$")
        ax.scatter(*result.x[0, 0:3], marker="o", label="$p(0)$")
        if failure_time(result) is not None:
            ax.scatter(*result.x[-1, 0:3], marker="x", color="tab:red", s=60,
                       label=f"failure ({result.reason_code}, t = {failure_time(result):.3g} s)")
        ax.set_xlabel("$x$ [m]"); ax.set_ylabel("$y$ [m]"); ax.set_zlabel("$z$ [m] (down)")
        ax.invert_zaxis()
        ax.set_title("Fig. 2: vehicle path $p(t)$ and desired path $p_d(t)$")
        ax.legend(fontsize=8)
        _finish(fig, foot)
        figs["fig2_path3d"] = fig

    if want("fig3_tracking_error"):
        fig, (a1, a2) = plt.subplots(2, 1, figsize=(7, 6), sharex=True)
        a1.set_title(r"Fig. 3: tracking error $\tilde{p} = p - p_d$")
        for k, c in enumerate("xyz"):
            a1.plot(t, s["p_tilde"][:, k], label=rf"$\tilde{{p}}_{c}$")
        _time_axes(a1, result, r"$\tilde{p}$ [m]")
        a1.set_xlabel("")
        a2.plot(t, _positive(result.p_tilde_norm), color="k", label=r"$\|\tilde{p}\|$")
        a2.axhline(0.05, color="tab:green", ls=":", label="5 cm (convergence radius)")
        _time_axes(a2, result, r"$\|\tilde{p}\|$ [m] (log)", log=True)
        _finish(fig, foot)
        figs["fig3_tracking_error"] = fig

    if want("fig4_kappa"):
        fig, ax = plt.subplots(figsize=(7, 4))
        ax.set_title(r"Fig. 4: adaptive gains $\kappa_1$, $\kappa_2$ (17), (31)")
        ax.plot(t, result.state("kappa1"), label=r"$\kappa_1$")
        ax.plot(t, result.state("kappa2"), label=r"$\kappa_2$")
        ax.axhline(0, color="k", lw=0.6)
        _time_axes(ax, result, r"$\kappa_1$, $\kappa_2$ [–]")
        _finish(fig, foot)
        figs["fig4_kappa"] = fig

    if want("fig5_estimates"):
        fig, axes = plt.subplots(3, 1, figsize=(7, 6.5), sharex=True)
        axes[0].set_title(r"Fig. 5: estimates $\hat{\mu}_1$ (37), $\hat{\vartheta}_1$, $\hat{\vartheta}_2$ (46)-(47)")
        for a, name, lab, unit in ((axes[0], "mu1_hat", r"\hat{\mu}_1", "m/s$^3$"),
                                   (axes[1], "vartheta1_hat", r"\hat{\vartheta}_1", "N m"),
                                   (axes[2], "vartheta2_hat", r"\hat{\vartheta}_2", "N m s")):
            a.plot(t, result.state(name), label=f"${lab}$")
            _time_axes(a, result, f"${lab}$ [{unit}]")
            if a is not axes[2]:
                a.set_xlabel("")
        _finish(fig, foot)
        figs["fig5_estimates"] = fig

    if want("fig6_attitude_error"):
        fig, (a1, a2) = plt.subplots(2, 1, figsize=(7, 6), sharex=True)
        a1.set_title(r"Fig. 6: attitude error $\|\tilde{q}\|$, $\tilde{Q} = Q_d^{-1} \odot Q$")
        a1.plot(t, result.attitude_error_norm, label=r"$\|\tilde{q}\|$")
        _time_axes(a1, result, r"$\|\tilde{q}\|$ [–]")
        a1.set_xlabel("")
        a2.plot(t, _positive(result.attitude_error_norm), color="k", label=r"$\|\tilde{q}\|$")
        _time_axes(a2, result, r"$\|\tilde{q}\|$ [–] (log)", log=True)
        _finish(fig, foot)
        figs["fig6_attitude_error"] = fig

    if want("fig7_theta_hat"):
        fig, ax = plt.subplots(figsize=(7, 4.4))
        ax.set_title(r"Fig. 7: $\hat{\theta} = \theta_0 + \hat{\bar{\theta}}$, the estimate of $1/m$ (38)")
        ax.plot(t, s["theta_hat"], label=r"$\hat{\theta}$")
        ax.axhline(1 / P.m, color="k", ls=":", label=f"$1/m$ = {1 / P.m:.4g}")
        B, eps = P.proj_B, P.proj_eps
        for sgn in (-1, 1):
            ax.axhline(P.theta0 + sgn * B, color="tab:orange", ls="--", lw=1,
                       label=r"$\theta_0 \pm B$ (projection acts, (7))" if sgn < 0 else None)
            ax.axhline(P.theta0 + sgn * (B + eps), color="tab:red", ls="-", lw=1,
                       label=r"$\theta_0 \pm (B + \varepsilon)$ (bound, Lemma 1)" if sgn < 0 else None)
        _time_axes(ax, result, r"$\hat{\theta}$ [1/kg]")
        th = s["theta_hat"]
        lo, hi = min(P.theta0 - B - eps, th.min()), max(P.theta0 + B + eps, th.max())
        ax.set_ylim(lo - 0.05 * (hi - lo), hi + 0.3 * (hi - lo))      # headroom for the legend
        ax.legend(fontsize=8, loc="upper center", ncol=2)
        _finish(fig, foot)
        figs["fig7_theta_hat"] = fig

    if want("fig8_inputs"):
        fig, (a1, a2) = plt.subplots(2, 1, figsize=(7, 6), sharex=True)
        a1.set_title(r"Fig. 8: thrust $T$ (63) and torque $\Gamma$ (44)")
        a1.plot(t, s["T"], label="$T$")
        _time_axes(a1, result, "$T$ [N]")
        a1.set_xlabel("")
        for k in range(3):
            a2.plot(t, s["Gamma"][:, k], label=rf"$\Gamma_{k + 1}$")
        _time_axes(a2, result, r"$\Gamma$ [N m]")
        _finish(fig, foot)
        figs["fig8_inputs"] = fig
    return figs


def check_figure_options(fmt, dpi):
    """Raise ParameterError for a figure format or resolution that cannot be written."""
    if fmt not in FORMATS:
        raise ParameterError("format", f"must be one of {', '.join(FORMATS)}, got {fmt!r}")
    if isinstance(dpi, bool) or not isinstance(dpi, (int, float)) or not np.isfinite(dpi) or not 10 <= dpi <= 2400:
        raise ParameterError("dpi", f"must be a number of dots per inch in [10, 2400], got {dpi!r}")


def _save_all(figs, out_dir, fmt, dpi) -> list[Path]:
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    paths = []
    for name, fig in figs.items():
        p = out_dir / f"{name}.{fmt}"
        save_figure(fig, p, dpi=dpi, metadata={"Title": name})
        plt.close(fig)
        paths.append(p)
    return paths


def write_figures(result, out_dir, fmt: str = "png", dpi: float = DPI, only=None) -> list[Path]:
    """Write fig2_path3d.<fmt> ... fig8_inputs.<fmt> (or the subset ``only``) into out_dir;
    return the paths."""
    check_figure_options(fmt, dpi)
    return _save_all(make_figures(result, only), out_dir, fmt, dpi)


REASON_COLORS = {"converged": "tab:green", "F_saturation": "tab:red", "kappa1_zero": "tab:orange",
                 "kappa2_zero": "tab:olive", "theta_hat_zero": "tab:brown", "step_size": "tab:purple",
                 "too_much_work": "tab:pink", "non_finite": "black", "nan": "black", "not_converged": "tab:blue",
                 "rejected": "tab:gray", "cvodes": "tab:cyan"}


def study_footer(rows, study=None) -> str:
    seeds = sorted(int(r["seed"]) for r in rows)
    span = f"seeds {seeds[0]}–{seeds[-1]}" if seeds else "no runs"
    params = study.params if study is not None else Params()
    n_conv = sum(r["status"] == "converged" for r in rows)
    extra = ""
    if study is not None and study.n != len(rows):
        extra = f" (of {study.n} requested: interrupted)"
    variant = "  |  variant: shortest rotation" if getattr(params, "shortest_rotation", 0) else ""
    return (f"{len(rows)} runs{extra}, {span}  |  preset: {preset_name(params)}{variant}  |  "
            f"converged {n_conv} of {len(rows)}")


def make_study_figures(rows, study=None) -> dict:
    """{"region_of_attraction": Figure, "t_conv_histogram": Figure} of a batch study's rows."""

    r0 = helix().evaluate([0.0])[0]
    pt = np.array([[float(r[k]) for k in ("p0x", "p0y", "p0z")] for r in rows]).reshape(-1, 3) - r0[0:3]
    vt = np.array([[float(r[k]) for k in ("v0x", "v0y", "v0z")] for r in rows]).reshape(-1, 3) - r0[3:6]
    q = np.array([[float(r[k]) for k in ("q0x", "q0y", "q0z", "q0w")] for r in rows]).reshape(-1, 4)
    P = study.params if study is not None else Params()
    Qd0 = desired_attitude(P.Um * np.tanh(np.array(P.u0) / P.Um), P.g)      # Q_d(0) from F(0) = f(u0) (64)
    eta_t = np.array([float(quat.product(quat.inverse(Qd0), ca.DM(qi))[3]) for qi in q])
    turn = np.degrees(2 * np.arccos(np.clip(eta_t, -1, 1)))   # the law steers Q_tilde to eta_tilde = +1
    label = np.array(["converged" if r["status"] == "converged" else (r["reason"] or r["status"]) for r in rows])
    foot = study_footer(rows, study)
    figs = {}

    fig, (a1, a2) = plt.subplots(1, 2, figsize=(11, 4.8))
    for lab in sorted(set(label)):
        m = label == lab
        kw = dict(s=14, color=REASON_COLORS.get(lab, "gray"), label=f"{lab} ({m.sum()})")
        a1.scatter(np.linalg.norm(pt[m], axis=1), np.linalg.norm(vt[m], axis=1), **kw)
        a2.scatter(turn[m], np.linalg.norm(vt[m], axis=1), **kw)
    a1.set_xlabel(r"$\|\tilde{p}(0)\|$ [m]"); a1.set_ylabel(r"$\|\tilde{v}(0)\|$ [m/s]")
    a2.set_xlabel(r"rotation to $\tilde{\eta} = +1$, $2 \arccos \tilde{\eta}(0)$ [deg]")
    a2.set_ylabel(r"$\|\tilde{v}(0)\|$ [m/s]")
    a1.set_title("Region of attraction: outcome by initial errors")
    a2.set_title("Outcome by initial attitude")
    for a in (a1, a2):
        a.grid(True, alpha=0.3)
    a1.legend(fontsize=8)
    _finish(fig, foot)
    figs["region_of_attraction"] = fig

    tc = np.array([float(r["t_conv"]) for r in rows if r["t_conv"] not in ("", None)])
    fig, ax = plt.subplots(figsize=(7, 4))
    ax.set_title(f"Convergence times ({tc.size} of {len(rows)} runs converge)")
    if tc.size:
        ax.hist(tc, bins=min(30, max(5, tc.size // 2)), color="tab:green", edgecolor="white")
    ax.set_xlabel(r"$t_\mathrm{conv}$: $\|\tilde{p}\|$ < 5 cm from then on [s]")
    ax.set_ylabel("runs [count]")
    ax.yaxis.set_major_locator(MaxNLocator(integer=True))
    ax.grid(True, alpha=0.3)
    _finish(fig, foot)
    figs["t_conv_histogram"] = fig
    return figs


def write_study_figures(runs_csv, out_dir, study=None, fmt: str = "png", dpi: float = DPI) -> list[Path]:
    """Region of attraction (||p~(0)|| against ||v~(0)||, and against the initial rotation)
    and the histogram of convergence times of a batch study."""

    check_figure_options(fmt, dpi)
    return _save_all(make_study_figures(read_runs(runs_csv), study), out_dir, fmt, dpi)


def _roa_points(rows, P):
    """(||p~(0)||, ||v~(0)||, rotation to eta_tilde = +1 [deg], outcome label) of batch rows."""
    r0 = helix().evaluate([0.0])[0]
    pt = np.array([[float(r[k]) for k in ("p0x", "p0y", "p0z")] for r in rows]) - r0[0:3]
    vt = np.array([[float(r[k]) for k in ("v0x", "v0y", "v0z")] for r in rows]) - r0[3:6]
    q = np.array([[float(r[k]) for k in ("q0x", "q0y", "q0z", "q0w")] for r in rows])
    Qd0 = desired_attitude(P.Um * np.tanh(np.array(P.u0) / P.Um), P.g)      # Q_d(0) from F(0) = f(u0) (64)
    eta_t = np.array([float(quat.product(quat.inverse(Qd0), ca.DM(qi))[3]) for qi in q])
    turn = np.degrees(2 * np.arccos(np.clip(eta_t, -1, 1)))
    label = np.array(["converged" if r["status"] == "converged" else (r["reason"] or r["status"]) for r in rows])
    return np.linalg.norm(pt, axis=1), np.linalg.norm(vt, axis=1), turn, label


def write_roa_comparison(runs_csvs, titles, params, path) -> Path:
    """Region-of-attraction figures of montecarlo side by side (one column per parameter set,
    the same draws): outcome against (||p~(0)||, ||v~(0)||) and against the initial rotation."""
    fig, axes = plt.subplots(2, len(runs_csvs), figsize=(5.5 * len(runs_csvs), 8.5), squeeze=False)
    for j, (csv_path, title, P) in enumerate(zip(runs_csvs, titles, params)):
        rows = read_runs(csv_path)
        pn, vn, turn, label = _roa_points(rows, P)
        a1, a2 = axes[0, j], axes[1, j]
        for lab in sorted(set(label)):
            m = label == lab
            kw = dict(s=8, color=REASON_COLORS.get(lab, "gray"), label=f"{lab} ({m.sum()})")
            a1.scatter(pn[m], vn[m], **kw)
            a2.scatter(turn[m], vn[m], **kw)
        conv = int((label == "converged").sum())
        a1.set_title(f"{title}: {conv}/{len(rows)} converge", fontsize=10)
        a1.set_xlabel("||p~(0)|| [m]"); a1.set_ylabel("||v~(0)|| [m/s]")
        a2.set_xlabel("rotation to eta_tilde = +1 [deg]"); a2.set_ylabel("||v~(0)|| [m/s]")
        for a in (a1, a2):
            a.grid(True, alpha=0.3)
        a1.legend(fontsize=8)
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path, dpi=100); plt.close(fig)
    return path


def write_pareto(trial_rows, path, best=None) -> Path:
    """The search's trials: converged fraction against median t_conv, coloured by how close
    F comes to its box (max |F_i|/Um); pruned trials (first draws all failed) as grey crosses at their fraction 0."""
    done = [r for r in trial_rows if r["state"] == "COMPLETE"]
    pruned = [r for r in trial_rows if r["state"] == "PRUNED"]
    fig, ax = plt.subplots(figsize=(7, 4.8))
    if done:
        f = np.array([r["converged_fraction"] for r in done], float)
        t = np.array([r["t_conv_q50"] for r in done], float)
        e = np.array([r["max_F_over_Um"] for r in done], float)
        sc = ax.scatter(t, 100 * f, c=e, cmap="viridis", s=22)
        fig.colorbar(sc, ax=ax, label="effort: max |F_i|/Um over the draws")
        for r in done:
            if r["number"] == 0 or f"trial{r['number']}" == best:
                ax.annotate("trial 0: the base preset's gains" if r["number"] == 0 else f"chosen: trial {r['number']}",
                            (r["t_conv_q50"], 100 * r["converged_fraction"]), fontsize=8,
                            xytext=(5, -12 if r["number"] == 0 else 5), textcoords="offset points")
    if pruned:
        ax.scatter([r["t_conv_q50"] for r in pruned], [100 * r["converged_fraction"] for r in pruned],
                   marker="x", color="gray", s=14, label=f"pruned ({len(pruned)})")
        ax.legend(fontsize=8, loc="lower right")
    ax.set_xlabel("median t_conv of the converged runs [s] (the horizon if none)")
    ax.set_ylabel("converged fraction of the search draws [%]")
    ax.set_title("tpv-sym tune: trials (search draws, short horizon)")
    ax.grid(True, alpha=0.3)
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path, dpi=110); plt.close(fig)
    return path
