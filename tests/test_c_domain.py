"""The finite-output domain stated in generated/tpv_controller.h, tested at its edges
(the documented domain): inside (kappa sigma down to 1e-150, the two magnitude boxes, at their
corners) every output of the compiled C is finite; just outside the documented edges
(kappa sigma = 1e-163 at the exact equilibrium, a velocity of 1e155) it is not, so the
statement is not wider than the truth."""
import casadi as ca
import numpy as np
import pytest

from c_build import compile_shared
from conftest import equilibrium, random_unit_quaternions
from tpv_sym.layout import NREF
from tpv_sym.params import Params

UM, SIGMA = 9.5, 0.01


@pytest.fixture(scope="module")
def controller(tmp_path_factory):
    return ca.external("tpv_controller", str(compile_shared(tmp_path_factory.mktemp("cdom"))))


def finite(f, x, xc, ref, P):
    n = x.shape[0]
    par = np.tile(P.controller_vector(), (n, 1))
    outs = [np.array(o) for o in f.map(n)(x.T, xc.T, ref.T, par.T)]
    return np.all(np.vstack([np.isfinite(o) for o in outs]), axis=0)


@pytest.mark.parametrize("nu_eps", [0.0, 1e-3])
def test_kappa_edge_at_the_exact_equilibrium(controller, nu_eps):
    P = Params(nu_eps=nu_eps)
    for k in (1e-150 / SIGMA, 1e-100, 1.0):                         # inside
        assert finite(controller, *equilibrium(P, kappa1=k), P).all()
        assert finite(controller, *equilibrium(P, kappa2=k), P).all()
    for k in (1e-163 / SIGMA, 1e-320):                             # outside: (kappa sigma)^2 underflows
        assert not finite(controller, *equilibrium(P, kappa1=k), P).any()
        assert not finite(controller, *equilibrium(P, kappa2=k), P).any()


def test_squared_norm_overflow_edge(controller):
    P = Params()
    assert finite(controller, *equilibrium(P, dv=1e140), P).all()       # inside
    assert not finite(controller, *equilibrium(P, dv=1e155), P).any()   # outside: ||.||^2 overflows


def box(rng, n, B, U, corners):
    """Points of the box |u_i| <= U Um, every other entry at most B, kappa sigma >= 1e-150:
    at its corners (every entry at the bound) or log-uniform inside."""
    if corners:
        mag = lambda shape: B * np.sign(rng.uniform(-1, 1, shape))
        u = U * UM * np.sign(rng.uniform(-1, 1, (n, 3)))
        kap = np.where(rng.uniform(size=(n, 2)) < 0.5, 1e-150 / SIGMA, B)
    else:
        mag = lambda shape: np.sign(rng.uniform(-1, 1, shape)) * 10 ** rng.uniform(-3, np.log10(B), shape)
        u = rng.uniform(-U * UM, U * UM, (n, 3))
        kap = 10 ** rng.uniform(np.log10(1e-150 / SIGMA), np.log10(B), (n, 2))
    x = np.c_[mag((n, 6)), random_unit_quaternions(rng, n), mag((n, 3))]
    xc = np.c_[u, kap, np.abs(mag(n)), rng.uniform(-4.1, 4.1, n), np.abs(mag((n, 2)))]
    ref = mag((n, NREF))
    # b_hat (variant lambda_b) within its projection ball, as theta_bar_hat within its (6)-(8) p1
    xc = np.c_[xc, rng.uniform(-1.1, 1.1, (n, 3)) / np.sqrt(3)]
    return x, xc, ref


@pytest.mark.parametrize("B,U", [(1e140, 20), (1e40, 300)])
@pytest.mark.parametrize("corners", [True, False])
@pytest.mark.parametrize("nu_eps", [0.0, 1e-3])
def test_outputs_finite_in_both_boxes(controller, B, U, corners, nu_eps):
    rng = np.random.default_rng(21)
    x, xc, ref = box(rng, 2000, B, U, corners)
    assert finite(controller, x, xc, ref, Params(nu_eps=nu_eps)).all()


def test_the_boxes_are_not_interchangeable(controller):
    """|u_i| = 300 Um with entries near 1e100 is outside both boxes and does overflow:
    the magnitude bound depends on u, as the header says."""
    rng = np.random.default_rng(22)
    x, xc, ref = box(rng, 500, 1e100, 300, corners=True)
    assert not finite(controller, x, xc, ref, Params()).all()
