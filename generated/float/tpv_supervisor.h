/* tpv_supervisor: the recovery supervisor around tpv_sampled_step (tpv_sym/model/supervisor.py).
 * NOT part of the paper's law, which ends at thrust (63) and torque (44) inside the domain
 * of Theorem 1: it decides what is flown when a step leaves that domain and brings the law
 * back at the first step at which the cause has passed (no latching).  The same Function is
 * what tpv_sym.Controller(recovery=True) evaluates, with every backend.
 *
 * SINGLE PRECISION build (tpv-sym codegen --real float): casadi_real is float, every
 * literal and math function is float, nothing is promoted to double.
 *
 *   int tpv_supervised_step(const float x[13], float xc[12], const float ref[15],
 *                           const float par[TPV_N_PAR], const float xc0[12], float Ts,
 *                           float *thrust, float torque[3], float telemetry[TPV_NTELEMETRY],
 *                           int *mode);
 *   One supervised sample: tpv_sampled_step (tpv_sampled.h: same x, xc, ref, par, Ts, units and
 *   frames), then tpv_supervisor_step; returns tpv_sampled_step's health code, or
 *   TPV_HEALTH_BAD_QUATERNION (6) when the quaternion of x is not unit
 *   (| |q| - 1 | > TPV_SUPERVISOR_QUAT_TOL = 0.001, zero and inf included), writes the
 *   command to fly (*thrust in N along -body z, torque[3] in N m, body) and the mode (mode and
 *   telemetry may be NULL), advances xc in place.  xc0: the initial estimates (tpv_xc0_default,
 *   or those xc was reset to): the values a re-initialised estimate takes.  Needs tpv_sampled.c
 *   (and includes tpv_sampled.h); defined unless TPV_SUPERVISOR_ALONE is.
 *
 *   int tpv_supervisor_step(const float x[13], const float xc_before[12], float xc[12],
 *                           int health, const float telemetry[TPV_NTELEMETRY],
 *                           const float par[TPV_N_PAR], const float xc0[12], float Ts,
 *                           float *thrust, float torque[3]);
 *   The supervisor alone, after a tpv_sampled_step of your own: x, xc_before (xc before that
 *   step), its health code and telemetry; xc (after the step) is advanced in place; writes the
 *   command; returns the mode.  Self-contained.
 *
 * Modes (returned; the mode of a step depends on that step alone):
 *   0 TPV_MODE_LAW
 *   1 TPV_MODE_SATURATED
 *   2 TPV_MODE_HOLD
 *   LAW: health 0 and F inside the anti-windup limit: the law's command and xc update, with
 *     u_i clamped to [-u_lim, u_lim], u_lim = Um atanh(1 - 0.001) = 3.800201 Um.
 *   SATURATED: some |F_i| >= (1 - 0.001) Um (1 - 1e-06) with F_i w_i > 0 (F (9) at
 *     the limit, to rounding, w (29) pushing outward), or health F_SATURATION: the law's own
 *     command (TPV_TEL_THRUST_LAW, TPV_TEL_TORQUE_LAW: bounded, F is) is flown; u (10)-(11) is clamped to [-u_lim, u_lim]
 *     (after one Euler step of u' = cosh^2(u/Um) w from the clamp on an F_SATURATION step, whose
 *     xc tpv_sampled_step froze), so |F_i| <= (1 - 0.001) Um and F leaves the edge as soon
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
 *     +-1e+06 m/s, 0 if not finite), vertical part in [-Um, Um], horizontal part at most
 *     0.2 (g - a_3), so the thrust direction g zhat - a is within atan(0.2) of
 *     vertical; thrust = its part along body z over theta_hat (theta0 + theta_bar_hat, or theta0
 *     if that is below 0.01 theta0 or not finite), finite and >= 0;
 *     torque = kp (zhat x d) - c2 omega, kp = (kq + c1 c2)/2, d the wanted thrust axis in the
 *     body frame (the linearised (44)), omega clamped to +-1000 rad/s.  Non-finite v counts
 *     as 0; a non-finite quaternion gives thrust g/theta_hat, torque -c2 omega (0 for a non-finite
 *     omega).
 *   BAD_PAR: health TPV_HEALTH_BAD_PAR (7; tpv_sampled_step's check of par,
 *     tpv_par_check in tpv_sampled.h): mode HOLD with thrust 0, torque 0 and xc unchanged, no
 *     supervisor (no gain of par can be trusted for a hold).  tpv_supervisor_step checks par
 *     itself (tpv_par_check; its own copy with TPV_SUPERVISOR_ALONE): a par outside the domain, or
 *     health TPV_HEALTH_BAD_PAR, returns mode HOLD with thrust 0, torque 0 and xc = xc_before.
 *   The command is finite for every x, xc_before, xc, health and telemetry (NaN and inf
 *   included) when par satisfies tpv_sym.Params.validate and xc0 is finite, the hold's torque
 *   at most kp + c2 1000 per axis (tests/test_supervisor_c.py; the bounds are checked by `tpv-sym verify`, entries
 *   "supervisor ...").  xc after a SATURATED step keeps any non-finite entry of xc (an
 *   F_SATURATION step reports that code first); the next step's HOLD re-initialises it.
 *
 *   int tpv_supervisor(const float** arg, float** res, long long* iw, float* w, int mem):
 *   the supervisor in CasADi's calling convention, arg = (x, xc_before, xc, health, telemetry,
 *   par, xc0, Ts), res = (thrust, torque[3], xc_next[12], mode, health_out: the supervised health).
 *
 * No heap allocation, no I/O, no global mutable state.
 *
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
 * Regenerate with: tpv-sym codegen --real float --out generated/float
 */
/* This file was automatically generated by CasADi 3.8.2.
 *  It consists of: 
 *   1) content generated by CasADi runtime: not copyrighted
 *   2) template code copied from CasADi source: permissively licensed (MIT-0)
 *   3) user code: owned by the user
 *
 */
#ifdef __cplusplus
extern "C" {
#endif

#ifndef casadi_real
#define casadi_real float
#endif

#ifndef casadi_int
#define casadi_int long long int
#endif

int tpv_supervisor(const casadi_real** arg, casadi_real** res, casadi_int* iw, casadi_real* w, int mem);
int tpv_supervisor_checkout(void);
void tpv_supervisor_release(int mem);
void tpv_supervisor_incref(void);
void tpv_supervisor_decref(void);
casadi_int tpv_supervisor_n_in(void);
casadi_int tpv_supervisor_n_out(void);
casadi_real tpv_supervisor_default_in(casadi_int i);
const char* tpv_supervisor_name_in(casadi_int i);
const char* tpv_supervisor_name_out(casadi_int i);
const casadi_int* tpv_supervisor_sparsity_in(casadi_int i);
const casadi_int* tpv_supervisor_sparsity_out(casadi_int i);
int tpv_supervisor_work(casadi_int *sz_arg, casadi_int* sz_res, casadi_int *sz_iw, casadi_int *sz_w);
int tpv_supervisor_work_bytes(casadi_int *sz_arg, casadi_int* sz_res, casadi_int *sz_iw, casadi_int *sz_w);
#define tpv_supervisor_SZ_ARG 8
#define tpv_supervisor_SZ_RES 5
#define tpv_supervisor_SZ_IW 0
#define tpv_supervisor_SZ_W 0
void tpv_supervisor_casadi_version(int* major, int* minor, int* patch);
int tpv_supervisor_casadi_int_size(void);
int tpv_supervisor_casadi_real_size(void);
/* tpv_supervisor_step, tpv_supervised_step (see the top of this file) */
#define TPV_MODE_LAW 0
#define TPV_MODE_SATURATED 1
#define TPV_MODE_HOLD 2
#define TPV_SAT_MARGIN 0.001
#define TPV_HOLD_TILT 0.2
#define TPV_HEALTH_BAD_QUATERNION 6
#define TPV_SUPERVISOR_QUAT_TOL 0.001
int tpv_supervisor_step(const casadi_real *x, const casadi_real *xc_before, casadi_real *xc, int health,
                        const casadi_real *telemetry, const casadi_real *par, const casadi_real *xc0, casadi_real Ts,
                        casadi_real *thrust, casadi_real *torque);
#ifndef TPV_SUPERVISOR_ALONE
#include "tpv_sampled.h"  /* TPV_HEALTH_*, TPV_TEL_*, tpv_sampled_step */
int tpv_supervised_step(const casadi_real *x, casadi_real *xc, const casadi_real *ref, const casadi_real *par, const casadi_real *xc0,
                        casadi_real Ts, casadi_real *thrust, casadi_real *torque, casadi_real *telemetry, int *mode);
#endif
#ifdef __cplusplus
} /* extern "C" */
#endif
