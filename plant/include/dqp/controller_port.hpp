// The plug-in point between the simulated world and the flight controller.
// Every control period the plant hands the controller what the vehicle knows
// (state estimate, latest radio setpoint, battery voltage, servo feedback, raw
// IMU) and takes ESC commands in [0, 1] and servo goal angles [rad].
// Implementations: a Python callable (bindings, for prototyping and tests) and
// an adapter to the core's FlightController (core/, when it lands).
#pragma once

namespace dqp {

// Flat layout (also the Python view: deltaquad.sim.controller.INPUT_FIELDS).
struct ControllerInput {
  double t;             // [s]
  double dt;            // control period [s]
  double pos_W[3];      // estimate [m]
  double vel_W[3];      // [m/s]
  double quat_WB[4];    // (w, x, y, z)
  double omega_B[3];    // bias-corrected gyro [rad/s]
  double sp_pos_W[3];   // setpoint [m]
  double sp_vel_W[3];   // [m/s]
  double sp_yaw;        // [rad]
  double sp_arm[3];     // arm target (Delta platform in D [m], or joint angles [rad])
  double battery_V;     // measured pack voltage [V]
  double arm_angle[3];  // servo present positions [rad]
  double gyro_B[3];     // raw IMU [rad/s]
  double accel_B[3];    // raw IMU specific force [m/s^2]
};
constexpr int kControllerInputSize = sizeof(ControllerInput) / sizeof(double);

struct ControllerOutput {
  double motor_cmd[4];   // ESC commands [0, 1]
  double servo_goal[3];  // [rad]
};
constexpr int kControllerOutputSize = sizeof(ControllerOutput) / sizeof(double);

class ControllerPort {
 public:
  virtual ~ControllerPort() = default;
  virtual void reset() {}
  virtual void step(const ControllerInput& in, ControllerOutput& out) = 0;
  // true if step() needs the Python interpreter (the loop then keeps the GIL)
  virtual bool needs_gil() const { return false; }
};

}  // namespace dqp
