// The plug-in point between the simulated world and the flight controller.
// Every control period the plant hands the controller what the vehicle knows
// (state estimate, latest radio setpoint, battery voltage, servo feedback, raw
// IMU) and takes ESC commands in [0, 1] and servo goal angles [rad].
// Implementations: a Python callable (bindings, for prototyping and tests) and
// the adapter to the core's FlightController (flight_controller_port.hpp).
// A controller may also fill the telemetry row (kTelemetryColumns, logged by
// the plant at the control rate as stream "telemetry"; NaN where it has none).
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
  double sp_acc_W[3];   // reference acceleration [m/s^2] (dq::Setpoints::acc_W)
  double sp_yaw;        // [rad]
  double sp_arm[3];     // arm target (Delta platform in D [m], or joint angles [rad])
  double battery_V;     // measured pack voltage [V]
  double arm_angle[3];  // servo present positions as read over the bus (its rate, ServoParams.feedback_latency) [rad]
  double gyro_B[3];     // raw IMU [rad/s]
  double accel_B[3];    // raw IMU specific force [m/s^2]
  double sp_arm_ahead[3];   // arm target SimConfig::preview_horizon ahead (NaN: no preview)
  double sp_torque_ff_B[3]; // feedforward torque from the ground [N m, B] (dq::Setpoints::torque_ff_B)
  double sp_force_ff_B[3];  // feedforward force from the ground [N, B] (dq::Setpoints::force_ff_B)
};
constexpr int kControllerInputSize = sizeof(ControllerInput) / sizeof(double);

struct ControllerOutput {
  double motor_cmd[4];   // ESC commands [0, 1]
  double servo_goal[3];  // [rad]
};
constexpr int kControllerOutputSize = sizeof(ControllerOutput) / sizeof(double);

// Columns of the "telemetry" stream after t (docs/simulator.md): the
// controller's torque parts [N m, B], thrust [N], attitude command [rad],
// flags (bit word as a double), L1 matched estimates [N m], the CTF's model
// arm reaction [N m, B], the attitude it used [rad], the payload estimate [kg],
// the reaction-force feedforward into the position loop [N, B].
constexpr const char* kTelemetryColumns[] = {
    "torque_baseline_x", "torque_baseline_y", "torque_baseline_z", "torque_ff_x", "torque_ff_y", "torque_ff_z",
    "torque_l1_x",       "torque_l1_y",       "torque_l1_z",       "torque_cmd_x", "torque_cmd_y", "torque_cmd_z",
    "thrust_cmd",        "att_cmd_roll",      "att_cmd_pitch",     "att_cmd_yaw",  "flags",        "l1_sigma_roll",
    "l1_sigma_pitch",    "ctf_arm_x",         "ctf_arm_y",         "ctf_arm_z",    "att_roll",     "att_pitch",
    "att_yaw",           "payload_mass",      "force_ff_x",        "force_ff_y",   "force_ff_z"};
constexpr int kTelemetrySize = sizeof(kTelemetryColumns) / sizeof(kTelemetryColumns[0]);

class ControllerPort {
 public:
  virtual ~ControllerPort() = default;
  virtual void reset() {}
  virtual void step(const ControllerInput& in, ControllerOutput& out) = 0;
  // true if step() needs the Python interpreter (the loop then keeps the GIL)
  virtual bool needs_gil() const { return false; }
  // Fill row[0..kTelemetrySize) after step(); false: no telemetry (NaN logged).
  virtual bool telemetry(double* row) const {
    (void)row;
    return false;
  }
};

}  // namespace dqp
