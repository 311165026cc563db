"""Any parameter set reaches tpv_params.h: codegen.generate(params=...) with a Params object
(Params.for_vehicle) or a file, and `tpv-sym codegen --params FILE`."""
import subprocess

import pytest

from c_build import GEN, SOURCES, STRICT
from tpv_sym import Params
from tpv_sym.cli import main
from tpv_sym.codegen import export
from tpv_sym.errors import ParameterError
from tpv_sym.layout import CONTROLLER_PARAMS

CF = dict(mass=0.03, mass_uncertainty=0.2, J=(1.43e-5, 1.43e-5, 2.89e-5), max_thrust=0.575, sample_rate=200.0,
          motor_time_constant=0.072)

PRINT = r"""
#include <stdio.h>
#include "tpv_params.h"
int main(void) {
    int i;
    for (i = 0; i < TPV_N_PAR; ++i) printf("%.17g\n", tpv_par_default[i]);
    for (i = 0; i < TPV_NPLANT_PAR; ++i) printf("%.17g\n", tpv_plant_par_default[i]);
    for (i = 0; i < TPV_NXC; ++i) printf("%.17g\n", tpv_xc0_default[i]);
    return 0;
}
"""


def _compiled_values(out, tmp_path):
    (tmp_path / "print.c").write_text(PRINT)
    exe = tmp_path / "print"
    subprocess.run(["gcc", *STRICT, "-O1", f"-I{out}", "-o", str(exe), str(tmp_path / "print.c"),
                    *[str(out / s) for s in SOURCES], "-lm"], check=True, capture_output=True, text=True)
    return [float(v) for v in subprocess.run([str(exe)], check=True, capture_output=True, text=True).stdout.split()]


def test_generate_from_for_vehicle_compiles_with_its_values(tmp_path):
    p = Params.for_vehicle(**CF)
    out = tmp_path / "cf"
    export.generate(out, params=p)
    h = (out / "tpv_params.h").read_text()
    assert "PARAMETERS from Params.for_vehicle(...)" in h and "NOT the" in h
    vals = _compiled_values(out, tmp_path)
    expect = [*p.controller_vector(), *p.plant_vector(), *p.xc0()]
    assert vals == pytest.approx(expect, rel=0, abs=0)
    assert p.kq != Params().kq and vals[CONTROLLER_PARAMS.index("kq")] == p.kq
    for stem in ("tpv_controller.c", "tpv_sampled.c"):       # only the parameters differ
        assert (out / stem).read_text() == (GEN / stem).read_text()


def test_cli_codegen_params_file(tmp_path):
    f = tmp_path / "gains.toml"
    f.write_text("k1 = 2.5\nkq = 7.0\n")
    assert main(["codegen", "--params", str(f), "--out", str(tmp_path / "g")]) == 0
    h = (tmp_path / "g" / "tpv_params.h").read_text()
    assert "  2.5, /* k1 */" in h and "  7.0, /* kq */" in h and f"PARAMETERS from {f}" in h
    assert f"  {Params().k2!r}, /* k2 */" in h                  # the rest: Section 5


def test_bad_params_refused_before_writing(tmp_path):
    with pytest.raises(ParameterError, match="k1"):
        export.generate(tmp_path / "bad", params=Params(k1=-1.0))
    assert not (tmp_path / "bad").exists()
    bad = tmp_path / "bad.toml"
    bad.write_text("nope = 1\n")
    assert main(["codegen", "--params", str(bad), "--out", str(tmp_path / "g")]) == 2


def test_default_generation_is_unchanged(tmp_path):
    assert export._params_header() == (GEN / "tpv_params.h").read_text()
