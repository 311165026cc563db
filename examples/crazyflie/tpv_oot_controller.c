/* Crazyflie out-of-tree controller: the tracking controller of Kabiri, Atrianfar and Menhaj
 * (2017), tpv_sym's single-precision build (generated/float/tpv_sampled.c) with its recovery
 * supervisor (generated/float/tpv_supervisor.c, tpv_supervised_step), as the firmware's
 * controllerOutOfTree (src/modules/interface/controller/controller.h, CONFIG_CONTROLLER_OOT).
 *
 * Output: controlModeForceTorque, thrustSi (N) and torque (N m, body FLU), mixed by the
 * firmware's powerDistributionForceTorque.  The law runs at TPV_CF_SAMPLE_RATE (500 Hz, every
 * other tick of the 1 kHz stabilizer loop) and its command is held in between (zero-order
 * hold, as tpv_sampled_step assumes); its integrators xc advance by one Euler step per sample.
 * It tracks position setpoints (setpoint->mode.x, .y, .z all modeAbs, with velocity,
 * acceleration and jerk); otherwise it commands zero thrust and torque and resets xc, as the
 * firmware's controllers do when the commander disables z.  Every sample goes through the
 * supervisor (tpv_supervisor.h): with F at its limit the law's command is flown with u clamped
 * and the estimates frozen (TPV_MODE_SATURATED); an unhealthy sample (TPV_HEALTH_* other than
 * OK: an estimate at a singularity, non-finite numbers) gets the level, slow hold command with
 * the estimate re-initialised (TPV_MODE_HOLD), and the law resumes at the first healthy sample.
 * tpv_cf_health() and tpv_cf_mode() expose the last health code and mode for LOG variables. */
#include <stdbool.h>

#include "controller.h"
#include "stabilizer_types.h"
#include "tpv_cf_frames.h"
#include "tpv_crazyflie_params.h"
#include "tpv_supervisor.h"

static float xc[TPV_NXC];
static float thrust_hold, torque_hold[3];       /* N, N m (FLU): the command held between samples */
static int health, mode;

static void reset(void) {
  int i;
  for (i = 0; i < TPV_NXC; ++i) xc[i] = tpv_cf_xc0[i];
  thrust_hold = 0.0f;
  torque_hold[0] = torque_hold[1] = torque_hold[2] = 0.0f;
  health = TPV_HEALTH_OK;
  mode = TPV_MODE_LAW;
}

int tpv_cf_health(void) { return health; }

int tpv_cf_mode(void) { return mode; }

void controllerOutOfTreeInit(void) { reset(); }

/* The firmware's start-up self-test: the parameters inside the domain the step admits (tpv_par_check), or the
   controller reports a failed test instead of flying a step that would command 0 (TPV_HEALTH_BAD_PAR). */
bool controllerOutOfTreeTest(void) { return tpv_par_check(tpv_cf_par, 0) == TPV_HEALTH_OK; }

void controllerOutOfTree(control_t *control, const setpoint_t *setpoint, const sensorData_t *sensors,
                         const state_t *state, const stabilizerStep_t stabilizerStep) {
  control->controlMode = controlModeForceTorque;
  if (setpoint->mode.x != modeAbs || setpoint->mode.y != modeAbs || setpoint->mode.z != modeAbs) {
    reset();
  } else if (RATE_DO_EXECUTE(TPV_CF_SAMPLE_RATE, stabilizerStep)) {
    const float p[3] = {state->position.x, state->position.y, state->position.z};
    const float v[3] = {state->velocity.x, state->velocity.y, state->velocity.z};
    const float p_d[3] = {setpoint->position.x, setpoint->position.y, setpoint->position.z};
    const float v_d[3] = {setpoint->velocity.x, setpoint->velocity.y, setpoint->velocity.z};
    const float a_d[3] = {setpoint->acceleration.x, setpoint->acceleration.y, setpoint->acceleration.z};
    const float j_d[3] = {setpoint->jerk.x, setpoint->jerk.y, setpoint->jerk.z};
    const float q[4] = {state->attitudeQuaternion.x, state->attitudeQuaternion.y, state->attitudeQuaternion.z,
                        state->attitudeQuaternion.w};
    const float gyro[3] = {sensors->gyro.x, sensors->gyro.y, sensors->gyro.z};
    float x[TPV_NX], ref[TPV_NREF], torque_frd[3];
    tpv_cf_state(p, v, p_d, v_d, q, gyro, x);
    tpv_cf_reference(a_d, j_d, setpoint->attitude.yaw, setpoint->attitudeRate.yaw, ref);
    health = tpv_supervised_step(x, xc, ref, tpv_cf_par, tpv_cf_xc0, 1.0f / (float)TPV_CF_SAMPLE_RATE,
                                 &thrust_hold, torque_frd, 0, &mode);
    tpv_cf_torque_to_flu(torque_frd, torque_hold);
  }
  control->thrustSi = thrust_hold;
  control->torque[0] = torque_hold[0];
  control->torque[1] = torque_hold[1];
  control->torque[2] = torque_hold[2];
}
