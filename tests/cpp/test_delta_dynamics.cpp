// Delta dynamics (thesis 3.3): statics, momentum cross-check, power balance,
// variants. Run for dq::real = double and = float.
#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <cmath>
#include <cstdio>
#include <limits>
#include <random>

#include "dq/ctf.hpp"
#include "dq/delta_dynamics.hpp"

using namespace dq;

namespace {

constexpr bool kDouble = sizeof(real) == 8;
constexpr real kTolRel = kDouble ? real(1e-9) : real(2e-3);

DeltaGeometry geometry() {
  const real deg = kPi / 180;
  return DeltaGeometry{real(0.07), real(0.025), real(0.10), real(0.20), -20 * deg, 80 * deg, 81 * deg};
}

DeltaInertia inertia(const Vec3& off = Vec3::Zero()) {
  return DeltaInertia{real(0.015), real(0.053), real(6.8e-5), real(0.010), real(3.3333e-5),
                      real(0.030), real(0.025), off};
}

Vec3 radial(int i) { return Vec3(kDeltaCos[i], kDeltaSin[i], 0); }
Vec3 hinge(int i) { return Vec3(-kDeltaSin[i], kDeltaCos[i], 0); }

// Smooth 3D trajectory inside the workspace and its derivatives.
void traj(double t, Vec3& p, Vec3& v, Vec3& a) {
  const double w = 2 * 3.141592653589793 * 2;
  const double A[3] = {0.05, 0.04, 0.03}, f[3] = {1, 2, 3}, ph[3] = {0, 0.3, 1.1};
  const double c[3] = {0, 0, -0.2};
  for (int k = 0; k < 3; ++k) {
    const double x = w * f[k] * t + ph[k];
    p[k] = real(c[k] + A[k] * std::sin(x));
    v[k] = real(A[k] * w * f[k] * std::cos(x));
    a[k] = real(-A[k] * w * w * f[k] * f[k] * std::sin(x));
  }
}

// Weight minus rate of change of momentum of every moving body, about the D
// origin: an independent route to the base wrench (test reference).
void momentum_wrench(const DeltaGeometry& g, const DeltaInertia& m, const Vec3& p, const Vec3& v, const Vec3& a,
                     const Vec3& gv, Vec3& F, Vec3& T) {
  DeltaJointMotion jm;
  ASSERT_EQ(delta_joint_motion(g, p, v, a, jm, false), Status::ok);
  const real L = g.upper_arm, l = g.lower_arm;
  const real M = m.platform_mass + m.payload_mass;
  const Vec3 cp = p + m.payload_offset * (m.payload_mass / M);
  F = M * (gv - a);
  T = cp.cross(M * (gv - a));
  for (int i = 0; i < 3; ++i) {
    const real th = jm.theta[i], td = jm.theta_dot[i], tdd = jm.theta_ddot[i];
    const Vec3 r = radial(i), B = g.base_radius * r;
    const Vec3 E = B + L * (std::cos(th) * r - std::sin(th) * Vec3::UnitZ());
    const Vec3 e1 = L * (-std::sin(th) * r - std::cos(th) * Vec3::UnitZ());
    const Vec3 e2 = L * (-std::cos(th) * r + std::sin(th) * Vec3::UnitZ());
    const Vec3 Edd = e1 * tdd + e2 * td * td;
    const Vec3 c1 = B + (m.upper_arm_com / L) * (E - B), a1 = (m.upper_arm_com / L) * Edd;
    F += m.upper_arm_mass * (gv - a1);
    const real Ic = m.upper_arm_inertia - m.upper_arm_mass * m.upper_arm_com * m.upper_arm_com;
    T += c1.cross(m.upper_arm_mass * (gv - a1)) - Ic * tdd * hinge(i);
    const Vec3 P = p + g.platform_radius * r, s = P - E, sdd = a - Edd;
    const Vec3 c2 = (E + P) / 2, a2 = (Edd + a) / 2;
    F += m.lower_link_mass * (gv - a2);
    T += c2.cross(m.lower_link_mass * (gv - a2)) - m.lower_link_inertia * s.cross(sdd) / (l * l);
  }
}

// Kinetic plus potential energy of the arm (test reference).
double energy(const DeltaGeometry& g, const DeltaInertia& m, const Vec3& p, const Vec3& v, const Vec3& gv) {
  DeltaJointMotion jm;
  EXPECT_EQ(delta_joint_motion(g, p, v, Vec3::Zero(), jm, false), Status::ok);
  const double L = g.upper_arm, l = g.lower_arm;
  const double M = m.platform_mass + m.payload_mass;
  const Vec3 cp = p + m.payload_offset * (m.payload_mass / M);
  double KE = 0.5 * M * v.squaredNorm(), PE = -M * gv.dot(cp);
  for (int i = 0; i < 3; ++i) {
    const real th = jm.theta[i], td = jm.theta_dot[i];
    const Vec3 r = radial(i), B = g.base_radius * r;
    const Vec3 E = B + g.upper_arm * (std::cos(th) * r - std::sin(th) * Vec3::UnitZ());
    const Vec3 Ed = td * g.upper_arm * (-std::sin(th) * r - std::cos(th) * Vec3::UnitZ());
    KE += 0.5 * m.upper_arm_inertia * td * td;
    PE += -m.upper_arm_mass * gv.dot(B + (m.upper_arm_com / g.upper_arm) * (E - B));
    const Vec3 P = p + g.platform_radius * r, s = P - E, sd = v - Ed;
    const Vec3 w = s.cross(sd) / real(l * l);
    KE += 0.5 * m.lower_link_mass * ((Ed + v) / 2).squaredNorm() + 0.5 * m.lower_link_inertia * w.squaredNorm();
    PE += -m.lower_link_mass * gv.dot((E + P) / 2);
    (void)L;
  }
  return KE + PE;
}

real rel(const Vec3& x, const Vec3& ref) { return (x - ref).norm() / std::max(ref.norm(), real(1e-12)); }

}  // namespace

TEST(DeltaDynamics, ValidateRejectsBadInertia) {
  EXPECT_EQ(validate(inertia()), Status::ok);
  DeltaInertia b = inertia();
  b.upper_arm_inertia = b.upper_arm_mass * b.upper_arm_com * b.upper_arm_com / 2;  // below parallel axis
  EXPECT_EQ(validate(b), Status::invalid_input);
  b = inertia();
  b.payload_mass = -1;
  EXPECT_EQ(validate(b), Status::invalid_input);
  // every scalar: infinite or NaN rejected; the masses, the arm's CoM and inertia also at 0,
  // the payload mass and the link inertia accepted at +-0
  const real inf = std::numeric_limits<real>::infinity(), nan = std::numeric_limits<real>::quiet_NaN();
  real DeltaInertia::*const positive[] = {&DeltaInertia::upper_arm_mass, &DeltaInertia::upper_arm_com,
                                          &DeltaInertia::upper_arm_inertia, &DeltaInertia::lower_link_mass,
                                          &DeltaInertia::platform_mass};
  real DeltaInertia::*const nonneg[] = {&DeltaInertia::payload_mass, &DeltaInertia::lower_link_inertia};
  for (auto f : positive)
    for (real v : {inf, -inf, nan, real(0), real(-0.0), real(-1)}) {
      b = inertia();
      b.*f = v;
      EXPECT_EQ(validate(b), Status::invalid_input) << v;
    }
  for (auto f : nonneg) {
    for (real v : {inf, -inf, nan, real(-1e-30)}) {
      b = inertia();
      b.*f = v;
      EXPECT_EQ(validate(b), Status::invalid_input) << v;
    }
    for (real v : {real(0), real(-0.0)}) {
      b = inertia();
      b.*f = v;
      EXPECT_EQ(validate(b), Status::ok) << v;
    }
  }
  b = inertia();
  b.payload_offset.y() = inf;
  EXPECT_EQ(validate(b), Status::invalid_input);
  b = inertia();
  b.lower_link_mass = std::numeric_limits<real>::quiet_NaN();
  EXPECT_EQ(validate(b), Status::invalid_input);
  DeltaDynamics out;
  EXPECT_EQ(delta_dynamics(geometry(), b, Vec3(0, 0, real(-0.2)), Vec3::Zero(), Vec3::Zero(),
                           Vec3(0, 0, real(-9.81)), DeltaModel::full, out),
            Status::invalid_input);
  EXPECT_TRUE(std::isnan(out.tau[0]));
}

// With no motion, every variant's torques are J^T F for the weight of platform,
// payload and half of each link, plus the upper arms' and the other link halves'
// own weight (virtual work): tau_i = J^T(-(M + 3 m2/2) g) - (m1 l1c/L + m2/2) g.e1_i.
TEST(DeltaDynamics, StaticTorquesAreJacobianTransposeOfWeights) {
  const DeltaGeometry g = geometry();
  const DeltaInertia m = inertia();
  const Vec3 gv(real(0.8), real(-1.3), real(-9.7));  // a tilted airframe
  const Vec3 pts[3] = {Vec3(0, real(0.08), real(-0.18)), Vec3(0, 0, real(-0.18)), Vec3(real(0.03), real(-0.04), real(-0.24))};
  for (const Vec3& p : pts) {
    Vec3 th;
    ASSERT_EQ(delta_ik(g, p, th), Status::ok);
    Mat3 J;
    ASSERT_EQ(delta_jacobian(g, th, p, J), Status::ok);
    const real Mp = m.platform_mass + m.payload_mass + real(1.5) * m.lower_link_mass;
    Vec3 expect = J.transpose() * (-Mp * gv);
    for (int i = 0; i < 3; ++i) {
      const Vec3 e1 = g.upper_arm * (-std::sin(th[i]) * radial(i) - std::cos(th[i]) * Vec3::UnitZ());
      expect[i] -= (m.upper_arm_mass * m.upper_arm_com / g.upper_arm + m.lower_link_mass / 2) * gv.dot(e1);
    }
    for (DeltaModel model : {DeltaModel::full, DeltaModel::lumped, DeltaModel::thesis}) {
      DeltaDynamics out;
      ASSERT_EQ(delta_dynamics(g, m, p, Vec3::Zero(), Vec3::Zero(), gv, model, out), Status::ok);
      EXPECT_LT((out.tau - expect).cwiseAbs().maxCoeff(), kDouble ? real(1e-9) : real(2e-6))
          << "model " << int(model) << " at " << p.transpose();
    }
  }
}

// The servos' static load: tau_arm is the dynamics' torque at rest without the payload, and
// the dynamics' torque with a payload m (any offset, any variant) is tau_arm + m s; s is the
// virtual work of the payload's weight, -g.dp/dtheta_i, checked by a central difference of
// the forward kinematics.
TEST(DeltaDynamics, StaticLoadIsArmPlusPayloadTimesJacobianTransposeOfGravity) {
  const DeltaGeometry g = geometry();
  const Vec3 gv(real(0.8), real(-1.3), real(-9.7));  // a tilted airframe
  const Vec3 pts[3] = {Vec3(0, real(0.08), real(-0.18)), Vec3(0, 0, real(-0.18)), Vec3(real(0.03), real(-0.04), real(-0.24))};
  for (const Vec3& p : pts) {
    Vec3 th;
    ASSERT_EQ(delta_ik(g, p, th), Status::ok);
    for (DeltaModel model : {DeltaModel::full, DeltaModel::lumped, DeltaModel::thesis}) {
      Vec3 tau_arm, s;
      ASSERT_EQ(delta_static_load(g, inertia(), th, gv, model, tau_arm, s), Status::ok);
      DeltaInertia none = inertia();
      none.payload_mass = 0;
      DeltaDynamics d0;
      ASSERT_EQ(delta_dynamics(g, none, p, Vec3::Zero(), Vec3::Zero(), gv, model, d0), Status::ok);
      EXPECT_LT((tau_arm - d0.tau).cwiseAbs().maxCoeff(), kDouble ? real(1e-12) : real(2e-6));
      for (real m : {real(0.02), real(0.05), real(0.2)}) {
        for (const Vec3& off : {Vec3(Vec3::Zero()), Vec3(real(0.01), real(-0.02), real(-0.04))}) {
          DeltaInertia mi = inertia(off);
          mi.payload_mass = m;
          DeltaDynamics d;
          ASSERT_EQ(delta_dynamics(g, mi, p, Vec3::Zero(), Vec3::Zero(), gv, model, d), Status::ok);
          EXPECT_LT((tau_arm + m * s - d.tau).cwiseAbs().maxCoeff(), kDouble ? real(1e-12) : real(3e-6))
              << "model " << int(model) << " m " << m << " offset " << off.transpose();
        }
      }
    }
    if (kDouble) {
      Vec3 tau_arm, s;
      ASSERT_EQ(delta_static_load(g, inertia(), th, gv, DeltaModel::full, tau_arm, s), Status::ok);
      const real h = real(1e-6);
      for (int i = 0; i < 3; ++i) {
        Vec3 tp = th, tm = th, pp, pm;
        tp[i] += h;
        tm[i] -= h;
        ASSERT_EQ(delta_fk(g, tp, pp, false), Status::ok);
        ASSERT_EQ(delta_fk(g, tm, pm, false), Status::ok);
        EXPECT_NEAR(s[i], -gv.dot((pp - pm) / (2 * h)), real(1e-7) * std::max(real(1), std::abs(s[i]))) << i;
      }
    }
  }
  Vec3 tau_arm, s;
  EXPECT_EQ(delta_static_load(g, inertia(), Vec3::Constant(std::numeric_limits<real>::quiet_NaN()), gv,
                              DeltaModel::full, tau_arm, s),
            Status::invalid_input);
  EXPECT_TRUE(std::isnan(tau_arm[0]) && std::isnan(s[0]));
}

// The base wrench from the joint forces equals weight minus momentum rate.
TEST(DeltaDynamics, BaseWrenchEqualsMomentumBalance) {
  const DeltaGeometry g = geometry();
  const DeltaInertia m = inertia(Vec3(real(0.004), real(-0.003), real(-0.012)));
  std::mt19937 rng(7);
  std::normal_distribution<double> n01(0, 1);
  for (int k = 0; k < 50; ++k) {
    Vec3 p, v, a;
    traj(0.013 * k, p, v, a);
    v *= real(1 + 0.3 * n01(rng));
    const Vec3 gv(real(n01(rng)), real(n01(rng)), real(-9.81));
    DeltaDynamics out;
    ASSERT_EQ(delta_dynamics(g, m, p, v, a, gv, DeltaModel::full, out, false), Status::ok);
    Vec3 F = Vec3::Zero(), T = Vec3::Zero();
    momentum_wrench(g, m, p, v, a, gv, F, T);
    EXPECT_LT(rel(out.force_D, F), kTolRel) << k;
    EXPECT_LT(rel(out.torque_D, T), kDouble ? kTolRel : real(5e-3)) << k;
  }
}

// The moving parts' first moment, differentiated twice along a trajectory, is the sum of
// m_i a_i, which the dynamics' base force gives independently: force_D = M g - sum m_i a_i.
TEST(DeltaDynamics, FirstMomentSecondDerivativeIsTheBaseForce) {
  if (!kDouble) GTEST_SKIP() << "finite differences of second order need double precision";
  const DeltaGeometry g = geometry();
  const DeltaInertia m = inertia(Vec3(real(0.004), real(-0.003), real(-0.012)));
  const real M = 3 * (m.upper_arm_mass + m.lower_link_mass) + m.platform_mass + m.payload_mass;
  const Vec3 gv(real(0), real(0), real(-9.81));
  const double h = 1e-4;
  for (int k = 0; k < 20; ++k) {
    const double t = 0.021 * k;
    Vec3 mom[3];
    for (int j = 0; j < 3; ++j) {
      Vec3 p, v, a, th;
      traj(t + (j - 1) * h, p, v, a);
      ASSERT_EQ(delta_ik(g, p, th, false), Status::ok);
      ASSERT_EQ(delta_moving_first_moment(g, m, th, mom[j]), Status::ok);
    }
    Vec3 p, v, a, th;
    traj(t, p, v, a);
    DeltaDynamics out;
    ASSERT_EQ(delta_dynamics(g, m, p, v, a, gv, DeltaModel::full, out, false), Status::ok);
    const Vec3 ma = (mom[2] - 2 * mom[1] + mom[0]) / real(h * h);
    EXPECT_LT(rel(ma, M * gv - out.force_D), 1e-5) << k;
  }
  // on the axis the three chains are symmetric: no lateral first moment without a payload offset
  Vec3 th, mom;
  ASSERT_EQ(delta_ik(g, Vec3(0, 0, real(-0.18)), th, false), Status::ok);
  ASSERT_EQ(delta_moving_first_moment(g, inertia(), th, mom), Status::ok);
  EXPECT_LT(std::hypot(mom.x(), mom.y()), 1e-12);
  EXPECT_LT(mom.z(), -real(0.18) * (m.platform_mass + m.payload_mass));  // the links hang below the base too
  Vec3 bad;
  EXPECT_NE(delta_moving_first_moment(g, m, Vec3::Constant(std::numeric_limits<real>::quiet_NaN()), bad), Status::ok);
  EXPECT_FALSE(bad.allFinite());
}

// Actuator power equals the rate of change of the arm's kinetic plus potential energy.
TEST(DeltaDynamics, PowerBalance) {
  const DeltaGeometry g = geometry();
  const DeltaInertia m = inertia(Vec3(0, real(0.01), real(-0.01)));
  const Vec3 gv(real(0.5), 0, real(-9.8));
  const double h = kDouble ? 1e-5 : 1e-3;
  for (double t : {0.01, 0.07, 0.19, 0.33}) {
    Vec3 p, v, a, pp, vp, ap, pm, vm, am;
    traj(t, p, v, a);
    traj(t + h, pp, vp, ap);
    traj(t - h, pm, vm, am);
    DeltaDynamics out;
    ASSERT_EQ(delta_dynamics(g, m, p, v, a, gv, DeltaModel::full, out, false), Status::ok);
    const double power = out.tau.dot(out.joints.theta_dot);
    const double dE = (energy(g, m, pp, vp, gv) - energy(g, m, pm, vm, gv)) / (2 * h);
    EXPECT_NEAR(power, dE, kDouble ? 1e-6 * std::fabs(dE) + 1e-9 : 0.05 * std::fabs(dE) + 1e-3) << t;
  }
}

TEST(DeltaDynamics, VariantsKeepAndDropTheRightTerms) {
  const DeltaGeometry g = geometry();
  const DeltaInertia m = inertia();
  const Vec3 gv(0, 0, real(-9.81));
  Vec3 p, v, a;
  traj(0.11, p, v, a);
  DeltaDynamics full, lumped, thesis;
  ASSERT_EQ(delta_dynamics(g, m, p, v, a, gv, DeltaModel::full, full, false), Status::ok);
  ASSERT_EQ(delta_dynamics(g, m, p, v, a, gv, DeltaModel::lumped, lumped, false), Status::ok);
  ASSERT_EQ(delta_dynamics(g, m, p, v, a, gv, DeltaModel::thesis, thesis, false), Status::ok);
  // the link halves carry the exact linear momentum: force identical
  EXPECT_LT(rel(lumped.force_D, full.force_D), kTolRel);
  EXPECT_LT(rel(thesis.force_D, full.force_D), kTolRel);
  // thesis torques are the lumped ones; eq. 3.9 has no z part
  EXPECT_LT(rel(thesis.tau, lumped.tau), kTolRel);
  EXPECT_NEAR(thesis.torque_D.z(), 0, kDouble ? 1e-15 : 1e-7);
  Vec3 proj = Vec3::Zero();
  for (int i = 0; i < 3; ++i) proj -= thesis.tau[i] * hinge(i);
  EXPECT_LT(rel(thesis.torque_D, proj), kTolRel);
  // on this fast state the links' rotational inertia matters: > 1 % torque difference
  EXPECT_GT(rel(lumped.torque_D, full.torque_D), real(0.01));
}

TEST(DeltaDynamics, SingularAndUnreachableGiveNaN) {
  DeltaDynamics out;
  const Status s = delta_dynamics(geometry(), inertia(), Vec3(0, 0, real(-0.5)), Vec3::Zero(), Vec3::Zero(),
                                  Vec3(0, 0, real(-9.81)), DeltaModel::full, out);
  EXPECT_EQ(s, Status::unreachable);
  EXPECT_TRUE(std::isnan(out.force_D[0]) && std::isnan(out.torque_D[2]) && std::isnan(out.tau[1]));
}

TEST(DeltaDynamics, WrenchToBodyMovesTheMomentPoint) {
  Vec3 fB, tB;
  delta_wrench_to_body(Vec3(0, 0, real(-2)), Vec3(real(0.1), 0, 0), Vec3(real(0.01), 0, real(-0.04)), fB, tB);
  EXPECT_NEAR(fB.z(), -2, 1e-6);
  // r x F = (0.01, 0, -0.04) x (0, 0, -2) = (0, 0.02, 0)
  EXPECT_NEAR(tB.x(), 0.1, 1e-6);
  EXPECT_NEAR(tB.y(), 0.02, 1e-6);
  EXPECT_NEAR(tB.z(), 0, 1e-6);
}

// eq. 3.10: tau_I = J^T (mp + ml) R_WB^T a_W; checked by virtual power with J from the
// finite-difference of FK (independent of the core Jacobian).
TEST(DeltaDynamics, InertiaCancellation) {
  const DeltaGeometry g = geometry();
  const DeltaInertia m = inertia();
  const Vec3 p(real(0.02), real(0.03), real(-0.21));
  const real c = std::cos(real(0.3)), s = std::sin(real(0.3));
  Mat3 R;
  R << c, -s, 0, s, c, 0, 0, 0, 1;
  const Vec3 aW(real(0.5), real(-1), real(2));
  Vec3 tau;
  ASSERT_EQ(delta_inertia_cancellation(g, m, p, aW, R, tau), Status::ok);
  Vec3 th;
  ASSERT_EQ(delta_ik(g, p, th), Status::ok);
  const real h = kDouble ? real(1e-6) : real(1e-3);
  const Vec3 F = (m.platform_mass + m.payload_mass) * (R.transpose() * aW);
  for (int j = 0; j < 3; ++j) {
    Vec3 tp = th, tm = th, pp, pm;
    tp[j] += h;
    tm[j] -= h;
    ASSERT_EQ(delta_fk(g, tp, pp, false), Status::ok);
    ASSERT_EQ(delta_fk(g, tm, pm, false), Status::ok);
    EXPECT_NEAR(tau[j], F.dot((pp - pm) / (2 * h)), kDouble ? 1e-8 : 2e-4);
  }
}

// The pose path (one FK, J_p^-1 by cofactors, the joint motion given) against the path
// from the platform trajectory (inverse kinematics, LU): the same wrench, torques, tensions.
TEST(DeltaDynamics, PosePathAgreesWithTheTrajectoryPath) {
  const DeltaGeometry g = geometry();
  const DeltaInertia m = inertia(Vec3(real(0.01), real(-0.005), 0));
  const Vec3 gv(real(0.8), real(-0.5), real(-9.7));
  const real tol = kDouble ? real(1e-9) : real(1e-3);
  for (int k = 0; k < 40; ++k) {
    Vec3 p, v, a;
    traj(0.013 * k, p, v, a);
    for (DeltaModel model : {DeltaModel::full, DeltaModel::lumped, DeltaModel::thesis}) {
      DeltaDynamics ref;
      ASSERT_EQ(delta_dynamics(g, m, p, v, a, gv, model, ref, false), Status::ok);
      DeltaPose pose;
      ASSERT_EQ(delta_pose(g, ref.joints.theta, pose), Status::ok);
      EXPECT_LT((pose.p_D - p).norm(), kDouble ? 1e-12 : 2e-6);
      EXPECT_LT((pose.Jp_inv * pose.parts.Jp - Mat3::Identity()).norm(), kDouble ? 1e-12 : 1e-5);
      Mat3 J, Jref;
      ASSERT_EQ(delta_jacobian(pose, J), Status::ok);
      ASSERT_EQ(delta_jacobian(g, ref.joints.theta, p, Jref), Status::ok);
      EXPECT_LT((J - Jref).norm(), tol * Jref.norm());
      DeltaDynamics d;
      ASSERT_EQ(delta_dynamics(g, m, pose, ref.joints.theta_dot, ref.joints.theta_ddot, a, gv, model, d), Status::ok);
      const real scale = ref.force_D.norm() + ref.torque_D.norm() / g.lower_arm;
      EXPECT_LT((d.force_D - ref.force_D).norm(), tol * scale);
      EXPECT_LT((d.torque_D - ref.torque_D).norm(), tol * scale * g.lower_arm);
      EXPECT_LT((d.tau - ref.tau).norm(), tol * (ref.tau.norm() + scale * g.upper_arm));
      EXPECT_LT((d.rod_tension - ref.rod_tension).norm(), tol * (ref.rod_tension.norm() + scale));
      Vec3 ti, ti_ref;
      ASSERT_EQ(delta_inertia_cancellation(m, pose, a, ti), Status::ok);
      ASSERT_EQ(delta_inertia_cancellation(g, m, p, a, Mat3::Identity(), ti_ref, false), Status::ok);
      EXPECT_LT((ti - ti_ref).norm(), tol * ti_ref.norm() + (kDouble ? 1e-15 : 1e-8));
    }
  }
  // an arm folded onto its link (J_q_i = 0): singular, as the trajectory path finds it
  DeltaPose pose;
  ASSERT_EQ(delta_pose(g, Vec3(0, 0, 0), pose), Status::ok);
  pose.parts.Jq[1] = 0;
  DeltaDynamics d;
  EXPECT_EQ(delta_dynamics(g, inertia(), pose, Vec3::Zero(), Vec3::Zero(), Vec3::Zero(), gv, DeltaModel::full, d),
            Status::singular);
  EXPECT_FALSE(d.tau.allFinite());
}

namespace {

// A seeded random joint state: angles within the joint limits (poses the forward kinematics
// solves, with |J_q_i| and the rod and couple determinants away from zero), rates,
// accelerations, gravity (a tilted and accelerating airframe) and the platform's
// acceleration that goes with them (the loop closure differentiated twice).
struct RandomState {
  DeltaPose pose;
  Vec3 thd, thdd, a, gv;
};

bool random_state(const DeltaGeometry& g, std::mt19937& rng, RandomState& s) {
  std::uniform_real_distribution<double> th01(g.theta_min, g.theta_max);
  std::normal_distribution<double> n01(0, 1);
  const Vec3 th(real(th01(rng)), real(th01(rng)), real(th01(rng)));
  if (delta_pose(g, th, s.pose) != Status::ok || s.pose.jacobian != Status::ok) return false;
  if (delta_passive_angles(g, s.pose.p_D).cwiseAbs().maxCoeff() > g.passive_max) return false;
  for (int i = 0; i < 3; ++i) {
    s.thd[i] = real(4 * n01(rng));
    s.thdd[i] = real(150 * n01(rng));
  }
  s.gv = Vec3(real(3 * n01(rng)), real(3 * n01(rng)), real(-9.81 + 3 * n01(rng)));
  Vec3 v;
  return delta_platform_motion(g, s.pose, s.thd, s.thdd, v, s.a) == Status::ok;
}

}  // namespace

// The wrench by momentum is the Newton-Euler's force_D and torque_D, every variant, over
// seeded random states, to rounding: 1e-12 of the wrench's scale in double (the float
// tolerance of the pose path in float).
TEST(DeltaDynamics, BaseWrenchByMomentumIsTheNewtonEulerWrench) {
  const DeltaGeometry g = geometry();
  const DeltaInertia m = inertia(Vec3(real(0.006), real(-0.004), real(-0.015)));
  const real tol = kDouble ? real(1e-12) : real(1e-5);
  std::mt19937 rng(2027);
  int n = 0;
  real worst[3] = {0, 0, 0};
  for (int k = 0; k < 3000 && n < 1000; ++k) {
    RandomState st;
    if (!random_state(g, rng, st)) continue;
    ++n;
    for (DeltaModel model : {DeltaModel::full, DeltaModel::lumped, DeltaModel::thesis}) {
      DeltaDynamics ref;
      ASSERT_EQ(delta_dynamics(g, m, st.pose, st.thd, st.thdd, st.a, st.gv, model, ref), Status::ok) << k;
      Vec3 F, T, Fu, Tu;
      ASSERT_EQ(delta_base_wrench(g, m, st.pose, st.thd, st.thdd, st.a, st.gv, model, F, T), Status::ok);
      ASSERT_EQ(delta_base_wrench_unchecked(g, m, st.pose, st.thd, st.thdd, st.a, st.gv, model, Fu, Tu), Status::ok);
      EXPECT_TRUE(Fu == F && Tu == T);
      // the scale: the wrench's terms (weights and inertial forces, their moments over l)
      const real scale = ref.force_D.norm() + ref.torque_D.norm() / g.lower_arm +
                         (m.platform_mass + m.payload_mass + 3 * (m.upper_arm_mass + m.lower_link_mass)) *
                             (st.gv.norm() + st.a.norm());
      const real e = std::max((F - ref.force_D).norm(), (T - ref.torque_D).norm() / g.lower_arm) / scale;
      worst[int(model)] = std::max(worst[int(model)], e);
      EXPECT_LT(e, tol) << "model " << int(model) << " state " << k;
    }
  }
  EXPECT_EQ(n, 1000);
  std::printf("momentum vs Newton-Euler, worst relative error (full, lumped, thesis): %.2g %.2g %.2g\n",
              double(worst[0]), double(worst[1]), double(worst[2]));
}

// The lumped and thesis torques by virtual work are the Newton-Euler's (massless rods).
TEST(DeltaDynamics, LumpedTorquesByVirtualWorkAreTheNewtonEulerTorques) {
  const DeltaGeometry g = geometry();
  const DeltaInertia m = inertia(Vec3(real(0.006), real(-0.004), real(-0.015)));
  const real tol = kDouble ? real(1e-12) : real(1e-5);
  std::mt19937 rng(31);
  int n = 0;
  real worst = 0;
  for (int k = 0; k < 3000 && n < 1000; ++k) {
    RandomState st;
    if (!random_state(g, rng, st)) continue;
    ++n;
    Vec3 tau;
    ASSERT_EQ(delta_lumped_torques(g, m, st.pose, st.thdd, st.a, st.gv, tau), Status::ok);
    for (DeltaModel model : {DeltaModel::lumped, DeltaModel::thesis}) {
      DeltaDynamics ref;
      ASSERT_EQ(delta_dynamics(g, m, st.pose, st.thd, st.thdd, st.a, st.gv, model, ref), Status::ok);
      // the scale: the torques' terms, the arms' inertial and weight moments and J^T of
      // the platform group's force (|J| ~ L)
      const real scale = ref.tau.norm() + (m.upper_arm_inertia * st.thdd.norm()) +
                         (m.platform_mass + m.payload_mass + 3 * (m.upper_arm_mass + m.lower_link_mass)) *
                             (st.gv.norm() + st.a.norm()) * g.upper_arm;
      const real e = (tau - ref.tau).norm() / scale;
      worst = std::max(worst, e);
      EXPECT_LT(e, tol) << "model " << int(model) << " state " << k;
    }
  }
  EXPECT_EQ(n, 1000);
  std::printf("virtual work vs Newton-Euler torques, worst relative error: %.2g\n", double(worst));
}

// The static load is the Newton-Euler's torque at rest without the payload, every variant,
// at random poses and gravities.
TEST(DeltaDynamics, StaticLoadIsTheNewtonEulerTorqueAtRest) {
  const DeltaGeometry g = geometry();
  const DeltaInertia m = inertia(Vec3(real(0.006), real(-0.004), real(-0.015)));
  DeltaInertia none = m;
  none.payload_mass = 0;
  none.payload_offset.setZero();
  std::mt19937 rng(5);
  int n = 0;
  for (int k = 0; k < 1000 && n < 300; ++k) {
    RandomState st;
    if (!random_state(g, rng, st)) continue;
    ++n;
    for (DeltaModel model : {DeltaModel::full, DeltaModel::lumped, DeltaModel::thesis}) {
      Vec3 tau_arm, s;
      ASSERT_EQ(delta_static_load(g, m, st.pose.theta, st.gv, model, tau_arm, s), Status::ok);
      DeltaDynamics ref;
      ASSERT_EQ(delta_dynamics(g, none, st.pose, Vec3::Zero(), Vec3::Zero(), Vec3::Zero(), st.gv, model, ref),
                Status::ok);
      EXPECT_LT((tau_arm - ref.tau).cwiseAbs().maxCoeff(), kDouble ? real(1e-12) : real(2e-6))
          << "model " << int(model) << " state " << k;
    }
  }
  EXPECT_EQ(n, 300);
}

// Finite inputs whose torques overflow: invalid_input (the pose is fine), NaN; singular stays
// the pose's verdict.
TEST(DeltaDynamics, OverflowFromFiniteInputsIsInvalidInput) {
  const DeltaGeometry g = geometry();
  DeltaInertia m = inertia(Vec3::Zero());
  m.platform_mass = real(1e30);  // valid, and times the largest finite accelerations: no finite torque
  DeltaPose pose;
  ASSERT_EQ(delta_pose(g, Vec3(real(0.5), real(0.6), real(0.7)), pose), Status::ok);
  const real big = std::numeric_limits<real>::max() / 2;
  Vec3 tau_arm, s, tau_I;
  EXPECT_EQ(delta_static_load(g, m, pose.theta, Vec3(0, 0, -big), DeltaModel::full, tau_arm, s),
            Status::invalid_input);
  EXPECT_EQ(delta_inertia_cancellation(m, pose, Vec3(big, big, big), tau_I), Status::invalid_input);
  EXPECT_TRUE(tau_I.array().isNaN().all());
  ASSERT_EQ(delta_inertia_cancellation(m, pose, Vec3(1, 2, 3), tau_I), Status::ok);
  EXPECT_TRUE(tau_I.allFinite());
}

// Status and outputs where the Newton-Euler fails: the same status, NaN.
TEST(DeltaDynamics, BaseWrenchFailsWhereTheNewtonEulerDoes) {
  const DeltaGeometry g = geometry();
  const Vec3 gv(0, 0, real(-9.81));
  const real nan = std::numeric_limits<real>::quiet_NaN();
  DeltaPose pose;
  ASSERT_EQ(delta_pose(g, Vec3(real(0.2), real(0.3), real(0.4)), pose), Status::ok);
  const Vec3 thd(real(1), real(-2), real(0.5)), thdd(real(10), real(20), real(-5)), a(real(0.1), real(2), real(-1));
  const auto same = [&](const DeltaInertia& m, const DeltaPose& ps, const Vec3& td, const Vec3& tdd, const Vec3& ad,
                        const Vec3& gg, Status want) {
    for (DeltaModel model : {DeltaModel::full, DeltaModel::lumped, DeltaModel::thesis}) {
      DeltaDynamics ref;
      Vec3 F, T, tau;
      EXPECT_EQ(delta_dynamics(g, m, ps, td, tdd, ad, gg, model, ref), want);
      EXPECT_EQ(delta_base_wrench(g, m, ps, td, tdd, ad, gg, model, F, T), want) << int(model);
      EXPECT_TRUE(F.array().isNaN().all() && T.array().isNaN().all());
      EXPECT_EQ(delta_lumped_torques(g, m, ps, tdd, ad, gg, tau), want);
      EXPECT_TRUE(tau.array().isNaN().all());
    }
  };
  same(inertia(), pose, thd, thdd, a, Vec3(nan, 0, real(-9.81)), Status::invalid_input);
  same(inertia(), pose, thd, Vec3(0, nan, 0), a, gv, Status::invalid_input);
  same(inertia(), pose, thd, thdd, Vec3(0, 0, std::numeric_limits<real>::infinity()), gv, Status::invalid_input);
  DeltaInertia bad = inertia();
  bad.platform_mass = -1;
  same(bad, pose, thd, thdd, a, gv, Status::invalid_input);
  // an arm folded onto its link (J_q_i = 0), the rods coplanar (det J_p = 0)
  DeltaPose folded = pose;
  folded.parts.Jq[1] = 0;
  same(inertia(), folded, thd, thdd, a, gv, Status::singular);
  DeltaPose flat = pose;
  flat.det_Jp = 0;
  same(inertia(), flat, thd, thdd, a, gv, Status::singular);
  // the couple axes coplanar, det [u_i x s^_i] = 0 with the rods not (beyond the joint
  // limits: within them det [u_i x s^_i] > 0.4 here): a root of it found by bisection
  // between two poses of opposite sign
  const auto det_w = [&](const DeltaPose& ps) {
    Vec3 w[3];
    for (int i = 0; i < 3; ++i) w[i] = hinge(i).cross(ps.parts.Jp.row(i).transpose() / g.lower_arm);
    return w[0].dot(w[1].cross(w[2]));
  };
  const real l3 = g.lower_arm * g.lower_arm * g.lower_arm;
  const auto regular = [&](const Vec3& th, DeltaPose& ps) {
    return delta_pose(g, th, ps) == Status::ok && std::fabs(ps.det_Jp / l3) > real(0.1) &&
           ps.parts.Jq.cwiseAbs().minCoeff() > real(0.1) * g.upper_arm * g.lower_arm;
  };
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> wide(-1.5, 3.0);
  bool found = false;
  for (int k = 0; k < 2000 && !found; ++k) {
    Vec3 t0(real(wide(rng)), real(wide(rng)), real(wide(rng))), t1(real(wide(rng)), real(wide(rng)), real(wide(rng)));
    DeltaPose p0, p1;
    if (!regular(t0, p0) || !regular(t1, p1) || !(det_w(p0) > 0 && det_w(p1) < 0)) continue;
    bool ok = true;
    for (int it = 0; it < 60 && ok; ++it) {
      const Vec3 tm = (t0 + t1) / 2;
      DeltaPose pm;
      ok = regular(tm, pm);
      (det_w(pm) > 0 ? t0 : t1) = tm;
    }
    DeltaPose ps;
    if (!ok || !regular(t0, ps)) continue;
    found = true;
    EXPECT_LT(std::fabs(det_w(ps)), kDouble ? real(1e-12) : real(1e-5));
    same(inertia(), ps, thd, thdd, a, gv, Status::singular);
  }
  EXPECT_TRUE(found);
  // the unchecked form: a non-finite gravity still fails, with NaN outputs
  for (DeltaModel model : {DeltaModel::full, DeltaModel::lumped, DeltaModel::thesis}) {
    Vec3 F, T;
    EXPECT_EQ(delta_base_wrench_unchecked(g, inertia(), pose, thd, thdd, a, Vec3(0, 0, nan), model, F, T),
              Status::invalid_input);
    EXPECT_TRUE(F.array().isNaN().all() && T.array().isNaN().all());
  }
}

namespace {
// Angular momentum of the moving parts about the D origin (test reference):
//   sum_b c_b x m_b v_b + H_b, upper arm H_c = (I1 - m1 l1c^2) thetadot u, rod H_c = I2 w.
Vec3 angular_momentum(const DeltaGeometry& g, const DeltaInertia& m, const Vec3& p, const Vec3& v) {
  DeltaJointMotion jm;
  EXPECT_EQ(delta_joint_motion(g, p, v, Vec3::Zero(), jm, false), Status::ok);
  const real L = g.upper_arm, l = g.lower_arm, k1 = m.upper_arm_com / L;
  const real M = m.platform_mass + m.payload_mass;
  const Vec3 cp = p + m.payload_offset * (m.payload_mass / M);
  Vec3 H = cp.cross(M * v);
  for (int i = 0; i < 3; ++i) {
    const real th = jm.theta[i], td = jm.theta_dot[i];
    const Vec3 r = radial(i), B = g.base_radius * r;
    const Vec3 E = B + L * (std::cos(th) * r - std::sin(th) * Vec3::UnitZ());
    const Vec3 Ed = td * L * (-std::sin(th) * r - std::cos(th) * Vec3::UnitZ());
    const real Ic = m.upper_arm_inertia - m.upper_arm_mass * m.upper_arm_com * m.upper_arm_com;
    H += (B + k1 * (E - B)).cross(m.upper_arm_mass * k1 * Ed) + Ic * td * hinge(i);
    const Vec3 P = p + g.platform_radius * r, s = P - E, sd = v - Ed;
    H += ((E + P) / 2).cross(m.lower_link_mass * (Ed + v) / 2) + m.lower_link_inertia * s.cross(sd) / (l * l);
  }
  return H;
}
}  // namespace

// Along a trajectory, the momentum wrench's torque is the moving parts' weight moment minus
// the rate of change of their angular momentum, by central differences of it (full model),
// and its force the weight minus the second difference of the first moment.
TEST(DeltaDynamics, BaseWrenchByMomentumMatchesFiniteDifferencesOfTheMomentum) {
  if (!kDouble) GTEST_SKIP() << "finite differences need double precision";
  const DeltaGeometry g = geometry();
  const DeltaInertia m = inertia(Vec3(real(0.004), real(-0.003), real(-0.012)));
  const real Mtot = 3 * (m.upper_arm_mass + m.lower_link_mass) + m.platform_mass + m.payload_mass;
  const Vec3 gv(real(0.7), real(-0.4), real(-9.81));
  const double h = 1e-5, h2 = 1e-4;
  for (int k = 0; k < 20; ++k) {
    const double t = 0.021 * k;
    Vec3 p, v, a, pp, vp, ap, pm, vm, am;
    traj(t, p, v, a);
    traj(t + h, pp, vp, ap);
    traj(t - h, pm, vm, am);
    const Vec3 Hdot = (angular_momentum(g, m, pp, vp) - angular_momentum(g, m, pm, vm)) / real(2 * h);
    Vec3 th, mom, mom_p, mom_m, thp, thm;
    ASSERT_EQ(delta_ik(g, p, th, false), Status::ok);
    ASSERT_EQ(delta_moving_first_moment(g, m, th, mom), Status::ok);
    Vec3 p2, v2, a2;
    traj(t + h2, p2, v2, a2);
    ASSERT_EQ(delta_ik(g, p2, thp, false), Status::ok);
    ASSERT_EQ(delta_moving_first_moment(g, m, thp, mom_p), Status::ok);
    traj(t - h2, p2, v2, a2);
    ASSERT_EQ(delta_ik(g, p2, thm, false), Status::ok);
    ASSERT_EQ(delta_moving_first_moment(g, m, thm, mom_m), Status::ok);
    // sum_b c_b x m_b g = (first moment) x g
    const Vec3 T_fd = mom.cross(gv) - Hdot;
    const Vec3 F_fd = Mtot * gv - (mom_p - 2 * mom + mom_m) / real(h2 * h2);
    DeltaJointMotion jm;
    ASSERT_EQ(delta_joint_motion(g, p, v, a, jm, false), Status::ok);
    DeltaPose pose;
    ASSERT_EQ(delta_pose(g, th, pose), Status::ok);
    Vec3 F, T;
    ASSERT_EQ(delta_base_wrench(g, m, pose, jm.theta_dot, jm.theta_ddot, a, gv, DeltaModel::full, F, T), Status::ok);
    EXPECT_LT(rel(T, T_fd), 1e-7) << k;
    EXPECT_LT(rel(F, F_fd), 1e-5) << k;
  }
}
