/* tpv_params.h: the controller parameter vector par[TPV_N_PAR] of tpv_controller,
 * indexed by the paper's symbols, and the Section 5 scenario (Kabiri et al. 2017).
 * um1 is not given in the paper (tpv_sym chooses 1.0: tpv_sym/params/README.md,
 * "Section 5 defaults"). nu_eps = 0 is the paper's discontinuous sign term (45),
 * > 0 a smoothing of it; yaw_tracking = 0 is the paper's extraction (64), 1 the yaw
 * extension; c1_yaw_ratio = c2_yaw_ratio = 1 are the paper's scalar gains, other values
 * the yaw-axis gain extension (see tpv_controller.h).
 * SINGLE PRECISION build: use nu_eps > 0 and positions relative to the reference (tpv_sampled.h).
 * Regenerate with: tpv-sym codegen --real float --out generated/float
 */
#ifndef TPV_PARAMS_H
#define TPV_PARAMS_H

#define TPV_PAR_G 0
#define TPV_PAR_UM 1
#define TPV_PAR_UM1 2
#define TPV_PAR_K1 3
#define TPV_PAR_K2 4
#define TPV_PAR_K3 5
#define TPV_PAR_LAMBDA1 6
#define TPV_PAR_LAMBDA2 7
#define TPV_PAR_SIGMA1 8
#define TPV_PAR_SIGMA2 9
#define TPV_PAR_LAMBDA_THETA 10
#define TPV_PAR_LAMBDA_MU1 11
#define TPV_PAR_EPSILON 12
#define TPV_PAR_C1 13
#define TPV_PAR_C2 14
#define TPV_PAR_KQ 15
#define TPV_PAR_LAMBDA_VARTHETA1 16
#define TPV_PAR_LAMBDA_VARTHETA2 17
#define TPV_PAR_THETA0 18
#define TPV_PAR_PROJ_B 19
#define TPV_PAR_PROJ_EPS 20
#define TPV_PAR_PROJ_DELTA 21
#define TPV_PAR_PROJ_N 22
#define TPV_PAR_NU_EPS 23
#define TPV_PAR_SHORTEST_ROTATION 24
#define TPV_PAR_YAW_TRACKING 25
#define TPV_PAR_C1_YAW_RATIO 26
#define TPV_PAR_C2_YAW_RATIO 27
#define TPV_PAR_KAPPA1_TARGET 28
#define TPV_PAR_KAPPA2_TARGET 29
/* kappa1_leak, variant of (17): leak of kappa1 toward kappa1(0): kappa1 >= kappa1_0 - sigma1/kappa1_leak for ever ((17) alone reaches 0 in a long flight); 0 = the paper's law */
#define TPV_PAR_KAPPA1_LEAK 30
/* kappa2_leak, variant of (31): leak of kappa2 toward kappa2(0): kappa2 >= kappa2_0 - sigma2/kappa2_leak for ever ((31) alone reaches 0 in a long flight); 0 = the paper's law */
#define TPV_PAR_KAPPA2_LEAK 31
/* mu1_leak, variant of (37): sigma-modification of (37): mu1_hat stays bounded under measurement noise; 0 = the paper's law */
#define TPV_PAR_MU1_LEAK 32
/* vartheta1_leak, variant of (46): sigma-modification of (46): vartheta1_hat stays bounded under measurement noise; 0 = the paper's law */
#define TPV_PAR_VARTHETA1_LEAK 33
/* vartheta2_leak, variant of (47): sigma-modification of (47): vartheta2_hat stays bounded under measurement noise; 0 = the paper's law */
#define TPV_PAR_VARTHETA2_LEAK 34
/* lambda_b, variant of (15): integral action: b_hat' = lambda_b proj(tanh s1, b_hat), f_d - b_hat, removes a constant disturbance beyond um1 (radius b_hat_bound); 0 = the paper's law */
#define TPV_PAR_LAMBDA_B 35
#define TPV_PAR_B_HAT_BOUND 36
#define TPV_N_PAR 37
#define TPV_NX 13
#define TPV_NXC 12
#define TPV_NREF 15
#define TPV_NPLANT_PAR 5

/* Section 5 values of par (nu_eps as in tpv_sym.Params; set it to 0 for the exact law). */
static const float tpv_par_default[TPV_N_PAR] = {
  9.8f, /* g */
  9.5f, /* Um */
  1.0f, /* um1 */
  4.0f, /* k1 */
  1.0f, /* k2 */
  8.0f, /* k3 */
  0.1f, /* lambda1 */
  0.01f, /* lambda2 */
  0.01f, /* sigma1 */
  0.01f, /* sigma2 */
  2.0f, /* lambda_theta */
  1.0f, /* lambda_mu1 */
  5.0f, /* epsilon */
  1.0f, /* c1 */
  1.0f, /* c2 */
  5.0f, /* kq */
  0.01f, /* lambda_vartheta1 */
  0.1f, /* lambda_vartheta2 */
  10.0f, /* theta0 */
  4.0f, /* proj_B */
  0.1f, /* proj_eps */
  1.0f, /* proj_delta */
  1.0f, /* proj_n */
  0.001f, /* nu_eps */
  0.0f, /* shortest_rotation */
  0.0f, /* yaw_tracking */
  1.0f, /* c1_yaw_ratio */
  1.0f, /* c2_yaw_ratio */
  1.0f, /* kappa1_target */
  2.0f, /* kappa2_target */
  0.0f, /* kappa1_leak */
  0.0f, /* kappa2_leak */
  0.0f, /* mu1_leak */
  0.0f, /* vartheta1_leak */
  0.0f, /* vartheta2_leak */
  0.0f, /* lambda_b */
  1.0f, /* b_hat_bound */
};

/* Section 5 plant: m, J (diagonal), g. */
static const float tpv_plant_par_default[TPV_NPLANT_PAR] = {
  0.1f, /* m */
  0.25f, /* J */
  0.15f, /* J */
  0.3f, /* J */
  9.8f, /* g */
};

/* Section 5 initial estimates xc(0). */
static const float tpv_xc0_default[TPV_NXC] = {
  0.0f, /* u */
  0.0f, /* u */
  0.0f, /* u */
  1.0f, /* kappa1 */
  2.0f, /* kappa2 */
  5.0f, /* mu1_hat */
  -1.0f, /* theta_bar_hat */
  0.1f, /* vartheta1_hat */
  0.1f, /* vartheta2_hat */
  0.0f, /* b_hat */
  0.0f, /* b_hat */
  0.0f, /* b_hat */
};

/* x(0) of tpv_sym's default Section 5 run (tpv_sym.initial_state(9)). */
static const float tpv_x0_default[TPV_NX] = {
  7.404984079401693f,
  -4.263655818248893f,
  2.062963001031237f,
  1.1101363316807151f,
  0.8642985184142611f,
  1.6615204819620302f,
  -0.18361666172426733f,
  0.3254093919270791f,
  0.15423676146498547f,
  0.9146609593700159f,
  0.1f,
  0.2f,
  0.03f,
};

#endif /* TPV_PARAMS_H */
