// Position loop (outer, 100 Hz): waypoint / trajectory tracking for the
// stabilised vehicle (the thesis assumes one; this is the standard cascade).
// Per world axis a PID with its derivative on the velocity error and the
// reference acceleration fed forward gives a desired acceleration; with the
// translational model m xdd = -m g z_W + u_f z_B (thesis 3.1.2):
//   F_W   = m (a_des + g z_W),  a_des_j = kp e_j + ki int e_j - kd (v_j - v_ref_j) + a_ref_j
//   u_f   = |F_W|,  z_B,des = F_W / |F_W|
//   roll/pitch from z_B,des at the commanded yaw (ZYX Euler, eq. 3.1):
//   f' = Rz(-psi) F_W:  roll = asin(-f'_y / |F|), pitch = atan2(f'_x, f'_z)
// The horizontal demand is limited so the tilt stays <= tilt_max (that
// saturation also stops the horizontal integrators: anti-windup).
#pragma once

#include "dq/pid.hpp"

namespace dq {
inline namespace DQ_PRECISION_NS {

struct PositionParams {
  PidParams axis[3];  // x, y, z of W: m -> m/s^2 (out_limit: acceleration limit)
  real mass;          // take-off mass the loop assumes [kg]
  real gravity;       // [m/s^2]
  real tilt_max;      // [rad]
  real thrust_max;    // [N]
};

struct PositionState {
  PidState axis[3];
  real tilt_for = 0, tan_tilt = 0;  // tan(tilt_max) for the tilt_max it was made for
};

struct PositionInput {
  Vec3 pos_ref_W, vel_ref_W = Vec3::Zero(), acc_ref_W = Vec3::Zero();
  real yaw_ref = 0;  // [rad]
  Vec3 pos_W, vel_W;
};

struct PositionOutput {
  real thrust = 0;                // u_f [N]
  Vec3 att_cmd = Vec3::Zero();    // roll, pitch, yaw commands [rad]
  Vec3 acc_des_W = Vec3::Zero();  // after the tilt limit [m/s^2]
  PidOutput axis[3];              // parts per axis [m/s^2]
  bool tilt_limited = false;
  bool thrust_limited = false;
};

Status validate(const PositionParams& p);
PositionOutput position_update(const PositionParams& p, PositionState& s, const PositionInput& in, real dt);
inline void position_reset(PositionState& s) { s = PositionState{}; }
// Init-time: what the first steps of a loop at period dt would make once (the PIDs'
// factors, pid_prepare, and tan(tilt_max)), made now with the same expressions.
void position_prepare(const PositionParams& p, PositionState& s, real dt);

}  // namespace DQ_PRECISION_NS
}  // namespace dq
