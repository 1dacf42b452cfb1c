// Attitude conversions of the flight core, the one implementation every other
// part (the simulator's plant, the bindings, the Python analysis) uses.
//
// Quaternions are (w, x, y, z), MuJoCo's order, and map body to world
// (v_W = R_WB v_B). Euler angles are roll, pitch, yaw in the ZYX convention of
// Haberfeld 2017, eq. 3.1: R_WB = Rz(yaw) Ry(pitch) Rx(roll). From R:
//   roll = atan2(R21, R22),  pitch = -asin(R20),  yaw = atan2(R10, R00)
// (pitch in [-pi/2, pi/2]). Within sqrt(eps) of pitch = +-pi/2 (gimbal lock)
// only roll -/+ yaw is defined: yaw is reported 0 and roll carries the rest.
#pragma once

#include <algorithm>
#include <cmath>

#include "dq/types.hpp"

namespace dq {
inline namespace DQ_PRECISION_NS {

// R_WB of a quaternion (w, x, y, z), normalised first (any non-zero length).
inline Mat3 rotation_from_quat(const Vec4& q) {
  const real n = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
  const real w = q[0] / n, x = q[1] / n, y = q[2] / n, z = q[3] / n;
  Mat3 R;
  R << 1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y),  //
      2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x),   //
      2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y);
  return R;
}

// roll, pitch, yaw (ZYX, eq. 3.1) of a rotation matrix R_WB [rad].
inline Vec3 euler_from_rotation(const Mat3& R) {
  const real s = std::clamp(R(2, 0), real(-1), real(1));  // -sin(pitch)
  const real pitch = -std::asin(s);
  // |cos(pitch)| below sqrt(eps): R21, R22, R10, R00 are rounding noise and only
  // roll - sin(pitch) yaw is defined, roll = atan2(-s R01, R11) with yaw = 0
  const real lock = std::sqrt(kEps);
  if (R(2, 1) * R(2, 1) + R(2, 2) * R(2, 2) < lock * lock) return Vec3(std::atan2(-s * R(0, 1), R(1, 1)), pitch, 0);
  return Vec3(std::atan2(R(2, 1), R(2, 2)), pitch, std::atan2(R(1, 0), R(0, 0)));
}

// roll, pitch, yaw (ZYX, eq. 3.1) of a quaternion (w, x, y, z) [rad].
inline Vec3 euler_from_quat(const Vec4& q) { return euler_from_rotation(rotation_from_quat(q)); }

// R_WB of roll, pitch, yaw (ZYX, eq. 3.1: R = Rz(yaw) Ry(pitch) Rx(roll)).
Mat3 rotation_from_euler(const Vec3& rpy);

}  // namespace DQ_PRECISION_NS
}  // namespace dq
