// Binding of plant/include/dqp/sim.hpp: the stepping loop on an mjModel/mjData
// that Python built (mujoco.MjModel/MjData, by their _address) and keeps alive
// (this object also holds references to them), plus bare MuJoCo stepping for
// the benchmark.
#include <nanobind/stl/string.h>
#include <nanobind/stl/vector.h>
#include <nanobind/stl/tuple.h>

#include <memory>
#include <stdexcept>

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
               nb::ndarray<double, nb::ndim<1>, nb::c_contig> out, nb::object reset_fn)
      : fn_(std::move(fn)), reset_(std::move(reset_fn)), in_(in), out_(out) {
    if (in_.shape(0) != std::size_t(kControllerInputSize) || out_.shape(0) != std::size_t(kControllerOutputSize))
      throw nb::value_error("controller buffers have the wrong size");
    in_obj_ = nb::cast(in_);
    out_obj_ = nb::cast(out_);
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
  nb::object fn_, reset_;
  nb::ndarray<double, nb::ndim<1>, nb::c_contig> in_, out_;
  nb::object in_obj_, out_obj_;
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
            // waypoint rows: t, pos(3), vel(3, unused: from the slopes), yaw, arm(3)
            if (waypoints.shape(1) != 11) throw nb::value_error("waypoints must be (K, 11): t, pos, vel, yaw, arm");
            std::vector<Waypoint> traj(waypoints.shape(0));
            for (std::size_t k = 0; k < traj.size(); ++k) {
              const double* r = waypoints.data() + 11 * k;
              traj[k].t = r[0];
              for (int i = 0; i < 3; ++i) {
                traj[k].sp.pos_W[i] = r[1 + i];
                traj[k].sp.vel_W[i] = r[4 + i];
                traj[k].sp.arm[i] = r[8 + i];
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
             nb::ndarray<double, nb::ndim<1>, nb::c_contig> out, nb::object reset_fn) {
            h.controller = std::make_unique<PyController>(fn, in, out, reset_fn);
            h.sim->set_controller(h.controller.get());
          },
          nb::arg("fn"), nb::arg("inp"), nb::arg("out"), nb::arg("reset") = nb::none())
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
      .def("state", [](SimHandle& h) {
        const Sim& s = *h.sim;
        nb::dict d;
        const Metrics& mt = s.metrics();
        d["ticks"] = mt.ticks;
        d["max_position_error"] = mt.max_position_error;
        d["sum_sq_attitude_error"] = mt.sum_sq_attitude_error;
        d["min_voltage"] = mt.min_voltage;
        d["mujoco_warnings"] = mt.mujoco_warnings;
        d["seconds_mujoco"] = mt.seconds_mujoco;
        d["seconds_controller"] = mt.seconds_controller;
        d["seconds_total"] = mt.seconds_total;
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
