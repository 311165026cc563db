"""One declaration per parameter (tpv_sym/params/fields.py): every field of Params has
exactly one, validation uses its rule, and the help and docs table read it."""
import dataclasses
import re

import pytest

from tpv_sym import Params
from tpv_sym.errors import ParameterError
from tpv_sym.params.fields import DECLARATIONS, help_text, markdown_table


def test_every_parameter_is_declared_once():
    names = [f.name for f in dataclasses.fields(Params) if f.name != "derivation"]
    assert list(DECLARATIONS) == names, "declare each Params field once, in the same order, in params/fields.py"
    for d in DECLARATIONS.values():
        assert d.equation and d.doc and d.rule.text, d.name


@pytest.mark.parametrize("name,bad", [(n, -1.0) for n, d in DECLARATIONS.items()
                                      if d.rule.text.startswith("must be > 0")] +
                         [("nu_eps", -1e-3), ("shortest_rotation", 0.5), ("proj_n", 1.5), ("mu1_hat0", -1.0)])
def test_validation_applies_each_rule(name, bad):
    with pytest.raises(ParameterError, match="^" + re.escape(f"{name}: {DECLARATIONS[name].rule.text}, got")):
        Params(**{name: bad}).validate()


def test_the_section5_values_satisfy_every_rule():
    p = Params()
    assert all(d.rule.ok(getattr(p, n)) for n, d in DECLARATIONS.items())


def test_help_and_table_come_from_the_declarations():
    assert help_text("nu_eps", 1e-3) == "smoothing of the sign term nu (45) [rad/s] (default 0.001)"
    table = markdown_table(Params().to_dict())
    assert table.count("\n") == len(DECLARATIONS) + 2 and "| `k1` | 4.0 | 1/s | (12), (15) |" in table


def test_c_parameter_indices_carry_their_declarations():
    """Each TPV_PAR_<NAME> of generated/tpv_params.h (double and float) sits below its field's
    declaration (params/fields.py): one source for the unit, the equation, the meaning and the rule."""
    from pathlib import Path
    from tpv_sym.layout import CONTROLLER_PARAMS
    from tpv_sym.params.fields import DECLARATIONS
    root = Path(__file__).resolve().parents[1] / "generated"
    for header in (root / "tpv_params.h", root / "float" / "tpv_params.h"):
        lines = header.read_text().splitlines()
        for i, name in enumerate(CONTROLLER_PARAMS):
            k = lines.index(f"#define TPV_PAR_{name.upper()} {i}")
            comment = lines[k - 1]
            assert comment.startswith(f"/* {name}") and comment.endswith("*/"), (header, comment)
            d = DECLARATIONS.get(name)
            if d is not None:
                assert d.doc in comment and d.equation in comment and d.rule.text in comment, comment


def test_the_variants_and_the_fmu_variables_read_the_declarations():
    """The variants (params/variants.py) and the FMUs' parameter variables (fmu/variables.py)
    are derived from the one declaration of each field: their text, units and ranges cannot drift."""
    from tpv_sym.fmu.variables import XC0_FIELDS, _PAR_DOC, fmi_unit
    from tpv_sym.params.variants import VARIANTS
    assert VARIANTS and all(VARIANTS[n] is DECLARATIONS[n] for n in VARIANTS)
    assert all(getattr(Params(), n) == 0 and d.rule.ok(0) for n, d in VARIANTS.items())
    for name, (unit, doc, rng) in list(_PAR_DOC.items()) + [(f[0], f[2:]) for f in XC0_FIELDS]:
        d = DECLARATIONS.get(name)
        if d is not None:
            assert (unit, rng) == (fmi_unit(d.unit), (d.rule.lo, d.rule.hi, d.rule.lo_open)) and d.doc in doc, name
    assert (fmi_unit("m/s^2"), fmi_unit("N m s"), fmi_unit("rad/s per N m")) == ("m/s2", "N.m.s", "")


def test_the_readme_table_is_todays():
    """The parameter table of tpv_sym/params/README.md is markdown_table's: regenerate it with
    markdown_table(Params().to_dict()) after changing a declaration or a default."""
    from pathlib import Path
    readme = (Path(__file__).resolve().parents[1] / "tpv_sym" / "params" / "README.md").read_text()
    assert markdown_table(Params().to_dict()) in readme
