// End-effector world-position hold (Haberfeld 2017, 3.4, eq. 3.11 with full
// attitude compensation): the platform target in D from a target in W,
//   x_e,B = R_WB^T (x_d,W - x_q,W),   p_D = x_e,B - delta_mount_B
// (D axes parallel to B), then inverse kinematics gives the joint command.
// A target outside the workspace (reach, joint or passive limits) keeps the
// last reachable command and says so (held = true, status = the reason).
#pragma once

#include "dq/delta_kinematics.hpp"

namespace dq {
inline namespace DQ_PRECISION_NS {

struct EeHoldParams {
  DeltaGeometry geom;
  Vec3 delta_mount_B;  // D origin in B [m]
};

struct EeHoldState {
  Vec3 theta_last = Vec3::Zero();  // last reachable command [rad]
  bool valid = false;
};

struct EeHoldInput {
  Vec3 target_W;  // desired end-effector (platform centre) position [m]
  Vec3 pos_W;     // vehicle CoM position [m]
  Mat3 R_WB;      // attitude, body to world
};

struct EeHoldOutput {
  Vec3 theta_cmd = Vec3::Zero();  // [rad]
  Vec3 target_D = Vec3::Zero();   // [m]
  Status status = Status::ok;     // of the IK for this target
  bool held = false;              // the last reachable command is being held
};

EeHoldOutput ee_hold_update(const EeHoldParams& p, EeHoldState& s, const EeHoldInput& in);

// R_WB of roll, pitch, yaw (ZYX, eq. 3.1: R = Rz(yaw) Ry(pitch) Rx(roll)).
Mat3 rotation_from_euler(const Vec3& rpy);

}  // namespace DQ_PRECISION_NS
}  // namespace dq
