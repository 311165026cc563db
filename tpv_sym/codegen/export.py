"""C99 export of the controller, plant, reference and parameters (``tpv-sym codegen``).

Writes into one directory (``generated/`` in the repository):
    tpv_controller.c/.h   tpv_controller(x, xc, ref, par) -> (thrust, torque, xc_dot)
                          tpv_controller_signals(x, xc, ref, par) -> (F, Q_d, omega_d)
    tpv_plant.c/.h        tpv_plant(x, thrust, torque, dist, plant_par) -> x_dot
    tpv_reference.c/.h    tpv_helix(t) -> ref, tpv_section5_disturbance(t) -> dist
    tpv_sampled.c/.h      tpv_sampled_step(x, xc, ref, par, Ts, ...) -> health: the controller
                          at a sample rate with a zero-order hold and the Euler update of xc
                          (tpv_sym/model/sampled.py), self-contained (needs no other file)
    tpv_allocation.c/.h   tpv_allocation(TM_to_f, thrust, moment, f_min, f_max) -> (forces,
                          reduced): the prioritized allocation of tpv_sym/model/allocation.py
                          (not part of the paper; for a flight stack without its own mixer)
    tpv_supervisor.c/.h   tpv_supervisor_step(...) -> mode: the recovery supervisor after a sampled
                          step (tpv_sym/model/supervisor.py; not part of the paper), and
                          tpv_supervised_step = tpv_sampled_step + tpv_supervisor_step (needs
                          tpv_sampled.c; -DTPV_SUPERVISOR_ALONE builds the file without it)
    tpv_time_scaling.c/.h tpv_time_scaling_step(ref_tau, ts, F_ratio, ts_par, Ts, ref, s_target): the
                          reference time scaling of tpv_sym/model/time_scaling.py (not part of the
                          paper; the reference flown slower where it leaves the envelope)
    tpv_params.h          TPV_PAR_<NAME> indices, TPV_N_PAR, Section 5 defaults
    Makefile              libtpv.a (and libtpv.so with ``make shared``)
The C is CasADi's code generator output for the same Functions the simulation
integrates, with two deterministic edits: a documentation block on each header,
and ``(void)`` casts of the unused work-array arguments so that the sources are
warning-free under ``-std=c99 -Wall -Wextra -Wpedantic -Werror``.  Output is a
pure function of the expressions and the CasADi version (recorded in the files).
"""
from __future__ import annotations

import re
import tempfile
from importlib import resources
from pathlib import Path

import casadi as ca

from ..model import disturbances, reference
from ..model.allocation import allocation_function
from ..model.closed_loop import controller_function, plant_function, signals_function
from ..layout import (CONTROLLER_PARAMS, HEALTH_CODES, NPAR, NPLANT_PAR, NREF, NTELEMETRY, NTIME_SCALING,
                      NTIME_SCALING_PAR, NX, NXC, PAR, PLANT_PAR, TELEMETRY, TIME_SCALING, TIME_SCALING_PAR, REF, X, XC)
from ..model.sampled import SAT_TOL, sampled_step_function
from ..model.supervisor import (BAD_QUATERNION, HOLD_TILT, LIMIT_TOL, MODES, QUAT_TOL, SAT_MARGIN, THETA_MIN,
                                U_LIMIT, V_MAX, OMEGA_MAX, supervisor_function)
from ..model.time_scaling import ACC_SHARE, time_scaling_function
from .. import interrupt
from ..errors import ParameterError
from ..files import atomic_write, check_output_dir
from ..params.core import Params
from ..scenario import DEFAULT_SEED, initial_state
from . import precision
from ..failures import failure
from ..params.fields import DECLARATIONS, PAR_RULES

__all__ = ["REGENERATE", "REGENERATE_FLOAT", "STEMS", "output_names", "check_destinations", "exported_functions",
           "casadi_c", "write_sampled", "write_supervisor", "generate", "forget_params", "check_float_values",
           "resolved_params", "render", "write_rendered"]

BAD_PAR = failure("bad_par").health      # 7: TPV_HEALTH_BAD_PAR, par outside its domain

REGENERATE = "tpv-sym codegen --out generated"
REGENERATE_FLOAT = "tpv-sym codegen --real float --out generated/float"

_COMMON_DOC = """\
 * Conventions (Kabiri, Atrianfar, Menhaj 2017, Sec. 2.1): SI units; inertial frame
 * with gravity along +z; thrust T >= 0 acts along -body z; unit quaternion
 * q = (qx, qy, qz, qw), vector part first, scalar last; R(Q) maps inertial to body;
 * omega is the body angular velocity [rad/s].
 *
 * Layouts:
 *   x[13]   = p[3] (m), v[3] (m/s), q[4] = (qx, qy, qz, qw), omega[3] (rad/s, body)
 *   xc[12]  = u[3] (F = Um tanh(u/Um)), kappa1, kappa2, mu1_hat, theta_bar_hat,
 *             vartheta1_hat, vartheta2_hat, b_hat[3] (m/s^2; the integral action of the
 *             variant par[TPV_PAR_LAMBDA_B], 0 with the paper's law)
 *   ref[15] = p_d[3] (m), v_d[3] (m/s), a_d[3] (m/s^2), j_d[3] (m/s^3),
 *             psi_d (rad), psi_d_dot (rad/s), psi_d_ddot (rad/s^2): heading reference,
 *             read only when par[TPV_PAR_YAW_TRACKING] = 1, the yaw extension (not
 *             the paper's law; documented in tpv_controller.h); 0 for the helix
 *   par[TPV_N_PAR] = controller parameters, indexed by TPV_PAR_<NAME> (tpv_params.h)
 *   dist[6] = b[3] (m/s^2, inertial), d[3] (N m, body)
 *   plant_par[5] = m (kg), J[3] (diagonal inertia, kg m^2), g (m/s^2)
 *
 * Calling convention (CasADi): arg[] and res[] are arrays of pointers to the
 * inputs and outputs above (a NULL output is skipped); iw and w are work arrays
 * the caller provides, of at least <name>_SZ_IW integers and <name>_SZ_W reals
 * (also returned by <name>_work).  No heap allocation, no I/O, no global mutable
 * state: the functions are reentrant.  mem is unused (pass 0).  Return value 0.
 *
 * Regenerate with: """ + REGENERATE + "\n"

_DOCS = {
    "tpv_controller": """\
/* tpv_controller: the tracking controller of Kabiri et al. (2017), (9)-(47), (63)-(66).
 *
 *   int tpv_controller(const double** arg, double** res, long long* iw, double* w, int mem);
 *   inputs  arg[0] = x[13], arg[1] = xc[12], arg[2] = ref[15], arg[3] = par[TPV_N_PAR]
 *   outputs res[0] = thrust[1] (N, (63)), res[1] = torque[3] (N m, body, (44)),
 *           res[2] = xc_dot[12] (time derivative of xc: integrate it, e.g.
 *                    xc += Ts * xc_dot at the sample period Ts)
 *
 *   tpv_controller_signals(x, xc, ref, par) -> F[3] (m/s^2, (9)), Q_d[4] (64),
 *           omega_d[3] (rad/s, (66) by the exact Jacobian of (64)) for telemetry.
 *
 * Yaw reference (par[TPV_PAR_YAW_TRACKING]; an extension, not the paper's law):
 *   0 (default): Q_d is the paper's extraction (64), whose heading is implied by
 *     the tilt (q_d3 = 0); ref's psi entries are ignored and the outputs are the
 *     paper's law exactly.
 *   1: Q_d = Q_d(64) (.) (0, 0, sin(psi_d/2), cos(psi_d/2)), the extraction's
 *     attitude turned by psi_d about the body thrust axis, so the thrust
 *     direction and the translational loop are unchanged while the heading
 *     2 atan2(q_z, eta) of Q_d equals psi_d (at zero tilt: the angle from the
 *     inertial x axis to the body x axis about +z); omega_d is the exact
 *     Jacobian through F and psi_d (= R(Q_z(psi_d)) omega_d(66) + psi_d_dot zhat).
 *     Why: the paper leaves the heading uncontrolled; a vehicle with a camera or
 *     a yaw set-point needs it (tpv_sym.model.extraction).
 *
 * Yaw-axis gains (par[TPV_PAR_C1_YAW_RATIO], par[TPV_PAR_C2_YAW_RATIO]; an
 * extension, not the paper's law):
 *   1, 1 (default): the paper's scalar gains c1 (43) and c2 (44), bit for bit.
 *   else: Omega = omega_tilde + C1 q_tilde, Gamma = -C2 Omega - kq q_tilde - nu
 *     with C1 = c1 diag(1, 1, c1_yaw_ratio), C2 = c2 diag(1, 1, c2_yaw_ratio)
 *     (body axes; ratios > 0).  Why: scalar gains give each body axis a
 *     bandwidth that falls with its inertia, and a multirotor's yaw inertia is
 *     about twice its tilt inertia, so the yaw axis lags a fast heading
 *     reference; tpv_sym.Params.for_vehicle(..., yaw_axis_gains=True) derives
 *     ratios that give yaw the tilt axes' bandwidth.  Theorem 1's attitude
 *     argument (50)-(52) holds with ||C1|| in place of c1 in (48)-(49).
 *
 * Heading wrap (with par[TPV_PAR_YAW_TRACKING] = 1): the law uses psi_d + 2 pi k,
 *   k the integer that puts it within pi of the state's twist 2 atan2(qz, qw), so
 *   Q_d takes the sign of the state quaternion and a heading reference ramping
 *   past pi is followed the short way round whatever sign the caller reports q
 *   with (eta >= 0 is common); the torque is the same for q and -q.
 *
 * Robustness variants of the adaptive laws (par[TPV_PAR_KAPPA1_LEAK],
 * TPV_PAR_KAPPA2_LEAK, TPV_PAR_MU1_LEAK, TPV_PAR_VARTHETA1_LEAK,
 * TPV_PAR_VARTHETA2_LEAK; not the paper's law, 0 = the paper's law exactly):
 *   kappa1' = (17) + lambda1 um1 kappa1_leak (kappa1_0 - kappa1), likewise kappa2
 *     with lambda2 um2 in (31): kappa_i >= kappa_i_0 - sigma_i/kappa_i_leak for
 *     ever (the paper's (17), (31) only decrease and reach 0 in a long flight).
 *   mu1_hat' = lambda_mu1 (||s2|| - mu1_leak mu1_hat) (37), vartheta_i_hat' =
 *     lambda_vartheta_i (... - vartheta_i_leak vartheta_i_hat) (46)-(47): the
 *     estimates stay bounded under measurement noise (sigma-modification).
 *   Errors then converge to a residual set instead of 0 (tpv_sym.params.variants).
 *   mu1_hat_bound, vartheta1_hat_bound, vartheta2_hat_bound > 0: the rates of
 *     (37), (46), (47) through the projection (6)-(8) onto [0, bound] (smooth,
 *     Lemma 1): each estimate stays in [0, bound] whatever the noise.
 *   s2_dead_zone, Omega_dead_zone > 0: the rates of (37) and (46)-(47) times the
 *     smooth dead-zone u^2/(u^2 + r^2), u = max(||s2|| - r, 0) (||Omega|| for
 *     (46)-(47)): no adaptation while the error is at the noise level r.
 *   theta_clip = 1 (tpv_sampled.c only): the forward-Euler step of theta_bar_hat
 *     (38) clipped to [-(proj_B + proj_eps), proj_B + proj_eps], where Lemma 1 p1
 *     keeps it in continuous time (a large step overshoots the band of (6)-(8)).
 *
 * Integral action (par[TPV_PAR_LAMBDA_B], TPV_PAR_B_HAT_BOUND, TPV_PAR_B_HAT_GATE; not
 * the paper's law, lambda_b = 0 = the paper's law exactly): xc's b_hat[3] estimates the
 *   constant horizontal part of b(t), f_d (15) - b_hat, b_hat' = lambda_b rho
 *   proj(H tanh s1, b_hat), H = diag(1, 1, 0), onto ||b_hat|| <= b_hat_bound: a
 *   constant drag beyond um1 no longer makes the vehicle drift; um1 need only exceed
 *   the varying part of b(t) (the vertical is the mass estimate's (38)).  The gate
 *   rho = r/sqrt(r^2 + 2 sum log cosh s1_i), r = b_hat_gate (rho = 1 at r = 0), slows
 *   b_hat while s1 is far outside Phi1's layer (a start's transient).
 *   theta_gate = 1 (par[TPV_PAR_THETA_GATE]; 0 = the paper's (38)): theta_bar_hat'
 *   (38) times the same rho, so that the gate's Lyapunov function Gamma(V1T) + ...
 *   cancels the mass estimate's cross term as well as b_hat's; with 0 and the gate on,
 *   (rho - 1) theta_tilde Upsilon is left in V' (tpv_sym/model/translational.py).
 *   b_hat_gate_floor = rho_min in [0, 1] (par[TPV_PAR_B_HAT_GATE_FLOOR]; 0 = the gate
 *   as above): both rates gated by rho_min + (1 - rho_min) rho instead, the derivative
 *   of Gamma_f = rho_min V1T + (1 - rho_min) Gamma: the estimates keep at least rho_min
 *   of their rate while V1T is large.
 *   Params.for_vehicle turns it on (b_hat_bound = 0.8 Um), gated, r = 2 sigma1
 *   (at most 12 g/(omega_att lambda_b) rad/s^2, gate_tilt_cap):
 *   lambda_b = K_P k1/2, under noise K_P k1/10 where k1 > k3/2 (ungated with
 *   integral_gate=False: K_P k1/5, K_P k1/10 under noise);
 *   tpv_supervisor_step freezes b_hat while F saturates (anti-windup).
 *
 * Drag extension (par[TPV_PAR_DRAG_NED_XY], TPV_PAR_DRAG_NED_Z [1/s]; 0, 0 = the paper's
 *   law exactly): a known linear drag b = -D_ned v + b_v, D_ned = diag(xy, xy, z) in the
 *   inertial frame (NED), compensated for the reference: f_d (15) + D_ned v_d and w (29)
 *   + D_ned v_d' (its exact derivative, so s2' is the paper's); um1 bounds b_v and the
 *   tracking error's drag D_ned v_tilde (tpv_sym/verify/drag.py).  RotorPy's vehicle_params
 *   derives D_ned from the rotor drag k_d, k_z at hover.
 *
 * Domain in which every output is finite (tested at its edges in
 * tests/test_c_domain.py): a unit quaternion; kappa1 sigma1 >= 1e-150 and
 * kappa2 sigma2 >= 1e-150 (below ~1e-161 (kappa sigma)^2 underflows to 0 and
 * Phi1 (16), Phi2 (30) are 0/0 at s = 0); theta0 + theta_bar_hat > 0 (kept by
 * the projection when proj_B + proj_eps < theta0); the parameter conditions of
 * tpv_sym.Params.validate (Um < g, positive gains, nu_eps >= 0); and magnitudes
 * within one of two boxes: |u_i| <= 20 Um with every other entry of x, xc and
 * ref at most 1e140, or |u_i| <= 300 Um with those entries at most 1e40
 * (cosh(u/Um)^2 of (10) multiplies w, and squared norms overflow once an
 * error reaches ~1e154: a velocity of 1e154 m/s already gives NaN).  The exact
 * equilibrium (zero errors, Omega = 0) is inside: with nu_eps = 0 the sign term
 * (45) is 0 there, as in the paper.  Outside the domain (kappa = 0 with zero
 * error, theta_hat = 0, Um >= g) outputs may be inf or NaN.
 * q and -q are the same attitude but give different torques (the law uses
 * q_tilde as it is, as in the paper).
 *
""",
    "tpv_plant": """\
/* tpv_plant: the vehicle (1a)-(1b) of Kabiri et al. (2017).
 *
 *   int tpv_plant(const double** arg, double** res, long long* iw, double* w, int mem);
 *   inputs  arg[0] = x[13], arg[1] = thrust[1] (N), arg[2] = torque[3] (N m, body),
 *           arg[3] = dist[6] = (b, d), arg[4] = plant_par[5] = (m, J1, J2, J3, g)
 *   output  res[0] = x_dot[13]
 *
 * Finite for finite inputs with m > 0 and J_i > 0.  The quaternion derivative
 * keeps |q| constant exactly (q^T q_dot = 0); a fixed-step integrator should
 * renormalise q now and then.
 *
""",
    "tpv_allocation": """\
/* tpv_allocation: prioritized control allocation for a quadrotor (tpv_sym/model/allocation.py).
 * NOT part of the paper, whose law ends at the thrust (63) and the torque (44).
 *
 *   int tpv_allocation(const double** arg, double** res, long long* iw, double* w, int mem);
 *   inputs  arg[0] = TM_to_f[16] (4 x 4, column-major: rotor forces = TM_to_f [T, Mx, My, Mz],
 *                    the inverse of the vehicle's allocation matrix), arg[1] = thrust[1] (N),
 *           arg[2] = moment[3] (N m, in the body frame of TM_to_f's columns: convert the
 *                    law's FRD torque first if the matrix is FLU), arg[3] = f_min[1],
 *           arg[4] = f_max[1] (N, each rotor's force range)
 *   outputs res[0] = forces[4] (N, each in [f_min, f_max]), res[1] = reduced[1]
 *           (1 when the thrust was clipped or a moment scaled, else 0)
 *
 * Priority when the rotors cannot deliver the whole command: the collective
 * thrust (clipped to [4 f_min, 4 f_max]), then the roll and pitch moments
 * (scaled together by the largest factor in [0, 1] that keeps every rotor in
 * range), then the yaw moment (scaled likewise), as PX4's mixer gives up yaw
 * first.  Why: a rotor-by-rotor clip of the unconstrained solution changes the
 * thrust direction the translational loop (9)-(38) relies on; on RotorPy's
 * Hummingbird with a fast yaw reference that flew the vehicle away
 * (tpv_sym/flight/README.md, "Allocation").  Finite for finite inputs with
 * f_min <= f_max.
 *
""",
    "tpv_time_scaling": f"""\
/* tpv_time_scaling: reference time scaling (tpv_sym/model/time_scaling.py).
 * NOT part of the paper's law, which takes the reference's schedule as given.
 *
 *   int tpv_time_scaling_step(const double ref_tau[15], double ts[3], double F_ratio,
 *                             const double ts_par[4], double Ts, double ref[15], double *s_target);
 *
 * One call per sample t, before tpv_sampled_step: the caller evaluates its reference at
 * tau = t - ts[TPV_TS_LAG] into ref_tau (p_d, v_d, a_d, j_d, psi_d, psi_d', psi_d'' as
 * functions of tau, the layout of ref); the call writes into ref the reference for the law,
 * the same path re-timed, tau' = s, by the chain rule
 *   v = v_tau s, a = a_tau s^2 + v_tau s', j = j_tau s^3 + 3 a_tau s s' + v_tau s'',
 *   psi' = psi'_tau s, psi'' = psi''_tau s^2 + psi'_tau s',
 * and advances ts = (lag = t - tau, s, s') in place by one step of Ts.  F_ratio is
 * max_i |F_i| / Um of the last step (telemetry of tpv_sampled_step; 0 at the first).
 * ts_par = (a_max, s_min, F_on, omega_s): s follows the target
 *   clip(min(sqrt({ACC_SHARE:g} a_max / ||a_tau||), 1 - (1 - s_min) clip((F_ratio - F_on)/(1 - F_on), 0, 1)), s_min, 1)
 * through a critically damped filter of bandwidth omega_s [rad/s], with
 * |s'| <= {1 - ACC_SHARE:g} a_max / ||v_tau||, so that ||a_tau s^2 + v_tau s'|| <= a_max once s is at its target.
 * Start with ts = (0, 1, 0).  With s = 1 (F below F_on Um, ||a_tau|| <= {ACC_SHARE:g} a_max) ref
 * equals ref_tau exactly.  Why: beyond the envelope Um - um1 (Assumption 2) F saturates
 * and the law falls behind; along the re-timed reference it keeps the path and arrives late.
 * tpv_sym.flight.time_scaling.TimeScaling.for_params: a_max = Um - um1, s_min = 0.2,
 * F_on = 0.8, omega_s = k1.  *s_target may be NULL.  Returns 0, or 1 when ts_par or Ts is outside
 * TimeScaling.validate's domain (a_max > 0, s_min in (0, 1], F_on in [0, 1), omega_s > 0, Ts > 0,
 * finite): then ref = ref_tau unchanged, ts is kept and *s_target = 1.  An entry of ts that is not
 * finite restarts from (0, 1, 0), and s is taken within [s_min, 1].  Needs no other generated file.
 *
 *   int tpv_time_scaling(const double** arg, double** res, long long* iw, double* w, int mem):
 *   the same step in CasADi's calling convention, arg = (ref_tau, ts, F_ratio, ts_par, Ts),
 *   res = (ref[15], ts_next[3], s_target, ok).
 *
""",
    "tpv_reference": """\
/* tpv_reference: the Section 5 scenario of Kabiri et al. (2017).
 *
 *   int tpv_helix(const double** arg, double** res, long long* iw, double* w, int mem);
 *   input   arg[0] = t[1] (s)
 *   output  res[0] = ref[15] = p_d, v_d, a_d, j_d of p_d(t) = (2 sin(t/pi), 2 cos(t/pi), 0.1 t),
 *           derivatives exact (CasADi AD), and psi_d = psi_d_dot = psi_d_ddot = 0
 *
 *   int tpv_section5_disturbance(...): t[1] -> dist[6] = (b(t), d(t)),
 *       b = (0.2 sin 0.2t, 0.1 cos 0.1t, 0.15 cos 0.01t) m/s^2,
 *       d = (0.1 sin 0.5t, 0.1 cos t, -0.15 cos 0.25t) N m
 *
 * Finite for every finite t.
 *
""",
}


def _named(fun: ca.Function, name: str, outputs=None) -> ca.Function:
    """The same SX Function under another (C) name, with dense outputs.

    CasADi writes only the structural nonzeros of an output; a C caller expects
    every entry of ref[15], Q_d[4], ... so each output is densified."""
    args = fun.sx_in()
    out = dict(zip(fun.name_out(), fun.call(args)))
    names = outputs or fun.name_out()
    return ca.Function(name, args, [ca.densify(out[k]) for k in names], fun.name_in(), list(names),
                       {"cse": True})


STEMS = ("tpv_controller", "tpv_plant", "tpv_reference", "tpv_sampled", "tpv_allocation", "tpv_supervisor",
         "tpv_time_scaling")


def output_names() -> list[str]:
    """The files ``generate`` writes into its folder."""
    return [f"{stem}{ext}" for stem in STEMS for ext in (".c", ".h")] + ["tpv_params.h", "Makefile"]


def check_destinations(*folders) -> None:
    """Refuse (ParameterError naming --out), before any file is written, a destination of
    ``generate`` in any of ``folders`` that is a directory or not a regular file (a FIFO, a
    device, a symbolic link): nothing is left half-written.  Creates the folders."""
    for folder in folders:
        check_output_dir(folder, "out", files=output_names())


def exported_functions() -> dict[str, list[ca.Function]]:
    """file stem (STEMS) -> the Functions generated into it."""
    signals = _named(signals_function(), "tpv_controller_signals", ["F", "Q_d", "omega_d"])
    return {
        "tpv_controller": [_named(controller_function(), "tpv_controller"), signals],
        "tpv_plant": [_named(plant_function(), "tpv_plant")],
        "tpv_reference": [_named(reference.helix().function, "tpv_helix"),
                          _named(disturbances.section5().function, "tpv_section5_disturbance")],
        "tpv_sampled": [_named(sampled_step_function(), "tpv_sampled")],
        "tpv_allocation": [_named(allocation_function(), "tpv_allocation")],
        "tpv_supervisor": [_named(supervisor_function(), "tpv_supervisor")],
        "tpv_time_scaling": [_named(time_scaling_function(), "tpv_time_scaling")],
    }


def _sampled_doc() -> str:
    health = "\n".join(f" *   {i} TPV_HEALTH_{c.upper()}" for i, c in enumerate(HEALTH_CODES))
    tel = ", ".join(f"{f}[{n}]" if n > 1 else f for f, n in TELEMETRY.fields)
    return f"""\
/* tpv_sampled: the controller of Kabiri et al. (2017) at a fixed sample rate, with a
 * zero-order hold, as flight code (or a sampled-data simulation) runs it; tpv_sym/model/sampled.py.
 *
 *   int tpv_sampled_step(const double x[13], double xc[12], const double ref[15],
 *                        const double par[TPV_N_PAR], double Ts,
 *                        double *thrust, double torque[3], double telemetry[TPV_NTELEMETRY]);
 *
 * One call per sample t_k: evaluates the law (9)-(47), (63)-(66) at (x, xc, ref),
 * writes the command (*thrust in N along -body z, torque[3] in N m, body), which the
 * caller holds over [t_k, t_k + Ts) (zero-order hold), and advances the controller's
 * integrators in place by one forward-Euler step, xc <- xc + Ts xc_dot (as
 * examples/embed_c/sil.c).  telemetry may be NULL; otherwise it receives
 * {tel}, at (x, xc) before the update (offsets TPV_TEL_<NAME> below).
 * Returns the health code (the first that applies):
{health}
 *   kappa1/kappa2 <= 0 or theta0 + theta_bar_hat <= 0 before or after the step ((16), (30), (63)
 *   singular); F_SATURATION: some |F_i| >= Um (1 - {SAT_TOL:g}) with F_i w_i > 0, F at its box (9)
 *   with w pushing outward, so u of (10) escapes; NON_FINITE: NaN/inf in x, xc, ref, Ts or in the
 *   law's outputs.  When the code is not 0 the command is the hold command
 *   thrust = g/theta0 (hover thrust of the nominal mass), torque = -c2 omega (0 if omega is not
 *   finite), and xc is left unchanged: the caller never receives NaN and should switch to its
 *   failsafe.  The law's own thrust and torque stay in telemetry (THRUST_LAW, TORQUE_LAW).
 *
 *   par is checked first (tpv_par_check below): outside its domain the step returns
 *   TPV_HEALTH_BAD_PAR ({BAD_PAR}) without evaluating the law, thrust = 0, torque = 0,
 *   telemetry (if given) 0, xc unchanged: no gain of par, not even the hold's, can be trusted.
 *
 *   int tpv_par_check(const double par[TPV_N_PAR], int *first);
 *   TPV_HEALTH_OK (0) if par is in the domain tpv_sym.Params.validate admits, else
 *   TPV_HEALTH_BAD_PAR ({BAD_PAR}), with *first (first may be NULL) the index TPV_PAR_<NAME> of the
 *   first entry outside it (-1 when none): each entry in order finite and within its rule
 *   (tpv_sym/params/fields.py: > 0, >= 0, a switch 0 or 1, proj_n a whole number), then
 *   Um < g (Theorem 1; Um) and theta0 > proj_B + proj_eps (Remark 1; theta0).  Call it at
 *   initialisation and after every parameter change (and do not arm on a non-zero code):
 *   the step's own check then never fires.
 *
 *   int tpv_sampled(const double** arg, double** res, long long* iw, double* w, int mem):
 *   the same step in CasADi's calling convention, without the check of par, arg = (x, xc, ref, par, Ts),
 *   res = (thrust, torque[3], xc_next[12], health, telemetry[TPV_NTELEMETRY]).
 *
 * Needs no other generated file.  No heap allocation, no I/O, no global mutable state.
 *
"""


def _sampled_header_block(real: str = "double") -> str:
    lines = ["/* tpv_sampled_step (see the top of this file) */",
             f"#define TPV_NTELEMETRY {NTELEMETRY}"]
    lines += [f"#define TPV_HEALTH_{c.upper()} {i}" for i, c in enumerate(HEALTH_CODES)]
    lines += [f"#define TPV_HEALTH_BAD_PAR {BAD_PAR}"]
    lines += [f"#define TPV_TEL_{f.upper()} {TELEMETRY.slice(f).start}" for f, _ in TELEMETRY.fields]
    if real == "double":
        lines += ["int tpv_par_check(const double *par, int *first);",
                  "int tpv_sampled_step(const double *x, double *xc, const double *ref, const double *par, double Ts,",
                  "                     double *thrust, double *torque, double *telemetry);", ""]
    else:
        lines += ["int tpv_par_check(const casadi_real *par, int *first);",
                  "int tpv_sampled_step(const casadi_real *x, casadi_real *xc, const casadi_real *ref,",
                  "                     const casadi_real *par, casadi_real Ts,",
                  "                     casadi_real *thrust, casadi_real *torque, casadi_real *telemetry);", ""]
    return "\n".join(lines)


_PAR_KINDS = ("any finite", "> 0", ">= 0", "0 or 1", "a whole number >= 0", "in [0, 1]")


def _par_kind(name: str, rule) -> int:
    """The kind (_PAR_KINDS) tpv_par_check tests for a par entry's rule (params/fields.py)."""
    inf = float("inf")
    kind = {(-inf, inf, False, False): 0, (0.0, inf, True, False): 1, (0.0, inf, False, False): 2,
            (0.0, 1.0, False, True): 3, (0.0, inf, False, True): 4, (0.0, 1.0, False, False): 5}.get((rule.lo, rule.hi, rule.lo_open, rule.integer))
    if kind is None:
        raise ValueError(f"par entry {name}: its rule ({rule.text!r}) has no kind in tpv_par_check "
                         f"(codegen/export.py _PAR_KINDS)")
    return kind


def _par_check_c(real: str, alone: bool = False) -> str:
    """tpv_par_check: the par vector against the domain of Params.validate (params/fields.py
    par_domain_error, in the same order), and tpv_par_reject, the step's answer to a bad par.
    ``alone``: the same check as tpv_supervisor.c's own static copy for -DTPV_SUPERVISOR_ALONE
    (tpv_supervisor_par_run, tpv_supervisor_par_check; no reject), which has no tpv_sampled.c."""
    r = "double" if real == "double" else "casadi_real"
    run, check = ("tpv_supervisor_par_run", "tpv_supervisor_par_check") if alone else ("tpv_par_run", "tpv_par_check")
    f = "" if real == "double" else "f"
    kinds = [_par_kind(n, rule) for n, rule in zip(CONTROLLER_PARAMS, PAR_RULES)]
    huge = "HUGE_VAL" if real == "double" else "HUGE_VALF"
    at = {n: i for i, n in enumerate(CONTROLLER_PARAMS)}
    # runs of consecutive entries of kind > 0 or >= 0 are one loop each (tpv_par_run); the rest one test
    # each, in par's order (a table of kinds in one loop cost ~880 instructions per step on a Cortex-M4,
    # straight-line code for every entry 1.7 kB of text)
    lines, i = [], 0
    while i < len(kinds):
        k, n = kinds[i], CONTROLLER_PARAMS[i]
        if k in (1, 2):
            j = i
            while j < len(kinds) and kinds[j] == k:
                j += 1
            names = CONTROLLER_PARAMS[i] + ("" if j == i + 1 else f" .. {CONTROLLER_PARAMS[j - 1]}")
            lines.append(f"  if ((bad = {run}(par, {i}, {j}, {k == 1:d})) >= 0) goto done;    "
                         f"/* {names}: {_PAR_KINDS[k]} */")
            i = j
            continue
        test = {0: "v - v == 0", 3: "v == 0 || v == 1", 4: f"v >= 0 && v < {huge} && v == floor{f}(v)",
                5: "v >= 0 && v <= 1"}[k]
        lines.append(f"  if (!({test.replace('v', f'par[{i}]')})) {{ bad = {i}; goto done; }}    /* {n}: {_PAR_KINDS[k]} */")
        i += 1
    lines.append(f"  if (!(par[{at['Um']}] < par[{at['g']}])) {{ bad = {at['Um']}; goto done; }}    /* Um < g (Theorem 1) */")
    lines.append(f"  if (!(par[{at['theta0']}] > par[{at['proj_B']}] + par[{at['proj_eps']}])) bad = {at['theta0']};"
                 "    /* theta0 > proj_B + proj_eps (Remark 1) */")
    body = "\n".join(lines)
    head = (f"/* tpv_par_check of tpv_sampled.c (tpv_sampled.h), copied for TPV_SUPERVISOR_ALONE. */\n"
            f"static int {check}(const {r} *par, int *first) {{") if alone else \
        f"CASADI_SYMBOL_EXPORT int {check}(const {r} *par, int *first) {{"
    reject = "" if alone else f"""
/* The step's answer to a par outside its domain: no command (0), telemetry 0, xc unchanged. */
static int tpv_par_reject({r} *thrust, {r} *torque, {r} *telemetry) {{
  int i;
  *thrust = 0;
  for (i = 0; i < 3; ++i) torque[i] = 0;
  if (telemetry) for (i = 0; i < {NTELEMETRY}; ++i) telemetry[i] = 0;
  return {BAD_PAR};
}}
"""
    return f"""
/* The first entry of par[a..b) that is not finite and >= 0 (> 0 if strict), or -1. */
static int {run}(const {r} *par, int a, int b, int strict) {{
  int i;
  for (i = a; i < b; ++i) {{
    const {r} v = par[i];
    if (!(v >= 0 && v < {huge}) || (strict && v == 0)) return i;
  }}
  return -1;
}}

/* par against the domain of tpv_sym.Params.validate (tpv_sym/params/fields.py par_domain_error):
   each entry finite and within its rule, then Um < g and theta0 > proj_B + proj_eps; returns
   TPV_HEALTH_OK or TPV_HEALTH_BAD_PAR, *first (if first is not NULL) the index of the first
   entry outside it, -1 if none. */
{head}
  int bad = -1;
{body}
done:
  if (first) *first = bad;
  return bad < 0 ? 0 : {BAD_PAR};
}}
{reject}"""


def _sampled_c_float(sz_iw: int, sz_w: int) -> str:
    """The flat wrapper of the float build: typed casadi_real (the float sources refuse any other
    casadi_real), work arrays only as large as the generated tpv_sampled_work reports."""
    f = sampled_step_function()
    decl = (f"  casadi_int iw[{sz_iw}];\n" if sz_iw else "") + (f"  casadi_real w[{sz_w}];\n" if sz_w else "")
    work = ("iw" if sz_iw else "0") + ", " + ("w" if sz_w else "0")
    return _par_check_c("float") + f"""
/* Flat wrapper: one sampled step, xc advanced in place; returns the health code. */
CASADI_SYMBOL_EXPORT int tpv_sampled_step(const casadi_real *x, casadi_real *xc, const casadi_real *ref,
                                          const casadi_real *par, casadi_real Ts, casadi_real *thrust,
                                          casadi_real *torque, casadi_real *telemetry) {{
  const casadi_real *arg[{f.sz_arg()}];
  casadi_real *res[{f.sz_res()}];
{decl}  casadi_real xc_next[{NXC}], health = 5.0f;
  int i;
  if (tpv_par_check(par, 0)) return tpv_par_reject(thrust, torque, telemetry);
  arg[0] = x; arg[1] = xc; arg[2] = ref; arg[3] = par; arg[4] = &Ts;
  res[0] = thrust; res[1] = torque; res[2] = xc_next; res[3] = &health; res[4] = telemetry;
  tpv_sampled(arg, res, {work}, 0);
  for (i = 0; i < {NXC}; ++i) xc[i] = xc_next[i];
  return (int)health;
}}

"""


def _sampled_c() -> str:
    f = sampled_step_function()
    return _par_check_c("double") + f"""
/* Flat wrapper: one sampled step, xc advanced in place; returns the health code. */
CASADI_SYMBOL_EXPORT int tpv_sampled_step(const double *x, double *xc, const double *ref, const double *par,
                                          double Ts, double *thrust, double *torque, double *telemetry) {{
  const casadi_real *arg[{f.sz_arg()}];
  casadi_real *res[{f.sz_res()}];
  casadi_int iw[{f.sz_iw() + 1}];
  casadi_real w[{f.sz_w() + 1}];
  casadi_real xc_next[{NXC}], health = 5.0;
  int i;
  if (tpv_par_check(par, 0)) return tpv_par_reject(thrust, torque, telemetry);
  arg[0] = x; arg[1] = xc; arg[2] = ref; arg[3] = par; arg[4] = &Ts;
  res[0] = thrust; res[1] = torque; res[2] = xc_next; res[3] = &health; res[4] = telemetry;
  tpv_sampled(arg, res, iw, w, 0);
  for (i = 0; i < {NXC}; ++i) xc[i] = xc_next[i];
  return (int)health;
}}

"""


def _supervisor_doc() -> str:
    modes = "\n".join(f" *   {i} TPV_MODE_{m.upper()}" for i, m in enumerate(MODES))
    return f"""\
/* tpv_supervisor: the recovery supervisor around tpv_sampled_step (tpv_sym/model/supervisor.py).
 * NOT part of the paper's law, which ends at thrust (63) and torque (44) inside the domain
 * of Theorem 1: it decides what is flown when a step leaves that domain and brings the law
 * back at the first step at which the cause has passed (no latching).  The same Function is
 * what tpv_sym.Controller(recovery=True) evaluates, with every backend.
 *
 *   int tpv_supervised_step(const double x[13], double xc[12], const double ref[15],
 *                           const double par[TPV_N_PAR], const double xc0[12], double Ts,
 *                           double *thrust, double torque[3], double telemetry[TPV_NTELEMETRY],
 *                           int *mode);
 *   One supervised sample: tpv_sampled_step (tpv_sampled.h: same x, xc, ref, par, Ts, units and
 *   frames), then tpv_supervisor_step; returns tpv_sampled_step's health code, or
 *   TPV_HEALTH_BAD_QUATERNION ({BAD_QUATERNION}) when the quaternion of x is not unit
 *   (| |q| - 1 | > TPV_SUPERVISOR_QUAT_TOL = {QUAT_TOL:g}, zero and inf included), writes the
 *   command to fly (*thrust in N along -body z, torque[3] in N m, body) and the mode (mode and
 *   telemetry may be NULL), advances xc in place.  xc0: the initial estimates (tpv_xc0_default,
 *   or those xc was reset to): the values a re-initialised estimate takes.  Needs tpv_sampled.c
 *   (and includes tpv_sampled.h); defined unless TPV_SUPERVISOR_ALONE is.
 *
 *   int tpv_supervisor_step(const double x[13], const double xc_before[12], double xc[12],
 *                           int health, const double telemetry[TPV_NTELEMETRY],
 *                           const double par[TPV_N_PAR], const double xc0[12], double Ts,
 *                           double *thrust, double torque[3]);
 *   The supervisor alone, after a tpv_sampled_step of your own: x, xc_before (xc before that
 *   step), its health code and telemetry; xc (after the step) is advanced in place; writes the
 *   command; returns the mode.  Self-contained.
 *
 * Modes (returned; the mode of a step depends on that step alone):
{modes}
 *   LAW: health 0 and F inside the anti-windup limit: the law's command and xc update, with
 *     u_i clamped to [-u_lim, u_lim], u_lim = Um atanh(1 - {SAT_MARGIN:g}) = {U_LIMIT:.6f} Um.
 *   SATURATED: some |F_i| >= (1 - {SAT_MARGIN:g}) Um (1 - {LIMIT_TOL:g}) with F_i w_i > 0 (F (9) at
 *     the limit, to rounding, w (29) pushing outward), or health F_SATURATION: the law's own
 *     command (TPV_TEL_THRUST_LAW, TPV_TEL_TORQUE_LAW: bounded, F is) is flown; u (10)-(11) is clamped to [-u_lim, u_lim]
 *     (after one Euler step of u' = cosh^2(u/Um) w from the clamp on an F_SATURATION step, whose
 *     xc tpv_sampled_step froze), so |F_i| <= (1 - {SAT_MARGIN:g}) Um and F leaves the edge as soon
 *     as w turns; kappa1, kappa2, mu1_hat, theta_bar_hat and b_hat (the integral action, variant
 *     lambda_b) keep their values of xc_before (their updates would integrate the error the
 *     saturation causes, not the model error).
 *   theta_bar_hat is not clamped here: tpv_sampled_step keeps it in [-(proj_B + proj_eps),
 *     proj_B + proj_eps] with par[TPV_PAR_THETA_CLIP] = 1 (the variant theta_clip).
 *   HOLD: a quaternion of x that is not unit (as above; the law's R(Q) would silently scale it:
 *     xc_before is kept, whatever the sampled step wrote, and the hold flies without the attitude,
 *     as for a non-finite quaternion), any other non-zero health or a non-finite law command:
 *     the estimate at a singularity
 *     is re-initialised from xc0 (KAPPA1_ZERO: kappa1, KAPPA2_ZERO: kappa2, THETA_HAT_ZERO:
 *     theta_bar_hat), every non-finite entry of xc too, and the hold command is flown: it asks
 *     for the acceleration a = -k_v v (k_v = min(k1, (kq + c1 c2)/(5 c2)); v clamped to
 *     +-{V_MAX:g} m/s, 0 if not finite), vertical part in [-Um, Um], horizontal part at most
 *     {HOLD_TILT:g} (g - a_3), so the thrust direction g zhat - a is within atan({HOLD_TILT:g}) of
 *     vertical; thrust = its part along body z over theta_hat (theta0 + theta_bar_hat, or theta0
 *     if that is below {THETA_MIN:g} theta0 or not finite), finite and >= 0;
 *     torque = kp (zhat x d) - c2 omega, kp = (kq + c1 c2)/2, d the wanted thrust axis in the
 *     body frame (the linearised (44)), omega clamped to +-{OMEGA_MAX:g} rad/s.  Non-finite v counts
 *     as 0; a non-finite quaternion gives thrust g/theta_hat, torque -c2 omega (0 for a non-finite
 *     omega).
 *   BAD_PAR: health TPV_HEALTH_BAD_PAR ({BAD_PAR}; tpv_sampled_step's check of par,
 *     tpv_par_check in tpv_sampled.h): mode HOLD with thrust 0, torque 0 and xc unchanged, no
 *     supervisor (no gain of par can be trusted for a hold).  tpv_supervisor_step checks par
 *     itself (tpv_par_check; its own copy with TPV_SUPERVISOR_ALONE): a par outside the domain, or
 *     health TPV_HEALTH_BAD_PAR, returns mode HOLD with thrust 0, torque 0 and xc = xc_before.
 *   The command is finite for every x, xc_before, xc, health and telemetry (NaN and inf
 *   included) when par satisfies tpv_sym.Params.validate and xc0 is finite, the hold's torque
 *   at most kp + c2 {OMEGA_MAX:g} per axis (tests/test_supervisor_c.py; the bounds are checked by `tpv-sym verify`, entries
 *   "supervisor ...").  xc after a SATURATED step keeps any non-finite entry of xc (an
 *   F_SATURATION step reports that code first); the next step's HOLD re-initialises it.
 *
 *   int tpv_supervisor(const double** arg, double** res, long long* iw, double* w, int mem):
 *   the supervisor in CasADi's calling convention, arg = (x, xc_before, xc, health, telemetry,
 *   par, xc0, Ts), res = (thrust, torque[3], xc_next[12], mode, health_out: the supervised health).
 *
 * No heap allocation, no I/O, no global mutable state.
 *
"""


def _supervisor_header_block(real: str = "double") -> str:
    r = "double" if real == "double" else "casadi_real"
    lines = ["/* tpv_supervisor_step, tpv_supervised_step (see the top of this file) */"]
    lines += [f"#define TPV_MODE_{m.upper()} {i}" for i, m in enumerate(MODES)]
    lines += [f"#define TPV_SAT_MARGIN {SAT_MARGIN!r}", f"#define TPV_HOLD_TILT {HOLD_TILT!r}",
              f"#define TPV_HEALTH_BAD_QUATERNION {BAD_QUATERNION}",
              f"#define TPV_SUPERVISOR_QUAT_TOL {QUAT_TOL!r}",
              f"int tpv_supervisor_step(const {r} *x, const {r} *xc_before, {r} *xc, int health,",
              f"                        const {r} *telemetry, const {r} *par, const {r} *xc0, {r} Ts,",
              f"                        {r} *thrust, {r} *torque);",
              "#ifndef TPV_SUPERVISOR_ALONE",
              '#include "tpv_sampled.h"  /* TPV_HEALTH_*, TPV_TEL_*, tpv_sampled_step */',
              f"int tpv_supervised_step(const {r} *x, {r} *xc, const {r} *ref, const {r} *par, const {r} *xc0,",
              f"                        {r} Ts, {r} *thrust, {r} *torque, {r} *telemetry, int *mode);",
              "#endif", ""]
    return "\n".join(lines)


def _supervisor_c(real: str, sz_iw: int, sz_w: int) -> str:
    """The flat wrappers of tpv_supervisor.c (double or float build)."""
    f = supervisor_function()
    r = "double" if real == "double" else "casadi_real"
    two = "2.0" if real == "double" else "2.0f"
    decl = (f"  casadi_int iw[{sz_iw}];\n" if sz_iw else "") + (f"  casadi_real w[{sz_w}];\n" if sz_w else "")
    work = ("iw" if sz_iw else "0") + ", " + ("w" if sz_w else "0")
    return f"""
/* The supervisor after one sampled step, xc advanced in place; returns the mode and writes the
   supervised health (the step's code, or TPV_HEALTH_BAD_QUATERNION) to *health_out. */
static int tpv_supervisor_run(const {r} *x, const {r} *xc_before, {r} *xc, int health,
                              const {r} *telemetry, const {r} *par, const {r} *xc0, {r} Ts,
                              {r} *thrust, {r} *torque, int *health_out) {{
  const casadi_real *arg[{f.sz_arg()}];
  casadi_real *res[{f.sz_res()}];
{decl}  casadi_real xc_next[{NXC}], code = (casadi_real)health, mode = {two}, code_out = code;
  int i;
  arg[0] = x; arg[1] = xc_before; arg[2] = xc; arg[3] = &code; arg[4] = telemetry; arg[5] = par;
  arg[6] = xc0; arg[7] = &Ts;
  res[0] = thrust; res[1] = torque; res[2] = xc_next; res[3] = &mode; res[4] = &code_out;
  tpv_supervisor(arg, res, {work}, 0);
  for (i = 0; i < {NXC}; ++i) xc[i] = xc_next[i];
  *health_out = (int)code_out;
  return (int)mode;
}}

#ifdef TPV_SUPERVISOR_ALONE
{_par_check_c(real, alone=True)}
#define TPV_SUPERVISOR_PAR_BAD(par) tpv_supervisor_par_check(par, 0)
#else
#include "tpv_sampled.h"
#define TPV_SUPERVISOR_PAR_BAD(par) tpv_par_check(par, 0)
#endif

/* Flat wrapper: the supervisor after one sampled step, xc advanced in place; returns the mode.  A
   par outside its domain (tpv_par_check) or health TPV_HEALTH_BAD_PAR: mode hold, thrust 0, torque 0,
   xc = xc_before (no gain of par can be trusted, for the law's update as for a hold). */
CASADI_SYMBOL_EXPORT int tpv_supervisor_step(const {r} *x, const {r} *xc_before, {r} *xc, int health,
                                             const {r} *telemetry, const {r} *par, const {r} *xc0, {r} Ts,
                                             {r} *thrust, {r} *torque) {{
  int i, supervised;
  if (health == {BAD_PAR} || TPV_SUPERVISOR_PAR_BAD(par)) {{
    *thrust = 0;
    for (i = 0; i < 3; ++i) torque[i] = 0;
    for (i = 0; i < {NXC}; ++i) xc[i] = xc_before[i];
    return {MODES.index("hold")};
  }}
  return tpv_supervisor_run(x, xc_before, xc, health, telemetry, par, xc0, Ts, thrust, torque, &supervised);
}}

#ifndef TPV_SUPERVISOR_ALONE

/* Flat wrapper: tpv_sampled_step, then the supervisor; returns the supervised health code. */
CASADI_SYMBOL_EXPORT int tpv_supervised_step(const {r} *x, {r} *xc, const {r} *ref, const {r} *par,
                                             const {r} *xc0, {r} Ts, {r} *thrust, {r} *torque,
                                             {r} *telemetry, int *mode) {{
  casadi_real xc_before[{NXC}], own[{NTELEMETRY}];
  casadi_real *tel = telemetry ? telemetry : own;
  int i, health, m;
  for (i = 0; i < {NXC}; ++i) xc_before[i] = xc[i];
  health = tpv_sampled_step(x, xc, ref, par, Ts, thrust, torque, tel);
  if (health == TPV_HEALTH_BAD_PAR) {{       /* no gain to hold with: the step's zero command, xc unchanged */
    if (mode) *mode = {MODES.index("hold")};     /* TPV_MODE_HOLD */
    return health;
  }}
  m = tpv_supervisor_run(x, xc_before, xc, health, tel, par, xc0, Ts, thrust, torque, &health);
  if (mode) *mode = m;
  return health;
}}
#endif

"""


def _time_scaling_header_block(real: str = "double") -> str:
    r = "double" if real == "double" else "casadi_real"
    lines = ["/* tpv_time_scaling_step (see the top of this file) */",
             f"#define TPV_NTS {NTIME_SCALING}", f"#define TPV_NTS_PAR {NTIME_SCALING_PAR}"]
    lines += [f"#define TPV_TS_{f.upper()} {TIME_SCALING.index(f)}" for f, _ in TIME_SCALING.fields]
    lines += [f"#define TPV_TS_PAR_{f.upper()} {TIME_SCALING_PAR.index(f)}" for f, _ in TIME_SCALING_PAR.fields]
    lines += [f"int tpv_time_scaling_step(const {r} *ref_tau, {r} *ts, {r} F_ratio, const {r} *ts_par, {r} Ts,",
              f"                          {r} *ref, {r} *s_target);", ""]
    return "\n".join(lines)


def _time_scaling_c(real: str, sz_iw: int, sz_w: int) -> str:
    f = time_scaling_function()
    r = "double" if real == "double" else "casadi_real"
    decl = (f"  casadi_int iw[{sz_iw}];\n" if sz_iw else "") + (f"  casadi_real w[{sz_w}];\n" if sz_w else "")
    work = ("iw" if sz_iw else "0") + ", " + ("w" if sz_w else "0")
    return f"""
/* Flat wrapper: one step of the time scaling, ts advanced in place; returns 0, or 1 for settings
   outside TimeScaling.validate's domain (ref = ref_tau, ts kept). */
CASADI_SYMBOL_EXPORT int tpv_time_scaling_step(const {r} *ref_tau, {r} *ts, {r} F_ratio, const {r} *ts_par,
                                               {r} Ts, {r} *ref, {r} *s_target) {{
  const casadi_real *arg[{f.sz_arg()}];
  casadi_real *res[{f.sz_res()}];
{decl}  casadi_real ts_next[{NTIME_SCALING}], ok = 0;
  int i;
  arg[0] = ref_tau; arg[1] = ts; arg[2] = &F_ratio; arg[3] = ts_par; arg[4] = &Ts;
  res[0] = ref; res[1] = ts_next; res[2] = s_target; res[3] = &ok;
  tpv_time_scaling(arg, res, {work}, 0);
  for (i = 0; i < {NTIME_SCALING}; ++i) ts[i] = ts_next[i];
  return ok != 0 ? 0 : 1;
}}

"""


_WORKER = re.compile(r"(static int casadi_f\d+\(const casadi_real\*\* arg, casadi_real\*\* res, "
                     r"casadi_int\* iw, casadi_real\* w, int mem\) \{\n)")
_RELEASE = re.compile(r"(void \w+_release\(int mem\) \{\n)")


# Generated files that get a documented header block and a flat wrapper appended: stem -> (header
# block of real, wrapper C of (real, iw size, w size)).
_APPENDED = {"tpv_supervisor": (_supervisor_header_block, _supervisor_c),
             "tpv_time_scaling": (_time_scaling_header_block, _time_scaling_c)}


def _silence_unused(src: str) -> str:
    src = _WORKER.sub(r"\1  (void)iw; (void)w; (void)mem;\n", src)
    return _RELEASE.sub(r"\1  (void)mem;\n", src)


def casadi_c(stem: str, funs, real: str = "double") -> tuple[str, str]:
    """(source, header) of CasADi's C for ``funs`` in ``stem``.c/.h, warning-free under -Wall -Wextra
    (the work arguments a function does not use are cast to void): what generated/ holds before
    the float rewrite and the wrappers, and the FMU's sources."""
    cg = ca.CodeGenerator(stem + ".c", {"with_header": True, "casadi_real": real,
                                        "casadi_int": "long long int"})
    for f in funs:
        cg.add(f)
    with tempfile.TemporaryDirectory() as tmp:     # CasADi writes here; the caller writes the files
        cg.generate(tmp + "/")
        return _silence_unused(Path(tmp, f"{stem}.c").read_text()), Path(tmp, f"{stem}.h").read_text()


def _par_comment(name: str) -> str:
    """The comment above TPV_PAR_<NAME>: the field's declaration (params/fields.py: unit, equation,
    what it is, its rule); a par entry that is no field (the kappa leaks' targets) is described
    by its Params property."""
    d = DECLARATIONS.get(name)
    if d is None:
        doc = " ".join(getattr(Params, name).__doc__.split())
        return f"{name}: {doc[0].lower()}{doc[1:]}"
    unit = f" [{d.unit}]" if d.unit else ""
    return f"{name}{unit}, {d.equation}: {d.doc}; {d.rule.text}".replace("*/", "* /")


def _params_header(preset: str = "section5", params: Params | None = None, source: str = "") -> str:
    """tpv_params.h for the preset, or for ``params`` (from ``source``) when given."""
    p = Params.preset(preset) if params is None else params
    custom = params is not None
    vals = p.controller_vector()
    x0 = initial_state(DEFAULT_SEED)
    lines = [
        "/* tpv_params.h: the controller parameter vector par[TPV_N_PAR] of tpv_controller,",
        " * indexed by the paper's symbols, each index with its field's declaration (unit,",
        " * equation, meaning, rule: tpv_sym/params/fields.py), and the Section 5 scenario",
        " * (Kabiri et al. 2017). um1 is not given in the paper (tpv_sym chooses 1.0:",
        " * tpv_sym/params/README.md, \"Section 5 defaults\"); the extensions and variants are",
        " * described in tpv_controller.h.",
        " * Regenerate with: " + REGENERATE,
        " */",
    ] + ([
        f"/* PARAMETERS from {source} (`tpv-sym codegen --params FILE` or codegen.generate(params=...)):",
        " * tpv_par_default, tpv_plant_par_default and tpv_xc0_default hold these values, NOT the",
        " * paper's Section 5 values (unless the source repeats them). */",
    ] if custom else [] if preset == "section5" else [
        f"/* PRESET {preset!r} (tpv_sym/presets/{preset}.toml, written by `tpv-sym codegen --preset {preset}`):",
        " * tpv_par_default holds these gains, NOT the paper's Section 5 values; how they were found",
        " * and what they achieved on held-out draws is in the preset file's header:",
    ] + [" *   " + ln.lstrip("# ").rstrip() for ln in _preset_header(preset)] + [" */"]) + [
        "#ifndef TPV_PARAMS_H",
        "#define TPV_PARAMS_H",
        "",
    ]
    for i, name in enumerate(CONTROLLER_PARAMS):
        lines.append(f"/* {_par_comment(name)} */")
        lines.append(f"#define TPV_PAR_{name.upper()} {i}")
    lines += [f"#define TPV_N_PAR {NPAR}", f"#define TPV_NX {NX}", f"#define TPV_NXC {NXC}",
              f"#define TPV_NREF {NREF}",
              f"#define TPV_NPLANT_PAR {NPLANT_PAR}", "",
              "/* Offsets of the fields of x, xc and ref (tpv_sym/layout.py; a vector field's entries follow",
              " * its offset: q = (qx, qy, qz, qw) at TPV_X_Q .. TPV_X_Q + 3). */"]
    lines += [f"#define TPV_{layout.name.upper()}_{f.upper()} {layout.slice(f).start}"
              for layout in (X, XC, REF) for f, _ in layout.fields]
    lines += ["",
              ("/* Section 5 values of par (nu_eps as in tpv_sym.Params; set it to 0 for the exact law). */"
               if preset == "section5" and not custom else
               f"/* Values of par from {source} (nu_eps: 0 is the exact law). */" if custom else
               f"/* Values of par from the preset {preset!r} (nu_eps as in tpv_sym.Params; 0 is the exact law). */"),
              "static const double tpv_par_default[TPV_N_PAR] = {"]
    lines += [f"  {float(v)!r}, /* {n} */" for n, v in zip(CONTROLLER_PARAMS, vals)]
    lines += ["};", "", "/* Section 5 plant: m, J (diagonal), g. */",
              "static const double tpv_plant_par_default[TPV_NPLANT_PAR] = {"]
    pp = p.plant_vector()
    names = [f for f, n in PLANT_PAR.fields for _ in range(n)]
    lines += [f"  {float(v)!r}, /* {n} */" for n, v in zip(names, pp)]
    lines += ["};", "", "/* Section 5 initial estimates xc(0). */", "static const double tpv_xc0_default[TPV_NXC] = {"]
    xnames = [f for f, n in XC.fields for _ in range(n)]
    lines += [f"  {float(v)!r}, /* {n} */" for n, v in zip(xnames, p.xc0())]
    lines += ["};", "", f"/* x(0) of tpv_sym's default Section 5 run (tpv_sym.initial_state({DEFAULT_SEED})). */",
              "static const double tpv_x0_default[TPV_NX] = {"]
    lines += [f"  {float(v)!r}," for v in x0]
    lines += ["};", "", "#endif /* TPV_PARAMS_H */", ""]
    return "\n".join(lines)


_MAKEFILE = """\
# Builds libtpv.a from the generated sources (``make shared`` also builds libtpv.so).
# Regenerate the sources with: {regen}
CC ?= cc
CFLAGS ?= -std=c99 -Wall -Wextra -Wpedantic -Werror -O2
SRC = tpv_controller.c tpv_plant.c tpv_reference.c tpv_sampled.c tpv_allocation.c tpv_supervisor.c tpv_time_scaling.c
OBJ = $(SRC:.c=.o)

all: libtpv.a

libtpv.a: $(OBJ)
\t$(AR) rcs $@ $(OBJ)

shared: libtpv.so

libtpv.so: $(SRC)
\t$(CC) $(CFLAGS) -fPIC -shared -o $@ $(SRC) -lm

%.o: %.c
\t$(CC) $(CFLAGS) -c -o $@ $<

clean:
\trm -f $(OBJ) libtpv.a libtpv.so

.PHONY: all shared clean
""".format(regen=REGENERATE)


_WORK_SIZE = re.compile(r"if \(sz_(iw|w)\) \*sz_\1 = (\d+);")
_REAL_DEFAULT = "#ifndef casadi_real\n#define casadi_real float\n#endif\n"


def _float_source(stem: str, src: str) -> str:
    """The float build of one generated source (tpv_sym/codegen/precision.py)."""
    src = precision.to_float(src)
    assert _REAL_DEFAULT in src, stem
    return src.replace(_REAL_DEFAULT, _REAL_DEFAULT + "\n" + precision.real_guard(stem), 1)


def _float_doc(doc: str, stem: str) -> str:
    doc = doc.replace("const double**", "const float**").replace("double**", "float**")
    doc = re.sub(r"\bdouble\b", "float", doc)
    head = (" * SINGLE PRECISION build (tpv-sym codegen --real float): casadi_real is float, every\n"
            " * literal and math function is float, nothing is promoted to double.\n *\n")
    first_end = doc.index("\n *\n") + len("\n *\n")
    doc = doc[:first_end] + head + doc[first_end:]
    if stem == "tpv_controller":
        start = doc.index(" * Domain in which every output is finite")
        end = doc.index(" * q and -q are the same attitude")
        doc = doc[:start] + precision.FLOAT_DOMAIN + precision.FLOAT_NU_EPS_NOTE + doc[end:]
    elif stem == "tpv_sampled":
        end = doc.index(" * Needs no other generated file.")
        doc = doc[:end] + precision.FLOAT_DOMAIN + precision.FLOAT_NU_EPS_NOTE + " *\n" + doc[end:]
    return doc.replace(REGENERATE, REGENERATE_FLOAT)


def _float_params_header(text: str) -> str:
    """tpv_params.h of the float build: float arrays, float literals."""
    text = text.replace("static const double ", "static const float ").replace(REGENERATE, REGENERATE_FLOAT)
    text = re.sub(r"(?m)^  (-?[0-9.]+(?:e[+-]?[0-9]+)?),",
                  lambda m: "  " + precision.float_literal(float(m.group(1))) + ",", text)
    return text.replace(" * Regenerate with:", " * SINGLE PRECISION build: use nu_eps > 0 and positions relative to the reference (tpv_sampled.h).\n"
                        " * Regenerate with:", 1)


_MAKEFILE_FLOAT = _MAKEFILE.replace(REGENERATE, REGENERATE_FLOAT).replace(
    "-Werror -O2", "-Werror -Wdouble-promotion -ffp-contract=off -O2").replace(
    "# Builds libtpv.a", "# Single-precision build (every source refuses another casadi_real).\n# Builds libtpv.a")


def _write_stem(out: Path, stem: str, funs, real: str = "double") -> list[Path]:
    files = _render_stem(stem, funs, real)          # each file then lands atomically
    for name, text in files.items():
        atomic_write(out / name, text)
    return [out / name for name in files]


def _render_stem(stem: str, funs, real: str = "double") -> dict:
    """{file name: text} of the .c and .h of ``stem``."""
    src, header = casadi_c(stem, funs, real)
    if real == "float":
        src = _float_source(stem, src)
    if stem == "tpv_sampled":   # the flat wrapper, inside the extern "C" block of both files
        tail = '#ifdef __cplusplus\n} /* extern "C" */\n#endif\n'
        assert header.endswith(tail) and src.rstrip("\n").endswith(tail.rstrip("\n"))
        header = header[:-len(tail)] + _sampled_header_block(real) + tail
        if real == "double":
            wrapper = _sampled_c()
        else:
            sizes = dict(_WORK_SIZE.findall(src))
            wrapper = _sampled_c_float(int(sizes["iw"]), int(sizes["w"]))
        src = src[:src.rindex("#ifdef __cplusplus")] + wrapper.lstrip("\n") + tail
    elif stem in _APPENDED:
        header_block, wrapper_c = _APPENDED[stem]
        tail = '#ifdef __cplusplus\n} /* extern "C" */\n#endif\n'
        assert header.endswith(tail) and src.rstrip("\n").endswith(tail.rstrip("\n"))
        header = header[:-len(tail)] + header_block(real) + tail
        sizes = dict(_WORK_SIZE.findall(src))
        wrapper = wrapper_c(real, int(sizes.get("iw", 0)), int(sizes.get("w", 0)))
        src = src[:src.rindex("#ifdef __cplusplus")] + wrapper.lstrip("\n") + tail
    doc = {"tpv_sampled": _sampled_doc, "tpv_supervisor": _supervisor_doc}.get(stem, lambda: _DOCS[stem])()
    doc += _COMMON_DOC + " */\n"
    if real == "float":
        doc = _float_doc(doc, stem)
    return {f"{stem}.c": src, f"{stem}.h": doc + header}


def write_sampled(out_dir) -> Path:
    """Write only tpv_sampled.c/.h (the C backend of tpv_sym.Controller) into out_dir; the
    same bytes as in generated/.  Returns the path of the .c file."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    return _write_stem(out, "tpv_sampled", exported_functions()["tpv_sampled"])[0]


def write_supervisor(out_dir) -> Path:
    """Write only tpv_supervisor.c/.h into out_dir (the same bytes as in generated/); returns
    the path of the .c file (compile it with -DTPV_SUPERVISOR_ALONE unless tpv_sampled.h is
    beside it and tpv_sampled.c is linked)."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    return _write_stem(out, "tpv_supervisor", exported_functions()["tpv_supervisor"])[0]


def _preset_header(preset: str) -> list[str]:
    text = resources.files("tpv_sym.params.presets").joinpath(f"{preset}.toml").read_text()
    return [ln.replace("*/", "* /") for ln in text.splitlines() if ln.startswith("#")]


def _resolve_params(params, preset: str) -> tuple[Params | None, str]:
    """(Params, where they come from) of generate's ``params``: a Params object or a TOML/JSON
    file of overrides of the preset; (None, "") for none."""
    if params is None:
        return None, ""
    if isinstance(params, Params):
        how = "Params.for_vehicle(...)" if getattr(params, "derivation", None) else "a Params object"
        return params.validate(), how
    if isinstance(params, (str, Path)):
        base = Params.preset(preset)
        return Params.load(params, base=base).validate(), (f"{params}" if preset == "section5"
                                                            else f"{params} over the preset {preset!r}")
    raise ParameterError("params", f"must be a Params object or the path of a .toml/.json file, "
                         f"got {type(params).__name__}")


FLT_MAX, FLT_MIN = 3.4028234663852886e38, 1.1754943508222875e-38     # <float.h>


def _entries(layout, values):
    names = [f"{f}[{i}]" if n > 1 else f for f, n in layout.fields for i in range(n)]
    return zip(names, values)


def check_float_values(params: Params) -> None:
    """ParameterError naming the first controller parameter, plant parameter or initial estimate the
    float build's tpv_params.h cannot hold: not 0 and outside FLT_MIN <= |v| <= FLT_MAX (it would be
    written as inf, or flushed to a subnormal or 0, e.g. a boundary layer sigma1 = 1e-310)."""
    for name, v in [*_entries(PAR, params.controller_vector()), *_entries(PLANT_PAR, params.plant_vector()),
                    *_entries(XC, params.xc0())]:
        if v != 0 and not FLT_MIN <= abs(float(v)) <= FLT_MAX:
            raise ParameterError(name, f"{float(v):g} is not representable in the float build (0 or "
                                 f"{FLT_MIN:.4g} <= |v| <= {FLT_MAX:.4g}); write --real double only, or change it")


def resolved_params(params, preset: str = "section5") -> Params:
    """The Params generate writes into tpv_params.h (params, else the preset), validated."""
    custom, _ = _resolve_params(params, preset)
    return custom if custom is not None else Params.preset(preset)


def forget_params(*folders) -> None:
    """Remove tpv_params.h from each folder before a generation rewrites it: generate writes it
    after every source, so a generation stopped part-way (SIGKILL, a full disk) leaves no
    tpv_params.h of the previous parameters beside the new files (the double and float builds
    of one run both begin with it removed)."""
    for folder in folders:
        (Path(folder) / "tpv_params.h").unlink(missing_ok=True)


def _checked_inputs(preset: str, real: str, params) -> tuple:
    """generate's arguments checked (ParameterError before anything is computed or written): (the Params of
    ``params`` or None, where they come from)."""
    if real not in precision.REALS:
        raise ParameterError("real", f"must be one of {', '.join(precision.REALS)}, got {real!r}")
    Params.preset(preset)                        # unknown name: ParameterError before writing
    custom, source = _resolve_params(params, preset)
    if real == "float":
        check_float_values(custom if custom is not None else Params.preset(preset))
    return custom, source


def render(preset: str = "section5", real: str = "double", params=None) -> dict:
    """{file name: text} of every file generate writes (the C sources and headers, then tpv_params.h and
    the Makefile), computed without writing anything; arguments as generate's."""
    custom, source = _checked_inputs(preset, real, params)
    files = {}
    funs_of = exported_functions()
    assert tuple(funs_of) == STEMS, "STEMS lists the files exported_functions() fills"
    for stem, funs in funs_of.items():
        files.update(_render_stem(stem, funs, real))
        interrupt.check()           # a signal ends the run here, before any file is written
    header = _params_header(preset, custom, source)
    files["tpv_params.h"] = header if real == "double" else _float_params_header(header)
    files["Makefile"] = _MAKEFILE if real == "double" else _MAKEFILE_FLOAT
    return files


def write_rendered(builds) -> list[Path]:
    """Write ``builds``, [(folder, render()'s files)]: each file lands atomically, every folder's tpv_params.h
    is removed first and written after its sources (forget_params: a write stopped part-way by SIGKILL or a
    full disk leaves no tpv_params.h beside sources of another run).  Call it inside interrupt.finishing()
    (generate does), so that a first SIGINT/SIGTERM waits for the last file.  Returns the paths written."""
    written = []
    forget_params(*(folder for folder, _ in builds))
    for folder, files in builds:
        out = Path(folder)
        out.mkdir(parents=True, exist_ok=True)
        for name, text in files.items():
            atomic_write(out / name, text)
            written.append(out / name)
    return written


def generate(out_dir, preset: str = "section5", real: str = "double", params=None) -> list[Path]:
    """Write the C sources, headers, tpv_params.h and Makefile into out_dir.  ``preset``
    (default the paper's Section 5 values) sets the values of tpv_par_default and xc(0);
    ``params`` (a Params object such as a tuned set or ``Params.for_vehicle(...)``, or the path
    of a TOML/JSON file of overrides of the preset) sets them instead, validated first.
    ``real`` is "double" (default) or "float", the single-precision build for an FPU without
    double support (tpv_sym/codegen/precision.py).  Every file is computed before the first is
    written (render, write_rendered): a run stopped by a signal while it computes leaves out_dir as
    it was."""
    _checked_inputs(preset, real, params)
    check_destinations(out_dir)
    files = render(preset, real, params)
    with interrupt.finishing():         # a first signal now waits for the last file
        return write_rendered([(out_dir, files)])
