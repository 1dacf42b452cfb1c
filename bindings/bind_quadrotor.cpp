// Bindings of core/include/dq/quadrotor.hpp.
#include <nanobind/eigen/dense.h>

#include "bindings.hpp"
#include "dq/quadrotor.hpp"

namespace dqb {

void bind_quadrotor(nb::module_& m) {
  nb::class_<dq::QuadParams>(m, "QuadParams", "Core airframe parameters (SI).")
      .def(nb::init<>())
      .def_rw("mass", &dq::QuadParams::mass)
      .def_rw("inertia", &dq::QuadParams::inertia)
      .def_rw("arm_length", &dq::QuadParams::arm_length)
      .def_rw("k_F", &dq::QuadParams::k_F)
      .def_rw("k_Q", &dq::QuadParams::k_Q)
      .def_rw("omega_max", &dq::QuadParams::omega_max)
      .def_rw("omega_min", &dq::QuadParams::omega_min)
      .def_rw("motor_tau", &dq::QuadParams::motor_tau)
      .def_rw("delta_mount_B", &dq::QuadParams::delta_mount_B);
  m.def("quad_validate", [](const dq::QuadParams& q) { return dq::validate(q); });
  m.def("rotor_position", [](const dq::QuadParams& q, int i) {
    if (i < 0 || i > 3) throw nb::index_error("rotor index must be 0..3");
    return dq::rotor_position(q, i);
  });
  m.def("rotor_spin", [](int i) {
    if (i < 0 || i > 3) throw nb::index_error("rotor index must be 0..3");
    return dq::rotor_spin(i);
  });
}

}  // namespace dqb
