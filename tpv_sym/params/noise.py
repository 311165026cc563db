"""Noise-aware bandwidths of ``Params.for_vehicle(..., noise=..., max_moment=...)``.

With measurement noise the law passes the noise to the torque through two paths (linearised
about hover, per tilt axis, J = J_ref; derived below, checked in flight in
tpv_sym/params/README.md):

* attitude: Gamma (44) = -c2 Omega - kq q_tilde with Omega = omega_tilde + c1 q_tilde and the
  for_vehicle gains c2 = 2 J w, c1 c2 + kq = 2 J w^2 (w = omega_att): an attitude error
  sigma_q [rad] (q_tilde ~ sigma_q/2) and a rate error sigma_w give a torque of about
  J w^2 sigma_q + 2 J w sigma_w;
* translational: a velocity error sigma_v and a position error sigma_p move s1 (12) by
  sigma_s1 = sigma_v + k1 sigma_p, f_d (15) by (K_P + k1) sigma_v + K_P k1 sigma_p with the linear
  gain K_P ~ um1/(kappa1 sigma1) = w_t of Phi1 (16) at the translational bandwidth w_t (k1 = w_t/4);
  the s2 loop (29)-(30), of gain k3 + um2/(kappa2 sigma2) = w_t, makes F' = w follow it, and
  omega_d (66) = Xi(F) F' ~ F'/g enters Omega: a torque of about 2 J w w_t sigma_fd / g.

Each path gets half of the budget NOISE_TORQUE_FRACTION max_moment (the standard deviation of the
noise torque 0.15 of what the rotors can add about hover).  omega_att is capped where the
attitude path meets its half; the translational loops (k3, sigma1, sigma2, hence k1, K_P,
lambda_theta) are derived from the largest w_t <= omega_att whose path meets the other half, and
the position loop runs at k1 = 3 w_t/8 (K1_RATIO k3; w_t/4 without noise), so that the slower
loops still take the transient in a few seconds.  Measured on RotorPy's vehicles under its mocap
noise (hover from a 0.87 m offset, RMS error over 5-10 s, seed 1; tpv_sym/params/README.md):
the fraction 0.1 with k1 = w_t/4 left the Hummingbird's rotors unsaturated but at 21 mm (20 mm a
sag in z, the mass estimate (38) pushed by the transient and decaying at k1/5); k1 = w_t/2 made
the PX4 SIH vehicle's hover oscillate (42 mm noise-free), the mass pole at k1/2 or k1/2.5 made
the Crazyflies' z oscillate (up to 146 mm), both motors 10 times slower than the Hummingbird's;
0.15 against 0.1 kept every vehicle's rotors within 3 % of samples at a limit and lowered the
error on three of four.  The mass estimate's pole is k1/5 under noise unless the rotors keep up
with the attitude bandwidth (omega_att tau <= 3/8, vehicles.py NOISE_LAGGING; then k1/2): k1/2 made
the PX4 vehicle's and the brushless Crazyflie's z oscillate under the mocap noise (59 and 30 mm
RMS, against 12 and 4.8 mm with k1/5; omega_att tau = 0.5), and brought the Hummingbird's
(omega_att tau = 0.24) z back from the transient sooner (13.2 -> 10.1 mm, seed 1).

Integral action (variant lambda_b, vehicles.py): under noise b_hat's pole lambda_b/K_P is k1/10
(B_RATE_DIVISOR_NOISE) where the noise's ratio sets k1 = K1_RATIO w_t (above the noise-free
k1 = w_t/4: the loops leave the integrator less margin, and at k1/5 the brushless Crazyflie's hover
grew into a 0.4 Hz oscillation with exact measurements too), but the gated k1/2 of the noise-free
derivation where Um/V_ERR caps k1 at or below w_t/4 (k1 <= 0.5 k3): that position loop is the
noise-free one, and at k1/10 the start's windup of b_hat left a tail over the whole flight that the
paper's law (no b_hat) does not have.  Measured on the flight family's noisy hovers (RMS error over
5-10 s, seeds 1 / 2, mm, k1/10 -> k1/2; the paper's law, seed 1, in brackets): crazyflow with
1 mm / 1 mrad noise, cf2x_L250 4.79 / 4.82 -> 3.82 / 3.84 [3.86], cf2x_P250 3.66 / 3.50 -> 1.54 /
1.56 [1.28], cf2x_T350 2.13 / 2.15 -> 0.99 / 1.61 [0.44], cf21B_500 2.66 / 2.64 -> 1.43 / 1.51
[1.60]; RotorPy's Crazyflie under its mocap noise 6.32 / 5.20 -> 6.41 / 4.98 [5.78] (the brushless
Crazyflie, Hummingbird and PX4 SIH vehicle have k1 = 0.75 k3: unchanged); mean command rates within
2 %.  With the family's 2 m/s wind added to the noise (seed 1) the faster pole learns the wind:
RotorPy's Crazyflie 17.1 -> 6.2 mm, cf2x_T350 26.1 -> 1.5, cf2x_L250 (a take-off into the wind)
367 -> 28.

Yaw (``max_yaw_moment``, vehicles.py): the yaw moment is the rotors' drag torque, 0.20 of the
tilt moment on RotorPy's Hummingbird, 0.12 on its PX4 SIH vehicle (0.6-1.1 on the Crazyflies), and the scalar gains pass J_ref w^2 sigma_q + 2 J_ref w sigma_w
to body z as to the tilt axes.  Where that exceeds half the budget NOISE_TORQUE_FRACTION
max_yaw_moment, body z runs at the largest yaw bandwidth w3 within it (yaw_bandwidth: c2_3 =
2 J3 w3, c1_3 c2_3 + kq = 2 J3 w3^2), but no slower than the scalar kq = J_ref w^2 allows (c1_3 =
YAW_C1_FLOOR c1).  On the Hummingbird the yaw noise (0.07 N m) moved each rotor's force by twice
what the tilt noise did (0.69 against 0.32 N, the hover force 1.23 N) and put a rotor at its lower
limit on 15 % of the samples; with the rule none, and its hover error 10.1 -> 5.1 mm (seed 1).

Dead-zones (variants s2_dead_zone, Omega_dead_zone): the adaptations (37), (46)-(47) integrate
norms, which noise keeps positive; their dead-zones are set at DEAD_ZONE_SIGMAS sqrt(3) times the
predicted per-axis noise of s2 (that of f_d, sigma_fd above) and of Omega (sigma_w + c1 sigma_q/2
+ the noise of omega_d, w_t sigma_fd / g).  vehicles.py keeps the dead-zone of (37) only where mu1_hat is
not projected onto [0, epsilon] (estimate_bounds=False) or mu1_dead_zone=True: with the projection it
is bounded without one, and the dead-zone cost the PX4 SIH vehicle's hover under RotorPy's mocap noise
21-22 % (10.35 / 7.67 -> 8.18 / 5.97 mm, seeds 1 / 2; tpv_sym/params/README.md).
"""
from __future__ import annotations

import math

from ..checks import finite
from ..errors import ParameterError

__all__ = ["NOISE_KEYS", "NOISE_TORQUE_FRACTION", "W_MIN", "DEAD_ZONE_SIGMAS", "YAW_C1_FLOOR", "dead_zones", "check",
           "attitude_bandwidth", "translational_bandwidth", "yaw_bandwidth", "attitude_torque", "translational_torque"]

NOISE_KEYS = ("position", "velocity", "attitude", "rate")
NOISE_TORQUE_FRACTION = 0.15     # std of the noise torque / max_moment (module docstring)
K1_RATIO = 0.75                  # k1 = K1_RATIO k3 = 3 w_t/8 under noise (vehicles.py: 1/2 without)
G = 9.81
W_MIN = 0.01                     # rad/s: a bandwidth below it (a time constant over 100 s) is refused
YAW_C1_FLOOR = 0.1               # the slowest yaw gains keep c1 on body z >= YAW_C1_FLOOR c1 (vehicles.py's floor)
DEAD_ZONE_SIGMAS = 2.0           # dead-zone radius / (sqrt(3) std per axis): P(||e|| > r) ~ 0.6 % for Gaussian e


def check(noise, max_moment):
    """The noise dict with every key (missing 0), or None; one ParameterError for bad input."""
    if noise is None:
        return None
    if not isinstance(noise, dict):
        raise ParameterError("noise", f"must be a dict of standard deviations {', '.join(NOISE_KEYS)}, got {noise!r}")
    bad = sorted(set(noise) - set(NOISE_KEYS), key=repr)      # keys of any type: one line, not a TypeError
    if bad:
        raise ParameterError("noise", f"unknown key {bad[0]!r} (known: {', '.join(NOISE_KEYS)})")
    sig = {k: finite(f"noise[{k!r}]", noise.get(k, 0.0), ge=0) for k in NOISE_KEYS}
    if max_moment is None:
        raise ParameterError("max_moment", "is needed with noise: the largest roll/pitch moment the rotors add "
                             "about hover [N m] (rotorpy.vehicle_params derives it from the rotor geometry)")
    finite("max_moment", max_moment, gt=0, unit="N m")
    return sig


def attitude_torque(sig, J, w):
    return J * w * w * sig["attitude"] + 2 * J * w * sig["rate"]


def translational_torque(sig, J, w_att, w_t, k1=None):
    k1 = K1_RATIO * w_t / 2 if k1 is None else k1
    s_fd = (w_t + k1) * sig["velocity"] + w_t * k1 * sig["position"]
    return 2 * J * w_att * w_t * s_fd / G


def _largest(f, budget, hi):
    """The largest w in (0, hi] with f(w) <= budget (f increasing), by bisection."""
    if f(hi) <= budget:
        return hi
    lo = 0.0
    for _ in range(60):
        mid = (lo + hi) / 2
        lo, hi = (mid, hi) if f(mid) <= budget else (lo, mid)
    return lo


def _at_least(w, what, sig, max_moment):
    """w, or one ParameterError when the noise leaves no usable bandwidth (w < W_MIN)."""
    if not w >= W_MIN:
        given = ", ".join(f"{k} {v:g}" for k, v in sig.items() if v)
        raise ParameterError("noise", f"({given}) leaves no {what} of at least {W_MIN:g} rad/s whose noise torque "
                             f"stays within {NOISE_TORQUE_FRACTION / 2:g} max_moment = "
                             f"{NOISE_TORQUE_FRACTION / 2 * max_moment:.3g} N m: standard deviations in m, m/s, "
                             "rad, rad/s, and max_moment in N m?")
    return w


def attitude_bandwidth(sig, J, max_moment):
    """The largest omega_att whose attitude path stays within half the budget (inf without that noise);
    ParameterError below W_MIN."""
    if sig["attitude"] == 0 and sig["rate"] == 0:
        return math.inf
    budget = NOISE_TORQUE_FRACTION * max_moment / 2
    return _at_least(_largest(lambda w: attitude_torque(sig, J, w), budget, 1e4), "attitude bandwidth", sig,
                     max_moment)


def translational_bandwidth(sig, J, max_moment, w_att):
    """The largest w_t <= w_att whose translational path stays within half the budget; ParameterError
    below W_MIN."""
    budget = NOISE_TORQUE_FRACTION * max_moment / 2
    return _at_least(_largest(lambda w: translational_torque(sig, J, w_att, w), budget, w_att),
                     "translational bandwidth", sig, max_moment)


def yaw_bandwidth(sig, J3, max_yaw_moment, kq, c1):
    """The yaw bandwidth w3 of the yaw-axis gains under noise: the largest w3 whose yaw noise torque
    J3 w3^2 sigma_q + 2 J3 w3 sigma_w (c2_3 = 2 J3 w3, c1_3 c2_3 + kq = 2 J3 w3^2) stays within half
    the budget NOISE_TORQUE_FRACTION max_yaw_moment, but at least the slowest the scalar kq allows,
    c1_3 = YAW_C1_FLOOR c1: w3^2 - YAW_C1_FLOOR c1 w3 - kq/(2 J3) = 0.  Returns (w3, floored)."""
    a = YAW_C1_FLOOR * c1
    lo = (a + math.sqrt(a * a + 2 * kq / J3)) / 2
    budget = NOISE_TORQUE_FRACTION * max_yaw_moment / 2
    f = lambda w: attitude_torque(sig, J3, w)
    if f(lo) >= budget:
        return lo, True
    return max(lo, _largest(f, budget, 1e4)), False


def dead_zones(sig, f, w_t):
    """{name: (value, reason)} of the dead-zones for the noise ``sig`` and the law's gains ``f``."""
    k1 = f["k1"]
    s_fd = (w_t + k1) * sig["velocity"] + w_t * k1 * sig["position"]
    s_Om = sig["rate"] + f["c1"] * sig["attitude"] / 2 + w_t * s_fd / G
    n = DEAD_ZONE_SIGMAS * math.sqrt(3)
    return {"s2_dead_zone": (n * s_fd, f"variant: no adaptation of mu1_hat (37) while ||s2|| <= {n:.3g} x its "
                                       f"predicted noise {s_fd:.3g} per axis (noise.py)"),
            "Omega_dead_zone": (n * s_Om, f"variant: no adaptation of vartheta1_hat, vartheta2_hat (46)-(47) while "
                                          f"||Omega|| <= {n:.3g} x its predicted noise {s_Om:.3g} per axis")}
