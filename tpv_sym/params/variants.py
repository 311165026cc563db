"""The robustness variants of the adaptive laws: named, switchable departures from the paper.

Each variant is a Params field whose value 0 is the paper's law exactly (the added term is
multiplied by it); ``Params()`` has them all at 0.  ``Params.for_vehicle`` turns the kappa
leaks, the estimate bounds and the integral action on by default (``kappa_floor=0.5``,
``estimate_bounds``, ``integral_action``) and the sigma-modifications and the gate of the mass
estimate on request (``leak_time``, seconds; ``theta_gate=True``: the form whose whole V' the
verifier certifies, not the default for its cost on the flights, params README); the rules are in ``robust_adaptation``, ``leak_fields`` and
``bound_fields``.  The law is in model/translational.py, model/attitude.py and model/sampled.py
(theta_clip), the Lyapunov checks in verify/variants.py, the measurements against the paper's
law on the same draws in examples/law_variants.py.

The table of the variants (field, law, why, for_vehicle's rule) and what each changes in
Theorem 1 are in tpv_sym/params/README.md, section "Variants of the adaptive laws"; each
field's unit, equation and meaning are declared once in params/fields.py.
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
        if isinstance(kappa_floor, bool) or not isinstance(kappa_floor, (int, float)) or not 0 <= kappa_floor < 1:
            raise ParameterError("kappa_floor", f"must be a fraction in [0, 1), got {kappa_floor!r}")
        kw.update(kappa1_leak=f["sigma1"] / ((1 - kappa_floor) * f["kappa1_0"]),
                  kappa2_leak=f["sigma2"] / ((1 - kappa_floor) * f["kappa2_0"]))
    if leak_time is not None:
        if isinstance(leak_time, bool) or not isinstance(leak_time, (int, float)) or not 0 < leak_time < float("inf"):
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
