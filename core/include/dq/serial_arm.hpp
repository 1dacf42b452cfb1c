// Serial 3-DoF articulated arm for the comparison of Haberfeld 2017, section
// 6.1.4: the Delta's three actuators and reach on a standard arm (base yaw,
// shoulder, elbow), with the shoulder and elbow servos riding on the links.
// Derivations: docs/dynamics.md, "Serial arm".
//
// Frames (all vectors in D). Link 1 turns about +z of D at the D origin by q1;
// link 2 about link 1's y axis at (0, 0, -d1) by q2; link 3 about link 2's y axis
// at (a2, 0, 0) of link 2 by q3; the tool point is (a3, 0, 0) of link 3:
//   R1 = Rz(q1), R2 = R1 Ry(q2), R3 = R2 Ry(q3)
//   tool = R1 [a2 cos q2 + a3 cos(q2+q3), 0, -d1 - a2 sin q2 - a3 sin(q2+q3)]
// q = 0: links horizontal along +x; positive q2, q3 turn the links down.
// The payload is a point mass at the tool point, rigid with link 3.
#pragma once

#include "dq/types.hpp"

namespace dq {
inline namespace DQ_PRECISION_NS {

struct SerialArmParams {
  real shoulder_drop;     // d1 [m]
  real upper_link;        // a2 [m]
  real fore_link;         // a3 [m]
  real link_mass[3];      // [kg], servos riding on the links included
  Vec3 link_com[3];       // CoM in the link's own frame [m]
  Vec3 link_inertia[3];   // principal moments about the CoM along the link axes [kg m^2]
  real payload_mass;      // point mass at the tool point [kg]
};

// invalid_input unless lengths > 0, masses > 0 (payload >= 0), all finite, the
// principal moments positive and obeying the triangle inequality.
Status validate(const SerialArmParams& s);

// Tool-point position in D; all NaN for a non-finite angle (or q2 + q3 overflowing).
Vec3 serial_fk(const SerialArmParams& s, const Vec3& q);

// Inverse kinematics, elbow-up branch (q3 >= 0): q1 = atan2(y, x); on the yaw
// axis (|p_xy| < 1e-9 m) q1 keeps its value in `q` (the caller's hint).
// unreachable when the tool point is out of the links' reach (q unchanged).
Status serial_ik(const SerialArmParams& s, const Vec3& p_D, Vec3& q);

// pdot = J qdot [m/rad]; singular when the planar 2-link part is stretched or folded;
// invalid_input (J NaN) for a non-finite angle or an overflow.
Status serial_jacobian(const SerialArmParams& s, const Vec3& q, Mat3& J);

struct SerialJointMotion {
  Vec3 q, qd, qdd;
};
// Joint angles, rates and accelerations along a tool trajectory (p, v, a) in D.
// Planar decomposition with h = (cos q1, sin q1, 0), n = (-sin q1, cos q1, 0):
//   rho = p.h, q1dot = v.n / rho, rhodot = v.h,
//   q1ddot = (a.n - 2 q1dot rhodot) / rho, rhoddot = a.h + q1dot (v.n)
// and the 2-link rates from its 2x2 Jacobian. On the yaw axis (rho -> 0) the
// yaw rates are taken as 0, which is right only for motion in the arm's plane:
// singular when the out-of-plane velocity or acceleration is not ~0 there.
// q carries the yaw hint in (see serial_ik).
Status serial_joint_motion(const SerialArmParams& s, const Vec3& p_D, const Vec3& v_D, const Vec3& a_D,
                           SerialJointMotion& out);

struct SerialDynamics {
  Vec3 tau;       // joint torques [N m]
  Vec3 force_D;   // force of the arm on the base, D axes [N] (weight included)
  Vec3 torque_D;  // torque of the arm on the base about the D origin [N m]
};

// Recursive Newton-Euler inverse dynamics (Luh, Walker and Paul 1980) with the
// base acceleration -g_D standing in for gravity:
//   forward:  w_k = w_{k-1} + z_k qd_k,  wd_k = wd_{k-1} + z_k qdd_k + w_{k-1} x z_k qd_k
//             a_k = a_{k-1} + wd_{k-1} x d_k + w_{k-1} x (w_{k-1} x d_k),  a_0 = -g
//             a_ck = a_k + wd_k x r_ck + w_k x (w_k x r_ck)
//   backward: f_k = m_k a_ck + f_{k+1}
//             n_k = I_k wd_k + w_k x I_k w_k + r_ck x m_k a_ck + n_{k+1} + d_{k+1} x f_{k+1}
//             tau_k = z_k . n_k
// f_1, n_1 are what the base exerts on link 1 (bearing plus yaw stator); the arm
// exerts force_D = -f_1, torque_D = -n_1 (n_1 is about the origin, o_1 = 0).
Status serial_inverse_dynamics(const SerialArmParams& s, const Vec3& q, const Vec3& qd, const Vec3& qdd,
                               const Vec3& gravity_D, SerialDynamics& out);

// Inertia cancellation, the analogue of eq. 3.10: tau_I = J^T m_payload a_D,
// a_D = R_WB^T a_W.
Status serial_inertia_cancellation(const SerialArmParams& s, const Vec3& q, const Vec3& a_W, const Mat3& R_WB,
                                   Vec3& tau_I);

// ArmReactionModel adapter (ctf.hpp) for the serial arm: the CTF's reaction
// torque on the airframe about its CoM, in B, from the RNEA above. D axes are
// parallel to B, so gravity_B is gravity in D; the wrench about the D origin
// moves to the CoM as for the Delta (delta_wrench_to_body):
//   torque_B = torque_D + mount_B x force_D
// Plug in with  ArmReactionModel{serial_arm_reaction, &ctx}  (ctx outlives the
// controller). theta = (q1, q2, q3). The controller's model: payload_mass as
// the caller sets it (0 when the payload is unknown). The CTF's inertia
// cancellation (eq. 3.10) is the Delta's: switch it off with this model.
struct SerialArmReactionContext {
  SerialArmParams arm;
  Vec3 mount_B;  // D origin in B [m]
};
Status serial_arm_reaction(const void* ctx, const Vec3& theta, const Vec3& theta_dot, const Vec3& theta_ddot,
                           const Vec3& gravity_B, Vec3& torque_B);

}  // namespace DQ_PRECISION_NS
}  // namespace dq
