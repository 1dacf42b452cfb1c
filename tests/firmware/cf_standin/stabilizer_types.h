/* Minimal stand-in for the Crazyflie firmware's src/modules/interface/stabilizer_types.h:
 * only the types the deltaquad glue uses, written here from their documented fields, so the
 * suite compiles firmware/crazyflie/src without a firmware checkout. The real header is
 * used when building the app (docs/firmware.md). */
#ifndef DQ_STANDIN_STABILIZER_TYPES_H
#define DQ_STANDIN_STABILIZER_TYPES_H
#include <stdbool.h>
#include <stdint.h>

typedef uint32_t stabilizerStep_t;
typedef struct { float x, y, z; } Axis3f;
typedef struct { uint32_t timestamp; float roll, pitch, yaw; } attitude_t;
struct vec3_s { uint32_t timestamp; float x, y, z; };
typedef struct vec3_s point_t;
typedef struct vec3_s velocity_t;
typedef struct vec3_s acc_t;
typedef struct vec3_s jerk_t;
typedef struct { float q0, q1, q2, q3; } quaternion_t;
typedef struct { float pressure, temperature, asl; } baro_t;
typedef struct { Axis3f acc; Axis3f gyro; Axis3f mag; baro_t baro; uint64_t interruptTimestamp; } sensorData_t;
typedef struct { attitude_t attitude; quaternion_t attitudeQuaternion; point_t position; velocity_t velocity;
                 acc_t acc; } state_t;
#define STABILIZER_NR_OF_MOTORS 4
typedef enum { controlModeLegacy = 0, controlModeForceTorque = 1, controlModeForce = 2 } control_mode_t;
typedef struct {
  union {
    struct { int16_t roll, pitch, yaw; float thrust; };
    struct { float thrustSi; float torque[3]; };
    float normalizedForces[STABILIZER_NR_OF_MOTORS];
  };
  control_mode_t controlMode;
} control_t;
typedef enum { modeDisable = 0, modeAbs, modeVelocity } stab_mode_t;
typedef struct { stab_mode_t x, y, z, roll, pitch, yaw, quat; } setpoint_mode_t;
typedef struct {
  uint32_t timestamp;
  attitude_t attitude, attitudeRate;
  quaternion_t attitudeQuaternion;
  float thrust;
  point_t position;
  velocity_t velocity;
  acc_t acceleration;
  jerk_t jerk;
  bool velocity_body;
  setpoint_mode_t mode;
} setpoint_t;
#endif
