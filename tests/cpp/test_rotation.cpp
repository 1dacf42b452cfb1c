// Attitude conversions (dq/rotation.hpp) and the ESC map, run for dq::real =
// double and = float: round trips euler -> R -> quaternion -> euler, the
// gimbal-lock branch, the ESC command's clip and NaN safety.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include "dq/ee_hold.hpp"
#include "dq/mixer.hpp"
#include "dq/rotation.hpp"

using namespace dq;

namespace {
constexpr bool kDouble = sizeof(real) == 8;

// The quaternion (w, x, y, z) of a rotation matrix (Shepperd's method): an
// independent route back to q.
Vec4 quat_of(const Mat3& R) {
  const double tr = double(R(0, 0) + R(1, 1) + R(2, 2));
  Vec4 q;
  if (tr > 0) {
    const double s = 2 * std::sqrt(tr + 1);
    q << real(0.25 * s), real((R(2, 1) - R(1, 2)) / s), real((R(0, 2) - R(2, 0)) / s), real((R(1, 0) - R(0, 1)) / s);
  } else {
    int i = 0;
    for (int k = 1; k < 3; ++k)
      if (R(k, k) > R(i, i)) i = k;
    const int j = (i + 1) % 3, k = (i + 2) % 3;
    const double s = 2 * std::sqrt(1 + double(R(i, i) - R(j, j) - R(k, k)));
    q[0] = real((R(k, j) - R(j, k)) / s);
    q[1 + i] = real(0.25 * s);
    q[1 + j] = real((R(j, i) + R(i, j)) / s);
    q[1 + k] = real((R(k, i) + R(i, k)) / s);
  }
  return q;
}
}  // namespace

TEST(Rotation, EulerQuaternionRoundTrip) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> ang(-3.1, 3.1), pit(-1.5, 1.5);
  const real tol = kDouble ? real(1e-12) : real(2e-4);
  for (int n = 0; n < 2000; ++n) {
    const Vec3 rpy(real(ang(rng)), real(pit(rng)), real(ang(rng)));
    const Mat3 R = rotation_from_euler(rpy);
    const Vec4 q = quat_of(R);
    EXPECT_LT((rotation_from_quat(q) - R).cwiseAbs().maxCoeff(), tol);
    EXPECT_LT((rotation_from_quat(real(-2.5) * q) - R).cwiseAbs().maxCoeff(), tol);  // any length, either sign
    EXPECT_LT((euler_from_quat(q) - rpy).cwiseAbs().maxCoeff(), 10 * tol) << rpy.transpose();
  }
}

TEST(Rotation, GimbalLockGivesAnAngleSetOfTheSameRotation) {
  for (const real pitch : {real(kPi / 2), real(-kPi / 2)}) {
    for (const real roll : {real(0.3), real(-2.0)}) {
      const Mat3 R = rotation_from_euler(Vec3(roll, pitch, real(1.1)));
      const Vec3 e = euler_from_rotation(R);
      EXPECT_TRUE(e.allFinite());
      EXPECT_EQ(e[2], 0);  // yaw folded into roll at the lock
      EXPECT_LT((rotation_from_euler(e) - R).cwiseAbs().maxCoeff(), kDouble ? real(1e-12) : real(1e-5));
    }
  }
}

TEST(Rotation, EscCommandIsTheInverseSpeedMapClippedAndNanSafe) {
  EXPECT_FLOAT_EQ(esc_command(700, 1400, real(11.1), real(11.1)), real(0.5));
  EXPECT_FLOAT_EQ(esc_command(700, 1400, real(22.2), real(11.1)), real(0.25));
  EXPECT_EQ(esc_command(1e5, 1400, real(11.1), real(11.1)), 1);
  EXPECT_EQ(esc_command(-5, 1400, real(11.1), real(11.1)), 0);
  EXPECT_EQ(esc_command(std::numeric_limits<real>::quiet_NaN(), 1400, real(11.1), real(11.1)), 0);
  EXPECT_EQ(esc_command(700, 1400, std::numeric_limits<real>::quiet_NaN(), real(11.1)), 0);
}

TEST(Rotation, EeTargetFromSetpointTurnsTheArmWithTheYaw) {
  const Vec3 t = ee_target_from_setpoint(Vec3(1, 2, 3), real(kPi / 2), Vec3(0, 0, real(-0.04)),
                                         Vec3(real(0.1), 0, real(-0.18)));
  EXPECT_LT((t - Vec3(1, real(2.1), real(2.78))).cwiseAbs().maxCoeff(), kDouble ? real(1e-15) : real(1e-6));
}
