"""tpv_sym.Controller as a RotorPy controller (``pip install -e ".[rotorpy]"``, RotorPy 3.0.0).

RotorPy calls ``controller.update(t, state, flat_output)`` once per simulator step
(``Environment(sim_rate=...)``) and holds the returned command over the step; with
``control_abstraction="cmd_motor_speeds"`` the vehicle reads ``cmd_motor_speeds``
(the adapter's prioritized allocation, below), with ``"cmd_ctbm"`` it reads
``cmd_thrust`` (collective thrust, N, along +body z) and ``cmd_moment`` (body
moments, N m, FLU) and allocates them itself (each rotor clipped to its limits).

RotorPy's conventions (rotorpy/vehicles/multirotor.py, rotorpy/simulate.py):
world z up with gravity -9.81 z; ``state = {x, v, q = [i, j, k, w] body to world,
w = body rate, rotor_speeds, wind}``; ``flat_output = {x, x_dot, x_ddot, x_dddot,
x_ddddot, yaw, yaw_dot}`` in the world frame.  ``RotorPyController`` converts them
to the paper's frame (NED/FRD) with tpv_sym.flight.frames, steps the Controller and
converts the command back.  RotorPy's world is only "z up"; by default it is read
as NWU (x kept, y and z flipped: a half turn about x, the same map as FLU -> FRD
for the body), so that RotorPy's yaw 0 (heading along +x) is the paper's
identity attitude, the heading the extraction (64) holds (q_d3 = 0).  With
``world="enu"`` (REP 103) the same law would hold the heading along +y.  The flat
output's yaw, yaw_dot, yaw_ddot go into ref as psi_d, psi_d', psi_d'' (frames); the
law follows them only with the yaw extension on (Params yaw_tracking = 1).

The Controller's sample rate must equal the simulator's rate (each update is one
sample); ``fly()`` sets both.

Allocation (``allocation=``; not part of the paper, which ends at thrust and torque):
* ``"prioritized"`` (default): the adapter turns (thrust, moments) into rotor speeds
  itself with tpv_sym.model.allocation (also exported as C) and sends ``cmd_motor_speeds``,
  keeping what matters most when the rotors cannot deliver everything, as flight
  stacks do (PX4's mixer desaturates yaw first): the collective thrust (clipped to the rotors' range), then the roll and
  pitch moments (scaled down together until every rotor is within its limits), then
  the yaw moment (scaled down likewise).  The thrust direction, which the
  translational loop (9)-(38) relies on, is thus never traded for yaw.
* ``"rotorpy"``: RotorPy's own ``cmd_ctbm`` allocation, which solves for all four
  rotor forces and clips each rotor speed, so a large yaw moment also changes the
  thrust and the tilt moments (the Hummingbird flew away on the fast-yaw path this
  way: tpv_sym/flight/README.md, "Allocation").

Rotor-lag compensation (``lag_compensation=``, prioritized allocation only; not part of the
paper): rotor_lag.py, "auto" by default.  Flight metrics of the result of ``fly()``: metrics.py.
"""
from __future__ import annotations

import warnings

import numpy as np

from ..flight import frames
from ..model.allocation import prioritized_allocation  # noqa: F401 (part of this module's API)
from ..flight.controller import Controller
from ..flight.envelope import envelope
from ..flight.time_scaling import TIME_SCALING_OPTIONS as TIME_SCALING_MODES, apply_time_scaling  # noqa: F401 (API)
from ..layout import TELEMETRY
from ..checks import finite, seed as check_seed, switch, vector
from ..errors import ParameterError
from ..params.core import Params
from .metrics import MODE_CODES, command_rate, flight_metrics, path_distance  # noqa: F401 (API)
from .rotor_lag import LEAD_GAIN, RotorLagCompensation, compensated_lag  # noqa: F401 (API)

__all__ = ["vehicle_params", "rotor_drag_ned", "check_quad_params", "hover_force_margin", "mocap_noise", "max_moment", "max_yaw_moment", "RotorPyController", "RotorLagCompensation", "LEAD_GAIN", "compensated_lag",
           "ALLOCATIONS", "MODE_CODES", "hover_rotor_speed", "perturbed",
           "reference_acceleration", "envelope", "check_flight", "fly", "flight_metrics", "command_rate",
           "prioritized_allocation", "path_distance", "TIME_SCALING_MODES", "MOCAP_KEYS", "check_mocap_params"]


MOCAP_KEYS = ("pos_noise_density", "vel_noise_density", "att_noise_density", "rate_noise_density",
              "vel_artifact_max", "vel_artifact_prob", "rate_artifact_max", "rate_artifact_prob")   # mocap_params


def check_mocap_params(mocap_params: dict) -> dict:
    """``mocap_params`` (MotionCapture's, some of MOCAP_KEYS) checked: known keys only (MotionCapture
    ignores others, so the noise meant would be off), each finite and >= 0, a number or, for a
    density, 3 numbers (x, y, z); else one ParameterError naming noise or noise[key]."""
    for k, v in mocap_params.items():
        if k not in MOCAP_KEYS:
            raise ParameterError("noise", f"unknown key {k!r} of MotionCapture's mocap_params (known: "
                                 f"{', '.join(MOCAP_KEYS)})"[:400])
        try:
            a = None if isinstance(v, (str, bytes, bool)) else np.asarray(v, float)
        except (TypeError, ValueError):
            a = None
        if a is None or not (a.shape == () or (k.endswith("_density") and a.shape == (3,))) \
                or not np.all(np.isfinite(a)) or np.any(a < 0):
            raise ParameterError(f"noise[{k!r}]", "must be finite and >= 0, " + ("a number or 3 (x, y, z)" if
                                 k.endswith("_density") else "a number") + " (MotionCapture's mocap_params), got "
                                 + " ".join(repr(v).split())[:200])
    return mocap_params


def mocap_noise(sample_rate: float, mocap_params: dict | None = None) -> dict:
    """The standard deviations per sample at ``sample_rate`` of RotorPy's MotionCapture noise (its
    densities times sqrt(sample_rate/2), as MotionCapture draws them; default: its default
    densities), as Params.for_vehicle's ``noise`` dict."""
    d = {**MOCAP_DENSITIES, **check_mocap_params(mocap_params or {})}
    scale = float(np.sqrt(sample_rate / 2))
    return {k: float(np.max(np.abs(d[f"{key}_noise_density"]))) * scale
            for k, key in (("position", "pos"), ("velocity", "vel"), ("attitude", "att"), ("rate", "rate"))}


MOCAP_DENSITIES = {"pos_noise_density": 0.0005, "vel_noise_density": 0.005, "att_noise_density": 0.0005,
                   "rate_noise_density": 0.0005}        # RotorPy 3.0's MotionCapture defaults


def check_quad_params(quad_params, rotor_pos: bool = False, k_m: bool = False, inertia: bool = False) -> dict:
    """``quad_params`` if it is a RotorPy vehicle dict this module can read, else one ParameterError
    naming the key (a missing key was a KeyError, zero rotors a ZeroDivisionError): mass, k_eta,
    rotor_speed_max (and with ``inertia`` Ixx, Iyy, Izz) > 0, rotor_speed_min in [0, rotor_speed_max)
    (needed with ``rotor_pos`` or ``k_m``),
    num_rotors a positive integer, tau_m (optional) >= 0, k_m (optional; needed with ``k_m``) >= 0,
    and with ``rotor_pos`` a dict of num_rotors finite 3-vectors."""
    if not isinstance(quad_params, dict):
        raise ParameterError("quad_params", f"must be a RotorPy vehicle dict (e.g. hummingbird_params.quad_params), "
                             f"got {type(quad_params).__name__}")

    def key(k, required=True):
        if k not in quad_params or quad_params[k] is None:
            if required:
                raise ParameterError(f"quad_params[{k!r}]", "missing (a RotorPy vehicle dict has it)")
            return None
        return quad_params[k]

    for k in ("mass", "k_eta", "rotor_speed_max") + (("Ixx", "Iyy", "Izz") if inertia else ()):
        finite(f"quad_params[{k!r}]", key(k), gt=0)
    lo = key("rotor_speed_min", rotor_pos or k_m)        # read by max_moment, max_yaw_moment
    lo = None if lo is None else finite("quad_params['rotor_speed_min']", lo, ge=0, unit="rad/s")
    if lo is not None and not lo < quad_params["rotor_speed_max"]:
        raise ParameterError("quad_params['rotor_speed_min']", f"must be < rotor_speed_max = "
                             f"{quad_params['rotor_speed_max']!r}, got {lo!r}")
    n = key("num_rotors")
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 1:
        raise ParameterError("quad_params['num_rotors']", f"must be a positive integer, got {n!r}")
    if key("tau_m", False) is not None:
        finite("quad_params['tau_m']", quad_params["tau_m"], ge=0, unit="s")
    if key("k_m", k_m) is not None:
        finite("quad_params['k_m']", quad_params["k_m"], ge=0)
    if rotor_pos:
        r = key("rotor_pos")
        try:
            arms = np.array([r[name] for name in r], float) if isinstance(r, dict) else None
        except (TypeError, ValueError):
            arms = None
        if arms is None or arms.shape != (n, 3) or not np.all(np.isfinite(arms)):
            raise ParameterError("quad_params['rotor_pos']", f"must be a dict of num_rotors = {n} finite 3-vectors "
                                 f"(rotor positions, m), got {r!r}"[:200])
    return quad_params


def hover_force_margin(quad_params: dict, g: float = 9.81) -> float:
    """min(f_hover - f_min, f_max - f_hover) [N] per rotor, the force each rotor can move about hover
    (f = k_eta w^2, f_hover = mass g / num_rotors; rotor_speed_min 0 if absent), if hover is strictly
    inside the rotors' range; else one ParameterError naming the input and the condition (a vehicle
    that cannot hover: max_moment was 0, and for_vehicle then blamed that derived value)."""
    check_quad_params(quad_params)
    n, k, m = quad_params["num_rotors"], quad_params["k_eta"], quad_params["mass"]
    lo = quad_params.get("rotor_speed_min") or 0.0
    T_hover, T_min, T_max = m * g, n * k * lo ** 2, n * k * quad_params["rotor_speed_max"] ** 2
    if not T_hover < T_max:
        raise ParameterError("quad_params['mass']", f"{m:.4g} kg needs a hover thrust mass g = {T_hover:.4g} N, not "
                             f"below the rotors' maximum num_rotors k_eta rotor_speed_max^2 = {T_max:.4g} N")
    if not T_min < T_hover:
        raise ParameterError("quad_params['rotor_speed_min']", f"the rotors' minimum thrust num_rotors k_eta "
                             f"rotor_speed_min^2 = {T_min:.4g} N is not below the hover thrust mass g = "
                             f"{T_hover:.4g} N ({m:.4g} kg)")
    return min(T_hover - T_min, T_max - T_hover) / n


def max_moment(quad_params: dict, g: float = 9.81) -> float:
    """The largest roll/pitch moment [N m] the rotors add about hover without changing the thrust:
    each rotor's force moved by min(f_hover - f_min, f_max - f_hover) with the sign of its arm."""
    check_quad_params(quad_params, rotor_pos=True)
    df = hover_force_margin(quad_params, g)
    r = np.array([quad_params["rotor_pos"][key] for key in quad_params["rotor_pos"]], float)
    return float(df * min(np.abs(r[:, 0]).sum(), np.abs(r[:, 1]).sum()))


def max_yaw_moment(quad_params: dict, g: float = 9.81) -> float:
    """The largest yaw moment [N m] the rotors add about hover without changing the thrust: each
    rotor's force moved by min(f_hover - f_min, f_max - f_hover) with the sign of its direction, its
    drag torque k_m/k_eta times its force."""
    check_quad_params(quad_params, k_m=True)
    df = hover_force_margin(quad_params, g)
    return float(df * quad_params["num_rotors"] * quad_params["k_m"] / quad_params["k_eta"])


def rotor_drag_ned(quad_params: dict, g: float = 9.81) -> tuple[float, float]:
    """(D_xy, D_z) [1/s]: RotorPy's rotor drag (its H force, Multirotor.compute_body_wrench) per unit
    mass, linear in the airspeed, at hover: -omega_i diag(k_d, k_d, k_z) v_body on each of the
    num_rotors rotors, so D_xy = num_rotors omega_hover k_d / mass, D_z = num_rotors omega_hover k_z /
    mass (omega_hover = sqrt(mass g / (num_rotors k_eta))).  RotorPy applies it in the body frame
    to the airspeed; the law's drag extension takes it in the inertial frame (NED) on the ground
    velocity, exact for a level vehicle in still air (the rest, the tilt's coupling of k_d and k_z,
    the wind's drag, the rotor speeds' change with thrust, RotorPy's parasitic c_D |v| v and
    translational lift k_h, stays in b_v).  (0, 0) without k_d, k_z (the PX4 SIH vehicle)."""
    check_quad_params(quad_params)
    n, m = quad_params["num_rotors"], quad_params["mass"]
    w_hover = float(np.sqrt(m * g / (n * quad_params["k_eta"])))
    k_d, k_z = (finite(f"quad_params[{k!r}]", quad_params.get(k) or 0.0, ge=0) for k in ("k_d", "k_z"))
    return n * w_hover * k_d / m, n * w_hover * k_z / m


def vehicle_params(quad_params: dict, sample_rate: float, mass_uncertainty: float = 0.2, yaw: bool = False,
                   lag_compensation="auto", noise=None, drag: bool = True, **kw) -> Params:
    """Params.for_vehicle from a RotorPy ``quad_params`` dict (crazyflie_params, hummingbird_params):
    nominal mass, diagonal inertia, maximum collective thrust = num_rotors k_eta rotor_speed_max^2,
    motor time constant tau_m.  ``yaw=True`` is for_vehicle's yaw recipe (params/vehicles.py): the
    law follows the flat output's yaw with the yaw-axis gains and the shortest-rotation attitude
    error (without it the heading ramp of examples/flight_family.py flew every vehicle away;
    4.7-12 mm with it).  ``lag_compensation`` is the RotorPyController's that will fly them
    (default "auto", as the adapter's): with it on, the derivation is told the rotors'
    compensated time constant (compensated_lag, params/vehicles.py).  ``noise``: None (exact
    measurements), "mocap" (RotorPy's default motion-capture noise, mocap_noise) or a dict of
    MotionCapture's densities, or Params.for_vehicle's dict of standard deviations (keys position,
    velocity, attitude, rate): for_vehicle's noise-aware bandwidths, with max_moment and
    max_yaw_moment from the rotors (tpv_sym/params/noise.py; max_yaw_moment=None turns the yaw
    rule off).  ``drag`` (default True): the law's drag extension compensates RotorPy's rotor drag
    (rotor_drag_ned, for_vehicle's drag_ned; off where the vehicle file has none, k_d = k_z = 0);
    False leaves it all to the disturbance bound and the integral action."""
    check_quad_params(quad_params, inertia=True)
    if not switch("drag", drag) and kw.get("drag_ned") is not None:
        raise ParameterError("drag", "False turns the drag extension off, but drag_ned = "
                             f"{kw['drag_ned']!r} turns it on; give one of them"[:200])
    if drag and "drag_ned" not in kw:
        D = rotor_drag_ned(quad_params, kw.get("g", 9.81))
        if any(D):
            kw["drag_ned"] = D
    hover_force_margin(quad_params, kw.get("g", 9.81))        # a vehicle that can hover
    tau_f = compensated_lag(lag_compensation, quad_params, 1.0 / finite("sample_rate", sample_rate, gt=0))
    if tau_f is not None:
        kw.setdefault("compensated_lag", tau_f)
    if noise is not None:
        if isinstance(noise, str) and noise == "mocap":
            noise = mocap_noise(sample_rate)
        elif isinstance(noise, dict) and any(k in MOCAP_KEYS for k in noise):     # mixed keys: refused there
            noise = mocap_noise(sample_rate, noise)
        kw["noise"] = noise
        kw.setdefault("max_moment", max_moment(quad_params, kw.get("g", 9.81)))
        if quad_params.get("k_m"):                  # the yaw rule under noise (params/noise.py)
            kw.setdefault("max_yaw_moment", max_yaw_moment(quad_params, kw.get("g", 9.81)))
    J = (quad_params["Ixx"], quad_params["Iyy"], quad_params["Izz"])
    max_thrust = quad_params["num_rotors"] * quad_params["k_eta"] * quad_params["rotor_speed_max"] ** 2
    kw.setdefault("g", 9.81)                       # RotorPy's gravity
    p = Params.for_vehicle(quad_params["mass"], mass_uncertainty, J, max_thrust, sample_rate,
                           motor_time_constant=quad_params.get("tau_m"), yaw=yaw, **kw)
    return p


def _lag_compensation(option, quad_params, Ts):
    """The RotorLagCompensation of ``RotorPyController(lag_compensation=option)``, or None (off)."""
    tau_f = compensated_lag(option, quad_params, Ts)
    if tau_f is None:
        return None
    return RotorLagCompensation(quad_params["tau_m"], tau_f, Ts, quad_params["rotor_speed_min"],
                                quad_params["rotor_speed_max"])


class RotorPyController:
    """A tpv_sym Controller behind RotorPy's controller interface: rotor speeds from the prioritized
    allocation (``cmd_motor_speeds``, default) or RotorPy's own ``cmd_ctbm`` allocation, with the
    rotor-lag compensation ``lag_compensation`` (module docstring; "auto", a tau_f [s], or None)."""

    def __init__(self, controller: Controller, quad_params: dict | None = None, world: str = "nwu",
                 allocation: str = "prioritized", ignore_yaw: bool = False, lag_compensation="auto",
                 trajectory=None):
        if not isinstance(controller, Controller):      # Params has no Ts: an AttributeError below
            raise ParameterError("controller", f"must be a tpv_sym Controller (Controller(params, sample_rate=...)), "
                                 f"got {type(controller).__name__}")
        self.controller = controller
        self.trajectory = trajectory        # needed with Controller(time_scaling=...); fly() sets it
        self.ignore_yaw = bool(ignore_yaw)
        self.world = world
        frames.world_to_paper(np.zeros(3), world)        # a bad world name fails here, not in flight
        if allocation not in ALLOCATIONS:
            raise ParameterError("allocation", f"must be one of {', '.join(ALLOCATIONS)}, got {allocation!r}")
        if allocation == "prioritized" and quad_params is None:
            raise ParameterError("allocation", "'prioritized' needs quad_params (rotor geometry and limits)")
        self.allocation = allocation
        # what fly() builds the Multirotor with: the adapter's rotor speeds, or RotorPy's allocation
        self.control_abstraction = "cmd_motor_speeds" if allocation == "prioritized" else "cmd_ctbm"
        self._t_prev = None
        self._TM_to_f = self._k_eta = None
        if quad_params is not None:     # RotorPy's allocation matrix, as SE3Control and Multirotor build it
            from rotorpy.controllers.quadrotor_control import SE3Control
            se3 = SE3Control(quad_params)
            self._TM_to_f, self._k_eta = se3.TM_to_f, se3.k_eta
            self._f_lim = (self._k_eta * quad_params["rotor_speed_min"] ** 2,
                           self._k_eta * quad_params["rotor_speed_max"] ** 2)
        self.lag_compensation = (_lag_compensation(lag_compensation, quad_params, controller.Ts)
                                 if allocation == "prioritized" else None)
        if allocation != "prioritized" and lag_compensation not in (None, "auto", 0, 0.0):
            raise ParameterError("lag_compensation", "acts on rotor speeds: needs allocation='prioritized'")

    def reset(self):
        """Start a new flight: the Controller from xc(0), the sample-period check from scratch."""
        self.controller.reset()
        self._t_prev = None
        if self.lag_compensation is not None:
            self.lag_compensation.reset()

    def update(self, t, state, flat_output):
        ctl = self.controller
        if self._t_prev is not None and abs((t - self._t_prev) - ctl.Ts) > 1e-9 * max(1.0, t):
            raise ParameterError("sample_rate", f"RotorPy called update after {t - self._t_prev:.6g} s but the "
                                 f"Controller samples every {ctl.Ts:.6g} s; use sim_rate = sample_rate")
        self._t_prev = t
        if not self.ignore_yaw and ctl.params.yaw_tracking == 0 and (abs(flat_output.get("yaw", 0.0)) > YAW_TOL
                                                                      or abs(flat_output.get("yaw_dot", 0.0)) > YAW_TOL):
            raise ParameterError("yaw_tracking", f"the flat output has yaw {flat_output.get('yaw', 0.0):.3g} rad at "
                                 f"t = {t:.3g} s but the law ignores it (yaw_tracking = 0): use vehicle_params(..., "
                                 "yaw=True), or RotorPyController(..., ignore_yaw=True)")
        x = frames.state_from_zup(state["x"], state["v"], state["q"], state["w"], self.world)
        if ctl.time_scaling is not None:       # the law takes the trajectory at tau (flight/time_scaling.py)
            if self.trajectory is None:
                raise ParameterError("trajectory", "Controller(time_scaling=...) needs the trajectory: "
                                     "RotorPyController(..., trajectory=traj), or fly()")
            ref = self._ref_at
        else:
            ref = self._ref_from_flat(flat_output)
        thrust, torque = ctl.step(t, x, ref)
        cmd_thrust, cmd_moment = frames.command_to_flu(thrust, torque)
        tel = ctl._tel
        speeds, reduced = np.zeros(4), False
        if self.allocation == "prioritized":
            f, reduced = prioritized_allocation(self._TM_to_f, cmd_thrust, cmd_moment, *self._f_lim)
            speeds = np.sqrt(f / self._k_eta)
            if self.lag_compensation is not None:
                if self.lag_compensation.x is None and "rotor_speeds" in state:
                    self.lag_compensation.reset(state["rotor_speeds"])
                speeds = self.lag_compensation(speeds)
        elif self._TM_to_f is not None:     # logged like SE3Control's; RotorPy allocates cmd_ctbm itself
            f = self._TM_to_f @ np.r_[cmd_thrust, cmd_moment] / self._k_eta
            speeds = np.sign(f) * np.sqrt(np.abs(f))
        return {"cmd_thrust": cmd_thrust, "cmd_moment": cmd_moment, "cmd_motor_speeds": speeds,
                "tpv_alloc_reduced": reduced,
                "cmd_q": frames.quat_paper_to_zup(tel[TELEMETRY.slice("Q_d")], self.world),
                "cmd_w": frames.frd_to_flu(tel[TELEMETRY.slice("omega_d")]),
                "tpv_health": ctl.health.code,
                "tpv_mode": MODE_CODES[ctl.mode],
                "tpv_F_over_Um": float(np.max(np.abs(tel[TELEMETRY.slice("F")]))) / ctl.params.Um,
                "tpv_estimates": ctl._xc[3:].copy(),
                "tpv_lag": ctl._ts_tel[3] if ctl.time_scaling is not None else 0.0,
                "tpv_s": ctl._ts_tel[1] if ctl.time_scaling is not None else 1.0}

    def _ref_from_flat(self, f):
        return frames.ref_from_zup(f["x"], f["x_dot"], f["x_ddot"], f["x_dddot"], self.world, f.get("yaw", 0.0),
                                   f.get("yaw_dot", 0.0), f.get("yaw_ddot", 0.0))

    def _ref_at(self, tau):
        return self._ref_from_flat(self.trajectory.update(tau))


ALLOCATIONS = ("prioritized", "rotorpy")
YAW_TOL = 1e-9      # rad, rad/s: a smaller yaw reference is rounding (RotorPy's MinSnap gives 1.6e-12), not a heading


def hover_rotor_speed(quad_params: dict) -> float:
    """Rotor speed [rad/s] at which the rotors carry the nominal weight (RotorPy's g = 9.81)."""
    check_quad_params(quad_params)
    return float(np.sqrt(quad_params["mass"] * 9.81 / (quad_params["num_rotors"] * quad_params["k_eta"])))


ROTOR_START = ("hover", "rest")


def perturbed(quad_params: dict, mass_scale: float = 1.0, inertia_scale: float = 1.0,
              motor_lag_scale: float = 1.0) -> dict:
    """A copy of ``quad_params`` with the mass, the inertia (Ixx, Iyy, Izz and the products) and the
    rotor time constant tau_m scaled: the simulated vehicle of a model-mismatch flight (fly the copy,
    derive the controller from the original)."""
    q = dict(quad_params)
    q["mass"] = quad_params["mass"] * mass_scale
    for k in ("Ixx", "Iyy", "Izz", "Ixy", "Iyz", "Ixz"):
        if k in q:
            q[k] = quad_params[k] * inertia_scale
    if "tau_m" in q:
        q["tau_m"] = quad_params["tau_m"] * motor_lag_scale
    return q


def reference_acceleration(trajectory, t_final: float, rate: float = 200.0) -> float:
    """The largest ||x_ddot|| of a RotorPy trajectory on [0, t_final], sampled at ``rate`` Hz."""
    ts = np.linspace(0.0, t_final, max(2, int(t_final * rate) + 1))
    return float(max(np.linalg.norm(np.asarray(trajectory.update(t)["x_ddot"], float)) for t in ts))


def _reference_yaw(trajectory, t_final: float) -> float:
    ts = np.linspace(0.0, t_final, 201)
    return float(max(abs(float(trajectory.update(t).get("yaw", 0.0))) + abs(float(trajectory.update(t).get("yaw_dot", 0.0)))
                     for t in ts))


def check_flight(controller, trajectory, t_final: float) -> dict:
    """Set-up checks of a tpv_sym flight, before it is flown: the reference's largest acceleration
    against the envelope (tpv_sym.flight.envelope.check_reference through the Controller, which
    keeps the result in ``reference_check`` and its telemetry: one warning line beyond the
    envelope saying how far and what to do) and a yaw reference the law would ignore
    (ParameterError, one line: turn on yaw_tracking, e.g. vehicle_params(..., yaw=True), or pass
    ignore_yaw=True to RotorPyController).  Returns the check's dict with, besides,
    "max_reference_acceleration" (= "max_acceleration")."""
    ctl = controller.controller
    if _reference_yaw(trajectory, t_final) > YAW_TOL and ctl.params.yaw_tracking == 0 and not controller.ignore_yaw:
        raise ParameterError("yaw_tracking", "the trajectory has a yaw reference but the law holds the heading of "
                             "the extraction (64) (yaw_tracking = 0): use vehicle_params(..., yaw=True), or "
                             "RotorPyController(..., ignore_yaw=True) to ignore it")
    out = dict(ctl.check_reference(trajectory, t_final, name=f"the trajectory {type(trajectory).__name__}", warn=False))
    if out["message"]:
        warnings.warn(out["message"] + ("" if ctl.recovery or not out["beyond_envelope"] else
                                        "; without Controller(recovery=True) the law stops at the first saturated step"),
                      RuntimeWarning, stacklevel=3)
    out["max_reference_acceleration"] = out["max_acceleration"]
    return out


def fly(quad_params: dict, controller, trajectory, t_final: float, sim_rate: float, x0=None, aero: bool = True,
        *, wind=None, noise=None, yaw0: float = 0.0, rotor_start="hover", seed: int | None = None,
        time_scaling="auto"):
    """Fly one RotorPy simulation (rotorpy.simulate.simulate, never terminated early except by its
    safety checks); ``controller`` is a RotorPy controller (RotorPyController, or rotorpy's
    SE3Control); ``quad_params`` is the simulated vehicle (perturbed() makes a mismatched one:
    the controller keeps its own parameters).  x0: the initial position (default: the
    trajectory's at t = 0); the vehicle starts at rest and level with heading ``yaw0`` [rad]
    (about world z).  ``rotor_start``: "hover" (rotors at hover speed), "rest" (0 rad/s, a
    take-off) or a speed [rad/s].  ``wind``: None, a 3-vector [m/s] (ConstantWind) or a RotorPy
    wind object.  ``noise``: None (exact state feedback), "mocap" (RotorPy's default motion-capture
    noise densities, fed to the controller) or a dict of MotionCapture's mocap_params;
    ``seed`` seeds NumPy's generator, which RotorPy's noise draws from.  A RotorPyController's
    flight is checked first (check_flight: a warning beyond the envelope, an error for an ignored
    yaw reference) and reset.  ``time_scaling`` (a RotorPyController only): "auto" (default) turns
    the Controller's reference time scaling on when the reference leaves the envelope (the vehicle
    keeps the path and arrives late instead of falling behind it or flying away: README, "Beyond
    the envelope"), and leaves it as it is otherwise, so a reference inside the envelope is flown
    as before; True / False / a TimeScaling set it; None leaves it (tpv_sym/flight/time_scaling.py).  Returns a dict with
    RotorPy's time, state, control, flat (the trajectory at t), exit status, the set-up checks
    ("checks") and, time-scaled, "flat_tau" (the trajectory's x at tau = t - lag)."""
    from rotorpy.estimators.nullestimator import NullEstimator
    from rotorpy.sensors.external_mocap import MotionCapture
    from rotorpy.sensors.imu import Imu
    from rotorpy.simulate import simulate
    from rotorpy.vehicles.multirotor import Multirotor
    from rotorpy.wind.default_winds import ConstantWind, NoWind
    from rotorpy.world import World
    from scipy.spatial.transform import Rotation

    check_quad_params(quad_params)
    t_final = finite("t_final", t_final, ge=0, unit="s")
    sim_rate = finite("sim_rate", sim_rate, gt=0, unit="Hz")
    x0 = None if x0 is None else vector("x0", x0, unit="m")
    yaw0 = finite("yaw0", yaw0, unit="rad")
    if not isinstance(rotor_start, str):
        rotor_start = finite("rotor_start", rotor_start, ge=0, unit="rad/s")
    seed, aero = check_seed("seed", seed), switch("aero", aero)
    if wind is not None and not hasattr(wind, "update"):
        wind = vector("wind", wind, unit="m/s")
    if isinstance(noise, dict):
        check_mocap_params(noise)
    if not callable(getattr(trajectory, "update", None)):
        raise ParameterError("trajectory", f"must have update(t) -> flat outputs (a RotorPy trajectory), got "
                             f"{trajectory!r}"[:300])
    if not callable(getattr(controller, "update", None)):
        raise ParameterError("controller", f"must be a RotorPy controller (RotorPyController, SE3Control), got "
                             f"{controller!r}"[:300])
    if not isinstance(controller, RotorPyController) and not (
            isinstance(time_scaling, str) and time_scaling == "auto" or time_scaling is None or time_scaling is False):
        raise ParameterError("time_scaling", f"is a RotorPyController's (a tpv_sym Controller's reference); "
                             f"{type(controller).__name__} flies the trajectory as it is, got {time_scaling!r}"[:300])
    if isinstance(controller, RotorPyController) and abs(controller.controller.Ts * sim_rate - 1) > 1e-9:
        raise ParameterError("sim_rate", f"{sim_rate:g} Hz but the Controller samples at "
                             f"{1 / controller.controller.Ts:g} Hz (RotorPy calls it every step): use sim_rate = "
                             "its sample_rate")
    checks = {}
    if isinstance(controller, RotorPyController):
        apply_time_scaling(controller.controller, trajectory, t_final, time_scaling)
        controller.trajectory = trajectory
        checks = check_flight(controller, trajectory, t_final)
        controller.reset()
    p0 = np.asarray(trajectory.update(0.0)["x"], float) if x0 is None else np.asarray(x0, float)
    if isinstance(rotor_start, str):
        if rotor_start not in ROTOR_START:
            raise ParameterError("rotor_start", f"must be one of {', '.join(ROTOR_START)} or a speed, got {rotor_start!r}")
        w0 = hover_rotor_speed(quad_params) if rotor_start == "hover" else 0.0
    else:
        w0 = float(rotor_start)
    q0 = Rotation.from_euler("z", float(yaw0)).as_quat()
    state0 = {"x": p0, "v": np.zeros(3), "q": q0, "w": np.zeros(3),
              "wind": np.zeros(3), "rotor_speeds": np.full(quad_params["num_rotors"], w0)}
    if wind is None:
        wind = NoWind()
    elif not hasattr(wind, "update"):
        wind = ConstantWind(*np.asarray(wind, float).reshape(3))
    abstraction = getattr(controller, "control_abstraction", "cmd_ctbm")   # SE3Control: RotorPy's cmd_ctbm
    vehicle = Multirotor(quad_params, initial_state=state0, control_abstraction=abstraction, aero=aero)
    zero = {k: np.zeros(3) if k.endswith("density") else 0.0 for k in MOCAP_KEYS}
    if noise is None:
        mocap = MotionCapture(sampling_rate=sim_rate, mocap_params=zero, with_artifacts=False)
    elif noise == "mocap":
        mocap = MotionCapture(sampling_rate=sim_rate, with_artifacts=False)
    elif isinstance(noise, dict):
        mocap = MotionCapture(sampling_rate=sim_rate, mocap_params={**zero, **noise}, with_artifacts=False)
    else:
        raise ParameterError("noise", f"must be None, 'mocap' or a dict of mocap_params, got {noise!r}")
    if seed is not None:
        np.random.seed(seed)
    world = World.empty((-50, 50, -50, 50, -50, 50))
    out = simulate(world, state0, vehicle, controller, trajectory, wind, Imu(sampling_rate=sim_rate), mocap,
                   NullEstimator(), t_final, 1.0 / sim_rate, 0.25, noise is not None, terminate=False)
    time, state, control, flat = out[:4]
    res = {"time": time, "state": state, "control": control, "flat": flat, "exit": out[8], "checks": checks}
    if "tpv_lag" in control and np.any(np.asarray(control["tpv_lag"]) != 0):
        tau = np.asarray(time, float) - np.asarray(control["tpv_lag"], float)
        res["flat_tau"] = {"x": np.array([np.asarray(trajectory.update(float(s))["x"], float) for s in tau])}
    return res
