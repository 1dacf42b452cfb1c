// Computed-torque feedforward, CTF (Haberfeld 2017, 3.3 and 4.4).
//
// From the commanded joint trajectory the servo model (servo_model.hpp)
// predicts theta, theta_dot, theta_ddot (4.4 step 2); an arm model gives the
// reaction torque the arm exerts on the airframe about its CoM, in B, with
// gravity in the current body frame (4.4 steps 3-4); the inertia-cancellation
// term (eq. 3.10) adds the joint torques that keep the platform moving with
// the accelerating airframe, tau_I = (m_p + m_payload) J^T a_D, whose reaction
// on the base is -sum_i tau_I,i u_i (eq. 3.9 projection, u_i the hinge axis).
// The feedforward body torque cancels both:
//   u_ff = -(T_arm_B + T_I_B)
//
// The arm model is a plug-in point, ArmReactionModel (a function pointer with
// a context). Built in: the Delta of delta_dynamics.hpp, the full model by
// default, its lumped or thesis (eq. 3.7-3.9) variants selectable; the joint
// trajectory is turned into the platform's (p, v, a) by the loop closure
// differentiated twice, the base wrench taken by momentum (delta_base_wrench:
// delta_dynamics' force_D and torque_D without its internal forces) and moved
// about the D origin to the CoM (delta_wrench_to_body). A serial arm (serial_arm.hpp) or any other arm is
// plugged in through ArmReactionModel by the caller.
#pragma once

#include "dq/delta_dynamics.hpp"
#include "dq/servo_model.hpp"

namespace dq {
inline namespace DQ_PRECISION_NS {

// Reaction torque on the airframe about its CoM, in B [N m], for the joint
// state and gravity expressed in B (m/s^2). Returns ok or a failure status.
struct ArmReactionModel {
  using Fn = Status (*)(const void* ctx, const Vec3& theta, const Vec3& theta_dot, const Vec3& theta_ddot,
                        const Vec3& gravity_B, Vec3& torque_B);
  Fn fn = nullptr;
  const void* ctx = nullptr;
};

// The platform's (p, v, a) in D from a joint trajectory (loop closure
// differentiated: s_i.v = (s_i.e_i) thd_i, s_i.a = thdd_i s_i.e_i - |sdot_i|^2 + s_i.e2_i thd_i^2).
Status delta_platform_motion(const DeltaGeometry& g, const Vec3& theta, const Vec3& theta_dot,
                             const Vec3& theta_ddot, Vec3& p_D, Vec3& v_D, Vec3& a_D);
// The same at a pose (delta_pose of theta): J_p^-1 and the joint trig made once.
Status delta_platform_motion(const DeltaGeometry& g, const DeltaPose& pose, const Vec3& theta_dot,
                             const Vec3& theta_ddot, Vec3& v_D, Vec3& a_D);

struct CtfParams {
  ServoParams servo;
  DeltaGeometry geom;
  DeltaInertia inertia;      // the controller's model: the payload is unknown (0)
  Vec3 mount_B;              // D origin in B [m] (QuadParams::delta_mount_B)
  DeltaModel model;          // full by default; lumped, thesis selectable
  bool inertia_cancellation; // eq. 3.10 on/off
  real torque_limit;         // |u_ff| bound per axis [N m]
};

// The built-in ArmReactionModel function (ctx: const CtfParams*): the Delta of
// delta_dynamics.hpp in the variant p.model, torque about the CoM in B.
Status delta_arm_reaction(const void* ctx, const Vec3& theta, const Vec3& theta_dot, const Vec3& theta_ddot,
                          const Vec3& gravity_B, Vec3& torque_B);
// The same with the reaction force on the airframe too (B) [N]. p.inertia is checked
// (invalid_input when validate rejects it).
Status delta_arm_wrench(const CtfParams& p, const Vec3& theta, const Vec3& theta_dot, const Vec3& theta_ddot,
                        const Vec3& gravity_B, Vec3& force_B, Vec3& torque_B);
// The same at a pose of the joint angles (delta_pose): platform motion and dynamics from
// one FK, one J_p^-1 and one sine and cosine per joint.
Status delta_arm_wrench(const CtfParams& p, const DeltaPose& pose, const Vec3& theta_dot, const Vec3& theta_ddot,
                        const Vec3& gravity_B, Vec3& force_B, Vec3& torque_B);

struct CtfState {
  ServoState servo;
  bool primed = false;
};

struct CtfInput {
  Vec3 theta_cmd;   // joint command [rad]
  Vec3 gravity_B;   // gravity in the current body frame [m/s^2]
  Vec3 accel_B;     // measured kinematic acceleration of the airframe, in B [m/s^2]
  Vec3 theta_offset = Vec3::Zero();  // added to the predicted angles (servo feedback) [rad]
};

struct CtfOutput {
  Vec3 torque_ff_B = Vec3::Zero();       // u_ff [N m]
  Vec3 torque_arm_B = Vec3::Zero();      // model reaction T_arm_B [N m]
  Vec3 torque_inertia_B = Vec3::Zero();  // T_I_B [N m]
  Vec3 force_arm_B = Vec3::Zero();       // model reaction force (built-in Delta model only; else 0) [N]
  Vec3 platform_D = Vec3::Zero();        // platform centre of the built-in model, FK of theta (else 0) [m]
  Vec3 theta = Vec3::Zero(), theta_dot = Vec3::Zero(), theta_ddot = Vec3::Zero();  // predicted
  Status status = Status::ok;            // of the arm model
  bool external_model = false;           // an ArmReactionModel given by the caller was used
  bool limited = false;
};

Status validate(const CtfParams& p);
// p as validate(p) accepts it (FlightController checks it at init; the step does not check it
// again: the built-in model's wrench is delta_base_wrench_unchecked).
// external may be empty (fn == nullptr): the built-in Delta model is used. A build with
// DQ_DELTA_ONLY (the firmware) has the built-in model only: a non-empty external gives
// status invalid_input and no feedforward.
// On a model failure u_ff is zero and status says why.
CtfOutput ctf_update(const CtfParams& p, CtfState& s, const ArmReactionModel& external, const CtfInput& in,
                     real dt);
// The same written into o (every field), for a caller that keeps it (no copy per step).
void ctf_update_into(const CtfParams& p, CtfState& s, const ArmReactionModel& external, const CtfInput& in, real dt,
                     CtfOutput& o);

}  // namespace DQ_PRECISION_NS
}  // namespace dq
