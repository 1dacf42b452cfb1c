// Health monitor of the vehicle: what the flight code can detect of a fault
// from its own inputs, and the degraded mode it then flies. One pure update
// per control period (no heap, no exceptions), called by the firmware glue
// (the simulator's FlightControllerPort) around FlightController::step:
//   - battery: loaded pack voltage below cells * v_land_cell for v_time
//     -> land (the setpoint descends at land_rate from where the vehicle
//     was, arm frozen; a healthy Delta's joints go to their mean at
//     rejoin_rate, which centres the platform below the base, so it does not
//     touch down off to one side; on the floor the position loop's
//     integrator unwinds)
//   - arm feedback: a servo that does not answer (non-finite angle) for
//     arm_timeout, or whose angle stays further than arm_error from its
//     command for arm_timeout (a stalled servo) -> freeze the arm (hold the
//     command it had, so the computed-torque feedforward predicts no motion)
//   - IMU: non-finite gyro or acceleration -> reported (the controller holds
//     the last values and fails safe after its sensor_timeout)
//   - IMU stuck: every one of the six raw values (gyro and accelerometer)
//     bit-identical to the previous period's for imu_stuck_samples sample
//     periods. A working MEMS IMU never repeats itself: its white noise spans
//     several LSBs per sample, so six equal axes in one sample are already
//     unlikely (~5e-10 with the reference IMU) and twenty in a row never seen
//   - motion capture lost: no new fix for link_lost_periods fix periods
//   - radio lost: no new setpoint packet for link_lost_periods packet periods
//     (10 at 100 Hz: 0.1 s; with 2 % independent loss, ten in a row happen
//     with probability 1e-17)
//   Each of the last three -> hold: the position and yaw setpoint of the
//   moment of detection (a non-finite setpoint: the last finite position
//   estimate), no velocity or acceleration feedforward, the arm
//   command frozen, released when the input is back; a hold that lasts
//   hold_land_time -> land (as on a low battery). After a hold the setpoint
//   rejoins the live one at no more than rejoin_speed (position) and
//   rejoin_rate (each joint), so the end of a hold is no step
// The arm freeze and the landing latch until reset; a hold does not.
#pragma once

#include <cstdint>

#include "dq/types.hpp"

namespace dq {
inline namespace DQ_PRECISION_NS {

struct HealthParams {
  int cells;           // pack cells in series [-]
  real v_land_cell;    // loaded cell voltage that starts a landing [V]
  real v_time;         // time below it before landing [s]
  real land_rate;      // descent speed of a landing [m/s]
  real arm_timeout;    // servo silent or stuck this long -> freeze the arm [s]
  real arm_error;      // |command - angle| beyond this counts as stuck [rad]
  int imu_stuck_samples;   // identical IMU samples in a row that mean stuck [-]
  int link_lost_periods;   // fix or packet periods without one that mean lost [-]
  real hold_land_time;     // a hold this long -> land [s]
  real rejoin_speed;       // position setpoint speed back to the live one after a hold [m/s]
  real rejoin_rate;        // arm joint rate back to the live command after a hold [rad/s]
};

// Reference defaults: 3S LiPo, land at 3.55 V per cell under load (0.25 V
// above the plant's 3.3 V cut-off: the margin a pack that sags 0.3 V/s needs
// to come down 1 m; a healthy pack at hover stays above it down to ~45 %
// charge), 0.3 s; 0.5 m/s descent; 0.1 s of a silent or stuck servo; 0.2 rad tracking error (the
// RX-24F at 13 rad/s closes a step of one bus period in well under 0.1 s);
// 20 identical IMU samples (20 ms at 1 kHz); 10 missing fixes or packets
// (0.1 s at 100 Hz); land after a 2 s hold (long enough to ride out a
// short blackout, short enough that dead reckoning on the IMU alone has not
// drifted far: a 0.05 m/s^2 accelerometer bias gives 0.1 m in 2 s); back
// at 0.5 m/s and 1 rad/s (faster than the thesis move, whose 80 mm in 1 s
// turn arm 0 by 0.67 rad, so the arm catches a moving setpoint up).
HealthParams reference_health_params();

// invalid_input unless cells >= 1, imu_stuck_samples >= 2,
// link_lost_periods >= 1 and every real is finite and > 0.
Status validate(const HealthParams& p);

enum HealthFlag : std::uint32_t {
  kHealthBatteryLow = 1u << 24,  // landing on a low battery
  kHealthArmSilent = 1u << 25,   // a servo does not answer
  kHealthArmStuck = 1u << 26,    // a servo does not follow its command
  kHealthArmFrozen = 1u << 27,   // the arm command is frozen
  kHealthImuLost = 1u << 28,     // non-finite IMU data this period
  kHealthLanding = 1u << 29,     // flying the landing
  kHealthHold = 1u << 22,        // holding (a sensor or the radio is lost)
  kHealthRadioLost = 1u << 23,   // no setpoint packet for link_lost_periods
  kHealthImuStuck = 1u << 30,    // the IMU repeats one sample
  kHealthMocapLost = 1u << 31,   // no motion-capture fix for link_lost_periods
};

struct HealthInput {
  real dt = 0;                        // [s]
  real battery_V = 0;                 // loaded pack voltage [V] (non-finite: unknown)
  Vec3 pos_W = Vec3::Zero();          // estimated position [m]
  Vec3 gyro_B = Vec3::Zero();         // [rad/s]
  Vec3 accel_B = Vec3::Zero();        // [m/s^2]
  Vec3 arm_angle = Vec3::Zero();      // servo feedback [rad] (non-finite: no reply)
  Vec3 arm_cmd = Vec3::Zero();        // the command the servos were sent last period [rad]
  bool has_arm = false;
  Vec3 sp_pos_W = Vec3::Zero();       // position setpoint as received [m] (held on a hold)
  real sp_yaw = 0;                    // yaw setpoint as received [rad]
  Vec3 arm_sp = Vec3::Zero();         // the arm's joint setpoint this period [rad] (non-finite: none)
  bool centre_arm = false;            // a Delta: centre its platform for a landing (equal joint angles)
  // Nominal periods of the IMU, the motion capture and the radio [s]; <= 0
  // or non-finite: that input is not monitored.
  real imu_period = 0, mocap_period = 0, radio_period = 0;
  real mocap_fixes = 0;    // motion-capture fixes received so far [-]
  real radio_packets = 0;  // setpoint packets received so far [-]
};

struct HealthState {
  real low_v_time = 0, arm_silent_time = 0, arm_stuck_time = 0;
  real land_time = 0;          // time since the landing started [s]
  bool landing = false, arm_frozen = false;
  bool arm_fault = false;      // a servo was found silent or stuck (its arm is never moved again)
  bool centring = false;       // a landing centres the Delta: every joint to centre_cmd
  real centre_cmd = 0;
  Vec3 land_W = Vec3::Zero();  // where the landing is flown to (x, y; z descends)
  Vec3 last_pos_W = Vec3::Zero();  // the last finite pos_W (the origin before any)
  Vec3 frozen_cmd = Vec3::Zero();
  std::uint32_t flags = 0;     // every flag raised so far
  // IMU repeat test
  Vec3 last_gyro = Vec3::Zero(), last_accel = Vec3::Zero();
  bool have_imu = false;
  real imu_same_time = 0;      // time the IMU has repeated itself [s]
  // link staleness
  real mocap_seen = 0, radio_seen = 0;              // last counts
  real mocap_stale_time = 0, radio_stale_time = 0;  // time without a new one [s]
  // hold
  bool holding = false, rejoining = false;
  real hold_time = 0;
  Vec3 hold_W = Vec3::Zero();
  real hold_yaw = 0;
  Vec3 hold_cmd = Vec3::Zero();
};

struct HealthOutput {
  std::uint32_t flags = 0;     // this period's flags
  bool landing = false;        // fly land_sp_W / land_vel_W instead of the setpoint
  Vec3 land_sp_W = Vec3::Zero();
  Vec3 land_vel_W = Vec3::Zero();
  bool arm_frozen = false;     // command frozen_cmd instead of the arm setpoint
  Vec3 frozen_cmd = Vec3::Zero();
  bool hold = false;           // fly hold_W / hold_yaw, no feedforward (a hold or its rejoin; not when landing)
  Vec3 hold_W = Vec3::Zero();
  real hold_yaw = 0;
};

void health_reset(HealthState& s);
HealthOutput health_update(const HealthParams& p, HealthState& s, const HealthInput& in);

}  // namespace DQ_PRECISION_NS
}  // namespace dq
