"""tpv_sym.Controller in crazyflow (``pip install -e ".[crazyflow]"``; JAX + MuJoCo, runs on the CPU).

crazyflow (utiasDSL) simulates Crazyflie-class drones with its first-principles dynamics
(quadratic thrust and torque curves in RPM, rotor dynamics with separate spin-up and
spin-down rates, linear body drag, propeller gyroscopic torques) in float32.  Its
``force_torque`` control mode takes [collective thrust (N), body torques (N m)] and allocates
them to the four rotors itself (each rotor clipped to its RPM limits); its stock controller is
the firmware's Mellinger state controller (``state`` mode) with the drone's stock gains.

Conventions (crazyflow/dynamics/first_principles/dynamics.py): world z up, gravity -9.81 z,
``quat`` (x, y, z, w) body to world, ``ang_vel`` in the body frame, as RotorPy; the adapter
converts with tpv_sym.flight.frames (world read as NWU, as tpv_sym.integrations.rotorpy).
Rotor-lag compensation (``lag_compensation=``, default "auto"; not part of the paper's law):
crazyflow's rotors follow their speed command slowly (motor_time_constant: 0.136 s on the
cf2x_L250, 0.112 s on the P250), a lag the law does not model: the thrust direction and size
the law commands arrive late, so ||s2|| = ||F - f_d|| (after (21)) does not settle and mu1_hat
(37) keeps integrating it.  RotorLagCompensation sends, instead of the wanted thrust and
torques, the ones whose rotor speeds make crazyflow's own rotor model (spin-up and spin-down,
its ``rotor_dyn_coef``) reach the wanted speeds with the time constant tau_f = max(tau_m /
LEAD_GAIN, 2 Ts), the lead of rotor_lag.RotorLagCompensation;
vehicle_params tells for_vehicle that tau_f (``compensated_lag``: theta_hat's pole rule sees
tau_f; the attitude bandwidth keeps tau_m's rule) and takes the lag margin from the
compensation (COMPENSATED_LAG_UNCERTAINTY, vehicle_params).  The compensation runs on a model of the rotors (it reads no rotor speed),
so a drone whose rotors differ from the file sees the difference as a lag again.
Measurement noise (``noise=`` of fly and vehicle_params, noise_sigmas): fly adds it to the state
the controller reads; vehicle_params passes it to Params.for_vehicle's noise rules
(tpv_sym/params/noise.py) with crazyflow's own max_moment and max_yaw_moment (its allocation's
arm, thrust2torque and motor thrust limits at hover).
Every flight starts as crazyflow does: on the floor (z = 0, crazyflow keeps z >= -1 mm), level,
at rest, rotors at 0 RPM, so every flight starts with a take-off; ``p0`` moves the start.

References are objects with ``update(t) -> {x, x_dot, x_ddot, x_dddot, yaw, yaw_dot[, yaw_ddot]}``
(RotorPy's flat outputs; RotorPy's trajectory classes work, and Hover and Circle below need
nothing else).
"""
from __future__ import annotations

import math
import os
import sys

import numpy as np

from ..checks import finite, seed as check_seed, vector
from ..flight import frames
from ..flight.controller import Controller
from ..flight.time_scaling import apply_time_scaling
from ..params.core import ParameterError, Params
from ..params.noise import NOISE_KEYS
from .metrics import MODE_CODES, command_rate, flight_metrics  # noqa: F401
from .rotor_lag import LEAD_GAIN
from .rotor_lag import compensated_lag as _compensated_lag

__all__ = ["DRONES", "HEAVY_RESERVE", "COMPENSATED_LAG_UNCERTAINTY", "drone_params", "allocation_params", "max_moment",
           "max_yaw_moment", "noise_sigmas", "vehicle_params", "compensated_lag", "RotorLagCompensation",
           "Hover", "Circle", "fly", "metrics"]

# crazyflow 0.4.0 ships five drone files; hb_x500 has no first-principles parameters (only the
# so_rpy models, which take attitude commands, not force and torque), so it cannot be flown here
DRONES = ("cf2x_L250", "cf2x_P250", "cf2x_T350", "cf21B_500")
G = 9.81


def _crazyflow():
    """Import crazyflow, which needs SCIPY_ARRAY_API=1 before SciPy is first imported (it checks)."""
    if os.environ.get("SCIPY_ARRAY_API") != "1":
        if "scipy" in sys.modules:
            raise ParameterError("SCIPY_ARRAY_API", "crazyflow needs SCIPY_ARRAY_API=1 before SciPy is first "
                                 "imported; set it in the environment, or fly crazyflow in a process of its own")
        os.environ["SCIPY_ARRAY_API"] = "1"
    import crazyflow
    return crazyflow


def drone_params(drone: str) -> dict:
    """crazyflow's first-principles parameters of ``drone`` (mass, J, thrust_min/max per motor,
    rpm2thrust, rotor_dyn_coef, drag_matrix, ...) as NumPy arrays, and the RPM limits."""
    if drone not in DRONES:
        raise ParameterError("drone", f"must be one of {', '.join(DRONES)}, got {drone!r}")
    _crazyflow()
    from crazyflow.drones import Drone
    from crazyflow.dynamics import Dynamics, load_params
    if drone not in DRONES:
        raise ParameterError("drone", f"must be one of {', '.join(DRONES)}, got {drone!r}")
    p = {k: np.asarray(v) for k, v in load_params(Dynamics.first_principles, Drone(drone)).items()}
    k0, k1, k2 = np.ravel(p["rpm2thrust"])[:3]
    rpm = [(-k1 + math.sqrt(k1 * k1 - 4 * k2 * (k0 - f))) / (2 * k2) for f in (float(p["thrust_min"]), float(p["thrust_max"]))]
    p["rpm_min"], p["rpm_max"] = rpm
    return p


def allocation_params(drone: str) -> dict:
    """crazyflow's allocation of its force_torque mode for ``drone`` (force_torque2rotor_vel's
    parameters: arm L, thrust2torque, mixing_matrix, thrust_min/max per motor, rpm2thrust)."""
    drone_params(drone)                           # checks the name, imports crazyflow
    from crazyflow.control.core import load_fn_params
    from crazyflow.control.mellinger.control import force_torque2rotor_vel
    from crazyflow.drones import Drone
    return {k: np.asarray(v, float) for k, v in load_fn_params(force_torque2rotor_vel, Drone(drone)).items()}


def _force_margin(drone: str, g: float) -> tuple[float, dict]:
    """min(f_hover - thrust_min, thrust_max - f_hover) per motor [N] at crazyflow's hover, and the allocation."""
    a = allocation_params(drone)
    f_hover = float(drone_params(drone)["mass"]) * g / 4
    df = min(f_hover - float(np.ravel(a["thrust_min"])[0]), float(np.ravel(a["thrust_max"])[0]) - f_hover)
    return max(df, 0.0), a


def max_moment(drone: str, g: float = G) -> float:
    """The largest roll/pitch moment [N m] crazyflow's rotors add about hover without changing the
    thrust: its allocation moves motor i's force by M[j, i] tau_j / (4 L) (force_torque2rotor_vel),
    so each force moved by min(f_hover - thrust_min, thrust_max - f_hover) gives L times the sum of
    |M[j, :]| times that (the smaller of roll and pitch), as tpv_sym.integrations.rotorpy.max_moment."""
    df, a = _force_margin(drone, g)
    M = np.asarray(a["mixing_matrix"], float).reshape(3, 4)
    return float(df * float(np.ravel(a["L"])[0]) * min(np.abs(M[0]).sum(), np.abs(M[1]).sum()))


def max_yaw_moment(drone: str, g: float = G) -> float:
    """The largest yaw moment [N m] crazyflow's rotors add about hover without changing the thrust:
    its allocation moves motor i's force by M[2, i] tau_z / (4 thrust2torque), so each force moved
    by the margin of max_moment gives thrust2torque times the sum of |M[2, :]| times it (the yaw
    moment the commands can ask for before a rotor reaches a limit; crazyflow's dynamics make the
    drag torque with rpm2torque, which the allocation approximates by thrust2torque)."""
    df, a = _force_margin(drone, g)
    M = np.asarray(a["mixing_matrix"], float).reshape(3, 4)
    return float(df * float(np.ravel(a["thrust2torque"])[0]) * np.abs(M[2]).sum())


def noise_sigmas(noise) -> dict | None:
    """fly()'s and vehicle_params' ``noise`` as Params.for_vehicle's dict of standard deviations
    (position [m], velocity [m/s], attitude [rad], rate [rad/s]), or None for exact measurements:
    None or 0: None; a number >= 0: that standard deviation on every key; a dict with some of the
    keys (missing 0; all 0: None).  Bad input: one ParameterError naming ``noise``."""
    if noise is None:
        return None
    if isinstance(noise, dict):
        bad = sorted(set(noise) - set(NOISE_KEYS), key=repr)
        if bad:
            raise ParameterError("noise", f"unknown key {bad[0]!r} (known: {', '.join(NOISE_KEYS)})")
        sig = {k: finite(f"noise[{k!r}]", noise.get(k, 0.0), ge=0) for k in NOISE_KEYS}
    else:
        if not (isinstance(noise, (int, float, np.integer, np.floating)) and not isinstance(noise, (bool, np.bool_))):
            raise ParameterError("noise", f"must be None, a standard deviation >= 0 (m, m/s, rad, rad/s) or a dict "
                                 f"of them ({', '.join(NOISE_KEYS)}), got {noise!r}"[:300])
        sig = dict.fromkeys(NOISE_KEYS, finite("noise", noise, ge=0, unit="m, m/s, rad, rad/s"))
    return sig if any(sig.values()) else None


def motor_time_constant(p: dict) -> float:
    """The slower of the rotors' spin-up and spin-down time constants at hover [s]: crazyflow's rotor
    model is w' = a (c - w) + b (c^2 - w^2) (up; c, d down), linearised at the hover speed."""
    k0, k1, k2 = np.ravel(p["rpm2thrust"])[:3]
    f = float(p["mass"]) * G / 4
    w = (-k1 + math.sqrt(k1 * k1 - 4 * k2 * (k0 - f))) / (2 * k2)
    a, b, c, d = np.ravel(p["rotor_dyn_coef"])[:4]
    rates = [r for r in (a + 2 * b * w, c + 2 * d * w) if r > 0]
    return 1.0 / min(rates)


UNCERTAINTIES = (0.2, 0.15, 0.1, 0.05)
HEAVY_RESERVE = 0.05    # the moment reserve left at the heaviest mass on a low thrust-to-weight drone
COMPENSATED_LAG_UNCERTAINTY = 1.0   # for_vehicle's lag_uncertainty where the rotor lag is compensated (vehicle_params)
COMPENSATED_LAG_UNCERTAINTY_NOISE = 1.5   # ... and under measurement noise (vehicle_params: the noise in the commands)


def compensated_lag(option, drone_p: dict, Ts: float) -> float | None:
    """The time constant tau_f [s] the rotors follow with under ``fly(..., lag_compensation=option)``
    ("auto": max(tau_m / LEAD_GAIN, 2 Ts), a number: that tau_f, None: off -> None), as
    tpv_sym.integrations.rotorpy.compensated_lag with tau_m = motor_time_constant(drone_p)."""
    return _compensated_lag(option, {"tau_m": motor_time_constant(drone_p)}, Ts)


class RotorLagCompensation:
    """Thrust and torques for crazyflow's force_torque mode whose rotor speeds make crazyflow's
    rotors follow the wanted speeds with the time constant ``tau_f`` (module docstring).

    The wanted (thrust, torques) give crazyflow's motor forces (its allocation: its
    ``mixing_matrix``, ``L``, ``thrust2torque``, clipped to [thrust_min, thrust_max]) and the
    wanted rotor speeds w (its ``rpm2thrust``).  A model of the rotors' speeds x (crazyflow's
    rotor model w' = a1 (c - w) + a2 (c^2 - w^2) on spin-up, d1, d2 on spin-down, one Euler step
    per sample Ts) gives the command c that moves x to x + (1 - exp(-Ts/tau_f)) (w - x) in one
    sample, clipped to the RPM limits; x moves with the clipped c, and c goes back to the thrust
    and torques that crazyflow's allocation turns into c (its allocation is invertible)."""

    def __init__(self, drone_p: dict, ft: dict, tau_f: float, Ts: float):
        if not (tau_f > 0 and Ts > 0):
            raise ParameterError("lag_compensation", f"needs tau_f, Ts > 0, got {tau_f!r}, {Ts!r}")
        self.k = np.ravel(np.asarray(ft["rpm2thrust"], float))[:3]
        self.coef = np.ravel(np.asarray(drone_p["rotor_dyn_coef"], float))[:4]
        M = np.asarray(ft["mixing_matrix"], float).reshape(3, 4)
        scale = np.array([1 / float(ft["L"]), 1 / float(ft["L"]), 1 / float(ft["thrust2torque"])])
        self.A = np.column_stack([np.full(4, 0.25), (scale[:, None] * M).T / 4])   # motor forces = A [T, torque]
        self.A_inv = np.linalg.inv(self.A)
        self.f_lo, self.f_hi = float(np.ravel(ft["thrust_min"])[0]), float(np.ravel(ft["thrust_max"])[0])
        self.w_lo, self.w_hi = self.rpm(self.f_lo), self.rpm(self.f_hi)
        self.tau_f, self.Ts, self._f = float(tau_f), float(Ts), math.exp(-Ts / tau_f)
        self.x = np.zeros(4)

    def reset(self, rotor_speeds=None):
        """Start from the rotors' speeds [RPM] (None: at rest, as crazyflow starts)."""
        self.x = np.zeros(4) if rotor_speeds is None else np.asarray(rotor_speeds, float).reshape(4).copy()

    def rpm(self, f):
        k0, k1, k2 = self.k
        return (-k1 + np.sqrt(k1 * k1 - 4 * k2 * (k0 - np.asarray(f, float)))) / (2 * k2)

    def _rate(self, c, x):
        up = c > x
        a1, a2 = np.where(up, self.coef[0], self.coef[2]), np.where(up, self.coef[1], self.coef[3])
        return a1 * (c - x) + a2 * (c * c - x * x)

    def __call__(self, thrust: float, torque) -> tuple[float, np.ndarray]:
        x = self.x
        if thrust == 0.0:                  # crazyflow's idle command (all rotors off): passed as it is
            self.x = np.maximum(x + self.Ts * self._rate(np.zeros(4), x), 0.0)
            return thrust, np.asarray(torque, float)
        w = self.rpm(np.clip(self.A @ np.r_[thrust, np.asarray(torque, float)], self.f_lo, self.f_hi))
        rate = (1 - self._f) * (w - x) / self.Ts
        up = rate > 0
        a1, a2 = np.where(up, self.coef[0], self.coef[2]), np.where(up, self.coef[1], self.coef[3])
        rhs = a1 * x + a2 * x * x + rate   # a2 c^2 + a1 c = rhs
        with np.errstate(divide="ignore", invalid="ignore"):
            c = np.where(a2 > 0, (-a1 + np.sqrt(np.maximum(a1 * a1 + 4 * a2 * rhs, 0.0))) / (2 * np.where(a2 > 0, a2, 1)),
                         rhs / np.where(a1 > 0, a1, 1))
        c = np.clip(c, self.w_lo, self.w_hi)
        self.x = x + self.Ts * self._rate(c, x)
        k0, k1, k2 = self.k
        out = self.A_inv @ (k0 + k1 * c + k2 * c * c)
        return float(out[0]), out[1:]


def vehicle_params(drone: str, sample_rate: float, mass_uncertainty: float | None = None, yaw: bool = False,
                   lag_compensation="auto", noise=None, **kw) -> Params:
    """Params.for_vehicle from crazyflow's parameters of ``drone``: mass, diagonal inertia, maximum
    collective thrust 4 thrust_max, the rotor time constant at hover (motor_time_constant).
    ``yaw=True`` is for_vehicle's yaw recipe (params/vehicles.py): the reference's yaw, the yaw-axis
    gains and the shortest-rotation attitude error.
    ``mass_uncertainty`` None: +-20 % (UNCERTAINTIES[0]).  The low thrust-to-weight rule: where
    for_vehicle's reserve rule refuses +-20 % (the thrust cannot hold 1/theta_hat's heaviest mass
    with MOMENT_RESERVE left and a box Um > 2 sup||b||: thrust-to-weight below 1.71 with the
    default disturbance bound; the cf2x_L250 and P250 lift 1.49 and 1.54 times their weight),
    +-20 % is kept with ``heavy_reserve=HEAVY_RESERVE`` (the 20 % reserve at the nominal mass, 5 %
    at the heaviest) rather than a narrower interval, which stops theta_hat short of a heavier
    drone's 1/m (at +-5 % the cf2x_L250 20 % heavy never left the floor).  Only where that is
    refused too are the narrower UNCERTAINTIES tried.  An explicit ``mass_uncertainty`` or
    ``heavy_reserve`` is used as given.  ``lag_compensation`` is fly()'s that will fly them
    (default "auto", as fly's): with it on, for_vehicle is told the compensated time constant
    (compensated_lag), and the rotor-lag margin is the compensation's (the compensated-lag
    rule): for_vehicle's lag_uncertainty L (default 1.5) caps omega_att at 1/(L tau_m) for
    rotors up to L times slower than told; the compensation makes crazyflow's rotors follow at
    tau_f = tau_m / LEAD_GAIN, so at omega_att = 1/tau_m (L = COMPENSATED_LAG_UNCERTAINTY = 1)
    they may still be LEAD_GAIN = 2 times slower than the compensation makes them before the
    bandwidth reaches 1/lag.  An explicit ``lag_uncertainty`` is used as given; an explicit
    ``compensated_lag`` must be the compensation's tau_f (one ParameterError otherwise, also with
    the compensation off: it would tell for_vehicle a lag nothing makes).
    ``noise`` (default None: exact measurements; a standard deviation for every key, or a dict,
    as fly's: noise_sigmas) is passed to for_vehicle's noise rules with max_moment and
    max_yaw_moment of the drone (explicit ones are used as given).  With the lag compensated the
    margin is then COMPENSATED_LAG_UNCERTAINTY_NOISE = 1.5 (omega_att = 1/(1.5 tau_m)) and
    theta_hat's pole rule judges the compensated lag as modelled (``pole_lag_margin=False``:
    omega_att tau_f = 1/3 <= NOISE_LAGGING, the pole at k1/2).  On the hover from the floor with
    1 mm / 1 mrad noise (examples/flight_family.py, seeds 1, 2; tpv_sym/integrations/README.md)
    L = 1 had the cf21B_500's mean rotor-command rate at 3.9-4.2 times the stock controller's
    (1.7-1.8 with 1.5), and the pole judged at L tau_f (k1/5) let the take-off's push on theta_hat
    decay so slowly that the RMS error over 5-10 s was 16-38 mm on the four drones (5.8-7.7 mm
    at k1/2; stock 17-91 mm)."""
    sample_rate = finite("sample_rate", sample_rate, gt=0, unit="Hz")     # before 1/sample_rate (0: ZeroDivisionError)
    sig = noise_sigmas(noise)
    told = kw.pop("compensated_lag", None)
    if told is not None and (lag_compensation is None or (isinstance(lag_compensation, (int, float))
                                                          and not isinstance(lag_compensation, bool)
                                                          and lag_compensation == 0)):
        raise ParameterError("compensated_lag", f"is the time constant of fly()'s rotor-lag compensation, which "
                             f"lag_compensation={lag_compensation!r} turns off; give lag_compensation={told!r} "
                             f"(vehicle_params then tells for_vehicle that tau_f) or leave compensated_lag out")
    p = drone_params(drone)
    kw.setdefault("g", G)
    tau_f = compensated_lag(lag_compensation, p, 1.0 / sample_rate)
    if told is not None and (tau_f is None or not math.isclose(finite("compensated_lag", told, ge=0, unit="s"), tau_f,
                                                                rel_tol=1e-9)):
        raise ParameterError("compensated_lag", f"vehicle_params takes it from lag_compensation={lag_compensation!r} "
                             + (f"(tau_f = {tau_f:.6g} s)" if tau_f is not None else "(no compensation here)")
                             + f", got {told!r}: give lag_compensation={told!r} instead")
    if tau_f is not None:
        kw["compensated_lag"] = tau_f
        kw.setdefault("lag_uncertainty", COMPENSATED_LAG_UNCERTAINTY if sig is None
                      else COMPENSATED_LAG_UNCERTAINTY_NOISE)
    if sig is not None:
        kw["noise"] = sig
        if tau_f is not None:       # theta_hat's pole judges the compensated lag as modelled (docstring)
            kw.setdefault("pole_lag_margin", False)
        kw.setdefault("max_moment", max_moment(drone, kw["g"]))
        kw.setdefault("max_yaw_moment", max_yaw_moment(drone, kw["g"]))
    J = np.diag(np.asarray(p["J"]).reshape(3, 3))
    args = (float(p["mass"]), tuple(float(j) for j in J), 4 * float(p["thrust_max"]), sample_rate)
    tries = [(mass_uncertainty, {})] if mass_uncertainty is not None else \
        [(UNCERTAINTIES[0], {}), (UNCERTAINTIES[0], {"heavy_reserve": HEAVY_RESERVE})] + \
        [(d, {}) for d in UNCERTAINTIES[1:]]
    if "heavy_reserve" in kw:
        tries = [(d, {}) for d, _ in tries if not _]
    for i, (d, extra) in enumerate(tries):
        try:
            return Params.for_vehicle(args[0], d, *args[1:], motor_time_constant=motor_time_constant(p), yaw=yaw,
                                      **extra, **kw)
        except ParameterError as e:
            if i == len(tries) - 1 or e.parameter not in ("max_thrust", "disturbance_bound"):
                raise


class Hover:
    """A constant reference at ``p`` with heading ``yaw``."""

    def __init__(self, p=(0.0, 0.0, 1.0), yaw=0.0):
        self.p, self.yaw = np.asarray(p, float), float(yaw)

    def update(self, t):
        z = np.zeros(3)
        return {"x": self.p.copy(), "x_dot": z, "x_ddot": z, "x_dddot": z, "x_ddddot": z,
                "yaw": self.yaw, "yaw_dot": 0.0, "yaw_ddot": 0.0}


class Circle:
    """A horizontal circle of ``radius`` [m] at ``freq`` [Hz] around ``center``, started at its
    point (center + (radius, 0, 0)) with its full speed; ``yaw_rate`` [rad/s] ramps the heading
    (yaw = yaw_rate t, past +-pi)."""

    def __init__(self, radius=0.5, freq=0.2, center=(0.0, 0.0, 1.0), yaw_rate=0.0):
        self.r, self.w, self.c, self.yaw_rate = float(radius), 2 * math.pi * float(freq), np.asarray(center, float), \
            float(yaw_rate)

    def update(self, t):
        r, w = self.r, self.w
        c, s = math.cos(w * t), math.sin(w * t)
        return {"x": self.c + r * np.array([c, s, 0.0]), "x_dot": r * w * np.array([-s, c, 0.0]),
                "x_ddot": r * w * w * np.array([-c, -s, 0.0]), "x_dddot": r * w ** 3 * np.array([s, -c, 0.0]),
                "x_ddddot": r * w ** 4 * np.array([c, s, 0.0]),
                "yaw": self.yaw_rate * t, "yaw_dot": self.yaw_rate, "yaw_ddot": 0.0}


def _wind_force(p, q, wind):
    """The force of crazyflow's linear body drag D on the air's velocity: R D R^T (0 - wind) with
    the sign that pushes the vehicle downwind (D is negative definite in the body frame)."""
    from scipy.spatial.transform import Rotation
    R = Rotation.from_quat(q).as_matrix()
    return -(R @ np.asarray(p["drag_matrix"]).reshape(3, 3) @ R.T) @ wind


def fly(drone: str, controller, reference, t_final: float, rate: float = 500.0, *, p0=None, wind=None,
        noise=0.0, seed: int = 0, mass_scale: float = 1.0, yaw0: float = 0.0, time_scaling="auto",
        lag_compensation="auto"):
    """Fly ``drone`` in crazyflow for ``t_final`` s at ``rate`` Hz (the dynamics and the controller at
    the same rate).  ``controller``: a tpv_sym Controller (flown through crazyflow's force_torque
    mode) or "stock" (crazyflow's Mellinger state controller, fed the reference's position,
    velocity, acceleration and heading).  The drone starts at rest on the floor below the
    reference's start (or at ``p0``) with heading ``yaw0`` [rad] (about world z), rotors at 0 RPM.  ``wind`` [m/s, world]: a constant wind
    through crazyflow's body drag; ``noise``: the standard deviation [m, m/s, rad, rad/s] of
    Gaussian noise on the state the controller reads (seeded by ``seed``), or a dict of them
    by key (position, velocity, attitude, rate: noise_sigmas; derive the Controller's Params with the
    same, vehicle_params(..., noise=)); ``mass_scale``: the
    simulated drone's mass times this (a model mismatch; the controller keeps its own).  A tpv_sym
    Controller's reference is checked first (Controller.check_reference: one warning line beyond
    the envelope); ``time_scaling`` as in tpv_sym.integrations.rotorpy.fly ("auto", the default: the
    reference time scaling turned on when the reference leaves the envelope; True, False, a
    TimeScaling; None: the Controller's setting).  ``lag_compensation``: the rotor-lag
    compensation of a tpv_sym Controller's commands (module docstring; "auto", a tau_f [s], or
    None; derive the Controller's Params with the same, vehicle_params(..., lag_compensation=)).
    Returns the dict of tpv_sym.integrations.rotorpy.flight_metrics (time, state, control, flat,
    exit, checks, and flat_tau when time-scaled)."""
    rate = finite("rate", rate, gt=0, unit="Hz")     # before crazyflow's import and 1 / rate
    if rate != int(rate):
        raise ParameterError("rate", f"crazyflow's simulation runs at a whole number of Hz (freq), got {rate!r}")
    t_final = finite("t_final", t_final, ge=0, unit="s")
    p0 = None if p0 is None else vector("p0", p0, unit="m")
    wind = None if wind is None else vector("wind", wind, unit="m/s")
    yaw0 = finite("yaw0", yaw0, unit="rad")
    mass_scale = finite("mass_scale", mass_scale, gt=0)
    seed = check_seed("seed", seed)
    sig = noise_sigmas(noise)
    stock = isinstance(controller, str)
    if stock and controller != "stock" or not stock and not isinstance(controller, Controller):
        raise ParameterError("controller", f"must be a tpv_sym Controller or 'stock', got {controller!r}"[:300])
    if not callable(getattr(reference, "update", None)):
        raise ParameterError("reference", f"must have update(t) -> RotorPy's flat outputs (Hover, Circle, RotorPy's "
                             f"trajectories), got {reference!r}"[:300])
    if not (isinstance(time_scaling, str) and time_scaling == "auto" or time_scaling is None or time_scaling is False):
        if stock:               # the stock controller flies the reference's schedule: the option would be ignored
            raise ParameterError("time_scaling", f"is a tpv_sym Controller's; the stock controller flies the "
                                 f"reference as it is, got {time_scaling!r}"[:300])
        if not (time_scaling is True or hasattr(time_scaling, "a_max")):
            raise ParameterError("time_scaling", f"must be 'auto', True, False, None or a TimeScaling, got "
                                 f"{time_scaling!r}"[:300])
    if stock and not (lag_compensation is None or isinstance(lag_compensation, str) and lag_compensation == "auto"):
        raise ParameterError("lag_compensation", f"is a tpv_sym Controller's (its commands); the stock controller's "
                             f"are crazyflow's, got {lag_compensation!r}"[:300])
    if isinstance(lag_compensation, str) and lag_compensation != "auto":
        raise ParameterError("lag_compensation", f"must be 'auto', None or a time constant tau_f [s], got "
                             f"{lag_compensation!r}"[:300])
    _crazyflow()
    import jax.numpy as jnp
    from crazyflow.control import Control
    from crazyflow.drones import Drone
    from crazyflow.dynamics import Dynamics
    from crazyflow.sim import Sim
    from scipy.spatial.transform import Rotation

    if not stock and abs(controller.sample_rate - rate) > 1e-9 * rate:
        raise ParameterError("rate", f"the Controller samples at {controller.sample_rate:g} Hz; fly at that rate")
    pp = drone_params(drone)
    mode = Control.state if stock else Control.force_torque
    sim = Sim(drone=Drone(drone), dynamics=Dynamics.first_principles, control=mode, freq=int(rate),
               attitude_freq=int(rate), force_torque_freq=int(rate))
    tau_f = None if stock else compensated_lag(lag_compensation, pp, 1.0 / rate)
    lead = None if tau_f is None else RotorLagCompensation(
        pp, {k: np.asarray(v) for k, v in sim.data.controls.force_torque.params.items()}, tau_f, 1.0 / rate)
    if mass_scale != 1.0:
        sim.data = sim.data.replace(params=sim.data.params.replace(mass=sim.data.params.mass * mass_scale))
    f0 = reference.update(0.0)
    start = np.array([f0["x"][0], f0["x"][1], 0.0]) if p0 is None else np.asarray(p0, float)
    st = sim.data.states
    q0 = Rotation.from_euler("z", float(yaw0)).as_quat()
    sim.data = sim.data.replace(states=st.replace(pos=jnp.asarray(start, dtype=st.pos.dtype).reshape(st.pos.shape),
                                                  quat=jnp.asarray(q0, dtype=st.quat.dtype).reshape(st.quat.shape)))
    rng = np.random.default_rng(seed)
    wind = None if wind is None else np.asarray(wind, float).reshape(3)
    n = int(round(t_final * rate)) + 1
    T = np.arange(n) / rate
    X, V, Q, W, ROT = (np.zeros((n, k)) for k in (3, 3, 4, 3, 4))
    FX, FYAW = np.zeros((n, 3)), np.zeros(n)
    health, modes, F_over, est = np.zeros(n, int), np.zeros(n, int), np.zeros(n), np.zeros((n, 6))
    checks = {}
    if not stock:
        apply_time_scaling(controller, reference, t_final, time_scaling)
        checks = controller.check_reference(reference, t_final, name=f"the reference {type(reference).__name__}")
        controller.reset()
    LAG = np.zeros(n)

    def ref_at(tau):
        g = reference.update(tau)
        return frames.ref_from_zup(g["x"], g["x_dot"], g["x_ddot"], g["x_dddot"], "nwu", g.get("yaw", 0.0),
                                   g.get("yaw_dot", 0.0), g.get("yaw_ddot", 0.0))
    for k in range(n):
        t = T[k]
        s = sim.data.states
        x, v, q, w = (np.asarray(a, float).reshape(-1) for a in (s.pos, s.vel, s.quat, s.ang_vel))
        X[k], V[k], Q[k], W[k] = x, v, q, w
        ROT[k] = np.asarray(sim.data.controls.rotor_vel, float).reshape(-1)
        f = reference.update(t)
        FX[k], FYAW[k] = f["x"], f.get("yaw", 0.0)
        if sig is not None:
            x, v = x + rng.normal(0, sig["position"], 3), v + rng.normal(0, sig["velocity"], 3)
            w = w + rng.normal(0, sig["rate"], 3)
            q = (Rotation.from_rotvec(rng.normal(0, sig["attitude"], 3)) * Rotation.from_quat(q)).as_quat()
        if stock:
            qd = Rotation.from_euler("z", f.get("yaw", 0.0)).as_quat()
            cmd = np.concatenate([f["x"], f["x_dot"], f["x_ddot"], qd, np.zeros(3)])
            sim.state_control(cmd.reshape(1, 1, 16))
        else:
            xs = frames.state_from_zup(x, v, q, w, "nwu")
            scaled = controller.time_scaling is not None
            thrust, torque = controller.step(t, xs, ref_at if scaled else ref_at(t))
            c_thrust, c_moment = frames.command_to_flu(thrust, torque)
            if lead is not None:
                c_thrust, c_moment = lead(float(c_thrust), c_moment)
            sim.force_torque_control(np.r_[c_thrust, c_moment].reshape(1, 1, 4))
            tel = controller.telemetry
            LAG[k] = tel["lag"] if scaled else 0.0
            health[k], modes[k] = controller.health.code, MODE_CODES[controller.mode]
            F_over[k] = float(np.max(np.abs(tel["F"]))) / controller.params.Um
            est[k] = [tel[n_] for n_ in ("kappa1", "kappa2", "mu1_hat", "theta_bar_hat", "vartheta1_hat",
                                         "vartheta2_hat")]
        if wind is not None:
            s = sim.data.states
            fw = _wind_force(pp, np.asarray(s.quat, float).reshape(-1), wind)
            sim.data = sim.data.replace(states=s.replace(force=jnp.asarray(fw, dtype=s.force.dtype).reshape(s.force.shape)))
        if k < n - 1:
            sim.step(1)
    sim.close()
    control = {"cmd_motor_speeds": ROT}
    if not stock:
        control.update({"tpv_health": health, "tpv_mode": modes, "tpv_F_over_Um": F_over, "tpv_estimates": est,
                        "tpv_lag": LAG})
    res = {"time": T, "state": {"x": X, "v": V, "q": Q, "w": W}, "control": control,
           "flat": {"x": FX, "yaw": FYAW}, "exit": "TIMEOUT", "checks": checks}
    if np.any(LAG != 0):
        res["flat_tau"] = {"x": np.array([np.asarray(reference.update(float(s))["x"], float) for s in T - LAG])}
    return res


def metrics(result: dict, drone: str, t_transient: float = 5.0, tol: float = 0.05) -> dict:
    """tpv_sym.integrations.rotorpy.flight_metrics with crazyflow's RPM limits (the commanded RPM
    after crazyflow's clipping, so "rotor_saturation" counts samples with a rotor at a limit)."""
    p = drone_params(drone)
    lim = {"rotor_speed_min": p["rpm_min"] * (1 + 1e-4), "rotor_speed_max": p["rpm_max"] * (1 - 1e-4)}
    return flight_metrics(result, lim, t_transient, tol)
