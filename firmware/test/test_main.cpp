// The emulated test image: replays the host build's vectors (firmware/test/vectors.h,
// loaded by QEMU at DQ_VECTORS_ADDR) through the float core, the C interface and the
// servo-bus driver; prints one line per section and the cost figures through
// semihosting; exit code 0 when every value agrees within the section's tolerance.
// Exit codes: 0 pass, 1 a mismatch, 2 no or bad vectors, 3 a fault (startup.c).
#include <cmath>
#include <cstring>

#include "dq/ctf.hpp"
#include "dq/delta_dynamics.hpp"
#include "dq/delta_kinematics.hpp"
#include "dq_flight.h"
#include "dq_servo_bus.h"
#include "semihosting.h"
#include "startup.h"
#include "vectors.h"

namespace {

const uint8_t* const kBlob = reinterpret_cast<const uint8_t*>(DQ_VECTORS_ADDR);
const dq_vec_header_t* hdr() { return reinterpret_cast<const dq_vec_header_t*>(kBlob); }

const dq_vec_section_t* section(uint32_t kind) {
  for (uint32_t i = 0; i < hdr()->n_sections && i < DQ_VECTORS_MAX_SECTIONS; ++i)
    if (hdr()->sec[i].kind == kind) return &hdr()->sec[i];
  return nullptr;
}

template <class T>
const T* records(const dq_vec_section_t* s) {
  return reinterpret_cast<const T*>(kBlob + s->offset);
}

struct Check {
  const char* name;
  float rtol, atol;
  uint32_t n = 0, fails = 0;
  float worst = 0;  // largest |got - want| / (atol + rtol |want|)
  int first_fail = -1;
  void value(float got, float want, int rec) {
    const float lim = atol + rtol * std::fabs(want);
    const float r = std::fabs(got - want) / lim;
    const bool ok = (std::isnan(want) && std::isnan(got)) || r <= 1.0f;
    if (!(r <= worst) && !std::isnan(r)) worst = r;
    if (!ok) {
      if (fails < 3) {
        sh_puts("  mismatch ");
        sh_puts(name);
        sh_puts(" record ");
        sh_put_i32(rec);
        sh_puts(": got ");
        sh_put_f32(got);
        sh_puts(" want ");
        sh_put_f32(want);
        sh_puts("\n");
      }
      ++fails;
      if (first_fail < 0) first_fail = rec;
    }
  }
  void exact(uint32_t got, uint32_t want, int rec) {
    if (got != want) {
      if (fails < 3) {
        sh_puts("  mismatch ");
        sh_puts(name);
        sh_puts(" record ");
        sh_put_i32(rec);
        sh_puts(": got ");
        sh_put_hex(got);
        sh_puts(" want ");
        sh_put_hex(want);
        sh_puts("\n");
      }
      ++fails;
      if (first_fail < 0) first_fail = rec;
    }
  }
  uint32_t report() const {
    sh_puts("SECTION ");
    sh_puts(name);
    sh_puts(" records=");
    sh_put_u32(n);
    sh_puts(" fails=");
    sh_put_u32(fails);
    sh_puts(" worst_over_tol=");
    sh_put_f32(worst);
    sh_puts("\n");
    return fails;
  }
};

Check make_check(const char* name, const dq_vec_section_t* s) {
  Check c;
  c.name = name;
  c.rtol = s->rtol;
  c.atol = s->atol;
  c.n = s->count;
  return c;
}

dq::DeltaGeometry geometry(const dq_params_t& p) {
  return dq::DeltaGeometry{p.delta.base_radius, p.delta.platform_radius, p.delta.upper_arm, p.delta.lower_arm,
                           p.delta.theta_min,   p.delta.theta_max,       p.delta.passive_max};
}
dq::DeltaInertia inertia(const dq_params_t& p) {
  const auto& a = p.arm;
  return dq::DeltaInertia{a.upper_arm_mass,     a.upper_arm_com, a.upper_arm_inertia,
                          a.lower_link_mass,    a.lower_link_inertia, a.platform_mass,
                          a.payload_mass,       dq::Vec3(a.payload_offset[0], a.payload_offset[1], a.payload_offset[2])};
}
dq::Vec3 v3(const float* f) { return dq::Vec3(f[0], f[1], f[2]); }

// SysTick as a counter: QEMU's -icount advances it with the instructions run.
volatile uint32_t* const kSysTick = reinterpret_cast<volatile uint32_t*>(0xE000E010u);
void systick_start() {
  kSysTick[1] = 0x00FFFFFFu;  // LOAD
  kSysTick[2] = 0;            // VAL
  kSysTick[0] = 0x5u;         // CLKSOURCE = processor, ENABLE, no interrupt
}
inline uint32_t systick() { return kSysTick[2]; }
inline uint32_t elapsed(uint32_t from, uint32_t to) { return (from - to) & 0x00FFFFFFu; }

// A loop of known length for the tick-to-instruction ratio: 2 instructions a turn.
__attribute__((noinline)) void spin(uint32_t n) {
  __asm__ volatile(
      "1: subs %0, %0, #1\n"
      "   bne 1b\n"
      : "+r"(n)
      :
      : "cc");
}

// Markers for an instruction trace (firmware/report): a call to each brackets one step.
extern "C" __attribute__((noinline, used)) void dq_mark_step_begin(uint32_t i) { __asm__ volatile("" ::"r"(i)); }
extern "C" __attribute__((noinline, used)) void dq_mark_step_end(uint32_t i) { __asm__ volatile("" ::"r"(i)); }

uint32_t test_params(const dq_params_t& base) {
  // The C interface names what is wrong.
  static dq_params_t p;
  struct Case {
    const char* what;
    dq_error_t want;
  };
  uint32_t fails = 0;
  auto expect = [&](const char* what, dq_error_t want) {
    const dq_error_t got = dq_fc_init(&p);
    if (got != want) {
      sh_puts("  init check ");
      sh_puts(what);
      sh_puts(": got ");
      sh_puts(dq_fc_error_name(got));
      sh_puts("\n");
      ++fails;
    }
    p = base;
  };
  p = base;
  expect("reference", DQ_OK);
  p.quad.mass = -1.0f;
  expect("mass < 0", DQ_ERR_QUAD_MASS);
  p.position.tilt_max = 2.0f;
  expect("tilt_max > pi/2", DQ_ERR_POS_TILT_MAX);
  p.l1_design[1].K[7] = NAN;
  expect("NaN in the pitch design", DQ_ERR_L1_DESIGN_PITCH);
  p.l1.Ts = 0.001f;
  expect("Ts != 1/att_rate", DQ_ERR_L1_TS);
  p.att_rate[2].tau_d = 0.0f;
  expect("yaw rate tau_d = 0", DQ_ERR_ATT_RATE_YAW);
  // the arm feedforward's parameters: checked once a switch is on
  p.arm_ff.feedback_rate = 0.0f;
  expect("feedback_rate = 0, switches off", DQ_OK);
  p.enable_servo_feedback = 1;
  p.arm_ff.feedback_rate = 0.0f;
  expect("feedback_rate = 0 with servo feedback", DQ_ERR_FF_FEEDBACK_RATE);
  p.enable_preview = 1;
  p.arm_ff.preview_lead = 1.0f;
  expect("preview_lead past the history", DQ_ERR_FF_HORIZON);
  p.enable_payload_estimate = 1;
  p.arm_ff.payload_sigma_m = NAN;
  expect("payload_sigma_m NaN", DQ_ERR_FF_PAYLOAD_SIGMA_M);
  p.enable_preview = p.enable_servo_feedback = p.enable_payload_estimate = p.enable_force_ff = 1;
  expect("every switch on", DQ_OK);
  p.enable_com_hold = 1;
  p.com_hold_tau = 0.0f;
  expect("com_hold_tau = 0 with the hold on", DQ_ERR_COM_HOLD_TAU);
  if (dq_fc_init(&base) != DQ_OK) ++fails;
  dq_commands_t c;
  if (dq_fc_step(0.002f, nullptr, nullptr, &c) != DQ_OK) ++fails;  // no sensors: held, outputs finite
  for (float w : c.omega)
    if (!std::isfinite(w)) ++fails;
  sh_puts("SECTION params checks=12 fails=");
  sh_put_u32(fails);
  sh_puts("\n");
  return fails;
}

#if defined(DQ_DELTA_ONLY)
// The firmware build (DQ_DELTA_ONLY) has the built-in Delta model only: the CTF refuses an
// external arm model (status invalid_input, no feedforward) rather than ignoring it.
dq::Status unit_torque(const void*, const dq::Vec3&, const dq::Vec3&, const dq::Vec3&, const dq::Vec3&,
                       dq::Vec3& torque_B) {
  torque_B = dq::Vec3::Ones();
  return dq::Status::ok;
}

uint32_t test_delta_only(const dq_params_t& p) {
  dq::CtfParams cp{};
  cp.servo = dq::ServoParams{p.servo.omega_n, p.servo.zeta, p.servo.rate_max, p.servo.acc_max};
  cp.geom = geometry(p);
  cp.inertia = inertia(p);
  cp.mount_B = v3(p.quad.delta_mount_B);
  cp.model = dq::DeltaModel::full;
  cp.inertia_cancellation = true;
  cp.torque_limit = p.ctf_torque_limit;
  const dq::CtfInput in{dq::Vec3(0.2f, 0.5f, 0.8f), dq::Vec3(0.0f, 0.0f, -9.81f), dq::Vec3::Zero()};
  uint32_t fails = 0;
  dq::CtfState s;
  dq::CtfOutput o;
  // the built-in model: a reaction (an asymmetric pose: the arm's weight has a moment)
  dq::ctf_update_into(cp, s, dq::ArmReactionModel{}, in, 0.002f, o);
  auto expect = [&](const char* what, bool ok) {
    if (!ok) {
      sh_puts("  delta_only check ");
      sh_puts(what);
      sh_puts(": status ");
      sh_put_u32(uint32_t(o.status));
      sh_puts("\n");
      ++fails;
    }
  };
  expect("built-in model", o.status == dq::Status::ok && !o.external_model && o.torque_arm_B.norm() > 0);
  dq::CtfState s_ext;
  dq::ctf_update_into(cp, s_ext, dq::ArmReactionModel{&unit_torque, nullptr}, in, 0.002f, o);
  expect("external model refused", o.status == dq::Status::invalid_input && !o.external_model &&
                                       o.torque_arm_B.norm() == 0 && o.torque_ff_B.norm() == 0);
  sh_puts("SECTION delta_only checks=2 fails=");
  sh_put_u32(fails);
  sh_puts("\n");
  return fails;
}
#endif

constexpr uint32_t kInitFailed = 0xFFFFFFFFu;

// Replays a recorded flight through the C interface (with the arm inputs when Arm), compares
// every output, prints the section line and the step costs (SysTick), the markers around each
// step for an instruction trace. Returns the mismatches (kInitFailed: dq_fc_init refused).
template <class Rec, bool Arm>
uint32_t replay_flight(const char* name, const dq_vec_section_t* s, const dq_params_t& params, const Rec* r) {
  Check c = make_check(name, s);
  if (dq_fc_init(&params) != DQ_OK) {
    sh_puts(name);
    sh_puts(": dq_fc_init failed\n");
    return kInitFailed;
  }
  constexpr int n_out = int(sizeof(r->want) / sizeof(float));
  const uint32_t stack_before = dq_stack_repaint();
  uint32_t tmin = 0xFFFFFFFFu, tmax = 0, tsum = 0, imax = 0, full_max = 0, full_n = 0, full_sum = 0;
  for (uint32_t i = 0; i < s->count; ++i, ++r) {
    dq_sensors_t sn;
    dq_setpoints_t st;
    std::memcpy(&sn, r->sensors, sizeof sn);
    std::memcpy(&st, r->setpoints, sizeof st);
    dq_commands_t o;
    uint32_t a, b;
    if constexpr (Arm) {
      dq_arm_inputs_t arm;
      std::memcpy(&arm, r->arm, sizeof arm);
      dq_mark_step_begin(i);
      a = systick();
      dq_fc_step_arm(r->dt, &sn, &st, &arm, &o);
      b = systick();
      dq_mark_step_end(i);
    } else {
      dq_mark_step_begin(i);
      a = systick();
      dq_fc_step(r->dt, &sn, &st, &o);
      b = systick();
      dq_mark_step_end(i);
    }
    const uint32_t t = elapsed(a, b);
    dq_telemetry_t tm;
    dq_fc_telemetry(&tm);
    if (t < tmin) tmin = t;
    if (t > tmax) tmax = t, imax = i;
    tsum += t;
    if (tm.pos_tick && tm.servo_tick) {  // the full step: position loop and hold IK too
      ++full_n;
      full_sum += t;
      if (t > full_max) full_max = t;
    }
    float got[DQ_FLIGHT_ARM_OUT_FLOATS];
    std::memcpy(got, o.omega, 16);
    std::memcpy(got + 4, o.omega_norm, 16);
    std::memcpy(got + 8, o.theta_cmd, 12);
    std::memcpy(got + 11, tm.torque_cmd_B, 12);
    got[14] = tm.thrust_cmd;
    std::memcpy(got + 15, tm.att_cmd, 12);
    std::memcpy(got + 18, tm.torque_ff_B, 12);
    std::memcpy(got + 21, tm.torque_l1_B, 12);
    std::memcpy(got + 24, tm.force_ff_B, 12);
    got[27] = tm.payload_mass;
    std::memcpy(got + 28, tm.theta_offset, 12);
    for (int k = 0; k < n_out; ++k) {
      if (k == DQ_FLIGHT_OUT_FLOATS) c.rtol = s->rtol2, c.atol = s->atol2;  // the arm flight's own outputs
      c.value(got[k], r->want[k], int(i));
    }
    c.rtol = s->rtol;
    c.atol = s->atol;
    c.exact(tm.flags, r->want_flags, int(i));
  }
  const uint32_t fails = c.report();
  sh_puts(Arm ? "STEP_ARM" : "STEP");
  sh_puts(" ticks_min=");
  sh_put_u32(tmin);
  sh_puts(" ticks_max=");
  sh_put_u32(tmax);
  sh_puts(" at=");
  sh_put_u32(imax);
  sh_puts(" ticks_sum=");
  sh_put_u32(tsum);
  sh_puts(" steps=");
  sh_put_u32(s->count);
  sh_puts(" full_steps=");
  sh_put_u32(full_n);
  sh_puts(" full_ticks_max=");
  sh_put_u32(full_max);
  sh_puts(" full_ticks_sum=");
  sh_put_u32(full_sum);
  sh_puts("\n");
  sh_puts(Arm ? "FLIGHT_ARM_STACK" : "FLIGHT_STACK");
  sh_puts(" step_bytes=");
  sh_put_u32(dq_stack_high_water() - stack_before);
  sh_puts("\n");
  return fails;
}

}  // namespace

int main() {
  const dq_vec_header_t* h = hdr();
  if (h->magic != DQ_VECTORS_MAGIC || h->params_bytes != sizeof(dq_params_t)) {
    sh_puts("BAD VECTORS: magic ");
    sh_put_hex(h->magic);
    sh_puts(" params_bytes ");
    sh_put_u32(h->params_bytes);
    sh_puts(" (image ");
    sh_put_u32(sizeof(dq_params_t));
    sh_puts(")\n");
    return 2;
  }
  const dq_vec_section_t* sp = section(DQ_SEC_PARAMS);
  if (!sp) return 2;
  static dq_params_t params;
  std::memcpy(&params, kBlob + sp->offset, sizeof params);
  uint32_t fails = test_params(params);
#if defined(DQ_DELTA_ONLY)
  fails += test_delta_only(params);
#endif
  const dq::DeltaGeometry g = geometry(params);
  const dq::DeltaInertia m = inertia(params);

  if (const dq_vec_section_t* s = section(DQ_SEC_IK)) {
    Check c = make_check("ik", s);
    const float* r = records<float>(s);
    for (uint32_t i = 0; i < s->count; ++i, r += s->record_words) {
      dq::Vec3 th;
      const dq::Status st = dq::delta_ik(g, v3(r), th, true);
      for (int k = 0; k < 3; ++k) c.value(th[k], r[3 + k], int(i));
      c.exact(uint32_t(st), reinterpret_cast<const uint32_t*>(r)[6], int(i));
    }
    fails += c.report();
  }
  if (const dq_vec_section_t* s = section(DQ_SEC_FK)) {
    Check c = make_check("fk", s);
    const float* r = records<float>(s);
    for (uint32_t i = 0; i < s->count; ++i, r += s->record_words) {
      dq::Vec3 p;
      const dq::Status st = dq::delta_fk(g, v3(r), p, true);
      for (int k = 0; k < 3; ++k) c.value(p[k], r[3 + k], int(i));
      c.exact(uint32_t(st), reinterpret_cast<const uint32_t*>(r)[6], int(i));
    }
    fails += c.report();
  }
  if (const dq_vec_section_t* s = section(DQ_SEC_JAC)) {
    Check c = make_check("jacobian", s);
    const float* r = records<float>(s);
    for (uint32_t i = 0; i < s->count; ++i, r += s->record_words) {
      dq::Vec3 p;
      dq::Mat3 J;
      dq::Status st = dq::delta_fk(g, v3(r), p, false);
      if (st == dq::Status::ok) st = dq::delta_jacobian(g, v3(r), p, J);
      for (int k = 0; k < 9; ++k) c.value(J.data()[k], r[3 + k], int(i));
      c.exact(uint32_t(st), reinterpret_cast<const uint32_t*>(r)[12], int(i));
    }
    fails += c.report();
  }
  if (const dq_vec_section_t* s = section(DQ_SEC_REACT)) {
    Check c = make_check("reaction", s);
    const float* r = records<float>(s);
    for (uint32_t i = 0; i < s->count; ++i, r += s->record_words) {
      dq::DeltaDynamics d;
      const dq::Status st =
          dq::delta_dynamics(g, m, v3(r), v3(r + 3), v3(r + 6), v3(r + 9), dq::DeltaModel::full, d, false);
      for (int k = 0; k < 3; ++k) {
        c.value(d.torque_D[k], r[12 + k], int(i));
        c.value(d.force_D[k], r[15 + k], int(i));
      }
      c.exact(uint32_t(st), reinterpret_cast<const uint32_t*>(r)[18], int(i));
    }
    fails += c.report();
  }
  if (const dq_vec_section_t* s = section(DQ_SEC_SERVO)) {
    Check c = make_check("servo_bus", s);
    if (s->record_words * 4 != sizeof(dq_vec_servo_t)) return 2;
    const dq_vec_servo_t* r = records<dq_vec_servo_t>(s);
    for (uint32_t i = 0; i < s->count; ++i, ++r) {
      uint8_t out[DQ_SB_MAX_PACKET];
      size_t n = 0;
      dq_sb_status_t st = DQ_SB_OK;
      if (r->type == DQ_SERVO_GOAL) {
        dq_sb_servo_t sv[3];
        for (int k = 0; k < 3; ++k) sv[k] = dq_sb_servo_t{uint8_t(r->in_u[k]), r->in_f[6 + k], int8_t(r->in_dir[k])};
        st = dq_sb_goal_packet(sv, r->in_f, r->in_f + 3, out, sizeof out, &n, nullptr);
      } else if (r->type == DQ_SERVO_READ) {
        st = dq_sb_read(uint8_t(r->in_u[0]), uint8_t(r->in_u[1]), uint8_t(r->in_u[2]), out, sizeof out, &n);
      } else if (r->type == DQ_SERVO_SYNC) {
        uint8_t ids[5];
        for (uint32_t k = 0; k < r->in_u[2] && k < 5; ++k) ids[k] = uint8_t(r->in_u[3 + k]);
        st = dq_sb_sync_write(uint8_t(r->in_u[0]), uint8_t(r->in_u[1]), ids, r->in_values, r->in_u[2], out,
                              sizeof out, &n);
      } else if (r->type == DQ_SERVO_PARSE) {
        uint8_t id = 0, err = 0;
        const uint8_t* prm = nullptr;
        st = dq_sb_parse_status(r->in_bytes, r->n_in, &id, &err, &prm, &n);
        if (st == DQ_SB_OK) {
          c.exact(id, r->want_id, int(i));
          c.exact(err, r->want_error, int(i));
          std::memcpy(out, prm, n);
        }
      } else {
        return 2;
      }
      c.exact(uint32_t(st), r->want_status, int(i));
      if (st == DQ_SB_OK) {
        c.exact(uint32_t(n), r->want_n, int(i));
        for (uint32_t k = 0; k < n && k < r->want_n; ++k) c.exact(out[k], r->want_bytes[k], int(i));
      }
    }
    fails += c.report();
  }

  // Instruction counting: SysTick ticks per instruction from a loop of known length.
  systick_start();
  uint32_t t0 = systick();
  spin(100000);
  uint32_t t1 = systick();
  sh_puts("CAL insns=200000 ticks=");
  sh_put_u32(elapsed(t0, t1));
  sh_puts("\n");

  if (const dq_vec_section_t* s = section(DQ_SEC_FLIGHT)) {
    if (s->record_words * 4 != sizeof(dq_vec_flight_t)) return 2;
    const uint32_t f = replay_flight<dq_vec_flight_t, false>("flight", s, params, records<dq_vec_flight_t>(s));
    if (f == kInitFailed) return 1;
    fails += f;
  }
  if (const dq_vec_section_t* s = section(DQ_SEC_FLIGHT_ARM)) {
    if (s->record_words * 4 != sizeof(dq_vec_flight_arm_t)) return 2;
    static dq_params_t arm_params;
    std::memcpy(&arm_params, kBlob + s->offset, sizeof arm_params);
    const auto* r = reinterpret_cast<const dq_vec_flight_arm_t*>(kBlob + s->offset + sizeof(dq_params_t));
    const uint32_t f = replay_flight<dq_vec_flight_arm_t, true>("flight_arm", s, arm_params, r);
    if (f == kInitFailed) return 1;
    fails += f;
  }
  sh_puts("STACK used=");
  sh_put_u32(dq_stack_high_water());
  sh_puts(" of=");
  sh_put_u32(dq_stack_size());
  sh_puts("\n");
  sh_puts(fails ? "FAIL\n" : "PASS\n");
  return fails ? 1 : 0;
}
