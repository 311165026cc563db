/* Stand-in for the Crazyflie firmware's types, for compiling examples/crazyflie/ outside the
 * firmware tree (tests/test_flight_glue.py).  In the firmware, delete this directory: the real
 * headers are found instead.
 *
 * Read from bitcraze/crazyflie-firmware 2026.08-2-g2a18fc29 (commit 2a18fc299d7b):
 *   src/modules/interface/stabilizer_types.h (stabilizerStep_t, attitude_t, struct vec3_s,
 *     quaternion_t, baro_t, sensorData_t, state_t, control_mode_t, control_t, stab_mode_t,
 *     setpoint_mode_t, setpoint_t, RATE_* and RATE_DO_EXECUTE)
 *   src/hal/interface/imu_types.h (Axis3f)
 * with the same member names, types and order; only the types the controller uses, and the
 * LOG_SEC_IMU members of sensorData_t left out.  Units as the firmware's comments give them:
 * sensorData_t.gyro deg/s (body, FLU), acc in g; state_t.position m, velocity m/s (world,
 * z up); setpoint_t.position m, velocity m/s, acceleration m/s^2, jerk m/s^3, attitude deg,
 * attitudeRate deg/s; control_t.thrustSi N, torque N m (body). */
#ifndef __STABILIZER_TYPES_H__
#define __STABILIZER_TYPES_H__

#include <stdbool.h>
#include <stdint.h>

typedef uint32_t stabilizerStep_t;

typedef union {
  struct {
    float x;
    float y;
    float z;
  };
  float axis[3];
} Axis3f;

typedef struct attitude_s {
  uint32_t timestamp;
  float roll;
  float pitch;
  float yaw;
} attitude_t;

struct vec3_s {
  uint32_t timestamp;
  float x;
  float y;
  float z;
};
typedef struct vec3_s vector_t;
typedef struct vec3_s point_t;
typedef struct vec3_s velocity_t;
typedef struct vec3_s acc_t;
typedef struct vec3_s jerk_t;

typedef struct quaternion_s {
  union {
    struct {
      float q0;
      float q1;
      float q2;
      float q3;
    };
    struct {
      float x;
      float y;
      float z;
      float w;
    };
  };
} quaternion_t;

typedef struct baro_s {
  float pressure;
  float temperature;
  float asl;
} baro_t;

typedef struct sensorData_s {
  Axis3f acc;
  Axis3f gyro;
  Axis3f mag;
  baro_t baro;
  uint64_t interruptTimestamp;
} sensorData_t;

typedef struct state_s {
  attitude_t attitude;
  quaternion_t attitudeQuaternion;
  point_t position;
  velocity_t velocity;
  acc_t acc;
} state_t;

#define STABILIZER_NR_OF_MOTORS 4

typedef enum control_mode_e {
  controlModeLegacy      = 0,
  controlModeForceTorque = 1,
  controlModeForce       = 2,
} control_mode_t;

typedef struct control_s {
  union {
    struct {
      int16_t roll;
      int16_t pitch;
      int16_t yaw;
      float thrust;
    };
    struct {
      float thrustSi;
      union {
        float torque[3];
        struct {
          float torqueX;
          float torqueY;
          float torqueZ;
        };
      };
    };
    float normalizedForces[STABILIZER_NR_OF_MOTORS];
  };
  control_mode_t controlMode;
} control_t;

typedef enum mode_e {
  modeDisable = 0,
  modeAbs,
  modeVelocity
} stab_mode_t;

typedef struct {
  stab_mode_t x;
  stab_mode_t y;
  stab_mode_t z;
  stab_mode_t roll;
  stab_mode_t pitch;
  stab_mode_t yaw;
  stab_mode_t quat;
} setpoint_mode_t;

typedef struct setpoint_s {
  uint32_t timestamp;
  attitude_t attitude;
  attitude_t attitudeRate;
  quaternion_t attitudeQuaternion;
  float thrust;
  point_t position;
  velocity_t velocity;
  acc_t acceleration;
  jerk_t jerk;
  bool velocity_body;
  setpoint_mode_t mode;
} setpoint_t;

#define RATE_1000_HZ 1000
#define RATE_500_HZ 500
#define RATE_250_HZ 250
#define RATE_100_HZ 100
#define RATE_50_HZ 50
#define RATE_25_HZ 25
#define RATE_MAIN_LOOP RATE_1000_HZ
#define ATTITUDE_RATE RATE_500_HZ
#define POSITION_RATE RATE_100_HZ
#define RATE_DO_EXECUTE(RATE_HZ, TICK) ((TICK % (RATE_MAIN_LOOP / RATE_HZ)) == 0)

#endif /* __STABILIZER_TYPES_H__ */
