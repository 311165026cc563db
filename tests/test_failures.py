"""The one failure table (tpv_sym/failures.py): every place that names or numbers a failure
takes it from there."""
import re
from pathlib import Path

from tpv_sym import failures
from tpv_sym.flight import controller
from tpv_sym.layout import HEALTH_CODES
from tpv_sym.sim import native, sampled

ROOT = Path(__file__).resolve().parents[1]


def test_names_and_codes_are_unique_and_health_is_the_first_six():
    names = [f.name for f in failures.FAILURES]
    codes = [f.code for f in failures.FAILURES]
    assert len(set(names)) == len(names) and len(set(codes)) == len(codes)
    assert HEALTH_CODES == failures.HEALTH_CODES == tuple(names[:6]) and codes[:6] == list(range(6))


def test_generated_header_numbers_health_as_the_table():
    h = (ROOT / "generated" / "tpv_sampled.h").read_text()
    defined = dict(re.findall(r"#define TPV_HEALTH_(\w+) (\d+)", h))
    assert {k.lower(): int(v) for k, v in defined.items()} == {f.name.lower(): f.health for f in failures.FAILURES
                                                              if f.name in HEALTH_CODES + ("bad_par",)}


def test_drivers_take_their_codes_from_the_table():
    for driver in (native.DRIVER, sampled.DRIVER):
        src = driver.read_text()
        assert '#include "tpv_failures.h"' in src and not re.search(r"#define TPV_(OK|NONFINITE|KAPPA)", src)
        assert not re.search(r"code = \d+;", src), driver.name
    assert native.DOMAIN_CODES == {1: "kappa1_zero", 2: "kappa2_zero", 3: "theta_hat_zero", 5: "non_finite"}
    assert native.INTERRUPTED == sampled.INTERRUPTED == failures.failure("interrupted").code
    assert {c: n for c, (n, _) in sampled.HEALTH_REASONS.items() if c < 6} == dict(enumerate(HEALTH_CODES[1:], 1))
    defines = failures.c_defines()
    for f in failures.FAILURES:
        assert f"#define TPV_FAIL_{f.name.upper()} {f.code}\n" in defines


def test_controller_reasons_are_the_tables_messages():
    assert controller.REASONS == {n: failures.failure(n).message for n in failures.CONTROLLER_HEALTH}


def test_controller_health_codes_are_the_tables():
    """The law's codes 0-5, the Controller's bad_quaternion 6 and the generated C's bad_par 7, all from
    the table (codes stable)."""
    assert failures.CONTROLLER_HEALTH == HEALTH_CODES + ("bad_quaternion", "bad_par") == controller.HEALTH_NAMES
    par = failures.failure("bad_par")
    assert par.health == 7 and par.code not in range(10) and par.code < 90
    bad = failures.failure("bad_quaternion")
    assert bad.health == controller.BAD_QUATERNION == 6 and bad.code not in range(10) and bad.code < 90
    assert [failures.failure(n).health for n in HEALTH_CODES] == [failures.failure(n).code for n in HEALTH_CODES]
    assert f"#define TPV_FAIL_BAD_QUATERNION {bad.code}\n" in failures.c_defines()
    assert f"{failures.QUAT_TOL:g}" in bad.message


def test_old_spelling_nan_is_an_alias_for_one_release():
    code = failures.reason_code("non_finite")
    assert code == "non_finite" and code == "nan" and not code != "nan" and code != "kappa1_zero"
    assert failures.failure("nan") is failures.failure("non_finite")
    assert {code: 1}["non_finite"] == 1 and str(code) == "non_finite"
