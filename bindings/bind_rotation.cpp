// Bindings of core/include/dq/rotation.hpp (batched) and the core's constants.
#include <nanobind/eigen/dense.h>

#include <string>

#include "bindings.hpp"
#include "dq/ee_hold.hpp"
#include "dq/mixer.hpp"
#include "dq/rotation.hpp"

namespace dqb {
namespace {

// Number of quaternions of a (..., 4) array; ValueError naming the shape else.
std::size_t batch_of_quat(const InArray& q) {
  if (q.ndim() < 1 || q.shape(q.ndim() - 1) != 4) {
    std::string shape = "(";
    for (std::size_t k = 0; k < q.ndim(); ++k) shape += std::to_string(q.shape(k)) + (k + 1 < q.ndim() ? ", " : "");
    shape += q.ndim() == 1 ? ",)" : ")";
    throw nb::value_error(("quat must have shape (4,) or (..., 4) (w, x, y, z), got " + shape).c_str());
  }
  return q.size() / 4;
}

dq::Vec4 load4(const double* p) { return dq::Vec4(p[0], p[1], p[2], p[3]); }

}  // namespace

void bind_rotation(nb::module_& m) {
  m.attr("GRAVITY") = double(dq::kGravity);
  m.attr("STANDARD_GRAVITY") = double(dq::kStandardGravity);
  m.def(
      "euler_from_quat",
      [](const InArray& q) {
        const std::size_t n = batch_of_quat(q);
        double* out;
        OutArray a = new_array(shape_with_tail(q, {3}), out);
        const double* in = q.data();
        parallel_for(n, [&](std::size_t b, std::size_t e) {
          for (std::size_t k = b; k < e; ++k) store3(out + 3 * k, dq::euler_from_quat(load4(in + 4 * k)));
        });
        return a;
      },
      "quat"_a,
      "roll, pitch, yaw [rad] (ZYX, eq. 3.1) of quaternions q_WB (w, x, y, z): (..., 4) -> (..., 3).");
  m.def(
      "rotation_from_quat",
      [](const InArray& q) {
        const std::size_t n = batch_of_quat(q);
        double* out;
        OutArray a = new_array(shape_with_tail(q, {3, 3}), out);
        const double* in = q.data();
        parallel_for(n, [&](std::size_t b, std::size_t e) {
          for (std::size_t k = b; k < e; ++k) {
            const dq::Mat3 R = dq::rotation_from_quat(load4(in + 4 * k));
            for (int i = 0; i < 3; ++i)
              for (int j = 0; j < 3; ++j) out[9 * k + 3 * i + j] = R(i, j);
          }
        });
        return a;
      },
      "quat"_a, "R_WB (..., 3, 3) of quaternions q_WB (w, x, y, z) (..., 4), normalised first.");
  m.def("euler_from_rotation", &dq::euler_from_rotation, "R"_a, "roll, pitch, yaw [rad] (ZYX, eq. 3.1) of R_WB.");
  m.def("esc_command", &dq::esc_command, "omega"_a, "omega_max"_a, "voltage"_a, "v_nominal"_a,
        "ESC command in [0, 1] for rotor speed omega at pack voltage (dq::esc_command).");
  m.def("ee_target_from_setpoint", &dq::ee_target_from_setpoint, "sp_pos_W"_a, "sp_yaw"_a, "mount_B"_a, "sp_arm"_a,
        "ee_target_W = sp_pos_W + R_z(sp_yaw) (mount_B + sp_arm) [m] (the end-effector hold's world target).");
}

}  // namespace dqb
