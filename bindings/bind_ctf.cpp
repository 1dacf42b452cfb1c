// Bindings of core/include/dq/ctf.hpp. An external arm model (ArmReactionModel,
// a C++ function pointer) is set from C++ only.
#include <nanobind/eigen/dense.h>
#include <nanobind/stl/pair.h>

#include <string>

#include "bindings.hpp"
#include "dq/ctf.hpp"

namespace dqb {
void bind_ctf(nb::module_& m) {
  nb::class_<dq::CtfParams>(m, "CtfParams")
      .def(nb::init<>())
      .def_rw("servo", &dq::CtfParams::servo)
      .def_rw("geom", &dq::CtfParams::geom)
      .def_rw("inertia", &dq::CtfParams::inertia)
      .def_rw("mount_B", &dq::CtfParams::mount_B)
      .def_rw("model", &dq::CtfParams::model)
      .def_rw("inertia_cancellation", &dq::CtfParams::inertia_cancellation)
      .def_rw("torque_limit", &dq::CtfParams::torque_limit);
  nb::class_<dq::CtfState>(m, "CtfState")
      .def(nb::init<>())
      .def_rw("servo", &dq::CtfState::servo)
      .def_rw("primed", &dq::CtfState::primed);
  nb::class_<dq::CtfInput>(m, "CtfInput")
      .def(nb::init<>())
      .def_rw("theta_cmd", &dq::CtfInput::theta_cmd)
      .def_rw("gravity_B", &dq::CtfInput::gravity_B)
      .def_rw("accel_B", &dq::CtfInput::accel_B)
      .def_rw("theta_offset", &dq::CtfInput::theta_offset);
  nb::class_<dq::CtfOutput>(m, "CtfOutput")
      .def(nb::init<>())
      .def_ro("torque_ff_B", &dq::CtfOutput::torque_ff_B)
      .def_ro("torque_arm_B", &dq::CtfOutput::torque_arm_B)
      .def_ro("torque_inertia_B", &dq::CtfOutput::torque_inertia_B)
      .def_ro("force_arm_B", &dq::CtfOutput::force_arm_B)
      .def_ro("theta", &dq::CtfOutput::theta)
      .def_ro("theta_dot", &dq::CtfOutput::theta_dot)
      .def_ro("theta_ddot", &dq::CtfOutput::theta_ddot)
      .def_ro("status", &dq::CtfOutput::status)
      .def_ro("external_model", &dq::CtfOutput::external_model)
      .def_ro("limited", &dq::CtfOutput::limited);
  m.def("ctf_validate", [](const dq::CtfParams& p) { return dq::validate(p); });
  m.def(
      "ctf_update",
      [](const dq::CtfParams& p, dq::CtfState& s, const dq::CtfInput& in, dq::real dt) {
        // the step takes validated parameters (ctf.hpp): refuse others by name
        if (dq::validate(p) != dq::Status::ok) {
          const char* what = dq::validate(p.servo) != dq::Status::ok     ? "servo"
                             : dq::validate(p.geom) != dq::Status::ok    ? "geom"
                             : dq::validate(p.inertia) != dq::Status::ok ? "inertia"
                             : !p.mount_B.allFinite()                    ? "mount_B: finite"
                                                                         : "torque_limit: finite and > 0";
          throw nb::value_error((std::string("ctf_update: CtfParams.") + what + " is invalid (ctf_validate)").c_str());
        }
        return dq::ctf_update(p, s, dq::ArmReactionModel{}, in, dt);
      },
      "params"_a, "state"_a, "input"_a, "dt"_a,
      "One CTF step with the built-in Delta model; ValueError for parameters ctf_validate rejects.");
  m.def(
      "ctf_arm_reaction",
      [](const dq::CtfParams& p, const dq::Vec3& th, const dq::Vec3& thd, const dq::Vec3& thdd, const dq::Vec3& g) {
        dq::Vec3 T;
        const dq::Status st = dq::delta_arm_reaction(&p, th, thd, thdd, g, T);
        return std::make_pair(st, T);
      },
      "params"_a, "theta"_a, "theta_dot"_a, "theta_ddot"_a, "gravity_B"_a,
      "Built-in Delta reaction torque about the CoM in B: (status, torque_B).");
}
}  // namespace dqb
