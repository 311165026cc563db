"""Figures: the paper's symbols, labels and units on every axis, log panels for
the errors, projection bounds, seed/preset/status footer, failure time, integer
histogram counts, formats and resolution."""
import struct

import matplotlib.pyplot as plt
import numpy as np
import pytest

from tpv_sym import ParameterError, Params, simulate
from tpv_sym.plots import FIGURES, make_figures, make_study_figures, preset_name, write_figures


@pytest.fixture(scope="module")
def failed():
    r = simulate(seed=0, t_final=1.0)
    assert r.status == "failed" and r.reason_code == "F_saturation"
    return r


@pytest.fixture(scope="module")
def failed_figs(failed):
    figs = make_figures(failed)          # built once for the tests that read them
    yield figs
    plt.close("all")


@pytest.fixture(scope="module")
def ok():
    return simulate(Params(k3=9.0), seed=9, t_final=0.5)


def _texts(fig):
    return [t.get_text() for t in fig.texts]


def _axes(fig):
    return [a for a in fig.axes if a.get_visible()]


def test_every_axis_labelled_with_units_and_footer(failed_figs):
    figs = failed_figs
    assert list(figs) == list(FIGURES)
    for name, fig in figs.items():
        for ax in _axes(fig):
            labels = [ax.get_xlabel(), ax.get_ylabel()] + ([ax.get_zlabel()] if hasattr(ax, "get_zlabel") else [])
            if name != "fig2_path3d" and ax is not _axes(fig)[-1]:
                labels = labels[1:]                  # shared time axis: labelled on the bottom panel
            for lab in labels:
                assert lab.strip() and "[" in lab, (name, lab)
        foot = [t for t in _texts(fig) if "seed" in t]
        assert foot == ["seed 0  |  preset: section5  |  status: failed (F_saturation at t = 0.38 s)"], name
    fig = figs["fig4_kappa"]
    assert r"$\kappa_1$" in [t.get_text() for t in fig.axes[0].get_legend().get_texts()]
    assert r"\tilde{p}" in figs["fig3_tracking_error"].axes[0].get_title()
    assert r"\hat{\theta}" in figs["fig7_theta_hat"].axes[0].get_ylabel()
    assert r"\Gamma" in figs["fig8_inputs"].axes[1].get_ylabel()


def test_failure_time_marked_on_every_time_axis(failed, failed_figs):
    tf = failed.t[-1]
    for name, fig in failed_figs.items():
        if name == "fig2_path3d":
            continue
        for ax in _axes(fig):
            marks = [ln for ln in ax.get_lines() if np.allclose(ln.get_xdata(), tf) and "failure" in ln.get_label()]
            assert len(marks) == 1, name


def test_log_panels_and_projection_bounds(ok):
    figs = make_figures(ok, only=("fig3_tracking_error", "fig6_attitude_error", "fig7_theta_hat"))
    for name in ("fig3_tracking_error", "fig6_attitude_error"):
        assert [a.get_yscale() for a in figs[name].axes] == ["linear", "log"]
    levels = sorted(ln.get_ydata()[0] for ln in figs["fig7_theta_hat"].axes[0].get_lines()
                    if len(set(ln.get_ydata())) == 1)
    P = Params()
    expected = sorted([1 / P.m, P.theta0 - P.proj_B, P.theta0 + P.proj_B, P.theta0 - P.proj_B - P.proj_eps,
                       P.theta0 + P.proj_B + P.proj_eps])
    assert np.allclose(levels, expected)
    assert not any("failure" in ln.get_label() for a in figs["fig3_tracking_error"].axes for ln in a.get_lines())
    assert any("preset: custom  |  status: not_converged" in t for t in _texts(figs["fig3_tracking_error"]))


def test_preset_name():
    assert preset_name(Params()) == "section5" and preset_name(Params(k1=5.0)) == "custom"

    for name in Params.presets():
        assert preset_name(Params.preset(name)) == name


def _png_size(path):
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    return struct.unpack(">II", data[16:24])


def test_formats_and_resolution(ok, tmp_path):
    one = ("fig4_kappa",)
    p100 = write_figures(ok, tmp_path / "a", dpi=100, only=one)
    p200 = write_figures(ok, tmp_path / "b", dpi=200, only=one)
    assert [p.name for p in p100] == ["fig4_kappa.png"]
    w100, w200 = _png_size(p100[0])[0], _png_size(p200[0])[0]
    assert w100 == 700 and abs(w200 - 2 * w100) <= 2          # 7 in wide
    pdf = write_figures(ok, tmp_path / "c", fmt="pdf", only=one)
    svg = write_figures(ok, tmp_path / "d", fmt="svg", only=one)
    assert pdf[0].suffix == ".pdf" and pdf[0].read_bytes()[:5] == b"%PDF-"
    assert svg[0].suffix == ".svg" and b"<svg" in svg[0].read_bytes()[:2000]
    with pytest.raises(ParameterError, match="format"):
        write_figures(ok, tmp_path, fmt="jpg")


def test_study_histogram_has_integer_counts():
    rows = []
    rng = np.random.default_rng(1)
    for i in range(7):
        q = rng.normal(size=4)
        q /= np.linalg.norm(q)
        rows.append({"seed": str(i), "p0x": "1", "p0y": "0", "p0z": "0", "v0x": "0", "v0y": "0", "v0z": "0",
                     "q0x": str(q[0]), "q0y": str(q[1]), "q0z": str(q[2]), "q0w": str(q[3]),
                     "status": "converged" if i < 3 else "failed", "reason": "" if i < 3 else "F_saturation",
                     "t_conv": str(10.0 + i) if i < 3 else ""})
    figs = make_study_figures(rows)
    ax = figs["t_conv_histogram"].axes[0]
    figs["t_conv_histogram"].canvas.draw()
    ticks = [t for t in ax.get_yticks() if ax.get_ylim()[0] <= t <= ax.get_ylim()[1]]
    assert ticks and all(float(t).is_integer() for t in ticks)
    assert any("7 runs, seeds 0–6  |  preset: section5  |  converged 3 of 7" == t
               for t in _texts(figs["region_of_attraction"]))
