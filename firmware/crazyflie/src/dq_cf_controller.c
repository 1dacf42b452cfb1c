/* deltaquad's flight controller as the Crazyflie's out-of-tree controller
 * (CONFIG_CONTROLLER_OOT): the stabilizer calls controllerOutOfTree at 1 kHz; every
 * other call runs our 500 Hz step (dq_flight.h) and the calls between hold its output.
 * Units and frames: dq_cf_units.h. Parameters: dq_cf_params.c (written by
 * firmware/tools/gen_cf_params.py from the core's reference, L1 designs included).
 *
 * Output: controlModeForce. Our mixer (core/, the airframe's own geometry, thrust and
 * drag coefficients and its saturation priorities) has already turned the wrench into
 * four rotor commands; controlModeForceTorque would mix again with the stock
 * Crazyflie's compiled-in arm length and thrust constants, wrong for this airframe.
 * Power distribution passes normalizedForces[i] to motor i clipped to [0, 1]; we give
 * omega_i / omega_max, the ESC command of a speed-linear ESC. Motor order m1..m4 is
 * front-right, back-right, back-left, front-left with m1 counter-clockwise: the same
 * as our rotors 1..4.
 *
 * The Delta: the platform target in D comes from dqCfSetArmTarget (default: the rest
 * pose); the servo goal packet (dq_servo_bus.h) goes to dqCfServoBusSend on the servo
 * ticks, and each step passes the servos' latest present positions (dqCfServoBusLatest,
 * NaN: none or too old) to dq_fc_step_arm as theta_meas. dqCfServoBusInit,
 * dqCfServoBusSend and dqCfServoBusLatest are weak here (no bus: no readings): the RS-485
 * bus of dq_cf_servo_uart.c (the firmware's UART2 with the transceiver's direction enable,
 * the servos read back after each goal write) replaces them in the firmware build; the
 * suite compiles this file alone. The present loads go to dq_arm_inputs_t.tau_load. */
#include <math.h>
#include <string.h>

#include "controller.h"
#include "dq_cf_units.h"
#include "dq_flight.h"
#include "dq_servo_bus.h"
#include "stabilizer_types.h"

extern const uint8_t dq_cf_params_blob[];
extern const uint32_t dq_cf_params_size;

static dq_error_t g_init = DQ_ERR_NOT_INITIALISED;
static dq_commands_t g_cmd;
static int g_have_cmd;
static float g_arm_D[3] = {0.0f, 0.0f, -0.18f};
static float g_mount_B[3];
static dq_sb_servo_t g_servos[3] = {{1, 512.0f, 1}, {2, 512.0f, 1}, {3, 512.0f, 1}};
static float g_servo_rate = 13.2f; /* rad/s, the RX-24F's no-load speed */

__attribute__((weak)) void dqCfServoBusInit(void) {}

__attribute__((weak)) void dqCfServoBusSend(const uint8_t* data, uint32_t n) {
  (void)data;
  (void)n;
}

/* The servos' present positions [rad] and loads (their torque along +theta) [N m]; NaN: no
 * reading. */
__attribute__((weak)) void dqCfServoBusLatest(float theta[3], float torque[3]) {
  for (int i = 0; i < 3; ++i) theta[i] = torque[i] = NAN;
}

void dqCfSetArmTarget(const float p_D[3]) {
  for (int i = 0; i < 3; ++i)
    if (isfinite(p_D[i])) g_arm_D[i] = p_D[i];
}

/* Servo ids, zero ticks and directions; set before controllerOutOfTreeInit (the bus' reader
 * takes its copy when it starts). */
void dqCfSetServoCalibration(const dq_sb_servo_t servos[3]) { memcpy(g_servos, servos, sizeof g_servos); }

const dq_sb_servo_t* dqCfServoCalibration(void) { return g_servos; }

/* The arm inputs of one step: the bus' readings, no preview, no external feedforward. */
void dqCfArmInputs(dq_arm_inputs_t* arm) {
  float torque[3];
  memset(arm, 0, sizeof *arm);
  dqCfServoBusLatest(arm->theta_meas, torque);
  for (int i = 0; i < 3; ++i) {
    arm->theta_ahead[i] = NAN; /* no preview; the external feedforward stays 0 (memset) */
    arm->tau_load[i] = torque[i];
  }
}

dq_error_t dqCfInitError(void) { return g_init; }

void controllerOutOfTreeInit(void) {
  static dq_params_t p;
  g_have_cmd = 0;
  if (dq_cf_params_size != sizeof p) {
    g_init = DQ_ERR_NULL;
    return;
  }
  memcpy(&p, dq_cf_params_blob, sizeof p);
  memcpy(g_mount_B, p.quad.delta_mount_B, sizeof g_mount_B);
  g_init = dq_fc_init(&p);
  if (g_init == DQ_OK) dqCfServoBusInit();
}

bool controllerOutOfTreeTest(void) { return g_init == DQ_OK; }

/* The C interface's inputs from the stabilizer's (exposed for the tests). */
void dqCfConvert(const setpoint_t* setpoint, const sensorData_t* sensors, const state_t* state, dq_sensors_t* s,
                 dq_setpoints_t* sp) {
  const float roll = dq_cf_roll_to_rad(state->attitude.roll);
  const float pitch = dq_cf_pitch_to_rad(state->attitude.pitch);
  const float yaw = dq_cf_yaw_to_rad(state->attitude.yaw);
  s->pos_W[0] = state->position.x;
  s->pos_W[1] = state->position.y;
  s->pos_W[2] = state->position.z;
  s->vel_W[0] = state->velocity.x;
  s->vel_W[1] = state->velocity.y;
  s->vel_W[2] = state->velocity.z;
  s->att[0] = roll;
  s->att[1] = pitch;
  s->att[2] = yaw;
  s->rate_B[0] = dq_cf_gyro_to_rad_s(sensors->gyro.x);
  s->rate_B[1] = dq_cf_gyro_to_rad_s(sensors->gyro.y);
  s->rate_B[2] = dq_cf_gyro_to_rad_s(sensors->gyro.z);
  /* kinematic acceleration a_B = f_B + R_WB^T g_W, g_W = (0, 0, -g): R^T g_W = -g (R20, R21, R22) */
  const float sr = sinf(roll), cr = cosf(roll), sp_ = sinf(pitch), cp = cosf(pitch);
  s->accel_B[0] = dq_cf_acc_to_m_s2(sensors->acc.x) - DQ_CF_G * (-sp_);
  s->accel_B[1] = dq_cf_acc_to_m_s2(sensors->acc.y) - DQ_CF_G * (sr * cp);
  s->accel_B[2] = dq_cf_acc_to_m_s2(sensors->acc.z) - DQ_CF_G * (cr * cp);
  /* velocity mode on an axis: hold where the vehicle is, the velocity term acts */
  const float pos[3] = {setpoint->position.x, setpoint->position.y, setpoint->position.z};
  const float here[3] = {state->position.x, state->position.y, state->position.z};
  const stab_mode_t mode[3] = {setpoint->mode.x, setpoint->mode.y, setpoint->mode.z};
  for (int i = 0; i < 3; ++i) sp->pos_W[i] = mode[i] == modeAbs ? pos[i] : here[i];
  sp->vel_W[0] = setpoint->velocity.x;
  sp->vel_W[1] = setpoint->velocity.y;
  sp->vel_W[2] = setpoint->velocity.z;
  sp->acc_W[0] = setpoint->acceleration.x;
  sp->acc_W[1] = setpoint->acceleration.y;
  sp->acc_W[2] = setpoint->acceleration.z;
  sp->yaw = dq_cf_yaw_to_rad(setpoint->attitude.yaw);
  sp->att[0] = sp->att[1] = sp->att[2] = 0.0f;
  sp->thrust = 0.0f;
  /* end-effector target: the platform target seen from the position setpoint, level */
  const float c = cosf(sp->yaw), sn = sinf(sp->yaw);
  const float v[3] = {g_mount_B[0] + g_arm_D[0], g_mount_B[1] + g_arm_D[1], g_mount_B[2] + g_arm_D[2]};
  sp->ee_target_W[0] = sp->pos_W[0] + c * v[0] - sn * v[1];
  sp->ee_target_W[1] = sp->pos_W[1] + sn * v[0] + c * v[1];
  sp->ee_target_W[2] = sp->pos_W[2] + v[2];
  for (int i = 0; i < 3; ++i) sp->theta[i] = g_have_cmd ? g_cmd.theta_cmd[i] : 0.0f;
}

void controllerOutOfTree(control_t* control, const setpoint_t* setpoint, const sensorData_t* sensors,
                         const state_t* state, const stabilizerStep_t stabilizerStep) {
  control->controlMode = controlModeForce;
  if (g_init != DQ_OK || setpoint->mode.z == modeDisable) {
    /* not initialised, or no setpoint (the commander's idle): rotors off */
    for (int i = 0; i < STABILIZER_NR_OF_MOTORS; ++i) control->normalizedForces[i] = 0.0f;
    return;
  }
  if (dq_cf_step_due(stabilizerStep) || !g_have_cmd) {
    dq_sensors_t s;
    dq_setpoints_t sp;
    dq_arm_inputs_t arm;
    dqCfConvert(setpoint, sensors, state, &s, &sp);
    dqCfArmInputs(&arm);
    dq_fc_step_arm(dq_cf_step_dt(), &s, &sp, &arm, &g_cmd);
    g_have_cmd = 1;
    if (g_cmd.servo_tick) {
      const float rate[3] = {g_servo_rate, g_servo_rate, g_servo_rate};
      uint8_t pkt[32];
      size_t n = 0;
      if (dq_sb_goal_packet(g_servos, g_cmd.theta_cmd, rate, pkt, sizeof pkt, &n, NULL) == DQ_SB_OK)
        dqCfServoBusSend(pkt, (uint32_t)n);
    }
  }
  for (int i = 0; i < STABILIZER_NR_OF_MOTORS; ++i) control->normalizedForces[i] = g_cmd.omega_norm[i];
}
