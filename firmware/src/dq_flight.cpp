// The C interface (firmware/include/dq_flight.h) over the core's FlightController.
#include "dq_flight.h"

#include <cmath>
#include <cstring>
#include <limits>
#include <new>

#include "dq/flight_controller.hpp"
#include "dq_flight_core.hpp"

// Init-time code is marked cold (optimised for size); the step path is not.
#define DQ_COLD __attribute__((cold))

namespace {

using dq::real;
using dq::Vec3;


// Static storage, constructed by dq_fc_init (placement new, no heap): nothing here
// needs the C++ constructors to have run at start-up (the Crazyflie's start-up code
// does not run them).
alignas(dq::FlightController) unsigned char g_fc_mem[sizeof(dq::FlightController)];
alignas(dq::FlightControllerOutput) unsigned char g_out_mem[sizeof(dq::FlightControllerOutput)];
dq::FlightController* g_fc = nullptr;
dq::FlightControllerOutput* g_out = nullptr;  // the last step's output and telemetry (written in place)
bool g_stepped = false;

bool fin(float v) { return std::isfinite(v); }
bool pos(float v) { return std::isfinite(v) && v > 0; }
bool nonneg(float v) { return std::isfinite(v) && v >= 0; }
bool fin3(const float* v) { return fin(v[0]) && fin(v[1]) && fin(v[2]); }
bool pid_ok(const dq_pid_params_t& p) {
  return nonneg(p.kp) && nonneg(p.ki) && nonneg(p.kd) && pos(p.tau_d) && pos(p.i_limit) && pos(p.out_limit);
}
Vec3 v3(const float* v) { return Vec3(real(v[0]), real(v[1]), real(v[2])); }
void put3(const Vec3& v, float* o) {
  for (int i = 0; i < 3; ++i) o[i] = float(v[i]);
}
dq::PidParams pid(const dq_pid_params_t& p) {
  return dq::PidParams{real(p.kp), real(p.ki), real(p.kd), real(p.tau_d), real(p.i_limit), real(p.out_limit)};
}
void pid_c(const dq::PidParams& p, dq_pid_params_t& o) {
  o = dq_pid_params_t{float(p.kp), float(p.ki), float(p.kd), float(p.tau_d), float(p.i_limit), float(p.out_limit)};
}
template <class M>
void load(M& m, const float* v) {
  for (int i = 0; i < int(m.size()); ++i) m.data()[i] = real(v[i]);
}

DQ_COLD bool design_ok(const dq_l1_design_t& d, const dq_params_t& p) {
  const float* arrays[] = {d.K, d.eAT, d.PhiBr, d.PhiBm, d.PhiBum, d.Fc, d.Gc, d.Hc, d.Fu, d.Gu, d.Hu, d.Du};
  const int sizes[] = {36, 36, 6, 6, 30, 4, 2, 2, 25, 25, 5, 5};
  for (int a = 0; a < 12; ++a)
    for (int i = 0; i < sizes[a]; ++i)
      if (!fin(arrays[a][i])) return false;
  if (!(d.motor_alpha > 0 && d.motor_alpha < 1)) return false;
  return std::fabs(d.Ts - p.l1.Ts) <= 1e-6f * p.l1.Ts && std::fabs(d.u_limit - p.l1.u_limit) <= 1e-6f * p.l1.u_limit;
}

DQ_COLD dq_error_t check(const dq_params_t& p) {
  // a part this build leaves out is refused first, whatever its parameters
#if defined(DQ_NO_PAYLOAD_ESTIMATE)
  if (p.enable_payload_estimate) return DQ_ERR_PAYLOAD_ESTIMATE_LEFT_OUT;
#endif
#if defined(DQ_NO_COM_HOLD)
  if (p.enable_com_hold) return DQ_ERR_COM_HOLD_LEFT_OUT;
#endif
  const auto& q = p.quad;
  if (!pos(q.mass)) return DQ_ERR_QUAD_MASS;
  const float* I = q.inertia;
  if (!pos(I[0]) || !pos(I[1]) || !pos(I[2]) || I[0] + I[1] < I[2] || I[1] + I[2] < I[0] || I[0] + I[2] < I[1])
    return DQ_ERR_QUAD_INERTIA;
  if (!pos(q.arm_length)) return DQ_ERR_QUAD_ARM_LENGTH;
  if (!pos(q.k_F)) return DQ_ERR_QUAD_K_F;
  if (!pos(q.k_Q)) return DQ_ERR_QUAD_K_Q;
  if (!pos(q.omega_max)) return DQ_ERR_QUAD_OMEGA_MAX;
  if (!nonneg(q.omega_min) || !(q.omega_min < q.omega_max)) return DQ_ERR_QUAD_OMEGA_MIN;
  if (!pos(q.motor_tau)) return DQ_ERR_QUAD_MOTOR_TAU;
  if (!fin3(q.delta_mount_B)) return DQ_ERR_QUAD_DELTA_MOUNT;
  if (!pos(p.inertia_total[0]) || !pos(p.inertia_total[1]) || !pos(p.inertia_total[2])) return DQ_ERR_INERTIA_TOTAL;
  for (int i = 0; i < 3; ++i) {
    if (!pid_ok(p.att_angle[i])) return dq_error_t(DQ_ERR_ATT_ANGLE_ROLL + i);
    if (!pid_ok(p.att_rate[i])) return dq_error_t(DQ_ERR_ATT_RATE_ROLL + i);
  }
  for (int i = 0; i < 3; ++i)
    if (!pid_ok(p.position.axis[i])) return dq_error_t(DQ_ERR_POS_X + i);
  if (!pos(p.position.mass)) return DQ_ERR_POS_MASS;
  if (!pos(p.position.gravity)) return DQ_ERR_POS_GRAVITY;
  if (!pos(p.position.tilt_max) || !(p.position.tilt_max < float(dq::kPi) / 2)) return DQ_ERR_POS_TILT_MAX;
  if (!pos(p.position.thrust_max)) return DQ_ERR_POS_THRUST_MAX;
  if (!pos(p.l1.omega_c)) return DQ_ERR_L1_OMEGA_C;
  if (!pos(p.l1.leak)) return DQ_ERR_L1_LEAK;
  if (!pos(p.l1.u_limit)) return DQ_ERR_L1_U_LIMIT;
  if (!pos(p.att_rate_hz) || !pos(p.pos_rate_hz) || !pos(p.servo_rate_hz)) return DQ_ERR_RATES;
  if (!pos(p.l1.Ts) || !(std::fabs(p.l1.Ts * p.att_rate_hz - 1) <= 1e-4f)) return DQ_ERR_L1_TS;
  const auto& s = p.servo;
  if (!pos(s.omega_n) || !pos(s.zeta) || !pos(s.rate_max) || !pos(s.acc_max)) return DQ_ERR_SERVO;
  const auto& g = p.delta;
  if (!pos(g.base_radius) || !pos(g.platform_radius) || !pos(g.upper_arm) || !pos(g.lower_arm) ||
      !(g.lower_arm > std::fabs(g.base_radius - g.platform_radius) - g.upper_arm))
    return DQ_ERR_DELTA_LENGTHS;
  if (!fin(g.theta_min) || !fin(g.theta_max) || !(g.theta_min < g.theta_max)) return DQ_ERR_DELTA_THETA_LIMITS;
  if (!pos(g.passive_max) || g.passive_max > float(dq::kPi) / 2) return DQ_ERR_DELTA_PASSIVE_MAX;
  const auto& a = p.arm;
  if (!pos(a.upper_arm_mass) || !pos(a.upper_arm_com) || !pos(a.lower_link_mass) || !pos(a.platform_mass) ||
      !nonneg(a.payload_mass))
    return DQ_ERR_ARM_MASSES;
  if (!pos(a.upper_arm_inertia) ||
      a.upper_arm_inertia < a.upper_arm_mass * a.upper_arm_com * a.upper_arm_com * (1 - 16 * float(dq::kEps)))
    return DQ_ERR_ARM_UPPER_INERTIA;
  if (!nonneg(a.lower_link_inertia)) return DQ_ERR_ARM_LOWER_INERTIA;
  if (!fin3(a.payload_offset)) return DQ_ERR_ARM_PAYLOAD_OFFSET;
  if (p.ctf_model > 2) return DQ_ERR_CTF_MODEL;
  if (!pos(p.ctf_torque_limit)) return DQ_ERR_CTF_TORQUE_LIMIT;
  if (!nonneg(p.ee_max_correction)) return DQ_ERR_EE_MAX_CORRECTION;
  if (!pos(p.sensor_timeout)) return DQ_ERR_SENSOR_TIMEOUT;
  for (int i = 0; i < 2; ++i)
    if (!design_ok(p.l1_design[i], p)) return dq_error_t(DQ_ERR_L1_DESIGN_ROLL + i);
  if (p.enable_preview || p.enable_servo_feedback || p.enable_payload_estimate || p.enable_force_ff) {
    const auto& f = p.arm_ff;
    if (!pos(f.omega_n)) return DQ_ERR_FF_OMEGA_N;
    if (!pos(f.zeta)) return DQ_ERR_FF_ZETA;
    if (!pos(f.rate_max)) return DQ_ERR_FF_RATE_MAX;
    if (!pos(f.acc_max)) return DQ_ERR_FF_ACC_MAX;
    if (!nonneg(f.preview_lead)) return DQ_ERR_FF_PREVIEW_LEAD;
    if (!nonneg(f.servo_lead)) return DQ_ERR_FF_SERVO_LEAD;
    if (!nonneg(f.feedback_latency)) return DQ_ERR_FF_FEEDBACK_LATENCY;
    if (!pos(f.feedback_rate)) return DQ_ERR_FF_FEEDBACK_RATE;
    if (!nonneg(f.offset_max)) return DQ_ERR_FF_OFFSET_MAX;
    if (!pos(f.payload_max)) return DQ_ERR_FF_PAYLOAD_MAX;
    if (!pos(f.payload_tau)) return DQ_ERR_FF_PAYLOAD_TAU;
    if (!pos(f.payload_forget)) return DQ_ERR_FF_PAYLOAD_FORGET;
    if (!pos(f.payload_sigma_m)) return DQ_ERR_FF_PAYLOAD_SIGMA_M;
    if (!nonneg(f.payload_sigma_mc)) return DQ_ERR_FF_PAYLOAD_SIGMA_MC;
    if (!nonneg(f.payload_offset_max)) return DQ_ERR_FF_PAYLOAD_OFFSET_MAX;
    if (!pos(f.static_rate)) return DQ_ERR_FF_STATIC_RATE;
    // the controller keeps kRing attitude steps of history (arm_feedforward.hpp)
    if (!((f.preview_lead + f.feedback_latency) * p.att_rate_hz < float(dq::kRing - 2))) return DQ_ERR_FF_HORIZON;
  }
  if (p.enable_com_hold && !pos(p.com_hold_tau)) return DQ_ERR_COM_HOLD_TAU;
  return DQ_OK;
}

DQ_COLD dq::FlightControllerParams to_core(const dq_params_t& c) {
  dq::FlightControllerParams p{};
  const auto& q = c.quad;
  p.quad = dq::QuadParams{real(q.mass),      v3(q.inertia),        real(q.arm_length),
                          real(q.k_F),       real(q.k_Q),          real(q.omega_max),
                          real(q.omega_min), real(q.motor_tau),    v3(q.delta_mount_B)};
  p.inertia_total = v3(c.inertia_total);
  for (int i = 0; i < 3; ++i) {
    p.attitude.axis[i].angle = pid(c.att_angle[i]);
    p.attitude.axis[i].rate = pid(c.att_rate[i]);
    p.position.axis[i] = pid(c.position.axis[i]);
  }
  p.position.mass = real(c.position.mass);
  p.position.gravity = real(c.position.gravity);
  p.position.tilt_max = real(c.position.tilt_max);
  p.position.thrust_max = real(c.position.thrust_max);
  p.l1 = dq::L1Params{real(c.l1.omega_c), real(c.l1.leak), real(c.l1.u_limit), real(c.l1.Ts)};
  p.ctf.servo = dq::ServoParams{real(c.servo.omega_n), real(c.servo.zeta), real(c.servo.rate_max),
                                real(c.servo.acc_max)};
  const auto& g = c.delta;
  p.ctf.geom = dq::DeltaGeometry{real(g.base_radius), real(g.platform_radius), real(g.upper_arm), real(g.lower_arm),
                                 real(g.theta_min),   real(g.theta_max),       real(g.passive_max)};
  const auto& a = c.arm;
  p.ctf.inertia = dq::DeltaInertia{real(a.upper_arm_mass),  real(a.upper_arm_com),      real(a.upper_arm_inertia),
                                   real(a.lower_link_mass), real(a.lower_link_inertia), real(a.platform_mass),
                                   real(a.payload_mass),    v3(a.payload_offset)};
  p.ctf.mount_B = v3(q.delta_mount_B);
  p.ctf.model = dq::DeltaModel(c.ctf_model);
  p.ctf.inertia_cancellation = c.ctf_inertia_cancellation != 0;
  p.ctf.torque_limit = real(c.ctf_torque_limit);
  p.ee_hold = dq::EeHoldParams{p.ctf.geom, v3(q.delta_mount_B), real(c.ee_max_correction)};
  p.att_rate_hz = real(c.att_rate_hz);
  p.pos_rate_hz = real(c.pos_rate_hz);
  p.servo_rate_hz = real(c.servo_rate_hz);
  p.sensor_timeout = real(c.sensor_timeout);
  p.enable_position = c.enable_position != 0;
  p.enable_ctf = c.enable_ctf != 0;
  p.enable_l1 = c.enable_l1 != 0;
  p.enable_ee_hold = c.enable_ee_hold != 0;
  const auto& f = c.arm_ff;
  p.arm_ff = dq::ArmFeedforwardParams{
      dq::ServoParams{real(f.omega_n), real(f.zeta), real(f.rate_max), real(f.acc_max)},
      real(f.preview_lead),   real(f.servo_lead),         real(f.feedback_latency), real(f.feedback_rate),
      real(f.offset_max),     real(f.payload_max),        real(f.payload_tau),      real(f.payload_forget),
      real(f.payload_sigma_m), real(f.payload_sigma_mc), real(f.payload_offset_max), real(f.static_rate),
      dq::kReferenceLoadRate};  // (load_rate: not in dq_params_t)
  p.enable_preview = c.enable_preview != 0;
  p.enable_servo_feedback = c.enable_servo_feedback != 0;
  p.enable_payload_estimate = c.enable_payload_estimate != 0;
  p.enable_force_ff = c.enable_force_ff != 0;
  p.enable_com_hold = c.enable_com_hold != 0;
  p.com_hold_tau = real(c.com_hold_tau);
  return p;
}

DQ_COLD dq::L1Design design(const dq_l1_design_t& c) {
  dq::L1Design d{};
  d.Am.setZero();
  d.Bm.setZero();
  d.Br.setZero();
  d.Bum.setZero();
  d.Phi.setZero();
  load(d.K, c.K);
  load(d.eAT, c.eAT);
  load(d.PhiBr, c.PhiBr);
  load(d.PhiBm, c.PhiBm);
  load(d.PhiBum, c.PhiBum);
  load(d.Fc, c.Fc);
  load(d.Gc, c.Gc);
  load(d.Hc, c.Hc);
  load(d.Fu, c.Fu);
  load(d.Gu, c.Gu);
  load(d.Hu, c.Hu);
  load(d.Du, c.Du);
  for (int& z : d.origin_zeros) z = 0;
  d.motor_alpha = real(c.motor_alpha);
  d.Ts = real(c.Ts);
  d.u_limit = real(c.u_limit);
  return d;
}

}  // namespace

extern "C" {

DQ_COLD const char* dq_fc_error_name(dq_error_t e) {
  switch (e) {
    case DQ_OK: return "ok";
    case DQ_ERR_NULL: return "null pointer argument";
    case DQ_ERR_QUAD_MASS: return "quad.mass: finite and > 0";
    case DQ_ERR_QUAD_INERTIA: return "quad.inertia: each finite and > 0, a physical tensor (Ixx + Iyy >= Izz, ...)";
    case DQ_ERR_QUAD_ARM_LENGTH: return "quad.arm_length: finite and > 0";
    case DQ_ERR_QUAD_K_F: return "quad.k_F: finite and > 0";
    case DQ_ERR_QUAD_K_Q: return "quad.k_Q: finite and > 0";
    case DQ_ERR_QUAD_OMEGA_MAX: return "quad.omega_max: finite and > 0";
    case DQ_ERR_QUAD_OMEGA_MIN: return "quad.omega_min: finite, 0 <= omega_min < omega_max";
    case DQ_ERR_QUAD_MOTOR_TAU: return "quad.motor_tau: finite and > 0";
    case DQ_ERR_QUAD_DELTA_MOUNT: return "quad.delta_mount_B: finite";
    case DQ_ERR_INERTIA_TOTAL: return "inertia_total: each finite and > 0";
    case DQ_ERR_ATT_ANGLE_ROLL: return "att_angle[0] (roll): kp, ki, kd >= 0; tau_d, i_limit, out_limit > 0";
    case DQ_ERR_ATT_ANGLE_PITCH: return "att_angle[1] (pitch): kp, ki, kd >= 0; tau_d, i_limit, out_limit > 0";
    case DQ_ERR_ATT_ANGLE_YAW: return "att_angle[2] (yaw): kp, ki, kd >= 0; tau_d, i_limit, out_limit > 0";
    case DQ_ERR_ATT_RATE_ROLL: return "att_rate[0] (roll): kp, ki, kd >= 0; tau_d, i_limit, out_limit > 0";
    case DQ_ERR_ATT_RATE_PITCH: return "att_rate[1] (pitch): kp, ki, kd >= 0; tau_d, i_limit, out_limit > 0";
    case DQ_ERR_ATT_RATE_YAW: return "att_rate[2] (yaw): kp, ki, kd >= 0; tau_d, i_limit, out_limit > 0";
    case DQ_ERR_POS_X: return "position.axis[0] (x): kp, ki, kd >= 0; tau_d, i_limit, out_limit > 0";
    case DQ_ERR_POS_Y: return "position.axis[1] (y): kp, ki, kd >= 0; tau_d, i_limit, out_limit > 0";
    case DQ_ERR_POS_Z: return "position.axis[2] (z): kp, ki, kd >= 0; tau_d, i_limit, out_limit > 0";
    case DQ_ERR_POS_MASS: return "position.mass: finite and > 0";
    case DQ_ERR_POS_GRAVITY: return "position.gravity: finite and > 0";
    case DQ_ERR_POS_TILT_MAX: return "position.tilt_max: in (0, pi/2)";
    case DQ_ERR_POS_THRUST_MAX: return "position.thrust_max: finite and > 0";
    case DQ_ERR_L1_OMEGA_C: return "l1.omega_c: finite and > 0";
    case DQ_ERR_L1_LEAK: return "l1.leak: finite and > 0";
    case DQ_ERR_L1_U_LIMIT: return "l1.u_limit: finite and > 0";
    case DQ_ERR_L1_TS: return "l1.Ts: finite, > 0 and equal to 1 / att_rate_hz";
    case DQ_ERR_SERVO: return "servo: omega_n, zeta, rate_max, acc_max finite and > 0";
    case DQ_ERR_DELTA_LENGTHS:
      return "delta: radii and arm lengths finite and > 0, lower_arm > |base_radius - platform_radius| - upper_arm";
    case DQ_ERR_DELTA_THETA_LIMITS: return "delta.theta_min, theta_max: finite, theta_min < theta_max";
    case DQ_ERR_DELTA_PASSIVE_MAX: return "delta.passive_max: in (0, pi/2]";
    case DQ_ERR_ARM_MASSES: return "arm: masses and upper_arm_com finite and > 0, payload_mass >= 0";
    case DQ_ERR_ARM_UPPER_INERTIA: return "arm.upper_arm_inertia: >= upper_arm_mass upper_arm_com^2";
    case DQ_ERR_ARM_LOWER_INERTIA: return "arm.lower_link_inertia: finite and >= 0";
    case DQ_ERR_ARM_PAYLOAD_OFFSET: return "arm.payload_offset: finite";
    case DQ_ERR_CTF_MODEL: return "ctf_model: 0 (full), 1 (lumped) or 2 (thesis)";
    case DQ_ERR_CTF_TORQUE_LIMIT: return "ctf_torque_limit: finite and > 0";
    case DQ_ERR_EE_MAX_CORRECTION: return "ee_max_correction: finite and >= 0";
    case DQ_ERR_RATES: return "att_rate_hz, pos_rate_hz, servo_rate_hz: finite and > 0";
    case DQ_ERR_SENSOR_TIMEOUT: return "sensor_timeout: finite and > 0";
    case DQ_ERR_L1_DESIGN_ROLL: return "l1_design[0] (roll): finite, 0 < motor_alpha < 1, Ts and u_limit equal l1's";
    case DQ_ERR_L1_DESIGN_PITCH: return "l1_design[1] (pitch): finite, 0 < motor_alpha < 1, Ts and u_limit equal l1's";
    case DQ_ERR_REJECTED: return "parameters rejected by the core";
    case DQ_ERR_NOT_INITIALISED: return "not initialised (dq_fc_init failed or was not called)";
    case DQ_ERR_FF_OMEGA_N: return "arm_ff.omega_n: finite and > 0";
    case DQ_ERR_FF_ZETA: return "arm_ff.zeta: finite and > 0";
    case DQ_ERR_FF_RATE_MAX: return "arm_ff.rate_max: finite and > 0";
    case DQ_ERR_FF_ACC_MAX: return "arm_ff.acc_max: finite and > 0";
    case DQ_ERR_FF_PREVIEW_LEAD: return "arm_ff.preview_lead: finite and >= 0";
    case DQ_ERR_FF_SERVO_LEAD: return "arm_ff.servo_lead: finite and >= 0";
    case DQ_ERR_FF_FEEDBACK_LATENCY: return "arm_ff.feedback_latency: finite and >= 0";
    case DQ_ERR_FF_FEEDBACK_RATE: return "arm_ff.feedback_rate: finite and > 0";
    case DQ_ERR_FF_OFFSET_MAX: return "arm_ff.offset_max: finite and >= 0";
    case DQ_ERR_FF_PAYLOAD_MAX: return "arm_ff.payload_max: finite and > 0";
    case DQ_ERR_FF_PAYLOAD_TAU: return "arm_ff.payload_tau: finite and > 0";
    case DQ_ERR_FF_PAYLOAD_FORGET: return "arm_ff.payload_forget: finite and > 0";
    case DQ_ERR_FF_PAYLOAD_SIGMA_M: return "arm_ff.payload_sigma_m: finite and > 0";
    case DQ_ERR_FF_PAYLOAD_SIGMA_MC: return "arm_ff.payload_sigma_mc: finite and >= 0";
    case DQ_ERR_FF_PAYLOAD_OFFSET_MAX: return "arm_ff.payload_offset_max: finite and >= 0";
    case DQ_ERR_FF_STATIC_RATE: return "arm_ff.static_rate: finite and > 0";
    case DQ_ERR_FF_HORIZON:
      return "arm_ff.preview_lead + arm_ff.feedback_latency: under 62 attitude steps (the history kept)";
    case DQ_ERR_COM_HOLD_TAU: return "com_hold_tau: finite and > 0 (enable_com_hold)";
    case DQ_ERR_PAYLOAD_ESTIMATE_LEFT_OUT:
      return "enable_payload_estimate: not in this firmware build (built with DQ_FW_PAYLOAD_ESTIMATE=OFF)";
    case DQ_ERR_COM_HOLD_LEFT_OUT: return "enable_com_hold: not in this firmware build (built with DQ_FW_COM_HOLD=OFF)";
    case DQ_ERR_COUNT: break;
  }
  return "unknown error code";
}

DQ_COLD void dq_fc_reference_params(dq_params_t* o) {
  if (!o) return;
  std::memset(o, 0, sizeof(*o));
  dq_fc_params_from_core(dq::reference_flight_controller_params(), o);
}

}  // extern "C"

DQ_COLD void dq_fc_params_from_core(const dq::FlightControllerParams& p, dq_params_t* o) {
  auto& q = o->quad;
  q.mass = float(p.quad.mass);
  put3(p.quad.inertia, q.inertia);
  q.arm_length = float(p.quad.arm_length);
  q.k_F = float(p.quad.k_F);
  q.k_Q = float(p.quad.k_Q);
  q.omega_max = float(p.quad.omega_max);
  q.omega_min = float(p.quad.omega_min);
  q.motor_tau = float(p.quad.motor_tau);
  put3(p.quad.delta_mount_B, q.delta_mount_B);
  put3(p.inertia_total, o->inertia_total);
  for (int i = 0; i < 3; ++i) {
    pid_c(p.attitude.axis[i].angle, o->att_angle[i]);
    pid_c(p.attitude.axis[i].rate, o->att_rate[i]);
    pid_c(p.position.axis[i], o->position.axis[i]);
  }
  o->position.mass = float(p.position.mass);
  o->position.gravity = float(p.position.gravity);
  o->position.tilt_max = float(p.position.tilt_max);
  o->position.thrust_max = float(p.position.thrust_max);
  o->l1.omega_c = float(p.l1.omega_c);
  o->l1.leak = float(p.l1.leak);
  o->l1.u_limit = float(p.l1.u_limit);
  o->l1.Ts = float(p.l1.Ts);
  o->servo.omega_n = float(p.ctf.servo.omega_n);
  o->servo.zeta = float(p.ctf.servo.zeta);
  o->servo.rate_max = float(p.ctf.servo.rate_max);
  o->servo.acc_max = float(p.ctf.servo.acc_max);
  const auto& g = p.ctf.geom;
  o->delta.base_radius = float(g.base_radius);
  o->delta.platform_radius = float(g.platform_radius);
  o->delta.upper_arm = float(g.upper_arm);
  o->delta.lower_arm = float(g.lower_arm);
  o->delta.theta_min = float(g.theta_min);
  o->delta.theta_max = float(g.theta_max);
  o->delta.passive_max = float(g.passive_max);
  const auto& m = p.ctf.inertia;
  o->arm.upper_arm_mass = float(m.upper_arm_mass);
  o->arm.upper_arm_com = float(m.upper_arm_com);
  o->arm.upper_arm_inertia = float(m.upper_arm_inertia);
  o->arm.lower_link_mass = float(m.lower_link_mass);
  o->arm.lower_link_inertia = float(m.lower_link_inertia);
  o->arm.platform_mass = float(m.platform_mass);
  o->arm.payload_mass = float(m.payload_mass);
  put3(m.payload_offset, o->arm.payload_offset);
  o->ctf_model = uint8_t(p.ctf.model);
  o->ctf_inertia_cancellation = p.ctf.inertia_cancellation ? 1 : 0;
  o->ctf_torque_limit = float(p.ctf.torque_limit);
  o->ee_max_correction = float(p.ee_hold.max_correction);
  o->att_rate_hz = float(p.att_rate_hz);
  o->pos_rate_hz = float(p.pos_rate_hz);
  o->servo_rate_hz = float(p.servo_rate_hz);
  o->sensor_timeout = float(p.sensor_timeout);
  o->enable_position = p.enable_position;
  o->enable_ctf = p.enable_ctf;
  o->enable_l1 = p.enable_l1;
  o->enable_ee_hold = p.enable_ee_hold;
  const auto& f = p.arm_ff;
  auto& c = o->arm_ff;
  c.omega_n = float(f.servo.omega_n);
  c.zeta = float(f.servo.zeta);
  c.rate_max = float(f.servo.rate_max);
  c.acc_max = float(f.servo.acc_max);
  c.preview_lead = float(f.preview_lead);
  c.servo_lead = float(f.servo_lead);
  c.feedback_latency = float(f.feedback_latency);
  c.feedback_rate = float(f.feedback_rate);
  c.offset_max = float(f.offset_max);
  c.payload_max = float(f.payload_max);
  c.payload_tau = float(f.payload_tau);
  c.payload_forget = float(f.payload_forget);
  c.payload_sigma_m = float(f.payload_sigma_m);
  c.payload_sigma_mc = float(f.payload_sigma_mc);
  c.payload_offset_max = float(f.payload_offset_max);
  c.static_rate = float(f.static_rate);
  o->enable_preview = p.enable_preview;
  o->enable_servo_feedback = p.enable_servo_feedback;
  o->enable_payload_estimate = p.enable_payload_estimate;
  o->enable_force_ff = p.enable_force_ff;
  o->enable_com_hold = p.enable_com_hold;
  o->com_hold_tau = float(p.com_hold_tau);
}

DQ_COLD void dq_fc_design_from_core(const dq::L1Design& d, dq_l1_design_t* o) {
  auto put = [](const auto& m, float* v) {
    for (int i = 0; i < int(m.size()); ++i) v[i] = float(m.data()[i]);
  };
  put(d.K, o->K);
  put(d.eAT, o->eAT);
  put(d.PhiBr, o->PhiBr);
  put(d.PhiBm, o->PhiBm);
  put(d.PhiBum, o->PhiBum);
  put(d.Fc, o->Fc);
  put(d.Gc, o->Gc);
  put(d.Hc, o->Hc);
  put(d.Fu, o->Fu);
  put(d.Gu, o->Gu);
  put(d.Hu, o->Hu);
  put(d.Du, o->Du);
  o->motor_alpha = float(d.motor_alpha);
  o->Ts = float(d.Ts);
  o->u_limit = float(d.u_limit);
}

extern "C" {

DQ_COLD dq_error_t dq_fc_init(const dq_params_t* p) {
  g_stepped = false;
  g_out = new (g_out_mem) dq::FlightControllerOutput();
  g_fc = new (g_fc_mem) dq::FlightController();  // uninitialised until init succeeds
  if (!p) return DQ_ERR_NULL;
  const dq_error_t e = check(*p);
  if (e != DQ_OK) return e;
  const dq::L1Design d[2] = {design(p->l1_design[0]), design(p->l1_design[1])};
  if (g_fc->init(to_core(*p), d) != dq::Status::ok) return DQ_ERR_REJECTED;
  return DQ_OK;
}

dq_error_t dq_fc_step(float dt, const dq_sensors_t* s, const dq_setpoints_t* sp, dq_commands_t* out) {
  return dq_fc_step_arm(dt, s, sp, nullptr, out);
}

dq_error_t dq_fc_step_arm(float dt, const dq_sensors_t* s, const dq_setpoints_t* sp, const dq_arm_inputs_t* arm,
                          dq_commands_t* out) {
  if (!out) return DQ_ERR_NULL;
  if (!g_fc) {  // never initialised: idle (rotors off, joints at zero)
    std::memset(out, 0, sizeof(*out));
    return DQ_ERR_NOT_INITIALISED;
  }
  dq::Sensors sn;
  dq::Setpoints st;
  if (s) {
    sn.pos_W = v3(s->pos_W);
    sn.vel_W = v3(s->vel_W);
    sn.att = v3(s->att);
    sn.rate_B = v3(s->rate_B);
    sn.accel_B = v3(s->accel_B);
  } else {
    // no sensors: every value non-finite, so the controller holds, then fails safe
    const real nan = std::numeric_limits<real>::quiet_NaN();
    sn.pos_W.setConstant(nan);
    sn.vel_W.setConstant(nan);
    sn.att.setConstant(nan);
    sn.rate_B.setConstant(nan);
    sn.accel_B.setConstant(nan);
  }
  if (sp) {
    st.pos_W = v3(sp->pos_W);
    st.vel_W = v3(sp->vel_W);
    st.acc_W = v3(sp->acc_W);
    st.yaw = real(sp->yaw);
    st.att = v3(sp->att);
    st.thrust = real(sp->thrust);
    st.ee_target_W = v3(sp->ee_target_W);
    st.theta = v3(sp->theta);
  } else {
    const real nan = std::numeric_limits<real>::quiet_NaN();
    st.pos_W.setConstant(nan);
    st.vel_W.setConstant(nan);
    st.acc_W.setConstant(nan);
    st.yaw = nan;
    st.att.setConstant(nan);
    st.thrust = nan;
    st.ee_target_W.setConstant(nan);
    st.theta.setConstant(nan);
  }
  if (arm) {  // (without: theta_meas and theta_ahead NaN, the feedforward zero, Sensors' and Setpoints' defaults)
    sn.theta_meas = v3(arm->theta_meas);
    sn.tau_load = v3(arm->tau_load);
    st.theta_ahead = v3(arm->theta_ahead);
    st.torque_ff_B = v3(arm->torque_ff_B);
    st.force_ff_B = v3(arm->force_ff_B);
  }
  g_fc->step(real(dt), sn, st, *g_out);
  const dq::FlightControllerOutput& o = *g_out;
  for (int i = 0; i < 4; ++i) {
    out->omega[i] = float(o.omega[i]);
    out->omega_norm[i] = float(o.omega_norm[i]);
  }
  put3(o.theta_cmd, out->theta_cmd);
  out->servo_tick = o.telemetry.servo_tick ? 1 : 0;
  g_stepped = true;
  return g_fc->initialised() ? DQ_OK : DQ_ERR_NOT_INITIALISED;
}

void dq_fc_telemetry(dq_telemetry_t* t) {
  if (!t) return;
  std::memset(t, 0, sizeof(*t));
  if (!g_stepped || !g_out) return;
  const dq::Telemetry& tm = g_out->telemetry;
  t->flags = tm.flags;
  t->pos_tick = tm.pos_tick ? 1 : 0;
  t->servo_tick = tm.servo_tick ? 1 : 0;
  put3(tm.torque_baseline_B, t->torque_baseline_B);
  put3(tm.torque_ff_B, t->torque_ff_B);
  put3(tm.torque_l1_B, t->torque_l1_B);
  put3(tm.torque_cmd_B, t->torque_cmd_B);
  t->thrust_cmd = float(tm.thrust_cmd);
  put3(tm.att_cmd, t->att_cmd);
  t->l1_sigma[0] = float(tm.l1[0].sigma_m);
  t->l1_sigma[1] = float(tm.l1[1].sigma_m);
  put3(tm.ctf.torque_arm_B, t->ctf_arm_B);
  put3(tm.force_ff_B, t->force_ff_B);
  t->payload_mass = float(tm.payload.mass);
  put3(tm.payload.offset_D, t->payload_offset_D);
  put3(tm.theta_offset, t->theta_offset);
}

}  // extern "C"
