"""The verifier: it can tell right from wrong, and VERIFICATION.md is its current report."""
import json

import casadi as ca
import pytest

from tpv_sym import verify
from tpv_sym.cli import main
from tpv_sym.verify import bounds, coverage
from tpv_sym.verify.core import METHODS, STATUSES, Checker, Context, Sampler, fmt_residual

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
    assert bad.status == "violated" and bad.witness["lhs_mp"] > bad.witness["rhs_mp"]


def test_full_report_small_sample():
    entries = verify.run(samples=40, seed=3)
    by_eq = {e.equation: e for e in entries}
    for eq in ("1a", "1b", "2", "3-5", "9, 65", "12", "13-14", "19", "21", "23", "24", "27", "29", "30-31", "38",
               "6-8 p1", "6-8 p2", "6-8 p3", "41", "42", "43", "44-45", "46-47", "48-52", "63-64", "66", "67",
               "9 (box)", "18 (box)", "6-8 p3 (box)", "A2 (b)"):
        assert by_eq[eq].status == "holds", (eq, by_eq[eq].residual, by_eq[eq].note)
    for eq in ("10-11", "11", "22", "25", "26", "28", "50", "68", "B (s2')", "69", "34 (citation)",
               "27 (citation)", "Sec 3.1 (f_d after (17))", "50 (V_R' slip)", "55 (divisor)", "p2 (hypothesis)"):
        assert by_eq[eq].status == "misprint", (eq, by_eq[eq].note)
    for eq in ("Thm 1", "33", "39", "53-54", "34"):
        assert by_eq[eq].status == "violated" and by_eq[eq].witness, eq
    # with the constant mu1 of (35) (about 6.2e10 for kappa1 >= 1e-6, the sampler's lowest), (34), (39), (54) hold
    # at the samples and fail beyond them, on the sliding-surface family at that kappa1, from ||s2|| of about 620
    for eq in ("34", "39", "53-54"):
        w = by_eq[eq].witness
        assert w["family"] and 500 < w["threshold_s2_norm"] < 750 and w["lhs_mp"] > w["rhs_mp"], eq
    assert by_eq["Thm 1 (proof)"].witness == by_eq["53-54"].witness
    for eq in ("33 (corrected)", "39 (quadratic term put back)", "35 (mu1 on the domain)", "16-17 (kappa1' and Phi1)",
               "50 (V_R' with -Omega)", "23", "51 (corrected)"):
        assert by_eq[eq].status == "holds", (eq, by_eq[eq].note)
    # printed (51) lacks + kq q_tilde^T Omega: it holds at the samples, fails at the yaw-error points
    w = by_eq["51"].witness
    assert by_eq["51"].status == "misprint" and w["at"] and w["lhs_mp"] > w["rhs_mp"]
    for eq in ("Thm 1 (target set)", "62 (kappa1, kappa2 > 0)"):
        assert by_eq[eq].status == "violated", eq
    assert by_eq["62"].status == "inconsistent"
    assert not any("Fails at" in e.note for e in entries)
    items = {r[0]: r[1] for r in coverage.table(entries)}
    assert items["(23)"] == "holds" and items["(22)"] == items["(50)"] == items["(51)"] == "misprint"
    for e in entries:
        assert set(e.to_dict()) == {"equation", "claim", "method", "status", "residual", "samples", "note",
                                    "certificate", "witness", "covers", "rests_on"}
        assert e.method in ("symbolic", "sampled-identity", "sampled-inequality", "argument", "none"), e.method
        assert e.status in STATUSES
    # every numbered equation and statement of the paper has an entry
    rows = coverage.table(entries)
    assert len(rows) == len(coverage.ITEMS) >= 69 + 4 + 4
    assert [r[0] for r in rows if r[1] == "missing"] == []


def test_violation_witness_is_reevaluated(checker):
    c = checker.ctx
    n = ca.norm_2(c.e["s1"])
    bad = checker.inequality("t", "", n, ca.fabs(c.e["s1"][0]))
    w = bad.witness
    assert w["lhs_mp"] > w["rhs_mp"] and set(w["point"]) == set(c.input_names)
    f = ca.Function("f", c.inputs, [n, ca.fabs(c.e["s1"][0])])
    lhs, rhs = f(*[ca.DM(w["point"][k]) for k in c.input_names])
    assert float(lhs) > float(rhs)


def test_coverage_labels():
    assert coverage.items_of("3-5") == ["(3)", "(4)", "(5)"]
    assert coverage.items_of("6-8 p1 (box +)") == ["(6)", "(7)", "(8)", "Lemma 1"]
    assert coverage.items_of("Rem 1 + p2") == ["Lemma 1", "Remark 1 (Sec. 3)"]
    assert coverage.items_of("Thm 1 (proof)") == ["Theorem 1"]
    assert coverage.items_of("yaw (attitude)") == []          # an extension's entry need not cover an item


def test_method_option_is_checked(checker):
    for m in METHODS:
        Checker(checker.ctx, checker.sampler, method=m)
    with pytest.raises(ValueError, match="method"):
        Checker(checker.ctx, checker.sampler, method="proof")


FAST_PROOFS = ("9 (box)", "20 (box)", "40 (box)", "65 (box)", "6-8 p1 (box +)", "59 (box)", "Rem 1 + p2", "A2 (b)")


class _FastChecker(Checker):
    def proof(self, eq, *args, **kw):
        return super().proof(eq, *args, **kw) if eq in FAST_PROOFS else None


def test_interval_entries_prove_and_refute():
    ctx = Context()
    ck = _FastChecker(ctx, Sampler(ctx.params, 20, seed=0), method="interval", budget=30)
    got = {e.equation: e for e in bounds.entries(ck) if e is not None and e.equation in FAST_PROOFS}
    for eq in FAST_PROOFS[:-2] + ("A2 (b)",):
        assert got[eq].method == "interval-proof" and got[eq].status == "holds", (eq, got[eq].note)
        assert got[eq].certificate["status"] == "proved" and got[eq].certificate["worst_bound"] <= got[eq].certificate["tol"]
    # (59) on s1 = (s, s, s), s up to 20: ||tanh s1|| = sqrt(3) tanh(s) over the whole range up to sqrt(3)
    assert got["59 (box)"].certificate["box"]["s"] == [1e-3, 20.0] and "up to sqrt(3)" in got["59 (box)"].note
    rem = got["Rem 1 + p2"]
    assert rem.status == "inconsistent" and rem.certificate["status"] == "counterexample"
    pt = rem.witness["point"]
    assert pt["theta_bar"] > ctx.params.proj_B and rem.witness["g"] > 0


def test_verification_md_in_sync():
    """VERIFICATION.md is the rendering of VERIFICATION.json, whose sampled part is re-run here
    and whose fast proofs are re-proved (the full proofs run in `tpv-sym verify --method both`)."""
    meta, committed = verify.load_json(ROOT / "VERIFICATION.json")
    md = verify.markdown(committed, meta["samples"], meta["seed"], meta["method"], meta["budget"])
    regen = (f"tpv-sym verify --method {meta['method']} --samples {meta['samples']} --seed {meta['seed']} "
             f"--budget {meta['budget']:g} --out VERIFICATION.json --markdown VERIFICATION.md")
    assert (ROOT / "VERIFICATION.md").read_text() == md, f"VERIFICATION.md is stale; regenerate with: {regen}"
    fresh = verify.run(samples=meta["samples"], seed=meta["seed"], method="sample")
    assert [(e.equation, e.claim) for e in fresh] == [(e.equation, e.claim) for e in committed], (
        f"the entries changed; regenerate with: {regen}")
    for f, c in zip(fresh, committed):
        if c.method in ("sampled-identity", "sampled-inequality", "symbolic", "argument", "none"):
            assert (f.status, fmt_residual(f.residual)) == (c.status, fmt_residual(c.residual)), (c.equation, regen)
        elif c.method == "mp-identity":        # the float check agrees with the 113-bit one
            assert f.status == c.status, (c.equation, regen)
        elif c.status == "holds":              # proved: the samples of the box agree
            assert f.status == "holds", c.equation
    ctx = Context()
    ck = _FastChecker(ctx, Sampler(ctx.params, meta["samples"], meta["seed"]), method=meta["method"],
                      budget=meta["budget"])
    by_eq = {e.equation: e for e in committed}
    for e in bounds.entries(ck):
        if e is not None and e.equation in FAST_PROOFS:
            keep = ("status", "depth", "boxes", "worst_bound", "box", "point")
            assert {k: e.certificate[k] for k in keep} == {k: by_eq[e.equation].certificate[k] for k in keep}, (
                e.equation, regen)


def test_cli_writes_json(tmp_path, capsys):
    out = tmp_path / "r.json"
    assert main(["verify", "--samples", "20", "--out", str(out), "--quiet"]) == 0
    data = json.loads(out.read_text())
    assert len(data["entries"]) >= 90 and {"holds", "misprint", "violated"} <= {d["status"] for d in data["entries"]}
    assert data["meta"]["method"] == "sample"
    text = capsys.readouterr().out
    assert "entries:" in text and "coverage: " in text and "by method:" in text


def test_cli_bad_method_and_budget(capsys):
    assert main(["verify", "--budget", "0", "--out", ""]) == 2
    assert "budget" in capsys.readouterr().err


def test_interval_rules_cover_every_opcode_of_the_closed_loop(checker):
    """The instruction lists the verifier runs at 113 bits (and could bound) use only opcodes with
    rules: the controller, the plant, omega_d' along the closed loop and the yaw extension."""
    from tpv_sym.verify.interval import Program

    c = checker.ctx
    exprs = [ca.densify(ca.vec(v)) for v in c.e.values() if isinstance(v, ca.SX)]
    f = ca.Function("all", c.inputs, [ca.vertcat(*exprs), c.x_dot, c.D(c.e["omega_d"])])
    assert Program(f).code                      # raises UnsupportedOp on an opcode without a rule
