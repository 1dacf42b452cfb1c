// The core's FlightController (core/include/dq/flight_controller.hpp) behind
// the plant's ControllerPort: the simulator's inner-loop controller, no
// Python per step. The mapping (tests/python/fc_port_reference.py holds a
// Python reference of it to 1e-12):
//   quat_WB (w, x, y, z) -> R_WB -> roll, pitch, yaw (ZYX, eq. 3.1;
//   dq::rotation_from_quat, dq::euler_from_rotation)
//   arm_angle (present positions over the bus) -> theta_meas; arm_load (present loads) -> tau_load (Delta only); sp_arm_ahead (the
//   preview; NaN: none) -> theta_ahead by the same IK; sp_torque_ff_B, sp_force_ff_B
//   -> the external feedforwards
//   omega_B -> rate_B;  pos_W, vel_W as given; sp_acc_W -> sp.acc_W (reference
//   acceleration, the position loop's feedforward)
//   accel_B is the IMU's specific force f_B; the kinematic acceleration the
//   CTF's inertia cancellation (eq. 3.10) wants is  a_B = f_B + R_WB^T g_W
//   sp_arm: Delta platform target in D -> theta by the core IK (knee-out,
//   limits checked; unreachable -> NaN: the controller holds the last finite
//   command and flags kFlagSetpointHold); serial arm: joint angles as given
//   omega -> ESC command (dq::esc_command at the measured pack voltage);
//   a non-finite V reading: the last finite one (V_nominal before any)
//   theta_cmd -> servo goals (arm = none: 0)
//   end-effector hold on (Delta): dq::ee_target_from_setpoint, the platform
//   setpoint seen from the position setpoint, level at the yaw setpoint
// NaN safety is the FlightController's (every input checked, outputs finite);
// this adapter adds only the NaN-safe ESC command.
// Around the controller it runs the core's health monitor (dq/health.hpp), as
// the firmware does: a low battery replaces the setpoint by a landing ramp, a
// silent or stuck servo freezes the arm command; a stuck IMU, a lost motion
// capture or a lost radio (imu_period, mocap_fixes, radio_packets, ...)
// replaces the setpoint by a hold, and a long hold by a landing; its flags are
// ORed into the telemetry flags (bits 22, 23 and 24..31).
#pragma once

#include "dq/flight_controller.hpp"
#include "dq/health.hpp"
#include "dq/serial_arm.hpp"
#include "dqp/controller_port.hpp"

namespace dqp {

enum class FcArm : int { none = 0, delta = 1, serial = 2 };

struct FcPortConfig {
  FcArm arm = FcArm::delta;
  double omega_max = 1400;  // rotor speed at full command and V_nominal [rad/s]
  double v_nominal = 11.1;  // [V]
  double gravity = dq::kGravity;  // |g| of the accel_B conversion [m/s^2] (ControllerContext.gravity)
  bool serial_ctf = true;   // arm = serial: plug serial_arm_reaction into the CTF
  dq::SerialArmReactionContext serial{};  // the controller's serial-arm model (payload 0 unless told)
};

class FlightControllerPort final : public ControllerPort {
 public:
  // Throws std::invalid_argument when the core rejects the parameters.
  FlightControllerPort(const dq::FlightControllerParams& p, const FcPortConfig& cfg);
  void reset() override;
  void step(const ControllerInput& in, ControllerOutput& out) override;
  bool telemetry(double* row) const override;

  const dq::FlightControllerOutput& last() const { return last_; }
  const dq::FlightController& controller() const { return fc_; }

 private:
  dq::FlightController fc_;
  FcPortConfig cfg_;
  dq::FlightControllerOutput last_{};
  dq::HealthParams hp_ = dq::reference_health_params();
  dq::HealthState hs_{};
  std::uint32_t health_flags_ = 0;
  dq::Vec3 att_ = dq::Vec3::Zero();
  double volt_;  // last finite pack voltage [V]
  bool stepped_ = false;
};

}  // namespace dqp
