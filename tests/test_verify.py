"""The verifier: it can tell right from wrong, and VERIFICATION.md is its current report."""
import json

import casadi as ca
import pytest

from tpv_sym import verify
from tpv_sym.cli import VERIFY_SAMPLES, main
from tpv_sym.verify.core import Checker, Context, Sampler

from c_build import ROOT


@pytest.fixture(scope="module")
def checker():
    ctx = Context()
    return Checker(ctx, Sampler(ctx.params, 60, seed=1))


def test_right_identity_holds_and_wrong_one_does_not(checker):
    c = checker.ctx
    v_tilde = c.e["v_tilde"]
    assert checker.identity("t", "p~' = v~", c.D(c.e["p_tilde"]), v_tilde).status == "holds"
    wrong = checker.identity("t", "p~' = 1.001 v~", c.D(c.e["p_tilde"]), 1.001 * v_tilde)
    assert wrong.status == "violated" and wrong.residual > 1e-4
    # a wrong sign in a Lyapunov derivative, the kind of error the report exists to catch
    V = ca.dot(c.e["s2"], c.e["s2"]) / 2
    assert checker.identity("t", "", c.D(V), ca.dot(c.e["s2"], c.D(c.e["s2"]))).status == "holds"
    assert checker.identity("t", "", c.D(V), -ca.dot(c.e["s2"], c.D(c.e["s2"]))).status == "violated"


def test_misprint_needs_both_ways(checker):
    c = checker.ctx
    lhs = c.D(c.e["p_tilde"])
    v = c.e["v_tilde"]
    assert checker.misprint("t", "", lhs, 2 * v, v, "").status == "misprint"
    assert checker.misprint("t", "", lhs, v, 2 * v, "").status == "holds"       # printed was right
    assert checker.misprint("t", "", lhs, 2 * v, 3 * v, "").status == "violated"  # correction wrong too


def test_inequality_checks(checker):
    c = checker.ctx
    n = ca.norm_2(c.e["s1"])
    assert checker.inequality("t", "", ca.fabs(c.e["s1"][0]), n).status == "holds"
    bad = checker.inequality("t", "", n, ca.fabs(c.e["s1"][0]))
    assert bad.status == "violated" and "Fails at" in bad.note


def test_full_report_small_sample():
    entries = verify.run(samples=40, seed=3)
    by_eq = {e.equation: e for e in entries}
    for eq in ("1b", "2", "3-5", "9, 65", "13-14", "19", "21", "23", "24", "27", "29", "30-31", "38",
               "6-8 p1", "6-8 p2", "6-8 p3", "41", "42", "48-52", "63-64", "66", "67"):
        assert by_eq[eq].status == "holds", (eq, by_eq[eq].residual, by_eq[eq].note)
    for eq in ("10-11", "11", "22-23", "25", "26", "28", "50-51", "68", "B (s2')", "69"):
        assert by_eq[eq].status == "misprint", (eq, by_eq[eq].note)
    assert by_eq["Thm 1"].status == "violated"
    for e in entries:
        assert set(e.to_dict()) == {"equation", "claim", "method", "status", "residual", "samples", "note"}
        assert e.method in ("symbolic", "sampled-identity", "sampled-inequality")


def test_verification_md_in_sync():
    fresh = verify.markdown(verify.run(samples=VERIFY_SAMPLES, seed=0), VERIFY_SAMPLES, 0)
    assert (ROOT / "VERIFICATION.md").read_text() == fresh, (
        f"VERIFICATION.md is stale; regenerate with: tpv-sym verify --samples {VERIFY_SAMPLES} --seed 0 "
        "--markdown VERIFICATION.md")


def test_cli_writes_json(tmp_path, capsys):
    out = tmp_path / "r.json"
    assert main(["verify", "--samples", "20", "--out", str(out)]) == 0
    data = json.loads(out.read_text())
    assert len(data) >= 40 and {"holds", "misprint"} <= {d["status"] for d in data}
    assert "entries:" in capsys.readouterr().out
