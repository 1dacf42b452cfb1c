// Bindings of core/include/dq/pid.hpp.
#include "bindings.hpp"
#include "dq/pid.hpp"

namespace dqb {
void bind_pid(nb::module_& m) {
  nb::class_<dq::PidParams>(m, "PidParams", "PID element parameters (see pid.hpp).")
      .def(nb::init<>())
      .def_rw("kp", &dq::PidParams::kp)
      .def_rw("ki", &dq::PidParams::ki)
      .def_rw("kd", &dq::PidParams::kd)
      .def_rw("tau_d", &dq::PidParams::tau_d)
      .def_rw("i_limit", &dq::PidParams::i_limit)
      .def_rw("out_limit", &dq::PidParams::out_limit);
  nb::class_<dq::PidState>(m, "PidState")
      .def(nb::init<>())
      .def_rw("integral", &dq::PidState::integral)
      .def_rw("d_filt", &dq::PidState::d_filt)
      .def_rw("primed", &dq::PidState::primed);
  nb::class_<dq::PidOutput>(m, "PidOutput")
      .def(nb::init<>())
      .def_ro("p", &dq::PidOutput::p)
      .def_ro("i", &dq::PidOutput::i)
      .def_ro("d", &dq::PidOutput::d)
      .def_ro("ff", &dq::PidOutput::ff)
      .def_ro("out", &dq::PidOutput::out)
      .def_ro("saturated", &dq::PidOutput::saturated)
      .def_ro("i_clamped", &dq::PidOutput::i_clamped);
  m.def("pid_validate", [](const dq::PidParams& p) { return dq::validate(p); });
  m.def("pid_update", &dq::pid_update, "params"_a, "state"_a, "error"_a, "rate_meas"_a, "ff"_a, "dt"_a);
}
}  // namespace dqb
