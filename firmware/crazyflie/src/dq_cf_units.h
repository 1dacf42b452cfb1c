/* Unit and frame conversions between the Crazyflie's stabilizer types and the
 * deltaquad C interface (dq_flight.h). Each is tested (tests/python/test_crazyflie_glue.py).
 *   gyro (sensorData_t.gyro)      deg/s          -> rad/s
 *   accelerometer (sensorData_t)  g (specific force) -> m/s^2
 *   state_t.attitude              deg, legacy CF2 frame (pitch inverted) -> rad, our ZYX pitch
 *   setpoint_t.attitude.yaw       deg            -> rad
 *   stabilizer tick               1 kHz          -> our 500 Hz step (every other tick, dt = 2 ms)
 * Frames: the Crazyflie's body frame is x forward, y left, z up, and its world frame
 * z up: the same as ours, so vectors pass unchanged. */
#ifndef DQ_CF_UNITS_H
#define DQ_CF_UNITS_H

#include <stdint.h>

#define DQ_CF_PI 3.14159265358979f
#define DQ_CF_DEG 0.0174532925199433f /* rad per degree */
#define DQ_CF_G 9.81f                 /* the Crazyflie's g (m/s^2 per g) */
#define DQ_CF_MAIN_HZ 1000u           /* RATE_MAIN_LOOP */
#define DQ_CF_STEP_HZ 500u            /* our attitude rate */

static inline float dq_cf_gyro_to_rad_s(float deg_s) { return deg_s * DQ_CF_DEG; }
static inline float dq_cf_acc_to_m_s2(float g) { return g * DQ_CF_G; }
static inline float dq_cf_roll_to_rad(float legacy_deg) { return legacy_deg * DQ_CF_DEG; }
/* state_t.attitude.pitch is the legacy CF2 pitch, positive nose up: ours is nose down. */
static inline float dq_cf_pitch_to_rad(float legacy_deg) { return -legacy_deg * DQ_CF_DEG; }
static inline float dq_cf_yaw_to_rad(float deg) { return deg * DQ_CF_DEG; }
/* true on the ticks where our 500 Hz step runs */
static inline int dq_cf_step_due(uint32_t tick) { return (tick % (DQ_CF_MAIN_HZ / DQ_CF_STEP_HZ)) == 0; }
static inline float dq_cf_step_dt(void) { return 1.0f / (float)DQ_CF_STEP_HZ; }

#endif
