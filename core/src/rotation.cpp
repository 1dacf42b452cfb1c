#include "dq/rotation.hpp"

#include "dq/float_math.hpp"

namespace dq {
inline namespace DQ_PRECISION_NS {

Mat3 rotation_from_euler(const Vec3& rpy) {
  real cr, sr, cp, sp, cy, sy;
  sin_cos(rpy[0], sr, cr);
  sin_cos(rpy[1], sp, cp);
  sin_cos(rpy[2], sy, cy);
  Mat3 R;
  R << cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr,  //
      sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr,   //
      -sp, cp * sr, cp * cr;
  return R;
}

}  // namespace DQ_PRECISION_NS
}  // namespace dq
