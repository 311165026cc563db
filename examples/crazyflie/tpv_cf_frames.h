/* Crazyflie frames -> the paper's (Kabiri et al. 2017, Sec. 2.1: NED world, FRD body,
 * Q = (qx, qy, qz, qw) with R(Q) inertial -> body); tpv_sym.flight.frames with world="nwu".
 *
 * The Crazyflie's world is z up with x the heading of yaw 0 (x forward, y left, z up: NWU),
 * its body FLU, its state->attitudeQuaternion (x, y, z, w) the attitude of the body in the
 * world, sensors->gyro the body rate in deg/s.  With N = diag(1, -1, -1) (a half turn about
 * x), world vectors map as v_NED = N v_NWU, body vectors as b_FRD = N b_FLU, and the
 * attitude as Q_NED = (qx, -qy, -qz, qw), taken with qw >= 0; yaw psi_NED = -yaw.  The
 * collective thrust is the same number (along -z_FRD = +z_FLU); the torque maps back by N.
 *
 * Positions and velocities are passed relative to the setpoint (p - p_d, v - v_d, with
 * p_d = v_d = 0 in ref): the law uses only the differences (9), and the float build keeps
 * their precision that way (generated/float/tpv_sampled.h).  Tested against
 * tpv_sym.flight.frames in tests/test_flight_glue.py. */
#ifndef TPV_CF_FRAMES_H
#define TPV_CF_FRAMES_H

#include "tpv_params.h"   /* TPV_NX, TPV_NREF and the field offsets TPV_X_*, TPV_REF_* (layout.py) */

#define TPV_CF_DEG2RAD 0.017453292519943295f

/* x[TPV_NX] (paper) from the Crazyflie's state: position, velocity (m, m/s, world), their
 * setpoints, attitude quaternion (x, y, z, w), gyro (deg/s, FLU). */
static inline void tpv_cf_state(const float p[3], const float v[3], const float p_d[3], const float v_d[3],
                                const float q_xyzw[4], const float gyro_deg[3], float x[TPV_NX]) {
  const float s = q_xyzw[3] < 0.0f ? -1.0f : 1.0f;
  float *xp = x + TPV_X_P, *xv = x + TPV_X_V, *xq = x + TPV_X_Q, *xw = x + TPV_X_OMEGA;
  xp[0] = p[0] - p_d[0];   xp[1] = -(p[1] - p_d[1]);   xp[2] = -(p[2] - p_d[2]);
  xv[0] = v[0] - v_d[0];   xv[1] = -(v[1] - v_d[1]);   xv[2] = -(v[2] - v_d[2]);
  xq[0] = s * q_xyzw[0];   xq[1] = -s * q_xyzw[1];     xq[2] = -s * q_xyzw[2];   xq[3] = s * q_xyzw[3];
  xw[0] = TPV_CF_DEG2RAD * gyro_deg[0];
  xw[1] = -TPV_CF_DEG2RAD * gyro_deg[1];
  xw[2] = -TPV_CF_DEG2RAD * gyro_deg[2];
}

/* ref[TPV_NREF] (paper) with p_d = v_d = 0 (relative state), from the setpoint's acceleration and
 * jerk (world) and yaw (deg) and yaw rate (deg/s), read by the law only with yaw_tracking = 1. */
static inline void tpv_cf_reference(const float a_d[3], const float j_d[3], float yaw_deg, float yaw_rate_deg,
                                    float ref[TPV_NREF]) {
  float *a = ref + TPV_REF_A_D, *j = ref + TPV_REF_J_D;
  int i;
  for (i = 0; i < 3; ++i) ref[TPV_REF_P_D + i] = ref[TPV_REF_V_D + i] = 0.0f;
  a[0] = a_d[0];    a[1] = -a_d[1];    a[2] = -a_d[2];
  j[0] = j_d[0];    j[1] = -j_d[1];    j[2] = -j_d[2];
  ref[TPV_REF_PSI_D] = -TPV_CF_DEG2RAD * yaw_deg;
  ref[TPV_REF_PSI_D_DOT] = -TPV_CF_DEG2RAD * yaw_rate_deg;
  ref[TPV_REF_PSI_D_DDOT] = 0.0f;
}

/* The law's torque (N m, FRD) as the Crazyflie's (N m, FLU). */
static inline void tpv_cf_torque_to_flu(const float torque_frd[3], float torque_flu[3]) {
  torque_flu[0] = torque_frd[0];
  torque_flu[1] = -torque_frd[1];
  torque_flu[2] = -torque_frd[2];
}

#endif /* TPV_CF_FRAMES_H */
