// Bindings of core/include/dq/flight_controller.hpp (for tests and analysis;
// the simulator's inner loop calls the C++ object directly).
#include <nanobind/eigen/dense.h>
#include <nanobind/stl/pair.h>
#include <nanobind/stl/string.h>

#include <limits>
#include <string>

#include "bindings.hpp"
#include "dq/flight_controller.hpp"
#include "dq/serial_arm.hpp"

namespace dqb {
namespace {

// A Vec3 field whose setter names the struct and field on a bad value (a
// sequence of 3 numbers; NaN is allowed: the controller holds its last value).
template <class C>
void vec3_field(nb::class_<C>& c, const char* cls, const char* name, dq::Vec3 C::*member) {
  const std::string where = std::string(cls) + "." + name;
  c.def_prop_rw(
      name, [member](const C& self) { return self.*member; },
      [member, where](C& self, nb::handle value) {
        dq::Vec3 v;
        bool ok = nb::isinstance<nb::sequence>(value) && !nb::isinstance<nb::str>(value) && nb::len(value) == 3;
        for (int i = 0; ok && i < 3; ++i) ok = nb::try_cast<double>(value[i], v[i]);
        if (!ok) {
          const std::string r = nb::repr(value).c_str();
          throw nb::value_error((where + " = " + r.substr(0, 80) + " is invalid: must be 3 numbers").c_str());
        }
        self.*member = v;
      });
}

template <class C>
void real_field(nb::class_<C>& c, const char* cls, const char* name, dq::real C::*member) {
  const std::string where = std::string(cls) + "." + name;
  c.def_prop_rw(
      name, [member](const C& self) { return self.*member; },
      [member, where](C& self, nb::handle value) {
        double v;
        if (nb::isinstance<nb::bool_>(value) || !nb::try_cast<double>(value, v)) {
          const std::string r = nb::repr(value).c_str();
          throw nb::value_error((where + " = " + r.substr(0, 80) + " is invalid: must be a number").c_str());
        }
        self.*member = v;
      });
}

}  // namespace

void bind_flight_controller(nb::module_& m) {
  using A = dq::ArmFeedforwardParams;
  nb::class_<A>(m, "ArmFeedforwardParams")
      .def(nb::init<>())
      .def_rw("servo", &A::servo)
      .def_rw("preview_lead", &A::preview_lead)
      .def_rw("servo_lead", &A::servo_lead)
      .def_rw("feedback_latency", &A::feedback_latency)
      .def_rw("feedback_rate", &A::feedback_rate)
      .def_rw("offset_max", &A::offset_max)
      .def_rw("payload_max", &A::payload_max)
      .def_rw("payload_tau", &A::payload_tau)
      .def_rw("payload_forget", &A::payload_forget)
      .def_rw("payload_sigma_m", &A::payload_sigma_m)
      .def_rw("payload_sigma_mc", &A::payload_sigma_mc)
      .def_rw("payload_offset_max", &A::payload_offset_max)
      .def_rw("static_rate", &A::static_rate)
      .def_rw("load_rate", &A::load_rate);
  m.def("arm_feedforward_validate", [](const A& p) { return dq::validate(p); });
  m.def(
      "payload_load_run",
      [](const A& p, InArray tau_load, InArray tau_arm, InArray s_reg, nb::ndarray<const bool, nb::c_contig, nb::device::cpu> slow,
         double dt) {
        const std::size_t n = batch_of_vec3(tau_load, "tau_load");
        if (batch_of_vec3(tau_arm, "tau_arm") != n || batch_of_vec3(s_reg, "s") != n || slow.ndim() != 1 ||
            slow.shape(0) != n)
          throw nb::value_error("payload_load_run: tau_load, tau_arm, s (N, 3) and slow (N,) with the same N");
        double* out;
        OutArray a = new_array({n}, out);
        dq::PayloadLoadState st;
        for (std::size_t k = 0; k < n; ++k)
          out[k] = double(dq::payload_load_update(p, st, load3(tau_load.data() + 3 * k), load3(tau_arm.data() + 3 * k),
                                                  load3(s_reg.data() + 3 * k), slow.data()[k], dq::real(dt)));
        return a;
      },
      nb::arg("p"), nb::arg("tau_load"), nb::arg("tau_arm"), nb::arg("s"), nb::arg("slow"), nb::arg("dt"),
      "payload_load_update over a sequence of bus readings from a fresh state: the estimate after each [kg].");
  nb::class_<dq::PayloadEstimate>(m, "PayloadEstimate")
      .def_ro("mass", &dq::PayloadEstimate::mass)
      .def_ro("offset_D", &dq::PayloadEstimate::offset_D);
  using P = dq::FlightControllerParams;
  nb::class_<P>(m, "FlightControllerParams")
      .def(nb::init<>())
      .def_rw("quad", &P::quad)
      .def_rw("inertia_total", &P::inertia_total)
      .def_rw("attitude", &P::attitude)
      .def_rw("position", &P::position)
      .def_rw("l1", &P::l1)
      .def_rw("ctf", &P::ctf)
      .def_rw("ee_hold", &P::ee_hold)
      .def_rw("att_rate_hz", &P::att_rate_hz)
      .def_rw("pos_rate_hz", &P::pos_rate_hz)
      .def_rw("servo_rate_hz", &P::servo_rate_hz)
      .def_rw("sensor_timeout", &P::sensor_timeout)
      .def_rw("enable_position", &P::enable_position)
      .def_rw("enable_ctf", &P::enable_ctf)
      .def_rw("enable_l1", &P::enable_l1)
      .def_rw("enable_ee_hold", &P::enable_ee_hold)
      .def_rw("arm_ff", &P::arm_ff)
      .def_rw("enable_preview", &P::enable_preview)
      .def_rw("enable_servo_feedback", &P::enable_servo_feedback)
      .def_rw("enable_payload_estimate", &P::enable_payload_estimate)
      .def_rw("enable_force_ff", &P::enable_force_ff)
      .def_rw("enable_com_hold", &P::enable_com_hold)
      .def_rw("com_hold_tau", &P::com_hold_tau);
  m.def("reference_flight_controller_params", &dq::reference_flight_controller_params);
  m.def("flight_controller_validate", [](const P& p) { return dq::validate(p); });
  auto sensors = nb::class_<dq::Sensors>(m, "Sensors").def(nb::init<>());
  vec3_field(sensors, "Sensors", "pos_W", &dq::Sensors::pos_W);
  vec3_field(sensors, "Sensors", "vel_W", &dq::Sensors::vel_W);
  vec3_field(sensors, "Sensors", "att", &dq::Sensors::att);
  vec3_field(sensors, "Sensors", "rate_B", &dq::Sensors::rate_B);
  vec3_field(sensors, "Sensors", "accel_B", &dq::Sensors::accel_B);
  vec3_field(sensors, "Sensors", "theta_meas", &dq::Sensors::theta_meas);
  vec3_field(sensors, "Sensors", "tau_load", &dq::Sensors::tau_load);
  auto setpoints = nb::class_<dq::Setpoints>(m, "Setpoints").def(nb::init<>());
  vec3_field(setpoints, "Setpoints", "pos_W", &dq::Setpoints::pos_W);
  vec3_field(setpoints, "Setpoints", "vel_W", &dq::Setpoints::vel_W);
  vec3_field(setpoints, "Setpoints", "acc_W", &dq::Setpoints::acc_W);
  real_field(setpoints, "Setpoints", "yaw", &dq::Setpoints::yaw);
  vec3_field(setpoints, "Setpoints", "att", &dq::Setpoints::att);
  real_field(setpoints, "Setpoints", "thrust", &dq::Setpoints::thrust);
  vec3_field(setpoints, "Setpoints", "ee_target_W", &dq::Setpoints::ee_target_W);
  vec3_field(setpoints, "Setpoints", "theta", &dq::Setpoints::theta);
  vec3_field(setpoints, "Setpoints", "theta_ahead", &dq::Setpoints::theta_ahead);
  vec3_field(setpoints, "Setpoints", "torque_ff_B", &dq::Setpoints::torque_ff_B);
  vec3_field(setpoints, "Setpoints", "force_ff_B", &dq::Setpoints::force_ff_B);
  m.def(
      "flight_controller_invalid_parameter",
      [](const P& p) -> nb::object {
        const char* f = dq::invalid_parameter(p);
        return f ? nb::object(nb::str(f)) : nb::none();
      },
      "p"_a, "The dotted name of the first invalid parameter (dq::invalid_parameter), or None.");
  auto t = nb::class_<dq::Telemetry>(m, "Telemetry")
               .def_ro("flags", &dq::Telemetry::flags)
               .def_ro("pos_tick", &dq::Telemetry::pos_tick)
               .def_ro("servo_tick", &dq::Telemetry::servo_tick)
               .def_ro("position", &dq::Telemetry::position)
               .def_ro("attitude", &dq::Telemetry::attitude)
               .def_ro("ctf", &dq::Telemetry::ctf)
               .def_ro("ee", &dq::Telemetry::ee)
               .def_ro("mixer", &dq::Telemetry::mixer)
               .def_ro("torque_baseline_B", &dq::Telemetry::torque_baseline_B)
               .def_ro("torque_ff_B", &dq::Telemetry::torque_ff_B)
               .def_ro("torque_l1_B", &dq::Telemetry::torque_l1_B)
               .def_ro("torque_cmd_B", &dq::Telemetry::torque_cmd_B)
               .def_ro("thrust_cmd", &dq::Telemetry::thrust_cmd)
               .def_ro("att_cmd", &dq::Telemetry::att_cmd)
               .def_ro("force_ff_B", &dq::Telemetry::force_ff_B)
               .def_ro("payload", &dq::Telemetry::payload)
               .def_ro("theta_offset", &dq::Telemetry::theta_offset);
  t.def_prop_ro("l1", [](const dq::Telemetry& x) { return std::array<dq::L1Output, 2>{x.l1[0], x.l1[1]}; });
  nb::class_<dq::FlightControllerOutput>(m, "FlightControllerOutput")
      .def_ro("omega", &dq::FlightControllerOutput::omega)
      .def_ro("omega_norm", &dq::FlightControllerOutput::omega_norm)
      .def_ro("theta_cmd", &dq::FlightControllerOutput::theta_cmd)
      .def_ro("telemetry", &dq::FlightControllerOutput::telemetry);
  nb::enum_<dq::FcFlag>(m, "FcFlag", nb::is_flag(), nb::is_arithmetic())
      .value("sensor_hold", dq::kFlagSensorHold)
      .value("failsafe", dq::kFlagFailsafe)
      .value("setpoint_hold", dq::kFlagSetpointHold)
      .value("l1_reset", dq::kFlagL1Reset)
      .value("l1_skipped", dq::kFlagL1Skipped)
      .value("l1_limited", dq::kFlagL1Limited)
      .value("ctf_failed", dq::kFlagCtfFailed)
      .value("ctf_external", dq::kFlagCtfExternal)
      .value("ctf_limited", dq::kFlagCtfLimited)
      .value("ee_held", dq::kFlagEeHeld)
      .value("mixer_saturated", dq::kFlagMixerSaturated)
      .value("thrust_limited", dq::kFlagThrustLimited)
      .value("tilt_limited", dq::kFlagTiltLimited)
      .value("not_initialised", dq::kFlagNotInitialised)
      .value("output_guard", dq::kFlagOutputGuard)
      .value("ee_clipped", dq::kFlagEeClipped)
      .value("invalid_dt", dq::kFlagInvalidDt)
      .value("preview", dq::kFlagPreview);
  nb::class_<dq::SerialArmReactionContext>(
      m, "SerialArmReactionModel",
      "The serial arm as the CTF's arm model (serial_arm_reaction): arm params, D origin in B [m].")
      .def(nb::init<>())
      .def("__init__",
           [](dq::SerialArmReactionContext* c, const dq::SerialArmParams& arm, const dq::Vec3& mount_B) {
             new (c) dq::SerialArmReactionContext{arm, mount_B};
           }, "arm"_a, "mount_B"_a)
      .def_rw("arm", &dq::SerialArmReactionContext::arm)
      .def_rw("mount_B", &dq::SerialArmReactionContext::mount_B)
      .def("torque_B", [](const dq::SerialArmReactionContext& c, const dq::Vec3& q, const dq::Vec3& qd,
                          const dq::Vec3& qdd, const dq::Vec3& gravity_B) {
        dq::Vec3 t = dq::Vec3::Constant(std::numeric_limits<dq::real>::quiet_NaN());
        const dq::Status st = dq::serial_arm_reaction(&c, q, qd, qdd, gravity_B, t);
        return std::make_pair(st, t);
      }, "q"_a, "qd"_a, "qdd"_a, "gravity_B"_a, "(status, reaction torque on the airframe about its CoM in B [N m]).");
  nb::class_<dq::FlightController>(m, "FlightController")
      .def(nb::init<>())
      .def("init", nb::overload_cast<const P&>(&dq::FlightController::init), "params"_a)
      .def("reset", &dq::FlightController::reset)
      .def("step",
           nb::overload_cast<dq::real, const dq::Sensors&, const dq::Setpoints&>(&dq::FlightController::step),
           "dt"_a, "sensors"_a, "setpoints"_a,
           "One control period; dt <= 0 or non-finite returns idle with the invalid_dt flag.")
      .def("l1_design_axis", [](const dq::FlightController& f, int i) {
        if (i < 0 || i > 1) throw nb::index_error("axis must be 0 (roll) or 1 (pitch)");
        return f.l1_design_axis(i);
      })
      .def_prop_ro("initialised", &dq::FlightController::initialised)
      .def("set_serial_arm_model",
           [](dq::FlightController& f, const dq::SerialArmReactionContext& c) {
             f.set_arm_model(dq::ArmReactionModel{dq::serial_arm_reaction, &c});
           },
           "model"_a, nb::keep_alive<1, 2>(), "The CTF uses this serial-arm model (kept alive with the controller).");
}
}  // namespace dqb
