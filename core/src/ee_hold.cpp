#include "dq/ee_hold.hpp"

#include <cmath>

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

EeHoldOutput ee_hold_update(const EeHoldParams& p, EeHoldState& s, const EeHoldInput& in) {
  EeHoldOutput o;
  if (!in.target_W.allFinite() || !in.pos_W.allFinite() || !in.R_WB.allFinite()) {
    o.status = Status::invalid_input;
  } else {
    // x_e = (R_B^W)^-1 (x_d - x_q)   (eq. 3.11, full attitude); p_D = x_e - mount
    o.target_D = in.R_WB.transpose() * (in.target_W - in.pos_W) - p.delta_mount_B;
    // p_D = n_D + c min(1, max_correction / |c|),  c = p_D - n_D   (correction authority)
    if (p.max_correction > 0 && in.nominal_D.allFinite()) {
      const Vec3 c = o.target_D - in.nominal_D;
      const real n = c.norm();
      if (n > p.max_correction) {
        o.target_D = in.nominal_D + (p.max_correction / n) * c;
        o.clipped = true;
      }
    }
    Vec3 th;
    o.status = delta_ik(p.geom, o.target_D, th, true);
    if (o.status == Status::ok) {
      s.theta_last = th;
      s.valid = true;
      o.theta_cmd = th;
      return o;
    }
  }
  o.held = true;
  o.theta_cmd = s.theta_last;  // zero (arm horizontal) if nothing was ever reachable
  return o;
}

}  // namespace DQ_PRECISION_NS
}  // namespace dq
