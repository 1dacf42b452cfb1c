// The exponential and logarithm maps between rotation vectors and unit
// quaternions (Eigen's AngleAxis, with the zero rotation handled), for the
// plant's attitude noise and estimator. r = angle * axis [rad].
#pragma once

#include <Eigen/Geometry>

namespace dqp {

// The quaternion of a rotation by |r| about r.
inline Eigen::Quaterniond quat_from_rotation_vector(const Eigen::Vector3d& r) {
  const double a = r.norm();
  if (a < 1e-12) return Eigen::Quaterniond(1.0, 0.5 * r.x(), 0.5 * r.y(), 0.5 * r.z()).normalized();
  return Eigen::Quaterniond(Eigen::AngleAxisd(a, r / a));
}

// The rotation vector of a unit quaternion, the shortest way (angle in [0, pi]).
inline Eigen::Vector3d rotation_vector_from_quat(const Eigen::Quaterniond& q) {
  const Eigen::AngleAxisd aa(q);
  return aa.angle() * aa.axis();
}

}  // namespace dqp
