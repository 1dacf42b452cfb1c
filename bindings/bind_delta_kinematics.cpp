// Bindings of core/include/dq/delta_kinematics.hpp: batched over a leading
// axis, the loop over points in C++. Each function returns its result arrays
// plus (first_bad, first_code, n_bad): the index of the first point whose
// status was not ok (-1 if none), that status as int, and how many failed.
// Failed rows are NaN; raising is left to the Python wrapper (strict mode).
#include <nanobind/stl/tuple.h>

#include <cmath>
#include <limits>
#include <tuple>

#include "bindings.hpp"
#include "dq/delta_kinematics.hpp"
#include "simd_math.hpp"

namespace dqb {

namespace {

using dq::Mat3;
using dq::Status;
using dq::Vec3;
using Tally = std::tuple<long, int, long>;


// (first_bad, first_code, n_bad) of a status vector.
Tally tally(const std::vector<Status>& st) {
  StatusTally c;
  for (std::size_t k = 0; k < st.size(); ++k) c.add(k, st[k]);
  return {c.first, c.code, c.n};
}


}  // namespace

void bind_delta_kinematics(nb::module_& m) {
  nb::class_<dq::DeltaGeometry>(m, "DeltaGeometry", "Core Delta geometry (SI, radians).")
      .def(nb::init<>())
      .def_rw("base_radius", &dq::DeltaGeometry::base_radius)
      .def_rw("platform_radius", &dq::DeltaGeometry::platform_radius)
      .def_rw("upper_arm", &dq::DeltaGeometry::upper_arm)
      .def_rw("lower_arm", &dq::DeltaGeometry::lower_arm)
      .def_rw("theta_min", &dq::DeltaGeometry::theta_min)
      .def_rw("theta_max", &dq::DeltaGeometry::theta_max)
      .def_rw("passive_max", &dq::DeltaGeometry::passive_max);

  m.def("simd_kernels", &simd_kernels_name, "Elementwise kernel set used by the batch functions.");
  m.def("delta_validate", [](const dq::DeltaGeometry& g) { return dq::validate(g); });

  m.def(
      "delta_ik",
      [](const dq::DeltaGeometry& g, InArray p, bool check_limits) {
        const std::size_t n = batch_of_vec3(p, "p");
        double* out;
        OutArray theta = new_array(shape_with_tail(p, {3}), out);
        std::vector<Status> st(n);
        {
          parallel_for(n, [&](std::size_t a, std::size_t b) {
            dq::delta_ik_batch(g, p.data() + 3 * a, out + 3 * a, st.data() + a, b - a, check_limits, simd_kernels());
          });
        }
        return std::tuple_cat(std::make_tuple(theta), tally(st));
      },
      nb::arg("g"), nb::arg("p"), nb::arg("check_limits") = true);

  m.def(
      "delta_fk",
      [](const dq::DeltaGeometry& g, InArray theta, bool check_limits) {
        const std::size_t n = batch_of_vec3(theta, "theta");
        double* out;
        OutArray p = new_array(shape_with_tail(theta, {3}), out);
        std::vector<Status> st(n);
        {
          parallel_for(n, [&](std::size_t a, std::size_t b) {
            dq::delta_fk_batch(g, theta.data() + 3 * a, out + 3 * a, st.data() + a, b - a, check_limits, simd_kernels());
          });
        }
        return std::tuple_cat(std::make_tuple(p), tally(st));
      },
      nb::arg("g"), nb::arg("theta"), nb::arg("check_limits") = true);

  m.def(
      "delta_jacobian",
      [](const dq::DeltaGeometry& g, InArray theta, bool inverse) {
        const std::size_t n = batch_of_vec3(theta, "theta");
        double* out;
        OutArray J = new_array(shape_with_tail(theta, {3, 3}), out);
        std::vector<Status> st(n);
        {
          parallel_for(n, [&](std::size_t a, std::size_t b) {
            dq::delta_jacobian_batch(g, theta.data() + 3 * a, out + 9 * a, st.data() + a, b - a, inverse, simd_kernels());
          });
        }
        return std::tuple_cat(std::make_tuple(J), tally(st));
      },
      nb::arg("g"), nb::arg("theta"), nb::arg("inverse") = false);

  m.def(
      "delta_singularity",
      [](const dq::DeltaGeometry& g, InArray theta) {
        const std::size_t n = batch_of_vec3(theta, "theta");
        double* out;
        OutArray r = new_array(shape_with_tail(theta, {3}), out);
        StatusTally c;
        const double* in = theta.data();
        for (std::size_t k = 0; k < n; ++k) {
          const Vec3 th = load3(in + 3 * k);
          Vec3 p;
          const Status s = dq::delta_fk(g, th, p, false);
          if (s == Status::ok) {
            const dq::DeltaSingularity m3 = dq::delta_singularity(g, th, p);
            out[3 * k] = m3.jp_sigma_min;
            out[3 * k + 1] = m3.jp_condition;
            out[3 * k + 2] = m3.jq_min;
          } else {
            store3(out + 3 * k, Vec3::Constant(kNaN));
          }
          c.add(k, s);
        }
        return std::make_tuple(r, c.first, c.code, c.n);
      },
      nb::arg("g"), nb::arg("theta"));

  m.def(
      "delta_passive_angles",
      [](const dq::DeltaGeometry& g, InArray p) {
        const std::size_t n = batch_of_vec3(p, "p");
        double* out;
        OutArray r = new_array(shape_with_tail(p, {3}), out);
        const double* in = p.data();
        for (std::size_t k = 0; k < n; ++k) store3(out + 3 * k, dq::delta_passive_angles(g, load3(in + 3 * k)));
        return r;
      },
      nb::arg("g"), nb::arg("p"));

  m.def(
      "delta_elbows",
      [](const dq::DeltaGeometry& g, InArray theta) {
        const std::size_t n = batch_of_vec3(theta, "theta");
        double* out;
        OutArray e = new_array(shape_with_tail(theta, {3, 3}), out);
        const double* in = theta.data();
        for (std::size_t k = 0; k < n; ++k)
          for (int i = 0; i < 3; ++i) store3(out + 9 * k + 3 * i, dq::delta_elbow(g, i, in[3 * k + i]));
        return e;
      },
      nb::arg("g"), nb::arg("theta"), "Elbow positions in D, row i = elbow of arm i [m].");

  m.def(
      "delta_reachability",
      [](const dq::DeltaGeometry& g, InArray p) {
        const std::size_t n = batch_of_vec3(p, "p");
        auto* codes = new std::uint8_t[n == 0 ? 1 : n];
        nb::capsule owner(codes, [](void* q) noexcept { delete[] static_cast<std::uint8_t*>(q); });
        std::vector<std::size_t> shape = shape_with_tail(p, {});
        const double* in = p.data();
        {
          parallel_for(n, [&](std::size_t a, std::size_t b) {
            std::vector<Status> st(b - a);
            std::vector<double> th(3 * (b - a));
            dq::delta_ik_batch(g, in + 3 * a, th.data(), st.data(), b - a, true, simd_kernels());
            for (std::size_t k = a; k < b; ++k) codes[k] = static_cast<std::uint8_t>(st[k - a]);
          });
        }
        return nb::ndarray<nb::numpy, std::uint8_t>(codes, shape.size(), shape.data(), owner);
      },
      nb::arg("g"), nb::arg("p"),
      "Status code per point (0 = reachable within joint and passive limits).");

  m.def(
      "delta_joint_motion",
      [](const dq::DeltaGeometry& g, InArray p, InArray v, InArray a, bool check_limits) {
        const std::size_t n = batch_of_vec3(p, "p");
        if (batch_of_vec3(v, "v") != n || batch_of_vec3(a, "a") != n)
          throw nb::value_error("p, v and a must have the same number of points");
        double *o1, *o2, *o3;
        OutArray th = new_array(shape_with_tail(p, {3}), o1);
        OutArray td = new_array(shape_with_tail(p, {3}), o2);
        OutArray tdd = new_array(shape_with_tail(p, {3}), o3);
        StatusTally c;
        for (std::size_t k = 0; k < n; ++k) {
          dq::DeltaJointMotion jm;
          const Status s = dq::delta_joint_motion(g, load3(p.data() + 3 * k), load3(v.data() + 3 * k),
                                                  load3(a.data() + 3 * k), jm, check_limits);
          if (s != Status::ok) {
            jm.theta.setConstant(kNaN);
            jm.theta_dot.setConstant(kNaN);
            jm.theta_ddot.setConstant(kNaN);
          }
          store3(o1 + 3 * k, jm.theta);
          store3(o2 + 3 * k, jm.theta_dot);
          store3(o3 + 3 * k, jm.theta_ddot);
          c.add(k, s);
        }
        return std::make_tuple(th, td, tdd, c.first, c.code, c.n);
      },
      nb::arg("g"), nb::arg("p"), nb::arg("v"), nb::arg("a"), nb::arg("check_limits") = true);
}

}  // namespace dqb
