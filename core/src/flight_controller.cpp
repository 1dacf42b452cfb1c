#include "dq/flight_controller.hpp"

#include <Eigen/Geometry>
#include <cmath>
#include <new>

#include "finite.hpp"

namespace dq {
inline namespace DQ_PRECISION_NS {

// the default members, made out of the step's line (init, reset, the idle output)
DQ_COLD FlightControllerOutput::FlightControllerOutput() = default;
DQ_COLD FlightControllerState::FlightControllerState() = default;

namespace {
#if !defined(DQ_NO_DOUBLE)
L1Plant l1_plant(const FlightControllerParams& p, int axis) { return L1Plant{p.inertia_total[axis], p.quad.motor_tau}; }
#endif

// Destroys obj and constructs in its place the T that make() returns: no temporary to copy
// from (the returned value is constructed in place), and a copy is made by the copy
// constructor, which for Eigen copies a matrix's storage whole where its assignment goes
// coefficient by coefficient (more code).
template <class T, class Make>
inline void construct_in_place(T& obj, Make&& make) {
  obj.~T();
  ::new (static_cast<void*>(&obj)) T(make());
}

// The position loop's output copied field by field (its parts per axis, plain structs, whole):
// loads and stores where a copy of the whole struct is a library call
__attribute__((noinline)) void copy_position(const PositionOutput& from, PositionOutput& to) {
  to.thrust = from.thrust;
  to.att_cmd = from.att_cmd;
  to.acc_des_W = from.acc_des_W;
  for (int j = 0; j < 3; ++j) to.axis[j] = from.axis[j];
  to.tilt_limited = from.tilt_limited;
  to.thrust_limited = from.thrust_limited;
}
// (every field: 7 reals, 3 PidOutput, 2 bools)
static_assert(sizeof(PositionOutput) == (7 * sizeof(real) + 3 * sizeof(PidOutput) + 2 + alignof(PositionOutput) - 1) /
                                            alignof(PositionOutput) * alignof(PositionOutput),
              "copy_position copies every field of PositionOutput");

// Whether the sum of the values is finite: false when one is not (an infinity or a NaN makes
// the sum infinite or NaN), false too when finite ones overflow (a caller for which that
// changes nothing: the held inputs' fast path, whose fallback takes each field that is
// finite). One add per value.
inline real sum_of(real x) { return x; }
template <int N>
inline real sum_of(const Eigen::Matrix<real, N, 1>& v) {
  real s = v[0];
  for (int i = 1; i < N; ++i) s += v[i];
  return s;
}
template <class... T>
inline bool sum_finite(const T&... v) {
  const real s = (sum_of(v) + ...);
  return s - s == 0;
}

// Copy v into held when finite, else keep held; returns whether v was finite.
template <class V>
DQ_COLD __attribute__((noinline)) bool take(const V& v, V& held) {
  if (all_finite(v)) {
    held = v;
    return true;
  }
  return false;
}
// The held inputs taken whole when every field is finite (the usual step: one check of their
// sum, then the copy; out of the step's line, so that the two structs' fields are at short
// offsets from their pointers); false, held untouched, otherwise (then the step takes them
// field by field: a sum that overflowed gives the same result that way).
__attribute__((noinline)) bool take_all(const Sensors& in, Sensors& held) {
  if (!sum_finite(in.att, in.rate_B, in.pos_W, in.vel_W, in.accel_B)) return false;
  held.att = in.att;
  held.rate_B = in.rate_B;
  held.pos_W = in.pos_W;
  held.vel_W = in.vel_W;
  held.accel_B = in.accel_B;
  return true;
}
__attribute__((noinline)) bool take_all(const Setpoints& in, Setpoints& held) {
  if (!sum_finite(in.pos_W, in.vel_W, in.acc_W, in.yaw, in.att, in.thrust, in.ee_target_W, in.theta, in.torque_ff_B,
                  in.force_ff_B))
    return false;
  held.pos_W = in.pos_W;
  held.vel_W = in.vel_W;
  held.acc_W = in.acc_W;
  held.yaw = in.yaw;
  held.att = in.att;
  held.thrust = in.thrust;
  held.ee_target_W = in.ee_target_W;
  held.theta = in.theta;
  held.torque_ff_B = in.torque_ff_B;
  held.force_ff_B = in.force_ff_B;
  return true;
}
// The held inputs field by field (a non-finite field keeps its last finite value); the step
// takes them whole when every field is finite. Returns the fields' groups that were finite.
struct SensorsTaken {
  bool att_rate, nav, accel;
};
DQ_COLD __attribute__((noinline)) SensorsTaken take_each(const Sensors& in, Sensors& held) {
  SensorsTaken t;
  t.att_rate = take(in.att, held.att);
  t.att_rate &= take(in.rate_B, held.rate_B);
  t.nav = take(in.pos_W, held.pos_W);
  t.nav &= take(in.vel_W, held.vel_W);
  t.accel = take(in.accel_B, held.accel_B);
  return t;
}
DQ_COLD __attribute__((noinline)) bool take_each(const Setpoints& in, Setpoints& held) {
  bool ok = take(in.pos_W, held.pos_W);
  ok &= take(in.vel_W, held.vel_W);
  ok &= take(in.acc_W, held.acc_W);
  ok &= take(in.yaw, held.yaw);
  ok &= take(in.att, held.att);
  ok &= take(in.thrust, held.thrust);
  ok &= take(in.ee_target_W, held.ee_target_W);
  ok &= take(in.theta, held.theta);
  ok &= take(in.torque_ff_B, held.torque_ff_B);
  ok &= take(in.force_ff_B, held.force_ff_B);
  return ok;
}
// Attitude steps in a duration t >= 0, to the nearest, a half step rounded up with a
// 1e-3 step margin: a lead of exactly n + 1/2 steps (0.037 s at 2 ms) gives the same count
// in float and double and from parameters rounded to float.
DQ_COLD __attribute__((noinline)) int steps_in(real t, real dt) {
  return int(std::floor(t / dt + real(0.5) + real(1e-3)));
}
// v within the joints' range [theta_min, theta_max]
__attribute__((noinline)) Vec3 clamp_joints(const Vec3& v, const DeltaGeometry& g) {
  return v.cwiseMax(g.theta_min).cwiseMin(g.theta_max);
}
// step()'s output when it does not run (not initialised, an invalid dt): idle rotors, the
// last servo command held, every other field at its default; out of the step's line
DQ_COLD __attribute__((noinline)) void idle_output(bool ok, const QuadParams& q, const Vec3& theta_cmd,
                                                   FlightControllerOutput& out) {
  construct_in_place(out, [] { return FlightControllerOutput(); });
  out.omega.setConstant(ok ? q.omega_min : real(0));
  out.omega_norm = ok ? Vec4(out.omega / q.omega_max) : Vec4(Vec4::Zero());
  out.theta_cmd = theta_cmd;
  out.telemetry.flags |= ok ? kFlagInvalidDt : kFlagNotInitialised;
}
// The telemetry of the parts that did not run or failed (defaults), out of the step's line
DQ_COLD __attribute__((noinline)) void clear_l1(L1Output (&l1)[2]) {
  for (L1Output& o : l1) construct_in_place(o, [] { return L1Output(); });
}
DQ_COLD __attribute__((noinline)) void reset_l1(L1State& s, L1Output& o) {
  l1_reset(s);
  construct_in_place(o, [] { return L1Output(); });
}
DQ_COLD __attribute__((noinline)) void clear_ctf(CtfOutput& o) {
  construct_in_place(o, [] { return CtfOutput(); });
}
DQ_COLD __attribute__((noinline)) void reset_ctf_if_not_finite(CtfState& s) {
  if (!all_finite(s.servo.theta, s.servo.theta_dot)) construct_in_place(s, [] { return CtfState(); });
}
}  // namespace

DQ_COLD FlightControllerParams reference_flight_controller_params() {
  FlightControllerParams p;
  const real deg = kPi / 180;
  p.quad = QuadParams{real(1.00), Vec3(real(3.5e-3), real(3.5e-3), real(6.0e-3)), real(0.15), real(3.0e-6),
                      real(4.8e-8), real(1400), real(100), real(0.035), Vec3(0, 0, real(-0.04))};
  p.inertia_total = real(1.1) * p.quad.inertia;
  // roll, pitch: attitude PID (D on the filtered gyro) -> rate PI
  for (int i = 0; i < 2; ++i) {
    p.attitude.axis[i].angle = PidParams{real(3.5), real(1.05), real(0.05), real(0.005), real(0.5), real(4.0)};
    p.attitude.axis[i].rate = PidParams{real(0.06), real(0.09), 0, real(0.005), real(0.15), real(0.6)};
  }
  p.attitude.axis[2].angle = PidParams{real(2.0), real(0.2), 0, real(0.005), real(0.2), real(2.0)};
  p.attitude.axis[2].rate = PidParams{real(0.04), real(0.04), 0, real(0.005), real(0.05), real(0.1)};
  for (int j = 0; j < 2; ++j)
    p.position.axis[j] = PidParams{real(1.0), real(0.2), real(1.4), real(0.02), real(1.0), real(4.0)};
  p.position.axis[2] = PidParams{real(4.0), real(2.0), real(3.0), real(0.02), real(2.0), real(5.0)};
  p.position.mass = real(1.10);
  p.position.gravity = kStandardGravity;
  p.position.tilt_max = real(0.5);
  p.position.thrust_max = 4 * p.quad.k_F * p.quad.omega_max * p.quad.omega_max;
  p.l1 = L1Params{real(100), real(2), real(0.3), real(0.002)};
  const DeltaGeometry g{real(0.07), real(0.025), real(0.10), real(0.20), -20 * deg, 80 * deg, 81 * deg};
  p.ctf.servo = ServoParams{real(40), real(0.8), real(13.2), real(150)};
  p.ctf.geom = g;
  // src/deltaquad/inertia.py DeltaInertia defaults, payload unknown to the controller (0)
  p.ctf.inertia = DeltaInertia{real(0.015), real(0.053), real(6.8e-5), real(0.010), real(3.3333e-5), real(0.030), 0,
                               Vec3::Zero()};
  p.ctf.mount_B = p.quad.delta_mount_B;
  p.ctf.model = DeltaModel::full;
  p.ctf.inertia_cancellation = true;
  p.ctf.torque_limit = real(0.2);
  // unlimited: the nominal is FK of the joint setpoint, meaningful only when a plan
  // sends it (flying a plan: 0.04 m, controller.ee_max_correction)
  p.ee_hold = EeHoldParams{g, p.quad.delta_mount_B, 0};
  // preview lead: tuned on the 6.5 quick run (20-60 ms: 30 best; docs/control.md), three bus periods so that
  // the previewed goal is held in phase with the real one; servo lead and the servo model:
  // identified on the plant's RX-24F model (docs/control.md, tests/python/test_servo_identification.py)
  // (omega_n 57 rad/s, zeta 0.49, acc_max = stall torque at 11.7 V / 3.22e-3 kg m^2)
  p.arm_ff = ArmFeedforwardParams{ServoParams{real(57), real(0.49), real(13.2), real(780)},
                                  real(0.030), real(0.025), real(0.007), real(2.0),  real(0.035), real(0.2),
                                  real(0.3),   real(5.0),   real(0.05),  real(0),    real(0.03),  real(0.05),
                                  kReferenceLoadRate};
  p.att_rate_hz = 500;
  p.pos_rate_hz = 100;
  p.servo_rate_hz = 100;
  p.sensor_timeout = real(0.1);
  p.enable_position = true;
  p.enable_ctf = true;
  p.enable_l1 = true;
  p.enable_ee_hold = false;
  p.enable_preview = false;
  p.enable_servo_feedback = false;
  p.enable_payload_estimate = false;
  p.enable_force_ff = false;
  p.enable_com_hold = false;
  p.com_hold_tau = real(1.5);
  return p;
}

DQ_COLD Status validate(const FlightControllerParams& p) {
  if (validate(p.quad) != Status::ok || validate(p.attitude) != Status::ok || validate(p.position) != Status::ok ||
      validate(p.ctf) != Status::ok || validate(p.ee_hold.geom) != Status::ok)
    return Status::invalid_input;
  const real pos[] = {p.att_rate_hz, p.pos_rate_hz, p.servo_rate_hz, p.sensor_timeout,
                      p.inertia_total[0], p.inertia_total[1], p.inertia_total[2]};
  for (real v : pos)
    if (!std::isfinite(v) || !(v > 0)) return Status::invalid_input;
  if (!p.ee_hold.delta_mount_B.allFinite() || !(p.ee_hold.max_correction >= 0)) return Status::invalid_input;
  if (p.enable_com_hold && !(std::isfinite(p.com_hold_tau) && p.com_hold_tau > 0)) return Status::invalid_input;
#if defined(DQ_NO_PAYLOAD_ESTIMATE)
  if (p.enable_payload_estimate) return Status::invalid_input;  // left out of this build
#endif
#if defined(DQ_NO_COM_HOLD)
  if (p.enable_com_hold) return Status::invalid_input;  // left out of this build
#endif
  // the parts past the thesis need their parameters only when one of them is on (a caller
  // that fills the struct field by field and leaves them off may leave arm_ff zero)
  if (p.enable_preview || p.enable_servo_feedback || p.enable_payload_estimate || p.enable_force_ff) {
    if (validate(p.arm_ff) != Status::ok) return Status::invalid_input;
    // the ring buffers hold kRing attitude steps
    if (!((p.arm_ff.preview_lead + p.arm_ff.feedback_latency) * p.att_rate_hz < real(kRing - 2)))
      return Status::invalid_input;
  }
  return Status::ok;
}

namespace {
DQ_COLD bool pos_finite(real v) { return std::isfinite(v) && v > 0; }
DQ_COLD const char* pid_field(const PidParams& p, const char* const names[7]) {
  if (!(std::isfinite(p.kp) && p.kp >= 0)) return names[1];
  if (!(std::isfinite(p.ki) && p.ki >= 0)) return names[2];
  if (!(std::isfinite(p.kd) && p.kd >= 0)) return names[3];
  if (!pos_finite(p.tau_d)) return names[4];
  if (!pos_finite(p.i_limit)) return names[5];
  if (!pos_finite(p.out_limit)) return names[6];
  return validate(p) == Status::ok ? nullptr : names[0];
}
#define DQ_PID_NAMES(prefix)                                                                                  \
  {                                                                                                           \
    prefix, prefix ".kp", prefix ".ki", prefix ".kd", prefix ".tau_d", prefix ".i_limit", prefix ".out_limit" \
  }
const char* const kAttNames[3][2][7] = {
    {DQ_PID_NAMES("attitude.axis[0].angle"), DQ_PID_NAMES("attitude.axis[0].rate")},
    {DQ_PID_NAMES("attitude.axis[1].angle"), DQ_PID_NAMES("attitude.axis[1].rate")},
    {DQ_PID_NAMES("attitude.axis[2].angle"), DQ_PID_NAMES("attitude.axis[2].rate")}};
const char* const kPosNames[3][7] = {DQ_PID_NAMES("position.axis[0]"), DQ_PID_NAMES("position.axis[1]"),
                                     DQ_PID_NAMES("position.axis[2]")};
#undef DQ_PID_NAMES
}  // namespace

DQ_COLD const char* invalid_parameter(const FlightControllerParams& p) {
  const QuadParams& q = p.quad;
  if (!pos_finite(q.mass)) return "quad.mass";
  if (!q.inertia.allFinite() || !(q.inertia.minCoeff() > 0)) return "quad.inertia";
  if (!pos_finite(q.arm_length)) return "quad.arm_length";
  if (!pos_finite(q.k_F)) return "quad.k_F";
  if (!pos_finite(q.k_Q)) return "quad.k_Q";
  if (!pos_finite(q.omega_max)) return "quad.omega_max";
  if (!(std::isfinite(q.omega_min) && q.omega_min >= 0 && q.omega_min < q.omega_max)) return "quad.omega_min";
  if (!pos_finite(q.motor_tau)) return "quad.motor_tau";
  if (!q.delta_mount_B.allFinite()) return "quad.delta_mount_B";
  if (validate(q) != Status::ok) return "quad.inertia";  // triangle inequality
  if (!p.inertia_total.allFinite() || !(p.inertia_total.minCoeff() > 0)) return "inertia_total";
  for (int i = 0; i < 3; ++i) {
    if (const char* f = pid_field(p.attitude.axis[i].angle, kAttNames[i][0])) return f;
    if (const char* f = pid_field(p.attitude.axis[i].rate, kAttNames[i][1])) return f;
  }
  for (int i = 0; i < 3; ++i)
    if (const char* f = pid_field(p.position.axis[i], kPosNames[i])) return f;
  if (!pos_finite(p.position.mass)) return "position.mass";
  if (!pos_finite(p.position.gravity)) return "position.gravity";
  if (!pos_finite(p.position.tilt_max) || !(p.position.tilt_max < kPi / 2)) return "position.tilt_max";
  if (!pos_finite(p.position.thrust_max)) return "position.thrust_max";
  if (validate(p.position) != Status::ok) return "position";
  if (!pos_finite(p.l1.omega_c)) return "l1.omega_c";
  if (!pos_finite(p.l1.leak)) return "l1.leak";
  if (!pos_finite(p.l1.u_limit)) return "l1.u_limit";
  if (!pos_finite(p.l1.Ts)) return "l1.Ts";
  if (validate(p.ctf.servo) != Status::ok) return "ctf.servo";
  if (validate(p.ctf.geom) != Status::ok) return "ctf.geom";
  if (validate(p.ctf.inertia) != Status::ok) return "ctf.inertia";
  if (!p.ctf.mount_B.allFinite()) return "ctf.mount_B";
  if (!pos_finite(p.ctf.torque_limit)) return "ctf.torque_limit";
  if (validate(p.ctf) != Status::ok) return "ctf";
  if (validate(p.ee_hold.geom) != Status::ok) return "ee_hold.geom";
  if (!p.ee_hold.delta_mount_B.allFinite()) return "ee_hold.delta_mount_B";
  if (!(p.ee_hold.max_correction >= 0)) return "ee_hold.max_correction";
  if (!pos_finite(p.att_rate_hz)) return "att_rate_hz";
  if (!pos_finite(p.pos_rate_hz)) return "pos_rate_hz";
  if (!pos_finite(p.servo_rate_hz)) return "servo_rate_hz";
  if (!pos_finite(p.sensor_timeout)) return "sensor_timeout";
  if (p.enable_com_hold && !pos_finite(p.com_hold_tau)) return "com_hold_tau";
#if defined(DQ_NO_PAYLOAD_ESTIMATE)
  if (p.enable_payload_estimate) return "enable_payload_estimate";
#endif
#if defined(DQ_NO_COM_HOLD)
  if (p.enable_com_hold) return "enable_com_hold";
#endif
  if (validate(p) != Status::ok) return "params";
  return nullptr;
}

#if !defined(DQ_NO_DOUBLE)
DQ_COLD Status FlightController::init(const FlightControllerParams& p) {
  ok_ = false;
  Status st = validate(p);
  if (st != Status::ok) return st;
  L1Design d[2];
  for (int i = 0; i < 2; ++i) {
    st = l1_design(p.l1, l1_plant(p, i), p.attitude.axis[i], d[i]);
    if (st != Status::ok) return st;
  }
  return init(p, d);
}
#endif

DQ_COLD Status FlightController::init(const FlightControllerParams& p, const L1Design (&l1)[2]) {
  ok_ = false;
  Status st = validate(p);
  if (st != Status::ok) return st;
  for (int i = 0; i < 2; ++i)
    if (validate(l1[i], p.l1) != Status::ok) return Status::invalid_input;
  // copy-constructed in place (a caller may pass our own)
  if (&p != &p_) construct_in_place(p_, [&] { return p; });
  if (&l1 != &l1d_)
    for (int i = 0; i < 2; ++i) construct_in_place(l1d_[i], [&] { return l1[i]; });
  for (int i = 0; i < 2; ++i)
    l1_detect_form(l1d_[i]);  // (a design loaded from parameters: its form from its matrices)
  mix_p_ = MixerParams{p_.quad};
  mix_A_ = mixer_matrix(p_.quad);
  mix_Ai_ = mixer_inverse(p_.quad);
  pos_period_ = real(1) / p_.pos_rate_hz;
  servo_period_ = real(1) / p_.servo_rate_hz;
  construct_in_place(ctf_p_, [&] { return p_.ctf; });
  if (p_.enable_servo_feedback) ctf_p_.servo = p_.arm_ff.servo;
  const DeltaInertia& mi = p_.ctf.inertia;
  m_arm_ = 3 * mi.upper_arm_mass + mi.lower_link_mass * 3 + mi.platform_mass;
  // (arm_ff is validated, so finite, when one of its parts is on)
  ff_dt_ = real(1) / p_.att_rate_hz;
  ff_lead_steps_ = ff_lag_steps_[0] = ff_lag_steps_[1] = 0;
  ff_gain_ = 0;
  if (p_.enable_preview || p_.enable_servo_feedback) {
    const ArmFeedforwardParams& f = p_.arm_ff;
    ff_lead_steps_ = steps_in(f.preview_lead, ff_dt_);
    ff_lag_steps_[0] = steps_in(real(0) + f.feedback_latency, ff_dt_);
    ff_lag_steps_[1] = steps_in(f.preview_lead + f.feedback_latency, ff_dt_);
    ff_gain_ = real(1) - std::exp(-f.feedback_rate * ff_dt_);
  }
  reset();
  ok_ = true;
  return Status::ok;
}

void FlightController::com_hold(const Sensors& sn, const Vec3& theta_meas, real dt_pos, PositionInput& pin) {
  if (arm_model_.fn != nullptr) return;
  // the joints: the CTF's prediction of their motion (smooth, the servo model) when it runs,
  // else the present positions read over the bus
  Vec3 th;
  if (p_.enable_ctf && s_.ctf.primed)
    th = s_.ctf.servo.theta + (p_.enable_servo_feedback ? s_.theta_offset : Vec3(Vec3::Zero()));
  else if (theta_meas.allFinite())
    th = theta_meas;
  else
    return;
  DeltaInertia mi = p_.ctf.inertia;
  if (p_.enable_payload_estimate) {
    mi.payload_mass = s_.payload_est.mass;
    mi.payload_offset = s_.payload_est.offset_D;
  }
  Vec3 moment;
  if (delta_moving_first_moment(p_.ctf.geom, mi, th, moment) != Status::ok) return;
  const Vec3 c_B = moment / p_.position.mass;  // D axes are B's
  if (!s_.com_primed) {
    s_.com_lp_B = c_B;
    s_.com_primed = true;
  }
  s_.com_lp_B += (real(1) - std::exp(-dt_pos / p_.com_hold_tau)) * (c_B - s_.com_lp_B);
  const Vec3 dev_W = rotation_from_euler(sn.att) * (c_B - s_.com_lp_B);
  if (!dev_W.allFinite()) return;
  pin.pos_W += dev_W;
  if (dt_pos > 0) pin.vel_W += (dev_W - s_.com_dev_W) / dt_pos;
  s_.com_dev_W = dev_W;
}

DQ_COLD void FlightController::reset() {
  construct_in_place(s_, [] { return FlightControllerState(); });
  payload_estimate_reset(p_.arm_ff, s_.payload);
  // the factors the loops' first steps would make (the filters' exponentials, the bounds,
  // tan(tilt_max)) made here for steps of 1/att_rate_hz, so that the first full steps cost
  // what every other does; a step of another length makes its own (pid_update)
  if (!(std::isfinite(p_.att_rate_hz) && p_.att_rate_hz > 0)) return;
  const real dt = real(1) / p_.att_rate_hz;
  for (int i = 0; i < 3; ++i) {
    pid_prepare(p_.attitude.axis[i].angle, s_.attitude.angle[i], dt);
    pid_prepare(p_.attitude.axis[i].rate, s_.attitude.rate[i], dt);
  }
  // the position loop's step: the accumulated dt at which step() runs it (the same sums)
  // (added, then tested, as step() does: at least one step, at most the period's steps + 1)
  real acc = 0;
  for (int k = 0, n = steps_in(pos_period_, dt) + 1; k < n; ++k) {
    acc += dt;
    if (acc >= pos_period_ - real(0.25) * dt) {
      position_prepare(p_.position, s_.position, acc);
      break;
    }
  }
}

FlightControllerOutput FlightController::step(real dt, const Sensors& sensors, const Setpoints& setpoints) {
  FlightControllerOutput out;
  step(dt, sensors, setpoints, out);
  return out;
}

void FlightController::step(real dt, const Sensors& sensors, const Setpoints& setpoints,
                            FlightControllerOutput& out) {
  Telemetry& tm = out.telemetry;
  if (!ok_ || !std::isfinite(dt) || !(dt > 0)) {
    idle_output(ok_, p_.quad, s_.theta_cmd, out);
    return;
  }
  // the telemetry of the parts that run only on some steps (the rest is written below, in
  // place: the blocks write theirs directly, or reset it when they do not run)
  tm.flags = 0;
  tm.pos_tick = tm.servo_tick = false;
  // --- inputs: a non-finite value is replaced by the last finite one (held in place; with
  // nothing held yet, zeros stand in for the missing values); every field finite (the usual
  // step): all taken at once after one check
  Sensors& sn = s_.last_sensors;
  SensorsTaken st{true, true, true};
  if (!take_all(sensors, sn)) st = take_each(sensors, sn);
  if (!(st.att_rate && st.nav && st.accel)) {
    tm.flags |= kFlagSensorHold;
    s_.sensor_bad_time += dt;
  } else {
    s_.sensor_bad_time = 0;
  }
  const bool failsafe = !st.att_rate && s_.sensor_bad_time > p_.sensor_timeout;
  // R_WB of the attitude held above, made on first use (the position loop, the hold, the CTF)
  Mat3 R_WB;
  bool have_R = false;
  auto rot = [&]() -> const Mat3& {
    if (!have_R) {
      construct_in_place(R_WB, [&] { return rotation_from_euler(sn.att); });
      have_R = true;
    }
    return R_WB;
  };
  Setpoints& sp = s_.last_setpoints;
  if (!take_all(setpoints, sp) && !take_each(setpoints, sp)) tm.flags |= kFlagSetpointHold;
  // preview: used while the previewed reference is finite (no hold: without it, today's path)
  const DeltaGeometry& jg = p_.ee_hold.geom;
  const bool preview = p_.enable_preview && all_finite(setpoints.theta_ahead);
  Vec3 th_ahead = sp.theta;
  if (preview) {
    th_ahead = clamp_joints(setpoints.theta_ahead, jg);
    s_.ahead.push(th_ahead);
    tm.flags |= kFlagPreview;
  }

  // --- position loop (100 Hz); its output written in place into the telemetry and held
  real thrust = sp.thrust;
  AttitudeInput ain;  // (the attitude command made in place)
  Vec3& att_cmd = ain.att_cmd;
  att_cmd = sp.att;
  s_.pos_accum += dt;
  bool pos_written = false;  // tm.position holds this step's output (else the held one is copied in)
  if (p_.enable_position) {
    if (s_.first || s_.pos_accum >= pos_period_ - real(0.25) * dt) {
      PositionInput pin;
      pin.pos_ref_W = sp.pos_W;
      pin.vel_ref_W = sp.vel_W;
      pin.acc_ref_W = sp.acc_W;
      // feedforward force on the airframe (the arm's reaction, an external one) as acceleration
      {
        const Vec3 f_B = (p_.enable_force_ff ? s_.force_ff_B : Vec3(Vec3::Zero())) + sp.force_ff_B;
        if ((f_B.array() != 0).any()) {  // (a zero force adds nothing)
          const Vec3 a_ff = rot() * f_B / p_.position.mass;
          if (all_finite(a_ff)) pin.acc_ref_W += a_ff;
        }
      }
      pin.yaw_ref = sp.yaw;
      pin.pos_W = sn.pos_W;
      pin.vel_W = sn.vel_W;
      const real dt_pos = s_.first ? dt : s_.pos_accum;
#if !defined(DQ_NO_COM_HOLD)
      if (p_.enable_com_hold) com_hold(sn, sensors.theta_meas, dt_pos, pin);
#endif
      construct_in_place(tm.position, [&] { return position_update(p_.position, s_.position, pin, dt_pos); });
      if (all_finite(tm.position.thrust, tm.position.att_cmd)) {
        copy_position(tm.position, s_.last_pos);
        pos_written = true;
      } else {
        position_reset(s_.position);
        tm.flags |= kFlagOutputGuard;
      }
      s_.pos_accum = 0;
      tm.pos_tick = true;
    }
    thrust = s_.last_pos.thrust;
    att_cmd = s_.last_pos.att_cmd;
    if (s_.last_pos.tilt_limited) tm.flags |= kFlagTiltLimited;
  } else {
    s_.pos_accum = 0;
  }
  if (!pos_written) copy_position(s_.last_pos, tm.position);

  // --- attitude cascade (500 Hz); integrator states at the start of the step for the L1
  real xI1[2], xI2[2];
  for (int i = 0; i < 2; ++i) {
    xI1[i] = s_.attitude.rate[i].integral;
    xI2[i] = s_.attitude.angle[i].integral;
  }
  ain.att = sn.att;
  ain.rate_B = sn.rate_B;
  attitude_update_into(p_.attitude, s_.attitude, ain, dt, tm.attitude);
  if (!all_finite(tm.attitude.torque_B)) {
    attitude_reset(s_.attitude);
    tm.attitude.torque_B.setZero();
    tm.flags |= kFlagOutputGuard;
  }
  Vec3 torque = tm.attitude.torque_B;
  tm.torque_baseline_B = torque;

  // --- L1 on roll and pitch
  Vec3 ua = Vec3::Zero();
  bool l1_ran = false;
  if (p_.enable_l1 && !failsafe) {
    if (std::abs(dt - p_.l1.Ts) > real(0.01) * p_.l1.Ts) {
      tm.flags |= kFlagL1Skipped;
    } else {
      l1_ran = true;
      for (int i = 0; i < 2; ++i) {
        L1Input lin{att_cmd[i], sn.att[i], sn.rate_B[i], xI1[i], xI2[i], s_.attitude.angle[i].d_filt};
        L1Output& lo = tm.l1[i];
        l1_update_into(l1d_[i], s_.l1[i], lin, lo);
        if (!all_finite(lo.u_a, s_.l1[i].x_hat)) {
          reset_l1(s_.l1[i], lo);
          tm.flags |= kFlagL1Reset;
        }
        if (lo.limited) tm.flags |= kFlagL1Limited;
        ua[i] = lo.u_a;
      }
    }
  }
  if (!l1_ran) clear_l1(tm.l1);
  tm.torque_l1_B = ua;

  // --- servo commands at the bus rate (end-effector hold or direct); the hold's output
  // written in place into the telemetry (its defaults on the other steps)
  s_.servo_accum += dt;
  bool held = false;
  if (s_.first || s_.servo_accum >= servo_period_ - real(0.25) * dt) {
    s_.servo_accum = 0;
    tm.servo_tick = true;
    if (p_.enable_ee_hold) {
      EeHoldInput ein{sp.ee_target_W, sn.pos_W, rot()};
      // nominal platform (tool point) = FK of the direct joint setpoint (the plan's arm pose)
      Vec3 n_D;
#if !defined(DQ_DELTA_ONLY)
      if (ee_serial_) {
        n_D = serial_fk(*ee_serial_, sp.theta);
        if (p_.ee_hold.max_correction > 0 && n_D.allFinite()) ein.nominal_D = n_D;
        construct_in_place(tm.ee, [&] { return serial_ee_hold_update(*ee_serial_, p_.ee_hold, s_.ee, ein); });
      } else
#endif
      {
        if (p_.ee_hold.max_correction > 0 && delta_fk(p_.ee_hold.geom, sp.theta, n_D, false) == Status::ok)
          ein.nominal_D = n_D;
        construct_in_place(tm.ee, [&] { return ee_hold_update(p_.ee_hold, s_.ee, ein); });
      }
      held = true;
      s_.theta_cmd = tm.ee.theta_cmd;
      // the previewed goal: the hold's command moved by the reference's change ahead
      s_.theta_ahead_cmd = preview ? clamp_joints(s_.theta_cmd + th_ahead - sp.theta, jg) : s_.theta_cmd;
    } else if (preview) {
      // goal = the preview preview_lead ago = the reference servo_lead ahead
      s_.theta_cmd = s_.ahead.ago(dt == ff_dt_ ? ff_lead_steps_ : steps_in(p_.arm_ff.preview_lead, dt));
      s_.theta_ahead_cmd = th_ahead;
    } else {
      s_.theta_cmd = clamp_joints(sp.theta, jg);
      s_.theta_ahead_cmd = s_.theta_cmd;
    }
  }
  if (held) {
    if (tm.ee.held) tm.flags |= kFlagEeHeld;
    if (tm.ee.clipped) tm.flags |= kFlagEeClipped;
  } else {
    construct_in_place(tm.ee, [] { return EeHoldOutput(); });
  }

  // --- CTF (every attitude step: the servo model integrates at this rate)
  Vec3 ff = Vec3::Zero();
  s_.force_ff_B.setZero();
  if (p_.enable_ctf) {
    // the CTF's input made in place; g_B = R_WB^T (0, 0, -g): the last row of R_WB scaled
    CtfInput cin;
    cin.gravity_B = -p_.position.gravity * rot().row(2).transpose();
    const Vec3& g_B = cin.gravity_B;
    // servo feedback: offset of the model against the present positions, compared with the
    // model's own prediction of the same instant (preview_lead + latency back)
    if (p_.enable_servo_feedback && all_finite(sensors.theta_meas) && !s_.model_hist.empty()) {
      const bool cached = dt == ff_dt_;
      const int k = cached ? ff_lag_steps_[preview]
                           : steps_in((preview ? p_.arm_ff.preview_lead : real(0)) + p_.arm_ff.feedback_latency, dt);
      const Vec3 e = sensors.theta_meas - s_.model_hist.ago(k) - s_.theta_offset;
      const real a = cached ? ff_gain_ : real(1) - std::exp(-p_.arm_ff.feedback_rate * dt);
      if (all_finite(e)) {
        s_.theta_offset += a * e;
        s_.theta_offset = s_.theta_offset.cwiseMax(-p_.arm_ff.offset_max).cwiseMin(p_.arm_ff.offset_max);
      }
    }
    // the CTF's parameters (ctf_p_): the payload estimate fed into its model
    if (p_.enable_payload_estimate) {
      ctf_p_.inertia.payload_mass = s_.payload_est.mass;
      ctf_p_.inertia.payload_offset = s_.payload_est.offset_D;
    }
    cin.theta_cmd = preview ? s_.theta_ahead_cmd : s_.theta_cmd;
    cin.accel_B = sn.accel_B;
    if (p_.enable_servo_feedback) cin.theta_offset = s_.theta_offset;  // (else zero)
    ctf_update_into(ctf_p_, s_.ctf, arm_model_, cin, dt, tm.ctf);
    if (p_.enable_servo_feedback) s_.model_hist.push(tm.ctf.theta - cin.theta_offset);  // (read only there)
    if (tm.ctf.status != Status::ok || !all_finite(tm.ctf.torque_ff_B)) {
      tm.flags |= kFlagCtfFailed;
      reset_ctf_if_not_finite(s_.ctf);
    } else {
      ff = tm.ctf.torque_ff_B;
    }
    if (tm.ctf.external_model) tm.flags |= kFlagCtfExternal;
    if (tm.ctf.limited) tm.flags |= kFlagCtfLimited;
    // the arm's reaction force beyond the weight of its own moving parts (which the
    // position loop's mass holds): F_ff = -(F_arm - m_arm g_B)
    if (p_.enable_force_ff && !tm.ctf.external_model && tm.ctf.status == Status::ok) {
      const Vec3 f = -(tm.ctf.force_arm_B - m_arm_ * g_B);
      if (all_finite(f) && f.norm() < real(0.5) * p_.position.mass * p_.position.gravity) s_.force_ff_B = f;
    }
#if !defined(DQ_NO_PAYLOAD_ESTIMATE)
    if (p_.enable_payload_estimate && !failsafe) {
      // the CTF model's joint rates and the body rates below `rate`
      const auto turning_slower_than = [&](real rate) {
        return tm.ctf.status == Status::ok && tm.ctf.theta_dot.cwiseAbs().maxCoeff() < rate &&
               sn.rate_B.cwiseAbs().maxCoeff() < rate;
      };
      // payload from the servos' present load at each bus reading (arm_feedforward.hpp): the
      // built-in Delta model's static load at the present positions, in the gravity the arm
      // feels. Slow: the CTF model's joint rates and the body rates below load_rate (a planned
      // move and a fast swing are left out; the end-effector hold's small corrections average
      // out). (The static model is evaluated only on the readings the gate lets through.)
      if (arm_model_.fn == nullptr && tm.servo_tick && turning_slower_than(p_.arm_ff.load_rate) &&
          all_finite(sensors.tau_load, sensors.theta_meas)) {
        Vec3 tau_arm, s_reg;
        if (delta_static_load(p_.ctf.geom, p_.ctf.inertia, sensors.theta_meas, g_B - sn.accel_B, p_.ctf.model,
                              tau_arm, s_reg) == Status::ok) {
          s_.payload_est.mass = payload_load_update(p_.arm_ff, s_.payload_load, sensors.tau_load, tau_arm, s_reg,
                                                    true, real(1) / p_.servo_rate_hz);
          s_.payload_est.offset_D.setZero();  // not observable from the loads
        }
      }
      // payload: residual torque beyond the model at a quasi-static hover -> RLS (without load readings)
      if (tm.ctf.status == Status::ok && s_.payload_load.samples == 0 && !all_finite(sensors.tau_load)) {
        Vec3 pD = tm.ctf.platform_D;  // the built-in model's FK of its joint angles
        if (!tm.ctf.external_model || delta_fk(p_.ctf.geom, tm.ctf.theta, pD, false) == Status::ok) {
          const Vec3 r_B = p_.ctf.mount_B + pD;
          const Vec3 model_payload = s_.payload_est.mass * (r_B + s_.payload_est.offset_D).cross(g_B);
          const Vec3 resid = -(tm.torque_baseline_B + ua + sp.torque_ff_B);
          s_.payload_est =
              payload_estimate_update(p_.arm_ff, s_.payload, Vec3(resid.x(), resid.y(), 0), model_payload, r_B, g_B,
                                      turning_slower_than(p_.arm_ff.static_rate), dt);
        }
      }
    }
#endif
  } else {
    clear_ctf(tm.ctf);
  }
  tm.torque_ff_B = ff;
  tm.force_ff_B = s_.force_ff_B;
  tm.payload = s_.payload_est;
  tm.theta_offset = s_.theta_offset;

  // --- sum, mixer
  torque += ua + ff + sp.torque_ff_B;
  if (failsafe) {
    tm.flags |= kFlagFailsafe;
    torque.setZero();
    thrust = p_.position.mass * p_.position.gravity;
    att_cmd.setZero();
  }
  if (!all_finite(torque, thrust)) {
    torque.setZero();
    thrust = p_.position.mass * p_.position.gravity;
    tm.flags |= kFlagOutputGuard;
  }
  tm.torque_cmd_B = torque;
  tm.thrust_cmd = thrust;
  tm.att_cmd = att_cmd;
  const Vec4 wrench(thrust, torque[0], torque[1], torque[2]);
  mixer_update_into(mix_p_, mix_A_, mix_Ai_, wrench, tm.mixer);
  if (tm.mixer.saturated) tm.flags |= kFlagMixerSaturated;
  if (tm.mixer.thrust_limited) tm.flags |= kFlagThrustLimited;
  // the L1 motor model sees the torque command of its loop (u_b + u_a)
  if (p_.enable_l1 && !failsafe)
    for (int i = 0; i < 2; ++i) l1_commit(l1d_[i], s_.l1[i], tm.torque_baseline_B[i] + ua[i]);

  out.omega = tm.mixer.omega;
  out.omega_norm = tm.mixer.omega_norm;
  out.theta_cmd = s_.theta_cmd;
  if (!all_finite(out.omega, out.theta_cmd)) {
    out.omega.setConstant(p_.quad.omega_min);
    out.omega_norm = out.omega / p_.quad.omega_max;
    out.theta_cmd.setZero();
    tm.flags |= kFlagOutputGuard;
  }
  s_.first = false;
}

}  // namespace DQ_PRECISION_NS
}  // namespace dq
