"""One declaration per parameter of ``Params``: its unit, the paper's equation that uses
it, the rule its value must satisfy (with the range it admits) and what it is.
``Params.validate`` checks the rules; ``tpv-sym --help`` (``help_text``), the table of
tpv_sym/params/README.md (``markdown_table``), the comments of generated/tpv_params.h and
the FMUs' parameter variables (fmu/variables.py) read the rest, and ``variants.VARIANTS``
is the declarations marked ``variant``.  The defaults live once, in the dataclass
(params/core.py).  A new parameter: a field there and a line here (tests/test_params_fields.py
fails until both exist)."""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

import numpy as np

from ..errors import ParameterError
from ..layout import CONTROLLER_PARAMS

__all__ = ["Rule", "Declaration", "DECLARATIONS", "POSITIVE_RULE", "PAR_RULES", "declaration", "help_text", "markdown_table",
           "par_domain_error"]


@dataclass(frozen=True)
class Rule:
    ok: Callable[[object], bool]
    text: str                 # the ParameterError message before ", got <value>"
    lo: float = -math.inf     # the accepted range (of each entry), as the FMUs' min/max declare it
    hi: float = math.inf
    lo_open: bool = False     # the value must be > lo
    integer: bool = False     # the value must be a whole number (a switch, proj_n)


POSITIVE_RULE = Rule(lambda v: v > 0, "must be > 0", 0.0, lo_open=True)
_ANY = Rule(lambda v: True, "any finite number")
_SMOOTHING = Rule(lambda v: v >= 0, "must be >= 0 (0 is the paper's law)", 0.0)
_ESTIMATE = Rule(lambda v: v >= 0, "estimates of positive bounds must start >= 0", 0.0)
_INTEGER = Rule(lambda v: v >= 0 and v == int(v), "must be a non-negative integer (Lemma 1, p4)", 0.0, integer=True)
_INERTIA = Rule(lambda v: min(v) > 0, "inertia entries must be > 0", 0.0, lo_open=True)
_LEAK = Rule(lambda v: v >= 0, "must be >= 0 (0 is the paper's law, > 0 the variant)", 0.0)
_DRAG = Rule(lambda v: v >= 0, "must be >= 0 (0 is the paper's law, > 0 the drag extension)", 0.0)
_FLOOR = Rule(lambda v: 0 <= v <= 1, "must be in [0, 1] (0 is the gate without a floor, 1 no gate)", 0.0, 1.0)
_RATIO = Rule(lambda v: v > 0, "must be > 0 (1 is the paper's scalar gain; the yaw-axis gain must stay "
                               "positive for (52))", 0.0, lo_open=True)


def _switch(off: str, on: str) -> Rule:
    return Rule(lambda v: v in (0, 1), f"must be 0 ({off}) or 1 ({on})", 0.0, 1.0, integer=True)


@dataclass(frozen=True)
class Declaration:
    name: str
    unit: str                 # SI; "" for a gain or rate whose unit depends on the term it scales
    equation: str             # where the paper (or tpv_sym's extension) uses it
    rule: Rule
    doc: str
    variant: bool = False     # a robustness variant of the adaptive laws (params/variants.py): 0 = the paper's law


def _d(name, unit, equation, rule, doc) -> Declaration:
    return Declaration(name, unit, equation, rule, doc)


def _v(name, unit, equation, doc) -> Declaration:
    """A robustness variant of the adaptive laws: 0 is the paper's law exactly."""
    return Declaration(name, unit, equation + ", params/variants.py", _LEAK, "tpv_sym's variant: " + doc, True)


DECLARATIONS = {d.name: d for d in (
    _d("g", "m/s^2", "(1a)", POSITIVE_RULE, "gravity"),
    _d("m", "kg", "(1a)", POSITIVE_RULE, "true mass, unknown to the controller"),
    _d("J", "kg m^2", "(1b)", _INERTIA, "true diagonal inertia, unknown to the controller"),
    _d("Um", "m/s^2", "(9)", POSITIVE_RULE, "saturation of F (\"uM\" in Sec. 5); Theorem 1 needs Um < g"),
    _d("um1", "m/s^2", "(16)", POSITIVE_RULE, "gain of Phi1; not in the paper (Assumption 2: sup||b|| < um1)"),
    _d("k1", "1/s", "(12), (15)", POSITIVE_RULE, "gain of v_tilde in f_d"),
    _d("k2", "m/s^2", "(15)", POSITIVE_RULE, "gain of the saturated s1 term of f_d"),
    _d("k3", "1/s", "(29)", POSITIVE_RULE, "gain of s2 in w = F'"),
    _d("lambda1", "", "(17)", POSITIVE_RULE, "decay rate of kappa1"),
    _d("lambda2", "", "(31)", POSITIVE_RULE, "decay rate of kappa2"),
    _d("sigma1", "", "(16)", POSITIVE_RULE, "boundary layer of Phi1"),
    _d("sigma2", "", "(30)", POSITIVE_RULE, "boundary layer of Phi2"),
    _d("lambda_theta", "", "(38)", POSITIVE_RULE, "adaptation gain of theta_bar_hat"),
    _d("lambda_mu1", "", "(37)", POSITIVE_RULE, "adaptation gain of mu1_hat"),
    _d("epsilon", "m/s^3", "(30)", POSITIVE_RULE, "um2 = mu1_hat + epsilon"),
    _d("c1", "1/s", "(43)", POSITIVE_RULE, "gain of q_tilde in Omega"),
    _d("c2", "", "(44)", POSITIVE_RULE, "gain of Omega in Gamma"),
    _d("kq", "", "(44)", POSITIVE_RULE, "gain of q_tilde in Gamma"),
    _d("lambda_vartheta1", "", "(46)", POSITIVE_RULE, "adaptation gain of vartheta1_hat"),
    _d("lambda_vartheta2", "", "(47)", POSITIVE_RULE, "adaptation gain of vartheta2_hat"),
    _d("theta0", "1/kg", "(6)-(8), (38)", POSITIVE_RULE, "centre of the projection of theta_hat = 1/m"),
    _d("proj_B", "1/kg", "(6)-(8)", POSITIVE_RULE, "radius of the projection ball (Lemma 1)"),
    _d("proj_eps", "1/kg", "(6)-(8)", POSITIVE_RULE, "transition band of the projection"),
    _d("proj_delta", "", "(8)", POSITIVE_RULE, "delta-bar of the projection"),
    _d("proj_n", "", "(8)", _INTEGER, "smoothness order of the projection"),
    _d("nu_eps", "rad/s", "(45)", _SMOOTHING, "smoothing of the sign term nu"),
    _d("shortest_rotation", "", "(44), attitude.py", _switch("the paper's law", "variant"),
       "tpv_sym's variant: turn by the shorter rotation"),
    _d("yaw_tracking", "", "(64), extraction.py", _switch("the paper's extraction", "yaw extension"),
       "tpv_sym's extension: Q_d turned by the reference's psi_d"),
    _d("c1_yaw_ratio", "", "(43), attitude.py", _RATIO, "body z entry of C1 = c1 diag(1, 1, ratio); 1 is the paper"),
    _d("c2_yaw_ratio", "", "(44), attitude.py", _RATIO, "body z entry of C2 = c2 diag(1, 1, ratio); 1 is the paper"),
    _v("kappa1_leak", "", "(17)", "leak of kappa1 toward kappa1(0): kappa1 >= kappa1_0 - sigma1/kappa1_leak for "
       "ever ((17) alone reaches 0 in a long flight)"),
    _v("kappa2_leak", "", "(31)", "leak of kappa2 toward kappa2(0): kappa2 >= kappa2_0 - sigma2/kappa2_leak for "
       "ever ((31) alone reaches 0 in a long flight)"),
    _v("mu1_leak", "1/s per (m/s^3)", "(37)", "sigma-modification of (37): mu1_hat stays bounded under "
       "measurement noise"),
    _v("vartheta1_leak", "rad/s per N m", "(46)", "sigma-modification of (46): vartheta1_hat stays bounded under "
       "measurement noise"),
    _v("vartheta2_leak", "rad^2/s^2 per N m s", "(47)", "sigma-modification of (47): vartheta2_hat stays bounded "
       "under measurement noise"),
    _v("lambda_b", "1/s", "(15)", "horizontal integral action: b_hat' = lambda_b proj(H tanh s1, b_hat), H = "
       "diag(1, 1, 0), f_d - b_hat, removes a constant horizontal disturbance beyond um1 (radius b_hat_bound; the "
       "vertical is the mass estimate's (38)); frozen while F saturates"),
    _d("b_hat_bound", "m/s^2", "(6)-(8), (15)", POSITIVE_RULE, "radius of the projection of b_hat (variant lambda_b)"),
    _v("b_hat_gate", "m/s", "(13), (15)", "gate r of the integral action (variant lambda_b): b_hat' times "
       "r/sqrt(r^2 + 2 V1T), V1T = sum log cosh s1_i (13): the full rate while ||s1|| is inside Phi1's layer, "
       "less during a start's transient, which would wind b_hat up"),
    Declaration("theta_gate", "", "(38), (13), params/variants.py", _switch("the paper's law", "variant"),
                "tpv_sym's variant: 1, theta_bar_hat' (38) times the integral action's gate r/sqrt(r^2 + 2 V1T), "
                "r = b_hat_gate, so that the gate's Lyapunov function Gamma(V1T) + ... cancels the mass "
                "estimate's cross term too (translational.py); slows the mass estimate while V1T is large", True),
    _v("mu1_hat_bound", "m/s^3", "(37), (6)-(8)", "projection (6)-(8) of mu1_hat onto [0, mu1_hat_bound] (smooth, "
       "Lemma 1)"),
    _v("vartheta1_hat_bound", "N m", "(46), (6)-(8)", "projection (6)-(8) of vartheta1_hat onto [0, "
       "vartheta1_hat_bound] (smooth, Lemma 1)"),
    _v("vartheta2_hat_bound", "N m s", "(47), (6)-(8)", "projection (6)-(8) of vartheta2_hat onto [0, "
       "vartheta2_hat_bound] (smooth, Lemma 1)"),
    _v("s2_dead_zone", "m/s^2", "(37)", "smooth dead-zone of (37): no adaptation of mu1_hat while ||s2|| <= "
       "s2_dead_zone (the noise level)"),
    _v("Omega_dead_zone", "rad/s", "(46)-(47)", "smooth dead-zone of (46)-(47): no adaptation of vartheta1_hat, "
       "vartheta2_hat while ||Omega|| <= Omega_dead_zone"),
    Declaration("theta_clip", "", "(38), (6)-(8), params/variants.py", _switch("the paper's law", "variant"),
                "tpv_sym's variant: 1, the sampled step of theta_bar_hat clipped to [-(B + eps), B + eps], where "
                "Lemma 1 p1 keeps it in continuous time (model/sampled.py)", True),
    Declaration("drag_ned_xy", "1/s", "(1a), (15), (29), translational.py", _DRAG, "tpv_sym's drag extension: the "
                "known linear drag of the horizontal velocity in the paper's inertial frame (NED), b = -D_ned v_ned + "
                "b_v, D_ned = diag(drag_ned_xy, drag_ned_xy, drag_ned_z), compensated for the reference: f_d (15) + "
                "D_ned v_d, w (29) + D_ned v_d'; um1 bounds b_v and the tracking error's drag D_ned v_tilde", True),
    Declaration("drag_ned_z", "1/s", "(1a), (15), (29), translational.py", _DRAG, "tpv_sym's drag extension: the "
                "known linear drag of the vertical velocity (NED z), the last entry of D_ned (drag_ned_xy)", True),
    Declaration("b_hat_gate_floor", "", "(13), (15), (38), translational.py", _FLOOR, "tpv_sym's variant: the floor "
                "rho_min of the integral action's gate, b_hat' (and with theta_gate (38)) times rho_min + (1 - rho_min) "
                "r/sqrt(r^2 + 2 V1T) = Gamma_f'(V1T), Gamma_f = rho_min V1T + (1 - rho_min) Gamma (still radially "
                "unbounded): the estimates learn at least rho_min of their rate while V1T is large", True),
    _d("u0", "m/s^2", "(9)-(10)", _ANY, "u(0), F(0) = f(u0); not given in the paper"),
    _d("kappa1_0", "", "(17)", POSITIVE_RULE, "kappa1(0)"),
    _d("kappa2_0", "", "(31)", POSITIVE_RULE, "kappa2(0)"),
    _d("mu1_hat0", "m/s^3", "(37)", _ESTIMATE, "mu1_hat(0)"),
    _d("theta_bar_hat0", "1/kg", "(38)", _ANY, "theta_bar_hat(0), |.| <= proj_B (Lemma 1)"),
    _d("vartheta1_hat0", "N m", "(46)", _ESTIMATE, "vartheta1_hat(0)"),
    _d("vartheta2_hat0", "N m s", "(47)", _ESTIMATE, "vartheta2_hat(0)"),
)}


# The rule of each entry of the controller's par vector (layout.CONTROLLER_PARAMS): its Params
# field's, and > 0 for the kappa leaks' targets (Params' kappa1_0, kappa2_0).
PAR_RULES = tuple(POSITIVE_RULE if name in ("kappa1_target", "kappa2_target") else DECLARATIONS[name].rule
                  for name in CONTROLLER_PARAMS)


def par_domain_error(par) -> int | None:
    """The index into par (layout.CONTROLLER_PARAMS) of the first entry outside the domain
    Params.validate admits, or None: each entry in order, finite and within its rule, then Um < g
    (Theorem 1; Um named) and theta0 > proj_B + proj_eps (Remark 1; theta0 named).  The generated
    C tpv_par_check (codegen/export.py) checks the same, in the same order.  ``par`` not a sequence of
    len(CONTROLLER_PARAMS) real numbers (a string, None, a complex number, a matrix): ParameterError
    naming par (NaN and inf are numbers: they are outside the domain, an index)."""
    n = len(CONTROLLER_PARAMS)
    try:
        items = list(par) if not isinstance(par, (str, bytes, dict)) else None
    except TypeError:
        items = None
    numbers = items is not None and all(isinstance(x, (int, float, np.integer, np.floating))
                                        and not isinstance(x, (bool, np.bool_)) for x in items)
    if not numbers or len(items) != n:
        what = f"{len(items)} entries" if numbers else " ".join(repr(par).split())[:120]
        raise ParameterError("par", f"must be {n} real numbers (layout.CONTROLLER_PARAMS, the generated C's "
                             f"par[TPV_N_PAR]), got {what}")
    v = [float(x) for x in items]
    for i, (x, rule) in enumerate(zip(v, PAR_RULES)):
        if not math.isfinite(x) or not rule.ok(x):
            return i
    at = {name: i for i, name in enumerate(CONTROLLER_PARAMS)}
    if not v[at["Um"]] < v[at["g"]]:
        return at["Um"]
    if not v[at["theta0"]] > v[at["proj_B"]] + v[at["proj_eps"]]:
        return at["theta0"]
    return None


def declaration(name: str) -> Declaration:
    return DECLARATIONS[name]


def help_text(name: str, default, extra: str = "") -> str:
    """--help of a parameter option: what it is, its unit and equation, its default."""
    d = DECLARATIONS[name]
    unit = f" [{d.unit}]" if d.unit else ""
    return f"{d.doc} {d.equation}{unit} (default {default:g}){'; ' + extra if extra else ''}"


def markdown_table(defaults: dict) -> str:
    """The parameters as a Markdown table (name, default, unit, equation, rule, meaning)."""
    rows = ["| parameter | default | unit | equation | rule | meaning |", "|---|---|---|---|---|---|"]
    for name, d in DECLARATIONS.items():
        rule, doc = (text.replace("|", "\\|") for text in (d.rule.text.replace("must be ", ""), d.doc))
        rows.append(f"| `{name}` | {defaults[name]} | {d.unit or '-'} | {d.equation} | {rule} | {doc} |")
    return "\n".join(rows) + "\n"
