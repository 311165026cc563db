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


# `python -c SIGNAL_DURING_NATIVE_RUN SIGNAME OUT`: `tpv-sym simulate --t-final 2 --out OUT` whose native
# driver call is followed by the signal SIGNAME sent to itself (as its C call returns, which is when
# Python runs the handler)
SIGNAL_DURING_NATIVE_RUN = """
import os, signal, sys
from tpv_sym.sim import native
from tpv_sym.sim.run import dist_mod, ref_mod
sim, _ = native.simulator(ref_mod.helix(), dist_mod.section5())
real = sim.fn
def hooked(*a):
    rc = real(*a)
    os.kill(os.getpid(), getattr(signal, sys.argv[1]))
    return rc
sim.fn = hooked
from tpv_sym.cli import main
sys.exit(main(["simulate", "--quiet", "--t-final", "2", "--out", sys.argv[2]]))
"""


@pytest.fixture(scope="session")
def section5_run():
    """The default Section 5 run (seed 9, 100 s), shared by the tests that read it."""
    return simulate(Params())
