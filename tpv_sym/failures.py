"""The one table of the ways a run or a controller step can fail: name, code, message.

Every backend's result (``SimulationResult.reason_code``), ``Controller.health``, the
compiled drivers' return codes and the ``#define``s of their C (``c_defines()``) come from
FAILURES.  Codes 0-5 are also the health codes of one sampled step of the law
(HEALTH_CODES, ``TPV_HEALTH_*`` in generated/tpv_sampled.h); ``Controller.health`` numbers
them the same and adds its own check of the input, bad_quaternion (health 6: CONTROLLER_HEALTH,
by each entry's ``health``), and the generated C's check of its par vector, bad_par (health 7:
tpv_par_check; a Controller validates its Params first and never reports it).

Old spelling: results called a non-finite state ``"nan"``; it is ``"non_finite"`` now,
as in ``Controller.health``.  For one release a reason code still compares equal to its
old spelling (``result.reason_code == "nan"`` holds for a non-finite run), and
``failure("nan")`` finds the new entry (ALIASES).
"""
from __future__ import annotations

from dataclasses import dataclass

__all__ = ["Failure", "FAILURES", "HEALTH_CODES", "CONTROLLER_HEALTH", "QUAT_TOL", "ALIASES", "ReasonCode", "failure", "by_code", "reason_code",
           "c_defines"]


@dataclass(frozen=True)
class Failure:
    name: str        # the reason_code of a result, the reason of Controller.health
    code: int        # the return code of the C step and drivers (unique; bad_quaternion: none returns it)
    message: str     # what happened, with the paper's equation
    health: int | None = None    # its code in Controller.health, if a controller step can report it


QUAT_TOL = 1e-3      # | ||q|| - 1 | beyond which a Controller step is unhealthy (bad_quaternion)


FAILURES = (
    Failure("ok", 0, "healthy", health=0),
    Failure("kappa1_zero", 1, "kappa1 reached 0 (Phi1 (16) becomes singular as kappa1 -> 0, Sec. 4)", health=1),
    Failure("kappa2_zero", 2, "kappa2 reached 0 (Phi2 (30) becomes singular as kappa2 -> 0, Sec. 4)", health=2),
    Failure("theta_hat_zero", 3, "theta_hat reached 0 (T = ||F - g zhat||/theta_hat (63) is singular)", health=3),
    Failure("F_saturation", 4, "F reached its saturation bound (9) with F' = w pushing outward, so u of (10) "
                               "escapes to infinity", health=4),
    Failure("non_finite", 5, "non-finite value (NaN or inf) in the state or in the law's inputs or outputs",
            health=5),
    Failure("step_size", 6, "CVODES step size collapsed"),
    Failure("too_much_work", 7, "CVODES took its step limit without reaching the next output time"),
    Failure("cvodes", 8, "CVODES failed"),
    Failure("not_converged", 9, "||p_tilde|| does not stay below 5 cm by the end of the run"),
    Failure("setup_failed", 90, "the compiled driver could not set up (memory, SUNDIALS)"),
    Failure("interrupted", 91, "stopped by a signal (SIGINT, SIGTERM, SIGHUP or SIGXCPU)"),
    Failure("bad_quaternion", 10, f"the quaternion of x is not unit (| ||q|| - 1 | > {QUAT_TOL:g}, or zero), which "
                                  "the law's R(Q) would silently scale", health=6),
    Failure("bad_par", 11, "a controller parameter (par) outside the domain Params.validate admits (not finite, "
                           "out of its range, a switch other than 0 or 1, Um >= g or theta0 <= proj_B + proj_eps): "
                           "no command can be trusted, the generated step computes none", health=7),
)
HEALTH_CODES = tuple(f.name for f in FAILURES if f.code <= 5)
CONTROLLER_HEALTH = tuple(f.name for f in sorted((f for f in FAILURES if f.health is not None),
                                                 key=lambda f: f.health))
# old spelling -> name, accepted for one release
ALIASES = {"nan": "non_finite"}

_BY_NAME = {f.name: f for f in FAILURES}
_BY_CODE = {f.code: f for f in FAILURES}
assert len(_BY_NAME) == len(_BY_CODE) == len(FAILURES), "failure names and codes must be unique"
assert HEALTH_CODES == tuple(_BY_CODE[c].name for c in range(6))
assert [_BY_NAME[n].health for n in CONTROLLER_HEALTH] == list(range(len(CONTROLLER_HEALTH))), "health codes 0, 1, ..."
assert CONTROLLER_HEALTH[:len(HEALTH_CODES)] == HEALTH_CODES, "a controller step numbers the law's codes as the law"


def failure(name: str) -> Failure:
    """The entry of a name (or of its old spelling)."""
    return _BY_NAME[ALIASES.get(name, name)]


def by_code(code: int) -> Failure:
    """The entry of a driver's or a step's return code."""
    return _BY_CODE[int(code)]


class ReasonCode(str):
    """A failure name that also compares equal to its old spelling (ALIASES), for one release."""

    __slots__ = ()

    def __eq__(self, other):
        return str.__eq__(self, other) or (isinstance(other, str) and ALIASES.get(str(other)) == str(self))

    def __ne__(self, other):
        return not self.__eq__(other)

    __hash__ = str.__hash__

    def __reduce__(self):               # pickles (batch workers) as a plain name
        return (ReasonCode, (str(self),))


def reason_code(name: str) -> str:
    """``name`` as a result's reason_code ('' stays '')."""
    return ReasonCode(failure(name).name) if name else ""


def c_defines(prefix: str = "TPV_FAIL_") -> str:
    """The table as C ``#define``s (the compiled drivers include them)."""
    lines = ["/* tpv_sym/failures.py: the failure table (name, code) */"]
    lines += [f"#define {prefix}{f.name.upper()} {f.code}" for f in FAILURES]
    return "\n".join(lines) + "\n"
