/* tpv_sampled: the controller of Kabiri et al. (2017) at a fixed sample rate, with a
 * zero-order hold, as flight code (or a sampled-data simulation) runs it; tpv_sym/model/sampled.py.
 *
 * SINGLE PRECISION build (tpv-sym codegen --real float): casadi_real is float, every
 * literal and math function is float, nothing is promoted to double.
 *
 *   int tpv_sampled_step(const float x[13], float xc[12], const float ref[15],
 *                        const float par[TPV_N_PAR], float Ts,
 *                        float *thrust, float torque[3], float telemetry[TPV_NTELEMETRY]);
 *
 * One call per sample t_k: evaluates the law (9)-(47), (63)-(66) at (x, xc, ref),
 * writes the command (*thrust in N along -body z, torque[3] in N m, body), which the
 * caller holds over [t_k, t_k + Ts) (zero-order hold), and advances the controller's
 * integrators in place by one forward-Euler step, xc <- xc + Ts xc_dot (as
 * examples/embed_c/sil.c).  telemetry may be NULL; otherwise it receives
 * F[3], f_d[3], Q_d[4], omega_d[3], s1[3], s2[3], w[3], p_tilde[3], Q_tilde[4], Omega[3], theta_hat, thrust_law, torque_law[3], at (x, xc) before the update (offsets TPV_TEL_<NAME> below).
 * Returns the health code (the first that applies):
 *   0 TPV_HEALTH_OK
 *   1 TPV_HEALTH_KAPPA1_ZERO
 *   2 TPV_HEALTH_KAPPA2_ZERO
 *   3 TPV_HEALTH_THETA_HAT_ZERO
 *   4 TPV_HEALTH_F_SATURATION
 *   5 TPV_HEALTH_NON_FINITE
 *   kappa1/kappa2 <= 0 or theta0 + theta_bar_hat <= 0 before or after the step ((16), (30), (63)
 *   singular); F_SATURATION: some |F_i| >= Um (1 - 1e-06) with F_i w_i > 0, F at its box (9)
 *   with w pushing outward, so u of (10) escapes; NON_FINITE: NaN/inf in x, xc, ref, Ts or in the
 *   law's outputs.  When the code is not 0 the command is the hold command
 *   thrust = g/theta0 (hover thrust of the nominal mass), torque = -c2 omega (0 if omega is not
 *   finite), and xc is left unchanged: the caller never receives NaN and should switch to its
 *   failsafe.  The law's own thrust and torque stay in telemetry (THRUST_LAW, TORQUE_LAW).
 *
 *   par is checked first (tpv_par_check below): outside its domain the step returns
 *   TPV_HEALTH_BAD_PAR (7) without evaluating the law, thrust = 0, torque = 0,
 *   telemetry (if given) 0, xc unchanged: no gain of par, not even the hold's, can be trusted.
 *
 *   int tpv_par_check(const float par[TPV_N_PAR], int *first);
 *   TPV_HEALTH_OK (0) if par is in the domain tpv_sym.Params.validate admits, else
 *   TPV_HEALTH_BAD_PAR (7), with *first (first may be NULL) the index TPV_PAR_<NAME> of the
 *   first entry outside it (-1 when none): each entry in order finite and within its rule
 *   (tpv_sym/params/fields.py: > 0, >= 0, a switch 0 or 1, proj_n a whole number), then
 *   Um < g (Theorem 1; Um) and theta0 > proj_B + proj_eps (Remark 1; theta0).  Call it at
 *   initialisation and after every parameter change (and do not arm on a non-zero code):
 *   the step's own check then never fires.
 *
 *   int tpv_sampled(const float** arg, float** res, long long* iw, float* w, int mem):
 *   the same step in CasADi's calling convention, without the check of par, arg = (x, xc, ref, par, Ts),
 *   res = (thrust, torque[3], xc_next[12], health, telemetry[TPV_NTELEMETRY]).
 *
 * Domain in which every output is finite, single precision (tested at its edges in
 * tests/test_float_c.py): a unit quaternion; kappa1 sigma1 >= 1e-18 and
 * kappa2 sigma2 >= 1e-18 (below ~1e-23 (kappa sigma)^2 underflows to 0 and
 * Phi1 (16), Phi2 (30) are 0/0 at s = 0); theta0 + theta_bar_hat > 0; the
 * parameter conditions of tpv_sym.Params.validate (Um < g, positive gains,
 * nu_eps >= 0); and |u_i| <= 20 Um with every other entry of x, xc and ref at
 * most 1e10 in magnitude (squared norms overflow float's 3.4e38 once an error
 * reaches ~1e19; |u_i| = 40 Um already overflows cosh(u/Um)^2 w of (10) at
 * entries of 1e3).  Outside it outputs may be inf or NaN (tpv_sampled_step then
 * returns TPV_HEALTH_NON_FINITE with the hold command).
 *
 * Precision: pass positions and velocities relative to the reference, x.p - p_d
 * and x.v - v_d with ref's p_d = v_d = 0.  The law depends on them only through
 * p_tilde and v_tilde (9) (the double build gives bit-identical outputs either
 * way), but a float position of metres carries ~1e-6 m of rounding, and near
 * convergence the torque's sensitivity to p_tilde through omega_d (66) and the
 * boundary layers of Phi1 (16) is ~1e5 N m per m: absolute positions along
 * Section 5 give torques up to 0.4 N m from the double build's, relative ones
 * 1.6e-3 N m (tpv_sym/codegen/README.md).
 *
 * nu_eps: the sign term (45) with nu_eps = 0 (the paper's law) is discontinuous at
 * Omega = 0, where a rounding-level change of Omega flips nu by 2 vartheta2_hat;
 * tpv_par_default keeps tpv_sym.Params' nu_eps = 1e-3 (torque error against double
 * along Section 5, relative inputs: 1.6e-3 N m, 4.1e-3 N m with nu_eps = 0;
 * tpv_sym/codegen/README.md).  Use nu_eps > 0 with this build.
 *
 * Needs no other generated file.  No heap allocation, no I/O, no global mutable state.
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

int tpv_sampled(const casadi_real** arg, casadi_real** res, casadi_int* iw, casadi_real* w, int mem);
int tpv_sampled_checkout(void);
void tpv_sampled_release(int mem);
void tpv_sampled_incref(void);
void tpv_sampled_decref(void);
casadi_int tpv_sampled_n_in(void);
casadi_int tpv_sampled_n_out(void);
casadi_real tpv_sampled_default_in(casadi_int i);
const char* tpv_sampled_name_in(casadi_int i);
const char* tpv_sampled_name_out(casadi_int i);
const casadi_int* tpv_sampled_sparsity_in(casadi_int i);
const casadi_int* tpv_sampled_sparsity_out(casadi_int i);
int tpv_sampled_work(casadi_int *sz_arg, casadi_int* sz_res, casadi_int *sz_iw, casadi_int *sz_w);
int tpv_sampled_work_bytes(casadi_int *sz_arg, casadi_int* sz_res, casadi_int *sz_iw, casadi_int *sz_w);
#define tpv_sampled_SZ_ARG 5
#define tpv_sampled_SZ_RES 5
#define tpv_sampled_SZ_IW 0
#define tpv_sampled_SZ_W 0
void tpv_sampled_casadi_version(int* major, int* minor, int* patch);
int tpv_sampled_casadi_int_size(void);
int tpv_sampled_casadi_real_size(void);
/* tpv_sampled_step (see the top of this file) */
#define TPV_NTELEMETRY 37
#define TPV_HEALTH_OK 0
#define TPV_HEALTH_KAPPA1_ZERO 1
#define TPV_HEALTH_KAPPA2_ZERO 2
#define TPV_HEALTH_THETA_HAT_ZERO 3
#define TPV_HEALTH_F_SATURATION 4
#define TPV_HEALTH_NON_FINITE 5
#define TPV_HEALTH_BAD_PAR 7
#define TPV_TEL_F 0
#define TPV_TEL_F_D 3
#define TPV_TEL_Q_D 6
#define TPV_TEL_OMEGA_D 10
#define TPV_TEL_S1 13
#define TPV_TEL_S2 16
#define TPV_TEL_W 19
#define TPV_TEL_P_TILDE 22
#define TPV_TEL_Q_TILDE 25
#define TPV_TEL_OMEGA 29
#define TPV_TEL_THETA_HAT 32
#define TPV_TEL_THRUST_LAW 33
#define TPV_TEL_TORQUE_LAW 34
int tpv_par_check(const casadi_real *par, int *first);
int tpv_sampled_step(const casadi_real *x, casadi_real *xc, const casadi_real *ref,
                     const casadi_real *par, casadi_real Ts,
                     casadi_real *thrust, casadi_real *torque, casadi_real *telemetry);
#ifdef __cplusplus
} /* extern "C" */
#endif
