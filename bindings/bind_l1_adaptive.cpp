// Bindings of core/include/dq/l1_adaptive.hpp.
#include <nanobind/eigen/dense.h>
#include <nanobind/stl/pair.h>

#include "bindings.hpp"
#include "dq/l1_adaptive.hpp"

namespace dqb {
void bind_l1_adaptive(nb::module_& m) {
  nb::class_<dq::L1Params>(m, "L1Params")
      .def(nb::init<>())
      .def_rw("omega_c", &dq::L1Params::omega_c)
      .def_rw("leak", &dq::L1Params::leak)
      .def_rw("u_limit", &dq::L1Params::u_limit)
      .def_rw("Ts", &dq::L1Params::Ts);
  nb::class_<dq::L1Plant>(m, "L1Plant")
      .def(nb::init<>())
      .def_rw("inertia", &dq::L1Plant::inertia)
      .def_rw("motor_tau", &dq::L1Plant::motor_tau);
  auto d = nb::class_<dq::L1Design>(m, "L1Design", "Matrices of the L1 design (see l1_adaptive.hpp).")
               .def(nb::init<>())
               .def_ro("Am", &dq::L1Design::Am)
               .def_ro("Bm", &dq::L1Design::Bm)
               .def_ro("Br", &dq::L1Design::Br)
               .def_ro("Bum", &dq::L1Design::Bum)
               .def_ro("eAT", &dq::L1Design::eAT)
               .def_ro("Phi", &dq::L1Design::Phi)
               .def_ro("K", &dq::L1Design::K)
               .def_ro("PhiBr", &dq::L1Design::PhiBr)
               .def_ro("PhiBm", &dq::L1Design::PhiBm)
               .def_ro("PhiBum", &dq::L1Design::PhiBum)
               .def_ro("Fc", &dq::L1Design::Fc)
               .def_ro("Gc", &dq::L1Design::Gc)
               .def_ro("Hc", &dq::L1Design::Hc)
               .def_ro("Fu", &dq::L1Design::Fu)
               .def_ro("Gu", &dq::L1Design::Gu)
               .def_ro("Hu", &dq::L1Design::Hu)
               .def_ro("Du", &dq::L1Design::Du)
               .def_ro("motor_alpha", &dq::L1Design::motor_alpha)
               .def_ro("Ts", &dq::L1Design::Ts)
               .def_ro("u_limit", &dq::L1Design::u_limit);
  def_array(d, "origin_zeros", &dq::L1Design::origin_zeros);
  nb::class_<dq::L1State>(m, "L1State")
      .def(nb::init<>())
      .def_rw("x_hat", &dq::L1State::x_hat)
      .def_rw("tau_model", &dq::L1State::tau_model)
      .def_rw("zc", &dq::L1State::zc)
      .def_rw("zu", &dq::L1State::zu)
      .def_rw("primed", &dq::L1State::primed);
  nb::class_<dq::L1Input>(m, "L1Input")
      .def(nb::init<>())
      .def_rw("r", &dq::L1Input::r)
      .def_rw("phi", &dq::L1Input::phi)
      .def_rw("w", &dq::L1Input::w)
      .def_rw("x_I1", &dq::L1Input::x_I1)
      .def_rw("x_I2", &dq::L1Input::x_I2)
      .def_rw("x_D", &dq::L1Input::x_D);
  nb::class_<dq::L1Output>(m, "L1Output")
      .def(nb::init<>())
      .def_ro("u_a", &dq::L1Output::u_a)
      .def_ro("u_matched", &dq::L1Output::u_matched)
      .def_ro("u_unmatched", &dq::L1Output::u_unmatched)
      .def_ro("sigma_m", &dq::L1Output::sigma_m)
      .def_ro("sigma_um", &dq::L1Output::sigma_um)
      .def_ro("x_tilde", &dq::L1Output::x_tilde)
      .def_ro("limited", &dq::L1Output::limited);
  m.def(
      "l1_design",
      [](const dq::L1Params& p, const dq::L1Plant& plant, const dq::AttitudeAxisParams& g) {
        dq::L1Design d;
        const dq::Status st = dq::l1_design(p, plant, g, d);
        return std::make_pair(st, d);
      },
      "params"_a, "plant"_a, "gains"_a, "Returns (status, design).");
  m.def("l1_update", &dq::l1_update, "design"_a, "state"_a, "input"_a);
  m.def("l1_commit", &dq::l1_commit, "design"_a, "state"_a, "u_total"_a);
  m.def("l1_filter_dc_gain", &dq::l1_filter_dc_gain, "design"_a);
}
}  // namespace dqb
