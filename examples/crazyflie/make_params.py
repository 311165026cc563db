"""Write tpv_crazyflie_params.h: the controller parameters for a Crazyflie 2.x at 500 Hz as float.

    python examples/crazyflie/make_params.py [--out examples/crazyflie/tpv_crazyflie_params.h]

Params.for_vehicle (tpv_sym/params/vehicles.py) from the Crazyflie 2.x numbers of RotorPy's
crazyflie_params: mass 0.03 kg (20 % uncertainty), J = diag(1.43e-5, 1.43e-5, 2.89e-5) kg m^2,
maximum collective thrust 4 k_eta w_max^2 = 4 * 2.3e-8 * 2500^2 = 0.575 N, motor time constant
0.072 s, g = 9.81 m/s^2.  The header is committed; tests/test_flight_glue.py checks it is fresh.
"""
import argparse
from pathlib import Path

from tpv_sym import Params
from tpv_sym.codegen.precision import float_literal
from tpv_sym.files import atomic_write
from tpv_sym.layout import CONTROLLER_PARAMS, XC

HERE = Path(__file__).resolve().parent
SAMPLE_RATE = 500.0
VEHICLE = dict(mass=0.03, mass_uncertainty=0.2, J=(1.43e-5, 1.43e-5, 2.89e-5), max_thrust=4 * 2.3e-8 * 2500 ** 2,
               sample_rate=SAMPLE_RATE, motor_time_constant=0.072, g=9.81)


def header() -> str:
    p = Params.for_vehicle(**VEHICLE)
    xc_names = [f for f, n in XC.fields for _ in range(n)]
    lines = ["/* tpv_crazyflie_params.h: par[TPV_N_PAR] and xc(0) of the float build for a Crazyflie 2.x",
             f" * at {SAMPLE_RATE:g} Hz: Params.for_vehicle({', '.join(f'{k}={v!r}' for k, v in VEHICLE.items())}).",
             " * Written by examples/crazyflie/make_params.py; indices TPV_PAR_<NAME> of tpv_params.h. */",
             "#ifndef TPV_CRAZYFLIE_PARAMS_H", "#define TPV_CRAZYFLIE_PARAMS_H", "",
             '#include "tpv_params.h"', "",
             f"#define TPV_CF_SAMPLE_RATE {int(SAMPLE_RATE)}", "",
             "static const float tpv_cf_par[TPV_N_PAR] = {"]
    lines += [f"  {float_literal(v)}, /* {n} */" for n, v in zip(CONTROLLER_PARAMS, p.controller_vector())]
    lines += ["};", "", "static const float tpv_cf_xc0[TPV_NXC] = {"]
    lines += [f"  {float_literal(v)}, /* {n} */" for n, v in zip(xc_names, p.xc0())]
    lines += ["};", "", "#endif /* TPV_CRAZYFLIE_PARAMS_H */", ""]
    return "\n".join(lines)


if __name__ == "__main__":
    ap = argparse.ArgumentParser()
    ap.add_argument("--out", default=str(HERE / "tpv_crazyflie_params.h"))
    out = Path(ap.parse_args().out)
    atomic_write(out, header())
    print(f"wrote {out}")
