// The plug-in point between the simulated world and the flight controller.
// Every control period the plant hands the controller what the vehicle knows
// (state estimate, latest radio setpoint, battery voltage, servo feedback, raw
// IMU) and takes ESC commands in [0, 1] and servo goal angles [rad].
// Implementations: a Python callable (bindings, for prototyping and tests) and
// the adapter to the core's FlightController (flight_controller_port.hpp).
// A controller may also fill the telemetry row (kTelemetryColumns, logged by
// the plant at the control rate as stream "telemetry"; NaN where it has none).
#pragma once

#include <cstddef>

namespace dqp {

// Flat layout of doubles; the bindings export every field's name, offset and
// size (kControllerInputFields: deltaquad._plant.CONTROLLER_INPUT_FIELDS).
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
  double imu_period;        // nominal IMU sample period [s] (what the flight code is configured for)
  double mocap_period;      // nominal motion-capture fix period [s]
  double mocap_fixes;       // motion-capture fixes received so far [-]
  double radio_period;      // nominal setpoint packet period [s]
  double radio_packets;     // setpoint packets received so far [-]
  double arm_load[3];       // servo present loads as read over the bus with arm_angle (servo_load_reading) [N m]
};
constexpr int kControllerInputSize = sizeof(ControllerInput) / sizeof(double);

// Name, offset and size (in doubles) of one field of a flat struct of doubles.
struct FieldLayout {
  const char* name;
  int offset, size;
};
#define DQP_FIELD(S, f) \
  FieldLayout { #f, int(offsetof(S, f) / sizeof(double)), int(sizeof(S::f) / sizeof(double)) }
constexpr FieldLayout kControllerInputFields[] = {
    DQP_FIELD(ControllerInput, t),        DQP_FIELD(ControllerInput, dt),        DQP_FIELD(ControllerInput, pos_W),
    DQP_FIELD(ControllerInput, vel_W),    DQP_FIELD(ControllerInput, quat_WB),   DQP_FIELD(ControllerInput, omega_B),
    DQP_FIELD(ControllerInput, sp_pos_W), DQP_FIELD(ControllerInput, sp_vel_W),  DQP_FIELD(ControllerInput, sp_acc_W),
    DQP_FIELD(ControllerInput, sp_yaw),   DQP_FIELD(ControllerInput, sp_arm),    DQP_FIELD(ControllerInput, battery_V),
    DQP_FIELD(ControllerInput, arm_angle), DQP_FIELD(ControllerInput, gyro_B),   DQP_FIELD(ControllerInput, accel_B),
    DQP_FIELD(ControllerInput, sp_arm_ahead), DQP_FIELD(ControllerInput, sp_torque_ff_B),
    DQP_FIELD(ControllerInput, sp_force_ff_B), DQP_FIELD(ControllerInput, imu_period),
    DQP_FIELD(ControllerInput, mocap_period), DQP_FIELD(ControllerInput, mocap_fixes),
    DQP_FIELD(ControllerInput, radio_period), DQP_FIELD(ControllerInput, radio_packets),
    DQP_FIELD(ControllerInput, arm_load)};

struct ControllerOutput {
  double motor_cmd[4];   // ESC commands [0, 1]
  double servo_goal[3];  // [rad]
};
constexpr int kControllerOutputSize = sizeof(ControllerOutput) / sizeof(double);
constexpr FieldLayout kControllerOutputFields[] = {DQP_FIELD(ControllerOutput, motor_cmd),
                                                   DQP_FIELD(ControllerOutput, servo_goal)};
#undef DQP_FIELD

// Every double of each struct is in its field table, once, in order.
constexpr bool fields_tile(const FieldLayout* f, int n, int size) {
  int next = 0;
  for (int i = 0; i < n; ++i) {
    if (f[i].offset != next) return false;
    next += f[i].size;
  }
  return next == size;
}
static_assert(fields_tile(kControllerInputFields, sizeof(kControllerInputFields) / sizeof(FieldLayout),
                          kControllerInputSize),
              "kControllerInputFields must list every ControllerInput field in order");
static_assert(fields_tile(kControllerOutputFields, sizeof(kControllerOutputFields) / sizeof(FieldLayout),
                          kControllerOutputSize),
              "kControllerOutputFields must list every ControllerOutput field in order");

// Columns of the "telemetry" stream after t (docs/simulator.md): the
// controller's torque parts [N m, B], thrust [N], attitude command [rad],
// flags (bit word as a double), L1 matched estimates [N m], the CTF's model
// arm reaction [N m, B], the attitude it used [rad], the payload estimate [kg],
// the reaction-force feedforward into the position loop [N, B]; a controller run
// on the emulated microcontroller (processor in the loop, deltaquad.sim.mcu) adds
// its step's instructions, their cost-model time at 168 MHz [us] and 1 where the
// step would overrun its control period.
constexpr const char* kTelemetryColumns[] = {
    "torque_baseline_x", "torque_baseline_y", "torque_baseline_z", "torque_ff_x", "torque_ff_y", "torque_ff_z",
    "torque_l1_x",       "torque_l1_y",       "torque_l1_z",       "torque_cmd_x", "torque_cmd_y", "torque_cmd_z",
    "thrust_cmd",        "att_cmd_roll",      "att_cmd_pitch",     "att_cmd_yaw",  "flags",        "l1_sigma_roll",
    "l1_sigma_pitch",    "ctf_arm_x",         "ctf_arm_y",         "ctf_arm_z",    "att_roll",     "att_pitch",
    "att_yaw",           "payload_mass",      "force_ff_x",        "force_ff_y",   "force_ff_z",
    "mcu_insn",          "mcu_us_168MHz",     "mcu_overrun"};
constexpr int kTelemetrySize = sizeof(kTelemetryColumns) / sizeof(kTelemetryColumns[0]);

class ControllerPort {
 public:
  virtual ~ControllerPort() = default;
  virtual void reset() {}
  virtual void step(const ControllerInput& in, ControllerOutput& out) = 0;
  // true if step() needs the Python interpreter (the loop then keeps the GIL)
  virtual bool needs_gil() const { return false; }
  // Fill row[0..kTelemetrySize) after step() (the row arrives NaN-filled: a
  // column left alone stays NaN); false: no telemetry (NaN logged).
  virtual bool telemetry(double* row) const {
    (void)row;
    return false;
  }
};

}  // namespace dqp
