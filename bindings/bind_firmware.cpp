// Bindings of the firmware's host-portable parts: the servo bus driver
// (firmware/include/dq_servo_bus.h, submodule servo_bus) and the C interface of
// the flight controller (firmware/include/dq_flight.h, submodule firmware),
// here over the host's double-precision core: the reference the emulated
// microcontroller is compared with, and the writer of its parameters.
#include <nanobind/stl/string.h>
#include <nanobind/stl/pair.h>
#include <nanobind/stl/tuple.h>
#include <nanobind/stl/vector.h>

#include <cstring>
#include <stdexcept>
#include <string>

#include "bindings.hpp"
#include "dq/flight_controller.hpp"
#include "dq_flight.h"
#include "dq_flight_core.hpp"
#include "dq_link.h"
#include "dq_servo_bus.h"

namespace dqb {
namespace {

using F32In = nb::ndarray<const float, nb::c_contig, nb::device::cpu>;
using F32Out = nb::ndarray<nb::numpy, float>;
using U32Out = nb::ndarray<nb::numpy, uint32_t>;

nb::bytes to_bytes(const uint8_t* p, std::size_t n) { return nb::bytes(reinterpret_cast<const char*>(p), n); }

void sb_check(dq_sb_status_t st, const char* what) {
  if (st != DQ_SB_OK) throw nb::value_error((std::string(what) + ": " + dq_sb_status_name(st)).c_str());
}

// Three servos given as (id, zero_tick, direction) into the driver's calibration.
void servos_from(const std::vector<std::tuple<int, float, int>>& servos, dq_sb_servo_t s[3]) {
  for (int i = 0; i < 3; ++i) {
    const auto& [id, zero, dir] = servos[i];
    if (id < 0 || id > 253 || (dir != 1 && dir != -1))
      throw nb::value_error("servo id must be 0..253 and direction +1 or -1");
    s[i] = dq_sb_servo_t{uint8_t(id), zero, int8_t(dir)};
  }
}

dq_params_t params_from_bytes(const nb::bytes& b) {
  if (b.size() != sizeof(dq_params_t))
    throw nb::value_error(("parameter blob is " + std::to_string(b.size()) + " bytes, dq_params_t is " +
                           std::to_string(sizeof(dq_params_t)))
                              .c_str());
  dq_params_t p;
  std::memcpy(&p, b.c_str(), sizeof p);
  return p;
}

// The C interface over the float core (bindings/CMakeLists.txt: dq_flight_f32).
extern "C" {
dq_error_t dq_f32_fc_init(const dq_params_t* p);
dq_error_t dq_f32_fc_step(float dt, const dq_sensors_t* s, const dq_setpoints_t* sp, dq_commands_t* out);
void dq_f32_fc_telemetry(dq_telemetry_t* t);
dq_error_t dq_f32_fc_step_arm(float dt, const dq_sensors_t* s, const dq_setpoints_t* sp, const dq_arm_inputs_t* arm,
                              dq_commands_t* out);
}

struct CInterface {
  dq_error_t (*init)(const dq_params_t*);
  dq_error_t (*step)(float, const dq_sensors_t*, const dq_setpoints_t*, const dq_arm_inputs_t*, dq_commands_t*);
  void (*telemetry)(dq_telemetry_t*);
};

// Outputs per step: omega 4, omega_norm 4, theta_cmd 3, torque_cmd 3, thrust 1, att_cmd 3, torque_ff 3,
// torque_l1 3; with the arm inputs also force_ff 3, payload mass 1, theta_offset 3.
constexpr std::size_t kOut = 24, kOutArm = 31;
constexpr std::size_t kArmFloats = sizeof(dq_arm_inputs_t) / sizeof(float);

std::pair<F32Out, U32Out> replay_with(const CInterface& fc, const nb::bytes& b, const F32In& dt,
                                      const F32In& sensors, const F32In& setpoints, const F32In* arm) {
  const dq_params_t p = params_from_bytes(b);
  const dq_error_t e = fc.init(&p);
  if (e != DQ_OK) throw nb::value_error(dq_fc_error_name(e));
  const std::size_t n = dt.shape(0);
  const std::size_t ns = sizeof(dq_sensors_t) / sizeof(float), nsp = sizeof(dq_setpoints_t) / sizeof(float);
  if (sensors.ndim() != 2 || sensors.shape(0) != n || sensors.shape(1) != ns || setpoints.ndim() != 2 ||
      setpoints.shape(0) != n || setpoints.shape(1) != nsp)
    throw nb::value_error("replay: dt (N,), sensors (N, 15), setpoints (N, 20) float32");
  if (arm && (arm->ndim() != 2 || arm->shape(0) != n || arm->shape(1) != kArmFloats))
    throw nb::value_error("replay_arm: arm (N, 15) float32 (theta_meas, theta_ahead, torque_ff_B, force_ff_B, tau_load)");
  const std::size_t w = arm ? kOutArm : kOut;
  float* out = new float[n * w];
  uint32_t* flags = new uint32_t[n];
  for (std::size_t i = 0; i < n; ++i) {
    dq_sensors_t s;
    dq_setpoints_t sp;
    dq_arm_inputs_t a;
    std::memcpy(&s, sensors.data() + i * ns, sizeof s);
    std::memcpy(&sp, setpoints.data() + i * nsp, sizeof sp);
    if (arm) std::memcpy(&a, arm->data() + i * kArmFloats, sizeof a);
    dq_commands_t c;
    fc.step(dt.data()[i], &s, &sp, arm ? &a : nullptr, &c);
    dq_telemetry_t t;
    fc.telemetry(&t);
    float* o = out + i * w;
    std::memcpy(o, c.omega, 16);
    std::memcpy(o + 4, c.omega_norm, 16);
    std::memcpy(o + 8, c.theta_cmd, 12);
    std::memcpy(o + 11, t.torque_cmd_B, 12);
    o[14] = t.thrust_cmd;
    std::memcpy(o + 15, t.att_cmd, 12);
    std::memcpy(o + 18, t.torque_ff_B, 12);
    std::memcpy(o + 21, t.torque_l1_B, 12);
    if (arm) {
      std::memcpy(o + 24, t.force_ff_B, 12);
      o[27] = t.payload_mass;
      std::memcpy(o + 28, t.theta_offset, 12);
    }
    flags[i] = t.flags;
  }
  nb::capsule co(out, [](void* q) noexcept { delete[] static_cast<float*>(q); });
  nb::capsule cf(flags, [](void* q) noexcept { delete[] static_cast<uint32_t*>(q); });
  return std::make_pair(F32Out(out, {n, w}, co), U32Out(flags, {n}, cf));
}

const CInterface& c_interface(bool float_core) {
  static const CInterface dbl{dq_fc_init, dq_fc_step_arm, dq_fc_telemetry};
  static const CInterface flt{dq_f32_fc_init, dq_f32_fc_step_arm, dq_f32_fc_telemetry};
  return float_core ? flt : dbl;
}

}  // namespace

void bind_firmware(nb::module_& m) {
  // ---------------------------------------------------------------- servo bus
  nb::module_ sb = m.def_submodule("servo_bus", "Dynamixel Protocol 1.0 driver of firmware/ (dq_servo_bus.h)");
  sb.def(
      "sync_write",
      [](int address, int length, const std::vector<std::pair<int, long long>>& items) {
        if (address < 0 || address > 255) throw nb::value_error("address must be in 0..255");
        if (length < 1 || length > 4) throw nb::value_error("length must be 1..4 bytes");
        if (items.empty()) throw nb::value_error("sync_write needs at least one servo");
        std::vector<uint8_t> ids;
        std::vector<uint32_t> values;
        for (const auto& [id, v] : items) {
          if (id < 0 || id > 253) throw nb::value_error(("servo id " + std::to_string(id) + " not in 0..253").c_str());
          const long long top = length == 4 ? 0xFFFFFFFFLL : ((1LL << (8 * length)) - 1);
          if (v < 0 || v > top)
            throw nb::value_error(("value " + std::to_string(v) + " of servo " + std::to_string(id) +
                                   " does not fit " + std::to_string(length) + " unsigned bytes")
                                      .c_str());
          ids.push_back(uint8_t(id));
          values.push_back(uint32_t(v));
        }
        uint8_t out[DQ_SB_MAX_PACKET];
        size_t n = 0;
        sb_check(dq_sb_sync_write(uint8_t(address), uint8_t(length), ids.data(), values.data(), ids.size(), out,
                                  sizeof out, &n),
                 "sync_write");
        return to_bytes(out, n);
      },
      "address"_a, "length"_a, "items"_a, "SYNC WRITE packet; items: (id, value) pairs in order.");
  sb.def(
      "read",
      [](int id, int address, int length) {
        if (id < 0 || id > 253) throw nb::value_error(("servo id " + std::to_string(id) + " not in 0..253").c_str());
        if (address < 0 || address > 255) throw nb::value_error("address must be in 0..255");
        if (length < 1 || length > 255) throw nb::value_error("length must be 1..255 bytes");
        uint8_t out[8];
        size_t n = 0;
        sb_check(dq_sb_read(uint8_t(id), uint8_t(address), uint8_t(length), out, sizeof out, &n), "read");
        return to_bytes(out, n);
      },
      "id"_a, "address"_a, "length"_a);
  sb.def(
      "parse_status_raw",
      [](const nb::bytes& pkt) {
        uint8_t id = 0, err = 0;
        const uint8_t* prm = nullptr;
        size_t n = 0;
        const auto* p = reinterpret_cast<const uint8_t*>(pkt.c_str());
        const dq_sb_status_t st = dq_sb_parse_status(p, pkt.size(), &id, &err, &prm, &n);
        return std::make_tuple(int(st), std::string(dq_sb_status_name(st)), int(id), int(err),
                               st == DQ_SB_OK ? to_bytes(prm, n) : nb::bytes("", 0));
      },
      "packet"_a, "(status code, status name, id, error byte, params) of dq_sb_parse_status.");
  sb.def(
      "goal_packet",
      [](const std::vector<std::tuple<int, float, int>>& servos, const std::vector<float>& theta,
         const std::vector<float>& rate) {
        if (servos.size() != 3 || theta.size() != 3 || rate.size() != 3)
          throw nb::value_error("goal_packet takes 3 servos (id, zero_tick, direction), 3 angles, 3 rate limits");
        dq_sb_servo_t s[3];
        servos_from(servos, s);
        uint8_t out[DQ_SB_MAX_PACKET];
        size_t n = 0;
        int clamped = 0;
        sb_check(dq_sb_goal_packet(s, theta.data(), rate.data(), out, sizeof out, &n, &clamped), "goal_packet");
        return std::make_pair(to_bytes(out, n), bool(clamped));
      },
      "servos"_a, "theta"_a, "rate_limit"_a, "(SYNC WRITE of goal position and speed, any angle clamped).");
  sb.def(
      "angle_to_tick",
      [](int id, float zero, int dir, float theta) {
        dq_sb_servo_t s{uint8_t(id), zero, int8_t(dir)};
        int c = 0;
        const int t = dq_sb_angle_to_tick(&s, theta, &c);
        return std::make_pair(t, bool(c));
      },
      "id"_a, "zero_tick"_a, "direction"_a, "theta"_a);
  sb.def(
      "tick_to_angle",
      [](int id, float zero, int dir, int tick) {
        dq_sb_servo_t s{uint8_t(id), zero, int8_t(dir)};
        return dq_sb_tick_to_angle(&s, uint16_t(tick));
      },
      "id"_a, "zero_tick"_a, "direction"_a, "tick"_a);
  sb.def(
      "load_fraction",
      [](float zero, int dir, int raw) {
        dq_sb_servo_t s{1, zero, int8_t(dir)};
        return dq_sb_load_fraction(&s, uint16_t(raw));
      },
      "zero_tick"_a, "direction"_a, "raw"_a);
  sb.def("speed_to_ticks", [](float rate) { return int(dq_sb_speed_to_ticks(rate)); }, "rate"_a);
  sb.def(
      "budget",
      [](uint32_t baud, unsigned n, unsigned wl, unsigned rl, float delay_us, float turnaround_us, float rate_hz) {
        if (baud == 0) throw nb::value_error("baud must be > 0");
        const dq_sb_budget_t b = dq_sb_budget(baud, n, wl, rl, delay_us, turnaround_us, rate_hz);
        return std::make_tuple(b.write_us, b.read_us, b.total_us, b.share, b.worst_us, b.worst_share);
      },
      "baud"_a, "n_servos"_a, "write_length"_a, "read_length"_a, "return_delay_us"_a, "turnaround_us"_a,
      "rate_hz"_a, "(write_us, read_us, total_us, share, worst_us, worst_share).");
  sb.def(
      "receive",
      [](int id, int address, int length, const std::vector<nb::bytes>& chunks, uint32_t timeout_us) {
        if (id < 0 || id > 253) throw nb::value_error(("servo id " + std::to_string(id) + " not in 0..253").c_str());
        if (address < 0 || address > 255) throw nb::value_error("address must be in 0..255");
        if (length < 1 || length > 137) throw nb::value_error("length must be 1..137 bytes");
        dq_sb_txn_t t;
        sb_check(dq_sb_txn_begin(&t, uint8_t(id), uint8_t(address), uint8_t(length)), "receive");
        dq_sb_txn_sent(&t, 0, timeout_us);
        dq_sb_status_t st = DQ_SB_PENDING;
        std::size_t used_total = 0;
        for (const nb::bytes& c : chunks) {
          std::size_t used = 0;
          st = dq_sb_txn_feed(&t, reinterpret_cast<const uint8_t*>(c.c_str()), c.size(), &used);
          used_total += used;
          if (st != DQ_SB_PENDING) break;
        }
        if (st == DQ_SB_PENDING) st = dq_sb_txn_poll(&t, timeout_us);
        const bool data = st == DQ_SB_OK || st == DQ_SB_SERVO_ERROR;
        return std::make_tuple(std::string(dq_sb_status_name(st)), int(t.error),
                               data ? to_bytes(dq_sb_txn_params(&t), t.n_params) : nb::bytes("", 0),
                               int(t.noise), int(t.echoes), int(t.other_ids), int(used_total));
      },
      "id"_a, "address"_a, "length"_a, "chunks"_a, "timeout_us"_a,
      "One READ transaction fed the chunks: (status name, error byte, params, noise bytes, echoes, "
      "other ids' packets, bytes taken).");
  sb.def(
      "read_cycle",
      [](const std::vector<std::tuple<int, float, int>>& servos, const std::vector<nb::bytes>& replies,
         uint32_t baud, float return_delay_us) {
        if (servos.size() != 3 || replies.size() != 3)
          throw nb::value_error("read_cycle takes 3 servos (id, zero_tick, direction) and 3 replies");
        dq_sb_servo_t s[3];
        servos_from(servos, s);
        if (baud == 0) throw nb::value_error("baud must be > 0");
        if (!(return_delay_us >= 0.0f && return_delay_us <= 508.0f))
          throw nb::value_error(("return_delay_us " + std::to_string(return_delay_us) +
                                 " not in 0..508 (the control table's 0..254, 2 us a unit)")
                                    .c_str());
        static dq_sb_reader_t r;
        sb_check(dq_sb_reader_init(&r, s, baud, return_delay_us), "read_cycle");
        dq_sb_reader_start(&r);
        uint32_t now = 0;
        std::vector<std::string> results;
        for (int i = 0; i < 3; ++i) {
          dq_sb_reader_sent(&r, now);
          dq_sb_status_t st = dq_sb_reader_feed(&r, reinterpret_cast<const uint8_t*>(replies[i].c_str()),
                                                replies[i].size(), now);
          if (st == DQ_SB_PENDING) st = dq_sb_reader_poll(&r, now + dq_sb_reader_timeout_us(&r));
          results.emplace_back(dq_sb_status_name(st));
          now += 1000;
        }
        std::vector<std::tuple<bool, float, float, float, int, int, int>> rd;
        for (const dq_sb_reading_t& x : r.reading)
          rd.emplace_back(bool(x.valid), x.theta, x.load, x.torque, int(x.position_raw), int(x.load_raw),
                          int(x.error));
        const dq_sb_stats_t& t = r.stats;
        std::vector<uint32_t> bits(t.error_bit, t.error_bit + 7);
        return std::make_tuple(results, rd,
                               std::vector<uint32_t>{t.reads, t.ok, t.timeouts, t.short_packets, t.bad_checksums,
                                                     t.bad_lengths, t.wrong_ids, t.echoes, t.noise_bytes,
                                                     t.servo_errors, t.rejected},
                               bits);
      },
      "servos"_a, "replies"_a, "baud"_a, "return_delay_us"_a,
      "One reader cycle (present position, speed, load of 3 servos) fed one reply stream per servo: "
      "(results, readings (valid, theta, load, torque, position_raw, load_raw, error), counters, error bits).");
  sb.attr("STALL_TORQUE_NM") = DQ_SB_RX24F_STALL_TORQUE_NM;
  sb.attr("PRESENT_LENGTH") = int(DQ_SB_PRESENT_LENGTH);
  sb.def("status_timeout_us", &dq_sb_status_timeout_us, "baud"_a, "n_params"_a, "return_delay_us"_a);
  sb.attr("TICKS_PER_RAD") = DQ_SB_TICKS_PER_RAD;
  sb.attr("MAX_PACKET") = int(DQ_SB_MAX_PACKET);

  // ------------------------------------------------------- C interface (host)
  nb::module_ fw = m.def_submodule("firmware", "The flight controller's C interface (dq_flight.h) on the host");
  fw.attr("PARAMS_BYTES") = sizeof(dq_params_t);
  fw.attr("SENSORS_FLOATS") = sizeof(dq_sensors_t) / sizeof(float);
  fw.attr("SETPOINTS_FLOATS") = sizeof(dq_setpoints_t) / sizeof(float);
  fw.def(
      "params_bytes",
      [](const dq::FlightControllerParams& p) {
        dq_params_t c;
        std::memset(&c, 0, sizeof c);
        dq_fc_params_from_core(p, &c);
        if (dq::validate(p) != dq::Status::ok) throw nb::value_error("FlightControllerParams rejected by the core");
        for (int i = 0; i < 2; ++i) {
          dq::L1Design d;
          const dq::Status st =
              dq::l1_design(p.l1, dq::L1Plant{p.inertia_total[i], p.quad.motor_tau}, p.attitude.axis[i], d);
          if (st != dq::Status::ok)
            throw nb::value_error((std::string("L1 design of axis ") + std::to_string(i) + " failed: " +
                                   dq::status_name(st))
                                      .c_str());
          dq_fc_design_from_core(d, &c.l1_design[i]);
        }
        return to_bytes(reinterpret_cast<const uint8_t*>(&c), sizeof c);
      },
      "params"_a, "dq_params_t (with both L1 designs made here in double) as raw bytes.");
  fw.def(
      "init",
      [](const nb::bytes& b) {
        const dq_params_t p = params_from_bytes(b);
        const dq_error_t e = dq_fc_init(&p);
        return std::make_pair(int(e), std::string(dq_fc_error_name(e)));
      },
      "params"_a, "(error code, its description) of dq_fc_init.");
  fw.def("error_name", [](int e) { return std::string(dq_fc_error_name(dq_error_t(e))); }, "code"_a);
  fw.def(
      "replay",
      [](const nb::bytes& b, const F32In& dt, const F32In& sensors, const F32In& setpoints) {
        return replay_with(CInterface{dq_fc_init, dq_fc_step_arm, dq_fc_telemetry}, b, dt, sensors, setpoints,
                           nullptr);
      },
      "params"_a, "dt"_a, "sensors"_a, "setpoints"_a,
      "Steps the C interface over a record: (outputs (N, 24): omega 4, omega_norm 4, theta_cmd 3, "
      "torque_cmd 3, thrust 1, att_cmd 3, torque_ff 3, torque_l1 3; flags (N,)).");
  fw.def(
      "replay_f32",
      [](const nb::bytes& b, const F32In& dt, const F32In& sensors, const F32In& setpoints) {
        return replay_with(CInterface{dq_f32_fc_init, dq_f32_fc_step_arm, dq_f32_fc_telemetry}, b, dt, sensors,
                           setpoints, nullptr);
      },
      "params"_a, "dt"_a, "sensors"_a, "setpoints"_a,
      "As replay, over the float core (dq::real = float, the microcontroller's type) built for the host.");
  fw.attr("ARM_FLOATS") = kArmFloats;
  fw.def(
      "replay_arm",
      [](const nb::bytes& b, const F32In& dt, const F32In& sensors, const F32In& setpoints, const F32In& arm) {
        return replay_with(CInterface{dq_fc_init, dq_fc_step_arm, dq_fc_telemetry}, b, dt, sensors, setpoints,
                           &arm);
      },
      "params"_a, "dt"_a, "sensors"_a, "setpoints"_a, "arm"_a,
      "As replay through dq_fc_step_arm with the arm inputs (N, 15: theta_meas, theta_ahead, torque_ff_B, "
      "force_ff_B, tau_load): outputs (N, 31), replay's 24 then force_ff_B 3, payload mass 1, theta_offset 3.");
  fw.attr("COMMAND_WORDS") = int(DQ_LINK_COMMAND_WORDS);
  fw.attr("LINK_MAX_PAYLOAD") = int(DQ_LINK_MAX_PAYLOAD);
  fw.def(
      "link_frame",
      [](int kind, const nb::bytes& body) {
        if (kind < 0 || kind > 0xFF) throw nb::value_error("link_frame: the frame type is one byte");
        const std::size_t n = 4 + body.size();
        if (n > DQ_LINK_MAX_PAYLOAD)
          throw nb::value_error(("link_frame: a payload of " + std::to_string(n) + " bytes, at most " +
                                 std::to_string(DQ_LINK_MAX_PAYLOAD))
                                    .c_str());
        uint8_t p[DQ_LINK_MAX_PAYLOAD + 2] = {uint8_t(kind), 0, 0, 0};
        std::memcpy(p + 4, body.c_str(), body.size());
        const uint16_t crc = dq_link_crc16(p, n, 0xFFFFu);
        p[n] = uint8_t(crc & 0xFFu);
        p[n + 1] = uint8_t(crc >> 8);
        uint8_t f[DQ_LINK_MAX_FRAME + 1];
        const std::size_t m = dq_link_cobs_encode(p, n + 2, f, DQ_LINK_MAX_FRAME);
        f[m] = 0;
        return to_bytes(f, m + 1);
      },
      "kind"_a, "body"_a,
      "A frame on the wire (dq_link.h): COBS(type, 3 zero bytes, body, CRC-16 little-endian) and the 0x00 "
      "delimiter, by the image's own dq_link.c.");
  fw.def(
      "link_unframe",
      [](const nb::bytes& raw) {
        uint8_t p[DQ_LINK_MAX_PAYLOAD + 2];
        const std::size_t m = raw.size() == 0 ? 0
            : dq_link_cobs_decode(reinterpret_cast<const uint8_t*>(raw.c_str()), raw.size(), p, sizeof p);
        if (m == 0) throw nb::value_error("bad COBS block");
        if (m < 6)
          throw nb::value_error(("frame of " + std::to_string(m) + " bytes: shorter than header + CRC").c_str());
        const uint16_t crc = uint16_t(p[m - 2] | (p[m - 1] << 8));
        if (dq_link_crc16(p, m - 2, 0xFFFFu) != crc) throw nb::value_error("bad CRC");
        return std::make_pair(int(p[0]), to_bytes(p + 4, m - 6));
      },
      "raw"_a,
      "(type, body) of one frame without its delimiter (dq_link.c's COBS and CRC); ValueError when corrupted.");
  fw.def(
      "host_init",
      [](const nb::bytes& b, bool float_core) {
        const dq_params_t p = params_from_bytes(b);
        return int(c_interface(float_core).init(&p));
      },
      "params"_a, "float_core"_a,
      "dq_fc_init of the host C interface (over the float core or the double one): the dq_error_t code. "
      "One instance of each (the C interface's static storage).");
  fw.def(
      "host_step",
      [](const F32In& x, bool float_core) {
        const std::size_t ns = sizeof(dq_sensors_t) / sizeof(float), nsp = sizeof(dq_setpoints_t) / sizeof(float);
        if (x.ndim() != 1 || x.shape(0) != 1 + ns + nsp)
          throw nb::value_error(("host_step: x is dt, sensors, setpoints: " + std::to_string(1 + ns + nsp) +
                                 " float32")
                                    .c_str());
        const CInterface& fc = c_interface(float_core);
        dq_sensors_t s;
        dq_setpoints_t sp;
        std::memcpy(&s, x.data() + 1, sizeof s);
        std::memcpy(&sp, x.data() + 1 + ns, sizeof sp);
        dq_commands_t c;
        const dq_error_t e = fc.step(x.data()[0], &s, &sp, nullptr, &c);
        dq_telemetry_t t;
        fc.telemetry(&t);
        uint32_t w[DQ_LINK_COMMAND_WORDS];
        dq_link_pack_commands(0, uint32_t(e), 0, &c, &t, w);
        return to_bytes(reinterpret_cast<const uint8_t*>(w), sizeof w);
      },
      "x"_a, "float_core"_a,
      "One dq_fc_step + dq_fc_telemetry of the host C interface on x = (dt, dq_sensors_t, dq_setpoints_t) "
      "float32: the words of the reply the flight image sends (dq_link.h COMMANDS; sequence number and "
      "ticks 0).");
}

}  // namespace dqb
