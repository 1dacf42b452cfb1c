// The stepping loop of the simulated world: MuJoCo (an mjModel/mjData built
// and kept alive by Python) as the rigid-body truth, with the environment
// models of this directory around it and a flight controller plugged in
// through ControllerPort. A multi-rate scheduler on integer physics ticks:
// every task runs when tick % period == 0, so a run is bit-for-bit
// reproducible from the seed. Per tick:
//   mj_step1 (kinematics, velocities) -> truth -> wind, air density -> radio ->
//   mocap -> IMU -> estimator -> controller -> servo bus -> propulsion, servo
//   torques, battery -> applied wrenches (+ disturbance) -> events -> log,
//   metrics -> mj_step2 -> arm log (its sensors are computed in mj_step2, for
//   the state at t).
#pragma once

#include <mujoco/mujoco.h>

#include <chrono>
#include <cstdint>
#include <string>
#include <vector>

#include "dqp/atmosphere.hpp"
#include "dqp/battery.hpp"
#include "dqp/controller_port.hpp"
#include "dqp/estimator.hpp"
#include "dqp/faults.hpp"
#include "dqp/imu.hpp"
#include "dqp/log_buffer.hpp"
#include "dqp/mocap.hpp"
#include "dqp/propulsion.hpp"
#include "dqp/radio.hpp"
#include "dqp/servo.hpp"
#include "dqp/wind.hpp"

namespace dqp {

struct Waypoint {
  double t;
  Setpoint sp;
};

struct PlantEvent {
  long tick;
  int kind;  // 0 release payload, 1 grasp payload (the weld, or the gripper when the model has one)
};

struct SimConfig {
  std::uint64_t seed = 0;
  int airframe_body = -1;
  int imu_site = -1;            // -1: the airframe's frame
  double rotor_pos_B[4][3] = {};
  double rotor_spin[4] = {1, -1, 1, -1};
  int n_servos = 0;
  int servo_qpos[3] = {-1, -1, -1}, servo_dof[3] = {-1, -1, -1};
  int payload_eq = -1;
  // The payload body whose pose the arm stream logs (-1: none): the weld's second body when
  // the payload is free, the platform's / last link's rigid child otherwise.
  int payload_body = -1;
  // The gripper's actuator (-1: none): with one, grasp and release events set its control
  // to 1 and 0 (the gripper holds what it touches) and leave the weld payload_eq alone.
  int gripper_actuator = -1;
  long imu_every = 1, ctrl_every = 2, mocap_every = 10, radio_every = 10, bus_every = 10;
  long mocap_latency_ticks = 10;
  long log_every[4] = {1, 1, 1, 1};  // truth, motors, battery, air
  bool perfect_sensors = false;
  double crash_height = -0.5;   // airframe below this height [m] = crashed
  double max_tilt = 1.4;        // tilt beyond this [rad] = crashed
  // Overloaded: the airframe more than overload_altitude_loss [m] below its
  // reference, or every ESC command saturated (>= 0.99), for overload_time [s].
  double overload_altitude_loss = 0.5;
  double overload_time = 1.0;
  bool profile = false;         // time MuJoCo, the controller and the rest (steady_clock)
  // Truth of the arm (stream "arm"): sensordata addresses of the force/torque
  // sensors at the arm's base site (the wrench the airframe exerts on the arm,
  // site frame = D axes, about the site), that site, the end-effector site.
  int arm_force_adr = -1, arm_torque_adr = -1, arm_site = -1, ee_site = -1;
  // External disturbance torque on the airframe, body frame [N m], applied
  // from tick dist_tick (-1: none) until dist_end_tick (-1: to the end).
  long dist_tick = -1, dist_end_tick = -1;
  double dist_torque_B[3] = {0, 0, 0};
  // Preview: each setpoint also carries the arm target this far ahead [s] (0: none, NaN sent).
  double preview_horizon = 0;
  // Present-position reading: sampled at the bus ticks, delivered this many ticks later.
  long feedback_latency_ticks = 2;
  // Ideal servo: the joint follows the goal, refreshed every tick, through a stiff
  // critically damped loop of this bandwidth on the joint's own inertia (no bus hold,
  // no quantisation, no compliance margin, no torque limit) [rad/s]; 0: the RX-24F model.
  double ideal_servo_omega = 0;
  // Skip MuJoCo's collision detection on a tick where no two collision geoms can touch
  // (Sim::contacts_possible, a bounding-sphere test with a speed margin): the tick is the
  // same bit for bit, with no contacts found either way, at 3.8 % fewer instructions per tick
  // in hover (docs/simulator.md). Off by itself for height fields, SDFs, flexes, planes on
  // moving bodies and mjENBL_OVERRIDE. Its test costs O(n^2) in the n collision geoms.
  bool contact_gate = true;
};

enum class Termination : int {
  running = 0, battery_empty = 1, crashed = 2, mujoco_warning = 3, nonfinite = 4, overloaded = 5
};

enum StreamId : int {
  kTruth, kMotors, kBattery, kAir, kImu, kMocap, kEstimate, kControl, kRadio, kServo, kTelemetry, kArm, kNumStreams
};

// The log streams' names (index = StreamId) and columns after "t"; the
// bindings export both (deltaquad._plant.STREAM_NAMES, STREAM_COLUMNS), so
// Python reads every column by name. docs/simulator.md gives their units.
constexpr const char* kStreamNames[kNumStreams] = {"truth", "motors", "battery", "air", "imu", "mocap",
                                                   "estimate", "control", "radio", "servo", "telemetry", "arm"};
constexpr const char* kTruthColumns[] = {"px", "py", "pz", "vx", "vy", "vz", "qw", "qx",
                                         "qy", "qz", "wx", "wy", "wz", "arm0", "arm1", "arm2"};
constexpr const char* kMotorsColumns[] = {"u0", "u1", "u2", "u3", "omega0", "omega1", "omega2", "omega3",
                                          "thrust0", "thrust1", "thrust2", "thrust3", "current"};
constexpr const char* kBatteryColumns[] = {"voltage", "current", "soc", "energy_J", "charge_C", "loss_J"};
constexpr const char* kAirColumns[] = {"wind_x", "wind_y", "wind_z", "rho"};
constexpr const char* kImuColumns[] = {"gx", "gy", "gz", "ax", "ay", "az"};
constexpr const char* kMocapColumns[] = {"t_meas", "px", "py", "pz", "qw", "qx", "qy", "qz"};
constexpr const char* kEstimateColumns[] = {"px", "py", "pz", "vx", "vy", "vz", "qw",
                                            "qx", "qy", "qz", "wx", "wy", "wz"};
constexpr const char* kControlColumns[] = {"sp_px", "sp_py", "sp_pz", "sp_yaw", "u0", "u1",
                                           "u2", "u3", "goal0", "goal1", "goal2"};
constexpr const char* kRadioColumns[] = {"seq", "lost", "received", "lost_seen", "late",
                                         "ref_px", "ref_py", "ref_pz", "ref_yaw"};
constexpr const char* kServoColumns[] = {"goal0", "goal1", "goal2", "theta0", "theta1",
                                         "theta2", "torque0", "torque1", "torque2", "current"};
constexpr const char* kArmColumns[] = {"tau_m_x", "tau_m_y", "tau_m_z", "f_m_x", "f_m_y", "f_m_z", "ee_x", "ee_y",
                                       "ee_z", "roll", "pitch", "yaw", "dist_x", "dist_y", "dist_z", "payload_px", "payload_py",
                                       "payload_pz", "payload_qw", "payload_qx", "payload_qy", "payload_qz"};
// "t" and the columns of stream `stream` (StreamId); telemetry: kTelemetryColumns.
std::vector<std::string> stream_columns(int stream);

struct Metrics {
  long ticks = 0;
  double max_position_error = 0;  // truth vs ground reference [m]
  double sum_sq_attitude_error = 0;  // [rad^2]
  double max_attitude_error = 0;  // peak angle between the body and the reference attitude [rad]
  double min_voltage = 1e9;
  long mujoco_warnings = 0;
  // with SimConfig::profile; seconds_mujoco includes the contact gate's test
  double seconds_mujoco = 0, seconds_controller = 0, seconds_total = 0;
  long gated_ticks = 0;  // ticks whose collision pass the contact gate skipped
};

class Sim {
 public:
  Sim(mjModel* m, mjData* d, const SimConfig& cfg, const PropulsionParams& prop, const BatteryParams& bat,
      const AtmosphereParams& atm, const WindParams& wind, const ImuParams& imu, const MocapParams& mocap,
      const EstimatorParams& est, const RadioParams& radio, const ServoParams& servo,
      std::vector<Waypoint> trajectory, std::vector<PlantEvent> events);

  void set_controller(ControllerPort* c) { ctrl_ = c; }
  // Faults injected into the plant (dqp/faults.hpp); payload releases stay events.
  void set_faults(std::vector<Fault> faults) { faults_ = std::move(faults); }
  const std::vector<Fault>& faults() const { return faults_; }
  // State from mjData (qpos/qvel set by Python), rotors at rotor_omega.
  void reset(double rotor_omega);
  // Size the log buffers for chunks of up to n ticks.
  void reserve_logs(long n_ticks);
  // Advance up to n ticks; stops early on termination.
  Termination run(long n_ticks);

  double time() const { return tick_ * dt_; }
  long tick() const { return tick_; }
  Termination termination() const { return term_; }
  const Metrics& metrics() const { return met_; }
  const BatteryState& battery() const { return bat_s_; }
  const RadioState& radio() const { return radio_s_; }
  const RotorState& rotors() const { return rotor_s_; }
  const MocapState& mocap() const { return mocap_s_; }
  LogStream& stream(int i) { return logs_[i]; }
  Setpoint reference(double t) const;
  bool needs_gil() const { return ctrl_ && ctrl_->needs_gil(); }

  // False only if no pair of collision geoms (contype or conaffinity set, or in an explicit
  // pair) can be within its margin at this tick: from the last kinematics (the previous
  // tick's positions), each geom's bounding sphere grown by its margin and by what its body's
  // velocity can carry it in two steps plus 1 cm; planes (static only) as half-spaces.
  // Conservative: a "true" only costs the collision pass. True when the gate is off. Reads
  // the model as it is now (its tables made again first, as at every run()).
  bool contacts_possible();

 private:
  void step_once();
  // The contact gate: its tables from the model (the constructor and every run()), the test
  // on them (every tick).
  void configure_gate();
  bool gate_test() const;
  struct GateGeom {
    int geom, body, root;  // the geom, its body, its body's tree root (subtree_com)
    bool plane;
    double radius;  // bounding radius (0 for a plane) + the largest margin it can take part with
  };
  struct GatePair {
    int i, j;   // places in gate_, i < j
    int plane;  // i or j when that one is a plane (a half-space test), else -1
  };
  bool gate_on_ = false;  // SimConfig::contact_gate and the model's contacts on at construction, no flexes
  std::vector<GateGeom> gate_;  // the geoms the contact gate covers (empty: the gate is off)
  std::vector<GatePair> gate_pairs_;  // the pairs of them that can touch (MuJoCo's filters applied)
  std::vector<int> gate_index_;  // configure_gate's scratch: geom -> place in gate_
  std::vector<char> gate_in_pair_;  // configure_gate's scratch: geom -> in an explicit <pair>
  std::vector<double> gate_pair_margin_;  // configure_gate's scratch: geom -> its explicit pairs' largest margin
  std::vector<char> gate_explicit_;  // configure_gate's scratch: n x n over gate_, 1 for an explicit <pair>
  mutable std::vector<double> gate_c_, gate_r_;  // gate_test's scratch (centres, radii)
  mjModel* m_;  // mutable: a grasp rewrites the weld's relpose (eq_data)
  mjData* d_;
  SimConfig cfg_;
  PropulsionParams prop_;
  BatteryParams bat_;
  AtmosphereParams atm_;
  WindParams wind_;
  ImuParams imu_;
  MocapParams mocap_;
  EstimatorParams est_;
  RadioParams radio_;
  ServoParams servo_;
  std::vector<Waypoint> traj_;
  std::vector<PlantEvent> events_;
  std::size_t next_event_ = 0;
  std::vector<Fault> faults_;
  double stall_hold_[3] = {0, 0, 0};  // servo angle held by a stalled servo [rad]
  bool stall_was_[3] = {false, false, false};
  Eigen::Vector3d imu_stuck_gyro_ = Eigen::Vector3d::Zero(), imu_stuck_accel_ = Eigen::Vector3d::Zero();
  bool imu_stuck_was_ = false;

  double dt_;
  long tick_ = 0;
  Termination term_ = Termination::running;
  ControllerPort* ctrl_ = nullptr;
  RotorState rotor_s_;
  BatteryState bat_s_;
  WindState wind_s_;
  ImuState imu_s_;
  MocapState mocap_s_;
  EstimatorState est_s_;
  RadioState radio_s_;
  ControllerInput cin_{};
  ControllerOutput cout_{};
  double bus_goal_[3] = {0, 0, 0};
  double fb_now_[3] = {0, 0, 0}, fb_pending_[3] = {0, 0, 0};  // present-position readings
  double load_now_[3] = {0, 0, 0}, load_pending_[3] = {0, 0, 0};  // present-load readings, with them
  Rng load_rng_;
  long fb_deliver_ = -1;
  Setpoint interpolate(double t) const;
  // Where the last interpolation found its segment: the next search walks from there (ticks
  // move forward), so a long setpoint table costs no scan per tick; any t gives the same result.
  mutable std::size_t seg_hint_ = 1;
  double servo_tau_[3] = {0, 0, 0}, servo_current_ = 0;
  double rho_ = 1.225;
  double low_s_ = 0, sat_s_ = 0;  // time below the reference by more than the bound / with saturated ESCs [s]
  double v_site_prev_[3] = {0, 0, 0};
  bool have_v_prev_ = false;
  int warn_base_[mjNWARNING] = {};
  Metrics met_;
  LogStream logs_[kNumStreams];
};

}  // namespace dqp
