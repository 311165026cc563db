"""The verifier against an adversary: wrong claims and mutated laws that it must never certify.

Each case is a false claim (or a claim about a law that no longer has the property) built to slip
through one of the checks: a NaN at 113 bits, a real excess hidden behind a worse rounding-only
one, a residual small only relative to the largest sample, a tolerance or box that decides
nothing, a box proof made on a copy of the law instead of the law, a degenerate parameter set.
The table of these mutations is in tpv_sym/verify/README.md."""
import casadi as ca
import numpy as np
import pytest

from tpv_sym.errors import ParameterError
from tpv_sym.layout import PAR, XC
from tpv_sym.params.core import Params
from tpv_sym.verify import statuses, witness
from tpv_sym.verify.core import Checker, Context, Sampler
from tpv_sym.verify.interval import mp_residual


@pytest.fixture(scope="module")
def ctx():
    return Context()


@pytest.fixture(scope="module")
def both(ctx):
    return Checker(ctx, Sampler(ctx.params, 60, seed=1), method="both", budget=20)


def _nan_at_113_bits(c):
    """NaN in floating point and at 113 bits at every sample: b_hat is 0 there, and 0 log 0 is NaN."""
    bh = c.c["b_hat"][0]
    return bh * ca.log(bh)


def test_a_nan_at_113_bits_is_no_evidence(ctx, both):
    junk, zero = _nan_at_113_bits(ctx), 0 * ctx.x[0]
    e = both.identity("t", "1 == 2", 1 + junk, 2 + zero)
    assert e.method == "mp-identity" and e.status == "violated"
    e = both.inequality("t", "1 <= 0", 1 + junk, zero)
    assert e.status == "violated" and e.witness is not None
    assert mp_residual(ctx.inputs, both.sampler.values, 1 + junk, 1 + zero, [0]) == float("inf")


def test_a_real_excess_behind_a_rounding_only_one_is_found(ctx, both):
    """The worst float excess is rounding (an exact 0 computed with O(1) error); a real excess of
    1e-6 elsewhere must still be found, and without it the claim holds."""
    p0 = ctx.x[0]
    noise = (p0 * 1e8 + 1) ** 2 - p0 ** 2 * 1e16 - 2e8 * p0 - 1
    real = 1e-6 * ca.fmax(ctx.x[1] - 5, 0)
    e = both.inequality("t", "noise + real <= 0", noise + real, 0 * p0)
    assert e.status == "violated" and e.witness["lhs_mp"] > e.witness["rhs_mp"]
    e = both.inequality("t", "noise <= 0", noise, 0 * p0)
    assert e.status == "holds" and "vanishes at 113 bits" in e.note


def test_a_real_identity_residual_behind_rounding_only_ones_is_found(ctx, both):
    """An identity whose float residual is rounding at the worst points (an exact 0 computed with O(100) error
    at every sample) and real (1e-3 (v_x - 5)) at ten others: the 113-bit evaluation re-checked only the 4
    worst float points, found 0 there and certified it (mp-identity, holds).  Every sample beyond rounding
    in floating point must now vanish at 113 bits; without the real part it holds."""
    p0 = ctx.x[0]
    noise = (p0 * 1e8 + 1) ** 2 - p0 ** 2 * 1e16 - 2e8 * p0 - 1
    real = 1e-3 * ca.fmax(ctx.x[4] - 5, 0) + 1e-3 * ca.fmax(ctx.x[3] - 5, 0)
    e = both.identity("t", "noise + real == 0", noise + real, 0 * p0)
    assert e.method == "mp-identity" and e.status == "violated", e.note
    assert abs(e.witness["lhs_mp"] - e.witness["rhs_mp"]) > 1e-6       # the witness is a real point, not rounding
    e = both.identity("t", "noise == 0", noise, 0 * p0)
    assert e.method == "mp-identity" and e.status == "holds", e.note


def test_a_printed_form_holds_only_pointwise(ctx, both):
    """A printed form off by 1e-3 in a component of size 1, while another component reaches 1e7:
    small relative to the largest value over all samples, not at each sample."""
    v = ctx.e["v_tilde"]
    lhs = ca.vertcat(1e6 * v[0], v[1])
    e = both.misprint("t", "", lhs, ca.vertcat(1e6 * v[0], v[1] + 1e-3), lhs, "")
    assert e.status == "misprint"         # far from rounding at one sample, the corrected form exact: not "holds"
    assert both.misprint("t", "", lhs, lhs, lhs, "").status == "holds"


@pytest.mark.parametrize("tol", [float("nan"), float("inf")])
def test_a_tolerance_that_decides_nothing_is_refused(both, tol):
    x = ca.SX.sym("x")
    with pytest.raises(ParameterError, match="tol"):
        both.proof("t", "x <= 0", x, 0, [x], [(0, 1)], tol=tol)


@pytest.mark.parametrize("box", [[(1.0, 0.0)], [(0.0, float("nan"))], [(0.0, 1.0), (0.0, 1.0)]])
def test_a_box_that_is_not_one_interval_per_variable_is_refused(both, box):
    x = ca.SX.sym("x")
    with pytest.raises(ParameterError, match="box"):
        both.proof("t", "x <= 0", x, 0, [x], box)


@pytest.mark.parametrize("method", ["interval", "both", "sample"])
def test_a_box_excluded_whole_proves_nothing(ctx, method):
    x = ca.SX.sym("x")
    ck = Checker(ctx, Sampler(ctx.params, 30, seed=1), method=method, budget=5)
    e = ck.proof("t", "x <= 0", x, 0, [x], [(0, 1)], exclude=[[(-1, 2)]])
    assert e.status == "not checkable"


def _with_law(ctx, component, sym, value):
    """The context's xc_dot with one parameter replaced in one component (a mutated law)."""
    xd = ctx.e["xc_dot"]
    return ca.vertcat(*[ca.substitute(xd[i], sym, value) if i == XC.index(component) else xd[i]
                        for i in range(xd.numel())])


def test_the_kappa1_floor_box_is_proved_on_the_law_itself(ctx, both):
    """The box entry reads the law's kappa1': with the leak's sign flipped or the leak halved the
    floor no longer holds, and the entry says so (a box proof of a copy would still hold)."""
    from tpv_sym.verify.variants import kappa1_floor_box
    assert kappa1_floor_box(both).status == "holds"
    leak = ctx.par[PAR.index("kappa1_leak")]
    for wrong in (-leak, 0.5 * leak):
        e = kappa1_floor_box(both, law=_with_law(ctx, "kappa1", leak, wrong))
        assert e.method == "interval-proof" and e.status == "violated", e.note
    e = kappa1_floor_box(both, law=_with_law(ctx, "kappa1", leak, leak * (1 + ctx.x[10])))     # depends on omega
    assert e.status == "not checkable"


def test_a_printed_inequality_undefined_at_the_explicit_points_fails_there(ctx, both):
    """NaN at the explicit points (b = 0 there, b^2 log b^2), finite at the samples: the points count."""
    pts = witness.yaw_error_points(ctx, np.linspace(0.1, 3, 5))
    b2 = ctx.b[0] ** 2
    zero = 0 * ctx.x[0]
    corrected = both.inequality("c", "0 <= 1", zero, zero + 1)
    e = both.misprint_inequality("t", "", 1e-3 * b2 * ca.log(b2), zero + 1, corrected, pts, "the yaw-error points")
    assert e.status == "misprint" and e.witness["at"] == "the yaw-error points"


@pytest.mark.parametrize("bad", [{"k1": float("nan")}, {"sigma1": 0.0}, {"lambda1": -1.0}])
def test_a_degenerate_parameter_set_is_refused(bad):
    with pytest.raises(ParameterError, match=next(iter(bad))):
        Context(Params(nu_eps=0.0, **bad))


def test_mutated_leaks_fail_their_sampled_entries(ctx):
    from tpv_sym.verify import variants
    ck = Checker(ctx, Sampler(ctx.params, 150, seed=0), method="sample")
    par = lambda n: ctx.par[PAR.index(n)]      # noqa: E731
    cases = (("mu1_hat", par("mu1_leak"), 2 * par("mu1_leak"), "36-37 (variant mu1_leak)"),
             ("kappa2", par("kappa2_leak"), -par("kappa2_leak"), "31 (variant kappa2_leak)"),
             ("kappa1", par("kappa1_leak"), -par("kappa1_leak"), "17 (variant kappa1_leak)"),
             ("kappa1", par("kappa1_leak"), 0.5 * par("kappa1_leak"), "13, 17 (variant kappa1_leak)"))
    original = ctx.e["xc_dot"]
    for component, sym, wrong, eq in cases:
        ctx.e["xc_dot"] = _with_law(ctx, component, sym, wrong)
        try:
            got = next(e for e in variants.entries(ck) if e.equation == eq)
        finally:
            ctx.e["xc_dot"] = original
        assert got.status == "violated", eq
    st = statuses(ck, groups=(variants,))
    assert all(st[c[3]] == "holds" for c in cases)


def test_a_supervisor_law_wider_than_its_claim_fails(ctx, monkeypatch):
    import tpv_sym.model.supervisor as law
    from tpv_sym.verify import supervisor
    monkeypatch.setattr(law, "U_LIMIT", 1.01 * law.U_LIMIT)      # the law's clamp; the claim keeps its own
    claim, lhs, rhs, variables, box, tol, _ = supervisor.claims(ctx.params)["supervisor (anti-windup, u of 10-11)"]
    ck = Checker(ctx, Sampler(ctx.params, 30, seed=0), method="interval", budget=20)
    e = ck.proof("t", claim, lhs, rhs, variables, box, tol=tol)
    assert e.status == "violated" and e.certificate["status"] == "counterexample"


def test_a_claim_with_no_component_or_mismatched_sides_is_refused(ctx, both):
    """An empty slice holds vacuously (symbolically, and at no sample); a vector side against a
    shorter one was compared at 113 bits entry by entry, the first entries only."""
    v = ctx.e["v_tilde"]
    x = ca.SX.sym("x")
    for check in (lambda: both.identity("t", "", v[3:3], 2 * v[3:3]), lambda: both.inequality("t", "", v[3:3], -1),
                  lambda: both.misprint("t", "", v[3:3], v[3:3], v[3:3], ""),
                  lambda: both.inequality("t", "", v, v[0:2]),
                  lambda: both.proof("t", "", ca.SX(0, 1), 0, [x], [(0, 1)])):
        with pytest.raises(ParameterError, match="one length"):
            check()
    e = both.identity("t", "v_tilde = v_tilde_x (all three)", v, v[0])
    assert e.status == "violated"
    assert both.identity("t", "", v - v[0], v - v[0]).status == "holds"


@pytest.mark.parametrize("n", [0, -3, 2.5])
def test_no_sample_is_no_evidence(ctx, n):
    with pytest.raises(ParameterError, match="samples"):
        Sampler(ctx.params, n)


def test_a_conclusion_does_not_outlive_its_premises(ctx):
    """'Thm 1 (variant ...)' rest on the leak, projection and dead-zone entries: with a mutated law
    that breaks one of them they are no longer 'holds'."""
    from tpv_sym.verify import variants
    ck = Checker(ctx, Sampler(ctx.params, 150, seed=0), method="sample")
    good = statuses(ck, groups=(variants,))
    assert good["Thm 1 (variant)"] == good["Thm 1 (variant projections, dead-zones)"] == "holds"
    leak = ctx.par[PAR.index("mu1_leak")]
    original = ctx.e["xc_dot"]
    ctx.e["xc_dot"] = _with_law(ctx, "mu1_hat", leak, 2 * leak)
    try:
        bad = {e.equation: e for e in variants.entries(ck)}
    finally:
        ctx.e["xc_dot"] = original
    assert bad["Thm 1 (variant)"].status == "not checkable" and "36-37" in bad["Thm 1 (variant)"].note
    par = ctx.par
    wrong = ca.substitute(ctx.e["xc_dot"], par[PAR.index("mu1_hat_bound")], 0)          # no projection
    concl = [e for e in variants.bounded_estimates(ck, law=wrong) if e.equation.startswith("Thm 1")]
    assert [e.status for e in concl] == ["not checkable"]


def _mutated_loop(name, factor):
    return Context().mutate_law(name, factor)


def test_the_attitude_bound_is_tried_beyond_the_samples():
    """kq of the torque (44) with its sign flipped: V_R' gains 2 kq q_tilde^T Omega, which the samples'
    slack (omega_d terms) hides at 1000 samples; at the yaw-error points (omega_d = 0, Omega = c1 q_tilde)
    it fails.  The law itself holds there."""
    from tpv_sym.verify import attitude
    for c, want in ((Context(), "holds"), (_mutated_loop("kq", -1.0), "violated")):
        ck = Checker(c, Sampler(c.params, 200, seed=0), method="both", budget=20)
        got = {e.equation: e for e in attitude.entries(ck) if e.equation.startswith("48-52")}
        assert len(got) == 3 and all(e.status == want for e in got.values()), {k: e.status for k, e in got.items()}
    assert got["48-52"].witness["at"] == witness.ATTITUDE_POINTS


def test_the_hold_thrust_bound_covers_the_switch(ctx, monkeypatch):
    """The bound is attained at theta_hat = THETA_MIN theta0: a law that uses theta_hat down to 0.9 of
    that exceeds it, and the entry must see it (its box once started at twice the switch)."""
    import tpv_sym.model.supervisor as law
    from tpv_sym.verify import supervisor
    key = "supervisor (hold thrust, bound)"
    ck = Checker(ctx, Sampler(ctx.params, 1000, seed=0), method="both", budget=20)
    claim, lhs, rhs, variables, box, tol, _ = supervisor.claims(ctx.params)[key]
    assert ck.proof(key, claim, lhs, rhs, variables, box, tol=tol, max_boxes=500).status == "holds"
    monkeypatch.setattr(law, "THETA_MIN", 0.9 * law.THETA_MIN)
    claim, lhs, rhs, variables, box, tol, _ = supervisor.claims(ctx.params)[key]
    assert ck.proof(key, claim, lhs, rhs, variables, box, tol=tol, max_boxes=500).status == "violated"


def test_the_theta_rate_is_checked_against_the_printed_38():
    """Entry '38' compared D(theta_tilde^2/(2 lambda_theta)) with the law's own rate: a chain rule that
    holds for any law.  With lambda_theta doubled (or its sign flipped) in the law it must fail."""
    from tpv_sym.verify import translational
    for c, want in ((Context(), "holds"), (_mutated_loop("lambda_theta", 2.0), "violated"),
                    (_mutated_loop("lambda_theta", -1.0), "violated")):
        ck = Checker(c, Sampler(c.params, 60, seed=0), method="both", budget=20)
        e = next(e for e in translational.entries(ck) if e.equation == "38")
        assert e.status == want, (want, e.note)


def test_a_claim_undefined_along_the_witness_family_fails_there(ctx, both):
    """beyond_samples: finite at the samples, NaN along the s2 family (b = 0 there, b^2 log b^2)."""
    b2 = ctx.b[0] ** 2
    lhs, rhs = 1e-3 * b2 * ca.log(b2), 0 * ctx.x[0] + 1
    e = both.inequality("t", "", lhs, rhs)
    assert e.status == "holds"
    e = both.beyond_samples(e, lhs, rhs, lambda r: witness.s2_family(ctx, r), "the s2 family")
    assert e.status == "violated" and e.witness["family"] == "the s2 family"


# ---- (48)-(52) with the yaw-axis gains: the printed form for scalar gains, the per-axis form for the parameters'
YAW = dict(nu_eps=0.0, c1_yaw_ratio=0.1, c2_yaw_ratio=1.03)     # the noise rule's ratios on RotorPy's Hummingbird


def _attitude_statuses(params, mutation=None):
    """The statuses of attitude.py's entries (up to the per-axis one where it is); ``mutation``: (gain, factor)
    or a list."""
    from tpv_sym.verify import attitude
    c = Context(params)
    for m in ([mutation] if isinstance(mutation, tuple) else mutation or []):
        c.mutate_law(*m)
    return statuses(Checker(c, Sampler(c.params, 60, seed=0)), groups=(attitude,), until="48-52 (per-axis gains)")


def test_52_with_per_axis_gains_holds_in_its_own_form_and_as_printed_for_scalar_gains():
    """C1 = c1 diag(1, 1, 0.1): V_R' <= -c2 ||Omega||^2 - c1 kq ||q_tilde||^2 is false for that law (the
    verifier reported 48-52 and 50 violated); the printed claims are checked for the paper's scalar
    gains, and V_R' <= -Omega^T C2 Omega - kq q_tilde^T C1 q_tilde for the parameters' own."""
    st = _attitude_statuses(Params(**YAW))
    assert st["48-52"] == "holds" and st["50"] == "misprint"
    assert st["48-52 (per-axis gains)"] == "holds"
    assert "48-52 (per-axis gains)" not in _attitude_statuses(Params(nu_eps=0.0))     # the paper's law: as before


@pytest.mark.parametrize("mutation, refused", [(("c2_yaw_ratio", 0.5), ["48-52 (per-axis gains)"]),
                                               (("kq", -1.0), ["48-52", "48-52 (per-axis gains)"]),
                                               (("c2", 0.5), ["48-52", "48-52 (per-axis gains)"])])
def test_a_mutated_law_with_per_axis_gains_is_refused(mutation, refused):
    st = _attitude_statuses(Params(**YAW), mutation)
    assert all(st[k] == "violated" for k in refused), st


def test_a_law_halving_c2_on_the_tilt_axes_only_is_refused():
    """c2 halved and c2_yaw_ratio doubled in the law: body z keeps its damping, the tilt axes lose half.
    The samples' slack ((48)-(49) bound the omega terms by norms, a margin far above c2 ||Omega||^2 / 2)
    and the yaw-error points (no slack, but Omega on body z only) certified it; the tilt-error points
    (witness.tilt_error_points: at rest, omega_d = omega_d' = 0, q_tilde horizontal) have no slack on x, y."""
    st = _attitude_statuses(Params(**YAW), [("c2", 0.5), ("c2_yaw_ratio", 2.0)])
    assert st["48-52"] == st["48-52 (per-axis gains)"] == "violated", st


def test_the_tilt_error_points_have_no_slack():
    """At the tilt-error points V_R' = -Omega^T C2 Omega - kq q_tilde^T C1 q_tilde exactly (the claim of
    (52) holds with equality), with ||b|| < um1 and q_tilde horizontal."""
    c = Context(Params(**YAW))
    pts = witness.tilt_error_points(c)
    assert pts.refused is None and pts.n == 9
    qt, Om, b = pts.evaluate(c, [c.e["Q_tilde"][0:3], c.e["Omega"], c.b])
    assert np.all(np.linalg.norm(b, axis=1) < c.params.um1) and np.allclose(qt[:, 2], 0) and np.all(np.abs(Om) < 1)
    assert np.linalg.norm(qt[:, 0:2], axis=1).min() > 0.01


BOUNDED = dict(nu_eps=0.0, mu1_hat_bound=2.0, vartheta1_hat_bound=0.3, vartheta2_hat_bound=0.7, lambda_b=0.5,
               b_hat_bound=0.8)


def test_the_sampler_draws_the_projected_estimates_inside_their_sets():
    """mu1_hat, vartheta_i_hat in [0, bound] where the variant projects them (the paper's draws, scaled), b_hat
    in the disc ||b_hat|| <= 1.1 b_hat_bound under the integral action; the paper's law's draws unchanged.  Rows
    5 mod 6 put every projected estimate at an edge of its projection instead (B or B + eps)."""
    xc, xc0 = Sampler(Params(**BOUNDED), 300, 0).values[1], Sampler(Params(nu_eps=0.0), 300, 0).values[1]
    edge = np.arange(300) % 6 == 5
    for name, top in (("mu1_hat", 50.0), ("vartheta1_hat", 5.0), ("vartheta2_hat", 5.0)):
        i, bound = XC.index(name), BOUNDED[f"{name}_bound"]
        assert 0 <= xc[:, i].min() and xc[:, i].max() <= bound and xc0[~edge, i].max() > 0.9 * top
        np.testing.assert_allclose(xc[~edge, i], xc0[~edge, i] * bound / top)
        near = np.minimum(np.abs(xc[edge, i] - bound), np.abs(xc[edge, i] - bound / 1.1)) / bound
        assert near.max() <= 1e-3 and np.mean(near == 0) > 0.1 and np.any(xc[edge, i] > bound / 1.1)
    bh, bh0 = xc[:, XC.slice("b_hat")], xc0[:, XC.slice("b_hat")]
    r = np.linalg.norm(bh, axis=1)
    assert np.all(bh0 == 0) and np.all(bh[:, 2] == 0) and r.max() <= 1.1 * 0.8 * (1 + 1e-12) and r.max() > 0.8
    assert np.all(np.minimum(np.abs(r[edge] - 0.88), np.abs(r[edge] - 0.8)) <= 1e-3 * 0.88)
    th = np.abs(xc[edge, XC.index("theta_bar_hat")])
    B, eps = Params().proj_B, Params().proj_eps
    assert np.all(np.minimum(np.abs(th - B), np.abs(th - B - eps)) <= 1e-3 * (B + eps)) and th.max() <= B + eps
    others = [j for j in range(xc.shape[1]) if j not in (XC.index("mu1_hat"), XC.index("vartheta1_hat"),
                                                         XC.index("vartheta2_hat"), *range(XC.slice("u").start, XC.slice("u").stop))
              and j not in range(XC.slice("b_hat").start, XC.slice("b_hat").stop)]
    np.testing.assert_array_equal(xc[~edge][:, others], xc0[~edge][:, others])


def test_the_sampler_draws_points_near_the_targets():
    """Near s2 = 0 (rows 1 mod 6: ||s2|| from 1e-6, or in Phi2's layer), Omega = 0 (rows 4 mod 6) and all of s1,
    s2, Omega at once (rows 0 mod 12), with the law's own f_d and Omega; the near-s1 rows (0 mod 3) also reach
    into Phi1's layer (||s1|| ~ kappa1 sigma1).  Before, no sample had ||s2|| or ||Omega|| below 0.1."""
    c = Context()
    s = Sampler(c.params, 600, 0)
    s1, s2, Om = (np.linalg.norm(v, axis=1) for v in s.evaluate(c, [c.e["s1"], c.e["s2"], c.e["Omega"]]))
    i = np.arange(600)
    assert np.mean(s2[i % 6 == 1] < 1e-2) > 0.5 and s2.min() < 1e-5
    assert np.mean(Om[i % 6 == 4] < 1e-2) > 0.5 and Om.min() < 1e-5
    both = (i % 12 == 0) & (s2 < 1e-2) & (Om < 1e-2) & (s1 < 1e-2)
    assert np.count_nonzero(both) >= 10
    layer = s1 / (s.values[1][:, XC.index("kappa1")] * c.params.sigma1)
    assert np.count_nonzero((i % 3 == 0) & (layer > 0.5) & (layer < 2)) >= 10


@pytest.mark.parametrize("variant", [dict(Omega_dead_zone=1.0), dict(vartheta1_hat_bound=0.2)])
def test_a_variant_breaking_52_is_refused_at_states_the_law_reaches(variant):
    """A dead-zone on (46)-(47), or a projection of vartheta1_hat whose bound is below the disturbance, breaks
    the cancellation of vartheta_tilde in V_R' (the README's table of the derivation's variants).  The
    verifier said so only at samples with vartheta_hat beyond its projection bound, states the law never
    reaches; now the estimates are drawn inside their sets, and the refusal is at the attitude-error points
    or a sample (d along Omega: (48)'s vartheta1 = ||d|| attained; vartheta_hat in its projection band)."""
    from tpv_sym.verify import attitude
    c = Context(Params(**{**YAW, **variant}))
    ck = Checker(c, Sampler(c.params, 60, seed=0))
    got = {e.equation: e for e in attitude.entries(ck) if e.equation.startswith("48-52")}
    for e in got.values():
        assert e.status == "violated", (e.equation, e.note)
        xc = np.asarray(e.witness["point"]["xc"])          # a sample or an attitude-error point: inside the sets
        for name in ("vartheta1_hat", "vartheta2_hat"):
            bound = getattr(c.params, f"{name}_bound")
            assert 0 <= xc[XC.index(name)] <= (bound if bound > 0 else 5.0)


# ---- a witness family built for other gains than the law's: a verdict with a reason, never a traceback
@pytest.mark.parametrize("gain", ["c1", "c1_yaw_ratio"])
def test_the_attitude_error_points_refuse_a_law_with_other_gains(gain):
    c = Context(Params(**YAW)).mutate_law(gain, 1.1)
    pts = witness.attitude_error_points(c)           # an AssertionError before
    assert "left their construction" in pts.refused
    ck = Checker(c, Sampler(c.params, 60, seed=0))
    true_claim = ck.inequality("t", "", 0 * c.x[0], 0 * c.x[0] + 1, points=pts, label="the points")
    assert true_claim.status == "not checkable" and "left their construction" in true_claim.note
    st = _attitude_statuses(Params(**YAW), (gain, 1.1))
    assert st["48-52 (per-axis gains)"] in ("violated", "not checkable"), st


def test_the_s2_family_refuses_a_law_with_other_gains():
    """k1 x 1.1 in the law: the s2 family (built with the parameters' k1) is not on the sliding surface;
    the groups that use it finish, the entries it cannot serve say why."""
    from tpv_sym.verify import steps, translational
    c = Context().mutate_law("k1", 1.1)
    assert "left its construction" in witness.s2_family(c, [1.0, 10.0]).refused
    ck = Checker(c, Sampler(c.params, 60, seed=0))
    got = [e for g in (translational, steps) for e in g.entries(ck)]
    said = [e for e in got if "left its construction" in e.note]
    assert {e.equation for e in said} >= {"33", "34", "39"}
    assert said and all(e.status in ("violated", "not checkable") for e in said)


def test_verify_on_a_law_the_families_refuse_exits_0_without_a_traceback(monkeypatch, capsys, tmp_path):
    """The CLI's report on such a law: written, exit 0 (EXIT_OK, as for any report), no internal error (70)."""
    import tpv_sym.verify as verify
    from tpv_sym.cli.app import main
    monkeypatch.setattr(verify, "Context", lambda params=None: Context(params).mutate_law("c1", 1.1))
    rc = main(["verify", "--samples", "20", "--quiet", "--out", str(tmp_path / "r.json")])
    err = capsys.readouterr().err
    assert rc == 0 and "internal error" not in err and "Traceback" not in err, err
    meta, entries = verify.load_json(tmp_path / "r.json")
    assert any("left their construction" in e.note for e in entries)


# ---- theta_clip: the entries read the law's own sampled step, not a copy of the clip
def _theta_clip_statuses(c):
    from tpv_sym.verify import projection
    got = statuses(Checker(c, Sampler(c.params, 100, seed=0)), groups=(projection,))
    return {k: v for k, v in got.items() if "theta_clip" in k}


def test_the_theta_clip_entries_read_the_laws_sampled_step(monkeypatch):
    """theta_clip's sign flipped in the law (the clip off while the parameters say on), or the sampled step
    clipping to 1.5 (B + eps): the entry p1 held (it checked projection.clip_to_band itself); it is now
    made on the law's sampled step (Context.sampled_step) and fails."""
    import tpv_sym.model.sampled as sampled
    key = "6-8 p1, 38 (variant theta_clip)"
    assert _theta_clip_statuses(Context()) == dict.fromkeys(_theta_clip_statuses(Context()), "holds")
    assert _theta_clip_statuses(Context().mutate_law("theta_clip", -1.0))[key] == "violated"
    clip = sampled.clip_to_band
    monkeypatch.setattr(sampled, "clip_to_band", lambda t, B, eps, on: clip(t, 1.5 * B, 1.5 * eps, on))
    assert _theta_clip_statuses(Context())[key] == "violated"


@pytest.mark.parametrize("leak, eq", [("vartheta1_leak", "50, 46 (variant vartheta1_leak)"),
                                      ("vartheta2_leak", "50, 47 (variant vartheta2_leak)"),
                                      ("mu1_leak", "36-37 (variant mu1_leak)")])
def test_a_leak_10_percent_too_strong_is_refused(leak, eq):
    """The bound leak (true - hat) hat <= leak true^2/4 is attained only at true = 2 hat, a thin set of the
    samples.  The sampler drew vartheta1_hat in [0, 5] beyond its projection bound, which put enough samples
    near it; drawn inside its set [0, 0.2] (true in [0, 20]) none are, and a vartheta1 leak 1.1x in the law
    held.  The entry now also checks at true = 2 hat, whatever the draws."""
    import sys
    from tpv_sym.verify import variants
    sys.path.insert(0, str(__import__("pathlib").Path(__file__).parents[1] / "examples"))
    from verify_mutations import variant_law
    c = Context(variant_law()).mutate_law(leak, 1.1)
    ck = Checker(c, Sampler(c.params, 200, seed=0))
    assert next(e for e in variants.entries(ck) if e.equation == eq).status == "violated"


@pytest.mark.parametrize("mutation", [("b_hat_bound", 1.1), ("lambda_b", -1.0)])
def test_a_law_letting_b_hat_leave_its_disc_is_refused(mutation):
    """The sampler draws b_hat in the disc ||b_hat|| <= 1.1 b_hat_bound of its projection; a law projecting onto
    a disc 10 % wider (or integrating the wrong way) leaves it.  No entry stated the disc: the integral
    action's Lyapunov entry holds for the wider disc too (Lemma 1 p2 for ||b|| <= b_hat_bound)."""
    from tpv_sym.verify import projection
    key = "6-8 p1, 15 (variant lambda_b)"
    for c, want in ((Context(), "holds"), (Context().mutate_law(*mutation), "violated")):
        assert statuses(Checker(c, Sampler(c.params, 100, seed=0)), groups=(projection,))[key] == want


@pytest.mark.parametrize("factor", [0.0, 0.5])
def test_a_law_leaving_38_ungated_under_the_integral_gate_is_refused(factor):
    """The gated integral action's complete argument (V1 = Gamma(V1T) + ... + theta_tilde^2/(2 lambda_theta)
    + ||b_c - b_hat||^2/(2 lambda_b)) needs (38) gated by the same rho: a law flying the paper's (38) under
    the gate (theta_gate 0), or half-gated, keeps (rho - 1) theta_tilde Upsilon in V1', which the entry on
    V1' refuses, and the conclusion resting on it is left unsupported.  The gated law itself holds."""
    from tpv_sym.verify import variants
    eqs = ("21, 38 (variant lambda_b, b_hat_gate, theta_gate)", "Thm 1 (variant lambda_b, b_hat_gate, theta_gate)")
    for c, want in ((Context(), ("holds", "holds")), (Context().mutate_law("theta_gate", factor),
                                                      ("violated", "not checkable"))):
        ck = Checker(c, Sampler(c.params, 100, seed=0), method="sample")
        got = statuses(ck, groups=(variants.complete_gate,))
        assert (got[eqs[0]], got[eqs[1]]) == want


def test_a_law_gating_38_by_another_rho_is_refused():
    """(38) gated by a gate of another radius than b_hat's (the claim's Gamma has r = b_hat_gate) is refused:
    the law's b_hat_gate scaled by 2 changes both rates' rho, and neither cross term cancels then."""
    from tpv_sym.verify import variants
    c = Context().mutate_law("b_hat_gate", 2.0)
    ck = Checker(c, Sampler(c.params, 100, seed=0), method="sample")
    got = statuses(ck, groups=(variants.complete_gate,))
    assert got["21, 38 (variant lambda_b, b_hat_gate, theta_gate)"] == "violated"


# RotorPy's crazyflie_params (tests/test_variants.py has the same dict): for_vehicle's default flies b_hat gated
CRAZYFLIE = {"mass": 0.03, "Ixx": 1.43e-5, "Iyy": 1.43e-5, "Izz": 2.89e-5, "num_rotors": 4, "k_eta": 2.3e-08,
             "rotor_speed_max": 2500, "tau_m": 0.072}


def _own_gate(params):
    from tpv_sym.verify import variants
    c = Context(params)
    return variants.own_gate(Checker(c, Sampler(c.params, 100, seed=0), method="sample"))


def test_verify_params_reports_the_given_laws_own_gate():
    """The gate entries above substitute their own lambda_b, r and theta_gate = 1; the entry of --params evaluates
    the checked parameters' own law: the paper's (no integral action) holds, for_vehicle's default (b_hat gated,
    (38) ungated: theta_gate = 0) is refused with the uncancelled (rho - 1) theta_tilde Upsilon named, and the same
    vehicle with theta_gate = True holds.  The gate entries hold for all three (they are not about the law flown)."""
    from tpv_sym.integrations.rotorpy import vehicle_params
    from tpv_sym.verify import variants
    default = vehicle_params(CRAZYFLIE, 500.0)
    gated = vehicle_params(CRAZYFLIE, 500.0, theta_gate=True)
    assert (default.theta_gate, gated.theta_gate) == (0.0, 1.0) and default.lambda_b > 0 < default.b_hat_gate
    got = {name: _own_gate(p) for name, p in (("paper", Params()), ("default", default), ("gated", gated))}
    assert {k: e.status for k, e in got.items()} == {"paper": "holds", "default": "violated", "gated": "holds"}
    assert got["default"].equation == variants.OWN_GATE
    assert "(rho - 1) theta_tilde Upsilon is left uncancelled" in got["default"].note
    assert "theta_gate = 0," in got["default"].claim and "theta_gate = 1," in got["gated"].claim
    # the entry is in the report of run() for the given parameters
    c = Context(default)
    assert statuses(Checker(c, Sampler(c.params, 60, seed=0)), groups=("variants",))[variants.OWN_GATE] == "violated"


def test_the_own_gate_entry_refuses_a_mutated_law():
    """The entry reads the law, not the parameters' names: the gated vehicle's law flying (38) half-gated (a
    mutation of the law, the parameters unchanged) or with another gate radius is refused."""
    from tpv_sym.integrations.rotorpy import vehicle_params
    from tpv_sym.verify import variants
    gated = vehicle_params(CRAZYFLIE, 500.0, theta_gate=True)
    for name, factor in (("theta_gate", 0.5), ("b_hat_gate", 2.0)):
        c = Context(gated).mutate_law(name, factor)
        assert variants.own_gate(Checker(c, Sampler(c.params, 100, seed=0), method="sample")).status == "violated"


def _until(ck, group, last):
    """The statuses of a group's entries up to the entry ``last`` (the generators are lazy: the rest is not built)."""
    out = statuses(ck, groups=(group,), until=last)
    assert last in out, f"no entry {last!r}"
    return out


# ---- kappa_i on the set the law reaches, (0, kappa_i(0)]: a false claim hiding near kappa -> 0
def test_the_sampler_draws_kappa_in_its_reachable_set():
    """(17), (31) only decrease kappa_i from kappa_i(0), down to 0: the draws lie in (0, kappa_i(0)], reach
    both ends (kappa_i(0) and KAPPA_LOW kappa_i(0)) and a decade below 0.01 kappa_i(0), where the sampler's
    [0.01, 2] never went (and [kappa(0), 2] is not reachable)."""
    from tpv_sym.verify.core import KAPPA_LOW
    p = Params(nu_eps=0.0)
    s = Sampler(p, 400, 0)
    for name, k0 in (("kappa1", p.kappa1_0), ("kappa2", p.kappa2_0)):
        k = s.values[1][:, XC.index(name)]
        assert k.max() == k0 and k.min() == KAPPA_LOW * k0 and np.all(k > 0)
        assert np.mean(k < 1e-3 * k0) > 0.1 and np.mean(k > 0.5 * k0) > 0.3
    np.testing.assert_allclose(s.kappa_min, KAPPA_LOW * np.array([p.kappa1_0, p.kappa2_0]))


def test_a_law_flooring_the_layer_of_phi1_is_refused_near_kappa_0(monkeypatch):
    """Phi1 (16) with its layer width kappa1 sigma1 floored at 1e-4 (the width at kappa1 = 0.01, a plausible
    guard against kappa1 -> 0): the law is the paper's on kappa1 >= 0.01, where the sampler drew, so "15-17"
    and "16-17" held; below, (15)-(17)'s -tanh(s1)^T Phi1 + kappa1 kappa1'/lambda1 <= -um1 ||tanh s1|| fails
    for ||tanh s1|| ~ 1e-4, and the printed (16) differs from the law."""
    import tpv_sym.model.translational as law
    from tpv_sym.verify import steps, translational

    def floored(s1_, kappa1, P):
        th = ca.tanh(s1_)
        return P["um1"] * th / ca.sqrt(ca.dot(th, th) + ca.fmax(kappa1 * P["sigma1"], 1e-4) ** 2)

    def statuses():
        c = Context()
        ck = Checker(c, Sampler(c.params, 120, seed=0))
        got = _until(ck, translational, "15-17") | _until(ck, steps.translational, "16-17")
        return got["15-17"], got["16-17"]
    assert statuses() == ("holds", "holds")
    monkeypatch.setattr(law, "Phi1", floored)
    assert statuses() == ("violated", "violated")


# ---- (43)-(47) with the per-axis gains C1 = c1 diag(1, 1, r1), C2 = c2 diag(1, 1, r2)
def _axis_law(c1_axes, c2_axes):
    """model.attitude.attitude_law with the ratios put on other axes or gains: (c1_axes, c2_axes)(P) give the
    diagonals of C1/c1 and C2/c2 (the paper's rates (46)-(47) on the mutated Omega)."""
    from tpv_sym.model import attitude as att
    orig = att.attitude_law

    def law(Q, omega, Q_d, omega_d, v1, v2, P):
        out = orig(Q, omega, Q_d, omega_d, v1, v2, P)
        qt, wt = out["Q_tilde"][0:3], out["omega_tilde"]
        Om = wt + P["c1"] * c1_axes(P) * qt
        nu = att.unit_direction(Om, P["nu_eps"]) * (v1 + v2 * ca.norm_2(wt))
        out.update(Omega=Om, nu=nu, Gamma=-P["c2"] * c2_axes(P) * Om - P["kq"] * qt - nu,
                   vartheta1_hat_dot=P["lambda_vartheta1"] * ca.norm_2(Om),
                   vartheta2_hat_dot=P["lambda_vartheta2"] * ca.norm_2(wt) * ca.norm_2(Om))
        return out
    return law


ON_Z1 = lambda P: ca.vertcat(1, 1, P["c1_yaw_ratio"])      # noqa: E731
ON_Z2 = lambda P: ca.vertcat(1, 1, P["c2_yaw_ratio"])      # noqa: E731
ON_X1 = lambda P: ca.vertcat(P["c1_yaw_ratio"], 1, 1)      # noqa: E731
ON_X2 = lambda P: ca.vertcat(P["c2_yaw_ratio"], 1, 1)      # noqa: E731
NONE = lambda P: ca.DM.ones(3)                              # noqa: E731


@pytest.mark.parametrize("axes", [(ON_Z1, ON_Z2), (ON_X1, ON_X2), (ON_Z1, NONE), (NONE, ON_Z2)],
                         ids=["the law", "ratios on body x", "ratio on c1 only", "ratio on c2 only"])
def test_a_law_with_the_yaw_ratio_on_the_wrong_axis_or_gain_is_refused(monkeypatch, axes):
    """The paper's parameters (ratios 1): entries 43, 44-45 check the law with the ratios at 1 and the
    axis-gain entries bound V_R' with min/max over the axes, so a law putting c1_yaw_ratio, c2_yaw_ratio on
    body x, or on one gain only, held everywhere; '43-47 (per-axis yaw gains)' draws the ratios per sample and
    compares the law and its Lyapunov terms with the matrix gains."""
    import tpv_sym.model.closed_loop as closed_loop
    from tpv_sym.verify import attitude, steps
    monkeypatch.setattr(closed_loop, "attitude_law", _axis_law(*axes))
    c = Context()
    ck = Checker(c, Sampler(c.params, 60, seed=0))
    got = _until(ck, attitude, "48-52 (axis gains 0.6, 0.7)") | _until(ck, steps.attitude, "43-47 (per-axis yaw gains)")
    old = [k for k in got if k in ("43", "44-45", "46-47") or k.startswith("48-52")]
    assert len(old) == 6 and all(got[k] == "holds" for k in old), got
    assert got["43-47 (per-axis yaw gains)"] == ("holds" if axes == (ON_Z1, ON_Z2) else "violated")


# ---- the variants' entries against plausible bugs in the law (examples/verify_law_mutations.py sweeps them)
def _patch_everywhere(monkeypatch, module, name, new):
    """``module.name`` replaced by ``new`` in every tpv_sym module holding the original (the law and the modules
    that imported it)."""
    import sys
    orig = getattr(module, name)
    for m in [m for m in list(sys.modules.values()) if getattr(m, "__name__", "").startswith("tpv_sym")]:
        if getattr(m, name, None) is orig:
            monkeypatch.setattr(m, name, new)


def _variant_statuses(monkeypatch=None, patches=(), mutation=None, samples=100):
    """The statuses of variants.py's entries on the law with every variant on, with ``patches``
    ((module, name, replacement): set in every tpv_sym module holding the original) or a mutate_law."""
    import sys
    from tpv_sym.verify import variants
    sys.path.insert(0, str(__import__("pathlib").Path(__file__).parents[1] / "examples"))
    from verify_mutations import variant_law
    for module, name, new in patches:
        _patch_everywhere(monkeypatch, module, name, new)
    c = Context(variant_law())
    if mutation:
        c.mutate_law(*mutation)
    return statuses(Checker(c, Sampler(c.params, samples, seed=0)), groups=(variants,))


def test_a_vartheta1_leak_of_the_wrong_sign_is_refused():
    """vartheta1_leak x -1 in the law: the leak then adds -leak (true - hat) hat, above leak true^2/4 only where
    the true bound is below about 0.4 hat; the samples draw the true bound in [0, 20] and vartheta1_hat inside
    its projection set [0, 0.2], so at 60 samples none was (at 100 one is: chance), and the entry held.  It is
    now also tried at true = 0."""
    st = _variant_statuses(mutation=("vartheta1_leak", -1.0), samples=60)
    assert st["50, 46 (variant vartheta1_leak)"] == "violated"
    assert st["Thm 1 (variant)"] == "not checkable"


def test_a_dead_zone_on_the_square_of_the_norm_is_refused(monkeypatch):
    """(37)'s dead-zone D(||s2||^2, r) instead of D(||s2||, r): (1 - D) ||s2|| reaches sqrt(r) >> 1.21 r for the
    law's r = 0.05, but only where ||s2|| is near sqrt(r); the samples' ||s2|| is seldom below 1 and the entry's
    radius is drawn up to twice it, where sqrt(r) < 1.21 r.  The small-error points put ||s2|| at the law's radius."""
    import tpv_sym.model.translational as law
    from tpv_sym.model.projection import dead_zone, proj_bounded

    def mu1_hat_dot(s2_, P, mu1_hat=0):
        n2 = ca.norm_2(s2_)
        ups = dead_zone(n2 ** 2, P["s2_dead_zone"]) * n2 - P["mu1_leak"] * mu1_hat
        return P["lambda_mu1"] * proj_bounded(ups, mu1_hat, P["mu1_hat_bound"], P["proj_n"])
    st = _variant_statuses(monkeypatch, [(law, "mu1_hat_dot", mu1_hat_dot)])
    assert st["37 (variant s2_dead_zone)"] == "violated"


def test_a_dead_zone_with_r_for_r_squared_is_refused(monkeypatch):
    """D = u^2/(u^2 + r): equal to the law at r = 1, where the box proof is made, and below it at the samples'
    radii (> 1: a larger r only shrinks (1 - D) x there).  The box proof now rests on an entry checking that D
    depends on x/r only, and the small-error points try the law's own radii."""
    import tpv_sym.model.projection as projection

    def dead_zone(x, r):
        u = ca.fmax(x - r, 0)
        return ca.if_else(r > 0, u ** 2 / (u ** 2 + ca.if_else(r > 0, r, 1)), 1)
    st = _variant_statuses(monkeypatch, [(projection, "dead_zone", dead_zone)])
    assert st["37, 46-47 (variant dead-zones, scale)"] == "violated"
    assert st["37 (variant s2_dead_zone)"] == st["46 (variant Omega_dead_zone)"] == "violated"


def test_the_variant_law_holds_its_variant_entries():
    """Every variants.py entry holds for the law with every variant on, the gated (38)'s too (they check the gate
    with the other variants at 0, whose terms have entries of their own; they failed before for the kappa1 leak's
    term, which left every mutation of the gate unseen on such a law)."""
    st = _variant_statuses()
    assert all(v == "holds" for v in st.values()), {k: v for k, v in st.items() if v != "holds"}


def test_a_heading_wrap_reading_the_twist_about_body_x_is_refused(monkeypatch):
    """extraction.twist_angle about body x (2 atan2(q_x, eta)), a bug in the function the law and the entry both
    imported: "64 (yaw, heading wrap)" compared the law's wrapped reference with that same twist, so it held; it
    now reads the twist about body z itself."""
    import tpv_sym.model.extraction as extraction
    st = _variant_statuses()
    assert st["64 (yaw, heading wrap)"] == "holds"
    st = _variant_statuses(monkeypatch, [(extraction, "twist_angle", lambda Q: 2 * ca.atan2(Q[0], Q[3]))])
    assert st["64 (yaw, heading wrap)"] == "violated"


# ---- mutations living only near the targets s2 = 0, Omega = 0 (the Sampler's rows near them)
def _guard(module, name, value, norm, radius):
    """``module.name`` returning ``value`` (0) where the norm of its argument ``norm`` picks is below ``radius``: a
    plausible guard against 0/0 that changes the law only near its target."""
    orig = getattr(module, name)

    def law(*args):
        out = orig(*args)
        return ca.if_else(ca.norm_2(norm(args)) < radius, value * out, out)
    return orig, law


@pytest.mark.parametrize("case", ["Phi2 0 for ||s2|| < 1e-3", "kappa2' 0 for ||s2|| < 1e-3",
                                  "nu 0 for ||Omega|| < 1e-3"])
def test_a_law_wrong_only_near_its_targets_is_refused(monkeypatch, case):
    """Phi2 (30), kappa2' (31) or nu's direction (45) set to 0 near s2 = 0 or Omega = 0: at the samples ||s2|| and
    ||Omega|| were never below 0.1 (u and omega drawn in boxes), so every entry held; the Sampler's rows near the
    targets (s2, Omega small by the law's own f_d and Omega) refuse each."""
    import tpv_sym.model.attitude as att
    import tpv_sym.model.translational as tr
    from tpv_sym.verify import steps
    module, name, eq = {"Phi2 0 for ||s2|| < 1e-3": (tr, "Phi2", "30-31, 37"),
                        "kappa2' 0 for ||s2|| < 1e-3": (tr, "kappa2_dot", "30-31, 37"),
                        "nu 0 for ||Omega|| < 1e-3": (att, "unit_direction", "44-45")}[case]
    _, law = _guard(module, name, 0, lambda a: a[0], 1e-3)
    _patch_everywhere(monkeypatch, module, name, law)
    c = Context()
    ck = Checker(c, Sampler(c.params, 100, seed=0))
    got = statuses(ck, groups=(steps.translational, steps.attitude), until=eq)
    assert got[eq] == "violated", got


# ---- the gated (38) (variant theta_gate): plausible bugs in the gate of theta_bar_hat' and b_hat'
def _theta_gate_mutations():
    import tpv_sym.model.translational as tr
    from tpv_sym.model.plant import ZHAT
    from tpv_sym.model.projection import proj
    rho = tr.b_hat_gate

    def factor(f):
        return lambda s1_, P: 1 + P["theta_gate"] * (f(rho(s1_, P)) - 1)

    def rate(gated):
        """theta_bar_hat' = lambda_theta [(1 - theta_gate) proj(Upsilon) + theta_gate gated(rho, Upsilon, proj)]."""
        def law(T, s1_, R, th, P):
            ups = -T * ca.dot(ca.tanh(s1_), R.T @ ZHAT)
            pr = lambda u: proj(u, th, P["proj_B"], P["proj_eps"], P["proj_delta"], P["proj_n"])     # noqa: E731
            return P["lambda_theta"] * ((1 - P["theta_gate"]) * pr(ups) + P["theta_gate"] * gated(rho(s1_, P), ups, pr))
        return law

    def b_ungated(s1_, b_hat, P):
        B = P["b_hat_bound"]
        return P["lambda_b"] * proj(tr.HORIZONTAL * ca.tanh(s1_), b_hat, B, B / 10, B / 10, P["proj_n"])

    def rho_v1t(s1_, P):          # r/sqrt(r^2 + V1T): the 2 of 2 V1T lost
        r = P["b_hat_gate"]
        return ca.if_else(r > 0, r / ca.sqrt(r * r + tr.V1T(s1_)), 1.0)
    return {"rho^2 on theta": (tr, "theta_gate_factor", factor(lambda r: r ** 2)),
            "rho of the wrong sign": (tr, "theta_gate_factor", factor(lambda r: -r)),
            "2 - rho on theta": (tr, "theta_gate_factor", factor(lambda r: 2 - r)),
            "radius 2 r on theta": (tr, "theta_gate_factor",
                                    lambda s1_, P: 1 + P["theta_gate"] * (rho(s1_, {**P, "b_hat_gate": 2 * P["b_hat_gate"]}) - 1)),
            "gated rate, proj dropped": (tr, "theta_bar_hat_dot", rate(lambda r, u, pr: r * u)),
            "gated rate, sign flipped": (tr, "theta_bar_hat_dot", rate(lambda r, u, pr: -r * pr(u))),
            "the gate on theta, not on b_hat": (tr, "b_hat_dot", b_ungated),
            "rho = r/sqrt(r^2 + V1T)": (tr, "b_hat_gate", rho_v1t),
            "rho inside the projection (valid)": (tr, "theta_bar_hat_dot", rate(lambda r, u, pr: pr(r * u)))}


@pytest.mark.parametrize("law", ["paper", "variants"])
@pytest.mark.parametrize("case", list(_theta_gate_mutations()))
def test_a_wrong_gate_of_38_is_refused(monkeypatch, case, law):
    """Each mutation of the gate breaks '21, 38 (...)' or the new '6-8 p1, 38 (variant theta_gate)' and leaves the
    conclusion unsupported; proj dropped from the gated rate held every entry (the cross term then cancels
    exactly: V1' is fine, but theta_hat may reach 0, where T (63) is not defined), and on the law with every
    variant on the gate's entries failed for the kappa1 leak's term, so no mutation of the gate was seen there.
    proj(rho Upsilon) instead of rho proj(Upsilon) is a valid law (Lemma 1 p2 holds for any Upsilon)."""
    import sys
    from tpv_sym.verify import variants
    sys.path.insert(0, str(__import__("pathlib").Path(__file__).parents[1] / "examples"))
    from verify_mutations import variant_law
    params = Params(nu_eps=0.0) if law == "paper" else variant_law()
    eqs = ("21, 38 (variant lambda_b, b_hat_gate, theta_gate)", "6-8 p1, 38 (variant theta_gate)",
           "Thm 1 (variant lambda_b, b_hat_gate, theta_gate)")

    def gate_statuses():
        c = Context(params)
        got = statuses(Checker(c, Sampler(c.params, 100, seed=0)), groups=(variants.complete_gate,))
        return [got[k] for k in eqs]
    assert gate_statuses() == ["holds"] * 3
    _patch_everywhere(monkeypatch, *_theta_gate_mutations()[case])
    got = gate_statuses()
    if case.endswith("(valid)"):
        assert got == ["holds"] * 3
    else:
        assert "violated" in got[:2] and got[2] == "not checkable", got


# ---- the gate's floor (b_hat_gate_floor): both rates must carry the same floored rho = Gamma_f'(V1T)
def _floor_dropped():
    import tpv_sym.model.translational as tr

    def without_floor(f):
        return lambda *a: f(*a[:-1], {**a[-1], "b_hat_gate_floor": 0})
    return {"from b_hat'": (tr, "b_hat_dot", without_floor(tr.b_hat_dot)),
            "from (38)": (tr, "theta_gate_factor", without_floor(tr.theta_gate_factor)),
            "from the gate (both rates)": (tr, "b_hat_gate", without_floor(tr.b_hat_gate))}


@pytest.mark.parametrize("case", list(_floor_dropped()))
def test_a_law_dropping_the_gate_floor_is_refused(monkeypatch, case):
    """The floored entries (Gamma_f = rho_min V1T + (1 - rho_min) Gamma, rho = Gamma_f') hold for the law, and a law
    that drops the floor from b_hat', from (38), or from the gate of both is refused: the cross term of the rate
    left unfloored keeps (rho_f - rho) times itself in V1', which '21, 38 (..., b_hat_gate_floor)' refuses, and
    the conclusion resting on it is left unsupported; b_hat's own entry refuses its unfloored rate, the range
    entry a gate below rho_min.  The entries without the floor (b_hat_gate_floor 0 substituted) still hold: the
    floor is seen only where the argument uses it."""
    from tpv_sym.verify import variants
    tag = ", b_hat_gate_floor)"
    eqs = ("21, 38 (variant lambda_b, b_hat_gate, theta_gate" + tag, "Thm 1 (variant lambda_b, b_hat_gate, theta_gate"
           + tag, "21, 15 (variant lambda_b, b_hat_gate" + tag, "13, 15 (variant lambda_b, gate" + tag,
           "21, 38 (variant lambda_b, b_hat_gate, theta_gate)", "Thm 1 (variant lambda_b, b_hat_gate, theta_gate)")

    def gate_statuses():
        c = Context()
        ck = Checker(c, Sampler(c.params, 100, seed=0), method="sample")
        got = statuses(ck, groups=(variants.complete_gate, lambda ck: variants.complete_gate(ck, floor=variants.GATE_FLOOR),
                                   lambda ck: [variants.integral_action(ck, gate=variants.GATE, floor=variants.GATE_FLOOR),
                                               variants.gate_range(ck, floor=variants.GATE_FLOOR)]))
        return [got[k] for k in eqs]
    assert gate_statuses() == ["holds"] * 6
    _patch_everywhere(monkeypatch, *_floor_dropped()[case])
    want = {"from b_hat'": ["violated", "not checkable", "violated", "holds", "holds", "holds"],
            "from (38)": ["violated", "not checkable", "holds", "holds", "holds", "holds"],
            "from the gate (both rates)": ["violated", "not checkable", "violated", "violated", "holds", "holds"]}[case]
    assert gate_statuses() == want


@pytest.mark.parametrize("factor", [1.1, -1.0, 0.0])
def test_a_law_flying_another_gate_floor_is_refused(factor):
    """The floor in the law scaled (1.1: both rates at rho_min 0.275 against the claim's Gamma_f at 0.25; -1: a
    gate dipping below rho; 0: the floor dropped from both) is refused by the floored V1' entry, and its
    conclusion is left unsupported."""
    from tpv_sym.verify import variants
    eqs = ("21, 38 (variant lambda_b, b_hat_gate, theta_gate, b_hat_gate_floor)",
           "Thm 1 (variant lambda_b, b_hat_gate, theta_gate, b_hat_gate_floor)")
    c = Context().mutate_law("b_hat_gate_floor", factor)
    got = statuses(Checker(c, Sampler(c.params, 100, seed=0), method="sample"),
                   groups=(lambda ck: variants.complete_gate(ck, floor=variants.GATE_FLOOR),))
    assert (got[eqs[0]], got[eqs[1]]) == ("violated", "not checkable")


# ---- the report never says "holds" for what it did not check
def test_an_argument_holds_only_while_its_premises_do(ctx):
    """'61' is argued from the box proof '59 (box)' (kappa1 kappa1' >= -lambda1 um1 ||tanh s1||), '36' from '13 (box)':
    they said holds whatever those entries said, and in a report without the bounds group (skipped) too."""
    from tpv_sym.verify import Entry, settle
    ok = [Entry("59 (box)", "", "interval-proof", "holds", 0.0, 1), Entry("61", "", "argument", "holds", 0.0, 0,
                                                                          rests_on=["59 (box)"])]
    assert [e.status for e in settle(ok)] == ["holds", "holds"]
    for premise in ([Entry("59 (box)", "", "interval-proof", "violated", 1.0, 1)], []):
        got = settle(premise + [Entry("61", "", "argument", "holds", 0.0, 0, rests_on=["59 (box)"])])[-1]
        assert got.status == "not checkable" and "59 (box)" in got.note
    from tpv_sym.verify import steps
    ck = Checker(ctx, Sampler(ctx.params, 20, seed=0))
    got = statuses(ck, groups=(steps.stability,))           # the bounds group not run: nothing to rest on
    assert got["61"] == "not checkable"


def test_an_item_holds_only_if_each_of_its_entries_does():
    """Item (35) was reported 'holds' with its entry '35 (mu1 constant)' not checkable (the item table took the
    most serious status, with 'not checkable' the least)."""
    from tpv_sym.verify import Entry, coverage
    es = [Entry("35 (box)", "", "interval-proof", "holds", 0.0, 1), Entry("35 (mu1 constant)", "", "none",
                                                                        "not checkable", 0.0, 0)]
    row = next(r for r in coverage.table(es) if r[0] == "(35)")
    assert row[1] == "not checkable"
    es.append(Entry("35", "", "argument", "misprint", 0.0, 0))
    assert next(r for r in coverage.table(es) if r[0] == "(35)")[1] == "misprint"


def test_a_sampled_step_wrong_on_another_integrator_is_refused(monkeypatch):
    """The sampled step with kappa1's Euler step halved: the sampled step's entries read theta_bar_hat only, so
    they held; '38 (variant theta_clip, off)' now compares every integrator with xc + Ts xc'."""
    import tpv_sym.model.sampled as sampled
    orig = sampled.sampled_expressions

    def half_kappa1(x, xc, ref, par, Ts):
        thrust, torque, nxt, health, tel = orig(x, xc, ref, par, Ts)
        i = XC.index("kappa1")
        return thrust, torque, ca.vertcat(nxt[:i], (nxt[i] + xc[i]) / 2, nxt[i + 1:]), health, tel
    key = "38 (variant theta_clip, off)"
    assert _theta_clip_statuses(Context())[key] == "holds"
    _patch_everywhere(monkeypatch, sampled, "sampled_expressions", half_kappa1)
    assert _theta_clip_statuses(Context())[key] == "violated"


@pytest.mark.parametrize("name, factor", [("drag_ned_xy", -1.0), ("drag_ned_z", -1.0), ("drag_ned_xy", 1.1),
                                          ("drag_ned_z", 0.0)])
def test_a_law_compensating_the_drag_wrongly_is_refused(name, factor):
    """The drag extension's entry on s1' (verify/drag.py, D_ned = DRAG in the law and in the plant): a law
    with a drag term of the wrong sign, 10 % too large or missing on one axis leaves D_ned v_d in s1' and
    is refused; the law itself holds on all three entries."""
    from tpv_sym.verify import drag
    for c, want in ((Context(), "holds"), (Context().mutate_law(name, factor), "violated")):
        ck = Checker(c, Sampler(c.params, 100, seed=0), method="sample")
        got = {e.equation: e.status for e in drag.drag_extension(ck)}
        assert got["14-15 (drag extension)"] == want
        if want == "holds":
            assert set(got.values()) == {"holds"}


def test_a_law_without_the_drag_derivative_in_w_is_refused():
    """w (29) without D_ned v_d' (f_d's drag term left for s2 to follow) puts D_ned v_d' into s2': the entry
    '29 (drag extension)' refuses it."""
    from tpv_sym.model.translational import w_law
    from tpv_sym.verify import drag
    c = Context()
    w = w_law(c.e["s2"], c.e["v_tilde"], c.r["j_d"], c.c["kappa2"], c.c["mu1_hat"], c.P)
    ck = Checker(c, Sampler(c.params, 100, seed=0), method="sample")
    got = {e.equation: e.status for e in drag.drag_extension(ck, w=w)}
    assert got["29 (drag extension)"] == "violated" and got["14-15 (drag extension)"] == "holds"
