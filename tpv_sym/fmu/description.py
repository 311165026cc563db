"""modelDescription.xml (FMI 2.0) of an FMU from its variable list (variables.py)."""
from __future__ import annotations

import math
from xml.sax.saxutils import quoteattr

from .variables import UNITS, Var

__all__ = ["model_description"]

_BASE = ("kg", "m", "s", "rad")


def _num(v: float) -> str:
    return repr(float(v))


def _var_xml(v: Var, index_of: dict) -> str:
    attrs = [f'name={quoteattr(v.name)}', f'valueReference="{v.vr}"', f'description={quoteattr(v.description)}',
             f'causality="{v.causality}"', f'variability="{v.variability}"']
    if v.initial and v.causality != "input":
        attrs.append(f'initial="{v.initial}"')
    inner = []
    if v.type == "Real":
        if v.unit:
            inner.append(f'unit={quoteattr(v.unit)}')
        if v.derivative_of:
            inner.append(f'derivative="{index_of[v.derivative_of]}"')
        if math.isfinite(v.lo):
            inner.append(f'min="{_num(v.lo)}"')
        if math.isfinite(v.hi):
            inner.append(f'max="{_num(v.hi)}"')
    if v.start is not None:
        inner.append(f'start="{_num(v.start) if v.type == "Real" else int(v.start)}"')
    return (f'    <ScalarVariable {" ".join(attrs)}>\n'
            f'      <{v.type}{" " + " ".join(inner) if inner else ""}/>\n'
            f'    </ScalarVariable>')


def model_description(variables: list[Var], *, identifier: str, guid: str, kind: str, description: str,
                      version: str, sources: list[str], start: float = 0.0, stop: float = 100.0,
                      step: float = 0.01, n_states: int = 0) -> str:
    """The XML text; ``kind`` is "cs" (co-simulation) or "me" (model exchange)."""
    index_of = {v.name: k + 1 for k, v in enumerate(variables)}          # FMI indices are 1-based
    units = sorted({v.unit for v in variables if v.unit})
    unit_xml = []
    for u in units:
        exps = UNITS[u]
        base = " ".join(f'{b}="{exps[b]}"' for b in _BASE if b in exps)
        unit_xml.append(f'    <Unit name={quoteattr(u)}><BaseUnit {base}/></Unit>')
    files = "\n".join(f'      <File name="{s}"/>' for s in sources)
    caps = ('canGetAndSetFMUstate="true" canSerializeFMUstate="true" providesDirectionalDerivative="false"')
    if kind == "cs":
        interface = (f'  <CoSimulation modelIdentifier="{identifier}" canHandleVariableCommunicationStepSize="false"'
                     f' canInterpolateInputs="false" maxOutputDerivativeOrder="0" {caps}>\n'
                     f'    <SourceFiles>\n{files}\n    </SourceFiles>\n  </CoSimulation>')
    else:
        interface = (f'  <ModelExchange modelIdentifier="{identifier}" completedIntegratorStepNotNeeded="false"'
                     f' {caps}>\n    <SourceFiles>\n{files}\n    </SourceFiles>\n  </ModelExchange>')
    outputs = [index_of[v.name] for v in variables if v.causality == "output"]
    derivs = [index_of[v.name] for v in variables if v.derivative_of]
    initial = sorted(outputs + derivs)
    structure = ["  <ModelStructure>"]
    for tag, idx in (("Outputs", outputs), ("Derivatives", derivs), ("InitialUnknowns", initial)):
        if idx:
            structure += [f"    <{tag}>"] + [f'      <Unknown index="{i}"/>' for i in idx] + [f"    </{tag}>"]
    structure.append("  </ModelStructure>")
    lines = [
        '<?xml version="1.0" encoding="UTF-8"?>',
        f'<fmiModelDescription fmiVersion="2.0" modelName="{identifier}" guid="{guid}"',
        f'  description={quoteattr(description)}',
        f'  generationTool="tpv_sym {version}" license="MIT (the model); BSD-2-Clause (the FMI 2.0 headers in sources/)"',
        f'  variableNamingConvention="structured" numberOfEventIndicators="0">',
        interface,
        "  <UnitDefinitions>", *unit_xml, "  </UnitDefinitions>",
        "  <LogCategories>",
        '    <Category name="logStatusDiscard" description="a step or an evaluation left the model\'s domain"/>',
        '    <Category name="logStatusError" description="a call in the wrong state, or a bad value or argument"/>',
        "  </LogCategories>",
        f'  <DefaultExperiment startTime="{_num(start)}" stopTime="{_num(stop)}" stepSize="{_num(step)}"/>',
        "  <ModelVariables>",
        *[_var_xml(v, index_of) for v in variables],
        "  </ModelVariables>",
        *structure,
        "</fmiModelDescription>",
        "",
    ]
    return "\n".join(lines)
