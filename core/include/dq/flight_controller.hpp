// The flight controller: the composition of the blocks (Haberfeld 2017, fig.
// 4.1 and 4.4) behind one call a C++ loop (the simulator, the firmware) makes
// without Python:
//   FlightController fc;  fc.init(params);  out = fc.step(dt, sensors, setpoints);
// No heap: the object holds every state and the L1 designs by value.
//
// Rates (docs/conventions.md): call step() at the attitude rate, every 1/att_rate_hz
// (500 Hz). The position loop runs on the calls where its accumulated dt
// reaches 1/pos_rate_hz (100 Hz) and the servo command is refreshed when the
// servo accumulator reaches 1/servo_rate_hz (bus rate, 100 Hz); in between
// their last outputs are held. The L1 matrices are designed for
// Ts = 1/att_rate_hz: a step whose dt differs by more than 1 % skips the L1
// (l1_skipped flag).
//
// DQ_DELTA_ONLY (the firmware build, firmware/CMakeLists.txt): the built-in Delta only;
// set_arm_model and set_ee_serial do not exist, so no external arm model or serial arm
// can be given (the C interface has neither).
// DQ_NO_PAYLOAD_ESTIMATE, DQ_NO_COM_HOLD (firmware build options, off by default): the
// payload estimators and the centre-of-mass hold are left out; validate() rejects
// enable_payload_estimate or enable_com_hold on (invalid_parameter names the switch).
//
// Parts (switchable): baseline attitude cascade (always), position loop (or
// direct attitude + thrust setpoints), CTF, L1 on roll and pitch, end-effector
// position hold (or direct joint commands); around the CTF (arm_feedforward.hpp):
// preview of the arm reference (enable_preview, active while
// Setpoints::theta_ahead is finite), the servos' present positions correcting
// the CTF's prediction (enable_servo_feedback), the payload estimate fed into the
// CTF model (enable_payload_estimate), the arm's reaction force into the position
// loop (enable_force_ff), the vehicle's centre of mass held instead of the airframe's
// (enable_com_hold: the position loop sees the airframe plus the arm's share of the
// centre of mass beyond its com_hold_tau low-pass, so the arm's fast moves, which
// leave the centre of mass where it is, do not make the position loop tilt the
// vehicle; the slow part returns the airframe to its setpoint). Setpoints::torque_ff_B / force_ff_B add a feedforward
// computed elsewhere (a ground station, an oracle from a log).
//
// NaN safety: every input is checked. A non-finite sensor value is replaced by
// the last finite one (sensor_hold); past sensor_timeout the controller gives
// up attitude control and commands level, hover thrust with zero torque
// (failsafe). A non-finite setpoint is replaced by the last finite one
// (setpoint_hold). A non-finite block output is dropped (that block is reset
// and flagged). Motor and servo outputs are always finite.
#pragma once

#include "dq/arm_feedforward.hpp"
#include "dq/attitude_control.hpp"
#include "dq/ctf.hpp"
#include "dq/ee_hold.hpp"
#include "dq/l1_adaptive.hpp"
#include "dq/mixer.hpp"
#include "dq/position_control.hpp"

namespace dq {
inline namespace DQ_PRECISION_NS {

struct FlightControllerParams {
  QuadParams quad;            // airframe (mixer, motor lag)
  Vec3 inertia_total;         // airframe + arm at rest, for the L1 design [kg m^2]
  AttitudeParams attitude;
  PositionParams position;
  L1Params l1;
  CtfParams ctf;
  EeHoldParams ee_hold;
  ArmFeedforwardParams arm_ff;
  real att_rate_hz;           // attitude / rate loops [Hz]
  real pos_rate_hz;           // position loop [Hz]
  real servo_rate_hz;         // servo bus [Hz]
  real sensor_timeout;        // [s]
  bool enable_position;       // position loop on (else attitude + thrust setpoints)
  bool enable_ctf;
  bool enable_l1;
  bool enable_ee_hold;        // end-effector world hold (else direct joint commands)
  bool enable_preview;        // use Setpoints::theta_ahead when finite (arm_feedforward.hpp)
  bool enable_servo_feedback; // correct the CTF's joint prediction with Sensors::theta_meas
  bool enable_payload_estimate;  // estimate the payload and feed it into the CTF model
  bool enable_force_ff;       // the arm's reaction force into the position loop
  bool enable_com_hold;       // hold the vehicle's centre of mass through the arm's moves
  real com_hold_tau;          // low-pass time constant of the arm's centre-of-mass share [s]
};

struct Sensors {
  Vec3 pos_W = Vec3::Zero();    // [m]
  Vec3 vel_W = Vec3::Zero();    // [m/s]
  Vec3 att = Vec3::Zero();      // roll, pitch, yaw [rad]
  Vec3 rate_B = Vec3::Zero();   // gyro [rad/s]
  Vec3 accel_B = Vec3::Zero();  // kinematic acceleration of the airframe in B [m/s^2]
  // servo present positions as read over the bus [rad]; NaN: no reading
  Vec3 theta_meas = Vec3::Constant(std::numeric_limits<real>::quiet_NaN());
  // servo present load as read over the bus (the RX-24F's present-load register), the
  // torque each servo delivers on its joint, positive along +theta [N m]; NaN: no reading.
  // With readings, enable_payload_estimate takes the mass from them (payload_load_update)
  Vec3 tau_load = Vec3::Constant(std::numeric_limits<real>::quiet_NaN());
};

struct Setpoints {
  Vec3 pos_W = Vec3::Zero(), vel_W = Vec3::Zero(), acc_W = Vec3::Zero();
  real yaw = 0;                     // [rad]
  Vec3 att = Vec3::Zero();          // direct attitude command (enable_position = false) [rad]
  real thrust = 0;                  // direct thrust (enable_position = false) [N]
  Vec3 ee_target_W = Vec3::Zero();  // end-effector target (enable_ee_hold) [m]
  Vec3 theta = Vec3::Zero();        // direct joint command (enable_ee_hold = false) [rad]
  // the joint reference ArmFeedforwardParams::servo_lead + preview_lead ahead [rad]; NaN: no preview
  Vec3 theta_ahead = Vec3::Constant(std::numeric_limits<real>::quiet_NaN());
  Vec3 torque_ff_B = Vec3::Zero();  // external feedforward torque, added to the command [N m]
  Vec3 force_ff_B = Vec3::Zero();   // external feedforward force on the airframe (position loop) [N]
};

// Flags, one bit each.
enum FcFlag : std::uint32_t {
  kFlagSensorHold = 1u << 0,
  kFlagFailsafe = 1u << 1,
  kFlagSetpointHold = 1u << 2,
  kFlagL1Reset = 1u << 3,
  kFlagL1Skipped = 1u << 4,
  kFlagL1Limited = 1u << 5,
  kFlagCtfFailed = 1u << 6,
  kFlagCtfExternal = 1u << 7,   // the CTF used the arm model given by set_arm_model
  kFlagCtfLimited = 1u << 8,
  kFlagEeHeld = 1u << 9,
  kFlagMixerSaturated = 1u << 10,
  kFlagThrustLimited = 1u << 11,
  kFlagTiltLimited = 1u << 12,
  kFlagNotInitialised = 1u << 13,
  kFlagOutputGuard = 1u << 14,
  kFlagEeClipped = 1u << 15,    // the end-effector hold's correction hit EeHoldParams::max_correction
  kFlagPreview = 1u << 16,      // the arm preview was used this step
  kFlagInvalidDt = 1u << 17,    // step() got dt <= 0 or non-finite: idle output, state untouched
};

struct Telemetry {
  std::uint32_t flags = 0;
  bool pos_tick = false, servo_tick = false;
  PositionOutput position;
  AttitudeOutput attitude;
  L1Output l1[2];              // roll, pitch
  CtfOutput ctf;
  EeHoldOutput ee;
  MixerOutput mixer;
  Vec3 torque_baseline_B = Vec3::Zero();  // u_b [N m]
  Vec3 torque_ff_B = Vec3::Zero();        // CTF [N m]
  Vec3 torque_l1_B = Vec3::Zero();        // u_a (x, y) [N m]
  Vec3 torque_cmd_B = Vec3::Zero();       // sum sent to the mixer [N m]
  real thrust_cmd = 0;                    // [N]
  Vec3 att_cmd = Vec3::Zero();            // [rad]
  Vec3 force_ff_B = Vec3::Zero();         // feedforward force into the position loop [N]
  PayloadEstimate payload;                // the estimate fed into the CTF
  Vec3 theta_offset = Vec3::Zero();       // servo-feedback offset of the CTF's joint model [rad]
};

struct FlightControllerOutput {
  Vec4 omega = Vec4::Zero();      // rotor speed commands [rad/s]
  Vec4 omega_norm = Vec4::Zero(); // omega / omega_max
  Vec3 theta_cmd = Vec3::Zero();  // servo commands [rad]
  Telemetry telemetry;
  // (made at init, for the idle output and by the value-returning step(), not by the step in
  // place: defined out of line, cold, optimised for size)
  FlightControllerOutput();
};

// (the fields the step reads most come first: a float load reaches 1020 bytes past its base)
struct FlightControllerState {
  real sensor_bad_time = 0;
  real pos_accum = 0, servo_accum = 0;
  bool first = true;
  bool com_primed = false;
  Vec3 theta_cmd = Vec3::Zero();
  Vec3 theta_ahead_cmd = Vec3::Zero();  // the previewed goal latched at the servo tick
  Vec3 theta_offset = Vec3::Zero();
  Vec3 force_ff_B = Vec3::Zero();       // the CTF's reaction-force feedforward, last step [N]
  PayloadEstimate payload_est;
  Sensors last_sensors;
  Setpoints last_setpoints;
  PositionOutput last_pos;
  AttitudeState attitude;
  L1State l1[2];
  PositionState position;
  CtfState ctf;
  EeHoldState ee;
  Vec3 com_lp_B = Vec3::Zero();         // the arm's centre-of-mass share, low-passed [m]
  Vec3 com_dev_W = Vec3::Zero();        // its fast part in W at the last position step [m]
  PayloadEstimatorState payload;
  PayloadLoadState payload_load;        // the estimate from the servos' load (Sensors::tau_load)
  Vec3Ring ahead;                       // previewed references, one per step
  Vec3Ring model_hist;                  // the CTF model's joint angles, one per step
  // (made at init and reset only: defined out of line, cold, optimised for size)
  FlightControllerState();
};

// The reference vehicle's defaults (QuadParams defaults, the tuned gains).
// src/deltaquad/control/params.py mirrors them field by field with units and
// sources; a test checks that the two agree.
FlightControllerParams reference_flight_controller_params();

// invalid_input when a part is invalid, singular when the L1 design fails.
Status validate(const FlightControllerParams& p);

// The dotted name of the first parameter validate() rejects ("position.mass",
// "attitude.axis[1].rate.kp", ...; a static string), or nullptr when every
// field is valid.
const char* invalid_parameter(const FlightControllerParams& p);

class FlightController {
 public:
#if !defined(DQ_NO_DOUBLE)
  // Designs the L1 for both axes; on failure the controller is not usable
  // (step() then outputs idle with kFlagNotInitialised).
  Status init(const FlightControllerParams& p);
#endif
  // Takes the L1 designs of roll and pitch made elsewhere (l1_design on the
  // ground: the microcontroller has no double precision to make them);
  // invalid_input when a design fails validate(design, p.l1).
  Status init(const FlightControllerParams& p, const L1Design (&l1)[2]);
  void reset();
  FlightControllerOutput step(real dt, const Sensors& sensors, const Setpoints& setpoints);
  // The same into out, which the caller keeps (a loop that holds its output in static
  // storage: no copy of the telemetry). Every field of out is written.
  void step(real dt, const Sensors& sensors, const Setpoints& setpoints, FlightControllerOutput& out);
#if !defined(DQ_DELTA_ONLY)
  // Replaces the CTF's built-in Delta model (a serial arm's own model, say).
  void set_arm_model(const ArmReactionModel& m) { arm_model_ = m; }
  // The end-effector hold for the serial arm: with a model set (nullptr: none, the
  // default) enable_ee_hold holds its tool point (serial_ee_hold_update; the joint
  // setpoint is the arm's joint angles, its FK the nominal) instead of the Delta's platform.
  void set_ee_serial(const SerialArmParams* arm) { ee_serial_ = arm; }
#endif

  const FlightControllerParams& params() const { return p_; }
  const FlightControllerState& state() const { return s_; }
  const L1Design& l1_design_axis(int i) const { return l1d_[i]; }
  bool initialised() const { return ok_; }

 private:
  // enable_com_hold: adds the fast part of the arm's centre-of-mass share to the position
  // loop's measured position and velocity (the built-in Delta model only)
  void com_hold(const Sensors& sn, const Vec3& theta_meas, real dt_pos, PositionInput& pin);

  // (the scalars and the state the step reads first, then the parameters: a float load
  // reaches 1020 bytes past its base)
  bool ok_ = false;
  real pos_period_ = 0, servo_period_ = 0;  // 1 / pos_rate_hz, 1 / servo_rate_hz of p_
  // the arm feedforward's factors for steps of ff_dt_ = 1 / att_rate_hz, made at init with the
  // expressions step() would use (a step of another length makes its own): the preview's
  // lead in steps, the servo feedback's history lag in steps without and with the preview
  // and its observer gain 1 - exp(-feedback_rate dt)
  real ff_dt_ = 0;
  int ff_lead_steps_ = 0, ff_lag_steps_[2] = {0, 0};
  real ff_gain_ = 0;
  real m_arm_ = 0;  // the arm's moving mass of p_.ctf.inertia (the force feedforward) [kg]
  FlightControllerState s_{};
  FlightControllerParams p_{};
  // the CTF's parameters: p_.ctf, with the servo feedback's servo model (enable_servo_feedback)
  // and the payload estimate (written each step, enable_payload_estimate)
  CtfParams ctf_p_{};
  MixerParams mix_p_{};
  Mat4 mix_A_ = Mat4::Zero(), mix_Ai_ = Mat4::Zero();  // mixer_matrix, mixer_inverse of p_.quad
  L1Design l1d_[2]{};
#if defined(DQ_DELTA_ONLY)
  // the built-in Delta only (the firmware build): no external arm model, no serial arm
  static constexpr ArmReactionModel arm_model_{};
#else
  ArmReactionModel arm_model_{};
  const SerialArmParams* ee_serial_ = nullptr;
#endif
};

}  // namespace DQ_PRECISION_NS
}  // namespace dq
