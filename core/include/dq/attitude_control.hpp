// Baseline attitude controller (Haberfeld 2017, 4.2): per axis a cascade of an
// attitude PID (its derivative on the gyro rate, filtered) producing a rate
// command and a rate PI producing the body torque. Per-axis, small-angle:
// axis i of the attitude (roll, pitch, yaw Euler angles, eq. 3.1) pairs with
// body rate i, as in the thesis and the Crazyflie PID controller.
//
//   rate_cmd_i = kP2 e_i + kI2 int e_i - kD w_f,i        e_i = att_cmd_i - att_i
//   torque_i   = kP1 (rate_cmd_i - w_i) + kI1 int (rate_cmd_i - w_i)
// (the thesis prints "+ k_D phi_i"; the derivative acts on the measured rate).
// The yaw error is wrapped to (-pi, pi]. Runs at 500 Hz (the Crazyflie's attitude rate).
#pragma once

#include "dq/pid.hpp"

namespace dq {
inline namespace DQ_PRECISION_NS {

struct AttitudeAxisParams {
  PidParams angle;  // attitude PID: rad -> rad/s (out_limit: rate command limit)
  PidParams rate;   // rate PI: rad/s -> N m (out_limit: torque limit; kd unused = 0)
};

struct AttitudeParams {
  AttitudeAxisParams axis[3];  // roll, pitch, yaw
};

struct AttitudeState {
  PidState angle[3];
  PidState rate[3];
};

struct AttitudeInput {
  Vec3 att_cmd;  // commanded roll, pitch, yaw [rad]
  Vec3 att;      // estimated roll, pitch, yaw [rad]
  Vec3 rate_B;   // gyro, body rates p, q, r [rad/s]
};

struct AttitudeOutput {
  Vec3 torque_B = Vec3::Zero();  // baseline body torque u_b [N m]
  Vec3 rate_cmd = Vec3::Zero();  // [rad/s]
  PidOutput angle[3];            // parts of the attitude PID per axis [rad/s]
  PidOutput rate[3];             // parts of the rate PI per axis [N m]
};

Status validate(const AttitudeParams& p);
AttitudeOutput attitude_update(const AttitudeParams& p, AttitudeState& s, const AttitudeInput& in, real dt);
// The same written into o (every field), for a caller that keeps it (no copy per step).
void attitude_update_into(const AttitudeParams& p, AttitudeState& s, const AttitudeInput& in, real dt,
                          AttitudeOutput& o);
inline void attitude_reset(AttitudeState& s) { s = AttitudeState{}; }

// Wrap an angle to (-pi, pi].
real wrap_pi(real a);

}  // namespace DQ_PRECISION_NS
}  // namespace dq
