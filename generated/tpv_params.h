/* tpv_params.h: the controller parameter vector par[TPV_N_PAR] of tpv_controller,
 * indexed by the paper's symbols, each index with its field's declaration (unit,
 * equation, meaning, rule: tpv_sym/params/fields.py), and the Section 5 scenario
 * (Kabiri et al. 2017). um1 is not given in the paper (tpv_sym chooses 1.0:
 * tpv_sym/params/README.md, "Section 5 defaults"); the extensions and variants are
 * described in tpv_controller.h.
 * Regenerate with: tpv-sym codegen --out generated
 */
#ifndef TPV_PARAMS_H
#define TPV_PARAMS_H

/* g [m/s^2], (1a): gravity; must be > 0 */
#define TPV_PAR_G 0
/* Um [m/s^2], (9): saturation of F ("uM" in Sec. 5); Theorem 1 needs Um < g; must be > 0 */
#define TPV_PAR_UM 1
/* um1 [m/s^2], (16): gain of Phi1; not in the paper (Assumption 2: sup||b|| < um1); must be > 0 */
#define TPV_PAR_UM1 2
/* k1 [1/s], (12), (15): gain of v_tilde in f_d; must be > 0 */
#define TPV_PAR_K1 3
/* k2 [m/s^2], (15): gain of the saturated s1 term of f_d; must be > 0 */
#define TPV_PAR_K2 4
/* k3 [1/s], (29): gain of s2 in w = F'; must be > 0 */
#define TPV_PAR_K3 5
/* lambda1, (17): decay rate of kappa1; must be > 0 */
#define TPV_PAR_LAMBDA1 6
/* lambda2, (31): decay rate of kappa2; must be > 0 */
#define TPV_PAR_LAMBDA2 7
/* sigma1, (16): boundary layer of Phi1; must be > 0 */
#define TPV_PAR_SIGMA1 8
/* sigma2, (30): boundary layer of Phi2; must be > 0 */
#define TPV_PAR_SIGMA2 9
/* lambda_theta, (38): adaptation gain of theta_bar_hat; must be > 0 */
#define TPV_PAR_LAMBDA_THETA 10
/* lambda_mu1, (37): adaptation gain of mu1_hat; must be > 0 */
#define TPV_PAR_LAMBDA_MU1 11
/* epsilon [m/s^3], (30): um2 = mu1_hat + epsilon; must be > 0 */
#define TPV_PAR_EPSILON 12
/* c1 [1/s], (43): gain of q_tilde in Omega; must be > 0 */
#define TPV_PAR_C1 13
/* c2, (44): gain of Omega in Gamma; must be > 0 */
#define TPV_PAR_C2 14
/* kq, (44): gain of q_tilde in Gamma; must be > 0 */
#define TPV_PAR_KQ 15
/* lambda_vartheta1, (46): adaptation gain of vartheta1_hat; must be > 0 */
#define TPV_PAR_LAMBDA_VARTHETA1 16
/* lambda_vartheta2, (47): adaptation gain of vartheta2_hat; must be > 0 */
#define TPV_PAR_LAMBDA_VARTHETA2 17
/* theta0 [1/kg], (6)-(8), (38): centre of the projection of theta_hat = 1/m; must be > 0 */
#define TPV_PAR_THETA0 18
/* proj_B [1/kg], (6)-(8): radius of the projection ball (Lemma 1); must be > 0 */
#define TPV_PAR_PROJ_B 19
/* proj_eps [1/kg], (6)-(8): transition band of the projection; must be > 0 */
#define TPV_PAR_PROJ_EPS 20
/* proj_delta, (8): delta-bar of the projection; must be > 0 */
#define TPV_PAR_PROJ_DELTA 21
/* proj_n, (8): smoothness order of the projection; must be a non-negative integer (Lemma 1, p4) */
#define TPV_PAR_PROJ_N 22
/* nu_eps [rad/s], (45): smoothing of the sign term nu; must be >= 0 (0 is the paper's law) */
#define TPV_PAR_NU_EPS 23
/* shortest_rotation, (44), attitude.py: tpv_sym's variant: turn by the shorter rotation; must be 0 (the paper's law) or 1 (variant) */
#define TPV_PAR_SHORTEST_ROTATION 24
/* yaw_tracking, (64), extraction.py: tpv_sym's extension: Q_d turned by the reference's psi_d; must be 0 (the paper's extraction) or 1 (yaw extension) */
#define TPV_PAR_YAW_TRACKING 25
/* c1_yaw_ratio, (43), attitude.py: body z entry of C1 = c1 diag(1, 1, ratio); 1 is the paper; must be > 0 (1 is the paper's scalar gain; the yaw-axis gain must stay positive for (52)) */
#define TPV_PAR_C1_YAW_RATIO 26
/* c2_yaw_ratio, (44), attitude.py: body z entry of C2 = c2 diag(1, 1, ratio); 1 is the paper; must be > 0 (1 is the paper's scalar gain; the yaw-axis gain must stay positive for (52)) */
#define TPV_PAR_C2_YAW_RATIO 27
/* kappa1_target: the target of the kappa1 leak (par kappa1_target, variant kappa1_leak): kappa1(0). */
#define TPV_PAR_KAPPA1_TARGET 28
/* kappa2_target: the target of the kappa2 leak (par kappa2_target, variant kappa2_leak): kappa2(0). */
#define TPV_PAR_KAPPA2_TARGET 29
/* kappa1_leak, (17), params/variants.py: tpv_sym's variant: leak of kappa1 toward kappa1(0): kappa1 >= kappa1_0 - sigma1/kappa1_leak for ever ((17) alone reaches 0 in a long flight); must be >= 0 (0 is the paper's law, > 0 the variant) */
#define TPV_PAR_KAPPA1_LEAK 30
/* kappa2_leak, (31), params/variants.py: tpv_sym's variant: leak of kappa2 toward kappa2(0): kappa2 >= kappa2_0 - sigma2/kappa2_leak for ever ((31) alone reaches 0 in a long flight); must be >= 0 (0 is the paper's law, > 0 the variant) */
#define TPV_PAR_KAPPA2_LEAK 31
/* mu1_leak [1/s per (m/s^3)], (37), params/variants.py: tpv_sym's variant: sigma-modification of (37): mu1_hat stays bounded under measurement noise; must be >= 0 (0 is the paper's law, > 0 the variant) */
#define TPV_PAR_MU1_LEAK 32
/* vartheta1_leak [rad/s per N m], (46), params/variants.py: tpv_sym's variant: sigma-modification of (46): vartheta1_hat stays bounded under measurement noise; must be >= 0 (0 is the paper's law, > 0 the variant) */
#define TPV_PAR_VARTHETA1_LEAK 33
/* vartheta2_leak [rad^2/s^2 per N m s], (47), params/variants.py: tpv_sym's variant: sigma-modification of (47): vartheta2_hat stays bounded under measurement noise; must be >= 0 (0 is the paper's law, > 0 the variant) */
#define TPV_PAR_VARTHETA2_LEAK 34
/* lambda_b [1/s], (15), params/variants.py: tpv_sym's variant: horizontal integral action: b_hat' = lambda_b proj(H tanh s1, b_hat), H = diag(1, 1, 0), f_d - b_hat, removes a constant horizontal disturbance beyond um1 (radius b_hat_bound; the vertical is the mass estimate's (38)); frozen while F saturates; must be >= 0 (0 is the paper's law, > 0 the variant) */
#define TPV_PAR_LAMBDA_B 35
/* b_hat_bound [m/s^2], (6)-(8), (15): radius of the projection of b_hat (variant lambda_b); must be > 0 */
#define TPV_PAR_B_HAT_BOUND 36
/* b_hat_gate [m/s], (13), (15), params/variants.py: tpv_sym's variant: gate r of the integral action (variant lambda_b): b_hat' times r/sqrt(r^2 + 2 V1T), V1T = sum log cosh s1_i (13): the full rate while ||s1|| is inside Phi1's layer, less during a start's transient, which would wind b_hat up; must be >= 0 (0 is the paper's law, > 0 the variant) */
#define TPV_PAR_B_HAT_GATE 37
/* theta_gate, (38), (13), params/variants.py: tpv_sym's variant: 1, theta_bar_hat' (38) times the integral action's gate r/sqrt(r^2 + 2 V1T), r = b_hat_gate, so that the gate's Lyapunov function Gamma(V1T) + ... cancels the mass estimate's cross term too (translational.py); slows the mass estimate while V1T is large; must be 0 (the paper's law) or 1 (variant) */
#define TPV_PAR_THETA_GATE 38
/* mu1_hat_bound [m/s^3], (37), (6)-(8), params/variants.py: tpv_sym's variant: projection (6)-(8) of mu1_hat onto [0, mu1_hat_bound] (smooth, Lemma 1); must be >= 0 (0 is the paper's law, > 0 the variant) */
#define TPV_PAR_MU1_HAT_BOUND 39
/* vartheta1_hat_bound [N m], (46), (6)-(8), params/variants.py: tpv_sym's variant: projection (6)-(8) of vartheta1_hat onto [0, vartheta1_hat_bound] (smooth, Lemma 1); must be >= 0 (0 is the paper's law, > 0 the variant) */
#define TPV_PAR_VARTHETA1_HAT_BOUND 40
/* vartheta2_hat_bound [N m s], (47), (6)-(8), params/variants.py: tpv_sym's variant: projection (6)-(8) of vartheta2_hat onto [0, vartheta2_hat_bound] (smooth, Lemma 1); must be >= 0 (0 is the paper's law, > 0 the variant) */
#define TPV_PAR_VARTHETA2_HAT_BOUND 41
/* s2_dead_zone [m/s^2], (37), params/variants.py: tpv_sym's variant: smooth dead-zone of (37): no adaptation of mu1_hat while ||s2|| <= s2_dead_zone (the noise level); must be >= 0 (0 is the paper's law, > 0 the variant) */
#define TPV_PAR_S2_DEAD_ZONE 42
/* Omega_dead_zone [rad/s], (46)-(47), params/variants.py: tpv_sym's variant: smooth dead-zone of (46)-(47): no adaptation of vartheta1_hat, vartheta2_hat while ||Omega|| <= Omega_dead_zone; must be >= 0 (0 is the paper's law, > 0 the variant) */
#define TPV_PAR_OMEGA_DEAD_ZONE 43
/* theta_clip, (38), (6)-(8), params/variants.py: tpv_sym's variant: 1, the sampled step of theta_bar_hat clipped to [-(B + eps), B + eps], where Lemma 1 p1 keeps it in continuous time (model/sampled.py); must be 0 (the paper's law) or 1 (variant) */
#define TPV_PAR_THETA_CLIP 44
/* drag_ned_xy [1/s], (1a), (15), (29), translational.py: tpv_sym's drag extension: the known linear drag of the horizontal velocity in the paper's inertial frame (NED), b = -D_ned v_ned + b_v, D_ned = diag(drag_ned_xy, drag_ned_xy, drag_ned_z), compensated for the reference: f_d (15) + D_ned v_d, w (29) + D_ned v_d'; um1 bounds b_v and the tracking error's drag D_ned v_tilde; must be >= 0 (0 is the paper's law, > 0 the drag extension) */
#define TPV_PAR_DRAG_NED_XY 45
/* drag_ned_z [1/s], (1a), (15), (29), translational.py: tpv_sym's drag extension: the known linear drag of the vertical velocity (NED z), the last entry of D_ned (drag_ned_xy); must be >= 0 (0 is the paper's law, > 0 the drag extension) */
#define TPV_PAR_DRAG_NED_Z 46
/* b_hat_gate_floor, (13), (15), (38), translational.py: tpv_sym's variant: the floor rho_min of the integral action's gate, b_hat' (and with theta_gate (38)) times rho_min + (1 - rho_min) r/sqrt(r^2 + 2 V1T) = Gamma_f'(V1T), Gamma_f = rho_min V1T + (1 - rho_min) Gamma (still radially unbounded): the estimates learn at least rho_min of their rate while V1T is large; must be in [0, 1] (0 is the gate without a floor, 1 no gate) */
#define TPV_PAR_B_HAT_GATE_FLOOR 47
#define TPV_N_PAR 48
#define TPV_NX 13
#define TPV_NXC 12
#define TPV_NREF 15
#define TPV_NPLANT_PAR 5

/* Offsets of the fields of x, xc and ref (tpv_sym/layout.py; a vector field's entries follow
 * its offset: q = (qx, qy, qz, qw) at TPV_X_Q .. TPV_X_Q + 3). */
#define TPV_X_P 0
#define TPV_X_V 3
#define TPV_X_Q 6
#define TPV_X_OMEGA 10
#define TPV_XC_U 0
#define TPV_XC_KAPPA1 3
#define TPV_XC_KAPPA2 4
#define TPV_XC_MU1_HAT 5
#define TPV_XC_THETA_BAR_HAT 6
#define TPV_XC_VARTHETA1_HAT 7
#define TPV_XC_VARTHETA2_HAT 8
#define TPV_XC_B_HAT 9
#define TPV_REF_P_D 0
#define TPV_REF_V_D 3
#define TPV_REF_A_D 6
#define TPV_REF_J_D 9
#define TPV_REF_PSI_D 12
#define TPV_REF_PSI_D_DOT 13
#define TPV_REF_PSI_D_DDOT 14

/* Section 5 values of par (nu_eps as in tpv_sym.Params; set it to 0 for the exact law). */
static const double tpv_par_default[TPV_N_PAR] = {
  9.8, /* g */
  9.5, /* Um */
  1.0, /* um1 */
  4.0, /* k1 */
  1.0, /* k2 */
  8.0, /* k3 */
  0.1, /* lambda1 */
  0.01, /* lambda2 */
  0.01, /* sigma1 */
  0.01, /* sigma2 */
  2.0, /* lambda_theta */
  1.0, /* lambda_mu1 */
  5.0, /* epsilon */
  1.0, /* c1 */
  1.0, /* c2 */
  5.0, /* kq */
  0.01, /* lambda_vartheta1 */
  0.1, /* lambda_vartheta2 */
  10.0, /* theta0 */
  4.0, /* proj_B */
  0.1, /* proj_eps */
  1.0, /* proj_delta */
  1.0, /* proj_n */
  0.001, /* nu_eps */
  0.0, /* shortest_rotation */
  0.0, /* yaw_tracking */
  1.0, /* c1_yaw_ratio */
  1.0, /* c2_yaw_ratio */
  1.0, /* kappa1_target */
  2.0, /* kappa2_target */
  0.0, /* kappa1_leak */
  0.0, /* kappa2_leak */
  0.0, /* mu1_leak */
  0.0, /* vartheta1_leak */
  0.0, /* vartheta2_leak */
  0.0, /* lambda_b */
  1.0, /* b_hat_bound */
  0.0, /* b_hat_gate */
  0.0, /* theta_gate */
  0.0, /* mu1_hat_bound */
  0.0, /* vartheta1_hat_bound */
  0.0, /* vartheta2_hat_bound */
  0.0, /* s2_dead_zone */
  0.0, /* Omega_dead_zone */
  0.0, /* theta_clip */
  0.0, /* drag_ned_xy */
  0.0, /* drag_ned_z */
  0.0, /* b_hat_gate_floor */
};

/* Section 5 plant: m, J (diagonal), g. */
static const double tpv_plant_par_default[TPV_NPLANT_PAR] = {
  0.1, /* m */
  0.25, /* J */
  0.15, /* J */
  0.3, /* J */
  9.8, /* g */
};

/* Section 5 initial estimates xc(0). */
static const double tpv_xc0_default[TPV_NXC] = {
  0.0, /* u */
  0.0, /* u */
  0.0, /* u */
  1.0, /* kappa1 */
  2.0, /* kappa2 */
  5.0, /* mu1_hat */
  -1.0, /* theta_bar_hat */
  0.1, /* vartheta1_hat */
  0.1, /* vartheta2_hat */
  0.0, /* b_hat */
  0.0, /* b_hat */
  0.0, /* b_hat */
};

/* x(0) of tpv_sym's default Section 5 run (tpv_sym.initial_state(9)). */
static const double tpv_x0_default[TPV_NX] = {
  7.404984079401693,
  -4.263655818248893,
  2.062963001031237,
  1.1101363316807151,
  0.8642985184142611,
  1.6615204819620302,
  -0.18361666172426733,
  0.3254093919270791,
  0.15423676146498547,
  0.9146609593700159,
  0.1,
  0.2,
  0.03,
};

#endif /* TPV_PARAMS_H */
