// Bindings of core/include/dq/position_control.hpp.
#include <nanobind/eigen/dense.h>

#include "bindings.hpp"
#include "dq/position_control.hpp"

namespace dqb {
void bind_position_control(nb::module_& m) {
  auto pp = nb::class_<dq::PositionParams>(m, "PositionParams")
                .def(nb::init<>())
                .def_rw("mass", &dq::PositionParams::mass)
                .def_rw("gravity", &dq::PositionParams::gravity)
                .def_rw("tilt_max", &dq::PositionParams::tilt_max)
                .def_rw("thrust_max", &dq::PositionParams::thrust_max);
  def_array(pp, "axis", &dq::PositionParams::axis);
  auto ps = nb::class_<dq::PositionState>(m, "PositionState").def(nb::init<>());
  def_array(ps, "axis", &dq::PositionState::axis);
  nb::class_<dq::PositionInput>(m, "PositionInput")
      .def(nb::init<>())
      .def_rw("pos_ref_W", &dq::PositionInput::pos_ref_W)
      .def_rw("vel_ref_W", &dq::PositionInput::vel_ref_W)
      .def_rw("acc_ref_W", &dq::PositionInput::acc_ref_W)
      .def_rw("yaw_ref", &dq::PositionInput::yaw_ref)
      .def_rw("pos_W", &dq::PositionInput::pos_W)
      .def_rw("vel_W", &dq::PositionInput::vel_W);
  auto po = nb::class_<dq::PositionOutput>(m, "PositionOutput")
                .def(nb::init<>())
                .def_ro("thrust", &dq::PositionOutput::thrust)
                .def_ro("att_cmd", &dq::PositionOutput::att_cmd)
                .def_ro("acc_des_W", &dq::PositionOutput::acc_des_W)
                .def_ro("tilt_limited", &dq::PositionOutput::tilt_limited)
                .def_ro("thrust_limited", &dq::PositionOutput::thrust_limited);
  def_array(po, "axis", &dq::PositionOutput::axis);
  m.def("position_validate", [](const dq::PositionParams& p) { return dq::validate(p); });
  m.def("position_update", &dq::position_update, "params"_a, "state"_a, "input"_a, "dt"_a);
}
}  // namespace dqb
