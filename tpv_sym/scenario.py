"""The Section 5 scenario's random draws: x(0) from a seed, as every backend, the batch
study and the C export (the x(0) of generated/tpv_sampled_test.c) use it."""
from __future__ import annotations

import math

import numpy as np

from .errors import ParameterError
from .layout import NX, X

__all__ = ["DEFAULT_SEED", "OMEGA0", "P0_BOX", "V0_BOX", "QUAT_TOL", "initial_state",
           "random_unit_quaternion", "check_state"]

DEFAULT_SEED = 9          # the first seed from 0 that converges; see tpv_sym/sim/README.md
OMEGA0 = (0.1, 0.2, 0.03)  # rad/s, Section 5
P0_BOX, V0_BOX = 10.0, 2.0  # p(0) in [-10, 10]^3 m, v(0) in [-2, 2]^3 m/s, Section 5
QUAT_TOL = 1e-6


def random_unit_quaternion(rng) -> np.ndarray:
    """Uniformly distributed unit quaternion (Shoemake 1992), (qx, qy, qz, qw)."""
    u1, u2, u3 = rng.random(3)
    a, b = math.sqrt(1 - u1), math.sqrt(u1)
    return np.array([a * math.sin(2 * math.pi * u2), a * math.cos(2 * math.pi * u2),
                     b * math.sin(2 * math.pi * u3), b * math.cos(2 * math.pi * u3)])


def initial_state(seed: int = DEFAULT_SEED, p0_box: float = P0_BOX, v0_box: float = V0_BOX) -> np.ndarray:
    """x(0) drawn as in Section 5 from numpy.random.default_rng(seed):
    p(0) ~ U[-10, 10]^3, v(0) ~ U[-2, 2]^3, Q(0) uniform on S^3, omega(0) = (0.1, 0.2, 0.03).
    (The boxes can be widened or narrowed for batch studies.)"""
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ParameterError("seed", f"must be a non-negative integer, got {seed!r}")
    rng = np.random.default_rng(int(seed))
    p0 = rng.uniform(-p0_box, p0_box, 3)
    v0 = rng.uniform(-v0_box, v0_box, 3)
    q0 = random_unit_quaternion(rng)
    return np.concatenate([p0, v0, q0, OMEGA0])


def check_state(x0) -> np.ndarray:
    """Validate a plant state x (13) and return it as a float array."""
    try:
        x0 = np.asarray(x0, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        raise ParameterError("x0", f"must be a sequence of {NX} numbers") from None
    if x0.size != NX:
        raise ParameterError("x0", f"must have {NX} entries [p(3), v(3), q(4), omega(3)], got {x0.size}")
    if not np.all(np.isfinite(x0)):
        bad = [i for i in range(NX) if not np.isfinite(x0[i])]
        raise ParameterError("x0", f"entries {bad} are not finite")
    nq = np.linalg.norm(x0[X.slice("q")])
    if nq == 0:
        raise ParameterError("x0", "the quaternion (entries 6-9) is zero")
    if abs(nq - 1) > QUAT_TOL:
        raise ParameterError("x0", f"the quaternion (entries 6-9) must be unit, ||q|| = {nq:.9g}")
    return x0
