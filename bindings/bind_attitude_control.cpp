// Bindings of core/include/dq/attitude_control.hpp.
#include <nanobind/eigen/dense.h>

#include "bindings.hpp"
#include "dq/attitude_control.hpp"

namespace dqb {
void bind_attitude_control(nb::module_& m) {
  nb::class_<dq::AttitudeAxisParams>(m, "AttitudeAxisParams")
      .def(nb::init<>())
      .def_rw("angle", &dq::AttitudeAxisParams::angle)
      .def_rw("rate", &dq::AttitudeAxisParams::rate);
  auto ap = nb::class_<dq::AttitudeParams>(m, "AttitudeParams").def(nb::init<>());
  def_array(ap, "axis", &dq::AttitudeParams::axis);
  auto as = nb::class_<dq::AttitudeState>(m, "AttitudeState").def(nb::init<>());
  def_array(as, "angle", &dq::AttitudeState::angle);
  def_array(as, "rate", &dq::AttitudeState::rate);
  nb::class_<dq::AttitudeInput>(m, "AttitudeInput")
      .def(nb::init<>())
      .def_rw("att_cmd", &dq::AttitudeInput::att_cmd)
      .def_rw("att", &dq::AttitudeInput::att)
      .def_rw("rate_B", &dq::AttitudeInput::rate_B);
  auto ao = nb::class_<dq::AttitudeOutput>(m, "AttitudeOutput")
                .def(nb::init<>())
                .def_ro("torque_B", &dq::AttitudeOutput::torque_B)
                .def_ro("rate_cmd", &dq::AttitudeOutput::rate_cmd);
  def_array(ao, "angle", &dq::AttitudeOutput::angle);
  def_array(ao, "rate", &dq::AttitudeOutput::rate);
  m.def("attitude_validate", [](const dq::AttitudeParams& p) { return dq::validate(p); });
  m.def("attitude_update", &dq::attitude_update, "params"_a, "state"_a, "input"_a, "dt"_a);
  m.def("wrap_pi", &dq::wrap_pi);
}
}  // namespace dqb
