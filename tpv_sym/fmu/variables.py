"""The variables of each FMU, from tpv_sym.layout: names, units, descriptions, causality.

One list per FMU, from which both modelDescription.xml (xml.py) and the C table
tpv_reals[] the wrapper checks values against (sources.py) are written, so the two cannot
disagree.  Names are those of trajectory.csv (layout.CSV_COLUMNS: px, ..., qw, wx, ...,
ux, ..., thetabar_hat, pdx, ..., T, Gx, ...) and of the parameters of tpv_sym.Params;
value references are the positions in the list (Reals first, then the Integer health).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

from ..failures import CONTROLLER_HEALTH
from ..layout import CONTROLLER_PARAMS, CSV_COLUMNS, HEALTH_CODES, NREF, NX, NXC, REF, TELEMETRY, X, XC
from ..params.fields import DECLARATIONS

__all__ = ["Var", "controller_variables", "closed_loop_variables", "UNITS", "c_name", "fmi_unit"]

INF = math.inf

# Unit -> SI base-unit exponents (kg, m, s, rad) for <UnitDefinitions>.
UNITS = {
    "m": {"m": 1}, "m/s": {"m": 1, "s": -1}, "m/s2": {"m": 1, "s": -2}, "m/s3": {"m": 1, "s": -3},
    "rad": {"rad": 1}, "rad/s": {"rad": 1, "s": -1}, "rad/s2": {"rad": 1, "s": -2},
    "N": {"kg": 1, "m": 1, "s": -2}, "N.m": {"kg": 1, "m": 2, "s": -2}, "kg": {"kg": 1},
    "kg.m2": {"kg": 1, "m": 2}, "1/kg": {"kg": -1}, "s": {"s": 1}, "1/s": {"s": -1},
    "1/(kg.s)": {"kg": -1, "s": -1}, "N.m.s": {"kg": 1, "m": 2, "s": -1},
}


@dataclass
class Var:
    name: str
    causality: str                 # input | output | parameter | local
    variability: str               # continuous | discrete | fixed
    description: str
    unit: str = ""
    start: float | None = None     # None: calculated by the FMU (no start attribute)
    lo: float = -INF               # accepted range, checked by fmi2SetReal (FMI min/max)
    hi: float = INF
    lo_open: bool = False          # the value must be > lo
    whole: bool = False            # a whole number (a switch 0 / 1, proj_n): checked on leaving initialization
    kind: str = "input"            # the C wrapper's view: input | parameter | state | calculated
    type: str = "Real"
    derivative_of: str | None = None
    initial: str | None = None
    vr: int = field(default=-1)

    def __post_init__(self):
        if self.initial is None and self.kind == "calculated":
            self.initial = "calculated"
        if self.initial is None and self.kind == "state":
            self.initial = "exact"


def c_name(name: str) -> str:
    """The C identifier suffix of a variable name (TPV_VR_<c_name>)."""
    return "".join(ch if ch.isalnum() else "_" for ch in name).upper()


_XYZ = {3: "xyz", 4: "xyzw"}

# trajectory.csv's names of the state, controller state and reference entries
X_NAMES = CSV_COLUMNS[1:1 + NX]
XC_NAMES = CSV_COLUMNS[1 + NX:1 + NX + NXC]
REF_NAMES = CSV_COLUMNS[1 + NX + NXC:1 + NX + NXC + NREF]

def fmi_unit(unit: str) -> str:
    """A declaration's SI unit (params/fields.py: "m/s^2", "N m s") in FMI's notation ("m/s2",
    "N.m.s"); "" for a unit <UnitDefinitions> does not define (a gain per another quantity)."""
    u = unit.replace("^", "").replace(" ", ".")
    return u if u in UNITS else ""


def _declared(name: str) -> tuple[str, str, tuple[float, float, bool]]:
    """(FMI unit, description, (lo, hi, lo_open)) of a Params field, from its one declaration."""
    d = DECLARATIONS[name]
    return fmi_unit(d.unit), f"{d.doc} {d.equation}", (d.rule.lo, d.rule.hi, d.rule.lo_open)


# Controller parameters: unit, description, (lo, hi, lo_open).  The Params fields come from
# their declarations; the kappa leaks' targets are par entries Params fills from kappa1_0, kappa2_0.
_POS = (0.0, INF, True)
_PAR_DOC = {
    "kappa1_target": ("", "target of the kappa1 leak (Params: kappa1_0)", _POS),
    "kappa2_target": ("", "target of the kappa2 leak (Params: kappa2_0)", _POS),
}
_PAR_DOC.update({name: _declared(name) for name in CONTROLLER_PARAMS if name not in _PAR_DOC})
assert set(_PAR_DOC) == set(CONTROLLER_PARAMS)

# Params fields of xc(0), in the order of layout.XC (b_hat(0) is not a Params field: 0)
XC0_FIELDS = tuple((name, n, *_declared(name)) for name, n in (
    ("u0", 3), ("kappa1_0", 1), ("kappa2_0", 1), ("mu1_hat0", 1), ("theta_bar_hat0", 1), ("vartheta1_hat0", 1),
    ("vartheta2_hat0", 1))) + (("b_hat0", 3, "m/s2", "initial b_hat(0) (variant lambda_b; 0)", (-INF, INF, False)),)


def _entries(layout, names):
    """(name, FMI unit, description) of every entry of a layout (layout.py's descriptions), with
    trajectory.csv's names."""
    out, k = [], 0
    for f, n in layout.fields:
        unit, doc = layout.doc(f)
        unit = fmi_unit(unit)
        for i in range(n):
            out.append((names[k], unit, doc if n == 1 else f"{doc}, {'xyzw'[i]} entry" if n == 4 else
                        f"{doc}, {'xyz'[i]} component"))
            k += 1
    return out


def _x_entries():
    return _entries(X, X_NAMES)


def _ref_entries():
    return _entries(REF, REF_NAMES)


def _xc_entries():
    return _entries(XC, XC_NAMES)


def _parameters(params) -> list[Var]:
    vals = params.controller_vector()
    out = []
    for name, v in zip(CONTROLLER_PARAMS, vals):
        unit, doc, (lo, hi, op) = _PAR_DOC[name]
        d = DECLARATIONS.get(name)
        out.append(Var(name, "parameter", "fixed", doc, unit, float(v), lo, hi, op,
                       whole=bool(d is not None and d.rule.integer), kind="parameter"))
    return out


def _xc0_parameters(params) -> list[Var]:
    out = []
    for fname, n, unit, doc, (lo, hi, op) in XC0_FIELDS:
        val = getattr(params, fname)
        vals = tuple(val) if n > 1 else (val,)
        for i, v in enumerate(vals):
            name = f"{fname}{'xyz'[i]}" if n > 1 else fname
            out.append(Var(name, "parameter", "fixed", doc + (f", {'xyz'[i]} component" if n > 1 else ""), unit,
                           float(v), lo, hi, op, kind="parameter"))
    return out


def _telemetry_entries() -> list[tuple[str, str, str]]:
    """(name, FMI unit, description) of the sampled step's telemetry (layout.TELEMETRY and its
    descriptions); F, Q_d, omega_d under trajectory.csv's names (Fx, qdx, wdx, ...), w as Fdotx, ...
    (wx is omega's)."""
    csv = {"F": ("Fx", "Fy", "Fz"), "w": ("Fdotx", "Fdoty", "Fdotz"), "Q_d": ("qdx", "qdy", "qdz", "qdw"),
           "omega_d": ("wdx", "wdy", "wdz")}
    out = []
    for f, n in TELEMETRY.fields:
        unit, doc = TELEMETRY.doc(f)
        names = csv.get(f) or ([f] if n == 1 else [f + c for c in _XYZ[n]])
        out += [(nm, fmi_unit(unit), doc + ("" if n == 1 else f", entry {i + 1} of {n}")) for i, nm in enumerate(names)]
    return out


def _telemetry(causality: str) -> list[Var]:
    return [Var(nm, causality, "discrete" if causality == "local" else "continuous", doc, u, kind="calculated")
            for nm, u, doc in _telemetry_entries()]


def _command(variability: str) -> list[Var]:
    return [Var("T", "output", variability, "thrust (63) along -body z", "N", kind="calculated")] + [
        Var(f"G{c}", "output", variability, f"torque Gamma (44), body {c} component", "N.m", kind="calculated")
        for c in "xyz"]


def _numbered(vs: list[Var]) -> list[Var]:
    for k, v in enumerate(vs):
        v.vr = k
    names = [v.name for v in vs]
    assert len(set(names)) == len(names), "duplicate FMU variable names"
    return vs


HEALTH_DOC = ("health of the sample: " + ", ".join(f"{i} {c}" for i, c in enumerate(HEALTH_CODES))
              + f" (not 0: the hold command is output); with recovery = 1 also {len(HEALTH_CODES)} "
              + f"{CONTROLLER_HEALTH[len(HEALTH_CODES)]} (a quaternion input that is not unit)")
MODE_DOC = ("mode of the sample: 0 law, 1 saturated, 2 hold (the recovery supervisor, with recovery = 1; "
            "with recovery = 0: 0, or 2 when health is not 0)")
RECOVERY_DOC = ("0: the paper's sampled law alone (tpv_sampled_step; an unhealthy sample ends the step with "
                "fmi2Discard); 1: the recovery supervisor after each sample (tpv_supervised_step, not the paper's: "
                "anti-windup, re-initialised estimates, a level hold; the law again when the cause has passed)")


def controller_variables(params, Ts: float, recovery: bool = False) -> list[Var]:
    """The co-simulation controller: inputs x, ref; outputs T, G, health, mode; parameters par,
    xc(0), Ts, recovery; locals xc and the telemetry.  Start values from ``params``."""
    vs = [Var(n, "input", "continuous", d, u, 0.0, kind="input") for n, u, d in _x_entries()]
    vs[X_NAMES.index("qw")].start = 1.0
    vs += [Var(n, "input", "continuous", d, u, 0.0, kind="input") for n, u, d in _ref_entries()]
    vs += _parameters(params) + _xc0_parameters(params)
    vs.append(Var("Ts", "parameter", "fixed", "sample period = the communication step size", "s", float(Ts),
                  0.0, INF, True, kind="parameter"))
    vs.append(Var("recovery", "parameter", "fixed", RECOVERY_DOC, "", float(bool(recovery)), 0.0, 1.0, False,
                  kind="parameter"))
    vs += _command("discrete")
    vs += [Var(n, "local", "discrete", "controller state: " + d, u, kind="calculated") for n, u, d in _xc_entries()]
    vs += _telemetry("local")
    vs.append(Var("health", "output", "discrete", HEALTH_DOC, type="Integer", kind="calculated"))
    vs.append(Var("mode", "output", "discrete", MODE_DOC, type="Integer", kind="calculated"))
    return _numbered(vs)


# Closed loop: the plant parameters besides par (g is shared: Params has one g).
_PLANT_DOC = (("m", "kg", "true mass of the plant (unknown to the controller)"),
              ("Jx", "kg.m2", "true inertia J, body x (diagonal)"),
              ("Jy", "kg.m2", "true inertia J, body y (diagonal)"),
              ("Jz", "kg.m2", "true inertia J, body z (diagonal)"))


def closed_loop_variables(params, x0, dist_scale: float = 1.0) -> list[Var]:
    """The model-exchange closed loop: states x (13) and xc (12) with initial="exact" and start
    values x0 and params.xc0(); their derivatives; parameters par, m, J, dist_scale; outputs the
    reference and the signals of trajectory.csv (pdx..., Fx..., T, Gx..., qdx..., wdx...)."""
    xe, xce = _x_entries(), _xc_entries()
    xc0 = params.xc0()
    vs = [Var(n, "local", "continuous", d, u, float(v), kind="state") for (n, u, d), v in zip(xe, x0)]
    vs += [Var(n, "local", "continuous", "controller state: " + d, u, float(v), kind="state")
           for (n, u, d), v in zip(xce, xc0)]
    der_units = {"m": "m/s", "m/s": "m/s2", "rad/s": "rad/s2", "1/kg": "1/(kg.s)", "": "1/s"}
    states = list(vs)
    vs += [Var(f"der({s.name})", "local", "continuous", f"time derivative of {s.name}", der_units.get(s.unit, ""),
               kind="calculated", derivative_of=s.name) for s in states]
    vs += _parameters(params)
    pp = params.plant_vector()
    vs += [Var(n, "parameter", "fixed", d, u, float(v), 0.0, INF, True, kind="parameter")
           for (n, u, d), v in zip(_PLANT_DOC, pp[:4])]
    vs.append(Var("dist_scale", "parameter", "fixed", "factor of the Section 5 disturbances b(t), d(t)", "",
                  float(dist_scale), 0.0, INF, False, kind="parameter"))
    vs += [Var(n, "output", "continuous", d, u, kind="calculated") for n, u, d in _ref_entries()]
    vs += [Var(f"F{c}", "output", "continuous", f"virtual control F (9), {c} component", "m/s2", kind="calculated")
           for c in "xyz"]
    vs += _command("continuous")
    vs += [Var(f"qd{c}", "output", "continuous", f"desired attitude Q_d (64), {c} entry", kind="calculated")
           for c in "xyzw"]
    vs += [Var(f"wd{c}", "output", "continuous", f"desired angular velocity omega_d (66), {c} component", "rad/s",
               kind="calculated") for c in "xyz"]
    assert [v.name for v in vs if v.kind == "state"] + [v.name for v in vs if v.causality == "output"] \
        == list(CSV_COLUMNS[1:])
    return _numbered(vs)
