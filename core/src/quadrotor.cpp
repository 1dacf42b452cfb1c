#include "dq/quadrotor.hpp"

#include <cmath>

namespace dq {
inline namespace DQ_PRECISION_NS {

namespace {
constexpr real kSx[4] = {1, -1, -1, 1};
constexpr real kSy[4] = {-1, -1, 1, 1};
constexpr real kSpin[4] = {1, -1, 1, -1};
}  // namespace

Vec3 rotor_position(const QuadParams& q, int i) {
  const real a = q.arm_length / std::sqrt(real(2));
  return Vec3(kSx[i] * a, kSy[i] * a, 0);
}

real rotor_spin(int i) { return kSpin[i]; }

DQ_COLD Status validate(const QuadParams& q) {
  const real pos[] = {q.mass, q.inertia[0], q.inertia[1], q.inertia[2], q.arm_length, q.k_F, q.k_Q, q.omega_max,
                      q.motor_tau};
  for (real v : pos)
    if (!std::isfinite(v) || !(v > 0)) return Status::invalid_input;
  if (!std::isfinite(q.omega_min) || q.omega_min < 0 || !(q.omega_min < q.omega_max)) return Status::invalid_input;
  // element by element: Eigen's allFinite is not inlined where this file is optimised for size
  for (int i = 0; i < 3; ++i)
    if (!std::isfinite(q.delta_mount_B[i])) return Status::invalid_input;
  // Triangle inequality of a physical inertia tensor.
  const Vec3& I = q.inertia;
  if (I[0] + I[1] < I[2] || I[1] + I[2] < I[0] || I[0] + I[2] < I[1]) return Status::invalid_input;
  return Status::ok;
}

}  // namespace DQ_PRECISION_NS
}  // namespace dq
