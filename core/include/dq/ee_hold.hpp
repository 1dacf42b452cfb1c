// End-effector world-position hold (Haberfeld 2017, 3.4, eq. 3.11 with full
// attitude compensation): the platform target in D from a target in W,
//   x_e,B = R_WB^T (x_d,W - x_q,W),   p_D = x_e,B - delta_mount_B
// (D axes parallel to B), then inverse kinematics gives the joint command.
// Correction authority (max_correction > 0 and a finite nominal_D, the planned
// platform position): the target is kept within max_correction of the nominal,
//   p_D = n_D + c min(1, max_correction / |c|),   c = x_e,B - mount - n_D,
// so a body far off its plan does not drive the arm into its workspace boundary
// (a plan flown in the simulator: docs/control.md, "Flying a plan").
// A target outside the workspace (reach, joint or passive limits) keeps the
// last reachable command and says so (held = true, status = the reason).
// serial_ee_hold_update is the hold for the serial arm (the tool point, serial_ik; not in a
// DQ_DELTA_ONLY build).
#pragma once

#include <limits>

#include "dq/delta_kinematics.hpp"
#include "dq/rotation.hpp"
#include "dq/serial_arm.hpp"

namespace dq {
inline namespace DQ_PRECISION_NS {

struct EeHoldParams {
  DeltaGeometry geom;
  Vec3 delta_mount_B;       // D origin in B [m]
  real max_correction = 0;  // largest |p_D - nominal_D| [m]; 0: unlimited (eq. 3.11 in full)
};

struct EeHoldState {
  Vec3 theta_last = Vec3::Zero();  // last reachable command [rad]
  bool valid = false;
};

struct EeHoldInput {
  Vec3 target_W;  // desired end-effector (platform centre) position [m]
  Vec3 pos_W;     // vehicle CoM position [m]
  Mat3 R_WB;      // attitude, body to world
  Vec3 nominal_D = Vec3::Constant(std::numeric_limits<real>::quiet_NaN());  // planned platform in D [m]; NaN: none
};

struct EeHoldOutput {
  Vec3 theta_cmd = Vec3::Zero();  // [rad]
  Vec3 target_D = Vec3::Zero();   // [m]
  Status status = Status::ok;     // of the IK for this target
  bool held = false;              // the last reachable command is being held
  bool clipped = false;           // the correction was limited to max_correction
};

EeHoldOutput ee_hold_update(const EeHoldParams& p, EeHoldState& s, const EeHoldInput& in);

#if !defined(DQ_DELTA_ONLY)
// The same hold for the serial arm (its tool point in place of the platform): the
// target in D and the correction authority as above (p.geom is not used), the joint
// command by serial_ik with the last command as its yaw hint (elbow-up branch). A
// target out of the links' reach keeps the last reachable command (held = true).
EeHoldOutput serial_ee_hold_update(const SerialArmParams& arm, const EeHoldParams& p, EeHoldState& s,
                                   const EeHoldInput& in);
#endif

// The hold's world target for a setpoint: the platform setpoint sp_arm (in D)
// seen from the position setpoint, level at the yaw setpoint,
//   ee_target_W = sp_pos_W + R_z(sp_yaw) (mount_B + sp_arm).
Vec3 ee_target_from_setpoint(const Vec3& sp_pos_W, real sp_yaw, const Vec3& mount_B, const Vec3& sp_arm);

}  // namespace DQ_PRECISION_NS
}  // namespace dq
