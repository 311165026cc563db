"""Vector layouts, defined once.

Every index into a state, controller-state, reference or parameter vector in
tpv_sym goes through this module, so the simulation, the C export and the CSV
writer cannot disagree about what lives where.

Plant state ``x`` (13), inertial frame with gravity along +z (paper, Sec. 2.1):
    p (3) position [m], v (3) velocity [m/s],
    q = (qx, qy, qz, qw) unit quaternion, vector part first, scalar last,
    omega (3) body angular velocity [rad/s].
Controller state ``xc`` (12), the integrators of the laws:
    u (3) pre-saturation virtual control, F = f(u)        (9)-(10)
    kappa1, kappa2                                      (17), (31)
    mu1_hat                                             (37)
    theta_bar_hat, the estimate of theta_bar = 1/m - theta0   (38)
    vartheta1_hat, vartheta2_hat                        (46)-(47)
    b_hat (3), the estimate of the constant part of b(t): the integral action of
        tpv_sym's variant lambda_b (translational.py); 0 with the paper's law
Reference ``ref`` (15): p_d, v_d, v_d', v_d'' (position, velocity,
acceleration, jerk of the desired path)                           (12), (29)
    then psi_d, psi_d', psi_d'': the heading reference of the yaw extension
    (extraction.py; used only when par yaw_tracking = 1, psi_d'' only by the
    analysis of omega_d'), 0 for the Section 5 helix.
Disturbance ``dist`` (6): b (3) [m/s^2], d (3) [N m]               (1a)-(1b)
"""
from __future__ import annotations

from dataclasses import dataclass, field as _field

from .failures import HEALTH_CODES as _FAILURE_HEALTH_CODES

__all__ = ["Layout", "X", "XC", "REF", "DIST", "PLANT_PAR", "NX", "NXC", "NREF", "NDIST", "NPLANT_PAR",
           "CONTROLLER_PARAMS", "PAR", "NPAR", "CSV_COLUMNS", "TELEMETRY", "NTELEMETRY", "HEALTH_CODES",
           "LOOP_PAR", "NLOOP_PAR", "pack_loop", "TIME_SCALING", "NTIME_SCALING", "TIME_SCALING_PAR",
           "NTIME_SCALING_PAR"]


@dataclass(frozen=True)
class Layout:
    """Named slices of one flat vector; ``docs``: field -> (SI unit as in params/fields.py, "" for
    none; description), read by the FMU's variable list (fmu/variables.py)."""

    name: str
    fields: tuple[tuple[str, int], ...]
    docs: dict = _field(default_factory=dict, compare=False, repr=False)

    @property
    def size(self) -> int:
        return sum(n for _, n in self.fields)

    def slice(self, field: str) -> slice:
        start = 0
        for f, n in self.fields:
            if f == field:
                return slice(start, start + n)
            start += n
        raise KeyError(f"{self.name} has no field {field!r}; fields: {[f for f, _ in self.fields]}")

    def index(self, field: str) -> int:
        s = self.slice(field)
        if s.stop - s.start != 1:
            raise KeyError(f"{self.name}.{field} is a vector; use slice()")
        return s.start

    def doc(self, field: str) -> tuple[str, str]:
        """(unit, description) of a field."""
        if field not in self.docs:
            raise KeyError(f"{self.name}.{field} has no description; add it to its Layout in tpv_sym/layout.py")
        return self.docs[field]

    def split(self, vec):
        """Dict of the fields of ``vec`` (CasADi or NumPy), last axis."""
        return {f: vec[self.slice(f)] for f, _ in self.fields}


X = Layout("x", (("p", 3), ("v", 3), ("q", 4), ("omega", 3)), {
    "p": ("m", "position, inertial frame (gravity along +z)"),
    "v": ("m/s", "velocity, inertial frame"),
    "q": ("", "unit attitude quaternion (qx, qy, qz, qw), vector part first; R(Q) maps inertial to body"),
    "omega": ("rad/s", "body angular velocity")})
XC = Layout("xc", (("u", 3), ("kappa1", 1), ("kappa2", 1), ("mu1_hat", 1),
                   ("theta_bar_hat", 1), ("vartheta1_hat", 1), ("vartheta2_hat", 1), ("b_hat", 3)), {
    "u": ("", "pre-saturation virtual control u, F = Um tanh(u/Um) (9)-(10)"),
    "kappa1": ("", "kappa1 of Phi1 (16)-(17)"), "kappa2": ("", "kappa2 of Phi2 (30)-(31)"),
    "mu1_hat": ("", "mu1_hat (37)"),
    "theta_bar_hat": ("1/kg", "theta_bar_hat, the estimate of 1/m - theta0 (38)"),
    "vartheta1_hat": ("", "vartheta1_hat (46)"), "vartheta2_hat": ("", "vartheta2_hat (47)"),
    "b_hat": ("m/s^2", "b_hat, the integral action of the variant lambda_b (0 with the paper's law)")})
REF = Layout("ref", (("p_d", 3), ("v_d", 3), ("a_d", 3), ("j_d", 3),
                     ("psi_d", 1), ("psi_d_dot", 1), ("psi_d_ddot", 1)), {
    "p_d": ("m", "desired position p_d (12)"), "v_d": ("m/s", "desired velocity v_d"),
    "a_d": ("m/s^2", "desired acceleration v_d' (15)"), "j_d": ("m/s^3", "desired jerk v_d'' (29)"),
    "psi_d": ("rad", "desired heading (read only when yaw_tracking = 1, the yaw extension)"),
    "psi_d_dot": ("rad/s", "desired heading rate (yaw extension)"),
    "psi_d_ddot": ("rad/s^2", "desired heading acceleration (yaw extension)")})
DIST = Layout("dist", (("b", 3), ("d", 3)))
# Plant parameters: the true (to the controller unknown) mass and inertia,
# and gravity, which the plant needs as much as the controller does.
PLANT_PAR = Layout("plant_par", (("m", 1), ("J", 3), ("g", 1)))

NX, NXC, NREF, NDIST, NPLANT_PAR = X.size, XC.size, REF.size, DIST.size, PLANT_PAR.size

# Controller parameter vector ``par``: every constant the control law uses, in
# this order.  m and J are absent on purpose: the controller does not know them.
CONTROLLER_PARAMS = (
    "g", "Um", "um1", "k1", "k2", "k3", "lambda1", "lambda2", "sigma1", "sigma2",
    "lambda_theta", "lambda_mu1", "epsilon", "c1", "c2", "kq",
    "lambda_vartheta1", "lambda_vartheta2", "theta0",
    "proj_B", "proj_eps", "proj_delta", "proj_n", "nu_eps",
    "shortest_rotation",   # 0: the paper's law (default); 1: tpv_sym's variant, see attitude.py
    "yaw_tracking",        # 0: the paper's extraction (64) (default); 1: Q_d with heading psi_d, see extraction.py
    "c1_yaw_ratio",        # 1: the paper's scalar c1 (default); else c1 on body z times this, see attitude.py
    "c2_yaw_ratio",        # 1: the paper's scalar c2 (default); else c2 on body z times this, see attitude.py
    # variants (tpv_sym.params.variants; 0 is the paper's law): leaks of the adaptive laws
    "kappa1_target", "kappa2_target",     # the targets of the kappa leaks: Params' kappa1(0), kappa2(0)
    "kappa1_leak", "kappa2_leak",         # (17), (31) leak toward kappa(0): kappa bounded away from 0
    "mu1_leak", "vartheta1_leak", "vartheta2_leak",   # sigma-modification of (37), (46), (47)
    "lambda_b", "b_hat_bound",            # integral action: b_hat estimates the constant part of b
    "b_hat_gate",                         # its gate on V1T (0: ungated), translational.py
    "theta_gate",                         # 1: the same gate on the mass estimate (38), translational.py
    "mu1_hat_bound", "vartheta1_hat_bound", "vartheta2_hat_bound",   # projection of (37), (46), (47) onto [0, bound]
    "s2_dead_zone", "Omega_dead_zone",    # dead-zones of (37) on ||s2|| and of (46)-(47) on ||Omega||
    "theta_clip",                         # 1: the sampled step keeps theta_bar_hat in [-(B + eps), B + eps] (p1)
    "drag_ned_xy", "drag_ned_z",          # known linear drag D_ned = diag(xy, xy, z) [1/s]: f_d + D_ned v_ned (15)
    "b_hat_gate_floor",                   # the gate's floor rho_min: rho_min + (1 - rho_min) rho (0: the gate), translational.py
)
PAR = Layout("par", tuple((name, 1) for name in CONTROLLER_PARAMS))
NPAR = PAR.size

# Column names of trajectory.csv, in order.
CSV_COLUMNS = (
    ["t", "px", "py", "pz", "vx", "vy", "vz", "qx", "qy", "qz", "qw", "wx", "wy", "wz",
     "ux", "uy", "uz", "kappa1", "kappa2", "mu1_hat", "thetabar_hat",
     "vartheta1_hat", "vartheta2_hat", "bx_hat", "by_hat", "bz_hat",
     "pdx", "pdy", "pdz", "vdx", "vdy", "vdz", "adx", "ady", "adz", "jdx", "jdy", "jdz",
     "psid", "psid_dot", "psid_ddot",
     "Fx", "Fy", "Fz", "T", "Gx", "Gy", "Gz", "qdx", "qdy", "qdz", "qdw", "wdx", "wdy", "wdz"]
)

# ---- the sampled controller (tpv_sym/model/sampled.py, generated/tpv_sampled.h) ----
# Telemetry vector of one sampled step, evaluated at the sample's (x, xc, ref)
# before xc is advanced: the virtual control F (9), the demanded f_d (15), the
# desired attitude Q_d (64) and omega_d (66), the sliding variables s1 (12),
# s2 = F - f_d, F' = w (29), the errors p_tilde, Q_tilde (41), Omega (43), the
# estimate theta_hat = theta0 + theta_bar_hat of 1/m, and the law's own thrust
# and torque (which differ from the returned command only when the step is
# unhealthy and the hold command is returned instead).
TELEMETRY = Layout("telemetry", (("F", 3), ("f_d", 3), ("Q_d", 4), ("omega_d", 3), ("s1", 3), ("s2", 3),
                                 ("w", 3), ("p_tilde", 3), ("Q_tilde", 4), ("Omega", 3), ("theta_hat", 1),
                                 ("thrust_law", 1), ("torque_law", 3)), {
    "F": ("m/s^2", "virtual control F (9)"), "f_d": ("m/s^2", "demanded f_d (15)"),
    "Q_d": ("", "desired attitude Q_d (64)"), "omega_d": ("rad/s", "desired angular velocity omega_d (66)"),
    "s1": ("", "sliding variable s1 (12)"), "s2": ("", "s2 = F - f_d"), "w": ("m/s^3", "F' = w (29)"),
    "p_tilde": ("m", "position error p_tilde"), "Q_tilde": ("", "attitude error Q_tilde (41)"),
    "Omega": ("rad/s", "Omega (43)"), "theta_hat": ("1/kg", "estimate theta_hat = theta0 + theta_bar_hat of 1/m"),
    "thrust_law": ("N", "the law's thrust (63) (differs from T only when health != 0)"),
    "torque_law": ("N m", "the law's torque (44) (differs from G only when health != 0)")})
NTELEMETRY = TELEMETRY.size

# ---- reference time scaling (tpv_sym/model/time_scaling.py, generated/tpv_time_scaling.h) ----
# Not part of the paper's law: the reference is evaluated at tau(t), tau' = s in [s_min, 1].
# State: the lag t - tau [s] (so that tau = t exactly while s = 1), s = tau' and s_dot = tau''.  Parameters: a_max, the acceleration the scaled
# reference may demand (a fraction of the envelope Um - um1 of Assumption 2); s_min; F_on, the
# fraction of Um at which |F_i| begins to slow the reference; omega_s [rad/s], the bandwidth
# of the critically damped filter that moves s toward its target.
TIME_SCALING = Layout("time_scaling", (("lag", 1), ("s", 1), ("s_dot", 1)))
TIME_SCALING_PAR = Layout("time_scaling_par", (("a_max", 1), ("s_min", 1), ("F_on", 1), ("omega_s", 1)))
NTIME_SCALING, NTIME_SCALING_PAR = TIME_SCALING.size, TIME_SCALING_PAR.size

# Health codes of a sampled step, in the order they are tested (the first that
# applies is reported).  0 is healthy; any other code means the law has left the
# domain of Theorem 1 and the step returned the hold command (sampled.py).
HEALTH_CODES = _FAILURE_HEALTH_CODES    # failures.py: the first six entries of the one failure table

# The closed loop's runtime parameter vector p, one packing for every backend and the
# verifier: the controller's par, the true plant's plant_par and the disturbance gain.
LOOP_PAR = Layout("p", (("par", NPAR), ("plant_par", NPLANT_PAR), ("dist_scale", 1)))
NLOOP_PAR = LOOP_PAR.size


def pack_loop(*, par, plant_par, dist_scale) -> list:
    """p = [par, plant_par, dist_scale] (LOOP_PAR) as a list of floats, by keyword so that
    no caller can swap the blocks."""
    out = [float(v) for v in par] + [float(v) for v in plant_par] + [float(dist_scale)]
    if len(out) != NLOOP_PAR:
        raise ValueError(f"p needs {NPAR} + {NPLANT_PAR} + 1 = {NLOOP_PAR} entries, got {len(out)}")
    return out
