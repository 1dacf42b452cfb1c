// Health monitor of the vehicle: what the flight code can detect of a fault
// from its own inputs, and the degraded mode it then flies. One pure update
// per control period (no heap, no exceptions), called by the firmware glue
// (the simulator's FlightControllerPort) around FlightController::step:
//   - battery: loaded pack voltage below cells * v_land_cell for v_time
//     -> land (the setpoint descends at land_rate from where the vehicle
//     was, arm frozen; on the floor the position loop's integrator unwinds)
//   - arm feedback: a servo that does not answer (non-finite angle) for
//     arm_timeout, or whose angle stays further than arm_error from its
//     command for arm_timeout (a stalled servo) -> freeze the arm (hold the
//     command it had, so the computed-torque feedforward predicts no motion)
//   - IMU: non-finite gyro or acceleration -> reported (the controller holds
//     the last values and fails safe after its sensor_timeout)
// The mode only escalates (nominal -> freeze arm -> land) until reset.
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
};

// Reference defaults: 3S LiPo, land at 3.55 V per cell under load (0.25 V
// above the plant's 3.3 V cut-off: the margin a pack that sags 0.3 V/s needs
// to come down 1 m; a healthy pack at hover stays above it down to ~45 %
// charge), 0.3 s; 0.5 m/s descent; 0.1 s of a silent or stuck servo; 0.2 rad tracking error (the
// RX-24F at 13 rad/s closes a step of one bus period in well under 0.1 s).
HealthParams reference_health_params();

// invalid_input unless cells >= 1 and every real is finite and > 0.
Status validate(const HealthParams& p);

enum HealthFlag : std::uint32_t {
  kHealthBatteryLow = 1u << 24,  // landing on a low battery
  kHealthArmSilent = 1u << 25,   // a servo does not answer
  kHealthArmStuck = 1u << 26,    // a servo does not follow its command
  kHealthArmFrozen = 1u << 27,   // the arm command is frozen
  kHealthImuLost = 1u << 28,     // non-finite IMU data this period
  kHealthLanding = 1u << 29,     // flying the landing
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
};

struct HealthState {
  real low_v_time = 0, arm_silent_time = 0, arm_stuck_time = 0;
  real land_time = 0;          // time since the landing started [s]
  bool landing = false, arm_frozen = false;
  Vec3 land_W = Vec3::Zero();  // where the landing is flown to (x, y; z descends)
  Vec3 frozen_cmd = Vec3::Zero();
  std::uint32_t flags = 0;     // every flag raised so far
};

struct HealthOutput {
  std::uint32_t flags = 0;     // this period's flags
  bool landing = false;        // fly land_sp_W / land_vel_W instead of the setpoint
  Vec3 land_sp_W = Vec3::Zero();
  Vec3 land_vel_W = Vec3::Zero();
  bool arm_frozen = false;     // command frozen_cmd instead of the arm setpoint
  Vec3 frozen_cmd = Vec3::Zero();
};

void health_reset(HealthState& s);
HealthOutput health_update(const HealthParams& p, HealthState& s, const HealthInput& in);

}  // namespace DQ_PRECISION_NS
}  // namespace dq
