#include "dq/ee_hold.hpp"

#include <cmath>

#include "dq/float_math.hpp"

namespace dq {
inline namespace DQ_PRECISION_NS {

Vec3 ee_target_from_setpoint(const Vec3& sp_pos_W, real sp_yaw, const Vec3& mount_B, const Vec3& sp_arm) {
  const Vec3 v = mount_B + sp_arm;
  real sn, c;
  sin_cos(sp_yaw, sn, c);
  return sp_pos_W + Vec3(c * v[0] - sn * v[1], sn * v[0] + c * v[1], v[2]);
}

namespace {
// The arm's target in D for the hold (eq. 3.11 and the correction authority); false on a
// non-finite input.
bool hold_target(const EeHoldParams& p, const EeHoldInput& in, EeHoldOutput& o) {
  // x_e = (R_B^W)^-1 (x_d - x_q)   (eq. 3.11, full attitude); p_D = x_e - mount
  const Vec3 t = in.R_WB.transpose() * (in.target_W - in.pos_W) - p.delta_mount_B;
  // not finite when an input is not (a NaN or an infinity in x_d - x_q or R_WB makes the rows
  // it enters NaN or infinite: no product or sum makes it finite again) or when finite inputs
  // overflow, which the IK refuses as well (invalid_input): one check of the target covers
  // every input
  if (!t.allFinite()) return false;
  o.target_D = t;
  // p_D = n_D + c min(1, max_correction / |c|),  c = p_D - n_D   (correction authority)
  if (p.max_correction > 0 && in.nominal_D.allFinite()) {
    const Vec3 c = o.target_D - in.nominal_D;
    const real n = c.norm();
    if (n > p.max_correction) {
      o.target_D = in.nominal_D + (p.max_correction / n) * c;
      o.clipped = true;
    }
  }
  return true;
}
}  // namespace

#if !defined(DQ_DELTA_ONLY)
EeHoldOutput serial_ee_hold_update(const SerialArmParams& arm, const EeHoldParams& p, EeHoldState& s,
                                   const EeHoldInput& in) {
  EeHoldOutput o;
  if (!hold_target(p, in, o)) {
    o.status = Status::invalid_input;
  } else {
    Vec3 q = s.theta_last;  // the yaw hint on the base axis
    o.status = serial_ik(arm, o.target_D, q);
    if (o.status == Status::ok && q.allFinite()) {
      s.theta_last = q;
      s.valid = true;
      o.theta_cmd = q;
      return o;
    }
    if (o.status == Status::ok) o.status = Status::invalid_input;
  }
  o.held = true;
  o.theta_cmd = s.theta_last;
  return o;
}
#endif

EeHoldOutput ee_hold_update(const EeHoldParams& p, EeHoldState& s, const EeHoldInput& in) {
  EeHoldOutput o;
  if (!hold_target(p, in, o)) {
    o.status = Status::invalid_input;
  } else {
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
