// Bindings of core/include/dq/serial_arm.hpp, batched over a leading axis with
// the loop in C++. Results plus (first_bad, first_code, n_bad); failed rows NaN.
#include <nanobind/stl/array.h>
#include <nanobind/stl/tuple.h>

#include <array>
#include <limits>
#include <string>
#include <tuple>

#include "bindings.hpp"
#include "dq/serial_arm.hpp"

namespace dqb {

namespace {

using dq::Mat3;
using dq::Status;
using dq::Vec3;


std::size_t stride_of(const InArray& a, std::size_t n, const char* name) {
  const std::size_t m = batch_of_vec3(a, name);
  if (m == 1) return 0;
  if (m == n) return 3;
  throw nb::value_error((std::string(name) + " must have 3 or 3N elements").c_str());
}


using Row3 = std::array<double, 3>;
using Rows3 = std::array<Row3, 3>;

}  // namespace

void bind_serial_arm(nb::module_& m) {
  nb::class_<dq::SerialArmParams>(m, "SerialArmParams", "Core serial-arm parameters (SI).")
      .def(nb::init<>())
      .def_rw("shoulder_drop", &dq::SerialArmParams::shoulder_drop)
      .def_rw("upper_link", &dq::SerialArmParams::upper_link)
      .def_rw("fore_link", &dq::SerialArmParams::fore_link)
      .def_rw("payload_mass", &dq::SerialArmParams::payload_mass)
      .def_prop_rw(
          "link_mass", [](const dq::SerialArmParams& s) { return Row3{s.link_mass[0], s.link_mass[1], s.link_mass[2]}; },
          [](dq::SerialArmParams& s, Row3 v) {
            for (int k = 0; k < 3; ++k) s.link_mass[k] = v[k];
          })
      .def_prop_rw(
          "link_com",
          [](const dq::SerialArmParams& s) {
            Rows3 r;
            for (int k = 0; k < 3; ++k) r[k] = Row3{s.link_com[k][0], s.link_com[k][1], s.link_com[k][2]};
            return r;
          },
          [](dq::SerialArmParams& s, Rows3 v) {
            for (int k = 0; k < 3; ++k) s.link_com[k] = Vec3(v[k][0], v[k][1], v[k][2]);
          })
      .def_prop_rw(
          "link_inertia",
          [](const dq::SerialArmParams& s) {
            Rows3 r;
            for (int k = 0; k < 3; ++k) r[k] = Row3{s.link_inertia[k][0], s.link_inertia[k][1], s.link_inertia[k][2]};
            return r;
          },
          [](dq::SerialArmParams& s, Rows3 v) {
            for (int k = 0; k < 3; ++k) s.link_inertia[k] = Vec3(v[k][0], v[k][1], v[k][2]);
          });

  m.def("serial_validate", [](const dq::SerialArmParams& s) { return dq::validate(s); });

  m.def(
      "serial_fk",
      [](const dq::SerialArmParams& s, InArray q) {
        const std::size_t n = batch_of_vec3(q, "q");
        double* out;
        OutArray p = new_array(shape_with_tail(q, {3}), out);
        for (std::size_t k = 0; k < n; ++k) store3(out + 3 * k, dq::serial_fk(s, load3(q.data() + 3 * k)));
        return p;
      },
      nb::arg("s"), nb::arg("q"));

  m.def(
      "serial_ik",
      [](const dq::SerialArmParams& s, InArray p, double yaw_hint) {
        const std::size_t n = batch_of_vec3(p, "p");
        double* out;
        OutArray q = new_array(shape_with_tail(p, {3}), out);
        StatusTally c;
        double prev = yaw_hint;
        for (std::size_t k = 0; k < n; ++k) {
          Vec3 qk(prev, 0, 0);
          const Status st = dq::serial_ik(s, load3(p.data() + 3 * k), qk);
          if (st == Status::ok) prev = qk[0];  // on the axis a row keeps the previous row's yaw
          store3(out + 3 * k, st == Status::ok ? qk : Vec3::Constant(kNaN));
          c.add(k, st);
        }
        return std::make_tuple(q, c.first, c.code, c.n);
      },
      nb::arg("s"), nb::arg("p"), nb::arg("yaw_hint") = 0.0);

  m.def(
      "serial_jacobian",
      [](const dq::SerialArmParams& s, InArray q) {
        const std::size_t n = batch_of_vec3(q, "q");
        double* out;
        OutArray J = new_array(shape_with_tail(q, {3, 3}), out);
        StatusTally c;
        for (std::size_t k = 0; k < n; ++k) {
          Mat3 Jk;
          const Status st = dq::serial_jacobian(s, load3(q.data() + 3 * k), Jk);
          for (int r = 0; r < 3; ++r)
            for (int col = 0; col < 3; ++col) out[9 * k + 3 * r + col] = st == Status::ok ? Jk(r, col) : kNaN;
          c.add(k, st);
        }
        return std::make_tuple(J, c.first, c.code, c.n);
      },
      nb::arg("s"), nb::arg("q"));

  m.def(
      "serial_joint_motion",
      [](const dq::SerialArmParams& s, InArray p, InArray v, InArray a, double yaw_hint) {
        const std::size_t n = batch_of_vec3(p, "p");
        check_same_batch(n, v, "v");
        check_same_batch(n, a, "a");
        const auto shape = shape_with_tail(p, {3});
        double *q, *qd, *qdd;
        OutArray aq = new_array(shape, q), aqd = new_array(shape, qd), aqdd = new_array(shape, qdd);
        StatusTally c;
        double prev = yaw_hint;
        for (std::size_t k = 0; k < n; ++k) {
          dq::SerialJointMotion jm;
          jm.q = Vec3(prev, 0, 0);
          const Status st =
              dq::serial_joint_motion(s, load3(p.data() + 3 * k), load3(v.data() + 3 * k), load3(a.data() + 3 * k), jm);
          if (st == Status::ok) prev = jm.q[0];
          store3(q + 3 * k, st == Status::ok ? jm.q : Vec3::Constant(kNaN));
          store3(qd + 3 * k, st == Status::ok ? jm.qd : Vec3::Constant(kNaN));
          store3(qdd + 3 * k, st == Status::ok ? jm.qdd : Vec3::Constant(kNaN));
          c.add(k, st);
        }
        return std::make_tuple(aq, aqd, aqdd, c.first, c.code, c.n);
      },
      nb::arg("s"), nb::arg("p"), nb::arg("v"), nb::arg("a"), nb::arg("yaw_hint") = 0.0);

  m.def(
      "serial_inverse_dynamics",
      [](const dq::SerialArmParams& s, InArray q, InArray qd, InArray qdd, InArray grav) {
        const std::size_t n = batch_of_vec3(q, "q");
        check_same_batch(n, qd, "qd");
        check_same_batch(n, qdd, "qdd");
        const std::size_t gs = stride_of(grav, n, "gravity_D");
        const auto shape = shape_with_tail(q, {3});
        double *tau, *f, *t;
        OutArray at = new_array(shape, tau), af = new_array(shape, f), att = new_array(shape, t);
        StatusTally c;
        for (std::size_t k = 0; k < n; ++k) {
          dq::SerialDynamics out;
          const Status st = dq::serial_inverse_dynamics(s, load3(q.data() + 3 * k), load3(qd.data() + 3 * k),
                                                        load3(qdd.data() + 3 * k), load3(grav.data() + gs * k), out);
          store3(tau + 3 * k, out.tau);
          store3(f + 3 * k, out.force_D);
          store3(t + 3 * k, out.torque_D);
          c.add(k, st);
        }
        return std::make_tuple(at, af, att, c.first, c.code, c.n);
      },
      nb::arg("s"), nb::arg("q"), nb::arg("qd"), nb::arg("qdd"), nb::arg("gravity_D"));

  m.def(
      "serial_inertia_cancellation",
      [](const dq::SerialArmParams& s, InArray q, InArray a_W, InArray R_WB) {
        const std::size_t n = batch_of_vec3(q, "q");
        check_same_batch(n, a_W, "a_W");
        const std::size_t rs = rotation_stride(R_WB, n, "R_WB");
        double* tau;
        OutArray at = new_array(shape_with_tail(q, {3}), tau);
        StatusTally c;
        for (std::size_t k = 0; k < n; ++k) {
          const Mat3 R = load_mat3(R_WB.data() + rs * k);
          Vec3 t;
          const Status st = dq::serial_inertia_cancellation(s, load3(q.data() + 3 * k), load3(a_W.data() + 3 * k), R, t);
          store3(tau + 3 * k, st == Status::ok ? t : Vec3::Constant(kNaN));
          c.add(k, st);
        }
        return std::make_tuple(at, c.first, c.code, c.n);
      },
      nb::arg("s"), nb::arg("q"), nb::arg("a_W"), nb::arg("R_WB"));
}

}  // namespace dqb
