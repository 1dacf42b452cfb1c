#include "dq/position_control.hpp"

#include <cmath>

#include "dq/float_math.hpp"

namespace dq {
inline namespace DQ_PRECISION_NS {

DQ_COLD Status validate(const PositionParams& p) {
  for (const auto& a : p.axis)
    if (validate(a) != Status::ok) return Status::invalid_input;
  const real pos[] = {p.mass, p.gravity, p.tilt_max, p.thrust_max};
  for (real v : pos)
    if (!std::isfinite(v) || !(v > 0)) return Status::invalid_input;
  if (p.tilt_max >= kPi / 2) return Status::invalid_input;
  return Status::ok;
}

namespace {
inline void make_tan_tilt(const PositionParams& p, PositionState& s) {
  real st, ct;
  sin_cos(p.tilt_max, st, ct);
  s.tan_tilt = st / ct;
  s.tilt_for = p.tilt_max;
}
}  // namespace

DQ_COLD void position_prepare(const PositionParams& p, PositionState& s, real dt) {
  for (int j = 0; j < 3; ++j) pid_prepare(p.axis[j], s.axis[j], dt);
  make_tan_tilt(p, s);
}

PositionOutput position_update(const PositionParams& p, PositionState& s, const PositionInput& in, real dt) {
  PositionOutput o;
  Vec3 a;
  for (int j = 0; j < 3; ++j) {
    // a_j = kp e_j + ki int e_j - kd (v_j - v_ref_j) + a_ref_j
    pid_update_into(p.axis[j], s.axis[j], in.pos_ref_W[j] - in.pos_W[j], in.vel_W[j] - in.vel_ref_W[j],
                    in.acc_ref_W[j], dt, o.axis[j]);
    a[j] = o.axis[j].out;
  }
  // F/m = a_des + g z_W; keep at least a small upward demand
  real fz = a.z() + p.gravity;
  if (fz < real(0.1) * p.gravity) fz = real(0.1) * p.gravity;
  // tilt limit: |f_xy| <= fz tan(tilt_max)
  // (accelerations: no overflow to guard against, so no hypot)
  const real fxy = std::sqrt(a.x() * a.x() + a.y() * a.y());
  if (!(s.tilt_for == p.tilt_max)) make_tan_tilt(p, s);
  const real fxy_max = fz * s.tan_tilt;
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
  const real Fn = F.norm();
  real T = Fn;
  if (T > p.thrust_max) {
    T = p.thrust_max;
    o.thrust_limited = true;
  }
  o.thrust = T;
  // f' = Rz(-psi) F
  real sn, c;
  sin_cos(in.yaw_ref, sn, c);
  const real fx = c * F.x() + sn * F.y(), fy = -sn * F.x() + c * F.y();
  // roll asin(-fy / |F|) as atan2(-fy, sqrt(fx^2 + F_z^2)) (|f'| = |F|): no division, no
  // arcsine's own square root and division
  o.att_cmd = Vec3(atan2_r(-fy, std::sqrt(fx * fx + F.z() * F.z())), atan2_r(fx, F.z()), in.yaw_ref);
  return o;
}

}  // namespace DQ_PRECISION_NS
}  // namespace dq
