/* tpv_crazyflie_params.h: par[TPV_N_PAR] and xc(0) of the float build for a Crazyflie 2.x
 * at 500 Hz: Params.for_vehicle(mass=0.03, mass_uncertainty=0.2, J=(1.43e-05, 1.43e-05, 2.89e-05), max_thrust=0.5750000000000001, sample_rate=500.0, motor_time_constant=0.072, g=9.81).
 * Written by examples/crazyflie/make_params.py; indices TPV_PAR_<NAME> of tpv_params.h. */
#ifndef TPV_CRAZYFLIE_PARAMS_H
#define TPV_CRAZYFLIE_PARAMS_H

#include "tpv_params.h"

#define TPV_CF_SAMPLE_RATE 500

static const float tpv_cf_par[TPV_N_PAR] = {
  9.81f, /* g */
  2.239164166624084f, /* Um */
  0.9810000000000001f, /* um1 */
  1.4927761110827227f, /* k1 */
  0.2798955208280105f, /* k2 */
  4.629629629629631f, /* k3 */
  0.0013363054305532693f, /* lambda1 */
  0.00033407635763831734f, /* lambda2 */
  0.10594799999999999f, /* sigma1 */
  0.21189599999999997f, /* sigma2 */
  82.20420851331511f, /* lambda_theta */
  0.05f, /* lambda_mu1 */
  0.9810000000000001f, /* epsilon */
  4.629629629629631f, /* c1 */
  0.0002648148148148149f, /* c2 */
  0.0012259945130315506f, /* kq */
  1.3240740740740744e-05f, /* lambda_vartheta1 */
  1.43e-06f, /* lambda_vartheta2 */
  34.72222222222222f, /* theta0 */
  6.944444444444443f, /* proj_B */
  0.6944444444444443f, /* proj_eps */
  0.9810000000000001f, /* proj_delta */
  1.0f, /* proj_n */
  0.5f, /* nu_eps */
  0.0f, /* shortest_rotation */
  0.0f, /* yaw_tracking */
  1.0f, /* c1_yaw_ratio */
  1.0f, /* c2_yaw_ratio */
  1.0f, /* kappa1_target */
  1.0f, /* kappa2_target */
  0.21189599999999997f, /* kappa1_leak */
  0.42379199999999995f, /* kappa2_leak */
  0.0f, /* mu1_leak */
  0.0f, /* vartheta1_leak */
  0.0f, /* vartheta2_leak */
  7.11991118781742f, /* lambda_b */
  1.7913313332992673f, /* b_hat_bound */
  0.21189599999999997f, /* b_hat_gate */
  0.0f, /* theta_gate */
  0.9810000000000001f, /* mu1_hat_bound */
  0.00013240740740740745f, /* vartheta1_hat_bound */
  0.0002648148148148149f, /* vartheta2_hat_bound */
  0.0f, /* s2_dead_zone */
  0.0f, /* Omega_dead_zone */
  1.0f, /* theta_clip */
  0.0f, /* drag_ned_xy */
  0.0f, /* drag_ned_z */
  0.0f, /* b_hat_gate_floor */
};

static const float tpv_cf_xc0[TPV_NXC] = {
  0.0f, /* u */
  0.0f, /* u */
  0.0f, /* u */
  1.0f, /* kappa1 */
  1.0f, /* kappa2 */
  0.0f, /* mu1_hat */
  -1.3888888888888857f, /* theta_bar_hat */
  0.0f, /* vartheta1_hat */
  0.0f, /* vartheta2_hat */
  0.0f, /* b_hat */
  0.0f, /* b_hat */
  0.0f, /* b_hat */
};

#endif /* TPV_CRAZYFLIE_PARAMS_H */
