// Serial 3-DoF arm (Haberfeld 2017, section 6.1.4 comparison): kinematics and
// recursive Newton-Euler inverse dynamics. See serial_arm.hpp.
#include "dq/serial_arm.hpp"

#include <Eigen/Geometry>
#include <Eigen/LU>
#include <cmath>
#include <limits>

namespace dq {
inline namespace DQ_PRECISION_NS {

namespace {

const real kNaN = std::numeric_limits<real>::quiet_NaN();
const real kOnAxis = real(1e-9);  // |p_xy| below this: on the yaw axis [m]

Mat3 rot_z(real a) {
  const real c = std::cos(a), s = std::sin(a);
  Mat3 R;
  R << c, -s, 0, s, c, 0, 0, 0, 1;
  return R;
}

Mat3 rot_y(real a) {
  const real c = std::cos(a), s = std::sin(a);
  Mat3 R;
  R << c, 0, s, 0, 1, 0, -s, 0, c;
  return R;
}

// Tool-point reach below the shoulder: horizontal X = rho, downward Z.
inline void planar(const SerialArmParams& s, real q2, real q3, real& X, real& Z) {
  X = s.upper_link * std::cos(q2) + s.fore_link * std::cos(q2 + q3);
  Z = s.upper_link * std::sin(q2) + s.fore_link * std::sin(q2 + q3);
}

// 2x2 Jacobian of (X, Z) with respect to (q2, q3).
inline void planar_jacobian(const SerialArmParams& s, real q2, real q3, real J[2][2]) {
  const real s2 = std::sin(q2), c2 = std::cos(q2), s23 = std::sin(q2 + q3), c23 = std::cos(q2 + q3);
  J[0][0] = -s.upper_link * s2 - s.fore_link * s23;
  J[0][1] = -s.fore_link * s23;
  J[1][0] = s.upper_link * c2 + s.fore_link * c23;
  J[1][1] = s.fore_link * c23;
}

inline real singular_tol(const SerialArmParams& s) { return std::sqrt(kEps) * s.upper_link * s.fore_link; }

}  // namespace

DQ_COLD Status validate(const SerialArmParams& s) {
  const real len[3] = {s.shoulder_drop, s.upper_link, s.fore_link};
  for (real v : len) {
    if (!std::isfinite(v) || !(v > 0)) return Status::invalid_input;
  }
  if (!std::isfinite(s.payload_mass) || s.payload_mass < 0) return Status::invalid_input;
  for (int k = 0; k < 3; ++k) {
    if (!std::isfinite(s.link_mass[k]) || !(s.link_mass[k] > 0)) return Status::invalid_input;
    if (!s.link_com[k].allFinite() || !s.link_inertia[k].allFinite()) return Status::invalid_input;
    const Vec3& I = s.link_inertia[k];
    if (!(I.minCoeff() > 0)) return Status::invalid_input;
    if (I[0] + I[1] < I[2] || I[1] + I[2] < I[0] || I[0] + I[2] < I[1]) return Status::invalid_input;
  }
  return Status::ok;
}

Vec3 serial_fk(const SerialArmParams& s, const Vec3& q) {
  real X, Z;
  planar(s, q[1], q[2], X, Z);
  const Vec3 p(std::cos(q[0]) * X, std::sin(q[0]) * X, -s.shoulder_drop - Z);
  // a non-finite angle (or q2 + q3 overflowing) gives no point: the whole row is NaN
  return p.allFinite() ? p : Vec3::Constant(std::numeric_limits<real>::quiet_NaN());
}

Status serial_ik(const SerialArmParams& s, const Vec3& p_D, Vec3& q) {
  if (!p_D.allFinite() || validate(s) != Status::ok) return Status::invalid_input;
  const real rxy = std::hypot(p_D.x(), p_D.y());
  const real q1 = rxy > kOnAxis ? std::atan2(p_D.y(), p_D.x()) : (std::isfinite(q[0]) ? q[0] : real(0));
  const real X = std::cos(q1) * p_D.x() + std::sin(q1) * p_D.y();  // signed reach in the arm's plane
  const real Z = -s.shoulder_drop - p_D.z();
  const real a2 = s.upper_link, a3 = s.fore_link;
  // law of cosines: X^2 + Z^2 = a2^2 + a3^2 + 2 a2 a3 cos q3
  const real c3 = (X * X + Z * Z - a2 * a2 - a3 * a3) / (2 * a2 * a3);
  if (!(c3 >= -1 && c3 <= 1)) return Status::unreachable;
  const real q3 = std::acos(c3);  // elbow-up: q3 >= 0
  const real q2 = std::atan2(Z, X) - std::atan2(a3 * std::sin(q3), a2 + a3 * c3);
  q = Vec3(q1, q2, q3);
  return Status::ok;
}

Status serial_jacobian(const SerialArmParams& s, const Vec3& q, Mat3& J) {
  if (!q.allFinite()) {
    J.setConstant(std::numeric_limits<real>::quiet_NaN());
    return Status::invalid_input;
  }
  real X, Z, P[2][2];
  planar(s, q[1], q[2], X, Z);
  planar_jacobian(s, q[1], q[2], P);
  const real c1 = std::cos(q[0]), s1 = std::sin(q[0]);
  // p = (c1 X, s1 X, -d1 - Z)
  J << -s1 * X, c1 * P[0][0], c1 * P[0][1],
        c1 * X, s1 * P[0][0], s1 * P[0][1],
        0, -P[1][0], -P[1][1];
  if (!J.allFinite()) {  // q2 + q3 overflowed
    J.setConstant(std::numeric_limits<real>::quiet_NaN());
    return Status::invalid_input;
  }
  if (!(std::fabs(P[0][0] * P[1][1] - P[0][1] * P[1][0]) > singular_tol(s))) return Status::singular;
  return Status::ok;
}

Status serial_joint_motion(const SerialArmParams& s, const Vec3& p_D, const Vec3& v_D, const Vec3& a_D,
                           SerialJointMotion& out) {
  if (!v_D.allFinite() || !a_D.allFinite()) {
    out.q.setConstant(kNaN);
    out.qd.setConstant(kNaN);
    out.qdd.setConstant(kNaN);
    return Status::invalid_input;
  }
  const Status st = serial_ik(s, p_D, out.q);
  if (st != Status::ok) {
    out.q.setConstant(kNaN);
    out.qd.setConstant(kNaN);
    out.qdd.setConstant(kNaN);
    return st;
  }
  const real c1 = std::cos(out.q[0]), s1 = std::sin(out.q[0]);
  const Vec3 h(c1, s1, 0), n(-s1, c1, 0);
  const real rho = p_D.dot(h);
  const real vn = v_D.dot(n), an = a_D.dot(n);
  real q1d = 0, q1dd = 0;
  const real tiny = std::sqrt(kEps);
  if (std::fabs(rho) > kOnAxis) {
    q1d = vn / rho;
    q1dd = (an - 2 * q1d * v_D.dot(h)) / rho;
  } else if (std::fabs(vn) > tiny || std::fabs(an) > tiny) {
    out.qd.setConstant(kNaN);
    out.qdd.setConstant(kNaN);
    return Status::singular;
  }
  // planar reach X = rho and its depth below the shoulder Z = -d1 - z
  const real Xd = v_D.dot(h);
  const real Xdd = a_D.dot(h) + q1d * vn;
  const real Zd = -v_D.z(), Zdd = -a_D.z();
  real P[2][2];
  planar_jacobian(s, out.q[1], out.q[2], P);
  const real det = P[0][0] * P[1][1] - P[0][1] * P[1][0];
  if (!(std::fabs(det) > singular_tol(s))) {
    out.qd.setConstant(kNaN);
    out.qdd.setConstant(kNaN);
    return Status::singular;
  }
  auto solve2 = [&](real bx, real bz, real& x2, real& x3) {
    x2 = (P[1][1] * bx - P[0][1] * bz) / det;
    x3 = (-P[1][0] * bx + P[0][0] * bz) / det;
  };
  real q2d, q3d;
  solve2(Xd, Zd, q2d, q3d);
  // second derivatives: [Xdd, Zdd] = P qdd + [-a2 c2 q2d^2 - a3 c23 q23d^2, -a2 s2 q2d^2 - a3 s23 q23d^2]
  const real q2 = out.q[1], q23 = out.q[1] + out.q[2], q23d = q2d + q3d;
  const real bx = Xdd + s.upper_link * std::cos(q2) * q2d * q2d + s.fore_link * std::cos(q23) * q23d * q23d;
  const real bz = Zdd + s.upper_link * std::sin(q2) * q2d * q2d + s.fore_link * std::sin(q23) * q23d * q23d;
  real q2dd, q3dd;
  solve2(bx, bz, q2dd, q3dd);
  out.qd = Vec3(q1d, q2d, q3d);
  out.qdd = Vec3(q1dd, q2dd, q3dd);
  return Status::ok;
}

Status serial_inverse_dynamics(const SerialArmParams& s, const Vec3& q, const Vec3& qd, const Vec3& qdd,
                               const Vec3& gravity_D, SerialDynamics& out) {
  if (!q.allFinite() || !qd.allFinite() || !qdd.allFinite() || !gravity_D.allFinite() ||
      validate(s) != Status::ok) {
    out.tau.setConstant(kNaN);
    out.force_D.setConstant(kNaN);
    out.torque_D.setConstant(kNaN);
    return Status::invalid_input;
  }
  // link frames and joint origins in D
  Mat3 R[3];
  R[0] = rot_z(q[0]);
  R[1] = R[0] * rot_y(q[1]);
  R[2] = R[1] * rot_y(q[2]);
  Vec3 o[3];
  o[0] = Vec3::Zero();
  o[1] = o[0] + R[0] * Vec3(0, 0, -s.shoulder_drop);
  o[2] = o[1] + R[1] * Vec3(s.upper_link, 0, 0);
  const Vec3 z[3] = {R[0].col(2), R[0].col(1), R[1].col(1)};
  const Vec3 tool = o[2] + R[2] * Vec3(s.fore_link, 0, 0);
  // forward recursion (a_0 = -g puts the weight into every body's inertial force)
  Vec3 w[3], wd[3], a[3], ac[3];
  Vec3 w_prev = Vec3::Zero(), wd_prev = Vec3::Zero(), a_prev = -gravity_D, o_prev = Vec3::Zero();
  for (int k = 0; k < 3; ++k) {
    const Vec3 d = o[k] - o_prev;
    a[k] = a_prev + wd_prev.cross(d) + w_prev.cross(w_prev.cross(d));
    w[k] = w_prev + z[k] * qd[k];
    wd[k] = wd_prev + z[k] * qdd[k] + w_prev.cross(z[k] * qd[k]);
    const Vec3 rc = R[k] * s.link_com[k];
    ac[k] = a[k] + wd[k].cross(rc) + w[k].cross(w[k].cross(rc));
    w_prev = w[k];
    wd_prev = wd[k];
    a_prev = a[k];
    o_prev = o[k];
  }
  const Vec3 rt = tool - o[2];
  const Vec3 a_tool = a[2] + wd[2].cross(rt) + w[2].cross(w[2].cross(rt));
  // backward recursion: wrench of link k-1 on link k about o_k
  Vec3 f_next = Vec3::Zero(), n_next = Vec3::Zero(), o_next = Vec3::Zero();
  for (int k = 2; k >= 0; --k) {
    const Mat3 I = R[k] * s.link_inertia[k].asDiagonal() * R[k].transpose();
    const Vec3 rc = R[k] * s.link_com[k];
    const Vec3 F = s.link_mass[k] * ac[k];
    Vec3 f = F + f_next;
    Vec3 n = I * wd[k] + w[k].cross(I * w[k]) + rc.cross(F) + n_next + (o_next - o[k]).cross(f_next);
    if (k == 2) {  // payload point mass at the tool point
      const Vec3 Fp = s.payload_mass * a_tool;
      f += Fp;
      n += rt.cross(Fp);
    }
    out.tau[k] = z[k].dot(n);
    f_next = f;
    n_next = n;
    o_next = o[k];
  }
  out.force_D = -f_next;
  out.torque_D = -n_next;  // about o_1 = D origin
  return Status::ok;
}

Status serial_inertia_cancellation(const SerialArmParams& s, const Vec3& q, const Vec3& a_W, const Mat3& R_WB,
                                   Vec3& tau_I) {
  if (!q.allFinite() || !a_W.allFinite() || !R_WB.allFinite() || validate(s) != Status::ok) {
    tau_I.setConstant(kNaN);
    return Status::invalid_input;
  }
  Mat3 J;
  const Status st = serial_jacobian(s, q, J);
  // analogue of eq. 3.10: tau_I = J^T F_I, F_I = m_payload a_D
  tau_I = J.transpose() * (s.payload_mass * (R_WB.transpose() * a_W));
  return st;
}

Status serial_arm_reaction(const void* ctx, const Vec3& theta, const Vec3& theta_dot, const Vec3& theta_ddot,
                           const Vec3& gravity_B, Vec3& torque_B) {
  if (ctx == nullptr) return Status::invalid_input;
  const SerialArmReactionContext& c = *static_cast<const SerialArmReactionContext*>(ctx);
  SerialDynamics dyn;
  const Status st = serial_inverse_dynamics(c.arm, theta, theta_dot, theta_ddot, gravity_B, dyn);
  if (st != Status::ok) return st;
  // torque_B = torque_D + r_BD x force_D (the arm's wrench about D moved to the CoM)
  torque_B = dyn.torque_D + c.mount_B.cross(dyn.force_D);
  return Status::ok;
}

}  // namespace DQ_PRECISION_NS
}  // namespace dq
