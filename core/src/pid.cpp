#include "dq/pid.hpp"

#include <cmath>

namespace dq {
inline namespace DQ_PRECISION_NS {

DQ_COLD Status validate(const PidParams& p) {
  const real nonneg[] = {p.kp, p.ki, p.kd};
  for (real v : nonneg)
    if (!std::isfinite(v) || v < 0) return Status::invalid_input;
  const real pos[] = {p.tau_d, p.i_limit, p.out_limit};
  for (real v : pos)
    if (!std::isfinite(v) || !(v > 0)) return Status::invalid_input;
  return Status::ok;
}

namespace {
inline real clampr(real v, real lim) { return v > lim ? lim : (v < -lim ? -lim : v); }
// The filter factor for a new (dt, tau_d) and the integrator bound for a new (ki, i_limit):
// out of line, so the step's own path saves no registers for the library calls.
__attribute__((noinline)) void new_alpha(const PidParams& p, PidState& s, real dt) {
  s.alpha = real(1) - std::exp(-dt / p.tau_d);
  s.alpha_dt = dt;
  s.alpha_tau = p.tau_d;
}
__attribute__((noinline)) void new_bound(const PidParams& p, PidState& s) {
  s.bound = p.i_limit / p.ki;
  s.bound_ki = p.ki;
  s.bound_limit = p.i_limit;
}
}  // namespace

PidOutput pid_update(const PidParams& p, PidState& s, real error, real rate_meas, real ff, real dt) {
  PidOutput o;
  // x_D' = (rate_meas - x_D)/tau_d, exact for a rate held over dt
  if (!s.primed) {
    s.d_filt = rate_meas;
    s.primed = true;
  } else {
    if (!(dt == s.alpha_dt && p.tau_d == s.alpha_tau)) new_alpha(p, s, dt);
    s.d_filt += s.alpha * (rate_meas - s.d_filt);
  }
  o.p = p.kp * error;
  o.i = p.ki * s.integral;
  // D on measurement: -kd x_D (no derivative kick on a command step)
  o.d = -p.kd * s.d_filt;
  o.ff = ff;
  const real raw = o.p + o.i + o.d + o.ff;
  o.out = clampr(raw, p.out_limit);
  o.saturated = o.out != raw;
  // conditional integration: hold x_I while saturated and e pushes further
  const bool winding = o.saturated && ((raw > 0) == (error > 0)) && error != 0;
  if (winding) {
    o.i_clamped = true;
  } else if (p.ki > 0) {
    // x_I(k+1) = x_I(k) + e dt, with |ki x_I| <= i_limit
    const real next = s.integral + error * dt;
    if (!(p.ki == s.bound_ki && p.i_limit == s.bound_limit)) new_bound(p, s);
    s.integral = clampr(next, s.bound);
    o.i_clamped = s.integral != next;
  }
  return o;
}

}  // namespace DQ_PRECISION_NS
}  // namespace dq
