// Bindings of core/include/dq/servo_model.hpp.
#include <nanobind/eigen/dense.h>

#include "bindings.hpp"
#include "dq/servo_model.hpp"

namespace dqb {
void bind_servo_model(nb::module_& m) {
  nb::class_<dq::ServoParams>(m, "ServoParams")
      .def(nb::init<>())
      .def_rw("omega_n", &dq::ServoParams::omega_n)
      .def_rw("zeta", &dq::ServoParams::zeta)
      .def_rw("rate_max", &dq::ServoParams::rate_max)
      .def_rw("acc_max", &dq::ServoParams::acc_max);
  nb::class_<dq::ServoState>(m, "ServoState")
      .def(nb::init<>())
      .def_rw("theta", &dq::ServoState::theta)
      .def_rw("theta_dot", &dq::ServoState::theta_dot)
      .def_rw("theta_ddot", &dq::ServoState::theta_ddot);
  nb::class_<dq::ServoOutput>(m, "ServoOutput")
      .def_ro("theta", &dq::ServoOutput::theta)
      .def_ro("theta_dot", &dq::ServoOutput::theta_dot)
      .def_ro("theta_ddot", &dq::ServoOutput::theta_ddot)
      .def_ro("rate_limited", &dq::ServoOutput::rate_limited)
      .def_ro("acc_limited", &dq::ServoOutput::acc_limited);
  m.def("servo_validate", [](const dq::ServoParams& p) { return dq::validate(p); });
  m.def("servo_update", &dq::servo_update, "params"_a, "state"_a, "theta_cmd"_a, "dt"_a);
}
}  // namespace dqb
