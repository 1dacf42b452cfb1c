#include "dq/attitude_control.hpp"

#include <cmath>

namespace dq {
inline namespace DQ_PRECISION_NS {

real wrap_pi(real a) {
  // within (-pi, pi) fmod(a + pi, 2 pi) is a + pi itself: the same value without the
  // library's bitwise remainder loop
  const real x = a + kPi;
  if (x > 0 && x < 2 * kPi) return x - kPi;
  a = std::fmod(x, 2 * kPi);
  if (a <= 0) a += 2 * kPi;
  return a - kPi;
}

DQ_COLD Status validate(const AttitudeParams& p) {
  for (const auto& ax : p.axis) {
    if (validate(ax.angle) != Status::ok || validate(ax.rate) != Status::ok) return Status::invalid_input;
  }
  return Status::ok;
}

AttitudeOutput attitude_update(const AttitudeParams& p, AttitudeState& s, const AttitudeInput& in, real dt) {
  AttitudeOutput o;
  attitude_update_into(p, s, in, dt, o);
  return o;
}

void attitude_update_into(const AttitudeParams& p, AttitudeState& s, const AttitudeInput& in, real dt,
                          AttitudeOutput& o) {
  for (int i = 0; i < 3; ++i) {
    real e = in.att_cmd[i] - in.att[i];
    if (i == 2) e = wrap_pi(e);
    // rate_cmd = kP2 e + kI2 int e - kD w_f
    pid_update_into(p.axis[i].angle, s.angle[i], e, in.rate_B[i], 0, dt, o.angle[i]);
    o.rate_cmd[i] = o.angle[i].out;
    // torque = kP1 (rate_cmd - w) + kI1 int (rate_cmd - w)
    pid_update_into(p.axis[i].rate, s.rate[i], o.rate_cmd[i] - in.rate_B[i], 0, 0, dt, o.rate[i]);
    o.torque_B[i] = o.rate[i].out;
  }
}

}  // namespace DQ_PRECISION_NS
}  // namespace dq
