import numpy as np
import pytest

from tpv_sym.params import Params
from tpv_sym.sim.run import simulate


def random_unit_quaternions(rng, n):
    q = rng.normal(size=(n, 4))
    return q / np.linalg.norm(q, axis=1, keepdims=True)


@pytest.fixture(scope="session")
def section5_run():
    """The default Section 5 run (seed 9, 100 s), shared by the tests that read it."""
    return simulate(Params())
