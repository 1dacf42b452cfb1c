// Health monitor (dq/health.hpp) and the IK's assembly-mode check, run for
// dq::real = double and = float.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <random>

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

namespace {

// A monitored nominal input: IMU at 1 kHz, fixes and packets at 100 Hz, each
// period's counts advanced by the caller.
HealthInput monitored_input() {
  HealthInput in = nominal_input();
  in.imu_period = real(0.001);
  in.mocap_period = real(0.01);
  in.radio_period = real(0.01);
  in.sp_pos_W = Vec3(real(0.2), real(-0.1), real(1.0));
  in.sp_yaw = real(0.3);
  in.arm_sp = in.arm_cmd;
  return in;
}

// The reference IMU's samples (docs/simulator.md): white noise of 0.01 deg/s/sqrt(Hz)
// and 300 ug/sqrt(Hz) at 1 kHz, quantised to 1/16.4 deg/s and 1/2048 g.
struct NoisyImu {
  std::mt19937_64 rng{7};
  std::normal_distribution<double> n{0.0, 1.0};
  void sample(HealthInput& in) {
    const double deg = 3.14159265358979 / 180, g0 = 9.80665;
    const double sg = 0.01 * deg * std::sqrt(1000.0), qg = deg / 16.4;
    const double sa = 300e-6 * g0 * std::sqrt(1000.0), qa = g0 / 2048;
    for (int k = 0; k < 3; ++k) {
      in.gyro_B[k] = real(std::nearbyint((0.01 + sg * n(rng)) / qg) * qg);
      in.accel_B[k] = real(std::nearbyint(((k == 2 ? g0 : 0.0) + sa * n(rng)) / qa) * qa);
    }
  }
};

// n periods with every input alive (a noisy IMU, a fix and a packet every 5 periods);
// returns the last output.
HealthOutput healthy_periods(const HealthParams& p, HealthState& s, HealthInput& in, NoisyImu& imu, int n) {
  HealthOutput o;
  for (int k = 0; k < n; ++k) {
    imu.sample(in);
    in.mocap_fixes += k % 5 == 0;
    in.radio_packets += k % 5 == 0;
    o = health_update(p, s, in);
  }
  return o;
}

}  // namespace

TEST(Health, NoisyImuAndLiveLinksRaiseNothing) {
  const HealthParams p = reference_health_params();
  HealthState s;
  health_reset(s);
  HealthInput in = monitored_input();
  NoisyImu imu;
  for (int k = 0; k < 50000; ++k) {  // 100 s at 500 Hz
    imu.sample(in);
    if (k % 5 == 0) in.mocap_fixes += 1;
    if (k % 5 == 2 && k % 35 != 2) in.radio_packets += 1;  // one packet in seven lost
    const HealthOutput o = health_update(p, s, in);
    ASSERT_EQ(o.flags, 0u) << "at step " << k;
    ASSERT_FALSE(o.hold || o.landing || o.arm_frozen);
  }
}

TEST(Health, StuckImuIsDetectedAfterItsSampleCountAndHolds) {
  const HealthParams p = reference_health_params();
  HealthState s;
  health_reset(s);
  HealthInput in = monitored_input();
  NoisyImu imu;
  HealthOutput o;
  o = healthy_periods(p, s, in, imu, 100);
  ASSERT_EQ(o.flags, 0u);
  // stuck from here: the same sample every period; detected after imu_stuck_samples IMU periods
  int k = 0;
  for (; k < 1000 && !(o.flags & kHealthImuStuck); ++k) {
    in.mocap_fixes += k % 5 == 0;
    in.radio_packets += k % 5 == 0;
    o = health_update(p, s, in);
  }
  // counted from the last fresh sample (the one the IMU repeats)
  EXPECT_NEAR(real(k) * in.dt, real(p.imu_stuck_samples) * in.imu_period, in.dt * real(0.5));
  EXPECT_TRUE(o.hold && (o.flags & kHealthHold) && o.arm_frozen);
  EXPECT_TRUE(o.hold_W.isApprox(in.sp_pos_W));
  EXPECT_NEAR(o.hold_yaw, in.sp_yaw, real(1e-6));
  EXPECT_TRUE(o.frozen_cmd.isApprox(in.arm_cmd));
  // the setpoint moves on: the hold stays where it was
  const Vec3 held = in.sp_pos_W;
  in.sp_pos_W += Vec3(1, 1, 1);
  in.arm_cmd = Vec3(1, 1, 1);
  o = health_update(p, s, in);
  EXPECT_TRUE(o.hold_W.isApprox(held));
  EXPECT_TRUE(o.frozen_cmd.isApprox(Vec3(real(0.5), real(0.5), real(0.5))));
  // fresh samples again: the hold ends with a rejoin, the position setpoint and the arm
  // back to the live ones at the rejoin speed and rate; then released
  in.arm_sp = Vec3(real(0.6), real(0.5), real(0.4));
  in.arm_cmd = in.arm_angle;  // the servos follow (a command far from them would be a stuck servo)
  int tick = 0;
  auto live = [&]() {  // one period with every input alive
    imu.sample(in);
    in.mocap_fixes += tick % 5 == 0;
    in.radio_packets += tick % 5 == 0;
    ++tick;
    return health_update(p, s, in);
  };
  o = live();
  ASSERT_TRUE(o.hold && o.arm_frozen && (o.flags & kHealthHold));
  EXPECT_NEAR((o.hold_W - held).norm(), p.rejoin_speed * in.dt, real(1e-5));
  EXPECT_NEAR(o.frozen_cmd[0] - real(0.5), p.rejoin_rate * in.dt, real(1e-5));
  EXPECT_NEAR(o.frozen_cmd[2] - real(0.5), -p.rejoin_rate * in.dt, real(1e-5));
  const int n_back = int(std::ceil(std::sqrt(real(3)) / (p.rejoin_speed * in.dt)));
  for (int k = 0; k < n_back - 3; ++k) o = live();
  EXPECT_TRUE(o.hold && !o.landing);  // still on its way back
  for (int k = 0; k < 6; ++k) o = live();
  EXPECT_FALSE(o.hold || o.arm_frozen || o.landing || (o.flags & kHealthHold))
      << o.hold << o.arm_frozen << o.landing << " " << o.flags;
  EXPECT_TRUE(o.hold_W.isZero() && (o.flags & kHealthImuStuck));
}

TEST(Health, LostMocapAndRadioAreDetectedAfterTheirPeriodsAndALongHoldLands) {
  const HealthParams p = reference_health_params();
  for (int which = 0; which < 2; ++which) {
    HealthState s;
    health_reset(s);
    HealthInput in = monitored_input();
    NoisyImu imu;
    HealthOutput o;
    o = healthy_periods(p, s, in, imu, 100);
    ASSERT_EQ(o.flags, 0u);
    const std::uint32_t bit = which == 0 ? kHealthMocapLost : kHealthRadioLost;
    const real period = which == 0 ? in.mocap_period : in.radio_period;
    int k = 0;
    for (; k < 10000 && !(o.flags & bit); ++k) {  // the last fix / packet came 4 periods ago
      imu.sample(in);
      (which == 0 ? in.radio_packets : in.mocap_fixes) += k % 5 == 0;
      o = health_update(p, s, in);
    }
    EXPECT_NEAR(real(k + 4) * in.dt, real(p.link_lost_periods) * period, real(1.01) * in.dt) << which;
    EXPECT_TRUE(o.hold && o.arm_frozen) << which;
    EXPECT_EQ(o.flags & (kHealthMocapLost | kHealthRadioLost), bit) << which;
    // still lost after hold_land_time: a landing from where the vehicle is
    int n = 0;
    for (; n < 10000 && !o.landing; ++n) {
      imu.sample(in);
      (which == 0 ? in.radio_packets : in.mocap_fixes) += n % 5 == 0;
      o = health_update(p, s, in);
    }
    EXPECT_NEAR(real(n) * in.dt, p.hold_land_time, real(1.01) * in.dt) << which;
    EXPECT_TRUE(o.landing && !o.hold && (o.flags & kHealthLanding) && o.arm_frozen) << which;
    EXPECT_TRUE(o.land_sp_W.head<2>().isApprox(in.pos_W.head<2>())) << which;
    // back again: the landing goes on (it latches)
    (which == 0 ? in.mocap_fixes : in.radio_packets) += 1;
    o = health_update(p, s, in);
    EXPECT_TRUE(o.landing) << which;
  }
}

TEST(Health, ALandingCentresAHealthyDeltaAndLeavesAFaultyOneFrozen) {
  const HealthParams p = reference_health_params();
  for (int faulty = 0; faulty < 2; ++faulty) {
    HealthState s;
    health_reset(s);
    HealthInput in = nominal_input();
    in.centre_arm = true;
    in.arm_angle = in.arm_cmd = Vec3(real(1.0), real(0.2), real(0.3));
    if (faulty) in.arm_angle[2] = std::numeric_limits<real>::quiet_NaN();  // servo 2 silent
    in.battery_V = p.cells * p.v_land_cell - real(0.1);
    HealthOutput o;
    for (int k = 0; k < 1000; ++k) o = health_update(p, s, in);  // 2 s: landing, the arm 0.5 rad from its mean
    ASSERT_TRUE(o.landing && o.arm_frozen) << faulty;
    if (faulty) {
      EXPECT_TRUE(o.frozen_cmd.isApprox(in.arm_cmd)) << "a faulty arm is not moved";
    } else {
      EXPECT_NEAR((o.frozen_cmd - Vec3::Constant(real(0.5))).norm(), 0, real(1e-5));  // equal joints: centred
    }
  }
}

TEST(Health, UnmonitoredInputsAndNewParamsAreChecked) {
  const HealthParams p = reference_health_params();
  HealthState s;
  health_reset(s);
  HealthInput in = monitored_input();
  in.imu_period = 0;  // not monitored: a constant IMU, no fixes, no packets raise nothing
  in.mocap_period = std::numeric_limits<real>::quiet_NaN();
  in.radio_period = -1;
  for (int k = 0; k < 5000; ++k) ASSERT_EQ(health_update(p, s, in).flags, 0u);
  HealthParams bad = p;
  bad.imu_stuck_samples = 1;
  EXPECT_EQ(validate(bad), Status::invalid_input);
  bad = p;
  bad.link_lost_periods = 0;
  EXPECT_EQ(validate(bad), Status::invalid_input);
  bad = p;
  bad.hold_land_time = std::numeric_limits<real>::infinity();
  EXPECT_EQ(validate(bad), Status::invalid_input);
  bad = p;
  bad.rejoin_rate = 0;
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

TEST(Health, WithoutAFiniteSetpointOrPositionAHoldAndALandingKeepTheLastFinitePosition) {
  const HealthParams p = reference_health_params();
  const real nan = std::numeric_limits<real>::quiet_NaN();
  const Vec3 last(real(0.3), real(-0.2), real(1.1));
  {  // radio lost while the setpoint and the estimate are non-finite: hold the last estimate
    HealthState s;
    health_reset(s);
    HealthInput in = monitored_input();
    in.pos_W = last;
    NoisyImu imu;
    HealthOutput o = healthy_periods(p, s, in, imu, 100);
    ASSERT_EQ(o.flags, 0u);
    in.sp_pos_W = Vec3::Constant(nan);
    in.pos_W = Vec3(real(0.5), nan, real(1.0));  // one axis non-finite: the whole estimate is
    int k = 0;
    for (; k < 10000 && !(o.flags & kHealthRadioLost); ++k) {
      imu.sample(in);
      in.mocap_fixes += k % 5 == 0;
      o = health_update(p, s, in);
    }
    ASSERT_TRUE(o.hold && (o.flags & kHealthRadioLost));
    EXPECT_EQ(o.hold_W, last);  // not the origin
    // the hold lasts hold_land_time: the landing starts from the last estimate too
    for (int n = 0; n < 10000 && !o.landing; ++n) {
      imu.sample(in);
      in.mocap_fixes += n % 5 == 0;
      o = health_update(p, s, in);
    }
    ASSERT_TRUE(o.landing);
    EXPECT_EQ(o.land_sp_W.head<2>(), last.head<2>());
  }
  {  // a low battery with a non-finite estimate: the landing from the last finite one
    HealthState s;
    health_reset(s);
    HealthInput in = nominal_input();
    in.pos_W = last;
    health_update(p, s, in);
    in.pos_W = Vec3::Constant(nan);
    in.battery_V = p.cells * p.v_land_cell - real(0.1);
    HealthOutput o;
    for (int k = 0; k < 1000 && !o.landing; ++k) o = health_update(p, s, in);
    ASSERT_TRUE(o.landing && (o.flags & kHealthBatteryLow));
    EXPECT_EQ(o.land_sp_W.head<2>(), last.head<2>());
    // the loop stops at the update that starts the landing: the ramp has run one period
    // (land_time = in.dt), so the setpoint is land_rate * dt below the last finite estimate
    EXPECT_NEAR(o.land_sp_W.z(), last.z() - p.land_rate * in.dt, real(1e-6));
  }
}
