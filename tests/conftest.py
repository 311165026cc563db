import numpy as np
import pytest

from tpv_sym.layout import NREF, XC
from tpv_sym.params import Params
from tpv_sym.sim.run import simulate


def random_unit_quaternions(rng, n):
    q = rng.normal(size=(n, 4))
    return q / np.linalg.norm(q, axis=1, keepdims=True)


def equilibrium(P, kappa1=None, kappa2=None, dv=0.0):
    """(x, xc, ref), one row each: hover at p = p_d, v = v_d, Q = Q_d = identity, omega = 0 (s1 = s2 = 0,
    Omega = 0), with kappa1, kappa2 or the velocity v_x moved by dv where given (the edges of the
    compiled controller's finite-output domain)."""
    x = np.r_[1.0, -2.0, 3.0, 0.5 + dv, 0.0, 0.0, 0, 0, 0, 1.0, 0.0, 0.0, 0.0][None, :]
    ref = np.r_[1.0, -2.0, 3.0, 0.5, 0.0, 0.0, np.zeros(NREF - 6)][None, :]
    xc = P.xc0()[None, :].copy()
    if kappa1 is not None:
        xc[0, XC.index("kappa1")] = kappa1
    if kappa2 is not None:
        xc[0, XC.index("kappa2")] = kappa2
    return x, xc, ref


@pytest.fixture(scope="session")
def section5_run():
    """The default Section 5 run (seed 9, 100 s), shared by the tests that read it."""
    return simulate(Params())
