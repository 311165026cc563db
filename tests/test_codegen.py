"""C export: byte-for-byte reproducible, warning-free, embeddable, equal to Python."""
import ctypes
import filecmp
import re
import subprocess

import casadi as ca
import numpy as np
import pytest

from tpv_sym.model import disturbances, reference
from tpv_sym.model.closed_loop import controller_function, plant_function, signals_function
from tpv_sym.codegen.export import REGENERATE, generate
from tpv_sym.layout import CONTROLLER_PARAMS, NPAR, NREF
from tpv_sym.params import Params

from c_build import GEN, SOURCES, STRICT, compile_shared
from conftest import random_unit_quaternions

N_POINTS = 1500


def test_generated_is_fresh(tmp_path):
    generate(tmp_path)
    committed = sorted(p.name for p in GEN.iterdir() if p.is_file() and not p.name.endswith((".o", ".a", ".so")))
    fresh = sorted(p.name for p in tmp_path.iterdir())
    assert committed == fresh, f"generated/ has other files than a fresh generation; run: {REGENERATE}"
    _, mismatch, errors = filecmp.cmpfiles(GEN, tmp_path, fresh, shallow=False)
    assert not mismatch and not errors, f"generated/ is stale ({mismatch}); regenerate with: {REGENERATE}"


@pytest.mark.parametrize("opt", ["-O0", "-O2"])
def test_compiles_warning_free(tmp_path, opt):
    for src in SOURCES:
        p = subprocess.run(["gcc", *STRICT, opt, "-c", str(GEN / src), "-o", str(tmp_path / (src + ".o"))],
                           capture_output=True, text=True)
        assert p.returncode == 0 and p.stderr == "", p.stderr
    p = subprocess.run(["make", "-C", str(GEN), f"CFLAGS={' '.join(STRICT)} {opt}", "clean", "all"],
                       capture_output=True, text=True)
    assert p.returncode == 0 and "warning" not in p.stderr, p.stderr
    assert (GEN / "libtpv.a").is_file()
    subprocess.run(["make", "-C", str(GEN), "clean"], check=True, capture_output=True)


def test_embeddable_no_heap_io_or_mutable_globals():
    for src in SOURCES:
        text = (GEN / src).read_text()
        assert not re.search(r"\b(malloc|calloc|realloc|free|printf|fprintf|fopen|stdio\.h|stdlib\.h)\b", text)
        for line in text.splitlines():       # file-scope data is const; functions are the only other statics
            if line.startswith("static ") and "(" not in line:
                assert line.startswith("static const "), line


def test_params_header_matches_layout():
    text = (GEN / "tpv_params.h").read_text()
    for i, name in enumerate(CONTROLLER_PARAMS):
        assert f"#define TPV_PAR_{name.upper()} {i}\n" in text
    assert f"#define TPV_N_PAR {NPAR}\n" in text
    block = text.split("tpv_par_default[TPV_N_PAR] = {")[1].split("};")[0]
    vals = [float(line.split(",")[0]) for line in block.strip().splitlines()]
    assert np.array_equal(vals, Params().controller_vector())


@pytest.fixture(scope="module")
def lib(tmp_path_factory):
    return compile_shared(tmp_path_factory.mktemp("c"))


def random_inputs(rng, n, large=False):
    s = 20.0 if large else 1.0
    x = np.c_[rng.uniform(-20, 20, (n, 3)) * s, rng.uniform(-5, 5, (n, 3)) * s,
              random_unit_quaternions(rng, n), rng.uniform(-3, 3, (n, 3)) * s]
    Um = 9.5
    xc = np.c_[rng.uniform(-3 * Um, 3 * Um, (n, 3)) * (10 if large else 1),
               10 ** rng.uniform(-4 if large else -2, 0.5, (n, 2)),
               rng.uniform(0, 1000 if large else 50, n), rng.uniform(-4.1, 4.1, n),
               rng.uniform(0, 100 if large else 5, (n, 2))]
    ref = rng.uniform(-5, 5, (n, NREF)) * s
    xc = np.c_[xc, rng.uniform(-2, 2, (n, 3)) * s]        # b_hat (variant lambda_b), drawn last
    return x, xc, ref


def compare(f_c, f_py, args, n):
    out_c = f_c.map(n)(*[a.T for a in args])
    out_py = f_py.map(n)(*[a.T for a in args])
    out_c = out_c if isinstance(out_c, (list, tuple)) else [out_c]
    out_py = out_py if isinstance(out_py, (list, tuple)) else [out_py]
    for name, c, p in zip(f_py.name_out(), out_c, out_py):
        c, p = np.array(c), np.array(p)
        assert np.all(np.isfinite(c)), name
        rel = np.abs(c - p) / np.maximum(np.abs(p), 1.0)
        assert rel.max() <= 1e-12, (name, rel.max())


@pytest.mark.parametrize("nu_eps,variant,yaw", [(0.0, 0, 0), (1e-3, 0, 0), (0.0, 1, 0), (1e-3, 0, 1)])
def test_controller_equals_python(lib, nu_eps, variant, yaw):
    rng = np.random.default_rng(10)
    x, xc, ref = random_inputs(rng, N_POINTS)
    par = np.tile(Params(nu_eps=nu_eps, shortest_rotation=variant, yaw_tracking=yaw).controller_vector(),
                  (N_POINTS, 1))
    compare(ca.external("tpv_controller", str(lib)), controller_function(), [x, xc, ref, par], N_POINTS)
    sig = signals_function()
    keep = ca.Function("s", sig.sx_in(), [ca.densify(dict(zip(sig.name_out(), sig.call(sig.sx_in())))[k])
                                          for k in ("F", "Q_d", "omega_d")], sig.name_in(), ["F", "Q_d", "omega_d"])
    compare(ca.external("tpv_controller_signals", str(lib)), keep, [x, xc, ref, par], N_POINTS)


def test_plant_reference_disturbance_equal_python(lib):
    rng = np.random.default_rng(11)
    n = N_POINTS
    x = np.c_[rng.normal(size=(n, 6)) * 5, random_unit_quaternions(rng, n), rng.normal(size=(n, 3))]
    args = [x, rng.uniform(0, 3, (n, 1)), rng.normal(size=(n, 3)), rng.normal(size=(n, 6)) * 0.2,
            np.c_[rng.uniform(0.05, 2, n), rng.uniform(0.05, 1, (n, 3)), np.full(n, 9.8)]]
    compare(ca.external("tpv_plant", str(lib)), plant_function(), args, n)
    t = rng.uniform(0, 200, (n, 1))
    compare(ca.external("tpv_helix", str(lib)), reference.helix().function, [t], n)
    compare(ca.external("tpv_section5_disturbance", str(lib)), disturbances.section5().function, [t], n)


# ---- calling the library as an embedded caller does: ctypes, caller-owned arrays --------------
def c_controller(lib_path, x, xc, ref, par):
    L = ctypes.CDLL(str(lib_path))
    dbl = ctypes.c_double
    bufs_in = [(dbl * len(v))(*v) for v in (x, xc, ref, par)]
    T, G, xcd = (dbl * 1)(), (dbl * 3)(), (dbl * len(xc))()
    arg = (ctypes.POINTER(dbl) * 4)(*[ctypes.cast(b, ctypes.POINTER(dbl)) for b in bufs_in])
    res = (ctypes.POINTER(dbl) * 3)(*[ctypes.cast(b, ctypes.POINTER(dbl)) for b in (T, G, xcd)])
    sz = [ctypes.c_longlong() for _ in range(4)]
    assert L.tpv_controller_work(*[ctypes.byref(s) for s in sz]) == 0
    iw = (ctypes.c_longlong * max(1, sz[2].value))()
    w = (dbl * max(1, sz[3].value))()
    assert L.tpv_controller(arg, res, iw, w, 0) == 0
    return T[0], np.array(G[:]), np.array(xcd[:])


def hover_equilibrium(P, q=(0, 0, 0, 1.0)):
    """Exact equilibrium: p = p_d, v = v_d, F = f_d, Q = Q_d, omega = omega_d, so s1 = s2 = 0,
    Omega = 0.  Hover with a_d = j_d = 0 makes Q_d = identity and omega_d = 0 exactly."""
    x = np.r_[1.0, -2.0, 3.0, 0.5, 0.0, 0.0, q, 0.0, 0.0, 0.0]
    ref = np.r_[1.0, -2.0, 3.0, 0.5, 0.0, 0.0, np.zeros(NREF - 6)]
    return x, P.xc0(), ref


@pytest.mark.parametrize("nu_eps", [0.0, 1e-3])
def test_exact_equilibrium_finite_and_at_rest(lib, nu_eps):
    P = Params(nu_eps=nu_eps)
    x, xc, ref = hover_equilibrium(P)
    T, G, xcd = c_controller(lib, x, xc, ref, P.controller_vector())
    assert np.isfinite(T) and np.all(np.isfinite(G)) and np.all(np.isfinite(xcd))
    assert abs(T - 9.8 / 9.0) < 1e-15                   # ||F - g zhat|| / theta_hat with F = 0
    assert np.all(G == 0)                               # nu = 0 at Omega = 0 (45)
    assert np.all(xcd[3:] == 0) and np.all(xcd[:3] == 0)  # no adaptation at the equilibrium
    py = controller_function()(x, xc, ref, P.controller_vector())
    assert float(py[0]) == T and np.array_equal(np.array(py[1]).ravel(), G)


def test_equilibrium_on_the_helix_is_finite(lib):
    """On the moving reference Omega is zero only up to rounding; the outputs stay finite."""
    P = Params(nu_eps=0.0)
    t = 3.0
    ref = np.array(reference.helix().function(t)).ravel()
    F = ref[6:9]
    u = 9.5 * np.arctanh(F / 9.5)
    xc = P.xc0(); xc[:3] = u
    sig = signals_function()
    x = np.r_[ref[0:6], np.zeros(4), np.zeros(3)]
    e = dict(zip(sig.name_out(), sig(x, xc, ref, P.controller_vector())))
    x[6:10] = np.array(e["Q_d"]).ravel()
    x[10:13] = np.array(e["omega_d"]).ravel()
    T, G, xcd = c_controller(lib, x, xc, ref, P.controller_vector())
    e = dict(zip(sig.name_out(), sig(x, xc, ref, P.controller_vector())))
    assert np.abs(np.array(e["s1"])).max() < 1e-12 and np.abs(np.array(e["s2"])).max() < 1e-12
    assert np.abs(np.array(e["Omega"])).max() < 1e-14
    assert np.isfinite(T) and np.all(np.isfinite(G)) and np.all(np.isfinite(xcd))


def test_minus_q_same_thrust_other_torque(lib):
    """-q is the same attitude: thrust and theta_bar_hat' agree (R(-Q) = R(Q)), the torque does
    not, because the law uses q_tilde as it is (tpv_sym/model/README.md, "Conventions"); at the equilibrium -q is also at rest."""
    P = Params(nu_eps=0.0)
    rng = np.random.default_rng(5)
    x, xc, ref = random_inputs(rng, 50)
    for k in range(50):
        xm = x[k].copy(); xm[6:10] *= -1
        a = c_controller(lib, x[k], xc[k], ref[k], P.controller_vector())
        b = c_controller(lib, xm, xc[k], ref[k], P.controller_vector())
        assert a[0] == b[0]
        assert np.allclose(a[2][:7], b[2][:7], rtol=1e-13, atol=1e-15)
        assert not np.allclose(a[1], b[1])
    x0, xc0, ref0 = hover_equilibrium(P, q=(0, 0, 0, -1.0))
    T, G, xcd = c_controller(lib, x0, xc0, ref0, P.controller_vector())
    assert np.all(G == 0) and np.all(np.isfinite(xcd))


@pytest.mark.parametrize("nu_eps,yaw", [(0.0, 0), (1e-3, 0), (0.0, 1)])
def test_outputs_finite_over_domain_with_large_errors(lib, nu_eps, yaw):
    """Randomised over the documented domain (kappa > 0, theta_hat > 0, unit q, |u| < 300 Um),
    with position errors up to 400 m, velocities to 100 m/s, rates to 60 rad/s, kappa down to 1e-4
    (and the yaw extension on, psi_d and its rates up to 100)."""
    rng = np.random.default_rng(12)
    n = 4000
    x, xc, ref = random_inputs(rng, n, large=True)
    par = np.tile(Params(nu_eps=nu_eps, yaw_tracking=yaw).controller_vector(), (n, 1))
    f = ca.external("tpv_controller", str(lib)).map(n)
    for out in f(x.T, xc.T, ref.T, par.T):
        assert np.all(np.isfinite(np.array(out)))


def test_controller_with_yaw_axis_gains_equals_python(lib):
    """The yaw-axis gain extension (c1_yaw_ratio, c2_yaw_ratio; attitude.py) in the generated C."""
    rng = np.random.default_rng(12)
    x, xc, ref = random_inputs(rng, N_POINTS)
    par = np.tile(Params(yaw_tracking=1, c1_yaw_ratio=1.5, c2_yaw_ratio=2.0).controller_vector(), (N_POINTS, 1))
    compare(ca.external("tpv_controller", str(lib)), controller_function(), [x, xc, ref, par], N_POINTS)
