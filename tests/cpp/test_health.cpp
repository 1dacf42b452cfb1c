// Health monitor (dq/health.hpp) and the IK's assembly-mode check, run for
// dq::real = double and = float.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "dq/delta_kinematics.hpp"
#include "dq/health.hpp"

using namespace dq;

namespace {

HealthInput nominal_input() {
  HealthInput in;
  in.dt = real(0.002);
  in.battery_V = real(11.6);
  in.pos_W = Vec3(0, 0, 1);
  in.arm_angle = Vec3(real(0.5), real(0.5), real(0.5));
  in.arm_cmd = in.arm_angle;
  in.has_arm = true;
  return in;
}

}  // namespace

TEST(Health, NominalRaisesNothing) {
  const HealthParams p = reference_health_params();
  ASSERT_EQ(validate(p), Status::ok);
  HealthState s;
  health_reset(s);
  for (int k = 0; k < 5000; ++k) {
    const HealthOutput o = health_update(p, s, nominal_input());
    ASSERT_EQ(o.flags, 0u);
    ASSERT_FALSE(o.landing || o.arm_frozen);
  }
}

TEST(Health, LowBatteryLandsAfterTheHoldTimeAndDescendsAtTheRate) {
  const HealthParams p = reference_health_params();
  HealthState s;
  health_reset(s);
  HealthInput in = nominal_input();
  in.battery_V = p.cells * p.v_land_cell - real(0.01);
  const int hold = int(std::ceil(p.v_time / in.dt));
  HealthOutput o;
  for (int k = 0; k < hold - 2; ++k) o = health_update(p, s, in);
  EXPECT_FALSE(o.landing);  // a short sag is not a low battery
  for (int k = 0; k < 4; ++k) o = health_update(p, s, in);
  ASSERT_TRUE(o.landing);
  EXPECT_TRUE(o.flags & kHealthBatteryLow);
  EXPECT_TRUE(o.arm_frozen);  // no arm motion while landing
  const real z0 = o.land_sp_W.z();
  for (int k = 0; k < 500; ++k) o = health_update(p, s, in);
  EXPECT_NEAR(z0 - o.land_sp_W.z(), p.land_rate * 500 * in.dt, real(1e-4));
  EXPECT_NEAR(o.land_vel_W.z(), -p.land_rate, real(1e-6));
  in.battery_V = real(12.6);  // the pack recovers on the way down: still landing
  o = health_update(p, s, in);
  EXPECT_TRUE(o.landing);
}

TEST(Health, SilentServoFreezesTheArmAtItsLastCommand) {
  const HealthParams p = reference_health_params();
  HealthState s;
  health_reset(s);
  HealthInput in = nominal_input();
  in.arm_angle[1] = std::numeric_limits<real>::quiet_NaN();
  HealthOutput o;
  for (int k = 0; k * in.dt < p.arm_timeout - in.dt; ++k) o = health_update(p, s, in);
  EXPECT_FALSE(o.arm_frozen);
  for (int k = 0; k < 3; ++k) o = health_update(p, s, in);
  ASSERT_TRUE(o.arm_frozen);
  EXPECT_TRUE(o.flags & kHealthArmSilent);
  EXPECT_TRUE(o.frozen_cmd.isApprox(in.arm_cmd));
  in.arm_cmd = Vec3(1, 1, 1);  // later commands do not move the frozen arm
  o = health_update(p, s, in);
  EXPECT_TRUE(o.frozen_cmd.isApprox(Vec3(real(0.5), real(0.5), real(0.5))));
}

TEST(Health, StuckServoIsDetectedFromItsTrackingError) {
  const HealthParams p = reference_health_params();
  HealthState s;
  health_reset(s);
  HealthInput in = nominal_input();
  in.arm_cmd[0] = in.arm_angle[0] + p.arm_error * 2;
  HealthOutput o;
  for (int k = 0; k < int(p.arm_timeout / in.dt) + 3; ++k) o = health_update(p, s, in);
  EXPECT_TRUE(o.arm_frozen && (o.flags & kHealthArmStuck));
}

TEST(Health, NonFiniteImuIsReportedAndBadParamsRejected) {
  const HealthParams p = reference_health_params();
  HealthState s;
  health_reset(s);
  HealthInput in = nominal_input();
  in.gyro_B[2] = std::numeric_limits<real>::infinity();
  EXPECT_TRUE(health_update(p, s, in).flags & kHealthImuLost);
  HealthParams bad = p;
  bad.land_rate = 0;
  EXPECT_EQ(validate(bad), Status::invalid_input);
  bad = p;
  bad.cells = 0;
  EXPECT_EQ(validate(bad), Status::invalid_input);
}

TEST(DeltaKinematics, PointsAboveTheElbowPlaneAreTheOtherAssemblyMode) {
  const real deg = kPi / 180;
  const DeltaGeometry g{real(0.07), real(0.025), real(0.10), real(0.20), -30 * deg, 100 * deg, 81 * deg};
  Vec3 th;
  // every arm closes its chain at z = +0.095 m, but FK of those angles is the mirror point
  EXPECT_EQ(delta_ik(g, Vec3(0, 0, real(0.095)), th, false), Status::unreachable);
  EXPECT_TRUE(th.array().isNaN().all());
  EXPECT_EQ(delta_ik(g, Vec3(std::numeric_limits<real>::quiet_NaN(), 0, -real(0.18)), th, false),
            Status::invalid_input);
  // batch and single agree; a point below round-trips
  const real pts[6] = {0, 0, real(0.095), 0, 0, -real(0.18)};
  real out[6];
  Status st[2];
  EXPECT_EQ(delta_ik_batch(g, pts, out, st, 2, false, nullptr), 1u);
  EXPECT_EQ(st[0], Status::unreachable);
  ASSERT_EQ(st[1], Status::ok);
  Vec3 p;
  ASSERT_EQ(delta_fk(g, Vec3(out[3], out[4], out[5]), p, false), Status::ok);
  EXPECT_NEAR((p - Vec3(0, 0, -real(0.18))).norm(), 0, sizeof(real) == 8 ? real(1e-12) : real(1e-5));
}

TEST(DeltaKinematics, LengthsOutsidePhysicalBoundsAreInvalid) {
  const real deg = kPi / 180;
  DeltaGeometry g{real(0.07), real(0.025), real(0.10), real(0.20), -30 * deg, 100 * deg, 81 * deg};
  EXPECT_EQ(validate(g), Status::ok);
  g.base_radius = kDeltaLengthMin / 2;
  EXPECT_EQ(validate(g), Status::invalid_input);
  g.base_radius = kDeltaLengthMax * 2;
  EXPECT_EQ(validate(g), Status::invalid_input);
}
