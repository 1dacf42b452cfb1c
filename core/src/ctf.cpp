#include "dq/ctf.hpp"

#include <Eigen/LU>
#include <cmath>

namespace dq {
inline namespace DQ_PRECISION_NS {

namespace {
// Hinge axis of arm i: h_i = (-sin phi_i, cos phi_i, 0); +theta turns the upper arm down about it.
inline Vec3 hinge_axis(int i) { return Vec3(-kDeltaSin[i], kDeltaCos[i], 0); }
// d elbow_i / d theta_i = Rz(phi_i) [-L sin th, 0, -L cos th]
inline Vec3 elbow_d(const DeltaGeometry& g, int i, real th) {
  return Vec3(-g.upper_arm * std::sin(th) * kDeltaCos[i], -g.upper_arm * std::sin(th) * kDeltaSin[i],
              -g.upper_arm * std::cos(th));
}
inline Vec3 elbow_dd(const DeltaGeometry& g, int i, real th) {
  return Vec3(-g.upper_arm * std::cos(th) * kDeltaCos[i], -g.upper_arm * std::cos(th) * kDeltaSin[i],
              g.upper_arm * std::sin(th));
}
}  // namespace

Status validate(const DeltaThesisModel& m) {
  if (validate(m.geom) != Status::ok) return Status::invalid_input;
  const real v[] = {m.m1, m.l1c, m.I1, m.m2, m.m_p};
  for (real x : v)
    if (!std::isfinite(x) || x < 0) return Status::invalid_input;
  return Status::ok;
}

Status delta_thesis_joint_torques(const DeltaThesisModel& m, const Vec3& th, const Vec3& thd, const Vec3& thdd,
                                  const Vec3& g_D, Vec3& tau) {
  tau.setConstant(std::numeric_limits<real>::quiet_NaN());
  if (!th.allFinite() || !thd.allFinite() || !thdd.allFinite() || !g_D.allFinite()) return Status::invalid_input;
  const DeltaGeometry& g = m.geom;
  Vec3 p;
  const Status st = delta_fk(g, th, p, false);
  if (st != Status::ok) return st;
  // s_i = p + Rz(phi_i)[r,0,0] - elbow_i, e_i = d elbow_i / d theta_i
  Mat3 S;  // rows s_i^T
  Vec3 se, rhs_v;
  Vec3 e[3];
  for (int i = 0; i < 3; ++i) {
    const Vec3 s = p + Vec3(g.platform_radius * kDeltaCos[i], g.platform_radius * kDeltaSin[i], 0) -
                   delta_elbow(g, i, th[i]);
    S.row(i) = s.transpose();
    e[i] = elbow_d(g, i, th[i]);
    se[i] = s.dot(e[i]);
  }
  Eigen::PartialPivLU<Mat3> lu(S);
  if (!(std::abs(S.determinant()) > real(1e-9) * std::pow(g.lower_arm, real(3)))) return Status::singular;
  // velocity: s_i.v = (s_i.e_i) thd_i
  const Vec3 v = lu.solve(se.cwiseProduct(thd));
  // acceleration: s_i.a = thdd_i (s_i.e_i) - |v - e_i thd_i|^2 + (s_i.e2_i) thd_i^2
  for (int i = 0; i < 3; ++i) {
    const Vec3 sd = v - e[i] * thd[i];
    rhs_v[i] = thdd[i] * se[i] - sd.squaredNorm() + S.row(i).dot(elbow_dd(g, i, th[i])) * thd[i] * thd[i];
  }
  const Vec3 a = lu.solve(rhs_v);
  // sum_i 2 lambda_i s_i = m_P (a - g)   (eq. 3.8 re-derived)
  const real mP = m.m_p + 3 * m.m2;
  const Vec3 lambda = (2 * S.transpose()).partialPivLu().solve(mP * (a - g_D));
  for (int i = 0; i < 3; ++i) {
    // upper-arm CoM derivative: d c_i / d theta_i = (l1c / L) e_i
    const Vec3 dc = e[i] * (m.l1c / g.upper_arm);
    // tau_i = (I1 + m2 L^2) thdd_i - g.(m1 dc_i + m2 e_i) + 2 lambda_i s_i.e_i   (eq. 3.7 re-derived)
    tau[i] = (m.I1 + m.m2 * g.upper_arm * g.upper_arm) * thdd[i] - g_D.dot(m.m1 * dc + m.m2 * e[i]) +
             2 * lambda[i] * se[i];
  }
  return Status::ok;
}

Vec3 delta_joint_torque_reaction(const Vec3& tau) {
  // eq. 3.9: the servo torque tau_i h_i on arm i reacts as -tau_i h_i on the base
  Vec3 T = Vec3::Zero();
  for (int i = 0; i < 3; ++i) T -= tau[i] * hinge_axis(i);
  return T;
}

Status delta_thesis_reaction(const void* ctx, const Vec3& th, const Vec3& thd, const Vec3& thdd, const Vec3& g_B,
                             Vec3& torque_B) {
  const auto& m = *static_cast<const DeltaThesisModel*>(ctx);
  Vec3 tau;
  const Status st = delta_thesis_joint_torques(m, th, thd, thdd, g_B, tau);  // D axes parallel to B
  torque_B = st == Status::ok ? delta_joint_torque_reaction(tau) : Vec3::Zero();
  return st;
}

Status validate(const CtfParams& p) {
  if (validate(p.servo) != Status::ok || validate(p.thesis) != Status::ok) return Status::invalid_input;
  if (!std::isfinite(p.torque_limit) || !(p.torque_limit > 0)) return Status::invalid_input;
  return Status::ok;
}

CtfOutput ctf_update(const CtfParams& p, CtfState& s, const ArmReactionModel& full_model, const CtfInput& in,
                     real dt) {
  CtfOutput o;
  if (!s.primed) {
    s.servo.theta = in.theta_cmd;
    s.primed = true;
  }
  // 4.4 step 2: theta, theta_dot, theta_ddot from the actuator model
  const ServoOutput sv = servo_update(p.servo, s.servo, in.theta_cmd, dt);
  o.theta = sv.theta;
  o.theta_dot = sv.theta_dot;
  o.theta_ddot = sv.theta_ddot;
  // 4.4 step 3: the arm's reaction torque, gravity in the current body frame
  ArmReactionModel model = full_model;
  if (p.model == CtfModelKind::thesis || model.fn == nullptr) {
    o.model_fallback = p.model == CtfModelKind::full;
    model.fn = &delta_thesis_reaction;
    model.ctx = &p.thesis;
  }
  o.status = model.fn(model.ctx, o.theta, o.theta_dot, o.theta_ddot, in.gravity_B, o.torque_arm_B);
  if (o.status != Status::ok || !o.torque_arm_B.allFinite()) {
    if (o.status == Status::ok) o.status = Status::invalid_input;
    o.torque_arm_B.setZero();
    return o;
  }
  // eq. 3.10: tau_I = m_P J^T a_D (the platform kept with the airframe), reacting as eq. 3.9
  if (p.inertia_cancellation && in.accel_B.allFinite()) {
    Mat3 J;
    Vec3 pD;
    if (delta_fk(p.thesis.geom, o.theta, pD, false) == Status::ok &&
        delta_jacobian(p.thesis.geom, o.theta, pD, J) == Status::ok) {
      const real mP = p.thesis.m_p + 3 * p.thesis.m2;
      o.torque_inertia_B = delta_joint_torque_reaction(mP * J.transpose() * in.accel_B);
    }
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
  return o;
}

}  // namespace DQ_PRECISION_NS
}  // namespace dq
