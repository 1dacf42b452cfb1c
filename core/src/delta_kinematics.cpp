// Delta kinematics (Haberfeld 2017, section 3.2), re-derived in each arm's own
// frame. See delta_kinematics.hpp for conventions.
#include "dq/delta_kinematics.hpp"

#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <cmath>

namespace dq {
inline namespace DQ_PRECISION_NS {

namespace {

const real kNaN = std::numeric_limits<real>::quiet_NaN();

// Point p expressed in arm i's frame: Rz(-phi_i) p.
inline void to_arm_frame(int i, const Vec3& p, real& x, real& y) {
  x = kDeltaCos[i] * p.x() + kDeltaSin[i] * p.y();
  y = -kDeltaSin[i] * p.x() + kDeltaCos[i] * p.y();
}

// Rz(phi_i) applied to a vector [a, 0, c] of the arm's plane.
inline Vec3 from_arm_plane(int i, real a, real c) { return Vec3(kDeltaCos[i] * a, kDeltaSin[i] * a, c); }

// Singular-value threshold on J_p relative to its largest singular value.
inline real singular_rcond() { return std::sqrt(kEps); }

}  // namespace

Status validate(const DeltaGeometry& g) {
  const real lengths[4] = {g.base_radius, g.platform_radius, g.upper_arm, g.lower_arm};
  for (real v : lengths) {
    if (!std::isfinite(v) || !(v > 0)) return Status::invalid_input;
  }
  if (!std::isfinite(g.theta_min) || !std::isfinite(g.theta_max) || !(g.theta_min < g.theta_max))
    return Status::invalid_input;
  if (!std::isfinite(g.passive_max) || !(g.passive_max > 0) || g.passive_max > kPi / 2)
    return Status::invalid_input;
  if (!(g.lower_arm > std::fabs(g.base_radius - g.platform_radius) - g.upper_arm)) return Status::invalid_input;
  return Status::ok;
}

Vec3 delta_elbow(const DeltaGeometry& g, int i, real theta_i) {
  return from_arm_plane(i, g.base_radius + g.upper_arm * std::cos(theta_i), -g.upper_arm * std::sin(theta_i));
}

Status delta_ik_arm(const DeltaGeometry& g, int i, const Vec3& p_D, real& theta_i) {
  real x, y;
  to_arm_frame(i, p_D, x, y);
  const real z = p_D.z();
  const real L = g.upper_arm;
  const real l = g.lower_arm;
  // Loop closure |P_i - elbow_i|^2 = l^2 in the arm frame, with
  // u = x + r - R the radial offset of the platform joint from the hinge:
  //   E cos(theta) + F sin(theta) + G = 0   (eq. 3.2, re-derived)
  //   E = -2 u L,  F = 2 z L,  G = u^2 + y^2 + z^2 + L^2 - l^2
  const real u = x + g.platform_radius - g.base_radius;
  const real E = -2 * u * L;
  const real F = 2 * z * L;
  const real G = u * u + y * y + z * z + L * L - l * l;
  const real disc = E * E + F * F - G * G;
  if (!(disc >= 0)) return Status::unreachable;  // also catches NaN input
  // Tangent half-angle t = tan(theta/2): (G - E) t^2 + 2 F t + (G + E) = 0,
  // solved in the cancellation-free form q = -(F + sign(F) sqrt(disc)),
  // t1 = q / (G - E), t2 = (G + E) / q.
  const real sq = std::sqrt(disc);
  const real q = -(F + std::copysign(sq, F));
  const real a = G - E;
  const real c = G + E;
  if (a == 0 && q == 0) return Status::unreachable;  // degenerate: point on the hinge axis
  const real t1 = (a != 0) ? q / a : std::numeric_limits<real>::infinity();
  const real t2 = (q != 0) ? c / q : std::numeric_limits<real>::infinity();
  // Knee-out branch: the elbow lies on the outer side of the line from the
  // hinge to the platform joint, i.e. d/dtheta of the closure residual is
  // negative: -u sin(theta) - z cos(theta) > 0. In t this is
  // k(t) = (z t^2 - 2 u t - z) / (1 + t^2) > 0 (k -> z as t -> inf).
  auto knee = [u, z](real t) {
    if (!std::isfinite(t)) return z;
    return (z * t * t - 2 * u * t - z) / (1 + t * t);
  };
  const real t = (knee(t1) >= knee(t2)) ? t1 : t2;
  theta_i = std::isfinite(t) ? 2 * std::atan(t) : kPi;
  return Status::ok;
}

Vec3 delta_passive_angles(const DeltaGeometry& g, const Vec3& p_D) {
  Vec3 beta;
  for (int i = 0; i < 3; ++i) {
    real x, y;
    to_arm_frame(i, p_D, x, y);
    // The hinge axis of arm i is its local y axis; the link's component along
    // it is the platform joint's local y (the elbow has none), so
    // sin(beta_i) = y_i / l.
    real s = y / g.lower_arm;
    s = s > 1 ? 1 : (s < -1 ? -1 : s);
    beta[i] = std::asin(s);
  }
  return beta;
}

Status delta_check_limits(const DeltaGeometry& g, const Vec3& p_D, const Vec3& theta) {
  for (int i = 0; i < 3; ++i) {
    if (!(theta[i] >= g.theta_min && theta[i] <= g.theta_max)) return Status::joint_limit;
  }
  const real smax = g.lower_arm * std::sin(g.passive_max);
  for (int i = 0; i < 3; ++i) {
    real x, y;
    to_arm_frame(i, p_D, x, y);
    if (!(std::fabs(y) <= smax)) return Status::passive_limit;
  }
  return Status::ok;
}

Status delta_ik(const DeltaGeometry& g, const Vec3& p_D, Vec3& theta, bool check_limits) {
  for (int i = 0; i < 3; ++i) {
    const Status s = delta_ik_arm(g, i, p_D, theta[i]);
    if (s != Status::ok) {
      theta.setConstant(kNaN);
      return s;
    }
  }
  return check_limits ? delta_check_limits(g, p_D, theta) : Status::ok;
}

Status delta_fk(const DeltaGeometry& g, const Vec3& theta, Vec3& p_D, bool check_limits) {
  if (!theta.allFinite()) {
    p_D.setConstant(kNaN);
    return Status::invalid_input;
  }
  // Sphere centres: each elbow moved inward by the platform joint's offset.
  Vec3 C[3];
  for (int i = 0; i < 3; ++i) {
    C[i] = from_arm_plane(i, g.base_radius - g.platform_radius + g.upper_arm * std::cos(theta[i]),
                          -g.upper_arm * std::sin(theta[i]));
  }
  // Trilateration with equal radii l in the orthonormal frame (ex, ey, ez)
  // built on the centres: x = d/2, y = (i^2 + j^2 - 2 i x) / (2 j).
  const Vec3 d12 = C[1] - C[0];
  const real d = d12.norm();
  const real scale = g.base_radius + g.upper_arm + g.lower_arm;
  if (!(d > singular_rcond() * scale)) {
    p_D.setConstant(kNaN);
    return Status::singular;
  }
  const Vec3 ex = d12 / d;
  const Vec3 a13 = C[2] - C[0];
  const real ii = ex.dot(a13);
  const Vec3 eyv = a13 - ii * ex;
  const real j = eyv.norm();
  if (!(j > singular_rcond() * scale)) {
    p_D.setConstant(kNaN);
    return Status::singular;
  }
  const Vec3 ey = eyv / j;
  Vec3 ez = ex.cross(ey);
  const real x = d / 2;
  const real y = (ii * ii + j * j - 2 * ii * x) / (2 * j);
  const real l = g.lower_arm;
  const real z2 = l * l - x * x - y * y;
  if (!(z2 >= 0)) {
    p_D.setConstant(kNaN);
    return Status::unreachable;
  }
  if (ez.z() > 0) ez = -ez;  // the solution below the base
  p_D = C[0] + x * ex + y * ey + std::sqrt(z2) * ez;
  return check_limits ? delta_check_limits(g, p_D, theta) : Status::ok;
}

DeltaJacobianParts delta_jacobian_parts(const DeltaGeometry& g, const Vec3& theta, const Vec3& p_D) {
  DeltaJacobianParts out;
  for (int i = 0; i < 3; ++i) {
    const real c = std::cos(theta[i]);
    const real s = std::sin(theta[i]);
    // s_i = p + Rz(phi_i)[r, 0, 0] - elbow_i, e_i = d elbow_i / d theta_i
    const Vec3 si = p_D + from_arm_plane(i, g.platform_radius - g.base_radius - g.upper_arm * c, g.upper_arm * s);
    const Vec3 ei = from_arm_plane(i, -g.upper_arm * s, -g.upper_arm * c);
    out.Jp.row(i) = si.transpose();
    out.Jq[i] = si.dot(ei);
  }
  return out;
}

Status delta_jacobian(const DeltaGeometry& g, const Vec3& theta, const Vec3& p_D, Mat3& J) {
  const DeltaJacobianParts parts = delta_jacobian_parts(g, theta, p_D);
  const DeltaSingularity sing = delta_singularity(g, theta, p_D);
  if (!(sing.jp_sigma_min * sing.jp_condition > 0) || !(1 / sing.jp_condition > singular_rcond())) {
    J.setConstant(kNaN);
    return Status::singular;
  }
  // eq. 3.6: J = J_p^-1 J_q
  J = parts.Jp.inverse() * parts.Jq.asDiagonal();
  return J.allFinite() ? Status::ok : Status::singular;
}

Status delta_inverse_jacobian(const DeltaGeometry& g, const Vec3& theta, const Vec3& p_D, Mat3& Jinv) {
  const DeltaJacobianParts parts = delta_jacobian_parts(g, theta, p_D);
  const real tol = singular_rcond() * g.upper_arm * g.lower_arm;
  for (int i = 0; i < 3; ++i) {
    if (!(std::fabs(parts.Jq[i]) > tol)) {
      Jinv.setConstant(kNaN);
      return Status::singular;
    }
  }
  // J^-1 = J_q^-1 J_p
  Jinv = parts.Jq.cwiseInverse().asDiagonal() * parts.Jp;
  return Status::ok;
}

DeltaSingularity delta_singularity(const DeltaGeometry& g, const Vec3& theta, const Vec3& p_D) {
  const DeltaJacobianParts parts = delta_jacobian_parts(g, theta, p_D);
  // Singular values of J_p from the eigenvalues of J_p^T J_p (closed form, 3x3).
  Eigen::SelfAdjointEigenSolver<Mat3> eig;
  eig.computeDirect(parts.Jp.transpose() * parts.Jp, Eigen::EigenvaluesOnly);
  const Vec3 ev = eig.eigenvalues().cwiseMax(real(0));  // ascending
  DeltaSingularity out;
  const real smin = std::sqrt(ev[0]);
  const real smax = std::sqrt(ev[2]);
  out.jp_sigma_min = smin / g.lower_arm;
  out.jp_condition = smin > 0 ? smax / smin : std::numeric_limits<real>::infinity();
  out.jq_min = parts.Jq.cwiseAbs().minCoeff() / (g.upper_arm * g.lower_arm);
  return out;
}

Status delta_joint_motion(const DeltaGeometry& g, const Vec3& p_D, const Vec3& v_D, const Vec3& a_D,
                          DeltaJointMotion& out, bool check_limits) {
  if (!v_D.allFinite() || !a_D.allFinite()) {
    out.theta.setConstant(kNaN);
    out.theta_dot.setConstant(kNaN);
    out.theta_ddot.setConstant(kNaN);
    return Status::invalid_input;
  }
  const Status st = delta_ik(g, p_D, out.theta, check_limits);
  if (st == Status::unreachable || st == Status::invalid_input) {
    out.theta_dot.setConstant(kNaN);
    out.theta_ddot.setConstant(kNaN);
    return st;
  }
  const real L = g.upper_arm;
  const real tol = singular_rcond() * L * g.lower_arm;
  for (int i = 0; i < 3; ++i) {
    const real c = std::cos(out.theta[i]);
    const real s = std::sin(out.theta[i]);
    const Vec3 si = p_D + from_arm_plane(i, g.platform_radius - g.base_radius - L * c, L * s);
    const Vec3 ei = from_arm_plane(i, -L * s, -L * c);
    const Vec3 e2i = from_arm_plane(i, -L * c, L * s);
    const real jq = si.dot(ei);
    if (!(std::fabs(jq) > tol)) {
      out.theta_dot.setConstant(kNaN);
      out.theta_ddot.setConstant(kNaN);
      return Status::singular;
    }
    const real td = si.dot(v_D) / jq;
    const Vec3 sdot = v_D - ei * td;
    out.theta_dot[i] = td;
    out.theta_ddot[i] = (si.dot(a_D) + sdot.squaredNorm() - si.dot(e2i) * td * td) / jq;
  }
  return st;
}

}  // namespace DQ_PRECISION_NS
}  // namespace dq
