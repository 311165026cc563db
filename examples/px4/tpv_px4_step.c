/* PX4 glue, one supervised sample (see tpv_px4.h): needs tpv_sym's single-precision build,
 * generated/float/tpv_sampled.c and tpv_supervisor.c. */
#include "tpv_px4.h"
#include "tpv_supervisor.h"

int tpv_px4_step(const float pos_ned[3], const float vel_ned[3], const float q_wxyz[4], const float rates_frd[3],
                 const float pos_sp[3], const float vel_sp[3], const float acc_sp[3], const float jerk_sp[3],
                 float yaw, float yawspeed, float xc[TPV_NXC], const float *par, const float xc0[TPV_NXC], float dt,
                 float max_thrust, const float max_torque[3], float thrust_xyz[3], float torque_xyz[3],
                 int *mode) {
  float x[TPV_NX], ref[TPV_NREF], thrust, torque[3];
  int health;
  tpv_px4_state(pos_ned, vel_ned, pos_sp, vel_sp, q_wxyz, rates_frd, x);
  tpv_px4_reference(acc_sp, jerk_sp, yaw, yawspeed, ref);
  health = tpv_supervised_step(x, xc, ref, par, xc0, dt, &thrust, torque, 0, mode);
  tpv_px4_setpoints(thrust, torque, max_thrust, max_torque, thrust_xyz, torque_xyz);
  return health;
}
