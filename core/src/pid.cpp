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

// The step with the filter factor and the integrator bound cached in s. (The common case,
// a primed filter, not saturated, falls through: no taken branch on its path.)
inline void pid_step(const PidParams& p, PidState& s, real error, real rate_meas, real ff, real dt, PidOutput& o) {
  // x_D' = (rate_meas - x_D)/tau_d, exact for a rate held over dt
  real xd = rate_meas;
  if (__builtin_expect(s.primed, 1)) {
    xd = s.d_filt + s.alpha * (rate_meas - s.d_filt);
  } else {
    s.primed = true;
  }
  s.d_filt = xd;
  o.p = p.kp * error;
  o.i = p.ki * s.integral;
  // D on measurement: -kd x_D (no derivative kick on a command step)
  o.d = -p.kd * xd;
  o.ff = ff;
  const real raw = o.p + o.i + o.d + o.ff;
  const real out = clampr(raw, p.out_limit);
  o.out = out;
  const bool saturated = out != raw;
  o.saturated = saturated;
  // conditional integration: hold x_I while saturated and e pushes further
  bool i_clamped = false;
  if (__builtin_expect(saturated, 0) && ((raw > 0) == (error > 0)) && error != 0) {
    i_clamped = true;
  } else if (p.ki > 0) {
    // x_I(k+1) = x_I(k) + e dt, with |ki x_I| <= i_limit
    const real next = s.integral + error * dt;
    s.integral = clampr(next, s.bound);
    i_clamped = s.integral != next;
  }
  o.i_clamped = i_clamped;
}

// The cached factors for (dt, tau_d) and (ki, i_limit).
inline void make_alpha(const PidParams& p, PidState& s, real dt) {
  s.alpha = real(1) - std::exp(-dt / p.tau_d);
  s.alpha_dt = dt;
  s.alpha_tau = p.tau_d;
}
inline void make_bound(const PidParams& p, PidState& s) {
  if (p.ki > 0) s.bound = p.i_limit / p.ki;
  s.bound_ki = p.ki;
  s.bound_limit = p.i_limit;
}

// A new (dt, tau_d) or (ki, i_limit): the filter factor 1 - exp(-dt / tau_d) and the bound
// i_limit / ki made again, then the step. Out of line (and reached by a tail call), so the
// step's own path saves no registers for the library calls.
DQ_COLD __attribute__((noinline)) void pid_refresh(const PidParams& p, PidState& s, real error, real rate_meas,
                                                   real ff, real dt, PidOutput& o) {
  if (s.primed && !(dt == s.alpha_dt && p.tau_d == s.alpha_tau)) make_alpha(p, s, dt);  // (the first step needs none)
  make_bound(p, s);
  pid_step(p, s, error, rate_meas, ff, dt, o);
}
}  // namespace

DQ_COLD void pid_prepare(const PidParams& p, PidState& s, real dt) {
  if (!(std::isfinite(dt) && dt > 0)) return;
  make_alpha(p, s, dt);
  make_bound(p, s);
}

void pid_update_into(const PidParams& p, PidState& s, real error, real rate_meas, real ff, real dt, PidOutput& o) {
  // (the first step, unprimed, needs no filter factor: primed is looked at only on a new dt)
  if (__builtin_expect(!(dt == s.alpha_dt && p.tau_d == s.alpha_tau) && s.primed, 0) ||
      __builtin_expect(!(p.ki == s.bound_ki && p.i_limit == s.bound_limit), 0))
    return pid_refresh(p, s, error, rate_meas, ff, dt, o);
  pid_step(p, s, error, rate_meas, ff, dt, o);
}

PidOutput pid_update(const PidParams& p, PidState& s, real error, real rate_meas, real ff, real dt) {
  PidOutput o;
  pid_update_into(p, s, error, rate_meas, ff, dt, o);
  return o;
}

}  // namespace DQ_PRECISION_NS
}  // namespace dq
