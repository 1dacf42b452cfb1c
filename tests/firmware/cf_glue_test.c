/* Host test of the Crazyflie glue (firmware/crazyflie/src) compiled against the stand-in
 * headers: the controller behind dq_flight.h is replaced by a recorder, so what the glue
 * hands it (units, frames, rate) and what it writes back to the stabilizer are seen
 * directly. Prints key=value lines; tests/python/test_crazyflie_glue.py checks them. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "controller.h"
#include "dq_flight.h"

void dqCfConvert(const setpoint_t*, const sensorData_t*, const state_t*, dq_sensors_t*, dq_setpoints_t*);

static int n_steps, n_init;
static float last_dt;
static dq_sensors_t last_s;
static int bus_bytes;
static dq_arm_inputs_t last_arm;
static int have_arm;
static float bus_theta[3] = {NAN, NAN, NAN}, bus_torque[3] = {NAN, NAN, NAN};

dq_error_t dq_fc_init(const dq_params_t* p) {
  ++n_init;
  return p->att_rate_hz == 500.0f ? DQ_OK : DQ_ERR_RATES;
}
dq_error_t dq_fc_step_arm(float dt, const dq_sensors_t* s, const dq_setpoints_t* sp, const dq_arm_inputs_t* arm,
                          dq_commands_t* out) {
  (void)sp;
  have_arm = arm != NULL;
  if (arm) last_arm = *arm;
  ++n_steps;
  last_dt = dt;
  last_s = *s;
  for (int i = 0; i < 4; ++i) out->omega_norm[i] = 0.1f * (float)(i + 1) + 0.01f * (float)n_steps;
  for (int i = 0; i < 3; ++i) out->theta_cmd[i] = 0.3f;
  out->servo_tick = (uint8_t)(n_steps % 5 == 1);
  return DQ_OK;
}
const char* dq_fc_error_name(dq_error_t e) { return e == DQ_OK ? "ok" : "error"; }
void dqCfServoBusSend(const uint8_t* data, uint32_t n) {
  (void)data;
  bus_bytes += (int)n;
}
/* the bus' readings as the test sets them (dq_cf_servo_uart.c's on the vehicle) */
void dqCfServoBusLatest(float theta[3], float torque[3]) {
  for (int i = 0; i < 3; ++i) {
    theta[i] = bus_theta[i];
    torque[i] = bus_torque[i];
  }
}

static void put(const char* k, float v) { printf("%s=%.9g\n", k, (double)v); }

int main(void) {
  controllerOutOfTreeInit();
  printf("init_ok=%d\n", controllerOutOfTreeTest() ? 1 : 0);
  setpoint_t sp;
  sensorData_t sn;
  state_t st;
  memset(&sp, 0, sizeof sp);
  memset(&sn, 0, sizeof sn);
  memset(&st, 0, sizeof st);
  sp.mode.x = sp.mode.y = sp.mode.z = modeAbs;
  sp.position.z = 1.0f;
  sp.attitude.yaw = 90.0f;
  /* gyro 57.2957795 deg/s = 1 rad/s; level and still: the accelerometer reads +1 g on z */
  sn.gyro.x = 57.2957795f;
  sn.gyro.y = -28.6478898f;
  sn.gyro.z = 0.0f;
  sn.acc.z = 1.0f;
  sn.acc.x = 0.5f;
  st.attitude.roll = 10.0f;
  st.attitude.pitch = 0.0f;
  st.attitude.yaw = 90.0f;
  dq_sensors_t s;
  dq_setpoints_t p;
  /* level first */
  st.attitude.roll = 0.0f;
  dqCfConvert(&sp, &sn, &st, &s, &p);
  put("rate_x", s.rate_B[0]);
  put("rate_y", s.rate_B[1]);
  put("acc_level_x", s.accel_B[0]);
  put("acc_level_z", s.accel_B[2]);
  put("yaw", s.att[2]);
  put("sp_yaw", p.yaw);
  /* legacy pitch +10 deg (nose up in the CF2 legacy frame) is our -10 deg */
  st.attitude.pitch = 10.0f;
  st.attitude.roll = 20.0f;
  const float th = -10.0f * 0.0174532925f, ph = 20.0f * 0.0174532925f;
  sn.acc.x = -sinf(th);
  sn.acc.y = sinf(ph) * cosf(th);
  sn.acc.z = cosf(ph) * cosf(th); /* at rest the IMU reads R^T (0, 0, 1) g */
  dqCfConvert(&sp, &sn, &st, &s, &p);
  put("pitch", s.att[1]);
  put("roll", s.att[0]);
  put("acc_rest_tilted_norm", sqrtf(s.accel_B[0] * s.accel_B[0] + s.accel_B[1] * s.accel_B[1] +
                                    s.accel_B[2] * s.accel_B[2]));
  /* 1 kHz calls: our step on every other tick, output held in between */
  control_t c;
  memset(&c, 0, sizeof c);
  int changes = 0;
  float prev = -1.0f;
  for (uint32_t tick = 0; tick < 10; ++tick) {
    controllerOutOfTree(&c, &sp, &sn, &st, tick);
    if (c.normalizedForces[0] != prev) ++changes;
    prev = c.normalizedForces[0];
  }
  printf("steps_per_10_ticks=%d\n", n_steps);
  printf("output_changes=%d\n", changes);
  put("dt", last_dt);
  printf("mode=%d\n", (int)c.controlMode);
  put("force0", c.normalizedForces[0]);
  put("force3", c.normalizedForces[3]);
  printf("bus_bytes=%d\n", bus_bytes);
  /* no reading yet: theta_meas NaN, no preview, no feedforward */
  printf("arm_passed=%d\n", have_arm);
  printf("arm_nan_before=%d\n", isnan(last_arm.theta_meas[0]) && isnan(last_arm.theta_meas[1]) &&
                                   isnan(last_arm.theta_meas[2]));
  printf("arm_ahead_nan=%d\n", isnan(last_arm.theta_ahead[0]) && isnan(last_arm.theta_ahead[2]));
  put("arm_ff", fabsf(last_arm.torque_ff_B[0]) + fabsf(last_arm.force_ff_B[2]));
  /* readings from the bus: passed on the next step as they are; a stale servo stays NaN */
  bus_theta[0] = 0.25f;
  bus_theta[1] = -0.125f;
  bus_theta[2] = NAN;
  bus_torque[0] = 1.5f;
  controllerOutOfTree(&c, &sp, &sn, &st, 10);
  put("arm_theta0", last_arm.theta_meas[0]);
  put("arm_theta1", last_arm.theta_meas[1]);
  printf("arm_theta2_nan=%d\n", isnan(last_arm.theta_meas[2]));
  put("arm_tau0", last_arm.tau_load[0]);
  printf("arm_tau1_nan=%d\n", isnan(last_arm.tau_load[1]));
  /* no setpoint (commander idle): rotors off, no step */
  sp.mode.z = modeDisable;
  const int before = n_steps;
  controllerOutOfTree(&c, &sp, &sn, &st, 12);
  printf("idle_steps=%d\n", n_steps - before);
  put("idle_force", c.normalizedForces[2]);
  return 0;
}
