#include "dq/rotation.hpp"

namespace dq {
inline namespace DQ_PRECISION_NS {

Mat3 rotation_from_euler(const Vec3& rpy) {
  const real cr = std::cos(rpy[0]), sr = std::sin(rpy[0]);
  const real cp = std::cos(rpy[1]), sp = std::sin(rpy[1]);
  const real cy = std::cos(rpy[2]), sy = std::sin(rpy[2]);
  Mat3 R;
  R << cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr,  //
      sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr,   //
      -sp, cp * sr, cp * cr;
  return R;
}

}  // namespace DQ_PRECISION_NS
}  // namespace dq
