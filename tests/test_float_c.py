"""The single-precision C build generated/float/ (tpv-sym codegen --real float): fresh,
float throughout (no double literal, math function or promotion), refused under another
casadi_real, no dead work arrays, its documented finite-output domain at its edges, and
close to the double build along a Section 5 run within the tolerances its header states."""
import re
import subprocess

import numpy as np
import pytest

from c_build import GEN, SOURCES, STRICT
from conftest import equilibrium, random_unit_quaternions
from float_build import (FLOAT_FLAGS, GEN_FLOAT, SampledStep, compile_double_shared, compile_float_shared,
                         gcc_available, relative_inputs)
from tpv_sym.codegen import generate
from tpv_sym.codegen.precision import MATH_FUNCTIONS, to_float
from tpv_sym.layout import NREF
from tpv_sym.params import Params

pytestmark = pytest.mark.skipif(not gcc_available(), reason="gcc not installed")
HEADERS = [s.replace(".c", ".h") for s in SOURCES] + ["tpv_params.h"]
TS = 0.002


def code_lines(text):
    """The C code of a source, comments and preprocessor lines left out."""
    text = re.sub(r"/\*.*?\*/", "", text, flags=re.S)
    return [ln for ln in text.splitlines() if not ln.lstrip().startswith("#")]


def test_float_build_is_fresh_and_double_default_untouched(tmp_path):
    generate(tmp_path / "f", real="float")
    for name in sorted(p.name for p in (tmp_path / "f").iterdir()):
        assert (GEN_FLOAT / name).read_text() == (tmp_path / "f" / name).read_text(), \
            f"generated/float/{name} is stale; run: tpv-sym codegen --out generated"
    generate(tmp_path / "d", real="double")
    for name in SOURCES + HEADERS:
        assert (tmp_path / "d" / name).read_bytes() == (GEN / name).read_bytes()


def test_to_float_rewrites_literals_and_math_only_in_code():
    src = "/* 2. tanh(x) 3.8.2 */\n  a1=tanh(2.*a0);\n  a2=casadi_fabs(5.0000000000000000e-01);\n  v=\"3.8.2\";\n"
    assert to_float(src) == ("/* 2. tanh(x) 3.8.2 */\n  a1=tanhf(2.f*a0);\n"
                             "  a2=casadi_fabs(5.0000000000000000e-01f);\n  v=\"3.8.2\";\n")


@pytest.mark.parametrize("name", SOURCES)
def test_float_sources_have_no_double_literal_or_math(name):
    code = "\n".join(code_lines((GEN_FLOAT / name).read_text()))
    code = re.sub(r'"[^"]*"', '""', code)                     # the CasADi version string
    assert not re.findall(r"(?<![\w.])\d+\.\d*(?:[eE][+-]?\d+)?(?![\w.f])", code)
    assert not re.findall(r"(?<![\w.])(?:" + "|".join(MATH_FUNCTIONS) + r")\(", code)
    assert "double" not in code


@pytest.mark.parametrize("opt", ["-O0", "-O2", "-Os"])
def test_float_compiles_warning_free_without_double_promotion(tmp_path, opt):
    for src in SOURCES:
        p = subprocess.run(["gcc", *FLOAT_FLAGS, "-Wconversion", opt, "-c", str(GEN_FLOAT / src),
                            "-o", str(tmp_path / (src + ".o"))], capture_output=True, text=True)
        assert p.returncode == 0 and p.stderr == "", p.stderr
    main = tmp_path / "main.c"                             # every header in one unit, with tpv_params.h's arrays
    main.write_text("".join(f'#include "{h}"\n' for h in HEADERS) + """
int main(void) {
  float xc[TPV_NXC], thrust, torque[3];
  int i;
  for (i = 0; i < TPV_NXC; ++i) xc[i] = tpv_xc0_default[i];
  return tpv_sampled_step(tpv_x0_default, xc, tpv_x0_default, tpv_par_default, 0.002f, &thrust, torque, 0);
}
""")
    p = subprocess.run(["gcc", *FLOAT_FLAGS, opt, "-I", str(GEN_FLOAT), str(main), str(GEN_FLOAT / "tpv_sampled.c"),
                        "-o", str(tmp_path / "main"), "-lm"], capture_output=True, text=True)
    assert p.returncode == 0 and p.stderr == "", p.stderr
    p = subprocess.run(["make", "-C", str(GEN_FLOAT), f"CFLAGS={' '.join(FLOAT_FLAGS)} {opt}", "clean", "all"],
                       capture_output=True, text=True)
    assert p.returncode == 0 and "warning" not in p.stderr, p.stderr
    subprocess.run(["make", "-C", str(GEN_FLOAT), "clean"], check=True, capture_output=True)


@pytest.mark.parametrize("name", SOURCES)
def test_float_sources_refuse_another_casadi_real(tmp_path, name):
    p = subprocess.run(["gcc", *STRICT, "-Dcasadi_real=double", "-c", str(GEN_FLOAT / name), "-o",
                        str(tmp_path / "x.o")], capture_output=True, text=True)
    assert p.returncode != 0 and "casadi_real_is_float" in p.stderr


def test_float_wrapper_is_typed_by_the_build_and_has_no_dead_work_arrays():
    src, hdr = (GEN_FLOAT / "tpv_sampled.c").read_text(), (GEN_FLOAT / "tpv_sampled.h").read_text()
    assert "#define tpv_sampled_SZ_W 0" in hdr and "#define tpv_sampled_SZ_IW 0" in hdr
    wrapper = src[src.index("int tpv_sampled_step("):]
    assert "double" not in wrapper and not re.search(r"\b(w|iw)\[", wrapper)
    assert "tpv_sampled(arg, res, 0, 0, 0);" in wrapper
    assert "int tpv_sampled_step(const casadi_real *x," in hdr


@pytest.fixture(scope="module")
def builds(tmp_path_factory):
    d = tmp_path_factory.mktemp("float")
    return SampledStep(compile_float_shared(d), np.float32), SampledStep(compile_double_shared(d), np.float64)


@pytest.fixture(scope="module")
def section5_run():
    from tpv_sym import simulate
    return simulate(Params(), sample_rate=500, t_final=30.0, dt=0.05)


def test_float_matches_double_along_section5(builds, section5_run):
    """Tolerances stated in tpv_sampled.h (relative inputs, default nu_eps): thrust relative 2e-6
    (measured 2.2e-7 over 100 s), torque 1e-2 N m (measured 1.6e-3), xc_next 1e-5 relative to
    max(|xc|, 1)."""
    flt, dbl = builds
    r, par = section5_run, Params().controller_vector()
    x_rel, ref_rel = relative_inputs(r.x, r.ref)
    dT = dG = dxc = 0.0
    for k in range(r.t.size):
        hd, Td, Gd, xcd, _ = dbl(r.x[k], r.xc[k], r.ref[k], par, TS)
        hf, Tf, Gf, xcf, _ = flt(x_rel[k], r.xc[k], ref_rel[k], par, TS)
        assert hd == hf == 0
        dT = max(dT, abs(Tf - Td) / abs(Td))
        dG = max(dG, np.abs(Gf - Gd).max())
        dxc = max(dxc, (np.abs(xcf - xcd) / np.maximum(np.abs(xcd), 1.0)).max())
    print(f"float vs double: thrust rel {dT:.3g}, torque {dG:.3g} N m, xc_next {dxc:.3g}")
    assert dT <= 2e-6 and dG <= 1e-2 and dxc <= 1e-5, (dT, dG, dxc)
    assert dG > 0                                           # the float build did compute in float


def test_relative_inputs_are_exact_in_double(builds, section5_run):
    _, dbl = builds
    r, par = section5_run, Params().controller_vector()
    x_rel, ref_rel = relative_inputs(r.x, r.ref)
    for k in range(0, r.t.size, 7):
        a, b = dbl(r.x[k], r.xc[k], r.ref[k], par, TS), dbl(x_rel[k], r.xc[k], ref_rel[k], par, TS)
        assert a[0] == b[0] and a[1] == b[1] and np.array_equal(a[2], b[2]) and np.array_equal(a[3], b[3])


# ---- the finite-output domain of the float header, at its edges -----------------------------------
UM, SIGMA, KAPPA_SIGMA_MIN, B_MAX = 9.5, 0.01, 1e-18, 1e10


def finite(step, x, xc, ref, P):
    par = P.controller_vector()
    out = []
    for i in range(x.shape[0]):
        h, _, _, _, tel = step(x[i], xc[i], ref[i], par, TS)
        out.append(h != 5 and np.isfinite(tel).all())
    return np.array(out)


@pytest.mark.parametrize("nu_eps", [0.0, 1e-3])
def test_float_kappa_edge(builds, nu_eps):
    flt, _ = builds
    P = Params(nu_eps=nu_eps)
    for k in (KAPPA_SIGMA_MIN / SIGMA, 1e-5, 1.0):
        assert finite(flt, *equilibrium(P, kappa1=k), P).all() and finite(flt, *equilibrium(P, kappa2=k), P).all()
    for k in (1e-24 / SIGMA, 1e-40):                        # (kappa sigma)^2 underflows in float
        assert not finite(flt, *equilibrium(P, kappa1=k), P).any()
        assert not finite(flt, *equilibrium(P, kappa2=k), P).any()


def test_float_squared_norm_overflow_edge(builds):
    flt, _ = builds
    assert finite(flt, *equilibrium(Params(), dv=B_MAX), Params()).all()
    assert not finite(flt, *equilibrium(Params(), dv=1e19), Params()).any()


def box(rng, n, B, U, corners):
    if corners:
        mag = lambda shape: B * np.sign(rng.uniform(-1, 1, shape))
        u = U * UM * np.sign(rng.uniform(-1, 1, (n, 3)))
        kap = np.where(rng.uniform(size=(n, 2)) < 0.5, KAPPA_SIGMA_MIN / SIGMA, B)
    else:
        mag = lambda shape: np.sign(rng.uniform(-1, 1, shape)) * 10 ** rng.uniform(-3, np.log10(B), shape)
        u = rng.uniform(-U * UM, U * UM, (n, 3))
        kap = 10 ** rng.uniform(np.log10(KAPPA_SIGMA_MIN / SIGMA), np.log10(B), (n, 2))
    x = np.c_[mag((n, 6)), random_unit_quaternions(rng, n), mag((n, 3))]
    xc = np.c_[u, kap, np.abs(mag(n)), rng.uniform(-4.1, 4.1, n), np.abs(mag((n, 2)))]
    ref = mag((n, NREF))
    # b_hat (variant lambda_b) within its projection ball, as theta_bar_hat within its (6)-(8) p1
    xc = np.c_[xc, rng.uniform(-1.1, 1.1, (n, 3)) / np.sqrt(3)]
    return x, xc, ref


@pytest.mark.parametrize("corners", [True, False])
@pytest.mark.parametrize("nu_eps", [0.0, 1e-3])
def test_float_outputs_finite_in_the_box(builds, corners, nu_eps):
    rng = np.random.default_rng(21)
    assert finite(builds[0], *box(rng, 400, B_MAX, 20, corners), Params(nu_eps=nu_eps)).all()


def test_float_u_bound_matters(builds):
    rng = np.random.default_rng(22)
    assert not finite(builds[0], *box(rng, 400, 1e3, 40, corners=True), Params()).all()


def test_cli_real_float_with_a_preset_compiles(tmp_path):
    import os
    import sys
    env = dict(os.environ, PYTHONPATH=str(GEN.parent))
    out = tmp_path / "robust_float"
    p = subprocess.run([sys.executable, "-m", "tpv_sym", "codegen", "--real", "float", "--preset", "robust",
                        "--out", str(out)], capture_output=True, text=True, env=env)
    assert p.returncode == 0, p.stderr
    assert "static const float tpv_par_default" in (out / "tpv_params.h").read_text()
    p = subprocess.run(["make", "-C", str(out)], capture_output=True, text=True)
    assert p.returncode == 0 and "warning" not in p.stderr, p.stderr
    p = subprocess.run([sys.executable, "-m", "tpv_sym", "codegen", "--real", "half", "--out", str(tmp_path / "x")],
                       capture_output=True, text=True, env=env)
    assert p.returncode == 2 and "--real" in p.stderr and len(p.stderr.strip().splitlines()) == 1
    assert not (tmp_path / "x").exists()


def test_generate_refuses_another_real_before_writing(tmp_path):
    from tpv_sym.errors import ParameterError
    with pytest.raises(ParameterError, match="real"):
        generate(tmp_path / "y", real="long double")
    assert not (tmp_path / "y").exists()
