// Bindings of core/include/dq/ee_hold.hpp.
#include <nanobind/eigen/dense.h>

#include "bindings.hpp"
#include "dq/ee_hold.hpp"

namespace dqb {
void bind_ee_hold(nb::module_& m) {
  nb::class_<dq::EeHoldParams>(m, "EeHoldParams")
      .def(nb::init<>())
      .def_rw("geom", &dq::EeHoldParams::geom)
      .def_rw("delta_mount_B", &dq::EeHoldParams::delta_mount_B)
      .def_rw("max_correction", &dq::EeHoldParams::max_correction);
  nb::class_<dq::EeHoldState>(m, "EeHoldState")
      .def(nb::init<>())
      .def_rw("theta_last", &dq::EeHoldState::theta_last)
      .def_rw("valid", &dq::EeHoldState::valid);
  nb::class_<dq::EeHoldInput>(m, "EeHoldInput")
      .def(nb::init<>())
      .def_rw("target_W", &dq::EeHoldInput::target_W)
      .def_rw("pos_W", &dq::EeHoldInput::pos_W)
      .def_rw("R_WB", &dq::EeHoldInput::R_WB)
      .def_rw("nominal_D", &dq::EeHoldInput::nominal_D);
  nb::class_<dq::EeHoldOutput>(m, "EeHoldOutput")
      .def_ro("theta_cmd", &dq::EeHoldOutput::theta_cmd)
      .def_ro("target_D", &dq::EeHoldOutput::target_D)
      .def_ro("status", &dq::EeHoldOutput::status)
      .def_ro("held", &dq::EeHoldOutput::held)
      .def_ro("clipped", &dq::EeHoldOutput::clipped);
  m.def("ee_hold_update", &dq::ee_hold_update, "params"_a, "state"_a, "input"_a);
  m.def("rotation_from_euler", &dq::rotation_from_euler, "rpy"_a);
}
}  // namespace dqb
