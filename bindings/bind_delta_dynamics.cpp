// Bindings of core/include/dq/delta_dynamics.hpp, batched over a leading axis
// with the loop in C++. Results plus (first_bad, first_code, n_bad) as in
// bind_delta_kinematics.cpp; failed rows are NaN, raising is the wrapper's job.
#include <nanobind/stl/array.h>
#include <nanobind/stl/tuple.h>

#include <array>
#include <cmath>
#include <limits>
#include <string>
#include <tuple>

#include "bindings.hpp"
#include "dq/delta_dynamics.hpp"

namespace dqb {

namespace {

using dq::Mat3;
using dq::Status;
using dq::Vec3;


// (3,) broadcasts to every row, (N,3) gives one per row.
const double* per_row(const InArray& a, std::size_t n, const char* name, std::size_t& stride) {
  const std::size_t m = batch_of_vec3(a, name);
  if (m == 1) {
    stride = 0;
  } else if (m == n) {
    stride = 3;
  } else {
    throw nb::value_error((std::string(name) + " must have 3 or " + std::to_string(3 * n) +
                           " elements (one vector or one per sample), got " + std::to_string(3 * m))
                              .c_str());
  }
  return a.data();
}


}  // namespace

void bind_delta_dynamics(nb::module_& m) {
  nb::class_<dq::DeltaInertia>(m, "DeltaInertia", "Core Delta mass properties (SI).")
      .def(nb::init<>())
      .def_rw("upper_arm_mass", &dq::DeltaInertia::upper_arm_mass)
      .def_rw("upper_arm_com", &dq::DeltaInertia::upper_arm_com)
      .def_rw("upper_arm_inertia", &dq::DeltaInertia::upper_arm_inertia)
      .def_rw("lower_link_mass", &dq::DeltaInertia::lower_link_mass)
      .def_rw("lower_link_inertia", &dq::DeltaInertia::lower_link_inertia)
      .def_rw("platform_mass", &dq::DeltaInertia::platform_mass)
      .def_rw("payload_mass", &dq::DeltaInertia::payload_mass)
      .def_prop_rw(
          "payload_offset",
          [](const dq::DeltaInertia& s) {
            return std::array<double, 3>{s.payload_offset[0], s.payload_offset[1], s.payload_offset[2]};
          },
          [](dq::DeltaInertia& s, std::array<double, 3> v) { s.payload_offset = Vec3(v[0], v[1], v[2]); });

  nb::enum_<dq::DeltaModel>(m, "DeltaModel", "Delta dynamics variant.")
      .value("full", dq::DeltaModel::full)
      .value("lumped", dq::DeltaModel::lumped)
      .value("thesis", dq::DeltaModel::thesis);

  m.def("delta_inertia_validate", [](const dq::DeltaInertia& s) { return dq::validate(s); });

  m.def(
      "delta_dynamics",
      [](const dq::DeltaGeometry& g, const dq::DeltaInertia& mi, InArray p, InArray v, InArray a, InArray grav,
         dq::DeltaModel model, InArray r_BD, bool check_limits) {
        const std::size_t n = batch_of_vec3(p, "p");
        check_same_batch(n, v, "v");
        check_same_batch(n, a, "a");
        std::size_t gs, rs;
        const double* gp = per_row(grav, n, "gravity_D", gs);
        const double* rp = per_row(r_BD, n, "mount_offset_B", rs);
        const auto shape = shape_with_tail(p, {3});
        double *tau, *fD, *tD, *fB, *tB, *T, *K;
        OutArray a_tau = new_array(shape, tau), a_fD = new_array(shape, fD), a_tD = new_array(shape, tD),
                 a_fB = new_array(shape, fB), a_tB = new_array(shape, tB), a_T = new_array(shape, T),
                 a_K = new_array(shape, K);
        StatusTally c;
        const double *pp = p.data(), *vp = v.data(), *ap = a.data();
        for (std::size_t k = 0; k < n; ++k) {
          dq::DeltaDynamics out;
          Status s = dq::delta_dynamics(g, mi, load3(pp + 3 * k), load3(vp + 3 * k), load3(ap + 3 * k),
                                        load3(gp + gs * k), model, out, check_limits);
          Vec3 fb, tb;
          dq::delta_wrench_to_body(out.force_D, out.torque_D, load3(rp + rs * k), fb, tb);
          // a non-finite mount offset (or an overflow in the moment arm) is bad input too
          if (s == Status::ok && !(fb.allFinite() && tb.allFinite())) s = Status::invalid_input;
          if (s != Status::ok) {
            for (double* o : {tau, fD, tD, fB, tB, T, K}) store3(o + 3 * k, Vec3::Constant(kNaN));
          } else {
            store3(tau + 3 * k, out.tau);
            store3(fD + 3 * k, out.force_D);
            store3(tD + 3 * k, out.torque_D);
            store3(fB + 3 * k, fb);
            store3(tB + 3 * k, tb);
            store3(T + 3 * k, out.rod_tension);
            store3(K + 3 * k, out.couple);
          }
          c.add(k, s);
        }
        return std::make_tuple(a_tau, a_fD, a_tD, a_fB, a_tB, a_T, a_K, c.first, c.code, c.n);
      },
      nb::arg("g"), nb::arg("m"), nb::arg("p"), nb::arg("v"), nb::arg("a"), nb::arg("gravity_D"),
      nb::arg("model"), nb::arg("mount_offset_B"), nb::arg("check_limits") = true);

  m.def(
      "wrench_to_body",
      [](InArray f, InArray t, InArray r_BD) {
        const std::size_t n = batch_of_vec3(f, "force_D");
        check_same_batch(n, t, "torque_D");
        std::size_t rs;
        const double* rp = per_row(r_BD, n, "mount_offset_B", rs);
        const auto shape = shape_with_tail(f, {3});
        double *fB, *tB;
        OutArray a_fB = new_array(shape, fB), a_tB = new_array(shape, tB);
        for (std::size_t k = 0; k < n; ++k) {
          Vec3 fb, tb;
          dq::delta_wrench_to_body(load3(f.data() + 3 * k), load3(t.data() + 3 * k), load3(rp + rs * k), fb, tb);
          store3(fB + 3 * k, fb);
          store3(tB + 3 * k, tb);
        }
        return std::make_tuple(a_fB, a_tB);
      },
      nb::arg("force_D"), nb::arg("torque_D"), nb::arg("mount_offset_B"));

  m.def(
      "delta_static_load",
      [](const dq::DeltaGeometry& g, const dq::DeltaInertia& mi, InArray theta, InArray gravity_D,
         dq::DeltaModel model) {
        const std::size_t n = batch_of_vec3(theta, "theta");
        std::size_t gs;
        const double* gp = per_row(gravity_D, n, "gravity_D", gs);
        const auto shape = shape_with_tail(theta, {3});
        double *tau, *sr;
        OutArray a_tau = new_array(shape, tau), a_s = new_array(shape, sr);
        StatusTally c;
        for (std::size_t k = 0; k < n; ++k) {
          Vec3 t, sv;
          const Status st = dq::delta_static_load(g, mi, load3(theta.data() + 3 * k), load3(gp + gs * k), model, t, sv);
          store3(tau + 3 * k, t);
          store3(sr + 3 * k, sv);
          c.add(k, st);
        }
        return std::make_tuple(a_tau, a_s, c.first, c.code, c.n);
      },
      nb::arg("g"), nb::arg("m"), nb::arg("theta"), nb::arg("gravity_D"), nb::arg("model"),
      "The servos' static load at joint angles theta: tau_arm (the arm without payload) and s = -J^T g_D, "
      "tau = tau_arm + m_payload s.");

  m.def(
      "delta_inertia_cancellation",
      [](const dq::DeltaGeometry& g, const dq::DeltaInertia& mi, InArray p, InArray a_W, InArray R_WB,
         bool check_limits) {
        const std::size_t n = batch_of_vec3(p, "p");
        check_same_batch(n, a_W, "a_W");
        const std::size_t rs = rotation_stride(R_WB, n, "R_WB");
        double* tau;
        OutArray a_tau = new_array(shape_with_tail(p, {3}), tau);
        StatusTally c;
        for (std::size_t k = 0; k < n; ++k) {
          const Mat3 R = load_mat3(R_WB.data() + rs * k);
          Vec3 t;
          const Status s = dq::delta_inertia_cancellation(g, mi, load3(p.data() + 3 * k), load3(a_W.data() + 3 * k), R,
                                                          t, check_limits);
          store3(tau + 3 * k, s == Status::ok ? t : Vec3::Constant(kNaN));
          c.add(k, s);
        }
        return std::make_tuple(a_tau, c.first, c.code, c.n);
      },
      nb::arg("g"), nb::arg("m"), nb::arg("p"), nb::arg("a_W"), nb::arg("R_WB"), nb::arg("check_limits") = true);
}

}  // namespace dqb
