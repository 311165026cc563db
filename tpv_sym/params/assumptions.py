"""The paper's assumptions checked against data: the mass interval and Assumption 2.

``Params.validate(plant_mass=..., reference=..., disturbance=...)`` and ``simulate`` call
these; they are also usable alone.

Mass (Assumption 1, Remark 1, Lemma 1 (6)-(8)).  The law estimates theta = 1/m as
theta_hat = theta0 + theta_bar_hat, and the projection keeps |theta_bar_hat| <= proj_B +
proj_eps (Lemma 1, p1).  Property p2, theta_tilde^T proj >= theta_tilde^T Upsilon, on
which (36)-(39) rest, needs the true theta_bar = 1/m - theta0 inside the ball |theta_bar|
<= proj_B: for |theta_bar| in (proj_B, proj_B + proj_eps] and theta_bar_hat between
proj_B and theta_bar (same sign) the projection term has the wrong sign.  (Remark 1
suggests proj_B = (1/m_L - 1/m_U)/2 - proj_eps, which places theta_bar only within
proj_B + proj_eps; tpv_sym asks for what p2 needs, as the batch study's mass spread
does.)  ``check_mass_interval``: theta0 - proj_B <= 1/m <= theta0 + proj_B.

Assumption 2 / Theorem 1: sup_t ||b(t)|| < um1 and um1 + sup_t ||v_d'(t)|| <= Um (< g).
The sups run over all t > 0; ``assumption2_bounds`` samples them with the memoized
``Disturbance.sup_b`` and ``Reference.sup_acceleration`` on two grids: every 10 ms on
[0, 1000 s] (WINDOW; a whole period of Section 5's b and v_d'), and, for a longer horizon,
at a step of horizon / 1e5 on [0, horizon].  The cost is therefore the same, at most
2 x 100 001 evaluations, whatever the horizon (beyond 1000 s the second grid is coarser
than 10 ms).  A sampled sup is a lower estimate of the true one.
"""
from __future__ import annotations

from dataclasses import dataclass

from ..errors import ParameterError
from ..checks import finite
from ..model import disturbances, reference as ref_mod

__all__ = ["Assumption2Bounds", "assumption2_bounds", "check_assumption2", "check_mass_interval", "WINDOW"]

WINDOW = 1000.0         # s: sampled every STEP whatever the horizon
STEP = 1e-2             # s
N_COARSE = 100_000      # intervals of the grid over a horizon longer than WINDOW


@dataclass(frozen=True)
class Assumption2Bounds:
    """Sampled sup||b(t)|| [m/s^2] and sup||v_d'(t)|| [m/s^2] on [0, horizon]."""

    sup_b: float
    sup_a_d: float
    horizon: float

    def um1_interval(self, Um: float) -> tuple[float, float]:
        """Assumption 2 leaves um1 in (sup_b, Um - sup_a_d] (empty if the first is not below the second)."""
        return self.sup_b, Um - self.sup_a_d


def assumption2_bounds(reference=None, disturbance=None, horizon: float = WINDOW,
                       dist_scale: float = 1.0) -> Assumption2Bounds:
    """sup||b(t)|| (times dist_scale) and sup||v_d'(t)|| for a reference and a disturbance
    (default: the Section 5 helix and b(t)), sampled on [0, max(horizon, 1000 s)] at a cost
    independent of the horizon (module docstring).

    >>> from tpv_sym import assumption2_bounds
    >>> b = assumption2_bounds()
    >>> round(b.sup_b, 4), round(b.sup_a_d, 4)             # Section 5: 0.2599, 2/pi^2
    (0.2599, 0.2026)
    >>> [round(v, 4) for v in b.um1_interval(9.5)]         # Assumption 2: um1 in (0.2599, 9.2974]
    [0.2599, 9.2974]
    """
    reference = reference or ref_mod.helix()
    disturbance = disturbance or disturbances.section5()
    finite("horizon", horizon, gt=0)
    t_check = max(float(horizon), WINDOW)
    coarse = max(STEP, t_check / N_COARSE)
    sup_b = dist_scale * max(disturbance.sup_b(WINDOW, STEP), disturbance.sup_b(t_check, coarse))
    sup_a = max(reference.sup_acceleration(WINDOW, STEP), reference.sup_acceleration(t_check, coarse))
    return Assumption2Bounds(sup_b, sup_a, t_check)


def check_assumption2(params, reference=None, disturbance=None, horizon: float = WINDOW,
                      dist_scale: float = 1.0) -> Assumption2Bounds:
    """Raise ParameterError (naming um1, Um or dist_scale) unless sup||b|| < um1 and
    um1 + sup||v_d'|| <= Um for this reference and disturbance; return the bounds."""
    bounds = assumption2_bounds(reference, disturbance, horizon, dist_scale)
    params.check_assumption2(bounds.sup_b, bounds.sup_a_d, dist_scale)
    return bounds


def check_mass_interval(params, plant_mass: float | None = None) -> None:
    """Raise ParameterError("proj_B", ...) unless theta0 - proj_B <= 1/m <= theta0 + proj_B for
    the plant's true mass m: ``plant_mass`` when given (a vehicle's measured mass), else
    ``params.m``, the mass tpv_sym simulates."""
    m = params.m if plant_mass is None else plant_mass
    name = "m" if plant_mass is None else "plant_mass"
    m = finite(name, m, gt=0)
    lo, hi = params.theta0 - params.proj_B, params.theta0 + params.proj_B
    if not lo <= 1.0 / m <= hi:
        raise ParameterError(
            "proj_B", f"the projection interval theta0 +- proj_B = [{lo:.6g}, {hi:.6g}] 1/kg does not contain "
            f"the plant's 1/m = {1.0 / m:.6g} 1/kg ({name} = {m:.6g} kg); Lemma 1 p2 / Remark 1 need it inside: "
            f"move theta0 towards 1/m or widen proj_B (keeping proj_B + proj_eps < theta0)")
