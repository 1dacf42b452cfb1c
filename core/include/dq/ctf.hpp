// Computed-torque feedforward, CTF (Haberfeld 2017, 3.3 and 4.4).
//
// From the commanded joint trajectory the servo model (servo_model.hpp)
// predicts theta, theta_dot, theta_ddot (4.4 step 2); an arm model gives the
// reaction torque the arm exerts on the airframe about its CoM, in B, with
// gravity in the current body frame (4.4 steps 3-4); the inertia-cancellation
// term (eq. 3.10) adds the joint torques that keep the platform moving with
// the accelerating airframe, tau_I = m_P J^T a_D, whose reaction on the base
// is -sum_i tau_I,i h_i (eq. 3.9 projection, h_i the hinge axis of arm i).
// The feedforward body torque cancels both:
//   u_ff = -(T_arm_B + T_I_B)
//
// The arm model is a plug-in point, ArmReactionModel: any arm (the Delta's
// full multibody model, the thesis' simplified one below, a serial arm's own
// model) is a function pointer with a context. The thesis' simplified model
// (eq. 3.7-3.9, re-derived in the frame of delta_kinematics.hpp) is built in:
// lumped masses (upper arm m1, CoM at l1c, inertia I1 about the hinge; half
// of each lower link, m2, at the elbow and the other half with the platform),
// Lagrange multipliers from the platform's equation, joint torques
//   tau_i = (I1 + m2 L^2) thdd_i - g.(m1 dc_i/dth_i + m2 de_i/dth_i) + 2 lambda_i s_i.e_i
//   sum_i 2 lambda_i s_i = m_P (p_dd - g),  m_P = m_p + 3 m2
// and their reaction on the base projected on the body axes, -sum tau_i h_i.
// Like the thesis it ignores the moment of the hinge forces about the CoM, so
// it is not the full reaction wrench (the dynamics issue's model is).
#pragma once

#include "dq/delta_kinematics.hpp"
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

// Lumped-mass model of eq. 3.7-3.8 (thesis table 3.1).
struct DeltaThesisModel {
  DeltaGeometry geom;
  real m1;    // upper arm mass [kg]
  real l1c;   // hinge to upper-arm CoM [m]
  real I1;    // upper-arm inertia about the hinge [kg m^2]
  real m2;    // half the mass of one lower link (parallelogram) [kg]
  real m_p;   // platform + tool (+ known payload) [kg]
};

Status validate(const DeltaThesisModel& m);

// Joint torques of eq. 3.7 (tau_i on upper arm i) for a joint trajectory.
Status delta_thesis_joint_torques(const DeltaThesisModel& m, const Vec3& theta, const Vec3& theta_dot,
                                  const Vec3& theta_ddot, const Vec3& gravity_D, Vec3& tau);
// Reaction of joint torques on the base, eq. 3.9: -sum tau_i h_i (in D = B axes).
Vec3 delta_joint_torque_reaction(const Vec3& tau);
// The ArmReactionModel function of the thesis model (ctx: const DeltaThesisModel*).
Status delta_thesis_reaction(const void* ctx, const Vec3& theta, const Vec3& theta_dot, const Vec3& theta_ddot,
                             const Vec3& gravity_B, Vec3& torque_B);

enum class CtfModelKind : std::uint8_t { full = 0, thesis = 1 };

struct CtfParams {
  ServoParams servo;
  DeltaThesisModel thesis;   // also gives m_P and the geometry for eq. 3.10
  CtfModelKind model;        // full (the plug-in) by default; thesis selectable
  bool inertia_cancellation; // eq. 3.10 on/off
  real torque_limit;         // |u_ff| bound per axis [N m]
};

struct CtfState {
  ServoState servo;
  bool primed = false;
};

struct CtfInput {
  Vec3 theta_cmd;   // joint command [rad]
  Vec3 gravity_B;   // gravity in the current body frame [m/s^2]
  Vec3 accel_B;     // measured kinematic acceleration of the airframe, in B [m/s^2]
};

struct CtfOutput {
  Vec3 torque_ff_B = Vec3::Zero();       // u_ff [N m]
  Vec3 torque_arm_B = Vec3::Zero();      // model reaction T_arm_B [N m]
  Vec3 torque_inertia_B = Vec3::Zero();  // T_I_B [N m]
  Vec3 theta = Vec3::Zero(), theta_dot = Vec3::Zero(), theta_ddot = Vec3::Zero();  // predicted
  Status status = Status::ok;            // of the arm model
  bool model_fallback = false;           // full requested but no model given: thesis used
  bool limited = false;
};

Status validate(const CtfParams& p);
// full_model may be empty (fn == nullptr): the thesis model is used and
// model_fallback raised. On a model failure u_ff is zero and status says why.
CtfOutput ctf_update(const CtfParams& p, CtfState& s, const ArmReactionModel& full_model, const CtfInput& in,
                     real dt);

}  // namespace DQ_PRECISION_NS
}  // namespace dq
