// Binding of plant/include/dqp/sim.hpp: the stepping loop on an mjModel/mjData
// that Python built (mujoco.MjModel/MjData, by their _address) and keeps alive
// (this object also holds references to them), plus bare MuJoCo stepping for
// the benchmark.
#include <cmath>
#include <nanobind/stl/string.h>
#include <nanobind/stl/vector.h>
#include <nanobind/stl/tuple.h>

#include <memory>
#include <stdexcept>

#include "dq/flight_controller.hpp"
#include "dqp/flight_controller_port.hpp"
#include "dqp/sim.hpp"
#include "plant_bindings.hpp"

namespace dqpb {

namespace {

using namespace dqp;

template <class T>
T* address_of(nb::handle obj, const char* what) {
  if (!nb::hasattr(obj, "_address")) throw nb::type_error((std::string(what) + " must be a mujoco object").c_str());
  return reinterpret_cast<T*>(nb::cast<std::uintptr_t>(obj.attr("_address")));
}

// A Python callable fn(inp, out) on two float64 arrays made by the caller.
class PyController final : public ControllerPort {
 public:
  PyController(nb::object fn, nb::ndarray<double, nb::ndim<1>, nb::c_contig> in,
               nb::ndarray<double, nb::ndim<1>, nb::c_contig> out, nb::object reset_fn, nb::object telemetry_fn)
      : fn_(std::move(fn)), reset_(std::move(reset_fn)), tel_(std::move(telemetry_fn)), in_(in), out_(out) {
    if (in_.shape(0) != std::size_t(kControllerInputSize) || out_.shape(0) != std::size_t(kControllerOutputSize))
      throw nb::value_error("controller buffers have the wrong size");
    in_obj_ = nb::cast(in_);
    out_obj_ = nb::cast(out_);
    if (tel_.is_valid() && !tel_.is_none()) {
      double* p;
      tel_buf_ = nb::cast(new_array({std::size_t(kTelemetrySize)}, p));
      tel_data_ = p;
    }
  }
  // telemetry_fn(row) fills a float64 array of kTelemetrySize and returns true
  bool telemetry(double* row) const override {
    if (tel_data_ == nullptr) return false;
    for (int i = 0; i < kTelemetrySize; ++i) tel_data_[i] = NAN;  // a column left alone stays NaN
    if (!nb::cast<bool>(tel_(tel_buf_))) return false;
    std::memcpy(row, tel_data_, sizeof(double) * kTelemetrySize);
    return true;
  }
  bool needs_gil() const override { return true; }
  void reset() override {
    if (reset_.is_valid() && !reset_.is_none()) reset_();
  }
  void step(const ControllerInput& in, ControllerOutput& out) override {
    std::memcpy(in_.data(), &in, sizeof(in));
    std::memcpy(out_.data(), &out, sizeof(out));
    fn_(in_obj_, out_obj_);
    std::memcpy(&out, out_.data(), sizeof(out));
  }

 private:
  nb::object fn_, reset_, tel_;
  nb::ndarray<double, nb::ndim<1>, nb::c_contig> in_, out_;
  nb::object in_obj_, out_obj_, tel_buf_;
  double* tel_data_ = nullptr;
};

// The core's structs come from deltaquad._core (nanobind shares bound types
// across extensions of one ABI); a clear error if that ever fails.
template <class T>
const T& core_struct(nb::handle obj, const char* what) {
  try {
    return nb::cast<const T&>(obj);
  } catch (const nb::cast_error&) {
    throw nb::type_error((std::string(what) + " must be a deltaquad._core object").c_str());
  }
}

std::unique_ptr<FlightControllerPort> make_fc_port(nb::handle params, int arm, double omega_max, double v_nominal,
                                                   double gravity, nb::handle serial, nb::handle serial_mount_B) {
  FcPortConfig cfg;
  if (arm < 0 || arm > 2) throw nb::value_error("arm must be 0 (none), 1 (delta) or 2 (serial)");
  cfg.arm = FcArm(arm);
  cfg.omega_max = omega_max;
  cfg.v_nominal = v_nominal;
  cfg.gravity = gravity;
  cfg.serial_ctf = !serial.is_none();
  if (cfg.serial_ctf) {
    cfg.serial.arm = core_struct<dq::SerialArmParams>(serial, "serial");
    const auto mb = nb::cast<std::vector<double>>(serial_mount_B);
    if (mb.size() != 3) throw nb::value_error("serial_mount_B must have 3 numbers");
    cfg.serial.mount_B = dq::Vec3(mb[0], mb[1], mb[2]);
  }
  try {
    return std::make_unique<FlightControllerPort>(
        core_struct<dq::FlightControllerParams>(params, "params"), cfg);
  } catch (const std::invalid_argument& e) {
    throw nb::value_error(e.what());
  }
}

// Stand-alone port for tests and cross-checks: step(inp, out) on float64 arrays.
struct FcPortHandle {
  std::unique_ptr<FlightControllerPort> port;
};

struct SimHandle {
  nb::object model_obj, data_obj;
  std::unique_ptr<Sim> sim;
  std::unique_ptr<ControllerPort> controller;
};

Out take_stream(LogStream& s) {
  double* p;
  Out a = new_array({std::size_t(s.rows), s.columns.size()}, p);
  std::memcpy(p, s.data.data(), sizeof(double) * std::size_t(s.rows) * s.columns.size());
  s.rows = 0;
  return a;
}

}  // namespace

void bind_plant_sim(nb::module_& m) {
  nb::class_<Setpoint>(m, "Setpoint").def(nb::init<>());
  nb::class_<SimHandle>(m, "Sim", "The stepping loop (plant/include/dqp/sim.hpp).")
      .def(
          "__init__",
          [](SimHandle* h, nb::object model, nb::object data, const SimConfig& cfg, const PropulsionParams& prop,
             const BatteryParams& bat, const AtmosphereParams& atm, const WindParams& wind, const ImuParams& imu,
             const MocapParams& mocap, const EstimatorParams& est, const RadioParams& radio,
             const ServoParams& servo, In2 waypoints, In2 events) {
            new (h) SimHandle();
            h->model_obj = model;
            h->data_obj = data;
            mjModel* mm = address_of<mjModel>(model, "model");
            mjData* dd = address_of<mjData>(data, "data");
            // setpoint table rows: t, pos(3), vel(3), yaw, arm(3), acc(3) [, torque_ff_B(3), force_ff_B(3)];
            // the plant interpolates each linearly
            const std::size_t nc = waypoints.shape(1);
            if (nc != 14 && nc != 20)
              throw nb::value_error("waypoints must be (K, 14): t, pos, vel, yaw, arm, acc, or (K, 20): + torque_ff_B, "
                                    "force_ff_B");
            std::vector<Waypoint> traj(waypoints.shape(0));
            for (std::size_t k = 0; k < traj.size(); ++k) {
              const double* r = waypoints.data() + nc * k;
              if (nc == 20)
                for (int i = 0; i < 3; ++i) {
                  traj[k].sp.torque_ff_B[i] = r[14 + i];
                  traj[k].sp.force_ff_B[i] = r[17 + i];
                }
              traj[k].t = r[0];
              for (int i = 0; i < 3; ++i) {
                traj[k].sp.pos_W[i] = r[1 + i];
                traj[k].sp.vel_W[i] = r[4 + i];
                traj[k].sp.arm[i] = r[8 + i];
                traj[k].sp.acc_W[i] = r[11 + i];
              }
              traj[k].sp.yaw = r[7];
            }
            if (events.shape(0) > 0 && events.shape(1) != 2) throw nb::value_error("events must be (E, 2): tick, kind");
            std::vector<PlantEvent> ev(events.shape(0));
            for (std::size_t k = 0; k < ev.size(); ++k)
              ev[k] = PlantEvent{long(events.data()[2 * k]), int(events.data()[2 * k + 1])};
            try {
              h->sim = std::make_unique<Sim>(mm, dd, cfg, prop, bat, atm, wind, imu, mocap, est, radio, servo,
                                             std::move(traj), std::move(ev));
            } catch (const std::invalid_argument& e) {
              h->~SimHandle();
              throw nb::value_error(e.what());
            }
          },
          nb::arg("model"), nb::arg("data"), nb::arg("config"), nb::arg("propulsion"), nb::arg("battery"),
          nb::arg("atmosphere"), nb::arg("wind"), nb::arg("imu"), nb::arg("mocap"), nb::arg("estimator"),
          nb::arg("radio"), nb::arg("servo"), nb::arg("waypoints"), nb::arg("events"))
      .def(
          "set_python_controller",
          [](SimHandle& h, nb::object fn, nb::ndarray<double, nb::ndim<1>, nb::c_contig> in,
             nb::ndarray<double, nb::ndim<1>, nb::c_contig> out, nb::object reset_fn, nb::object telemetry_fn) {
            h.controller = std::make_unique<PyController>(fn, in, out, reset_fn, telemetry_fn);
            h.sim->set_controller(h.controller.get());
          },
          nb::arg("fn"), nb::arg("inp"), nb::arg("out"), nb::arg("reset") = nb::none(),
          nb::arg("telemetry") = nb::none(),
          "A Python controller fn(inp, out); reset() at start; telemetry(row) -> bool fills the "
          "telemetry row (TELEMETRY_COLUMNS) after a step.")
      .def(
          "set_flight_controller",
          [](SimHandle& h, nb::handle params, int arm, double omega_max, double v_nominal, double gravity,
             nb::handle serial, nb::handle serial_mount_B) {
            h.controller = make_fc_port(params, arm, omega_max, v_nominal, gravity, serial, serial_mount_B);
            h.sim->set_controller(h.controller.get());
          },
          nb::arg("params"), nb::arg("arm"), nb::arg("omega_max"), nb::arg("v_nominal"), nb::arg("gravity"),
          nb::arg("serial") = nb::none(), nb::arg("serial_mount_B") = nb::none(),
          "The core FlightController in the loop (C++, no Python per step): params a "
          "deltaquad._core.FlightControllerParams, arm 0 none / 1 delta / 2 serial, the ESC line "
          "(omega_max [rad/s] at v_nominal [V]), gravity [m/s^2]; serial: the controller's "
          "_core.SerialArmParams for the CTF (None: no serial-arm model).")
      .def(
          "set_faults",
          [](SimHandle& h, nb::ndarray<const double, nb::ndim<2>, nb::c_contig> rows) {
            // rows (F, 8): kind, start_tick, end_tick (-1: to the end), magnitude, index, vec[3]
            if (rows.shape(0) > 0 && rows.shape(1) != 8)
              throw nb::value_error("faults must be (F, 8): kind, start_tick, end_tick, magnitude, index, vec");
            std::vector<Fault> fs(rows.shape(0));
            for (std::size_t k = 0; k < fs.size(); ++k) {
              const double* r = rows.data() + 8 * k;
              const int kind = int(r[0]);
              if (kind < 1 || kind > 10 || !(std::isfinite(r[3]) && std::isfinite(r[5]) && std::isfinite(r[6]) &&
                                             std::isfinite(r[7])))
                throw nb::value_error("faults: kind must be 1..10 and every value finite");
              fs[k].kind = FaultKind(kind);
              fs[k].start_tick = long(r[1]);
              fs[k].end_tick = long(r[2]);
              fs[k].magnitude = r[3];
              fs[k].index = int(r[4]);
              for (int i = 0; i < 3; ++i) fs[k].vec[i] = r[5 + i];
            }
            h.sim->set_faults(std::move(fs));
          },
          nb::arg("rows"), "Faults injected into the plant (plant/include/dqp/faults.hpp), one row each.")
      .def("reset", [](SimHandle& h, double omega) { h.sim->reset(omega); }, nb::arg("rotor_omega"))
      .def("reserve_logs", [](SimHandle& h, long n) { h.sim->reserve_logs(n); })
      .def("run",
           [](SimHandle& h, long n) {
             if (h.sim->needs_gil()) return int(h.sim->run(n));
             nb::gil_scoped_release release;
             return int(h.sim->run(n));
           })
      .def_prop_ro("time", [](SimHandle& h) { return h.sim->time(); })
      .def_prop_ro("tick", [](SimHandle& h) { return h.sim->tick(); })
      .def_prop_ro("termination", [](SimHandle& h) { return int(h.sim->termination()); })
      .def("stream_names",
           [](SimHandle& h) {
             std::vector<std::string> out;
             for (int i = 0; i < kNumStreams; ++i) out.push_back(h.sim->stream(i).name);
             return out;
           })
      .def("columns", [](SimHandle& h, int i) { return h.sim->stream(i).columns; })
      .def("take", [](SimHandle& h, int i) { return take_stream(h.sim->stream(i)); },
           "Copy out the rows of stream i logged since the last take, and clear them.")
      .def("dropped", [](SimHandle& h, int i) { return h.sim->stream(i).dropped; })
      .def("reference",
           [](SimHandle& h, double t) {
             const Setpoint s = h.sim->reference(t);
             return nb::make_tuple(std::vector<double>(s.pos_W, s.pos_W + 3), s.yaw,
                                   std::vector<double>(s.arm, s.arm + 3));
           })
      .def("contacts_possible", [](SimHandle& h) { return h.sim->contacts_possible(); },
           "The contact gate's test on the current kinematics and the model as it is now (its "
           "margins, contypes, pairs; True: the next tick runs MuJoCo's collision pass; always True "
           "with the gate off)")
      .def("state", [](SimHandle& h) {
        const Sim& s = *h.sim;
        nb::dict d;
        const Metrics& mt = s.metrics();
        d["ticks"] = mt.ticks;
        d["max_position_error"] = mt.max_position_error;
        d["sum_sq_attitude_error"] = mt.sum_sq_attitude_error;
        d["max_attitude_error"] = mt.max_attitude_error;
        d["min_voltage"] = mt.min_voltage;
        d["mujoco_warnings"] = mt.mujoco_warnings;
        d["seconds_mujoco"] = mt.seconds_mujoco;
        d["seconds_controller"] = mt.seconds_controller;
        d["seconds_total"] = mt.seconds_total;
        d["contact_gated_ticks"] = mt.gated_ticks;
        const BatteryState& b = s.battery();
        d["soc"] = b.soc;
        d["voltage"] = b.voltage;
        d["energy_J"] = b.energy_J;
        d["charge_C"] = b.charge_C;
        d["loss_J"] = b.loss_J;
        const RadioState& r = s.radio();
        d["radio_sent"] = r.sent;
        d["radio_dropped_in_air"] = r.dropped_in_air;
        d["radio_received"] = r.received;
        d["radio_lost"] = r.lost_seen;
        d["radio_late"] = r.late;
        d["mocap_delivered"] = s.mocap().delivered;
        const RotorState& ro = s.rotors();
        d["rotor_omega"] = std::vector<double>(ro.omega, ro.omega + 4);
        return d;
      });

  nb::class_<FcPortHandle>(m, "FlightControllerPort",
                           "The C++ adapter of the core FlightController to the controller port "
                           "(plant/include/dqp/flight_controller_port.hpp), stand-alone.")
      .def(
          "__init__",
          [](FcPortHandle* h, nb::handle params, int arm, double omega_max, double v_nominal, double gravity,
             nb::handle serial, nb::handle serial_mount_B) {
            new (h) FcPortHandle{make_fc_port(params, arm, omega_max, v_nominal, gravity, serial, serial_mount_B)};
          },
          nb::arg("params"), nb::arg("arm"), nb::arg("omega_max"), nb::arg("v_nominal"), nb::arg("gravity"),
          nb::arg("serial") = nb::none(), nb::arg("serial_mount_B") = nb::none())
      .def("reset", [](FcPortHandle& h) { h.port->reset(); })
      .def(
          "step",
          [](FcPortHandle& h, nb::ndarray<const double, nb::ndim<1>, nb::c_contig> in,
             nb::ndarray<double, nb::ndim<1>, nb::c_contig> out) {
            if (in.shape(0) != std::size_t(kControllerInputSize) || out.shape(0) != std::size_t(kControllerOutputSize))
              throw nb::value_error("controller buffers have the wrong size");
            ControllerInput ci;
            ControllerOutput co;
            std::memcpy(&ci, in.data(), sizeof(ci));
            std::memcpy(&co, out.data(), sizeof(co));
            h.port->step(ci, co);
            std::memcpy(out.data(), &co, sizeof(co));
          },
          nb::arg("inp"), nb::arg("out"))
      .def("telemetry", [](FcPortHandle& h) {
        std::vector<double> row(kTelemetrySize, NAN);
        h.port->telemetry(row.data());
        return row;
      }, "The last step's telemetry row (TELEMETRY_COLUMNS).");
  {
    std::vector<std::string> tc;
    for (const char* c : kTelemetryColumns) tc.emplace_back(c);
    m.attr("TELEMETRY_COLUMNS") = nb::cast(tc);
  }
  {
    nb::list names;
    nb::dict columns;
    for (int i = 0; i < kNumStreams; ++i) {
      names.append(kStreamNames[i]);
      columns[kStreamNames[i]] = nb::tuple(nb::cast(stream_columns(i)));
    }
    m.attr("STREAM_NAMES") = nb::tuple(names);
    m.attr("STREAM_COLUMNS") = columns;
  }
  m.def(
      "bare_step",
      [](nb::object model, nb::object data, long n) {
        const mjModel* mm = address_of<const mjModel>(model, "model");
        mjData* dd = address_of<mjData>(data, "data");
        nb::gil_scoped_release release;
        for (long k = 0; k < n; ++k) mj_step(mm, dd);
      },
      "n calls of mj_step with whatever ctrl / xfrc_applied the data holds (benchmark baseline).");
  m.attr("mj_version") = mj_versionString();
}

}  // namespace dqpb
