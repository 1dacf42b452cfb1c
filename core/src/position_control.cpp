#include "dq/position_control.hpp"

#include <cmath>

namespace dq {
inline namespace DQ_PRECISION_NS {

Status validate(const PositionParams& p) {
  for (const auto& a : p.axis)
    if (validate(a) != Status::ok) return Status::invalid_input;
  const real pos[] = {p.mass, p.gravity, p.tilt_max, p.thrust_max};
  for (real v : pos)
    if (!std::isfinite(v) || !(v > 0)) return Status::invalid_input;
  if (p.tilt_max >= kPi / 2) return Status::invalid_input;
  return Status::ok;
}

PositionOutput position_update(const PositionParams& p, PositionState& s, const PositionInput& in, real dt) {
  PositionOutput o;
  Vec3 a;
  for (int j = 0; j < 3; ++j) {
    // a_j = kp e_j + ki int e_j - kd (v_j - v_ref_j) + a_ref_j
    o.axis[j] = pid_update(p.axis[j], s.axis[j], in.pos_ref_W[j] - in.pos_W[j], in.vel_W[j] - in.vel_ref_W[j],
                           in.acc_ref_W[j], dt);
    a[j] = o.axis[j].out;
  }
  // F/m = a_des + g z_W; keep at least a small upward demand
  real fz = a.z() + p.gravity;
  if (fz < real(0.1) * p.gravity) fz = real(0.1) * p.gravity;
  // tilt limit: |f_xy| <= fz tan(tilt_max)
  const real fxy = std::hypot(a.x(), a.y());
  const real fxy_max = fz * std::tan(p.tilt_max);
  if (fxy > fxy_max) {
    const real k = fxy_max / fxy;
    a.x() *= k;
    a.y() *= k;
    o.tilt_limited = true;
    // anti-windup: undo this step's horizontal integration
    for (int j = 0; j < 2; ++j)
      if (p.axis[j].ki > 0 && !o.axis[j].i_clamped)
        s.axis[j].integral -= (in.pos_ref_W[j] - in.pos_W[j]) * dt;
  }
  a.z() = fz - p.gravity;
  o.acc_des_W = a;
  // F_W = m (a_des + g z_W)
  const Vec3 F = p.mass * Vec3(a.x(), a.y(), fz);
  real T = F.norm();
  if (T > p.thrust_max) {
    T = p.thrust_max;
    o.thrust_limited = true;
  }
  o.thrust = T;
  // f' = Rz(-psi) F
  const real c = std::cos(in.yaw_ref), sn = std::sin(in.yaw_ref);
  const real fx = c * F.x() + sn * F.y(), fy = -sn * F.x() + c * F.y();
  const real Fn = F.norm();
  o.att_cmd = Vec3(std::asin(-fy / Fn), std::atan2(fx, F.z()), in.yaw_ref);
  return o;
}

}  // namespace DQ_PRECISION_NS
}  // namespace dq
