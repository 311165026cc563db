"""Software in the loop: the generated controller at 1 kHz (ZOH, exact law nu_eps = 0) on the
generated plant (RK4) tracks the Section 5 path like the CVODES run.

Tolerances, from measurements (tpv_sym/codegen/README.md, "Software in the loop"): sampling at Ts = 1 ms with a
zero-order hold and an Euler update of xc is a first-order perturbation (with nu_eps matched,
the SIL-CVODES distance shrinks 4x from 1 kHz to 4 kHz: 2.4 mm -> 0.6 mm); the exact sign
term against CVODES's nu_eps = 1e-3 adds ~3 mm while the torque chatters (15-25 s).
Measured: max 5.3 mm over the run, 1.9e-5 m after 25 s.  The bounds below are 4x and 5x that.
"""
import subprocess

import numpy as np

from tpv_sym.files import read_trajectory
from tpv_sym.layout import CSV_COLUMNS
from tpv_sym.sim.run import convergence_time

from c_build import GEN, ROOT, SOURCES, STRICT


def test_sil_tracks_like_cvodes(tmp_path, section5_run):
    exe = tmp_path / "sil"
    src = ROOT / "examples" / "embed_c" / "sil.c"
    subprocess.run(["gcc", *STRICT, "-O2", f"-I{GEN}", "-o", str(exe), str(src),
                    *[str(GEN / s) for s in SOURCES], "-lm"], check=True, capture_output=True, text=True)
    csv = tmp_path / "sil.csv"
    p = subprocess.run([str(exe), "--out", str(csv)], capture_output=True, text=True, timeout=120)
    assert p.returncode == 0, p.stdout + p.stderr
    assert "status: converged" in p.stdout and "nu_eps = 0" in p.stdout and "1000 Hz" in p.stdout
    header = csv.read_text().splitlines()[0]
    assert header.split(",") == list(CSV_COLUMNS)
    sil = read_trajectory(csv)
    r = section5_run
    assert np.array_equal(sil["t"], r.t)
    p_sil = np.c_[sil["px"], sil["py"], sil["pz"]]
    dist = np.linalg.norm(p_sil - r.x[:, 0:3], axis=1)
    assert dist.max() < 0.02
    assert dist[r.t >= 25].max() < 1e-4
    err = np.linalg.norm(p_sil - np.c_[sil["pdx"], sil["pdy"], sil["pdz"]], axis=1)
    t_conv = convergence_time(sil["t"], err)
    assert t_conv is not None and abs(t_conv - r.t_conv) <= 0.1
    assert f"from t = {t_conv:.2f} s on" in p.stdout
    assert sil["kappa1"].min() > 0 and sil["kappa2"].min() > 0
