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
 * Regenerate with: tpv-sym codegen --out generated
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
#define casadi_real double
#endif

#ifndef casadi_int
#define casadi_int long long int
#endif

int tpv_controller(const casadi_real** arg, casadi_real** res, casadi_int* iw, casadi_real* w, int mem);
int tpv_controller_checkout(void);
void tpv_controller_release(int mem);
void tpv_controller_incref(void);
void tpv_controller_decref(void);
casadi_int tpv_controller_n_in(void);
casadi_int tpv_controller_n_out(void);
casadi_real tpv_controller_default_in(casadi_int i);
const char* tpv_controller_name_in(casadi_int i);
const char* tpv_controller_name_out(casadi_int i);
const casadi_int* tpv_controller_sparsity_in(casadi_int i);
const casadi_int* tpv_controller_sparsity_out(casadi_int i);
int tpv_controller_work(casadi_int *sz_arg, casadi_int* sz_res, casadi_int *sz_iw, casadi_int *sz_w);
int tpv_controller_work_bytes(casadi_int *sz_arg, casadi_int* sz_res, casadi_int *sz_iw, casadi_int *sz_w);
#define tpv_controller_SZ_ARG 4
#define tpv_controller_SZ_RES 3
#define tpv_controller_SZ_IW 0
#define tpv_controller_SZ_W 0
int tpv_controller_signals(const casadi_real** arg, casadi_real** res, casadi_int* iw, casadi_real* w, int mem);
int tpv_controller_signals_checkout(void);
void tpv_controller_signals_release(int mem);
void tpv_controller_signals_incref(void);
void tpv_controller_signals_decref(void);
casadi_int tpv_controller_signals_n_in(void);
casadi_int tpv_controller_signals_n_out(void);
casadi_real tpv_controller_signals_default_in(casadi_int i);
const char* tpv_controller_signals_name_in(casadi_int i);
const char* tpv_controller_signals_name_out(casadi_int i);
const casadi_int* tpv_controller_signals_sparsity_in(casadi_int i);
const casadi_int* tpv_controller_signals_sparsity_out(casadi_int i);
int tpv_controller_signals_work(casadi_int *sz_arg, casadi_int* sz_res, casadi_int *sz_iw, casadi_int *sz_w);
int tpv_controller_signals_work_bytes(casadi_int *sz_arg, casadi_int* sz_res, casadi_int *sz_iw, casadi_int *sz_w);
#define tpv_controller_signals_SZ_ARG 4
#define tpv_controller_signals_SZ_RES 3
#define tpv_controller_signals_SZ_IW 0
#define tpv_controller_signals_SZ_W 0
void tpv_controller_casadi_version(int* major, int* minor, int* patch);
int tpv_controller_casadi_int_size(void);
int tpv_controller_casadi_real_size(void);
#ifdef __cplusplus
} /* extern "C" */
#endif
