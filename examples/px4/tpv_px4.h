/* PX4 glue for tpv_sym's single-precision build (generated/float/tpv_sampled.c): the law's state
 * and reference from PX4's uORB topics, and its thrust T (N) and torque Gamma (N m) as PX4's
 * normalized vehicle_thrust_setpoint / vehicle_torque_setpoint.
 *
 * PX4 is NED/FRD like the paper (Kabiri et al. 2017, Sec. 2.1), so vectors pass unchanged; only
 * the quaternion order differs: vehicle_attitude.q is (w, x, y, z), "rotation from the FRD body
 * frame to the NED earth frame" (msg/VehicleAttitude.msg), the paper's Q is (x, y, z, w) of the
 * same rotation (tpv_sym.flight.frames.state_from_ned).  Read from PX4/PX4-Autopilot:
 *   msg/VehicleAttitude.msg (commit 36af1d6b2af4): float32[4] q, Hamilton, (w, x, y, z)
 *   msg/VehicleAngularVelocity.msg (25b242bd1de5): float32[3] xyz, rad/s, FRD body
 *   msg/VehicleThrustSetpoint.msg (07be7256f6a1): float32[3] xyz, [-1, 1], along body X, Y, Z
 *   msg/VehicleTorqueSetpoint.msg (2d527337b8a3): float32[3] xyz, about body X, Y, Z (normalized)
 * vehicle_local_position gives x, y, z (m) and vx, vy, vz (m/s) in NED; trajectory_setpoint
 * position, velocity, acceleration, jerk (NED) and yaw, yawspeed (rad, about down from north:
 * the paper's psi_d, read by the law only with yaw_tracking = 1).
 *
 * Positions and velocities are passed relative to the setpoint (p - p_d, v - v_d; p_d = v_d = 0 in
 * ref): the law uses only the differences (9), and the float build keeps their precision that way
 * (generated/float/tpv_sampled.h). */
#ifndef TPV_PX4_H
#define TPV_PX4_H

#include "tpv_params.h"   /* TPV_NX, TPV_NXC, TPV_NREF and the field offsets TPV_X_*, TPV_REF_* (layout.py) */

/* x[TPV_NX] of the paper from vehicle_local_position, vehicle_attitude, vehicle_angular_velocity
 * and the trajectory setpoint's position and velocity. */
void tpv_px4_state(const float pos_ned[3], const float vel_ned[3], const float pos_sp[3], const float vel_sp[3],
                   const float q_wxyz[4], const float rates_frd[3], float x[TPV_NX]);

/* ref[TPV_NREF] with p_d = v_d = 0 (relative state), from the trajectory setpoint's acceleration,
 * jerk (NED), yaw and yawspeed (rad, rad/s). */
void tpv_px4_reference(const float acc_sp[3], const float jerk_sp[3], float yaw, float yawspeed, float ref[TPV_NREF]);

/* Bits of tpv_px4_setpoints' return value: which component was clipped to its range. */
#define TPV_PX4_THRUST_CLIPPED 1
#define TPV_PX4_TORQUE_CLIPPED 2

/* The law's thrust T (N, along -body z) and torque (N m, FRD) as PX4's normalized setpoints:
 *   thrust_xyz = (0, 0, -T / max_thrust), its z in [-1, 0] (a multicopter thrusts along -z);
 *   torque_xyz_i = torque_i / max_torque_i in [-1, 1];
 * max_thrust (N) and max_torque (N m) are what a setpoint of 1 produces on the vehicle through
 * PX4's control allocation (its effectiveness matrix from the CA_ROTOR* geometry and
 * coefficients): for a quadrotor in x configuration with rotor thrust range [0, f_max], arm l
 * and yaw moment k f per rotor, 4 f_max, sqrt(2) l f_max (roll, pitch) and 2 k f_max (yaw).
 * Returns the TPV_PX4_*_CLIPPED bits; a non-positive
 * maximum gives a NaN setpoint (PX4 stops the motors of an axis set to NaN) and its bit. */
int tpv_px4_setpoints(float thrust, const float torque[3], float max_thrust, const float max_torque[3],
                      float thrust_xyz[3], float torque_xyz[3]);

/* One sample of the law with its recovery supervisor (tpv_px4_step.c; needs generated/float/
 * tpv_sampled.c and tpv_supervisor.c): tpv_px4_state, tpv_px4_reference, tpv_supervised_step
 * (generated/float/tpv_supervisor.h: xc advanced in place, xc0 the values a re-initialised estimate
 * takes, par[TPV_N_PAR], dt the sample period the gains were derived for) and tpv_px4_setpoints.
 * Returns the health code (TPV_HEALTH_*); *mode (may be NULL) gets TPV_MODE_LAW, _SATURATED (F at
 * its limit: the law's command, u clamped, estimates frozen) or _HOLD (unhealthy sample: a level,
 * slow hold, the estimate at its singularity re-initialised); the law resumes by itself. */
int tpv_px4_step(const float pos_ned[3], const float vel_ned[3], const float q_wxyz[4], const float rates_frd[3],
                 const float pos_sp[3], const float vel_sp[3], const float acc_sp[3], const float jerk_sp[3],
                 float yaw, float yawspeed, float xc[TPV_NXC], const float *par, const float xc0[TPV_NXC], float dt,
                 float max_thrust, const float max_torque[3], float thrust_xyz[3], float torque_xyz[3],
                 int *mode);

#endif /* TPV_PX4_H */
