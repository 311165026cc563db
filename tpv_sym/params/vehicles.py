"""Parameters for a real vehicle: ``Params.for_vehicle(...)``.

The Section 5 values are for a 0.1 kg body with J ~ 0.2 kg m^2 under a
continuous-time controller; on a 30 g Crazyflie or a 0.5 kg Hummingbird sampled
at a few hundred Hz they fly away within seconds.  ``for_vehicle`` derives every
constant of the law from what a user knows about the vehicle, following the
structure of the paper's law; each value and its reason is in the returned
``Params.derivation`` (name -> (value, reason)), printable with
``print_derivation(p)``.

Derivation (symbols as in the paper; the law itself is unchanged):
* theta = 1/m lies in [1/(m(1+d)), 1/(m(1-d))] for a mass m(1 +- d).  The
  projection (6)-(8) is centred there: theta0 = the middle, proj_B = the half
  width (so |theta - theta0| <= B, Lemma 1), proj_eps = 0.1 B (the projection's
  transition band: theta_hat stays in [theta0 - B - eps, theta0 + B + eps],
  p1), theta_bar_hat(0) = 1/m - theta0 (start at the nominal mass).
* Um (9): the thrust (63) is T = ||F - g z|| / theta_hat, largest at a corner
  of the box |F_i| <= Um with theta_hat at its lower edge, T <= sqrt(2 Um^2 +
  (g + Um)^2) / (theta0 - B - eps).  Um is the largest value with that bound
  <= (1 - MOMENT_RESERVE) max_thrust (the rest is left for the body moments),
  and at most um_cap g, by default g/2 (Theorem 1 needs Um < g; g/2 keeps the
  thrust within 55 deg of vertical).
  Low thrust-to-weight vehicles (``heavy_reserve=r``, default None = the rule
  above): a vehicle lifting 1.5 times its weight lifts 1.25 times it when 20 %
  heavier, which leaves no 20 % reserve at theta_hat's lower edge, so the rule
  above refuses mass_uncertainty = 0.2, and with 0.05 the estimate cannot reach
  a 20 % heavier vehicle's 1/m (its thrust falls 12 % short of the weight; on
  crazyflow's cf2x_L250 it never left the floor).  With ``heavy_reserve`` the
  reserve MOMENT_RESERVE is kept at the nominal mass (theta = 1/m) and only r at
  the lower edge: Um is the largest box whose worst corner fits both, so the
  interval covers the heavier vehicle where the thrust allows it (a vehicle that
  cannot hover the heaviest mass with r left is still refused: max_thrust).
* um1 (16): Assumption 2 needs um1 > sup||b||; um1 = 2 sup||b|| (b: the
  disturbance bound, default 0.05 g, a stand-in for drag, motor lag and the
  mass error not yet learnt), but at most Um/2, so that Um - um1 is left for
  the reference's acceleration (Assumption 2: um1 + sup||v_d'|| <= Um).
* Attitude (43)-(47): the linearised error dynamics of (44) about Q_tilde = 1
  are 2 J e'' + c2 2 e' + (c1 c2 + kq) e = 0 (e = q_tilde), so with J_ref =
  max(J1, J2) (the axes that tilt the thrust) and a bandwidth omega_att,
  c2 = 2 zeta omega_att J_ref (zeta = 1), c1 = omega_att / 2 and kq =
  2 J_ref omega_att^2 - c1 c2 = J_ref omega_att^2: gains scale with the
  inertia.  omega_att = min(2 pi f_s / 20 (a zero-order hold at f_s adds a
  delay Ts/2: 20 samples per radian keep its phase lag under 10 deg at
  omega_att), 1 / (L tau_m) (the rotors follow their command with the time
  constant tau_m, which may be up to L = ``lag_uncertainty`` times slower than
  told), 60 rad/s).  L (default LAG_UNCERTAINTY = 1.5, with or without ``noise``): with L = 1, omega_att tau_m
  = 1 leaves no margin: RotorPy's PX4 SIH vehicle with rotors twice as slow as
  told (and 1.2 times the mass, 1.5 times the inertia) flew away on both seeds of
  examples/flight_family.py's heavy case, as it did at L = 1.25; at L = 1.5
  (omega_att times the true lag 1.33) it flew at 31 and 26 mm, at L = 2 at 18
  and 26 mm with no rotor at a limit.  L = 2 cost the nominal rows more: RotorPy's
  Crazyflie circle 8.8 -> 16.8 mm (SE3 14.3) against 12.9 at L = 1.5, so 1.5 is
  the default (tpv_sym/integrations/README.md has the rows).  The sign term (45) is smoothed at
  nu_eps = NU_EPS = 0.5 rad/s (inside that layer nu acts as a rate gain
  vartheta_hat / nu_eps, which must stay near c2 for the sampled loop: with 0.05
  the Hummingbird's moments chattered on RotorPy's fast-yaw circle once the
  initial transient had driven vartheta1_hat (46), which never decreases, to
  0.3-0.4 N m) and its estimates start at 0 and grow slowly
  (lambda_vartheta1 = 0.1 J_ref omega_att, lambda_vartheta2 = 0.1 J_ref).
  With ``yaw_axis_gains=True`` (tpv_sym's extension, attitude.py) the body z
  axis gets the same omega_att and zeta: c2_yaw_ratio = J3/J_ref and
  c1_yaw_ratio = 2 - J_ref/J3 (so that c1_3 c2_3 + kq = 2 J3 omega_att^2).
* Translational (12)-(37): the virtual control F is realised through the
  attitude, so its loops run below omega_att: k3 = omega_att / 2 (s2 -> 0),
  k1 = min(k3 / 2, Um / (1.5 m/s)) (p_tilde -> 0 on s1 = 0; the term -k1 v_tilde
  of f_d (15) is not saturated, and the cap keeps it inside the box up to a
  velocity error of 1.5 m/s), k2 = Um / 8 (the saturated part of f_d).  The
  boundary layers of Phi1 (16) and Phi2 (30) have linear gains um1/(kappa1
  sigma1) and um2/(kappa2 sigma2) inside; with kappa(0) = 1 they are set to
  omega_att and omega_att / 2: sigma1 = um1 / omega_att, sigma2 = 2 um2(0) / omega_att,
  um2(0) = epsilon = um1, mu1_hat(0) = 0 (the opt-in pair_damping, without noise: Phi1's gain
  0.35 omega_att and k1 <= Um / (1 m/s); derive's docstring).  The adaptive layers shrink as kappa
  decays.  kappa1, kappa2 only ever decrease, (17), (31), and stay positive
  only while the integrals of ||tanh s1||, ||s2|| stay bounded (61)-(62),
  which a sampled vehicle with rotor lag does not give (s1, s2 never settle
  at exactly 0; on RotorPy's Crazyflie circle kappa1^2 fell linearly, at a
  rate that would reach 0 after about 100 min): when a kappa reaches 0, Phi
  is singular and the Controller reports kappa1_zero / kappa2_zero.  So
  lambda1, lambda2 come from the vehicle's ``endurance`` E (default 1 h):
  the worst-case rate of (17) is |kappa1'| <= lambda1 um1 sigma1, and
  lambda1 = 1/(2 E um1 sigma1) keeps kappa1 >= 1/2 for E seconds whatever
  s1 does; likewise |kappa2'| <= lambda2 um2 sigma2 with lambda2 =
  1/(2 E (2 epsilon) sigma2), while um2 = mu1_hat + epsilon <= 2 epsilon.
  (The first rule, kappa halved in 100 s under the looser bound lambda1 um1,
  gave lifetimes of 47 min for the Crazyflie's kappa1 in the worst case.)
  lambda_mu1 = 0.05 so mu1_hat grows slowly.  The Euler update of xc is
  stable when (k3 + um2/(kappa2 sigma2)) Ts < 1/2, which is checked.
* The s2 loop's sampled limit (``s2_loop_samples`` N, default S2_LOOP_SAMPLES = 20; None: off):
  F follows f_d through (29)-(30) with the linear gain k3 + um2/(kappa2 sigma2) at s2 = 0, and
  um2 = mu1_hat + epsilon grows to 2 epsilon (mu1_hat's bound), so the rule above lets it reach
  k3 + 2 PHI2_RATIO omega_translational = 1.5 omega_translational.  That gain is kept within the
  sampled limit of the attitude that realises F, 2 pi f_s / N (the attitude's own 20 samples per
  radian): sigma2 = 2 epsilon / (2 pi f_s / N - k3) where the rule above gives a smaller one.  It
  binds only where omega_translational is above 2/3 of that limit (RotorPy's Hummingbird at 200 Hz,
  omega_att at its 60 rad/s cap: sigma2 0.0327 -> 0.0598); every other vehicle file of RotorPy and
  crazyflow, and every noise= derivation there, is unchanged.  Why: RotorPy's Hummingbird 20 %
  heavy with 1.5 times the inertia and rotors twice as slow as told (examples/flight_family.py's
  heavy case), on its circle, once the drag extension had taken the error to 0.1 mm: s2 sat at
  the centre of Phi2's layer (||s2|| ~ 1e-3, sigma2 = 0.033), where its gain is highest, and a
  13.5 Hz mode of the sampled loop grew at about 0.6/s (the rotor commands +-50 rad/s after 15 s;
  their median rate over 10 s 13-19 times SE3's); without the extension the unmodelled drag held
  s2 at half the layer (0.018), where Phi2's incremental gain is lower, and the mode decayed.
  The lag alone, the inertia alone, or the same flight sampled at 400 Hz: it decays.  With the
  limit it decays at about 2/s and the errors are unchanged (tpv_sym/params/README.md has the
  rows); Phi1's gain lowered instead (sigma1 x 1.3) removed it too but cost the nominal circle 12 %
  (the p_tilde loop carries the error), k3 at 2/3 left a 20 rad/s limit cycle.
  These ratios (K3_RATIO, K1_RATIO, K2_RATIO, PHI1_RATIO, PHI2_RATIO, V_ERR,
  MOTOR_LAG_FACTOR) were chosen once on RotorPy's two vehicles (tpv_sym/integrations/README.md): with omega_att <= 2/tau_m the Crazyflie flew away
  (F_saturation), and without the cap on k1 the Hummingbird did (k1 = 15);
  with the cap at Um/(1 m/s) the Hummingbird's circle start (at rest while
  v_d(0) = 0.94 m/s) reached |F_i| = 0.95 Um, with Um/(1.5 m/s) 0.66 Um.
* lambda_theta (38): near hover the mass estimate is the law's integral
  action on s1.  Linearised about theta_hat = theta = 1/m, R = I: with
  delta = theta_hat - theta, the vertical acceleration error is g delta/theta
  and delta' = lambda_theta Upsilon = -lambda_theta m g s1_z, so
  e = g delta/theta obeys e' = -K_I s1_z with K_I = lambda_theta m^2 g^2,
  while f_d (15) acts on s1 with the linear gain K_P = k2 + um1/(kappa1
  sigma1) (at s1 = 0, kappa1 = 1).  s1' = -K_P s1 + e has the slow pole
  K_I/K_P, the rate at which a thrust offset (a mass error, or theta_hat
  pushed off 1/m by a transient) leaves p_tilde: it is set to k1/2, half the
  rate of the p_tilde loop on s1 = 0: lambda_theta = K_P k1/(2 m^2 g^2), where
  the rotors follow the law without a lag at its bandwidth (omega_att tau <=
  LAGGING = 3/4, tau the lag the law sees: tau_m, or ``compensated_lag`` after
  an adapter's rotor-lag compensation), and k1/5 where they lag (omega_att tau
  > 3/4: omega_att = 1/tau_m gives 1; with the default lag_uncertainty L = 1.5,
  omega_att tau_m = 2/3: the told rotors keep up, the margin is for slower ones).
  (The first rule, theta_hat crossing its interval in 2 s, lambda_theta =
  B/(m g), gave K_I/K_P = 0.03/s on the Hummingbird: its hover offset from the
  transient decayed over tens of seconds, 2.2 mm RMS after 5 s.  With k1/5 the
  offset still decayed at 0.3/s on the Crazyflie (k1 = 1.5/s): 3.0 mm RMS from
  5 to 10 s of RotorPy's hover with the adapter's rotor-lag compensation, 0.34 mm
  with k1/2; Hummingbird 0.039 -> 0.0023 mm, PX4 SIH 0.45 -> 0.13 mm
  (examples/flight_family.py --cases hover).  Without the rotor-lag
  compensation k1/2 made it worse, 7.2 mm on the Crazyflie and 3.6 mm on the PX4
  SIH against 3.7 and 2.2 with k1/5; and 2 k1 (K_I/K_P = 3/s) made the
  Crazyflie's hover oscillate, 63 mm RMS.)  Capped so that one
  forward-Euler step at Ts, at most lambda_theta Ts sqrt(3) T_worst, cannot take
  theta_hat more than halfway from the band's lower edge to 0 (not active on
  RotorPy's vehicles; 9.7 times the rule sent the Hummingbird's theta_hat to 0
  within 0.03 s).
* Measurement noise (``noise``, ``max_moment``; default none): omega_att is capped where the
  attitude noise passes 0.15 of max_moment to the torque, and the translational loops above
  (k3, sigma1, sigma2, hence k1, K_P, lambda_theta) run at a translational bandwidth
  omega_translational <= omega_att chosen likewise for the noise of s1 through Phi1, the s2 loop
  and omega_d (66); the dead-zone of (46)-(47) goes to the predicted noise level, and that of (37)
  only where mu1_hat is not projected (estimate_bounds=False) or with mu1_dead_zone=True
  (params/noise.py, the rule and its reason).  The pole of lambda_theta is k1/2 under noise only
  where the slowest rotors the lag margin allows keep up with the attitude bandwidth,
  L omega_att tau <= NOISE_LAGGING = 3/8 (half of LAGGING), k1/5 elsewhere: with k1/2 the PX4 SIH
  vehicle's and the brushless Crazyflie's z oscillated under RotorPy's mocap noise (59, 30 mm RMS;
  omega_att tau = 0.5 after the rotor-lag compensation), while the Hummingbird (L omega_att tau =
  0.36) came back from the transient's push on theta_hat sooner: 13.2 -> 10.1 mm (seed 1) and
  9.0 -> 7.1 mm (seed 2) RMS over 5-10 s, SE3 6.6 and 6.9 mm.  Judged at the told lag
  (``pole_lag_margin=False``), the margin's lower omega_att put the PX4 SIH vehicle (omega_att tau_f
  = 1/(2 L) = 1/3) at k1/2, and its z into a limit cycle (theta_bar_hat swinging across its whole
  interval, 526 mm RMS, SE3 19; 27 mm judged at L tau), which is why L = 1 was once the default
  under noise.  The yaw axis (``max_yaw_moment``, the largest yaw moment the rotors add about
  hover): a quadrotor's yaw moment is its rotors' drag torque, 0.20 of its tilt moment on
  RotorPy's Hummingbird, 0.12 on its PX4 SIH vehicle (0.6-1.1 on the Crazyflies), and the scalar gains (43)-(44) pass as much attitude noise to body z as to
  the tilt axes; on the Hummingbird that noise (0.07 N m, 0.56 of max_yaw_moment) moved each
  rotor's force by twice what the tilt noise did and put a rotor at its lower limit on 15 % of the
  samples.  Where the scalar gains' yaw noise torque exceeds half the budget NOISE_TORQUE_FRACTION
  max_yaw_moment, body z gets the yaw-axis gains (c2_yaw_ratio, c1_yaw_ratio) of a yaw bandwidth
  omega_yaw, zeta = 1, chosen like omega_att (noise.py yaw_bandwidth), at least the slowest the
  scalar kq allows (c1 on body z at 0.1 c1): on the family's noise draws the Hummingbird went
  10.1/7.1 -> 5.1/4.8 mm, the PX4 SIH vehicle 27/11 -> 9.6/6.9 mm (SE3 6.6/6.9 and 19/19), no
  rotor at a limit.  Without noise the derivation is unchanged.
* Sampled projection of theta_hat (``theta_clip``, default on): the Euler step of (38) is clipped
  to [-(B + eps), B + eps], where p1 of Lemma 1 keeps theta_bar_hat in continuous time (a
  saturated transient's step overshot the projection's band, params/variants.py).
* Estimate bounds (``estimate_bounds``, default on): the projections of mu1_hat, vartheta1_hat,
  vartheta2_hat onto [0, epsilon], [0, c2 nu_eps], [0, c2] (params/variants.py).
"""
from __future__ import annotations

import math

import numpy as np

from . import noise as noise_model, variants
from ..errors import ParameterError
from ..checks import finite

__all__ = ["derive", "print_derivation", "MOMENT_RESERVE", "ENDURANCE", "NU_EPS", "B_RATE_DIVISOR",
           "B_RATE_DIVISOR_GATED", "THETA_RATE_DIVISOR", "THETA_RATE_DIVISOR_GATED", "GATE_RATIO", "GATE_TILT_CAP", "B_HAT_RATIO",
           "LAG_UNCERTAINTY", "GATE_FLOOR", "S2_LOOP_SAMPLES", "V_ERR", "PAIR_PHI1_RATIO", "PAIR_V_ERR"]

MOMENT_RESERVE = 0.2          # fraction of the maximum thrust kept for body moments
ENDURANCE = 3600.0            # s, the default flight time over which kappa1, kappa2 stay >= 1/2
# Ratios of the translational loops to omega_att (module docstring)
K3_RATIO, K1_RATIO, PHI1_RATIO, PHI2_RATIO = 1 / 2, 1 / 2, 1.0, 1 / 2
K2_RATIO = 1 / 8              # k2 = K2_RATIO Um
V_ERR = 1.5                   # m/s: the velocity error at which -k1 v_tilde alone fills the box (k1 <= Um/V_ERR)
PAIR_PHI1_RATIO = 0.35        # pair_damping (opt-in, without noise): Phi1's gain 0.35 omega_att ...
PAIR_V_ERR = 1.0              # ... and k1 <= Um / (1 m/s) (derive's docstring)
NU_EPS = 0.5                  # rad/s, the layer of the sign term (45) (0.05 chattered: module docstring)
B_RATE_DIVISOR = 5.0          # the slow pole of the integral action b_hat at k1 / 5 (variant lambda_b) ...
B_RATE_DIVISOR_NOISE = 10.0   # ... and at k1 / 10 under measurement noise (derive's docstring) ...
B_RATE_DIVISOR_GATED = 2.0    # ... and at k1 / 2 with the gate b_hat_gate (the default without noise),
GATE_RATIO = 2.0              # whose radius is b_hat_gate = GATE_RATIO sigma1 (derive's docstring) ...
GATE_TILT_CAP = 12.0          # rad/s^2: ... and at most GATE_TILT_CAP g / (omega_att lambda_b) (derive's docstring)
B_HAT_RATIO = 0.8             # b_hat_bound = B_HAT_RATIO Um: the largest constant push b_hat may cancel
THETA_RATE_DIVISOR = 2.0      # the pole of the theta_hat integral action at k1 / 2 (module docstring) ...
THETA_RATE_DIVISOR_LAGGING = 5.0   # ... or k1 / 5 where the rotors lag at the attitude bandwidth ...
THETA_RATE_DIVISOR_GATED = 1.4     # ... and k1 / 1.4 with (38) gated (theta_gate; derive's docstring)
# the gate's floor rho_min (gate_floor): the gated (38) at its floor learns at rho_min k1/1.4 = k1/5, the lagging
# rotors' pole, and b_hat at its floor at rho_min k1/2 = k1/7.1, below the ungated rule's k1/5 (derive's docstring)
GATE_FLOOR = 0.28             # = THETA_RATE_DIVISOR_GATED / THETA_RATE_DIVISOR_LAGGING (tests/test_variants.py)
LAGGING = 0.75                # omega_att tau > LAGGING: the rotors lag at the bandwidth (omega_att = 1/tau_m gives 1)
NOISE_LAGGING = 0.375         # under measurement noise: k1/2 only where omega_att tau <= NOISE_LAGGING (module docstring)
UM_CAP = 0.5                  # Um <= UM_CAP g by default (module docstring; the um_cap argument)
MOTOR_LAG_FACTOR = 1.0       # omega_att <= MOTOR_LAG_FACTOR / tau_m (2.0 flew the Crazyflie away, F_saturation)
LAG_UNCERTAINTY = 1.5        # ... / (LAG_UNCERTAINTY tau_m): margin for rotors slower than told (module docstring)
S2_LOOP_SAMPLES = 20.0       # the s2 loop's gain k3 + 2 epsilon/sigma2 <= 2 pi f_s / S2_LOOP_SAMPLES (module docstring)


def _positive(name, v):
    return finite(name, v, gt=0)


def _switch(name, v) -> bool:
    """An on/off option: True or False (NumPy's too, or 0 / 1); anything else one ParameterError (a
    string or NaN was truthy, so theta_clip="no" turned the variant on)."""
    if isinstance(v, (bool, np.bool_)) or (isinstance(v, (int, np.integer)) and v in (0, 1)):
        return bool(v)
    raise ParameterError(name, f"must be True or False, got {v!r}")


# the limit of omega_att -> the input that set it (an attitude bandwidth whose gains underflow names it)
_BANDWIDTH_INPUT = {"sample rate": "sample_rate", "motor lag": "motor_time_constant", "attitude noise": "noise"}


def derive(mass, mass_uncertainty, J, max_thrust, sample_rate, motor_time_constant=None,
             disturbance_bound=None, g: float = 9.81, yaw_axis_gains: bool | None = None,
             endurance: float = ENDURANCE, um_cap: float = UM_CAP,
             kappa_floor: float | None = variants.KAPPA_FLOOR, leak_time: float | None = None,
             integral_action: bool | None = None, yaw: bool = False,
             compensated_lag: float | None = None, noise: dict | None = None,
             max_moment: float | None = None, max_yaw_moment: float | None = None, estimate_bounds: bool = True,
             heavy_reserve: float | None = None,
             lag_uncertainty: float | None = None, pole_lag_margin: bool = True,
             theta_clip: bool = True, integral_gate: bool = True,
             gate_tilt_cap: float | None = GATE_TILT_CAP, theta_gate: bool = False, gate_floor: bool = False,
             mu1_dead_zone: bool | None = None, drag_ned=None,
             s2_loop_samples: float | None = S2_LOOP_SAMPLES, pair_damping: bool = False) -> tuple[dict, dict]:
    """The field values of Params (``Params.for_vehicle`` builds and validates them) for a vehicle of nominal ``mass`` [kg] known within +- ``mass_uncertainty`` (a fraction,
    0 <= d < 0.5), diagonal inertia ``J`` [kg m^2] (3 numbers), ``max_thrust`` [N] (all rotors),
    controller ``sample_rate`` [Hz], optional rotor ``motor_time_constant`` [s] and a bound
    ``disturbance_bound`` [m/s^2] on the unmodelled acceleration b(t) (default 0.05 g).
    ``endurance`` [s] is the flight time over which the adaptive layers kappa1, kappa2 (17), (31),
    which only decrease, are kept >= 1/2 in the worst case (default 1 h).
    ``um_cap`` caps the box of F (9) at Um <= um_cap g (default 1/2; Theorem 1 needs Um < g, so
    0 < um_cap < 1): a larger cap widens the envelope Um - um1 of the reference's acceleration
    where the thrust allows, at the price of larger tilts (up to atan(sqrt(2) um_cap / (1 - um_cap))).
    ``yaw_axis_gains=True`` turns on tpv_sym's per-axis extension of (43)-(44) (attitude.py) with
    the yaw gains derived from J3 (module docstring); False keeps the paper's scalar gains (None:
    as ``yaw``).  ``yaw=True`` is the yaw recipe in one setting: the law follows the reference's
    yaw (yaw_tracking = 1, extraction.py) with the yaw-axis gains (unless ``yaw_axis_gains`` says
    otherwise) and the shortest-rotation attitude error (shortest_rotation = 1, attitude.py),
    without which a heading reference ramping past +-pi turns the long way round.
    ``kappa_floor`` (default 0.5) turns on tpv_sym's kappa leaks (params/variants.py): kappa1, kappa2
    leak toward kappa(0) and stay >= kappa_floor kappa(0) for ever (on RotorPy's Crazyflie hover
    the flight is unchanged to 4 digits); None keeps the paper's (17), (31).  ``leak_time`` [s]
    (default None, off) turns on the sigma-modification of (37), (46)-(47): mu1_hat,
    vartheta1_hat, vartheta2_hat forget over leak_time and stay bounded under measurement noise
    (with 20 s, the noise-free Crazyflie hover's RMS error after the transient went from 1.49 to
    1.90 mm, which is why it is not the default).  Returns
    ``integral_action`` (default None: True) turns on tpv_sym's integral action (variant lambda_b,
    translational.py): b_hat removes the constant horizontal part of b(t), so a steady drag beyond
    ``disturbance_bound`` no longer makes the vehicle drift (measured in
    tpv_sym/integrations/README.md); lambda_b = K_P k1 / B_RATE_DIVISOR_GATED with the gate
    (below, the default without noise), K_P k1 / B_RATE_DIVISOR without it: near hover
    b_hat' = lambda_b tanh(s1) against f_d's linear gain K_P, the slow pole lambda_b/K_P = k1/2
    (ungated k1/5),
    and k1/10 under ``noise`` (B_RATE_DIVISOR_NOISE) where the noise's ratio sets k1 (k1 > K1_RATIO
    k3; where Um/V_ERR caps k1 at or below K1_RATIO k3 the gated pole is k1/2 under noise too:
    params/noise.py, rule and flights): the noise derivation's loops (k1 = 0.75 k3,
    K_P at omega_translational) leave the integrator less margin, and at k1/5 the brushless
    Crazyflie's hover under RotorPy's mocap noise grew into a 0.4 Hz oscillation of p_tilde and
    b_hat (832 mm RMS for t >= 5 s, seed 1, with lag_uncertainty 1, 391 mm with 1.5; 837 mm with
    the same parameters and exact measurements, so the loop's margin and not the noise; no F
    saturation, no supervisor action); at k1/10 4.7 and 4.1 mm on seeds 1 and 2 (below);
    b_hat_bound = B_HAT_RATIO Um, the largest constant push it cancels (crazyflow's 2 m/s wind
    is up to 0.68 Um on the cf2x_L250); the supervisor freezes b_hat while F saturates.  False
    keeps the paper's (15).  ``integral_gate`` (default True)
    adds the integral action's gate b_hat_gate = 2 sigma1 (GATE_RATIO; translational.py): b_hat'
    times r/sqrt(r^2 + 2 V1T), the full rate near s1 = 0 and less while ||s1|| is far outside r
    (a start's transient), and with the gate the pole is k1/2 (B_RATE_DIVISOR_GATED): the
    ungated k1/5 left the start's windup a tail over the whole flight (RotorPy's Hummingbird
    hover 0.066 mm RMS after 5 s, SE3 0.0066), and ungated k1/2 wound b_hat up into a limit
    cycle (the brushless Crazyflie, 149 mm).  r = sigma1 gated a take-off into wind too hard
    (V1T holds the climb's vertical s1: crazyflow's cf2x_L250, 24 -> 68 mm, stock 62.5; 2 sigma1:
    24.6 mm), and 3 sigma1 left the PX4 SIH vehicle 20 % heavy with slow rotors at a rotor limit
    on 23 % of the samples after 5 s (2 sigma1: 7 %).  ``gate_tilt_cap`` [rad/s^2] (default
    GATE_TILT_CAP = 12; None: off) caps r at gate_tilt_cap g / (omega_att lambda_b): outside the
    layer b_hat' is at most ~lambda_b r (rho ||tanh s1|| <= ~r), a rate of F that the attitude
    follows as the tilt rate lambda_b r / g at its bandwidth omega_att, so omega_att lambda_b r / g
    is the tilt acceleration b_hat's swing asks for.  At 2 sigma1 that is 19.8 rad/s^2 on RotorPy's
    Hummingbird (omega_att at its 60 rad/s cap, lambda_b = 99 m/s^3): a start into wind first learnt
    the offset's s1, then swung round to the wind and through Phi1's layer, and its rotor commands
    changed 3.3 times as fast as SE3's on average (seed 1; 2.5 with the cap, r = 1.21 sigma1); every
    other vehicle file of RotorPy and crazyflow asks 0.45-4.6 rad/s^2, so the cap leaves them at
    2 sigma1 (an absolute cap on lambda_b r would also bind the brushless Crazyflie, whose circle
    needs b_hat to follow the rotor drag: 21/32 -> 34/134 mm).  tpv_sym/params/README.md has the
    flights.
    Under ``noise`` (k1 > K1_RATIO k3) the pole stays k1/10, gated (RotorPy's mocap noise, seed 1: the Crazyflie
    7.19 -> 6.37 mm, Hummingbird 6.61 -> 6.06, PX4 SIH 10.7 -> 10.35, brushless 4.71 -> 4.66,
    command rates within 4 %).  False keeps the ungated rule (k1/5, k1/10 under noise).
    ``theta_gate`` (default False) gates the mass estimate (38) by the same rho (variant theta_gate,
    translational.py; only with the gate on): the form whose whole V' the verifier certifies (entry
    "21, 38 (variant lambda_b, b_hat_gate, theta_gate)"); the default, (38) ungated under the gate,
    is certified in its b_hat terms only ((rho - 1) theta_tilde Upsilon is left in V').  Gated, the
    mass estimate learns at rho < 1 while V1T is large, so its pole near hover is k1/1.4
    (THETA_RATE_DIVISOR_GATED) instead of k1/2 where the rotors keep up, without noise (under noise
    the rule is unchanged): at k1/2 gated, 18 of RotorPy's 40 heavy/rest/hover/wind/beyond rows were
    more than 10 % worse than the default (the PX4 SIH vehicle's hover 0.17 -> 0.36 mm), at k1/1.4
    7 worse and 16 better; ungated, the faster pole oscillates the Crazyflies' z (the Crazyflie's
    take-off 2.17 mm at k1/1.4 ungated, 0.27 gated).  Not the default because of the mismatch: the
    PX4 SIH vehicle 20 % heavy starts its circle with rho ~ 0.09, learns the mass late, sags 0.74 m
    (0.20 m ungated) and ends the transient after 5 s with a rotor at a limit on 32-35 % of the late
    samples (tpv_sym/params/README.md has the flights).
    ``gate_floor`` (default False; only with ``theta_gate``) adds the gate's floor b_hat_gate_floor =
    rho_min = GATE_FLOOR = THETA_RATE_DIVISOR_GATED/THETA_RATE_DIVISOR_LAGGING = 0.28 (translational.py):
    both rates times rho_min + (1 - rho_min) rho, the derivative of Gamma_f = rho_min V1T + (1 - rho_min)
    Gamma, so the whole V' stays certified (verify, entries "(variant ..., b_hat_gate_floor)").  The
    reason for 0.28: at its floor the gated (38) still learns at k1/5, the pole the rule gives lagging
    rotors, instead of rho ~ 0.09 of k1/1.4 at a start far off, and b_hat at k1/7.1, slower than the
    ungated rule's k1/5 (which did not wind b_hat into a limit cycle).  Not the default: on the PX4
    SIH vehicle's mismatch it learns the mass sooner but winds b_hat up further (tpv_sym/params/README.md
    has the flights).
    ``pair_damping`` (default False; without ``noise`` only, ignored under it) sets Phi1's gain
    inside its layer at PAIR_PHI1_RATIO = 0.35 omega_att (sigma1 = um1/(0.35 omega_att), so the gate
    radius GATE_RATIO sigma1 widens with it) and caps k1 at Um/(PAIR_V_ERR = 1 m/s) instead of
    Um/(1.5 m/s).  Linearised about hover, one horizontal axis has the loop (s + k1)(s^2 + (K2 - k1)
    s + K2 K_P), K2 = k3 + um2/(kappa2 sigma2) ~ omega_att and K_P = k2 + um1/sigma1: with K_P ~
    omega_att the pair sits at the attitude bandwidth, whose lag leaves it lightly damped (RotorPy's
    Crazyflie: a 0.6 s period decaying at 0.6/s, most of its hover's error after 5 s); below it the
    pair is damped and a faster k1 pole fits.  k1 alone at Um/(1 m/s) is worse (theta_hat's pole k1/2
    puts the Crazyflie's take-off's z into a 140 mm cycle, 0.44 mm default), Phi1's gain alone at
    0.4 omega_att too (its hover 1.03 mm).  The saturation of F that the faster k1 reaches under a
    push (1.5 m/s^2 on the Crazyflie) is flown through by the recovery supervisor, as the integrations
    fly (Controller(recovery=True)); without it the sampled step's hold freezes xc for good
    (tests/test_variants.py).  Opt-in: on RotorPy's 56 noise-free rows 38 are better (the Crazyflie's
    hover 0.47 -> 0.09 mm, its 20 % heavy flight 33 -> 7.6 mm) and 14 worse, all moving paths (the
    Hummingbird's circle 0.10 -> 0.16 mm, the PX4 SIH circle 0.29 -> 0.50 mm, its mismatch on seed 2
    26 -> 33 mm); in crazyflow all 12 hover, circle and mismatch flights are worse (F at its box on
    4-14 % of the samples; cf2x_P250's hover 1.7 -> 41 mm); tpv_sym/integrations/README.md has the
    flights.  Its faster k1 reaches F's box where the earlier rule did not: fly it with
    Controller(recovery=True).
    ``compensated_lag`` [s]: the time constant with which the rotors follow the law's command
    after a rotor-lag compensation outside the law (the RotorPy adapter's lag_compensation);
    the attitude bandwidth keeps tau_m's rule, the pole of theta_hat's integral action takes the
    lag the law sees (module docstring); it needs ``motor_time_constant`` and is at most that (a
    compensation shortens the rotors' lag): anything else is a ParameterError.
    ``noise`` (default None: exact measurements) is the measurement noise the controller sees, a
    dict of standard deviations per axis and sample at ``sample_rate``: "position" [m], "velocity"
    [m/s], "attitude" [rad], "rate" [rad/s] (missing keys 0), with ``max_moment`` [N m], the
    largest roll/pitch moment the rotors add about hover: the bandwidths are then chosen so that
    the noise passed to the torque stays a small fraction of it (noise.py, rule and reason),
    and the dead-zones of the adaptations are set at the noise level.  ``mu1_dead_zone`` (with
    ``noise``; default None: only when ``estimate_bounds`` is False): the dead-zone of (37) on
    ||s2|| (s2_dead_zone); with the projection of mu1_hat onto [0, epsilon] on, mu1_hat is bounded
    without it, and on RotorPy's mocap noise the dead-zone cost the PX4 SIH vehicle's hover 21-22 %
    (seeds 1 / 2: 10.35 / 7.67 mm with it, 8.18 / 5.97 without; the other three within 2 %, mean
    command rate +1-4 %; 60 s, seed 1: 5.14 -> 4.62 mm, mu1_hat settled below its bound;
    tpv_sym/params/README.md); the dead-zone of (46)-(47) (Omega_dead_zone)
    stays, it keeps the command rate 5-20 % lower.  ``estimate_bounds``
    (default True) turns on tpv_sym's projections of mu1_hat, vartheta1_hat, vartheta2_hat onto
    bounded sets (params/variants.py: epsilon, c2 nu_eps, c2); False keeps (37), (46)-(47).  ``heavy_reserve`` (a fraction <= MOMENT_RESERVE, default None = off): the low thrust-to-weight
    rule of Um (module docstring).
    ``lag_uncertainty`` L >= 1 (default None: LAG_UNCERTAINTY = 1.5): the rotors may be up to L
    times slower than ``motor_time_constant``; the attitude bandwidth is capped at 1/(L tau_m)
    (module docstring; 1 is the rule without a margin).  ``pole_lag_margin`` (default True): under
    ``noise`` theta_hat's pole rule judges the lag at L tau (the slowest rotors the margin allows);
    False judges it at the told tau (module docstring: the PX4 SIH vehicle's 526 mm).
    ``max_yaw_moment`` [N m] (with ``noise``; default None: off): the largest yaw moment the rotors
    add about hover, for the yaw rule under noise (module docstring, noise.py).
    Under ``noise`` the integral action stays on, at its pole k1/10 (above): on the family's noise
    draws with a 2 m/s wind added it holds the brushless Crazyflie at 4.8 mm, the Crazyflie at 12.9
    and the Hummingbird at 42.3 (321, 52.8 and 205 mm without it, seed 1), at a cost on the still noise hovers (seeds 1 / 2, mm, with / without): Crazyflie
    7.2 / 6.3 against 6.0 / 4.5, brushless 4.7 / 4.1 against 4.3 / 3.8, Hummingbird 6.6 / 6.2
    against 5.1 / 4.8, PX4 SIH 10.7 / 8.0 against 9.6 / 6.9 (tpv_sym/params/README.md).
    ``theta_clip`` (default True) turns on tpv_sym's sampled projection of theta_bar_hat
    (params/variants.py; False keeps the paper's Euler step of (38)).  The switches (yaw,
    yaw_axis_gains, estimate_bounds, pole_lag_margin, theta_clip, integral_action, integral_gate, theta_gate,
    pair_damping) take
    True or False (or 0 / 1), ``gate_tilt_cap`` a number > 0 or None;
    ``drag_ned`` (default None: off): the vehicle's known linear drag (D_xy, D_z) [1/s] in the paper's
    inertial frame (NED), b = -diag(D_xy, D_xy, D_z) v_ned + b_v: the drag extension (drag_ned_xy,
    drag_ned_z; translational.py) compensates it in f_d (15), and um1 still bounds the rest b_v
    (integrations/rotorpy.py rotor_drag_ned derives it from RotorPy's k_d, k_z).
    ``s2_loop_samples`` N (default S2_LOOP_SAMPLES = 20; None: off, the rule sigma2 = 2 epsilon /
    omega_att alone): sigma2 is at least 2 epsilon / (2 pi f_s / N - k3), so that the s2 loop's
    linear gain k3 + um2/(kappa2 sigma2) stays within 2 pi f_s / N as mu1_hat grows um2 to 2 epsilon
    (module docstring: the Hummingbird's 13.5 Hz dither with a heavier, slower vehicle).
    ``max_moment`` and ``max_yaw_moment`` only with ``noise`` (without it they would be ignored):
    anything else is a ParameterError.  Returns
    (fields, derivation): the Params fields and {name: (value, reason)} (module docstring)."""
    m = _positive("mass", mass)
    g = _positive("g", g)
    d = mass_uncertainty
    if isinstance(d, bool) or not isinstance(d, (int, float)) or not math.isfinite(d) or not 0 <= d < 0.5:
        raise ParameterError("mass_uncertainty", f"must be a fraction in [0, 0.5), got {d!r}")
    try:
        J = tuple(_positive("J", float(j)) for j in J)
    except (TypeError, ValueError):
        raise ParameterError("J", f"must be 3 numbers (diagonal inertia, kg m^2), got {J!r}") from None
    if len(J) != 3:
        raise ParameterError("J", f"must be 3 numbers (diagonal inertia, kg m^2), got {len(J)}")
    Tmax = _positive("max_thrust", max_thrust)
    fs = _positive("sample_rate", sample_rate)
    tau = None if motor_time_constant is None else finite("motor_time_constant", motor_time_constant, ge=0, unit="s")
    tau_seen = tau if compensated_lag is None else finite("compensated_lag", compensated_lag, ge=0, unit="s")
    if compensated_lag is not None and not (tau and tau_seen <= tau):
        # a compensation makes the rotors follow faster than tau_m, never slower; without tau_m there is
        # nothing it compensates (the pole rule would judge a lag the bandwidth rule never saw)
        raise ParameterError("compensated_lag", f"{tau_seen:g} s must be <= motor_time_constant (the rotors' lag "
                             "that the compensation shortens), got motor_time_constant="
                             f"{motor_time_constant!r}; leave compensated_lag out for uncompensated rotors")
    E = _positive("endurance", endurance)
    yaw, estimate_bounds = _switch("yaw", yaw), _switch("estimate_bounds", estimate_bounds)
    pole_lag_margin, theta_clip = _switch("pole_lag_margin", pole_lag_margin), _switch("theta_clip", theta_clip)
    integral_gate, theta_gate = _switch("integral_gate", integral_gate), _switch("theta_gate", theta_gate)
    gate_floor = _switch("gate_floor", gate_floor)
    pair_damping = _switch("pair_damping", pair_damping)
    if mu1_dead_zone is not None:
        mu1_dead_zone = _switch("mu1_dead_zone", mu1_dead_zone)
        if mu1_dead_zone and noise is None:
            raise ParameterError("mu1_dead_zone", "True is used only with noise= (the dead-zone sits at the noise "
                                 "level, params/noise.py); without noise it would be ignored")
    if gate_tilt_cap is not None:
        gate_tilt_cap = finite("gate_tilt_cap", gate_tilt_cap, gt=0, unit="rad/s^2")
    if integral_action is not None:
        integral_action = _switch("integral_action", integral_action)
    if yaw_axis_gains is not None:
        yaw_axis_gains = _switch("yaw_axis_gains", yaw_axis_gains)
    if noise is None:             # the noise-aware rules' inputs would be ignored without noise
        for name, v in (("max_moment", max_moment), ("max_yaw_moment", max_yaw_moment)):
            if v is not None:
                raise ParameterError(name, f"is used only with noise= (the noise-aware rules, params/noise.py); "
                                     f"without noise it would be ignored, got {v!r}")
    if isinstance(um_cap, bool) or not isinstance(um_cap, (int, float)) or not 0 < um_cap < 1:
        raise ParameterError("um_cap", f"must be a fraction of g in (0, 1) (Theorem 1 needs Um < g), got {um_cap!r}")
    b = 0.05 * g if disturbance_bound is None else finite("disturbance_bound", disturbance_bound, ge=0, unit="m/s^2")
    yaw_axis_gains = bool(yaw) if yaw_axis_gains is None else yaw_axis_gains
    D = {}

    def put(name, value, reason):
        D[name] = (float(value), reason)
        return float(value)

    # -- mass estimate and projection (6)-(8), (38)
    th_lo, th_hi = 1 / (m * (1 + d)), 1 / (m * (1 - d))
    theta0 = put("theta0", (th_lo + th_hi) / 2, f"centre of 1/m over m in [{m * (1 - d):.4g}, {m * (1 + d):.4g}] kg")
    B = put("proj_B", max((th_hi - th_lo) / 2, 0.01 * theta0),
            "half width of that interval (at least 1 % of theta0), so |1/m - theta0| <= B (Lemma 1)")
    eps = put("proj_eps", 0.1 * B, "transition band of the projection, 0.1 B: theta_hat stays within B + eps (p1)")
    put("theta_bar_hat0", 1 / m - theta0, "theta_hat(0) = 1/m of the nominal mass")
    put("proj_delta", 0.1 * g, "smoothing of (8), a tenth of the scale theta T ~ g of theta_hat Upsilon")
    th_min = theta0 - B - eps
    # -- saturation Um of F (9): thrust at the worst corner of the box within (1 - reserve) Tmax
    if heavy_reserve is None:       # the reserve at theta_hat's lower edge (the heaviest mass it can reach)
        edges = {"theta_hat_min": (th_min, MOMENT_RESERVE)}
    else:                           # low thrust-to-weight rule: the reserve at the nominal mass, less at the edge
        if isinstance(heavy_reserve, bool) or not isinstance(heavy_reserve, (int, float)) or \
                not 0 <= heavy_reserve <= MOMENT_RESERVE:
            raise ParameterError("heavy_reserve", f"must be a fraction in [0, {MOMENT_RESERVE:g}] (the thrust kept "
                                 f"for moments at the heaviest mass), got {heavy_reserve!r}")
        edges = {"the nominal mass": (1 / m, MOMENT_RESERVE), "theta_hat_min": (th_min, heavy_reserve)}
    um_thrust = math.inf
    for where, (th, r) in edges.items():
        c = (1 - r) * Tmax * th
        if c <= g:
            raise ParameterError("max_thrust", f"{Tmax:.4g} N cannot hold the mass {1 / th:.4g} kg ({where}) with "
                                 f"{r:.0%} left for moments: need max_thrust > {g / ((1 - r) * th):.4g} N"
                                 + (" (heavy_reserve lowers the reserve at the heaviest mass)"
                                    if heavy_reserve is None else ""))
        um_thrust = min(um_thrust, (-2 * g + math.sqrt(4 * g * g - 12 * (g * g - c * c))) / 6)
    how = " and ".join(f"{1 - r:.0%} of max_thrust at {where}" for where, (th, r) in edges.items())
    Um = put("Um", min(um_thrust, um_cap * g),
             f"largest box with the thrust sqrt(2 Um^2 + (g + Um)^2)/theta within {how} "
             f"({um_thrust:.4g}), at most um_cap g = {um_cap:g} g")
    um1 = 2 * b if b > 0 else 0.1 * Um
    um1 = put("um1", min(um1, Um / 2), f"2 sup||b|| = {2 * b:.4g} (Assumption 2 needs > {b:.4g}), at most Um/2; "
              f"leaves Um - um1 for the reference's acceleration")
    if not um1 > b:
        raise ParameterError("disturbance_bound", f"sup||b|| = {b:.4g} m/s^2 needs um1 > sup||b|| but um1 <= Um/2 = "
                             f"{Um / 2:.4g} for this thrust (Assumption 2)")
    put("max_reference_acceleration", Um - um1, "Assumption 2: sup||v_d'|| <= Um - um1 (not a law parameter)")
    # -- attitude (43)-(47)
    limits = {"sample rate (2 pi f_s / 20)": 2 * math.pi * fs / 20, "cap": 60.0}
    if integral_action is None:
        integral_action = True
    # the same margin with or without noise (theta_hat's pole rule judges L tau under noise)
    lag_u = LAG_UNCERTAINTY if lag_uncertainty is None else finite("lag_uncertainty", lag_uncertainty, ge=1)
    if tau:       # the rotors may be up to lag_u times slower than tau_m says (module docstring)
        limits[f"motor lag ({MOTOR_LAG_FACTOR:g} / ({lag_u:g} tau_m), lag_uncertainty)"] = MOTOR_LAG_FACTOR / (lag_u * tau)
    sig = noise_model.check(noise, max_moment)
    Jr = max(J[0], J[1])
    if sig is not None:
        limits["attitude noise"] = noise_model.attitude_bandwidth(sig, Jr, max_moment)
    why = min(limits, key=limits.get)
    w_att = put("omega_att", limits[why], f"attitude bandwidth, limited by the {why} (not a law parameter)")
    if not Jr * w_att ** 2 > 0:   # kq (44) underflows: name the input, not kq
        name = next((v for k, v in _BANDWIDTH_INPUT.items() if why.startswith(k)), "sample_rate")
        if name == "motor_time_constant" and lag_uncertainty is not None and lag_u > LAG_UNCERTAINTY:
            name = "lag_uncertainty"
        raise ParameterError(name, f"leaves an attitude bandwidth of {w_att:.3g} rad/s (limited by the {why}), "
                             f"whose gain kq = J_ref omega_att^2 (44) is 0 in double precision")
    put("c2", 2 * w_att * Jr, "2 zeta omega_att J_ref, zeta = 1, J_ref = max(J1, J2)")
    put("c1", w_att / 2, "omega_att / 2: q_tilde decays at omega_att/4 on Omega = 0")
    put("kq", Jr * w_att ** 2, "2 J_ref omega_att^2 - c1 c2 (linearised (44))")
    yaw_noise = None
    if sig is not None and max_yaw_moment is not None:
        M3 = finite("max_yaw_moment", max_yaw_moment, gt=0, unit="N m")
        # the scalar gains pass J_ref omega_att^2 sigma_q + 2 J_ref omega_att sigma_w to body z (noise.py); where
        # that exceeds the yaw budget, the yaw-axis gains at the yaw bandwidth the budget allows
        if yaw_axis_gains or noise_model.attitude_torque(sig, Jr, w_att) > noise_model.NOISE_TORQUE_FRACTION * M3 / 2:
            yaw_noise = noise_model.yaw_bandwidth(sig, J[2], M3, Jr * w_att ** 2, w_att / 2)
            if yaw_noise[0] >= w_att and not yaw_axis_gains:
                yaw_noise = None
    if yaw_noise is not None:
        w3, floored = yaw_noise
        w3 = min(w3, w_att) if yaw_axis_gains else w3
        put("omega_yaw", w3, "yaw bandwidth under the measurement noise: the yaw noise torque <= a fraction of "
            "max_yaw_moment" + (" (not met: the slowest the scalar kq allows)" if floored else "")
            + " (noise.py; not a law parameter)")
        c2_3 = 2 * J[2] * w3
        put("c2_yaw_ratio", c2_3 / (2 * w_att * Jr), "yaw rule under noise: c2 on body z = 2 zeta omega_yaw J3 "
            "(zeta = 1), ratio to c2")
        put("c1_yaw_ratio", max((2 * J[2] * w3 ** 2 - Jr * w_att ** 2) / c2_3, noise_model.YAW_C1_FLOOR * w_att / 2)
            / (w_att / 2), "yaw rule under noise: c1 on body z so that c1_3 c2_3 + kq = 2 J3 omega_yaw^2, ratio to c1")
    elif yaw_axis_gains:
        # the body z axis with the same omega_att, zeta = 1 as the tilt axes: c2_3 = 2 omega_att J3,
        # c1_3 c2_3 + kq = 2 J3 omega_att^2 (kq stays scalar), so c1_3 = omega_att (1 - J_ref / (2 J3))
        put("c2_yaw_ratio", J[2] / Jr, "extension (yaw_axis_gains): c2 on body z = 2 zeta omega_att J3, ratio J3/J_ref")
        r1 = 2 - Jr / J[2]
        put("c1_yaw_ratio", max(r1, 0.1), "extension (yaw_axis_gains): c1 on body z = omega_att (1 - J_ref/(2 J3)) "
            "so that c1_3 c2_3 + kq = 2 J3 omega_att^2, ratio 2 - J_ref/J3" + ("" if r1 >= 0.1 else
                                                                          " (floored at 0.1: J3 < J_ref/1.9)"))
    if yaw:
        put("yaw_tracking", 1.0, "the yaw recipe (yaw=True): the law follows the reference's yaw (64)")
        put("shortest_rotation", 1.0, "the yaw recipe (yaw=True): the attitude error of (44) by the shorter "
            "rotation, so a heading that ramps past +-pi does not turn the long way round")
    put("nu_eps", NU_EPS, f"smoothing of the sign term (45) for a sampled law, {NU_EPS:g} rad/s: its rate gain "
        "vartheta_hat/nu_eps stays near c2 as vartheta_hat grows (46)-(47)")
    put("lambda_vartheta1", 0.1 * Jr * w_att, "slow growth of vartheta1_hat (46), scaled by the inertia")
    put("lambda_vartheta2", 0.1 * Jr, "slow growth of vartheta2_hat (47), scaled by the inertia")
    put("vartheta1_hat0", 0.0, "no torque disturbance assumed at the start")
    put("vartheta2_hat0", 0.0, "no torque disturbance assumed at the start")
    # -- translational (12)-(37): at the bandwidth w_tr (omega_att, or lower under noise)
    w_tr = w_att
    if sig is not None:
        w_tr = put("omega_translational", noise_model.translational_bandwidth(sig, Jr, max_moment, w_att),
                   "translational bandwidth under the measurement noise: the noise of s1 through Phi1, the s2 "
                   "loop and omega_d (66) to the torque <= a fraction of max_moment (noise.py; not a law "
                   "parameter)")
    k3 = put("k3", K3_RATIO * w_tr, f"s2 -> 0 at {K3_RATIO:.3g} omega_att, slower than the attitude"
             + ("" if sig is None else " (omega_translational under noise)"))
    k1_ratio = K1_RATIO if sig is None else noise_model.K1_RATIO
    damped = pair_damping and sig is None          # pair_damping (derive's docstring): noise-free only
    v_err = PAIR_V_ERR if damped else V_ERR
    k1 = min(k1_ratio * k3, Um / v_err)
    put("k1", k1, f"p_tilde -> 0 on s1 = 0 at min({k1_ratio:.3g} k3, Um/({v_err:g} m/s)): slower than s2, and "
        f"-k1 v_tilde of (15) fills the box only at a velocity error of {v_err:g} m/s"
        + ("" if sig is None else " (the ratio under noise: noise.py)")
        + (" (pair_damping; beyond it F saturates and the recovery supervisor flies on)" if damped else ""))
    phi1 = PAIR_PHI1_RATIO if damped else PHI1_RATIO
    k2 = put("k2", K2_RATIO * Um, f"the saturated term of f_d (15) uses {K2_RATIO:.3g} of the box")
    put("kappa1_0", 1.0, "kappa1(0) = 1; sigma1 sets the layer")
    put("kappa2_0", 1.0, "kappa2(0) = 1; sigma2 sets the layer")
    sigma1 = put("sigma1", um1 / (phi1 * w_tr),
        f"Phi1 (16) gain um1/(kappa1 sigma1) = {phi1:.3g} omega_att inside its layer"
        + ("" if sig is None else " (omega_translational under noise)")
        + (": pair_damping, the pair s^2 + (K2 - k1) s + K2 K_P of (15), (29) below the attitude loop"
           if damped else ""))
    eps2 = put("epsilon", um1, "um2(0) = epsilon = um1: Phi2 as strong as Phi1")
    put("mu1_hat0", 0.0, "mu1_hat(0) = 0, um2 = mu1_hat + epsilon")
    sigma2 = eps2 / (PHI2_RATIO * w_tr)
    why2 = (f"Phi2 (30) gain um2/(kappa2 sigma2) = {PHI2_RATIO:.3g} omega_att inside its layer"
            + ("" if sig is None else " (omega_translational under noise)"))
    if s2_loop_samples is not None:
        # mu1_hat (37) grows um2 up to 2 epsilon (its bound), so the s2 loop's linear gain at s2 = 0 reaches
        # k3 + 2 epsilon/sigma2 (kappa2 = 1): keep that within the sampled limit of the attitude that realises F
        # (module docstring: the Hummingbird's 1.5 omega_att dithered at 13.5 Hz with a slower, heavier vehicle)
        n2 = finite("s2_loop_samples", s2_loop_samples, gt=0)
        w2 = 2 * math.pi * fs / n2
        if not w2 > k3:
            raise ParameterError("s2_loop_samples", f"{n2:g} leaves the s2 loop 2 pi f_s / s2_loop_samples = "
                                 f"{w2:.4g} rad/s, not above k3 = {k3:.4g}")
        if k3 + 2 * eps2 / sigma2 > w2:
            sigma2 = 2 * eps2 / (w2 - k3)
            why2 = (f"the s2 loop's gain k3 + 2 epsilon/sigma2 (um2 at mu1_hat's bound, kappa2 = 1) = 2 pi f_s / "
                    f"{n2:g} = {w2:.4g} rad/s, the sampled limit (s2_loop_samples; {PHI2_RATIO:.3g} omega_att at "
                    f"um2(0) would give {k3 + 2 * PHI2_RATIO * w_tr:.4g})")
    sigma2 = put("sigma2", sigma2, why2)
    put("lambda1", 0.5 / (E * um1 * sigma1),
        f"kappa1 >= 1/2 for the endurance {E:g} s in the worst case |kappa1'| <= lambda1 um1 sigma1 (17)")
    put("lambda_mu1", 0.05, "slow growth of mu1_hat (37)")
    put("lambda2", 0.5 / (E * 2 * eps2 * sigma2),
        f"kappa2 >= 1/2 for {E:g} s in the worst case |kappa2'| <= lambda2 um2 sigma2 (31) while um2 <= 2 epsilon")
    K_P = k2 + um1 / sigma1          # d(-f_d)/ds1 at s1 = 0, kappa1 = 1 (15)-(16)
    lag = w_att * (tau_seen or 0.0)           # the told rotors' phase lag at omega_att is atan(lag)
    # under noise the pole rule judges the slowest rotors the margin allows, L times that lag (module
    # docstring, pole_lag_margin: judged at the told lag, L = 1.5 put the PX4 SIH vehicle at k1/2, 526 mm)
    lag_pole = lag * (lag_u if sig is not None and pole_lag_margin else 1.0)
    # under measurement noise (K_P lowered to omega_translational) k1/2 made the PX4 SIH vehicle's and the
    # brushless Crazyflie's z oscillate (59, 30 mm RMS on RotorPy's mocap noise; k1/5: 12, 4.8 mm): params/noise.py
    # under noise k1/2 only where the rotors keep up with the bandwidth (omega_att tau <= NOISE_LAGGING)
    div = THETA_RATE_DIVISOR if lag_pole <= (LAGGING if sig is None else NOISE_LAGGING) else THETA_RATE_DIVISOR_LAGGING
    # (38) gated (theta_gate) learns at rho < 1 while V1T is large: its pole near hover is k1/1.4 instead of k1/2
    # (the gate also keeps that faster pole from the limit cycles it flew ungated; derive's docstring)
    theta_gated = theta_gate and integral_action and integral_gate and sig is None
    if theta_gated and div == THETA_RATE_DIVISOR:
        div = THETA_RATE_DIVISOR_GATED
    lam = K_P * k1 / (div * m * m * g * g)
    # one forward-Euler step of (38) moves theta_hat by at most lambda_theta Ts sqrt(3) T_worst
    # (|Upsilon| <= T ||tanh s1||); keep that below half the distance from the band's edge to 0
    T_worst = math.sqrt(2 * Um ** 2 + (g + Um) ** 2) / th_min
    lam_step = th_min / (2 * math.sqrt(3) * T_worst / fs)
    put("lambda_theta", min(lam, lam_step),
        f"integral action of (38) near hover: its pole K_I/K_P = k1/{div:g} "
        + (f"(omega_att tau{' L' if lag_pole != lag else ''} = {lag_pole:.3g} <= "
           f"{LAGGING if sig is None else NOISE_LAGGING:g}) " if div == THETA_RATE_DIVISOR else
           f"(omega_att tau = {lag:.3g} <= {LAGGING:g}; (38) gated, theta_gate) " if div == THETA_RATE_DIVISOR_GATED else
           f"(under measurement noise, omega_att tau{' L' if lag_pole != lag else ''} = {lag_pole:.3g} > "
           f"{NOISE_LAGGING:g}) " if sig is not None else
           f"(the rotors lag at the bandwidth: omega_att tau = {lag:.3g} > {LAGGING:g}) ")
        + f"(K_I = lambda_theta m^2 g^2, K_P = k2 + um1/sigma1 = {K_P:.4g})"
        + ("" if lam <= lam_step else f", capped at {lam_step:.4g} so that one Euler step of (38) cannot "
           "take theta_hat halfway from its band to 0"))
    stiff = (k3 + eps2 / sigma2) / fs
    if stiff >= 0.5:
        raise ParameterError("sample_rate", f"{fs:g} Hz is too slow for the translational loops: "
                             f"(k3 + um2/(kappa2 sigma2)) Ts = {stiff:.3g} >= 0.5 (forward Euler of xc)")
    law = {k: v for k, (v, _) in D.items() if k not in ("omega_att", "omega_translational", "omega_yaw",
                                                        "max_reference_acceleration")}
    leaks = variants.leak_fields(law, kappa_floor, leak_time)
    why = {}
    if kappa_floor is not None:
        why.update(kappa1_leak=f"variant: kappa1 >= {kappa_floor:g} kappa1(0) for ever, sigma1/((1 - floor) "
                               "kappa1(0)) (17)",
                   kappa2_leak=f"variant: kappa2 >= {kappa_floor:g} kappa2(0) for ever, sigma2/((1 - floor) "
                               "kappa2(0)) (31)")
    if leak_time is not None:
        why.update(mu1_leak=f"variant: mu1_hat forgets in {leak_time:g} s, 1/(lambda_mu1 leak_time) (37)",
                   vartheta1_leak=f"variant: vartheta1_hat forgets in {leak_time:g} s (46)",
                   vartheta2_leak=f"variant: vartheta2_hat forgets in {leak_time:g} s (47)")
    for name, reason in why.items():
        law[name] = put(name, leaks[name], reason)
    if estimate_bounds:
        for name, value in variants.bound_fields(law).items():
            law[name] = put(name, value, {
                "mu1_hat_bound": "variant: mu1_hat in [0, epsilon], so um2 <= 2 epsilon as the lambda2 rule assumes (37)",
                "vartheta1_hat_bound": "variant: vartheta1_hat in [0, c2 nu_eps]: the sign term's gain in its layer "
                                       "<= c2 (46)",
                "vartheta2_hat_bound": "variant: vartheta2_hat in [0, c2]: its term <= c2 ||omega_tilde|| (47)"}[name])
    if theta_clip:
        law["theta_clip"] = put("theta_clip", 1.0, "variant: the sampled step of (38) clipped to [-(B + eps), B + eps] "
                                "(Lemma 1 p1 in sampled time): a saturated transient's Euler step overshot the band of "
                                "(6)-(8) and threw theta_hat to 0 (the Hummingbird 20 % heavy)")
    if sig is not None:
        zones = noise_model.dead_zones(sig, law, w_tr)
        if not (not estimate_bounds if mu1_dead_zone is None else mu1_dead_zone):
            # mu1_hat's projection onto [0, epsilon] bounds (37) under noise; the dead-zone cost the PX4 SIH
            # vehicle's noisy hover 21-22 % (derive's docstring, mu1_dead_zone)
            zones["s2_dead_zone"] = (0.0, "no dead-zone of (37) (mu1_dead_zone): mu1_hat is bounded by its projection "
                                     f"onto [0, epsilon]; at {zones['s2_dead_zone'][0]:.3g} (the noise level) it cost "
                                     "the hover error under noise (params README)")
        for name, (value, reason) in zones.items():
            law[name] = put(name, value, reason)
    if integral_action:
        gate = integral_gate
        # under noise k1/10 where the noise's position ratio sets k1 (k1 > K1_RATIO k3: the loops' margin); where
        # Um/V_ERR caps k1 below K1_RATIO k3, as without noise, the gated pole k1/2 (params/noise.py)
        capped = gate and k1 <= K1_RATIO * k3
        b_div = (B_RATE_DIVISOR_GATED if capped else B_RATE_DIVISOR_NOISE) if sig is not None \
            else B_RATE_DIVISOR_GATED if gate else B_RATE_DIVISOR
        law["lambda_b"] = put("lambda_b", K_P * k1 / b_div,
                              f"variant (integral action): b_hat' = lambda_b proj(H tanh s1, b_hat), pole near hover "
                              f"lambda_b/K_P = k1/{b_div:g} (K_P = {K_P:.4g}; theta_hat's k1/{div:g})"
                              + (f"; under measurement noise k1 = Um/{V_ERR:g} m/s <= {K1_RATIO:g} k3 (the noise-free "
                                 "position loop): the gated pole (params/noise.py)" if sig is not None and b_div ==
                                 B_RATE_DIVISOR_GATED else
                                 "; under measurement noise (k1 > K1_RATIO k3) k1/5 made a limit cycle" if sig is not None else
                                 "; the gate keeps the faster pole from winding b_hat up outside Phi1's layer" if gate
                                 else "; ungated, k1/2 wound b_hat up into a limit cycle"))
        if gate:
            r = GATE_RATIO * sigma1
            # outside Phi1's layer b_hat' <= ~lambda_b r, a rate of F the attitude follows as the tilt rate
            # lambda_b r / g at the bandwidth omega_att: cap that tilt acceleration (derive's docstring)
            r_tilt = math.inf if gate_tilt_cap is None else gate_tilt_cap * g / (w_att * law["lambda_b"])
            law["b_hat_gate"] = put("b_hat_gate", min(r, r_tilt), "variant (integral action's gate): b_hat' "
                                    f"times r/sqrt(r^2 + 2 V1T), r = {GATE_RATIO:g} sigma1 (Phi1's layer (16) at "
                                    "kappa1(0) = 1): a start's ||s1|| of a few r winds b_hat less, and a climb's "
                                    "vertical s1 does not stop it learning a wind"
                                    + (f"; at most gate_tilt_cap g/(omega_att lambda_b) = {r_tilt:.4g} "
                                       f"({r_tilt / sigma1:.3g} sigma1): b_hat's largest rate lambda_b r outside the "
                                       f"layer asks a tilt acceleration omega_att lambda_b r/g <= {gate_tilt_cap:g} "
                                       "rad/s^2 (its swing through a start into wind roughened the rotor commands)"
                                       if r_tilt < r else ""))
            if theta_gate:
                law["theta_gate"] = put("theta_gate", 1.0, "variant (the gate on (38) too): theta_bar_hat' times the "
                                        "same rho as b_hat', so that the gate's Lyapunov function Gamma(V1T) + ... "
                                        "cancels the mass estimate's cross term (translational.py; verify, entry "
                                        "'21, 38 (variant lambda_b, b_hat_gate, theta_gate)')")
                if gate_floor:
                    law["b_hat_gate_floor"] = put(
                        "b_hat_gate_floor", GATE_FLOOR, f"variant (the gate's floor): both rates times rho_min + (1 - "
                        f"rho_min) rho, rho_min = k1/{THETA_RATE_DIVISOR_LAGGING:g} over theta_hat's k1/{div:g} "
                        f"(THETA_RATE_DIVISOR_GATED/THETA_RATE_DIVISOR_LAGGING): while V1T is large (a start far off, a "
                        f"mismatch) the mass estimate still learns at the lagging rotors' pole k1/"
                        f"{THETA_RATE_DIVISOR_LAGGING:g}, b_hat at k1/{b_div / GATE_FLOOR:.3g}, below the ungated "
                        f"rule's k1/{B_RATE_DIVISOR:g} (verify, entries '(variant ..., b_hat_gate_floor)')")
        law["b_hat_bound"] = put("b_hat_bound", B_HAT_RATIO * Um,
                                 f"variant (integral action): ||b_hat|| <= {B_HAT_RATIO:g} Um (+ the projection's "
                                 f"band {B_HAT_RATIO / 10:g} Um): a constant push up to that is cancelled")
    if drag_ned is not None:
        try:
            if isinstance(drag_ned, (str, bytes)) or any(isinstance(v, (bool, np.bool_, str, bytes)) for v in drag_ned):
                raise TypeError     # "12" read as (1, 2), (True, False) as (1, 0)
            dxy, dz = (finite("drag_ned", float(v), ge=0, unit="1/s") for v in drag_ned)
        except (TypeError, ValueError):
            raise ParameterError("drag_ned", f"must be 2 numbers (D_xy, D_z) >= 0 [1/s], got {drag_ned!r}"[:300]) \
                from None
        why = ("drag extension: f_d (15) + D_ned v_ned, the vehicle's known linear drag of the {} velocity "
               "(NED), so that um1 bounds only the rest of b (translational.py)")
        law["drag_ned_xy"] = put("drag_ned_xy", dxy, why.format("horizontal"))
        law["drag_ned_z"] = put("drag_ned_z", dz, why.format("vertical"))
    return {"g": g, "m": m, "J": J, **law}, D


def print_derivation(p) -> str:
    """The derivation of Params.for_vehicle as text, one line per value."""
    D = getattr(p, "derivation", None)
    if not D:
        return "(not from Params.for_vehicle)"
    w = max(map(len, D))
    return "\n".join(f"{k:<{w}}  {v:<12.6g} {why}" for k, (v, why) in D.items())
