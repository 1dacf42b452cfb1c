// Bindings of core/include/dq/mixer.hpp.
#include <nanobind/eigen/dense.h>

#include "bindings.hpp"
#include "dq/mixer.hpp"

namespace dqb {
void bind_mixer(nb::module_& m) {
  nb::class_<dq::MixerParams>(m, "MixerParams").def(nb::init<>()).def_rw("quad", &dq::MixerParams::quad);
  nb::class_<dq::MixerOutput>(m, "MixerOutput")
      .def(nb::init<>())
      .def_ro("omega", &dq::MixerOutput::omega)
      .def_ro("omega_norm", &dq::MixerOutput::omega_norm)
      .def_ro("wrench_achieved", &dq::MixerOutput::wrench_achieved)
      .def_ro("rp_scale", &dq::MixerOutput::rp_scale)
      .def_ro("yaw_scale", &dq::MixerOutput::yaw_scale)
      .def_ro("thrust_limited", &dq::MixerOutput::thrust_limited)
      .def_ro("saturated", &dq::MixerOutput::saturated);
  m.def("mixer_matrix", &dq::mixer_matrix);
  m.def("mixer_inverse", &dq::mixer_inverse);
  m.def("mixer_update", nb::overload_cast<const dq::MixerParams&, const dq::Vec4&>(&dq::mixer_update), "params"_a,
        "wrench"_a);
  m.def("mixer_wrench", &dq::mixer_wrench, "quad"_a, "omega"_a);
}
}  // namespace dqb
