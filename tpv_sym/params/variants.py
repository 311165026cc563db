"""The robustness variants of the adaptive laws: named, switchable departures from the paper.

Each variant is a Params field whose value 0 is the paper's law exactly (the added term is
multiplied by it); ``Params()`` has them all at 0.  ``Params.for_vehicle`` turns the kappa
leaks, the estimate bounds and the integral action on by default (``kappa_floor=0.5``,
``estimate_bounds``, ``integral_action``) and the sigma-modifications on request
(``leak_time``, seconds); the rules are in ``robust_adaptation``.  The law is in
model/translational.py and model/attitude.py, the Lyapunov checks in verify/variants.py, the
measurements against the paper's law on the same draws in examples/law_variants.py (table:
tpv_sym/model/README.md).

| field | law | why |
|---|---|---|
| kappa1_leak | (17) + lambda1 um1 kappa1_leak (kappa1(0) - kappa1) | (17) only decreases kappa1: it reaches 0 (Phi1 (16) singular) in a long flight; the leak keeps kappa1 >= kappa1(0) - sigma1/kappa1_leak for ever |
| kappa2_leak | (31) + lambda2 um2 kappa2_leak (kappa2(0) - kappa2) | the same for kappa2 and Phi2 (30): kappa2 >= kappa2(0) - sigma2/kappa2_leak |
| mu1_leak | lambda_mu1 (||s2|| - mu1_leak mu1_hat) (37) | with measurement noise ||s2|| never settles and (37) grows without bound; sigma-modification bounds mu1_hat |
| vartheta1_leak | lambda_vartheta1 (||Omega|| - vartheta1_leak vartheta1_hat) (46) | the same for vartheta1_hat |
| vartheta2_leak | lambda_vartheta2 (||omega_tilde|| ||Omega|| - vartheta2_leak vartheta2_hat) (47) | the same for vartheta2_hat |
| mu1_hat_bound | lambda_mu1 proj(Upsilon, mu1_hat) onto [0, bound] (6)-(8) | bounded whatever the noise; Lemma 1 p2 keeps V's cancellation while mu1 <= bound/1.1 |
| vartheta1_hat_bound, vartheta2_hat_bound | the same for (46), (47) | the same for vartheta1_hat, vartheta2_hat |
| s2_dead_zone | (37) with ||s2|| times D(||s2||, r) = u^2/(u^2 + r^2), u = max(||s2|| - r, 0) | no adaptation while ||s2|| is at the noise level r |
| Omega_dead_zone | (46)-(47) with ||Omega|| times D(||Omega||, r) | the same for vartheta1_hat, vartheta2_hat |
| theta_clip | the sampled step of (38) clipped to [-(B + eps), B + eps] (model/sampled.py) | (6)-(8) keep theta_hat there in continuous time (Lemma 1 p1), but a forward-Euler step with a large lambda_theta Ts Upsilon overshoots the projection's band, where (7) grows as (theta_hat^2 - B^2)^(n+1) and the next step throws theta_hat across 0 (the Hummingbird 20 % heavy); the clip is the projection onto the interval, so it never moves theta_hat away from a true theta in [-B, B] |
| lambda_b (b_hat_bound) | f_d (15) - b_hat, b_hat' = lambda_b proj(H tanh s1, b_hat), H = diag(1, 1, 0) | (21) needs um1 > sup||b||: a constant drag beyond it makes the vehicle drift; b_hat, an xc state, removes the constant horizontal part (integral action), so um1 need only exceed the varying part; horizontal only, since the mass estimate (38) already integrates s1 vertically |

What changes in Theorem 1: each leak adds a bounded term to V' (um1 kappa1_leak kappa1(0)^2/4,
um2 kappa2_leak kappa2(0)^2/4, mu1_leak mu1^2/4, vartheta_i_leak vartheta_i^2/4), so V' <= -W + c:
the errors converge to a residual set that shrinks with the leaks (uniform ultimate
boundedness) instead of to 0; in exchange every estimate and kappa stays in a bounded set
away from the singularities whatever the noise.  theta_bar_hat is already kept in
[-(B + eps), B + eps] by the paper's projection (38), (6)-(8) in continuous time; theta_clip
keeps it there in the sampled step as well (the clip is non-expansive toward a true theta_bar
in [-B, B], so it never increases theta_tilde^2 / (2 lambda_theta) in V).  The projections of mu1_hat,
vartheta_i_hat keep the sign of V' (Lemma 1 p2) while the true bound is <= bound/1.1; each
dead-zone adds (true - hat)(1 - D) x <= |true - hat| DEAD_ZONE_BOUND r to V' (x the norm it
watches), bounded once the estimate is: ultimate boundedness in a set that grows with r.

for_vehicle's rules (estimate_bounds, on by default; noise for the dead-zones): mu1_hat_bound =
epsilon (um2 = mu1_hat + epsilon <= 2 epsilon, which the lambda2 endurance rule assumes and
which keeps Phi2's gain within twice its design), vartheta1_hat_bound = c2 nu_eps (the sign
term's gain inside its layer, vartheta1_hat/nu_eps, at most c2), vartheta2_hat_bound = c2
(vartheta2_hat ||omega_tilde|| at most the rate term c2 ||omega_tilde||); the dead-zones at
DEAD_ZONE_SIGMAS times the predicted noise of ||s2||, ||Omega|| (params/noise.py).
"""
from __future__ import annotations

from ..errors import ParameterError
from .fields import DECLARATIONS

__all__ = ["VARIANTS", "KAPPA_FLOOR", "LEAK_TIME", "leak_fields", "robust_adaptation", "is_paper_law",
           "kappa_floors", "bound_fields"]


# The variants' names, units, equations and meanings are declared once, with every other
# field, in params/fields.py (Declaration.variant).
VARIANTS = {name: d for name, d in DECLARATIONS.items() if d.variant}

KAPPA_FLOOR = 0.5     # kappa_i >= KAPPA_FLOOR kappa_i(0) for ever
LEAK_TIME = 20.0      # s: each leaked estimate forgets with the time constant 1/(lambda leak) = LEAK_TIME


def kappa_floors(p) -> tuple[float, float]:
    """The floors kappa_i(0) - sigma_i/kappa_i_leak the leaks guarantee (-inf when a leak is off)."""
    def one(k0, sigma, leak):
        return k0 - sigma / leak if leak > 0 else float("-inf")
    return one(p.kappa1_0, p.sigma1, p.kappa1_leak), one(p.kappa2_0, p.sigma2, p.kappa2_leak)


def leak_fields(f, kappa_floor: float | None = KAPPA_FLOOR, leak_time: float | None = LEAK_TIME) -> dict:
    """The variant fields for the gains ``f`` (a mapping with sigma1, sigma2, kappa1_0, kappa2_0,
    lambda_mu1, lambda_vartheta1, lambda_vartheta2): kappa_i_leak = sigma_i / ((1 - kappa_floor)
    kappa_i(0)), so that kappa_i >= kappa_floor kappa_i(0) for ever, and the sigma-modifications
    with the forgetting time ``leak_time``: leak = 1/(lambda leak_time) for mu1_hat,
    vartheta1_hat, vartheta2_hat.  ``kappa_floor=None`` leaves out the kappa leaks,
    ``leak_time=None`` the others."""
    kw = {}
    if kappa_floor is not None:
        if isinstance(kappa_floor, bool) or not 0 <= kappa_floor < 1:
            raise ParameterError("kappa_floor", f"must be a fraction in [0, 1), got {kappa_floor!r}")
        kw.update(kappa1_leak=f["sigma1"] / ((1 - kappa_floor) * f["kappa1_0"]),
                  kappa2_leak=f["sigma2"] / ((1 - kappa_floor) * f["kappa2_0"]))
    if leak_time is not None:
        if isinstance(leak_time, bool) or not leak_time > 0 or leak_time == float("inf"):
            raise ParameterError("leak_time", f"must be a finite number > 0 (s), got {leak_time!r}")
        kw.update(mu1_leak=1 / (f["lambda_mu1"] * leak_time), vartheta1_leak=1 / (f["lambda_vartheta1"] * leak_time),
                  vartheta2_leak=1 / (f["lambda_vartheta2"] * leak_time))
    return kw


def bound_fields(f) -> dict:
    """The projection bounds of mu1_hat, vartheta1_hat, vartheta2_hat for the gains ``f`` (a mapping
    with epsilon, c2, nu_eps): epsilon, c2 nu_eps, c2 (module docstring)."""
    return {"mu1_hat_bound": f["epsilon"], "vartheta1_hat_bound": f["c2"] * f["nu_eps"],
            "vartheta2_hat_bound": f["c2"]}


def robust_adaptation(p, kappa_floor: float | None = KAPPA_FLOOR, leak_time: float | None = LEAK_TIME):
    """``p`` (Params) with the variants of leak_fields on."""
    return p.replace(**leak_fields(vars(p), kappa_floor, leak_time))


def is_paper_law(p) -> bool:
    """True when every variant of this module is off (the paper's adaptive laws)."""
    return all(getattr(p, name) == 0 for name in VARIANTS)
