"""The single-precision C build (``tpv-sym codegen --real float``).

CasADi's code generator types every variable ``casadi_real`` but writes double
literals (``2.``, ``5.0000000000000000e-01``) and the double math functions
(``tanh``, ``cosh``, ``pow``, ``sqrt``, ``fabs``, ``fmax``) whatever
``casadi_real`` is, so ``-Dcasadi_real=float`` on the double sources still
computes in double and, on an FPU without double support (Cortex-M4F), calls
the software routines ``__aeabi_d*``.  ``to_float`` rewrites one generated
source deterministically: ``f``-suffixed literals and the ``f`` math functions
(C99 <math.h>), so that no expression is promoted to double
(``-Wdouble-promotion -Werror`` clean), and a compile-time check that refuses
the file under any other ``casadi_real``.

The float build has its own finite-output domain (FLOAT_DOMAIN, measured in
tests/test_float_c.py) and needs nu_eps > 0 (nu_eps_note): with the paper's
discontinuous sign term (45) a rounding-level change of Omega flips nu's sign.
"""
from __future__ import annotations

import re

__all__ = ["REALS", "MATH_FUNCTIONS", "to_float", "float_literal", "real_guard", "FLOAT_DOMAIN",
           "FLOAT_NU_EPS_NOTE"]

REALS = ("double", "float")

# C99 <math.h> functions CasADi's generator may emit, each with a float twin name+"f".
MATH_FUNCTIONS = ("acos", "acosh", "asin", "asinh", "atan", "atan2", "atanh", "cbrt", "ceil", "copysign",
                  "cos", "cosh", "erf", "exp", "expm1", "fabs", "floor", "fmax", "fmin", "fmod", "hypot",
                  "log", "log10", "log1p", "pow", "remainder", "round", "sin", "sinh", "sqrt", "tan", "tanh",
                  "trunc")
_MATH = re.compile(r"(?<![\w.])(" + "|".join(MATH_FUNCTIONS) + r")\(")
# A decimal floating literal (CasADi writes "2." or "5.0000000000000000e-01"), not part of a
# name (a01), a version string ("3.8.2") or an already suffixed literal.
_LITERAL = re.compile(r"(?<![\w.])(\d+\.\d*(?:[eE][+-]?\d+)?|\d+[eE][+-]?\d+)(?![\w.])")
_COMMENT_LINE = re.compile(r"^\s*(/\*|\*)")


def float_literal(value: float) -> str:
    """A C float literal for ``value``: the shortest decimal of the double, then ``f`` (the
    compiler rounds the decimal to the nearest float)."""
    text = repr(float(value))
    if not re.fullmatch(r"-?\d+(\.\d*)?(e[+-]?\d+)?", text):
        raise ValueError(f"no finite C literal for {value!r}")
    return text + "f"


def real_guard(stem: str) -> str:
    """C99 compile-time refusal of a float source built with another casadi_real (a typedef of a
    negative-size array; C99 has no _Static_assert)."""
    return ("/* Single-precision build: compiling it with another casadi_real is an error. */\n"
            f"typedef char {stem}_casadi_real_is_float[(sizeof(casadi_real) == sizeof(float)) ? 1 : -1];\n")


def to_float(src: str) -> str:
    """One CasADi-generated C source (generated with casadi_real float) in single precision:
    literals suffixed ``f`` and math calls replaced by their float twins, outside comments."""
    out = []
    for line in src.splitlines(keepends=True):
        if _COMMENT_LINE.match(line) or line.lstrip().startswith("#"):
            out.append(line)
            continue
        code, sep, comment = line.partition("/*")
        code = _MATH.sub(lambda m: m.group(1) + "f(", code)
        code = _LITERAL.sub(lambda m: m.group(1) + "f", code)
        out.append(code + sep + comment)
    return "".join(out)


FLOAT_DOMAIN = """\
 * Domain in which every output is finite, single precision (tested at its edges in
 * tests/test_float_c.py): a unit quaternion; kappa1 sigma1 >= 1e-18 and
 * kappa2 sigma2 >= 1e-18 (below ~1e-23 (kappa sigma)^2 underflows to 0 and
 * Phi1 (16), Phi2 (30) are 0/0 at s = 0); theta0 + theta_bar_hat > 0; the
 * parameter conditions of tpv_sym.Params.validate (Um < g, positive gains,
 * nu_eps >= 0); and |u_i| <= 20 Um with every other entry of x, xc and ref at
 * most 1e10 in magnitude (squared norms overflow float's 3.4e38 once an error
 * reaches ~1e19; |u_i| = 40 Um already overflows cosh(u/Um)^2 w of (10) at
 * entries of 1e3).  Outside it outputs may be inf or NaN (tpv_sampled_step then
 * returns TPV_HEALTH_NON_FINITE with the hold command).
 *
 * Precision: pass positions and velocities relative to the reference, x.p - p_d
 * and x.v - v_d with ref's p_d = v_d = 0.  The law depends on them only through
 * p_tilde and v_tilde (9) (the double build gives bit-identical outputs either
 * way), but a float position of metres carries ~1e-6 m of rounding, and near
 * convergence the torque's sensitivity to p_tilde through omega_d (66) and the
 * boundary layers of Phi1 (16) is ~1e5 N m per m: absolute positions along
 * Section 5 give torques up to 0.4 N m from the double build's, relative ones
 * 1.6e-3 N m (tpv_sym/codegen/README.md).
 *
"""

FLOAT_NU_EPS_NOTE = """\
 * nu_eps: the sign term (45) with nu_eps = 0 (the paper's law) is discontinuous at
 * Omega = 0, where a rounding-level change of Omega flips nu by 2 vartheta2_hat;
 * tpv_par_default keeps tpv_sym.Params' nu_eps = 1e-3 (torque error against double
 * along Section 5, relative inputs: 1.6e-3 N m, 4.1e-3 N m with nu_eps = 0;
 * tpv_sym/codegen/README.md).  Use nu_eps > 0 with this build.
"""
