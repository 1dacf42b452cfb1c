#include "dq/ctf.hpp"

#include <Eigen/Geometry>
#include <Eigen/LU>
#include <cmath>

namespace dq {
inline namespace DQ_PRECISION_NS {

namespace {
// Hinge axis of arm i: h_i = (-sin phi_i, cos phi_i, 0); +theta turns the upper arm down about it.
inline Vec3 hinge_axis(int i) { return Vec3(-kDeltaSin[i], kDeltaCos[i], 0); }
// d elbow_i / d theta_i = Rz(phi_i) [-L sin th, 0, -L cos th]  (c, s: cos th, sin th)
inline Vec3 elbow_d(const DeltaGeometry& g, int i, real c, real s) {
  return Vec3(-g.upper_arm * s * kDeltaCos[i], -g.upper_arm * s * kDeltaSin[i], -g.upper_arm * c);
}
inline Vec3 elbow_dd(const DeltaGeometry& g, int i, real c, real s) {
  return Vec3(-g.upper_arm * c * kDeltaCos[i], -g.upper_arm * c * kDeltaSin[i], g.upper_arm * s);
}
}  // namespace

Status delta_platform_motion(const DeltaGeometry& g, const Vec3& th, const Vec3& thd, const Vec3& thdd, Vec3& p,
                             Vec3& v, Vec3& a) {
  if (!th.allFinite() || !thd.allFinite() || !thdd.allFinite()) return Status::invalid_input;
  DeltaPose pose;
  const Status st = delta_pose(g, th, pose);
  if (st != Status::ok) return st;
  p = pose.p_D;
  return delta_platform_motion(g, pose, thd, thdd, v, a);
}

Status delta_platform_motion(const DeltaGeometry& g, const DeltaPose& pose, const Vec3& thd, const Vec3& thdd,
                             Vec3& v, Vec3& a) {
  if (!thd.allFinite() || !thdd.allFinite()) return Status::invalid_input;
  if (!(std::abs(pose.det_Jp) > real(1e-9) * g.lower_arm * g.lower_arm * g.lower_arm)) return Status::singular;
  // s_i = p + Rz(phi_i)[r,0,0] - elbow_i (rows of J_p), s_i.e_i = J_q_i, e_i = d elbow_i / d theta_i
  const Mat3& S = pose.parts.Jp;
  const Vec3& se = pose.parts.Jq;
  // s_i.v = (s_i.e_i) thd_i
  v = pose.Jp_inv * se.cwiseProduct(thd);
  // s_i.a = thdd_i (s_i.e_i) - |v - e_i thd_i|^2 + (s_i.e2_i) thd_i^2
  Vec3 rhs;
  for (int i = 0; i < 3; ++i) {
    const real c = pose.cos_theta[i], s = pose.sin_theta[i];
    const Vec3 sd = v - elbow_d(g, i, c, s) * thd[i];
    rhs[i] = thdd[i] * se[i] - sd.squaredNorm() + S.row(i).dot(elbow_dd(g, i, c, s)) * thd[i] * thd[i];
  }
  a = pose.Jp_inv * rhs;
  return Status::ok;
}

Status delta_arm_reaction(const void* ctx, const Vec3& th, const Vec3& thd, const Vec3& thdd, const Vec3& g_B,
                          Vec3& torque_B) {
  Vec3 force_B;
  return delta_arm_wrench(*static_cast<const CtfParams*>(ctx), th, thd, thdd, g_B, force_B, torque_B);
}

Status delta_arm_wrench(const CtfParams& p, const Vec3& th, const Vec3& thd, const Vec3& thdd, const Vec3& g_B,
                        Vec3& force_B, Vec3& torque_B) {
  torque_B.setZero();
  force_B.setZero();
  if (!th.allFinite() || !thd.allFinite() || !thdd.allFinite()) return Status::invalid_input;
  DeltaPose pose;
  const Status st = delta_pose(p.geom, th, pose);
  if (st != Status::ok) return st;
  return delta_arm_wrench(p, pose, thd, thdd, g_B, force_B, torque_B);
}

namespace {
// delta_arm_wrench at a pose; checked: the inertia and the inputs checked by delta_base_wrench
// (else p.inertia passed validate, as the CTF's parameters have)
template <bool checked>
Status arm_wrench_at(const CtfParams& p, const DeltaPose& pose, const Vec3& thd, const Vec3& thdd, const Vec3& g_B,
                     Vec3& force_B, Vec3& torque_B) {
  torque_B.setZero();
  force_B.setZero();
  Vec3 vD, aD;
  Status st = delta_platform_motion(p.geom, pose, thd, thdd, vD, aD);
  if (st != Status::ok) return st;
  // the wrench by momentum (delta_dynamics' force_D and torque_D); D axes parallel to B:
  // gravity_D = gravity_B
  Vec3 fD, tD;
  if constexpr (checked)
    st = delta_base_wrench(p.geom, p.inertia, pose, thd, thdd, aD, g_B, p.model, fD, tD);
  else
    st = delta_base_wrench_unchecked(p.geom, p.inertia, pose, thd, thdd, aD, g_B, p.model, fD, tD);
  if (st != Status::ok) return st;
  // delta_wrench_to_body, inline: torque_B = torque_D + r_BD x force_D
  force_B = fD;
  torque_B = tD + p.mount_B.cross(fD);
  return Status::ok;
}
}  // namespace

Status delta_arm_wrench(const CtfParams& p, const DeltaPose& pose, const Vec3& thd, const Vec3& thdd,
                        const Vec3& g_B, Vec3& force_B, Vec3& torque_B) {
  return arm_wrench_at<true>(p, pose, thd, thdd, g_B, force_B, torque_B);
}

DQ_COLD Status validate(const CtfParams& p) {
  if (validate(p.servo) != Status::ok || validate(p.geom) != Status::ok || validate(p.inertia) != Status::ok)
    return Status::invalid_input;
  if (!p.mount_B.allFinite()) return Status::invalid_input;
  if (!std::isfinite(p.torque_limit) || !(p.torque_limit > 0)) return Status::invalid_input;
  return Status::ok;
}

CtfOutput ctf_update(const CtfParams& p, CtfState& s, const ArmReactionModel& external, const CtfInput& in,
                     real dt) {
  CtfOutput o;
  ctf_update_into(p, s, external, in, dt, o);
  return o;
}

void ctf_update_into(const CtfParams& p, CtfState& s, const ArmReactionModel& external, const CtfInput& in, real dt,
                     CtfOutput& o) {
  // the fields not always written below (theta, its rates, status and external_model are)
  o.torque_ff_B.setZero();
  o.torque_arm_B.setZero();
  o.torque_inertia_B.setZero();
  o.force_arm_B.setZero();
  o.platform_D.setZero();
  o.limited = false;
  if (!s.primed) {
    s.servo.theta = in.theta_cmd;
    s.primed = true;
  }
  // 4.4 step 2: theta, theta_dot, theta_ddot from the actuator model
  const ServoOutput sv = servo_update(p.servo, s.servo, in.theta_cmd, dt);
  o.theta = sv.theta + (in.theta_offset.allFinite() ? in.theta_offset : Vec3(Vec3::Zero()));
  o.theta_dot = sv.theta_dot;
  o.theta_ddot = sv.theta_ddot;
  // 4.4 step 3: the arm's reaction torque, gravity in the current body frame
#if defined(DQ_DELTA_ONLY)
  // the built-in Delta only: an external model is refused (status invalid_input, no feedforward)
  constexpr bool ext = false;
  if (external.fn != nullptr) {
    o.external_model = false;
    o.status = Status::invalid_input;
    return;
  }
#else
  const bool ext = external.fn != nullptr;
#endif
  o.external_model = ext;
  // the built-in model: the joint angles' pose (FK, J_p^-1, one sine and cosine each) made
  // once for the platform motion, the dynamics and the inertia cancellation below
  DeltaPose pose;
  if (ext) {
    o.status = external.fn(external.ctx, o.theta, o.theta_dot, o.theta_ddot, in.gravity_B, o.torque_arm_B);
  } else {
    o.status = delta_pose(p.geom, o.theta, pose);
    if (o.status == Status::ok)
      // p.inertia passed validate(CtfParams): not checked again
      o.status = arm_wrench_at<false>(p, pose, o.theta_dot, o.theta_ddot, in.gravity_B, o.force_arm_B, o.torque_arm_B);
    if (o.status == Status::ok) o.platform_D = pose.p_D;
  }
  if (o.status != Status::ok || !o.torque_arm_B.allFinite()) {
    if (o.status == Status::ok) o.status = Status::invalid_input;
    o.torque_arm_B.setZero();
    o.force_arm_B.setZero();
    o.platform_D.setZero();
    return;
  }
  // eq. 3.10: tau_I = (m_p + m_payload) J^T a_D (the platform kept with the airframe),
  // reacting on the base as -sum_i tau_I,i u_i (eq. 3.9)
  if (p.inertia_cancellation && in.accel_B.allFinite()) {
    Vec3 pD, tauI;
    const bool ok = ext
                        ? delta_fk(p.geom, o.theta, pD, false) == Status::ok &&
                              delta_inertia_cancellation(p.geom, p.inertia, pD, in.accel_B, Mat3::Identity(), tauI,
                                                         false) == Status::ok
                        : delta_inertia_cancellation_unchecked(p.inertia, pose, in.accel_B, tauI) == Status::ok;
    if (ok)
      for (int i = 0; i < 3; ++i) o.torque_inertia_B -= tauI[i] * hinge_axis(i);
  }
  // u_ff = -(T_arm + T_I)
  Vec3 u = -(o.torque_arm_B + o.torque_inertia_B);
  for (int i = 0; i < 3; ++i) {
    if (std::abs(u[i]) > p.torque_limit) {
      u[i] = std::copysign(p.torque_limit, u[i]);
      o.limited = true;
    }
  }
  o.torque_ff_B = u;
}

}  // namespace DQ_PRECISION_NS
}  // namespace dq
