// Actuator model of the Delta's servos (Dynamixel RX-24F) for the CTF's
// prediction of theta_dot, theta_ddot (Haberfeld 2017, 4.4 step 2): per joint
// a second-order position loop with rate and acceleration limits,
//   theta_ddot = sat_a( wn^2 (theta_cmd - theta) - 2 zeta wn theta_dot ),
//   |theta_dot| <= rate_max,
// integrated semi-implicitly (rate first, then angle) at the caller's dt.
#pragma once

#include "dq/types.hpp"

namespace dq {
inline namespace DQ_PRECISION_NS {

struct ServoParams {
  real omega_n;   // natural frequency of the position loop [rad/s]
  real zeta;      // damping ratio [-]
  real rate_max;  // no-load speed [rad/s]
  real acc_max;   // acceleration limit [rad/s^2]
};

struct ServoState {
  Vec3 theta = Vec3::Zero(), theta_dot = Vec3::Zero(), theta_ddot = Vec3::Zero();
};

struct ServoOutput {
  Vec3 theta, theta_dot, theta_ddot;
  bool rate_limited = false, acc_limited = false;
};

Status validate(const ServoParams& p);
ServoOutput servo_update(const ServoParams& p, ServoState& s, const Vec3& theta_cmd, real dt);

}  // namespace DQ_PRECISION_NS
}  // namespace dq
