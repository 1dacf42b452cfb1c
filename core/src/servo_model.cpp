#include "dq/servo_model.hpp"

#include <cmath>

namespace dq {
inline namespace DQ_PRECISION_NS {

DQ_COLD Status validate(const ServoParams& p) {
  const real v[] = {p.omega_n, p.zeta, p.rate_max, p.acc_max};
  for (real x : v)
    if (!std::isfinite(x) || !(x > 0)) return Status::invalid_input;
  return Status::ok;
}

ServoOutput servo_update(const ServoParams& p, ServoState& s, const Vec3& theta_cmd, real dt) {
  ServoOutput o;
  const real inv_dt = 1 / dt;
  for (int i = 0; i < 3; ++i) {
    // theta_ddot = wn^2 (cmd - theta) - 2 zeta wn theta_dot
    real a = p.omega_n * p.omega_n * (theta_cmd[i] - s.theta[i]) - 2 * p.zeta * p.omega_n * s.theta_dot[i];
    if (std::abs(a) > p.acc_max) {
      a = std::copysign(p.acc_max, a);
      o.acc_limited = true;
    }
    real w = s.theta_dot[i] + a * dt;
    if (std::abs(w) > p.rate_max) {
      w = std::copysign(p.rate_max, w);
      o.rate_limited = true;
    }
    s.theta_ddot[i] = (w - s.theta_dot[i]) * inv_dt;  // the acceleration actually applied
    s.theta_dot[i] = w;
    s.theta[i] += w * dt;
  }
  o.theta = s.theta;
  o.theta_dot = s.theta_dot;
  o.theta_ddot = s.theta_ddot;
  return o;
}

}  // namespace DQ_PRECISION_NS
}  // namespace dq
