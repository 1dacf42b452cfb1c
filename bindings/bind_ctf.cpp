// Bindings of core/include/dq/ctf.hpp. The full arm model is a C++ function
// pointer (ArmReactionModel) set from C++; Python uses the thesis model.
#include <nanobind/eigen/dense.h>
#include <nanobind/stl/pair.h>

#include "bindings.hpp"
#include "dq/ctf.hpp"

namespace dqb {
void bind_ctf(nb::module_& m) {
  nb::class_<dq::DeltaThesisModel>(m, "DeltaThesisModel")
      .def(nb::init<>())
      .def_rw("geom", &dq::DeltaThesisModel::geom)
      .def_rw("m1", &dq::DeltaThesisModel::m1)
      .def_rw("l1c", &dq::DeltaThesisModel::l1c)
      .def_rw("I1", &dq::DeltaThesisModel::I1)
      .def_rw("m2", &dq::DeltaThesisModel::m2)
      .def_rw("m_p", &dq::DeltaThesisModel::m_p);
  nb::enum_<dq::CtfModelKind>(m, "CtfModelKind").value("full", dq::CtfModelKind::full).value("thesis", dq::CtfModelKind::thesis);
  nb::class_<dq::CtfParams>(m, "CtfParams")
      .def(nb::init<>())
      .def_rw("servo", &dq::CtfParams::servo)
      .def_rw("thesis", &dq::CtfParams::thesis)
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
      .def_rw("accel_B", &dq::CtfInput::accel_B);
  nb::class_<dq::CtfOutput>(m, "CtfOutput")
      .def(nb::init<>())
      .def_ro("torque_ff_B", &dq::CtfOutput::torque_ff_B)
      .def_ro("torque_arm_B", &dq::CtfOutput::torque_arm_B)
      .def_ro("torque_inertia_B", &dq::CtfOutput::torque_inertia_B)
      .def_ro("theta", &dq::CtfOutput::theta)
      .def_ro("theta_dot", &dq::CtfOutput::theta_dot)
      .def_ro("theta_ddot", &dq::CtfOutput::theta_ddot)
      .def_ro("status", &dq::CtfOutput::status)
      .def_ro("model_fallback", &dq::CtfOutput::model_fallback)
      .def_ro("limited", &dq::CtfOutput::limited);
  m.def("ctf_validate", [](const dq::CtfParams& p) { return dq::validate(p); });
  m.def(
      "ctf_update",
      [](const dq::CtfParams& p, dq::CtfState& s, const dq::CtfInput& in, dq::real dt) {
        return dq::ctf_update(p, s, dq::ArmReactionModel{}, in, dt);
      },
      "params"_a, "state"_a, "input"_a, "dt"_a, "One CTF step with the thesis model (no full model from Python).");
  m.def(
      "delta_thesis_joint_torques",
      [](const dq::DeltaThesisModel& mm, const dq::Vec3& th, const dq::Vec3& thd, const dq::Vec3& thdd,
         const dq::Vec3& g) {
        dq::Vec3 tau;
        const dq::Status st = dq::delta_thesis_joint_torques(mm, th, thd, thdd, g, tau);
        return std::make_pair(st, tau);
      },
      "model"_a, "theta"_a, "theta_dot"_a, "theta_ddot"_a, "gravity_D"_a);
  m.def(
      "delta_thesis_reaction",
      [](const dq::DeltaThesisModel& mm, const dq::Vec3& th, const dq::Vec3& thd, const dq::Vec3& thdd,
         const dq::Vec3& g) {
        dq::Vec3 T;
        const dq::Status st = dq::delta_thesis_reaction(&mm, th, thd, thdd, g, T);
        return std::make_pair(st, T);
      },
      "model"_a, "theta"_a, "theta_dot"_a, "theta_ddot"_a, "gravity_B"_a);
}
}  // namespace dqb
