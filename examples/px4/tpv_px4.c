/* PX4 glue: see tpv_px4.h. */
#include <math.h>

#include "tpv_px4.h"

void tpv_px4_state(const float pos_ned[3], const float vel_ned[3], const float pos_sp[3], const float vel_sp[3],
                   const float q_wxyz[4], const float rates_frd[3], float x[TPV_NX]) {
  const float s = q_wxyz[0] < 0.0f ? -1.0f : 1.0f;      /* q and -q: the same attitude; qw >= 0 */
  int i;
  for (i = 0; i < 3; ++i) {
    x[TPV_X_P + i] = pos_ned[i] - pos_sp[i];
    x[TPV_X_V + i] = vel_ned[i] - vel_sp[i];
    x[TPV_X_Q + i] = s * q_wxyz[1 + i];                  /* qx, qy, qz: the vector part first */
    x[TPV_X_OMEGA + i] = rates_frd[i];
  }
  x[TPV_X_Q + 3] = s * q_wxyz[0];                         /* qw: the scalar part last */
}

void tpv_px4_reference(const float acc_sp[3], const float jerk_sp[3], float yaw, float yawspeed, float ref[TPV_NREF]) {
  int i;
  for (i = 0; i < 3; ++i) {
    ref[TPV_REF_P_D + i] = 0.0f;
    ref[TPV_REF_V_D + i] = 0.0f;
    ref[TPV_REF_A_D + i] = acc_sp[i];
    ref[TPV_REF_J_D + i] = jerk_sp[i];
  }
  ref[TPV_REF_PSI_D] = yaw;
  ref[TPV_REF_PSI_D_DOT] = yawspeed;
  ref[TPV_REF_PSI_D_DDOT] = 0.0f;
}

static float clip(float v, float lo, float hi, int *clipped) {
  if (v < lo) { *clipped = 1; return lo; }
  if (v > hi) { *clipped = 1; return hi; }
  return v;
}

int tpv_px4_setpoints(float thrust, const float torque[3], float max_thrust, const float max_torque[3],
                      float thrust_xyz[3], float torque_xyz[3]) {
  int t_clip = 0, g_clip = 0, i;
  thrust_xyz[0] = thrust_xyz[1] = 0.0f;
  if (!(max_thrust > 0.0f)) {
    thrust_xyz[2] = NAN;
    t_clip = 1;
  } else {
    thrust_xyz[2] = clip(-thrust / max_thrust, -1.0f, 0.0f, &t_clip);
  }
  for (i = 0; i < 3; ++i) {
    if (!(max_torque[i] > 0.0f)) {
      torque_xyz[i] = NAN;
      g_clip = 1;
    } else {
      torque_xyz[i] = clip(torque[i] / max_torque[i], -1.0f, 1.0f, &g_clip);
    }
  }
  return (t_clip ? TPV_PX4_THRUST_CLIPPED : 0) | (g_clip ? TPV_PX4_TORQUE_CLIPPED : 0);
}
