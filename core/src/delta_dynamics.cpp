// Delta dynamics (Haberfeld 2017, section 3.3): Newton-Euler of every body, and the base
// wrench by momentum and the lumped torques by virtual work.
// Equations and variants: delta_dynamics.hpp and docs/dynamics.md.
#include "dq/delta_dynamics.hpp"

#include <Eigen/Geometry>
#include <Eigen/LU>
#include <cmath>
#include <limits>

#include "dq/float_math.hpp"
#include "finite.hpp"

namespace dq {
inline namespace DQ_PRECISION_NS {

namespace {

// J_p^-1 and J_q finite: a result that is not comes from the inputs, not the pose (asked on
// the failure paths only: out of line, one sum of x - x, 0 for finite values)
DQ_COLD __attribute__((noinline)) bool jacobian_finite(const DeltaPose& pose) {
  return all_finite(pose.Jp_inv, pose.parts.Jq);
}

const real kNaN = std::numeric_limits<real>::quiet_NaN();

inline Vec3 radial(int i) { return Vec3(kDeltaCos[i], kDeltaSin[i], 0); }
inline Vec3 hinge_axis(int i) { return Vec3(-kDeltaSin[i], kDeltaCos[i], 0); }

void fill_nan(DeltaDynamics& out) {
  out.tau.setConstant(kNaN);
  out.force_D.setConstant(kNaN);
  out.torque_D.setConstant(kNaN);
  out.rod_tension.setConstant(kNaN);
  out.couple.setConstant(kNaN);
}

// The bodies' parameters after the variant's lumping (thesis table 3.1: m2 is half a link;
// half rides at the elbow on the upper arm, half on the platform), without divisions: the
// upper arm's first moment about its hinge m1 l1c for its CoM, the platform group's first
// moment for its CoM (the base wrench by momentum's form).
struct Moments {
  real m1, m1l1c, I1, m2, I2, M;
  Vec3 Mc_off;  // M (c_p - p) = m_payload offset
};
inline Moments moments_of(const DeltaInertia& m, real L, DeltaModel model) {
  Moments b;
  b.Mc_off = m.payload_mass * m.payload_offset;
  if (model == DeltaModel::full) {
    b.m1 = m.upper_arm_mass;
    b.m1l1c = m.upper_arm_mass * m.upper_arm_com;
    b.I1 = m.upper_arm_inertia;
    b.m2 = m.lower_link_mass;
    b.I2 = m.lower_link_inertia;
    b.M = m.platform_mass + m.payload_mass;
  } else {
    const real h = m.lower_link_mass / 2;
    b.m1 = m.upper_arm_mass + h;
    b.m1l1c = m.upper_arm_mass * m.upper_arm_com + h * L;
    b.I1 = m.upper_arm_inertia + h * L * L;
    b.m2 = 0;
    b.I2 = 0;
    b.M = m.platform_mass + m.payload_mass + 3 * h;  // halves at P_i: their CoM is p
  }
  return b;
}

// The same bodies with their CoMs (the Newton-Euler's form): l1c and the platform group's
// offset from p.
struct Bodies {
  real m1, l1c, I1, m2, I2, M;  // M: platform + payload (+ lumped link halves)
  Vec3 c_off;                   // platform group CoM - p [m]
};

Bodies bodies_of(const DeltaInertia& m, real L, DeltaModel model) {
  const Moments w = moments_of(m, L, model);
  Bodies b;
  b.m1 = w.m1;
  b.l1c = model == DeltaModel::full ? m.upper_arm_com : w.m1l1c / w.m1;
  b.I1 = w.I1;
  b.m2 = w.m2;
  b.I2 = w.I2;
  b.M = w.M;
  b.c_off = m.payload_offset * (m.payload_mass / b.M);
  return b;
}

// |det| of a matrix of unit columns below this: coplanar directions.
inline real coplanar_tol() { return std::sqrt(kEps); }

// The Newton-Euler solution for the joint motion in out.joints at the platform position
// p_D and acceleration a_D, with the joint angles' cosines cth and sines sth; pose (or
// nullptr) gives det J_p and J_p^-1 already made. ok, singular or invalid_input (outputs NaN).
Status dynamics_at(const DeltaGeometry& g, const DeltaInertia& m, const Vec3& p_D, const Vec3& a_D,
                   const Vec3& gravity_D, DeltaModel model, const real* cth, const real* sth, const DeltaPose* pose,
                   DeltaDynamics& out);

}  // namespace

Status validate(const DeltaInertia& m) {
  // (finite and > 0, finite and >= 0 as one range test each,
  // false for NaN)
  constexpr real big = std::numeric_limits<real>::max();
  const auto pos = [](real v) { return v > 0 && v <= big; };
  const auto nonneg = [](real v) { return v >= 0 && v <= big; };
  if (!(pos(m.upper_arm_mass) && pos(m.upper_arm_com) && pos(m.upper_arm_inertia) && pos(m.lower_link_mass) &&
        pos(m.platform_mass) && nonneg(m.payload_mass) && nonneg(m.lower_link_inertia)))
    return Status::invalid_input;
  if (!m.payload_offset.allFinite()) return Status::invalid_input;
  // parallel-axis theorem: the inertia about the CoM cannot be negative
  if (m.upper_arm_inertia < m.upper_arm_mass * m.upper_arm_com * m.upper_arm_com * (1 - 16 * kEps))
    return Status::invalid_input;
  return Status::ok;
}

Status delta_dynamics(const DeltaGeometry& g, const DeltaInertia& m, const Vec3& p_D, const Vec3& v_D,
                      const Vec3& a_D, const Vec3& gravity_D, DeltaModel model, DeltaDynamics& out,
                      bool check_limits) {
  if (!gravity_D.allFinite() || validate(m) != Status::ok) {
    fill_nan(out);
    out.joints.theta.setConstant(kNaN);
    out.joints.theta_dot.setConstant(kNaN);
    out.joints.theta_ddot.setConstant(kNaN);
    return Status::invalid_input;
  }
  const Status st = delta_joint_motion(g, p_D, v_D, a_D, out.joints, check_limits);
  if (st == Status::unreachable || st == Status::invalid_input || st == Status::singular) {
    fill_nan(out);
    return st;
  }
  real c[3], s[3];
  for (int i = 0; i < 3; ++i) {
    sin_cos(out.joints.theta[i], s[i], c[i]);
  }
  const Status sd = dynamics_at(g, m, p_D, a_D, gravity_D, model, c, s, nullptr, out);
  return sd == Status::ok ? st : sd;
}

Status delta_dynamics(const DeltaGeometry& g, const DeltaInertia& m, const DeltaPose& pose, const Vec3& theta_dot,
                      const Vec3& theta_ddot, const Vec3& a_D, const Vec3& gravity_D, DeltaModel model,
                      DeltaDynamics& out) {
  if (!gravity_D.allFinite() || !theta_dot.allFinite() || !theta_ddot.allFinite() || !a_D.allFinite() ||
      validate(m) != Status::ok) {
    fill_nan(out);
    out.joints.theta.setConstant(kNaN);
    out.joints.theta_dot.setConstant(kNaN);
    out.joints.theta_ddot.setConstant(kNaN);
    return Status::invalid_input;
  }
  out.joints.theta = pose.theta;
  // an arm stretched or folded (J_q_i ~ 0): singular, as delta_joint_motion finds it
  const real tol = std::sqrt(kEps) * g.upper_arm * g.lower_arm;
  for (int i = 0; i < 3; ++i) {
    if (!(std::fabs(pose.parts.Jq[i]) > tol)) {
      fill_nan(out);
      out.joints.theta_dot.setConstant(kNaN);
      out.joints.theta_ddot.setConstant(kNaN);
      return Status::singular;
    }
  }
  out.joints.theta_dot = theta_dot;
  out.joints.theta_ddot = theta_ddot;
  const real c[3] = {pose.cos_theta[0], pose.cos_theta[1], pose.cos_theta[2]};
  const real s[3] = {pose.sin_theta[0], pose.sin_theta[1], pose.sin_theta[2]};
  return dynamics_at(g, m, pose.p_D, a_D, gravity_D, model, c, s, &pose, out);
}

namespace {

Status dynamics_at(const DeltaGeometry& g, const DeltaInertia& m, const Vec3& p_D, const Vec3& a_D,
                   const Vec3& gravity_D, DeltaModel model, const real* cth, const real* sth, const DeltaPose* pose,
                   DeltaDynamics& out) {
  const real L = g.upper_arm;
  const real l = g.lower_arm;
  const Bodies b = bodies_of(m, L, model);
  const Vec3& gv = gravity_D;
  // the divisions of every arm made once
  const real inv_l = 1 / l, inv_l2 = 1 / (l * l), k1 = b.l1c / L;
  const Vec3 c_p = p_D + b.c_off;

  Vec3 E[3], Edd[3], P[3], f_perp[3];
  Mat3 S, W;  // columns: rod directions s^_i, couple axes w^_i = u_i x s^_i
  Vec3 fperp_sum = Vec3::Zero();
  for (int i = 0; i < 3; ++i) {
    const real td = out.joints.theta_dot[i];
    const real tdd = out.joints.theta_ddot[i];
    const real c = cth[i];
    const real s = sth[i];
    const Vec3 r = radial(i);
    E[i] = g.base_radius * r + L * (c * r - s * Vec3::UnitZ());
    const Vec3 e1 = L * (-s * r - c * Vec3::UnitZ());  // d E / d theta
    const Vec3 e2 = L * (-c * r + s * Vec3::UnitZ());  // d^2 E / d theta^2
    Edd[i] = e1 * tdd + e2 * (td * td);
    P[i] = p_D + g.platform_radius * r;
    const Vec3 si = P[i] - E[i];
    const Vec3 sdd = a_D - Edd[i];
    // rod centre acceleration (midpoint of the ends) and angular acceleration
    // wdot = s x sddot / l^2 (no spin about the rod: w . s = 0 at all times)
    const Vec3 a_c = (Edd[i] + a_D) / 2;
    const Vec3 wdot = si.cross(sdd) * inv_l2;
    // moment of the rod about E: s x f_P = I2 wdot + s/2 x m2 (a_c - g)
    const Vec3 mom_E = b.I2 * wdot + (si / 2).cross(b.m2 * (a_c - gv));
    // its transverse solution (mom_E . s = 0): f_perp = (mom_E x s) / l^2
    f_perp[i] = mom_E.cross(si) * inv_l2;
    fperp_sum += f_perp[i];
    S.col(i) = si * inv_l;
    W.col(i) = hinge_axis(i).cross(S.col(i));
  }
  // S = J_p^T / l (the pose's rows s_i are the same link vectors): det S = det J_p / l^3,
  // S^-1 = l J_p^-T
  const real detS = pose ? pose->det_Jp / (l * l * l) : S.determinant();
  if (!(std::fabs(detS) > coplanar_tol())) {
    fill_nan(out);
    return Status::singular;
  }
  const Mat3 Sinv = pose ? Mat3(l * pose->Jp_inv.transpose()) : Mat3(S.inverse());
  // platform forces: sum_i (-f_Pi) + M g = M a  ->  S T = -M (a - g) - sum f_perp
  out.rod_tension = Sinv * (-b.M * (a_D - gv) - fperp_sum);
  Vec3 f_P[3];
  Vec3 moment = Vec3::Zero();
  for (int i = 0; i < 3; ++i) {
    f_P[i] = out.rod_tension[i] * S.col(i) + f_perp[i];
    // platform moments about its CoM: sum (P_i - c_p) x (-f_Pi) + sum kappa_i w^_i = 0
    moment += (P[i] - c_p).cross(f_P[i]);
  }
  // W kappa = moment by cofactors: the rows of W^-1 are w_j x w_k / det W
  const Vec3 w0 = W.col(0), w1 = W.col(1), w2 = W.col(2);
  const Vec3 c12 = w1.cross(w2), c20 = w2.cross(w0), c01 = w0.cross(w1);
  const real detW = w0.dot(c12);
  if (!(std::fabs(detW) > coplanar_tol())) {
    fill_nan(out);
    return Status::singular;
  }
  const real inv_detW = 1 / detW;
  out.couple = Vec3(c12.dot(moment), c20.dot(moment), c01.dot(moment)) * inv_detW;
  out.force_D.setZero();
  out.torque_D.setZero();
  for (int i = 0; i < 3; ++i) {
    const Vec3 u = hinge_axis(i);
    const Vec3 B = g.base_radius * radial(i);
    const real tdd = out.joints.theta_ddot[i];
    const Vec3 f_E = b.m2 * ((Edd[i] + a_D) / 2 - gv) - f_P[i];  // elbow -> rod
    const Vec3 arm = E[i] - B;
    const Vec3 c1 = B + k1 * arm;
    const Vec3 a1 = k1 * Edd[i];
    // eq. 3.7 (re-derived): tau + u.[(E-B) x (-f_E)] + u.[(c1-B) x m1 g] = I1 thetaddot
    out.tau[i] = b.I1 * tdd + u.dot(arm.cross(f_E)) - u.dot((c1 - B).cross(b.m1 * gv));
    // hinge i passes to the base -F_B (force) and -(M_B + tau u) (moment about B):
    //   F_B = m1 (a1 - g) + f_E
    //   M_B + tau u = (E-B) x f_E + kappa w^ - (c1-B) x m1 g + I1 thetaddot u
    const Vec3 F_base = -(b.m1 * (a1 - gv) + f_E);
    const Vec3 M_base = -(arm.cross(f_E) + out.couple[i] * W.col(i) - (c1 - B).cross(b.m1 * gv) + b.I1 * tdd * u);
    out.force_D += F_base;
    out.torque_D += B.cross(F_base) + M_base;
  }
  if (model == DeltaModel::thesis) {
    // eq. 3.9: only the reaction of the actuator torques on the stators,
    // torque_D = -sum_i tau_i u_i; the force stays the lumped model's
    out.torque_D.setZero();
    for (int i = 0; i < 3; ++i) out.torque_D -= out.tau[i] * hinge_axis(i);
  }
  // Finite inputs can still overflow (rates near the largest double): such a
  // trajectory is out of the domain, not a finite answer.
  if (!(out.tau.allFinite() && out.force_D.allFinite() && out.torque_D.allFinite() && out.rod_tension.allFinite() &&
        out.couple.allFinite())) {
    fill_nan(out);
    return Status::invalid_input;
  }
  return Status::ok;
}

// The status delta_dynamics finds at a pose before the Newton-Euler solves: singular when
// an arm is stretched or folded (|J_q_i| ~ 0), the rod directions are coplanar (det J_p /
// l^3 ~ 0) or the couple axes are (det [u_i x s^_i] ~ 0; the platform's orientation is then
// not held and the model of a translating platform fails). The determinants are taken
// unnormalised, det [u_i x s_i] = l^3 det [u_i x s^_i], against the same bound times l^3.
Status pose_check(const DeltaGeometry& g, const DeltaPose& pose) {
  const real tol = coplanar_tol();
  const real tq = tol * g.upper_arm * g.lower_arm;
  for (int i = 0; i < 3; ++i)
    if (!(std::fabs(pose.parts.Jq[i]) > tq)) return Status::singular;
  const real l = g.lower_arm, tl3 = tol * (l * l * l);
  if (!(std::fabs(pose.det_Jp) > tl3)) return Status::singular;
  // w_i = u_i x s_i with u_i = (-sin phi_i, cos phi_i, 0)
  Vec3 w[3];
  for (int i = 0; i < 3; ++i) {
    const Vec3 si = pose.parts.Jp.row(i).transpose();
    const real ux = -kDeltaSin[i], uy = kDeltaCos[i];
    w[i] = Vec3(uy * si.z(), -ux * si.z(), ux * si.y() - uy * si.x());
  }
  if (!(std::fabs(w[0].dot(w[1].cross(w[2]))) > tl3)) return Status::singular;
  return Status::ok;
}

// Actuator torque of arm i for the lumped bodies (massless rods) by virtual work:
//   tau_i = I1 thetaddot_i - m1 (l1c/L) (g . e_i) + (J^T M (a - g))_i,
// m1 (l1c/L) e_i = n1 (-s r_i - c z) with n1 = m1 l1c; (J^T F)_i = J_q_i (J_p^-T F)_i, J_p^-T's
// row i J_p^-1's column i; fa = M (a - g).
// g . e_i / L = g . (-s r_i - c z)
inline real g_dot_e(const DeltaPose& pose, int i, const Vec3& gv) {
  return -pose.sin_theta[i] * (kDeltaCos[i] * gv.x() + kDeltaSin[i] * gv.y()) - pose.cos_theta[i] * gv.z();
}
inline real lumped_tau(const DeltaPose& pose, int i, real I1, real n1, real tdd, const Vec3& gv, const Vec3& fa) {
  return I1 * tdd - n1 * g_dot_e(pose, i, gv) + pose.parts.Jq[i] * pose.Jp_inv.col(i).dot(fa);
}


// The base wrench by momentum (docs/dynamics.md, "Base wrench by momentum"), at a pose that
// passed pose_check, for inertia m that passed validate:
//   force_D  = sum_b m_b (g - a_b)
//   torque_D = sum_b c_b x m_b g - dH_O/dt = S x g - dH_O/dt,  S = sum_b m_b c_b
// In arm i's plane (r_i, z) the elbow's acceleration is Edd_i = L (alpha_i r_i + beta_i z),
//   alpha_i = -(s thetaddot + c thetadot^2),  beta_i = s thetadot^2 - c thetaddot,
// so with r_i x z = -u_i and n1 = m1 l1c the upper arm's first moment about its hinge:
//   upper arm:  m1 c1_i = (m1 R + n1 c) r_i - n1 s z,  m1 a1_i = n1 (alpha_i r_i + beta_i z),
//               dH_O/dt = B_i x m1 a1_i + I1 thetaddot_i u_i = (I1 thetaddot_i - R n1 beta_i) u_i
//   rod (full): m2 c2_i = 2 h_i, h_i = (m2/4)(E_i + P_i),  m2 a2_i = (m2/2)(Edd_i + a),
//               dH_O/dt = c2 x m2 a2 + I2 s x (a - Edd)/l^2 = (h - q) x Edd_i + (h + q) x a,
//               q_i = (I2/l^2) s_i
//   platform group: M c_p = M p + m_payload offset,  dH_O/dt = M c_p x a
// The "x a" terms are summed into one cross product, the weights into one.
// thesis: the lumped force and -sum_i tau_i u_i (tau by virtual work, lumped_tau).
// (one caller, delta_base_wrench_unchecked: inlined there, no call per step)
#if defined(__GNUC__)
__attribute__((always_inline))
#endif
inline Status wrench_at(const DeltaGeometry& g, const DeltaInertia& m, const DeltaPose& pose, const Vec3& thd,
                 const Vec3& thdd, const Vec3& a_D, const Vec3& gv, DeltaModel model, Vec3& force_D,
                 Vec3& torque_D) {
  const real L = g.upper_arm, R = g.base_radius;
  const Moments b = moments_of(m, L, model);
  const bool full = model == DeltaModel::full, thesis = model == DeltaModel::thesis;
  const real h2L = b.m2 / 2 * L;  // rod: m2 a2 = (m2/2)(Edd + a), 0 unless full
  const real m2_4 = b.m2 / 4;
  const real I2_l2 = full ? b.I2 / (g.lower_arm * g.lower_arm) : real(0);
  const real n1 = b.m1l1c, m1R = b.m1 * R, n1R = n1 * R;
  const real kE = n1 + h2L;  // the arm's m a: kE (alpha r + beta z) + ...
  const real M_a = b.M + 3 * (b.m2 / 2);  // ... + M_a a
  const Vec3 Mc = b.M * pose.p_D + b.Mc_off;  // the platform group's first moment
  Vec3 S = Mc, A = Mc;  // first moment; sum of the vectors crossed with a
  Vec3 Ma_E = Vec3::Zero();  // sum_i kE (alpha_i r_i + beta_i z)
  Vec3 T = Vec3::Zero();  // minus the terms of dH_O/dt not in A x a
  const Vec3 fa = b.M * (a_D - gv);  // thesis: the platform group's M (a - g)
  for (int i = 0; i < 3; ++i) {
    const real c = pose.cos_theta[i], s = pose.sin_theta[i];
    const real td = thd[i], tdd = thdd[i];
    const real rx = kDeltaCos[i], ry = kDeltaSin[i];  // r_i; u_i = (-ry, rx, 0)
    const real td2 = td * td;
    const real alpha = -(s * tdd + c * td2), beta = s * td2 - c * tdd;
    const real ka = kE * alpha;
    Ma_E += Vec3(ka * rx, ka * ry, kE * beta);
    if (thesis) {
      // eq. 3.9: the reaction of the actuator torques on the stators
      T -= lumped_tau(pose, i, b.I1, n1, tdd, gv, fa) * Vec3(-ry, rx, 0);
      continue;
    }
    // upper arm
    const real ar = m1R + n1 * c;
    S += Vec3(ar * rx, ar * ry, -n1 * s);
    const real w = b.I1 * tdd - n1R * beta;
    T -= w * Vec3(-ry, rx, 0);
    if (full) {
      const Vec3 si = pose.parts.Jp.row(i).transpose();  // P_i - E_i
      const real ep = R + L * c + g.platform_radius;    // E_i + P_i = p + ep r_i - L s z
      const Vec3 EP(pose.p_D.x() + ep * rx, pose.p_D.y() + ep * ry, pose.p_D.z() - L * s);
      const Vec3 h = m2_4 * EP, q = I2_l2 * si;
      const real La = L * alpha;
      S += 2 * h;
      A += h + q;
      T -= (h - q).cross(Vec3(La * rx, La * ry, L * beta));
    }
  }
  const real Mtot = b.M + 3 * (b.m1 + b.m2);
  const Vec3 F = Mtot * gv - M_a * a_D - Ma_E;
  if (!thesis) T += S.cross(gv) - A.cross(a_D);
  // Finite inputs can still overflow: out of the domain, not a finite answer.
  if (!(F.allFinite() && T.allFinite())) {
    force_D.setConstant(kNaN);
    torque_D.setConstant(kNaN);
    return Status::invalid_input;
  }
  force_D = F;
  torque_D = T;
  return Status::ok;
}

}  // namespace

Status delta_base_wrench(const DeltaGeometry& g, const DeltaInertia& m, const DeltaPose& pose, const Vec3& theta_dot,
                         const Vec3& theta_ddot, const Vec3& a_D, const Vec3& gravity_D, DeltaModel model,
                         Vec3& force_D, Vec3& torque_D) {
  if (!gravity_D.allFinite() || !theta_dot.allFinite() || !theta_ddot.allFinite() || !a_D.allFinite() ||
      validate(m) != Status::ok) {
    force_D.setConstant(kNaN);
    torque_D.setConstant(kNaN);
    return Status::invalid_input;
  }
  return delta_base_wrench_unchecked(g, m, pose, theta_dot, theta_ddot, a_D, gravity_D, model, force_D, torque_D);
}

Status delta_base_wrench_unchecked(const DeltaGeometry& g, const DeltaInertia& m, const DeltaPose& pose,
                                   const Vec3& theta_dot, const Vec3& theta_ddot, const Vec3& a_D,
                                   const Vec3& gravity_D, DeltaModel model, Vec3& force_D, Vec3& torque_D) {
  const Status sg = pose_check(g, pose);
  if (sg != Status::ok) {
    force_D.setConstant(kNaN);
    torque_D.setConstant(kNaN);
    return sg;
  }
  return wrench_at(g, m, pose, theta_dot, theta_ddot, a_D, gravity_D, model, force_D, torque_D);
}

Status delta_lumped_torques(const DeltaGeometry& g, const DeltaInertia& m, const DeltaPose& pose,
                            const Vec3& theta_ddot, const Vec3& a_D, const Vec3& gravity_D, Vec3& tau) {
  tau.setConstant(kNaN);
  if (!gravity_D.allFinite() || !theta_ddot.allFinite() || !a_D.allFinite() || validate(m) != Status::ok)
    return Status::invalid_input;
  const Status sg = pose_check(g, pose);
  if (sg != Status::ok) return sg;
  const Moments b = moments_of(m, g.upper_arm, DeltaModel::lumped);
  const Vec3 fa = b.M * (a_D - gravity_D);
  Vec3 t;
  for (int i = 0; i < 3; ++i) t[i] = lumped_tau(pose, i, b.I1, b.m1l1c, theta_ddot[i], gravity_D, fa);
  if (!t.allFinite()) return Status::invalid_input;
  tau = t;
  return Status::ok;
}

Status delta_moving_first_moment(const DeltaGeometry& g, const DeltaInertia& m, const Vec3& theta, Vec3& moment_D) {
  Vec3 p;
  const Status st = delta_fk(g, theta, p, false);
  if (st != Status::ok || !p.allFinite()) {
    moment_D.setConstant(kNaN);
    return st == Status::ok ? Status::invalid_input : st;
  }
  Vec3 sum = (m.platform_mass + m.payload_mass) * p + m.payload_mass * m.payload_offset;
  for (int i = 0; i < 3; ++i) {
    const Vec3 u(kDeltaCos[i], kDeltaSin[i], real(0));
    const Vec3 b = g.base_radius * u;
    const Vec3 e = delta_elbow(g, i, theta[i]);
    sum += m.upper_arm_mass * (b + (m.upper_arm_com / g.upper_arm) * (e - b));
    sum += m.lower_link_mass * real(0.5) * (e + p + g.platform_radius * u);
  }
  moment_D = sum;
  return Status::ok;
}

void delta_wrench_to_body(const Vec3& force_D, const Vec3& torque_D, const Vec3& r_BD, Vec3& force_B,
                          Vec3& torque_B) {
  force_B = force_D;
  torque_B = torque_D + r_BD.cross(force_D);
}

namespace {
// eq. 3.10: tau_I = J^T F_I, F_I = (mp + ml) a_p, a_p in D (D axes = B axes)
inline Vec3 inertia_torques(const DeltaInertia& m, const Mat3& J, const Vec3& a_D) {
  const Vec3 F_I = (m.platform_mass + m.payload_mass) * a_D;
  return J.transpose() * F_I;
}
}  // namespace

Status delta_static_load(const DeltaGeometry& g, const DeltaInertia& m, const Vec3& theta, const Vec3& gravity_D,
                         DeltaModel model, Vec3& tau_arm, Vec3& s) {
  tau_arm.setConstant(kNaN);
  s.setConstant(kNaN);
  if (!theta.allFinite() || !gravity_D.allFinite()) return Status::invalid_input;
  DeltaPose pose;
  Status st = delta_pose(g, theta, pose);
  if (st != Status::ok) return st;
  if (pose.jacobian != Status::ok) return pose.jacobian;  // delta_jacobian's verdict
  DeltaInertia arm = m;
  arm.payload_mass = 0;
  arm.payload_offset.setZero();
  if (validate(arm) != Status::ok) return Status::invalid_input;
  st = pose_check(g, pose);
  if (st != Status::ok) return st;
  // at rest the lumped bodies are exact for every variant (the weight of a uniform link acts
  // at its middle, whose virtual displacement is the mean of its ends'): by virtual work
  //   s_i = -(J^T g)_i = -J_q_i (J_p^-1 column i . g),  tau_arm_i = M' s_i - m1' (l1c'/L) (g . e_i)
  // (delta_lumped_torques at rest; primes: the lumped bodies without the payload)
  (void)model;
  const Moments b = moments_of(arm, g.upper_arm, DeltaModel::lumped);
  Vec3 sv, t;
  for (int i = 0; i < 3; ++i) {
    sv[i] = -pose.parts.Jq[i] * pose.Jp_inv.col(i).dot(gravity_D);
    t[i] = b.M * sv[i] - b.m1l1c * g_dot_e(pose, i, gravity_D);
  }
  if (!(sv.allFinite() && t.allFinite()))  // J not finite: singular; else finite inputs that overflow
    return jacobian_finite(pose) ? Status::invalid_input : Status::singular;
  tau_arm = t;
  s = sv;
  return Status::ok;
}

Status delta_inertia_cancellation(const DeltaGeometry& g, const DeltaInertia& m, const Vec3& p_D,
                                  const Vec3& a_W, const Mat3& R_WB, Vec3& tau_I, bool check_limits) {
  if (!a_W.allFinite() || !R_WB.allFinite() || validate(m) != Status::ok) {
    tau_I.setConstant(kNaN);
    return Status::invalid_input;
  }
  Vec3 theta;
  const Status st = delta_ik(g, p_D, theta, check_limits);
  if (st == Status::unreachable || st == Status::invalid_input) {
    tau_I.setConstant(kNaN);
    return st;
  }
  Mat3 J;
  const Status sj = delta_jacobian(g, theta, p_D, J);
  if (sj != Status::ok) {
    tau_I.setConstant(kNaN);
    return sj;
  }
  tau_I = inertia_torques(m, J, R_WB.transpose() * a_W);
  return st;
}

Status delta_inertia_cancellation(const DeltaInertia& m, const DeltaPose& pose, const Vec3& a_D, Vec3& tau_I) {
  if (!a_D.allFinite() || validate(m) != Status::ok) {
    tau_I.setConstant(kNaN);
    return Status::invalid_input;
  }
  return delta_inertia_cancellation_unchecked(m, pose, a_D, tau_I);
}

Status delta_inertia_cancellation_unchecked(const DeltaInertia& m, const DeltaPose& pose, const Vec3& a_D,
                                            Vec3& tau_I) {
  // J^T F without forming J = J_p^-1 J_q: (J^T F)_i = J_q_i (J_p^-1 column i . F); singular
  // where delta_jacobian is (the pose's verdict, or a J that is not finite), invalid_input for
  // finite inputs whose torques overflow
  const Vec3 F_I = (m.platform_mass + m.payload_mass) * a_D;
  Vec3 t;
  for (int i = 0; i < 3; ++i) t[i] = pose.parts.Jq[i] * pose.Jp_inv.col(i).dot(F_I);
  if (pose.jacobian != Status::ok || !t.allFinite()) {
    tau_I.setConstant(kNaN);
    return pose.jacobian == Status::ok && jacobian_finite(pose) ? Status::invalid_input : Status::singular;
  }
  tau_I = t;
  return Status::ok;
}

}  // namespace DQ_PRECISION_NS
}  // namespace dq
