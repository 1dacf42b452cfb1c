// Delta kinematics properties, run for dq::real = double and = float.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "dq/delta_kinematics.hpp"

using namespace dq;

namespace {

constexpr bool kDouble = sizeof(real) == 8;
// Tolerances: double near machine precision; float scaled by its epsilon.
constexpr real kTolPos = kDouble ? real(1e-12) : real(3e-6);      // [m]
constexpr real kTolAngle = kDouble ? real(1e-10) : real(2e-3);    // [rad]
constexpr real kTolJacRel = kDouble ? real(1e-6) : real(2e-2);    // relative

DeltaGeometry reference_geometry() {
  const real deg = kPi / 180;
  return DeltaGeometry{real(0.07), real(0.025), real(0.10), real(0.20), -20 * deg, 80 * deg, 81 * deg};
}

// Seeded random reachable points: sample joint angles within limits, keep
// those whose FK exists and whose IK gives back the same branch.
std::vector<std::pair<Vec3, Vec3>> reachable_samples(int n, unsigned seed) {
  const DeltaGeometry g = reference_geometry();
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(g.theta_min, g.theta_max);
  std::vector<std::pair<Vec3, Vec3>> out;
  while (static_cast<int>(out.size()) < n) {
    Vec3 th(real(u(rng)), real(u(rng)), real(u(rng)));
    Vec3 p;
    if (delta_fk(g, th, p, true) != Status::ok) continue;
    Vec3 th2;
    if (delta_ik(g, p, th2, true) != Status::ok) continue;
    if ((th2 - th).cwiseAbs().maxCoeff() > real(1e-3)) continue;  // knee-in configuration
    out.emplace_back(p, th2);
  }
  return out;
}

}  // namespace

TEST(DeltaKinematics, ValidateRejectsBadGeometry) {
  DeltaGeometry g = reference_geometry();
  EXPECT_EQ(validate(g), Status::ok);
  DeltaGeometry b = g;
  b.upper_arm = -1;
  EXPECT_EQ(validate(b), Status::invalid_input);
  b = g;
  b.lower_arm = std::numeric_limits<real>::quiet_NaN();
  EXPECT_EQ(validate(b), Status::invalid_input);
  b = g;
  b.theta_min = b.theta_max;
  EXPECT_EQ(validate(b), Status::invalid_input);
  b = g;
  b.passive_max = 2;
  EXPECT_EQ(validate(b), Status::invalid_input);
  b = g;
  b.base_radius = real(1.0);  // lower link cannot reach the platform
  EXPECT_EQ(validate(b), Status::invalid_input);
}

TEST(DeltaKinematics, SymmetricPointBelowCentre) {
  const DeltaGeometry g = reference_geometry();
  Vec3 th;
  ASSERT_EQ(delta_ik(g, Vec3(0, 0, real(-0.18)), th), Status::ok);
  EXPECT_NEAR(th[0], th[1], kTolAngle);
  EXPECT_NEAR(th[0], th[2], kTolAngle);
  // Hand check in the arm plane: elbow at (R + L c, -L s), joint at (r, z):
  // (r - R - L c)^2 + (z + L s)^2 = l^2.
  const real c = std::cos(th[0]), s = std::sin(th[0]);
  const real r1 = g.platform_radius - g.base_radius - g.upper_arm * c;
  const real r2 = real(-0.18) + g.upper_arm * s;
  EXPECT_NEAR(std::sqrt(r1 * r1 + r2 * r2), g.lower_arm, kTolPos * 10);
  // Knee-out: the elbow lies radially outside the hinge for this point.
  EXPECT_GT(c, 0);
}

TEST(DeltaKinematics, RoundTripAndLoopClosure) {
  const DeltaGeometry g = reference_geometry();
  const auto samples = reachable_samples(5000, 1234u);
  real worst_fk = 0, worst_loop = 0, worst_ik = 0;
  for (const auto& [p, th] : samples) {
    Vec3 p2;
    ASSERT_EQ(delta_fk(g, th, p2, true), Status::ok);
    worst_fk = std::max(worst_fk, (p2 - p).cwiseAbs().maxCoeff());
    for (int i = 0; i < 3; ++i) {
      const Vec3 joint = p + Vec3(kDeltaCos[i], kDeltaSin[i], 0) * g.platform_radius;
      const real len = (joint - delta_elbow(g, i, th[i])).norm();
      worst_loop = std::max(worst_loop, std::fabs(len - g.lower_arm));
    }
    Vec3 th3;
    ASSERT_EQ(delta_ik(g, p2, th3, true), Status::ok);
    worst_ik = std::max(worst_ik, (th3 - th).cwiseAbs().maxCoeff());
  }
  EXPECT_LT(worst_fk, kTolPos);
  EXPECT_LT(worst_loop, kTolPos);
  EXPECT_LT(worst_ik, kTolAngle);
}

TEST(DeltaKinematics, JacobianMatchesFiniteDifferences) {
  const DeltaGeometry g = reference_geometry();
  const auto samples = reachable_samples(2000, 99u);
  const real h = kDouble ? real(1e-6) : real(2e-3);
  real worst = 0;
  for (const auto& [p, th] : samples) {
    Mat3 J, Jfd;
    ASSERT_EQ(delta_jacobian(g, th, p, J), Status::ok);
    for (int k = 0; k < 3; ++k) {
      Vec3 tp = th, tm = th;
      tp[k] += h;
      tm[k] -= h;
      Vec3 pp, pm;
      ASSERT_EQ(delta_fk(g, tp, pp, false), Status::ok);
      ASSERT_EQ(delta_fk(g, tm, pm, false), Status::ok);
      Jfd.col(k) = (pp - pm) / (2 * h);
    }
    worst = std::max(worst, (J - Jfd).norm() / J.norm());
    Mat3 Jinv;
    ASSERT_EQ(delta_inverse_jacobian(g, th, p, Jinv), Status::ok);
    EXPECT_LT((Jinv * J - Mat3::Identity()).norm(), kDouble ? real(1e-9) : real(1e-3));
  }
  EXPECT_LT(worst, kTolJacRel);
}

TEST(DeltaKinematics, JointMotionMatchesDifferentiatedIk) {
  // Platform along a smooth curve p(t); compare theta_dot, theta_ddot with
  // central differences of IK.
  const DeltaGeometry g = reference_geometry();
  auto p_of = [](real t) {
    return Vec3(real(0.03) * std::sin(3 * t), real(0.04) * std::cos(2 * t), real(-0.17) + real(0.02) * std::sin(5 * t));
  };
  auto v_of = [](real t) {
    return Vec3(real(0.09) * std::cos(3 * t), real(-0.08) * std::sin(2 * t), real(0.10) * std::cos(5 * t));
  };
  auto a_of = [](real t) {
    return Vec3(real(-0.27) * std::sin(3 * t), real(-0.16) * std::cos(2 * t), real(-0.5) * std::sin(5 * t));
  };
  const real h = kDouble ? real(1e-4) : real(1e-2);
  real worst_v = 0, worst_a = 0;
  for (int k = 0; k < 200; ++k) {
    const real t = real(0.01) * k;
    DeltaJointMotion m;
    ASSERT_EQ(delta_joint_motion(g, p_of(t), v_of(t), a_of(t), m), Status::ok);
    Vec3 tp, t0, tm;
    ASSERT_EQ(delta_ik(g, p_of(t + h), tp), Status::ok);
    ASSERT_EQ(delta_ik(g, p_of(t), t0), Status::ok);
    ASSERT_EQ(delta_ik(g, p_of(t - h), tm), Status::ok);
    worst_v = std::max(worst_v, ((tp - tm) / (2 * h) - m.theta_dot).cwiseAbs().maxCoeff());
    worst_a = std::max(worst_a, ((tp - 2 * t0 + tm) / (h * h) - m.theta_ddot).cwiseAbs().maxCoeff());
  }
  EXPECT_LT(worst_v, kDouble ? real(1e-7) : real(5e-2));
  EXPECT_LT(worst_a, kDouble ? real(1e-5) : real(5.0));
}

TEST(DeltaKinematics, UnreachableAndLimits) {
  const DeltaGeometry g = reference_geometry();
  Vec3 th;
  EXPECT_EQ(delta_ik(g, Vec3(0, 0, real(-0.5)), th), Status::unreachable);
  EXPECT_TRUE(std::isnan(th[0]) && std::isnan(th[1]) && std::isnan(th[2]));
  EXPECT_EQ(delta_ik(g, Vec3(real(NAN), 0, real(-0.18)), th), Status::invalid_input);  // NaN, not out of reach
  // Straight below, high up: reachable (theta about -31 deg) but beyond theta_min.
  EXPECT_EQ(delta_ik(g, Vec3(0, 0, real(-0.10)), th), Status::joint_limit);
  EXPECT_EQ(delta_ik(g, Vec3(0, 0, real(-0.10)), th, false), Status::ok);
  EXPECT_NEAR(th[0], real(-0.5378), real(1e-3));
  // Too close to the base for the links to fold: unreachable.
  EXPECT_EQ(delta_ik(g, Vec3(0, 0, real(-0.06)), th), Status::unreachable);
  // Far sideways along arm 0's hinge axis: the passive joints swing too much.
  Vec3 p(real(0.17), 0, real(-0.12));
  Status s = delta_ik(g, p, th);
  EXPECT_TRUE(s == Status::passive_limit || s == Status::unreachable || s == Status::joint_limit);
  Vec3 beta = delta_passive_angles(g, Vec3(0, 0, real(-0.18)));
  EXPECT_LT(beta.cwiseAbs().maxCoeff(), kTolAngle);
  Vec3 p2;
  EXPECT_EQ(delta_fk(g, Vec3(real(NAN), 0, 0), p2), Status::invalid_input);
  // Short lower links cannot close over centres 0.145 m from the axis.
  DeltaGeometry shortl = g;
  shortl.lower_arm = real(0.05);
  ASSERT_EQ(validate(shortl), Status::ok);
  EXPECT_EQ(delta_fk(shortl, Vec3(0, 0, 0), p2, false), Status::unreachable);
  EXPECT_TRUE(std::isnan(p2[2]));
}

TEST(DeltaKinematics, BoundaryAndSingularConfigurationsAreFinite) {
  const DeltaGeometry g = reference_geometry();
  // Arm 0 fully stretched: platform joint at distance L + l from the hinge in
  // its plane (discriminant zero). IK must return a finite angle.
  const real reach = g.upper_arm + g.lower_arm;
  const real ang = real(1.1);
  // arm 0 plane is the -y direction: local x = -y_D.
  const Vec3 hinge0 = Vec3(0, -g.base_radius, 0);
  Vec3 p = hinge0 + Vec3(0, -reach * std::cos(ang), -reach * std::sin(ang)) + Vec3(0, g.platform_radius, 0);
  real th0 = 0;
  Status s = delta_ik_arm(g, 0, p, th0);
  if (s == Status::ok) {
    EXPECT_TRUE(std::isfinite(th0));
    EXPECT_NEAR(th0, ang, kDouble ? real(1e-5) : real(2e-2));
  } else {
    EXPECT_EQ(s, Status::unreachable);  // rounding put it just outside
  }
  // Inverse Jacobian at the stretched arm is flagged, never silent NaN.
  Vec3 th(ang, real(0.3), real(0.3));
  Mat3 Jinv;
  Status sj = delta_inverse_jacobian(g, th, p, Jinv);
  if (sj == Status::ok) EXPECT_TRUE(Jinv.allFinite());
  else EXPECT_EQ(sj, Status::singular);
  DeltaSingularity m = delta_singularity(g, th, p);
  EXPECT_TRUE(std::isfinite(m.jq_min));
  EXPECT_LT(m.jq_min, real(1e-3));
  // All three sphere centres at one point (cos theta = -(R - r) / L): the
  // intersection is a whole sphere; FK reports singular and NaN, not garbage.
  const real tc = std::acos(-(g.base_radius - g.platform_radius) / g.upper_arm);
  Vec3 pf;
  EXPECT_EQ(delta_fk(g, Vec3(tc, tc, tc), pf, false), Status::singular);
  EXPECT_TRUE(std::isnan(pf[0]));
}

// delta_ik decides the passive bound l sin(passive_max) without the sine where sin(x) >=
// 2x/pi settles it: its verdicts equal the batch's, which compares with the sine made once,
// for bounds from tight to none, on points in and beyond them.
TEST(DeltaKinematics, PassiveBoundVerdictsEqualTheDirectComparison) {
  std::mt19937 rng(23);
  std::uniform_real_distribution<double> u(-1, 1);
  int passive = 0, ok = 0;
  for (double pmax : {0.05, 0.3, 0.8, 81 * M_PI / 180, M_PI / 2}) {
    DeltaGeometry g = reference_geometry();
    g.theta_min = real(-1.5);
    g.theta_max = real(1.5);
    g.passive_max = real(pmax);
    for (int k = 0; k < 3000; ++k) {
      const Vec3 p(real(0.15 * u(rng)), real(0.15 * u(rng)), real(-0.17 + 0.06 * u(rng)));
      Vec3 th, thb;
      Status sb;
      const Status s = delta_ik(g, p, th, true);
      delta_ik_batch(g, p.data(), thb.data(), &sb, 1, true, nullptr);
      ASSERT_EQ(s, sb) << pmax << " " << p.transpose();
      passive += s == Status::passive_limit;
      ok += s == Status::ok;
    }
  }
  EXPECT_GT(passive, 100);
  EXPECT_GT(ok, 100);
}
